r"""Reflection of a compression pulse at the MD/SPH band: paired runs and projection on the incident wave.

A channel with a tall SPH zone above an MD zone with a specular floor is equilibrated at
rho = kT = 1.  A single compression hump of length :math:`\lambda` moving down is then laid
into the SPH fluid (:func:`launch`):

.. math::
    \frac{\delta\rho}{\rho} = A\sin^2\!\Big(\pi\frac{y - y_0}{\lambda}\Big),\quad
    u_y = -c\,\frac{\delta\rho}{\rho},\quad \delta e = \frac{P}{\rho^2}\,\delta\rho\quad
    (y_0 \le y \le y_0 + \lambda),

by displacing the fluid rows by :math:`\xi(y) = -\int\delta\rho/\rho\,dy`.  Row by row
(the particles of one initial lattice row, averaged over x) the down- and up-running
Riemann amplitudes are :math:`D = \tfrac12(\delta P/\rho c - u_y)` and
:math:`U = \tfrac12(\delta P/\rho c + u_y)` (:func:`riemann_rows`).

**Paired runs.**  Each seed's equilibrated state is copied: one copy gets the pulse, its
twin does not.  The twins carry the same MD noise until the pulse reaches the MD, and
the SPH itself is deterministic, so the difference of the two runs' amplitudes
(:math:`D_d = D^{pulse} - D^{twin}`, :math:`U_d` likewise) is the pulse alone.  After the
pulse has entered the MD the twins' thermal noise decorrelates (MD chaos) and the
difference carries that noise as well.

**Projection.**  The incident wave is measured at :math:`t_1 = (g - dr)/c` (``g`` = gap
between the interface and the hump's front), when its front is ``dr`` above the
interface and the twins are still identical: :math:`D_d(s, t_1)`, with ``s`` the height
above the interface.  A plane at ``s = 0`` reflecting a fraction ``r`` of the amplitude
returns :math:`U(s, t) = r\,D_d(c(t - t_1) - s, t_1)`.  At
:math:`t_m = (g + \lambda + 2dr)/c` this template lies on ``[2 dr, 2 dr + lambda]``,
clear of the band, of the top wall and of the MD floor's echo.  The least-squares
amplitude of the measured :math:`U_d(s, t_m)` on the template,

.. math::
    r = \frac{\sum_s U_d(s)\,T(s)}{\sum_s T(s)^2},\qquad T(s) = D_d(c_{eff}(t_m - t_1) - s,\ t_1),

is linear in the noise, so its mean over runs is unbiased, and ``R = r^2`` is the
reflected energy fraction of the incident wave shape.  ``c_eff`` is the speed of the
incident wave's centroid between launch and :math:`t_1` (the SPH's own, a little off
the EOS sound speed).  An upper bound on the whole reflected energy, of any shape, is
:math:`W = \sum_{window} U_d^2 / \sum_s D_d(s, t_1)^2` over ``s`` in
``[dr, 3 dr + lambda]``; it is biased upward by the twins' decorrelated noise.

The estimate over ``runs`` seeds decides ``R < 5%`` at two standard errors: 'yes' if
:math:`(|\bar r| + 2\,SE)^2 < 0.05`, 'no' if :math:`(|\bar r| - 2\,SE)^2 > 0.05`,
'undecided' otherwise.

For comparison the result also holds the estimators of the first pulse example, over
all fluid rows more than ``dr`` above the interface: the energy difference
:math:`(\sum U_p^2 - \sum U_n^2)/(\sum D_p^2 - \sum D_n^2)|_{t=0}` (unbiased, but the
difference of two noisy energies: it can come out negative) and the squared amplitude
difference :math:`\sum (U_p - U_n)^2 / \ldots` (all rows' decorrelated noise biases it up).
"""

from __future__ import annotations

import copy
import math
from dataclasses import replace

import numpy as np
from scipy.interpolate import CubicSpline

from .channel import ChannelParams, CoupledChannel
from .md_zone import OuterWall

#: The reflected energy fraction that the claim bounds.
R_LIMIT = 0.05


