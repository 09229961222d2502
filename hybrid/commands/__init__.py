"""Subcommands of the ``hybrid`` CLI, one module per top-level command.

The two checks below run before any work starts, so that a mistyped path costs
one line and exit 2 (:mod:`hybrid.cli`) instead of a finished run with nowhere to
write it, or a traceback from deep inside h5py.
"""

from __future__ import annotations

import os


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
