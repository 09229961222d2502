r"""The coupled crack's seeds one by one, in as many processes as wanted, then the side-by-side figures.

``hybrid demo coupled-crack`` runs its seeds in turn and stops at the first that ends with exit 3 (at the
default band of 32 sigma most cracks leave the band at the far end of the h = 100 strip, about 20 sigma
before it).  This runs the given seeds of the same command (:class:`hybrid.coupled_crack.CoupledSeedRun`:
the same seeds and random streams), keeps a stopped seed's figures up to its stop, and compares the
seeds of all parts given with a stored full strip (:func:`hybrid.coupled_crack.compare`).  Used for the
README's table (h = 100, 4 seeds at artificial stress 0.3, seeds 0 and 1 at 0)::

    hybrid solid props --kT 0.01 --out solid01.h5
    python examples/coupled_crack_by_seed.py run --seeds 0,2 --solid solid01.h5 --out a.pkl &
    python examples/coupled_crack_by_seed.py run --seeds 1,3 --solid solid01.h5 --out b.pkl &
    wait; python examples/coupled_crack_by_seed.py compare a.pkl b.pkl --solid solid01.h5 --full-md-file full100.h5

Options ``--height`` (100), ``--band`` (32), ``--artificial-stress`` (0.3); the rest of the strip at the
command's defaults.
"""

from __future__ import annotations

import argparse
import json
import pickle
import time


def params(args):
    from hybrid.coupled_crack import CoupledCrackParams
    from hybrid.crack import CrackParams

    return CoupledCrackParams(CrackParams(height=args.height, seeds=4), band=args.band,
                              artificial_stress=args.artificial_stress)


def run(args) -> None:
    from hybrid.coupled_crack import CoupledSeedRun, SeedStopped, prepare

    cp = params(args)
    geo = prepare(cp, args.solid, print)[2]
    out = {}
    for k in (int(s) for s in args.seeds.split(",")):
        t0, stop = time.time(), None
        try:
            r = CoupledSeedRun(cp, geo, k).run(progress=True)
        except SeedStopped as exc:  # its figures up to the stop
            r, stop = exc.partial, str(exc)
        out[k] = {"run": {key: v for key, v in r.items() if key not in ("strip", "lay")}, "stopped": stop,
                  "wall_s": time.time() - t0}
        print(f"seed {k}: eps_init {r['eps_init']:.5g}, v_tip {r['v_tip']:.4g}, {stop or 'ran through'}", flush=True)
        with open(args.out, "wb") as f:
            pickle.dump(out, f)


def compare(args) -> None:
    import hybrid.coupled_crack as cc

    cp = params(args)
    mat, strip_full, geo, _ = cc.prepare(cp, args.solid)
    seeds = {}
    for path in args.parts:
        with open(path, "rb") as f:
            seeds.update(pickle.load(f))
    ks = sorted(seeds)
    runs = [{**seeds[k]["run"], "strip": cc.band_strip(cc.CoupledSeedRun(cp, geo, k).band)} for k in ks[:1]] + \
        [seeds[k]["run"] for k in ks[1:]]
    cp_n = cc.CoupledCrackParams(cc.CrackParams(height=args.height, seeds=len(ks)), band=args.band,
                                 artificial_stress=args.artificial_stress)
    s, _ = cc.compare(cp_n, runs, cc.load_full(args.full_md_file, cp.crack), mat, strip_full,
                      sum(seeds[k]["wall_s"] for k in ks))
    s["stopped"] = {k: seeds[k]["stopped"] for k in ks}
    s["wall_s_seeds"] = [seeds[k]["wall_s"] for k in ks]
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
    a = ap.parse_args()
    run(a) if a.mode == "run" else compare(a)
