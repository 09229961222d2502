"""Where an SPH RK4 step's time goes, one thread against two in one process (issue 12).

The fluid of ``benchmarks/sph_throughput.py`` (jittered lattice, Lucy weight function, about 20
neighbours within dr), ideal gas and Navier-Stokes-Fourier, N = 10^5 by default.  Each named
kernel or method of :mod:`sph.system` and the stage arithmetic of :mod:`hybrid.core.rk4` is
wrapped by a timer; a round is one RK4 step (four right-hand sides) on one thread, then one on
two, so load changes hit both alike.  The table gives, per part, microseconds per RK4 step (the
mean over ``--rounds``, so that a list build counts with its share) on 1 and 2 threads and their
ratio; the parts are disjoint (a part called inside another is not counted twice), "Python and
the rest" is the whole step less the parts (the right-hand side's numpy and Python glue), and the
whole step is also given as its median and as the median of each round's ratio (its two steps
taken back to back, the figure least moved by load that changes from second to second).  One list
build (cell sort, half list, per-thread buffers; the fastest of 3) is timed apart, after the rounds.  Names absent from the source tree being run are
skipped, so the same script profiles an older revision (``PYTHONPATH=<its tree>``).  Example::

    NUMBA_NUM_THREADS=2 python benchmarks/sph_passes.py --n 100000 --rounds 11

``python benchmarks/sph_throughput.py --profile`` prints the same table after its own figures.
"""

from __future__ import annotations

import argparse
import functools
import os
import statistics
import sys
import time
from pathlib import Path

import numba

sys.path.insert(0, str(Path(__file__).resolve().parent))

import hybrid.core.rk4 as rk4  # noqa: E402
import sph.system as system  # noqa: E402
from sph import Transport  # noqa: E402

#: (label, functions of sph.system timed under it); the parts of one RK4 step, disjoint.
PARTS = (
    ("list build: cell sort", ("bin_particles",)),
    ("list build: half list", ("build_half_list",)),
    ("list build: buffers", ("pair_buffers",)),
    ("gather into cell order", ("gather_state",)),
    ("density pass", ("summation_density_work", "summation_density_split", "summation_density")),
    ("compaction (on access)", ("compact_split",)),
    ("material (EOS, numpy)", ("SPHSystem._material",)),
    ("stress", ("stress_over_rho2",)),
    ("momentum/energy pass", ("momentum_energy_work", "momentum_energy_split", "momentum_energy")),
    ("rates back (scatter)", ("scatter_rates", "scatter_rates_parts")),
    ("RK4 stage arithmetic", ("rk4._stage", "rk4._final")),
    ("wrap into the box", ("SPHSystem.wrap",)),
)


def instrument(times: dict) -> None:
    """Wrap the functions of :data:`PARTS` (those present) so that each call adds its time to
    ``times[label]``; a call inside another timed call is not counted again (disjoint parts)."""
    depth = [0]

    def timed(f, label):
        @functools.wraps(f)
        def g(*a, **k):
            if depth[0]:
                return f(*a, **k)
            depth[0] += 1
            t0 = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                times[label] = times.get(label, 0.0) + time.perf_counter() - t0
                depth[0] -= 1
        return g

    for label, names in PARTS:
        for name in names:
            if name.startswith("SPHSystem."):
                setattr(system.SPHSystem, name[10:], timed(getattr(system.SPHSystem, name[10:]), label))
            elif name.startswith("rk4."):
                setattr(rk4, name[4:], timed(getattr(rk4, name[4:]), label))
            elif hasattr(system, name):
                setattr(system, name, timed(getattr(system, name), label))


def profile(n: int = 100_000, rounds: int = 11, out=print) -> dict:
    """The table of the module docstring for N = ``n`` (needs numba's threads >= 2); returns
    ``{(case, part, threads): microseconds per step}``."""
    from sph_throughput import DT, configuration, fluid_system
    times: dict = {}
    instrument(times)
    x, v, box = configuration(n)
    load = os.getloadavg()
    out(f"where the time goes, N = {x.shape[0]}, {rounds} rounds (1 then 2 threads), load average "
        f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at start; {os.cpu_count()} CPUs")
    table = {}
    for label, transport in (("ideal gas", Transport()), ("Navier-Stokes-Fourier", Transport(0.1, 0.1, 0.1))):
        runs = {}
        for threads in (1, 2):
            numba.set_num_threads(threads)
            s, y = fluid_system(x, v, box, transport)
            y = rk4.rk4_step(s.rhs, 0.0, y, DT)  # compilation, list, buffers
            s.wrap(y)
            runs[threads] = [s, y, s.rebuilds]
        res: dict = {}
        for _ in range(rounds):
            for threads in (1, 2):
                numba.set_num_threads(threads)
                s, y, _ = runs[threads]
                times.clear()
                t0 = time.perf_counter()
                y = rk4.rk4_step(s.rhs, 0.0, y, DT)
                s.wrap(y)
                whole = time.perf_counter() - t0
                runs[threads][1] = y
                res.setdefault(("whole step", threads), []).append(whole)
                for k, t in times.items():
                    res.setdefault((k, threads), []).append(t)
                res.setdefault(("Python and the rest", threads), []).append(whole - sum(times.values()))
        builds = {t: runs[t][0].rebuilds - runs[t][2] for t in (1, 2)}
        out(f"{label}: us per RK4 step, 1T / 2T (list builds in the timed steps: {builds[1]} / {builds[2]})")
        for k in [p for p, _ in PARTS] + ["Python and the rest", "whole step"]:
            a, b = (sum(res.get((k, t), [])) / rounds * 1e6 for t in (1, 2))
            if a == b == 0.0:
                continue
            table[(label, k, 1)], table[(label, k, 2)] = a, b
            ratio = f"{a / b:5.2f}" if b > 0 else "    -"
            out(f"  {k:26s} {a:9.0f} {b:9.0f}   1T/2T {ratio}")
        one = {}
        for threads in (1, 2):  # one list build (cell sort, list, its buffers) at the state reached, 3 tries
            numba.set_num_threads(threads)
            s = runs[threads][0]
            xb = s._x_build.copy()
            tries = []
            for _ in range(3):
                t0 = time.perf_counter()
                s._build(xb)
                s._pair_work()
                tries.append(time.perf_counter() - t0)
            one[threads] = min(tries) * 1e6
        out(f"  {'one list build (min of 3)':26s} {one[1]:9.0f} {one[2]:9.0f}   1T/2T "
            f"{one[1] / one[2]:5.2f}")
        a, b = (statistics.median(res[("whole step", t)]) * 1e6 for t in (1, 2))
        out(f"  {'whole step, median':26s} {a:9.0f} {b:9.0f}   1T/2T {a / b:5.2f}")
        r = sorted(p / q for p, q in zip(res[("whole step", 1)], res[("whole step", 2)]))
        table[(label, "ratio", 0)] = statistics.median(r)
        out(f"  1T/2T of each round (the two steps taken back to back): median {statistics.median(r):.2f} "
            f"[{r[0]:.2f} .. {r[-1]:.2f}]")
    load = os.getloadavg()
    out(f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at end")
    return table


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--rounds", type=int, default=11)
    args = ap.parse_args(argv)
    if numba.config.NUMBA_NUM_THREADS < 2:
        ap.error("needs NUMBA_NUM_THREADS >= 2")
    profile(args.n, args.rounds)


if __name__ == "__main__":
    main()
