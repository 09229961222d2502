r"""Elastic constants of a crystal: Born term, stress fluctuations, lattice sums.

Under a homogeneous Lagrangian strain :math:`\eta` a pair distance changes as
:math:`r^2 \to r^2 + 2 r_a \eta_{ab} r_b`, so with :math:`s = r^2`

.. math::
    \frac{\partial U}{\partial\eta_{ab}} = \sum_{pairs} \frac{\phi'}{r} r_a r_b = -W_{ab},\qquad
    \frac{\partial^2 U}{\partial\eta_{ab}\partial\eta_{cd}} = \sum_{pairs} \kappa(r)\, r_a r_b r_c r_d,
    \qquad \kappa = 4\frac{d^2\phi}{ds^2} = \frac{\phi'' - \phi'/r}{r^2},

(:math:`W` the configurational virial of :mod:`md.forces`).  The second sum over the
volume is the Born term :math:`C^B_{abcd}`.  In the canonical ensemble the isothermal
elastic constants (second strain derivatives of the free energy per volume) are the
stress-fluctuation formula of Squire, Holt and Hoover [1]:

.. math::
    C_{abcd} = \langle C^B_{abcd}\rangle
      - \frac{V}{kT}\left(\langle\sigma_{ab}\sigma_{cd}\rangle - \langle\sigma_{ab}\rangle\langle\sigma_{cd}\rangle\right)
      + \frac{NkT}{V}(\delta_{ac}\delta_{bd} + \delta_{ad}\delta_{bc}),

with the configurational stress :math:`\sigma = -W/V` (the kinetic term comes from the
:math:`\det h^N` of the scaled coordinates).  Under a pressure :math:`P` the coefficients of
the stress-strain relation (and of the wave equation) are
:math:`B_{abcd} = C_{abcd} - P(\delta_{ac}\delta_{bd} + \delta_{ad}\delta_{bc} - \delta_{ab}\delta_{cd})`
(Wallace [2]), i.e. :math:`B_{11} = C_{11} - P`, :math:`B_{12} = C_{12} + P`,
:math:`B_{66} = C_{66} - P`; they coincide at zero pressure.  We report :math:`B`.

At kT = 0 the crystal's atoms sit on a Bravais lattice (no internal relaxation) and
:math:`B` is the Born term itself: a lattice sum over every pair inside :math:`r_c`.

A force that jumps at the cutoff (truncated-and-shifted Lennard-Jones) puts
:math:`\Delta\phi'\,\delta(r - r_c)` into :math:`\phi''`, with
:math:`\Delta\phi' = -\phi'(r_c^-) = F(r_c^-)`: an impulsive Born term
:math:`F(r_c^-)\,r_c^{-2}\sum_{pairs}\delta(r - r_c)\, r_a r_b r_c r_d`.  We count it with
the pairs in the window :math:`r_c - w \le r < r_c` as
:math:`F(r_c^-)\,r_c^2/w\; n_a n_b n_c n_d` (:math:`\mathbf n = \mathbf r/r`; exact for a uniform
pair density across the window, bias :math:`O(w)` in :math:`g'(r_c)`).  It is
zero in the perfect lattice unless a shell sits at :math:`r_c`; in the thermal LJ
crystal it is a few tenths of a percent of :math:`C_{11}` per unit :math:`g(r_c)`
(:math:`-(3\pi/8)\rho^2 r_c^3 \phi'(r_c) g(r_c) \approx -0.6\,g(r_c)` at :math:`r_c = 2.5`).

References
----------
1. D. R. Squire, A. C. Holt and W. G. Hoover, Physica 42, 388 (1969),
   doi:10.1016/0031-8914(69)90031-3
2. D. C. Wallace, Thermodynamics of Crystals (Wiley, 1972), ch. 1.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybrid.core.neighbours import build_half_list

from .potentials import HOLIAN_LJ, LJ, POSCH, PairPotential, pair_kernel

#: Potential kinds with an analytic curvature kernel.
CURVATURE_KINDS = (POSCH, LJ, HOLIAN_LJ)


@njit(cache=True)
def curvature_kernel(kind, r2, params):
    r""":math:`\kappa = (\phi'' - \phi'/r)/r^2 = 4\,d^2\phi/d(r^2)^2` of potential ``kind``; zero beyond r_c.

    Posch: :math:`4800\epsilon t^2/\sigma^4`, :math:`t = 1 - r^2/\sigma^2`.
    Lennard-Jones (both kinds below :math:`r_s`): :math:`96\epsilon(7q^6 - 2q^3)/r^4`,
    :math:`q = \sigma^2/r^2`.  Holian-Ravelo spline, :math:`u = r_c - r`:
    :math:`\phi'' = 2A + 6Bu`, :math:`-\phi'/r = (2Au + 3Bu^2)/r`.
    The parameter layouts are those of :mod:`md.potentials`.
    """
    if kind == POSCH:
        t = 1.0 - r2 * params[2]
        if t <= 0.0:
            return 0.0
        return 4800.0 * params[0] * t * t * params[2] * params[2]
    if not r2 < params[6]:
        return 0.0
    if kind == LJ or r2 < params[7]:
        q = params[3] / r2
        q3 = q * q * q
        return 96.0 * params[0] * q3 * (7.0 * q3 - 2.0) / (r2 * r2)
    r = np.sqrt(r2)
    u = params[2] - r
    a, b = params[8], params[9]
    return (2.0 * a + 6.0 * b * u + (2.0 * a * u + 3.0 * b * u * u) / r) / r2


@njit(cache=True)
def born_virial(kind, params, x, lengths, start, jlist, image, shifts, jump, window):
    """Potential energy, virial ``W`` (dim, dim) and Born sum (dim, dim, dim, dim) of one configuration.

    Sums over the half list; the Born sum is :math:`\\sum \\kappa\\, d_a d_b d_c d_d`
    (divide by the volume for :math:`C^B`), plus the impulsive cutoff term
    ``jump r_c^2 / (window r^4) d_a d_b d_c d_d`` for pairs with ``r_c - window <= r < r_c``
    (``jump`` = F(r_c^-), module docstring).
    """
    n, dim = x.shape
    rc2 = params[6] if kind != POSCH else params[1] * params[1]
    rin2 = (np.sqrt(rc2) - window) ** 2 if window > 0.0 else rc2
    w = np.zeros((dim, dim))
    born = np.zeros((dim, dim, dim, dim))
    d = np.zeros(dim)
    u = 0.0
    for i in range(n):
        for p in range(start[i], start[i + 1]):
            j = jlist[p]
            r2 = 0.0
            for a in range(dim):
                d[a] = x[i, a] - x[j, a] - shifts[image[p], a] * lengths[a]
                r2 += d[a] * d[a]
            if not r2 < rc2:
                continue
            phi, fr = pair_kernel(kind, r2, params)
            kap = curvature_kernel(kind, r2, params)
            if r2 >= rin2:
                kap += jump * rc2 / (window * r2 * r2)
            u += phi
            for a in range(dim):
                for b in range(dim):
                    w[a, b] += fr * d[a] * d[b]
                    kab = kap * d[a] * d[b]
                    for c in range(dim):
                        for e in range(dim):
                            born[a, b, c, e] += kab * d[c] * d[e]
    return u, w, born


def check_potential(potential: PairPotential) -> None:
    if potential.kind not in CURVATURE_KINDS:
        raise ValueError(f"potential: elastic constants need posch, lj or holian-lj, got {potential.name!r}")


def cutoff_jump(potential: PairPotential) -> float:
    """``F(r_c^-) = -phi'(r_c^-)``: the force jump at the cutoff (zero for a smooth potential)."""
    return float(potential(potential.r_cut * (1.0 - 1e-12))[1][0])


