"""Grids of isokinetic state points, run locally or on a dask cluster, stored as they finish.

A grid is the product of densities and temperatures, each given as
``START:STOP:COUNT`` (``COUNT`` values from ``START`` to ``STOP`` inclusive) or
a single number.  Every point runs :func:`measure_point` with the grid's run
settings and its own seed

.. math::
    \\mathrm{seed}(\\rho, kT) = 1 + \\mathrm{SeedSequence}(\\mathrm{seed},
    \\mathrm{spawn\\_key} = (\\mathrm{round}(10^6\\rho), \\mathrm{round}(10^6 kT)))
    \\bmod 2^{30},

which depends only on the base seed and the state point: not on the executor,
the worker, the order in which points finish, or the rest of the grid.  So the
local process pool, a serial run and a dask cluster give identical numbers, and
a resumed run continues exactly where the interrupted one stopped.

Each finished point goes to the table at once (:func:`hybrid.eos.table.append_point`);
points already stored are skipped, so an interrupted run (Ctrl-C, a killed
process) resumes with the same command.  When the grid is complete the three
quadratic forms are fitted (:mod:`hybrid.eos.fit`) and the fit is stored.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
import threading
import time
from dataclasses import asdict, dataclass

import numpy as np

from hybrid.eos.point import PointParams
from hybrid.eos import table as _table
from hybrid.provenance import provenance


def parse_grid(spec: str, name: str) -> tuple[float, ...]:
    """Values of a ``START:STOP:COUNT`` or single-number grid spec (rounded to 12 decimals)."""
    usage = f"{name}: must be START:STOP:COUNT with COUNT >= 1 and START <= STOP (e.g. 0.90:1.10:5), got {spec!r}"
    parts = str(spec).split(":")
    try:
        if len(parts) == 1:
            return (round(float(parts[0]), 12),)
        if len(parts) != 3:
            raise ValueError(usage)
        start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise ValueError(usage) from None
    if count < 1 or not start <= stop or (count == 1 and start != stop):
        raise ValueError(usage)
    return tuple(round(float(v), 12) for v in np.linspace(start, stop, count))


def point_seed(seed: int, rho: float, kT: float) -> int:
    """Seed of the state point (rho, kT) derived from the base ``seed`` (module docstring)."""
    ss = np.random.SeedSequence(entropy=int(seed), spawn_key=(round(rho * 1e6), round(kT * 1e6)))
    return 1 + int(ss.generate_state(1)[0]) % (1 << 30)


@dataclass(frozen=True)
class GridSpec:
    """A grid of state points and the run settings shared by all of them (see :class:`PointParams`)."""

    rho: tuple
    kT: tuple
    n: int = 400
    steps: int = 100_000
    equil: int = 10_000
    dt: float = 0.002
    seed: int = 1
    engine: str = "native"
    sample_every: int = 10

    def __post_init__(self):
        for name in ("rho", "kT"):
            vals = tuple(float(v) for v in np.atleast_1d(getattr(self, name)))
            if len(set(vals)) != len(vals):
                raise ValueError(f"{name}: grid values must be distinct, got {vals}")
            object.__setattr__(self, name, vals)
        if len(self.rho) < 3 or len(self.kT) < 2:
            raise ValueError(f"grid: {len(self.rho)} x {len(self.kT)} = {len(self.rho) * len(self.kT)} state points "
                             "cannot determine the 5 coefficients of each quadratic form; "
                             "need at least 3 densities and 2 temperatures")
        self.points()  # validates every point's parameters

    @property
    def size(self) -> int:
        return len(self.rho) * len(self.kT)

    def points(self) -> list[PointParams]:
        """The grid's state points, density fastest, each with its own seed."""
        return [PointParams(rho=r, kT=t, n=self.n, steps=self.steps, equil=self.equil, dt=self.dt,
                            seed=point_seed(self.seed, r, t), engine=self.engine,
                            sample_every=self.sample_every)
                for t in self.kT for r in self.rho]

    def todict(self) -> dict:
        return asdict(self)


