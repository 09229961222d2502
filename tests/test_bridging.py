"""The pieces of the solid handshake against independent references: finite differences of the
weighted energies, exact conservation of the weighted SPH, and the bridging algebra against dense
linear algebra (issue 15)."""

import numpy as np
import pytest

from coupling.bridging import Bridge, blend, hat_basis
from hybrid.core.box import Box
from hybrid.core.neighbours import build_half_list
from md import HolianLJ
from md.forces import pair_forces, weighted_pair_forces
from md.state import triangular_lattice
from sph import SPHParams, SPHState, SPHSystem, WeightFunction, LinearEOS, elastic, square_lattice, unpack


def _crystal(seed=0):
    pot = HolianLJ()
    x, box = triangular_lattice(120, 0.9164864)
    x += 0.03 * np.random.default_rng(seed).standard_normal(x.shape)
    return pot, box.wrap(x), box, build_half_list(box.wrap(x), box.lengths, box.periodic, pot.r_cut + 0.3)


def _weighted(pot, x, box, nl, c, site=None):
    f, w = np.zeros_like(x), np.zeros((2, 2))
    u = weighted_pair_forces(pot.kind, pot.params, x, box.lengths, *nl, c, f, w,
                             np.zeros(0) if site is None else site)
    return u, f, w


def test_weighted_pair_forces_reduce_to_pair_forces_and_are_the_weighted_energy_gradient():
    pot, x, box, nl = _crystal()
    f0, w0 = np.zeros_like(x), np.zeros((2, 2))
    u0 = pair_forces(pot.kind, pot.params, x, box.lengths, *nl, f0, w0, np.zeros((1, 1, 2)), np.zeros((1, 2, 2)))
    site = np.zeros(x.shape[0])
    u1, f1, w1 = _weighted(pot, x, box, nl, np.ones(x.shape[0]), site)
    assert u1 == pytest.approx(u0, rel=1e-14) and site.sum() == pytest.approx(u0, rel=1e-13)
    assert np.abs(f1 - f0).max() < 1e-13 and np.abs(w1 - w0).max() < 1e-12
    c = np.random.default_rng(1).uniform(0.0, 1.0, x.shape[0])
    u, f, _ = _weighted(pot, x, box, nl, c, site)
    assert site.sum() == pytest.approx(u, rel=1e-13)
    assert np.abs(f.sum(axis=0)).max() < 1e-12  # third law pair by pair
    fo = np.empty_like(x)  # forces only (the steps between samples): the same forces
    assert weighted_pair_forces(pot.kind, pot.params, x, box.lengths, *nl, c, fo, np.zeros((0, 0)), np.zeros(0)) == 0.0
    assert np.array_equal(fo, f)
    h = 1e-6
    for i in (3, 57):
        for a in (0, 1):
            xp, xm = x.copy(), x.copy()
            xp[i, a] += h
            xm[i, a] -= h
            fd = -(_weighted(pot, xp, box, nl, c)[0] - _weighted(pot, xm, box, nl, c)[0]) / (2 * h)
            assert f[i, a] == pytest.approx(fd, rel=1e-6, abs=1e-9)


def _sph_body(weight, seed=1):
    rng = np.random.default_rng(seed)
    W = WeightFunction("monaghan", 2.5, 2)
    x = square_lattice(8, 8, 1.0) + 0.05 * rng.standard_normal((64, 2))
    rho = 0.9164864
    law = elastic(24.7451, artificial_stress=0.3, spacing=1.0)
    h = law.initial_history(64, 2, rho)
    h[:, :4] = rng.normal(0.0, 0.5, (64, 4))
    h[:, 2] = h[:, 1]
    h[:, 4] *= 1.0 + 0.01 * rng.standard_normal(64)
    st = SPHState(x, 0.1 * rng.standard_normal((64, 2)), 0.0, rho, Box([8.0, 8.0]), h=h)
    return st, SPHSystem(st, SPHParams(W, LinearEOS(49.49, rho), law=law), weight=weight)


