"""The CLI's error contract (hybrid.cli): bad input is one line and exit 2, a bug is a traceback,
Ctrl-C and SIGTERM stop with a truthful line about what was kept.

Then bad input tried on purpose, in every subcommand and in TOML case files (mutations of
``examples/heat_conduction.toml``): wrong types, out of range, NaN, negative counts, unknown
keys, missing files, files of another layout, a table of another grid.  Each must exit 2
with exactly one line on stderr naming the parameter (and the allowed range where there is
one), before any simulation starts.  The files used are written without running any MD.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import h5py
import numpy as np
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
    # to this thread: os.kill may hand it to another thread of the process (numba's, dask's,
    # pytest-xdist's), and then the main thread's sleep is not interrupted
    signal.raise_signal(sig)
    time.sleep(5)  # the handler interrupts this
    raise AssertionError("the signal did not interrupt the command")


@pytest.fixture
def python_sigint():
    """Python's own SIGINT handler (KeyboardInterrupt), as a shell starts the command with: in a cold,
    full CI run the test process had another disposition by this test (seen twice, not traced), and the
    command's answer to Ctrl-C is what is tested here, not the test runner's."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.mark.parametrize("sig, code, what", [(signal.SIGINT, 130, "interrupted"),
                                             (signal.SIGTERM, 143, "terminated (SIGTERM)")])
@pytest.mark.parametrize("module, name, argv, kept", [
    (hybrid.commands.eos, "point_command", ["eos", "point"], NOTHING_SAVED),
    (hybrid.commands.run, "run_command", ["run", "case.toml"],
     "any snapshots written so far are kept in the output file; the same command continues from the last one"),
])
def test_signals_stop_with_what_was_kept(sig, code, what, module, name, argv, kept, monkeypatch, capsys,
                                        python_sigint):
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


# ------------------------------------------------------------------ files for the bad inputs

ROOT = Path(__file__).resolve().parents[1]
GRID = ["--rho", "0.9:1.1:3", "--kT", "0.9:1.1:2", "--n", "64", "--steps", "2000", "--equil", "500"]


def _table(path, fitted: bool):
    """An EOS table of the grid GRID written without MD: empty, or with exact points of the
    paper's EOS (tiny error bars) and their fit."""
    from hybrid.eos import table as t
    from hybrid.eos.fit import fit_eos
    from hybrid.eos.grid import GridSpec, parse_grid
    from hybrid.provenance import provenance
    from sph.eos import PAPER

    spec = GridSpec(parse_grid("0.9:1.1:3", "rho"), parse_grid("0.9:1.1:2", "kT"), n=64, steps=2000, equil=500)
    _, run = t.open_for_grid(path, spec.todict(), provenance("test"))
    if fitted:
        for p in spec.points():
            E = float(PAPER.energy(p.rho, p.kT))
            t.append_point(path, {"rho": p.rho, "kT": p.kT, "N": p.n, "steps": p.steps, "equil": p.equil,
                                  "dt": p.dt, "seed": p.seed, "engine": p.engine, "sample_every": p.sample_every,
                                  "P": float(PAPER.pressure(p.rho, E)), "P_err": 1e-3, "E": E, "E_err": 1e-4,
                                  "PE": E - p.kT, "PE_err": 1e-4, "P_E_corr": 0.0, "seconds": 0.0}, run)
        table = t.read_table(path)
        pts = table.points
        fits = fit_eos(pts["rho"], pts["kT"], pts["P"], pts["P_err"], pts["E"], pts["E_err"], pts["P_E_corr"])
        t.write_fits(path, fits, run, table)
    return path


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("bad-input")
    (d / "notes.txt").write_text("not a table\n")
    (d / "notes.h5").write_text("a text file named .h5\n")
    with h5py.File(d / "plain.h5", "w") as f:
        f["x"] = np.arange(3)
    with h5py.File(d / "spectrum.h5", "w") as f:  # the Lyapunov layout, but nothing in it
        f.attrs["layout"] = "hybrid-lyapunov/1"
    return {"dir": str(d), "text": str(d / "notes.txt"), "texth5": str(d / "notes.h5"),
            "plain": str(d / "plain.h5"), "spectrum": str(d / "spectrum.h5"), "missing": str(d / "missing.h5"), "nodir": str(d / "no" / "such"),
            "empty_table": str(_table(d / "empty_table.h5", fitted=False)),
            "table": str(_table(d / "table.h5", fitted=True))}


