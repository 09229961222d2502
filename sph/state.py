r"""SPH particle state and its flat vector form.

Every particle carries a position, a velocity, a specific internal energy ``e``
(energy per unit mass), a fixed mass, and the history values ``h`` of the
material's stress law (none for a fluid; :mod:`sph.material`).  *Boundary* particles (``boundary[i]``
True) have individually programmed motion: they move with their (constant)
velocity, feel no force, and their energy is not integrated but recomputed at
every evaluation from the observed density and the prescribed wall temperature
``kT_wall[i]`` (step 3 of the paper, see :mod:`sph.boundaries`).  A boundary particle
may belong to a planar wall surface (``wall_normal``, ``wall_surface``): then the
extrapolated wall rule (:mod:`sph.boundaries`, ``SPHParams(walls='extrapolated')``)
puts the wall's velocity and temperature on that surface.

The flat state used by the integrator (and by Lyapunov tools) is the block vector

.. math::
    y = (x_{0}, y_{0}, x_{1}, y_{1}, \dots,\; v_{x0}, v_{y0}, \dots,\; e_0, e_1, \dots,\;
         h_{0,0}, \dots, h_{0,k-1}, h_{1,0}, \dots),

``n dim`` positions, ``n dim`` velocities, ``n`` energies and ``n k`` history values
(``k`` per particle, particle by particle; ``k = 0`` for a fluid):
``n (2 dim + 1 + k)`` numbers for all particles, boundary particles included (their
velocity, energy and history parts of ``dy/dt`` are zero).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit, prange, uint64

from hybrid.core.box import Box


def pack(x: np.ndarray, v: np.ndarray, e: np.ndarray, h: np.ndarray | None = None) -> np.ndarray:
    """Flat state ``(x.ravel(), v.ravel(), e, h.ravel())`` of length ``n (2 dim + 1 + k)``."""
    parts = [np.ravel(x), np.ravel(v), np.ravel(e)] + ([] if h is None else [np.ravel(h)])
    return np.concatenate(parts).astype(np.float64)


def state_size(n: int, dim: int, n_history: int = 0) -> int:
    """Length of the flat state, ``n (2 dim + 1 + n_history)``."""
    return n * (2 * dim + 1 + n_history)


def unpack(y: np.ndarray, n: int, dim: int, n_history: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Views ``(x (n, dim), v (n, dim), e (n,))`` into a flat state ``y`` (history: :func:`history`)."""
    nd = n * dim
    size = state_size(n, dim, n_history)
    if y.shape[-1] != size:
        raise ValueError(f"y: must have {size} entries for n={n}, dim={dim}, n_history={n_history}, "
                         f"got {y.shape[-1]}")
    return y[:nd].reshape(n, dim), y[nd:2 * nd].reshape(n, dim), y[2 * nd:2 * nd + n]


def history(y: np.ndarray, n: int, dim: int, n_history: int) -> np.ndarray:
    """View ``h (n, n_history)`` of the history values in a flat state ``y``."""
    size = state_size(n, dim, n_history)
    if y.shape[-1] != size:
        raise ValueError(f"y: must have {size} entries for n={n}, dim={dim}, n_history={n_history}, "
                         f"got {y.shape[-1]}")
    return y[n * (2 * dim + 1):].reshape(n, n_history)


