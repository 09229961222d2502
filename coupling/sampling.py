r"""Continuum fields sampled from atoms: smoothed-particle averages at ghost points, and slab profiles.

At a point :math:`\mathbf x_g` (an SPH ghost particle in the band), with the SPH's own
weight function and range, :math:`w_{ga} = w(|\mathbf x_g - \mathbf x_a|)`, one sample is

.. math::
    \rho_g = \sum_a m_a w_{ga},\qquad
    \rho_g\mathbf u_g = \sum_a m_a w_{ga}\mathbf v_a,\qquad
    kT_g = \frac{\sum_a m w_{ga} v_a^2 - |\sum_a m w_{ga}\mathbf v_a|^2/\rho_g}
                {d\,(\sum_a w_{ga} - \sum_a w_{ga}^2/\sum_a w_{ga})},

the last being the reliability-weighted variance.  It is unbiased for equal masses,
where the plain weighted variance would be low by the factor :math:`1 - 1/N_{\rm eff}`,
about 10% for the 10-20 atoms inside one range.  With fluxes on, the pressure tensor
and heat flux are averaged too, with peculiar velocities
:math:`\mathbf c_a = \mathbf v_a - \mathbf u^{\rm ref}_g` about the ghost's current
(time-averaged) velocity:

.. math::
    P_g = \sum_a w_{ga}\,[m\,\mathbf c_a\mathbf c_a + W_a],\qquad
    \mathbf q_g = \sum_a w_{ga}\,[\mathbf c_a(\tfrac12 m c_a^2 + u_a) + \mathbf j_a - W_a\mathbf u^{\rm ref}_g],

with each pair's share split equally between its two atoms: :math:`u_a = \tfrac12\sum_b\phi_{ab}`,
:math:`W_a = \tfrac12\sum_b \mathbf d_{ab}\mathbf F_{ab}` and
:math:`\mathbf j_a = \tfrac14\sum_b \mathbf d_{ab}\,[\mathbf F_{ab}\cdot(\mathbf v_a + \mathbf v_b)]`
(:func:`md.transport.atom_pair_terms`, which the heat current also sums).  Over the atoms these sum to the
microscopic pressure tensor :math:`PV` and heat current :math:`\mathbf J`.  The
stress is :math:`\sigma = -P`.

Ghost points lie on rows: row ``r`` is at height ``row_y[r]``, its ``nx`` points at
``row_x0[r] + j * spacing`` (periodic in x), so the kernel finds the points within
``dr`` of an atom arithmetically, without a neighbour list.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybrid.core.kernels import weight

#: Columns of the ghost accumulator (2D layout; ``d`` = dimension): mass, momentum (d),
#: temperature numerator and denominator, samples, then with fluxes P (d*d) and q (d).
G_MASS, G_MOM = 0, 1


def ghost_columns(dim: int) -> int:
    return 1 + dim + 3 + dim * dim + dim


def bin_columns(dim: int) -> int:
    """mass, m v (d), m v v (d*d), W (d*d), u, jkin (d), jpair (d)."""
    return 1 + dim + 2 * dim * dim + 1 + 2 * dim


@njit(cache=True)
def sample_ghosts(x, v, m, lx, row_y, row_x0, spacing, nx, code, dr, norm, u_ref, fluxes,
                  u_at, W, jp, tmp, acc):
    """Add one sample of the ghost fields (module doc) into ``acc`` (n_ghost, ghost_columns).

    ``tmp`` (n_ghost, 4 + dim) is scratch.  Ghost ``r * nx + j`` sits at
    ``(row_x0[r] + j spacing, row_y[r])``.  The two halves, :func:`ghost_sums` and
    :func:`ghost_combine`, let atoms spread over MPI ranks sum their parts in between.
    """
    ghost_sums(x, v, m, lx, row_y, row_x0, spacing, nx, code, dr, norm, u_ref, fluxes, u_at, W, jp, tmp, acc)
    ghost_combine(tmp, acc, x.shape[1])


@njit(cache=True)
def ghost_sums(x, v, m, lx, row_y, row_x0, spacing, nx, code, dr, norm, u_ref, fluxes,
               u_at, W, jp, tmp, acc):
    """The atoms' sums of one sample: the weighted moments into ``tmp`` (overwritten), the
    pressure and heat-flux columns (linear in the atoms) straight into ``acc``."""
    n, dim = x.shape
    nrow = row_y.shape[0]
    tmp[:, :] = 0.0
    dr2 = dr * dr
    ylo = row_y.min() - dr
    yhi = row_y.max() + dr
    col_p = 1 + dim + 3
    col_q = col_p + dim * dim
    c = np.empty(dim)
    for i in range(n):
        yi = x[i, 1]
        if yi <= ylo or yi >= yhi:
            continue
        xi = x[i, 0] - lx * np.floor(x[i, 0] / lx)
        v2 = 0.0
        for a in range(dim):
            v2 += v[i, a] * v[i, a]
        for r in range(nrow):
            dy = yi - row_y[r]
            if dy * dy >= dr2:
                continue
            j0 = int(np.ceil((xi - dr - row_x0[r]) / spacing))
            j1 = int(np.floor((xi + dr - row_x0[r]) / spacing))
            for jj in range(j0, j1 + 1):
                dx = xi - (row_x0[r] + jj * spacing)
                r2 = dx * dx + dy * dy
                if r2 >= dr2:
                    continue
                w = weight(code, np.sqrt(r2), dr, norm)
                g = r * nx + (jj % nx + nx) % nx
                wm = w * m[i]
                tmp[g, 0] += wm
                for a in range(dim):
                    tmp[g, 1 + a] += wm * v[i, a]
                tmp[g, 1 + dim] += wm * v2
                tmp[g, 2 + dim] += w
                tmp[g, 3 + dim] += w * w
                if fluxes:
                    c2 = 0.0
                    for a in range(dim):
                        c[a] = v[i, a] - u_ref[g, a]
                        c2 += c[a] * c[a]
                    ek = 0.5 * m[i] * c2 + u_at[i]
                    for a in range(dim):
                        wu = 0.0
                        for b in range(dim):
                            acc[g, col_p + a * dim + b] += w * (m[i] * c[a] * c[b] + W[i, a, b])
                            wu += W[i, a, b] * u_ref[g, b]
                        acc[g, col_q + a] += w * (c[a] * ek + jp[i, a] - wu)


@njit(cache=True)
def ghost_combine(tmp, acc, dim):
    """Add the sample whose summed moments are ``tmp`` (all atoms) into ``acc``: mass, momentum,
    the temperature's numerator and reliability-weighted denominator, one sample count."""
    for g in range(acc.shape[0]):
        s0 = tmp[g, 0]
        sw = tmp[g, 2 + dim]
        if s0 <= 0.0:
            continue
        acc[g, 0] += s0
        p2 = 0.0
        for a in range(dim):
            acc[g, 1 + a] += tmp[g, 1 + a]
            p2 += tmp[g, 1 + a] * tmp[g, 1 + a]
        acc[g, 1 + dim] += tmp[g, 1 + dim] - p2 / s0
        acc[g, 2 + dim] += dim * (sw - tmp[g, 3 + dim] / sw)
        acc[g, 3 + dim] += 1.0


