r"""The MD zone of a coupled channel: walls, a compiled coupling interval, the exchange kick.

The zone is a slab :math:`0 \le y \le y_e`, periodic in x, of atoms of one pair
potential.  Its two plane edges are:

* the **band edge** :math:`y = y_e`: specular reflection plus the fitted boundary force
  :math:`F_b(y_e - y)` (:mod:`coupling.walls`).  This edge is internal to the coupling: the
  momentum it gives the atoms is booked and handed back by the exchange kick;
* the **outer wall** :math:`y = 0`: the physical boundary of the problem, with the same
  boundary force.  It is either specular (adiabatic, at rest) or *diffuse*: an atom that
  crosses it is re-emitted with a velocity drawn from the wall's flux-weighted Maxwellian
  at temperature :math:`kT_w`, moving with :math:`u_w` along x.  Normal component
  :math:`\sqrt{-2 (kT_w/m)\ln\xi}`, tangential ones :math:`u_w + \sqrt{kT_w/m}\,N(0,1)`.
  Every impulse and every joule it adds is booked (the heat bath of the hot wall, the
  drag of a moving wall).

Collisions with either edge act on the *full-step* velocity, at the end of the step in
which the atom crossed.  The position is left as it is, at most one step's travel
beyond the edge, where the force and potential continue the contact values,
:math:`F_b(0)` and :math:`V_b(0) + F_b(0)|d|`.  The velocity is then reflected, or drawn
anew for the diffuse wall.  Reflection therefore keeps the Verlet energy exactly, and
the diffuse wall's booked energy is exactly the change of the kinetic energy that the
Verlet energy counts.  Reflecting the half-step velocity inside the drift would
instead cost :math:`dt\,F_b(0)\,v_y` per collision.  That error is O(dt): the test of
the dt^2 scaling found it, and at the hot wall of the heat demo it is about 2% of the
heat flux.

:func:`md_interval` advances ``nsteps`` velocity-Verlet steps in one compiled call:
kick, drift, list rebuild on the skin criterion, pair forces
(:func:`md.forces.pair_forces`), edge forces, kick, collisions.  It books the impulses of both edges
and, every ``sample_every`` steps, adds one sample of the ghost fields and the slab
profiles (:mod:`coupling.sampling`).  The impulse of an edge force over a step is
:math:`\tfrac{dt}{2}(F^n + F^{n+1})`, exactly what the two half kicks apply.

:func:`exchange_kick` applies the coupling to the *buffer*, the atoms at
:math:`y \ge y_I` (between the interface and the band edge).  It takes a momentum
:math:`\Delta\mathbf P` and an energy :math:`\Delta E`.  First every buffer atom gets
the same velocity :math:`\mathbf u = \Delta\mathbf P/M_B`, which moves the buffer's mean
motion and changes its kinetic energy by :math:`\Delta K_1`.  Then the peculiar
velocities about the new mean :math:`\bar{\mathbf v}` are rescaled,
:math:`\mathbf v \leftarrow \bar{\mathbf v} + \lambda(\mathbf v - \bar{\mathbf v})` with
:math:`\lambda^2 = 1 + (\Delta E - \Delta K_1)/K_{th}`.  This local thermostat adds
exactly the heat :math:`\Delta E - \Delta K_1` and leaves the momentum unchanged.  The
zone's energy therefore changes by exactly :math:`\Delta E`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hybrid.core.box import Box
from hybrid.core.neighbours import build_half_list, pair_rows
from md.forces import pair_forces
from md.integrators import sticky_max
from md.transport import atom_pair_terms

from .sampling import bin_columns, ghost_columns, sample_bins, sample_ghosts
from .walls import BoundaryForce, edge_force

OK, NOT_FINITE, STEP_TOO_LARGE, NEED_DRAWS = 0, 1, 2, 3

#: Layout of the ``book`` array of :func:`md_interval` (dim = 2): outer-wall impulse (x, y),
#: outer-wall energy, band-edge impulse (x, y).
B_OUTER_P, B_OUTER_E, B_BAND_P = 0, 2, 3

#: Longest move of an atom in one step, in units of the potential's range: a longer one
#: stops the run (dt too large), in the native zone and in LAMMPS's
#: (:class:`hybrid.lammps.zone.ZoneHook`).
MAX_STEP = 0.2


@njit(cache=True)
def edge_forces(x, f, y_edge, d_max, F, V, outer_force):
    """Add the boundary forces of both edges to ``f`` (normal axis 1).

    Returns ``(V_total, Fy_band, Fy_outer)``: the edges' potential energy and the total
    force of each edge on the atoms.
    """
    vtot = 0.0
    fb = 0.0
    fo = 0.0
    for i in range(x.shape[0]):
        y = x[i, 1]
        if y_edge - y < d_max:
            F_, V_ = edge_force(y_edge - y, d_max, F, V)
            f[i, 1] -= F_
            fb -= F_
            vtot += V_
        if outer_force and y < d_max:
            F_, V_ = edge_force(y, d_max, F, V)
            f[i, 1] += F_
            fo += F_
            vtot += V_
    return vtot, fb, fo


@njit(cache=True)
def shift_edge(x, f, y_old, y_new, d_max, F, V):
    """Move the band edge from ``y_old`` to ``y_new`` at fixed positions, updating ``f``; return the change of ``V``."""
    dv = 0.0
    for i in range(x.shape[0]):
        y = x[i, 1]
        if y_old - y < d_max:
            F_, V_ = edge_force(y_old - y, d_max, F, V)
            f[i, 1] += F_
            dv -= V_
        if y_new - y < d_max:
            F_, V_ = edge_force(y_new - y, d_max, F, V)
            f[i, 1] -= F_
            dv += V_
    return dv


@njit(cache=True)
def hit_code(y, vy, y_edge):
    """Which edge an atom crossed in the drift just done (velocity ``vy`` of the drift): 1 the band
    edge (above ``y_edge``, moving up), 2 the outer wall (below 0, moving down), else 0."""
    if y > y_edge and vy > 0.0:
        return 1
    if y < 0.0 and vy < 0.0:
        return 2
    return 0


@njit(cache=True)
def collide(v, m, hit, outer_diffuse, kT_outer, u_outer, draws, drawn, book):
    """The end-of-step collisions (module doc) of the atoms marked in ``hit``, on the full-step
    velocities ``v`` (in place), booked into ``book``; ``hit`` is reset to 0.

    Band edge (1): reflection if still moving out.  Outer wall (2): reflection if still
    moving out (specular), or re-emission from the wall's Maxwellian with the next row of
    ``draws`` (standard normal, standard Rayleigh; ``drawn[0]`` counts the rows used).
    """
    dim = v.shape[1]
    for i in range(v.shape[0]):
        if hit[i] == 0:
            continue
        outward = v[i, 1] > 0.0 if hit[i] == 1 else v[i, 1] < 0.0
        if hit[i] == 1 and outward:
            book[B_BAND_P + 1] -= 2.0 * m[i] * v[i, 1]
            v[i, 1] = -v[i, 1]
        elif hit[i] == 2 and outward and not outer_diffuse:
            book[B_OUTER_P + 1] -= 2.0 * m[i] * v[i, 1]
            v[i, 1] = -v[i, 1]
        elif hit[i] == 2 and outer_diffuse:
            k0 = 0.0
            p0x, p0y = v[i, 0], v[i, 1]
            for a in range(dim):
                k0 += v[i, a] * v[i, a]
            sd = np.sqrt(kT_outer / m[i])
            k1 = 0.0
            k = drawn[0]
            drawn[0] += 1
            v[i, 0] = sd * draws[k, 0] + u_outer
            v[i, 1] = sd * draws[k, 1]
            for a in range(dim):
                k1 += v[i, a] * v[i, a]
            book[B_OUTER_P] += m[i] * (v[i, 0] - p0x)
            book[B_OUTER_P + 1] += m[i] * (v[i, 1] - p0y)
            book[B_OUTER_E] += 0.5 * m[i] * (k1 - k0)
        hit[i] = 0


@njit(cache=True, inline="always")
def _half_kick(v, f, minv, dt, fb, fo, book):
    r"""Half a velocity-Verlet kick :math:`v \mathrel{+}= (dt/2) F/m`, booking the band edge's and the
    outer wall's y impulses ``(dt/2) fb`` and ``(dt/2) fo``."""
    n, dim = v.shape
    for i in range(n):
        for a in range(dim):
            v[i, a] += 0.5 * dt * minv[i] * f[i, a]
    book[B_BAND_P + 1] += 0.5 * dt * fb
    book[B_OUTER_P + 1] += 0.5 * dt * fo


