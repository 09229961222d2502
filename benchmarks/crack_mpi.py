"""The full-MD crack strip in LAMMPS under MPI against the native engine: speed and memory.

System: the strip of ``hybrid demo crack`` (Holian-Ravelo spline, kT = 0.01, dt = 0.005)
with about ``--atoms`` atoms at aspect L = 4 h, seed crack L/4, in its loading phase:
grips pulled apart at rate 1e-4, Langevin bath layers next to them, the interior NVE
(:func:`hybrid.crack.loading_simulation`; LAMMPS: :func:`hybrid.crack.lammps_strip` +
:func:`hybrid.crack.lammps_loading`, ``pair_style table``, the native bath and grip ledger
inside LAMMPS's steps).  Configurations, each in its own process(es), one after another
in one run of this script:

* native, 1 and 2 threads (``NUMBA_NUM_THREADS``, ``Simulation(threads=T)``);
* LAMMPS, 1 and 2 MPI ranks (``mpirun -np K`` from this interpreter's directory).

Each is timed over ``--steps`` steps after a warm-up of 20 steps on the same strip (numba
compilation, LAMMPS setup), by the wall clock.  Memory: the rise of the peak resident set
(``ru_maxrss``, summed over the ranks) from after a warm-up on a tiny strip to after the
timed run, per atom.  Printed: atom-steps per second, the ratio to native at 1 thread,
bytes per atom; ``--json`` adds one JSON line per size.  On a shared machine the figures
move with the load, which is printed at start and end.  Example::

    python benchmarks/crack_mpi.py                       # 1e5 and 1e6 atoms
    python benchmarks/crack_mpi.py --atoms 2e4 --steps 100
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from hybrid.lammps.parallel import collective

ROOT = Path(__file__).resolve().parents[1]
MPIRUN = Path(sys.executable).with_name("mpirun")
CONFIGS = (("native", 1), ("native", 2), ("lammps", 1), ("lammps", 2))


def strip_params(atoms: float):
    """Crack settings whose strip holds about ``atoms`` atoms (L = 4 h, a0 = L / 4)."""
    from hybrid.crack import CrackParams

    a = 2 ** (1 / 6)
    h = float(np.sqrt(float(atoms) * a * a * np.sqrt(3) / 2 / 4))
    return CrackParams(height=h, length=4 * h, crack_length=h, strain_rate=1e-4, seeds=1, engine="lammps")


def peak_rss() -> float:
    """Peak resident set of this process so far [bytes] (Linux: ru_maxrss in KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024.0


def _strip(p):
    from hybrid.crack import _initial_state, build_strip, material

    strip = build_strip(p, material(p)["a"])
    st, grips, rng = _initial_state(p, strip, 0)
    return strip, st, rng


def native(p, steps: int, threads: int) -> dict:
    """Seconds per step of the native loading phase and the memory it added."""
    from hybrid.crack import loading_simulation

    small = strip_params(2000)
    strip, st, _ = _strip(small)
    loading_simulation(small, strip, st, 0.0, 1, threads=threads).run(20)
    base = peak_rss()
    strip, st, _ = _strip(p)
    sim = loading_simulation(p, strip, st, 0.05, 1, threads=threads)
    sim.run(20)
    t0 = time.perf_counter()
    sim.run(steps)
    seconds = time.perf_counter() - t0
    return {"n": st.n, "seconds": seconds, "memory": peak_rss() - base}


@collective
def lammps(p, steps: int) -> dict | None:
    """Seconds per step of the LAMMPS loading phase and the memory it added, summed over the
    ranks (collective: every rank runs it, rank 0 gets the answer)."""
    from hybrid.crack import lammps_loading, lammps_strip
    from hybrid.lammps.parallel import allreduce_sum, world

    def timed(p, steps):
        strip, st, rng = _strip(p)
        lmp, hook = lammps_strip(p, strip, st, np.random.default_rng([1, world().rank]))
        try:
            lammps_loading(lmp, hook, strip)
            lmp.command("run 20 post no")
            allreduce_sum(0.0)  # every rank at the start line
            t0 = time.perf_counter()
            lmp.command(f"run {steps} post no")
            allreduce_sum(0.0)
            hook.check()
            return st.n, time.perf_counter() - t0
        finally:
            lmp.close()

    timed(strip_params(2000), 20)
    base = allreduce_sum(peak_rss())
    n, seconds = timed(p, steps)
    memory = allreduce_sum(peak_rss()) - base
    return {"n": n, "seconds": seconds, "memory": memory} if world().root else None


def measure(engine: str, workers: int, atoms: float, steps: int) -> dict:
    """One configuration in its own process(es); returns its JSON line."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p),
               NUMBA_NUM_THREADS=str(workers if engine == "native" else 1))
    cmd = [sys.executable, __file__, "--one", engine, "--workers", str(workers), "--atoms", str(atoms),
           "--steps", str(steps)]
    if engine == "lammps":
        cmd = [str(MPIRUN), "-np", str(workers)] + cmd
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode:
        raise RuntimeError(f"{engine} x{workers}: {proc.stderr[-1500:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def one(args) -> None:
    """``--one``: this process (rank 0 of an MPI run) measures one configuration and prints it."""
    p = strip_params(args.atoms)
    if args.one == "native":
        print(json.dumps(native(p, args.steps, args.workers)))
        return
    from hybrid.lammps.parallel import run_as_root

    res = run_as_root(lammps, p, args.steps)
    if isinstance(res, dict):
        print(json.dumps(res))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--atoms", type=float, nargs="+", default=[1e5, 1e6], help="strip sizes (default 1e5 1e6)")
    ap.add_argument("--steps", type=int, default=200, help="timed steps per configuration (default 200)")
    ap.add_argument("--json", action="store_true", help="also print one JSON line per size")
    ap.add_argument("--one", choices=("native", "lammps"), help=argparse.SUPPRESS)
    ap.add_argument("--workers", type=int, default=1, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        args.atoms = args.atoms[0]
        one(args)
        return
    print(f"load average at start: {os.getloadavg()}; {os.cpu_count()} cores")
    print(f"{'atoms':>9s} {'engine':>8s} {'x':>2s} {'steps/s':>9s} {'atom-steps/s':>13s} "
          f"{'vs native 1':>11s} {'bytes/atom':>10s}")
    for atoms in args.atoms:
        rows = {}
        for engine, workers in CONFIGS:
            r = measure(engine, workers, atoms, args.steps)
            rows[f"{engine}_{workers}"] = r
            rate = args.steps / r["seconds"]
            ref = rows["native_1"]
            print(f"{r['n']:9d} {engine:>8s} {workers:2d} {rate:9.2f} {rate * r['n']:13.3g} "
                  f"{ref['seconds'] / r['seconds']:11.2f} {r['memory'] / r['n']:10.0f}", flush=True)
        if args.json:
            print(json.dumps({"atoms": atoms, "steps": args.steps, **rows}))
    print(f"load average at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
