"""Lyapunov spectra (hybrid.core.lyapunov, md.ode) against exact and conservation-law references."""

import numpy as np
import pytest

from hybrid.core.lyapunov import LyapunovParams, lyapunov_spectrum, offset_scan, orthonormalise
from hybrid.core.rk4 import rk4_step
from md import Posch, Simulation, VelocityVerlet, lattice_state
from md.ode import MDODE, posch_system


def rk4_growth(z):
    """Amplification factor of classic RK4 for dy/dt = a y with z = h a."""
    return 1 + z + z ** 2 / 2 + z ** 3 / 6 + z ** 4 / 24


# ---------------------------------------------------------------- linear systems (exact exponents)

A_UPPER = np.array([[1.0, 2.0, 0.5, -1.0],
                    [0.0, 0.3, 1.0, 0.3],
                    [0.0, 0.0, -0.5, 2.0],
                    [0.0, 0.0, 0.0, -1.5]])


@pytest.mark.parametrize("method", ["satellite", "tangent"])
def test_linear_triangular_system_gives_its_eigenvalues(method):
    """dy/dt = A y, A upper triangular: the RK4 map has exponents ln|P(h a_kk)|/h exactly.

    The origin is a fixed point, so satellites around it evolve linearly for
    any offset; after the transient the Gram-Schmidt frame is the Oseledets
    frame and every interval gives the exact growth factors.
    """
    h = 0.01
    p = LyapunovParams(dt=h, steps=2000, renorm_every=10, transient=4000, method=method, offset=1e-3)
    s = lyapunov_spectrum(lambda t, y: y @ A_UPPER.T, np.zeros(4), p,
                          jvp=lambda t, y, v: v @ A_UPPER.T)
    exact = np.log(np.abs(rk4_growth(h * np.diag(A_UPPER)))) / h
    np.testing.assert_allclose(s.exponents, exact, rtol=0, atol=1e-10)
    np.testing.assert_allclose(exact, np.diag(A_UPPER), atol=1e-9)  # RK4 error O(h^4)
    assert s.total().mean == pytest.approx(np.trace(A_UPPER), abs=1e-8)


def test_damped_oscillator_contraction_rate():
    """x'' + g x' + x = 0: both exponents -g/2 (complex pair); their sum is div F = -g every interval."""
    g, h = 0.2, 0.01
    a = np.array([[0.0, 1.0], [-1.0, -g]])
    p = LyapunovParams(dt=h, steps=20_000, renorm_every=10, offset=1e-4)
    s = lyapunov_spectrum(lambda t, y: y @ a.T, np.zeros(2), p, divergence=lambda t, y: -g)
    # per interval: log det of the RK4 map = 10 log|P(h mu)|^2, mu = -g/2 +- i w
    mu = complex(-g / 2, np.sqrt(1 - g * g / 4))
    exact_sum = 2 * np.log(abs(rk4_growth(h * mu))) / h
    np.testing.assert_allclose(s.local.sum(axis=1), exact_sum, rtol=0, atol=1e-9)
    assert s.contraction().mean == pytest.approx(-g, abs=1e-15)
    # each exponent oscillates within an interval of width O(1/T) around -g/2
    assert np.all(np.abs(s.exponents + g / 2) < 5.0 / s.t[-1])


# ---------------------------------------------------------------- Lorenz: satellites vs tangent vectors

S, R, B = 10.0, 28.0, 8.0 / 3.0


def lorenz(t, y):
    x1, x2, x3 = y[..., 0], y[..., 1], y[..., 2]
    return np.stack([S * (x2 - x1), x1 * (R - x3) - x2, x1 * x2 - B * x3], axis=-1)


def lorenz_jvp(t, y, v):
    jac = np.array([[-S, S, 0.0], [R - y[2], -1.0, -y[0]], [y[1], y[0], -B]])
    return v @ jac.T


