"""Checkpoints of a long run: its whole state in two alternating slots, resumable to the last bit.

A run loop holds a :class:`Checkpoint` beside its output file and, at each of its boundaries
(a coupling step, a block), asks :meth:`Checkpoint.due` whether to :meth:`~Checkpoint.save` its
state; the next invocation with the same ``kind`` and ``params`` :meth:`~Checkpoint.load` s it
and continues.  Resuming is exact when the state holds everything the next step reads:
positions, velocities, accumulators, step counters, neighbour-list reference positions and cell
order, and every random generator (``rng.bit_generator.state``).  ::

    ckpt = Checkpoint(out.with_name(out.name + ".ckpt"), "coupled-heat", params)
    state = ckpt.load()                       # None: start; a dict: continue from it
    with ckpt.guard():                        # SIGINT/SIGTERM now only set a flag
        while step < n:
            ...advance one block...
            if ckpt.due():
                ckpt.save(run.state(), step)  # raises RunInterrupted after a signal
    write_output(...)
    ckpt.discard()

Files.  The slots are two HDF5 files, ``PATH.0`` and ``PATH.1``; :meth:`~Checkpoint.save` writes
the older one whole through :func:`hybrid.core.atomic.h5_edit` (a fresh copy, fsynced, renamed
over), so writing costs the state's size and a kill at any moment leaves the other slot, and
usually the one being replaced too, readable.  Each slot records ``kind``, ``params`` (JSON;
nested dicts flattened to dotted names, so that a refusal names the leaf that differs),
``step``, a ``serial`` number (which slot is newer) and, written last, ``complete``;
:meth:`~Checkpoint.load` takes the complete slot of highest serial and ignores one that is
missing, unreadable or incomplete.

Layout ``hybrid-checkpoint/1`` of a slot::

    /           attrs: layout, kind, step, serial, utc, complete
    /params     JSON text of the params (a string dataset: no attribute size limit)
    /tree       JSON text of the state
    /arrays/<t> the state's arrays of dtype ``t`` (``f8``, ``i8``, ``b1``, ...) end to end, 1-D

``tree`` is the state as JSON text with each array replaced by ``{"__array__": [t, offset,
shape]}``: one dataset per dtype, so that a state of many small arrays (block sums) is written
as a few HDF5 objects (creating one costs about a millisecond) and arrays come back in native
byte order.  JSON keeps
Python ints of any size (a PCG64 state has 128-bit ones), floats to the last bit (``repr``
round-trips, NaN and infinities included), bools, strings and None; tuples come back as lists and
numpy scalars as Python numbers of the same value.

Signals.  Inside :meth:`~Checkpoint.guard` (main thread only) the first SIGINT or SIGTERM is only
recorded: :meth:`~Checkpoint.due` turns true, the loop saves at its next boundary and
:meth:`~Checkpoint.save` raises :class:`RunInterrupted`, a ``KeyboardInterrupt`` carrying the
signal, step and slot file, for the command line to report (exit 128 + signal).  A second
signal stops at once (the last checkpoint stays), for a person who does not want to wait for
the boundary.
"""

from __future__ import annotations

import contextlib
import datetime
import json
import math
import signal
import threading
import time
from pathlib import Path

import h5py
import numpy as np

from hybrid.core.atomic import h5_edit

LAYOUT = "hybrid-checkpoint/1"
_ARRAY = "__array__"


class CheckpointMismatch(ValueError):
    """A checkpoint from another kind of run or other parameters (one line naming the first)."""


class RunInterrupted(KeyboardInterrupt):
    """A run stopped by a signal after its checkpoint was written (``path``; None if none yet)."""

    def __init__(self, signum: int, step: int | None, path: Path | None):
        super().__init__(signum, step, path)
        self.signum, self.step, self.path = signum, step, path


