r"""A coupled channel: MD zone below, SPH zone above, joined by an overlap band.

Layout, with channel coordinates y, periodic in x with width ``lx = nx * spacing``:

.. code-block:: text

    y_top + wall   +--------------------+  SPH top wall (kT_top, u_top)
    y_top          |   SPH fluid rows   |
    y_e            |.....band edge......|  MD reflecting edge + boundary force
    y_I            |----interface-------|  buffer = [y_I, y_e] (kicked atoms)
    y_I - 2dr      |.....ghost rows.....|  SPH ghosts sampled from the atoms
    0              +--------------------+  MD outer wall (diffuse at kT_w, u_w, or specular)

The band is ``[y_I - n_g s, y_e]``, with ``n_g = ceil(2 dr/s)`` ghost rows and a buffer of
at least one potential range.  It is therefore at least ``2 dr + sigma`` wide, more than
the ``sigma + dr`` the scheme needs.  One coupling step advances both zones by
``h = k dt``:

1. MD: ``k`` velocity-Verlet steps with both edges (:func:`coupling.md_zone.md_interval`),
   sampling the ghost fields every ``sample_every`` steps;
2. the interval's samples join an exponential moving average of time constant
   ``window``, which gives the ghost fields :math:`\rho_g, \mathbf u_g, kT_g`;
3. SPH: one RK4 step of ``h`` with those ghosts.  It books the momentum
   :math:`\mathbf P_{G\to F}` and energy :math:`E_{G\to F}` that crossed into the fluid
   (:class:`coupling.sph_zone.SPHZone`);
4. the buffer atoms get :math:`\Delta\mathbf P = -\mathbf P_{G\to F} - \mathbf I_{band}` and
   :math:`\Delta E = -E_{G\to F}` (:func:`coupling.md_zone.exchange_kick`).  This hands
   back the band edge's impulse :math:`\mathbf I_{band}` too, so the only net momentum
   entering the MD from above is the SPH stress;
5. a slow piston moves the band edge so that the mean of that compensation vanishes.
   The fixed atom count of the MD zone then still carries the SPH pressure with a
   uniform buffer (:meth:`CoupledChannel._piston`).  The edge's potential-energy change
   is taken out by the same thermostat;
6. the ledger books everything (:mod:`coupling.ledger`).

``k`` is set by the SPH's stable step: the conduction limit
:math:`0.06\,dr^2\rho c_v/\kappa` is 0.082 for ``dr = 2.5``, kappa = 6.5 and the paper's
:math:`c_v = 1/0.7`, while
MD needs ``dt = 0.002``.  So ``k = 40`` (h = 0.08), and the Python part of a coupling
step is spread over 40 compiled MD steps.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass, field

import numpy as np

from hybrid.core.checks import check_fields, in_range, integer_in, positive, real, require
from hybrid.core.kernels import WeightFunction
from hybrid.core.progress import progress_bar
from md import Posch
from md.state import maxwell_velocities
from sph.boundaries import boundary_energies
from sph.eos import PAPER, UnphysicalState
from sph.system import SPHParams
from sph.transport import Transport

from .ledger import Ledger
from .md_zone import B_BAND_P, B_OUTER_E, B_OUTER_P, GhostSampler, MDZone, OuterWall, SlabBins
from .sampling import ghost_fields
from .sph_zone import SPHZone
from .walls import BoundaryForce

#: Current MD estimate of the transport coefficients at rho = 1, kT = 1.  These are the
#: Green-Kubo runs of ``examples/transport_coefficients.py --quick`` (native N = 400:
#: eta(t_c = 1) = 1.34 +- 0.08, kappa(t_c = 2) = 7.5 +- 0.7; N = 1600: kappa 5.8 +- 0.6;
#: LAMMPS: eta 1.38 +- 0.09, kappa 6.2 +- 0.6; kappa is their weighted mean).  A
#: TransportTable from the full run replaces them (``transport=``).
MD_TRANSPORT = {"eta": 1.34, "eta_bulk": 0.44, "kappa": 6.5}

#: Fewest atoms the buffer must hold.  The kick spreads each interval's momentum over the
#: buffer mass M_B, and the thermostat must absorb its energy, about dP^2/2M_B + vbar dP.
#: With 5 atoms a fluctuation asked for more heat than they held (1.5 sigma buffer, nx = 8).
MIN_BUFFER_ATOMS = 20


def md_transport() -> Transport:
    """Constant transport law at the current MD estimate :data:`MD_TRANSPORT`."""
    return Transport(**MD_TRANSPORT)


@dataclass(frozen=True, eq=False)
class ChannelParams:
    """Geometry, material and numerics of a coupled channel (reduced units; module doc).

    ``potential`` is the atoms' pair potential (any of :mod:`md.potentials`, default Posch);
    ``eos`` and ``transport`` must describe the same material, and the band edge's boundary
    force must be fitted with it (:func:`coupling.walls.fit_boundary_force`, ``potential=``).

    ``kT_profile`` (optional, (kT at y = 0, kT at y_top)) starts both zones on a linear
    temperature profile instead of uniform ``kT``.  ``viscosity`` is the SPH's viscous form
    (:class:`sph.system.SPHParams`).  The default 'pair' is the one-step form: with the
    paper's two-step stress the SPH rows of a Couette flow pair up (the odd-even mode) and
    slip at walls, and the coupled demo measured an SPH viscosity 18% above its input
    (1.58 for 1.34).  The pair form gives 1.35 in the same channel.  ``background_pressure``:
    the :math:`P_b` subtracted in the SPH's equation of motion (:class:`sph.SPHParams`), the
    SPH flows' remedy of the lattice's shear stiffness (particles at rest are a solid with a
    shear modulus proportional to the pressure, which the pair sums see as :math:`P - P_b`);
    'auto' is the EOS pressure at (``rho``, ``kT``), 0 (default) the paper's form.  The interface
    still hands the MD the full pressure's exchange (:mod:`coupling.sph_zone`).  Not the default:
    in the coupled Couette flow it moved the SPH zone's effective viscosity by about 1%, not the
    8-10% it lies above its law, and in the coupled heat conduction it steepened the SPH's
    temperature profile (README, "Coupling MD and SPH").  ``shifting``, ``shifting_pressure``,
    ``shifting_time``: the SPH engine's particle shifting (:class:`sph.SPHParams`; 'transport-velocity',
    Adami, Hu and Adams 2013, a background pressure :math:`p_s` acting for :math:`\\tau`, default None:
    the coupling step ``h``), default 'none'; its momentum flux's force on the fluid is booked on its
    own (ledger ``tv_P``, ``tv_E``, :mod:`coupling.sph_zone`).  RK4 needs
    :math:`1.91\\,\\tau p_s h/\\rho < 2.785` with Lucy at 2.5 spacings (README, "Transport velocity"):
    :math:`\\tau p_s < 18` at the default h.  Not the default: in the coupled Couette flow the
    SPH zone's pressure pairs carry more shear stress with it, not less (0.091 without, 0.25 at
    :math:`\\tau p_s = 4`; README, "Remedies measured").  ``ghost_rows``:
    'follow' (default) moves the ghost rows with the MD material along y, relaxing to
    their lattice heights over ``relax`` (:meth:`coupling.sph_zone.SPHZone.set_ghosts`).
    'fixed' keeps their heights.  To fixed rows the fluid's normal motion meets a rigid
    wall: a compression pulse reflects 30-52% of its energy, against 3-8% when the rows
    follow (falling with the wavelength; ``examples/coupled_pulse.py``, :mod:`coupling.pulse`).
    """

    nx: int = 12
    spacing: float = 1.0
    md_height: float = 12.0
    buffer: float = 3.0
    sph_rows: int = 12
    kernel: str = "lucy"
    dr: float = 2.5
    rho: float = 1.0
    kT: float = 1.0
    dt: float = 0.002
    interval: int = 40
    window: float = 2.0
    sample_every: int = 10
    outer: OuterWall = field(default_factory=OuterWall)
    kT_top: float = 1.0
    u_top: float = 0.0
    potential: object = field(default_factory=Posch)
    eos: object = PAPER
    transport: object = field(default_factory=md_transport)
    viscosity: str = "pair"
    background_pressure: object = 0.0
    shifting: str = "none"
    shifting_pressure: float = 0.0
    shifting_time: float | None = None
    ghost_rows: str = "follow"
    relax: float = 20.0
    kT_profile: tuple | None = None
    bin_width: float = 0.5
    fluxes: bool = True
    piston: float = 20.0
    seed: int = 1

    def __post_init__(self):
        r_cut = self.potential.r_cut
        w = WeightFunction(self.kernel, self.dr, 2)  # checks kernel and dr
        # plain ranges first, so that the geometric checks below never divide by a bad value
        require("spacing", real(self.spacing) and 0.5 <= self.spacing <= self.dr / 1.5,
                f"in [0.5, dr/1.5 = {self.dr / 1.5:.3g}]", self.spacing)
        in_range("rho", self.rho, 0.5, 1.5)
        in_range("kT", self.kT, 0.2, 5)
        in_range("dt", self.dt, 0, 0.005, low_open=True)
        integer_in("sample_every", self.sample_every, 1)
        integer_in("interval", self.interval, 1)
        positive("window", self.window)
        require("piston", real(self.piston) and self.piston >= 0, ">= 0 (0: fixed band edge)", self.piston)
        require("ghost_rows", self.ghost_rows in ("fixed", "follow"), "'fixed' or 'follow'", self.ghost_rows)
        Pb = self.background_pressure
        require("background_pressure", Pb == "auto" or (real(Pb) and Pb >= 0),
                "'auto' or a number >= 0 (0: the paper's form)", Pb)
        positive("relax", self.relax)
        require("shifting", self.shifting in ("none", "transport-velocity"), "'none' or 'transport-velocity'",
                self.shifting)
        if self.shifting != "none":
            positive("shifting_pressure", self.shifting_pressure)
            require("shifting_time", self.shifting_time is None or (real(self.shifting_time) and self.shifting_time > 0),
                    "None (the coupling step interval*dt) or a number > 0", self.shifting_time)
        positive("kT_top", self.kT_top)
        require("u_top", real(self.u_top), "finite", self.u_top)
        in_range("bin_width", self.bin_width, 0.05, 2)
        require("fluxes", isinstance(self.fluxes, (bool, np.bool_)), "True or False", self.fluxes)
        integer_in("seed", self.seed, 0)
        integer_in("nx", self.nx, 1)
        integer_in("sph_rows", self.sph_rows, 1)
        positive("buffer", self.buffer)
        positive("md_height", self.md_height)
        ng = math.ceil(2.0 * self.dr / self.spacing - 1e-12)
        check_fields(self, [
            ("nx", self.nx * self.spacing > max(2 * r_cut, 2 * self.dr),
             f"an integer with nx * spacing > max(2 sigma, 2 dr) = {max(2 * r_cut, 2 * self.dr):g}"),
            ("buffer", self.buffer >= r_cut and self.buffer * self.nx * self.spacing * self.rho >= MIN_BUFFER_ATOMS,
             f">= the potential range {r_cut:g} and hold >= {MIN_BUFFER_ATOMS} atoms "
             f"(buffer * nx * spacing * rho)"),
            ("md_height", self.md_height >= ng * self.spacing + self.dr + 3.0,
             f">= ghost depth + dr + 3 = {ng * self.spacing + self.dr + 3.0:g}"),
            ("sph_rows", self.sph_rows * self.spacing >= self.buffer + 2 * self.dr,
             "an integer with sph_rows * spacing >= buffer + 2 dr"),
            ("interval", self.interval % self.sample_every == 0, f"a multiple of sample_every = {self.sample_every}"),
        ])
        if not isinstance(self.outer, OuterWall):
            raise ValueError(f"outer: must be an OuterWall, got {type(self.outer).__name__}")
        if self.kT_profile is not None:
            prof = np.asarray(self.kT_profile, dtype=object).ravel()
            if not (prof.size == 2 and all(real(t) and t > 0 for t in prof)):
                raise ValueError(f"kT_profile: must be two temperatures > 0, got {self.kT_profile!r}")
        object.__setattr__(self, "_weight", w)

    @property
    def weight(self) -> WeightFunction:
        return self._weight

    @property
    def p_background(self) -> float:
        """The SPH's background pressure :math:`P_b`: 'auto' is the EOS pressure at (rho, kT)."""
        if self.background_pressure != "auto":
            return float(self.background_pressure)
        e = boundary_energies(self.eos, np.array([self.rho]), np.array([self.kT]), "temperature")
        return float(self.eos.pressure(np.array([self.rho]), e)[0])

    @property
    def tau_shift(self) -> float:
        """The transport velocity's :math:`\\tau`: ``shifting_time``, or the coupling step ``h`` if None (0 when off)."""
        if self.shifting == "none":
            return 0.0
        return self.h if self.shifting_time is None else float(self.shifting_time)

    def sph_params(self, background_pressure=None) -> SPHParams:
        """The SPH zone's :class:`sph.SPHParams`: weight function, EOS, transport law, viscous form, background
        pressure (``background_pressure`` replaces :attr:`p_background` when given) and shifting."""
        on = self.shifting != "none"
        return SPHParams(self.weight, self.eos, self.transport, viscosity=self.viscosity,
                         background_pressure=self.p_background if background_pressure is None else background_pressure,
                         shifting=self.shifting, shifting_pressure=float(self.shifting_pressure) if on else 0.0,
                         shifting_time=self.tau_shift)

    @property
    def lx(self) -> float:
        return self.nx * self.spacing

    @property
    def y_interface(self) -> float:
        return float(self.md_height)

    @property
    def y_edge(self) -> float:
        return float(self.md_height + self.buffer)

    @property
    def y_top(self) -> float:
        return float(self.md_height + self.sph_rows * self.spacing)

    def sph_row(self, y) -> np.ndarray:
        """The SPH fluid row (0 at the interface, one per lattice spacing) of heights ``y``, clipped to the rows:
        the bins of the SPH profiles (:meth:`CoupledChannel.profiles`)."""
        return np.clip(((np.asarray(y) - self.y_interface) / self.spacing).astype(int), 0, self.sph_rows - 1)

    @property
    def sph_row_y(self) -> np.ndarray:
        """Mid-heights of the rows of :meth:`sph_row`."""
        return self.y_interface + (np.arange(self.sph_rows) + 0.5) * self.spacing

    @property
    def n_ghost_rows(self) -> int:
        return math.ceil(2.0 * self.dr / self.spacing - 1e-12)

    @property
    def band(self) -> tuple[float, float]:
        """Lower and upper end of the overlap band (ghost rows to band edge)."""
        return self.y_interface - self.n_ghost_rows * self.spacing, self.y_edge

    @property
    def h(self) -> float:
        """Coupling step = SPH time step ``interval * dt``."""
        return self.interval * self.dt

    def temperature_at(self, y):
        """Initial temperature at height ``y``."""
        if self.kT_profile is None:
            return np.full(np.shape(y), float(self.kT))
        lo, hi = self.kT_profile
        return lo + (hi - lo) * np.asarray(y, dtype=np.float64) / self.y_top

    def todict(self) -> dict:
        out = {k: v for k, v in asdict(self).items() if k not in ("outer", "potential", "eos", "transport", "_weight")}
        out.update(outer=self.outer.todict(), potential=self.potential.todict(), eos=self.eos.todict(),
                   transport=self.transport.todict(),
                   lx=self.lx, y_interface=self.y_interface, y_edge=self.y_edge, y_top=self.y_top,
                   band=list(self.band), h=self.h, p_background=self.p_background)
        if out["kT_profile"] is None:
            out["kT_profile"] = "none"
        if out["shifting_time"] is None:
            out["shifting_time"] = "none"
        return out


