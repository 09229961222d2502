"""``mpirun -np K hybrid ...``: the runs with atoms in LAMMPS, spread over MPI ranks (issue 16).

Each test starts the ``mpirun`` that the ``lammps[mpi]`` wheel installs next to the Python
interpreter, at 1 and 2 ranks, and checks the result against the native engine: the same
statistics within combined standard errors (EOS point, crack, the coupled-heat channel with
its diffuse wall, resumed half-way), the same trajectory where
both engines are deterministic (the coupled channel with a specular wall, exact LAMMPS
pair style), and ledgers that close as the native ones do.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

MPIRUN = Path(sys.executable).with_name("mpirun")
ROOT = Path(__file__).resolve().parents[1]


def mpi(ranks: int, *args: str, timeout: int = 600) -> subprocess.CompletedProcess:
    """``mpirun -np ranks python ARGS`` with this checkout first on the path."""
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    return subprocess.run([str(MPIRUN), "-np", str(ranks), sys.executable, *args], capture_output=True,
                          text=True, timeout=timeout, env={**os.environ, "PYTHONPATH": path}, cwd=ROOT)


def hybrid(ranks: int, *args: str) -> subprocess.CompletedProcess:
    return mpi(ranks, "-m", "hybrid.cli", *args)


def one_json(proc: subprocess.CompletedProcess) -> dict:
    """The one JSON line of a run: only rank 0 prints."""
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1, proc.stdout
    return json.loads(lines[0])


def assert_same_mean(name, a, a_err, b, b_err, se_max):
    """|a - b| within 4 combined standard errors, each below ``se_max`` (so a real difference shows)."""
    assert max(a_err, b_err) < se_max, (name, a_err, b_err)
    assert abs(a - b) < 4 * np.hypot(a_err, b_err), (name, a, a_err, b, b_err)


# --------------------------------------------------------------------------- EOS point
POINT = dict(rho=1.0, kT=1.0, n=100, steps=4000, equil=500)


@pytest.fixture(scope="module")
def native_point():
    from hybrid.eos.point import PointParams, run_state_point

    return run_state_point(PointParams(**POINT, seed=5))


@pytest.mark.parametrize("ranks", [1, 2])
def test_eos_point_under_mpirun_matches_native(ranks, native_point):
    """``hybrid eos point --engine lammps`` at 1 and 2 ranks: one JSON line; fix nvk holds
    K = N kT (E - U/N = kT to round-off); P and E/N as the native engine within 4 combined SE.
    Measured SEs 0.040 (P) and 0.0066 (E/N); bounded at 0.06 and 0.01, which resolves a
    5% difference in P and 3% in E."""
    res = one_json(hybrid(ranks, "eos", "point", "--engine", "lammps", "--json", "--seed", "4",
                          *[f"--{k}={v}" for k, v in POINT.items()]))
    assert res["engine"] == "lammps" and res["N"] == POINT["n"]
    assert res["E"] - res["PE"] == pytest.approx(POINT["kT"], rel=1e-10)
    nat = native_point
    assert_same_mean("P", res["P"], res["P_err"], nat.P, nat.P_err, 0.06)
    assert_same_mean("E", res["E"], res["E_err"], nat.E, nat.E_err, 0.01)


def test_native_engine_is_refused_under_mpirun():
    """The native engine runs in one process: under two ranks it is one line and exit 2."""
    proc = hybrid(2, "eos", "point", "--engine", "native", "--n", "16", "--steps", "160")
    err = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(err) == 1 and err[0].startswith("hybrid: error: engine:"), proc.stderr


def test_lammps_blow_up_under_mpirun_is_exit_3(solid_kT001):
    """A time step far too long for the crystal: LAMMPS meets atoms inside the table's inner
    cutoff within a few steps; the job ends with exit 3, the step and what to change."""
    proc = hybrid(2, "demo", "crack", "--engine", "lammps", "--height", "20", "--length", "60",
                  "--crack-length", "20", "--seeds", "1", "--dt", "0.1", "--solid", str(solid_kT001[0]), "--json")
    assert proc.returncode == 3, proc.stderr[-2000:]
    assert "hybrid: unstable: LAMMPS step" in proc.stderr and "reduce --dt (now 0.1)" in proc.stderr
    assert proc.stdout == ""


# --------------------------------------------------------------------------- crack
CRACK = dict(height=20.0, length=60.0, crack_length=20.0, strain_rate=3e-3, therm_time=5.0, max_strain=0.1,
             seeds=4)


def test_crack_at_two_ranks_matches_native(tmp_path, solid_kT001):
    """``hybrid demo crack --engine lammps`` at 2 ranks against the native engine, 4 seeds each:
    the initiation strain within 4 combined SE (measured: LAMMPS 0.0776 +- 0.0015, native
    0.0788 +- 0.0005; each SE bounded at 0.003); every seed's between eps_G and 2 eps_G; both
    ledgers W = dK + dU + Q + delta_int closed to 1e-6 of W with the integrator's error booked
    as its own row (round-off: each rank books its own atoms' share)."""
    from hybrid.crack import CrackParams, run_crack

    out = tmp_path / "c.h5"
    opts = {**CRACK, "solid": str(solid_kT001[0])}  # the strip on the kT = 0.01 lattice
    args = [f"--{k.replace('_', '-')}={v}" for k, v in opts.items()]
    res = one_json(hybrid(2, "demo", "crack", "--engine", "lammps", "--json", *args, "--out", str(out)))
    assert res["engine"] == "lammps" and res["seeds"] == CRACK["seeds"]
    with h5py.File(out) as f:
        lam = json.loads(f.attrs["summary"])
        assert json.loads(f.attrs["params"])["engine"] == "lammps"
    nat = run_crack(CrackParams(**opts))["summary"]
    assert lam["eps_griffith"] == pytest.approx(nat["eps_griffith"], rel=1e-12)
    for s in (lam, nat):
        assert all(s["eps_griffith"] < e < 2 * s["eps_griffith"] for e in s["eps_init_seeds"]), s["eps_init_seeds"]
        assert s["ledger_rel"] < 1e-6, s["ledger_rel"]
    assert_same_mean("eps_init", lam["eps_init"], lam["eps_init_err"], nat["eps_init"], nat["eps_init_err"], 0.003)


# --------------------------------------------------------------------------- coupled channel
@pytest.fixture(scope="module")
def edge(cache):
    from hybrid.commands.demo import boundary_force

    return boundary_force(1.0, 1.0, cache, quick=True)


def channel_run(edge, engine, ranks=None, kind="channel", **kw):
    """A coupled run of tests/mpi_runs.py (``kind``): in this process (native) or under mpirun (LAMMPS zone)."""
    opts = {"d_max": edge.d_max, "F": edge.F.tolist(), "engine": engine, **kw}
    if ranks is None:
        sys.path.insert(0, str(ROOT / "tests"))
        import mpi_runs

        return getattr(mpi_runs, kind)(opts)
    return one_json(mpi(ranks, "tests/mpi_runs.py", kind, json.dumps(opts)))


@pytest.mark.parametrize("ranks", [1, 2])
def test_coupled_lammps_zone_follows_the_native_trajectory(edge, ranks):
    """A coupled channel with a specular outer wall has no random numbers: with LAMMPS's exact
    ``pair_style lepton`` its MD zone in LAMMPS (walls, collisions, sampling and the exchange
    inside LAMMPS's steps, at 1 and 2 ranks) follows the native zone's trajectory.  After 100
    thermalising and 8 x 40 coupled steps every ledger row of both engines agrees to 1e-9 of
    its scale (measured after 200 + 10 x 40: 2e-11; the trajectories part only after some 30
    coupling steps, as round-off grows), both ledgers balance to 1e-12, and the Verlet residual
    is the native one."""
    kw = dict(outer={"kind": "specular"}, thermalize=100, steps=8, style="lepton")
    nat = channel_run(edge, "native", **kw)
    lam = channel_run(edge, "lammps", ranks, **kw)
    for key in ("md_E", "md_P", "outer_P", "band_P", "kick_P", "kick_E", "edge_y", "sph_E", "sph_P", "cross_E",
                "band_md_K"):
        a, b = np.asarray(nat[key]), np.asarray(lam[key])
        assert np.abs(a - b).max() <= 1e-9 * max(np.abs(a).max(), 1.0), key
    for res in (nat, lam):
        assert max(res["balance"].values()) < 1e-12, res["balance"]
    np.testing.assert_allclose(lam["residual_md"], nat["residual_md"], rtol=1e-6, atol=1e-9)


#: The heat replicas (tests/mpi_runs.py heat): 16 columns (~220 atoms), 100 (in effect
#: ~1200) thermalising steps, then 4 x 1 time unit; independent seeds per engine.
HEAT = dict(nx=16, thermalize=100, blocks=4, block_time=1.0)
HEAT_SEEDS = {"native": range(1, 9), 1: range(101, 105), 2: [201]}  # two ranks: every step a wait, the cost
#: Largest scatter s of one native replica allowed: 1.75x the measured (test docstring).
HEAT_SCATTER = {"kT_wall": 0.13, "kT_md": 0.06, "kT_sph": 0.023, "Q_cold": 0.105}


@pytest.fixture(scope="module")
def native_heat(edge):
    return channel_run(edge, "native", kind="heat", seeds=list(HEAT_SEEDS["native"]), **HEAT)


@pytest.mark.parametrize("ranks", [1, 2])
def test_coupled_heat_lammps_zone_resumed_gives_the_native_statistics(edge, native_heat, ranks):
    """The coupled-heat channel (diffuse hot wall at kT 1.2, SPH wall at 0.8) with its MD zone
    in LAMMPS at 1 and 2 ranks, against the native zone, from independent seeds: replicas of
    4 time units after thermalising, 8 native, 4 (1 rank) and 1 (2 ranks) in LAMMPS.  Each
    LAMMPS replica is resumed half-way from its state (what a checkpoint saves) in a new
    LAMMPS instance, so its second half is a statistical continuation (README).

    The MD temperature in the hot wall's layer y < d_max + 1 and in the interior, the SPH's,
    and the heat flux out at the cold wall agree within 4 combined standard errors.  Under
    the null hypothesis the engines share one ensemble, so the error of either mean is the
    native replicas' scatter s over the root of its count, and s is bounded (HEAT_SCATTER);
    the LAMMPS replicas' rms deviation from the native mean must stay below 3 s, so a
    noisier LAMMPS zone fails rather than passing more easily.  Every replica's ledger
    closes to 1e-10 (every check and the recount audit), in both engines.

    Measured (native 20 replicas / LAMMPS resumed, 20 at 1 rank / 6 at 2 ranks; mean +- SE):
    kT_wall 1.074 +- 0.020 / 1.082 +- 0.017 / 1.084 +- 0.031, kT_md 0.996 +- 0.007 /
    1.004 +- 0.007 / 0.989 +- 0.021, kT_sph 0.906 +- 0.003 / 0.901 +- 0.003 / 0.901 +- 0.003,
    Q_cold 0.247 +- 0.013 / 0.236 +- 0.012 / 0.225 +- 0.017 (each within 1.1 combined SE);
    native scatter s 0.087, 0.029, 0.014, 0.060; ledgers to 2e-14.  With the test's counts
    and s = 0.075, 0.033, 0.013, 0.06 the 4-SE bands are 0.18, 0.08, 0.03,
    0.15 at 1 rank; at 2 ranks the one replica's 3 s bands, 0.23, 0.10, 0.04, 0.18, decide.
    """
    lam = channel_run(edge, "lammps", ranks, kind="heat", seeds=list(HEAT_SEEDS[ranks]), resume_after=2, **HEAT)
    nat = native_heat
    for res in (nat, lam):
        assert max(res["balance"]) < 1e-10, res["balance"]
    for name, s_max in HEAT_SCATTER.items():
        a, b = np.asarray(lam[name]), np.asarray(nat[name])
        s = b.std(ddof=1)
        assert s < s_max, (name, s)
        err = s * np.sqrt(1 / a.size + 1 / b.size)
        assert abs(a.mean() - b.mean()) < 4 * err, (name, a, b.mean(), err)
        assert np.sqrt(np.mean((a - b.mean()) ** 2)) < 3 * s, (name, a, b.mean(), s)


def test_lammps_zone_continues_from_its_state(edge):
    """A LAMMPS zone (specular walls, exact pair style: no random numbers) built afresh and
    given another's get_state continues its run: after 400 more steps both hold the same atoms
    to 1e-10, the same totals and booked impulses (measured: bit for bit on one rank; LAMMPS's
    own atom order may differ elsewhere).  With a diffuse wall the continuation is statistical."""
    from coupling.md_zone import GhostSampler, OuterWall, SlabBins
    from coupling.channel import md_lattice
    from coupling.walls import _NoKernel
    from hybrid.lammps.zone import LammpsZone
    from md import Posch
    from md.state import maxwell_velocities

    rng = np.random.default_rng(3)
    x = md_lattice(8.0, 10.0, 1.0, rng)
    m = np.ones(len(x))
    args = (x, maxwell_velocities(m, 2, 1.0, rng), m, 8.0, 10.0, 8.0, Posch(), edge, OuterWall("specular"), 0.002)
    none = GhostSampler(np.zeros(0), 1, 1.0, _NoKernel)
    a, b = LammpsZone(*args, style="lepton"), LammpsZone(*args, style="lepton")
    try:
        a.advance(300, none, SlabBins(a.box.lengths[1], 1.0), 10, False)
        a.move_edge(9.9)
        b.set_state(a.get_state())
        assert b.step == a.step == 300 and b.y_edge == 9.9
        for z in (a, b):
            z.advance(400, none, SlabBins(z.box.lengths[1], 1.0), 10, True)
        (xa, va), (xb, vb) = a.state(), b.state()
        np.testing.assert_allclose(xb, xa, rtol=0, atol=1e-10)
        np.testing.assert_allclose(vb, va, rtol=0, atol=1e-10)
        ta, tb = a.totals(), b.totals()
        assert tb["energy"] == pytest.approx(ta["energy"], rel=1e-12)
        np.testing.assert_allclose(b.book, a.book, rtol=0, atol=1e-10)
    finally:
        a.close()
        b.close()


def test_coupled_demo_at_two_ranks(cache, tmp_path):
    """``hybrid demo coupled-heat --engine lammps`` (diffuse hot wall) at 2 ranks: the file says
    which engine ran, and the ledger closes as the native one does (every check and the
    recount audit to 1e-10)."""
    out = tmp_path / "h.h5"
    proc = hybrid(2, "demo", "coupled-heat", "--engine", "lammps", "--quick", "--blocks", "4", "--block-time", "1",
                  "--nx", "8", "--md-height", "11", "--sph-rows", "8", "--buffer", "2.5", "--cache", str(cache),
                  "--out", str(out))
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.count("ledger balance") == 1  # rank 0 alone prints
    with h5py.File(out) as f:
        assert f.attrs["engine"] == "lammps"
        assert max(json.loads(f.attrs["balance"]).values()) < 1e-10
        assert np.ptp(f["ledger/outer_E"][1:]) > 0  # the diffuse wall exchanged heat


def test_lammps_per_atom_energy_and_virial_are_the_native_shares():
    """The LAMMPS zone samples fluxes with LAMMPS's ``pe/atom`` and ``stress/atom`` (virial):
    they equal md.transport.atom_pair_terms' u_a and W_a (pairs split half and half)."""
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY, LMP_TYPE_VECTOR

    from hybrid.core.neighbours import build_half_list
    from hybrid.lammps.md import _gather, build_lammps
    from md import Posch, lattice_state
    from md.transport import atom_pair_terms

    st = lattice_state(100, 1.0, 1.0, seed=3)
    pot = Posch()
    lmp = build_lammps(st, pot, "lepton")
    try:
        lmp.commands_list(["compute pe all pe/atom", "compute s all stress/atom NULL virial", "run 0"])
        order = np.argsort(lmp.numpy.extract_atom("id")[:st.n])  # one rank: every atom is local
        pe = lmp.numpy.extract_compute("pe", LMP_STYLE_ATOM, LMP_TYPE_VECTOR)[:st.n][order]
        s = lmp.numpy.extract_compute("s", LMP_STYLE_ATOM, LMP_TYPE_ARRAY)[:st.n][order]
        x = st.box.wrap(_gather(lmp, "x", 2))
    finally:
        lmp.close()
    lengths, periodic = np.asarray(st.box.lengths), np.asarray(st.box.periodic)
    u, W, jp = np.zeros(st.n), np.zeros((st.n, 2, 2)), np.zeros((st.n, 2))
    atom_pair_terms(pot.kind, pot.params, x, st.v, lengths, *build_half_list(x, lengths, periodic, 1.3), u, W, jp)
    scale = np.abs(W).max()
    np.testing.assert_allclose(pe, u, rtol=0, atol=1e-12 * np.abs(u).max())
    for col, (a, b) in ((0, (0, 0)), (1, (1, 1)), (3, (0, 1))):
        np.testing.assert_allclose(-s[:, col], W[:, a, b], rtol=0, atol=1e-12 * scale)
