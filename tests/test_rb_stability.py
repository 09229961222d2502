"""The linear-stability solver of the compressible Rayleigh-Benard layer (hybrid.flows.stability):
Boussinesq limits against Chandrasekhar's numbers, the superadiabatic threshold of a thin
compressible layer (Spiegel & Veronis), the acoustic boundary layer (Kirchhoff), the conduction
state of constant chi, spectral convergence; the SPH case starting from that conduction state;
the roll-growth fit of the validation."""

import numpy as np
import pytest

from hybrid.flows import config, stability, validation
from sph import IdealGas2D, KinematicTransport


def _layer(eps=1e-4, g=1e-7, nu=1.0, walls="rigid"):
    """Ideal gas at rho = kT = 1 between walls at 1 +- eps, H = 1 (Pr = nu/chi_p, chi_p = chi/2)."""
    return stability.Layer(IdealGas2D(), KinematicTransport(nu=nu, chi=2.0), g=g, H=1.0, rho_mean=1.0,
                           T_bottom=1 + eps, T_top=1 - eps, walls=walls)


def test_boussinesq_limit_rigid_walls_is_1707_76_at_3_117():
    # Chandrasekhar (1961) table III / Reid & Harris (1958): Ra_c = 1707.762 at a = 3.1163
    c = stability.critical(_layer())
    assert c["Ra_superadiabatic_c"] == pytest.approx(1707.762, abs=0.01)
    assert c["kH_c"] == pytest.approx(3.1163, abs=5e-4)
    # stationary onset: the neutral Rayleigh number does not depend on the Prandtl number
    k = c["k_c"]
    f = _layer().mean_state()
    ra7 = stability.neutral_rayleigh(_layer(nu=7.0), k) * f["Ra_superadiabatic"] / f["Ra"]
    assert ra7 == pytest.approx(c["Ra_superadiabatic_c"], rel=1e-6)


def test_boussinesq_limit_stress_free_walls_is_27_pi4_over_4():
    c = stability.critical(_layer(walls="free"))
    assert c["Ra_superadiabatic_c"] == pytest.approx(27 * np.pi ** 4 / 4, rel=1e-5)   # 657.511
    assert c["kH_c"] == pytest.approx(np.pi / np.sqrt(2), abs=1e-4)


def test_thin_compressible_layer_onsets_at_superadiabatic_1708():
    # dT/T = 0.02, adiabatic drop g H/c_p = half of dT: Ra at the onset doubles, the
    # superadiabatic Ra stays Boussinesq (Spiegel & Veronis 1960)
    eps = 0.01
    layer = _layer(eps=eps, g=0.5 * 2 * eps * 2.0)   # c_p = 2
    assert layer.mean_state()["dT_adiabatic"] == pytest.approx(eps, rel=1e-8)
    c = stability.critical(layer)
    assert c["Ra_superadiabatic_c"] == pytest.approx(1707.76, rel=2e-4)
    assert c["Ra_c"] == pytest.approx(2 * 1707.76, rel=2e-4)


def test_horizontal_sound_wave_has_the_thermal_boundary_layer_of_isothermal_walls():
    r"""Stress-free isothermal walls, uniform gas: the wave along x (uniform across) loses heat to
    the walls through layers of depth delta = sqrt(2 chi_p/omega); the compressibility they add
    gives omega = c k [1 - (gamma - 1)(1 - i) delta/(2H)] (Kirchhoff), plus the bulk damping
    k^2 (nu + (gamma - 1) chi_p)/2 (2D, no bulk viscosity)."""
    s, k, n = 1e-4, 2.0, 48
    layer = _layer(eps=1e-6, g=1e-6, walls="free")
    sig = stability.spectrum(layer, k, s, n)
    c, gm1 = np.sqrt(2.0), 1.0                      # 2D ideal gas at kT = 1: gamma = 2
    nu, chi_p = s * 1.0, s * 1.0
    omega = c * k
    delta = np.sqrt(2 * chi_p / omega)
    mode = sig[np.argmin(np.abs(sig.imag - omega))]
    bl = gm1 * delta / 2                           # H = 1
    assert (omega - mode.imag) / omega == pytest.approx(bl, rel=0.03)
    assert -mode.real == pytest.approx(omega * bl + k * k * (nu + gm1 * chi_p) / 2, rel=0.03)


