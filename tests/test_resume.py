"""Exact continuation of the long runs: the state a run offers at a random boundary,
restored into fresh objects, ends bit for bit as the uninterrupted run.

The reference is the uninterrupted run; bitwise equality of every recorded number (not
closeness) is the claim, so any state the capture missed (a generator, a neighbour list's
build position or cell order, a ledger, a counter) shows as a difference.
"""

import copy
import importlib.util
import itertools
import os
import signal
from pathlib import Path

import h5py
import numpy as np
import pytest
from bitwise import assert_bitwise as assert_same
from sigterm import terminate_when_running

ROOT = Path(__file__).resolve().parents[1]


def capturing(run):
    """Run ``run(at_boundary=...)`` to the end, keeping the state offered at every boundary
    (deep-copied, as a checkpoint file would hand it back); return the result and the states.

    Resuming from a kept state in fresh objects is what a process started after a kill
    there does; the run that kept them is the uninterrupted reference (keeping a state
    must not disturb it, which the comparison checks too).
    """
    kept = []
    out = run(at_boundary=lambda capture, step: kept.append(copy.deepcopy(capture())))
    return out, kept


def pick(rng_seed: int, lo: int, hi: int) -> int:
    """A random boundary index in ``[lo, hi)`` (reproducible)."""
    return int(np.random.default_rng(rng_seed).integers(lo, hi))


#: Attributes that differ between two invocations whatever they compute.
CLOCK = {"utc", "seconds", "resumed_from_step", "wall_s"}


def assert_same_h5(a: Path, b: Path) -> None:
    """Every dataset and attribute of two output files equal to the last bit (clock readings aside)."""
    def walk(f):
        out = {}
        f.visititems(lambda name, obj: out.setdefault(name, obj[()] if isinstance(obj, h5py.Dataset) else None))
        return out

    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        da, db = walk(fa), walk(fb)
        assert sorted(da) == sorted(db)
        for name in [""] + sorted(da):
            ga, gb = (fa[name] if name else fa), (fb[name] if name else fb)
            assert_same({k: v for k, v in ga.attrs.items() if k not in CLOCK},
                        {k: v for k, v in gb.attrs.items() if k not in CLOCK}, f"{name} attrs")
            if da.get(name) is not None:
                assert_same(da[name], db[name], name)


def cli_killed_and_resumed(tmp_path, monkeypatch, capsys, argv: list, seed: int, reference=None) -> int:
    """``hybrid ARGV --out a.h5`` uninterrupted (or ``reference(a.h5)``, which writes the same file
    and returns the run's number of boundaries); the same into ``b.h5`` stopped by a real SIGTERM
    at a random boundary (exit 143, one line naming the step and the checkpoint), then run again:
    it says it continues, ends with ``b.h5`` equal to ``a.h5`` bit for bit and removes its
    checkpoint.  Returns the step of the checkpoint."""
    from hybrid.cli import main
    from hybrid.core.checkpoint import Checkpoint

    real, calls = Checkpoint.due, itertools.count(1)
    if reference is None:
        boundaries = []
        monkeypatch.setattr(Checkpoint, "due", lambda self: boundaries.append(1) or real(self))
        assert main([*argv, "--out", str(tmp_path / "a.h5")]) == 0
        total = len(boundaries)
    else:
        total = reference(tmp_path / "a.h5")
    stop = pick(seed, 1, total + 1)

    def due(self):  # the test's hook: a real signal, delivered at a boundary of the run
        if next(calls) == stop:
            os.kill(os.getpid(), signal.SIGTERM)
        return real(self)

    monkeypatch.setattr(Checkpoint, "due", due)
    capsys.readouterr()
    b = tmp_path / "b.h5"
    assert main([*argv, "--out", str(b)]) == 143
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.startswith("hybrid: terminated (SIGTERM); step ") and "(--restart starts over)" in last
    step = int(last.split("step ")[1].split()[0])
    assert Path(last.split("in the checkpoint ")[1].split(";")[0]).is_file() and not b.exists()
    monkeypatch.setattr(Checkpoint, "due", real)
    assert main([*argv, "--out", str(b)]) == 0
    assert f"continuing from the checkpoint {b}.ckpt." in capsys.readouterr().err
    assert not list(tmp_path.glob("b.h5.ckpt*"))
    assert_same_h5(tmp_path / "a.h5", b)
    with h5py.File(b, "r") as f:
        assert f.attrs["resumed_from_step"] == step
    return step


# ---------------------------------------------------------------- hybrid lyapunov md / sph

def _lorenz(t, y):
    x1, x2, x3 = y[..., 0], y[..., 1], y[..., 2]
    return np.stack([10.0 * (x2 - x1), x1 * (28.0 - x3) - x2, x1 * x2 - 8.0 / 3.0 * x3], axis=-1)


def _lorenz_jvp(t, y, v):
    return v @ np.array([[-10.0, 10.0, 0.0], [28.0 - y[2], -1.0, -y[0]], [y[1], y[0], -8.0 / 3.0]]).T


def _spectrum_numbers(s) -> dict:
    return {k: getattr(s, k) for k in ("exponents", "errors", "local", "divergence", "observations",
                                       "y_start", "y_final")}


