"""Neighbour policy of the native MD engine, chosen by measurement.

The paper rebuilds cell lists every step; we use Verlet lists with a skin, rebuilt when
an atom has moved more than skin/2.  This script measures native atom-steps per second
at rho = 1, kT = 1, dt = 0.002 (Posch fluid, 2D, isokinetic, one thread) against the
skin.  A skin of 0.01 rebuilds the list at nearly every step, which is the cost of the
paper's every-step cell list (the list build is done from a cell list either way).
It prints, per skin, the best-of-repeats throughput and the rebuild interval::

    python benchmarks/md_neighbour_policy.py                 # N = 10000
    python benchmarks/md_neighbour_policy.py --n 40000 --skins 0.01 0.2 0.3 0.4
"""

from __future__ import annotations

import argparse
import time

from md import GaussianIsokinetic, Posch, Simulation, lattice_state


def throughput(n: int, skin: float, steps: int, repeats: int) -> tuple[float, float]:
    """Best atom-steps/s over ``repeats`` runs of ``steps``, and steps per list rebuild."""
    st = lattice_state(n, 1.0, 1.0, seed=1)
    sim = Simulation(st, Posch(), GaussianIsokinetic(0.002), skin=skin)
    sim.run(1000, sample_every=100)  # compile and melt
    best = float("inf")
    rebuilds0 = sim.rebuilds
    for _ in range(repeats):
        t0 = time.perf_counter()
        sim.run(steps, sample_every=100, segment=steps)
        best = min(best, time.perf_counter() - t0)
    return n * steps / best, repeats * steps / max(sim.rebuilds - rebuilds0, 1)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--skins", type=float, nargs="+", default=[0.01, 0.1, 0.2, 0.3, 0.4, 0.6])
    args = ap.parse_args(argv)
    print(f"native MD, N = {args.n}, rho = 1, kT = 1, dt = 0.002, 1 thread; best of {args.repeats}")
    print(f"{'skin':>6s} {'atom-steps/s':>14s} {'steps/rebuild':>14s}")
    for skin in args.skins:
        rate, interval = throughput(args.n, skin, args.steps, args.repeats)
        print(f"{skin:6.2f} {rate:14.3e} {interval:14.1f}")


if __name__ == "__main__":
    main()
