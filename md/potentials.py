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
kernel, one branch in :func:`pair_kernel` and in :func:`md.forces.accumulate_pairs`,
and a constructor here.  Every analytic potential keeps ``(epsilon, sigma)`` as its
first two parameters; :func:`make_potential` builds one by name (``posch``,
``lj``, ``holian-lj``).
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


@njit(cache=True, inline="always")
def lj_kernel(r2, params):
    r"""Lennard-Jones truncated and shifted at :math:`r_c`:
    :math:`\phi = 4\epsilon[(\sigma/r)^{12} - (\sigma/r)^6] - \phi_{LJ}(r_c)` for :math:`r < r_c`.

    ``params = (epsilon, sigma, r_c, sigma^2, 4 epsilon, 24 epsilon, r_c^2, phi_LJ(r_c))``
    (see :func:`LennardJones`).  :math:`-\phi'/r = 24\epsilon(2 s^{12} - s^6)/r^2`,
    :math:`s = \sigma/r`; one division, no square root.  The force jumps to zero at :math:`r_c`.
    """
    inside = r2 < params[6]
    inv = 1.0 / r2
    q = params[3] * inv
    q6 = q * q * q
    phi = params[4] * q6 * (q6 - 1.0) - params[7]
    fr = params[5] * q6 * (2.0 * q6 - 1.0) * inv
    return (phi if inside else 0.0), (fr if inside else 0.0)


@njit(cache=True, inline="always")
def holian_lj_kernel(r2, params):
    r"""Holian-Ravelo splined Lennard-Jones (see :func:`HolianLJ` for the form and A, B).

    ``params = (epsilon, sigma, r_c, sigma^2, 4 epsilon, 24 epsilon, r_c^2, r_s^2, A, B)``
    (``r_c^2`` at the same place as in :func:`lj_kernel`).  Lennard-Jones for
    :math:`r < r_s`, :math:`A (r_c - r)^2 + B (r_c - r)^3` for :math:`r_s \le r < r_c`,
    zero beyond; both branches are computed and one selected, with one division
    (:math:`1/r = r \cdot r^{-2}`) and one square root.
    """
    inv = 1.0 / r2
    q = params[3] * inv
    q6 = q * q * q
    phi_lj = params[4] * q6 * (q6 - 1.0)
    fr_lj = params[5] * q6 * (2.0 * q6 - 1.0) * inv
    r = np.sqrt(r2)
    s = max(params[2] - r, 0.0)
    phi_sp = s * s * (params[8] + params[9] * s)
    fr_sp = s * (2.0 * params[8] + 3.0 * params[9] * s) * (r * inv)
    inner = r2 < params[7]
    return (phi_lj if inner else phi_sp), (fr_lj if inner else fr_sp)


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


POSCH, TABLE, WEIGHT, LJ, HOLIAN_LJ = 0, 1, 2, 3, 4


@njit(cache=True, inline="always")
def pair_kernel(kind, r2, params):
    """Dispatch to the scalar kernel of potential ``kind``; returns ``(phi, -phi'/r)``.

    Inlined (numba IR inlining) so that the ``kind`` test is hoisted out of the
    pair loop; a called dispatcher cost more than the Posch arithmetic itself.
    """
    if kind == POSCH:
        return posch_kernel(r2, params)
    if kind == LJ:
        return lj_kernel(r2, params)
    if kind == HOLIAN_LJ:
        return holian_lj_kernel(r2, params)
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
    _check_eps_sigma(epsilon, sigma)
    params = [epsilon, sigma, 1.0 / sigma**2, 100.0 * epsilon, 800.0 * epsilon / sigma**2]
    return PairPotential(POSCH, np.array(params, dtype=np.float64), float(sigma), "posch")


def _check_eps_sigma(epsilon: float, sigma: float) -> None:
    if not (epsilon > 0 and np.isfinite(epsilon)):
        raise ValueError(f"epsilon: must be > 0, got {epsilon}")
    if not (sigma > 0 and np.isfinite(sigma)):
        raise ValueError(f"sigma: must be > 0, got {sigma}")


def lj_energy(r, epsilon: float = 1.0, sigma: float = 1.0):
    """The untruncated Lennard-Jones energy ``4 eps [(sigma/r)^12 - (sigma/r)^6]``."""
    s6 = (sigma / np.asarray(r, dtype=np.float64)) ** 6
    return 4.0 * epsilon * s6 * (s6 - 1.0)


def LennardJones(epsilon: float = 1.0, sigma: float = 1.0, r_cut: float = 2.5) -> PairPotential:
    r"""Lennard-Jones truncated and shifted at ``r_cut`` [sigma units times sigma]:

    .. math::
        \phi(r) = 4\epsilon[(\sigma/r)^{12} - (\sigma/r)^6] - \phi_{LJ}(r_c),\quad r < r_c,

    zero beyond (LAMMPS ``pair_style lj/cut`` with ``pair_modify shift yes``).  The
    energy is continuous at :math:`r_c`; the force jumps there by
    :math:`-\phi_{LJ}'(r_c)` (0.039 eps/sigma at the default 2.5 sigma).
    """
    _check_eps_sigma(epsilon, sigma)
    if not (np.isfinite(r_cut) and r_cut > 2.0 ** (1.0 / 6.0) * sigma):
        raise ValueError(f"r_cut: must be > 2^(1/6) sigma = {2.0 ** (1 / 6) * sigma:.6g} "
                         f"(beyond the minimum), got {r_cut}")
    shift = float(lj_energy(r_cut, epsilon, sigma))
    params = [epsilon, sigma, r_cut, sigma ** 2, 4.0 * epsilon, 24.0 * epsilon, r_cut ** 2, shift]
    return PairPotential(LJ, np.array(params, dtype=np.float64), float(r_cut), "lj")


