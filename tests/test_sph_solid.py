"""Elastic solid (sph.material.elastic): hypoelastic Jaumann-rate law, waves, conservation, tension.

Material: the Holian-LJ triangular crystal at kT = 0 (reduced units eps = sigma = m = 1),
rho = 0.9164864, C11 = 74.2354, C12 = C66 = 24.7451 (``hybrid solid props``), with the 2D
moduli mu = C66 and K_2 = (C11 + C12)/2 in a linear EOS P = K_2 (rho/rho0 - 1), so that
c_l^2 = (K_2 + mu)/rho = C11/rho and c_t^2 = C66/rho.
"""

import json

import numpy as np
import pytest
from scipy.linalg import expm

from hybrid.core.box import Box
from hybrid.core.rk4 import rk4_step
from hybrid.flows.elastic import HOLIAN_LJ, moduli, standing_wave
from hybrid.flows.elastic import tension as flows_tension
from sph import (LinearEOS, SPHParams, SPHState, SPHSystem, WeightFunction, elastic, lattice_mass,
                 square_lattice, unpack)
from sph.material import RATE_JAUMANN, history_rate

MATERIAL = {"rho": 0.9164864, "C11": 74.2354, "C12": 24.7451, "C66": 24.7451}
RHO0, C11, C12, C66 = MATERIAL["rho"], MATERIAL["C11"], MATERIAL["C12"], MATERIAL["C66"]
K2 = 0.5 * (C11 + C12)
EOS = LinearEOS(K2, RHO0)
#: Cubic spline with full range 2.5 spacings (the range with the smallest lattice dispersion).
W = WeightFunction("monaghan", 2.5, 2)


def test_jaumann_rate_is_objective_under_rigid_rotation():
    """v = omega x r: L = [[0, -w], [w, 0]], D = 0, so S(t) = R(t) S0 R(t)^T exactly; RK4 through
    30 degrees of the rate kernel alone, per component to 1e-6 (2D; and 3D about an axis)."""
    omega = 0.7
    t_end = np.pi / 6 / omega
    steps = 100
    dt = t_end / steps
    rng = np.random.default_rng(1)
    for dim in (2, 3):
        axis = np.array([0.0, 0.0, 1.0]) if dim == 2 else rng.normal(size=3) / np.sqrt(3)
        W3 = omega * np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        L = W3[:dim, :dim]
        gv = np.repeat(L.T[None], 3, axis=0).copy()  # gv[i, a, b] = dv_b/dx_a = L_ba
        s0 = rng.normal(size=(3, dim, dim))
        s0 = s0 + s0.transpose(0, 2, 1)
        h = s0.reshape(3, dim * dim).copy()
        out = np.empty_like(h)

        def rate(t, y):
            history_rate(RATE_JAUMANN, np.array([C66]), gv, y.reshape(h.shape), np.zeros(3, np.bool_), out)
            return out.ravel().copy()

        y = h.ravel()
        for k in range(steps):
            y = rk4_step(rate, k * dt, y, dt)
        R = expm(L * t_end)
        exact = np.einsum("ab,ibc,dc->iad", R, s0, R)
        np.testing.assert_allclose(y.reshape(3, dim, dim), exact, rtol=0, atol=1e-6 * np.abs(s0).max())


def test_jaumann_rate_of_a_pure_shear_is_twice_mu_times_the_deviatoric_strain_rate():
    """S = 0, L symmetric: dS/dt = 2 mu (D - tr D I / d), by hand for one gradient."""
    L = np.array([[0.3, 0.1], [0.1, -0.1]])
    out = np.empty((1, 4))
    history_rate(RATE_JAUMANN, np.array([2.0]), L.T[None].copy(), np.zeros((1, 4)), np.zeros(1, np.bool_), out)
    np.testing.assert_allclose(out.reshape(2, 2), 4.0 * (L - 0.1 * np.eye(2)), rtol=1e-15)


def strip(n_lambda, ny=4, spacing=1.0):
    x = square_lattice(n_lambda, ny, spacing)
    return x, lattice_mass(W, spacing, RHO0), Box([n_lambda * spacing, ny * spacing])


