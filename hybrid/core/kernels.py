r"""SPH weight functions (Monaghan, Lucy, cusp), shared by ``sph``, ``md`` and ``coupling``.

Convention (the paper's): ``dr`` is the **full support radius**, ``x = r/dr`` and
``w = 0`` for ``x >= 1``.  Each weight function is a dimensionless shape ``f(x)``
times a normalisation,

.. math::
    w(r) = \frac{C_d}{dr^d} f(r/dr),\qquad
    C_d = \Big[S_d \int_0^1 x^{d-1} f(x)\,dx\Big]^{-1},\quad S_1 = 2,\ S_2 = 2\pi,\ S_3 = 4\pi,

so that :math:`\int w\,dV = 1` in ``d`` dimensions (in 2D the paper's
:math:`\int_0^{dr} 2\pi r w\,dr = 1`).  The shapes are

=========  ===============================================  =========  ===========  ==========
name       f(x), 0 <= x < 1                                 C_1        C_2          C_3
=========  ===============================================  =========  ===========  ==========
monaghan   1 - 6x^2 + 6x^3 (x < 1/2);  2(1 - x)^3 (x >= 1/2)  4/3        40/(7 pi)    8/pi
lucy       (1 + 3x)(1 - x)^3                                5/4        5/pi         105/(16 pi)
cusp       (1 - x)^3                                        2          10/pi        15/pi
=========  ===============================================  =========  ===========  ==========

Monaghan's cubic spline is usually written with a smoothing length ``h`` and
support ``2h``: **Monaghan's own h is dr/2** (``q = r/h = 2x``); the table is his
:math:`\sigma_d(1 - \tfrac32 q^2 + \tfrac34 q^3)` rewritten in ``x``.  Lucy's
function has its inflection at ``x = 1/3``; the cusp function has a non-zero slope
:math:`-3C_d/dr^{d+1}` at the origin, which keeps particles from pairing up.

The compiled scalar functions dispatch on an integer ``code`` (MONAGHAN, LUCY,
CUSP) rather than taking a function argument, because numba cannot cache
functions that take functions.  ``norm = C_d / dr^d`` is computed once by
:class:`WeightFunction` and passed in.

References
----------
1. J. J. Monaghan, Annu. Rev. Astron. Astrophys. 30, 543 (1992),
   doi:10.1146/annurev.aa.30.090192.002551
2. L. B. Lucy, Astron. J. 82, 1013 (1977), doi:10.1086/112164
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

MONAGHAN, LUCY, CUSP = 0, 1, 2
NAMES = ("monaghan", "lucy", "cusp")

#: Exact radial moments :math:`\int_0^1 x^{d-1} f(x)\,dx`, index [code][d - 1].
_MOMENTS = ((3.0 / 8.0, 7.0 / 80.0, 1.0 / 32.0),
            (2.0 / 5.0, 1.0 / 10.0, 4.0 / 105.0),
            (1.0 / 4.0, 1.0 / 20.0, 1.0 / 60.0))
_SURFACE = (2.0, 2.0 * np.pi, 4.0 * np.pi)


@njit(cache=True, inline="always")
def shape(code, x):
    """Dimensionless shape ``f(x)`` of weight function ``code``; 0 for ``x >= 1``."""
    if x >= 1.0:
        return 0.0
    u = 1.0 - x
    if code == MONAGHAN:
        if x < 0.5:
            return 1.0 - 6.0 * x * x + 6.0 * x * x * x
        return 2.0 * u * u * u
    if code == LUCY:
        return (1.0 + 3.0 * x) * u * u * u
    return u * u * u


@njit(cache=True, inline="always")
def shape_derivative(code, x):
    """``df/dx`` of weight function ``code``; 0 for ``x >= 1``."""
    if x >= 1.0:
        return 0.0
    u = 1.0 - x
    if code == MONAGHAN:
        if x < 0.5:
            return x * (18.0 * x - 12.0)
        return -6.0 * u * u
    if code == LUCY:
        return -12.0 * x * u * u
    return -3.0 * u * u


@njit(cache=True, inline="always")
def shape_second(code, x):
    """``d^2f/dx^2`` of weight function ``code`` (exact tangent maps need it); 0 for ``x >= 1``."""
    if x >= 1.0:
        return 0.0
    if code == MONAGHAN:
        if x < 0.5:
            return 36.0 * x - 12.0
        return 12.0 * (1.0 - x)
    if code == LUCY:
        return -12.0 * (1.0 - x) * (1.0 - 3.0 * x)
    return 6.0 * (1.0 - x)


@njit(cache=True)
def weight(code, r, dr, norm):
    r""":math:`w(r) = \mathrm{norm}\, f(r/dr)` with ``norm = C_d/dr^d``."""
    return norm * shape(code, r / dr)


@njit(cache=True)
def weight_and_derivative(code, r, dr, norm):
    """``(w(r), dw/dr)`` in one call (the pair loops need both)."""
    x = r / dr
    return norm * shape(code, x), norm / dr * shape_derivative(code, x)


@njit(cache=True)
def _evaluate(code, r, dr, norm, w, dw):
    for k in range(r.shape[0]):
        w[k], dw[k] = weight_and_derivative(code, r[k], dr, norm)


def kernel_code(name: str) -> int:
    """Integer code of weight function ``name`` ('monaghan', 'lucy' or 'cusp')."""
    key = str(name).lower()
    if key not in NAMES:
        raise ValueError(f"kernel: must be one of {', '.join(NAMES)}, got {name!r}")
    return NAMES.index(key)


def normalisation(code: int, dim: int) -> float:
    r"""Dimensionless :math:`C_d = 1/(S_d \int_0^1 x^{d-1} f dx)` (exact moments)."""
    return 1.0 / (_SURFACE[dim - 1] * _MOMENTS[code][dim - 1])


@dataclass(frozen=True)
class WeightFunction:
    """A normalised weight function of full support ``dr`` in ``dim`` dimensions.

    Parameters
    ----------
    name : str
        'monaghan', 'lucy' or 'cusp'.
    dr : float
        Full support radius (the paper's range; Monaghan's ``h`` is ``dr/2``).
    dim : int
        1, 2 or 3.

    Attributes
    ----------
    code : int
        Integer code passed to the compiled functions.
    norm : float
        ``C_d / dr^d``.
    """

    name: str
    dr: float
    dim: int = 2
    code: int = field(init=False)
    norm: float = field(init=False)

    def __post_init__(self):
        code = kernel_code(self.name)
        if not (isinstance(self.dr, (int, float)) and np.isfinite(self.dr) and self.dr > 0):
            raise ValueError(f"dr: must be finite and > 0, got {self.dr}")
        if self.dim not in (1, 2, 3):
            raise ValueError(f"dim: must be 1, 2 or 3, got {self.dim}")
        object.__setattr__(self, "name", NAMES[code])
        object.__setattr__(self, "dr", float(self.dr))
        object.__setattr__(self, "dim", int(self.dim))
        object.__setattr__(self, "code", code)
        object.__setattr__(self, "norm", normalisation(code, self.dim) / self.dr ** self.dim)

    @property
    def w0(self) -> float:
        """Value at the origin, ``C_d/dr^d`` (the self term of the summation density is ``m w0``)."""
        return self.norm

    def __call__(self, r) -> np.ndarray:
        """``w(r)`` at distances ``r`` (array)."""
        return self.evaluate(r)[0]

    def derivative(self, r) -> np.ndarray:
        """``dw/dr`` at distances ``r`` (array)."""
        return self.evaluate(r)[1]

    def evaluate(self, r) -> tuple[np.ndarray, np.ndarray]:
        """``(w(r), dw/dr)`` at distances ``r >= 0``, same shape as ``r``."""
        r = np.asarray(r, dtype=np.float64)
        flat = np.ascontiguousarray(r.ravel())
        w, dw = np.empty_like(flat), np.empty_like(flat)
        _evaluate(self.code, flat, self.dr, self.norm, w, dw)
        return w.reshape(r.shape), dw.reshape(r.shape)

    def todict(self) -> dict:
        return {"name": self.name, "dr": self.dr, "dim": self.dim}
