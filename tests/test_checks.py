"""hybrid.core.checks: the one-line contract ``name: must be <allowed>, got <value>`` and what
counts as a number (bools, strings, NaN and inf never do)."""

import math

import numpy as np
import pytest

from hybrid.core.checks import at_least, check_fields, in_range, integer_in, one_of, positive, require


@pytest.mark.parametrize("call, line", [
    (lambda: positive("rho", -1), "rho: must be > 0, got -1"),
    (lambda: positive("rho", math.nan), "rho: must be > 0, got nan"),
    (lambda: positive("rho", True), "rho: must be > 0, got True"),
    (lambda: positive("rho", "1"), "rho: must be > 0, got '1'"),
    (lambda: at_least("steps", 10, 160, " (16 samples)"), "steps: must be >= 160 (16 samples), got 10"),
    (lambda: at_least("equil", math.inf, 0), "equil: must be >= 0, got inf"),
    (lambda: in_range("dt", 0.0, 0, 0.01, low_open=True), "dt: must be in (0, 0.01], got 0.0"),
    (lambda: in_range("kT", 0.31, 0, 0.3, note=" (melts)"), "kT: must be in [0, 0.3] (melts), got 0.31"),
    (lambda: in_range("kT", np.float64(5.5), 0.2, 5), "kT: must be in [0.2, 5], got 5.5"),
    (lambda: integer_in("n", 100.0, 64, 100_000), "n: must be an integer in [64, 100000], got 100.0"),
    (lambda: integer_in("blocks", 3, 4), "blocks: must be an integer >= 4, got 3"),
    (lambda: integer_in("seed", False, 0), "seed: must be an integer >= 0, got False"),
    (lambda: one_of("engine", "x", ("native", "lammps")), "engine: must be one of native, lammps, got 'x'"),
    (lambda: require("nbins", False, "even and >= 12", 13), "nbins: must be even and >= 12, got 13"),
    (lambda: check_fields({"a": 1, "b": 2}, [("a", True, "x"), ("b", False, "odd")]), "b: must be odd, got 2"),
])
def test_a_bad_value_is_one_line_naming_it_and_the_range(call, line):
    with pytest.raises(ValueError) as exc:
        call()
    assert str(exc.value) == line


def test_values_on_the_edges_of_the_range_pass():
    positive("rho", 1e-300)
    at_least("equil", 0, 0)
    in_range("dt", 0.01, 0, 0.01, low_open=True)
    in_range("kT", 0, 0, 0.3)
    integer_in("n", np.int64(100_000), 64, 100_000)
    one_of("engine", "lammps", ("native", "lammps"))
