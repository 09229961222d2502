"""Validation figures of a finished run, read from its file: SPH profiles against the continuum.

Profiles are averages of the fluid particles over horizontal bins one lattice
spacing high (the particle rows), compared with the analytic solution at each
bin's mean height; the walls of the continuum problem are the wall surfaces
``y = 0`` and ``y = H`` (half a spacing beyond the outermost fluid rows).  The
*interior* leaves out ``margin`` (default one weight-function range) next to each
wall.  Where the interior's straight-line fit reaches the wall values, a distance
``delta`` behind each surface, is reported, not used: it is part of the deviation
(about half a spacing with the paper's fixed-value walls, under 0.1 spacing with the
extrapolated ones, :mod:`sph.boundaries`).

* heat_conduction: ``dev_T``: max interior ``|T - T_linear|`` in % of the wall
  temperature difference;
* couette: ``dev_u``: max interior ``|u - u_linear|`` in % of ``u = |u_t - u_b|/2``
  (steady, averaged over the last ``window``); ``dev_heating``: max interior
  ``|T - T_parabola|`` in % of the viscous-heating rise; ``startup``: per analysis
  time, max interior ``|u - u_series|`` in % of u;
* rayleigh_benard: Rayleigh numbers, the Nusselt number (mean over the last 20 %
  of the run, ``Nu_err`` its standard error from 5 block means), the growth rate of
  the kinetic energy (twice the amplitude's) in the second half of the run
  (``ke_rate``), the growth rate of the seeded rolls
  (``growth_rate``, :func:`roll_growth`) beside the linear-stability solver's
  (``growth_rate_linear``, :mod:`hybrid.flows.stability`), both in units of
  :math:`\\chi_p/H^2`, the number of rolls (sign changes of the mid-height vertical
  velocity along x), and whether it convects (Nu > 1.05, or the kinetic energy grown
  tenfold while still growing).
"""

from __future__ import annotations

import re

import numpy as np

from . import analytic
from .output import Run


def profile(y: np.ndarray, q: np.ndarray, H: float, spacing: float):
    """Bin means ``(y_mean, q_mean)`` over bins one spacing high in ``[0, H]`` (empty bins dropped)."""
    nb = int(round(H / spacing))
    k = np.clip(np.floor(y / H * nb).astype(int), 0, nb - 1)
    cnt = np.bincount(k, minlength=nb)
    ok = cnt > 0
    return (np.bincount(k, y, minlength=nb)[ok] / cnt[ok], np.bincount(k, q, minlength=nb)[ok] / cnt[ok])


def _final(run: Run, window: float) -> list[dict]:
    """The snapshots of the last ``window`` time units (at least the last one)."""
    t_end = run.times[-1]
    return [run.snapshot(s) for s, t in zip(run.steps, run.times) if t >= t_end - window - 1e-9] or \
        [run.snapshot()]


def _averaged(run: Run, key: str, window: float):
    snaps = _final(run, window)
    cfg = run.config
    H, s = run.reference["H"], cfg["channel"]["spacing"]
    fl = run.fluid
    ys, qs = [], []
    for sn in snaps:
        q = sn[key][fl] if key != "vx" else sn["v"][fl, 0]
        y, qm = profile(sn["x"][fl, 1] - run.y0, q, H, s)
        ys.append(y)
        qs.append(qm)
    n = min(len(a) for a in ys)
    return np.mean([a[:n] for a in ys], axis=0), np.mean([a[:n] for a in qs], axis=0)


def _interior(run: Run, y: np.ndarray) -> np.ndarray:
    cfg, H = run.config, run.reference["H"]
    margin = cfg["analysis"].get("margin", cfg["kernel"]["dr"])
    return (y > margin) & (y < H - margin)


def _offsets(y, q, inside, q_bottom, q_top, H):
    """Where the interior's straight-line fit reaches the wall values: (delta_bottom, delta_top)."""
    b, a = np.polyfit(y[inside], q[inside], 1)
    if b == 0:
        return float("nan"), float("nan")
    return float(-(q_bottom - a) / b), float((q_top - a) / b - H)


