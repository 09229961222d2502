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
  in 3D it is the usual Newtonian stress with traceless shear part.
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

References
----------
1. J. J. Monaghan, Annu. Rev. Astron. Astrophys. 30, 543 (1992),
   doi:10.1146/annurev.aa.30.090192.002551
2. P. W. Cleary and J. J. Monaghan, J. Comput. Phys. 148, 227 (1999),
   doi:10.1006/jcph.1998.6118
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybrid.core.kernels import weight, weight_derivative


@njit(cache=True)
def summation_density(code, dr, norm, x, m, lengths, start, jlist, image, shifts, rho):
    r"""Overwrite ``rho`` with :math:`m_i w(0) + \sum_j m_j w_{ij}`; return the pairs within ``dr``."""
    n, dim = x.shape
    dr2 = dr * dr
    w0 = weight(code, 0.0, dr, norm)
    for i in range(n):
        rho[i] = m[i] * w0
    npair = 0
    for i in range(n):
        for p in range(start[i], start[i + 1]):
            j = jlist[p]
            s = image[p]
            r2 = 0.0
            for a in range(dim):
                d = x[i, a] - x[j, a] - shifts[s, a] * lengths[a]
                r2 += d * d
            if r2 < dr2:
                w = weight(code, np.sqrt(r2), dr, norm)
                rho[i] += m[j] * w
                rho[j] += m[i] * w
                npair += 1
    return npair


@njit(cache=True)
def pair_gradients(code, dr, norm, x, v, kT, m, rho, lengths, start, jlist, image, shifts,
                   with_kT, gv, gT):
    r"""Overwrite ``gv`` (n, dim, dim) with :math:`\langle\partial v_b/\partial x_a\rangle_i` and,
    if ``with_kT``, ``gT`` (n, dim) with :math:`\langle\nabla kT\rangle_i`.
    """
    n, dim = x.shape
    dr2 = dr * dr
    gv[:, :, :] = 0.0
    if with_kT:
        gT[:, :] = 0.0
    d = np.empty(dim)
    for i in range(n):
        for p in range(start[i], start[i + 1]):
            j = jlist[p]
            s = image[p]
            r2 = 0.0
            for a in range(dim):
                d[a] = x[i, a] - x[j, a] - shifts[s, a] * lengths[a]
                r2 += d[a] * d[a]
            if r2 < dr2 and r2 > 0.0:
                r = np.sqrt(r2)
                fr = weight_derivative(code, r, dr, norm) / r
                for a in range(dim):
                    ga = fr * d[a]
                    for b in range(dim):
                        t = ga * (v[i, b] - v[j, b])
                        gv[i, a, b] -= m[j] * t
                        gv[j, a, b] -= m[i] * t
                    if with_kT:
                        t = ga * (kT[i] - kT[j])
                        gT[i, a] -= m[j] * t
                        gT[j, a] -= m[i] * t
    for i in range(n):
        inv = 1.0 / rho[i]
        for a in range(dim):
            for b in range(dim):
                gv[i, a, b] *= inv
            if with_kT:
                gT[i, a] *= inv


@njit(cache=True)
def stress_over_rho2(P, rho, gv, eta, eta_bulk, viscous, S):
    r"""Overwrite ``S`` (n, dim, dim) with :math:`\sigma_i/\rho_i^2` (stress of the module docstring).

    With ``viscous`` False, ``gv``, ``eta`` and ``eta_bulk`` are not read and
    :math:`\sigma = -P I`.
    """
    n, dim = S.shape[0], S.shape[1]
    for i in range(n):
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
                if a == b:
                    sab += iso
                S[i, a, b] = sab * inv2


@njit(cache=True)
def momentum_energy(code, dr, norm, x, v, m, rho, S, kT, kappa, conduct, eps2, lengths, start,
                    jlist, image, shifts, acc, de):
    r"""Overwrite ``acc`` (n, dim) and ``de`` (n,) with the pair sums of the module docstring.

    ``S`` is :math:`\sigma/\rho^2` (n, dim, dim); the conduction sum is skipped
    when ``conduct`` is False (then ``kT`` and ``kappa`` are not read).
    """
    n, dim = x.shape
    dr2 = dr * dr
    acc[:, :] = 0.0
    de[:] = 0.0
    d = np.empty(dim)
    g = np.empty(dim)
    for i in range(n):
        for p in range(start[i], start[i + 1]):
            j = jlist[p]
            s = image[p]
            r2 = 0.0
            for a in range(dim):
                d[a] = x[i, a] - x[j, a] - shifts[s, a] * lengths[a]
                r2 += d[a] * d[a]
            if r2 < dr2 and r2 > 0.0:
                r = np.sqrt(r2)
                dw = weight_derivative(code, r, dr, norm)
                fr = dw / r
                for a in range(dim):
                    g[a] = fr * d[a]
                ei = 0.0
                ej = 0.0
                for a in range(dim):
                    sia = 0.0
                    sja = 0.0
                    for b in range(dim):
                        sia += S[i, a, b] * g[b]
                        sja += S[j, a, b] * g[b]
                    fa = sia + sja
                    acc[i, a] += m[j] * fa
                    acc[j, a] -= m[i] * fa
                    vab = v[i, a] - v[j, a]
                    ei += vab * sia
                    ej += vab * sja
                de[i] -= m[j] * ei
                de[j] -= m[i] * ej
                if conduct:
                    ksum = kappa[i] + kappa[j]
                    if ksum > 0.0:
                        q = (4.0 * kappa[i] * kappa[j] / ksum * (kT[i] - kT[j]) * dw * r
                             / ((r2 + eps2) * rho[i] * rho[j]))
                        de[i] += m[j] * q
                        de[j] -= m[i] * q