@pytest.mark.parametrize("transverse", [False, True])
def test_plane_wave_speed_within_one_percent_at_32_spacings(transverse):
    """c_l = sqrt(C11/rho), c_t = sqrt(C66/rho) within 1% at lambda = 32 s; at 8 s the lattice
    dispersion slows it by more than 5% (the README table), so the test resolves the difference."""
    w = standing_wave(32, transverse, MATERIAL, W)
    assert np.isclose(w["c_expected"], np.sqrt((C66 if transverse else C11) / RHO0))
    assert abs(w["c"] / w["c_expected"] - 1) < 0.01
    assert abs(w["decay_per_period"]) < 1e-4
    w8 = standing_wave(8, transverse, MATERIAL, W)
    assert w8["c"] / w8["c_expected"] - 1 < -0.05


def body(seed=2, nx=8, ny=6, jitter=0.05, vel=0.05):
    """A free jittered block (no periodic neighbours) with random velocities and stresses."""
    rng = np.random.default_rng(seed)
    x = square_lattice(nx, ny, 1.0) + rng.normal(0, jitter, (nx * ny, 2)) + 10.0
    c_l = np.sqrt(C11 / RHO0)
    v = rng.normal(0, vel * c_l, x.shape)
    s = rng.normal(0, 0.02 * C66, (nx * ny, 2, 2))
    s = s + s.transpose(0, 2, 1)
    rho = RHO0 * rng.uniform(0.98, 1.02, nx * ny)
    return SPHState(x, v, 0.0, lattice_mass(W, 1.0, RHO0), Box([40.0, 40.0]), h=np.column_stack([s.reshape(-1, 4), rho]))


@pytest.mark.parametrize("options", [{}, {"artificial_stress": 0.3, "spacing": 1.0, "alpha": 1.0, "beta": 2.0},
                                     {"artificial_stress": 0.3, "spacing": 1.0, "alpha": 1.0, "beta": 2.0,
                                      "artificial_stress_share": "returned"},
                                     {"artificial_stress": 0.3, "spacing": 1.0, "corrected": True,
                                      "artificial_stress_share": "returned"},
                                     {"density": "summation"}, {"corrected": True}])
def test_isolated_body_conserves_momentum_and_energy_to_rk4_order(options):
    """Momentum to round-off; the energy error of RK4 falls as dt^4 (ratio 14-16 measured on halving
    80 -> 160 steps; at 10 -> 20 steps the error still changes sign)."""
    st = body()
    law = elastic(C66, **options)
    st.h = st.h[:, :law.n_history(2)]
    sys = SPHSystem(st, SPHParams(W, EOS, law=law))
    y0 = st.pack()
    t_end = 0.5
    tot0 = sys.totals(y0)
    errors = []
    for nsteps in (80, 160):
        y, dt = y0.copy(), t_end / nsteps
        for s in range(nsteps):
            y = rk4_step(sys.rhs, s * dt, y, dt)
        tot = sys.totals(y)
        p_scale = tot0["mass"] * np.abs(unpack(y0, st.n, 2, law.n_history(2))[1]).max()
        np.testing.assert_allclose(tot["momentum"], tot0["momentum"], rtol=0, atol=1e-14 * p_scale)
        errors.append(abs(tot["energy"] - tot0["energy"]))
    assert errors[1] > 0 and 11 < errors[0] / errors[1] < 21


def test_stable_step_uses_the_longitudinal_elastic_wave_speed():
    """dt_sound = 0.4 dr / (c_l + |v|) with c_l^2 = c^2 + mu/rho (2D) = C11/rho at rest."""
    x, m, box = strip(8)
    law = elastic(C66)
    st = SPHState(x, 0.0, 0.0, m, box, h=law.initial_history(len(x), 2, RHO0))
    est = SPHSystem(st, SPHParams(W, EOS, law=law)).stable_step(st.pack())
    assert np.isclose(est.sound, 0.4 * W.dr / np.sqrt(C11 / RHO0), rtol=1e-6)


def test_the_md_constants_enter_as_the_2d_moduli():
    """mu = C66, K_2 = (C11 + C12)/2, E_2 = (C11^2 - C12^2)/C11, and the library's default material
    is the Holian-LJ crystal at kT = 0; K_2 + mu = C11 for this isotropic crystal (C66 = (C11 - C12)/2)."""
    md = moduli(C11, C12, C66)
    assert md == {"mu": C66, "K2": K2, "E2": (C11 ** 2 - C12 ** 2) / C11}
    assert HOLIAN_LJ == MATERIAL
    assert np.isclose(md["K2"] + md["mu"], C11, rtol=1e-6)


