r"""Mechanical loading and heat baths on groups of atoms: grips and a Langevin thermostat.

* :class:`Grip`: atoms whose velocity is programmed (LAMMPS ``velocity ... set`` with
  ``fix setforce 0 0 0``).  Their pair forces are set to zero after every force
  evaluation, so the kicks leave their velocity at the set value and they move
  rigidly.  To hold them on that path the grips exert the force :math:`-\mathbf F_i` on
  each grip atom, so that they do work on the system at the rate

  .. math::  \dot W = -\sum_{i\in\mathrm{grips}} \mathbf F_i\cdot\mathbf v_i ,

  booked by the trapezoid rule over each step (:func:`force_powers`).
* :class:`Langevin`: after each velocity-Verlet step, the velocities of the chosen
  atoms are updated exactly by the Ornstein-Uhlenbeck part of Langevin's equation
  :math:`\dot{\mathbf v} = -\mathbf v/\tau + \sqrt{2kT/(m\tau)}\,\boldsymbol\xi(t)` over the
  step :math:`h`:

  .. math::  \mathbf v \leftarrow c_1\mathbf v + \sqrt{(1 - c_1^2)\,kT/m}\;\mathbf g,\qquad c_1 = e^{-h/\tau},

  with standard normal :math:`\mathbf g` drawn from the thermostat's own
  ``numpy.random.Generator`` (seeded) and passed into the compiled loop as an array
  (never numba's global generator).  The kinetic energy this removes is booked as
  heat :math:`Q` (:func:`langevin_step`).

The energy ledger :math:`W = \Delta K + \Delta U + Q + \delta_{\mathrm{int}}` separates what
is exact bookkeeping of the discrete scheme from the integrator's own error.  A step
:math:`h` kicks the free atoms with :math:`\mathbf F^n`, drifts every atom by
:math:`h\mathbf v^{n+1/2}` (the grips by :math:`h\mathbf v_g` exactly), kicks with
:math:`\mathbf F^{n+1}`, then applies the bath.  Exactly, in the algebra of the kicks,

.. math::
    K^{n+1} - K^n = \tfrac h2\sum_{\mathrm{free}}(\mathbf F^n + \mathbf F^{n+1})\cdot\mathbf v^{n+1/2}
    + B^{n+1} - B^n - q_n,\qquad B = \tfrac{h^2}{8}\sum_{\mathrm{free}} |\mathbf F|^2/m,

and the grips' trapezoid work :math:`W_n = -\tfrac h2\sum_{\mathrm{grips}}(\mathbf F^n +
\mathbf F^{n+1})\cdot\mathbf v_g` is the pair forces' work on the grips' actual displacement.
With :math:`D = \sum_n \tfrac h2\sum_{\mathrm{all}}(\mathbf F^n + \mathbf F^{n+1})\cdot\mathbf
v^{n+1/2}`, the pair forces' work along the path the scheme took, the ledger closes with

.. math::  \delta_{\mathrm{int}} = -(\Delta U + D + \Delta B):

the change of U that the forces' trapezoid work along the discrete path misses
(:math:`O(h^3)` per step, :math:`O(h^2)` over a run) and the change of the kinetic offset B
(bounded, :math:`O(h^2)`), both the integrator's.  Everything else is exact, so
:math:`W - \Delta K - \Delta U - Q - \delta_{\mathrm{int}}` is round-off: it checks that the
kicks, the grips and the bath do what the ledger books.  :func:`force_powers` gives the
grips' power, the pair forces' power on all atoms and :math:`\sum|\mathbf F|^2/m` at each
force evaluation; :func:`power` the forces' power after the opening kick.

Groups are index arrays (or boolean masks) into the state's atoms; grips and thermostat
groups must not overlap.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit


def group_indices(atoms, n: int, name: str) -> np.ndarray:
    """Sorted unique atom indices of a group given as indices or a boolean mask of length ``n``."""
    a = np.asarray(atoms)
    if a.dtype == np.bool_:
        if a.shape != (n,):
            raise ValueError(f"{name}: a boolean mask must have one entry per atom ({n}), got {a.shape}")
        a = np.flatnonzero(a)
    a = np.unique(a.astype(np.int64).ravel())
    if a.size == 0:
        raise ValueError(f"{name}: the group is empty")
    if a[0] < 0 or a[-1] >= n:
        raise ValueError(f"{name}: atom indices must be in 0..{n - 1}, got {a[0]}..{a[-1]}")
    return a


@dataclass(frozen=True, eq=False)
class Grip:
    """Atoms ``atoms`` moved at the programmed ``velocity``: one vector (dim,) for all, or (len, dim).

    A profile such as ``v_y = rate (y - h/2)`` is given per atom.
    """

    atoms: np.ndarray
    velocity: np.ndarray

    def resolve(self, n: int, dim: int) -> tuple[np.ndarray, np.ndarray]:
        """Indices and per-atom velocities (len, dim), checked."""
        idx = group_indices(self.atoms, n, "grip atoms")
        v = np.asarray(self.velocity, dtype=np.float64)
        if v.shape == (dim,):
            v = np.broadcast_to(v, (idx.size, dim))
        elif v.shape != (idx.size, dim):
            raise ValueError(f"grip velocity: must have shape ({dim},) or ({idx.size}, {dim}), got {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ValueError("grip velocity: must be finite")
        return idx, np.array(v)


@dataclass(eq=False)
class Langevin:
    """Langevin heat bath at ``kT`` with relaxation time ``damping`` [sigma (m/eps)^(1/2)] on ``atoms``.

    ``seed`` seeds the thermostat's own generator; it advances with the run, so a
    continued run draws fresh numbers.
    """

    kT: float
    damping: float
    atoms: np.ndarray
    seed: int = 0
    rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self):
        if not (np.isfinite(self.kT) and self.kT >= 0):
            raise ValueError(f"kT: must be >= 0, got {self.kT}")
        if not (np.isfinite(self.damping) and self.damping > 0):
            raise ValueError(f"damping: must be > 0, got {self.damping}")
        self.rng = np.random.default_rng(self.seed)

    def coefficients(self, dt: float) -> np.ndarray:
        """``(c1, kT)`` of the update in the module docstring for a step ``dt``."""
        return np.array([np.exp(-dt / self.damping), self.kT])

    def todict(self) -> dict:
        return {"thermostat": "langevin", "kT": self.kT, "damping": self.damping, "seed": self.seed}


@njit(cache=True)
def force_powers(f, v, minv, gripped):
    """At a force evaluation, with ``v`` the half-step velocities: ``(P, Fv, G)``, then the
    forces on gripped atoms zeroed (in place).

    ``P = -sum_grips F.v`` (the grips' power), ``Fv = sum_all F.v`` (the pair forces' power on
    every atom, grips included) and ``G = sum_free |F|^2 / m`` (module docstring).
    """
    n, dim = f.shape
    p = 0.0
    fv = 0.0
    g = 0.0
    for i in range(n):
        for a in range(dim):
            fv += f[i, a] * v[i, a]
        if gripped[i]:
            for a in range(dim):
                p -= f[i, a] * v[i, a]
                f[i, a] = 0.0
        else:
            for a in range(dim):
                g += f[i, a] * f[i, a] * minv[i]
    return p, fv, g


@njit(cache=True)
def power(f, v):
    """``sum F . v`` over all atoms."""
    n, dim = f.shape
    p = 0.0
    for i in range(n):
        for a in range(dim):
            p += f[i, a] * v[i, a]
    return p


def integrator_error(u, u0, force_work, offset, offset0):
    r"""The ledger's :math:`\delta_{int} = -(\Delta U + D + \Delta B)` (module docstring), elementwise."""
    return -((u - u0) + force_work + (offset - offset0))


