"""TOML description of one SPH test flow, read into frozen dataclasses that check themselves.

A case file has a top-level ``case`` and these tables (reduced units; the walls
are horizontal, x is periodic, gravity points along -y)::

    case = "heat_conduction" | "couette" | "rayleigh_benard"

    [kernel]          name ("monaghan", "lucy", "cusp"), dr (full support radius)
    [channel]         width (periodic length along x, a multiple of spacing), spacing
                      (distance between neighbours in a row at the mean density), lattice
                      ("square", default, or "hexagonal": rows spacing*sqrt(3)/2 apart,
                      alternate rows shifted by spacing/2, the row spacing adjusted so
                      that a whole number of rows fills the height), wall_rows (optional,
                      default ceil(2 dr/row spacing)), walls ("extrapolated", default: the
                      wall velocity and temperature act on the wall surface, Morris, Fox and
                      Zhu; "fixed": the paper's boundary particles at the wall values, which
                      act about half a spacing behind the surface; see sph.boundaries)
    [walls.bottom]    y (wall surface), kT (wall temperature), u (x velocity, default 0)
    [walls.top]       the same for the top wall
    [fluid]           eos ("ideal-gas-2d", "paper" or an EOS table .h5 from `hybrid eos table`),
                      rho (mean density), kT (initial temperature; omit for the linear
                      conduction profile between the walls), g (gravity, default 0),
                      either eta, kappa (and eta_bulk) -- constant coefficients -- or
                      nu, chi (and nu_bulk) -- constant kinematic viscosity and thermal
                      diffusivity kappa/(rho c_v) --, viscosity ("pair", default, or
                      "stress": the paper's two-step form, see sph.viscosity),
                      background_pressure (subtracted in the equation of motion, see
                      sph.SPHParams; a number, "auto": the initial pressure at the top
                      wall less rho g H/2, so that P - P_b stays positive, or "hydrostatic":
                      the initial state's continuum pressure P_h(y), sph.background, with
                      its gradient added back exactly; default 0),
                      shifting ("none", default, or "transport-velocity": the particles move
                      with the transport velocity of Adami, Hu and Adams, see sph.SPHParams),
                      shifting_pressure (its background pressure p_s > 0) and shifting_time
                      (the time it acts for, default [run] dt)
    [perturbation]    optional: amplitude (peak vertical speed of a roll seed), rolls
                      (number of rolls across the width, even), noise (rms random
                      velocity), seed
    [run]             dt, steps, snapshot_every, sample_every (default 10),
                      check_dt (default true: refuse dt above the stable estimate)
    [analysis]        optional: times (start-up profile times, each a snapshot),
                      margin (distance from each wall excluded from the interior,
                      default dr), window (time over which the final profiles are
                      averaged, default 0: the last snapshot only)

Every error is one line naming the file, table and key, e.g.
``couette.toml: [fluid] eta: must be >= 0, got -1``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

CASES = ("heat_conduction", "couette", "rayleigh_benard")
EOS_NAMES = ("ideal-gas-2d", "paper")
LATTICES = ("square", "hexagonal")


def _number(key, value, *, low=None, low_open=False, high=None, integer=False):
    """Check one number; return it as float (or int)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        kind = "an integer" if integer else "a number"
        raise ValueError(f"{key}: must be {kind}, got {value!r}")
    if integer and int(value) != value:
        raise ValueError(f"{key}: must be an integer, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{key}: must be finite, got {value!r}")
    if low is not None and (value <= low if low_open else value < low):
        raise ValueError(f"{key}: must be {'>' if low_open else '>='} {low:g}, got {value:g}")
    if high is not None and value > high:
        raise ValueError(f"{key}: must be <= {high:g}, got {value:g}")
    return int(value) if integer else float(value)


@dataclass(frozen=True)
class KernelConfig:
    name: str
    dr: float

    def __post_init__(self):
        from hybrid.core.kernels import NAMES

        if not isinstance(self.name, str) or self.name.lower() not in NAMES:
            raise ValueError(f"name: must be one of {', '.join(NAMES)}, got {self.name!r}")
        object.__setattr__(self, "name", self.name.lower())
        object.__setattr__(self, "dr", _number("dr", self.dr, low=0, low_open=True))


