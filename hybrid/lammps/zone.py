r"""The MD zone of a coupled channel in LAMMPS: the interface of :class:`coupling.md_zone.MDZone`.

``hybrid demo coupled-heat|coupled-couette --engine lammps`` builds the channel's MD zone
with :class:`LammpsZone` instead of :class:`coupling.md_zone.MDZone`; the SPH zone, the
ghosts, the exchange and the ledger (:class:`coupling.channel.CoupledChannel`) do not
change.  LAMMPS holds the atoms (``pair_style table``, :data:`hybrid.lammps.md.RUN_STYLE`;
``fix nve``; its neighbour lists and, under ``mpirun -np K``, its domain decomposition over
the ranks); the zone's own
physics enters every step through ``fix external`` (:class:`ZoneHook`,
:mod:`hybrid.lammps.hook`), on each rank's own atoms, with the native kernels:

* both edges' boundary forces :math:`F_b` (:func:`coupling.md_zone.edge_forces`), their
  impulse booked by the trapezoid rule, exactly what the two half kicks give;
* the end-of-step collisions, reflection at the band edge and at a specular outer wall,
  re-emission from the diffuse wall's Maxwellian (:func:`coupling.md_zone.collide`, with
  :func:`coupling.md_zone.hit_code` deciding as the native drift does), applied to the
  full-step velocity (:mod:`hybrid.lammps.hook`), every impulse and joule booked;
* every ``sample_every`` steps the ghost samples and slab profiles of the end-of-step
  state (:func:`coupling.sampling.ghost_sums`, summed over the ranks, then
  :func:`coupling.sampling.ghost_combine` on rank 0; :func:`coupling.sampling.sample_bins`).
  With fluxes on, the per-atom energy and virial are LAMMPS's ``pe/atom`` and
  ``stress/atom`` (equal to :func:`md.transport.atom_pair_terms`' :math:`u_a`, :math:`W_a`
  to round-off; ``tests/test_mpi.py``), and the pair part of the heat current is split as
  LAMMPS's ``compute heat/flux`` splits it, :math:`\mathbf j_a = W_a\mathbf v_a`, not half
  and half between the two atoms of a pair: the sums over all atoms are equal, a slab's
  differ by the pair terms across its faces, whose mean vanishes in a steady state.

Only the buffer's atoms cross between LAMMPS and the coupling each coupling step: the
exchange kick gathers their velocities onto rank 0 (:func:`hybrid.lammps.parallel.gather_rows`),
applies :func:`coupling.md_zone.exchange_kick` there and scatters them back; every other
quantity is a per-rank sum (totals, band totals, the thermalisation's slab rescale) or a
LAMMPS compute.

Runs resume from checkpoints only statistically (:meth:`LammpsZone.get_state`,
:meth:`LammpsZone.set_state`): LAMMPS's state is rebuilt from the atoms, and the diffuse
wall's random numbers are drawn per rank (seed, rank, step), so a continued or
re-decomposed run follows another trajectory of the same ensemble.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from coupling.md_zone import (B_BAND_P, B_OUTER_P, MAX_STEP, collide, edge_forces, exchange_kick,
                              hit_code, init_zone, recount_window, shift_edge, slab_rescale, zone_sums)
from coupling.sampling import ghost_combine, ghost_sums, sample_bins
from md.simulation import SimulationUnstable

from .hook import StepHook
from .md import RUN_STYLE, _gather, build_lammps, run, total_energy
from .parallel import (CollectiveObject, allreduce_sum, bcast, collective_method, gather_rows,
                       reduce_sum, scatter_rows, world)


@njit(cache=True)
def zone_post_force(x, v, f, fext, m, dt, y_edge, d_max, F, V, outer_diffuse, kT_outer, u_outer,
                    draws, drawn, book, prev):
    """One step of the zone inside LAMMPS's ``post_force`` on this rank's atoms (module docstring).

    ``x``, ``v`` (the half-step velocity), ``f`` (pair forces), ``fext`` (zeroed; the edge
    forces go there): (n, 3).  Adds the edges' forces, books their impulse by the trapezoid
    rule with ``prev = (V, Fy_band, Fy_outer)`` of the step before (updated), applies the
    collisions (:func:`coupling.md_zone.collide`) to the end-of-step velocities through
    ``v``, and leaves those velocities in the returned (n, 2) array.  Needs ``n`` rows of
    ``draws`` left; returns ``(v_end, largest squared drift of the step)``.
    """
    n = x.shape[0]
    move2 = 0.0
    for i in range(n):
        d2 = dt * dt * (v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1])
        if not d2 <= move2:  # NaN included
            move2 = d2
    vtot, fb, fo = edge_forces(x, fext, y_edge, d_max, F, V, True)
    book[B_BAND_P + 1] += 0.5 * dt * (prev[1] + fb)
    book[B_OUTER_P + 1] += 0.5 * dt * (prev[2] + fo)
    prev[0], prev[1], prev[2] = vtot, fb, fo
    half = 0.5 * dt / m[0]
    ve = np.empty((n, 2))
    hit = np.zeros(n, np.int64)
    for i in range(n):
        for a in range(2):
            ve[i, a] = v[i, a] + half * (f[i, a] + fext[i, a])
        hit[i] = hit_code(x[i, 1], v[i, 1], y_edge)
    ve0 = ve.copy()
    collide(ve, m, hit, outer_diffuse, kT_outer, u_outer, draws, drawn, book)
    for i in range(n):
        for a in range(2):
            v[i, a] += ve[i, a] - ve0[i, a]  # exactly 0 for an atom no wall touched
    return ve, move2


class ZoneHook(StepHook):
    """The zone's edges, collisions and sampling inside LAMMPS's steps (module docstring).

    ``book``, ``prev[0]``: this rank's booked impulses and energy (layout of
    :func:`coupling.md_zone.md_interval`) and its edge potential; the zone sums them over the
    ranks.  The diffuse wall draws from a pool of this rank's generator, refilled when it
    holds fewer rows than atoms.
    """

    def __init__(self, lmp, zone, rng: np.random.Generator):
        self.zone = zone
        self.rng = rng
        self.book = np.zeros(5)
        self.prev = np.zeros(3)
        self.sampling = None
        self.max_step2 = (MAX_STEP * zone.potential.r_cut) ** 2
        self.draws = np.empty((0, 2))
        self.drawn = np.zeros(1, np.int64)
        super().__init__(lmp, 2, fix_id="zone")

    @property
    def V(self) -> float:
        return float(self.prev[0])

    def setup(self, tag, x, v, f, fext) -> None:
        bf = self.zone.bf
        self.prev[:] = edge_forces(x, fext, self.zone.y_edge, bf.d_max, bf.F, bf.V, True)

    def step(self, step, tag, x, v, f, fext) -> None:
        z, bf = self.zone, self.zone.bf
        n = len(x)
        if len(self.draws) - self.drawn[0] < n:
            k = max(4 * n, 1024)
            self.draws = np.column_stack([self.rng.standard_normal(k), self.rng.rayleigh(1.0, k)])
            self.drawn[0] = 0
        m = np.full(n, self.m)
        ve, move2 = zone_post_force(x, v, f, fext, m, self.dt, z.y_edge, bf.d_max, bf.F, bf.V,
                                    z.outer.kind == "diffuse", z.outer.kT, z.outer.u, self.draws, self.drawn,
                                    self.book, self.prev)
        if not move2 <= self.max_step2:
            why = "an atom moved more than 0.2 r_cut in one step" if np.isfinite(move2) else \
                "non-finite forces or velocities"
            raise SimulationUnstable(f"MD step {step} (LAMMPS): {why} (dt={self.dt}); reduce the MD time "
                                     f"step or the coupling forces")
        if self.sampling is not None and step % self.sampling["every"] == 0:
            self._sample(np.ascontiguousarray(x[:, :2]), ve, m)

    def _sample(self, x, v, m) -> None:
        """One sample of the end-of-step state (module docstring) into this rank's accumulators."""
        s = self.sampling
        n = len(x)
        u_at, W, jp = np.zeros(n), np.zeros((n, 2, 2)), np.zeros((n, 2))
        if s["fluxes"]:
            from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY, LMP_TYPE_VECTOR

            u_at[:] = self.lmp.numpy.extract_compute("peatom", LMP_STYLE_ATOM, LMP_TYPE_VECTOR)[:n]
            st = self.lmp.numpy.extract_compute("satom", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:n]
            W[:, 0, 0], W[:, 1, 1] = -st[:, 0], -st[:, 1]
            W[:, 0, 1] = W[:, 1, 0] = -st[:, 3]
            jp[:] = np.einsum("nab,nb->na", W, v)
        g = s["ghosts"]
        if g["row_y"].size:
            ghost_sums(x, v, m, self.zone.box.lengths[0], g["row_y"], g["row_x0"], g["spacing"], g["nx"],
                       g["code"], g["dr"], g["norm"], g["u_ref"], s["fluxes"], u_at, W, jp, s["tmp"], s["g_acc"])
            tmp = reduce_sum(s["tmp"])
            if world().root:
                ghost_combine(tmp, s["g_acc"], 2)
        sample_bins(x, v, m, s["bin_width"], s["fluxes"], u_at, W, jp, s["b_acc"])