@pytest.mark.parametrize("method", ["satellite", "tangent"])
def test_lyapunov_run_resumes_exactly(method):
    """Every record of the core loop (divergence, observations, the start of measurement
    after a transient) continues exactly, satellites and tangent vectors alike."""
    from hybrid.core.lyapunov import LyapunovParams, lyapunov_spectrum

    p = LyapunovParams(dt=0.01, steps=200, renorm_every=5, transient=50, method=method, seed=2)
    y0 = np.array([1.0, 1.0, 20.0])

    def run(**kw):
        return lyapunov_spectrum(_lorenz, y0, p, jvp=_lorenz_jvp, divergence=lambda t, y: -(11.0 + 8.0 / 3.0),
                                 observe=lambda t, y: y ** 2, **kw)

    ref, states = capturing(run)
    assert len(states) == 50
    for k in (0, 9, 10, pick(1, 11, 49)):  # in the transient, at its end, in the measurement
        assert_same(_spectrum_numbers(ref), _spectrum_numbers(run(resume=states[k])))


def test_offset_scan_resumes_exactly():
    from hybrid.core.lyapunov import LyapunovParams, offset_scan

    p = LyapunovParams(dt=0.01, steps=80, renorm_every=5, seed=3)
    y0 = np.array([1.0, 1.0, 20.0])
    offsets = np.logspace(-9, -3, 4)

    def run(**kw):
        return offset_scan(_lorenz, y0, p, offsets=offsets, **kw)

    ref, states = capturing(run)
    assert len(states) == 4 * (16 + 1)
    for k in (15, 16, pick(2, 17, len(states))):  # the first offset's end, done, in a later one
        res = run(resume=states[k])
        assert_same([ref.spectra, ref.chosen, ref.window], [res.spectra, res.chosen, res.window])


def _lyapunov_numbers(results) -> list:
    out = []
    for r in results:
        summary = {k: v for k, v in r.summary.items() if k not in ("seconds", "report")}
        out.append({"spectrum": _spectrum_numbers(r.spectrum), "summary": summary, "offset": r.case.offset,
                    "scan": None if r.scan is None else r.scan.spectra})
    return out


def test_lyapunov_md_cases_resume_exactly():
    """``hybrid lyapunov md``: two cases (the second isokinetic, so the divergence series is
    covered) with the offset scan of ``--offset auto``, split at a random boundary of the second."""
    from hybrid.commands.lyapunov import MDCase, run_cases

    kw = dict(steps=32, renorm_every=2, equil=40, scan_steps=32)
    cases = [MDCase(label="fluid", transient=4, **kw),
             MDCase(label="iso", transient=0, rho=1.4, kT=0.5, isokinetic=True, **kw)]

    def run(**kw):
        return run_cases(cases, True, False, say=lambda text: None, **kw)

    ref, states = capturing(run)
    first = 13 * 17 + 18
    assert len(states) == first + 13 * 17 + 16
    for k in (pick(14, first, first + 13 * 17), pick(14, first + 13 * 17, len(states))):  # scan, spectrum
        assert_same(_lyapunov_numbers(ref), _lyapunov_numbers(run(resume=states[k])))


