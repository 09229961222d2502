r"""The paper's smoothed-particle Lyapunov case (Figure 5) as an ODE for :mod:`hybrid.core.lyapunov`.

Sixteen particles of a two-dimensional ideal gas (:math:`P = \rho e`), inviscid
and non-conducting, in a periodic :math:`4 \times \sqrt{12}` box, starting from
the 4 x 4 triangular arrangement (unit spacing), with Lucy's weight function
of range ``dr``.  The flat state ``(x, y, v_x, v_y, e)`` of every particle
(layout of :mod:`sph.state`) has 80 components; :meth:`sph.SPHSystem.rhs`
gives its time derivative and takes stacks of states (reference plus
satellites).  Ranges above half the box height (1.73) are the interesting
ones; the neighbour list includes every periodic image within ``dr``.

Two exact properties of this flow, used as checks:

* Entropy per particle: with the summation density and
  :math:`\dot e_i = (P_i/\rho_i^2)\,\dot\rho_i`, the ideal gas has
  :math:`\dot e_i = (e_i/\rho_i)\dot\rho_i`, so :math:`s_i = e_i/\rho_i` is a
  constant of the motion for every particle (:func:`entropies`).  The
  positions and velocities then move as a Hamiltonian system with the pair
  potential :math:`m_i m_j (s_i + s_j) w(r_{ij})` (section 7 of the paper).
* Phase-space divergence: only :math:`\partial\dot e_i/\partial e_i =
  \dot\rho_i/\rho_i` is non-zero, so :math:`\nabla\cdot F = \sum_i d\ln\rho_i/dt`
  (:func:`divergence`) and the sum of all 80 exponents over a run of length T
  is exactly :math:`\sum_i \ln[\rho_i(T)/\rho_i(0)]/T`, which tends to zero.

So the spectrum has 16 vanishing exponents from the entropies, 6 from energy,
time translation, momentum and centre-of-mass translation (as in MD), and 29
conjugate pairs :math:`\pm\lambda`.
"""

from __future__ import annotations

import numpy as np

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction

from .eos import IdealGas2D
from .state import SPHState, unpack
from .system import SPHParams, SPHSystem

#: Box of the paper's case: width 4, height sqrt(12) (4 rows of a unit triangular lattice).
BOX = (4.0, float(np.sqrt(12.0)))


def paper_gas(dr: float, internal: float = 16.0, kinetic: float = 1.0, seed: int = 1,
              kernel: str = "lucy") -> tuple[SPHSystem, np.ndarray]:
    """The 16-particle periodic ideal gas of Figure 5 and its initial flat state.

    Unit masses on the 4 x 4 triangular arrangement; equal internal energies
    ``e_i = internal / 16``; Gaussian random velocities (``seed``) with zero
    total momentum scaled to the kinetic energy ``kinetic``.  The paper's two
    cases are ``(internal, kinetic) = (16, 1)`` and ``(1, 16)``.
    """
    for name, value in (("dr", dr), ("internal", internal), ("kinetic", kinetic)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name}: must be > 0, got {value}")
    i, j = np.meshgrid(np.arange(4), np.arange(4), indexing="xy")
    x = np.column_stack([(i + 0.5 * (j % 2) + 0.25).ravel(), (np.sqrt(3.0) / 2.0 * (j + 0.5)).ravel()])
    v = np.random.default_rng(seed).standard_normal((16, 2))
    v -= v.mean(axis=0)
    v *= np.sqrt(kinetic / (0.5 * np.sum(v * v)))
    state = SPHState(x, v, internal / 16.0, 1.0, Box(BOX))
    system = SPHSystem(state, SPHParams(WeightFunction(kernel, float(dr), 2), eos=IdealGas2D()))
    return system, state.pack()


def _check(system: SPHSystem) -> None:
    p = system.params
    if not isinstance(p.eos, IdealGas2D) or p.transport.viscous or p.transport.conducting \
            or system.has_boundary:
        raise ValueError("system: divergence and entropies need an inviscid, non-conducting "
                         "ideal gas without boundary particles")


def divergence(system: SPHSystem, y: np.ndarray) -> float:
    r""":math:`\nabla\cdot F = \sum_i \dot\rho_i/\rho_i = -\sum_i \mathrm{tr}\langle\nabla v\rangle_i` at ``y``."""
    _check(system)
    return float(-np.trace(system.fields(y).grad_v, axis1=1, axis2=2).sum())


def entropies(system: SPHSystem, y: np.ndarray) -> np.ndarray:
    r"""The constants of motion :math:`s_i = e_i/\rho_i` (equal to :math:`P_i/\rho_i^2`), shape (n,)."""
    _check(system)
    return unpack(np.asarray(y, dtype=np.float64), system.n, system.dim)[2] / system.fields(y).rho
