"""Cohesive pair potentials: the Holian-Ravelo spline and truncated-shifted Lennard-Jones.

References: the analytic Lennard-Jones form, finite differences of the kernels' own
energies, the smoothness conditions that define the spline (value, slope and second
derivative continuous at r_s; value and slope zero at r_c), and, for the whole engine,
energy conservation and the virial theorem's finite-difference check of the force loop.
"""

import numpy as np
import pytest

from md import HolianLJ, LennardJones, Posch, Simulation, VelocityVerlet, lattice_state, make_potential
from md.potentials import HOLIAN_A, HOLIAN_B, HOLIAN_RS, lj_energy

RS = (26.0 / 7.0) ** (1.0 / 6.0)


def test_holian_constants_closed_form():
    # A and B recomputed from the matching conditions with the 67/48 range, not from the closed form
    p = float(lj_energy(RS))
    h = 19.0 / 48.0 * RS
    q = 4.0 * (-12.0 * RS ** -13 + 6.0 * RS ** -7)
    a = (3 * p + q * h) / h ** 2
    b = -(2 * p + q * h) / h ** 3
    assert HOLIAN_RS == pytest.approx(RS, rel=1e-15)
    assert HOLIAN_A / RS ** 2 == pytest.approx(a, rel=1e-13)
    assert HOLIAN_B / RS ** 3 == pytest.approx(b, rel=1e-13)
    assert HolianLJ().r_cut == pytest.approx(67.0 / 48.0 * RS, rel=1e-15)


@pytest.mark.parametrize("eps,sigma", [(1.0, 1.0), (0.7, 1.3)])
def test_holian_smooth_at_rs_and_vanishes_at_rc(eps, sigma):
    pot = HolianLJ(eps, sigma)
    rs, rc = RS * sigma, pot.r_cut
    d = 1e-6 * sigma
    phi, f = pot(np.array([rs - d, rs + d]))
    # value and slope continuous (jump across 2d is O(d) resp. O(d^2) since phi'' = 0 at rs)
    assert abs(phi[1] - phi[0]) < 1e-5 * eps
    assert abs(f[1] - f[0]) < 1e-8 * eps / sigma
    # second derivative from each side by one-sided finite differences of F = -phi'
    h = 1e-4 * sigma
    fl = pot(np.array([rs - 2 * h, rs - h]))[1]
    fr = pot(np.array([rs + h, rs + 2 * h]))[1]
    f0 = pot(np.array([rs]))[1][0]
    d2_left = -(f0 - fl[1]) / h
    d2_right = -(fr[0] - f0) / h
    scale = 72.0 * eps / sigma ** 2  # |phi''| at the minimum, for scale
    assert abs(d2_left) < 1e-3 * scale and abs(d2_right) < 1e-3 * scale
    # LJ branch equals the analytic Lennard-Jones below r_s, spline decays to zero at r_c
    r = np.linspace(0.9 * sigma, rs * 0.999, 7)
    np.testing.assert_allclose(pot(r)[0], lj_energy(r, eps, sigma), rtol=1e-14)
    # value and slope vanish at r_c: phi ~ A s^2 and F = -phi' ~ 2 A s as s = r_c - r -> 0
    s = 1e-5 * sigma
    phi_c, f_c = pot(np.array([rc - s, rc, rc * 1.01]))
    a = HOLIAN_A * eps / (RS * sigma) ** 2
    assert phi_c[0] / s ** 2 == pytest.approx(a, rel=1e-4)
    assert f_c[0] / s == pytest.approx(2 * a, rel=1e-4)
    assert phi_c[1] == 0.0 and f_c[1] == 0.0 and phi_c[2] == 0.0 and f_c[2] == 0.0


@pytest.mark.parametrize("pot", [HolianLJ(), HolianLJ(0.7, 1.3), LennardJones(), LennardJones(1.2, 0.9, 3.0)],
                         ids=["holian", "holian-scaled", "lj", "lj-scaled"])
def test_force_is_minus_derivative(pot):
    sigma = pot.params[1]
    r = np.linspace(0.92 * sigma, pot.r_cut * 0.995, 401)
    r = r[np.abs(r - RS * sigma) > 1e-4]
    h = 1e-6
    fd = -(pot(r + h)[0] - pot(r - h)[0]) / (2 * h)
    np.testing.assert_allclose(pot(r)[1], fd, rtol=1e-6, atol=1e-7)