#: Holian-Ravelo constants: r_s = (26/7)^(1/6) sigma, r_c = (67/48) r_s and
#: A = -(24192/3211) eps/r_s^2, B = (387072/61009) eps/r_s^3 (derivation in :func:`HolianLJ`).
HOLIAN_RS = (26.0 / 7.0) ** (1.0 / 6.0)
HOLIAN_RC_OVER_RS = 67.0 / 48.0
HOLIAN_A = -24192.0 / 3211.0
HOLIAN_B = 387072.0 / 61009.0


def HolianLJ(epsilon: float = 1.0, sigma: float = 1.0) -> PairPotential:
    r"""Holian and Ravelo's splined Lennard-Jones potential [1], the potential of the 2D
    fracture runs of Abraham et al. [2]:

    .. math::
        \phi(r) = 4\epsilon[(\sigma/r)^{12} - (\sigma/r)^6],\ r < r_s;\qquad
        \phi(r) = A (r_c - r)^2 + B (r_c - r)^3,\ r_s \le r < r_c;\qquad 0,\ r \ge r_c,

    with the inflection point :math:`r_s = (26/7)^{1/6}\sigma \approx 1.2445\sigma` and
    :math:`r_c = (67/48) r_s \approx 1.7371\sigma`.

    Derivation.  The cubic vanishes with its slope at :math:`r_c` by construction.  With
    :math:`h = r_c - r_s`, :math:`p = \phi_{LJ}(r_s) = -(133/169)\epsilon` and
    :math:`q = \phi_{LJ}'(r_s) = (504/169)\epsilon/r_s`, matching value and slope at
    :math:`r_s` gives

    .. math::
        A = (3p + q h)/h^2, \qquad B = -(2p + q h)/h^3 .

    The spline's second derivative at :math:`r_s` is :math:`-(6p + 4 q h)/h^2`; the
    Lennard-Jones one is zero (inflection point), so it is continuous only if
    :math:`h = -3p/(2q) = (19/48) r_s`, i.e. :math:`r_c = (67/48) r_s`: that is where
    the 67/48 comes from.  Then

    .. math::
        A = -\frac{24192}{3211}\frac{\epsilon}{r_s^2} \approx -4.8649\,\epsilon/\sigma^2,\qquad
        B = \frac{387072}{61009}\frac{\epsilon}{r_s^3} \approx 3.2920\,\epsilon/\sigma^3 .

    (In powers of ``r - r_c`` the cubic coefficient changes sign.)  Only
    the nearest neighbours of the triangular crystal (``a = 2^(1/6) sigma``) interact:
    the second shell at ``sqrt(3) a = 1.944 sigma`` lies beyond r_c.

    References
    ----------
    1. B. L. Holian and R. Ravelo, Phys. Rev. B 51, 11275 (1995), doi:10.1103/PhysRevB.51.11275
    2. F. F. Abraham, D. Brodbeck, R. A. Rafey and W. E. Rudge, Phys. Rev. Lett. 73, 272
       (1994), doi:10.1103/PhysRevLett.73.272
    """
    _check_eps_sigma(epsilon, sigma)
    r_s = HOLIAN_RS * sigma
    r_c = HOLIAN_RC_OVER_RS * r_s
    a = HOLIAN_A * epsilon / r_s ** 2
    b = HOLIAN_B * epsilon / r_s ** 3
    params = [epsilon, sigma, r_c, sigma ** 2, 4.0 * epsilon, 24.0 * epsilon, r_c ** 2, r_s ** 2, a, b]
    return PairPotential(HOLIAN_LJ, np.array(params, dtype=np.float64), float(r_c), "holian-lj")


#: Names accepted by :func:`make_potential` (and ``--potential`` on the command line).
POTENTIAL_NAMES = ("posch", "lj", "holian-lj")


def make_potential(name: str, epsilon: float = 1.0, sigma: float = 1.0,
                   r_cut: float | None = None) -> PairPotential:
    """The potential called ``name`` (one of :data:`POTENTIAL_NAMES`).

    ``r_cut`` is the user cutoff of ``lj`` (default 2.5 sigma); the other two fix
    their own range, and giving it there is an error.
    """
    if name not in POTENTIAL_NAMES:
        raise ValueError(f"potential: must be one of {', '.join(POTENTIAL_NAMES)}, got {name!r}")
    if name == "lj":
        return LennardJones(epsilon, sigma, 2.5 * sigma if r_cut is None else r_cut)
    if r_cut is not None:
        raise ValueError(f"r_cut: only the 'lj' potential takes a cutoff; {name!r} fixes its own")
    return Posch(epsilon, sigma) if name == "posch" else HolianLJ(epsilon, sigma)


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
