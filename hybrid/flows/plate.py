r"""Continuum references for the first frequency of a plate clamped at one end (2D, reduced units).

A plate of length ``L`` and thickness ``H`` in the plane (no third dimension: the 2D
solid of :mod:`hybrid.flows.elastic`, constants ``C11, C12, C66``, density ``rho``), clamped
(:math:`\mathbf u = 0`) on the face ``x = 0``, free elsewhere.

* :func:`euler_bernoulli`: thin-plate theory, :math:`\omega = \beta_1^2\sqrt{E_2H^2/(12\rho L^4)}`,
  :math:`\beta_1 = 1.8751`, :math:`E_2 = (C_{11}^2 - C_{12}^2)/C_{11}` (uniaxial stress
  in the plane).
* :func:`timoshenko`: with shear deformation and rotary inertia, shear modulus
  :math:`G = C_{66}` and shear coefficient :math:`\kappa` (default Cowper's
  :math:`10(1 + \nu)/(12 + 11\nu)` for a rectangle, with the Poisson ratio
  :math:`\nu = C_{12}/(C_{12} + C_{11})` of the equivalent 3D plane-strain solid, i.e.
  :math:`\lambda = C_{12}`, :math:`\mu = C_{66}`; the 2D ratio :math:`\nu_2 = C_{12}/C_{11}`
  is :math:`\nu/(1 - \nu)`).  The frequency is the root of the clamped-free determinant of
  the Timoshenko equations, integrated exactly (matrix exponential).
* :func:`plane_elastic`: the plane-elasticity eigenproblem itself, by finite elements
  (biquadratic 9-node quadrilaterals on a uniform mesh, consistent mass), converged to
  1e-4 at 4 elements across: no beam assumption, the clamp's local deformation included.

For the Holian-LJ crystal (``C12 = C66 = C11/3``, :math:`\nu = 1/4`) at L/H = 10 the
plane-elastic frequency is 0.9935 of thin-plate theory and Timoshenko's 0.9921: the
formula itself is 0.65 % high there (0.12 % at L/H = 20, 2.7 % at L/H = 5).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.linalg import expm
from scipy.optimize import brentq
from scipy.sparse.linalg import eigsh

#: First root of 1 + cos(kL) cosh(kL) = 0.
BETA1 = 1.875104068711961


def young_2d(C11: float, C12: float) -> float:
    """:math:`E_2 = (C_{11}^2 - C_{12}^2)/C_{11}`, the 2D modulus of uniaxial stress."""
    return (C11 ** 2 - C12 ** 2) / C11


def euler_bernoulli(L: float, H: float, C11: float, C12: float, rho: float) -> float:
    """Thin-plate first angular frequency (module docstring)."""
    return BETA1 ** 2 * np.sqrt(young_2d(C11, C12) * H ** 2 / (12 * rho * L ** 4))


def cowper(C11: float, C12: float) -> float:
    """Cowper's shear coefficient of a rectangle, 10(1 + nu)/(12 + 11 nu), nu = C12/(C11 + C12)."""
    nu = C12 / (C11 + C12)
    return 10 * (1 + nu) / (12 + 11 * nu)


