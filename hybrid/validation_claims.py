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


# --------------------------------------------------------------------------- SPH flows
@functools.lru_cache(maxsize=None)
def flow(case: str) -> dict:
    """Run ``examples/<case>.toml`` to its end and return its validation figures (deterministic:
    the same in both modes; only the heat-conduction case is short enough for quick mode)."""
    from hybrid.flows import config, output, runner, validation

    cfg = config.load(EXAMPLES / f"{case}.toml")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / f"{case}.h5"
        runner.run_flow(cfg, out, progress=False, command_line="hybrid validate physics")
        return validation.validate(output.Run(out))


claim("heat_conduction_dev", "interior deviation 1.48 % of dT",  # the whole case: 20 s, so also quick
      lambda m: Value(flow("heat_conduction")["dev_T"]), agree("1.48"), agree("1.48"), group="flows")
claim("couette_steady", "steady 0.78 % of u", lambda m: Value(flow("couette")["dev_u"]), agree("0.78"),
      group="flows")
claim("couette_heating", "viscous heating 2.8 % of its rise", lambda m: Value(flow("couette")["dev_heating"]),
      agree("2.8"), group="flows")
for _k, _ref in enumerate(("1.8", "1.1", "0.9")):
    claim(f"couette_startup_{_k + 1}", f"start-up vs series {_ref} % of u (time {_k + 1} of 3)",
          functools.partial(lambda m, k: Value(flow("couette")["startup"][k]["dev"]), k=_k), agree(_ref),
          group="flows")
claim("flows_short_versions", "heat conduction < 2 %, Couette < 2 % (shorter channels)",
      tested="tests/test_sph_flows.py", group="flows")
for _ra, _case, _rolls in (("1000", "rayleigh_benard_ra1000", False), ("1500", "rayleigh_benard_ra1500", False),
                           ("2000", "rayleigh_benard_ra2000", False), ("3000", "rayleigh_benard_ra3000", False),
                           ("5000", "rayleigh_benard_ra5000", True), ("7000", "rayleigh_benard_ra7000", True),
                           ("1e4", "rayleigh_benard", True), ("1e5", "rayleigh_benard_ra1e5", True)):
    claim(f"rb_ra{_ra}", f"Ra = {_ra}: {'rolls' if _rolls else 'decay'}",
          functools.partial(lambda m, c: Value(float(flow(c)["convecting"]), 0.0,
                                               f"Nu {flow(c)['Nu_end']:.3f}, kinetic energy end/start "
                                               f"{flow(c)['ke_end'] / flow(c)['ke_start']:.1e}"), c=_case),
          Flag(_rolls), group="flows")
claim("rb_nusselt_1e4", "Nu = 2.36 at Ra = 1e4", lambda m: Value(flow("rayleigh_benard")["Nu_end"]),
      agree("2.36"), group="flows")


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


def demo_channel(command: str):
    """The channel of ``hybrid demo COMMAND`` with the command line's defaults (they differ from
    :class:`coupling.channel.ChannelParams`'s, e.g. an MD zone 20 high, not 12)."""
    import argparse

    from hybrid.commands import demo

    parser = argparse.ArgumentParser()
    demo.register(parser.add_subparsers())
    return demo._channel(parser.parse_args(["demo", command]))


@functools.lru_cache(maxsize=None)
def coupled_heat(mode: str) -> dict:
    """``hybrid demo coupled-heat`` (walls 1.2 / 0.8; warm-up 100 + 20 x 100; quick 100 + 4 x 50:
    the same warm-up, about 8 thermal relaxation times H^2/pi^2 chi, so both measure the steady state)."""
    from coupling.experiments import HeatDemo, run_heat

    kw = {} if mode == "full" else {"blocks": 4, "block_time": 50.0}
    demo = HeatDemo(channel=demo_channel("coupled-heat"), **kw)
    return run_heat(demo, edge_force())["values"]


@functools.lru_cache(maxsize=None)
def coupled_couette(mode: str) -> dict:
    """``hybrid demo coupled-couette`` (U = 1.5, 4 start-ups of 100, settle 100, 16 x 100;
    quick: 2 start-ups of 100, settle 100, 4 x 50)."""
    from coupling.experiments import CouetteDemo, run_couette

    kw = {} if mode == "full" else {"runs": 2, "blocks": 4, "block_time": 50.0}
    demo = CouetteDemo(channel=demo_channel("coupled-couette"), **kw)
    return run_couette(demo, edge_force())["values"]


