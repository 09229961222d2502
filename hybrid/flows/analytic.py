r"""Continuum solutions the SPH test flows are checked against (reduced units).

The channel is ``0 < y < H`` between a bottom wall (``T_bottom``, ``u_bottom``) and a
top wall (``T_top``, ``u_top``), periodic along x.

* Heat conduction, constant :math:`\kappa`, fluid at rest: :math:`\nabla\cdot(\kappa\nabla T) = 0`
  gives the linear profile :func:`conduction_profile` whatever the density profile.
* Plane Couette flow: steady :math:`u(y)` linear (:func:`couette_profile`); the
  start-up from rest, :math:`\partial_t u = \nu\partial_y^2 u`, is the series of
  Morris, Fox & Zhu (1997, eq. 23) generalised to two moving walls
  (:func:`couette_startup`); viscous heating :math:`\kappa T'' = -\eta\dot\gamma^2`
  gives the parabola :func:`viscous_heating_profile`, rise
  :math:`\eta\,\Delta u^2/(8\kappa)` above the linear profile at mid-channel.
* Rayleigh-Benard: :func:`thermodynamics` takes :math:`\alpha`, :math:`c_p`,
  :math:`c_v` from any equation of state of the :mod:`sph.eos` interface,
  :func:`rayleigh_number` :math:`Ra = g\alpha\Delta T H^3/(\nu\chi)` with the
  diffusivity of the temperature equation at constant pressure,
  :math:`\chi = \kappa/(\rho c_p)`, :func:`neutral_rayleigh` the marginal Rayleigh
  number of rigid-rigid walls for a roll wavenumber (minimum 1707.76 at
  :math:`kH = 3.117`, Chandrasekhar 1961, ch. II) and :func:`nusselt` the
  volume-averaged Nusselt number of a particle configuration.

References
----------
1. J. P. Morris, P. J. Fox and Y. Zhu, J. Comput. Phys. 136, 214 (1997), doi:10.1006/jcph.1997.5776
2. S. Chandrasekhar, Hydrodynamic and Hydromagnetic Stability (Oxford, 1961), sections 15-16.
3. E. A. Spiegel and G. Veronis, Astrophys. J. 131, 442 (1960), doi:10.1086/146849
   (a thin compressible layer obeys the Boussinesq equations with the superadiabatic
   temperature difference)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import brentq


def conduction_profile(y, H: float, T_bottom: float, T_top: float) -> np.ndarray:
    """Steady conduction with constant kappa: :math:`T = T_b + (T_t - T_b)\\,y/H`."""
    return T_bottom + (T_top - T_bottom) * np.asarray(y, dtype=np.float64) / H


def couette_profile(y, H: float, u_bottom: float, u_top: float) -> np.ndarray:
    """Steady plane Couette flow: :math:`u = u_b + (u_t - u_b)\\,y/H`."""
    return u_bottom + (u_top - u_bottom) * np.asarray(y, dtype=np.float64) / H


def couette_startup(y, t: float, H: float, nu: float, u_bottom: float, u_top: float) -> np.ndarray:
    r"""Couette start-up from rest with walls set moving at ``t = 0``.

    .. math::
        u(y, t) = u_b + (u_t - u_b)\frac{y}{H} + \sum_{n\ge1}\frac{2}{n\pi}
            \big[(-1)^n u_t - u_b\big]\sin\frac{n\pi y}{H}\,e^{-\nu n^2\pi^2 t/H^2}

    (Morris, Fox & Zhu 1997 eq. 23 for ``u_b = 0``).  The series is summed until
    the exponential is below 1e-17; ``t = 0`` gives the fluid at rest.
    """
    y = np.asarray(y, dtype=np.float64)
    if t < 0 or nu <= 0:
        raise ValueError(f"t, nu: must be t >= 0 and nu > 0, got t={t}, nu={nu}")
    if t == 0:
        return np.where(y <= 0, u_bottom, np.where(y >= H, u_top, 0.0))
    tau = nu * np.pi ** 2 * t / H ** 2
    nmax = int(np.ceil(np.sqrt(40.0 / tau))) + 1
    n = np.arange(1, nmax + 1)
    coef = 2.0 / (n * np.pi) * ((-1.0) ** n * u_top - u_bottom) * np.exp(-tau * n * n)
    series = np.sin(np.multiply.outer(y, n) * np.pi / H) @ coef
    return couette_profile(y, H, u_bottom, u_top) + series


def viscous_heating_profile(y, H: float, eta: float, kappa: float, u_bottom: float, u_top: float,
                            T_bottom: float, T_top: float) -> np.ndarray:
    r"""Steady Couette temperature with viscous heating, constant :math:`\eta, \kappa`:

    .. math:: T = T_b + (T_t - T_b)\frac{y}{H} + \frac{\eta\dot\gamma^2}{2\kappa}\,y(H - y),
        \qquad \dot\gamma = (u_t - u_b)/H.
    """
    y = np.asarray(y, dtype=np.float64)
    gamma = (u_top - u_bottom) / H
    return conduction_profile(y, H, T_bottom, T_top) + eta * gamma ** 2 / (2 * kappa) * y * (H - y)


def viscous_heating_rise(eta: float, kappa: float, u_bottom: float, u_top: float) -> float:
    """Mid-channel rise of :func:`viscous_heating_profile` above the linear profile,
    :math:`\\eta\\Delta u^2/(8\\kappa)`."""
    return eta * (u_top - u_bottom) ** 2 / (8.0 * kappa)


# -- thermodynamics of an arbitrary EOS ----------------------------------------------------------

def fluid_energy(eos, rho, kT, tol: float = 1e-13) -> np.ndarray:
    """Specific energy ``e`` with ``eos.temperature(rho, e) = kT`` (Newton from ``eos.energy``).

    The fluid's temperature is ``eos.temperature``; the paper's separate fit
    ``e(rho, kT)`` (``eos.energy``, used at walls) is its inverse only to ~1 %.
    """
    rho = np.asarray(rho, dtype=np.float64)
    kT = np.asarray(kT, dtype=np.float64)
    e = np.array(eos.energy(rho, kT), dtype=np.float64)
    for _ in range(50):
        h = 1e-6 * np.maximum(1.0, np.abs(e))
        f = np.asarray(eos.temperature(rho, e)) - kT
        fp = (np.asarray(eos.temperature(rho, e + h)) - np.asarray(eos.temperature(rho, e - h))) / (2 * h)
        step = f / fp
        e = e - step
        if np.all(np.abs(step) <= tol * np.maximum(1.0, np.abs(e))):
            return e
    raise ValueError(f"eos: temperature(rho, e) = kT has no solution near e(rho, kT) for kT in "
                     f"[{kT.min():g}, {kT.max():g}]")


@dataclass(frozen=True)
class Thermo:
    """Thermodynamic coefficients at one state (per unit mass, reduced units)."""

    rho: float
    kT: float
    e: float
    P: float
    alpha: float     # thermal expansion -(1/rho)(d rho/dT)_P
    cp: float        # (dh/dT)_P, h = e + P/rho
    cv: float        # (de/dT)_rho
    c: float         # adiabatic sound speed
    c_T: float       # isothermal sound speed sqrt((dP/d rho)_T)

    def todict(self) -> dict:
        return asdict(self)


def thermodynamics(eos, rho: float, kT: float) -> Thermo:
    r"""``alpha``, ``cp``, ``cv``, sound speeds of ``eos`` at ``(rho, kT)`` by central differences in ``(rho, e)``.

    With :math:`D = T_\rho - T_e P_\rho/P_e` (the change of T along an isobar per unit
    :math:`\rho`): :math:`\alpha = -1/(\rho D)`,
    :math:`c_p = (-P_\rho/P_e - P/\rho^2)/D`, :math:`c_v = 1/T_e`,
    :math:`c_T^2 = P_\rho - P_e T_\rho/T_e`.
    """
    e = float(fluid_energy(eos, rho, kT))
    hr, he = 1e-6 * rho, 1e-6 * max(1.0, abs(e))

    def d(fn):
        return ((float(fn(rho + hr, e)) - float(fn(rho - hr, e))) / (2 * hr),
                (float(fn(rho, e + he)) - float(fn(rho, e - he))) / (2 * he))

    P_r, P_e = d(eos.pressure)
    T_r, T_e = d(eos.temperature)
    P = float(eos.pressure(rho, e))
    D = T_r - T_e * P_r / P_e
    return Thermo(rho=float(rho), kT=float(kT), e=e, P=P, alpha=-1.0 / (rho * D),
                  cp=(-P_r / P_e - P / rho ** 2) / D, cv=1.0 / T_e,
                  c=float(eos.sound_speed(rho, e)), c_T=float(np.sqrt(P_r - P_e * T_r / T_e)))


def rayleigh_number(g: float, alpha: float, dT: float, H: float, nu: float, chi: float) -> float:
    """:math:`Ra = g\\alpha\\Delta T H^3/(\\nu\\chi)`."""
    return g * alpha * dT * H ** 3 / (nu * chi)


def adiabatic_difference(g: float, alpha: float, kT: float, cp: float, H: float) -> float:
    """Temperature drop of an adiabatic layer of depth ``H``, :math:`g\\alpha T H/c_p`
    (``g H/c_p`` for an ideal gas)."""
    return g * alpha * kT * H / cp


# -- linear stability of rigid-rigid Rayleigh-Benard convection ------------------------------------

def _neutral_det(R: float, a: float) -> float:
    """Im det of the even-mode boundary conditions (W = DW = (D^2 - a^2)^2 W = 0 at z = 1/2)."""
    tau = np.cbrt(R * a * a)
    lam = tau * np.array([-1.0, np.exp(1j * np.pi / 3), np.exp(-1j * np.pi / 3)])
    q = np.sqrt(a * a + lam + 0j)
    # the complex pair's columns are scaled by 1/cosh(q/2) against overflow; the first
    # column is not (q_0 is imaginary above Ra = k^4, where tanh would have poles)
    scale = np.array([1.0, 1.0 / np.cosh(q[1] / 2), 1.0 / np.cosh(q[2] / 2)])
    M = np.array([np.cosh(q / 2), q * np.sinh(q / 2), lam ** 2 * np.cosh(q / 2)]) * scale
    return float(np.linalg.det(M).imag / tau ** 2)


def neutral_rayleigh(k: float) -> float:
    r"""Marginal Rayleigh number of stationary rolls of wavenumber ``k`` (units of 1/H), rigid walls.

    Solves :math:`(D^2 - k^2)^3 W = -Ra\,k^2 W` on :math:`|z| < 1/2` for the lowest
    (even) mode, :math:`W = \sum_j A_j\cosh q_j z` with
    :math:`(q_j^2 - k^2)^3 = -Ra\,k^2`, by the first zero in Ra of the boundary
    determinant (Chandrasekhar 1961, section 15).  Minimum 1707.76 at k = 3.117.
    """
    if not (np.isfinite(k) and 0.3 <= k <= 30):
        raise ValueError(f"k: must be in [0.3, 30] (units of 1/H), got {k}")
    R = np.geomspace(300.0, 1e7, 400)
    f = np.array([_neutral_det(r, k) for r in R])
    idx = np.flatnonzero(np.sign(f[1:]) != np.sign(f[:-1]))
    if idx.size == 0:
        raise ValueError(f"k: no neutral Rayleigh number below 1e7 for k = {k}")
    i = int(idx[0])
    return float(brentq(_neutral_det, R[i], R[i + 1], args=(k,), xtol=1e-10, rtol=1e-13))


def critical_rayleigh() -> tuple[float, float]:
    """``(Ra_c, k_c)``: the minimum of :func:`neutral_rayleigh` (1707.76, 3.117)."""
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(neutral_rayleigh, bounds=(2.5, 3.7), method="bounded",
                          options={"xatol": 1e-7})
    return float(res.fun), float(res.x)


def nusselt(m, vy, h, area: float, H: float, kappa: float, dT: float) -> float:
    r"""Volume-averaged Nusselt number of a particle configuration.

    :math:`Nu = 1 + H\,\sum_i m_i v_{y,i}(h_i - \bar h)/(A\,\kappa\Delta T)`, with
    :math:`h = e + P/\rho` the specific enthalpy, :math:`\bar h` its mass average
    and ``A`` the fluid's area (``W H`` in 2D): the layer average of the steady
    energy flux :math:`-\kappa\,\partial_y T + \rho v_y h` over the conductive
    :math:`\kappa\Delta T/H` (kinetic-energy and viscous fluxes neglected).  Where
    :math:`\kappa` varies, ``kappa`` is the conduction state's :math:`q_0 H/\Delta T`
    (:func:`hybrid.flows.stability.conduction_flux`): for the ideal gas with constant
    :math:`\chi` the layer mean of :math:`-\kappa\partial_y T = -c_v\chi P\,\partial_y\ln T`
    is :math:`q_0` in any state of nearly uniform pressure, so Nu is the ratio of fluxes.
    """
    m = np.asarray(m, dtype=np.float64)
    h = np.asarray(h, dtype=np.float64)
    hbar = np.sum(m * h) / np.sum(m)
    return 1.0 + H * float(np.sum(m * np.asarray(vy) * (h - hbar))) / (area * kappa * dT)
