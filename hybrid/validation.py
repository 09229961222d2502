r"""Claims of the README, each with a measurement, a reference and a tolerance: ``hybrid validate physics``.

A :class:`Claim` names one quantitative statement of the README, quotes its figure as
printed, and says how to measure it and when the measurement agrees.  A measurement is a
:class:`Value`, the number and its standard error (0 for a deterministic number).  The
rules (one per mode, ``quick`` or ``full``):

* :class:`Agree` -- :math:`|m - (c + s)| \le k\sqrt{\sigma_m^2 + \sigma_c^2} + p`, with
  ``c`` the README figure, :math:`\sigma_c` its stated error, ``p`` half a unit of its
  last printed digit, ``s`` a known shift of the mode (e.g. a finite-size shift of a
  quick run; 0 unless stated) and ``k = 3``.  A quick run has a larger
  :math:`\sigma_m`, so its band is wider by exactly the noise of the shorter run.
* :class:`Within` -- a bound ``lo <= m <= hi`` (figures stated as ranges or limits).
* :class:`Flag` -- a yes/no outcome (a flow convects or decays).

A claim whose figure a test in ``tests/`` already asserts is listed with that test
(``tested``) and not rerun.  A claim without a rule for the running mode is listed as
``full mode only``.  Adding a claim is one :func:`claim` call in
:mod:`hybrid.validation_claims`::

    claim("gk_eta_bulk", "eta_bulk = 0.460 +- 0.016 (t_c = 1)", lambda mode: green_kubo(mode).eta_bulk,
          full=Agree(0.460, 0.016, 0.0005), quick=Agree(0.460, 0.016, 0.0005), group="transport")

(``green_kubo(mode)`` is a cached run that several claims read; a rule left out, e.g.
``quick=None``, makes the claim full-mode only; ``tested="tests/test_x.py::name"``
points to the test that asserts it.)

``run_claims`` measures the selected claims; a measurement that raises counts as a
failure with its message.  The command prints a table and exits 1 if any claim fails.
"""

from __future__ import annotations

import fnmatch
import math
import time
from dataclasses import dataclass
from typing import Callable

MODES = ("quick", "full")


@dataclass(frozen=True)
class Value:
    """A measured number and its standard error (0: deterministic); ``note`` is printed beside it."""

    value: float
    err: float = 0.0
    note: str = ""

    def text(self) -> str:
        """The value to two significant digits of its error (five digits when exact)."""
        if self.err > 0 and math.isfinite(self.err):
            dec = max(0, 1 - math.floor(math.log10(self.err)))
            v = f"{self.value:.{dec}f} +- {self.err:.{dec}f}"
        else:
            v = f"{self.value:.5g}"
        return v + (f" ({self.note})" if self.note else "")


@dataclass(frozen=True)
class Agree:
    """``|m - (ref + shift)| <= k sqrt(err_m^2 + ref_err^2) + precision`` (module docstring)."""

    ref: float
    ref_err: float = 0.0
    precision: float = 0.0
    k: float = 3.0
    shift: float = 0.0

    def limit(self, m: Value) -> float:
        return self.k * math.hypot(m.err, self.ref_err) + self.precision

    def passes(self, m: Value) -> bool:
        return bool(abs(m.value - self.ref - self.shift) <= self.limit(m))

    def text(self, m: Value) -> str:
        centre = f"{self.ref + self.shift:.4g} (shift {self.shift:+.3g}) " if self.shift else ""
        return f"{centre}|d| <= {self.limit(m):.3g}"


@dataclass(frozen=True)
class Within:
    """``lo <= m <= hi``."""

    lo: float = -math.inf
    hi: float = math.inf

    def passes(self, m: Value) -> bool:
        return bool(self.lo <= m.value <= self.hi)

    def text(self, m: Value) -> str:
        if math.isinf(self.lo):
            return f"<= {self.hi:.4g}"
        if math.isinf(self.hi):
            return f">= {self.lo:.4g}"
        return f"in [{self.lo:.4g}, {self.hi:.4g}]"


