"""One-step pair viscosity (sph.viscosity): all-pairs reference, Navier-Stokes limit, conservation, stable step."""

import itertools

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from sph import (IdealGas2D, IsentropicGas, SPHParams, SPHSimulation, SPHState, SPHSystem,
                 SPHUnstable, Transport, lattice_mass, square_lattice)


def brute_force(W, state, eta, eta_b, eps):
    """The pair form as printed in sph.viscosity, as numpy double sums over all particles and images."""
    x, v, m, L = state.x, state.v, state.m, state.box.lengths
    n, d = x.shape
    reach = int(np.ceil(W.dr / L.min())) + 1
    shifts = np.array(list(itertools.product(range(-reach, reach + 1), repeat=d)), float)
    disp = x[:, None, None, :] - x[None, :, None, :] - shifts[None, None, :, :] * L
    r = np.linalg.norm(disp, axis=-1)
    inside = (r < W.dr) & (r > 0)
    w, dw = W.evaluate(np.where(inside, r, 0.0))
    rho = m * W.w0 + np.einsum("j,ijs->i", m, np.where(inside, w, 0.0))
    rs = np.where(inside, r, 1.0)
    f = np.where(inside, dw * rs / (rs * rs + eps * eps), 0.0) / np.outer(rho, rho)[..., None]
    e = disp / rs[..., None]
    vij = (v[:, None, :] - v[None, :, :])[:, :, None, :]
    ev = np.einsum("ijsa,ijsa->ijs", e, vij)
    zeta = eta_b + eta * (1 - 2 / d)
    a, b = 2 * eta - zeta, (d + 2) * zeta
    acc = np.einsum("j,ijs,ijsa->ia", m, f, a * vij + b * ev[..., None] * e)
    de = -0.5 * np.einsum("j,ijs,ijs->i", m, f, a * np.einsum("ijsa,ijsa->ijs", vij, vij) + b * ev * ev)
    return acc, de


def _random_state(dim, edge, n, seed=3):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, edge, (n, dim))
    v = rng.normal(0, 0.3, (n, dim))
    return SPHState(x, v, 1.0, rng.uniform(0.8, 1.2, n), Box([edge] * dim))


