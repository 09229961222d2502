"""SPH pair sums against an independent all-pairs reference, lattice sums, linear and quadratic fields."""

import itertools

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from sph import (IdealGas2D, KinematicTransport, PAPER, SPHParams, SPHState, SPHSystem, Transport,
                 lattice_mass, square_lattice)


def brute_force(W, state, eos, eta, eta_b, kappa, eps):
    """Full double sums over every particle and periodic image (numpy, no neighbour list).

    Implements the equations as printed: rho = sum m w; rho <grad v> = -sum m grad w v_ij;
    sigma = -P I + eta (L + L^T - (2/d) div I) + eta_b div I; dv/dt = sum m (S_i + S_j).grad w;
    de/dt = -sum m v_ij.S_i.grad w + sum m/(rho_i rho_j) 2 kappa (T_i - T_j) r w'/(r^2 + eps^2).
    """
    x, v, e, m, L = state.x, state.v, state.e, state.m, state.box.lengths
    n, d = x.shape
    reach = int(np.ceil(W.dr / L.min())) + 1
    shifts = np.array(list(itertools.product(range(-reach, reach + 1), repeat=d)), float)
    disp = x[:, None, None, :] - x[None, :, None, :] - shifts[None, None, :, :] * L  # (i, j, s, d)
    r = np.linalg.norm(disp, axis=-1)
    inside = (r < W.dr) & (r > 0)
    w, dw = W.evaluate(np.where(inside, r, 0.0))
    w = np.where(inside, w, 0.0)
    dw = np.where(inside, dw, 0.0)
    rho = m * W.w0 + np.einsum("j,ijs->i", m, w)
    g = np.where(inside[..., None], dw[..., None] * disp / np.where(inside, r, 1.0)[..., None], 0.0)
    vij = v[:, None, :] - v[None, :, :]
    kT = np.asarray(eos.temperature(rho, e))
    P = np.asarray(eos.pressure(rho, e))
    gv = -np.einsum("j,ijsa,ijb->iab", m, g, vij) / rho[:, None, None]
    gT = -np.einsum("j,ijsa,ij->ia", m, g, kT[:, None] - kT[None, :]) / rho[:, None]
    div = np.trace(gv, axis1=1, axis2=2)
    eye = np.eye(d)
    sigma = (-P[:, None, None] * eye + eta * (gv + gv.transpose(0, 2, 1) - (2.0 / d) * div[:, None, None] * eye)
             + eta_b * div[:, None, None] * eye)
    S = sigma / rho[:, None, None] ** 2
    acc = np.einsum("j,ijab,ijsb->ia", m, S[:, None] + S[None, :], g)
    de = -np.einsum("j,ija,iab,ijsb->i", m, vij, S, g)
    rdw = np.where(inside, r * dw / (r * r + eps * eps), 0.0)
    de += np.einsum("j,ij,ijs->i", m, 2 * kappa * (kT[:, None] - kT[None, :]) / np.outer(rho, rho), rdw)
    return dict(rho=rho, grad_v=gv, grad_kT=gT, stress=sigma, accel=acc, de_dt=de)


@pytest.mark.parametrize("name, dim, edge", [("lucy", 2, 5.0), ("monaghan", 2, 5.0), ("cusp", 2, 5.0),
                                             ("lucy", 2, 2.2), ("monaghan", 3, 3.1)])
def test_pair_sums_match_all_pairs_reference(name, dim, edge):
    """Density, gradients, stress, accelerations and de/dt equal the all-image double sums.

    ``edge`` 2.2 < 2 dr puts several images of one particle (itself included) in range.
    """
    rng = np.random.default_rng(7)
    n = 30 if dim == 2 else 24
    W = WeightFunction(name, 1.6, dim)
    box = Box([edge] * dim)
    state = SPHState(rng.uniform(0, edge, (n, dim)), rng.normal(0, 0.3, (n, dim)),
                     rng.uniform(0.5, 1.5, n), rng.uniform(0.8, 1.2, n), box)
    eta, eta_b, kappa = 0.3, 0.2, 0.5
    params = SPHParams(W, IdealGas2D(), Transport(eta, eta_b, kappa), softening=0.01)
    ref = brute_force(W, state, IdealGas2D(), eta, eta_b, kappa, 0.01 * W.dr)
    f = SPHSystem(state, params).fields(state.pack())
    for key, val in ref.items():
        np.testing.assert_allclose(getattr(f, key), val, rtol=1e-12, atol=1e-12 * np.abs(val).max(),
                                   err_msg=key)


