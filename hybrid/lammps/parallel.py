r"""``mpirun -np K hybrid ...``: LAMMPS spreads the atoms over K ranks, rank 0 runs the rest.

Roles.  Rank 0 runs the command as it would run alone: it parses the options, runs the
SPH zone, the coupling, the crack-tip tracking and every analysis, and it alone prints
and writes files.  Ranks 1..K-1 are LAMMPS workers: :func:`serve` waits for rank 0 to
broadcast a call and takes part in it.  A call is *collective*: every rank runs the same
function with the same arguments, the LAMMPS instance inside it spans mpi4py's
``COMM_WORLD`` (LAMMPS decomposes the box over the ranks, :func:`lammps_comm`), and only
rank 0's return value is used.  Two kinds of call cross the wire:

* a function marked :func:`collective` (an EOS point, one crack seed): rank 0 sends its
  module, name and arguments, then runs it;
* a method of a :class:`CollectiveObject` (the LAMMPS MD zone of a coupled run): the object
  is built on every rank when rank 0 builds it, and rank 0 sends the object's number,
  the method name and the arguments of each call.

Why rank 0 and not every rank (replicated): the SPH zone and the coupling logic are small
next to the atoms (the point of a hybrid), so running them once costs nothing that the
ranks could share; replicated copies would have to stay bit-identical for K ranks to
issue the same LAMMPS commands, and they need not: numba compiles for each node's own CPU
(FMA or not), and an ``MPI_Allreduce`` may round differently on different ranks.  One
copy on rank 0 has one state, one ledger and one writer; what LAMMPS needs from it (the
exchange kick, the band-edge height, the ghost geometry) is broadcast with each call.

Nothing here runs without an MPI launcher: outside ``mpirun`` (or under ``mpirun -np 1``)
:func:`world` is a single rank, mpi4py is never imported and a collective call is a plain
call.  The launcher is recognised by its environment (``PMI_SIZE`` from MPICH's hydra,
``OMPI_COMM_WORLD_SIZE`` from Open MPI).

Errors: LAMMPS raises its errors on every rank (``error->all``) and the collective code
checks its own conditions on reduced values, so all ranks fail together; a worker then
returns to :func:`serve` and rank 0 reports the error and ends the session
(:func:`run_as_root` broadcasts the stop in a ``finally``).
"""

from __future__ import annotations

import functools
import importlib
import itertools
import os
import sys
import time
import traceback
from dataclasses import dataclass

#: Environment variables that hold the number of ranks under the common launchers.
SIZE_VARIABLES = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "PMIX_SIZE")
ABORT_PAUSE_S = 1.0  # seconds between the last line and MPI_Abort (see abort)


@dataclass(frozen=True)
class World:
    """``comm`` (mpi4py ``COMM_WORLD``, or None for a single rank), ``rank`` and ``size``."""

    comm: object
    rank: int
    size: int

    @property
    def root(self) -> bool:
        return self.rank == 0


_world: World | None = None
_depth = 0  # > 0 while this rank runs a collective call (nested calls are not broadcast)
_objects: dict[int, object] = {}  # the workers' collective objects by number
_numbers = itertools.count(1)


def launched_size() -> int:
    """Number of ranks the MPI launcher started (1 outside a launcher)."""
    for name in SIZE_VARIABLES:
        value = os.environ.get(name)
        if value and value.isdigit():
            return int(value)
    return 1


def world() -> World:
    """This process's place in the MPI job (imports mpi4py only under a launcher with K > 1)."""
    global _world
    if _world is None:
        if launched_size() > 1:
            from . import load_mpi

            load_mpi()  # mpi4py and liblammps.so must share the venv's MPICH
            try:
                from mpi4py import MPI
            except ModuleNotFoundError as exc:
                raise ImportError(f"mpirun: {launched_size()} ranks need mpi4py; install with "
                                  f"pip install 'hybrid-sph-md[lammps]'") from exc

            comm = MPI.COMM_WORLD
            _world = World(comm, comm.Get_rank(), comm.Get_size())
        else:
            _world = World(None, 0, 1)
    return _world


def lammps_comm():
    """The communicator a new LAMMPS instance spans: ``COMM_WORLD`` inside a collective call
    (or on a worker), ``COMM_SELF`` for rank 0 alone outside one (a serial cross-check that the
    workers do not take part in), None (LAMMPS's own default) for a single rank."""
    w = world()
    if w.size == 1:
        return None
    if _depth > 0 or not w.root:
        return w.comm
    from mpi4py import MPI

    return MPI.COMM_SELF