def test_shear_waves_of_the_kelvin_voigt_layer_are_exact():
    """With a shear modulus G the uniform layer between stress-free walls carries the transverse
    waves psi = sin(n pi y/H) e^(ikx), divergence-free (no pressure, no heat): sigma^2 + nu K^2 sigma
    + (G/rho) K^2 = 0, K^2 = k^2 + (n pi/H)^2; and no spurious neutral mode."""
    G, k, s = 0.05, 2.0, 1e-2
    layer = stability.Layer(IdealGas2D(), KinematicTransport(nu=1.0, chi=2.0), g=1e-6, H=1.0, rho_mean=1.0,
                            T_bottom=1 + 1e-6, T_top=1 - 1e-6, walls="free", shear_modulus=G)
    sig = stability.spectrum(layer, k, s)
    for n in (1, 2, 3):
        K2 = k * k + (n * np.pi) ** 2
        exact = -s * K2 / 2 + 1j * np.sqrt(G * K2 - (s * K2 / 2) ** 2)
        assert np.min(np.abs(sig - exact)) < 1e-9 * abs(exact)
    assert np.min(np.abs(sig)) > 1e-3


def test_conduction_state_of_constant_chi_is_geometric_and_hydrostatic():
    # kappa = rho c_v chi with rho T = P nearly uniform: (P chi ln T')' = 0 -> T = T_b (T_t/T_b)^(y/H)
    layer = stability.Layer(IdealGas2D(), KinematicTransport(nu=1.0, chi=2.0), g=1e-9, H=1.0, rho_mean=1.0,
                            T_bottom=1.4, T_top=0.6)
    b = stability.base_state(layer)
    np.testing.assert_allclose(b.T, 1.4 * (0.6 / 1.4) ** b.y, rtol=1e-9)
    assert b.w @ b.rho == pytest.approx(1.0, rel=1e-12)
    # with gravity: P' = -rho g checked on an independent fine grid by the trapezoid rule
    heavy = stability.Layer(IdealGas2D(), KinematicTransport(nu=1.0, chi=2.0), g=0.2, H=1.0, rho_mean=1.0,
                            T_bottom=1.4, T_top=0.6)
    b = stability.base_state(heavy)
    from scipy.interpolate import BarycentricInterpolator

    y = np.linspace(0, 1, 2001)
    rho, P = BarycentricInterpolator(b.y, b.rho)(y), BarycentricInterpolator(b.y, b.P)(y)
    drop = np.concatenate([[0.0], np.cumsum(0.5 * (rho[1:] + rho[:-1]) * np.diff(y))]) * 0.2
    np.testing.assert_allclose(P[0] - P, drop, atol=1e-7)
    q = -b.kappa * (b.D @ b.T)
    np.testing.assert_allclose(q, q.mean(), rtol=1e-9)   # uniform conduction flux


def test_collocation_converges_spectrally_for_the_stratified_case_layer():
    """The layer of examples/rayleigh_benard.toml (density 0.67-1.43): the neutral Ra of the box's
    two rolls converges geometrically in the collocation order n."""
    layer = stability.Layer.from_config(config.load(_example("rayleigh_benard.toml")))
    ra = {n: stability.neutral_rayleigh(layer, np.pi / 20, n) for n in (8, 10, 12, 16, 32)}
    err = [abs(ra[n] - ra[32]) / ra[32] for n in (8, 10, 12, 16)]
    assert err[0] > 30 * err[1] > 900 * err[2] and err[3] < 1e-10, err
    assert err[0] < 1e-4


def _example(name):
    from pathlib import Path

    return Path(__file__).resolve().parent.parent / "examples" / name


