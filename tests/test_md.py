"""MD engine: forces, conservation laws, integrators, in 2D and 3D."""

import numpy as np
import pytest

from hybrid.core.box import Box
from md import (GaussianIsokinetic, MDState, Posch, Simulation, SimulationUnstable, VelocityVerlet,
                lattice_state, maxwell_velocities)
from md.potentials import Tabulated
from md.state import lattice_shape, triangular_lattice


def dense_state(dim, n_side=6, rho=1.0, kT=1.0, seed=0):
    """Jittered simple-cubic (3D) or triangular (2D) configuration at density rho."""
    if dim == 2:
        return lattice_state(n_side * n_side, rho, kT, seed=seed, jitter=0.2)
    rng = np.random.default_rng(seed)
    a = rho ** (-1.0 / 3.0)
    g = np.arange(n_side) + 0.5
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3) * a
    box = Box([n_side * a] * 3)
    x = box.wrap(x + 0.15 * a * rng.uniform(-1, 1, x.shape))
    m = np.ones(len(x))
    return MDState(x, maxwell_velocities(m, 3, kT, rng), m, box)


def test_posch_potential_values():
    pot = Posch(epsilon=2.0, sigma=1.5)
    u, f = pot(np.array([0.0, 0.75, 1.5, 2.0]))
    np.testing.assert_allclose(u, [200.0, 200.0 * 0.75**4, 0.0, 0.0], rtol=1e-14)
    # the paper: phi(0.8269 sigma) = eps for eps = sigma = 1
    assert Posch()(0.8269)[0][0] == pytest.approx(1.0, abs=2e-3)


@pytest.mark.parametrize("dim", [2, 3])
def test_forces_are_minus_gradient_of_energy(dim):
    st = dense_state(dim)
    sim = Simulation(st, Posch(), VelocityVerlet(0.002))
    u0, f, w = sim.compute()
    rng = np.random.default_rng(1)
    h = 1e-6
    for i in rng.choice(st.n, 6, replace=False):
        for a in range(dim):
            xp, xm = st.x.copy(), st.x.copy()
            xp[i, a] += h
            xm[i, a] -= h
            fd = -(sim.compute(xp)[0] - sim.compute(xm)[0]) / (2 * h)
            assert f[i, a] == pytest.approx(fd, rel=1e-6, abs=1e-6)


@pytest.mark.parametrize("dim", [2, 3])
def test_virial_is_strain_derivative_of_energy(dim):
    """W_aa = -L_a dU/dL_a under affine stretching of axis a (an independent definition)."""
    st = dense_state(dim)
    sim = Simulation(st, Posch(), VelocityVerlet(0.002))
    _, _, w = sim.compute()
    assert np.allclose(w, w.T, rtol=1e-12, atol=1e-12)
    h = 1e-6
    for a in range(dim):
        def energy(scale):
            lengths = st.box.lengths.copy()
            lengths[a] *= scale
            x = st.x.copy()
            x[:, a] *= scale
            s = MDState(x, st.v, st.m, Box(lengths))
            return Simulation(s, Posch(), VelocityVerlet(0.002)).compute()[0]
        dudeps = (energy(1 + h) - energy(1 - h)) / (2 * h)
        assert w[a, a] == pytest.approx(-dudeps, rel=1e-6)


