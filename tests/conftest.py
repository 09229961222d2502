"""Shared test configuration.

With ``CI=true`` a skip is reported as a failure: CI installs every dependency
(LAMMPS included), so a skip there means a missing install step.  That holds for
a test skipped while it runs (``pytest.skip``, a skipping fixture, ``skipif``) and
for a whole module skipped while it is collected (``pytest.importorskip`` at module
level), which becomes a collection error.  ``tests/test_ci_skips.py`` checks both.
"""

import os

import pytest


@pytest.fixture(scope="session")
def cache(tmp_path_factory):
    """An edge-force cache holding the quick fit the coupled demos look up (fitted once per session;
    tests/test_coupling_cli.py, tests/test_mpi.py)."""
    from hybrid.commands.demo import boundary_force

    path = tmp_path_factory.mktemp("edge-cache")
    boundary_force(1.0, 1.0, path, quick=True)
    return path


@pytest.fixture(scope="session")
def solid_kT001(tmp_path_factory):
    """A ``hybrid solid props --kT 0.01`` file of holian-lj (short runs) and its result: the crystal that
    the kT = 0.01 crack strips of the tests are laid on (tests/test_crack.py, test_resume.py, test_mpi.py;
    without one ``hybrid demo crack`` computes the defaults' at the start, minutes)."""
    from hybrid.provenance import provenance
    from hybrid.solid import SolidParams, compute_props, write

    sp = SolidParams(potential="holian-lj", kT=0.01, n=100, steps=2000, equil=500)
    res = compute_props(sp)
    path = tmp_path_factory.mktemp("solid") / "hr01.h5"
    write(path, res, sp, provenance())
    return path, res


# The files that take longest (seconds of tests in a clean clone, 22 Dec: 297, 181, 110, 70 of 960),
# collected first: with ``--dist loadfile --no-loadscope-reorder`` (pyproject.toml) xdist hands files
# out in collection order, so each worker starts on a long one and neither is left running one alone
# at the end (its default order, most tests first, started test_validate_physics.py last).
LONGEST_FIRST = ("test_coupling.py", "test_validate_physics.py", "test_mpi.py", "test_coupling_pulse.py")


def pytest_collection_modifyitems(session, config, items):
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: the rest keep their order


def _in_ci() -> bool:
    return os.environ.get("CI", "").lower() == "true"


def _reason(report) -> str:
    return report.longrepr[-1] if isinstance(report.longrepr, tuple) else str(report.longrepr)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    report = outcome.get_result()
    if _in_ci() and report.skipped:
        report.outcome = "failed"
        report.longrepr = f"skipped in CI (CI=true): {_reason(report)}"


@pytest.hookimpl(hookwrapper=True)
def pytest_make_collect_report(collector):
    outcome = yield
    report = outcome.get_result()
    if _in_ci() and report.skipped:
        report.outcome = "failed"
        report.longrepr = f"{collector.nodeid} skipped at collection in CI (CI=true): {_reason(report)}"