@dataclass(frozen=True)
class ChannelConfig:
    width: float
    spacing: float
    lattice: str = "square"
    wall_rows: int | None = None
    walls: str = "extrapolated"

    def __post_init__(self):
        from sph.boundaries import WALL_RULES

        object.__setattr__(self, "spacing", _number("spacing", self.spacing, low=0, low_open=True))
        if self.walls not in WALL_RULES:
            raise ValueError(f"walls: must be one of {', '.join(WALL_RULES)}, got {self.walls!r}")
        if self.lattice not in LATTICES:
            raise ValueError(f"lattice: must be one of {', '.join(LATTICES)}, got {self.lattice!r}")
        object.__setattr__(self, "width", _number("width", self.width, low=0, low_open=True))
        if self.wall_rows is not None:
            object.__setattr__(self, "wall_rows", _number("wall_rows", self.wall_rows, low=1, integer=True))
        if abs(self.width / self.spacing - round(self.width / self.spacing)) > 1e-9:
            raise ValueError(f"width: must be a multiple of spacing = {self.spacing:g}, got {self.width:g}")

    @property
    def nx(self) -> int:
        return int(round(self.width / self.spacing))


@dataclass(frozen=True)
class WallConfig:
    y: float
    kT: float
    u: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "y", _number("y", self.y))
        object.__setattr__(self, "kT", _number("kT", self.kT, low=0, low_open=True))
        object.__setattr__(self, "u", _number("u", self.u))


@dataclass(frozen=True)
class FluidConfig:
    eos: str
    rho: float
    kT: float | None = None
    g: float = 0.0
    eta: float | None = None
    eta_bulk: float | None = None
    kappa: float | None = None
    nu: float | None = None
    nu_bulk: float | None = None
    chi: float | None = None
    viscosity: str = "pair"
    background_pressure: float | str = 0.0
    shifting: str | None = None
    shifting_pressure: float | None = None
    shifting_time: float | None = None

    def __post_init__(self):
        from sph.system import SHIFTING
        from sph.viscosity import FORMS

        if not isinstance(self.eos, str) or not (self.eos in EOS_NAMES or self.eos.endswith(".h5")):
            raise ValueError(f"eos: must be one of {', '.join(EOS_NAMES)} or an EOS table file (.h5), "
                             f"got {self.eos!r}")
        object.__setattr__(self, "rho", _number("rho", self.rho, low=0, low_open=True))
        if self.kT is not None:
            object.__setattr__(self, "kT", _number("kT", self.kT, low=0, low_open=True))
        object.__setattr__(self, "g", _number("g", self.g, low=0))
        if self.viscosity not in FORMS:
            raise ValueError(f"viscosity: must be one of {', '.join(FORMS)}, got {self.viscosity!r}")
        if self.background_pressure not in ("auto", "hydrostatic"):
            object.__setattr__(self, "background_pressure", _number(
                "background_pressure (a number, \"auto\" or \"hydrostatic\")", self.background_pressure))
        if self.background_pressure == "hydrostatic" and self.shifting not in (None, "none"):
            raise ValueError("background_pressure: \"hydrostatic\" has no form with shifting; use \"auto\"")
        if self.shifting is not None and self.shifting not in SHIFTING:
            raise ValueError(f"shifting: must be one of {', '.join(SHIFTING)}, got {self.shifting!r}")
        on = self.shifting not in (None, "none")
        if on and self.shifting_pressure is None:
            raise ValueError("shifting_pressure: missing parameter (shifting = \"transport-velocity\" needs it)")
        for key in ("shifting_pressure", "shifting_time"):
            if getattr(self, key) is not None:
                if not on:
                    raise ValueError(f"{key}: only with shifting = \"transport-velocity\"")
                object.__setattr__(self, key, _number(key, getattr(self, key), low=0, low_open=True))
        constant = [k for k in ("eta", "eta_bulk", "kappa") if getattr(self, k) is not None]
        kinematic = [k for k in ("nu", "nu_bulk", "chi") if getattr(self, k) is not None]
        if constant and kinematic:
            raise ValueError(f"{kinematic[0]}: give either eta, kappa (constant coefficients) or nu, chi "
                             f"(constant diffusivities), not both ({constant[0]} is set)")
        need = ("nu", "chi") if kinematic else ("eta", "kappa")
        for key in need:
            if getattr(self, key) is None:
                raise ValueError(f"{key}: missing parameter (the transport law needs {' and '.join(need)})")
        for key in constant + kinematic:
            object.__setattr__(self, key, _number(key, getattr(self, key), low=0))

    @property
    def kinematic(self) -> bool:
        return self.nu is not None

    def transport(self):
        """The :mod:`sph.transport` law these coefficients describe."""
        from sph import KinematicTransport, Transport

        if self.kinematic:
            return KinematicTransport(nu=self.nu, nu_bulk=self.nu_bulk or 0.0, chi=self.chi)
        return Transport(eta=self.eta, eta_bulk=self.eta_bulk or 0.0, kappa=self.kappa)