def test_rayleigh_benard_case_starts_in_the_solvers_conduction_state_and_balanced_on_a_hexagonal_lattice(tmp_path):
    """The SPH rates of the initial state: rows in exact hydrostatic balance (hexagonal lattice,
    whose column and row spacings differ), and interior heating rates several times smaller
    than on the linear profile, which is not the conduction state of constant chi."""
    from hybrid.flows import analytic, cases
    from sph import SPHSystem

    text = _example("rayleigh_benard.toml").read_text()
    text = text.replace("width = 40.0", "width = 8.0").replace("amplitude = 1e-3", "amplitude = 0.0")
    text = text.replace("noise = 1e-6", "noise = 0.0")
    path = tmp_path / "rb.toml"
    path.write_text(text)
    cfg = config.load(path)
    flow = cases.build(cfg)
    f = SPHSystem(flow.state, flow.params).fields(flow.state.pack())
    fl = flow.state.fluid
    assert np.abs(f.accel[fl]).max() < 1e-12
    y = flow.y(flow.state.x)[fl]
    inside = (y > cfg.kernel.dr) & (y < cfg.height - cfg.kernel.dr)
    scale = cfg.fluid.chi * 0.8 / cfg.height ** 2
    st = flow.state.copy()
    st.e[fl] = analytic.fluid_energy(cfg.eos(), f.rho[fl], analytic.conduction_profile(y, cfg.height, 1.4, 0.6))
    linear = SPHSystem(st, flow.params).fields(st.pack())
    assert np.abs(f.de_dt[fl][inside]).max() < 0.25 * scale < 0.3 * np.abs(linear.de_dt[fl][inside]).max()
    assert flow.reference["Ra_c"] == pytest.approx(1707.2, abs=0.1)


def test_hybrid_run_json_prints_the_rayleigh_benard_figures(tmp_path, capsys):
    import json

    from hybrid.cli import main

    text = _example("rayleigh_benard.toml").read_text().replace("width = 40.0", "width = 8.0")
    text = text.replace("snapshot_every = 300", "snapshot_every = 10")
    path = tmp_path / "rb.toml"
    path.write_text(text)
    code = main(["run", str(path), "--out", str(tmp_path / "rb.h5"), "--steps", "100", "--json", "--quiet",
                 "--no-plots"])
    fig = json.loads(capsys.readouterr().out)
    assert code == 0
    assert set(fig) == {"Ra", "Ra_superadiabatic", "Ra_c", "Ra_superadiabatic_c", "growth_rate",
                        "growth_rate_linear", "convects", "Nu", "Nu_err", "rolls"}
    assert fig["Ra"] == pytest.approx(1e4, rel=1e-4) and fig["Ra_c"] == pytest.approx(1707.2, abs=0.1)
    assert fig["growth_rate"] is None and fig["convects"] is False   # 0.01 H^2/chi_p: no linear stage to fit
    assert fig["growth_rate_linear"] < -100   # two rolls in a width of 8: kH = 5 pi, far beyond the unstable band


def test_roll_growth_recovers_a_damped_oscillation_and_a_growing_exponential():
    tau = 100.0
    t = np.arange(200) * 0.5
    osc = 1e-3 * np.exp(-0.02 * t) * np.cos(0.3 * t + 0.4) + 5e-4 * np.exp(-2.0 * t)   # transient gone by 0.1 tau
    g = validation.roll_growth(t, osc, tau, a_linear=1.0)
    assert g["rate"] == pytest.approx(-2.0, rel=1e-6) and g["frequency"] == pytest.approx(30.0, rel=1e-6)
    grow = 1e-4 * np.exp(0.05 * t) - 2e-4 * np.exp(-0.3 * t)
    g = validation.roll_growth(t, grow, tau, a_linear=1e-2)
    assert g["rate"] == pytest.approx(5.0, rel=1e-6)
    assert g["window"][1] * tau < np.log(100.0) / 0.05 + 0.5    # stops at the linear-regime bound
