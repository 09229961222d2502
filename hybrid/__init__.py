"""hybrid: atomistic (MD) + continuum (SPH) simulation toolkit after Hoover & Hoover.

This top-level module stays import-light: the foundation layer ``hybrid.core`` is
imported by ``md`` and ``sph`` and must not pull in the CLI, I/O or the engines.
"""

import hashlib
import os
import sys
from pathlib import Path

__version__ = "0.2.0"

# Threads wait for each other's work asleep, not spinning (OpenMP, numba's threading layer; read
# when numba first starts its threads, so it is set here, before any engine runs).  Measured on the
# shared 2-core machine at load 9 (N = 4e4 fluid, 2 threads against 1, wall clock): libgomp's
# default spinning 0.08-0.12x, passive waits 0.56-0.73x; a spinning thread burns the share of the
# CPU that its sibling, descheduled, needs to reach the barrier.  The price: a futex sleep and
# wake-up per thread and parallel region, 27-45 us an empty region on this VM against 1.6 us spinning
# (``benchmarks/md_threads.py --regions``).  A user's setting is kept; so is GOMP_SPINCOUNT, which
# libgomp obeys under either policy: GOMP_SPINCOUNT=1000 (about 30 us of spinning before a thread
# sleeps) gave 2.4 us regions, but at load 8 a 2T/1T of 0.65 against 0.72-0.76 passive.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def _numba_cache_dir(root: Path) -> str:
    """A numba cache directory of this exact source tree: ``$XDG_CACHE_HOME/hybrid/numba/<key>``.

    numba's ``cache=True`` checks only the stamp of the file that defines a kernel, not of the
    kernels it calls from other files, so after an edit or an update of one module another
    module's cached kernel can still carry the old callee.  (The segfaults once seen in the neighbour
    build after a partial recompilation were more likely the threading-layer start of
    :mod:`hybrid.core`.)  The key hashes every source file of the four packages
    below ``root`` and the numba version, so any change of the source starts a fresh cache.  A user's
    ``NUMBA_CACHE_DIR`` is kept.
    """
    h = hashlib.sha1()
    for package in ("hybrid", "md", "sph", "coupling"):
        for f in sorted((root / package).rglob("*.py")):
            h.update(f.relative_to(root).as_posix().encode())
            h.update(f.read_bytes())
    try:
        from importlib.metadata import version
        h.update(version("numba").encode())
    except Exception:  # noqa: BLE001 - numba absent or unregistered: the key still covers the source
        pass
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return str(base / "hybrid" / "numba" / h.hexdigest()[:16])


if "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = _numba_cache_dir(Path(__file__).resolve().parent.parent)
    if "numba" in sys.modules:  # imported before us: its config has already read the environment
        sys.modules["numba"].config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]