@pytest.fixture(scope="module")
def lorenz_start():
    y = np.array([1.0, 1.0, 20.0])
    for k in range(2000):
        y = rk4_step(lorenz, 0.0, y, 0.01)
    return y


def test_offset_window_and_satellites_match_tangent(lorenz_start):
    """The offset scan finds a window bounded by round-off below and nonlinearity above.

    Inside it the satellite spectrum equals the tangent-vector spectrum over the
    same reference trajectory; outside it, it does not.
    """
    p = LyapunovParams(dt=0.01, steps=1000, renorm_every=10, seed=3)
    scan = offset_scan(lorenz, lorenz_start, p, offsets=np.logspace(-14, 0, 15))
    tangent = lyapunov_spectrum(lorenz, lorenz_start, LyapunovParams(**{**p.todict(), "method": "tangent"}),
                                jvp=lorenz_jvp).exponents
    dev = np.abs(scan.spectra - tangent).max(axis=1)
    inside = (scan.offsets >= scan.window[0]) & (scan.offsets <= scan.window[1])
    assert scan.offsets[0] < scan.window[0] and scan.window[1] < scan.offsets[-1]
    assert scan.window[0] < scan.chosen < scan.window[1]
    assert np.all(dev[inside] <= 2 * scan.tol)
    assert np.all(~(dev[~inside] <= scan.tol))  # NaN (offset lost to round-off) counts as outside
    k = int(np.argmin(np.abs(np.log(scan.offsets / scan.chosen))))
    assert dev[k] < 1e-6 * np.abs(tangent).max()


def test_lorenz_spectrum(lorenz_start):
    """Lorenz (10, 28, 8/3): lambda_1 = 0.9056, lambda_2 = 0 (time translation), sum = -(S + 1 + B).

    The sum misses -(S+1+B) only by the RK4 map's phase-volume error, O(h^4).
    """
    p = LyapunovParams(dt=0.01, steps=40_000, renorm_every=10, transient=1000, offset=1e-6, seed=3)
    s = lyapunov_spectrum(lorenz, lorenz_start, p)
    # measured SEs at T = 400: 0.098, 0.049, 0.076 (at T = 100: 0.18, 0.09, 0.15, when a
    # 3-SE test let lambda_1 anywhere in 0.35-1.46); bounded so that lambda_1 is tested to 15%
    assert np.all(s.errors < [0.13, 0.07, 0.11]), s.errors
    assert abs(s.exponents[0] - 0.9056) < 3 * s.errors[0]
    assert abs(s.exponents[1]) < 3 * s.errors[1]
    assert abs(s.exponents[2] + 14.5723) < 3 * s.errors[2]
    err = {}
    for h in (0.01, 0.005):
        p = LyapunovParams(dt=h, steps=int(round(10 / h)), renorm_every=int(round(0.1 / h)), offset=1e-6)
        err[h] = abs(lyapunov_spectrum(lorenz, lorenz_start, p).total().mean + S + 1 + B)
    assert err[0.01] < 2e-4 and err[0.01] / err[0.005] > 12


# ---------------------------------------------------------------- MD as an ODE

def test_md_rhs_matches_force_engine():
    """md.ode forces and energies equal md.Simulation's (cell lists, independent code)."""
    st = lattice_state(36, 1.0, 1.0, seed=4, jitter=0.15)
    ode = MDODE.from_state(st, Posch())
    y = ode.pack(st)
    u, f, _ = Simulation(st.copy(), Posch(), VelocityVerlet(0.001)).compute()
    dy = ode.rhs(0.0, y)
    q, p = ode.unpack(dy)
    np.testing.assert_allclose(p, f, rtol=0, atol=1e-12 * np.abs(f).max())
    np.testing.assert_allclose(q, st.v, rtol=0, atol=1e-15)
    assert ode.energies(y)[1][0] == pytest.approx(u, rel=1e-12)
    stack = np.vstack([y, y + 0.01, y[::-1]])  # rows are independent trajectories
    for k in range(3):
        np.testing.assert_array_equal(ode.rhs(0.0, stack)[k], ode.rhs(0.0, stack[k]))


