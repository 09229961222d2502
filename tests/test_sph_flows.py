"""The paper's SPH test flows at reduced size: heat conduction, Couette flow, Rayleigh-Benard set-up,
continuum references, config errors through the CLI, checkpoint/resume and blow-up handling."""

import json
import re

import h5py
import numpy as np
import pytest

from hybrid.cli import main
from hybrid.flows import analytic, cases, config, output, runner, validation

HEAT = """\
case = "heat_conduction"
[kernel]
name = "lucy"
dr = 2.5
[channel]
width = 3.0
spacing = 1.0
[walls.bottom]
y = 0.0
kT = 1.1
[walls.top]
y = 32.0
kT = 0.9
[fluid]
eos = "ideal-gas-2d"
rho = 1.0
kT = 1.0
eta = 0.5
kappa = 0.5
[run]
dt = 0.6
steps = 2300
snapshot_every = 500
"""

COUETTE = """\
case = "couette"
[kernel]
name = "{kernel}"
dr = 2.5
[channel]
width = 3.0
spacing = 1.0
walls = "{walls}"
[walls.bottom]
y = 0.0
kT = 1.0
u = -0.3
[walls.top]
y = {H}
kT = 1.0
u = 0.3
[fluid]
eos = "ideal-gas-2d"
rho = 1.0
kT = 1.0
eta = {eta}
kappa = {eta}
background_pressure = {Pb}
[run]
dt = {dt}
steps = {steps}
snapshot_every = {every}
[analysis]
times = {times}
window = {window}
"""


def _couette(H, Re, fractions, end, kernel="lucy", walls="extrapolated", Pb='"auto"', window=0.0):
    """A Couette case at Re = 2 u H/nu (u = 0.3), start-up profiles at t nu/H^2 = ``fractions``,
    ``end`` diffusion times H^2/nu long, dt near the stable estimate."""
    nu = 2 * 0.3 * H / Re
    tau = H * H / nu
    dt = min(0.45, 0.35 / nu)  # sound (0.47 at dr = 2.5) or the pair viscosity (0.36/nu)
    steps = int(round(end * tau / dt))
    times = [round(f * tau / dt) * dt for f in fractions]
    return COUETTE.format(kernel=kernel, walls=walls, H=float(H), eta=nu, Pb=Pb, dt=dt, steps=steps,
                          every=steps, times=[round(t, 9) for t in times], window=window * tau)


