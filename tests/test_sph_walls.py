"""Walls at their geometric surface (extrapolated wall values, Morris, Fox and Zhu 1997) and the
local background pressure that removes the lattice's shear stiffness."""

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from sph import (IdealGas2D, IsentropicGas, SPHParams, SPHState, SPHSystem, Transport, channel,
                 lattice_mass, square_lattice)

NY, U, TB, TT = 12, 0.3, 1.2, 0.8


def _linear_channel(W):
    """A channel whose fluid carries u and T linear in y, with the wall values on the wall surfaces."""
    st = channel(W, nx=6, ny=NY, spacing=1.0, rho=1.0, e=1.0, kT_bottom=TB, kT_top=TT, u_bottom=-U, u_top=U)
    y = st.x[:, 1] - int(np.ceil(2 * W.dr))  # height above the bottom surface
    fl = st.fluid
    st.v[fl, 0] = -U + 2 * U * y[fl] / NY
    st.e[fl] = TB + (TT - TB) * y[fl] / NY  # the 2D ideal gas: kT = e
    return st, y


def _rates(st, W, walls, **transport):
    """The viscous acceleration (a pressure-free gas, K tiny) or the conduction heating (the ideal gas,
    kT = e, at rest: no compression work)."""
    if "eta" in transport:
        eos = IsentropicGas(K=1e-300)
    else:
        eos, st = IdealGas2D(), st.copy()
        st.v[:] = 0.0
    p = SPHParams(W, eos, Transport(**transport), viscosity="pair", walls=walls)
    f = SPHSystem(st, p).fields(st.pack())
    return f.accel[st.fluid], f.de_dt[st.fluid]


@pytest.mark.parametrize("name, dr", [("lucy", 2.5), ("monaghan", 2.5), ("cusp", 3.0)])
def test_extrapolated_walls_continue_linear_fields_through_the_surface(name, dr):
    """u and T linear in y with the wall values on the surfaces: every fluid particle sees a full range
    of the continued fields, so the pair viscosity and the conduction sum vanish to round-off on every
    row; with the paper's fixed wall values the rows next to the walls are pulled and heated."""
    W = WeightFunction(name, dr, 2)
    st, y = _linear_channel(W)
    gamma, slope = 2 * U / NY, (TB - TT) / NY
    a, _ = _rates(st, W, "extrapolated", eta=1.0)
    _, q = _rates(st, W, "extrapolated", kappa=1.0)
    assert np.abs(a).max() < 1e-13 * gamma and np.abs(q).max() < 1e-13 * slope
    a_fixed, _ = _rates(st, W, "fixed", eta=1.0)
    _, q_fixed = _rates(st, W, "fixed", kappa=1.0)
    assert np.abs(a_fixed[:, 0]).max() > 0.1 * gamma and np.abs(q_fixed).max() > 0.1 * slope
    # the rule acts on wall pairs only: beyond dr from both walls the two agree exactly
    inner = (y[st.fluid] > dr) & (y[st.fluid] < NY - dr)
    np.testing.assert_array_equal(a[inner], a_fixed[inner])


def test_a_wall_pair_is_the_pair_with_the_virtual_particle():
    """Independent reference of beta = 1 + d_B/d_a: the extrapolated wall pair pulls and conducts as a
    fixed-value pair whose wall particle carries the continued values v_B = u_w - (d_B/d_a)(v_a - u_w),
    T_B = T_w - (d_B/d_a)(T_a - T_w); a fluid particle closer than d_B/(beta_max - 1) gets beta_max."""
    W = WeightFunction("lucy", 2.5, 2)
    d_b, u_w, T_w, v_a, T_a = 0.7, 0.2, 1.0, np.array([0.5, -0.1]), 1.3
    box = Box([20.0, 20.0], periodic=[False, False])

    def pair(d_a, beta_max, walls, v_b=u_w, T_b=T_w):
        x = np.array([[10.0, 10.0 + d_a], [10.6, 10.0 - d_b]])  # the surface is y = 10, normal +y
        v = np.array([v_a, [v_b, 0.0]]) if np.ndim(v_b) == 0 else np.array([v_a, v_b])
        out = []
        for eos, tr, vel in ((IsentropicGas(K=1e-300), {"eta": 0.8, "eta_bulk": 0.3}, v),
                             (IdealGas2D(), {"kappa": 0.6}, 0.0)):
            st = SPHState(x, vel, np.array([T_a, 1.0]), 1.0, box, boundary=[False, True],
                          kT_wall=[np.nan, T_b], wall_normal=[[0.0, 0.0], [0.0, 1.0]], wall_surface=[0.0, 10.0])
            p = SPHParams(W, eos, Transport(**tr), viscosity="pair", walls=walls, wall_beta_max=beta_max)
            f = SPHSystem(st, p).fields(st.pack())
            out.append(f.accel[0] if "eta" in tr else f.de_dt[0])
        return out

    for d_a, beta_max in ((0.5, 8.0), (0.05, 4.0)):
        ratio = min(d_b / d_a, beta_max - 1.0)
        virtual = pair(d_a, beta_max, "fixed", v_b=np.array([u_w, 0.0]) - ratio * (v_a - [u_w, 0.0]),
                       T_b=T_w - ratio * (T_a - T_w))
        acc, heat = pair(d_a, beta_max, "extrapolated")
        np.testing.assert_allclose(acc, virtual[0], rtol=1e-13)
        assert heat == pytest.approx(virtual[1], rel=1e-13)
        assert abs(heat) > 0 and np.abs(acc).min() > 0


