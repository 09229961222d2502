r"""Green-Kubo transport coefficients from equilibrium MD: currents, correlations, errors.

Shear viscosity from the traceless part :math:`Q = P - (\mathrm{tr}P/d) I` of the
pressure tensor :math:`P_{ab} V = \sum_i m v_a v_b + W_{ab}`, using every component
(isotropy: :math:`\langle Q_{ab}(0) Q_{cd}(t)\rangle = C(t)(\delta_{ac}\delta_{bd} +
\delta_{ad}\delta_{bc} - \tfrac2d \delta_{ab}\delta_{cd})`, :math:`C = \langle P_{xy} P_{xy}\rangle`):

.. math::
    \eta = \frac{V}{kT} \int_0^{t_c} \frac{\sum_{ab}\langle Q_{ab}(0) Q_{ab}(t)\rangle}{(d-1)(d+2)}\,dt ,

which in 2D is the mean of the :math:`P_{xy}` and :math:`(P_{xx} - P_{yy})/2` autocorrelations;
the bulk viscosity from the scalar pressure fluctuation,
:math:`\eta_b = (V/kT)\int\langle\delta P(0)\,\delta P(t)\rangle dt`.
Thermal conductivity from the microscopic heat current of a pair potential (any of
:mod:`md.potentials`),

.. math::
    \mathbf J = \sum_i e_i \mathbf v_i + \tfrac12 \sum_{i<j} \mathbf r_{ij}\,
    [\mathbf F_{ij}\cdot(\mathbf v_i + \mathbf v_j)],\qquad
    e_i = \tfrac12 m v_i^2 + \tfrac12 \sum_{j\ne i}\phi(r_{ij}),\qquad
    \kappa = \frac{1}{d\,V kT^2}\int_0^{t_c} \langle \mathbf J(0)\cdot\mathbf J(t)\rangle\,dt ,

with :math:`\mathbf r_{ij} = \mathbf r_i - \mathbf r_j` and :math:`\mathbf F_{ij}` the
force on ``i`` from ``j``.  For a free cluster :math:`\mathbf J = d/dt \sum_i \mathbf r_i e_i`
exactly (the test checks this by finite differences).  With zero total momentum and
equal masses the convective enthalpy term :math:`h \sum_i \mathbf v_i` vanishes, so
:math:`\mathbf J` is the heat current itself.

Runs are NVE (velocity Verlet) from an isokinetic equilibration whose mean energy
fixes the NVE energy (:func:`nve_from_isokinetic`): the Green-Kubo formulas are those
of Hamiltonian dynamics, and the same runs can be repeated in LAMMPS.  ``kT`` is the
project's :math:`2\langle K\rangle/(dN)`; the microcanonical temperature at fixed total
momentum, :math:`2\langle K\rangle/(d(N-1))`, is 0.25% higher at N = 400, far below the
error bars.  Errors: the
series is cut into ``n_blocks`` contiguous blocks, each gives its own correlation
function and running integral, and the error bar is the standard error of the block
mean (blocks much longer than the cutoff time are nearly independent).

2D long-time tails: the correlation functions decay as :math:`A/t`, so the running
integrals grow like :math:`A \ln t_c` until the tail is cut off by the finite box
(sound and shear waves crossing it).  :meth:`GreenKubo.log_slope` measures
:math:`A = d\,\mathrm{integral}/d\ln t_c`; always quote the cutoff and the box.

References
----------
1. D. J. Evans and G. P. Morriss, *Statistical Mechanics of Nonequilibrium
   Liquids*, 2nd ed. (Cambridge, 2008), ch. 4 and 6, doi:10.1017/CBO9780511535307
2. B. J. Alder and T. E. Wainwright, Phys. Rev. A 1, 18 (1970),
   doi:10.1103/PhysRevA.1.18 (long-time tails)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hybrid.core.neighbours import build_half_list

from .potentials import pair_kernel


@njit(cache=True)
def atom_pair_terms(kind, params, x, v, lengths, start, jlist, image, shifts, u, W, jp):
    r"""Per-atom shares of the pair terms, each pair's split half and half; overwrites the outputs.

    ``u`` (n,): :math:`\tfrac12\sum_j\phi_{ij}`; ``W`` (n, d, d): :math:`\tfrac12\sum_j
    f_{ij} d_a d_b / r`; ``jp`` (n, d): the share of the collisional heat current
    :math:`\tfrac12\sum_{i<j}\mathbf r_{ij}[\mathbf F_{ij}\cdot(\mathbf v_i+\mathbf v_j)]`.
    Used for the heat current here and for the slab profiles of :mod:`coupling`.
    """
    n, dim = x.shape
    u[:] = 0.0
    W[:, :, :] = 0.0
    jp[:, :] = 0.0
    d = np.empty(dim)
    for i in range(n):
        for p in range(start[i], start[i + 1]):
            j = jlist[p]
            s = image[p]
            r2 = 0.0
            for a in range(dim):
                d[a] = x[i, a] - x[j, a] - shifts[s, a] * lengths[a]
                r2 += d[a] * d[a]
            phi, fr = pair_kernel(kind, r2, params)
            if fr == 0.0 and phi == 0.0:
                continue
            u[i] += 0.5 * phi
            u[j] += 0.5 * phi
            fv = 0.0
            for a in range(dim):
                fv += d[a] * (v[i, a] + v[j, a])
            for a in range(dim):
                for b in range(dim):
                    t = 0.5 * fr * d[a] * d[b]
                    W[i, a, b] += t
                    W[j, a, b] += t
                t = 0.25 * fr * fv * d[a]
                jp[i, a] += t
                jp[j, a] += t


@njit(cache=True)
def heat_current(kind, params, r_cut, x, v, m, lengths, periodic):
    r"""Microscopic heat current of a pair potential, split into its three terms.

    Parameters
    ----------
    kind, params, r_cut
        Pair potential (see :mod:`md.potentials`).
    x, v : ndarray, shape (n, dim)
        Positions (not modified) and velocities.
    m : ndarray, shape (n,)
    lengths, periodic : ndarray, shape (dim,)

    Returns
    -------
    ndarray, shape (3, dim)
        Rows :math:`\sum_i \tfrac12 m v_i^2 \mathbf v_i`, :math:`\sum_i u_i \mathbf v_i`
        with :math:`u_i = \tfrac12\sum_j \phi_{ij}`, and the collisional term
        :math:`\tfrac12\sum_{i<j}\mathbf r_{ij}[\mathbf F_{ij}\cdot(\mathbf v_i+\mathbf v_j)]`;
        their sum is :math:`\mathbf J`.
    """
    n, dim = x.shape
    xw = x.copy()
    start, jlist, image, shifts = build_half_list(xw, lengths, periodic, r_cut)
    u = np.empty(n)
    jp = np.empty((n, dim))
    atom_pair_terms(kind, params, xw, v, lengths, start, jlist, image, shifts, u,
                    np.empty((n, dim, dim)), jp)
    out = np.zeros((3, dim))
    for i in range(n):
        for a in range(dim):
            out[2, a] += jp[i, a]
    for i in range(n):
        ke = 0.0
        for a in range(dim):
            ke += v[i, a] * v[i, a]
        ke *= 0.5 * m[i]
        for a in range(dim):
            out[0, a] += ke * v[i, a]
            out[1, a] += u[i] * v[i, a]
    return out


def autocorrelation(series: np.ndarray, nlag: int, partner: np.ndarray | None = None) -> np.ndarray:
    r"""Sum over components of :math:`\langle a(0) a(t)\rangle` for lags ``0..nlag-1``, by FFT.

    ``series`` has shape (n,) or (n, k); the mean is *not* subtracted (the currents
    used here have zero mean by symmetry).  Each lag is normalised by the number of
    products, ``n - lag`` (unbiased estimator).  With ``partner`` (same shape) it is
    the symmetrised cross-correlation :math:`\tfrac12\langle a(0)b(t) + b(0)a(t)\rangle`.
    """
    a = np.asarray(series, dtype=np.float64)
    a = a.reshape(a.shape[0], -1)
    b = a if partner is None else np.asarray(partner, dtype=np.float64).reshape(a.shape)
    n = a.shape[0]
    if not 1 <= nlag <= n:
        raise ValueError(f"nlag: must be in 1..{n} (series length), got {nlag}")
    size = 1 << int(np.ceil(np.log2(2 * n)))
    fa, fb = np.fft.rfft(a, size, axis=0), np.fft.rfft(b, size, axis=0)
    acf = np.fft.irfft((fa * fb.conj()).real.sum(axis=1), size)[:nlag]
    return acf / (n - np.arange(nlag))


def running_integral(acf: np.ndarray, dt: float) -> np.ndarray:
    """Cumulative trapezoidal integral of ``acf`` (sampled every ``dt``) over ``[0, t]``."""
    acf = np.asarray(acf, dtype=np.float64)
    out = np.zeros_like(acf)
    out[..., 1:] = np.cumsum(0.5 * dt * (acf[..., 1:] + acf[..., :-1]), axis=-1)
    return out


@dataclass(frozen=True)
class GreenKubo:
    """Green-Kubo correlation function and running integral with block errors.

    ``acf`` and ``integral`` include the prefactor (e.g. ``V/kT``), so that
    ``integral[k]`` is the transport coefficient for cutoff time ``t[k]``.
    ``blocks`` (n_blocks, nlag) holds each block's running integral.
    """

    t: np.ndarray
    acf: np.ndarray
    acf_err: np.ndarray
    integral: np.ndarray
    integral_err: np.ndarray
    blocks: np.ndarray
    block_time: float

    @property
    def n_blocks(self) -> int:
        return int(self.blocks.shape[0])

    def _index(self, t_cut: float) -> int:
        if not 0 <= t_cut <= self.t[-1] + 1e-12:
            raise ValueError(f"t_cut: must be in [0, {self.t[-1]:.4g}], got {t_cut}")
        return int(np.argmin(np.abs(self.t - t_cut)))

    def at(self, t_cut: float) -> tuple[float, float]:
        """Coefficient and its standard error for cutoff time ``t_cut``."""
        k = self._index(t_cut)
        return float(self.integral[k]), float(self.integral_err[k])

    def log_slope(self, t1: float, t2: float) -> tuple[float, float]:
        r"""Tail amplitude :math:`A = d\,\mathrm{integral}/d\ln t_c` fitted on ``[t1, t2]``, with error.

        A correlation tail :math:`A/t` (2D) makes the running integral grow by
        :math:`A \ln(t_2/t_1)`.  Fitted block by block; the error is the block standard error.
        """
        k1, k2 = self._index(t1), self._index(t2)
        if not 0 < k1 < k2:
            raise ValueError(f"t1, t2: need 0 < t1 < t2 on the lag grid, got {t1}, {t2}")
        lt = np.log(self.t[k1:k2 + 1])
        lt = lt - lt.mean()
        slopes = (self.blocks[:, k1:k2 + 1] * lt).sum(axis=1) / (lt * lt).sum()
        return float(slopes.mean()), float(slopes.std(ddof=1) / np.sqrt(slopes.size))

    def todict(self) -> dict:
        return {"n_blocks": self.n_blocks, "block_time": self.block_time,
                "t_max": float(self.t[-1]), "dt": float(self.t[1] - self.t[0])}


def green_kubo(series: np.ndarray, dt: float, prefactor: float, t_max: float,
               n_blocks: int = 20, partner: np.ndarray | None = None) -> GreenKubo:
    r"""Green-Kubo integral :math:`\text{prefactor}\int_0^{t_c}\sum_k\langle a_k(0)a_k(t)\rangle dt`.

    Parameters
    ----------
    series : ndarray, shape (n,) or (n, k)
        Current sampled every ``dt``; correlations are summed over the ``k`` columns.
    dt : float
        Sampling interval [time].
    prefactor : float
        E.g. :math:`V/(kT(d-1)(d+2))` for the shear stress components.
    t_max : float
        Largest cutoff time; blocks must be at least 10 times longer.
    n_blocks : int
        Contiguous blocks for the error bars (>= 4).
    partner : ndarray, optional
        A second series of the same shape: the symmetrised cross-correlation instead.
    """
    a = np.asarray(series, dtype=np.float64)
    if not (dt > 0 and np.isfinite(dt)):
        raise ValueError(f"dt: must be > 0, got {dt}")
    if n_blocks < 4:
        raise ValueError(f"n_blocks: must be >= 4, got {n_blocks}")
    nlag = int(round(t_max / dt)) + 1
    nb = a.shape[0] // n_blocks
    if not (t_max > 0 and nb >= 10 * (nlag - 1)):
        raise ValueError(f"t_max: must be in (0, {nb * dt / 10:.4g}] (a tenth of a block of "
                         f"{nb} samples), got {t_max}")
    pb = None if partner is None else np.asarray(partner, dtype=np.float64)
    acfs = np.array([prefactor * autocorrelation(a[b * nb:(b + 1) * nb], nlag,
                                                 None if pb is None else pb[b * nb:(b + 1) * nb])
                     for b in range(n_blocks)])
    ints = running_integral(acfs, dt)
    se = lambda y: y.std(axis=0, ddof=1) / np.sqrt(n_blocks)
    return GreenKubo(dt * np.arange(nlag), acfs.mean(axis=0), se(acfs), ints.mean(axis=0),
                     se(ints), ints, nb * dt)


def shear_components(pressure: np.ndarray) -> np.ndarray:
    """Traceless pressure tensor :math:`Q_{ab}` flattened to shape (ns, d*d) from (ns, d, d)."""
    p = np.asarray(pressure, dtype=np.float64)
    d = p.shape[-1]
    q = p - (np.trace(p, axis1=-2, axis2=-1) / d)[:, None, None] * np.eye(d)
    return q.reshape(p.shape[0], d * d)


def shear_viscosity(pressure: np.ndarray, volume: float, kT: float, dt: float, t_max: float,
                    n_blocks: int = 20, partner: np.ndarray | None = None) -> GreenKubo:
    r"""Green-Kubo shear viscosity (module docstring) from pressure tensors (ns, d, d) every ``dt``.

    With ``partner`` (another tensor series, e.g. the kinetic part :math:`\sum m v_a v_b/V`)
    the same integral of the cross-correlation of the two traceless tensors.
    """
    d = np.asarray(pressure).shape[-1]
    pre = volume / (kT * (d - 1) * (d + 2))
    q2 = None if partner is None else shear_components(partner)
    return green_kubo(shear_components(pressure), dt, pre, t_max, n_blocks, q2)


def bulk_viscosity(pressure: np.ndarray, volume: float, kT: float, dt: float, t_max: float,
                   n_blocks: int = 20) -> GreenKubo:
    r"""Green-Kubo bulk viscosity :math:`\eta_b = (V/kT)\int\langle\delta P(0)\delta P(t)\rangle dt`.

    :math:`\delta P = \mathrm{tr}P/d - \langle \mathrm{tr}P/d\rangle` (mean over the whole series).
    """
    p = np.trace(np.asarray(pressure, dtype=np.float64), axis1=-2, axis2=-1) / np.shape(pressure)[-1]
    return green_kubo(p - p.mean(), dt, volume / kT, t_max, n_blocks)


def thermal_conductivity(heat: np.ndarray, volume: float, kT: float, dt: float, t_max: float,
                         n_blocks: int = 20) -> GreenKubo:
    """Green-Kubo thermal conductivity (module docstring) from the heat current (ns, d) every ``dt``."""
    d = np.asarray(heat).shape[-1]
    return green_kubo(heat, dt, 1.0 / (d * volume * kT * kT), t_max, n_blocks)


@dataclass
class CurrentSeries:
    r"""Pressure tensor and heat current sampled every ``dt`` along an NVE run.

    ``pressure`` (ns, d, d) [eps/sigma^d] and its kinetic part ``kinetic``
    (:math:`\sum m v_a v_b/V`); ``heat`` (ns, d): J, the sum of the terms of
    :func:`heat_current` (extensive); ``kT`` (ns,) with :math:`kT = 2K/(dN)`.
    """

    t: np.ndarray
    pressure: np.ndarray
    kinetic: np.ndarray
    heat: np.ndarray
    kT: np.ndarray
    n: int
    volume: float
    dt: float

    @property
    def dim(self) -> int:
        return int(self.pressure.shape[-1])

    @property
    def temperature(self) -> float:
        return float(self.kT.mean())

    def viscosity(self, t_max: float, n_blocks: int = 20) -> GreenKubo:
        """:func:`shear_viscosity` of this run at its mean ``kT``."""
        return shear_viscosity(self.pressure, self.volume, self.temperature, self.dt, t_max, n_blocks)

    def viscosity_kinetic_cross(self, t_max: float, n_blocks: int = 20) -> GreenKubo:
        """Cross integral of the stress with its kinetic part: the share of eta carried by
        the momentum flux of the atoms' own motion (kinetic-kinetic plus kinetic-virial)."""
        return shear_viscosity(self.pressure, self.volume, self.temperature, self.dt, t_max,
                               n_blocks, self.kinetic)

    def conductivity(self, t_max: float, n_blocks: int = 20) -> GreenKubo:
        """:func:`thermal_conductivity` of this run (total current) at its mean ``kT``."""
        return thermal_conductivity(self.heat, self.volume, self.temperature, self.dt, t_max,
                                    n_blocks)

    def bulk_viscosity(self, t_max: float, n_blocks: int = 20) -> GreenKubo:
        """:func:`bulk_viscosity` of this run at its mean ``kT``."""
        return bulk_viscosity(self.pressure, self.volume, self.temperature, self.dt, t_max, n_blocks)

    def head(self, m: int) -> "CurrentSeries":
        """The first ``m`` samples (for the run-length dependence)."""
        return CurrentSeries(self.t[:m], self.pressure[:m], self.kinetic[:m], self.heat[:m],
                             self.kT[:m], self.n, self.volume, self.dt)

    @staticmethod
    def concatenate(parts: list["CurrentSeries"]) -> "CurrentSeries":
        p0 = parts[0]
        cat = lambda name: np.concatenate([getattr(p, name) for p in parts])
        return CurrentSeries(cat("t"), cat("pressure"), cat("kinetic"), cat("heat"), cat("kT"), p0.n,
                             p0.volume, p0.dt)