@dataclass(frozen=True)
class PerturbationConfig:
    amplitude: float = 0.0
    rolls: int = 2
    noise: float = 0.0
    seed: int = 1

    def __post_init__(self):
        object.__setattr__(self, "amplitude", _number("amplitude", self.amplitude, low=0))
        object.__setattr__(self, "rolls", _number("rolls", self.rolls, low=2, integer=True))
        if self.rolls % 2:
            raise ValueError(f"rolls: must be even (a periodic box holds pairs of rolls), got {self.rolls}")
        object.__setattr__(self, "noise", _number("noise", self.noise, low=0))
        object.__setattr__(self, "seed", _number("seed", self.seed, low=0, integer=True))


@dataclass(frozen=True)
class RunConfig:
    dt: float
    steps: int
    snapshot_every: int
    sample_every: int = 10
    check_dt: bool = True

    def __post_init__(self):
        object.__setattr__(self, "dt", _number("dt", self.dt, low=0, low_open=True))
        for key in ("steps", "snapshot_every", "sample_every"):
            object.__setattr__(self, key, _number(key, getattr(self, key), low=1, integer=True))
        if not isinstance(self.check_dt, bool):
            raise ValueError(f"check_dt: must be true or false, got {self.check_dt!r}")


@dataclass(frozen=True)
class AnalysisConfig:
    times: tuple = ()
    margin: float | None = None
    window: float = 0.0

    def __post_init__(self):
        if not isinstance(self.times, (list, tuple)):
            raise ValueError(f"times: must be a list of times, got {self.times!r}")
        times = tuple(_number("times", t, low=0, low_open=True) for t in self.times)
        if list(times) != sorted(set(times)):
            raise ValueError(f"times: must increase, got {list(times)}")
        object.__setattr__(self, "times", times)
        if self.margin is not None:
            object.__setattr__(self, "margin", _number("margin", self.margin, low=0))
        object.__setattr__(self, "window", _number("window", self.window, low=0))


#: TOML table -> dataclass; "walls" holds two WallConfig tables.
SECTIONS = {"kernel": KernelConfig, "channel": ChannelConfig, "fluid": FluidConfig,
            "perturbation": PerturbationConfig, "run": RunConfig, "analysis": AnalysisConfig}
OPTIONAL = ("perturbation", "analysis")


