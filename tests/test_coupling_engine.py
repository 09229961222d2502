"""The coupled channel's SPH zone is the SPH engine: same right-hand side as sph.SPHSystem,
ledger rates that are the fluid-ghost pair sums (Newton's third law), and ghost rows that
refuse to collapse."""

import warnings
from dataclasses import replace

import numpy as np
import pytest

from coupling.sph_zone import FLUID, GHOST, N_BOOK, WALL, SPHZone
from hybrid.core.kernels import WeightFunction
from sph import PAPER, QuadraticEOS, SPHParams, SPHState, SPHSystem, SPHUnstable, Transport, unpack


def disordered_zone(viscosity, gravity=(0.0, -0.05), background_pressure=0.5, seed=2):
    """A zone off its lattice: jittered moving fluid at varied temperature, ghost rows that
    follow the MD (varied masses), a moving wall; transport with every term on."""
    eos = QuadraticEOS(PAPER.p, PAPER.t, PAPER.e, name="paper")  # its own once-only range warning
    params = SPHParams(WeightFunction("lucy", 2.5), eos, Transport(1.3, 0.4, 6.5), gravity=gravity,
                       viscosity=viscosity, background_pressure=background_pressure)
    z = SPHZone(params, 1.0, 12, 8, 10.0, 1.0, 1.0, 0.9, 0.3)
    rng = np.random.default_rng(seed)
    fl, g = z.fluid, z.ghost_index
    z.x[fl] += rng.normal(0, 0.05, (fl.sum(), 2))
    z.x[g, 1] += np.repeat(rng.normal(0, 0.05, z.n_ghost_rows), z.nx)
    z.v[fl] = rng.normal(0, 0.1, (fl.sum(), 2))
    z.e[fl] = z.energy(1.0, rng.uniform(0.95, 1.05, fl.sum()))
    z.set_ghosts(rng.uniform(0.97, 1.03, len(g)), rng.normal(0, 0.1, (len(g), 2)),
                 rng.uniform(0.95, 1.05, len(g)), follow=True)
    return z


def engine_on_zone_particles(z, **kw):
    """A plain SPHSystem on the zone's particles: walls and ghosts as boundary particles."""
    st = SPHState(z.x.copy(), z.v.copy(), z.e.copy(), z.m.copy(), z.box, z.kind != FLUID, z.kT_set.copy())
    p = z.params
    params = SPHParams(p.kernel, p.eos, p.transport, gravity=p.gravity, viscosity=p.viscosity,
                       background_pressure=p.background_pressure, wall_energy="temperature", **kw)
    return SPHSystem(st, params), st.pack()


@pytest.mark.parametrize("viscosity", ["stress", "pair"])
def test_zone_rhs_is_the_engine_rhs_with_gravity_and_background_pressure(viscosity):
    z = disordered_zone(viscosity)
    sys, y = engine_on_zone_particles(z)
    n = z.n
    ref = unpack(sys.rhs(0.0, y), n, 2)
    got = unpack(z.rhs(0.0, np.concatenate([y, np.zeros(N_BOOK)]))[:y.size], n, 2)
    fl = z.fluid
    for a, b, name in zip(got[1:], ref[1:], ("dv/dt", "de/dt")):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-13 * np.abs(b).max(), err_msg=name)
    np.testing.assert_array_equal(got[0][fl], z.v[fl])
    np.testing.assert_array_equal(got[0][~fl], z.drift[~fl])  # rows move with their mean velocity
    assert np.abs(ref[1][fl]).max() > 0.1  # a real flow, not a state at rest
    assert np.all(ref[1][~fl] == 0) and np.all(ref[2][~fl] == 0)
    # gravity and the background pressure are in it: switching each off changes the rates
    for kw in ({"gravity": None}, {"background_pressure": 0.0}):
        p = z.params
        args = {"gravity": p.gravity, "background_pressure": p.background_pressure, **kw}
        other = SPHZone(SPHParams(p.kernel, p.eos, p.transport, viscosity=viscosity, **args),
                        1.0, 12, 8, 10.0, 1.0, 1.0, 0.9, 0.3)
        other.x, other.v, other.e, other.m, other.kT_set = z.x, z.v, z.e, z.m, z.kT_set
        alt = unpack(other.rhs(0.0, np.concatenate([y, np.zeros(N_BOOK)]))[:y.size], n, 2)
        assert np.abs(alt[1][fl] - ref[1][fl]).max() > 1e-3, kw


