"""Materials (sph.material): a stress law with history in the flat state, advanced by the engine's RK4.

The law used is the relaxation law sigma = -P I + S, dS/dt = -S/tau, whose history has the
analytic solution S(t) = S(0) exp(-t/tau) whatever the flow does.
"""

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from sph import (IdealGas2D, SPHParams, SPHSimulation, SPHState, SPHSystem, Transport, channel, history,
                 newtonian, relaxation, unpack)


def gas(n_side=6, seed=3, h=None):
    """A jittered, moving periodic 2D ideal gas; ``h`` history values (n, 4) or none."""
    rng = np.random.default_rng(seed)
    i, j = np.meshgrid(np.arange(n_side), np.arange(n_side))
    x = np.column_stack([i.ravel(), j.ravel()]) + 0.5 + rng.normal(0, 0.08, (n_side * n_side, 2))
    v = rng.normal(0, 0.2, x.shape)
    return SPHState(x, v - v.mean(0), rng.uniform(0.8, 1.2, len(x)), 1.0, Box([n_side, n_side]), h=h)


def random_stress(n, seed=4):
    s = np.random.default_rng(seed).normal(0, 0.3, (n, 2, 2))
    return (s + s.transpose(0, 2, 1)).reshape(n, 4)


W = WeightFunction("lucy", 2.2, 2)


def test_history_is_part_of_the_flat_state_and_its_rate_is_the_law():
    """y = (x, v, e, h) with d*d values per particle, in the state's order (the engine
    sorts particles into cell order inside); dh/dt = -h/tau exactly; stacks of states
    (Lyapunov satellites) are evaluated row by row."""
    tau = 0.7
    h0 = random_stress(36)
    st = gas(h=h0)
    sys = SPHSystem(st, SPHParams(W, IdealGas2D(), law=relaxation(tau)))
    y = st.pack()
    assert sys.n_state == y.size == 36 * (2 * 2 + 1 + 4)
    np.testing.assert_array_equal(history(y, 36, 2, 4), h0)
    dy = sys.rhs(0.0, y)
    np.testing.assert_allclose(history(dy, 36, 2, 4), -h0 / tau, rtol=1e-15)
    np.testing.assert_array_equal(unpack(dy, 36, 2, 4)[0], st.v)
    stack = np.stack([y, y + 1e-3])
    np.testing.assert_allclose(sys.rhs(0.0, stack)[0], dy, rtol=0, atol=0)


def test_history_enters_the_stress_and_its_work_the_energy():
    """sigma = (Newtonian sigma) + S exactly; the pair forces still conserve momentum and
    sum m (v.a + de/dt) = 0: the work S : grad v / rho is in the energy equation."""
    h0 = random_stress(36)
    tr = Transport(eta=0.3, eta_bulk=0.1, kappa=0.2)
    st = gas(h=h0)
    f = SPHSystem(st, SPHParams(W, IdealGas2D(), tr, law=relaxation(1.0))).fields(st.pack())
    st0 = gas()
    f0 = SPHSystem(st0, SPHParams(W, IdealGas2D(), tr)).fields(st0.pack())
    np.testing.assert_allclose(f.stress - f0.stress, h0.reshape(-1, 2, 2), rtol=1e-12, atol=1e-14)
    assert np.abs(f.accel - f0.accel).max() > 1e-2
    p = st.m[:, None] * f.accel
    assert np.abs(p.sum(0)).max() < 1e-13 * np.abs(p).sum()
    power = st.m * (np.einsum("ia,ia->i", st.v, f.accel) + f.de_dt)
    assert abs(power.sum()) < 1e-13 * np.abs(power).sum()
    work = np.einsum("iab,iab->i", h0.reshape(-1, 2, 2), f.grad_v) / f.rho
    np.testing.assert_allclose(f.de_dt - f0.de_dt, work, rtol=1e-10, atol=1e-13)


def test_rk4_integrates_the_history_to_the_analytic_solution():
    """Through one relaxation time the engine's RK4 gives S(t) = S(0) exp(-t/tau) with an
    error that falls as dt^4, while the gas moves under that stress."""
    tau, T = 0.5, 0.5
    h0 = random_stress(36)
    err = []
    for steps in (10, 20):
        st = gas(h=h0)
        sim = SPHSimulation(st, SPHParams(W, IdealGas2D(), law=relaxation(tau)), dt=T / steps, check_dt=False)
        sim.run(steps)
        err.append(np.abs(st.h - h0 * np.exp(-T / tau)).max())
        assert np.abs(st.x - gas().x).max() > 1e-3  # the particles moved meanwhile
    assert err[0] < 1e-5 * np.abs(h0).max()
    assert 12 < err[0] / err[1] < 20


def test_boundary_particles_hold_their_history():
    W2 = WeightFunction("lucy", 2.5, 2)
    st = channel(W2, nx=6, ny=6, spacing=1.0, rho=1.0, e=1.0, kT_bottom=1.0, kT_top=1.0)
    st.h = random_stress(st.n)
    dy = SPHSystem(st, SPHParams(W2, IdealGas2D(), law=relaxation(2.0))).rhs(0.0, st.pack())
    dh = history(dy, st.n, 2, 4)
    assert np.all(dh[st.boundary] == 0)
    np.testing.assert_allclose(dh[st.fluid], -st.h[st.fluid] / 2.0, rtol=1e-15)


def test_newtonian_law_has_no_history_and_bad_input_is_refused():
    assert newtonian().n_history(3) == 0 and relaxation(1.0).n_history(3) == 9
    with pytest.raises(ValueError, match=r"^h: the stress law 'relaxation' carries 4 history values"):
        SPHSystem(gas(), SPHParams(W, IdealGas2D(), law=relaxation(1.0)))
    with pytest.raises(ValueError, match=r"^tau: must be a finite number > 0"):
        relaxation(0.0)
    with pytest.raises(ValueError, match=r"^law: must be a StressLaw"):
        SPHParams(W, law="solid")
    with pytest.raises(ValueError, match=r"^wall_energy: must be one of eos, temperature"):
        SPHParams(W, wall_energy="md")
