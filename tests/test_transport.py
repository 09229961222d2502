"""Transport coefficients: heat current, Green-Kubo machinery, LAMMPS cross-checks, SPH table."""

import importlib.util

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.rk4 import rk4_step
from md import MDState, Posch, Simulation, VelocityVerlet, lattice_state
from md.transport import (GreenKubo, autocorrelation, green_kubo, heat_current,
                          nve_from_isokinetic, running_integral, shear_viscosity)
from sph.eos import IdealGas2D
from sph.transport import Transport
from sph.transport_table import TransportTable

HAVE_LAMMPS = importlib.util.find_spec("lammps") is not None
needs_lammps = pytest.mark.skipif(not HAVE_LAMMPS, reason="LAMMPS Python module not installed")


def grid_config(dim, n_side, seed, periodic=True, jitter=0.15):
    """Jittered cubic grid at density 1 with random velocities (kT about 1)."""
    rng = np.random.default_rng(seed)
    g = np.arange(n_side) + 0.5
    x = np.stack(np.meshgrid(*[g] * dim, indexing="ij"), -1).reshape(-1, dim)
    x = x + jitter * rng.uniform(-1, 1, x.shape)
    v = rng.normal(size=x.shape)
    return x, v, np.ones(len(x)), Box([float(n_side)] * dim, [periodic] * dim)


def reference_pairs(x, box):
    """All-pairs (minimum image) displacements d_ij = x_i - x_j, pair energies, forces on i."""
    d = x[:, None, :] - x[None, :, :]
    per = np.asarray(box.periodic)
    d[..., per] -= box.lengths[per] * np.round(d[..., per] / box.lengths[per])
    r2 = (d * d).sum(-1)
    np.fill_diagonal(r2, np.inf)
    t = np.where(r2 < 1.0, 1.0 - r2, 0.0)
    return d, 100.0 * t ** 4, (800.0 * t ** 3)[..., None] * d


def reference_current(x, v, m, box):
    """The three heat-current terms from their definitions, by brute force over ordered pairs."""
    d, phi, f = reference_pairs(x, box)
    e_kin = 0.5 * m * (v * v).sum(1)
    u = 0.5 * phi.sum(1)
    coll = 0.25 * (d * (f * (v[:, None, :] + v[None, :, :])).sum(-1)[..., None]).sum((0, 1))
    return np.array([(e_kin[:, None] * v).sum(0), (u[:, None] * v).sum(0), coll]), e_kin + u


def current(x, v, m, box):
    pot = Posch()
    return heat_current(pot.kind, pot.params, pot.r_cut, x, v, m, box.lengths, box.periodic)


@pytest.mark.parametrize("dim", [2, 3])
def test_heat_current_matches_brute_force_definition(dim):
    x, v, m, box = grid_config(dim, 6, seed=dim)
    x0 = x.copy()
    ref, _ = reference_current(x, v, m, box)
    got = current(x, v, m, box)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_array_equal(x, x0)  # positions untouched


@pytest.mark.parametrize("dim", [2, 3])
def test_heat_current_is_rate_of_energy_moment_for_free_cluster(dim):
    """For a free cluster J = d/dt sum_i r_i e_i exactly; checked by a 4-point central
    difference (error O(h^4)) along the exact motion (RK4 with h = 1e-4, independent forces)."""
    x, v, m, box = grid_config(dim, 6 if dim == 2 else 3, seed=10 + dim, periodic=False)

    def rhs(t, y):
        f = reference_pairs(y[0], box)[2].sum(1)
        return np.stack([y[1], f / m[:, None]])

    def moment(y):
        e = reference_current(y[0], y[1], m, box)[1]
        return (y[0] * e[:, None]).sum(0)

    h = 1e-4
    y0 = np.stack([x, v])
    fwd, bwd = [y0], [y0]
    for _ in range(2):
        fwd.append(rk4_step(rhs, 0.0, fwd[-1], h))
        bwd.append(rk4_step(rhs, 0.0, bwd[-1], -h))
    fd = (moment(bwd[2]) - 8 * moment(bwd[1]) + 8 * moment(fwd[1]) - moment(fwd[2])) / (12 * h)
    j = current(x, v, m, box).sum(0)
    np.testing.assert_allclose(j, fd, rtol=1e-8, atol=1e-8 * np.abs(j).max())


