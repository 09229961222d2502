r"""Full-MD brittle crack in a 2D triangular strip (``hybrid demo crack``).

Geometry (reduced units, sigma = eps = m = 1): a triangular crystal of the run's-kT
lattice constant ``a`` (:func:`lattice`) with close-packed rows along x, ``length`` L by ``height`` h,
free ends in x and y (box bounded on both axes with a vacuum margin).  A seed crack of
length a0 runs from the left edge along the mid-plane, between two close-packed rows:
atoms below it and above it with x < a0 carry the labels -1 and +1 and pairs of
opposite labels do not interact (:func:`md.loading.cut_pairs`, as
``neigh_modify exclude`` between two groups in LAMMPS's ``examples/crack``).

Protocol: the top and bottom ``grip`` (3 sigma) rows are grips (:class:`md.loading.Grip`,
x velocity zero: eps_xx = 0 at the grips).  The strip is thermalised at kT by a Langevin
bath on every free atom with the grips at rest; then the grips move apart at
:math:`\pm\dot\epsilon h/2` and every free atom gets the homogeneous profile
:math:`v_y \mathrel{+}= \dot\epsilon (y - y_c)`, so that no shock leaves the grips.  During
loading the bath acts only on a ``bath`` (3 sigma) layer next to each grip; the interior
is NVE.  ``hold_at``: the grips stop at that strain and hold; a crack that initiates while held
(``init_in_hold``, after ``t_in_hold``) starts at or below that strain whatever the ramp's rate
(the demo's check against eps_+, :func:`hybrid.commands.demo.bracket_report`).

Crack tip (sampled every ``sample_time``): an atom is bonded to the atoms within
``r_bond`` = 1.5 sigma (between the first shell, a = 1.12, and the second, 1.94), pairs
across the seed crack not counted.  Surface atoms are those with fewer than 6 bonds;
those within ``band`` = h/4 of the mid-plane and farther than 2 sigma from the right
end are linked when closer than 2 a.  The tip is the largest x of the linked clusters
that contain a seed-crack face atom (the left end and the crack faces are one cluster;
a void ahead of the tip joins it only once linked).

Ledger (from the start of loading): grip work :math:`W = \Delta K + \Delta U + Q +
\delta_{int}`, with Q the heat taken by the bath and :math:`\delta_{int}` the
integrator's own error, measured on its own as the change of U that the forces'
trapezoid work along the discrete path misses plus the change of the kinetic offset
:math:`\tfrac{h^2}{8}\sum|F|^2/m` (:mod:`md.loading`; it shrinks as dt^2).  The rest is
exact bookkeeping, so the residual :math:`W - \Delta K - \Delta U - Q - \delta_{int}` is
round-off.  At ``hold_at`` the change of K that stopping the grips and the ramp profile
makes is booked as work of the loading device.

Griffith: :math:`\epsilon_G = \sqrt{4\gamma/(C_{11} h)}` (:func:`griffith`).  The crystal at the
run's kT (:func:`crystal`, the one source shared with the coupled crack): ``solid`` (a ``hybrid
solid props --kT`` file) or, without it at kT > 0, ``hybrid solid props`` computed at the start
(minutes); at kT = 0 the lattice sums of :mod:`hybrid.solid`.  From it the strip's lattice
constant (its zero-pressure one: the strip starts unstressed between the grips, which
:func:`rest_stress` measures and ``eps_zero_stress``, the grip strain of zero grip stress,
confirms; on the kT = 0 lattice the kT = 0.01 strip started compressed, zero stress at grip
strain 0.001), the isothermal C11 and the surface excess energy gamma of eps_G, and the c_R of
the crack speed; the kT = 0 eps_G is reported beside it (``eps_griffith_kT0``).  Initiation strain: the grip strain when the tip is 5 sigma beyond the
seed tip; first advance ``eps_advance``: when it was one lattice spacing on (the grips pull
on while the tip runs between the two: :mod:`hybrid.crack_rate` takes both to rate -> 0).
The strip's own Griffith strain, against the formula's (crack and ligament finite, the
crystal softening as it stretches): :func:`release_rate`.  Lattice trapping eps_+
(``quasistatic``): kT = 0 relaxations of the free atoms (:func:`relaxer`) of the strip laid on the
kT = 0 lattice (unstressed at kT = 0, as the run's strip is at its kT: both strains count from
zero stress), with the grips moved apart rigidly as in the dynamic run (:func:`pulled`), the strain raised in steps
``qs_step`` until the relaxed tip has advanced by more than a/2, then the bracket halved
(each try relaxed from the last trapped state) to ``qs_tol``: eps_+ is its upper end, the
last trapped strain its lower end.

Engines: ``native`` (:class:`md.simulation.Simulation`) or ``lammps``
(:func:`run_seed_lammps`: the same strip, groups, initial velocities, protocol, bath and
ledger, LAMMPS integrating; under ``mpirun -np K`` its atoms are spread over the ranks,
:mod:`hybrid.lammps.parallel`).

Checkpoints (``hybrid demo crack --checkpoint-every``, :func:`run_crack`): after every
sample (and every thermalisation segment, every quasistatic strain) the state of the seeds
begun goes to a checkpoint beside the output; the same command continues from it.  Native
runs continue bit for bit (:class:`SeedRun`); LAMMPS runs only statistically, their bath
noise restarting from a new seed (:func:`run_seed_lammps`).

File layout ``hybrid-crack/1``::

    /             attrs: layout, provenance, params (JSON), summary (JSON of the JSON keys + more),
                  resumed_from_step (the checkpoint's step this invocation went on from; 0: none),
                  wall_s (this invocation's wall time, a clock reading kept out of the summary)
    /seed_<k>     t, strain, stress, tip_x, tip_y, v_tip, U, K, work, heat, delta_int, residual;
                  attrs eps_init, eps_advance, v_tip, left_midplane, ledger_rel (residual), integrator_rel
    /quasistatic  strain, tip_x (every relaxation, in order); attrs eps_plus, eps_plus_lower
    /final_<k>    x (n, 2), coordination (n,) of the last frame
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from hybrid.core.checks import at_least, in_range, positive
from hybrid.lammps.parallel import RootOnly, bcast, collective, world

POTENTIALS = ("holian-lj", "lj")
JSON_KEYS = ("eps_init", "eps_init_err", "eps_griffith", "eps_plus", "v_tip_over_cR",
             "v_tip_over_cR_err", "engine", "seeds")
R_BOND = 1.5
ADVANCE = 5.0


@dataclass(frozen=True)
class CrackParams:
    """Settings of ``hybrid demo crack`` (each checked: a bad one is a one-line ValueError)."""

    potential: str = "holian-lj"
    height: float = 40.0
    length: float = 160.0
    crack_length: float = 40.0
    kT: float = 0.01
    strain_rate: float = 2e-4
    hold_at: float | None = None
    hold_time: float = 100.0
    max_strain: float = 0.1
    seeds: int = 4
    seed: int = 1
    dt: float = 0.005
    damping: float = 1.0
    therm_time: float = 10.0
    sample_time: float = 1.0
    grip: float = 3.0
    bath: float = 3.0
    engine: str = "native"
    qs_step: float = 0.001
    qs_tol: float = 1e-4
    solid: str | None = None

    def __post_init__(self):
        if self.potential not in POTENTIALS:
            raise ValueError(f"potential: must be one of {', '.join(POTENTIALS)} (cohesive), got {self.potential!r}")
        if self.engine not in ("native", "lammps"):
            raise ValueError(f"engine: must be native or lammps, got {self.engine!r}")
        for name in ("strain_rate", "dt", "damping", "sample_time", "height", "length", "crack_length",
                     "hold_time", "max_strain", "qs_step", "qs_tol"):
            positive(name.replace("_", "-"), getattr(self, name))
        in_range("kT", self.kT, 0, 0.3, note=" (the crystal melts near 0.4)")
        at_least("therm-time", self.therm_time, 0)
        if not self.crack_length < self.length - 2 * ADVANCE - 4:
            raise ValueError(f"crack-length: must be < length - {2 * ADVANCE + 4:g} = "
                             f"{self.length - 2 * ADVANCE - 4:g}, got {self.crack_length}")
        r_cut = self.make_potential().r_cut
        h_min = 2 * (self.grip + self.bath) + 4 * r_cut
        if self.height < h_min:
            raise ValueError(f"height: must be >= {h_min:.3g} sigma (grips {self.grip:g} + bath {self.bath:g} "
                             f"on each side and 2 r_cut = {2 * r_cut:.3g} either side of the crack), got {self.height}")
        if not (isinstance(self.seeds, (int, np.integer)) and 1 <= self.seeds <= 64):
            raise ValueError(f"seeds: must be an integer in 1..64, got {self.seeds}")
        if self.hold_at is not None and not (np.isfinite(self.hold_at) and 0 < self.hold_at <= self.max_strain):
            raise ValueError(f"hold-at: must be in (0, max-strain = {self.max_strain:g}], got {self.hold_at}")
        if self.sample_time < self.dt:
            raise ValueError(f"sample-time: must be >= dt = {self.dt:g}, got {self.sample_time}")
        if self.solid is not None:
            self.solid_result()

    def make_potential(self):
        from md.potentials import make_potential

        return make_potential(self.potential)

    def solid_result(self) -> dict:
        """The ``hybrid-solid/1`` result of ``solid``, checked to be this run's potential and kT."""
        from hybrid.solid import read

        if not Path(self.solid).is_file():
            raise ValueError(f"solid: {self.solid} does not exist (write it with 'hybrid solid props "
                             f"--potential {self.potential} --kT {self.kT:g} --out FILE.h5')")
        try:
            res = read(self.solid)["result"]
        except ValueError as exc:
            raise ValueError(f"solid: {exc}") from None
        if res["potential"] != self.potential or not math.isclose(res["kT"], self.kT, rel_tol=1e-9, abs_tol=1e-12):
            raise ValueError(f"solid: {self.solid} holds {res['potential']} at kT = {res['kT']:g}, the run is "
                             f"{self.potential} at kT = {self.kT:g}")
        return res

    def todict(self) -> dict:
        return asdict(self)


