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


def _chunk_system(dim=2, seed=7):
    """A jittered periodic lattice (2D 30 x 30 or 3D 9^3) with its list and compact arrays, cell order."""
    from hybrid.core.kernels import WeightFunction as WF
    rng = np.random.default_rng(seed)
    side = 30 if dim == 2 else 9
    g = np.arange(side) + 0.5
    x = np.stack(np.meshgrid(*[g] * dim, indexing="ij"), -1).reshape(-1, dim)
    x = x + rng.normal(0.0, 0.08, x.shape)
    v = rng.normal(0.0, 0.1, x.shape)
    W = WF("lucy", 2.2, dim)
    st = SPHState(Box([float(side)] * dim).wrap(x), v, 1.0, lattice_mass(W, 1.0, 1.0), Box([float(side)] * dim))
    system = SPHSystem(st, SPHParams(W, IdealGas2D(), Transport(0.1, 0.1, 0.1), skin=0.4))
    system.rhs(0.0, st.pack())
    system.rhs(0.0, st.pack())  # the list kept: its positions and velocities gathered into the system's arrays
    assert system.rebuilds == 1
    return system


@pytest.mark.parametrize("dim", [2, 3])
def test_density_chunks_give_one_compact_list_and_the_same_sums(dim):
    """The threaded density pass (chunks >= 1 into scratch, copied to their final offsets; kept
    buffers) writes the compact list of one chunk bit for bit, the density and velocity gradient
    to round-off, and repeats bit for bit with reused buffers (any thread count runs the chunks)."""
    from sph.equations import pair_buffers, summation_density_work
    s = _chunk_system(dim)
    k, (start, jlist, image, shifts) = s.kernel, s._list
    n = s.n
    cap = s._pairs[1].shape[0]
    out = {}
    for nchunks in (1, 2, 3, 3):
        work = pair_buffers(n, dim, start, nchunks) if nchunks not in out else work
        cp = (np.empty(n + 1, np.int64), np.full(cap, -1, np.int64), np.empty(cap), np.empty((cap, dim)))
        rho, gv = np.empty(n), np.empty((n, dim, dim))
        npairs = summation_density_work(k.code, k.dr, k.norm, s._xs, s._m, s.box.lengths, start, jlist, image,
                                        shifts, rho, *cp, s._vs, True, gv, nchunks, work)
        res = (cp[0], cp[1][:npairs], cp[2][:npairs], cp[3][:npairs], rho, gv)
        if nchunks in out:
            for a, b in zip(out[nchunks], res):
                assert np.array_equal(a, b)
        out[nchunks] = res
    ref = out[1]
    assert ref[0][-1] == ref[1].shape[0] > 2 * n  # about 3.5 pairs within dr per particle
    for nchunks in (2, 3):
        for a, b in zip(ref[:4], out[nchunks][:4]):
            assert np.array_equal(a, b)  # the compact list: contents and order
        for a, b in zip(ref[4:], out[nchunks][4:]):
            np.testing.assert_allclose(b, a, rtol=1e-13, atol=1e-13 * np.abs(a).max())


def test_threaded_momentum_energy_with_kept_buffers_matches_one_chunk():
    from sph.equations import momentum_energy_work, pair_buffers
    s = _chunk_system()
    xs, v, rho, S, kT, eta, eta_b, kappa, isotropic, conduct = s._last[:10]
    n, dim = v.shape
    acc1, de1 = np.empty((n, dim)), np.empty(n)
    momentum_energy_work(*s._pairs, v, s._m, rho, S, isotropic, kT, kappa, conduct, 1e-4, acc1, de1, 1,
                         pair_buffers(n, dim, s._list[0], 1))
    work = pair_buffers(n, dim, s._list[0], 3)
    runs = []
    for _ in range(2):
        acc, de = np.full((n, dim), np.nan), np.full(n, np.nan)
        momentum_energy_work(*s._pairs, v, s._m, rho, S, isotropic, kT, kappa, conduct, 1e-4, acc, de, 3, work)
        runs.append((acc, de))
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])
    np.testing.assert_allclose(runs[0][0], acc1, rtol=1e-12, atol=1e-12 * np.abs(acc1).max())
    np.testing.assert_allclose(runs[0][1], de1, rtol=1e-12, atol=1e-12 * np.abs(de1).max())


