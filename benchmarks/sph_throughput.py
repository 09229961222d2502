"""SPH throughput, native engine vs the LAMMPS SPH package, on the same 2D configuration.

System: a jittered square lattice at number density 1 (spacing 1, jitter 0.05, random
velocities of rms 0.1, e = 1), periodic, with Lucy's weight function of range
``dr = (21/pi)^(1/2) = 2.585`` so that each particle has about 20 neighbours within
``dr``; N = 10^4 and 10^5.  Engines, each on the same positions and velocities:

* native, ideal gas without dissipation (density pass + momentum/energy pass);
* native, Navier-Stokes-Fourier: ideal gas with eta = eta_b = kappa = 0.1 (density,
  velocity-gradient and momentum/energy/conduction passes);
* LAMMPS (1 thread), ``atom_style sph``, ``pair_style hybrid/overlay sph/rhosum 1
  sph/idealgas`` (Lucy kernel, full range h = dr, Monaghan artificial viscosity 0.1),
  ``fix sph`` + ``fix enforce2d``.

Both keep Verlet lists with skin 0.25 dr, rebuilt when a particle has moved more than
skin/2.  Figures:

* particle-steps/s: N x (full steps) / s; a native step is a classic RK4 step (four
  right-hand sides), a LAMMPS step is one force evaluation (``fix sph`` is a
  velocity-Verlet-like scheme);
* pair interactions/s: (pairs within dr) x (right-hand-side evaluations) / s, one
  evaluation being everything one time derivative needs (native: 2 or 3 pair passes;
  LAMMPS: rhosum + idealgas, 2 passes);
* their ratio native/LAMMPS, both single-threaded ("per thread");
* native on ``--threads`` threads (default 2) against one thread, with the goal of
  issue 12 beside it (>= 1.6x at N = 10^5).  The machine (CPU, cores) and its load
  averages at start and end are printed: on a loaded machine a threaded run waits at
  each synchronisation point for its slowest thread.

Each figure is the median over ``--repeats`` timed runs after a warm-up (numba
compilation, LAMMPS setup); the engines take turns within each repeat so that load
changes on a shared machine hit them alike.

``--material solid``: the elastic solid (:func:`sph.material.elastic`, Holian-LJ constants of
:data:`hybrid.flows.elastic.HOLIAN_LJ`: linear EOS with K_2 = (C11 + C12)/2, mu = C66, density
carried by continuity) on the same jittered lattice at the crystal's density, Monaghan's cubic
spline of range dr = 2.5 spacings (about 20 neighbours within dr), against LAMMPS MACHDYN
``pair_style smd/ulsph *DENSITY_CONTINUITY *VELOCITY_GRADIENT *NO_GRADIENT_CORRECTION`` with
``*EOS_LINEAR *STRENGTH_LINEAR`` (the same hypoelastic Jaumann-rate solid), kernel range 2.5 (the sum of the two particles' radii, ``set diameter 2.5``),
no artificial viscosity or hourglass control, ``fix smd/integrate_ulsph`` (one force evaluation
per step).  Native engines: the plain updated-Lagrangian solid and the one with corrected
gradients (``corrected=True``); a native evaluation is the density/gradient pass plus the
momentum/energy pass (and the correction pass), LAMMPS's smd/ulsph its PreCompute and force
loops.  Example::

    python benchmarks/sph_throughput.py                       # N = 10^4 and 10^5
    python benchmarks/sph_throughput.py --n 10000 --steps 20 --repeats 5
    python benchmarks/sph_throughput.py --material solid --n 10000 --threads 1

``--profile`` (fluid, 2 threads or more): after the figures, where one RK4 step's time goes on 1
and 2 threads, part by part (``benchmarks/sph_passes.py``: list build and sort, density pass and its
compaction, material, stress, momentum/energy, rates back, RK4 arithmetic, Python), for each N with
``--repeats`` rounds (at least 5).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from functools import partial

import numba
import numpy as np

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from hybrid.core.rk4 import rk4_step
from hybrid.lammps import lammps_version, new_lammps
from hybrid.provenance import cpu_name
from hybrid.flows.elastic import HOLIAN_LJ, moduli
from sph import (IdealGas2D, LinearEOS, SPHParams, SPHState, SPHSystem, Transport, elastic, lattice_mass,
                 square_lattice)

DR = float(np.sqrt(21.0 / np.pi))
SKIN = 0.25 * DR
DT = 0.02
#: Goal of issue 12: native on 2 threads / 1 thread at N = 10^5.
GOAL_THREADS = 1.6
#: The solid's weight-function range (spacings) and time step (about 0.4 of the stable one).
DR_SOLID, DT_SOLID = 2.5, 0.05


def configuration(n: int, seed: int = 1):
    """Jittered square lattice of ``side^2 ~ n`` particles, velocities rms 0.1, zero momentum."""
    side = int(round(np.sqrt(n)))
    rng = np.random.default_rng(seed)
    x = square_lattice(side, side, 1.0) + rng.normal(0.0, 0.05, (side * side, 2))
    v = rng.normal(0.0, 0.1, x.shape)
    return x, v - v.mean(0), Box([float(side), float(side)])


def fluid_system(x, v, box, transport) -> tuple[SPHSystem, np.ndarray]:
    """The ideal gas with ``transport`` (Lucy, range ``DR``, density 1, e = 1) and its packed state."""
    W = WeightFunction("lucy", DR, 2)
    state = SPHState(x, v, 1.0, lattice_mass(W, 1.0, 1.0), box)
    return SPHSystem(state, SPHParams(W, IdealGas2D(), transport, skin=SKIN)), state.pack()


def solid_system(x, v, box, corrected=False) -> tuple[SPHSystem, np.ndarray]:
    """The Holian-LJ elastic solid of the module docstring (Monaghan, range ``DR_SOLID``) and its packed state."""
    W = WeightFunction("monaghan", DR_SOLID, 2)
    rho = HOLIAN_LJ["rho"]
    md = moduli(HOLIAN_LJ["C11"], HOLIAN_LJ["C12"], HOLIAN_LJ["C66"])
    law = elastic(md["mu"], corrected=corrected)
    state = SPHState(x, v, 0.0, lattice_mass(W, 1.0, rho), box, h=law.initial_history(len(x), 2, rho))
    return SPHSystem(state, SPHParams(W, LinearEOS(md["K2"], rho), law=law, skin=0.25 * DR_SOLID)), state.pack()


class Native:
    """RK4 steps of size ``dt`` of the native system ``build()`` on ``threads``; ``rhs_per_step`` = 4.

    The thread count is set before ``build`` (the system picks its per-thread buffers) and
    again before each timed run (the engines take turns)."""

    rhs_per_step = 4

    def __init__(self, build, dt: float, threads: int = 1):
        self.threads, self.dt = threads, dt
        numba.set_num_threads(threads)
        self.system, self.y = build()
        self.pairs = self.system.fields(self.y).pairs

    def run(self, steps: int) -> float:
        numba.set_num_threads(self.threads)
        t0 = time.perf_counter()
        for _ in range(steps):
            self.y = rk4_step(self.system.rhs, 0.0, self.y, self.dt)
            self.system.wrap(self.y)
        return time.perf_counter() - t0


class Lammps:
    """LAMMPS (1 thread) on the same particles, 2D periodic; ``rhs_per_step`` = 1.

    ``atom_style`` and ``types`` (commands after ``create_box``, before the atoms) build the
    box, ``setup`` the material, pair style, integrator and a first run."""

    rhs_per_step = 1

    def __init__(self, x, v, box, pairs, atom_style: str, setup: list[str], types: tuple = ()):
        n = x.shape[0]
        lx, ly = (float(a) for a in box.lengths)
        self.lmp = new_lammps(1)
        self.lmp.commands_list([
            "units lj", "dimension 2", f"atom_style {atom_style}", "boundary p p p", "atom_modify map array",
            f"region box block 0 {lx!r} 0 {ly!r} -0.5 0.5", "create_box 1 box", *types])
        x3, v3 = np.zeros((n, 3)), np.zeros((n, 3))
        x3[:, :2], v3[:, :2] = box.wrap(x), v
        self.lmp.create_atoms(n, np.arange(1, n + 1), np.ones(n, dtype=np.int32), x3.ravel(), v3.ravel())
        self.lmp.commands_list(setup)
        self.pairs = pairs

    def run(self, steps: int) -> float:
        t0 = time.perf_counter()
        self.lmp.command(f"run {steps} pre no post no")
        return time.perf_counter() - t0


def lammps_fluid(x, v, box, pairs) -> Lammps:
    """The LAMMPS SPH package: ``sph/rhosum`` + ``sph/idealgas`` (module docstring)."""
    return Lammps(x, v, box, pairs, "sph", [
        "set group all sph/rho 1.0", "set group all sph/e 1.0",
        "pair_style hybrid/overlay sph/rhosum 1 sph/idealgas",
        f"pair_coeff * * sph/rhosum {DR!r}", f"pair_coeff * * sph/idealgas 0.1 {DR!r}",
        "fix integrate all sph", "fix 2d all enforce2d",
        f"neighbor {SKIN!r} bin", "neigh_modify every 1 delay 0 check yes",
        f"timestep {DT!r}", "thermo 0", "run 0 post no"], types=("mass 1 1.0",))


def lammps_solid(x, v, box, pairs) -> Lammps:
    """LAMMPS MACHDYN smd/ulsph (module docstring); ``lammps_neighbours``: its mean neighbour count."""
    rho = HOLIAN_LJ["rho"]
    md = moduli(HOLIAN_LJ["C11"], HOLIAN_LJ["C12"], HOLIAN_LJ["C66"])
    eng = Lammps(x, v, box, pairs, "smd", [
        "set group all volume 1.0", f"set group all mass {rho!r}", f"set group all diameter {DR_SOLID!r}",  # smd: kernel range = radius_i + radius_j
        "set group all smd/contact/radius 0.5",
        "pair_style smd/ulsph *DENSITY_CONTINUITY *VELOCITY_GRADIENT *NO_GRADIENT_CORRECTION",
        f"pair_coeff 1 1 *COMMON {rho!r} {float(np.sqrt(md['K2'] / rho))!r} 0.0 1.0 0.0 *EOS_LINEAR "
        f"*STRENGTH_LINEAR {md['mu']!r} *END",
        "fix integrate all smd/integrate_ulsph", "fix 2d all enforce2d",
        "compute nn all smd/ulsph/num/neighs", f"neighbor {0.25 * DR_SOLID!r} bin",
        "neigh_modify every 1 delay 0 check yes", f"timestep {DT_SOLID!r}", "thermo 0", "run 1 post no"])
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_VECTOR
    eng.lammps_neighbours = float(eng.lmp.numpy.extract_compute("nn", LMP_STYLE_ATOM, LMP_TYPE_VECTOR).mean())
    return eng


def engines_fluid(x, v, box, threads):
    ideal = partial(fluid_system, x, v, box, Transport())
    nsf = partial(fluid_system, x, v, box, Transport(0.1, 0.1, 0.1))
    engines = {"native ideal gas": Native(ideal, DT), "native Navier-Stokes-Fourier": Native(nsf, DT)}
    if threads > 1:
        engines[f"native ideal gas {threads}T"] = Native(ideal, DT, threads)
        engines[f"native Navier-Stokes-Fourier {threads}T"] = Native(nsf, DT, threads)
    engines["LAMMPS sph/rhosum+idealgas"] = lammps_fluid(x, v, box, engines["native ideal gas"].pairs)
    return engines


def engines_solid(x, v, box, threads):
    plain = partial(solid_system, x, v, box)
    corrected = partial(solid_system, x, v, box, corrected=True)
    engines = {"native elastic solid": Native(plain, DT_SOLID),
               "native elastic solid, corrected gradients": Native(corrected, DT_SOLID)}
    if threads > 1:
        engines[f"native elastic solid {threads}T"] = Native(plain, DT_SOLID, threads)
        engines[f"native elastic solid, corrected gradients {threads}T"] = Native(corrected, DT_SOLID, threads)
    engines["LAMMPS smd/ulsph"] = lmp = lammps_solid(x, v, box, engines["native elastic solid"].pairs)
    print(f"  neighbours within the range: native {2 * lmp.pairs / x.shape[0]:.2f}, LAMMPS smd/ulsph "
          f"{lmp.lammps_neighbours:.2f}")
    return engines


def measure(n: int, steps: int, repeats: int, threads: int, material: str = "fluid") -> None:
    x, v, box = configuration(n)
    engines = (engines_solid if material == "solid" else engines_fluid)(x, v, box, threads)
    pairs = next(iter(engines.values())).pairs
    for eng in engines.values():  # warm-up: compilation, first list builds
        eng.run(1)
    times = {name: [] for name in engines}
    for _ in range(repeats):
        for name, eng in engines.items():
            times[name].append(eng.run(steps))
    print(f"N = {x.shape[0]}, pairs within dr = {pairs} ({2 * pairs / x.shape[0]:.1f} neighbours "
          f"each), {steps} steps x {repeats} repeats, medians")
    rate = {}
    for name, eng in engines.items():
        t = statistics.median(times[name])
        rate[name] = pairs * eng.rhs_per_step * steps / t
        print(f"  {name:30s} {t / steps * 1e3:9.2f} ms/step {x.shape[0] * steps / t:11.3e} particle-steps/s"
              f" {rate[name]:11.3e} pair interactions/s")
    lammps = [name for name in engines if name.startswith("LAMMPS")][0]
    ref = rate[lammps]
    for name in list(engines)[:2]:
        print(f"  ratio {name} / LAMMPS, pair interactions per second per thread: {rate[name] / ref:.2f}")
    if threads > 1:
        for name in list(engines)[:2]:
            goal = f" (goal >= {GOAL_THREADS:.1f} at N = 10^5)" if n >= 100_000 else ""
            print(f"  ratio {name} {threads} threads / 1 thread: "
                  f"{rate[f'{name} {threads}T'] / rate[name]:.2f}{goal}")
    engines[lammps].lmp.close()


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, nargs="+", default=[10_000, 100_000], help="particle numbers")
    ap.add_argument("--steps", type=int, default=None, help="steps per timed run (default 20 for "
                    "N <= 10^4, 4 above)")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per engine (default 3)")
    ap.add_argument("--threads", type=int, default=2, help="threads of the threaded native runs "
                    "(1: none)")
    ap.add_argument("--material", choices=("fluid", "solid"), default="fluid",
                    help="fluid: ideal gas and Navier-Stokes-Fourier vs LAMMPS SPH; solid: the elastic "
                    "solid vs LAMMPS MACHDYN smd/ulsph (module docstring)")
    ap.add_argument("--profile", action="store_true", help="then where an RK4 step's time goes, 1 and 2 "
                    "threads, part by part (benchmarks/sph_passes.py; fluid only)")
    args = ap.parse_args(argv)
    if args.profile and (args.material != "fluid" or numba.config.NUMBA_NUM_THREADS < 2):
        ap.error("--profile: the fluid on NUMBA_NUM_THREADS >= 2 only")
    if not 1 <= args.threads <= numba.config.NUMBA_NUM_THREADS:
        ap.error(f"threads: must be in 1..{numba.config.NUMBA_NUM_THREADS}, got {args.threads}")
    load = os.getloadavg()
    print(f"SPH throughput on {cpu_name()}, {os.cpu_count()} CPUs, load average {load[0]:.2f} "
          f"{load[1]:.2f} {load[2]:.2f} at start; {lammps_version()}; LAMMPS 1 thread, native 1 "
          f"and {args.threads} threads")
    for n in args.n:
        measure(n, args.steps or (20 if n <= 10_000 else 4), args.repeats, args.threads, args.material)
    load = os.getloadavg()
    print(f"load average at end: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    if args.profile:
        import sys
        from pathlib import Path
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from sph_passes import profile
        for n in args.n:
            profile(n, max(5, args.repeats))


if __name__ == "__main__":
    main()