# ---------------------------------------------------------------------------------- geometry
@dataclass
class Strip:
    """The crystal strip: positions, box, crack labels and groups (boolean masks)."""

    x: np.ndarray
    box: object
    side: np.ndarray
    bottom: np.ndarray
    top: np.ndarray
    bath: np.ndarray
    y_mid: float
    x_left: float
    x_right: float
    a: float
    seed_tip: float


def build_strip(p: CrackParams, a: float) -> Strip:
    """Rows j of ``round(L/a)`` atoms at y = j a sqrt(3)/2, odd rows shifted by a/2; even row count."""
    from hybrid.core.box import Box

    dy = a * np.sqrt(3.0) / 2
    nx = int(round(p.length / a))
    ny = 2 * int(round(p.height / dy / 2)) + 2  # even: the mid-plane lies between two rows
    r_cut = p.make_potential().r_cut
    margin_x = 2 * r_cut + 4.0
    margin_y = 2 * r_cut + 4.0 + 0.5 * p.max_strain * (ny - 1) * dy
    i, j = np.meshgrid(np.arange(nx), np.arange(ny))
    x = np.column_stack([(i + 0.5 * (j % 2)).ravel() * a + margin_x, j.ravel() * dy + margin_y])
    box = Box([nx * a + 2 * margin_x, (ny - 1) * dy + 2 * margin_y], periodic=[False, False])
    y_lo, y_hi = margin_y, margin_y + (ny - 1) * dy
    y_mid = 0.5 * (y_lo + y_hi)
    x_left = margin_x
    bottom = x[:, 1] < y_lo + p.grip
    top = x[:, 1] > y_hi - p.grip
    bath = ~(bottom | top) & ((x[:, 1] < y_lo + p.grip + p.bath) | (x[:, 1] > y_hi - p.grip - p.bath))
    in_crack = x[:, 0] < x_left + p.crack_length
    side = np.where(in_crack, np.where(x[:, 1] > y_mid, 1, -1), 0).astype(np.int8)
    seed_tip = float(x[side != 0, 0].max())
    return Strip(x, box, side, bottom, top, bath, y_mid, x_left, x_left + (nx - 0.5) * a, a, seed_tip)


# ---------------------------------------------------------------------------------- tip tracking
def coordination(x: np.ndarray, side: np.ndarray, r_bond: float = R_BOND) -> np.ndarray:
    """Bonds (pairs within r_bond) of every atom, pairs across the seed crack not counted."""
    from scipy.spatial import cKDTree

    pairs = cKDTree(x).query_pairs(r_bond, output_type="ndarray")
    keep = side[pairs[:, 0]].astype(int) * side[pairs[:, 1]] >= 0
    pairs = pairs[keep]
    return np.bincount(pairs.ravel(), minlength=len(x))


