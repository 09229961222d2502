r"""Pair forces, potential energy and configurational virial from a half list.

For every listed pair with displacement :math:`\mathbf d = \mathbf x_i - \mathbf x_j - \mathbf S L`
and :math:`r^2 = d^2 < r_c^2`,

.. math::
    \mathbf F_i \mathrel{+}= (f/r)\,\mathbf d,\quad \mathbf F_j \mathrel{-}= (f/r)\,\mathbf d,\quad
    U \mathrel{+}= \phi,\quad W_{ab} \mathrel{+}= (f/r)\, d_a d_b ,

so that the pressure tensor is :math:`P_{ab} V = \sum_i m v_a v_b + W_{ab}`.
The potential enters only through its kernel code and parameters (see :mod:`md.potentials`).

Threads: the i-range is cut into chunks with equal pair counts.  On sampled steps
(:func:`pair_forces`) each chunk adds into its own force buffer (no scatter race
across threads), then the buffers are summed in chunk order, the threads splitting
the atoms (static ranges; energy and virial partial sums too are added in chunk
order).  On the steps between samples (:func:`owned_forces`) each thread owns its
chunk's rows and sums their forces completely, a pair across two chunks being
evaluated once by each owner, so that the thread can kick and drift its rows in the
same parallel region (:func:`md.integrators.forces_kick_drift`).  Either way a given
thread count reproduces bit for bit.  One thread runs the same chunk kernel directly.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from hybrid.core.neighbours import pair_rows

from .potentials import HOLIAN_LJ, LJ, POSCH, TABLE, WEIGHT, pair_kernel


@njit(inline="always")
def accumulate_pairs(kind, params, x, lengths, start, jlist, image, shifts, rows, i0, i1, f, w, tally):
    """Add forces of pairs with first index in ``[i0, i1)`` into ``f`` and ``w``; return U.

    ``rows`` is the row of each pair (:func:`hybrid.core.neighbours.pair_rows`).
    The unweighted copies of :func:`_kinds` (no weights, no site energies: compiled out).
    Inlined: a call of it adds no compiled copy of its own for each caller's constants.
    """
    none = params[:0]
    return _kinds(kind, params, x, lengths, start, jlist, image, shifts, rows, i0, i1, f, w, tally, none, none,
                  False, False)


@njit(inline="always")
def _kinds(kind, params, x, lengths, start, jlist, image, shifts, rows, i0, i1, f, w, tally, weight, site,
           weighted, owned):
    """:func:`_pair_loop` dispatched on ``kind``.

    One compiled copy of the loop per potential kind (and per ``weighted``, ``owned``), each
    with its kind a constant: numba compiles a jitted call with constant arguments for their
    literal values, so every copy is a loop with a single kernel in it.  (With the kind a
    run-time value the heavier kernels' code in the loop body doubled the cost of the
    Posch loop, and made the crystal's weighted loop 2.3x slower,
    ``benchmarks/solid_band_substeps.py --profile``.)  The rows and ``tally`` are made
    run-time values here, so that a caller's constant 0 or True does not compile yet another
    copy.  The copies are called, not inlined into each caller: inlined, every kernel that
    calls this function compiled all of them again (minutes of compilation in a fresh
    process).  A new potential kind adds a line here.
    """
    lo, hi, tal = np.int64(i0), np.int64(i1), bool(tally)
    if kind == POSCH:
        return _pair_loop(POSCH, params, x, lengths, start, jlist, image, shifts, rows, lo, hi, f, w,
                          tal, weight, site, weighted, owned)
    if kind == LJ:
        return _pair_loop(LJ, params, x, lengths, start, jlist, image, shifts, rows, lo, hi, f, w,
                          tal, weight, site, weighted, owned)
    if kind == HOLIAN_LJ:
        return _pair_loop(HOLIAN_LJ, params, x, lengths, start, jlist, image, shifts, rows, lo, hi, f, w,
                          tal, weight, site, weighted, owned)
    if kind == WEIGHT:
        return _pair_loop(WEIGHT, params, x, lengths, start, jlist, image, shifts, rows, lo, hi, f, w,
                          tal, weight, site, weighted, owned)
    return _pair_loop(TABLE, params, x, lengths, start, jlist, image, shifts, rows, lo, hi, f, w,
                      tal, weight, site, weighted, owned)


@njit(cache=True)
def _pair_loop(kind, params, x, lengths, start, jlist, image, shifts, rows, i0, i1, f, w, tally,
               weight, site, weighted, owned):
    """The pair loop of :func:`accumulate_pairs`.

    One flat loop over the pairs of rows ``[i0, i1)``, the row of each pair read from
    ``rows``; the row's force is summed in registers and added to ``f`` when the next
    row begins, so the sums are those of a loop over rows and their pairs, in the same
    order, bit for bit.  A fluid row holds about 2 pairs: a loop per row cost 1.2-1.7x the
    flat loop (its inner loop's entry, exit and remainder code per row; N = 10^4 Posch
    fluid at rho = 1, 16,859 pairs, timed side by side: 170 against 138 us, and 145 against
    85 us in another hour of the shared machine).

    Kernels return zero beyond their cutoff, so the Posch, weight and table loops
    have no cutoff branch: in a fluid a listed pair is inside the cutoff about two
    times in three, a branch the predictor loses.  The Lennard-Jones kinds (with
    ``r_c^2`` at ``params[6]``) do skip listed pairs beyond the cutoff: in a crystal
    the list holds whole shells, in range or not, so the test is predictable, and
    skipping the out-of-range half of the pairs doubled the speed of the triangular
    crystal's loop (measured, ``benchmarks/md_throughput.py --potential holian-lj``).
    ``kind`` is a constant in every copy, so the test is compiled only into those.
    Coordinates are carried as three scalars, the third zero in 2D, so one loop
    serves both dimensions.  With ``tally`` false the energy and virial are not
    accumulated (returns 0; ``w`` untouched): the steps between samples need forces
    only, as in LAMMPS (25 % of the loop's time, measured on the crystal).

    ``weighted`` (a constant in every copy): each pair's energy and force are scaled by
    :math:`(c_i + c_j)/2` with ``weight`` (n,) :math:`c`, and, if ``site`` has length n,
    half of each scaled pair energy is added to each partner's ``site`` entry
    (:func:`weighted_pair_forces`).  The unweighted copies compile none of it.

    ``owned`` (a constant in every copy): the partner's share ``F_j -= ...`` is added only
    for ``j`` in ``[i0, i1)``, the rows of this call (:func:`owned_forces`).
    """
    dim = x.shape[1]
    three = dim == 3
    sl = np.zeros((shifts.shape[0], 3))
    sl[:, :dim] = shifts * lengths
    skip_beyond = kind == LJ or kind == HOLIAN_LJ
    rc2 = params[6] if skip_beyond else 0.0
    u = 0.0
    w00 = w01 = w02 = w11 = w12 = w22 = 0.0
    p0, p1 = start[i0], start[i1]
    i = np.uint32(rows[p0]) if p1 > p0 else np.uint32(0)  # the row being summed
    xi0 = xi1 = xi2 = 0.0
    if p1 > p0:
        xi0, xi1 = x[i, 0], x[i, 1]
        xi2 = x[i, 2] if three else 0.0
    fi0 = fi1 = fi2 = 0.0
    for p in range(p0, p1):
        r = np.uint32(rows[p])
        if r != i:  # the next row: its first pair (about one pair in two in a fluid)
            f[i, 0] += fi0
            f[i, 1] += fi1
            if three:
                f[i, 2] += fi2
            fi0 = fi1 = fi2 = 0.0
            i = r
            xi0, xi1 = x[i, 0], x[i, 1]
            xi2 = x[i, 2] if three else 0.0
        j = np.uint32(jlist[p])  # unsigned: no negative-index wraparound code (17 %)
        s = np.uint32(image[p])
        d0 = xi0 - x[j, 0] - sl[s, 0]
        d1 = xi1 - x[j, 1] - sl[s, 1]
        if three:
            d2 = xi2 - x[j, 2] - sl[s, 2]
            r2 = d0 * d0 + d1 * d1 + d2 * d2
        else:
            d2 = 0.0
            r2 = d0 * d0 + d1 * d1
        if skip_beyond and not r2 < rc2:
            continue
        phi, fr = pair_kernel(kind, r2, params)
        if weighted:
            c = 0.5 * (weight[i] + weight[j])
            phi *= c
            fr *= c
            if site.shape[0] > 0:
                site[i] += 0.5 * phi
                site[j] += 0.5 * phi
        g0, g1 = fr * d0, fr * d1
        fi0 += g0
        fi1 += g1
        mine = not owned or (j >= i0 and j < i1)
        if mine:
            f[j, 0] -= g0
            f[j, 1] -= g1
        if three:  # the 3D terms are not even computed in 2D
            g2 = fr * d2
            fi2 += g2
            if mine:
                f[j, 2] -= g2
        if tally:
            u += phi
            w00 += g0 * d0
            w01 += g0 * d1
            w11 += g1 * d1
            if three:
                w02 += g0 * d2
                w12 += g1 * d2
                w22 += fr * d2 * d2
    if p1 > p0:
        f[i, 0] += fi0
        f[i, 1] += fi1
        if three:
            f[i, 2] += fi2
    if not tally:
        return u
    w[0, 0] += w00
    w[0, 1] += w01
    w[1, 0] += w01
    w[1, 1] += w11
    if three:
        w[0, 2] += w02
        w[2, 0] += w02
        w[1, 2] += w12
        w[2, 1] += w12
        w[2, 2] += w22
    return u


@njit(cache=True)
def list_rows(start, rows):
    """``rows`` if given, else :func:`hybrid.core.neighbours.pair_rows` of ``start``."""
    if rows is None:
        return pair_rows(start)
    return rows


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


@njit(cache=True)
def _cross_rows(start, jlist, image, i0, i1, ci, cj, cs):
    """The pairs of rows ``[i0, i1)`` whose partner lies outside them, into ``ci, cj, cs``; their count."""
    k = 0
    for i in range(i0, i1):
        for p in range(start[i], start[i + 1]):
            j = jlist[p]
            if j < i0 or j >= i1:
                ci[k] = i
                cj[k] = j
                cs[k] = image[p]
                k += 1
    return k


@njit(parallel=True, cache=True)
def _cross_threaded(start, jlist, image, bounds, ci, cj, cs, counts):
    for c in prange(bounds.shape[0] - 1):
        counts[c] = _cross_rows(start, jlist, image, bounds[c], bounds[c + 1], ci[c], cj[c], cs[c])


@njit(cache=True)
def owner_plan(start, jlist, image, nchunks):
    """Rows and crossing pairs of :func:`owned_forces` for ``nchunks`` threads.

    Returns ``(bounds, ci, cj, cs, counts)``: thread ``c`` owns rows ``[bounds[c],
    bounds[c+1])`` (equal pair counts, :func:`chunk_bounds`); ``ci[c, :counts[c]]``,
    ``cj``, ``cs`` are its rows' pairs ``(i, j, image)`` whose partner ``j`` another thread
    owns.  Made when the list changes (a pruning), in one parallel region.
    """
    bounds = chunk_bounds(start, nchunks)
    cap = 1
    for c in range(nchunks):
        cap = max(cap, start[bounds[c + 1]] - start[bounds[c]])
    ci = np.empty((nchunks, cap), np.int32)
    cj = np.empty((nchunks, cap), np.int32)
    cs = np.empty((nchunks, cap), np.int32)
    counts = np.empty(nchunks, np.int64)
    _cross_threaded(start, jlist, image, bounds, ci, cj, cs, counts)
    return bounds, ci, cj, cs, counts


@njit(cache=True)
def owned_forces(kind, params, x, lengths, start, jlist, image, shifts, rows, plan, c, f):
    r"""The complete pair forces on thread ``c``'s rows (``plan`` of :func:`owner_plan`) into ``f``.

    The rows' own pairs are summed as in :func:`accumulate_pairs`, except that a partner
    owned by another thread gets no share; then the pairs of other threads' rows that end
    on one of these rows (their crossing pairs) add the partner's share, in thread order.
    A crossing pair is so evaluated twice, once by each owner: no thread writes another's
    rows, and no sum over per-thread buffers is needed before the forces are used (the
    cost: the pairs across the chunk borders, about a cell row per border).  Forces only
    (the steps between samples).  Only rows ``[bounds[c], bounds[c+1])`` of ``f`` are written.
    """
    bounds, ci, cj, cs, counts = plan
    i0, i1 = bounds[c], bounds[c + 1]
    dim = x.shape[1]
    for i in range(i0, i1):
        for a in range(dim):
            f[i, a] = 0.0
    none = params[:0]
    _kinds(kind, params, x, lengths, start, jlist, image, shifts, rows, i0, i1, f, f[:0, :0], False, none,
           none, False, True)
    sl = shifts * lengths
    for t in range(counts.shape[0]):
        if t == c:
            continue
        for q in range(counts[t]):
            j = cj[t, q]
            if j < i0 or j >= i1:
                continue
            i, s = ci[t, q], cs[t, q]
            r2 = 0.0
            for a in range(dim):
                d = x[i, a] - x[j, a] - sl[s, a]
                r2 += d * d
            if (kind == LJ or kind == HOLIAN_LJ) and not r2 < params[6]:  # as in _pair_loop
                continue
            _, fr = pair_kernel(kind, r2, params)
            for a in range(dim):
                f[j, a] -= fr * (x[i, a] - x[j, a] - sl[s, a])


@njit(parallel=True, cache=True)
def _threaded(kind, params, x, lengths, start, jlist, image, shifts, rows, f, fbuf, wbuf, ubuf, bounds,
              tally):
    """The pair loop's one parallel region: chunk ``c`` into ``fbuf[c]`` (``c = 0``: into ``f``),
    ``wbuf[c]``, ``ubuf[c]``.  Nothing else at this level: numba makes every array
    expression or ``np.zeros`` of a ``parallel=True`` function a parallel region of its
    own, each a start and join of the threads (see :mod:`md.simulation`)."""
    nchunks = fbuf.shape[0]
    for c in prange(nchunks):
        wbuf[c, :, :] = 0.0
        if c == 0:  # chunk 0 adds into f itself: one buffer fewer to clear and read
            f[:, :] = 0.0
            ubuf[c] = accumulate_pairs(kind, params, x, lengths, start, jlist, image, shifts, rows,
                                       bounds[c], bounds[c + 1], f, wbuf[c], tally)
        else:
            fbuf[c, :, :] = 0.0
            ubuf[c] = accumulate_pairs(kind, params, x, lengths, start, jlist, image, shifts, rows,
                                       bounds[c], bounds[c + 1], fbuf[c], wbuf[c], tally)


@njit(cache=True)
def add_force_parts(fbuf, f, i0, i1):
    """Rows ``[i0, i1)``: ``f <- f + fbuf[1] + fbuf[2] + ...``, in this order (see :func:`pair_forces_parts`)."""
    nchunks, _, dim = fbuf.shape
    for i in range(i0, i1):
        for a in range(dim):
            t = f[i, a]
            for c in range(1, nchunks):
                t += fbuf[c, i, a]
            f[i, a] = t


@njit(parallel=True, cache=True)
def _reduce(fbuf, f):
    nchunks, n, _ = fbuf.shape
    for k in prange(nchunks):
        add_force_parts(fbuf, f, n * k // nchunks, n * (k + 1) // nchunks)


@njit(cache=True)
def pair_forces_parts(kind, params, x, lengths, start, jlist, image, shifts, rows, f, w, fbuf, wbuf,
                      tally=True):
    """:func:`pair_forces` without the final sum over threads; return U.

    With ``fbuf.shape[0] = T > 1`` the forces are left in parts: ``f`` holds those
    of the first chunk of pairs and ``fbuf[c]`` those of chunk ``c >= 1``; the force
    is ``f + fbuf[1] + ... + fbuf[T-1]`` in this order (:func:`add_force_parts`).
    ``w`` is complete.  One thread: the same as :func:`pair_forces`.  ``rows``: the row of
    each pair (:func:`hybrid.core.neighbours.pair_rows`).
    """
    w[:, :] = 0.0
    nchunks = fbuf.shape[0]
    if nchunks == 1:
        f[:, :] = 0.0
        return accumulate_pairs(kind, params, x, lengths, start, jlist, image, shifts, rows,
                                0, x.shape[0], f, w, tally)
    bounds = chunk_bounds(start, nchunks)
    ubuf = np.empty(nchunks)
    _threaded(kind, params, x, lengths, start, jlist, image, shifts, rows, f, fbuf, wbuf, ubuf, bounds,
              tally)
    u = 0.0
    for c in range(nchunks):  # fixed order
        u += ubuf[c]
        w += wbuf[c]
    return u


@njit(cache=True)
def pair_forces(kind, params, x, lengths, start, jlist, image, shifts, f, w, fbuf, wbuf, tally=True,
                rows=None):
    """Overwrite ``f`` (n, dim) and ``w`` (dim, dim) with the pair forces and virial; return U.

    ``fbuf`` (nthreads, n, dim) and ``wbuf`` (nthreads, dim, dim) are work buffers;
    with ``nthreads == 1`` they are unused.  ``tally=False``: forces only (``w`` zero,
    returns 0).  ``rows``: the row of each pair (:func:`hybrid.core.neighbours.pair_rows`),
    made here if not given (an engine that reuses its list passes it).
    """
    u = pair_forces_parts(kind, params, x, lengths, start, jlist, image, shifts, list_rows(start, rows),
                          f, w, fbuf, wbuf, bool(tally))  # a run-time flag below: one copy for every caller
    if fbuf.shape[0] > 1:
        _reduce(fbuf, f)
    return u


@njit(cache=True)
def weighted_pair_forces(kind, params, x, lengths, start, jlist, image, shifts, weight, f, w, site, rows=None):
    r"""Forces, virial and energy of the site-weighted pair energy; overwrites ``f``, ``w``, returns U.

    .. math::
        U_c = \sum_i c_i E_i = \sum_{i<j} \tfrac12 (c_i + c_j)\,\phi(r_{ij}),\qquad
        E_i = \tfrac12 \sum_{j \ne i} \phi(r_{ij}),

    with fixed per-atom weights ``weight`` :math:`c_i` (n,), so that
    :math:`\mathbf F_i = -\partial U_c/\partial\mathbf x_i` is the sum of the pair forces
    each scaled by :math:`(c_i + c_j)/2`: Newton's third law holds pair by pair.  The
    energy weights of a bridging-domain handshake (:mod:`coupling.bridging`): atoms
    deep in the atomistic zone have :math:`c = 1`, those in the overlap a share that falls
    to 0 at the continuum side.  ``site`` (n,) receives the weighted site energies
    :math:`\tfrac12\sum_j \tfrac12(c_i + c_j)\phi_{ij}` (overwritten; length 0: not
    computed), whose sum is U.  The same pair loop and kernels as :func:`pair_forces`
    (one thread).  ``w`` of shape (0, 0): forces only (the steps between samples; returns 0), the
    same forces bit for bit (a flag in the arrays' shapes, as ``site``'s: one compiled signature).
    ``rows`` as in :func:`pair_forces`.
    """
    tally = w.shape[0] > 0
    f[:, :] = 0.0
    w[:, :] = 0.0
    if site.shape[0] > 0:
        site[:] = 0.0
    return _kinds(kind, params, x, lengths, start, jlist, image, shifts, list_rows(start, rows), 0,
                  x.shape[0], f, w, tally, weight, site, True, False)