@njit(cache=True)
def md_interval(kind, params, r_cut, x, v, m, lengths, periodic, skin, dt, nsteps,
                start, jlist, image, shifts, x_ref, f,
                y_edge, outer_diffuse, kT_outer, u_outer, d_max, bf_F, bf_V, outer_force,
                sample_every, step0, row_y, row_x0, spacing, nx, code, dr, norm, u_ref, fluxes,
                g_acc, g_tmp, bin_width, b_acc, book, fbuf, wbuf, draws, drawn):
    """Advance the zone ``nsteps`` velocity-Verlet steps (module doc); ``x, v, f, x_ref`` in place.

    ``book`` accumulates (see ``B_*``); ``g_acc``, ``b_acc`` accumulate samples taken when
    ``(step0 + step + 1) % sample_every == 0``.  ``draws`` (k, 2) holds pre-drawn random
    numbers of the diffuse wall, one row per re-emitted atom: a standard normal (tangential)
    and a standard Rayleigh variate :math:`\\sqrt{-2\\ln\\xi}` (normal); ``drawn[0]`` counts
    the rows used.  A step starts only with at least ``n`` rows left, else the call returns
    ``NEED_DRAWS`` after the steps done (the caller refills and goes on).  Returns
    ``(status, steps_done, start, jlist, image, shifts, U, V_edges, rebuilds)``.
    """
    n, dim = x.shape
    minv = 1.0 / m
    rc2 = r_cut * r_cut
    half_skin2 = 0.25 * skin * skin
    step_max2 = MAX_STEP * MAX_STEP * rc2
    w = np.zeros((dim, dim))
    u_at = np.zeros(n)
    Wa = np.zeros((n, dim, dim))
    jp = np.zeros((n, dim))
    lx = lengths[0]
    hit = np.zeros(n, np.int64)
    u = 0.0
    vtot, fb, fo = 0.0, 0.0, 0.0
    # forces at entry (f holds them already); recompute the edge totals for booking
    for i in range(n):
        y = x[i, 1]
        if y_edge - y < d_max:
            fb -= edge_force(y_edge - y, d_max, bf_F, bf_V)[0]
        if outer_force and y < d_max:
            fo += edge_force(y, d_max, bf_F, bf_V)[0]
    rebuilds = 0
    rows = pair_rows(start)  # the flat pair loop's row of each pair, made again with the list
    for step in range(nsteps):
        if outer_diffuse and draws.shape[0] - drawn[0] < n:
            return NEED_DRAWS, step, start, jlist, image, shifts, u, vtot, rebuilds
        _half_kick(v, f, minv, dt, fb, fo, book)
        move2 = 0.0
        far2 = 0.0
        for i in range(n):
            d2 = 0.0
            for a in range(dim):
                dx = dt * v[i, a]
                x[i, a] += dx
                d2 += dx * dx
            move2 = sticky_max(move2, d2)
            hit[i] = hit_code(x[i, 1], v[i, 1], y_edge)
            r2 = 0.0
            for a in range(dim):
                e = x[i, a] - x_ref[i, a]
                r2 += e * e
            far2 = sticky_max(far2, r2)
        if not np.isfinite(move2):
            return NOT_FINITE, step, start, jlist, image, shifts, u, vtot, rebuilds
        if move2 > step_max2:
            return STEP_TOO_LARGE, step, start, jlist, image, shifts, u, vtot, rebuilds
        if far2 > half_skin2:
            start, jlist, image, shifts = build_half_list(x, lengths, periodic, r_cut + skin)
            rows = pair_rows(start)
            x_ref[:, :] = x
            rebuilds += 1
        u = pair_forces(kind, params, x, lengths, start, jlist, image, shifts, f, w, fbuf, wbuf, True, rows)
        vtot, fb, fo = edge_forces(x, f, y_edge, d_max, bf_F, bf_V, outer_force)
        if not np.isfinite(u):
            return NOT_FINITE, step, start, jlist, image, shifts, u, vtot, rebuilds
        _half_kick(v, f, minv, dt, fb, fo, book)
        collide(v, m, hit, outer_diffuse, kT_outer, u_outer, draws, drawn, book)
        if (step0 + step + 1) % sample_every == 0:
            if fluxes:
                atom_pair_terms(kind, params, x, v, lengths, start, jlist, image, shifts, u_at, Wa, jp)
            if row_y.shape[0] > 0:
                sample_ghosts(x, v, m, lx, row_y, row_x0, spacing, nx, code, dr, norm, u_ref, fluxes,
                              u_at, Wa, jp, g_tmp, g_acc)
            sample_bins(x, v, m, bin_width, fluxes, u_at, Wa, jp, b_acc)
    return OK, nsteps, start, jlist, image, shifts, u, vtot, rebuilds


