r"""Coupled MD + SPH channel at equilibrium (rho = 1, kT = 1): uniformity, edge dip, ghost noise.

Acceptance item 1 of the coupling issue.  Both walls are at kT = 1 and at rest (diffuse MD
wall, SPH boundary particles), and the channel is run for ``--blocks`` x ``--block-time``.
It prints the mean density and temperature of five regions (MD interior, the MD under
the ghost rows, the MD buffer, the SPH next to the interface, the SPH interior) with
block errors, their largest relative difference (goal: 2%), the density dip below the
band edge, and the ledger balance.

It also measures the noise that sets the ghost averaging window.  For every ghost it
records the one-interval sample of kT and u_x (before averaging).  From their spread
:math:`\sigma_1` and integrated correlation time :math:`\tau_{int}` (blocking,
:func:`hybrid.core.stats.block_average`), a window of time constant
:math:`\tau_w` leaves the noise :math:`\sigma_1\sqrt{\tau_{int}/\tau_w}`.  The example prints
the window that gets 2% noise in kT and 0.02 in u.  It checks the prediction against the
measured spread of the windowed fields.

Example (about 2 minutes on one core)::

    python examples/coupled_equilibrium.py --blocks 10 --block-time 100
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np

from tqdm.auto import tqdm

from coupling.analysis import mean_err
from coupling.channel import CoupledChannel
from coupling.experiments import EquilibriumDemo, run_blocks
from coupling.sampling import ghost_fields
from coupling.walls import fit_boundary_force
from hybrid.core.stats import block_average


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--blocks", type=int, default=10)
    ap.add_argument("--block-time", type=float, default=100.0)
    ap.add_argument("--window", type=float, default=2.0)
    ap.add_argument("--ghost-rows", default="follow", help="fixed or follow (default follow)")
    args = ap.parse_args(argv)
    demo = EquilibriumDemo(blocks=args.blocks, block_time=args.block_time)
    p = replace(demo.channel, md_height=20.0, window=args.window, ghost_rows=args.ghost_rows)
    print("fitting the MD edge force (g(r) + 3 slab refinements) ...")
    bf = fit_boundary_force(1.0, 1.0)
    ch = CoupledChannel(p, bf)
    raw_T, raw_u, win_T, win_u = [], [], [], []

    def record(c):
        f = ghost_fields(c.last_sample, 2)
        raw_T.append(f["kT"])
        raw_u.append(f["u"][:, 0])
        g = c.ghost_fields()
        win_T.append(g["kT"])
        win_u.append(g["u"][:, 0])

    total = int(round((demo.warmup + args.blocks * args.block_time) / p.h))
    with tqdm(total=total, desc="coupled equilibrium", unit="step") as bar:
        ch.run(int(round(demo.warmup / p.h)), bar=bar)
        res = run_blocks(ch, args.blocks, args.block_time, bar, callback=record)
    md, sph = res["md"], res["sph"]
    lo = p.band[0]
    regions = {"MD interior": (md, (md["y"] >= bf.d_max + 1.0) & (md["y"] < lo)),
               "MD under the ghost rows": (md, (md["y"] >= lo) & (md["y"] < p.y_interface)),
               "MD buffer": (md, (md["y"] >= p.y_interface) & (md["y"] < ch.md.y_edge - bf.d_max)),
               "SPH next to the interface": (sph, sph["y"] < p.y_interface + p.dr),
               "SPH interior": (sph, (sph["y"] >= p.y_interface + p.dr) & (sph["y"] <= p.y_top - p.dr))}
    print(f"\nequilibrium rho = 1, kT = 1: {args.blocks} blocks of {args.block_time:g}, window {p.window:g}, "
          f"ghost rows {p.ghost_rows}")
    rhos, kTs = [], []
    for name, (zone, sel) in regions.items():
        r, re = mean_err(np.nanmean(zone["rho"][:, sel], axis=1))
        t, te = mean_err(np.nanmean(zone["kT"][:, sel], axis=1))
        rhos.append(r)
        kTs.append(t)
        print(f"  {name:28s} rho {r:.4f} +- {re:.4f}   kT {t:.4f} +- {te:.4f}")
    print(f"  largest difference between regions: rho {100 * (max(rhos) - min(rhos)) / np.mean(rhos):.2f}%,"
          f" kT {100 * (max(kTs) - min(kTs)) / np.mean(kTs):.2f}%  (goal: 2%)")
    dens = md["rho"].mean(0)
    y = md["y"]
    interior = rhos[0]
    print("  density below the band edge / MD interior (edge at y_e = %.2f):" % ch.md.y_edge)
    for k in np.flatnonzero((y > ch.md.y_edge - 2.0) & (y < ch.md.y_edge)):
        print(f"    y_e - y = {ch.md.y_edge - y[k]:.2f}: {dens[k] / interior:.3f}")
    print("  ledger balance:", ", ".join(f"{k} {v:.1e}" for k, v in ch.balance().items()))
    _noise(np.array(raw_T), np.array(raw_u), np.array(win_T), np.array(win_u), p)
    return 0


def _noise(raw_T, raw_u, win_T, win_u, p) -> None:
    """Per-ghost spread and correlation time of one-interval samples; the window they imply."""
    print(f"\nghost noise (one coupling interval h = {p.h:g}, {raw_T.shape[1]} ghosts, mean over ghosts):")
    for name, raw, win, goal in (("kT", raw_T, win_T, 0.02), ("u_x", raw_u, win_u, 0.02)):
        s1, tau = [], []
        for g in range(raw.shape[1]):
            est = block_average(raw[:, g], min_blocks=32)
            var = raw[:, g].var()
            s1.append(np.sqrt(var))
            tau.append(0.5 * p.h * est.err ** 2 * raw.shape[0] / var)
        s1, tau = float(np.mean(s1)), float(np.mean(tau))
        need = tau * (s1 / goal) ** 2
        pred = s1 * np.sqrt(tau / p.window)
        print(f"  {name:4s} sigma_1 = {s1:.4f}, tau_int = {tau:.3f}: window for noise {goal:g}: "
              f"{need:.2f}; with window {p.window:g}: predicted {pred:.4f}, measured "
              f"{float(np.mean(win.std(axis=0))):.4f}")
    print("  (the measured windowed spread includes the zone's physical temperature fluctuation, which"
          " no window removes)")


if __name__ == "__main__":
    sys.exit(main())