@pytest.mark.parametrize("name, dim, edge", [("lucy", 2, 5.0), ("cusp", 2, 2.2), ("monaghan", 3, 3.1)])
def test_pair_viscosity_matches_all_pairs_reference(name, dim, edge):
    W = WeightFunction(name, 1.6, dim)
    st = _random_state(dim, edge, 30 if dim == 2 else 24)
    eta, eta_b = 0.7, 0.4
    # a pressure-free gas (K tiny) so that accel and de/dt are the viscous terms alone
    params = SPHParams(W, IsentropicGas(K=1e-300), Transport(eta=eta, eta_bulk=eta_b), viscosity="pair")
    f = SPHSystem(st, params).fields(st.pack())
    acc, de = brute_force(W, st, eta, eta_b, params.softening * W.dr)
    np.testing.assert_allclose(f.accel, acc, rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(f.de_dt, de, rtol=1e-11, atol=1e-13)
    assert np.all(f.de_dt >= 0)  # a, b >= 0: viscous heating only


@pytest.mark.parametrize("dim", [2, 3])
def test_momentum_and_energy_balance_to_round_off(dim):
    """sum m a = 0 and sum m (v.a + de/dt) = 0 for every state (pressure work included)."""
    W = WeightFunction("lucy", 1.6, dim)
    st = _random_state(dim, 4.0 if dim == 2 else 3.0, 40)
    params = SPHParams(W, IdealGas2D(), Transport(eta=0.9, eta_bulk=0.3), viscosity="pair")
    f = SPHSystem(st, params).fields(st.pack())
    p = st.m[:, None] * f.accel
    assert np.abs(p.sum(0)).max() < 1e-13 * np.abs(p).sum()
    power = st.m * (np.einsum("ia,ia->i", st.v, f.accel) + f.de_dt)
    assert abs(power.sum()) < 1e-13 * np.abs(power).sum()


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("longitudinal", [False, True])
def test_lattice_wave_gets_the_navier_stokes_force(dim, longitudinal):
    """A long sine wave on a square (cubic) lattice: dv/dt = -(nu + zeta/rho) k^2 v (longitudinal)
    or -nu k^2 v (shear), zeta = eta_b + eta (1 - 2/d).

    With dr = 4 spacings the lattice sums are close to the integrals (at dr = 2.5 the
    square lattice's fourth moment makes the bulk term's shear part 5 % low); the
    smoothing error is O((k dr)^2), 0.5 % at 48 spacings per wavelength.
    """
    W = WeightFunction("lucy", 4.0, dim)
    L, side = 48, 3
    counts = [side] * dim
    counts[1] = L
    grid = np.stack(np.meshgrid(*[np.arange(c) + 0.5 for c in counts], indexing="ij"), -1).reshape(-1, dim)
    k = 2 * np.pi / L
    axis = 1 if longitudinal else 0
    v = np.zeros_like(grid)
    v[:, axis] = 1e-3 * np.sin(k * grid[:, 1])
    st = SPHState(grid, v, 1.0, lattice_mass(W, 1.0, 1.0), Box([float(c) for c in counts]))
    eta, eta_b = 0.8, 0.5
    params = SPHParams(W, IdealGas2D(), Transport(eta=eta, eta_bulk=eta_b), viscosity="pair")
    f = SPHSystem(st, params).fields(st.pack())
    coef = eta + (eta_b + eta * (1 - 2 / dim) if longitudinal else 0.0)
    expect = -coef * k * k * v[:, axis] / f.rho
    big = np.abs(v[:, axis]) > 0.5e-3
    np.testing.assert_allclose(f.accel[big, axis] / expect[big], 1.0, atol=0.015)


def test_zigzag_is_damped_by_the_pair_form_not_by_the_stress_form():
    """A row-to-row alternating shear velocity: the two-step stress barely feels it, the pair form does."""
    W = WeightFunction("lucy", 2.5, 2)
    x = square_lattice(4, 12, 1.0)
    v = np.zeros_like(x)
    v[:, 0] = 1e-3 * (-1.0) ** np.floor(x[:, 1])
    st = SPHState(x, v, 1.0, lattice_mass(W, 1.0, 1.0), Box([4.0, 12.0]))
    rate = {}
    for form in ("stress", "pair"):
        f = SPHSystem(st, SPHParams(W, IdealGas2D(), Transport(eta=1.0), viscosity=form)).fields(st.pack())
        rate[form] = -np.mean(f.accel[:, 0] / v[:, 0])
    # finite-difference Laplacian of the zigzag with one-spacing rows: nu * 4 / s^2
    assert rate["pair"] > 1.0 and rate["stress"] < 0.1 * rate["pair"]


def _perturbed(viscosity, dt_factor):
    rng = np.random.default_rng(5)
    W = WeightFunction("cusp", 3.0, 2)
    x = square_lattice(10, 10, 1.0) + rng.normal(0, 0.05, (100, 2))
    v = rng.normal(0, 1e-3, (100, 2))
    st = SPHState(x, v - v.mean(0), 1.0, lattice_mass(W, 1.0, 1.0), Box([10.0, 10.0]))
    params = SPHParams(W, IdealGas2D(), Transport(eta=10.0, eta_bulk=5.0), viscosity=viscosity)
    limit = SPHSimulation(st.copy(), params, 1.0, check_dt=False).limit
    return SPHSimulation(st, params, dt_factor * limit.dt, check_dt=dt_factor <= 1.0), limit


def test_pair_form_is_stable_at_its_estimate_and_blows_up_at_three_times_it():
    sim, limit = _perturbed("pair", 1.0)
    assert limit.limiting == "viscous"
    sim.run(200, sample_every=50)
    assert np.abs(sim.state.v).max() < 1e-2
    rng_sim, _ = _perturbed("pair", 3.0)
    with pytest.raises(SPHUnstable):
        rng_sim.run(200)


def test_unknown_viscosity_form_is_refused():
    with pytest.raises(ValueError, match=r"^viscosity: must be one of stress, pair, got 'one-step'"):
        SPHParams(WeightFunction("lucy", 2.5, 2), viscosity="one-step")


@pytest.mark.parametrize("viscosity", ["stress", "pair"])
def test_background_pressure_keeps_momentum_and_the_shifted_energy(viscosity):
    """P_b leaves sum m a = 0 and conserves E + P_b sum m/rho: sum m (v.a + de/dt) + P_b sum m div v/rho = 0;
    the accelerations are those of P - P_b, the heating that of the full P."""
    W = WeightFunction("cusp", 1.6, 2)
    st = _random_state(2, 4.0, 40)
    base = dict(eos=IdealGas2D(), transport=Transport(eta=0.6, eta_bulk=0.2, kappa=0.3), viscosity=viscosity)
    f0 = SPHSystem(st, SPHParams(W, **base)).fields(st.pack())
    f = SPHSystem(st, SPHParams(W, background_pressure=0.8, **base)).fields(st.pack())
    p = st.m[:, None] * f.accel
    assert np.abs(p.sum(0)).max() < 1e-13 * np.abs(p).sum()
    div = np.trace(f.grad_v, axis1=1, axis2=2)
    power = st.m * (np.einsum("ia,ia->i", st.v, f.accel) + f.de_dt + 0.8 * div / f.rho)
    assert abs(power.sum()) < 1e-13 * np.abs(power).sum()
    np.testing.assert_allclose(f.de_dt, f0.de_dt, rtol=1e-12, atol=1e-14)  # same heating
    np.testing.assert_allclose(f.stress, f0.stress, rtol=1e-12, atol=1e-14)
    assert np.abs(f.accel - f0.accel).max() > 1e-3  # the zeroth-order lattice term is gone