@pytest.mark.parametrize("dim", [2, 3])
def test_newtons_third_law_and_threads(dim):
    st = dense_state(dim)
    u1, f1, w1 = Simulation(st, Posch(), VelocityVerlet(0.002)).compute()
    np.testing.assert_allclose(f1.sum(axis=0), 0.0, atol=1e-11)
    u2, f2, w2 = Simulation(st, Posch(), VelocityVerlet(0.002), threads=2).compute()
    assert u2 == pytest.approx(u1, rel=1e-13)
    np.testing.assert_allclose(f2, f1, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(w2, w1, rtol=1e-12)


def test_all_pairs_reference_2d():
    """Energy equals a direct O(N^2) minimum-image sum."""
    st = dense_state(2, n_side=8)
    u, _, _ = Simulation(st, Posch(), VelocityVerlet(0.002)).compute()
    d = st.x[:, None, :] - st.x[None, :, :]
    d -= st.box.lengths * np.round(d / st.box.lengths)
    r2 = (d**2).sum(-1)[np.triu_indices(st.n, 1)]
    ref = (100 * (1 - r2[r2 < 1]) ** 4).sum()
    assert u == pytest.approx(ref, rel=1e-12)


def test_skin_list_is_every_pair_in_range_but_those_across_the_crack():
    """:func:`md.simulation.skin_list` against a direct O(N^2) minimum-image search: every pair closer
    than r_list once, none of opposite crack labels, positions wrapped in place."""
    from hybrid.core.neighbours import cell_plan
    from md.simulation import skin_list

    st = dense_state(2, n_side=8)
    rng = np.random.default_rng(2)
    side = rng.integers(-1, 2, st.n).astype(np.int8)
    lengths, periodic, r_list = st.box.lengths, st.box.periodic, 1.3
    x = st.x + lengths * rng.integers(-1, 2, st.x.shape)  # unwrapped by whole periods
    start, jlist, image, shifts = skin_list(x, lengths, periodic, r_list, cell_plan(lengths, periodic, r_list), side)
    assert np.allclose(x, st.box.wrap(st.x), atol=1e-12)
    i = np.repeat(np.arange(st.n), np.diff(start))
    d = x[i] - x[jlist] - shifts[image] * lengths
    assert (np.einsum("pa,pa->p", d, d) < r_list ** 2).all()
    d = st.x[:, None, :] - st.x[None, :, :]
    d -= lengths * np.round(d / lengths)
    ii, jj = np.triu_indices(st.n, 1)
    near = ((d ** 2).sum(-1)[ii, jj] < r_list ** 2) & (side[ii] * side[jj] >= 0)
    assert sorted(map(tuple, np.sort(np.c_[i, jlist], axis=1))) == sorted(zip(ii[near], jj[near]))


def energy_drift(dt, t_total=2.0, dim=2):
    st = dense_state(dim, n_side=10 if dim == 2 else 6, seed=4)
    sim = Simulation(st, Posch(), VelocityVerlet(dt))
    steps = int(round(t_total / dt))
    tr = sim.run(steps, sample_every=5, segment=1000)
    e = tr.K + tr.U
    p = (st.m[:, None] * st.v).sum(axis=0)
    return np.max(np.abs(e - e[0])) / st.n, np.abs(p).max()


@pytest.mark.parametrize("dim", [2, 3])
def test_nve_energy_conservation_and_dt2_scaling(dim):
    err1, p1 = energy_drift(0.002, dim=dim)
    err2, _ = energy_drift(0.001, dim=dim)
    # stated bound: |E(t) - E(0)|/N < 5e-4 eps (3.5e-4 relative) over t = 2 at dt = 0.002
    assert err1 < 5e-4
    assert 3.0 < err1 / err2 < 5.0  # second order: halving dt divides the error by 4
    assert p1 < 1e-11  # momentum conserved to round-off


@pytest.mark.parametrize("dim", [2, 3])
def test_isokinetic_trajectory_matches_a_tight_ode_solution(dim):
    """36 atoms (2D) or 64 (3D) over t = 0.2: Zhang's isokinetic splitting against scipy's DOP853 (rtol =
    atol = 1e-12) of dx/dt = v, dv/dt = F/m - zeta v, zeta = sum F.v / sum m v^2, with F
    from the force engine (itself checked against finite differences above).  The
    splitting's global error is O(dt^2): measured max |dv| 1.9e-3, 4.8e-4, 1.2e-4 at
    dt = 0.004, 0.002, 0.001 in 2D.  The friction matters: plain velocity Verlet from the same
    start is off by 2.3 (2D)."""
    from scipy.integrate import solve_ivp

    st0 = dense_state(dim, n_side=6 if dim == 2 else 4, seed=9)
    n = st0.n
    box, m = st0.box, st0.m[:, None]
    forces = Simulation(st0.copy(), Posch(), VelocityVerlet(0.002))

    def rhs(t, y):
        x, v = y[:n * dim].reshape(n, dim), y[n * dim:].reshape(n, dim)
        f = forces.compute(box.wrap(x))[1]
        zeta = (f * v).sum() / (m * v * v).sum()
        return np.concatenate([v.ravel(), (f / m - zeta * v).ravel()])

    T = 0.2
    sol = solve_ivp(rhs, (0.0, T), np.concatenate([st0.x.ravel(), st0.v.ravel()]), method="DOP853",
                    rtol=1e-12, atol=1e-12)
    assert sol.success
    x_ref, v_ref = sol.y[:n * dim, -1].reshape(n, dim), sol.y[n * dim:, -1].reshape(n, dim)
    assert 0.5 * (m * v_ref ** 2).sum() == pytest.approx(st0.kinetic_energy(), rel=1e-10)

    def error(integrator):
        st = st0.copy()
        Simulation(st, Posch(), integrator).run(int(round(T / integrator.dt)), sample_every=1)
        dx = st.x - x_ref
        dx -= box.lengths * np.round(dx / box.lengths)
        return np.abs(dx).max(), np.abs(st.v - v_ref).max()

    (ex1, ev1), (ex2, ev2) = error(GaussianIsokinetic(0.002)), error(GaussianIsokinetic(0.001))
    assert ev1 < 1e-3 and ex1 < 1e-4
    assert 3.5 < ev1 / ev2 < 4.5 and 3.5 < ex1 / ex2 < 4.5  # second order
    assert error(VelocityVerlet(0.002))[1] > 100 * ev1


def test_isokinetic_matches_gaussian_equations_of_motion():
    """One kick against a fine RK4 integration of dv/dt = F/m - zeta v at fixed F."""
    from md.integrators import kick

    rng = np.random.default_rng(2)
    v = rng.normal(size=(20, 2))
    f = 5 * rng.normal(size=(20, 2))
    minv = np.ones(20)
    k0 = 0.5 * (v**2).sum()
    h = 0.01
    vk = v.copy()
    kick(True, vk, f, np.ones(20), minv, h, k0)

    def rhs(u):
        zeta = (f * u).sum() / (u * u).sum()
        return f - zeta * u
    u = v.copy()
    n = 2000
    for _ in range(n):
        k1 = rhs(u)
        k2 = rhs(u + 0.5 * h / n * k1)
        k3 = rhs(u + 0.5 * h / n * k2)
        k4 = rhs(u + h / n * k3)
        u = u + h / n / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    np.testing.assert_allclose(vk, u, rtol=1e-10, atol=1e-12)


def test_resume_at_segment_boundary_is_bitwise():
    a = lattice_state(100, 1.0, 1.0, seed=3)
    b = a.copy()
    Simulation(a, Posch(), GaussianIsokinetic(0.002)).run(2000)
    sb = Simulation(b, Posch(), GaussianIsokinetic(0.002))
    sb.run(1000)
    sb.run(1000)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.v, b.v)


