"""EOS tables: fits against synthetic truth, resume after a kill, executors, bad input, load_eos."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from hybrid.cli import main
from hybrid.eos.fit import design, fit_eos, fit_quadratic
from hybrid.eos.grid import GridSpec, mean_correlation, parse_grid, point_seed, run_grid
from hybrid.eos.table import POINT_COLUMNS, load_eos, read_table
from sph.eos import E0, PAPER

TINY = ["--rho", "0.9:1.1:3", "--kT", "0.9:1.1:2", "--n", "64", "--steps", "2000", "--equil", "500",
        "--seed", "7"]
TINY_SPEC = GridSpec(parse_grid("0.9:1.1:3", "rho"), parse_grid("0.9:1.1:2", "kT"), n=64, steps=2000,
                     equil=500, seed=7)
#: Columns that must agree bitwise between runs of the same point (not timings or bookkeeping).
NUMBERS = [k for k in POINT_COLUMNS if k not in ("seconds", "finished", "run")]
ROOT = Path(__file__).resolve().parents[1]


def by_point(table) -> dict:
    """Point columns sorted by (kT, rho), so tables filled in different orders compare."""
    pts = table.points
    order = np.lexsort((pts["rho"], pts["kT"]))
    return {k: pts[k][order] for k in NUMBERS}


def assert_same_points(a, b):
    pa, pb = by_point(a), by_point(b)
    for k in NUMBERS:
        np.testing.assert_array_equal(pa[k], pb[k], err_msg=k)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The tiny grid run serially in this process through the CLI."""
    path = tmp_path_factory.mktemp("ref") / "ref.h5"
    assert main(["eos", "table", "--out", str(path), "--workers", "1", "--quiet", *TINY]) == 0
    return path


# ---------------------------------------------------------------- fits on synthetic data

def _synthetic_repeats(form, coef, sz, sy, corr, repeats, seed):
    """Fit ``repeats`` noisy copies of an exact quadratic on the default 5 x 3 grid's (x, y)."""
    rng = np.random.default_rng(seed)
    rho, kT = np.meshgrid(np.linspace(0.9, 1.1, 5), np.linspace(0.9, 1.1, 3))
    dr = rho.ravel() - 1.0
    y_true = PAPER.energy(rho.ravel(), kT.ravel()) - E0 if form != "e" else kT.ravel() - 1.0
    z_true = design(dr, y_true) @ coef
    n = dr.size
    fits = []
    for _ in range(repeats):
        u = rng.normal(size=n)
        w = corr * u + np.sqrt(1 - corr**2) * rng.normal(size=n)
        fits.append(fit_quadratic(form, dr, y_true + sy * w, z_true + sz * u, sz, sy, corr))
    return fits


@pytest.mark.parametrize("form, sz, sy, corr", [
    ("PV/N", 0.006, 0.003, 0.95),   # noise in z and in de, correlated as for P and E
    ("kT", 0.0, 0.003, 0.0),        # kT exact, noise in de only
    ("e", 0.003, 0.0, 0.0),         # regressors exact
])
def test_fit_recovers_known_coefficients(form, sz, sy, corr):
    coef = {"PV/N": PAPER.p, "kT": PAPER.t, "e": PAPER.e}[form]
    repeats = 400
    fits = _synthetic_repeats(form, coef, sz, sy, corr, repeats, seed=11)
    est = np.array([f.coef for f in fits])
    cov = np.mean([f.cov for f in fits], axis=0)
    err = np.sqrt(np.diag(cov))
    # unbiased: the mean estimate is within 4 standard errors of the mean of the truth
    assert np.all(np.abs(est.mean(axis=0) - coef) < 4 * err / np.sqrt(repeats))
    # a single fit is within 4 of its own uncertainties (also checks each fit's err)
    assert np.all(np.abs(fits[0].coef - coef) < 4 * fits[0].err)
    # the reported covariance matches the scatter: whitened scatter is the identity
    # (each entry of a 400-sample covariance has a standard error of about 0.05)
    chol = np.linalg.cholesky(cov)
    white = np.linalg.solve(chol, np.linalg.solve(chol, np.cov(est.T)).T)
    np.testing.assert_allclose(white, np.eye(5), atol=0.2)
    # chi^2 follows its distribution: mean dof (10) within 4 of its standard errors
    chi2 = np.array([f.chi2 for f in fits])
    assert abs(chi2.mean() - 10) < 4 * np.sqrt(2 * 10 / repeats)
    assert all(f.dof == 10 for f in fits)


