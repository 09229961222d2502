r"""Time integrators for the MD engine, as velocity "kicks" around a position drift.

Both integrators use the same splitting ``kick(dt/2) - drift(dt) - forces - kick(dt/2)``;
they differ only in the kick.

* :class:`VelocityVerlet`: :math:`\mathbf v \leftarrow \mathbf v + (h/m)\mathbf F`
  (NVE, symplectic, energy error :math:`O(dt^2)`).
* :class:`GaussianIsokinetic`: the Gaussian isokinetic equations of motion
  :math:`\dot{\mathbf v} = \mathbf F/m - \zeta \mathbf v`,
  :math:`\zeta = \sum \mathbf F\cdot\mathbf v / \sum m v^2`, with the forces held
  fixed over the kick, have the closed-form solution of Zhang [1] (the scheme
  of LAMMPS ``fix nvk``):

  .. math::
      \mathbf v(h) = [\mathbf v + (\mathbf F/m)\, s(h)] / \dot s(h),\quad
      s = \frac{a}{b}(\cosh\sqrt b h - 1) + \frac{\sinh\sqrt b h}{\sqrt b},\quad
      \dot s = \frac{a}{\sqrt b}\sinh\sqrt b h + \cosh\sqrt b h,

  with :math:`a = \sum \mathbf F\cdot\mathbf v/\sum m v^2`,
  :math:`b = \sum F^2/m / \sum m v^2`.  It conserves the kinetic energy exactly in
  exact arithmetic; a rescale to the target K (folded into the update) removes
  the round-off random walk, so K is constant to machine precision.  We prefer this to the paper's RK4
  with the Gaussian friction because RK4 keeps K only to :math:`O(dt^5)` per step,
  is not time-reversible, and costs four force evaluations per step.

References
----------
1. F. Zhang, J. Chem. Phys. 106, 6102 (1997), doi:10.1063/1.473273
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .forces import owned_forces


@njit(cache=True)
def _sinhc(q):
    return 1.0 + q * q / 6.0 if q < 1e-4 else np.sinh(q) / q


@njit(cache=True)
def _kick_sums(v, f, m, minv, i0, i1):
    """``(sum m v^2, sum F.v, sum F^2/m)`` over atoms ``[i0, i1)``, atom by atom, component by component.

    Components as scalars, as in :func:`_kick_drift_range`, and an unsigned index (numba adds
    negative-index code to every read with a signed one): 1.7x faster than the loop over a
    dimension unknown at compile time (57 against 33 us at N = 10^4, measured), the terms
    added in the same order.
    """
    three = v.shape[1] == 3
    mvv = 0.0
    fv = 0.0
    ffm = 0.0
    for k in range(i1 - i0):
        i = np.uint64(i0 + k)
        mi, hi = m[i], minv[i]
        v0, v1, f0, f1 = v[i, 0], v[i, 1], f[i, 0], f[i, 1]
        mvv += mi * v0 * v0
        fv += f0 * v0
        ffm += f0 * f0 * hi
        mvv += mi * v1 * v1
        fv += f1 * v1
        ffm += f1 * f1 * hi
        if three:
            v2, f2 = v[i, 2], f[i, 2]
            mvv += mi * v2 * v2
            fv += f2 * v2
            ffm += f2 * f2 * hi
    return mvv, fv, ffm


@njit(parallel=True, cache=True)
def _kick_sums_threaded(v, f, m, minv, part):
    """Chunk ``c``'s :func:`_kick_sums` into ``part[c]``.  Like every ``parallel=True``
    function of the step, one prange and nothing else (an allocation or array expression
    there would be a parallel region of its own); the caller allocates and reduces."""
    nchunks, n = part.shape[0], v.shape[0]
    for c in prange(nchunks):
        part[c, 0], part[c, 1], part[c, 2] = _kick_sums(v, f, m, minv, n * c // nchunks,
                                                        n * (c + 1) // nchunks)


@njit(cache=True)
def _sum_parts(part):
    """``(sum m v^2, sum F.v, sum F^2/m)`` from per-chunk sums ``part`` (nchunks, 3), in chunk
    order: reproducible for a given thread count."""
    mvv = fv = ffm = 0.0
    for c in range(part.shape[0]):
        mvv += part[c, 0]
        fv += part[c, 1]
        ffm += part[c, 2]
    return mvv, fv, ffm


@njit(inline="always")
def sticky_max(a, b):
    """``max(a, b)`` that keeps a NaN: once either is NaN the result is NaN.

    Python's (and numba's) ``max`` drops a NaN that comes second (``max(0.0, nan)`` is 0.0),
    so a running maximum of squared moves would hide a non-finite position from the step's
    ``NOT_FINITE`` check.
    """
    return a if (a >= b or a != a) else b


@njit(cache=True)
def _max_parts(part):
    """Largest move and displacement over the chunks' ``part`` (nchunks, 2); NaN if any is."""
    return part[:, 0].max(), part[:, 1].max()