def test_lyapunov_md_subprocess_sigterm_exit_143_then_same_command_continues(tmp_path, capsys):
    """``hybrid lyapunov md`` in a process of its own, SIGTERM in its offset scan (as a batch
    system ends a job): exit 143 with one line and a checkpoint; other settings are refused
    (exit 2, the file kept); the same command then continues to the numbers of the
    uninterrupted run."""
    from hybrid.cli import main

    args = ["lyapunov", "md", "--equil", "40", "--renorm-every", "2", "--steps", "32", "--transient", "4",
            "--offset", "auto", "--scan-steps", "160"]
    assert main([*args, "--quiet", "--out", str(tmp_path / "a.h5")]) == 0
    out = tmp_path / "b.h5"
    # the first run's bar: the scan is stepping, inside the guard
    _, slot = terminate_when_running([*args, "--out", str(out)], tmp_path, "offset 1e-13")
    assert slot.is_file() and slot.name.startswith("b.h5.ckpt.") and not out.exists()

    assert main([*args, "--quiet", "--out", str(out), "--seed", "2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hybrid: error: cases.fluid.seed: checkpoint "), err
    assert slot.is_file()
    assert main([*args, "--quiet", "--out", str(out)]) == 0
    assert f"continuing from the checkpoint {slot}" in capsys.readouterr().err
    assert not list(tmp_path.glob("b.h5.ckpt*"))
    assert_same_h5(tmp_path / "a.h5", out)


def test_cli_lyapunov_sph_killed_and_resumed(tmp_path, monkeypatch, capsys):
    """``hybrid lyapunov sph``: the case's state holds the system's neighbour list."""
    cli_killed_and_resumed(tmp_path, monkeypatch, capsys, [
        "lyapunov", "sph", "--case", "e16k1", "--dr", "2.5", "--steps", "16", "--renorm-every", "1",
        "--transient", "2", "--quiet"], 15)


def test_sph_neighbour_list_state_makes_a_fresh_system_exact():
    """The sums depend on where the list was built and in which cell order (a fresh system
    differs in the last bits); :meth:`SPHSystem.set_state` gives back the same list."""
    from sph.ode import paper_gas

    system, y = paper_gas(2.5, 1.0, 16.0, 1)
    for _ in range(40):  # small Euler steps: the list outlives several evaluations
        y = y + 0.01 * system.rhs(0.0, y)
    restored, fresh = paper_gas(2.5, 1.0, 16.0, 1)[0], paper_gas(2.5, 1.0, 16.0, 1)[0]
    restored.set_state(system.get_state())
    differs = 0
    for _ in range(100):
        f = system.rhs(0.0, y)
        np.testing.assert_array_equal(restored.rhs(0.0, y), f)
        differs += not np.array_equal(fresh.rhs(0.0, y), f)
        y = y + 0.01 * f
    assert differs > 0 and restored.rebuilds == system.rebuilds


# ---------------------------------------------------------------- transport example (native Green-Kubo)

def test_transport_example_green_kubo_run_killed_and_resumed(tmp_path, monkeypatch):
    """A small native Green-Kubo run of examples/transport_coefficients.py (its ``run_gk``): SIGTERM
    at a random sample, then the same call continues and stores the uninterrupted numbers."""
    from types import SimpleNamespace

    from hybrid.commands import open_checkpoint
    from hybrid.core.checkpoint import Checkpoint, RunInterrupted

    spec = importlib.util.spec_from_file_location("transport_coefficients",
                                                  ROOT / "examples" / "transport_coefficients.py")
    tc = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tc)
    monkeypatch.setattr(tc, "EQUIL", 200)
    steps = 4 * 10 * 5 * tc.EVERY  # 4 blocks of 10 cutoffs of 5 samples
    args = SimpleNamespace(out=str(tmp_path / "gk.h5"), checkpoint_every=300.0, restart=False)

    def checkpoint(label, kind, params):
        return open_checkpoint(args, f"{args.out}.{label}", kind, params)

    def run(path, ckpt=checkpoint):
        with h5py.File(path, "a") as f:
            g = tc.run_gk(f, "native", 64, 1.0, 1.0, steps, False, 5 * tc.EVERY * tc.DT, ckpt)
            return {k: g[k][()] for k in g} | {k: v for k, v in g.attrs.items() if k != "seconds"}

    ref = run(tmp_path / "ref.h5", None)
    real, calls, stop = Checkpoint.due, itertools.count(1), pick(16, 1, steps // tc.EVERY)

    def due(self):
        if next(calls) == stop:
            os.kill(os.getpid(), signal.SIGTERM)
        return real(self)

    monkeypatch.setattr(Checkpoint, "due", due)
    with pytest.raises(RunInterrupted) as stopped:
        run(tmp_path / "gk.h5")
    assert stopped.value.step == stop * tc.EVERY and stopped.value.path.is_file()
    monkeypatch.setattr(Checkpoint, "due", real)
    assert_same(ref, run(tmp_path / "gk.h5"))
    assert not list(tmp_path.glob("gk.h5.*.ckpt*"))


# ---------------------------------------------------------------- hybrid demo crack (native engine)

CRACK = dict(height=20.0, length=50.0, crack_length=15.0, seeds=2, therm_time=5.5, strain_rate=0.01,
             max_strain=0.03, hold_at=0.015, hold_time=1.0)


def test_cli_crack_killed_and_resumed(tmp_path, monkeypatch, capsys, solid_kT001):
    """``hybrid demo crack``, two seeds: the Langevin thermalisation (two calls), the ramp, the
    hold (a new simulation with its own bath generator), the ledger and the tip history."""
    from hybrid.crack import CrackParams, run_crack, write
    from hybrid.provenance import provenance

    opts = {**CRACK, "solid": str(solid_kT001[0])}  # the strip on the kT = 0.01 lattice

    def reference(path):  # what the command writes, without its plots
        boundaries = []
        p = CrackParams(**opts)
        write(path, run_crack(p, at_boundary=lambda capture, step: boundaries.append(step)), p, provenance())
        return len(boundaries)

    argv = ["demo", "crack", "--json"] + [a for k, v in opts.items() for a in (f"--{k.replace('_', '-')}", str(v))]
    cli_killed_and_resumed(tmp_path, monkeypatch, capsys, argv, 17, reference)
    with h5py.File(tmp_path / "a.h5", "r") as f:
        assert f["seed_1/heat"][-1] != 0.0 and f["seed_1/t"].size >= 3


def test_crack_quasistatic_resumes_exactly():
    """The kT = 0 relaxations of ``--quasistatic`` at rising strain, split after the first."""
    from hybrid.crack import CrackParams, build_strip, material, quasistatic

    p = CrackParams(**CRACK, qs_step=0.01)
    strip = build_strip(p, material(p)["a"])
    ref, states = capturing(lambda **kw: quasistatic(p, strip, 0.01, 0.02, **kw))
    assert len(states) == 2
    assert_same(ref, quasistatic(p, strip, 0.01, 0.02, resume=states[0]))