@pytest.mark.parametrize("viscosity, background", [("stress", 0.0), ("pair", 0.0), ("pair", 0.5)])
def test_booked_interface_rates_are_minus_what_the_fluid_gives_the_ghosts(viscosity, background):
    """Reference: the same particles with the ghosts set free (fluid, at the energies the
    zone gave them), so the engine computes the pair forces on them; their total pair
    momentum and energy rates are minus the fluid-ghost rates the zone books (ghost-ghost
    pairs cancel and no ghost reaches a wall).  Gravity on, the body force taken out.

    With a background pressure the reference engine has none (P_b = 0, the full pressure):
    the zone books the physical exchange, and the fluid's own rate differs from the full
    pressure's by the booked background force P_B, E_B (coupling.sph_zone)."""
    z = disordered_zone(viscosity, background_pressure=background)
    sys, y = engine_on_zone_particles(z)
    f = sys.fields(y)  # the zone's rule for the ghosts' energies at their observed density
    full = SPHParams(sys.params.kernel, sys.params.eos, sys.params.transport, gravity=sys.params.gravity,
                     viscosity=viscosity, wall_energy="temperature")
    st = SPHState(z.x, z.v, np.where(z.fluid, z.e, f.e), z.m, z.box, z.kind == WALL, z.kT_set)
    with warnings.catch_warnings():  # the deepest free ghosts see half a range: EOS off its fit
        warnings.simplefilter("ignore", RuntimeWarning)
        free = SPHSystem(st, full).fields(st.pack())
    g = z.ghost
    live = g & f.active
    np.testing.assert_allclose(free.kT[live], z.kT_set[live], rtol=1e-12)  # same temperatures
    mg = z.m[g]
    acc = free.accel[g] - np.array(z.params.gravity)
    P_ref = -(mg @ acc)
    E_ref = -float(mg @ (np.einsum("ia,ia->i", z.v[g], acc) + free.de_dt[g]))
    ns = y.size
    book = z.rhs(0.0, np.concatenate([y, np.zeros(N_BOOK)]))[ns:]
    scale = np.abs(z.m[:, None] * f.accel).sum()
    np.testing.assert_allclose(book[:2], P_ref, rtol=0, atol=1e-12 * scale)
    assert book[2] == pytest.approx(E_ref, abs=1e-12 * scale)
    assert np.abs(P_ref).max() > 1e-2 * scale / z.n  # the interface does carry momentum
    fl = z.fluid
    mf, vf = z.m[fl], z.v[fl]
    fluid_full = SPHSystem(SPHState(z.x, z.v, z.e, z.m, z.box, ~fl, z.kT_set), full).fields(y)
    lost = f.accel[fl] - fluid_full.accel[fl]  # what the background leaves out: -a^B
    np.testing.assert_allclose(f.de_dt[fl], fluid_full.de_dt[fl], rtol=1e-12, atol=1e-12 * np.abs(f.de_dt).max())
    np.testing.assert_allclose(book[6:8], mf @ lost, rtol=0, atol=1e-12 * scale)
    assert book[8] == pytest.approx(float(mf @ np.einsum("ia,ia->i", vf, lost)), abs=1e-12 * scale)
    assert (np.abs(mf @ lost).max() > 1e-3 * scale / z.n) == (background > 0)  # the lattice's P_b force
    # the rest of the fluid's rate is the wall's and gravity's
    np.testing.assert_allclose(book[3:5], mf @ f.accel[fl] - book[:2] - book[6:8], rtol=1e-12, atol=1e-12 * scale)


