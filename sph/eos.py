r"""Equations of state: the one interface the SPH engine uses for its material.

Every equation of state provides, vectorised over numpy arrays (reduced units,
``m = 1`` so the mass density equals the number density and the specific energy
``e`` is the energy per particle ``E/N``):

* ``pressure(rho, e)``      P
* ``temperature(rho, e)``   kT
* ``energy(rho, kT)``       e, used for the wall particles (step 3 of the paper)
* ``sound_speed(rho, e)``   :math:`c^2 = (\partial P/\partial\rho)_e + (P/\rho^2)(\partial P/\partial e)_\rho`
* ``heat_capacity(rho, e)`` :math:`c_v = (\partial e/\partial kT)_\rho`, which turns a thermal
  diffusivity into a conductivity, :math:`\kappa = \rho c_v \chi`

Three laws are built in: :class:`IsentropicGas` (:math:`P = K\rho^\gamma`, the
section-7 gas whose SPH motion is molecular dynamics), :class:`IdealGas2D` (:math:`PV = E = NkT`, so
:math:`P = \rho e`, :math:`kT = e`, :math:`c^2 = 2e`) and :class:`QuadraticEOS`,
the paper's quadratic expansions about :math:`\rho = 1, e = 1.443` (section 6),

.. math::
    PV/N = p_0 + p_1\delta\rho + p_2\delta e + p_3\delta\rho^2 + p_4\delta\rho\,\delta e,\qquad
    kT = t_0 + t_1\delta\rho + t_2\delta e + t_3\delta\rho^2 + t_4\delta\rho\,\delta e,

    e = e_0 + e_1\delta\rho + e_2\delta\tau + e_3\delta\rho^2 + e_4\delta\rho\,\delta\tau,

with :math:`\delta\rho = \rho - 1`, :math:`\delta e = e - 1.443`,
:math:`\delta\tau = kT - 1`.  The paper prints the energy expansion in
:math:`\delta\rho, \delta e`, which cannot be meant (``e`` as a function of
itself); it must be in :math:`\delta\rho, \delta\tau`, the variable the paper
defines and otherwise never uses.  Inverting its kT fit to first order gives
:math:`\delta e = (\delta\tau + \delta\rho)/0.7`, coefficients 1.43 where 1.5 is
printed, so we read the printed line as the fit in :math:`\delta\tau`.
:data:`PAPER` holds the printed coefficients; :func:`hybrid.eos.table.load_eos`
builds the same object from a fitted table file.

A fit is only a fit: far from its data it can give :math:`kT \le 0`,
:math:`c_v \le 0` or :math:`c^2 < 0` (a thermodynamically unstable state).  Every law
passes its kT, :math:`c^2` and :math:`c_v` through :func:`check_state`, which raises
:class:`UnphysicalState` naming the particle (its index in the arrays passed) and the
values, so that a run stops there (:class:`sph.SPHSimulation` adds the step) instead of
clamping :math:`c^2` to zero and running on with a loosened time step.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
from numba import njit

RHO0, E0, KT0 = 1.0, 1.443, 1.0


class UnphysicalState(ArithmeticError):
    """The equation of state was evaluated at a state with kT <= 0, c_v <= 0 or c^2 < 0.

    ``index`` is the particle's position in the arrays the law was called with; callers
    that know the particle's own number replace it (:meth:`at`).
    """

    def __init__(self, what: str, index: int, rho: float, e: float, value: float, where: str = ""):
        self.what, self.index, self.rho, self.e, self.value = what, int(index), rho, e, value
        self.where = where or f"particle {self.index}"
        bound = "< 0 (thermodynamically unstable)" if what == "c^2" else "<= 0"
        super().__init__(f"unphysical state at {self.where}: {what} = {value:.4g} {bound} at rho = "
                         f"{rho:.4g}, e = {e:.4g}; the equation of state does not hold there")

    def at(self, where: str) -> "UnphysicalState":
        """The same error with the particle named by the caller (e.g. 'fluid particle 17')."""
        return UnphysicalState(self.what, self.index, self.rho, self.e, self.value, where)


def check_state(what: str, value, rho, e, strict: bool = True) -> np.ndarray:
    """Return ``value`` if it is ``> 0`` everywhere (``>= 0`` with ``strict=False``), else raise.

    One vectorised test on the arrays; the first offending particle, with its rho, e and
    value, is named in :class:`UnphysicalState`.  NaN passes: a non-finite state is a
    blow-up, which the integrators report as such.
    """
    value = np.asarray(value, dtype=np.float64)
    bad = value <= 0 if strict else value < 0
    if np.any(bad):
        rho_b, e_b, v_b, bad = np.broadcast_arrays(np.asarray(rho, dtype=np.float64),
                                                   np.asarray(e, dtype=np.float64), value, bad)
        k = int(np.flatnonzero(bad.ravel())[0])
        raise UnphysicalState(what, k, float(rho_b.ravel()[k]), float(e_b.ravel()[k]), float(v_b.ravel()[k]))
    return value


def _quad(c, x, y):
    return c[0] + c[1] * x + c[2] * y + c[3] * x * x + c[4] * x * y


def _quad_dx(c, x, y):
    return c[1] + 2.0 * c[3] * x + c[4] * y


def _quad_dy(c, x, y):
    return c[2] + c[4] * x


@dataclass(frozen=True, eq=False)
class IdealGas2D:
    """Two-dimensional ideal gas, :math:`P = \\rho e`, :math:`kT = e` (per unit mass, k = m = 1)."""

    name: str = "ideal-gas-2d"

    def pressure(self, rho, e):
        return np.asarray(rho) * np.asarray(e)

    def temperature(self, rho, e):
        return check_state("kT", np.asarray(e) + 0.0 * np.asarray(rho), rho, e)

    def energy(self, rho, kT):
        return np.asarray(kT) + 0.0 * np.asarray(rho)

    def sound_speed(self, rho, e):
        return np.sqrt(check_state("c^2", 2.0 * np.asarray(e) + 0.0 * np.asarray(rho), rho, e, strict=False))

    def heat_capacity(self, rho, e):
        return np.ones(np.broadcast(np.asarray(rho), np.asarray(e)).shape)

    def todict(self) -> dict:
        return {"name": self.name}


@dataclass(frozen=True, eq=False)
class IsentropicGas:
    r"""Ideal gas on one isentrope, :math:`P = K\rho^\gamma`, whatever the carried ``e``.

    :math:`kT = P/\rho = K\rho^{\gamma-1}`, :math:`e(\rho, kT) = kT/(\gamma-1)`,
    :math:`c^2 = \gamma K\rho^{\gamma-1}`, :math:`c_v = 1/(\gamma-1)`.  With
    :math:`\gamma = 2` (two-dimensional monatomic gas) and no dissipation the SPH
    equations of motion are molecular dynamics with pair potential
    :math:`2Km^2 w(r)` (section 7 of the paper); the pressure does not depend on
    ``e``, so the equivalence holds to round-off, not just to integration error.
    """

    K: float = 1.0
    gamma: float = 2.0
    name: str = "isentropic"

    def __post_init__(self):
        if not (np.isfinite(self.K) and self.K > 0):
            raise ValueError(f"eos.K: must be > 0, got {self.K}")
        if not (np.isfinite(self.gamma) and self.gamma > 1):
            raise ValueError(f"eos.gamma: must be > 1, got {self.gamma}")

    def pressure(self, rho, e):
        return self.K * np.asarray(rho, dtype=np.float64) ** self.gamma + 0.0 * np.asarray(e)

    def temperature(self, rho, e):
        return self.K * np.asarray(rho, dtype=np.float64) ** (self.gamma - 1.0) + 0.0 * np.asarray(e)

    def energy(self, rho, kT):
        return np.asarray(kT, dtype=np.float64) / (self.gamma - 1.0) + 0.0 * np.asarray(rho)

    def sound_speed(self, rho, e):
        return np.sqrt(self.gamma * self.temperature(rho, e))

    def heat_capacity(self, rho, e):
        return np.full(np.broadcast(np.asarray(rho), np.asarray(e)).shape, 1.0 / (self.gamma - 1.0))

    def todict(self) -> dict:
        return {"name": self.name, "K": self.K, "gamma": self.gamma}


@dataclass(frozen=True, eq=False)
class QuadraticEOS:
    """The paper's quadratic-form equation of state (see module docstring).

    Parameters
    ----------
    p, t, e : sequence of 5 floats
        Coefficients of PV/N(dr, de), kT(dr, de) and e(dr, dtau).
    rho_range, e_range : (float, float)
        Region the fit came from; evaluation far outside it (more than half the
        range's width beyond an edge) warns once.  The defaults are the paper's fit's:
        the region where the MD measures its forms to hold, rho in [0.85, 1.15] and
        kT in [0.8, 1.4] (e from the MD's E/N at the corners, 1.02 and 2.37): the MD table
        ``hybrid eos table --rho 0.85:1.15:7 --kT 0.6:1.6:6`` (N = 400) gives PV/N within
        1.6% and kT(rho, E/N) within 0.013 of the paper's forms there, within 4.4% and 0.02
        over kT 0.6-1.6 (tests/test_eos_range.py).  The coupled channel's ghosts visit
        kT 0.6-1.65 (their temperatures sampled from about 20 atoms over a window of 2).
    """

    p: np.ndarray
    t: np.ndarray
    e: np.ndarray
    rho_range: tuple = (0.85, 1.15)
    e_range: tuple = (1.02, 2.37)  # the MD's E/N at (rho, kT) = (0.85, 0.8) and (1.15, 1.4)
    name: str = "quadratic"
    _warned: list = field(default_factory=list, repr=False)

    def __post_init__(self):
        for key in ("p", "t", "e"):
            c = np.asarray(getattr(self, key), dtype=np.float64).ravel()
            if c.size != 5:
                raise ValueError(f"eos.{key}: needs 5 coefficients, got {c.size}")
            object.__setattr__(self, key, c)

    def _check(self, rho, e):
        if self._warned:
            return
        for label, val, (lo, hi) in (("rho", rho, self.rho_range), ("e", e, self.e_range)):
            val = np.asarray(val, dtype=np.float64)
            if e is None and label == "e" or val.size == 0:
                continue
            pad = 0.5 * (hi - lo)
            vmin, vmax = float(np.nanmin(val)), float(np.nanmax(val))
            if vmin < lo - pad or vmax > hi + pad:
                self._warned.append(label)
                warnings.warn(
                    f"{self.name} EOS evaluated at {label} in [{vmin:.4g}, {vmax:.4g}], far outside "
                    f"its fitted range {label} in [{lo:.4g}, {hi:.4g}]", RuntimeWarning, stacklevel=3)
                return

    def pressure(self, rho, e):
        self._check(rho, e)
        rho = np.asarray(rho, dtype=np.float64)
        return rho * _quad(self.p, rho - RHO0, np.asarray(e) - E0)

    def temperature(self, rho, e):
        self._check(rho, e)
        return check_state("kT", _quad(self.t, np.asarray(rho, dtype=np.float64) - RHO0, np.asarray(e) - E0),
                           rho, e)

    def energy(self, rho, kT):
        self._check(rho, None)
        return _quad(self.e, np.asarray(rho, dtype=np.float64) - RHO0, np.asarray(kT) - KT0)

    def sound_speed(self, rho, e):
        """Adiabatic sound speed from :math:`c^2 = P_\\rho + P P_e/\\rho^2`."""
        rho = np.asarray(rho, dtype=np.float64)
        dr, de = rho - RHO0, np.asarray(e) - E0
        g = _quad(self.p, dr, de)
        p_rho = g + rho * _quad_dx(self.p, dr, de)
        p_e = rho * _quad_dy(self.p, dr, de)
        return np.sqrt(check_state("c^2", p_rho + g * p_e / rho, rho, e, strict=False))

    def heat_capacity(self, rho, e):
        r""":math:`c_v = 1/(\partial kT/\partial e)_\rho = 1/(t_2 + t_4\delta\rho)` from the kT fit."""
        dr = np.asarray(rho, dtype=np.float64) - RHO0
        with np.errstate(divide="ignore"):
            return check_state("c_v", 1.0 / (_quad_dy(self.t, dr, np.asarray(e) - E0)), rho, e)

    def todict(self) -> dict:
        return {"name": self.name, "p": self.p.tolist(), "t": self.t.tolist(), "e": self.e.tolist(),
                "rho_range": list(self.rho_range), "e_range": list(self.e_range)}


#: The coefficients printed in section 6 of Hoover & Hoover (energy form read in dtau).
PAPER = QuadraticEOS(p=[5.0, 8.0, 2.5, 9.0, 2.0], t=[1.0, -1.0, 0.7, -0.8, -0.5],
                     e=[1.443, 1.5, 1.5, 2.4, 1.2], name="paper")


@njit(cache=True)
def poly_values(c, off, scl, x):
    r"""``numpy.polynomial.Polynomial(c)`` (lowest power first) at the flat array ``x`` with the same arithmetic,
    so the same numbers bit for bit: the domain map :math:`t = \mathrm{off} + \mathrm{scl}\,x` of
    ``mapdomain``, then ``numpy.polynomial.polynomial.polyval``'s Horner rule from :math:`c_{n-1} + 0\,t`.  One
    compiled pass instead of numpy's pass per coefficient (the SPH calls the EOS several times a step)."""
    n = c.shape[0]
    out = np.empty(x.shape[0])
    for j in range(x.shape[0]):
        t = off + scl * x[j]
        v = c[n - 1] + t * 0.0
        for i in range(2, n + 1):
            v = c[n - i] + v * t
        out[j] = v
    return out


def _poly(poly: np.polynomial.Polynomial):
    """``(coef, off, scl)`` of ``poly`` for :func:`poly_values`."""
    off, scl = np.polynomial.polyutils.mapparms(poly.domain, poly.window)
    return np.ascontiguousarray(poly.coef, dtype=np.float64), float(off), float(scl)


def _at(poly: tuple, x: np.ndarray):
    """:func:`poly_values` of a :func:`_poly` at ``x`` of any shape (a 0-d ``x``: a scalar, as numpy's)."""
    return poly_values(*poly, x.ravel()).reshape(x.shape)[()]


@dataclass(frozen=True, eq=False)
class MieGruneisen:
    r"""Mie-Grueneisen solid: a cold curve plus a thermal part linear in energy,

    .. math::
        P = P_c(\rho) + \Gamma(\rho)\,\rho\,[e - e_c(\rho)],\qquad kT = [e - e_c(\rho)]/c_v,\qquad
        P_c = \rho^2\, de_c/d\rho,

    with the cold (kT = 0 lattice) energy per particle :math:`e_c` a polynomial in
    :math:`x = \rho/\rho_r - 1` (``cold`` lowest power first), the Grueneisen parameter
    :math:`\Gamma(\rho)` a polynomial in :math:`x` too (``gamma``) and a constant :math:`c_v` (per particle, k = 1; 2 for a classical harmonic
    2D crystal).  The pressure of the cold curve follows from its energy, so the law is
    thermodynamically consistent (free energy :math:`e_c + c_v T(1 - \ln T) + c_v T\ln\theta(\rho)`,
    :math:`d\ln\theta/d\ln\rho = \Gamma`).  Adiabatic sound speed

    .. math::
        c^2 = \left.\frac{\partial P}{\partial\rho}\right|_e + \frac{P}{\rho^2}\Gamma\rho,\qquad
        \left.\frac{\partial P}{\partial\rho}\right|_e = P_c' + (\Gamma'\rho + \Gamma)(e - e_c) - \Gamma\rho\, e_c' .

    Tension (P < 0) is allowed; ``c^2 < 0`` (beyond the spinodal) and kT < 0 raise
    :class:`UnphysicalState`; kT = 0 is a valid state (the cold solid).  Built by
    ``hybrid solid props`` (:mod:`hybrid.solid`), fitted over ``rho_range``.
    """

    rho_ref: float
    cold: np.ndarray
    gamma: np.ndarray
    c_v: float = 2.0
    rho_range: tuple = (0.0, np.inf)
    name: str = "mie-grueneisen"

    def __post_init__(self):
        if not (np.isfinite(self.rho_ref) and self.rho_ref > 0):
            raise ValueError(f"eos.rho_ref: must be > 0, got {self.rho_ref}")
        if not (np.isfinite(self.c_v) and self.c_v > 0):
            raise ValueError(f"eos.c_v: must be > 0, got {self.c_v}")
        for key in ("cold", "gamma"):
            c = np.asarray(getattr(self, key), dtype=np.float64).ravel()
            if c.size < 1 or not np.all(np.isfinite(c)):
                raise ValueError(f"eos.{key}: needs finite polynomial coefficients, got {c.tolist()}")
            object.__setattr__(self, key, c)
        # the polynomials and their derivatives, built once (the SPH calls the law every step)
        p, g = np.polynomial.Polynomial(self.cold), np.polynomial.Polynomial(self.gamma)
        object.__setattr__(self, "_polys", tuple(_poly(q) for q in (p, p.deriv(1), p.deriv(2))))
        object.__setattr__(self, "_gammas", tuple(_poly(q) for q in (g, g.deriv(1))))

    def _cold(self, rho):
        """``e_c``, ``de_c/drho`` and ``d2e_c/drho2`` at ``rho``."""
        x = np.asarray(rho, dtype=np.float64) / self.rho_ref - 1.0
        p, d1, d2 = self._polys
        return _at(p, x), _at(d1, x) / self.rho_ref, _at(d2, x) / self.rho_ref ** 2

    def grueneisen(self, rho, derivative: int = 0):
        r""":math:`\Gamma(\rho)` (or its ``derivative``-th derivative in rho)."""
        x = np.asarray(rho, dtype=np.float64) / self.rho_ref - 1.0
        g = self._gammas[derivative] if derivative < 2 else _poly(np.polynomial.Polynomial(self.gamma).deriv(derivative))
        return _at(g, x) / self.rho_ref ** derivative

    def cold_pressure(self, rho):
        rho = np.asarray(rho, dtype=np.float64)
        return rho * rho * self._cold(rho)[1]

    def pressure(self, rho, e):
        rho = np.asarray(rho, dtype=np.float64)
        ec, d1, _ = self._cold(rho)
        return rho * rho * d1 + self.grueneisen(rho) * rho * (np.asarray(e) - ec)

    def temperature(self, rho, e):
        return check_state("kT", (np.asarray(e) - self._cold(rho)[0]) / self.c_v, rho, e, strict=False)

    def energy(self, rho, kT):
        return self._cold(rho)[0] + self.c_v * np.asarray(kT, dtype=np.float64)

    def sound_speed(self, rho, e):
        rho = np.asarray(rho, dtype=np.float64)
        ec, d1, d2 = self._cold(rho)
        g = self.grueneisen(rho)
        eth = np.asarray(e) - ec
        p = rho * rho * d1 + g * rho * eth
        p_rho = 2.0 * rho * d1 + rho * rho * d2 + (self.grueneisen(rho, 1) * rho + g) * eth - g * rho * d1
        return np.sqrt(check_state("c^2", p_rho + p * g / rho, rho, e, strict=False))

    def heat_capacity(self, rho, e):
        return np.full(np.broadcast(np.asarray(rho), np.asarray(e)).shape, float(self.c_v))

    def todict(self) -> dict:
        return {"name": self.name, "rho_ref": self.rho_ref, "cold": self.cold.tolist(),
                "gamma": self.gamma.tolist(), "c_v": self.c_v, "rho_range": list(self.rho_range)}


@dataclass(frozen=True, eq=False)
class LinearEOS:
    r"""Barotropic linear solid, :math:`P = K(\rho/\rho_0 - 1)` whatever the carried ``e`` (valid in tension).

    The bulk modulus at :math:`\rho_0` is :math:`\rho\,dP/d\rho = K`; :math:`c^2 = K/\rho_0`.
    Athermal: kT = 0; ``energy(rho, kT)`` is the stored compression energy
    :math:`e_c = \int P/\rho^2\,d\rho = K[\ln(\rho/\rho_0)/\rho_0 + 1/\rho - 1/\rho_0]`;
    ``c_v = 1`` is nominal (nothing in the dynamics reads it).  The test material of the
    elastic solid (:func:`sph.material.elastic`), with ``K = (C11 + C12)/2``.
    """

    K: float
    rho0: float
    name: str = "linear"

    def __post_init__(self):
        for key in ("K", "rho0"):
            val = getattr(self, key)
            if not (isinstance(val, (int, float)) and np.isfinite(val) and val > 0):
                raise ValueError(f"eos.{key}: must be a finite number > 0, got {val!r}")

    def pressure(self, rho, e):
        return self.K * (np.asarray(rho, dtype=np.float64) / self.rho0 - 1.0) + 0.0 * np.asarray(e)

    def temperature(self, rho, e):
        return 0.0 * np.asarray(rho, dtype=np.float64) + 0.0 * np.asarray(e)

    def energy(self, rho, kT):
        rho = np.asarray(rho, dtype=np.float64)
        return self.K * (np.log(rho / self.rho0) / self.rho0 + 1.0 / rho - 1.0 / self.rho0) + 0.0 * np.asarray(kT)

    def sound_speed(self, rho, e):
        return np.full(np.broadcast(np.asarray(rho), np.asarray(e)).shape, np.sqrt(self.K / self.rho0))

    def heat_capacity(self, rho, e):
        return np.ones(np.broadcast(np.asarray(rho), np.asarray(e)).shape)

    def todict(self) -> dict:
        return {"name": self.name, "K": self.K, "rho0": self.rho0}
