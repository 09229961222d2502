"""The coupled band's fused kernels (issue 17's cost) against the calls they replace: the same numbers bit for bit.

Each fused kernel must reproduce the sequence of the engines' and the bridge's own kernels exactly (the coupled
crack's trajectory is checked against main's bit for bit; README, cost of the coupled crack), so each test here
runs both on random arrays and asserts equality, not a tolerance.
"""

import numpy as np

from coupling.bridging import _banded_solve, bath, bath_factors, damp, damp_bath
from coupling.solid_band import _dot
from md.integrators import close_open_drift, kick, kick_drift
from sph.eos import MieGruneisen, _at, _poly
from test_bridging import _bridge


def test_damp_bath_is_damp_then_bath_and_transfer_is_scipys_product():
    """damp_bath (the band's one call per half step, the bath's factors computed once) gives the velocities and
    the two takes of damp then bath; Bridge.transfer (compiled) gives scipy's M_a N (G^-1 F)."""
    X, nodes, N, b = _bridge()
    n = X.shape[0]
    rng = np.random.default_rng(7)
    v, e1, e2 = (rng.standard_normal((n, 2)) for _ in range(3))
    temps, rates, h, var = rng.uniform(0.0, 0.02, n), rng.uniform(0.0, 50.0, n), 0.025, 0.01
    v1 = v.copy()
    taken = (damp(b.ops, v1, h, temps, e1), bath(b.ops, v1, h, rates, var, e2))
    v2 = v.copy()
    fused = damp_bath(b.ops, v2, h, temps, e1, *bath_factors(rates, b.ops[11], h, var), e2)
    assert np.array_equal(v1, v2) and fused == taken and v1[b.ops[11]].std() > 0
    F = rng.standard_normal((nodes.shape[0], 2))
    z = F.copy()
    _banded_solve(b.ops[6], z)
    assert np.array_equal(b.transfer(F), b.mu[:, None] * (N @ z))


def test_close_open_drift_is_kick_then_kick_drift():
    """md_substeps' pass between two sub-steps: the engine's closing kick, then its opening kick and drift and
    the ledger's f.v, the same velocities, positions, largest squared displacement and sum."""
    rng = np.random.default_rng(8)
    n = 500
    v, a, f, x = (rng.standard_normal((n, 2)) for _ in range(4))
    x_ref = x + 0.1 * rng.standard_normal((n, 2))
    ones, h, dt = np.ones(n), 0.0025, 0.005
    v1, x1 = v.copy(), x.copy()
    kick(False, v1, a, ones, ones, h, 0.0)
    far = kick_drift(False, v1, a, ones, ones, h, 0.0, x1, dt, x_ref)[1]
    fv = _dot(f, v1)
    v2, x2 = v.copy(), x.copy()
    assert close_open_drift(v2, a, f, x2, x_ref, h, dt) == (far, fv)
    assert np.array_equal(v1, v2) and np.array_equal(x1, x2)


def test_compiled_polynomials_are_numpys():
    """sph.eos.poly_values (Horner after the domain map) against numpy.polynomial.Polynomial on random
    polynomials, their derivatives and a scalar, and the Mie-Grueneisen law's values with them."""
    rng = np.random.default_rng(9)
    for _ in range(50):
        p = np.polynomial.Polynomial(rng.normal(size=rng.integers(1, 10)) * 10.0 ** rng.integers(-3, 4))
        x = 0.1 * rng.standard_normal(300)
        for q in (p, p.deriv(1), p.deriv(2)):
            assert np.array_equal(_at(_poly(q), x), q(x))
            assert _at(_poly(q), np.asarray(0.03)) == q(0.03)
    eos = MieGruneisen(0.9, [-3.0, 0.1, 8.0, -2.0, 4.0], [2.5, 1.0, -0.5])
    rho = 0.9 * (1.0 + 0.02 * rng.standard_normal(200))
    xr = rho / 0.9 - 1.0
    cold = np.polynomial.Polynomial(eos.cold)
    gamma = np.polynomial.Polynomial(eos.gamma)
    assert np.array_equal(eos._cold(rho)[1], cold.deriv(1)(xr) / 0.9)
    assert np.array_equal(eos.grueneisen(rho, 1), gamma.deriv(1)(xr) / 0.9)
