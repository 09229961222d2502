"""``hybrid eos table|show|plot|compare``: equation-of-state tables from grids of state points.

``table`` runs a grid into an HDF5 table (resuming an interrupted run) and fits
the paper's quadratic forms; ``show`` prints the fit beside the paper's
coefficients; ``plot`` draws P and E against rho; ``compare`` prints the
point-by-point differences of two tables in combined standard errors and exits
1 when any exceeds ``--threshold`` (default 3).
"""

from __future__ import annotations

import argparse
import math
import os

from hybrid.commands import add_engine_option, check_output

COEF_NAMES = {"PV/N": "p", "kT": "t", "e": "e"}


def register(esub) -> None:
    table = esub.add_parser("table", help="run a grid of state points into an HDF5 table and fit the paper's forms")
    table.add_argument("--out", required=True, help="table file (HDF5); an existing table of the same grid is resumed")
    table.add_argument("--rho", default="0.90:1.10:5", help="densities START:STOP:COUNT (default 0.90:1.10:5)")
    table.add_argument("--kT", default="0.90:1.10:3", help="temperatures START:STOP:COUNT (default 0.90:1.10:3)")
    table.add_argument("--n", type=int, default=400, help="atoms per state point (default 400)")
    table.add_argument("--steps", type=int, default=100_000, help="production steps (default 100000)")
    table.add_argument("--equil", type=int, default=10_000, help="equilibration steps (default 10000)")
    table.add_argument("--dt", type=float, default=0.002, help="time step (default 0.002)")
    table.add_argument("--seed", type=int, default=1, help="base seed; each point derives its own (default 1)")
    add_engine_option(table, mpi=False)  # grids spread by points: --workers or --scheduler, not mpirun
    where = table.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on the dask.distributed cluster with this scheduler address")
    table.add_argument("--quiet", action="store_true", help="no progress bar")
    table.set_defaults(handler=table_command,
                       on_interrupt="the finished state points are stored in the --out table; "
                                    "the same command resumes it")

    show = esub.add_parser("show", help="fitted coefficients beside the paper's, residuals in standard errors")
    show.add_argument("table", help="EOS table file")
    show.set_defaults(handler=show_command)

    plot = esub.add_parser("plot", help="P and E against rho for each T: data and fitted curves")
    plot.add_argument("table", help="EOS table file")
    plot.add_argument("-o", "--out", required=True, help="image file (PNG, PDF, SVG)")
    plot.set_defaults(handler=plot_command)

    compare = esub.add_parser("compare", help="point-by-point differences of two tables in standard errors")
    compare.add_argument("a", help="first EOS table")
    compare.add_argument("b", help="second EOS table")
    compare.add_argument("--threshold", type=float, default=3.0,
                         help="exit 1 if any |difference| exceeds this many combined standard errors (default 3)")
    compare.set_defaults(handler=compare_command)


def table_command(args: argparse.Namespace) -> int:
    from hybrid.eos.grid import GridSpec, parse_grid, run_grid

    spec = GridSpec(parse_grid(args.rho, "--rho"), parse_grid(args.kT, "--kT"), n=args.n, steps=args.steps,
                    equil=args.equil, dt=args.dt, seed=args.seed, engine=args.engine)
    check_output(args.out, "--out")
    res = run_grid(spec, args.out, workers=args.workers, scheduler=args.scheduler, progress=not args.quiet)
    t = res.table
    pts = t.points
    print(f"{args.out}: {t.n_grid} state points ({res.stored_before} already stored, {res.computed} computed "
          f"in this run) in {res.seconds:.1f} s wall; {pts['seconds'].sum():.0f} s of runs in all")
    print(f"max P_err = {pts['P_err'].max():.4f}, max E_err = {pts['E_err'].max():.5f}")
    print(format_fits(t))
    return 0