def configuration_sums(x: np.ndarray, box, potential: PairPotential,
                       window: float = 0.0) -> tuple[float, np.ndarray, np.ndarray]:
    """``(U, W, Born sum)`` of positions ``x`` in ``box`` (see :func:`born_virial`).

    ``window`` [sigma] > 0 counts the impulsive cutoff term of a force that jumps at r_c.
    """
    check_potential(potential)
    x = np.array(x, dtype=np.float64)
    nl = build_half_list(x, box.lengths, box.periodic, potential.r_cut)
    jump = cutoff_jump(potential) if window > 0 else 0.0
    return born_virial(potential.kind, np.asarray(potential.params, np.float64), x, box.lengths,
                       *nl, jump, float(window))


def voigt(c: np.ndarray) -> np.ndarray:
    """``(C11, C12, C66, C22)`` of a 2D stiffness tensor (dim, dim, dim, dim) or a stack of them."""
    c = np.asarray(c)
    return np.stack([c[..., 0, 0, 0, 0], c[..., 0, 0, 1, 1], c[..., 0, 1, 0, 1], c[..., 1, 1, 1, 1]],
                    axis=-1)


def pressure_correction(p) -> np.ndarray:
    """``B - C`` in the order of :func:`voigt` under pressure ``p``: ``(-P, +P, -P, -P)``."""
    p = np.asarray(p, dtype=np.float64)
    return np.stack([-p, p, -p, -p], axis=-1)


