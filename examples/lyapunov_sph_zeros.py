r"""The 22 vanishing Lyapunov exponents of the paper's 16-particle SPH gas, counted, and the gap to the rest.

The ideal gas of :func:`sph.ode.paper_gas` (Lucy, dr = 2.5, E_int = 16, K = 1 by
default; 80 exponents) conserves e_i/rho_i per particle (16), energy and momentum
(2), and is invariant under time and space translation (1 + 2): 22 exponents
vanish.  Satellites cannot show them: zeros approach 0 only like ln(T)/T (an
energy or momentum perturbation shifts the phase or the centre of mass linearly
in time) and the smallest non-zero exponents are about 0.01.  This example uses
tangent vectors with the exact Jacobian-vector product (:func:`sph.ode.jvp`, no
offset) over one reference trajectory (:func:`sph.ode.zero_exponents`):

* the full spectrum: count of |lambda_i| < 3 SE_i, expected 22;
* the reduced spectrum with the 22 known zeros removed exactly (constants of
  motion: restriction to ker dC; flow direction and translations: projected out;
  :func:`hybrid.core.lyapunov.quotient_projection`): 58 exponents, 29 pairs, its
  smallest |lambda| (the middle pair) is the first non-zero exponent;
* how the zero block of the full spectrum (ranks 30-51) falls with T (running
  estimates at T/16 .. T, a power-law fit over T/4 .. T) against the smallest
  non-zero one, which stays, and the T at which they would separate.

Run:  python examples/lyapunov_sph_zeros.py                    (T = 4000, about 2.5 minutes of one core)
      python examples/lyapunov_sph_zeros.py --T 400            (20 s; too short to separate them)
      python examples/lyapunov_sph_zeros.py --case e1k16       (E_int = 1, K = 16, dt = 0.05: about 5 minutes;
                                                               its smallest exponents are not resolved at T = 4000)
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

from hybrid.commands.lyapunov import SPH_CASES
from hybrid.core.stats import block_average
from sph.ode import zero_exponents


def running(spec, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Exponents and errors of the first ``m`` intervals of a spectrum."""
    est = [block_average(spec.local[:m, k], spec.params.min_blocks) for k in range(spec.n)]
    return np.array([e.mean for e in est]), np.array([e.err for e in est])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--case", choices=sorted(SPH_CASES), default="e16k1")
    ap.add_argument("--dr", type=float, default=2.5)
    ap.add_argument("--T", type=float, default=4000.0, help="measured time (default 4000)")
    ap.add_argument("--dt", type=float, default=None, help="RK4 step (default 0.1, 0.05 for e1k16)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", action="store_true", help="print the summary as JSON too")
    args = ap.parse_args(argv)
    internal, kinetic = SPH_CASES[args.case]
    dt = args.dt or (0.1 if kinetic < internal else 0.05)
    t0 = time.perf_counter()
    r = zero_exponents(args.dr, internal, kinetic, T=args.T, dt=dt, seed=args.seed,
                       progress=sys.stderr.isatty())
    full, red = r.full, r.reduced
    print(f"SPH ideal gas {args.case}: Lucy dr = {args.dr:g}, E_int = {internal:g}, K = {kinetic:g}, "
          f"dt = {dt:g}, tau = {full.params.tau:g}, T = {full.t[-1]:g}, tangent vectors with the exact jvp "
          f"({time.perf_counter() - t0:.0f} s)")
    h = red.n // 2
    print(f"\n{'i':>3s} {'full lambda_i':>14s} {'+/-':>8s}  {'|l|<3SE':>7s}   {'reduced':>9s} {'+/-':>8s}")
    for i in range(full.n):
        k = i if i < h else i - r.expected  # reduced exponent beside the full one of the same rank
        rd = f"{red.exponents[k]:+9.5f} {red.errors[k]:8.5f}" if (i < h or i >= h + r.expected) else ""
        print(f"{i + 1:3d} {full.exponents[i]:+14.5f} {full.errors[i]:8.5f}  {'0' if r.zero[i] else '':>7s}   {rd}")
    sums = red.exponents[:h] + red.exponents[::-1][:h]
    print(f"\nreduced spectrum: pair sums lambda_k + lambda_(59-k) at most {np.abs(sums).max():.4f}; "
          f"sum {red.total():.5f}")
    print(r.report())

    # how the zero set and the first non-zero exponent move with T
    m = full.t.size
    rows = []
    print(f"\n{'T':>7s} {'count<3SE':>9s} {'max|l| zero block':>18s} {'x T':>7s} "
          f"{'smallest non-zero':>18s} {'gap':>6s}")
    for j in (16, 8, 4, 2, 1):
        mm = m // j
        if mm < 4 * full.params.min_blocks:
            continue
        lam, err = running(full, mm)
        red_mid = block_average(0.5 * (red.local[:mm, h - 1] - red.local[:mm, h]), red.params.min_blocks)
        zmax = np.abs(lam[r.block]).max()
        T = float(full.t[mm - 1])
        rows.append((T, zmax, red_mid.mean, red_mid.err))
        print(f"{T:7g} {int(np.sum(np.abs(lam) < r.z * err)):9d} {zmax:18.5f} {zmax * T:7.2f} "
              f"{red_mid.mean:10.5f} +/- {red_mid.err:.5f} {red_mid.mean / zmax:6.2f}")
    if len(rows) < 2:
        return 0
    Ts, zm = np.array([q[0] for q in rows]), np.array([q[1] for q in rows])
    slope, icpt = np.polyfit(np.log(Ts[-3:]), np.log(zm[-3:]), 1)  # T/4 .. T: past the early mixing
    lam_min, lam_err = rows[-1][2], rows[-1][3]
    t_sep = float(np.exp((np.log(abs(lam_min) / 3) - icpt) / slope))
    print(f"fit max|lambda| of the zero block = {np.exp(icpt):.3f} T^{slope:.2f} over T >= {Ts[-3:][0]:g} "
          f"(zeros: ~ ln T / T); it "
          f"falls below a third of the smallest non-zero |lambda| ({lam_min:.4f}) at T = {t_sep:.0f}")
    t_res = float(full.t[-1] * (3 * lam_err / abs(lam_min)) ** 2)
    if abs(lam_min) < 3 * lam_err:
        print(f"NOT separated at T = {full.t[-1]:g}: the smallest non-zero |lambda| is {lam_min:.4f} +/- "
              f"{lam_err:.4f}, below 3 SE; with errors ~ T^-1/2 a value this small needs T ~ {t_res:.0f} "
              f"for 3 SE")
    if args.json:
        print(json.dumps({**r.summary(), "slope": slope, "T_separated": t_sep, "T_resolved": t_res,
                          "case": args.case, "dr": args.dr, "dt": dt}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