def _encode(obj, pools: dict, where: str):
    """``obj`` as JSON-ready data, its numpy arrays appended to ``pools`` (dtype name -> parts)."""
    if isinstance(obj, dict):
        out = {}
        for key, val in obj.items():
            if not isinstance(key, str) or key == _ARRAY:
                raise TypeError(f"checkpoint state: key {key!r} at {where or '/'} must be a str "
                                f"other than {_ARRAY!r}")
            out[key] = _encode(val, pools, f"{where}/{key}")
        return out
    if isinstance(obj, (list, tuple)):
        return [_encode(v, pools, f"{where}/{i}") for i, v in enumerate(obj)]
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind not in "biufc":
            raise TypeError(f"checkpoint state: array {where} has dtype {obj.dtype}, "
                            "numbers or bools only")
        name = f"{obj.dtype.kind}{obj.dtype.itemsize}"
        pool = pools.setdefault(name, {"parts": [], "size": 0})
        pool["parts"].append(obj.ravel())
        pool["size"] += obj.size
        return {_ARRAY: [name, pool["size"] - obj.size, list(obj.shape)]}
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj)
    if obj is None or isinstance(obj, str):
        return obj
    raise TypeError(f"checkpoint state: {where} is a {type(obj).__name__}; "
                    "arrays, numbers, bools, str, None, dict and list only")


def _decode(obj, pools: dict):
    if isinstance(obj, dict):
        if set(obj) == {_ARRAY}:
            name, offset, shape = obj[_ARRAY]
            return pools[name][offset:offset + math.prod(shape)].reshape(shape).copy()
        return {k: _decode(v, pools) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_decode(v, pools) for v in obj]
    return obj


