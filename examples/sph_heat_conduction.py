"""Heat conduction between fixed walls at kT_hot and kT_cold: the SPH API on the paper's first test.

A 2D ideal gas (P V = E = N kT, c_v = 1) with constant conductivity kappa and shear
viscosity eta (to damp the pressure waves of the start) fills a channel, periodic along
x, between two walls of boundary particles two weight-function ranges deep (Lucy's
function, dr = 2.5 spacings), held at kT_hot (bottom) and kT_cold (top).  The gas starts
at rest at the mean temperature and unit density.  The walls' lattice densities are
those of the steady state, rho_wall = P / kT_wall with P = ln-mean of the wall
temperatures (uniform pressure, linear kT and the gas's own mass), so that each wall
pushes with the fluid's pressure.  With constant kappa the steady continuum solution is
linear in y between the walls, whatever the density profile (which adjusts to uniform
pressure).  The script prints the temperature profile in bins of one spacing and its
largest deviation from the straight line through the wall temperatures at the fluid's
edges (y = 0 and y = H, half a spacing outside the first and last fluid rows), in the
interior (more than dr from either wall), as a fraction of kT_hot - kT_cold.

    python examples/sph_heat_conduction.py                      # ~10 s: 2.5% (ny = 20)
    python examples/sph_heat_conduction.py --ny 40 --time 1200  # ~40 s: 1.4%

Measured: the profile is linear in the interior but meets each wall with a jump of
about 0.6 spacings times the gradient (the kernel smooths the kink between the
uniform wall and the fluid), so the deviation falls as dr/H: 2.5% of the
temperature difference for H = 20 spacings, 1.4% for H = 40.
"""

from __future__ import annotations

import argparse

import numpy as np

from hybrid.core.kernels import WeightFunction
from sph import IdealGas2D, SPHParams, SPHSimulation, Transport, channel


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--nx", type=int, default=8, help="fluid particles per row (default 8)")
    ap.add_argument("--ny", type=int, default=20, help="fluid rows (default 20)")
    ap.add_argument("--kT-hot", type=float, default=1.2, help="bottom wall (default 1.2)")
    ap.add_argument("--kT-cold", type=float, default=0.8, help="top wall (default 0.8)")
    ap.add_argument("--kappa", type=float, default=2.0, help="conductivity (default 2)")
    ap.add_argument("--eta", type=float, default=0.5, help="shear viscosity (default 0.5)")
    ap.add_argument("--time", type=float, default=300.0, help="run length (default 300)")
    ap.add_argument("--dt", type=float, default=0.1, help="time step (default 0.1)")
    args = ap.parse_args(argv)

    W = WeightFunction("lucy", 2.5, 2)
    mean = 0.5 * (args.kT_hot + args.kT_cold)
    th, tc = args.kT_hot, args.kT_cold
    pressure = (th - tc) / np.log(th / tc) if th != tc else th  # rho = 1 on average
    state = channel(W, args.nx, args.ny, 1.0, rho=1.0, e=mean, kT_bottom=th, kT_top=tc,
                    rho_bottom=pressure / th, rho_top=pressure / tc)
    params = SPHParams(W, IdealGas2D(), Transport(eta=args.eta, kappa=args.kappa))
    sim = SPHSimulation(state, params, args.dt)
    print(f"N = {state.fluid.sum()} fluid + {state.boundary.sum()} wall particles, dt = {args.dt} "
          f"(stable estimate {sim.limit.dt:.3g}, {sim.limit.limiting}), diffusion time "
          f"H^2/chi = {args.ny ** 2 / args.kappa:.0f}")
    sim.run(int(round(args.time / args.dt)), progress=True)

    f = sim.fields()
    y0 = state.x[state.boundary, 1].min() + (np.ceil(2 * W.dr) - 0.5)  # fluid's lower edge
    y = state.x[:, 1] - y0
    fl = state.fluid
    H = float(args.ny)
    exact = args.kT_hot + (args.kT_cold - args.kT_hot) * y / H
    bins = np.floor(y[fl]).astype(int)
    prof = np.bincount(bins, f.kT[fl]) / np.maximum(np.bincount(bins), 1)
    centre = np.arange(prof.size) + 0.5
    line = args.kT_hot + (args.kT_cold - args.kT_hot) * centre / H
    print(" y/H     kT      linear")
    for c, t, lin in zip(centre, prof, line):
        print(f"{c / H:5.3f}  {t:7.4f}  {lin:7.4f}")
    interior = fl & (y > W.dr) & (y < H - W.dr)
    dev = np.abs(f.kT[interior] - exact[interior]).max() / abs(args.kT_hot - args.kT_cold)
    vmax = np.abs(sim.state.v[fl]).max()
    print(f"t = {sim.state.t:g}: max interior deviation from linear = {100 * dev:.2f}% of the "
          f"temperature difference; max |v| = {vmax:.2e}")


if __name__ == "__main__":
    main()