def test_bad_elastic_parameters_are_refused_with_the_parameter_named():
    for kwargs, name in (({"mu": -1.0}, "mu"), ({"mu": 1.0, "artificial_stress": 0.3}, "spacing"),
                         ({"mu": 1.0, "alpha": -1.0}, "alpha"),
                         ({"mu": 1.0, "artificial_stress_share": "given"}, "artificial_stress_share"),
                         ({"mu": 1.0, "artificial_stress": 1.0, "spacing": 1.0, "artificial_stress_share": "returned"},
                          "artificial_stress: must be < 1")):
        with pytest.raises(ValueError, match=name):
            elastic(**kwargs)


def tension(options):
    return flows_tension(options, MATERIAL, W)


def test_uniaxial_tension_is_stable_and_uniform_with_the_artificial_stress():
    """5% strain, 2% jitter, 20 transit times.  Without the artificial stress the tensile instability
    clumps particles (smallest distance < 0.1 spacing); with Monaghan's (epsilon = 0.3, n = 4) the
    smallest distance stays above 0.9 spacing, the mean sigma_xx is the analytic one within 0.2%,
    every row's mean within 1%, sigma_yy (free surfaces) below 1% of sigma_xx on average; the same with its
    share of the tension returned (``artificial_stress_share='returned'``, issue 17: the anti-clumping kept).
    (Per particle the jitter leaves a 2% spread, README.)"""
    dmin, _, _ = tension({})
    assert dmin < 0.1
    for share in ("kept", "returned"):
        dmin, stress, y0 = tension({"artificial_stress": 0.3, "spacing": 1.0, "artificial_stress_share": share})
        assert dmin > 0.9
        assert abs(stress[:, 0].mean() - 1) < 0.002
        rows = np.round(y0 - y0.min()).astype(int)
        row_means = np.array([stress[rows == r, 0].mean() for r in np.unique(rows)])
        assert np.abs(row_means - 1).max() < 0.01
        assert abs(stress[:, 1].mean()) < 0.01


def test_hybrid_run_elastic_wave_prints_the_speeds_as_json(capsys):
    """`hybrid run examples/elastic_wave.toml --json`: one object with the issue's keys, speeds
    within 1% of sqrt(C11/rho) and sqrt(C66/rho) at 32 spacings."""
    from pathlib import Path

    from hybrid.cli import main

    case = Path(__file__).resolve().parents[1] / "examples" / "elastic_wave.toml"
    assert main(["run", str(case), "--json"]) == 0
    fig = json.loads(capsys.readouterr().out)
    assert {"c_l", "c_t", "c_l_expected", "c_t_expected", "wavelength_over_spacing"} <= set(fig)
    assert fig["wavelength_over_spacing"] == 32
    assert np.isclose(fig["c_l_expected"], np.sqrt(C11 / RHO0)) and np.isclose(fig["c_t_expected"], np.sqrt(C66 / RHO0))
    assert abs(fig["c_l"] / fig["c_l_expected"] - 1) < 0.01 and abs(fig["c_t"] / fig["c_t_expected"] - 1) < 0.01


@pytest.mark.parametrize("text, line", [
    ('case = "elastic_wave"\n[wave]\nwavelength = 32\nfoo = 1\n', "[wave] foo: unknown key"),
    ('case = "elastic_wave"\n[wave]\nwavelength = 32\n[walls]\n', "walls: unknown key"),
    ('case = "cantilever"\n[plate]\nlength = 30\nthickness = 4\n', "[plate] length: must be >= 40"),
    ('case = "cantilever"\n[plate]\nlength = 40\nthickness = 4\nclamp = "glued"\n', "[plate] clamp: must be one of"),
    ('case = "elastic_wave"\n[wave]\nwavelength = 32\n[law]\nalpha = -1\n', "[law] alpha: must be >= 0"),
])
def test_bad_elastic_case_files_exit_2_with_one_line(tmp_path, capsys, text, line):
    from hybrid.cli import main

    path = tmp_path / "case.toml"
    path.write_text(text)
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert line in err and len(err.splitlines()) == 1