@njit(cache=True)
def exchange_kick(x, v, m, y_lo, dP, dE):
    """Give the atoms at ``y >= y_lo`` momentum ``dP`` and energy ``dE`` (module doc).

    Returns ``(n_buffer, dK_mean, heat, lambda2)``; with ``lambda2 <= 0`` (asked to remove
    more heat than the buffer holds) nothing is changed.
    """
    n, dim = x.shape
    M = 0.0
    P = np.zeros(dim)
    k0 = 0.0
    nb = 0
    for i in range(n):
        if x[i, 1] >= y_lo:
            nb += 1
            M += m[i]
            for a in range(dim):
                P[a] += m[i] * v[i, a]
                k0 += 0.5 * m[i] * v[i, a] * v[i, a]
    if nb < 2:
        return nb, 0.0, 0.0, -1.0
    vbar = (P + dP) / M
    k1 = 0.0
    kth = 0.0
    du = dP / M
    for i in range(n):
        if x[i, 1] >= y_lo:
            for a in range(dim):
                vn = v[i, a] + du[a]
                k1 += 0.5 * m[i] * vn * vn
                c = vn - vbar[a]
                kth += 0.5 * m[i] * c * c
    heat = dE - (k1 - k0)
    lam2 = 1.0 + heat / kth
    if lam2 <= 0.0:
        return nb, k1 - k0, heat, lam2
    lam = np.sqrt(lam2)
    for i in range(n):
        if x[i, 1] >= y_lo:
            for a in range(dim):
                vn = v[i, a] + du[a]
                v[i, a] = vbar[a] + lam * (vn - vbar[a])
    return nb, k1 - k0, heat, lam2


