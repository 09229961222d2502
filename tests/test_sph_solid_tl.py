"""Total-Lagrangian SPH solid (sph.total_lagrangian): F, forces, conservation, tension, waves.

Material as tests/test_sph_solid.py: the Holian-LJ crystal at kT = 0 (reduced units), mu = C66,
P = K_2 (rho/rho0 - 1), K_2 = (C11 + C12)/2.
"""

import numpy as np
import pytest
from test_sph_solid import C11, C66, EOS, MATERIAL, RHO0, W, angular_momentum, body

from hybrid.core.box import Box
from hybrid.core.rk4 import rk4_step
from hybrid.flows.elastic import standing_wave, tension
from sph import SPHParams, SPHState, SPHSystem, elastic, lattice_mass, make_system, square_lattice, unpack
from sph.total_lagrangian import TotalLagrangianSystem

LAW = elastic(C66)


def tl(state, hourglass=10.0, law=LAW):
    return make_system(state, SPHParams(W, EOS, law=law, formulation="total-lagrangian", hourglass=hourglass))


def test_deformation_gradient_is_exact_for_an_affine_motion_at_every_particle():
    """x = A X + b, v = G X on the free jittered block: F = A and dF/dt = G at every particle, corners
    and surfaces included, to 1e-13; rho = rho0/det A; the hourglass error is zero, so the hourglass
    force changes nothing (forces with and without it agree to round-off)."""
    st = body()
    A = np.array([[1.05, 0.12], [-0.07, 0.96]])
    G = np.array([[0.3, -0.8], [0.5, 0.1]])
    y = st.pack()
    n = st.n
    y[:2 * n] = (st.x @ A.T + [0.3, -0.2]).ravel()
    y[2 * n:4 * n] = (st.x @ G.T).ravel()
    sys = tl(st)
    F = sys.deformation_gradient(y)
    np.testing.assert_allclose(F, np.broadcast_to(A, F.shape), rtol=0, atol=1e-13)
    f = sys.fields(y)
    np.testing.assert_allclose(f.rho, st.h[:, 4] / np.linalg.det(A), rtol=1e-13)
    L = G @ np.linalg.inv(A)  # grad_v[i, a, b] = dv_b/dx_a = L_ba
    np.testing.assert_allclose(f.grad_v, np.broadcast_to(L.T, f.grad_v.shape), rtol=0, atol=1e-13)
    plain = tl(st, hourglass=0.0).fields(y).accel
    np.testing.assert_allclose(f.accel, plain, rtol=0, atol=1e-12 * np.abs(plain).max())


def test_uniform_stretch_gives_no_force_on_interior_particles():
    """A regular 16 x 16 block stretched uniformly (x = A X): particles farther than 2 dr from the free
    surfaces (whose neighbours' corrections are the identity) feel no force (to 1e-12 of the surface
    particles' force), the body as a whole none (momentum); the surface is pulled inward by the tension."""
    x = square_lattice(16, 16, 1.0) + 10.0
    st = SPHState(x, 0.0, 0.0, lattice_mass(W, 1.0, RHO0), Box([40.0, 40.0]), h=LAW.initial_history(256, 2, RHO0))
    y = st.pack()
    A = np.diag([1.03, 1.01])
    y[:512] = (x @ A.T).ravel()
    acc = tl(st).fields(y).accel
    c = x - x.mean(0)
    inner = np.all(np.abs(c) < 7.5 - 2 * W.dr, axis=1)
    scale = np.abs(acc[~inner]).max()
    assert np.abs(acc[inner]).max() < 1e-12 * scale
    assert np.abs((st.m[:, None] * acc).sum(0)).max() < 1e-13 * scale * st.m.sum()
    right = c[:, 0] > 7.0
    assert np.all(acc[right, 0] < 0)


