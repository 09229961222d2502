r"""Materials: an equation of state plus a stress law, the one interface of the SPH engine's matter.

A :class:`Material` is what the engine evaluates at every right-hand side (steps 3-6
of the paper's program).  The Cauchy stress of particle ``i`` is

.. math::
    \sigma_i = -P(\rho_i, e_i)\,I + \tau^{visc}_i + S_i,

* :math:`P` (and :math:`kT`, :math:`c`, :math:`c_v`) from the equation of state
  (:mod:`sph.eos`);
* :math:`\tau^{visc}` the Newtonian viscous stress of the transport law
  (:mod:`sph.transport`; the paper's fluid, and a solid's artificial viscosity), in
  the two-step form of :mod:`sph.equations` or the pair form of :mod:`sph.viscosity`;
* :math:`S` the part a :class:`StressLaw` adds from *history variables*: per-particle
  numbers that are part of the flat state ``y`` (:mod:`sph.state`), advanced by the
  same RK4 as positions, velocities and energies, and seen by the Lyapunov tools.

A stress law is a ``stress`` kind (how the history enters :math:`\sigma`), a ``rate``
kind (its time derivative :math:`\dot S = f(S, \langle\nabla v\rangle)`), a parameter
array, and the number of history values per particle.  As with the MD's pair
potentials (:mod:`md.potentials`) the compiled loops dispatch on integer kinds, since
numba cannot cache functions that take other functions as arguments.  Adding a law
means a branch in :func:`history_rate` (and, for a new way of entering the stress, in
:func:`sph.equations.stress_over_rho2`, or a kernel whose tensor it adds, as
:func:`cauchy_born_stress` for the Cauchy-Born law) and a constructor here.  The energy equation
needs nothing new: :func:`sph.equations.momentum_energy` pairs the full
:math:`\sigma/\rho^2` with the motion, so the work :math:`S:\langle\nabla v\rangle/\rho`
enters :math:`\dot e` and :math:`\sum m(v^2/2 + e)` stays conserved.

Laws today:

* :func:`newtonian` -- no history, :math:`S = 0`: the fluid of the paper;
* :func:`relaxation` -- :math:`d \times d` history components, :math:`\sigma = -PI +
  \tau^{visc} + S`, :math:`\dot S = -S/\tau`, so :math:`S(t) = S(0)e^{-t/\tau}`
  exactly (a stress that decays without an elastic source; the test of the history
  machinery, and the layout of a hypoelastic solid, whose rate
  :math:`2\mu(D - \mathrm{tr}D\,I/d) + WS - SW` reads :math:`\langle\nabla v\rangle`);
* :func:`elastic` -- the hypoelastic solid, :math:`\sigma = -P(\rho, e)I + S` with the
  Jaumann rate above (and, by default, the density carried as one more history value);
* :func:`cauchy_born` -- the hyperelastic crystal: the history is the deformation gradient
  :math:`F` (and the density), :math:`\dot F = \langle\nabla v\rangle M^{-1}F`, and the stress
  the Cauchy-Born stress of a bond energy given as data (:func:`cauchy_born_stress`).

History values are stored row-major per particle: ``h[i, a * dim + b]`` is
:math:`S_{ab}`.  Boundary particles keep theirs (rate zero), except under the elastic
law without a :class:`sph.clamp.Clamp`: there a boundary particle is solid held in place,
whose stress and density follow the velocity gradient its moving neighbours give it (with
a stress-free block of held particles the plate of :func:`hybrid.flows.elastic.cantilever`
rang at 0.39 of its frequency at L/H = 5, 0.76 with the evolving stress).  With a clamp
the block is rigid and the solid's velocity is continued through the clamped face
(:mod:`sph.clamp`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

#: Stress kinds: how a law's history enters the stress (:func:`sph.equations.stress_over_rho2`).
STRESS_NONE, STRESS_DEVIATORIC, STRESS_CAUCHY_BORN = 0, 1, 2
#: Rate kinds: the history's time derivative (:func:`history_rate`).
RATE_NONE, RATE_RELAXATION, RATE_JAUMANN, RATE_DEFORMATION = 0, 1, 2, 3
#: Layout of a Cauchy-Born law's parameters (:func:`cauchy_born`): the header, then the bonds
#: (nb, 2) and the bond energy's quintic pieces (n_pieces, 6), flat.
(CB_NB, CB_OMEGA, CB_RHO0, CB_KAPPA, CB_M11, CB_M12, CB_M44, CB_SIGMA0, CB_DC11, CB_DC12, CB_DC66, CB_R0, CB_INV_H,
 CB_NPIECES, CB_HEADER) = range(15)


@njit(cache=True)
def bond_energy(params, r):
    r"""The Cauchy-Born law's bond energy :math:`\phi(r)` and :math:`\phi'(r)` from its quintic pieces
    (:func:`cauchy_born`): piece ``k`` covers :math:`[r_0 + kh, r_0 + (k+1)h]`,
    :math:`\phi = \sum_q c_{kq}t^q`, :math:`t = (r - r_0)/h - k`; zero beyond the last piece (the
    cutoff), NaN below the first (a bond compressed out of the table: the state is lost, not clamped)."""
    nb = int(params[CB_NB])
    npc = int(params[CB_NPIECES])
    u = (r - params[CB_R0]) * params[CB_INV_H]
    if u < 0.0:
        return np.nan, np.nan
    k = int(u)
    if k >= npc:
        return 0.0, 0.0
    t = u - k
    c = CB_HEADER + 2 * nb + 6 * k
    phi = params[c] + t * (params[c + 1] + t * (params[c + 2] + t * (params[c + 3] + t * (params[c + 4]
                                                                                         + t * params[c + 5]))))
    d = params[c + 1] + t * (2.0 * params[c + 2] + t * (3.0 * params[c + 3] + t * (4.0 * params[c + 4]
                                                                                  + t * 5.0 * params[c + 5])))
    return phi, d * params[CB_INV_H]


@njit(cache=True)
def gradient_factor_inverse(params, F):
    r""":math:`M^{-1}` (2 x 2) of the SPH lattice's velocity-gradient factor at deformation ``F``:
    :math:`\langle L\rangle = L M`, :math:`M = \kappa[I + m:e]`, :math:`e = (FF^T - I)/2`, with the cubic
    (square-lattice) response :math:`M_{xx}/\kappa = 1 + m_{11}e_{xx} + m_{12}e_{yy}`, :math:`M_{yy}/\kappa =
    1 + m_{11}e_{yy} + m_{12}e_{xx}`, :math:`M_{xy}/\kappa = 2m_{44}e_{xy}` (:func:`cauchy_born`)."""
    exx = 0.5 * (F[0, 0] * F[0, 0] + F[0, 1] * F[0, 1] - 1.0)
    eyy = 0.5 * (F[1, 0] * F[1, 0] + F[1, 1] * F[1, 1] - 1.0)
    exy = 0.5 * (F[0, 0] * F[1, 0] + F[0, 1] * F[1, 1])
    k, m11, m12 = params[CB_KAPPA], params[CB_M11], params[CB_M12]
    a = k * (1.0 + m11 * exx + m12 * eyy)
    d = k * (1.0 + m11 * eyy + m12 * exx)
    b = k * 2.0 * params[CB_M44] * exy
    inv = 1.0 / (a * d - b * b)
    out = np.empty((2, 2))
    out[0, 0], out[1, 1], out[0, 1], out[1, 0] = d * inv, a * inv, -b * inv, -b * inv
    return out


@njit(cache=True)
def _elastic(params, F):
    r"""``(s00, s01, s11, W)``: the elastic Cauchy stress (2 x 2, symmetric) and the strain energy per
    reference area of :func:`cauchy_born` at ``F``, without the EOS and the gradient factor:
    :math:`W = \Omega_0^{-1}\sum_k\phi(|F\mathbf b_k|) + \sigma_0J + \tfrac12\Delta C_{11}(E_{xx}^2 +
    E_{yy}^2) + \Delta C_{12}E_{xx}E_{yy} + 2\Delta C_{66}E_{xy}^2`, :math:`E = (F^TF - I)/2`, and
    :math:`\sigma = J^{-1}(\partial W/\partial F)F^T`: the bonds' sum, :math:`\sigma_0I`, and
    :math:`J^{-1}FS_QF^T` with :math:`S_Q = \partial W_Q/\partial E`."""
    nb = int(params[CB_NB])
    s00 = s01 = s11 = w = 0.0
    for k in range(nb):
        b0, b1 = params[CB_HEADER + 2 * k], params[CB_HEADER + 2 * k + 1]
        x0, x1 = F[0, 0] * b0 + F[0, 1] * b1, F[1, 0] * b0 + F[1, 1] * b1
        r = np.sqrt(x0 * x0 + x1 * x1)
        phi, dphi = bond_energy(params, r)
        c = dphi / r
        s00 += c * x0 * x0
        s01 += c * x0 * x1
        s11 += c * x1 * x1
        w += phi
    J = F[0, 0] * F[1, 1] - F[0, 1] * F[1, 0]
    inv = 1.0 / (J * params[CB_OMEGA])
    s00, s01, s11, w = s00 * inv, s01 * inv, s11 * inv, w / params[CB_OMEGA]
    sig0, c11, c12, c66 = params[CB_SIGMA0], params[CB_DC11], params[CB_DC12], params[CB_DC66]
    exx = 0.5 * (F[0, 0] * F[0, 0] + F[1, 0] * F[1, 0] - 1.0)
    eyy = 0.5 * (F[0, 1] * F[0, 1] + F[1, 1] * F[1, 1] - 1.0)
    exy = 0.5 * (F[0, 0] * F[0, 1] + F[1, 0] * F[1, 1])
    q00, q11, q01 = c11 * exx + c12 * eyy, c12 * exx + c11 * eyy, 2.0 * c66 * exy
    w += sig0 * J + 0.5 * c11 * (exx * exx + eyy * eyy) + c12 * exx * eyy + 2.0 * c66 * exy * exy
    for a in range(2):  # + J^-1 (F S_Q F^T)_ab
        for b in range(a, 2):
            t = (F[a, 0] * (q00 * F[b, 0] + q01 * F[b, 1]) + F[a, 1] * (q01 * F[b, 0] + q11 * F[b, 1])) / J
            if a == 0 and b == 0:
                s00 += t
            elif a == 0:
                s01 += t
            else:
                s11 += t
    return s00 + sig0, s01, s11 + sig0, w


@njit(cache=True)
def cauchy_born_energy(params, F):
    r"""Strain energy per reference area :math:`W(F)` of :func:`cauchy_born` (2 x 2 ``F``; :func:`_elastic`)."""
    return _elastic(params, F)[3]


@njit(cache=True)
def elastic_energy(params, h, out):
    r"""Overwrite ``out`` (n,) with each particle's elastic energy per mass :math:`W(F_i)/\rho_0`
    (``h[i, :4]`` its :math:`F`): the part of :math:`e` the equation of state does not see."""
    F = np.empty((2, 2))
    for i in range(h.shape[0]):
        F[0, 0], F[0, 1], F[1, 0], F[1, 1] = h[i, 0], h[i, 1], h[i, 2], h[i, 3]
        out[i] = _elastic(params, F)[3] / params[CB_RHO0]


@njit(cache=True)
def cauchy_born_stress(params, h, P, out):
    r"""Overwrite ``out`` (n, 4) with the stress a Cauchy-Born law passes to the pair sums, row-major.

    ``h[i, :4]`` is :math:`F_i`; the material's Cauchy stress is :math:`\sigma = \sigma_{el}(F) - PI`
    with :math:`\sigma_{el} = J^{-1}(\partial W/\partial F)F^T` (:func:`_elastic`; for the bonds alone
    :math:`(J\Omega_0)^{-1}\sum_k \phi'(r_k)\,\mathbf r_k\mathbf r_k^T/r_k`, :math:`\mathbf r_k =
    F\mathbf b_k`) and ``P`` the equation of state's.  The SPH passes :math:`\sigma M` across a plane
    (:func:`gradient_factor_inverse`), so the law hands over :math:`\mathrm{sym}(\sigma M^{-1})`: the
    traction is the material's.
    """
    F = np.empty((2, 2))
    for i in range(h.shape[0]):
        F[0, 0], F[0, 1], F[1, 0], F[1, 1] = h[i, 0], h[i, 1], h[i, 2], h[i, 3]
        s00, s01, s11, _ = _elastic(params, F)
        s00 -= P[i]
        s11 -= P[i]
        Mi = gradient_factor_inverse(params, F)
        t00 = s00 * Mi[0, 0] + s01 * Mi[1, 0]
        t11 = s01 * Mi[0, 1] + s11 * Mi[1, 1]
        t01 = 0.5 * (s00 * Mi[0, 1] + s01 * Mi[1, 1] + Mi[0, 0] * s01 + Mi[0, 1] * s11)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = t00, t01, t01, t11


@njit(cache=True)
def _deformation_rate(params, g, h, out):
    """One particle's ``RATE_DEFORMATION`` (:func:`history_rate`; ``g`` its ``gv``, ``h`` its history)."""
    F = np.empty((2, 2))
    F[0, 0], F[0, 1], F[1, 0], F[1, 1] = h[0], h[1], h[2], h[3]
    Mi = gradient_factor_inverse(params, F)
    L = np.empty((2, 2))  # <L> M^-1, <L>_ab = g[b, a]
    for a in range(2):
        for b in range(2):
            L[a, b] = g[0, a] * Mi[0, b] + g[1, a] * Mi[1, b]
    for a in range(2):
        for b in range(2):
            out[2 * a + b] = L[a, 0] * F[0, b] + L[a, 1] * F[1, b]
    if h.shape[0] > 4:
        out[4] = -h[4] * (L[0, 0] + L[1, 1])


@njit(cache=True)
def history_rate(rate, params, gv, h, held, out):
    r"""Overwrite ``out`` (n, n_history) with :math:`\dot h` of rate kind ``rate`` (cell order).

    ``gv[i, a, b]`` is :math:`\partial v_b/\partial x_a` (the transpose of
    :math:`L_{ab} = \partial v_a/\partial x_b`), ``h`` the history values,
    ``held`` the particles whose history is held (rate zero; the engine holds the boundary
    particles' except an elastic law's without a clamp, module docstring).

    * ``RATE_RELAXATION``: :math:`\dot h = -h/\tau`, ``params = (tau,)``.
    * ``RATE_DEFORMATION``: :math:`\dot F = \langle L\rangle M^{-1}(F) F`,
      :math:`\dot\rho = -\rho\,\mathrm{tr}(\langle L\rangle M^{-1})` (:func:`cauchy_born`),
      ``params`` the law's.
    * ``RATE_JAUMANN``: :math:`\dot S = 2\mu(D - \mathrm{tr}D\,I/d) + WS - SW`,
      :math:`D = (L + L^T)/2`, :math:`W = (L - L^T)/2`, :math:`L_{ab} = ` ``gv[i, b, a]``,
      ``params = (mu,)``; with a carried density (``h[i, d d]``, the law's
      ``density = 'continuity'``) also :math:`\dot\rho = -\rho\,\mathrm{tr}L`.
    """
    n, nh = h.shape
    dim = gv.shape[1]
    for i in range(n):
        for k in range(nh):
            out[i, k] = 0.0
        if held[i]:
            continue
        if rate == RATE_RELAXATION:
            inv_tau = 1.0 / params[0]
            for k in range(nh):
                out[i, k] = -h[i, k] * inv_tau
        elif rate == RATE_JAUMANN:
            two_mu = 2.0 * params[0]
            tr = 0.0
            for a in range(dim):
                tr += gv[i, a, a]
            for a in range(dim):
                for b in range(dim):
                    r = two_mu * 0.5 * (gv[i, b, a] + gv[i, a, b])
                    if a == b:
                        r -= two_mu * tr / dim
                    for c in range(dim):  # W_ac S_cb - S_ac W_cb, W_ac = (gv[c, a] - gv[a, c]) / 2
                        r += (0.5 * (gv[i, c, a] - gv[i, a, c]) * h[i, c * dim + b]
                              - h[i, a * dim + c] * 0.5 * (gv[i, b, c] - gv[i, c, b]))
                    out[i, a * dim + b] = r
            if nh > dim * dim:  # the carried density: d(rho)/dt = -rho tr(L)
                out[i, dim * dim] = -h[i, dim * dim] * tr
        elif rate == RATE_DEFORMATION:
            _deformation_rate(params, gv[i], h[i], out[i])


@dataclass(frozen=True, eq=False)
class StressLaw:
    """A stress law: kinds for the compiled loops, parameters, and its history layout.

    Build one with a constructor (:func:`newtonian`, :func:`relaxation`), not directly.

    Parameters
    ----------
    name : str
    stress, rate : int
        Kinds of :func:`sph.equations.stress_over_rho2` and :func:`history_rate`.
    params : ndarray
        Parameters of the rate kernel.
    history : bool
        Whether the law carries a :math:`d \\times d` tensor per particle.
    needs_gradient : bool
        Whether the rate reads :math:`\\langle\\nabla v\\rangle`.
    shear_modulus : float
        :math:`\\mu` of an elastic law (0 otherwise): the stable step's wave speed
        :math:`c_l^2 = c^2 + 2(1 - 1/d)\\mu/\\rho` (:meth:`sph.SPHSystem.stable_step`).
    artificial_stress : tuple
        ``(epsilon, n, spacing)`` of Monaghan's artificial stress
        (:func:`sph.equations.solid_pair_terms`); ``epsilon = 0``: none.
    artificial_viscosity : tuple
        ``(alpha, beta)`` of Monaghan's artificial viscosity; ``(0, 0)``: none.
    artificial_stress_share : str
        'kept' (Monaghan's form: the artificial stress carries its share :math:`k` of a tension's traction,
        so the solid passes :math:`1 - \\epsilon k` of it) or 'returned': the pair sums take each tensile
        principal stress over :math:`1 - \\epsilon k` (:func:`sph.equations.artificial_stress_share`), so a
        uniformly strained solid passes its law's traction whole and the anti-clumping stays.
    density : str
        'summation' (the engine's :math:`\\rho_i = \\sum_j m_j w_{ij}`) or 'continuity':
        the law carries :math:`\\rho` as one more history value, ``h[i, d d]``, with
        :math:`\\dot\\rho = -\\rho\\,\\mathrm{tr}\\langle\\nabla v\\rangle`, and the engine
        uses it in place of the summation density (a free surface keeps its density).
    corrected : bool
        Bonet and Lok's corrected kernel gradients (:mod:`sph.correction`): the velocity
        gradient exact for linear fields and angular momentum conserved.
    """

    name: str
    stress: int = STRESS_NONE
    rate: int = RATE_NONE
    params: np.ndarray = field(default_factory=lambda: np.zeros(0))
    history: bool = False
    needs_gradient: bool = False
    shear_modulus: float = 0.0
    artificial_stress: tuple = (0.0, 4.0, 0.0)
    artificial_viscosity: tuple = (0.0, 0.0)
    artificial_stress_share: str = "kept"
    density: str = "summation"
    corrected: bool = False
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "params", np.asarray(self.params, dtype=np.float64).ravel())

    @property
    def pair_terms(self) -> bool:
        """Whether the law adds artificial stress or viscosity pair terms."""
        return self.artificial_stress[0] > 0 or any(a > 0 for a in self.artificial_viscosity)

    def n_history(self, dim: int) -> int:
        """History values per particle in ``dim`` dimensions (0, ``dim * dim``, or one more with a carried density)."""
        return (dim * dim if self.history else 0) + (self.density == "continuity")

    def initial_history(self, n: int, dim: int, rho=None) -> np.ndarray:
        """The history of an unstressed material, shape (n, n_history): zeros (and ``rho``, the
        initial density, scalar or (n,), where the law carries the density)."""
        h = np.zeros((n, self.n_history(dim)))
        if self.rate == RATE_DEFORMATION:  # the history is F: the identity
            h[:, :dim * dim] = np.eye(dim).ravel()
        if self.density == "continuity":
            if rho is None or not np.all(np.isfinite(rho) & (np.asarray(rho) > 0)):
                raise ValueError(f"rho: the law '{self.name}' carries the density; give the initial "
                                 f"density (> 0), got {rho!r}")
            h[:, dim * dim] = rho
        return h

    def todict(self) -> dict:
        return {"law": self.name, **self.meta}


def newtonian() -> StressLaw:
    """No history: :math:`\\sigma = -PI + \\tau^{visc}` (the paper's fluid)."""
    return StressLaw("newtonian")


def relaxation(tau: float) -> StressLaw:
    r""":math:`\sigma = -PI + \tau^{visc} + S`, :math:`\dot S = -S/\tau` (module docstring)."""
    if not (isinstance(tau, (int, float)) and np.isfinite(tau) and tau > 0):
        raise ValueError(f"tau: must be a finite number > 0, got {tau!r}")
    return StressLaw("relaxation", STRESS_DEVIATORIC, RATE_RELAXATION, np.array([float(tau)]),
                     history=True, meta={"tau": float(tau)})


def _number(name, value, low, strict=True):
    ok = isinstance(value, (int, float)) and np.isfinite(value) and (value > low if strict else value >= low)
    if not ok:
        raise ValueError(f"{name}: must be a finite number {'>' if strict else '>='} {low}, got {value!r}")
    return float(value)


def _solid_numbers(artificial_stress, exponent, spacing, alpha, beta) -> tuple:
    """The checked numbers every solid law shares: Monaghan's artificial stress (epsilon, exponent and
    the initial spacing it needs when epsilon > 0, else 0) and the artificial viscosity's alpha, beta."""
    eps = _number("artificial_stress", artificial_stress, 0.0, strict=False)
    n = _number("exponent", exponent, 0.0)
    dp = 0.0
    if eps > 0:
        if spacing is None:
            raise ValueError("spacing: the artificial stress needs the initial particle spacing (> 0), got None")
        dp = _number("spacing", spacing, 0.0)
    return eps, n, dp, _number("alpha", alpha, 0.0, strict=False), _number("beta", beta, 0.0, strict=False)


#: How the artificial stress's share of a tension is handled (:class:`StressLaw`).
SHARES = ("kept", "returned")


def _share(share, eps) -> str:
    """The checked ``artificial_stress_share``: one of :data:`SHARES`; 'returned' needs epsilon < 1 (the
    share given back is at most that of :math:`k = 1`, :math:`1/(1 - \\epsilon)` times the stress)."""
    if share not in SHARES:
        raise ValueError(f"artificial_stress_share: must be 'kept' or 'returned', got {share!r}")
    if share == "returned" and not eps < 1.0:
        raise ValueError(f"artificial_stress: must be < 1 with artificial_stress_share 'returned', got {eps!r}")
    return share


def elastic(mu: float, artificial_stress: float = 0.0, exponent: float = 4.0, spacing: float | None = None,
            alpha: float = 0.0, beta: float = 0.0, density: str = "continuity", corrected: bool = False,
            artificial_stress_share: str = "kept") -> StressLaw:
    r"""Hypoelastic solid with the Jaumann rate (Libersky and Petschek 1991; Gray, Monaghan and Swift 2001).

    :math:`\sigma = -P(\rho, e)I + S`, :math:`\dot S = 2\mu(D - \mathrm{tr}D\,I/d) + WS - SW`
    (:func:`history_rate`); the pressure comes from the material's equation of state,
    which must hold in tension (:class:`sph.eos.MieGruneisen`, :class:`sph.eos.LinearEOS`).
    From the MD's 2D constants: ``mu = C66``, the EOS's bulk modulus
    :math:`K_2 = (C_{11} + C_{12})/2`, so that :math:`c_l^2 = (K_2 + \mu)/\rho = C_{11}/\rho`.

    ``artificial_stress`` (Monaghan's :math:`\epsilon`, typically 0.3), ``exponent``
    (:math:`n`, 4) and ``spacing`` (the initial particle spacing :math:`\Delta p`) switch
    on the artificial stress against the tensile instability; ``alpha``, ``beta``
    Monaghan's artificial viscosity (:func:`sph.equations.solid_pair_terms`).
    ``artificial_stress_share`` 'kept' (default, Monaghan's form) or 'returned' (:class:`StressLaw`).
    ``density`` 'continuity' (default) carries :math:`\rho` in the history
    (:class:`StressLaw`): the summation density of a free surface's particles lacks the
    missing neighbours' share, and in a solid, whose EOS holds in tension, that deficit
    is a tension that pulls the surface in; 'summation' for periodic bodies.
    ``corrected`` uses Bonet and Lok's corrected kernel gradients (:mod:`sph.correction`):
    angular momentum conserved to round-off and rigid rotations strain-free, but a bending
    plate rings 20 % low at 4 particles across (its surface strain is the one at the centre
    of the surface particles' one-sided neighbourhood), so off by default.
    """
    mu = _number("mu", mu, 0.0)
    eps, n, dp, alpha, beta = _solid_numbers(artificial_stress, exponent, spacing, alpha, beta)
    share = _share(artificial_stress_share, eps)
    if density not in ("summation", "continuity"):
        raise ValueError(f"density: must be 'summation' or 'continuity', got {density!r}")
    if not isinstance(corrected, bool):
        raise ValueError(f"corrected: must be True or False, got {corrected!r}")
    meta = {"mu": mu, "artificial_stress": eps, "exponent": n, "spacing": dp, "alpha": alpha, "beta": beta,
            "density": density, "corrected": corrected, "artificial_stress_share": share}
    return StressLaw("elastic", STRESS_DEVIATORIC, RATE_JAUMANN, np.array([mu]), history=True,
                     needs_gradient=True, shear_modulus=mu, artificial_stress=(eps, n, dp),
                     artificial_viscosity=(alpha, beta), artificial_stress_share=share, density=density,
                     corrected=corrected, meta=meta)


def cauchy_born(bonds, table, omega: float, r0: float, table_step: float, gradient_factor=(1.0, 0.0, 0.0, 0.0),
                rho0: float | None = None, sigma0: float = 0.0, correction=(0.0, 0.0, 0.0),
                artificial_stress: float = 0.0, exponent: float = 4.0, spacing: float | None = None,
                alpha: float = 0.0, beta: float = 0.0, artificial_stress_share: str = "kept") -> StressLaw:
    r"""Hyperelastic crystal (Cauchy-Born): the stress of a lattice of bonds strained with the continuum, 2D.

    The strain energy per reference area of a lattice whose atoms interact with the pair energy
    :math:`\phi` is :math:`W(F) = \Omega_0^{-1}\sum_k\phi(|F\mathbf b_k|)`, the sum over the bonds
    ``bonds`` (nb, 2) of one atom that lie within the cutoff, each pair once (one of
    :math:`\pm\mathbf b`), :math:`\Omega_0` = ``omega`` the area per atom.  The Cauchy stress
    :math:`\sigma = J^{-1}(\partial W/\partial F)F^T` (:func:`cauchy_born_stress`) of a homogeneously
    strained crystal is then exact at kT = 0 to all orders in the strain (with a strain-independent
    set of bonds inside the cutoff).  Two terms keep a crystal's measured constants at kT > 0: a constant
    stress ``sigma0`` (:math:`W \mathrel{+}= \sigma_0J`) and a quadratic ``correction``
    :math:`(\Delta C_{11}, \Delta C_{12}, \Delta C_{66})` in the Green strain (:func:`_elastic`).
    The equation of state's pressure is added, :math:`\sigma = \sigma_{el}(F) - P(\rho, e_{th})I`,
    and it reads the energy the bonds do not hold, :math:`e_{th} = e - W(F)/\rho_0`
    (:func:`elastic_energy`; ``rho0`` the reference mass density, default :math:`1/\Omega_0`, unit
    mass), so give it an EOS of the thermal part alone (zero at kT = 0; ``fields().e`` is then
    :math:`e_{th}`).  The history is :math:`F` (row-major) and the density, advanced by
    :math:`\dot F = \langle L\rangle M^{-1}F`, :math:`\dot\rho = -\rho\,\mathrm{tr}(\langle L\rangle M^{-1})`,
    so that :math:`\rho = \rho_0/\det F`.

    ``table`` (n_pieces, 6): :math:`\phi` as quintic pieces on :math:`[r_0, r_0 + n h]`, ``r0``,
    ``table_step`` h (:func:`bond_energy`); zero beyond (the cutoff), a bond shorter than ``r0`` makes
    the stress NaN.  ``gradient_factor`` :math:`(\kappa, m_{11}, m_{12}, m_{44})`: the SPH lattice's
    velocity-gradient factor and its first-order response to the strain
    (:func:`gradient_factor_inverse`; the SPH measures :math:`\langle L\rangle = LM` and passes
    :math:`\sigma M` across a plane on a regular lattice, and the law undoes both, so that :math:`F` is
    the body's and the traction the crystal's; (1, 0, 0, 0): none).  The energy equation needs nothing
    new: the work :math:`\sigma:\langle L\rangle/\rho` of :func:`sph.equations.momentum_energy` is
    :math:`\dot W/\rho_0` (to the symmetrisation of :math:`\sigma M^{-1}`) and
    :math:`\sum m(v^2/2 + e)` is conserved pair by pair.  ``artificial_stress``, ``exponent``,
    ``spacing``, ``alpha``, ``beta``, ``artificial_stress_share`` as :func:`elastic` (with 'returned' the
    tension the SPH passes is the law's times its gradient factor, as without the artificial stress).
    ``shear_modulus`` (the stable step's wave speed) is the law's own :math:`C_{66}` at :math:`F = I`.
    """
    bonds = np.asarray(bonds, dtype=np.float64)
    table = np.asarray(table, dtype=np.float64)
    if bonds.ndim != 2 or bonds.shape[1] != 2 or bonds.shape[0] < 1 or not np.all(np.isfinite(bonds)):
        raise ValueError(f"bonds: must be a finite (nb >= 1, 2) array of 2D bond vectors, got shape {bonds.shape}")
    if table.ndim != 2 or table.shape[1] != 6 or table.shape[0] < 1 or not np.all(np.isfinite(table)):
        raise ValueError(f"table: must be a finite (n_pieces >= 1, 6) array of quintic coefficients, got shape "
                         f"{table.shape}")
    omega = _number("omega", omega, 0.0)
    r0 = _number("r0", r0, 0.0)
    step = _number("table_step", table_step, 0.0)
    g = tuple(gradient_factor)
    if len(g) != 4 or not all(isinstance(x, (int, float)) and np.isfinite(x) for x in g) or not g[0] > 0:
        raise ValueError(f"gradient_factor: must be (kappa > 0, m11, m12, m44), finite, got {gradient_factor!r}")
    lengths = np.hypot(bonds[:, 0], bonds[:, 1])
    if lengths.min() <= r0:
        raise ValueError(f"r0: the table must start below the shortest bond ({lengths.min():g}), got {r0:g}")
    rho0 = 1.0 / omega if rho0 is None else _number("rho0", rho0, 0.0)
    sigma0 = _number("sigma0", sigma0, -np.inf)
    dc = tuple(correction)
    if len(dc) != 3 or not all(isinstance(x, (int, float)) and np.isfinite(x) for x in dc):
        raise ValueError(f"correction: must be three finite numbers (dC11, dC12, dC66), got {correction!r}")
    params = np.concatenate([[bonds.shape[0], omega, rho0, *map(float, g), sigma0, *map(float, dc), r0, 1.0 / step,
                              table.shape[0]], bonds.ravel(), table.ravel()])
    d = 1e-6  # the law's own C66 (the stable step's wave speed), a central difference in the shear
    s = np.empty((2, 4))
    cauchy_born_stress(params, np.array([[1.0, d, 0.0, 1.0], [1.0, -d, 0.0, 1.0]]), np.zeros(2), s)
    mu = float(params[CB_KAPPA] * (s[0, 1] - s[1, 1]) / (2.0 * d))
    if not (np.isfinite(mu) and mu > 0):
        raise ValueError(f"table: the bonds give no shear stiffness at F = I (C66 = {mu:g}); check bonds and table")
    eps, n, dp, alpha, beta = _solid_numbers(artificial_stress, exponent, spacing, alpha, beta)
    share = _share(artificial_stress_share, eps)
    meta = {"bonds": bonds.tolist(), "omega": omega, "rho0": rho0, "sigma0": sigma0,
            "correction": list(map(float, dc)), "r0": r0, "table_step": step, "pieces": int(table.shape[0]),
            "gradient_factor": list(map(float, g)), "C66": mu, "artificial_stress": eps, "exponent": n,
            "spacing": dp, "alpha": alpha, "beta": beta, "artificial_stress_share": share}
    return StressLaw("cauchy-born", STRESS_CAUCHY_BORN, RATE_DEFORMATION, params, history=True,
                     needs_gradient=True, shear_modulus=mu, artificial_stress=(eps, n, dp),
                     artificial_viscosity=(alpha, beta), artificial_stress_share=share, density="continuity",
                     meta=meta)


#: What every equation of state must provide (:mod:`sph.eos`).
EOS_METHODS = ("pressure", "temperature", "energy", "sound_speed", "heat_capacity")


@dataclass(frozen=True, eq=False)
class Material:
    """An equation of state plus a stress law (module docstring).

    Parameters
    ----------
    eos : object
        Equation of state with the :mod:`sph.eos` interface.
    law : StressLaw
        Default :func:`newtonian`.
    """

    eos: object
    law: StressLaw = field(default_factory=newtonian)

    def __post_init__(self):
        for attr in EOS_METHODS:
            if not callable(getattr(self.eos, attr, None)):
                raise ValueError(f"eos: must provide {attr}(rho, e) (see sph.eos), "
                                 f"got {type(self.eos).__name__}")
        if not isinstance(self.law, StressLaw):
            raise ValueError(f"law: must be a StressLaw (see sph.material), got {type(self.law).__name__}")

    def n_history(self, dim: int) -> int:
        return self.law.n_history(dim)

    def todict(self) -> dict:
        return {"eos": self.eos.todict(), "law": self.law.todict()}
