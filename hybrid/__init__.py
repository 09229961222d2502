"""hybrid: atomistic (MD) + continuum (SPH) simulation toolkit after Hoover & Hoover.

This top-level module stays import-light: the foundation layer ``hybrid.core`` is
imported by ``md`` and ``sph`` and must not pull in the CLI, I/O or the engines.
"""

import os

__version__ = "0.2.0"

# Threads wait for each other's work asleep, not spinning (OpenMP, numba's threading layer; read
# when numba first starts its threads, so it is set here, before any engine runs).  Measured on the
# shared 2-core machine at load 9 (N = 4e4 fluid, 2 threads against 1, wall clock): libgomp's
# default spinning 0.08-0.12x, passive waits 0.56-0.73x; a spinning thread burns the share of the
# CPU that its sibling, descheduled, needs to reach the barrier.  A user's setting is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