def _flat(params: dict, prefix: str = "") -> dict:
    """Nested dicts flattened to dotted names: ``{"channel": {"nx": 8}}`` -> ``{"channel.nx": 8}``."""
    out = {}
    for key, val in params.items():
        if isinstance(val, dict) and val:
            out.update(_flat(val, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = val
    return out


def _normal(params: dict) -> dict:
    """``params`` flattened (:func:`_flat`) and as they read back from JSON, so that a stored and
    a fresh copy compare equal and a difference is named by its leaf."""
    return json.loads(json.dumps(_flat(params), default=lambda o: o.tolist() if hasattr(o, "tolist")
                                 else str(o)))


def _same(a, b) -> bool:
    """Equal JSON values; a bool never equals a number, NaN equals NaN (an unset value)."""
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return isinstance(a, bool) == isinstance(b, bool) and a == b


class Checkpoint:
    """The checkpoint of one run: slots ``PATH.0`` and ``PATH.1``, for runs of ``kind`` and ``params``.

    ``every_s``: seconds of wall time between two saves that :meth:`due` asks for (0: at every
    boundary; ``math.inf``: only after a signal).
    """

    def __init__(self, path, kind: str, params: dict, every_s: float = 300.0):
        if not every_s >= 0:
            raise ValueError(f"checkpoint_every: must be >= 0 seconds, got {every_s}")
        self.path = Path(path)
        self.kind = str(kind)
        self.params = _normal(params)
        self.every_s = float(every_s)
        self.slots = (self.path.with_name(self.path.name + ".0"),
                      self.path.with_name(self.path.name + ".1"))
        #: Step of the slot last loaded or saved (None before either).
        self.step: int | None = None
        #: Slot file last loaded or saved.
        self.latest: Path | None = None
        self._serial = 0
        self._next = 0
        self._last = time.monotonic()
        self._signal: int | None = None

    # ------------------------------------------------------------------ reading

    def _read_head(self, slot: Path) -> dict | None:
        """Attributes of a complete slot, or None (missing, unreadable, incomplete, foreign)."""
        try:
            with h5py.File(slot, "r") as f:
                a = f.attrs
                if a.get("layout") != LAYOUT or not a.get("complete", False):
                    return None
                return {"kind": str(a["kind"]), "params": json.loads(f["params"].asstr()[()]),
                        "step": int(a["step"]), "serial": int(a["serial"])}
        except (OSError, KeyError, ValueError):
            return None

    def _check(self, slot: Path, head: dict) -> None:
        if head["kind"] != self.kind:
            raise CheckpointMismatch(
                f"kind: checkpoint {slot} was written with {head['kind']!r}, this run has "
                f"{self.kind!r} (--restart starts over)")
        old, new = head["params"], self.params
        for key in list(new) + [k for k in old if k not in new]:
            if key not in old or key not in new or not _same(old[key], new[key]):
                a, b = (json.dumps(d[key]) if key in d else "no value" for d in (old, new))
                raise CheckpointMismatch(f"{key}: checkpoint {slot} was written with {a}, "
                                         f"this run has {b} (--restart starts over)")

    def load(self) -> dict | None:
        """The state of the newest complete slot, or None when there is none.

        Raises :class:`CheckpointMismatch` when that slot is from another kind or other params.
        """
        heads = [(h["serial"], i, h) for i, s in enumerate(self.slots)
                 if (h := self._read_head(s)) is not None]
        if not heads:
            return None
        for serial, i, head in sorted(heads, reverse=True):
            slot = self.slots[i]
            self._check(slot, head)
            try:
                with h5py.File(slot, "r") as f:
                    pools = {name: f["arrays"][name][()] for name in f["arrays"]}
                    tree = json.loads(f["tree"].asstr()[()])
            except (OSError, KeyError, ValueError):
                continue  # damaged below its header: fall back to the other slot
            self._serial, self._next = serial, 1 - i
            self.step, self.latest = head["step"], slot
            self._last = time.monotonic()
            return _decode(tree, pools)
        return None

    # ------------------------------------------------------------------ writing

    def due(self) -> bool:
        """True once ``every_s`` of wall time passed since the last save (or load), or after a signal."""
        return self._signal is not None or time.monotonic() - self._last >= self.every_s

    def save(self, state: dict, step: int) -> None:
        """Write ``state`` at ``step`` into the older slot, whole or not at all.

        Then raises :class:`RunInterrupted` if a stop signal was received meanwhile.
        """
        pools: dict = {}
        tree = json.dumps(_encode(state, pools, ""), allow_nan=True)
        slot = self.slots[self._next]
        with h5_edit(slot, new=True) as f:
            g = f.create_group("arrays")
            for name, pool in pools.items():
                dtype = pool["parts"][0].dtype.newbyteorder("=")
                g.create_dataset(name, data=np.concatenate(pool["parts"]).astype(dtype, copy=False))
            f.create_dataset("params", data=json.dumps(self.params))
            f.create_dataset("tree", data=tree)
            f.attrs.update({"layout": LAYOUT, "kind": self.kind, "step": int(step),
                            "serial": self._serial + 1,
                            "utc": datetime.datetime.now(datetime.timezone.utc).isoformat()})
            f.flush()
            f.attrs["complete"] = True
        self._serial += 1
        self._next = 1 - self._next
        self.step, self.latest = int(step), slot
        self._last = time.monotonic()
        if self._signal is not None:
            raise RunInterrupted(self._signal, self.step, slot)

    def discard(self) -> None:
        """Remove both slots (and temporary copies a killed writer left behind)."""
        for slot in self.slots:
            slot.unlink(missing_ok=True)
            for tmp in slot.parent.glob(f".{slot.name}.*.tmp"):
                tmp.unlink(missing_ok=True)
        self.step = self.latest = None
        self._serial, self._next = 0, 0

    # ------------------------------------------------------------------ signals

    def _on_signal(self, signum, frame):
        if self._signal is not None:  # the second one: stop now, the last checkpoint stays
            raise RunInterrupted(signum, self.step, self.latest)
        self._signal = signum

    @contextlib.contextmanager
    def guard(self):
        """While active, SIGINT and SIGTERM only record the signal; the loop saves and stops.

        A signal recorded but not yet acted on when the block ends is raised as
        :class:`RunInterrupted` with the last saved step.  Off the main thread: no effect.
        """
        if threading.current_thread() is not threading.main_thread():
            yield self
            return
        previous = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            yield self
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)
        if self._signal is not None:
            raise RunInterrupted(self._signal, self.step, self.latest)
