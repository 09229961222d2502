"""Free ends along x for the solid handshake and the coupled crack (issue 17), at small size.

References: the truncated hats against the bilinear interpolation they define (a partition of unity,
linear fields exact between the outer columns); the free-ended band's patch forces against the
periodic one's (the handshake adds only round-off, the rest is a fixed end layer of the engines'
tractions that does not grow with the width); its driven ramp against energy conservation (the
ledger) and against plane-stress elasticity (free ends: the work falls by (C11^2 - C12^2)/C11^2 from
the periodic band's); the coupled crack's CLI against its contract (JSON keys, one-line errors).
"""

import json

import numpy as np
import pytest

from coupling.bridging import hat_basis
from coupling.patch import patch_forces, ramp
from coupling.solid_band import BandParams, SolidBand, cold_solid
from hybrid.cli import main
from md import HolianLJ


@pytest.fixture(scope="module")
def solid():
    pot = HolianLJ()
    return pot, cold_solid(pot)


def test_truncated_hats_are_a_partition_of_unity_and_linear_between_the_outer_columns():
    rng = np.random.default_rng(5)
    s, ncol = 2.0, 3
    nodes = np.array([[(c + 0.5) * s, (r + 0.5) * s] for r in range(4) for c in range(ncol)])
    X = np.column_stack([rng.uniform(0.0, ncol * s, 400), rng.uniform(1.0, 7.0, 400)])
    N = hat_basis(X, nodes, s, ncol * s, periodic=False)
    assert np.abs(np.asarray(N.sum(axis=1)).ravel() - 1.0).max() < 1e-14
    f = 0.3 + 0.7 * nodes[:, 1] - 0.4 * nodes[:, 0]
    exact = 0.3 + 0.7 * X[:, 1] - 0.4 * X[:, 0]
    between = (X[:, 0] >= 0.5 * s) & (X[:, 0] <= (ncol - 0.5) * s)
    assert np.abs((N @ f)[between] - exact[between]).max() < 1e-13
    # beyond the outer columns the x factor is the outer column's: the value there, exactly
    left = X[:, 0] < 0.5 * s
    assert np.abs((N @ f)[left] - (exact[left] + 0.4 * (X[left, 0] - 0.5 * s))).max() < 1e-13
    # the periodic basis of the same nodes wraps instead: it differs beyond the outer columns
    Np = hat_basis(X, nodes, s, ncol * s)
    assert np.abs((Np @ f)[left] - (N @ f)[left]).max() > 0.1


def _linear_net(p, sol):
    """Patch forces of the plane-stress strain (sigma_xx = 0) at +-1e-7, the linear part (central difference)."""
    e = 1e-7
    ex = -sol.C12 / sol.C11 * e
    r = [patch_forces(SolidBand(p, strain=np.diag([g * ex, g * e])), "uniaxial", e) for g in (1, -1)]
    return 0.5 * (np.array(r[0]["net"]) - np.array(r[1]["net"])), 0.5 * (np.array(r[0]["coupling"]) - np.array(r[1]["coupling"]))


def test_free_ends_patch_the_handshake_adds_round_off_and_the_end_layer_is_fixed(solid):
    """Uniform plane-stress strain with free x ends: what the coupling adds to the engines' own tractions
    stays at round-off (< 1e-8 sigma L_x, as periodic); the resultant is the engines' end layer, a fixed
    force: net * L_x the same for 4 and 8 columns to 1e-4."""
    pot, sol = solid
    out = {}
    for cols in (4, 8):
        p = BandParams(pot, sol, md_rows=8, sph_rows=2, overlap=2, columns=cols, free_x=True)
        net, coupling = _linear_net(p, sol)
        assert np.abs(coupling).max() < 1e-8
        out[cols] = net * cols * p.s
    assert np.abs(out[4]).max() > 1e-3  # the end layer is there (the periodic band has none)
    assert np.abs(out[8] - out[4]).max() < 1e-4 * np.abs(out[4]).max()


