r"""Lyapunov spectra of the paper's SPH case (Figure 5), with the MD spectra beside them.

Sixteen particles of a 2D ideal gas, Lucy weight function, periodic 4 x sqrt(12)
box (4 x 4 triangular start), state (x, y, vx, vy, e): 80 exponents.  Two cases,
initial internal energy 16 with kinetic energy 1 ("e16k1") and the reverse
("e1k16"), each for the weight-function ranges dr = 2, 2.5 and 3 (all above
half the box height, 1.73, so that periodic images beyond the nearest one
interact).  For each case it prints the exponents, pair sums, the total
against the exact value sum_i ln(rho_i(T)/rho_i(0))/T, the near-zero set
(expected 22: 16 entropies e_i/rho_i, energy, time, 2 momenta, 2 centre-of-mass
translations), the largest exponent and the shape measure of lambda_i/lambda_1.
Writes ``lyapunov_sph.h5``, ``lyapunov_sph.png`` (lambda_i/lambda_1 of the dr = 2.5
cases, plus the 16-atom MD cases of ``lyapunov_md.h5`` when that file is in
``--out-dir``: the shapes compared) and ``lyapunov_sph_dr.png`` (all ranges).
The case with kinetic energy 16 uses dt = 0.05 (0.1 for the other), which keeps
the entropies e_i/rho_i to about 1e-3.

Run:  python examples/lyapunov_md.py && python examples/lyapunov_sph.py   (MD first, for the shape plot;
      about 8 minutes on one core)
      python examples/lyapunov_sph.py --quick    (a 1-minute smoke run)
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys

import numpy as np

from hybrid.commands.lyapunov import SPH_CASES, SPHCase, plot_spectra, read_cases, run_sph_case, write_h5

RANGES = (2.0, 2.5, 3.0)


def shape_ratios(lam: np.ndarray) -> str:
    f = lam.size // 2
    return ", ".join(f"{lam[int(q * f) - 1] / lam[0]:.2f}" for q in (0.25, 0.5, 0.75))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default=".")
    ap.add_argument("--quick", action="store_true", help="short runs (smoke test)")
    args = ap.parse_args(argv)
    results = []
    first = True
    for name, (internal, kinetic) in SPH_CASES.items():
        for dr in RANGES:
            dt = 0.1 if kinetic < internal else 0.05  # fast particles: keep e_i/rho_i to ~1e-3
            T = 20 if args.quick else (200 if dr == 2.5 else 100)
            case = SPHCase(label=f"{name}_dr{dr:g}".replace(".", "p"), internal=internal, kinetic=kinetic,
                           dr=dr, dt=dt, steps=int(round(T / dt)), transient=int(round(10 / dt)),
                           renorm_every=int(round(0.2 / dt)))
            res = run_sph_case(case, scan_offsets=first and not args.quick)
            first = False
            results.append(res)
            s, m = res.spectrum, res.summary
            print(f"\n=== {case.title}: 2f = {s.dim}, T = {m['T']:g} ({m['seconds']:.0f} s)")
            if res.scan is not None:
                print("satellite offset scan (short run, same reference trajectory):")
                print(res.scan.report())
            sums, errs = s.pair_sums()
            print(f"{'i':>3s} {'lambda_i':>10s} {'+/-':>7s}   {'lambda_(81-i)':>13s} {'+/-':>7s}   "
                  f"{'pair sum':>9s} {'+/-':>7s}")
            for i in range(s.dim // 2):
                j = s.dim - 1 - i
                print(f"{i + 1:3d} {s.exponents[i]:10.4f} {s.errors[i]:7.4f}   {s.exponents[j]:13.4f} "
                      f"{s.errors[j]:7.4f}   {sums[i]:+9.4f} {errs[i]:7.4f}")
            z = np.abs(sums) / errs
            print(f"pair sums: max |z| = {z.max():.2f}, {int(np.sum(z > 2))} of {s.dim // 2} beyond 2 sigma")
            print(f"total {m['total']:+.5f} +/- {m['total_err']:.5f}; exact sum_i ln(rho_i(T)/rho_i(0))/T = "
                  f"{m['total_exact']:+.5f} (tends to 0); divergence average {m['contraction']:+.5f}")
            nz, gap = s.near_zero()
            order = np.argsort(np.abs(s.exponents))
            print(f"near-zero exponents: {nz.size} (|lambda| <= {np.abs(s.exponents[nz]).max():.4f}, next x{gap:.1f}); "
                  f"expected 22; |lambda| sorted, 20th-24th: "
                  + ", ".join(f"{abs(s.exponents[k]):.4f}" for k in order[19:24]))
            print(f"largest exponent {s.exponents[0]:.4f} +/- {s.errors[0]:.4f}; lambda_i/lambda_1 at i/f = "
                  f"1/4, 1/2, 3/4: {shape_ratios(s.exponents)}")
            print(f"checks: energy drift {m['E_drift']:+.1e}/particle, entropies e_i/rho_i kept to "
                  f"{m['entropy_drift']:.1e}")
    os.makedirs(args.out_dir, exist_ok=True)
    h5 = os.path.join(args.out_dir, "lyapunov_sph.h5")
    write_h5(h5, results, command_line=shlex.join([sys.executable, *sys.argv]))
    main_cases = [r.plot_case() for r in results if r.case.dr == 2.5]
    md = os.path.join(args.out_dir, "lyapunov_md.h5")
    if os.path.exists(md):
        main_cases += [c for c in read_cases(md) if c["label"].endswith("_16")]
    png = os.path.join(args.out_dir, "lyapunov_sph.png")
    plot_spectra(main_cases, png, "Shapes: SPH ideal gas (Lucy, dr = 2.5) and MD, N = 16", normalise=True)
    png_dr = os.path.join(args.out_dir, "lyapunov_sph_dr.png")
    plot_spectra([r.plot_case() for r in results], png_dr, "SPH ideal gas, N = 16: weight-function range")
    print(f"\nwrote {h5}, {png} and {png_dr}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
