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

    python benchmarks/md_throughput.py                      # N = 1600 10000 40000 100000
    python benchmarks/md_throughput.py --n 10000 --steps 2000 --repeats 5
    python benchmarks/md_throughput.py --n 40000 100000 --profile   # where the time goes

The goals of issue 12 are printed beside the ratios: native 1 thread >= 3x lepton and
>= 2x table (at N = 10,000), native ``--threads`` >= 1.7x native 1 thread (N >= 40,000).
Wall-clock rates: on a loaded machine a threaded run waits at each synchronisation
point for its slowest thread, so the load averages are printed at start and end.
``--profile`` times the parts of a step alone (wall and CPU seconds, 1 thread and
``--threads``): force loop (forces only, as on unsampled steps), list build
(amortised: cost x rebuilds per step), cell sort (the binning inside each build) and
integration (kick + drift); with ``--potential holian-lj`` the same parts for the crystal,
plus the pruning of the force loop's inner list (``md.Simulation(prune=...)``).

``--ceiling`` measures what the machine's cores give independent work at all: two
one-thread processes of the native fluid MD (N = the largest ``--n``, default 40,000)
and of a compute-bound numba loop running at the same time, against one alone
(aggregate rate, wall clock, median [smallest .. largest] over ``--repeats`` pairs).  No
threading scheme beats that ratio, so it is printed beside the 2T/1T goal.  Example::

    python benchmarks/md_throughput.py --n 40000 --repeats 3 --ceiling

Reference figures measured before the native engine existed: LAMMPS single thread at
N = 10,000 reached about 1.1e7 atom-steps/s with lepton and 1.7e7 with the table.

``--potential holian-lj`` (or ``lj``) measures the cohesive crystal instead: the perfect
triangular crystal (spacing 2^(1/6) sigma) with Maxwell velocities at kT = 0.01, NVE
(velocity Verlet, dt = 0.005; LAMMPS ``fix nve``), N = 10,000 and 100,000 by default,
native 1 thread against LAMMPS 1 thread with ``pair_style table`` of the same potential
(linear, 2000 points in r^2) and ``pair_style lj/cut`` at the same cutoff (a plain LJ of
that range: a speed reference, not the same forces), same skin and rebuild rule.  Rates
here are per CPU second of this process (``time.process_time``; both engines run in it,
one thread each), so that other processes on a shared machine do not count.  The
goals printed beside the ratios are those of issue 11: native >= 1.5x the table and
>= 1.0x lj/cut; each ratio is given as the median [smallest .. largest] of the ratios
within each repeat (the engines take turns).  Example::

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
#: Goals of issue 12 for the fluid: native 1 thread / LAMMPS, and threaded / 1 thread (N >= 4e4).
GOALS_FLUID = {"lepton": 3.0, "table": 2.0, "threads": 1.7}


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


def repeated_rates(runs: dict, n: int, steps: int, repeats: int, clock=time.perf_counter) -> dict:
    """Atom-steps per ``clock`` second of each ``runs[name](steps)``, one figure per repeat.

    The engines take turns within each repeat, so that a change in the machine's load
    hits all of them alike (the ratios within a repeat are the robust figures on a
    shared machine).
    """
    rates = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            t0 = clock()
            run(steps)
            rates[name].append(n * steps / (clock() - t0))
    return rates


def median_rates(runs: dict, n: int, steps: int, repeats: int, clock=time.perf_counter) -> dict:
    """Median over ``repeats`` of :func:`repeated_rates`."""
    return {name: statistics.median(r) for name, r in repeated_rates(runs, n, steps, repeats, clock).items()}


def ratio_spread(a: list, b: list) -> tuple[float, float, float]:
    """Median, smallest and largest of the per-repeat ratios ``a[k] / b[k]``."""
    r = [x / y for x, y in zip(a, b)]
    return statistics.median(r), min(r), max(r)


def measure(state, steps: int, repeats: int, threads: int) -> tuple[dict, float]:
    """Median atom-steps/s (wall clock) of each engine, and the native list rebuilds per step."""
    sim1, native1 = native_runner(state, 1)
    _, native_t = native_runner(state, threads)
    lammps = [lammps_runner(state, style) for style in ("lepton", "table")]
    runs = {"native1": native1, "native_t": native_t, "lepton": lammps[0][1], "table": lammps[1][1]}
    try:
        rates = median_rates(runs, state.n, steps, repeats)
    finally:
        for lmp, _ in lammps:
            lmp.close()
    return rates, sim1.rebuilds / (steps * repeats)


