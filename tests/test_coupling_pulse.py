"""The pulse-reflection estimator (coupling.pulse): projection on a synthetic wave with a known
reflection, its noise against the least-squares variance, the 5% decision, and in a small coupled
channel the two things the paired runs rest on: a copied channel repeats its twin's trajectory
exactly, and the launched hump is the simple wave of the module doc."""

import copy

import numpy as np
import pytest

from coupling.pulse import antithetic_pair, decide, launch, reflection_estimates, riemann_rows


def hump(s, front, lam, amp):
    u = np.clip((s - front) / lam, 0.0, 1.0)
    return amp * np.sin(np.pi * u) ** 2


def synthetic(r, c=5.0, lam=5.0, gap=6.0, dr=2.5, rows=44, noise=0.0, rng=None):
    """Rows of a down-running hump at launch and at t1, and its reflection r at t_m off s = 0."""
    s = np.arange(rows) + 0.5
    t1, tm = (gap - dr) / c, (gap + lam + 2 * dr) / c
    D0 = hump(s, gap, lam, 0.1)
    D1 = hump(s, gap - c * t1, lam, 0.1)
    Um = r * hump(c * tm - s, gap, lam, 0.1)  # U(s, t) = r D0(c t - s)
    if noise:
        Um = Um + noise * rng.standard_normal(rows)
    return s, D0, D1, Um, t1, tm, dr, lam, gap, c


@pytest.mark.parametrize("r", [0.3, -0.1, 0.0])
def test_projection_recovers_a_known_reflection(r):
    """No noise: the amplitude on the template is r (to 1%, the cubic interpolation of a hump 5 rows
    long moved by 12.5 rows), the wave speed c, the window energy r^2."""
    s, D0, D1, Um, t1, tm, dr, lam, gap, c = synthetic(r)
    est = reflection_estimates(s, D0, s, D1, s, Um, t1, tm, dr, lam, gap, c)
    assert est["c_eff"] == pytest.approx(5.0, rel=1e-9)
    assert est["r"] == pytest.approx(r, rel=0.01, abs=1e-12)
    assert est["W"] == pytest.approx(r * r, rel=1e-6, abs=1e-12)


def test_open_fluid_template_gives_the_attenuation():
    """mirror=False: a hump that runs on down and keeps a fraction a of its shape gives r = a."""
    s = np.arange(60) + 0.5
    c, lam, dr, front = 5.0, 10.0, 2.5, 30.0
    t1, tm = (front - 20.0) / c, (front - 5.0) / c
    D0, D1 = hump(s, front, lam, 0.1), hump(s, front - c * t1, lam, 0.1)
    Dm = 0.6 * hump(s, front - c * tm, lam, 0.1)
    est = reflection_estimates(s, D0, s, D1, s, Dm, t1, tm, dr, lam, front, c, mirror=False)
    assert est["c_eff"] == pytest.approx(c, rel=1e-9)
    assert est["r"] == pytest.approx(0.6, rel=1e-9)  # an integer shift of 15 rows: no interpolation


def test_projection_is_unbiased_with_the_least_squares_variance():
    """White noise sigma on every row: the mean of r over 400 realisations is r within 4 SE, and its
    spread is the least-squares sigma / |T| (to 10%), far below the noise energy's effect on W."""
    rng = np.random.default_rng(7)
    sigma, r = 0.02, 0.2
    vals, ws = [], []
    for _ in range(400):
        s, D0, D1, Um, t1, tm, dr, lam, gap, c = synthetic(r, noise=sigma, rng=rng)
        est = reflection_estimates(s, D0, s, D1, s, Um, t1, tm, dr, lam, gap, c)
        vals.append(est["r"])
        ws.append(est["W"])
    vals = np.array(vals)
    T = hump(tm * 5.0 - s, 6.0, 5.0, 0.1)[s >= dr]
    sd = sigma / np.sqrt(np.sum(T ** 2))
    se = vals.std(ddof=1) / np.sqrt(vals.size)
    assert abs(vals.mean() - r) < 4 * se
    assert vals.std(ddof=1) == pytest.approx(sd, rel=0.1)
    assert np.mean(ws) > r * r + 0.5 * sigma ** 2 * 10 / np.sum(D1 ** 2)  # W is biased up by the noise


@pytest.mark.parametrize("r, se, want", [(0.10, 0.05, "yes"), (-0.10, 0.05, "yes"), (0.15, 0.05, "undecided"),
                                         (0.35, 0.05, "no"), (-0.35, 0.05, "no"), (0.0, 0.12, "undecided")])
def test_decision_at_two_standard_errors(r, se, want):
    """R = r^2 < 5% means |r| < 0.2236: decided when |r| +- 2 SE lies on one side."""
    assert decide(r, se) == want


