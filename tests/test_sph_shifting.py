"""Transport velocity (SPHParams(shifting='transport-velocity'), Adami, Hu and Adams 2013).

Against: exact conservation (pair antisymmetry) on an isolated periodic box; no shift on a
perfect lattice (and, measured, a zeroth-order one on a stretched lattice); and an inviscid
shear flow, an exact steady solution of the Euler equations, which the particles at rest turn
into an elastic shear wave of the lattice's modulus (0.085 P, `hybrid validate physics --only
shear_modulus_lucy`) and the shift into the two-mode relaxation its formula predicts.
"""

import numpy as np
import pytest
from scipy.linalg import expm

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from hybrid.validation_claims import shift_stretched_share
from sph import (IdealGas2D, KinematicTransport, SPHParams, SPHSimulation, SPHState, SPHSystem, lattice_mass,
                 square_lattice)
from sph.state import unpack

TV = "transport-velocity"


def _box(seed):
    """10 x 10 jittered periodic lattice, random velocities and energies."""
    rng = np.random.default_rng(seed)
    W = WeightFunction("lucy", 3.0, 2)
    x = square_lattice(10, 10, 1.0) + rng.normal(0, 0.1, (100, 2))
    v = rng.normal(0, 0.3, x.shape)
    return W, SPHState(x, v, rng.uniform(0.8, 1.2, 100), lattice_mass(W, 1.0, 1.0), Box([10.0, 10.0]))


@pytest.mark.parametrize("viscosity", ["stress", "pair"])
def test_transport_velocity_conserves_momentum_energy_and_the_centre_of_mass_motion(viscosity):
    """Rates of a viscous, conducting gas: sum m dv/dt = 0, sum m dx/dt = sum m v and
    sum m (v.dv/dt + de/dt) = sum m v.a^A (the booked power of the momentum flux A) to
    round-off, with a shift that is not small."""
    W, st = _box(5)
    law = KinematicTransport(nu=0.3, nu_bulk=0.1 if viscosity == "stress" else 0.0, chi=0.4)
    sys = SPHSystem(st, SPHParams(W, IdealGas2D(), law, viscosity=viscosity, shifting=TV,
                                  shifting_pressure=2.0, shifting_time=0.1))
    y = st.pack()
    xd, vd, ed = unpack(sys.rhs(0.0, y), sys.n, 2)
    m = sys.m[:, None]
    scale = np.sum(m * np.abs(vd))
    assert np.abs(np.sum(m * vd, axis=0)).max() < 1e-14 * scale
    f = sys.fields(y)
    booked = np.sum(sys.m * np.sum(st.v * f.accel_transport, axis=1))
    assert abs(np.sum(sys.m * (np.sum(st.v * vd, axis=1) + ed)) - booked) < 1e-14 * np.sum(sys.m * np.abs(ed))
    assert abs(booked) > 1e-6 * np.sum(sys.m * np.abs(ed))
    shift = xd - st.v
    assert np.abs(np.sum(m * shift, axis=0)).max() < 1e-15 * np.sum(m * np.abs(shift))
    assert np.abs(shift).max() > 0.01 and np.allclose(f.shift, shift, atol=1e-15)


def test_transport_velocity_run_keeps_momentum():
    """A short RK4 run: momentum to round-off (the energy balance is the exact rate identity above)."""
    W, st = _box(7)
    sim = SPHSimulation(st, SPHParams(W, IdealGas2D(), KinematicTransport(nu=0.3, chi=0.4), viscosity="pair",
                                      shifting=TV, shifting_pressure=2.0, shifting_time=0.05), 0.05)
    start = sim.system.totals(sim.y)
    h = sim.run(40, sample_every=1)
    assert np.abs(h.momentum - start["momentum"]).max() < 1e-14 * np.sum(sim.system.m[:, None] * np.abs(st.v))
    assert np.abs(sim.fields().shift).max() > 1e-3