def format_fits(t) -> str:
    """The three fitted forms with uncertainties beside the paper's coefficients."""
    from hybrid.eos.fit import paper_coefficients, paper_precision

    lines = ["paper +/- is half its last printed digit; 'agrees' means |fit - paper| <= 3 err + that"]
    for form, fit in t.fits.items():
        paper, prec = paper_coefficients(form), paper_precision(form)
        lines.append(f"{fit.formula}    chi2/dof = {fit.chi2:.1f}/{fit.dof} = {fit.chi2 / fit.dof:.2f}")
        lines.append(f"  {'':4s}{'fit':>22s}{'paper':>16s}{'(fit-paper)/err':>17s}  agrees")
        for k in range(fit.coef.size):
            diff = fit.coef[k] - paper[k]
            ok = "yes" if abs(diff) <= 3 * fit.err[k] + prec[k] else "NO"
            lines.append(f"  {COEF_NAMES[form]}{k:<3d}{fit.coef[k]:12.4f} +/- {fit.err[k]:<7.4f}"
                         f"{paper[k]:8.4g} +/- {prec[k]:<6.2g}{diff / fit.err[k]:12.1f}     {ok}")
    return "\n".join(lines)


def show_command(args: argparse.Namespace) -> int:
    import numpy as np

    from hybrid.eos.table import read_table

    t = read_table(args.table)
    g = t.grid
    last = t.runs[-1]
    print(f"{args.table}: {len(t)} of {t.n_grid} state points, rho {_values(g['rho'])}, kT {_values(g['kT'])}")
    print(f"  N = {g['n']}, {g['steps']} steps (+{g['equil']} equilibration) of dt = {g['dt']:g}, "
          f"engine {g['engine']}, base seed {g['seed']}")
    print(f"  created {t.created}; {len(t.runs)} run(s), last {last['utc']} (hybrid {last['hybrid']}, "
          f"git {last['git_revision'][:12]}, lammps {last['lammps']})")
    if not t.fits:
        print("no fit yet: rerun 'hybrid eos table' with the same arguments to finish the grid")
        return 0
    print(format_fits(t))
    pts = t.points
    r = {form: fit.residuals for form, fit in t.fits.items()}
    print("residuals in standard errors (data - fit)/s:")
    print(f"  {'rho':>6s}{'kT':>6s}{'PV/N':>20s}{'E/N':>20s}{'r(PV/N)':>9s}{'r(kT)':>7s}{'r(e)':>7s}")
    for i in np.lexsort((pts["rho"], pts["kT"])):
        print(f"  {pts['rho'][i]:6.3f}{pts['kT'][i]:6.3f}"
              f"{pts['P'][i] / pts['rho'][i]:11.4f} +/- {pts['P_err'][i] / pts['rho'][i]:.4f}"
              f"{pts['E'][i]:11.4f} +/- {pts['E_err'][i]:.4f}"
              f"{r['PV/N'][i]:9.2f}{r['kT'][i]:7.2f}{r['e'][i]:7.2f}")
    return 0


def _values(v) -> str:
    return ", ".join(f"{x:g}" for x in v)


def _isotherm(p, e, rho, kT):
    """P and E/N along an isotherm from PV/N(dr, de) coefficients ``p`` and e(dr, dtau) coefficients ``e``."""
    import numpy as np

    from hybrid.eos.fit import design
    from sph.eos import E0

    energy = design(rho - 1.0, np.full_like(rho, kT - 1.0)) @ e
    return rho * (design(rho - 1.0, energy - E0) @ p), energy


