r"""The coupled Couette's SPH zone alone: a sheared column whose ghost rows carry MD-like noise.

Why: in ``hybrid demo coupled-couette`` the SPH zone's own viscosity (mid-plane pair momentum
flux over the slope of its rows' mean velocity, ``coupling.experiments``) stands about 9 %
above its law.  This column has the zone's geometry (12 x 12 fluid rows, Lucy, dr = 2.5, the
coupling step 0.08, the MD transport law) with no MD: ghost rows at rest, the top wall at
``u_top``.  The ghosts' velocities may be given the MD's thermal noise as an Ornstein-Uhlenbeck
process (``--noise`` standard deviation, ``--tau`` correlation time; ``--rho-noise`` for
their densities, ``--follow`` to move the rows with their mean y-velocity), and the fluid a frozen
random displacement at the start (``--disorder``).  Per block of ``--block`` samples
it reports (reduced units):

* ``eta_pair``: the pair flux across the mid-plane over the slope of the row means (the
  coupled run's estimator);
* ``eta_total``: the same with the convective (Reynolds) flux
  :math:`\sum_i m_i\,\delta v_{x,i} v_{y,i}/(L_x H)` of the fluid's velocity fluctuations added;
* ``eta_wall``: the momentum the top wall hands the fluid per area and time over the slope;
* ``eta_pressure``: the share of ``eta_pair`` that the pressure pairs carry (the same flux with
  every velocity set to zero: the pair viscosity is linear in the velocities, the pressure
  terms do not depend on them);
* the fluid's disorder: the RMS height of its particles about their rows' mean heights;

with block means and standard errors.  ``--static`` instead evaluates the pair viscosity
alone on a linear shear :math:`v_x = \dot\gamma y` of particles displaced by ``--disorder``
(the lattice's consistency against a disordered set's), averaged over ``--blocks`` sets.

    python examples/sph_zone_column.py --noise 0.2 --tau 2 --u-top 0.5
    python examples/sph_zone_column.py --static --disorder 0.1
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from coupling.analysis import mean_err
from coupling.channel import md_transport
from coupling.sph_zone import SPHZone
from hybrid.core.kernels import WeightFunction
from sph import PAPER, SPHParams

NX, NY, S, Y_I, H_STEP = 12, 12, 1.0, 20.0, 0.08


def zone(pb: float, u_top: float, viscosity: str) -> SPHZone:
    """The coupled Couette's SPH zone (``coupling.channel.ChannelParams`` defaults)."""
    params = SPHParams(WeightFunction("lucy", 2.5, 2), PAPER, md_transport(), viscosity=viscosity,
                       background_pressure=pb)
    return SPHZone(params, S, NX, NY, Y_I, 1.0, 1.0, 1.0, u_top)


def static(args) -> dict:
    """Pair-viscosity flux of a linear shear over its rate, on displaced sets (no dynamics)."""
    rng = np.random.default_rng(args.seed)
    z = zone(args.pb, 0.0, args.viscosity)
    x0 = z.x.copy()
    y_mid = Y_I + NY * S / 2
    eta = []
    for _ in range(args.blocks):
        z.x = x0 + rng.normal(0.0, args.disorder, x0.shape)
        y = z.x[:, 1] + z.y0
        z.v[:] = 0.0
        base = z.plane_flux(y_mid)[0][0]
        z.v[:, 0] = 0.01 * (y - y_mid)
        eta.append(-(z.plane_flux(y_mid)[0][0] - base) / (NX * S) / 0.01)
    m, e = mean_err(np.array(eta))
    return {"eta_pair": float(m), "eta_pair_err": float(e), "law": float(md_transport().eta)}