def _fill(argv, files):
    return [a.format(**files) for a in argv]


def _one_line(capsys, argv, expect):
    """Run the CLI in this process; it must exit 2 with one stderr line containing ``expect``."""
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert code == 2, (code, err)
    assert len(lines) == 1, err
    assert "error: " in lines[0] and expect in lines[0], lines[0]
    assert out == "", out
    return lines[0]


# (argv, what the one line must contain: the parameter, and the allowed range where there is one)
CLI_CASES = [
    # eos point
    (["eos", "point", "--n", "many"], "argument --n: invalid int value: 'many'"),
    (["eos", "point", "--rho", "nan"], "rho: must be > 0, got nan"),
    (["eos", "point", "--kT", "inf"], "kT: must be > 0, got inf"),
    (["eos", "point", "--dt", "-0.001"], "dt: must be in (0, 0.01], got -0.001"),
    (["eos", "point", "--steps", "-5"], "steps: must be >= 160 (16 samples), got -5"),
    (["eos", "point", "--equil", "-1"], "equil: must be >= 0, got -1"),
    (["eos", "point", "--seed", "-3"], "seed: must be >= 0, got -3"),
    (["eos", "point", "--engine", "gromacs"], "engine: must be one of native, lammps, got 'gromacs'"),
    (["eos", "point", "--xyz", "{nodir}/final.xyz"], "--xyz: directory"),
    (["eos", "point", "--xyz", "{dir}"], "--xyz: must be a file name"),
    # eos table
    (["eos", "table", "--out", "{dir}/t.h5", *GRID[:2], "--kT", "0.9:1.1"], "--kT: must be START:STOP:COUNT"),
    (["eos", "table", "--out", "{dir}/t.h5", "--rho", "1.1:0.9:3", *GRID[2:]], "START <= STOP"),
    (["eos", "table", "--out", "{dir}/t.h5", "--rho", "nan:1.1:3", *GRID[2:]], "--rho: must be"),
    (["eos", "table", "--out", "{dir}/t.h5", "--rho", "0.9:1.1:-3", *GRID[2:]], "COUNT >= 1"),
    (["eos", "table", "--out", "{dir}/t.h5", *GRID, "--workers", "0"], "workers: must be >= 1, got 0"),
    (["eos", "table", "--out", "{dir}/t.h5", *GRID[:4], "--n", "8"], "n: must be >= 16, got 8"),
    (["eos", "table", "--out", "{nodir}/t.h5", *GRID], "--out: directory"),
    (["eos", "table", "--out", "{text}", *GRID], "not an EOS table (not an HDF5 file)"),
    (["eos", "table", "--out", "{plain}", *GRID], "not an EOS table (no 'layout' attribute)"),
    (["eos", "table", "--out", "{empty_table}", *GRID[:-1], "600"],
     "holds a table of another grid or run settings (equil 500 here, 600 asked)"),
    # eos show / plot / compare
    (["eos", "show", "{missing}"], "missing.h5: no such file"),
    (["eos", "show", "{text}"], "not an EOS table (not an HDF5 file)"),
    (["eos", "show", "{plain}"], "no 'layout' attribute"),
    (["eos", "plot", "{empty_table}", "-o", "{dir}/x.png"], "has no fit yet"),
    (["eos", "plot", "{texth5}", "-o", "{dir}/x.png"], "not an EOS table (not an HDF5 file)"),
    (["eos", "plot", "{table}", "-o", "{nodir}/x.png"], "--out: directory"),
    (["eos", "compare", "{table}", "{table}", "--threshold", "-1"], "threshold: must be > 0"),
    (["eos", "compare", "{table}", "{table}", "--threshold", "nan"], "threshold: must be > 0"),
    (["eos", "compare", "{table}", "{missing}"], "missing.h5: no such file"),
    # validate
    (["validate", "lammps", "--points", "1.0"], "points: must be RHO,KT pairs"),
    (["validate", "lammps", "--points", "0,1"], "rho: must be > 0, got 0.0"),
    (["validate", "lammps", "--n", "4"], "n: must be >= 16, got 4"),
    (["validate", "lammps", "--dt", "1"], "dt: must be in (0, 0.01]"),
    # lyapunov
    (["lyapunov", "md", "--n", "50", "--out", "{dir}/s.h5"], "n: must be in [16, 36], got 50"),
    (["lyapunov", "md", "--offset", "small", "--out", "{dir}/s.h5"], "offset: must be a length > 0 or 'auto'"),
    (["lyapunov", "md", "--offset=-1e-7", "--out", "{dir}/s.h5"], "offset"),
    (["lyapunov", "md", "--state", "plasma", "--out", "{dir}/s.h5"], "argument --state: invalid choice: 'plasma'"),
    (["lyapunov", "md", "--dt", "0.5", "--out", "{dir}/s.h5"], "dt: must be in (0, 0.02]"),
    (["lyapunov", "md", "--steps", "-1", "--out", "{dir}/s.h5"], "steps"),
    (["lyapunov", "md", "--rho", "-1", "--out", "{dir}/s.h5"], "rho: must be > 0"),
    (["lyapunov", "md", "--equil", "5", "--out", "{dir}/s.h5"], "equil: must be >= 20"),
    (["lyapunov", "md", "--out", "{nodir}/s.h5"], "--out: directory"),
    (["lyapunov", "sph", "--dr", "-1", "--out", "{dir}/s.h5"], "dr: must be > 0"),
    (["lyapunov", "sph", "--kernel", "gauss", "--out", "{dir}/s.h5"], "kernel: must be one of monaghan, lucy, cusp"),
    (["lyapunov", "sph", "--dt", "nan", "--out", "{dir}/s.h5"], "dt: must be in (0, 0.2]"),
    (["lyapunov", "sph", "--out", "{dir}/s.h5", "--png", "{nodir}/s.png"], "--png: directory"),
    (["lyapunov", "show", "{missing}"], "file: "),
    (["lyapunov", "show", "{text}"], "file: "),
    (["lyapunov", "show", "{plain}"], "is not a hybrid-lyapunov/1 file"),
    (["lyapunov", "show", "{spectrum}"], "holds no cases (a damaged hybrid-lyapunov/1 file)"),
    (["lyapunov", "plot", "{plain}", "--png", "{dir}/p.png"], "is not a hybrid-lyapunov/1 file"),
    (["lyapunov", "plot", "{missing}", "--png", "{dir}/p.png"], "file: "),
    # demo (every check runs before the edge-force fit)
    (["demo", "coupled-heat", "--transport", "{text}", "--out", "{dir}/d.h5"], "--transport: "),
    (["demo", "coupled-heat", "--transport", "{missing}", "--out", "{dir}/d.h5"], "--transport: "),
    (["demo", "coupled-heat", "--eos-table", "{texth5}", "--out", "{dir}/d.h5"], "not an EOS table"),
    (["demo", "coupled-heat", "--eos-table", "{empty_table}", "--out", "{dir}/d.h5"], "has no fit yet"),
    (["demo", "coupled-heat", "--seed", "-1", "--out", "{dir}/d.h5"], "seed: must be >= 0, got -1"),
    (["demo", "coupled-heat", "--out", "{nodir}/d.h5"], "--out: directory"),
    (["demo", "coupled-heat", "--dr", "nan", "--out", "{dir}/d.h5"], "dr"),
    (["demo", "coupled-couette", "--runs", "-2", "--out", "{dir}/d.h5"], "runs: must be an integer >= 1, got -2"),
    (["demo", "coupled-couette", "--startup-time", "0", "--out", "{dir}/d.h5"], "startup_time: must be"),
    # run
    (["run", "{dir}/none.toml"], "none.toml: no such case file"),
    (["run", "{text}"], "notes.txt: not valid TOML"),
    (["run", str(ROOT / "examples/heat_conduction.toml"), "--steps", "0", "--out", "{dir}/r.h5"],
     "steps: must be >= 1, got 0"),
    (["run", str(ROOT / "examples/heat_conduction.toml"), "--out", "{texth5}"], "--out: "),
    (["run", str(ROOT / "examples/heat_conduction.toml"), "--out", "{nodir}/r.h5"], "--out: directory"),
    (["run", str(ROOT / "examples/heat_conduction.toml"), "--out", "{plain}"], "is not a hybrid-flow/1 file"),
]