def measure_point(p: PointParams) -> dict:
    """Run one state point; return its table row (without ``finished`` and ``run``).

    Like :func:`hybrid.eos.point.run_state_point`, plus the correlation of the
    errors of the means of P and E (:func:`mean_correlation`), which the PV/N
    fit needs (see :mod:`hybrid.eos.fit`); ``run_state_point`` returns no
    series, so the engines are called here directly.  A point runs on one thread
    (the grid's parallelism is its points): its numbers then do not depend on the
    executor's thread count (MD round-off does, see :class:`md.Simulation`).
    """
    import numba

    from hybrid.core.stats import block_average

    t0 = time.perf_counter()
    if p.engine == "native":
        from hybrid.eos.point import run_native

        threads = numba.get_num_threads()  # per OS thread in numba: restored below
        numba.set_num_threads(1)
        try:
            P, E, PE = run_native(p)
        finally:
            numba.set_num_threads(threads)
    else:
        from hybrid.lammps.md import run_isokinetic_series

        P, E, PE = run_isokinetic_series(p, False)
    est = {k: block_average(s) for k, s in (("P", P), ("E", E), ("PE", PE))}
    corr = mean_correlation(P, E)
    return {"rho": p.rho, "kT": p.kT, "N": p.n, "steps": p.steps, "equil": p.equil, "dt": p.dt,
            "seed": p.seed, "engine": p.engine, "sample_every": p.sample_every,
            "P": est["P"].mean, "P_err": est["P"].err, "E": est["E"].mean, "E_err": est["E"].err,
            "PE": est["PE"].mean, "PE_err": est["PE"].err, "P_E_corr": corr,
            "seconds": time.perf_counter() - t0}


