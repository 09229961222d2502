"""The solid handshake (issue 15) at small size: patch tests at kT = 0, the ledger, and wave packets.

References: a uniform strain is an equilibrium of both engines, so the net force on the coupling
zone and the static stress profile test the handshake against the crystal's own constants; the
ledger against energy conservation (its residual must be the integrators' O(dt^2)); the wave
fractions against energy conservation (R + T + A + B = 1) and the issue's goals.
"""

import json
from dataclasses import replace

import numpy as np
import pytest

from coupling.patch import (crystal_stress, hold, patch_forces, ramp, relax, sph_traction, stress_profile,
                            strain_tensor)
from coupling.solid_band import BandParams, SolidBand, cold_solid
from coupling.waves import transmission
from hybrid.cli import main
from md import HolianLJ


@pytest.fixture(scope="module")
def params():
    pot = HolianLJ()
    return BandParams(pot, cold_solid(pot), md_rows=8, sph_rows=4)


@pytest.mark.parametrize("mode", ["uniaxial", "shear"])
def test_patch_net_force_on_the_band_below_1e6_of_stress_times_area(params, mode):
    """Uniform strain 1e-7 (linear): the resultant on the coupling zone below 1e-6 sigma L_x; what the
    coupling adds to the engines' own tractions at round-off; the blend's ghost forces per particle
    below 1e-3 sigma L_x."""
    f = patch_forces(SolidBand(params, strain=strain_tensor(mode, 1e-7)), mode, 1e-7)
    comp = 1 if mode == "uniaxial" else 0
    assert abs(f["net"][comp]) < 1e-6
    assert np.abs(f["coupling"]).max() < 1e-8
    assert 0 < f["max_particle"] < 1e-3


def test_patch_net_force_at_finite_strain_is_the_materials_second_order_difference(params):
    """Uniaxial strain 1e-4 and 2e-4: the net force on the coupling zone is, to 1e-8 of sigma L_x, the
    crystal's stress (an independent lattice virial with every nonlinear term) less the traction the SPH
    passes.  With the linear (Jaumann) law it grows as strain^2 (net / (sigma L_x) = -6.87 strain, README):
    the two materials differ at second order (crystal C11 eps - 556.5 eps^2, SPH C11 eps - 46.2 eps^2), the
    handshake adds nothing.  With the crystal's Cauchy-Born law (law='cauchy-born') the SPH's traction is
    the crystal's stress to 1e-6 and the net force below the goal, 1e-6 sigma L_x, at both strains (1.2e-8
    and 7.3e-8 measured: the third-order rest of the SPH lattice's gradient factor)."""
    net = {}
    c11 = params.solid.C11
    cb = replace(params, law="cauchy-born")
    for eps in (1e-4, 2e-4):
        s_md = crystal_stress(params.potential, params.solid.rho, eps)
        assert (s_md - c11 * eps) / eps ** 2 == pytest.approx(-556.5, rel=1e-3)
        for p in (params, cb):
            band = SolidBand(p, strain=strain_tensor("uniaxial", eps))
            f = patch_forces(band, "uniaxial", eps)
            t_sph = sph_traction(band, band.lay.y_bottom - 0.5 * params.s)[1] / band.lay.lx
            assert f["net"][1] == pytest.approx((s_md - t_sph) / f["sigma"], abs=1e-8)
            if p is cb:
                assert t_sph == pytest.approx(s_md, rel=1e-6) and abs(f["net"][1]) < 1e-6
                assert np.abs(f["coupling"]).max() < 1e-8
            else:
                assert (t_sph - c11 * eps) / eps ** 2 == pytest.approx(-46.2, rel=2e-3)
                net[eps] = f["net"][1]
    assert net[2e-4] / net[1e-4] == pytest.approx(2.0, rel=0.01)
    assert net[1e-4] / 1e-4 == pytest.approx(-6.87, rel=0.01)


@pytest.fixture(scope="module")
def relaxed(params):
    p = BandParams(params.potential, params.solid, md_rows=2, sph_rows=4)
    band = SolidBand(p, strain=strain_tensor("uniaxial", 1e-4))
    relax(band, 1200)
    return band


def test_patch_static_stress_is_continuous_within_one_percent(relaxed):
    prof = stress_profile(relaxed, "uniaxial")
    assert prof["reference"] == pytest.approx(relaxed.p.solid.C11 * 1e-4, rel=0.02)
    assert prof["md_deviation"] < 0.01 and prof["sph_deviation"] < 0.01
    assert prof["md"].size > 20 and prof["sph"].size > 10


