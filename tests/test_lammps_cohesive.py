"""Cohesive potentials against LAMMPS on the same configuration, to round-off.

References: LAMMPS ``pair_style lj/cut`` with ``pair_modify shift yes`` (truncated and
shifted Lennard-Jones) and ``pair_style lepton`` with the Holian-Ravelo spline written
piecewise through lepton's ``step()``: both exact, so forces, energy and virial must
equal ours to 1e-10 relative, in periodic boxes and in boxes bounded along y (free
surfaces, LAMMPS ``boundary p f p``).
"""

import lammps  # noqa: F401  (LAMMPS is a required test dependency: no skip)
import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.lammps.md import lammps_compute, lepton_expression
from md import HolianLJ, LennardJones, MDState, Simulation, VelocityVerlet, maxwell_velocities
from md.state import triangular_lattice


def crystal(n, periodic=(True, True), vacuum=0.0, jitter=0.08, seed=2, a=2.0 ** (1 / 6)):
    """A jittered triangular crystal at spacing ``a``; ``vacuum`` sigma added above and
    below along y when y is bounded."""
    rng = np.random.default_rng(seed)
    rho = 2.0 / (np.sqrt(3.0) * a * a)
    x, box = triangular_lattice(n, rho)
    x = x + jitter * a * rng.uniform(-1, 1, x.shape)
    lengths = box.lengths.copy()
    if not periodic[1]:
        x[:, 1] += vacuum
        lengths[1] += 2 * vacuum
    box = Box(lengths, periodic)
    x = box.wrap(x)
    m = np.ones(n)
    return MDState(x, maxwell_velocities(m, 2, 0.01, rng), m, box)


def cubic(n_side=6, a=1.1, seed=4):
    """A jittered simple cubic 3D configuration (periodic)."""
    rng = np.random.default_rng(seed)
    g = np.arange(n_side) * a
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3) + 0.3 * a
    x += 0.06 * a * rng.uniform(-1, 1, x.shape)
    m = np.ones(x.shape[0])
    return MDState(x, maxwell_velocities(m, 3, 0.1, rng), m, Box([n_side * a] * 3))


def assert_same(state, pot, style):
    u, f, w = Simulation(state.copy(), pot, VelocityVerlet(0.001)).compute()
    ul, fl, wl = lammps_compute(state, pot, style)
    assert abs(ul - u) <= 1e-10 * abs(u)
    assert np.abs(fl - f).max() <= 1e-10 * np.abs(f).max()
    assert np.abs(wl - w).max() <= 1e-10 * np.abs(w).max()
    return u


CASES = {
    "periodic": dict(n=400),
    "slab": dict(n=400, periodic=(True, False), vacuum=3.0),
    "island": dict(n=196, periodic=(False, False), vacuum=0.0),
}


def case_state(case, a=2.0 ** (1 / 6)):
    """The configuration of ``case``; the island gets 1 sigma of vacuum on every side."""
    st = crystal(a=a, **CASES[case])
    if not st.box.periodic[0]:
        st.x += 1.0
        st.box = Box(st.box.lengths + 2.0, (False, False))
    return st


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("pot", [LennardJones(), LennardJones(1.3, 0.9, 2.0)], ids=["lj", "lj-scaled"])
def test_lj_against_lj_cut_shifted(case, pot):
    assert_same(case_state(case, 2.0 ** (1 / 6) * pot.params[1]), pot, "exact")


@pytest.mark.parametrize("case", list(CASES))
def test_holian_spline_against_lepton(case):
    assert_same(case_state(case), HolianLJ(), "lepton")


def test_holian_scaled_and_3d_against_lepton():
    pot = HolianLJ(0.8, 1.2)
    st = crystal(400, a=2.0 ** (1 / 6) * 1.2)
    assert_same(st, pot, "lepton")
    assert_same(cubic(), HolianLJ(), "lepton")
    assert_same(cubic(), LennardJones(r_cut=2.2), "exact")


def test_lepton_expression_is_the_documented_spline():
    expr = lepton_expression(HolianLJ())
    assert expr.startswith("step(1.2444") and "^12" in expr and "^3" in expr
    with pytest.raises(ValueError, match="^style: 'lepton' needs"):
        from md.potentials import Tabulated

        lepton_expression(Tabulated(np.linspace(0.5, 1.0, 5), np.zeros(5), np.zeros(5)))
