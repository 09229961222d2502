r"""Section 7 of the paper: isentropic SPH gas == molecular dynamics with pair potential 2 K m^2 w(r).

For :math:`P = K\rho^2` and :math:`\sigma = -P I`, :math:`\sigma/\rho^2 = -K I`, so the SPH
equation of motion is :math:`\dot v_i = -2K\sum_j m\nabla_i w_{ij}`, which is Newton's
:math:`m\dot v_i = -\nabla_i\Phi` with :math:`\Phi = \sum_{pairs} 2Km^2 w_{ij}`.  The
internal energy :math:`\sum m e_i = Km\sum_i\rho_i = Km^2 N w(0) + \Phi`.
"""

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.kernels import NAMES, WeightFunction
from hybrid.core.rk4 import rk4_step
from md import MDState, Simulation, VelocityVerlet
from md.potentials import WeightFunctionPotential
from sph import IdealGas2D, IsentropicGas, SPHParams, SPHSimulation, SPHState, SPHSystem, unpack

K, M, DR = 2.0, 1.0, 2.5


def gas(dim, seed=11, speed=0.3, jitter=0.15):
    """Jittered simple-cubic lattice (8^2 in 2D, 6^3 in 3D) with random velocities, zero momentum."""
    rng = np.random.default_rng(seed)
    n = 8 if dim == 2 else 6
    grid = np.stack(np.meshgrid(*[np.arange(n) + 0.5] * dim, indexing="ij"), -1).reshape(-1, dim)
    x = grid + rng.normal(0, jitter, grid.shape)
    v = rng.normal(0, speed, grid.shape)
    return x, v - v.mean(0), Box([float(n)] * dim)


def md_simulation(x, v, box, name):
    pot = WeightFunctionPotential(2 * K * M * M, DR, name, box.dim)
    return Simulation(MDState(x.copy(), v.copy(), np.full(len(x), M), box), pot, VelocityVerlet(0.05))


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("name", NAMES)
def test_accelerations_and_energy_equal_md(name, dim):
    """Same configuration: SPH m dv/dt == MD forces, sum m e == Phi + K m^2 N w(0), to round-off."""
    x, v, box = gas(dim)
    W = WeightFunction(name, DR, dim)
    state = SPHState(x, v, 1.0, M, box)
    f = SPHSystem(state, SPHParams(W, IsentropicGas(K))).fields(state.pack())
    md = md_simulation(x, v, box, name)
    u, force, _ = md.compute(x.copy())
    np.testing.assert_allclose(M * f.accel, force, rtol=0, atol=1e-13 * np.abs(force).max())
    internal = M * K * f.rho.sum()
    assert internal == pytest.approx(u + K * M * M * len(x) * W.w0, rel=1e-13)
    # de/dt = (P/rho^2) drho/dt = K drho/dt: finite difference of the summation density along v
    h = 1e-6
    rho = [SPHSystem(state, SPHParams(W)).fields(SPHState(x + s * h * v, v, 1.0, M, box).pack()).rho
           for s in (1, -1)]
    np.testing.assert_allclose(f.de_dt, K * (rho[0] - rho[1]) / (2 * h), rtol=1e-6, atol=1e-9)


def test_ideal_gas_on_its_isentrope_is_md():
    """The 2D ideal gas P = rho e with e_i = K rho_i has the same accelerations (section 7)."""
    x, v, box = gas(2)
    W = WeightFunction("lucy", DR, 2)
    state = SPHState(x, v, 1.0, M, box)
    rho = SPHSystem(state, SPHParams(W)).fields(state.pack()).rho
    state.e[:] = K * rho
    f = SPHSystem(state, SPHParams(W, IdealGas2D())).fields(state.pack())
    force = md_simulation(x, v, box, "lucy").compute(x.copy())[1]
    np.testing.assert_allclose(M * f.accel, force, rtol=0, atol=1e-13 * np.abs(force).max())


def test_trajectories_equal_md_with_the_same_rk4():
    """300 RK4 steps (t = 15, 30 sound crossings of dr) of SPH and of MD (native forces of
    WeightFunctionPotential, same rk4_step) stay equal to round-off: measured 4e-13 after
    the chaotic amplification of the last-bit differences (about x2 per 2.5 time units)."""
    x, v, box = gas(2)
    dt, steps = 0.05, 300
    sph = SPHSimulation(SPHState(x, v, 1.0, M, box),
                        SPHParams(WeightFunction("lucy", DR, 2), IsentropicGas(K)), dt)
    md = md_simulation(x, v, box, "lucy")
    nd = x.size

    def md_rhs(t, y):
        return np.concatenate([y[nd:], md.compute(y[:nd].reshape(x.shape))[1].ravel() / M])

    y = np.concatenate([x.ravel(), v.ravel()])
    for _ in range(steps):
        y = rk4_step(md_rhs, 0.0, y, dt)
    sph.run(steps)
    dx = unpack(sph.y, len(x), 2)[0] - y[:nd].reshape(x.shape)
    dx -= box.lengths * np.round(dx / box.lengths)
    assert np.abs(dx).max() < 1e-10
    np.testing.assert_allclose(unpack(sph.y, len(x), 2)[1], y[nd:].reshape(x.shape), rtol=0, atol=1e-10)
    assert np.abs(y[nd:].reshape(x.shape) - v).max() > 0.1  # the particles did interact
