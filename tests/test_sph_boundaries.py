"""Boundary particles: channel geometry, wall densities and energies (step 3), programmed motion, gravity."""

import numpy as np
import pytest

from hybrid.core.kernels import WeightFunction
from sph import (PAPER, IdealGas2D, SPHParams, SPHSimulation, SPHSystem, Transport, channel,
                 unpack)


def test_channel_geometry_and_full_range_walls():
    W = WeightFunction("lucy", 2.5, 2)
    # the paper's EOS has kT(1, 1.443) = 1 = e(1, 1): walls at the fluid's own state
    st = channel(W, nx=6, ny=8, spacing=1.0, rho=1.0, e=1.443, kT_bottom=1.0, kT_top=1.0)
    assert st.box.periodic.tolist() == [True, False]
    assert st.fluid.sum() == 48 and st.boundary.sum() == 2 * 6 * 5  # ceil(2 dr) = 5 rows per wall
    y = st.x[:, 1]
    assert y[st.fluid].min() > 5.0 and y[st.fluid].max() < 13.0
    f = SPHSystem(st, SPHParams(W, PAPER)).fields(st.pack())
    # walls continue the lattice over two ranges: every fluid particle and every wall particle
    # within reach of the fluid sees the bulk density, so the uniform fluid is in equilibrium
    near = st.fluid | (np.abs(y - 9.0) < 4.0 + 2.5)
    np.testing.assert_allclose(f.rho[near], 1.0, rtol=1e-12)
    assert np.abs(f.accel[st.fluid]).max() < 1e-14
    outer = st.boundary & ((y < 1.0) | (y > 17.0))
    assert np.all(f.rho[outer] < 0.8)  # the outermost wall rows see a half-empty range


def test_boundary_energies_from_observed_density_and_wall_temperature():
    """Step 3: e_b = e(rho_b, kT_wall) of the EOS at the observed density; kT_b = kT_wall exactly."""
    W = WeightFunction("monaghan", 2.0, 2)
    st = channel(W, nx=5, ny=6, spacing=1.0, rho=1.02, e=1.443, kT_bottom=1.05, kT_top=0.95)
    f = SPHSystem(st, SPHParams(W, PAPER)).fields(st.pack())
    b = st.boundary & f.active  # the wall rows within reach of the fluid
    y = st.x[:, 1]
    np.testing.assert_array_equal(b, st.boundary & (np.abs(y - 7.0) < 3.0 + 2.0 + 0.5))
    np.testing.assert_allclose(f.e[b], PAPER.energy(f.rho[b], st.kT_wall[b]), rtol=1e-15)
    np.testing.assert_array_equal(f.kT[st.boundary], st.kT_wall[st.boundary])
    np.testing.assert_allclose(f.P[b], PAPER.pressure(f.rho[b], f.e[b]), rtol=1e-15)
    np.testing.assert_allclose(f.e[~b], 1.443)  # fluid energies are the integrated ones


def test_programmed_walls_move_rigidly_and_drag_the_fluid():
    """Couette start-up: walls at -u and +u move exactly with u; the fluid next to the top
    wall is dragged along +x, next to the bottom wall along -x."""
    W = WeightFunction("lucy", 2.5, 2)
    u = 0.2
    st = channel(W, nx=6, ny=8, spacing=1.0, rho=1.0, e=1.0, kT_bottom=1.0, kT_top=1.0,
                 u_bottom=-u, u_top=u)
    x0 = st.x.copy()
    sim = SPHSimulation(st, SPHParams(W, IdealGas2D(), Transport(eta=0.5, kappa=0.5)), dt=0.05)
    dy = sim.system.rhs(0.0, sim.y)
    n = st.n
    _, dv, de = unpack(dy, n, 2)
    assert np.all(dv[st.boundary] == 0) and np.all(de[st.boundary] == 0)
    sim.run(40)
    b = st.boundary
    shift = st.x[b] - x0[b]
    shift[:, 0] -= st.box.lengths[0] * np.round(shift[:, 0] / st.box.lengths[0])
    np.testing.assert_allclose(shift, np.outer(np.sign(st.v[b, 0]) * u * 2.0, [1, 0]), atol=1e-13)
    y, vx = st.x[:, 1], st.v[:, 0]
    top = st.fluid & (y > 12.0)
    bottom = st.fluid & (y < 6.0)
    assert vx[top].mean() > 0.02 and vx[bottom].mean() < -0.02


def test_hot_wall_heats_the_fluid_next_to_it():
    W = WeightFunction("lucy", 2.5, 2)
    st = channel(W, nx=6, ny=8, spacing=1.0, rho=1.0, e=1.0, kT_bottom=1.5, kT_top=0.5)
    f = SPHSystem(st, SPHParams(W, IdealGas2D(), Transport(kappa=1.0))).fields(st.pack())
    y = st.x[:, 1]
    assert np.all(f.de_dt[st.fluid & (y < 6.0)] > 0) and np.all(f.de_dt[st.fluid & (y > 12.0)] < 0)
    # heat flows only from the walls: the interior (beyond dr of both walls) is still untouched
    inner = st.fluid & (y > 7.6) & (y < 10.4)
    np.testing.assert_allclose(f.de_dt[inner], 0.0, atol=1e-14)


def test_gravity_acts_on_fluid_particles_only():
    W = WeightFunction("cusp", 2.5, 2)
    st = channel(W, nx=6, ny=6, spacing=1.0, rho=1.0, e=1.0, kT_bottom=1.0, kT_top=1.0)
    a0 = SPHSystem(st, SPHParams(W)).fields(st.pack()).accel
    a1 = SPHSystem(st, SPHParams(W, gravity=(0.0, -0.3))).fields(st.pack()).accel
    np.testing.assert_allclose((a1 - a0)[st.fluid], np.tile([0.0, -0.3], (st.fluid.sum(), 1)), atol=1e-15)
    assert np.all(a1[st.boundary] == 0)


@pytest.mark.parametrize("kw, key", [(dict(wall_rows=1), "wall_rows"), (dict(nx=0), "nx"),
                                     (dict(kT_top=-1.0), "kT_top"), (dict(spacing=0.0), "spacing")])
def test_bad_channel(kw, key):
    W = WeightFunction("lucy", 2.5, 2)
    args = dict(nx=6, ny=6, spacing=1.0, rho=1.0, e=1.0, kT_bottom=1.0, kT_top=1.0) | kw
    with pytest.raises(ValueError, match=f"^{key}: must"):
        channel(W, **args)


def test_bad_params():
    W = WeightFunction("lucy", 2.5, 2)
    with pytest.raises(ValueError, match="^gravity: must"):
        SPHParams(W, gravity=(0.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="^eos: must provide"):
        SPHParams(W, eos=object())