def heat_conduction(run: Run) -> dict:
    cfg, ref = run.config, run.reference
    H = ref["H"]
    Tb, Tt = cfg["walls"]["bottom"]["kT"], cfg["walls"]["top"]["kT"]
    y, T = _averaged(run, "kT", cfg["analysis"]["window"])
    inside = _interior(run, y)
    dev = (T - analytic.conduction_profile(y, H, Tb, Tt)) / abs(Tb - Tt) * 100
    out = {"dev_T": float(np.max(np.abs(dev[inside]))), "dev_T_all": float(np.max(np.abs(dev))),
           "delta": _offsets(y, T, inside, Tb, Tt, H), "profile": {"y": y, "T": T, "dev": dev}}
    if len(run.steps) > 1:
        a, b = run.snapshot(run.steps[-2]), run.snapshot()
        out["last_change_T"] = float(np.max(np.abs(b["kT"] - a["kT"])[run.fluid]) / abs(Tb - Tt) * 100)
    out["vmax"] = float(run.series["vmax"][-1]) if run.series["vmax"].size else float("nan")
    return out


def couette(run: Run) -> dict:
    cfg, ref = run.config, run.reference
    H, u = ref["H"], ref["u"]
    wb, wt = cfg["walls"]["bottom"], cfg["walls"]["top"]
    window = cfg["analysis"]["window"]
    y, vx = _averaged(run, "vx", window)
    inside = _interior(run, y)
    dev_u = (vx - analytic.couette_profile(y, H, wb["u"], wt["u"])) / u * 100
    line = np.polyval(np.polyfit(y[inside], vx[inside], 1), y)
    yT, T = _averaged(run, "kT", window)
    insideT = _interior(run, yT)
    T_ref = analytic.viscous_heating_profile(yT, H, ref["eta"], ref["kappa"], wb["u"], wt["u"], wb["kT"], wt["kT"])
    rise = ref["rise"]
    dev_T = (T - T_ref) / rise * 100
    base = analytic.conduction_profile(yT, H, wb["kT"], wt["kT"])
    out = {"dev_u": float(np.max(np.abs(dev_u[inside]))), "dev_u_all": float(np.max(np.abs(dev_u))),
           "linearity_u": float(np.max(np.abs(vx - line)[inside]) / u * 100),
           "delta": _offsets(y, vx, inside, wb["u"], wt["u"], H),
           "dev_heating": float(np.max(np.abs(dev_T[insideT]))), "dev_heating_all": float(np.max(np.abs(dev_T))),
           "rise": rise, "rise_sph": float(np.max(T - base)),
           "profile": {"y": y, "u": vx, "dev_u": dev_u, "yT": yT, "T": T, "dev_T": dev_T}}
    startup = []
    fl = run.fluid
    for t in cfg["analysis"]["times"]:
        sn = run.nearest(t)
        yy, vv = profile(sn["x"][fl, 1] - run.y0, sn["v"][fl, 0], H, cfg["channel"]["spacing"])
        ser = analytic.couette_startup(yy, sn["t"], H, ref["nu"], wb["u"], wt["u"])
        d = (vv - ser) / u * 100
        ins = _interior(run, yy)
        startup.append({"t": sn["t"], "t_nu_H2": sn["t"] * ref["nu"] / H ** 2, "dev": float(np.max(np.abs(d[ins]))),
                        "dev_all": float(np.max(np.abs(d))), "y": yy, "u": vv})
    out["startup"] = startup
    return out


def roll_amplitude(run: Run) -> tuple[np.ndarray, np.ndarray]:
    r"""Times and amplitude of the seeded rolls in the snapshots ``snapshot_every`` apart.

    :math:`a = \mathrm{Re}[e^{-i\phi}\sum_i m_i v_{y,i}\sin(\pi y_i/H)e^{-ikx_i}]
    /\sum_i m_i\sin^2(\pi y_i/H)\cos^2(kx_i)`, :math:`k = \pi\,\mathrm{rolls}/W`,
    projected on the phase :math:`\phi` of the first snapshot (the seed), so that a
    standing oscillation shows as one; the peak vertical speed of a pure roll pattern.
    A horizontally uniform motion (the rows adjusting to the temperature) gives zero.
    """
    cfg, H, W = run.config, run.reference["H"], run.reference["width"]
    k = np.pi * cfg["perturbation"]["rolls"] / W
    every = cfg["run"]["snapshot_every"]
    fl = run.fluid
    m = run.m[fl]
    t, amp = [], []
    for step, time in zip(run.steps, run.times):
        if step % every:
            continue
        sn = run.snapshot(step)
        x, vy = sn["x"][fl, 0], sn["v"][fl, 1]
        sy = np.sin(np.pi * (sn["x"][fl, 1] - run.y0) / H)
        amp.append(np.sum(m * vy * sy * np.exp(-1j * k * x)) / np.sum(m * (sy * np.cos(k * x)) ** 2))
        t.append(time)
    amp = np.asarray(amp)
    return np.asarray(t), (amp * np.exp(-1j * np.angle(amp[0]))).real if amp.size else amp.real


