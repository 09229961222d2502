"""Threads: the MD step on 1 and 2 threads against independent references and each other.

References: a direct O(N^2) minimum-image force sum (forces), the brute-force pair set
(neighbour list).  Between thread counts, round-off differs (partial sums are added in
another grouping), so short runs agree to 1e-12 and long, chaotic runs in their
statistics; a given thread count reproduces bit for bit (fixed-order reductions).
"""

import os

import numba
import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.neighbours import build_half_list
from md import GaussianIsokinetic, MDState, Posch, Simulation, VelocityVerlet, lattice_state
from md import maxwell_velocities

pytestmark = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                                reason="needs NUMBA_NUM_THREADS >= 2")


def state(dim, seed=0):
    if dim == 2:
        return lattice_state(400, 1.0, 1.0, seed=seed, jitter=0.2)
    rng = np.random.default_rng(seed)
    g = np.arange(7) + 0.5
    x = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    box = Box([7.0] * 3)
    x = box.wrap(x + 0.15 * rng.uniform(-1, 1, x.shape))
    m = np.ones(len(x))
    return MDState(x, maxwell_velocities(m, 3, 1.0, rng), m, box)


def direct_forces(st):
    """O(N^2) minimum-image Posch forces, phi = 100 (1 - r^2)^4 for r < 1."""
    d = st.x[:, None, :] - st.x[None, :, :]
    d -= st.box.lengths * np.round(d / st.box.lengths)
    r2 = (d ** 2).sum(-1)
    inside = (r2 < 1.0) & ~np.eye(st.n, dtype=bool)
    fr = np.where(inside, 800.0 * (1.0 - r2) ** 3, 0.0)  # -dphi/dr / r
    return (fr[:, :, None] * d).sum(axis=1)


@pytest.mark.parametrize("dim", [2, 3])
def test_forces_one_and_two_threads_match_direct_sum(dim):
    st = state(dim)
    ref = direct_forces(st)
    scale = np.abs(ref).max()
    for threads in (1, 2):
        _, f, _ = Simulation(st.copy(), Posch(), VelocityVerlet(0.002), threads=threads).compute()
        np.testing.assert_allclose(f, ref, rtol=0, atol=1e-12 * scale)


def test_threaded_list_is_the_pair_set_also_when_the_buffers_overflow():
    """Clustered atoms (all in a corner of a large box) overflow the density-based buffer
    estimate: the build must redo itself, and list exactly the pairs within range."""
    rng = np.random.default_rng(3)
    x = rng.uniform(0.0, 3.0, (300, 2))
    lengths, periodic = np.array([30.0, 30.0]), np.array([True, True])
    d = x[:, None, :] - x[None, :, :]
    d -= lengths * np.round(d / lengths)
    i, j = np.nonzero(np.triu((d ** 2).sum(-1) < 1.3 ** 2, 1))
    want = set(zip(i.tolist(), j.tolist()))
    lists = []
    for nchunks in (1, 2, 3):
        start, jl, _, _ = build_half_list(x.copy(), lengths, periodic, 1.3, nchunks)
        got = {tuple(sorted((a, int(b)))) for a in range(300) for b in jl[start[a]:start[a + 1]]}
        assert got == want and start[-1] == len(want)
        lists.append((start, jl))
    for start, jl in lists[1:]:
        assert np.array_equal(start, lists[0][0]) and np.array_equal(jl, lists[0][1])


def run(st, integrator, threads, steps, sample_every=10):
    sim = Simulation(st.copy(), Posch(), integrator, threads=threads)
    tr = sim.run(steps, sample_every=sample_every)
    return sim, tr


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("integrator", [VelocityVerlet(0.002), GaussianIsokinetic(0.002)],
                         ids=["nve", "isokinetic"])
