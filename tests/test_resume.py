"""Exact continuation of the long runs: the state a run offers at a random boundary,
restored into fresh objects, ends bit for bit as the uninterrupted run.

The reference is the uninterrupted run; bitwise equality of every recorded number (not
closeness) is the claim, so any state the capture missed (a generator, a neighbour list's
build position or cell order, a ledger, a counter) shows as a difference.
"""

import copy

import numpy as np
import pytest


def capturing(run):
    """Run ``run(at_boundary=...)`` to the end, keeping the state offered at every boundary
    (deep-copied, as a checkpoint file would hand it back); return the result and the states.

    Resuming from a kept state in fresh objects is what a process started after a kill
    there does; the run that kept them is the uninterrupted reference (keeping a state
    must not disturb it, which the comparison checks too).
    """
    kept = []
    out = run(at_boundary=lambda capture, step: kept.append(copy.deepcopy(capture())))
    return out, kept


def pick(rng_seed: int, lo: int, hi: int) -> int:
    """A random boundary index in ``[lo, hi)`` (reproducible)."""
    return int(np.random.default_rng(rng_seed).integers(lo, hi))


def assert_same(a, b, path=""):
    """Bitwise equality of nested results (arrays, numbers, strings, dicts, lists)."""
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            assert_same(a[k], b[k], f"{path}/{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for k, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{path}[{k}]")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=path, strict=True)
    elif isinstance(a, float):
        assert (a == b) or (np.isnan(a) and np.isnan(b)), f"{path}: {a!r} != {b!r}"
    else:
        assert a == b, path


# ---------------------------------------------------------------- hybrid lyapunov md / sph

def _lorenz(t, y):
    x1, x2, x3 = y[..., 0], y[..., 1], y[..., 2]
    return np.stack([10.0 * (x2 - x1), x1 * (28.0 - x3) - x2, x1 * x2 - 8.0 / 3.0 * x3], axis=-1)


def _lorenz_jvp(t, y, v):
    return v @ np.array([[-10.0, 10.0, 0.0], [28.0 - y[2], -1.0, -y[0]], [y[1], y[0], -8.0 / 3.0]]).T


def _spectrum_numbers(s) -> dict:
    return {k: getattr(s, k) for k in ("exponents", "errors", "local", "divergence", "observations",
                                       "y_start", "y_final")}


@pytest.mark.parametrize("method", ["satellite", "tangent"])
def test_lyapunov_run_resumes_exactly(method):
    """Every record of the core loop (divergence, observations, the start of measurement
    after a transient) continues exactly, satellites and tangent vectors alike."""
    from hybrid.core.lyapunov import LyapunovParams, lyapunov_spectrum

    p = LyapunovParams(dt=0.01, steps=200, renorm_every=5, transient=50, method=method, seed=2)
    y0 = np.array([1.0, 1.0, 20.0])

    def run(**kw):
        return lyapunov_spectrum(_lorenz, y0, p, jvp=_lorenz_jvp, divergence=lambda t, y: -(11.0 + 8.0 / 3.0),
                                 observe=lambda t, y: y ** 2, **kw)

    ref, states = capturing(run)
    assert len(states) == 50
    for k in (0, 9, 10, pick(1, 11, 49)):  # in the transient, at its end, in the measurement
        assert_same(_spectrum_numbers(ref), _spectrum_numbers(run(resume=states[k])))


def test_offset_scan_resumes_exactly():
    from hybrid.core.lyapunov import LyapunovParams, offset_scan

    p = LyapunovParams(dt=0.01, steps=80, renorm_every=5, seed=3)
    y0 = np.array([1.0, 1.0, 20.0])
    offsets = np.logspace(-9, -3, 4)

    def run(**kw):
        return offset_scan(_lorenz, y0, p, offsets=offsets, **kw)

    ref, states = capturing(run)
    assert len(states) == 4 * (16 + 1)
    for k in (15, 16, pick(2, 17, len(states))):  # the first offset's end, done, in a later one
        res = run(resume=states[k])
        assert_same([ref.spectra, ref.chosen, ref.window], [res.spectra, res.chosen, res.window])


def _lyapunov_numbers(results) -> list:
    out = []
    for r in results:
        summary = {k: v for k, v in r.summary.items() if k not in ("seconds", "report")}
        out.append({"spectrum": _spectrum_numbers(r.spectrum), "summary": summary, "offset": r.case.offset,
                    "scan": None if r.scan is None else r.scan.spectra})
    return out


def test_lyapunov_md_cases_resume_exactly():
    """``hybrid lyapunov md``: two cases (the second isokinetic, so the divergence series is
    covered) with the offset scan of ``--offset auto``, split at a random boundary of the second."""
    from hybrid.commands.lyapunov import MDCase, run_cases

    kw = dict(steps=32, renorm_every=2, equil=40, scan_steps=32)
    cases = [MDCase(label="fluid", transient=4, **kw),
             MDCase(label="iso", transient=0, rho=1.4, kT=0.5, isokinetic=True, **kw)]

    def run(**kw):
        return run_cases(cases, True, False, say=lambda text: None, **kw)

    ref, states = capturing(run)
    first = 13 * 17 + 18
    assert len(states) == first + 13 * 17 + 16
    for k in (pick(14, first, first + 13 * 17), pick(14, first + 13 * 17, len(states))):  # scan, spectrum
        assert_same(_lyapunov_numbers(ref), _lyapunov_numbers(run(resume=states[k])))


