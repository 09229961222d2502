"""Subcommands of the ``hybrid`` CLI, one module per top-level command.

The checks below run before any work starts, so that a mistyped path costs
one line and exit 2 (:mod:`hybrid.cli`) instead of a finished run with nowhere to
write it, or a traceback from deep inside h5py.  The checkpoint options and their
opening are shared by every long run (:mod:`hybrid.core.checkpoint`).

Every command that runs atoms takes the one engine switch :func:`add_engine_option`
(``--engine native|lammps``), checked by :func:`checked_engine`; those commands also run
under ``mpirun -np K`` with the LAMMPS engine (:mod:`hybrid.lammps.parallel`).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path


#: The engines of every run with atoms.
ENGINES = ("native", "lammps")


def add_engine_option(parser, mpi: bool = True) -> None:
    """``--engine native|lammps`` (default native); with ``mpi`` the command may run under ``mpirun``."""
    parser.add_argument("--engine", default="native",
                        help="native (this package's MD, threads: --threads) or lammps (LAMMPS through its "
                             "Python module" + ("; under mpirun -np K its atoms are spread over K ranks"
                                                if mpi else "") + ") (default native)")
    parser.set_defaults(mpi=mpi)


def checked_engine(engine: str) -> str:
    """``engine`` if it names an engine that can run here (one-line ``ValueError`` otherwise)."""
    if engine not in ENGINES:
        raise ValueError(f"engine: must be one of {', '.join(ENGINES)}, got {engine!r}")
    from hybrid.lammps.parallel import check_serial

    check_serial(engine)
    if engine == "lammps":
        try:
            from hybrid.lammps import load_mpi

            load_mpi()
        except ImportError as exc:
            raise ValueError(f"engine: 'lammps' is not available here: {exc}") from None
    return engine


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