def _write(tmp_path, text, name="case.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _run(tmp_path, text, name="case.toml", steps=None):
    cfg = config.load(_write(tmp_path, text, name))
    out = tmp_path / (name[:-5] + ".h5")
    runner.run_flow(cfg, out, steps=steps, progress=False, command_line="pytest")
    return output.Run(out)


# -- continuum references -------------------------------------------------------------------------

def test_rigid_rigid_onset_matches_chandrasekhar_and_the_box_modes():
    Ra_c, k_c = analytic.critical_rayleigh()
    assert Ra_c == pytest.approx(1707.762, abs=0.01) and k_c == pytest.approx(3.117, abs=0.001)
    # aspect ratio 2, periodic: two rolls at k = pi/H, four rolls at k = 2 pi/H (the numbers)
    assert analytic.neutral_rayleigh(np.pi) == pytest.approx(1707.9, abs=0.05)
    assert analytic.neutral_rayleigh(2 * np.pi) == pytest.approx(3784, abs=0.5)


def test_row_zigzag_sees_alternate_rows_and_not_smooth_motion():
    n = np.arange(23)
    smooth = 0.3 + 0.02 * n                                   # rows moving and stretching together
    assert validation.row_zigzag(smooth) == pytest.approx(0.0, abs=1e-15)
    assert validation.row_zigzag(smooth + 0.05 * (-1.0) ** n) == pytest.approx(0.05, rel=1e-12)
    pair = np.zeros(23)
    pair[[16, 18]], pair[17] = 0.1, -0.1                        # three rows pairing near the top
    assert validation.row_zigzag(smooth + pair) == pytest.approx(0.1, rel=1e-12)


def test_couette_series_solves_the_diffusion_problem():
    H, nu, ub, ut = 10.0, 0.7, -0.4, 0.9
    y = np.linspace(0.5, 9.5, 19)
    t, h = 3.0, 1e-3
    u = lambda yy, tt: analytic.couette_startup(yy, tt, H, nu, ub, ut)  # noqa: E731
    dudt = (u(y, t + h) - u(y, t - h)) / (2 * h)
    d2u = (u(y + h, t) - 2 * u(y, t) + u(y - h, t)) / h ** 2
    np.testing.assert_allclose(dudt, nu * d2u, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(u(np.array([0.0, H]), 1.0), [ub, ut], atol=1e-14)
    np.testing.assert_allclose(u(y, 1e-4), 0.0, atol=1e-12)  # at rest away from the walls
    np.testing.assert_allclose(u(y, 1e4), analytic.couette_profile(y, H, ub, ut), atol=1e-14)


def test_viscous_heating_parabola_and_ideal_gas_thermodynamics():
    H, eta, kappa, ub, ut, Tb, Tt = 8.0, 1.5, 0.6, -0.2, 0.3, 1.1, 0.95
    T = lambda y: analytic.viscous_heating_profile(y, H, eta, kappa, ub, ut, Tb, Tt)  # noqa: E731
    y, h = np.linspace(1, 7, 7), 1e-3
    np.testing.assert_allclose(kappa * (T(y + h) - 2 * T(y) + T(y - h)) / h ** 2,
                               -eta * ((ut - ub) / H) ** 2, rtol=1e-6)
    np.testing.assert_allclose(T(np.array([0.0, H])), [Tb, Tt], atol=1e-15)
    assert T(H / 2) - 0.5 * (Tb + Tt) == pytest.approx(analytic.viscous_heating_rise(eta, kappa, ub, ut))
    from sph import IdealGas2D

    th = analytic.thermodynamics(IdealGas2D(), 0.9, 1.3)  # alpha = 1/T, c_p = c_v + 1 = 2, c^2 = 2T
    assert (th.alpha, th.cp, th.cv, th.c ** 2) == pytest.approx((1 / 1.3, 2.0, 1.0, 2.6), rel=1e-8)


# -- the flows ------------------------------------------------------------------------------------

def test_heat_conduction_reaches_the_linear_profile(tmp_path):
    """Walls at 1.02 / 0.98: the interior within 0.5 % of dT of the linear profile between the wall
    surfaces, the fitted line meeting the wall temperatures within 0.1 spacing of them.  The small dT keeps the rows' thermal stretch at
    +-2 %: the conduction sum of Lucy's function at 2.5 spacings changes by 8 % per 20 % stretch, a
    bow of 0.8 % of dT at 1.1 / 0.9 (README)."""
    run = _run(tmp_path, HEAT.replace("kT = 1.1", "kT = 1.02").replace("kT = 0.9", "kT = 0.98"))
    fig = validation.validate(run)
    assert fig["dev_T"] < 0.5  # interior (one dr from each wall), % of the temperature difference
    assert np.abs(fig["delta"]).max() < 0.1
    assert fig["vmax"] < 1e-4 and fig["last_change_T"] < 0.05  # at rest and steady
    from hybrid.flows import plots

    (png,) = plots.plot_run(run, fig, tmp_path / "heat")
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize("kernel", ["lucy", "monaghan"])
def test_couette_startup_follows_the_series_with_the_walls_on_their_surfaces(tmp_path, kernel):
    """Re = 50, H = 32: every row beyond dr from the walls within 1 % of u of the series solution
    (walls at y = 0 and H, no fitted offset) at t nu/H^2 = 0.02, 0.05, 0.1, with the background
    pressure that removes the lattice's shear stiffness.  Without it the lattice's elastic shear
    wave runs ahead of the diffusion, and the paper's fixed wall values act about half a
    spacing behind the surface: the same case is then several % of u off."""
    run = _run(tmp_path, _couette(32, 50, [0.02, 0.05, 0.1], 0.1, kernel))
    fig = validation.validate(run)
    assert [round(s["t_nu_H2"], 3) for s in fig["startup"]] == [0.02, 0.05, 0.1]
    for s in fig["startup"]:
        assert s["dev"] < 1.0, s
    shown = json.loads(json.dumps(validation.json_figures("couette", fig)))  # what `hybrid run --json` prints
    assert set(shown) == {"startup", "steady", "heating", "wall_offset"}
    assert [s["dev"] for s in shown["startup"]] == [s["dev"] for s in fig["startup"]]
    for name, kw, low in (("stiff", dict(Pb=0.0), 3.0), ("fixed", dict(walls="fixed"), 2.0)):
        fig = validation.validate(_run(tmp_path, _couette(32, 50, [0.05], 0.05, kernel, **kw), f"{name}.toml"))
        assert fig["startup"][0]["dev"] > low, (kw, fig["startup"][0])


def test_couette_steady_profile_and_viscous_heating(tmp_path):
    """Re = 50, H = 32, 0.7 H^2/nu: the velocity linear between the wall surfaces within 0.5 % of u,
    the interior's line meeting the wall speeds within 0.1 spacing of the surfaces, the temperature on
    the viscous-heating parabola within 5 % of its rise (interior, one dr from the walls)."""
    run = _run(tmp_path, _couette(32, 50, [], 0.7, window=0.07))
    fig = validation.validate(run)
    assert fig["dev_u"] < 0.5 and fig["linearity_u"] < 0.5
    assert np.abs(fig["delta"]).max() < 0.1
    assert fig["dev_heating"] < 5.0
    assert fig["rise_sph"] == pytest.approx(fig["rise"], rel=0.05)


def test_rayleigh_benard_starts_in_hydrostatic_balance(tmp_path):
    """The conduction state: rows balanced so that every fluid acceleration vanishes, T that of
    the linear-stability solver's conduction state of constant chi (tests/test_rb_stability.py)."""
    text = HEAT.replace('"heat_conduction"', '"rayleigh_benard"').replace('name = "lucy"', 'name = "cusp"')
    text = text.replace("kT = 1.0\neta = 0.5\nkappa = 0.5", "g = 0.01\nnu = 0.05\nchi = 0.05")
    text = text.replace("width = 3.0", "width = 6.0").replace("y = 32.0", "y = 12.0")
    flow = cases.build(config.load(_write(tmp_path, text)))
    from sph import SPHSystem

    f = SPHSystem(flow.state, flow.params).fields(flow.state.pack())
    fl = flow.state.fluid
    assert np.abs(f.accel[fl]).max() < 1e-12
    y = flow.y(flow.state.x)[fl]
    from hybrid.flows.stability import Layer, base_state

    np.testing.assert_allclose(f.kT[fl], base_state(Layer.from_config(flow.cfg)).temperature(y), rtol=1e-12)
    assert f.rho[fl][np.argmax(y)] > f.rho[fl][np.argmin(y)]  # cold and compressed at the top
    ref = flow.reference
    assert ref["Ra"] == pytest.approx(0.01 * 1.0 * 0.2 * 12 ** 3 / (0.05 * 0.05 / 2), rel=1e-6)


# -- checkpoints, blow-ups, bad input ------------------------------------------------------------

SMALL = HEAT.replace("y = 32.0", "y = 10.0").replace("steps = 2300", "steps = 60").replace(
    "snapshot_every = 500", "snapshot_every = 20\nsample_every = 5")


def test_resume_from_a_checkpoint_reproduces_the_uninterrupted_run(tmp_path):
    whole = _run(tmp_path, SMALL, "whole.toml")
    part = _run(tmp_path, SMALL, "part.toml", steps=40)
    assert part.steps == [0, 20, 40]
    part = _run(tmp_path, SMALL, "part.toml")  # same file: continues from step 40
    assert part.steps == whole.steps == [0, 20, 40, 60] and len(part.runs) == 2
    a, b = whole.snapshot(), part.snapshot()
    for key in output.FIELDS:
        np.testing.assert_array_equal(a[key], b[key])
    for key in output.SERIES:
        np.testing.assert_array_equal(whole.series[key], part.series[key])


def test_run_json_prints_the_figures_as_one_object(tmp_path, capsys):
    path = _write(tmp_path, SMALL, "small.toml")
    code = main(["run", str(path), "--out", str(tmp_path / "small.h5"), "--quiet", "--no-plots", "--json"])
    out = capsys.readouterr().out
    fig = json.loads(out)  # stdout holds the object and nothing else
    assert code == 0 and set(fig) == {"dev_T", "wall_offset"} and len(fig["wall_offset"]) == 2
    assert fig["dev_T"] == pytest.approx(validation.validate(output.Run(tmp_path / "small.h5"))["dev_T"])


def test_resume_refuses_a_changed_config(tmp_path, capsys):
    _run(tmp_path, SMALL, "a.toml")
    changed = _write(tmp_path, SMALL.replace("eta = 0.5", "eta = 0.6"), "b.toml")
    code = main(["run", str(changed), "--out", str(tmp_path / "a.h5"), "--quiet", "--no-plots"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "[fluid] eta" in err


def test_blow_up_stops_with_the_step_and_keeps_the_last_good_snapshot(tmp_path, capsys):
    text = SMALL.replace("dt = 0.6", "dt = 3.0\ncheck_dt = false").replace("snapshot_every = 20",
                                                                         "snapshot_every = 2")
    path = _write(tmp_path, text, "blow.toml")
    out = tmp_path / "blow.h5"
    code = main(["run", str(path), "--out", str(out), "--quiet", "--no-plots"])
    err = capsys.readouterr().err.strip()
    assert code == 3 and "\n" not in err
    step = int(re.search(r"step (\d+):", err).group(1))
    run = output.Run(out)
    assert run.steps[-1] < step and f"up to step {run.steps[-1]}" in err and "reduce [run] dt" in err
    with h5py.File(out) as f:
        assert all(np.all(np.isfinite(f["snapshots"][k]["e"][...])) for k in f["snapshots"])


@pytest.mark.parametrize("old, new, key", [
    ("eta = 0.5", "eta = 0.5\nzeta = 1.0", r"\[fluid\] zeta: unknown key"),
    ("kappa = 0.5\n", "", r"\[fluid\] kappa: missing parameter"),
    ("eta = 0.5", "eta = -1", r"\[fluid\] eta: must be >= 0, got -1"),
    ("kappa = 0.5", "kappa = -0.5", r"\[fluid\] kappa: must be >= 0, got -0.5"),
    ('name = "lucy"', 'name = "gauss"', r"\[kernel\] name: must be one of monaghan, lucy, cusp"),
    ("y = 32.0", "y = -4.0", r"\[walls.top\] y: must be above the bottom wall .*overlap"),
    ("y = 32.0", "y = 3.0", r"\[walls.top\] y: must be >= bottom y \+ 2 dr"),
    ("dt = 0.6", "dt = 2.0", r"\[run\] dt: must be <= 0.70\d* \(stable limit set by sound"),
    ("steps = 2300\n", "", r"\[run\] steps: missing parameter"),
    ("[run]", "[runs]", r"runs: unknown key"),
])
def test_config_errors_are_one_line_naming_the_key(tmp_path, capsys, old, new, key):
    assert old in HEAT
    path = _write(tmp_path, HEAT.replace(old, new, 1), "bad.toml")
    code = main(["run", str(path), "--out", str(tmp_path / "bad.h5"), "--quiet", "--no-plots"])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err
    assert re.search(r"^hybrid: error: bad\.toml: " + key, err), err
