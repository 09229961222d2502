"""The numba cache directory follows the source: an edit anywhere in the packages changes it."""

import os
import shutil
from pathlib import Path

import hybrid


def _tree(tmp_path: Path) -> Path:
    root = Path(hybrid.__file__).resolve().parent.parent
    for package in ("hybrid", "md", "sph", "coupling"):
        shutil.copytree(root / package, tmp_path / package, ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


def test_an_edit_of_any_module_starts_a_fresh_cache(tmp_path):
    root = _tree(tmp_path)
    before = hybrid._numba_cache_dir(root)
    assert hybrid._numba_cache_dir(root) == before  # the key is a function of the files
    f = root / "md" / "forces.py"
    f.write_text(f.read_text() + "\n# edited\n")
    assert hybrid._numba_cache_dir(root) != before


def test_a_users_cache_dir_is_kept(tmp_path):
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", "import hybrid, numba; print(numba.config.CACHE_DIR)"],
                         env=env, capture_output=True, text=True, check=True).stdout.strip()
    assert out == str(tmp_path)


def test_threads_wait_passively_unless_the_user_chose_a_policy():
    """Importing hybrid sets OMP_WAIT_POLICY=PASSIVE (libgomp's default spinning starved a descheduled
    sibling on the shared machine, README "Threads") and keeps a user's policy."""
    import subprocess
    import sys

    probe = "import os, hybrid; print(os.environ.get('OMP_WAIT_POLICY'))"
    base = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    for extra, want in (({}, "PASSIVE"), ({"OMP_WAIT_POLICY": "ACTIVE"}, "ACTIVE")):
        out = subprocess.run([sys.executable, "-c", probe], env={**base, **extra}, capture_output=True,
                             text=True, check=True).stdout.strip()
        assert out == want, (extra, out)
