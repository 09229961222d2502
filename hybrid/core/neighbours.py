"""Cell lists and Verlet half neighbour lists with explicit periodic images.

Particles are binned into cells no narrower than the list radius ``r_list``
(interaction range + skin), and each particle's pairs are collected from the
surrounding stencil of cells.  A pair is stored once (half list) as
``(i, j, image)``, meaning the interaction of ``i`` with the image of ``j`` at
``x_j + S L`` where ``S = shifts[image]`` is an integer vector.  Storing the image
instead of taking a minimum image in the force loop has two uses:

* positions need not be re-wrapped between list rebuilds (the shifts stay valid
  while particles drift), so the hot loop does no rounding;
* boxes smaller than twice the range are handled exactly: every periodic image
  within range is listed, including images of a particle itself.  SPH systems of
  a few particles (the Lyapunov cases of the paper) need this.

The list must be rebuilt when any particle has moved more than ``skin/2`` since the
last build (:func:`max_displacement2`).  The builder wraps positions along periodic
axes in place first.  Along bounded axes particles outside ``[0, L)`` are binned
into the edge cells, which stays correct because the cells there reach to infinity.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .box import wrap_inplace


@njit(cache=True)
def cell_grid(lengths, periodic, r_list):
    """Cells per axis and stencil half-width per axis for radius ``r_list``.

    Returns
    -------
    ncell : ndarray of int64, shape (dim,)
        ``max(1, floor(L_a / r_list))``: cells are at least ``r_list`` wide.
    reach : ndarray of int64, shape (dim,)
        How many cells out the stencil goes: 1 normally, ``ceil(r_list/L_a)`` on
        periodic axes shorter than ``r_list`` (several images of one cell).
    """
    dim = lengths.shape[0]
    ncell = np.empty(dim, np.int64)
    reach = np.empty(dim, np.int64)
    for a in range(dim):
        ncell[a] = max(1, int(lengths[a] // r_list))
        reach[a] = 1
        if periodic[a] and lengths[a] < r_list:
            reach[a] = int(np.ceil(r_list / lengths[a]))
    return ncell, reach


@njit(cache=True)
def bin_particles(x, lengths, ncell):
    """Counting sort of particles into cells.

    Returns ``(cell_of, start, order)``: particle ``order[start[c]:start[c+1]]``
    lie in flat cell ``c``; ``cell_of[i]`` is the flat cell of particle ``i``.
    Cell coordinates are clamped to the grid (see module docstring).
    """
    n, dim = x.shape
    ntot = 1
    for a in range(dim):
        ntot *= ncell[a]
    cell_of = np.empty(n, np.int64)
    count = np.zeros(ntot + 1, np.int64)
    for i in range(n):
        c = 0
        stride = 1
        for a in range(dim):
            k = int(np.floor(x[i, a] / lengths[a] * ncell[a]))
            k = min(max(k, 0), ncell[a] - 1)
            c += k * stride
            stride *= ncell[a]
        cell_of[i] = c
        count[c + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        c = cell_of[i]
        order[fill[c]] = i
        fill[c] += 1
    return cell_of, start, order


@njit(cache=True)
def image_shifts(reach):
    """All integer image vectors ``S`` with ``|S_a| <= reach_a``, shape (m, dim)."""
    dim = reach.shape[0]
    m = 1
    for a in range(dim):
        m *= 2 * reach[a] + 1
    shifts = np.empty((m, dim), np.float64)
    for code in range(m):
        rem = code
        for a in range(dim):
            w = 2 * reach[a] + 1
            shifts[code, a] = rem % w - reach[a]
            rem //= w
    return shifts


@njit(cache=True)
def _lexicographically_positive(s):
    for a in range(s.shape[0] - 1, -1, -1):
        if s[a] > 0:
            return True
        if s[a] < 0:
            return False
    return False


@njit(cache=True)
def build_half_list(x, lengths, periodic, r_list):
    """Wrap ``x`` in place and build the half neighbour list for radius ``r_list``.

    Parameters
    ----------
    x : ndarray, shape (n, dim)
        Positions; wrapped into the box along periodic axes on return.
    lengths, periodic : ndarray, shape (dim,)
    r_list : float
        List radius (interaction range plus skin).

    Returns
    -------
    start : ndarray of int64, shape (n + 1,)
        Pairs of particle ``i`` are ``jlist[start[i]:start[i+1]]``.
    jlist, image : ndarray of int64, shape (n_pairs,)
    shifts : ndarray, shape (m, dim)
        Integer image vectors; the partner position is ``x[j] + shifts[image] * L``.
    """
    n, dim = x.shape
    wrap_inplace(x, lengths, periodic)
    ncell, reach = cell_grid(lengths, periodic, r_list)
    shifts = image_shifts(reach)
    cell_of, cstart, order = bin_particles(x, lengths, ncell)
    # stencil offsets, identical for every cell
    nst = 1
    for a in range(dim):
        nst *= 2 * reach[a] + 1
    offsets = np.empty((nst, dim), np.int64)
    for s in range(nst):
        rem = s
        for a in range(dim):
            w = 2 * reach[a] + 1
            offsets[s, a] = rem % w - reach[a]
            rem //= w
    rl2 = r_list * r_list
    cap = max(16, 8 * n)
    jlist = np.empty(cap, np.int64)
    image = np.empty(cap, np.int64)
    start = np.empty(n + 1, np.int64)
    npair = 0
    ci = np.empty(dim, np.int64)
    wrapcount = np.empty(dim, np.int64)
    sv = np.empty(dim, np.float64)
    for i in range(n):
        start[i] = npair
        rem = cell_of[i]
        for a in range(dim):
            ci[a] = rem % ncell[a]
            rem //= ncell[a]
        for s in range(nst):
            cflat = 0
            stride = 1
            inside = True
            for a in range(dim):
                k = ci[a] + offsets[s, a]
                w = 0
                if periodic[a]:
                    while k < 0:
                        k += ncell[a]
                        w -= 1
                    while k >= ncell[a]:
                        k -= ncell[a]
                        w += 1
                elif k < 0 or k >= ncell[a]:
                    inside = False
                wrapcount[a] = w
                cflat += k * stride
                stride *= ncell[a]
            if not inside:
                continue
            code = 0
            stride = 1
            for a in range(dim):
                code += (wrapcount[a] + reach[a]) * stride
                stride *= 2 * reach[a] + 1
                sv[a] = wrapcount[a]
            self_image_ok = _lexicographically_positive(sv)
            for p in range(cstart[cflat], cstart[cflat + 1]):
                j = order[p]
                if j < i or (j == i and not self_image_ok):
                    continue
                r2 = 0.0
                for a in range(dim):
                    d = x[i, a] - x[j, a] - sv[a] * lengths[a]
                    r2 += d * d
                if r2 < rl2:
                    if npair == cap:
                        cap *= 2
                        jn = np.empty(cap, np.int64)
                        im = np.empty(cap, np.int64)
                        jn[:npair] = jlist[:npair]
                        im[:npair] = image[:npair]
                        jlist = jn
                        image = im
                    jlist[npair] = j
                    image[npair] = code
                    npair += 1
    start[n] = npair
    return start, jlist[:npair].copy(), image[:npair].copy(), shifts


@njit(cache=True)
def max_displacement2(x, x_ref):
    """Largest squared displacement of any particle since the list was built."""
    n, dim = x.shape
    m = 0.0
    for i in range(n):
        r2 = 0.0
        for a in range(dim):
            d = x[i, a] - x_ref[i, a]
            r2 += d * d
        if r2 > m:
            m = r2
    return m


@njit(cache=True)
def pair_displacements(x, lengths, start, jlist, image, shifts):
    """Displacements ``x_i - (x_j + S L)`` for every listed pair, shape (n_pairs, dim).

    Handy for vectorised analysis; the engines' hot loops compute them inline.
    """
    n, dim = x.shape
    out = np.empty((jlist.shape[0], dim))
    for i in range(n):
        for p in range(start[i], start[i + 1]):
            j = jlist[p]
            for a in range(dim):
                out[p, a] = x[i, a] - x[j, a] - shifts[image[p], a] * lengths[a]
    return out
