"""Under CI=true every skip fails the run (tests/conftest.py): at collection and while running.

Runs pytest in a subprocess on a temporary test directory that uses this project's
conftest.py, once with CI=true and once without.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

CONFTEST = Path(__file__).with_name("conftest.py")

MODULES = {
    "collection": """
        import pytest

        pytest.importorskip("no_such_module_hybrid_ci_check")


        def test_never_collected():
            pass
    """,
    "runtime": """
        import pytest


        def test_skipped_while_running():
            pytest.skip("needs something missing")
    """,
    "fixture": """
        import pytest


        @pytest.fixture
        def missing():
            pytest.skip("fixture cannot set up")


        def test_with_a_skipping_fixture(missing):
            pass
    """,
    "marker": """
        import pytest


        @pytest.mark.skipif(True, reason="condition says skip")
        def test_marked():
            pass
    """,
}


def _pytest(tmp_path, kinds, ci: bool) -> subprocess.CompletedProcess:
    shutil.copyfile(CONFTEST, tmp_path / "conftest.py")
    (tmp_path / "pytest.ini").write_text("[pytest]\n")
    (tmp_path / "test_passes.py").write_text("def test_passes():\n    assert True\n")
    for kind in kinds:
        (tmp_path / f"test_skips_{kind}.py").write_text(textwrap.dedent(MODULES[kind]))
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    if ci:
        env["CI"] = "true"
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-c",
                           str(tmp_path / "pytest.ini"), "--rootdir", str(tmp_path), str(tmp_path)],
                          capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path)


def test_a_module_skipped_at_collection_fails_under_ci(tmp_path):
    r = _pytest(tmp_path, ["collection"], ci=True)
    assert r.returncode != 0, r.stdout
    assert "test_skips_collection.py skipped at collection in CI (CI=true)" in r.stdout, r.stdout
    assert "1 error" in r.stdout, r.stdout


def test_skips_while_running_fail_under_ci(tmp_path):
    r = _pytest(tmp_path, ["runtime", "fixture", "marker"], ci=True)
    assert r.returncode == 1, r.stdout
    assert r.stdout.count("skipped in CI (CI=true)") >= 3, r.stdout
    assert "1 failed, 1 passed, 2 errors" in r.stdout, r.stdout  # setup-phase skips count as errors


def test_skips_are_skips_outside_ci(tmp_path):
    """The same files pass without CI=true (so the failures above are the hook's doing)."""
    r = _pytest(tmp_path, sorted(MODULES), ci=False)
    assert r.returncode == 0, r.stdout
    assert "1 passed, 4 skipped" in r.stdout, r.stdout


def test_a_missing_lammps_fails_the_lammps_modules_under_ci(tmp_path):
    """The case that motivated the hook: with LAMMPS hidden (a ``lammps`` package first on the
    path that raises ModuleNotFoundError, as a missing install does), the module-level
    importorskip of both LAMMPS test modules must fail CI at collection, not skip them."""
    fake = tmp_path / "lammps"
    fake.mkdir()
    (fake / "__init__.py").write_text('raise ModuleNotFoundError("LAMMPS hidden by test_ci_skips", name="lammps")\n')
    root = CONFTEST.parents[1]
    env = dict(os.environ, CI="true",
               PYTHONPATH=os.pathsep.join([str(tmp_path), str(root), os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--collect-only",
                        "tests/test_lammps.py", "tests/test_sph_lammps.py"],
                       capture_output=True, text=True, timeout=120, env=env, cwd=root)
    assert r.returncode != 0, r.stdout
    for module in ("test_lammps.py", "test_sph_lammps.py"):
        assert f"tests/{module} skipped at collection in CI (CI=true)" in r.stdout, r.stdout
    assert "LAMMPS hidden by test_ci_skips" in r.stdout, r.stdout