def test_hundred_steps_agree_between_one_and_two_threads(dim, integrator):
    st = state(dim, seed=1)
    s1, t1 = run(st, integrator, 1, 100)
    s2, t2 = run(st, integrator, 2, 100)
    assert s1.rebuilds > 0  # the list was rebuilt on the way (threaded build exercised)
    np.testing.assert_allclose(s2.state.x, s1.state.x, rtol=1e-12, atol=0)
    vmax = np.abs(s1.state.v).max()
    np.testing.assert_allclose(s2.state.v, s1.state.v, rtol=0, atol=1e-12 * vmax)
    np.testing.assert_allclose(t2.U, t1.U, rtol=1e-12)
    np.testing.assert_allclose(t2.W, t1.W, rtol=1e-12, atol=1e-12 * np.abs(t1.W).max())


@pytest.mark.parametrize("integrator", [VelocityVerlet(0.002), GaussianIsokinetic(0.002)],
                         ids=["nve", "isokinetic"])
def test_two_threads_reproduce_bit_for_bit(integrator):
    st = state(2, seed=2)
    s_a, t_a = run(st, integrator, 2, 300)
    s_b, t_b = run(st, integrator, 2, 300)
    assert s_a.rebuilds > 0
    assert np.array_equal(s_a.state.x, s_b.state.x) and np.array_equal(s_a.state.v, s_b.state.v)
    assert np.array_equal(t_a.U, t_b.U) and np.array_equal(t_a.W, t_b.W)


def test_long_runs_agree_in_statistics():
    """Mean PE/N over 4000 isokinetic steps: 1 and 2 threads within 3 combined standard errors
    (the trajectories themselves part after a few hundred steps: chaos amplifies round-off)."""
    st = state(2, seed=5)
    means = []
    for threads in (1, 2):
        _, tr = run(st, GaussianIsokinetic(0.002), threads, 4000, sample_every=10)
        means.append(tr.averages()["PE"])
    (m1, e1), (m2, e2) = [(a.mean, a.err) for a in means]
    assert m1 != m2  # different round-off did change the trajectory ...
    assert abs(m1 - m2) < 3.0 * np.hypot(e1, e2)  # ... but not its statistics


@pytest.mark.parametrize("transport, viscosity", [((0.0, 0.0, 0.0), "stress"), ((0.1, 0.1, 0.1), "stress"),
                                                  ((0.1, 0.1, 0.1), "pair")], ids=["ideal", "nsf", "nsf-pair"])
def test_sph_rates_agree_between_one_and_two_threads(transport, viscosity):
    """SPH right-hand side (density, velocity gradient, momentum, energy, conduction and pair
    viscosity passes) and the temperature gradient of the fields on 1 and 2 threads; total
    momentum and energy rates zero (pairwise antisymmetry) on both."""
    from hybrid.core.kernels import WeightFunction
    from sph import IdealGas2D, SPHParams, SPHState, SPHSystem, Transport, lattice_mass
    from sph import square_lattice

    rng = np.random.default_rng(4)
    n = 40 * 40  # > 2 MIN_PARTICLES_PER_THREAD: both threads work
    x = square_lattice(40, 40, 1.0) + rng.normal(0.0, 0.05, (n, 2))
    v = rng.normal(0.0, 0.1, x.shape)
    e = 1.0 + 0.1 * rng.uniform(size=n)
    W = WeightFunction("lucy", 2.585, 2)
    rates, grads = [], []
    for threads in (1, 2, 2):
        numba.set_num_threads(threads)
        try:
            st = SPHState(x, v, e, lattice_mass(W, 1.0, 1.0), Box([40.0, 40.0]))
            system = SPHSystem(st, SPHParams(W, IdealGas2D(), Transport(*transport), skin=0.6,
                                             viscosity=viscosity))
            assert system.threads == threads
            rates.append(system.rhs(0.0, st.pack()))
            grads.append(system.fields(st.pack()).grad_kT)
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    r1, r2, r2b = rates
    assert np.array_equal(r2, r2b) and np.array_equal(grads[1], grads[2])  # bit for bit
    np.testing.assert_allclose(r2, r1, rtol=1e-12, atol=1e-12 * np.abs(r1).max())
    np.testing.assert_allclose(grads[1], grads[0], rtol=1e-12, atol=1e-12 * np.abs(grads[0]).max())
    m = lattice_mass(W, 1.0, 1.0)
    for r in (r1, r2):
        acc, de = r[2 * n:4 * n].reshape(n, 2), r[4 * n:5 * n]
        assert np.abs(acc.sum(axis=0)).max() < 1e-12 * np.abs(acc).max() * n
        power = m * ((v * acc).sum(axis=1) + de)  # d/dt sum m (v^2/2 + e)
        assert abs(power.sum()) < 1e-12 * np.abs(power).sum()