def profile(state, potential, integrator, threads: int, repeats: int) -> dict:
    """Microseconds per step of each part of the native step, ``(wall, cpu)`` per part.

    Each part runs ``repeats`` times on the benchmark configuration with numba set to
    ``threads``; the list build and the pruning are weighted by the measured events per step.
    """
    import numpy as np

    from hybrid.core.neighbours import (bin_particles, build_half_list_planned, cell_plan, pair_rows,
                                        prune_half_list)
    from md.forces import pair_forces
    from md.integrators import kick_drift

    pot, n = potential, state.n
    x, v, m = state.x.copy(), state.v.copy(), state.m
    lengths, periodic = state.box.lengths, state.box.periodic
    r_list = pot.r_cut + SKIN
    numba.set_num_threads(threads)
    sim = Simulation(state.copy(), pot, integrator, skin=SKIN, threads=threads)
    sim.run(10 * SAMPLE_EVERY, sample_every=SAMPLE_EVERY)
    per_step, prunes = sim.rebuilds / (10 * SAMPLE_EVERY), sim.prunes / (10 * SAMPLE_EVERY)
    plan = cell_plan(lengths, periodic, r_list)
    outer = build_half_list_planned(x, lengths, periodic, r_list, *plan, threads)
    nl = (*prune_half_list(x, lengths, *outer, pot.r_cut + sim.prune, threads), outer[3])
    rows = pair_rows(nl[0])
    f, w = np.zeros_like(x), np.zeros((2, 2))
    fbuf = np.zeros((threads, n, 2) if threads > 1 else (1, 1, 2))
    wbuf = np.zeros((threads, 2, 2))
    x_ref = x.copy()
    k_target = 0.5 * float(np.sum(m[:, None] * v * v))
    parts = {
        "force loop": (1.0, lambda: pair_forces(pot.kind, pot.params, x, lengths, *nl, f, w, fbuf,
                                                wbuf, False, rows)),
        "list build": (per_step, lambda: build_half_list_planned(x, lengths, periodic, r_list,
                                                                 *plan, threads)),
        "cell sort": (per_step, lambda: bin_particles(x, lengths, plan[0])),  # inside the build
        "pruning": (prunes, lambda: pair_rows(prune_half_list(x, lengths, *outer, pot.r_cut + sim.prune,
                                                              threads)[0])),
        # a kick of zero length and a drift of zero: the cost without changing the state
        "integration": (1.0, lambda: kick_drift(integrator.isokinetic, v, f, m, 1.0 / m, 0.0,
                                                k_target, x, 0.0, x_ref, threads)),
    }
    out = {}
    for name, (weight, fn) in parts.items():
        fn()
        w0, c0 = time.perf_counter(), time.process_time()
        for _ in range(repeats):
            fn()
        out[name] = (1e6 * weight * (time.perf_counter() - w0) / repeats,
                     1e6 * weight * (time.process_time() - c0) / repeats)
    return out


def print_profile(state, potential, integrator, threads: int, repeats: int) -> None:
    rows = {t: profile(state, potential, integrator, t, repeats) for t in sorted({1, threads})}
    print(f"  profile N = {state.n}: microseconds per step, wall (CPU), {repeats} calls of each part "
          f"(list build, sort and pruning times their events per step)")
    for name in rows[1]:
        cells = "  ".join(f"{t}T {rows[t][name][0]:9.1f} ({rows[t][name][1]:9.1f})" for t in rows)
        print(f"    {name:12s} {cells}")
    numba.set_num_threads(threads)


@numba.njit(cache=True)
def _spin(k):
    """A compute-bound loop (a dependent multiply-add chain, no memory traffic): a probe of
    what a core gives, free of any cache or memory-bandwidth sharing."""
    s = 0.0
    for i in range(k):
        s = s * 0.999999 + 1e-9 * i
    return s


def _ceiling_worker(job, barrier, commands, results):
    """One of the two processes of :func:`ceiling`: set up ``job`` once, then time it on each
    command (``"alone"``: at once; ``"pair"``: after the other process reaches the barrier)."""
    numba.set_num_threads(1)
    kind, size, work = job
    if kind == "md":
        sim = Simulation(fluid_state(size), Posch(), GaussianIsokinetic(DT), skin=SKIN, threads=1)
        sim.run(SAMPLE_EVERY, sample_every=SAMPLE_EVERY)
        run = lambda: sim.run(work, sample_every=SAMPLE_EVERY)
        amount = size * work
    else:
        _spin(10)
        run = lambda: _spin(work)
        amount = work
    results.put(None)  # ready
    for command in iter(commands.get, "stop"):
        if command == "pair":
            barrier.wait()
        t0 = time.perf_counter()
        run()
        results.put(amount / (time.perf_counter() - t0))