class LammpsZone(CollectiveObject):
    """The MD zone of :class:`coupling.md_zone.MDZone` (same arguments, same interface) in LAMMPS.

    Module docstring for what runs where.  Collective (:mod:`hybrid.lammps.parallel`): built
    on every rank; each method the channel calls runs on every rank, the answer on rank 0.
    ``seed`` and the rank seed the diffuse wall's generator on each rank.  ``style``: the
    ``pair_style`` (:func:`hybrid.lammps.md.build_lammps`; ``lepton`` is exact and slow).
    """

    def __init__(self, x, v, m, lx: float, y_edge: float, y_interface: float, potential,
                 boundary_force, outer, dt: float, skin: float = 0.3, seed: int = 1, style: str = RUN_STYLE):
        from md.state import MDState

        x, v, m = (np.array(a, dtype=np.float64) for a in (x, v, m))
        init_zone(self, x, m, lx, y_edge, y_interface, potential, boundary_force, outer, dt, skin)
        self.m = m
        self.n = len(x)
        self.seed = int(seed)
        self.book = np.zeros(5)
        self.step = 0
        self._tally = 0
        self.lmp = build_lammps(MDState(x, v, m, self.box), potential, style, dt=dt, skin=skin, shrink=True)
        self.lmp.commands_list(["fix nve all nve", "compute peatom all pe/atom",
                                "compute satom all stress/atom NULL virial"])
        self.hook = ZoneHook(self.lmp, self, np.random.default_rng([int(seed), world().rank]))
        self._run(0)

    # ---------------------------------------------------------------- local atoms of this rank
    def _local(self):
        """Views of this rank's positions and velocities (nlocal, 2)."""
        nlocal = int(self.lmp.extract_global("nlocal"))
        return (self.lmp.numpy.extract_atom("x")[:nlocal, :2], self.lmp.numpy.extract_atom("v")[:nlocal, :2])

    def _sums(self, y_lo: float = -np.inf, y_hi: float = np.inf) -> np.ndarray:
        x, v = self._local()
        return allreduce_sum(zone_sums(x[:, 1], v, np.full(len(x), self.m[0]), y_lo, y_hi))

    def _run(self, nsteps: int) -> None:
        """``run nsteps`` (with its setup: fresh neighbour list and forces), then the zone's totals."""
        try:
            run(self.lmp, f"run {int(nsteps)} post no", f"reduce the MD time step (now {self.dt:g}) or the "
                f"coupling forces")
        except SimulationUnstable:
            self.hook.check()  # the hook's own error first: it explains what LAMMPS then met
            raise
        self.hook.check()
        self.book = allreduce_sum(self.hook.book)
        self.V_edges = allreduce_sum(self.hook.V)
        self.U = total_energy(self.lmp)[0]
        self.step = int(self.lmp.extract_global("ntimestep"))

    def _close(self) -> None:
        self.lmp.close()

    # ---------------------------------------------------------------- the MD zone's interface
    def advance(self, nsteps: int, sampler, bins, sample_every: int, fluxes: bool) -> None:
        """Run ``nsteps`` steps; add samples to ``sampler`` (ghost accumulators) and ``bins``."""
        ghosts = {"row_y": sampler.row_y, "row_x0": sampler.row_x0, "spacing": sampler.spacing,
                  "nx": sampler.nx, "code": sampler.code, "dr": sampler.dr, "norm": sampler.norm,
                  "u_ref": sampler.u_ref, "shape": sampler.acc.shape}
        g, b = self._advance(int(nsteps), ghosts, (bins.width, bins.acc.shape), int(sample_every), bool(fluxes))
        sampler.acc += g
        bins.acc += b

    @collective_method
    def _advance(self, nsteps, ghosts, bins, every, fluxes):
        if fluxes and self._tally != every:  # LAMMPS tallies per-atom energy and virial on these steps
            self.lmp.commands_list((["unfix tally"] if self._tally else [])
                                   + [f"fix tally all ave/atom {every} 1 {every} c_peatom c_satom[1]"])
            self._tally = every
        shape = ghosts["shape"]
        self.hook.sampling = {"every": every, "fluxes": fluxes, "ghosts": ghosts, "bin_width": bins[0],
                              "g_acc": np.zeros(shape), "tmp": np.zeros((shape[0], 6)),
                              "b_acc": np.zeros(bins[1])}
        try:
            self._run(nsteps)
        finally:
            s, self.hook.sampling = self.hook.sampling, None
        return reduce_sum(s["g_acc"]), reduce_sum(s["b_acc"])

    @collective_method
    def move_edge(self, y_new: float) -> float:
        """Move the band edge to ``y_new`` (within the box); returns the change of ``V_edges``."""
        if not (self.y_interface < y_new <= self.box.lengths[1]):
            raise ValueError(f"y_edge: must be in ({self.y_interface:g}, {self.box.lengths[1]:g}], got {y_new}")
        nlocal = int(self.lmp.extract_global("nlocal"))
        x = np.ascontiguousarray(self.lmp.numpy.extract_atom("x")[:nlocal])
        bf = self.bf
        dv_local = shift_edge(x, np.zeros_like(x), self.y_edge, float(y_new), bf.d_max, bf.F, bf.V)
        self.hook.prev[0] += dv_local
        dv = allreduce_sum(dv_local)
        self.y_edge = float(y_new)
        self.V_edges += dv
        return float(dv)

    @collective_method
    def kick(self, dP: np.ndarray, dE: float) -> tuple[int, float, float]:
        """:func:`coupling.md_zone.exchange_kick` of the buffer's atoms, gathered onto rank 0 and back."""
        x, v = self._local()
        sel = x[:, 1] >= self.y_interface
        rows, counts = gather_rows(np.column_stack([x[sel], v[sel]]))
        out = None
        if world().root:
            xb, vb = np.ascontiguousarray(rows[:, :2]), np.ascontiguousarray(rows[:, 2:])
            out = exchange_kick(xb, vb, np.full(len(xb), self.m[0]), self.y_interface,
                                np.asarray(dP, dtype=np.float64), float(dE))
        nb, dk, heat, lam2 = bcast(out)
        if lam2 <= 0.0:
            raise ValueError(f"coupling: the buffer ({nb} atoms) cannot give up heat {-heat:.4g}; "
                             f"shorten the coupling interval or widen the buffer")
        v[sel] = scatter_rows(vb if world().root else None, counts)
        return nb, dk, heat

    @collective_method
    def totals(self) -> dict:
        """Mass, momentum and energy ``K + U + V_edges`` of the atoms."""
        s = self._sums()
        return {"mass": float(s[0]), "momentum": s[1:3], "energy": float(s[3]) + self.U + self.V_edges}

    @collective_method
    def kinetic(self) -> float:
        return float(self._sums()[3])

    @collective_method
    def band_totals(self, y_lo: float) -> tuple[float, np.ndarray, float]:
        """Mass, momentum and kinetic energy of the atoms at ``y >= y_lo``."""
        s = self._sums(y_lo)
        return float(s[0]), s[1:3], float(s[3])

    @collective_method
    def rescale_slabs(self, target: np.ndarray) -> float:
        """:func:`coupling.md_zone.slab_rescale` of every rank's atoms, the slab sums over all ranks."""
        x, v = self._local()
        return slab_rescale(x[:, 1], v, np.asarray(target, dtype=np.float64), allreduce_sum)

    @collective_method
    def recount(self) -> dict:
        """Mass inside the zone (:func:`coupling.md_zone.recount_window`), momentum and energy, the
        pair and edge energies evaluated afresh (``run 0``: a new neighbour list and forces) for
        the ledger's audit."""
        self._run(0)
        inside, every = self._sums(*recount_window(self.y_edge, self.potential.r_cut)), self._sums()
        return {"mass": float(inside[0]), "momentum": every[1:3],
                "energy": float(every[3]) + self.U + self.V_edges}

    @collective_method
    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities (n, 2) in the order the atoms were given (ids)."""
        return _gather(self.lmp, "x", 2), _gather(self.lmp, "v", 2)

    @collective_method
    def get_state(self) -> dict:
        """What a continuation needs: the atoms (:meth:`state`), the band edge, the booked
        impulses and the step.  Not LAMMPS's lists, per-rank order or generators: a zone given
        it (:meth:`set_state`) continues statistically, as any LAMMPS restart does."""
        x, v = self.state()
        return {"x": x, "v": v, "y_edge": self.y_edge, "book": self.book.copy(), "step": self.step}

    @collective_method
    def set_state(self, state: dict) -> None:
        """Continue from a :meth:`get_state` of a zone of the same atoms and parameters: the atoms
        scattered back by id, the step reset, forces and energies evaluated afresh, the diffuse
        wall's generators seeded anew from (seed, rank, step)."""
        for name in ("x", "v"):
            a = np.zeros((self.n, 3))
            a[:, :2] = state[name]
            self.lmp.scatter_atoms(name, 1, 3, np.ctypeslib.as_ctypes(a.ravel()))
        if self._tally:  # a time-averaging fix does not survive reset_timestep
            self.lmp.command("unfix tally")
            self._tally = 0
        step = int(state["step"])
        self.lmp.command(f"reset_timestep {step}")
        self.hook.last = step
        self.y_edge = float(state["y_edge"])
        self.hook.book[:] = state["book"] if world().root else 0.0  # the ranks' shares sum to it
        self.hook.rng = np.random.default_rng([self.seed, world().rank, step])
        self.hook.draws, self.hook.drawn[0] = np.empty((0, 2)), 0
        self._run(0)