def init_zone(zone, x, m, lx: float, y_edge: float, y_interface: float, potential, boundary_force,
              outer, dt: float, skin: float) -> None:
    """Check the atoms and geometry of an MD zone (one-line ``ValueError``), then set the
    attributes every engine's zone shares: ``box`` (periodic in x, as high as the band edge's
    mirror image above ``y_edge``), ``y_edge``, ``y_interface``, ``potential``, ``bf``,
    ``outer``, ``dt`` and ``skin``."""
    dim = np.shape(x)[1]
    if dim != 2:
        raise ValueError(f"x: the coupled channel is two-dimensional, got dim = {dim}")
    if not np.all(m == m[0]):
        raise ValueError("m: the sampled temperature assumes equal masses")
    if not (0 < y_interface < y_edge):
        raise ValueError(f"y_interface: must be in (0, y_edge = {y_edge:g}), got {y_interface}")
    if lx <= 2 * potential.r_cut:
        raise ValueError(f"lx: must exceed 2 r_cut = {2 * potential.r_cut:g}, got {lx}")
    zone.box = Box([lx, y_interface + 2.0 * (y_edge - y_interface)], periodic=[True, False])
    zone.y_edge = float(y_edge)
    zone.y_interface = float(y_interface)
    zone.potential = potential
    zone.bf = boundary_force
    zone.outer = outer
    zone.dt = float(dt)
    zone.skin = float(skin)


def recount_window(y_edge: float, r_cut: float) -> tuple[float, float]:
    """Heights between which an atom is inside the zone for the ledger's mass audit.

    A collision acts at the end of the step in which the atom crossed an edge and leaves
    it where it is (module docstring), up to one step's travel beyond the edge: at most
    ``MAX_STEP * r_cut``.  Such an atom is in the zone and on its way back; counting only
    ``[0, y_e]`` reported ``1/N`` of the mass as lost (seen in 1 of 13 seeds of a 20-time-unit
    heat channel, nx = 8).  An atom further out has leaked.
    """
    margin = MAX_STEP * r_cut
    return -margin, y_edge + margin


def zone_sums(y, v, m, y_lo: float, y_hi: float = np.inf) -> np.ndarray:
    """``[mass, Px, Py, K]`` of the atoms with ``y_lo <= y <= y_hi`` (sums: ranks add theirs)."""
    sel = (y >= y_lo) & (y <= y_hi)
    mv = m[sel, None] * v[sel]
    return np.array([m[sel].sum(), *mv.sum(axis=0), 0.5 * (mv * v[sel]).sum()])