def test_isolated_body_conserves_momentum_and_angular_momentum_and_energy_to_rk4_order():
    """The free, jittered, stressed body of test_sph_solid (random velocities, stresses, densities),
    hourglass control 1: momentum to round-off; the torque sum to round-off (1e-15 of sum m|x||a|:
    P F^T = J sigma is symmetric and the hourglass force central); the angular momentum and energy
    errors of RK4 fall 12-21 times when dt halves (80 -> 160 steps over 0.5; measured 17.0 and 13.1).
    (With hourglass 10 the random velocities excite its stiff modes and the energy error reaches
    RK4's order only from 160 steps on.)"""
    st = body()
    sys = tl(st, hourglass=1.0)
    y0 = st.pack()
    xc = st.x - st.x.mean(0)
    acc = sys.fields(y0).accel
    torque = np.sum(st.m * (xc[:, 0] * acc[:, 1] - xc[:, 1] * acc[:, 0]))
    assert abs(torque) < 1e-15 * np.sum(st.m * np.linalg.norm(xc, axis=1) * np.linalg.norm(acc, axis=1))
    tot0 = sys.totals(y0)
    L0 = angular_momentum(y0, st, 5)
    p_scale = tot0["mass"] * np.abs(unpack(y0, st.n, 2, 5)[1]).max()
    dE, dL = [], []
    for nsteps in (80, 160):
        y, dt = y0.copy(), 0.5 / nsteps
        for s in range(nsteps):
            y = rk4_step(sys.rhs, s * dt, y, dt)
        tot = sys.totals(y)
        np.testing.assert_allclose(tot["momentum"], tot0["momentum"], rtol=0, atol=1e-14 * p_scale)
        dE.append(abs(tot["energy"] / tot0["energy"] - 1))
        dL.append(abs(angular_momentum(y, st, 5) / L0 - 1))
    assert dL[1] < 1e-9 and 12 < dL[0] / dL[1] < 21
    assert dE[1] < 1e-8 and 12 < dE[0] / dE[1] < 21


def test_uniaxial_tension_is_stable_and_uniform_with_hourglass_control():
    """5 % strain, 2 % jitter, free lateral surfaces, 20 transit times (the check of the updated-
    Lagrangian solid with artificial stress, tests/test_sph_solid.py): with hourglass control 10 the
    smallest distance stays above 0.9 spacing, the mean sigma_xx is the analytic one within 0.1 %,
    every row's mean within 0.1 %, the per-particle spread below 1 % (without hourglass control the
    zero-energy modes grow: `hybrid validate physics --only sph_tl_tension_no_hourglass`)."""
    dmin, stress, y0 = tension({"formulation": "total-lagrangian", "hourglass": 10.0}, MATERIAL, W)
    assert dmin > 0.9
    assert abs(stress[:, 0].mean() - 1) < 0.001
    rows = np.round(y0 - y0.min()).astype(int)
    row_means = np.array([stress[rows == r, 0].mean() for r in np.unique(rows)])
    assert np.abs(row_means - 1).max() < 0.001
    assert stress[:, 0].std() < 0.01
    assert abs(stress[:, 1].mean()) < 0.001


WAVE_TL = 'case = "elastic_wave"\n[wave]\nwavelength = 32\n[law]\nformulation = "total-lagrangian"\nhourglass = 10\n'


def test_hybrid_run_total_lagrangian_wave_within_one_percent_at_32_spacings(tmp_path, capsys):
    """`hybrid run` of an elastic_wave case with [law] formulation = "total-lagrangian", hourglass = 10
    (--json): c_l = sqrt(C11/rho) and c_t = sqrt(C66/rho) within 1 % at lambda = 32 s (measured -0.07 %
    and -0.54 %), undamped (< 1e-4 of the amplitude per period)."""
    import json

    from hybrid.cli import main

    path = tmp_path / "wave.toml"
    path.write_text(WAVE_TL)
    assert main(["run", str(path), "--json"]) == 0
    fig = json.loads(capsys.readouterr().out)
    assert np.isclose(fig["c_l_expected"], np.sqrt(C11 / RHO0)) and np.isclose(fig["c_t_expected"], np.sqrt(C66 / RHO0))
    for mode in ("l", "t"):
        assert abs(fig[f"c_{mode}"] / fig[f"c_{mode}_expected"] - 1) < 0.01
        assert abs(fig[f"decay_{mode}"]) < 1e-4


@pytest.mark.parametrize("text, line", [
    (WAVE_TL.replace("total-lagrangian", "eulerian"), "[law] formulation: must be one of"),
    ('case = "elastic_wave"\n[wave]\nwavelength = 32\n[law]\nhourglass = 1\n', "[law] hourglass: only with"),
    (WAVE_TL + "alpha = 1\n", "[law] formulation: 'total-lagrangian' has no artificial"),
])
def test_bad_total_lagrangian_case_files_exit_2_with_one_line(tmp_path, capsys, text, line):
    from hybrid.cli import main

    path = tmp_path / "case.toml"
    path.write_text(text)
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert line in err and len(err.splitlines()) == 1


def test_bad_formulation_parameters_are_refused_with_the_parameter_named():
    st = body()
    for kwargs, name in (({"formulation": "eulerian"}, "formulation"), ({"hourglass": 1.0}, "hourglass"),
                         ({"formulation": "total-lagrangian", "hourglass": -1.0}, "hourglass")):
        with pytest.raises(ValueError, match=name):
            SPHParams(W, EOS, law=LAW, **kwargs)
    with pytest.raises(ValueError, match="formulation.*make_system"):
        SPHSystem(st, SPHParams(W, EOS, law=LAW, formulation="total-lagrangian"))
    with pytest.raises(ValueError, match="artificial_stress"):
        tl(st, law=elastic(C66, artificial_stress=0.3, spacing=1.0))
    with pytest.raises(ValueError, match="density"):
        TotalLagrangianSystem(st.__class__(st.x, 0.0, 0.0, st.m, st.box, h=np.zeros((st.n, 4))),
                              SPHParams(W, EOS, law=elastic(C66, density="summation"), formulation="total-lagrangian"))


