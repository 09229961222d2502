"""hybrid.core.checkpoint: exact round trip (RNG states too), refusal of other runs' files,
a write killed half-way or a damaged slot leaving the previous slot, signals inside guard()."""

from __future__ import annotations

import math
import os
import signal
import struct

import h5py
import numpy as np
import pytest

from hybrid.core.checkpoint import Checkpoint, CheckpointMismatch, RunInterrupted

PARAMS = {"n": 64, "dt": 0.005, "seed": 7, "thermostat": True, "mode": "heat",
          "wall": {"kind": "diffuse", "kT": 1.2}}


def _state(seed: int = 1) -> dict:
    rng = np.random.default_rng(seed)
    rng.normal(size=5)
    mt = np.random.Generator(np.random.MT19937(seed))
    mt.random(3)
    return {
        "x": rng.normal(size=(7, 2)), "ids": np.arange(5, dtype=np.int64),
        "mask": np.array([True, False, True]), "key": np.arange(4, dtype=np.uint32),
        "z": np.array([1 + 2j]), "scalar": np.float64(0.1) + np.zeros(()),
        "empty": np.zeros((0, 2)),
        "step": 12345, "big": 2**127 + 3, "t": 0.1 + 0.2, "nan": math.nan, "inf": -math.inf,
        "negzero": -0.0, "flag": False, "unset": None, "name": "zone-a", "npint": np.int64(-4),
        "blocks": [np.ones(3), {"sum": 2.5, "n": 3}, [1, 2.0, "three"]],
        "rng": rng.bit_generator.state, "mt": mt.bit_generator.state,
        "zones": {"md": {"x": np.linspace(0, 1, 4)}, "sph": {}},
    }


