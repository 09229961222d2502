r"""MD state and initial conditions.

Conventions (reduced units eps = sigma = m = k = 1): the kinetic temperature is
:math:`kT = 2K/(d N)` with :math:`K = \sum m v^2/2` in ``d`` dimensions, the
paper's :math:`K = N kT` in 2D.  The total momentum is set to zero; the
``d`` centre-of-mass degrees of freedom are not subtracted (LAMMPS's ``temp``
uses ``dN - d``; see :mod:`hybrid.lammps`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid.core.box import Box


@dataclass(eq=False)
class MDState:
    """Positions ``x`` (n, dim), velocities ``v`` (n, dim), masses ``m`` (n,), box, time."""

    x: np.ndarray
    v: np.ndarray
    m: np.ndarray
    box: Box
    t: float = 0.0
    step: int = 0

    @property
    def n(self) -> int:
        return int(self.x.shape[0])

    @property
    def dim(self) -> int:
        return int(self.x.shape[1])

    def kinetic_energy(self) -> float:
        return float(0.5 * np.sum(self.m[:, None] * self.v * self.v))

    def kT(self) -> float:
        """Kinetic temperature ``2K/(dim N)``."""
        return 2.0 * self.kinetic_energy() / (self.dim * self.n)

    def copy(self) -> "MDState":
        return MDState(self.x.copy(), self.v.copy(), self.m.copy(), self.box, self.t, self.step)


def lattice_shape(n: int) -> tuple[int, int]:
    """Columns and rows ``(nx, ny)``, ``nx * ny = n``, ``ny`` even, box closest to square."""
    best = None
    for ny in range(2, n + 1, 2):
        if n % ny:
            continue
        nx = n // ny
        aspect = abs(np.log(nx / (ny * np.sqrt(3) / 2)))
        if best is None or aspect < best[0]:
            best = (aspect, nx, ny)
    if best is None or best[1] < 2:
        raise ValueError(f"n: a triangular lattice needs n = nx * ny with ny even and nx, ny >= 2, got {n}")
    return best[1], best[2]


def triangular_lattice(n: int, rho: float) -> tuple[np.ndarray, Box]:
    """Positions of a 2D triangular lattice of ``n`` sites at number density ``rho``.

    Rows are ``a sqrt(3)/2`` apart with alternate rows shifted by ``a/2``;
    ``a = (2 / (sqrt(3) rho))^(1/2)`` so that ``n / (Lx Ly) = rho`` exactly.
    """
    if not (rho > 0 and np.isfinite(rho)):
        raise ValueError(f"rho: must be > 0, got {rho}")
    nx, ny = lattice_shape(n)
    a = np.sqrt(2.0 / (np.sqrt(3.0) * rho))
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
    x = a * (i + 0.5 * (j % 2) + 0.25)
    y = a * np.sqrt(3.0) / 2.0 * (j + 0.5)
    pos = np.column_stack([x.ravel(), y.ravel()]).astype(np.float64)
    return pos, Box([nx * a, ny * a * np.sqrt(3.0) / 2.0])


def maxwell_velocities(m: np.ndarray, dim: int, kT: float, rng: np.random.Generator) -> np.ndarray:
    """Maxwell-Boltzmann velocities, zero total momentum, scaled to exactly ``kT``."""
    if not (kT > 0 and np.isfinite(kT)):
        raise ValueError(f"kT: must be > 0, got {kT}")
    n = m.shape[0]
    v = rng.normal(size=(n, dim)) / np.sqrt(m)[:, None]
    v -= (m[:, None] * v).sum(axis=0) / m.sum()
    k = 0.5 * np.sum(m[:, None] * v * v)
    v *= np.sqrt(0.5 * dim * n * kT / k)
    return v


def lattice_state(n: int, rho: float, kT: float, seed: int = 0, jitter: float = 0.05,
                  mass: float = 1.0) -> MDState:
    """Triangular lattice at ``rho`` with Maxwell velocities at ``kT``.

    ``jitter`` displaces each atom uniformly by up to ``jitter * a`` per axis
    (seeded), so that runs from different seeds differ from the first step.  It
    does not guarantee contacts: below rho ~ 1.07 the lattice spacing exceeds
    sigma and all forces start at zero.  Our isokinetic kick reduces to free
    flight then (a = b = 0); LAMMPS's ``fix nvk`` returns 0/0, which
    :mod:`hybrid.lammps.md` avoids by free flight to the first contact.
    """
    rng = np.random.default_rng(seed)
    x, box = triangular_lattice(n, rho)
    a = np.sqrt(2.0 / (np.sqrt(3.0) * rho))
    x = box.wrap(x + jitter * a * rng.uniform(-1.0, 1.0, size=x.shape))
    m = np.full(n, float(mass))
    v = maxwell_velocities(m, 2, kT, rng)
    return MDState(x, v, m, box)
