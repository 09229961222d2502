"""Cell lists and Verlet half neighbour lists with explicit periodic images.

Particles are binned into cells no narrower than the list radius ``r_list``
(interaction range + skin), and each particle's pairs are collected from the
surrounding stencil of cells.  A pair is stored once (half list), under either of its particles, as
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
from numba import njit, prange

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
def bin_particles(x, lengths, ncell, nchunks=1):
    """Counting sort of particles into cells.

    Returns ``(cell_of, start, order)``: particle ``order[start[c]:start[c+1]]``
    lie in flat cell ``c``, in increasing index; ``cell_of[i]`` is the flat cell of
    particle ``i``.  Cell coordinates are clamped to the grid on both sides (see module
    docstring): a coordinate anywhere below the grid goes to the first cell, anywhere
    above to the last.  ``nchunks > 1``: that many threads take equal particle ranges,
    each counting its own cells and filling its own slots (chunk ``c``'s particles of a
    cell after those of chunks ``< c``): the same sort for any count.
    """
    n = x.shape[0]
    ntot = 1
    for a in range(ncell.shape[0]):
        ntot *= ncell[a]
    cell_of = np.empty(n, np.int64)
    count = np.zeros((nchunks, ntot), np.int64)
    if nchunks == 1:
        _count_cells(x, ncell / lengths, ncell, cell_of, count[0], 0, n)
    else:
        _count_threaded(x, ncell / lengths, ncell, cell_of, count)
    start = np.empty(ntot + 1, np.int64)
    fill = np.empty((nchunks, ntot), np.int64)
    k = 0
    for c in range(ntot):  # chunk b's slots in cell c follow those of chunks < b
        start[c] = k
        for b in range(nchunks):
            fill[b, c] = k
            k += count[b, c]
    start[ntot] = k
    order = np.empty(n, np.int64)
    if nchunks == 1:
        _fill_cells(cell_of, fill[0], order, 0, n)
    else:
        _fill_threaded(cell_of, fill, order)
    return cell_of, start, order


@njit(cache=True)
def _count_cells(x, scale, ncell, cell_of, count, i0, i1):
    """Flat cells (``scale`` = cells per length) of particles ``[i0, i1)`` into ``cell_of``,
    counted into ``count``."""
    dim = x.shape[1]
    for i in range(i0, i1):
        cell = 0
        stride = 1
        for a in range(dim):
            f = x[i, a] * scale[a]
            top = ncell[a] - 1
            # clamp before the integer conversion, both sides alike: below the grid (also f < -1,
            # where truncation gave a negative cell that corrupted the sort) -> cell 0, above -> top;
            # NaN fails every comparison and lands in cell 0 (no pair: its distances are NaN)
            k = 0
            if f >= top:
                k = top
            elif f >= 1.0:
                k = int(f)
            cell += k * stride
            stride *= ncell[a]
        cell_of[i] = cell
        count[cell] += 1


@njit(parallel=True, cache=True)
def _count_threaded(x, scale, ncell, cell_of, count):
    nchunks, n = count.shape[0], x.shape[0]
    for c in prange(nchunks):
        _count_cells(x, scale, ncell, cell_of, count[c], n * c // nchunks, n * (c + 1) // nchunks)


@njit(cache=True)
def _fill_cells(cell_of, fill, order, i0, i1):
    """Put particles ``[i0, i1)`` into their cells' next slots (``fill``, advanced)."""
    for i in range(i0, i1):
        c = cell_of[i]
        order[fill[c]] = i
        fill[c] += 1