def test_2d_stress_is_the_paper_form():
    """sigma = -P I + eta (grad v + grad v^T) + (eta_b - eta)(div v) I in 2D."""
    rng = np.random.default_rng(3)
    W = WeightFunction("lucy", 1.5, 2)
    state = SPHState(rng.uniform(0, 4, (25, 2)), rng.normal(0, 1, (25, 2)), 1.0, 1.0, Box([4, 4]))
    f = SPHSystem(state, SPHParams(W, IdealGas2D(), Transport(0.7, 0.4, 0))).fields(state.pack())
    L, div = f.grad_v, np.trace(f.grad_v, axis1=1, axis2=2)
    paper = (-f.P[:, None, None] * np.eye(2) + 0.7 * (L + L.transpose(0, 2, 1))
             + (0.4 - 0.7) * div[:, None, None] * np.eye(2))
    np.testing.assert_allclose(f.stress, paper, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("dim", [2, 3])
def test_summation_density_of_uniform_lattice(dim):
    """Periodic lattice: every rho_i = m (w(0) + lattice sum), and lattice_mass makes it rho."""
    W = WeightFunction("lucy", 3.0, dim)
    n, a = 7, 1.0
    grid = np.stack(np.meshgrid(*[np.arange(n) * a] * dim, indexing="ij"), -1).reshape(-1, dim)
    ks = np.array(list(itertools.product(range(-3, 4), repeat=dim)), float) * a
    lattice_sum = W(np.linalg.norm(ks, axis=1)).sum()  # self term (k = 0) included
    state = SPHState(grid + 0.25, 0.0, 1.0, 0.8, Box([n * a] * dim))
    rho = SPHSystem(state, SPHParams(W)).fields(state.pack()).rho
    np.testing.assert_allclose(rho, 0.8 * lattice_sum, rtol=1e-13)
    m = lattice_mass(W, a, 1.3)
    assert m * lattice_sum == pytest.approx(1.3, rel=1e-13)
    assert abs(lattice_sum * a ** dim - 1) < 5e-3  # discretisation of int w dV = 1 at dr = 3a


def _shear_lattice(name, ratio):
    """Bounded-in-y lattice with v = x . G, G[1, 0] = 0.7 (v_x = 0.7 y), kT = 2 + 0.3 y."""
    W = WeightFunction(name, ratio, 2)
    nx, ny = 10, 30
    x = square_lattice(nx, ny, 1.0)
    G = np.array([[0.0, 0.0], [0.7, 0.0]])
    state = SPHState(x, x @ G, 2.0 + 0.3 * x[:, 1], 1.0, Box([nx, ny], periodic=[True, False]))
    interior = np.abs(x[:, 1] - ny / 2) < ny / 2 - ratio - 0.5
    return W, state, interior


@pytest.mark.parametrize("name", ["lucy", "monaghan"])
def test_linear_fields_reproduced_in_the_interior(name):
    """Uniform shear and a linear temperature: <grad v> = G and <grad kT> = (0, 0.3) to the
    lattice discretisation error (0.4% at dr = 3 spacings, 1.4% at 2), exact symmetry elsewhere."""
    errors = []
    for ratio in (2.0, 3.0):
        W, state, interior = _shear_lattice(name, ratio)
        f = SPHSystem(state, SPHParams(W)).fields(state.pack())
        gv, gT = f.grad_v[interior], f.grad_kT[interior]
        np.testing.assert_allclose(gv[:, [0, 0, 1], [0, 1, 1]], 0.0, atol=1e-13)
        np.testing.assert_allclose(gT[:, 0], 0.0, atol=1e-13)
        np.testing.assert_allclose(gv[:, 1, 0] / 0.7, gT[:, 1] / 0.3, rtol=1e-12)  # same moment sum
        errors.append(np.abs(gv[:, 1, 0] / 0.7 - 1).max())
    assert errors[1] < 4e-3 and errors[0] < 1.5e-2
    assert errors[1] < errors[0]


@pytest.mark.parametrize("name", ["lucy", "monaghan"])
def test_one_step_conduction_is_the_laplacian(name):
    """kT = 1 + a (y - y0)^2 at rest: rho de/dt = kappa lap kT = 2 a kappa in the interior (0.4%)."""
    W, state, interior = _shear_lattice(name, 3.0)
    y = state.x[:, 1]
    state.v[:] = 0.0
    state.e[:] = 1.0 + 0.01 * (y - 15.0) ** 2
    f = SPHSystem(state, SPHParams(W, IdealGas2D(), Transport(kappa=0.8))).fields(state.pack())
    np.testing.assert_allclose((f.rho * f.de_dt)[interior], 2 * 0.01 * 0.8, rtol=4e-3)


def test_kinematic_transport_uses_eos_heat_capacity():
    """eta = rho nu, kappa = rho c_v chi with c_v = 1/(dkT/de) of the paper's fit."""
    rho, e = np.array([0.95, 1.0, 1.05]), np.array([1.40, 1.443, 1.50])
    eta, eta_b, kappa = KinematicTransport(nu=0.2, nu_bulk=0.1, chi=0.3).coefficients(rho, e, PAPER)
    h = 1e-6
    cv = 2 * h / (PAPER.temperature(rho, e + h) - PAPER.temperature(rho, e - h))
    np.testing.assert_allclose(eta, 0.2 * rho, rtol=1e-15)
    np.testing.assert_allclose(eta_b, 0.1 * rho, rtol=1e-15)
    np.testing.assert_allclose(kappa, 0.3 * rho * cv, rtol=1e-9)


@pytest.mark.parametrize("bad, key", [(dict(eta=-1.0), "eta"), (dict(kappa=float("nan")), "kappa"),
                                      (dict(eta_bulk="x"), "eta_bulk")])
def test_bad_transport(bad, key):
    with pytest.raises(ValueError, match=f"^{key}: must"):
        Transport(**bad)