def stress_strain_moduli(u_born: np.ndarray, w: np.ndarray, volume: float, n: int, kT: float) -> dict:
    """Elastic constants ``B11, B12, B66, B22`` (stress-strain, isothermal) from sampled sums.

    ``u_born`` (ns, 2, 2, 2, 2): Born sums; ``w`` (ns, 2, 2): configurational virials of the
    same configurations of an NVT run at ``kT`` (canonical).  Returns per-sample series
    ``series`` (ns, 4) whose means are the constants (the fluctuation product taken about
    the run mean; its O(1/ns) bias is far below the error bar), the pressure series ``P``
    (configurational + the canonical kinetic ``N kT/V``).
    """
    ns = w.shape[0]
    sig = -w / volume
    dsig = sig - sig.mean(axis=0)
    fluct = np.einsum("sab,scd->sabcd", dsig, dsig) * (volume / kT if kT > 0 else 0.0)
    eye = np.eye(2)
    kin = n * kT / volume * (np.einsum("ac,bd->abcd", eye, eye) + np.einsum("ad,bc->abcd", eye, eye))
    c = u_born / volume - fluct + kin
    p = np.trace(w, axis1=1, axis2=2) / (2.0 * volume) + n * kT / volume
    series = voigt(c) + pressure_correction(p.mean()) * np.ones((ns, 1))
    return {"series": series, "P": p}


def lattice_sums(potential: PairPotential, rho: float, n: int = 0) -> dict:
    """kT = 0 properties of the perfect triangular lattice at number density ``rho``.

    A periodic crystal of ``n`` atoms (default: the smallest near-square one whose box
    exceeds 2 r_c in both directions) holds every pair inside r_c exactly once per pair,
    so its sums are the lattice sums.  Returns ``e`` (U/N), ``P`` (virial pressure) and
    ``B`` = (B11, B12, B66, B22) (the Born term plus the pressure correction).
    """
    from .state import triangular_lattice

    a = np.sqrt(2.0 / (np.sqrt(3.0) * rho))
    if n == 0:
        nx = int(np.ceil(2.0 * potential.r_cut / a)) + 1
        ny = 2 * (int(np.ceil(2.0 * potential.r_cut / (np.sqrt(3.0) * a))) + 1)
        n = nx * ny
    x, box = triangular_lattice(n, rho)
    u, w, born = configuration_sums(x, box, potential)
    v = box.volume
    p = np.trace(w) / (2.0 * v)
    return {"e": u / n, "P": p, "B": voigt(born / v) + pressure_correction(p), "n": n}


def zero_pressure_density(potential: PairPotential, a_range: tuple = (0.9, 1.3)) -> float:
    """Number density of the triangular lattice with zero lattice-sum pressure (kT = 0).

    At kT = 0 this is the minimum of the lattice energy per atom (dU/dV = -P).  The root
    is bracketed in the lattice constant ``a_range`` [sigma]; a potential without one
    (purely repulsive) is an error.
    """
    from scipy.optimize import brentq

    check_potential(potential)
    sigma = float(potential.params[1])
    rho_of = lambda a: 2.0 / (np.sqrt(3.0) * a * a)
    pressure = lambda a: lattice_sums(potential, rho_of(a))["P"]
    lo, hi = a_range[0] * sigma, a_range[1] * sigma
    if not pressure(lo) > 0 > pressure(hi):
        raise ValueError(f"potential: {potential.name!r} has no zero-pressure triangular crystal "
                         f"with a in [{lo:g}, {hi:g}] sigma (it cannot carry tension)")
    return rho_of(brentq(pressure, lo, hi, xtol=1e-15, rtol=1e-15))


