"""Averages with standard errors from correlated time series.

Uses the blocking transformation of Flyvbjerg & Petersen [1]: the series is
repeatedly halved by averaging neighbours, and the naive standard error of the
block means rises with block length until blocks are longer than the
correlation time, then stays on a plateau.  We report the largest estimate among
the levels that still have at least ``min_blocks`` blocks: conservative when the
plateau is reached, and visibly too small otherwise (``converged`` is False when
the last two levels still rise by more than their own uncertainty).

References
----------
1. H. Flyvbjerg and H. G. Petersen, J. Chem. Phys. 91, 461 (1989),
   doi:10.1063/1.457480
"""

from __future__ import annotations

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