def plot_command(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from hybrid.eos.table import read_table
    from sph.eos import PAPER

    t = read_table(args.table)
    t.eos()  # a table without a fit has nothing to draw: say so
    check_output(args.out, "--out")
    pts, fits = t.points, t.fits
    fig, ax = plt.subplots(2, 2, figsize=(10, 7.5), sharex=True, gridspec_kw={"height_ratios": [2.2, 1]})
    rho_fine = np.linspace(pts["rho"].min(), pts["rho"].max(), 101)
    for j, kT in enumerate(sorted(set(pts["kT"].tolist()))):
        sel = np.flatnonzero(pts["kT"] == kT)
        sel = sel[np.argsort(pts["rho"][sel])]
        c = f"C{j}"
        rho, P, P_err, E, E_err = (pts[k][sel] for k in ("rho", "P", "P_err", "E", "E_err"))
        for (p_curve, e_curve), ls in ((_isotherm(fits["PV/N"].coef, fits["e"].coef, rho_fine, kT), "-"),
                                       (_isotherm(PAPER.p, PAPER.e, rho_fine, kT), ":")):
            ax[0, 0].plot(rho_fine, p_curve, color=c, ls=ls)
            ax[0, 1].plot(rho_fine, e_curve, color=c, ls=ls)
        ax[0, 0].errorbar(rho, P, P_err, fmt="o", color=c, ms=4, capsize=3, label=f"kT = {kT:g}")
        ax[0, 1].errorbar(rho, E, E_err, fmt="o", color=c, ms=4, capsize=3, label=f"kT = {kT:g}")
        ax[1, 0].plot(rho, fits["PV/N"].residuals[sel], "o-", color=c, ms=4)
        ax[1, 1].plot(rho, fits["e"].residuals[sel], "o-", color=c, ms=4)
    ax[0, 0].plot([], [], "k-", label="fit")
    ax[0, 0].plot([], [], "k:", label="paper")
    ax[0, 0].set_ylabel("P")
    ax[0, 1].set_ylabel("E/N")
    ax[0, 0].legend(fontsize=9)
    for k, form in enumerate(("PV/N", "e")):
        fit = fits[form]
        ax[1, k].axhline(0, color="0.5", lw=0.8)
        for s in (-3, 3):
            ax[1, k].axhline(s, color="0.7", lw=0.8, ls="--")
        ax[1, k].set_ylabel(f"{form} residual / s")
        ax[1, k].set_xlabel("rho")
        ax[1, k].set_title(f"{fit.formula.split(' =')[0]} fit: chi2/dof = {fit.chi2:.1f}/{fit.dof}", fontsize=9)
    g = t.grid
    fig.suptitle(f"{os.path.basename(args.table)}: N = {g['n']}, {g['steps']} steps, {g['engine']} engine; "
                 "error bars are 1 standard error (mostly smaller than the markers)", fontsize=10)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)
    plt.close(fig)
    print(f"wrote {args.out}")
    return 0


def compare_command(args: argparse.Namespace) -> int:
    import numpy as np

    from hybrid.eos.table import read_table

    if not (math.isfinite(args.threshold) and args.threshold > 0):
        raise ValueError(f"threshold: must be > 0 (combined standard errors), got {args.threshold:g}")
    a, b = read_table(args.a), read_table(args.b)
    index_b = {(round(r, 9), round(k, 9)): i for i, (r, k) in enumerate(zip(b.points["rho"], b.points["kT"]))}
    pairs = [(i, index_b[(round(r, 9), round(k, 9))])
             for i, (r, k) in enumerate(zip(a.points["rho"], a.points["kT"])) if (round(r, 9), round(k, 9)) in index_b]
    if not pairs:
        raise ValueError(f"{args.a}, {args.b}: no state point (rho, kT) in common")
    for key in ("n", "steps", "dt", "engine"):
        if a.grid[key] != b.grid[key]:
            print(f"note: {key} differs: {a.grid[key]} in {args.a}, {b.grid[key]} in {args.b}")
    print(f"{'rho':>6s}{'kT':>6s}{'P(a)':>10s}{'P(b)':>10s}{'dP/s':>7s}{'E(a)':>10s}{'E(b)':>10s}{'dE/s':>7s}")
    zs = []
    for i, j in pairs:
        pa, pb = a.row(i), b.row(j)
        z = [(pa[q] - pb[q]) / np.hypot(pa[q + "_err"], pb[q + "_err"]) for q in ("P", "E")]
        zs.extend(z)
        flag = "  <--" if max(abs(v) for v in z) > args.threshold else ""
        print(f"{pa['rho']:6.3f}{pa['kT']:6.3f}{pa['P']:10.4f}{pb['P']:10.4f}{z[0]:7.2f}"
              f"{pa['E']:10.4f}{pb['E']:10.4f}{z[1]:7.2f}{flag}")
    zs = np.abs(np.array(zs))
    only = len(a) + len(b) - 2 * len(pairs)
    over = int((zs > args.threshold).sum())
    print(f"{len(pairs)} common points ({only} in one table only): max |d|/s = {zs.max():.2f}, "
          f"rms = {np.sqrt(np.mean(zs**2)):.2f}, {over} of {zs.size} above {args.threshold:g}")
    return 1 if over else 0
