r"""The edge of the MD zone: a reflecting wall plus a boundary force fitted from the MD.

Atoms near a plane edge of the MD zone miss the neighbours that the fluid beyond it
would have.  Without them the virial part of the pressure is not carried and the
atoms pile up against the wall.  Following Werder, Walther and Koumoutsakos [1], the
missing neighbours are replaced by their mean force.  For an atom at distance
:math:`d` from the edge, with the half space beyond it filled at density
:math:`\rho` and pair distribution :math:`g(r)`,

.. math::
    F_b(d) = \rho \int_{h>d} g(r)\,(-\phi'(r))\,\frac{h}{r}\,dA
           = 2\rho \int_d^{r_c} g(r)\,(-\phi'(r))\,\sqrt{r^2 - d^2}\,dr
    \qquad (2D),

directed away from the edge, zero for :math:`d \ge r_c`.  Integrated over a uniform
density it carries the configurational pressure exactly,
:math:`\rho\int_0^{r_c} F_b\,dd = -(\pi\rho^2/2)\int r^2\phi' g\,dr = P - \rho kT`.
The kinetic part :math:`\rho kT` is carried by specular reflection at the edge: an atom
that crosses it gets :math:`v_y \to -v_y` at the end of that step, its position left where
it is, at most one step's travel beyond the edge, where :func:`edge_force` continues the
contact values (:mod:`coupling.md_zone`).  Reflection keeps the kinetic energy.  The force derives from the potential
:math:`V_b(d) = \int_d^{r_c} F_b`, which we count in the MD energy.  So the edge adds no
energy, and the ledger books its momentum (:mod:`coupling.ledger`).

:func:`fit_boundary_force` measures :math:`g(r)` in a periodic bulk MD run at the
band's state point and evaluates the integral.  This mean-field force over-binds:
in a slab between two such edges the density is 0.42 of the bulk at contact, then
oscillates by +-18% over two diameters (measured, rho = kT = 1).  The fit then
refines the force in that slab, in the manner of iterative Boltzmann inversion.
Each iteration measures :math:`\rho(d)` and sets

.. math::
    F_b \leftarrow F_b - \alpha\,kT\,\frac{d}{dd}\ln\frac{\rho(d)}{\rho_{bulk}},

which lowers the density where it is too high.  The correction is smoothed over
0.04 sigma and tapered to zero at ``d_max``, which is 2 sigma so that the second
layer can be corrected too.  With :math:`\alpha = 0.6`, three iterations bring the
dip to the noise of the measurement, a few per cent in bins of 0.02 sigma
(:func:`density_profile_near_walls` reports it).  The function is tabulated as
piecewise linear, and :math:`V_b` is its exact integral (piecewise quadratic), so
Verlet conserves :math:`K + U + V_b`.

References
----------
1. T. Werder, J. H. Walther and P. Koumoutsakos, J. Comput. Phys. 205, 373 (2005),
   doi:10.1016/j.jcp.2004.11.019
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from hybrid.core.neighbours import build_half_list


@njit(cache=True)
def edge_force(d, d_max, F, V):
    """Boundary force magnitude and potential ``(F_b(d), V_b(d))`` from the table, 0 beyond ``d_max``.

    Beyond the edge (``d < 0``, where an atom can be for one step before it is reflected)
    the contact force continues: ``(F_b(0), V_b(0) - d F_b(0))``.

    ``F`` holds the force at ``d_k = k d_max/(n-1)``; ``V`` the exact integral of the
    piecewise-linear force from ``d_k`` to ``d_max``.
    """
    if d >= d_max:
        return 0.0, 0.0
    if d < 0.0:  # an atom caught beyond the edge within one step: the contact force, continued
        return F[0], V[0] - d * F[0]
    n = F.shape[0]
    h = d_max / (n - 1)
    s = d / h
    k = min(int(s), n - 2)
    t = s - k
    f = (1.0 - t) * F[k] + t * F[k + 1]
    return f, V[k + 1] + 0.5 * (1.0 - t) * h * (f + F[k + 1])


@njit(cache=True)
def _pair_histogram(x, lengths, periodic, r_max, nbins, hist):
    start, jlist, image, shifts = build_half_list(x, lengths, periodic, r_max)
    n, dim = x.shape
    width = r_max / nbins
    for i in range(n):
        for p in range(start[i], start[i + 1]):
            j = jlist[p]
            r2 = 0.0
            for a in range(dim):
                d = x[i, a] - x[j, a] - shifts[image[p], a] * lengths[a]
                r2 += d * d
            r = np.sqrt(r2)
            if r < r_max:
                hist[int(r / width)] += 1.0


@dataclass(frozen=True, eq=False)
class BoundaryForce:
    """Tabulated boundary force ``F`` (n,) on ``d = linspace(0, d_max, n)`` and its potential.

    ``rho``, ``kT``: the state point it was fitted at; ``r``, ``g``: the measured pair
    distribution (for the record).
    """

    d_max: float
    F: np.ndarray
    rho: float = 1.0
    kT: float = 1.0
    r: np.ndarray = field(default_factory=lambda: np.zeros(0))
    g: np.ndarray = field(default_factory=lambda: np.zeros(0))
    V: np.ndarray = field(init=False)

    def __post_init__(self):
        F = np.ascontiguousarray(self.F, dtype=np.float64)
        if F.ndim != 1 or F.size < 2 or not np.all(np.isfinite(F)):
            raise ValueError(f"F: must be at least 2 finite values, got {F.size}")
        if not (np.isfinite(self.d_max) and self.d_max > 0):
            raise ValueError(f"d_max: must be > 0, got {self.d_max}")
        h = self.d_max / (F.size - 1)
        seg = 0.5 * h * (F[:-1] + F[1:])
        V = np.zeros_like(F)
        V[:-1] = np.cumsum(seg[::-1])[::-1]
        object.__setattr__(self, "F", F)
        object.__setattr__(self, "V", V)

    @property
    def d(self) -> np.ndarray:
        return np.linspace(0.0, self.d_max, self.F.size)

    def __call__(self, d) -> tuple[np.ndarray, np.ndarray]:
        """``(F_b(d), V_b(d))`` at distances ``d`` (array)."""
        d = np.atleast_1d(np.asarray(d, dtype=np.float64))
        out = np.array([edge_force(x, self.d_max, self.F, self.V) for x in d.ravel()])
        return out[:, 0].reshape(d.shape), out[:, 1].reshape(d.shape)

    def pressure(self, rho: float | None = None) -> float:
        r""":math:`\rho \int_0^{d_{max}} F_b\,dd`: the normal pressure it carries at uniform density."""
        return float((self.rho if rho is None else rho) * self.V[0])

    def todict(self) -> dict:
        return {"d_max": self.d_max, "F": self.F.tolist(), "rho": self.rho, "kT": self.kT,
                "virial_pressure": self.pressure()}


def radial_distribution(state, potential, steps: int, equil: int, dt: float = 0.002,
                        every: int = 50, nbins: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Pair distribution ``g(r)`` on ``[0, r_cut]`` from an isokinetic MD run of ``state`` (periodic).

    ``(N/2) rho g(r) 2 pi r dr`` pairs lie in each shell (2D); returns bin centres and ``g``.
    """
    from md import GaussianIsokinetic, Simulation

    if steps < every or equil < 0:
        raise ValueError(f"steps: must be >= every = {every}, got {steps}")
    st = state.copy()
    sim = Simulation(st, potential, GaussianIsokinetic(dt))
    if equil:
        sim.run(equil, sample_every=100)
    hist = np.zeros(nbins)
    count = 0
    for _ in range(steps // every):
        sim.run(every, sample_every=every, segment=every)
        _pair_histogram(st.x.copy(), st.box.lengths, st.box.periodic, potential.r_cut, nbins, hist)
        count += 1
    width = potential.r_cut / nbins
    r = (np.arange(nbins) + 0.5) * width
    rho = st.n / st.box.volume
    shell = 2.0 * np.pi * r * width if st.dim == 2 else 4.0 * np.pi * r * r * width
    return r, hist / (count * 0.5 * st.n * rho * shell)


def boundary_force_from_rdf(r: np.ndarray, g: np.ndarray, rho: float, potential,
                            n: int = 101) -> np.ndarray:
    r"""Evaluate :math:`F_b(d) = 2\rho\int_d^{r_c} g(-\phi')\sqrt{r^2 - d^2}\,dr` on ``n`` points of ``[0, r_c]``.

    ``g`` is interpolated linearly between the bin centres ``r`` (and taken as its first
    bin value below them, where it is zero anyway for a repulsive core).
    """
    rc = potential.r_cut
    d = np.linspace(0.0, rc, n)
    rr = np.linspace(0.0, rc, 4001)
    gg = np.interp(rr, r, g)
    force = potential(rr)[1]  # -phi'(r)
    out = np.zeros(n)
    for k, dk in enumerate(d[:-1]):
        sel = rr >= dk
        integrand = gg[sel] * force[sel] * np.sqrt(np.maximum(rr[sel] ** 2 - dk * dk, 0.0))
        out[k] = 2.0 * rho * np.trapezoid(integrand, rr[sel])
    return out


def density_profile_near_walls(bf: BoundaryForce, rho: float, kT: float, steps: int = 100_000,
                               n_atoms: int = 256, width: float = 0.02, seed: int = 11,
                               dt: float = 0.002, potential=None) -> tuple[np.ndarray, np.ndarray, float]:
    """Density against the distance ``d`` from an edge in a slab between two edges of ``bf``.

    The slab (periodic in x, both edges specular with the boundary force) starts from the
    triangular lattice at ``rho``.  It is equilibrated for ``steps // 10`` steps and then
    sampled every 10 steps for ``steps``.  Returns the bin centres ``d`` on
    ``[0, bf.d_max)``, ``rho(d)/rho_bulk`` averaged over both edges, and ``rho_bulk``, the
    density of the middle half of the slab.
    """
    from md import Posch, lattice_state

    from .md_zone import GhostSampler, MDZone, OuterWall, SlabBins

    pot = Posch() if potential is None else potential
    st = lattice_state(n_atoms, rho, kT, seed=seed)
    lx, ly = st.box.lengths
    if ly < 4 * bf.d_max + 2:
        raise ValueError(f"n_atoms: the slab ({ly:.2f} high) must exceed 4 d_max + 2, got {n_atoms}")
    zone = MDZone(st.x, st.v, st.m, lx, ly, 0.5 * ly, pot, bf, OuterWall("specular"), dt, seed=seed)
    none = GhostSampler(np.zeros(0), 1, 1.0, _NoKernel)
    bins = SlabBins(ly, width)
    zone.advance(steps // 10, none, bins, 10, False)
    bins.acc[:] = 0.0
    zone.advance(steps, none, bins, 10, False)
    y = (np.arange(bins.acc.shape[0]) + 0.5) * width
    top = ly - y
    area = lx * width * (steps // 10)
    dens = bins.acc[:, 0] / area
    nb = int(round(bf.d_max / width))
    d = (np.arange(nb) + 0.5) * width
    full = top > 0.5 * width  # the topmost bin is cut by the edge
    lower = dens[:nb]
    upper = np.interp(d, top[full][::-1], dens[full][::-1])
    bulk = float(dens[np.abs(y - 0.5 * ly) < 0.25 * ly].mean())
    return d, 0.5 * (lower + upper) / bulk, bulk


class _NoKernel:
    """Stand-in kernel of an empty ghost sampler."""

    code, dr, norm = 0, 1.0, 1.0


def refine_boundary_force(bf: BoundaryForce, iterations: int = 3, alpha: float = 0.6,
                          steps: int = 100_000, smooth: float = 0.04, seed: int = 11,
                          potential=None) -> tuple[BoundaryForce, list[float]]:
    """Iterative correction of the module docstring; returns the force and the rms dip per iteration.

    The last entry of the list is the rms deviation of ``rho(d)/rho_bulk`` from 1 measured
    with the returned force.
    """
    if not (isinstance(iterations, int) and iterations >= 0):
        raise ValueError(f"iterations: must be an integer >= 0, got {iterations!r}")
    if not 0 < alpha <= 1:
        raise ValueError(f"alpha: must be in (0, 1], got {alpha}")
    rms = []
    dgrid = bf.d
    F = bf.F.copy()
    for it in range(iterations + 1):
        cur = BoundaryForce(bf.d_max, F, bf.rho, bf.kT, bf.r, bf.g)
        d, prof, _ = density_profile_near_walls(cur, bf.rho, bf.kT, steps, seed=seed + it,
                                                potential=potential)
        rms.append(float(np.sqrt(np.mean((prof - 1.0) ** 2))))
        if it == iterations:
            return cur, rms
        h = d[1] - d[0]
        half = max(1, int(round(2.5 * smooth / h)))
        kern = np.exp(-0.5 * (np.arange(-half, half + 1) * h / smooth) ** 2)
        lnr = np.log(np.maximum(prof, 1e-3))
        padded = np.pad(lnr, half, mode="edge")
        smooth_lnr = np.convolve(padded, kern / kern.sum(), mode="same")[half:-half]
        corr = np.interp(dgrid, d, -bf.kT * np.gradient(smooth_lnr, d))
        taper = np.clip((bf.d_max - dgrid) / (0.15 * bf.d_max), 0.0, 1.0)
        F = F + alpha * corr * taper
    return cur, rms


def fit_boundary_force(rho: float = 1.0, kT: float = 1.0, iterations: int = 3, d_max: float = 2.0,
                       n_atoms: int = 400, steps: int = 20_000, equil: int = 4_000,
                       slab_steps: int = 100_000, seed: int = 7, potential=None) -> BoundaryForce:
    """Boundary force of the module docstring at ``(rho, kT)``: the ``g(r)`` integral, then
    ``iterations`` slab refinements (``d_max >= r_cut``: range of the tabulated force)."""
    from md import Posch, lattice_state

    pot = Posch() if potential is None else potential
    for key, val in (("rho", rho), ("kT", kT)):
        if not (np.isfinite(val) and val > 0):
            raise ValueError(f"{key}: must be > 0, got {val}")
    if not d_max >= pot.r_cut:
        raise ValueError(f"d_max: must be >= r_cut = {pot.r_cut:g}, got {d_max}")
    r, g = radial_distribution(lattice_state(n_atoms, rho, kT, seed=seed), pot, steps, equil)
    F0 = boundary_force_from_rdf(r, g, rho, pot)
    d = np.linspace(0.0, d_max, int(round(100 * d_max)) + 1)
    F = np.interp(d, np.linspace(0.0, pot.r_cut, F0.size), F0, right=0.0)
    bf = BoundaryForce(d_max, F, rho, kT, r, g)
    if iterations:
        bf, _ = refine_boundary_force(bf, iterations, steps=slab_steps, seed=seed + 100, potential=pot)
    return bf