def column(args) -> dict:
    """Run the column; block means of the estimators (module docstring)."""
    rng = np.random.default_rng(args.seed)
    z = zone(args.pb, args.u_top, args.viscosity)
    g, fl = z.ghost_index, z.fluid
    ng = len(g)
    H = NY * S
    y = z.x[:, 1] + z.y0
    z.v[fl, 0] = args.u_top * (y[fl] - Y_I) / H
    z.x[fl] += rng.normal(0.0, args.disorder, (fl.sum(), 2))
    gu, grho = np.zeros((ng, 2)), np.zeros(ng)
    a = np.exp(-H_STEP / args.tau)
    yc = Y_I + (np.arange(NY) + 0.5) * S
    sel = (yc <= Y_I + H - 2.5) & (yc >= Y_I + args.fit_lo)
    row = np.repeat(np.arange(NY), NX)  # lattice row of each fluid particle (rows first)
    L = NX * S
    samples = []
    n_eq = args.equilibrate
    n_total = n_eq + args.blocks * args.block * args.every
    for k in range(n_total):
        if args.noise > 0:
            gu = a * gu + np.sqrt(1 - a * a) * rng.normal(0.0, args.noise, (ng, 2))
        if args.rho_noise > 0:
            grho = a * grho + np.sqrt(1 - a * a) * rng.normal(0.0, args.rho_noise, ng)
        z.set_ghosts(1.0 + grho, gu, np.ones(ng), args.follow)
        book = z.step(H_STEP)
        if k < n_eq or k % args.every:
            continue
        flux = -z.plane_flux(Y_I + H / 2)[0][0] / L
        v = z.v.copy()
        z.v[:] = 0.0  # the pressure pairs' share: the same positions and energies at rest
        press = -z.plane_flux(Y_I + H / 2)[0][0] / L
        z.v[:] = v
        yy = z.x[fl, 1] + z.y0
        r = np.clip(((yy - Y_I) / S).astype(int), 0, NY - 1)
        um = np.bincount(r, z.v[fl, 0], NY) / np.maximum(np.bincount(r, minlength=NY), 1)
        slope = np.polyfit(yc[sel], um[sel], 1)[0]
        dvx = z.v[fl, 0] - np.interp(yy, yc, um)
        reynolds = -float(z.m[fl] @ (dvx * z.v[fl, 1])) / (L * H)
        wall = book[3] / (H_STEP * L)
        ymean = np.bincount(row, yy, NY) / NX
        disorder = float(np.sqrt(np.mean((yy - ymean[row]) ** 2)))
        samples.append((flux, flux + reynolds, wall, press, slope, disorder))
    b = np.array(samples).reshape(args.blocks, args.block, 6).mean(axis=1)
    out = {}
    for name, col in (("eta_pair", b[:, 0]), ("eta_total", b[:, 1]), ("eta_wall", b[:, 2]),
                      ("eta_pressure", b[:, 3])):
        m, e = mean_err(col / b[:, 4])
        out[name], out[name + "_err"] = float(m), float(e)
    for name, col in (("slope", b[:, 4]), ("disorder", b[:, 5])):
        m, e = mean_err(col)
        out[name], out[name + "_err"] = float(m), float(e)
    out["law"] = float(md_transport().eta)
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pb", type=float, default=0.0, help="background pressure P_b")
    ap.add_argument("--u-top", type=float, default=0.5, help="top wall speed (shear rate u_top/12)")
    ap.add_argument("--noise", type=float, default=0.0, help="ghost velocity noise, standard deviation")
    ap.add_argument("--rho-noise", type=float, default=0.0, help="ghost density noise, standard deviation")
    ap.add_argument("--follow", action="store_true", help="ghost rows follow their mean y-velocity")
    ap.add_argument("--tau", type=float, default=2.0, help="ghost noise correlation time")
    ap.add_argument("--disorder", type=float, default=0.0, help="initial random displacement, sd")
    ap.add_argument("--fit-lo", type=float, default=0.0, help="lowest row centre of the slope fit, above y_I")
    ap.add_argument("--viscosity", default="pair", help="viscous form (sph.SPHParams)")
    ap.add_argument("--equilibrate", type=int, default=1500, help="steps before sampling")
    ap.add_argument("--blocks", type=int, default=8)
    ap.add_argument("--block", type=int, default=60, help="samples per block")
    ap.add_argument("--every", type=int, default=5, help="steps between samples")
    ap.add_argument("--seed", type=int, default=3)
    ap.add_argument("--static", action="store_true", help="pair viscosity of a linear shear, no dynamics")
    args = ap.parse_args(argv)
    out = static(args) if args.static else column(args)
    print(json.dumps({"args": vars(args), **out}))


if __name__ == "__main__":
    main()