@dataclass(frozen=True)
class Flag:
    """A yes/no outcome: the measured value is 1 (yes) or 0 (no)."""

    expected: bool

    def passes(self, m: Value) -> bool:
        return bool(m.value) == self.expected

    def text(self, m: Value) -> str:
        return "yes" if self.expected else "no"


@dataclass(frozen=True)
class Claim:
    """One README figure: what it says (``readme``), how to measure it, and a rule per mode."""

    name: str
    readme: str
    measure: Callable[[str], Value] | None
    full: object | None = None
    quick: object | None = None
    tested: str = ""
    group: str = ""

    def rule(self, mode: str):
        return self.full if mode == "full" else self.quick


#: The registry, in the order of the README.
REGISTRY: list[Claim] = []


def claim(name: str, readme: str, measure=None, full=None, quick=None, tested: str = "",
          group: str = "") -> Claim:
    """Register a claim (module docstring); names are unique."""
    if any(c.name == name for c in REGISTRY):
        raise ValueError(f"claim: {name!r} is registered twice")
    c = Claim(name, readme, measure, full, quick, tested, group)
    REGISTRY.append(c)
    return c


@dataclass
class Row:
    """One line of the table: the claim, what was measured, the tolerance and the verdict."""

    name: str
    group: str
    readme: str
    measured: str = ""
    tolerance: str = ""
    status: str = ""          # PASS, FAIL, tested, full mode only
    value: float | None = None
    err: float | None = None
    seconds: float = 0.0

    @property
    def failed(self) -> bool:
        return self.status == "FAIL"

    def todict(self) -> dict:
        return dict(self.__dict__)


def select(names: list[str] | None) -> list[Claim]:
    """The registered claims matching any of ``names`` (exact or shell patterns such as ``coupled_*``)."""
    from hybrid import validation_claims  # noqa: F401  (fills the registry)

    if not names:
        return list(REGISTRY)
    out = [c for c in REGISTRY if any(fnmatch.fnmatchcase(c.name, n) for n in names)]
    unknown = [n for n in names if not any(fnmatch.fnmatchcase(c.name, n) for c in REGISTRY)]
    if unknown:
        raise ValueError(f"only: no claim named {', '.join(unknown)} (see hybrid validate physics --list)")
    return out


def check(c: Claim, mode: str) -> Row:
    """Measure one claim in ``mode`` and judge it."""
    row = Row(c.name, c.group, c.readme)
    if c.tested:
        row.status, row.measured = "tested", c.tested
        return row
    rule = c.rule(mode)
    if rule is None:
        row.status = "full mode only"
        return row
    t0 = time.perf_counter()
    try:
        m = c.measure(mode)
    except Exception as exc:  # a measurement that breaks is a failed claim, with its reason
        row.status, row.measured = "FAIL", f"error: {type(exc).__name__}: {exc}"
        row.seconds = time.perf_counter() - t0
        return row
    row.seconds = time.perf_counter() - t0
    row.value, row.err = float(m.value), float(m.err)
    row.measured, row.tolerance = m.text(), rule.text(m)
    row.status = "PASS" if rule.passes(m) else "FAIL"
    return row


def run_claims(mode: str, names: list[str] | None = None, on_row: Callable[[Row], None] | None = None) -> list[Row]:
    """Check the selected claims in ``mode``; ``on_row`` sees each row as it is finished."""
    if mode not in MODES:
        raise ValueError(f"mode: must be one of {', '.join(MODES)}, got {mode!r}")
    rows = []
    for c in select(names):
        row = check(c, mode)
        rows.append(row)
        if on_row is not None:
            on_row(row)
    return rows


@dataclass
class Table:
    """Fixed-width printing of rows as they come."""

    widths: tuple = (32, 46, 30, 28)

    def line(self, *cols) -> str:
        w = self.widths
        return " ".join(f"{c:<{w[i]}s}" if i < len(w) else str(c) for i, c in enumerate(cols))

    def header(self) -> str:
        return self.line("claim", "README figure", "measured", "tolerance", "pass")

    def row(self, r: Row) -> str:
        """The row; a claim that ran its experiment first also shows the seconds it took."""
        tail = f"  ({r.seconds:.0f} s)" if r.seconds >= 1 else ""
        return self.line(r.name, r.readme, r.measured, r.tolerance, r.status) + tail
