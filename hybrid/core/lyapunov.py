r"""Full Lyapunov spectra of an ODE system :math:`\dot y = F(t, y)` by repeated orthonormalisation.

A reference trajectory :math:`y(t)` is followed together with ``n`` companions
that sample the linearised flow around it, each one a direction
:math:`\delta_k` in the ``dim``-dimensional state space:

* ``method="satellite"`` (the scheme of Hoover and Posch [3]): ``n`` satellite
  trajectories :math:`y + \delta_k` that obey the full nonlinear equations;
  their offsets are small (length ``offset``) so that they sample the linear
  flow.
* ``method="tangent"``: ``n`` tangent vectors that obey the linearised equations
  :math:`\dot\delta = J(y)\,\delta`, given by a Jacobian-vector product ``jvp``.

Reference and companions are advanced together as one stacked array of shape
``(n + 1, dim)`` by the classic RK4 step :func:`hybrid.core.rk4.rk4_step` (so
one call of ``rhs`` evaluates all of them).  Every ``renorm_every`` steps
(interval :math:`\tau`) the offsets are orthonormalised by Gram-Schmidt
(:func:`gram_schmidt`; the QR factorisation :math:`[\delta_1 \dots \delta_n] = Q R`
with :math:`R_{kk} > 0`), and reset to length ``offset`` along the columns of Q.  The
exponents are the time averages of the logarithmic growth factors [1, 2]:

.. math::
    \lambda_k = \lim_{T\to\infty} \frac{1}{T}\sum_{\text{intervals}} \ln\frac{R_{kk}}{\delta_0},
    \qquad \lambda_1 \ge \lambda_2 \ge \dots \ge \lambda_n .

The sum :math:`\sum_{k\le n}\lambda_k` is the growth rate of an n-volume; for
``n = dim`` it is the time average of the phase-space divergence
:math:`\nabla\cdot F` (Liouville), zero for Hamiltonian flows, which in addition
pair their exponents, :math:`\lambda_k + \lambda_{\dim+1-k} = 0`.

Errors: the per-interval ("local") exponents
:math:`\ln(R_{kk}/\delta_0)/\tau` form a correlated time series whose mean is
:math:`\lambda_k`; its standard error comes from block averages
(:func:`hybrid.core.stats.block_average`).  Pair sums and the total are
averaged as series of their own, so their errors include the correlations
between exponents.

Removing known exponents (``project``, :func:`quotient_projection`)
------------------------------------------------------------------
Constants of the motion :math:`C_a` and continuous symmetries give exponents
that vanish, but their perturbations grow linearly (a changed energy shifts the
phase at a constant rate), so a run of length T measures them as
:math:`\sim\ln T/T`, of the order of the smallest non-zero exponents.  Both are
removed exactly.  The tangent space :math:`K = \ker dC` of a level set of all
the :math:`C_a` is invariant under the linearised flow, and the flow induced on
the quotient :math:`\mathbb R^{\dim}/K` is the identity (:math:`dC\cdot\delta`
is conserved), so the spectrum is the restriction to K plus c exact zeros.
Inside K, directions that the linearised flow carries into the same
directions at the new state (the flow direction :math:`F(y)`, a translation of
every particle) span an invariant subspace whose b exponents vanish (bounded
vectors), and the rest of the spectrum is that of
the quotient of K by them.  Projecting the offsets onto K and orthogonally to
the invariant directions before every orthonormalisation (what Gram-Schmidt
would do with those directions placed first) measures exactly the ``dim - c - b``
remaining exponents, without the zeros among them.

Choosing the satellite offset (:func:`offset_scan`)
---------------------------------------------------
A satellite's offset :math:`\delta_0` must be small enough that the flow between
renormalisations is linear (the nonlinear error grows like :math:`\delta_0`
times the growth :math:`e^{\lambda_1\tau}`), and large enough that the
difference :math:`(y + \delta) - y` is not lost to round-off (relative error
about :math:`\epsilon_{\rm mach}|y|/\delta_0` per step).  The rule used here:
compute the spectrum over the same reference trajectory for offsets spaced by a
constant factor, find the longest run of consecutive offsets whose spectra
agree to ``rtol`` times the largest exponent (the window in which the result
does not depend on the offset), and take its geometric middle.  Because every
run follows the bitwise identical reference trajectory from the same initial
frame, the differences between offsets are systematic, not statistical, and a
short run is enough.

References
----------
1. G. Benettin, L. Galgani, A. Giorgilli and J.-M. Strelcyn, Meccanica 15, 9
   and 21 (1980), doi:10.1007/BF02128236
2. I. Shimada and T. Nagashima, Prog. Theor. Phys. 61, 1605 (1979),
   doi:10.1143/PTP.61.1605
3. H. A. Posch and W. G. Hoover, Phys. Rev. A 38, 473 (1988),
   doi:10.1103/PhysRevA.38.473; Phys. Rev. A 39, 2175 (1989),
   doi:10.1103/PhysRevA.39.2175
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np
from numba import njit

from .checks import at_least, integer_in, one_of, positive, require
from .resumable import Boundary
from .rk4 import rk4_step
from .stats import Estimate, block_average

METHODS = ("satellite", "tangent")

Rhs = Callable[[float, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class LyapunovParams:
    """Run parameters of :func:`lyapunov_spectrum` (time in the units of the ODE).

    Parameters
    ----------
    dt : float
        RK4 time step.
    steps : int
        Measured steps, a multiple of ``renorm_every`` giving at least
        ``min_blocks`` intervals.
    renorm_every : int
        Steps between orthonormalisations (interval :math:`\\tau` = renorm_every * dt).
    transient : int
        Steps (a multiple of ``renorm_every``) run and orthonormalised before
        measuring, so that the frame relaxes onto the Lyapunov directions.
    n_exponents : int
        Number of exponents (companions); 0 means the full spectrum (``dim``).
    offset : float
        Satellite offset length :math:`\\delta_0` (``method="satellite"``).
    method : str
        ``"satellite"`` or ``"tangent"`` (needs ``jvp``).
    seed : int
        Seed of the random initial orthonormal frame.
    min_blocks : int
        Fewest blocks for a block-averaged error bar.
    """

    dt: float
    steps: int
    renorm_every: int = 1
    transient: int = 0
    n_exponents: int = 0
    offset: float = 1e-7
    method: str = "satellite"
    seed: int = 0
    min_blocks: int = 16

    def __post_init__(self):
        positive("dt", self.dt)
        integer_in("renorm_every", self.renorm_every, 1)
        r = self.renorm_every
        at_least("min_blocks", self.min_blocks, 2)
        require("steps", self.steps >= self.min_blocks * r and self.steps % r == 0,
                f"a multiple of renorm_every = {r} and >= {self.min_blocks * r} ({self.min_blocks} intervals)",
                self.steps)
        require("transient", self.transient >= 0 and self.transient % r == 0,
                f"a multiple of renorm_every = {r} and >= 0", self.transient)
        at_least("n_exponents", self.n_exponents, 0, " (0 = all)")
        positive("offset", self.offset)
        one_of("method", self.method, METHODS)
        at_least("seed", self.seed, 0)

    @property
    def tau(self) -> float:
        """Time between orthonormalisations."""
        return self.renorm_every * self.dt

    def todict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True, eq=False)
class Spectrum:
    """Result of :func:`lyapunov_spectrum`.

    Attributes
    ----------
    exponents, errors : ndarray, shape (n,)
        :math:`\\lambda_k` (descending by construction of Gram-Schmidt, up to
        noise) and their block-averaged standard errors.
    converged : ndarray of bool, shape (n,)
        Whether each error bar reached its blocking plateau.
    t : ndarray, shape (m,)
        Time at the end of each measured interval, from the start of measurement.
    local : ndarray, shape (m, n)
        Per-interval exponents :math:`\\ln(R_{kk}/\\delta_0)/\\tau`.
    divergence : ndarray, shape (m,) or None
        Interval averages (trapezoid rule) of :math:`\\nabla\\cdot F` along the
        reference trajectory, when a divergence function was given.
    observations : ndarray, shape (m, k) or None
        ``observe(t, y)`` of the reference state at the end of each interval.
    dim : int
        State-space dimension.
    params : LyapunovParams
    y_start, y_final : ndarray, shape (dim,)
        Reference state at the start of measurement (after the transient) and
        at the end of the run (to continue it).
    """

    exponents: np.ndarray
    errors: np.ndarray
    converged: np.ndarray
    t: np.ndarray
    local: np.ndarray
    divergence: np.ndarray | None
    observations: np.ndarray | None
    dim: int
    params: LyapunovParams
    y_start: np.ndarray
    y_final: np.ndarray

    @property
    def n(self) -> int:
        return int(self.exponents.size)

    @property
    def running(self) -> np.ndarray:
        """Running estimates :math:`\\lambda_k(t)`, the cumulative means of ``local``, shape (m, n)."""
        return np.cumsum(self.local, axis=0) / np.arange(1, self.t.size + 1)[:, None]

    def _estimate(self, series: np.ndarray) -> Estimate:
        return block_average(series, self.params.min_blocks)

    def pair_sums(self) -> tuple[np.ndarray, np.ndarray]:
        """:math:`\\lambda_k + \\lambda_{\\dim+1-k}` for ``k = 1..dim/2`` and their errors (full spectrum only)."""
        if self.n != self.dim:
            raise ValueError(f"pair sums: need the full spectrum of {self.dim} exponents, got {self.n}")
        h = self.dim // 2
        est = [self._estimate(self.local[:, k] + self.local[:, self.dim - 1 - k]) for k in range(h)]
        return np.array([e.mean for e in est]), np.array([e.err for e in est])

    def total(self) -> Estimate:
        """:math:`\\sum_k \\lambda_k` with its error (the n-volume growth rate)."""
        return self._estimate(self.local.sum(axis=1))

    def contraction(self) -> Estimate | None:
        """Time average of :math:`\\nabla\\cdot F` along the reference trajectory (None if not recorded)."""
        return None if self.divergence is None else self._estimate(self.divergence)

    def drift(self) -> np.ndarray:
        """z-score of the difference between the first- and second-half estimates of each exponent.

        Values beyond about 3 mean the running estimate is still moving.
        """
        m = self.t.size // 2
        a = [self._estimate_or_nan(self.local[:m, k]) for k in range(self.n)]
        b = [self._estimate_or_nan(self.local[m:, k]) for k in range(self.n)]
        return np.array([abs(x.mean - y.mean) / max(np.hypot(x.err, y.err), 1e-300)
                         for x, y in zip(a, b)])

    def _estimate_or_nan(self, series: np.ndarray) -> Estimate:
        if series.size < self.params.min_blocks:
            return Estimate(float(series.mean()), np.nan, series.size, False)
        return self._estimate(series)

    def near_zero(self) -> tuple[np.ndarray, float]:
        r"""Indices (0-based) of the near-zero exponents, and the gap ratio that separates them.

        Exponents that belong to conserved quantities and continuous symmetries
        vanish, but their perturbations grow linearly, not exponentially, so a
        run of length T measures them as up to about
        :math:`b = \ln(1 + |\lambda_1| T)/T` (linear growth at a rate of at most
        :math:`|\lambda_1|`).  Values below this floor are indistinguishable from
        zero.  Sorting :math:`a_{(1)} \le a_{(2)} \le \dots` of
        :math:`a = \max(|\lambda|, b)`, the zero set is the ``k <= n/2``
        smallest, with ``k`` at the largest ratio :math:`a_{(k+1)}/a_{(k)}`; a
        ratio near 1 means the run does not separate the zero set from the small
        non-zero exponents.
        """
        floor = np.log1p(abs(self.exponents[0]) * self.t[-1]) / self.t[-1]
        order = np.argsort(np.abs(self.exponents))
        a = np.maximum(np.abs(self.exponents[order]), floor)
        half = max(self.n // 2, 1)
        ratio = a[1:half + 1] / a[:half]
        k = int(np.argmax(ratio)) + 1
        return np.sort(order[:k]), float(ratio[k - 1])

    def report(self, expected_total: float | None = None) -> str:
        """A plain-text convergence report: exponents, pair sums, total, near-zero set, drift."""
        p = self.params
        lines = [f"Lyapunov spectrum: {self.n} of {self.dim} exponents, method {p.method}"
                 + (f" (offset {p.offset:.1e})" if p.method == "satellite" else "")
                 + f", dt {p.dt:g}, tau {p.tau:g}, T {self.t[-1]:g} ({self.t.size} intervals)"]
        drift = self.drift()
        lines.append(f"{'k':>4s} {'lambda_k':>12s} {'err':>9s} {'plateau':>8s} {'drift z':>8s}")
        for k in range(self.n):
            lines.append(f"{k + 1:4d} {self.exponents[k]:12.5f} {self.errors[k]:9.5f} "
                         f"{'yes' if self.converged[k] else 'no':>8s} {drift[k]:8.2f}")
        if self.n == self.dim:
            s, e = self.pair_sums()
            worst = int(np.argmax(np.abs(s) / np.maximum(e, 1e-300)))
            lines.append(f"pair sums lambda_k + lambda_(dim+1-k): mean {s.mean():+.5f}, "
                         f"max |sum| {np.abs(s).max():.5f}, worst z = {abs(s[worst]) / max(e[worst], 1e-300):.2f} "
                         f"(k = {worst + 1})")
        tot = self.total()
        line = f"sum of exponents: {tot:.6f}"
        c = self.contraction()
        if c is not None:
            line += f"; time-averaged divergence: {c:.6f}"
        if expected_total is not None:
            line += f"; expected {expected_total:g}"
        lines.append(line)
        if self.n > 1:
            nz, gap = self.near_zero()
            lines.append(f"near-zero exponents: {nz.size} at k = {(nz + 1).tolist()}, max |lambda| "
                         f"{np.abs(self.exponents[nz]).max():.4f}, next |lambda| larger by x{gap:.1f}")
        lines.append(f"largest exponent: {self.exponents[0]:.5f} +/- {self.errors[0]:.5f}")
        bad = int(np.sum(~self.converged))
        lines.append(f"convergence: {self.n - bad} of {self.n} error bars on their plateau; "
                     f"{int(np.sum(drift > 3))} exponents with first/second-half drift z > 3")
        return "\n".join(lines)

    def todict(self) -> dict:
        out = {"exponents": self.exponents.tolist(), "errors": self.errors.tolist(),
               "dim": self.dim, "T": float(self.t[-1]), "params": self.params.todict()}
        tot = self.total()
        out["total"], out["total_err"] = tot.mean, tot.err
        if self.n == self.dim:
            s, e = self.pair_sums()
            out["pair_sums"], out["pair_sum_errors"] = s.tolist(), e.tolist()
        return out


def random_frame(n: int, dim: int, seed: int) -> np.ndarray:
    """``n`` random orthonormal row vectors in ``dim`` dimensions, shape (n, dim), from ``seed``."""
    return orthonormalise(np.random.default_rng(seed).standard_normal((n, dim)))[0]


@njit(cache=True, fastmath={"reassoc", "contract"})
def gram_schmidt(d):
    """Modified Gram-Schmidt with one reorthogonalisation pass of the rows of ``d`` (n, dim).

    Returns the orthonormal rows and the norms :math:`R_{kk}` of each row's
    component orthogonal to the rows before it.  The second pass ("twice is
    enough") keeps the rows orthogonal to round-off even when the norms span
    many decades.  Compiled loops rather than LAPACK: no threads, so the
    result is bitwise reproducible whatever the BLAS threading (LAPACK's QR
    with OpenBLAS threads on a loaded machine was 100x slower).  The dot
    products may be reassociated (SIMD); NaN and inf checks stay valid.
    """
    n, dim = d.shape
    q = d.copy()
    r = np.zeros(n)
    for k in range(n):
        for _ in range(2):
            for j in range(k):
                c = 0.0
                for a in range(dim):
                    c += q[k, a] * q[j, a]
                for a in range(dim):
                    q[k, a] -= c * q[j, a]
        nrm = 0.0
        for a in range(dim):
            nrm += q[k, a] * q[k, a]
        nrm = np.sqrt(nrm)
        r[k] = nrm
        if nrm == 0.0 or not np.isfinite(nrm):
            return q, r  # degenerate: the caller stops
        for a in range(dim):
            q[k, a] /= nrm
    return q, r


def orthonormalise(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gram-Schmidt of the rows of ``d`` (n, dim): orthonormal rows and the positive norms ``R_kk``."""
    return gram_schmidt(np.ascontiguousarray(d, dtype=np.float64))


class LyapunovRun:
    """The loop of :func:`lyapunov_spectrum`, one orthonormalisation interval at a time.

    Its complete state (:meth:`get_state`) is the stacked reference and companions, the
    time, the intervals done, the measured local exponents, divergences and
    observations, and the reference state at the start of measurement; :meth:`set_state`
    puts it into a fresh run built with the same arguments, which then continues bit
    for bit as the uninterrupted run (the dynamics is deterministic and the random
    initial frame is drawn only at construction).  Arguments as for
    :func:`lyapunov_spectrum`.
    """

    def __init__(self, rhs: Rhs, y0: np.ndarray, params: LyapunovParams, *,
                 jvp: Callable[[float, np.ndarray, np.ndarray], np.ndarray] | None = None,
                 divergence: Callable[[float, np.ndarray], float] | None = None,
                 observe: Callable[[float, np.ndarray], np.ndarray] | None = None,
                 project: Callable[[float, np.ndarray, np.ndarray], np.ndarray] | None = None,
                 t0: float = 0.0):
        p = params
        y0 = np.asarray(y0, dtype=np.float64)
        if y0.ndim != 1:
            raise ValueError(f"y0: must be a flat state vector, got shape {y0.shape}")
        dim = y0.size
        n = p.n_exponents or dim
        if n > dim:
            raise ValueError(f"n_exponents: must be <= dim = {dim}, got {n}")
        self.satellite = p.method == "satellite"
        if not self.satellite and jvp is None:
            raise ValueError("jvp: method 'tangent' needs a Jacobian-vector product")
        if self.satellite:
            self.scale = p.offset
            self.step_rhs = rhs
        else:
            self.scale = 1.0

            def step_rhs(t, z):
                return np.concatenate([rhs(t, z[:1]), jvp(t, z[0], z[1:])])

            self.step_rhs = step_rhs
        self.params, self.dim, self.n = p, dim, n
        self.divergence, self.observe, self.project = divergence, observe, project
        z = np.empty((n + 1, dim))
        z[0] = y0
        frame = random_frame(n, dim, p.seed)
        if project is not None:
            frame = orthonormalise(project(t0, y0, frame))[0]
        z[1:] = y0 + self.scale * frame if self.satellite else frame
        self.z, self.t, self.interval = z, t0, 0
        self.m_transient = p.transient // p.renorm_every
        self.m = p.steps // p.renorm_every
        self.local = np.empty((self.m, n))
        self.div = np.empty(self.m) if divergence is not None else None
        self.obs = None
        self.y_start = None

    @property
    def intervals(self) -> int:
        """Intervals of the whole run, transient included."""
        return self.m_transient + self.m

    @property
    def done(self) -> bool:
        return self.interval >= self.intervals

    @property
    def steps_done(self) -> int:
        return self.interval * self.params.renorm_every

    def advance(self) -> None:
        """One interval: ``renorm_every`` RK4 steps, then Gram-Schmidt and the records."""
        p, z, t, h = self.params, self.z, self.t, self.params.dt
        k = self.interval - self.m_transient
        if k == 0:
            self.y_start = z[0].copy()
        dsum = 0.0
        for _ in range(p.renorm_every):
            if self.div is not None:
                dsum += 0.5 * self.divergence(t, z[0])
            z = rk4_step(self.step_rhs, t, z, h)
            t += h
            if self.div is not None:
                dsum += 0.5 * self.divergence(t, z[0])
        d = z[1:] - z[0] if self.satellite else z[1:]
        if self.project is not None:
            d = self.project(t, z[0], d)
        frame, norms = orthonormalise(d)
        if not np.all(np.isfinite(norms)) or np.any(norms == 0):
            raise FloatingPointError(f"lyapunov: offsets degenerate or not finite at t = {t:g} "
                                     "(time step too large or offset out of range)")
        z[1:] = z[0] + self.scale * frame if self.satellite else frame
        if k >= 0:
            self.local[k] = np.log(norms / self.scale) / p.tau
            if self.div is not None:
                self.div[k] = dsum / p.renorm_every
            if self.observe is not None:
                o = np.atleast_1d(np.asarray(self.observe(t, z[0]), dtype=np.float64))
                if self.obs is None:
                    self.obs = np.empty((self.m, o.size))
                self.obs[k] = o
        self.z, self.t = z, t
        self.interval += 1

    def get_state(self) -> dict:
        """The complete state (copies): see the class docstring."""
        k = max(self.interval - self.m_transient, 0)
        out = {"z": self.z.copy(), "t": self.t, "interval": self.interval, "local": self.local[:k].copy()}
        if self.div is not None:
            out["divergence"] = self.div[:k].copy()
        if self.obs is not None:
            out["observations"] = self.obs[:k].copy()
        if self.y_start is not None:
            out["y_start"] = self.y_start.copy()
        return out

    def set_state(self, state: dict) -> None:
        """Continue from :meth:`get_state` of a run with the same arguments."""
        z = np.asarray(state["z"], dtype=np.float64)
        if z.shape != self.z.shape:
            raise ValueError(f"state: companions of shape {z.shape}, this run has {self.z.shape}")
        self.z, self.t, self.interval = z.copy(), float(state["t"]), int(state["interval"])
        k = max(self.interval - self.m_transient, 0)
        self.local[:k] = state["local"]
        if self.div is not None:
            self.div[:k] = state["divergence"]
        if "observations" in state:
            obs = np.asarray(state["observations"], dtype=np.float64)
            self.obs = np.empty((self.m, obs.shape[1]))
            self.obs[:k] = obs
        self.y_start = np.array(state["y_start"], dtype=np.float64) if "y_start" in state else None

    def run(self, progress: bool = False, desc: str = "lyapunov", at_boundary: Boundary | None = None) -> None:
        """Advance to the end, offering the state to ``at_boundary`` after every interval."""
        from .progress import progress_bar

        p = self.params
        with progress_bar(p.transient + p.steps, desc, "step", progress, leave=False,
                          initial=self.steps_done) as bar:
            while not self.done:
                self.advance()
                bar.update(p.renorm_every)
                if at_boundary is not None:
                    at_boundary(self.get_state, self.steps_done)

    def spectrum(self) -> Spectrum:
        """The result of the finished run."""
        if not self.done:
            raise RuntimeError(f"spectrum: the run has done {self.interval} of {self.intervals} intervals")
        p = self.params
        est = [block_average(self.local[:, j], p.min_blocks) for j in range(self.n)]
        return Spectrum(np.array([e.mean for e in est]), np.array([e.err for e in est]),
                        np.array([e.converged for e in est]), p.tau * np.arange(1, self.m + 1), self.local,
                        self.div, self.obs, self.dim, p, self.y_start, self.z[0].copy())


def lyapunov_spectrum(rhs: Rhs, y0: np.ndarray, params: LyapunovParams, *,
                      jvp: Callable[[float, np.ndarray, np.ndarray], np.ndarray] | None = None,
                      divergence: Callable[[float, np.ndarray], float] | None = None,
                      observe: Callable[[float, np.ndarray], np.ndarray] | None = None,
                      project: Callable[[float, np.ndarray, np.ndarray], np.ndarray] | None = None,
                      t0: float = 0.0, progress: bool = False, desc: str = "lyapunov",
                      resume: dict | None = None, at_boundary: Boundary | None = None) -> Spectrum:
    """Lyapunov spectrum of :math:`\\dot y = F(t, y)` from ``y0`` (see the module docstring).

    Parameters
    ----------
    rhs : callable
        ``rhs(t, Y)`` for a stack of states ``Y`` of shape (k, dim), returning
        :math:`F` row by row, same shape.  Rows must not interact (each row's
        derivative depends on that row only).
    y0 : ndarray, shape (dim,)
        Initial reference state.
    params : LyapunovParams
    jvp : callable, optional
        ``jvp(t, y, V)``: the Jacobian of F at ``y`` applied to the rows of
        ``V`` (n, dim); required for ``method="tangent"``.
    divergence : callable, optional
        ``divergence(t, y)`` = :math:`\\nabla\\cdot F`, recorded along the reference.
    observe : callable, optional
        ``observe(t, y) -> 1-d array`` recorded at the end of every interval.
    project : callable, optional
        ``project(t, y, D)``: a linear projection of the offsets (rows of ``D``)
        applied to the initial frame and before every orthonormalisation, e.g.
        :func:`quotient_projection`: the exponents are then those of the flow on
        the projected subspace (module docstring, "Removing known exponents").
    t0 : float
        Initial time.
    progress : bool
        Show a progress bar (:func:`hybrid.core.progress.progress_bar`).
    resume : dict, optional
        :meth:`LyapunovRun.get_state` of an interrupted run with the same arguments.
    at_boundary : Boundary, optional
        Offered the run's state after every interval (:data:`hybrid.core.resumable.Boundary`).

    Returns
    -------
    Spectrum
    """
    run = LyapunovRun(rhs, y0, params, jvp=jvp, divergence=divergence, observe=observe, project=project,
                      t0=t0)
    if resume is not None:
        run.set_state(resume)
    run.run(progress, desc, at_boundary)
    return run.spectrum()


def quotient_projection(gradients: np.ndarray, invariant: np.ndarray | None = None,
                        offsets: np.ndarray | None = None) -> np.ndarray:
    r"""Project the rows of ``offsets`` onto :math:`K = \ker dC` and orthogonally to ``invariant``.

    ``gradients`` (c, dim): the gradients :math:`\nabla C_a(y)` of constants of
    the motion; ``invariant`` (b, dim): tangent directions inside :math:`K`
    that the linearised flow carries into the same directions at the new state (the flow direction
    :math:`F(y)`, symmetry generators).  With :math:`Q_g` and :math:`Q_b`
    orthonormal bases of the two sets, the projection is
    :math:`P = (I - Q_b^T Q_b)(I - Q_g^T Q_g)`.  Without ``offsets`` returns
    the matrix :math:`P` (dim, dim).  See the module docstring, "Removing known
    exponents".
    """
    g = np.atleast_2d(np.asarray(gradients, dtype=np.float64))
    d = np.eye(g.shape[1]) if offsets is None else np.array(offsets, dtype=np.float64, ndmin=2)
    qg = orthonormalise(g)[0]
    d = d - (d @ qg.T) @ qg
    if invariant is not None:
        b = np.atleast_2d(np.asarray(invariant, dtype=np.float64))
        qb = orthonormalise(b - (b @ qg.T) @ qg)[0]
        d = d - (d @ qb.T) @ qb
    return d


@dataclass(frozen=True, eq=False)
class OffsetScan:
    """Result of :func:`offset_scan`.

    Attributes
    ----------
    offsets : ndarray, shape (k,)
        Offsets tried, ascending.
    spectra : ndarray, shape (k, n)
        Spectrum measured with each offset over the same reference trajectory.
    deltas : ndarray, shape (k - 1,)
        ``max_i |lambda_i(offset_j+1) - lambda_i(offset_j)|``.
    tol : float
        Agreement required inside the window (rtol times the largest |exponent|).
    window : tuple of float
        Smallest and largest offset of the longest run with ``deltas <= tol``.
    chosen : float
        Geometric middle of the window.
    """

    offsets: np.ndarray
    spectra: np.ndarray
    deltas: np.ndarray
    tol: float
    window: tuple[float, float]
    chosen: float

    def report(self) -> str:
        lines = [f"{'offset':>10s} {'lambda_1':>12s} {'lambda_n':>12s} {'max change to next':>20s}"]
        for j, d in enumerate(self.offsets):
            nxt = f"{self.deltas[j]:20.3e}" if j < self.deltas.size else ""
            lines.append(f"{d:10.1e} {self.spectra[j, 0]:12.6f} {self.spectra[j, -1]:12.6f} {nxt}")
        lines.append(f"offset-independent window (changes <= {self.tol:.2e}): "
                     f"[{self.window[0]:.1e}, {self.window[1]:.1e}]; chosen offset {self.chosen:.1e}")
        return "\n".join(lines)


def offset_scan(rhs: Rhs, y0: np.ndarray, params: LyapunovParams, offsets=None, rtol: float = 1e-3,
                progress: bool = False, resume: dict | None = None,
                at_boundary: Boundary | None = None) -> OffsetScan:
    """Measure the spectrum for a range of satellite offsets and choose one (module docstring).

    Parameters
    ----------
    rhs, y0, params
        As for :func:`lyapunov_spectrum`; ``params.offset`` and ``method`` are replaced.
    offsets : array_like, optional
        Offsets to try, ascending with a constant ratio; default ``10**-13 .. 10**-1``.
    rtol : float
        Window tolerance relative to the largest |exponent| found.
    resume, at_boundary
        The scan's state, offered after every interval (:data:`hybrid.core.resumable.Boundary`): the spectra
        of the offsets done (``spectra``, one row each) and the run of the next one
        (``run``, :meth:`LyapunovRun.get_state`); ``resume`` continues from it.
    """
    from dataclasses import replace

    offs = np.asarray(np.logspace(-13, -1, 13) if offsets is None else offsets, dtype=np.float64)
    if offs.ndim != 1 or offs.size < 3 or np.any(np.diff(offs) <= 0) or offs[0] <= 0:
        raise ValueError("offsets: must be at least 3 increasing positive values")
    if not (rtol > 0):
        raise ValueError(f"rtol: must be > 0, got {rtol}")
    n = params.n_exponents or np.size(y0)
    spectra = [] if resume is None else list(np.asarray(resume["spectra"], dtype=np.float64).reshape(-1, n))
    inner = None if resume is None else resume.get("run")
    per_offset = params.transient + params.steps
    for d in offs[len(spectra):]:
        hook = None
        if at_boundary is not None:
            def hook(capture, step, j=len(spectra)):
                at_boundary(lambda: {"spectra": np.array(spectra).reshape(j, n), "run": capture()},
                            j * per_offset + step)
        try:
            spectra.append(lyapunov_spectrum(rhs, y0, replace(params, offset=float(d), method="satellite"),
                                             progress=progress, desc=f"offset {d:.0e}", resume=inner,
                                             at_boundary=hook).exponents)
        except FloatingPointError:  # offsets lost to round-off or blown up: outside any window
            spectra.append(np.full(n, np.nan))
        inner = None
        if at_boundary is not None:  # the offset done, its run not needed any more
            at_boundary(lambda j=len(spectra): {"spectra": np.array(spectra).reshape(j, n)},
                        len(spectra) * per_offset)
    spectra = np.array(spectra)
    deltas = np.abs(np.diff(spectra, axis=0)).max(axis=1)
    tol = rtol * np.nanmax(np.abs(np.nanmedian(spectra, axis=0)))
    ok = deltas <= tol  # NaN compares False
    best, start = (0, 0), None
    for j in range(ok.size + 1):
        if j < ok.size and ok[j]:
            start = j if start is None else start
        elif start is not None:
            if j - start > best[1] - best[0]:
                best = (start, j)
            start = None
    if best == (0, 0):
        raise ValueError(f"offsets: no two neighbouring offsets agree to {tol:.2e}; widen the range "
                         "or check the time step")
    lo, hi = offs[best[0]], offs[best[1]]
    return OffsetScan(offs, spectra, deltas, float(tol), (float(lo), float(hi)), float(np.sqrt(lo * hi)))