@pytest.mark.parametrize("dim", [2, 3])
def test_heat_current_of_uniform_translation(dim):
    """All atoms moving with u: J = (U + N m u^2/2) u + W u (enthalpy-like current)."""
    x, _, m, box = grid_config(dim, 6, seed=20 + dim)
    u = np.linspace(0.3, -0.7, dim)
    v = np.tile(u, (len(x), 1))
    st = MDState(x.copy(), v, m, box)
    U, _, W = Simulation(st, Posch(), VelocityVerlet(0.001)).compute()
    expected = (U + 0.5 * len(x) * (u @ u)) * u + W @ u
    np.testing.assert_allclose(current(x, v, m, box).sum(0), expected, rtol=1e-12)


@needs_lammps
def test_heat_current_matches_lammps_heat_flux():
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

    from hybrid.lammps.md import build_lammps

    st = lattice_state(64, 1.0, 1.0, seed=3, jitter=0.3)
    st.v = np.random.default_rng(1).normal(size=st.v.shape)
    j = current(st.x, st.v, st.m, st.box)
    lmp = build_lammps(st, Posch(), "lepton")
    try:
        lmp.commands_list(["compute kea all ke/atom", "compute pea all pe/atom",
                           "compute sa all stress/atom NULL virial",
                           "compute flux all heat/flux kea pea sa",
                           "thermo_style custom step c_flux[1]", "run 0"])
        flux = lmp.numpy.extract_compute("flux", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR).copy()
    finally:
        lmp.close()
    np.testing.assert_allclose(j.sum(0), flux[:2], rtol=1e-10)          # J
    np.testing.assert_allclose(j[0] + j[1], flux[3:5], rtol=1e-10)      # convective part


def test_autocorrelation_matches_direct_sum():
    a = np.random.default_rng(0).normal(size=(300, 3))
    acf = autocorrelation(a, 40)
    direct = [np.sum(a[: 300 - k] * a[k:]) / (300 - k) for k in range(40)]
    np.testing.assert_allclose(acf, direct, rtol=1e-12)
    b = np.roll(a, 3, axis=0) + 0.1 * a  # correlated partner, asymmetric in lag
    cross = autocorrelation(a, 40, partner=b)
    sym = [0.5 * (np.sum(a[: 300 - k] * b[k:]) + np.sum(b[: 300 - k] * a[k:])) / (300 - k)
           for k in range(40)]
    np.testing.assert_allclose(cross, sym, rtol=1e-10, atol=1e-12)


def ou_series(n, tau, var, dt, seed, k=2):
    """Exact Ornstein-Uhlenbeck samples: <a(0) a(t)> = var exp(-t/tau) per component."""
    from scipy.signal import lfilter

    rng = np.random.default_rng(seed)
    c = np.exp(-dt / tau)
    xi = rng.normal(size=(n, k)) * np.sqrt(var * (1 - c * c))
    xi[0] = rng.normal(size=k) * np.sqrt(var)  # stationary start
    return lfilter([1.0], [1.0, -c], xi, axis=0)  # a_i = c a_{i-1} + xi_i


def ou_exact(tau, var, dt, t_max, k=2):
    """Trapezoidal integral of the exact discrete correlation k var c^l up to t_max."""
    c, kmax = np.exp(-dt / tau), int(round(t_max / dt))
    return k * var * dt * ((1 - c ** (kmax + 1)) / (1 - c) - 0.5 * (1 + c ** kmax))


