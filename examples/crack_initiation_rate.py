r"""Initiation strain of ``hybrid demo crack`` against the strain rate, extrapolated to rate -> 0.

While the tip runs its first 5 sigma the grips keep pulling, so the initiation strain (grip
strain when the tip is 5 sigma beyond the seed tip) exceeds the strain at which the crack
first advanced by about rate x delay.  For each rate this runs the demo's seeds
(:class:`hybrid.crack.SeedRun`, the demo's protocol and seeds) only until the tip is past
initiation, and fits both figures (``eps_advance``: the tip one lattice spacing ahead,
:func:`hybrid.crack.analyse`) linearly in the rate, weighted by their standard errors:

.. math:: \epsilon(\dot\epsilon) = \epsilon_0 + \tau\,\dot\epsilon

The intercepts eps_0 (with their errors) are what a quasistatic bracket [eps_G, eps_+] is
to be compared with.  Usage (one thread; the default strip, 4 seeds, ~20 min on 2 busy cores)::

    NUMBA_NUM_THREADS=1 python examples/crack_initiation_rate.py --rates 2e-4 1e-4 5e-5 --out rate.json
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from hybrid.crack import ADVANCE, CrackParams, SeedRun, analyse, build_strip, material


def seed_figures(p: CrackParams, strip, k: int, past: float = 2.0) -> dict:
    """eps_advance and eps_init of seed ``k``, the run stopped ``past`` sigma beyond initiation."""
    run = SeedRun(p, strip, k)
    while run.phase != "done":
        run.advance()
        if run.phase == "load" and run.samples and run.rows["tip_x"][-1] >= run.tip0 + ADVANCE + past:
            break
    rows = {key: np.asarray(v, dtype=float) for key, v in run.rows.items()}
    rows["residual"] = np.zeros_like(rows["t"])
    got = analyse(rows, run.tip0, strip)
    return {"eps_advance": got["eps_advance"], "eps_init": got["eps_init"]}


def mean_err(v) -> tuple[float, float]:
    v = np.asarray(v, dtype=float)
    return float(v.mean()), float(v.std(ddof=1) / np.sqrt(len(v))) if len(v) > 1 else float("nan")


def extrapolate(rates, means, errs) -> dict:
    """Weighted least squares of the means against the rates: intercept, slope and their errors."""
    r, m, s = (np.asarray(a, dtype=float) for a in (rates, means, errs))
    w = 1 / s ** 2
    a = np.column_stack([np.ones_like(r), r]) * np.sqrt(w)[:, None]
    coef, *_ = np.linalg.lstsq(a, m * np.sqrt(w), rcond=None)
    cov = np.linalg.inv(a.T @ a)
    chi2 = float((((m - coef[0] - coef[1] * r) / s) ** 2).sum())
    return {"eps_0": float(coef[0]), "eps_0_err": float(np.sqrt(cov[0, 0])), "tau": float(coef[1]),
            "tau_err": float(np.sqrt(cov[1, 1])), "chi2": chi2, "dof": len(r) - 2}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rates", type=float, nargs="+", default=[2e-4, 1e-4, 5e-5])
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--height", type=float, default=CrackParams.height)
    ap.add_argument("--length", type=float, default=CrackParams.length)
    ap.add_argument("--crack-length", type=float, default=CrackParams.crack_length)
    ap.add_argument("--kT", type=float, default=CrackParams.kT)
    ap.add_argument("--out", default=None, help="JSON of every seed's figures and the fits")
    args = ap.parse_args(argv)
    out = {"params": vars(args).copy(), "rates": {}}
    for rate in args.rates:
        p = CrackParams(height=args.height, length=args.length, crack_length=args.crack_length, kT=args.kT,
                        strain_rate=rate, seeds=args.seeds)
        strip = build_strip(p, material(p)["a"])
        rows = []
        for k in range(args.seeds):
            t0 = time.time()
            rows.append(seed_figures(p, strip, k))
            print(f"rate {rate:g} seed {k}: eps_advance {rows[-1]['eps_advance']:.5f}, eps_init "
                  f"{rows[-1]['eps_init']:.5f} ({time.time() - t0:.0f} s)", flush=True)
        out["rates"][repr(rate)] = {key: [r[key] for r in rows] for key in ("eps_advance", "eps_init")}
        if args.out:
            with open(args.out, "w") as f:
                json.dump(out, f, indent=1)
    fits = {}
    for key in ("eps_advance", "eps_init"):
        stats = [mean_err(v[key]) for v in out["rates"].values()]
        for rate, (m, e) in zip(args.rates, stats):
            print(f"{key:12s} rate {rate:8.3g}: {m:.5f} +- {e:.5f}")
        if len(args.rates) >= 2:
            fits[key] = extrapolate(args.rates, *zip(*stats))
            f = fits[key]
            print(f"{key:12s} rate -> 0: {f['eps_0']:.5f} +- {f['eps_0_err']:.5f}; delay tau = {f['tau']:.1f} +- "
                  f"{f['tau_err']:.1f}; chi2 {f['chi2']:.2f} for {f['dof']} dof")
    out["fits"] = fits
    if args.out:
        with open(args.out, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
