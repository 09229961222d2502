"""The clamped plate of the SPH elastic solid: continuum references, the extrapolated clamp, the frequency.

Material: the Holian-LJ triangular crystal at kT = 0 (reduced units), rho = 0.9164864,
C11 = 74.2354, C12 = C66 = 24.7451 (:data:`hybrid.flows.elastic.HOLIAN_LJ`); cubic spline of
range 2.5 spacings, square lattice of spacing 1.
"""

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.flows.elastic import HOLIAN_LJ, cantilever, material
from hybrid.flows.plate import euler_bernoulli, plane_elastic, timoshenko
from sph import Clamp, SPHParams, SPHState, SPHSystem, WeightFunction, lattice_mass, square_lattice

RHO, C11, C12, C66 = (HOLIAN_LJ[k] for k in ("rho", "C11", "C12", "C66"))
W = WeightFunction("monaghan", 2.5, 2)


def test_plane_elastic_and_timoshenko_plates_agree_and_approach_thin_plate_theory():
    """Two independent continuum references of the clamped plate: the plane-elasticity eigenproblem
    by finite elements (no beam assumption) and Timoshenko's beam.  At L/H = 10 they agree within
    0.25 % (FE 0.9942 at 2 elements across, converged 0.9935; Timoshenko 0.9921), both below
    thin-plate theory; the thin-plate limit is reached (L/H = 40: within 0.1 %), Timoshenko's
    correction falling as (H/L)^2."""
    ref = {}
    for ratio in (10.0, 40.0):
        eb = euler_bernoulli(ratio, 1.0, C11, C12, RHO)
        ref[ratio] = (plane_elastic(ratio, 1.0, C11, C12, C66, RHO, across=2)[0] / eb,
                      timoshenko(ratio, 1.0, C11, C12, C66, RHO) / eb)
    fe, timo = ref[10.0]
    assert abs(fe / timo - 1) < 0.0025 and fe < 1 and timo < 1
    assert 0.98 < timo < 0.995
    assert all(abs(r - 1) < 1e-3 for r in ref[40.0])
    assert abs(1 - ref[10.0][1]) / abs(1 - ref[40.0][1]) == pytest.approx(16, rel=0.05)


def clamped_block(clamp):
    """A block 12 x 8 spacings in front of the face x = 10, three held columns behind it."""
    x = square_lattice(15, 8, 1.0) + [7.0, 5.0]
    held = x[:, 0] < 10.0
    eos, law = material(HOLIAN_LJ)
    st = SPHState(x, 0.0, 0.0, lattice_mass(W, 1.0, RHO), Box([40.0, 20.0], periodic=[False, False]),
                  boundary=held, kT_wall=np.where(held, 1.0, np.nan), h=law.initial_history(len(x), 2, RHO))
    face = Clamp((10.0, 0.0), (1.0, 0.0)) if clamp else None
    return st, SPHSystem(st, SPHParams(W, eos, law=law, clamp=face)), held


def test_extrapolated_clamp_continues_a_field_linear_in_the_distance_from_the_face():
    """v = c (x - x_face) in the solid, the clamp at rest: with the clamp the velocity gradient of the
    solid particles next to the face (interior rows) is the one deep inside the block to 1e-12, the
    lattice's n c^T; with the held block it is not (the face sits inside the block: 25 % high for the
    first column).  The clamp's particles carry no stress rate."""
    c = np.array([0.3, -0.7])
    for clamp in (True, False):
        st, sys, held = clamped_block(clamp)
        v = np.where(held[:, None], 0.0, (st.x[:, 0] - 10.0)[:, None] * c)
        y = st.pack()
        y[st.n * 2:st.n * 4] = v.ravel()
        g = sys.fields(y).grad_v
        rows = (st.x[:, 1] > 7.5) & (st.x[:, 1] < 10.5)
        first = rows & (np.abs(st.x[:, 0] - 10.5) < 0.1)
        deep = rows & (np.abs(st.x[:, 0] - 15.5) < 0.1)
        exact = np.outer([1.0, 0.0], c)
        if clamp:
            np.testing.assert_allclose(g[first], g[deep], rtol=0, atol=1e-12)
            np.testing.assert_allclose(g[deep], exact[None].repeat(deep.sum(), 0), rtol=0.002, atol=1e-12)
            assert np.all(sys.rhs(0.0, y).reshape(-1)[st.n * 5:].reshape(st.n, -1)[held] == 0.0)
        else:
            assert np.abs(g[first, 0] / c - 1).min() > 0.2


def test_clamped_plate_rings_within_three_percent_of_thin_plate_theory_at_l_over_h_10():
    """Plate 60 x 6 spacings (L/H = 10), extrapolated clamp, one period at tip speed 1e-4 c_l:
    1.9 % below 1.875^2 sqrt(E_2 H^2/(12 rho L^4)) (criterion 3 %), 1.1 % below Timoshenko, no
    amplitude lost; the held block at rest instead is a soft root: 40 x 4 rings 6.8 % low (README
    table)."""
    r = cantilever(60, 6, periods=1.0)
    assert r["frequency_expected"] == pytest.approx(1.875104068711961 ** 2 * np.sqrt(
        (C11 ** 2 - C12 ** 2) / C11 * 36 / (12 * RHO * 60 ** 4)), rel=1e-12)
    assert -0.03 < r["frequency"] / r["frequency_expected"] - 1 < -0.01
    assert abs(r["frequency"] / r["frequency_timoshenko"] - 1) < 0.02
    assert abs(r["decay_per_period"]) < 1e-3
    held = cantilever(40, 4, periods=1.0, clamp="held")
    assert held["frequency"] / held["frequency_expected"] - 1 < -0.05


def test_bad_clamps_are_refused_with_the_parameter_named():
    st, _, held = clamped_block(False)
    eos, law = material(HOLIAN_LJ)
    for kwargs, name in (({"point": (0.0, 0.0), "normal": (2.0, 0.0)}, "normal: must be a unit vector"),
                         ({"point": (0.0, 0.0), "normal": (1.0, 0.0), "beta_max": 0.5}, "beta_max"),
                         ({"point": (0.0,), "normal": (1.0, 0.0)}, "point, normal")):
        with pytest.raises(ValueError, match=name):
            Clamp(**kwargs)
    with pytest.raises(ValueError, match="clamp: every boundary particle must lie behind the face"):
        SPHSystem(st, SPHParams(W, eos, law=law, clamp=Clamp((8.0, 0.0), (1.0, 0.0))))
    with pytest.raises(ValueError, match="clamp: must be one of"):
        cantilever(40, 4, clamp="glued")
