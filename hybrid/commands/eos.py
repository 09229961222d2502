"""``hybrid eos ...``: state points and equation-of-state tables."""

from __future__ import annotations

import argparse
import json

from hybrid.commands import add_engine_option, check_output, checked_engine


def register(sub) -> None:
    eos = sub.add_parser("eos", help="equation of state from isokinetic MD")
    esub = eos.add_subparsers(dest="eos_command", metavar="ACTION", required=True)

    point = esub.add_parser("point", help="one state point: P and E/N with standard errors")
    point.add_argument("--rho", type=float, default=1.0, help="number density N sigma^2/V (default 1.0)")
    point.add_argument("--kT", type=float, default=1.0, help="temperature kT/eps (default 1.0)")
    point.add_argument("--n", type=int, default=400, help="number of atoms (default 400)")
    point.add_argument("--steps", type=int, default=100_000, help="production steps (default 100000)")
    point.add_argument("--equil", type=int, default=10_000, help="equilibration steps (default 10000)")
    point.add_argument("--dt", type=float, default=0.002, help="time step (default 0.002)")
    point.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    add_engine_option(point)
    point.add_argument("--potential", default="posch",
                       help="pair potential: posch, lj or holian-lj (default posch)")
    point.add_argument("--epsilon", type=float, default=1.0, help="potential energy scale (default 1)")
    point.add_argument("--sigma", type=float, default=1.0, help="potential length scale (default 1)")
    point.add_argument("--r-cut", type=float, default=None,
                       help="cutoff of --potential lj [sigma units] (default 2.5 sigma)")
    point.add_argument("--json", action="store_true", help="print one JSON object only")
    point.add_argument("--xyz", metavar="FILE", help="write the final configuration (extended XYZ)")
    point.set_defaults(handler=point_command)

    from hybrid.commands import eos_table

    eos_table.register(esub)


def point_command(args: argparse.Namespace) -> int:
    from hybrid.eos.point import PAPER_RHO1_KT1, PointParams, paper_prediction, run_state_point

    check_output(args.xyz, "--xyz")  # before the run: the file is written at its end
    p = PointParams(rho=args.rho, kT=args.kT, n=args.n, steps=args.steps, equil=args.equil,
                    dt=args.dt, seed=args.seed, engine=checked_engine(args.engine), potential=args.potential,
                    epsilon=args.epsilon, sigma=args.sigma, r_cut=args.r_cut)
    res = run_state_point(p, progress=not args.json, xyz=args.xyz)
    pred = paper_prediction(p.rho, p.kT) if p.potential == "posch" else None  # the paper's fit is Posch's
    if args.json:
        out = res.todict()
        if pred is not None:
            out["paper"] = pred
        print(json.dumps(out))
        return 0
    print(f"state point rho = {res.rho:g}, kT = {res.kT:g}, {res.potential} potential: N = {res.N}, "
          f"{res.steps} steps of dt = {res.dt:g} ({res.engine}, seed {res.seed}, {res.seconds:.1f} s)")
    fit = lambda key: f"{pred[key]:12.4f}" if pred else ""
    print(f"{'':10s}{'this run':>22s}" + (f"{'paper fit':>12s}" if pred else ""))
    print(f"{'PV/N':10s}{res.P / res.rho:12.4f} +/- {res.P_err / res.rho:6.4f}{fit('PV/N')}")
    print(f"{'E/N':10s}{res.E:12.4f} +/- {res.E_err:6.4f}{fit('E/N')}")
    print(f"{'U/N':10s}{res.PE:12.4f} +/- {res.PE_err:6.4f}")
    if pred and abs(p.rho - 1) < 1e-12 and abs(p.kT - 1) < 1e-12:
        print(f"paper's measured values at rho = 1, kT = 1: PV/N = {PAPER_RHO1_KT1['PV/N']}, "
              f"E/N = {PAPER_RHO1_KT1['E/N']}")
    return 0