@njit(cache=True)
def kick_coefficients(isokinetic, v, f, m, minv, h, k_target, nchunks=1):
    """``(c, cs)`` of the velocity update ``v <- c v + cs F/m`` over a time ``h``.

    NVE: ``c = 1, cs = h``.  Isokinetic: Zhang's solution ``v <- (v + s F/m)/sdot``
    (module docstring), with the rescale to ``k_target`` folded into ``c``:
    ``sum m v'^2`` follows from the same three sums, so no second pass is needed.
    With ``nchunks > 1`` (threads) the sums are per-chunk partial sums (equal atom
    ranges) added in a fixed order, so a given chunk count reproduces bit for bit.
    """
    if not isokinetic:
        return 1.0, h
    if nchunks == 1:
        mvv, fv, ffm = _kick_sums(v, f, m, minv, 0, v.shape[0])
    else:
        part = np.empty((nchunks, 3))
        _kick_sums_threaded(v, f, m, minv, part)
        mvv, fv, ffm = _sum_parts(part)
    return _zhang(mvv, fv, ffm, h, k_target)


@njit(cache=True)
def _zhang(mvv, fv, ffm, h, k_target):
    """Isokinetic ``(c, cs)`` from the sums ``sum m v^2, sum F.v, sum F^2/m``."""
    a_ = fv / mvv
    q = np.sqrt(ffm / mvv) * h
    # s = a h^2/2 sinhc(q/2)^2 + h sinhc(q);  sdot = a h sinhc(q) + cosh(q)  (stable as b -> 0)
    sh = _sinhc(0.5 * q)
    s = 0.5 * a_ * h * h * sh * sh + h * _sinhc(q)
    sdot = a_ * h * _sinhc(q) + np.cosh(q)
    mvv_new = (mvv + 2.0 * s * fv + s * s * ffm) / (sdot * sdot)
    c = np.sqrt(2.0 * k_target / mvv_new) / sdot
    return c, c * s


@njit(cache=True)
def kick(isokinetic, v, f, m, minv, h, k_target, nchunks=1):
    """Velocity update of either integrator over ``h`` (``k_target`` used if isokinetic)."""
    c, cs = kick_coefficients(isokinetic, v, f, m, minv, h, k_target, nchunks)
    n, dim = v.shape
    for i in range(n):
        for a in range(dim):
            v[i, a] = c * v[i, a] + cs * minv[i] * f[i, a]


