r"""Bridging-domain algebra: blending weights, the coarse scale of the atoms, slaved SPH particles.

The handshake of :mod:`coupling.solid_band` joins atoms and an SPH elastic solid in an overlap
(Xiao and Belytschko [1]).  This module holds its linear algebra, on fixed (reference)
positions, so every operator here is a constant matrix built once.

**Energy weights.**  Across an overlap of width :math:`L_o` the SPH particles carry the
share :math:`\alpha` of their energy and the atoms :math:`1 - \alpha`, with the smooth step

.. math::
    \alpha(\xi) = 10\xi^3 - 15\xi^4 + 6\xi^5,\qquad \xi = (y - y_0)/(y_1 - y_0) \in [0, 1],

(:func:`blend`) from the atoms' side :math:`y_0` to the SPH side :math:`y_1`; its first and
second derivatives vanish at both ends, so the ghost forces the weights cause
(:math:`\sigma\nabla\alpha`, equal and opposite in the two descriptions) start and end
smoothly, with little for the SPH's weight function to smear onto particles outside the
coupling (what is left is corrected to third order by the stress weights of
:func:`coupling.solid_band.smear_difference`).  The atoms' weights enter
:func:`md.forces.weighted_pair_forces` and their masses, :math:`\mu_i = (1 - \alpha_i) m_i`;
the SPH's enter :class:`sph.system.SPHSystem` (``weight=``) and their masses.  The overlap is
counted once: :math:`\alpha + (1 - \alpha) = 1` everywhere.

**Coarse scale.**  The SPH's reference lattice (spacing ``s``) carries bilinear hat functions
:math:`N_K(\mathbf X)` (:func:`hat_basis`; partition of unity, linear fields exact).  The coarse
part of the atoms' velocities is their mass-weighted least-squares fit,

.. math::
    \mathbf V = \phi\,\mathbf v,\qquad \phi = G^{-1} N^T M_a,\qquad G = N^T M_a N,

(:meth:`Bridge.coarse`) with :math:`M_a = \mathrm{diag}(\mu_i)`, and the fine part is
:math:`\mathbf v' = (I - N\phi)\mathbf v`.  :math:`P = N\phi` is an :math:`M_a`-orthogonal
projector: :math:`N^T M_a \mathbf v' = 0`.

**Constraints: slaved SPH particles.**  Every SPH particle :math:`K` of the overlap (and of
the weightless *ghost* rows just inside the atoms, which complete the SPH's neighbourhoods)
moves with the coarse velocity of the atoms around it, :math:`\mathbf V_K = (\phi\mathbf v)_K`:
kernel-weighted averages, never single atoms, are tied, so the fine (thermal, short-wave)
motion stays free.  These are the bridging domain's Lagrange-multiplier constraints solved
by elimination: the atoms carry the slaved particles' weighted masses
:math:`D = \mathrm{diag}(\alpha_K m_K)` and the SPH forces on them,

.. math::
    M_{eff}\,\dot{\mathbf v} = \mathbf f + \phi^T\mathbf F_C,\qquad
    M_{eff} = M_a + \phi^T D\phi,\qquad
    M_{eff}^{-1}\mathbf g = M_a^{-1}\mathbf g - N(G + D)^{-1}D\,G^{-1}N^T\mathbf g

(Woodbury, with :math:`M_a^{-1}\phi^T = N G^{-1}`; :meth:`Bridge.accelerate`).  The SPH forces
reach the atoms only through :math:`\phi^T\mathbf F_C = M_a N G^{-1}\mathbf F_C`, which changes
their velocities only in the coarse space: no fine-scale motion is excited by the coupling.
The constraint forces do no work (the multipliers are eliminated exactly), so the energy
the atoms and the SPH exchange balances pair by pair in time.

**Damping of what the SPH does not carry.**  Waves shorter than the SPH can carry reach the
overlap as fine-scale motion, and, between about 2 and 6 SPH spacings, as coarse motion at a
frequency above the SPH's largest.  The carried velocity is the coarse fit low-passed along the
rows, :math:`\tilde{\mathbf v} = P_F\mathbf v = NF\phi\mathbf v` (:func:`row_filter`, taps
:func:`lowpass_taps`: 0.990 at 8 spacings, 0.48 at 4, below 0.14 at 3 and 2; uniform and linear
fields pass exactly), and a Rayleigh dissipation :math:`R = \tfrac12\mathbf v'^T\Gamma\mathbf v'`
of the rest, :math:`\mathbf v' = (I - P_F)\mathbf v`, :math:`\Gamma = \mathrm{diag}(\gamma_i\mu_i)`,
gives the force

.. math::
    \mathbf f_d = -(I - P_F)^T\Gamma(I - P_F)\mathbf v,\qquad \mathbf v\cdot\mathbf f_d = -2R \le 0,

(:func:`damp`, kicks through :math:`M_{eff}^{-1}`): dissipative, momentum-free, zero on rigid and
uniformly strained motion; the energy it takes out is booked as absorbed.  Without the low-pass
(:math:`F = I`) it acts on the fine part only, :math:`N^T\mathbf f_d = 0`, and a wave of 4
spacings reflected 90% of its energy (README).  At a temperature kT the matching noise
(covariance :math:`2kT\,h\,(I - P_F)^T\Gamma(I - P_F)` per step ``h``) makes it a bath of what it
damps.  That bath's rate on an atom of weighted mass :math:`\mu_i` is :math:`\gamma_i`, too slow for the
weakly weighted atoms, whose heavier neighbours' bonds heat them: :func:`bath` adds each atom's exact
Ornstein-Uhlenbeck step on its fine motion :math:`(I - P)\mathbf v` (:math:`F = I`), kicked within the
fine space by the Euclidean projector

.. math::
    Q = I - M_a N S^{-1} N^T M_a,\qquad S = N^T M_a^2 N,

which leaves the coarse velocities (:math:`N^T M_a Q = 0`) and, up to :math:`O(\mu_i)`, the light atoms'
own updates alone (the :math:`M_a`-orthogonal :math:`I - P` hands a light atom the noise of the fit at
its hat's node, in the kT patch 1.6 kT on the outermost row).

References
----------
1. S. P. Xiao and T. Belytschko, Comput. Methods Appl. Mech. Eng. 193, 1645 (2004),
   doi:10.1016/j.cma.2003.12.053
2. G. J. Wagner and W. K. Liu, J. Comput. Phys. 190, 249 (2003), doi:10.1016/S0021-9991(03)00273-0
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from numba import njit


def blend(y, y0: float, y1: float, derivative: int = 0) -> np.ndarray:
    r"""SPH energy weight :math:`\alpha = 10\xi^3 - 15\xi^4 + 6\xi^5`, :math:`\xi = (y - y_0)/(y_1 - y_0)`
    clipped to [0, 1], or its first or second derivative in y (``derivative`` 1, 2)."""
    L = y1 - y0
    xi = np.clip((np.asarray(y, dtype=np.float64) - y0) / L, 0.0, 1.0)
    if derivative == 0:
        return xi * xi * xi * (10.0 - 15.0 * xi + 6.0 * xi * xi)
    if derivative == 1:
        return 30.0 * xi * xi * (1.0 - xi) ** 2 / L
    return 60.0 * xi * (1.0 - xi) * (1.0 - 2.0 * xi) / (L * L)


def hat_basis(X: np.ndarray, nodes: np.ndarray, spacing: float, lx: float, periodic: bool = True) -> sp.csr_matrix:
    r"""Bilinear hats :math:`N_K(\mathbf X)` of the square lattice ``nodes`` (spacing ``s``), periodic in x
    or (``periodic=False``) with free ends.

    ``X`` (n, 2) reference positions of atoms; ``nodes`` (k, 2) sites of a square lattice,
    whole rows (not necessarily adjacent ones), each with every column of the width ``lx``
    (``lx / s`` columns).  Returns a CSR matrix (n, k):
    :math:`N_K = h(\Delta x/s)\,h(\Delta y/s)`, :math:`h(t) = \max(1 - |t|, 0)`, the x distance
    taken to the nearest image.  With free ends the columns sit at the centres of cells of width
    ``s`` and the material reaches s/2 beyond the outer ones: there the hats are truncated, the x
    factor of an outer column is 1 out to the end (still a partition of unity; linear fields
    along x are exact up to s/2 from the ends).  Only atoms between two present rows get hats
    (a partition of unity, :math:`\sum_K N_K = 1`); the rows of the others are empty.  So the fit
    reproduces constants, :math:`\phi\mathbf 1 = \mathbf 1`, and forces handed over through
    :math:`\phi^T` keep their sum (momentum).
    """
    X = np.asarray(X, dtype=np.float64)
    nodes = np.asarray(nodes, dtype=np.float64)
    ncol = int(round(lx / spacing))
    if ncol < 1 or not np.isclose(ncol * spacing, lx):
        raise ValueError(f"lx: must be a whole number of spacings {spacing}, got {lx}")
    y0, x0 = nodes[:, 1].min(), nodes[:, 0].min()
    row = np.rint((nodes[:, 1] - y0) / spacing).astype(np.int64)
    col = np.rint((nodes[:, 0] - x0) / spacing).astype(np.int64)
    if periodic:
        col %= ncol
        dx = (nodes[:, 0] - x0 - col * spacing + 0.5 * lx) % lx - 0.5 * lx
    else:
        dx = np.where(col < ncol, nodes[:, 0] - x0 - col * spacing, np.inf)
    if not (np.allclose(y0 + row * spacing, nodes[:, 1]) and np.allclose(dx, 0.0)):
        raise ValueError("nodes: must be sites of a square lattice of the given spacing")
    nrow = int(row.max()) + 1
    index = np.full((nrow, ncol), -1, np.int64)
    index[row, col] = np.arange(nodes.shape[0])
    present = (index >= 0).any(axis=1)
    if ((index >= 0).sum(axis=1) % ncol)[present].any():
        raise ValueError("nodes: every present row must have all its columns")
    ty = (X[:, 1] - y0) / spacing
    tx = (X[:, 0] - x0) / spacing
    if not periodic:  # truncated hats: the outer columns' x factor is 1 out to the ends
        tx = np.clip(tx, 0.0, ncol - 1.0)
    r0 = np.floor(ty).astype(np.int64)
    c0 = np.floor(tx).astype(np.int64)
    fy, fx = ty - r0, tx - c0
    rows, cols, vals = [], [], []
    for dr, wy in ((0, 1.0 - fy), (1, fy)):
        r = r0 + dr
        inside = (r >= 0) & (r < nrow)
        for dc, wx in ((0, 1.0 - fx), (1, fx)):
            c = c0 + dc
            if periodic:
                c = c % ncol
            else:
                inside = inside & (c < ncol)
            k = np.where(inside, index[np.clip(r, 0, nrow - 1), np.clip(c, 0, ncol - 1)], -1)
            ok = (k >= 0) & (wx * wy > 0)
            rows.append(np.flatnonzero(ok))
            cols.append(k[ok])
            vals.append((wx * wy)[ok])
    N = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(X.shape[0], nodes.shape[0]))
    N.sum_duplicates()  # one column of period: the two x neighbours are the same node
    partial = np.abs(np.asarray(N.sum(axis=1)).ravel() - 1.0) > 1e-12
    return sp.csr_matrix(sp.diags((~partial).astype(np.float64)) @ N)


@njit(cache=True)
def _banded_solve(U, b):
    r"""Solve :math:`U^TU\mathbf x = \mathbf b` in place on ``b`` (k, 2); ``U`` the upper Cholesky factor in
    LAPACK banded storage (bw + 1, k), :math:`U_{ij}` at ``U[bw + i - j, j]``.

    The handshake is 2D (:func:`hat_basis`): the two columns are carried together, two independent
    sums in each loop (each column's in the same order as alone), which cut the solve's time by a
    third (``benchmarks/solid_band_substeps.py``); so are those of :func:`_csr_mul`."""
    bw = U.shape[0] - 1
    k = b.shape[0]
    if b.shape[1] != 2:
        raise ValueError("b: the bridging operators are 2D, (k, 2)")
    for j in range(k):  # U^T y = b
        t0, t1 = b[j, 0], b[j, 1]
        for i in range(max(0, j - bw), j):
            u = U[bw + i - j, j]
            t0 -= u * b[i, 0]
            t1 -= u * b[i, 1]
        b[j, 0] = t0 / U[bw, j]
        b[j, 1] = t1 / U[bw, j]
    for i in range(k - 1, -1, -1):  # U x = y
        t0, t1 = b[i, 0], b[i, 1]
        for j in range(i + 1, min(k, i + bw + 1)):
            u = U[bw + i - j, j]
            t0 -= u * b[j, 0]
            t1 -= u * b[j, 1]
        b[i, 0] = t0 / U[bw, i]
        b[i, 1] = t1 / U[bw, i]


@njit(cache=True)
def _csr_mul(indptr, indices, data, u, out):
    """``out = A u`` for CSR ``A`` and ``u`` (m, 2) (2D, the two columns together: :func:`_banded_solve`)."""
    if u.shape[1] != 2 or out.shape[1] != 2:
        raise ValueError("u: the bridging operators are 2D, (m, 2)")
    for r in range(out.shape[0]):
        t0 = 0.0
        t1 = 0.0
        for q in range(indptr[r], indptr[r + 1]):
            w = data[q]
            c = indices[q]
            t0 += w * u[c, 0]
            t1 += w * u[c, 1]
        out[r, 0] = t0
        out[r, 1] = t1


@njit(cache=True)
def coarse_velocity(ops, v, out):
    r"""``out`` (k, dim) = :math:`\phi\mathbf v = G^{-1}N^T M_a\mathbf v` (module docstring)."""
    Np, Ni, Nd, Tp, Ti, Td, UG, UGD, mu, d, gamma, coupled, Fp, Fi, Fd, FTp, FTi, FTd, US = ops
    w = np.empty_like(v)
    for i in range(v.shape[0]):
        for a in range(v.shape[1]):
            w[i, a] = mu[i] * v[i, a]
    _csr_mul(Tp, Ti, Td, w, out)
    _banded_solve(UG, out)


@njit(cache=True)
def transfer(ops, F, out):
    r"""``out`` (n, dim) = :math:`\phi^T\mathbf F = M_a N G^{-1}\mathbf F` of forces ``F`` (k, dim) on the slaved
    particles (``F`` is overwritten by :math:`G^{-1}\mathbf F`); the sums as :func:`_csr_mul`'s (and scipy's
    ``N @ z``)."""
    Np, Ni, Nd, Tp, Ti, Td, UG, UGD, mu, d, gamma, coupled, Fp, Fi, Fd, FTp, FTi, FTd, US = ops
    _banded_solve(UG, F)
    _csr_mul(Np, Ni, Nd, F, out)
    for i in range(out.shape[0]):
        for a in range(out.shape[1]):
            out[i, a] = mu[i] * out[i, a]


@njit(cache=True)
def accelerate(ops, g, out):
    r"""``out`` = :math:`M_{eff}^{-1}\mathbf g = M_a^{-1}\mathbf g - N(G + D)^{-1}D G^{-1}N^T\mathbf g`."""
    Np, Ni, Nd, Tp, Ti, Td, UG, UGD, mu, d, gamma, coupled, Fp, Fi, Fd, FTp, FTi, FTd, US = ops
    n, dim = g.shape
    k = d.shape[0]
    z = np.empty((k, dim))
    _csr_mul(Tp, Ti, Td, g, z)
    _banded_solve(UG, z)
    for K in range(k):
        for a in range(dim):
            z[K, a] *= d[K]
    _banded_solve(UGD, z)
    # the product N z and the difference in one pass over the atoms (the sums as _csr_mul's); a unit mass
    # (the atoms of weight 1) divides exactly, so it is skipped
    for i in range(n):
        t0 = 0.0
        t1 = 0.0
        for q in range(Np[i], Np[i + 1]):
            w = Nd[q]
            c = Ni[q]
            t0 += w * z[c, 0]
            t1 += w * z[c, 1]
        m = mu[i]
        if m == 1.0:
            out[i, 0] = g[i, 0] - t0
            out[i, 1] = g[i, 1] - t1
        else:
            out[i, 0] = g[i, 0] / m - t0
            out[i, 1] = g[i, 1] / m - t1


@njit(cache=True)
def _kinetic(ops, v, z):
    r""":math:`\tfrac12\mathbf v^T M_{eff}\mathbf v`: the atoms' weighted kinetic energy and the slaved particles';
    the coarse velocity :math:`\phi\mathbf v` it takes is left in ``z`` (k, dim)."""
    Np, Ni, Nd, Tp, Ti, Td, UG, UGD, mu, d, gamma, coupled, Fp, Fi, Fd, FTp, FTi, FTd, US = ops
    n, dim = v.shape
    coarse_velocity(ops, v, z)
    k = 0.0
    for i in range(n):
        for a in range(dim):
            k += 0.5 * mu[i] * v[i, a] * v[i, a]
    for K in range(d.shape[0]):
        for a in range(dim):
            k += 0.5 * d[K] * z[K, a] * z[K, a]
    return k


@njit(cache=True)
def damp(ops, v, h, temps, eta):
    r"""Damping of the part of the motion the SPH does not carry, over ``h``, in place on ``v``;
    returns the kinetic energy (atoms and slaved particles) it took out.

    With the carried velocity :math:`\tilde{\mathbf v} = P_F\mathbf v = NF\phi\mathbf v` (the coarse fit,
    low-passed along the rows by :math:`F`, interpolated back to the atoms) the force is
    :math:`\mathbf f_d = -(I - P_F)^T\Gamma(I - P_F)\mathbf v` and the kick
    :math:`\Delta\mathbf v = M_{eff}^{-1}[h\mathbf f_d + (I - P_F)^T\sqrt{2T h\Gamma}\,\boldsymbol\eta]`
    (:func:`accelerate`) with per-atom bath temperatures ``temps`` (n,) :math:`T_i` (length 0: no
    noise) and ``eta`` (n, dim) standard normals (read only with temperatures).  An atom of energy
    weight :math:`c_i` takes :math:`T_i = c_i kT`: its weighted kinetic energy :math:`\tfrac12 c_i m v^2`
    then averages :math:`c_i kT/2` per component, the unweighted one :math:`kT/2` (the crystal's
    temperature; a uniform :math:`T_i = kT` would heat the weakly weighted atoms as :math:`1/c_i`).
    """
    z = np.empty((ops[9].shape[0], v.shape[1]))
    k0 = _kinetic(ops, v, z)  # and the coarse velocity in z
    _damp_kick(ops, v, h, temps, eta, z)
    return k0 - _kinetic(ops, v, z)


@njit(cache=True)
def _damp_kick(ops, v, h, temps, eta, z):
    r""":func:`damp`'s kick on ``v``, ``z`` (k, dim) holding the coarse velocity :math:`\phi\mathbf v` on entry
    (a work array after)."""
    Np, Ni, Nd, Tp, Ti, Td, UG, UGD, mu, d, gamma, coupled, Fp, Fi, Fd, FTp, FTi, FTd, US = ops
    n, dim = v.shape
    k = d.shape[0]
    zf = np.empty((k, dim))
    _csr_mul(Fp, Fi, Fd, z, zf)
    u = np.empty_like(v)
    _csr_mul(Np, Ni, Nd, zf, u)
    for i in range(n):
        for a in range(dim):
            u[i, a] = -h * gamma[i] * mu[i] * (v[i, a] - u[i, a]) if coupled[i] else 0.0
    if temps.shape[0] > 0:
        for i in range(n):
            amp = np.sqrt(2.0 * temps[i] * h * gamma[i] * mu[i]) if coupled[i] else 0.0
            for a in range(dim):
                u[i, a] += amp * eta[i, a]
    # (I - P_F)^T u = u - M_a N G^-1 F^T N^T u
    _csr_mul(Tp, Ti, Td, u, z)
    _csr_mul(FTp, FTi, FTd, z, zf)
    _banded_solve(UG, zf)
    w = np.empty_like(v)
    _csr_mul(Np, Ni, Nd, zf, w)
    for i in range(n):
        for a in range(dim):
            u[i, a] -= mu[i] * w[i, a]
    accelerate(ops, u, w)
    for i in range(n):
        for a in range(dim):
            v[i, a] += w[i, a]


@njit(cache=True)
def bath(ops, v, h, rates, var, eta):
    r"""The fine-scale bath (module docstring) over ``h``, in place on ``v``; returns the kinetic energy (atoms
    and slaved particles) it took out (heat, net of its noise).

    Each atom's exact Ornstein-Uhlenbeck step of friction rate :math:`r_i` (``rates``) on its fine velocity
    :math:`\mathbf v'_i = [(I - P)\mathbf v]_i` (zero where no hat reaches), with the velocity variance
    ``var`` :math:`= kT/m` whatever the weight, projected into the fine space:

    .. math::
        \Delta\mathbf v = Q\mathbf w,\qquad
        w_i = (e^{-r_i h} - 1)\,v'_i + \sqrt{\mathrm{var}\,(1 - e^{-2r_i h})}\;\eta_i

    (``eta`` (n, dim) standard normals).  :math:`N^T M_a\Delta\mathbf v = 0`: the slaved velocities
    :math:`\phi\mathbf v` do not change, and the kick needs no effective mass
    (:math:`M_{eff}\Delta\mathbf v = M_a\Delta\mathbf v`).  At a uniform rate the fine part goes exactly to
    :math:`e^{-rh}\mathbf v'` (:math:`Q\mathbf v' = \mathbf v'`) at any :math:`r h`, where an explicit friction
    step diverges beyond :math:`r h = 2`, and the noise is stationary at covariance :math:`\mathrm{var}\,Q`:
    equipartition over the fine space (:math:`\mathrm{tr}\,Q` = coupled atoms less slaved particles, per
    component), atom i holding :math:`\mathrm{var}\,Q_{ii}`, all of it less :math:`O(\mu_i)` for a light atom.
    """
    decay, amp = bath_factors(rates, ops[11], h, var)
    z = np.empty((ops[9].shape[0], v.shape[1]))
    k0 = _kinetic(ops, v, z)  # and the coarse velocity phi v in z
    _bath_kick(ops, v, decay, amp, eta, z)
    return k0 - _kinetic(ops, v, z)


@njit(cache=True)
def bath_factors(rates, coupled, h, var):
    r"""Each atom's decay :math:`e^{-r_i h}` and noise amplitude :math:`\sqrt{\mathrm{var}\,(1 - e^{-2r_i h})}` of
    :func:`bath` (:math:`r_i` = ``rates`` where ``coupled``, else 0), ``(decay, amp)`` (n,) each: fixed for a
    fixed step, so a caller that repeats ``h`` computes them once (:func:`damp_bath`)."""
    n = rates.shape[0]
    decay = np.empty(n)
    amp = np.empty(n)
    for i in range(n):
        r = rates[i] if coupled[i] else 0.0
        e = math.exp(-r * h)
        decay[i] = e
        amp[i] = math.sqrt(var * (1.0 - e * e))
    return decay, amp


@njit(cache=True)
def _bath_kick(ops, v, decay, amp, eta, z):
    r""":func:`bath`'s kick on ``v`` (:func:`bath_factors`' ``decay``, ``amp``), ``z`` (k, dim) holding the coarse
    velocity :math:`\phi\mathbf v` on entry (a work array after)."""
    Np, Ni, Nd, Tp, Ti, Td, UG, UGD, mu, d, gamma, coupled, Fp, Fi, Fd, FTp, FTi, FTd, US = ops
    n, dim = v.shape
    w = np.empty_like(v)
    _csr_mul(Np, Ni, Nd, z, w)
    for i in range(n):
        for a in range(dim):
            w[i, a] = (decay[i] - 1.0) * (v[i, a] - w[i, a]) + amp[i] * eta[i, a]
    u = np.empty_like(v)
    for i in range(n):
        for a in range(dim):
            u[i, a] = mu[i] * w[i, a]
    _csr_mul(Tp, Ti, Td, u, z)
    _banded_solve(US, z)
    _csr_mul(Np, Ni, Nd, z, u)
    for i in range(n):
        for a in range(dim):
            v[i, a] += w[i, a] - mu[i] * u[i, a]


@njit(cache=True)
def damp_bath(ops, v, h, temps, eta_d, decay, amp, eta_b):
    r""":func:`damp` (temperatures ``temps``, normals ``eta_d``) then :func:`bath` (:func:`bath_factors`' ``decay``,
    ``amp`` for the same ``h``; normals ``eta_b``) in one call, the same arithmetic as the two calls: the
    kinetic energy between them (and its coarse velocity) is computed once, for both.  Returns the two takes,
    ``(damp's, bath's)``."""
    z = np.empty((ops[9].shape[0], v.shape[1]))
    k0 = _kinetic(ops, v, z)
    _damp_kick(ops, v, h, temps, eta_d, z)
    k1 = _kinetic(ops, v, z)
    _bath_kick(ops, v, decay, amp, eta_b, z)
    return k0 - k1, k1 - _kinetic(ops, v, z)


def lowpass_taps(k: int, pass_rows: float = 8.0, stop_rows: float = 4.0, weight: float = 1000.0) -> np.ndarray:
    r"""Taps :math:`h_0..h_k` of a symmetric low-pass filter over :math:`\pm k` rows,
    :math:`H(\theta) = h_0 + 2\sum_j h_j\cos j\theta`, with :math:`H(0) = 1` (it keeps uniform and,
    being symmetric, linear fields): least squares of :math:`H` in the stop band (wavelengths up to
    ``stop_rows``) plus ``weight`` times that of :math:`H - 1` in the pass band (``pass_rows`` and
    longer).  ``k = 0``: no filter.  For k = 4: H = 0.990 at 8 rows, 0.48 at 4, |H| < 0.14 below 3.
    """
    if k == 0:
        return np.ones(1)
    j = np.arange(1, k + 1)
    ths = np.linspace(2 * np.pi / stop_rows, np.pi, 400)
    thp = np.linspace(0.0, 2 * np.pi / pass_rows, 200)
    CS = np.hstack([np.ones((ths.size, 1)), 2 * np.cos(np.outer(ths, j))])
    CP = np.hstack([np.ones((thp.size, 1)), 2 * np.cos(np.outer(thp, j))])
    A = np.r_[1.0, 2.0 * np.ones(k)][None, :]
    Q = 2.0 * (CS.T @ CS + weight * CP.T @ CP)
    M = np.block([[Q, A.T], [A, np.zeros((1, 1))]])
    return np.linalg.solve(M, np.r_[2.0 * weight * CP.T @ np.ones(thp.size), 1.0])[:k + 1]


def row_filter(nodes: np.ndarray, spacing: float, k: int) -> sp.csr_matrix:
    """:func:`lowpass_taps` along y applied to node values: each node's column, within its run of
    adjacent present rows, half-width ``min(k, rows to the run's ends)`` (symmetric, so uniform and
    linear fields pass unchanged); shape (n_nodes, n_nodes), rows sum to 1."""
    nodes = np.asarray(nodes, dtype=np.float64)
    key = np.round(nodes[:, 0] / spacing, 6)
    rows, cols, vals = [], [], []
    for xc in np.unique(key):
        idx = np.flatnonzero(key == xc)
        idx = idx[np.argsort(nodes[idx, 1])]
        r = np.rint((nodes[idx, 1] - nodes[idx, 1].min()) / spacing).astype(np.int64)
        breaks = np.flatnonzero(np.diff(r) != 1) + 1
        for run in np.split(np.arange(idx.size), breaks):
            m = run.size
            for q in range(m):
                keff = min(k, q, m - 1 - q)
                taps = lowpass_taps(keff)
                for off in range(-keff, keff + 1):
                    rows.append(idx[run[q]])
                    cols.append(idx[run[q + off]])
                    vals.append(taps[abs(off)])
    n = nodes.shape[0]
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, n))


def _banded_cholesky(A: sp.spmatrix) -> np.ndarray:
    """Upper Cholesky factor of the banded SPD matrix ``A`` in LAPACK storage (:func:`scipy.linalg.cholesky_banded`)."""
    from scipy.linalg import cholesky_banded

    A = sp.csr_matrix(A)
    r, c = A.nonzero()
    bw = int(np.max(np.abs(r - c))) if r.size else 0
    k = A.shape[0]
    ab = np.zeros((bw + 1, k))
    upper = c >= r
    ab[bw + r[upper] - c[upper], c[upper]] = np.asarray(A[r[upper], c[upper]]).ravel()
    return cholesky_banded(ab, lower=False)


class Bridge:
    """The operators of the module docstring for coupled atoms and slaved SPH particles.

    Parameters
    ----------
    N : sparse (n_atoms, n_slaved)
        Hat functions of the slaved SPH particles at the atoms' reference positions
        (:func:`hat_basis`); rows of atoms outside the coupling are empty.  The slaved particles
        are numbered row by row, so :math:`G` is banded.
    mu : ndarray (n_atoms,)
        Weighted atom masses :math:`(1 - \\alpha_i) m_i`, all > 0.
    d : ndarray (n_slaved,)
        Weighted masses :math:`\\alpha_K m_K` of the slaved SPH particles (0 for ghosts).
    gamma : ndarray (n_atoms,)
        Fine-scale damping rates :math:`\\gamma_i` [1/time] (0 outside the overlap).

    ``ops`` is the tuple of arrays the compiled operators (:func:`coarse_velocity`,
    :func:`accelerate`, :func:`damp`, :func:`bath`) take; the methods are their Python faces.
    """

    def __init__(self, N: sp.csr_matrix, mu: np.ndarray, d: np.ndarray, gamma: np.ndarray, F=None):
        N = sp.csr_matrix(N)
        mu = np.asarray(mu, dtype=np.float64)
        d = np.asarray(d, dtype=np.float64)
        gamma = np.asarray(gamma, dtype=np.float64)
        n, k = N.shape
        if mu.shape != (n,) or not np.all(mu > 0):
            raise ValueError(f"mu: must be {n} weighted masses > 0")
        if d.shape != (k,) or not np.all(d >= 0):
            raise ValueError(f"d: must be {k} weighted masses >= 0")
        if gamma.shape != (n,) or not np.all(gamma >= 0):
            raise ValueError(f"gamma: must be {n} damping rates >= 0")
        NT = N.T.tocsr()
        G = NT @ sp.diags(mu) @ N
        if np.any(G.diagonal() <= 0):
            raise ValueError("N: every slaved particle needs atoms inside its hat function")
        coupled = np.asarray(abs(N).sum(axis=1)).ravel() > 0
        F = sp.identity(k, format="csr") if F is None else sp.csr_matrix(F)
        if F.shape != (k, k) or np.abs(np.asarray(F.sum(axis=1)).ravel() - 1.0).max() > 1e-12:
            raise ValueError(f"F: must be a ({k}, {k}) filter whose rows sum to 1")
        FT = F.T.tocsr()
        self.N, self.mu, self.d, self.gamma, self.F = N, mu, d, gamma, F
        self.ops = (N.indptr.astype(np.int64), N.indices.astype(np.int64), N.data, NT.indptr.astype(np.int64),
                    NT.indices.astype(np.int64), NT.data, _banded_cholesky(G), _banded_cholesky(G + sp.diags(d)),
                    mu, d, gamma, coupled, F.indptr.astype(np.int64), F.indices.astype(np.int64), F.data,
                    FT.indptr.astype(np.int64), FT.indices.astype(np.int64), FT.data,
                    _banded_cholesky(NT @ sp.diags(mu * mu) @ N))

    @property
    def n_slaved(self) -> int:
        return int(self.d.shape[0])

    def coarse(self, v: np.ndarray) -> np.ndarray:
        r"""Slaved velocities :math:`\phi\mathbf v`, shape (n_slaved, dim)."""
        out = np.empty((self.n_slaved, v.shape[1]))
        coarse_velocity(self.ops, np.ascontiguousarray(v, dtype=np.float64), out)
        return out

    def fine(self, v: np.ndarray) -> np.ndarray:
        r"""The part the damping acts on, :math:`(I - P_F)\mathbf v` (zero where no hat reaches)."""
        return np.where(self.ops[11][:, None], v - self.N @ (self.F @ self.coarse(v)), 0.0)

    def transfer(self, F: np.ndarray) -> np.ndarray:
        """Generalized force on the atoms of forces ``F`` (n_slaved, dim) on the slaved
        particles: :math:`\\phi^T\\mathbf F = M_a N G^{-1}\\mathbf F`."""
        out = np.empty((self.mu.shape[0], np.shape(F)[1]))
        transfer(self.ops, np.array(F, dtype=np.float64), out)
        return out

    def accelerate(self, g: np.ndarray) -> np.ndarray:
        r""":math:`M_{eff}^{-1}\mathbf g` (Woodbury form of the module docstring), shape (n_atoms, dim)."""
        out = np.empty_like(g)
        accelerate(self.ops, np.ascontiguousarray(g, dtype=np.float64), out)
        return out

    def damp(self, v: np.ndarray, h: float, temps=None, rng: np.random.Generator | None = None) -> float:
        """:func:`damp` on ``v`` in place (noise at per-atom temperatures ``temps`` from ``rng``); the
        kinetic energy taken out."""
        if temps is None:
            return float(damp(self.ops, v, h, np.zeros(0), np.zeros((1, v.shape[1]))))
        return float(damp(self.ops, v, h, np.asarray(temps, dtype=np.float64), rng.standard_normal(v.shape)))

    def bath(self, v: np.ndarray, h: float, rates, var: float, rng: np.random.Generator | None = None) -> float:
        """:func:`bath` on ``v`` in place (friction ``rates``, velocity variance ``var``, the noise from ``rng``;
        none: the friction alone); the kinetic energy taken out."""
        eta = np.zeros(v.shape) if rng is None else rng.standard_normal(v.shape)
        return float(bath(self.ops, v, h, np.asarray(rates, dtype=np.float64), float(var), eta))
