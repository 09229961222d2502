"""The native engine against LAMMPS: one configuration, isokinetic runs, the CLI check.

References: LAMMPS ``pair_style lepton`` evaluates the exact Posch expression, so its
forces, energy and virial must equal ours to round-off; ``pair_style table`` must stay
within the analytic interpolation bound of :mod:`hybrid.lammps.md`; isokinetic runs of
the two engines must agree within their combined standard errors.
"""

import os
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("lammps")

from hybrid.core.box import Box  # noqa: E402
from hybrid.core.stats import block_average  # noqa: E402
from hybrid.eos.point import PointParams, run_native  # noqa: E402
from hybrid.lammps.md import (TABLE_INNER, TABLE_POINTS, _gather, build_lammps, lammps_compute,  # noqa: E402
                              lammps_temperature, run_isokinetic_series, start_isokinetic,
                              table_force_error, table_model)
from md import GaussianIsokinetic, MDState, Posch, Simulation, lattice_state, maxwell_velocities  # noqa: E402

DELTA = (1.0 - TABLE_INNER ** 2) / (TABLE_POINTS - 1)  # table spacing in r^2 (sigma = 1)
DF_MAX = 600.0 * DELTA ** 2 * (2 / (3 * np.sqrt(3)) + DELTA)  # max of r (t + delta) <= r t + delta


def fluid_state(dim, seed=3):
    """A dense fluid configuration: 2D, 400 atoms at rho = 1.1 after 500 native isokinetic
    steps from the lattice; 3D, 343 atoms placed at random (overlaps allowed) at rho = 1."""
    if dim == 2:
        st = lattice_state(400, 1.1, 1.0, seed=seed)
        Simulation(st, Posch(), GaussianIsokinetic(0.002)).run(500)
        return st
    rng = np.random.default_rng(seed)
    box = Box([7.0, 7.0, 7.0])
    x = rng.uniform(0.0, 7.0, size=(343, 3))
    m = np.ones(343)
    return MDState(x, maxwell_velocities(m, 3, 1.0, rng), m, box)


def pair_counts(st, r_cut=1.0):
    """Interacting partners of each atom and the number of pairs (brute force, minimum image)."""
    d = st.x[:, None, :] - st.x[None, :, :]
    d -= st.box.lengths * np.round(d / st.box.lengths)
    close = (np.sum(d * d, axis=-1) < r_cut * r_cut) & ~np.eye(st.n, dtype=bool)
    return close.sum(axis=1), int(close.sum()) // 2


@pytest.mark.parametrize("dim", [2, 3])
def test_lepton_forces_energy_virial_equal_native(dim):
    st = fluid_state(dim)
    u, f, w = Simulation(st.copy(), Posch(), GaussianIsokinetic(0.002)).compute()
    ul, fl, wl = lammps_compute(st, Posch(), "lepton")
    assert abs(ul - u) <= 1e-10 * abs(u)
    assert np.abs(fl - f).max() <= 1e-10 * np.abs(f).max()
    assert np.abs(wl - w).max() <= 1e-10 * np.abs(w).max()


def test_lepton_general_epsilon_sigma():
    st = fluid_state(2)
    st.x *= 1.3  # same configuration in sigma = 1.3 units
    st.box = Box(st.box.lengths * 1.3)
    pot = Posch(epsilon=2.5, sigma=1.3)
    u, f, w = Simulation(st.copy(), pot, GaussianIsokinetic(0.002)).compute()
    ul, fl, wl = lammps_compute(st, pot, "lepton")
    assert abs(ul - u) <= 1e-10 * abs(u)
    assert np.abs(fl - f).max() <= 1e-10 * np.abs(f).max()
    assert np.abs(wl - w).max() <= 1e-10 * np.abs(w).max()