def test_pruned_inner_list_changes_nothing():
    """The force loop reads a list pruned to r_c + s, picked again whenever an atom has moved
    s/2 (s = 0.03: a pick every few steps); s = skin is the plain Verlet list.  Pairs summed
    in the same order: the same run bit for bit, the outer list rebuilt at the same steps."""
    runs = []
    for prune in (0.03, 0.3):
        sim = Simulation(lattice_state(400, 1.0, 1.0, seed=4), Posch(), GaussianIsokinetic(0.002),
                         skin=0.3, prune=prune, threads=1)
        tr = sim.run(300)
        runs.append((sim, tr))
    (a, ta), (b, tb) = runs
    assert a.prunes > 3 * a.rebuilds > 0 and a.rebuilds == b.rebuilds
    assert np.array_equal(a.state.x, b.state.x) and np.array_equal(a.state.v, b.state.v)
    assert np.array_equal(ta.U, tb.U) and np.array_equal(ta.W, tb.W)


def test_tabulated_potential_matches_exact():
    r = np.linspace(0.05, 1.0, 20001)
    u, f = Posch()(r)
    tab = Tabulated(r, u, f)
    st = dense_state(2)
    u1, f1, _ = Simulation(st, Posch(), VelocityVerlet(0.002)).compute()
    u2, f2, _ = Simulation(st, tab, VelocityVerlet(0.002)).compute()
    # linear interpolation error h^2/8 max|phi''| with h = 4.75e-5, |phi''| <= 800
    assert abs(u2 - u1) / st.n < 1e-6
    assert np.abs(f2 - f1).max() < 1e-5 * np.abs(f1).max()


