"""EOS state points against the paper, and the ``hybrid eos point`` command line."""

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import quad

from hybrid.eos.point import PAPER_RHO1_KT1, PointParams, run_state_point


def test_default_state_point_reproduces_paper():
    """rho = 1, kT = 1 with the defaults: PV/N = 5.04 within 1%, E/N = 1.44 within 0.5%."""
    res = run_state_point(PointParams())
    assert res.N >= 400
    assert res.P_err < 0.01
    assert res.P / res.rho == pytest.approx(PAPER_RHO1_KT1["PV/N"], rel=0.01)
    assert res.E == pytest.approx(PAPER_RHO1_KT1["E/N"], rel=0.005)


def posch_virials(beta: float, n: int = 60) -> tuple[float, float]:
    r"""2D second and third virial coefficients of phi = 100 (1 - r^2)^4 (r < 1) by quadrature.

    :math:`B_2 = -\pi\int_0^1 f(r)\,r\,dr`, :math:`B_3 = -\tfrac13\iint f_{12} f_{13} f_{23}`
    with :math:`f = e^{-\beta\phi} - 1`; Gauss-Legendre in (r12, r13, angle), converged to
    1e-9 at n = 60 (the same code gives the hard-disk B3/B2^2 = 4/3 - sqrt(3)/pi to 2e-4).
    """
    f = lambda r: np.expm1(-beta * 100.0 * np.clip(1.0 - r * r, 0.0, None) ** 4)
    b2 = -np.pi * quad(lambda r: f(r) * r, 0.0, 1.0, epsabs=1e-14)[0]
    x, w = np.polynomial.legendre.leggauss(n)
    a, wa = 0.5 * (x + 1), 0.5 * w
    th, wt = np.polynomial.legendre.leggauss(2 * n)
    th, wt = 0.5 * np.pi * (th + 1), 0.5 * np.pi * wt
    A, B, T = np.meshgrid(a, a, th, indexing="ij")
    r23 = np.sqrt(np.maximum(A * A + B * B - 2 * A * B * np.cos(T), 0.0))
    integrand = f(A) * f(B) * f(r23) * A * B
    b3 = -(1.0 / 3.0) * 2 * np.pi * 2 * np.einsum("ijk,i,j,k->", integrand, wa, wa, wt)
    return b2, float(b3)


def test_low_density_point_follows_the_virial_series():
    """rho = 0.05, kT = 1: PV/N = kT (1 + B2 rho + B3 rho^2) and U/N = rho dB2/dbeta +
    (rho^2/2) dB3/dbeta, with B2 = 1.1206 and B3 = 0.9732 of the Posch potential by
    quadrature.  Measured (seeds 1-3): PV/N within 0.8 SE, U/N within 1.2 SE; the B3 terms
    (0.0024 and 0.00025) are each about 4 SE, so the run resolves both orders.  The SEs
    are bounded (measured 0.0005-0.0007 and 6-8e-5) so a noisier run cannot pass by its
    width; the neglected B4 terms are below 2e-4 and 3e-5 (|B4| < B2^3)."""
    rho, kT, h = 0.05, 1.0, 1e-3
    res = run_state_point(PointParams(rho=rho, kT=kT, n=400, steps=100_000, equil=5000, dt=0.004, seed=1))
    b2, b3 = posch_virials(1.0 / kT)
    (b2p, b3p), (b2m, b3m) = posch_virials(1.0 / kT + h), posch_virials(1.0 / kT - h)
    z, z_err = res.P / (rho * kT), res.P_err / (rho * kT)
    u = rho * (b2p - b2m) / (2 * h) + 0.5 * rho ** 2 * (b3p - b3m) / (2 * h)
    assert z_err < 1e-3 and res.PE_err < 1.2e-4, (z_err, res.PE_err)
    assert z == pytest.approx(1 + b2 * rho + b3 * rho ** 2, abs=3 * z_err + 2e-4)
    assert res.PE == pytest.approx(u, abs=3 * res.PE_err + 3e-5)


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
    # the numbers are those of the library run with the same parameters
    res = run_state_point(PointParams(rho=0.95, kT=1.05, n=100, steps=2000, equil=200))
    for key in ("P", "P_err", "E", "E_err"):
        assert out[key] == pytest.approx(getattr(res, key), rel=1e-12), key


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
