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
* ``cross_P``, ``cross_E`` -- what crossed the interface from the MD side (the ghosts) into the fluid;
* ``bg_P``, ``bg_E`` -- what the background pressure's left-out pair force gave the fluid
  (:mod:`coupling.sph_zone`; zero without a background pressure).  ``cross`` and ``wall`` are
  then the full pressure's physical exchange, and the fluid's change is their sum plus ``bg``;
* ``tv_P``, ``tv_E`` -- what the transport velocity's momentum flux gave the fluid (its power is
  booked by the engine, not conserved; :mod:`coupling.sph_zone`; zero without shifting), also
  left out of ``cross`` and ``wall``.

Band: the mass, momentum and kinetic energy of the atoms and of the fluid particles inside
it, and the energy ``band_sph_E`` of the fluid particles below the band edge.

The zones overlap: the buffer :math:`[y_I, y_e]` holds both atoms and fluid particles, so
:math:`M_{MD} + M_{SPH}` counts it twice.  :meth:`Ledger.channel_totals` counts it once, by
the atoms (the MD zone :math:`[0, y_e]` plus the fluid above :math:`y_e`).

Checks, each a comparison of two independently obtained numbers (:meth:`Ledger.balance`):
the totals measured from the particles after each step against the ones before plus what
was booked in between,

.. math::
    \Delta\mathbf P_{MD} = \mathbf P_{outer} + \mathbf I_{band} + \mathbf P_{kick},\quad
    \Delta\mathbf P_{SPH} = \mathbf P_{wall} + \mathbf P_{G\to F} + \mathbf P_B + \mathbf P_A,\quad
    E^{post}_{MD} - E^{pre}_{MD} = E_{kick} + V_{edge}.

The exchange itself, :math:`\mathbf P_{kick} + \mathbf I_{band} + \mathbf P_{G\to F} = 0` and
:math:`E_{kick} + V_{edge} + E_{G\to F} = 0`, holds by construction (the kick is *defined*
as the complement of what the SPH booked; :class:`coupling.channel.CoupledChannel`), and so
does the zones' fixed mass: neither is reported as a check.  Together with the three checks
it gives :math:`\Delta(\mathbf P_{MD} + \mathbf P_{SPH}) = \mathbf P_{outer} + \mathbf P_{wall} + \mathbf P_B + \mathbf P_A`:
no momentum or energy is made or lost at the interface.  The engines' own time integration
is not exactly energy conserving (velocity Verlet: bounded :math:`O(dt^2)` error; RK4:
:math:`O(h^5)` per step).  The ledger books it as each zone's residual,

.. math::
    R_{MD} = E^{pre}_{MD,k} - E^{post}_{MD,k-1} - E_{outer},\qquad
    R_{SPH} = \Delta E_{SPH} - E_{wall} - E_{G\to F} - E_B - E_A.