def test_md_rhs_rejects_box_below_twice_cutoff():
    st = lattice_state(16, 5.0, 1.0)  # edges 1.92 x 1.66 < 2 r_cut
    with pytest.raises(ValueError, match="r_cut"):
        MDODE.from_state(st, Posch())


def test_md_rk4_energy_error_is_fourth_order():
    ode, y0 = posch_system(16, 1.0, 1.0, seed=2, equil=400, dt=0.005)
    e0 = sum(ode.energies(y0))[0]
    err = {}
    for dt in (0.01, 0.005):
        y = ode.integrate(y0, dt, int(round(2.0 / dt)))
        err[dt] = abs(sum(ode.energies(y))[0] - e0)
        np.testing.assert_allclose(ode.unpack(y)[1].sum(axis=0), 0.0, atol=1e-12)
    assert err[0.005] < 1e-4 * abs(e0) and err[0.01] / err[0.005] > 10


@pytest.fixture(scope="module")
def md_fluid():
    return posch_system(16, 1.0, 1.0, seed=1, equil=2000, dt=0.005)


#: README claim for the N = 16 fluid at rho = kT = 1, from T = 200 (``hybrid lyapunov md
#: --state fluid --n 16 --steps 40000``); the full-length run is for ``hybrid validate physics``.
LAMBDA1_FLUID = (3.45, 0.07)


def test_hamiltonian_md_conjugate_pairing(md_fluid):
    """NVE, 16 atoms, T = 50 (a quarter of the README's run): lambda_1 agrees with the
    README's 3.45(7) within 3 combined standard errors; lambda_k + lambda_(65-k) = 0 within
    error; total = 0 up to RK4's O(h^4) volume error."""
    ode, y0 = md_fluid
    p = LyapunovParams(dt=0.005, steps=10_000, renorm_every=10, transient=400, offset=1e-7, seed=1)
    s = lyapunov_spectrum(ode.rhs, y0, p)
    sums, errs = s.pair_sums()
    assert errs.max() < 0.25, errs.max()  # measured 0.02-0.19: the pairing is resolved to < 10% of lambda_1
    assert np.all(np.abs(sums) < 4 * errs)
    # measured SE of lambda_1 at T = 50: 0.14 (twice the README's at T = 200, as 1/sqrt(T));
    # bounded so that a noisier run cannot pass by its own width: with SE <= 0.2 the test
    # separates 3.45 from the solid's 1.15 or a 20% error by more than 3 sigma
    lam, err = LAMBDA1_FLUID
    assert s.errors[0] < 0.2, s.errors[0]
    assert abs(s.exponents[0] - lam) < 3 * np.hypot(s.errors[0], err), (s.exponents[0], s.errors[0])
    assert abs(s.total().mean) < 1e-4 * s.exponents[0]
    nz, gap = s.near_zero()
    assert nz.size == 6 and gap > 2.5  # energy, time, P_x, P_y, and the centre of mass (x, y)


def test_md_phase_volume_error_shrinks_with_dt(md_fluid):
    """The total is RK4's phase-volume error, which falls by about 2^5 per halving of dt."""
    ode, y0 = md_fluid
    tot = {}
    for dt in (0.01, 0.005):
        p = LyapunovParams(dt=dt, steps=int(round(4 / dt)), renorm_every=int(round(0.05 / dt)), seed=1)
        tot[dt] = lyapunov_spectrum(ode.rhs, y0, p).total().mean
    assert abs(tot[0.01]) / abs(tot[0.005]) > 16


