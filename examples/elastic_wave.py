r"""Plane longitudinal and transverse waves in the SPH elastic solid: speed against wavelength.

The Holian-LJ crystal at kT = 0 (:data:`hybrid.flows.elastic.HOLIAN_LJ`, reduced units)
as a hypoelastic SPH solid (:func:`sph.material.elastic`: mu = C66, P = K_2 (rho/rho0 - 1)
with K_2 = (C11 + C12)/2), square lattice of spacing s = 1, cubic-spline weight function
with range dr = 2.5 s.  For each wavelength lambda (one wavelength along a periodic strip
four rows high) a standing wave of amplitude 1e-4 c is run for three periods and its
frequency fitted (:func:`hybrid.flows.elastic.standing_wave`): c(lambda/s) / c_expected,
with c_l = sqrt(C11/rho) = 9.000 and c_t = sqrt(C66/rho) = 5.196.  Then the damping of
Monaghan's artificial viscosity (alpha = 1, beta = 2) and the artificial stress
(epsilon = 0.3, n = 4) at lambda = 32 s and 64 s.

Run:  python examples/elastic_wave.py            (about 20 s of one core)
      python examples/elastic_wave.py --json
"""

from __future__ import annotations

import argparse
import json

from hybrid.flows.elastic import standing_wave

WAVELENGTHS = (8, 16, 32, 64, 128)
OPTIONS = {"artificial viscosity alpha=1 beta=2": {"alpha": 1.0, "beta": 2.0},
           "artificial stress eps=0.3 n=4": {"artificial_stress": 0.3, "spacing": 1.0}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)
    table = []
    for n in WAVELENGTHS:
        row = {"wavelength_over_spacing": n}
        for mode, transverse in (("l", False), ("t", True)):
            w = standing_wave(n, transverse)
            row[f"c_{mode}"], row[f"c_{mode}_expected"] = w["c"], w["c_expected"]
            row[f"decay_{mode}"] = w["decay_per_period"]
        table.append(row)
    remedies = {}
    for name, opts in OPTIONS.items():
        remedies[name] = {f"{mode}{n}": standing_wave(n, mode == "t", **opts) for mode in ("l", "t") for n in (32, 64)}
    if args.json:
        print(json.dumps({"table": table, "remedies": remedies}))
        return 0
    print("lambda/s   c_l/c_l,exp - 1   c_t/c_t,exp - 1")
    for r in table:
        print(f"{r['wavelength_over_spacing']:8d}   {r['c_l'] / r['c_l_expected'] - 1:+15.4%}   "
              f"{r['c_t'] / r['c_t_expected'] - 1:+15.4%}")
    for name, res in remedies.items():
        for mode, w in res.items():
            print(f"lambda = {mode[1:]} s, {name}, c_{mode[0]}: speed {w['c'] / w['c_expected'] - 1:+.4%}, "
                  f"amplitude lost per period {w['decay_per_period']:.3%}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
