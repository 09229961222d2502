r"""Corrected kernel gradients (Bonet and Lok 1999): exact for linear fields, rigid rotations strain-free.

The pair-sum gradient :math:`\langle\nabla\mathbf v\rangle_i = -\rho_i^{-1}\sum_j m_j
\nabla_i w_{ij}\otimes\mathbf v_{ij}` (:func:`sph.equations.summation_density`) applied to
a linear field :math:`\mathbf v = A\mathbf x` gives :math:`M_i A^T` instead of
:math:`A^T`, with the moment matrix

.. math::
    M_i = -\rho_i^{-1}\sum_j m_j\,\nabla_i w_{ij}\otimes\mathbf d_{ij}
        = -\rho_i^{-1}\sum_j m_j\,\frac{w'(r)}{r}\,\mathbf d_{ij}\otimes\mathbf d_{ij},

which is :math:`I` inside a regular lattice but not near a free surface, a clamp or a
disordered patch.  There a rigid rotation (:math:`A` antisymmetric) gets a symmetric part
:math:`(M A^T + A M)/2 \ne 0`: a strain rate that the elastic law turns into stress.  A
bending plate is mostly rotation (rotation over strain ~ 1/(kH)), so that spurious surface
stress stiffens a long plate (:mod:`hybrid.flows.elastic`: +4 % at L/H = 30, 4 particles
across), and the plain pair sums do not conserve angular momentum.

The correction :math:`\tilde\nabla_i w_{ij} = B_i\nabla_i w_{ij}`, :math:`B_i = M_i^{-1}`,
makes the gradient exact for linear fields, :math:`\langle\nabla\mathbf v\rangle_i
\leftarrow B_i\langle\nabla\mathbf v\rangle_i`.  The equation of motion that keeps
:math:`\sum m(v^2/2 + e)` exact with the energy rate
:math:`\sigma_i:\tilde L_i/\rho_i` is the usual pair sum with :math:`\sigma_i/\rho_i^2`
replaced by :math:`(\sigma_i/\rho_i^2)B_i` (:func:`right_multiply`),

.. math::
    \dot{\mathbf v}_i = \sum_j m_j\Big[\frac{\sigma_i}{\rho_i^2}B_i
        + \frac{\sigma_j}{\rho_j^2}B_j\Big]\nabla_i w_{ij},

antisymmetric pair by pair (momentum to round-off), and its torque is
:math:`-\sum_i m_i\rho_i\,\epsilon : (\sigma_i B_i M_i/\rho_i^2) =
-\sum_i m_i\,\epsilon : \sigma_i/\rho_i = 0` for symmetric :math:`\sigma_i`: angular momentum
is conserved to round-off as well (Bonet and Lok 1999, section 4), which the plain form
(:math:`\sigma_i M_i` not symmetric) does not do.

A particle whose neighbours do not span the space (none, or all on one line) has a
singular :math:`M_i`; it keeps :math:`B_i = I` (its gradient is then the plain one), the
one case where the correction is not applied.

The price: at a free surface the corrected gradient of a field with curvature is the one at
the centre of the particle's one-sided neighbourhood, not at the particle (first-order
consistency), so the outer rows of a bending plate see their strain 20 % low at 4 particles
across (the plate rings 20 % low), an error falling as :math:`(s/H)^2`.

References
----------
J. Bonet and T.-S. L. Lok, Comput. Methods Appl. Mech. Eng. 180, 97 (1999),
doi:10.1016/S0045-7825(99)00051-1
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: det(M) / (tr(M)/d)^d below which M counts as singular (B = I; module docstring).
SINGULAR = 1e-8


@njit(cache=True)
def gradient_correction(pstart, pj, pf, pd, m, rho, B, gv):
    r"""Overwrite ``B`` (n, dim, dim) with :math:`M_i^{-1}` (module docstring) and ``gv`` with :math:`B_i` ``gv``.

    ``pstart, pj, pf, pd`` the compact pair list of :func:`sph.equations.summation_density`
    (:math:`w'(r)/r` in ``pf``), ``rho`` the density that normalised ``gv``; ``gv[i, a, b]``
    is :math:`\partial v_b/\partial x_a`, so the correction acts on its first index.
    """
    n, dim = B.shape[0], B.shape[1]
    M = np.zeros((n, dim, dim))
    for i in range(n):
        mi = m[i]
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            f = pf[k]
            for a in range(dim):
                for c in range(dim):
                    t = f * pd[k, a] * pd[k, c]
                    M[i, a, c] -= m[j] * t
                    M[j, a, c] -= mi * t
    g = np.empty((dim, dim))
    for i in range(n):
        _invert(M[i], 1.0 / rho[i], B[i])
        for a in range(dim):
            for b in range(dim):
                t = 0.0
                for c in range(dim):
                    t += B[i, a, c] * gv[i, c, b]
                g[a, b] = t
        gv[i] = g


@njit(cache=True, inline="always")
def _invert(M, scale, out):
    """``out`` = (scale M)^-1 for a 2 x 2 or 3 x 3 ``M`` (closed form), or I where it is singular."""
    dim = M.shape[0]
    if dim == 2:
        a, b, c, d = M[0, 0] * scale, M[0, 1] * scale, M[1, 0] * scale, M[1, 1] * scale
        det, tr = a * d - b * c, a + d
        if tr > 0.0 and det > SINGULAR * (0.5 * tr) ** 2:
            out[0, 0], out[0, 1], out[1, 0], out[1, 1] = d / det, -b / det, -c / det, a / det
            return
    else:
        A = M * scale
        c00 = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
        c01 = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
        c02 = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
        det = A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02
        tr = A[0, 0] + A[1, 1] + A[2, 2]
        if tr > 0.0 and det > SINGULAR * (tr / 3.0) ** 3:
            out[0, 0], out[1, 0], out[2, 0] = c00 / det, c01 / det, c02 / det
            out[0, 1] = (A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]) / det
            out[1, 1] = (A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]) / det
            out[2, 1] = (A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]) / det
            out[0, 2] = (A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1]) / det
            out[1, 2] = (A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2]) / det
            out[2, 2] = (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]) / det
            return
    out[:, :] = 0.0
    for a in range(dim):
        out[a, a] = 1.0


@njit(cache=True)
def right_multiply(S, B, out):
    """Overwrite ``out`` (n, dim, dim) with :math:`S_i B_i` (the corrected :math:`\\sigma/\\rho^2` of the pair sums)."""
    n, dim = S.shape[0], S.shape[1]
    for i in range(n):
        for a in range(dim):
            for b in range(dim):
                t = 0.0
                for c in range(dim):
                    t += S[i, a, c] * B[i, c, b]
                out[i, a, b] = t
