"""Initiation strain of ``hybrid demo crack`` against the strain rate, extrapolated to rate -> 0
(:mod:`hybrid.crack_rate`).  Usage (one thread; the default strip, 4 seeds, three rates: about
25 min on 2 busy cores)::

    NUMBA_NUM_THREADS=1 python examples/crack_initiation_rate.py --rates 2e-4 1e-4 5e-5 --out rate.json
"""

from __future__ import annotations

import argparse
import json

from hybrid.crack import CrackParams
from hybrid.crack_rate import FIGURES, POWERS, run_rates


def main(argv=None) -> int:
    d = CrackParams()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rates", type=float, nargs="+", default=[2e-4, 1e-4, 5e-5])
    ap.add_argument("--seeds", type=int, default=d.seeds)
    ap.add_argument("--height", type=float, default=d.height)
    ap.add_argument("--length", type=float, default=d.length)
    ap.add_argument("--crack-length", type=float, default=d.crack_length)
    ap.add_argument("--kT", type=float, default=d.kT)
    ap.add_argument("--solid", default=None, metavar="FILE.h5",
                    help="the crystal at --kT (hybrid solid props --kT ... --out FILE.h5; default: computed at the start)")
    ap.add_argument("--out", default=None, help="JSON of every seed's figures and the fits")
    args = ap.parse_args(argv)
    p = CrackParams(height=args.height, length=args.length, crack_length=args.crack_length, kT=args.kT,
                    seeds=args.seeds, solid=args.solid)
    res = run_rates(p, args.rates, say=lambda m: print(m, flush=True))
    for key in FIGURES:
        for rate, m, e in zip(res["rates"], res["mean"][key], res["err"][key]):
            print(f"{key:12s} rate {rate:8.3g}: {m:.5f} +- {e:.5f}")
        for law, power in POWERS.items():
            if res["fits"]:
                f = res["fits"][law][key]
                print(f"{key:12s} rate -> 0, overshoot ~ rate^{power:.3g}: {f['eps_0']:.5f} +- {f['eps_0_err']:.5f}; "
                      f"slope {f['tau']:.4g} +- {f['tau_err']:.2g}; chi2 {f['chi2']:.2f} for {f['dof']} dof")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"params": vars(args), **res}, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