@njit(cache=True)
def _kick_drift_range(c, cs, v, f, minv, x, dt, x_ref, i0, i1, x_out):
    """Kick and drift atoms ``[i0, i1)`` (``x_out <- x + dt v``, ``x_out`` may be ``x``); their
    largest squared move and displacement.

    Components are carried as three scalars, the third zero in 2D (as in the pair
    loop, :mod:`md.forces`): the loop over the dimension, of a length unknown at compile
    time, cost 40 % of the pass (4.3 against 2.6 ns per atom in 2D, measured).  The index
    is unsigned, so that numba adds no negative-index code to each of the ten reads and
    writes (1.6x: 37 against 23 us at N = 10^4, measured).
    """
    three = v.shape[1] == 3
    move2 = 0.0
    far2 = 0.0
    for k in range(i1 - i0):
        i = np.uint64(i0 + k)
        h = cs * minv[i]
        v0 = c * v[i, 0] + h * f[i, 0]
        v1 = c * v[i, 1] + h * f[i, 1]
        v[i, 0] = v0
        v[i, 1] = v1
        dx0, dx1 = dt * v0, dt * v1
        x0, x1 = x[i, 0] + dx0, x[i, 1] + dx1
        x_out[i, 0] = x0
        x_out[i, 1] = x1
        e0, e1 = x0 - x_ref[i, 0], x1 - x_ref[i, 1]
        d2 = dx0 * dx0 + dx1 * dx1
        r2 = e0 * e0 + e1 * e1
        if three:
            v2 = c * v[i, 2] + h * f[i, 2]
            v[i, 2] = v2
            dx2 = dt * v2
            x2 = x[i, 2] + dx2
            x_out[i, 2] = x2
            e2 = x2 - x_ref[i, 2]
            d2 += dx2 * dx2
            r2 += e2 * e2
        move2 = sticky_max(move2, d2)
        far2 = sticky_max(far2, r2)
    return move2, far2


