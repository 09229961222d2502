r"""The coupled crack's seeds one by one, in as many processes as wanted, then the side-by-side figures.

``hybrid demo coupled-crack`` runs its seeds in turn and stops at the first that ends with exit 3 (before
the measurement ended with 30 sigma of ligament left, :data:`hybrid.coupled_crack.END_LIGAMENT`, most cracks
of the h = 100 strip left the default band of 32 sigma 9-25 sigma before the far end).  This runs the given seeds of the same command (:class:`hybrid.coupled_crack.CoupledSeedRun`:
the same seeds and random streams), keeps a stopped seed's figures up to its stop, and compares the
seeds of all parts given with a stored full strip (:func:`hybrid.coupled_crack.compare`).  Used for the
README's table (h = 100, 4 seeds at artificial stress 0.3, seeds 0 and 1 at 0)::

    hybrid solid props --kT 0.01 --out solid01.h5
    python examples/coupled_crack_by_seed.py run --seeds 0,2 --solid solid01.h5 --out a.pkl &
    python examples/coupled_crack_by_seed.py run --seeds 1,3 --solid solid01.h5 --out b.pkl &
    wait; python examples/coupled_crack_by_seed.py compare a.pkl b.pkl --solid solid01.h5 --full-md-file full100.h5

Options ``--height`` (100), ``--band`` (32), ``--artificial-stress`` (0.3), ``--law`` (jaumann); the rest of
the strip at the command's defaults.
"""

from __future__ import annotations

import argparse
import json
import pickle


def params(args):
    from hybrid.coupled_crack import CoupledCrackParams
    from hybrid.crack import CrackParams

    return CoupledCrackParams(CrackParams(height=args.height, seeds=4), band=args.band,
                              artificial_stress=args.artificial_stress, law=args.law)


def run(args) -> None:
    from hybrid.coupled_crack import prepare, run_seeds_kept

    cp = params(args)
    geo = prepare(cp, args.solid, print)[2]
    kept = {}
    for k in (int(s) for s in args.seeds.split(",")):  # stored after every seed
        kept.update(run_seeds_kept(cp, geo, [k], progress=True, say=lambda msg: print(msg, flush=True)))
        # the strip and layout are rebuilt by compare
        kept[k]["run"] = {key: v for key, v in kept[k]["run"].items() if key not in ("strip", "lay")}
        with open(args.out, "wb") as f:
            pickle.dump(kept, f)


def compare(args) -> None:
    import hybrid.coupled_crack as cc

    cp = params(args)
    mat, strip_full, geo, _ = cc.prepare(cp, args.solid)
    kept = {}
    for path in args.parts:
        with open(path, "rb") as f:
            kept.update(pickle.load(f))
    s = cc.compare_kept(cp, geo, kept, cc.load_full(args.full_md_file, cp.crack, strip_full.a), mat, strip_full)
    print(json.dumps(s, default=float, indent=1))


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("mode", choices=("run", "compare"))
    ap.add_argument("parts", nargs="*", help="compare: the files of the runs")
    ap.add_argument("--seeds", default="0", help="run: seed indices, comma separated (default 0)")
    ap.add_argument("--out", default="seeds.pkl", help="run: the seeds' results (pickle)")
    ap.add_argument("--solid", default=None, help="the crystal at kT (hybrid solid props --out)")
    ap.add_argument("--full-md-file", default=None, help="compare: the stored full strip (hybrid demo crack --out)")
    ap.add_argument("--height", type=float, default=100.0)
    ap.add_argument("--band", type=float, default=32.0)
    ap.add_argument("--artificial-stress", type=float, default=0.3)
    ap.add_argument("--law", default="jaumann", help="the SPH solid's stress law: jaumann or cauchy-born")
    a = ap.parse_args()
    run(a) if a.mode == "run" else compare(a)
