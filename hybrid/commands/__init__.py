"""Subcommands of the ``hybrid`` CLI, one module per top-level command.

The two checks below run before any work starts, so that a mistyped path costs
one line and exit 2 (:mod:`hybrid.cli`) instead of a finished run with nowhere to
write it, or a traceback from deep inside h5py.  The checkpoint options and their
opening are shared by every long run (:mod:`hybrid.core.checkpoint`).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path


def check_output(path, name: str) -> None:
    """``path`` (option ``name``) can be written: its directory exists, is writable, and it is not a directory."""
    if path is None:
        return
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise ValueError(f"{name}: must be a file name, got the directory {path}")
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"{name}: directory {folder} does not exist (for {path})")
    if not os.access(folder, os.W_OK) or (os.path.exists(path) and not os.access(path, os.W_OK)):
        raise ValueError(f"{name}: {path} is not writable")


def check_hdf5_input(path, name: str) -> None:
    """``path`` (option ``name``) is an existing HDF5 file (what is inside is the reader's business)."""
    import h5py

    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{name}: {path}: no such file")
    if os.path.isdir(path) or not h5py.is_hdf5(path):
        raise ValueError(f"{name}: {path}: not an HDF5 file")


def _seconds(text: str) -> float:
    """``--checkpoint-every``'s value: seconds >= 0 (argparse reports a bad one in one line)."""
    import argparse

    try:
        val = float(text)
    except ValueError:
        val = float("nan")
    if not val >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0 seconds, got {text}")
    return val


def add_checkpoint_options(p) -> None:
    """``--checkpoint-every SECONDS`` and ``--restart`` on the parser ``p`` of a long run."""
    p.add_argument("--checkpoint-every", type=_seconds, default=300.0, metavar="SECONDS",
                   help="wall time between two checkpoints beside --out (OUT.ckpt.0/.1); one is "
                        "also written at SIGINT/SIGTERM and the same command continues from it "
                        "(default 300)")
    p.add_argument("--restart", action="store_true",
                   help="discard the checkpoint of --out and start over")
    # an interrupt outside the checkpointed loop (edge-force fit, writing the output)
    p.set_defaults(on_interrupt="a checkpoint beside --out, if one was written, is kept; the same "
                                "command continues from it")


def open_checkpoint(args, out, kind: str, params: dict):
    """The checkpoint of output ``out`` and the state to continue from (None: a fresh start).

    ``--restart`` discards it first; a checkpoint of other ``kind`` or ``params`` is refused
    (:class:`~hybrid.core.checkpoint.CheckpointMismatch`, exit 2).  A continuation says so on stderr.
    """
    from hybrid.core.checkpoint import Checkpoint

    out = Path(out)
    ckpt = Checkpoint(out.with_name(out.name + ".ckpt"), kind, params, args.checkpoint_every)
    if args.restart:
        ckpt.discard()
    state = ckpt.load()
    if state is not None:
        print(f"hybrid: continuing from the checkpoint {ckpt.latest} (step {ckpt.step})",
              file=sys.stderr, flush=True)
    return ckpt, state