def test_table_is_the_documented_interpolation_within_its_bound(tmp_path):
    """LAMMPS's table forces (pair_write) equal our model of its linear-in-r^2 interpolation,
    and differ from the exact Posch force by at most 600 delta^2 r (t + delta), t = 1 - r^2
    (the interpolation bound with the largest t in the bin)."""
    lmp = build_lammps(lattice_state(400, 1.0, 1.0), Posch(), "table")
    out = tmp_path / "pair.txt"
    lmp.command(f"pair_write 1 1 4001 r {TABLE_INNER} 0.9999 {out} POSCH")
    lmp.close()
    r, e, f = np.loadtxt(out, skiprows=5, usecols=(1, 2, 3)).T
    phi_model, f_model = table_model(Posch(), r)
    np.testing.assert_allclose(f, f_model, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(e, phi_model, rtol=1e-10, atol=1e-10)
    phi_exact, f_exact = Posch()(r)
    t = 1.0 - r * r
    assert np.all(np.abs(f - f_exact) <= 600.0 * DELTA ** 2 * r * (t + DELTA) * (1 + 1e-6) + 1e-12)
    assert np.all(np.abs(e - phi_exact) <= 150.0 * DELTA ** 2 * (t + DELTA) ** 2 * (1 + 1e-6) + 1e-12)
    abs_err, rel_err = table_force_error(Posch())
    assert abs_err <= DF_MAX
    assert rel_err < 3.1e-7


def test_table_configuration_within_bound():
    st = fluid_state(2)
    u, f, w = Simulation(st.copy(), Posch(), GaussianIsokinetic(0.002)).compute()
    ul, fl, wl = lammps_compute(st, Posch(), "table")
    partners, pairs = pair_counts(st)
    assert np.all(np.linalg.norm(fl - f, axis=1) <= partners * DF_MAX)
    assert abs(ul - u) <= pairs * 150.0 * DELTA ** 2 * (1 + DELTA) ** 2
    assert 0 < abs(ul - u)  # it is an approximation, not the exact expression


def test_temperature_convention_and_force_free_start():
    """A lattice at rho = 0.9 has no pair inside the cutoff: free flight to the first
    contact, then fix nvk holds K = N kT; LAMMPS's temp reads N kT/(N - 1)."""
    st = lattice_state(100, 0.9, 1.1, seed=2)
    lmp = build_lammps(st, Posch(), "lepton")
    free = start_isokinetic(lmp, st, 1000)
    assert 0 < free < 1000
    lmp.command("run 500 post no")
    k = lmp.extract_compute("ke", 0, 0)
    temp = lmp.extract_compute("thermo_temp", 0, 0)
    pe = lmp.extract_compute("thermo_pe", 0, 0)
    x = _gather(lmp, "x", 2)
    lmp.close()
    assert k == pytest.approx(st.kinetic_energy(), rel=1e-12)
    assert temp == pytest.approx(lammps_temperature(1.1, 100), rel=1e-12)
    assert temp == pytest.approx(100 * 1.1 / 99, rel=1e-12)
    # the energy LAMMPS reports is the native engine's at LAMMPS's positions (was: pe > 0)
    native = Simulation(MDState(st.box.wrap(x), st.v, st.m, st.box), Posch(), GaussianIsokinetic(0.002))
    assert pe == pytest.approx(native.compute()[0], rel=1e-10) and pe > 1.0


def test_isokinetic_run_agrees_with_native():
    p = PointParams(rho=1.0, kT=1.0, n=200, steps=10_000, equil=1_000, seed=4)
    P, E, PE = run_isokinetic_series(p)
    assert len(P) == p.steps // p.sample_every
    k = p.n * (E - PE)
    assert np.abs(k / (p.n * p.kT) - 1).max() < 1e-12  # K = N kT held by fix nvk
    P2, E2, _ = run_native(PointParams(rho=1.0, kT=1.0, n=200, steps=10_000, equil=1_000, seed=5))
    # measured SEs 0.024, 0.023 (P) and 0.0034, 0.0033 (E/N); bounded at 0.7% of P and 0.35%
    # of E/N so that the comparison resolves a 2.8% (P) or 1.4% (E) disagreement
    for a, b, se_max in ((P, P2, 0.035), (E, E2, 0.005)):
        ea, eb = block_average(a), block_average(b)
        assert max(ea.err, eb.err) < se_max, (ea, eb)
        assert abs(ea.mean - eb.mean) < 4 * np.hypot(ea.err, eb.err)


def test_library_loads_in_clean_environment():
    code = ("from hybrid.lammps import new_lammps, lammps_version\n"
            "lmp = new_lammps(); lmp.command('units lj'); lmp.close(); print(lammps_version())")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={},
                       cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("LAMMPS ")


def test_missing_mpi_library_message():
    code = ("from pathlib import Path\nimport hybrid.lammps as h\n"
            "h._mpi_candidates = lambda: [Path('/nonexistent/lib/libmpi.so.12')]\n"
            "h.MPI_LIBRARY = 'libmpi-nonexistent.so.12'\nh.new_lammps()")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env={})
    assert r.returncode != 0
    assert "not found in /nonexistent/lib" in r.stderr
    assert "pip install 'hybrid-sph-md[lammps]'" in r.stderr


def test_bad_arguments():
    st = lattice_state(100, 1.0, 1.0)
    with pytest.raises(ValueError, match="^style:"):
        build_lammps(st, Posch(), "spline")
    r = np.linspace(0.05, 1.0, 50)
    from md.potentials import Tabulated
    tab = Tabulated(r, *Posch()(r))
    with pytest.raises(ValueError, match="^style: 'lepton' needs the Posch potential"):
        lammps_compute(st, tab, "lepton")


def hybrid(*args):
    return subprocess.run([sys.executable, "-m", "hybrid.cli", *args], capture_output=True, text=True)


def test_cli_validate_lammps():
    r = hybrid("validate", "lammps", "--n", "100", "--steps", "2000", "--equil", "200",
               "--points", "1,1", "0.95,1.05")
    assert r.returncode == 0, r.stdout + r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("native engine vs LAMMPS")
    assert sum(1 for s in lines if s.strip().startswith(("P ", "1.000", "0.950"))) >= 2
    assert lines[-1].startswith("largest |difference|") and "PASS" in lines[-1]


@pytest.mark.parametrize("args, name", [(["--points", "0,1"], "rho"), (["--n", "8"], "n"),
                                        (["--dt", "-1"], "dt")])
def test_cli_validate_bad_input(args, name):
    r = hybrid("validate", "lammps", *args)
    assert r.returncode == 2
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"hybrid: error: {name}:"), r.stderr