@njit(cache=True)
def langevin_step(v, m, slot, noise, c1, kT):
    """Ornstein-Uhlenbeck update of atoms with ``slot[i] >= 0`` using ``noise[slot[i]]``; return the heat.

    The heat is the kinetic energy removed, ``K_before - K_after`` of those atoms.
    """
    n, dim = v.shape
    c2 = np.sqrt(max(1.0 - c1 * c1, 0.0) * kT)
    q = 0.0
    for i in range(n):
        k = slot[i]
        if k < 0:
            continue
        s = c2 / np.sqrt(m[i])
        for a in range(dim):
            old = v[i, a]
            new = c1 * old + s * noise[k, a]
            v[i, a] = new
            q += 0.5 * m[i] * (old * old - new * new)
    return q


@njit(cache=True)
def first_outside(x, lengths, periodic):
    """Index of the first atom outside ``[0, L_a)`` along a bounded axis, or -1."""
    n, dim = x.shape
    for a in range(dim):
        if periodic[a]:
            continue
        L = lengths[a]
        for i in range(n):
            y = x[i, a]
            if not (0.0 <= y < L):  # also catches NaN
                return i
    return -1


@njit(cache=True)
def cut_pairs(start, jlist, image, side):
    """The half list without the pairs across a seed crack: ``side[i] * side[j] < 0``.

    ``side`` (n,) labels the atoms on the two faces of a seed crack +1 and -1 (0 for
    all others), fixed when the crack is made, as LAMMPS's ``neigh_modify exclude``
    between two groups does in ``examples/crack``.  Applied when the list is built,
    so the force loop itself is unchanged and a run without a crack pays nothing.
    """
    n = start.shape[0] - 1
    new_start = np.empty_like(start)
    nj = np.empty_like(jlist)
    ni = np.empty_like(image)
    q = 0
    for i in range(n):
        new_start[i] = q
        si = side[i]
        for p in range(start[i], start[i + 1]):
            j = jlist[p]
            if si * side[j] < 0:
                continue
            nj[q] = j
            ni[q] = image[p]
            q += 1
    new_start[n] = q
    return new_start, nj[:q].copy(), ni[:q].copy()
