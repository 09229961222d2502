"""MD on 1 and 2 threads, taking turns: wall clock and this process's CPU time per run.

The Posch fluid benchmark of ``md_throughput.py`` (2D, rho = 1, kT = 1, dt = 0.002, skin 0.3),
NVE or isokinetic, N atoms.  Both simulations are set up and compiled first; then each repeat
runs ``--steps`` steps on 1 thread and on 2.  Printed per repeat: wall and CPU seconds of each,
the 2T/1T speed ratio (goal of issue 12: >= 1.7 at N = 4e4 and 1e5) and the 2-thread run's
CPU / (2 x wall).  The CPU figures separate the two ways threads lose: CPU spent beyond the
1-thread run's is overhead (spinning, sleeping and waking, the pairs across chunk borders);
wall time beyond CPU / 2 is waiting (a serial part, or on a loaded machine a descheduled
sibling at a barrier).  ``OMP_WAIT_POLICY`` (``PASSIVE`` unless set, see ``hybrid/__init__``)
and the load averages are printed.  Example::

    NUMBA_NUM_THREADS=2 python benchmarks/md_threads.py --n 40000 --steps 200 --repeats 5
    NUMBA_NUM_THREADS=2 OMP_WAIT_POLICY=ACTIVE python benchmarks/md_threads.py --integrator nve
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numba

from hybrid.provenance import cpu_name
from md import GaussianIsokinetic, Posch, Simulation, VelocityVerlet, lattice_state

GOAL = 1.7


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=40_000, help="atoms (default 40000)")
    ap.add_argument("--steps", type=int, default=200, help="steps per timed run")
    ap.add_argument("--repeats", type=int, default=5, help="timed runs of each")
    ap.add_argument("--integrator", choices=["isokinetic", "nve"], default="isokinetic")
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
          f"{os.cpu_count()} CPUs, OMP_WAIT_POLICY={os.environ.get('OMP_WAIT_POLICY')}, threading layer "
          f"{numba.threading_layer()}, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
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
    load = os.getloadavg()
    print(f"  2T/1T median {statistics.median(ratios):.2f} [{min(ratios):.2f} .. {max(ratios):.2f}] "
          f"(goal >= {GOAL}); load average at end {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


if __name__ == "__main__":
    main()