def test_lyapunov_sph_case_resumes_exactly():
    """``hybrid lyapunov sph``: the case's state holds the system's neighbour list."""
    from hybrid.commands.lyapunov import SPHCase, run_cases

    cases = [SPHCase(label="e16k1", dr=2.5, steps=16, renorm_every=1, transient=2)]

    def run(**kw):
        return run_cases(cases, False, False, say=lambda text: None, **kw)

    ref, states = capturing(run)
    assert len(states) == 18
    state = states[pick(15, 0, 17)]
    assert {"x_build", "offset"} <= set(state["cases"]["0"]["system"])
    assert_same(_lyapunov_numbers(ref), _lyapunov_numbers(run(resume=state)))


def test_sph_neighbour_list_state_makes_a_fresh_system_exact():
    """The sums depend on where the list was built and in which cell order (a fresh system
    differs in the last bits); :meth:`SPHSystem.set_state` gives back the same list."""
    from sph.ode import paper_gas

    system, y = paper_gas(2.5, 1.0, 16.0, 1)
    for _ in range(40):  # small Euler steps: the list outlives several evaluations
        y = y + 0.01 * system.rhs(0.0, y)
    restored, fresh = paper_gas(2.5, 1.0, 16.0, 1)[0], paper_gas(2.5, 1.0, 16.0, 1)[0]
    restored.set_state(system.get_state())
    differs = 0
    for _ in range(100):
        f = system.rhs(0.0, y)
        np.testing.assert_array_equal(restored.rhs(0.0, y), f)
        differs += not np.array_equal(fresh.rhs(0.0, y), f)
        y = y + 0.01 * f
    assert differs > 0 and restored.rebuilds == system.rebuilds


# ---------------------------------------------------------------- transport example (native Green-Kubo)

def test_green_kubo_sampling_resumes_exactly():
    """The currents of a native NVE run (examples/transport_coefficients.py), split at a random sample."""
    from md import Posch, Simulation, VelocityVerlet, lattice_state
    from md.transport import nve_from_isokinetic, sample_currents

    st0, _ = nve_from_isokinetic(lattice_state(64, 1.0, 1.0, seed=1), Posch(), 0.002, 200)

    def run(**kw):  # a fresh simulation every time, as a new process would make
        return sample_currents(Simulation(st0.copy(), Posch(), VelocityVerlet(0.002)), 40, 5, **kw)

    ref, states = capturing(run)
    assert len(states) == 40
    res = run(resume=states[pick(16, 0, 39)])
    assert_same(*({k: getattr(c, k) for k in ("t", "pressure", "kinetic", "heat", "kT")} for c in (ref, res)))


# ---------------------------------------------------------------- hybrid demo crack (native engine)

CRACK = dict(height=20.0, length=50.0, crack_length=15.0, seeds=2, therm_time=5.5, strain_rate=0.02,
             max_strain=0.03, hold_at=0.015, hold_time=1.0, sample_time=0.5)


def test_crack_demo_resumes_exactly():
    """Two seeds with a Langevin thermalisation (two calls), the ramp, the hold (a new
    simulation with its own bath generator), the ledger and the tip history; split in the
    second seed's thermalisation and at a random sample of its loading."""
    from hybrid.crack import CrackParams, run_crack

    ref, states = capturing(lambda **kw: run_crack(CrackParams(**CRACK), **kw))
    second = [k for k, s in enumerate(states) if "1" in s["seeds"]]
    assert [states[k]["seeds"]["1"]["phase"] for k in second[:2]] == ["therm", "load"]
    assert states[second[0]]["seeds"]["0"]["phase"] == "done"
    for k in (second[0], pick(17, second[1], second[-1])):
        res = run_crack(CrackParams(**CRACK), resume=states[k])
        assert_same(ref["runs"], res["runs"])
    r = ref["runs"][1]
    assert r["heat"][-1] != 0.0 and np.isfinite(r["ledger_rel"]) and r["t"].size >= 4


def test_crack_quasistatic_resumes_exactly():
    """The kT = 0 relaxations of ``--quasistatic`` at rising strain, split after the first."""
    from hybrid.crack import CrackParams, build_strip, material, quasistatic

    p = CrackParams(**CRACK, qs_step=0.01)
    strip = build_strip(p, material(p)["a"])
    ref, states = capturing(lambda **kw: quasistatic(p, strip, 0.01, 0.03, **kw))
    assert len(states) == 3
    assert_same(ref, quasistatic(p, strip, 0.01, 0.03, resume=states[0]))