def test_green_kubo_recovers_ou_integral_with_honest_errors():
    tau, var, dt, t_max = 0.5, 2.0, 0.05, 5.0
    exact = ou_exact(tau, var, dt, t_max)
    assert exact == pytest.approx(2 * var * tau, rel=2e-3)  # trapezoid error (dt/tau)^2/12
    z = []
    for seed in range(16):
        gk = green_kubo(ou_series(40_000, tau, var, dt, seed), dt, 1.0, t_max, n_blocks=20)
        val, err = gk.at(t_max)
        z.append((val - exact) / err)
    z = np.array(z)
    assert np.all(np.abs(z) < 4)
    assert 0.3 < np.mean(z * z) < 2.2  # chi^2/16: error bars neither too small nor too large


def test_log_slope_recovers_logarithmic_growth():
    t = 0.01 * np.arange(501)
    blocks = np.array([0.3 * np.log(np.maximum(t, 1e-3)) + c for c in (1.0, 1.1, 0.9, 1.05)])
    gk = GreenKubo(t, np.zeros_like(t), np.zeros_like(t), blocks.mean(0), blocks.std(0), blocks, 50.0)
    slope, err = gk.log_slope(0.5, 5.0)
    assert slope == pytest.approx(0.3, rel=1e-12) and err < 1e-12


def test_running_integral_is_trapezoid():
    t = np.linspace(0, 2, 201)
    np.testing.assert_allclose(running_integral(t * t, 0.01)[-1], np.trapezoid(t * t, t), rtol=1e-14)


def test_green_kubo_rejects_bad_input():
    a = np.zeros(1000)
    with pytest.raises(ValueError, match="t_max: must be in"):
        green_kubo(a, 0.01, 1.0, 1.0, n_blocks=20)
    with pytest.raises(ValueError, match="n_blocks: must be >= 4"):
        green_kubo(a, 0.01, 1.0, 0.1, n_blocks=2)
    with pytest.raises(ValueError, match="nlag: must be in"):
        autocorrelation(a, 0)


@needs_lammps
def test_short_viscosity_agrees_native_lammps_green_kubo_and_muller_plathe():
    """eta at rho = 1, kT = 1 (N = 400, 300 time units each): native GK, LAMMPS GK and
    LAMMPS Muller-Plathe agree within 3 combined standard errors (20 blocks of 15 time
    units each).  Measured: 1.284 +- 0.070, 1.290 +- 0.076, 1.354 +- 0.057.  Each SE must
    stay below 0.1 (7% of eta), so that the comparison resolves a 30% disagreement whatever
    the run's noise (at 100 time units with 10 blocks the SEs were 0.07-0.16 and the 3-SE
    test passed anything within 0.6)."""
    from hybrid.lammps.transport import muller_plathe, nve_currents

    st, _ = nve_from_isokinetic(lattice_state(400, 1.0, 1.0, seed=5), Posch(), 0.002, 10_000)
    sim = Simulation(st.copy(), Posch(), VelocityVerlet(0.002))
    tr = sim.run(150_000, sample_every=10)
    assert tr.kT.mean() == pytest.approx(1.0, abs=0.02)  # NVE at the isokinetic mean energy
    native = shear_viscosity(tr.pressure_tensor, st.box.volume, tr.kT.mean(), 0.02, 0.5, 20).at(0.5)
    lmp = nve_currents(st, Posch(), 150_000, 10).viscosity(0.5, 20).at(0.5)
    mp = muller_plathe(st, Posch(), "viscosity", 300, 150_000, 10_000, n_blocks=20)
    assert max(native[1], lmp[1], mp.err) < 0.1, (native, lmp, mp.value, mp.err)
    for a, b in ((native, lmp), (native, (mp.value, mp.err)), (lmp, (mp.value, mp.err))):
        assert abs(a[0] - b[0]) < 3 * np.hypot(a[1], b[1]), (native, lmp, mp.value, mp.err)
    assert mp.gradient > 5 * mp.gradient_err  # a resolved linear response


def table_example():
    rho, kT = np.array([0.9, 1.0, 1.1]), np.array([0.8, 1.0, 1.2])
    R, T = np.meshgrid(rho, kT, indexing="ij")
    f = lambda a, b: 1.0 + 2.0 * a - 0.5 * b + 3.0 * a * b  # bilinear: interpolated exactly
    return TransportTable(rho, kT, f(R, T), 0.5 * f(R, T), 4.0 * f(R, T)), f