def pulse_channel(**kw) -> ChannelParams:
    """The pulse channel: tall SPH zone (44 rows) over a 30 sigma MD zone, specular floor.

    The ghost window is short (0.1) so that the ghosts follow the wave; ``interval = 20``
    (h = 0.04) resolves the shortest wave, lambda = 2 dr, in time.
    """
    base = dict(nx=12, md_height=30.0, sph_rows=44, buffer=3.0, window=0.1, interval=20,
                outer=OuterWall("specular"))
    base.update(kw)
    return ChannelParams(**base)


def riemann_rows(ch: CoupledChannel, rho0: float, c0: float, P0: float):
    """Height above the interface ``s``, and the (D, U) amplitudes of each fluid row (module doc).

    Rows are Lagrangian, the particles of one initial lattice row: the hump displaces rows
    by up to ``A lambda / 2``, which would empty fixed height bins.
    """
    p = ch.params
    f = ch.sph.fields()
    k = np.arange(f["y"].size) // p.nx  # the lattice row each fluid particle started in
    n = np.bincount(k, minlength=p.sph_rows)
    s = np.bincount(k, f["y"], p.sph_rows) / n - p.y_interface
    a = (np.bincount(k, f["P"], p.sph_rows) / n - P0) / (rho0 * c0)
    uy = np.bincount(k, f["u"][:, 1], p.sph_rows) / n
    return s, 0.5 * (a - uy), 0.5 * (a + uy)


def launch(ch: CoupledChannel, lam: float, amp: float, y0: float, c0: float) -> None:
    """Lay the down-running compression hump (front at ``y0``, length ``lam``) into the SPH fluid."""
    s = ch.sph
    fl = s.fluid
    y = s.x[fl, 1] + s.y0
    sfrac = np.clip((y - y0) / lam, 0.0, 1.0)
    drho = amp * np.sin(np.pi * sfrac) ** 2
    # xi(y) = -int_{y0}^{y} drho dy: the rows above the hump move down by A lam/2
    s.x[fl, 1] -= amp * lam * (sfrac / 2 - np.sin(2 * np.pi * sfrac) / (4 * np.pi))
    P = np.asarray(ch.params.eos.pressure(ch.params.rho, s.e[fl]))
    s.e[fl] += P / ch.params.rho * drho  # de = (P / rho^2) d rho, isentropic
    s.v[fl, 1] += -c0 * drho


def reflection_estimates(s0, D0, s1, D1, sm, Um, t1: float, tm: float, dr: float, lam: float,
                         front: float, c: float) -> dict:
    r"""Reflection of one paired run from its paired differences (module doc).

    ``s0, D0``: row heights above the interface and :math:`D_d` at launch; ``s1, D1`` at
    ``t1``; ``sm, Um``: heights and :math:`U_d` at ``tm``; ``front``: the hump's front at
    launch; ``c``: the EOS sound speed.  The incident wave is taken on ``[front - dr, front +
    lam + dr]`` at launch, moved down by ``c t1`` at ``t1`` (what lies outside, as the
    top wall's answer to the rows' displacement, is not the hump).  Returns ``r``
    (amplitude on the template), ``W`` (windowed difference energy over the incident
    energy at ``t1``), ``c_eff`` (speed of the incident wave's centroid) and ``template``
    (``T`` on the rows of ``sm``, zero on the rows within ``dr`` of the interface).
    """
    def centroid(s, D, lo):
        w = D * ((s >= lo) & (s <= lo + lam + 2 * dr))
        return np.sum(s * w) / np.sum(w), w

    c0, _ = centroid(s0, D0, front - dr)
    c1, inc = centroid(s1, D1, front - dr - c * t1)
    c_eff = (c0 - c1) / t1
    order = np.argsort(s1)
    q = c_eff * (tm - t1) - sm  # where the template's rows were at t1
    inside = (q >= s1[order[0]]) & (q <= s1[order[-1]])
    T = np.where(inside, CubicSpline(s1[order], inc[order])(np.clip(q, s1[order[0]], s1[order[-1]])), 0.0)
    free = sm >= dr  # rows clear of the ghosts
    r = float(np.sum((Um * T)[free]) / np.sum(T[free] ** 2))
    window = free & (sm <= 3 * dr + lam)
    W = float(np.sum(Um[window] ** 2) / np.sum(inc ** 2))
    return {"r": r, "W": W, "c_eff": float(c_eff), "template": np.where(free, T, 0.0)}


