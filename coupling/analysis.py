r"""Analysis helpers for the coupled demos: block statistics, straight-line fits, the Couette series.

Start-up plane Couette flow between a wall at rest at :math:`y = 0` (velocity :math:`U_0`)
and one at :math:`y = H` (:math:`U_1`), fluid at rest at :math:`t = 0`, kinematic
viscosity :math:`\nu`:

.. math::
    u(y, t) = U_0 + (U_1 - U_0)\frac{y}{H}
      - \sum_{n\ge 1}\frac{2}{n\pi}\,[U_0 - (-1)^n U_1]\,
        \sin\frac{n\pi y}{H}\,e^{-n^2\pi^2\nu t/H^2}.
"""

from __future__ import annotations

import numpy as np


def mean_err(a: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Mean over independent blocks and its standard error (NaN-aware)."""
    a = np.asarray(a, dtype=np.float64)
    ok = np.isfinite(a)
    n = ok.sum(axis=axis)
    z = np.where(ok, a, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        m = np.where(n > 0, z.sum(axis=axis) / np.maximum(n, 1), np.nan)
        dev = np.where(ok, a - np.expand_dims(m, axis), 0.0)
        var = (dev ** 2).sum(axis=axis) / np.maximum(n - 1, 1)
        s = np.where(n > 1, np.sqrt(var / np.maximum(n, 1)), np.nan)
    return m, s


def line_fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Least-squares slope and intercept of ``y = a x + b`` (finite points only)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 2:
        raise ValueError("fit: need at least two finite points")
    a, b = np.polyfit(x[ok], y[ok], 1)
    return float(a), float(b)


def block_fits(x: np.ndarray, blocks: np.ndarray, x0: float) -> dict:
    """Fit a line to each block's profile; slope and value at ``x0`` with block standard errors."""
    fits = np.array([line_fit(x, row) for row in blocks])
    at = fits[:, 0] * x0 + fits[:, 1]
    slope, slope_err = mean_err(fits[:, 0])
    value, value_err = mean_err(at)
    return {"slope": float(slope), "slope_err": float(slope_err), "at": float(value),
            "at_err": float(value_err), "blocks": fits}


def couette_series(y: np.ndarray, t: np.ndarray, H: float, u0: float, u1: float, nu: float,
                   terms: int = 400) -> np.ndarray:
    """Start-up Couette velocity (module docstring) on the grid ``t`` (nt,) x ``y`` (ny,)."""
    y = np.asarray(y, dtype=np.float64)[None, :, None]
    t = np.asarray(t, dtype=np.float64)[:, None, None]
    n = np.arange(1, terms + 1)[None, None, :]
    coef = 2.0 / (n * np.pi) * (u0 - (-1.0) ** n * u1)
    series = (coef * np.sin(n * np.pi * y / H) * np.exp(-(n * np.pi / H) ** 2 * nu * t)).sum(-1)
    return (u0 + (u1 - u0) * y[..., 0] / H) - series