def test_isokinetic_md_sum_equals_phase_space_contraction(md_fluid):
    """Gaussian isokinetic: sum lambda = <div F> = -(dN-1)<zeta> = (dN-1)(U(T) - U(0))/(2 K T)."""
    nve, y0 = md_fluid
    ode = MDODE(nve.potential, nve.box, nve.m, isokinetic=True)
    p = LyapunovParams(dt=0.005, steps=1000, renorm_every=10, offset=1e-7, seed=1)
    s = lyapunov_spectrum(ode.rhs, y0, p, divergence=ode.divergence, observe=ode.observe)
    k0, u0 = (e[0] for e in ode.energies(y0))
    exact = (2 * 16 - 1) * (s.observations[-1, 1] - u0) / (2 * k0 * s.t[-1])
    assert abs(exact) > 0.1  # a real, state-dependent contraction
    assert s.total().mean == pytest.approx(exact, rel=1e-3)
    # the recorded (trapezoid-rule) divergence agrees within its O(h^2) quadrature error
    rms = np.sqrt(np.mean(s.divergence ** 2))
    assert abs(s.total().mean - s.contraction().mean) < 1e-3 * rms


def test_same_seed_same_spectrum(md_fluid):
    ode, y0 = md_fluid
    p = LyapunovParams(dt=0.005, steps=320, renorm_every=10, seed=5)
    a, b = (lyapunov_spectrum(ode.rhs, y0, p) for _ in range(2))
    np.testing.assert_array_equal(a.local, b.local)
    np.testing.assert_array_equal(a.exponents, b.exponents)
    c = lyapunov_spectrum(ode.rhs, y0, LyapunovParams(dt=0.005, steps=320, renorm_every=10, seed=6))
    assert not np.array_equal(a.local, c.local)


# ---------------------------------------------------------------- plumbing

def test_orthonormalise_is_gram_schmidt():
    rng = np.random.default_rng(0)
    d = rng.normal(size=(3, 5))
    q, r = orthonormalise(d)
    np.testing.assert_allclose(q @ q.T, np.eye(3), atol=1e-14)
    # classical Gram-Schmidt by hand
    e = []
    for k in range(3):
        v = d[k] - sum((d[k] @ u) * u for u in e)
        assert r[k] == pytest.approx(np.linalg.norm(v), rel=1e-12)
        e.append(v / np.linalg.norm(v))
    np.testing.assert_allclose(q, np.array(e), atol=1e-13)


@pytest.mark.parametrize("kwargs, name", [
    ({"dt": 0.0}, "dt"), ({"steps": 15}, "steps"), ({"steps": 165, "renorm_every": 10}, "steps"),
    ({"renorm_every": 0}, "renorm_every"), ({"offset": -1.0}, "offset"), ({"method": "qr"}, "method"),
    ({"transient": 5, "renorm_every": 2}, "transient")])
def test_params_validation(kwargs, name):
    base = {"dt": 0.01, "steps": 320}
    with pytest.raises(ValueError, match=f"^{name}: must be"):
        LyapunovParams(**{**base, **kwargs})


def test_tangent_needs_jvp_and_too_many_exponents():
    with pytest.raises(ValueError, match="jvp"):
        lyapunov_spectrum(lorenz, np.ones(3), LyapunovParams(dt=0.01, steps=16, method="tangent"))
    with pytest.raises(ValueError, match="n_exponents"):
        lyapunov_spectrum(lorenz, np.ones(3), LyapunovParams(dt=0.01, steps=16, n_exponents=4))


# ---------------------------------------------------------------- SPH (Figure 5)

def lucy_brute_force_rhs(x, v, e, L, dr):
    """Inviscid 2D ideal-gas SPH (P = rho e, unit masses) summed over every periodic image, in numpy."""
    c = 5.0 / (np.pi * dr * dr)
    s = np.array([(a, b) for a in range(-2, 3) for b in range(-2, 3)], dtype=float) * L
    d = x[:, None, None, :] - x[None, :, None, :] - s[None, None, :, :]  # (i, j, image, 2)
    r = np.linalg.norm(d, axis=-1)
    q = np.minimum(r / dr, 1.0)
    w = c * (1 + 3 * q) * (1 - q) ** 3
    dw = -12 * c / dr * q * (1 - q) ** 2
    rho = w.sum(axis=(1, 2))
    g = np.where(r[..., None] > 0, dw[..., None] * d / np.maximum(r, 1e-300)[..., None], 0.0)  # grad_i w
    s_i = e / rho  # P / rho^2
    acc = -np.einsum("ijk,ijka->ia", np.ones_like(r), (s_i[:, None] + s_i[None, :])[:, :, None, None] * g)
    vij = v[:, None, :] - v[None, :, :]
    de = s_i * np.einsum("ija,ijka->i", vij, g)
    return rho, acc, de


