"""Foundation layer shared by the MD and SPH engines.

Periodic boxes, neighbour lists, the classic RK4 stepper, block statistics and the
Lyapunov tools live here once.  Nothing in this subpackage imports ``md``, ``sph``,
``coupling`` or the rest of ``hybrid``.
"""

# numba's threading layer is started before any kernel is loaded from the cache.  A cached serial
# kernel that calls a parallel one (the neighbour build calls the threaded cell sort) carries the
# parallel code, whose scheduler symbols (``allocate_sched``, ...) the threading layer registers only
# when it starts; loaded first in a fresh process it stopped the process with "LLVM ERROR: Symbol
# not found: allocate_sched" (or a segfault in the neighbour build).  Starting it reads
# NUMBA_NUM_THREADS, as numba's own first parallel call would.
from numba.np.ufunc.parallel import _launch_threads  # noqa: E402

_launch_threads()
