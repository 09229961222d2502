r"""Initiation strain of ``hybrid demo crack`` against the strain rate, extrapolated to rate -> 0.

While the tip runs its first 5 sigma the grips keep pulling, so the initiation strain
(the grip strain when the tip is 5 sigma beyond the seed tip) exceeds the strain at which
the crack first advanced by about rate x delay.  :func:`run_rates` runs the demo's seeds
(:class:`hybrid.crack.SeedRun`: the demo's protocol and random streams) at each rate only
until the tip is past initiation, and fits both figures (``eps_advance``, the tip one
lattice spacing ahead, and ``eps_init``; :func:`hybrid.crack.analyse`) linearly in the
rate, weighted by their standard errors over the seeds:

.. math:: \epsilon(\dot\epsilon) = \epsilon_0 + \tau\,\dot\epsilon

The intercept eps_0 is the strain to set beside the rate-free bracket [eps_G, eps_+]; tau
the delay (time units) between the strain that starts the crack and the figure's event.
At kT = 0 a trapped tip whose barrier vanishes as the ramp passes eps_+ is a slow passage
through a saddle-node, whose delay grows as rate^(-1/3): the overshoot goes as rate^(2/3)
(:data:`POWERS`), and both laws are fitted.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from hybrid.crack import ADVANCE, CrackParams, SeedRun, analyse, build_strip, crystal, lattice

FIGURES = ("eps_advance", "eps_init", "eps_zero_stress")


def seed_figures(p: CrackParams, strip, k: int, past: float = 2.0) -> dict:
    """eps_advance, eps_init and eps_zero_stress (:func:`hybrid.crack.analyse`) of seed ``k``,
    its run stopped ``past`` sigma beyond initiation."""
    run = SeedRun(p, strip, k)
    while run.phase != "done":
        run.advance()
        if run.phase == "load" and run.samples and run.rows["tip_x"][-1] >= run.tip0 + ADVANCE + past:
            break
    rows = {key: np.asarray(v, dtype=float) for key, v in run.rows.items()}
    rows["residual"] = np.zeros_like(rows["t"])  # the ledger is not wanted here
    got = analyse(rows, run.tip0, strip)
    return {key: got[key] for key in FIGURES}


def mean_err(v) -> tuple[float, float]:
    """Mean and its standard error over the seeds."""
    v = np.asarray(v, dtype=float)
    return float(v.mean()), (float(v.std(ddof=1) / np.sqrt(len(v))) if len(v) > 1 else float("nan"))


def extrapolate(rates, means, errs, power: float = 1.0) -> dict:
    """Weighted least squares of the means against rate**power: intercept ``eps_0``, slope
    ``tau`` (a delay for power 1), their standard errors and chi^2 (with its degrees of freedom)."""
    r, m, s = (np.asarray(a, dtype=float) for a in (rates, means, errs))
    r = r ** power
    unweighted = not np.all(np.isfinite(s) & (s > 0))  # one seed: the scatter about the line instead
    if unweighted:
        s = np.ones_like(m)
    w = 1 / s
    a = np.column_stack([np.ones_like(r), r]) * w[:, None]
    coef = np.linalg.lstsq(a, m * w, rcond=None)[0]
    cov = np.linalg.inv(a.T @ a)
    chi2 = float((((m - coef[0] - coef[1] * r) / s) ** 2).sum())
    if unweighted:
        cov = cov * (chi2 / (len(r) - 2) if len(r) > 2 else float("nan"))
        chi2 = float("nan")
    return {"eps_0": float(coef[0]), "eps_0_err": float(np.sqrt(cov[0, 0])), "tau": float(coef[1]),
            "tau_err": float(np.sqrt(cov[1, 1])), "chi2": chi2, "dof": len(r) - 2}


def run_rates(p: CrackParams, rates, say=lambda msg: None, solid=None) -> dict:
    """Every seed's figures at each rate (``p`` with ``strain_rate`` replaced), their means and,
    with two rates or more, the extrapolations (:func:`extrapolate`); the strip laid on the
    run's-kT lattice as the demo's (:func:`hybrid.crack.crystal` of ``solid``)."""
    strip = build_strip(p, lattice(crystal(p, solid, say)[0]))
    out = {"rates": list(rates), "seeds": {}, "mean": {}, "err": {}, "fits": {}}
    for rate in rates:
        q = replace(p, strain_rate=rate)
        rows = []
        for k in range(p.seeds):
            rows.append(seed_figures(q, strip, k))
            say(f"rate {rate:g} seed {k}: " + ", ".join(f"{key} {rows[-1][key]:.5f}" for key in FIGURES))
        for key in FIGURES:
            out["seeds"].setdefault(key, []).append([r[key] for r in rows])
            m, e = mean_err(out["seeds"][key][-1])
            out["mean"].setdefault(key, []).append(m)
            out["err"].setdefault(key, []).append(e)
    if len(rates) >= 2:
        out["fits"] = fits(out)
    return out


#: Laws of the overshoot: linear (a fixed delay) and a slow passage through a saddle-node
#: (the trapped tip's barrier vanishing at eps_+ with the ramp: delay ~ rate^(-1/3)).
POWERS = {"linear": 1.0, "saddle-node": 2.0 / 3.0}


def fits(res: dict) -> dict:
    """:func:`extrapolate` of every figure of :func:`run_rates`'s ``res`` under each law of :data:`POWERS`."""
    return {law: {key: extrapolate(res["rates"], res["mean"][key], res["err"][key], power)
                  for key in FIGURES} for law, power in POWERS.items()}