def in_collective() -> bool:
    """True while this rank runs a collective call with the other ranks."""
    return world().size > 1 and (_depth > 0 or not world().root)


def _bcast_object(comm, obj):
    """``obj`` from rank 0 on every rank, the others waiting idle rather than spinning.

    MPICH's blocking collectives poll: a worker waiting for rank 0 (which may be running the
    SPH or the crack-tip analysis) would keep its core busy.  The length goes first by a
    non-blocking broadcast that the workers test with growing sleeps (50 us steps up to
    1 ms), then the pickled bytes.
    """
    import pickle
    import time

    import numpy as np

    header = np.zeros(1, np.int64)
    if comm.Get_rank() == 0:
        data = bytearray(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))
        header[0] = len(data)
        comm.Ibcast(header, root=0).Wait()
        comm.Bcast(np.frombuffer(data, np.uint8), root=0)
        return obj
    req = comm.Ibcast(header, root=0)
    pause = 0.0
    while not req.Test():
        time.sleep(pause)
        pause = min(1e-3, pause + 5e-5)
    data = np.empty(int(header[0]), np.uint8)
    comm.Bcast(data, root=0)
    return pickle.loads(data.tobytes())


def _send(message) -> None:
    w = world()
    if w.size > 1 and w.root and _depth == 0:
        _bcast_object(w.comm, message)


def _run(fn, args, kwargs):
    global _depth
    _depth += 1
    try:
        return fn(*args, **kwargs)
    finally:
        _depth -= 1


def collective(fn):
    """Mark a module-level function as collective: called on rank 0, it runs on every rank."""

    @functools.wraps(fn)
    def call(*args, **kwargs):
        _send(("call", fn.__module__, fn.__qualname__, args, kwargs))
        return _run(fn, args, kwargs)

    return call


class RootOnly:
    """A value of rank 0 alone (a hook, a closure) among a collective call's arguments.

    Rank 0 reads it as ``value``; sent to the workers it arrives as ``RootOnly(None)``, so
    that what cannot or need not cross the wire (a checkpoint's save) stays on rank 0 while
    every rank still sees that there is one.
    """

    def __init__(self, value):
        self.value = value

    def __reduce__(self):
        return (RootOnly, (None,))


def collective_method(fn):
    """Mark a method of a :class:`CollectiveObject` as collective (see the module docstring)."""

    @functools.wraps(fn)
    def call(self, *args, **kwargs):
        _send(("method", self._number, fn.__name__, args, kwargs))
        return _run(fn, (self,) + args, kwargs)

    return call


class CollectiveObject:
    """An object that exists on every rank; its ``__init__`` and :func:`collective_method` methods run everywhere.

    Rank 0 builds it as usual; the workers build their copy with the same arguments.
    :meth:`close` ends it on every rank (and drops the workers' copies).
    """

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        init = cls.__dict__.get("__init__")
        if init is None:
            return

        @functools.wraps(init)
        def __init__(self, *args, **kwargs):
            if not hasattr(self, "_number"):  # rank 0 (workers set it before they call)
                self._number = next(_numbers)
                _send(("new", self._number, cls, args, kwargs))
            _run(init, (self,) + args, kwargs)

        cls.__init__ = __init__

    @collective_method
    def close(self) -> None:
        self._close()
        _objects.pop(self._number, None)

    def _close(self) -> None:
        """Release what the object holds (override)."""


def _worker_step(message) -> bool:
    """Carry out one broadcast message on a worker; False when rank 0 ends the session."""
    kind = message[0]
    if kind == "stop":
        return False
    if kind == "call":
        _, module, name, args, kwargs = message
        fn = importlib.import_module(module)
        for part in name.split("."):
            fn = getattr(fn, part)
        fn(*args, **kwargs)
    elif kind == "new":
        _, number, cls, args, kwargs = message
        obj = cls.__new__(cls)
        obj._number = number
        _objects[number] = obj
        obj.__init__(*args, **kwargs)
    elif kind == "method":
        _, number, name, args, kwargs = message
        getattr(_objects[number], name)(*args, **kwargs)
    return True


