"""Atomistic output through ASE: extended XYZ frames that OVITO and ASE read.

2D states are written with z = 0 and a thin third cell vector, periodic flags taken
from the box (``pbc`` along z is False).  Velocities go in the ``momenta`` array
(m v, reduced units) and any per-particle fields given are added as extra columns,
e.g. SPH density or internal energy.  Reading back: ``ase.io.read(path, index=":")``.
"""

from __future__ import annotations

import numpy as np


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
    import ase.io

    atoms = to_atoms(np.asarray(x, float), np.asarray(lengths, float), np.asarray(periodic, bool),
                     v, m, **fields)
    atoms.info.update(info or {})
    # parallel=False: the caller decides who writes (under mpirun, rank 0 alone); ASE's own
    # MPI-aware default would call collectives that the other ranks are not taking part in
    ase.io.write(path, atoms, format="extxyz", append=append, parallel=False)
