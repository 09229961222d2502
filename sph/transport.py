r"""Transport laws: shear and bulk viscosity and heat conductivity per particle.

Two laws, step 4 of the paper's program:

* :class:`Transport` — constant :math:`\eta`, :math:`\eta_b`, :math:`\kappa` (the
  paper's ideal-gas tests);
* :class:`KinematicTransport` — constant kinematic viscosities :math:`\nu`,
  :math:`\nu_b` and thermal diffusivity :math:`\chi` (the Rayleigh-Benard run), so
  :math:`\eta = \rho\nu`, :math:`\eta_b = \rho\nu_b`,
  :math:`\kappa = \rho c_v\chi` with :math:`c_v = (\partial e/\partial kT)_\rho` from
  the equation of state.

Both give ``coefficients(rho, e, eos) -> (eta, eta_bulk, kappa)`` as arrays of
shape (n,), evaluated at every right-hand-side call.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np


def _check_nonnegative(**values) -> None:
    for key, val in values.items():
        if not (isinstance(val, (int, float)) and np.isfinite(val) and val >= 0):
            raise ValueError(f"{key}: must be a finite number >= 0, got {val!r}")


@dataclass(frozen=True)
class Transport:
    """Constant shear viscosity ``eta``, bulk viscosity ``eta_bulk`` and conductivity ``kappa``."""

    eta: float = 0.0
    eta_bulk: float = 0.0
    kappa: float = 0.0

    def __post_init__(self):
        _check_nonnegative(eta=self.eta, eta_bulk=self.eta_bulk, kappa=self.kappa)

    @property
    def viscous(self) -> bool:
        return self.eta > 0 or self.eta_bulk > 0

    @property
    def conducting(self) -> bool:
        return self.kappa > 0

    def coefficients(self, rho, e, eos) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = np.shape(rho)[0]
        return np.full(n, float(self.eta)), np.full(n, float(self.eta_bulk)), np.full(n, float(self.kappa))

    def todict(self) -> dict:
        return {"law": "constant", **asdict(self)}


@dataclass(frozen=True)
class KinematicTransport:
    """Constant kinematic viscosities ``nu``, ``nu_bulk`` and thermal diffusivity ``chi``."""

    nu: float = 0.0
    nu_bulk: float = 0.0
    chi: float = 0.0

    def __post_init__(self):
        _check_nonnegative(nu=self.nu, nu_bulk=self.nu_bulk, chi=self.chi)

    @property
    def viscous(self) -> bool:
        return self.nu > 0 or self.nu_bulk > 0

    @property
    def conducting(self) -> bool:
        return self.chi > 0

    def coefficients(self, rho, e, eos) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rho = np.asarray(rho, dtype=np.float64)
        kappa = rho * eos.heat_capacity(rho, e) * self.chi if self.chi > 0 else np.zeros_like(rho)
        return rho * self.nu, rho * self.nu_bulk, kappa

    def todict(self) -> dict:
        return {"law": "kinematic", **asdict(self)}