:meth:`Ledger.audit` compares the totals the ledger accumulates (row 0 plus every booked
exchange and residual) with a recount from the particle data
(:meth:`coupling.channel.CoupledChannel.recount`): atoms counted inside :math:`[0, y_e]`
and fluid inside its rows, the energies evaluated afresh from the positions.
"""

from __future__ import annotations

import numpy as np

#: Row fields: name -> width.
FIELDS = {
    "t": 1, "md_mass": 1, "md_P": 2, "md_E": 1, "md_E_pre": 1,
    "outer_P": 2, "outer_E": 1, "band_P": 2, "kick_P": 2, "kick_E": 1, "kick_K": 1, "kick_Q": 1,
    "sph_mass": 1, "sph_P": 2, "sph_E": 1, "wall_P": 2, "wall_E": 1, "cross_P": 2, "cross_E": 1,
    "bg_P": 2, "bg_E": 1, "tv_P": 2, "tv_E": 1,
    "band_md_mass": 1, "band_md_P": 2, "band_md_K": 1,
    "band_sph_mass": 1, "band_sph_P": 2, "band_sph_K": 1, "band_sph_E": 1, "n_buffer": 1, "edge_y": 1,
    "edge_V": 1,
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
                "sph": np.diff(self["sph_E"]) - self["wall_E"][1:] - self["cross_E"][1:] - self["bg_E"][1:]
                - self["tv_E"][1:]}

    def _scales(self) -> tuple[float, float, float, float]:
        """Momentum scales :math:`\\sum m\\,\\sqrt{\\langle v^2\\rangle}` (thermal momentum) and
        energy scales (largest total energy) of the MD and SPH zones."""
        e_md = np.abs(self["md_E"]).max()
        e_sph = np.abs(self["sph_E"]).max()
        p_md = self["md_mass"][0] * np.sqrt(2.0 * e_md / self["md_mass"][0])
        p_sph = self["sph_mass"][0] * np.sqrt(2.0 * e_sph / self["sph_mass"][0])
        return p_md, p_sph, e_md, e_sph

    def balance(self) -> dict:
        """Largest violation of each check of the module docstring, relative to its scale.

        Momentum is scaled by each zone's thermal momentum, energies by the zone's total
        energy.  ``total_momentum`` is the sum of the first two over the run.
        """
        if len(self) < 2:
            raise ValueError("ledger: need at least one coupling step")
        d = lambda name: np.diff(self[name], axis=0)
        p_md, p_sph, e_md, _ = self._scales()
        rows = slice(1, None)
        md_p = d("md_P") - self["outer_P"][rows] - self["band_P"][rows] - self["kick_P"][rows]
        sph_p = d("sph_P") - self["wall_P"][rows] - self["cross_P"][rows] - self["bg_P"][rows] - self["tv_P"][rows]
        kick_e = self["md_E"][rows] - self["md_E_pre"][rows] - self["kick_E"][rows] - self["edge_V"][rows]
        total_p = (self["md_P"][-1] + self["sph_P"][-1] - self["md_P"][0] - self["sph_P"][0]
                   - self["outer_P"][rows].sum(0) - self["wall_P"][rows].sum(0) - self["bg_P"][rows].sum(0)
                   - self["tv_P"][rows].sum(0))
        return {
            "md_momentum": float(np.abs(md_p).max() / p_md),
            "sph_momentum": float(np.abs(sph_p).max() / p_sph),
            "total_momentum": float(np.abs(total_p).max() / min(p_md, p_sph)),
            "kick_energy": float(np.abs(kick_e).max() / e_md),
        }

    def accumulated(self) -> dict:
        """Zone totals after the last step as the ledger books them: row 0 plus every exchange and residual."""
        rows = slice(1, None)
        r = self.residuals()
        return {
            "md": {"mass": float(self["md_mass"][0]),
                   "momentum": self["md_P"][0] + (self["outer_P"][rows] + self["band_P"][rows]
                                                  + self["kick_P"][rows]).sum(0),
                   "energy": float(self["md_E"][0] + (self["outer_E"][rows] + r["md"] + self["kick_E"][rows]
                                                      + self["edge_V"][rows]).sum())},
            "sph": {"mass": float(self["sph_mass"][0]),
                    "momentum": self["sph_P"][0] + (self["wall_P"][rows] + self["cross_P"][rows]
                                                    + self["bg_P"][rows] + self["tv_P"][rows]).sum(0),
                    "energy": float(self["sph_E"][0] + (self["wall_E"][rows] + self["cross_E"][rows]
                                                        + self["bg_E"][rows] + self["tv_E"][rows]
                                                        + r["sph"]).sum())},
        }

    def audit(self, recount: dict) -> dict:
        """Relative differences between :meth:`accumulated` and ``recount`` (``{"md": totals, "sph":
        totals}`` counted from the particle data now, :meth:`CoupledChannel.recount`)."""
        if len(self) < 2:
            raise ValueError("ledger: need at least one coupling step")
        p_md, p_sph, e_md, e_sph = self._scales()
        acc = self.accumulated()
        out = {}
        for zone, p, e in (("md", p_md, e_md), ("sph", p_sph, e_sph)):
            a, b = acc[zone], recount[zone]
            out[f"recount_{zone}_mass"] = float(abs(a["mass"] - b["mass"]) / a["mass"])
            out[f"recount_{zone}_momentum"] = float(np.abs(a["momentum"] - b["momentum"]).max() / p)
            out[f"recount_{zone}_energy"] = float(abs(a["energy"] - b["energy"]) / e)
        return out

    def channel_totals(self) -> dict:
        """Per row: mass, momentum and energy of the channel with the overlap counted once
        (the MD zone, then the fluid above the band edge; module docstring)."""
        return {"mass": self["md_mass"] + self["sph_mass"] - self["band_sph_mass"],
                "momentum": self["md_P"] + self["sph_P"] - self["band_sph_P"],
                "energy": self["md_E"] + self["sph_E"] - self["band_sph_E"]}

    def get_state(self) -> dict:
        """The rows as one (rows, width) array, for a checkpoint."""
        return {"rows": np.array(self._rows).reshape(len(self._rows), self.width)}

    def set_state(self, state: dict) -> None:
        rows = np.asarray(state["rows"], dtype=np.float64)
        if rows.size and (rows.ndim != 2 or rows.shape[1] != self.width):
            raise ValueError(f"ledger: a checkpoint's rows must have {self.width} columns (fields {', '.join(FIELDS)}), "
                             f"got shape {rows.shape}: it was written by another version; start the run afresh")
        self._rows = [row.copy() for row in rows]

    def write(self, group) -> None:
        """Store every field as a dataset of the h5py group ``group``."""
        for name, val in self.as_dict().items():
            group.create_dataset(name, data=val)