@pytest.mark.parametrize("argv, expect", CLI_CASES, ids=[f"{k}-{' '.join(a[:2])}" for k, (a, _) in enumerate(CLI_CASES)])
def test_bad_cli_input_is_one_line_naming_the_parameter(argv, expect, files, capsys):
    _one_line(capsys, _fill(argv, files), expect.format(**files))


# ------------------------------------------------------------------ TOML cases

DELETE = object()
HEAT = ROOT / "examples" / "heat_conduction.toml"


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, str):
        return '"' + v + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(v)


def _dump(data: dict) -> str:
    """TOML of a case dict (scalars, lists and nested tables only)."""
    lines, tables = [], []

    def walk(d, prefix):
        scalars = {k: v for k, v in d.items() if not isinstance(v, dict)}
        if prefix or scalars:
            if prefix:
                lines.append(f"[{prefix}]")
            lines.extend(f"{k} = {_toml_value(v)}" for k, v in scalars.items())
        for k, v in d.items():
            if isinstance(v, dict):
                walk(v, f"{prefix}.{k}" if prefix else k)

    walk(data, "")
    return "\n".join(lines + tables) + "\n"


def _mutated(tmp_path, changes: dict, files) -> Path:
    data = tomllib.loads(HEAT.read_text())
    for key, value in changes.items():
        *where, last = key.split(".")
        d = data
        for w in where:
            d = d.setdefault(w, {})
        if value is DELETE:
            del d[last]
        else:
            d[last] = value.format(**files) if isinstance(value, str) else value
    path = tmp_path / "case.toml"
    path.write_text(_dump(data))
    return path