def test_transport_velocity_is_booked_on_its_own():
    """The zone with the transport velocity (p_s = 5, tau = 0.08) is the engine with it (positions move
    with v + dv), and its books: the interface and wall exchanges equal those of the same state without
    the shift (the stress pairs' exchange; the shift changes no stress pair at a given state), and the
    booked P_A, E_A are the fluid's sum m a^A and sum m v.a^A of the engine's Fields.accel_transport."""
    z = disordered_zone("pair", background_pressure=0.0)
    p = z.params
    on = SPHZone(replace(p, shifting="transport-velocity", shifting_pressure=5.0, shifting_time=0.08),
                 1.0, 12, 8, 10.0, 1.0, 1.0, 0.9, 0.3)
    on.x, on.v, on.e, on.m, on.kT_set, on.drift = z.x, z.v, z.e, z.m, z.kT_set, z.drift
    sys, y = engine_on_zone_particles(on, shifting="transport-velocity", shifting_pressure=5.0,
                                      shifting_time=0.08)
    n, ns, fl = z.n, y.size, z.fluid
    ref = unpack(sys.rhs(0.0, y), n, 2)
    f = sys.fields(y)
    got = on.rhs(0.0, np.concatenate([y, np.zeros(N_BOOK)]))
    book, plain = got[ns:], z.rhs(0.0, np.concatenate([y, np.zeros(N_BOOK)]))[ns:]
    got = unpack(got[:ns], n, 2)
    np.testing.assert_allclose(got[0][fl], ref[0][fl], rtol=0, atol=1e-13)  # v + dv
    assert np.abs(f.shift[fl]).max() > 1e-3  # the disordered fluid is shifted
    scale = np.abs(z.m[:, None] * f.accel).sum()
    np.testing.assert_allclose(got[1], ref[1], rtol=0, atol=1e-13 * np.abs(ref[1]).max())
    np.testing.assert_allclose(book[:6], plain[:6], rtol=0, atol=1e-12 * scale)  # cross and wall
    mf, vf, aA = z.m[fl], z.v[fl], f.accel_transport[fl]
    np.testing.assert_allclose(book[9:11], mf @ aA, rtol=0, atol=1e-12 * scale)
    assert book[11] == pytest.approx(float(mf @ np.einsum("ia,ia->i", vf, aA)), abs=1e-12 * scale)
    assert abs(book[11]) > 1e-6 * scale and np.all(plain[9:] == 0)
    # the fluid's whole rate is what was booked
    np.testing.assert_allclose(mf @ f.accel[fl], book[:2] + book[3:5] + book[9:11], rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("shift, label", [(-1.0, "meet"), (-1.3, "cross"), (-0.6, "closer than s/2")])
def test_collapsing_ghost_rows_stop_the_run(shift, label):
    """Issue 9: ghost masses m rho / rho_kin with rho_kin = rho0 s / gradient(y) diverged
    when two rows met and turned negative when they crossed.  Rows closer than half a
    spacing now stop the run with the step, rows and heights, leaving the zone unchanged."""
    z = disordered_zone("pair")
    g = z.ghost_index
    n_rows, nx = z.n_ghost_rows, z.nx
    row = np.repeat(np.arange(n_rows), nx)
    z.x[g[row == 2], 1] = z.x[g[row == 1], 1].mean() + 1.0 + shift
    m, v = z.m.copy(), z.v.copy()
    with pytest.raises(SPHUnstable, match=r"^SPH step 0 \(t = 0\): ghost rows 1 and 2 at y = "):
        z.set_ghosts(np.ones(len(g)), np.zeros((len(g), 2)), np.ones(len(g)), follow=True)
    np.testing.assert_array_equal(z.m, m)
    np.testing.assert_array_equal(z.v, v)
    # rows that keep more than half a spacing give finite positive masses
    z.x[g[row == 2], 1] = z.x[g[row == 1], 1].mean() + 0.55
    z.set_ghosts(np.ones(len(g)), np.zeros((len(g), 2)), np.ones(len(g)), follow=True)
    assert np.all(np.isfinite(z.m) & (z.m > 0))
    assert z.m[g[row == 1]].max() < 2 * z.m0


def test_zone_kinds_and_engine_boundary_agree():
    z = disordered_zone("pair")
    assert set(np.unique(z.kind)) == {FLUID, WALL, GHOST}
    np.testing.assert_array_equal(z.system.boundary, z.kind != FLUID)
    assert z.params.wall_energy == "temperature"
