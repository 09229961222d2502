r"""Linear-elastic reference for the crack strip's grip stress: a plane (2D) finite-element solver.

The strip of ``hybrid demo crack`` / ``hybrid demo coupled-crack`` as a continuum: a rectangle
:math:`[0, W] \times [0, H]` of a 2D material with the stiffness (Voigt, engineering shear strain)

.. math::  \sigma_{xx} = C_{11}\epsilon_{xx} + C_{12}\epsilon_{yy},\quad
           \sigma_{yy} = C_{12}\epsilon_{xx} + C_{11}\epsilon_{yy},\quad \sigma_{xy} = C_{66}\gamma_{xy},

held by rigid grips along y = 0 and y = H (:math:`u = (0, \mp\epsilon H/2)`, as the atoms' grip rows),
its ends x = 0, W free (or periodic), and the seed crack a traction-free cut of length ``a0`` from x = 0 on
the mid-plane y = H/2 (a double node line).  Bilinear quadrilaterals (2x2 Gauss) on a uniform grid,
``scipy.sparse``; the grip stress is the top grip's reaction per unit length of ``per_length`` (default W),
and :func:`modulus` is it over the strain :math:`\epsilon = \Delta H / H`.

Exact limits the tests check: periodic in x the strip is in uniaxial strain and passes :math:`C_{11}`
(to round-off, any mesh); a tall free column (H >> W) tends to the 2D Young's modulus
:math:`E = C_{11} - C_{12}^2/C_{11}` (isotropic or with these axes), the grips' constraint confined to a
few widths at either end.  Issue 17 uses it as the reference for the free strip's modulus at kT = 0.
"""

from __future__ import annotations

import numpy as np


def _element_stiffness(hx: float, hy: float, C: np.ndarray) -> np.ndarray:
    """8x8 stiffness of a hx by hy bilinear element (dofs u0x, u0y, ..., nodes counter-clockwise from
    the lower left), 2x2 Gauss points."""
    g = 1.0 / np.sqrt(3.0)
    xi_n = np.array([-1.0, 1.0, 1.0, -1.0])
    eta_n = np.array([-1.0, -1.0, 1.0, 1.0])
    K = np.zeros((8, 8))
    for xi in (-g, g):
        for eta in (-g, g):
            dNdx = 0.25 * xi_n * (1 + eta * eta_n) * 2.0 / hx
            dNdy = 0.25 * eta_n * (1 + xi * xi_n) * 2.0 / hy
            B = np.zeros((3, 8))
            B[0, 0::2] = dNdx
            B[1, 1::2] = dNdy
            B[2, 0::2] = dNdy
            B[2, 1::2] = dNdx
            K += B.T @ C @ B * (0.25 * hx * hy)
    return K


def grip_stress(C11: float, C12: float, C66: float, width: float, height: float, crack: float = 0.0,
                h: float = 0.5, strain: float = 1e-3, periodic: bool = False, per_length: float | None = None,
                fields: bool = False):
    """Top grip's reaction per ``per_length`` (default ``width``) at grip strain ``strain`` (the grips
    ``height`` apart, moved by -+ strain height/2, u_x = 0 on them), element size about ``h``; ``crack``:
    the cut's length from x = 0 on the mid-plane (rounded to the grid; the grid's rows even so that the
    mid-plane is a node line).  ``fields``: also return the node positions and displacements (the cut's
    upper nodes duplicated at the end)."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import spsolve

    nx = max(1, int(round(width / h)))
    ny = 2 * max(1, int(round(height / h / 2)))
    hx, hy = width / nx, height / ny
    C = np.array([[C11, C12, 0.0], [C12, C11, 0.0], [0.0, 0.0, C66]])
    Ke = _element_stiffness(hx, hy, C)
    ncol = nx if periodic else nx + 1
    node = (np.arange(ny + 1)[:, None] * ncol + np.arange(nx + 1)[None, :] % ncol)  # (ny+1, nx+1) ids
    n = (ny + 1) * ncol
    jm = ny // 2
    cut = int(round(crack / hx))
    if cut > 0:  # the cut's nodes, x = 0 .. (cut - 1) hx, doubled: the upper elements take the copies
        if periodic:
            raise ValueError("crack: the periodic strip has no free end to start it from")
        upper = node.copy()
        upper[jm, :cut] = n + np.arange(cut)
        n += cut
    else:
        upper = node
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    i, j = i.ravel(), j.ravel()
    ids = np.where((j >= jm)[:, None], np.stack([upper[j, i], upper[j, i + 1], upper[j + 1, i + 1],
                                                 upper[j + 1, i]], 1),
                   np.stack([node[j, i], node[j, i + 1], node[j + 1, i + 1], node[j + 1, i]], 1))
    dof = np.stack([2 * ids, 2 * ids + 1], 2).reshape(-1, 8)
    rows = np.repeat(dof, 8, axis=1).ravel()
    cols = np.tile(dof, (1, 8)).ravel()
    K = sp.coo_matrix((np.tile(Ke.ravel(), len(dof)), (rows, cols)), shape=(2 * n, 2 * n)).tocsr()
    u = np.zeros(2 * n)
    bottom, top = np.unique(node[0]), np.unique(node[ny])
    fixed = np.concatenate([2 * bottom, 2 * bottom + 1, 2 * top, 2 * top + 1])
    u[2 * top + 1] = 0.5 * strain * height
    u[2 * bottom + 1] = -0.5 * strain * height
    free = np.setdiff1d(np.arange(2 * n), fixed)
    u[free] = spsolve(K[free][:, free].tocsc(), -K[free][:, fixed] @ u[fixed])
    f = K @ u
    force = float(f[2 * top + 1].sum())
    out = force / (width if per_length is None else per_length)
    if not fields:
        return out
    X = np.zeros((n, 2))
    xs, ys = np.arange(nx + 1) * hx, np.arange(ny + 1) * hy
    X[node.ravel(), 0] = np.broadcast_to(xs, (ny + 1, nx + 1)).ravel()
    X[node.ravel(), 1] = np.broadcast_to(ys[:, None], (ny + 1, nx + 1)).ravel()
    if cut > 0:
        X[upper[jm, :cut]] = X[node[jm, :cut]]
    return out, X, u.reshape(-1, 2)


def modulus(C11: float, C12: float, C66: float, width: float, height: float, crack: float = 0.0,
            h: float = 0.5, periodic: bool = False, per_length: float | None = None) -> float:
    """:func:`grip_stress` over its strain (linear: any strain)."""
    return grip_stress(C11, C12, C66, width, height, crack, h, 1.0, periodic, per_length)
