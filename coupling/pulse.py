r"""Reflection of a compression pulse at the MD/SPH band: antithetic pairs and projection on the incident wave.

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

**Antithetic pairs.**  Each equilibrated state is copied twice: one copy gets the hump of
amplitude :math:`+A`, the other the same hump of amplitude :math:`-A` (a rarefaction).  The two
carry the same SPH and the same MD noise until the waves reach the MD, so the odd part of the
pair, :math:`D_d = (D^{+} - D^{-})/2` (and :math:`U_d` likewise, on the rows' mean heights), is
the wave alone; every even order in :math:`A` (the wave's own steepening, the rows' opposite
displacements) cancels in it, so a larger ``A`` stays linear to :math:`O(A^2)` relative.
After the waves have entered the MD the two copies' thermal noise decorrelates (MD chaos), and
the odd part carries half the difference of the two noises: :math:`1/\sqrt 2` of one run's where
they are independent, where a pulse and a twin without it carry :math:`\sqrt 2` of it.  The
signal grows with ``A`` and that noise does not, but ``A`` is bounded by the band: at
``A = 0.1`` a pair asked the buffer (35 atoms) to give up more heat than it held and the run
stopped (:meth:`coupling.md_zone.MDZone.kick`), so the default stays 0.05.  The even part,
:math:`(U^{+} + U^{-})/2`, projected like the odd one (``r_even``), is the static fluid's
rows, the noise and the second-order response: a diagnostic.

**Projection.**  The incident wave is measured at :math:`t_1 = (g - dr)/c` (``g`` = gap
between the interface and the hump's front), when its front is ``dr`` above the
interface and the pair's two runs are still identical: :math:`D_d(s, t_1)`, with ``s`` the height
above the interface.  A plane at ``s = 0`` reflecting a fraction ``r`` of the amplitude
returns :math:`U(s, t) = r\,D_d(c(t - t_1) - s, t_1)`.  At
:math:`t_m = (g + \lambda + 2dr)/c` this template lies on ``[2 dr, 2 dr + lambda]``,
clear of the band, of the top wall and of the MD floor's echo.  The least-squares
amplitude of the measured :math:`U_d(s, t_m)` on the template,

.. math::
    r = \frac{\sum_s U_d(s)\,T(s)}{\sum_s T(s)^2},\qquad T(s) = D_d(c_{eff}(t_m - t_1) - s,\ t_1),

is linear in the noise, so its mean over runs is unbiased.  ``c_eff`` is the speed of the
incident wave's centroid between launch and :math:`t_1` (the SPH's own, 3-4% above
the EOS sound speed, antithetic pairs at A = 0.05).  The template is lossless, but on its way from :math:`t_1` to
:math:`t_m` the wave is damped by the fluid's viscosity and conduction, most at short
wavelengths.  :func:`_free_attenuation` measures that: the same hump, in a taller SPH
zone, runs the same path :math:`c(t_m - t_1)` through open fluid and keeps the amplitude
``a`` of its own template (``mirror=False``).  The band's reflection coefficient is
:math:`r = r_{band}/a`, and :math:`R = r^2` is the reflected energy fraction of the wave
that reached the band.  ``a`` is the mean over ``attenuation_runs`` seeds.  The open run
is an antithetic pair too; with the hump ``6 dr`` clear of the band at ``t_m`` its spread over seeds
is about 1.5% (at ``4 dr`` the band's noise reached the hump's front and it was 15%).

Diagnostics: :math:`W = \sum_{window} U_d^2 / \sum_s D_d(s, t_1)^2` over ``s`` in
``[dr, 3 dr + lambda]`` holds the reflected energy of any shape, but also the pair's
decorrelated noise.  ``r_wall`` is the SPH top wall's own reflection of the same hump run
up over the same path (:func:`_wall_reflection`), divided by ``a``: measured 0.5-0.7,
not the 1 of a rigid wall, so that wall is no reference for the band.

The estimate over ``runs`` seeds decides ``R < 5%`` at two standard errors: 'yes' if
:math:`(|\bar r| + 2\,SE)^2 < 0.05`, 'no' if :math:`(|\bar r| - 2\,SE)^2 > 0.05`,
'undecided' otherwise.

**Launches.**  ``launches`` humps are laid, one after the other, on each seed's trajectory,
``spacing`` apart in time (the unperturbed run goes on between them): the equilibration is paid
once per seed.  The standard errors are over the seeds' means, whatever the correlation of one
seed's launches.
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


def launch(ch: CoupledChannel, lam: float, amp: float, y0: float, c0: float, up: bool = False,
           keep: str = "below") -> None:
    r"""Lay a compression hump on ``[y0, y0 + lam]`` into the SPH fluid, running down (or ``up``).

    The hump is made by displacing rows, which leaves the rows on one side shifted by
    ``A lam / 2``.  ``keep='below'``: the rows below stay, those above move down,
    :math:`\xi = -\int_{y_0}^y\delta\rho/\rho` (the MD is untouched until the wave
    arrives; the top wall answers with a rarefaction).  ``keep='above'``: the rows above stay,
    those below move up, :math:`\xi = \int_y^{y_0+\lambda}\delta\rho/\rho` (the top wall is
    untouched; the band answers).
    """
    if keep not in ("below", "above"):
        raise ValueError(f"keep: must be 'below' or 'above', got {keep!r}")
    s = ch.sph
    fl = s.fluid
    y = s.x[fl, 1] + s.y0
    sfrac = np.clip((y - y0) / lam, 0.0, 1.0)
    drho = amp * np.sin(np.pi * sfrac) ** 2
    if keep == "above":
        s.x[fl, 1] += amp * lam * ((1 - sfrac) / 2 + np.sin(2 * np.pi * sfrac) / (4 * np.pi))
    else:
        s.x[fl, 1] -= amp * lam * (sfrac / 2 - np.sin(2 * np.pi * sfrac) / (4 * np.pi))
    P = np.asarray(ch.params.eos.pressure(ch.params.rho, s.e[fl]))
    s.e[fl] += P / ch.params.rho * drho  # de = (P / rho^2) d rho, isentropic
    s.v[fl, 1] += (c0 if up else -c0) * drho


def reflection_estimates(s0, D0, s1, D1, sm, Um, t1: float, tm: float, dr: float, lam: float,
                         front: float, c: float, mirror: bool = True) -> dict:
    r"""Reflection of one paired run from its paired differences (module doc).

    ``s0, D0``: row heights above the interface and :math:`D_d` at launch; ``s1, D1`` at
    ``t1``; ``sm, Um``: heights and :math:`U_d` at ``tm``; ``front``: the hump's front at
    launch; ``c``: the EOS sound speed.  The incident wave is taken on ``[front - dr, front +
    lam + dr]`` at launch, moved down by ``c t1`` at ``t1`` (what lies outside, as the
    top wall's answer to the rows' displacement, is not the hump).  Returns ``r``
    (amplitude on the template), ``W`` (windowed difference energy over the incident
    energy at ``t1``), ``c_eff`` (speed of the incident wave's centroid) and ``template``
    (``T`` on the rows of ``sm``, zero on the rows within ``dr`` of the interface).
    ``mirror=False``: the template is the incident wave run on down by ``c_eff (tm - t1)``,
    for a wave that meets nothing (``Um`` is then its own D at ``tm``).
    """
    def centroid(s, D, lo):
        w = D * ((s >= lo) & (s <= lo + lam + 2 * dr))
        return np.sum(s * w) / np.sum(w), w

    c0, _ = centroid(s0, D0, front - dr)
    c1, inc = centroid(s1, D1, front - dr - c * t1)
    c_eff = (c0 - c1) / t1
    order = np.argsort(s1)
    # where the template's rows were at t1: reflected at s = 0, or (not mirror) run on down
    q = c_eff * (tm - t1) - sm if mirror else sm + c_eff * (tm - t1)
    inside = (q >= s1[order[0]]) & (q <= s1[order[-1]])
    T = np.where(inside, CubicSpline(s1[order], inc[order])(np.clip(q, s1[order[0]], s1[order[-1]])), 0.0)
    free = sm >= dr  # rows clear of the ghosts
    r = float(np.sum((Um * T)[free]) / np.sum(T[free] ** 2))
    window = free & (sm <= 3 * dr + lam)
    W = float(np.sum(Um[window] ** 2) / np.sum(inc ** 2))
    return {"r": r, "W": W, "c_eff": float(c_eff), "template": np.where(free, T, 0.0)}


def antithetic_pair(ch: CoupledChannel, lam: float, amp: float, y0: float, c0: float, state: tuple,
                    marks, bar=None, up: bool = False, keep: str = "below") -> dict:
    r"""Run copies of ``ch`` with the hump of amplitude ``+amp`` and ``-amp`` (:func:`launch`); at each
    of ``marks`` (coupling steps after launch, ascending) the odd and even parts of the pair.

    Returns ``{mark: (s, D_odd, U_odd, D_even, U_even)}``: ``s`` the rows' mean height above the
    interface over the two runs, :math:`X_{odd} = (X^+ - X^-)/2`, :math:`X_{even} = (X^+ + X^-)/2`
    (module doc).  ``ch`` itself does not move.
    """
    got = {}
    for sign in (1.0, -1.0):
        pc = copy.deepcopy(ch)
        launch(pc, lam, sign * amp, y0, c0, up=up, keep=keep)
        done = 0
        for n in marks:
            pc.run(n - done, bar=bar)
            done = n
            got[sign, n] = riemann_rows(pc, *state)
    out = {}
    for n in marks:
        (sp, Dp, Up), (sm, Dm, Um) = got[1.0, n], got[-1.0, n]
        out[n] = (0.5 * (sp + sm), 0.5 * (Dp - Dm), 0.5 * (Up - Um), 0.5 * (Dp + Dm), 0.5 * (Up + Um))
    return out


def _wall_reflection(ch: CoupledChannel, lam: float, amp: float, gap: float, c0: float,
                     state: tuple, n1: int, nm: int, bar) -> float:
    r"""Amplitude ratio of the same hump reflected by the SPH's rigid top wall over the same path.

    The hump runs up from ``gap`` below the top wall; in the distance below the wall,
    :math:`\tilde s = L - s`, the geometry is the band's, with U incident and D reflected.
    Its reflection never meets the MD's noise (the rows below, moved up by ``A lam/2``, send
    their disturbance up behind it), so one seed gives it.
    """
    p = ch.params
    L = p.sph_rows * p.spacing
    got = antithetic_pair(ch, lam, amp, p.y_interface + L - gap - lam, c0, state, (0, n1, nm), bar,
                          up=True, keep="above")
    (s0, _, U0, _, _), (s1, _, U1, _, _), (sm, Dm, _, _, _) = got[0], got[n1], got[nm]
    est = reflection_estimates(L - s0, U0, L - s1, U1, L - sm, Dm, n1 * p.h, nm * p.h, p.dr, lam, gap, c0)
    return est["r"]


def _free_attenuation(base: ChannelParams, bf, lambdas, amp: float, gap: float, c0: float, state: tuple,
                      n1: int, nm: dict, n_eq: int, seed: int, bar) -> dict:
    r"""Amplitude ratio of each hump after the band run's path, ``c (t_m - t_1)``, through open fluid.

    A taller SPH zone holds the hump ``H = lam + 6 dr`` higher than in the band run, so that
    at ``t_m`` it is still about ``4 dr`` above the interface.  It runs down with the top wall
    untouched (``keep='above'``); what the band answers runs up behind it as U and never
    enters its D.  The ratio is the fluid's own attenuation (viscosity and conduction, which
    damp the short waves most) that the band run's measured amplitude carries too.
    """
    lam_max = max(lambdas)
    rows = int(math.ceil((gap + 2 * lam_max + 7 * base.dr + 1.0) / base.spacing))
    ch = CoupledChannel(replace(base, sph_rows=max(rows, base.sph_rows), seed=seed), bf)
    ch.run(n_eq, bar=bar)
    dr, h = base.dr, base.h
    out = {}
    for lam in lambdas:
        front = gap + lam + 6 * dr
        got = antithetic_pair(ch, lam, amp, base.y_interface + front, c0, state, (0, n1, nm[lam]), bar,
                              keep="above")
        (s0, D0, _, _, _), (s1, D1, _, _, _), (sm, Dm, _, _, _) = got[0], got[n1], got[nm[lam]]
        est = reflection_estimates(s0, D0, s1, D1, sm, Dm, n1 * h, nm[lam] * h, dr, lam, front, c0, mirror=False)
        out[lam] = est["r"]
    return out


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


def pulse_reflection(lambdas, runs: int, seed: int = 1, amplitude: float = 0.05,
                     channel: ChannelParams | None = None, boundary_force=None,
                     equilibrate: float = 20.0, gap: float = 6.0, attenuation_runs: int = 4,
                     launches: int = 1, spacing: float = 5.0, progress: bool = False) -> dict:
    r"""Reflected fraction of a compression pulse at each wavelength, over ``runs`` seeds of antithetic pairs.

    Parameters
    ----------
    lambdas : sequence of float
        Pulse lengths [sigma].
    runs : int
        Seeds ``seed, seed + 1, ...``; at least 2 (standard errors over seeds).
    amplitude : float
        :math:`A = \delta\rho/\rho` at the hump's crest; each pair runs :math:`\pm A`.
    channel : ChannelParams
        The channel (default :func:`pulse_channel`); its ``seed`` is replaced.
    boundary_force : BoundaryForce
        MD edge force (default ``fit_boundary_force(rho, kT)``).
    equilibrate : float
        Coupled run before the first launch [time].
    gap : float
        Height of the hump's front above the interface at launch.
    attenuation_runs : int
        Seeds ``seed, seed + 1, ...`` of the open-fluid runs that give the attenuation
        ``a`` (mean +- SE); at least 2.
    launches : int
        Pairs launched on each seed's trajectory, ``spacing`` [time] apart (module doc).

    Returns
    -------
    dict
        ``c``, ``P`` (EOS sound speed and pressure of the fluid), ``channel`` (its
        ``todict``), ``runs``, ``launches``, ``seed``, ``amplitude`` and ``rows``: one dict per
        wavelength with ``lam``, ``lam_dr``, ``r``/``r_se`` (``r_band``: amplitude ratio on the
        lossless incident wave shape), ``attenuation``/``_se`` (``a``), ``r_rel``/``_se`` (``r =
        r_band / a``, the band's reflection coefficient), ``R = r^2``, ``R_hi = (|r| + 2
        SE)^2``, ``decided`` (:func:`decide`), ``r_wall`` (the top wall's, over ``a``),
        ``W``/``W_se`` (windowed odd-part energy, noise included), ``r_even``/``r_even_se`` (the
        even part's projection on the template), ``c_eff``/``c_eff_se``, and ``per_run`` (per
        seed, the mean over its launches; :func:`summary` turns them into the row).
    """
    from hybrid.core.progress import progress_bar

    from .walls import fit_boundary_force

    lambdas = [float(v) for v in lambdas]
    if not (isinstance(runs, (int, np.integer)) and runs >= 2):
        raise ValueError(f"runs: must be an integer >= 2 (standard errors over runs), got {runs!r}")
    if not (isinstance(attenuation_runs, (int, np.integer)) and attenuation_runs >= 2):
        raise ValueError(f"attenuation_runs: must be an integer >= 2, got {attenuation_runs!r}")
    if not (isinstance(launches, (int, np.integer)) and launches >= 1):
        raise ValueError(f"launches: must be an integer >= 1, got {launches!r}")
    if not (np.isfinite(amplitude) and 0 < amplitude <= 0.1):
        raise ValueError(f"amplitude: must be in (0, 0.1] (a linear wave), got {amplitude!r}")
    if not (np.isfinite(equilibrate) and equilibrate >= 0):
        raise ValueError(f"equilibrate: must be >= 0, got {equilibrate!r}")
    if not (np.isfinite(spacing) and spacing >= 0):
        raise ValueError(f"spacing: must be >= 0, got {spacing!r}")
    base = channel if channel is not None else pulse_channel()
    dr, top = base.dr, base.sph_rows * base.spacing
    if not (np.isfinite(gap) and 2 * dr <= gap <= top):
        raise ValueError(f"gap: must be in [2 dr, sph_rows * spacing] = [{2 * dr:g}, {top:g}], got {gap!r}")
    lam_max = min(top - gap - 2 * dr, 2 * base.md_height - 2 * dr)
    for lam in lambdas:
        if not (np.isfinite(lam) and base.spacing <= lam <= lam_max):
            raise ValueError(f"lambdas: must be in [spacing, {lam_max:g}] each (the hump and its "
                             f"reflection stay in the SPH zone, clear of the MD floor's echo), got {lam!r}")
    bf = boundary_force if boundary_force is not None else fit_boundary_force(base.rho, base.kT)
    probe = CoupledChannel(replace(base, seed=seed), bf, thermalize=0)
    e0 = float(probe.sph.energy(base.rho, base.kT))
    rho0, c0, P0 = base.rho, float(base.eos.sound_speed(base.rho, e0)), float(base.eos.pressure(base.rho, e0))
    state = (rho0, c0, P0)
    h = base.h
    n1 = int(round((gap - dr) / c0 / h))
    nm = {lam: int(round((gap + lam + 2 * dr) / c0 / h)) for lam in lambdas}
    n_eq, n_space = int(round(equilibrate / h)), int(round(spacing / h))
    total = ((runs + attenuation_runs) * n_eq + runs * (launches - 1) * n_space
             + 2 * (runs * launches + 1 + attenuation_runs) * sum(nm.values()))
    bar = progress_bar(total, "pulse", "step", progress, leave=False)
    keys = ("r", "r_even", "W", "c_eff")
    per_run = {lam: {k: [] for k in keys} for lam in lambdas}
    y0 = base.y_interface + gap
    wall = {}
    try:
        for k in range(runs):
            ch = CoupledChannel(replace(base, seed=seed + k), bf)
            ch.run(n_eq, bar=bar)
            if k == 0:
                for lam in lambdas:
                    wall[lam] = _wall_reflection(ch, lam, amplitude, gap, c0, state, n1, nm[lam], bar)
            mine = {lam: {key: [] for key in keys} for lam in lambdas}
            for j in range(launches):
                if j:
                    ch.run(n_space, bar=bar)
                for lam in lambdas:
                    got = antithetic_pair(ch, lam, amplitude, y0, c0, state, (0, n1, nm[lam]), bar)
                    (s0, D0, _, _, _), (s1, D1, _, _, _), (sm, _, Um, _, Ue) = got[0], got[n1], got[nm[lam]]
                    est = reflection_estimates(s0, D0, s1, D1, sm, Um, n1 * h, nm[lam] * h, dr, lam, gap, c0)
                    T = est.pop("template")
                    est["r_even"] = float(np.sum(Ue * T) / np.sum(T ** 2))
                    for key in keys:
                        mine[lam][key].append(est[key])
            for lam in lambdas:
                for key in keys:
                    per_run[lam][key].append(float(np.mean(mine[lam][key])))
        free = [_free_attenuation(base, bf, lambdas, amplitude, gap, c0, state, n1, nm, n_eq, seed + j, bar)
                for j in range(attenuation_runs)]
    finally:
        bar.close()
    rows = [summary(lam, dr, per_run[lam], [f[lam] for f in free], wall[lam]) for lam in lambdas]
    for row in rows:
        row.update(t1=n1 * h, t_meas=nm[row["lam"]] * h)
    return {"c": c0, "P": P0, "channel": base.todict(), "runs": int(runs), "seeds": f"{seed}-{seed + runs - 1}",
            "launches": int(launches),
            "spacing": float(spacing), "seed": int(seed), "amplitude": float(amplitude),
            "equilibrate": float(equilibrate), "gap": float(gap), "attenuation_runs": int(attenuation_runs),
            "rows": rows}


def summary(lam: float, dr: float, per_run: dict, attenuation: list, wall: float) -> dict:
    r"""One wavelength's figures from the per-run values (keys of :func:`pulse_reflection`'s ``per_run``).

    :math:`r = \bar r_{band}/\bar a`, its standard error from both:
    :math:`SE_r^2 = (SE_{band}/\bar a)^2 + (\bar r_{band} SE_a/\bar a^2)^2`.
    """
    pr = {key: np.asarray(v, dtype=np.float64) for key, v in per_run.items()}
    row = {"lam": float(lam), "lam_dr": float(lam / dr)}
    for key, v in pr.items():
        row[key], row[key + "_se"] = _mean_se(v)
    a, a_se = _mean_se(attenuation)
    row.update(attenuation=a, attenuation_se=a_se, attenuation_per_seed=[float(x) for x in attenuation],
               r_wall=float(wall) / a)
    row["r_rel"] = row["r"] / a
    row["r_rel_se"] = math.hypot(row["r_se"] / a, row["r"] * a_se / a ** 2)
    row["R"] = row["r_rel"] ** 2
    row["R_hi"] = (abs(row["r_rel"]) + 2 * row["r_rel_se"]) ** 2
    row["decided"] = decide(row["r_rel"], row["r_rel_se"])
    row["per_run"] = {key: v.tolist() for key, v in pr.items()}
    return row


def merge(results: list[dict]) -> dict:
    """One result from runs over disjoint seeds with the same settings (per-seed values and
    attenuation seeds pooled, the first file's top-wall reflection), as one call over all would
    give up to which seeds gave the attenuation."""
    first = results[0]
    same = ("c", "P", "channel", "amplitude", "launches", "spacing", "equilibrate", "gap")
    for res in results[1:]:
        for key in same:
            if res[key] != first[key]:
                raise ValueError(f"merge: the results differ in {key}: {first[key]!r} and {res[key]!r}")
    seeds = [s for res in results for s in range(res["seed"], res["seed"] + res["runs"])]
    if len(set(seeds)) != len(seeds):
        raise ValueError("merge: the results share seeds")
    out = {key: first[key] for key in same}
    rows = []
    for k, row in enumerate(first["rows"]):
        per_run = {key: [v for res in results for v in res["rows"][k]["per_run"][key]] for key in row["per_run"]}
        att = [a for res in results for a in res["rows"][k]["attenuation_per_seed"]]
        new = summary(row["lam"], row["lam"] / row["lam_dr"], per_run, att, row["r_wall"] * row["attenuation"])
        new.update(t1=row["t1"], t_meas=row["t_meas"])
        rows.append(new)
    out.update(runs=len(seeds), seed=min(seeds), seeds=_ranges(seeds), rows=rows, merged=len(results))
    return out


def _ranges(seeds) -> str:
    seeds, parts, start = sorted(seeds), [], None
    for i, s in enumerate(seeds):
        start = s if start is None else start
        if i + 1 == len(seeds) or seeds[i + 1] != s + 1:
            parts.append(f"{start}" if start == s else f"{start}-{s}")
            start = None
    return ", ".join(parts)
