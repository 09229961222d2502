r"""The classic fourth-order Runge-Kutta step, shared by SPH and the Lyapunov tools.

.. math::
    k_1 = F(t, y),\ k_2 = F(t + \tfrac{h}{2}, y + \tfrac{h}{2}k_1),\ k_3 = F(t + \tfrac{h}{2}, y + \tfrac{h}{2}k_2),\ k_4 = F(t + h, y + h k_3),\quad
    y \leftarrow y + \tfrac{h}{6}(k_1 + 2k_2 + 2k_3 + k_4).

The state is any numpy array (a flat vector, an (n, dim) block, or a stack of
trajectories); ``rhs(t, y)`` returns the time derivative, same shape as ``y``
(``t`` lets programmed boundaries move).  The stepper does array arithmetic
only, so an engine's cost is its ``rhs``.
"""

from __future__ import annotations

from typing import Callable

import numpy as np


def rk4_step(rhs: Callable[[float, np.ndarray], np.ndarray], t: float, y: np.ndarray,
             h: float) -> np.ndarray:
    """One classic RK4 step from ``(t, y)`` of size ``h``; returns the new state (``y`` unchanged)."""
    k1 = rhs(t, y)
    k2 = rhs(t + 0.5 * h, y + (0.5 * h) * k1)
    k3 = rhs(t + 0.5 * h, y + (0.5 * h) * k2)
    k4 = rhs(t + h, y + h * k3)
    return y + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