def sample_currents(sim, nsamples: int, sample_every: int = 5, progress: bool = False,
                    desc: str = "currents", resume: dict | None = None, at_boundary=None) -> CurrentSeries:
    """Run ``sim`` for ``nsamples * sample_every`` steps, sampling P and J every ``sample_every``.

    ``sim`` is an :class:`md.Simulation` (NVE for Green-Kubo).  It advances in calls
    of ``sample_every`` steps; after each the pressure tensor comes from the run's
    trajectory and :math:`\\mathbf J` from :func:`heat_current` on the new state.

    ``at_boundary`` (:data:`hybrid.core.resumable.Boundary`) is offered the run's state
    after every sample: the simulation's (:meth:`md.Simulation.get_state`) and the samples
    so far; ``resume`` continues from it, into a fresh ``sim`` set up the same way, bit
    for bit (each sample is a call of :meth:`md.Simulation.run`, which rebuilds the list).
    """
    from hybrid.core.progress import progress_bar

    if nsamples < 1:
        raise ValueError(f"nsamples: must be >= 1, got {nsamples}")
    if sample_every < 1:
        raise ValueError(f"sample_every: must be >= 1, got {sample_every}")
    st, pot = sim.state, sim.potential
    d = st.dim
    series = {"t": np.empty(nsamples), "pressure": np.empty((nsamples, d, d)),
              "kinetic": np.empty((nsamples, d, d)), "heat": np.empty((nsamples, d)), "kT": np.empty(nsamples)}
    done = 0
    if resume is not None:
        sim.set_state(resume["sim"])
        done = int(resume["samples"])
        for name, a in series.items():
            a[:done] = resume[name]
    if st.step % sample_every:
        raise ValueError(f"sample_every: must divide the state's step {st.step}, got {sample_every}")
    t, pressure, kinetic, heat, kT = (series[k] for k in ("t", "pressure", "kinetic", "heat", "kT"))
    lengths = np.asarray(st.box.lengths, dtype=np.float64)

    def capture():
        return {"sim": sim.get_state(), "samples": k + 1, **{name: a[:k + 1].copy() for name, a in series.items()}}

    with progress_bar(nsamples, desc, "sample", progress, leave=False, initial=done) as bar:
        for k in range(done, nsamples):
            tr = sim.run(sample_every, sample_every=sample_every, segment=sample_every)
            t[k] = tr.t[-1]
            pressure[k] = tr.pressure_tensor[-1]
            kinetic[k] = tr.Kin[-1] / st.box.volume
            kT[k] = tr.kT[-1]
            heat[k] = heat_current(pot.kind, pot.params, pot.r_cut, st.x, st.v, st.m, lengths,
                                   st.box.periodic).sum(axis=0)
            bar.update(1)
            if at_boundary is not None:
                at_boundary(capture, st.step)
    return CurrentSeries(t, pressure, kinetic, heat, kT, st.n, st.box.volume,
                         sample_every * sim.integrator.dt)