def test_sph_energy_weights_conserve_the_weighted_energy_and_momentum():
    """d/dt sum alpha m (v^2/2 + e) = -(work of the forces on weightless particles), exactly, and
    the forces (alpha m a, or m a where alpha = 0) sum to zero: the pair terms cancel."""
    alpha = np.random.default_rng(2).uniform(0.0, 1.0, 64)
    alpha[:6] = 0.0
    st, sys = _sph_body(alpha)
    y = st.pack()
    _, v, _ = unpack(y, 64, 2, 5)
    _, a, de = unpack(sys.rhs(0.0, y), 64, 2, 5)
    m = st.m
    force = np.where(alpha > 0, alpha, 1.0)[:, None] * m[:, None] * a
    power = np.sum(alpha * m * (np.sum(v * a, axis=1) + de)) + np.sum((force * v)[alpha == 0])
    scale = np.sum(alpha * m * np.abs(de))
    assert abs(power) < 1e-13 * scale
    assert np.abs(force.sum(axis=0)).max() < 1e-12 * np.abs(force).sum()
    _, ref = _sph_body(None)
    _, a1, _ = unpack(ref.rhs(0.0, y), 64, 2, 5)
    _, a2, _ = unpack(_sph_body(np.ones(64))[1].rhs(0.0, y), 64, 2, 5)
    assert np.abs(a1 - a2).max() < 1e-13 * np.abs(a1).max()


def test_sph_weights_refuse_terms_without_a_weighted_form():
    st, _ = _sph_body(None)
    W = WeightFunction("monaghan", 2.5, 2)
    law = elastic(24.7451, alpha=1.0)
    with pytest.raises(ValueError, match="artificial viscosity"):
        SPHSystem(st, SPHParams(W, LinearEOS(49.49, 0.9164864), law=law), weight=np.ones(64))
    with pytest.raises(ValueError, match="weight: must be 64 numbers"):
        SPHSystem(st, SPHParams(W, LinearEOS(49.49, 0.9164864), law=elastic(24.7451)), weight=np.full(64, 1.5))


def _bridge(seed=3, ghosts=True):
    rng = np.random.default_rng(seed)
    s, lx = 2.0, 4.0  # two columns
    nodes = np.array([[(c + 0.5) * s, (r + 0.5) * s] for r in range(5) for c in range(2)])
    X = np.column_stack([rng.uniform(0.0, lx, 300), rng.uniform(1.0, 9.0, 300)])
    X = np.vstack([X, [[1.0, 9.6], [1.0, 11.2]]])  # beyond the last row (9): no hats
    N = hat_basis(X, nodes, s, lx)
    mu = rng.uniform(0.2, 1.0, X.shape[0])
    d = rng.uniform(0.5, 3.0, nodes.shape[0])
    if ghosts:
        d[:2] = 0.0
    gamma = rng.uniform(0.0, 2.0, X.shape[0])
    return X, nodes, N, Bridge(N, mu, d, gamma)


def test_hats_are_a_partition_of_unity_and_reproduce_linear_fields():
    X, nodes, N, _ = _bridge()
    inside = (X[:, 1] >= 1.0) & (X[:, 1] <= 9.0)
    assert np.abs(np.asarray(N.sum(axis=1)).ravel()[inside] - 1.0).max() < 1e-14
    assert N.getnnz(axis=1)[~inside].sum() == 0
    lin = 0.3 + 0.7 * nodes[:, 1] + 0.0 * nodes[:, 0]
    assert np.abs((N @ lin)[inside] - (0.3 + 0.7 * X[inside, 1])).max() < 1e-13


def test_bridge_operators_match_dense_linear_algebra():
    """coarse = the mass-weighted least-squares fit, accelerate = (M_a + phi^T D phi)^-1, the damping
    force = -(I-P)^T Gamma (I-P) v with no coarse component, dissipative, and transfer keeps totals."""
    X, nodes, N, b = _bridge()
    rng = np.random.default_rng(4)
    Nd = N.toarray()
    Ma = np.diag(b.mu)
    G = Nd.T @ Ma @ Nd
    phi = np.linalg.solve(G, Nd.T @ Ma)
    v = rng.standard_normal((X.shape[0], 2))
    assert np.abs(b.coarse(v) - phi @ v).max() < 1e-12
    Meff = Ma + phi.T @ np.diag(b.d) @ phi
    g = rng.standard_normal((X.shape[0], 2))
    assert np.abs(b.accelerate(g) - np.linalg.solve(Meff, g)).max() < 1e-10 * np.abs(g).max() / b.mu.min()
    F = rng.standard_normal((nodes.shape[0], 2))
    assert np.abs(b.transfer(F) - phi.T @ F).max() < 1e-12
    assert np.abs(b.transfer(F).sum(axis=0) - F.sum(axis=0)).max() < 1e-12  # phi reproduces constants
    coupled = Nd.sum(axis=1) > 0
    IP = np.eye(X.shape[0]) - Nd @ phi
    IP[~coupled] = 0.0
    fd = -IP.T @ np.diag(b.gamma * b.mu) @ IP @ v
    v1 = v.copy()
    absorbed = b.damp(v1, 0.01)
    assert np.abs((v1 - v) - 0.01 * fd / b.mu[:, None]).max() < 1e-13
    assert np.abs(Nd.T @ fd).max() < 1e-12  # no coarse component: the slaved particles feel nothing
    k = lambda u: 0.5 * np.sum(b.mu[:, None] * u * u)
    assert absorbed == pytest.approx(k(v) - k(v1), rel=1e-12) and absorbed > 0



