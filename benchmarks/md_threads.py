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
asleep), and the plain NVE step alone on one fixed list (no list work, no sample), 1 thread
against three 2-thread variants, each timed from compiled loops in 9 rounds right after the
1-thread step: the engine's step, one parallel region per step
(:func:`md.integrators.forces_kick_drift`); the two halves of the rows stepped in one region for
all steps with no barrier (the bound of a region that spans many steps), and the same with a
spinning barrier after every step (a prototype of such a region), also with the engine's own step
kernels (owned forces, positions into the other array) and with those but positions drifted in
place; and each thread a whole
step on its own copy of the system (what two threads give independent work in one process;
the same work as two processes, ``md_throughput.py --ceiling``).  Example::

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
from numba import njit, prange, types

from hybrid.provenance import cpu_name
from md import GaussianIsokinetic, Posch, Simulation, VelocityVerlet, lattice_state
from md.forces import accumulate_pairs, owned_forces, owner_plan
from md.integrators import _kick_drift_range, forces_kick_drift

GOAL = 1.7


@njit(parallel=True, cache=True)
def _empty_region(part):
    for c in prange(part.shape[0]):
        part[c] += 1.0


@njit(cache=True)
def _empty_regions(part, reps):
    for _ in range(reps):
        _empty_region(part)


@njit(cache=True)
def _plain_rows(kind, params, x, lengths, start, jlist, image, shifts, rows, f, v, minv, i0, i1):
    """Rows ``[i0, i1)`` of a 1-thread plain NVE step of zero length: forces (these rows of ``f``
    zeroed, the pairs of these rows added) and the kick and drift of these rows (``h = 1e-12``: the
    state stays).  Two threads on the two halves race only on the partners across the border."""
    f[i0:i1, :] = 0.0
    accumulate_pairs(kind, params, x, lengths, start, jlist, image, shifts, rows, i0, i1, f, f[:0, :0], False)
    _kick_drift_range(1.0, 1e-12, v, f, minv, x, 1e-12, x, i0, i1, x)


@njit(cache=True)
def _plain_1t(kind, params, x, lengths, start, jlist, image, shifts, rows, f, v, minv, reps):
    for _ in range(reps):
        _plain_rows(kind, params, x[0], lengths, start[0], jlist[0], image[0], shifts, rows[0], f[0], v[0],
                    minv, 0, x.shape[1])


@njit(parallel=True, cache=True)
def _plain_2t(kind, params, x, lengths, start, jlist, image, shifts, rows, f, v, minv, reps, private):
    """Two threads in one region for all ``reps`` steps, no barrier: ``private``, each a whole step
    on its own copy ``[c]`` of the system; else the two halves of the rows of copy 0."""
    n = x.shape[1]
    for c in prange(2):
        k = np.int64(c) * private
        i0 = 0 if private == 1 else n * np.int64(c) // 2
        i1 = n if private == 1 else n * (np.int64(c) + 1) // 2
        for _ in range(reps):
            _plain_rows(kind, params, x[k], lengths, start[k], jlist[k], image[k], shifts, rows[k], f[k], v[k],
                        minv, i0, i1)


_yield = types.ExternalFunction("sched_yield", types.int32())  # C's sched_yield, linked by name


@njit(cache=True)
def _barrier(flag, c, other, count):
    """Thread ``c`` publishes ``count`` in ``flag[c]`` and yields until ``flag[other]`` has reached it
    (or ``flag[2]`` is set: after 10^8 yields it gives up and sets it)."""
    _yield()
    flag[c] = count
    spins = 0
    while flag[other] < count and flag[2] == 0:
        _yield()
        spins += 1
        if spins > 100_000_000:
            flag[2] = 1


@njit(parallel=True, cache=True)
def _plain_2t_barrier(kind, params, x, lengths, start, jlist, image, shifts, rows, f, v, minv, reps, flag):
    """The two halves of copy 0's rows in one region for all ``reps`` steps, with a spinning barrier
    after each step: thread ``c`` publishes its step count in ``flag[c]`` (one writer each) and spins
    until the other's count has caught up, calling ``sched_yield`` (so that a descheduled sibling can
    run).  The external call is opaque to the compiler, so the flags are read from memory each time
    and stores are not moved across it; x86 keeps stores in order.  A prototype of a region spanning
    many steps; it gives up (``flag[2] = 1``) after 10^8 yields, which only a team of fewer than two
    threads would reach."""
    n = x.shape[1]
    for c in prange(2):
        i0, i1 = n * np.int64(c) // 2, n * (np.int64(c) + 1) // 2
        other = 1 - np.int64(c)
        for r in range(reps):
            _plain_rows(kind, params, x[0], lengths, start[0], jlist[0], image[0], shifts, rows[0], f[0], v[0],
                        minv, i0, i1)
            _barrier(flag, c, other, r + 1)


@njit(parallel=True, cache=True)
def _engine_2t_barrier(kind, params, x, lengths, start, jlist, image, shifts, rows, owners, f, v, minv, xb,
                       reps, flag, flip):
    """The engine's plain-step kernels (:func:`md.forces.owned_forces`, then the kick and drift from
    one position array into the other, flipped each step) in one region for all ``reps`` steps, with
    the spinning barrier of :func:`_plain_2t_barrier` after every step.  ``flip = 0``: positions
    drift in place instead (racing with the other thread's reads across the border: timing only)."""
    bounds = owners[0]
    for c in prange(2):
        i0, i1 = bounds[c], bounds[c + 1]
        other = 1 - np.int64(c)
        for r in range(reps):
            src, dst = (x, xb) if r % 2 == 0 or flip == 0 else (xb, x)
            if flip == 0:
                dst = src
            owned_forces(kind, params, src, lengths, start, jlist, image, shifts, rows, owners, c, f)
            _kick_drift_range(1.0, 1e-12, v, f, minv, src, 1e-12, src, i0, i1, dst)
            _barrier(flag, c, other, r + 1)