def serve() -> int:
    """A worker's loop: take part in each collective call rank 0 broadcasts, until it stops.

    An exception in a call (one that rank 0 meets too, see the module docstring) leaves the
    loop waiting; rank 0 reports it and stops the session.  Bad input and unstable runs are
    rank 0's one line; anything else is also printed here with the rank.
    """
    w = world()
    while True:
        message = _bcast_object(w.comm, None)
        try:
            if not _worker_step(message):
                return 0
        except Exception as exc:  # rank 0 meets it too and reports it; the loop waits for its stop
            from md.simulation import SimulationUnstable

            if not isinstance(exc, (ValueError, SimulationUnstable)):  # those rank 0 reports in one line
                print(f"hybrid (MPI rank {w.rank}): {traceback.format_exc().splitlines()[-1]}", file=sys.stderr)


def run_as_root(main, *args, **kwargs):
    """Run ``main(*args, **kwargs)`` on rank 0 and :func:`serve` on the workers.

    Rank 0 always stops the session when ``main`` returns or raises, so the workers never
    wait for a call that will not come.  A single rank simply calls ``main``.
    """
    w = world()
    if w.size == 1:
        return main(*args, **kwargs)
    if not w.root:
        return serve()
    try:
        return main(*args, **kwargs)
    finally:
        _bcast_object(w.comm, ("stop",))


def bcast(value):
    """``value`` from rank 0 on every rank of a collective call (the value itself outside one)."""
    return _bcast_object(world().comm, value) if in_collective() else value


def allreduce_sum(value):
    """Sum of ``value`` (a number or numpy array) over the ranks of a collective call."""
    if not in_collective():
        return value
    import numpy as np
    from mpi4py import MPI

    a = np.asarray(value, dtype=np.float64)
    out = np.empty_like(a)
    world().comm.Allreduce(a, out, op=MPI.SUM)
    return out if a.ndim else float(out)


def reduce_sum(value):
    """Sum of ``value`` (a numpy array) over the ranks on rank 0 (zeros elsewhere) in a collective call."""
    if not in_collective():
        return value
    import numpy as np
    from mpi4py import MPI

    a = np.ascontiguousarray(value, dtype=np.float64)
    out = np.zeros_like(a)
    world().comm.Reduce(a, out, op=MPI.SUM, root=0)
    return out


def gather_rows(rows):
    """Rows of every rank stacked on rank 0 in rank order, and each rank's count (None, None on
    the others), in a collective call."""
    if not in_collective():
        return rows, [len(rows)]
    import numpy as np

    parts = world().comm.gather(rows, root=0)
    return (np.concatenate(parts), [len(q) for q in parts]) if parts is not None else (None, None)


def scatter_rows(rows, counts):
    """Inverse of :func:`gather_rows`: rank r gets its ``counts[r]`` rows of rank 0's ``rows``."""
    if not in_collective():
        return rows
    import numpy as np

    w = world()
    parts = np.split(rows, np.cumsum(counts)[:-1]) if w.root else None
    return w.comm.scatter(parts, root=0)


def abort(message: str, code: int = 3) -> None:
    """End the whole MPI job from one rank: the one line ``hybrid: unstable: ...``, then ``MPI_Abort``.

    For an error only this rank met (LAMMPS's ``error->one``): the others wait inside a
    LAMMPS exchange that will not come, so no orderly stop can reach them.  The pause
    before ``MPI_Abort`` lets the launcher forward the line: hydra kills the job at the
    abort without reading what is still in the ranks' pipes (on a loaded machine the
    line was lost, an exit 3 with nothing said).  MPICH's ``MPI_Abort`` may return before
    hydra's kill arrives (1 in 5 calls here); this rank then ends itself rather than go on
    to the command's own error report.
    """
    print(f"hybrid: unstable: {message}", file=sys.stderr, flush=True)
    time.sleep(ABORT_PAUSE_S)
    world().comm.Abort(code)
    os._exit(code)


def check_serial(engine: str) -> None:
    """Refuse the native engine under an MPI launcher with several ranks (one line, exit 2)."""
    size = launched_size()
    if engine == "native" and size > 1:
        raise ValueError(f"engine: native runs in one process, got {size} MPI ranks; use --engine lammps "
                         f"under mpirun (or --threads T for the native engine)")


__all__ = ["World", "world", "launched_size", "lammps_comm", "in_collective", "collective",
           "collective_method", "CollectiveObject", "serve", "run_as_root", "bcast", "allreduce_sum",
           "reduce_sum", "gather_rows", "scatter_rows", "abort", "check_serial"]
