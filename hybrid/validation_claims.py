r"""The README's quantitative claims and the runs that measure them (``hybrid validate physics``).

Each experiment below is one run, cached per mode, that several claims read; each
:func:`~hybrid.validation.claim` call is one README figure.  Settings per mode:

* ``full``: the runs of the README (examples-sized: the default ``hybrid eos point``, the
  Green-Kubo run of ``examples/transport_coefficients.py``, the default EOS grid, the
  case files of ``examples/``, the demos' defaults, ``examples/lyapunov_*.py``).  With
  an unchanged engine and the same seeds most of them reproduce the README digit for digit;
  the tolerances are statistical anyway (combined standard errors), so that a change of
  random stream is not a failure while a change of physics is.
* ``quick`` (CI, a few minutes on 2 cores): the same systems, shorter.  The reference is
  still the README figure; the measured standard error of the shorter run widens the
  band by exactly its noise.  Known shifts of a quick run are stated where they exist:
  chi^2/dof of the EOS fit (its misfit part scales with the inverse variance of the
  points, so a run 5x shorter expects 1 + (chi^2/dof - 1)/5).  Claims without an honest
  short version are ``full mode only`` (flows that need their full length to reach the
  state the figure describes) or point to the test that asserts them.

Lattice claims (shear moduli, cusp gradient error) are deterministic lattice sums,
checked against the printed precision of the README figure in both modes.
"""

from __future__ import annotations

import functools
import math
import os
import tempfile
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hybrid.validation import Agree, Flag, Value, Within, claim

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def _half_digit(text: str) -> float:
    """Half a unit of the last printed digit of ``text`` (e.g. '1.352' -> 0.0005)."""
    return 0.5 * 10.0 ** -(len(text.split(".")[1]) if "." in text else 0)


def agree(text: str, err: float = 0.0, **kw) -> Agree:
    """The README figure ``text`` with its stated standard error and printed precision."""
    return Agree(float(text), err, _half_digit(text), **kw)


def with_err(source, key: str, *options):
    """The measurement ``source(mode, *options)[key]`` with its standard error ``[key + "_err"]``."""
    return lambda m: Value(source(m, *options)[key], source(m, *options)[key + "_err"])


# --------------------------------------------------------------------------- EOS point
@functools.lru_cache(maxsize=None)
def eos_point(mode: str):
    """``hybrid eos point --rho 1 --kT 1`` with its defaults (4 s: the same in both modes)."""
    from hybrid.eos.point import PointParams, run_state_point

    return run_state_point(PointParams())


claim("eos_point_PV_N", "PV/N = 5.0208 +- 0.0058",
      lambda m: Value(eos_point(m).P / eos_point(m).rho, eos_point(m).P_err / eos_point(m).rho),
      agree("5.0208", 0.0058), agree("5.0208", 0.0058), group="md")
claim("eos_point_E_N", "E/N = 1.4412 +- 0.0009", lambda m: Value(eos_point(m).E, eos_point(m).E_err),
      agree("1.4412", 0.0009), agree("1.4412", 0.0009), group="md")
claim("lammps_lepton", "lepton = native to ~1e-15 (tested to 1e-10)",
      tested="tests/test_lammps.py::test_lepton_forces_energy_virial_equal_native", group="lammps")
claim("lammps_table_bound", "table: force err <= 5.8e-5, energy <= 3.8e-5",
      tested="tests/test_lammps.py::test_table_is_the_documented_interpolation_within_its_bound",
      group="lammps")


# --------------------------------------------------------------------------- EOS fit
@dataclass(frozen=True)
class EOSFit:
    fits: dict
    agree: int
    chi2: dict


@functools.lru_cache(maxsize=None)
def eos_fit(mode: str) -> EOSFit:
    """The default ``hybrid eos table`` grid (5 x 3, N = 400, 1e5 steps; quick: 2e4 steps) and its fit."""
    from hybrid.eos.fit import fit_eos, paper_coefficients, paper_precision
    from hybrid.eos.grid import GridSpec, parse_grid, run_grid

    spec = GridSpec(rho=parse_grid("0.90:1.10:5", "rho"), kT=parse_grid("0.90:1.10:3", "kT"),
                    steps=100_000 if mode == "full" else 20_000)
    with tempfile.TemporaryDirectory() as tmp:
        table = run_grid(spec, Path(tmp) / "eos.h5", progress=False, command_line="hybrid validate physics").table
    p = table.points
    fits = fit_eos(p["rho"], p["kT"], p["P"], p["P_err"], p["E"], p["E_err"], p["P_E_corr"])
    n = sum(int(np.sum(np.abs(f.coef - paper_coefficients(form)) <= 3 * f.err + paper_precision(form)))
            for form, f in fits.items())
    return EOSFit(fits, n, {form: f.chi2 / f.dof for form, f in fits.items()})


def _coef(mode: str, form: str, k: int) -> Value:
    f = eos_fit(mode).fits[form]
    return Value(float(f.coef[k]), float(f.err[k]))


def _chi2(mode: str, which) -> Value:
    fit = eos_fit(mode)
    form = which(fit.chi2, key=fit.chi2.get)
    dof = fit.fits[form].dof
    r = fit.chi2[form]
    return Value(r, math.sqrt(2.0 / dof), form)  # sampling error of chi^2/dof with dof degrees of freedom


claim("eos_fit_agreement", "13 of 15 coefficients agree with the paper (3 sigma + precision)",
      lambda m: Value(eos_fit(m).agree), Within(13, 13), Within(13, 15), group="eos")
claim("eos_fit_e0", "e0 = 1.4409(4) (paper 1.443)", lambda m: _coef(m, "e", 0),
      agree("1.4409", 0.0004), agree("1.4409", 0.0004), group="eos")
claim("eos_fit_e1", "e1 = 1.384(3) (paper 1.5)", lambda m: _coef(m, "e", 1),
      agree("1.384", 0.003), agree("1.384", 0.003), group="eos")
claim("eos_fit_chi2_min", "chi^2/dof 0.75-2.4: smallest 0.75", lambda m: _chi2(m, min),
      agree("0.75"), Agree(0.75, 0.0, 0.005, shift=(1 - 0.75) / 5), group="eos")
claim("eos_fit_chi2_max", "chi^2/dof 0.75-2.4: largest 2.4", lambda m: _chi2(m, max),
      agree("2.4"), Agree(2.4, 0.0, 0.05, shift=(1 - 2.4) / 5), group="eos")



@functools.lru_cache(maxsize=None)
def paper_range(mode: str) -> dict:
    """``hybrid eos table --rho 0.85:1.15:7 --kT 0.6:1.6:6`` (N = 400, 1e5 steps): the paper's forms
    against the MD, largest |P_fit/P - 1| and |kT(rho, E/N) - kT| inside kT 0.8-1.4 (the range
    ``sph.eos.PAPER`` declares) and over the whole grid."""
    import warnings

    from hybrid.eos.grid import GridSpec, parse_grid, run_grid
    from sph.eos import PAPER

    spec = GridSpec(rho=parse_grid("0.85:1.15:7", "rho"), kT=parse_grid("0.6:1.6:6", "kT"))
    with tempfile.TemporaryDirectory() as tmp:
        p = run_grid(spec, Path(tmp) / "eos.h5", progress=False, command_line="hybrid validate physics").table.points
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        dP = np.abs(PAPER.pressure(p["rho"], p["E"]) / p["P"] - 1)
        dT = np.abs(PAPER.temperature(p["rho"], p["E"]) - p["kT"])
    core = (p["kT"] > 0.79) & (p["kT"] < 1.41)
    return {"P_core": float(dP[core].max()), "kT_core": float(dT[core].max()),
            "P_all": float(dP.max()), "kT_all": float(dT.max())}


for _key, _text, _bound in (("P_core", "paper EOS vs MD over rho 0.85-1.15, kT 0.8-1.4: P within 1.6%", 0.0165),
                            ("kT_core", "... and kT(rho, E/N) within 0.013", 0.0135),
                            ("P_all", "over kT 0.6-1.6: P within 4.4%", 0.0445),
                            ("kT_all", "... and kT within 0.02", 0.025)):
    claim(f"eos_paper_range_{_key}", _text, functools.partial(lambda m, k: Value(paper_range(m)[k]), k=_key),
          Within(0.0, _bound), group="eos")


# --------------------------------------------------------------------------- Green-Kubo
@dataclass(frozen=True)
class GK:
    eta: Value
    eta_bulk: Value
    kappa: Value
    eta_tail: Value | None
    kappa_tail: Value | None
    kappa_tc2: Value | None = None
    kappa_tc10: Value | None = None


