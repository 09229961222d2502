r"""The SPH zone of a coupled channel: fluid particles, a top wall, and ghost rows fed by the MD.

Three kinds of particles share one square lattice of spacing ``s``, periodic in x:

* **fluid** rows above the interface :math:`y_I`, integrated by RK4 (paper steps 2-7);
* **wall** rows above the fluid, boundary particles of :mod:`sph.boundaries`.  They move
  with ``u_top`` at the prescribed ``kT_top``, with energy :math:`e(\rho, kT_{top})`;
* **ghost** rows below :math:`y_I`, ``ceil(2 dr/s)`` of them, inside the MD zone.  A
  ghost is a boundary particle whose data come from the atoms (:mod:`coupling.sampling`).
  Its velocity is the sampled :math:`\mathbf u_g` and its temperature the sampled
  :math:`kT_g`.  Its energy is :math:`e(\rho_g, kT_g)` at its summation density.  Its
  mass is :math:`m\,\rho^{MD}_g/\rho_0`, so that its summation density follows the MD
  density.  A ghost row moves along x with the row's mean sampled velocity.  It keeps its
  height, or with ``follow`` moves with the MD material along y as well
  (:meth:`SPHZone.set_ghosts`).  Moving is what lets a sound wave pass: to fixed rows the
  fluid's normal motion meets a rigid wall.

Wall and ghost energies invert the EOS temperature (:meth:`SPHZone.energy`,
the ``'temperature'`` rule of :func:`sph.boundaries.boundary_energies`), so all three
kinds share one temperature scale.

The right-hand side is that of :class:`sph.SPHSystem` on these particles (walls and
ghosts are its boundary particles): one implementation of the SPH equations, with
its gravity, background pressure and cell-order sorting.  The zone adds only what the
coupling needs: the ghosts' masses and temperatures from the atoms
(:meth:`sph.SPHSystem.set_boundary`), their row motion, and the part of the fluid's
rates that comes from fluid-ghost pairs (:meth:`sph.SPHSystem.pair_rates`).  Summed
over the fluid, these are the momentum and energy that cross the interface into the
SPH zone:

.. math::
    \dot{\mathbf P}_{G\to F} = \sum_{i\in F}\sum_{j\in G} m_i m_j
        [(\sigma/\rho^2)_i + (\sigma/\rho^2)_j]\cdot\nabla_i w_{ij},

    \dot E_{G\to F} = \sum_{i\in F}\sum_{j\in G} m_i m_j\big[\mathbf v_i\cdot(\sigma/\rho^2)_j
        \cdot\nabla_i w_{ij} + \mathbf v_j\cdot(\sigma/\rho^2)_i\cdot\nabla_i w_{ij}\big]
        + \text{conduction}_{ij}.

These are the SPH forms of :math:`\oint\sigma\cdot\mathbf n` and
:math:`\oint(\sigma\cdot\mathbf v - \mathbf Q)\cdot\mathbf n`.  The fluid-fluid pair
terms cancel exactly (:mod:`sph.equations`), so whatever else the fluid gains comes
from the wall (and gravity, if any): :math:`\dot{\mathbf P}_W = \sum_F m\dot{\mathbf v} -
\dot{\mathbf P}_{G\to F}`, and likewise for the energy.  These rates are integrated as
four extra components of the RK4 state with the RK4 weights.  The momentum booked this
way is exactly the fluid's momentum change, since momentum is linear in the state.  The
energy differs from the fluid's energy change only by the RK4 truncation error, which
the ledger books as the zone's integration residual.

A constant background pressure :math:`P_b` (``params.background_pressure``, the remedy of the
lattice's shear stiffness, :class:`sph.SPHParams`) leaves the pair force
:math:`\mathbf a^B` of :math:`\sigma = -P_b I` out of the equation of motion and keeps the
energy equation's full compression work (:meth:`sph.SPHSystem.background_accel`).  The
fluid then moves as the full-pressure fluid under an extra force
:math:`-\mathbf a^B` per unit mass.  The interface hands on the physical exchange, that of
the full pressure: :math:`\mathbf P_{G\to F}` and :math:`E_{G\to F}` above with
:math:`\mathbf a^B` of the fluid-ghost pairs added, so that the MD carries the SPH's
whole pressure.  The wall's share is the physical one likewise, and the extra force is
booked on its own, :math:`\dot{\mathbf P}_B = -\sum_F m\mathbf a^B` and
:math:`\dot E_B = -\sum_F m\mathbf v\cdot\mathbf a^B` (all pairs; fluid-fluid pairs cancel
in the momentum, not in the energy: in a closed box
:math:`\dot E_B = -P_b\,d(\sum m/\rho)/dt`, the flows' conserved
:math:`E + P_b\sum m/\rho`).  In the continuum :math:`\mathbf P_B` vanishes (the
background pushes the fluid up at the interface and down at the wall alike); on the
lattice it is the force that :math:`P_b` takes off the particles' disorder.

The transport velocity (``params.shifting``, :class:`sph.SPHParams`; Adami, Hu and Adams 2013)
moves the fluid particles with :math:`\mathbf v + \delta\mathbf v` and adds the momentum flux
:math:`A = \rho\mathbf v\otimes\delta\mathbf v` to the equation of motion, whose power the
engine books rather than conserves (:math:`d\sum m(v^2/2 + e)/dt = \sum m\mathbf v\cdot
\mathbf a^A`).  Like :math:`\mathbf a^B` it is a force of the scheme, not of the material: the
interface and the wall hand on the stress pairs' exchange without it, and its whole force on the
fluid is booked on its own, :math:`\dot{\mathbf P}_A = \sum_F m\mathbf a^A` and
:math:`\dot E_A = \sum_F m\mathbf v\cdot\mathbf a^A` (:meth:`sph.SPHSystem.transport_accel`;
fluid-fluid pairs cancel in the momentum, not in the energy).  The ghosts and walls are not
shifted; they push the fluid particles next to them as a background pressure would.

A ghost row moving with the MD material must stay above the one below it: rows whose
spacing falls below half the lattice spacing (the rows' own density would exceed
twice the MD's, and at zero spacing the ghost masses diverge, then turn negative) stop
the run (:class:`ZoneUnstable`, with the step, the rows and their heights).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from hybrid.core.box import Box
from hybrid.core.rk4 import rk4_step
from md.simulation import SimulationUnstable
from sph.boundaries import boundary_energies, lattice_mass, square_lattice
from sph.simulation import SPHUnstable
from sph.state import SPHState, pack, unpack
from sph.system import SPHSystem

FLUID, WALL, GHOST = 0, 1, 2

#: Extra RK4 components: P_G->F (dim), E_G->F, P_wall (dim), E_wall, P_b's P_B (dim), E_B,
#: the transport velocity's P_A (dim), E_A.
N_BOOK = 12

#: Smallest spacing of neighbouring ghost rows, in lattice spacings, that moving rows may reach.
MIN_ROW_SPACING = 0.5


class ZoneUnstable(SPHUnstable, SimulationUnstable):
    """The SPH zone of a coupled run went unstable; the message names the step and the values."""


class SPHZone:
    """Fluid, wall and ghost particles of the SPH zone (module docstring).

    Parameters
    ----------
    params : sph.SPHParams
        Weight function, equation of state, transport law, softening, skin, gravity,
        background pressure.  Its ``wall_energy`` is taken as 'temperature' (module
        docstring).
    spacing : float
        Lattice spacing ``s``.
    nx, ny : int
        Particles per row and fluid rows.
    y_interface : float
        Height of the interface in channel coordinates (the fluid starts there).
    rho, kT : float
        Initial uniform density and temperature (fluid and ghosts).
    kT_top, u_top : float
        Top wall temperature and x-velocity.
    """

    def __init__(self, params, spacing: float, nx: int, ny: int, y_interface: float, rho: float,
                 kT: float, kT_top: float, u_top: float = 0.0):
        k = params.kernel
        if k.dim != 2:
            raise ValueError(f"kernel.dim: the coupled channel is two-dimensional, got {k.dim}")
        if not (isinstance(nx, (int, np.integer)) and nx * spacing >= 2 * k.dr):
            raise ValueError(f"nx: the periodic width nx*spacing must be >= 2 dr = {2 * k.dr:g}, got {nx}")
        if not (isinstance(ny, (int, np.integer)) and ny >= 2):
            raise ValueError(f"ny: must be an integer >= 2 fluid rows, got {ny}")
        self.params = params = replace(params, wall_energy="temperature")
        self.kernel = k
        self.eos = params.eos
        self.transport = params.transport
        self.spacing = float(spacing)
        self.nx, self.ny = int(nx), int(ny)
        self.n_ghost_rows = int(math.ceil(2.0 * k.dr / spacing - 1e-12))
        self.n_wall_rows = self.n_ghost_rows
        self.y_interface = float(y_interface)
        self.y0 = self.y_interface - self.n_ghost_rows * spacing  # channel y of local y = 0
        self.y_top = self.y_interface + ny * spacing
        self.rho0 = float(rho)
        s = self.spacing
        fluid = square_lattice(nx, ny, s, (0.0, self.n_ghost_rows * s))
        ghost = square_lattice(nx, self.n_ghost_rows, s, (0.0, 0.0))
        wall = square_lattice(nx, self.n_wall_rows, s, (0.0, (self.n_ghost_rows + ny) * s))
        self.x = np.vstack([fluid, ghost, wall])
        n = self.x.shape[0]
        self.n = n
        self.kind = np.concatenate([np.full(len(fluid), FLUID), np.full(len(ghost), GHOST),
                                    np.full(len(wall), WALL)]).astype(np.int64)
        self.fluid = self.kind == FLUID
        self.ghost = self.kind == GHOST
        self.wall = self.kind == WALL
        self.box = Box([nx * s, (self.n_ghost_rows + ny + self.n_wall_rows) * s], periodic=[True, False])
        self.m0 = lattice_mass(k, s, rho)
        self.m = np.full(n, self.m0)
        self.e = np.full(n, float(self.energy(rho, kT)))
        self.v = np.zeros((n, 2))
        self.v[self.wall, 0] = u_top
        self.kT_set = np.full(n, np.nan)
        self.kT_set[self.wall] = kT_top
        self.kT_set[self.ghost] = kT
        self.drift = np.zeros((n, 2))  # dx/dt of ghosts (row velocity)
        self.drift[self.wall, 0] = u_top
        self.ghost_index = np.flatnonzero(self.ghost)
        self.ghost_row_y = self.y0 + (np.arange(self.n_ghost_rows) + 0.5) * s  # channel coordinates
        self._row_y0 = self.ghost_row_y - self.y0  # lattice heights of the rows (local)
        self.t = 0.0
        self.steps = 0
        self.system = SPHSystem(SPHState(self.x, self.v, self.e, self.m, self.box, ~self.fluid,
                                         self.kT_set), params)

    # ghosts ------------------------------------------------------------------
    def set_ghosts(self, rho: np.ndarray, u: np.ndarray, kT: np.ndarray, follow: bool = False,
                   relax: float = 20.0) -> None:
        r"""Ghost data from the MD, in ghost order (row-major, as :class:`coupling.md_zone.GhostSampler`).

        Rows always move along x with their mean :math:`u_x`.  With ``follow`` they also
        move along y with the MD material, :math:`\dot y_r = \bar u_{y,r} - (y_r - y_r^0)/\tau`
        (``relax`` = :math:`\tau` pulls them back to their lattice heights over long times).
        The masses are then :math:`m\rho^{MD}_g/\rho^{kin}_r`, with
        :math:`\rho^{kin}_r = \rho_0 s/\Delta y_r` the density that the rows' spacing alone
        gives (:math:`\Delta y_r` central differences of the row heights, one-sided at the
        ends).  Either way the ghosts' summation density is the MD's.  Neighbouring rows
        closer than ``MIN_ROW_SPACING`` lattice spacings (or crossed) raise
        :class:`ZoneUnstable`.
        """
        g = self.ghost_index
        nr, nx = self.n_ghost_rows, self.nx
        y = self.x[g, 1].reshape(nr, nx).mean(axis=1)
        if follow:
            gap = np.diff(y)
            bad = ~(gap >= MIN_ROW_SPACING * self.spacing)
            if bad.any():
                r = int(np.flatnonzero(bad)[0])
                raise ZoneUnstable(
                    f"SPH step {self.steps} (t = {self.t:g}): ghost rows {r} and {r + 1} at y = "
                    f"{y[r] + self.y0:.6g} and {y[r + 1] + self.y0:.6g} are {gap[r]:.3g} apart, below "
                    f"{MIN_ROW_SPACING:g} spacings (their masses would diverge); the MD band collapsed: "
                    f"use a shorter relax, a longer window or ghost_rows 'fixed'")
        rows_u = u.reshape(nr, nx, 2).mean(axis=1)
        self.v[g] = u
        self.kT_set[g] = kT
        self.drift[g, 0] = np.repeat(rows_u[:, 0], nx)
        if follow:
            rho_kin = self.rho0 * self.spacing / np.gradient(y)
            self.m[g] = self.m0 * rho / np.repeat(rho_kin, nx)
            self.drift[g, 1] = np.repeat(rows_u[:, 1] - (y - self._row_y0) / relax, nx)
        else:
            self.m[g] = self.m0 * rho / self.rho0

    def ghost_rows_y(self) -> np.ndarray:
        """Current height of each ghost row (channel coordinates), for the MD sampler."""
        g = self.ghost_index
        return self.x[g, 1].reshape(self.n_ghost_rows, self.nx).mean(axis=1) + self.y0

    def ghost_row_x0(self) -> np.ndarray:
        """x of the first ghost of each row (channel coordinates), for the MD sampler."""
        g = self.ghost_index[::self.nx]
        return self.x[g, 0] - self.box.lengths[0] * np.floor(self.x[g, 0] / self.box.lengths[0])

    # checkpoints ---------------------------------------------------------------
    def get_state(self) -> dict:
        """The zone's dynamic state, the engine's included (:meth:`sph.SPHSystem.get_state`)."""
        return {"x": self.x, "v": self.v, "e": self.e, "m": self.m, "kT_set": self.kT_set,
                "drift": self.drift, "t": self.t, "steps": self.steps, "system": self.system.get_state()}

    def set_state(self, state: dict) -> None:
        """Restore a :meth:`get_state` of a zone built with the same parameters."""
        self.x = np.array(state["x"], dtype=np.float64)
        for key in ("v", "e", "m", "kT_set", "drift"):
            getattr(self, key)[:] = state[key]
        self.t, self.steps = float(state["t"]), int(state["steps"])
        self.system.set_state(state["system"])

    # the equations -----------------------------------------------------------
    def energy(self, rho, kT) -> np.ndarray:
        r"""Specific energy with :math:`kT(\rho, e) = kT`: the walls' and ghosts' rule (module docstring)."""
        return boundary_energies(self.eos, rho, kT, "temperature")

    def _sync(self) -> np.ndarray:
        """Hand the current boundary masses and temperatures to the engine; the flat state ``(x, v, e)``."""
        b = ~self.fluid
        self.system.set_boundary(self.m[b], self.kT_set[b])
        return pack(self.x, self.v, self.e)

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """Rates of the flat state ``(x, v, e, book)`` (module docstring)."""
        n = self.n
        ns = self.system.n_state
        b = ~self.fluid
        self.system.set_boundary(self.m[b], self.kT_set[b])
        out = np.empty_like(y)
        out[:ns] = self.system.rhs(t, y[:ns])
        ag, dg = self.system.pair_rates(self.kind, FLUID, GHOST)
        fl = self.fluid
        dx, dv, dedt = unpack(out[:ns], n, 2)
        dx[~fl] = self.drift[~fl]
        mf = self.m[fl]
        vf = unpack(y[:ns], n, 2)[1][fl]
        acc, de, ag, dg = dv[fl], dedt[fl], ag[fl], dg[fl]
        pb, eb = np.zeros(2), 0.0
        if self.params.background_pressure != 0.0:  # hand on the physical exchange (module docstring)
            ag = ag + self.system.background_accel(self.kind, FLUID, GHOST)[fl]
            ab = self.system.background_accel()[fl]
            pb = -(mf @ ab)
            eb = -float(mf @ np.einsum("ia,ia->i", vf, ab))
        pa, ea = np.zeros(2), 0.0
        if self.system.shifting:  # the transport velocity's flux A, booked on its own (module docstring)
            ag = ag - self.system.transport_accel(self.kind, FLUID, GHOST)[fl]
            aa = self.system.transport_accel()[fl]
            pa = mf @ aa
            ea = float(mf @ np.einsum("ia,ia->i", vf, aa))
        pg = mf @ ag
        eg = float(mf @ (np.einsum("ia,ia->i", vf, ag) + dg))
        pt = mf @ acc
        et = float(mf @ (np.einsum("ia,ia->i", vf, acc) + de))
        pw, ew = pt - pg - pb - pa, et - eg - eb - ea
        out[ns:] = [pg[0], pg[1], eg, pw[0], pw[1], ew, pb[0], pb[1], eb, pa[0], pa[1], ea]
        return out

    def step(self, h: float) -> np.ndarray:
        """One RK4 step of size ``h``; returns the booked ``(P_G->F (2), E_G->F, P_wall (2), E_wall, P_B (2), E_B,
        P_A (2), E_A)``."""
        y = np.concatenate([self._sync(), np.zeros(N_BOOK)])
        y1 = rk4_step(self.rhs, self.t, y, h)
        n = self.n
        if not np.all(np.isfinite(y1)):
            raise ZoneUnstable(f"SPH step {self.steps + 1} (t = {self.t + h:g}): non-finite state; "
                               f"reduce the SPH step (interval)")
        flat = y1[:self.system.n_state]
        self.system.wrap(flat)
        x, v, e = unpack(flat, n, 2)
        fl = self.fluid
        self.x = x.copy()
        self.v[fl] = v[fl]
        self.e[fl] = e[fl]
        self.t += h
        self.steps += 1
        return y1[self.system.n_state:].copy()

    # diagnostics ---------------------------------------------------------------
    def totals(self) -> dict:
        """Mass, momentum and energy :math:`\\sum m(v^2/2 + e)` of the fluid."""
        fl = self.fluid
        m, v = self.m[fl], self.v[fl]
        return {"mass": float(m.sum()), "momentum": m @ v,
                "energy": float(0.5 * m @ (v * v).sum(axis=1) + m @ self.e[fl])}

    def fields(self) -> dict:
        """Per-particle fields of the fluid (channel coordinates): y, rho, u, kT, P, stress, heat flux."""
        f = self.system.fields(self._sync())
        fl = self.fluid
        return {"y": self.x[fl, 1] + self.y0, "rho": f.rho[fl], "u": self.v[fl].copy(), "kT": f.kT[fl],
                "e": self.e[fl].copy(), "P": f.P[fl], "stress": f.stress[fl], "heat_flux": f.heat_flux[fl],
                "accel": f.accel[fl], "de_dt": f.de_dt[fl], "eta": f.eta[fl], "kappa": f.kappa[fl]}

    def plane_flux(self, y_plane: float) -> tuple[np.ndarray, float]:
        r"""Momentum and energy per unit time that the pair terms carry upward across ``y_plane``.

        The rates that the pairs straddling the plane give the particles above it,
        :math:`\sum_{i\,above} m_i(\dot{\mathbf v}_i, \mathbf v_i\cdot\dot{\mathbf v}_i + \dot e_i)`.
        At the interface this is the rate the ghosts give the fluid.  In the fluid's
        interior it is the SPH's own discrete flux, the reference of the patch tests.
        """
        self.system.rhs(self.t, self._sync())
        y = self.x[:, 1] + self.y0
        acc, de = self.system.pair_rates((y < y_plane).astype(np.int64), 1, 0)
        up = y >= y_plane
        m = self.m[up]
        return m @ acc[up], float(m @ (np.einsum("ia,ia->i", self.v[up], acc[up]) + de[up]))

    def stable_step(self):
        """Stable-step estimate (:meth:`sph.SPHSystem.stable_step`) at the current fluid state."""
        return self.system.stable_step(self._sync())