def test_patch_held_band_does_not_drift(relaxed):
    """Left to itself the relaxed band stays put: over two transit times every particle stays within
    1e-4 of the strain's largest displacement, slower than 1e-4 of the strain's speed scale, and the
    ledger closes to 1e-6 of the strain energy."""
    h = hold(relaxed, 2.0)
    sol, lay = relaxed.p.solid, relaxed.lay
    scale = 1e-4 * 0.5 * lay.ly
    assert h["drift"] < 1e-4 * scale and h["speed"] < 1e-4 * 1e-4 * sol.c_l
    assert abs(h["residual"]) < 1e-6 * 0.5 * sol.C11 * 1e-8 * lay.lx * lay.ly


def _ramp(params, overlap):
    p = BandParams(params.potential, params.solid, md_rows=2, sph_rows=4, overlap=overlap)
    band = SolidBand(p)
    tr = band.lay.ly / p.solid.c_l
    return ramp(band, "uniaxial", 1e-3, 4 * tr, 0.5 * tr)


def test_ramp_ledger_closes_and_counts_the_overlap_once(params):
    """Boundary rows strain the sample from rest to 1e-3 and hold: W = dE + A to 1e-6 of W.  The work
    is the crystal's strain energy of the sample less a fixed boundary layer (the clamp rows' share):
    W / (C11 eps^2 Lx / 2) = l - delta with the same delta for overlaps of 4 and 8 spacings, so the
    overlap adds no stiffness (counted twice, 8 spacings would add 36 sigma)."""
    runs = {k: _ramp(params, k) for k in (4, 8)}
    for r in runs.values():
        assert r["work"] > 0 and abs(r["residual"]) < 1e-6 * r["work"]
    delta = {k: r["length"] * (1.0 - r["work"] / r["strain_energy"]) for k, r in runs.items()}
    assert runs[8]["length"] - runs[4]["length"] > 30.0
    assert 0 < delta[8] < 20.0 and abs(delta[8] - delta[4]) < 1.0


def test_short_wave_is_absorbed_not_reflected(params):
    """lambda = 2 SPH spacings from the MD: the SPH cannot carry it; R < 20%, and energy balances."""
    r = transmission(params, 2 * params.s, "longitudinal", "md_to_sph", length=10.0)
    assert r.carried and r.R < 0.2 and r.A > 0.7 and r.T < 1e-3
    assert abs(r.R + r.T + r.A + r.B - 1.0) < 1e-3


def test_long_wave_is_transmitted(params):
    """lambda = 8 SPH spacings from the MD: R < 2%, T >= 97%, R + T + A + B = 1 to 1e-3."""
    r = transmission(params, 8 * params.s, "longitudinal", "md_to_sph")
    assert r.carried and r.R < 0.02 and r.T >= 0.97
    assert abs(r.R + r.T + r.A + r.B - 1.0) < 1e-3


def test_demo_wave_transmission_json(tmp_path, capsys):
    out = tmp_path / "w.h5"
    assert main(["demo", "wave-transmission", "--wavelengths", "2", "--json", "--out", str(out)]) == 0
    d = json.loads(capsys.readouterr().out)
    for key in ("lambda", "R_longitudinal", "R_transverse", "T_longitudinal", "T_transverse", "spacing_sph", "lattice"):
        assert key in d
    assert d["lambda"] == pytest.approx([2 * d["spacing_sph"]])
    assert d["spacing_sph"] == pytest.approx(4 * d["lattice"])
    assert all(v < 0.2 for v in d["R_longitudinal"] + d["R_transverse"])
    assert d["R_longitudinal_sph_to_md"] == [None]  # the SPH carries no wave at that frequency
    assert out.exists() and out.with_suffix(".png").exists()


@pytest.mark.parametrize("option, value", [("--spacing", "3"), ("--dr", "3.5"), ("--wavelengths", "1,8")])
def test_demo_bad_input_is_one_line_exit_2(tmp_path, capsys, option, value):
    assert main(["demo", "wave-transmission", option, value, "--out", str(tmp_path / "w.h5")]) == 2
    err = capsys.readouterr().err.strip()
    assert option.lstrip("-") in err and len(err.splitlines()) == 1
