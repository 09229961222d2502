r"""Both strips held at a grip strain below initiation: the static grip stress and where the strain goes (issue 17).

The coupled crack starts at a larger grip strain than the full strip's (README, "The coupled crack"); this
separates the static stiffness from the loading's transients.  Each seed of the full strip (``hybrid demo
crack``) or the coupled one (``hybrid demo coupled-crack``; h = 100, L = 160, a0 = 40, kT = 0.01, rate 2e-4,
the crystal of ``--solid``) is loaded to ``--hold-at`` and held ``--hold-time`` (``CrackParams(hold_at=...,
hold_time=...)``: the grips stop, the ramp profile is taken off, the full strip's loading bath no longer drags,
the seed crack stays in place).  Printed per seed and over the seeds (mean and standard error): the grip
stress averaged over the hold's last ``--average`` time units; and for the first seed the time-mean y
displacement of the atoms (and of the SPH particles) over the same window, in the columns
``--window`` (x from the first atom column; ahead of the seed crack), fitted by a line over bands of
|y - y_mid| (``strain``: the local strain; the pure MD of the coupled band is |y - y_mid| < 9.5 at the
defaults) and, for the coupled strip, the mean strain from its outer atom band (|y - y_mid| = 27) to the
grips' inner SPH rows, which the full strip's atoms bridge at its own strain.  ``--artificial-stress``:
the coupled strip's Monaghan term (default 0.3, the demo's); ``--artificial-stress-share returned``: its share of a
tension given back (:func:`sph.equations.artificial_stress_share`).

``init``: the coupled strip not held, to ``--max-strain`` (default 0.03: past initiation, before the SPH
without the artificial stress breaks up near 0.03), per seed and over them the initiation strain and the grip-stress
modulus (:func:`hybrid.coupled_crack.modulus`), at ``--artificial-stress``.

``share``: Monaghan's artificial stress on the SPH's square lattice carries :math:`k_n(\varepsilon)`
of a uniform stress's traction across a row plane (the lattice sum of its weights :math:`f^n`,
:math:`f = w(r)/w(s)`, against the stress term's, Monaghan's function at dr = 2 s, n = 4, the lattice
stretched by eps along y), so the SPH passes :math:`1 - \epsilon_{AS} k_n` of its tension.

    PYTHONPATH=. python examples/coupled_crack_held.py full --hold-at 0.01 --seeds 0 1 2 3 --solid solid01.h5
    PYTHONPATH=. python examples/coupled_crack_held.py coupled --hold-at 0.02 --seeds 0 --artificial-stress 0 \
        --solid solid01.h5
    PYTHONPATH=. python examples/coupled_crack_held.py init --artificial-stress 0 --seeds 0 1 2 3 --solid solid01.h5
    python examples/coupled_crack_held.py share
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

import hybrid.coupled_crack as cc
from hybrid.core.kernels import WeightFunction
from hybrid.crack import CrackParams, SeedRun


def share(strain: float, exponent: float = 4.0) -> float:
    """:math:`k_n`: the artificial stress's share of the yy traction on the square lattice (module docstring)."""
    W = WeightFunction("monaghan", 2.0, 2)  # in spacings: dr = 2 s (its normalisation cancels in the ratios)
    i, j = (a.ravel() for a in np.meshgrid(np.arange(-3, 4), np.arange(-3, 4)))
    keep = (i != 0) | (j != 0)
    x, y = i[keep].astype(float), j[keep] * (1.0 + strain)
    r = np.hypot(x, y)  # in spacings; Monaghan's h = dr / 2 = s
    g = -W.derivative(r) * y * y / r
    return float(((W(r) / W(1.0)) ** exponent * g).sum() / g.sum())


def fit_strain(y, u, lo, hi):
    sel = (np.abs(y) >= lo) & (np.abs(y) <= hi)
    return float(np.polyfit(y[sel], u[sel], 1)[0])


