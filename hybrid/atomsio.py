"""Atomistic output through ASE: extended XYZ frames that OVITO and ASE read.

2D states are written with z = 0 and a thin third cell vector, periodic flags taken
from the box (``pbc`` along z is False).  Velocities go in the ``momenta`` array
(m v, reduced units) and any per-particle fields given are added as extra columns,
e.g. SPH density or internal energy.  Reading back: ``ase.io.read(path, index=":")``.
"""

from __future__ import annotations

import os

import numpy as np


def ASE_PARALLEL_WORLD_HOOK():  # noqa: N802 (the name ASE looks up)
    """ASE's MPI world: none, serial ASE.  The lammps module imports mpi4py, and ASE, finding it,
    would otherwise make its I/O collective (and warn); here the caller decides who writes
    (under ``mpirun``, rank 0 alone: :mod:`hybrid.lammps.parallel`)."""
    return None


def to_atoms(x: np.ndarray, lengths: np.ndarray, periodic: np.ndarray, v: np.ndarray | None = None,
             m: np.ndarray | None = None, symbol: str = "Ar", **fields):
    """An :class:`ase.Atoms` for positions ``x`` (n, dim) in a box of edge ``lengths``."""
    from ase import Atoms

    n, dim = x.shape
    pos = np.zeros((n, 3))
    pos[:, :dim] = x
    cell = np.diag(np.concatenate([lengths, np.ones(3 - dim)]))
    pbc = np.concatenate([periodic, np.zeros(3 - dim, dtype=bool)])
    atoms = Atoms(symbols=[symbol] * n, positions=pos, cell=cell, pbc=pbc)
    mass = np.ones(n) if m is None else np.asarray(m, float)
    atoms.set_masses(mass)
    if v is not None:
        mom = np.zeros((n, 3))
        mom[:, :dim] = mass[:, None] * v
        atoms.set_momenta(mom)
    for name, values in fields.items():
        atoms.new_array(name, np.asarray(values, dtype=float))
    return atoms


def write_extxyz(path: str, x, lengths, periodic, v=None, m=None, append: bool = False,
                 info: dict | None = None, **fields) -> None:
    """Write (or append) one extxyz frame; ``info`` goes into the comment line."""
    os.environ.setdefault("ASE_PARALLEL_WORLD_HOOK", __name__)  # read when ase.parallel is imported
    import ase.io

    atoms = to_atoms(np.asarray(x, float), np.asarray(lengths, float), np.asarray(periodic, bool),
                     v, m, **fields)
    atoms.info.update(info or {})
    # parallel=False too, should ASE have been imported before the hook was named
    ase.io.write(path, atoms, format="extxyz", append=append, parallel=False)
