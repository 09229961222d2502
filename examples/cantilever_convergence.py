r"""The clamped plate at L/H = 10 against the particles across it: what limits its first frequency.

The Holian-LJ crystal at kT = 0 (:data:`hybrid.flows.elastic.HOLIAN_LJ`, reduced units) as the
SPH solid of :func:`hybrid.flows.elastic.cantilever` (cubic spline, range 2.5 spacings),
plates of H = 4, 6, 8, 12 spacings and L = 10 H, one period from the first mode at tip speed
1e-4 c_l.  Columns: the first frequency over thin-plate theory
:math:`1.875^2\sqrt{E_2H^2/(12\rho L^4)}` with the clamp as a block of held particles (their
stress evolving), with the extrapolated clamp (:class:`sph.clamp.Clamp`, the default) and with
the extrapolated clamp and corrected gradients (``corrected=True``); beside them the
plane-elastic continuum (finite elements, :func:`hybrid.flows.plate.plane_elastic`) and
Timoshenko's plate.  ``--amplitude`` adds the 8-across plate at tip speeds 1e-3 and 3e-3 c_l,
``--aspect`` the 4-across plate at L/H = 20 and 30 (extrapolated clamp) against the continuum.

Run:  python examples/cantilever_convergence.py            (about 4 minutes of one core)
      python examples/cantilever_convergence.py --json
"""

from __future__ import annotations

import argparse
import json

from hybrid.flows.elastic import HOLIAN_LJ, cantilever
from hybrid.flows.plate import euler_bernoulli, plane_elastic, timoshenko

THICKNESSES = (4, 6, 8, 12)
COLUMNS = {"held": {"clamp": "held"}, "extrapolated": {}, "extrapolated, corrected": {"corrected": True}}


def references(ratio: float = 10.0) -> dict:
    """Continuum frequencies over thin-plate theory at L/H = ``ratio``."""
    m = HOLIAN_LJ
    eb = euler_bernoulli(ratio, 1.0, m["C11"], m["C12"], m["rho"])
    return {"plane_elastic": float(plane_elastic(ratio, 1.0, m["C11"], m["C12"], m["C66"], m["rho"], across=8)[0] / eb),
            "timoshenko": float(timoshenko(ratio, 1.0, m["C11"], m["C12"], m["C66"], m["rho"]) / eb)}


def ratio(H: int, tip_speed: float = 1e-4, aspect: int = 10, **options) -> dict:
    r = cantilever(aspect * H, H, periods=1.0, tip_speed=tip_speed, **options)
    return {"ratio": float(r["frequency"] / r["frequency_expected"]), "decay_per_period": float(r["decay_per_period"])}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument("--amplitude", action="store_true", help="also the 8-across plate at larger tip speeds")
    ap.add_argument("--aspect", action="store_true", help="also the 4-across plate at L/H = 20 and 30")
    args = ap.parse_args(argv)
    out = {"references": references(),
           "table": {str(H): {name: ratio(H, **opts) for name, opts in COLUMNS.items()} for H in THICKNESSES}}
    if args.amplitude:
        out["amplitude"] = {f"{v:g}": ratio(8, v) for v in (1e-4, 1e-3, 3e-3)}
    if args.aspect:
        out["aspect"] = {str(a): {**ratio(4, aspect=a), "continuum": references(a)["plane_elastic"]} for a in (20, 30)}
    if args.json:
        print(json.dumps(out))
        return 0
    ref = out["references"]
    print(f"L/H = 10, first frequency / thin-plate theory; continuum {ref['plane_elastic']:.4f}, "
          f"Timoshenko {ref['timoshenko']:.4f}")
    print("H/s  " + "  ".join(f"{name:>24s}" for name in COLUMNS))
    for H, row in out["table"].items():
        print(f"{H:>3s}  " + "  ".join(f"{row[name]['ratio']:24.4f}" for name in COLUMNS))
    for v, r in out.get("amplitude", {}).items():
        print(f"80 x 8, tip speed {v} c_l: {r['ratio']:.4f}, amplitude lost per period {r['decay_per_period']:.2%}")
    for a, r in out.get("aspect", {}).items():
        print(f"L/H = {a}, H = 4 s, extrapolated clamp: {r['ratio']:.4f} (continuum {r['continuum']:.4f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