def held(a) -> dict:
    p = CrackParams(height=100.0, seeds=max(a.seeds) + 1, hold_at=a.hold_at, hold_time=a.hold_time, solid=a.solid)
    cp = cc.CoupledCrackParams(p, artificial_stress=a.artificial_stress,
                               artificial_stress_share=a.artificial_stress_share)
    _, strip_full, geo, _ = cc.prepare(cp)
    out = {"which": a.which, "hold_at": a.hold_at, "hold_time": a.hold_time, "average": a.average,
           "artificial_stress": a.artificial_stress, "seeds": a.seeds, "stress": [], "wall_s": []}
    for n_seed, seed in enumerate(a.seeds):
        t0 = time.time()
        if a.which == "full":
            run = SeedRun(p, strip_full, seed)
            X0, strip, now = strip_full.x, strip_full, (lambda: run.t)
            pos = lambda: (run.st.x, None)  # noqa: E731
        else:
            run = cc.CoupledSeedRun(cp, geo, seed)
            band = run.band
            X0, strip, now = band.X, run.strip, (lambda: band.t)
            pos = lambda: (band.x, band._views(band.y)[0])  # noqa: E731
        acc, acc_s, n = 0.0, 0.0, 0
        while run.phase != "done":
            run.advance()
            if n_seed == 0 and run.phase == "load" and run.held and now() - run.t_hold > a.hold_time - a.average:
                xa, xs = pos()
                acc, n = acc + xa, n + 1
                acc_s = acc_s + xs if xs is not None else acc_s
        t, stress = np.asarray(run.rows["t"]), np.asarray(run.rows["stress"])
        out["stress"].append(float(stress[t > t[-1] - a.average].mean()))
        out["wall_s"].append(time.time() - t0)
        print(f"{a.which} seed {seed}: held grip stress {out['stress'][-1]:.5f} at strain {run.rows['strain'][-1]:.5f}",
              flush=True)
        if n_seed == 0:
            lo, hi = a.window
            cols = (X0[:, 0] - strip.x_left > lo) & (X0[:, 0] - strip.x_left < hi)
            y, u = X0[cols, 1] - strip.y_mid, (acc / n)[cols, 1] - X0[cols, 1]
            prof = {f"atoms {b0:g}-{b1:g}": fit_strain(y, u, b0, b1) for b0, b1 in ((0, 9), (9, 20), (20, 30))}
            if a.which == "coupled":
                ys = band.Xs[:, 1] - strip.y_mid
                us = (acc_s / n)[:, 1] - band.Xs[:, 1]
                c_s = (band.Xs[:, 0] - strip.x_left > lo) & (band.Xs[:, 0] - strip.x_left < hi)
                grip = c_s & band.boundary
                inner = np.abs(ys[grip]).min()

                def opening(sel, level):  # mean u_y of the row at +level less the row at -level
                    row = sel & (np.abs(np.abs(ys) - level) < 0.5)
                    return us[row & (ys > 0)].mean() - us[row & (ys < 0)].mean()

                u_band, u_grip = opening(c_s & ~band.boundary, 27.0), opening(grip, inner)
                prof[f"sph 27-{inner:.4g} (grips' inner rows)"] = float((u_grip - u_band) / (2 * (inner - 27.0)))
            out["strain_profile"] = prof
            print("  local strain:", ", ".join(f"{k} {v:.5f}" for k, v in prof.items()), flush=True)
    m, e = cc._mean_err(out["stress"])
    out["stress_mean"], out["stress_err"] = m, e
    print(f"{a.which}: held grip stress {m:.5f} +- {e:.5f} over {len(a.seeds)} seeds")
    return out


def initiation(a) -> dict:
    p = CrackParams(height=100.0, seeds=max(a.seeds) + 1, max_strain=a.max_strain, solid=a.solid)
    cp = cc.CoupledCrackParams(p, artificial_stress=a.artificial_stress,
                               artificial_stress_share=a.artificial_stress_share)
    _, _, geo, _ = cc.prepare(cp)
    out = {"artificial_stress": a.artificial_stress, "max_strain": a.max_strain, "seeds": a.seeds,
           "eps_init": [], "modulus": [], "stopped": []}
    for seed in a.seeds:
        try:
            r, stop = cc.CoupledSeedRun(cp, geo, seed).run(), None
        except cc.SeedStopped as exc:
            r, stop = exc.partial, str(exc)
        out["eps_init"].append(float(r["eps_init"]))
        out["modulus"].append(cc.modulus(r, r["eps_init"]))
        out["stopped"].append(stop)
        print(f"seed {seed}: initiation strain {r['eps_init']:.6f}, modulus {out['modulus'][-1]:.3f}"
              + (f" (stopped: {stop})" if stop else ""), flush=True)
    for key in ("eps_init", "modulus"):
        out[f"{key}_mean"], out[f"{key}_err"] = cc._mean_err(out[key])
        print(f"{key}: {out[f'{key}_mean']:.6g} +- {out[f'{key}_err']:.2g} over {len(a.seeds)} seeds")
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("which", choices=("full", "coupled", "init", "share"))
    ap.add_argument("--hold-at", type=float, default=0.01)
    ap.add_argument("--hold-time", type=float, default=80.0)
    ap.add_argument("--average", type=float, default=50.0, help="the hold's last time units averaged over")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--artificial-stress", type=float, default=0.3)
    ap.add_argument("--artificial-stress-share", choices=("kept", "returned"), default="kept",
                    help="the coupled strip's SPH law's (sph.material.StressLaw; returned: the term's share given back)")
    ap.add_argument("--max-strain", type=float, default=0.03, help="init: the run's end")
    ap.add_argument("--window", type=float, nargs=2, default=(70.0, 140.0), help="columns of the profile [sigma]")
    ap.add_argument("--solid", default=None, help="hybrid solid props file at kT = 0.01")
    ap.add_argument("--out", default=None, help="JSON of the figures")
    a = ap.parse_args()
    if a.which == "share":
        out = {f"{e:g}": share(e) for e in (0.0, 0.01, 0.02, 0.025, 0.03)}
        for e, k in out.items():
            print(f"strain {e}: k_n {k:.4f}; epsilon 0.3 passes {1 - 0.3 * k:.4f} of the tension")
    elif a.which == "init":
        out = initiation(a)
    else:
        if not 0 < a.average <= a.hold_time:
            ap.error(f"--average: must be in (0, hold-time = {a.hold_time:g}], got {a.average}")
        out = held(a)
    if a.out:
        with open(a.out, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
