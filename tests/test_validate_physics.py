"""``hybrid validate physics``: the README's claims in quick mode, and the tolerance rules."""

import json
import math
import os
import subprocess
import sys

import pytest

from hybrid.validation import Agree, Claim, Flag, Value, Within, check, select


def test_quick_mode_passes_and_lists_every_claim():
    """The CI run of the claims: exit 0, every registered claim has a row, none failed."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (os.getcwd(), os.environ.get("PYTHONPATH")) if p))
    r = subprocess.run([sys.executable, "-m", "hybrid.cli", "validate", "physics", "--quick", "--json"],
                       capture_output=True, text=True, env=env)
    out = json.loads(r.stdout)
    rows = {row["name"]: row for row in out["rows"]}
    assert set(rows) == {c.name for c in select(None)}
    bad = {n: (row["measured"], row["tolerance"]) for n, row in rows.items() if row["status"] == "FAIL"}
    assert r.returncode == 0 and not bad, (bad, r.stderr[-2000:])
    assert all(row["status"] in ("PASS", "tested", "full mode only") for row in rows.values())
    ran = [row for row in rows.values() if row["status"] == "PASS"]
    assert all(math.isfinite(row["value"]) for row in ran)


def test_rules():
    """|d| <= 3 combined SE + precision; a larger measured error widens the band; bounds; flags."""
    rule = Agree(1.0, 0.1, 0.05)
    assert rule.passes(Value(1.0 + 3 * 0.1 + 0.049)) and not rule.passes(Value(1.0 + 3 * 0.1 + 0.051))
    assert rule.passes(Value(1.45, 0.1)) and not rule.passes(Value(1.45))  # 3 hypot(0.1, 0.1) + 0.05 = 0.474
    shifted = Agree(1.0, precision=0.01, shift=0.2)
    assert shifted.passes(Value(1.2)) and not shifted.passes(Value(1.0))
    assert Within(13, 15).passes(Value(13)) and not Within(13, 15).passes(Value(12))
    assert Flag(True).passes(Value(1.0)) and not Flag(False).passes(Value(1.0))


def test_failed_and_broken_measurements_fail_the_claim():
    wrong = Claim("x", "1.0", lambda mode: Value(2.0), Agree(1.0), Agree(1.0))
    assert check(wrong, "quick").status == "FAIL"

    def broken(mode):
        raise RuntimeError("diverged")

    row = check(Claim("y", "1.0", broken, Agree(1.0), Agree(1.0)), "full")
    assert row.status == "FAIL" and "diverged" in row.measured
    assert check(Claim("z", "1.0", broken, Agree(1.0)), "quick").status == "full mode only"


def test_unknown_claim_is_one_line_exit_2():
    r = subprocess.run([sys.executable, "-m", "hybrid.cli", "validate", "physics", "--only", "no_such"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.strip().startswith("hybrid: error: only:"), r.stderr


@pytest.mark.parametrize("pattern, names", [("eos_point_*", {"eos_point_PV_N", "eos_point_E_N"})])
def test_only_selects_by_pattern(pattern, names):
    assert {c.name for c in select([pattern])} == names


def test_every_tested_reference_names_an_existing_test():
    """A claim that points to a test must point to a file (and function) that exists."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    for c in select(None):
        for ref in filter(None, (s.strip() for s in c.tested.split(","))):
            path, _, func = ref.partition("::")
            f = root / path
            assert f.is_file(), (c.name, ref)
            if func:
                names = {n.name for n in ast.walk(ast.parse(f.read_text())) if isinstance(n, ast.FunctionDef)}
                assert func in names, (c.name, ref)
