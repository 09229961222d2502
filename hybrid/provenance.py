"""Provenance of a run: versions, git revision, command line and UTC time.

Every HDF5 file the toolkit writes records :func:`provenance` as attributes, so a
result can be traced to the code and libraries that produced it.
"""

from __future__ import annotations

import datetime as _dt
import platform
import shlex
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np

from hybrid import __version__


def utc_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _git_revision() -> str:
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True,
                             timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return rev + ("+dirty" if dirty else "")


def _lammps_version() -> str:
    try:
        from hybrid.lammps import lammps_version

        return lammps_version()
    except ImportError as exc:
        return f"not available ({exc})"


def provenance(command_line: str | None = None) -> dict:
    """Versions, git revision, command line and UTC time of this invocation."""
    import numba

    return {
        "utc": utc_now(),
        "command_line": command_line if command_line is not None else shlex.join(sys.argv),
        "hybrid": __version__,
        "git_revision": _git_revision(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "h5py": h5py.__version__,
        "hdf5": h5py.version.hdf5_version,
        "lammps": _lammps_version(),
        "platform": platform.platform(),
    }


def cpu_name() -> str:
    """CPU model from /proc/cpuinfo (Linux), else the platform's machine name."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.machine()
