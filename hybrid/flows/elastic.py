r"""Elastic-solid checks of the SPH engine: plane standing waves and the clamped plate.

The material is the 2D crystal of ``hybrid solid props`` (reduced units eps = sigma = m = 1;
default: Holian-LJ at kT = 0, :data:`HOLIAN_LJ`).  Its constants enter the SPH solid
(:func:`sph.material.elastic`) as

* shear modulus :math:`\mu = C_{66}`,
* bulk modulus :math:`K_2 = (C_{11} + C_{12})/2` of the pressure
  :math:`P = K_2(\rho/\rho_0 - 1)` (:class:`sph.eos.LinearEOS`), so that
  :math:`c_l^2 = (K_2 + \mu)/\rho = C_{11}/\rho` and :math:`c_t^2 = C_{66}/\rho`,
* where a Young's modulus appears (the plate), the 2D one,
  :math:`E_2 = (C_{11}^2 - C_{12}^2)/C_{11}` (uniaxial stress, :math:`\sigma_{yy} = 0`).

:func:`standing_wave` measures the phase speed of a plane wave of wavelength
:math:`\lambda` on a square lattice of spacing ``s`` (one wavelength along a periodic
strip, a few rows across; the frequency fitted to the mode's amplitude over a few
periods).  :func:`cantilever` measures the first frequency of a plate of length ``L``
and thickness ``H`` clamped at ``x = 0`` (a block of boundary particles at rest behind
the face, ``ceil(dr)`` columns), started with the velocity of its first mode (Gray,
Monaghan and Swift 2001, section 5.3), against thin-plate theory
:math:`\omega = 1.875^2\sqrt{E_2H^2/(12\rho L^4)}` and Timoshenko's
(:mod:`hybrid.flows.plate`), and the decay of the mode's amplitude per period.

What the plate's frequency measures (L/H = 10; the plane-elastic continuum rings 0.65 %
below thin-plate theory, Timoshenko 0.79 %):

* the clamp: a block of held particles is a root about one spacing too soft (the face
  sits inside the block), 6.8 % low at 4 particles across, falling as s/H (3.6 % at 8,
  2.4 % at 12); the extrapolated clamp (:class:`sph.clamp.Clamp`, the default) puts the
  face on its plane: 3.0 %, 1.9 %, 1.5 % low;
* the free surfaces and the plain gradient: a rigid rotation gives the surface rows a
  spurious shear strain (their moment matrix is not the identity), which stiffens a long
  plate (at 4 across with the extrapolated clamp, +1 % at L/H = 20, +4 % at 30 against the
  continuum); corrected gradients (``corrected=True``) remove it but evaluate the surface
  strain at the centre of a one-sided neighbourhood: 20 % low at 4 across, converging as
  (s/H)^2;
* the amplitude: at 8 particles across a tip speed of 1e-3 c_l (tip deflection 1 % of L)
  already disorders the particles near the root on the tension side (nearest distance
  0.93 spacings, against strains of 0.4 %): the frequency drops 8 % and the mode loses 3 %
  per period, so the check runs at 1e-4 c_l, where it is the linear frequency to 1e-4.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import brentq, curve_fit

from hybrid.core.box import Box
from hybrid.core.rk4 import rk4_step
from hybrid.flows.config import _number
from hybrid.flows.plate import BETA1, euler_bernoulli, timoshenko

#: Holian-LJ triangular crystal at kT = 0 (``hybrid solid props --potential holian-lj --kT 0``).
HOLIAN_LJ = {"rho": 0.9164864, "C11": 74.2354, "C12": 24.7451, "C66": 24.7451}


def moduli(C11: float, C12: float, C66: float) -> dict:
    """The 2D moduli of the module docstring: mu, K_2, E_2."""
    return {"mu": C66, "K2": 0.5 * (C11 + C12), "E2": (C11 ** 2 - C12 ** 2) / C11}


#: Options of :func:`standing_wave` and :func:`cantilever` that go to :class:`sph.SPHParams`, not the law.
FORMULATION_OPTIONS = ("formulation", "hourglass")


def material(mat: dict, **options):
    """``(eos, law)`` of the SPH solid for constants ``mat`` (keys rho, C11, C12, C66)."""
    from sph import LinearEOS, elastic

    md = moduli(mat["C11"], mat["C12"], mat["C66"])
    return LinearEOS(md["K2"], mat["rho"]), elastic(md["mu"], **options)


def _solid(mat: dict, options: dict):
    """``(eos, law, formulation)``: :func:`material` of ``options`` less :data:`FORMULATION_OPTIONS`,
    which come back as the keywords of :class:`sph.SPHParams`."""
    formulation = {k: options.pop(k) for k in FORMULATION_OPTIONS if k in options}
    return (*material(mat, **options), formulation)


class SolidUnstable(RuntimeError):
    """The state went non-finite (a blow-up); the message names the step and what to change."""


def _advance(sys, y, t, dt, step):
    """One RK4 step of ``sys`` from ``y``; :class:`SolidUnstable` if the result is not finite."""
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        y = rk4_step(sys.rhs, t, y, dt)
    if not np.all(np.isfinite(y)):
        raise SolidUnstable(f"step {step}: the state is no longer finite (dt = {dt:.4g}); reduce dt "
                            f"or switch on the artificial stress or viscosity")
    return y


def _fit_frequency(t, a, omega0):
    """Angular frequency and decay rate of ``a(t) = A cos(omega t + phi) exp(-gamma t)``."""
    f = lambda s, A, w, ph, g: A * np.cos(w * s + ph) * np.exp(-g * s)  # s = omega0 t, a / max|a|
    a = a / np.abs(a).max()
    p = curve_fit(f, omega0 * t, a, p0=[a[0], 1.0, 0.0, 0.0])[0]
    return abs(p[1]) * omega0, p[3] * omega0


def standing_wave(n_lambda: int, transverse: bool, mat: dict = HOLIAN_LJ, kernel=None, rows: int = 4,
                  periods: int = 3, per_period: int = 40, amplitude: float = 1e-4, eos=None, e: float = 0.0,
                  **options) -> dict:
    """Phase speed ``c`` of a standing wave ``v = a c sin(kx)`` (along y if ``transverse``),
    wavelength ``n_lambda`` spacings, and the expected ``sqrt(C11/rho)`` or ``sqrt(C66/rho)``.
    ``eos`` (default the linear one of :func:`material`) and the initial specific energy ``e``
    replace the pressure law, e.g. a :class:`sph.eos.MieGruneisen` fit."""
    from sph import SPHParams, SPHState, WeightFunction, lattice_mass, make_system, square_lattice, unpack

    W = kernel or WeightFunction("monaghan", 2.5, 2)
    linear, law, formulation = _solid(mat, options)
    eos = linear if eos is None else eos
    rho = mat["rho"]
    x = square_lattice(n_lambda, rows, 1.0)
    k = 2 * np.pi / n_lambda
    comp = 1 if transverse else 0
    c_exp = float(np.sqrt((mat["C66"] if transverse else mat["C11"]) / rho))
    v = np.zeros_like(x)
    v[:, comp] = amplitude * c_exp * np.sin(k * x[:, 0])
    st = SPHState(x, v, e, lattice_mass(W, 1.0, rho), Box([n_lambda, rows]),
                  h=law.initial_history(len(x), 2, rho))
    sys = make_system(st, SPHParams(W, eos, law=law, **formulation))
    y = st.pack()
    period = 2 * np.pi / (k * c_exp)
    per_period = max(per_period, int(np.ceil(period / sys.stable_step(y).dt)))
    dt = period / per_period
    proj = np.sin(k * x[:, 0])
    amps = [proj @ v[:, comp]]
    for s in range(periods * per_period):
        y = _advance(sys, y, s * dt, dt, s + 1)
        amps.append(proj @ unpack(y, len(x), 2, sys.n_history)[1][:, comp])
    omega, decay = _fit_frequency(dt * np.arange(len(amps)), np.array(amps), k * c_exp)
    return {"c": omega / k, "c_expected": c_exp, "wavelength_over_spacing": n_lambda,
            "decay_per_period": 1.0 - np.exp(-decay * period)}


def uniaxial_stretch(strain: float, mat: dict = HOLIAN_LJ):
    """Stretches (lambda_x, lambda_y), density and S_xx of hypoelastic uniaxial stress: S_xx = -S_yy =
    mu ln(lambda_x/lambda_y) (the Jaumann law integrated along the stretch), rho = rho0/(lambda_x lambda_y),
    lambda_y from sigma_yy = -P + S_yy = 0 (:func:`material`'s linear EOS); then sigma_xx = 2 S_xx."""
    md = moduli(mat["C11"], mat["C12"], mat["C66"])
    lx = 1.0 + strain
    ly = brentq(lambda ly: -md["K2"] * (1 / (lx * ly) - 1) - md["mu"] * np.log(lx / ly), 0.8, 1.0)
    return lx, ly, mat["rho"] / (lx * ly), md["mu"] * np.log(lx / ly)


def tension(options: dict, mat: dict = HOLIAN_LJ, kernel=None, nx: int = 16, ny: int = 8, strain: float = 0.05,
            jitter: float = 0.02, transits: float = 20, seed: int = 5):
    """A strip periodic along x, free lateral surfaces, stretched to ``strain`` in uniaxial stress
    (:func:`uniaxial_stretch`), positions jittered by up to ``jitter`` spacings, held for ``transits``
    lateral transit times: the smallest pair distance (in spacings) over the run, and sigma_xx, sigma_yy
    (time averages over the second half) per particle in units of sigma_xx, with the rows' heights.
    ``options`` as :func:`standing_wave`'s (the law's, ``formulation``, ``hourglass``)."""
    from sph import SPHParams, SPHState, WeightFunction, lattice_mass, make_system, square_lattice, unpack

    W = kernel or WeightFunction("monaghan", 2.5, 2)
    eos, law, formulation = _solid(mat, dict(options))
    lx, ly, rho, sxx = uniaxial_stretch(strain, mat)
    rng = np.random.default_rng(seed)
    x = (square_lattice(nx, ny, 1.0) + rng.uniform(-jitter, jitter, (nx * ny, 2))) * [lx, ly] + [0.0, 5.0]
    n = nx * ny
    h = law.initial_history(n, 2, rho)
    h[:, 0], h[:, 3] = sxx, -sxx
    st = SPHState(x, 0.0, 0.0, lattice_mass(W, 1.0, mat["rho"]), Box([nx * lx, ny + 10.0], periodic=[True, False]),
                  h=h)
    sys = make_system(st, SPHParams(W, eos, law=law, **formulation))
    y = st.pack()
    t_end = transits * ny * ly / np.sqrt(mat["C11"] / mat["rho"])
    nsteps = int(np.ceil(t_end / (0.5 * sys.stable_step(y).dt)))
    dt, period = t_end / nsteps, nx * lx
    dmin, stress = np.inf, np.zeros((n, 2))
    for s in range(nsteps):
        y = rk4_step(sys.rhs, s * dt, y, dt)
        xs = unpack(y, n, 2, sys.n_history)[0]
        d = xs[:, None, :] - xs[None, :, :]
        d[..., 0] -= np.round(d[..., 0] / period) * period
        dmin = min(dmin, np.sqrt((d ** 2).sum(-1) + 1e9 * np.eye(n)).min())
        if s >= nsteps // 2:
            sig = sys.fields(y).stress
            stress += np.column_stack([sig[:, 0, 0], sig[:, 1, 1]])
    return dmin / min(lx, ly), stress / (nsteps - nsteps // 2) / (2 * sxx), x[:, 1]


#: Clamp rules of :func:`cantilever`.
CLAMPS = ("extrapolated", "held")


def mode_shape(x, L):
    """First clamped-free mode of a thin plate, 0 at the clamp, 2 at the free end."""
    b = BETA1 / L
    bl = BETA1
    return ((np.cos(bl) + np.cosh(bl)) * (np.cosh(b * x) - np.cos(b * x))
            + (np.sin(bl) - np.sinh(bl)) * (np.sinh(b * x) - np.sin(b * x))) / (np.cos(bl) + np.cosh(bl))


def cantilever(length: int, thickness: int, mat: dict = HOLIAN_LJ, kernel=None, periods: float = 2.0,
               tip_speed: float = 1e-4, dt_factor: float = 1.0, clamp_columns: int | None = None,
               clamp: str = "extrapolated", progress=None, **options) -> dict:
    """First frequency of a clamped plate ``length`` x ``thickness`` spacings (module docstring):
    ``frequency`` (angular), ``frequency_expected`` (thin-plate theory), ``frequency_timoshenko``,
    ``decay_per_period`` of the mode's amplitude; ``tip_speed`` in units of c_l.  ``clamp`` 'extrapolated' (:class:`sph.clamp.Clamp` on the face x = 0) or 'held' (the block of
    boundary particles at rest, their stress evolving)."""
    from sph import Clamp, SPHParams, SPHState, WeightFunction, lattice_mass, make_system, square_lattice, unpack

    if clamp not in CLAMPS:
        raise ValueError(f"clamp: must be one of {', '.join(CLAMPS)}, got {clamp!r}")

    W = kernel or WeightFunction("monaghan", 2.5, 2)
    eos, law, formulation = _solid(mat, options)
    rho = mat["rho"]
    clamp_cols = int(np.ceil(W.dr)) if clamp_columns is None else int(clamp_columns)
    margin = 2.0 * length
    xy = square_lattice(length + clamp_cols, thickness, 1.0) + [1.0, margin]
    xy[:, 0] -= clamp_cols + 1.0  # plate 0 < x < L, clamp -clamp_cols < x < 0
    held = xy[:, 0] < 0
    c_exp_l = np.sqrt(mat["C11"] / rho)
    v = np.zeros_like(xy)
    v[~held, 1] = 0.5 * tip_speed * c_exp_l * mode_shape(xy[~held, 0], length)
    n = len(xy)
    box = Box([length + clamp_cols + 2 * margin, thickness + 2 * margin], periodic=[False, False])
    xy[:, 0] += margin
    st = SPHState(xy, v, 0.0, lattice_mass(W, 1.0, rho), box, boundary=held,
                  kT_wall=np.where(held, 1.0, np.nan), h=law.initial_history(n, 2, rho))
    face = Clamp((margin, 0.0), (1.0, 0.0)) if clamp == "extrapolated" else None
    sys = make_system(st, SPHParams(W, eos, law=law, clamp=face, **formulation))
    omega_exp = euler_bernoulli(length, thickness, mat["C11"], mat["C12"], rho)
    y = st.pack()
    dt = dt_factor * sys.stable_step(y).dt
    period = 2 * np.pi / omega_exp
    nsteps = int(np.ceil(periods * period / dt))
    shape = np.where(held, 0.0, mode_shape(xy[:, 0] - margin, length))
    amps = [shape @ v[:, 1]]
    for s in range(nsteps):
        y = _advance(sys, y, s * dt, dt, s + 1)
        amps.append(shape @ unpack(y, n, 2, sys.n_history)[1][:, 1])
        if progress is not None:
            progress(s + 1, nsteps)
    omega, decay = _fit_frequency(dt * np.arange(len(amps)), np.array(amps), omega_exp)
    return {"frequency": omega, "frequency_expected": float(omega_exp),
            "frequency_timoshenko": timoshenko(length, thickness, mat["C11"], mat["C12"], mat["C66"], rho),
            "length": length,
            "thickness": thickness, "decay_per_period": 1.0 - np.exp(-decay * 2 * np.pi / omega),
            "steps": nsteps, "dt": dt}


# TOML cases (``hybrid run examples/elastic_wave.toml``, ``examples/cantilever.toml``) -------------
#: Case names of the elastic solid; the other cases are the flows of :mod:`hybrid.flows.config`.
CASES = ("elastic_wave", "cantilever")


@dataclass(frozen=True)
class MaterialConfig:
    """[material]: the 2D constants and density (default Holian-LJ at kT = 0)."""

    rho: float = HOLIAN_LJ["rho"]
    C11: float = HOLIAN_LJ["C11"]
    C12: float = HOLIAN_LJ["C12"]
    C66: float = HOLIAN_LJ["C66"]

    def __post_init__(self):
        for key in ("rho", "C11", "C66"):
            object.__setattr__(self, key, _number(key, getattr(self, key), low=0, low_open=True))
        object.__setattr__(self, "C12", _number("C12", self.C12, high=self.C11))


@dataclass(frozen=True)
class LawConfig:
    """[law]: the remedies of :func:`sph.material.elastic` (all off by default) and the formulation
    (:class:`sph.SPHParams` ``formulation``, ``hourglass``: 'total-lagrangian' with hourglass control)."""

    artificial_stress: float = 0.0
    exponent: float = 4.0
    alpha: float = 0.0
    beta: float = 0.0
    formulation: str = "updated-lagrangian"
    hourglass: float = 0.0

    def __post_init__(self):
        from sph.system import FORMULATIONS

        for key in ("artificial_stress", "alpha", "beta", "hourglass"):
            object.__setattr__(self, key, _number(key, getattr(self, key), low=0))
        object.__setattr__(self, "exponent", _number("exponent", self.exponent, low=0, low_open=True))
        if self.formulation not in FORMULATIONS:
            raise ValueError(f"formulation: must be one of {', '.join(FORMULATIONS)}, got {self.formulation!r}")
        if self.formulation == "updated-lagrangian" and self.hourglass > 0:
            raise ValueError("hourglass: only with formulation = 'total-lagrangian' (allowed: 0 here)")
        if self.formulation == "total-lagrangian" and (self.artificial_stress > 0 or self.alpha > 0 or self.beta > 0):
            raise ValueError("formulation: 'total-lagrangian' has no artificial stress or viscosity "
                             "(allowed: artificial_stress = alpha = beta = 0)")

    def options(self) -> dict:
        if self.formulation == "total-lagrangian":
            return {"formulation": self.formulation, "hourglass": self.hourglass}
        opts = {"alpha": self.alpha, "beta": self.beta}
        if self.artificial_stress > 0:
            opts.update(artificial_stress=self.artificial_stress, exponent=self.exponent, spacing=1.0)
        return opts


@dataclass(frozen=True)
class WaveConfig:
    """[wave]: wavelength (in spacings), rows across the periodic strip, periods fitted, amplitude (of c)."""

    wavelength: int
    rows: int = 4
    periods: int = 3
    amplitude: float = 1e-4

    def __post_init__(self):
        object.__setattr__(self, "wavelength", _number("wavelength", self.wavelength, low=4, integer=True))
        object.__setattr__(self, "rows", _number("rows", self.rows, low=1, integer=True))
        object.__setattr__(self, "periods", _number("periods", self.periods, low=1, integer=True))
        object.__setattr__(self, "amplitude", _number("amplitude", self.amplitude, low=0, low_open=True,
                                                      high=0.01))


@dataclass(frozen=True)
class PlateConfig:
    """[plate]: length and thickness (in spacings, length >= 10 thickness), periods run, tip speed (of
    c_l; above about 1e-3 the particles near the root disorder, module docstring), clamp rule."""

    length: int
    thickness: int
    periods: float = 2.0
    tip_speed: float = 1e-4
    clamp: str = "extrapolated"

    def __post_init__(self):
        if self.clamp not in CLAMPS:
            raise ValueError(f"clamp: must be one of {', '.join(CLAMPS)}, got {self.clamp!r}")
        object.__setattr__(self, "thickness", _number("thickness", self.thickness, low=2, integer=True))
        object.__setattr__(self, "length", _number("length", self.length, low=10 * self.thickness, integer=True))
        object.__setattr__(self, "periods", _number("periods", self.periods, low=1))
        object.__setattr__(self, "tip_speed", _number("tip_speed", self.tip_speed, low=0, low_open=True,
                                                      high=0.1))


TABLES = {"elastic_wave": ("wave", WaveConfig), "cantilever": ("plate", PlateConfig)}


@dataclass(frozen=True)
class SolidCase:
    """One elastic-solid case file: its tables as checked dataclasses."""

    case: str
    kernel: object
    material: MaterialConfig
    law: LawConfig
    geometry: object
    source: str = "<config>"


def is_case(path) -> bool:
    """Whether the TOML file at ``path`` names an elastic-solid case (False if unreadable: the flow
    reader reports that)."""
    try:
        return tomllib.loads(Path(path).read_text()).get("case") in CASES
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError):
        return False


def load_case(path) -> SolidCase:
    """Read and check an elastic-solid case file: tables [kernel], [material], [law] (optional) and
    [wave] (elastic_wave) or [plate] (cantilever); unknown keys refused, one line naming them."""
    from hybrid.flows.config import KernelConfig, _build

    path = Path(path)
    name = path.name
    data = tomllib.loads(path.read_text())
    case = data.get("case")
    if case not in CASES:
        raise ValueError(f"{name}: case: must be one of {', '.join(CASES)}, got {case!r}")
    table, cls = TABLES[case]
    allowed = ("case", "kernel", "material", "law", table)
    for key in data:
        if key not in allowed:
            raise ValueError(f"{name}: {key}: unknown key (allowed: {', '.join(allowed)})")
    if table not in data:
        raise ValueError(f"{name}: [{table}]: missing table")
    kernel = _build(KernelConfig, data.get("kernel", {"name": "monaghan", "dr": 2.5}), f"{name}: [kernel]")
    return SolidCase(case, kernel, _build(MaterialConfig, data.get("material", {}), f"{name}: [material]"),
                     _build(LawConfig, data.get("law", {}), f"{name}: [law]"),
                     _build(cls, data[table], f"{name}: [{table}]"), str(path))


def run_case(cfg: SolidCase) -> dict:
    """The figures of a case: wave speeds (keys c_l, c_t, c_l_expected, c_t_expected,
    wavelength_over_spacing, decay_l, decay_t) or the plate's (frequency, frequency_expected,
    frequency_timoshenko, clamp, decay_per_period, length, thickness)."""
    from sph import WeightFunction

    W = WeightFunction(cfg.kernel.name, cfg.kernel.dr, 2)
    mat = {"rho": cfg.material.rho, "C11": cfg.material.C11, "C12": cfg.material.C12, "C66": cfg.material.C66}
    g = cfg.geometry
    if cfg.case == "elastic_wave":
        out = {"wavelength_over_spacing": g.wavelength}
        for mode, transverse in (("l", False), ("t", True)):
            w = standing_wave(g.wavelength, transverse, mat, W, rows=g.rows, periods=g.periods,
                              amplitude=g.amplitude, **cfg.law.options())
            out[f"c_{mode}"], out[f"c_{mode}_expected"] = float(w["c"]), w["c_expected"]
            out[f"decay_{mode}"] = float(w["decay_per_period"])
        return out
    r = cantilever(g.length, g.thickness, mat, W, periods=g.periods, tip_speed=g.tip_speed, clamp=g.clamp,
                   **cfg.law.options())
    return {"frequency": float(r["frequency"]), "frequency_expected": r["frequency_expected"],
            "frequency_timoshenko": r["frequency_timoshenko"], "clamp": g.clamp,
            "decay_per_period": float(r["decay_per_period"]), "length": g.length, "thickness": g.thickness}


def report_lines(fig: dict) -> list[str]:
    """Human-readable figures of :func:`run_case`."""
    if "c_l" in fig:
        return [f"elastic wave, lambda = {fig['wavelength_over_spacing']} spacings: c_l = {fig['c_l']:.5g} "
                f"(expected sqrt(C11/rho) = {fig['c_l_expected']:.5g}, {fig['c_l'] / fig['c_l_expected'] - 1:+.3%}), "
                f"c_t = {fig['c_t']:.5g} (expected sqrt(C66/rho) = {fig['c_t_expected']:.5g}, "
                f"{fig['c_t'] / fig['c_t_expected'] - 1:+.3%})",
                f"  amplitude lost per period: longitudinal {fig['decay_l']:.3%}, transverse {fig['decay_t']:.3%}"]
    return [f"cantilever plate {fig['length']} x {fig['thickness']} spacings, {fig['clamp']} clamp: first frequency "
            f"{fig['frequency']:.5g} (thin-plate theory {fig['frequency_expected']:.5g}, "
            f"{fig['frequency'] / fig['frequency_expected'] - 1:+.2%}; Timoshenko {fig['frequency_timoshenko']:.5g}, "
            f"{fig['frequency'] / fig['frequency_timoshenko'] - 1:+.2%}); amplitude lost per period "
            f"{fig['decay_per_period']:.3%}"]