def test_lattice_and_initial_state():
    x, box = triangular_lattice(400, 0.9)
    assert 400 / box.volume == pytest.approx(0.9, rel=1e-14)
    d = x[:, None] - x[None]
    d -= box.lengths * np.round(d / box.lengths)
    r = np.sqrt((d**2).sum(-1)) + np.eye(400) * 10
    a = np.sqrt(2 / (np.sqrt(3) * 0.9))
    assert r.min() == pytest.approx(a, rel=1e-12)
    assert ((np.abs(r - a) < 1e-9).sum(axis=1) == 6).all()  # six neighbours: triangular
    st = lattice_state(400, 0.9, 1.3, seed=5)
    assert st.kT() == pytest.approx(1.3, rel=1e-14)
    assert np.abs((st.m[:, None] * st.v).sum(0)).max() < 1e-12
    assert np.array_equal(lattice_state(400, 0.9, 1.3, seed=5).v, st.v)
    with pytest.raises(ValueError, match="n:"):
        lattice_shape(7)


@pytest.mark.parametrize("kwargs, name", [
    (dict(rho=-1.0), "rho"), (dict(kT=0.0), "kT"),
])
def test_bad_state_parameters(kwargs, name):
    args = dict(n=100, rho=1.0, kT=1.0) | kwargs
    with pytest.raises(ValueError, match=f"^{name}:"):
        lattice_state(**args)


def test_bad_run_parameters():
    st = lattice_state(100, 1.0, 1.0)
    with pytest.raises(ValueError, match="^dt:"):
        VelocityVerlet(-0.1)
    with pytest.raises(ValueError, match="^n:"):
        Simulation(lattice_state(4, 1.0, 1.0), Posch(), VelocityVerlet(0.002))
    with pytest.raises(ValueError, match="^skin:"):
        Simulation(st, Posch(), VelocityVerlet(0.002), skin=0)
    with pytest.raises(ValueError, match="^prune:"):
        Simulation(st, Posch(), VelocityVerlet(0.002), skin=0.3, prune=0.4)


def test_blow_up_stops_with_step_and_keeps_state():
    st = lattice_state(100, 1.0, 1.0, seed=1)
    sim = Simulation(st, Posch(), VelocityVerlet(0.01))
    sim.run(1000)
    x_before = st.x.copy()
    step_before = st.step
    sim.state.v *= 30.0  # heat it violently: the next segment explodes
    with pytest.raises(SimulationUnstable, match=r"step \d+: .*reduce --dt"):
        sim.run(5000)
    assert st.step == step_before and np.array_equal(st.x, x_before)


def test_a_non_finite_velocity_stops_the_run_at_the_next_step():
    """A NaN velocity makes the next drift's move NaN: the run stops there (not hundreds of steps later,
    when a sampled energy might show it), with the state of the last good segment kept.  Python's
    ``max(0.0, nan)`` is 0.0, so a running maximum of the moves must keep the NaN wherever it comes."""
    from md.integrators import sticky_max

    nan = float("nan")
    assert np.isnan(sticky_max(0.0, nan)) and np.isnan(sticky_max(nan, 0.0)) and sticky_max(1.0, 2.0) == 2.0
    st = lattice_state(400, 1.0, 1.0, seed=0, jitter=0.2)
    sim = Simulation(st, Posch(), VelocityVerlet(0.002))
    sim.run(5)
    x_good = st.x.copy()
    st.v[7, 0] = nan
    with pytest.raises(SimulationUnstable, match=r"step 6: non-finite"):
        sim.run(300)
    assert st.step == 5 and np.array_equal(st.x, x_good)
