"""The SPH-zone column of the coupled Couette diagnosis (coupling.zone_column)."""

import numpy as np
import pytest

from coupling.channel import ChannelParams
from coupling.zone_column import ZoneColumn, linear_shear_eta, linear_shear_flux, shear_flux, zone
from sph import SPHParams
from sph.boundaries import lattice_mass


@pytest.mark.parametrize("geometry, deficit, shear, bulk", [({}, -0.032, -0.015, -0.123),
                                                          ({"dr": 3.0}, -0.0148, -0.005, -0.063),
                                                          ({"dr": 4.0, "md_height": 15.0}, -0.0019, 0.0012, -0.017)])
def test_linear_shear_on_the_lattice_is_the_pair_forms_lattice_sum(geometry, deficit, shear, bulk):
    r"""The zone's pair-viscosity flux of v_x = rate y across its mid-plane equals the lattice sum of
    sph.viscosity's pair form, summed here by hand over lattice vectors d (d_y/s^2 straddling pairs
    per length): eta = -sum m^2 f(r) (a d_y + b d_x^2 d_y / r^2), a = 2 eta - zeta, b = 4 zeta.
    At the channel's dr = 2.5 spacings it is 3.2 % below the law, at 3 spacings 1.5 %, at 4 spacings 0.19 %
    (README).  Split by its continuum integrals (a/2 of the a term, b/8 of the b term): the a term is the
    second moment sum m f d_y^2 (-1.5 % at 2.5), the b term the square lattice's fourth moment
    sum m f d_x^2 d_y^2 / r^2, which an isotropic set would give a quarter of the second's (-12 % at 2.5)."""
    c = ChannelParams(**geometry)
    w, s, law = c.weight, c.spacing, c.transport
    n = int(np.ceil(w.dr / s)) + 1
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(1, n + 1))
    dx, dy = (s * i).ravel(), (s * j).ravel()
    r = np.hypot(dx, dy)
    dx, dy, r = dx[r < w.dr], dy[r < w.dr], r[r < w.dr]
    m = lattice_mass(w, s, 1.0)
    eps2 = (SPHParams(w).softening * w.dr) ** 2
    f = w.derivative(r) / r * r * r / (r * r + eps2)
    zeta = law.eta_bulk  # + eta (1 - 2/d), zero in 2D
    ref = -np.sum(dy / s**2 * m * m * f * ((2 * law.eta - zeta) * dy + 4 * zeta * dx * dx * dy / (r * r)))
    second = -np.sum(dy / s**2 * m * m * f * dy) / 0.5  # the a term's moment over its integral
    fourth = -np.sum(dy / s**2 * m * m * f * dx * dx * dy / (r * r)) / 0.125
    assert second - 1 == pytest.approx(shear, abs=0.001) and fourth - 1 == pytest.approx(bulk, abs=0.001)
    eta, _ = linear_shear_eta(0.0, channel=c)
    assert eta == pytest.approx(ref, rel=1e-10)
    assert eta / law.eta - 1 == pytest.approx(deficit, abs=0.0005)  # README: the lattice sum


def test_snapshot_linear_shear_flux_is_linear_shear_eta_on_the_same_set():
    """linear_shear_flux on a zone's arrangement as it is, its velocities whatever they are (and left so), gives
    what linear_shear_eta gets on the same set from a fresh zone: the lattice (its lattice sum, checked above) and
    a set displaced by 0.1."""
    c = ChannelParams()
    y_mid = c.y_interface + c.sph_rows * c.spacing / 2
    for disorder, seed in ((0.0, 3), (0.1, 8)):
        z = zone(c, 0.0, 0.0)
        z.x = z.x + np.random.default_rng(seed).normal(0.0, disorder, z.x.shape)
        z.v[:] = np.random.default_rng(1).normal(0.0, 0.3, z.v.shape) * z.fluid[:, None]
        v = z.v.copy()
        eta = linear_shear_flux(z, y_mid)
        np.testing.assert_array_equal(z.v, v)
        assert eta == pytest.approx(linear_shear_eta(disorder, 1, seed, c)[0], rel=1e-10)


@pytest.mark.parametrize("kw", [{"noise_u": -0.1}, {"tau": 0.01}, {"blocks": 1}, {"u_top": 0.0}])
def test_zone_column_refuses_bad_input(kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        ZoneColumn(**kw)


def test_transport_share_of_the_plane_flux_is_what_the_shift_adds():
    """shear_flux's third value, the transport velocity's flux A across the plane, is the difference of the
    pair flux with and without the shift on the same disordered, sheared state (the shift changes no stress
    pair); zero without it, and the shifted zone carries the channel's p_s and tau (= h by default)."""
    on = ChannelParams(shifting="transport-velocity", shifting_pressure=20.0)
    assert on.tau_shift == on.h and ChannelParams().tau_shift == 0.0
    zs = [zone(c, 0.5, 0.0) for c in (ChannelParams(), on)]
    assert zs[1].params.shifting_pressure == 20.0 and zs[1].params.shifting_time == on.h
    rng = np.random.default_rng(5)
    z0 = zs[0]
    dx = rng.normal(0.0, 0.1, z0.x.shape) * z0.fluid[:, None]
    v = rng.normal(0.0, 0.2, z0.v.shape) * z0.fluid[:, None]
    for z in zs:
        z.x = z.x + dx
        z.v[:] += v
    y_mid = on.y_interface + on.sph_rows * on.spacing / 2
    off, shifted = shear_flux(zs[0], y_mid), shear_flux(zs[1], y_mid)
    assert off[2] == 0.0 and shifted[1] == pytest.approx(off[1], rel=1e-12)
    assert abs(shifted[2]) > 1e-6
    assert shifted[0] - off[0] == pytest.approx(shifted[2], rel=1e-9, abs=1e-14)


@pytest.mark.parametrize("kw, name", [({"shifting": "lind"}, "shifting"),
                                      ({"shifting": "transport-velocity"}, "shifting_pressure"),
                                      ({"shifting": "transport-velocity", "shifting_pressure": 1.0,
                                        "shifting_time": -1.0}, "shifting_time")])
def test_channel_refuses_bad_shifting(kw, name):
    with pytest.raises(ValueError, match=name):
        ChannelParams(**kw)