def test_cli_threads_option(capsys, monkeypatch):
    """``hybrid --threads T``: sets numba's count for the command; outside 1..NUMBA_NUM_THREADS
    one line and exit 2."""
    import hybrid.commands.eos_table
    from hybrid.cli import main

    top = numba.config.NUMBA_NUM_THREADS
    for bad in (0, top + 1):
        with pytest.raises(SystemExit) as exc:
            main(["--threads", str(bad), "eos", "show", "missing.h5"])
        assert exc.value.code == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [f"hybrid: error: threads: must be in 1..{top} (NUMBA_NUM_THREADS), "
                       f"got {bad} (see hybrid --help)"]
    seen = []
    monkeypatch.setattr(hybrid.commands.eos_table, "show_command", lambda args: seen.append(numba.get_num_threads()))
    assert main(["--threads", "1", "eos", "show", "missing.h5"]) == 0
    assert seen == [1]


@pytest.mark.parametrize("handler", ["returns", "raises"])
def test_cli_threads_in_process_leave_the_caller_as_it_was(handler, capsys, monkeypatch):
    """``main([..., '--threads', '1', ...])`` in process: afterwards os.environ and numba's count are
    those from before (the command once set NUMBA_NUM_THREADS for every later test), also after an error."""
    from hybrid.cli import main

    environ = dict(os.environ)
    before = numba.get_num_threads()
    assert before >= 2  # so that a count left at 1 shows
    argv = ["--threads", "1", "eos", "show", "missing.h5"]
    if handler == "returns":
        import hybrid.commands.eos_table

        monkeypatch.setattr(hybrid.commands.eos_table, "show_command", lambda args: 0)
    assert main(argv) == (0 if handler == "returns" else 2)  # 2: the missing file
    capsys.readouterr()
    assert numba.get_num_threads() == before
    assert dict(os.environ) == environ


def test_sph_kept_buffers_follow_list_builds_and_thread_counts():
    """One SPH system evaluated on 2, 1 and 2 threads, then after a list rebuild: each rate bit for bit
    that of a fresh system on the same thread count (its per-thread buffers, kept between calls, are
    made again when the count changes or the list is rebuilt), the 1T and 2T rates to round-off."""
    from hybrid.core.kernels import WeightFunction
    from sph import IdealGas2D, SPHParams, SPHState, SPHSystem, Transport, lattice_mass, square_lattice

    rng = np.random.default_rng(8)
    n = 40 * 40
    x = square_lattice(40, 40, 1.0) + rng.normal(0.0, 0.05, (n, 2))
    v = rng.normal(0.0, 0.1, x.shape)
    W = WeightFunction("lucy", 2.585, 2)
    st = SPHState(x, v, 1.0, lattice_mass(W, 1.0, 1.0), Box([40.0, 40.0]))
    params = SPHParams(W, IdealGas2D(), Transport(0.1, 0.1, 0.1), skin=0.6)
    y0 = st.pack()
    y1 = y0.copy()
    y1[:2 * n] += rng.uniform(-0.4, 0.4, 2 * n)  # beyond skin/2: a rebuild

    def fresh(threads, y):
        numba.set_num_threads(threads)
        s = SPHSystem(st, params)
        return s.rhs(0.0, y)

    kept = SPHSystem(st, params)
    try:
        for threads, y in ((2, y0), (1, y0), (2, y0), (2, y1)):
            numba.set_num_threads(threads)
            assert kept.threads == threads
            got = kept.rhs(0.0, y)
            assert np.array_equal(got, fresh(threads, y)), (threads, kept.rebuilds)
        assert kept.rebuilds == 2
        one = fresh(1, y1)
        np.testing.assert_allclose(got, one, rtol=1e-12, atol=1e-12 * np.abs(one).max())
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def test_sph_split_list_is_compacted_for_other_readers():
    """On 2 threads the ideal gas's density pass leaves its second chunk's pairs in the thread's scratch
    (only the momentum pass reads them); ``SPHSystem._pairs`` and the pair rates after the step are
    the compact list of one thread, bit for bit, and its rates to round-off."""
    from hybrid.core.kernels import WeightFunction
    from sph import IdealGas2D, SPHParams, SPHState, SPHSystem, Transport, lattice_mass, square_lattice

    rng = np.random.default_rng(9)
    n = 40 * 40
    x = square_lattice(40, 40, 1.0) + rng.normal(0.0, 0.05, (n, 2))
    W = WeightFunction("lucy", 2.585, 2)
    st = SPHState(x, rng.normal(0.0, 0.1, x.shape), 1.0, lattice_mass(W, 1.0, 1.0), Box([40.0, 40.0]))
    label = (x[:, 0] > 20.0).astype(np.int64)
    got = []
    try:
        for threads in (1, 2):
            numba.set_num_threads(threads)
            s = SPHSystem(st, SPHParams(W, IdealGas2D(), Transport(), skin=0.6))
            s.rhs(0.0, st.pack())
            assert s._split == (threads == 2)
            cp = [a.copy() for a in s._pairs]
            assert not s._split
            got.append((cp, s.pair_rates(label, 0, 1)))
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    (cp1, r1), (cp2, r2) = got
    k = cp1[0][-1]
    assert cp2[0][-1] == k and np.array_equal(cp1[0], cp2[0])
    for a, b in zip(cp1[1:], cp2[1:]):
        assert np.array_equal(a[:k], b[:k])
    for a, b in zip(r1, r2):
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12 * np.abs(a).max())