def test_no_shift_on_a_lattice_and_a_zeroth_order_one_on_a_stretched_lattice():
    """A perfect lattice in uniform flow: no shift, no acceleration.  Rows stretched (density
    1/(1 + 0.3 cos k y0), 0.77-1.43) but columns not: the shift does not vanish as the wave
    lengthens (64 and 128 rows: the same share, about half, of tau p_s |grad rho|/rho^2) -- the
    sums' lattice error on an anisotropic lattice, which a stratified layer has."""
    W = WeightFunction("lucy", 2.5, 2)
    st = SPHState(square_lattice(16, 16, 1.0), (0.3, -0.2), 1.0, lattice_mass(W, 1.0, 1.0), Box([16.0, 16.0]))
    f = SPHSystem(st, SPHParams(W, IdealGas2D(), shifting=TV, shifting_pressure=1.0,
                                shifting_time=1.0)).fields(st.pack())
    assert np.abs(f.shift).max() < 1e-14 and np.abs(f.accel).max() < 1e-14
    r64, r128 = (shift_stretched_share("lucy", 2.5, "square", rows) for rows in (64, 128))
    assert 0.3 < r128 < 0.8 and r64 == pytest.approx(r128, rel=0.1)


def _shear_amplitude(params, dt, T):
    """v_x mode amplitude / V after time T of the inviscid shear flow v_x = V sin(ky), 8 x 8 lattice."""
    W = params.kernel
    x = square_lattice(8, 8, 1.0)
    k = 2 * np.pi / 8
    v = np.zeros_like(x)
    v[:, 0] = 1e-3 * np.sin(k * x[:, 1])
    sim = SPHSimulation(SPHState(x, v, 1.0, lattice_mass(W, 1.0, 1.0), Box([8.0, 8.0])), params, dt)
    sim.run(int(round(T / dt)), sample_every=1000)
    s = sim.state
    return 2 * np.mean(s.v[:, 0] * np.sin(k * s.x[:, 1])) / 1e-3


def test_transport_velocity_relaxes_the_lattice_shear_stiffness():
    """Half a period of the lattice's shear wave (G = 0.085 P): the particles at rest reverse
    the flow (cos(omega T) = -1); with the shift the lattice's strain u relaxes,
    du/dt = v - D k^2 u, dv/dt = -omega^2 u with D = tau p_s G/(P rho) (the shift is the
    pressure's lattice force times tau p_s / P), and the flow keeps the model's share."""
    W = WeightFunction("lucy", 2.5, 2)
    k, G, dt, c = 2 * np.pi / 8, 0.085, 0.1, 12.0
    omega = k * np.sqrt(G)
    T = np.pi / omega
    elastic = _shear_amplitude(SPHParams(W, IdealGas2D()), dt, T)
    shifted = _shear_amplitude(SPHParams(W, IdealGas2D(), shifting=TV, shifting_pressure=c / dt,
                                         shifting_time=dt), dt, T)
    model = expm(np.array([[-c * G * k * k, 1.0], [-omega ** 2, 0.0]]) * T)[1, 1]
    assert elastic < -0.85
    assert shifted == pytest.approx(model, abs=0.05) and model > 0.25


def test_shifting_bad_input():
    W = WeightFunction("lucy", 2.5, 2)
    for kw, key in ((dict(shifting="lind"), "shifting"), (dict(shifting=TV), "shifting_pressure"),
                    (dict(shifting=TV, shifting_pressure=1.0), "shifting_time"),
                    (dict(shifting_pressure=1.0), "shifting_pressure")):
        with pytest.raises(ValueError, match=f"^{key}: "):
            SPHParams(W, IdealGas2D(), **kw)


def test_case_file_shifting_keys(tmp_path):
    """[fluid] shifting in a case file: the engine's option with tau = [run] dt by default; bad keys
    are one line naming the key."""
    from pathlib import Path

    from hybrid.flows import cases, config

    text = (Path(__file__).resolve().parent.parent / "examples" / "couette.toml").read_text()
    path = tmp_path / "c.toml"
    path.write_text(text.replace('\nbackground_pressure = "auto"', '\nbackground_pressure = "auto"\n'
                                 'shifting = "transport-velocity"\nshifting_pressure = 2.0'))
    p = cases.build(config.load(path)).params
    assert (p.shifting, p.shifting_pressure, p.shifting_time) == (TV, 2.0, 0.46)
    for edit, key in (('shifting = "fickian"', "shifting"), ("shifting_pressure = 1.0", "shifting_pressure"),
                      ('shifting = "transport-velocity"', "shifting_pressure")):
        path.write_text(text.replace('\nbackground_pressure = "auto"', f'\nbackground_pressure = "auto"\n{edit}'))
        with pytest.raises(ValueError, match=rf"c.toml: \[fluid\] {key}: "):
            config.load(path)