@functools.lru_cache(maxsize=None)
def green_kubo(mode: str, n: int = 400) -> GK:
    """Green-Kubo at rho = kT = 1 as ``examples/transport_coefficients.py`` (N = 400: 2e6 steps,
    T = 4000; N = 1600: 4e5 steps); quick: N = 400, 2e5 steps, cutoffs up to 2, no tails."""
    from md import Posch, Simulation, VelocityVerlet, lattice_state
    from md.transport import nve_from_isokinetic, sample_currents

    dt, every, equil = 0.002, 25, 20_000
    steps = (2_000_000 if n == 400 else 400_000) if mode == "full" else 200_000
    t_max = 10.0 if mode == "full" else 2.0
    nb = int(min(20, steps * dt // (10 * t_max)))
    st, _ = nve_from_isokinetic(lattice_state(n, 1.0, 1.0, seed=1), Posch(), dt, equil)
    cs = sample_currents(Simulation(st, Posch(), VelocityVerlet(dt)), steps // every, every)
    eta, kap, bulk = cs.viscosity(t_max, nb), cs.conductivity(t_max, nb), cs.bulk_viscosity(t_max, nb)
    full = mode == "full"
    return GK(Value(*eta.at(1.0)), Value(*bulk.at(1.0)), Value(*kap.at(2.0)),
              Value(*eta.log_slope(1.0, 8.0)) if full else None,
              Value(*kap.log_slope(2.0, 8.0)) if full else None,
              Value(*kap.at(2.0)), Value(*kap.at(10.0)) if full else None)


claim("gk_eta", "eta = 1.352 +- 0.038 (t_c = 1)", lambda m: green_kubo(m).eta,
      agree("1.352", 0.038), agree("1.352", 0.038), group="transport")
claim("gk_eta_bulk", "eta_bulk = 0.460 +- 0.016 (t_c = 1)", lambda m: green_kubo(m).eta_bulk,
      agree("0.460", 0.016), agree("0.460", 0.016), group="transport")
claim("gk_kappa", "kappa = 6.80 +- 0.23 (t_c = 2)", lambda m: green_kubo(m).kappa,
      agree("6.80", 0.23), agree("6.80", 0.23), group="transport")
claim("gk_eta_tail", "d eta/d ln t_c = 0.002 +- 0.041 (t_c 1-8)", lambda m: green_kubo(m).eta_tail,
      agree("0.002", 0.041), group="transport")
claim("gk_kappa_plateau_N400", "kappa plateaus at N = 400 (d kappa/d ln t_c = 0, t_c 2-8)",
      lambda m: green_kubo(m).kappa_tail, Agree(0.0), group="transport")
claim("gk_kappa_N1600_tc2", "N = 1600: kappa = 7.1 +- 0.6 at t_c = 2", lambda m: green_kubo(m, 1600).kappa_tc2,
      agree("7.1", 0.56), group="transport")
claim("gk_kappa_N1600_tc10", "N = 1600: kappa = 8.4 +- 1.0 at t_c = 10", lambda m: green_kubo(m, 1600).kappa_tc10,
      agree("8.4", 0.98), group="transport")
claim("gk_kappa_N1600_tail", "N = 1600: A = d kappa/d ln t_c = 0.7 +- 0.5 (tail not resolved)",
      lambda m: green_kubo(m, 1600).kappa_tail, agree("0.7", 0.51), group="transport")


# --------------------------------------------------------------------------- SPH lattices
def _lattice(nx: int, ny: int, kind: str) -> tuple[np.ndarray, tuple[float, float]]:
    """Square lattice of unit spacing, or the triangular ('hexagonal') one with rows sqrt(3)/2 apart."""
    from sph import square_lattice

    if kind == "square":
        return square_lattice(nx, ny, 1.0), (float(nx), float(ny))
    b = math.sqrt(3.0) / 2.0
    j, i = np.repeat(np.arange(ny), nx), np.tile(np.arange(nx), ny)
    return np.column_stack([i + 0.5 + 0.5 * (j % 2), (j + 0.5) * b]), (float(nx), ny * b)


def _shear_wave(name: str, dr: float, kind: str, ny: int, amplitude: float = 1e-6) -> float:
    r"""G/P from the SPH accelerations of a long shear wave :math:`u_x = A \sin ky` on a periodic
    lattice of the 2D ideal gas at rest: :math:`\rho\,a_x = -G k^2 u_x`."""
    from hybrid.core.box import Box
    from hybrid.core.kernels import WeightFunction
    from sph import IdealGas2D, SPHParams, SPHState, SPHSystem

    W = WeightFunction(name, dr, 2)
    x, L = _lattice(12, ny, kind)

    def fields(pos, m):
        st = SPHState(pos, 0.0, 1.0, m, Box(list(L)))
        return SPHSystem(st, SPHParams(W, IdealGas2D())).fields(st.pack())

    m = 1.0 / fields(x.copy(), 1.0).rho[0]
    f0 = fields(x.copy(), m)
    k = 2 * np.pi / L[1]
    s = np.sin(k * x[:, 1])
    moved = x.copy()
    moved[:, 0] += amplitude * s
    ax = fields(moved, m).accel[:, 0] - f0.accel[:, 0]
    G = -f0.rho.mean() * np.dot(ax, s) / (k * k * amplitude * np.dot(s, s))
    return float(G / f0.P.mean())


def shear_modulus(name: str, dr: float, kind: str) -> Value:
    """Long-wave limit of :func:`_shear_wave` (k^2 extrapolation from 48 and 96 rows)."""
    g1, g2 = _shear_wave(name, dr, kind, 48), _shear_wave(name, dr, kind, 96)
    return Value(g2 + (g2 - g1) / 3.0, 0.0, f"48 rows {g1:.4f}, 96 rows {g2:.4f}")


def cusp_gradient_error(ratio: float) -> Value:
    r"""Relative error (%) of the SPH velocity gradient of the uniform shear v_x = 0.7 y in the
    interior of a square lattice, cusp weight function of range ``ratio`` spacings."""
    from hybrid.core.box import Box
    from hybrid.core.kernels import WeightFunction
    from sph import SPHParams, SPHState, SPHSystem, square_lattice

    nx, ny = 12, 30
    x = square_lattice(nx, ny, 1.0)
    state = SPHState(x, np.column_stack([0.7 * x[:, 1], 0 * x[:, 1]]), 1.0, 1.0,
                     Box([nx, ny], periodic=[True, False]))
    inside = np.abs(x[:, 1] - ny / 2) < ny / 2 - ratio - 0.5
    f = SPHSystem(state, SPHParams(WeightFunction("cusp", ratio, 2))).fields(state.pack())
    return Value(float(np.mean(f.grad_v[inside, 1, 0] / 0.7 - 1) * 100))


for _name, _text, _args, _ref in (
        ("shear_modulus_lucy", "0.085 P (Lucy, dr = 2.5 spacings, square)", ("lucy", 2.5, "square"), "0.085"),
        ("shear_modulus_cusp_hex", "0.016 P (cusp, hexagonal, dr = 4)", ("cusp", 4.0, "hexagonal"), "0.016")):
    claim(_name, _text, functools.partial(lambda m, a: shear_modulus(*a), a=_args), agree(_ref), agree(_ref),
          group="sph")
claim("cusp_gradient_dr3", "cusp gradients 11% low at dr = 3 spacings",
      lambda m: cusp_gradient_error(3.0), agree("-11"), agree("-11"), group="sph")
claim("cusp_gradient_dr5", "cusp gradients 2.5% low at dr = 5 spacings",
      lambda m: cusp_gradient_error(5.0), agree("-2.5"), agree("-2.5"), group="sph")
claim("sph_normalisation", "weight functions normalised to 1e-16",
      tested="tests/test_sph_kernels.py::test_normalised_numerically", group="sph")
claim("sph_pair_sums", "pair sums = all-pairs reference to 1e-12",
      tested="tests/test_sph_equations.py", group="sph")
claim("sph_conservation", "momentum to round-off, energy error ~ dt^3.9",
      tested="tests/test_sph_conservation.py", group="sph")
claim("sph_section7", "isentropic gas = MD with phi = 2 K m^2 w (round-off; LAMMPS table)",
      tested="tests/test_sph_md_equivalence.py, tests/test_sph_lammps.py", group="sph")



def _shift(W, x: np.ndarray, box: tuple, m: float) -> np.ndarray:
    """Transport-velocity shift at tau p_s = 1 of a gas at rest, kT = 1 (flat)."""
    from hybrid.core.box import Box
    from sph import IdealGas2D, SPHParams, SPHState, SPHSystem

    st = SPHState(x, 0.0, 1.0, m, Box(list(box)))
    p = SPHParams(W, IdealGas2D(), shifting="transport-velocity", shifting_pressure=1.0, shifting_time=1.0)
    return SPHSystem(st, p).fields(st.pack()).shift.ravel()


def _unit_mass(W, kind: str) -> float:
    from hybrid.core.box import Box
    from sph import IdealGas2D, SPHParams, SPHState, SPHSystem

    x, box = _lattice(12, 12, kind)
    st = SPHState(x, 0.0, 1.0, 1.0, Box(list(box)))
    return 1.0 / float(SPHSystem(st, SPHParams(W, IdealGas2D())).fields(st.pack()).rho.mean())


@functools.lru_cache(maxsize=None)
def shift_fastest_rate(name: str, dr: float, kind: str) -> float:
    r"""Fastest relaxation rate of the transport-velocity shift on a 12 x 12 periodic lattice at rest,
    per unit :math:`\tau p_s/\rho`: :math:`-\min\mathrm{Re}\,\lambda` of its finite-difference
    Jacobian (RK4 needs :math:`\lambda_1\tau p_s\,dt/\rho < 2.785`)."""
    from hybrid.core.kernels import WeightFunction

    W = WeightFunction(name, dr, 2)
    x, box = _lattice(12, 12, kind)
    m = _unit_mass(W, kind)
    f0, h = _shift(W, x, box, m), 1e-6
    J = np.empty((x.size, x.size))
    for k in range(x.size):
        xp = x.copy().ravel()
        xp[k] += h
        J[:, k] = (_shift(W, xp.reshape(-1, 2), box, m) - f0) / h
    return float(-np.linalg.eigvals(J).real.min())


def shift_stretched_share(name: str, dr: float, kind: str, rows: int = 128, a: float = 0.3) -> float:
    r"""The shift (:math:`\tau p_s = 1`) on a periodic lattice of 8 columns and ``rows`` rows whose rows
    are moved from :math:`y_0` to :math:`y_0 + (a/k)\sin ky_0` (density :math:`1/(1 + a\cos ky_0)`,
    columns not stretched, as in a stratified layer), largest over
    :math:`\max\,\tau p_s|\nabla\rho|/\rho^2`: zero in the continuum limit, a zeroth-order
    lattice error here."""
    from hybrid.core.kernels import WeightFunction

    W = WeightFunction(name, dr, 2)
    x, box = _lattice(8, rows, kind)
    k = 2 * np.pi / box[1]
    y0 = x[:, 1].copy()
    x[:, 1] += a / k * np.sin(k * y0)
    s = _shift(W, x, box, _unit_mass(W, kind))
    return float(np.abs(s).max() / np.max(a * k * np.abs(np.sin(k * y0)) / (1 + a * np.cos(k * y0))))


for _args, _rate, _share in ((("lucy", 2.5, "square"), "1.91", "0.53"), (("cusp", 4.0, "hexagonal"), "0.94", "0.14")):
    _tag = f"{_args[0]}_{_args[2]}"
    claim(f"shift_fastest_rate_{_tag}", f"transport velocity's fastest rate {_rate} tau p_s/rho "
          f"({_args[0]}, dr = {_args[1]}, {_args[2]})",
          functools.partial(lambda m, a: Value(shift_fastest_rate(*a)), a=_args), agree(_rate), agree(_rate),
          group="sph")
    claim(f"shift_stretched_{_tag}", f"shift on a stretched lattice {_share} of tau p_s |grad rho|/rho^2 "
          f"({_args[0]}, dr = {_args[1]}, {_args[2]})",
          functools.partial(lambda m, a: Value(shift_stretched_share(*a)), a=_args), agree(_share), agree(_share),
          group="sph")
claim("shift_conservation", "transport velocity: momentum exact, energy as booked; Maxwell relaxation "
      "of the lattice's shear wave", tested="tests/test_sph_shifting.py", group="sph")


# --------------------------------------------------------------------------- SPH flows
@functools.lru_cache(maxsize=None)
def flow(case: str, edits: tuple = ()) -> dict:
    """Run ``examples/<case>.toml`` to its end and return its validation figures (deterministic:
    the same in both modes; only the heat-conduction case is short enough for quick mode).
    ``edits``: ``(old, new)`` text replacements in the case file (a variant of it)."""
    from hybrid.flows import output, validation

    with _ran(case, edits) as out:
        return validation.validate(output.Run(out))


@contextmanager
def _ran(case: str, edits: tuple, conduction: float = 0.0):
    """The output file of ``examples/<case>.toml`` with ``edits`` run to its end (in a temporary
    directory); with ``conduction`` > 0 its conduction state for that many H^2/chi instead
    (:func:`hybrid.flows.validation.conduction_case`)."""
    import tomllib

    from hybrid.flows import config, runner, validation

    path = EXAMPLES / f"{case}.toml"
    text = path.read_text()
    for old, new in edits:
        if old not in text:
            raise ValueError(f"flow: {old!r} is not in {path.name}")
        text = text.replace(old, new)
    if conduction:
        text = validation.conduction_case(text, config.parse(tomllib.loads(text), str(path)), conduction)
    cfg = config.parse(tomllib.loads(text), str(path))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / f"{case}.h5"
        runner.run_flow(cfg, out, progress=False, command_line="hybrid validate physics", config_text=text)
        yield out


@functools.lru_cache(maxsize=None)
def conduction_state(case: str, edits: tuple = ()) -> dict:
    """:func:`hybrid.flows.validation.stationarity` of the conduction state of a Rayleigh-Benard case
    (``examples/rayleigh_benard_conduction_state.py``: 8 spacings wide, no seed, 5 H^2/chi)."""
    from hybrid.flows import output, validation

    with _ran(case, edits, conduction=5.0) as out:
        return validation.stationarity(output.Run(out))


def conduction_stretch(name: str, dr: float) -> Value:
    r"""Change (%) of the conduction sum's effective conductivity between square lattices whose rows are
    0.9 and 1.1 spacings apart (columns 1 apart), relative to the unstretched one: a long temperature
    wave along y on a periodic lattice of 12 x 60 sites, :math:`\rho\dot e = -\kappa_\mathrm{eff}k^2\delta T`."""
    from hybrid.core.box import Box
    from hybrid.core.kernels import WeightFunction
    from sph import IdealGas2D, SPHParams, SPHState, SPHSystem, Transport

    W = WeightFunction(name, dr, 2)

    def kappa(stretch: float) -> float:
        i, j = np.meshgrid(np.arange(12), np.arange(60), indexing="xy")
        x = np.column_stack([i.ravel() + 0.5, (j.ravel() + 0.5) * stretch])
        box = Box([12.0, 60.0 * stretch])
        unit = SPHState(x, 0.0, 1.0, 1.0, box)
        m = 1.0 / SPHSystem(unit, SPHParams(W)).fields(unit.pack()).rho[0]
        k = 2 * np.pi / box.lengths[1]
        s = np.sin(k * x[:, 1])
        st = SPHState(x, 0.0, 1.0 + 1e-3 * s, m, box)
        f = SPHSystem(st, SPHParams(W, IdealGas2D(), Transport(kappa=1.0))).fields(st.pack())
        return float(-np.dot(f.de_dt * f.rho, s) / (1e-3 * k * k * np.dot(s, s)))

    k0 = kappa(1.0)
    return Value(100 * (kappa(0.9) - kappa(1.1)) / k0, 0.0, f"kappa_eff/kappa = {k0:.4f} unstretched")


_LUCY_25 = (("dr = 3.5 ", "dr = 2.5 "), ("margin = 3.5 ", "margin = 2.5 "))
_FLAT = (('background_pressure = "auto"', "background_pressure = 0.0"),)
_FIXED = (('walls = "extrapolated"', 'walls = "fixed"'),)
claim("heat_conduction_dev", "interior deviation 0.09 % of dT (Lucy, dr = 3.5)",
      lambda m: Value(flow("heat_conduction")["dev_T"]), agree("0.09"), group="flows")
claim("heat_conduction_cusp_dev", "interior deviation 0.30 % of dT (cusp, hexagonal)",
      lambda m: Value(flow("heat_conduction_cusp")["dev_T"]), agree("0.30"), group="flows")
claim("heat_conduction_lucy25_dev", "0.84 % of dT with Lucy at 2.5 spacings",
      lambda m: Value(flow("heat_conduction", _LUCY_25)["dev_T"]), agree("0.84"), group="flows")
claim("heat_conduction_offsets", "the line meets the wall temperatures within 0.05 spacing of the surfaces",
      lambda m: Value(float(np.abs(flow("heat_conduction")["delta"]).max())), Within(0.0, 0.05),
      group="flows")
for _name, _dr, _ref in (("lucy", 2.5, "8"), ("lucy", 3.5, "1.2")):
    claim(f"conduction_stretch_{_name}_{_dr}", f"conduction sum changes by {_ref} % per 20 % row stretch "
          f"({_name}, dr = {_dr})", functools.partial(lambda m, a: conduction_stretch(*a), a=(_name, _dr)),
          agree(_ref), agree(_ref), group="sph")

#: README's Couette table: case, start-up at t nu/H^2 = 0.02, 0.05, 0.1, 0.2, steady, heating (% of u, % of rise)
COUETTE_TABLE = (("couette", ("0.55", "0.42", "0.14", "0.25"), "0.25", "0.74"),
                 ("couette_re10", ("0.36", "0.42", "0.20", "0.17"), "0.24", "0.26"),
                 ("couette_re1", ("0.41", "0.29", "0.11", "0.04"), "0.09", "1.58"),
                 ("couette_monaghan", ("0.15", "0.12", "0.16", "0.23"), "0.10", "0.43"),
                 ("couette_monaghan_re1", ("0.02", "0.01", "0.02", "0.05"), "0.05", "2.28"))
for _case, _startup, _steady, _heating in COUETTE_TABLE:
    for _k, _ref in enumerate(_startup):
        claim(f"{_case}_startup_{_k + 1}", f"{_case}: start-up vs series {_ref} % of u (time {_k + 1} of 4)",
              functools.partial(lambda m, c, k: Value(flow(c)["startup"][k]["dev"]), c=_case, k=_k),
              agree(_ref), group="flows")
    claim(f"{_case}_steady", f"{_case}: steady {_steady} % of u",
          functools.partial(lambda m, c: Value(flow(c)["dev_u"]), c=_case), agree(_steady), group="flows")
    claim(f"{_case}_heating", f"{_case}: viscous heating {_heating} % of its rise",
          functools.partial(lambda m, c: Value(flow(c)["dev_heating"]), c=_case), agree(_heating), group="flows")
claim("couette_offsets", "Couette: the line meets the wall speeds within 0.1 spacing of the surfaces",
      lambda m: Value(float(max(np.abs(flow(c[0])["delta"]).max() for c in COUETTE_TABLE))), Within(0.0, 0.1),
      group="flows")
for _k, _ref in enumerate(("10.9", "7.4", "5.5", "2.7")):
    claim(f"couette_stiff_startup_{_k + 1}", f"couette.toml without the background pressure: start-up {_ref} % "
          f"of u (time {_k + 1} of 4)",
          functools.partial(lambda m, k: Value(flow("couette", _FLAT)["startup"][k]["dev"]), k=_k), agree(_ref),
          group="flows")
claim("couette_stiff_steady", "couette.toml without the background pressure: steady 2.3 % of u",
      lambda m: Value(flow("couette", _FLAT)["dev_u"]), agree("2.3"), group="flows")
for _k, _ref in enumerate(("3.6", "2.3", "1.7", "1.6")):
    claim(f"couette_fixed_startup_{_k + 1}", f"couette.toml with fixed walls: start-up {_ref} % of u "
          f"(time {_k + 1} of 4)",
          functools.partial(lambda m, k: Value(flow("couette", _FIXED)["startup"][k]["dev"]), k=_k), agree(_ref),
          group="flows")
claim("couette_fixed_steady", "couette.toml with fixed walls: steady 1.4 % of u",
      lambda m: Value(flow("couette", _FIXED)["dev_u"]), agree("1.4"), group="flows")
claim("couette_fixed_offset", "fixed walls act 0.47 spacings behind the surface (Couette)",
      lambda m: Value(float(np.mean(flow("couette", _FIXED)["delta"]))), agree("0.47"), group="flows")
claim("heat_fixed_dev", "heat_conduction.toml with fixed walls: 1.38 % of dT",
      lambda m: Value(flow("heat_conduction", _FIXED)["dev_T"]), agree("1.38"), group="flows")
claim("heat_fixed_offset", "fixed walls act 0.74 spacings behind the surface (conduction, the larger side)",
      lambda m: Value(float(np.max(flow("heat_conduction", _FIXED)["delta"]))), agree("0.74"), group="flows")
claim("flows_short_versions", "heat conduction < 0.5 %, Couette start-up < 1 %, steady < 0.5 % (H = 32)",
      tested="tests/test_sph_flows.py", group="flows")
for _ra, _case, _rolls in (("1000", "rayleigh_benard_ra1000", False), ("1500", "rayleigh_benard_ra1500", False),
                           ("2000", "rayleigh_benard_ra2000", False), ("3000", "rayleigh_benard_ra3000", False),
                           ("5000", "rayleigh_benard_ra5000", False), ("7000", "rayleigh_benard_ra7000", False),
                           ("1e4", "rayleigh_benard", True), ("1e5", "rayleigh_benard_ra1e5", True)):
    claim(f"rb_ra{_ra}", f"Ra = {_ra}: {'rolls' if _rolls else 'decay'}",
          functools.partial(lambda m, c: Value(float(flow(c)["convecting"]), 0.0,
                                               f"Nu {flow(c)['Nu_end']:.3f}, kinetic energy end/start "
                                               f"{flow(c)['ke_end'] / flow(c)['ke_start']:.1e}"), c=_case),
          Flag(_rolls), group="flows")
claim("rb_nusselt_1e4", "Nu = 2.363 +- 0.003 at Ra = 1e4",
      lambda m: Value(flow("rayleigh_benard")["Nu_end"], flow("rayleigh_benard")["Nu_err"]),
      agree("2.363", 0.003), group="flows")
claim("rb_nusselt_5000", "Nu = 1.000 at Ra = 5000 (the seed decays)",
      lambda m: Value(flow("rayleigh_benard_ra5000")["Nu_end"]), agree("1.000"), group="flows")


@functools.lru_cache(maxsize=None)
def rb_linear():
    """The linear-stability solver on the layer of examples/rayleigh_benard.toml (a few seconds):
    the onset and the growth rates of the box's two rolls at 1.5, 2 and 3 times it."""
    from hybrid.flows import config, stability

    cfg = config.load(EXAMPLES / "rayleigh_benard.toml")
    layer = stability.Layer.from_config(cfg)
    c = stability.critical(layer)
    Ra = np.array([1.5, 2.0, 3.0]) * c["Ra_c"]
    c["rates"] = [stability.growth_rate_at(layer, ra, np.pi / layer.H) for ra in Ra]
    b, a = np.polyfit(Ra, c["rates"], 1)
    c["line"] = -a / b / c["Ra_c"]
    b, a = np.polyfit(np.sqrt(Ra), c["rates"], 1)
    c["sqrt_line"] = (a / b) ** 2 / c["Ra_c"]
    c["T_mid"] = float(stability.base_state(layer).temperature(0.5 * layer.H))
    kappa = layer.rho_mean * layer.mean_state()["thermo"].cv * cfg.fluid.chi   # at the mean state
    c["q_ratio"] = stability.conduction_flux(layer) * layer.H / (kappa * (layer.T_bottom - layer.T_top))
    c["layer"] = layer
    return c


claim("rb_linear_onset", "linear stability of the examples' layer: Ra_c = 1707.2",
      lambda m: Value(rb_linear()["Ra_c"]), agree("1707.2"), agree("1707.2"), group="flows")
claim("rb_linear_onset_superadiabatic", "superadiabatic Ra_c = 1621.9",
      lambda m: Value(rb_linear()["Ra_superadiabatic_c"]), agree("1621.9"), agree("1621.9"), group="flows")
claim("rb_linear_kc", "at kH = 3.122", lambda m: Value(rb_linear()["kH_c"]), agree("3.122"), agree("3.122"),
      group="flows")
for _k, (_f, _ref) in enumerate((("1.5", "5.91"), ("2", "10.98"), ("3", "19.56"))):
    claim(f"rb_linear_rate_{_k + 1}", f"linear growth rate {_ref} chi_p/H^2 at {_f} Ra_c",
          functools.partial(lambda m, k: Value(rb_linear()["rates"][k]), k=_k), agree(_ref), agree(_ref),
          group="flows")
claim("rb_linear_line", "the same line through the theory's own rates: 0.82 Ra_c",
      lambda m: Value(rb_linear()["line"]), agree("0.82"), agree("0.82"), group="flows")
claim("rb_linear_sqrt_line", "against sqrt(Ra): 1.011 Ra_c", lambda m: Value(rb_linear()["sqrt_line"]),
      agree("1.011"), agree("1.011"), group="flows")
claim("rb_conduction_T_mid", "conduction state T(H/2) = 0.925", lambda m: Value(rb_linear()["T_mid"]),
      agree("0.925"), agree("0.925"), group="flows")
claim("rb_conduction_flux", "q0 = 0.953 kappa dT/H", lambda m: Value(rb_linear()["q_ratio"]), agree("0.953"),
      agree("0.953"), group="flows")
def rb_goal_modulus() -> float:
    """The largest shear modulus with a growth rate within 10 % of the fluid's at 1.5 Ra_c (10 s)."""
    from hybrid.flows.stability import max_shear_modulus

    return max_shear_modulus(rb_linear()["layer"], 1.5 * rb_linear()["Ra_c"], np.pi)


claim("rb_shear_modulus_goal", "rates within 10 % at 1.5 Ra_c need G < 5.4e-6",
      lambda m: Value(rb_goal_modulus() * 1e6), agree("5.4"), group="flows")
claim("rb_linear_limits", "Boussinesq limits 1707.76 at kH 3.116 (rigid), 657.51 at 2.221 (stress-free); "
      "thin layer: superadiabatic Ra_c 1707.76; Kirchhoff's acoustic boundary layer",
      tested="tests/test_rb_stability.py", group="flows")
RB_ONSET = ("rayleigh_benard_onset_15", "rayleigh_benard_onset_20", "rayleigh_benard_onset_30")
for _k, (_case, _ref, _freq) in enumerate(zip(RB_ONSET, ("-3.365", "-1.883", "0.555"), ("18.05", "20.09", "23.24"))):
    claim(f"rb_sph_rate_{_k + 1}", f"SPH growth rate {_ref} chi_p/H^2 ({_case})",
          functools.partial(lambda m, c: Value(flow(c)["growth_rate"]), c=_case), agree(_ref), group="flows")
    claim(f"rb_sph_frequency_{_k + 1}", f"SPH frequency {_freq} chi_p/H^2 ({_case})",
          functools.partial(lambda m, c: Value(flow(c)["growth_frequency"]), c=_case), agree(_freq), group="flows")


@functools.lru_cache(maxsize=None)
def rb_sph_onset() -> dict:
    """The SPH onset from the three onset cases: the zero of a straight line through the growth
    rates against Ra, over the solver's Ra_c; and the Kelvin-Voigt shear modulus that fits them."""
    from hybrid.flows import config, stability

    figs = [flow(c) for c in RB_ONSET]
    Ra, rates = np.array([f["Ra"] for f in figs]), np.array([f["growth_rate"] for f in figs])
    b, a = np.polyfit(Ra, rates, 1)
    layer = stability.Layer.from_config(config.load(EXAMPLES / f"{RB_ONSET[0]}.toml"))
    G = stability.fit_shear_modulus(layer, Ra, figs[0]["kH_seed"], rates)
    model = stability.solid_rates(layer, G, Ra, figs[0]["kH_seed"])
    freq = np.array([f["growth_frequency"] for f in figs])
    base = stability.base_state(layer)
    P_mean = float(base.w @ base.P) / layer.H
    return {"ratio": float(-a / b / figs[0]["Ra_c"]), "G": G, "G_over_P": G / P_mean,
            "rate_misfit": float(np.max(np.abs(model[:, 0] - rates))),
            "frequency_misfit": float(np.max(np.abs(model[:, 1] / freq - 1)))}


claim("rb_sph_onset", "SPH onset (zero of a line through its rates) at 2.8 Ra_c",
      lambda m: Value(rb_sph_onset()["ratio"]), agree("2.8"), group="flows")
claim("rb_sph_shear_modulus", "the SPH rates are those of a Kelvin-Voigt layer with G = 7.0e-4",
      lambda m: Value(rb_sph_onset()["G"] * 1e4), agree("7.0"), group="flows")
claim("rb_sph_shear_modulus_over_P", "G = 8e-4 of the pressure", lambda m: Value(rb_sph_onset()["G_over_P"] * 1e4),
      agree("8"), group="flows")
claim("rb_sph_kelvin_voigt_rates", "which reproduces the SPH rates to 0.3 chi_p/H^2",
      lambda m: Value(rb_sph_onset()["rate_misfit"]), Within(hi=0.3), group="flows")
claim("rb_sph_kelvin_voigt_frequencies", "and its frequencies to 17 %",
      lambda m: Value(rb_sph_onset()["frequency_misfit"] * 100), Within(hi=17.0), group="flows")



def _bound(ref: str):
    """The rule of a README figure: '<x' and '>x' bounds, else agreement to its printed digits."""
    if ref[0] in "<>":
        return Within(hi=float(ref[1:])) if ref[0] == "<" else Within(lo=float(ref[1:]))
    return agree(ref)


def _shifted(pressure: str, background: str = '"auto"') -> tuple:
    """Case-file edits: the transport velocity at p_s = ``pressure`` (tau = dt), with ``background``."""
    return (('\nbackground_pressure = "auto"', f'\nbackground_pressure = {background}\nshifting = '
             f'"transport-velocity"\nshifting_pressure = {pressure}'),)


#: Couette (couette.toml) with the transport velocity: edits, start-up, steady (% of u), heating (% of rise)
COUETTE_TV = (("tv1", _shifted("1.0"), ("0.61", "0.55", "0.32", "0.26"), "0.22", "18.1"),
              ("tv1_flat", _shifted("1.0", "0.0"), ("9.8", "7.1", "9.1", "4.8"), "3.9", "16.7"),
              ("tv5_flat", _shifted("5.0", "0.0"), ("3.5", "9.1", "6.0", "24.4"), "19.4", "49"))
for _tag, _edits, _startup, _steady, _heating in COUETTE_TV:
    for _k, _ref in enumerate(_startup):
        claim(f"couette_{_tag}_startup_{_k + 1}", f"couette.toml, transport velocity ({_tag}): start-up "
              f"{_ref} % of u (time {_k + 1} of 4)",
              functools.partial(lambda m, e, k: Value(flow("couette", e)["startup"][k]["dev"]), e=_edits, k=_k),
              full=agree(_ref), group="flows")
    claim(f"couette_{_tag}_steady", f"couette.toml, transport velocity ({_tag}): steady {_steady} % of u",
          functools.partial(lambda m, e: Value(flow("couette", e)["dev_u"]), e=_edits), full=agree(_steady),
          group="flows")
    if _heating:
        claim(f"couette_{_tag}_heating", f"couette.toml, transport velocity ({_tag}): heating {_heating} % of "
              f"its rise", functools.partial(lambda m, e: Value(flow("couette", e)["dev_heating"]), e=_edits),
              full=agree(_heating), group="flows")
_RB_TV = _shifted("2.0")
#: README figures: SPH growth rates (chi_p/H^2) of the onset cases with the transport velocity
#: (p_s = 2, tau = dt, background pressure "auto"); the conduction state's stationarity
#: (hybrid.flows.validation.stationarity) without and with it
RB_TV_RATES = ("-15.5", "-15.2", "-15.0")
RB_CONDUCTION = (("T", "0.056"), ("rho", "0.037"), ("T_late", "<1e-5"), ("rho_late", "<1e-5"),
                 ("speed_growth", ">10"), ("zigzag", "<0.02"))
RB_CONDUCTION_TV = (("T", "0.079"), ("rho", "0.032"), ("v", "6.13"), ("v_late", "6.13"), ("x_late", "<1e-12"),
                    ("T_late", "<1e-12"))
for _k, (_case, _ref) in enumerate(zip(RB_ONSET, RB_TV_RATES)):
    claim(f"rb_tv_rate_{_k + 1}", f"SPH growth rate with the transport velocity {_ref} chi_p/H^2 ({_case})",
          functools.partial(lambda m, c: Value(flow(c, _RB_TV)["growth_rate"]), c=_case), full=agree(_ref),
          group="flows")
claim("rb_tv02_rate_1", "with p_s = 0.2: -6.20 chi_p/H^2 at 1.5 Ra_c",
      lambda m: Value(flow(RB_ONSET[0], _shifted("0.2"))["growth_rate"]), full=agree("-6.20"), group="flows")
RB_CONDUCTION_FLAT = (("T", "0.048"), ("rho", "0.022"), ("T_late", "<1e-9"), ("rho_late", "<1e-9"),
                      ("speed_growth", "<1"))
for _tag, _edits, _figs in (("paper", (), RB_CONDUCTION), ("tv", _RB_TV, RB_CONDUCTION_TV),
                            ("flat", _FLAT, RB_CONDUCTION_FLAT)):
    for _key, _ref in _figs:
        claim(f"rb_conduction_{_tag}_{_key}", f"conduction state of rayleigh_benard_onset_15 ({_tag}), 5 H^2/chi: "
              f"{_key} {_ref}", functools.partial(lambda m, e, k: Value(conduction_state(RB_ONSET[0], e)[k]),
                                                  e=_edits, k=_key),
              full=_bound(_ref), group="flows")


_HYDROSTATIC = (('background_pressure = "auto"', 'background_pressure = "hydrostatic"'),)


def _row_response(case: str, edits: tuple, axis: int, shape) -> tuple[np.ndarray, np.ndarray, np.ndarray, object]:
    """The initial state of ``examples/<case>.toml`` (with ``edits``) at rest, every fluid particle moved
    along ``axis`` by ``u = shape(y, row, H)`` (y above the bottom surface, row its initial row's index):
    returns ``u``, ``rho (a_1 - a_0)`` along ``axis``, the rows and the flow."""
    import tomllib

    from hybrid.flows import cases, config
    from sph import SPHSystem

    path = EXAMPLES / f"{case}.toml"
    text = path.read_text()
    for old, new in edits:
        text = text.replace(old, new)
    flow = cases.build(config.parse(tomllib.loads(text), str(path)))
    st = flow.state
    st.v[:] = 0.0
    fl = st.fluid
    y = flow.y(st.x)[fl]
    rows = np.unique(np.round(y, 6), return_inverse=True)[1]
    u = shape(y, rows, flow.H)
    f0 = SPHSystem(st, flow.params).fields(st.pack())
    st.x[fl, axis] += u
    f1 = SPHSystem(st, flow.params).fields(st.pack())
    return u, f0.rho[fl] * (f1.accel[fl, axis] - f0.accel[fl, axis]), rows, flow


@functools.lru_cache(maxsize=None)
def rb_lattice_shear(case: str, edits: tuple = (), amplitude: float = 1e-6) -> float:
    r"""The lattice's shear modulus G in the stratified conduction state of ``examples/<case>.toml``:
    its initial state at rest with every fluid row moved along x by :math:`u = A\sin(\pi y/H)`
    (a row moved as a whole keeps its density to first order; the walls stay), and
    :math:`\rho a_x = -G (\pi/H)^2 u` projected on :math:`u`."""
    u, rho_a, _, flow = _row_response(case, edits, 0, lambda y, row, H: amplitude * np.sin(np.pi * y / H))
    return float(-np.dot(rho_a, u) / ((np.pi / flow.H) ** 2 * np.dot(u, u)))


@functools.lru_cache(maxsize=None)
def rb_row_pairing(case: str, edits: tuple = (), amplitude: float = 1e-6) -> dict:
    r"""The stiffness of the rows' pairing mode in the stratified conduction state of
    ``examples/<case>.toml``: its initial state at rest with the fluid rows moved along y by
    :math:`u_n = A(-1)^n` (alternate rows up and down, each as a whole), :math:`K_n = -\rho a_y/u`
    per row (a row with :math:`K_n < 0` is pushed further: the mode is unstable there).  ``K``: the
    projection on :math:`u`; ``K_min`` the smallest row's; ``negative`` how many rows have
    :math:`K_n < 0`, ``negative_inside`` how many of them lie farther than ``dr`` from both walls;
    ``rows`` the fluid rows."""
    u, rho_a, rows, flow = _row_response(case, edits, 1, lambda y, row, H: amplitude * (-1.0) ** row)
    count = np.bincount(rows)
    K_row = np.bincount(rows, -rho_a / u) / count
    y = np.bincount(rows, flow.y(flow.state.x)[flow.state.fluid]) / count
    inside = (y > flow.params.kernel.dr) & (y < flow.H - flow.params.kernel.dr)
    return {"K": float(-np.dot(rho_a, u) / np.dot(u, u)), "K_min": float(K_row.min()),
            "negative": int((K_row < 0).sum()), "negative_inside": int((inside & (K_row < 0)).sum()),
            "rows": int(K_row.size)}


@functools.lru_cache(maxsize=None)
def rb_start_residual(case: str, edits: tuple = ()) -> float:
    """Largest |P - P_b| over the particles within reach of the fluid at the start of ``examples/<case>.toml``."""
    import tomllib

    from hybrid.flows import cases, config
    from sph import SPHSystem

    path = EXAMPLES / f"{case}.toml"
    text = path.read_text()
    for old, new in edits:
        text = text.replace(old, new)
    flow = cases.build(config.parse(tomllib.loads(text), str(path)))
    f = SPHSystem(flow.state, flow.params).fields(flow.state.pack())
    P_b = flow.params.background_pressure.evaluate(flow.state.x)[0]
    return float(np.abs(f.P - P_b)[f.active].max())


def rb_thick_layer_rate(case: str, thicker: float = 1.0) -> float:
    """The solver's growth rate (chi_p/H^2 of the nominal layer) of the seeded mode (kH = 2 pi H/width) in the
    layer of ``examples/<case>.toml`` made ``thicker`` (spacings) with the same g, wall temperatures,
    nu and chi: walls that act half a spacing behind each surface."""
    import dataclasses

    from hybrid.flows import config, stability

    cfg = config.load(EXAMPLES / f"{case}.toml")
    layer = stability.Layer.from_config(cfg)
    thick = dataclasses.replace(layer, H=layer.H + thicker * cfg.channel.spacing)
    sigma = stability.growth_rate(thick, 2 * np.pi / cfg.channel.width, 1.0).real
    return float(sigma * layer.H ** 2 / layer.mean_state()["chi_p"])


def roll_window(fig: dict, lo: float = 0.0, hi: float = np.inf) -> dict:
    """The roll amplitude of a Rayleigh-Benard run's figures ``fig`` (:func:`flow`) between ``lo`` and ``hi``
    H^2/chi_p: ``rate``, the slope of log|a| against t (a straight-line fit, chi_p/H^2), and ``t_peak``,
    the time of the largest amplitude, and ``t_reversed``, of the first sign change after it (H^2/chi_p;
    NaN if none)."""
    tau = fig["t_end"] / fig["t_end_over_diffusion"]
    t, a = np.asarray(fig["roll_amplitude"]["t"]) / tau, np.asarray(fig["roll_amplitude"]["a"])
    sel = (t >= lo) & (t <= hi)
    k = int(np.argmax(np.abs(a)))
    flips = np.flatnonzero(np.sign(a[k + 1:]) != np.sign(a[k]))
    return {"rate": float(np.polyfit(t[sel], np.log(np.abs(a[sel])), 1)[0]), "t_peak": float(t[k]),
            "t_reversed": float(t[k + 1 + flips[0]]) if flips.size else float("nan")}


def _window_onset(edits: tuple, lo: float = 0.1, hi: float = 0.3) -> float:
    """The zero of a straight line through the onset cases' :func:`roll_window` rates against Ra, over Ra_c."""
    figs = [flow(c, e) for c, e in zip(RB_ONSET, edits)]
    b, a = np.polyfit([f["Ra"] for f in figs], [roll_window(f, lo, hi)["rate"] for f in figs], 1)
    return float(-a / b / figs[0]["Ra_c"])


def _solver_line_onset(edits: tuple) -> float:
    """The zero of a straight line through the solver's growth rates (``growth_rate_linear``) of the onset
    cases' seeded mode against Ra, over Ra_c (the runs of ``edits``, which print it)."""
    figs = [flow(c, e) for c, e in zip(RB_ONSET, edits)]
    b, a = np.polyfit([f["Ra"] for f in figs], [f["growth_rate_linear"] for f in figs], 1)
    return float(-a / b / figs[0]["Ra_c"])


def rb_onset_ratio(edits: tuple) -> float:
    """The zero of a straight line through the onset cases' SPH growth rates against Ra, over Ra_c
    (``edits``: one tuple of case-file edits per case)."""
    figs = [flow(c, e) for c, e in zip(RB_ONSET, edits)]
    b, a = np.polyfit([f["Ra"] for f in figs], [f["growth_rate"] for f in figs], 1)
    return float(-a / b / figs[0]["Ra_c"])


#: README, "Hydrostatic background pressure": the lattice's G in the conduction state of the 1.5 Ra_c case
#: (P_b = 0, "auto", "hydrostatic"), the onset cases' growth rates with "hydrostatic" (the case files'
#: fixed walls; and with extrapolated walls at 1.5 Ra_c), their conduction states
_FLAT_RB = (('background_pressure = "auto"', "background_pressure = 0.0"),)
_HYDRO_EX = _HYDROSTATIC + (('walls = "fixed"', 'walls = "extrapolated"'),)
for _tag, _edits, _ref in (("flat", _FLAT_RB, "6.6"), ("auto", (), "0.46"), ("hydrostatic", _HYDROSTATIC, "0.0023")):
    claim(f"rb_lattice_shear_{_tag}", f"lattice G = {_ref}e-3 in the stratified conduction state ({_tag})",
          functools.partial(lambda m, e: Value(rb_lattice_shear(RB_ONSET[0], e) * 1e3), e=_edits),
          full=agree(_ref), group="flows")
claim("rb_hydro_start_residual", "hydrostatic background: |P - P_b| < 8.8e-4 at the start (1.5 Ra_c case)",
      lambda m: Value(rb_start_residual(RB_ONSET[0], _HYDROSTATIC) * 1e4), full=agree("8.8"), group="flows")
#: (edits of the case, growth rate, frequency, spread): at 3 Ra_c the seed is 1e-5 (with the case's 1e-4 the
#: roll passes 0.5 chi_p/H before the fit window has 8 points) and the run stops at 0.4 H^2/chi_p
_HYDRO_30 = _HYDROSTATIC + (("amplitude = 1e-4 ", "amplitude = 1e-5 "), ("steps = 5029 ", "steps = 2600 "))
RB_HYDRO = ((_HYDROSTATIC, "7.282", "0.000", "2.21"), (_HYDROSTATIC, "14.267", "3.146", "5.66"),
            (_HYDRO_30, "21.813", "0.000", "11.70"))
for _k, (_case, (_edits, _ref, _freq, _spread)) in enumerate(zip(RB_ONSET, RB_HYDRO)):
    for _key, _val in (("rate", _ref), ("frequency", _freq), ("spread", _spread)):
        claim(f"rb_hydro_{_key}_{_k + 1}", f"hydrostatic background: growth {_key} {_val} chi_p/H^2 ({_case})",
              functools.partial(lambda m, c, e, k: Value(flow(c, e)[f"growth_{k}"]), c=_case, e=_edits, k=_key),
              full=agree(_val), group="flows")
for _k, (_case, _ref) in enumerate(zip(RB_ONSET, ("7.76", "12.87", "21.52"))):
    claim(f"rb_thick_layer_rate_{_k + 1}", f"the solver's layer one spacing thicker grows at {_ref} chi_p/H^2 "
          f"({_case})", functools.partial(lambda m, c: Value(rb_thick_layer_rate(c)), c=_case),
          full=agree(_ref), group="flows")
claim("rb_hydro_onset", "hydrostatic background: onset (zero of a line through its rates) at 0.63 Ra_c",
      lambda m: Value(rb_onset_ratio(tuple(h[0] for h in RB_HYDRO))), full=agree("0.63"), group="flows")
claim("rb_hydro_ex_rate_1", "hydrostatic background, extrapolated walls: 1.669 chi_p/H^2 at 1.5 Ra_c",
      lambda m: Value(flow(RB_ONSET[0], _HYDRO_EX)["growth_rate"]), full=agree("1.669"), group="flows")
#: README, "The rows' pairing mode": the 1.5 Ra_c roll with extrapolated walls, straight-line rates of
#: log|a| over parts of the window (chi_p/H^2), when it peaks and when it has reversed (H^2/chi_p)
for _key, (_lo, _hi, _ref) in (("rate_early", (0.1, 0.2, "7.61")), ("rate_late", (0.2, 0.3, "5.15")),
                               ("t_peak", (0.0, np.inf, "0.378")),
                               ("t_reversed", (0.0, np.inf, "0.729"))):
    claim(f"rb_hydro_ex_{_key}", f"hydrostatic background, extrapolated walls, 1.5 Ra_c: {_key} {_ref}",
          functools.partial(lambda m, lo, hi, k: Value(roll_window(flow(RB_ONSET[0], _HYDRO_EX), lo, hi)[
              "rate" if k.startswith("rate") else k]), lo=_lo, hi=_hi, k=_key),
          full=agree(_ref), group="flows")
#: README, "The rows' pairing mode": the onset cases with extrapolated walls (the 3 Ra_c one with the seed and
#: length of _HYDRO_30): the matrix-pencil rate over the case's window and the straight-line rate of log|a|
#: over 0.1-0.3 H^2/chi_p, and the zero of a line through the latter against Ra (over Ra_c)
_HYDRO_30_EX = _HYDRO_30 + _HYDRO_EX[1:]
RB_HYDRO_EX = ((_HYDRO_EX, "1.669", "6.31"), (_HYDRO_EX, "8.08", "11.43"), (_HYDRO_30_EX, "20.23", "20.59"))
for _k, (_case, (_edits, _pencil, _line)) in enumerate(zip(RB_ONSET, RB_HYDRO_EX)):
    claim(f"rb_hydro_ex_window_rate_{_k + 1}", f"hydrostatic background, extrapolated walls ({_case}): straight-line "
          f"rate {_line} chi_p/H^2 over 0.1-0.3 H^2/chi_p",
          functools.partial(lambda m, c, e: Value(roll_window(flow(c, e), 0.1, 0.3)["rate"]), c=_case, e=_edits),
          full=agree(_line), group="flows")
    if _k:
        claim(f"rb_hydro_ex_rate_{_k + 1}", f"hydrostatic background, extrapolated walls: {_pencil} chi_p/H^2 ({_case})",
              functools.partial(lambda m, c, e: Value(flow(c, e)["growth_rate"]), c=_case, e=_edits),
              full=agree(_pencil), group="flows")
for _k, (_case, _edits, _line) in enumerate(zip(RB_ONSET, (h[0] for h in RB_HYDRO), ("9.72", "14.55", "23.13"))):
    claim(f"rb_hydro_window_rate_{_k + 1}", f"hydrostatic background, fixed walls ({_case}): straight-line rate "
          f"{_line} chi_p/H^2 over 0.1-0.3 H^2/chi_p",
          functools.partial(lambda m, c, e: Value(roll_window(flow(c, e), 0.1, 0.3)["rate"]), c=_case, e=_edits),
          full=agree(_line), group="flows")
claim("rb_hydro_window_onset", "hydrostatic background, fixed walls: the line through the straight-line rates is "
      "zero at 0.39 Ra_c", lambda m: Value(_window_onset(tuple(h[0] for h in RB_HYDRO))), full=agree("0.39"),
      group="flows")
claim("rb_hydro_ex_window_onset", "hydrostatic background, extrapolated walls: the line through the straight-line "
      "rates is zero at 0.818 Ra_c", lambda m: Value(_window_onset(tuple(h[0] for h in RB_HYDRO_EX))),
      full=agree("0.818"), group="flows")
claim("rb_solver_line_onset", "the line through the solver's own rates at 1.5 / 2 / 3 Ra_c is zero at 0.820 Ra_c",
      lambda m: Value(_solver_line_onset(tuple(h[0] for h in RB_HYDRO_EX))), full=agree("0.820"), group="flows")
#: README, "The rows' pairing mode": its stiffness K (rows moved alternately up and down), the smallest row's
#: and how many of the 23 rows are pushed further, in the 1.5 Ra_c case's conduction state
for _tag, _edits, _figs in (("flat", _FLAT_RB, (("K", "0.580"), ("K_min", "0.307"), ("negative", "0"))),
                            ("auto", (), (("K", "0.0590"), ("K_min", "0.0077"), ("negative", "0"))),
                            ("hydrostatic", _HYDROSTATIC, (("K", "0.0058"), ("K_min", "-0.024"), ("negative", "5"),
                                                             ("negative_inside", "1"))),
                            ("hydrostatic_g001", _HYDROSTATIC + (("g = 0.004", "g = 0.001"),),
                             (("K_min", "-0.022"), ("negative", "5")))):
    for _key, _ref in _figs:
        claim(f"rb_row_pairing_{_tag}_{_key}", f"rows' pairing mode ({_tag}): {_key} {_ref}",
              functools.partial(lambda m, e, k: Value(rb_row_pairing(RB_ONSET[0], e)[k]), e=_edits, k=_key),
              full=agree(_ref), group="flows")
#: (bounds where the figure comes after the wall row's mode has grown from round-off: two runs of the same
#: command differ there, e.g. rho 0.070 and 0.059; with extrapolated walls the largest T change too)
RB_CONDUCTION_HYDRO = (("T", "0.064"), ("rho", ">0.05"), ("v_late", ">0.1"), ("T_late", ">0.01"),
                       ("rho_late", ">0.01"), ("zigzag", ">0.2"))
RB_CONDUCTION_HYDRO_EX = (("T", ">0.02"), ("rho", ">0.02"), ("v_late", ">0.1"), ("T_late", ">0.01"),
                          ("rho_late", ">0.01"), ("zigzag", ">0.2"))
for _tag, _edits, _figs in (("hydro", _HYDROSTATIC, RB_CONDUCTION_HYDRO), ("hydro_ex", _HYDRO_EX, RB_CONDUCTION_HYDRO_EX)):
    for _key, _ref in _figs:
        claim(f"rb_conduction_{_tag}_{_key}", f"conduction state of rayleigh_benard_onset_15 ({_tag}), 5 H^2/chi: "
              f"{_key} {_ref}", functools.partial(lambda m, e, k: Value(conduction_state(RB_ONSET[0], e)[k]),
                                                  e=_edits, k=_key),
              full=_bound(_ref), group="flows")

# --------------------------------------------------------------------------- coupling
@functools.lru_cache(maxsize=None)
def edge_force():
    """The demos' fitted edge force at rho = kT = 1 (3 refinements; cached as the demos cache it)."""
    from hybrid.commands.demo import boundary_force

    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return boundary_force(1.0, 1.0, Path(base) / "hybrid", quick=False)


@functools.lru_cache(maxsize=None)
def edge_contact(mode: str, refined: bool) -> Value:
    """rho(contact)/rho_bulk in the first 0.02-sigma bin of the slab between two edges: the g(r)
    force alone (the fit's first stage, same g(r) run) or the refined fit; mean and error over
    4 seeds of 1e5 (quick 2.5e4) steps."""
    from coupling.walls import density_profile_near_walls, fit_boundary_force

    bf = edge_force() if refined else fit_boundary_force(1.0, 1.0, iterations=0)
    steps = 100_000 if mode == "full" else 25_000
    c = [density_profile_near_walls(bf, 1.0, 1.0, steps, seed=21 + k)[1][0] for k in range(4)]
    return Value(float(np.mean(c)), float(np.std(c, ddof=1) / 2.0))


claim("edge_contact_gr", "edge contact density 0.51 (g(r) force alone)", lambda m: edge_contact(m, False),
      agree("0.51"), agree("0.51"), group="coupling")
claim("edge_contact_fit", "edge contact density 0.905 (refined fit)", lambda m: edge_contact(m, True),
      agree("0.905"), agree("0.905"), group="coupling")
claim("coupled_ledger", "every exchange balances to < 1e-10",
      tested="tests/test_coupling.py::test_ledger_balances_and_matches_a_recount", group="coupling")


def demo_channel(command: str, *options: str):
    """The channel of ``hybrid demo COMMAND [OPTIONS]`` with the command line's defaults (they differ
    from :class:`coupling.channel.ChannelParams`'s, e.g. an MD zone 20 high, not 12)."""
    import argparse

    from hybrid.commands import demo

    parser = argparse.ArgumentParser()
    demo.register(parser.add_subparsers())
    return demo._channel(parser.parse_args(["demo", command, *options]))


@functools.lru_cache(maxsize=None)
def coupled_heat(mode: str) -> dict:
    """``hybrid demo coupled-heat`` (walls 1.2 / 0.8; warm-up 100 + 20 x 100; quick 100 + 4 x 50:
    the same warm-up, about 8 thermal relaxation times H^2/pi^2 chi, so both measure the steady state)."""
    from coupling.experiments import HeatDemo, run_heat

    kw = {} if mode == "full" else {"blocks": 4, "block_time": 50.0}
    demo = HeatDemo(channel=demo_channel("coupled-heat"), **kw)
    return run_heat(demo, edge_force())["values"]


@functools.lru_cache(maxsize=None)
def coupled_couette(mode: str, *options: str) -> dict:
    """``hybrid demo coupled-couette [OPTIONS]`` (U = 1.5, dr = 3, 4 start-ups of 100, settle 100, 24 x 100;
    quick: 2 start-ups of 100, settle 100, 4 x 50)."""
    from coupling.experiments import CouetteDemo, run_couette

    kw = {} if mode == "full" else {"runs": 2, "blocks": 4, "block_time": 50.0}
    demo = CouetteDemo(channel=demo_channel("coupled-couette", *options), **kw)
    return run_couette(demo, edge_force())["values"]


@functools.lru_cache(maxsize=None)
def coupled_couette_one_run(mode: str, seed: str) -> dict:
    """``hybrid demo coupled-couette --runs 1 --seed SEED`` (one start-up of 100, settle 100, 24 x 100; full mode
    only): the steady-state figures of ``--seed SEED`` (the first run's channel goes on to them)."""
    from coupling.experiments import CouetteDemo, run_couette

    demo = CouetteDemo(channel=demo_channel("coupled-couette", "--seed", seed), runs=1)
    return run_couette(demo, edge_force())["values"]


#: The Couette demo at the weight function's earlier default range, 2.5 spacings (the SPH zone's eta 9 % high).
DR25 = ("--dr", "2.5")


@functools.lru_cache(maxsize=None)
def coupled_heat_background(mode: str) -> dict:
    """``hybrid demo coupled-heat --background-pressure auto`` (full mode only: the defaults of
    :func:`coupled_heat`)."""
    from coupling.experiments import HeatDemo, run_heat

    demo = HeatDemo(channel=demo_channel("coupled-heat", "--background-pressure", "auto"))
    return run_heat(demo, edge_force())["values"]


for _key, _text, _ref, _err in (
        ("Q_hot", "Q = 0.0724 +- 0.0053 (hot wall)", "0.0724", 0.0053),
        ("Q_interface", "Q = 0.0704 +- 0.0039 (interface)", "0.0704", 0.0039),
        ("Q_cold", "Q = 0.0711 +- 0.0023 (cold wall)", "0.0711", 0.0023),
        ("flux_ratio", "MD/SPH interior flux 0.999 +- 0.051", "0.999", 0.051),
        ("kappa_md", "kappa_MD 7.64 +- 0.81", "7.64", 0.81),
        ("kappa_sph", "SPH zone's kappa 7.25 +- 0.50", "7.25", 0.50),
        ("jump", "interface jump +0.006 +- 0.008", "0.006", 0.008)):
    claim(f"coupled_heat_{_key}", _text, with_err(coupled_heat, _key),
          agree(_ref, _err), agree(_ref, _err), group="coupling")
claim("coupled_heat_kapitza", "Kapitza jump at the hot MD wall -0.10",
      lambda m: Value(coupled_heat(m)["T_md_at_wall"] - 1.2), agree("-0.10"), group="coupling")
for _key, _text, _ref, _err in (
        ("stress_ratio", "shear stress MD/SPH 0.992 +- 0.031", "0.992", 0.031),
        ("eta_md", "eta_MD = 1.372 +- 0.041", "1.372", 0.041),
        ("eta_sph", "SPH zone's eta from the interface stress 1.325 +- 0.032", "1.325", 0.032),
        ("jump", "interface jump -0.000 +- 0.012", "-0.000", 0.012),
        ("eta_sph_own", "SPH zone's own eta 1.329 +- 0.005", "1.329", 0.005)):
    claim(f"coupled_couette_{_key}", _text, with_err(coupled_couette, _key),
          agree(_ref, _err), agree(_ref, _err), group="coupling")
claim("coupled_couette_eta_sph_own_goal", "SPH zone's own eta within 2 % of its law's 1.34 (-0.8 %)",
      lambda m: Value(100 * abs(coupled_couette(m)["eta_sph_own"] / 1.34 - 1)), full=Within(hi=2.0), group="coupling")
claim("coupled_couette_eta_sph_own_se", "SPH zone's own eta: standard error 0.35 % (<= 0.7 %)",
      lambda m: Value(100 * coupled_couette(m)["eta_sph_own_err"] / coupled_couette(m)["eta_sph_own"]),
      full=Within(hi=0.7), group="coupling")
# another seed's steady state (full mode only)
for _key, _text, _ref, _err in (
        ("eta_sph_own", "with --seed 2: SPH zone's own eta 1.333 +- 0.004", "1.333", 0.004),
        ("eta_md", "with --seed 2: eta_MD = 1.252 +- 0.046", "1.252", 0.046),
        ("stress_ratio", "with --seed 2: shear stress MD/SPH 0.986 +- 0.030", "0.986", 0.030),
        ("jump", "with --seed 2: interface jump +0.002 +- 0.017", "0.002", 0.017)):
    claim(f"coupled_couette_seed2_{_key}", _text, with_err(coupled_couette_one_run, _key, "2"),
          full=agree(_ref, _err), group="coupling")
# the demo at the earlier default range, --dr 2.5 (full mode only)
for _key, _text, _ref, _err in (
        ("stress_ratio", "with --dr 2.5: shear stress MD/SPH 0.986 +- 0.023", "0.986", 0.023),
        ("eta_md", "with --dr 2.5: eta_MD = 1.292 +- 0.043", "1.292", 0.043),
        ("eta_sph", "with --dr 2.5: SPH zone's eta from the interface stress 1.452 +- 0.041", "1.452", 0.041),
        ("jump", "with --dr 2.5: interface jump -0.003 +- 0.017", "-0.003", 0.017),
        ("eta_sph_own", "with --dr 2.5: SPH zone's own eta 1.466 +- 0.009", "1.466", 0.009)):
    claim(f"coupled_couette_dr25_{_key}", _text, with_err(coupled_couette, _key, *DR25),
          full=agree(_ref, _err), group="coupling")
claim("coupled_couette_dr25_eta_sph_own_se", "with --dr 2.5: SPH zone's own eta's standard error 0.62 % (<= 0.7 %)",
      lambda m: Value(100 * coupled_couette(m, *DR25)["eta_sph_own_err"] / coupled_couette(m, *DR25)["eta_sph_own"]),
      full=Within(hi=0.7), group="coupling")
# the same with --background-pressure auto (P_b = 5, the EOS pressure; at --dr 2.5; full mode only)
for _key, _text, _ref, _err in (
        ("eta_sph_own", "with the background pressure: SPH zone's own eta 1.453 +- 0.008", "1.453", 0.008),
        ("eta_md", "with the background pressure: eta_MD = 1.340 +- 0.038", "1.340", 0.038),
        ("stress_ratio", "with the background pressure: shear stress MD/SPH 0.995 +- 0.022", "0.995", 0.022),
        ("jump", "with the background pressure: interface jump -0.005 +- 0.013", "-0.005", 0.013)):
    claim(f"coupled_couette_background_{_key}", _text,
          with_err(coupled_couette, _key, *DR25, "--background-pressure", "auto"), full=agree(_ref, _err),
          group="coupling")
for _key, _text, _ref, _err in (
        ("kappa_sph", "coupled-heat with the background pressure: SPH zone's kappa 5.70 +- 0.34", "5.70", 0.34),
        ("jump", "coupled-heat with the background pressure: interface jump +0.031 +- 0.008", "0.031", 0.008),
        ("flux_ratio", "coupled-heat with the background pressure: MD/SPH flux 1.063 +- 0.093", "1.063", 0.093)):
    claim(f"coupled_heat_background_{_key}", _text, with_err(coupled_heat_background, _key),
          full=agree(_ref, _err), group="coupling")



# --------------------------------------------------------------------------- the SPH zone's excess eta
@functools.lru_cache(maxsize=None)
def zone_column(mode: str, noise_u: float = 0.0, noise_kT: float = 0.0, noise_rho: float = 0.0,
                background_pressure: float = 0.0) -> dict:
    """``python examples/sph_zone_column.py`` with these settings (:mod:`coupling.zone_column`,
    8 x 60 samples after 1500 steps; about 40 s; full mode only)."""
    from coupling.zone_column import ZoneColumn, run_zone_column

    return run_zone_column(ZoneColumn(noise_u=noise_u, noise_kT=noise_kT, noise_rho=noise_rho,
                                      background_pressure=background_pressure))


@functools.lru_cache(maxsize=None)
def coupled_split(mode: str, background: str = "0", shifting: float = 0.0, dr: float | None = None,
                  md_height: float | None = None) -> dict:
    """``python examples/sph_zone_column.py --coupled 12500 --equilibrate 2500 [--background-pressure auto]
    [--shifting P_S] [--dr DR] [--md-height H]`` (the coupled Couette demo's channel over t = 200-1000; about
    80 s on an idle core, 5 min loaded; full mode only)."""
    from coupling.zone_column import split_coupled

    return split_coupled(edge_force(), background if background == "auto" else float(background), 12500, 2500, 5, 8,
                         shifting, None, dr, md_height)


#: README rows of the SPH-zone column: name, settings, text, eta and its pressure pairs' share (+- SE).
ZONE_COLUMN_ROWS = (
    ("rest", {}, "ghosts at rest", "1.311", 0.012, "0.002", 0.012),
    ("md_noise", {"noise_u": 0.12, "noise_kT": 0.13, "noise_rho": 0.033}, "the coupled run's noise",
     "1.353", 0.015, "0.024", 0.016),
    ("noise", {"noise_u": 0.2}, "velocity noise 0.2", "1.387", 0.018, "0.044", 0.018),
    ("noise_background", {"noise_u": 0.2, "background_pressure": 5.0}, "velocity noise 0.2, P_b = 5",
     "1.372", 0.011, "0.097", 0.021))
#: README rows of the coupled Couette's split: background, text, eta and its pressure pairs' share (+- SE).
COUPLED_SPLIT_ROWS = (("0", "P_b = 0", "1.385", 0.008, "0.091", 0.010),
                      ("auto", "P_b = auto", "1.458", 0.009, "0.192", 0.009))
for _name, _kw, _text, _pair, _pair_err, _press, _press_err in ZONE_COLUMN_ROWS:
    claim(f"zone_column_{_name}_eta_pair", f"SPH zone column, {_text}: eta {_pair} +- {_pair_err}",
          functools.partial(lambda m, kw: Value(zone_column(m, **kw)["eta_pair"], zone_column(m, **kw)["eta_pair_err"]),
                            kw=_kw), full=agree(_pair, _pair_err), group="coupling")
    claim(f"zone_column_{_name}_eta_pressure",
          f"SPH zone column, {_text}: pressure pairs' share {_press} +- {_press_err}",
          functools.partial(lambda m, kw: Value(zone_column(m, **kw)["eta_pressure"],
                                                zone_column(m, **kw)["eta_pressure_err"]),
                            kw=_kw), full=agree(_press, _press_err), group="coupling")
#: README rows of the remedies measured (issue 13): options (shifting p_s, dr, MD height), text, eta and its
#: pressure pairs' share (+- SE).
REMEDY_SPLIT_ROWS = (
    ((5.0, None, None), "transport velocity p_s = 5", "1.399", 0.014, "0.097", 0.015),
    ((15.0, None, None), "transport velocity p_s = 15", "1.436", 0.008, "0.149", 0.007),
    ((50.0, None, None), "transport velocity p_s = 50", "1.512", 0.020, "0.251", 0.026),
    ((150.0, None, None), "transport velocity p_s = 150", "1.691", 0.014, "0.458", 0.022),
    ((0.0, None, 20.0), "MD height 20", "1.475", 0.018, "0.172", 0.021),
    ((0.0, 3.0, None), "dr = 3", "1.366", 0.010, "0.035", 0.009),
    ((0.0, 3.0, 20.0), "dr = 3, MD height 20", "1.334", 0.007, "0.030", 0.003),
    ((0.0, 4.0, 15.0), "dr = 4, MD height 15", "1.477", 0.008, "0.019", 0.009),
    ((0.0, 4.0, 20.0), "dr = 4, MD height 20", "1.454", 0.010, "0.033", 0.014))
for _opts, _text, _pair, _pair_err, _press, _press_err in REMEDY_SPLIT_ROWS:
    _tag = "_".join(f"{k}{v:g}" for k, v in zip(("shift", "dr", "h"), _opts) if v)
    for _key, _ref, _err, _what in (("eta_pair", _pair, _pair_err, "eta"),
                                    ("eta_pressure", _press, _press_err, "pressure pairs' share")):
        claim(f"coupled_split_{_tag}_{_key}", f"coupled Couette SPH zone, {_text}: {_what} {_ref} +- {_err}",
              with_err(coupled_split, _key, "0", *_opts), full=agree(_ref, _err), group="coupling")
# a linear shear on the sampled arrangements (the viscous pairs' share without the flow's own velocities)
for _opts, _text, _ref, _err in (((0.0, 3.0, 20.0), "dr = 3, MD height 20", "1.3146", 0.0007),
                                 ((0.0, 4.0, 20.0), "dr = 4, MD height 20", "1.3332", 0.0004)):
    claim(f"coupled_split_dr{_opts[1]:g}_h{_opts[2]:g}_eta_linear",
          f"coupled Couette SPH zone, {_text}: a linear shear on its arrangements carries eta {_ref} +- {_err}",
          with_err(coupled_split, "eta_linear", "0", *_opts), full=agree(_ref, _err), group="coupling")
for _bg, _text, _pair, _pair_err, _press, _press_err in COUPLED_SPLIT_ROWS:
    for _key, _ref, _err, _what in (("eta_pair", _pair, _pair_err, "eta"),
                                    ("eta_pressure", _press, _press_err, "pressure pairs' share")):
        claim(f"coupled_split{'_background' if _bg != '0' else ''}_{_key}", f"coupled Couette SPH zone, {_text}: "
              f"{_what} {_ref} +- {_err}",
              with_err(coupled_split, _key, _bg), full=agree(_ref, _err), group="coupling")
def linear_shear_disordered(mode: str, disorder: float) -> Value:
    """``python examples/sph_zone_column.py --static DISORDER`` (20 displaced sets; full mode only, as the
    column's claims, so that the CI's quick run compiles no zone)."""
    from coupling.zone_column import linear_shear_eta

    return Value(*linear_shear_eta(disorder, 20))


for _d, _ref, _err in ((0.1, "1.292", 0.008), (0.2, "1.264", 0.015)):
    claim(f"zone_column_static_{_d:g}",
          f"pair viscosity of a linear shear on sets displaced by {_d:g}: {_ref} +- {_err}",
          functools.partial(linear_shear_disordered, disorder=_d), full=agree(_ref, _err), group="coupling")
claim("zone_column_reynolds", "Reynolds stress of the stirred particles: below 0.001 (velocity noise 0.2)",
      lambda m: Value(zone_column(m, noise_u=0.2)["eta_total"] - zone_column(m, noise_u=0.2)["eta_pair"]),
      full=Within(-0.001, 0.001), group="coupling")
for _key, _ref in (("ux", "0.11"), ("uy", "0.14"), ("rho", "0.033"), ("kT", "0.13")):
    claim(f"coupled_split_ghost_sd_{_key}", f"the coupled run's ghosts: sd {_ref} ({_key})",
          functools.partial(lambda m, k: Value(coupled_split(m)[f"ghost_sd_{k}"]), k=_key), full=agree(_ref),
          group="coupling")
claim("zone_column_lattice_sum", "the pair viscosity's lattice sum on the zone's lattice: -3.2 %",
      tested="tests/test_zone_column.py::test_linear_shear_on_the_lattice_is_the_pair_forms_lattice_sum",
      group="coupling")

#: The start-ups' per-run scatter of the README (4 runs: 3 degrees of freedom) by the demo's options: the default
#: (dr = 3) 9.2-10.6 % over 4 runs, mean 9.60, scatter 0.64, standard error of the mean 0.32; at --dr 2.5 8.6-10.3 %,
#: mean 9.23, scatter 0.75, standard error 0.38.
STARTUP_SCATTER, STARTUP_DOF = {(): 0.64, DR25: 0.75}, 3


def _startup_single(mode: str, options: tuple = ()) -> Value:
    """Mean single-run start-up RMS in %.  Its error pools the runs' own scatter with the reference's
    (per run, 3 degrees of freedom): the quick mode's 2 runs alone give a scatter of one degree of
    freedom, which comes out below half the true one in 2 of 5 draws."""
    r = 100 * np.asarray(coupled_couette(mode, *options)["rms_single"])
    s2 = ((r.size - 1) * r.var(ddof=1) + STARTUP_DOF * STARTUP_SCATTER[options] ** 2) / (r.size - 1 + STARTUP_DOF)
    return Value(float(r.mean()), math.sqrt(s2 / r.size), " ".join(f"{x:.1f}" for x in r))


def _startup_ensemble(mode: str, key: str, options: tuple = ()) -> Value:
    """Ensemble (or bias) RMS in %; error: the run-to-run scatter of the single-run RMS over sqrt(runs)."""
    v = coupled_couette(mode, *options)
    r = 100 * np.asarray(v["rms_single"])
    return Value(100 * float(v[key]), float(r.std(ddof=1) / math.sqrt(r.size)))


claim("coupled_couette_startup_single", "start-up RMS 9.2-10.6 % per run",
      _startup_single, Agree(9.60, 0.32, 0.05), Agree(9.60, 0.32, 0.05), group="coupling")
claim("coupled_couette_startup_ensemble", "start-up RMS 6.0 % for 4 runs",
      lambda m: _startup_ensemble(m, "rms_ensemble"), agree("6.0"), group="coupling")
claim("coupled_couette_startup_bias", "start-up bias part 3.6 %",
      lambda m: _startup_ensemble(m, "rms_bias"), agree("3.6"), group="coupling")
claim("coupled_couette_dr25_startup_single", "with --dr 2.5: start-up RMS 8.6-10.3 % per run",
      functools.partial(_startup_single, options=DR25), full=Agree(9.23, 0.38, 0.05), group="coupling")
claim("coupled_couette_dr25_startup_ensemble", "with --dr 2.5: start-up RMS 5.6 % for 4 runs",
      lambda m: _startup_ensemble(m, "rms_ensemble", DR25), full=agree("5.6"), group="coupling")
claim("coupled_couette_dr25_startup_bias", "with --dr 2.5: start-up bias part 3.2 %",
      lambda m: _startup_ensemble(m, "rms_bias", DR25), full=agree("3.2"), group="coupling")


# --------------------------------------------------------------------------- Lyapunov
@functools.lru_cache(maxsize=None)
def lyapunov_md(mode: str, state: str):
    """``examples/lyapunov_md.py``'s N = 16 case (T = 200; quick T = 80); the fluid run also scans
    the offsets (1000 steps each, as the example)."""
    from hybrid.commands.lyapunov import MDCase, run_md_case
    from md.ode import STATES

    d = STATES[state]
    case = MDCase(label=f"{state}_16", n=16, rho=d["rho"], kT=d["kT"],
                  steps=40_000 if mode == "full" else 16_000, transient=2_000, equil=20_000)
    return run_md_case(case, scan_offsets=(state == "fluid"))


@functools.lru_cache(maxsize=None)
def lyapunov_sph(mode: str, case: str, dr: float):
    """``examples/lyapunov_sph.py``'s case (T = 200 at dr = 2.5, else 100; quick T = 40); the
    e16k1, dr = 2 run also scans the offsets (100 steps each, as the example)."""
    from hybrid.commands.lyapunov import SPH_CASES, SPHCase, run_sph_case

    internal, kinetic = SPH_CASES[case]
    dt = 0.1 if kinetic < internal else 0.05
    T = (200 if dr == 2.5 else 100) if mode == "full" else 40
    c = SPHCase(label=f"{case}_dr{dr:g}".replace(".", "p"), internal=internal, kinetic=kinetic, dr=dr, dt=dt,
                steps=int(round(T / dt)), transient=int(round(10 / dt)), renorm_every=int(round(0.2 / dt)))
    return run_sph_case(c, scan_offsets=(case == "e16k1" and dr == 2.0))


def _lambda1(res) -> Value:
    return Value(float(res.spectrum.exponents[0]), float(res.spectrum.errors[0]))


def _shape(res, q: float) -> Value:
    r"""lambda_i/lambda_1 at i = q f; error by the delta method on the per-interval exponents,
    the block error of :math:`(\lambda_i(t) - r\lambda_1(t))/\lambda_1` (their correlation kept)."""
    from hybrid.core.stats import block_average

    s = res.spectrum
    i = int(q * (s.exponents.size // 2)) - 1
    r = s.exponents[i] / s.exponents[0]
    dev = (s.local[:, i] - r * s.local[:, 0]) / s.exponents[0]
    return Value(float(r), block_average(dev, s.params.min_blocks).err)


def _offset_end(scan, which: int) -> Value:
    """log10 of the lower (0) or upper (1) end of the offset-independent window."""
    lo, hi = scan.window
    return Value(math.log10(scan.window[which]), 0.0, f"window [{lo:.0e}, {hi:.0e}]")


claim("lyapunov_md_fluid", "MD fluid N = 16: lambda_1 = 3.45(7)", lambda m: _lambda1(lyapunov_md(m, "fluid")),
      agree("3.45", 0.07), agree("3.45", 0.07), group="lyapunov")
claim("lyapunov_md_solid", "MD solid N = 16: lambda_1 = 1.15(6)", lambda m: _lambda1(lyapunov_md(m, "solid")),
      agree("1.15", 0.06), agree("1.15", 0.06), group="lyapunov")
for _state, _refs in (("fluid", ("0.82", "0.62", "0.37")), ("solid", ("0.68", "0.36", "0.15"))):
    for _q, _ref in zip((0.25, 0.5, 0.75), _refs):
        claim(f"lyapunov_md_{_state}_shape_{int(_q * 4)}of4", f"MD {_state}: lambda/lambda_1 = {_ref} at i/f = {int(_q * 4)}/4",
              functools.partial(lambda m, s, q: _shape(lyapunov_md(m, s), q), s=_state, q=_q),
              agree(_ref), agree(_ref), group="lyapunov")
for _which, _ref in ((0, "-9"), (1, "-5")):
    claim(f"lyapunov_md_offset_{'low' if _which == 0 else 'high'}",
          f"MD offset window 1e-9..1e-5: {'lower' if _which == 0 else 'upper'} end 1e{_ref}",
          functools.partial(lambda m, w: _offset_end(lyapunov_md(m, "fluid").scan, w), w=_which),
          Agree(float(_ref)), Agree(float(_ref)), group="lyapunov")
for _case, _refs in (("e16k1", ("0.48", "0.37", "0.27")), ("e1k16", ("0.19", "0.12", "0.10"))):
    for _dr, _ref in zip((2.0, 2.5, 3.0), _refs):
        claim(f"lyapunov_sph_{_case}_dr{_dr:g}".replace(".", "p"), f"SPH {_case}, dr = {_dr:g}: lambda_1 = {_ref}",
              functools.partial(lambda m, c, d: _lambda1(lyapunov_sph(m, c, d)), c=_case, d=_dr),
              agree(_ref), agree(_ref), group="lyapunov")
for _q, _ref in zip((0.25, 0.5, 0.75), ("0.68", "0.25", "0.06")):
    claim(f"lyapunov_sph_shape_{int(_q * 4)}of4", f"SPH e16k1 dr 2.5: lambda/lambda_1 = {_ref} at i/f = {int(_q * 4)}/4",
          functools.partial(lambda m, q: _shape(lyapunov_sph(m, "e16k1", 2.5), q), q=_q),
          agree(_ref), agree(_ref), group="lyapunov")
for _which, _ref in ((0, "-11"), (1, "-3")):
    claim(f"lyapunov_sph_offset_{'low' if _which == 0 else 'high'}",
          f"SPH offset window 1e-11..1e-3: {'lower' if _which == 0 else 'upper'} end 1e{_ref}",
          functools.partial(lambda m, w: _offset_end(lyapunov_sph(m, "e16k1", 2.0).scan, w), w=_which),
          Agree(float(_ref)), Agree(float(_ref)), group="lyapunov")
claim("lyapunov_md_pairs_total", "MD pairs sum to zero, total -1e-4 (RK4 phase-volume error)",
      tested="tests/test_lyapunov.py::test_hamiltonian_md_conjugate_pairing", group="lyapunov")


# --------------------------------------------------------------------------- the SPH gas's zero exponents
@functools.lru_cache(maxsize=None)
def lyapunov_zeros(mode: str) -> dict:
    """``examples/lyapunov_sph_zeros.py``: tangent spectra of the E_int/K = 16 gas at dr = 2.5, T = 4000."""
    from sph.ode import zero_exponents

    return zero_exponents(T=4000.0).summary()


claim("lyapunov_sph_zero_count", "SPH gas: 22 of 80 exponents within 3 SE of zero (T = 4000)",
      lambda m: Value(float(lyapunov_zeros(m)["count"])), full=Agree(22.0), group="lyapunov")
claim("lyapunov_sph_zero_block", "SPH gas: the zeros are exactly ranks 30-51",
      lambda m: Value(float(lyapunov_zeros(m)["zero_set_is_block"])), full=Flag(True), group="lyapunov")
claim("lyapunov_sph_smallest_nonzero", "SPH gas: smallest non-zero |lambda| = 0.0094 +- 0.0018",
      with_err(lyapunov_zeros, "smallest_nonzero"),
      full=agree("0.0094", 0.0018), group="lyapunov")
claim("lyapunov_sph_gap", "SPH gas: gap ratio 4.1 +- 0.8",
      with_err(lyapunov_zeros, "gap"), full=agree("4.1", 0.8),
      group="lyapunov")


# --------------------------------------------------------------------------- pulse reflection
@functools.lru_cache(maxsize=None)
def pulse(mode: str) -> dict:
    """``python examples/coupled_pulse.py --runs 6 --attenuation-runs 2 --seed S`` for S = 101, 107, 113, 119,
    merged (``--merge``): lambda = 2, 4, 8 dr (dr = 2.5), 24 seeds x 2 antithetic pairs."""
    from coupling.pulse import merge, pulse_reflection

    res = merge([pulse_reflection([5.0, 10.0, 20.0], runs=6, seed=s, launches=2, attenuation_runs=2)
                 for s in (101, 107, 113, 119)])
    return {row["lam"]: row for row in res["rows"]}


def _reflected(mode: str, lam: float) -> Value:
    row = pulse(mode)[lam]
    return Value(row["R"], 2.0 * abs(row["r_rel"]) * row["r_rel_se"])


for _lam, _ref, _err in ((5.0, "0.081", 0.009), (10.0, "0.074", 0.008), (20.0, "0.031", 0.003)):
    claim(f"pulse_reflection_{int(_lam / 2.5)}dr", f"pulse: reflected energy {_ref} +- {_err} (lambda = {int(_lam / 2.5)} dr)",
          functools.partial(_reflected, lam=_lam), full=agree(_ref, _err), group="coupling")


# --------------------------------------------------------------------------- cohesive MD and solid data
claim("holian_lj_constants", "Holian-Ravelo spline: A = -(24192/3211)/r_s^2, B = (387072/61009)/r_s^3, C2 at r_s",
      tested="tests/test_md_potentials.py::test_holian_constants_closed_form", group="md")
claim("cohesive_lammps", "LJ and the spline: forces, energy, virial equal LAMMPS's to 1e-10",
      tested="tests/test_lammps_cohesive.py", group="lammps")
claim("grip_ledger", "grip work = dK + dU + heat to 5.5e-7 of the work at dt = 5e-4",
      tested="tests/test_md_loading.py::test_grip_work_closes_the_energy_ledger", group="md")
claim("solid_kT0_spline", "spline at kT = 0: a = 2^(1/6), C11 = 3 C12 = 3 C66, gamma = eps/a",
      tested="tests/test_solid_props.py::test_spline_constants_nearest_neighbour_formulas", group="solid")


@functools.lru_cache(maxsize=None)
def solid(mode: str, kT: float, potential: str = "holian-lj") -> dict:
    """``hybrid solid props --potential P --kT T --steps 100000`` (N = 400; kT = 0: lattice sums)."""
    from hybrid.solid import SolidParams, compute_props

    return compute_props(SolidParams(potential=potential, kT=kT, steps=100_000 if kT > 0 else 40_000))


def _solid_value(mode: str, kT: float, key: str, potential: str = "holian-lj") -> Value:
    d = solid(mode, kT, potential)
    return Value(d[key], d.get(key + "_err", 0.0))


for _kT, _refs in ((0.0, {"C11": ("74.235", 0), "c_R": ("4.777", 0), "gamma": ("0.8909", 0)}),
                   (0.01, {"C11": ("72.74", 0.03), "C12": ("24.14", 0.03), "C66": ("24.287", 0.007),
                           "gamma": ("0.8900", 0.0003)}),
                   (0.1, {"C11": ("59.1", 0.3), "C12": ("18.3", 0.3), "C66": ("20.23", 0.07),
                          "gamma": ("0.889", 0.003)})):
    for _key, (_ref, _err) in _refs.items():
        _rule = agree(_ref, _err)
        claim(f"solid_spline_kT{_kT:g}_{_key}".replace(".", "p"), f"holian-lj crystal, kT = {_kT:g}: {_key} = {_ref}",
              functools.partial(_solid_value, kT=_kT, key=_key), full=_rule,
              quick=_rule if _kT == 0 else None, group="solid")
for _key, _ref in (("C11", "83.499"), ("c_R", "5.025"), ("gamma", "1.0177")):
    claim(f"solid_lj_kT0_{_key}", f"LJ (r_c 2.5) crystal, kT = 0: {_key} = {_ref}",
          functools.partial(_solid_value, kT=0.0, key=_key, potential="lj"), full=agree(_ref), quick=agree(_ref),
          group="solid")
claim("solid_eos_isentropic_kT0p1", "Mie-Grueneisen: rho (dP/drho)_s = (C11_S + C12_S)/2 within 1% (kT = 0.1)",
      lambda m: Value(abs(solid(m, 0.1)["K_S_rel_diff"])), full=Within(0.0, 0.01), group="solid")
claim("sph_history_rk4", "stress law with history: RK4 error 4.9e-7 at dt = tau/10, order 4.1",
      tested="tests/test_sph_material.py::test_rk4_integrates_the_history_to_the_analytic_solution", group="sph")
claim("coupled_one_engine", "coupled SPH zone = SPHSystem right-hand side to 1e-13",
      tested="tests/test_coupling_engine.py::test_zone_rhs_is_the_engine_rhs_with_gravity_and_background_pressure",
      group="coupling")


# --------------------------------------------------------------------------- full-MD crack
@functools.lru_cache(maxsize=None)
def crack(mode: str) -> dict:
    """``hybrid demo crack --quasistatic`` with its defaults (h = 40, L = 160, 4 seeds; ~25 min busy), the
    strip on the kT = 0.01 crystal of :func:`solid` (as ``--solid`` of its file)."""
    from hybrid.crack import CrackParams, run_crack

    return run_crack(CrackParams(), quasistatic_bound=True, solid=solid(mode, 0.01))["summary"]


claim("crack_eps_init", "crack: initiation strain 0.03988 +- 0.00017 (4 seeds)",
      with_err(crack, "eps_init"), full=agree("0.03988", 0.00017),
      group="crack")
claim("crack_atoms", "crack: the default strip holds 6248 atoms on the run's-kT lattice",
      lambda m: Value(float(crack(m)["n_atoms"])), full=Within(6248, 6248), group="crack")
claim("crack_eps_griffith", "crack: Griffith strain of the kT = 0 constants 0.0346",
      lambda m: Value(crack(m)["eps_griffith_kT0"]), full=agree("0.0346"), group="crack")
claim("crack_eps_griffith_run", "crack: the demo's Griffith strain, of the run's kT = 0.01 constants, 0.03496 +- 0.00001",
      lambda m: Value(crack(m)["eps_griffith"], crack(m)["eps_griffith_err"]), full=agree("0.03496", 0.000014),
      group="crack")
#: The default strip's lattice-trapping bound eps_+ (``--quasistatic``) and its bisection's half-width.
EPS_PLUS = ("0.03755", 0.00004)
claim("crack_eps_plus", f"crack: lattice-trapping bound eps_+ = {EPS_PLUS[0]} +- {EPS_PLUS[1]:.5f} (rigid grips, bisected)",
      lambda m: Value(crack(m)["eps_plus"]), full=agree(*EPS_PLUS), group="crack")
claim("crack_eps_advance", "crack: first advance (one spacing) at grip strain 0.03872 +- 0.00017",
      with_err(crack, "eps_advance"), full=agree("0.03872", 0.00017), group="crack")
claim("crack_eps_zero_stress", "crack: zero grip stress at grip strain 0 within 3 SE (the run's-kT lattice: -2.7 SE)",
      lambda m: Value(crack(m)["eps_zero_stress"] / crack(m)["eps_zero_stress_err"]), full=Within(-3.0, 3.0),
      group="crack")
claim("crack_rest_stress", "crack: the strip on the run's-kT lattice starts unstressed (tiny strip, kT = 0.01)",
      tested="tests/test_crack.py::test_strip_on_the_run_kT_lattice_starts_unstressed", group="crack")
claim("crack_quasistatic_rigid_grips", "crack: --quasistatic moves the grips rigidly, as the dynamic run",
      tested="tests/test_crack.py::test_quasistatic_grips_move_rigidly_as_the_dynamic_grips", group="crack")
claim("crack_first_advance", "crack: eps_advance is the last crossing of one spacing before initiation",
      tested="tests/test_crack.py::test_first_advance_is_the_last_crossing_of_one_spacing_before_initiation",
      group="crack")
claim("crack_release_rate_gamma", "crack: release_rate's cost of the cut is the slab's 2 gamma (tiny strip)",
      tested="tests/test_crack.py::test_release_rate_books_the_surface_energy_of_the_cut", group="crack")


#: The hold ladder of the tiny strip (README, "What the demo compares"): held strains, initiated seeds of 4,
#: mean wait in the hold and its error (None: trapped in every seed).
HOLDS = ((0.054, 0, None), (0.056, 0, None), (0.057, 4, ("20.9", 5.9)), (0.058, 4, ("11.1", 1.5)),
         (0.060, 4, ("5.2", 0.23)))


@functools.lru_cache(maxsize=None)
def crack_hold(mode: str, hold: float) -> dict:
    """The tiny strip (h = 20, L = 60, a0 = 20) at kT = 0.01, its crystal from a short ``hybrid solid props``
    (n = 100, 2000 steps, as the tests'), ramped at 1e-3 (samples every 0.25) to ``hold`` and held 100
    time units, 4 seeds (~1 min busy each); with its kT = 0 eps_+ (``--qs-step 0.001 --qs-tol 1e-4``)."""
    from hybrid.crack import CrackParams, run_crack

    p = CrackParams(height=20.0, length=60.0, crack_length=20.0, strain_rate=1e-3, sample_time=0.25, hold_at=hold,
                    hold_time=100.0, seeds=4, qs_step=0.001, qs_tol=1e-4)
    return run_crack(p, quasistatic_bound=hold == HOLDS[0][0], solid=tiny_crystal(mode))["summary"]


@functools.lru_cache(maxsize=None)
def tiny_crystal(mode: str) -> dict:
    """The crystal at kT = 0.01 of the tiny strip's claims and the default strip's holds: ``hybrid solid
    props --n 100 --steps 2000 --equil 500`` (the tests' short run; a few seconds)."""
    from hybrid.solid import SolidParams, compute_props

    return compute_props(SolidParams(kT=0.01, n=100, steps=2000, equil=500))


def crack_tiny_rest(mode: str, lattice: str) -> Value:
    """The tiny strip's grip stress at rest at kT = 0.01 (``hybrid.crack.rest_stress``, seed 0, 5 time units
    of thermalisation, 40 sampled; as tests/test_crack.py) on the ``run`` (kT = 0.01) or ``cold`` lattice."""
    from hybrid.crack import CrackParams, build_strip, lattice as run_lattice, material, rest_stress

    p = CrackParams(height=20.0, length=60.0, crack_length=20.0, seeds=1, therm_time=5.0)
    a = run_lattice(tiny_crystal(mode)) if lattice == "run" else material(p)["a"]
    r = rest_stress(p, build_strip(p, a), 0, 40.0)
    return Value(r["mean"], r["err"])


claim("crack_tiny_lattice", "crack, tiny strip: the kT = 0.01 lattice constant 1.123476 +- 0.000015 (tests' crystal)",
      lambda m: Value(tiny_crystal(m)["a"], tiny_crystal(m)["a_err"]), full=agree("1.123476", 0.000015),
      group="crack")
claim("crack_tiny_rest_run", "crack, tiny strip at rest, kT = 0.01 lattice: grip stress 0.011 +- 0.012",
      lambda m: crack_tiny_rest(m, "run"), full=agree("0.011", 0.012), group="crack")
claim("crack_tiny_rest_cold", "crack, tiny strip at rest, kT = 0 lattice: grip stress -0.045 +- 0.012",
      lambda m: crack_tiny_rest(m, "cold"), full=agree("-0.045", 0.012), group="crack")
claim("crack_tiny_eps_plus", "crack, tiny strip: eps_+ = 0.05657 (kT = 0, bisected to 1e-4), eps_G 0.04949 (kT = 0.01)",
      lambda m: Value(crack_hold(m, HOLDS[0][0])["eps_plus"]), full=agree("0.05657", 0.00007), group="crack")
for _h, _k, _t in HOLDS:
    claim(f"crack_tiny_hold_{_h:g}", f"crack, tiny strip held at {_h:g} + 0.00025 for 100: initiated in {_k} of 4 seeds",
          lambda m, _h=_h: Value(float(sum(crack_hold(m, _h)["init_in_hold"]))), full=Within(_k, _k), group="crack")
    if _t is not None:
        claim(f"crack_tiny_hold_{_h:g}_wait", f"crack, tiny strip held at {_h:g} + 0.00025: initiation after "
              f"{_t[0]} +- {_t[1]}", lambda m, _h=_h: Value(crack_hold(m, _h)["t_in_hold_mean"],
                                                            crack_hold(m, _h)["t_in_hold_err"]),
              full=agree(*_t), group="crack")


#: The default strip's holds: held strain (+ 0.00025), initiated seeds of 4, mean wait and its error.
DEFAULT_HOLDS = ((0.0373, 1, None), (0.0378, 4, ("12.5", 1.6)))


@functools.lru_cache(maxsize=None)
def crack_default_hold(mode: str, hold: float) -> dict:
    """The default strip (h = 40, L = 160, a0 = 40) at kT = 0.01 on :func:`tiny_crystal`'s lattice, ramped at
    1e-3 (samples every 0.25) to ``hold`` and held 100 time units, 4 seeds (~5.5 min busy)."""
    from hybrid.crack import CrackParams, run_crack

    p = CrackParams(strain_rate=1e-3, sample_time=0.25, hold_at=hold, hold_time=100.0, seeds=4)
    return run_crack(p, solid=tiny_crystal(mode))["summary"]


for _h, _k, _t in DEFAULT_HOLDS:
    claim(f"crack_default_hold_{_h:g}", f"crack, default strip held at {_h:g} + 0.00025 for 100: initiated in "
          f"{_k} of 4 seeds", lambda m, _h=_h: Value(float(sum(crack_default_hold(m, _h)["init_in_hold"]))),
          full=Within(_k, _k), group="crack")
    if _t is not None:
        claim(f"crack_default_hold_{_h:g}_wait", f"crack, default strip held at {_h:g} + 0.00025: initiation after "
              f"{_t[0]} +- {_t[1]}", lambda m, _h=_h: Value(crack_default_hold(m, _h)["t_in_hold_mean"],
                                                            crack_default_hold(m, _h)["t_in_hold_err"]),
              full=agree(*_t), group="crack")


@functools.lru_cache(maxsize=None)
def crack_rates(mode: str) -> dict:
    """The default strip's 4 seeds at rates 2e-4, 1e-4, 5e-5, 2.5e-5, stopped past initiation
    (``examples/crack_initiation_rate.py``; ~35 min busy)."""
    from hybrid.crack import CrackParams
    from hybrid.crack_rate import run_rates

    return run_rates(CrackParams(), (2e-4, 1e-4, 5e-5, 2.5e-5), solid=solid(mode, 0.01))


@functools.lru_cache(maxsize=None)
def crack_rates_kT0(mode: str) -> dict:
    """The same at kT = 0, one seed (deterministic; ~8 min busy)."""
    from hybrid.crack import CrackParams
    from hybrid.crack_rate import run_rates

    return run_rates(CrackParams(kT=0.0, seeds=1), (2e-4, 1e-4, 5e-5))


def _at_rate(key: str, i: int, source=crack_rates):
    return lambda m: Value(source(m)["mean"][key][i], source(m)["err"][key][i])


def _rate_to_0(key: str, law: str, source=crack_rates):
    return lambda m: Value(source(m)["fits"][law][key]["eps_0"], source(m)["fits"][law][key]["eps_0_err"])


for _key, _values, _limits in (("eps_advance", ("0.03842", "0.03801", "0.03786"), ("0.03745", "0.03765")),
                               ("eps_init", ("0.03950", "0.03870", "0.03820"), ("0.03734", "0.03780"))):
    for _i, (_rate, _v) in enumerate(zip(("2e-4", "1e-4", "5e-5"), _values)):
        claim(f"crack_kT0_rate_{_rate}_{_key}", f"crack, kT = 0, rate {_rate}: {_key} {_v}",
              lambda m, _k=_key, _i=_i: Value(crack_rates_kT0(m)["mean"][_k][_i]), full=agree(_v), group="crack")
    for _law, _v in zip(("saddle-node", "linear"), _limits):
        claim(f"crack_kT0_rate0_{_law}_{_key}", f"crack, kT = 0: {_key} at rate -> 0 ({_law}) {_v}",
              lambda m, _k=_key, _l=_law: Value(crack_rates_kT0(m)["fits"][_l][_k]["eps_0"]), full=agree(_v),
              group="crack")
claim("crack_kT0_zero_stress", "crack, kT = 0: zero grip stress at -0.00006 (the parabola's bias)",
      lambda m: Value(float(np.mean(crack_rates_kT0(m)["mean"]["eps_zero_stress"]))), full=agree("-0.00006"),
      group="crack")


for _i, _rate, _adv, _init in ((1, "1e-4", ("0.03831", 0.00004), ("0.03903", 0.00010)),
                               (2, "5e-5", ("0.03786", 0.00003), ("0.03838", 0.00004)),
                               (3, "2.5e-5", ("0.03763", 0.00003), ("0.03801", 0.00003))):
    claim(f"crack_rate_{_rate}_eps_advance", f"crack, rate {_rate}: eps_advance {_adv[0]} +- {_adv[1]}",
          _at_rate("eps_advance", _i), full=agree(*_adv), group="crack")
    claim(f"crack_rate_{_rate}_eps_init", f"crack, rate {_rate}: eps_init {_init[0]} +- {_init[1]}",
          _at_rate("eps_init", _i), full=agree(*_init), group="crack")
for _key, _law, _v in (("eps_init", "saddle-node", ("0.03738", 0.00006)), ("eps_advance", "saddle-node", ("0.03719", 0.00005)),
                       ("eps_init", "linear", ("0.03775", 0.00004)), ("eps_advance", "linear", ("0.03744", 0.00004))):
    claim(f"crack_rate0_{_law}_{_key}", f"crack: {_key} at rate -> 0 ({_law}, 4 rates) {_v[0]} +- {_v[1]}",
          _rate_to_0(_key, _law), full=agree(*_v), group="crack")
for _i, _rate, _v in ((1, "1e-4", ("-0.00025", 0.00007)), (2, "5e-5", ("-0.00017", 0.00007)),
                      (3, "2.5e-5", ("-0.00009", 0.00003))):
    claim(f"crack_rate_{_rate}_zero_stress", f"crack, rate {_rate}: eps_zero_stress {_v[0]} +- {_v[1]}",
          _at_rate("eps_zero_stress", _i), full=agree(*_v), group="crack")
claim("crack_rate0_delay", "crack: eps_init's fixed delay (linear law, 4 rates) 11.7 +- 0.8 time units",
      lambda m: Value(crack_rates(m)["fits"]["linear"]["eps_init"]["tau"],
                      crack_rates(m)["fits"]["linear"]["eps_init"]["tau_err"]), full=agree("11.7", 0.8), group="crack")
claim("crack_rate0_zero_stress", "crack: zero grip stress at -0.00020 +- 0.00004 (16 seeds, kT = 0.01; the ramps')",
      lambda m: Value(float(np.mean(crack_rates(m)["seeds"]["eps_zero_stress"])),
                      float(np.std(crack_rates(m)["seeds"]["eps_zero_stress"], ddof=1) / 4)),
      full=agree("-0.00020", 0.00004), group="crack")
claim("crack_rate0_zero_stress_limit", "crack: zero grip stress at rate -> 0 (linear law) -0.00006 +- 0.00003, "
      "the kT = 0 parabola's bias: the strip starts unstressed",
      _rate_to_0("eps_zero_stress", "linear"), full=agree("-0.00006", 0.00003), group="crack")
claim("crack_rate0_brackets_eps_plus", f"crack: eps_+ ({EPS_PLUS[0]}) lies between the two laws' rate -> 0 eps_init, "
      "at 0.47 of the way from the saddle-node's 0.03738 to the linear 0.03775",
      lambda m: Value((float(EPS_PLUS[0]) - crack_rates(m)["fits"]["saddle-node"]["eps_init"]["eps_0"])
                      / (crack_rates(m)["fits"]["linear"]["eps_init"]["eps_0"]
                         - crack_rates(m)["fits"]["saddle-node"]["eps_init"]["eps_0"])),
      full=Within(0.0, 1.0), group="crack")


@functools.lru_cache(maxsize=None)
def crack_release(mode: str, length: float = 160.0, crack_length: float = 40.0) -> dict:
    """``hybrid.crack.release_rate`` of the default strip (or another length and seed crack; ~4 min)."""
    from hybrid.crack import CrackParams, material, release_rate

    p = CrackParams(length=length, crack_length=crack_length)
    return release_rate(p, material(p))


@functools.lru_cache(maxsize=None)
def crack_release_small(mode: str) -> dict:
    """``release_rate`` of the default strip at small strains (0.1 and 0.3 eps_G: linear elasticity)."""
    from hybrid.crack import CrackParams, material, release_rate

    p = CrackParams()
    return release_rate(p, material(p), fractions=(0.1, 0.3))


claim("crack_release_eps_G", "crack: the default strip's own Griffith strain 0.03727 (release_rate, kT = 0)",
      lambda m: Value(crack_release(m)["eps_G"]), full=agree("0.03727"), group="crack")
def _k_over_strip(r: dict) -> Value:
    """k of ``release_rate`` over the long strip's C11 h / 2 (kT = 0 C11, the default h)."""
    from hybrid.crack import CrackParams, material

    p = CrackParams()
    return Value(r["k"] / (0.5 * material(p)["C11"] * p.height))


claim("crack_release_k", "crack: the default strip releases k = 0.807 C11 h / 2 near eps_G",
      lambda m: _k_over_strip(crack_release(m)), full=agree("0.807"), group="crack")
claim("crack_release_gamma", "crack: the cut costs 2 gamma with gamma = 0.832 near eps_G",
      lambda m: Value(crack_release(m)["gamma"]), full=agree("0.832"), group="crack")
claim("crack_release_small_k", "crack: at 0.1-0.3 eps_G the default strip releases k = 0.989 C11 h / 2",
      lambda m: _k_over_strip(crack_release_small(m)), full=agree("0.989"), group="crack")
claim("crack_release_small_gamma", "crack: at 0.1-0.3 eps_G the cut costs 2 gamma, gamma = 0.8905 (slab 0.8909)",
      lambda m: Value(crack_release_small(m)["gamma"]), full=agree("0.8905"), group="crack")
claim("crack_release_small_eps_G", "crack: the linear-elastic sqrt(2 gamma / k) of the default strip 0.03484",
      lambda m: Value(crack_release_small(m)["eps_G"]), full=agree("0.03484"), group="crack")
for _name, _geom, _eps in (("a80", (200.0, 80.0), "0.03727"), ("L240", (240.0, 40.0), "0.03726")):
    claim(f"crack_release_{_name}", f"crack: L, a0 = {_geom}: the strip's Griffith strain {_eps}",
          lambda m, _g=_geom: Value(crack_release(m, *_g)["eps_G"]), full=agree(_eps), group="crack")
    claim(f"crack_release_{_name}_k", f"crack: L, a0 = {_geom}: k = 0.807 C11 h / 2 near eps_G",
          lambda m, _g=_geom: _k_over_strip(crack_release(m, *_g)), full=agree("0.807"), group="crack")
    claim(f"crack_release_{_name}_gamma", f"crack: L, a0 = {_geom}: gamma = 0.832 near eps_G",
          lambda m, _g=_geom: Value(crack_release(m, *_g)["gamma"]), full=agree("0.832"), group="crack")


def _grip_geometry(mode: str) -> dict:
    """g0 (the gap of the grips' centroids), h_inner (of their inner rows) of the default strip and h = 20's."""
    from hybrid.crack import CrackParams, _gap, build_strip, material

    out = {}
    for h in (40.0, 20.0):
        p = CrackParams(height=h, length=4 * h, crack_length=h)
        s = build_strip(p, material(p)["a"])
        g0, inner = _gap(s.x, s), s.x[s.top, 1].min() - s.x[s.bottom, 1].max()
        out[h] = {"g0": g0, "inner": inner, "ratio": g0 / inner, "h_eff": g0 ** 2 / inner}
    return out


for _key, _h, _v in (("g0", 40.0, "38.88"), ("inner", 40.0, "35.97"), ("ratio", 40.0, "1.081"),
                     ("ratio", 20.0, "1.20"), ("h_eff", 40.0, "42.04")):
    claim(f"crack_grips_{_key}_h{_h:g}", f"crack, h = {_h:g}: rigid grips' {_key} = {_v}",
          lambda m, _k=_key, _h=_h: Value(_grip_geometry(m)[_h][_k]), full=agree(_v), group="crack")


claim("crack_speed", "crack: speed 0.2110 +- 0.0026 c_R (kT = 0.01 c_R)",
      with_err(crack, "v_tip_over_cR"), full=agree("0.2110", 0.0026),
      group="crack")
claim("crack_small_strip", "crack: eps_G < eps_init < 2 eps_G (eps_G of the --solid kT = 0.01 constants)",
      tested="tests/test_crack.py::test_initiation_above_griffith_and_json", group="crack")
claim("crack_small_ledger", "crack: ledger residual below 1e-6 of W, integrator row ~ dt^2 (both engines)",
      tested="tests/test_crack.py::test_ledger_closes_to_round_off_with_the_integrator_error_booked_apart",
      group="crack")
claim("crack_lammps_integrator_row", "crack, --engine lammps with lepton: the native integrator row (table: ~2e-4)",
      tested="tests/test_crack.py::test_lammps_integrator_row_is_the_native_one", group="crack")
@functools.lru_cache(maxsize=None)
def crack_lammps_table_rows(mode: str) -> tuple[float, float]:
    """The tiny strip at kT = 0 in LAMMPS (``pair_style table``), 0.02 strain: the integrator row at
    dt = 0.004 and 0.002 (a few seconds)."""
    from hybrid.crack import CrackParams, build_strip, material, run_seed_lammps

    kw = dict(height=20.0, length=60.0, crack_length=20.0, seeds=1, strain_rate=1e-3, max_strain=0.02, kT=0.0)
    strip = build_strip(CrackParams(**kw), material(CrackParams(**kw))["a"])
    return tuple(run_seed_lammps(CrackParams(**kw, dt=dt), strip, 0)["integrator_rel"] for dt in (0.004, 0.002))


claim("crack_lammps_table_row", "crack, --engine lammps (table), tiny strip, kT = 0: integrator row 1.9e-4 of W",
      lambda m: Value(crack_lammps_table_rows(m)[0]), full=Within(1.5e-4, 2.5e-4), group="crack")
claim("crack_lammps_table_row_dt", "... the same at dt = 0.004 and 0.002 (the table's error, not Verlet's)",
      lambda m: Value(crack_lammps_table_rows(m)[0] / crack_lammps_table_rows(m)[1]), full=Within(0.95, 1.05),
      group="crack")
claim("crack_ledger_residual", "crack: ledger residual W - dK - dU - Q - delta_int below 1e-6 of W (1.3e-13)",
      lambda m: Value(crack(m)["ledger_rel"]), full=Within(0.0, 1e-6), group="crack")
claim("crack_integrator_row", "crack: the integrator's row delta_int 1.6e-4 of W at dt = 0.005",
      lambda m: Value(crack(m)["integrator_rel"]), full=Within(1.0e-4, 2.0e-4), group="crack")


def crack_griffith_kT(mode: str) -> Value:
    """eps_G of the default strip (h = 40) from the kT = 0.01 constants (``--solid``: C11, gamma)."""
    from hybrid.crack import CrackParams
    from hybrid.solid import griffith_strain

    d = solid(mode, 0.01)
    eps = griffith_strain(d["gamma"], d["C11"], CrackParams().height)
    return Value(eps, 0.5 * eps * math.hypot(d["gamma_err"] / d["gamma"], d["C11_err"] / d["C11"]))


claim("crack_eps_griffith_kT", "crack: Griffith strain from the kT = 0.01 C11 and gamma: 0.03496 +- 0.00001",
      crack_griffith_kT, full=agree("0.03496", 0.000014), group="crack")


@functools.lru_cache(maxsize=None)
def crack_lammps(mode: str) -> dict:
    """``hybrid demo crack --engine lammps`` with its defaults (4 seeds; ~10 min)."""
    from hybrid.crack import CrackParams, run_crack

    return run_crack(CrackParams(engine="lammps"), solid=solid(mode, 0.01))["summary"]


def _engines_apart(mode: str, key: str) -> float:
    """|native - LAMMPS| of ``key`` over their combined standard error (default strip)."""
    a, b = crack(mode), crack_lammps(mode)
    return abs(a[key] - b[key]) / math.hypot(a[key + "_err"], b[key + "_err"])


claim("crack_lammps_eps_init", "crack, --engine lammps: initiation strain 0.03966 +- 0.00010",
      with_err(crack_lammps, "eps_init"),
      full=agree("0.03966", 0.00010), group="crack")
claim("crack_lammps_speed", "crack, --engine lammps: speed 0.210 +- 0.004 c_R (kT = 0.01 c_R)",
      with_err(crack_lammps, "v_tip_over_cR"),
      full=agree("0.2104", 0.0035), group="crack")
claim("crack_lammps_residual", "crack, --engine lammps: ledger residual below 1e-6 of W (1.4e-13)",
      lambda m: Value(crack_lammps(m)["ledger_rel"]), full=Within(0.0, 1e-6), group="crack")
claim("crack_lammps_integrator_row_default", "crack, --engine lammps: integrator row 1.6e-4 of W",
      lambda m: Value(crack_lammps(m)["integrator_rel"]), full=Within(1.0e-4, 2.0e-4), group="crack")


claim("crack_engines_eps_init", "crack: native and LAMMPS initiation strains 1.1 combined SE apart (goal 3)",
      lambda m: Value(_engines_apart(m, "eps_init")), full=Within(0.0, 3.0), group="crack")
claim("crack_engines_speed", "crack: native and LAMMPS crack speeds 0.15 combined SE apart (goal 3)",
      lambda m: Value(_engines_apart(m, "v_tip_over_cR")), full=Within(0.0, 3.0), group="crack")


@functools.lru_cache(maxsize=None)
def crack_tiny(mode: str, engine: str = "native") -> dict:
    """The README's tiny strip (4 seeds, ~20 s native, ~35 s LAMMPS busy; one process) on the kT = 0.01
    crystal of :func:`tiny_crystal`."""
    from hybrid.crack import CrackParams, run_crack

    return run_crack(CrackParams(height=20.0, length=60.0, crack_length=20.0, strain_rate=1e-3, seeds=4,
                                 engine=engine), solid=tiny_crystal(mode))["summary"]


def crack_tiny_lammps(mode: str) -> dict:
    return crack_tiny(mode, "lammps")


claim("crack_tiny_eps", "crack, tiny strip, native: eps_init 0.06489 +- 0.00041",
      with_err(crack_tiny, "eps_init"), full=agree("0.06489", 0.00041), group="crack")
claim("crack_tiny_speed", "crack, tiny strip, native: v/c_R 0.185 +- 0.006 (kT = 0.01 c_R)",
      with_err(crack_tiny, "v_tip_over_cR"), full=agree("0.185", 0.006), group="crack")
claim("crack_tiny_zero_stress", "crack, tiny strip, native: zero grip stress at grip strain 0.00017 +- 0.00018",
      with_err(crack_tiny, "eps_zero_stress"), full=agree("0.00017", 0.00018), group="crack")
claim("crack_tiny_lammps_eps", "crack, tiny strip, --engine lammps: eps_init 0.06509 +- 0.00031",
      with_err(crack_tiny_lammps, "eps_init"),
      full=agree("0.06509", 0.00031), group="crack")
claim("crack_tiny_lammps_speed", "crack, tiny strip, --engine lammps: v/c_R 0.163 +- 0.014",
      with_err(crack_tiny_lammps, "v_tip_over_cR"),
      full=agree("0.163", 0.014), group="crack")
claim("crack_tiny_lammps_ledger", "crack, tiny strip, --engine lammps: integrator row 1.1e-4 of the work",
      lambda m: Value(crack_tiny_lammps(m)["integrator_rel"]), full=Within(0.0, 2e-4), group="crack")
claim("crack_tiny_lammps_residual", "crack, tiny strip, --engine lammps: ledger residual below 1e-6 of the work",
      lambda m: Value(crack_tiny_lammps(m)["ledger_rel"]), full=Within(0.0, 1e-6), group="crack")


# --------------------------------------------------------------------------- coupled crack
def _coupled_seeds(mode: str, seeds: int, **options) -> dict:
    """The coupled strip of ``CoupledCrackParams(CrackParams(height=100, seeds=8), **options)``, its seeds
    ``0 .. seeds - 1`` each kept to its end or stop (:func:`hybrid.coupled_crack.run_seeds_kept`), against the
    full strip of :func:`coupled_full` (:func:`hybrid.coupled_crack.compare_kept`)."""
    import hybrid.coupled_crack as cc
    from hybrid.crack import CrackParams

    cp = cc.CoupledCrackParams(CrackParams(height=100.0, seeds=8), **options)
    mat, strip_full, geo, _ = cc.prepare(cp, solid=coupled_crystal(mode))
    kept = cc.run_seeds_kept(cp, geo, range(seeds))
    return cc.compare_kept(cp, geo, kept, coupled_full(mode), mat, strip_full)


@functools.lru_cache(maxsize=None)
def coupled_crack(mode: str) -> dict:
    """The README's coupled-crack table, artificial stress 0.3 column: h = 100, the SPH solid at kT = 0.01
    (``hybrid solid props`` defaults, computed here), 8 coupled seeds against the full strip's 8 seeds run
    here (~30 min on one core; 8 seeds each so that the full strip's speed has a standard error below the
    issue's 2%: 1.3%, 2.7% with 4)."""
    return _coupled_seeds(mode, 8)


@functools.lru_cache(maxsize=None)
def coupled_crystal(mode: str) -> dict:
    """The crystal at kT = 0.01 of :func:`coupled_crack` (:func:`hybrid.crack.crystal`, computed once here)."""
    import hybrid.coupled_crack as cc
    from hybrid.crack import CrackParams

    return cc.prepare(cc.CoupledCrackParams(CrackParams(height=100.0, seeds=8)))[0]


@functools.lru_cache(maxsize=None)
def coupled_full(mode: str) -> dict:
    """The full strip of :func:`coupled_crack` on its crystal's lattice (h = 100, 8 seeds; ~9 min)."""
    import hybrid.coupled_crack as cc
    from hybrid.crack import CrackParams

    return cc.run_full(CrackParams(height=100.0, seeds=8), False, lambda msg: None, solid=coupled_crystal(mode))


@functools.lru_cache(maxsize=None)
def coupled_crack_cb(mode: str) -> dict:
    """:func:`coupled_crack` with the Cauchy-Born SPH solid (``--law cauchy-born``), seeds 0 and 1, against the
    same full strip (README: ``examples/coupled_crack_by_seed.py --law cauchy-born``; ~5 min)."""
    return _coupled_seeds(mode, 2, law="cauchy-born")


@functools.lru_cache(maxsize=None)
def coupled_crack_returned(mode: str) -> dict:
    """:func:`coupled_crack` with the artificial stress's share of a tension returned
    (``artificial_stress_share='returned'``, issue 17's fix; README, "The artificial stress's share returned"),
    8 seeds against the same full strip (~20 min on one core)."""
    return _coupled_seeds(mode, 8, artificial_stress_share="returned")


@functools.lru_cache(maxsize=None)
def coupled_crack_cb_returned(mode: str) -> dict:
    """:func:`coupled_crack` with the Cauchy-Born SPH and the artificial stress's share returned (README, "The
    free strip's extra stiffness located"), 8 seeds against the same full strip (~12 min on one core)."""
    return _coupled_seeds(mode, 8, law="cauchy-born", artificial_stress_share="returned")


def _coupled_rel(key: str, source=coupled_crack):
    return lambda m: Value(source(m)["checks"][key]["relative_difference"])


claim("coupled_crack_modulus", "coupled crack, h = 100: grip stress/strain 45.742 +- 0.022 (full MD 46.18 +- 0.39)",
      with_err(coupled_crack, "modulus"), full=agree("45.742", 0.022), group="coupled crack")
claim("coupled_crack_modulus_full", "... full MD strip's 46.18 +- 0.39", with_err(coupled_crack, "modulus_full"),
      full=agree("46.18", 0.39), group="coupled crack")
claim("coupled_crack_modulus_within", "coupled crack: modulus -0.9% from full MD (goal 3%: met)",
      _coupled_rel("modulus"), full=Within(-0.03, 0.03), group="coupled crack")
claim("coupled_crack_eps_init", "coupled crack: initiation strain 0.026461 +- 0.000044",
      with_err(coupled_crack, "eps_init"),
      full=agree("0.026461", 0.000044), group="coupled crack")
claim("coupled_crack_eps_init_within", "coupled crack: initiation strain +3.2% from full MD (goal 5%: met)",
      _coupled_rel("eps_init"), full=Within(-0.05, 0.05), group="coupled crack")
claim("coupled_crack_speed", "coupled crack: speed 0.2823 +- 0.0017 c_R (to 30 sigma before the end)",
      with_err(coupled_crack, "v_tip_over_cR"), full=agree("0.2823", 0.0017), group="coupled crack")
claim("coupled_crack_speed_miss", "coupled crack: speed +6.1% from full MD (goal 5%: not met)",
      _coupled_rel("v_tip_over_cR"), full=Within(0.05, 0.15), group="coupled crack")
claim("coupled_crack_speed_matched", "coupled crack: at common grip strains (0.0267-0.0357) speed +2.0% +- 1.1% "
      "from full MD (0.2681 +- 0.0016 against 0.2629 +- 0.0023 c_R)", with_err(coupled_crack, "v_matched_rel"),
      full=agree("0.0199", 0.0108), group="coupled crack")
claim("coupled_crack_speed_matched_within", "coupled crack: at common grip strains within the goal's 5%",
      with_err(coupled_crack, "v_matched_rel"), full=Within(-0.05, 0.05), group="coupled crack")
claim("coupled_crack_speed_slope", "coupled crack: at common grip strains d(v/c_R)/d(strain) 10.4 +- 1.0",
      with_err(coupled_crack, "v_matched_slope"), full=agree("10.4", 1.0), group="coupled crack")
claim("coupled_crack_speed_slope_full", "... full MD's 7.7 +- 1.1", with_err(coupled_crack, "v_matched_slope_full"),
      full=agree("7.7", 1.1), group="coupled crack")
claim("coupled_crack_tip", "coupled crack: tip against time within the allowance (largest gap 4.4 sigma)",
      lambda m: Value(float(coupled_crack(m)["tip_within"])), full=Flag(True), group="coupled crack")
claim("coupled_crack_returned_modulus", "coupled crack, share returned: grip stress/strain 48.800 +- 0.026",
      with_err(coupled_crack_returned, "modulus"), full=agree("48.800", 0.026), group="coupled crack")
claim("coupled_crack_returned_modulus_miss", "coupled crack, share returned: modulus +5.7% from full MD (goal 3%: "
      "not met)", _coupled_rel("modulus", coupled_crack_returned), full=Within(0.03, 0.10), group="coupled crack")
claim("coupled_crack_returned_eps_init", "coupled crack, share returned: initiation strain 0.025288 +- 0.000070",
      with_err(coupled_crack_returned, "eps_init"), full=agree("0.025288", 0.000070), group="coupled crack")
claim("coupled_crack_returned_eps_init_within", "coupled crack, share returned: initiation strain -1.4% from full "
      "MD (goal 5%: met)", _coupled_rel("eps_init", coupled_crack_returned), full=Within(-0.05, 0.05),
      group="coupled crack")
claim("coupled_crack_returned_speed", "coupled crack, share returned: speed 0.2750 +- 0.0021 c_R",
      with_err(coupled_crack_returned, "v_tip_over_cR"), full=agree("0.2750", 0.0021), group="coupled crack")
claim("coupled_crack_returned_speed_within", "coupled crack, share returned: speed +3.4% from full MD (goal 5%: "
      "met)", _coupled_rel("v_tip_over_cR", coupled_crack_returned), full=Within(-0.05, 0.05), group="coupled crack")
claim("coupled_crack_returned_speed_matched", "coupled crack, share returned: at common grip strains (0.0259-0.0359) "
      "speed +4.1% +- 1.4% from full MD", with_err(coupled_crack_returned, "v_matched_rel"),
      full=agree("0.0415", 0.0142), group="coupled crack")
claim("coupled_crack_returned_speed_slope", "coupled crack, share returned: at common grip strains d(v/c_R)/d(strain) "
      "7.3 +- 1.1", with_err(coupled_crack_returned, "v_matched_slope"), full=agree("7.3", 1.1), group="coupled crack")
claim("coupled_crack_returned_tip", "coupled crack, share returned: tip against time within the allowance (largest "
      "gap 5.0 sigma)", lambda m: Value(float(coupled_crack_returned(m)["tip_within"])), full=Flag(True),
      group="coupled crack")
claim("coupled_crack_cb_modulus", "coupled crack, Cauchy-Born SPH: grip stress/strain 43.70 +- 0.10 (-5.4% from "
      "full MD)", with_err(coupled_crack_cb, "modulus"), full=agree("43.70", 0.10), group="coupled crack")
claim("coupled_crack_cb_eps_init", "coupled crack, Cauchy-Born SPH: initiation strain 0.026810 +- 0.000071 (+4.6%)",
      with_err(coupled_crack_cb, "eps_init"), full=agree("0.026810", 0.000071), group="coupled crack")
claim("coupled_crack_cb_speed", "coupled crack, Cauchy-Born SPH: speed 0.2805 +- 0.0031 c_R (+5.4%)",
      with_err(coupled_crack_cb, "v_tip_over_cR"), full=agree("0.2805", 0.0031), group="coupled crack")
claim("coupled_crack_cb_returned_modulus", "coupled crack, Cauchy-Born SPH, share returned: grip stress/strain "
      "46.947 +- 0.028", with_err(coupled_crack_cb_returned, "modulus"), full=agree("46.947", 0.028),
      group="coupled crack")
claim("coupled_crack_cb_returned_modulus_within", "coupled crack, Cauchy-Born SPH, share returned: modulus +1.7% "
      "from full MD (goal 3%: met)", _coupled_rel("modulus", coupled_crack_cb_returned), full=Within(-0.03, 0.03),
      group="coupled crack")
claim("coupled_crack_cb_returned_eps_init", "coupled crack, Cauchy-Born SPH, share returned: initiation strain "
      "0.025575 +- 0.000057", with_err(coupled_crack_cb_returned, "eps_init"), full=agree("0.025575", 0.000057),
      group="coupled crack")
claim("coupled_crack_cb_returned_eps_init_within", "coupled crack, Cauchy-Born SPH, share returned: initiation "
      "strain -0.3% from full MD (goal 5%: met)", _coupled_rel("eps_init", coupled_crack_cb_returned),
      full=Within(-0.05, 0.05), group="coupled crack")
claim("coupled_crack_cb_returned_speed", "coupled crack, Cauchy-Born SPH, share returned: speed 0.2759 +- 0.0031 c_R",
      with_err(coupled_crack_cb_returned, "v_tip_over_cR"), full=agree("0.2759", 0.0031), group="coupled crack")
claim("coupled_crack_cb_returned_speed_within", "coupled crack, Cauchy-Born SPH, share returned: speed +3.7% from "
      "full MD (goal 5%: met)", _coupled_rel("v_tip_over_cR", coupled_crack_cb_returned), full=Within(-0.05, 0.05),
      group="coupled crack")
claim("coupled_crack_cb_returned_tip", "coupled crack, Cauchy-Born SPH, share returned: tip against time within the "
      "allowance (largest gap 1.1 sigma)", lambda m: Value(float(coupled_crack_cb_returned(m)["tip_within"])),
      full=Flag(True), group="coupled crack")


@functools.lru_cache(maxsize=None)
def coupled_crack_held(mode: str, hold: float) -> dict:
    """:func:`coupled_crack`'s strips with both grips held at the grip strain ``hold`` (above both
    initiation strains, ``--hold-at``), 4 seeds each, so that both cracks run at the same grip strain
    (README "held at a common strain"; ~25 min on one core for both holds)."""
    import hybrid.coupled_crack as cc
    from hybrid.crack import CrackParams

    cp = cc.CoupledCrackParams(CrackParams(height=100.0, seeds=4, hold_at=hold))
    mat, strip_full, geo, _ = cc.prepare(cp, solid=coupled_crystal(mode))
    kept = cc.run_seeds_kept(cp, geo, range(4))
    full = cc.run_full(cp.crack, False, lambda msg: None, solid=coupled_crystal(mode))
    return cc.compare_kept(cp, geo, kept, full, mat, strip_full)


def _held_speed_rel(hold: float):
    """The held strips' speed difference (coupled - full) / full with its standard error."""
    def measure(m):
        r = coupled_crack_held(m, hold)
        c, f = r["v_tip_over_cR"], r["v_tip_over_cR_full"]
        err = float(np.hypot(r["v_tip_over_cR_err"] / f, c * r["v_tip_over_cR_full_err"] / f ** 2))
        return Value((c - f) / f, err)
    return measure


for _hold, _c, _ce, _f, _fe, _rel, _rele, _ok in (
        (0.0275, "0.2290", 0.0021, "0.2329", 0.0015, "-0.017", 0.011, Within(-0.05, 0.05)),
        (0.031, "0.2609", 0.0011, "0.2563", 0.0026, "0.018", 0.011, Within(0.0, 0.05))):
    _tag = f"{_hold:g}".replace("0.", "")
    claim(f"coupled_crack_held_{_tag}_speed", f"coupled crack held at grip strain {_hold:g}: speed {_c} +- {_ce} c_R",
          with_err(lambda m, h=_hold: coupled_crack_held(m, h), "v_tip_over_cR"), full=agree(_c, _ce),
          group="coupled crack")
    claim(f"coupled_crack_held_{_tag}_speed_full", f"... the full strip held at {_hold:g}: {_f} +- {_fe} c_R",
          with_err(lambda m, h=_hold: coupled_crack_held(m, h), "v_tip_over_cR_full"), full=agree(_f, _fe),
          group="coupled crack")
    claim(f"coupled_crack_held_{_tag}_speed_rel", f"coupled crack held at {_hold:g}: speed {float(_rel):+.1%} +- "
          f"{_rele:.1%} from the full strip's", _held_speed_rel(_hold), full=agree(_rel, _rele), group="coupled crack")
    claim(f"coupled_crack_held_{_tag}_speed_within", f"coupled crack held at {_hold:g}: speed within the goal's 5%",
          _held_speed_rel(_hold), full=_ok, group="coupled crack")


@functools.lru_cache(maxsize=None)
def coupled_band_rest(mode: str, ramp: float) -> dict:
    """The coupled crack's band at rest, no seed crack and no loading (README "The band's interior was colder"):
    seed 0, its thermal start, 40 time units, the damping ramped over ``ramp`` SPH spacings
    (:func:`hybrid.coupled_crack.band_at_rest`, :func:`hybrid.coupled_crack.rest_profile`; ~1 min each)."""
    import hybrid.coupled_crack as cc
    from hybrid.crack import CrackParams

    cp = cc.CoupledCrackParams(CrackParams(height=100.0, seeds=1), damping_ramp=ramp)
    geo = cc.prepare(cp, solid=coupled_crystal(mode))[2]
    band = cc.band_at_rest(cp, geo, 0)
    out = cc.rest_profile(band, 40.0)
    band.close()
    return out


claim("coupled_band_rest_inner", "coupled crack's band at rest (ramp 2, seed 0): within 24 sigma at 0.978 kT",
      lambda m: Value(coupled_band_rest(m, 2.0)["inner"]), full=Within(0.96, 1.02), group="coupled crack")
claim("coupled_band_rest_pure_md", "coupled crack's band at rest (ramp 2, seed 0): within 8 sigma at 0.993 kT",
      lambda m: Value(coupled_band_rest(m, 2.0)["pure_md"]), full=Within(0.98, 1.02), group="coupled crack")
claim("coupled_band_rest_ramp8_inner", "... with the damping ramped over 8 spacings (as it was): 0.794 kT, the sink",
      lambda m: Value(coupled_band_rest(m, 8.0)["inner"]), full=Within(0.75, 0.85), group="coupled crack")


claim("coupled_crack_atoms", "coupled crack, h = 100: atoms 0.624 of the full strip's",
      lambda m: Value(coupled_crack(m)["atoms"] / coupled_crack(m)["atoms_full"]), full=Within(0.623, 0.625),
      group="coupled crack")


#: The periodic columns of the README's table ("What the 4% was"): CrackParams and CoupledCrackParams options
#: of each row, and its two figures, over the inner rows' span and over the grips' span.
COLUMN_ROWS = {
    "default": ({}, {}, "0.9520", "0.9996"),
    "artificial": ({}, {"artificial_stress": 0.3}, "0.8597", "0.9027"),
    "returned": ({}, {"artificial_stress": 0.3, "artificial_stress_share": "returned"}, "0.9522", "0.9999"),
    "s8": ({"height": 200.0}, {"spacing": 8, "band": 64.0}, "0.9520", "0.9996"),
    "h200": ({"height": 200.0}, {}, "0.9700", "0.9931"),
    "band36": ({}, {"band": 36.0}, "0.9432", "0.9904"),
    "overlap3": ({}, {"overlap": 3, "band": 36.0}, "0.9525", "1.0001"),
    "dr25": ({}, {"dr": 2.5, "band": 36.0}, "0.9287", "0.9923"),
    "dr3": ({}, {"dr": 3.0, "band": 36.0}, "0.9088", "0.9986"),
}


@functools.lru_cache(maxsize=None)
def coupled_column(mode: str, row: str) -> dict:
    """:func:`hybrid.coupled_crack.periodic_column` of a :data:`COLUMN_ROWS` row, kT = 0, strain 1e-3 (README,
    "What the 4% was": ``examples/coupled_crack_modulus.py periodic --artificial-stress 0 ...``; 10-20 s)."""
    import hybrid.coupled_crack as cc
    from hybrid.crack import CrackParams

    crack, band = COLUMN_ROWS[row][:2]
    cp = cc.CoupledCrackParams(CrackParams(**{"height": 100.0, **crack, "kT": 0.0, "seeds": 1}),
                               **{"artificial_stress": 0.0, **band})
    return cc.periodic_column(cp, 1e-3)


@functools.lru_cache(maxsize=None)
def coupled_kT0_modulus(mode: str, which: str, artificial_stress: float = 0.3, share: str = "kept",
                        law: str = "jaumann") -> float:
    """Grip stress / strain over strains 0.004-0.016 of one loading run to 0.02 at kT = 0 (h = 100, the seed
    crack, rate 2e-4) of the full strip or the coupled one (README, "The free strips at kT = 0":
    ``examples/coupled_crack_modulus.py full|coupled --max-strain 0.02``; 1-2 min each); ``share`` the coupled
    SPH's ``artificial_stress_share``, ``law`` its stress law."""
    import hybrid.coupled_crack as cc
    from hybrid.crack import CrackParams, SeedRun, build_strip, crystal, lattice

    p = CrackParams(height=100.0, kT=0.0, seeds=1, max_strain=0.02)
    if which == "full":
        run = SeedRun(p, build_strip(p, lattice(crystal(p, None)[0])), 0)
    else:
        cp = cc.CoupledCrackParams(crack=p, artificial_stress=artificial_stress, artificial_stress_share=share, law=law)
        run = cc.CoupledSeedRun(cp, cc.prepare(cp)[2], 0)
    while run.phase != "done":
        run.advance()
    if which != "full":
        run.band.close()
    return cc.modulus({k: np.asarray(run.rows[k]) for k in ("strain", "stress")}, p.max_strain)


for _row, (_c, _b, _inner, _grips) in COLUMN_ROWS.items():
    _what = ", ".join(f"{k} {v:g}" if not isinstance(v, str) else f"{k} {v}" for k, v in {**_c, **_b}.items()) \
        or "the default layout"
    claim(f"coupled_crack_column_{_row}_inner", f"coupled crack's layout periodic, kT = 0 ({_what}): its grips pass "
          f"{_inner} C11 over the inner rows' span", lambda m, r=_row: Value(coupled_column(m, r)[
              "stress_over_C11_strain_inner_rows"]), full=agree(_inner), group="coupled crack")
    claim(f"coupled_crack_column_{_row}", f"coupled crack's layout periodic, kT = 0 ({_what}): its grips pass "
          f"{_grips} C11 over the grips' span", lambda m, r=_row: Value(coupled_column(m, r)["stress_over_C11_strain"]),
          full=agree(_grips), group="coupled crack")
claim("coupled_crack_kT0_full", "coupled crack at kT = 0, to strain 0.02: full strip's grip stress / strain 49.456",
      lambda m: Value(coupled_kT0_modulus(m, "full")), full=agree("49.456"), group="coupled crack")
claim("coupled_crack_kT0", "coupled crack at kT = 0, to strain 0.02: coupled 49.480 (+0.05%)",
      lambda m: Value(coupled_kT0_modulus(m, "coupled", 0.3)), full=agree("49.480"), group="coupled crack")
claim("coupled_crack_kT0_artificial0", "coupled crack at kT = 0, to strain 0.02: artificial stress 0, 52.053 (+5.3%)",
      lambda m: Value(coupled_kT0_modulus(m, "coupled", 0.0)), full=agree("52.053"), group="coupled crack")
claim("coupled_crack_kT0_returned", "coupled crack at kT = 0, to strain 0.02: artificial stress 0.3, share returned, "
      "52.390 (+5.9%)", lambda m: Value(coupled_kT0_modulus(m, "coupled", 0.3, "returned")), full=agree("52.390"),
      group="coupled crack")
claim("coupled_crack_kT0_cb_returned", "coupled crack at kT = 0, to strain 0.02: the Cauchy-Born SPH, artificial "
      "stress 0.3, share returned, 49.585 (+0.26%)",
      lambda m: Value(coupled_kT0_modulus(m, "coupled", 0.3, "returned", "cauchy-born")), full=agree("49.585"),
      group="coupled crack")
claim("coupled_crack_kT0_cb_artificial0", "coupled crack at kT = 0, to strain 0.02: the Cauchy-Born SPH, "
      "artificial stress 0, 49.196 (-0.53%)",
      lambda m: Value(coupled_kT0_modulus(m, "coupled", 0.0, "kept", "cauchy-born")), full=agree("49.196"),
      group="coupled crack")


# --------------------------------------------------------------------------- under mpirun
claim("mpi_eos_point", "mpirun -np 1|2 eos point --engine lammps: PV/N as native within 4 SE, K = N kT",
      tested="tests/test_mpi.py::test_eos_point_under_mpirun_matches_native", group="lammps")
claim("mpi_zone_trajectory", "LAMMPS MD zone at 1 and 2 ranks on the native trajectory (2e-11; tested 1e-9)",
      tested="tests/test_mpi.py::test_coupled_lammps_zone_follows_the_native_trajectory", group="lammps")
claim("mpi_coupled_demo", "mpirun -np 2 demo coupled-heat --engine lammps: ledger to ~1e-14 (tested 1e-10)",
      tested="tests/test_mpi.py::test_coupled_demo_at_two_ranks", group="lammps")
claim("mpi_crack", "mpirun -np 2 demo crack: eps_init 0.0776 +- 0.0015 vs native 0.0788 +- 0.0005, residuals < 1e-6",
      tested="tests/test_mpi.py::test_crack_at_two_ranks_matches_native", group="lammps")
T_BAND = "tests/test_lammps_band.py::"
claim("lammps_band_packet", "LAMMPS band at 1 and 2 ranks on the native trajectory: atoms 2.7e-13 (tested 1e-10), "
      "energy changes 3.4e-14 |E| (tested 3e-13)", tested=T_BAND + "test_lammps_band_follows_the_native_wave_packet",
      group="lammps")
claim("lammps_band_patch", "LAMMPS band: patch net forces within 2.7e-9 sigma L_x of native (tested 1e-8), -8.6e-7",
      tested=T_BAND + "test_lammps_band_patch_forces_are_the_native_ones", group="lammps")
claim("lammps_band_crack", "LAMMPS coupled-crack band, resumed half-way: the integrators' row |delta_int|/W = 7.5e-6 as native, residual below 1e-6",
      tested=T_BAND + "test_lammps_band_follows_the_native_coupled_crack", group="lammps")


@functools.lru_cache(maxsize=None)
def lammps_band_runs(mode: str) -> dict:
    """The README's runs of the solid handshake with its atoms in LAMMPS (``--engine lammps``, one rank) beside the
    native ones: ``hybrid demo wave-transmission --quick`` (largest difference of R, T, A, B over the table) and
    the seed of ``coupled-crack --quick --kT 0 --therm-time 1 --max-strain 0.002`` (its ledger), about 4 min."""
    from coupling.solid_band import NativeAtoms
    from hybrid.coupled_crack import CoupledCrackParams, CoupledSeedRun, prepare
    from hybrid.crack import CrackParams
    from hybrid.handshake import QUICK_WAVELENGTHS, band_params, wave_table as table
    from hybrid.lammps.band import LammpsBand

    p = band_params()
    tabs = [table(p, QUICK_WAVELENGTHS, atoms=a) for a in (NativeAtoms, LammpsBand("lepton"))]
    diff = max(abs(x - y) for k in tabs[0] if k[:2] in ("R_", "T_", "A_", "B_")
               for x, y in zip(tabs[0][k], tabs[1][k]) if x is not None)
    led = {}
    for engine in ("native", "lammps"):
        cp = CoupledCrackParams(CrackParams(height=90.0, length=60.0, crack_length=20.0, strain_rate=1e-3, seeds=1,
                                            kT=0.0, therm_time=1.0, max_strain=0.002, engine=engine), band=32.0)
        run = CoupledSeedRun(cp, prepare(cp)[2], 0)
        try:
            led[engine] = run.run()["integrator_rel"]
        finally:
            run.band.close()
    return {"waves": diff, "ledger": led}


claim("lammps_band_waves", "wave-transmission --quick --engine lammps: R, T, A, B within 2.6e-8 of native (full mode only)",
      lambda m: Value(lammps_band_runs(m)["waves"]), full=Within(hi=1e-7), group="lammps")
# The engines' forces differ in round-off (lepton against the native kernel) and their trajectories with them; the
# row is a difference of energies of order the band's cohesive energy (8500 = 1.5e4 W here), so the two rows agree
# to ~1e-10 of W (9.9e-11 measured; 3e-11 before the held spans were matched): compared on W's scale, not relative
# to the row.
claim("lammps_band_cc_ledger", "coupled-crack --quick --kT 0 --engine lammps: the integrators' row delta_int "
      "7.68397e-6 of W, native 7.68387e-6: within 1e-9 of W (9.9e-11; full mode only)",
      lambda m: Value(abs(lammps_band_runs(m)["ledger"]["lammps"] - lammps_band_runs(m)["ledger"]["native"])),
      full=Within(hi=1e-9), group="lammps")


# --------------------------------------------------------------------------- SPH elastic solids
claim("sph_solid_wave_32s", "SPH solid: c_l and c_t within 1% at lambda = 32 s (-0.80%)",
      tested="tests/test_sph_solid.py::test_plane_wave_speed_within_one_percent_at_32_spacings", group="sph")
claim("sph_solid_objectivity", "SPH solid: S = R S0 R^T to 8e-11 (rigid rotation through 30 degrees)",
      tested="tests/test_sph_solid.py::test_jaumann_rate_is_objective_under_rigid_rotation", group="sph")
claim("sph_solid_conservation", "SPH solid: momentum to round-off, energy error at RK4's order",
      tested="tests/test_sph_solid.py::test_isolated_body_conserves_momentum_and_energy_to_rk4_order",
      group="sph")
claim("sph_solid_tension", "SPH solid: 5% tension with artificial stress: no clumping, rows within 0.43%",
      tested="tests/test_sph_solid.py::test_uniaxial_tension_is_stable_and_uniform_with_the_artificial_stress",
      group="sph")
claim("sph_solid_plate", "SPH solid: 60 x 6 plate (L/H = 10), extrapolated clamp: 1.9% below thin-plate theory",
      tested="tests/test_sph_solid_plate.py::test_clamped_plate_rings_within_three_percent_of_thin_plate_theory_at_l_over_h_10",
      group="sph")
claim("sph_plate_continuum", "clamped plate L/H = 10: plane-elastic 0.9935, Timoshenko 0.9921 of thin-plate theory",
      tested="tests/test_sph_solid_plate.py::test_plane_elastic_and_timoshenko_plates_agree_and_approach_thin_plate_theory",
      group="sph")
claim("sph_clamp_linear", "extrapolated clamp: a field linear in the distance from the face continued exactly",
      tested="tests/test_sph_solid_plate.py::test_extrapolated_clamp_continues_a_field_linear_in_the_distance_from_the_face",
      group="sph")
claim("sph_solid_angular_momentum", "SPH solid, corrected gradients: torque 1e-17, L error at RK4's order; "
      "plain: L drifts 3%", tested="tests/test_sph_solid.py::test_corrected_gradients_conserve_angular_momentum",
      group="sph")
claim("sph_solid_corrected_linear", "corrected gradient exact for linear fields at every particle (1e-12)",
      tested="tests/test_sph_solid.py::test_corrected_gradient_is_exact_for_a_linear_velocity_field_at_every_particle",
      group="sph")

#: README table of the clamped plate at L/H = 10 (examples/cantilever_convergence.py): (H, clamp, corrected) -> figure.
PLATE_TABLE = {(4, "held", False): "0.9317", (6, "held", False): "0.9521", (8, "held", False): "0.9641",
               (12, "held", False): "0.9756", (4, "extrapolated", False): "0.9703",
               (6, "extrapolated", False): "0.9810", (8, "extrapolated", False): "0.9853",
               (12, "extrapolated", False): "0.9865", (4, "extrapolated", True): "0.7935",
               (6, "extrapolated", True): "0.8943", (8, "extrapolated", True): "0.9328",
               (12, "extrapolated", True): "0.9601"}
#: The 80 x 8 plate at larger tip speeds (over c_l).
PLATE_AMPLITUDE = {(8, 1e-3): "0.9053", (8, 3e-3): "0.8223"}
#: The 4-across plate at L/H = 20 and 30 over thin-plate theory.
PLATE_ASPECT = {20: "1.0092", 30: "1.0435"}


@functools.lru_cache(maxsize=None)
def plate(mode: str, H: int, clamp: str, tip_speed: float = 1e-4, aspect: int = 10, corrected: bool = False) -> float:
    """First frequency over thin-plate theory of ``examples/cantilever_convergence.py``'s plates (one period)."""
    from hybrid.flows.elastic import cantilever

    r = cantilever(aspect * H, H, periods=1.0, tip_speed=tip_speed, clamp=clamp, corrected=corrected)
    return float(r["frequency"] / r["frequency_expected"])


for (_H, _clamp, _corr), _ref in PLATE_TABLE.items():
    claim(f"sph_plate_H{_H}_{_clamp}{'_corrected' if _corr else ''}",
          f"plate {10 * _H} x {_H}, {_clamp} clamp{', corrected' if _corr else ''}: {_ref} of thin-plate theory "
          f"(full mode only)", functools.partial(lambda m, H, c, k: Value(plate(m, H, c, corrected=k)), H=_H, c=_clamp,
                                                  k=_corr), full=agree(_ref), group="sph")
for (_H, _tip), _ref in PLATE_AMPLITUDE.items():
    claim(f"sph_plate_H{_H}_tip{_tip:g}".replace(".", "p"), f"plate {10 * _H} x {_H} at tip speed {_tip:g} c_l: {_ref} "
          f"(full mode only)", functools.partial(lambda m, H, t: Value(plate(m, H, "extrapolated", t)), H=_H, t=_tip),
          full=agree(_ref), group="sph")
claim("sph_plate_H8_tip0p001_held", "plate 80 x 8 at tip speed 0.001 c_l, held clamp: 0.9640 (full mode only)",
      lambda m: Value(plate(m, 8, "held", 1e-3)), full=agree("0.9640"), group="sph")


def _blows_up(mode: str) -> Value:
    """1 if the 80 x 8 plate at tip speed 1e-3 c_l with the artificial stress stops within one period."""
    from hybrid.flows.elastic import SolidUnstable, cantilever

    try:
        cantilever(80, 8, periods=1.0, tip_speed=1e-3, artificial_stress=0.3, spacing=1.0)
    except SolidUnstable:
        return Value(1.0)
    return Value(0.0)


claim("sph_plate_artificial_stress_blows_up", "plate 80 x 8 at 1e-3 c_l with the artificial stress blows up "
      "within one period (full mode only)", _blows_up, full=Flag(True), group="sph")


# the total-Lagrangian solid against the updated-Lagrangian one (examples/tlsph_comparison.py)
T_TL = "tests/test_sph_solid_tl.py::"
claim("sph_tl_affine", "total-Lagrangian solid: F = A at every particle for x = A X + b (1e-13)",
      tested=T_TL + "test_deformation_gradient_is_exact_for_an_affine_motion_at_every_particle", group="sph")
claim("sph_tl_conservation", "total-Lagrangian solid: momentum to round-off, torque 1e-15, L and energy at RK4's order",
      tested=T_TL + "test_isolated_body_conserves_momentum_and_angular_momentum_and_energy_to_rk4_order", group="sph")
claim("sph_tl_tension", "total-Lagrangian solid, hourglass 10: 5% tension, smallest distance 0.96, rows within 0.03%",
      tested=T_TL + "test_uniaxial_tension_is_stable_and_uniform_with_hourglass_control", group="sph")
claim("sph_tl_wave_32s", "total-Lagrangian solid, hourglass 10: c_l -0.07%, c_t -0.54% at lambda = 32 s",
      tested=T_TL + "test_hybrid_run_total_lagrangian_wave_within_one_percent_at_32_spacings", group="sph")


def _tension_no_hourglass(mode: str) -> Value:
    """1 if the TL strip in tension without hourglass control shows its zero-energy modes."""
    from hybrid.flows.elastic import tension

    dmin, stress, _ = tension({"formulation": "total-lagrangian"})
    return Value(float(dmin < 0.6 and stress[:, 0].std() > 0.03))


claim("sph_tl_tension_no_hourglass", "total-Lagrangian solid without hourglass control, 5% tension: smallest "
      "distance 0.505, spread 4.6% (below 0.6, above 3%; full mode only)", _tension_no_hourglass, full=Flag(True),
      group="sph")
#: README comparison, waves: (variant options key, mode, lambda/s) -> c/c_expected - 1.
TL_WAVES = {("tl10", "l", 16): "-0.0026", ("tl10", "t", 16): "-0.0212", ("tl10", "l", 64): "-0.0002",
            ("tl10", "t", 64): "-0.0014", ("tl0", "l", 32): "-0.0096", ("as", "l", 16): "-0.0703"}
_WAVE_OPTIONS = {"tl10": {"formulation": "total-lagrangian", "hourglass": 10.0},
                 "tl0": {"formulation": "total-lagrangian"}, "as": {"artificial_stress": 0.3, "spacing": 1.0}}


def _solid_wave(mode: str, key: str, polarization: str, n: int) -> Value:
    """c/c_expected - 1 of the standing wave of ``examples/tlsph_comparison.py`` (variant ``key``)."""
    from hybrid.flows.elastic import standing_wave

    w = standing_wave(n, polarization == "t", **_WAVE_OPTIONS[key])
    return Value(float(w["c"] / w["c_expected"] - 1))


for (_key, _mode, _n), _ref in TL_WAVES.items():
    claim(f"sph_wave_{_key}_{_mode}{_n}",
          f"SPH solid wave ({_key}), c_{_mode} at {_n} s: {float(_ref):+.2%} (full mode only)",
          functools.partial(_solid_wave, key=_key, polarization=_mode, n=_n), full=agree(_ref), group="sph")
#: README comparison, plate 80 x 8 and the convergence: (H, tip speed, hourglass, clamp) -> TL frequency over
#: thin-plate theory.
TL_PLATE = {(8, 1e-4, 10.0, "held"): "0.9688", (8, 1e-3, 10.0, "held"): "0.9688", (8, 3e-3, 10.0, "held"): "0.9688",
            (8, 1e-4, 0.0, "held"): "0.9134", (8, 3e-3, 0.0, "held"): "0.9134", (4, 1e-4, 10.0, "held"): "0.9367",
            (6, 1e-4, 10.0, "held"): "0.9575", (12, 1e-4, 10.0, "held"): "0.9793",
            (4, 1e-4, 10.0, "extrapolated"): "0.9461", (6, 1e-4, 10.0, "extrapolated"): "0.9678",
            (8, 1e-4, 10.0, "extrapolated"): "0.9776", (8, 3e-3, 10.0, "extrapolated"): "0.9776",
            (8, 1e-4, 0.0, "extrapolated"): "0.9329", (8, 1e-3, 10.0, "extrapolated"): "0.9776",
            (8, 1e-3, 0.0, "extrapolated"): "0.9329", (8, 3e-3, 0.0, "extrapolated"): "0.9329",
            (12, 1e-4, 10.0, "extrapolated"): "0.9858"}


@functools.lru_cache(maxsize=None)
def tl_plate(mode: str, H: int, tip_speed: float, hourglass: float, clamp: str) -> float:
    """The total-Lagrangian plate of ``examples/tlsph_comparison.py``, one period."""
    from hybrid.flows.elastic import cantilever

    r = cantilever(10 * H, H, periods=1.0, tip_speed=tip_speed, clamp=clamp, formulation="total-lagrangian",
                   hourglass=hourglass)
    return float(r["frequency"] / r["frequency_expected"])


for (_H, _tip, _hg, _clamp), _ref in TL_PLATE.items():
    claim(f"sph_plate_tl_H{_H}_tip{_tip:g}_hg{_hg:g}_{_clamp}".replace(".", "p"),
          f"total-Lagrangian plate {10 * _H} x {_H}, hourglass {_hg:g}, {_clamp} clamp, tip speed {_tip:g} c_l: "
          f"{_ref} (full mode only)",
          functools.partial(lambda m, H, t, g, c: Value(tl_plate(m, H, t, g, c)), H=_H, t=_tip, g=_hg, c=_clamp),
          full=agree(_ref), group="sph")

def _blows_up_small(mode: str, clamp: str) -> Value:
    """1 if the 80 x 8 plate at tip speed 1e-4 c_l with the artificial stress stops within one period."""
    from hybrid.flows.elastic import SolidUnstable, cantilever

    try:
        cantilever(80, 8, periods=1.0, tip_speed=1e-4, clamp=clamp, artificial_stress=0.3, spacing=1.0)
    except SolidUnstable:
        return Value(1.0)
    return Value(0.0)


def _artificial_stress_held(mode: str) -> Value:
    from hybrid.flows.elastic import cantilever

    r = cantilever(80, 8, periods=1.0, tip_speed=1e-4, clamp="held", artificial_stress=0.3, spacing=1.0)
    return Value(float(r["frequency"] / r["frequency_expected"]))


claim("sph_plate_artificial_stress_held", "plate 80 x 8 at 1e-4 c_l with the artificial stress, held block: 0.9074 "
      "(full mode only)", _artificial_stress_held, full=agree("0.9074"), group="sph")
claim("sph_plate_artificial_stress_blows_up_small", "plate 80 x 8 at 1e-4 c_l with the artificial stress and the "
      "extrapolated clamp blows up within one period (full mode only)",
      functools.partial(_blows_up_small, clamp="extrapolated"), full=Flag(True), group="sph")

def _plate_reference(mode: str, which: str) -> Value:
    from hybrid.flows.elastic import HOLIAN_LJ as m
    from hybrid.flows.plate import euler_bernoulli, plane_elastic, timoshenko

    eb = euler_bernoulli(10.0, 1.0, m["C11"], m["C12"], m["rho"])
    if which == "plane_elastic":
        return Value(float(plane_elastic(10.0, 1.0, m["C11"], m["C12"], m["C66"], m["rho"], across=8)[0] / eb))
    return Value(timoshenko(10.0, 1.0, m["C11"], m["C12"], m["C66"], m["rho"]) / eb)


for _which, _ref in (("plane_elastic", "0.9935"), ("timoshenko", "0.9921")):
    claim(f"sph_plate_{_which}_L10", f"clamped plate L/H = 10, {_which.replace('_', '-')}: {_ref} of thin-plate theory",
          functools.partial(_plate_reference, which=_which), full=agree(_ref), quick=agree(_ref), group="sph")
for _aspect, _ref in PLATE_ASPECT.items():
    claim(f"sph_plate_H4_aspect{_aspect}", f"plate {4 * _aspect} x 4 (L/H = {_aspect}), extrapolated clamp: {_ref} "
          f"(full mode only)", functools.partial(lambda m, a: Value(plate(m, 4, "extrapolated", aspect=a)), a=_aspect),
          full=agree(_ref), group="sph")


# --------------------------------------------------------------------------- solid handshake
@functools.lru_cache(maxsize=None)
def wave_table(mode: str) -> dict:
    """``hybrid demo wave-transmission`` with its defaults (lambda = 2..32 s; about 25 min)."""
    from hybrid.handshake import WAVELENGTHS, band_params
    from hybrid.handshake import wave_table as table

    return table(band_params(), WAVELENGTHS)


@functools.lru_cache(maxsize=None)
def solid_patch(mode: str) -> dict:
    """``hybrid demo solid-patch`` with its defaults (the Cauchy-Born law at kT = 0; about 8 min)."""
    from hybrid.handshake import band_params, patch_suite

    return patch_suite(band_params(law="cauchy-born"))


def _wave(m: str, key: str, lam: int) -> Value:
    tab = wave_table(m)
    return Value(tab[key][tab["lambda_over_s"].index(lam)])


def _worst(m: str, key: str, lams, largest: bool) -> Value:
    tab = wave_table(m)
    vals = [v for k in ("_longitudinal", "_transverse", "_longitudinal_sph_to_md", "_transverse_sph_to_md")
            for lam, v in zip(tab["lambda_over_s"], tab[key + k]) if lam in lams and v is not None]
    return Value(max(vals) if largest else min(vals))


claim("handshake_waves_long_R", "solid handshake: R < 2% for lambda >= 8 s (both polarizations and directions)",
      lambda m: _worst(m, "R", (8, 16, 32), True), full=Within(hi=0.02), group="handshake")
claim("handshake_waves_long_T", "solid handshake: T >= 97% for lambda >= 8 s (closest 97.65%)",
      lambda m: _worst(m, "T", (8, 16, 32), False), full=Within(lo=0.97), group="handshake")
claim("handshake_waves_T8_transverse", "solid handshake: T = 97.65% transverse MD -> SPH at 8 s",
      lambda m: _wave(m, "T_transverse", 8), full=agree("0.9765"), group="handshake")
claim("handshake_waves_R_all", "solid handshake: R < 20% at every lambda (largest 12.2%, longitudinal at 4 s)",
      lambda m: _worst(m, "R", (2, 4, 8, 16, 32), True), full=Within(hi=0.2), group="handshake")
claim("handshake_waves_R4", "solid handshake: R = 12.22% longitudinal MD -> SPH at 4 s",
      lambda m: _wave(m, "R_longitudinal", 4), full=agree("0.1222"), group="handshake")
claim("handshake_waves_energy", "solid handshake: R + T + A + B = 1 within 7.9e-4 in every row",
      lambda m: Value(wave_table(m)["goals"]["max_energy_error"]), full=Within(hi=8e-4), group="handshake")
claim("handshake_waves_tested", "solid handshake: lambda = 2 s R < 20%, lambda = 8 s R < 2% and T >= 97%",
      tested="tests/test_solid_handshake.py::test_long_wave_is_transmitted", group="handshake")
claim("handshake_patch_net", "solid handshake: net force on the band < 1e-6 sigma L_x at strain 1e-7 (-1.4e-7)",
      lambda m: Value(abs(solid_patch(m)["modes"]["uniaxial"]["forces_small"]["net"])), full=Within(hi=1e-6),
      group="handshake")
claim("handshake_patch_net_1e4", "solid handshake, Cauchy-Born law: net force on the band < 1e-6 sigma L_x at "
      "strain 1e-4 (1.2e-8 uniaxial, 1.3e-9 shear)",
      lambda m: Value(max(abs(r["forces"]["net"]) for r in solid_patch(m)["modes"].values())), full=Within(hi=1e-6),
      group="handshake")
claim("handshake_patch_stress", "solid handshake: static stress continuous within 1% (0.73% at most)",
      lambda m: Value(max(max(r["profile"]["md_deviation"], r["profile"]["sph_deviation"])
                          for r in solid_patch(m)["modes"].values())), full=Within(hi=0.0073 + 5e-5),
      group="handshake")
claim("handshake_patch_drift", "solid handshake: held 100 transit times, drift below 1e-11 sigma",
      lambda m: Value(max(r["hold"]["drift"] for r in solid_patch(m)["modes"].values())), full=Within(hi=1e-11),
      group="handshake")
claim("handshake_ledger", "solid handshake: driven ramp, the integrators' row delta_int below 1e-8 of W (4.3e-9)",
      lambda m: Value(max(abs(r["ramp"]["delta_int_over_work"]) for r in solid_patch(m)["modes"].values())),
      full=Within(hi=1e-8), group="handshake")
claim("handshake_ledger_residual", "solid handshake: driven ramp, W - dE - A - delta_int below 1e-6 of W (7.3e-12)",
      lambda m: Value(max(abs(r["ramp"]["residual_over_work"]) for r in solid_patch(m)["modes"].values())),
      full=Within(hi=1e-6), group="handshake")
claim("handshake_patch_tested", "solid handshake: patch net force, 1% stress, no drift, ledger 1e-6, overlap once",
      tested="tests/test_solid_handshake.py::test_ramp_ledger_closes_and_counts_the_overlap_once", group="handshake")


@functools.lru_cache(maxsize=None)
def solid_patch_kT(mode: str) -> dict:
    """``hybrid demo solid-patch --kT 0.01 --solid FILE`` with the crystal of :func:`solid` at kT = 0.01: uniaxial
    strain and shear 1e-2, the Jaumann law, 100 transits each with the fine-scale bath (about 11 min after it
    on one core)."""
    from hybrid.handshake import band_params, thermal_patch_suite

    return thermal_patch_suite(band_params(kT=0.01, solid=solid(mode, 0.01)))


@functools.lru_cache(maxsize=None)
def solid_patch_kT_shear_cb(mode: str) -> dict:
    """``hybrid demo solid-patch --kT 0.01 --solid FILE --mode shear --law cauchy-born`` (about 6 min after
    :func:`solid`)."""
    from hybrid.handshake import band_params, thermal_patch_suite

    return thermal_patch_suite(band_params(kT=0.01, solid=solid(mode, 0.01), law="cauchy-born"), modes=("shear",))


@functools.lru_cache(maxsize=None)
def solid_patch_kT_shear7(mode: str) -> dict:
    """``hybrid demo solid-patch --kT 0.01 --solid FILE --mode shear --strain 0.07 --law cauchy-born`` (the band
    yields; about 6 min after :func:`solid`)."""
    from hybrid.handshake import band_params, thermal_patch_suite

    return thermal_patch_suite(band_params(kT=0.01, solid=solid(mode, 0.01), law="cauchy-born"), strain=0.07,
                               modes=("shear",))


def _kT_est(m: str, mode: str, *keys, scale: str | None = None) -> Value:
    """The estimate at ``keys`` of the kT run's ``mode`` (optionally over the mode's ``scale`` entry)."""
    d = solid_patch_kT(m)["modes"][mode]
    r = d
    for k in keys:
        r = r[k]
    f = d[scale] if scale else 1.0
    return Value(r["mean"] / f, r["err"] / f)


def _kT_noise(m: str, key: str) -> Value:
    """The largest |mean| / standard error of ``key`` over the two modes."""
    return Value(max(abs(r[key]["mean"]) / r[key]["err"] for r in solid_patch_kT(m)["modes"].values()))


def _kT_ledger(m: str, mode: str, row: str) -> Value:
    """The kT run's largest |``row``| (``residual`` W - dE - A - delta_int or ``delta_int``) over its samples, over the
    absorbed energy A at the end."""
    s = solid_patch_kT(m)["modes"][mode]["series"]
    return Value(float(np.abs(s[row]).max() / abs(s["absorbed"][-1])))


def sheared_lattice_stress(gamma: float, potential: str = "holian-lj") -> tuple[float, float]:
    """(sigma_xy / (C66 gamma), sigma_yy / (C66 gamma)) of the kT = 0 crystal under the simple shear
    d u_x / d y = gamma (rows along x, as in the band): the virial of its bonds, a direct sum over the lattice
    vectors within the cutoff (independent of the SPH and of the band)."""
    from coupling.solid_band import cold_solid
    from md.potentials import make_potential

    pot = make_potential(potential)
    sol = cold_solid(pot)
    i, j = np.meshgrid(np.arange(-8, 9), np.arange(-8, 9))
    b = np.stack([sol.a * (i + 0.5 * j), sol.a * math.sqrt(3.0) / 2.0 * j], -1).reshape(-1, 2)
    b = b[np.hypot(*b.T) > 0] @ np.array([[1.0, gamma], [0.0, 1.0]]).T
    r = np.hypot(*b.T)
    b, r = b[r < pot.r_cut], r[r < pot.r_cut]
    f = pot(r)[1] / r  # pair force over distance
    sigma = -0.5 * sol.rho * np.einsum("pa,pb,p->ab", b, b, f)
    return float(sigma[0, 1] / (sol.C66 * gamma)), float(sigma[1, 1] / (sol.C66 * gamma))


claim("handshake_kT_shear_linear", "solid handshake, kT patch: the crystal's sigma_xy = C66 gamma to -0.29% at "
      "gamma = 7e-2 (direct bond sum at kT = 0)", lambda m: Value(sheared_lattice_stress(0.07)[0]),
      agree("0.9971"), agree("0.9971"), group="handshake")
claim("handshake_kT_shear_normal", "solid handshake, kT patch: the crystal's sigma_yy = -0.525 C66 gamma at "
      "gamma = 7e-2 (-7.5 C66 gamma^2; the Jaumann law has none)", lambda m: Value(sheared_lattice_stress(0.07)[1]),
      agree("-0.525"), agree("-0.525"), group="handshake")
claim("handshake_kT_stress", "solid handshake, kT = 0.01, strain 1e-2, uniaxial: atoms' stress = the SPH's within 1% "
      "with two standard errors (-0.01% +/- 0.42%)",
      lambda m: Value(abs(_kT_est(m, "uniaxial", "stress_difference").value)
                      + 2 * _kT_est(m, "uniaxial", "stress_difference").err), full=Within(hi=0.01), group="handshake")
claim("handshake_kT_stress_shear", "solid handshake, kT = 0.01, shear 1e-2: atoms' stress = the SPH's within 1% with "
      "two standard errors from blocks of whole periods (+0.07% +/- 0.28%)",
      lambda m: Value(abs(_kT_est(m, "shear", "stress_difference_periods").value)
                      + 2 * _kT_est(m, "shear", "stress_difference_periods").err), full=Within(hi=0.01),
      group="handshake")
claim("handshake_kT_shear_period", "solid handshake, kT = 0.01, shear 1e-2: the stress difference's oscillation, "
      "period 41.2 time units (the spectrum's resolution 0.7)",
      lambda m: Value(solid_patch_kT(m)["modes"]["shear"]["stress_difference_periods"]["period"]),
      full=agree("41.2", 0.7), group="handshake")
claim("handshake_kT_stress_shear_err", "solid handshake, kT = 0.01, shear 1e-2: the blocking's largest level 2.36% "
      "of C66 gamma (the hump at half that period; the error of an error about 10%)",
      lambda m: Value(_kT_est(m, "shear", "stress_difference").err), full=agree("0.0236", 0.0024), group="handshake")
claim("handshake_kT_shear_yield", "solid handshake, kT = 0.01, shear 7e-2, Cauchy-Born law: the band yields, "
      "the atoms' stress falls from 0.9 to -0.24 of C66 gamma (below 0)",
      lambda m: Value(solid_patch_kT_shear7(m)["modes"]["shear"]["md_stress"]["mean"]
                      / solid_patch_kT_shear7(m)["modes"]["shear"]["sigma"]), full=Within(hi=0.0), group="handshake")
claim("handshake_kT_shear_slide", "solid handshake, kT = 0.01, shear 7e-2, Cauchy-Born law: the pure MD slides 10.3 "
      "sigma along x (more than 5)",
      lambda m: Value(solid_patch_kT_shear7(m)["modes"]["shear"]["drift"]["last"]["mean"]), full=Within(lo=5.0),
      group="handshake")
claim("handshake_kT_stress_shear7", "solid handshake, kT = 0.01, shear 7e-2 (yielded): atoms' stress - SPH's "
      "-0.01% +/- 0.99% of C66 gamma",
      lambda m: Value(solid_patch_kT_shear7(m)["modes"]["shear"]["stress_difference"]["mean"],
                      solid_patch_kT_shear7(m)["modes"]["shear"]["stress_difference"]["err"]),
      full=agree("-0.0001", 0.0099), group="handshake")
claim("handshake_kT_stress_shear_cb", "solid handshake, kT = 0.01, shear 1e-2, Cauchy-Born law: atoms' stress - SPH's "
      "+0.01% +/- 0.21% (whole periods)",
      lambda m: Value(solid_patch_kT_shear_cb(m)["modes"]["shear"]["stress_difference_periods"]["mean"],
                      solid_patch_kT_shear_cb(m)["modes"]["shear"]["stress_difference_periods"]["err"]),
      full=agree("0.0001", 0.0021), group="handshake")
claim("handshake_kT_carried_shear_cb", "solid handshake, kT = 0.01, shear 1e-2, Cauchy-Born law: stress carried 0.835 "
      "of C66 gamma",
      lambda m: Value(solid_patch_kT_shear_cb(m)["modes"]["shear"]["md_stress"]["mean"]
                      / solid_patch_kT_shear_cb(m)["modes"]["shear"]["sigma"],
                      solid_patch_kT_shear_cb(m)["modes"]["shear"]["md_stress"]["err"]
                      / solid_patch_kT_shear_cb(m)["modes"]["shear"]["sigma"]), full=agree("0.835"), group="handshake")
for _key, _what in (("stress_difference", "atoms' stress - SPH's"), ("net", "net force on the band")):
    claim(f"handshake_kT_{_key}_noise", f"solid handshake, kT = 0.01: {_what} within 3 standard errors of 0 "
          f"(both modes)", functools.partial(_kT_noise, key=_key), full=Within(hi=3.0), group="handshake")
claim("handshake_kT_drift", "solid handshake, kT = 0.01: no drift over 100 transits (within 3 standard errors)",
      lambda m: Value(max(abs(r["drift"]["over_error"]) for r in solid_patch_kT(m)["modes"].values())),
      full=Within(hi=3.0), group="handshake")
for _mode, _refs in (("uniaxial", (("0.972", 0.006), ("0.983", 0.003), ("0.979", 0.004), ("0.960", 0.004))),
                     ("shear", (("0.957", 0.004), ("0.990", 0.002), ("0.986", 0.003), ("0.965", 0.003)))):
    for (_ref, _err), _cls in zip(_refs, ("c >= 0.95", "c >= 0.2", "c >= 0.05", "c >= 0")):
        claim(f"handshake_kT_temperature_{_mode}_{_cls[5:].replace('.', 'p')}",
              f"solid handshake, kT = 0.01, {_mode}, fine-scale bath, 100 transits: atoms of weight class {_cls} "
              f"at {_ref} kT",
              functools.partial(lambda m, mode, cls: _kT_est(m, mode, "kT_classes", cls), mode=_mode, cls=_cls),
              full=agree(_ref, _err), group="handshake")
for _mode, _ref, _err, _carried, _led, _res in (("uniaxial", "0.65", 0.09, "0.935", "0.40%", "2.1e-12"),
                                                ("shear", "0.67", 0.09, "0.804", "0.56%", "2.5e-12")):
    claim(f"handshake_kT_sph_kinetic_{_mode}", f"solid handshake, kT = 0.01, {_mode}: free SPH kinetic energy "
          f"{_ref} kT per particle", functools.partial(lambda m, mode: _kT_est(m, mode, "sph_kinetic"), mode=_mode),
          full=agree(_ref, _err), group="handshake")
    claim(f"handshake_kT_carried_{_mode}", f"solid handshake, kT = 0.01, {_mode}: stress carried {_carried} of C eps",
          functools.partial(lambda m, mode: _kT_est(m, mode, "md_stress", scale="sigma"), mode=_mode),
          full=agree(_carried), group="handshake")
    claim(f"handshake_kT_ledger_{_mode}", f"solid handshake, kT = 0.01, {_mode}: the integrators' row |delta_int| "
          f"below 1e-2 of the absorbed energy A over 100 transits ({_led})",
          functools.partial(_kT_ledger, mode=_mode, row="delta_int"), full=Within(hi=1e-2), group="handshake")
    claim(f"handshake_kT_ledger_residual_{_mode}", f"solid handshake, kT = 0.01, {_mode}: |W - dE - A - delta_int| "
          f"below 1e-6 of A over 100 transits ({_res} of A: round-off)",
          functools.partial(_kT_ledger, mode=_mode, row="residual"), full=Within(hi=1e-6), group="handshake")
claim("handshake_kT_law_uniaxial", "solid handshake, kT = 0.01, uniaxial: atoms' stress less the SPH rows' kappa "
      "sigma +0.21% +/- 0.22%", lambda m: _kT_est(m, "uniaxial", "law_difference"), full=agree("0.0021", 0.0022),
      group="handshake")
claim("handshake_kT_ledger_tested", "solid handshake, kT = 0.01: W - dE - A - delta_int below 1e-6 of A, the "
      "row delta_int alone above 1e-4 of A and within 1e-2 (the midpoint rule at the mid energy)",
      tested="tests/test_solid_handshake_kT.py::test_bath_holds_the_atoms_at_kT_by_weight", group="handshake")


@functools.lru_cache(maxsize=None)
def handshake_kT_ledger_dt(mode: str) -> dict:
    """The ledger of the kT test band (``tests/test_solid_handshake_kT.py``: the cold crystal with a Mie-Grueneisen
    law, kT = 0.01, relaxed 1 time unit then 60 under the handshake's bath, uniaxial 1e-2) at dt = 0.005 and
    0.0025 (the SPH step with it: 10 MD sub-steps each; about 4 min): per dt the largest |row| over the samples
    for each of :data:`coupling.patch.LEDGER_SERIES`' delta_int, its parts and the residual, over the absorbed
    energy A at the end, and the largest |W|."""
    from coupling.patch import LEDGER_SERIES, relax, thermal_average
    from coupling.solid_band import BandParams, SolidBand, cold_solid
    from md import HolianLJ
    from sph.eos import MieGruneisen

    pot = HolianLJ()
    sol = cold_solid(pot)
    eos = MieGruneisen(sol.rho, [0.0, 0.0, sol.K2 / sol.rho / 2.0, -20.0], [4.9, -7.5], 2.0)
    out = {}
    for k in (1, 2):
        band = SolidBand(BandParams(pot, sol, eos=eos, kT=0.01, md_rows=8, sph_rows=4, dt=0.005 / k))
        relax(band, 200 * k)
        s = thermal_average(band, "uniaxial", 1e-2, 1200 * k, every=5 * k)["series"]
        band.close()
        A = s["absorbed"][-1]
        out[k] = {**{row: float(np.abs(s[row]).max() / A) for row in LEDGER_SERIES[3:]},
                  "W_max": float(np.abs(s["work"]).max()), "A": float(A),
                  "residual_of_W": float(np.abs(s["residual"]).max() / np.abs(s["work"]).max())}
    return out


claim("handshake_kT_ledger_dt", "solid handshake, kT = 0.01: the integrators' row delta_int (1.57e-3 of A in the "
      "test band at dt = 0.005) falls 4.5x when dt halves: O(dt^2)",
      lambda m: Value(handshake_kT_ledger_dt(m)[1]["delta_int"] / handshake_kT_ledger_dt(m)[2]["delta_int"]),
      full=Within(3.0, 6.0), group="handshake")
claim("handshake_kT_ledger_dt_residual", "solid handshake, kT = 0.01: with the row booked the test band's residual "
      "W - dE - A - delta_int below 1e-6 of A at dt = 0.005 and 0.0025 (1.5e-12, 8.6e-12: round-off)",
      lambda m: Value(max(r["residual"] for r in handshake_kT_ledger_dt(m).values())), full=Within(hi=1e-6),
      group="handshake")
claim("handshake_kT_ledger_dt_sph", "solid handshake, kT = 0.01: the SPH's part of the row (7.5e-5 of A at "
      "dt = 0.005, 1.0e-4 at 0.0025) does not fall with the step",
      lambda m: Value(handshake_kT_ledger_dt(m)[1]["delta_sph"] / handshake_kT_ledger_dt(m)[2]["delta_sph"]),
      full=Within(0.4, 1.5), group="handshake")


@functools.lru_cache(maxsize=None)
def handshake_packet_jump(mode: str) -> dict:
    """The kT = 0 band of ``tests/mpi_runs.py`` ``band`` (a longitudinal packet of 4 s, amplitude 1e-4, set by
    :meth:`coupling.solid_band.SolidBand.set_motion` below the top coupling zone) run 3 time units at SPH steps
    of 0.05 and 0.025 (dt = 0.005, 10 and 5 sub-steps; about 30 s): per step the ledger's rows at the end, the
    SPH's part after the first step, and the largest |residual|."""
    from coupling.solid_band import BandParams, SolidBand, cold_solid
    from coupling.waves import md_packet
    from md.potentials import make_potential

    pot = make_potential("holian-lj")
    out = {}
    for sub in (10, 5):
        p = BandParams(pot, cold_solid(pot), md_rows=8, sph_rows=4, substeps=sub)
        b = SolidBand(p)
        lay, w = b.lay, 4 * p.s
        b.set_motion(*md_packet(b, "longitudinal", 2 * np.pi / w, lay.y_top - lay.overlap - lay.ghost - 1.5 * w,
                                w, 1e-4))
        res = 0.0
        for k in range(int(round(3.0 / (p.dt * sub)))):
            b.step()
            led = b.ledger()
            res = max(res, abs(led["residual"]))
            if k == 0:
                first = led["delta_sph"]
        b.close()
        out[sub] = {**led, "first_sph": first, "residual_max": res}
    return out


claim("handshake_set_motion_jump", "solid handshake: set_motion's jump of the slaved SPH particles, -3.32e-7 (SPH "
      "step 0.05) and -3.36e-7 (0.025) in the SPH's part of the row, all at the first step",
      lambda m: Value(max(abs(r["delta_sph"] / r["first_sph"] - 1.0) + abs(r["first_sph"] / -3.32e-7 - 1.0)
                          for r in handshake_packet_jump(m).values())),
      full=Within(hi=0.02), group="handshake")
claim("handshake_kT_bath_tested", "solid handshake, kT = 0.01: atoms of every weight class at the bath's kT "
      "within 5%",
      tested="tests/test_solid_handshake_kT.py::test_bath_holds_the_atoms_at_kT_by_weight", group="handshake")
claim("handshake_net_finite_strain_tested", "solid handshake: uniaxial net force -6.87 eps, the materials' "
      "second-order difference", tested="tests/test_solid_handshake.py::"
      "test_patch_net_force_at_finite_strain_is_the_materials_second_order_difference", group="handshake")
claim("handshake_bath_exact_tested", "fine-scale bath: the exact Ornstein-Uhlenbeck step at any rate, the coarse part "
      "untouched, equipartition over the fine space",
      tested="tests/test_bridging.py::test_bath_is_the_exact_ornstein_uhlenbeck_step_of_the_fine_motion",
      group="handshake")
claim("handshake_cauchy_born_tested", "Cauchy-Born law: the crystal's stress to 1e-12 at strains 1e-3 and +-3e-2, "
      "shear to 1e-11, hyperelastic, conserving; the isothermal constants kept at kT > 0",
      tested="tests/test_cauchy_born.py", group="handshake")


@functools.lru_cache(maxsize=None)
def cauchy_born_kT(mode: str) -> dict:
    """The Cauchy-Born law of the crystal at kT = 0.01 (:func:`solid`): its constant stress over the thermal
    pressure, its quadratic correction, and sigma_yy / (C11 eps) at eps = 3e-2."""
    import numpy as np

    from coupling.cauchy_born import ThermalPart, crystal_law
    from hybrid.handshake import crystal
    from md.potentials import make_potential
    from sph.material import cauchy_born_stress

    data, eos = crystal("holian-lj", 0.01, solid(mode, 0.01))
    th = ThermalPart(eos)
    law = crystal_law(make_potential("holian-lj"), data.rho, constants=(data.C11, data.C12, data.C66), eos=th,
                      kT=0.01)
    e_th = float(th.energy(data.rho, 0.01))
    F = np.diag([1.0, 1.03])
    out = np.empty((1, 4))
    cauchy_born_stress(law.params, F.reshape(1, 4), np.atleast_1d(th.pressure(data.rho / 1.03, e_th)), out)
    return {"sigma0_over_P_th": law.meta["sigma0"] / float(th.pressure(data.rho, e_th)),
            "correction": law.meta["correction"], "softening_3e-2": out[0, 3] / (data.C11 * 0.03)}


claim("cauchy_born_kT_balance", "Cauchy-Born law, kT = 0.01: the bonds' tension at the expanded lattice balances "
      "the Mie-Grueneisen thermal pressure to 1% (-0.5%)",
      lambda m: Value(abs(cauchy_born_kT(m)["sigma0_over_P_th"])), full=Within(hi=0.01), group="handshake")
claim("cauchy_born_kT_correction", "Cauchy-Born law, kT = 0.01: the quadratic correction below 0.2 in C11, C12, "
      "C66 (-0.03, +0.07, -0.05)", lambda m: Value(max(abs(c) for c in cauchy_born_kT(m)["correction"])),
      full=Within(hi=0.2), group="handshake")
claim("cauchy_born_kT_softening", "Cauchy-Born law, kT = 0.01: sigma_yy = 0.80 C11 eps at eps = 3e-2",
      lambda m: Value(cauchy_born_kT(m)["softening_3e-2"]), full=agree("0.80", 0.01), group="handshake")


@functools.lru_cache(maxsize=None)
def handshake_variants(mode: str) -> dict:
    """``python examples/solid_handshake_alternatives.py`` (about 6 min)."""
    from hybrid.handshake import alternatives

    return alternatives()


def _variant(m: str, name: str, packet: str, key: str) -> Value:
    return Value(handshake_variants(m)[name][packet][key])


claim("handshake_alt_none", "solid handshake without damping: R = 99.98% at 2 s",
      lambda m: _variant(m, "no damping", "2_longitudinal", "R"), full=agree("0.9998"), group="handshake")
claim("handshake_alt_fine", "solid handshake, fine-scale damping alone: R = 90.5% at 4 s",
      lambda m: _variant(m, "fine scale only", "4_longitudinal", "R"), full=agree("0.905"), group="handshake")
claim("handshake_alt_strong", "solid handshake, damping 2: T = 96.85% transverse at 8 s (below 97%)",
      lambda m: _variant(m, "damping 2", "8_transverse", "T"), full=agree("0.9685"), group="handshake")
