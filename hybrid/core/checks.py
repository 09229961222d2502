"""Parameter checks: a one-line ``ValueError`` ``name: must be <allowed>, got <value>``.

Every parameter set of the project checks its fields with these (in ``__post_init__``,
before any run starts), so that bad input reads alike everywhere and names the parameter
and its allowed range (the CLI prints the line and exits 2, :mod:`hybrid.cli`).  A value
is never clamped: out of range is an error.  The predicates :func:`real` and
:func:`integer` refuse what only looks like a number: ``True``, ``"1"``, NaN and inf.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np


def real(x) -> bool:
    """A finite real number (not a bool, not a string)."""
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool) and bool(np.isfinite(x))


def integer(x) -> bool:
    """An integer (not a bool)."""
    return isinstance(x, (int, np.integer)) and not isinstance(x, bool)


def count(x) -> bool:
    """An integer >= 1 (not a bool)."""
    return integer(x) and x >= 1


def _number(v) -> str:
    return str(v) if integer(v) else f"{v:g}"


def require(name: str, ok: bool, allowed: str, value) -> None:
    """Raise ``name: must be {allowed}, got {value!r}`` unless ``ok``."""
    if not ok:
        if isinstance(value, np.generic):
            value = value.item()
        raise ValueError(f"{name}: must be {allowed}, got {value!r}")


def check_fields(obj, checks) -> None:
    """:func:`require` each ``(name, ok, allowed)`` in turn; the value is ``obj``'s attribute
    ``name`` (or its item, for a mapping such as a function's ``locals()``)."""
    for name, ok, allowed in checks:
        require(name, ok, allowed, obj[name] if isinstance(obj, Mapping) else getattr(obj, name))


def positive(name: str, value, note: str = "") -> None:
    """A finite number > 0."""
    require(name, real(value) and value > 0, "> 0" + note, value)


def at_least(name: str, value, low, note: str = "") -> None:
    """A finite number >= ``low``."""
    require(name, real(value) and value >= low, f">= {_number(low)}{note}", value)


def in_range(name: str, value, low, high, *, low_open: bool = False, note: str = "") -> None:
    """A finite number in ``[low, high]`` (``(low, high]`` with ``low_open``)."""
    ok = real(value) and (low < value if low_open else low <= value) and value <= high
    require(name, ok, f"in {'(' if low_open else '['}{_number(low)}, {_number(high)}]{note}", value)


def integer_in(name: str, value, low, high=None, note: str = "") -> None:
    """An integer >= ``low`` (and <= ``high``, if given); ``note`` follows the range (units, why)."""
    ok = integer(value) and value >= low and (high is None or value <= high)
    allowed = f"an integer >= {low}" if high is None else f"an integer in [{low}, {high}]"
    require(name, ok, allowed + note, value)


def one_of(name: str, value, choices) -> None:
    """One of ``choices``."""
    require(name, value in choices, f"one of {', '.join(choices)}", value)