@pytest.mark.parametrize("kw, key", [
    (dict(wall_normal=[[0.0, 0.0], [0.0, 0.5]]), "wall_normal: must be a unit vector"),
    (dict(wall_normal=[[0.0, 1.0], [0.0, 0.0]]), "wall_normal: only boundary particles"),
    (dict(wall_normal=[[0.0, 0.0], [1.0, 0.0]]), "wall_normal: must have no component along a periodic"),
    (dict(wall_normal=[[0.0, 0.0], [0.0, 1.0]], wall_surface=[0.0, 1.0]), "wall_surface: wall particle 1"),
])
def test_bad_wall_planes(kw, key):
    with pytest.raises(ValueError, match=f"^{key}"):
        SPHState([[1.0, 3.0], [1.0, 2.0]], 0.0, 1.0, 1.0, Box([4.0, 6.0], periodic=[True, False]),
                 boundary=[False, True], kT_wall=[np.nan, 1.0], **kw)


def test_bad_wall_params():
    W = WeightFunction("lucy", 2.5, 2)
    with pytest.raises(ValueError, match="^walls: must be one of fixed, extrapolated"):
        SPHParams(W, walls="mirror")
    with pytest.raises(ValueError, match="^walls: 'extrapolated' needs viscosity='pair'"):
        SPHParams(W, transport=Transport(eta=1.0), walls="extrapolated")
    with pytest.raises(ValueError, match="^wall_beta_max: must be a finite number > 1"):
        SPHParams(W, wall_beta_max=1.0)
    with pytest.raises(ValueError, match="^local_background: must be a number in"):
        SPHParams(W, local_background=1.5)
    with pytest.raises(ValueError, match="^local_background: give it or background_pressure"):
        SPHParams(W, local_background=1.0, background_pressure=0.5)


# -- the local background pressure ------------------------------------------------------------------

def _shear_modulus(W, local):
    """G/P of a long shear wave u_x = A sin(k y) on a periodic lattice of the 2D ideal gas at rest:
    rho a_x = -G k^2 u_x (the lattice's spurious solid, 0.085 P for Lucy at 2.5 spacings)."""
    ny, A = 48, 1e-6
    x = square_lattice(12, ny, 1.0)
    m = lattice_mass(W, 1.0, 1.0)
    p = SPHParams(W, IdealGas2D(), local_background=local)

    def accel(pos):
        st = SPHState(pos, 0.0, 1.0, m, Box([12.0, float(ny)]))
        return SPHSystem(st, p).fields(st.pack()).accel[:, 0]

    k = 2 * np.pi / ny
    s = np.sin(k * x[:, 1])
    moved = x.copy()
    moved[:, 0] += A * s
    a = accel(moved) - accel(x)
    return -np.dot(a, s) / (k * k * A * np.dot(s, s))  # rho = P = 1


def test_local_background_removes_the_lattice_shear_stiffness():
    W = WeightFunction("lucy", 2.5, 2)
    assert _shear_modulus(W, 0.0) == pytest.approx(0.085, abs=0.005)
    assert abs(_shear_modulus(W, 1.0)) < 1e-6
    assert _shear_modulus(W, 0.5) == pytest.approx(0.5 * _shear_modulus(W, 0.0), rel=1e-6)


def test_local_background_books_its_momentum_and_energy():
    """A disordered periodic gas: the rest of the equations conserve momentum and sum m (v^2/2 + e) to
    round-off, so their rates of change are exactly those of the booked background force, which vanishes
    on a uniform lattice at uniform pressure."""
    W = WeightFunction("lucy", 2.0, 2)
    rng = np.random.default_rng(5)
    x = square_lattice(6, 6, 1.0) + rng.uniform(-0.2, 0.2, (36, 2))
    st = SPHState(x, rng.normal(0, 0.3, (36, 2)), rng.uniform(0.8, 1.2, 36), 1.0, Box([6.0, 6.0]))
    p = SPHParams(W, IdealGas2D(), Transport(eta=0.5, kappa=0.4), viscosity="pair", local_background=1.0)
    f = SPHSystem(st, p).fields(st.pack())
    m = st.m[:, None]
    f0 = SPHSystem(st, SPHParams(W, IdealGas2D(), Transport(eta=0.5, kappa=0.4), viscosity="pair")
                   ).fields(st.pack())
    np.testing.assert_allclose(f.accel - f.accel_background, f0.accel, rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(f.de_dt, f0.de_dt)
    momentum = (m * f.accel).sum(0)
    np.testing.assert_allclose(momentum, (m * f.accel_background).sum(0), rtol=1e-10, atol=1e-14)
    assert np.abs(momentum).max() > 1e-3  # not antisymmetric: a real change, booked
    power = np.sum(st.m * (np.einsum("ia,ia->i", st.v, f.accel) + f.de_dt))
    booked = np.sum(st.m * np.einsum("ia,ia->i", st.v, f.accel_background))
    assert power == pytest.approx(booked, rel=1e-10)
    lattice = SPHState(square_lattice(6, 6, 1.0), 0.0, 1.0, 1.0, Box([6.0, 6.0]))
    assert np.abs(SPHSystem(lattice, p).fields(lattice.pack()).accel_background).max() < 1e-13