@njit(cache=True)
def _engine_2t(kind, params, x, lengths, start, jlist, image, shifts, rows, owners, f, v, m, minv, xb, reps):
    for _ in range(reps):
        forces_kick_drift(False, kind, params, x, lengths, start, jlist, image, shifts, rows, owners, f, v, m,
                          minv, 1e-12, 1.0, xb, 1e-12, x)


def regions(st) -> None:
    """Print the empty-region cost, the CPU of an idle wait, and the plain NVE step alone on 1 and 2
    threads in 9 rounds, each 2-thread variant against the 1-thread step timed just before it."""
    from hybrid.core.neighbours import bin_particles, cell_plan, pair_rows, prune_half_list
    from md.simulation import skin_list

    numba.set_num_threads(2)
    part = np.zeros(2)
    _empty_regions(part, 10)
    w0 = time.perf_counter()
    _empty_regions(part, 2000)
    wall = (time.perf_counter() - w0) / 2000
    c0 = time.process_time()
    for _ in range(25):
        _empty_region(part)
        time.sleep(0.02)
    idle = 1e6 * (time.process_time() - c0) / 25
    print(f"  empty parallel region (2 threads): {1e6 * wall:.1f} us; CPU of one region + 20 ms idle: "
          f"{idle:.0f} us")
    pot, box = Posch(), st.box
    r_list = pot.r_cut + 0.3
    plan = cell_plan(box.lengths, box.periodic, r_list)
    x = st.x[bin_particles(st.x, box.lengths, plan[0])[2]]  # cell order, as in a run
    outer = skin_list(x, box.lengths, box.periodic, r_list, plan, np.zeros(0, np.int8), 1)
    start, jl, im = prune_half_list(x, box.lengths, *outer, pot.r_cut + 0.1, 1)
    two = lambda a: np.stack([a, a.copy()])
    rows = pair_rows(start)
    X, S, J, I, R, V = two(x), two(start), two(jl), two(im), two(rows), two(st.v.copy())
    F = np.zeros_like(X)
    minv = 1.0 / st.m
    owners = owner_plan(start, jl, im, 2)
    args = (pot.kind, pot.params, X, box.lengths, S, J, I, outer[3], R, F, V, minv)
    eargs = (pot.kind, pot.params, X[0], box.lengths, start, jl, im, outer[3], rows, owners, F[0], V[0], st.m, minv,
             np.empty_like(x))
    reps = max(5, 4_000_000 // st.n)
    _plain_1t(*args, 1)
    _plain_2t(*args, 1, 0)
    _plain_2t(*args, 1, 1)
    _engine_2t(*eargs, 1)
    flag = np.zeros(3, np.int64)
    _plain_2t_barrier(*args, 1, flag)
    xb = x.copy()
    bargs = (pot.kind, pot.params, X[0], box.lengths, start, jl, im, outer[3], rows, owners, F[0], V[0], minv, xb)
    _engine_2t_barrier(*bargs, 1, flag, 1)
    _engine_2t_barrier(*bargs, 1, flag, 0)
    variants = {  # name: (the 2-thread run, its work over the 1-thread step's)
        "engine": (lambda: _engine_2t(*eargs, reps), 1.0),
        "engine_barrier": (lambda: _engine_2t_barrier(*bargs, reps, flag, 1), 1.0),
        "in_place": (lambda: _engine_2t_barrier(*bargs, reps, flag, 0), 1.0),
        "halves": (lambda: _plain_2t(*args, reps, 0), 1.0),
        "barrier": (lambda: _plain_2t_barrier(*args, reps, flag), 1.0),
        "private": (lambda: _plain_2t(*args, reps, 1), 2.0)}
    ratios = {name: [] for name in variants}
    for _ in range(9):
        w0 = time.perf_counter()
        _plain_1t(*args, reps)
        t1 = time.perf_counter() - w0
        for name, (run, work) in variants.items():
            flag[:] = 0
            w0 = time.perf_counter()
            run()
            ratios[name].append(work * t1 / (time.perf_counter() - w0))
            if flag[2]:
                raise RuntimeError(f"{name}: the spinning barrier gave up: fewer than two threads ran the region")
    print(f"  plain NVE step alone, fixed list ({start[-1]} pairs, {int(owners[4].sum())} across the border), "
          f"1T {1e6 * t1 / reps:.0f} us in the last round; 2T/1T median [min .. max] over 9 rounds:")
    labels = {"engine": "the engine's step, one region per step (forces_kick_drift)",
              "engine_barrier": "the engine's step kernels, all steps in one region, spinning barrier",
              "in_place": "the same, positions drifted in place (no second position array)",
              "halves": "halves of the rows, all steps in one region, no barrier",
              "barrier": "halves of the rows, all steps in one region, a spinning barrier per step",
              "private": "each thread a whole step on its own copy, one region (throughput)"}
    for name, label in labels.items():
        r = ratios[name]
        print(f"    {label:68s} {statistics.median(r):.2f} [{min(r):.2f} .. {max(r):.2f}]")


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
        regions(sims[1].state.copy())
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