@pytest.mark.parametrize("dim", [2, 3])
def test_split_density_list_gives_the_same_momentum_and_compact_list(dim):
    """The density pass with its chunks' pairs left in the threads' scratch (``move`` False), the
    momentum/energy pass that reads them there and the later compaction: the same numbers, bit for
    bit, as the pass that compacts at once (2 and 3 chunks; the 1-chunk list is the reference)."""
    from sph.equations import (compact_split, momentum_energy_split, momentum_energy_work, pair_buffers,
                               summation_density_split, summation_density_work)
    s = _chunk_system(dim)
    k, (start, jlist, image, shifts) = s.kernel, s._list
    xs, v, rho0, S, kT, eta, eta_b, kappa, isotropic, conduct = s._last[:10]
    n, cap = s.n, s._pairs[1].shape[0]
    args = (k.code, k.dr, k.norm, s._xs, s._m, s.box.lengths, start, jlist, image, shifts)
    one = (np.empty(n + 1, np.int64), np.empty(cap, np.int64), np.empty(cap), np.empty((cap, dim)))
    npairs = summation_density_work(*args, np.empty(n), *one, s._vs, True, np.empty((n, dim, dim)), 1,
                                    pair_buffers(n, dim, start, 1))
    for nchunks in (2, 3):
        res = []
        for split in (False, True):
            work = pair_buffers(n, dim, start, nchunks)
            cp = (np.empty(n + 1, np.int64), np.full(cap, -1, np.int64), np.empty(cap), np.empty((cap, dim)))
            rho, gv = np.empty(n), np.empty((n, dim, dim))
            acc, de = np.full((n, dim), np.nan), np.full(n, np.nan)
            if split:
                assert summation_density_split(*args, rho, *cp, s._vs, True, gv, nchunks, work, False) == npairs
                momentum_energy_split(*cp, v, s._m, rho0, S, isotropic, kT, kappa, conduct, 1e-4, acc, de, nchunks,
                                      work)
                compact_split(*cp, start, nchunks, work)
            else:
                assert summation_density_work(*args, rho, *cp, s._vs, True, gv, nchunks, work) == npairs
                momentum_energy_work(*cp, v, s._m, rho0, S, isotropic, kT, kappa, conduct, 1e-4, acc, de, nchunks,
                                     work)
            res.append((cp[0], cp[1][:npairs], cp[2][:npairs], cp[3][:npairs], rho, gv, acc, de))
        for a, b in zip(*res):
            assert np.array_equal(a, b)
        for a, b in zip(one, res[1][:4]):
            assert np.array_equal(a[:b.shape[0]], b)


def test_gather_and_scatter_kernels_are_the_numpy_expressions():
    """:func:`sph.state.gather_state` and :func:`sph.state.scatter_rates` on 1 and 3 chunks: the
    numbers of the fancy-indexing expressions they replace, bit for bit."""
    from sph.state import gather_state, scatter_rates, unpack
    rng = np.random.default_rng(3)
    n, dim = 1001, 2
    y = rng.normal(size=n * (2 * dim + 1))
    perm = rng.permutation(n)
    offset, x_build = rng.normal(size=(n, dim)), rng.normal(size=(n, dim))
    acc, de = rng.normal(size=(n, dim)), rng.normal(size=n)
    x, v, e = unpack(y, n, dim)
    xf = x - offset
    d2 = ((xf - x_build) ** 2).sum(axis=1).max()
    want = np.empty_like(y)
    want[:n * dim] = y[n * dim:2 * n * dim]
    want[n * dim:2 * n * dim].reshape(n, dim)[perm] = acc
    want[2 * n * dim:][perm] = de
    for nchunks in (1, 3):
        xs, vs, es = np.empty((n, dim)), np.empty((n, dim)), np.empty(n)
        got = gather_state(y, perm, offset, x_build, xs, vs, es, nchunks)
        assert np.array_equal(xs, xf[perm]) and np.array_equal(vs, v[perm]) and np.array_equal(es, e[perm])
        assert got == d2
        out = np.full_like(y, np.nan)
        scatter_rates(y, perm, acc, de, out, nchunks)
        assert np.array_equal(out, want)
    # the chunk parts of a momentum pass and gravity added by the scatter: add_chunk_parts, += g, scatter
    from sph.equations import add_chunk_parts, add_to_rows
    from sph.state import scatter_rates_parts
    abuf, dbuf, g = rng.normal(size=(3, n, dim)), rng.normal(size=(3, n)), np.array([0.3, -1.1])
    a1, d1, out1 = acc.copy(), de.copy(), np.full_like(y, np.nan)
    add_chunk_parts(abuf, a1, dbuf, d1)
    add_to_rows(a1, g)
    scatter_rates(y, perm, a1, d1, out1)
    for nchunks in (1, 2, 3):
        a2, d2, out2 = acc.copy(), de.copy(), np.full_like(y, np.nan)
        scatter_rates_parts(y, perm, a2, d2, abuf, dbuf, g, out2, nchunks)
        assert out2.tobytes() == out1.tobytes() and a2.tobytes() == a1.tobytes() and d2.tobytes() == d1.tobytes()


def test_threaded_rk4_stages_are_the_numpy_expressions(monkeypatch):
    """The compiled RK4 stage updates (large flat states) give the numpy expressions' numbers bit for bit."""
    import numba
    from hybrid.core import rk4
    rng = np.random.default_rng(5)
    y0 = rng.normal(size=3001)
    a = rng.normal(size=3001)

    def f(t, y):
        return np.sin(y) * a + t

    monkeypatch.setattr(rk4, "MIN_PER_THREAD", 1000)
    ref = None
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        numba.set_num_threads(threads)
        try:
            got = rk4.rk4_step(f, 0.3, y0, 0.01)
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        k1 = f(0.3, y0)
        k2 = f(0.305, y0 + 0.005 * k1)
        k3 = f(0.305, y0 + 0.005 * k2)
        k4 = f(0.31, y0 + 0.01 * k3)
        ref = y0 + (0.01 / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        assert np.array_equal(got, ref)
    nc = rk4._threads(y0)
    out = np.empty_like(y0)
    rk4._axpy(y0, 0.5, a, out, 3)
    assert np.array_equal(out, y0 + 0.5 * a) and nc >= 1
