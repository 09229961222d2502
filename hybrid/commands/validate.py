"""``hybrid validate ...``: cross-checks of the native engine against an independent one.

``hybrid validate lammps`` runs isokinetic state points with both engines and prints,
for P and E/N, the native value, the LAMMPS value and their difference in combined
standard errors :math:`z = (a - b)/\\sqrt{\\sigma_a^2 + \\sigma_b^2}`; it exits 1 if any
:math:`|z| > 4`.  LAMMPS starts from the lattice of seed ``seed + 1`` so that the two
series are independent, as the combined error assumes (identical starts would stay
correlated for the first few thousand steps; force equality on one configuration is
tested in ``tests/test_lammps.py``).

``hybrid validate physics [--quick] [--json] [--only NAME ...]`` checks the README's
quantitative claims (:mod:`hybrid.validation`, registry in :mod:`hybrid.validation_claims`):
one table row per claim, exit 1 if any fails.
"""

from __future__ import annotations

import argparse
import sys

#: Default (rho, kT) state points: the paper's reference point and two neighbours.
DEFAULT_POINTS = ((1.0, 1.0), (0.9, 1.1), (1.1, 0.9))
#: |difference| in combined standard errors above which the check fails.
Z_MAX = 4.0


def _point(text: str) -> tuple[float, float]:
    try:
        rho, kT = (float(a) for a in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"points: must be RHO,KT pairs such as 1.0,1.0, got {text!r}")
    return rho, kT


def register(sub) -> None:
    val = sub.add_parser("validate", help="cross-check the native engine against LAMMPS")
    vsub = val.add_subparsers(dest="validate_command", metavar="TARGET", required=True)
    lmp = vsub.add_parser("lammps", help="P and E/N of both engines at a few state points")
    lmp.add_argument("--points", type=_point, nargs="+", default=list(DEFAULT_POINTS),
                     metavar="RHO,KT", help="state points (default 1,1 0.9,1.1 1.1,0.9)")
    lmp.add_argument("--n", type=int, default=400, help="number of atoms (default 400)")
    lmp.add_argument("--steps", type=int, default=50_000, help="production steps (default 50000)")
    lmp.add_argument("--equil", type=int, default=5_000, help="equilibration steps (default 5000)")
    lmp.add_argument("--dt", type=float, default=0.002, help="time step (default 0.002)")
    lmp.add_argument("--seed", type=int, default=1, help="native seed; LAMMPS uses seed + 1 (default 1)")
    lmp.add_argument("--solid", action="store_true",
                     help="instead: elastic constants (stress fluctuations) and surface energy of the "
                          "triangular crystal at --kT (hybrid solid props) in both engines")
    lmp.add_argument("--kT", type=float, default=0.01, help="temperature of --solid (default 0.01)")
    lmp.set_defaults(handler=lammps_command)
    phy = vsub.add_parser("physics", help="the README's quantitative claims: measured, tolerance, pass")
    phy.add_argument("--quick", action="store_true",
                     help="short runs with their own tolerances (CI, a few minutes); default: full runs")
    phy.add_argument("--json", action="store_true", help="print the rows as JSON instead of the table")
    phy.add_argument("--only", nargs="+", metavar="NAME", help="claims to check (names or patterns such as 'gk_*')")
    phy.add_argument("--list", action="store_true", help="list the claims and exit")
    phy.set_defaults(handler=physics_command)


def z_score(a: float, a_err: float, b: float, b_err: float) -> float:
    """Difference of two independent estimates in combined standard errors."""
    s = (a_err * a_err + b_err * b_err) ** 0.5
    return (a - b) / s if s > 0 else (0.0 if a == b else float("inf"))


