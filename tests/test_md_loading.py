"""Bounded boxes, grips, the Langevin bath and the energy ledger of the MD engine.

References: free flight (an atom leaving a bounded box at a step known in advance),
rigid motion of programmed-velocity atoms, equipartition (a Langevin bath sets
<kT> to its target within the standard error), velocity Verlet's O(dt^2) energy
error, and the first law for the loaded system: grip work = Delta K + Delta U +
thermostat heat, up to the integrator's own O(dt^2) error.
"""

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.stats import block_average
from md import (GaussianIsokinetic, Grip, HolianLJ, Langevin, MDState, Simulation,
                SimulationUnstable, VelocityVerlet, lattice_state, maxwell_velocities)
from md.state import triangular_lattice

A0 = 2.0 ** (1 / 6)  # nearest-neighbour spacing of the LJ triangular crystal [sigma]
RHO0 = 2.0 / (np.sqrt(3.0) * A0 * A0)


def strip(n=400, kT=0.01, vacuum=2.0, seed=1):
    """Triangular Holian-LJ crystal, periodic in x, bounded in y with ``vacuum`` above and below."""
    x, box = triangular_lattice(n, RHO0)
    lengths = box.lengths + np.array([0.0, 2 * vacuum])
    x[:, 1] += vacuum
    m = np.ones(n)
    v = maxwell_velocities(m, 2, kT, np.random.default_rng(seed))
    return MDState(x, v, m, Box(lengths, (True, False)))


def gripped_strip(rate, kT=0.01, width=1.5, seed=1):
    """The strip with grips ``width`` deep at top and bottom moving at v_y = rate (y - y_mid),
    and the interior started on the same homogeneous profile (no shock from the grips)."""
    st = strip(kT=kT, seed=seed)
    y = st.x[:, 1]
    mid = 0.5 * (y.min() + y.max())
    bot, top = y < y.min() + width, y > y.max() - width
    st.v[:, 1] += rate * (y - mid)
    profile = lambda sel: np.column_stack([np.zeros(sel.sum()), rate * (y[sel] - mid)])
    return st, [Grip(bot, profile(bot)), Grip(top, profile(top))], ~(bot | top)


def test_atom_leaving_a_bounded_box_stops_the_run_naming_atom_and_step():
    x = np.array([[5.0, 3.0], [5.0, 9.505]])
    v = np.array([[0.3, 0.0], [0.0, 1.0]])  # atom 1 crosses y = 10 during step 50 (dt = 0.01)
    st = MDState(x, v, np.ones(2), Box([10.0, 10.0], (True, False)))
    sim = Simulation(st, HolianLJ(), VelocityVerlet(0.01))
    with pytest.raises(SimulationUnstable, match=r"^step 50: atom 1 left the box along a bounded axis"):
        sim.run(200, sample_every=10)
    assert st.step == 0 and st.x[1, 1] == 9.505  # state kept at the last good segment
    bad = MDState(np.array([[5.0, 3.0], [5.0, -0.1]]), v, np.ones(2), Box([10.0, 10.0], (True, False)))
    with pytest.raises(ValueError, match=r"^x: atom 1 of the initial state lies outside"):
        Simulation(bad, HolianLJ(), VelocityVerlet(0.01))


def test_free_surfaces_hold_a_crystal_without_wrapping():
    st = strip(kT=0.01)
    y0 = st.x[:, 1].copy()
    tr = Simulation(st, HolianLJ(), VelocityVerlet(0.002)).run(2000, sample_every=20)
    assert np.abs(st.x[:, 1] - y0).max() < 0.5  # no atom wrapped to the far side
    assert np.std(tr.E) < 1e-5  # NVE with free surfaces


def test_grips_move_rigidly_at_the_set_velocity():
    st, grips, inner = gripped_strip(rate=0.02)
    shear = Grip(grips[1].atoms, grips[1].velocity + np.array([0.05, 0.0]))  # and slide the top grip
    grips = [grips[0], shear]
    x0 = st.x.copy()
    dt, steps = 0.002, 1000
    sim = Simulation(st, HolianLJ(), VelocityVerlet(dt), grips=grips)
    sim.run(steps, sample_every=10)
    for g in grips:
        d = st.x[g.atoms] - x0[g.atoms]
        d[:, 0] -= st.box.lengths[0] * np.round(d[:, 0] / st.box.lengths[0])
        np.testing.assert_allclose(d, g.velocity * dt * steps, rtol=1e-11, atol=1e-12)
        np.testing.assert_array_equal(st.v[g.atoms], g.velocity)
    assert np.abs(st.x[inner, 1] - x0[inner, 1]).max() > 0.01  # the interior moved as well


