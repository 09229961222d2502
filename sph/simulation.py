r"""SPH run driver: classic RK4 steps of :class:`sph.system.SPHSystem`, observers, blow-up guard.

Step 7 of the paper's program: the whole flat state ``(x, v, e, h)`` advances by
:func:`hybrid.core.rk4.rk4_step`, four right-hand-side evaluations per step.
Positions are wrapped into the periodic box after each step.  The time step is
checked against :meth:`SPHSystem.stable_step` when the run is set up (a
``ValueError`` naming the limit); during the run a non-finite state, a
particle moving more than half the weight-function range in one step, or a state
outside the equation of state's physical range (:class:`sph.eos.UnphysicalState`:
kT or c_v <= 0, c^2 < 0) raises :class:`SPHUnstable` with the step number and the
particle, and leaves the state at the last step reached.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid.core.progress import progress_bar
from hybrid.core.rk4 import rk4_step

from .eos import UnphysicalState
from .state import SPHState, unpack
from .system import Fields, SPHParams, SPHSystem


class SPHUnstable(RuntimeError):
    """The integration went unstable; the message names the step and the last good state."""


@dataclass
class History:
    """Conserved totals of the fluid particles, sampled during a run."""

    t: np.ndarray
    kinetic: np.ndarray
    internal: np.ndarray
    momentum: np.ndarray

    @property
    def energy(self) -> np.ndarray:
        return self.kinetic + self.internal


class SPHSimulation:
    """An SPH run: state + parameters + time step.

    Parameters
    ----------
    state : SPHState
        Updated in place by :meth:`run` (positions wrapped into the box).
    params : SPHParams
    dt : float
        Time step; must not exceed the stable-step estimate at the initial state.
    check_dt : bool
        Set False to skip the stable-step check (convergence studies).
    """

    def __init__(self, state: SPHState, params: SPHParams, dt: float, check_dt: bool = True):
        self.state = state
        self.system = SPHSystem(state, params)
        self.y = state.pack()
        self.system.wrap(self.y)
        try:
            self.limit = self.system.stable_step(self.y)
        except UnphysicalState as exc:
            if state.step == 0:
                raise ValueError(f"state: {exc}") from None
            raise SPHUnstable(f"step {state.step}: {exc}") from None
        if check_dt:
            self.limit.check(dt)
        elif not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: must be finite and > 0, got {dt}")
        self.dt = float(dt)

    def fields(self) -> Fields:
        """Per-particle fields at the current state."""
        return self.system.fields(self.y)

    def sync(self) -> None:
        """Copy the integrated flat state into ``self.state``."""
        self.state.set_flat(self.y)

    def step(self) -> None:
        """One RK4 step; raises :class:`SPHUnstable` (state unchanged) on blow-up."""
        st = self.state
        try:
            y = rk4_step(self.system.rhs, st.t, self.y, self.dt)
        except UnphysicalState as exc:
            self._fail(str(exc), "reduce dt, or keep the flow inside the range of the equation of state")
        n, dim, nh = self.system.n, self.system.dim, self.system.n_history
        if not np.all(np.isfinite(y)):
            self._fail("non-finite positions, velocities, energies or history values")
        move = unpack(y, n, dim, nh)[0] - unpack(self.y, n, dim, nh)[0]
        if np.max(np.einsum("ia,ia->i", move, move)) > (0.5 * self.system.kernel.dr) ** 2:
            self._fail("a particle moved more than dr/2 in one step")
        self.system.wrap(y)
        self.y = y
        st.step += 1
        st.t = st.step * self.dt

    def _fail(self, why: str, advice: str = "reduce dt") -> None:
        st = self.state
        self.sync()
        raise SPHUnstable(f"step {st.step + 1}: {why} (dt={self.dt:g}, stable estimate at start "
                          f"{self.limit.dt:.4g}); {advice}; state kept at step {st.step}")

    def run(self, nsteps: int, sample_every: int = 10, progress: bool = False,
            desc: str = "SPH") -> History:
        """Advance ``nsteps`` RK4 steps; return fluid totals sampled every ``sample_every`` steps."""
        if not (isinstance(nsteps, (int, np.integer)) and nsteps >= 0):
            raise ValueError(f"steps: must be an integer >= 0, got {nsteps!r}")
        if not (isinstance(sample_every, int) and sample_every >= 1):
            raise ValueError(f"sample_every: must be an integer >= 1, got {sample_every!r}")
        t, kin, internal, mom = [], [], [], []
        bar = progress_bar(nsteps, desc, "step", progress, leave=False)
        try:
            for _ in range(nsteps):
                self.step()
                bar.update(1)
                step = self.state.step
                if step % sample_every == 0:
                    tot = self.system.totals(self.y)
                    t.append(self.state.t)
                    kin.append(tot["kinetic"])
                    internal.append(tot["internal"])
                    mom.append(tot["momentum"])
        finally:
            bar.close()
            self.sync()
        dim = self.system.dim
        return History(np.array(t), np.array(kin), np.array(internal),
                       np.array(mom).reshape(-1, dim))