def test_artificial_stress_tensor_is_minus_epsilon_times_the_tensile_principal_stresses():
    """R = -eps sum_a max(sigma_a, 0) n_a n_a^T, against numpy's eigendecomposition."""
    from sph.equations import artificial_stress_tensor

    rng = np.random.default_rng(7)
    s = rng.normal(size=(50, 2, 2))
    s = s + s.transpose(0, 2, 1)
    s[0] = np.diag([2.0, 2.0])  # equal principal stresses
    s[1] = np.diag([-1.0, -3.0])  # all compressive: no artificial stress
    R = np.empty_like(s)
    artificial_stress_tensor(0.3, s, R)
    lam, vec = np.linalg.eigh(s)
    expected = -0.3 * np.einsum("iak,ik,ibk->iab", vec, np.maximum(lam, 0.0), vec)
    np.testing.assert_allclose(R, expected, rtol=0, atol=1e-13)
    assert np.all(R[1] == 0.0)


def test_artificial_stress_refuses_3d_and_a_spacing_beyond_the_range():
    x = np.array([[0.5, 0.5, 0.5]])
    law = elastic(C66, artificial_stress=0.3, spacing=1.0)
    st = SPHState(x, 0.0, 0.0, 1.0, Box([4.0, 4.0, 4.0]), h=law.initial_history(1, 3, RHO0))
    with pytest.raises(ValueError, match="artificial_stress: implemented in 2D only"):
        SPHSystem(st, SPHParams(WeightFunction("monaghan", 2.5, 3), EOS, law=law))
    xs, m, box = strip(8)
    law = elastic(C66, artificial_stress=0.3, spacing=3.0)
    with pytest.raises(ValueError, match="spacing: must be < the weight function's range"):
        SPHSystem(SPHState(xs, 0.0, 0.0, m, box, h=law.initial_history(len(xs), 2, RHO0)), SPHParams(W, EOS, law=law))


def test_artificial_viscosity_damps_the_longitudinal_wave():
    """Monaghan's viscosity (alpha = 1, beta = 2) takes 11% of the amplitude per period at 32 spacings
    (README); without it the wave keeps its amplitude (test above)."""
    w = standing_wave(32, False, MATERIAL, W, alpha=1.0, beta=2.0)
    assert 0.08 < w["decay_per_period"] < 0.15


def test_mie_grueneisen_pressure_gives_the_same_longitudinal_wave():
    """A Mie-Grueneisen EOS (sph.eos.MieGruneisen, the form `hybrid solid props` fits) whose cold
    curve has the bulk modulus K_2 at rho0 (e_c = K_2/(2 rho0) x^2, x = rho/rho0 - 1, Gamma = 1):
    its sound speed is sqrt(K_2/rho0) and the wave runs within 1% of sqrt(C11/rho) as with the
    linear EOS.  Started at kT = 1e-4: at kT = 0 the RK4 truncation error of e - e_c(rho) gives
    kT ~ -1e-9 in the first step, which the EOS refuses."""
    from sph import MieGruneisen
    from sph.eos import UnphysicalState

    eos = MieGruneisen(RHO0, [0.0, 0.0, K2 / (2 * RHO0)], [1.0], c_v=2.0)
    assert np.isclose(eos.sound_speed(RHO0, eos.energy(RHO0, 0.0)), np.sqrt(K2 / RHO0), rtol=1e-12)
    w = standing_wave(32, False, MATERIAL, W, eos=eos, e=float(eos.energy(RHO0, 1e-4)))
    assert abs(w["c"] / w["c_expected"] - 1) < 0.01
    with pytest.raises(UnphysicalState, match="kT"):
        standing_wave(32, False, MATERIAL, W, eos=eos, e=float(eos.energy(RHO0, 0.0)), periods=1)


def test_solid_runs_at_the_stable_step_and_a_blow_up_names_the_step():
    """A periodic strip with random velocities (0.5, about 0.06 c_l): 200 steps at the estimate stay
    finite (measured: also at 3 times it); at 5 times it the state blows up within a few steps and
    the checks' stepper says at which step, what to change (``hybrid run`` exits 3)."""
    from hybrid.flows.elastic import SolidUnstable, _advance

    x, m, box = strip(8)
    law = elastic(C66)
    v = np.random.default_rng(0).normal(0, 0.5, x.shape)
    st = SPHState(x, v, 0.0, m, box, h=law.initial_history(len(x), 2, RHO0))
    sys = SPHSystem(st, SPHParams(W, EOS, law=law))
    y0 = st.pack()
    dt = sys.stable_step(y0).dt
    y = y0
    for s in range(200):
        y = _advance(sys, y, s * dt, dt, s + 1)
    with pytest.raises(SolidUnstable, match=r"step \d+: the state is no longer finite .* reduce dt"):
        y = y0
        for s in range(50):
            y = _advance(sys, y, s * 5 * dt, 5 * dt, s + 1)