@dataclass
class SPHState:
    """Particles of an SPH system (reduced units).

    Parameters
    ----------
    x, v : ndarray, shape (n, dim)
        Positions and velocities (``v`` may be a scalar or a (dim,) vector, broadcast).
    e : ndarray, shape (n,)
        Specific internal energy (ignored for boundary particles, whose energy
        follows from their density and ``kT_wall``).
    m : ndarray, shape (n,) or float
        Particle masses.
    box : Box
        Periodic or bounded per axis (e.g. ``Box([Lx, Ly], periodic=[True, False])``).
    boundary : ndarray of bool, shape (n,), optional
        Programmed (wall) particles; none by default.
    kT_wall : ndarray, shape (n,), optional
        Prescribed temperature of each boundary particle (NaN for fluid ones).
    h : ndarray, shape (n, k), optional
        History values of the stress law (default none, ``k = 0``; e.g.
        ``law.initial_history(n, dim)``, :mod:`sph.material`).
    wall_normal : ndarray, shape (n, dim), optional
        Unit normal, pointing into the fluid, of the planar wall surface a boundary
        particle belongs to; zero rows (the default) for fluid particles and for
        boundary particles without a surface (e.g. the coupling's ghosts).  Normals
        must have no component along a periodic axis.
    wall_surface : ndarray, shape (n,), optional
        ``n . x`` on that surface (default 0); a wall
        particle lies behind it, at depth ``wall_surface - n . x >= 0``.
    t : float
        Time.
    step : int
        Steps taken.
    """

    x: np.ndarray
    v: np.ndarray
    e: np.ndarray
    m: np.ndarray
    box: Box
    boundary: np.ndarray = field(default=None)
    kT_wall: np.ndarray = field(default=None)
    h: np.ndarray = field(default=None)
    wall_normal: np.ndarray = field(default=None)
    wall_surface: np.ndarray = field(default=None)
    t: float = 0.0
    step: int = 0

    def __post_init__(self):
        self.x = np.array(self.x, dtype=np.float64, ndmin=2)
        n, dim = self.x.shape
        if dim != self.box.dim:
            raise ValueError(f"x: must have {self.box.dim} columns (box dimension), got {dim}")
        self.v = np.array(np.broadcast_to(np.asarray(self.v, dtype=np.float64), (n, dim)))
        self.e = np.array(np.broadcast_to(np.asarray(self.e, dtype=np.float64), (n,)))
        self.m = np.array(np.broadcast_to(np.asarray(self.m, dtype=np.float64), (n,)))
        if not np.all(self.m > 0):
            raise ValueError(f"m: must be > 0, got min {self.m.min()}")
        self.boundary = (np.zeros(n, np.bool_) if self.boundary is None
                         else np.array(self.boundary, dtype=np.bool_).reshape(n))
        self.kT_wall = (np.full(n, np.nan) if self.kT_wall is None
                        else np.array(np.broadcast_to(np.asarray(self.kT_wall, float), (n,))))
        bad = self.boundary & ~(np.isfinite(self.kT_wall) & (self.kT_wall > 0))
        if bad.any():
            raise ValueError(f"kT_wall: must be finite and > 0 for every boundary particle, "
                             f"got {self.kT_wall[bad][0]} at particle {np.flatnonzero(bad)[0]}")
        self.h = (np.zeros((n, 0)) if self.h is None else np.array(self.h, dtype=np.float64, ndmin=2))
        if self.h.shape[0] != n:
            raise ValueError(f"h: must have one row per particle ({n}), got shape {self.h.shape}")
        for name in ("x", "v", "e", "h"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"{name}: must be finite")
        self._check_walls()

    def _check_walls(self) -> None:
        n, dim = self.x.shape
        self.wall_normal = (np.zeros((n, dim)) if self.wall_normal is None
                            else np.array(np.broadcast_to(np.asarray(self.wall_normal, float), (n, dim))))
        self.wall_surface = (np.zeros(n) if self.wall_surface is None
                             else np.array(np.broadcast_to(np.asarray(self.wall_surface, float), (n,))))
        if not (np.all(np.isfinite(self.wall_normal)) and np.all(np.isfinite(self.wall_surface))):
            raise ValueError("wall_normal, wall_surface: must be finite")
        norm = np.linalg.norm(self.wall_normal, axis=1)
        planar = norm > 0
        bad = planar & ~self.boundary
        if bad.any():
            raise ValueError(f"wall_normal: only boundary particles belong to a wall surface, "
                             f"got a normal at fluid particle {np.flatnonzero(bad)[0]}")
        bad = planar & (np.abs(norm - 1.0) > 1e-12)
        if bad.any():
            raise ValueError(f"wall_normal: must be a unit vector or zero, got length {norm[bad][0]:.6g} "
                             f"at particle {np.flatnonzero(bad)[0]}")
        along = np.abs(self.wall_normal[:, np.asarray(self.box.periodic, bool)]).sum(axis=1)
        if np.any(along[planar] > 0):
            raise ValueError("wall_normal: must have no component along a periodic axis")
        depth = self.wall_surface - np.einsum("ia,ia->i", self.wall_normal, self.x)
        bad = planar & (depth < -1e-12 * np.maximum(1.0, np.abs(self.wall_surface)))
        if bad.any():
            k = int(np.flatnonzero(bad)[0])
            raise ValueError(f"wall_surface: wall particle {k} lies {-depth[k]:.3g} in front of its "
                             f"surface (it must lie behind it)")

    @property
    def planar(self) -> np.ndarray:
        """Mask of the boundary particles that belong to a planar wall surface."""
        return np.any(self.wall_normal != 0, axis=1)

    @property
    def n(self) -> int:
        return int(self.x.shape[0])

    @property
    def dim(self) -> int:
        return int(self.x.shape[1])

    @property
    def fluid(self) -> np.ndarray:
        """Mask of the integrated (non-boundary) particles."""
        return ~self.boundary

    def pack(self) -> np.ndarray:
        """The flat state vector (see module docstring)."""
        return pack(self.x, self.v, self.e, self.h)

    def set_flat(self, y: np.ndarray) -> None:
        """Copy a flat state vector back into ``x``, ``v``, ``e``, ``h``."""
        y = np.asarray(y, dtype=np.float64)
        k = self.h.shape[1]
        x, v, e = unpack(y, self.n, self.dim, k)
        self.x, self.v, self.e = x.copy(), v.copy(), e.copy()
        self.h = history(y, self.n, self.dim, k).copy()

    def copy(self) -> "SPHState":
        return SPHState(self.x.copy(), self.v.copy(), self.e.copy(), self.m.copy(), self.box,
                        self.boundary.copy(), self.kT_wall.copy(), self.h.copy(), self.wall_normal.copy(),
                        self.wall_surface.copy(), self.t, self.step)