def test_bath_is_the_exact_ornstein_uhlenbeck_step_of_the_fine_motion():
    """At a uniform rate r the bath takes the fine part (I - P) v to exp(-r h) of itself at any r h (0.01 to 50;
    an explicit friction step diverges beyond 2) and leaves the slaved velocities phi v alone; with noise of
    variance T the fine motion is at equipartition over the fine space, sum_i <v'_i^2> = T (n_coupled - n_slaved)
    per component, and the atoms' rows share it as the projector Q's diagonal (dense linear algebra); its take
    is the kinetic energy it removed."""
    X, nodes, N, b = _bridge()
    n = X.shape[0]
    Nd = N.toarray()
    Ma = np.diag(b.mu)
    phi = np.linalg.solve(Nd.T @ Ma @ Nd, Nd.T @ Ma)
    coupled = Nd.sum(axis=1) > 0
    IP = np.eye(n) - Nd @ phi
    IP[~coupled] = 0.0
    v = np.random.default_rng(5).standard_normal((n, 2))
    k = lambda u: 0.5 * np.sum(b.mu[:, None] * u * u) + 0.5 * np.sum(b.d[:, None] * (phi @ u) ** 2)
    for rh in (0.01, 2.5, 50.0):
        v1 = v.copy()
        taken = b.bath(v1, rh, np.ones(n), 0.0)  # the friction alone
        assert np.abs(IP @ v1 - np.exp(-rh) * (IP @ v)).max() < 1e-12
        assert np.abs(phi @ (v1 - v)).max() < 1e-12
        assert taken == pytest.approx(k(v) - k(v1), rel=1e-12) and taken > 0
    Q = np.eye(n) - Ma @ Nd @ np.linalg.solve(Nd.T @ Ma @ Ma @ Nd, Nd.T @ Ma)
    T, rng, samples = 0.7, np.random.default_rng(6), 2000
    fine2 = np.empty((samples, n))
    for q in range(samples):  # r h = 50: every call a fresh draw of the fine motion
        b.bath(v, 50.0, np.ones(n), T, rng)
        fine2[q] = 0.5 * np.sum((IP @ v) ** 2, axis=1)  # per component
    total = fine2.sum(axis=1)
    dof = coupled.sum() - nodes.shape[0]
    err = total.std(ddof=1) / np.sqrt(samples)
    assert err < 0.005 * T * dof and abs(total.mean() - T * dof) < 4 * err
    share = fine2.mean(axis=0)[coupled] / T
    assert np.abs(share - np.diag(Q)[coupled]).max() < 5 / np.sqrt(samples)  # each a mean of 2000 exponentials


def test_blend_is_a_smooth_step_with_its_derivatives():
    y = np.linspace(-1.0, 11.0, 241)
    a = blend(y, 0.0, 10.0)
    assert a[0] == 0 and a[-1] == 1 and np.all(np.diff(a) >= 0)
    h = 1e-4
    d1 = (blend(y + h, 0.0, 10.0) - blend(y - h, 0.0, 10.0)) / (2 * h)
    d2 = (blend(y + h, 0.0, 10.0, 1) - blend(y - h, 0.0, 10.0, 1)) / (2 * h)
    inner = (y > 0.01) & (y < 9.99)
    assert np.abs(blend(y, 0.0, 10.0, 1) - d1)[inner].max() < 1e-7
    assert np.abs(blend(y, 0.0, 10.0, 2) - d2)[inner].max() < 1e-6
    assert blend(0.0, 0.0, 10.0, 2) == 0 and blend(10.0, 0.0, 10.0, 2) == 0  # C2 at both ends