@njit(cache=True)
def sample_bins(x, v, m, bin_width, fluxes, u_at, W, jp, acc):
    """Add one sample of per-slab sums into ``acc`` (n_bins, bin_columns); slab ``k`` is
    ``k w <= y < (k + 1) w``.  Columns: mass, m v, m v v, W, u, v (m v^2/2 + u), j."""
    n, dim = x.shape
    nb = acc.shape[0]
    for i in range(n):
        k = int(x[i, 1] / bin_width)
        if k < 0 or k >= nb:
            continue
        acc[k, 0] += m[i]
        v2 = 0.0
        for a in range(dim):
            acc[k, 1 + a] += m[i] * v[i, a]
            v2 += v[i, a] * v[i, a]
            for b in range(dim):
                acc[k, 1 + dim + a * dim + b] += m[i] * v[i, a] * v[i, b]
        if fluxes:
            base = 1 + dim + dim * dim
            for a in range(dim):
                for b in range(dim):
                    acc[k, base + a * dim + b] += W[i, a, b]
            base += dim * dim
            acc[k, base] += u_at[i]
            e = 0.5 * m[i] * v2 + u_at[i]
            for a in range(dim):
                acc[k, base + 1 + a] += v[i, a] * e
                acc[k, base + 1 + dim + a] += jp[i, a]


def ghost_fields(acc: np.ndarray, dim: int) -> dict:
    """Fields from (summed or time-averaged) ghost accumulators: rho, u, kT, P, q (NaN where empty)."""
    ns = acc[:, 3 + dim]
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = acc[:, 0] / ns
        u = acc[:, 1:1 + dim] / acc[:, :1]
        kT = acc[:, 1 + dim] / acc[:, 2 + dim]
        col_p = 1 + dim + 3
        P = acc[:, col_p:col_p + dim * dim].reshape(-1, dim, dim) / ns[:, None, None]
        q = acc[:, col_p + dim * dim:] / ns[:, None]
    return {"rho": rho, "u": u, "kT": kT, "P": P, "q": q}