def test_stable_step_counts_the_hourglass_stiffness():
    """A periodic strip with random velocities (0.06 c_l), hourglass control 30: 200 steps at the
    estimate (c^2 = c_l^2 + alpha E/(2 rho0)) stay finite; at the plain c_l step the state blows up."""
    from test_sph_solid import strip

    from hybrid.flows.elastic import SolidUnstable, _advance

    x, m, box = strip(8)
    v = np.random.default_rng(0).normal(0, 0.5, x.shape)
    st = SPHState(x, v, 0.0, m, box, h=LAW.initial_history(len(x), 2, RHO0))
    sys = tl(st, hourglass=30.0)
    y0 = st.pack()
    dt = sys.stable_step(y0).dt
    y = y0
    for s in range(200):
        y = _advance(sys, y, s * dt, dt, s + 1)
    dt_l = tl(st, hourglass=0.0).stable_step(y0).dt
    with pytest.raises(SolidUnstable, match=r"step \d+"):
        y = y0
        for s in range(200):
            y = _advance(sys, y, s * dt_l, dt_l, s + 1)


def clamped_block(seed=4):
    """A free 10 x 6 block (jittered 5 %) in front of the face x = 10 with a 3-column clamp behind it."""
    from sph import Clamp

    rng = np.random.default_rng(seed)
    x = square_lattice(13, 6, 1.0) + [7.0, 10.0]
    held = x[:, 0] < 10.0
    x[~held] += rng.uniform(-0.05, 0.05, (int((~held).sum()), 2))
    st = SPHState(x, 0.0, 0.0, lattice_mass(W, 1.0, RHO0), Box([40.0, 40.0]), boundary=held,
                  kT_wall=np.where(held, 1.0, np.nan), h=LAW.initial_history(len(x), 2, RHO0))
    return st, Clamp((10.0, 0.0), (1.0, 0.0))


def test_clamp_continues_a_displacement_linear_in_the_distance_from_the_face():
    """u = G (X - X_face) . n-linear, zero on the face, clamp at rest: with the extrapolated clamp F = I + G
    at every solid particle, those next to the face included, to 1e-12; without it (the held block as
    part of the body) the first columns see a different F."""
    st, face = clamped_block()
    G = np.array([[0.02, 0.0], [-0.03, 0.0]])  # u = G (x - x_face): depends on the distance from the face only
    y = st.pack()
    u = (st.x - [10.0, 0.0]) @ G.T
    u[st.boundary] = 0.0
    y[:2 * st.n] = (st.x + u).ravel()
    solid = ~st.boundary
    for clamp, exact in ((face, True), (None, False)):
        sys = make_system(st, SPHParams(W, EOS, law=LAW, clamp=clamp, formulation="total-lagrangian", hourglass=10.0))
        err = np.abs(sys.deformation_gradient(y)[solid] - (np.eye(2) + G)).max()
        assert (err < 1e-12) if exact else (err > 1e-3)


def test_clamped_body_conserves_energy_to_rk4_order():
    """The clamped block with random velocities and stresses (the clamp at rest does no work): the
    energy error of RK4 falls 12-21 times when dt halves (80 -> 160 steps over 0.5)."""
    st, face = clamped_block()
    rng = np.random.default_rng(1)
    solid = ~st.boundary
    st.v[solid] = rng.normal(0, 0.05 * np.sqrt(C11 / RHO0), (int(solid.sum()), 2))
    s = rng.normal(0, 0.02 * C66, (int(solid.sum()), 2, 2))
    st.h[solid, :4] = (s + s.transpose(0, 2, 1)).reshape(-1, 4)
    sys = make_system(st, SPHParams(W, EOS, law=LAW, clamp=face, formulation="total-lagrangian", hourglass=1.0))
    y0 = st.pack()
    E0 = sys.totals(y0)["energy"]
    errors = []
    for nsteps in (80, 160):
        y, dt = y0.copy(), 0.5 / nsteps
        for k in range(nsteps):
            y = rk4_step(sys.rhs, k * dt, y, dt)
        errors.append(abs(sys.totals(y)["energy"] / E0 - 1))
    assert errors[1] < 1e-8 and 12 < errors[0] / errors[1] < 21