@njit(parallel=True, cache=True)
def _fill_threaded(cell_of, fill, order):
    nchunks, n = fill.shape[0], cell_of.shape[0]
    for c in prange(nchunks):
        _fill_cells(cell_of, fill[c], order, n * c // nchunks, n * (c + 1) // nchunks)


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
def half_stencil(ncell, reach, periodic):
    """Forward half of the cell stencil, tabulated for every cell.

    Offsets ``o`` are coded in mixed radix with the last axis most significant,
    so code order is lexicographic order and the forward half is the codes above
    the centre (``o = 0``).  Taking every ordered pair ``(i in c, j in c + o)``
    for forward ``o`` only, plus ``j > i`` within ``c`` itself, lists each
    (pair, image) exactly once, also when one cell is reached through several
    offsets (boxes of one or two cells per axis).

    Returns
    -------
    cells, images : ndarray of int64, shape (n_cells, n_forward)
        Neighbour cell (-1 beyond a bounded axis) and the image code of the wrap.
    """
    dim = ncell.shape[0]
    ntot = 1
    nst = 1
    for a in range(dim):
        ntot *= ncell[a]
        nst *= 2 * reach[a] + 1
    nfwd = nst // 2
    offsets = np.empty((nfwd, dim), np.int64)
    for q in range(nfwd):
        rem = nst // 2 + 1 + q
        for a in range(dim):
            w = 2 * reach[a] + 1
            offsets[q, a] = rem % w - reach[a]
            rem //= w
    cells = np.empty((ntot, nfwd), np.int64)
    images = np.empty((ntot, nfwd), np.int64)
    coord = np.zeros(dim, np.int64)
    for c in range(ntot):
        for q in range(nfwd):
            cflat = 0
            scode = 0
            stride_c = 1
            stride_s = 1
            inside = True
            for a in range(dim):
                k = coord[a] + offsets[q, a]
                wrap = 0
                if periodic[a]:
                    while k < 0:
                        k += ncell[a]
                        wrap -= 1
                    while k >= ncell[a]:
                        k -= ncell[a]
                        wrap += 1
                elif k < 0 or k >= ncell[a]:
                    inside = False
                cflat += k * stride_c
                scode += (wrap + reach[a]) * stride_s
                stride_c *= ncell[a]
                stride_s *= 2 * reach[a] + 1
            cells[c, q] = cflat if inside else -1
            images[c, q] = scode
        for a in range(dim):  # odometer: next cell's coordinates
            coord[a] += 1
            if coord[a] < ncell[a]:
                break
            coord[a] = 0
    return cells, images


@njit(cache=True)
def cell_plan(lengths, periodic, r_list):
    """The parts of a list build that depend only on the box and ``r_list``.

    Returns ``(ncell, shifts, fwd_cells, fwd_images)`` for
    :func:`build_half_list_planned`; a run with a fixed box makes it once.
    """
    ncell, reach = cell_grid(lengths, periodic, r_list)
    fwd_cells, fwd_images = half_stencil(ncell, reach, periodic)
    return ncell, image_shifts(reach), fwd_cells, fwd_images


@njit(cache=True)
def build_half_list(x, lengths, periodic, r_list, nchunks=1):
    """Wrap ``x`` in place and build the half neighbour list for radius ``r_list``.

    Parameters
    ----------
    x : ndarray, shape (n, dim), dim 2 or 3
        Positions; wrapped into the box along periodic axes on return.
    lengths, periodic : ndarray, shape (dim,)
    r_list : float
        List radius (interaction range plus skin).
    nchunks : int
        Threads that build it (rows in equal ranges; the list is the same for any count).

    Returns
    -------
    start : ndarray of int64, shape (n + 1,)
        Pairs of particle ``i`` are ``jlist[start[i]:start[i+1]]``.
    jlist, image : ndarray of int32, shape (n_pairs,)
    shifts : ndarray, shape (m, dim)
        Integer image vectors; the partner position is ``x[j] + shifts[image] * L``.

    Notes
    -----
    The candidate loop is branch-free (a candidate is always written and the
    pair count advanced by the test result), which halves its cost: whether a
    candidate is in range is a coin toss the branch predictor loses.
    """
    ncell, shifts, fwd_cells, fwd_images = cell_plan(lengths, periodic, r_list)
    return build_half_list_planned(x, lengths, periodic, r_list, ncell, shifts, fwd_cells,
                                   fwd_images, nchunks)


@njit(cache=True)
def build_half_list_planned(x, lengths, periodic, r_list, ncell, shifts, fwd_cells, fwd_images,
                            nchunks=1):
    """:func:`build_half_list` with the grid from :func:`cell_plan` supplied.

    With ``nchunks = T > 1`` each of T threads lists the rows of an equal contiguous
    range of particles into its own buffer, and the buffers are joined in range
    order: the list is the same as with one thread, whatever ``T``.
    """
    n, dim = x.shape
    wrap_inplace(x, lengths, periodic)
    shift_l = np.zeros((shifts.shape[0], 3))
    shift_l[:, :dim] = shifts * lengths
    cell_of, cstart, order = bin_particles(x, lengths, ncell, nchunks)
    start = np.empty(n + 1, np.int64)
    # room: 1.5 x the expected half-list rows of a uniform density, plus a cell's candidates
    # (a short buffer is detected and the build redone with twice the room)
    ball = np.pi * r_list * r_list if dim == 2 else 4.0 / 3.0 * np.pi * r_list ** 3
    per_row = 0.75 * n / np.prod(lengths) * ball
    slack = 2 * np.max(cstart[1:] - cstart[:-1]) + 64
    if nchunks == 1:
        cap = int(per_row * n) + slack
        while True:
            jlist = np.empty(cap, np.int32)
            image = np.empty(cap, np.int32)
            npair = _list_rows(x, r_list, shift_l, fwd_cells, fwd_images, cell_of, cstart, order,
                               0, n, start, jlist, image)
            if npair >= 0:
                break
            cap *= 2
        start[n] = npair
        return start, jlist[:npair].copy(), image[:npair].copy(), shifts
    cap = int(per_row * n / nchunks) + slack
    while True:
        jbuf = np.empty((nchunks, cap), np.int32)
        ibuf = np.empty((nchunks, cap), np.int32)
        counts = _list_rows_threaded(x, r_list, shift_l, fwd_cells, fwd_images, cell_of, cstart,
                                     order, start, jbuf, ibuf)
        if counts.min() >= 0:
            break
        cap *= 2
    offset = np.zeros(nchunks + 1, np.int64)
    for c in range(nchunks):
        offset[c + 1] = offset[c] + counts[c]
    jlist = np.empty(offset[nchunks], np.int32)
    image = np.empty(offset[nchunks], np.int32)
    _join_rows(jbuf.ravel(), ibuf.ravel(), cap * np.arange(nchunks), offset, start, jlist, image)
    start[n] = offset[nchunks]
    return start, jlist, image, shifts


@njit(cache=True)
def _list_rows(x, r_list, shift_l, fwd_cells, fwd_images, cell_of, cstart, order, i0, i1, start,
               jlist, image):
    """List the pairs of rows ``[i0, i1)`` into ``jlist``, ``image`` (from 0); ``start[i0:i1]``.

    Returns the pair count, or -1 if the buffers were too short.  The candidate loop is
    branch-free (see :func:`build_half_list`).
    """
    three = x.shape[1] == 3
    zero = shift_l.shape[0] // 2
    rl2 = r_list * r_list
    cap = jlist.shape[0]
    npair = 0
    for i in range(i0, i1):
        start[i] = npair
        c = cell_of[i]
        xi0, xi1 = x[i, 0], x[i, 1]
        xi2 = x[i, 2] if three else 0.0
        for q in range(-1, fwd_cells.shape[1]):
            c2 = c if q < 0 else fwd_cells[c, q]
            if c2 < 0:
                continue
            s = zero if q < 0 else fwd_images[c, q]
            p0, p1 = cstart[c2], cstart[c2 + 1]
            if npair + (p1 - p0) >= cap:  # room for every candidate of this cell
                return -1
            s0, s1, s2 = shift_l[s, 0], shift_l[s, 1], shift_l[s, 2]
            for p in range(p0, p1):
                j = order[p]
                d0 = xi0 - x[j, 0] - s0
                d1 = xi1 - x[j, 1] - s1
                d2 = xi2 - x[j, 2] - s2 if three else 0.0
                keep = (d0 * d0 + d1 * d1 + d2 * d2 < rl2) & ((q >= 0) | (j > i))
                jlist[npair] = j
                image[npair] = s
                npair += keep
    return npair


@njit(parallel=True, cache=True)
def _list_rows_threaded(x, r_list, shift_l, fwd_cells, fwd_images, cell_of, cstart, order, start,
                        jbuf, ibuf):
    nchunks = jbuf.shape[0]
    n = x.shape[0]
    counts = np.empty(nchunks, np.int64)
    for c in prange(nchunks):
        counts[c] = _list_rows(x, r_list, shift_l, fwd_cells, fwd_images, cell_of, cstart, order,
                               n * c // nchunks, n * (c + 1) // nchunks, start, jbuf[c], ibuf[c])
    return counts


@njit(parallel=True, cache=True)
def _join_rows(jflat, iflat, base, offset, start, jlist, image):
    """Concatenate per-thread row buffers (chunk ``c``'s pairs at ``jflat[base[c]:]``, ``offset[c+1] -
    offset[c]`` of them) into ``jlist``, ``image``; shift their ``start`` entries to global offsets."""
    nchunks = base.shape[0]
    n = start.shape[0] - 1
    for c in prange(nchunks):
        o = offset[c]
        for i in range(n * c // nchunks, n * (c + 1) // nchunks):
            start[i] += o
        for p in range(offset[c + 1] - o):
            jlist[o + p] = jflat[base[c] + p]
            image[o + p] = iflat[base[c] + p]


@njit(cache=True)
def _prune_rows(x, shift_l, start, jlist, image, r2max, i0, i1, start_out, jout, iout):
    """Keep the pairs of rows ``[i0, i1)`` closer than ``sqrt(r2max)``, in their order, into
    ``jout``, ``iout`` from ``start[i0]`` (never past ``start[i1]``); ``start_out[i]`` counts
    from 0.  Returns the pair count."""
    three = x.shape[1] == 3
    base = start[i0]
    k = 0
    for i in range(i0, i1):
        start_out[i] = k
        xi0, xi1 = x[i, 0], x[i, 1]
        xi2 = x[i, 2] if three else 0.0
        for p in range(start[i], start[i + 1]):
            j, s = jlist[p], image[p]
            d0 = xi0 - x[j, 0] - shift_l[s, 0]
            d1 = xi1 - x[j, 1] - shift_l[s, 1]
            d2 = xi2 - x[j, 2] - shift_l[s, 2] if three else 0.0
            jout[base + k] = j
            iout[base + k] = s
            k += d0 * d0 + d1 * d1 + d2 * d2 < r2max  # branch-free, as the build's candidate loop
    return k


@njit(parallel=True, cache=True)
def _prune_threaded(x, shift_l, start, jlist, image, r2max, start_out, jout, iout, nchunks):
    n = x.shape[0]
    counts = np.empty(nchunks, np.int64)
    for c in prange(nchunks):
        counts[c] = _prune_rows(x, shift_l, start, jlist, image, r2max, n * c // nchunks,
                                n * (c + 1) // nchunks, start_out, jout, iout)
    return counts


@njit(cache=True)
def prune_half_list(x, lengths, start, jlist, image, shifts, r_prune, nchunks=1):
    r"""The pairs of a half list closer than ``r_prune`` now, in list order: ``(start, jlist, image)``.

    The inner list of a two-level (dynamically pruned) Verlet scheme, as in GROMACS:
    the outer list (radius ``r_c + skin``) stays valid while no atom has moved more
    than ``skin/2`` since its build; the inner one, pruned at positions ``x_p`` to
    ``r_prune = r_c + s``, holds every pair within ``r_c`` while, in addition, no atom
    has moved more than ``s/2`` since ``x_p``: for such a pair
    :math:`|\mathbf d_p| \le |\mathbf d| + s < r_c + s`.  Pruning is a pass over the
    list without the cell search, and the force loop then reads no pair far out of range
    (a cold crystal's list of radius ``r_c + 0.3`` holds its second shell, half its pairs).
    The kept pairs keep their order, so forces are summed in the same order as over
    the outer list.  ``nchunks`` threads take equal row ranges (the same list for any count).
    """
    n, dim = x.shape
    shift_l = np.zeros((shifts.shape[0], 3))
    shift_l[:, :dim] = shifts * lengths
    r2max = r_prune * r_prune
    start_out = np.empty(n + 1, np.int64)
    jout = np.empty(jlist.shape[0], np.int32)  # a branch-free write at base + k never passes p
    iout = np.empty(jlist.shape[0], np.int32)
    if nchunks == 1:
        k = _prune_rows(x, shift_l, start, jlist, image, r2max, 0, n, start_out, jout, iout)
        start_out[n] = k
        return start_out, jout[:k].copy(), iout[:k].copy()
    counts = _prune_threaded(x, shift_l, start, jlist, image, r2max, start_out, jout, iout, nchunks)
    offset = np.zeros(nchunks + 1, np.int64)
    base = np.empty(nchunks, np.int64)
    for c in range(nchunks):
        offset[c + 1] = offset[c] + counts[c]
        base[c] = start[n * c // nchunks]
    jl = np.empty(offset[nchunks], np.int32)
    im = np.empty(offset[nchunks], np.int32)
    _join_rows(jout, iout, base, offset, start_out, jl, im)
    start_out[n] = offset[nchunks]
    return start_out, jl, im


@njit(cache=True)
def pair_rows(start):
    """The row of each pair of a half list, ``rows[p] = i`` for ``start[i] <= p < start[i+1]`` (int32).

    For the flat pair loops (:func:`md.forces.accumulate_pairs`): one loop over the pairs
    instead of a loop over rows of about 2 pairs each.  Made without a loop per row: a
    mark at each row's first pair, then a running sum.
    """
    n = start.shape[0] - 1
    npair = start[n]
    rows = np.zeros(npair, np.int32)
    for i in range(1, n):
        p = start[i]
        if p < npair:
            rows[p] += 1
    acc = np.int32(0)
    for p in range(npair):
        acc += rows[p]
        rows[p] = acc
    return rows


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
