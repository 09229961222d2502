"""Smoothed-particle hydrodynamics engine after Hoover & Hoover (sections 3, 4, 6, 7).

Public names are re-exported here: the state (:mod:`sph.state`), parameters and
right-hand side (:mod:`sph.system`; a background pressure that varies in space, :mod:`sph.background`; :func:`make_system` also builds the total-Lagrangian solid of
:mod:`sph.total_lagrangian`), the RK4 driver (:mod:`sph.simulation`),
materials (:mod:`sph.material`: equation of state plus stress law), transport laws,
equations of state and wall geometries.  Weight functions live in
:mod:`hybrid.core.kernels` (shared with ``md`` and ``coupling``).
"""

from hybrid.core.kernels import WeightFunction

from .background import BackgroundProfile
from .boundaries import boundary_energies, channel, lattice_mass, square_lattice
from .clamp import Clamp
from .eos import PAPER, IdealGas2D, IsentropicGas, LinearEOS, MieGruneisen, QuadraticEOS
from .material import Material, StressLaw, cauchy_born, elastic, newtonian, relaxation
from .simulation import History, SPHSimulation, SPHUnstable
from .state import SPHState, history, pack, unpack
from .system import Fields, SPHParams, SPHSystem, make_system
from .timestep import StableStep, stable_step
from .transport import KinematicTransport, Transport

__all__ = [
    "WeightFunction", "BackgroundProfile", "Clamp", "boundary_energies", "channel", "lattice_mass", "square_lattice", "PAPER",
    "IdealGas2D", "IsentropicGas", "LinearEOS", "MieGruneisen", "QuadraticEOS", "Material", "StressLaw",
    "cauchy_born", "elastic", "newtonian", "relaxation",
    "History", "SPHSimulation", "SPHUnstable", "SPHState", "history", "pack", "unpack", "Fields",
    "SPHParams", "SPHSystem", "make_system", "StableStep", "stable_step",
    "KinematicTransport", "Transport",
]
