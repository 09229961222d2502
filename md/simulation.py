"""MD driver: a compiled multi-step segment loop and the Python object that runs it.

Each segment (``segment`` steps, default 1000) is one call into compiled code:
kick - drift - (rebuild list if any atom moved more than skin/2) - forces - kick,
with observables recorded every ``sample_every`` steps.  Between samples the
closing half kick of one step and the opening half kick of the next are done as
one kick of dt (leapfrog form), which is exact for both integrators.  Segments begin at global
step multiples of ``segment`` and rebuild the list at their start, so a run that
is stopped and resumed at a segment boundary reproduces the uninterrupted run bit
for bit (without a thermostat: its noise comes from the thermostat's generator, in
pieces of at most ``NOISE_BUDGET`` numbers).  Energy and virial are tallied only on
sampled steps; between them the pair loop computes forces alone.  Grips, the
Langevin bath and their work/heat ledger are described in :mod:`md.loading`; along
bounded axes an atom that leaves ``[0, L)`` stops the run (no wrap).

Threads (``Simulation(threads=T)``, default numba's count): the list build, the pair
loop, the kicks and drifts run on T threads over static contiguous ranges.  On plain
steps (no sample, grip or thermostat) each thread computes the complete forces of its
own rows, the pairs across chunk borders evaluated by both owners, and kicks and
drifts those rows in the same parallel region, from one position array into the other
(:func:`md.integrators.forces_kick_drift`): 1 region per NVE step, 2 per isokinetic
step (Zhang's sums need every force before any kick).  With a half list, fewer is not
possible without redundant work: a thread may only drift after every force on its rows
is summed, and may only compute forces after every position it reads has drifted.  On
sampled steps the scattered forces go to per-thread buffers summed in a fixed order;
every reduction adds per-thread partial sums in a fixed order, so a run with a given T
is reproducible bit for bit; different T agree to round-off (and, over long chaotic
runs, in their statistics).  A pruning adds 3 regions, a rebuild 4 more (threaded cell
sort and list build).  Every ``parallel=True`` kernel holds its prange and nothing else:
numba makes each ``np.zeros`` or array expression at that level a parallel region of its
own (4 hidden ones per NVE step before, 5 per isokinetic one: ``parallel_diagnostics``).

Neighbour policy (measured, see ``benchmarks/md_throughput.py``): a Verlet half
list with skin 0.3 sigma rebuilt on the skin/2 criterion beats rebuilding cell
lists every step, because at rho = 1 an atom has only about 3 neighbours within
the cutoff, so the list build costs more than the force loop itself.  The force loop
reads an inner list pruned from it to ``r_cut + prune`` (default skin/3), picked again
when an atom has moved ``prune/2`` (two-level lists, as GROMACS's dynamic pruning): the
same pairs in the same order, so the same forces bit for bit, and the outer list is
rebuilt at the same steps.  A cold crystal's outer list holds its second shell, half
of its pairs: pruning made the kT = 0.01 crystal's run 1.24x faster (N = 10^4, one thread,
median of 5), and the Posch fluid's 1.02x (within the noise); an inner skin of skin/6 was
slower on both (more prunings).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from numba import njit

from hybrid.core.box import wrap_inplace
from hybrid.core.neighbours import (bin_particles, build_half_list_planned, cell_grid, cell_plan,
                                    max_displacement2, pair_rows, prune_half_list)

from .forces import owner_plan, pair_forces
from .integrators import forces_kick_drift, kick, kick_drift
from .loading import Langevin, cut_pairs, first_outside, force_powers, integrator_error, langevin_step, power
from .potentials import PairPotential
from .state import MDState

OK, NOT_FINITE, STEP_TOO_LARGE, EXPLOSION, LEFT_BOX = 0, 1, 2, 3, 4


def _progress(total: int, desc: str):
    from hybrid.core.progress import progress_bar

    return progress_bar(total, desc, "step", leave=False)


class SimulationUnstable(RuntimeError):
    """A run went unstable; the message names the step and what to change."""


@njit(cache=True)
def skin_list(x, lengths, periodic, r_list, plan, side, nchunks=1):
    """The half list of the engine's rebuilds: ``x`` wrapped in place, radius ``r_list`` (cutoff + skin)
    on the cell ``plan`` (:func:`hybrid.core.neighbours.cell_plan`), the pairs across a seed crack cut
    (``side``, :func:`md.loading.cut_pairs`; length 0: none).  Returns ``(start, jlist, image, shifts)``.
    The caller rebuilds it when an atom has moved more than skin/2 since the last build."""
    ncell, shifts, fwd_cells, fwd_images = plan
    start, jlist, image, shifts = build_half_list_planned(x, lengths, periodic, r_list, ncell, shifts,
                                                          fwd_cells, fwd_images, nchunks)
    if side.shape[0] > 0:
        start, jlist, image = cut_pairs(start, jlist, image, side)
    return start, jlist, image, shifts


@njit(cache=True)
def run_segment(kind, params, r_cut, isokinetic, x, v, m, k_target, lengths, periodic, skin, prune, dt,
                nsteps, sample_every, u_max, fbuf, wbuf, out_u, out_k, out_w, out_kin,
                gripped, slot, noise, bath, ledger, out_ledger, side):
    """Advance ``x, v`` (in place) by ``nsteps``; return ``(status, steps_done, rebuilds, prunes, atom)``.

    Samples go to ``out_u[s]``, ``out_k[s]`` (potential and kinetic energy) and
    ``out_w[s]``, ``out_kin[s]`` (configurational virial and kinetic tensors,
    ``sum m v_a v_b``) for ``s = 0, 1, ...`` after every ``sample_every`` steps.

    Loading (:mod:`md.loading`): ``gripped`` (n,) marks grip atoms (forces zeroed,
    velocity kept); ``slot`` (n,) is each thermostatted atom's row in ``noise[step]``
    (nsteps, n_bath, dim), -1 for the others; ``bath = (c1, kT)``.  ``ledger``
    ``= (work, heat, grip power, force work D, ...)`` is carried in place (its first four
    entries; :mod:`md.loading`); ``out_ledger[s]`` gets the running work, heat, D and the
    kinetic offset B at each sample.  ``atom`` is the atom (caller's
    index) that left a bounded box, else -1.  ``side`` (n,) labels the faces of a
    seed crack (:func:`md.loading.cut_pairs`), or has length 0 for none.

    The atoms are put in cell order for the segment (as LAMMPS's ``atom_modify
    sort``): neighbours then sit close in memory, which keeps large systems in
    cache.  Caller-visible arrays keep their order.
    """
    n, dim = x.shape
    wrap_inplace(x, lengths, periodic)
    ncell, _ = cell_grid(lengths, periodic, r_cut + skin)
    order = bin_particles(x, lengths, ncell, fbuf.shape[0])[2]  # threads: fbuf.shape[0]
    xs = np.empty_like(x)
    vs = np.empty_like(v)
    ms = np.empty_like(m)
    gs = np.empty_like(gripped)
    ss = np.empty_like(slot)
    cs = np.empty_like(side)
    for k in range(n):
        xs[k] = x[order[k]]
        vs[k] = v[order[k]]
        ms[k] = m[order[k]]
        gs[k] = gripped[order[k]]
        ss[k] = slot[order[k]]
        if side.shape[0] > 0:
            cs[k] = side[order[k]]
    xb = np.empty_like(xs)  # the threaded plain steps drift from one position array into the other
    status, steps, rebuilds, prunes, atom, flipped = _advance(
        kind, params, r_cut, isokinetic, xs, xb, vs, ms, k_target, lengths, periodic, skin, prune, dt,
        nsteps, sample_every, u_max, fbuf, wbuf, out_u, out_k, out_w, out_kin, gs, ss, noise, bath, ledger,
        out_ledger, cs)
    xf = xb if flipped else xs
    for k in range(n):
        x[order[k]] = xf[k]
        v[order[k]] = vs[k]
    return status, steps, rebuilds, prunes, (order[atom] if atom >= 0 else -1)


@njit(cache=True)
def _owners(start, jlist, image, nt):
    """:func:`md.forces.owner_plan` for ``nt > 1`` threads; an empty one (no pass) for one."""
    if nt > 1:
        return owner_plan(start, jlist, image, nt)
    return owner_plan(start[:1], jlist[:0], image[:0], 1)


@njit(cache=True)
def _advance(kind, params, r_cut, isokinetic, x, xb, v, m, k_target, lengths, periodic, skin, prune, dt,
             nsteps, sample_every, u_max, fbuf, wbuf, out_u, out_k, out_w, out_kin,
             gripped, slot, noise, bath, ledger, out_ledger, side):
    """The segment loop of :func:`run_segment` on arrays already in cell order.

    ``xb`` is a second position array: threaded plain steps drift from one into the other
    (:func:`md.integrators.forces_kick_drift`).  Returns ``(status, steps, rebuilds, prunes,
    atom, flipped)``, the positions in ``xb`` if ``flipped``, else in ``x``.
    """
    flipped = False
    n, dim = x.shape
    minv = 1.0 / m
    rc2 = r_cut * r_cut
    grips = gripped.any()
    thermo = noise.shape[1] > 0
    loading = grips or thermo  # the ledger is booked (md.loading)
    bounded = not periodic.all()
    plan = cell_plan(lengths, periodic, r_cut + skin)
    nt = fbuf.shape[0]  # threads
    # the outer list (radius r_c + skin, built at x_build) and the inner one pruned from it
    # (r_c + prune, at x_ref); see hybrid.core.neighbours.prune_half_list
    start_o, jlist_o, image_o, shifts = skin_list(x, lengths, periodic, r_cut + skin, plan, side, nt)
    start, jlist, image = prune_half_list(x, lengths, start_o, jlist_o, image_o, shifts, r_cut + prune, nt)
    rows = pair_rows(start)  # the flat pair loops' row of each pair (md.forces)
    owners = _owners(start, jlist, image, nt)
    x_build = x.copy()
    x_ref = x.copy()
    f = np.zeros_like(x)
    w = np.zeros((dim, dim))
    u = pair_forces(kind, params, x, lengths, start, jlist, image, shifts, f, w, fbuf, wbuf, True, rows)
    g = 0.0
    if loading:
        ledger[2], _, g = force_powers(f, v, minv, gripped)
    half_skin2 = 0.25 * skin * skin
    event2 = 0.25 * prune * prune  # a drift from x_ref beyond this: prune again (or rebuild)
    prunes = 0
    step_max2 = 0.04 * rc2
    rebuilds = 0
    # opening half kick and first drift; every later drift is fused with the kick before it
    move2, far2 = kick_drift(isokinetic, v, f, m, minv, 0.5 * dt, k_target, x, dt, x_ref, nt)
    fv_open = power(f, v) - ledger[2] if loading else 0.0  # F^n . v^(n+1/2), grips' pair forces in
    for step in range(nsteps):
        if not np.isfinite(move2):
            return NOT_FINITE, step, rebuilds, prunes, -1, flipped
        if move2 > step_max2:
            return STEP_TOO_LARGE, step, rebuilds, prunes, -1, flipped
        if bounded:
            out = first_outside(x, lengths, periodic)
            if out >= 0:
                return LEFT_BOX, step, rebuilds, prunes, out, flipped
        if far2 > event2:
            # the outer list is rebuilt exactly when an atom has moved more than skin/2 since its
            # build: between events that drift is at most sqrt(d2) + sqrt(event2) <= skin/2
            d2 = max_displacement2(x, x_build)
            if d2 > half_skin2:
                start_o, jlist_o, image_o, shifts = skin_list(x, lengths, periodic, r_cut + skin, plan,
                                                              side, nt)
                x_build[:, :] = x
                rebuilds += 1
                d2 = 0.0
            start, jlist, image = prune_half_list(x, lengths, start_o, jlist_o, image_o, shifts,
                                                  r_cut + prune, nt)
            rows = pair_rows(start)
            owners = _owners(start, jlist, image, nt)
            x_ref[:, :] = x
            prunes += 1
            reach = min(0.5 * prune, 0.5 * skin - np.sqrt(d2))
            event2 = reach * reach
        sample = (step + 1) % sample_every == 0
        last = step == nsteps - 1
        if nt > 1 and not (sample or last or thermo or grips):
            # threads, a plain step: forces, kick and drift in one parallel region (NVE), from x into xb
            move2, far2 = forces_kick_drift(isokinetic, kind, params, x, lengths, start, jlist, image,
                                            shifts, rows, owners, f, v, m, minv, dt, k_target, xb, dt,
                                            x_ref)
            x, xb = xb, x
            flipped = not flipped
            continue
        # energy and virial only where sampled (forces alone elsewhere, as LAMMPS);
        # a non-finite force shows in the next drift's move2
        u = pair_forces(kind, params, x, lengths, start, jlist, image, shifts, f, w, fbuf, wbuf,
                        sample or last, rows)
        if sample or last:
            if not np.isfinite(u):
                return NOT_FINITE, step, rebuilds, prunes, -1, flipped
            if u > u_max:
                return EXPLOSION, step, rebuilds, prunes, -1, flipped
        if loading:  # trapezoid rule for the grips' work and the forces' work D over this step
            p, fv, g = force_powers(f, v, minv, gripped)
            ledger[0] += 0.5 * dt * (ledger[2] + p)
            ledger[2] = p
            ledger[3] += 0.5 * dt * (fv_open + fv)
        if not (sample or last or thermo):
            # closing half kick of this step + opening half kick of the next, with the
            # same forces: one kick of dt (exact for both kicks, see md.integrators)
            move2, far2 = kick_drift(isokinetic, v, f, m, minv, dt, k_target, x, dt, x_ref, nt)
            if loading:
                fv_open = power(f, v) - ledger[2]
            continue
        kick(isokinetic, v, f, m, minv, 0.5 * dt, k_target, nt)
        if thermo:
            ledger[1] += langevin_step(v, m, slot, noise[step], bath[0], bath[1])
        if sample:
            s = (step + 1) // sample_every - 1
            k = 0.0
            for a in range(dim):
                for b in range(dim):
                    t = 0.0
                    for i in range(n):
                        t += m[i] * v[i, a] * v[i, b]
                    out_kin[s, a, b] = t
                k += 0.5 * out_kin[s, a, a]
            out_u[s] = u
            out_k[s] = k
            out_w[s] = w
            out_ledger[s, 0] = ledger[0]
            out_ledger[s, 1] = ledger[1]
            out_ledger[s, 2] = ledger[3]
            out_ledger[s, 3] = 0.125 * dt * dt * g
        if not last:
            move2, far2 = kick_drift(isokinetic, v, f, m, minv, 0.5 * dt, k_target, x, dt, x_ref,
                                     nt)
            if loading:
                fv_open = power(f, v) - ledger[2]
    return OK, nsteps, rebuilds, prunes, -1, flipped


@dataclass
class Trajectory:
    r"""Time series sampled during a run (reduced units).

    ``U``, ``K``: potential and kinetic energy; ``W`` (ns, dim, dim): configurational
    virial :math:`\sum_{pairs} F_a d_b`; ``Kin`` (ns, dim, dim): :math:`\sum m v_a v_b`;
    ``work``, ``heat``: work done by the grips and heat taken by the thermostat since
    the :class:`Simulation` was made; ``delta_int``: the integrator's own error of the
    energy ledger :math:`W = \Delta K + \Delta U + Q + \delta_{int}` since then, measured
    from the forces' work along the discrete path (:mod:`md.loading`).  All three are zero
    without grips or a thermostat (then the energy drift is the integrator's error itself).
    """

    t: np.ndarray
    U: np.ndarray
    K: np.ndarray
    W: np.ndarray
    Kin: np.ndarray
    n: int
    volume: float
    work: np.ndarray | None = None
    heat: np.ndarray | None = None
    delta_int: np.ndarray | None = None

    def __post_init__(self):
        for name in ("work", "heat", "delta_int"):
            if getattr(self, name) is None:
                setattr(self, name, np.zeros_like(self.U))

    @property
    def dim(self) -> int:
        return int(self.W.shape[1])

    @property
    def pressure_tensor(self) -> np.ndarray:
        return (self.Kin + self.W) / self.volume

    @property
    def P(self) -> np.ndarray:
        """Scalar pressure ``tr(P)/dim`` (kinetic + configurational)."""
        return np.trace(self.pressure_tensor, axis1=1, axis2=2) / self.dim

    @property
    def E(self) -> np.ndarray:
        """Total energy per particle ``(K + U)/N``."""
        return (self.K + self.U) / self.n

    @property
    def PE(self) -> np.ndarray:
        return self.U / self.n

    @property
    def kT(self) -> np.ndarray:
        return 2.0 * self.K / (self.dim * self.n)

    def averages(self, min_blocks: int = 16) -> dict:
        """Block-averaged means with standard errors of P, E/N, U/N and kT."""
        from hybrid.core.stats import block_average

        return {name: block_average(getattr(self, name), min_blocks)
                for name in ("P", "E", "PE", "kT")}

    @staticmethod
    def concatenate(parts: list["Trajectory"]) -> "Trajectory":
        p0 = parts[0]
        cat = lambda name: np.concatenate([getattr(p, name) for p in parts])
        return Trajectory(cat("t"), cat("U"), cat("K"), cat("W"), cat("Kin"), p0.n, p0.volume,
                          cat("work"), cat("heat"), cat("delta_int"))


#: With ``threads`` left to its default, a thread gets at least this many atoms: below,
#: a parallel region's start and join cost more than the thread saves.
MIN_ATOMS_PER_THREAD = 2000

#: Default inner skin of the pruned list, as a fraction of the skin (see :class:`Simulation`).
PRUNE_FRACTION = 1.0 / 3.0

#: Thermostat noise per compiled call is at most this many numbers (16 MiB); longer
#: segments are cut into pieces of whole sample intervals.
NOISE_BUDGET = 2 ** 21


class Simulation:
    """An MD run: state + pair potential + integrator, optionally grips and a thermostat.

    Parameters
    ----------
    state : MDState
        Modified in place as the run advances.  Along bounded axes of its box every
        atom must stay inside ``[0, L)``: one that leaves stops the run
        (:class:`SimulationUnstable` naming the atom and step), never a wrap.
    potential : PairPotential
    integrator : VelocityVerlet or GaussianIsokinetic
    skin : float
        Verlet-list skin [sigma]: the list of radius ``r_cut + skin`` is rebuilt when an
        atom has moved more than ``skin/2`` since its build (LAMMPS ``neighbor skin bin``,
        ``neigh_modify every 1 delay 0 check yes``).
    prune : float, optional
        Inner skin ``s`` [sigma] of the pruned list the force loop reads, in ``(0, skin]``,
        default ``PRUNE_FRACTION * skin``: pairs within ``r_cut + s`` are picked out of the
        outer list again whenever an atom has moved more than ``s/2`` since the last pick
        (:func:`hybrid.core.neighbours.prune_half_list`).  The forces do not depend on it.
    threads : int, optional
        Threads for the whole step (list build, forces, kicks and drifts; numba),
        default ``numba.get_num_threads()`` (``NUMBA_NUM_THREADS``, or the CLI's
        ``--threads``) but at most one per ``MIN_ATOMS_PER_THREAD`` atoms; 1 runs
        serial code.  Reductions are per-thread partial sums
        added in a fixed order: a run with a given thread count is reproducible bit
        for bit; different counts agree to round-off.
    grips : sequence of md.loading.Grip
        Atoms with programmed velocities (NVE integrator only).
    thermostat : md.loading.Langevin, optional
        Heat bath on its atoms (NVE integrator only; disjoint from the grips).
    crack : array (n,) of -1, 0, +1, optional
        Faces of a seed crack: pairs of atoms labelled -1 and +1 do not interact
        (:func:`md.loading.cut_pairs`).
    """

    def __init__(self, state: MDState, potential: PairPotential, integrator, skin: float = 0.3,
                 threads: int | None = None, grips=(), thermostat: Langevin | None = None, crack=None,
                 prune: float | None = None):
        if not skin > 0:
            raise ValueError(f"skin: must be > 0, got {skin}")
        prune = PRUNE_FRACTION * skin if prune is None else prune
        if not 0 < prune <= skin:
            raise ValueError(f"prune: must be in (0, skin = {skin}], got {prune}")
        lmin = float(np.min(state.box.lengths))
        if state.box.periodic.all() and lmin <= 2.0 * potential.r_cut:
            raise ValueError(
                f"n: box edge {lmin:.3f} must exceed 2 r_cut = {2 * potential.r_cut:.3f} "
                f"(an atom would meet its own image); use more particles")
        if threads is None:  # numba's count, but no thread with fewer than MIN_ATOMS_PER_THREAD
            threads = max(1, min(numba.get_num_threads(), state.n // MIN_ATOMS_PER_THREAD))
        if not 1 <= threads <= numba.config.NUMBA_NUM_THREADS:
            raise ValueError(f"threads: must be in 1..{numba.config.NUMBA_NUM_THREADS}, got {threads}")
        self.state = state
        self.potential = potential
        self.integrator = integrator
        self.skin = float(skin)
        self.prune = float(prune)
        self.threads = int(threads)
        self.side = np.zeros(0, dtype=np.int8)
        if crack is not None:
            side = np.asarray(crack)
            if side.shape != (state.n,) or not np.isin(side, (-1, 0, 1)).all():
                raise ValueError(f"crack: must be {state.n} labels in (-1, 0, +1)")
            self.side = side.astype(np.int8)
        self._check_inside(state.x, "initial state")
        self._setup_loading(list(grips), thermostat)
        self.k_target = state.kinetic_energy()
        self.rebuilds = 0
        self.prunes = 0
        u0, f0, _ = self.compute()
        f0[self.gripped] = 0.0
        # the ledger's start: U and the kinetic offset B = (dt^2/8) sum_free |F|^2/m (md.loading)
        self.ledger[4] = u0
        self.ledger[5] = 0.125 * integrator.dt ** 2 * float(np.sum(f0 * f0 / state.m[:, None]))
        self.u_max = 100.0 * (abs(u0) / state.n + state.kT() + 1.0) * state.n

    def _check_inside(self, x, where: str) -> None:
        box = self.state.box
        i = first_outside(np.ascontiguousarray(x, dtype=np.float64), box.lengths, box.periodic)
        if i >= 0:
            raise ValueError(f"x: atom {i} of the {where} lies outside the bounded box "
                             f"(position {np.asarray(x)[i].tolist()}, lengths {box.lengths.tolist()})")

    def _setup_loading(self, grips: list, thermostat) -> None:
        st = self.state
        n, dim = st.n, st.dim
        if (grips or thermostat is not None) and self.integrator.isokinetic:
            raise ValueError("integrator: grips and thermostats need the NVE integrator "
                             "(VelocityVerlet), got the isokinetic one")
        self.grips = grips
        self.thermostat = thermostat
        self.gripped = np.zeros(n, dtype=np.bool_)
        self.v_grip = np.zeros((n, dim))
        for g in grips:
            idx, vg = g.resolve(n, dim)
            if self.gripped[idx].any():
                raise ValueError("grips: the grip groups overlap")
            self.gripped[idx] = True
            self.v_grip[idx] = vg
        self.slot = np.full(n, -1, dtype=np.int64)
        self.bath_atoms = np.zeros(0, dtype=np.int64)
        if thermostat is not None:
            from .loading import group_indices

            self.bath_atoms = group_indices(thermostat.atoms, n, "thermostat atoms")
            if self.gripped[self.bath_atoms].any():
                raise ValueError("thermostat atoms: must not overlap the grips")
            self.slot[self.bath_atoms] = np.arange(self.bath_atoms.size)
        st.v[self.gripped] = self.v_grip[self.gripped]
        self.ledger = np.zeros(6)  # work, heat, last grip power, force work D; U and B at the start

    def get_state(self) -> dict:
        """The run's complete dynamic state, for an exact resume between two :meth:`run` calls.

        Positions, velocities, clock, the isokinetic target ``k_target``, the blow-up
        bound ``u_max``, the rebuild count, the work/heat ledger and the thermostat's
        generator.  The neighbour list and cell order are not part of it: every
        :meth:`run` call rebuilds them at its start (module docstring), so a run restored
        into a fresh :class:`Simulation` (same potential, integrator, grips, thermostat
        and crack) continues bit for bit as the uninterrupted one, provided that one
        also had a call boundary there.
        """
        st = self.state
        out = {"x": st.x.copy(), "v": st.v.copy(), "t": st.t, "step": st.step, "k_target": self.k_target,
               "u_max": self.u_max, "rebuilds": self.rebuilds, "ledger": self.ledger.copy()}
        if self.thermostat is not None:
            out["rng"] = self.thermostat.rng.bit_generator.state
        return out

    def set_state(self, state: dict) -> None:
        """Continue from :meth:`get_state` (of a simulation set up the same way)."""
        st = self.state
        x, v = np.array(state["x"], dtype=np.float64), np.array(state["v"], dtype=np.float64)
        if x.shape != st.x.shape or v.shape != st.v.shape:
            raise ValueError(f"state: positions of shape {x.shape}, this simulation has {st.x.shape}")
        st.x, st.v, st.t, st.step = x, v, float(state["t"]), int(state["step"])
        self.k_target, self.u_max = float(state["k_target"]), float(state["u_max"])
        self.rebuilds = int(state["rebuilds"])
        self.ledger = np.array(state["ledger"], dtype=np.float64)
        if (self.thermostat is not None) != ("rng" in state):
            raise ValueError("state: a thermostat's generator must be restored into a simulation with one")
        if self.thermostat is not None:
            self.thermostat.rng.bit_generator.state = state["rng"]

    @property
    def work(self) -> float:
        """Work done by the grips since the simulation was made."""
        return float(self.ledger[0])

    @property
    def heat(self) -> float:
        """Heat taken out by the thermostat since the simulation was made."""
        return float(self.ledger[1])

    def _delta_int(self, u, force_work, offset) -> np.ndarray:
        """The integrator's error ``-(U - U_0 + D + B - B_0)`` of the ledger (md.loading)."""
        if not (self.gripped.any() or self.bath_atoms.size):
            return np.zeros_like(u)
        return integrator_error(u, self.ledger[4], force_work, offset, self.ledger[5])

    def _buffers(self):
        n, dim = self.state.x.shape
        fbuf = np.zeros((self.threads, n, dim) if self.threads > 1 else (1, 1, dim))
        return fbuf, np.zeros((self.threads, dim, dim))

    def compute(self, x: np.ndarray | None = None) -> tuple[float, np.ndarray, np.ndarray]:
        """Potential energy, forces (n, dim) and virial tensor (dim, dim) at ``x``.

        The forces are the pair forces on every atom, grip atoms included.
        """
        x = np.array(self.state.x if x is None else x, dtype=np.float64)
        box, pot = self.state.box, self.potential
        r_list = pot.r_cut + self.skin
        nl = skin_list(x, box.lengths, box.periodic, r_list, cell_plan(box.lengths, box.periodic, r_list),
                       self.side, self.threads)
        f = np.zeros_like(x)
        w = np.zeros((x.shape[1], x.shape[1]))
        numba.set_num_threads(self.threads)
        u = pair_forces(pot.kind, pot.params, x, box.lengths, *nl, f, w,
                        *self._buffers())
        return float(u), f, w

    def _chunk(self, chunk: int, sample_every: int) -> int:
        """Steps of one compiled call: the whole ``chunk`` unless thermostat noise needs cutting."""
        per_step = self.bath_atoms.size * self.state.dim
        if per_step == 0:
            return chunk
        most = max(sample_every, NOISE_BUDGET // per_step // sample_every * sample_every)
        return min(chunk, most)

    def run(self, nsteps: int, sample_every: int = 10, segment: int = 1000,
            progress: bool = False, desc: str = "MD") -> Trajectory:
        """Advance ``nsteps`` steps; return the sampled :class:`Trajectory`.

        Raises :class:`SimulationUnstable` (state left at the last good segment).
        """
        if nsteps < 0:
            raise ValueError(f"steps: must be >= 0, got {nsteps}")
        if sample_every < 1 or segment % sample_every:
            raise ValueError(f"sample_every: must divide segment={segment}, got {sample_every}")
        st = self.state
        dt = self.integrator.dt
        self._check_inside(st.x, "state")
        st.v[self.gripped] = self.v_grip[self.gripped]
        bath = (self.thermostat.coefficients(dt) if self.thermostat is not None else np.zeros(2))
        parts = []
        done = 0
        bar = _progress(nsteps, desc) if progress else None
        while done < nsteps:
            chunk = self._chunk(min(segment - st.step % segment, nsteps - done), sample_every)
            x, v = st.x.copy(), st.v.copy()
            ns = chunk // sample_every
            u, k, books = np.zeros(ns), np.zeros(ns), np.zeros((ns, 4))
            w, kin = np.zeros((ns, st.dim, st.dim)), np.zeros((ns, st.dim, st.dim))
            noise = (self.thermostat.rng.standard_normal((chunk, self.bath_atoms.size, st.dim))
                     if self.thermostat is not None else np.zeros((chunk, 0, st.dim)))
            ledger = self.ledger.copy()
            numba.set_num_threads(self.threads)
            status, steps, rebuilds, prunes, atom = run_segment(
                self.potential.kind, self.potential.params, self.potential.r_cut,
                self.integrator.isokinetic, x, v, st.m, self.k_target, st.box.lengths,
                st.box.periodic, self.skin, self.prune, dt, chunk, sample_every, self.u_max,
                *self._buffers(), u, k, w, kin, self.gripped, self.slot, noise, bath, ledger,
                books, self.side)
            if status != OK:
                if bar is not None:
                    bar.close()
                if status == LEFT_BOX:
                    raise SimulationUnstable(
                        f"step {st.step + steps + 1}: atom {atom} left the box along a bounded axis "
                        f"(lengths {st.box.lengths.tolist()}, periodic {st.box.periodic.tolist()}); "
                        f"enlarge the box or hold the surface atoms; state kept at step {st.step}")
                why = {NOT_FINITE: "non-finite forces or velocities",
                       STEP_TOO_LARGE: "an atom moved more than 0.2 r_cut in one step",
                       EXPLOSION: "the potential energy exploded"}[status]
                raise SimulationUnstable(
                    f"step {st.step + steps + 1}: {why} (dt={dt}); reduce --dt or check the "
                    f"initial state; state kept at step {st.step}")
            self.rebuilds += rebuilds
            self.prunes += prunes
            self.ledger = ledger
            ts = dt * (st.step + sample_every * np.arange(1, ns + 1))
            st.x, st.v = st.box.wrap(x), v
            st.step += chunk
            st.t = st.step * dt
            parts.append(Trajectory(ts, u, k, w, kin, st.n, st.box.volume, books[:, 0], books[:, 1],
                                    self._delta_int(u, books[:, 2], books[:, 3])))
            done += chunk
            if bar is not None:
                bar.update(chunk)
        if bar is not None:
            bar.close()
        if not parts:
            d = st.dim
            return Trajectory(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros((0, d, d)),
                              np.zeros((0, d, d)), st.n, st.box.volume)
        return Trajectory.concatenate(parts)
