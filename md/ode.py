r"""Small periodic MD systems as first-order ODEs, for the Lyapunov tools.

The phase-space state of one trajectory is the flat vector

.. math::
    y = (q_{1x}, q_{1y}, \dots, q_{Nx}, q_{Ny},\; p_{1x}, p_{1y}, \dots, p_{Nx}, p_{Ny}),

positions first (``y[:N d]``, row-major ``(N, d)``), then momenta
(``y[N d:]``), so the ``2 f = 2 N d`` coordinates come as the conjugate blocks
``(q, p)``.  Positions are not wrapped into the box (pair separations use the
minimum image), so nearby trajectories stay nearby in the flat vector.  The
equations of motion are

.. math::
    \dot q_i = p_i / m_i, \qquad \dot p_i = F_i - \zeta p_i, \qquad
    \zeta = \frac{\sum_i F_i\cdot p_i/m_i}{\sum_i p_i^2/m_i},

with :math:`\zeta = 0` for Newtonian (NVE) dynamics and the Gaussian
isokinetic multiplier otherwise.  The isokinetic flow contracts phase space at
the rate :math:`\nabla\cdot\dot y = -(dN - 1)\zeta` (:meth:`MDODE.divergence`);
the Newtonian flow conserves phase volume.

:func:`md_rhs` evaluates a whole stack of states ``Y`` (n_traj, 2 N d) in one
compiled call (reference plus satellites), over all pairs with the minimum
image.  That is the right choice for the 16-36 atom systems of the Lyapunov
studies (at most 630 pairs) and is exact only if every box edge exceeds twice
the cutoff, which :class:`MDODE` checks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hybrid.core.box import Box
from hybrid.core.rk4 import rk4_step

from .potentials import PairPotential, pair_kernel
from .state import MDState, lattice_state


@njit(cache=True, inline="always")
def _separation(Y, s, i, j, lengths, dx):
    """Minimum-image separation :math:`q_i - q_j` of trajectory ``s`` of ``Y`` into ``dx``; returns its square."""
    d = lengths.shape[0]
    r2 = 0.0
    for a in range(d):
        x = Y[s, i * d + a] - Y[s, j * d + a]
        x -= lengths[a] * np.round(x / lengths[a])
        dx[a] = x
        r2 += x * x
    return r2


@njit(cache=True)
def md_rhs(Y, minv, kind, params, rc2, lengths, isokinetic, out):
    """Fill ``out`` (n_traj, 2 N d) with :math:`\\dot y` for every row of ``Y``; return the multipliers zeta.

    Parameters
    ----------
    Y : ndarray, shape (n_traj, 2 N d)
        Stacked phase-space states (layout in the module docstring).
    minv : ndarray, shape (N,)
        Inverse masses.
    kind, params, rc2
        Pair potential code, parameters and squared cutoff (any potential of
        :mod:`md.potentials`).
    lengths : ndarray, shape (d,)
        Periodic box edges, each > 2 r_cut.
    isokinetic : bool
        Add the Gaussian isokinetic friction.
    """
    n_traj = Y.shape[0]
    n = minv.shape[0]
    d = lengths.shape[0]
    nd = n * d
    zeta = np.zeros(n_traj)
    dx = np.empty(d)
    for s in range(n_traj):
        for i in range(n):
            for a in range(d):
                out[s, i * d + a] = Y[s, nd + i * d + a] * minv[i]
                out[s, nd + i * d + a] = 0.0
        for i in range(n - 1):
            for j in range(i + 1, n):
                r2 = _separation(Y, s, i, j, lengths, dx)
                if r2 < rc2:
                    fr = pair_kernel(kind, r2, params)[1]
                    for a in range(d):
                        out[s, nd + i * d + a] += fr * dx[a]
                        out[s, nd + j * d + a] -= fr * dx[a]
        if isokinetic:
            fp = 0.0
            pp = 0.0
            for i in range(n):
                for a in range(d):
                    pk = Y[s, nd + i * d + a]
                    fp += out[s, nd + i * d + a] * pk * minv[i]
                    pp += pk * pk * minv[i]
            z = fp / pp
            zeta[s] = z
            for k in range(nd):
                out[s, nd + k] -= z * Y[s, nd + k]
    return zeta


@njit(cache=True)
def md_energies(Y, minv, kind, params, rc2, lengths):
    """Kinetic and potential energy of every row of ``Y``: arrays ``(K, U)``, shape (n_traj,)."""
    n_traj = Y.shape[0]
    n = minv.shape[0]
    d = lengths.shape[0]
    nd = n * d
    kin = np.zeros(n_traj)
    pot = np.zeros(n_traj)
    dx = np.empty(d)
    for s in range(n_traj):
        for i in range(n):
            for a in range(d):
                kin[s] += 0.5 * Y[s, nd + i * d + a] ** 2 * minv[i]
        for i in range(n - 1):
            for j in range(i + 1, n):
                r2 = _separation(Y, s, i, j, lengths, dx)
                if r2 < rc2:
                    pot[s] += pair_kernel(kind, r2, params)[0]
    return kin, pot


@dataclass(frozen=True, eq=False)
class MDODE:
    """A periodic MD system as :math:`\\dot y = F(y)` on the flat phase space (module docstring).

    Parameters
    ----------
    potential : PairPotential
    box : Box
        Fully periodic, every edge > 2 ``potential.r_cut`` (minimum image).
    m : ndarray, shape (N,)
        Masses.
    isokinetic : bool
        Gaussian isokinetic friction (constant kinetic energy) instead of NVE.
    """

    potential: PairPotential
    box: Box
    m: np.ndarray
    isokinetic: bool = False

    def __post_init__(self):
        m = np.asarray(self.m, dtype=np.float64).ravel()
        if m.size < 2 or not np.all(np.isfinite(m)) or np.any(m <= 0):
            raise ValueError(f"m: must be at least 2 finite masses > 0, got {m.size} values")
        if not np.all(self.box.periodic):
            raise ValueError("box: must be periodic along every axis")
        if np.min(self.box.lengths) <= 2 * self.potential.r_cut:
            raise ValueError(f"box: every edge must be > 2 r_cut = {2 * self.potential.r_cut:g} "
                             f"for the minimum image, got {self.box.lengths.tolist()}")
        object.__setattr__(self, "m", m)
        object.__setattr__(self, "_minv", 1.0 / m)
        object.__setattr__(self, "_params", np.asarray(self.potential.params, dtype=np.float64))

    @classmethod
    def from_state(cls, state: MDState, potential: PairPotential, isokinetic: bool = False) -> "MDODE":
        return cls(potential, state.box, state.m, isokinetic)

    @property
    def n(self) -> int:
        return int(self.m.size)

    @property
    def dim(self) -> int:
        return self.box.dim

    @property
    def size(self) -> int:
        """Phase-space dimension 2 f = 2 N d."""
        return 2 * self.n * self.dim

    def pack(self, state: MDState) -> np.ndarray:
        """Flat phase-space vector ``(q, p)`` of an :class:`MDState` (p = m v)."""
        return np.concatenate([state.x.ravel(), (state.m[:, None] * state.v).ravel()]).astype(np.float64)

    def unpack(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions and momenta, each (N, d), of one flat state (views)."""
        nd = self.n * self.dim
        return y[:nd].reshape(self.n, self.dim), y[nd:].reshape(self.n, self.dim)

    def _call(self, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        Y2 = np.ascontiguousarray(np.atleast_2d(Y), dtype=np.float64)
        if Y2.shape[1] != self.size:
            raise ValueError(f"Y: rows must have length 2 N d = {self.size}, got {Y2.shape[1]}")
        out = np.empty_like(Y2)
        zeta = md_rhs(Y2, self._minv, self.potential.kind, self._params, self.potential.r_cut ** 2,
                      self.box.lengths, self.isokinetic, out)
        return out, zeta

    def rhs(self, t: float, Y: np.ndarray) -> np.ndarray:
        """:math:`\\dot y` for one state (2 N d,) or a stack (k, 2 N d); same shape out."""
        out = self._call(Y)[0]
        return out.reshape(np.shape(Y))

    def zeta(self, y: np.ndarray) -> float:
        """Gaussian isokinetic multiplier of one state (0 for NVE)."""
        return float(self._call(y)[1][0])

    def divergence(self, t: float, y: np.ndarray) -> float:
        """Phase-space divergence :math:`\\nabla\\cdot\\dot y = -(dN - 1)\\zeta` of one state."""
        return -(self.dim * self.n - 1) * self.zeta(y) if self.isokinetic else 0.0

    def energies(self, Y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Kinetic and potential energies ``(K, U)`` of each row of a stack (k, 2 N d)."""
        Y2 = np.ascontiguousarray(np.atleast_2d(Y), dtype=np.float64)
        return md_energies(Y2, self._minv, self.potential.kind, self._params, self.potential.r_cut ** 2,
                           self.box.lengths)

    def observe(self, t: float, y: np.ndarray) -> np.ndarray:
        """``[K, U, Px, Py(, Pz)]`` of one state: the quantities the dynamics conserves."""
        k, u = self.energies(y)
        return np.concatenate([[k[0], u[0]], self.unpack(y)[1].sum(axis=0)])

    def psi6(self, y: np.ndarray) -> float:
        r"""Global bond-orientational order :math:`|\langle e^{6 i\theta_{jk}}\rangle|` (2D).

        Neighbours are the atoms within 1.2 triangular-lattice spacings
        :math:`a = (2/\sqrt3\rho)^{1/2}`; 1 for a perfect triangular lattice,
        about 0.1-0.3 for a small periodic fluid.
        """
        if self.dim != 2:
            raise ValueError(f"psi6: defined for 2D systems, got dim = {self.dim}")
        q = self.unpack(np.asarray(y, dtype=np.float64))[0]
        a = np.sqrt(2.0 / (np.sqrt(3.0) * self.n / self.box.volume))
        d = q[:, None, :] - q[None, :, :]
        d -= self.box.lengths * np.round(d / self.box.lengths)
        r = np.hypot(d[..., 0], d[..., 1])
        nb = (r > 0) & (r < 1.2 * a)
        bond = np.exp(6j * np.arctan2(d[..., 1], d[..., 0])) * nb
        return float(abs(np.mean(bond.sum(axis=1) / np.maximum(nb.sum(axis=1), 1))))

    def integrate(self, y: np.ndarray, dt: float, steps: int) -> np.ndarray:
        """Advance one state ``steps`` RK4 steps of ``dt`` (the integrator of the Lyapunov runs)."""
        y = np.asarray(y, dtype=np.float64)
        for k in range(steps):
            y = rk4_step(self.rhs, k * dt, y, dt)
        return y


#: The two Posch-potential cases of the Lyapunov study (reduced units).  The solid is a
#: triangular crystal: bond order psi6 ~ 0.88 and a bounded mean-square displacement
#: (~0.006 sigma^2, 16 and 36 atoms), with lambda_1 ~ 1 so that its spectrum converges.
STATES = {"fluid": {"rho": 1.0, "kT": 1.0}, "solid": {"rho": 1.4, "kT": 0.5}}


def posch_system(n: int, rho: float, kT: float, seed: int, equil: int, dt: float,
                 potential: PairPotential | None = None) -> tuple[MDODE, np.ndarray]:
    r"""A Newtonian Posch-potential system of ``n`` atoms at the energy of the isokinetic state (rho, kT).

    Starts from :func:`md.state.lattice_state` (triangular lattice, Maxwell
    velocities, zero momentum) and runs ``equil`` Gaussian-isokinetic RK4 steps
    at ``kT`` (``equil >= 20``), averaging the potential energy over the second
    half.  The momenta are then scaled so that the total energy is
    :math:`E = (d/2) N kT + \langle U\rangle_{kT}`, so that the NVE run that
    follows has, by equipartition, the mean kinetic temperature ``kT``.
    Returns the NVE system and the state ``y0``.  ``potential`` defaults to the
    paper's Posch potential; any potential of :mod:`md.potentials` works.
    """
    from .potentials import Posch

    if not (isinstance(equil, int) and equil >= 20):
        raise ValueError(f"equil: must be an integer >= 20, got {equil!r}")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt: must be > 0, got {dt}")
    pot = potential or Posch()
    state = lattice_state(n, rho, kT, seed=seed)
    iso = MDODE.from_state(state, pot, isokinetic=True)
    y = iso.integrate(iso.pack(state), dt, equil - equil // 2)
    chunk = max(equil // 20, 1)
    u = []
    done = 0
    while done < equil // 2:
        k = min(chunk, equil // 2 - done)
        y = iso.integrate(y, dt, k)
        done += k
        u.append(iso.energies(y)[1][0])
    kin, pot_now = iso.energies(y)
    k_target = 0.5 * iso.dim * iso.n * kT + np.mean(u) - pot_now[0]
    if k_target <= 0:
        raise ValueError(f"equil: the potential energy fluctuates too much to set E at kT = {kT:g}; "
                         "use more atoms or a longer equilibration")
    iso.unpack(y)[1][:] *= np.sqrt(k_target / kin[0])
    return MDODE.from_state(state, pot, isokinetic=False), y
