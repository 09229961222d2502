"""The ``hybrid`` command line.

Each command group lives in its own module under :mod:`hybrid.commands` with a
``register(subparsers)`` function; parsers import nothing heavy, handlers import
the engines when they run.  Errors in user input (``ValueError``) print one line
and exit 2; an unstable simulation exits 3; Ctrl-C exits 130.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from hybrid import __version__

#: Command modules, each adding one top-level subcommand.
COMMANDS = ("eos", "validate", "run", "lyapunov", "demo", "solid")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hybrid", description="Hybrid MD + SPH toolkit (reduced units: eps = sigma = m = k = 1)")
    parser.add_argument("--version", action="version", version=f"hybrid {__version__}")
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


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except BrokenPipeError:  # output piped into e.g. head (recipe of the signal module docs)
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except KeyboardInterrupt:
        print("hybrid: interrupted; finished work was saved", file=sys.stderr)
        return 130
    except Exception as exc:  # map known failures to one line, no traceback
        from md.simulation import SimulationUnstable

        if isinstance(exc, SimulationUnstable):
            print(f"hybrid: unstable: {exc}", file=sys.stderr)
            return 3
        if isinstance(exc, (ValueError, FileNotFoundError, KeyError, OSError)):
            msg = exc.args[0] if exc.args else str(exc)
            print(f"hybrid: error: {msg}", file=sys.stderr)
            return 2
        raise


if __name__ == "__main__":
    sys.exit(main())
