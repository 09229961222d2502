"""A background pressure that varies in space (sph.background): the books close, a constant is the
scalar P_b, a hydrostatic column starts balanced on the analytic profile, bad input is refused."""

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from sph import BackgroundProfile, IdealGas2D, SPHParams, SPHState, SPHSystem, Transport

from test_sph_flows import HEAT, _write

G = (0.0, -0.3)
PROFILE = BackgroundProfile(1, (-1.0, 1.0, 2.5, 5.0), (1.3, 1.0, 0.8, 0.7), (-0.2, -0.15, -0.1, -0.05))


def _gas(seed=4, n=40, edge=4.0):
    """A random gas, periodic along x, free along y (no walls: nothing outside books energy)."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(0, edge, (n, 2))
    return SPHState(x, rng.normal(0, 0.3, (n, 2)), rng.uniform(0.8, 1.2, n), rng.uniform(0.8, 1.2, n),
                    Box([edge, edge], periodic=[True, False]))


def _background_energy(st, params, x):
    """sum_i B(x_i) m_i / rho_i at positions ``x`` (summation densities there)."""
    moved = st.copy()
    moved.x[:] = x
    rho = SPHSystem(moved, params).fields(moved.pack()).rho
    return float(np.sum(params.background_pressure.evaluate(x)[0] * st.m / rho))


@pytest.mark.parametrize("viscosity", ["stress", "pair"])
def test_profile_books_close_energy_and_momentum(viscosity):
    """d/dt [sum m (v^2/2 + e - g.x) + sum B_i m_i/rho_i] = 0 (the last by central differences along v),
    and sum m a = M g - sum (m/rho) grad B: the background's force is external, like gravity."""
    W = WeightFunction("cusp", 1.6, 2)
    st = _gas()
    params = SPHParams(W, IdealGas2D(), Transport(eta=0.6, eta_bulk=0.2, kappa=0.3), gravity=G,
                       viscosity=viscosity, background_pressure=PROFILE)
    f = SPHSystem(st, params).fields(st.pack())
    g = np.array(G)
    power = st.m * (np.einsum("ia,ia->i", st.v, f.accel) + f.de_dt - st.v @ g)
    h = 1e-5
    d_background = (_background_energy(st, params, st.x + h * st.v)
                    - _background_energy(st, params, st.x - h * st.v)) / (2 * h)
    assert abs(d_background) > 0.05 * np.abs(power).sum()  # the ledger term is not small
    assert abs(power.sum() + d_background) < 1e-7 * abs(d_background)  # O(h^2): 3e-8 at h = 1e-5
    grad = PROFILE.evaluate(st.x)[1]
    force = (st.m[:, None] * (f.accel - g) + (st.m / f.rho)[:, None] * grad).sum(0)
    assert np.abs(force).max() < 1e-13 * np.abs(st.m[:, None] * f.accel).sum()
    np.testing.assert_allclose(f.stress[:, 0, 0] + f.stress[:, 1, 1],  # the full stress, not P - B
                               SPHSystem(st, SPHParams(W, IdealGas2D(), params.transport, gravity=G,
                                                       viscosity=viscosity)).fields(st.pack()).stress.trace(
                                   axis1=1, axis2=2), rtol=1e-12, atol=1e-14)


def test_constant_profile_is_the_constant_background():
    W = WeightFunction("lucy", 1.6, 2)
    st = _gas(seed=7)
    base = dict(eos=IdealGas2D(), transport=Transport(eta=0.5, kappa=0.2), gravity=G, viscosity="pair")
    flat = BackgroundProfile(1, (-1.0, 5.0), (0.8, 0.8), (0.0, 0.0))
    a = SPHSystem(st, SPHParams(W, background_pressure=flat, **base)).fields(st.pack())
    b = SPHSystem(st, SPHParams(W, background_pressure=0.8, **base)).fields(st.pack())
    for key in ("accel", "de_dt", "stress"):
        np.testing.assert_allclose(getattr(a, key), getattr(b, key), rtol=1e-12, atol=1e-14)


def test_hydrostatic_column_starts_balanced_on_the_analytic_profile(tmp_path):
    """An isothermal column (kT = 1, g = 0.02, H = 12) with background_pressure = "hydrostatic": B(y) is
    P_0 exp(-g y/kT) (analytic), the rows are balanced for this form to round-off, and the fluid's
    P - B is small (the paper form's rows would not be balanced for it)."""
    from hybrid.flows import cases, config

    text = HEAT.replace("kT = 1.1", "kT = 1.0").replace("kT = 0.9", "kT = 1.0").replace("y = 32.0", "y = 12.0")
    text = text.replace("width = 3.0", "width = 4.0").replace(
        "kappa = 0.5", 'kappa = 0.5\ng = 0.02\nbackground_pressure = "hydrostatic"')
    flow = cases.build(config.load(_write(tmp_path, text)))
    profile = flow.params.background_pressure
    y = np.linspace(0.0, 12.0, 97)
    B, grad = profile.evaluate(np.column_stack([np.zeros_like(y), y + flow.y0]))
    np.testing.assert_allclose(B, B[48] * np.exp(-0.02 * (y - 6.0)), rtol=1e-8)
    np.testing.assert_allclose(grad[:, 1], -0.02 * B, rtol=1e-6)
    f = SPHSystem(flow.state, flow.params).fields(flow.state.pack())
    fl = flow.state.fluid
    assert np.abs(f.accel[fl]).max() < 1e-13
    assert np.abs(f.P - profile.evaluate(flow.state.x)[0])[fl].max() < 1e-2 * (B[0] - B[-1])
    from dataclasses import replace

    paper = SPHSystem(flow.state, replace(flow.params, background_pressure=0.0)).fields(flow.state.pack())
    assert np.abs(paper.accel[fl]).max() > 0.1 * 0.02


@pytest.mark.parametrize("kw, message", [
    ({"height": (0.0, 0.0), "pressure": (1.0, 1.0), "slope": (0.0, 0.0)}, "strictly increasing"),
    ({"height": (0.0,), "pressure": (1.0,), "slope": (0.0,)}, "at least 2 nodes"),
    ({"height": (0.0, 1.0), "pressure": (1.0, np.nan), "slope": (0.0, 0.0)}, "at least 2 nodes of finite"),
])
def test_bad_profiles_are_refused_in_one_line(kw, message):
    with pytest.raises(ValueError, match=f"^background_pressure: .*{message}") as err:
        BackgroundProfile(1, **kw)
    assert "\n" not in str(err.value)


def test_profile_along_a_periodic_axis_or_with_shifting_is_refused():
    W = WeightFunction("lucy", 1.6, 2)
    with pytest.raises(ValueError, match="^background_pressure: the profile's axis 0 must not be periodic"):
        SPHSystem(_gas(), SPHParams(W, background_pressure=BackgroundProfile(0, (0.0, 4.0), (1.0, 1.0), (0.0, 0.0))))
    with pytest.raises(ValueError, match="^background_pressure: a profile has no form with shifting"):
        SPHParams(W, background_pressure=PROFILE, shifting="transport-velocity", shifting_pressure=1.0,
                  shifting_time=0.1)