# (changes to heat_conduction.toml, what the one line must contain)
TOML_CASES = [
    ({"kernel.dr": -1.0}, "[kernel] dr: must be > 0, got -1"),
    ({"kernel.dr": "2.5"}, "[kernel] dr: must be a number, got '2.5'"),
    ({"kernel.name": "gauss"}, "[kernel] name: must be one of monaghan, lucy, cusp"),
    ({"fluid.rho": float("nan")}, "[fluid] rho: must be finite, got nan"),
    ({"fluid.rho": True}, "[fluid] rho: must be a number, got True"),
    ({"fluid.eta": -1.0}, "[fluid] eta: must be >= 0, got -1"),
    ({"fluid.nu": 0.5}, "[fluid] nu: give either eta, kappa"),
    ({"fluid.kappa": DELETE}, "[fluid] kappa: missing parameter"),
    ({"fluid.viscosty": "pair"}, "[fluid] viscosty: unknown key"),
    ({"fluid.background_pressure": "high"}, "[fluid] background_pressure"),
    ({"fluid.background_pressure": "hydrostatic", "fluid.shifting": "transport-velocity",
      "fluid.shifting_pressure": 1.0}, '[fluid] background_pressure: "hydrostatic" has no form with shifting'),
    ({"fluid.eos": "vdw"}, "[fluid] eos: must be one of ideal-gas-2d, paper or an EOS table file"),
    ({"fluid.eos": "{missing}"}, "[fluid] eos: cannot read EOS table"),
    ({"fluid.eos": "{texth5}"}, "[fluid] eos: cannot read EOS table"),
    ({"fluid.eos": "{plain}"}, "no 'layout' attribute"),
    ({"fluid.eos": "{empty_table}"}, "has no fit yet"),
    ({"fluid.eos": "{table}", "fluid.rho": 2.0}, "[fluid] rho: must be in [0.8, 1.2] for the EOS table table.h5"),
    ({"fluid.eos": "{table}", "walls.bottom.kT": 3.0}, "[walls.bottom] kT: must give e(rho, kT) in"),
    ({"run.steps": -10}, "[run] steps: must be >= 1, got -10"),
    ({"run.steps": 1.5}, "[run] steps: must be an integer, got 1.5"),
    ({"run.dt": float("inf")}, "[run] dt: must be finite, got inf"),
    ({"run.sample_every": 0}, "[run] sample_every: must be >= 1, got 0"),
    ({"run.check_dt": "yes"}, "[run] check_dt: must be true or false"),
    ({"run": DELETE}, "[run]: missing table"),
    ({"run.dt": DELETE}, "[run] dt: missing parameter"),
    ({"extra.x": 1}, "extra: unknown key"),
    ({"case": "poiseuille"}, "case: must be one of heat_conduction, couette, rayleigh_benard"),
    ({"channel.width": 8.5}, "[channel] width: must be a multiple of spacing = 1"),
    ({"channel.wall_rows": 0}, "[channel] wall_rows: must be >= 1, got 0"),
    ({"channel.lattice": "triangular"}, "[channel] lattice: must be one of square, hexagonal"),
    ({"walls.top.y": 2.0, "kernel.dr": 2.5}, "[walls.top] y: must be >= bottom y + 2 dr = 5"),
    ({"channel.walls": "mirror"}, "[channel] walls: must be one of fixed, extrapolated, got 'mirror'"),
    ({"fluid.viscosity": "stress"}, "[channel] walls: 'extrapolated' needs viscosity='pair'"),
    ({"walls.bottom.kT": 0.0}, "[walls.bottom] kT: must be > 0, got 0"),
    ({"walls.side.y": 1.0}, "[walls] side: unknown key"),
    ({"perturbation.rolls": 3}, "[perturbation] rolls: must be even"),
    ({"analysis.times": [5.0, 3.0]}, "[analysis] times: must increase"),
    ({"analysis.times": [-1.0]}, "[analysis] times: must be > 0, got -1"),
]