def nve_from_isokinetic(state, potential, dt: float, equil: int, sample_every: int = 10):
    """Equilibrate ``state`` isokinetically, then give it the isokinetic mean energy.

    Runs ``equil`` Gaussian-isokinetic steps, averages :math:`E/N` over the second
    half, then rescales the velocities so that :math:`K + U = N\\langle E/N\\rangle`:
    the NVE run that follows samples the microcanonical ensemble at the canonical
    mean energy, whose temperature is the isokinetic ``kT`` to O(1/N).  Returns the
    equilibrated :class:`md.MDState` (a new object, clock reset to step 0) and the mean ``E/N``.
    """
    from .integrators import GaussianIsokinetic
    from .simulation import Simulation

    if equil < 2 * sample_every:
        raise ValueError(f"equil: must be >= {2 * sample_every}, got {equil}")
    st = state.copy()
    sim = Simulation(st, potential, GaussianIsokinetic(dt))
    tr = sim.run(equil, sample_every=sample_every, segment=sample_every * (1000 // sample_every))
    e_mean = float(tr.E[tr.E.size // 2:].mean())
    u = sim.compute()[0]
    k_new = st.n * e_mean - u
    if not k_new > 0:
        raise ValueError(f"equil: mean energy {e_mean:.4g} leaves no kinetic energy; equilibrate longer")
    st.v = st.v * np.sqrt(k_new / st.kinetic_energy())
    st.step, st.t = 0, 0.0
    return st, e_mean