def test_transport_table_interpolates_bilinear_exactly_and_uses_eos_temperature():
    table, f = table_example()
    rng = np.random.default_rng(0)
    rho, e = rng.uniform(0.9, 1.1, 50), rng.uniform(0.8, 1.2, 50)
    eta, eta_b, kappa = table.coefficients(rho, e, IdealGas2D())  # ideal gas: kT = e
    np.testing.assert_allclose(eta, f(rho, e), rtol=1e-13)
    np.testing.assert_allclose(eta_b, 0.5 * f(rho, e), rtol=1e-13)
    np.testing.assert_allclose(kappa, 4.0 * f(rho, e), rtol=1e-13)
    assert table.viscous and table.conducting


def test_transport_table_clamps_with_warning_and_single_point_is_constant_law():
    table, f = table_example()
    with pytest.warns(RuntimeWarning, match="outside the table"):
        eta = table.at(np.array([1.5]), np.array([1.0]))[0]
    assert eta[0] == pytest.approx(f(1.1, 1.0))
    one = TransportTable([1.0], [1.0], [[1.3]], [[0.4]], [[5.9]])
    const = Transport(eta=1.3, eta_bulk=0.4, kappa=5.9)
    rho, e = np.array([0.95, 1.05]), np.array([1.4, 1.5])
    for a, b in zip(one.coefficients(rho, e, IdealGas2D()), const.coefficients(rho, e, IdealGas2D())):
        np.testing.assert_allclose(a, b, rtol=1e-15)


def test_transport_table_hdf5_round_trip(tmp_path):
    table, _ = table_example()
    errs = {"eta": np.full((3, 3), 0.01)}
    t = TransportTable(table.rho, table.kT, table.eta, table.eta_bulk, table.kappa, errors=errs,
                       meta={"method": "test"})
    path = tmp_path / "t.h5"
    t.write(path)
    back = TransportTable.read(path)
    np.testing.assert_array_equal(back.kappa, t.kappa)
    np.testing.assert_array_equal(back.errors["eta"], errs["eta"])
    assert np.isnan(back.errors["kappa"]).all() and back.meta["method"] == "test"


def test_transport_table_rejects_bad_input():
    with pytest.raises(ValueError, match="rho: must be a strictly increasing"):
        TransportTable([1.0, 0.9], [1.0], [[1], [1]], [[1], [1]], [[1], [1]])
    with pytest.raises(ValueError, match="kappa: must be finite and >= 0"):
        TransportTable([1.0], [1.0], [[1.0]], [[0.0]], [[-1.0]])


@needs_lammps
def test_lammps_shear_energy_ledger_and_the_nvt_sllod_double_count():
    """Planar shear in LAMMPS: with fix nvt on the peculiar velocities the energy ledger
    closes (heat + change of H0 = rate V int(-P_xy) dt, to the integrator's error); with
    fix nvt/sllod (LAMMPS 2025.7) the surplus equals exactly the kinetic-stress work,
    i.e. the SLLOD term is applied on top of lab-frame velocities (dp/dt = F - 2 rate p_y)."""
    from hybrid.lammps.transport import homogeneous_shear

    st, _ = nve_from_isokinetic(lattice_state(144, 1.0, 1.0, seed=6), Posch(), 0.002, 4000)
    newton = homogeneous_shear(st, Posch(), 0.1, 40_000, 2000, sllod=False)
    sllod = homogeneous_shear(st, Posch(), 0.1, 40_000, 2000, sllod=True)
    # the ledger's residual for exact dynamics is a few eps (O(dt) bias handling in LAMMPS)
    assert abs(newton.excess) < 0.15 * newton.work_kinetic, newton
    assert sllod.excess / sllod.work_kinetic == pytest.approx(1.0, abs=0.15), (
        "LAMMPS fix nvt/sllod no longer adds the kinetic work twice: recheck "
        "hybrid.lammps.transport.homogeneous_shear and the SLLOD note in the README")
    assert newton.profile_slope == pytest.approx(1.0, abs=0.1)
