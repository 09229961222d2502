"""Averages with standard errors from correlated time series.

Uses the blocking transformation of Flyvbjerg & Petersen [1]: the series is
repeatedly halved by averaging neighbours, and the naive standard error of the
block means rises with block length until blocks are longer than the
correlation time, then stays on a plateau.  We report the largest estimate among
the levels that still have at least ``min_blocks`` blocks: conservative when the
plateau is reached, and visibly too small otherwise (``converged`` is False when
the last two levels still rise by more than their own uncertainty).  A series that one
underdamped oscillation dominates has no such plateau (a hump at blocks of half its period):
:func:`period_average` blocks it in whole periods.

References
----------
1. H. Flyvbjerg and H. G. Petersen, J. Chem. Phys. 91, 461 (1989),
   doi:10.1063/1.457480
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Estimate:
    """Mean of a time series with its standard error."""

    mean: float
    err: float
    n_samples: int
    converged: bool

    def todict(self) -> dict:
        return {"mean": self.mean, "err": self.err, "n_samples": self.n_samples,
                "converged": self.converged}

    def __format__(self, spec: str) -> str:
        spec = spec or ".5f"
        return f"{self.mean:{spec}} +/- {self.err:{spec}}"


def blocking_levels(series: np.ndarray, min_blocks: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Standard error of the mean and its uncertainty at each blocking level."""
    y = np.asarray(series, dtype=np.float64).ravel()
    se, dse = [], []
    while y.size >= min_blocks:
        n = y.size
        var = y.var(ddof=1) if n > 1 else 0.0
        s = np.sqrt(var / n)
        se.append(s)
        dse.append(s / np.sqrt(2.0 * (n - 1)))
        m = n // 2
        y = 0.5 * (y[: 2 * m : 2] + y[1 : 2 * m : 2])
    return np.array(se), np.array(dse)


def block_average(series: np.ndarray, min_blocks: int = 16) -> Estimate:
    """Mean and standard error of a correlated series (see module docstring)."""
    y = np.asarray(series, dtype=np.float64).ravel()
    if y.size < min_blocks:
        raise ValueError(f"series: need at least {min_blocks} samples for an error bar, got {y.size}")
    se, dse = blocking_levels(y, min_blocks)
    k = int(np.argmax(se))
    converged = bool(se.size < 2 or se[-1] - se[-2] <= np.hypot(dse[-1], dse[-2]))
    return Estimate(float(y.mean()), float(se[k]), int(y.size), converged)


def dominant_period(series: np.ndarray) -> float:
    """Period, in samples, of the largest peak of the series' power spectrum (zero frequency left out)."""
    y = np.asarray(series, dtype=np.float64).ravel()
    power = np.abs(np.fft.rfft(y - y.mean())) ** 2
    if power.size < 3:
        raise ValueError(f"series: need at least 4 samples for a spectrum, got {y.size}")
    return y.size / (1 + int(np.argmax(power[1:])))


def period_average(series: np.ndarray, period: float | None = None, min_blocks: int = 8) -> Estimate:
    """Mean and standard error of a series that one underdamped oscillation dominates: block means over
    blocks of 1, 2, 4, ... whole periods (``period`` in samples, default :func:`dominant_period`), the largest
    standard error over the levels with at least ``min_blocks`` blocks.

    Why: the blocking of :func:`block_average` assumes the naive error rises to a plateau.  An oscillation of
    period P instead puts a hump at blocks of about P/2, whose block means carry half-period swings, and the
    curve falls beyond it as whole periods cancel; the largest level is then the hump, not the error of the
    mean.  Blocks of whole periods cancel the oscillation in every block, and what their means scatter by is
    the slow part, the error of the mean.  ``converged`` as in :func:`block_average`; a series of fewer than
    ``min_blocks`` whole periods gets the error NaN and ``converged`` False."""
    y = np.asarray(series, dtype=np.float64).ravel()
    P = dominant_period(y) if period is None else float(period)
    se, dse = [], []
    length = P
    while int(y.size // length) >= min_blocks:
        n = int(y.size // length)
        edges = np.round(np.arange(n + 1) * length).astype(np.int64)
        means = np.add.reduceat(y[:edges[-1]], edges[:-1]) / np.diff(edges)
        se.append(float(np.std(means, ddof=1) / math.sqrt(n)))
        dse.append(se[-1] / math.sqrt(2.0 * (n - 1)))
        length *= 2.0
    if not se:  # fewer than min_blocks whole periods: no error bar (NaN), flagged
        return Estimate(float(y.mean()), math.nan, int(y.size), False)
    converged = bool(len(se) < 2 or se[-1] - se[-2] <= math.hypot(dse[-1], dse[-2]))
    return Estimate(float(y.mean()), max(se), int(y.size), converged)