def timoshenko(L: float, H: float, C11: float, C12: float, C66: float, rho: float,
               kappa: float | None = None) -> float:
    r"""First angular frequency of the clamped-free Timoshenko plate (module docstring).

    Harmonic Timoshenko equations per unit depth (:math:`A = H`, :math:`I = H^3/12`),
    :math:`\kappa GA(w'' - \psi') + \rho A\omega^2 w = 0`,
    :math:`EI\psi'' + \kappa GA(w' - \psi) + \rho I\omega^2\psi = 0`, state
    :math:`(w, w', \psi, \psi')` from the clamp (:math:`w = \psi = 0`); the free end
    (:math:`\psi' = 0`, :math:`w' = \psi`) fixes the determinant whose first root is
    :math:`\omega`.
    """
    E, G = young_2d(C11, C12), C66
    k = cowper(C11, C12) if kappa is None else kappa
    A, I = H, H ** 3 / 12

    def det(w):
        M = np.zeros((4, 4))
        M[0, 1] = M[2, 3] = 1.0
        M[1, 0], M[1, 3] = -rho * w * w / (k * G), 1.0
        M[3, 1], M[3, 2] = -k * G * A / (E * I), k * G * A / (E * I) - rho * w * w / E
        Y = expm(M * L)[:, [1, 3]]
        return np.linalg.det(np.array([Y[3], Y[1] - Y[2]]))

    w0 = euler_bernoulli(L, H, C11, C12, rho)
    grid = w0 * np.linspace(0.3, 1.01, 72)
    vals = [det(w) for w in grid]
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if fa * fb < 0:
            return brentq(det, a, b, xtol=1e-14 * w0)
    raise RuntimeError("timoshenko: no root below 1.01 times the thin-plate frequency")


def _q9_element(dx: float, dy: float, C11: float, C12: float, C66: float, rho: float):
    """Stiffness and consistent mass (18 x 18) of one dx x dy biquadratic element, 3 x 3 Gauss points."""
    D = np.array([[C11, C12, 0.0], [C12, C11, 0.0], [0.0, 0.0, C66]])
    g, gw = np.polynomial.legendre.leggauss(3)
    K, M = np.zeros((18, 18)), np.zeros((18, 18))
    for s, ws in zip(g, gw):
        for t, wt in zip(g, gw):
            ns, ds = np.array([s * (s - 1) / 2, 1 - s * s, s * (s + 1) / 2]), np.array([s - 0.5, -2 * s, s + 0.5])
            nt, dt = np.array([t * (t - 1) / 2, 1 - t * t, t * (t + 1) / 2]), np.array([t - 0.5, -2 * t, t + 0.5])
            N = np.outer(ns, nt).ravel()
            Nx, Ny = np.outer(ds, nt).ravel() * 2 / dx, np.outer(ns, dt).ravel() * 2 / dy
            B = np.zeros((3, 18))
            B[0, 0::2], B[1, 1::2], B[2, 0::2], B[2, 1::2] = Nx, Ny, Ny, Nx
            Nm = np.zeros((2, 18))
            Nm[0, 0::2], Nm[1, 1::2] = N, N
            w = ws * wt * dx * dy / 4
            K += w * B.T @ D @ B
            M += w * rho * Nm.T @ Nm
    return K, M


def plane_elastic(L: float, H: float, C11: float, C12: float, C66: float, rho: float,
                  across: int = 4, modes: int = 1) -> np.ndarray:
    """The lowest ``modes`` angular frequencies of the plane-elastic clamped plate (module
    docstring), ``across`` elements through the thickness and square-ish ones along it."""
    nex, ney = max(1, int(round(across * L / H))), int(across)
    Ke, Me = _q9_element(L / nex, H / ney, C11, C12, C66, rho)
    nx, ny = 2 * nex + 1, 2 * ney + 1
    nid = np.arange(nx * ny).reshape(nx, ny)
    rows, cols = [], []
    for ex in range(nex):
        for ey in range(ney):
            nodes = nid[2 * ex:2 * ex + 3, 2 * ey:2 * ey + 3].ravel()
            dofs = np.column_stack([2 * nodes, 2 * nodes + 1]).ravel()
            rows.append(np.repeat(dofs, 18))
            cols.append(np.tile(dofs, 18))
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    n = 2 * nx * ny
    nel = nex * ney
    K = sp.csr_matrix((np.tile(Ke.ravel(), nel), (rows, cols)), (n, n))
    M = sp.csr_matrix((np.tile(Me.ravel(), nel), (rows, cols)), (n, n))
    free = np.ones(n, bool)
    free[:2 * ny] = False  # the nodes on x = 0 (the first ny nodes), both components
    K, M = K[free][:, free], M[free][:, free]
    w2 = eigsh(K, modes, M, sigma=0.0, which="LM")[0]
    return np.sqrt(np.sort(w2))