@njit(cache=True)
def _gather_rows(y, perm, offset, x_build, xs, vs, es, i0, i1):
    """Rows ``[i0, i1)`` of :func:`gather_state`; returns their largest squared displacement."""
    n, dim = xs.shape
    ud = uint64(dim)  # unsigned indices: no negative-index code in the loop
    nd = uint64(n * dim)
    e0 = uint64(2 * n * dim)
    d2max = 0.0
    for i in range(uint64(i0), uint64(i1)):
        p = uint64(perm[i])
        r2 = 0.0
        for a in range(ud):
            xf = y[p * ud + a] - offset[p, a]
            xs[i, a] = xf
            d = xf - x_build[p, a]
            r2 += d * d
            vs[i, a] = y[nd + p * ud + a]
        if r2 > d2max:
            d2max = r2
        es[i] = y[e0 + p]
    return d2max


@njit(parallel=True, cache=True)
def _gather_threaded(y, perm, offset, x_build, xs, vs, es, d2, nchunks):
    n = xs.shape[0]
    for c in prange(nchunks):
        d2[c] = _gather_rows(y, perm, offset, x_build, xs, vs, es, n * c // nchunks, n * (c + 1) // nchunks)


def gather_state(y, perm, offset, x_build, xs, vs, es, nchunks=1) -> float:
    """Positions in a list's frame, velocities and energies of flat state ``y`` in cell order
    ``perm``: ``xs[i] = x[perm[i]] - offset[perm[i]]``, ``vs[i] = v[perm[i]]``, ``es[i] =
    e[perm[i]]`` (overwritten); returns the largest squared displacement of ``x - offset`` from
    ``x_build`` (the list's build positions, state order).  The same numbers as the numpy
    expressions for any ``nchunks`` (threads over equal row ranges, one parallel region)."""
    if nchunks <= 1:
        return _gather_rows(y, perm, offset, x_build, xs, vs, es, 0, xs.shape[0])
    d2 = np.empty(nchunks)
    _gather_threaded(y, perm, offset, x_build, xs, vs, es, d2, nchunks)
    return float(d2.max())


@njit(cache=True)
def _scatter_rows(y, perm, acc, de, out, i0, i1):
    n, dim = acc.shape
    ud = uint64(dim)  # unsigned indices: no negative-index code in the loop
    nd = uint64(n * dim)
    e0 = uint64(2 * n * dim)
    for i in range(uint64(i0), uint64(i1)):
        p = uint64(perm[i])
        for a in range(ud):
            out[p * ud + a] = y[nd + p * ud + a]
            out[nd + p * ud + a] = acc[i, a]
        out[e0 + p] = de[i]


@njit(parallel=True, cache=True)
def _scatter_threaded(y, perm, acc, de, out, nchunks):
    n = acc.shape[0]
    for c in prange(nchunks):
        _scatter_rows(y, perm, acc, de, out, n * c // nchunks, n * (c + 1) // nchunks)


def scatter_rates(y, perm, acc, de, out, nchunks=1) -> None:
    """``dy/dt`` of flat state ``y`` into ``out`` without its history part: ``dx/dt = v`` (from
    ``y``), ``dv/dt[perm[i]] = acc[i]``, ``de/dt[perm[i]] = de[i]`` (``acc``, ``de`` in cell order
    ``perm``); threads over equal row ranges (one parallel region), the same numbers for any
    ``nchunks``."""
    if nchunks <= 1:
        _scatter_rows(y, perm, acc, de, out, 0, acc.shape[0])
    else:
        _scatter_threaded(y, perm, acc, de, out, nchunks)


@njit(parallel=True, cache=True)
def scatter_rates_parts(y, perm, acc, de, abuf, dbuf, g, out, nchunks):
    """:func:`scatter_rates` of the rates ``acc + abuf[1] + ... + g``, ``de + dbuf[1] + ...`` (the
    chunk parts of a threaded momentum pass left unsummed, :func:`sph.equations.momentum_energy_split`
    with ``combine`` False, and gravity ``g`` (dim,)), added in that order, written back into ``acc``,
    ``de`` as well: the numbers of :func:`sph.equations.add_chunk_parts`, ``acc += g`` and
    :func:`scatter_rates`, bit for bit, in one parallel region over the rows."""
    n, dim = acc.shape
    nb = abuf.shape[0]
    for c in prange(nchunks):
        i0, i1 = n * c // nchunks, n * (c + 1) // nchunks
        for i in range(uint64(i0), uint64(i1)):  # unsigned indices: no negative-index code in the loop
            for a in range(uint64(dim)):
                t = acc[i, a]
                for b in range(1, nb):
                    t += abuf[b, i, a]
                acc[i, a] = t + g[a]
            t = de[i]
            for b in range(1, nb):
                t += dbuf[b, i]
            de[i] = t
        _scatter_rows(y, perm, acc, de, out, i0, i1)
