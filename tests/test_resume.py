"""Exact continuation of the long runs: a run stopped at a random boundary, its state captured
and restored into fresh objects, ends bit for bit as the uninterrupted run.

The reference is the uninterrupted run itself: bitwise equality of every recorded number
(not closeness) is the claim, so any state the capture missed (a generator, a neighbour
list's build position or cell order, a ledger, a counter) shows as a difference.
"""

import copy

import numpy as np
import pytest


class Stop(Exception):
    """Raised by a boundary hook to end a run where a kill would."""


def interrupted(run, boundary: int):
    """Run ``run(at_boundary=...)`` until its ``boundary``-th boundary; return the state offered there
    (deep-copied, as a checkpoint file would hand it back) and the number of boundaries seen."""
    seen, kept = [0], {}

    def hook(capture, step):
        seen[0] += 1
        if seen[0] == boundary:
            kept["state"] = copy.deepcopy(capture())
            raise Stop

    with pytest.raises(Stop):
        run(at_boundary=hook)
    return kept["state"]


def count_boundaries(run) -> int:
    seen = [0]

    def hook(capture, step):
        seen[0] += 1

    out = run(at_boundary=hook)
    return out, seen[0]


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

    ref, total = count_boundaries(run)
    assert total == 50
    for boundary in (1, 10, 11, int(np.random.default_rng(1).integers(12, 50))):  # in and after the transient
        assert_same(_spectrum_numbers(ref), _spectrum_numbers(run(resume=interrupted(run, boundary))))


def test_offset_scan_resumes_exactly():
    from hybrid.core.lyapunov import LyapunovParams, offset_scan

    p = LyapunovParams(dt=0.01, steps=80, renorm_every=5, seed=3)
    y0 = np.array([1.0, 1.0, 20.0])
    offsets = np.logspace(-9, -3, 4)

    def run(**kw):
        return offset_scan(_lorenz, y0, p, offsets=offsets, **kw)

    ref, total = count_boundaries(run)
    assert total == 4 * (16 + 1)
    for boundary in (16, 17, int(np.random.default_rng(2).integers(18, total))):
        res = run(resume=interrupted(run, boundary))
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

    ref, total = count_boundaries(run)
    first = 13 * 17 + 18
    assert total == first + 13 * 17 + 16
    boundary = int(np.random.default_rng(14).integers(first + 1, total))
    assert_same(_lyapunov_numbers(ref), _lyapunov_numbers(run(resume=interrupted(run, boundary))))


def test_lyapunov_sph_case_resumes_exactly():
    """``hybrid lyapunov sph``: the case's state holds the system's neighbour list."""
    from hybrid.commands.lyapunov import SPHCase, run_cases

    cases = [SPHCase(label="e16k1", dr=2.5, steps=16, renorm_every=1, transient=2)]

    def run(**kw):
        return run_cases(cases, False, False, say=lambda text: None, **kw)

    ref, total = count_boundaries(run)
    assert total == 18
    boundary = int(np.random.default_rng(15).integers(1, total))
    state = interrupted(run, boundary)
    assert set(state["cases"]["0"]["system"]) == {"x_build", "offset", "perm", "rebuilds"}
    assert_same(_lyapunov_numbers(ref), _lyapunov_numbers(run(resume=state)))


def test_sph_neighbour_list_state_makes_a_fresh_system_exact():
    """The sums depend on where the list was built and in which cell order (a fresh system
    differs in the last bits); :meth:`SPHSystem.restore_list` gives back the same list."""
    from sph.ode import paper_gas

    system, y = paper_gas(2.5, 1.0, 16.0, 1)
    for _ in range(40):  # small Euler steps: the list outlives several evaluations
        y = y + 0.01 * system.rhs(0.0, y)
    restored, fresh = paper_gas(2.5, 1.0, 16.0, 1)[0], paper_gas(2.5, 1.0, 16.0, 1)[0]
    restored.restore_list(system.list_state())
    differs = 0
    for _ in range(100):
        f = system.rhs(0.0, y)
        np.testing.assert_array_equal(restored.rhs(0.0, y), f)
        differs += not np.array_equal(fresh.rhs(0.0, y), f)
        y = y + 0.01 * f
    assert differs > 0 and restored.rebuilds == system.rebuilds
