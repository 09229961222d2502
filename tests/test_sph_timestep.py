"""Stable-step estimate: stable at the estimate, blow-up (with a clear error) at three times it."""

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from sph import (IdealGas2D, SPHParams, SPHSimulation, SPHState, SPHUnstable, Transport,
                 lattice_mass, square_lattice)


def _lattice(transport, e=1.0, name="lucy", ratio=3.0):
    rng = np.random.default_rng(2)
    W = WeightFunction(name, ratio, 2)
    n = 10
    x = square_lattice(n, n, 1.0) + rng.normal(0, 0.02, (n * n, 2))
    v = rng.normal(0, 0.01, x.shape)
    state = SPHState(x, v - v.mean(0), e, lattice_mass(W, 1.0, 1.0), Box([n, n]))
    return state, SPHParams(W, IdealGas2D(), transport)


# sound, viscous and conductive estimates all equal (0.83) for dr = 3, c = sqrt(2)
MIXED = Transport(eta=2.6, eta_bulk=2.6, kappa=0.63)


def test_stable_at_the_estimate():
    state, params = _lattice(MIXED)
    sim = SPHSimulation(state, params, 1.0, check_dt=False)
    lim = sim.limit
    assert lim.dt == pytest.approx(0.4 * 3.0 / (np.sqrt(2.0) + 0.04), rel=0.05)
    assert max(lim.sound, lim.viscous, lim.conductive) < 1.1 * lim.dt
    state, params = _lattice(MIXED)
    sim = SPHSimulation(state, params, lim.dt)
    sim.run(300, sample_every=50)
    assert np.abs(sim.state.v).max() < 0.05


def test_blow_up_above_the_estimate_stops_with_the_step():
    state, params = _lattice(MIXED)
    dt = 3.0 * SPHSimulation(state, params, 1.0, check_dt=False).limit.dt
    state, params = _lattice(MIXED)
    sim = SPHSimulation(state, params, dt, check_dt=False)
    with pytest.raises(SPHUnstable, match=r"^step \d+: .*state kept at step \d+"):
        sim.run(300)
    assert np.all(np.isfinite(sim.state.x)) and np.all(np.isfinite(sim.state.e))


def test_dt_above_the_estimate_is_refused():
    state, params = _lattice(MIXED)
    with pytest.raises(ValueError, match=r"^dt: must be <= 0\.8\d* \(stable limit set by "):
        SPHSimulation(state, params, 1.0)
