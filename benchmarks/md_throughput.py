"""MD throughput, native engine vs LAMMPS: atom-steps per second on the same system.

System: the Posch fluid in 2D at rho = 1, kT = 1, Gaussian isokinetic dynamics with
dt = 0.002, for N = 1,600, 10,000 and 40,000 (the jittered triangular lattice of
``md.lattice_state``, melted by 500 native steps so that every engine starts from the
same fluid configuration).  Engines, each measured on the same configuration:

* native, 1 thread and 2 threads (``md.Simulation``, numba);
* LAMMPS, 1 thread, ``pair_style lepton`` with the exact Posch expression;
* LAMMPS, 1 thread, ``pair_style table linear 2000`` (grid uniform in r^2; its largest
  pair-force error against the exact force is printed).

Neighbour policy, the same for both: Verlet list with skin 0.3 sigma (list cutoff 1.3),
rebuilt as soon as an atom has moved more than skin/2 since the last build (native:
``Simulation(skin=0.3)``; LAMMPS: ``neighbor 0.3 bin``, ``neigh_modify every 1 delay 0
check yes``, LAMMPS's default atom sorting).  LAMMPS: ``fix nvk`` + ``fix enforce2d``,
no thermo output during the timed runs; native: samples every 100 steps.

Each figure is the median over ``--repeats`` timed runs of ``steps`` steps after a
warm-up run (numba compilation, LAMMPS setup); the four engines take turns within
each repeat so that load changes on a shared machine hit them alike.  Example::

    python benchmarks/md_throughput.py                      # N = 1600 10000 40000
    python benchmarks/md_throughput.py --n 10000 --steps 2000 --repeats 5

Reference figures measured before the native engine existed: LAMMPS single thread at
N = 10,000 reached about 1.1e7 atom-steps/s with lepton and 1.7e7 with the table.

``--potential holian-lj`` (or ``lj``) measures the cohesive crystal instead: the perfect
triangular crystal (spacing 2^(1/6) sigma) with Maxwell velocities at kT = 0.01, NVE
(velocity Verlet, dt = 0.005; LAMMPS ``fix nve``), N = 10,000 and 100,000 by default,
native 1 thread against LAMMPS 1 thread with ``pair_style table`` of the same potential
(linear, 2000 points in r^2) and ``pair_style lj/cut`` at the same cutoff (a plain LJ of
that range: a speed reference, not the same forces), same skin and rebuild rule.  The
goals printed beside the ratios are those of issue 11: native >= 1.5x the table and
>= 1.0x lj/cut.  Example::

    python benchmarks/md_throughput.py --potential holian-lj --steps 200 --repeats 3
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numba

from hybrid.lammps import lammps_version
from hybrid.lammps.md import SKIN, TABLE_POINTS, build_lammps, start_isokinetic, table_force_error
from hybrid.provenance import cpu_name
from md import GaussianIsokinetic, LennardJones, Posch, Simulation, VelocityVerlet, lattice_state
from md import make_potential

RHO, KT, DT = 1.0, 1.0, 0.002
SAMPLE_EVERY = 100
#: The cohesive crystal: spacing 2^(1/6) sigma, kT = 0.01, NVE time step.
A_CRYSTAL, KT_CRYSTAL, DT_CRYSTAL = 2.0 ** (1.0 / 6.0), 0.01, 0.005
#: Goals of issue 11 for the cohesive crystal: native / LAMMPS table and native / lj/cut.
GOALS = {"table": 1.5, "lj/cut": 1.0}


def fluid_state(n: int, seed: int = 1):
    """The benchmark configuration: lattice at rho = 1, kT = 1, melted by 500 native steps."""
    st = lattice_state(n, RHO, KT, seed=seed)
    Simulation(st, Posch(), GaussianIsokinetic(DT), skin=SKIN).run(500, sample_every=SAMPLE_EVERY)
    st.step, st.t = 0, 0.0
    return st


def native_runner(state, threads: int):
    """A warmed-up native simulation of ``state`` and a function running it ``steps`` steps."""
    sim = Simulation(state.copy(), Posch(), GaussianIsokinetic(DT), skin=SKIN, threads=threads)
    sim.run(SAMPLE_EVERY, sample_every=SAMPLE_EVERY)  # compile / warm caches
    sim.rebuilds = 0
    return sim, lambda steps: sim.run(steps, sample_every=SAMPLE_EVERY)


def lammps_runner(state, style: str):
    """A warmed-up single-thread LAMMPS instance of ``state`` and a function running it."""
    lmp = build_lammps(state, Posch(), style, dt=DT, skin=SKIN, threads=1)
    start_isokinetic(lmp, state, 10 ** 9)
    lmp.command("thermo 0")
    lmp.command(f"run {SAMPLE_EVERY} post no")  # setup, neighbour lists, warm caches
    return lmp, lambda steps: lmp.command(f"run {steps} pre no post no")


def measure(state, steps: int, repeats: int, threads: int) -> tuple[dict, float]:
    """Median atom-steps/s of each engine, and the native list rebuilds per step.

    The engines take turns within each repeat, so that a change in the machine's load
    hits all of them alike (the ratios are the robust figures on a shared machine).
    """
    sim1, native1 = native_runner(state, 1)
    _, native_t = native_runner(state, threads)
    lammps = [lammps_runner(state, style) for style in ("lepton", "table")]
    runs = {"native1": native1, "native_t": native_t, "lepton": lammps[0][1], "table": lammps[1][1]}
    rates = {name: [] for name in runs}
    try:
        for _ in range(repeats):
            for name, run in runs.items():
                t0 = time.perf_counter()
                run(steps)
                rates[name].append(state.n * steps / (time.perf_counter() - t0))
    finally:
        for lmp, _ in lammps:
            lmp.close()
    return ({name: statistics.median(r) for name, r in rates.items()},
            sim1.rebuilds / (steps * repeats))


def crystal_state(n: int, seed: int = 1):
    """The cohesive benchmark configuration: the triangular crystal at kT = 0.01."""
    rho = 2.0 / (3.0 ** 0.5 * A_CRYSTAL ** 2)
    return lattice_state(n, rho, KT_CRYSTAL, seed=seed, jitter=0.0)


def measure_crystal(state, potential, steps: int, repeats: int) -> tuple[dict, float]:
    """Median atom-steps/s of native (1 thread), LAMMPS table and LAMMPS lj/cut; native rebuilds/step."""
    sim = Simulation(state.copy(), potential, VelocityVerlet(DT_CRYSTAL), skin=SKIN, threads=1)
    sim.run(SAMPLE_EVERY, sample_every=SAMPLE_EVERY)  # compile / warm caches
    sim.rebuilds = 0
    runs = {"native": lambda k: sim.run(k, sample_every=SAMPLE_EVERY)}
    lmps = []
    for name, pot, style in (("table", potential, "table"),
                             ("lj/cut", LennardJones(r_cut=potential.r_cut), "exact")):
        lmp = build_lammps(state, pot, style, dt=DT_CRYSTAL, skin=SKIN, threads=1)
        lmps.append(lmp)
        lmp.commands_list(["fix nve all nve", "thermo 0", f"run {SAMPLE_EVERY} post no"])
        runs[name] = lambda k, lmp=lmp: lmp.command(f"run {k} pre no post no")
    rates = {name: [] for name in runs}
    try:
        for _ in range(repeats):
            for name, run in runs.items():
                t0 = time.perf_counter()
                run(steps)
                rates[name].append(state.n * steps / (time.perf_counter() - t0))
    finally:
        for lmp in lmps:
            lmp.close()
    return ({name: statistics.median(r) for name, r in rates.items()},
            sim.rebuilds / (steps * repeats))


def main_crystal(args) -> None:
    pot = make_potential(args.potential)
    df, df_rel = table_force_error(pot)
    load = os.getloadavg()
    print(f"MD throughput, {pot.name} triangular crystal 2D, a = 2^(1/6) sigma, kT = {KT_CRYSTAL:g}, "
          f"NVE dt = {DT_CRYSTAL:g}; r_cut {pot.r_cut:.4f}, skin {SKIN:g}, rebuild at skin/2; 1 thread")
    print(f"machine: {cpu_name()}, {os.cpu_count()} CPUs, load average {load[0]:.2f} {load[1]:.2f} "
          f"{load[2]:.2f} at start; {lammps_version()}; numba {numba.__version__}")
    print(f"LAMMPS table: linear, {TABLE_POINTS} points in r^2; max pair-force error "
          f"{df:.2e} eps/sigma = {df_rel:.2e} of the peak pair force; lj/cut at r_cut {pot.r_cut:.4f}")
    print("atom-steps per second (median of %d runs); ratios native / LAMMPS, goal in brackets"
          % args.repeats)
    print(f"{'N':>7s} {'steps':>6s} {'native':>10s} {'LMP table':>10s} {'LMP lj/cut':>11s} "
          f"{'/table':>13s} {'/lj-cut':>13s} {'rebuild/step':>13s}")
    for n in args.n or [10_000, 100_000]:
        steps = args.steps or max(100, int(1e7 / n))
        r, rebuild = measure_crystal(crystal_state(n), pot, steps, args.repeats)
        rt, rl = r["native"] / r["table"], r["native"] / r["lj/cut"]
        print(f"{n:7d} {steps:6d} {r['native']:10.3e} {r['table']:10.3e} {r['lj/cut']:11.3e} "
              f"{rt:6.2f} (>={GOALS['table']:.1f}) {rl:6.2f} (>={GOALS['lj/cut']:.1f}) {rebuild:13.3f}",
              flush=True)
    load = os.getloadavg()
    print(f"load average at end: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--potential", default="posch", choices=["posch", "lj", "holian-lj"],
                    help="posch: the fluid benchmark (default); lj or holian-lj: the cohesive crystal")
    ap.add_argument("--n", type=int, nargs="+", default=None,
                    help="atom counts (default 1600 10000 40000; crystal: 10000 100000)")
    ap.add_argument("--steps", type=int, default=None,
                    help="timed steps per run (default: about 1e7 atom-steps per run)")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per figure (median)")
    ap.add_argument("--threads", type=int, default=2, help="threads of the multi-threaded native run")
    args = ap.parse_args(argv)
    for name in ("steps", "repeats"):
        value = getattr(args, name)
        if value is not None and value < 1:
            ap.error(f"{name}: must be >= 1, got {value}")
    if args.potential != "posch":
        main_crystal(args)
        return

    df, df_rel = table_force_error(Posch())
    print(f"MD throughput, Posch fluid 2D, rho = {RHO:g}, kT = {KT:g}, dt = {DT:g}, isokinetic; "
          f"skin {SKIN:g}, rebuild at skin/2")
    print(f"machine: {cpu_name()}, {numba.config.NUMBA_NUM_THREADS} "
          f"numba threads available; {lammps_version()}; numba {numba.__version__}")
    print(f"LAMMPS table: linear, {TABLE_POINTS} points in r^2; max pair-force error "
          f"{df:.2e} eps/sigma = {df_rel:.2e} of the peak pair force")
    print("atom-steps per second (median of %d runs); ratios: native 1 thread / LAMMPS" % args.repeats)
    head = (f"{'N':>7s} {'steps':>6s} {'native 1T':>10s} {f'native {args.threads}T':>10s} "
            f"{'LMP lepton':>11s} {'LMP table':>10s} {'/lepton':>8s} {'/table':>7s} {'rebuild/step':>13s}")
    print(head)
    for n in args.n or [1600, 10_000, 40_000]:
        steps = args.steps or max(100, int(1e7 / n))
        r, rebuild = measure(fluid_state(n), steps, args.repeats, args.threads)
        print(f"{n:7d} {steps:6d} {r['native1']:10.3e} {r['native_t']:10.3e} {r['lepton']:11.3e} "
              f"{r['table']:10.3e} {r['native1'] / r['lepton']:8.2f} {r['native1'] / r['table']:7.2f} "
              f"{rebuild:13.3f}", flush=True)


if __name__ == "__main__":
    main()