def test_fit_does_not_depend_on_the_order_of_the_points():
    """Workers finish in any order; the same points in another order give the same bits."""
    rng = np.random.default_rng(3)
    rho, kT = (a.ravel() for a in np.meshgrid(np.linspace(0.9, 1.1, 5), np.linspace(0.9, 1.1, 3)))
    P = PAPER.pressure(rho, PAPER.energy(rho, kT)) + 0.006 * rng.normal(size=rho.size)
    E = PAPER.energy(rho, kT) + 0.003 * rng.normal(size=rho.size)
    cols = (rho, kT, P, np.full_like(P, 0.006), E, np.full_like(E, 0.003), np.full_like(E, 0.9))
    fits = fit_eos(*cols)
    for seed in range(5):
        perm = np.random.default_rng(seed).permutation(rho.size)
        again = fit_eos(*(c[perm] for c in cols))
        for form, fit in fits.items():
            np.testing.assert_array_equal(again[form].coef, fit.coef, err_msg=form)
            np.testing.assert_array_equal(again[form].err, fit.err, err_msg=form)


def test_ignoring_the_correlation_misstates_chi2():
    """The P-E correlation matters: fitted as uncorrelated, the same data give chi2/dof << 1."""
    rng = np.random.default_rng(5)
    rho, kT = np.meshgrid(np.linspace(0.9, 1.1, 5), np.linspace(0.9, 1.1, 3))
    dr = rho.ravel() - 1
    de = PAPER.energy(rho.ravel(), kT.ravel()) - E0
    z = design(dr, de) @ PAPER.p
    chi2 = {0.95: [], 0.0: []}
    for _ in range(100):
        u = rng.normal(size=dr.size)
        w = 0.95 * u + np.sqrt(1 - 0.95**2) * rng.normal(size=dr.size)
        for corr in chi2:
            chi2[corr].append(fit_quadratic("PV/N", dr, de + 0.003 * w, z + 0.006 * u, 0.006, 0.003, corr).chi2)
    assert 8 < np.mean(chi2[0.95]) < 12 and np.mean(chi2[0.0]) < 2


def test_fit_needs_enough_points():
    x = np.array([-0.1, 0.0, 0.1, 0.0])
    with pytest.raises(ValueError, match="4 state points cannot fit 5 coefficients"):
        fit_quadratic("e", x, x, x, 0.1)
    x, y = np.meshgrid([-0.1, 0.0, 0.1], [0.0, 0.0])
    with pytest.raises(ValueError, match="do not determine"):
        fit_quadratic("e", x.ravel(), y.ravel(), x.ravel() ** 2, 0.1)
    with pytest.raises(ValueError, match="need at least 3 densities and 2 temperatures"):
        GridSpec((1.0,), (0.9, 1.0, 1.1))


def test_mean_correlation_is_that_of_the_means():
    """AR(1) u (phi = 0.9) and v = 0.1 u + white noise: the means correlate far more than the samples.

    Long-run variances: u 1/(1 - phi)^2 = 100, so corr(mean u, mean v) = 10/sqrt(100 * 2) = 0.707,
    while the instantaneous correlation is 0.223.
    """
    rng = np.random.default_rng(3)
    n, phi = 1 << 17, 0.9
    e = rng.normal(size=n)
    u = np.empty(n)
    u[0] = e[0] / np.sqrt(1 - phi**2)
    for t in range(1, n):
        u[t] = phi * u[t - 1] + e[t]
    v = 0.1 * u + rng.normal(size=n)
    # 256 blocks of 512 samples (correlation time 10): statistical error ~ 0.5/16 = 0.03
    assert mean_correlation(u, v, min_blocks=256) == pytest.approx(1 / np.sqrt(2), abs=0.1)
    assert np.corrcoef(u, v)[0, 1] == pytest.approx(0.223, abs=0.03)