@pytest.fixture(scope="module")
def small():
    from coupling.channel import CoupledChannel
    from coupling.pulse import pulse_channel
    from coupling.walls import fit_boundary_force

    p = pulse_channel(md_height=12.0, sph_rows=20)
    # a quickly fitted edge (one refinement, as tests/test_coupling.py's): the launched hump runs in
    # the SPH, and the twin's copy repeats whatever MD noise the edge leaves
    edge = fit_boundary_force(1.0, 1.0, iterations=1, n_atoms=200, steps=4000, equil=1000, slab_steps=20_000)
    ch = CoupledChannel(p, edge, thermalize=200)
    ch.run(25)
    e0 = float(ch.sph.energy(1.0, 1.0))
    return ch, 1.0, float(p.eos.sound_speed(1.0, e0)), float(p.eos.pressure(1.0, e0))


def test_copied_channel_repeats_its_twin(small):
    """The paired runs' premise: a copy runs the same MD noise and SPH, bit for bit."""
    ch, rho0, c0, P0 = small
    a, b = copy.deepcopy(ch), copy.deepcopy(ch)
    a.run(20)
    b.run(20)
    assert np.array_equal(a.md.x, b.md.x) and np.array_equal(a.md.v, b.md.v)
    for u, v in zip(riemann_rows(a, rho0, c0, P0), riemann_rows(b, rho0, c0, P0)):
        assert np.array_equal(u, v)
    assert not np.array_equal(a.md.x, ch.md.x)  # and it did run


def test_launched_hump_is_a_down_running_simple_wave(small):
    """Paired difference at launch, over the hump's rows: sum_s D ds is the hump's c A lam / 2
    (linear order, so to a few times A), and the up-running part is below 5% of it.  The twin's
    own rows carry the noise that the pairing cancels."""
    ch, rho0, c0, P0 = small
    lam, amp = 5.0, 0.02
    pc = copy.deepcopy(ch)
    launch(pc, lam, amp, ch.params.y_interface + 6.0, c0)
    s, Dp, Up = riemann_rows(pc, rho0, c0, P0)
    _, Dn, Un = riemann_rows(ch, rho0, c0, P0)
    hump_rows = (s >= 6.0 - ch.params.dr) & (s <= 6.0 + lam + ch.params.dr)  # not the top wall's dip
    expect = c0 * amp * lam / 2
    assert np.sum((Dp - Dn)[hump_rows]) * ch.params.spacing == pytest.approx(expect, rel=3 * amp)
    assert abs(np.sum((Up - Un)[hump_rows])) < 0.05 * expect
    assert np.max(np.abs(Dn)) > 0.02 * np.max(Dp - Dn)  # the twin's rows do carry noise


def test_antithetic_pair_is_the_wave_to_second_order(small):
    """The odd part of the +-A pair at launch, at A = 0.1: sum_s D ds is the hump's c A lam / 2 to
    3 A^2 (the pulse-minus-twin difference holds it only to 3 A, its even orders uncancelled), the
    up-running part is below 5% of it, and the pair's mean row heights are the unperturbed rows'
    (the displacements are odd in A) to round-off."""
    ch, rho0, c0, P0 = small
    lam, amp, gap = 5.0, 0.1, 6.0
    s0, _, _ = riemann_rows(ch, rho0, c0, P0)
    s, D, U, _, _ = antithetic_pair(ch, lam, amp, ch.params.y_interface + gap, c0, (rho0, c0, P0), (0,))[0]
    hump_rows = (s >= gap - ch.params.dr) & (s <= gap + lam + ch.params.dr)
    expect = c0 * amp * lam / 2
    assert np.sum(D[hump_rows]) * ch.params.spacing == pytest.approx(expect, rel=3 * amp ** 2)
    assert abs(np.sum(U[hump_rows])) < 0.05 * expect
    np.testing.assert_allclose(s, s0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("kw, name", [(dict(runs=1), "runs"), (dict(runs=2.5), "runs"), (dict(amplitude=0.0), "amplitude"),
                                      (dict(amplitude=float("nan")), "amplitude"), (dict(lambdas=[40.0]), "lambdas"),
                                      (dict(lambdas=[0.5]), "lambdas"), (dict(gap=1.0), "gap"),
                                      (dict(equilibrate=-1.0), "equilibrate"),
                                      (dict(attenuation_runs=1), "attenuation_runs"),
                                      (dict(launches=0), "launches"), (dict(spacing=-1.0), "spacing")])
def test_bad_input_names_the_parameter(kw, name):
    """Refused before any run, with the parameter's name and its allowed range."""
    from coupling.pulse import pulse_reflection

    args = dict(lambdas=[5.0], runs=2)
    args.update(kw)
    with pytest.raises(ValueError, match=f"^{name}: must be"):
        pulse_reflection(**args)
