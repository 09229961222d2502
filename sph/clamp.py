r"""A clamped face of an elastic solid: boundary particles whose velocity is continued through the face.

A solid held by boundary particles at rest (a block of them behind the face, programmed
velocity :math:`\mathbf u_w`) does not put :math:`\mathbf u = \mathbf u_w` on the face: a
particle ``a`` in front of it sees the whole block at :math:`\mathbf u_w`, as if the face
sat inside the block, and the plate is effectively longer.  The clamped plate of
:func:`hybrid.flows.elastic.cantilever` (L/H = 10, the block's stress evolving from the
gradient its neighbours give it) rang 6.8 % (40 x 4 spacings) and 3.6 % (80 x 8) below
thin-plate theory, against 0.65 % for the plane-elastic continuum; most of the difference
is this soft root (with the clamp below: 3.0 % and 1.5 %).

:class:`Clamp` puts the face on a plane (a point and the unit normal into the solid) and
continues the solid's velocity through it (Morris, Fox and Zhu 1997, section 3.2, the rule
the extrapolated walls of a fluid use): in the pair of a solid particle ``a`` at distance
:math:`d_a` in front of the face and a clamp particle ``B`` at depth :math:`d_B` behind it,
``B`` carries :math:`\mathbf v_B = \mathbf u_w - (d_B/d_a)(\mathbf v_a - \mathbf u_w)`, so

.. math:: \mathbf v_a - \mathbf v_B = \beta_{aB}(\mathbf v_a - \mathbf u_w),\qquad
          \beta_{aB} = \min(\beta_\max,\ 1 + d_B/d_a),

and a velocity field linear in the distance from the face with :math:`\mathbf u_w` on it
is continued exactly.  The clamp is rigid: its particles carry no stress (their history
does not evolve, :class:`sph.SPHSystem`), and in the solid particle's velocity gradient the
pair's difference is :math:`\beta` times the plain one.  The force and energy terms that
keep :math:`\sum m(v^2/2 + e)` plus the work of the clamp exact are the adjoint ones: the
pair's :math:`(\sigma_a/\rho_a^2)\nabla_a w_{aB}` term times :math:`\beta` (the clamp's own
stress is zero).  Both are the plain pair terms run a second time on the solid-clamp pairs
with :math:`w'/r` replaced by :math:`(\beta - 1)w'/r` (:func:`clamp_pairs`), which adds the
:math:`(\beta - 1)` times the plain value that makes the pair's difference :math:`\beta`
times the plain one.  ``beta_max`` (default 10) only guards a solid particle that comes
very close to the face (:math:`\beta \to dr/d_a`); the lattice's first column has
:math:`\beta` up to 6 at dr = 2.5 spacings.

References
----------
J. P. Morris, P. J. Fox and Y. Zhu, J. Comput. Phys. 136, 214 (1997),
doi:10.1006/jcph.1997.5776
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


@dataclass(frozen=True)
class Clamp:
    """A clamped face: ``point`` on the plane, unit ``normal`` pointing into the solid (module docstring).

    Every boundary particle of the system must lie behind the plane (its clamp); ``beta_max``
    caps the continuation factor.
    """

    point: tuple
    normal: tuple
    beta_max: float = 10.0

    def __post_init__(self):
        p = np.asarray(self.point, dtype=np.float64).ravel()
        n = np.asarray(self.normal, dtype=np.float64).ravel()
        if p.size not in (2, 3) or n.size != p.size or not (np.all(np.isfinite(p)) and np.all(np.isfinite(n))):
            raise ValueError(f"point, normal: must be 2 or 3 finite numbers each, got {self.point!r}, {self.normal!r}")
        if not np.isclose(np.linalg.norm(n), 1.0, rtol=1e-12, atol=0):
            raise ValueError(f"normal: must be a unit vector, got length {np.linalg.norm(n):.6g}")
        if not (isinstance(self.beta_max, (int, float)) and np.isfinite(self.beta_max) and self.beta_max >= 1):
            raise ValueError(f"beta_max: must be a finite number >= 1, got {self.beta_max!r}")
        object.__setattr__(self, "point", tuple(float(a) for a in p))
        object.__setattr__(self, "normal", tuple(float(a) for a in n))
        object.__setattr__(self, "beta_max", float(self.beta_max))

    def distance(self, x: np.ndarray) -> np.ndarray:
        """Signed distance of positions ``x`` (n, dim) in front of the face (negative behind it)."""
        return (np.asarray(x, dtype=np.float64) - self.point) @ np.asarray(self.normal)

    def todict(self) -> dict:
        return {"point": list(self.point), "normal": list(self.normal), "beta_max": self.beta_max}


@njit(cache=True)
def clamp_pairs(pstart, pj, pf, pd, boundary, x, point, normal, beta_max):
    r"""Sub-list (compact layout of :func:`sph.equations.summation_density`) of the solid-clamp pairs,
    with ``pf`` replaced by :math:`(\beta - 1)w'/r` (module docstring).

    ``x`` (n, dim) the positions the list was built from (the plane's normal has no component
    along a periodic axis, so the frame's shifts do not matter); ``boundary`` marks the clamp.
    A solid particle on or behind the face gets ``beta_max``.
    """
    n, dim = x.shape
    s2 = np.empty(n + 1, np.int64)
    cap = pstart[n]
    j2 = np.empty(cap, np.int64)
    f2 = np.empty(cap)
    d2 = np.empty((cap, dim))
    c = 0
    for i in range(n):
        s2[i] = c
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            if boundary[i] == boundary[j]:
                continue
            a, b = (j, i) if boundary[i] else (i, j)
            d_a = 0.0
            d_b = 0.0
            for e in range(dim):
                d_a += (x[a, e] - point[e]) * normal[e]
                d_b -= (x[b, e] - point[e]) * normal[e]
            beta = beta_max
            if d_a > 0.0 and 1.0 + d_b / d_a < beta_max:
                beta = 1.0 + d_b / d_a
            j2[c] = j
            f2[c] = (beta - 1.0) * pf[k]
            d2[c] = pd[k]
            c += 1
    s2[n] = c
    return s2, j2[:c], f2[:c], d2[:c]


@njit(cache=True)
def add_velocity_gradient(pstart, pj, pf, pd, v, m, rho, gv):
    r"""Add :math:`-\rho_i^{-1}\sum_j m_j\,\mathrm{pf}_{ij}\,\mathbf d_{ij}\otimes\mathbf v_{ij}` to ``gv``
    (n, dim, dim), ``gv[i, a, b]`` :math:`\partial v_b/\partial x_a`, for both partners of each listed
    pair (the gradient sum of :func:`sph.equations.summation_density` on a compact list)."""
    n, dim = v.shape
    for i in range(n):
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            f = pf[k]
            for a in range(dim):
                g = f * pd[k, a]
                for b in range(dim):
                    t = g * (v[i, b] - v[j, b])
                    gv[i, a, b] -= m[j] * t / rho[i]
                    gv[j, a, b] -= m[i] * t / rho[j]
