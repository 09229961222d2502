r"""One-step pair form of the Navier-Stokes viscous force (alternative to the two-step stress).

The paper's viscous force is two-step: :math:`\langle\nabla v\rangle` first, then
the divergence of :math:`\sigma/\rho^2` (:mod:`sph.equations`).  Like the two-step
conduction form, its effective Laplacian ignores a velocity field that alternates
from one particle row to the next, so that an impulsively started Couette flow
keeps a row-to-row zigzag of 10-30 % of the wall speed that never decays.  The
one-step pair form below is the viscous analogue of Monaghan's conduction term
(Morris, Fox & Zhu 1997; Espanol & Revenga 2003 for the bulk part):

.. math::
    \dot{\mathbf v}_i = \sum_j \frac{m_j}{\rho_i\rho_j}\,\frac{w'(r)\,r}{r^2+\epsilon^2}
        \Big[a_{ij}\,\mathbf v_{ij} + b_{ij}\,(\mathbf e\cdot\mathbf v_{ij})\,\mathbf e\Big],
    \qquad \mathbf e = \mathbf d/r,

    a_{ij} = 2\bar\eta - \bar\zeta,\quad b_{ij} = (d + 2)\bar\zeta,\quad
    \bar\zeta = \bar\eta_b + \bar\eta\,(1 - 2/d),

with pair means :math:`\bar\eta = (\eta_i + \eta_j)/2` (the same for
:math:`\eta_b`).  A Taylor expansion of the sum (second moments of
:math:`w'(r)/r`, :math:`\int r\,w'\,dV = -d`) gives
:math:`[\eta\nabla^2\mathbf v + \bar\zeta\nabla(\nabla\cdot\mathbf v)]/\rho`, the
Newtonian force for the stress of :mod:`sph.equations` with constant
coefficients, in 2D and 3D.  In 2D with :math:`\eta_b = 0` it is Morris, Fox &
Zhu's :math:`(\mu_i + \mu_j)` form.  The heating that pairs with it,

.. math::
    \dot e_i = -\tfrac12\sum_j \frac{m_j}{\rho_i\rho_j}\,\frac{w'(r)\,r}{r^2+\epsilon^2}
        \Big[a_{ij}\,v_{ij}^2 + b_{ij}\,(\mathbf e\cdot\mathbf v_{ij})^2\Big] \ge 0
        \quad(a_{ij}, b_{ij} \ge 0),

makes :math:`\sum_i m_i (v_i^2/2 + e_i)` constant pair by pair, and the forces are
antisymmetric, so momentum and energy are conserved to round-off.  The operator
is the conduction operator with :math:`\chi \to \nu`, and its RK4 stability limit
is the conductive one for the diffusivity :math:`(\eta + \bar\zeta)/\rho`
(measured: 2.0-3.1 times :math:`C_\chi dr^2 (\eta + \bar\zeta)^{-1}\rho` for the
three weight functions at ``dr`` = 2 and 3 spacings, with and without bulk viscosity).
Since :math:`a_{ij} = \bar\eta(1 + 2/d) - \bar\eta_b`, the heating is non-negative only
for :math:`\eta_b \le (1 + 2/d)\,\eta`; :class:`sph.SPHParams` refuses other laws
(:func:`check_pair_transport`).

References
----------
1. J. P. Morris, P. J. Fox and Y. Zhu, J. Comput. Phys. 136, 214 (1997),
   doi:10.1006/jcph.1997.5776
2. P. Espanol and M. Revenga, Phys. Rev. E 67, 026705 (2003),
   doi:10.1103/PhysRevE.67.026705
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from .equations import add_chunk_parts

#: The viscous-force forms :class:`sph.SPHParams` accepts.
FORMS = ("stress", "pair")

#: Pairs of attribute names (shear, bulk) under which the transport laws hold their viscosities.
_VISCOSITY_ATTRS = (("eta", "eta_bulk"), ("nu", "nu_bulk"))


def check_pair_transport(transport, dim: int) -> None:
    r"""Refuse a transport law whose pair-form heating can be negative.

    :math:`b_{ij} \ge 0` always, but :math:`a_{ij} = \bar\eta(1 + 2/d) - \bar\eta_b` is
    negative when :math:`\eta_b > (1 + 2/d)\,\eta`, and then a pair moving apart
    sideways cools both particles.  The check reads the law's constants (``eta``,
    ``eta_bulk`` of :class:`sph.transport.Transport` and of a tabulated law, whose
    interpolation keeps the bound between its nodes; ``nu``, ``nu_bulk`` of
    :class:`sph.transport.KinematicTransport`).  Raises a one-line ``ValueError``.
    """
    limit = 1.0 + 2.0 / dim
    for shear, bulk in _VISCOSITY_ATTRS:
        if hasattr(transport, shear) and hasattr(transport, bulk):
            s = np.asarray(getattr(transport, shear), dtype=np.float64)
            b = np.asarray(getattr(transport, bulk), dtype=np.float64)
            excess = b - limit * s
            if np.any(excess > 1e-12 * np.maximum(np.abs(b), 1.0)):
                k = int(np.argmax(excess))
                raise ValueError(f"transport.{bulk}: must be <= (1 + 2/d) {shear} = {limit * s.flat[k]:.4g} "
                                 f"(d = {dim}) for the pair viscosity, whose heating is negative beyond; "
                                 f"got {b.flat[k]:.4g} (use viscosity='stress' or a smaller {bulk})")
            return


def pair_diffusivity(eta: np.ndarray, eta_bulk: np.ndarray, rho: np.ndarray, dim: int) -> np.ndarray:
    r"""The diffusivity that sets the pair form's stability limit, :math:`(\eta + \zeta)/\rho`."""
    return (eta * (2.0 - 2.0 / dim) + eta_bulk) / rho