def angular_momentum(y, st, nh):
    x, v, _ = unpack(y, st.n, 2, nh)
    return float(np.sum(st.m * (x[:, 0] * v[:, 1] - x[:, 1] * v[:, 0])))


def test_corrected_gradients_conserve_angular_momentum():
    """The free, jittered, stressed body: with Bonet-Lok corrected gradients the torque sum x x m a
    vanishes to round-off (1e-17 of sum m |x| |a|) and the angular momentum error of RK4 falls 16-17
    times when dt halves (80 -> 160 steps); the plain gradient's torque is 1e-2 of that scale and its
    angular momentum drifts by the same 3 % of L whatever dt (README); so does the artificial stress's
    (not a central pair term), with the correction on."""
    drift = {}
    for key, options in (("plain", {}), ("corrected", {"corrected": True}),
                         ("artificial stress", {"corrected": True, "artificial_stress": 0.3, "spacing": 1.0})):
        st = body()
        law = elastic(C66, **options)
        sys = SPHSystem(st, SPHParams(W, EOS, law=law))
        y0 = st.pack()
        xc = st.x - st.x.mean(0)
        acc = sys.fields(y0).accel
        torque = np.sum(st.m * (xc[:, 0] * acc[:, 1] - xc[:, 1] * acc[:, 0]))
        scale = np.sum(st.m * np.linalg.norm(xc, axis=1) * np.linalg.norm(acc, axis=1))
        errors = []
        for nsteps in (80, 160):
            y, dt = y0.copy(), 0.5 / nsteps
            for s in range(nsteps):
                y = rk4_step(sys.rhs, s * dt, y, dt)
            errors.append(angular_momentum(y, st, 5) / angular_momentum(y0, st, 5) - 1)
        drift[key] = (abs(torque) / scale, errors)
    assert drift["corrected"][0] < 1e-15
    assert abs(drift["corrected"][1][1]) < 1e-9 and 12 < drift["corrected"][1][0] / drift["corrected"][1][1] < 21
    for key in ("plain", "artificial stress"):
        assert drift[key][0] > 1e-4 and abs(drift[key][1][1]) > 0.01
        assert drift[key][1][0] == pytest.approx(drift[key][1][1], rel=1e-3)


def test_corrected_gradient_is_exact_for_a_linear_velocity_field_at_every_particle():
    """v = A x + b on the free jittered block: the corrected <grad v> is A^T at every particle, corners
    and surfaces included, to 1e-12; the plain one is off by more than 10 % at the surface."""
    A = np.array([[0.3, -0.8], [0.5, 0.1]])
    for corrected in (True, False):
        st = body()
        law = elastic(C66, corrected=corrected)
        sys = SPHSystem(st, SPHParams(W, EOS, law=law))
        y = st.pack()
        y[2 * st.n:4 * st.n] = (st.x @ A.T + [0.2, -0.1]).ravel()
        g = sys.fields(y).grad_v
        err = np.abs(g - A.T).max(axis=(1, 2)) / np.abs(A).max()
        if corrected:
            assert err.max() < 1e-12
        else:
            assert err.max() > 0.1


