r"""Time integrators for the MD engine, as velocity "kicks" around a position drift.

Both integrators use the same splitting ``kick(dt/2) - drift(dt) - forces - kick(dt/2)``;
they differ only in the kick.

* :class:`VelocityVerlet`: :math:`\mathbf v \leftarrow \mathbf v + (h/m)\mathbf F`
  (NVE, symplectic, energy error :math:`O(dt^2)`).
* :class:`GaussianIsokinetic`: the Gaussian isokinetic equations of motion
  :math:`\dot{\mathbf v} = \mathbf F/m - \zeta \mathbf v`,
  :math:`\zeta = \sum \mathbf F\cdot\mathbf v / \sum m v^2`, with the forces held
  fixed over the kick, have the closed-form solution of Zhang [1] (the scheme
  of LAMMPS ``fix nvk``):

  .. math::
      \mathbf v(h) = [\mathbf v + (\mathbf F/m)\, s(h)] / \dot s(h),\quad
      s = \frac{a}{b}(\cosh\sqrt b h - 1) + \frac{\sinh\sqrt b h}{\sqrt b},\quad
      \dot s = \frac{a}{\sqrt b}\sinh\sqrt b h + \cosh\sqrt b h,

  with :math:`a = \sum \mathbf F\cdot\mathbf v/\sum m v^2`,
  :math:`b = \sum F^2/m / \sum m v^2`.  It conserves the kinetic energy exactly in
  exact arithmetic; a rescale to the target K (folded into the update) removes
  the round-off random walk, so K is constant to machine precision.  We prefer this to the paper's RK4
  with the Gaussian friction because RK4 keeps K only to :math:`O(dt^5)` per step,
  is not time-reversible, and costs four force evaluations per step.

References
----------
1. F. Zhang, J. Chem. Phys. 106, 6102 (1997), doi:10.1063/1.473273
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@njit(cache=True)
def nve_kick(v, f, minv, h):
    """``v += h F/m``."""
    n, dim = v.shape
    for i in range(n):
        for a in range(dim):
            v[i, a] += h * minv[i] * f[i, a]


@njit(cache=True)
def kick(isokinetic, v, f, m, minv, h, k_target):
    """Half-step velocity update of either integrator (``k_target`` used if isokinetic)."""
    if isokinetic:
        isokinetic_kick(v, f, m, minv, h, k_target)
    else:
        nve_kick(v, f, minv, h)


@njit(cache=True)
def _sinhc(q):
    return 1.0 + q * q / 6.0 if q < 1e-4 else np.sinh(q) / q


@njit(cache=True)
def isokinetic_kick(v, f, m, minv, h, k_target):
    """Zhang's exact Gaussian-isokinetic velocity update over ``h``, then rescale to ``k_target``."""
    n, dim = v.shape
    mvv = 0.0
    fv = 0.0
    ffm = 0.0
    for i in range(n):
        for a in range(dim):
            mvv += m[i] * v[i, a] * v[i, a]
            fv += f[i, a] * v[i, a]
            ffm += f[i, a] * f[i, a] * minv[i]
    a_ = fv / mvv
    b_ = ffm / mvv
    q = np.sqrt(b_) * h
    # s = a h^2/2 sinhc(q/2)^2 + h sinhc(q);  sdot = a h sinhc(q) + cosh(q)  (stable as b -> 0)
    sh = _sinhc(0.5 * q)
    s = 0.5 * a_ * h * h * sh * sh + h * _sinhc(q)
    sdot = a_ * h * _sinhc(q) + np.cosh(q)
    # sum m v'^2 after the update follows from the same three sums, so the exact
    # rescale to k_target folds into the single update pass
    mvv_new = (mvv + 2.0 * s * fv + s * s * ffm) / (sdot * sdot)
    c = np.sqrt(2.0 * k_target / mvv_new) / sdot
    cs = c * s
    for i in range(n):
        for a in range(dim):
            v[i, a] = c * v[i, a] + cs * minv[i] * f[i, a]


@dataclass(frozen=True)
class VelocityVerlet:
    """Velocity-Verlet NVE integration with time step ``dt`` [sigma (m/eps)^(1/2)]."""

    dt: float
    isokinetic = False
    name = "nve"

    def __post_init__(self):
        if not (self.dt > 0 and np.isfinite(self.dt)):
            raise ValueError(f"dt: must be > 0, got {self.dt}")

    def todict(self) -> dict:
        return {"integrator": self.name, "dt": self.dt}


@dataclass(frozen=True)
class GaussianIsokinetic(VelocityVerlet):
    """Exactly isokinetic (Gaussian thermostat) integration, Zhang's splitting; see module doc."""

    isokinetic = True
    name = "isokinetic"
