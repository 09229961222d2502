r"""The SPH right-hand side: parameters, neighbour list upkeep, and per-particle fields.

:class:`SPHSystem` turns a flat state ``y = (x, v, e)`` of all particles (layout in
:mod:`sph.state`) into ``dy/dt``, following steps 2-6 of the paper's program:

2. summation density :math:`\rho_i = m_i w(0) + \sum_j m_j w_{ij}`, and in the
   same pair walk :math:`\langle\nabla v\rangle` (step 5, only when viscous);
3. boundary energies :math:`e_b = e(\rho_b, kT_\mathrm{wall})`;
4. :math:`P(\rho, e)`, :math:`kT(\rho, e)` from the equation of state and
   :math:`\eta, \eta_b, \kappa` from the transport law;
5. :math:`\langle\nabla kT\rangle` for output only (:meth:`SPHSystem.fields`);
6. stress of the material (:mod:`sph.material`: equation of state, transport law and
   stress law), accelerations (plus gravity), :math:`de/dt` (:mod:`sph.equations`) and
   the rates of the stress law's history values, if it has any.

An elastic solid (:func:`sph.material.elastic`) may carry its density in the history
(``density = 'continuity'``): then that density replaces the summation density
:math:`\rho^\Sigma` in the equation of state and the pair sums, and the stress enters
them as :math:`\sigma_i/(\rho_i\rho^\Sigma_i)` instead of :math:`\sigma_i/\rho_i^2`.
With :math:`\langle\nabla v\rangle` normalised by :math:`\rho^\Sigma` this keeps the
energy rate :math:`\sigma:\langle\nabla v\rangle/\rho`; in the continuum limit of the pair
sums (uniform :math:`\rho`) the force per mass is
:math:`(\nabla\cdot\sigma + \sigma\cdot\nabla\rho^\Sigma/\rho^\Sigma)/\rho`, which is
:math:`\nabla\cdot\sigma/\rho` at a traction-free surface, where :math:`\rho^\Sigma` lacks
the missing neighbours' share, while :math:`\sigma/\rho^2` gives
:math:`(\rho^\Sigma/\rho)\nabla\cdot\sigma/\rho` there (a plate 40 x 4 spacings rang 17 %
below theory with :math:`\sigma/\rho^2`, 7 % with this form).  Its artificial stress and viscosity are
pair terms of :func:`sph.equations.solid_pair_terms`, evaluated only when the law asks; with the law's
``artificial_stress_share`` 'returned' the pair sums (both equations, and the artificial stress itself) take
:math:`S'` of :func:`sph.equations.artificial_stress_share`, each tension over :math:`1 - \epsilon k`, in place
of :math:`S` (``fields().stress`` stays the law's).

**Energy weights** (``SPHSystem(..., weight=alpha)``, the bridging-domain handshake of
:mod:`coupling.bridging`): particle :math:`i` carries the share :math:`\alpha_i \in [0, 1]` of
its own energy, :math:`E = \sum_i \alpha_i m_i (v_i^2/2 + e_i)`.  With the energy equation
in the form above (each particle's own :math:`\sigma_i/\rho_i^2`), scaling every stress by its
particle's weight in the pair sums, :math:`\sigma_i \to \alpha_i\sigma_i`, gives the forces
:math:`\mathbf F_i = \sum_j m_i m_j(\alpha_i\sigma_i/\rho_i^2 + \alpha_j\sigma_j/\rho_j^2)\cdot
\nabla_i w_{ij}` (pair by pair opposite) and :math:`\alpha_i m_i\dot e_i` of the weighted energy;
the rates are :math:`\dot{\mathbf v}_i = \mathbf F_i/(\alpha_i m_i)` and the unweighted
:math:`\dot e_i`, so :math:`E` is conserved exactly as before.  A weightless particle
(:math:`\alpha_i = 0`) gets :math:`\mathbf F_i/m_i` (the force its weighted neighbours exert on
it, for a coupling that moves it) and :math:`\dot e_i = 0`.  Densities, velocity gradients and
the stress law are unweighted (the material is the same; only its energy is shared).  The
artificial stress scales with the stress (it is positively homogeneous in it); the pair terms
that are not a particle's own stress (pair viscosity, conduction, artificial viscosity,
background pressure) have no weighted form and are refused with weights.

Boundary particles get ``dx/dt = v`` (their programmed velocity), ``dv/dt = 0``,
``de/dt = 0`` and a zero history rate (a solid's clamp excepted, :mod:`sph.material`).
:meth:`SPHSystem.pair_rates` splits the pair
terms of the last evaluation by particle groups (e.g. the momentum and energy that one
group hands another, which the coupling's ledger books).  ``rhs(t, y)`` also takes a
stack of states, shape (k, n_state), e.g. the perturbed copies of a Lyapunov calculation.

Neighbours come from :func:`hybrid.core.neighbours.build_half_list` with a skin:
the list (and the frame it was built in, ``x - offset``) is kept while no particle
has moved more than ``skin/2`` from where it was at the build, so the RK4
stages and nearby trajectories share one list; ``dy/dt`` does not depend on when
the list was built (pairs beyond ``dr`` contribute nothing).
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field

import numba
import numpy as np

from hybrid.core.box import wrap_inplace
from hybrid.core.kernels import WeightFunction, shape
from hybrid.core.neighbours import bin_particles, build_half_list, cell_grid

from .background import BackgroundProfile
from .boundaries import WALL_ENERGY_RULES, WALL_RULES, boundary_energies, wall_contacts, wall_factors
from .clamp import Clamp, add_velocity_gradient, clamp_pairs
from .correction import gradient_correction, right_multiply
from .eos import IdealGas2D, UnphysicalState
from .equations import (add_to_rows, artificial_stress_share, artificial_stress_tensor, compression_work, conduction,
                        compact_split, momentum_energy, momentum_energy_split, momentum_energy_work, pair_buffers,
                        pair_subset, scalar_gradient, solid_pair_terms, stress_over_rho2, summation_density_split,
                        summation_density_work, transport_stress,
                        transport_velocity)
from .material import (RATE_DEFORMATION, RATE_JAUMANN, STRESS_CAUCHY_BORN, STRESS_DEVIATORIC, STRESS_NONE,
                       Material, StressLaw, cauchy_born_stress, elastic_energy, history_rate, newtonian)
from .state import SPHState, gather_state, history, scatter_rates, scatter_rates_parts, state_size, unpack
from .timestep import C_CONDUCTIVE, C_VISCOUS, StableStep, stable_step
from .transport import Transport
from .viscosity import FORMS, check_pair_transport, pair_diffusivity, pair_viscosity

#: Particle-shifting rules (:class:`SPHParams` ``shifting``).
SHIFTING = ("none", "transport-velocity")
#: Formulations of an SPH solid (:class:`SPHParams` ``formulation``).
FORMULATIONS = ("updated-lagrangian", "total-lagrangian")


@dataclass(frozen=True, eq=False)
class SPHParams:
    """Material and numerical parameters of an SPH system.

    Parameters
    ----------
    kernel : WeightFunction
        Weight function and its full range ``dr``; its ``dim`` is the system's.
    eos : object
        Equation of state with the :mod:`sph.eos` interface (default 2D ideal gas).
    transport : Transport, KinematicTransport or another law with their interface
        Viscosities and conductivity (default: none, an ideal inviscid fluid);
        e.g. :class:`sph.transport_table.TransportTable` from MD.
    gravity : sequence of float, optional
        Acceleration of gravity acting on fluid particles (e.g. ``(0, -g)``).
    skin : float, optional
        Neighbour-list skin (default ``0.25 dr``).
    softening : float
        :math:`\\epsilon/dr` of the conduction pair term (default 0.01).
    viscosity : str
        'stress' (default): the paper's two-step viscous stress; 'pair': the
        one-step pair form of :mod:`sph.viscosity` (then ``Fields.stress`` is
        :math:`-P I` only).
    background_pressure : float or BackgroundProfile
        :math:`P_b` subtracted from the pressure in the equation of motion only
        (default 0).  A constant does not change :math:`\\nabla P`, but it removes
        most of the lattice's spurious shear stiffness, which is proportional to the
        pressure (particles at rest form a solid with shear modulus ~0.016-0.085 P).
        The energy equation keeps the full compression work
        :math:`-(P/\\rho)\\langle\\nabla\\cdot v\\rangle` (an added
        :math:`-(P_b/\\rho)\\langle\\nabla\\cdot v\\rangle`), so
        :math:`\\sum m(v^2/2 + e) + P_b\\sum m/\\rho` is the conserved total.
        A :class:`sph.background.BackgroundProfile` :math:`B(\\mathbf x)` (e.g. the hydrostatic
        pressure of a stratified layer) is subtracted particle by particle, and its exact
        gradient comes back as the external force :math:`-\\nabla B_i/\\rho_i`; then
        :math:`\\sum m(v^2/2 + e) + \\sum B_i m_i/\\rho_i` is conserved (module of the profile).
        Fluids without shifting only, along an axis that is not periodic.
    law : StressLaw
        The stress law of the material (:mod:`sph.material`; default
        :func:`sph.material.newtonian`, no history).  Its history values are part of the
        state (``SPHState.h``); the transport law's viscous stress is added to it.
    clamp : Clamp, optional
        A clamped face of an elastic solid (:class:`sph.clamp.Clamp`): the boundary
        particles are a rigid clamp behind the plane, the solid's velocity is continued
        through it in the gradient and stress pair terms.  Default none: boundary
        particles enter the pair sums with their programmed velocity (and a solid's
        boundary particles evolve their stress, :mod:`sph.material`).
    wall_energy : str
        How boundary particles get their energy from their temperature
        (:func:`sph.boundaries.boundary_energies`): 'eos' (default, the paper's
        :math:`e(\\rho_b, kT_\\mathrm{wall})`) or 'temperature' (the inverse of the EOS
        temperature, the coupled channel's rule).
    walls : str
        Where the wall values act (:mod:`sph.boundaries`): 'fixed' (default, the paper's
        boundary particles at their programmed velocity and temperature) or
        'extrapolated' (Morris, Fox and Zhu: the velocity and temperature differences of a
        fluid particle and a wall particle with a surface, ``SPHState.wall_normal``,
        continue the fluid's field linearly through the wall value on the surface).
        With a viscous fluid 'extrapolated' needs ``viscosity='pair'``.
    shifting : str
        'none' (default, the paper's particles moving with the fluid velocity) or
        'transport-velocity' (Adami, Hu and Adams 2013): the particles move with
        :math:`\\tilde{\\mathbf v} = \\mathbf v + \\delta\\mathbf v`, the shift of a
        background pressure ``shifting_pressure`` :math:`p_s` acting for ``shifting_time``
        :math:`\\tau` (:func:`sph.equations.transport_velocity`; it relaxes the lattice
        toward the particle order the pressure sums see no force in, so that the lattice's
        elastic shear stress decays), and the momentum equation gains the extra momentum
        flux :math:`A = \\rho\\mathbf v\\otimes\\delta\\mathbf v` as a stress in the
        equation of motion only (:func:`sph.equations.transport_stress`).  Momentum and
        the centre of mass's motion (:math:`\\sum_i m_i\\delta\\mathbf v_i = 0` in a
        periodic box) stay exact.  Energy, booked: :math:`A` carries kinetic energy with the
        shift, it does no work on the internal energy, so
        :math:`d\\sum m(v^2/2 + e)/dt = \\sum_i m_i\\mathbf v_i\\cdot\\mathbf a^A_i`
        exactly (``Fields.accel_transport``).  The shift changes the densities without
        compression work (for the ideal gas :math:`e = kT` does not depend on :math:`\\rho`:
        no energy changes, but each particle's entropy does); with a ``background_pressure``
        the term :math:`P_b\\sum m/\\rho` of the conserved total changes by the shift's
        compression, :func:`sph.equations.compression_work` with :math:`\\delta\\mathbf v`
        for :math:`\\mathbf v`.  Under gravity :math:`\\sum m g\\cdot\\delta\\mathbf v`
        is the rate at which the shift changes the potential energy: zero in a periodic
        box, not with walls (the wall pairs push).  Fluids only; the state's velocity stays
        the fluid's :math:`\\mathbf v` (``Fields.shift`` holds :math:`\\delta\\mathbf v`).
        Measured on the flows and not kept: README, "Transport velocity".
    shifting_pressure, shifting_time : float
        :math:`p_s > 0` and :math:`\\tau > 0` of 'transport-velocity' (Adami: :math:`p_s`
        several times the pressure, :math:`\\tau` the time step); 0 (unused) otherwise.
    wall_beta_max : float
        Cap of the extrapolation factor :math:`\\beta = 1 + d_B/d_a` (default 10; > 1): on
        a lattice the first fluid row, half a row spacing from the surface, has
        :math:`\\beta < dr/d_a`, 5 for 2.5 spacings on the square lattice, 9.2 for the cusp
        function's 4 spacings on the hexagonal one, so the default cuts none of its pairs.
    formulation : str
        'updated-lagrangian' (default, this module: current neighbours and gradients) or
        'total-lagrangian' (:mod:`sph.total_lagrangian`: an elastic solid on its reference
        configuration, as LAMMPS ``smd/tlsph``); :func:`make_system` builds the system of either.
    hourglass : float
        Ganzenmueller's hourglass coefficient :math:`\\alpha \\ge 0` of the total-Lagrangian solid
        (default 0; 0 with 'updated-lagrangian').

    ``material`` (set from ``eos`` and ``law``) is the :class:`sph.material.Material` the
    engine evaluates.
    """

    kernel: WeightFunction
    eos: object = field(default_factory=IdealGas2D)
    transport: object = field(default_factory=Transport)
    gravity: tuple | None = None
    skin: float | None = None
    softening: float = 0.01
    viscosity: str = "stress"
    background_pressure: float = 0.0
    law: StressLaw = field(default_factory=newtonian)
    clamp: Clamp | None = None
    wall_energy: str = "eos"
    walls: str = "fixed"
    wall_beta_max: float = 10.0
    shifting: str = "none"
    shifting_pressure: float = 0.0
    shifting_time: float = 0.0
    formulation: str = "updated-lagrangian"
    hourglass: float = 0.0
    material: Material = field(init=False, repr=False)

    def __post_init__(self):
        if not isinstance(self.kernel, WeightFunction):
            raise ValueError(f"kernel: must be a WeightFunction, got {type(self.kernel).__name__}")
        object.__setattr__(self, "material", Material(self.eos, self.law))
        for attr in ("coefficients", "viscous", "conducting", "todict"):
            if not hasattr(self.transport, attr):
                raise ValueError(f"transport: must provide {attr} (see sph.transport), "
                                 f"got {type(self.transport).__name__}")
        dim = self.kernel.dim
        g = np.zeros(dim) if self.gravity is None else np.asarray(self.gravity, dtype=np.float64).ravel()
        if g.size != dim or not np.all(np.isfinite(g)):
            raise ValueError(f"gravity: must be {dim} finite numbers, got {self.gravity!r}")
        object.__setattr__(self, "gravity", tuple(float(a) for a in g))
        skin = 0.25 * self.kernel.dr if self.skin is None else self.skin
        if not (np.isfinite(skin) and skin > 0):
            raise ValueError(f"skin: must be > 0, got {skin}")
        object.__setattr__(self, "skin", float(skin))
        if not (np.isfinite(self.softening) and 0 <= self.softening < 1):
            raise ValueError(f"softening: must be in [0, 1), got {self.softening}")
        if self.viscosity not in FORMS:
            raise ValueError(f"viscosity: must be one of {', '.join(FORMS)}, got {self.viscosity!r}")
        if self.viscosity == "pair":
            check_pair_transport(self.transport, dim)
        self._check_background()
        if self.clamp is not None and not isinstance(self.clamp, Clamp):
            raise ValueError(f"clamp: must be a sph.clamp.Clamp or None, got {type(self.clamp).__name__}")
        if self.clamp is not None and len(self.clamp.normal) != dim:
            raise ValueError(f"clamp: must have {dim} components, got {len(self.clamp.normal)}")
        if self.wall_energy not in WALL_ENERGY_RULES:
            raise ValueError(f"wall_energy: must be one of {', '.join(WALL_ENERGY_RULES)}, "
                             f"got {self.wall_energy!r}")
        if self.walls not in WALL_RULES:
            raise ValueError(f"walls: must be one of {', '.join(WALL_RULES)}, got {self.walls!r}")
        if self.walls == "extrapolated" and self.transport.viscous and self.viscosity != "pair":
            raise ValueError("walls: 'extrapolated' needs viscosity='pair' for a viscous fluid (the "
                             "two-step stress of a wall particle has no extrapolated velocity); use "
                             "walls='fixed' with viscosity='stress'")
        if not (isinstance(self.wall_beta_max, (int, float)) and np.isfinite(self.wall_beta_max)
                and self.wall_beta_max > 1):
            raise ValueError(f"wall_beta_max: must be a finite number > 1, got {self.wall_beta_max!r}")
        object.__setattr__(self, "wall_beta_max", float(self.wall_beta_max))
        self._check_shifting()
        if self.formulation not in FORMULATIONS:
            raise ValueError(f"formulation: must be one of {', '.join(FORMULATIONS)}, got {self.formulation!r}")
        total = self.formulation == "total-lagrangian"
        if not (isinstance(self.hourglass, (int, float)) and np.isfinite(self.hourglass)
                and (self.hourglass >= 0 if total else self.hourglass == 0)):
            raise ValueError(f"hourglass: must be a finite number >= 0 with formulation='total-lagrangian', "
                             f"0 without, got {self.hourglass!r}")
        object.__setattr__(self, "hourglass", float(self.hourglass))

    def _check_background(self):
        Pb = self.background_pressure
        if isinstance(Pb, BackgroundProfile):
            if Pb.axis >= self.kernel.dim:
                raise ValueError(f"background_pressure: the profile's axis must be < {self.kernel.dim}, got {Pb.axis}")
            if self.shifting != "none":
                raise ValueError("background_pressure: a profile has no form with shifting (the particles "
                                 "must move with v); use shifting='none' or a constant")
            return
        if not (isinstance(Pb, (int, float)) and np.isfinite(Pb)):
            raise ValueError(f"background_pressure: must be a finite number or a BackgroundProfile, got {Pb!r}")
        object.__setattr__(self, "background_pressure", float(Pb))

    def _check_shifting(self):
        if self.shifting not in SHIFTING:
            raise ValueError(f"shifting: must be one of {', '.join(SHIFTING)}, got {self.shifting!r}")
        on = self.shifting != "none"
        for key in ("shifting_pressure", "shifting_time"):
            val = getattr(self, key)
            if not (isinstance(val, (int, float)) and np.isfinite(val) and (val > 0 if on else val == 0)):
                raise ValueError(f"{key}: must be a finite number > 0 with shifting='transport-velocity', "
                                 f"0 without, got {val!r}")
            object.__setattr__(self, key, float(val))
        if on and (self.law.stress != STRESS_NONE or self.clamp is not None):
            raise ValueError("shifting: for fluids only (the stress law carries no history); use shifting='none'")

    def todict(self) -> dict:
        return {"kernel": self.kernel.todict(), "eos": self.eos.todict(),
                "transport": self.transport.todict(), "gravity": list(self.gravity),
                "skin": self.skin, "softening": self.softening, "viscosity": self.viscosity,
                "background_pressure": (self.background_pressure.todict()
                                        if isinstance(self.background_pressure, BackgroundProfile)
                                        else self.background_pressure),
                "law": self.law.todict(),
                "clamp": None if self.clamp is None else self.clamp.todict(), "wall_energy": self.wall_energy,
                "walls": self.walls, "wall_beta_max": self.wall_beta_max,
                **({} if self.shifting == "none" else
                   {"shifting": self.shifting, "shifting_pressure": self.shifting_pressure,
                    "shifting_time": self.shifting_time}),
                **({} if self.formulation == "updated-lagrangian" else
                   {"formulation": self.formulation, "hourglass": self.hourglass})}


@dataclass
class Fields:
    """Per-particle fields at one state (boundary particles included), shapes (n,), (n, dim), (n, dim, dim).

    ``grad_v[i, a, b]`` is :math:`\\partial v_b/\\partial x_a`; ``heat_flux`` is the
    two-step :math:`Q = -\\kappa\\langle\\nabla kT\\rangle` (for output only: the
    dynamics uses the one-step pair form).  ``shift`` is the transport velocity's :math:`\\delta\\mathbf v` and
    ``accel_transport`` the part of ``accel`` its momentum flux :math:`A` gives (both zero
    without ``shifting``; boundary particles not zeroed).  ``active`` marks the particles whose
    material was evaluated: the fluid and the wall particles within reach of it
    (the others have ``P = c = 0`` and zero transport coefficients).
    """

    rho: np.ndarray
    e: np.ndarray
    P: np.ndarray
    kT: np.ndarray
    c: np.ndarray
    eta: np.ndarray
    eta_bulk: np.ndarray
    kappa: np.ndarray
    grad_v: np.ndarray
    grad_kT: np.ndarray
    stress: np.ndarray
    heat_flux: np.ndarray
    accel: np.ndarray
    de_dt: np.ndarray
    active: np.ndarray
    pairs: int
    shift: np.ndarray
    accel_transport: np.ndarray


#: Fewest particles per thread of the pair passes (:attr:`SPHSystem.threads`).
MIN_PARTICLES_PER_THREAD = 500


class SPHSystem:
    """Right-hand side of the SPH equations for the particles of ``state``.

    The static data (masses, box, boundary mask and wall temperatures) come from
    ``state`` (boundary masses and temperatures may be changed later,
    :meth:`set_boundary`); the dynamic data from the ``y`` passed to :meth:`rhs`.  Inside,
    particles are processed in cell order (re-sorted at every list rebuild, as
    LAMMPS sorts atoms): a shuffled order made the pair loops 2.4 times slower at
    N = 10^5.  Inputs and outputs are always in the state's own order.

    Parameters
    ----------
    state : SPHState
    params : SPHParams
    weight : ndarray (n,), optional
        Energy weights :math:`\\alpha_i \\in [0, 1]` (module docstring); default none (all 1).
    """

    @property
    def threads(self) -> int:
        """Threads of the pair passes: numba's count now, at most one per
        ``MIN_PARTICLES_PER_THREAD`` particles (fewer cost more to start than they save).
        Sums are per-thread partial sums added in a fixed order: reproducible bit for
        bit for a given count, other counts agree to round-off."""
        return max(1, min(numba.get_num_threads(), self.n // MIN_PARTICLES_PER_THREAD))

    def __init__(self, state: SPHState, params: SPHParams, weight: np.ndarray | None = None):
        if params.formulation != "updated-lagrangian":
            raise ValueError(f"formulation: SPHSystem is the updated-Lagrangian engine, got "
                             f"{params.formulation!r}; use sph.make_system(state, params)")
        if state.dim != params.kernel.dim:
            raise ValueError(f"kernel.dim: must equal the state's dimension {state.dim}, "
                             f"got {params.kernel.dim}")
        nh = params.material.n_history(state.dim)
        if state.h.shape[1] != nh:
            raise ValueError(f"h: the stress law '{params.law.name}' carries {nh} history values per "
                             f"particle, the state has {state.h.shape[1]} (use law.initial_history(n, dim))")
        eps, _, dp = params.law.artificial_stress
        if eps > 0 and state.dim != 2:
            raise ValueError(f"artificial_stress: implemented in 2D only, the state is {state.dim}D")
        if eps > 0 and not shape(params.kernel.code, dp / params.kernel.dr) > 0:
            raise ValueError(f"spacing: must be < the weight function's range dr = {params.kernel.dr}, got {dp}")
        clamp = params.clamp
        if clamp is not None:
            if np.any(np.asarray(clamp.normal)[np.asarray(state.box.periodic, bool)] != 0):
                raise ValueError("clamp: the normal must have no component along a periodic axis")
            behind = clamp.distance(state.x[state.boundary])
            if not state.boundary.any() or behind.max() >= 0:
                raise ValueError("clamp: every boundary particle must lie behind the face (and there must be one)")
        profile = params.background_pressure
        if isinstance(profile, BackgroundProfile) and state.box.periodic[profile.axis]:
            raise ValueError(f"background_pressure: the profile's axis {profile.axis} must not be periodic "
                             "(its B(x) would jump where the box wraps)")
        self.profile = profile if isinstance(profile, BackgroundProfile) else None
        self.params = params
        self.n_history = nh
        self.kernel = params.kernel
        self.box = state.box
        self.n, self.dim = state.n, state.dim
        self.m = state.m.copy()
        self.boundary = state.boundary.copy()
        self.kT_wall = state.kT_wall.copy()
        self.fluid = ~self.boundary
        self.has_boundary = bool(self.boundary.any())
        self.wall_normal = state.wall_normal.copy()
        self.wall_surface = state.wall_surface.copy()
        self.planar = state.planar
        # fluid 0, wall particle with a surface 1, other boundary particles 2 (pair_subset labels)
        self._wall_label = np.where(self.planar, 1, np.where(self.boundary, 2, 0)).astype(np.int64)
        self.extrapolate = params.walls == "extrapolated" and bool(self.planar.any())
        self.gravity = np.array(params.gravity)
        self.rebuilds = 0
        self._x_build = None
        self._offset = None
        self._list = None
        self._work = None
        self._split = False
        self._deferred = False
        n, d = self.n, self.dim
        self._xs, self._vs, self._es = np.empty((n, d)), np.empty((n, d)), np.empty(n)  # _frame's, cell order
        self._rho = np.empty(n)
        self._gv = np.zeros((n, d, d))
        self._gT = np.zeros((n, d))
        self._S = np.empty((n, d, d))
        self._acc = np.empty((n, d))
        self._de = np.empty(n)
        self._dh = np.empty((n, nh))
        self._R = np.zeros((n, d, d))
        self._returned = params.law.artificial_stress_share == "returned" and eps > 0
        self._Sr = np.empty((n, d, d) if self._returned else (0, d, d))
        self._B = np.zeros((n, d, d) if params.law.corrected else (0, d, d))
        self._SB = np.empty_like(self._B)
        self._c = np.zeros(n)
        self.shifting = params.shifting != "none"
        self._dv = np.zeros((n, d))
        self._A = np.zeros((n, d, d) if self.shifting else (0, d, d))
        self._accel_A = np.zeros((n, d))
        self._last = None
        # history held at boundary particles: all but an elastic law's without a clamp (sph.material)
        self._held = params.law.rate not in (RATE_JAUMANN, RATE_DEFORMATION) or clamp is not None
        self._cb = np.empty((n, d * d) if params.law.stress == STRESS_CAUCHY_BORN else (0, d * d))
        self._no_boundary = np.zeros(n, np.bool_)
        self.weight = None if weight is None else self._check_weight(weight, params)

    def _check_weight(self, weight, params: SPHParams) -> np.ndarray:
        a = np.asarray(weight, dtype=np.float64)
        if a.shape != (self.n,) or not np.all((a >= 0) & (a <= 1)):
            raise ValueError(f"weight: must be {self.n} numbers in [0, 1], one per particle")
        alpha, beta = params.law.artificial_viscosity
        refused = (("viscosity='pair'", params.viscosity == "pair" and params.transport.viscous),
                   ("background_pressure", params.background_pressure != 0.0),
                   ("heat conduction", bool(params.transport.conducting)),
                   ("artificial viscosity", alpha > 0 or beta > 0),
                   ("shifting", params.shifting != "none"))
        for what, on in refused:
            if on:
                raise ValueError(f"weight: energy weights have no form for {what}; switch it off")
        return a.copy()

    def _weigh(self, S: np.ndarray) -> None:
        """Scale the stresses (cell order) by the particles' energy weights, in place (module doc)."""
        if self.weight is not None:
            S *= self._alpha[:, None, None]

    def _unweigh(self, acc: np.ndarray, de: np.ndarray) -> None:
        """Pair rates of the weighted stresses (cell order) to rates per weighted mass, in place."""
        if self.weight is not None:
            a = self._alpha
            pos = a > 0
            acc[pos] /= a[pos, None]
            de[pos] /= a[pos]

    @property
    def n_state(self) -> int:
        """Length of the flat state, ``n (2 dim + 1 + n_history)``."""
        return state_size(self.n, self.dim, self.n_history)

    def set_boundary(self, m: np.ndarray, kT_wall: np.ndarray) -> None:
        """New masses and temperatures of the boundary particles (arrays in their state order).

        The coupling's ghosts take theirs from the atoms at every coupling step.
        """
        b = self.boundary
        nb = int(b.sum())
        m = np.asarray(m, dtype=np.float64)
        kT_wall = np.asarray(kT_wall, dtype=np.float64)
        for key, val in (("m", m), ("kT_wall", kT_wall)):
            if val.shape != (nb,) or not np.all(np.isfinite(val) & (val > 0)):
                raise ValueError(f"{key}: must be {nb} finite numbers > 0, one per boundary particle")
        self.m[b] = m
        self.kT_wall[b] = kT_wall
        if self._list is not None:
            self._m = self.m[self._perm]
            self._kT_wall = self.kT_wall[self._perm]

    # neighbour list --------------------------------------------------------
    def _frame(self, y: np.ndarray):
        """Positions in the frame of the current list, velocities and energies of flat state ``y``,
        all in cell order, rebuilding the list if needed (:func:`sph.state.gather_state`: one pass,
        threads over rows)."""
        half_skin2 = 0.25 * self.params.skin ** 2
        n, d = self.n, self.dim
        if self._list is not None:
            xs, vs, es = self._xs, self._vs, self._es
            if gather_state(y, self._perm, self._offset, self._x_build, xs, vs, es, self.threads) <= half_skin2:
                return xs, vs, es
        x, v, e = unpack(y, n, d, self.n_history)
        xb = np.array(x, dtype=np.float64)
        wrap_inplace(xb, self.box.lengths, self.box.periodic)
        xs = self._build(xb)
        self._offset = x - xb
        self.rebuilds += 1
        return xs, v[self._perm], e[self._perm]

    def _build(self, xb: np.ndarray) -> np.ndarray:
        """The list and cell order of wrapped positions ``xb``; returns them in cell order."""
        r_list = self.kernel.dr + self.params.skin
        ncell = cell_grid(self.box.lengths, self.box.periodic, r_list)[0]
        perm = bin_particles(xb, self.box.lengths, ncell, self.threads)[2]
        xs = xb[perm]
        self._list = build_half_list(xs, self.box.lengths, self.box.periodic, r_list,
                                     self.threads)
        cap = max(1, self._list[1].shape[0])
        self._cp = (np.empty(self.n + 1, np.int64), np.empty(cap, np.int64), np.empty(cap),
                    np.empty((cap, self.dim)))
        self._split = False
        self._x_build = xb
        self._perm = perm
        self._work = None
        self._m = self.m[perm]
        if self.weight is not None:
            self._alpha = self.weight[perm]
        self._fluid = self.fluid[perm]
        self._boundary = self.boundary[perm]
        self._kT_wall = self.kT_wall[perm]
        if self.extrapolate:
            self._planes = (self._wall_label[perm], self.planar[perm], self.wall_normal[perm],
                            self.wall_surface[perm])
        if self.has_boundary:
            self._walls = wall_contacts(self._boundary, self._list[0], self._list[1])
            self._live = self._fluid | self._walls
        return xs

    @property
    def _pairs(self):
        """The compact pair list of the last evaluation (CSR ``pstart``, ``pj``, ``pf``, ``pd``, cell
        order), whole: a list the density pass left split over the threads' buffers
        (:func:`sph.equations.summation_density_split`) is compacted on first access."""
        if self._split:
            threads, buffers = self._work
            compact_split(*self._cp, self._list[0], threads, buffers)
            self._split = False
        return self._cp

    def _pair_work(self):
        """The thread count of the pair passes now and their per-thread buffers for it
        (:func:`sph.equations.pair_buffers`, kept until the next list build or a change of count)."""
        threads = self.threads
        if self._work is None or self._work[0] != threads:
            self._work = (threads, pair_buffers(self.n, self.dim, self._list[0], threads))
        return self._work

    def get_state(self) -> dict:
        """What the next evaluation reads besides ``y``: boundary data, the list's build positions.

        The list and cell order are rebuilt from those positions by :meth:`set_state` (the same
        code path, so the pair order and every sum come out bit for bit); the last gradients
        are kept, as a law that reads them between evaluations would see them.
        """
        built = self._x_build is not None
        return {"m": self.m, "kT_wall": self.kT_wall, "rebuilds": self.rebuilds,
                "x_build": self._x_build if built else np.zeros((0, self.dim)),
                "offset": self._offset if built else np.zeros((0, self.dim)),
                "grad_v": self._gv, "grad_kT": self._gT}

    def set_state(self, state: dict) -> None:
        """Restore a :meth:`get_state` of a system of the same particles and parameters."""
        self.m[:] = state["m"]
        self.kT_wall[:] = state["kT_wall"]
        self.rebuilds = int(state["rebuilds"])
        self._gv[:], self._gT[:] = state["grad_v"], state["grad_kT"]
        if self._split:  # a split compact list compacted while its list is known
            _ = self._pairs
        self._x_build = self._offset = self._list = self._last = None
        if len(state["x_build"]):
            self._build(np.array(state["x_build"], dtype=np.float64))
            self._offset = np.array(state["offset"], dtype=np.float64)

    def _unsort(self, a: np.ndarray) -> np.ndarray:
        """A per-particle array in cell order, back in the state's order."""
        out = np.empty_like(a)
        out[self._perm] = a
        return out

    def wrap(self, y: np.ndarray) -> None:
        """Wrap the positions of flat state ``y`` into the box, in place, keeping the list valid."""
        x = unpack(y, self.n, self.dim, self.n_history)[0]
        before = x.copy()
        wrap_inplace(x, self.box.lengths, self.box.periodic)
        if self._offset is not None:
            self._offset -= before - x

    # the equations ---------------------------------------------------------
    def _evaluate(self, y: np.ndarray, gradients: bool, fused: bool = False):
        """Steps 2-6 at flat state ``y``; returns the intermediate arrays, in cell order.

        ``fused`` (:meth:`rhs`): where nothing else reads them, the momentum pass's chunk parts and
        gravity are left for the scatter to add (``self._deferred`` True; :meth:`rhs` then calls
        :func:`sph.state.scatter_rates_parts`, which completes ``self._acc``, ``self._de``)."""
        k, p = self.kernel, self.params
        law, nh = p.law, self.n_history
        y = np.asarray(y, dtype=np.float64)
        x = unpack(y, self.n, self.dim, nh)[0]
        xs, v, e = self._frame(y)
        h = history(y, self.n, self.dim, nh)[self._perm]
        start, jlist, image, shifts = self._list
        rho, m = self._rho, self._m
        viscous, conduct = bool(p.transport.viscous), bool(p.transport.conducting)
        pair = viscous and p.viscosity == "pair"
        stress = viscous and not pair
        Pb, grad_Pb = p.background_pressure, None
        if self.profile is not None:  # P_b(x_i), cell order; its gradient is added back below
            Pb, grad_Pb = self.profile.evaluate(x[self._perm])
        self._Pb = Pb
        subtract = grad_Pb is not None or Pb != 0.0
        cp = self._cp  # raw: a split list stays split (the property compacts it)
        threads, buffers = self._pair_work()
        with_gv = stress or gradients or law.needs_gradient
        # the list may stay split over the threads' buffers when the momentum pass alone reads it
        split = (threads > 1 and not gradients and p.clamp is None and not law.corrected and not self.shifting
                 and not subtract and not pair and not self.extrapolate and not law.pair_terms)
        self._split = False
        if split:
            pairs = summation_density_split(k.code, k.dr, k.norm, xs, m, self.box.lengths, start, jlist, image,
                                            shifts, rho, *cp, v, with_gv, self._gv, threads, buffers, False)
            self._split = True
        else:
            pairs = summation_density_work(k.code, k.dr, k.norm, xs, m, self.box.lengths, start, jlist, image,
                                           shifts, rho, *cp, v, with_gv, self._gv, threads, buffers)
        clamped = None
        if p.clamp is not None:  # the solid's velocity continued through the clamped face (sph.clamp)
            c = p.clamp
            clamped = clamp_pairs(*cp, self._boundary, xs, np.array(c.point), np.array(c.normal), c.beta_max)
            add_velocity_gradient(*clamped, v, m, rho, self._gv)
        if law.corrected:  # Bonet-Lok: gv <- B gv, sigma/rho^2 <- (sigma/rho^2) B in the pair sums
            gradient_correction(*cp, m, rho, self._B, self._gv)
        rho_s = rho  # the stress enters the pair sums as sigma / rho^2 (sigma / (rho rho_s), below)
        if law.density == "continuity":  # the law's carried density replaces the summation density
            rho = np.ascontiguousarray(h[:, self.dim * self.dim])
            rho_s = np.sqrt(rho * rho_s)
        self._rho_stress = rho_s
        if law.stress == STRESS_CAUCHY_BORN:  # the EOS reads the energy the bonds do not hold (sph.material)
            w = np.empty(self.n)
            elastic_energy(law.params, h, w)
            e = e - w
        e, P, kT, eta, eta_b, kappa = self._material(rho, e)
        if gradients:
            scalar_gradient(*cp, kT, m, rho, self._gT, self.threads)
        if law.stress == STRESS_CAUCHY_BORN:  # the law's stress, EOS pressure included (sph.material)
            cauchy_born_stress(law.params, h, P - Pb if subtract else P, self._cb)
            stress_over_rho2(np.zeros_like(P), rho_s, self._gv, eta, eta_b, stress, STRESS_DEVIATORIC, self._cb,
                             self._S)
        else:
            # threads only with more than the isotropic -P/rho^2 (which takes less than a parallel region costs)
            stress_over_rho2(P - Pb if subtract else P, rho_s, self._gv, eta, eta_b, stress, law.stress, h, self._S,
                             self.threads if stress or law.stress != STRESS_NONE else 1)
        self._S_own = self._S.copy() if self.weight is not None else self._S
        self._weigh(self._S)
        A = None
        if self.shifting:  # the particles move with v + dv; A = rho v (x) dv, a momentum flux
            transport_velocity(*cp, m, rho, p.shifting_time * p.shifting_pressure, self._fluid, self._dv)
            A = self._A
            transport_stress(v, self._dv, rho, A)
        isotropic = not stress and law.stress == STRESS_NONE
        eps2 = (p.softening * k.dr) ** 2
        work = Pb / (rho * rho) if subtract else None  # the compression work of the subtracted pressure
        S = self._S
        if self._returned:  # the artificial stress's share of each tension given back (sph.equations)
            eps_a, n_a, dp = law.artificial_stress
            artificial_stress_share(*cp, m, k.code, k.dr, shape(k.code, dp / k.dr), n_a, eps_a, S, self._B, self._Sr)
            S = self._Sr
        solid = self._solid_terms(S, rho, e) if law.pair_terms else None
        if law.corrected:
            right_multiply(S, self._B, self._SB)
            S = self._SB
        self._last = (xs, v, rho, S, kT, eta, eta_b, kappa, isotropic, conduct, pair, eps2, work, solid, A, clamped)
        self._deferred = (fused and self._split and self.weight is None and grad_Pb is None
                          and not self.has_boundary)
        self._pair_terms(cp, self._acc, self._de, clamped)
        self._unweigh(self._acc, self._de)
        if nh:
            history_rate(law.rate, law.params, self._gv, h, self._boundary if self._held else self._no_boundary,
                         self._dh)
        acc, de = self._acc, self._de
        if not self._deferred:
            add_to_rows(acc, self.gravity)  # acc += gravity
        if grad_Pb is not None:  # the background's exact force, an external force like gravity
            acc -= grad_Pb / rho[:, None]
        if self.has_boundary:
            acc[self._boundary] = 0.0
            de[self._boundary] = 0.0
        return rho, e, P, kT, eta, eta_b, kappa, pairs

    def _pair_terms(self, pairs, acc: np.ndarray, de: np.ndarray, clamped=None) -> None:
        """Overwrite ``acc``, ``de`` (cell order) with the pair terms of ``pairs`` at the last evaluation
        (and ``clamped``, their solid-clamp pairs of :func:`sph.clamp.clamp_pairs`)."""
        xs, v, rho, S, kT, eta, eta_b, kappa, isotropic, conduct, pair, eps2, work, solid, A, _ = self._last
        m = self._m
        threads, buffers = self._pair_work()
        if pairs is self._cp and self._split:  # the density pass's split list (only this pass reads it)
            momentum_energy_split(*pairs, v, m, rho, S, isotropic, kT, kappa, conduct, eps2, acc, de, threads,
                                  buffers, not (acc is self._acc and self._deferred))
        else:
            momentum_energy_work(*pairs, v, m, rho, S, isotropic, kT, kappa, conduct, eps2, acc, de, threads,
                                 buffers)
        if clamped is not None:  # beta - 1 times the stress terms of the solid-clamp pairs
            a2, d2 = np.empty_like(acc), np.empty_like(de)
            momentum_energy(*clamped, v, m, rho, S, isotropic, kT, kappa, False, eps2, a2, d2)
            acc += a2
            de += d2
        if A is not None:  # the transport velocity's momentum flux: its power is booked, not heat
            a2 = self._transport_pairs(pairs)
            acc += a2
            if pairs is self._cp:
                self._accel_A[:] = a2
        if work is not None:
            compression_work(*pairs, v, m, work, de)
        if pair:
            pair_viscosity(*pairs, v, m, rho, eta, eta_b, eps2, acc, de, self.threads)
        if self.extrapolate and (pair or conduct):  # the wall pairs' differences times beta (sph.boundaries)
            label, planar, normal, surface = self._planes
            start, pj, pf, pd = pair_subset(label, 0, 1, *pairs)
            scaled = (start, pj, wall_factors(start, pj, pf, pd, planar, xs, normal, surface,
                                              self.params.wall_beta_max), pd)
            if pair:
                pair_viscosity(*scaled, v, m, rho, eta, eta_b, eps2, acc, de, self.threads)
            if conduct:
                conduction(*scaled, m, rho, kT, kappa, eps2, de)
        if solid is not None:
            k = self.kernel
            solid_pair_terms(*pairs, v, m, rho, k.code, k.dr, *solid, acc, de)

    def _transport_pairs(self, pairs) -> np.ndarray:
        """``dv/dt`` (n, dim, cell order) that the transport velocity's momentum flux A gives through ``pairs``
        at the last evaluation (the momentum kernel with A as the stress; its energy is not used)."""
        xs, v, rho, S, kT, eta, eta_b, kappa, isotropic, conduct, pair, eps2, work, solid, A, _ = self._last
        acc, de = np.empty((self.n, self.dim)), np.empty(self.n)
        momentum_energy(*pairs, v, self._m, rho, A, False, kT, kappa, False, eps2, acc, de)
        return acc

    def transport_accel(self, label: np.ndarray | None = None, a: int = 0, b: int = 0) -> np.ndarray:
        r"""``dv/dt`` (n, dim) that the transport velocity's momentum flux :math:`A = \rho\mathbf v\otimes
        \delta\mathbf v` gives through the pairs joining label ``a`` to label ``b`` (``label`` None: all
        pairs, ``Fields.accel_transport``): the part of :meth:`pair_rates` that comes from :math:`A`, whose
        power :math:`\sum m\mathbf v\cdot\mathbf a^A` the energy books (:class:`SPHParams` ``shifting``).
        At the last evaluation, state's order, boundary particles included; zero without shifting.
        """
        if self._last is None:
            raise RuntimeError("transport_accel: evaluate a state first (rhs or fields)")
        if label is None:  # all pairs: what the evaluation itself added (zero without shifting)
            return self._unsort(self._accel_A)
        if not self.shifting:
            return np.zeros((self.n, self.dim))
        label = np.asarray(label, dtype=np.int64).reshape(self.n)[self._perm]
        pairs = pair_subset(label, int(a), int(b), *self._pairs)
        return self._unsort(self._transport_pairs(pairs))  # shifting has no weighted form

    def _solid_terms(self, S: np.ndarray, rho: np.ndarray, e: np.ndarray):
        """Arguments of :func:`solid_pair_terms` after ``dr``: artificial stress (of ``S``, the pair sums'
        :math:`\\sigma/\\rho^2` before any gradient correction) and viscosity (cell order)."""
        law, k = self.params.law, self.kernel
        eps, n, dp = law.artificial_stress
        alpha, beta = law.artificial_viscosity
        R, w_dp = self._R, 0.0
        if eps > 0:
            w_dp = shape(k.code, dp / k.dr)
            artificial_stress_tensor(eps, S, R)
        c = self._c
        if alpha > 0 or beta > 0:
            with self._naming(None, self._perm):
                c = np.asarray(self.params.eos.sound_speed(rho, e), dtype=np.float64)
        return w_dp, n, R, alpha, beta, c

    def pair_rates(self, label: np.ndarray, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        r"""``dv/dt`` (n, dim) and ``de/dt`` (n,) that the pairs joining label ``a`` to label ``b`` give.

        At the state of the last evaluation (:meth:`rhs` or :meth:`fields`), in the
        state's order, boundary particles included (not zeroed); no gravity.  ``label``
        (n,) integers, in the state's order: particle groups, or the side of a plane.
        Summed with the masses, e.g. :math:`\sum_{i\in a} m_i(\dot{\mathbf v}_i,
        \mathbf v_i\cdot\dot{\mathbf v}_i + \dot e_i)` is the momentum and energy per unit
        time that group ``b`` hands group ``a`` through the pair forces.
        """
        if self._last is None:
            raise RuntimeError("pair_rates: evaluate a state first (rhs or fields)")
        label = np.asarray(label, dtype=np.int64).reshape(self.n)[self._perm]
        sub = pair_subset(label, int(a), int(b), *self._pairs)
        clamped = self._last[-1]
        clamped = None if clamped is None else pair_subset(label, int(a), int(b), *clamped)
        acc, de = np.empty((self.n, self.dim)), np.empty(self.n)
        self._pair_terms(sub, acc, de, clamped)
        self._unweigh(acc, de)
        return self._unsort(acc), self._unsort(de)

    def background_accel(self, label: np.ndarray | None = None, a: int = 0, b: int = 0) -> np.ndarray:
        r"""``dv/dt`` (n, dim) that a constant ``background_pressure`` :math:`P_b` gives through the pairs
        joining label ``a`` to label ``b`` (``label`` None: all pairs), the part that the equation of
        motion leaves out:

        .. math::
            \mathbf a^B_i = -P_b\sum_j m_j\Big(\frac{1}{\rho_i\rho_{s,i}} + \frac{1}{\rho_j\rho_{s,j}}\Big)
                \nabla_i w_{ij},

        the momentum kernel with :math:`\sigma = -P_b I` (:func:`sph.equations.momentum_energy`).
        The energy equation keeps the full compression work, so the rates with :math:`P_b = 0`
        are :meth:`pair_rates` plus these and the same ``de/dt``: what a zone must hand on as the
        physical exchange (:mod:`coupling.sph_zone`).  At the last evaluation, state's order,
        boundary particles included; constant :math:`P_b` only.
        """
        if self._last is None:
            raise RuntimeError("background_accel: evaluate a state first (rhs or fields)")
        if self.profile is not None:
            raise ValueError("background_accel: a constant background_pressure only, got a profile")
        pairs = self._pairs
        if label is not None:
            label = np.asarray(label, dtype=np.int64).reshape(self.n)[self._perm]
            pairs = pair_subset(label, int(a), int(b), *pairs)
        rho = self._last[2]
        S = np.zeros((self.n, self.dim, self.dim))
        S[:, 0, 0] = -self.params.background_pressure / (rho * self._rho_stress)
        acc, de = np.empty((self.n, self.dim)), np.empty(self.n)
        momentum_energy(*pairs, self._last[1], self._m, rho, S, True, rho, rho, False, 0.0, acc, de)
        return self._unsort(acc)

    def _material(self, rho: np.ndarray, e: np.ndarray):
        """Steps 3-4 (cell order): boundary energies, then P, kT and transport coefficients.

        Wall particles out of reach of the fluid (see :func:`wall_contacts`) keep
        ``P = 0``, zero transport coefficients and their stored ``e``: they only
        complete the densities of the others.
        """
        p = self.params
        if not self.has_boundary:
            with self._naming(None, self._perm):
                eta, eta_b, kappa = p.transport.coefficients(rho, e, p.eos)
                return (e, np.asarray(p.eos.pressure(rho, e), dtype=np.float64),
                        np.asarray(p.eos.temperature(rho, e), dtype=np.float64), eta, eta_b, kappa)
        live, walls, fluid = self._live, self._walls, self._fluid
        e[walls] = boundary_energies(p.eos, rho[walls], self._kT_wall[walls], p.wall_energy)
        n = self.n
        P, kT = np.zeros(n), self._kT_wall.copy()
        eta, eta_b, kappa = np.zeros(n), np.zeros(n), np.zeros(n)
        with self._naming(live, self._perm):
            P[live] = p.eos.pressure(rho[live], e[live])
            eta[live], eta_b[live], kappa[live] = p.transport.coefficients(rho[live], e[live], p.eos)
        with self._naming(fluid, self._perm):
            kT[fluid] = p.eos.temperature(rho[fluid], e[fluid])
        return e, P, kT, eta, eta_b, kappa

    @contextmanager
    def _naming(self, mask, perm=None):
        """Re-raise an :class:`UnphysicalState` of the law, called on ``a[mask]``, with the particle's number.

        ``perm`` maps the arrays' order to the state's (cell order inside the step).
        """
        try:
            yield
        except UnphysicalState as exc:
            k = exc.index if mask is None else int(np.flatnonzero(mask)[exc.index])
            k = k if perm is None else int(perm[k])
            kind = "wall particle" if self.boundary[k] else "particle"
            raise exc.at(f"{kind} {k}") from None

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """``dy/dt`` of flat state ``y`` (shape (n_state,) or (k, n_state)); ``t`` is unused.

        The layout is that of :func:`sph.state.pack`: ``(dx/dt = v, dv/dt, de/dt, dh/dt)``.
        """
        y = np.asarray(y, dtype=np.float64)
        if y.ndim == 2:
            return np.stack([self.rhs(t, row) for row in y])
        self._evaluate(y, gradients=False, fused=True)
        n, nd = self.n, self.n * self.dim
        out = np.empty(self.n_state)
        if self._deferred:  # the momentum pass's chunk parts and gravity added here (same order)
            threads, buffers = self._work
            scatter_rates_parts(y, self._perm, self._acc, self._de, buffers[6][:threads], buffers[7][:threads],
                                self.gravity, out, threads)
            self._deferred = False
        else:
            scatter_rates(y, self._perm, self._acc, self._de, out, self.threads)
        if self.shifting:
            out[:nd].reshape(n, self.dim)[self._perm] += self._dv
        if self.n_history:
            out[2 * nd + n:].reshape(n, self.n_history)[self._perm] = self._dh
        return out

    def fields(self, y: np.ndarray) -> Fields:
        """All per-particle fields at flat state ``y`` (for output and diagnostics)."""
        rho, e, P, kT, eta, eta_b, kappa, pairs = self._evaluate(y, gradients=True)
        live = self._live if self.has_boundary else np.ones(self.n, np.bool_)
        c = np.zeros(self.n)
        with self._naming(live, self._perm):
            c[live] = self.params.eos.sound_speed(rho[live], e[live])
        u = self._unsort
        return Fields(rho=u(rho), e=u(e), P=u(P), kT=u(kT), c=u(c), eta=u(eta), eta_bulk=u(eta_b),
                      kappa=u(kappa), grad_v=u(self._gv), grad_kT=u(self._gT),
                      stress=u(self._S_own * (self._rho_stress ** 2)[:, None, None]
                               - np.multiply.outer(self._Pb, np.eye(self.dim))),
                      heat_flux=u(-kappa[:, None] * self._gT), accel=u(self._acc), de_dt=u(self._de),
                      active=u(live), pairs=int(pairs), shift=u(self._dv), accel_transport=u(self._accel_A))

    def stable_step(self, y: np.ndarray) -> StableStep:
        """Stable-step estimate at flat state ``y`` (fluid particles; see :mod:`sph.timestep`)."""
        f = self.fields(y)
        v = unpack(np.asarray(y, dtype=np.float64), self.n, self.dim, self.n_history)[1]
        fl = self.fluid
        with self._naming(fl):
            cv = np.asarray(self.params.eos.heat_capacity(f.rho[fl], f.e[fl]), dtype=np.float64)
        mu = self.params.law.shear_modulus  # elastic waves: c_l^2 = c^2 + 2 (1 - 1/d) mu / rho
        c = np.sqrt(f.c[fl] ** 2 + 2.0 * (1.0 - 1.0 / self.dim) * mu / f.rho[fl]) if mu else f.c[fl]
        nu = np.maximum(f.eta, f.eta_bulk)[fl] / f.rho[fl]
        if self.params.viscosity == "pair":  # the conduction operator's limit (sph.viscosity)
            nu = pair_diffusivity(f.eta[fl], f.eta_bulk[fl], f.rho[fl], self.dim) * (C_VISCOUS / C_CONDUCTIVE)
        return stable_step(self.kernel.dr, c, np.linalg.norm(v[fl], axis=1), nu,
                           f.kappa[fl] / (f.rho[fl] * cv), np.linalg.norm(f.accel[fl], axis=1))

    # conserved quantities ----------------------------------------------------
    def totals(self, y: np.ndarray) -> dict:
        """Mass, momentum, kinetic and internal energy of the fluid particles at ``y``
        (with energy weights, every one weighted: the conserved totals)."""
        _, v, e = unpack(np.asarray(y, dtype=np.float64), self.n, self.dim, self.n_history)
        fl = self.fluid
        m = self.m[fl] * (1.0 if self.weight is None else self.weight[fl])
        kin = 0.5 * float(np.sum(m[:, None] * v[fl] ** 2))
        internal = float(np.sum(m * e[fl]))
        return {"mass": float(m.sum()), "momentum": (m[:, None] * v[fl]).sum(axis=0),
                "kinetic": kin, "internal": internal, "energy": kin + internal}


def make_system(state: SPHState, params: SPHParams):
    """The right-hand side of ``params.formulation``: :class:`SPHSystem` or
    :class:`sph.total_lagrangian.TotalLagrangianSystem` (same interface for a solid's drivers)."""
    if params.formulation == "total-lagrangian":
        from .total_lagrangian import TotalLagrangianSystem  # it builds on this module

        return TotalLagrangianSystem(state, params)
    return SPHSystem(state, params)