def crack_tip(x: np.ndarray, strip: Strip, coord: np.ndarray | None = None,
              band: float | None = None) -> tuple[float, float]:
    """Tip ``(x, y)`` of the crack connected to the seed (module docstring)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components
    from scipy.spatial import cKDTree

    if coord is None:
        coord = coordination(x, strip.side)
    band = 0.25 * (strip.x[:, 1].max() - strip.x[:, 1].min()) if band is None else band
    cand = np.flatnonzero((coord < 6) & (np.abs(x[:, 1] - strip.y_mid) < band)
                          & (x[:, 0] < strip.x_right - 2.0))
    xc = x[cand]
    pairs = cKDTree(xc).query_pairs(2.0 * strip.a, output_type="ndarray")
    m = len(cand)
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    _, lab = connected_components(g, directed=False)
    seeded = np.unique(lab[strip.side[cand] != 0])
    on = np.isin(lab, seeded)
    if not on.any():
        return float("nan"), float("nan")
    k = np.argmax(np.where(on, xc[:, 0], -np.inf))
    return float(xc[k, 0]), float(xc[k, 1])


# ---------------------------------------------------------------------------------- material
def material(p: CrackParams) -> dict:
    """kT = 0 lattice constant, C11, gamma, c_R and eps_G of the strip (hybrid.solid)."""
    from hybrid.solid import SolidParams, compute_props

    return compute_props(SolidParams(potential=p.potential, kT=0.0, height=p.height))


#: :func:`crystal`'s source at kT = 0 without a file.
COLD = "lattice sums (kT = 0)"


def crystal(p: CrackParams, solid=None, say=lambda msg: None) -> tuple[dict, object]:
    """``(props, source)``: the crystal at the run's kT, the one source of the strip's lattice
    constant (:func:`lattice`), eps_G and c_R for the full strip (:func:`run_crack`) and for the
    coupled crack's band, SPH solid and full-MD reference (:func:`hybrid.coupled_crack.prepare`).

    kT = 0 without a file or dict: :func:`material` (lattice sums).  Otherwise ``solid`` (or ``p.solid``):
    a ``hybrid solid props`` file at the run's kT (checked), the dict of
    :func:`hybrid.solid.compute_props`, or the :class:`hybrid.solid.SolidParams` to compute it
    with; None at kT > 0: computed at the start with the defaults at the strip's height (minutes;
    ``--solid FILE`` reuses one).  ``props`` holds the ``hybrid solid props`` keys and ``eos``.
    """
    from hybrid.solid import SolidParams, compute_props, load

    solid = p.solid if solid is None else solid
    if p.kT == 0 and (solid is None or isinstance(solid, SolidParams)):
        return material(p), COLD
    if solid is None or isinstance(solid, SolidParams):
        sp = solid if solid is not None else SolidParams(potential=p.potential, kT=p.kT, height=p.height)
        say(f"the crystal at kT = {p.kT:g} (hybrid solid props, N = {sp.n}, {sp.steps} steps; --solid FILE reuses one)")
        return compute_props(sp), {"computed": sp.todict()}
    if isinstance(solid, dict):
        return solid, "the props given"
    res = replace(p, solid=str(solid)).solid_result()
    return {**res, "eos": load(solid)[0]}, str(solid)


def lattice(props: dict) -> float:
    """The strip's lattice constant: the zero-pressure one of the crystal at the run's kT (``props``,
    :func:`crystal`), so that the strip starts unstressed between its grips (at kT = 0 the lattice
    sums', as before)."""
    return float(props["a"])


def griffith(p: CrackParams, cold: dict, props: dict | None = None, source=None) -> dict:
    """The Griffith strain (module docstring) and the c_R that speeds are reported in, with their source.

    ``cold``: :func:`material`'s kT = 0 data, used at kT = 0 without ``p.solid``; otherwise
    ``props`` (:func:`crystal`, from ``source``): the run's-kT isothermal C11, surface excess
    energy gamma and c_R.  The error of eps_G propagates those of C11 and gamma.
    """
    if p.kT == 0 and p.solid is None:
        return {"eps_G": float(cold["eps_G"]), "eps_G_err": 0.0, "C11": float(cold["C11"]),
                "gamma": float(cold["gamma"]), "c_R": float(cold["c_R"]),
                "source": "kT = 0 C11 and gamma from lattice sums"}
    from hybrid.solid import griffith_strain

    res = props if props is not None else crystal(p)[0]
    eps = griffith_strain(res["gamma"], res["C11"], p.height)
    rel = 0.5 * math.hypot(res.get("gamma_err", 0.0) / res["gamma"], res["C11_err"] / res["C11"])
    name = Path(source).name if isinstance(source, str) else "hybrid solid props at the start"
    return {"eps_G": eps, "eps_G_err": eps * rel, "C11": float(res["C11"]), "gamma": float(res["gamma"]),
            "c_R": float(res["c_R"]), "source": f"kT = {p.kT:g} isothermal C11 and gamma, c_R of {name}"}


# ---------------------------------------------------------------------------------- dynamic run
def _gap(x, strip):
    return x[strip.top, 1].mean() - x[strip.bottom, 1].mean()


def _initial_state(p: CrackParams, strip: Strip, seed: int):
    """The strip at rest with Maxwell velocities at ``p.kT`` (grips at rest), and the run's generator.

    Both engines start from it, so a native and a LAMMPS run of one seed share their start.
    """
    from md.state import MDState, maxwell_velocities

    rng = np.random.default_rng([p.seed, seed])
    n = len(strip.x)
    m = np.ones(n)
    grips = strip.bottom | strip.top
    v = maxwell_velocities(m, 2, p.kT, rng) if p.kT > 0 else np.zeros((n, 2))
    v[grips] = 0.0
    return MDState(strip.x.copy(), v, m, strip.box), grips, rng


def loading_simulation(p: CrackParams, strip: Strip, st, speed: float, bath_seed: int, threads: int | None = None):
    """The native loading phase: grips at :math:`\\pm` ``speed`` along y, the bath layers at
    ``p.kT``, the seed crack cut (``threads``: :class:`md.simulation.Simulation`'s)."""
    from md.integrators import VelocityVerlet
    from md.loading import Grip, Langevin
    from md.simulation import Simulation

    th = Langevin(p.kT, p.damping, strip.bath, seed=bath_seed) if p.kT > 0 else None
    return Simulation(st, p.make_potential(), VelocityVerlet(p.dt),
                      grips=[Grip(strip.bottom, [0.0, -speed]), Grip(strip.top, [0.0, speed])],
                      thermostat=th, crack=strip.side, threads=threads)


#: Steps of one thermalisation call (a boundary where the run offers its state).
THERM_SEGMENT = 1000

ROWS = ("t", "strain", "stress", "tip_x", "tip_y", "U", "K", "work", "heat", "delta_int")


def advance_to_end(run, total: int, label: str, progress: bool, at_boundary, step) -> None:
    """Call ``run.advance()`` (one sample or one segment of a seed's run) until ``run.phase`` is
    ``"done"``, with a progress bar over ``total`` samples (``run.samples`` so far), offering
    ``run.get_state`` after every call at step ``step()`` (:data:`hybrid.core.resumable.Boundary`).
    Shared by the full strip's :class:`SeedRun` and the coupled crack's seed runs."""
    from hybrid.core.progress import progress_bar

    with progress_bar(total, label, "sample", progress, leave=False, initial=run.samples) as bar:
        while run.phase != "done":
            before = run.samples
            run.advance()
            bar.update(run.samples - before)
            if at_boundary is not None:
                at_boundary(run.get_state, step())


class SeedRun:
    """One native loading run (module docstring), one sample at a time, with its complete state.

    Phases: ``therm`` (the Langevin thermalisation, in calls of :data:`THERM_SEGMENT`
    steps), ``load`` (one sample per call), ``done``.  :meth:`get_state` holds the
    simulation's state (:meth:`md.Simulation.get_state`: atoms, clock, ledger, the bath's
    generator), the loading protocol's numbers (initial gap, centre, grip speed, energies
    at the start of loading, seed tip) and the rows so far (the tip history);
    :meth:`set_state` into a fresh run of the same settings continues bit for bit.
    """

    def __init__(self, p: CrackParams, strip: Strip, seed: int):
        from md.integrators import VelocityVerlet

        self.p, self.strip, self.seed = p, strip, seed
        self.pot = p.make_potential()
        self.st, self.grips, rng = _initial_state(p, strip, seed)
        self.integ = VelocityVerlet(p.dt)
        self.n_therm = int(round(p.therm_time / p.dt)) if p.kT > 0 else 0
        # both seeds now, in the order drawn before: nothing else draws from rng in between
        self.therm_seed = int(rng.integers(2 ** 31)) if self.n_therm > 0 else None
        self.bath_seed = int(rng.integers(2 ** 31))
        self.chunk = max(1, int(round(p.sample_time / p.dt)))
        self.rows = {k: [] for k in ROWS}
        self.book = np.zeros(3)  # work, heat, integrator error of finished phases
        self.held, self.t_hold, self.t = False, None, 0.0
        self.phase = "therm"
        self.sim = self._therm_sim() if self.n_therm > 0 else None
        if self.sim is None:
            self._start_loading()

    # the protocol ------------------------------------------------------------------------
    def _therm_sim(self):
        from md.loading import Grip, Langevin
        from md.simulation import Simulation

        return Simulation(self.st, self.pot, self.integ, grips=[Grip(self.grips, np.zeros(2))],
                          thermostat=Langevin(self.p.kT, self.p.damping, ~self.grips, seed=self.therm_seed),
                          crack=self.strip.side)

    def _load_sim(self, speed: float):
        return loading_simulation(self.p, self.strip, self.st, speed, self.bath_seed)

    def _start_loading(self) -> None:
        """The grips start to move and the free atoms get the homogeneous velocity profile.

        The clock restarts, so that every sample is one whole segment of the simulation
        whatever the length of the thermalisation.
        """
        st, strip, p = self.st, self.strip, self.p
        st.step, st.t = 0, 0.0
        self.gap0 = _gap(st.x, strip)
        self.yc = 0.5 * (st.x[strip.top, 1].mean() + st.x[strip.bottom, 1].mean())
        self.vg = 0.5 * p.strain_rate * self.gap0
        free = ~self.grips
        st.v[free, 1] += p.strain_rate * (st.x[free, 1] - self.yc)
        self.sim = self._load_sim(self.vg)
        self.u0 = self.sim.compute()[0]
        self.k0 = st.kinetic_energy()
        self.tip0 = crack_tip(st.x, strip)[0]
        self.phase = "load"

    @property
    def samples(self) -> int:
        return len(self.rows["t"])

    def advance(self) -> None:
        """One thermalisation call or one sample of the loading."""
        p, st, strip, sim = self.p, self.st, self.strip, self.sim
        if self.phase == "therm":
            sim.run(min(THERM_SEGMENT, self.n_therm - st.step))
            if st.step >= self.n_therm:
                self._start_loading()
            return
        tr = sim.run(self.chunk, sample_every=self.chunk, segment=self.chunk)
        self.t += self.chunk * p.dt
        x = st.x
        strain = _gap(x, strip) / self.gap0 - 1.0
        f = sim.compute()[1]
        tx, ty = crack_tip(x, strip, coordination(x, strip.side))
        for k, val in (("t", self.t), ("strain", strain),
                       ("stress", grip_stress(p, strip, f)),
                       ("tip_x", tx), ("tip_y", ty), ("U", tr.U[-1]), ("K", tr.K[-1]),
                       ("work", self.book[0] + sim.work), ("heat", self.book[1] + sim.heat),
                       ("delta_int", self.book[2] + tr.delta_int[-1])):
            self.rows[k].append(val)
        through = tx > strip.x_right - 2 * ADVANCE
        if through or strain >= p.max_strain or (self.held and self.t - self.t_hold >= p.hold_time):
            self.phase = "done"
        elif p.hold_at is not None and not self.held and strain >= p.hold_at:
            self.held, self.t_hold = True, self.t
            free = ~self.grips
            st.v[free, 1] -= p.strain_rate * (st.x[free, 1] - self.yc)  # the ramp stops with the grips
            self.sim = self._load_sim(0.0)
            # the stop's change of K (grips and ramp profile) is work of the loading device
            self.book += (sim.work + st.kinetic_energy() - tr.K[-1], sim.heat, tr.delta_int[-1])

    # state ---------------------------------------------------------------------------------
    def get_state(self) -> dict:
        out = {"phase": self.phase, "sim": self.sim.get_state()}
        if self.phase != "therm":
            out.update({"gap0": self.gap0, "yc": self.yc, "vg": self.vg, "u0": self.u0, "k0": self.k0,
                        "tip0": self.tip0, "t": self.t, "held": self.held, "book": self.book.copy(),
                        "rows": {k: np.asarray(v, dtype=float) for k, v in self.rows.items()}})
            if self.held:
                out["t_hold"] = self.t_hold
        return out

    def set_state(self, state: dict) -> None:
        self.phase = str(state["phase"])
        if self.phase != "therm":
            for k in ("gap0", "yc", "vg", "u0", "k0", "tip0", "t"):
                setattr(self, k, float(state[k]))
            self.held = bool(state["held"])
            self.t_hold = float(state["t_hold"]) if self.held else None
            self.book = np.array(state["book"], dtype=float)
            self.rows = {k: [float(v) for v in state["rows"][k]] for k in ROWS}
            self.sim = self._load_sim(0.0 if self.held else self.vg)
        elif self.sim is None:
            raise ValueError("state: a thermalisation state for a run without thermalisation")
        self.sim.set_state(state["sim"])

    def run(self, progress: bool = False, at_boundary=None) -> dict:
        """Advance to the end, offering the state after every call (:data:`hybrid.core.resumable.Boundary`);
        return the time series and figures."""
        p = self.p
        total = int(np.ceil(p.max_strain / (p.strain_rate * p.sample_time)))
        advance_to_end(self, total, f"crack seed {self.seed}", progress, at_boundary, lambda: self.st.step)
        return self.result()

    def result(self) -> dict:
        out = _with_residual({k: np.asarray(v, dtype=float) for k, v in self.rows.items()}, self.u0, self.k0)
        out["tip0"] = self.tip0
        out["final_x"] = self.st.x.copy()
        out["final_coord"] = coordination(self.st.x, self.strip.side)
        out.update(analyse(out, self.tip0, self.strip, self.t_hold))
        return out


def grip_stress(p: CrackParams, strip: Strip, f: np.ndarray) -> float:
    """Tension on the grips per length from the forces ``f`` on the atoms: top less bottom, halved."""
    return 0.5 * (-f[strip.top, 1].sum() + f[strip.bottom, 1].sum()) / p.length


def rest_stress(p: CrackParams, strip: Strip, seed: int, time: float) -> dict:
    """The grip stress of the strip at rest (grip strain 0) at ``p.kT``: seed ``seed``'s
    thermalisation (:class:`SeedRun`'s, grips at rest), then ``time`` more of it with the grip
    stress sampled every ``p.sample_time``; its mean and the block-averaged standard error
    (:func:`hybrid.core.stats.block_average`).  Zero within its error when the strip is laid on
    the run's-kT lattice (:func:`lattice`); compressive on the kT = 0 lattice at kT > 0."""
    from hybrid.core.stats import block_average

    run = SeedRun(p, strip, seed)
    if run.phase != "therm":
        raise ValueError(f"kT: the strip at rest needs kT > 0 (a thermalisation), got {p.kT}")
    run.sim.run(run.n_therm)
    stress = []
    for _ in range(int(round(time / p.sample_time))):
        run.sim.run(run.chunk, sample_every=run.chunk, segment=run.chunk)
        stress.append(grip_stress(p, strip, run.sim.compute()[1]))
    e = block_average(np.asarray(stress))
    return {"mean": float(e.mean), "err": float(e.err), "series": np.asarray(stress)}


def _with_residual(rows: dict, u0: float, k0: float) -> dict:
    r"""``rows`` with the ledger's residual :math:`W - \Delta K - \Delta U - Q - \delta_{int}` added
    (round-off: every other term is exact bookkeeping, :mod:`md.loading`)."""
    rows["residual"] = rows["work"] - (rows["K"] - k0) - (rows["U"] - u0) - rows["heat"] - rows["delta_int"]
    return rows


def run_seed(p: CrackParams, strip: Strip, seed: int, progress: bool = False, resume: dict | None = None,
             at_boundary=None) -> dict:
    """One loading run (:class:`SeedRun`); returns its time series and figures (module docstring)."""
    run = SeedRun(p, strip, seed)
    if resume is not None:
        run.set_state(resume)
    return run.run(progress, at_boundary)


def _ids(mask) -> list[str]:
    """LAMMPS ids (1-based, our order) of ``mask`` in chunks of 400 for ``group ... id``."""
    ids = np.flatnonzero(mask) + 1
    return [" ".join(map(str, c)) for c in np.array_split(ids, max(1, len(ids) // 400 + 1)) if len(c)]


def _by_id(mask) -> np.ndarray:
    """``mask`` indexed by LAMMPS atom id (entry 0 unused)."""
    return np.concatenate([[False], np.asarray(mask, dtype=bool)])


def _set_velocities(lmp, v: np.ndarray) -> None:
    """Every atom's velocity (n, 2) in our order (``scatter_atoms``: each rank keeps its own)."""
    v3 = np.zeros((len(v), 3))
    v3[:, :2] = v
    lmp.scatter_atoms("v", 1, 3, np.ctypeslib.as_ctypes(v3.ravel()))


def lammps_strip(p: CrackParams, strip: Strip, st, rng: np.random.Generator):
    """LAMMPS holding the strip ``st``: groups, the seed crack excluded, ``fix nve`` on the free
    atoms and the native bath on all of them (thermalisation; :class:`hybrid.lammps.hook.GripBathHook`).

    Returns ``(lmp, hook)``; the caller closes ``lmp``.
    """
    from hybrid.lammps.hook import GripBathHook
    from hybrid.lammps.md import RUN_STYLE, build_lammps

    grips = strip.bottom | strip.top
    lmp = build_lammps(st, p.make_potential(), RUN_STYLE, dt=p.dt)
    try:
        for name, mask in (("bottom", strip.bottom), ("top", strip.top),
                           ("lower", strip.side < 0), ("upper", strip.side > 0)):
            for ids in _ids(mask):
                lmp.command(f"group {name} id {ids}")
        lmp.commands_list(["group grips union bottom top", "group free subtract all grips",
                           "neigh_modify exclude group lower upper", "fix nve free nve"])
        hook = GripBathHook(lmp, 2, _by_id(grips), _by_id(~grips), p.kT, p.damping, rng)
    except Exception:
        lmp.close()
        raise
    return lmp, hook


def lammps_loading(lmp, hook, strip: Strip) -> None:
    """Switch :func:`lammps_strip`'s instance to the loading phase: every atom integrated, the
    grips held on their set velocities (``fix setforce``, after the hook's fix so that the
    hook books their power first), the bath on its layers; then ``run 0`` (the forces)."""
    hook.bath = _by_id(strip.bath)
    lmp.commands_list(["unfix nve", "fix nve all nve", "fix holdtop top setforce 0 0 0",
                       "fix holdbot bottom setforce 0 0 0", "unfix 2d", "fix 2d all enforce2d",
                       "thermo_style custom step pe c_ke f_holdtop[2] f_holdbot[2]", "run 0 post no"])


def run_seed_lammps(p: CrackParams, strip: Strip, seed: int, progress: bool = False, resume: dict | None = None,
                    at_boundary=None) -> dict | None:
    r""":func:`run_seed` in LAMMPS (``--engine lammps``): the same strip, groups, protocol and ledger.

    ``pair_style table`` (:data:`hybrid.lammps.md.RUN_STYLE`), ``neigh_modify exclude
    group lower upper`` for the seed crack, ``fix nve`` + ``fix setforce 0 0 0`` with the
    velocities set on the grips.  The Langevin bath and the grips' work are the native
    ones, applied inside LAMMPS's steps by :class:`hybrid.lammps.hook.GripBathHook` on
    each rank's own atoms, so the ledger :math:`W = \Delta K + \Delta U + Q + \delta_{int}`
    is booked as in :func:`run_seed`; the bath's random numbers are each rank's own.

    Collective (:mod:`hybrid.lammps.parallel`): under ``mpirun -np K`` every rank runs it
    with LAMMPS spread over the ranks; the crack tip is found on rank 0 (which alone gets
    the result; the others return None) and broadcast, so all ranks stop together.

    ``at_boundary`` (rank 0's, :data:`hybrid.core.resumable.Boundary`) is offered the state
    after every sample during loading (positions and velocities gathered from LAMMPS, the
    protocol's numbers, the energies where the ledger starts and the rows so far);
    ``resume`` rebuilds the LAMMPS instance from it and goes on loading, the ledger's work
    and heat carried on.  That continuation is statistical, not exact: the bath's noise
    restarts from new per-rank streams (seed, rank, samples done) and LAMMPS's force sums
    follow its own atom order.  A stop signal met in rank 0's save ends every rank there.
    """
    return _seed_lammps(p, strip, seed, progress, resume, None if at_boundary is None else RootOnly(at_boundary))


@collective
def _seed_lammps(p: CrackParams, strip: Strip, seed: int, progress: bool, resume: dict | None,
                 offer: RootOnly | None) -> dict | None:
    """:func:`run_seed_lammps` on every rank (``offer``: its ``at_boundary``, rank 0's alone)."""
    from hybrid.core.checkpoint import RunInterrupted
    from hybrid.core.progress import progress_bar
    from hybrid.lammps.md import _gather, total_energy
    from hybrid.lammps.md import run as lammps_run
    from md.loading import integrator_error

    w = world()
    hint = f"reduce --dt (now {p.dt:g}) or --strain-rate"
    st, grips, rng = _initial_state(p, strip, seed)
    free = ~grips
    base = int(rng.integers(2 ** 31))
    if resume is not None:
        st.x, st.v = np.array(resume["x"], dtype=float), np.array(resume["v"], dtype=float)
        rows = {k: [float(v) for v in resume["rows"][k]] for k in ROWS}
        streams = [base, w.rank, len(rows["t"])]  # a new stream for the continuation
    else:
        streams = [base, w.rank]
    lmp, hook = lammps_strip(p, strip, st, np.random.default_rng(streams))
    try:
        if resume is None:
            n_therm = int(round(p.therm_time / p.dt))
            if n_therm > 0 and p.kT > 0:
                lammps_run(lmp, f"run {n_therm} post no", hint)
                hook.check()
            x = _gather(lmp, "x", 2)
            vv = _gather(lmp, "v", 2)
            gap0 = _gap(x, strip)
            yc = 0.5 * (x[strip.top, 1].mean() + x[strip.bottom, 1].mean())
            vg = 0.5 * p.strain_rate * gap0
            vv[free, 1] += p.strain_rate * (x[free, 1] - yc)
            vv[strip.top] = (0.0, vg)
            vv[strip.bottom] = (0.0, -vg)
            _set_velocities(lmp, vv)
            lammps_loading(lmp, hook, strip)
            hook.work = hook.heat = hook.force_work = 0.0  # the ledger starts with the loading (run_seed)
            u0, k0 = total_energy(lmp)
            b0 = hook.totals()[3]
            books = (0.0, 0.0, 0.0, b0)
            rows = {k: [] for k in ROWS}
            tip0 = crack_tip(x, strip)[0] if w.root else None
            t, held, t_hold = 0.0, False, None
        else:
            x = st.x
            lammps_loading(lmp, hook, strip)
            gap0, yc, vg, tip0, t, u0, k0, b0 = (float(resume[k]) for k in
                                                 ("gap0", "yc", "vg", "tip0", "t", "u0", "k0", "b0"))
            held = bool(resume["held"])
            t_hold = float(resume["t_hold"]) if held else None
            # the books so far, on rank 0 alone (hook.totals sums the ranks)
            books = tuple(float(b) for b in resume["books"])
            if w.root:
                hook.work, hook.heat, hook.force_work = books[:3]
        chunk = max(1, int(round(p.sample_time / p.dt)))

        def capture():
            out = {"x": x, "v": v_now, "gap0": gap0, "yc": yc, "vg": vg, "tip0": tip0, "t": t, "u0": u0,
                   "k0": k0, "b0": b0, "books": np.array(books), "held": held,
                   "rows": {k: np.asarray(v, dtype=float) for k, v in rows.items()}}
            return {**out, "t_hold": t_hold} if held else out

        bar = progress_bar(int(np.ceil(p.max_strain / (p.strain_rate * p.sample_time))), f"crack seed {seed}",
                           "sample", progress and w.root, leave=False, initial=len(rows["t"]))
        while True:
            lammps_run(lmp, f"run {chunk} post no", hint)
            hook.check()
            t += chunk * p.dt
            x = _gather(lmp, "x", 2)
            ft, fb = lmp.get_thermo("f_holdtop[2]"), lmp.get_thermo("f_holdbot[2]")
            strain = _gap(x, strip) / gap0 - 1.0
            coord = coordination(x, strip.side) if w.root else None
            tx, ty = bcast(crack_tip(x, strip, coord) if w.root else None)
            u, k = total_energy(lmp)
            books = hook.totals()
            work, heat, force_work, offset = books
            for key, val in (("t", t), ("strain", strain), ("stress", 0.5 * (-ft + fb) / p.length),
                             ("tip_x", tx), ("tip_y", ty), ("U", u), ("K", k), ("work", work), ("heat", heat),
                             ("delta_int", integrator_error(u, u0, force_work, offset, b0))):
                rows[key].append(val)
            bar.update(1)
            if tx > strip.x_right - 2 * ADVANCE or strain >= p.max_strain or (held and t - t_hold >= p.hold_time):
                break
            if p.hold_at is not None and not held and strain >= p.hold_at:
                held, t_hold = True, t
                vv = _gather(lmp, "v", 2)
                k_run = 0.5 * hook.m * float(np.sum(vv * vv))
                vv[free, 1] -= p.strain_rate * (x[free, 1] - yc)  # the ramp stops with the grips
                vv[grips] = 0.0
                _set_velocities(lmp, vv)
                dk = 0.5 * hook.m * float(np.sum(vv * vv)) - k_run  # work of the loading device (run_seed)
                books = (books[0] + dk, *books[1:])
                if w.root:
                    hook.work += dk
            if offer is not None:  # every rank gathers; rank 0 decides, and a stop ends all ranks here
                v_now = _gather(lmp, "v", 2)
                stop = None
                if w.root:
                    try:
                        offer.value(capture, len(rows["t"]) * chunk)
                    except RunInterrupted as exc:
                        stop = exc
                if bcast(stop is not None):
                    bar.close()
                    if w.root:
                        raise stop
                    return None
        bar.close()
    finally:
        lmp.close()
    if not w.root:
        return None
    out = _with_residual({k: np.asarray(v, dtype=float) for k, v in rows.items()}, u0, k0)
    out["tip0"] = tip0
    out["final_x"] = x
    out["final_coord"] = coord
    out.update(analyse(out, tip0, strip, t_hold))
    return out


def zero_stress_strain(strain: np.ndarray, stress: np.ndarray, eps_init: float) -> float:
    """The grip strain of zero grip stress on the parabola fitted to the stress against the
    strain between 0.05 and 0.8 ``eps_init`` (elastic, the tip at rest; the crystal softens as
    it stretches, hence the parabola).  A strip built with the kT = 0 lattice constant and
    thermalised at kT > 0 between the grips starts compressed: this is the strain it takes to
    undo that (0 at kT = 0 up to the fit's own error)."""
    el = (strain > 0.05 * eps_init) & (strain < 0.8 * eps_init) & np.isfinite(stress)
    if el.sum() < 4:
        return float("nan")
    _, c1, c0 = np.polyfit(strain[el], stress[el], 2)
    return float(-c0 / c1)


def analyse(run: dict, tip0: float, strip: Strip, t_hold: float | None = None, stall: int = 5) -> dict:
    """Initiation strain, tip speed and mid-plane departure over the run of the crack.

    Initiation: the strain interpolated linearly to the tip's crossing of ``tip0 + ADVANCE``
    between the two samples around it, at time ``t_init``; with the grips held from ``t_hold``
    (``--hold-at``), ``init_in_hold`` says whether that came during the hold (thermal initiation at
    the held strain) and ``t_in_hold`` after how long (NaN: trapped for the whole hold).  First advance ``eps_advance``: the same at the tip's
    last crossing of ``tip0 + a`` (one lattice spacing, two bonds) before initiation, so that
    a thermal flicker of the tip that falls back is not counted.  ``eps_zero_stress``
    (:func:`zero_stress_strain`): the grip strain at which the strip would carry no stress.

    The run of the crack: from initiation (tip ``ADVANCE`` beyond ``tip0``) to the first
    sample after which the tip gains less than 1 sigma in ``stall`` samples (arrest,
    deflection out of the tracked band or the right end).  Ledger: ``ledger_rel``, the
    largest residual over the largest work (and ``integrator_rel``, the same of
    ``delta_int``, where the rows book it apart from a ``residual``).  Speed: least-squares slope of
    tip x against t over it.  Left the mid-plane: the tip farther than 2 a from it while
    running (until 2 ADVANCE short of where it stops); ``kinked_at_stop``: the same
    over the whole run, stop included.
    """
    tip, t = run["tip_x"], run["t"]
    beyond = np.flatnonzero(tip >= tip0 + ADVANCE)
    out = {"eps_init": float("nan"), "eps_advance": float("nan"), "eps_zero_stress": float("nan"),
           "v_tip": float("nan"), "left_midplane": False, "t_init": float("nan"),
           "init_in_hold": False, "t_in_hold": float("nan"), "t_hold": float("nan") if t_hold is None else t_hold,
           "tip_y_dev": float("nan"), "run_window": (0, 0)}
    out["v_tip_series"] = np.gradient(tip, t) if len(t) > 1 else np.zeros_like(t)
    w = np.abs(run["work"]).max() if len(t) else 0.0
    rel = lambda row: float(np.abs(row).max() / w) if w > 0 else 0.0
    if "residual" in run:  # the integrator's error booked as its own row (md.loading)
        out["ledger_rel"], out["integrator_rel"] = rel(run["residual"]), rel(run["delta_int"])
    else:  # rows whose delta_int is what is left of W - dE - Q (hybrid.coupled_crack)
        out["ledger_rel"] = rel(run["delta_int"])
    if not beyond.size:
        return out
    i0 = int(beyond[0])
    reach = np.fmax.accumulate(np.nan_to_num(tip, nan=-np.inf))
    i1 = i0
    while i1 + stall < len(t) and reach[i1 + stall] - reach[i1] >= 1.0:
        i1 += 1
    i1 = min(i1 + stall, len(t) - 1) if i1 + stall < len(t) else len(t) - 1
    sel = np.arange(i0, i1 + 1)
    sel = sel[np.isfinite(tip[sel]) & (tip[sel] <= reach[i1])]
    e = run["strain"]

    def crossing(i, level, e=e):  # strain (or time) linear in the tip between samples i - 1 and i
        if i > 0 and np.isfinite(tip[i - 1]) and tip[i] > tip[i - 1]:
            return float(e[i - 1] + (level - tip[i - 1]) / (tip[i] - tip[i - 1]) * (e[i] - e[i - 1]))
        return float(e[i])

    out["eps_init"] = crossing(i0, tip0 + ADVANCE)
    out["t_init"] = crossing(i0, tip0 + ADVANCE, t)
    if t_hold is not None and out["t_init"] > t_hold:
        out["init_in_hold"], out["t_in_hold"] = True, out["t_init"] - t_hold
    ahead = np.nan_to_num(tip[:i0 + 1], nan=-np.inf) >= tip0 + strip.a
    j = int(np.flatnonzero(~ahead)[-1]) + 1 if not ahead.all() else 0  # the last crossing before initiation
    out["eps_advance"] = crossing(j, tip0 + strip.a)
    if "stress" in run:
        out["eps_zero_stress"] = zero_stress_strain(e, run["stress"], out["eps_init"])
    out["run_window"] = (i0, int(i1))
    if sel.size >= 3:
        out["v_tip"] = float(np.polyfit(t[sel], tip[sel], 1)[0])
    dy = np.abs(run["tip_y"] - strip.y_mid)
    running = sel[tip[sel] <= max(reach[i1] - 2 * ADVANCE, tip0 + ADVANCE)]
    out["tip_y_dev"] = float(np.nanmax(dy[running])) if running.size else float("nan")  # ran through between samples
    out["left_midplane"] = bool(out["tip_y_dev"] > 2.0 * strip.a)
    out["kinked_at_stop"] = bool(np.nanmax(dy[sel]) > 2.0 * strip.a)
    out["arrest_x"] = float(reach[i1] - strip.x_left)
    return out


# ---------------------------------------------------------------------------------- quasistatic
def relaxer(p: CrackParams, strip: Strip):
    """kT = 0 relaxation of the strip's free atoms, the grips held where they are (scipy
    conjugate gradients to |F| < 1e-6 per component, the seed crack cut).

    Returns ``relax(x, stop=None) -> (x relaxed, U)``; ``stop(y)``, asked every 200
    iterations, ends the relaxation early when true (a crack running away).
    """
    from scipy.optimize import minimize

    from md.integrators import VelocityVerlet
    from md.simulation import Simulation
    from md.state import MDState

    x0 = strip.x
    sim = Simulation(MDState(x0.copy(), np.zeros_like(x0), np.ones(len(x0)), strip.box), p.make_potential(),
                     VelocityVerlet(p.dt), crack=strip.side)
    free = ~(strip.bottom | strip.top)

    def relax(x, stop=None):
        def at(flat):
            y = x.copy()
            y[free] = flat.reshape(-1, 2)
            return y

        def fun(flat):
            u, f, _ = sim.compute(at(flat))
            return u, -f[free].ravel()

        calls = [0]

        def check(intermediate_result):
            calls[0] += 1
            if stop is not None and calls[0] % 200 == 0 and stop(at(intermediate_result.x)):
                raise StopIteration

        res = minimize(fun, x[free].ravel(), jac=True, method="CG", callback=check,
                       options={"gtol": 1e-6, "maxiter": 20000})
        return at(res.x), float(res.fun)

    return relax


def pulled(strip: Strip, x: np.ndarray, eps: float, eps_prev: float = 0.0) -> np.ndarray:
    r"""``x`` (at grip strain ``eps_prev``) with the grips at grip strain ``eps``: each grip
    moved rigidly by :math:`\pm\epsilon\,g_0/2` from the built strip (g_0 the gap of the grips'
    centroids), as the dynamic run's grips move, and the free atoms stretched affinely
    between the grips' inner rows (a start for :func:`relaxer`)."""
    x0, grips = strip.x, strip.bottom | strip.top
    g0 = _gap(x0, strip)
    lo, hi = x0[strip.bottom, 1].max(), x0[strip.top, 1].min()
    yc, inner = 0.5 * (lo + hi), hi - lo
    y = x.copy()
    y[~grips, 1] = yc + (x[~grips, 1] - yc) * (inner + eps * g0) / (inner + eps_prev * g0)
    y[strip.top, 1] = x0[strip.top, 1] + 0.5 * eps * g0
    y[strip.bottom, 1] = x0[strip.bottom, 1] - 0.5 * eps * g0
    return y


def release_rate(p: CrackParams, mat: dict, fractions: tuple = (0.85, 1.04), da: float = 10.0) -> dict:
    r"""The strip's energy release rate at kT = 0 against the long-strip formula behind eps_G.

    Relaxed energies U(a0 -+ da/2) at fixed grip strains ``fractions`` of the formula's eps_G
    (:func:`pulled`, then relaxed; below eps_+, so the seed stays put, and close to the strip's
    own Griffith strain, which is where the quadratic law is used): cutting the pairs along a crack
    longer by :math:`\Delta a` costs :math:`2\gamma\,\Delta a` and releases
    :math:`G\,\Delta a`, so :math:`\Delta U/\Delta a = 2\gamma - k\epsilon^2` (G quadratic in
    the strain).  Two strains give k and gamma; a crack longer than h in a long strip has
    :math:`k = C_{11} h/2` in linear elasticity (between rigid grips :math:`C_{11} h_{eff}/2`,
    :math:`h_{eff} = g_0^2/h_{inner}`), and :math:`\sqrt{2\gamma/k}` is the Griffith strain of
    the strip as built (``eps_G``) against :func:`griffith`'s formula.  ``mat``:
    :func:`material`'s data.
    """
    strains = tuple(float(f * mat["eps_G"]) for f in fractions)
    du, tips = {e: [] for e in strains}, []
    for c in (p.crack_length - da / 2, p.crack_length + da / 2):
        strip = build_strip(replace(p, crack_length=c), mat["a"])
        relax = relaxer(p, strip)
        tips.append(strip.seed_tip)
        for e in strains:
            du[e].append(relax(pulled(strip, strip.x, e))[1])
    dadx = tips[1] - tips[0]
    slope = [(du[e][1] - du[e][0]) / dadx for e in strains]  # 2 gamma - k eps^2
    (e1, e2), (s1, s2) = strains, slope
    k = (s1 - s2) / (e2 ** 2 - e1 ** 2)
    gamma = 0.5 * (s1 + k * e1 ** 2)
    return {"k": k, "gamma": gamma, "eps_G": math.sqrt(2 * gamma / k), "da": dadx, "strains": list(strains)}


def quasistatic(p: CrackParams, strip: Strip, eps_start: float, eps_stop: float, resume: dict | None = None,
                at_boundary=None) -> dict:
    """Lattice-trapping bound eps_+: kT = 0 relaxations at rising strain, the bracket then
    bisected to ``p.qs_tol`` (module docstring).

    ``at_boundary`` (:data:`hybrid.core.resumable.Boundary`) is offered the state after every
    relaxed strain (positions, the strains and tips so far, the next strain); ``resume``
    continues from it (the relaxations are deterministic).
    """
    x0 = strip.x.copy()
    relax = relaxer(p, strip)
    if resume is None:
        x = relax(x0.copy())[0]
        tip0 = crack_tip(x, strip)[0]
        strains, tips = [], []
        eps_prev, eps, eps_hi = 0.0, eps_start, float("nan")
    else:
        x, tip0 = np.array(resume["x"], dtype=float), float(resume["tip0"])
        strains, tips = [float(v) for v in resume["strain"]], [float(v) for v in resume["tip_x"]]
        eps_prev, eps, eps_hi = float(resume["eps_prev"]), float(resume["eps"]), float(resume["eps_hi"])

    def runaway(y):  # a crack 2 ADVANCE on is advancing: the rest of its run is not needed
        return crack_tip(y, strip)[0] > tip0 + 2 * ADVANCE

    def more():  # the next strain to relax at, or None when done
        if np.isnan(eps_hi):
            return eps if eps <= eps_stop + 1e-12 else None
        return 0.5 * (eps_prev + eps_hi) if eps_hi - eps_prev > p.qs_tol * (1 + 1e-9) else None

    while (eps := more()) is not None:
        y = relax(pulled(strip, x, eps, eps_prev), runaway)[0]  # from the last trapped state
        tip = crack_tip(y, strip)[0]
        strains.append(eps)
        tips.append(tip)
        if tip > tip0 + 0.5 * strip.a:
            eps_hi = eps
        else:
            x, eps_prev = y, eps
            eps = eps + p.qs_step
        if at_boundary is not None:
            at_boundary(lambda: {"x": x.copy(), "tip0": tip0, "strain": np.array(strains), "tip_x": np.array(tips),
                                 "eps_prev": eps_prev, "eps": eps, "eps_hi": eps_hi}, len(strains))
    found = np.isfinite(eps_hi)
    return {"strain": np.array(strains), "tip_x": np.array(tips), "eps_plus": eps_hi, "tip0": tip0,
            "eps_plus_lower": eps_prev if found else float("nan")}


# ---------------------------------------------------------------------------------- demo
def _storable(run: dict) -> dict:
    """A seed's result as checkpoint state (tuples as arrays)."""
    return {k: (np.asarray(v) if isinstance(v, tuple) else v) for k, v in run.items()}


def _result(state: dict) -> dict:
    """:func:`_storable` undone."""
    out = dict(state)
    out["run_window"] = tuple(int(i) for i in out["run_window"])
    return out


def run_crack(p: CrackParams, quasistatic_bound: bool = False, progress: bool = False,
              say=lambda msg: None, resume: dict | None = None, at_boundary=None, solid=None) -> dict:
    """All seeds (and the quasistatic bound if asked); returns runs, material and the summary.

    The strip is laid on the run's-kT lattice and eps_G, c_R are the run's kT's (:func:`crystal`
    of ``solid``, by default ``p.solid`` or computed at the start); the quasistatic bound eps_+
    is a kT = 0 figure, found on the strip laid on the kT = 0 lattice (unstressed at kT = 0).

    ``at_boundary`` (:data:`hybrid.core.resumable.Boundary`) is offered the demo's state
    after every sample: ``seeds`` (the final state of every finished seed and the state
    of the one running, :meth:`SeedRun.get_state`) and ``quasistatic`` (its state, once
    begun); ``resume`` continues from it (finished seeds are rebuilt from their final
    states, or for LAMMPS from their results).  Native runs continue bit for bit, LAMMPS
    runs (``engine = lammps``) only statistically (:func:`run_seed_lammps`).
    """
    mat = material(p)
    props, source = crystal(p, solid, say)
    grif = griffith(p, mat, props, source)
    strip = build_strip(p, lattice(props))
    say(f"strip: {len(strip.x)} atoms, a = {strip.a:.5f}, seed tip at x = {strip.seed_tip - strip.x_left:.2f}")
    resume = resume or {}
    begun = dict(resume.get("seeds", {}))
    finals: dict = {}  # final states of the finished seeds (native) or their results (LAMMPS)
    runs = []
    for k in range(p.seeds):
        hook = None
        if at_boundary is not None:
            def hook(capture, step, k=k):
                at_boundary(lambda: {"seeds": {**finals, str(k): capture()}}, step)
        if p.engine == "lammps":
            done = begun.get(str(k), {}).get("result")
            runs.append(_result(done) if done is not None else
                        run_seed_lammps(p, strip, k, progress, begun.get(str(k)), hook))
            finals[str(k)] = {"result": _storable(runs[-1])}
        else:
            run = SeedRun(p, strip, k)
            if str(k) in begun:
                run.set_state(begun[str(k)])
            runs.append(run.run(progress, hook))
            finals[str(k)] = run.get_state()
        r = runs[-1]
        say(f"seed {k}: eps_init = {r['eps_init']:.4g}, v_tip/c_R = {r['v_tip'] / grif['c_R']:.3g}, "
            f"tip left the mid-plane: {'yes' if r['left_midplane'] else 'no'}, ledger residual {r['ledger_rel']:.2g}, "
            f"integrator {r['integrator_rel']:.2g}")
    qs = None
    if quasistatic_bound:
        hook = None
        if at_boundary is not None:
            def hook(capture, step):
                at_boundary(lambda: {"seeds": dict(finals), "quasistatic": capture()}, step)
        cold = strip if p.kT == 0 else build_strip(p, mat["a"])
        qs = quasistatic(p, cold, 0.8 * mat["eps_G"], p.max_strain, resume.get("quasistatic"), hook)
        say(f"quasistatic (kT = 0): eps_+ = {qs['eps_plus']:.4g}")
    eps = np.array([r["eps_init"] for r in runs])
    eps_adv = np.array([r["eps_advance"] for r in runs])
    eps_0 = np.array([r.get("eps_zero_stress", float("nan")) for r in runs])
    vt = np.array([r["v_tip"] for r in runs]) / grif["c_R"]
    err = lambda a: float(np.std(a[np.isfinite(a)], ddof=1) / np.sqrt(np.isfinite(a).sum())) \
        if np.isfinite(a).sum() > 1 else float("nan")
    mean = lambda a: float(np.nanmean(a)) if np.isfinite(a).any() else float("nan")
    summary = {"eps_init": mean(eps), "eps_init_err": err(eps), "eps_griffith": grif["eps_G"],
               "eps_griffith_err": grif["eps_G_err"], "eps_griffith_source": grif["source"],
               "eps_griffith_kT0": float(mat["eps_G"]),
               "eps_plus": float(qs["eps_plus"]) if qs else None,
               "eps_plus_lower": float(qs["eps_plus_lower"]) if qs else None,
               "v_tip_over_cR": mean(vt), "v_tip_over_cR_err": err(vt), "engine": p.engine,
               "seeds": p.seeds,
               "eps_advance": mean(eps_adv), "eps_advance_err": err(eps_adv),
               "eps_zero_stress": mean(eps_0), "eps_zero_stress_err": err(eps_0),
               "eps_init_seeds": eps.tolist(), "eps_advance_seeds": eps_adv.tolist(), "v_tip_over_cR_seeds": vt.tolist(),
               "eps_init_spread": float(np.nanstd(eps, ddof=1)) if np.isfinite(eps).sum() > 1 else float("nan"),
               "left_midplane": [r["left_midplane"] for r in runs],
               "kinked_at_stop": [r.get("kinked_at_stop", False) for r in runs],
               "stop_x": [r.get("arrest_x", float("nan")) for r in runs],
               "ledger_rel": float(np.max([r["ledger_rel"] for r in runs])),
               "integrator_rel": float(np.max([r["integrator_rel"] for r in runs])),
               "c_R": grif["c_R"], "C11": grif["C11"], "gamma": grif["gamma"],
               "a": strip.a, "a_kT0": float(mat["a"]), "n_atoms": len(strip.x)}
    if p.hold_at is not None:  # the strain held and, per seed, whether and when the crack initiated while held
        held = [r["strain"][np.searchsorted(r["t"], r["t_hold"])] for r in runs if np.isfinite(r["t_hold"])]
        t_in = np.array([r["t_in_hold"] for r in runs])
        summary.update({"strain_held": float(np.mean(held)) if held else float("nan"),
                        "held": [bool(np.isfinite(r["t_hold"])) for r in runs],
                        "init_in_hold": [bool(r["init_in_hold"]) for r in runs],
                        "t_in_hold": t_in.tolist(), "t_in_hold_mean": mean(t_in), "t_in_hold_err": err(t_in)})
    return {"runs": runs, "quasistatic": qs, "strip": strip, "material": mat, "summary": summary}


def json_summary(res: dict) -> dict:
    return {k: res["summary"][k] for k in JSON_KEYS}


def write(path: str, res: dict, p: CrackParams, prov: dict, resumed_from: int = 0, wall_s: float | None = None) -> None:
    import h5py

    with h5py.File(path, "w") as f:
        f.attrs["layout"] = "hybrid-crack/1"
        for k, v in prov.items():
            f.attrs[k] = v
        f.attrs["resumed_from_step"] = resumed_from
        if wall_s is not None:
            f.attrs["wall_s"] = wall_s
        f.attrs["params"] = json.dumps(p.todict())
        f.attrs["summary"] = json.dumps(res["summary"], default=float)
        for k, r in enumerate(res["runs"]):
            g = f.create_group(f"seed_{k}")
            for name in ("t", "strain", "stress", "tip_x", "tip_y", "U", "K", "work", "heat", "delta_int",
                         "residual"):
                g.create_dataset(name, data=r[name])
            g.create_dataset("v_tip", data=r["v_tip_series"])
            g.attrs.update({"eps_init": r["eps_init"], "eps_advance": r["eps_advance"], "v_tip": r["v_tip"],
                            "tip0": r["tip0"],
                            "run_window": r["run_window"], "tip_y_dev": r["tip_y_dev"],
                            "kinked_at_stop": r.get("kinked_at_stop", False),
                            "left_midplane": r["left_midplane"], "ledger_rel": r["ledger_rel"],
                            "integrator_rel": r["integrator_rel"]})
            g = f.create_group(f"final_{k}")
            g.create_dataset("x", data=r["final_x"])
            g.create_dataset("coordination", data=r["final_coord"])
        if res["quasistatic"] is not None:
            q = res["quasistatic"]
            g = f.create_group("quasistatic")
            g.create_dataset("strain", data=q["strain"])
            g.create_dataset("tip_x", data=q["tip_x"])
            g.attrs["eps_plus"] = q["eps_plus"]
            g.attrs["eps_plus_lower"] = q["eps_plus_lower"]


def plot(res: dict, png: str) -> None:
    """Last frame of seed 0 coloured by coordination with the tip marked; tip and stress curves."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r, strip = res["runs"][0], res["strip"]
    fig, axs = plt.subplots(3, 1, figsize=(9, 9), gridspec_kw={"height_ratios": [2, 1, 1]})
    x = r["final_x"]
    sc = axs[0].scatter(x[:, 0], x[:, 1], c=np.minimum(r["final_coord"], 6), s=1.5, cmap="viridis", vmin=2, vmax=6)
    axs[0].plot(r["tip_x"][-1], r["tip_y"][-1], "r+", ms=12, mew=2, label="tip")
    axs[0].set_aspect("equal")
    axs[0].legend(loc="upper right")
    fig.colorbar(sc, ax=axs[0], label="bonds")
    for k, run in enumerate(res["runs"]):
        axs[1].plot(run["t"], run["tip_x"] - strip.x_left, label=f"seed {k}")
        axs[2].plot(run["strain"], run["stress"])
    axs[1].set_xlabel("t")
    axs[1].set_ylabel("tip x")
    axs[2].axvline(res["summary"]["eps_griffith"], color="k", ls=":", label="eps_G")
    axs[2].set_xlabel("grip strain")
    axs[2].set_ylabel("grip stress")
    axs[2].legend()
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def write_xyz(path: str, res: dict) -> None:
    """Last frame of every seed as extxyz frames (ASE), with the bond count as a column."""
    from hybrid.atomsio import write_extxyz

    strip = res["strip"]
    for k, r in enumerate(res["runs"]):
        write_extxyz(path, r["final_x"], strip.box.lengths, strip.box.periodic, append=k > 0,
                     info={"seed": k, "tip_x": r["tip_x"][-1], "tip_y": r["tip_y"][-1]},
                     coordination=r["final_coord"], crack_side=strip.side)
