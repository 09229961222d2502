"""``hybrid demo crack`` (hybrid.crack) on a tiny strip: bad input, the seed-crack exclusion,
the tip tracker on a constructed crack, the energy ledger (residual and integrator row),
initiation against Griffith."""

import json

import ase.io
import h5py
import numpy as np
import pytest

from hybrid.cli import main
from hybrid.crack import ADVANCE, CrackParams, build_strip, coordination, crack_tip, material, run_seed

TINY = dict(height=20.0, length=60.0, crack_length=20.0, seeds=1)
A = 2 ** (1 / 6)  # kT = 0 lattice constant of holian-lj (hybrid solid props)
#: The strip at rest (test_strip_on_the_run_kT_lattice_starts_unstressed): thermalisation and time
#: sampled after it; the bound in standard errors.
REST_THERM, REST_TIME, REST_SE = 5.0, 40.0, 2.0


@pytest.mark.parametrize("args, name", [
    (["--strain-rate=-1e-4"], "strain-rate"),
    (["--length", "60", "--crack-length", "60"], "crack-length"),
    (["--height", "10"], "height"),
    (["--potential", "posch"], "potential"),
    (["--potential", "nosuch"], "potential"),
    (["--seeds", "0"], "seeds"),
    (["--solid", "/nonexistent.h5"], "solid"),
])
def test_bad_input_one_line_exit_2(args, name, capsys):
    assert main(["demo", "crack", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"hybrid: error: {name}:")


def test_solid_file_of_another_kT_is_refused(solid_kT001, capsys):
    path, _ = solid_kT001
    assert main(["demo", "crack", *map(str, ("--height", 20, "--length", 60, "--crack-length", 20)),
                 "--kT", "0.02", "--solid", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"hybrid: error: solid: {path} holds holian-lj at kT = 0.01, the run is holian-lj at kT = 0.02"]


def test_seed_crack_cuts_only_pairs_across_it():
    """The energy of the strip with the seed crack is that of the perfect strip less the
    pairs across the crack, counted independently by brute force."""
    from md.integrators import VelocityVerlet
    from md.potentials import make_potential
    from md.simulation import Simulation
    from md.state import MDState

    p = CrackParams(**TINY)
    s = build_strip(p, A)
    pot = make_potential("holian-lj")
    st = MDState(s.x.copy(), np.zeros_like(s.x), np.ones(len(s.x)), s.box)
    u_cut = Simulation(st, pot, VelocityVerlet(0.005), crack=s.side).compute()[0]
    u_full = Simulation(st, pot, VelocityVerlet(0.005)).compute()[0]
    i, j = np.triu_indices(len(s.x), 1)
    across = s.side[i].astype(int) * s.side[j] < 0
    r = np.linalg.norm(s.x[i[across]] - s.x[j[across]], axis=1)
    assert across.sum() > 0
    assert u_full - u_cut == pytest.approx(pot(r)[0].sum(), rel=1e-12)


def test_tip_tracker_on_constructed_crack():
    """Seed tip at rest; a crack opened by hand to a known x is found within one spacing."""
    p = CrackParams(**TINY)
    s = build_strip(p, A)
    tip, ty = crack_tip(s.x, s)
    assert abs(tip - s.seed_tip) < A and abs(ty - s.y_mid) < A
    for x_t in (35.0, 50.0):
        x = s.x.copy()
        upper = (x[:, 1] > s.y_mid) & (x[:, 0] < s.x_left + x_t)
        x[upper, 1] += 1.0  # the rows facing each other are 1.97 apart there: bonds broken
        tip, ty = crack_tip(x, s)
        assert abs(tip - (s.x_left + x_t)) < A
        assert abs(ty - s.y_mid) < 2 * A
    assert coordination(s.x, s.side).max() == 6


@pytest.fixture(scope="module")
def tiny_strip():
    p = CrackParams(**TINY)
    return p, build_strip(p, material(p)["a"])


def test_ledger_closes_to_round_off_with_the_integrator_error_booked_apart(tiny_strip):
    """W = dK + dU + Q + delta_int, with delta_int measured on its own from the forces' work
    along the discrete path and the kinetic offset (md.loading): what is left is round-off
    (below 1e-6 of W; it was Verlet's 1e-4 before that row), with the bath on and at kT = 0;
    at kT = 0 (deterministic) delta_int falls as dt^2 (halving dt divides it by about 4)."""
    p, s = tiny_strip
    kw = dict(TINY, strain_rate=1e-3, max_strain=0.02)
    r = run_seed(CrackParams(**kw, dt=0.005), s, 0)
    assert r["heat"][-1] != 0 and r["work"][-1] > 0
    assert r["ledger_rel"] < 1e-6 < r["integrator_rel"]
    rel = []
    for dt in (0.004, 0.002):
        r = run_seed(CrackParams(**kw, kT=0.0, dt=dt), s, 0)
        assert r["ledger_rel"] < 1e-6
        rel.append(r["integrator_rel"])
    assert 2.5 < rel[0] / rel[1] < 6.0


def test_strip_on_the_run_kT_lattice_starts_unstressed(solid_kT001):
    """At kT = 0.01 the strip laid on the run's-kT lattice (hybrid.crack.lattice: the --solid file's
    zero-pressure lattice constant, 0.09% above the kT = 0 one) carries no grip stress at rest, grip
    strain 0: the mean (block averages of the grip stress, seed 0) within REST_SE standard errors of 0.
    Measured so: 0.011 +- 0.012, 0.9 SE (on the kT = 0 lattice -0.045 +- 0.012, -3.8 SE: compressed
    between its grips; 60 time units after 10 of thermalisation: 0.0089 +- 0.0098 against -0.0464 +- 0.0098)."""
    from hybrid.crack import crystal, lattice, rest_stress

    p = CrackParams(**TINY, solid=str(solid_kT001[0]), therm_time=REST_THERM)
    a = lattice(crystal(p)[0])
    assert a == solid_kT001[1]["a"] and 1.0005 < a / A < 1.0015
    hot = rest_stress(p, build_strip(p, a), 0, REST_TIME)
    assert abs(hot["mean"]) < REST_SE * hot["err"], hot


def test_lammps_integrator_row_is_the_native_one(tiny_strip, monkeypatch):
    """--engine lammps books the ledger inside LAMMPS's steps: with the exact (lepton) pair
    style its integrator row at kT = 0 is the native one (the same dynamics, an independent
    integration), its residual round-off.  (The runs' ``pair_style table`` adds its own
    interpolation error to that row, about 2e-4 of W, whatever dt.)"""
    import hybrid.lammps.md
    from hybrid.crack import run_seed_lammps

    p0, s = tiny_strip
    p = CrackParams(**TINY, strain_rate=1e-3, max_strain=0.005, kT=0.0, dt=0.004)
    nat = run_seed(p, s, 0)
    monkeypatch.setattr(hybrid.lammps.md, "RUN_STYLE", "exact")
    lam = run_seed_lammps(p, s, 0)
    assert lam["ledger_rel"] < 1e-6
    assert lam["integrator_rel"] == pytest.approx(nat["integrator_rel"], rel=1e-3)


def test_initiation_above_griffith_and_json(tmp_path, capsys, solid_kT001):
    """The bracket at a small size, decided by a hold: the ramp (1.5e-3) stopped at grip strain 0.057,
    within 1% above the kT = 0 trapping bound eps_+ (here its --qs-tol bracket's upper end, 0.0567;
    bisected to 1e-4 it is 0.05657), and held: the crack initiates thermally during the hold in
    both seeds, so the initiation strain at kT = 0.01 is at most 1.01 eps_+ whatever the rate, and
    it lies above eps_G (Griffith's lower bound), below 2 eps_G (held 0.6% below eps_+ it stayed
    trapped for 100 time units in 4 seeds, README).  eps_+ above eps_G, its bracket bisected to
    --qs-tol.  eps_G and c_R from the --solid file's kT = 0.01 constants, not the kT = 0 ones.
    JSON keys, HDF5 layout, extxyz; the demo's bracket report."""
    from hybrid.commands.demo import bracket_report
    from hybrid.solid import griffith_strain

    out = tmp_path / "c.h5"
    path, sol = solid_kT001
    rc = main(["demo", "crack", "--height", "20", "--length", "60", "--crack-length", "20",
               "--seeds", "2", "--strain-rate", "1.5e-3", "--therm-time", "5", "--quasistatic", "--qs-step", "0.005",
               "--qs-tol", "0.002", "--hold-at", "0.0569", "--hold-time", "100", "--solid", str(path), "--json",
               "--out", str(out)])
    assert rc == 0
    res = json.loads(capsys.readouterr().out)
    assert set(res) == {"eps_init", "eps_init_err", "eps_griffith", "eps_plus", "v_tip_over_cR",
                        "v_tip_over_cR_err", "engine", "seeds"}
    assert res["engine"] == "native" and res["seeds"] == 2
    assert res["eps_griffith"] == pytest.approx(griffith_strain(sol["gamma"], sol["C11"], 20.0), rel=1e-12)
    assert abs(res["eps_griffith"] / material(CrackParams(**TINY))["eps_G"] - 1) > 1e-3  # not the kT = 0 one
    assert res["eps_griffith"] < res["eps_init"] < 2 * res["eps_griffith"]
    assert res["eps_griffith"] < res["eps_plus"]
    assert 0 < res["v_tip_over_cR"] < 1
    with h5py.File(out) as f:
        assert f.attrs["layout"] == "hybrid-crack/1" and "git_revision" in f.attrs
        assert f["seed_1/tip_x"].shape == f["seed_1/strain"].shape
        summary = json.loads(f.attrs["summary"])
        assert summary["c_R"] == sol["c_R"] and "kT = 0.01" in summary["eps_griffith_source"]
        assert summary["a"] == sol["a"]
        held = summary["strain_held"]
        assert res["eps_griffith"] < held <= 1.01 * res["eps_plus"] and summary["init_in_hold"] == [True, True]
        assert res["eps_init"] == pytest.approx(held, abs=1e-12)
        report = bracket_report(summary, CrackParams(**TINY, strain_rate=1.5e-3, hold_at=0.0569, hold_time=100.0))
        assert report[0].startswith("eps_G <= eps_init (any rate: a ramp only delays initiation): yes")
        assert "the crack initiated during the hold in 2 of 2 seeds" in report[1]
        q = f["quasistatic"]  # the bracket bisected to --qs-tol: trapped at its lower end, advanced at its upper
        lo, hi = q.attrs["eps_plus_lower"], q.attrs["eps_plus"]
        assert 0 < hi - lo <= 0.002 + 1e-12 and hi == res["eps_plus"]
        tips = dict(zip(q["strain"][()], q["tip_x"][()]))
        assert tips[hi] > tips[lo] + A / 2 and tips[lo] < q["tip_x"][0] + A
    frames = ase.io.read(str(out.with_suffix(".xyz")), index=":")
    assert len(frames) == 2 and "coordination" in frames[0].arrays
    assert out.with_suffix(".png").stat().st_size > 0


@pytest.mark.parametrize("engine", ["native", "lammps"])
def test_hold_at_stops_the_grips(tiny_strip, engine):
    """--hold-at (both engines): the grip strain stops there (to one sample's increment) and
    stays; below eps_G the seed crack does not grow."""
    from hybrid.crack import run_seed_lammps

    p0, s = tiny_strip
    p = CrackParams(**TINY, strain_rate=1e-3, hold_at=0.02, hold_time=10.0, engine=engine)
    r = (run_seed if engine == "native" else run_seed_lammps)(p, s, 0)
    held = r["t"] > r["t"][np.argmax(r["strain"] >= 0.02)]
    assert held.sum() >= 9
    assert np.allclose(r["strain"][held], r["strain"][held][0], atol=1e-9)
    assert abs(r["strain"][held][0] - 0.02) <= 1e-3 + 1e-9
    assert np.nanmax(r["tip_x"]) < r["tip0"] + ADVANCE
    assert r["ledger_rel"] < 1e-6  # the stop's change of K booked as work; LAMMPS's steps as the native ones


def test_lammps_seed_crack_exclusion_matches_native():
    """LAMMPS with ``neigh_modify exclude group lower upper`` (as --engine lammps sets it up)
    gives the native energy and forces of the cracked strip, strained so that pairs act."""
    from hybrid.crack import _ids
    from hybrid.lammps.md import _gather, build_lammps
    from md.integrators import VelocityVerlet
    from md.potentials import make_potential
    from md.simulation import Simulation
    from md.state import MDState

    p = CrackParams(**TINY)
    s = build_strip(p, A)
    x = s.x.copy()
    x[:, 1] = s.y_mid + 1.02 * (x[:, 1] - s.y_mid) + 0.01 * np.sin(x[:, 0])
    pot = make_potential("holian-lj")
    st = MDState(x, np.zeros_like(x), np.ones(len(x)), s.box)
    u, f, _ = Simulation(st, pot, VelocityVerlet(0.005), crack=s.side).compute()
    lmp = build_lammps(st, pot, "exact", dt=0.005)
    try:
        for name, mask in (("lower", s.side < 0), ("upper", s.side > 0)):
            for chunk in _ids(mask):
                lmp.command(f"group {name} id {chunk}")
        lmp.commands_list(["neigh_modify exclude group lower upper", "run 0 post no"])
        u_l = lmp.get_thermo("pe") * len(x)
        f_l = _gather(lmp, "f", 2)
    finally:
        lmp.close()
    assert u_l == pytest.approx(u, rel=1e-10)
    assert np.abs(f_l - f).max() < 1e-9 * np.abs(f).max()


def test_lammps_seed_resumes_statistically(tiny_strip):
    """``--engine lammps``: a seed's loading resumed half-way from the state a checkpoint saves
    (a new LAMMPS instance; the bath on a new stream, README "Beyond one machine") keeps the
    rows before the resume bit for bit and the grips' time and strain after it; its ledger
    W = dK + dU + Q + delta_int closes across the resume to round-off (bound 1e-6 of W, the
    books carried over), the integrator's row stays below the native bound 2e-4 of W
    (table pair style, about 1.5e-4), and the grips' work, which the new noise
    changes by its thermal part only, ends within 1% of the uninterrupted run's (measured
    0.08%; the work carried over wrongly, or the strip's state, would show as a jump)."""
    import copy

    from hybrid.crack import run_seed_lammps

    p = CrackParams(**TINY, strain_rate=1e-3, max_strain=0.02, engine="lammps")
    kept = []
    ref = run_seed_lammps(p, tiny_strip[1], 0, at_boundary=lambda capture, step: kept.append(copy.deepcopy(capture())))
    state = kept[len(kept) // 2]
    res = run_seed_lammps(p, tiny_strip[1], 0, resume=state)
    n = len(state["rows"]["t"])
    assert 0 < n < len(ref["t"]) == len(res["t"])
    for key in ("t", "strain", "work", "heat", "U", "K", "delta_int", "residual"):
        np.testing.assert_array_equal(res[key][:n], ref[key][:n], err_msg=key)
    np.testing.assert_allclose(res["strain"], ref["strain"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(res["t"], ref["t"], rtol=1e-12)
    assert np.abs(res["residual"]).max() < 1e-6 * np.abs(res["work"]).max()
    assert np.abs(res["delta_int"]).max() < 2e-4 * np.abs(res["work"]).max()
    assert res["work"][-1] == pytest.approx(ref["work"][-1], rel=1e-2)


def test_quasistatic_grips_move_rigidly_as_the_dynamic_grips():
    """--quasistatic's strain is the dynamic run's: each grip translated rigidly (its rows'
    spacing kept, x untouched), the gap of the grips' centroids (1 + eps) times the built one;
    the free atoms stretched affinely between the grips' inner rows, so that none crosses them."""
    from hybrid.crack import _gap, pulled

    s = build_strip(CrackParams(**TINY), A)
    y = pulled(s, s.x, 0.05)
    for grip in (s.top, s.bottom):
        d = y[grip] - s.x[grip]
        assert np.ptp(d[:, 1]) < 1e-12 and np.abs(d[:, 0]).max() == 0
    assert _gap(y, s) / _gap(s.x, s) - 1 == pytest.approx(0.05, rel=1e-12)
    free = ~(s.top | s.bottom)
    assert y[free, 1].max() < y[s.top, 1].min() and y[free, 1].min() > y[s.bottom, 1].max()
    np.testing.assert_allclose(pulled(s, pulled(s, s.x, 0.02), 0.05, 0.02), y, rtol=0, atol=1e-12)


def test_first_advance_is_the_last_crossing_of_one_spacing_before_initiation():
    """eps_advance: the strain interpolated to the tip's last crossing of tip0 + a before the
    5-sigma crossing (a flicker ahead that falls back is not the advance), on a made-up history."""
    from hybrid.crack import analyse

    s = build_strip(CrackParams(**TINY), A)
    tip0 = 10.0
    tip = tip0 + np.array([0.0, 0.6, 1.3, 0.6, 0.6, 0.9, 1.5, 3.0, 6.0, 9.0, 12.0, 15.0, 18.0, 21.0])
    t = np.arange(tip.size, dtype=float)
    z = np.zeros_like(t)
    run = {"t": t, "strain": 1e-3 * t, "tip_x": tip, "tip_y": np.full_like(t, s.y_mid), "work": t,
           "residual": z, "delta_int": z}
    got = analyse(run, tip0, s)
    assert got["eps_advance"] == pytest.approx(1e-3 * (5 + (A - 0.9) / 0.6), rel=1e-12)
    assert got["eps_init"] == pytest.approx(1e-3 * (7 + 2 / 3), rel=1e-12)


def test_release_rate_books_the_surface_energy_of_the_cut():
    """The strip's kT = 0 energy against crack length (release_rate) at small strains (linear
    elasticity): the cost per length of the cut, 2 gamma, is the relaxed slab's surface energy
    (hybrid.solid, an independent calculation) to 1% (measured 0.06%), and the energy released
    per length, k eps^2, is below the long strip's C11 h_eff / 2 with the rigid grips'
    h_eff = g0^2 / h_inner (the tiny strip's crack is as long as the strip is high; measured
    0.91), above 0.8 of it (the grips strained with the strip, as --quasistatic once did: 0.6)."""
    from hybrid.crack import _gap, release_rate

    p = CrackParams(**TINY)
    mat = material(p)
    r = release_rate(p, mat, fractions=(0.1, 0.3))
    assert r["gamma"] == pytest.approx(mat["gamma"], rel=0.01)
    s = build_strip(p, mat["a"])
    h_eff = _gap(s.x, s) ** 2 / (s.x[s.top, 1].min() - s.x[s.bottom, 1].max())
    assert 0.8 < r["k"] / (0.5 * mat["C11"] * h_eff) < 1.0
