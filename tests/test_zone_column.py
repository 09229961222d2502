"""The SPH-zone column of the coupled Couette diagnosis (coupling.zone_column)."""

import numpy as np
import pytest

from coupling.channel import ChannelParams
from coupling.zone_column import ZoneColumn, linear_shear_eta
from sph import SPHParams
from sph.boundaries import lattice_mass


def test_linear_shear_on_the_lattice_is_the_pair_forms_lattice_sum():
    r"""The zone's pair-viscosity flux of v_x = rate y across its mid-plane equals the lattice sum of
    sph.viscosity's pair form, summed here by hand over lattice vectors d (d_y/s^2 straddling pairs
    per length): eta = -sum m^2 f(r) (a d_y + b d_x^2 d_y / r^2), a = 2 eta - zeta, b = 4 zeta."""
    c = ChannelParams()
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
    eta, _ = linear_shear_eta(0.0, channel=c)
    assert eta == pytest.approx(ref, rel=1e-10)
    assert eta / law.eta - 1 == pytest.approx(-0.032, abs=0.0005)  # README: the lattice sum, -3.2 %


@pytest.mark.parametrize("kw", [{"noise_u": -0.1}, {"tau": 0.01}, {"blocks": 1}, {"u_top": 0.0}])
def test_zone_column_refuses_bad_input(kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        ZoneColumn(**kw)