def _v(values: dict, key: str, scale: float = 1.0) -> Value:
    return Value(scale * float(values[key]), scale * float(values[key + "_err"]))


for _key, _text, _ref, _err in (
        ("Q_hot", "Q = 0.0632 +- 0.0036 (hot wall)", "0.0632", 0.0036),
        ("Q_interface", "Q = 0.0635 +- 0.0032 (interface)", "0.0635", 0.0032),
        ("Q_cold", "Q = 0.0635 +- 0.0026 (cold wall)", "0.0635", 0.0026),
        ("flux_ratio", "MD/SPH interior flux 0.995 +- 0.053", "0.995", 0.053),
        ("kappa_md", "kappa_MD 6.43 +- 0.59", "6.43", 0.59),
        ("jump", "interface jump -0.001 +- 0.010", "-0.001", 0.010)):
    claim(f"coupled_heat_{_key}", _text, functools.partial(lambda m, k: _v(coupled_heat(m), k), k=_key),
          agree(_ref, _err), agree(_ref, _err), group="coupling")
claim("coupled_heat_kapitza", "Kapitza jump at the hot MD wall -0.09",
      lambda m: Value(coupled_heat(m)["T_md_at_wall"] - 1.2), agree("-0.09"), group="coupling")
for _key, _text, _ref, _err in (
        ("stress_ratio", "shear stress MD/SPH 0.991 +- 0.019", "0.991", 0.019),
        ("eta_md", "eta_MD = 1.221 +- 0.046", "1.221", 0.046),
        ("eta_sph", "SPH zone's eta 1.454 +- 0.055", "1.454", 0.055),
        ("jump", "interface jump -0.007 +- 0.020", "-0.007", 0.020)):
    claim(f"coupled_couette_{_key}", _text, functools.partial(lambda m, k: _v(coupled_couette(m), k), k=_key),
          agree(_ref, _err), agree(_ref, _err), group="coupling")


def _startup_single(mode: str) -> Value:
    r = 100 * np.asarray(coupled_couette(mode)["rms_single"])
    return Value(float(r.mean()), float(r.std(ddof=1) / math.sqrt(r.size)), " ".join(f"{x:.1f}" for x in r))


def _startup_ensemble(mode: str, key: str) -> Value:
    """Ensemble (or bias) RMS in %; error: the run-to-run scatter of the single-run RMS over sqrt(runs)."""
    v = coupled_couette(mode)
    r = 100 * np.asarray(v["rms_single"])
    return Value(100 * float(v[key]), float(r.std(ddof=1) / math.sqrt(r.size)))


# 9.1-10.3 % over 4 runs: mean 9.85, scatter ~0.55, standard error of the mean 0.28
claim("coupled_couette_startup_single", "start-up RMS 9.1-10.3 % per run",
      _startup_single, Agree(9.85, 0.28, 0.05), Agree(9.85, 0.28, 0.05), group="coupling")
claim("coupled_couette_startup_ensemble", "start-up RMS 5.6 % for 4 runs",
      lambda m: _startup_ensemble(m, "rms_ensemble"), agree("5.6"), group="coupling")
claim("coupled_couette_startup_bias", "start-up bias part 2.6 %",
      lambda m: _startup_ensemble(m, "rms_bias"), agree("2.6"), group="coupling")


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
      lambda m: Value(lyapunov_zeros(m)["smallest_nonzero"], lyapunov_zeros(m)["smallest_nonzero_err"]),
      full=agree("0.0094", 0.0018), group="lyapunov")
claim("lyapunov_sph_gap", "SPH gas: gap ratio 4.1 +- 0.8",
      lambda m: Value(lyapunov_zeros(m)["gap"], lyapunov_zeros(m)["gap_err"]), full=agree("4.1", 0.8),
      group="lyapunov")


# --------------------------------------------------------------------------- pulse reflection
@functools.lru_cache(maxsize=None)
def pulse(mode: str) -> dict:
    """``python examples/coupled_pulse.py --runs 32``: lambda = 2, 4, 8 dr (dr = 2.5)."""
    from coupling.pulse import pulse_reflection

    return {row["lam"]: row for row in pulse_reflection([5.0, 10.0, 20.0], runs=32)["rows"]}


