r"""The classic fourth-order Runge-Kutta step, shared by SPH and the Lyapunov tools.

.. math::
    k_1 = F(t, y),\ k_2 = F(t + \tfrac{h}{2}, y + \tfrac{h}{2}k_1),\ k_3 = F(t + \tfrac{h}{2}, y + \tfrac{h}{2}k_2),\ k_4 = F(t + h, y + h k_3),\quad
    y \leftarrow y + \tfrac{h}{6}(k_1 + 2k_2 + 2k_3 + k_4).

The state is any numpy array (a flat vector, an (n, dim) block, or a stack of
trajectories); ``rhs(t, y)`` returns the time derivative, same shape as ``y``
(``t`` lets programmed boundaries move).  The stepper does array arithmetic
only, so an engine's cost is its ``rhs``.  A large flat float64 state (at least
``MIN_PER_THREAD`` numbers per thread) has its stage updates done by compiled loops on
numba's threads (one parallel region each), elementwise the same operations as the numpy
expressions, so the same numbers bit for bit on any thread count.
"""

from __future__ import annotations

from typing import Callable

import numba
import numpy as np
from numba import njit, prange, uint64

#: Fewest state numbers per thread of the threaded stage updates.
MIN_PER_THREAD = 50_000


@njit(parallel=True, cache=True)
def _axpy(y, a, k, out, nchunks):
    """``out = y + a * k``, threads over equal ranges."""
    n = y.shape[0]
    for c in prange(nchunks):
        for i in range(uint64(n * c // nchunks), uint64(n * (c + 1) // nchunks)):  # unsigned: no negative-index code
            out[i] = y[i] + a * k[i]


@njit(parallel=True, cache=True)
def _combine(y, b, k1, k2, k3, k4, out, nchunks):
    """``out = y + b * (k1 + 2 (k2 + k3) + k4)``, threads over equal ranges."""
    n = y.shape[0]
    for c in prange(nchunks):
        for i in range(uint64(n * c // nchunks), uint64(n * (c + 1) // nchunks)):
            out[i] = y[i] + b * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])


def _threads(y) -> int:
    if not (isinstance(y, np.ndarray) and y.ndim == 1 and y.dtype == np.float64 and y.flags.c_contiguous):
        return 1
    return max(1, min(numba.get_num_threads(), y.shape[0] // MIN_PER_THREAD))


def _flat(k, y) -> bool:
    return (isinstance(k, np.ndarray) and k.shape == y.shape and k.dtype == np.float64
            and k.flags.c_contiguous)


def _stage(y, a: float, k, nc: int):
    """``y + a k``: the numpy expression, or on ``nc`` > 1 threads the same elementwise."""
    if nc == 1 or not _flat(k, y):
        return y + a * k
    out = np.empty_like(y)
    _axpy(y, a, k, out, nc)
    return out


def _final(y, b: float, k1, k2, k3, k4, nc: int):
    """``y + b (k1 + 2 (k2 + k3) + k4)``: the numpy expression, or on ``nc`` > 1 threads the same elementwise."""
    if nc == 1 or not all(_flat(k, y) for k in (k1, k2, k3, k4)):
        return y + b * (k1 + 2.0 * (k2 + k3) + k4)
    out = np.empty_like(y)
    _combine(y, b, k1, k2, k3, k4, out, nc)
    return out


def rk4_step(rhs: Callable[[float, np.ndarray], np.ndarray], t: float, y: np.ndarray,
             h: float) -> np.ndarray:
    """One classic RK4 step from ``(t, y)`` of size ``h``; returns the new state (``y`` unchanged)."""
    nc = _threads(y)
    k1 = rhs(t, y)
    k2 = rhs(t + 0.5 * h, _stage(y, 0.5 * h, k1, nc))
    k3 = rhs(t + 0.5 * h, _stage(y, 0.5 * h, k2, nc))
    k4 = rhs(t + h, _stage(y, h, k3, nc))
    return _final(y, h / 6.0, k1, k2, k3, k4, nc)