def matrix_pencil(a: np.ndarray, dt: float, order: int = 2) -> np.ndarray:
    r"""Complex exponents :math:`\lambda` of :math:`a(t) \approx \sum_j c_j e^{\lambda_j t}` from
    equally spaced samples (the matrix-pencil method of Hua and Sarkar, IEEE Trans. Acoust.
    Speech Signal Process. 38, 814 (1990): Hankel matrix, SVD truncated to ``order``)."""
    n = a.size
    L = n // 2
    Y = np.array([a[i:i + L + 1] for i in range(n - L)])
    V = np.linalg.svd(Y)[2][:order].conj().T
    z = np.linalg.eigvals(np.linalg.pinv(V[:-1]) @ V[1:])
    return np.log(z.astype(complex)) / dt


def roll_growth(t: np.ndarray, a: np.ndarray, tau: float, a_linear: float, start: float = 0.1) -> dict:
    r"""Growth rate of the roll amplitude ``a(t)`` in units of ``1/tau``.

    The window starts at ``start * tau`` (after the components of the seed that are not
    the growing mode have decayed) and ends before :math:`|a|` first exceeds ``a_linear``
    (the linear regime: :func:`rayleigh_benard` passes :math:`0.5\chi_p/H`, a roll
    Peclet number of 0.5).  Exponents by :func:`matrix_pencil` (two: a damped
    oscillation, as the lattice's elasticity gives, or two real exponentials); the rate
    is the larger real part, ``frequency`` its imaginary part, ``spread`` the difference
    of the rates fitted on the window's halves (NaN with fewer than 8 points).
    """
    nan = {"rate": float("nan"), "frequency": float("nan"), "spread": float("nan"), "window": [np.nan, np.nan]}
    i0 = int(np.searchsorted(t, start * tau))
    big = np.abs(a) > a_linear
    big[:i0] = False
    i1 = int(np.argmax(big)) if big.any() else t.size
    if i1 - i0 < 8:
        return nan
    dt = t[1] - t[0]

    def fit(lo, hi):
        lam = matrix_pencil(a[lo:hi], dt)
        return lam[np.argmax(lam.real)]

    lam = fit(i0, i1)
    mid = (i0 + i1) // 2
    spread = abs(fit(i0, mid).real - fit(mid, i1).real) * tau if i1 - i0 >= 16 else float("nan")
    return {"rate": float(lam.real * tau), "frequency": float(abs(lam.imag) * tau), "spread": float(spread),
            "window": [float(t[i0] / tau), float(t[i1 - 1] / tau)]}


def _block_error(x: np.ndarray, blocks: int = 5) -> float:
    """Standard error of the mean of a correlated series from ``blocks`` block means (NaN if too short)."""
    x = x[np.isfinite(x)]
    if x.size < 2 * blocks:
        return float("nan")
    means = np.array([b.mean() for b in np.array_split(x, blocks)])
    return float(means.std(ddof=1) / np.sqrt(blocks))


