"""MD on 1 and 2 threads, taking turns: wall clock and this process's CPU time per run.

The Posch fluid benchmark of ``md_throughput.py`` (2D, rho = 1, kT = 1, dt = 0.002, skin 0.3),
NVE or isokinetic, N atoms.  Both simulations are set up and compiled first; then each repeat
runs ``--steps`` steps on 1 thread and on 2.  Printed per repeat: wall and CPU seconds of each,
the 2T/1T speed ratio (goal of issue 12: >= 1.7 at N = 4e4 and 1e5) and the 2-thread run's
CPU / (2 x wall).  The CPU figures separate the two ways threads lose: CPU spent beyond the
1-thread run's is overhead (spinning, sleeping and waking, the pairs across chunk borders);
wall time beyond CPU / 2 is waiting (a serial part, or on a loaded machine a descheduled
sibling at a barrier).  ``OMP_WAIT_POLICY`` (``PASSIVE`` unless set, see ``hybrid/__init__``),
``GOMP_SPINCOUNT`` and the load averages are printed, and the list events per step
(rebuilds, prunings) with the parallel regions per step they make.

``--regions`` adds the diagnosis of where two threads lose: the cost of one empty parallel region
(a serial loop calling it back to back) and the CPU an idle wait burns (a region, then 20 ms
asleep), and the plain step alone, 1 thread (forces, then kick and drift) against 2 threads in its
one parallel region (:func:`md.integrators.forces_kick_drift`), on one fixed list: the step with no
list work, no sample and no other region, wall and CPU.  Example::

    NUMBA_NUM_THREADS=2 python benchmarks/md_threads.py --n 40000 --steps 200 --repeats 5
    NUMBA_NUM_THREADS=2 OMP_WAIT_POLICY=ACTIVE python benchmarks/md_threads.py --integrator nve
    NUMBA_NUM_THREADS=2 python benchmarks/md_threads.py --n 40000 --regions
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numba
import numpy as np
from numba import njit, prange

from hybrid.provenance import cpu_name
from md import GaussianIsokinetic, Posch, Simulation, VelocityVerlet, lattice_state

GOAL = 1.7


@njit(parallel=True, cache=True)
def _empty_region(part):
    for c in prange(part.shape[0]):
        part[c] += 1.0


@njit(cache=True)
def _empty_regions(part, reps):
    for _ in range(reps):
        _empty_region(part)


def _timed(fn, reps):
    """Median over 5 rounds of ``reps`` calls: (wall, CPU) microseconds per call."""
    rounds = []
    for _ in range(5):
        w0, c0 = time.perf_counter(), time.process_time()
        for _ in range(reps):
            fn()
        rounds.append((1e6 * (time.perf_counter() - w0) / reps, 1e6 * (time.process_time() - c0) / reps))
    return sorted(rounds)[2]


def regions(st, integ) -> None:
    """Print the empty-region cost, the CPU of an idle wait and the plain step alone on 1 and 2 threads."""
    from hybrid.core.neighbours import cell_plan, prune_half_list
    from md.forces import owner_plan, pair_forces
    from md.integrators import forces_kick_drift, kick_drift
    from md.simulation import skin_list

    numba.set_num_threads(2)
    part = np.zeros(2)
    _empty_regions(part, 10)
    wall, _ = _timed(lambda: _empty_regions(part, 1000), 1)
    c0 = time.process_time()
    for _ in range(25):
        _empty_region(part)
        time.sleep(0.02)
    idle = 1e6 * (time.process_time() - c0) / 25
    print(f"  empty parallel region (2 threads): {wall / 1000:.1f} us; CPU of one region + 20 ms idle: "
          f"{idle:.0f} us")
    pot, box = Posch(), st.box
    x, v, m = st.x.copy(), st.v.copy(), st.m
    minv = 1.0 / m
    plan = cell_plan(box.lengths, box.periodic, pot.r_cut + 0.3)
    outer = skin_list(x, box.lengths, box.periodic, pot.r_cut + 0.3, plan, np.zeros(0, np.int8), 1)
    start, jl, im = prune_half_list(x, box.lengths, *outer, pot.r_cut + 0.1, 1)
    owners = owner_plan(start, jl, im, 2)
    f, xb, w = np.zeros_like(x), np.empty_like(x), np.zeros((2, 2))
    fbuf, wbuf = np.zeros((1, 1, 2)), np.zeros((1, 2, 2))
    iso = integ.isokinetic
    k_t = 0.5 * float(np.sum(m[:, None] * v * v))
    h = 1e-12  # a kick and drift this short leave the state as it is (the isokinetic kick needs h > 0)

    def one():
        pair_forces(pot.kind, pot.params, x, box.lengths, start, jl, im, outer[3], f, w, fbuf, wbuf, False)
        kick_drift(iso, v, f, m, minv, h, k_t, x, h, x, 1)

    def two():
        forces_kick_drift(iso, pot.kind, pot.params, x, box.lengths, start, jl, im, outer[3], owners, f, v, m,
                          minv, h, k_t, xb, h, x)

    reps = max(5, 4_000_000 // st.n)
    numba.set_num_threads(1)
    one()
    w1, c1 = _timed(one, reps)
    numba.set_num_threads(2)
    two()
    w2, c2 = _timed(two, reps)
    print(f"  plain step alone, fixed list ({start[-1]} pairs, {int(owners[4].sum())} across the border): "
          f"1T {w1:.0f} us (CPU {c1:.0f}), 2T one region {w2:.0f} us (CPU {c2:.0f}); 2T/1T {w1 / w2:.2f}")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=40_000, help="atoms (default 40000)")
    ap.add_argument("--steps", type=int, default=200, help="steps per timed run")
    ap.add_argument("--repeats", type=int, default=5, help="timed runs of each")
    ap.add_argument("--integrator", choices=["isokinetic", "nve"], default="isokinetic")
    ap.add_argument("--regions", action="store_true", help="also time an empty region and the plain step alone")
    args = ap.parse_args(argv)
    if numba.config.NUMBA_NUM_THREADS < 2:
        ap.error("NUMBA_NUM_THREADS: must be >= 2 for this benchmark")
    for name in ("n", "steps", "repeats"):
        if getattr(args, name) < 1:
            ap.error(f"{name}: must be >= 1, got {getattr(args, name)}")
    integ = GaussianIsokinetic(0.002) if args.integrator == "isokinetic" else VelocityVerlet(0.002)
    st = lattice_state(args.n, 1.0, 1.0, seed=1)
    Simulation(st, Posch(), GaussianIsokinetic(0.002), skin=0.3, threads=1).run(500, sample_every=100)
    sims = {t: Simulation(st.copy(), Posch(), integ, skin=0.3, threads=t) for t in (1, 2)}
    for s in sims.values():
        s.run(100, sample_every=100)  # compile, warm caches
    load = os.getloadavg()
    print(f"MD Posch fluid 2D N = {args.n}, {args.integrator}, {args.steps} steps per run; {cpu_name()}, "
          f"{os.cpu_count()} CPUs, OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')} GOMP_SPINCOUNT={os.environ.get('GOMP_SPINCOUNT')}, "
          f"threading layer "
          f"{numba.threading_layer()}, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    if args.regions:
        regions(sims[1].state.copy(), integ)
    ratios = []
    for r in range(args.repeats):
        wall, cpu = {}, {}
        for t in (1, 2):
            w0, c0 = time.perf_counter(), time.process_time()
            sims[t].run(args.steps, sample_every=100)
            wall[t], cpu[t] = time.perf_counter() - w0, time.process_time() - c0
        ratios.append(wall[1] / wall[2])
        print(f"  repeat {r}: 1T wall {wall[1]:.3f} s CPU {cpu[1]:.3f} s; 2T wall {wall[2]:.3f} s CPU "
              f"{cpu[2]:.3f} s ({cpu[2] / cpu[1]:.2f}x the 1T CPU, CPU/(2 wall) {cpu[2] / (2 * wall[2]):.2f}); "
              f"2T/1T {ratios[-1]:.2f}", flush=True)
    s1 = sims[1]
    steps = s1.state.step
    per = (2 if args.integrator == "isokinetic" else 1) + 3 * s1.prunes / steps + 4 * s1.rebuilds / steps
    print(f"  list events per step: rebuilds {s1.rebuilds / steps:.3f}, prunings {s1.prunes / steps:.3f}; "
          f"about {per:.1f} parallel regions per 2T step (plain step {2 if args.integrator == 'isokinetic' else 1}, "
          f"a pruning 3 more, a rebuild 4 more)")
    load = os.getloadavg()
    print(f"  2T/1T median {statistics.median(ratios):.2f} [{min(ratios):.2f} .. {max(ratios):.2f}] "
          f"(goal >= {GOAL}); load average at end {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


if __name__ == "__main__":
    main()