def solid_command(args: argparse.Namespace, version: str) -> int:
    """``--solid``: C11, C12, C66 and gamma of the Holian-Ravelo crystal, native vs LAMMPS (lepton)."""
    from hybrid.lammps.solid import lammps_solid
    from hybrid.solid import SolidParams, compute_props

    p = SolidParams(potential="holian-lj", kT=args.kT, n=args.n, steps=args.steps,
                    equil=args.equil, dt=args.dt, seed=args.seed)
    print(f"holian-lj crystal at kT = {p.kT:g}, native vs {version} (pair_style lepton, fix langevin, "
          f"compute born/matrix numdiff): N = {p.n}, {p.steps} steps after {p.equil} of dt = {p.dt:g}")
    ours = compute_props(p)
    theirs = lammps_solid(ours, p)
    worst = 0.0
    for key in ("C11", "C12", "C66", "gamma"):
        z = z_score(ours[key], ours[key + "_err"], theirs[key], theirs[key + "_err"])
        worst = max(worst, abs(z))
        print(f"{key:6s}{ours[key]:12.5f} +/- {ours[key + '_err']:7.5f}"
              f"{theirs[key]:12.5f} +/- {theirs[key + '_err']:7.5f}{z:+8.2f}", flush=True)
    ok = worst <= 3.0
    print(f"largest |difference| = {worst:.2f} combined standard errors: {'PASS' if ok else 'FAIL'} (limit 3)")
    return 0 if ok else 1


def lammps_command(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from hybrid.eos.point import PointParams, run_state_point

    params = [PointParams(rho=rho, kT=kT, n=args.n, steps=args.steps, equil=args.equil,
                          dt=args.dt, seed=args.seed) for rho, kT in args.points]
    try:
        from hybrid.lammps import lammps_version

        version = lammps_version()
    except ImportError as exc:
        print(f"hybrid: error: {exc}", file=sys.stderr)
        return 2
    if args.solid:
        return solid_command(args, version)
    print(f"native engine vs {version} (pair_style lepton, fix nvk): N = {args.n}, "
          f"{args.steps} steps after {args.equil} of dt = {args.dt:g}, seeds {args.seed} / "
          f"{args.seed + 1}")
    print(f"{'rho':>6s} {'kT':>6s}  {'':4s}{'native':>22s}{'LAMMPS':>22s}{'diff/sigma':>12s}")
    worst = 0.0
    for p in params:
        ours = run_state_point(p)
        theirs = run_state_point(replace(p, engine="lammps", seed=p.seed + 1))
        for i, (name, attr) in enumerate((("P", "P"), ("E/N", "E"))):
            a, a_err = getattr(ours, attr), getattr(ours, attr + "_err")
            b, b_err = getattr(theirs, attr), getattr(theirs, attr + "_err")
            z = z_score(a, a_err, b, b_err)
            worst = max(worst, abs(z))
            lead = f"{p.rho:6.3f} {p.kT:6.3f}" if i == 0 else " " * 13
            print(f"{lead}  {name:4s}{a:11.5f} +/- {a_err:6.4f}{b:11.5f} +/- {b_err:6.4f}{z:+12.2f}",
                  flush=True)
    ok = worst <= Z_MAX
    print(f"largest |difference| = {worst:.2f} combined standard errors: "
          f"{'PASS' if ok else 'FAIL'} (limit {Z_MAX:g})")
    return 0 if ok else 1


def physics_command(args: argparse.Namespace) -> int:
    import json
    import time

    from hybrid.validation import Table, run_claims, select

    claims = select(args.only)
    if args.list:
        for c in claims:
            print(f"{c.name:36s} {c.readme}")
        return 0
    mode = "quick" if args.quick else "full"
    table = Table()
    t0 = time.perf_counter()
    if not args.json:
        print(f"hybrid validate physics ({mode} mode): {len(claims)} claims; tolerance: "
              "|d| <= 3 combined standard errors + half the README's last digit unless stated")
        print(table.header(), flush=True)
    rows = run_claims(mode, args.only, None if args.json else (lambda r: print(table.row(r), flush=True)))
    failed = [r.name for r in rows if r.failed]
    if args.json:
        print(json.dumps({"mode": mode, "rows": [r.todict() for r in rows], "failed": failed,
                          "seconds": time.perf_counter() - t0}, indent=1))
    else:
        counts = {s: sum(r.status == s for r in rows) for s in ("PASS", "FAIL", "tested", "full mode only")}
        print(f"{counts['PASS']} pass, {counts['FAIL']} fail, {counts['tested']} asserted by tests, "
              f"{counts['full mode only']} full mode only; {time.perf_counter() - t0:.0f} s"
              + (f"; failed: {', '.join(failed)}" if failed else ""))
    return 1 if failed else 0