def test_sph_rhs_sums_every_periodic_image():
    """dr = 3 > half the box height: the SPH rhs equals an all-images brute-force sum, not the nearest image."""
    from sph.ode import BOX, entropies, paper_gas

    system, y0 = paper_gas(3.0, internal=16.0, kinetic=1.0, seed=3)
    y = y0 + 0.05 * np.random.default_rng(0).standard_normal(y0.size) * np.r_[np.ones(64), np.zeros(16)]
    x, v, e = y[:32].reshape(16, 2), y[32:64].reshape(16, 2), y[64:]
    rho, acc, de = lucy_brute_force_rhs(x, v, e, np.array(BOX), 3.0)
    dy = system.rhs(0.0, y)
    np.testing.assert_allclose(system.fields(y).rho, rho, rtol=1e-12)
    np.testing.assert_allclose(dy[32:64].reshape(16, 2), acc, rtol=0, atol=1e-11 * np.abs(acc).max())
    np.testing.assert_allclose(dy[64:], de, rtol=0, atol=1e-11 * np.abs(de).max())
    # the nearest image alone would be wrong at this range
    dmin = x[:, None] - x[None, :]
    dmin -= np.array(BOX) * np.round(dmin / np.array(BOX))
    qn = np.minimum(np.linalg.norm(dmin, axis=-1) / 3.0, 1.0)
    rho_nearest = (5 / (9 * np.pi) * (1 + 3 * qn) * (1 - qn) ** 3).sum(axis=1)
    assert np.abs(rho_nearest / rho - 1).min() > 0.05  # 8-9 %: far outside the 1e-12 agreement above
    np.testing.assert_allclose(entropies(system, y), e / rho, rtol=1e-12)


def test_sph_sum_of_exponents_is_exact_density_change():
    """Ideal-gas SPH: div F = sum_i dln(rho_i)/dt, so sum lambda = sum_i ln(rho_i(T)/rho_i(0)) / T."""
    from sph.ode import divergence, entropies, paper_gas

    system, y0 = paper_gas(2.5, internal=16.0, kinetic=1.0, seed=1)
    p = LyapunovParams(dt=0.1, steps=40, renorm_every=2, offset=1e-7, seed=1)
    s = lyapunov_spectrum(system.rhs, y0, p, divergence=lambda t, y: divergence(system, y))
    exact = np.log(system.fields(s.y_final).rho / system.fields(y0).rho).sum() / s.t[-1]
    assert abs(exact) > 1e-3  # density changes: a real test of the identity
    assert s.total().mean == pytest.approx(exact, rel=1e-3)
    assert abs(s.contraction().mean - exact) < 0.05 * np.sqrt(np.mean(s.divergence ** 2))
    np.testing.assert_allclose(entropies(system, s.y_final), entropies(system, y0), rtol=1e-4)


# ---------------------------------------------------------------- command line