def test_free_ends_ramp_ledger_closes_and_the_sample_strains_in_plane_stress(solid):
    """Boundary rows strain the band by 1e-3 and hold: W = dE + A to 1e-6 of W with free ends, and
    W_free / W_periodic = (C11^2 - C12^2) / C11^2 (the sample contracts sideways; the grips' boundary
    layer cancels in the ratio) within 2% (4 columns: the ends' own layer)."""
    pot, sol = solid
    work = {}
    for free in (False, True):
        band = SolidBand(BandParams(pot, sol, md_rows=2, sph_rows=2, overlap=2, columns=4, free_x=free))
        tr = band.lay.ly / sol.c_l
        r = ramp(band, "uniaxial", 1e-3, 6 * tr, 0.5 * tr)
        assert r["work"] > 0 and abs(r["residual"]) < 1e-6 * r["work"]
        work[free] = r["work"]
    plane = 1.0 - (sol.C12 / sol.C11) ** 2
    assert work[True] / work[False] == pytest.approx(plane, rel=0.02)


QUICK_STRIP = ["--height", "90", "--length", "60", "--crack-length", "20", "--strain-rate", "1e-3", "--seeds", "1",
               "--therm-time", "1", "--max-strain", "0.002"]


def test_coupled_crack_quick_json_beside_a_stored_full_strip(tmp_path, capsys, solid_kT001):
    """The full strip stored by ``demo crack``, reused by ``coupled-crack --quick --full-md-file`` (same options,
    the same ``--solid`` crystal: the same lattice): the JSON keys, fewer atoms than the full strip, the HDF5
    layout with provenance, and the full strip's seeds copied in; a stored strip of other options, or laid on
    another crystal's lattice, is refused."""
    import h5py

    solid = ["--solid", str(solid_kT001[0])]
    full = tmp_path / "full.h5"
    assert main(["demo", "crack", *QUICK_STRIP, *solid, "--json", "--out", str(full)]) == 0
    capsys.readouterr()
    out = tmp_path / "cc.h5"
    assert main(["demo", "coupled-crack", "--quick", "--therm-time", "1", "--max-strain", "0.002", "--json",
                 *solid, "--full-md-file", str(full), "--out", str(out)]) == 0
    res = json.loads(capsys.readouterr().out)
    from hybrid.coupled_crack import JSON_KEYS

    assert list(res) == list(JSON_KEYS)
    assert 0 < res["atoms"] < res["atoms_full"] and res["wall_s"] > 0 and res["wall_s_full"] > 0
    assert res["eps_init"] is None  # no initiation below strain 0.002
    with h5py.File(out) as f:
        assert f.attrs["layout"] == "hybrid-coupled-crack/1" and "hybrid" in f.attrs
        assert 0.002 - 1e-6 <= f["seed_0/strain"][-1] <= 0.003 + 1e-6  # the first sample at max-strain (1e-3 apart)
        assert f["full/seed_0/strain"].shape == h5py.File(full)["seed_0/strain"].shape
        assert f["frames_0/atoms_x"].shape[1:] == f["final_0/atoms_x"].shape  # the animation's frames
    assert out.with_suffix(".png").exists() and out.with_suffix(".xyz").exists() and out.with_suffix(".gif").exists()
    assert not list(tmp_path.glob("cc.h5.ckpt*"))  # the finished run's checkpoint is gone
    # the stored strip must be of the same options
    assert main(["demo", "coupled-crack", "--quick", "--therm-time", "1", "--max-strain", "0.002", "--seed", "2",
                 *solid, "--full-md-file", str(full), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "full-md-file" in err[0] and "seed" in err[0]
    assert main(["demo", "coupled-crack", "--quick", "--therm-time", "1", "--max-strain", "0.002",
                 "--full-md-file", str(full), "--out", str(out)]) == 2  # --quick's own small crystal
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hybrid: error: full-md-file:") and "lattice" in err[0]


@pytest.mark.parametrize("option,value,name", [("--band", "10", "band"), ("--spacing", "3", "spacing"),
                                               ("--band", "80", "band")])
def test_coupled_crack_bad_input_is_one_line_exit_2(tmp_path, capsys, option, value, name):
    assert main(["demo", "coupled-crack", option, value, "--out", str(tmp_path / "x.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].split(": ")[2].startswith(name)


def test_coupled_crack_refuses_the_share_returned_with_an_artificial_stress_of_1(tmp_path, capsys):
    """--artificial-stress-share returned divides each tension by 1 - epsilon min(k, 1): epsilon must be < 1."""
    assert main(["demo", "coupled-crack", "--artificial-stress", "1", "--artificial-stress-share", "returned",
                 "--out", str(tmp_path / "x.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].split(": ")[2].startswith("artificial-stress") and "returned" in err[0]


def test_coupled_crack_that_leaves_the_band_stops_with_exit_3(tmp_path, capsys):
    """Pulled at 1e-2 at kT = 0 the strip breaks up and the damage reaches the handshake: exit 3, one line
    naming the band and what to change, and the run so far written."""
    import h5py

    out = tmp_path / "x.h5"
    assert main(["demo", "coupled-crack", "--quick", "--kT", "0", "--strain-rate", "1e-2", "--json",
                 "--out", str(out)]) == 3
    err = capsys.readouterr().err
    assert "the crack left the band" in err and "--band" in err
    with h5py.File(out) as f:  # what ran is kept, up to the stop
        assert "left the band" in json.loads(f.attrs["summary"])["stopped"]
        assert f["seed_0/t"].size > 2 and "full" not in f


def test_coupled_crack_resumes_bit_for_bit_from_a_checkpoint_file(tmp_path):
    """A coupled seed at kT = 0.01 (bath noise, thermalisation in two calls, the ramp), then the full strip:
    the demo's state offered inside the thermalisation, between two samples and at a random boundary of
    the full strip, written to a checkpoint file and read back,
    continues in fresh objects to the uninterrupted run's numbers bit for bit (the wall times aside); in
    the full strip's part the finished coupled seed comes back from its final state."""
    import copy

    from bitwise import assert_bitwise
    from hybrid.core.checkpoint import Checkpoint
    from hybrid.coupled_crack import CoupledCrackParams, THERM_SEGMENT, prepare, run_coupled_crack
    from hybrid.crack import CrackParams
    from hybrid.solid import SolidParams

    p = CrackParams(height=90.0, length=40.0, crack_length=12.0, strain_rate=1e-3, seeds=1, therm_time=1.5,
                    max_strain=0.0015)
    cp = CoupledCrackParams(p)
    prep = prepare(cp, SolidParams(kT=p.kT, height=p.height, n=64, steps=1600, equil=400))
    assert int(round(p.therm_time / (p.dt * cp.substeps))) > THERM_SEGMENT  # two thermalisation calls
    kept = []
    ref = run_coupled_crack(cp, prepared=prep, at_boundary=lambda capture, step: kept.append(
        (step, copy.deepcopy(capture()))))
    coupled = [i for i, (_, s) in enumerate(kept) if "full" not in s]
    full = [i for i, (_, s) in enumerate(kept) if "full" in s]
    assert len(coupled) == 4 and len(full) >= 2  # 2 thermalisation calls + 2 samples, then the full strip's
    numbers = lambda res: ([{k: v for k, v in r.items() if k not in ("strip", "lay")} for r in res["runs"]],
                           res["full"]["runs"], {k: v for k, v in res["summary"].items() if not k.startswith("wall")})
    # within the thermalisation, between two samples, within the full strip's run
    for i in (coupled[0], coupled[2], full[int(np.random.default_rng(3).integers(0, len(full) - 1))]):
        ck = Checkpoint(tmp_path / f"c{i}.ckpt", "coupled-crack", {"case": i})
        ck.save(kept[i][1], kept[i][0])
        state = Checkpoint(tmp_path / f"c{i}.ckpt", "coupled-crack", {"case": i}).load()
        assert_bitwise(numbers(ref), numbers(run_coupled_crack(cp, prepared=prep, resume=state)))


def test_the_coupled_bands_weight_one_atoms_stay_at_kT_at_rest_and_the_interior_bath_books_its_heat(solid):
    """Issue 17's heat sink: the coupled crack's layout (2 overlap rows, 3 ghost rows, 4 pure-MD rows inside them;
    periodic in x, 10 columns, kT = 0.01, the cold crystal), at rest from the band's thermal start, 300 SPH steps.
    The atoms of weight 1 (pure MD and ghost rows, |y - y_mid| < 22 sigma), from step 100 on: with the coupled
    crack's damping ramp of 2 spacings within 4% of kT; with the 8 spacings of the wave tests, where the ghost rows
    are left almost without bath (rates below 0.1), below 0.92 kT (at h = 100: 0.98 and 0.79, README).  The
    thermalisation's Langevin on the pure-MD atoms (``interior_rate``): its take is in ``absorbed`` and the ledger
    still closes to round-off."""
    pot, sol = solid

    def weight_one_T(ramp, rate=0.0, steps=300):
        b = SolidBand(BandParams(pot, sol, kT=0.01, spacing=4, columns=10, sph_rows=2, overlap=2, md_rows=10,
                                 damping_ramp=ramp, seed=3))
        b.interior_rate = rate
        one = b.c == 1.0
        T = []
        for k in range(steps):
            b.step()
            if k >= 100 and k % 5 == 0:
                T.append(0.5 * np.mean(np.sum(b.v[one] ** 2, axis=1)) / 0.01)
        return (float(np.mean(T)) if T else None), b

    T2, _ = weight_one_T(2.0)
    T8, _ = weight_one_T(8.0)
    assert abs(T2 - 1.0) < 0.04 and T8 < 0.92, (T2, T8)
    _, b = weight_one_T(8.0, rate=1.0, steps=40)
    led = b.ledger()
    assert b.interior.sum() > 0 and not b.coupled[b.interior].any()
    assert abs(led["residual"]) < 1e-9 * max(1.0, abs(led["absorbed"])), led


def test_the_measurement_ends_with_END_LIGAMENT_of_ligament_left_in_both_runs():
    """A tip running at a known speed v until its first sample within END_LIGAMENT of the strip's last column
    (hybrid.coupled_crack.end_line),
    then twice as fast (the free end's own run): the comparison's figures of the run (:func:`hybrid.coupled_crack.measured`) give v
    from the least-squares fit (exact on a straight line) and the initiation strain of the crossing of tip0 +
    ADVANCE (linear interpolation, exact on a line), the rows cut at the first sample past the end, that one kept;
    a run that never comes so far is its own."""
    import dataclasses

    from hybrid.coupled_crack import END_LIGAMENT, measured
    from hybrid.crack import ADVANCE, Strip

    x_right, tip0, v, rate = 160.0, 40.0, 1.3, 2e-4
    strip = Strip(np.zeros((1, 2)), None, np.zeros(1, np.int8), *(np.zeros(1, bool),) * 3, 0.0, 0.0, x_right, 1.1,
                  tip0)
    t = np.arange(0.0, 250.0)
    t_init = 50.0
    tip = np.where(t < t_init, tip0, tip0 + v * (t - t_init))
    t_end = t[np.flatnonzero(tip > x_right - END_LIGAMENT)[0]]  # the first sample past the end of the measurement
    tip = np.where(t > t_end, tip0 + v * (t_end - t_init) + 2 * v * (t - t_end), tip)
    run = {"t": t, "strain": rate * t, "stress": 40.0 * rate * t, "tip_x": tip, "tip_y": np.zeros_like(t),
           "work": 1.0 + t, "delta_int": np.zeros_like(t), "tip0": tip0}
    m = measured(run, strip)
    k = int(np.flatnonzero(tip > x_right - END_LIGAMENT)[0])
    assert len(m["t"]) == k + 1 and m["tip_x"][-1] > x_right - END_LIGAMENT >= m["tip_x"][-2]
    assert m["v_tip"] == pytest.approx(v, rel=1e-9)
    assert m["eps_init"] == pytest.approx(rate * (t_init + ADVANCE / v), rel=1e-9)
    short = {key: (val[:k] if isinstance(val, np.ndarray) else val) for key, val in run.items()}
    assert measured(short, strip) is short
    # a seed crack nearer the end than END_LIGAMENT: loaded to its initiation, that sample the last
    near = dataclasses.replace(strip, x_right=tip0 + END_LIGAMENT / 2)
    assert measured(run, near)["t"][-1] == t[np.flatnonzero(tip > tip0 + ADVANCE)[0]]


def test_speeds_at_common_strains_take_out_a_later_start_that_the_mean_speed_keeps():
    """Two sets of runs whose tips follow one speed law of the grip strain, v = v0 + b (strain - e0), under one
    ramp, the second set starting 3% later in strain: each bin's least-squares slope is the law's speed at the
    bin's mid-strain (exact: the tip is quadratic in t, the samples uniform and symmetric about the bin's middle),
    so :func:`hybrid.coupled_crack.speed_matched` finds no difference, while the mean speed over each run's
    window, which the later start runs at higher strain, differs by b (e_1 - e_0) / v over the window."""
    from hybrid.coupled_crack import STRAIN_BIN, speed_at_strain, speed_matched

    rate, v0, b, e0, c_R = 2e-4, 1.2, 60.0, 0.025, 4.8
    t = np.arange(0.0, 200.0, 0.5)
    e = rate * t

    def run(e_init, seed):
        t0 = e_init / rate
        dt = np.clip(t - t0, 0.0, None)
        tip = 40.0 + (v0 + b * (e_init - e0)) * dt + 0.5 * b * rate * dt ** 2  # dx/dt = v0 + b (strain - e0)
        i0, i1 = int(np.searchsorted(t, t0)), t.size - 1 - seed
        return {"t": t, "strain": e, "tip_x": tip, "eps_init": e_init, "run_window": (i0, i1)}

    full = [run(e0, k) for k in range(4)]
    late = [run(1.03 * e0, k) for k in range(4)]
    lo = 1.03 * e0
    V = speed_at_strain(full, lo, 5)
    mid = lo + (np.arange(5) + 0.5) * STRAIN_BIN
    for row in V:  # every bin's slope the law at the mid-strain of its samples (uniform: the bin's middle)
        assert np.allclose(row, v0 + b * (mid - e0), rtol=2e-3)
    m = speed_matched(late, full, c_R)
    assert m["v_matched_rel"] == pytest.approx(0.0, abs=1e-12) and m["v_matched_rel_err"] == pytest.approx(0.0, abs=1e-12)
    assert m["v_matched_strains"][0] == pytest.approx(lo)
    assert m["v_matched_slope"] == pytest.approx(b / c_R, rel=1e-9) and m["v_matched_slope_full"] == pytest.approx(b / c_R, rel=1e-9)
    assert m["v_matched_strains"][1] <= min(r["strain"][r["run_window"][1]] for r in full + late)  # none stopping
    slope = lambda r: np.polyfit(t[r["run_window"][0]:], r["tip_x"][r["run_window"][0]:], 1)[0]
    assert np.mean([slope(r) for r in late]) > np.mean([slope(r) for r in full]) * 1.01  # the mean speeds differ
    # a set in which a crack never started has no common bins
    nostart = [{**late[0], "eps_init": float("nan"), "run_window": (0, 0)}] + late[1:]
    assert np.isnan(speed_matched(nostart, full, c_R)["v_matched_rel"])


def test_coupled_strip_is_held_over_the_full_strips_span_and_reads_its_strain_as_the_full_strip_does(solid):
    """The coupled strip's layout against the full strip's own grips (:func:`hybrid.crack.build_strip`): the span
    between the planes where the coupled strip's SPH grips hold the solid (its boundary rows,
    :func:`coupling.solid_band.layout`, and :func:`coupling.solid_band.grip_offset` behind their inner rows) is
    the nearest the rows either side can bring to the span between the full strip's grips' inner rows, where
    its rigid atom rows hold it (one SPH row more or fewer either side moves it by 2 s), within s at any
    height, spacing, band or range and, at h = 100, s = 4 a, to 0.02 sigma (the two strips then hold the
    same height of solid: before, the rows-times-spacing heights were matched and the coupled one was 9.5%
    taller, 103.27 sigma against 94.29).  And its grip strain (:class:`hybrid.coupled_crack.Geometry`
    ``ell``): the material strained uniformly by eps between the planes where the grips hold it moves the
    grips apart by eps times that span, and both strips must read the same strain.  (Between the SPH's
    inner rows the coupled one read 4.5% high at h = 100; scaled by the rows-times-spacing heights 3.7%
    higher still.)"""
    from coupling.solid_band import grip_offset, layout
    from hybrid.core.kernels import WeightFunction
    from hybrid.coupled_crack import CoupledCrackParams, geometry
    from hybrid.crack import CrackParams, build_strip

    _, sol = solid
    eps = 1e-3

    def gap_change(y, bottom, top, behind=0.0):
        """Rigid grips held ``behind`` their inner rows: they move apart by eps times the span between."""
        return eps * (y[top].min() - y[bottom].max() + 2.0 * behind)

    for height, opts in ((100.0, {}), (140.0, {}), (200.0, {"spacing": 8, "band": 64.0}),
                         (100.0, {"dr": 3.0, "band": 36.0})):
        p = CrackParams(height=height, kT=0.0, seeds=1)
        strip = build_strip(p, sol.a)
        geo = geometry(CoupledCrackParams(p, **opts), sol, strip)
        y = strip.x[:, 1]
        held_full = y[strip.top].min() - y[strip.bottom].max()
        full = gap_change(y, strip.bottom, strip.top) / (y[strip.top].mean() - y[strip.bottom].mean())
        ys = layout(geo.band).y_rows
        k, nb, s = np.arange(len(ys)), geo.band.boundary_rows, geo.band.s
        behind = grip_offset(WeightFunction(geo.band.kernel, geo.band.dr * s, 2), s, sol.rho)
        held = ys[-nb] - ys[nb - 1] + 2.0 * behind
        miss = held - held_full
        assert abs(miss) <= s and abs(miss) <= min(abs(miss + 2 * s), abs(miss - 2 * s)), (height, opts, miss / s)
        if height == 100.0 and not opts:
            assert abs(miss) < 0.02
        coupled = gap_change(ys, k < nb, k >= len(ys) - nb, behind) / geo.ell
        assert coupled == pytest.approx(full, rel=1e-9)


def test_sph_grips_hold_the_solid_half_a_spacing_behind_their_inner_rows(solid):
    """:func:`coupling.solid_band.grip_offset` against the lattice's own answer and the engine's dynamics.
    At dr = 2 s only the rows one spacing away enter the sums, so the two interleaved row chains put the
    uniform field's zero s/2 behind the inner row: exactly s/2 at any spacing; a longer range reaches
    further into the grip.  An SPH column of 6 free rows between two grips (the band's material,
    periodic in x: uniaxial strain), ramped by the engine's RK4 to a strain of 1e-4, then held and damped
    to rest: its grips pass C11 Delta / (7 s + 2 delta) = 7/8 of C11 Delta / (7 s) (the inner rows' span),
    to 0.1%."""
    import math

    from coupling.solid_band import gradient_factor, grip_offset
    from hybrid.core.box import Box
    from hybrid.core.kernels import WeightFunction
    from hybrid.core.rk4 import rk4_step
    from sph import LinearEOS, SPHParams, SPHState, SPHSystem, elastic, unpack

    _, sol = solid
    for spacing in (4, 8):
        s = spacing * sol.a
        assert grip_offset(WeightFunction("monaghan", 2 * s, 2), s, sol.rho) == pytest.approx(0.5 * s, rel=1e-9)
    s = 4 * sol.a
    assert grip_offset(WeightFunction("monaghan", 3 * s, 2), s, sol.rho) > 0.6 * s
    W = WeightFunction("monaghan", 2 * s, 2)
    kap = gradient_factor(W, s, sol.rho)
    rows, nb, cols, eps = 6, 2, 4, 1e-4
    ys = (np.arange(rows + 2 * nb) + 0.5) * s
    x = np.array([[(c + 0.5) * s, y] for y in ys for c in range(cols)])
    grip = (x[:, 1] < ys[nb] - 1e-9) | (x[:, 1] > ys[-nb - 1] + 1e-9)
    top = x[:, 1] > 0.5 * (ys[0] + ys[-1])
    law = elastic(sol.C66 / kap ** 2)
    n = len(x)
    st = SPHState(x, 0.0, 0.0, sol.rho * s * s, Box([cols * s, (rows + 2 * nb + 8) * s], periodic=[True, False]),
                  boundary=grip, kT_wall=np.where(grip, 1.0, np.nan), h=law.initial_history(n, 2, sol.rho))
    sph = SPHSystem(st, SPHParams(W, LinearEOS(sol.K2 / kap ** 2, sol.rho), law=law))
    span, t_c, dt = (rows + 1) * s, len(ys) * s / sol.c_l, 0.1 * s / sol.c_l
    y = st.pack()
    v = unpack(y, n, 2, sph.n_history)[1]
    v[:, 1] = eps / (2 * t_c) * np.clip(x[:, 1] - 0.5 * (ys[0] + ys[-1]), -0.5 * span, 0.5 * span)
    for _ in range(int(2 * t_c / dt)):
        y = rk4_step(sph.rhs, 0.0, y, dt)
    unpack(y, n, 2, sph.n_history)[1][grip] = 0.0
    for _ in range(int(16 * t_c / dt)):
        y = rk4_step(sph.rhs, 0.0, y, dt)
        unpack(y, n, 2, sph.n_history)[1][~grip] *= math.exp(-dt / t_c)
    sph.rhs(0.0, y)
    pull = (st.m * sph.pair_rates(grip.astype(np.int64), 0, 1)[0][:, 1])[~grip & top].sum() / (cols * s)
    xy = unpack(y, n, 2, sph.n_history)[0]
    gap = np.ptp(np.array([xy[grip & m, 1].mean() - x[grip & m, 1].mean() for m in (~top, top)]))
    assert pull / (sol.C11 * gap / span) == pytest.approx(span / (span + 2 * grip_offset(W, s, sol.rho)), rel=1e-3)
