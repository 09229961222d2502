"""The CLI's error contract (hybrid.cli): bad input is one line and exit 2, a bug is a traceback,
Ctrl-C and SIGTERM stop with a truthful line about what was kept."""

from __future__ import annotations

import os
import signal
import time

import pytest

import hybrid.commands.eos
import hybrid.commands.run
from hybrid.cli import NOTHING_SAVED, main


def _stub(monkeypatch, module, name, body):
    """Replace the handler ``name`` of a command module (looked up when the parser is built)."""
    monkeypatch.setattr(module, name, lambda args: body())


# ------------------------------------------------------------------ bugs are not "bad input"

@pytest.mark.parametrize("exc", [KeyError("rho"), OSError(5, "Input/output error"), TypeError("x"),
                                 IndexError("list index out of range")])
def test_programming_errors_keep_their_traceback(exc, monkeypatch, capsys):
    def fail():
        raise exc

    _stub(monkeypatch, hybrid.commands.eos, "point_command", fail)
    with pytest.raises(type(exc)):
        main(["eos", "point"])
    assert "hybrid: error" not in capsys.readouterr().err


@pytest.mark.parametrize("exc, line", [
    (ValueError("rho: must be > 0, got -1"), "hybrid: error: rho: must be > 0, got -1"),
    (FileNotFoundError("case.toml: no such case file"), "hybrid: error: case.toml: no such case file"),
    (FileNotFoundError(2, "No such file or directory", "x.h5"), "hybrid: error: x.h5: No such file or directory"),
    (ValueError("first line\nsecond line"), "hybrid: error: first line second line"),
])
def test_input_errors_are_one_line_and_exit_2(exc, line, monkeypatch, capsys):
    def fail():
        raise exc

    _stub(monkeypatch, hybrid.commands.eos, "point_command", fail)
    assert main(["eos", "point"]) == 2
    assert capsys.readouterr().err.splitlines() == [line]


# ------------------------------------------------------------------ Ctrl-C and SIGTERM

def _signal_self(sig):
    os.kill(os.getpid(), sig)
    time.sleep(5)  # the handler interrupts this
    raise AssertionError("the signal did not interrupt the command")


@pytest.mark.parametrize("sig, code, what", [(signal.SIGINT, 130, "interrupted"),
                                             (signal.SIGTERM, 143, "terminated (SIGTERM)")])
@pytest.mark.parametrize("module, name, argv, kept", [
    (hybrid.commands.eos, "point_command", ["eos", "point"], NOTHING_SAVED),
    (hybrid.commands.run, "run_command", ["run", "case.toml"],
     "any snapshots written so far are kept in the output file; the same command continues from the last one"),
])
def test_signals_stop_with_what_was_kept(sig, code, what, module, name, argv, kept, monkeypatch, capsys):
    _stub(monkeypatch, module, name, lambda: _signal_self(sig))
    before = signal.getsignal(signal.SIGTERM)
    assert main(argv) == code
    assert capsys.readouterr().err.splitlines() == [f"hybrid: {what}; {kept}"]
    assert signal.getsignal(signal.SIGTERM) is before  # the CLI's SIGTERM handler is removed again


def test_an_interrupt_wrapped_by_a_c_call_is_still_an_interrupt(monkeypatch, capsys):
    """A signal handler's exception raised inside a C call (numba's dispatcher) comes back as the
    cause of a SystemError; it is still a SIGTERM, not a crash."""
    from hybrid.cli import Terminated

    def wrapped():
        try:
            raise Terminated(signal.SIGTERM)
        except Terminated as exc:
            raise SystemError("returned a result with an exception set") from exc

    _stub(monkeypatch, hybrid.commands.eos, "point_command", wrapped)
    assert main(["eos", "point"]) == 143
    assert capsys.readouterr().err.startswith("hybrid: terminated (SIGTERM); ")


def test_argparse_errors_are_one_line(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["eos", "point", "--n", "many"])
    assert exc.value.code == 2
    assert capsys.readouterr().err.splitlines() == [
        "hybrid eos point: error: argument --n: invalid int value: 'many' (see hybrid eos point --help)"]