def test_cli_md_and_sph_write_spectra_and_plots(tmp_path, capsys):
    import h5py

    from hybrid.cli import main
    from hybrid.commands.lyapunov import read_cases

    md, sph = tmp_path / "md.h5", tmp_path / "sph.h5"
    assert main(["lyapunov", "md", "--state", "fluid", "solid", "--steps", "160", "--transient", "0",
                 "--equil", "40", "--out", str(md), "--quiet"]) == 0
    assert main(["lyapunov", "sph", "--case", "e16k1", "--dr", "2", "--steps", "32", "--transient", "0",
                 "--out", str(sph), "--quiet"]) == 0
    assert (tmp_path / "md.png").stat().st_size > 10_000 and (tmp_path / "sph.png").exists()
    with h5py.File(md) as f:
        assert f.attrs["layout"] == "hybrid-lyapunov/1" and f.attrs["numba"] and f.attrs["command_line"]
        g = f["cases/solid"]
        assert g["local"].shape == (16, 64) and g["pair_sums"].shape == (32,)
        np.testing.assert_allclose(g["running"][-1], g["exponents"][()], rtol=1e-12)
        assert g.attrs["rho"] == 1.4 and list(g["observations"].attrs["columns"])[:2] == ["K", "U"]
    cases = read_cases(str(md)) + read_cases(str(sph))
    assert [c["label"] for c in cases] == ["fluid", "solid", "e16k1_dr2"]
    assert main(["lyapunov", "plot", str(md), str(sph), "--png", str(tmp_path / "all.png"), "--normalise"]) == 0
    assert main(["lyapunov", "show", str(sph)]) == 0
    assert "80 of 80 exponents" in capsys.readouterr().out


def test_cli_rejects_bad_input(tmp_path, capsys):
    from hybrid.cli import main

    assert main(["lyapunov", "md", "--n", "50", "--out", str(tmp_path / "x.h5")]) == 2
    assert "n: must be in [16, 36], got 50" in capsys.readouterr().err
    assert main(["lyapunov", "md", "--offset", "small", "--out", str(tmp_path / "x.h5")]) == 2
    assert main(["lyapunov", "md", "--state", "fluid", "solid", "--rho", "1.1",
                 "--out", str(tmp_path / "x.h5")]) == 2


# ---------------------------------------------------------------- exact tangent map and known zeros

def test_quotient_projection_removes_known_zeros_of_a_linear_flow():
    """dy/dt = A y, A = S diag(0.7, -0.4, 0, 0) S^-1: c = row 3 of S^-1 is conserved, b = column 4 of S invariant.

    Restricted to ker c and projected orthogonally to b, the two exponents left are
    exactly those of the RK4 map, ln|P(0.7 h)|/h and ln|P(-0.4 h)|/h.
    """
    S = np.array([[1.0, 0.4, -0.3, 0.2], [0.1, 1.0, 0.5, -0.2], [0.3, -0.2, 1.0, 0.6], [-0.4, 0.1, 0.2, 1.0]])
    Si = np.linalg.inv(S)
    A = S @ np.diag([0.7, -0.4, 0.0, 0.0]) @ Si
    from hybrid.core.lyapunov import quotient_projection

    h = 0.01
    p = LyapunovParams(dt=h, steps=2000, renorm_every=10, transient=2000, method="tangent", n_exponents=2)
    s = lyapunov_spectrum(lambda t, y: y @ A.T, np.zeros(4), p, jvp=lambda t, y, v: v @ A.T,
                          project=lambda t, y, d: quotient_projection(Si[2], S[:, 3], d))
    exact = np.log(np.abs(rk4_growth(h * np.array([0.7, -0.4])))) / h
    np.testing.assert_allclose(s.exponents, exact, rtol=0, atol=1e-9)
    P = quotient_projection(Si[2], S[:, 3])
    np.testing.assert_allclose(P @ P, P, atol=1e-14)  # a projection
    np.testing.assert_allclose(Si[2] @ P.T, 0.0, atol=1e-14)  # onto ker c ...
    np.testing.assert_allclose(P @ S[:, 3], 0.0, atol=1e-14)  # ... orthogonal to b


@pytest.fixture(scope="module")
def sph_gas_state():
    from sph.ode import paper_gas

    system, y0 = paper_gas(2.5, internal=16.0, kinetic=1.0, seed=2)
    rng = np.random.default_rng(1)
    y = y0 + np.r_[0.1 * rng.standard_normal(64), 0.3 * y0[64:] * rng.standard_normal(16)]
    return system, y


