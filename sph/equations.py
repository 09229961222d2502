r"""The SPH particle equations as compiled pair loops over a half neighbour list.

Notation: :math:`\mathbf d = \mathbf x_i - \mathbf x_j - \mathbf S L` (the listed
image of ``j``), :math:`r = |\mathbf d|`,
:math:`\nabla_i w_{ij} = w'(r)\,\mathbf d/r`, :math:`\mathbf v_{ij} = \mathbf v_i - \mathbf v_j`.
Each pair is visited once and added to both partners, so every pair sum is
antisymmetric (or symmetric) by construction: momentum and energy balance hold
to round-off, not to discretisation error.

* density (section 3): :math:`\rho_i = m_i w(0) + \sum_j m_j w_{ij}`
* gradients (section 3): :math:`\rho_i\langle\nabla\mathbf v\rangle_i = -\sum_j m_j \nabla_i w_{ij}\,\mathbf v_{ij}`,
  stored as ``gv[i, a, b]`` :math:`= \partial v_b/\partial x_a`; the same for ``kT``
* stress: :math:`\sigma = -P I + \eta(L + L^T - \tfrac{2}{d}(\nabla\cdot v) I) + \eta_b (\nabla\cdot v) I`,
  with ``L = gv``.  In 2D (``d = 2``) this is the paper's
  :math:`-P I + \eta(\nabla v + \nabla v^T) + (\eta_b - \eta)(\nabla\cdot v) I`;
  in 3D it is the usual Newtonian stress with traceless shear part.  A stress law with
  history (:mod:`sph.material`) adds its tensor :math:`S` to :math:`\sigma`.
* motion (Monaghan 1992, section 7 of the paper):
  :math:`\dot{\mathbf v}_i = \sum_j m_j [(\sigma/\rho^2)_i + (\sigma/\rho^2)_j]\cdot\nabla_i w_{ij}`
* energy: :math:`\dot e_i = -\sum_j m_j\, \mathbf v_{ij}\cdot(\sigma/\rho^2)_i\cdot\nabla_i w_{ij}
  + \sum_j \frac{m_j}{\rho_i\rho_j}\,\frac{4\kappa_i\kappa_j}{\kappa_i + \kappa_j}\,
  (T_i - T_j)\,\frac{r\,w'(r)}{r^2 + \epsilon^2}`.
  The first sum is :math:`\sigma_i : \langle\nabla v\rangle_i/\rho_i`; paired with the
  equation of motion it makes :math:`\sum_i m_i(v_i^2/2 + e_i)` constant exactly
  (the pair ``ij`` terms cancel for any symmetric stresses).  The second is
  Monaghan's one-step conduction form (Cleary & Monaghan 1999): it needs no
  temperature gradient, conserves energy pairwise and equals
  :math:`\nabla\cdot(\kappa\nabla T)/\rho` for smooth fields; :math:`\epsilon` (a
  small fraction of ``dr``) only tames the cusp function's :math:`w'(0)\ne 0`.

Layout of the loops: :func:`summation_density` walks the neighbour list (pairs
within ``dr`` + skin); besides the density it sums the velocity gradient (when
viscous) and writes the pairs actually within ``dr`` into a compact list (CSR ``pstart``; partner ``pj``,
:math:`w'(r)/r` in ``pf``, :math:`\mathbf d` in ``pd``), which the later passes
read without recomputing distances or weight functions.  Coordinates are carried
as three scalars (the third zero in 2D) so that one loop serves both dimensions
without small arrays in the hot loop.

References
----------
1. J. J. Monaghan, Annu. Rev. Astron. Astrophys. 30, 543 (1992),
   doi:10.1146/annurev.aa.30.090192.002551
2. P. W. Cleary and J. J. Monaghan, J. Comput. Phys. 148, 227 (1999),
   doi:10.1006/jcph.1998.6118
"""

from __future__ import annotations

import numpy as np
from numba import int64, njit, prange, uint64

from hybrid.core.kernels import shape, shape_derivative

from .material import STRESS_DEVIATORIC


