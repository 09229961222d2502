r"""The ledger: mass, momentum and energy of each zone and of the band at every coupling step.

Each coupling step ``k`` (interval :math:`[t_{k-1}, t_k]`) books one row.

MD zone (atoms, :math:`E = K + U + V_{edges}`):

* ``md_*`` -- totals after the exchange kick; ``md_E_pre`` is the energy just before it;
* ``outer_P``, ``outer_E`` -- what the outer wall gave in the interval (diffuse re-emissions
  plus its boundary-force impulse);
* ``band_P`` -- impulse of the band edge (reflections plus boundary force);
* ``edge_y``, ``edge_V`` -- the band edge's height after the piston move and the
  change of the edge potential energy that the move caused;
* ``kick_P``, ``kick_E`` -- what the exchange kick gave, :math:`-\mathbf P_{G\to F} - \mathbf I_{band}`
  and :math:`-E_{G\to F} - V_{edge}`, with its split into mean-motion energy ``kick_K`` and
  thermostat heat ``kick_Q``.

SPH zone (fluid particles, :math:`E = \sum m(v^2/2 + e)`):

* ``sph_*`` -- totals after the step;
* ``wall_P``, ``wall_E`` -- what the top wall gave;
* ``cross_P``, ``cross_E`` -- what crossed the interface from the MD side (the ghosts) into the fluid.

Band (for the record): the mass, momentum and kinetic energy of the atoms and of the
fluid particles inside it.

Identities, each checked by :meth:`Ledger.balance`:

.. math::
    \Delta\mathbf P_{MD} = \mathbf P_{outer} + \mathbf I_{band} + \mathbf P_{kick},\quad
    \Delta\mathbf P_{SPH} = \mathbf P_{wall} + \mathbf P_{G\to F},\quad
    \mathbf P_{kick} + \mathbf I_{band} + \mathbf P_{G\to F} = 0,

    E^{post}_{MD} - E^{pre}_{MD} = E_{kick} + V_{edge} = -E_{G\to F},

so :math:`\Delta(\mathbf P_{MD} + \mathbf P_{SPH}) = \mathbf P_{outer} + \mathbf P_{wall}` and no
momentum or energy is made or lost at the interface.  The engines' own time integration
is not exactly energy conserving (velocity Verlet: bounded :math:`O(dt^2)` error; RK4:
:math:`O(h^5)` per step).  The ledger books it as each zone's residual,

.. math::
    R_{MD} = E^{pre}_{MD,k} - E^{post}_{MD,k-1} - E_{outer},\qquad
    R_{SPH} = \Delta E_{SPH} - E_{wall} - E_{G\to F}.
"""

from __future__ import annotations

import numpy as np

#: Row fields: name -> width.
FIELDS = {
    "t": 1, "md_mass": 1, "md_P": 2, "md_E": 1, "md_E_pre": 1,
    "outer_P": 2, "outer_E": 1, "band_P": 2, "kick_P": 2, "kick_E": 1, "kick_K": 1, "kick_Q": 1,
    "sph_mass": 1, "sph_P": 2, "sph_E": 1, "wall_P": 2, "wall_E": 1, "cross_P": 2, "cross_E": 1,
    "band_md_mass": 1, "band_md_P": 2, "band_md_K": 1,
    "band_sph_mass": 1, "band_sph_P": 2, "band_sph_K": 1, "n_buffer": 1, "edge_y": 1, "edge_V": 1,
}


class Ledger:
    """Rows of :data:`FIELDS`, one per coupling step, plus the initial totals (row 0)."""

    def __init__(self):
        self._rows: list[np.ndarray] = []
        self._slices = {}
        c = 0
        for name, width in FIELDS.items():
            self._slices[name] = slice(c, c + width)
            c += width
        self.width = c

    def record(self, **values) -> None:
        """Append one row; every field of :data:`FIELDS` must be given."""
        missing = set(FIELDS) - set(values)
        if missing:
            raise ValueError(f"ledger: missing fields {sorted(missing)}")
        row = np.empty(self.width)
        for name, val in values.items():
            row[self._slices[name]] = val
        self._rows.append(row)

    def __len__(self) -> int:
        return len(self._rows)

    def __getitem__(self, name: str) -> np.ndarray:
        a = np.array(self._rows)[:, self._slices[name]]
        return a[:, 0] if FIELDS[name] == 1 else a

    def as_dict(self) -> dict:
        return {name: self[name] for name in FIELDS}

    def residuals(self) -> dict:
        """Per-step integration residuals ``R_MD``, ``R_SPH`` of the module docstring (rows 1..)."""
        return {"md": self["md_E_pre"][1:] - self["md_E"][:-1] - self["outer_E"][1:],
                "sph": np.diff(self["sph_E"]) - self["wall_E"][1:] - self["cross_E"][1:]}

    def balance(self) -> dict:
        """Largest violation of each identity of the module docstring, relative to its scale.

        Momentum is scaled by :math:`\\sum m\\,\\sqrt{\\langle v^2\\rangle}` of each zone
        (its thermal momentum), energies by the zone's total energy.
        """
        if len(self) < 2:
            raise ValueError("ledger: need at least one coupling step")
        d = lambda name: np.diff(self[name], axis=0)
        e_md = np.abs(self["md_E"]).max()
        e_sph = np.abs(self["sph_E"]).max()
        p_md = self["md_mass"][0] * np.sqrt(2.0 * e_md / self["md_mass"][0])
        p_sph = self["sph_mass"][0] * np.sqrt(2.0 * e_sph / self["sph_mass"][0])
        rows = slice(1, None)
        md_p = d("md_P") - self["outer_P"][rows] - self["band_P"][rows] - self["kick_P"][rows]
        sph_p = d("sph_P") - self["wall_P"][rows] - self["cross_P"][rows]
        cross_p = self["kick_P"][rows] + self["band_P"][rows] + self["cross_P"][rows]
        kick_e = self["md_E"][rows] - self["md_E_pre"][rows] - self["kick_E"][rows] - self["edge_V"][rows]
        cross_e = self["kick_E"][rows] + self["edge_V"][rows] + self["cross_E"][rows]
        total_p = (self["md_P"][-1] + self["sph_P"][-1] - self["md_P"][0] - self["sph_P"][0]
                   - self["outer_P"][rows].sum(0) - self["wall_P"][rows].sum(0))
        return {
            "mass": float(max(np.abs(d("md_mass")).max() / self["md_mass"][0],
                              np.abs(d("sph_mass")).max() / self["sph_mass"][0])),
            "md_momentum": float(np.abs(md_p).max() / p_md),
            "sph_momentum": float(np.abs(sph_p).max() / p_sph),
            "exchange_momentum": float(np.abs(cross_p).max() / min(p_md, p_sph)),
            "total_momentum": float(np.abs(total_p).max() / min(p_md, p_sph)),
            "kick_energy": float(np.abs(kick_e).max() / e_md),
            "exchange_energy": float(np.abs(cross_e).max() / min(e_md, e_sph)),
        }

    def write(self, group) -> None:
        """Store every field as a dataset of the h5py group ``group``."""
        for name, val in self.as_dict().items():
            group.create_dataset(name, data=val)
