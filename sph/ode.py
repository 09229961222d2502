r"""The paper's smoothed-particle Lyapunov case (Figure 5) as an ODE for :mod:`hybrid.core.lyapunov`.

Sixteen particles of a two-dimensional ideal gas (:math:`P = \rho e`), inviscid
and non-conducting, in a periodic :math:`4 \times \sqrt{12}` box, starting from
the 4 x 4 triangular arrangement (unit spacing), with Lucy's weight function
of range ``dr``.  The flat state ``(x, y, v_x, v_y, e)`` of every particle
(layout of :mod:`sph.state`) has 80 components; :meth:`sph.SPHSystem.rhs`
gives its time derivative and takes stacks of states (reference plus
satellites).  Ranges above half the box height (1.73) are the interesting
ones; the neighbour list includes every periodic image within ``dr``.

Two exact properties of this flow, used as checks:

* Entropy per particle: with the summation density and
  :math:`\dot e_i = (P_i/\rho_i^2)\,\dot\rho_i`, the ideal gas has
  :math:`\dot e_i = (e_i/\rho_i)\dot\rho_i`, so :math:`s_i = e_i/\rho_i` is a
  constant of the motion for every particle (:func:`entropies`).  The
  positions and velocities then move as a Hamiltonian system with the pair
  potential :math:`m_i m_j (s_i + s_j) w(r_{ij})` (section 7 of the paper).
* Phase-space divergence: only :math:`\partial\dot e_i/\partial e_i =
  \dot\rho_i/\rho_i` is non-zero, so :math:`\nabla\cdot F = \sum_i d\ln\rho_i/dt`
  (:func:`divergence`) and the sum of all 80 exponents over a run of length T
  is exactly :math:`\sum_i \ln[\rho_i(T)/\rho_i(0)]/T`, which tends to zero.

So the spectrum has 16 vanishing exponents from the entropies, 6 from energy,
time translation, momentum and centre-of-mass translation (as in MD), and 29
conjugate pairs :math:`\pm\lambda`.

Resolving the zeros (:func:`zero_exponents`): :func:`jvp` is the exact tangent
map (forward-mode linearisation of the pair sums, checked against finite
differences), for ``method="tangent"`` without a satellite offset.  The 22 zeros
approach 0 only like :math:`\ln T/T`, and the smallest non-zero exponents are
about 0.01, so they are also removed exactly: the 19 constants of motion
(:func:`conserved_gradients`) by restricting the tangent vectors to
:math:`\ker dC`, the flow direction and the two translations
(:func:`invariant_directions`) by projecting them out
(:func:`hybrid.core.lyapunov.quotient_projection`); the 58 exponents left are
the 29 non-zero pairs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction, shape_second
from hybrid.core.neighbours import build_half_list

from .eos import IdealGas2D
from .equations import summation_density
from .state import SPHState, unpack
from .system import SPHParams, SPHSystem

#: Box of the paper's case: width 4, height sqrt(12) (4 rows of a unit triangular lattice).
BOX = (4.0, float(np.sqrt(12.0)))


def paper_gas(dr: float, internal: float = 16.0, kinetic: float = 1.0, seed: int = 1,
              kernel: str = "lucy") -> tuple[SPHSystem, np.ndarray]:
    """The 16-particle periodic ideal gas of Figure 5 and its initial flat state.

    Unit masses on the 4 x 4 triangular arrangement; equal internal energies
    ``e_i = internal / 16``; Gaussian random velocities (``seed``) with zero
    total momentum scaled to the kinetic energy ``kinetic``.  The paper's two
    cases are ``(internal, kinetic) = (16, 1)`` and ``(1, 16)``.
    """
    for name, value in (("dr", dr), ("internal", internal), ("kinetic", kinetic)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name}: must be > 0, got {value}")
    i, j = np.meshgrid(np.arange(4), np.arange(4), indexing="xy")
    x = np.column_stack([(i + 0.5 * (j % 2) + 0.25).ravel(), (np.sqrt(3.0) / 2.0 * (j + 0.5)).ravel()])
    v = np.random.default_rng(seed).standard_normal((16, 2))
    v -= v.mean(axis=0)
    v *= np.sqrt(kinetic / (0.5 * np.sum(v * v)))
    state = SPHState(x, v, internal / 16.0, 1.0, Box(BOX))
    system = SPHSystem(state, SPHParams(WeightFunction(kernel, float(dr), 2), eos=IdealGas2D()))
    return system, state.pack()


def _check(system: SPHSystem) -> None:
    p = system.params
    if not isinstance(p.eos, IdealGas2D) or p.transport.viscous or p.transport.conducting \
            or system.has_boundary:
        raise ValueError("system: divergence and entropies need an inviscid, non-conducting "
                         "ideal gas without boundary particles")


def divergence(system: SPHSystem, y: np.ndarray) -> float:
    r""":math:`\nabla\cdot F = \sum_i \dot\rho_i/\rho_i = -\sum_i \mathrm{tr}\langle\nabla v\rangle_i` at ``y``."""
    _check(system)
    return float(-np.trace(system.fields(y).grad_v, axis1=1, axis2=2).sum())


def entropies(system: SPHSystem, y: np.ndarray) -> np.ndarray:
    r"""The constants of motion :math:`s_i = e_i/\rho_i` (equal to :math:`P_i/\rho_i^2`), shape (n,)."""
    _check(system)
    return unpack(np.asarray(y, dtype=np.float64), system.n, system.dim)[2] / system.fields(y).rho


# ---------------------------------------------------------------- exact tangent map (jvp)

@njit(cache=True)
def _linearised_rhs(code, dr, norm, pstart, pj, pf, pd, m, rho, e, v, V, out):
    r"""Forward-mode linearisation of the inviscid ideal-gas SPH equations, for every row of ``V``.

    Pair data from :func:`sph.equations.summation_density` (``pf`` = w'/r,
    ``pd`` = d); state order, flat layout of :mod:`sph.state`.  For a tangent
    :math:`(\delta x, \delta v, \delta e)`, with :math:`s = e/\rho` and
    :math:`\mathbf g = (w'/r)\,\mathbf d`:

    .. math::
        \delta\mathbf g = \frac{w'}{r}\delta\mathbf d
            + \frac{w'' - w'/r}{r^2}(\mathbf d\cdot\delta\mathbf d)\,\mathbf d,\quad
        \delta\rho_i = \sum_j m_j\,\mathbf g\cdot\delta\mathbf d,\quad
        \delta s_i = (\delta e_i - s_i\,\delta\rho_i)/\rho_i,

        \delta\dot{\mathbf v}_i = -\sum_j m_j[(\delta s_i + \delta s_j)\mathbf g + (s_i + s_j)\delta\mathbf g],\quad
        \delta\dot e_i = \sum_j m_j[\delta s_i\,\mathbf g\cdot\mathbf v_{ij}
                         + s_i(\delta\mathbf g\cdot\mathbf v_{ij} + \mathbf g\cdot\delta\mathbf v_{ij})].
    """
    n, dim = v.shape
    nd = n * dim
    npair = pstart[n]
    s = e / rho
    ii = np.empty(npair, np.int64)
    for i in range(n):
        for k in range(pstart[i], pstart[i + 1]):
            ii[k] = i
    hh = np.empty(npair)
    inv_dr = 1.0 / dr
    for k in range(npair):
        r2 = 0.0
        for a in range(dim):
            r2 += pd[k, a] * pd[k, a]
        w2 = norm * inv_dr * inv_dr * shape_second(code, np.sqrt(r2) * inv_dr)
        hh[k] = (w2 - pf[k]) / r2
    drho = np.empty(n)
    ds = np.empty(n)
    dd = np.empty(dim)
    dg = np.empty(dim)
    for row in range(V.shape[0]):
        dx = V[row, :nd]
        dv = V[row, nd:2 * nd]
        out[row, :nd] = dv
        acc = out[row, nd:2 * nd]
        de = out[row, 2 * nd:]
        acc[:] = 0.0
        de[:] = 0.0
        drho[:] = 0.0
        for k in range(npair):
            i, j = ii[k], pj[k]
            c = 0.0
            for a in range(dim):
                c += pd[k, a] * (dx[i * dim + a] - dx[j * dim + a])
            c *= pf[k]
            drho[i] += m[j] * c
            drho[j] += m[i] * c
        for i in range(n):
            ds[i] = (V[row, 2 * nd + i] - s[i] * drho[i]) / rho[i]
        for k in range(npair):
            i, j = ii[k], pj[k]
            f = pf[k]
            dotd = 0.0
            for a in range(dim):
                dd[a] = dx[i * dim + a] - dx[j * dim + a]
                dotd += pd[k, a] * dd[a]
            gv = 0.0
            dgv = 0.0
            cs, ss = ds[i] + ds[j], s[i] + s[j]
            for a in range(dim):
                g = f * pd[k, a]
                dg[a] = f * dd[a] + hh[k] * dotd * pd[k, a]
                t = cs * g + ss * dg[a]
                acc[i * dim + a] -= m[j] * t
                acc[j * dim + a] += m[i] * t
                u = v[i, a] - v[j, a]
                gv += g * u
                dgv += dg[a] * u + g * (dv[i * dim + a] - dv[j * dim + a])
            de[i] += m[j] * (ds[i] * gv + s[i] * dgv)
            de[j] += m[i] * (ds[j] * gv + s[j] * dgv)


def jvp(system: SPHSystem, y: np.ndarray, V: np.ndarray) -> np.ndarray:
    r"""Exact Jacobian-vector products :math:`J(y)\,V_k` of ``system.rhs`` for the rows of ``V`` (k, 5n).

    The tangent map for :func:`hybrid.core.lyapunov.lyapunov_spectrum` with
    ``method="tangent"`` (``jvp=lambda t, y, V: jvp(system, y, V)``): no
    satellite offset, so no round-off or nonlinearity window.  The pairs and
    densities come from the same density walk as the right-hand side
    (:func:`sph.equations.summation_density`, every periodic image within ``dr``).
    """
    V = np.ascontiguousarray(V, dtype=np.float64)
    if V.ndim != 2 or V.shape[1] != system.n_state:
        raise ValueError(f"V: must have shape (k, {system.n_state}), got {V.shape}")
    pairs, rho, v, e = _pair_walk(system, y)
    k = system.kernel
    out = np.empty_like(V)
    _linearised_rhs(k.code, k.dr, k.norm, *pairs, system.m, rho, e, v, V, out)
    return out


def _pair_walk(system: SPHSystem, y: np.ndarray):
    """Pairs within ``dr`` (CSR start, partner, w'/r, d), densities, velocities and energies at ``y`` (state order)."""
    _check(system)
    n, dim, k = system.n, system.dim, system.kernel
    x, v, e = unpack(np.asarray(y, dtype=np.float64), n, dim)
    xw = np.array(x)
    lengths = np.asarray(system.box.lengths, dtype=np.float64)
    periodic = np.asarray(system.box.periodic, dtype=np.bool_)
    start, jlist, image, shifts = build_half_list(xw, lengths, periodic, k.dr)
    cap = max(1, jlist.shape[0])
    pstart, pj, pf, pd = np.empty(n + 1, np.int64), np.empty(cap, np.int64), np.empty(cap), np.empty((cap, dim))
    rho = np.empty(n)
    summation_density(k.code, k.dr, k.norm, xw, system.m, lengths, start, jlist, image, shifts, rho,
                      pstart, pj, pf, pd, v, False, np.zeros((n, dim, dim)))
    return (pstart, pj, pf, pd), rho, np.ascontiguousarray(v), np.ascontiguousarray(e)


def conserved_gradients(system: SPHSystem, y: np.ndarray) -> np.ndarray:
    r"""Gradients at ``y`` of the n + 1 + dim constants of motion, rows of shape (n + 1 + dim, n_state).

    The entropies :math:`s_i = e_i/\rho_i` (:math:`\partial s_i/\partial e_i = 1/\rho_i`,
    :math:`\partial s_i/\partial x_k = -(s_i/\rho_i)\,\partial\rho_i/\partial x_k` with
    :math:`\partial\rho_i/\partial x_i = \sum_j m_j\nabla_i w_{ij}`,
    :math:`\partial\rho_i/\partial x_j = -m_j\nabla_i w_{ij}`), the energy
    :math:`\sum_i m_i(v_i^2/2 + e_i)` and the momentum :math:`\sum_i m_i v_i`.
    """
    (pstart, pj, pf, pd), rho, v, e = _pair_walk(system, y)
    n, dim, m = system.n, system.dim, system.m
    npair = pstart[n]
    ii = np.repeat(np.arange(n), np.diff(pstart))
    jj = pj[:npair]
    g = pf[:npair, None] * pd[:npair]
    drho = np.zeros((n, n, dim))  # d rho_i / d x_k
    np.add.at(drho, (ii, ii), m[jj, None] * g)
    np.add.at(drho, (ii, jj), -m[jj, None] * g)
    np.add.at(drho, (jj, ii), m[ii, None] * g)
    np.add.at(drho, (jj, jj), -m[ii, None] * g)
    nd = n * dim
    out = np.zeros((n + 1 + dim, system.n_state))
    s = e / rho
    out[:n, :nd] = -(s / rho)[:, None] * drho.reshape(n, nd)
    out[np.arange(n), 2 * nd + np.arange(n)] = 1.0 / rho
    out[n, nd:2 * nd] = (m[:, None] * v).ravel()
    out[n, 2 * nd:] = m
    for a in range(dim):
        out[n + 1 + a, nd + a:2 * nd:dim] = m
    return out


def invariant_directions(system: SPHSystem, y: np.ndarray) -> np.ndarray:
    """The flow direction F(y) and a translation of every particle along each axis, rows (1 + dim, n_state)."""
    n, dim = system.n, system.dim
    out = np.zeros((1 + dim, system.n_state))
    out[0] = system.rhs(0.0, np.asarray(y, dtype=np.float64))
    for a in range(dim):
        out[1 + a, a:n * dim:dim] = 1.0
    return out


# ---------------------------------------------------------------- the vanishing exponents

def expected_zeros(n: int = 16, dim: int = 2) -> int:
    """n + 2 + 2 dim: the entropies, energy and time, momentum and centre of mass (22 for the paper's gas)."""
    return n + 2 + 2 * dim


@dataclass(frozen=True, eq=False)
class ZeroExponents:
    r"""Result of :func:`zero_exponents`: the full spectrum, the reduced one, and the count of zeros.

    Attributes
    ----------
    full : Spectrum
        All ``5n`` exponents, tangent method with the exact :func:`jvp`.
    reduced : Spectrum
        The ``5n - expected`` exponents left when the known zeros are removed
        (:func:`hybrid.core.lyapunov.quotient_projection` with
        :func:`conserved_gradients` and :func:`invariant_directions`).
    expected : int
        :func:`expected_zeros`.
    z : float
        Threshold in standard errors.
    zero : ndarray of bool, shape (5n,)
        Exponents of ``full`` with :math:`|\lambda_i| < z\,\sigma_i`.
    smallest, smallest_err : float
        The smallest non-zero :math:`|\lambda|`: half the difference of the
        middle pair of ``reduced`` (:math:`\lambda_{f} - \lambda_{f+1}`, f =
        half its size), averaged as one series, and its standard error.
    gap : float
        ``smallest`` over the largest :math:`|\lambda|` of the zero block of
        ``full`` (:attr:`block`).
    """

    full: object
    reduced: object
    expected: int
    z: float
    zero: np.ndarray
    smallest: float
    smallest_err: float
    gap: float

    @property
    def block(self) -> slice:
        """Ranks of the zero block in the full spectrum: between the positive and negative halves of ``reduced``."""
        h = self.reduced.n // 2
        return slice(h, h + self.expected)

    @property
    def count(self) -> int:
        """Number of exponents of the full spectrum consistent with zero (``|lambda| < z SE``)."""
        return int(self.zero.sum())

    def summary(self) -> dict:
        f = self.full
        block = np.abs(f.exponents[self.block])
        return {"T": float(f.t[-1]), "count": self.count, "expected": self.expected, "z": self.z,
                "threshold_max": float(self.z * f.errors[self.zero].max()) if self.count else 0.0,
                "largest_zero": float(block.max()), "smallest_nonzero": self.smallest,
                "smallest_nonzero_err": self.smallest_err, "gap": self.gap,
                "gap_err": self.gap * self.smallest_err / self.smallest,
                "zero_set_is_block": bool(np.array_equal(np.flatnonzero(self.zero),
                                                         np.arange(self.block.start, self.block.stop))),
                "floor": float(np.log1p(abs(f.exponents[0]) * f.t[-1]) / f.t[-1]),
                "reduced_min_z": float(np.min(np.abs(self.reduced.exponents) / self.reduced.errors))}

    def report(self) -> str:
        s = self.summary()
        red = self.reduced
        return "\n".join([
            f"T = {s['T']:g}: {s['count']} of {self.full.n} exponents with |lambda| < {self.z:g} SE "
            f"(largest such threshold {s['threshold_max']:.5f}); expected {self.expected}; "
            f"{'exactly' if s['zero_set_is_block'] else 'not'} the zero block,",
            f"ranks {self.block.start + 1}-{self.block.stop} (between the 2 x {red.n // 2} non-zero ones): "
            f"|lambda| at most "
            f"{s['largest_zero']:.5f} "
            f"(linear-growth floor ln(1 + lambda_1 T)/T = {s['floor']:.5f})",
            f"reduced spectrum ({red.n} exponents, the {self.expected} known zeros removed): every "
            f"|lambda| >= {s['reduced_min_z']:.1f} SE",
            f"smallest non-zero |lambda| = {self.smallest:.5f} +/- {self.smallest_err:.5f}; gap ratio "
            f"(to the largest of the zero block) = {self.gap:.2f} +/- {s['gap_err']:.2f}"])


def zero_exponents(dr: float = 2.5, internal: float = 16.0, kinetic: float = 1.0, T: float = 4000.0,
                   dt: float = 0.1, tau: float = 0.2, transient: float = 10.0, seed: int = 1, z: float = 3.0,
                   progress: bool = False) -> ZeroExponents:
    r"""Count the vanishing Lyapunov exponents of :func:`paper_gas` and measure the gap to the rest.

    Two tangent-vector runs (exact :func:`jvp`, no satellite offset) over the same
    reference trajectory of length ``T``: the full spectrum, whose exponents with
    :math:`|\lambda_i| < z\,\sigma_i` are counted, and the spectrum with the
    :func:`expected_zeros` known ones removed exactly (the constants of motion by
    restricting to :math:`\ker dC`, the flow direction and the translations by
    projecting them out; :func:`hybrid.core.lyapunov.quotient_projection`), whose
    smallest :math:`|\lambda|` is the first non-zero exponent.  The zeros of the
    full spectrum approach 0 only like :math:`\ln T/T` (linear growth of energy and
    momentum perturbations), so the count reaches the expected 22 at T of a few
    thousand (module docstring of :mod:`hybrid.core.lyapunov`).
    """
    from hybrid.core.lyapunov import LyapunovParams, lyapunov_spectrum, quotient_projection
    from hybrid.core.stats import block_average

    for name, value in (("T", T), ("dt", dt), ("tau", tau), ("z", z)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name}: must be > 0, got {value}")
    system, y0 = paper_gas(dr, internal, kinetic, seed)
    every = max(1, int(round(tau / dt)))
    intervals = int(round(T / (every * dt)))
    expected = expected_zeros(system.n, system.dim)
    n_reduced = system.n_state - expected

    def tangent(t, y, V):
        return jvp(system, y, V)

    def project(t, y, D):
        return quotient_projection(conserved_gradients(system, y), invariant_directions(system, y), D)

    spectra = []
    for n_exp, proj in ((0, None), (n_reduced, project)):
        p = LyapunovParams(dt=dt, steps=intervals * every, renorm_every=every,
                           transient=int(round(transient / (every * dt))) * every, n_exponents=n_exp,
                           method="tangent", seed=seed)
        spectra.append(lyapunov_spectrum(system.rhs, y0, p, jvp=tangent, project=proj, progress=progress,
                                         desc=f"lyapunov {'reduced' if proj else 'full'}"))
    full, reduced = spectra
    zero = np.abs(full.exponents) < z * full.errors
    h = n_reduced // 2
    mid = block_average(0.5 * (reduced.local[:, h - 1] - reduced.local[:, h]), p.min_blocks)
    largest_zero = np.abs(full.exponents[h:h + expected]).max()
    return ZeroExponents(full, reduced, expected, z, zero, mid.mean, mid.err, float(mid.mean / largest_zero))
