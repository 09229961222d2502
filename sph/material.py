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
:func:`sph.equations.stress_over_rho2`) and a constructor here.  The energy equation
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
  Jaumann rate above (and, by default, the density carried as one more history value).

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
STRESS_NONE, STRESS_DEVIATORIC = 0, 1
#: Rate kinds: the history's time derivative (:func:`history_rate`).
RATE_NONE, RATE_RELAXATION, RATE_JAUMANN = 0, 1, 2


@njit(cache=True)
def history_rate(rate, params, gv, h, held, out):
    r"""Overwrite ``out`` (n, n_history) with :math:`\dot h` of rate kind ``rate`` (cell order).

    ``gv[i, a, b]`` is :math:`\partial v_b/\partial x_a` (the transpose of
    :math:`L_{ab} = \partial v_a/\partial x_b`), ``h`` the history values,
    ``held`` the particles whose history is held (rate zero; the engine holds the boundary
    particles' except an elastic law's without a clamp, module docstring).

    * ``RATE_RELAXATION``: :math:`\dot h = -h/\tau`, ``params = (tau,)``.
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


def elastic(mu: float, artificial_stress: float = 0.0, exponent: float = 4.0, spacing: float | None = None,
            alpha: float = 0.0, beta: float = 0.0, density: str = "continuity", corrected: bool = False) -> StressLaw:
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
    eps = _number("artificial_stress", artificial_stress, 0.0, strict=False)
    n = _number("exponent", exponent, 0.0)
    dp = 0.0
    if eps > 0:
        if spacing is None:
            raise ValueError("spacing: the artificial stress needs the initial particle spacing (> 0), got None")
        dp = _number("spacing", spacing, 0.0)
    if density not in ("summation", "continuity"):
        raise ValueError(f"density: must be 'summation' or 'continuity', got {density!r}")
    alpha = _number("alpha", alpha, 0.0, strict=False)
    beta = _number("beta", beta, 0.0, strict=False)
    if not isinstance(corrected, bool):
        raise ValueError(f"corrected: must be True or False, got {corrected!r}")
    meta = {"mu": mu, "artificial_stress": eps, "exponent": n, "spacing": dp, "alpha": alpha, "beta": beta,
            "density": density, "corrected": corrected}
    return StressLaw("elastic", STRESS_DEVIATORIC, RATE_JAUMANN, np.array([mu]), history=True,
                     needs_gradient=True, shear_modulus=mu, artificial_stress=(eps, n, dp),
                     artificial_viscosity=(alpha, beta), density=density, corrected=corrected, meta=meta)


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