def _reflected(mode: str, lam: float) -> Value:
    row = pulse(mode)[lam]
    return Value(row["R"], 2.0 * abs(row["r_rel"]) * row["r_rel_se"])


for _lam, _ref, _err in ((5.0, "0.065", 0.010), (10.0, "0.054", 0.010), (20.0, "0.045", 0.006)):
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
    """``hybrid demo crack --quasistatic`` with its defaults (h = 40, L = 160, 4 seeds; ~7 min)."""
    from hybrid.crack import CrackParams, run_crack

    return run_crack(CrackParams(), quasistatic_bound=True)["summary"]


claim("crack_eps_init", "crack: initiation strain 0.04085 +- 0.00005 (4 seeds)",
      lambda m: Value(crack(m)["eps_init"], crack(m)["eps_init_err"]), full=agree("0.04085", 0.00005),
      group="crack")
claim("crack_eps_griffith", "crack: Griffith strain 0.0346", lambda m: Value(crack(m)["eps_griffith"]),
      full=agree("0.0346"), group="crack")
claim("crack_eps_plus", "crack: lattice-trapping bound eps_+ = 0.0407", lambda m: Value(crack(m)["eps_plus"]),
      full=agree("0.0407"), group="crack")
claim("crack_speed", "crack: speed 0.210 +- 0.003 c_R",
      lambda m: Value(crack(m)["v_tip_over_cR"], crack(m)["v_tip_over_cR_err"]), full=agree("0.210", 0.003),
      group="crack")
claim("crack_small_strip", "crack: eps_G < eps_init < 2 eps_G, ledger residual ~ dt^2",
      tested="tests/test_crack.py::test_initiation_above_griffith_and_json", group="crack")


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
claim("sph_solid_plate", "SPH solid: 80 x 4 plate 0.26-0.33% below the thin-plate frequency",
      tested="tests/test_sph_solid.py::test_clamped_plate_rings_at_the_thin_plate_frequency", group="sph")


# --------------------------------------------------------------------------- solid handshake
@functools.lru_cache(maxsize=None)
def wave_table(mode: str) -> dict:
    """``hybrid demo wave-transmission`` with its defaults (lambda = 2..32 s; about 25 min)."""
    from hybrid.handshake import WAVELENGTHS, band_params
    from hybrid.handshake import wave_table as table

    return table(band_params(), WAVELENGTHS)


@functools.lru_cache(maxsize=None)
def solid_patch(mode: str) -> dict:
    """``hybrid demo solid-patch`` with its defaults (about 12 min)."""
    from hybrid.handshake import band_params, patch_suite

    return patch_suite(band_params())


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
claim("handshake_patch_net", "solid handshake: net force on the band < 1e-6 sigma L_x at strain 1e-7 (-8.6e-7)",
      lambda m: Value(abs(solid_patch(m)["modes"]["uniaxial"]["forces_small"]["net"])), full=Within(hi=1e-6),
      group="handshake")
claim("handshake_patch_stress", "solid handshake: static stress continuous within 1% (0.73% at most)",
      lambda m: Value(max(max(r["profile"]["md_deviation"], r["profile"]["sph_deviation"])
                          for r in solid_patch(m)["modes"].values())), full=Within(hi=0.0073 + 5e-5),
      group="handshake")
claim("handshake_patch_drift", "solid handshake: held 100 transit times, drift below 1e-11 sigma",
      lambda m: Value(max(r["hold"]["drift"] for r in solid_patch(m)["modes"].values())), full=Within(hi=1e-11),
      group="handshake")
claim("handshake_ledger", "solid handshake: driven ramp W - dE - A below 1e-8 of W (5.9e-9)",
      lambda m: Value(max(abs(r["ramp"]["residual_over_work"]) for r in solid_patch(m)["modes"].values())),
      full=Within(hi=1e-8), group="handshake")
claim("handshake_patch_tested", "solid handshake: patch net force, 1% stress, no drift, ledger 1e-6, overlap once",
      tested="tests/test_solid_handshake.py::test_ramp_ledger_closes_and_counts_the_overlap_once", group="handshake")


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
