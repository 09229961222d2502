r"""The crystal's Cauchy-Born law for the SPH solid: its data built from the MD potential.

:func:`sph.material.cauchy_born` is generic (bond vectors, a tabulated bond energy, the SPH
lattice's gradient factor); this module fills it in for a pair potential on the triangular
crystal of :mod:`md.elastic` (rows along x, as in :class:`coupling.solid_band.SolidBand`):

* :func:`bonds` -- every lattice vector of one atom, each pair once, out to 1.5 cutoffs (bonds
  beyond the cutoff carry zero energy until a strain brings them in);
* :func:`bond_table` -- :math:`\phi` as quintic Hermite pieces from :math:`\phi`, :math:`\phi'`
  (the potential's own evaluation) and :math:`\phi''` (a fourth-order one-sided difference of
  :math:`\phi'` inside each piece, so that a kink of the spline at a node is not smeared); the
  interpolated :math:`\phi'` is the potential's to about 1e-12;
* :func:`gradient_response` -- the SPH lattice's velocity-gradient factor :math:`M` at the centre of a
  square block of the band's spacing, measured with the engine (:meth:`sph.system.SPHSystem.fields`)
  under small strains: :math:`\kappa` and its first-order response :math:`(m_{11}, m_{12}, m_{44})`;
* :func:`crystal_law` -- the law (at kT > 0 quasi-harmonic: the bonds of the expanded lattice, the
  measured isothermal constants kept by a quadratic correction); :class:`ThermalPart` -- the pressure
  the bonds do not carry.

For the Holian-Ravelo spline (nearest neighbours only inside :math:`r_c`) :math:`W(F) =
\Omega_0^{-1}\sum_{k=1}^3\phi(|F\mathbf b_k|)` is the crystal's strain energy at kT = 0 exactly, to
all orders; for plain Lennard-Jones the further shells inside the cutoff enter the same sum.

Why :math:`M` matters: at dr = 2 spacings the SPH's pair sums give :math:`\langle L\rangle = LM`
and pass :math:`\sigma M` across a plane with :math:`M = 1.0122(1 + 0.040\varepsilon_{yy})` under a
uniaxial strain; without the law undoing it the traction of a strained band differs from the
crystal's at second order by :math:`0.040 C_{11}\varepsilon^2` (5e-6 of :math:`\sigma` at
:math:`\varepsilon = 10^{-4}`, five times the patch test's goal).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from md.potentials import PairPotential
from sph.eos import LinearEOS
from sph.material import StressLaw, cauchy_born, cauchy_born_stress, elastic
from sph.state import SPHState
from sph.system import SPHParams, SPHSystem


def bonds(potential: PairPotential, a: float, reach: float = 1.5) -> np.ndarray:
    """Lattice vectors (nb, 2) of the triangular crystal of lattice constant ``a`` (rows along x) out to
    ``reach`` cutoffs, one of each pair :math:`\\pm\\mathbf b` (y > 0, or y = 0 and x > 0)."""
    n = int(math.ceil(reach * potential.r_cut / a)) + 1
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="xy")
    b = np.column_stack([(a * (i + 0.5 * j)).ravel(), (a * math.sqrt(3.0) / 2.0 * j).ravel()])
    r = np.hypot(b[:, 0], b[:, 1])
    half = (b[:, 1] > 1e-12) | ((np.abs(b[:, 1]) <= 1e-12) & (b[:, 0] > 0))
    return b[half & (r < reach * potential.r_cut)]


def bond_table(potential: PairPotential, r0: float, step: float) -> np.ndarray:
    r"""Quintic Hermite pieces (n, 6) of :math:`\phi` on :math:`[r_0, r_c]` (the last piece ends at or past
    :math:`r_c`, where the potential is zero) in the layout of :func:`sph.material.bond_energy`."""
    n = int(math.ceil((potential.r_cut - r0) / step))
    left = r0 + step * np.arange(n)
    right = left + step

    def dphi(r):
        return -potential(r)[1]

    def one_sided(r, sign):  # phi'' from inside the piece, fourth order: (-25, 48, -36, 16, -3) / 12
        d = 0.2 * step * sign
        f = [dphi(r + k * d) for k in range(5)]
        return (-25.0 * f[0] + 48.0 * f[1] - 36.0 * f[2] + 16.0 * f[3] - 3.0 * f[4]) / (12.0 * d)

    # values at each end seen from inside the piece (a node at a kink keeps both sides)
    p0, p1 = potential(left)[0], potential(np.minimum(right, potential.r_cut * (1 - 1e-15)))[0]
    p1 = np.where(right >= potential.r_cut, 0.0, p1)
    d0, d1 = dphi(left) * step, np.where(right >= potential.r_cut, 0.0, dphi(np.minimum(right, potential.r_cut)))
    d1 = d1 * step
    s0 = one_sided(left, 1.0) * step ** 2
    s1 = np.where(right >= potential.r_cut, 0.0, one_sided(np.minimum(right, potential.r_cut), -1.0)) * step ** 2
    dp = p1 - p0
    return np.column_stack([p0, d0, 0.5 * s0,
                            10.0 * dp - 6.0 * d0 - 4.0 * d1 - 1.5 * s0 + 0.5 * s1,
                            -15.0 * dp + 8.0 * d0 + 7.0 * d1 + 1.5 * s0 - s1,
                            6.0 * dp - 3.0 * d0 - 3.0 * d1 - 0.5 * s0 + 0.5 * s1])


def _gradient_factor_matrix(kernel: WeightFunction, spacing: float, rho: float, F: np.ndarray) -> np.ndarray:
    r""":math:`M` (2 x 2) at the centre of a square block of ``spacing`` strained by ``F``: the engine's
    :math:`\langle\partial v_b/\partial x_a\rangle = M_{ac}\partial v_b/\partial x_c` for linear fields."""
    n = 4 * int(math.ceil(kernel.dr / spacing)) + 4
    x = (np.stack(np.meshgrid(np.arange(n), np.arange(n), indexing="xy"), -1).reshape(-1, 2) + 0.5) * spacing
    c = int(np.argmin(((x - 0.5 * n * spacing) ** 2).sum(axis=1)))
    x = x[c] + (x - x[c]) @ np.asarray(F).T + 2.0 * kernel.dr
    law = elastic(1.0)
    st = SPHState(x, 0.0, 0.0, rho * spacing ** 2, Box([n * spacing + 4.0 * kernel.dr] * 2, periodic=[False, False]),
                  h=law.initial_history(n * n, 2, rho))
    sys = SPHSystem(st, SPHParams(kernel, LinearEOS(1.0, rho), law=law))
    M = np.empty((2, 2))
    for k in range(2):  # v_y = x_k: grad_v[:, a, 1] = M[a, k]
        st.v[:, :] = 0.0
        st.v[:, 1] = x[:, k] - x[c, k]
        M[:, k] = sys.fields(st.pack()).grad_v[c, :, 1]
    return M


def gradient_response(kernel: WeightFunction, spacing: float, rho: float, delta: float = 1e-4) -> tuple:
    r"""The SPH lattice's gradient factor :math:`(\kappa, m_{11}, m_{12}, m_{44})` of
    :func:`sph.material.gradient_factor_inverse`, by central differences of :func:`_gradient_factor_matrix`
    under :math:`\varepsilon_{yy} = \pm\delta` and a simple shear :math:`\pm\delta`."""
    kap = float(_gradient_factor_matrix(kernel, spacing, rho, np.eye(2))[1, 1])
    up, dn = (_gradient_factor_matrix(kernel, spacing, rho, np.diag([1.0, 1.0 + s * delta])) for s in (1, -1))
    m11 = (up[1, 1] - dn[1, 1]) / (2.0 * delta * kap)
    m12 = (up[0, 0] - dn[0, 0]) / (2.0 * delta * kap)
    sp, sn = (_gradient_factor_matrix(kernel, spacing, rho, np.array([[1.0, s * delta], [0.0, 1.0]])) for s in (1, -1))
    m44 = (sp[0, 1] - sn[0, 1]) / (2.0 * delta * kap)
    return kap, float(m11), float(m12), float(m44)


def crystal_law(potential: PairPotential, rho: float, gradient_factor=(1.0, 0.0, 0.0, 0.0), step: float = 5e-4,
                constants=None, eos=None, kT: float = 0.0, **options) -> StressLaw:
    r""":func:`sph.material.cauchy_born` of ``potential``'s triangular crystal at number density ``rho``
    (m = 1; the table from 0.75 of the nearest-neighbour distance to the cutoff); ``options`` go to it.

    At kT = 0 (``constants`` None) the bonds alone: the crystal at zero pressure, its constants the
    lattice sums' to every order.  At kT > 0 ``rho`` is the crystal's zero-pressure density there (the
    lattice expanded by :math:`\lambda = a_{kT}/a_0`, the bonds :math:`\lambda\mathbf b_k`: a
    quasi-harmonic Cauchy-Born law), ``eos`` the :class:`ThermalPart` of its Mie-Grueneisen law, and
    ``constants`` ``(C11, C12, C66)`` its isothermal constants (``hybrid solid props``): the free
    energy per reference area is :math:`W(F) - \rho_0c_vT\ln\theta(\rho)`-like through the EOS, the
    stress :math:`\sigma_{el}(F) - P_{th}(\rho, e_{th})I`.  ``sigma0`` makes the reference
    unstressed, :math:`\sigma_{CB}(I) + \sigma_0 = P_{th}(\rho_0, e_{th}(kT))`, and the quadratic
    correction makes the isothermal small-strain tangent (:math:`e_{th}` fixed: :math:`T` fixed for
    Mie-Grueneisen) equal ``constants``; the bonds carry the nonlinearity, the EOS the thermal
    pressure (and, through :math:`e_{th}`, the adiabatic stiffening of the waves)."""
    a = math.sqrt(2.0 / (math.sqrt(3.0) * rho))
    r0 = 0.75 * a
    args = (bonds(potential, a), bond_table(potential, r0, step), 1.0 / rho, r0, step)
    law = cauchy_born(*args, gradient_factor=gradient_factor, **options)
    if constants is None:
        return law
    if eos is None or not kT > 0:
        raise ValueError(f"constants: the crystal's constants at kT > 0 need its eos (ThermalPart) and kT > 0, "
                         f"got eos {eos!r}, kT {kT!r}")
    e_th = float(eos.energy(rho, kT))

    def stress(law, F):  # the material's Cauchy stress at F on the isotherm, without the gradient factor
        out = np.empty((1, 4))
        P = np.atleast_1d(np.asarray(eos.pressure(rho / np.linalg.det(F), e_th), dtype=np.float64))
        cauchy_born_stress(law.params, np.asarray(F, dtype=np.float64).reshape(1, 4), P, out)
        return out[0].reshape(2, 2) * gradient_factor[0]

    sigma0 = -stress(law, np.eye(2))[0, 0]  # (M = kappa I at F = I)
    law = cauchy_born(*args, gradient_factor=gradient_factor, sigma0=sigma0, **options)
    d = 1e-6
    up, dn = stress(law, np.diag([1.0, 1.0 + d])), stress(law, np.diag([1.0, 1.0 - d]))
    sp, sn = stress(law, np.array([[1.0, d], [0.0, 1.0]])), stress(law, np.array([[1.0, -d], [0.0, 1.0]]))
    own = ((up[1, 1] - dn[1, 1]) / (2 * d), (up[0, 0] - dn[0, 0]) / (2 * d), (sp[0, 1] - sn[0, 1]) / (2 * d))
    correction = tuple(float(c - o) for c, o in zip(constants, own))
    return cauchy_born(*args, gradient_factor=gradient_factor, sigma0=sigma0, correction=correction, **options)


@dataclass(frozen=True, eq=False)
class ThermalPart:
    r"""The thermal part of an equation of state, for a Cauchy-Born law whose bonds carry the rest:
    :math:`P_{th}(\rho, e_{th}) = P(\rho, e_c + e_{th}) - P(\rho, e_c)`, :math:`e_c(\rho)` = ``eos.energy(rho, 0)``
    (Mie-Grueneisen: :math:`\Gamma\rho e_{th}`; the athermal :class:`sph.eos.LinearEOS`: zero).  It reads
    :math:`e_{th} = e - W(F)/\rho_0` (:func:`sph.material.elastic_energy`); temperature, heat capacity
    and sound speed (the stable step's and the artificial viscosity's bulk part) are ``eos``'s at
    :math:`e_c + e_{th}`, ``energy(rho, kT)`` the thermal energy :math:`e(\rho, kT) - e_c(\rho)`."""

    eos: object

    @property
    def name(self) -> str:
        return f"thermal part of {getattr(self.eos, 'name', type(self.eos).__name__)}"

    def _cold(self, rho):
        return np.asarray(self.eos.energy(rho, 0.0 * np.asarray(rho)), dtype=np.float64)

    def pressure(self, rho, e):
        ec = self._cold(rho)
        return (np.asarray(self.eos.pressure(rho, ec + e), dtype=np.float64)
                - np.asarray(self.eos.pressure(rho, ec), dtype=np.float64))

    def temperature(self, rho, e):
        return self.eos.temperature(rho, self._cold(rho) + e)

    def energy(self, rho, kT):
        return np.asarray(self.eos.energy(rho, kT), dtype=np.float64) - self._cold(rho)

    def heat_capacity(self, rho, e):
        return self.eos.heat_capacity(rho, self._cold(rho) + e)

    def sound_speed(self, rho, e):
        return self.eos.sound_speed(rho, self._cold(rho) + e)

    def todict(self) -> dict:
        return {"name": self.name, "eos": self.eos.todict()}
