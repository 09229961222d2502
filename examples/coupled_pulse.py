r"""A compression pulse from the SPH zone through the band into the MD zone: reflected energy vs wavelength.

Acceptance item 4 of the coupling issue.  The channel has a tall SPH zone (``--sph-rows``)
above an MD zone (``--md-height``) with an adiabatic (specular) outer wall.  After
equilibration at rho = kT = 1, a single compression hump of length :math:`\lambda` moving
down is laid into the SPH fluid:

.. math::
    \frac{\delta\rho}{\rho} = A\sin^2\!\Big(\pi\frac{y - y_0}{\lambda}\Big),\quad
    u_y = -c\,\frac{\delta\rho}{\rho},\quad \delta e = \frac{P}{\rho^2}\,\delta\rho\quad
    (y_0 \le y \le y_0 + \lambda),

by displacing the fluid rows, :math:`\xi(y) = -\int\delta\rho/\rho\,dy`.  The displacement
compresses the rows, the velocity makes the hump a simple wave running down, and the
energy change is the isentropic one.  Row by row (averaged over x) the down- and
up-running Riemann amplitudes are

.. math::
    D = \tfrac12(\delta P/\rho c - u_y),\qquad U = \tfrac12(\delta P/\rho c + u_y),

and the acoustic energy of each is :math:`\rho c\,l_x \sum_{rows} s\,(\cdot)^2`.  The reflected energy
fraction is :math:`\sum U^2` at the time ``t_meas = (gap + lambda + 2 dr)/c``, when the
reflection's tail is ``dr`` above the band and its front has not yet reached the top
wall or met the echo from the MD floor.  It is divided by :math:`\sum D^2` at the start.
Both sums are taken over the SPH rows more than ``dr`` above the interface.  The noise
is removed with a twin run without a pulse from the same state (same seed): either by
subtracting its sum (unbiased, noisy), or by summing the squared row-wise difference of
the two runs' amplitudes.  The second has less noise but is biased upward, because the
twins' thermal noise decorrelates (MD chaos).  Both are reported as means over
``--runs`` seeds with standard errors.

Example::

    python examples/coupled_pulse.py --wavelengths 5 10 20 --runs 4
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np

from coupling.channel import ChannelParams, CoupledChannel
from coupling.md_zone import OuterWall
from coupling.walls import fit_boundary_force


def rows_of(ch):
    s, p = ch.sph, ch.params
    fl = s.fluid
    y = s.x[fl, 1] + s.y0
    k = np.clip(((y - p.y_interface) / p.spacing).astype(int), 0, p.sph_rows - 1)
    return fl, y, k


def riemann(ch, rho0, c0, P0):
    """Row-averaged (D, U) amplitudes of the SPH fluid rows (module doc).

    Rows are Lagrangian, the particles of one initial lattice row: the hump displaces
    rows by up to ``A lambda / 2``, which would empty fixed height bins.
    """
    p = ch.params
    f = ch.sph.fields()
    k = np.arange(f["y"].size) // p.nx  # the lattice row each fluid particle started in
    n = np.bincount(k, minlength=p.sph_rows)
    dP = np.bincount(k, f["P"], p.sph_rows) / n - P0
    uy = np.bincount(k, f["u"][:, 1], p.sph_rows) / n
    a = dP / (rho0 * c0)
    return 0.5 * (a - uy), 0.5 * (a + uy)


def launch(ch, lam, amp, y0, c0):
    """Lay the down-running compression hump into the SPH fluid (module doc)."""
    s, p = ch.sph, ch.params
    fl, y, _ = rows_of(ch)
    sfrac = np.clip((y - y0) / lam, 0.0, 1.0)
    drho = amp * np.sin(np.pi * sfrac) ** 2
    # xi(y) = -int_{y0}^{y} drho dy: the rows above the hump move down by A lam/2
    integral = amp * lam * (sfrac / 2 - np.sin(2 * np.pi * sfrac) / (4 * np.pi))
    s.x[fl, 1] -= integral
    P = np.asarray(p.eos.pressure(p.rho, s.e[fl]))
    s.e[fl] += P / p.rho * drho  # de = (P / rho^2) d rho, isentropic
    s.v[fl, 1] += -c0 * drho


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--wavelengths", type=float, nargs="+", default=[5.0, 10.0, 20.0])
    ap.add_argument("--runs", type=int, default=4)
    ap.add_argument("--amplitude", type=float, default=0.02)
    ap.add_argument("--window", type=float, default=0.1, help="ghost window (must follow the wave)")
    ap.add_argument("--md-height", type=float, default=30.0)
    ap.add_argument("--sph-rows", type=int, default=44)
    ap.add_argument("--interval", type=int, default=20)
    ap.add_argument("--ghost-rows", default="follow", help="fixed or follow (default follow)")
    args = ap.parse_args(argv)
    bf = fit_boundary_force(1.0, 1.0)
    base = ChannelParams(nx=12, md_height=args.md_height, sph_rows=args.sph_rows, buffer=3.0,
                         window=args.window, interval=args.interval, outer=OuterWall("specular"),
                         ghost_rows=args.ghost_rows)
    eos = base.eos
    e0 = float(CoupledChannel(base, bf, thermalize=0).sph.energy(1.0, 1.0))
    rho0, c0, P0 = 1.0, float(eos.sound_speed(1.0, e0)), float(eos.pressure(1.0, e0))
    print(f"sound speed c = {c0:.3f}, P = {P0:.3f}; dr = {base.dr}, coupling step h = {base.h:g}, "
          f"ghost window {args.window:g}, ghost rows {args.ghost_rows}, amplitude {args.amplitude:g}")
    gap = 6.0  # hump front starts this far above the interface
    print("  lambda   lambda/dr   incident    reflected fraction:  energy difference   amplitude difference")
    for lam in args.wavelengths:
        t_meas = (gap + lam + 2 * base.dr) / c0  # the reflection's tail is dr above the band
        top = args.sph_rows * base.spacing
        if lam + 3 * base.dr > top or 2 * args.md_height < lam + 2 * base.dr:
            print(f"  {lam:6.1f}: channel too short for this wavelength (reflection would reach the top "
                  f"wall or meet the echo of the MD floor); skipped")
            continue
        inc, ref = [], []
        for k in range(args.runs):
            out = []
            for pulse in (True, False):
                p = replace(base, seed=1 + k)
                ch = CoupledChannel(p, bf)
                ch.run(int(round(20.0 / p.h)))
                y0 = p.y_interface + gap
                if pulse:
                    launch(ch, lam, args.amplitude, y0, c0)
                D, U = riemann(ch, rho0, c0, P0)
                ch.run(int(round(t_meas / p.h)))
                D1, U1 = riemann(ch, rho0, c0, P0)
                out.append((D, U1))
            above = np.arange(base.sph_rows) * base.spacing >= base.dr
            (Dp, Up), (Dn, Un) = out
            inc.append(np.sum(Dp[above] ** 2) - np.sum(Dn[above] ** 2))
            ref.append((np.sum(Up[above] ** 2) - np.sum(Un[above] ** 2),
                        np.sum((Up - Un)[above] ** 2)))
        inc, ref = np.array(inc), np.array(ref)
        se = (lambda a: a.std(ddof=1) / np.sqrt(a.size)) if args.runs > 1 else (lambda a: 0.0)
        f1, f2 = ref[:, 0] / inc, ref[:, 1] / inc
        print(f"  {lam:6.1f}   {lam / base.dr:6.1f}   {inc.mean():.3e}   {f1.mean():+.3f} +- {se(f1):.3f}"
              f"        {f2.mean():.3f} +- {se(f2):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
