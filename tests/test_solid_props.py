"""Material data of the 2D triangular crystal (``hybrid solid props``, issue 11 part 2).

References: analytic nearest-neighbour lattice results, finite differences of an
independent lattice-vector energy sum, strain-stress finite differences of canonical runs,
the Rayleigh equation's known roots, and LAMMPS.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from md.elastic import (configuration_sums, curvature_kernel, lattice_sums, strain_stress,
                        zero_pressure_density)
from md.potentials import HOLIAN_LJ, LJ, POSCH, HolianLJ, LennardJones, Posch, make_potential

ROOT = Path(__file__).resolve().parents[1]
A_NN = 2.0 ** (1.0 / 6.0)
#: k = phi''(2^(1/6)) of Lennard-Jones: 4 (156 / 2^(14/6) - 42 / 2^(8/6)) = 36 2^(2/3)
K_NN = 36.0 * 2.0 ** (2.0 / 3.0)


def cli(*args, timeout=600):
    env = dict(os.environ, PYTHONPATH=str(ROOT), NUMBA_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", "hybrid.cli", *args], capture_output=True,
                          text=True, env=env, timeout=timeout, cwd=ROOT)


@pytest.mark.parametrize("pot", [Posch(), LennardJones(r_cut=2.5), HolianLJ()], ids=lambda p: p.name)
def test_curvature_kernel_is_the_second_derivative(pot):
    """kappa = (phi'' - phi'/r)/r^2 against central differences of the force F = -phi'."""
    r = np.linspace(0.85, pot.r_cut * 0.995, 57)
    h = 1e-6
    f = lambda q: pot(q)[1]
    phi2 = -(f(r + h) - f(r - h)) / (2 * h)
    expected = (phi2 + f(r) / r) / r ** 2
    got = np.array([curvature_kernel(pot.kind, q * q, pot.params) for q in r])
    np.testing.assert_allclose(got, expected, rtol=1e-6, atol=1e-6)
    assert curvature_kernel(pot.kind, (pot.r_cut * 1.001) ** 2, pot.params) == 0.0


def test_spline_lattice_constant_is_the_lj_minimum():
    """Only nearest neighbours interact and r_s > 2^(1/6): P = 0 exactly at a = 2^(1/6) sigma."""
    rho = zero_pressure_density(HolianLJ())
    a = np.sqrt(2 / (np.sqrt(3) * rho))
    assert abs(a - A_NN) < 1e-12
    assert abs(rho - 2 / (np.sqrt(3) * A_NN ** 2)) < 1e-12


def test_spline_constants_nearest_neighbour_formulas():
    """Triangular lattice, central nn springs k at zero force: C11 = 3 C12 = 3 C66 = (3 sqrt 3/4) k.

    Sum over the 6 neighbours: sum n_x^4 = 9/4, sum n_x^2 n_y^2 = 3/4, area per atom
    sqrt(3) a^2/2, so C11 = k a^2 (9/4)/(sqrt(3) a^2) = 3 sqrt(3) k/4 and C12 = C66 = sqrt(3) k/4.
    """
    rho = 2 / (np.sqrt(3) * A_NN ** 2)
    lat = lattice_sums(HolianLJ(), rho)
    c11, c12, c66, c22 = lat["B"]
    assert abs(lat["e"] + 3.0) < 1e-12  # three bonds of -eps per atom
    np.testing.assert_allclose([c11, c22], 3 * np.sqrt(3) / 4 * K_NN, rtol=1e-12)
    np.testing.assert_allclose([c12, c66], np.sqrt(3) / 4 * K_NN, rtol=1e-12)


def _lattice_energy(pot, a, F):
    """Energy per reference area of the triangular lattice under deformation gradient F,
    summed over lattice vectors (independent of the neighbour lists and Born kernel)."""
    i, j = np.meshgrid(np.arange(-8, 9), np.arange(-8, 9))
    R = a * np.column_stack([(i + 0.5 * j).ravel(), (np.sqrt(3) / 2 * j).ravel()])
    R = R[np.hypot(R[:, 0], R[:, 1]) > 0]
    r = np.hypot(*(R @ np.asarray(F).T).T)
    r = r[r < pot.r_cut]
    return 0.5 * pot(r)[0].sum() / (np.sqrt(3) / 2 * a * a)


def test_lj_lattice_sums_against_strain_energy_differences():
    """Plain LJ (several shells inside r_c): the zero-pressure a is the energy minimum, and
    C11, C12, C66 are second derivatives of the energy density in strain (at zero stress)."""
    from scipy.optimize import minimize_scalar

    pot = LennardJones(r_cut=2.5)
    rho = zero_pressure_density(pot)
    a = np.sqrt(2 / (np.sqrt(3) * rho))
    e_atom = lambda s: _lattice_energy(pot, s, np.eye(2)) * np.sqrt(3) / 2 * s * s
    a_min = minimize_scalar(e_atom, bounds=(1.05, 1.2), method="bounded",
                            options={"xatol": 1e-10}).x
    assert abs(a - a_min) < 1e-6
    h = 1e-4
    E = lambda exx=0.0, eyy=0.0, g=0.0: _lattice_energy(pot, a, [[1 + exx, g], [0, 1 + eyy]])
    e0 = E()
    c11 = (E(exx=h) - 2 * e0 + E(exx=-h)) / h ** 2
    c66 = (E(g=h) - 2 * e0 + E(g=-h)) / h ** 2
    c12 = (E(h, h) - E(h, -h) - E(-h, h) + E(-h, -h)) / (4 * h * h)
    lat = lattice_sums(pot, rho)
    np.testing.assert_allclose(lat["B"][:3], [c11, c12, c66], rtol=2e-5)
    # Cauchy relation (central forces, zero pressure) and isotropy of the triangular lattice
    assert abs(lat["B"][1] - lat["B"][2]) < 1e-10
    assert abs(lat["B"][2] - 0.5 * (lat["B"][0] - lat["B"][1])) < 1e-10


def test_rayleigh_root():
    """c_t^2/c_l^2 = 1/3 (the Cauchy triangular crystal, as the 3D Poisson solid): xi^2 = 2 - 2/sqrt(3);
    c_t/c_l -> 0 (incompressible): xi^6 - 8 xi^4 + 24 xi^2 - 16 = 0, xi = 0.955313."""
    from hybrid.solid import rayleigh_ratio

    assert abs(rayleigh_ratio(np.sqrt(1 / 3)) - np.sqrt(2 - 2 / np.sqrt(3))) < 1e-12
    roots = np.roots([1, -8, 24, -16])
    x2 = min(r.real for r in roots if abs(r.imag) < 1e-12 and 0 < r.real < 1)
    assert abs(rayleigh_ratio(0.0) - np.sqrt(x2)) < 1e-12
    for k in (0.2, 0.5, 0.65):
        xi = rayleigh_ratio(k)
        assert 0.87 < xi < 0.96
        assert abs((2 - xi ** 2) ** 2 - 4 * np.sqrt(1 - xi ** 2) * np.sqrt(1 - xi ** 2 * k ** 2)) < 1e-12


def test_spline_surface_energy_is_broken_bonds():
    """kT = 0: a close-packed surface atom loses 2 bonds of -eps: gamma = eps/a (no relaxation:
    every remaining bond sits at the minimum, so the forces vanish)."""
    from hybrid.solid import SolidParams, compute_props, griffith_strain

    res = compute_props(SolidParams(potential="holian-lj", kT=0.0, n=100))
    assert abs(res["gamma"] - 1 / A_NN) < 1e-10
    assert res["G_c"] == 2 * res["gamma"]
    assert abs(res["eps_G"] - np.sqrt(4 / A_NN / (res["C11"] * 100))) < 1e-14
    assert griffith_strain(res["gamma"], res["C11"], 25) == pytest.approx(2 * res["eps_G"], rel=1e-12)
    assert abs(res["c_R_over_c_t"] - np.sqrt(2 - 2 / np.sqrt(3))) < 1e-10
    # kT = 0: rho dP/drho of the cold curve = (C11 + C12)/2 (the fit of the lattice energy)
    assert abs(res["K_S_rel_diff"]) < 1e-6


def test_lj_surface_relaxes_below_unrelaxed():
    from hybrid.solid import SolidParams, compute_props, slab

    pot = LennardJones(r_cut=2.5)
    res = compute_props(SolidParams(potential="lj", kT=0.0, n=100))
    x, box, xs, sbox = slab(100, res["rho"], 6.0)
    unrelaxed = (configuration_sums(xs, sbox, pot)[0] - configuration_sums(x, box, pot)[0]) / (2 * box.lengths[0])
    assert 0.95 * unrelaxed < res["gamma"] < unrelaxed


def test_fluctuation_constants_match_strain_stress_at_kT_001():
    """Stress-fluctuation C11, C12 (isothermal, NVT) = fourth-order strain-stress differences of
    independent NVT runs, within 3 combined standard errors; fluctuation C66 = (C11 - C12)/2 of
    the differences and of the fluctuations (isotropy)."""
    from hybrid.core.stats import block_average
    from md.elastic import sample_nvt, stress_strain_moduli
    from md.state import lattice_state

    pot, kT, n = HolianLJ(), 0.01, 100
    rho = 0.91483  # zero pressure at kT = 0.01 (hybrid solid props)
    st = lattice_state(n, rho, kT, seed=3, jitter=0.0)
    r = sample_nvt(st, pot, kT, 20_000, seed=4)
    ser = stress_strain_moduli(r["born"], r["W"], st.box.volume, n, kT)["series"]
    fl = [block_average(ser[:, k]) for k in range(4)]
    fd = strain_stress(pot, rho, kT, n, steps=20_000, seed=5)
    for k, key in ((0, "B11"), (1, "B21"), (1, "B12"), (3, "B22")):
        z = (fl[k].mean - fd[key]) / np.hypot(fl[k].err, fd[key + "_err"])
        assert abs(z) < 3, (key, fl[k], fd[key], fd[key + "_err"])
    # C66 needs a shear, which an axis-aligned box cannot apply; by isotropy it equals
    # (C11 - C12)/2 of the finite differences
    c66_fd = 0.25 * (fd["B11"] + fd["B22"] - fd["B12"] - fd["B21"])
    c66_fd_err = 0.25 * np.sqrt(sum(fd[k + "_err"] ** 2 for k in ("B11", "B22", "B12", "B21")))
    assert abs(fl[2].mean - c66_fd) < 3 * np.hypot(fl[2].err, c66_fd_err)
    c11 = 0.5 * (fl[0].mean + fl[3].mean)
    iso = fl[2].mean - 0.5 * (c11 - fl[1].mean)
    assert abs(iso) < 3 * np.sqrt(fl[2].err ** 2 + 0.25 * (fl[0].err ** 2 + fl[1].err ** 2))
    # the thermal crystal is softer than the cold one (74.235) by more than its error
    assert c11 < 74.235 - 5 * fl[0].err


def test_props_kT_001_eos_and_zero_pressure():
    """kT = 0.01 on a small crystal: P(rho_0) = 0 within errors in the independent fluctuation run,
    and the Mie-Grueneisen EOS's rho dP/drho at constant entropy = (C11_S + C12_S)/2 within 1%."""
    from hybrid.solid import SolidParams, compute_props

    res = compute_props(SolidParams(potential="holian-lj", kT=0.01, n=100, steps=10_000, equil=2000))
    dp_drho = res["K_S_eos"] / res["rho"]  # (dP/drho)_T differs by 1%: fine for an error bar
    assert abs(res["P"]) < 3 * np.hypot(res["P_err"], dp_drho * res["rho_eos_err"])
    assert abs(res["rho"] - res["rho_eos"]) < 3 * np.hypot(res["rho_err"], res["rho_eos_err"])
    assert abs(res["K_S_rel_diff"]) < 0.01
    assert res["rho"] < 2 / (np.sqrt(3) * A_NN ** 2)  # thermal expansion
    eos = res["eos"]
    lo, hi = eos.rho_range
    assert lo <= 0.93 * res["rho"] and hi >= 1.03 * res["rho"]


def test_mie_grueneisen_sound_speed_is_isentropic_derivative():
    """c^2 = dP/drho along de = P/rho^2 drho (an adiabat), by finite differences."""
    from sph.eos import MieGruneisen

    eos = MieGruneisen(0.9, [-3.0, 0.1, 25.0, -30.0], [4.9, -3.0], 1.98)
    rho, e = 0.88, -2.95
    h = 1e-5
    P = lambda r, en: float(eos.pressure(r, en))
    p0 = P(rho, e)
    dp = (P(rho + h, e + p0 / rho ** 2 * h) - P(rho - h, e - p0 / rho ** 2 * h)) / (2 * h)
    assert float(eos.sound_speed(rho, e)) ** 2 == pytest.approx(dp, rel=1e-6)
    assert float(eos.temperature(rho, eos.energy(rho, 0.05))) == pytest.approx(0.05, rel=1e-12)


def test_cli_json_hdf5_round_trip_and_show(tmp_path):
    from hybrid.solid import JSON_KEYS, load

    out = tmp_path / "solid.h5"
    r = cli("solid", "props", "--potential", "holian-lj", "--kT", "0", "--n", "100", "--json",
            "--out", str(out))
    assert r.returncode == 0, r.stderr
    obj = json.loads(r.stdout)
    assert list(obj)[:len(JSON_KEYS)] == list(JSON_KEYS)
    assert obj["C11"] == pytest.approx(3 * np.sqrt(3) / 4 * K_NN, rel=1e-12)
    eos, mod = load(out)
    assert mod["C11"] == obj["C11"] and mod["rho"] == obj["rho"]
    assert float(eos.pressure(obj["rho"], eos.energy(obj["rho"], 0.0))) == pytest.approx(0.0, abs=1e-8)
    from hybrid.core.kernels import WeightFunction
    from sph.system import SPHParams

    assert SPHParams(kernel=WeightFunction("lucy", 2.5, 2), eos=eos).eos is eos  # SPH takes it
    s = cli("solid", "show", str(out), "--json")
    assert s.returncode == 0 and json.loads(s.stdout) == obj
    s = cli("solid", "show", str(out))
    assert "C11 = 74.2354" in s.stdout and "git" in s.stdout


@pytest.mark.parametrize("args, name", [
    (["--potential", "posch"], "potential"), (["--kT", "-0.1"], "kT"), (["--n", "7"], "n"),
    (["--potential", "holian-lj", "--r-cut", "2.0"], "r-cut"), (["--dt", "0"], "dt"),
    (["--height", "-1"], "height")])
def test_bad_input_exits_2(args, name):
    r = cli("solid", "props", *args, timeout=120)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"hybrid: error: {name}:"), r.stderr


