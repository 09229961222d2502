"""Rectangular simulation box, periodic or bounded along each axis.

The dimension is the length of ``lengths`` (2 or 3); every kernel takes it from the
array shapes, so one code path serves 2D and 3D.  Coordinates live in
``[0, L_a)`` along each axis.  Lengths are in units of sigma (MD) or of the SPH
reference length; both are reduced units.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit


@njit(cache=True)
def wrap_inplace(x, lengths, periodic):
    """Map coordinates into ``[0, L_a)`` along periodic axes, in place.

    Parameters
    ----------
    x : ndarray, shape (n, dim)
    lengths : ndarray, shape (dim,)
    periodic : ndarray of bool, shape (dim,)
    """
    n, dim = x.shape
    for a in range(dim):
        if not periodic[a]:
            continue
        L = lengths[a]
        for i in range(n):
            y = x[i, a]
            if y < 0.0 or y >= L:  # rare: only atoms that crossed since the last wrap
                y -= L * np.floor(y / L)
                if y >= L:  # floor round-off at the upper edge
                    y -= L
                elif y < 0.0:  # ... and at the lower edge (x a multiple of L, x/L rounded down)
                    y = y + L if y + L < L else 0.0
                x[i, a] = y


@dataclass(frozen=True)
class Box:
    """An axis-aligned box ``[0, L_x) x [0, L_y) (x [0, L_z))``.

    Parameters
    ----------
    lengths : sequence of float
        Edge lengths [sigma]; their number sets the dimension (2 or 3).
    periodic : sequence of bool, optional
        Periodicity per axis; all periodic by default.
    """

    lengths: np.ndarray
    periodic: np.ndarray = field(default=None)

    def __post_init__(self):
        lengths = np.array(self.lengths, dtype=np.float64).ravel()
        if lengths.size not in (1, 2, 3):
            raise ValueError(f"box: dimension must be 1, 2 or 3, got {lengths.size}")
        if not np.all(np.isfinite(lengths)) or np.any(lengths <= 0):
            raise ValueError(f"box: lengths must be finite and > 0, got {lengths.tolist()}")
        periodic = (np.ones(lengths.size, dtype=np.bool_) if self.periodic is None
                    else np.array(self.periodic, dtype=np.bool_).ravel())
        if periodic.size != lengths.size:
            raise ValueError("box: periodic must have one flag per axis")
        lengths.flags.writeable = False
        periodic.flags.writeable = False
        object.__setattr__(self, "lengths", lengths)
        object.__setattr__(self, "periodic", periodic)

    @property
    def dim(self) -> int:
        return int(self.lengths.size)

    @property
    def volume(self) -> float:
        """Area in 2D, volume in 3D [sigma^dim]."""
        return float(np.prod(self.lengths))

    def wrap(self, x: np.ndarray) -> np.ndarray:
        """A wrapped copy of positions ``x`` (shape (n, dim))."""
        y = np.array(x, dtype=np.float64, copy=True)
        wrap_inplace(y, self.lengths, self.periodic)
        return y

    def todict(self) -> dict:
        return {"lengths": self.lengths.tolist(), "periodic": self.periodic.tolist()}
