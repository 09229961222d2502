r"""Updated-Lagrangian SPH solid with artificial stress against the total-Lagrangian one: the measured comparison.

Issue 10 asks for one remedy of the tensile instability: Monaghan's artificial stress on the
updated-Lagrangian solid (:func:`sph.material.elastic`, ``artificial_stress=0.3``) or a
total-Lagrangian formulation with hourglass control (``SPHParams(formulation='total-lagrangian',
hourglass=alpha)``, :mod:`sph.total_lagrangian`, as LAMMPS ``smd/tlsph``).  The Holian-LJ crystal
at kT = 0 (:data:`hybrid.flows.elastic.HOLIAN_LJ`, reduced units), cubic spline with range 2.5
spacings, square lattice, for each variant:

* plane waves: c(lambda/s)/c_expected - 1 at 16, 32, 64 s, longitudinal and transverse
  (:func:`hybrid.flows.elastic.standing_wave`);
* uniaxial tension to 5 %, jittered 2 %, free lateral surfaces, 20 transit times
  (:func:`hybrid.flows.elastic.tension`): smallest distance in spacings, mean sigma_xx - 1, the
  worst row mean, per-particle spread (standard deviation) and maximum deviation;
* the clamped plate 80 x 8 (L/H = 10), one period, tip speeds 1e-4, 1e-3 and 3e-3 c_l
  (:func:`hybrid.flows.elastic.cantilever`): first frequency over thin-plate theory and the
  amplitude lost per period (a blow-up is reported with its step);
* ``--only convergence``: the total-Lagrangian plate (hourglass 10, held block and extrapolated
  clamp) at H = 4, 6, 8, 12 spacings across, L = 10 H, tip speed 1e-4 c_l (the updated-Lagrangian columns are
  ``examples/cantilever_convergence.py``'s).

Run:  python examples/tlsph_comparison.py            (about 30 minutes of one core)
      python examples/tlsph_comparison.py --json
      python examples/tlsph_comparison.py --only waves tension
      python examples/tlsph_comparison.py --only convergence   (about 30 minutes)
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from hybrid.flows.elastic import SolidUnstable, cantilever, standing_wave, tension

TL = {"formulation": "total-lagrangian"}
AS = {"artificial_stress": 0.3, "spacing": 1.0}
#: The variants compared (options of the flows' functions).
VARIANTS = {"UL": {}, "UL + artificial stress": AS, "TL, no hourglass control": TL,
            "TL, hourglass 1": {**TL, "hourglass": 1.0}, "TL, hourglass 10": {**TL, "hourglass": 10.0}}
#: The plates: variant -> (options, clamp).
PLATES = {"UL, extrapolated clamp": ({}, "extrapolated"), "UL, held block": ({}, "held"),
          "UL + artificial stress, extrapolated clamp": (AS, "extrapolated"),
          "UL + artificial stress, held block": (AS, "held"),
          "TL, no hourglass control, held block": (TL, "held"),
          "TL, hourglass 10, held block": ({**TL, "hourglass": 10.0}, "held"),
          "TL, no hourglass control, extrapolated clamp": (TL, "extrapolated"),
          "TL, hourglass 10, extrapolated clamp": ({**TL, "hourglass": 10.0}, "extrapolated")}
WAVELENGTHS = (16, 32, 64)
THICKNESSES = (4, 6, 8, 12)
TIP_SPEEDS = (1e-4, 1e-3, 3e-3)


def waves(options: dict) -> dict:
    return {f"{mode}{n}": float(w["c"] / w["c_expected"] - 1)
            for n in WAVELENGTHS for mode, w in (("l", standing_wave(n, False, **options)),
                                                  ("t", standing_wave(n, True, **options)))}


def tension_figures(options: dict) -> dict:
    dmin, stress, y0 = tension(options)
    rows = np.round(y0 - y0.min()).astype(int)
    row_means = np.array([stress[rows == r, 0].mean() for r in np.unique(rows)])
    return {"smallest_distance": float(dmin), "mean": float(stress[:, 0].mean() - 1),
            "worst_row": float(np.abs(row_means - 1).max()), "spread": float(stress[:, 0].std()),
            "max": float(np.abs(stress[:, 0] - 1).max()), "sigma_yy": float(stress[:, 1].mean())}


def plate(options: dict, clamp: str, tip_speed: float, H: int = 8) -> dict:
    try:
        r = cantilever(10 * H, H, periods=1.0, tip_speed=tip_speed, clamp=clamp, **options)
    except SolidUnstable as exc:
        return {"blow_up": str(exc).split(":")[0]}
    return {"ratio": float(r["frequency"] / r["frequency_expected"]), "decay_per_period": float(r["decay_per_period"])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--only", nargs="+", choices=("waves", "tension", "plate", "convergence"),
                    default=("waves", "tension", "plate"))
    args = ap.parse_args(argv)
    out = {}
    if "waves" in args.only:
        out["waves"] = {name: waves(opts) for name, opts in VARIANTS.items()}
    if "tension" in args.only:
        out["tension"] = {name: tension_figures(opts) for name, opts in VARIANTS.items()}
    if "plate" in args.only:
        out["plate"] = {name: {f"{v:g}": plate(opts, clamp, v) for v in TIP_SPEEDS}
                        for name, (opts, clamp) in PLATES.items()}
    if "convergence" in args.only:
        out["convergence"] = {name: {str(H): plate(*PLATES[name], 1e-4, H) for H in THICKNESSES}
                              for name in ("TL, hourglass 10, held block", "TL, hourglass 10, extrapolated clamp")}
    if args.json:
        print(json.dumps(out))
        return 0
    for name, w in out.get("waves", {}).items():
        print(f"waves, {name}: " + ", ".join(f"c_{k[0]}({k[1:]} s) {v:+.2%}" for k, v in w.items()))
    for name, t in out.get("tension", {}).items():
        print(f"tension, {name}: smallest distance {t['smallest_distance']:.3f}, mean {t['mean']:+.3%}, worst row "
              f"{t['worst_row']:.3%}, spread {t['spread']:.2%}, max {t['max']:.2%}, sigma_yy {t['sigma_yy']:+.3%}")
    for name, p in out.get("plate", {}).items():
        cells = [f"{v} c_l: " + (f"{r['ratio']:.4f} ({r['decay_per_period']:.2%}/period)" if "ratio" in r
                                 else f"blows up at {r['blow_up']}") for v, r in p.items()]
        print(f"plate 80 x 8, {name}: " + "; ".join(cells))
    for name, col in out.get("convergence", {}).items():
        for H, r in col.items():
            print(f"plate {10 * int(H)} x {H}, {name}, 1e-4 c_l: {r.get('ratio', r)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
