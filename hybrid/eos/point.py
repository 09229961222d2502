"""One isokinetic MD state point: P and E/N with standard errors.

A Gaussian-isokinetic run (:class:`md.GaussianIsokinetic`) of the Posch fluid (or
another potential of :func:`md.make_potential`: ``potential``, ``epsilon``, ``sigma``,
``r_cut``) at
number density ``rho`` and kinetic temperature ``kT`` (K = N kT in 2D), started
from a jittered triangular lattice with Maxwell velocities.  After ``equil``
steps, ``steps`` production steps are sampled every ``sample_every`` steps and
block-averaged (:func:`hybrid.core.stats.block_average`).

``P`` includes the kinetic part: :math:`PV = NkT + \\tfrac12\\sum_{pairs} \\mathbf r\\cdot\\mathbf F`
in 2D; ``E`` is the total energy per particle ``kT + U/N``; ``PE = U/N``.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from hybrid.core.checks import at_least, in_range, one_of, positive
from sph.eos import PAPER

ENGINES = ("native", "lammps")

#: The paper's measured values at rho = 1, kT = 1 (section 6).
PAPER_RHO1_KT1 = {"PV/N": 5.04, "E/N": 1.44}


@dataclass(frozen=True)
class PointParams:
    """Parameters of one state point run (reduced units)."""

    rho: float = 1.0
    kT: float = 1.0
    n: int = 400
    steps: int = 100_000
    equil: int = 10_000
    dt: float = 0.002
    seed: int = 1
    engine: str = "native"
    sample_every: int = 10
    potential: str = "posch"
    epsilon: float = 1.0
    sigma: float = 1.0
    r_cut: float | None = None

    def __post_init__(self):
        positive("rho", self.rho)
        positive("kT", self.kT)
        in_range("dt", self.dt, 0, 0.01, low_open=True)
        at_least("n", self.n, 16)
        at_least("sample_every", self.sample_every, 1)
        at_least("steps", self.steps, 16 * self.sample_every, " (16 samples)")
        at_least("equil", self.equil, 0)
        at_least("seed", self.seed, 0)
        one_of("engine", self.engine, ENGINES)
        self.make_potential()  # names the bad parameter

    def make_potential(self):
        """The pair potential of this state point (:func:`md.make_potential`)."""
        from md import make_potential

        return make_potential(self.potential, self.epsilon, self.sigma, self.r_cut)

    def todict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class StatePoint:
    """Result of one state point; ``*_err`` are block-averaged standard errors."""

    rho: float
    kT: float
    N: int
    steps: int
    dt: float
    seed: int
    engine: str
    P: float
    P_err: float
    E: float
    E_err: float
    PE: float
    PE_err: float
    seconds: float
    potential: str = "posch"

    def todict(self) -> dict:
        return asdict(self)


def paper_prediction(rho: float, kT: float) -> dict:
    """The paper's quadratic forms at (rho, kT): PV/N, P and E/N (e from its e(dr, dtau))."""
    e = float(PAPER.energy(rho, kT))
    pv_n = float(PAPER.pressure(rho, e) / rho)
    return {"PV/N": pv_n, "P": pv_n * rho, "E/N": e}


def run_native(p: PointParams, progress: bool = False,
               xyz: str | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run the native engine; return the sampled P, E/N and U/N series.

    With ``xyz`` the final configuration is written there as extended XYZ (OVITO, ASE).
    """
    from md import GaussianIsokinetic, Simulation, lattice_state

    state = lattice_state(p.n, p.rho, p.kT, seed=p.seed)
    sim = Simulation(state, p.make_potential(), GaussianIsokinetic(p.dt))
    sim.run(p.equil, sample_every=p.sample_every, progress=progress, desc="equilibrate")
    traj = sim.run(p.steps, sample_every=p.sample_every, progress=progress, desc="production")
    if xyz:
        from hybrid.atomsio import write_extxyz

        write_extxyz(xyz, state.x, state.box.lengths, state.box.periodic, state.v, state.m,
                     info={"step": state.step, "time": state.t, "rho": p.rho, "kT": p.kT})
    return traj.P, traj.E, traj.PE


def run_state_point(p: PointParams | None = None, progress: bool = False, xyz: str | None = None,
                    **kwargs) -> StatePoint:
    """Run one state point with the chosen engine and return a :class:`StatePoint`.

    ``xyz``: write the final configuration as extended XYZ (native engine only).
    """
    from hybrid.core.stats import block_average

    p = p or PointParams(**kwargs)
    t0 = time.perf_counter()
    if p.engine == "native":
        P, E, PE = run_native(p, progress, xyz)
    elif xyz:
        raise ValueError("xyz: the final configuration is written by --engine native only")
    else:
        from hybrid.lammps.md import run_isokinetic_series

        P, E, PE = run_isokinetic_series(p, progress)
    est = [block_average(s) for s in (P, E, PE)]
    return StatePoint(p.rho, p.kT, p.n, p.steps, p.dt, p.seed, p.engine,
                      est[0].mean, est[0].err, est[1].mean, est[1].err, est[2].mean, est[2].err,
                      time.perf_counter() - t0, p.potential)
