"""Crash-safe edits of HDF5 files: every change lands whole or not at all.

:func:`h5_edit` yields an ``h5py.File`` on a copy of the file (``.<name>.<pid>.tmp`` beside
it); on success the copy is flushed, fsynced and renamed over the original with
:func:`os.replace`, which is atomic, and the directory entry is fsynced too.  A process
killed at any moment leaves either the old file or the new one, never a half-written one.
One writer per file at a time.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from pathlib import Path

import h5py


@contextlib.contextmanager
def h5_edit(path, new: bool = False):
    """Yield an ``h5py.File`` on a copy of ``path`` (a fresh file if ``new``); commit on success."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        if not new:
            shutil.copyfile(path, tmp)
        with h5py.File(tmp, "w" if new else "r+") as f:
            yield f
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    finally:
        tmp.unlink(missing_ok=True)