def test_the_artificial_stress_carries_its_lattice_share_of_a_tension_so_the_solid_passes_less():
    """Monaghan's term adds f^n (R_i + R_j) to a pair's stress sum, R = -epsilon sigma for a tensile sigma, so
    across a row plane it carries its weights' share k_n of a uniform stress's traction (the lattice sum of
    f^n = (w(r)/w(dp))^n against the stress term's) and the solid passes 1 - epsilon k_n of its tension (issue 17:
    the coupled crack's SPH, Monaghan's function at dr = 2 dp, passes 0.80 of it at rest).  A periodic square
    lattice with sigma_yy = s0 (1 + sin(k y)/2) > 0 set in the history (rho = rho0: no pressure): the engine's
    y acceleration with epsilon = 0.3 over the one without, at every particle where the gradient is not small
    (the ratio is the same at all: only the odd part of sin(k (y + dy)) survives the sums), against the same lattice
    sums at that wavelength done here by hand."""
    n, k = 32, 2 * np.pi / 32
    Wk = WeightFunction("monaghan", 2.0, 2)
    x = square_lattice(n, n, 1.0)
    sig = 1.0 + 0.5 * np.sin(k * x[:, 1])
    acc = []
    for eps in (0.0, 0.3):
        law = elastic(C66, artificial_stress=eps, spacing=1.0) if eps else elastic(C66)
        h = law.initial_history(n * n, 2, RHO0)
        h[:, 0], h[:, 3] = -sig, sig  # S = diag(-sigma, sigma): sigma_yy = sigma > 0, sigma_xx < 0 (no R)
        st = SPHState(x, 0.0, 0.0, RHO0, Box([float(n), float(n)], periodic=[True, True]), h=h)
        sys = SPHSystem(st, SPHParams(Wk, EOS, law=law))
        acc.append(unpack(sys.rhs(0.0, st.pack()), n * n, 2, sys.n_history)[1][:, 1])
    at = np.abs(np.cos(k * x[:, 1])) > 0.5
    assert at.sum() >= n * n // 2
    ratio = acc[1][at] / acc[0][at]
    i, j = (a.ravel().astype(float) for a in np.meshgrid(np.arange(-3, 4), np.arange(-3, 4)))
    r = np.hypot(i, j)
    q = np.where(r > 0, r, 1.0)  # Monaghan's h = dr / 2 = 1
    w = np.where(q < 1, 1 - 1.5 * q ** 2 + 0.75 * q ** 3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))
    dw = np.where(q < 1, -3 * q + 2.25 * q ** 2, np.where(q < 2, -0.75 * (2 - q) ** 2, 0.0)) * (r > 0)
    g = dw * j * np.sin(k * j) / q
    share = ((w / 0.25) ** 4 * g).sum() / g.sum()
    np.testing.assert_allclose(ratio, 1 - 0.3 * share, rtol=1e-9)
    assert 0.79 < 1 - 0.3 * share < 0.81


def _monaghan(q):
    """Monaghan's cubic spline and its derivative in q = r / h (unnormalised; h = 1), by hand."""
    w = np.where(q < 1, 1 - 1.5 * q ** 2 + 0.75 * q ** 3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))
    dw = np.where(q < 1, -3 * q + 2.25 * q ** 2, np.where(q < 2, -0.75 * (2 - q) ** 2, 0.0))
    return w, dw


def _plane_forces(ex, ey, stress, options):
    """The force the band above a plane (normal y: bands of the periodic box's height in thirds; x: its width)
    exerts on the band below it, through the engine's pair sums (``pair_rates``): a 16 x 16 square lattice of
    spacing 1 stretched by ``ex``, ``ey``, uniform sigma = ``stress`` (2 x 2) in the history at rho = rho0
    (no pressure), Monaghan's function at dr = 2 (the coupled crack's), ``options`` to the law."""
    n = 16
    i, j = (a.ravel() for a in np.meshgrid(np.arange(n), np.arange(n), indexing="ij"))
    x = np.column_stack([(i + 0.5) * (1 + ex), (j + 0.5) * (1 + ey)])
    box = Box([n * (1 + ex), n * (1 + ey)], periodic=[True, True])
    law = elastic(C66, **options)
    h = law.initial_history(n * n, 2, RHO0)
    h[:, :4] = np.asarray(stress, float).ravel()
    st = SPHState(x, 0.0, 0.0, 1.0, box, h=h)
    sys = SPHSystem(st, SPHParams(WeightFunction("monaghan", 2.0, 2), EOS, law=law))
    sys.rhs(0.0, st.pack())
    out = []
    for axis in (0, 1):
        band = np.floor(3 * x[:, axis] / box.lengths[axis]).astype(int)  # 0, 1, 2: one plane between 0 and 1
        acc = sys.pair_rates(band, 0, 1)[0]
        out.append(acc[band == 0].sum(axis=0))
    return np.array(out)  # [plane normal x, y][force component]


@pytest.mark.parametrize("ex, ey, stress", [(0.0, 0.0, [[-0.5, 0.0], [0.0, 1.0]]),
                                            (0.0, 0.01, [[-0.5, 0.0], [0.0, 1.0]]),
                                            (0.0, 0.025, [[-0.5, 0.0], [0.0, 1.0]]),
                                            (0.01, 0.02, [[0.6, 0.0], [0.0, 1.0]])])