@njit(cache=True)
def pair_viscosity(pstart, pj, pf, pd, v, m, rho, eta, eta_bulk, eps2, acc, de, nchunks=1):
    r"""Add the pair viscous force to ``acc`` (n, dim) and its heating to ``de`` (n,).

    Reads the compact pair list of :func:`sph.equations.summation_density`
    (``pf`` is :math:`w'(r)/r`, ``pd`` the separation :math:`\mathbf d`).  ``nchunks > 1``:
    threads over equal row ranges, the first adding into ``acc``, ``de``, the others into
    their own buffers, added in chunk order (:func:`sph.equations.add_chunk_parts`).
    """
    if nchunks == 1:
        _pair_viscosity_rows(pstart, pj, pf, pd, v, m, rho, eta, eta_bulk, eps2, acc, de, 0, v.shape[0])
        return
    abuf, dbuf = _pair_viscosity_threaded(pstart, pj, pf, pd, v, m, rho, eta, eta_bulk, eps2, acc, de,
                                          nchunks)
    add_chunk_parts(abuf, acc, dbuf, de)


@njit(parallel=True, cache=True)
def _pair_viscosity_threaded(pstart, pj, pf, pd, v, m, rho, eta, eta_bulk, eps2, acc, de, nchunks):
    n, dim = v.shape
    abuf = np.empty((nchunks, n, dim))
    dbuf = np.empty((nchunks, n))
    for c in prange(nchunks):
        i0, i1 = n * c // nchunks, n * (c + 1) // nchunks
        if c == 0:
            _pair_viscosity_rows(pstart, pj, pf, pd, v, m, rho, eta, eta_bulk, eps2, acc, de, i0, i1)
        else:
            abuf[c, :, :] = 0.0
            dbuf[c, :] = 0.0
            _pair_viscosity_rows(pstart, pj, pf, pd, v, m, rho, eta, eta_bulk, eps2, abuf[c], dbuf[c],
                                 i0, i1)
    return abuf, dbuf


@njit(cache=True)
def _pair_viscosity_rows(pstart, pj, pf, pd, v, m, rho, eta, eta_bulk, eps2, acc, de, i0, i1):
    """The pair terms of :func:`pair_viscosity` of rows ``[i0, i1)``, added into ``acc``, ``de``."""
    dim = v.shape[1]
    shear = 1.0 - 2.0 / dim
    for i in range(i0, i1):
        mi = m[i]
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            r2 = 0.0
            dv = 0.0
            u2 = 0.0
            for a in range(dim):
                u = v[i, a] - v[j, a]
                r2 += pd[k, a] * pd[k, a]
                dv += pd[k, a] * u
                u2 += u * u
            et = 0.5 * (eta[i] + eta[j])
            zeta = 0.5 * (eta_bulk[i] + eta_bulk[j]) + shear * et
            ca = 2.0 * et - zeta
            cb = (dim + 2.0) * zeta / r2
            f = pf[k] * r2 / ((r2 + eps2) * rho[i] * rho[j])
            for a in range(dim):
                g = f * (ca * (v[i, a] - v[j, a]) + cb * dv * pd[k, a])
                acc[i, a] += m[j] * g
                acc[j, a] -= mi * g
            h = -0.5 * f * (ca * u2 + cb * dv * dv)
            de[i] += m[j] * h
            de[j] += mi * h