def slab_rescale(y, v, target: np.ndarray, total=lambda a: a) -> float:
    """Rescale ``v`` (in place) in unit-height slabs ``k = floor(y)`` to ``target[k]`` (kT per
    atom, unit masses); returns the kinetic energy before over its target.  ``total`` sums
    the per-slab sums over the MPI ranks that hold the atoms (the identity for one)."""
    nslab = target.size
    k = np.minimum(y.astype(np.int64), nslab - 1)
    kin = total(np.bincount(k, 0.5 * (v ** 2).sum(axis=1), nslab))
    cnt = np.maximum(total(np.bincount(k, minlength=nslab).astype(np.float64)), 1)
    v *= np.sqrt(target * cnt / np.maximum(kin, 1e-12))[k, None]
    return float(kin.sum() / (target * cnt).sum())


@dataclass(frozen=True)
class OuterWall:
    """The MD zone's physical wall at ``y = 0``: ``kind`` 'diffuse' (at ``kT``, moving with ``u``) or 'specular'."""

    kind: str = "diffuse"
    kT: float = 1.0
    u: float = 0.0

    def __post_init__(self):
        if self.kind not in ("diffuse", "specular"):
            raise ValueError(f"outer wall kind: must be 'diffuse' or 'specular', got {self.kind!r}")
        if not (np.isfinite(self.kT) and self.kT > 0):
            raise ValueError(f"kT: must be > 0, got {self.kT}")
        if not np.isfinite(self.u):
            raise ValueError(f"u: must be finite, got {self.u}")
        if self.kind == "specular" and self.u != 0.0:
            raise ValueError(f"u: a specular wall is at rest, got {self.u}")

    def todict(self) -> dict:
        return {"kind": self.kind, "kT": self.kT, "u": self.u}