@dataclass(frozen=True)
class FlowConfig:
    """One test flow: the tables of the file as dataclasses, plus where it came from."""

    case: str
    kernel: KernelConfig
    channel: ChannelConfig
    bottom: WallConfig
    top: WallConfig
    fluid: FluidConfig
    run: RunConfig
    perturbation: PerturbationConfig = field(default_factory=PerturbationConfig)
    analysis: AnalysisConfig = field(default_factory=AnalysisConfig)
    source: str = "<config>"

    def __post_init__(self):
        name = Path(self.source).name
        if self.case not in CASES:
            raise ValueError(f"{name}: case: must be one of {', '.join(CASES)}, got {self.case!r}")
        H, dr, s = self.height, self.kernel.dr, self.channel.spacing
        where = f"{name}: [walls.top] y"
        if H <= 0:
            raise ValueError(f"{where}: must be above the bottom wall y = {self.bottom.y:g} "
                             f"(the walls overlap), got {self.top.y:g}")
        if H < 2 * dr:
            raise ValueError(f"{where}: must be >= bottom y + 2 dr = {self.bottom.y + 2 * dr:g} (walls closer "
                             f"than two weight-function ranges overlap in the fluid), got {self.top.y:g}")
        if self.channel.lattice == "square" and abs(H / s - round(H / s)) > 1e-9:
            raise ValueError(f"{where}: the channel height top - bottom must be a multiple of spacing "
                             f"= {s:g}, got {H:g}")
        if self.channel.width < dr:
            raise ValueError(f"{name}: [channel] width: must be >= dr = {dr:g}, got {self.channel.width:g}")
        if self.channel.wall_rows is not None and self.channel.wall_rows * self.row_spacing < dr:
            raise ValueError(f"{name}: [channel] wall_rows: must fill a weight-function range, "
                             f">= {math.ceil(dr / self.row_spacing - 1e-12)}, got {self.channel.wall_rows}")
        if self.case == "rayleigh_benard":
            if self.fluid.g <= 0:
                raise ValueError(f"{name}: [fluid] g: must be > 0 for rayleigh_benard, got {self.fluid.g:g}")
            if self.bottom.kT <= self.top.kT:
                raise ValueError(f"{name}: [walls.bottom] kT: must exceed the top wall's {self.top.kT:g} "
                                 f"for rayleigh_benard (hot bottom wall), got {self.bottom.kT:g}")
        for t in self.analysis.times:  # each becomes the snapshot at step round(t/dt)
            if round(t / self.run.dt) > self.run.steps:
                raise ValueError(f"{name}: [analysis] times: must be <= steps * dt = "
                                 f"{self.run.steps * self.run.dt:g}, got {t:g}")

    @property
    def height(self) -> float:
        """Fluid height ``H = top.y - bottom.y``."""
        return self.top.y - self.bottom.y

    @property
    def ny(self) -> int:
        """Fluid rows."""
        s = self.channel.spacing * (np.sqrt(3.0) / 2 if self.channel.lattice == "hexagonal" else 1.0)
        return max(1, int(round(self.height / s)))

    @property
    def row_spacing(self) -> float:
        """Distance between rows at the mean density, ``H/ny``."""
        return self.height / self.ny

    @property
    def wall_rows(self) -> int:
        """Boundary rows per wall (default ``ceil(2 dr/row spacing)``, as :func:`sph.channel`)."""
        if self.channel.wall_rows is not None:
            return self.channel.wall_rows
        return int(math.ceil(2.0 * self.kernel.dr / self.row_spacing - 1e-12))

    @property
    def margin(self) -> float:
        """Distance from each wall excluded from the interior (default ``dr``)."""
        return self.kernel.dr if self.analysis.margin is None else self.analysis.margin

    def eos(self):
        """The equation of state object named by ``[fluid] eos``."""
        from sph import PAPER, IdealGas2D

        if self.fluid.eos == "ideal-gas-2d":
            return IdealGas2D()
        if self.fluid.eos == "paper":
            return PAPER
        from hybrid.eos.table import load_eos

        path = Path(self.fluid.eos)
        if not path.is_absolute():
            path = Path(self.source).parent / path
        try:
            eos = load_eos(path)
        except (OSError, ValueError, KeyError) as exc:
            raise ValueError(f"{Path(self.source).name}: [fluid] eos: cannot read EOS table {path}: "
                             f"{exc.args[0] if exc.args else exc}") from None
        self._check_table_range(eos)
        return eos

    def _check_table_range(self, eos) -> None:
        """Refuse a state far outside a fitted table's grid (where :class:`sph.eos.QuadraticEOS` would
        warn: more than half the fitted range's width beyond an edge), e.g. a table of another grid."""
        name, rho = Path(self.source).name, self.fluid.rho
        lo, hi = eos.rho_range
        pad = 0.5 * (hi - lo)
        if not lo - pad <= rho <= hi + pad:
            raise ValueError(f"{name}: [fluid] rho: must be in [{lo - pad:.4g}, {hi + pad:.4g}] for the EOS "
                             f"table {Path(self.fluid.eos).name} (fitted over rho in [{lo:.4g}, {hi:.4g}]), "
                             f"got {rho:g}")
        lo, hi = eos.e_range
        pad = 0.5 * (hi - lo)
        for where, kT in (("[walls.bottom] kT", self.bottom.kT), ("[walls.top] kT", self.top.kT),
                          ("[fluid] kT", self.fluid.kT)):
            e = None if kT is None else float(eos.energy(rho, kT))
            if e is not None and not lo - pad <= e <= hi + pad:
                raise ValueError(f"{name}: {where}: must give e(rho, kT) in [{lo - pad:.4g}, {hi + pad:.4g}] "
                                 f"for the EOS table {Path(self.fluid.eos).name} (fitted over e in "
                                 f"[{lo:.4g}, {hi:.4g}]), got kT = {kT:g}: e = {e:.4g} at rho = {rho:g}")

    def todict(self) -> dict:
        out = {"case": self.case}
        for key in ("kernel", "channel", "fluid", "perturbation", "run", "analysis"):
            out[key] = {k: v for k, v in asdict(getattr(self, key)).items() if v is not None}
        out["analysis"]["times"] = list(self.analysis.times)
        out["walls"] = {"bottom": asdict(self.bottom), "top": asdict(self.top)}
        return out


