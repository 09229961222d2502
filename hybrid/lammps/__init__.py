"""LAMMPS, driven through its Python module, as the independent cross-check of the MD engine.

The PyPI wheel ``lammps[mpi]`` links ``liblammps.so`` against MPICH's
``libmpi.so.12``, which the ``mpich`` wheel installs into ``<venv>/lib``
(``sys.prefix/lib``).  That directory is not on the dynamic loader's path, so a
plain ``lammps.lammps()`` fails in a fresh virtual environment with "libmpi.so.12:
cannot open shared object file".  :func:`load_mpi` preloads the library with
``RTLD_GLOBAL`` (its own run path finds libfabric and UCX in ``lib/mpich``), after
which ``liblammps.so`` resolves its MPI symbols without ``LD_LIBRARY_PATH``.

Public API: :func:`new_lammps` (a quiet instance), :func:`lammps_version`
(provenance string); the system builder and runs are in :mod:`hybrid.lammps.md`, the
runs under ``mpirun`` in :mod:`hybrid.lammps.parallel`.
"""

from __future__ import annotations

import ctypes
import sys
from importlib import metadata
from pathlib import Path

MPI_LIBRARY = "libmpi.so.12"
INSTALL_HINT = "install with pip install 'hybrid-sph-md[lammps]'"

_mpi_handle: ctypes.CDLL | None = None


def _mpi_candidates() -> list[Path]:
    """Places to look for ``libmpi.so.12``: ``sys.prefix/lib``, then the ``mpich`` wheel's files."""
    paths = [Path(sys.prefix) / "lib" / MPI_LIBRARY]
    try:
        dist = metadata.distribution("mpich")
    except metadata.PackageNotFoundError:
        return paths
    paths += [Path(dist.locate_file(f)).resolve() for f in dist.files or [] if f.name == MPI_LIBRARY]
    return paths


def load_mpi() -> ctypes.CDLL:
    """Preload MPICH's ``libmpi.so.12`` globally so that ``liblammps.so`` can be opened.

    Raises ``ImportError`` naming the places searched when it is not found.
    """
    global _mpi_handle
    if _mpi_handle is not None:
        return _mpi_handle
    candidates = _mpi_candidates()
    for path in candidates:
        if path.is_file():
            _mpi_handle = ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
            return _mpi_handle
    try:  # a system MPICH already on the loader path
        _mpi_handle = ctypes.CDLL(MPI_LIBRARY, mode=ctypes.RTLD_GLOBAL)
        return _mpi_handle
    except OSError:
        pass
    where = ", ".join(sorted({str(p.parent) for p in candidates}))
    raise ImportError(f"LAMMPS: {MPI_LIBRARY} not found in {where} or on the loader path; "
                      f"{INSTALL_HINT}")


def _lammps_module():
    load_mpi()
    try:
        import lammps
    except ModuleNotFoundError as exc:
        raise ImportError(f"LAMMPS: Python module 'lammps' not found; {INSTALL_HINT}") from exc
    return lammps


def new_lammps(threads: int = 1):
    """A quiet LAMMPS instance (no log file, no screen output, no citation file).

    ``threads > 1`` runs the OPENMP package's styles (``-sf omp -pk omp threads``)
    where they exist; ``threads = 1`` is plain serial LAMMPS.  Under ``mpirun -np K`` the
    instance spans the ranks of the collective call that makes it
    (:func:`hybrid.lammps.parallel.lammps_comm`).
    """
    if not (isinstance(threads, int) and threads >= 1):
        raise ValueError(f"threads: must be an integer >= 1, got {threads!r}")
    lammps = _lammps_module()
    args = ["-log", "none", "-screen", "none", "-nocite"]
    if threads > 1:
        args += ["-sf", "omp", "-pk", "omp", str(threads)]
    from .parallel import lammps_comm

    comm = lammps_comm()
    return lammps.lammps(cmdargs=args) if comm is None else lammps.lammps(comm=comm, cmdargs=args)


def lammps_version() -> str:
    """LAMMPS version for provenance, e.g. ``'LAMMPS 20250722 (pip lammps 2025.7.22.4.0)'``."""
    lammps = _lammps_module()
    try:
        pip = f" (pip lammps {metadata.version('lammps')})"
    except metadata.PackageNotFoundError:
        pip = ""
    return f"LAMMPS {lammps.__version__}{pip}"


__all__ = ["load_mpi", "new_lammps", "lammps_version"]
