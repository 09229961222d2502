"""EOS state points against the paper, and the ``hybrid eos point`` command line."""

import json
import subprocess
import sys

import pytest

from hybrid.eos.point import PAPER_RHO1_KT1, PointParams, run_state_point


def test_default_state_point_reproduces_paper():
    """rho = 1, kT = 1 with the defaults: PV/N = 5.04 within 1%, E/N = 1.44 within 0.5%."""
    res = run_state_point(PointParams())
    assert res.N >= 400
    assert res.P_err < 0.01
    assert res.P / res.rho == pytest.approx(PAPER_RHO1_KT1["PV/N"], rel=0.01)
    assert res.E == pytest.approx(PAPER_RHO1_KT1["E/N"], rel=0.005)
    assert res.E - res.PE == pytest.approx(1.0, rel=1e-12)  # K/N = kT exactly (isokinetic)


def hybrid(*args):
    return subprocess.run([sys.executable, "-m", "hybrid.cli", *args], capture_output=True, text=True)


def test_cli_json_is_the_only_stdout():
    r = hybrid("eos", "point", "--rho", "0.95", "--kT", "1.05", "--n", "100", "--steps", "2000",
               "--equil", "200", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    for key in ("rho", "kT", "N", "steps", "P", "P_err", "E", "E_err"):
        assert key in out
    assert out["rho"] == 0.95 and out["N"] == 100 and out["steps"] == 2000
    assert out["E"] > out["kT"]  # repulsive potential: positive potential energy


@pytest.mark.parametrize("args, name", [
    (["--rho", "0"], "rho"), (["--kT", "-1"], "kT"), (["--dt", "0"], "dt"),
    (["--n", "8"], "n"), (["--n", "401"], "n"), (["--engine", "gromacs"], "engine"),
    (["--steps", "10"], "steps"),
])
def test_cli_bad_input_is_one_line(args, name):
    r = hybrid("eos", "point", *args)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"hybrid: error: {name}:"), r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""
