"""Where an SPH RK4 step's time goes, one thread against two in one process (issue 12).

The fluid of ``benchmarks/sph_throughput.py`` (jittered lattice, Lucy weight function, about 20
neighbours within dr), ideal gas and Navier-Stokes-Fourier, N = 10^5 by default.  Each named
kernel or method of :mod:`sph.system` is wrapped by a timer; a round is one RK4 step (four
right-hand sides) on one thread, then one on two, so load changes hit both alike; the table
gives the medians over ``--rounds`` in ms per step and their 1T/2T ratio.  Names absent from
the source tree being run are skipped, so the same script profiles an older revision
(``PYTHONPATH=<its tree>``).  Example::

    NUMBA_NUM_THREADS=2 python benchmarks/sph_passes.py --n 100000 --rounds 11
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
from sph_throughput import DT, configuration, fluid_system  # noqa: E402

KERNELS = ("summation_density_work", "summation_density_split", "summation_density", "compact_split",
           "momentum_energy_work", "momentum_energy_split", "momentum_energy",
           "gather_state", "scatter_rates", "stress_over_rho2", "max_displacement2", "bin_particles",
           "build_half_list", "pair_viscosity")
METHODS = ("_frame", "_material", "rhs")


def instrument(times: dict) -> None:
    """Wrap the kernels and methods above (those present) so that each call adds its time to ``times``."""
    def timed(f, label):
        @functools.wraps(f)
        def g(*a, **k):
            t0 = time.perf_counter()
            try:
                return f(*a, **k)
            finally:
                times[label] = times.get(label, 0.0) + time.perf_counter() - t0
        return g
    for name in KERNELS:
        if hasattr(system, name):
            setattr(system, name, timed(getattr(system, name), name))
    for name in METHODS:
        setattr(system.SPHSystem, name, timed(getattr(system.SPHSystem, name), "SPHSystem." + name))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--rounds", type=int, default=11)
    args = ap.parse_args(argv)
    if numba.config.NUMBA_NUM_THREADS < 2:
        ap.error("needs NUMBA_NUM_THREADS >= 2")
    times: dict = {}
    instrument(times)
    x, v, box = configuration(args.n)
    print(f"load average {' '.join(f'{a:.2f}' for a in os.getloadavg())} at start; {os.cpu_count()} CPUs")
    for label, transport in (("ideal gas", Transport()), ("Navier-Stokes-Fourier", Transport(0.1, 0.1, 0.1))):
        runs = {}
        for threads in (1, 2):
            numba.set_num_threads(threads)
            s, y = fluid_system(x, v, box, transport)
            y = rk4.rk4_step(s.rhs, 0.0, y, DT)  # compilation, list, buffers
            s.wrap(y)
            runs[threads] = [s, y]
        res: dict = {}
        for _ in range(args.rounds):
            for threads in (1, 2):
                numba.set_num_threads(threads)
                s, y = runs[threads]
                times.clear()
                t0 = time.perf_counter()
                y = rk4.rk4_step(s.rhs, 0.0, y, DT)
                s.wrap(y)
                times["whole step"] = time.perf_counter() - t0
                runs[threads][1] = y
                for k, t in times.items():
                    res.setdefault((k, threads), []).append(t)
        print(f"{label}, N = {x.shape[0]}: ms per RK4 step, median of {args.rounds} rounds")
        for k in sorted({k for k, _ in res}):
            a, b = (statistics.median(res[(k, t)]) * 1e3 if (k, t) in res else float("nan") for t in (1, 2))
            print(f"  {k:24s} 1T {a:8.2f}  2T {b:8.2f}  1T/2T {a / b:5.2f}")
    print(f"load average {' '.join(f'{a:.2f}' for a in os.getloadavg())} at end")


if __name__ == "__main__":
    main()
