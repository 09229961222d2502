r"""The coupled Couette's SPH zone alone, its ghosts at rest or noisy (:mod:`coupling.zone_column`).

Prints one JSON object: the column's settings and its viscosity estimators (``eta_pair``, the
coupled run's; ``eta_pressure``, the pressure pairs' share of it; ``eta_total`` with the
Reynolds flux; ``eta_wall``), the slope and the fluid's disorder, block means and standard
errors (reduced units).  ``--static DISORDER`` prints the pair viscosity's lattice sum instead
(:func:`coupling.zone_column.linear_shear_eta`, 20 displaced sets).  ``--coupled STEPS`` runs the
coupled Couette channel itself (``hybrid demo coupled-couette``'s: U = 1.5, its seed, the demos'
edge force) for STEPS coupling steps and splits its SPH zone's own eta the same way, sampled every
``--every`` steps after ``--equilibrate`` (the demo's 2500: start-up 100 + settle 100), in
``--blocks`` blocks.

    python examples/sph_zone_column.py                                  # lattice, ghosts at rest
    python examples/sph_zone_column.py --noise-u 0.2                    # MD-like velocity noise
    python examples/sph_zone_column.py --noise-u 0.2 --background-pressure 5
    python examples/sph_zone_column.py --static 0.1
    python examples/sph_zone_column.py --coupled 12500 --equilibrate 2500   # 1000 time units
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np

from coupling.analysis import mean_err
from coupling.zone_column import ZoneColumn, linear_shear_eta, row_slope, run_zone_column, shear_flux


def coupled(steps: int, equilibrate: int, every: int, blocks: int, background_pressure: float) -> dict:
    """The coupled Couette demo's SPH zone: eta_pair and its pressure pairs' share, block means; the ghosts'
    noise, the standard deviations over the ghosts of their fields (u_x about its row's mean), averaged."""
    from dataclasses import replace

    from coupling.channel import CoupledChannel
    from coupling.experiments import CouetteDemo
    from hybrid.validation_claims import edge_force

    demo = CouetteDemo()
    ch = CoupledChannel(replace(demo.channel, u_top=demo.u_top, background_pressure=background_pressure),
                        edge_force())
    rows, noise = [], []
    nr, nx = ch.sph.n_ghost_rows, ch.params.nx
    for k in range(steps):
        ch.step()
        if k < equilibrate:
            continue
        g = ch.ghost_fields()
        u = g["u"].reshape(nr, nx, 2)
        noise.append((np.std(u[..., 0] - u[..., 0].mean(axis=1, keepdims=True)), np.std(u[..., 1]),
                      np.std(g["rho"]), np.std(g["kT"])))
        if (k - equilibrate) % every == 0:
            rows.append((*shear_flux(ch.sph, ch.y_plane), row_slope(ch.sph, ch.params)[0]))
    a = np.array(rows)
    b = a[: len(a) // blocks * blocks].reshape(blocks, -1, 3).mean(axis=1)
    out = {"steps": steps, "equilibrate": equilibrate, "background_pressure": background_pressure,
           **dict(zip(("ghost_sd_ux", "ghost_sd_uy", "ghost_sd_rho", "ghost_sd_kT"), np.mean(noise, axis=0).tolist()))}
    for name, col in (("eta_pair", b[:, 0] / b[:, 2]), ("eta_pressure", b[:, 1] / b[:, 2]), ("slope", b[:, 2])):
        out[name], out[name + "_err"] = (float(x) for x in mean_err(col))
    return out


def _pressure(text: str):
    """``--background-pressure``: a number, or 'auto' (the EOS pressure; with ``--coupled`` only)."""
    return text if text == "auto" else float(text)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    for f in dataclasses.fields(ZoneColumn):
        if f.name == "channel":
            continue
        flag = "--" + f.name.replace("_", "-")
        kind = _pressure if f.name == "background_pressure" else int if f.type == "int" else float
        ap.add_argument(flag, type=kind, default=f.default)
    ap.add_argument("--static", type=float, default=None, metavar="DISORDER",
                    help="the pair viscosity of a linear shear on displaced sets, no dynamics")
    ap.add_argument("--coupled", type=int, default=None, metavar="STEPS",
                    help="split the coupled Couette demo's SPH zone eta instead")
    args = vars(ap.parse_args(argv))
    disorder, steps = args.pop("static"), args.pop("coupled")
    if steps is not None:
        print(json.dumps(coupled(steps, args["equilibrate"], args["every"], args["blocks"],
                                 args["background_pressure"])))
        return
    if disorder is not None:
        m, e = linear_shear_eta(disorder, 1 if disorder == 0 else 20)
        print(json.dumps({"disorder": disorder, "eta_pair": m, "eta_pair_err": e}))
        return
    col = ZoneColumn(**args)
    print(json.dumps({"column": {k: v for k, v in dataclasses.asdict(col).items() if k != "channel"},
                      **run_zone_column(col)}))


if __name__ == "__main__":
    main()
