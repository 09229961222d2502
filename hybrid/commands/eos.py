"""``hybrid eos ...``: state points and equation-of-state tables."""

from __future__ import annotations

import argparse
import json

from hybrid.commands import check_output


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
    point.add_argument("--engine", default="native", help="native or lammps (default native)")
    point.add_argument("--json", action="store_true", help="print one JSON object only")
    point.add_argument("--xyz", metavar="FILE", help="write the final configuration (extended XYZ)")
    point.set_defaults(handler=point_command)

    from hybrid.commands import eos_table

    eos_table.register(esub)


def point_command(args: argparse.Namespace) -> int:
    from hybrid.eos.point import PAPER_RHO1_KT1, PointParams, paper_prediction, run_state_point

    check_output(args.xyz, "--xyz")  # before the run: the file is written at its end
    p = PointParams(rho=args.rho, kT=args.kT, n=args.n, steps=args.steps, equil=args.equil,
                    dt=args.dt, seed=args.seed, engine=args.engine)
    res = run_state_point(p, progress=not args.json, xyz=args.xyz)
    pred = paper_prediction(p.rho, p.kT)
    if args.json:
        out = res.todict()
        out["paper"] = pred
        print(json.dumps(out))
        return 0
    print(f"state point rho = {res.rho:g}, kT = {res.kT:g}: N = {res.N}, {res.steps} steps of "
          f"dt = {res.dt:g} ({res.engine}, seed {res.seed}, {res.seconds:.1f} s)")
    print(f"{'':10s}{'this run':>22s}{'paper fit':>12s}")
    print(f"{'PV/N':10s}{res.P / res.rho:12.4f} +/- {res.P_err / res.rho:6.4f}{pred['PV/N']:12.4f}")
    print(f"{'E/N':10s}{res.E:12.4f} +/- {res.E_err:6.4f}{pred['E/N']:12.4f}")
    print(f"{'U/N':10s}{res.PE:12.4f} +/- {res.PE_err:6.4f}")
    if abs(p.rho - 1) < 1e-12 and abs(p.kT - 1) < 1e-12:
        print(f"paper's measured values at rho = 1, kT = 1: PV/N = {PAPER_RHO1_KT1['PV/N']}, "
              f"E/N = {PAPER_RHO1_KT1['E/N']}")
    return 0
