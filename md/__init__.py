"""Molecular dynamics engine: pair potentials, neighbour lists, NVE and Gaussian
isokinetic integration, grips and a Langevin bath on atom groups, observables.
Reduced units eps = sigma = m = k = 1.

Public names are re-exported here; see the README for the glossary.
"""

from .potentials import HolianLJ, LennardJones, PairPotential, Posch, make_potential
from .loading import Grip, Langevin
from .state import MDState, triangular_lattice, maxwell_velocities, lattice_state
from .integrators import VelocityVerlet, GaussianIsokinetic
from .simulation import Simulation, SimulationUnstable, Trajectory

__all__ = [
    "PairPotential", "Posch", "LennardJones", "HolianLJ", "make_potential", "Grip", "Langevin",
    "MDState", "triangular_lattice", "maxwell_velocities",
    "lattice_state", "VelocityVerlet", "GaussianIsokinetic", "Simulation",
    "SimulationUnstable", "Trajectory",
]