def test_the_returned_share_passes_a_uniform_tension_whole_on_a_strained_lattice(ex, ey, stress):
    """Issue 17's fix (``artificial_stress_share='returned'``, :func:`sph.equations.artificial_stress_share`):
    across a row plane the pair sums with Monaghan's term (epsilon 0.3, n = 4) pass a tensile principal stress
    1 - 0.3 k_n of the force without it, k_n the lattice share of its weights f^n = (w(r)/w(dp))^n against
    the stress term's, here summed by hand on the stretched lattice (rows along x at 1 + ex, along y at
    1 + ey; dp = 1); with the share returned, the force without the term, to 1e-9.  A compressive
    principal stress (sigma_xx < 0, uniaxial cases) passes whole in both forms (R has no part there);
    biaxial: both axes tensile, each with its own share."""
    plain = _plane_forces(ex, ey, stress, {})
    kept = _plane_forces(ex, ey, stress, {"artificial_stress": 0.3, "spacing": 1.0})
    returned = _plane_forces(ex, ey, stress, {"artificial_stress": 0.3, "spacing": 1.0,
                                              "artificial_stress_share": "returned"})
    i, j = (a.ravel().astype(float) for a in np.meshgrid(np.arange(-3, 4), np.arange(-3, 4)))
    d = np.column_stack([i * (1 + ex), j * (1 + ey)])
    r = np.hypot(d[:, 0], d[:, 1])
    w, dw = _monaghan(np.where(r > 0, r, 1.0))
    dw = dw * (r > 0) / np.where(r > 0, r, 1.0)
    for axis in (0, 1):
        g = dw * d[:, axis] ** 2
        k = ((w / 0.25) ** 4 * g).sum() / g.sum()
        tensile = stress[axis][axis] > 0
        assert abs(plain[axis, axis]) > 1e-3
        np.testing.assert_allclose(kept[axis, axis] / plain[axis, axis], 1 - 0.3 * k if tensile else 1.0, rtol=1e-9)
        np.testing.assert_allclose(returned[axis, axis] / plain[axis, axis], 1.0, rtol=1e-9)
        if tensile:
            assert 0.45 < k < 0.7
    np.testing.assert_allclose(returned[[0, 1], [1, 0]], 0.0, atol=1e-12 * np.abs(plain).max())


def test_the_returned_share_is_taken_along_the_principal_axes_of_a_rotated_stress():
    """On the unstrained square lattice both lattice sums are isotropic (cubic symmetry), so the share is one
    number k along any axis: a uniform stress with principal values 1 and -0.4 at 30 degrees to the rows passes
    its whole traction (both components, across both row planes) with the share returned, not with it kept."""
    c, s = np.cos(np.pi / 6), np.sin(np.pi / 6)
    Q = np.array([[c, -s], [s, c]])
    stress = Q @ np.diag([1.0, -0.4]) @ Q.T
    plain = _plane_forces(0.0, 0.0, stress, {})
    kept = _plane_forces(0.0, 0.0, stress, {"artificial_stress": 0.3, "spacing": 1.0})
    returned = _plane_forces(0.0, 0.0, stress, {"artificial_stress": 0.3, "spacing": 1.0,
                                                "artificial_stress_share": "returned"})
    np.testing.assert_allclose(returned, plain, rtol=1e-9, atol=1e-12 * np.abs(plain).max())
    assert np.abs(kept - plain).max() > 0.05 * np.abs(plain).max()


def test_the_returned_share_passes_a_tension_whole_with_corrected_gradients():
    """With Bonet and Lok's gradients the stress term's virial is S C A (C the correction), so the share is taken
    against C A: the plane forces with the term and the share returned are those without the term, to 1e-9
    (stretched lattice, biaxial tension), where the kept form passes less."""
    stress = [[0.6, 0.0], [0.0, 1.0]]
    plain = _plane_forces(0.01, 0.025, stress, {"corrected": True})
    kept = _plane_forces(0.01, 0.025, stress, {"corrected": True, "artificial_stress": 0.3, "spacing": 1.0})
    returned = _plane_forces(0.01, 0.025, stress, {"corrected": True, "artificial_stress": 0.3, "spacing": 1.0,
                                                   "artificial_stress_share": "returned"})
    np.testing.assert_allclose(np.diag(returned) / np.diag(plain), 1.0, rtol=1e-9)
    assert np.all(np.diag(kept) / np.diag(plain) < 0.9)