def ceiling(n: int, steps: int, repeats: int) -> dict:
    """What a second core gives independent processes: ``(aggregate rate of 2 copies) / (1 copy)``.

    Workloads: the native one-thread MD of the fluid benchmark (N = ``n``) and the
    compute-bound :func:`_spin`.  Two processes (no shared memory, no synchronisation
    inside the timed part) are set up once; then ``repeats`` times one of them runs alone
    and both run at once (aggregate rate: the sum of their rates, wall clock).  Returns
    the median ratio of each workload with its spread (min, max).  No threading scheme
    can beat the independent-process ratio on the same machine.
    """
    import multiprocessing as mp

    ctx = mp.get_context("spawn")
    fluid_state(1600), _spin(10)  # compile here: two processes compiling at once can corrupt numba's cache
    jobs = {f"MD fluid N={n}, 1 thread": ("md", n, steps), "numba compute loop": ("spin", 0, 4 * 10 ** 8)}
    out = {}
    for name, job in jobs.items():
        barrier, results = ctx.Barrier(2), ctx.Queue()
        commands = [ctx.Queue(), ctx.Queue()]
        procs = [ctx.Process(target=_ceiling_worker, args=(job, barrier, q, results)) for q in commands]
        for p in procs:
            p.start()
        for _ in procs:
            results.get()
        ratios = []
        for _ in range(repeats):
            commands[0].put("alone")
            one = results.get()
            for q in commands:
                q.put("pair")
            ratios.append((results.get() + results.get()) / one)
        for q in commands:
            q.put("stop")
        for p in procs:
            p.join()
        out[name] = (statistics.median(ratios), min(ratios), max(ratios))
    return out


