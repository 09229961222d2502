"""``hybrid solid props | show``: material data of a 2D triangular crystal for the continuum.

See :mod:`hybrid.solid` for the physics and the ``hybrid-solid/1`` file layout.
"""

from __future__ import annotations

import argparse
import json


def register(sub) -> None:
    solid = sub.add_parser("solid", help="elastic constants, surface energy and EOS of a 2D crystal")
    ssub = solid.add_subparsers(dest="solid_command", metavar="ACTION", required=True)
    props = ssub.add_parser("props", help="zero-pressure density, C11, C12, C66, wave speeds, "
                                          "surface energy, Griffith strain, Mie-Grueneisen EOS")
    props.add_argument("--potential", default="holian-lj", help="holian-lj or lj (default holian-lj)")
    props.add_argument("--r-cut", type=float, default=None, help="cutoff of --potential lj (default 2.5)")
    props.add_argument("--kT", type=float, default=0.0,
                       help="temperature in [0, 0.3]; 0: lattice sums, > 0: canonical MD (default 0)")
    props.add_argument("--n", type=int, default=400, help="atoms of the crystal (default 400)")
    props.add_argument("--steps", type=int, default=40_000,
                       help="production steps of the fluctuation and slab runs; the EOS runs "
                            "take half (default 40000)")
    props.add_argument("--equil", type=int, default=4_000, help="equilibration steps per run (default 4000)")
    props.add_argument("--dt", type=float, default=0.005, help="time step (default 0.005)")
    props.add_argument("--damping", type=float, default=1.0, help="Langevin relaxation time (default 1)")
    props.add_argument("--height", type=float, default=100.0,
                       help="strip height h of the Griffith strain eps_G (default 100)")
    props.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    props.add_argument("--json", action="store_true", help="print one JSON object only")
    props.add_argument("--out", metavar="FILE.h5", help="write the hybrid-solid/1 HDF5 file")
    props.set_defaults(handler=props_command)
    show = ssub.add_parser("show", help="print a hybrid-solid/1 file")
    show.add_argument("file", help="HDF5 file written by hybrid solid props --out")
    show.add_argument("--json", action="store_true", help="print its JSON object only")
    show.set_defaults(handler=show_command)


def _print(res: dict) -> None:
    pm = lambda k: f"{res[k]:.6g} +/- {res.get(k + '_err', 0.0):.2g}"
    print(f"{res['potential']} triangular crystal at kT = {res['kT']:g} (N = {res['n']}, "
          f"r_cut = {res['r_cut']:.6g})")
    print(f"  a = {pm('a')}, rho = {pm('rho')}, P = {pm('P')}")
    print(f"  {res['moduli']}:")
    print(f"  C11 = {pm('C11')}, C12 = {pm('C12')}, C66 = {pm('C66')}; "
          f"C66 - (C11 - C12)/2 = {res['isotropy']:+.3g}")
    print(f"  C11_S = {res['C11_S']:.6g}, C12_S = {res['C12_S']:.6g} "
          f"(Grueneisen {res['grueneisen']:.4g}, c_v {res['c_v']:.4g})")
    print(f"  c_l = {res['c_l']:.5g}, c_t = {res['c_t']:.5g}, c_R = {res['c_R']:.5g} "
          f"(c_R/c_t = {res['c_R_over_c_t']:.5f})")
    print(f"  gamma = {pm('gamma')}, G_c = {pm('G_c')}, eps_G(h = {res['h']:g}) = {res['eps_G']:.5g}")
    print(f"  EOS: rho dP/drho|_s = {res['K_S_eos']:.6g} vs (C11_S + C12_S)/2 = "
          f"{res['K_S_elastic']:.6g} ({100 * res['K_S_rel_diff']:+.3f} %)")


def props_command(args: argparse.Namespace) -> int:
    from hybrid.solid import SolidParams, compute_props, json_summary, write

    p = SolidParams(potential=args.potential, r_cut=args.r_cut, kT=args.kT, n=args.n,
                    steps=args.steps, equil=args.equil, dt=args.dt, damping=args.damping,
                    seed=args.seed, height=args.height)
    if args.out:
        from pathlib import Path

        if not Path(args.out).resolve().parent.is_dir():
            raise ValueError(f"out: directory of {args.out} does not exist")
    res = compute_props(p, progress=not args.json)
    if args.out:
        from hybrid.provenance import provenance

        write(args.out, res, p, provenance())
    if args.json:
        print(json.dumps(json_summary(res)))
    else:
        _print(json_summary(res))
        if args.out:
            print(f"wrote {args.out}")
    return 0


def show_command(args: argparse.Namespace) -> int:
    from hybrid.solid import read

    d = read(args.file)
    if args.json:
        print(json.dumps(d["result"]))
        return 0
    _print(d["result"])
    e = d["eos"]
    print(f"  Mie-Grueneisen EOS: rho_ref = {e['rho_ref']:.6g}, Gamma = {e['gamma']}, c_v = {e['c_v']:.4g}, "
          f"fitted for rho in [{e['rho_range'][0]:.4g}, {e['rho_range'][1]:.4g}]")
    print(f"  written {d['provenance'].get('utc', '?')} by hybrid {d['provenance'].get('hybrid', '?')} "
          f"(git {d['provenance'].get('git_revision', '?')})")
    return 0