@njit(parallel=True, cache=True)
def _kick_drift_threaded(c, cs, v, f, minv, x, dt, x_ref, part, x_out):
    nchunks, n = part.shape[0], v.shape[0]
    for k in prange(nchunks):
        part[k, 0], part[k, 1] = _kick_drift_range(c, cs, v, f, minv, x, dt, x_ref,
                                                   n * k // nchunks, n * (k + 1) // nchunks, x_out)


@njit(cache=True)
def kick_drift(isokinetic, v, f, m, minv, h, k_target, x, dt, x_ref, nchunks=1):
    """:func:`kick` over ``h``, then ``x += dt v``, in one pass.

    Returns the largest squared move of this drift and the largest squared
    displacement from ``x_ref`` (the neighbour-list reference positions).
    ``nchunks > 1``: that many threads (numba's count must be at least that) take
    equal contiguous atom ranges.
    """
    c, cs = kick_coefficients(isokinetic, v, f, m, minv, h, k_target, nchunks)
    if nchunks == 1:
        return _kick_drift_range(c, cs, v, f, minv, x, dt, x_ref, 0, v.shape[0], x)
    part = np.empty((nchunks, 2))
    _kick_drift_threaded(c, cs, v, f, minv, x, dt, x_ref, part, x)
    return _max_parts(part)


@njit(cache=True)
def close_open_drift(v, a, f, x, x_ref, h, dt):
    r"""One sub-step's closing kick and the next one's opening kick and drift in one pass, on unit-mass
    accelerations ``a``: :math:`\mathbf v \leftarrow (\mathbf v + h\mathbf a) + h\mathbf a`,
    :math:`\mathbf x \leftarrow \mathbf x + dt\,\mathbf v`, the arithmetic of :func:`md.integrators.kick` then
    :func:`md.integrators.kick_drift` (c = 1, unit masses: each kick is :math:`\mathbf v + h\mathbf a` exactly),
    so the same numbers bit for bit.  Returns the largest squared displacement from ``x_ref`` (``kick_drift``'s,
    NaN-sticky) and :math:`\mathbf f\cdot\mathbf v` at the new velocities (summed atom by atom, x then y; the
    coupled band's ledger term :math:`\mathbf f^n\cdot\mathbf v^{n+1/2}`).  2D.  Here, with the engine's
    integrators, so that a caller fusing sub-steps (the coupled band's) carries no copy of them."""
    far2 = 0.0
    s = 0.0
    for k in range(v.shape[0]):
        i = np.uint64(k)
        v0 = v[i, 0] + h * a[i, 0]
        v1 = v[i, 1] + h * a[i, 1]
        v0 = v0 + h * a[i, 0]
        v1 = v1 + h * a[i, 1]
        v[i, 0] = v0
        v[i, 1] = v1
        x0 = x[i, 0] + dt * v0
        x1 = x[i, 1] + dt * v1
        x[i, 0] = x0
        x[i, 1] = x1
        e0, e1 = x0 - x_ref[i, 0], x1 - x_ref[i, 1]
        far2 = sticky_max(far2, e0 * e0 + e1 * e1)
        s += f[i, 0] * v0
        s += f[i, 1] * v1
    return far2, s


@njit(parallel=True, cache=True)
def _owned_threaded(isokinetic, kind, params, x, lengths, start, jlist, image, shifts, rows, plan, f, v, m,
                    minv, h, x_out, dt, x_ref, part):
    bounds = plan[0]
    for t in prange(bounds.shape[0] - 1):
        owned_forces(kind, params, x, lengths, start, jlist, image, shifts, rows, plan, t, f)
        i0, i1 = bounds[t], bounds[t + 1]
        if isokinetic:
            part[t, 0], part[t, 1], part[t, 2] = _kick_sums(v, f, m, minv, i0, i1)
        else:
            part[t, 0], part[t, 1] = _kick_drift_range(1.0, h, v, f, minv, x, dt, x_ref, i0, i1, x_out)


@njit(cache=True)
def forces_kick_drift(isokinetic, kind, params, x, lengths, start, jlist, image, shifts, rows, plan, f, v,
                      m, minv, h, k_target, x_out, dt, x_ref):
    """Forces at ``x`` (into ``f``), a kick of ``h`` and a drift of ``dt`` into ``x_out`` (not ``x``).

    The threaded plain step (``rows``: the row of each pair,
    :func:`hybrid.core.neighbours.pair_rows`): each of the threads of ``plan``
    (:func:`md.forces.owner_plan`) computes the complete forces on its own rows
    (:func:`md.forces.owned_forces`) and, NVE, kicks and drifts them at once, all in one
    parallel region; positions go to ``x_out`` because other threads are still reading
    ``x``.  Isokinetic: Zhang's sums need every force first, so the region ends with the
    threads' partial sums (added in thread order) and a second region kicks and drifts.
    Returns the largest squared move and displacement from ``x_ref``, as :func:`kick_drift`.
    """
    nchunks = plan[0].shape[0] - 1
    part = np.empty((nchunks, 3))
    _owned_threaded(isokinetic, kind, params, x, lengths, start, jlist, image, shifts, rows, plan, f, v, m,
                    minv, h, x_out, dt, x_ref, part)
    if not isokinetic:
        return _max_parts(part)
    mvv, fv, ffm = _sum_parts(part)
    c, cs = _zhang(mvv, fv, ffm, h, k_target)
    moves = np.empty((nchunks, 2))
    _kick_drift_threaded(c, cs, v, f, minv, x, dt, x_ref, moves, x_out)
    return _max_parts(moves)


@dataclass(frozen=True)
class VelocityVerlet:
    """Velocity-Verlet NVE integration with time step ``dt`` [sigma (m/eps)^(1/2)]."""

    dt: float
    isokinetic = False
    name = "nve"

    def __post_init__(self):
        if not (self.dt > 0 and np.isfinite(self.dt)):
            raise ValueError(f"dt: must be > 0, got {self.dt}")

    def todict(self) -> dict:
        return {"integrator": self.name, "dt": self.dt}


@dataclass(frozen=True)
class GaussianIsokinetic(VelocityVerlet):
    """Exactly isokinetic (Gaussian thermostat) integration, Zhang's splitting; see module doc."""

    isokinetic = True
    name = "isokinetic"