@pytest.mark.parametrize("transport", [(0.0, 0.0, 0.0), (0.1, 0.1, 0.1), "solid"], ids=["ideal", "nsf", "solid"])
def test_sph_rk4_steps_agree_between_one_and_two_threads(transport):
    """Three RK4 steps of the ideal gas, Navier-Stokes-Fourier and an elastic solid with Monaghan's
    artificial stress (its own pair pass, the compacting density pass) on 1 and 2 threads: 2 threads
    repeat bit for bit and agree with 1 to 1e-12 of the largest state value."""
    from hybrid.core.kernels import WeightFunction
    from hybrid.core.rk4 import rk4_step
    from sph import IdealGas2D, LinearEOS, SPHParams, SPHState, SPHSystem, Transport, elastic, lattice_mass
    from sph import square_lattice

    rng = np.random.default_rng(11)
    n = 40 * 40
    x = square_lattice(40, 40, 1.0) + rng.normal(0.0, 0.05, (n, 2))
    v = rng.normal(0.0, 0.1, x.shape)
    box = Box([40.0, 40.0])
    runs = []
    try:
        for threads in (1, 2, 2):
            numba.set_num_threads(threads)
            if transport == "solid":
                W = WeightFunction("monaghan", 2.5, 2)
                law = elastic(10.0, artificial_stress=0.3, spacing=1.0)
                st = SPHState(x, 0.3 * v, 0.0, lattice_mass(W, 1.0, 1.0), box, h=law.initial_history(n, 2, 1.0))
                s, dt = SPHSystem(st, SPHParams(W, LinearEOS(30.0, 1.0), law=law, skin=0.6)), 0.02
            else:
                W = WeightFunction("lucy", 2.585, 2)
                st = SPHState(x, v, 1.0, lattice_mass(W, 1.0, 1.0), box)
                s, dt = SPHSystem(st, SPHParams(W, IdealGas2D(), Transport(*transport), skin=0.6)), 0.02
            assert s.threads == threads
            y = st.pack()
            for _ in range(3):
                y = rk4_step(s.rhs, 0.0, y, dt)
                s.wrap(y)
            runs.append(y)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert runs[1].tobytes() == runs[2].tobytes()
    np.testing.assert_allclose(runs[1], runs[0], rtol=0, atol=1e-12 * np.abs(runs[0]).max())