class MDZone:
    """Atoms of a coupled channel's MD zone with their walls (module doc).

    Parameters
    ----------
    x, v : ndarray, shape (n, 2)
        Positions (``0 <= y <= y_edge``) and velocities; copied.
    m : ndarray, shape (n,)
        Masses (equal: the sampled temperature assumes it).
    lx : float
        Periodic width [sigma].
    y_edge, y_interface : float
        Band edge and the interface (lower end of the buffer).
    potential : md.PairPotential
        Any potential of :mod:`md.potentials` (Posch, Lennard-Jones, Holian-LJ, ...).
    boundary_force : BoundaryForce
    outer : OuterWall
    dt : float
        MD time step.
    skin : float
        Verlet skin.
    seed : int
        Seed of the zone's own generator (``self.rng``, a numpy ``Generator`` on PCG64) that
        feeds the diffuse wall.  Its ``bit_generator.state`` between :meth:`advance` calls
        is the zone's whole random state (a checkpoint saves it), and zones in one process
        do not share a stream.

    The channel (:class:`coupling.channel.CoupledChannel`) uses only this interface, which
    another engine's zone offers too (:class:`hybrid.lammps.zone.LammpsZone`): the attributes
    ``y_edge``, ``y_interface``, ``box``, ``book``, ``step``, ``U``, ``V_edges`` and the methods
    :meth:`advance`, :meth:`move_edge`, :meth:`kick`, :meth:`totals`, :meth:`kinetic`,
    :meth:`band_totals`, :meth:`rescale_slabs`, :meth:`recount`, :meth:`close`.
    """

    def __init__(self, x, v, m, lx: float, y_edge: float, y_interface: float, potential,
                 boundary_force: BoundaryForce, outer: OuterWall, dt: float, skin: float = 0.3,
                 seed: int = 1):
        self.x = np.array(x, dtype=np.float64)
        self.v = np.array(v, dtype=np.float64)
        self.m = np.array(m, dtype=np.float64)
        n, dim = self.x.shape
        init_zone(self, self.x, self.m, lx, y_edge, y_interface, potential, boundary_force, outer, dt, skin)
        self.lengths = np.asarray(self.box.lengths)
        self.periodic = np.asarray(self.box.periodic)
        self.step = 0
        self.rebuilds = 0
        self.rng = np.random.Generator(np.random.PCG64(int(seed)))
        self._fbuf = np.zeros((1, 1, dim))
        self._wbuf = np.zeros((1, dim, dim))
        self._x_ref = self.x.copy()
        self._list = build_half_list(self.x, self.lengths, self.periodic, potential.r_cut + skin)
        self._x_ref[:] = self.x
        self.f = np.zeros_like(self.x)
        w = np.zeros((dim, dim))
        self.U = pair_forces(potential.kind, potential.params, self.x,
                             self.lengths, *self._list, self.f, w, self._fbuf, self._wbuf)
        self.V_edges = edge_forces(self.x, self.f, self.y_edge, self.bf.d_max, self.bf.F, self.bf.V,
                                   True)[0]
        self.book = np.zeros(5)

    @property
    def n(self) -> int:
        return int(self.x.shape[0])

    def kinetic(self) -> float:
        return float(0.5 * np.sum(self.m[:, None] * self.v ** 2))

    def totals(self) -> dict:
        """Mass, momentum and energy ``K + U + V_edges`` of the atoms."""
        return {"mass": float(self.m.sum()), "momentum": (self.m[:, None] * self.v).sum(axis=0),
                "energy": self.kinetic() + self.U + self.V_edges}

    def close(self) -> None:
        """Release the engine (the native zone holds nothing beyond its arrays)."""

    def band_totals(self, y_lo: float) -> tuple[float, np.ndarray, float]:
        """Mass, momentum and kinetic energy of the atoms at ``y >= y_lo``."""
        s = zone_sums(self.x[:, 1], self.v, self.m, y_lo)
        return float(s[0]), s[1:3], float(s[3])

    def rescale_slabs(self, target: np.ndarray) -> float:
        """:func:`slab_rescale` of the atoms to ``target`` (kT of each unit-height slab)."""
        return slab_rescale(self.x[:, 1], self.v, np.asarray(target, dtype=np.float64))

    def recount(self) -> dict:
        """Mass inside the zone (:func:`recount_window`), momentum and energy, the pair and edge
        energies evaluated afresh from the positions with a new neighbour list (for the ledger's audit)."""
        pot = self.potential
        nl = build_half_list(self.x, self.lengths, self.periodic, pot.r_cut + self.skin)
        f = np.zeros_like(self.x)
        U = pair_forces(pot.kind, pot.params, self.x, self.lengths, *nl, f, np.zeros((2, 2)),
                        np.zeros((1, 1, 2)), np.zeros((1, 2, 2)))
        V = edge_forces(self.x, f, self.y_edge, self.bf.d_max, self.bf.F, self.bf.V, True)[0]
        s = zone_sums(self.x[:, 1], self.v, self.m, *recount_window(self.y_edge, pot.r_cut))
        return {"mass": float(s[0]), "momentum": self.m @ self.v, "energy": self.kinetic() + float(U) + float(V)}

    def advance(self, nsteps: int, sampler, bins, sample_every: int, fluxes: bool) -> None:
        """Run ``nsteps`` steps; add samples to ``sampler`` (ghost accumulators) and ``bins``."""
        pot, bf = self.potential, self.bf
        diffuse = self.outer.kind == "diffuse"
        drawn = np.zeros(1, np.int64)
        draws = np.empty((0, 2))
        left = nsteps
        while True:
            if diffuse:  # 2n rows (a step uses at most n), drawn afresh: no pool outlives the call
                draws = np.column_stack([self.rng.standard_normal(2 * self.n), self.rng.rayleigh(1.0, 2 * self.n)])
                drawn[0] = 0
            status, done, *nl, U, V, rebuilds = md_interval(
                pot.kind, pot.params, pot.r_cut, self.x, self.v, self.m, self.lengths, self.periodic,
                self.skin, self.dt, left, *self._list, self._x_ref, self.f, self.y_edge,
                diffuse, self.outer.kT, self.outer.u, bf.d_max, bf.F, bf.V, True,
                sample_every, self.step, sampler.row_y, sampler.row_x0, sampler.spacing, sampler.nx,
                sampler.code, sampler.dr, sampler.norm, sampler.u_ref, fluxes, sampler.acc, sampler.tmp,
                bins.width, bins.acc, self.book, self._fbuf, self._wbuf, draws, drawn)
            self._list = tuple(nl)
            self.rebuilds += rebuilds
            if status not in (OK, NEED_DRAWS):
                from md.simulation import SimulationUnstable

                why = "non-finite forces or velocities" if status == NOT_FINITE else \
                    "an atom moved more than 0.2 r_cut in one step"
                raise SimulationUnstable(f"MD step {self.step + done + 1}: {why} (dt={self.dt}); reduce "
                                         f"the MD time step or the coupling forces")
            self.step += done
            left -= done
            self.U, self.V_edges = float(U), float(V)
            if status == OK:
                return

    def get_state(self) -> dict:
        """Everything :meth:`advance` reads: atoms, forces, the list with its reference positions,
        the band edge, energies, booked impulses, counters and the generator's state."""
        return {"x": self.x, "v": self.v, "f": self.f, "x_ref": self._x_ref, "list": list(self._list),
                "y_edge": self.y_edge, "U": self.U, "V_edges": self.V_edges, "book": self.book,
                "step": self.step, "rebuilds": self.rebuilds, "rng": self.rng.bit_generator.state}

    def set_state(self, state: dict) -> None:
        """Restore a :meth:`get_state` of a zone of the same atoms and parameters."""
        for key in ("x", "v", "f"):
            getattr(self, key)[:] = state[key]
        self._x_ref[:] = state["x_ref"]
        self._list = tuple(np.array(a) for a in state["list"])
        self.y_edge, self.U, self.V_edges = float(state["y_edge"]), float(state["U"]), float(state["V_edges"])
        self.book[:] = state["book"]
        self.step, self.rebuilds = int(state["step"]), int(state["rebuilds"])
        self.rng.bit_generator.state = state["rng"]

    def move_edge(self, y_new: float) -> float:
        """Move the band edge to ``y_new`` (within the box); returns the change of ``V_edges``."""
        if not (self.y_interface < y_new <= self.box.lengths[1]):
            raise ValueError(f"y_edge: must be in ({self.y_interface:g}, {self.box.lengths[1]:g}], got {y_new}")
        dv = shift_edge(self.x, self.f, self.y_edge, float(y_new), self.bf.d_max, self.bf.F, self.bf.V)
        self.y_edge = float(y_new)
        self.V_edges += dv
        return float(dv)

    def kick(self, dP: np.ndarray, dE: float) -> tuple[int, float, float]:
        """Apply :func:`exchange_kick` to the buffer; returns ``(n_buffer, dK_mean, heat)``."""
        nb, dk, heat, lam2 = exchange_kick(self.x, self.v, self.m, self.y_interface,
                                           np.asarray(dP, dtype=np.float64), float(dE))
        if lam2 <= 0.0:
            raise ValueError(f"coupling: the buffer ({nb} atoms) cannot give up heat {-heat:.4g}; "
                             f"shorten the coupling interval or widen the buffer")
        return nb, dk, heat


