r"""Linear stability of the compressible conduction layer that the Rayleigh-Benard cases simulate.

The SPH of :mod:`sph` solves, in its continuum limit (fluid between walls at
``y = 0`` and ``y = H``, periodic in x, gravity ``g`` along -y),

.. math::
    \partial_t\rho + \nabla\cdot(\rho\mathbf v) = 0,\qquad
    \rho\frac{D\mathbf v}{Dt} = -\nabla P + \mathbf f_\nu - \rho g\,\hat{\mathbf y},\qquad
    \rho\frac{De}{Dt} = -P\nabla\cdot\mathbf v + \nabla\cdot(\kappa\nabla T) + \Phi,

with :math:`P(\rho, e)`, :math:`kT(\rho, e)` from the equation of state and
:math:`\eta, \eta_b, \kappa` from the transport law *evaluated as the engine evaluates
it* (``transport.coefficients(rho, e, eos)``: constant ``eta, kappa`` or constant
``nu, chi``, i.e. :math:`\eta = \rho\nu`, :math:`\kappa = \rho c_v\chi`).  The viscous
force is the engine's: ``"pair"`` (:mod:`sph.viscosity`, the cases' default)
:math:`\mathbf f_\nu = \nabla\cdot(\eta\nabla\mathbf v) + \nabla(\zeta\nabla\cdot\mathbf v)`,
:math:`\zeta = \eta_b + \eta(1 - 2/d)` (exact for constant :math:`\zeta`; the cases have
:math:`\zeta = 0`); ``"stress"`` the Newtonian :math:`\nabla\cdot\sigma`,
:math:`\sigma = \eta(\nabla\mathbf v + \nabla\mathbf v^T) + (\eta_b - \eta)(\nabla\cdot\mathbf v)I`
(2D).  The background pressure of :class:`sph.SPHParams` is a constant and drops out.

**Base state** (:func:`base_state`): at rest, hydrostatic and conducting,

.. math:: P_0' = -\rho_0 g,\qquad (\kappa_0 T_0')' = 0,\qquad T_0(0) = T_b,\ T_0(H) = T_t,
    \qquad \frac1H\int_0^H\rho_0\,dy = \bar\rho .

With constant :math:`\chi` the conductivity :math:`\kappa = \rho c_v\chi` follows the
density, so :math:`T_0` is not linear: for the ideal gas :math:`\rho T'` is nearly
constant and :math:`T_0` nearly geometric (mid-layer 0.925 instead of 1.0 for the
examples' walls at 1.4 and 0.6, 0.917 without gravity).

**Perturbations** :math:`\propto e^{ikx + \sigma t}` of :math:`(\rho_1, u, w, T_1)`, with
:math:`u = i\hat u` so that the problem is real, linearised about the base state:

.. math::
    \sigma\rho_1 &= k\rho_0\hat u - (\rho_0 w)' \\
    \sigma\rho_0\hat u &= -kP_1 + \hat f_x,\qquad
    \sigma\rho_0 w = -P_1' - g\rho_1 + f_y,\qquad P_1 = P_\rho\rho_1 + P_T T_1 \\
    \sigma\rho_0(e_\rho\rho_1 + e_T T_1) &= -\rho_0 e_0' w - P_0(w' - k\hat u)
        + (\kappa_0 T_1')' - k^2\kappa_0 T_1 + (\kappa_1 T_0')',\qquad
        \kappa_1 = \kappa_\rho\rho_1 + \kappa_T T_1,

(the derivatives :math:`P_\rho = (\partial P/\partial\rho)_T` etc. by central differences
of the EOS and the transport law), with :math:`\hat u = w = T_1 = 0` at rigid walls
(stress-free: :math:`\hat u' = 0` instead of :math:`\hat u = 0`) and no condition on
:math:`\rho_1`.  Chebyshev collocation on ``n + 1`` Gauss-Lobatto points (the
continuity equation at every point, the wall conditions replacing the other
equations at the walls) gives the generalised eigenproblem :math:`A q = \sigma B q`
(:func:`spectrum`, LAPACK QZ through :func:`scipy.linalg.eig`); the growth rate is
the largest real part of its finite eigenvalues.

**Rayleigh number.** :math:`Ra = g\alpha\Delta T H^3/(\nu\chi_p)` at the mean state
(:math:`\bar\rho`, :math:`\bar T = (T_b + T_t)/2`; :math:`\chi_p = \kappa/(\rho c_p)`), as
:func:`hybrid.flows.cases.reference_numbers` defines it, and the superadiabatic one
with :math:`\Delta T - g\alpha\bar T H/c_p` (Spiegel & Veronis 1960).  The cases vary Ra
by scaling all transport coefficients by one factor ``s`` at fixed Prandtl number;
then :math:`Ra(s) = Ra(1)/s^2` and the base state does not change.
:func:`neutral_scale` finds the neutral ``s`` of a wavenumber as the eigenvalue of
:math:`(A_0 + sA_1)q = 0` and :func:`critical` minimises :math:`Ra` over k.  Boussinesq limit (:math:`\Delta T/T, gH/c^2 \to 0`): 1707.76 at
:math:`kH = 3.117` for rigid walls, :math:`27\pi^4/4` at :math:`\pi/\sqrt2` for
stress-free ones (Chandrasekhar 1961, sections 15-16).

**The SPH lattice as a solid.** ``Layer(shear_modulus=G)`` adds the displacement
:math:`\xi` (:math:`\sigma\xi = \mathbf v`) and an elastic shear stress
:math:`G(\nabla\xi + \nabla\xi^T - (\nabla\cdot\xi)I)`: a Kelvin-Voigt medium, the model of
the particles' spurious stiffness at rest (README).  :func:`fit_shear_modulus` finds the
G whose growth rates match measured ones; :func:`max_shear_modulus` the largest G that
keeps a growth rate within a fraction of the fluid's.

References
----------
1. S. Chandrasekhar, Hydrodynamic and Hydromagnetic Stability (Oxford, 1961), ch. II.
2. E. A. Spiegel and G. Veronis, Astrophys. J. 131, 442 (1960), doi:10.1086/146849
3. L. N. Trefethen, Spectral Methods in MATLAB (SIAM, 2000), ch. 6 (``cheb``) and 12
   (Clenshaw-Curtis weights).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from scipy.linalg import eig
from scipy.optimize import minimize_scalar

from . import analytic

VISCOSITY_FORMS = ("pair", "stress")
WALLS = ("rigid", "free")


def chebyshev(n: int, H: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss-Lobatto points ``y`` (n + 1, from 0 to H), the differentiation matrix ``D``
    (d/dy) and the Clenshaw-Curtis quadrature weights ``w`` on ``[0, H]``."""
    j = np.arange(n + 1)
    x = np.cos(np.pi * j / n)
    c = np.where((j == 0) | (j == n), 2.0, 1.0) * (-1.0) ** j
    dx = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dx + np.eye(n + 1))
    D -= np.diag(D.sum(axis=1))
    theta = np.pi * j / n
    w = np.zeros(n + 1)
    inner = j[1:-1]
    v = np.ones(n - 1)
    if n % 2 == 0:
        w[0] = w[n] = 1.0 / (n * n - 1)
        for m in range(1, n // 2):
            v -= 2.0 * np.cos(2 * m * theta[inner]) / (4 * m * m - 1)
        v -= np.cos(n * theta[inner]) / (n * n - 1)
    else:
        w[0] = w[n] = 1.0 / (n * n)
        for m in range(1, (n - 1) // 2 + 1):
            v -= 2.0 * np.cos(2 * m * theta[inner]) / (4 * m * m - 1)
    w[inner] = 2.0 * v / n
    # y = H (1 - x)/2: increasing y, d/dy = -(2/H) d/dx
    return 0.5 * H * (1.0 - x), -2.0 / H * D, 0.5 * H * w


@dataclass(frozen=True, eq=False)
class Layer:
    r"""The fluid layer of a Rayleigh-Benard case: material, gravity, walls (reduced units).

    ``transport`` is any law of :mod:`sph.transport` (its ``coefficients(rho, e, eos)``);
    ``viscosity`` the engine's viscous form; ``walls`` 'rigid' (no slip, the cases) or
    'free' (stress-free); both walls at fixed temperature.  ``shear_modulus`` G (default
    0, a fluid) makes the medium a Kelvin-Voigt solid, the model of the SPH lattice's
    spurious stiffness (README): an elastic shear stress :math:`G(\nabla\xi + \nabla\xi^T
    - (\nabla\cdot\xi)I)` of the displacement :math:`\xi` beside the viscous one.
    """

    eos: object
    transport: object
    g: float
    H: float
    rho_mean: float
    T_bottom: float
    T_top: float
    viscosity: str = "pair"
    walls: str = "rigid"
    dim: int = 2
    shear_modulus: float = 0.0

    def __post_init__(self):
        for key in ("g", "H", "rho_mean", "T_bottom", "T_top"):
            val = getattr(self, key)
            if not (np.isfinite(val) and val > 0):
                raise ValueError(f"{key}: must be a finite number > 0, got {val!r}")
        if self.T_bottom <= self.T_top:
            raise ValueError(f"T_bottom: must exceed T_top = {self.T_top:g} (heated from below), "
                             f"got {self.T_bottom:g}")
        if self.viscosity not in VISCOSITY_FORMS:
            raise ValueError(f"viscosity: must be one of {', '.join(VISCOSITY_FORMS)}, got {self.viscosity!r}")
        if self.walls not in WALLS:
            raise ValueError(f"walls: must be one of {', '.join(WALLS)}, got {self.walls!r}")
        if self.dim != 2:
            raise ValueError(f"dim: must be 2 (the layer of the 2D cases), got {self.dim!r}")
        if not (np.isfinite(self.shear_modulus) and self.shear_modulus >= 0):
            raise ValueError(f"shear_modulus: must be a finite number >= 0, got {self.shear_modulus!r}")

    @classmethod
    def from_config(cls, cfg, walls: str = "rigid") -> "Layer":
        """The layer of a :class:`hybrid.flows.config.FlowConfig` of case ``rayleigh_benard``."""
        f = cfg.fluid
        return cls(cfg.eos(), f.transport(), f.g, cfg.height, f.rho, cfg.bottom.kT, cfg.top.kT,
                   viscosity=f.viscosity, walls=walls)

    def mean_state(self) -> dict:
        """Thermodynamics and diffusivities at the mean state, and the Rayleigh numbers at ``s = 1``."""
        T = 0.5 * (self.T_bottom + self.T_top)
        th = analytic.thermodynamics(self.eos, self.rho_mean, T)
        eta, _, kappa = (float(c[0]) for c in self.transport.coefficients(
            np.array([self.rho_mean]), np.array([th.e]), self.eos))
        nu, chi_p = eta / self.rho_mean, kappa / (self.rho_mean * th.cp)
        dT = self.T_bottom - self.T_top
        dT_ad = analytic.adiabatic_difference(self.g, th.alpha, T, th.cp, self.H)
        return {"thermo": th, "nu": nu, "chi_p": chi_p, "Pr": nu / chi_p, "dT_adiabatic": dT_ad,
                "Ra": analytic.rayleigh_number(self.g, th.alpha, dT, self.H, nu, chi_p),
                "Ra_superadiabatic": analytic.rayleigh_number(self.g, th.alpha, dT - dT_ad, self.H, nu, chi_p),
                "diffusion_time": self.H ** 2 / chi_p}


@dataclass(frozen=True, eq=False)
class BaseState:
    """The conduction state on the collocation grid and the coefficients of the linear problem.

    Arrays (n + 1,) at the points ``y``; ``D`` (d/dy) and ``w`` (quadrature) of :func:`chebyshev`.
    """

    y: np.ndarray
    D: np.ndarray
    w: np.ndarray
    rho: np.ndarray
    T: np.ndarray
    e: np.ndarray
    P: np.ndarray
    eta: np.ndarray
    eta_bulk: np.ndarray
    kappa: np.ndarray
    P_rho: np.ndarray      # (dP/drho)_T
    P_T: np.ndarray        # (dP/dT)_rho
    e_rho: np.ndarray      # (de/drho)_T
    e_T: np.ndarray        # c_v
    kappa_rho: np.ndarray  # (dkappa/drho)_T
    kappa_T: np.ndarray    # (dkappa/dT)_rho

    def temperature(self, y) -> np.ndarray:
        """:math:`T_0` at heights ``y`` (barycentric interpolation of the Chebyshev values)."""
        from scipy.interpolate import BarycentricInterpolator

        return BarycentricInterpolator(self.y, self.T)(np.asarray(y, dtype=np.float64))


def _thermo(layer: Layer, rho, T):
    """``(e, P, eta, eta_bulk, kappa)`` of the EOS and the transport law at ``(rho, T)``."""
    e = analytic.fluid_energy(layer.eos, rho, T)
    P = np.asarray(layer.eos.pressure(rho, e), dtype=np.float64)
    eta, eta_b, kappa = (np.asarray(c, dtype=np.float64) for c in layer.transport.coefficients(rho, e, layer.eos))
    return e, P, eta, eta_b, kappa


@functools.lru_cache(maxsize=32)
def base_state(layer: Layer, n: int = 24) -> BaseState:
    """Solve the conduction state of the module docstring on ``n + 1`` Chebyshev points (Newton).

    Unknowns :math:`\\rho_j, T_j`; equations: :math:`P' + \\rho g = 0` at the points
    above the bottom wall, the mean density, :math:`(\\kappa T')' = 0` inside and the
    wall temperatures.  Raises ``ValueError`` if it does not converge.
    """
    if not (isinstance(n, int) and 8 <= n <= 200):
        raise ValueError(f"n: must be an integer in [8, 200] (collocation order), got {n!r}")
    y, D, w = chebyshev(n, layer.H)
    T_lin = layer.T_bottom + (layer.T_top - layer.T_bottom) * y / layer.H

    def residual(q):
        rho, T = q[:n + 1], q[n + 1:]
        _, P, _, _, kappa = _thermo(layer, rho, T)
        hyd = (D @ P + rho * layer.g)[1:]
        mass = (w @ rho) / layer.H - layer.rho_mean
        cond = D @ (kappa * (D @ T))
        cond[0], cond[-1] = T[0] - layer.T_bottom, T[-1] - layer.T_top
        return np.concatenate([hyd * layer.H / np.mean(P), [mass / layer.rho_mean],
                               cond * layer.H ** 2 / (np.mean(kappa) * layer.T_bottom)])

    q = np.concatenate([layer.rho_mean * (T_lin.mean() / T_lin), T_lin])   # isobaric guess
    scale = np.concatenate([np.full(n + 1, layer.rho_mean), np.full(n + 1, layer.T_bottom)])
    for _ in range(30):  # Newton, finite-difference Jacobian
        r = residual(q)
        h = 1e-7 * scale
        J = np.column_stack([(residual(q + h[i] * np.eye(q.size)[i]) - r) / h[i] for i in range(q.size)])
        step = np.linalg.solve(J, r)
        q = q - step
        if np.max(np.abs(step) / scale) < 1e-13 and np.max(np.abs(residual(q))) < 1e-10:
            break
    else:
        raise ValueError("the conduction state did not converge (Newton); reduce g or the temperature difference")
    rho, T = q[:n + 1], q[n + 1:]
    e, P, eta, eta_b, kappa = _thermo(layer, rho, T)
    hr, hT = 1e-5 * rho, 1e-5 * T
    up_r, dn_r = _thermo(layer, rho + hr, T), _thermo(layer, rho - hr, T)
    up_T, dn_T = _thermo(layer, rho, T + hT), _thermo(layer, rho, T - hT)

    def d(i):
        return (up_r[i] - dn_r[i]) / (2 * hr), (up_T[i] - dn_T[i]) / (2 * hT)

    (e_r, e_T), (P_r, P_T), (k_r, k_T) = d(0), d(1), d(4)
    return BaseState(y, D, w, rho, T, e, P, eta, eta_b, kappa, P_r, P_T, e_r, e_T, k_r, k_T)


@functools.lru_cache(maxsize=256)
def _matrices(layer: Layer, n: int, k: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(A0, A1, B)`` with :math:`A = A_0 + s A_1` (``A1``: every diffusive term, for the
    transport coefficients scaled by ``s``), wall rows included.  Unknowns in blocks
    ``[rho1, u^, w, T1]`` of n + 1 values each."""
    b = base_state(layer, n)
    D, m = b.D, n + 1
    I, Z = np.eye(m), np.zeros((m, m))

    def dd(f, right=None):  # D diag(f) (D diag(f) D with right=True)
        out = D * f[None, :]
        return out @ D if right else out

    def di(f, M=None):      # diag(f) (diag(f) M)
        return np.diag(f) if M is None else f[:, None] * M

    dT0, de0 = D @ b.T, D @ b.e
    A0 = np.block([
        [Z, k * di(b.rho), -dd(b.rho), Z],
        [-k * di(b.P_rho), Z, Z, -k * di(b.P_T)],
        [-dd(b.P_rho) - layer.g * I, Z, Z, -dd(b.P_T)],
        [Z, k * di(b.P), -di(b.rho * de0) - di(b.P, D), Z]])
    eta, eb = b.eta, b.eta_bulk
    if layer.viscosity == "pair":
        zeta = eb + eta * (1.0 - 2.0 / layer.dim)
        lap = dd(eta, True) - k * k * di(eta)
        visc = [[lap - k * k * di(zeta), k * di(zeta, D)], [-k * dd(zeta), lap + dd(zeta, True)]]
    else:
        visc = _divergence_of_stress(D, k, eta, eb - 2.0 * eta / layer.dim)
    A1 = np.block([
        [Z, Z, Z, Z],
        [Z, visc[0][0], visc[0][1], Z],
        [Z, visc[1][0], visc[1][1], Z],
        [dd(dT0 * b.kappa_rho), Z, Z, dd(b.kappa, True) - k * k * di(b.kappa) + dd(dT0 * b.kappa_T)]])
    B = np.block([
        [I, Z, Z, Z],
        [Z, di(b.rho), Z, Z],
        [Z, Z, di(b.rho), Z],
        [di(b.rho * b.e_rho), Z, Z, di(b.rho * b.e_T)]])
    if layer.shear_modulus > 0:
        A0, A1, B = _with_elasticity(layer, b, k, A0, A1, B)
    for j in (0, n):  # wall rows: u^ = 0 (rigid) or u^' = 0 (free), w = 0, T1 = 0
        for blk in (1, 2, 3):
            r = blk * m + j
            A0[r], A1[r], B[r] = 0.0, 0.0, 0.0
            if blk == 1 and layer.walls == "free":
                A0[r, m:2 * m] = D[j]
            else:
                A0[r, r] = 1.0
    return A0, A1, B


def _divergence_of_stress(D, k, eta, lam):
    r"""Blocks ``[[xu, xw], [yu, yw]]`` of :math:`\nabla\cdot\sigma` for
    :math:`\sigma = \eta(\nabla q + \nabla q^T) + \lambda(\nabla\cdot q)I` acting on
    :math:`(\hat q_x, q_y)`, :math:`q_x = i\hat q_x` (the x row divided by i)."""
    def dd(f, right=False):
        out = D * f[None, :]
        return out @ D if right else out

    return [[dd(eta, True) - k * k * np.diag(2 * eta + lam), k * lam[:, None] * D + k * dd(eta)],
            [-k * eta[:, None] * D - k * dd(lam), dd(2 * eta + lam, True) - k * k * np.diag(eta)]]


def _with_elasticity(layer: Layer, b: BaseState, k: float, A0, A1, B):
    r"""Add the displacement :math:`\xi` (``sigma xi = v``) and the force of a shear modulus G,
    :math:`\nabla\cdot[G(\nabla\xi + \nabla\xi^T - \tfrac{2}{d}(\nabla\cdot\xi)I)]`.

    The continuity rows become :math:`\rho_1 = -\nabla\cdot(\rho_0\xi)` (their time
    integral): written as a rate, :math:`\rho_1 + \nabla\cdot(\rho_0\xi)` would be a
    conserved quantity, one spurious neutral mode per point, that an elastic medium
    cannot have (the displacement fixes the density)."""
    m = b.y.size
    G = np.full(m, float(layer.shear_modulus))
    el = _divergence_of_stress(b.D, k, G, -2.0 * G / layer.dim)
    big = [np.zeros((6 * m, 6 * m)) for _ in range(3)]
    for new, old in zip(big, (A0, A1, B)):
        new[:4 * m, :4 * m] = old
    A0, A1, B = big
    A0[:m], B[:m] = 0.0, 0.0
    A0[:m, :m] = np.eye(m)
    A0[:m, 4 * m:5 * m] = -k * np.diag(b.rho)           # rho1 + div(rho0 xi) = 0, xi_x = i xi^_x
    A0[:m, 5 * m:] = b.D * b.rho[None, :]
    for r, blk in ((1, 0), (2, 1)):
        A0[r * m:(r + 1) * m, 4 * m:5 * m] = el[blk][0]
        A0[r * m:(r + 1) * m, 5 * m:] = el[blk][1]
    for r in (4, 5):                                    # sigma xi = v
        A0[r * m:(r + 1) * m, (r - 3) * m:(r - 2) * m] = np.eye(m)
        B[r * m:(r + 1) * m, r * m:(r + 1) * m] = np.eye(m)
    for j in (0, m - 1):  # the walls' conditions on v hold for xi (else xi there is a neutral mode)
        for r in (4 * m + j, 5 * m + j):
            A0[r], B[r] = 0.0, 0.0
            if r < 5 * m and layer.walls == "free":
                A0[r, 4 * m:5 * m] = b.D[j]
            else:
                A0[r, r] = 1.0
    return A0, A1, B


def spectrum(layer: Layer, k: float, s: float = 1.0, n: int = 24) -> np.ndarray:
    """Finite eigenvalues :math:`\\sigma` (reduced units, 1/time) for wavenumber ``k`` (1/length)
    with the transport coefficients scaled by ``s``, largest real part first."""
    if not (np.isfinite(k) and k > 0):
        raise ValueError(f"k: must be > 0, got {k!r}")
    if not (np.isfinite(s) and s > 0):
        raise ValueError(f"s: must be > 0, got {s!r}")
    A0, A1, B = _matrices(layer, n, float(k))
    ab = eig(A0 + s * A1, B, right=False, homogeneous_eigvals=True)
    alpha, beta = ab
    ok = np.abs(beta) > 1e-12 * np.abs(alpha)
    sig = alpha[ok] / beta[ok]
    return sig[np.argsort(-sig.real)]


def growth_rate(layer: Layer, k: float, s: float = 1.0, n: int = 24) -> complex:
    """The most unstable eigenvalue (largest real part) of :func:`spectrum`."""
    return complex(spectrum(layer, k, s, n)[0])


def neutral_scale(layer: Layer, k: float, n: int = 24, check: bool = True) -> float:
    """The scale ``s`` of the transport coefficients at which wavenumber ``k`` is neutral; Ra is
    ``Ra(1)/s^2``.

    A stationary neutral mode solves :math:`(A_0 + sA_1)q = 0`, a generalised eigenproblem
    in ``s``: the largest real ``s`` (lowest Ra) in the Ra range 100 to 1e7 is the onset,
    checked (``check``) by a negative growth rate 1 % above it (a layer whose onset is
    oscillatory is refused: this solver looks for stationary rolls).
    """
    A0, A1, _ = _matrices(layer, n, float(k))
    Ra1 = layer.mean_state()["Ra"]
    alpha, beta = eig(A0, -A1, right=False, homogeneous_eigvals=True)
    ok = np.abs(beta) > 1e-12 * np.abs(alpha)
    s = alpha[ok] / beta[ok]
    s = s.real[(np.abs(s.imag) < 1e-9 * np.abs(s)) & (s.real > 0)]
    s = np.sort(s[(Ra1 / s ** 2 >= 100.0) & (Ra1 / s ** 2 <= 1e7)])
    if s.size == 0:
        raise ValueError(f"k: no neutral Rayleigh number between 100 and 1e7 for k = {k:g}")
    if check and growth_rate(layer, k, 1.01 * s[-1], n).real >= 0:
        raise ValueError(f"k: the layer is unstable below its lowest stationary neutral point for k = {k:g} "
                         f"(oscillatory onset, which this solver does not follow)")
    return float(s[-1])


def neutral_rayleigh(layer: Layer, k: float, n: int = 24, check: bool = True) -> float:
    """Marginal Rayleigh number (at the mean state, as the cases define it) of wavenumber ``k``."""
    return layer.mean_state()["Ra"] / neutral_scale(layer, k, n, check) ** 2


def critical(layer: Layer, n: int = 24) -> dict:
    """The onset: ``Ra_c`` (minimum over k of :func:`neutral_rayleigh`), ``k_c`` (1/length),
    ``kH_c``, the superadiabatic ``Ra_superadiabatic_c`` and the scale ``s_c`` of the
    transport coefficients.

    A bounded search to 1e-2 in kH, then three Newton steps on :math:`dRa/dk = 0` with
    central differences 0.01 apart (the neutral curve is flat at its minimum, so a
    direct search would stop where round-off of 1e-8 in Ra hides the slope).
    """
    H = layer.H

    def ra(kH, check=False):
        return neutral_rayleigh(layer, kH / H, n, check)

    kH = float(minimize_scalar(ra, bounds=(1.2, 6.0), method="bounded", options={"xatol": 1e-2}).x)
    h = 0.01
    for _ in range(3):
        lo, mid, hi = ra(kH - h), ra(kH), ra(kH + h)
        kH -= 0.5 * h * (hi - lo) / (hi - 2 * mid + lo)
    ms = layer.mean_state()
    Ra_c = ra(kH, check=True)
    return {"Ra_c": Ra_c, "Ra_superadiabatic_c": Ra_c * ms["Ra_superadiabatic"] / ms["Ra"],
            "k_c": kH / H, "kH_c": kH, "s_c": float(np.sqrt(ms["Ra"] / Ra_c))}


def growth_rate_at(layer: Layer, Ra: float, k: float, n: int = 24) -> float:
    """Re sigma in units of :math:`\\chi_p/H^2` (at that Ra's diffusivity) at Rayleigh number ``Ra``."""
    ms = layer.mean_state()
    s = np.sqrt(ms["Ra"] / Ra)
    return growth_rate(layer, k, s, n).real * ms["diffusion_time"] / s


def conduction_flux(layer: Layer, n: int = 24) -> float:
    """Heat flux :math:`q_0 = -\\kappa_0 T_0'` of the conduction state (uniform in y; the
    collocation mean), the reference of the Nusselt number."""
    b = base_state(layer, n)
    return float(-np.mean(b.kappa * (b.D @ b.T)))


def reference(cfg, n: int = 16) -> dict:
    """The solver's numbers for a ``rayleigh_benard`` case (:func:`hybrid.flows.cases.reference_numbers`):
    the onset (``Ra_c``, ``Ra_superadiabatic_c``, ``kH_c``), the growth rate of the seeded
    rolls (``growth_rate_linear``, units :math:`\\chi_p/H^2`, at ``kH_seed``) and the
    conduction flux as an effective conductivity ``kappa_conduction`` = :math:`q_0 H/\\Delta T`
    (``n`` = 16: converged to 1e-11 in Ra_c for the examples' layer, tests/test_rb_stability.py)."""
    layer = Layer.from_config(cfg)
    c = critical(layer, n)
    kH = np.pi * cfg.perturbation.rolls * cfg.height / cfg.channel.width
    sigma = growth_rate(layer, kH / cfg.height, 1.0, n)
    return {"Ra_c": c["Ra_c"], "Ra_superadiabatic_c": c["Ra_superadiabatic_c"], "kH_c": c["kH_c"],
            "kH_seed": kH, "growth_rate_linear": sigma.real * layer.mean_state()["diffusion_time"],
            "kappa_conduction": conduction_flux(layer, n) * cfg.height / (cfg.bottom.kT - cfg.top.kT)}


def solid_rates(layer: Layer, G: float, Ra, kH: float, n: int = 24) -> np.ndarray:
    r"""Growth rates and frequencies (rows ``(rate, frequency)``, units :math:`\chi_p/H^2`) of wavenumber
    ``kH/H`` at the Rayleigh numbers ``Ra`` of ``layer`` made a Kelvin-Voigt solid of shear modulus ``G``."""
    solid = dataclasses.replace(layer, shear_modulus=float(G))
    ms = layer.mean_state()
    out = []
    for ra in np.atleast_1d(Ra):
        s = np.sqrt(ms["Ra"] / ra)
        sigma = growth_rate(solid, kH / layer.H, s, n)
        out.append((sigma.real * ms["diffusion_time"] / s, abs(sigma.imag) * ms["diffusion_time"] / s))
    return np.array(out)


def fit_shear_modulus(layer: Layer, Ra, kH: float, rates, n: int = 24) -> float:
    """The shear modulus G (between 1e-7 and 1e-2) whose :func:`solid_rates` fit measured growth
    ``rates`` at ``Ra`` best (least squares): how stiff a lattice behaves in the layer."""
    rates = np.asarray(rates, dtype=np.float64)
    res = minimize_scalar(lambda lg: np.sum((solid_rates(layer, np.exp(lg), Ra, kH, n)[:, 0] - rates) ** 2),
                          bounds=(np.log(1e-7), np.log(1e-2)), method="bounded", options={"xatol": 1e-4})
    return float(np.exp(res.x))


def max_shear_modulus(layer: Layer, Ra: float, kH: float, fraction: float = 0.9, n: int = 24) -> float:
    """The largest shear modulus at which the growth rate at ``Ra`` is still ``fraction`` of the fluid's
    (Ra above the onset): what a remedy of the lattice's stiffness must reach."""
    from scipy.optimize import brentq

    fluid = solid_rates(layer, 0.0, Ra, kH, n)[0, 0]
    if fluid <= 0:
        raise ValueError(f"Ra: must be above the onset (the fluid's growth rate is {fluid:.3g}), got {Ra:g}")
    return float(brentq(lambda G: solid_rates(layer, G, Ra, kH, n)[0, 0] - fraction * fluid, 0.0, 1e-2,
                        xtol=1e-12))
