r"""Lyapunov spectra of the paper's MD cases (Figure 4): Posch potential, 2D, periodic.

A fluid (rho = 1, kT = 1) and a triangular solid (rho = 1.4, kT = 0.5) of 16 and 36
atoms, Newtonian dynamics at the energy of the isokinetic state, RK4 with
dt = 0.005 and Gram-Schmidt every 10 steps (tau = 0.05).  For each case it prints
every exponent with its error, the pair sums lambda_i + lambda_(2f+1-i), their total
against the expected zero, the near-zero exponents and the conservation laws that
explain them, the largest exponent, and a shape measure of the spectrum; then it
runs one offset scan to show the satellite offset window.  Writes
``lyapunov_md.h5`` and ``lyapunov_md.png`` (all four cases on one plot) to
``--out-dir``.

Run:  python examples/lyapunov_md.py            (about 2-3 minutes on one core)
      python examples/lyapunov_md.py --quick    (a 20 s smoke run)
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys

import numpy as np

from hybrid.commands.lyapunov import MDCase, plot_spectra, run_md_case, write_h5
from md.ode import STATES

#: Zero exponents of a Newtonian periodic system of N atoms in 2D, each with its reason.
ZERO_MODES = [
    "energy E is conserved (perturbing E changes nothing exponentially)",
    "time translation: a shift along the flow F(y) stays bounded",
    "momentum P_x is conserved",
    "momentum P_y is conserved",
    "centre-of-mass translation in x (conjugate to P_x: it drifts linearly)",
    "centre-of-mass translation in y (conjugate to P_y)",
]


def shape(lam: np.ndarray, n_zero: int) -> float:
    """Mean of lambda_i/lambda_1 minus the straight line from (1, 1) to (f - n_zero/2, 0).

    Taken over the positive non-zero half: 0 for a linear spectrum, > 0 when the
    exponents sag above the line (concave), < 0 when they fall quickly from
    lambda_1 and then tail off (convex, strongly curved).
    """
    f = lam.size // 2
    m = f - n_zero // 2
    i = np.arange(1, m + 1)
    return float(np.mean(lam[:m] / lam[0] - (1 - (i - 1) / m)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default=".")
    ap.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    args = ap.parse_args(argv)
    cases = []
    for n, steps in ((16, 40_000), (36, 16_000)):
        for state, d in STATES.items():
            steps_ = 2_000 if args.quick else steps
            cases.append(MDCase(label=f"{state}_{n}", n=n, rho=d["rho"], kT=d["kT"], steps=steps_,
                                transient=500 if args.quick else 2_000, equil=2_000 if args.quick else 20_000))
    results = []
    for k, case in enumerate(cases):
        res = run_md_case(case, scan_offsets=(k == 0), progress=False)
        results.append(res)
        s, m = res.spectrum, res.summary
        f = s.dim // 2
        print(f"\n=== {case.label}: N = {case.n}, rho = {case.rho:g}, kT = {case.kT:g}, 2f = {s.dim}, "
              f"T = {m['T']:g} ({m['seconds']:.0f} s)")
        if res.scan is not None:
            print("satellite offset scan (short run, same reference trajectory):")
            print(res.scan.report())
            inside = res.scan.window[0] <= 1e-7 <= res.scan.window[1]
            print(f"(this run uses the chosen offset {res.case.offset:.1e}; the default 1e-7 is "
                  f"{'inside' if inside else 'OUTSIDE'} this window)")
        print(f"checks: <kT> = {m['kT_mean']:.3f} +/- {m['kT_err']:.3f}, energy drift {m['E_drift']:+.1e}/atom, "
              f"psi6 = {m['psi6_mean']:.3f}, final MSD = {m['msd_final']:.4f} sigma^2 "
              f"({'solid' if m['psi6_mean'] > 0.6 and m['msd_final'] < 0.05 else 'fluid'})")
        sums, errs = s.pair_sums()
        print(f"{'i':>3s} {'lambda_i':>10s} {'+/-':>7s}   {'lambda_(2f+1-i)':>15s} {'+/-':>7s}   "
              f"{'pair sum':>9s} {'+/-':>7s}")
        for i in range(f):
            j = s.dim - 1 - i
            print(f"{i + 1:3d} {s.exponents[i]:10.4f} {s.errors[i]:7.4f}   {s.exponents[j]:15.4f} "
                  f"{s.errors[j]:7.4f}   {sums[i]:+9.4f} {errs[i]:7.4f}")
        z = np.abs(sums) / errs
        tot = s.total()
        print(f"pair sums: max |z| = {z.max():.2f}, {int(np.sum(z > 2))} of {f} beyond 2 sigma")
        print(f"total of all exponents: {tot.mean:+.2e} +/- {tot.err:.0e} (expected 0; the residual is "
              "RK4's phase-volume error, which falls as dt^5)")
        nz, gap = s.near_zero()
        print(f"near-zero exponents: {nz.size} (i = {(nz + 1).tolist()}, |lambda| <= "
              f"{np.abs(s.exponents[nz]).max():.3f}, next smallest |lambda| x{gap:.1f} larger); expected 6:")
        for reason in ZERO_MODES:
            print(f"   - {reason}")
        print(f"largest exponent lambda_1 = {s.exponents[0]:.3f} +/- {s.errors[0]:.3f}")
        print(f"shape: lambda_i/lambda_1 at i/f = 1/4, 1/2, 3/4: "
              + ", ".join(f"{s.exponents[int(q * f) - 1] / s.exponents[0]:.2f}" for q in (0.25, 0.5, 0.75))
              + f"; mean deviation from a straight line {shape(s.exponents, 6):+.3f}")
    os.makedirs(args.out_dir, exist_ok=True)
    h5 = os.path.join(args.out_dir, "lyapunov_md.h5")
    png = os.path.join(args.out_dir, "lyapunov_md.png")
    write_h5(h5, results, command_line=shlex.join([sys.executable, *sys.argv]))
    plot_spectra([r.plot_case() for r in results], png, "Posch potential, 2D: fluid (rho 1, kT 1) and solid (rho 1.4, kT 0.5)")
    print(f"\nwrote {h5} and {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
