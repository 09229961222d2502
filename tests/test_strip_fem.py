"""hybrid.strip_fem: the plane linear-elastic strip (issue 17's reference) against exact limits."""

import numpy as np
import pytest

from hybrid.strip_fem import grip_stress, modulus

C = (74.235, 24.745, 24.745)  # the kT = 0 crystal's C11, C12, C66 (README, the solid's table)


def test_periodic_strip_is_in_uniaxial_strain_and_passes_C11():
    assert modulus(*C, width=12.0, height=20.0, h=1.0, periodic=True) == pytest.approx(C[0], rel=1e-12)
    # an anisotropic law too: C66 plays no part in uniaxial strain
    assert modulus(70.0, 20.0, 5.0, width=6.0, height=9.0, h=1.5, periodic=True) == pytest.approx(70.0, rel=1e-12)


def test_tall_free_column_tends_to_the_2D_young_modulus():
    E = C[0] - C[1] ** 2 / C[0]
    m = [modulus(*C, width=6.0, height=H, h=0.5) for H in (60.0, 120.0)]
    # the grips' constraint adds a fixed height-independent stiffness: the excess halves as H doubles
    assert m[0] / E - 1 == pytest.approx(2 * (m[1] / E - 1), rel=0.02)
    assert 0 < m[1] / E - 1 < 0.005


def test_free_ends_and_cut_soften_and_the_solution_is_linear_and_converges():
    args = dict(width=40.0, height=24.0)
    free, cut = modulus(*C, **args, h=1.0), modulus(*C, **args, crack=10.0, h=1.0)
    assert cut < free < C[0]
    assert grip_stress(*C, **args, crack=10.0, h=1.0, strain=0.01) == pytest.approx(0.01 * cut, rel=1e-10)
    fine = modulus(*C, **args, crack=10.0, h=0.5)
    assert abs(fine / cut - 1) < 0.005
    s, X, u = grip_stress(*C, **args, crack=10.0, h=1.0, strain=0.01, fields=True)
    # the cut opens: the upper copies of its nodes lie above their lower twins
    cut_nodes = 10  # x = 0 .. 9 on the mid-plane (row 12 of 41 nodes a row); their copies are the last nodes
    lower = 12 * 41 + np.arange(cut_nodes)
    assert np.allclose(X[-cut_nodes:], X[lower])
    assert (u[-cut_nodes:, 1] - u[lower, 1] > 0).all()