def _assert_equal(a, b, where="state"):
    """Same structure, types and bits (NaN == NaN, -0.0 != 0.0)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), where
        for k in a:
            _assert_equal(a[k], b[k], f"{where}/{k}")
    elif isinstance(a, (list, tuple)):
        assert isinstance(b, list) and len(a) == len(b), where
        for i, (u, v) in enumerate(zip(a, b)):
            _assert_equal(u, v, f"{where}/{i}")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, where
        assert a.tobytes() == b.tobytes(), where
    else:
        assert type(b) is {np.int64: int, np.float64: float}.get(type(a), type(a)), where
        if isinstance(a, float):
            assert struct.pack("<d", a) == struct.pack("<d", b), where
        else:
            assert a == b, where


def test_round_trip_is_exact_and_rng_continues(tmp_path):
    big = {**PARAMS, "table": list(np.linspace(0, 1, 20_000))}  # JSON beyond HDF5's 64 kB attributes
    ck = Checkpoint(tmp_path / "out.h5.ckpt", "demo", big)
    assert ck.load() is None
    state = _state()
    state["many"] = [{"a": np.full(i % 3, float(i)), "t": float(i)} for i in range(3000)]
    ck.save(state, step=40)
    back = Checkpoint(tmp_path / "out.h5.ckpt", "demo", dict(big)).load()
    _assert_equal(state, back)
    # the restored generators continue with the very draws the originals give
    for key, bitgen in (("rng", np.random.PCG64), ("mt", np.random.MT19937)):
        fresh, orig = bitgen(), bitgen()
        fresh.state, orig.state = back[key], state[key]
        np.testing.assert_array_equal(np.random.Generator(fresh).normal(size=9),
                                      np.random.Generator(orig).normal(size=9))


def test_slots_alternate_and_load_takes_newest(tmp_path):
    ck = Checkpoint(tmp_path / "c", "demo", PARAMS)
    for step in (10, 20, 30):
        ck.save({"step": step, "x": np.full(3, float(step))}, step)
    assert ck.slots[0].is_file() and ck.slots[1].is_file()
    with h5py.File(ck.slots[0]) as f0, h5py.File(ck.slots[1]) as f1:
        assert sorted([f0.attrs["step"], f1.attrs["step"]]) == [20, 30]
    again = Checkpoint(tmp_path / "c", "demo", PARAMS)
    assert again.load()["step"] == 30 and again.step == 30
    again.save({"step": 40}, 40)  # overwrites the older slot (step 20), keeps 30
    with h5py.File(ck.slots[0]) as f0, h5py.File(ck.slots[1]) as f1:
        assert sorted([f0.attrs["step"], f1.attrs["step"]]) == [30, 40]
    again.discard()
    assert not any(s.exists() for s in ck.slots) and Checkpoint(tmp_path / "c", "demo", PARAMS).load() is None


@pytest.mark.parametrize("change, first", [
    ({"dt": 0.004}, "dt"), ({"seed": 8, "n": 100}, "n"), ({"thermostat": 1}, "thermostat"),
    ({"extra": 1}, "extra"), (None, "mode"), ({"wall": {"kind": "diffuse", "kT": 1.3}}, "wall.kT"),
])
def test_other_parameters_are_refused_naming_the_first(tmp_path, change, first):
    Checkpoint(tmp_path / "c", "demo", PARAMS).save({"a": 1}, 1)
    params = dict(PARAMS)
    if change is None:
        del params["mode"]
    else:
        params.update(change)
    with pytest.raises(CheckpointMismatch) as err:
        Checkpoint(tmp_path / "c", "demo", params).load()
    msg = str(err.value)
    assert msg.startswith(f"{first}: checkpoint {tmp_path / 'c'}.0 was written with ")
    assert msg.endswith("(--restart starts over)") and "\n" not in msg
    assert isinstance(err.value, ValueError)


def test_other_kind_is_refused(tmp_path):
    Checkpoint(tmp_path / "c", "lyapunov-md", PARAMS).save({"a": 1}, 1)
    with pytest.raises(CheckpointMismatch, match=r"^kind: .*'lyapunov-md', this run has 'demo'"):
        Checkpoint(tmp_path / "c", "demo", PARAMS).load()


def test_write_killed_half_way_leaves_previous_slot(tmp_path, monkeypatch):
    ck = Checkpoint(tmp_path / "c", "demo", PARAMS)
    ck.save({"step": 1, "x": np.ones(4)}, 1)
    ck.save({"step": 2, "x": np.full(4, 2.0)}, 2)
    real = h5py.Group.create_dataset
    calls = []

    def dies_on_second(self, name, **kw):
        calls.append(name)
        if len(calls) == 2:
            raise OSError("simulated kill while writing")
        return real(self, name, **kw)

    monkeypatch.setattr(h5py.Group, "create_dataset", dies_on_second)
    with pytest.raises(OSError, match="simulated kill"):
        ck.save({"step": 3, "x": np.full(4, 3.0), "y": np.zeros(2)}, 3)
    monkeypatch.undo()
    assert not list(tmp_path.glob(".*.tmp"))
    back = Checkpoint(tmp_path / "c", "demo", PARAMS)
    assert back.load()["step"] == 2
    # the failed save did not advance the slots: the next one replaces step 1, not step 2
    ck.save({"step": 3}, 3)
    assert Checkpoint(tmp_path / "c", "demo", PARAMS).load()["step"] == 3
    ck.slots[0].unlink() if ck.latest == ck.slots[1] else ck.slots[1].unlink()
    assert Checkpoint(tmp_path / "c", "demo", PARAMS).load()["step"] == 3


@pytest.mark.parametrize("damage", ["truncate", "incomplete"])
def test_damaged_newest_slot_falls_back_to_the_other(tmp_path, damage):
    ck = Checkpoint(tmp_path / "c", "demo", PARAMS)
    ck.save({"step": 1, "x": np.arange(1000.0)}, 1)
    ck.save({"step": 2, "x": np.arange(1000.0) * 2}, 2)
    newest = ck.latest
    if damage == "truncate":  # a file cut short, as by a full disk or a copy killed half-way
        size = newest.stat().st_size
        with open(newest, "r+b") as fh:
            fh.truncate(size // 2)
    else:
        with h5py.File(newest, "r+") as f:
            f.attrs["complete"] = False
    back = Checkpoint(tmp_path / "c", "demo", PARAMS)
    state = back.load()
    assert state["step"] == 1 and back.step == 1
    np.testing.assert_array_equal(state["x"], np.arange(1000.0))
    back.save({"step": 2}, 2)  # writes over the damaged slot, keeping the good one
    assert back.latest == newest and Checkpoint(tmp_path / "c", "demo", PARAMS).load()["step"] == 2


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_signal_in_guard_saves_at_the_boundary_then_stops(tmp_path, signum):
    ck = Checkpoint(tmp_path / "c", "demo", PARAMS, every_s=math.inf)
    before = signal.getsignal(signum)
    done = []
    with pytest.raises(RunInterrupted) as err:
        with ck.guard():
            for step in range(1, 6):
                done.append(step)
                if step == 3:
                    os.kill(os.getpid(), signum)  # arrives mid-block: the block still finishes
                assert ck.due() == (step >= 3)
                if ck.due():
                    ck.save({"step": step}, step)
    assert done == [1, 2, 3]
    assert (err.value.signum, err.value.step, err.value.path) == (signum, 3, ck.slots[0])
    assert isinstance(err.value, KeyboardInterrupt)
    assert signal.getsignal(signum) is before
    assert Checkpoint(tmp_path / "c", "demo", PARAMS).load() == {"step": 3}


def test_second_signal_stops_at_once_keeping_the_last_checkpoint(tmp_path):
    ck = Checkpoint(tmp_path / "c", "demo", PARAMS, every_s=math.inf)
    ck.save({"step": 1}, 1)
    with pytest.raises(RunInterrupted) as err:
        with ck.guard():
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGTERM)
            raise AssertionError("the second signal did not stop the block")
    assert (err.value.signum, err.value.step, err.value.path) == (signal.SIGTERM, 1, ck.slots[0])


def test_due_follows_the_wall_clock_interval(tmp_path, monkeypatch):
    import hybrid.core.checkpoint as cp

    now = [1000.0]
    monkeypatch.setattr(cp.time, "monotonic", lambda: now[0])
    ck = Checkpoint(tmp_path / "c", "demo", PARAMS, every_s=300)
    now[0] += 299.0
    assert not ck.due()
    now[0] += 1.0
    assert ck.due()
    ck.save({}, 1)
    assert not ck.due()
    assert Checkpoint(tmp_path / "c", "demo", PARAMS, every_s=0).due()
    with pytest.raises(ValueError, match=r"^checkpoint_every: must be >= 0 seconds, got -1"):
        Checkpoint(tmp_path / "c", "demo", PARAMS, every_s=-1)


def test_command_line_restart_discards_and_a_continuation_says_so(tmp_path, capsys):
    from argparse import Namespace

    from hybrid.cli import main
    from hybrid.commands import open_checkpoint

    out = tmp_path / "run.h5"
    keep, restart = Namespace(restart=False, checkpoint_every=300.0), Namespace(restart=True, checkpoint_every=1.0)
    ck, state = open_checkpoint(keep, out, "demo", PARAMS)
    assert state is None and ck.path == tmp_path / "run.h5.ckpt" and ck.every_s == 300.0
    ck.save({"step": 5}, 5)
    assert open_checkpoint(keep, out, "demo", PARAMS)[1] == {"step": 5}
    assert f"continuing from the checkpoint {ck.slots[0]} (step 5)" in capsys.readouterr().err
    ck, state = open_checkpoint(restart, out, "demo", {**PARAMS, "n": 100})  # other params: no refusal
    assert state is None and not any(s.exists() for s in ck.slots)
    with pytest.raises(SystemExit) as exc:
        main(["demo", "coupled-heat", "--checkpoint-every", "-1"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--checkpoint-every: must be >= 0 seconds, got -1" in err[0]