def _mean_se(a) -> tuple[float, float]:
    a = np.asarray(a, dtype=np.float64)
    return float(a.mean()), float(a.std(ddof=1) / np.sqrt(a.size))


def decide(r: float, se: float, limit: float = R_LIMIT) -> str:
    """'yes' if R = r^2 < limit at 2 SE of r, 'no' if R > limit at 2 SE, else 'undecided'."""
    a = math.sqrt(limit)
    if abs(r) + 2 * se < a:
        return "yes"
    if abs(r) - 2 * se > a:
        return "no"
    return "undecided"


def pulse_reflection(lambdas, runs: int, seed: int = 1, amplitude: float = 0.02,
                     channel: ChannelParams | None = None, boundary_force=None,
                     equilibrate: float = 20.0, gap: float = 6.0, progress: bool = False) -> dict:
    r"""Reflected fraction of a compression pulse at each wavelength, over ``runs`` paired runs.

    Parameters
    ----------
    lambdas : sequence of float
        Pulse lengths [sigma].
    runs : int
        Seeds ``seed, seed + 1, ...``; at least 2 (standard errors over runs).
    amplitude : float
        :math:`A = \delta\rho/\rho` at the hump's crest.
    channel : ChannelParams
        The channel (default :func:`pulse_channel`); its ``seed`` is replaced.
    boundary_force : BoundaryForce
        MD edge force (default ``fit_boundary_force(rho, kT)``).
    equilibrate : float
        Coupled run before the pulse [time].
    gap : float
        Height of the hump's front above the interface at launch.

    Returns
    -------
    dict
        ``c``, ``P`` (EOS sound speed and pressure of the fluid), ``channel`` (its
        ``todict``), ``runs``, ``seed``, ``amplitude`` and ``rows``: one dict per wavelength
        with ``lam``, ``lam_dr``, ``r``/``r_se`` (amplitude ratio on the incident wave shape),
        ``R = r^2``, ``R_hi = (|r| + 2 SE)^2``, ``decided`` (:func:`decide`), ``W``/``W_se``
        (windowed difference energy, an upper bound), ``r_twin``/``r_twin_se`` (the twin's
        own projection on the template: its mean is the static part the pairing removes,
        its spread the noise of one run), ``c_eff``/``c_eff_se``, the first
        example's ``energy_difference``/``_se`` and ``amplitude_difference``/``_se``, and
        ``per_run`` (the per-seed values).
    """
    from tqdm.auto import tqdm

    from .walls import fit_boundary_force

    lambdas = [float(v) for v in lambdas]
    if not (isinstance(runs, (int, np.integer)) and runs >= 2):
        raise ValueError(f"runs: must be an integer >= 2 (standard errors over runs), got {runs!r}")
    if not (np.isfinite(amplitude) and 0 < amplitude <= 0.1):
        raise ValueError(f"amplitude: must be in (0, 0.1] (a linear wave), got {amplitude!r}")
    if not (np.isfinite(equilibrate) and equilibrate >= 0):
        raise ValueError(f"equilibrate: must be >= 0, got {equilibrate!r}")
    base = channel if channel is not None else pulse_channel()
    dr, top = base.dr, base.sph_rows * base.spacing
    if not (np.isfinite(gap) and 2 * dr <= gap <= top):
        raise ValueError(f"gap: must be in [2 dr, sph_rows * spacing] = [{2 * dr:g}, {top:g}], got {gap!r}")
    lam_max = min(top - gap - 2 * dr, 2 * base.md_height - 2 * dr)
    for lam in lambdas:
        if not (np.isfinite(lam) and base.spacing <= lam <= lam_max):
            raise ValueError(f"lambdas: each must be in [spacing, {lam_max:g}] (the hump and its "
                             f"reflection stay in the SPH zone, clear of the MD floor's echo), got {lam!r}")
    bf = boundary_force if boundary_force is not None else fit_boundary_force(base.rho, base.kT)
    probe = CoupledChannel(replace(base, seed=seed), bf, thermalize=0)
    e0 = float(probe.sph.energy(base.rho, base.kT))
    rho0, c0, P0 = base.rho, float(base.eos.sound_speed(base.rho, e0)), float(base.eos.pressure(base.rho, e0))
    h = base.h
    n1 = int(round((gap - dr) / c0 / h))
    nm = {lam: int(round((gap + lam + 2 * dr) / c0 / h)) for lam in lambdas}
    n_eq = int(round(equilibrate / h))
    total = runs * (n_eq + max(nm.values()) + sum(nm.values()))
    bar = tqdm(total=total, desc="pulse", unit="step", disable=not progress, leave=False)
    keys = ("r", "r_twin", "W", "c_eff", "energy_difference", "amplitude_difference")
    per_run = {lam: {k: [] for k in keys} for lam in lambdas}
    y0 = base.y_interface + gap
    try:
        for k in range(runs):
            ch = CoupledChannel(replace(base, seed=seed + k), bf)
            ch.run(n_eq, bar=bar)
            # the twin without the pulse, sampled at launch, t1 and every t_m
            twin = copy.deepcopy(ch)
            marks = sorted({0, n1, *nm.values()})
            ref = {}
            for i, n in enumerate(marks):
                twin.run(n - (marks[i - 1] if i else 0), bar=bar)
                ref[n] = riemann_rows(twin, rho0, c0, P0)
            for lam in lambdas:
                pc = copy.deepcopy(ch)
                launch(pc, lam, amplitude, y0, c0)
                got = {0: riemann_rows(pc, rho0, c0, P0)}
                pc.run(n1, bar=bar)
                got[n1] = riemann_rows(pc, rho0, c0, P0)
                pc.run(nm[lam] - n1, bar=bar)
                got[nm[lam]] = riemann_rows(pc, rho0, c0, P0)
                (s0, Dp0, _), (s1, Dp1, _), (sm, _, Upm) = got[0], got[n1], got[nm[lam]]
                Dn0, Dn1, Unm = ref[0][1], ref[n1][1], ref[nm[lam]][2]
                est = reflection_estimates(s0, Dp0 - Dn0, s1, Dp1 - Dn1, sm, Upm - Unm,
                                           n1 * h, nm[lam] * h, dr, lam, gap, c0)
                T = est.pop("template")
                est["r_twin"] = float(np.sum(Unm * T) / np.sum(T ** 2))  # the twin's noise alone
                above = sm >= dr
                inc = np.sum(Dp0[above] ** 2) - np.sum(Dn0[above] ** 2)
                est["energy_difference"] = float((np.sum(Upm[above] ** 2) - np.sum(Unm[above] ** 2)) / inc)
                est["amplitude_difference"] = float(np.sum((Upm - Unm)[above] ** 2) / inc)
                for key in keys:
                    per_run[lam][key].append(est[key])
    finally:
        bar.close()
    rows = []
    for lam in lambdas:
        pr = {key: np.array(v) for key, v in per_run[lam].items()}
        row = {"lam": lam, "lam_dr": lam / dr, "t1": n1 * h, "t_meas": nm[lam] * h}
        for key in keys:
            row[key], row[key + "_se"] = _mean_se(pr[key])
        row["R"] = row["r"] ** 2
        row["R_hi"] = (abs(row["r"]) + 2 * row["r_se"]) ** 2
        row["decided"] = decide(row["r"], row["r_se"])
        row["per_run"] = {key: v.tolist() for key, v in pr.items()}
        rows.append(row)
    return {"c": c0, "P": P0, "channel": base.todict(), "runs": int(runs), "seed": int(seed),
            "amplitude": float(amplitude), "equilibrate": float(equilibrate), "gap": float(gap),
            "rows": rows}