def _build(cls, table: dict, where: str):
    """``cls(**table)`` with unknown and missing keys and value errors reported as ``where key: ...``."""
    if not isinstance(table, dict):
        raise ValueError(f"{where}: must be a table, got {table!r}")
    names = [f.name for f in fields(cls)]
    for key in table:
        if key not in names:
            raise ValueError(f"{where} {key}: unknown key (allowed: {', '.join(names)})")
    required = [f.name for f in fields(cls) if f.default is MISSING and f.default_factory is MISSING]
    for key in required:
        if key not in table:
            raise ValueError(f"{where} {key}: missing parameter")
    try:
        return cls(**table)
    except ValueError as exc:
        raise ValueError(f"{where} {exc.args[0]}") from None


def parse(data: dict, source: str = "<config>") -> FlowConfig:
    """A :class:`FlowConfig` from the dict of a TOML file (``source`` names it in errors)."""
    name = Path(source).name
    allowed = ("case", "walls", *SECTIONS)
    for key in data:
        if key not in allowed:
            raise ValueError(f"{name}: {key}: unknown key (allowed: {', '.join(allowed)})")
    for key in ("case", "walls", *[k for k in SECTIONS if k not in OPTIONAL]):
        if key not in data:
            raise ValueError(f"{name}: [{key}]: missing table" if key != "case"
                             else f"{name}: case: missing parameter (one of {', '.join(CASES)})")
    walls = data["walls"]
    if not isinstance(walls, dict):
        raise ValueError(f"{name}: [walls]: must hold the tables [walls.bottom] and [walls.top]")
    for key in walls:
        if key not in ("bottom", "top"):
            raise ValueError(f"{name}: [walls] {key}: unknown key (allowed: bottom, top)")
    parts = {key: _build(cls, data[key], f"{name}: [{key}]")
             for key, cls in SECTIONS.items() if key in data}
    for key in ("bottom", "top"):
        if key not in walls:
            raise ValueError(f"{name}: [walls.{key}]: missing table")
        parts[key] = _build(WallConfig, walls[key], f"{name}: [walls.{key}]")
    return FlowConfig(case=data["case"], source=str(source), **parts)


def load(path) -> FlowConfig:
    """Read and check a case file."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: no such case file") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path.name}: not valid TOML: {exc}") from None
    return parse(data, str(path))