def sample_nvt(state, potential: PairPotential, kT: float, steps: int, equil: int = 2000,
               dt: float = 0.005, sample_every: int = 10, damping: float = 1.0, seed: int = 0,
               born: bool = True, window: float = 0.05) -> dict:
    """Canonical (Langevin on every atom) run of ``state``; sampled sums for the constants.

    Returns arrays over the samples: ``U``, ``K``, ``W`` (ns, dim, dim) and, with ``born``,
    ``born`` (ns, dim, dim, dim, dim), every ``sample_every`` steps after ``equil`` steps.
    ``window`` is the width of the impulsive-term window (:func:`configuration_sums`), used
    only where the force jumps at r_c.  ``state`` is advanced in place.
    """
    from .integrators import VelocityVerlet
    from .loading import Langevin
    from .simulation import Simulation

    if not (kT > 0 and np.isfinite(kT)):
        raise ValueError(f"kT: must be > 0 for a thermal run, got {kT}")
    if steps < 16 * sample_every:
        raise ValueError(f"steps: need at least {16 * sample_every} for 16 samples, got {steps}")
    bath = Langevin(kT, damping, np.arange(state.n), seed=seed)
    sim = Simulation(state, potential, VelocityVerlet(dt), thermostat=bath)
    if equil:
        sim.run(equil, sample_every=sample_every)
    win = window if abs(cutoff_jump(potential)) > 0 else 0.0
    ns = steps // sample_every
    out = {"U": np.zeros(ns), "K": np.zeros(ns), "W": np.zeros((ns, state.dim, state.dim))}
    if born:
        out["born"] = np.zeros((ns,) + (state.dim,) * 4)
        for s in range(ns):
            tr = sim.run(sample_every, sample_every=sample_every)
            out["U"][s], w, out["born"][s] = configuration_sums(state.x, state.box, potential, win)
            out["K"][s], out["W"][s] = tr.K[-1], w
    else:
        tr = sim.run(ns * sample_every, sample_every=sample_every)
        out["U"], out["K"], out["W"] = tr.U, tr.K, tr.W
    return out


def strain_stress(potential: PairPotential, rho: float, kT: float, n: int, strain: float = 0.005,
                  steps: int = 20_000, seed: int = 0, **run) -> dict:
    r"""Stress-strain coefficients by fourth-order central finite differences of canonical runs.

    The crystal at ``rho`` is stretched along axis ``b`` by :math:`1 + k\epsilon`,
    :math:`k = \pm1, \pm2` (box and positions, affinely), and

    .. math::  B_{ab} = -\frac{8[P_{aa}(\epsilon) - P_{aa}(-\epsilon)] - [P_{aa}(2\epsilon) - P_{aa}(-2\epsilon)]}{12\epsilon},

    which removes the :math:`O(\epsilon^2)` bias of the two-point difference (at kT = 0 and
    :math:`\epsilon = 0.01` that bias is +0.4 in C11 = 74 for the spline).  Returns ``B11, B21,
    B22, B12`` with their errors (independent runs, block errors).  An independent check of
    the fluctuation formula (and at kT = 0 of the lattice sums).  ``run`` goes to
    :func:`sample_nvt`.
    """
    from hybrid.core.box import Box
    from hybrid.core.stats import block_average

    from .state import MDState, maxwell_velocities, triangular_lattice

    x0, box0 = triangular_lattice(n, rho)
    out = {}
    rng = np.random.default_rng(seed)
    weights = {1: 8.0, -1: -8.0, 2: -1.0, -2: 1.0}
    for b in range(2):
        mean, var = np.zeros(2), np.zeros(2)
        for k, wk in weights.items():
            scale = np.ones(2)
            scale[b] += k * strain
            box = Box(box0.lengths * scale)
            x = x0 * scale
            if kT == 0:
                mean += wk * np.diag(configuration_sums(x, box, potential)[1]) / box.volume
                continue
            m = np.ones(n)
            st = MDState(x, maxwell_velocities(m, 2, kT, rng), m, box)
            r = sample_nvt(st, potential, kT, steps, seed=int(rng.integers(2 ** 31)), born=False, **run)
            est = [block_average(r["W"][:, a, a] / box.volume) for a in range(2)]
            mean += wk * (np.array([e.mean for e in est]) + n * kT / box.volume)
            var += wk * wk * np.array([e.err for e in est]) ** 2
        for a in range(2):
            key = f"B{a + 1}{b + 1}"
            out[key] = float(-mean[a] / (12 * strain))
            out[key + "_err"] = float(np.sqrt(var[a]) / (12 * strain))
    return out
