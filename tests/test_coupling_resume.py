"""Coupled demos killed part-way and resumed end with the numbers of the uninterrupted run, bit for bit.

A run is stopped by a real SIGTERM at a random coupling step (in this process through the
checkpoint's signal guard, or sent to a ``hybrid demo`` subprocess), resumed from its
checkpoint, and compared with the same run uninterrupted: every measured value, profile, block
flux and ledger row.  A checkpoint write that dies half-way leaves the previous one, and the run
resumed from it is exact too.  The edge force is a cheap unrefined fit: exactness does not depend
on its quality.
"""

from __future__ import annotations

import itertools
import math
import os
import signal
from pathlib import Path

import h5py
import numba
import numpy as np
import pytest
from bitwise import assert_bitwise
from sigterm import terminate_when_running

from coupling.channel import ChannelParams
from coupling.experiments import CouetteDemo, HeatDemo, run_couette, run_heat
from coupling.walls import fit_boundary_force
from hybrid.cli import main
from hybrid.commands.demo import edge_force_cache, store_edge_force
from hybrid.core.checkpoint import Checkpoint, RunInterrupted

#: The tiny channel of ``hybrid demo ... --quick`` with the options of :data:`CLI`.
CHANNEL = ChannelParams(nx=8, md_height=11.0, sph_rows=8, buffer=2.5)
CLI = ["--quick", "--blocks", "4", "--block-time", "1", "--nx", "8", "--md-height", "11",
       "--sph-rows", "8", "--buffer", "2.5"]
HEAT = HeatDemo(channel=CHANNEL, blocks=4, block_time=1.0, warmup=5.0)
COUETTE = CouetteDemo(channel=CHANNEL, runs=2, startup_time=2.0, sample_time=1.0, settle=1.0, blocks=4,
                      block_time=1.0)
RNG = np.random.default_rng(14)


def _steps(t: float) -> int:
    return int(round(t / CHANNEL.h))


#: Coupling steps the two runs take: warm-up and blocks; start-ups, settling and blocks.
HEAT_STEPS = _steps(HEAT.warmup) + HEAT.blocks * _steps(HEAT.block_time)
STARTUP_STEPS = int(round(COUETTE.startup_time / COUETTE.sample_time)) * _steps(COUETTE.sample_time)
COUETTE_STEPS = (COUETTE.runs * STARTUP_STEPS + _steps(COUETTE.settle)
                 + COUETTE.blocks * _steps(COUETTE.block_time))


@pytest.fixture(scope="module")
def edge(tmp_path_factory):
    """A cheap edge force, and a demo cache holding it where ``--quick`` looks."""
    bf = fit_boundary_force(1.0, 1.0, iterations=0, n_atoms=100, steps=2000, equil=500)
    cache = tmp_path_factory.mktemp("edge")
    store_edge_force(bf, edge_force_cache(1.0, 1.0, cache, quick=True))
    return bf, cache


@pytest.fixture(scope="module")
def heat_reference(edge):
    return run_heat(HEAT, edge[0])


def _numbers(res: dict) -> dict:
    """What a run measured (the ledger as its arrays; the parameter record left out)."""
    return {k: v for k, v in res.items() if k not in ("ledger", "demo")} | {"ledger": res["ledger"].as_dict()}


def _leg(run, demo, bf, path: Path, stop_at: int | None):
    """Run (or resume) under the checkpoint ``path``; SIGTERM arrives in this leg's coupling step
    ``stop_at``.  Returns the result, or the RunInterrupted that stopped it."""
    ck = Checkpoint(path, "test", {"demo": demo.todict()}, every_s=math.inf)
    state = ck.load()
    calls, due = itertools.count(1), ck.due

    def due_with_signal():  # the test hook: a real signal, delivered mid-run
        if next(calls) == stop_at:
            os.kill(os.getpid(), signal.SIGTERM)
        return due()

    ck.due = due_with_signal
    try:
        with ck.guard():
            return run(demo, bf, checkpoint=ck, resume=state)
    except RunInterrupted as exc:
        return exc


