"""The solid handshake at kT > 0 (issue 15): the calibrated EOS, the thermal start, the bath by weight.

References: the adiabatic sound speed against a finite difference along the law's own adiabat
(de = P/rho^2 drho); the unstrained band at the crystal's zero-pressure state is unstressed; the
boundary rows sit at the run's kT; the weightless rows on the bath's isotherm; equipartition (the atoms' unweighted temperature is the bath's kT
in every weight class), each average with its standard error bounded so the test can fail.
"""

import numpy as np
import pytest

from coupling.patch import relax, thermal_average
from coupling.solid_band import BandParams, CalibratedEOS, SolidBand, cold_solid
from hybrid.cli import main
from md import HolianLJ
from sph.eos import MieGruneisen

KT = 0.01


@pytest.fixture(scope="module")
def params():
    """The cold crystal's constants with a Mie-Grueneisen law through its zero-pressure density (the
    tests below hold for any consistent material; ``hybrid solid props`` gives the measured one)."""
    pot = HolianLJ()
    sol = cold_solid(pot)
    eos = MieGruneisen(sol.rho, [0.0, 0.0, sol.K2 / sol.rho / 2.0, -20.0], [4.9, -7.5], 2.0)
    return BandParams(pot, sol, eos=eos, kT=KT, md_rows=8, sph_rows=4)


def test_calibrated_eos_sound_speed_is_the_adiabat_slope(params):
    law = CalibratedEOS(params.eos, 1.0 / 1.0122 ** 2, 0.05)
    rho, e = 0.91, float(params.eos.energy(0.91, KT))
    assert law.pressure(rho, e) == pytest.approx((params.eos.pressure(rho, e) - 0.05) / 1.0122 ** 2, rel=1e-14)
    h = 1e-5 * rho
    ends = []
    for sign in (1, -1):  # along the scaled law's adiabat, de = P/rho^2 drho (midpoint rule)
        r1 = rho + sign * h
        e_half = e + law.pressure(rho, e) / rho ** 2 * (sign * h / 2)
        ends.append(law.pressure(r1, e + law.pressure(rho + sign * h / 2, e_half) / (rho + sign * h / 2) ** 2 * sign * h))
    assert law.sound_speed(rho, e) ** 2 == pytest.approx((ends[0] - ends[1]) / (2 * h), rel=1e-6)


def test_band_at_kT_starts_unstressed_with_boundary_rows_at_kT(params):
    band = SolidBand(params)
    f = band.sph.fields(band.y)
    assert np.abs(f.stress[~band.boundary]).max() < 1e-12
    x, v, e, h = band._views(band.y)
    T = params.eos.temperature(h[band.boundary, 4], e[band.boundary])
    assert T == pytest.approx(np.full(T.shape, KT), rel=1e-9)
    assert np.abs(band.mu @ band.v).max() < 1e-12
    assert np.mean(band.v ** 2) == pytest.approx(2 * KT, rel=0.1)  # 2 kT from the lattice (equipartition)


def test_bath_holds_the_atoms_at_kT_by_weight(params):
    """Relaxed at kT, then 60 time units under the handshake's own damping and fine-scale bath: the atoms of
    every weight class (>= 0.95, 0.2..0.95, 0.05..0.2, < 0.05) at the bath's kT within 5% (standard errors
    below 2%; with the damping's bath alone the last two sat at 1.24 and 9.1 kT); the net force on the
    coupling zone within 4 standard errors of zero.  The ledger (energy conservation, coupling.solid_band):
    W - dE - A - delta_int below 1e-6 of the absorbed energy A at the end, at every sample (round-off), with the
    integrators' row delta_int, booked from the scheme's own forces, energies and velocities, above 1e-4 of A (so
    W - dE - A alone fails the bound) and within 1e-2 of it (with the energy at the step's start in the midpoint
    rule W - dE - A grew steadily, to 8% of A; with the mid energy it stays below 0.2%, README)."""
    band = SolidBand(params)
    relax(band, 200)
    r = thermal_average(band, "uniaxial", 1e-2, 1200, every=5)
    for name, cls in r["kT_classes"].items():
        assert cls["err"] < 0.02 and abs(cls["mean"] - 1.0) < 0.05, (name, cls)
    assert abs(r["net"]["mean"]) < 4 * r["net"]["err"]
    s = r["series"]
    A = s["absorbed"][-1]
    residual = s["work"] - s["dE"] - s["absorbed"] - s["delta_int"]
    assert np.abs(residual).max() < 1e-6 * A, (residual.min(), residual.max(), A)
    assert 1e-4 * A < np.abs(s["delta_int"]).max() < 1e-2 * A, (s["delta_int"].min(), s["delta_int"].max(), A)


def test_weightless_rows_follow_the_atoms_on_the_bath_isotherm(params):
    """The atoms' thermal motion strains the slaved rows: the weightless ones (no energy, no stress) sit on
    the bath's isotherm at their carried density after every step (the EOS's temperature = kT to 1e-9),
    however far the atoms strain them (a frozen energy gave kT < 0 near the coupled crack); the weighted
    ones keep their own energy equation."""
    band = SolidBand(params)
    w = band.weightless
    assert w.any() and (band.slaved & ~w).any()
    rho0 = band._views(band.y)[3][w, 4].copy()
    for _ in range(4):
        band.step()
        x, v, e, h = band._views(band.y)
        T = params.eos.temperature(h[w, 4], e[w])
        assert T == pytest.approx(np.full(T.shape, KT), rel=1e-9)
    assert np.abs(h[w, 4] / rho0 - 1).max() > 1e-5  # strained: a frozen energy would be off the isotherm
    assert np.abs(params.eos.temperature(h[band.slaved & ~w, 4], e[band.slaved & ~w]) / KT - 1).max() > 1e-6


@pytest.mark.parametrize("options, name", [(["--kT", "-1"], "kT"), (["--kT", "0.01"], "solid"),
                                           (["--kT", "0.01", "--solid", "missing.h5"], "solid"),
                                           (["--kT", "0.01", "--strain", "0.2"], "strain"),
                                           (["--strain", "0.02"], "strain"), (["--mode", "shear"], "mode")])
def test_demo_solid_patch_kT_bad_input_is_one_line_exit_2(tmp_path, capsys, options, name):
    assert main(["demo", "solid-patch", *options, "--out", str(tmp_path / "p.h5")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"hybrid: error: {name}:") and len(err.splitlines()) == 1


def test_patch_whose_sph_leaves_its_eos_stops_as_unstable_with_the_step(params, monkeypatch):
    """A band whose SPH solid leaves its equation of state (as the Jaumann law under 7e-2 shear, README)
    stops with SimulationUnstable (hybrid's exit 3) naming the mode, the step and what to change."""
    import coupling.patch
    from hybrid.handshake import thermal_patch_suite
    from md.simulation import SimulationUnstable
    from sph.eos import UnphysicalState

    def breaks(band, steps):
        band.step()
        raise UnphysicalState("kT", 7, 0.9227, -2.999, -7.8e-5)

    monkeypatch.setattr(coupling.patch, "relax", breaks)
    with pytest.raises(SimulationUnstable, match=r"solid-patch shear at kT = 0\.01, strain 0\.07: SPH step 1 .*"
                                                 r"lower --strain or use --law cauchy-born"):
        thermal_patch_suite(params, strain=0.07, transits=1.0, modes=("shear",))