def md_lattice(lx: float, height: float, rho: float, rng: np.random.Generator,
               jitter: float = 0.05) -> np.ndarray:
    """Triangular lattice filling ``[0, lx) x [0, height]`` at density close to ``rho``."""
    a = np.sqrt(2.0 / (np.sqrt(3.0) * rho))
    ncol = max(3, int(round(lx / a)))
    ax = lx / ncol
    dy = 1.0 / (rho * ax)
    nrow = max(2, int(round(height / dy)))
    dy = height / nrow
    i, j = np.meshgrid(np.arange(ncol), np.arange(nrow), indexing="xy")
    x = ax * (i + 0.5 * (j % 2) + 0.25)
    y = dy * (j + 0.5)
    pos = np.column_stack([x.ravel(), y.ravel()])
    pos += jitter * ax * rng.uniform(-1.0, 1.0, pos.shape)
    pos[:, 0] %= lx
    pos[:, 1] = np.clip(pos[:, 1], 1e-6, height - 1e-6)
    return pos


class CoupledChannel:
    """The coupled MD + SPH channel of the module docstring.

    Parameters
    ----------
    params : ChannelParams
    boundary_force : BoundaryForce
        Edge force of the MD zone (:func:`coupling.walls.fit_boundary_force`).
    thermalize : int
        Fewest MD steps run before coupling with the atoms' peculiar velocities rescaled to
        the initial temperature profile every 100 steps, continued until the lattice start
        has relaxed (:meth:`_thermalize`; not part of the ledger).  The ghost fields start
        from the MD's samples over the second half of it (:meth:`_prior`).
    md_zone : callable
        Builds the MD zone from :class:`coupling.md_zone.MDZone`'s arguments and returns an
        object with its interface (the engine switch): ``MDZone`` itself (native, default) or
        a LAMMPS-backed zone (:class:`hybrid.lammps.zone.LammpsZone`).
    """

    def __init__(self, params: ChannelParams, boundary_force: BoundaryForce, thermalize: int = 2000,
                 md_zone=MDZone):
        p = self.params = params
        rng = np.random.default_rng(p.seed)
        x = md_lattice(p.lx, p.y_edge, p.rho, rng)
        m = np.ones(len(x))
        v = maxwell_velocities(m, 2, 1.0, rng) * np.sqrt(p.temperature_at(x[:, 1]))[:, None]
        self.md = md_zone(x, v, m, p.lx, p.y_edge, p.y_interface, p.potential, boundary_force, p.outer, p.dt,
                         seed=p.seed)
        sph_params = p.sph_params()
        self.sph = SPHZone(sph_params, p.spacing, p.nx, p.sph_rows, p.y_interface, p.rho, p.kT,
                           p.kT_top, p.u_top)
        s = self.sph
        y_sph = s.x[:, 1] + s.y0
        kT0 = p.temperature_at(y_sph)
        s.e[:] = s.energy(p.rho, kT0)
        s.kT_set[s.ghost] = kT0[s.ghost]
        limit = s.stable_step()
        if p.h > limit.dt:
            raise ValueError(f"interval: the coupling step interval*dt = {p.h:g} must be <= the SPH "
                             f"stable step {limit.dt:.4g} (set by {limit.limiting}), got {p.interval}")
        self.sampler = GhostSampler(s.ghost_row_y, p.nx, p.spacing, p.weight)
        self.bins = SlabBins(self.md.box.lengths[1], p.bin_width)
        self._deficit = 0.0
        rho_, kT_ = p.rho, p.kT
        dP = p.eos.pressure(rho_ * 1.001, p.eos.energy(rho_ * 1.001, kT_)) - p.eos.pressure(rho_ * 0.999, p.eos.energy(rho_ * 0.999, kT_))
        self._bulk_modulus = float(rho_ * dP / (0.002 * rho_))
        self._decay = math.exp(-p.h / p.window)
        self._moments = None
        self._start_sample = None  # the MD's ghost samples while thermalizing (_prior)
        self.thermalization = np.zeros(0)  # per 100-step block: kinetic energy before the rescale / target
        self.last_sample = None  # the latest interval's ghost sums, before averaging
        self.ledger = Ledger()
        self.steps = 0
        self.sph_profile = None
        self.reset_profiles()
        if thermalize:
            self._thermalize(thermalize)
        self._record(np.zeros(2), 0.0, np.zeros(2), np.zeros(2), 0.0, 0.0, 0.0,
                     np.zeros(2), 0.0, np.zeros(2), 0.0, self.md.totals()["energy"], 0, 0.0)

    # ------------------------------------------------------------------------
    def get_state(self) -> dict:
        """The complete dynamic state, for a checkpoint (:mod:`hybrid.core.checkpoint`).

        Both zones (atoms with their list, reference positions and generator; fluid with its
        engine's cell order), the sampler's rows and sums, the ghost window, the piston, the
        profiles since :meth:`reset_profiles`, the ledger and the step count.  A channel
        built from the same parameters and given this state (:meth:`restored`) continues bit
        for bit as this one would with the native zone; with the LAMMPS zone only statistically
        (:meth:`hybrid.lammps.zone.LammpsZone.get_state`).
        """
        return {"md": self.md.get_state(), "sph": self.sph.get_state(), "sampler": self.sampler.get_state(),
                "bins": self.bins.get_state(), "ledger": self.ledger.get_state(), "steps": self.steps,
                "deficit": self._deficit, "moments": self._moments, "start_sample": self._start_sample,
                "last_sample": self.last_sample,
                "thermalization": self.thermalization, "sph_profile": self.sph_profile}

    @classmethod
    def restored(cls, params: ChannelParams, boundary_force: BoundaryForce, state: dict,
                 md_zone=MDZone) -> CoupledChannel:
        """The channel of ``params`` in the :meth:`get_state` ``state`` (no thermalization run),
        its MD zone built by ``md_zone`` (the engine the state was saved with)."""
        ch = cls(params, boundary_force, thermalize=0, md_zone=md_zone)
        ch.md.set_state(state["md"])
        ch.sph.set_state(state["sph"])
        ch.sampler.set_state(state["sampler"])
        ch.bins.set_state(state["bins"])
        ch.ledger.set_state(state["ledger"])
        ch.steps, ch._deficit = int(state["steps"]), float(state["deficit"])
        ch._moments, ch._start_sample = state["moments"], state["start_sample"]
        ch.last_sample = state["last_sample"]
        ch.thermalization = state["thermalization"]
        ch.sph_profile = state["sph_profile"]
        return ch

    def _thermalize(self, nsteps: int) -> None:
        r"""Rescale the atoms to the initial profile every 100 steps, for at least ``nsteps``
        steps and until the lattice start has relaxed.

        From the lattice the potential energy rises as the structure melts, at the cost
        of the kinetic energy: 100 steps after a rescale the kinetic energy is 4.6% short
        of its target over the first 2 time units (rho = kT = 1), then 0.3% +- 0.4%.  A
        coupled run started inside that relaxation began with the MD about 5% cold
        (thermalize = 400: kT 0.945), and the walls took some 100 time units to reheat it.
        The rescaling goes on until the ratio :math:`r` of the kinetic energy before a
        rescale to its target has :math:`|\bar r - 1| < 0.01` over the last 10 blocks
        (relaxed: within 0.013 of 1 in 9 sets of 10, so it may go on a few blocks more;
        the first 10 blocks: 0.954); at most 200 blocks beyond ``nsteps`` (then a warning).
        The ghost samples of the second half of the blocks are the ghosts' start (:meth:`_prior`).
        """
        z, p = self.md, self.params
        nslab = int(math.ceil(p.y_edge))
        blocks = max(1, nsteps // 100)
        ratios, samples = [], []
        target = p.temperature_at(np.arange(nslab) + 0.5)
        while True:
            z.advance(100, self.sampler, self.bins, 100, False)
            samples.append(self.sampler.take())
            ratios.append(z.rescale_slabs(target))
            relaxed = len(ratios) >= 10 and abs(np.mean(ratios[-10:]) - 1.0) < 0.01
            if len(ratios) >= blocks and (relaxed or len(ratios) >= blocks + 200):
                break
        if not relaxed:
            warnings.warn(f"thermalize: the MD's kinetic energy still drifts after {len(ratios) * 100} steps "
                          f"(last 10 blocks at {np.mean(ratios[-10:]):.4f} of the target)", RuntimeWarning,
                          stacklevel=3)
        self.thermalization = np.array(ratios)
        self._start_sample = np.sum(samples[len(samples) // 2:], axis=0)
        self.bins.acc[:] = 0.0
        self.bins.samples = 0

    def close(self) -> None:
        """Release the MD zone's engine (a LAMMPS instance, on every MPI rank)."""
        self.md.close()

    @property
    def y_plane(self) -> float:
        """The SPH plane (between the two middle fluid rows) where the SPH's own fluxes are sampled."""
        p = self.params
        return p.y_interface + (p.sph_rows // 2) * p.spacing

    def reset_profiles(self) -> None:
        """Restart the time averages of the MD slab profiles and the SPH profiles."""
        self.bins.acc[:] = 0.0
        self.bins.samples = 0
        p = self.params
        nb = p.sph_rows
        self.sph_profile = {"n": np.zeros(nb), "samples": 0, "plane_P": np.zeros(2), "plane_E": 0.0,
                            **{k: np.zeros(nb) for k in ("rho", "ux", "kT", "sxy", "qy", "P", "ay")}}

    def _sample_sph(self) -> None:
        """Add the fluid fields, binned by lattice row (one row per bin), to the SPH profile."""
        f = self.sph.fields()
        p = self.params
        prof = self.sph_profile
        k = p.sph_row(f["y"])
        for key, val in (("rho", f["rho"]), ("ux", f["u"][:, 0]), ("kT", f["kT"]),
                         ("sxy", f["stress"][:, 0, 1]), ("qy", f["heat_flux"][:, 1]), ("P", f["P"]),
                         ("ay", f["accel"][:, 1])):
            prof[key] += np.bincount(k, val, prof["n"].size)
        prof["n"] += np.bincount(k, minlength=prof["n"].size)
        prof["samples"] += 1
        P, E = self.sph.plane_flux(self.y_plane)
        prof["plane_P"] += P
        prof["plane_E"] += E

    def _band_totals(self) -> tuple:
        p = self.params
        lo, hi = p.band
        s = self.sph
        fl = s.fluid & (s.x[:, 1] + s.y0 <= hi)
        sv = s.m[fl, None] * s.v[fl]
        sk = float(0.5 * (sv * s.v[fl]).sum())
        return (*self.md.band_totals(lo), float(s.m[fl].sum()), sv.sum(axis=0), sk,
                sk + float(s.m[fl] @ s.e[fl]))

    def recount(self) -> dict:
        """Zone totals counted afresh from the particle data, for :meth:`coupling.ledger.Ledger.audit`.

        Mass: atoms inside the MD zone (:func:`coupling.md_zone.recount_window`) and fluid
        particles between the top ghost row and the bottom wall row (a particle that leaked
        through a boundary is not counted).  Energy:
        kinetic energy plus the pair and edge energies evaluated from the positions with a
        new neighbour list (the zone's own ``U``, ``V_edges`` are carried along its steps);
        the fluid's :math:`\\sum m(v^2/2 + e)`.
        """
        s = self.sph
        ys = s.x[:, 1] + s.y0
        lo, hi = ys[s.ghost].max(), ys[~(s.fluid | s.ghost)].min()
        fl = s.fluid & (ys > lo) & (ys < hi)
        return {"md": self.md.recount(),
                "sph": {"mass": float(s.m[fl].sum()), "momentum": s.m[s.fluid] @ s.v[s.fluid],
                        "energy": float(0.5 * s.m[s.fluid] @ (s.v[s.fluid] ** 2).sum(axis=1)
                                        + s.m[s.fluid] @ s.e[s.fluid])}}

    def balance(self) -> dict:
        """The ledger's checks (:meth:`Ledger.balance`) and its audit against :meth:`recount`."""
        return self.ledger.balance() | self.ledger.audit(self.recount())

    def _record(self, outer_P, outer_E, band_P, kick_P, kick_E, kick_K, kick_Q, wall_P, wall_E,
                cross_P, cross_E, md_E_pre, n_buffer, edge_V, bg_P=np.zeros(2), bg_E=0.0, tv_P=np.zeros(2),
                tv_E=0.0) -> None:
        md, sph = self.md.totals(), self.sph.totals()
        bm, bp, bk, sm, sp, sk, se = self._band_totals()
        self.ledger.record(
            t=self.steps * self.params.h, md_mass=md["mass"], md_P=md["momentum"], md_E=md["energy"],
            md_E_pre=md_E_pre, outer_P=outer_P, outer_E=outer_E, band_P=band_P, kick_P=kick_P,
            kick_E=kick_E, kick_K=kick_K, kick_Q=kick_Q, sph_mass=sph["mass"], sph_P=sph["momentum"],
            sph_E=sph["energy"], wall_P=wall_P, wall_E=wall_E, cross_P=cross_P, cross_E=cross_E,
            bg_P=bg_P, bg_E=bg_E, tv_P=tv_P, tv_E=tv_E,
            band_md_mass=bm, band_md_P=bp, band_md_K=bk, band_sph_mass=sm, band_sph_P=sp,
            band_sph_K=sk, band_sph_E=se, n_buffer=n_buffer, edge_y=self.md.y_edge, edge_V=edge_V)

    # ------------------------------------------------------------------------
    def ghost_fields(self) -> dict:
        """Current (time-averaged) ghost fields sampled from the atoms (:func:`coupling.sampling.ghost_fields`)."""
        return ghost_fields(self._moments, 2)

    def _prior(self, raw: np.ndarray) -> np.ndarray:
        """Window contents standing for the state before coupling, with the weight of one interval.

        After a thermalization, the MD's own samples over its second half (the MD's
        equilibrated state; 10 samples per ghost with the default 2000 steps); without one, the ghosts'
        initial rho, u = 0 and kT.  The averaging window starts from it, so the ghost
        fields start from the MD's state rather than from one interval's noisy sample.
        The stress and heat-flux columns (not sampled while thermalizing) are the interval's.
        """
        p, s = self.params, self.sph
        prior = raw.copy()
        count = raw[:, 5]
        start = self._start_sample
        if start is not None and np.all(start[:, 5] > 0):
            prior[:, :6] = start[:, :6] * (count / start[:, 5])[:, None]
            return prior
        prior[:, 0] = p.rho * count
        prior[:, 1:3] = 0.0
        prior[:, 3] = s.kT_set[s.ghost_index] * raw[:, 4]
        return prior

    def step(self) -> None:
        """One coupling step (module docstring)."""
        p, z, s = self.params, self.md, self.sph
        book0 = z.book.copy()
        self.sampler.row_x0[:] = s.ghost_row_x0()
        self.sampler.row_y[:] = s.ghost_rows_y()
        step0 = z.step
        z.advance(p.interval, self.sampler, self.bins, p.sample_every, p.fluxes)
        self.bins.samples += (step0 + p.interval) // p.sample_every - step0 // p.sample_every
        db = z.book - book0
        raw = self.last_sample = self.sampler.take()
        if self._moments is None:
            self._moments = self._prior(raw)
        self._moments = self._decay * self._moments + (1.0 - self._decay) * raw
        g = self.ghost_fields()
        s.set_ghosts(g["rho"], g["u"], g["kT"], p.ghost_rows == "follow", p.relax)
        self.sampler.u_ref[:] = g["u"]
        e_pre = z.totals()["energy"]
        try:
            booked = s.step(p.h)
        except UnphysicalState as exc:
            from md.simulation import SimulationUnstable

            raise SimulationUnstable(
                f"coupling step {self.steps + 1} (t = {self.steps * p.h:g}): SPH zone: {exc}; the ghost "
                f"or fluid state left the equation of state's range: lengthen the ghost window or "
                f"use an EOS fitted over the run's range") from None
        cross_P, cross_E, wall_P, wall_E = booked[0:2], booked[2], booked[3:5], booked[5]
        bg_P, bg_E, tv_P, tv_E = booked[6:8], booked[8], booked[9:11], booked[11]
        band_P = db[B_BAND_P:B_BAND_P + 2]
        kick_P = -cross_P - band_P
        edge_V = self._piston(kick_P[1])
        kick_E = -cross_E - edge_V
        nb, dk, heat = z.kick(kick_P, kick_E)
        self.steps += 1
        self._record(db[B_OUTER_P:B_OUTER_P + 2], db[B_OUTER_E], band_P, kick_P, kick_E, dk, heat,
                     wall_P, wall_E, cross_P, cross_E, e_pre, nb, edge_V, bg_P, bg_E, tv_P, tv_E)

    def _piston(self, kick_y: float) -> float:
        r"""Move the band edge so that the mean compensation kick vanishes; returns the edge's energy change.

        The kick's normal part, per area and time, is the pressure the edge fails to carry,
        :math:`\Delta P = \Delta P_y/(l_x h)`.  It is averaged over ``piston/4``.  The edge
        then moves by :math:`\delta y_e = (h/\tau_p)\,w\,\overline{\Delta P}/K_T` per step
        (w: buffer width, :math:`K_T = \rho\,\partial P/\partial\rho|_T` of the SPH EOS),
        which restores the buffer density that carries the pressure.  The move is kept in
        ``[y_I + buffer/2, y_I + 2 buffer]``.
        """
        p, z = self.params, self.md
        if p.piston == 0:
            return 0.0
        a = min(1.0, 4.0 * p.h / p.piston)
        self._deficit += a * (kick_y / (p.lx * p.h) - self._deficit)
        w = z.y_edge - z.y_interface
        y_new = z.y_edge + (p.h / p.piston) * w * self._deficit / self._bulk_modulus
        y_new = min(max(y_new, z.y_interface + 0.5 * p.buffer), z.box.lengths[1])
        return z.move_edge(y_new)

    def run(self, nsteps: int, progress: bool = False, desc: str = "coupled",
            sph_profile_every: int = 0, callback=None, callback_every: int = 1, bar=None) -> None:
        """Advance ``nsteps`` coupling steps; sample SPH profiles every ``sph_profile_every`` (0: never).

        ``bar``: an open bar (:func:`hybrid.core.progress.progress_bar`) to advance instead of a new one (``progress``).
        """
        if not (isinstance(nsteps, (int, np.integer)) and nsteps >= 0):
            raise ValueError(f"steps: must be an integer >= 0, got {nsteps!r}")
        own = bar is None
        if own:
            bar = progress_bar(nsteps, desc, "step", progress, leave=False)
        try:
            for k in range(nsteps):
                self.step()
                if sph_profile_every and self.steps % sph_profile_every == 0:
                    self._sample_sph()
                if callback is not None and self.steps % callback_every == 0:
                    callback(self)
                bar.update(1)
        finally:
            if own:
                bar.close()

    # ------------------------------------------------------------------------
    def profiles(self) -> dict:
        r"""Time-averaged slab profiles of both zones since :meth:`reset_profiles`.

        MD (slabs of ``bin_width`` over ``[0, y_e]``): ``y``, ``rho``, ``ux``, ``kT``, ``sxy`` (shear
        stress :math:`-P_{xy}`), ``Pyy``, ``qy`` (heat flux in the local rest frame,
        :math:`J_y - u_x P_{xy}`).  SPH (one bin per fluid row, sampled every
        ``sph_profile_every`` steps of :meth:`run`): ``rho``, ``ux``, ``kT``, ``sxy``, ``qy``
        (the two-step :math:`-\kappa\langle\nabla kT\rangle`), ``P``, ``ay`` (mean normal
        acceleration), and ``plane_flux``: momentum (x, y) and energy per area and time
        crossing the plane :attr:`y_plane` in the middle of the SPH fluid, upward
        (:meth:`SPHZone.plane_flux`).  Empty bins are NaN.
        """
        p = self.params
        b = self.bins
        ns = max(b.samples, 1)
        acc = b.acc
        vol = p.lx * p.bin_width * ns
        with np.errstate(invalid="ignore", divide="ignore"):
            mass = acc[:, 0]
            ux = acc[:, 1] / mass
            uy = acc[:, 2] / mass
            kin = acc[:, 3:7].reshape(-1, 2, 2)
            vir = acc[:, 7:11].reshape(-1, 2, 2)
            count = mass  # unit masses
            kT = ((kin[:, 0, 0] + kin[:, 1, 1]) - mass * (ux ** 2 + uy ** 2)) / (2.0 * count)
            Pxy = (kin[:, 0, 1] - mass * ux * uy + vir[:, 0, 1]) / vol
            Pyy = (kin[:, 1, 1] - mass * uy * uy + vir[:, 1, 1]) / vol
            Jy = (acc[:, 13] + acc[:, 15]) / vol
            md = {"y": (np.arange(acc.shape[0]) + 0.5) * p.bin_width, "rho": mass / vol, "ux": ux,
                  "kT": kT, "sxy": -Pxy, "Pyy": Pyy, "qy": Jy - ux * Pxy, "samples": b.samples}
            sp = self.sph_profile
            n = sp["n"]
            sph = {"y": p.sph_row_y, "samples": sp["samples"]}
            for key in ("rho", "ux", "kT", "sxy", "qy", "P", "ay"):
                sph[key] = np.where(n > 0, sp[key] / n, np.nan)
            area = p.lx * max(sp["samples"], 1)
            sph["plane_flux"] = np.append(sp["plane_P"] / area, sp["plane_E"] / area)
        return {"md": md, "sph": sph}
