r"""Stable time-step estimate for the RK4-integrated SPH equations.

Four limits, each the smallest over the particles, with ``dr`` the full support
radius of the weight function:

.. math::
    dt_\mathrm{sound} = C_s\,\frac{dr}{c + |v|},\qquad
    dt_\mathrm{visc} = C_\nu\,\frac{dr^2}{\nu},\qquad
    dt_\mathrm{cond} = C_\chi\,\frac{dr^2}{\chi},\qquad
    dt_\mathrm{force} = C_a\sqrt{dr/|a|},

with :math:`\nu = \max(\eta, \eta_b)/\rho`, :math:`\chi = \kappa/(\rho c_v)`; for an
elastic solid ``c`` is the longitudinal wave speed, :math:`c_l^2 = c^2 + 2(1 - 1/d)\mu/\rho`
(:meth:`sph.SPHSystem.stable_step`; the solid's checks run at or below it, its margin was not
measured).
The constants (:math:`C_s = 0.4`, :math:`C_\nu = 0.25`, :math:`C_\chi = 0.06`,
:math:`C_a = 0.25`) were set against the measured RK4 stability limits of a
perturbed 10 x 10 square lattice (ideal gas, ``dr`` = 2 and 3 spacings, all three
weight functions, each mechanism alone and sound + viscosity + conduction
together at equal estimated limits).  The measured limit over the estimate was
1.9 to 2.5 for the combined cases, 2.2 to 2.6 for sound alone, 2.0 to 3.3 for
conduction alone and 2.5 to 5 for viscosity alone (the two-step viscous operator
is less stiff than the one-step conduction operator).
``tests/test_sph_timestep.py`` checks stability at the estimate and blow-up at
three times it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

C_SOUND, C_VISCOUS, C_CONDUCTIVE, C_FORCE = 0.4, 0.25, 0.06, 0.25


@dataclass(frozen=True)
class StableStep:
    """The stable-step estimate and its four limits (``inf`` where a mechanism is absent)."""

    sound: float
    viscous: float
    conductive: float
    force: float

    @property
    def dt(self) -> float:
        return min(self.sound, self.viscous, self.conductive, self.force)

    @property
    def limiting(self) -> str:
        limits = {"sound": self.sound, "viscous": self.viscous, "conductive": self.conductive,
                  "force": self.force}
        return min(limits, key=limits.get)

    def check(self, dt: float) -> None:
        """Raise ``ValueError`` (one line) if ``dt`` exceeds the estimate."""
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: must be finite and > 0, got {dt}")
        if dt > self.dt:
            raise ValueError(f"dt: must be <= {self.dt:.4g} (stable limit set by {self.limiting}: "
                             f"sound {self.sound:.3g}, viscous {self.viscous:.3g}, conductive "
                             f"{self.conductive:.3g}, force {self.force:.3g}), got {dt:g}")

    def todict(self) -> dict:
        return {"dt": self.dt, "limiting": self.limiting, "sound": self.sound,
                "viscous": self.viscous, "conductive": self.conductive, "force": self.force}


def _smallest(num: float, den: np.ndarray) -> float:
    den = np.asarray(den, dtype=np.float64)
    top = float(np.max(den)) if den.size else 0.0
    return num / top if top > 0 else np.inf


def stable_step(dr: float, c, speed, nu, chi, accel) -> StableStep:
    """Stable-step limits from per-particle sound speed, speed, diffusivities and |acceleration|."""
    return StableStep(sound=_smallest(C_SOUND * dr, np.asarray(c) + np.asarray(speed)),
                      viscous=_smallest(C_VISCOUS * dr * dr, nu),
                      conductive=_smallest(C_CONDUCTIVE * dr * dr, chi),
                      force=C_FORCE * np.sqrt(dr) * _smallest(1.0, np.sqrt(accel)))