def test_parse_grid_and_seeds():
    assert parse_grid("0.90:1.10:5", "--rho") == (0.9, 0.95, 1.0, 1.05, 1.1)
    assert parse_grid("1.0", "--rho") == (1.0,)
    for bad in ("0.9:1.1", "1.1:0.9:3", "0.9:1.1:0", "a:b:c", "0.9:1.1:2.5"):
        with pytest.raises(ValueError, match="START:STOP:COUNT"):
            parse_grid(bad, "--rho")
    # a point's seed depends on the base seed and the point only, not on the grid
    small = {(p.rho, p.kT): p.seed for p in TINY_SPEC.points()}
    big = GridSpec(parse_grid("0.9:1.1:5", "rho"), parse_grid("0.9:1.1:3", "kT"), seed=7).points()
    assert all(small[(p.rho, p.kT)] == p.seed for p in big if (p.rho, p.kT) in small)
    assert len(set(small.values())) == len(small)
    assert point_seed(7, 1.0, 1.0) != point_seed(8, 1.0, 1.0)


# ---------------------------------------------------------------- the real tiny grid

def test_tiny_grid_end_to_end(reference, tmp_path, capsys):
    t = read_table(reference)
    assert t.complete and len(t) == 6 and set(t.fits) == {"PV/N", "kT", "e"}
    assert t.runs[0]["command_line"] and t.runs[0]["numpy"] == np.__version__
    pts = t.points
    # the stored fit is the fit of the stored points
    refit = fit_eos(pts["rho"], pts["kT"], pts["P"], pts["P_err"], pts["E"], pts["E_err"], pts["P_E_corr"])
    for form, fit in refit.items():
        np.testing.assert_allclose(t.fits[form].coef, fit.coef, rtol=1e-12)
        np.testing.assert_allclose(t.fits[form].cov, fit.cov, rtol=1e-10)
    # P and E fluctuate together (virial ~ potential)
    assert np.all(pts["P_E_corr"] > 0.5)
    # the kT(dr, de) and e(dr, dtau) fits are inverse functions of each other at the data
    eos = load_eos(reference)
    kT_back = eos.temperature(pts["rho"], eos.energy(pts["rho"], pts["kT"]))
    assert np.all(np.abs(kT_back - pts["kT"]) < 4 * np.abs(t.fits["kT"].coef[2]) * pts["E_err"])
    # near the paper's forms (N = 64, 2000 steps; statistical tolerance 5%)
    # (PAPER's own methods are not called: its out-of-range warning fires once per process)
    e_paper = design(pts["rho"] - 1, pts["kT"] - 1) @ PAPER.e
    p_paper = pts["rho"] * (design(pts["rho"] - 1, e_paper - E0) @ PAPER.p)
    np.testing.assert_allclose(pts["E"], e_paper, rtol=0.05)
    np.testing.assert_allclose(pts["P"], p_paper, rtol=0.05)
    capsys.readouterr()
    assert main(["eos", "show", str(reference)]) == 0
    out = capsys.readouterr().out
    assert "PV/N = p0 + p1 dr" in out and "e = e0 + e1 dr + e2 dtau" in out and "residuals" in out
    png = tmp_path / "eos.png"
    assert main(["eos", "plot", str(reference), "-o", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_load_eos_round_trip(reference):
    t = read_table(reference)
    eos = load_eos(reference)
    np.testing.assert_array_equal(eos.p, t.fits["PV/N"].coef)
    np.testing.assert_array_equal(eos.t, t.fits["kT"].coef)
    np.testing.assert_array_equal(eos.e, t.fits["e"].coef)
    pts = t.points
    assert eos.rho_range == (pts["rho"].min(), pts["rho"].max())
    assert eos.e_range == (pts["E"].min(), pts["E"].max())
    rho, e = pts["rho"], pts["E"]
    np.testing.assert_allclose(eos.pressure(rho, e), rho * t.fits["PV/N"](rho - 1, e - E0), rtol=1e-12)
    np.testing.assert_allclose(eos.energy(rho, pts["kT"]), t.fits["e"](rho - 1, pts["kT"] - 1), rtol=1e-12)


def test_compare_reports_known_differences(reference, tmp_path, capsys):
    """Table b = table a with other standard errors and P, E moved by chosen multiples k of
    the combined error sqrt(s_a^2 + s_b^2): compare prints d/s = (a - b)/s = -k per point,
    flags |k| > threshold, and exits 1 only if one is flagged."""
    k_P = np.array([0.0, 1.0, -2.5, 3.5, -5.0, 0.5])
    k_E = np.array([-1.5, 0.0, 2.0, 0.25, 0.0, -4.0])
    other = tmp_path / "other.h5"
    shutil.copyfile(reference, other)
    with h5py.File(other, "r+") as f:
        rho, kT = f["points/rho"][()], f["points/kT"][()]
        for q, k in (("P", k_P), ("E", k_E)):
            err_a = f[f"points/{q}_err"][()]
            err_b = err_a * np.linspace(0.5, 2.0, err_a.size)
            f[f"points/{q}_err"][...] = err_b
            f[f"points/{q}"][...] = f[f"points/{q}"][()] + k * np.hypot(err_a, err_b)
    capsys.readouterr()
    assert main(["eos", "compare", str(reference), str(other)]) == 1
    out = capsys.readouterr().out
    rows = {}
    for line in out.splitlines():
        c = line.replace("<--", "").split()
        if len(c) == 8 and c[0][0].isdigit() and "." in c[0]:
            rows[(float(c[0]), float(c[1]))] = (float(c[4]), float(c[7]), "<--" in line)
    assert len(rows) == 6
    for r, t, kp, ke in zip(rho, kT, k_P, k_E):
        zP, zE, flagged = rows[(round(r, 3), round(t, 3))]
        assert zP == pytest.approx(-kp, abs=0.006) and zE == pytest.approx(-ke, abs=0.006)
        assert flagged == (max(abs(kp), abs(ke)) > 3)
    rms = np.sqrt(np.mean(np.concatenate([k_P, k_E]) ** 2))
    assert f"6 common points (0 in one table only): max |d|/s = 5.00, rms = {rms:.2f}, 3 of 12 above 3" in out
    assert main(["eos", "compare", str(other), str(reference), "--threshold", "5.5"]) == 0
    out = capsys.readouterr().out
    assert "max |d|/s = 5.00" in out and "0 of 12 above 5.5" in out and "<--" not in out


# ---------------------------------------------------------------- resume and executors

def _stored(path) -> int:
    try:
        with h5py.File(path, "r") as f:
            return f["points/rho"].shape[0]
    except (OSError, KeyError):
        return 0


def _start_and_stop_after_first_point(path, sig):
    cmd = [sys.executable, "-m", "hybrid.cli", "eos", "table", "--out", str(path), "--workers", "1", "--quiet", *TINY]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while _stored(path) < 1 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    return proc.returncode, out, err


def test_killed_run_resumes_without_recomputing(reference, tmp_path):
    path = tmp_path / "killed.h5"
    rc, _, _ = _start_and_stop_after_first_point(path, signal.SIGKILL)
    assert rc == -signal.SIGKILL
    before = read_table(path)  # a complete, readable table despite the kill
    k = len(before)
    assert 1 <= k < 6 and not before.fits
    res = run_grid(TINY_SPEC, path, workers=1, progress=False)
    assert (res.stored_before, res.computed) == (k, 6 - k)
    after = res.table
    # the first k rows are the stored points, bit for bit, from the first run (run 0)
    for col in POINT_COLUMNS:
        np.testing.assert_array_equal(after.points[col][:k], before.points[col], err_msg=col)
    assert np.all(after.points["run"][:k] == 0) and np.all(after.points["run"][k:] == 1)
    assert_same_points(after, read_table(reference))
    # a third run finds everything done and computes nothing
    assert run_grid(TINY_SPEC, path, workers=1, progress=False).computed == 0


@pytest.mark.parametrize("sig, code, what", [(signal.SIGINT, 130, "interrupted"),
                                             (signal.SIGTERM, 143, "terminated (SIGTERM)")])
def test_ctrl_c_and_sigterm_stop_cleanly_and_keep_points(sig, code, what, tmp_path):
    path = tmp_path / "interrupted.h5"
    rc, out, err = _start_and_stop_after_first_point(path, sig)
    assert rc == code, err
    assert err.strip().splitlines() == [f"hybrid: {what}; the finished state points are stored in the "
                                        "--out table; the same command resumes it"]
    assert 1 <= len(read_table(path)) < 6


def test_process_pool_and_dask_give_identical_numbers(reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    pool = run_grid(TINY_SPEC, tmp_path / "pool.h5", workers=2, progress=False).table
    assert_same_points(pool, read_table(reference))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:
        code = main(["eos", "table", "--out", str(tmp_path / "dask.h5"), "--scheduler",
                     cluster.scheduler_address, "--quiet", *TINY])
    assert code == 0
    dask_table = read_table(tmp_path / "dask.h5")
    assert_same_points(dask_table, read_table(reference))
    for form in dask_table.fits:
        np.testing.assert_array_equal(dask_table.fits[form].coef, pool.fits[form].coef, err_msg=form)


# ---------------------------------------------------------------- bad input

def _one_line_error(capsys, argv, match):
    capsys.readouterr()
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("hybrid: error: ") and match in err[0], err
    return err[0]


def _bad_files(tmp_path, reference) -> dict:
    text = tmp_path / "notes.h5"
    text.write_text("not a table\n")
    plain = tmp_path / "plain.h5"
    with h5py.File(plain, "w") as f:
        f["x"] = np.arange(3)
    old = tmp_path / "old.h5"
    shutil.copyfile(reference, old)
    with h5py.File(old, "r+") as f:
        f.attrs["layout"] = "hybrid-eos-table/0"
    half = tmp_path / "half.h5"
    data = Path(reference).read_bytes()
    half.write_bytes(data[: len(data) // 2])
    return {text: "not an HDF5 file", plain: "no 'layout' attribute", old: "'hybrid-eos-table/0' is not supported",
            half: "truncated or damaged"}


def test_bad_files_are_refused_and_left_untouched(reference, tmp_path, capsys):
    for path, match in _bad_files(tmp_path, reference).items():
        data = path.read_bytes()
        for argv in (["eos", "table", "--out", str(path), "--quiet", *TINY], ["eos", "show", str(path)],
                     ["eos", "plot", str(path), "-o", str(tmp_path / "x.png")],
                     ["eos", "compare", str(path), str(reference)]):
            _one_line_error(capsys, argv, match)
        with pytest.raises((ValueError, OSError), match=match):
            load_eos(path)
        assert path.read_bytes() == data, path
    assert not (tmp_path / "x.png").exists()
    assert not list(tmp_path.glob(".*.tmp"))


def test_table_of_another_grid_is_not_overwritten(reference, tmp_path, capsys):
    data = Path(reference).read_bytes()
    other = [a if a != "2000" else "3000" for a in TINY]
    _one_line_error(capsys, ["eos", "table", "--out", str(reference), "--quiet", *other],
                    "steps 2000 here, 3000 asked")
    assert Path(reference).read_bytes() == data


def test_bad_grids_write_nothing(tmp_path, capsys):
    out = tmp_path / "t.h5"
    _one_line_error(capsys, ["eos", "table", "--out", str(out), "--rho", "1.0", "--kT", "0.9:1.1:3"],
                    "1 x 3 = 3 state points cannot determine the 5 coefficients")
    _one_line_error(capsys, ["eos", "table", "--out", str(out), "--rho", "0.9:1.1"], "--rho: must be START:STOP:COUNT")
    _one_line_error(capsys, ["eos", "table", "--out", str(out), "--n", "4"], "n: must be >= 16")
    _one_line_error(capsys, ["eos", "table", "--out", str(tmp_path / "no" / "t.h5"), "--quiet", *TINY],
                    "does not exist")
    assert not list(tmp_path.iterdir())


def test_incomplete_table_has_no_eos(reference, tmp_path, capsys):
    part = tmp_path / "part.h5"
    shutil.copyfile(reference, part)
    with h5py.File(part, "r+") as f:
        del f["fit"]
    with pytest.raises(ValueError, match="no fit yet"):
        load_eos(part)
    capsys.readouterr()
    assert main(["eos", "show", str(part)]) == 0
    assert "no fit yet" in capsys.readouterr().out


def test_cli_error_has_no_traceback(tmp_path):
    bad = tmp_path / "bad.h5"
    bad.write_text("x")
    proc = subprocess.run([sys.executable, "-m", "hybrid.cli", "eos", "show", str(bad)], cwd=ROOT,
                          capture_output=True, text=True, timeout=120, env=dict(os.environ))
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [f"hybrid: error: {bad}: not an EOS table (not an HDF5 file)"]
