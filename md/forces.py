r"""Pair forces, potential energy and configurational virial from a half list.

For every listed pair with displacement :math:`\mathbf d = \mathbf x_i - \mathbf x_j - \mathbf S L`
and :math:`r^2 = d^2 < r_c^2`,

.. math::
    \mathbf F_i \mathrel{+}= (f/r)\,\mathbf d,\quad \mathbf F_j \mathrel{-}= (f/r)\,\mathbf d,\quad
    U \mathrel{+}= \phi,\quad W_{ab} \mathrel{+}= (f/r)\, d_a d_b ,

so that the pressure tensor is :math:`P_{ab} V = \sum_i m v_a v_b + W_{ab}`.
The potential enters only through its kernel code and parameters (see :mod:`md.potentials`).

Threads: the i-range is cut into chunks with equal pair counts; each chunk adds
into its own force buffer (no scatter race across threads), then the buffers are
summed.  One thread runs the same chunk kernel directly.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .potentials import pair_kernel


@njit(cache=True)
def accumulate_pairs(kind, params, rc2, x, lengths, start, jlist, image, shifts, i0, i1, f, w):
    """Add forces of pairs with first index in ``[i0, i1)`` into ``f`` and ``w``; return U."""
    dim = x.shape[1]
    u = 0.0
    d = np.empty(dim)
    for i in range(i0, i1):
        for p in range(start[i], start[i + 1]):
            j = jlist[p]
            s = image[p]
            r2 = 0.0
            for a in range(dim):
                d[a] = x[i, a] - x[j, a] - shifts[s, a] * lengths[a]
                r2 += d[a] * d[a]
            if r2 < rc2:
                phi, fr = pair_kernel(kind, r2, params)
                u += phi
                for a in range(dim):
                    fa = fr * d[a]
                    f[i, a] += fa
                    f[j, a] -= fa
                    for b in range(dim):
                        w[a, b] += fa * d[b]
    return u


@njit(cache=True)
def chunk_bounds(start, nchunks):
    """Split particles into ``nchunks`` contiguous ranges with about equal pair counts."""
    n = start.shape[0] - 1
    bounds = np.empty(nchunks + 1, np.int64)
    total = start[n]
    for c in range(nchunks + 1):
        bounds[c] = np.searchsorted(start, total * c / nchunks)
    bounds[0] = 0
    bounds[nchunks] = n
    return bounds


@njit(parallel=True, cache=True)
def _threaded(kind, params, rc2, x, lengths, start, jlist, image, shifts, fbuf, wbuf, bounds):
    nchunks = fbuf.shape[0]
    ubuf = np.zeros(nchunks)
    for c in prange(nchunks):
        fbuf[c, :, :] = 0.0
        wbuf[c, :, :] = 0.0
        ubuf[c] = accumulate_pairs(kind, params, rc2, x, lengths, start, jlist, image, shifts,
                                   bounds[c], bounds[c + 1], fbuf[c], wbuf[c])
    return ubuf.sum()


@njit(cache=True)
def pair_forces(kind, params, rc2, x, lengths, start, jlist, image, shifts, f, w, fbuf, wbuf):
    """Overwrite ``f`` (n, dim) and ``w`` (dim, dim) with the pair forces and virial; return U.

    ``fbuf`` (nthreads, n, dim) and ``wbuf`` (nthreads, dim, dim) are work buffers;
    with ``nthreads == 1`` they are unused.
    """
    f[:, :] = 0.0
    w[:, :] = 0.0
    nchunks = fbuf.shape[0]
    if nchunks == 1:
        return accumulate_pairs(kind, params, rc2, x, lengths, start, jlist, image, shifts,
                                0, x.shape[0], f, w)
    bounds = chunk_bounds(start, nchunks)
    u = _threaded(kind, params, rc2, x, lengths, start, jlist, image, shifts, fbuf, wbuf, bounds)
    for c in range(nchunks):
        f += fbuf[c]
        w += wbuf[c]
    return u
