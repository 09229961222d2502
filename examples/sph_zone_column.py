r"""The coupled Couette's SPH zone alone, its ghosts at rest or noisy (:mod:`coupling.zone_column`).

Prints one JSON object: the column's settings and its viscosity estimators (``eta_pair``, the
coupled run's; ``eta_pressure``, the pressure pairs' share of it; ``eta_total`` with the
Reynolds flux; ``eta_wall``), the slope and the fluid's disorder, block means and standard
errors (reduced units).  ``--static DISORDER`` prints the pair viscosity's lattice sum instead
(:func:`coupling.zone_column.linear_shear_eta`, 20 displaced sets).  ``--coupled STEPS`` runs the
coupled Couette channel itself (``hybrid demo coupled-couette``'s: U = 1.5, its seed, the demos'
edge force; :class:`coupling.channel.ChannelParams`' dr = 2.5 and MD height 12, not the demo's 3 and 20)
for STEPS coupling steps and splits its SPH zone's own eta the same way, sampled every ``--every`` steps
after ``--equilibrate`` (the demo's 2500: start-up 100 + settle 100), in ``--blocks`` blocks, with
``eta_linear`` (a linear shear on the run's own arrangements); ``--dr``, ``--md-height`` change the
channel's weight-function range and MD height (``--coupled``, ``--static``); ``--shifting P_S`` (``--shifting-time TAU``, default the coupling step) runs its SPH
zone with the transport velocity (:class:`coupling.channel.ChannelParams` ``shifting``).

    python examples/sph_zone_column.py                                  # lattice, ghosts at rest
    python examples/sph_zone_column.py --noise-u 0.2                    # MD-like velocity noise
    python examples/sph_zone_column.py --noise-u 0.2 --background-pressure 5
    python examples/sph_zone_column.py --static 0.1
    python examples/sph_zone_column.py --static 0 --dr 4 --md-height 15   # the lattice sum at 4 spacings
    python examples/sph_zone_column.py --coupled 12500 --equilibrate 2500   # 1000 time units
    python examples/sph_zone_column.py --coupled 12500 --equilibrate 2500 --shifting 50   # transport velocity
"""

from __future__ import annotations

import argparse
import dataclasses
import json

from coupling.channel import ChannelParams
from coupling.zone_column import ZoneColumn, linear_shear_eta, run_zone_column, split_coupled
from hybrid.commands.demo import background_pressure_option


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    for f in dataclasses.fields(ZoneColumn):
        if f.name == "channel":
            continue
        flag = "--" + f.name.replace("_", "-")
        kind = background_pressure_option if f.name == "background_pressure" else int if f.type == "int" else float
        ap.add_argument(flag, type=kind, default=f.default)
    ap.add_argument("--static", type=float, default=None, metavar="DISORDER",
                    help="the pair viscosity of a linear shear on displaced sets, no dynamics")
    ap.add_argument("--coupled", type=int, default=None, metavar="STEPS",
                    help="split the coupled Couette demo's SPH zone eta instead")
    ap.add_argument("--shifting", type=float, default=0.0, metavar="P_S",
                    help="with --coupled: the SPH zone with the transport velocity of background pressure P_S > 0")
    ap.add_argument("--shifting-time", type=float, default=None, metavar="TAU",
                    help="with --shifting: the time it acts (default the coupling step)")
    ap.add_argument("--dr", type=float, default=None,
                    help="with --coupled or --static: the weight function's range (default the channel's 2.5)")
    ap.add_argument("--md-height", type=float, default=None,
                    help="with --coupled or --static: the MD zone's height (default 12; dr = 4 needs >= 15)")
    args = vars(ap.parse_args(argv))
    disorder, steps = args.pop("static"), args.pop("coupled")
    p_s, tau = args.pop("shifting"), args.pop("shifting_time")
    geometry = {k: v for k in ("dr", "md_height") if (v := args.pop(k)) is not None}
    if (p_s or tau is not None) and steps is None:
        ap.error("--shifting, --shifting-time: with --coupled only")
    if steps is not None:
        from hybrid.validation_claims import edge_force

        print(json.dumps(split_coupled(edge_force(), args["background_pressure"], steps, args["equilibrate"],
                                       args["every"], args["blocks"], p_s, tau, **geometry)))
        return
    if disorder is not None:
        channel = ChannelParams(**geometry)
        m, e = linear_shear_eta(disorder, 1 if disorder == 0 else 20, channel=channel)
        print(json.dumps({"disorder": disorder, "dr": channel.dr, "eta_pair": m, "eta_pair_err": e,
                          "eta_law": float(channel.transport.eta)}))
        return
    col = ZoneColumn(**args)
    print(json.dumps({"column": {k: v for k, v in dataclasses.asdict(col).items() if k != "channel"},
                      **run_zone_column(col)}))


if __name__ == "__main__":
    main()
