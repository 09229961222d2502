"""The ``hybrid`` command line.

Each command group lives in its own module under :mod:`hybrid.commands` with a
``register(subparsers)`` function; parsers import nothing heavy, handlers import
the engines when they run.

Exit status and what goes to stderr:

* 2, bad input: one line ``hybrid: error: PARAMETER: must be ..., got ...``.  Only
  deliberate input errors count: :class:`InputError`, and the ``ValueError`` /
  ``FileNotFoundError`` that the parameter dataclasses and file readers raise
  after checking what the user gave (argparse's own errors are one line too).
  Any other exception (``KeyError``, ``TypeError``, an ``OSError`` nobody
  checked for) is a bug in the program and ends with its traceback.
* 3, an unstable simulation (``SimulationUnstable``), with the step and what to change.
* under ``mpirun -np K`` (K > 1) rank 0 runs the command and the other ranks serve its
  LAMMPS calls (:mod:`hybrid.lammps.parallel`); a command without an ``--engine`` (nothing
  to spread over ranks) is refused there, exit 2.
* 130 after Ctrl-C (SIGINT), 143 after SIGTERM (a batch system's kill), which is
  handled the same way.  The line printed then says truthfully what was kept:
  a command that stores its work as it goes declares it with
  ``set_defaults(on_interrupt="...")`` (``eos table``: the finished points;
  ``run``: the snapshots); for every other command nothing was written.  A run that keeps a
  checkpoint (:mod:`hybrid.core.checkpoint`) defers both signals to its next boundary, saves
  there and stops with :class:`~hybrid.core.checkpoint.RunInterrupted`: the line names the
  step and the checkpoint file.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import signal
import sys
import threading

from hybrid import __version__

#: Command modules, each adding one top-level subcommand.
COMMANDS = ("eos", "validate", "run", "lyapunov", "demo", "solid")

#: What an interrupted command says it kept unless it declares otherwise.
NOTHING_SAVED = "nothing was saved (this command writes its output only when it finishes)"


class InputError(ValueError):
    """Bad user input: the message is one line naming the parameter and what it must be."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, turned into the same orderly stop as Ctrl-C (``args[0]`` is the signal number)."""


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (the usage lines are a ``--help`` away)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="hybrid", description="Hybrid MD + SPH toolkit (reduced units: eps = sigma = m = k = 1)")
    parser.add_argument("--version", action="version", version=f"hybrid {__version__}")
    parser.add_argument("--threads", type=int, default=None, metavar="T",
                        help="threads of the compiled kernels, 1..NUMBA_NUM_THREADS "
                             "(default: NUMBA_NUM_THREADS, itself the core count unless set)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"hybrid.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"hybrid.commands.{name}":
                raise
            continue
        module.register(sub)
    return parser


def _raise_terminated(signum, frame):
    raise Terminated(signum)


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """While a command runs, SIGTERM raises :class:`Terminated` (a ``KeyboardInterrupt``)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def input_error_message(exc: BaseException) -> str | None:
    """The one line for a deliberate input error, or None when ``exc`` is not one (a bug)."""
    if not isinstance(exc, (ValueError, FileNotFoundError)):
        return None
    if isinstance(exc, FileNotFoundError) and exc.strerror:  # errno style, from open() or h5py
        msg = f"{exc.filename}: {exc.strerror}" if exc.filename else exc.strerror
    else:
        msg = str(exc.args[0]) if exc.args else type(exc).__name__
    return " ".join(line.strip() for line in msg.splitlines() if line.strip())


def _interrupt_cause(exc: BaseException) -> KeyboardInterrupt | None:
    """The interrupt behind ``exc``, if any: a signal handler's exception raised inside a C call
    (a numba dispatcher, say) comes back wrapped, as the cause of a ``SystemError``."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def _interrupted(args, exc: KeyboardInterrupt) -> int:
    from hybrid.core.checkpoint import RunInterrupted

    if isinstance(exc, RunInterrupted):
        how = "terminated (SIGTERM)" if exc.signum == signal.SIGTERM else "interrupted"
        kept = (NOTHING_SAVED if exc.path is None else
                f"step {exc.step} is kept in the checkpoint {exc.path}; the same command continues "
                "from it (--restart starts over)")
        print(f"hybrid: {how}; {kept}", file=sys.stderr)
        return 128 + exc.signum
    term = isinstance(exc, Terminated)
    kept = getattr(args, "on_interrupt", NOTHING_SAVED)
    print(f"hybrid: {'terminated (SIGTERM)' if term else 'interrupted'}; {kept}", file=sys.stderr)
    return 128 + (signal.SIGTERM if term else signal.SIGINT)


@contextlib.contextmanager
def _threads(parser, threads: int | None):
    """``--threads``: numba's thread count for the command, the previous one restored after it.

    Only numba's count changes, never ``os.environ``: a command called in process (tests, a
    notebook) leaves the caller as it was.  No worker needs it: the eos grid's pool workers
    run each point on one thread (:func:`hybrid.eos.grid.measure_point`), MPI ranks and dask
    workers are started outside this process.
    """
    if threads is None:
        yield
        return
    import numba

    top = numba.config.NUMBA_NUM_THREADS
    if not 1 <= threads <= top:
        parser.error(f"threads: must be in 1..{top} (NUMBA_NUM_THREADS), got {threads}")
    previous = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        yield
    finally:
        numba.set_num_threads(previous)


def main(argv: list[str] | None = None) -> int:
    from hybrid.lammps.parallel import launched_size, run_as_root, world

    if launched_size() > 1:
        try:
            world()
        except ImportError as exc:
            print(f"hybrid: error: {exc}", file=sys.stderr)
            return 2
        return run_as_root(_main, argv)
    return _main(argv)


def _main(argv: list[str] | None) -> int:
    from hybrid.lammps.parallel import launched_size

    parser = build_parser()
    args = parser.parse_args(argv)
    if launched_size() > 1 and not getattr(args, "mpi", False):
        parser.error(f"{args.command}: runs in one process, got {launched_size()} MPI ranks; under mpirun "
                     f"use a command with --engine lammps (eos point, demo crack, demo coupled-*)")
    with _threads(parser, args.threads):
        return _run(args)


def _run(args) -> int:
    """Run the parsed command: its exit code, or the one of its bad input, blow-up or signal."""
    try:
        with _sigterm_as_interrupt():
            return int(args.handler(args) or 0)
    except BrokenPipeError:  # output piped into e.g. head (recipe of the signal module docs)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except KeyboardInterrupt as exc:
        return _interrupted(args, exc)
    except Exception as exc:
        from md.simulation import SimulationUnstable

        cause = _interrupt_cause(exc)
        if cause is not None:
            return _interrupted(args, cause)
        if isinstance(exc, SimulationUnstable):
            print(f"hybrid: unstable: {exc}", file=sys.stderr)
            return 3
        msg = input_error_message(exc)
        if msg is None:
            raise  # a programming error: the traceback is the report
        print(f"hybrid: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