def test_sph_jvp_is_the_derivative_of_the_rhs(sph_gas_state):
    """jvp equals central differences of SPHSystem.rhs, the error falling as h^2 (x, v and e directions)."""
    from sph.ode import jvp

    system, y = sph_gas_state
    V = np.random.default_rng(2).standard_normal((6, 80))
    V[3:, :64] = 0.0  # pure energy directions
    J = jvp(system, y, V)
    err = {}
    for h in (1e-3, 1e-4):
        fd = np.array([(system.rhs(0.0, y + h * v) - system.rhs(0.0, y - h * v)) / (2 * h) for v in V])
        err[h] = np.abs(fd - J).max() / np.abs(J).max()
    assert err[1e-4] < 1e-6 and err[1e-3] / err[1e-4] > 90


def test_sph_conserved_gradients_and_invariant_directions(sph_gas_state):
    """Gradients of s_i, E, P against central differences; F(y) and translations lie in ker dC; J T = 0, J B = T."""
    from sph.ode import conserved_gradients, entropies, invariant_directions, jvp

    system, y = sph_gas_state

    def consts(z):
        tot = system.totals(z)
        return np.r_[entropies(system, z), tot["energy"], tot["momentum"]]

    G = conserved_gradients(system, y)
    h = 1e-6
    fd = np.array([(consts(y + h * u) - consts(y - h * u)) / (2 * h) for u in np.eye(80)]).T
    np.testing.assert_allclose(G, fd, rtol=0, atol=1e-8 * np.abs(G).max())
    B = invariant_directions(system, y)
    assert np.abs(G @ B.T).max() < 1e-12 * np.abs(G).max() * np.abs(B).max()
    boost = np.zeros((2, 80))
    boost[0, 32:64:2] = boost[1, 33:64:2] = 1.0
    np.testing.assert_array_equal(jvp(system, y, B[1:]), 0.0)  # translation invariance
    np.testing.assert_allclose(jvp(system, y, boost), B[1:], atol=1e-13)  # Galilean invariance


def test_sph_tangent_spectrum_equals_satellite_spectrum():
    """Over one reference trajectory the exact-jvp tangent spectrum equals the satellites' (offset 1e-7)."""
    from sph.ode import jvp, paper_gas

    system, y0 = paper_gas(2.5, internal=16.0, kinetic=1.0, seed=1)
    p = LyapunovParams(dt=0.1, steps=40, renorm_every=2, offset=1e-7, seed=1)
    sat = lyapunov_spectrum(system.rhs, y0, p)
    tan = lyapunov_spectrum(system.rhs, y0, LyapunovParams(**{**p.todict(), "method": "tangent"}),
                            jvp=lambda t, y, V: jvp(system, y, V))
    np.testing.assert_allclose(tan.exponents, sat.exponents, rtol=0, atol=1e-4 * sat.exponents[0])
    exact = np.log(system.fields(tan.y_final).rho / system.fields(y0).rho).sum() / tan.t[-1]
    assert tan.total().mean == pytest.approx(exact, rel=1e-3)


def test_sph_zero_exponents_removes_22_and_keeps_the_rest():
    """zero_exponents: 80 and 58 exponents over one trajectory; the reduced spectrum keeps the large ones."""
    from sph.ode import expected_zeros, zero_exponents

    r = zero_exponents(T=20.0, transient=2.0)
    assert r.expected == expected_zeros() == 22 and r.full.n == 80 and r.reduced.n == 58
    assert r.block == slice(29, 51)
    np.testing.assert_allclose(r.reduced.exponents[:5], r.full.exponents[:5], atol=3 * r.full.errors[:5].max())
    s = r.summary()
    assert s["count"] == int(np.sum(np.abs(r.full.exponents) < 3 * r.full.errors))
    assert s["gap"] == pytest.approx(r.smallest / np.abs(r.full.exponents[29:51]).max())
