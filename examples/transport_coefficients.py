r"""Shear viscosity, bulk viscosity and thermal conductivity of the 2D Posch fluid from MD.

What it runs (reduced units, dt = 0.002, 2D periodic box of the triangular lattice of
``md.lattice_state``, N = 400 unless stated):

1. Native Green-Kubo at rho = 1, kT = 1: isokinetic equilibration, then NVE at the
   isokinetic mean energy (:func:`md.transport.nve_from_isokinetic`), pressure tensor
   and heat current every 25 steps (0.05 time units: changes eta and kappa by < 0.2%
   against every 5 steps).  Prints eta, eta_bulk, kappa against the cutoff
   time t_c and against the run length, and the 2D tail amplitude
   :math:`A = d\kappa/d\ln t_c`.
2. LAMMPS Green-Kubo from the same start (``hybrid.lammps.transport.nve_currents``).
3. LAMMPS Muller-Plathe viscosity at three exchange rates and conductivity at two.
   LAMMPS planar shear (``fix deform`` + ``remap v``) with ``fix nvt/sllod`` and with
   ``fix nvt`` on the peculiar velocities (no SLLOD term), with their energy ledgers,
   beside the native Green-Kubo prediction of the SLLOD excess (the stress-kinetic
   stress cross integral; see :func:`hybrid.lammps.transport.homogeneous_shear`).
4. Box size: native Green-Kubo at N = 1600.
5. A 3 x 3 grid rho in {0.9, 1.0, 1.1} x kT in {0.9, 1.0, 1.1} (native GK, shorter runs).

Output ``--out`` (HDF5, default ``transport.h5``)::

    /transport        the SPH transport table, layout hybrid-transport/1
                      (:class:`sph.transport_table.TransportTable`): rho, kT, eta, eta_bulk,
                      kappa and *_err on the grid, at cutoffs t_cut_eta, t_cut_kappa (attrs)
    /runs/<k>         provenance of each invocation (hybrid.provenance.provenance)
    /gk/<label>       one Green-Kubo run; attrs engine, rho, kT_target, kT, n, box, steps,
                      dt, sample_every, seed, n_blocks, seconds; datasets t (cutoff times),
                      eta, eta_err, eta_bulk, eta_bulk_err, kappa, kappa_err (running
                      integrals), eta_kin_cross, eta_kin_cross_err (the stress-kinetic
                      stress cross integral) and length (rows: run time, eta, err, kappa, err)
    /mp/<quantity>_<swap_every>   a Muller-Plathe run: attrs as MullerPlathe.todict()
    /shear/<sllod|nvt>_<rate>     a planar-shear run: attrs as HomogeneousShear.todict()

Finished runs are reused from ``--out`` when their settings match (``--fresh`` reruns).  A
native Green-Kubo run in progress keeps its state in a checkpoint beside ``--out``
(``OUT.<label>.ckpt.0``/``.1``) every ``--checkpoint-every`` seconds (default 300) and at
SIGINT/SIGTERM, which stop it with exit status 130/143; the same command continues it, bit for
bit, and refuses a checkpoint of other settings (exit 2; ``--restart`` or ``--fresh`` starts it
over).  LAMMPS runs in progress start again.
``--quick`` runs everything ten times shorter with cutoffs up to 2 (a smoke test).

Example::

    python examples/transport_coefficients.py --out transport.h5 --png transport.png
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time

import h5py
import numpy as np

from hybrid.commands import add_checkpoint_options, open_checkpoint
from hybrid.core.checkpoint import CheckpointMismatch, RunInterrupted
from hybrid.provenance import provenance
from md import Posch, Simulation, VelocityVerlet, lattice_state
from md.transport import nve_from_isokinetic, sample_currents
from sph.transport_table import TransportTable

DT, EVERY, EQUIL, SEED = 0.002, 25, 20_000, 1  # samples every 0.05: sampling error < 0.2%
T_MAX = 10.0            # longest cutoff time of the rho = kT = 1 runs
T_MAX_GRID = 2.0        # longest cutoff time of the other grid points
CUTOFFS = (0.25, 0.5, 1.0, 2.0, 5.0, 10.0)
GRID_RHO, GRID_KT = (0.9, 1.0, 1.1), (0.9, 1.0, 1.1)


def blocks_for(run_time: float, t_max: float) -> int:
    """Blocks of at least 10 cutoff times, at most 20."""
    return int(min(20, run_time // (10 * t_max)))


def gk_record(cs, t_max: float) -> tuple[dict, dict]:
    """Running integrals and run-length dependence of one CurrentSeries."""
    n_blocks = blocks_for(cs.t.size * cs.dt, t_max)
    eta, kap, bulk = (cs.viscosity(t_max, n_blocks), cs.conductivity(t_max, n_blocks),
                      cs.bulk_viscosity(t_max, n_blocks))
    cross = cs.viscosity_kinetic_cross(t_max, n_blocks)
    rows = []
    ns = cs.t.size
    for frac in (1 / 16, 1 / 8, 1 / 4, 1 / 2, 1):
        m = int(ns * frac)
        sub = cs.head(m)
        nb = blocks_for(m * cs.dt, 2.0)
        if nb < 4:
            continue
        rows.append([m * cs.dt, *sub.viscosity(1.0, nb).at(1.0), *sub.conductivity(2.0, nb).at(2.0)])
    data = {"t": eta.t, "eta": eta.integral, "eta_err": eta.integral_err,
            "eta_bulk": bulk.integral, "eta_bulk_err": bulk.integral_err,
            "kappa": kap.integral, "kappa_err": kap.integral_err,
            "eta_kin_cross": cross.integral, "eta_kin_cross_err": cross.integral_err,
            "length": np.array(rows)}
    attrs = {"kT": cs.temperature, "n_blocks": n_blocks}
    if t_max >= 8.0:
        attrs["kappa_log_slope"], attrs["kappa_log_slope_err"] = kap.log_slope(2.0, 8.0)
        attrs["eta_log_slope"], attrs["eta_log_slope_err"] = eta.log_slope(1.0, 8.0)
    return data, attrs


def cached(f, path: str, settings: dict, fresh: bool):
    if fresh or path not in f:
        return None
    g = f[path]
    if any(g.attrs.get(k) != v for k, v in settings.items()):
        return None
    return g


def store(f, path: str, settings: dict, attrs: dict, data: dict):
    if path in f:
        del f[path]
    g = f.create_group(path)
    for k, v in {**settings, **attrs}.items():
        g.attrs[k] = v
    for k, v in data.items():
        g.create_dataset(k, data=v)
    f.flush()
    return g


def run_gk(f, engine: str, n: int, rho: float, kT: float, steps: int, fresh: bool, t_max: float,
           checkpoint=None):
    """One Green-Kubo run, stored in ``f`` (or the stored one, when its settings match).

    ``checkpoint(label, kind, params)`` (optional) opens the checkpoint of a native run
    (:func:`hybrid.commands.open_checkpoint`, one per run label): the run's state (the NVE run and the currents
    sampled so far, :func:`md.transport.sample_currents`) is saved there when due and at
    SIGINT/SIGTERM, the next invocation continues from it bit for bit, and it is discarded
    once the run is stored.  LAMMPS runs start again.
    """
    label = f"{engine}_N{n}_rho{rho:.3f}_kT{kT:.3f}"
    settings = {"engine": engine, "n": n, "rho": rho, "kT_target": kT, "steps": steps, "dt": DT,
                "sample_every": EVERY, "seed": SEED, "equil": EQUIL, "t_max": t_max}
    g = cached(f, f"gk/{label}", settings, fresh)
    if g is not None:
        return g
    t0 = time.perf_counter()
    if engine == "native":
        import numba

        from hybrid import __version__
        from hybrid.core.resumable import saver

        ckpt, state = (None, None) if checkpoint is None else checkpoint(
            label, "transport-gk", {**settings, "threads": numba.get_num_threads(), "version": __version__})
        if state is None:
            st, e_mean = nve_from_isokinetic(lattice_state(n, rho, kT, seed=SEED), Posch(), DT, EQUIL)
        else:  # the simulation's state replaces the lattice's
            st, e_mean = lattice_state(n, rho, kT, seed=SEED), state["e_mean"]
            t0 -= state["seconds"]
        sim = Simulation(st, Posch(), VelocityVerlet(DT))
        hook = None if ckpt is None else saver(ckpt, lambda s: {"currents": s, "e_mean": e_mean,
                                                                 "seconds": time.perf_counter() - t0})
        with contextlib.nullcontext() if ckpt is None else ckpt.guard():
            cs = sample_currents(sim, steps // EVERY, EVERY, progress=True, desc=label,
                                 resume=None if state is None else state["currents"], at_boundary=hook)
    else:
        from hybrid.lammps.transport import nve_currents

        st, e_mean = nve_from_isokinetic(lattice_state(n, rho, kT, seed=SEED), Posch(), DT, EQUIL)
        cs = nve_currents(st, Posch(), steps, EVERY, DT, progress=True)
    data, attrs = gk_record(cs, t_max)
    attrs.update({"box": np.asarray(st.box.lengths), "e_mean_isokinetic": e_mean,
                  "seconds": time.perf_counter() - t0})
    g = store(f, f"gk/{label}", settings, attrs, data)
    if engine == "native" and ckpt is not None:
        ckpt.discard()
    return g


def value(g, name: str, t_cut: float) -> tuple[float, float]:
    t = g["t"][()]
    if t_cut > t[-1] + 1e-9:
        raise SystemExit(f"t_c: {t_cut} is beyond the stored cutoffs (up to {t[-1]:.3g}) of {g.name}")
    k = int(np.argmin(np.abs(t - t_cut)))
    return float(g[name][k]), float(g[f"{name}_err"][k])


def print_gk(g, title: str) -> None:
    a = g.attrs
    print(f"\n{title}: N = {a['n']}, box {np.round(a['box'], 3).tolist()}, {a['steps']} steps "
          f"(T = {a['steps'] * a['dt']:.0f}), NVE kT = {a['kT']:.4f}, {a['seconds']:.0f} s")
    print("   t_c      eta              eta_bulk          kappa")
    for tc in CUTOFFS:
        if tc <= g["t"][-1] + 1e-9:
            e, b, k = (value(g, q, tc) for q in ("eta", "eta_bulk", "kappa"))
            print(f"  {tc:5.2f}  {e[0]:.4f} +- {e[1]:.4f}  {b[0]:.4f} +- {b[1]:.4f}  "
                  f"{k[0]:.3f} +- {k[1]:.3f}")
    if "kappa_log_slope" in a:
        print(f"  tail d(integral)/d ln t_c: kappa {a['kappa_log_slope']:.3f} +- "
              f"{a['kappa_log_slope_err']:.3f} (t_c 2..8), eta {a['eta_log_slope']:.4f} +- "
              f"{a['eta_log_slope_err']:.4f} (t_c 1..8)")
    print("  run length T:  eta(t_c=1)          kappa(t_c=2)")
    for row in g["length"][()]:
        print(f"  {row[0]:8.0f}    {row[1]:.4f} +- {row[2]:.4f}   {row[3]:.3f} +- {row[4]:.3f}")


def run_mp(f, st, quantity: str, swap: int, steps: int, fresh: bool):
    from hybrid.lammps.transport import muller_plathe

    settings = {"quantity": quantity, "swap_every": swap, "steps": steps, "equil": EQUIL,
                "dt": DT, "seed": SEED, "n": st.n}
    g = cached(f, f"mp/{quantity}_{swap}", settings, fresh)
    if g is not None:
        return g
    t0 = time.perf_counter()
    r = muller_plathe(st, Posch(), quantity, swap, steps, EQUIL, progress=True)
    d = r.todict()
    data = {"y": np.asarray(d.pop("y")), "profile": np.asarray(d.pop("profile"))}
    d["seconds"] = time.perf_counter() - t0
    return store(f, f"mp/{quantity}_{swap}", settings, d, data)


def run_shear(f, st, sllod: bool, rate: float, steps: int, fresh: bool):
    from hybrid.lammps.transport import homogeneous_shear

    settings = {"sllod": sllod, "rate": rate, "steps": steps, "equil": EQUIL, "dt": DT,
                "seed": SEED, "n": st.n}
    path = f"shear/{'sllod' if sllod else 'nvt'}_{rate}"
    g = cached(f, path, settings, fresh)
    if g is not None:
        return g
    t0 = time.perf_counter()
    d = homogeneous_shear(st, Posch(), rate, steps, EQUIL, sllod=sllod, progress=True).todict()
    d["seconds"] = time.perf_counter() - t0
    return store(f, path, settings, d, {})


def sigma_diff(a, b) -> float:
    return (a[0] - b[0]) / np.hypot(a[1], b[1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="transport.h5")
    ap.add_argument("--steps", type=int, default=2_000_000, help="native GK steps at rho = kT = 1")
    ap.add_argument("--lammps-steps", type=int, default=1_000_000)
    ap.add_argument("--grid-steps", type=int, default=300_000, help="GK steps per other grid point")
    ap.add_argument("--mp-steps", type=int, default=400_000)
    ap.add_argument("--big-steps", type=int, default=400_000, help="GK steps at N = 1600")
    ap.add_argument("--shear-steps", type=int, default=200_000)
    ap.add_argument("--shear-rate", type=float, default=0.1)
    ap.add_argument("--tc-eta", type=float, default=1.0, help="cutoff for eta and eta_bulk in the table")
    ap.add_argument("--tc-kappa", type=float, default=2.0, help="cutoff for kappa in the table")
    ap.add_argument("--no-lammps", action="store_true")
    ap.add_argument("--quick", action="store_true", help="ten times shorter runs")
    ap.add_argument("--fresh", action="store_true", help="rerun stored runs")
    ap.add_argument("--png", default=None, help="plot the running integrals to this PNG")
    ap.add_argument("--eos-table", default=None,
                    help="also write the /transport group into this HDF5 file (an EOS table)")
    add_checkpoint_options(ap)
    args = ap.parse_args(argv)
    args.restart = args.restart or args.fresh
    try:
        return run(args)
    except CheckpointMismatch as exc:  # a checkpoint of other settings: kept, never overwritten
        print(f"transport_coefficients: error: {exc}", file=sys.stderr)
        return 2
    except RunInterrupted as exc:
        print(f"transport_coefficients: stopped by signal {exc.signum}; step {exc.step} is kept in the "
              f"checkpoint {exc.path}; the same command continues from it (--restart starts over)",
              file=sys.stderr)
        return 128 + exc.signum


def run(args) -> int:
    """Every run of the module docstring (finished ones reused from ``--out``), the table, the plot."""

    def checkpoint(label: str, kind: str, params: dict):
        return open_checkpoint(args, f"{args.out}.{label}", kind, params)

    scale = 10 if args.quick else 1
    steps, lsteps, gsteps, msteps, bsteps, ssteps = (s // scale for s in (
        args.steps, args.lammps_steps, args.grid_steps, args.mp_steps, args.big_steps,
        args.shear_steps))
    msteps = max(msteps, 80 * 1000)  # 20 blocks of 4 samples at the slowest exchange rate
    t_max, t_grid = (T_MAX_GRID, T_MAX_GRID) if args.quick else (T_MAX, T_MAX_GRID)
    for name, val, tm in (("steps", steps, t_max), ("lammps-steps", lsteps, t_max),
                          ("grid-steps", gsteps, t_grid), ("big-steps", bsteps, t_max)):
        if blocks_for(val * DT, tm) < 4:
            raise SystemExit(f"{name}: must give 4 blocks of 10 cutoff times ({40 * tm / DT:.0f} "
                             f"steps), got {val}")
    with h5py.File(args.out, "a") as f:
        runs = f.require_group("runs")
        g = runs.create_group(str(len(runs)))
        for k, v in provenance().items():
            g.attrs[k] = v
        centre = run_gk(f, "native", 400, 1.0, 1.0, steps, args.fresh, t_max, checkpoint)
        print_gk(centre, "Native Green-Kubo, rho = 1, kT = 1")
        eta_c, kap_c = value(centre, "eta", args.tc_eta), value(centre, "kappa", args.tc_kappa)
        if not args.no_lammps:
            lmp = run_gk(f, "lammps", 400, 1.0, 1.0, lsteps, args.fresh, t_max, checkpoint)
            print_gk(lmp, "LAMMPS Green-Kubo (pair_style table), rho = 1, kT = 1")
            print("\nnative - LAMMPS, in combined standard errors:")
            for tc in (0.5, 1.0, 2.0):
                if tc <= t_max:
                    print(f"  t_c = {tc}: eta {sigma_diff(value(centre, 'eta', tc), value(lmp, 'eta', tc)):+.2f}"
                          f"  kappa {sigma_diff(value(centre, 'kappa', tc), value(lmp, 'kappa', tc)):+.2f}")
            st, _ = nve_from_isokinetic(lattice_state(400, 1.0, 1.0, seed=SEED), Posch(), DT, EQUIL)
            print(f"\nLAMMPS Muller-Plathe (NVE, 20 layers), vs native GK eta(t_c={args.tc_eta}) = "
                  f"{eta_c[0]:.4f} +- {eta_c[1]:.4f}, kappa(t_c={args.tc_kappa}) = {kap_c[0]:.3f} +- {kap_c[1]:.3f}")
            print("  quantity      swap_every  gradient           value             thermal kT  (value-GK)/sigma")
            for quantity, swaps, ref in (("viscosity", (1000, 500, 250), eta_c),
                                         ("conductivity", (500, 200), kap_c)):
                for swap in swaps:
                    m = run_mp(f, st, quantity, swap, msteps, args.fresh).attrs
                    print(f"  {quantity:12s}  {swap:10d}  {m['gradient']:.4f} +- {m['gradient_err']:.4f}"
                          f"  {m['value']:.4f} +- {m['err']:.4f}  {m['kT']:.4f}     "
                          f"{sigma_diff((m['value'], m['err']), ref):+.2f}")
            cross = value(centre, "eta_kin_cross", args.tc_eta)
            print(f"\nLAMMPS planar shear at rate {args.shear_rate} (fix deform xy remap v, Nose-Hoover "
                  f"tdamp 0.1 on temp/deform), {ssteps} steps; native GK: eta = {eta_c[0]:.4f} +- "
                  f"{eta_c[1]:.4f}, stress-kinetic cross integral = {cross[0]:.4f} +- {cross[1]:.4f}")
            print("  dynamics        eta (peculiar K)   eta (lab K)        profile/rate  "
                  "excess energy / kinetic work   excess / work")
            for sllod in (True, False):
                a = run_shear(f, st, sllod, args.shear_rate, ssteps, args.fresh).attrs
                name = "fix nvt/sllod" if sllod else "fix nvt (no SLLOD)"
                print(f"  {name:18s}  {a['eta']:.4f} +- {a['err']:.4f}  {a['eta_lab']:.4f} +- "
                      f"{a['eta_lab_err']:.4f}  {a['profile_slope']:.4f}        "
                      f"{a['excess'] / a['work_kinetic']:+.5f}                   "
                      f"{a['excess'] / a['work']:+.5f}")
                ref = (eta_c[0] + cross[0], np.hypot(eta_c[1], cross[1])) if sllod else eta_c
                print(f"      vs GK{' + cross integral' if sllod else ''} = {ref[0]:.4f} +- "
                      f"{ref[1]:.4f}: {sigma_diff((a['eta'], a['err']), ref):+.2f} sigma")
        big = run_gk(f, "native", 1600, 1.0, 1.0, bsteps, args.fresh, t_max, checkpoint)
        print_gk(big, "Native Green-Kubo, N = 1600 (box size)")
        shape = (len(GRID_RHO), len(GRID_KT))
        tab = {q: np.zeros(shape) for q in ("eta", "eta_bulk", "kappa")}
        err = {q: np.zeros(shape) for q in tab}
        kT_meas = np.zeros(shape)
        print(f"\nGrid (native GK, N = 400; eta, eta_bulk at t_c = {args.tc_eta}, kappa at "
              f"t_c = {args.tc_kappa}):")
        print("  rho    kT     kT(NVE)  eta              eta_bulk          kappa")
        for i, rho in enumerate(GRID_RHO):
            for j, kT in enumerate(GRID_KT):
                g = centre if (rho, kT) == (1.0, 1.0) else run_gk(f, "native", 400, rho, kT, gsteps,
                                                                  args.fresh, t_grid, checkpoint)
                for q in tab:
                    tab[q][i, j], err[q][i, j] = value(g, q, args.tc_kappa if q == "kappa" else args.tc_eta)
                kT_meas[i, j] = g.attrs["kT"]
                print(f"  {rho:.2f}  {kT:.2f}  {kT_meas[i, j]:.4f}   {tab['eta'][i, j]:.4f} +- "
                      f"{err['eta'][i, j]:.4f}  {tab['eta_bulk'][i, j]:.4f} +- {err['eta_bulk'][i, j]:.4f}  "
                      f"{tab['kappa'][i, j]:.3f} +- {err['kappa'][i, j]:.3f}")
    table = TransportTable(GRID_RHO, GRID_KT, tab["eta"], np.maximum(tab["eta_bulk"], 0.0), tab["kappa"],
                           errors=err, name="posch-2d-md",
                           meta={"method": "native Green-Kubo, NVE at the isokinetic mean energy, "
                                           "N = 400 periodic 2D box",
                                 "t_cut_eta": args.tc_eta, "t_cut_kappa": args.tc_kappa,
                                 "kT_measured": kT_meas, "n": 400, "dt": DT,
                                 "provenance": json.dumps(provenance())})
    table.write(args.out)
    print(f"\nwrote {args.out} (/transport: the SPH table; /gk, /mp, /shear: the runs)")
    if args.eos_table:
        table.write(args.eos_table)
        print(f"wrote /transport into {args.eos_table}")
    if args.png:
        plot(args.out, args.png)
        print(f"wrote {args.png}")
    return 0


def plot(path: str, png: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    with h5py.File(path, "r") as f:
        for label in f["gk"]:
            g = f["gk"][label]
            if g.attrs["rho"] != 1.0 or g.attrs["kT_target"] != 1.0:
                continue
            t = g["t"][()]
            for ax, q in zip(axes, ("eta", "kappa")):
                y, e = g[q][()], g[f"{q}_err"][()]
                ax.plot(t[1:], y[1:], label=f"{g.attrs['engine']} N={g.attrs['n']}")
                ax.fill_between(t[1:], (y - e)[1:], (y + e)[1:], alpha=0.25)
        for k, label in enumerate(f.get("mp", {})):
            a = f["mp"][label].attrs
            ax = axes[0] if a["quantity"] == "viscosity" else axes[1]
            color = f"C{3 + k}"
            ax.axhline(a["value"], ls="--", lw=1, color=color,
                       label=f"Muller-Plathe /{a['swap_every']} (gradient {a['gradient']:.3f})")
            ax.axhspan(a["value"] - a["err"], a["value"] + a["err"], color=color, alpha=0.08)
    for ax, q in zip(axes, ("shear viscosity eta", "thermal conductivity kappa")):
        ax.set_xscale("log")
        ax.set_xlabel("cutoff time t_c")
        ax.set_ylabel(q)
        ax.legend(fontsize=7)
    fig.suptitle("2D Posch fluid, rho = 1, kT = 1: Green-Kubo running integrals")
    fig.tight_layout()
    fig.savefig(png, dpi=120)


if __name__ == "__main__":
    sys.exit(main())