@njit(cache=True)
def pair_buffers(n, dim, start, nchunks):
    """The per-thread buffers of the threaded pair passes for ``n`` particles in ``dim``
    dimensions, a listed pair list of CSR ``start`` and ``nchunks`` threads: a tuple to pass
    as ``work`` to :func:`summation_density_work` and :func:`momentum_energy_work` (and to
    keep between calls: allocating them at every call cost page faults and time outside the
    parallel regions).  Chunks ``1 .. nchunks - 1`` write their compact pairs into the scratch
    arrays (capacity: their rows' listed pairs), their rows' starts into row ``c`` of the last
    array (scratch indices, ``[c, i1]`` the chunk's end) and sum into the row buffers; chunk 0
    writes and sums in place."""
    nchunks = max(1, nchunks)
    cap = max(1, start[n] - start[n // nchunks]) if nchunks > 1 else 1
    nb = n if nchunks > 1 else 0
    return (np.zeros((nchunks, nb)), np.zeros((nchunks, nb, dim, dim)), np.empty(cap, np.int64),
            np.empty(cap), np.empty((cap, dim)), np.zeros(nchunks, np.int64), np.zeros((nchunks, nb, dim)),
            np.zeros((nchunks, nb)), np.zeros((nchunks, nb + 1 if nchunks > 1 else 0), np.int64))


@njit(cache=True)
def summation_density(code, dr, norm, x, m, lengths, start, jlist, image, shifts, rho,
                      pstart, pj, pf, pd, v, with_gv, gv, nchunks=1):
    r"""Overwrite ``rho`` with :math:`m_i w(0) + \sum_j m_j w_{ij}` and fill the compact pair list.

    ``pstart`` (n + 1,), ``pj``, ``pf`` (capacity >= listed pairs) and ``pd``
    (capacity, dim) receive the pairs with :math:`0 < r < dr` (see module
    docstring); returns their number.  With ``with_gv`` the same walk also sums the
    velocity gradient (it needs no partner density), overwriting ``gv`` (n, dim,
    dim) with :math:`\langle\partial v_b/\partial x_a\rangle_i =
    -\rho_i^{-1}\sum_j m_j (\nabla_i w_{ij})_a (v_{ij})_b`.

    ``nchunks > 1``: that many threads walk equal row ranges (:func:`summation_density_work`,
    here with buffers allocated for this call).  The compact list is the same for any
    ``nchunks``; sums differ in round-off.
    """
    n, dim = x.shape
    work = pair_buffers(n, dim, start, nchunks)
    return summation_density_work(code, dr, norm, x, m, lengths, start, jlist, image, shifts, rho,
                                  pstart, pj, pf, pd, v, with_gv, gv, nchunks, work)


@njit(cache=True)
def summation_density_work(code, dr, norm, x, m, lengths, start, jlist, image, shifts, rho,
                           pstart, pj, pf, pd, v, with_gv, gv, nchunks, work):
    """:func:`summation_density` with the per-thread buffers ``work`` of :func:`pair_buffers`
    (made for this list and at least ``nchunks`` chunks).

    ``nchunks > 1``: one parallel region walks equal row ranges, chunk 0 adding into
    ``rho``, ``gv`` and writing its compact pairs in place, every other chunk into its own
    row buffers and the scratch pair arrays; a second region adds the buffers in chunk order
    (threads over rows), divides the gradient by the density and copies the scratch pairs to
    their final places (threads over equal shares of the pairs)."""
    if nchunks > 1:
        return summation_density_split(code, dr, norm, x, m, lengths, start, jlist, image, shifts, rho,
                                       pstart, pj, pf, pd, v, with_gv, gv, nchunks, work, True)
    n, dim = x.shape
    sl = np.zeros((shifts.shape[0], 3))
    sl[:, :dim] = shifts * lengths
    w0 = norm * shape(code, 0.0)
    for i in range(n):
        rho[i] = m[i] * w0
    if with_gv:
        gv[:, :, :] = 0.0
    k = _density_rows(code, dr, norm, x, m, sl, start, jlist, image, rho, pstart, pj, pf, pd,
                      v, with_gv, gv, 0, n, 0)
    pstart[n] = k
    if with_gv:
        for i in range(n):
            gv[i] *= 1.0 / rho[i]
    return k


@njit(cache=True)
def summation_density_split(code, dr, norm, x, m, lengths, start, jlist, image, shifts, rho,
                            pstart, pj, pf, pd, v, with_gv, gv, nchunks, work, move):
    """:func:`summation_density_work` on ``nchunks > 1`` chunks; with ``move`` False the compact
    pairs of chunks >= 1 stay in the scratch arrays of ``work`` (the list is *split*: rows of
    chunk 0 in ``pstart``, ``pj``, ``pf``, ``pd``; rows of chunk ``c`` in ``work[8][c]``,
    ``work[2..4]``), which :func:`momentum_energy_split` reads as they are and
    :func:`compact_split` moves to their places when another pass needs the whole list
    (``pstart[n]`` is set either way).  Returns the number of compact pairs."""
    n, dim = x.shape
    sl = np.zeros((shifts.shape[0], 3))
    sl[:, :dim] = shifts * lengths
    w0 = norm * shape(code, 0.0)
    rbuf, gbuf, sj, sf, sd, cnt, sp = work[0], work[1], work[2], work[3], work[4], work[5], work[8]
    _density_threaded(code, dr, norm, x, m, sl, start, jlist, image, rho, pstart, pj, pf, pd, v,
                      with_gv, gv, w0, nchunks, rbuf, gbuf, sj, sf, sd, cnt, sp)
    off = np.empty(nchunks + 1, np.int64)
    off[0] = 0
    for c in range(nchunks):
        off[c + 1] = off[c] + cnt[c]
    _density_combine(rho, pstart, pj, pf, pd, with_gv, gv, start, nchunks, rbuf, gbuf, sj, sf, sd, off, sp,
                     move)
    k = off[nchunks]
    pstart[n] = k
    return k


@njit(cache=True)
def compact_split(pstart, pj, pf, pd, start, nchunks, work):
    """Move the scratch pairs of a split list (:func:`summation_density_split` with ``move``
    False) to their places: afterwards the compact list is the one of ``move`` True, bit for bit."""
    cnt = work[5]
    off = np.empty(nchunks + 1, np.int64)
    off[0] = 0
    for c in range(nchunks):
        off[c + 1] = off[c] + cnt[c]
    _compact_threaded(pstart, pj, pf, pd, start, nchunks, work[2], work[3], work[4], off, work[8])


@njit(parallel=True, cache=True)
def _density_threaded(code, dr, norm, x, m, sl, start, jlist, image, rho, pstart, pj, pf, pd, v,
                      with_gv, gv, w0, nchunks, rbuf, gbuf, sj, sf, sd, cnt, sp):
    """The walk of the rows' chunks, one per thread (:func:`summation_density_work`); chunk ``c``'s
    compact pairs counted in ``cnt[c]``, those of chunks >= 1 from scratch index
    ``start[i0] - start[n // nchunks]`` on (``sp[c]`` of their rows holding scratch indices,
    ``sp[c, i1]`` the end; chunk 0 sets ``pstart`` of its rows and ``pstart[i1]``)."""
    n = x.shape[0]
    base = start[n // nchunks]
    for c in prange(nchunks):
        i0, i1 = n * c // nchunks, n * (c + 1) // nchunks
        if c == 0:
            for i in range(n):
                rho[i] = m[i] * w0
            if with_gv:
                gv[:, :, :] = 0.0
            cnt[0] = _density_rows(code, dr, norm, x, m, sl, start, jlist, image, rho, pstart, pj,
                                   pf, pd, v, with_gv, gv, i0, i1, 0)
            pstart[i1] = cnt[0]
        else:
            rbuf[c, :] = 0.0
            if with_gv:
                gbuf[c, :, :, :] = 0.0
            k0 = start[i0] - base
            k1 = _density_rows(code, dr, norm, x, m, sl, start, jlist, image, rbuf[c], sp[c], sj,
                               sf, sd, v, with_gv, gbuf[c], i0, i1, k0)
            sp[c, i1] = k1
            cnt[c] = k1 - k0


@njit(parallel=True, cache=True)
def _density_combine(rho, pstart, pj, pf, pd, with_gv, gv, start, nchunks, rbuf, gbuf, sj, sf, sd, off, sp,
                     move):
    """Second region of :func:`summation_density_work`: per thread, its rows' buffer sums (chunk
    order) and gradient division, then with ``move`` as :func:`compact_split`."""
    n, dim = rho.shape[0], pd.shape[1]
    for c in prange(nchunks):
        for i in range(uint64(n * c // nchunks), uint64(n * (c + 1) // nchunks)):
            t = rho[i]
            for b in range(1, nchunks):
                t += rbuf[b, i]
            rho[i] = t
            if with_gv:
                inv = 1.0 / t
                for a in range(dim):
                    for e in range(dim):
                        g = gv[i, a, e]
                        for b in range(1, nchunks):
                            g += gbuf[b, i, a, e]
                        gv[i, a, e] = g * inv
        if move:
            _compact_share(pstart, pj, pf, pd, start, nchunks, sj, sf, sd, off, sp, c)


@njit(parallel=True, cache=True)
def _compact_threaded(pstart, pj, pf, pd, start, nchunks, sj, sf, sd, off, sp):
    for c in prange(nchunks):
        _compact_share(pstart, pj, pf, pd, start, nchunks, sj, sf, sd, off, sp, c)


@njit(cache=True)
def _compact_share(pstart, pj, pf, pd, start, nchunks, sj, sf, sd, off, sp, c):
    """Thread ``c``'s part of the compaction: ``pstart`` of chunk ``c``'s rows from ``sp[c]``
    shifted to the final offsets ``off`` (chunk ``b``'s pairs go to ``off[b]`` on), then its
    equal share of the scratch pairs copied to their final places."""
    n, dim = pstart.shape[0] - 1, pd.shape[1]
    base = start[n // nchunks]
    moved = off[nchunks] - off[1]  # pairs of chunks >= 1, in scratch
    if c > 0:
        i0, i1 = n * c // nchunks, n * (c + 1) // nchunks
        shift = off[c] - (start[i0] - base)
        for i in range(i0, i1):
            pstart[i] = sp[c, i] + shift
    # this thread's share [q0, q1) of the moved pairs, counted from the first of chunk 1
    q0, q1 = moved * c // nchunks, moved * (c + 1) // nchunks
    for b in range(1, nchunks):
        lo, hi = off[b] - off[1], off[b + 1] - off[1]  # chunk b's part of the moved pairs
        a0, a1 = max(lo, q0), min(hi, q1)
        if a0 < a1:
            ib = n * b // nchunks
            src = uint64(start[ib] - base - lo)  # scratch index = src + moved index (>= 0)
            dst = uint64(off[1])  # final index = dst + moved index
            for q in range(uint64(a0), uint64(a1)):  # unsigned: no negative-index code
                pj[dst + q] = sj[src + q]
                pf[dst + q] = sf[src + q]
                for a in range(uint64(dim)):
                    pd[dst + q, a] = sd[src + q, a]


@njit(cache=True)
def _density_rows(code, dr, norm, x, m, sl, start, jlist, image, rho, pstart, pj, pf, pd, v,
                  with_gv, gv, i0, i1, k):
    """The walk of :func:`summation_density` over rows ``[i0, i1)``: adds the pair terms to
    ``rho`` and ``gv``, writes compact pairs from index ``k`` on; returns the next index."""
    three = x.shape[1] == 3
    dr2 = dr * dr
    inv_dr = 1.0 / dr
    one = uint64(1)
    k = uint64(k)  # unsigned indices: numba adds no negative-index code to their reads and writes
    for i in range(uint64(i0), uint64(i1)):
        pstart[i] = k
        xi0, xi1 = x[i, 0], x[i, 1]
        xi2 = x[i, 2] if three else 0.0
        vi0, vi1 = v[i, 0], v[i, 1]
        vi2 = v[i, 2] if three else 0.0
        mi = m[i]
        rho_i = 0.0
        a00 = a01 = a02 = a10 = a11 = a12 = a20 = a21 = a22 = 0.0
        for p in range(uint64(start[i]), uint64(start[i + one])):
            j = uint64(jlist[p])
            s = uint64(image[p])
            d0 = xi0 - x[j, 0] - sl[s, 0]
            d1 = xi1 - x[j, 1] - sl[s, 1]
            d2 = xi2 - x[j, 2] - sl[s, 2] if three else 0.0
            r2 = d0 * d0 + d1 * d1 + d2 * d2
            if r2 < dr2:
                r = np.sqrt(r2)
                q = r * inv_dr
                mj = m[j]
                w = norm * shape(code, q)
                rho_i += mj * w
                rho[j] += mi * w
                if r2 > 0.0:
                    f = norm * inv_dr * shape_derivative(code, q) / r
                    pj[k] = j
                    pf[k] = f
                    pd[k, 0] = d0
                    pd[k, 1] = d1
                    if three:
                        pd[k, 2] = d2
                    k += one
                    if with_gv:
                        g0, g1, g2 = f * d0, f * d1, f * d2
                        u0, u1 = vi0 - v[j, 0], vi1 - v[j, 1]
                        c00, c01, c10, c11 = g0 * u0, g0 * u1, g1 * u0, g1 * u1
                        a00 -= mj * c00
                        a01 -= mj * c01
                        a10 -= mj * c10
                        a11 -= mj * c11
                        gv[j, 0, 0] -= mi * c00
                        gv[j, 0, 1] -= mi * c01
                        gv[j, 1, 0] -= mi * c10
                        gv[j, 1, 1] -= mi * c11
                        if three:
                            u2 = vi2 - v[j, 2]
                            c02, c12, c20, c21, c22 = g0 * u2, g1 * u2, g2 * u0, g2 * u1, g2 * u2
                            a02 -= mj * c02
                            a12 -= mj * c12
                            a20 -= mj * c20
                            a21 -= mj * c21
                            a22 -= mj * c22
                            gv[j, 0, 2] -= mi * c02
                            gv[j, 1, 2] -= mi * c12
                            gv[j, 2, 0] -= mi * c20
                            gv[j, 2, 1] -= mi * c21
                            gv[j, 2, 2] -= mi * c22
        rho[i] += rho_i
        if with_gv:
            gv[i, 0, 0] += a00
            gv[i, 0, 1] += a01
            gv[i, 1, 0] += a10
            gv[i, 1, 1] += a11
            if three:
                gv[i, 0, 2] += a02
                gv[i, 1, 2] += a12
                gv[i, 2, 0] += a20
                gv[i, 2, 1] += a21
                gv[i, 2, 2] += a22
    return int64(k)


@njit(cache=True)
def scalar_gradient(pstart, pj, pf, pd, phi, m, rho, out, nchunks=1):
    r"""Overwrite ``out`` (n, dim) with :math:`\langle\nabla\phi\rangle_i =
    -\rho_i^{-1}\sum_j m_j \nabla_i w_{ij} (\phi_i - \phi_j)` (the temperature gradient).

    ``nchunks > 1``: threads over equal row ranges, as :func:`momentum_energy`."""
    n = out.shape[0]
    out[:, :] = 0.0
    if nchunks == 1:
        _scalar_gradient_rows(pstart, pj, pf, pd, phi, m, out, 0, n)
    else:
        add_chunk_parts(_scalar_gradient_threaded(pstart, pj, pf, pd, phi, m, out, nchunks), out,
                        np.zeros((nchunks, 0)), np.zeros(0))
    for i in range(n):
        out[i] *= 1.0 / rho[i]


@njit(parallel=True, cache=True)
def _scalar_gradient_threaded(pstart, pj, pf, pd, phi, m, out, nchunks):
    n, dim = out.shape
    buf = np.empty((nchunks, n, dim))
    for c in prange(nchunks):
        i0, i1 = n * c // nchunks, n * (c + 1) // nchunks
        if c == 0:
            _scalar_gradient_rows(pstart, pj, pf, pd, phi, m, out, i0, i1)
        else:
            buf[c, :, :] = 0.0
            _scalar_gradient_rows(pstart, pj, pf, pd, phi, m, buf[c], i0, i1)
    return buf


@njit(cache=True)
def _scalar_gradient_rows(pstart, pj, pf, pd, phi, m, out, i0, i1):
    """The pair terms of :func:`scalar_gradient` of rows ``[i0, i1)``, added into ``out``."""
    dim = out.shape[1]
    for i in range(i0, i1):
        mi = m[i]
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            c = pf[k] * (phi[i] - phi[j])
            for a in range(dim):
                t = c * pd[k, a]
                out[i, a] -= m[j] * t
                out[j, a] -= mi * t


@njit(parallel=True, cache=True)
def add_chunk_parts(abuf, acc, dbuf, de):
    """``acc[i] += abuf[1, i] + abuf[2, i] + ...`` and ``de[i] += dbuf[1, i] + ...`` in chunk
    order (``dbuf`` of width 0: no scalar), threads over equal row ranges: the fixed-order
    sum of the threaded pair passes, whose chunk 0 adds into ``acc``, ``de`` themselves
    (so a given thread count reproduces bit for bit)."""
    nchunks, n, dim = abuf.shape
    scalar = dbuf.shape[1] > 0
    for c in prange(nchunks):
        for i in range(n * c // nchunks, n * (c + 1) // nchunks):
            for b in range(1, nchunks):
                for a in range(dim):
                    acc[i, a] += abuf[b, i, a]
                if scalar:
                    de[i] += dbuf[b, i]


@njit(cache=True)
def add_to_rows(a, g):
    """``a[i, :] += g`` for every row of ``a`` (n, dim): the numpy expression's sums, without its
    broadcast over rows of two or three numbers (0.8 ms at n = 10^5 against 0.1)."""
    n, dim = a.shape
    for i in range(uint64(n)):
        for b in range(uint64(dim)):
            a[i, b] += g[b]


@njit(cache=True)
def stress_over_rho2(P, rho, gv, eta, eta_bulk, viscous, kind, h, S, nchunks=1):
    r"""Overwrite ``S`` (n, dim, dim) with :math:`\sigma_i/\rho_i^2` (stress of the module docstring).

    With ``viscous`` False, ``gv``, ``eta`` and ``eta_bulk`` are not read and
    :math:`\sigma = -P I`.  A stress law's history (:mod:`sph.material`) adds to it:
    with ``kind`` ``STRESS_DEVIATORIC``, :math:`\sigma_{ab}` gains ``h[i, a dim + b]``;
    with ``STRESS_NONE`` ``h`` is not read.  ``nchunks > 1``: threads over equal row ranges
    (one parallel region; the same numbers).
    """
    n = S.shape[0]
    if nchunks <= 1:
        _stress_rows(P, rho, gv, eta, eta_bulk, viscous, kind, h, S, 0, n)
    else:
        _stress_threaded(P, rho, gv, eta, eta_bulk, viscous, kind, h, S, nchunks)


@njit(parallel=True, cache=True)
def _stress_threaded(P, rho, gv, eta, eta_bulk, viscous, kind, h, S, nchunks):
    n = S.shape[0]
    for c in prange(nchunks):
        _stress_rows(P, rho, gv, eta, eta_bulk, viscous, kind, h, S, n * c // nchunks, n * (c + 1) // nchunks)


@njit(cache=True)
def _stress_rows(P, rho, gv, eta, eta_bulk, viscous, kind, h, S, i0, i1):
    """Rows ``[i0, i1)`` of :func:`stress_over_rho2`."""
    dim = S.shape[1]
    history = kind == STRESS_DEVIATORIC
    for i in range(i0, i1):
        inv2 = 1.0 / (rho[i] * rho[i])
        div = 0.0
        if viscous:
            for a in range(dim):
                div += gv[i, a, a]
        iso = -P[i]
        if viscous:
            iso += (eta_bulk[i] - 2.0 * eta[i] / dim) * div
        for a in range(dim):
            for b in range(dim):
                sab = 0.0
                if viscous:
                    sab = eta[i] * (gv[i, a, b] + gv[i, b, a])
                if history:
                    sab += h[i, a * dim + b]
                if a == b:
                    sab += iso
                S[i, a, b] = sab * inv2


@njit(cache=True)
def compression_work(pstart, pj, pf, pd, v, m, c, de):
    r"""Add :math:`-c_i\rho_i\langle\nabla\cdot v\rangle_i = c_i\sum_j m_j\,\mathbf v_{ij}\cdot\nabla_i w_{ij}`
    to ``de`` (n,).

    With :math:`c = P_b/\rho^2` this is the work :math:`-(P_b/\rho)\nabla\cdot v` of a
    background pressure that the motion does not see (:class:`sph.SPHParams`), written
    as a pair sum so that it splits over pairs like every other rate.
    """
    n, dim = v.shape
    for i in range(n):
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            t = 0.0
            for a in range(dim):
                t += pd[k, a] * (v[i, a] - v[j, a])
            t *= pf[k]
            de[i] += c[i] * m[j] * t
            de[j] += c[j] * m[i] * t


@njit(cache=True)
def transport_velocity(pstart, pj, pf, pd, m, rho, c, moving, out):
    r"""Overwrite ``out`` (n, dim) with the shift :math:`\delta\mathbf v = \tilde{\mathbf v} - \mathbf v`
    of the transport velocity (Adami, Hu and Adams 2013, eq. 13):

    .. math::
        \delta\mathbf v_i = -\frac{c}{m_i}\sum_j (V_i^2 + V_j^2)\,\nabla_i w_{ij},\qquad
        V = m/\rho,\quad c = \tau p_s,

    the push that a background pressure :math:`p_s` acting for a time :math:`\tau` gives
    a particle.  Continuum limit: :math:`\sum_j V_j^2\nabla_i w_{ij} \to \nabla V` and
    :math:`V_i^2\sum_j\nabla_i w_{ij} \to -\nabla V`, so the shift vanishes for any smooth
    density (a stratified layer included) and is left only by the particles' disorder, which
    it relaxes.  Pair sum antisymmetric: :math:`\sum_i m_i\delta\mathbf v_i = 0` (before
    the boundary particles, ``moving`` False, are set to zero).
    """
    n, dim = out.shape
    out[:, :] = 0.0
    for i in range(n):
        vi = m[i] / rho[i]
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            vj = m[j] / rho[j]
            t = c * (vi * vi + vj * vj) * pf[k]
            for a in range(dim):
                out[i, a] -= t * pd[k, a]
                out[j, a] += t * pd[k, a]
    for i in range(n):
        if moving[i]:
            out[i] *= 1.0 / m[i]
        else:
            out[i] = 0.0


@njit(cache=True)
def transport_stress(v, dv, rho, A):
    r"""Overwrite ``A`` (n, dim, dim) with :math:`A_i/\rho_i^2 = \mathbf v_i\otimes\delta\mathbf v_i/\rho_i`.

    The momentum flux that the particles, moving with :math:`\mathbf v + \delta\mathbf v`,
    carry beyond the fluid's, :math:`A = \rho\,\mathbf v\otimes(\tilde{\mathbf v} - \mathbf v)`
    (Adami, Hu and Adams 2013, eq. 9; :math:`(\nabla\cdot A)_a = \partial_b A_{ab}`), enters the
    acceleration of :func:`momentum_energy` as a stress (pair by pair opposite: momentum exact;
    the energy that call returns is not used).
    """
    n, dim = v.shape
    for i in range(n):
        c = 1.0 / rho[i]
        for a in range(dim):
            for b in range(dim):
                A[i, a, b] = c * v[i, a] * dv[i, b]


@njit(cache=True)
def pair_subset(label, a, b, pstart, pj, pf, pd):
    """Sub-list, in the compact layout of :func:`summation_density`, of the pairs joining a
    particle labelled ``a`` to one labelled ``b`` (``label`` (n,) integers: particle
    groups, or the side of a plane a particle is on).  Running the pair kernels on it
    gives the rates that those pairs alone contribute."""
    n = pstart.shape[0] - 1
    s2 = np.empty(n + 1, np.int64)
    cap = pstart[n]
    j2 = np.empty(cap, np.int64)
    f2 = np.empty(cap)
    d2 = np.empty((cap, pd.shape[1]))
    c = 0
    for i in range(n):
        s2[i] = c
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            if (label[i] == a and label[j] == b) or (label[i] == b and label[j] == a):
                j2[c] = j
                f2[c] = pf[k]
                d2[c] = pd[k]
                c += 1
    s2[n] = c
    return s2, j2[:c], f2[:c], d2[:c]


@njit(cache=True)
def momentum_energy(pstart, pj, pf, pd, v, m, rho, S, isotropic, kT, kappa, conduct, eps2, acc, de,
                    nchunks=1):
    r"""Overwrite ``acc`` (n, dim) and ``de`` (n,) with the pair sums of the module docstring.

    ``S`` is :math:`\sigma/\rho^2` (n, dim, dim); with ``isotropic`` only its
    ``[i, 0, 0]`` entries are read (inviscid :math:`\sigma = -P I`).  The
    conduction sum is skipped when ``conduct`` is False (``kT``, ``kappa`` unread).
    ``nchunks > 1``: threads over equal row ranges, each adding into its own buffers
    (the first chunk into ``acc``, ``de``), summed in chunk order.
    """
    if nchunks == 1:
        acc[:, :] = 0.0
        de[:] = 0.0
        _momentum_energy_rows(pstart, pj, pf, pd, v, m, rho, S, isotropic, kT, kappa, conduct, eps2,
                              acc, de, 0, v.shape[0])
        return
    n, dim = v.shape
    abuf, dbuf = np.empty((nchunks, n, dim)), np.empty((nchunks, n))
    _momentum_energy_threaded(pstart, pj, pf, pd, v, m, rho, S, isotropic, kT, kappa, conduct, eps2,
                              acc, de, nchunks, abuf, dbuf, False, np.zeros((nchunks, 0), np.int64), pj, pf, pd)
    add_chunk_parts(abuf, acc, dbuf, de)


@njit(cache=True)
def momentum_energy_work(pstart, pj, pf, pd, v, m, rho, S, isotropic, kT, kappa, conduct, eps2, acc, de,
                         nchunks, work):
    """:func:`momentum_energy` with the per-thread buffers ``work`` of :func:`pair_buffers`."""
    if nchunks == 1:
        momentum_energy(pstart, pj, pf, pd, v, m, rho, S, isotropic, kT, kappa, conduct, eps2, acc, de)
        return
    _momentum_energy_threaded(pstart, pj, pf, pd, v, m, rho, S, isotropic, kT, kappa, conduct, eps2,
                              acc, de, nchunks, work[6], work[7], False, work[8], work[2], work[3], work[4])
    add_chunk_parts(work[6][:nchunks], acc, work[7][:nchunks], de)


@njit(cache=True)
def momentum_energy_split(pstart, pj, pf, pd, v, m, rho, S, isotropic, kT, kappa, conduct, eps2, acc, de,
                          nchunks, work, combine=True):
    """:func:`momentum_energy_work` on the split list of :func:`summation_density_split` (``move``
    False, the same ``work`` and ``nchunks > 1``): chunk ``c`` reads its rows' pairs where that
    pass left them, so the sums are those of :func:`momentum_energy_work` bit for bit.  With
    ``combine`` False the chunks' parts stay in ``work[6]``, ``work[7]`` (``acc``, ``de`` hold chunk
    0's), for :func:`sph.state.scatter_rates_parts` to add in the same order."""
    _momentum_energy_threaded(pstart, pj, pf, pd, v, m, rho, S, isotropic, kT, kappa, conduct, eps2,
                              acc, de, nchunks, work[6], work[7], True, work[8], work[2], work[3], work[4])
    if combine:
        add_chunk_parts(work[6][:nchunks], acc, work[7][:nchunks], de)


@njit(parallel=True, cache=True)
def _momentum_energy_threaded(pstart, pj, pf, pd, v, m, rho, S, isotropic, kT, kappa, conduct, eps2,
                              acc, de, nchunks, abuf, dbuf, split, sp, sj, sf, sd):
    """The threaded pass: chunk 0 into ``acc``, ``de``, chunk ``c`` into ``abuf[c]``, ``dbuf[c]``
    (then added in chunk order by :func:`add_chunk_parts`); with ``split`` chunks ``c >= 1`` read
    their rows' pairs where :func:`summation_density_split` left them (``sp[c]``, ``sj``, ``sf``,
    ``sd``), else from the compact list."""
    n = v.shape[0]
    for c in prange(nchunks):
        i0, i1 = n * c // nchunks, n * (c + 1) // nchunks
        if c == 0:
            acc[:, :] = 0.0
            de[:] = 0.0
            _momentum_energy_rows(pstart, pj, pf, pd, v, m, rho, S, isotropic, kT, kappa, conduct,
                                  eps2, acc, de, i0, i1)
        else:
            abuf[c, :, :] = 0.0
            dbuf[c, :] = 0.0
            if split:
                _momentum_energy_rows(sp[c], sj, sf, sd, v, m, rho, S, isotropic, kT, kappa, conduct,
                                      eps2, abuf[c], dbuf[c], i0, i1)
            else:
                _momentum_energy_rows(pstart, pj, pf, pd, v, m, rho, S, isotropic, kT, kappa, conduct,
                                      eps2, abuf[c], dbuf[c], i0, i1)


@njit(cache=True)
def _momentum_energy_rows(pstart, pj, pf, pd, v, m, rho, S, isotropic, kT, kappa, conduct, eps2,
                          acc, de, i0, i1):
    """Add the pair terms of rows ``[i0, i1)`` of :func:`momentum_energy` to ``acc``, ``de``."""
    three = v.shape[1] == 3
    one = uint64(1)
    for i in range(uint64(i0), uint64(i1)):  # unsigned indices: no negative-index code
        vi0, vi1 = v[i, 0], v[i, 1]
        vi2 = v[i, 2] if three else 0.0
        mi = m[i]
        s00, s01, s10, s11 = S[i, 0, 0], S[i, 0, 1], S[i, 1, 0], S[i, 1, 1]
        s02 = s12 = s20 = s21 = s22 = 0.0
        if three:
            s02, s12, s20, s21, s22 = S[i, 0, 2], S[i, 1, 2], S[i, 2, 0], S[i, 2, 1], S[i, 2, 2]
        ai0 = ai1 = ai2 = 0.0
        dei = 0.0
        for k in range(uint64(pstart[i]), uint64(pstart[i + one])):
            j = uint64(pj[k])
            f = pf[k]
            mj = m[j]
            g0, g1 = f * pd[k, 0], f * pd[k, 1]
            g2 = f * pd[k, 2] if three else 0.0
            if isotropic:
                sj = S[j, 0, 0]
                p0, p1, p2 = s00 * g0, s00 * g1, s00 * g2
                q0, q1, q2 = sj * g0, sj * g1, sj * g2
            else:
                p0 = s00 * g0 + s01 * g1 + s02 * g2
                p1 = s10 * g0 + s11 * g1 + s12 * g2
                p2 = s20 * g0 + s21 * g1 + s22 * g2
                q0 = S[j, 0, 0] * g0 + S[j, 0, 1] * g1
                q1 = S[j, 1, 0] * g0 + S[j, 1, 1] * g1
                q2 = 0.0
                if three:
                    q0 += S[j, 0, 2] * g2
                    q1 += S[j, 1, 2] * g2
                    q2 = S[j, 2, 0] * g0 + S[j, 2, 1] * g1 + S[j, 2, 2] * g2
            f0, f1, f2 = p0 + q0, p1 + q1, p2 + q2
            ai0 += mj * f0
            ai1 += mj * f1
            acc[j, 0] -= mi * f0
            acc[j, 1] -= mi * f1
            u0, u1 = vi0 - v[j, 0], vi1 - v[j, 1]
            u2 = 0.0
            if three:
                ai2 += mj * f2
                acc[j, 2] -= mi * f2
                u2 = vi2 - v[j, 2]
            dei -= mj * (u0 * p0 + u1 * p1 + u2 * p2)
            de[j] -= mi * (u0 * q0 + u1 * q1 + u2 * q2)
            if conduct:
                d0, d1 = pd[k, 0], pd[k, 1]
                d2 = pd[k, 2] if three else 0.0
                h = _heat(kappa[i], kappa[j], kT[i] - kT[j], f, d0 * d0 + d1 * d1 + d2 * d2, eps2,
                          rho[i], rho[j])
                dei += mj * h
                de[j] -= mi * h
        acc[i, 0] += ai0
        acc[i, 1] += ai1
        if three:
            acc[i, 2] += ai2
        de[i] += dei


@njit(cache=True)
def _heat(kappa_i, kappa_j, dT, f, r2, eps2, rho_i, rho_j):
    r"""One pair's conduction term of the module docstring, per unit partner mass:
    :math:`\frac{4\kappa_i\kappa_j}{\kappa_i + \kappa_j}\frac{\Delta T\,f\,r^2}{(r^2 + \epsilon^2)\rho_i\rho_j}`
    with ``f`` :math:`= w'(r)/r` (zero when both conductivities are)."""
    ksum = kappa_i + kappa_j
    if ksum > 0.0:
        return 4.0 * kappa_i * kappa_j / ksum * dT * f * r2 / ((r2 + eps2) * rho_i * rho_j)
    return 0.0


@njit(cache=True)
def conduction(pstart, pj, pf, pd, m, rho, kT, kappa, eps2, de):
    """Add the conduction sum of :func:`momentum_energy` alone to ``de`` (n,) (e.g. over a
    sub-list with scaled ``pf``, :func:`sph.boundaries.wall_factors`)."""
    dim = pd.shape[1]
    for i in range(pstart.shape[0] - 1):
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            r2 = 0.0
            for a in range(dim):
                r2 += pd[k, a] * pd[k, a]
            h = _heat(kappa[i], kappa[j], kT[i] - kT[j], pf[k], r2, eps2, rho[i], rho[j])
            de[i] += m[j] * h
            de[j] -= m[i] * h


@njit(inline="always")
def _principal(S, i):
    """Principal stresses ``l1 >= l2`` of the symmetric part of ``S[i]`` (2 x 2) and the projector on the
    first axis, ``(S - l2 I) / (l1 - l2)`` as ``(p00, p01, p11)`` (``(1, 0, 0)`` when ``l1 == l2``)."""
    a, c = S[i, 0, 0], S[i, 1, 1]
    b = 0.5 * (S[i, 0, 1] + S[i, 1, 0])
    mean, half = 0.5 * (a + c), 0.5 * (a - c)
    rad = np.sqrt(half * half + b * b)
    l1, l2 = mean + rad, mean - rad
    if rad > 0.0:
        return l1, l2, (a - l2) / (2.0 * rad), b / (2.0 * rad), (c - l2) / (2.0 * rad)
    return l1, l2, 1.0, 0.0, 0.0


@njit(cache=True)
def artificial_stress_tensor(epsilon, S, R):
    r"""Overwrite ``R`` (n, 2, 2) with Monaghan's artificial stress :math:`R_i/\rho_i^2` from ``S`` = :math:`\sigma/\rho^2`.

    In the principal frame of :math:`\sigma_i` each tensile principal stress
    :math:`\sigma_a > 0` gives :math:`R_a = -\epsilon\sigma_a` (compressive ones nothing);
    rotated back, :math:`R = -\epsilon\sum_a \max(\sigma_a, 0)\,\mathbf n_a\mathbf n_a^T`
    (Monaghan 2000; Gray, Monaghan and Swift 2001, eq. 4.7).  2D closed form.
    """
    for i in range(S.shape[0]):
        l1, l2, p00, p01, p11 = _principal(S, i)
        t1, t2 = -epsilon * max(l1, 0.0), -epsilon * max(l2, 0.0)
        R[i, 0, 0] = t1 * p00 + t2 * (1.0 - p00)
        R[i, 1, 1] = t1 * p11 + t2 * (1.0 - p11)
        R[i, 0, 1] = R[i, 1, 0] = (t1 - t2) * p01


@njit(cache=True)
def solid_pair_terms(pstart, pj, pf, pd, v, m, rho, code, dr, w_dp, exponent, R, alpha, beta, c, acc, de):
    r"""Add a solid's artificial stress and artificial viscosity pair terms to ``acc`` (n, dim) and ``de`` (n,).

    Artificial stress (Monaghan 2000; Gray, Monaghan and Swift 2001), with ``R`` the
    :math:`R/\rho^2` of :func:`artificial_stress_tensor` (``R`` unread when ``w_dp`` is 0):

    .. math::
        \dot{\mathbf v}_i \mathrel{+}= \sum_j m_j f_{ij}^n (R_i + R_j)\cdot\nabla_i w_{ij},\qquad
        \dot e_i \mathrel{-}= \sum_j m_j f_{ij}^n\,\mathbf v_{ij}\cdot R_i\cdot\nabla_i w_{ij},\qquad
        f_{ij} = w(r_{ij})/w(\Delta p),

    ``w_dp`` the shape :math:`w(\Delta p)/\mathrm{norm}` at the initial spacing.  Monaghan's
    artificial viscosity (Monaghan 1992), for approaching pairs
    (:math:`\mathbf v_{ij}\cdot\mathbf d < 0`),
    :math:`\Pi_{ij} = (-\alpha\bar c\mu_{ij} + \beta\mu_{ij}^2)/\bar\rho`,
    :math:`\mu_{ij} = h\,\mathbf v_{ij}\cdot\mathbf d/(r^2 + 0.01h^2)`, :math:`h = dr/2`:
    :math:`\dot{\mathbf v}_i \mathrel{-}= \sum_j m_j\Pi_{ij}\nabla_i w_{ij}`,
    :math:`\dot e_i \mathrel{+}= \tfrac12\sum_j m_j\Pi_{ij}\,\mathbf v_{ij}\cdot\nabla_i w_{ij}`
    (``c`` unread when ``alpha`` and ``beta`` are 0).  Both conserve momentum and
    :math:`\sum m(v^2/2 + e)` pair by pair.
    """
    n, dim = v.shape
    stress = w_dp > 0.0
    visc = alpha > 0.0 or beta > 0.0
    hs = 0.5 * dr
    inv_dr = 1.0 / dr
    for i in range(n):
        mi = m[i]
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            mj = m[j]
            f = pf[k]
            r2 = 0.0
            ud = 0.0
            for a in range(dim):
                r2 += pd[k, a] * pd[k, a]
                ud += (v[i, a] - v[j, a]) * pd[k, a]
            if stress:
                fn = (shape(code, np.sqrt(r2) * inv_dr) / w_dp) ** exponent
                for a in range(dim):
                    pa = qa = 0.0
                    for b in range(dim):
                        g = f * pd[k, b]
                        pa += R[i, a, b] * g
                        qa += R[j, a, b] * g
                    acc[i, a] += mj * fn * (pa + qa)
                    acc[j, a] -= mi * fn * (pa + qa)
                    u = v[i, a] - v[j, a]
                    de[i] -= mj * fn * u * pa
                    de[j] -= mi * fn * u * qa
            if visc and ud < 0.0:
                mu = hs * ud / (r2 + 0.01 * hs * hs)
                pi = (-alpha * 0.5 * (c[i] + c[j]) * mu + beta * mu * mu) / (0.5 * (rho[i] + rho[j]))
                for a in range(dim):
                    g = f * pd[k, a]
                    acc[i, a] -= mj * pi * g
                    acc[j, a] += mi * pi * g
                w = 0.5 * pi * f * ud
                de[i] += mj * w
                de[j] += mi * w


@njit(cache=True)
def artificial_stress_share(pstart, pj, pf, pd, m, code, dr, w_dp, exponent, epsilon, S, C, out):
    r"""Overwrite ``out`` (n, 2, 2) with :math:`S'`: ``S`` = :math:`\sigma/\rho^2` with the artificial stress's
    share of each tension given back, so that the stress term and Monaghan's term together pass :math:`S`'s traction
    whole where the term alone would pass :math:`1 - \epsilon k` of it (issue 17).

    Particle ``i``'s stress enters the pair sums as :math:`m_j(S_i + f_{ij}^n R_i)\cdot\nabla_i w_{ij}`
    (:func:`momentum_energy`, :func:`solid_pair_terms`); its share of the virial :math:`\sum_{pairs}
    \mathbf F_{ij}\otimes\mathbf d_{ij}` (on a Bravais lattice the traction across any lattice plane, for any
    state of uniform stress) is :math:`m_i(S_iX_i + R_iB_i)` with

    .. math::
        A_i = \sum_j m_j\nabla_i w_{ij}\otimes\mathbf d_{ij},\qquad
        B_i = \sum_j m_j f_{ij}^n\,\nabla_i w_{ij}\otimes\mathbf d_{ij},\qquad X_i = C_iA_i,

    :math:`C_i` Bonet and Lok's correction where the stress term is corrected (``C`` (n, 2, 2); shape
    (0, 2, 2): none, :math:`X = A`).  With :math:`R = -\epsilon\sum_a\max(s_a, 0)\,\mathbf n_a\mathbf n_a^T`
    (:func:`artificial_stress_tensor`), along a principal axis :math:`\mathbf n_a` of :math:`S_i` with
    :math:`s_a > 0` the pair sums pass :math:`s_a(1 - \epsilon k_a)`, the share
    :math:`k_a = \mathbf n_a\cdot B_iX_i^{-1}\cdot\mathbf n_a` (exact where :math:`A`, :math:`B` and
    :math:`S` share their axes: a lattice strained along its rows, in any stress).  So
    :math:`s'_a = s_a/(1 - \epsilon\min(k_a, 1))` for tensile axes, :math:`S'` = :math:`S` otherwise (the
    same axes; its artificial stress :math:`R' = -\epsilon s'_a` then makes the traction
    :math:`s'_a(1 - \epsilon k_a) = s_a`).  The anti-clumping is kept: a close pair's :math:`f^n` still
    makes its pair term repulsive (:math:`\epsilon f_{ij}^n > 1`), scaled by :math:`s'_a/s_a > 0`.
    :math:`k_a \le 1` is a lattice whose neighbours along the axis are no nearer than the initial spacing
    (0.674 on the square lattice at rest, dr = 2 dp, n = 4, falling as it stretches); beyond, the particle
    has a neighbour nearer than the spacing, and the share it is given back stays that of 1 (at most
    :math:`1/(1 - \epsilon)` times its stress), the rest left to the repulsion.  A particle without pairs
    keeps :math:`S`.  Momentum and energy stay conserved pair by pair: the pair sums take :math:`S'` in
    both equations.  2D.
    """
    n = S.shape[0]
    A = np.zeros((n, 3))  # the symmetric sums' xx, xy, yy
    B = np.zeros((n, 3))
    inv_dr = 1.0 / dr
    for i in range(n):
        mi = m[i]
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            d0, d1 = pd[k, 0], pd[k, 1]
            f = pf[k]
            fn = (shape(code, np.sqrt(d0 * d0 + d1 * d1) * inv_dr) / w_dp) ** exponent
            t0, t1, t2 = f * d0 * d0, f * d0 * d1, f * d1 * d1  # the same for the pair seen from j
            mj = m[j]
            A[i, 0] += mj * t0
            A[i, 1] += mj * t1
            A[i, 2] += mj * t2
            A[j, 0] += mi * t0
            A[j, 1] += mi * t1
            A[j, 2] += mi * t2
            B[i, 0] += mj * fn * t0
            B[i, 1] += mj * fn * t1
            B[i, 2] += mj * fn * t2
            B[j, 0] += mi * fn * t0
            B[j, 1] += mi * fn * t1
            B[j, 2] += mi * fn * t2
    corrected = C.shape[0] > 0
    for i in range(n):
        out[i, 0, 0], out[i, 0, 1], out[i, 1, 0], out[i, 1, 1] = S[i, 0, 0], S[i, 0, 1], S[i, 1, 0], S[i, 1, 1]
        l1, l2, p00, p01, p11 = _principal(S, i)
        if not l1 > 0.0:
            continue
        x00, x01, x10, x11 = A[i, 0], A[i, 1], A[i, 1], A[i, 2]
        if corrected:
            x00, x01, x10, x11 = (C[i, 0, 0] * A[i, 0] + C[i, 0, 1] * A[i, 1],
                                  C[i, 0, 0] * A[i, 1] + C[i, 0, 1] * A[i, 2],
                                  C[i, 1, 0] * A[i, 0] + C[i, 1, 1] * A[i, 1],
                                  C[i, 1, 0] * A[i, 1] + C[i, 1, 1] * A[i, 2])
        det = x00 * x11 - x01 * x10
        if det == 0.0:  # no pairs: no traction to give back
            continue
        # K = B X^-1
        y00, y01, y10, y11 = x11 / det, -x01 / det, -x10 / det, x00 / det
        k00 = B[i, 0] * y00 + B[i, 1] * y10
        k01 = B[i, 0] * y01 + B[i, 1] * y11
        k10 = B[i, 1] * y00 + B[i, 2] * y10
        k11 = B[i, 1] * y01 + B[i, 2] * y11
        k1 = p00 * k00 + p01 * (k01 + k10) + p11 * k11  # n1 . K . n1
        k2 = (1.0 - p00) * k00 - p01 * (k01 + k10) + (1.0 - p11) * k11  # n2 . K . n2, projector I - P1
        g1 = l1 * (1.0 / (1.0 - epsilon * min(k1, 1.0)) - 1.0)
        g2 = l2 * (1.0 / (1.0 - epsilon * min(k2, 1.0)) - 1.0) if l2 > 0.0 else 0.0
        out[i, 0, 0] += g1 * p00 + g2 * (1.0 - p00)
        out[i, 1, 1] += g1 * p11 + g2 * (1.0 - p11)
        out[i, 0, 1] += (g1 - g2) * p01
        out[i, 1, 0] += (g1 - g2) * p01