def print_ceiling(n: int, steps: int, repeats: int) -> None:
    load = os.getloadavg()
    print(f"ceiling: two independent 1-thread processes at once vs one alone (aggregate rate, wall clock); "
          f"{cpu_name()}, {os.cpu_count()} CPUs, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    for name, (med, lo, hi) in ceiling(n, steps, repeats).items():
        print(f"  {name:28s} 2 copies / 1 copy {med:5.2f} [{lo:.2f} .. {hi:.2f}] over {repeats} pairs "
              f"(threads goal: 2T/1T >= {GOALS_FLUID['threads']:.1f})", flush=True)
    load = os.getloadavg()
    print(f"  load average after: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")


def crystal_state(n: int, seed: int = 1):
    """The cohesive benchmark configuration: the triangular crystal at kT = 0.01."""
    rho = 2.0 / (3.0 ** 0.5 * A_CRYSTAL ** 2)
    return lattice_state(n, rho, KT_CRYSTAL, seed=seed, jitter=0.0)


def measure_crystal(state, potential, steps: int, repeats: int) -> tuple[dict, float]:
    """Atom-steps/s of native (1 thread), LAMMPS table and LAMMPS lj/cut, one per repeat; native
    rebuilds and prunings per step."""
    sim = Simulation(state.copy(), potential, VelocityVerlet(DT_CRYSTAL), skin=SKIN, threads=1)
    sim.run(SAMPLE_EVERY, sample_every=SAMPLE_EVERY)  # compile / warm caches
    sim.rebuilds = sim.prunes = 0
    runs = {"native": lambda k: sim.run(k, sample_every=SAMPLE_EVERY)}
    lmps = []
    for name, pot, style in (("table", potential, "table"),
                             ("lj/cut", LennardJones(r_cut=potential.r_cut), "exact")):
        lmp = build_lammps(state, pot, style, dt=DT_CRYSTAL, skin=SKIN, threads=1)
        lmps.append(lmp)
        lmp.commands_list(["fix nve all nve", "thermo 0", f"run {SAMPLE_EVERY} post no"])
        runs[name] = lambda k, lmp=lmp: lmp.command(f"run {k} pre no post no")
    try:
        rates = repeated_rates(runs, state.n, steps, repeats, time.process_time)
    finally:
        for lmp in lmps:
            lmp.close()
    return rates, (sim.rebuilds / (steps * repeats), sim.prunes / (steps * repeats))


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
    print(f"atom-steps per CPU second (median of {args.repeats} runs); ratios native / LAMMPS within "
          f"each run: median [smallest .. largest], goal in brackets")
    print(f"{'N':>7s} {'steps':>6s} {'native':>10s} {'LMP table':>10s} {'LMP lj/cut':>11s} "
          f"{'/table':>26s} {'/lj-cut':>26s} {'rebuild/step':>13s} {'prune/step':>11s}")
    for n in args.n or [10_000, 100_000]:
        steps = args.steps or max(100, int(1e7 / n))
        r, (rebuild, prune) = measure_crystal(crystal_state(n), pot, steps, args.repeats)
        med = {name: statistics.median(v) for name, v in r.items()}
        cells = []
        for other in ("table", "lj/cut"):
            m, lo, hi = ratio_spread(r["native"], r[other])
            cells.append(f"{m:5.2f} [{lo:4.2f} .. {hi:4.2f}] (>={GOALS[other]:.1f})")
        print(f"{n:7d} {steps:6d} {med['native']:10.3e} {med['table']:10.3e} {med['lj/cut']:11.3e} "
              f"{cells[0]:>26s} {cells[1]:>26s} {rebuild:13.3f} {prune:11.3f}", flush=True)
        if args.profile:
            print_profile(crystal_state(n), pot, VelocityVerlet(DT_CRYSTAL), 1,
                          max(3, min(50, int(2e6 / n))))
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
    ap.add_argument("--profile", action="store_true",
                    help="also time the parts of a step (force loop, list build, sort, integration)")
    ap.add_argument("--ceiling", action="store_true",
                    help="also measure what 2 cores give 2 independent 1-thread processes (the bound "
                         "of any threading scheme; fluid, N = the largest --n, default 40000)")
    args = ap.parse_args(argv)
    if not 1 <= args.threads <= numba.config.NUMBA_NUM_THREADS:
        ap.error(f"threads: must be in 1..{numba.config.NUMBA_NUM_THREADS}, got {args.threads}")
    for name in ("steps", "repeats"):
        value = getattr(args, name)
        if value is not None and value < 1:
            ap.error(f"{name}: must be >= 1, got {value}")
    if args.potential != "posch":
        main_crystal(args)
        return
    if args.ceiling:
        n = max(args.n or [40_000])
        print_ceiling(n, args.steps or max(100, int(1e7 / n)), args.repeats)

    df, df_rel = table_force_error(Posch())
    load = os.getloadavg()
    print(f"MD throughput, Posch fluid 2D, rho = {RHO:g}, kT = {KT:g}, dt = {DT:g}, isokinetic; "
          f"skin {SKIN:g}, rebuild at skin/2")
    print(f"machine: {cpu_name()}, {os.cpu_count()} CPUs, {numba.config.NUMBA_NUM_THREADS} numba "
          f"threads available, load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} at start; {lammps_version()}; "
          f"numba {numba.__version__}")
    print(f"LAMMPS table: linear, {TABLE_POINTS} points in r^2; max pair-force error "
          f"{df:.2e} eps/sigma = {df_rel:.2e} of the peak pair force")
    print(f"atom-steps per second, wall clock (median of {args.repeats} runs); ratios native 1 thread "
          f"/ LAMMPS and native {args.threads}T / 1T, goal in brackets (issue 12)")
    t = args.threads
    print(f"{'N':>7s} {'steps':>6s} {'native 1T':>10s} {f'native {t}T':>10s} {'LMP lepton':>11s} "
          f"{'LMP table':>10s} {'/lepton':>13s} {'/table':>13s} {f'{t}T/1T':>13s} {'rebuild/step':>13s}")
    g = GOALS_FLUID
    for n in args.n or [1600, 10_000, 40_000, 100_000]:
        steps = args.steps or max(100, int(1e7 / n))
        r, rebuild = measure(fluid_state(n), steps, args.repeats, t)
        speedup = r["native_t"] / r["native1"]
        goal_t = f"(>={g['threads']:.1f})" if n >= 40_000 else "      "
        print(f"{n:7d} {steps:6d} {r['native1']:10.3e} {r['native_t']:10.3e} {r['lepton']:11.3e} "
              f"{r['table']:10.3e} {r['native1'] / r['lepton']:6.2f} (>={g['lepton']:.1f}) "
              f"{r['native1'] / r['table']:6.2f} (>={g['table']:.1f}) {speedup:6.2f} {goal_t} "
              f"{rebuild:13.3f}", flush=True)
        if args.profile:
            print_profile(fluid_state(n), Posch(), GaussianIsokinetic(DT), t,
                          max(3, min(50, int(2e6 / n))))
    load = os.getloadavg()
    layer = numba.threading_layer() if t > 1 else "none"
    print(f"load average at end: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}; numba threading layer {layer}")


if __name__ == "__main__":
    main()