class GhostSampler:
    """Accumulators of the ghost-point samples (see :func:`coupling.sampling.sample_ghosts`)."""

    def __init__(self, row_y: np.ndarray, nx: int, spacing: float, kernel, dim: int = 2):
        self.row_y = np.ascontiguousarray(row_y, dtype=np.float64)
        self.row_x0 = np.full(self.row_y.size, 0.5 * spacing)
        self.nx = int(nx)
        self.spacing = float(spacing)
        self.code, self.dr, self.norm = kernel.code, kernel.dr, kernel.norm
        ng = self.row_y.size * self.nx
        self.u_ref = np.zeros((ng, dim))
        self.acc = np.zeros((ng, ghost_columns(dim)))
        self.tmp = np.zeros((ng, 4 + dim))

    def take(self) -> np.ndarray:
        """Return the accumulated sums and reset them."""
        out = self.acc.copy()
        self.acc[:] = 0.0
        return out

    def get_state(self) -> dict:
        """Row positions, reference velocities and the sums so far (``tmp`` is scratch)."""
        return {"row_y": self.row_y, "row_x0": self.row_x0, "u_ref": self.u_ref, "acc": self.acc}

    def set_state(self, state: dict) -> None:
        for key in ("row_y", "row_x0", "u_ref", "acc"):
            getattr(self, key)[:] = state[key]


class SlabBins:
    """Slab-profile accumulators of width ``width`` over ``[0, height)``."""

    def __init__(self, height: float, width: float, dim: int = 2):
        if not (width > 0 and height > width):
            raise ValueError(f"bin width: must be in (0, {height:g}), got {width}")
        self.width = float(width)
        self.acc = np.zeros((int(np.ceil(height / width)), bin_columns(dim)))
        self.samples = 0

    def get_state(self) -> dict:
        return {"acc": self.acc, "samples": self.samples}

    def set_state(self, state: dict) -> None:
        self.acc[:] = state["acc"]
        self.samples = int(state["samples"])
