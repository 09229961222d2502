"""Pair potentials behind one small interface.

A potential is a :class:`PairPotential` holding a ``kind`` code, a parameter
array and a cutoff, plus a module-level ``@njit`` scalar kernel
``kernel(r2, params) -> (u, f_over_r)`` returning the pair energy ``phi(r)`` and
``-phi'(r)/r`` at squared distance ``r2`` (exactly zero at and beyond the cutoff: the force loop does not test it).  Working with
``r2`` lets potentials that are polynomials in ``r^2`` (the Posch potential)
avoid the square root.

The force loop calls :func:`pair_kernel`, which dispatches on ``kind``.  We use a
code rather than passing the kernel function itself into the compiled loop
because numba cannot cache functions that take other functions as arguments:
that cost about 10 s of compilation in every process.  Adding a potential means a
kernel, one branch in :func:`pair_kernel`, and a constructor here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hybrid.core.kernels import WeightFunction, weight_and_derivative


@njit(cache=True, inline="always")
def posch_kernel(r2, params):
    r"""Posch potential :math:`\phi = 100\epsilon (1 - r^2/\sigma^2)^4`, :math:`r<\sigma`.

    ``params = (epsilon, sigma, 1/sigma^2, 100 epsilon, 800 epsilon/sigma^2)``
    (the last three precomputed by :func:`Posch`).  Returns ``(phi, -phi'/r)``
    with :math:`-\phi'/r = 800\epsilon (1 - r^2/\sigma^2)^3 / \sigma^2`.
    """
    t = max(1.0 - r2 * params[2], 0.0)  # branch-free cutoff: zero for r >= sigma
    t3 = t * t * t
    return params[3] * t3 * t, params[4] * t3


@njit(cache=True, inline="always")
def table_kernel(r2, params):
    """Linear interpolation in ``r`` of a tabulated ``(phi, F)``.

    ``params = (r_min, r_max, n, phi_0..phi_{n-1}, F_0..F_{n-1})`` on a uniform
    grid in ``r``; zero at and beyond ``r_max``.  Used for potentials given as
    numbers and for the LAMMPS ``pair_style table`` comparison.
    """
    r_min, r_max, n = params[0], params[1], int(params[2])
    if r2 >= r_max * r_max:
        return 0.0, 0.0
    r = np.sqrt(r2)
    h = (r_max - r_min) / (n - 1)
    s = (r - r_min) / h
    k = min(max(int(s), 0), n - 2)
    t = s - k
    phi = (1.0 - t) * params[3 + k] + t * params[4 + k]
    f = (1.0 - t) * params[3 + n + k] + t * params[4 + n + k]
    return phi, f / r


@njit(cache=True)
def weight_kernel(r2, params):
    r"""An SPH weight function as a pair potential, :math:`\phi = A\,w(r)` (section 7 of the paper).

    ``params = (A, dr, code, dim, norm)`` (see :mod:`hybrid.core.kernels`).
    """
    dr = params[1]
    if r2 >= dr * dr:
        return 0.0, 0.0
    r = np.sqrt(r2)
    w, dw = weight_and_derivative(int(params[2]), r, dr, params[4])
    return params[0] * w, (-params[0] * dw / r if r > 0.0 else 0.0)


POSCH, TABLE, WEIGHT = 0, 1, 2


@njit(cache=True, inline="always")
def pair_kernel(kind, r2, params):
    """Dispatch to the scalar kernel of potential ``kind``; returns ``(phi, -phi'/r)``.

    Inlined (numba IR inlining) so that the ``kind`` test is hoisted out of the
    pair loop; a called dispatcher cost more than the Posch arithmetic itself.
    """
    if kind == POSCH:
        return posch_kernel(r2, params)
    if kind == WEIGHT:
        return weight_kernel(r2, params)
    return table_kernel(r2, params)


@njit(cache=True)
def evaluate(kind, r, params):
    """Vectorised ``(phi(r), F(r))``, with ``F = -dphi/dr``."""
    u = np.empty_like(r)
    f = np.empty_like(r)
    for k in range(r.shape[0]):
        a, b = pair_kernel(kind, r[k] * r[k], params)
        u[k] = a
        f[k] = b * r[k]
    return u, f


@dataclass(frozen=True, eq=False)
class PairPotential:
    """A radial pair potential: kernel code ``kind``, ``params`` and cutoff ``r_cut`` [sigma]."""

    kind: int
    params: np.ndarray
    r_cut: float
    name: str = "pair"

    def __call__(self, r) -> tuple[np.ndarray, np.ndarray]:
        """Energy ``phi(r)`` and radial force ``-dphi/dr`` at distances ``r``."""
        r = np.atleast_1d(np.asarray(r, dtype=np.float64))
        return evaluate(self.kind, r, np.asarray(self.params, dtype=np.float64))

    def todict(self) -> dict:
        return {"name": self.name, "r_cut": self.r_cut,
                "params": np.asarray(self.params).tolist() if self.kind != TABLE else "table"}


def Posch(epsilon: float = 1.0, sigma: float = 1.0) -> PairPotential:
    """The Posch potential of the paper, ``100 eps (1 - (r/sigma)^2)^4`` for ``r < sigma``.

    Three derivatives vanish at the cutoff ``r = sigma`` [1]; the interaction is
    purely repulsive, ``phi(0.8269 sigma) = eps``.

    References
    ----------
    1. H. A. Posch and W. G. Hoover, Phys. Rev. A 39, 2175 (1989),
       doi:10.1103/PhysRevA.39.2175
    """
    if not (epsilon > 0 and np.isfinite(epsilon)):
        raise ValueError(f"epsilon: must be > 0, got {epsilon}")
    if not (sigma > 0 and np.isfinite(sigma)):
        raise ValueError(f"sigma: must be > 0, got {sigma}")
    params = [epsilon, sigma, 1.0 / sigma**2, 100.0 * epsilon, 800.0 * epsilon / sigma**2]
    return PairPotential(POSCH, np.array(params, dtype=np.float64), float(sigma), "posch")


def Tabulated(r: np.ndarray, phi: np.ndarray, force: np.ndarray, name: str = "table") -> PairPotential:
    """A potential from values ``phi(r)`` and ``F(r) = -dphi/dr`` on a uniform grid ``r``."""
    r = np.asarray(r, dtype=np.float64)
    if r.ndim != 1 or r.size < 2 or np.any(np.diff(r) <= 0) or r[0] <= 0:
        raise ValueError("table: r must be an increasing uniform grid of at least 2 positive points")
    if not np.allclose(np.diff(r), r[1] - r[0], rtol=1e-9, atol=0):
        raise ValueError("table: r must be uniformly spaced")
    params = np.concatenate([[r[0], r[-1], r.size], np.asarray(phi, float), np.asarray(force, float)])
    return PairPotential(TABLE, params, float(r[-1]), name)


def WeightFunctionPotential(amplitude: float, dr: float, kernel: str = "lucy",
                            dim: int = 2) -> PairPotential:
    """The SPH weight function ``kernel`` of range ``dr`` as a pair potential ``amplitude * w(r)``.

    With ``amplitude = 2 K m^2`` this is the molecular dynamics that the SPH
    equations of an isentropic 2D ideal gas ``P = K rho^2`` reduce to (section 7
    of the paper; checked to round-off in ``tests/test_sph_md_equivalence.py``).
    """
    if not (np.isfinite(amplitude) and amplitude > 0):
        raise ValueError(f"amplitude: must be > 0, got {amplitude}")
    wf = WeightFunction(kernel, dr, dim)
    params = np.array([amplitude, wf.dr, wf.code, wf.dim, wf.norm], dtype=np.float64)
    return PairPotential(WEIGHT, params, wf.dr, f"weight-{wf.name}")
