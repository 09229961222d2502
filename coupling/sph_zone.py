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

Wall and ghost energies invert the EOS temperature (:meth:`SPHZone.energy`), so all
three kinds share one temperature scale.

The right-hand side is assembled from the public kernels of :mod:`sph.equations`,
with the material of :mod:`sph.eos` and :mod:`sph.transport`.  It also returns the part
of the fluid's rates that comes from fluid-ghost pairs.  Summed over the fluid, these
are the momentum and energy that cross the interface into the SPH zone:

.. math::
    \dot{\mathbf P}_{G\to F} = \sum_{i\in F}\sum_{j\in G} m_i m_j
        [(\sigma/\rho^2)_i + (\sigma/\rho^2)_j]\cdot\nabla_i w_{ij},

    \dot E_{G\to F} = \sum_{i\in F}\sum_{j\in G} m_i m_j\big[\mathbf v_i\cdot(\sigma/\rho^2)_j
        \cdot\nabla_i w_{ij} + \mathbf v_j\cdot(\sigma/\rho^2)_i\cdot\nabla_i w_{ij}\big]
        + \text{conduction}_{ij}.

These are the SPH forms of :math:`\oint\sigma\cdot\mathbf n` and
:math:`\oint(\sigma\cdot\mathbf v - \mathbf Q)\cdot\mathbf n`.  The fluid-fluid pair
terms cancel exactly (:mod:`sph.equations`), so whatever else the fluid gains comes
from the wall: :math:`\dot{\mathbf P}_W = \sum_F m\dot{\mathbf v} - \dot{\mathbf P}_{G\to F}`,
and likewise for the energy.  These rates are integrated as four extra components
of the RK4 state with the RK4 weights.  The momentum booked this way is exactly the
fluid's momentum change, since momentum is linear in the state.  The energy differs
from the fluid's energy change only by the RK4 truncation error, which the ledger
books as the zone's integration residual.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hybrid.core.box import Box, wrap_inplace
from hybrid.core.neighbours import build_half_list, max_displacement2
from hybrid.core.rk4 import rk4_step
from sph.boundaries import lattice_mass, square_lattice, wall_contacts
from sph.equations import momentum_energy, scalar_gradient, stress_over_rho2, summation_density
from sph.state import unpack
from sph.timestep import C_CONDUCTIVE, C_VISCOUS, stable_step
from sph.viscosity import pair_diffusivity, pair_viscosity

FLUID, WALL, GHOST = 0, 1, 2

#: Extra RK4 components: P_G->F (dim), E_G->F, P_wall (dim), E_wall.
N_BOOK = 6


@njit(cache=True)
def cross_pairs(kind, a, b, pstart, pj, pf, pd):
    """Sub-list, in the compact layout of :func:`sph.equations.summation_density`, of the
    pairs joining a particle labelled ``a`` to one labelled ``b`` (labels ``kind``: particle
    kinds, or which side of a plane a particle is on)."""
    n = pstart.shape[0] - 1
    s2 = np.empty(n + 1, np.int64)
    cap = pstart[n]
    j2 = np.empty(cap, np.int64)
    f2 = np.empty(cap)
    d2 = np.empty((cap, pd.shape[1]))
    c = 0
    for i in range(n):
        s2[i] = c
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            if (kind[i] == a and kind[j] == b) or (kind[i] == b and kind[j] == a):
                j2[c] = j
                f2[c] = pf[k]
                d2[c] = pd[k]
                c += 1
    s2[n] = c
    return s2, j2[:c], f2[:c], d2[:c]