def test_lammps_constants_and_surface_energy():
    """LAMMPS (lepton, fix langevin, compute born/matrix numdiff) at kT = 0.01, N = 100:
    C11, C12, C66 and gamma within 3 combined standard errors of the native values."""
    import lammps  # noqa: F401  (a required test dependency: no skip)

    from hybrid.lammps.solid import lammps_solid
    from hybrid.solid import SolidParams, compute_props

    p = SolidParams(potential="holian-lj", kT=0.01, n=100, steps=4000, equil=1000)
    ours = compute_props(p)
    theirs = lammps_solid(ours, p)
    for key in ("C11", "C12", "C66", "gamma"):
        z = (ours[key] - theirs[key]) / np.hypot(ours[key + "_err"], theirs[key + "_err"])
        assert abs(z) < 3, (key, ours[key], theirs[key])


def test_impulsive_cutoff_term_matches_strain_energy_of_a_pair_ensemble():
    """Truncated-shifted LJ: the force jump at r_c adds F(r_c^-) delta(r - r_c) to phi''.  For pairs
    spread uniformly across r_c, the Born sum with the window term equals the second strain
    derivative of their total energy (finite differences of phi itself); without it, it does not."""
    from hybrid.core.box import Box

    pot = LennardJones(r_cut=2.5)
    r = np.linspace(2.4, 2.6, 20_001)
    E = lambda eta: pot(r * np.sqrt(1 + 2 * eta))[0].sum()
    h = 2e-3
    d2 = (E(h) - 2 * E(0.0) + E(-h)) / h ** 2
    k = np.arange(r.size)
    x = np.zeros((2 * r.size, 2))
    x[0::2, 0], x[1::2, 0] = 1.0, 1.0 + r
    x[0::2, 1] = x[1::2, 1] = 5.0 + 8.0 * k
    box = Box([10.0, 8.0 * r.size + 10.0], periodic=[False, False])
    with_jump = configuration_sums(x, box, pot, window=0.05)[2][0, 0, 0, 0]
    smooth = configuration_sums(x, box, pot)[2][0, 0, 0, 0]
    assert with_jump == pytest.approx(d2, rel=2e-3)
    assert abs(smooth - d2) > 0.5 * abs(d2)