def rayleigh_benard(run: Run) -> dict:
    ref, s = run.reference, run.series
    t, ke, nu_t = s["t"], s["kinetic"], s["Nu"]
    out = {k: ref[k] for k in ("Ra", "Ra_superadiabatic", "Pr", "gH_over_c2", "dT_adiabatic", "diffusion_time",
                               "Ra_c", "Ra_superadiabatic_c", "kH_c", "kH_seed", "growth_rate_linear")}
    out["modes"] = ref["modes"]
    if t.size < 4:
        return out
    tau = ref["diffusion_time"]
    late = t >= 0.5 * t[-1]
    ok = late & (ke > 0)
    rate = np.polyfit(t[ok], np.log(ke[ok]), 1)[0] if ok.sum() > 2 else float("nan")
    tail = t >= 0.8 * t[-1]
    sn = run.snapshot()
    fl = run.fluid
    H, W = ref["H"], ref["width"]
    mid = fl & (np.abs(sn["x"][:, 1] - run.y0 - 0.5 * H) < 0.25 * H)
    nbin = max(8, int(W // run.config["channel"]["spacing"]) // 2)
    k = np.clip((sn["x"][mid, 0] / W * nbin).astype(int), 0, nbin - 1)
    vy = np.bincount(k, sn["v"][mid, 1], minlength=nbin) / np.maximum(np.bincount(k, minlength=nbin), 1)
    signs = np.sign(vy[np.abs(vy) > 0.2 * np.abs(vy).max()]) if np.abs(vy).max() > 0 else np.zeros(0)
    rolls = int(np.sum(signs != np.roll(signs, 1))) if signs.size else 0
    t_a, amp = roll_amplitude(run)
    growth = roll_growth(t_a, amp, tau, 0.5 * ref["chi_p"] / H)
    out.update({"t_end": float(t[-1]), "t_end_over_diffusion": float(t[-1] / tau),
                "ke_start": float(ke[0]), "ke_end": float(ke[-1]), "ke_max": float(ke.max()),
                "ke_rate": float(rate * tau), "growth_rate": growth["rate"],
                "growth_frequency": growth["frequency"], "growth_spread": growth["spread"],
                "growth_window": growth["window"], "roll_amplitude": {"t": t_a, "a": amp},
                "Nu_end": float(np.nanmean(nu_t[tail])), "Nu_err": _block_error(nu_t[tail]),
                "Nu_max": float(np.nanmax(nu_t)),
                "vmax_end": float(s["vmax"][-1]), "rolls": rolls})
    out["convecting"] = bool(out["Nu_end"] > 1.05 or (rate > 0 and ke[-1] > 10 * ke[0]))
    return out


def rayleigh_benard_summary(fig: dict) -> dict:
    r"""The figures ``hybrid run CASE.toml --json`` prints for a rayleigh_benard run (growth rates in
    :math:`\chi_p/H^2`; a figure the run cannot give, e.g. a growth rate without a linear stage, is null)."""
    keys = {"Ra": "Ra", "Ra_superadiabatic": "Ra_superadiabatic", "Ra_c": "Ra_c",
            "Ra_superadiabatic_c": "Ra_superadiabatic_c", "growth_rate": "growth_rate",
            "growth_rate_linear": "growth_rate_linear", "convects": "convecting", "Nu": "Nu_end",
            "Nu_err": "Nu_err", "rolls": "rolls"}
    out = {k: fig.get(v) for k, v in keys.items()}
    return {k: None if isinstance(v, float) and not np.isfinite(v) else v for k, v in out.items()}


def validate(run: Run) -> dict:
    """The validation figures of ``run`` (a :class:`~hybrid.flows.output.Run`), by case."""
    return {"heat_conduction": heat_conduction, "couette": couette,
            "rayleigh_benard": rayleigh_benard}[run.case](run)


def _startup_json(fig: dict) -> list[dict]:
    return [{"t": s["t"], "t_nu_H2": s["t_nu_H2"], "dev": s["dev"]} for s in fig["startup"]]


#: Per case, the object ``hybrid run CASE.toml --json`` prints, from the figures of
#: :func:`validate` (percentages as in the module docstring; ``wall_offset`` the fitted
#: ``delta``, bottom and top, in length units).  A case without an entry prints its
#: scalar figures.
JSON_FIGURES = {
    "heat_conduction": lambda fig: {"dev_T": fig["dev_T"], "wall_offset": list(fig["delta"])},
    "couette": lambda fig: {"startup": _startup_json(fig), "steady": fig["dev_u"],
                            "heating": fig["dev_heating"], "wall_offset": list(fig["delta"])},
    "rayleigh_benard": rayleigh_benard_summary,
}


def json_figures(case: str, fig: dict) -> dict:
    """The validation figures of a run of ``case`` for ``hybrid run --json`` (see :data:`JSON_FIGURES`)."""
    if case in JSON_FIGURES:
        return JSON_FIGURES[case](fig)
    return {k: v for k, v in fig.items() if isinstance(v, (bool, int, float, str))}


def conduction_case(text: str, cfg, diffusion_times: float) -> str:
    """A Rayleigh-Benard case file's ``text`` (parsed: ``cfg``) narrowed to 8 spacings (no roll fits:
    the conduction state is linearly stable), without seed or noise, run for ``diffusion_times``
    :math:`H^2/\\chi` (:math:`\\chi = \\kappa/\\rho c_v`, the engine's), 50 snapshots."""
    steps = int(round(diffusion_times * cfg.height ** 2 / cfg.fluid.chi / cfg.run.dt))
    for key, val in (("width", "8.0"), ("amplitude", "0.0"), ("noise", "0.0"), ("steps", str(steps)),
                     ("snapshot_every", str(max(1, steps // 50)))):
        text, n = re.subn(rf"^{key}\s*=.*$", f"{key} = {val}", text, flags=re.M)
        if n > 1 or (n == 0 and key != "noise"):
            raise ValueError(f"{cfg.source}: expected one '{key} =' line, found {n}")
    return text


def row_zigzag(d: np.ndarray) -> float:
    r"""The largest row-alternating part of per-row displacements ``d`` (rows in order):
    :math:`\max_n |d_n - (d_{n-1} + d_{n+1})/2|/2` over the inner rows, which is :math:`|A|` for
    :math:`d_n = A(-1)^n` and zero for a displacement linear in the row index (rows moving or
    stretching together).  The lattice's row-pairing mode (alternate rows up and down) shows here."""
    d = np.asarray(d, dtype=np.float64)
    if d.size < 3:
        return 0.0
    return float(np.abs(d[1:-1] - 0.5 * (d[:-2] + d[2:])).max() / 2.0)


def stationarity(run: Run) -> dict:
    """How far a run that starts in a steady state leaves it.  Over all snapshots from the first:
    the largest fluid speed (``v``, in :math:`\\chi_p/H`), change of a row-mean temperature
    (``T``, in dT) and density (``rho``, in the mean density), particle displacement (``x``, in
    spacings); ``*_late``: the same over the second half, from the snapshot at half time (what
    is left once the start's relaxation to the discrete steady state is over);
    ``speed_growth``: the growth rate of the largest speed over the last 40 % of the run (a fit
    of its logarithm, in :math:`\\chi_p/H^2`: a mode that grows from round-off shows here);
    ``zigzag``: the largest :func:`row_zigzag` of the row-mean vertical displacements from the
    start (spacings), the rows' pairing mode;
    ``t_over_diffusion``: the run's length in :math:`H^2/\\chi`."""
    ref, fl = run.reference, run.fluid
    H, dT, spacing = ref["H"], ref["dT"], run.config["channel"]["spacing"]
    first = run.snapshot(run.steps[0])
    rows = np.unique(np.round(first["x"][fl, 1], 6), return_inverse=True)[1]   # by initial row
    count = np.bincount(rows)

    def changes(start: dict, steps) -> dict:
        T0 = np.bincount(rows, start["kT"][fl]) / count
        rho0 = np.bincount(rows, start["rho"][fl]) / count
        out = {"v": 0.0, "T": 0.0, "x": 0.0, "rho": 0.0, "zigzag": 0.0}
        for step in steps:
            s = run.snapshot(step)
            d = s["x"][fl] - start["x"][fl]
            d[:, 0] -= run.box[0] * np.round(d[:, 0] / run.box[0])
            for key, val in (("v", np.linalg.norm(s["v"][fl], axis=1).max() / (ref["chi_p"] / H)),
                             ("T", np.abs(np.bincount(rows, s["kT"][fl]) / count - T0).max() / dT),
                             ("x", np.linalg.norm(d, axis=1).max() / spacing),
                             ("rho", np.abs(np.bincount(rows, s["rho"][fl]) / count - rho0).max()
                              / run.config["fluid"]["rho"]),
                             ("zigzag", row_zigzag(np.bincount(rows, d[:, 1]) / count) / spacing)):
                out[key] = max(out[key], float(val))
        return out

    t = np.array([run.snapshot(st)["t"] for st in run.steps])
    speed = np.array([np.linalg.norm(run.snapshot(st)["v"][fl], axis=1).max() for st in run.steps])
    late = (t >= 0.6 * t[-1]) & (speed > 0)
    mid = len(run.steps) // 2
    out = changes(first, run.steps[1:])
    out.update({f"{k}_late": v for k, v in changes(run.snapshot(run.steps[mid]), run.steps[mid + 1:]).items()})
    out["speed_growth"] = (float(np.polyfit(t[late], np.log(speed[late]), 1)[0] * ref["diffusion_time"])
                           if late.sum() > 2 else float("nan"))
    out["t_over_diffusion"] = float(run.times[-1] * run.config["fluid"]["chi"] / H ** 2)
    return out
