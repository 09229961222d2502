"""Subcommands of the ``hybrid`` CLI, one module per top-level command.

The checks below run before any work starts, so that a mistyped path costs
one line and exit 2 (:mod:`hybrid.cli`) instead of a finished run with nowhere to
write it, or a traceback from deep inside h5py.

Every command that runs atoms takes the one engine switch :func:`add_engine_option`
(``--engine native|lammps``), checked by :func:`checked_engine`; those commands also run
under ``mpirun -np K`` with the LAMMPS engine (:mod:`hybrid.lammps.parallel`).
"""

from __future__ import annotations

import os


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