def test_lj_truncated_and_shifted():
    pot = LennardJones(1.0, 1.0, 2.5)
    r = np.array([1.0, 2.0 ** (1 / 6), 2.0, 2.5 - 1e-9, 2.5, 3.0])
    phi, f = pot(r)
    ref = lj_energy(r) - lj_energy(2.5)
    np.testing.assert_allclose(phi[:4], ref[:4], rtol=1e-12, atol=1e-15)
    assert abs(phi[3]) < 1e-9 and phi[4] == 0.0 and phi[5] == 0.0
    assert f[1] == pytest.approx(0.0, abs=1e-12)  # minimum at 2^(1/6)
    assert f[0] == pytest.approx(24.0, rel=1e-14)
    # the force jump at r_c that a truncated LJ keeps: -phi'(2.5) = -0.03899...
    assert f[3] == pytest.approx(24 * (2 * 2.5 ** -13 - 2.5 ** -7), rel=1e-7)


def test_make_potential_and_bad_input():
    assert make_potential("posch").name == "posch"
    assert make_potential("holian-lj").r_cut == pytest.approx(1.73705, abs=1e-5)
    assert make_potential("lj", r_cut=3.0).r_cut == 3.0
    assert make_potential("lj").r_cut == 2.5
    with pytest.raises(ValueError, match="^potential: must be one of posch, lj, holian-lj"):
        make_potential("morse")
    with pytest.raises(ValueError, match="^r_cut: only the 'lj'"):
        make_potential("holian-lj", r_cut=2.0)
    with pytest.raises(ValueError, match="^r_cut: must be >"):
        LennardJones(r_cut=1.0)
    with pytest.raises(ValueError, match="^epsilon:"):
        HolianLJ(-1.0)


def crystal(n=400, kT=0.01, seed=3, a=2.0 ** (1 / 6)):
    rho = 2.0 / (np.sqrt(3.0) * a * a)
    return lattice_state(n, rho, kT, seed=seed, jitter=0.0)


@pytest.mark.parametrize("pot", [HolianLJ(), LennardJones(r_cut=2.5)], ids=["holian", "lj"])
def test_force_loop_matches_energy_gradient_and_virial(pot):
    # force loop against finite differences of its own total energy, virial against a box strain
    st = crystal(n=100 if pot.r_cut < 2 else 196, kT=0.05)
    st.x = st.box.wrap(st.x + 0.05 * np.random.default_rng(1).uniform(-1, 1, st.x.shape))
    sim = Simulation(st, pot, VelocityVerlet(0.001))
    u, f, w = sim.compute()
    h = 1e-6
    for i, a in [(0, 0), (17, 1), (42, 0)]:
        xp, xm = st.x.copy(), st.x.copy()
        xp[i, a] += h
        xm[i, a] -= h
        fd = -(sim.compute(xp)[0] - sim.compute(xm)[0]) / (2 * h)
        assert f[i, a] == pytest.approx(fd, rel=1e-6, abs=1e-7)
    # W_xx = -L_x dU/dL_x at fixed scaled coordinates
    from hybrid.core.box import Box

    def u_at(scale):
        s2 = st.copy()
        s2.box = Box(st.box.lengths * np.array([scale, 1.0]))
        s2.x = st.x * np.array([scale, 1.0])
        return Simulation(s2, pot, VelocityVerlet(0.001)).compute()[0]

    eps = 1e-6
    w_fd = -(u_at(1 + eps) - u_at(1 - eps)) / (2 * eps)
    assert w[0, 0] == pytest.approx(w_fd, rel=1e-6)


@pytest.mark.parametrize("pot", [HolianLJ(), LennardJones(r_cut=2.5)], ids=["holian", "lj"])
def test_nve_crystal_conserves_energy(pot):
    # velocity Verlet: the energy fluctuation falls as dt^2 (ratio 4 for dt halved),
    # sampled at the same times
    spread = []
    for dt in (0.004, 0.002):
        st = crystal(n=196, kT=0.05, seed=5)
        tr = Simulation(st, pot, VelocityVerlet(dt)).run(int(4.0 / dt), sample_every=int(0.04 / dt))
        spread.append(np.std(tr.E))
    assert spread[0] / spread[1] == pytest.approx(4.0, rel=0.1)
    assert spread[1] < 2e-6


@pytest.mark.parametrize("pot", [HolianLJ(), LennardJones(r_cut=2.5), Posch()], ids=["holian", "lj", "posch"])
def test_lyapunov_ode_takes_any_potential(pot):
    # the ODE's all-pairs minimum-image forces against the engine's neighbour-list forces
    from md.ode import MDODE

    n = 16 if pot.r_cut < 2 else 36
    st = lattice_state(n, 0.9 if pot.r_cut > 2 else 1.0, 0.5, seed=2, jitter=0.1)
    ode = MDODE.from_state(st, pot)
    y = ode.pack(st)
    pdot = ode.unpack(ode.rhs(0.0, y))[1]
    u, f, _ = Simulation(st.copy(), pot, VelocityVerlet(0.001)).compute()
    np.testing.assert_allclose(pdot, f, rtol=1e-12, atol=1e-12 * np.abs(f).max())
    assert ode.energies(y)[1][0] == pytest.approx(u, rel=1e-12)
