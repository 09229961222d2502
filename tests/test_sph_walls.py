"""Walls at their geometric surface: extrapolated wall values (Morris, Fox and Zhu 1997)."""

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from sph import IdealGas2D, IsentropicGas, SPHParams, SPHState, SPHSystem, Transport, channel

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
