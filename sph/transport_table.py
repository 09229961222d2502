r"""Transport law tabulated from MD: :math:`\eta`, :math:`\eta_b`, :math:`\kappa` on a (rho, kT) grid.

The SPH transport-law interface is the one of :mod:`sph.transport`:
``coefficients(rho, e, eos) -> (eta, eta_bulk, kappa)`` (arrays of shape (n,)) plus
``viscous``, ``conducting`` and ``todict()``.  :class:`TransportTable` implements it
for coefficients measured by MD (``examples/transport_coefficients.py``): the
temperature comes from the equation of state, :math:`kT = T(\rho, e)`, and each
coefficient is interpolated bilinearly in :math:`(\rho, kT)`,

.. math::
    f(\rho, kT) = \sum_{a,b\in\{0,1\}} w_a(\rho)\, w_b(kT)\, f_{i+a,\,j+b},

clamped to the grid edges (a warning is issued once when a point lies outside the
grid).  An axis with a single value makes the coefficient constant along it, without
a warning (a one-point table is a constant law).

HDF5 layout ``hybrid-transport/1`` of the group (default ``/transport``, so that it
can sit beside the EOS table in the same file)::

    /transport             attrs: layout, created, method (text), provenance keys
    /transport/rho (nr,)   /transport/kT (nt,)
    /transport/<c>         (nr, nt) for c in eta, eta_bulk, kappa; <c>_err beside each
                           (standard errors, NaN where unknown)
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

LAYOUT = "hybrid-transport/1"
COEFFICIENTS = ("eta", "eta_bulk", "kappa")


def _weights(grid: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Left index and right weight of ``x`` in ``grid`` (clamped), for linear interpolation."""
    if grid.size == 1:
        return np.zeros(x.shape, np.int64), np.zeros(x.shape)
    xc = np.clip(x, grid[0], grid[-1])
    i = np.clip(np.searchsorted(grid, xc, side="right") - 1, 0, grid.size - 2)
    return i, (xc - grid[i]) / (grid[i + 1] - grid[i])


@dataclass(frozen=True, eq=False)
class TransportTable:
    """Shear and bulk viscosity and conductivity on a grid ``rho`` (nr,) x ``kT`` (nt,).

    ``eta``, ``eta_bulk``, ``kappa`` have shape (nr, nt) [reduced units: eta in
    (m eps)^(1/2)/sigma^(d-1), kappa in k (eps/m)^(1/2)/sigma^(d-2)]; ``errors`` maps
    each name to its standard errors; ``meta`` records how they were measured.
    """

    rho: np.ndarray
    kT: np.ndarray
    eta: np.ndarray
    eta_bulk: np.ndarray
    kappa: np.ndarray
    errors: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    name: str = "md-table"
    _warned: list = field(default_factory=list, repr=False)

    def __post_init__(self):
        for key in ("rho", "kT"):
            g = np.atleast_1d(np.asarray(getattr(self, key), dtype=np.float64))
            if g.ndim != 1 or not np.all(np.isfinite(g)) or np.any(np.diff(g) <= 0):
                raise ValueError(f"{key}: must be a strictly increasing 1-D grid, got {g.tolist()}")
            object.__setattr__(self, key, g)
        shape = (self.rho.size, self.kT.size)
        for key in COEFFICIENTS:
            c = np.asarray(getattr(self, key), dtype=np.float64).reshape(shape)
            if not (np.all(np.isfinite(c)) and np.all(c >= 0)):
                raise ValueError(f"{key}: must be finite and >= 0 at every grid point, got {c.tolist()}")
            object.__setattr__(self, key, c)

    @property
    def viscous(self) -> bool:
        return bool(np.any(self.eta > 0) or np.any(self.eta_bulk > 0))

    @property
    def conducting(self) -> bool:
        return bool(np.any(self.kappa > 0))

    def _check(self, rho, kT) -> None:
        if self._warned:
            return
        for label, val, grid in (("rho", rho, self.rho), ("kT", kT, self.kT)):
            if val.size and grid.size > 1 and (val.min() < grid[0] - 1e-12 or val.max() > grid[-1] + 1e-12):
                self._warned.append(label)
                warnings.warn(f"{self.name}: {label} in [{val.min():.4g}, {val.max():.4g}] lies outside "
                              f"the table [{grid[0]:.4g}, {grid[-1]:.4g}]; using the edge values",
                              RuntimeWarning, stacklevel=3)
                return

    def at(self, rho, kT) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(eta, eta_bulk, kappa)`` at density ``rho`` and temperature ``kT`` (broadcast)."""
        rho, kT = np.broadcast_arrays(np.asarray(rho, dtype=np.float64), np.asarray(kT, dtype=np.float64))
        self._check(rho, kT)
        i, wr = _weights(self.rho, rho)
        j, wt = _weights(self.kT, kT)
        i1 = np.minimum(i + 1, self.rho.size - 1)
        j1 = np.minimum(j + 1, self.kT.size - 1)

        def interp(c):
            return ((1 - wr) * ((1 - wt) * c[i, j] + wt * c[i, j1])
                    + wr * ((1 - wt) * c[i1, j] + wt * c[i1, j1]))

        return interp(self.eta), interp(self.eta_bulk), interp(self.kappa)

    def coefficients(self, rho, e, eos) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The SPH transport-law call: ``kT = eos.temperature(rho, e)``, then :meth:`at`."""
        rho = np.asarray(rho, dtype=np.float64)
        return self.at(rho, eos.temperature(rho, e))

    def todict(self) -> dict:
        out = {"law": "table", "name": self.name, "rho": self.rho.tolist(), "kT": self.kT.tolist()}
        out.update({key: getattr(self, key).tolist() for key in COEFFICIENTS})
        return out

    def write(self, path, group: str = "transport", attrs: dict | None = None) -> None:
        """Write (replace) the HDF5 group ``group`` of ``path`` in the layout of the module doc."""
        import h5py

        with h5py.File(path, "a") as f:
            if group in f:
                del f[group]
            g = f.create_group(group)
            g.attrs["layout"] = LAYOUT
            g.attrs["name"] = self.name
            for key, val in {**self.meta, **(attrs or {})}.items():
                g.attrs[key] = val
            g.create_dataset("rho", data=self.rho)
            g.create_dataset("kT", data=self.kT)
            for key in COEFFICIENTS:
                g.create_dataset(key, data=getattr(self, key))
                err = self.errors.get(key)
                g.create_dataset(f"{key}_err", data=np.full(self.eta.shape, np.nan) if err is None
                                 else np.asarray(err, dtype=np.float64).reshape(self.eta.shape))

    @classmethod
    def read(cls, path, group: str = "transport") -> "TransportTable":
        """Read a table written by :meth:`write` (for example beside an EOS table)."""
        import h5py

        with h5py.File(path, "r") as f:
            if group not in f:
                raise ValueError(f"transport: no group /{group} in {path}")
            g = f[group]
            layout = g.attrs.get("layout")
            layout = layout.decode() if isinstance(layout, bytes) else layout
            if layout != LAYOUT:
                raise ValueError(f"transport: layout must be {LAYOUT!r}, got {layout!r} in {path}")
            data = {key: g[key][()] for key in ("rho", "kT") + COEFFICIENTS}
            errors = {key: g[f"{key}_err"][()] for key in COEFFICIENTS}
            meta = {k: v for k, v in g.attrs.items() if k not in ("layout", "name")}
            name = g.attrs.get("name", "md-table")
        return cls(**data, errors=errors, meta=meta, name=str(name))