def test_langevin_bath_sets_the_target_temperature():
    st = lattice_state(400, RHO0, 0.002, seed=4, jitter=0.0)
    bath = Langevin(kT=0.01, damping=0.5, atoms=np.ones(st.n, dtype=bool), seed=7)
    sim = Simulation(st, HolianLJ(), VelocityVerlet(0.002), thermostat=bath)
    sim.run(3000, sample_every=10)
    est = block_average(sim.run(20_000, sample_every=10).kT)
    assert est.err < 0.02 * 0.01
    assert abs(est.mean - 0.01) < 3 * est.err


def test_langevin_noise_is_the_thermostat_generators():
    def final(seed):
        st = lattice_state(100, RHO0, 0.01, seed=4, jitter=0.0)
        bath = Langevin(0.01, 0.5, np.arange(50), seed=seed)
        Simulation(st, HolianLJ(), VelocityVerlet(0.002), thermostat=bath).run(200)
        return st.x
    np.testing.assert_array_equal(final(1), final(1))
    assert np.abs(final(1) - final(2)).max() > 1e-6


def test_nve_interior_between_fixed_grips_conserves_energy_to_verlet_order():
    spread = []
    for dt in (0.004, 0.002):
        st, grips, _ = gripped_strip(rate=0.0, kT=0.02)
        sim = Simulation(st, HolianLJ(), VelocityVerlet(dt), grips=grips)
        tr = sim.run(int(4.0 / dt), sample_every=int(0.04 / dt))
        assert np.all(tr.work == 0.0)
        spread.append(np.std(tr.E))
    assert spread[0] / spread[1] == pytest.approx(4.0, rel=0.15)


def ledger_residual(dt, t_end=2.0):
    """Largest |W - (Delta K + Delta U + Q)| over a pulled, interior-thermostatted strip, the
    largest |that - delta_int| (the integrator's row, md.loading), and W."""
    st, grips, inner = gripped_strip(rate=0.01, kT=0.001)
    bath = Langevin(0.001, 1.0, inner, seed=3)
    sim = Simulation(st, HolianLJ(), VelocityVerlet(dt), grips=grips, thermostat=bath)
    e0 = sim.compute()[0] + st.kinetic_energy()
    tr = sim.run(int(round(t_end / dt)), sample_every=10)
    resid = tr.work - (tr.K + tr.U - e0 + tr.heat)
    assert tr.heat[-1] != 0.0 and sim.work == tr.work[-1]
    return np.abs(resid).max(), np.abs(resid - tr.delta_int).max(), tr.work[-1]


def test_grip_work_closes_the_energy_ledger():
    """W - dK - dU - Q is Verlet's O(dt^2) error, and the integrator row (the forces' work along
    the discrete path against dU, and the kinetic offset) books it to round-off."""
    r1, left1, w1 = ledger_residual(0.001)
    r2, left2, w2 = ledger_residual(0.0005)
    assert w2 > 1.0  # the grips did real work (elastic energy of about 2 % strain)
    assert r2 < 1e-6 * w2
    assert r1 / r2 == pytest.approx(4.0, rel=0.25)  # what is left is Verlet's O(dt^2) error
    assert max(left1 / w1, left2 / w2) < 1e-11


def test_loading_bad_input_names_the_parameter():
    st, grips, inner = gripped_strip(rate=0.01)
    with pytest.raises(ValueError, match="^integrator: grips and thermostats need the NVE"):
        Simulation(st.copy(), HolianLJ(), GaussianIsokinetic(0.002), grips=grips)
    with pytest.raises(ValueError, match="^grips: the grip groups overlap"):
        Simulation(st.copy(), HolianLJ(), VelocityVerlet(0.002), grips=[grips[0], grips[0]])
    with pytest.raises(ValueError, match="^thermostat atoms: must not overlap the grips"):
        Simulation(st.copy(), HolianLJ(), VelocityVerlet(0.002), grips=grips,
                   thermostat=Langevin(0.01, 1.0, np.ones(st.n, dtype=bool)))
    with pytest.raises(ValueError, match="^grip velocity: must have shape"):
        Simulation(st.copy(), HolianLJ(), VelocityVerlet(0.002), grips=[Grip(np.arange(3), np.ones(3))])
    with pytest.raises(ValueError, match="^grip atoms: atom indices must be in"):
        Simulation(st.copy(), HolianLJ(), VelocityVerlet(0.002), grips=[Grip([st.n], [0.0, 0.0])])
    with pytest.raises(ValueError, match="^damping: must be > 0"):
        Langevin(0.01, 0.0, inner)
