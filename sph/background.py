r"""A background pressure that varies along one axis: :math:`P_b(\mathbf x) = B(x_a)`.

The pair sums of the equation of motion see :math:`P - P_b` (the lattice's spurious shear
stiffness is proportional to the pressure in them, ~0.016-0.085 of it), and each particle gets
the exact continuum force of the background back,

.. math:: \dot{\mathbf v}_i = -\sum_j m_j\Big(\frac{P_i - B_i}{\rho_i^2} + \frac{P_j - B_j}{\rho_j^2}\Big)
          \nabla_i w_{ij} - \frac{\nabla B(\mathbf x_i)}{\rho_i} + \mathbf g,

so the continuum equations are unchanged (:math:`-\nabla P/\rho = -\nabla(P - B)/\rho - \nabla B/\rho`),
while a layer in hydrostatic balance, :math:`\nabla B = \rho\mathbf g`, leaves only its perturbation
:math:`P - B` in the pair sums (a constant :math:`P_b` cannot follow a stratified pressure).
The energy equation keeps the full compression work :math:`-(P/\rho)\langle\nabla\cdot\mathbf v\rangle`.
With the summation density (:math:`\dot\rho_i = \sum_j m_j\mathbf v_{ij}\cdot\nabla_i w_{ij}`)
the replacement changes :math:`\sum_i m_i(v_i^2/2 + e_i)` at the rate
:math:`-\sum_i [B_i\,d(m_i/\rho_i)/dt + (m_i/\rho_i)\,\nabla B_i\cdot\mathbf v_i]`, so

.. math:: \sum_i m_i\big(v_i^2/2 + e_i - \mathbf g\cdot\mathbf x_i\big) + \sum_i B(\mathbf x_i)\,m_i/\rho_i

is conserved exactly by the time-continuous equations (without walls; a constant :math:`B` gives the
:math:`P_b\sum m/\rho` of :class:`sph.SPHParams`).  Momentum: :math:`-\sum_i (m_i/\rho_i)\nabla B_i`
is an external force, like gravity; in a layer at rest between walls it balances the weight,
:math:`\int\nabla B\,dV = \int\rho\mathbf g\,dV`, and the walls carry what the fluid's
perturbation :math:`P - B` pushes on them.

:math:`B` is the piecewise cubic Hermite interpolant (C1, its derivative exact) through nodes
:math:`(h_k, B_k, B'_k)` along axis ``axis``; beyond the end nodes the end cubics continue.
For a hydrostatic background the nodes are the continuum profile, :math:`B'_k = \rho_k g_a`
(``background_pressure = "hydrostatic"`` of :mod:`hybrid.flows.cases`, whose rows are then
balanced for this form: a particle with :math:`\rho_i = \rho_h(x_i)` and :math:`P_i = B_i`
feels :math:`-\nabla B_i/\rho_i + \mathbf g = 0`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicHermiteSpline


@dataclass(frozen=True, eq=False)
class BackgroundProfile:
    """:math:`P_b = B(x_{axis})`, cubic Hermite through ``(height, pressure, slope)`` (module docstring).

    Parameters
    ----------
    axis : int
        The axis :math:`a` the background varies along (not a periodic one, :class:`sph.SPHSystem`).
    height, pressure, slope : sequences of float
        Nodes :math:`h_k` (strictly increasing, at least 2), :math:`B(h_k)` and :math:`B'(h_k)`.
    """

    axis: int
    height: tuple
    pressure: tuple
    slope: tuple
    _spline: CubicHermiteSpline = field(init=False, repr=False)
    _gradient: object = field(init=False, repr=False)

    def __post_init__(self):
        if not (isinstance(self.axis, (int, np.integer)) and 0 <= self.axis < 3):
            raise ValueError(f"background_pressure: axis must be 0, 1 or 2, got {self.axis!r}")
        h, P, s = (np.asarray(a, dtype=np.float64).ravel() for a in (self.height, self.pressure, self.slope))
        if h.size < 2 or P.size != h.size or s.size != h.size or not np.all(np.isfinite(np.r_[h, P, s])):
            raise ValueError("background_pressure: the profile needs at least 2 nodes of finite height, "
                             "pressure and slope, as many of each")
        if not np.all(np.diff(h) > 0):
            raise ValueError("background_pressure: the profile's heights must be strictly increasing")
        for key, a in (("axis", int(self.axis)), ("height", tuple(h)), ("pressure", tuple(P)), ("slope", tuple(s))):
            object.__setattr__(self, key, a)
        spline = CubicHermiteSpline(h, P, s)
        object.__setattr__(self, "_spline", spline)
        object.__setattr__(self, "_gradient", spline.derivative())

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:math:`B` (n,) and :math:`\\nabla B` (n, dim) at positions ``x`` (n, dim)."""
        y = x[:, self.axis]
        grad = np.zeros_like(x)
        grad[:, self.axis] = self._gradient(y)
        return self._spline(y), grad

    def todict(self) -> dict:
        return {"axis": self.axis, "height": list(self.height), "pressure": list(self.pressure),
                "slope": list(self.slope)}
