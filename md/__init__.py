"""Molecular dynamics engine: pair potentials, neighbour lists, NVE and Gaussian
isokinetic integration, observables.  Reduced units eps = sigma = m = k = 1.

Public names are re-exported here; see the README for the glossary.
"""

from .potentials import PairPotential, Posch
from .state import MDState, triangular_lattice, maxwell_velocities, lattice_state
from .integrators import VelocityVerlet, GaussianIsokinetic
from .simulation import Simulation, SimulationUnstable, Trajectory

__all__ = [
    "PairPotential", "Posch", "MDState", "triangular_lattice", "maxwell_velocities",
    "lattice_state", "VelocityVerlet", "GaussianIsokinetic", "Simulation",
    "SimulationUnstable", "Trajectory",
]