def test_heat_killed_at_a_random_step_resumes_bit_for_bit(edge, heat_reference, tmp_path):
    stop = int(RNG.integers(1, HEAT_STEPS + 1))
    stopped = _leg(run_heat, HEAT, edge[0], tmp_path / "heat.ckpt", stop)
    assert isinstance(stopped, RunInterrupted) and stopped.signum == signal.SIGTERM
    assert stopped.step == stop and stopped.path.is_file()
    resumed = _leg(run_heat, HEAT, edge[0], tmp_path / "heat.ckpt", None)
    assert_bitwise(_numbers(heat_reference), _numbers(resumed))


def test_couette_kill_and_a_write_killed_half_way_resume_bit_for_bit(edge, tmp_path, monkeypatch):
    bf, path = edge[0], tmp_path / "couette.ckpt"
    reference = run_couette(COUETTE, bf)
    first = int(RNG.integers(STARTUP_STEPS + 1, 2 * STARTUP_STEPS))  # inside the second start-up
    stopped = _leg(run_couette, COUETTE, bf, path, first)
    assert isinstance(stopped, RunInterrupted) and stopped.step == first
    # the next checkpoint, in the steady blocks, dies half-way through its write
    real, created = h5py.Group.create_dataset, itertools.count()

    def dies(self, name, **kw):
        if next(created) == 1:  # after the first of its datasets
            raise OSError("killed while writing the checkpoint")
        return real(self, name, **kw)

    monkeypatch.setattr(h5py.Group, "create_dataset", dies)
    with pytest.raises(OSError, match="killed while writing"):
        _leg(run_couette, COUETTE, bf, path, COUETTE_STEPS - first - 10)  # in the steady blocks
    monkeypatch.undo()
    assert not list(tmp_path.glob(".*.tmp"))
    ck = Checkpoint(path, "test", {"demo": COUETTE.todict()})
    assert ck.load() is not None and ck.step == first
    resumed = _leg(run_couette, COUETTE, bf, path, None)
    assert_bitwise(_numbers(reference), _numbers(resumed))


def test_cli_sigterm_exit_143_then_same_command_continues(edge, heat_reference, tmp_path, capsys):
    """``hybrid demo coupled-heat`` in a subprocess: SIGTERM mid-run, exit 143 and a checkpoint; the
    same command refuses other parameters, then continues to the uninterrupted numbers."""
    out = tmp_path / "heat.h5"
    threads = ["--threads", str(numba.get_num_threads())]
    args = ["demo", "coupled-heat", *CLI, "--cache", str(edge[1]), "--out", str(out)]
    # the bar: the run is stepping, inside the signal guard
    step, slot = terminate_when_running([*threads, *args], tmp_path, "coupled heat")
    assert 1 <= step <= HEAT_STEPS and slot.is_file() and slot.name.startswith("heat.h5.ckpt.")
    assert not out.exists()

    assert main([*args, "--hot", "1.3"]) == 2  # other parameters: refused, file kept
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"hybrid: error: demo.kT_hot: checkpoint {slot} was "
                                               "written with 1.2, this run has 1.3"), err
    assert slot.is_file()

    assert main([*threads, *args]) == 0  # in process, at the same thread count (restored after it)
    err = capsys.readouterr().err
    assert f"continuing from the checkpoint {slot} (step {step})" in err
    assert not list(tmp_path.glob("heat.h5.ckpt*"))  # removed once the output is written
    ref = heat_reference
    with h5py.File(out, "r") as f:
        assert_bitwise({k: ref["values"][k] for k in f["values"].attrs},
                       {k: f["values"].attrs[k] for k in f["values"].attrs})
        for zone in ("md", "sph"):
            assert_bitwise(ref[zone], {k: f[zone][k][()] for k in f[zone]})
        assert_bitwise(ref["flux_blocks"], {k: f["flux_blocks"][k][()] for k in f["flux_blocks"]})
        assert_bitwise(ref["ledger"].as_dict(), {k: f["ledger"][k][()] for k in f["ledger"]})
        assert f.attrs["summary"] == "\n".join(ref["summary"]) and f.attrs["resumed_from_step"] == step
