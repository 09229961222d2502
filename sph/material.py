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
  :math:`2\mu(D - \mathrm{tr}D\,I/d) + WS - SW` reads :math:`\langle\nabla v\rangle`).

History values are stored row-major per particle: ``h[i, a * dim + b]`` is
:math:`S_{ab}`.  Boundary particles keep theirs (rate zero).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

#: Stress kinds: how a law's history enters the stress (:func:`sph.equations.stress_over_rho2`).
STRESS_NONE, STRESS_DEVIATORIC = 0, 1
#: Rate kinds: the history's time derivative (:func:`history_rate`).
RATE_NONE, RATE_RELAXATION = 0, 1


@njit(cache=True)
def history_rate(rate, params, gv, h, boundary, out):
    r"""Overwrite ``out`` (n, n_history) with :math:`\dot h` of rate kind ``rate`` (cell order).

    ``gv[i, a, b]`` is :math:`\partial v_b/\partial x_a` (the transpose of
    :math:`L_{ab} = \partial v_a/\partial x_b`), ``h`` the history values,
    ``boundary`` the particles whose history is held (rate zero).

    * ``RATE_RELAXATION``: :math:`\dot h = -h/\tau`, ``params = (tau,)``.
    """
    n, nh = h.shape
    for i in range(n):
        for k in range(nh):
            out[i, k] = 0.0
        if boundary[i]:
            continue
        if rate == RATE_RELAXATION:
            inv_tau = 1.0 / params[0]
            for k in range(nh):
                out[i, k] = -h[i, k] * inv_tau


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
    """

    name: str
    stress: int = STRESS_NONE
    rate: int = RATE_NONE
    params: np.ndarray = field(default_factory=lambda: np.zeros(0))
    history: bool = False
    needs_gradient: bool = False
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "params", np.asarray(self.params, dtype=np.float64).ravel())

    def n_history(self, dim: int) -> int:
        """History values per particle in ``dim`` dimensions (0 or ``dim * dim``)."""
        return dim * dim if self.history else 0

    def initial_history(self, n: int, dim: int) -> np.ndarray:
        """The history of an unstressed material, shape (n, n_history): zeros."""
        return np.zeros((n, self.n_history(dim)))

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
