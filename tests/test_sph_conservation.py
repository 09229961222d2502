"""Isolated periodic box: mass exact, momentum to round-off, energy error falling as dt^4 (RK4)."""

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from sph import IdealGas2D, SPHParams, SPHSimulation, SPHState, Transport, lattice_mass, square_lattice

T_RUN = 4.0  # time units, about 10 sound crossings of dr


def _box(seed=5):
    """10 x 10 jittered lattice, random velocities and energies, viscous and conducting ideal gas."""
    rng = np.random.default_rng(seed)
    W = WeightFunction("lucy", 3.0, 2)
    n = 10
    x = square_lattice(n, n, 1.0) + rng.normal(0, 0.1, (n * n, 2))
    v = rng.normal(0, 0.3, x.shape)
    v -= v.mean(0)
    state = SPHState(x, v, rng.uniform(0.8, 1.2, n * n), lattice_mass(W, 1.0, 1.0), Box([n, n]))
    return state, SPHParams(W, IdealGas2D(), Transport(eta=0.3, eta_bulk=0.2, kappa=0.4))


def _run(dt):
    state, params = _box()
    sim = SPHSimulation(state, params, dt)
    start = sim.system.totals(sim.y)
    hist = sim.run(int(round(T_RUN / dt)), sample_every=1)
    return start, hist, sim


@pytest.fixture(scope="module")
def runs():
    return {dt: _run(dt) for dt in (0.2, 0.1, 0.05)}


def test_momentum(runs):
    """Momentum conserved to round-off (pairwise antisymmetric forces); mass is not
    tested: fixed particle masses conserve it by construction."""
    start, hist, sim = runs[0.05]
    scale = np.sum(sim.system.m[:, None] * np.abs(sim.state.v))
    assert np.abs(hist.momentum - start["momentum"]).max() < 1e-14 * scale
    assert hist.kinetic[-1] < 0.8 * start["kinetic"]  # viscosity did turn kinetic into internal energy


def test_energy_error_falls_as_dt4(runs):
    """max_t |E(t) - E(0)| over the run, at dt = 0.2, 0.1, 0.05 (stable limit 0.51): order 4."""
    err = {dt: np.abs(h.energy - s["energy"]).max() for dt, (s, h, _) in runs.items()}
    orders = [np.log2(err[0.2] / err[0.1]), np.log2(err[0.1] / err[0.05])]
    assert all(3.7 < p < 4.3 for p in orders), (err, orders)
    assert err[0.05] < 1e-8 * runs[0.05][0]["energy"]  # stated bound: 80 steps at dt = 0.05