@pytest.mark.parametrize("changes, expect", TOML_CASES, ids=[",".join(c) for c, _ in TOML_CASES])
def test_bad_case_file_is_one_line_naming_the_key(changes, expect, files, tmp_path, capsys):
    case = _mutated(tmp_path, changes, files)
    line = _one_line(capsys, ["run", str(case), "--out", str(tmp_path / "r.h5"), "--quiet", "--no-plots"], expect)
    assert line.startswith("hybrid: error: case.toml: "), line
    assert not (tmp_path / "r.h5").exists()  # refused before any output


def test_the_unmutated_case_passes_the_checks(tmp_path, files):
    """The mutations start from a valid case (else every test above would pass for one reason)."""
    from hybrid.flows import config

    cfg = config.load(_mutated(tmp_path, {}, files))
    assert cfg.case == "heat_conduction" and cfg.run.steps == 3500
    table_case = config.load(_mutated(tmp_path, {"fluid.eos": "{table}"}, files))
    assert table_case.eos().rho_range == (0.9, 1.1)


@pytest.mark.parametrize("argv, expect", [
    (["eos", "point", "--n", "many"], "argument --n: invalid int value"),
    (["eos", "show", "{text}"], "not an EOS table (not an HDF5 file)"),
    (["lyapunov", "sph", "--kernel", "gauss", "--out", "{dir}/s.h5"], "kernel: must be one of"),
])
def test_bad_input_from_a_shell_is_one_line_and_no_traceback(argv, expect, files):
    """A few through a real process: what a user sees, stderr exactly one line."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-m", "hybrid.cli", *_fill(argv, files)], capture_output=True,
                       text=True, timeout=120, env=env, cwd=ROOT)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and expect in lines[0], r.stderr