def mean_correlation(x: np.ndarray, y: np.ndarray, min_blocks: int = 64) -> float:
    """Correlation of the errors of the means of two correlated time series of equal length.

    The correlation coefficient of block means, with the longest blocks that
    leave ``min_blocks`` of them: once blocks are much longer than the
    correlation time their means are independent samples whose correlation is
    that of the two overall means (which can differ much from the correlation
    of the instantaneous values).  A ratio, so it carries no bias from the
    choice of blocking level, unlike combining separately blocked standard
    errors.  Its statistical uncertainty is about :math:`(1 - \\varrho^2)/\\sqrt{\\mathrm{min\\_blocks}}`.
    """
    x, y = np.asarray(x, dtype=np.float64).ravel(), np.asarray(y, dtype=np.float64).ravel()
    length = max(x.size // min_blocks, 1)
    nb = x.size // length
    xb = x[: nb * length].reshape(nb, length).mean(axis=1)
    yb = y[: nb * length].reshape(nb, length).mean(axis=1)
    return float(np.corrcoef(xb, yb)[0, 1])


def _serial(todo):
    for p in todo:
        yield measure_point(p)


def _process_pool(todo, workers):
    from concurrent.futures import ProcessPoolExecutor, as_completed

    # spawn, not fork: the parent may hold threads (dask, tqdm) that fork would copy mid-lock
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        for fut in as_completed([pool.submit(measure_point, p) for p in todo]):
            yield fut.result()
    finally:
        pool.shutdown(wait=False, cancel_futures=True)


def _dask(todo, address):
    from distributed import Client, as_completed

    client = Client(address, timeout="10s", set_as_default=False)
    futures = []
    try:
        futures = [client.submit(measure_point, p, pure=False) for p in todo]
        for fut in as_completed(futures, loop=client.loop):
            yield fut.result()
    finally:
        client.cancel(futures)
        client.close()


def _stop(note) -> None:
    """Act on a noted signal ``(signum, the handler it replaced)``: that handler's exception
    (the CLI's SIGTERM handler raises its own ``KeyboardInterrupt``), else ``KeyboardInterrupt``."""
    signum, replaced = note
    if callable(replaced):
        replaced(signum, None)
    raise KeyboardInterrupt


@contextlib.contextmanager
def _interruptible():
    """Ctrl-C that cannot be lost: the SIGINT handler also leaves a note, checked after each
    stored point.  (A KeyboardInterrupt raised while Python runs a finaliser, e.g. a weakref
    callback, is swallowed with an "Exception ignored" message, and the run went on; such
    messages are silenced here since the note acts on the interrupt.)  SIGTERM gets the same
    treatment when a Python handler is installed for it (the CLI turns it into an interrupt)."""
    interrupted: list = []
    if threading.current_thread() is not threading.main_thread():
        yield interrupted
        return
    signals = [signal.SIGINT] + [signal.SIGTERM] * callable(signal.getsignal(signal.SIGTERM))
    previous = {}

    def handler(signum, frame):
        interrupted.append((signum, previous[signum]))
        _stop(interrupted[-1])

    previous_hook = sys.unraisablehook

    def unraisable(u):
        if not issubclass(u.exc_type, KeyboardInterrupt):  # ours: noted above, acted on later
            previous_hook(u)

    for sig in signals:
        previous[sig] = signal.signal(sig, handler)
    sys.unraisablehook = unraisable
    try:
        yield interrupted
    finally:
        for sig in signals:
            signal.signal(sig, previous[sig])
        sys.unraisablehook = previous_hook


@dataclass(frozen=True)
class GridRun:
    """What :func:`run_grid` did: the table as stored, points found and computed, wall time."""

    table: _table.EOSTable
    stored_before: int
    computed: int
    seconds: float


def run_grid(spec: GridSpec, path, workers: int | None = None, scheduler: str | None = None,
             progress: bool = True, command_line: str | None = None) -> GridRun:
    """Run the missing points of ``spec`` into the table at ``path``, then fit and store the fit.

    ``workers`` local processes (default: all cores; 1 runs in this process), or
    the dask.distributed cluster whose scheduler is at ``scheduler``.
    """
    from hybrid.core.progress import progress_bar

    from hybrid.eos.fit import fit_eos

    if workers is not None and workers < 1:
        raise ValueError(f"workers: must be >= 1, got {workers}")
    if spec.engine == "lammps":
        try:
            import hybrid.lammps.md  # noqa: F401  (fail before any file is written)
            from hybrid.lammps import load_mpi

            load_mpi()
        except ImportError as exc:
            raise ValueError(f"engine: 'lammps' is not available here: {exc}") from None
    t0 = time.perf_counter()
    table, run = _table.open_for_grid(path, spec.todict(), provenance(command_line))
    done = table.keys()
    todo = [p for p in spec.points() if _table.point_key(dict(p.todict(), N=p.n)) not in done]
    stored_before = len(table)
    if todo:
        if scheduler:
            results = _dask(todo, scheduler)
        else:
            workers = min(workers or len(os.sched_getaffinity(0)), len(todo))
            results = _serial(todo) if workers == 1 else _process_pool(todo, workers)
        with contextlib.closing(results), _interruptible() as interrupted, \
                progress_bar(spec.size, "eos table", "point", progress, initial=stored_before) as bar:
            for rec in results:
                _table.append_point(path, rec, run)
                bar.set_postfix_str(f"rho={rec['rho']:g} kT={rec['kT']:g} P_err={rec['P_err']:.4f}")
                bar.update()
                if interrupted:
                    _stop(interrupted[0])
    table = _table.read_table(path)
    pts = table.points
    fits = fit_eos(pts["rho"], pts["kT"], pts["P"], pts["P_err"], pts["E"], pts["E_err"], pts["P_E_corr"])
    _table.write_fits(path, fits, run, table)
    return GridRun(_table.read_table(path), stored_before, len(todo), time.perf_counter() - t0)