class SPHZone:
    """Fluid, wall and ghost particles of the SPH zone (module docstring).

    Parameters
    ----------
    params : sph.SPHParams
        Weight function, equation of state, transport law, softening, skin.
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
        self.params = params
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
        self.rebuilds = 0
        self._list = None
        self._offset = None
        self._x_build = None
        d = 2
        self._rho = np.empty(n)
        self._gv = np.zeros((n, d, d))
        self._gT = np.zeros((n, d))
        self._S = np.empty((n, d, d))
        self._acc = np.empty((n, d))
        self._de = np.empty(n)
        self._acc_g = np.empty((n, d))
        self._de_g = np.empty(n)

    # ghosts ------------------------------------------------------------------
    def set_ghosts(self, rho: np.ndarray, u: np.ndarray, kT: np.ndarray, follow: bool = False,
                   relax: float = 20.0) -> None:
        r"""Ghost data from the MD, in ghost order (row-major, as :class:`coupling.md_zone.GhostSampler`).

        Rows always move along x with their mean :math:`u_x`.  With ``follow`` they also
        move along y with the MD material, :math:`\dot y_r = \bar u_{y,r} - (y_r - y_r^0)/\tau`
        (``relax`` = :math:`\tau` pulls them back to their lattice heights over long times).
        The masses are then :math:`m\rho^{MD}_g/\rho^{kin}_r`, with
        :math:`\rho^{kin}_r = \rho_0 s/\Delta y_r` the density that the rows' spacing alone
        gives.  Either way the ghosts' summation density is the MD's.
        """
        g = self.ghost_index
        nr, nx = self.n_ghost_rows, self.nx
        rows_u = u.reshape(nr, nx, 2).mean(axis=1)
        self.v[g] = u
        self.kT_set[g] = kT
        self.drift[g, 0] = np.repeat(rows_u[:, 0], nx)
        if follow:
            y = self.x[g, 1].reshape(nr, nx).mean(axis=1)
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

    # neighbour list ------------------------------------------------------------
    def _frame(self, x: np.ndarray) -> np.ndarray:
        half_skin2 = 0.25 * self.params.skin ** 2
        if self._list is not None:
            xf = x - self._offset
            if max_displacement2(xf, self._x_build) <= half_skin2:
                return xf
        xb = np.array(x, dtype=np.float64)
        self._list = build_half_list(xb, self.box.lengths, self.box.periodic,
                                     self.kernel.dr + self.params.skin)
        self._offset = x - xb
        self._x_build = xb
        self.rebuilds += 1
        cap = max(1, self._list[1].shape[0])
        self._pairs = (np.empty(self.n + 1, np.int64), np.empty(cap, np.int64), np.empty(cap),
                       np.empty((cap, 2)))
        return xb

    # the equations -----------------------------------------------------------
    def energy(self, rho, kT) -> np.ndarray:
        r"""Specific energy with :math:`kT(\rho, e) = kT`: Newton on the EOS temperature, from ``eos.energy``.

        Wall and ghost particles take this rather than ``eos.energy`` itself.  For the
        paper's fits the two differ (the e-fit's slope in kT is 1.5, the inverse of the
        kT-fit's 0.7 is 1.43).  A ghost and a fluid particle at the same temperature would
        then carry different pressures, and a linear temperature field would heat the
        first fluid row (found by the patch test).
        """
        rho = np.asarray(rho, dtype=np.float64)
        kT = np.asarray(kT, dtype=np.float64)
        e = np.asarray(self.eos.energy(rho, kT), dtype=np.float64)
        for _ in range(4):
            e = e + (kT - self.eos.temperature(rho, e)) * self.eos.heat_capacity(rho, e)
        return e

    def _material(self, rho, e):
        """Boundary/ghost energies from their temperature, then P, kT, transport (live particles)."""
        e = e.copy()
        live, bnd = self._live, self._bnd
        e[bnd] = self.energy(rho[bnd], self.kT_set[bnd])
        n = self.n
        P = np.zeros(n)
        kT = np.where(self.fluid, 0.0, self.kT_set)
        eta, eta_b, kappa = np.zeros(n), np.zeros(n), np.zeros(n)
        P[live] = self.eos.pressure(rho[live], e[live])
        kT[self.fluid] = self.eos.temperature(rho[self.fluid], e[self.fluid])
        eta[live], eta_b[live], kappa[live] = self.transport.coefficients(rho[live], e[live], self.eos)
        return e, P, kT, eta, eta_b, kappa

    def _evaluate(self, x, v, e, gradients: bool):
        k, p = self.kernel, self.params
        xf = self._frame(x)
        start, jlist, image, shifts = self._list
        rho, m, cp = self._rho, self.m, self._pairs
        viscous, conduct = bool(self.transport.viscous), bool(self.transport.conducting)
        pair = viscous and p.viscosity == "pair"
        stress = viscous and not pair
        summation_density(k.code, k.dr, k.norm, xf, m, self.box.lengths, start, jlist, image, shifts,
                          rho, *cp, v, stress or gradients, self._gv)
        contact = wall_contacts(~self.fluid, cp[0], cp[1])  # within dr of the fluid
        self._live = self.fluid | contact
        self._bnd = contact & ~self.fluid
        e, P, kT, eta, eta_b, kappa = self._material(rho, e)
        if gradients:
            scalar_gradient(*cp, kT, m, rho, self._gT)
        stress_over_rho2(P, rho, self._gv, eta, eta_b, stress, self._S)
        eps2 = (p.softening * k.dr) ** 2
        cross = cross_pairs(self.kind, FLUID, GHOST, *cp)
        for pairs, acc, de in ((cp, self._acc, self._de), (cross, self._acc_g, self._de_g)):
            momentum_energy(*pairs, v, m, rho, self._S, not stress, kT, kappa, conduct, eps2, acc, de)
            if pair:
                pair_viscosity(*pairs, v, m, rho, eta, eta_b, eps2, acc, de)
        return rho, e, P, kT, eta, eta_b, kappa

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """Rates of the flat state ``(x, v, e, book)`` (module docstring)."""
        n = self.n
        ns = n * 5
        x, v, e = unpack(y[:ns], n, 2)
        self._evaluate(x, v, e, gradients=False)
        fl = self.fluid
        mf = self.m[fl]
        acc, de, ag, dg = self._acc[fl], self._de[fl], self._acc_g[fl], self._de_g[fl]
        vf = v[fl]
        out = np.empty_like(y)
        dx, dv, dedt = unpack(out[:ns], n, 2)
        dx[:] = self.drift
        dx[fl] = vf
        dv[:] = 0.0
        dv[fl] = acc
        dedt[:] = 0.0
        dedt[fl] = de
        pg = mf @ ag
        eg = float(mf @ (np.einsum("ia,ia->i", vf, ag) + dg))
        pt = mf @ acc
        et = float(mf @ (np.einsum("ia,ia->i", vf, acc) + de))
        out[ns:] = [pg[0], pg[1], eg, pt[0] - pg[0], pt[1] - pg[1], et - eg]
        return out

    def step(self, h: float) -> np.ndarray:
        """One RK4 step of size ``h``; returns the booked ``(P_G->F (2), E_G->F, P_wall (2), E_wall)``."""
        y = np.concatenate([self.x.ravel(), self.v.ravel(), self.e, np.zeros(N_BOOK)])
        y1 = rk4_step(self.rhs, self.t, y, h)
        n = self.n
        x, v, e = unpack(y1[:n * 5], n, 2)
        if not np.all(np.isfinite(y1)):
            raise ValueError(f"SPH: non-finite state at t = {self.t + h:g}; reduce the SPH step")
        before = x.copy()
        wrap_inplace(x, self.box.lengths, self.box.periodic)
        if self._offset is not None:
            self._offset -= before - x
        fl = self.fluid
        self.x = x.copy()
        self.v[fl] = v[fl]
        self.e[fl] = e[fl]
        self.t += h
        return y1[n * 5:].copy()

    # diagnostics ---------------------------------------------------------------
    def totals(self) -> dict:
        """Mass, momentum and energy :math:`\\sum m(v^2/2 + e)` of the fluid."""
        fl = self.fluid
        m, v = self.m[fl], self.v[fl]
        return {"mass": float(m.sum()), "momentum": m @ v,
                "energy": float(0.5 * m @ (v * v).sum(axis=1) + m @ self.e[fl])}

    def fields(self) -> dict:
        """Per-particle fields of the fluid (channel coordinates): y, rho, u, kT, P, stress, heat flux."""
        rho, e, P, kT, eta, eta_b, kappa = self._evaluate(self.x, self.v, self.e, gradients=True)
        fl = self.fluid
        S = self._S[fl] * (rho[fl] ** 2)[:, None, None]
        return {"y": self.x[fl, 1] + self.y0, "rho": rho[fl].copy(), "u": self.v[fl].copy(),
                "kT": kT[fl].copy(), "e": self.e[fl].copy(), "P": P[fl].copy(), "stress": S,
                "heat_flux": -kappa[fl, None] * self._gT[fl], "accel": self._acc[fl].copy(),
                "de_dt": self._de[fl].copy(), "eta": eta[fl].copy(), "kappa": kappa[fl].copy()}

    def plane_flux(self, y_plane: float) -> tuple[np.ndarray, float]:
        r"""Momentum and energy per unit time that the pair terms carry upward across ``y_plane``.

        The rates that the pairs straddling the plane give the particles above it,
        :math:`\sum_{i\,above} m_i(\dot{\mathbf v}_i, \mathbf v_i\cdot\dot{\mathbf v}_i + \dot e_i)`.
        At the interface this is the rate the ghosts give the fluid.  In the fluid's
        interior it is the SPH's own discrete flux, the reference of the patch tests.
        """
        k = self.kernel
        self._evaluate(self.x, self.v, self.e, gradients=False)
        y = self.x[:, 1] + self.y0
        sub = cross_pairs((y < y_plane).astype(np.int64), 1, 0, *self._pairs)
        acc, de = np.empty_like(self._acc), np.empty_like(self._de)
        eps2 = (self.params.softening * k.dr) ** 2
        stress = bool(self.transport.viscous) and self.params.viscosity != "pair"
        e, P, kT, eta, eta_b, kappa = self._material(self._rho, self.e)
        momentum_energy(*sub, self.v, self.m, self._rho, self._S, not stress, kT, kappa,
                        bool(self.transport.conducting), eps2, acc, de)
        if bool(self.transport.viscous) and not stress:
            pair_viscosity(*sub, self.v, self.m, self._rho, eta, eta_b, eps2, acc, de)
        up = y >= y_plane
        m = self.m[up]
        return m @ acc[up], float(m @ (np.einsum("ia,ia->i", self.v[up], acc[up]) + de[up]))

    def stable_step(self):
        """Stable-step estimate (:func:`sph.timestep.stable_step`) at the current fluid state."""
        f = self.fields()
        cv = np.asarray(self.eos.heat_capacity(f["rho"], f["e"]), dtype=np.float64)
        c = np.asarray(self.eos.sound_speed(f["rho"], f["e"]), dtype=np.float64)
        eta_b = self.transport.coefficients(f["rho"], f["e"], self.eos)[1]
        nu = np.maximum(f["eta"], eta_b) / f["rho"]
        if self.params.viscosity == "pair":  # the conduction operator's limit (sph.viscosity)
            nu = pair_diffusivity(f["eta"], eta_b, f["rho"], 2) * (C_VISCOUS / C_CONDUCTIVE)
        return stable_step(self.kernel.dr, c, np.linalg.norm(f["u"], axis=1), nu,
                           f["kappa"] / (f["rho"] * cv), np.linalg.norm(f["accel"], axis=1))
