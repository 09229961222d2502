r"""``hybrid demo coupled-heat | coupled-couette | crack | coupled-crack | wave-transmission | solid-patch``:
the coupled MD + SPH channel end to end, the full-MD crack of :mod:`hybrid.crack`, the coupled crack
of :mod:`hybrid.coupled_crack` beside it, and the solid handshake's wave transmission and patch tests
(:mod:`hybrid.handshake`).

Each demo fits (or reuses from its cache) the MD edge force at the band's state point
(:func:`coupling.walls.fit_boundary_force`) and runs the experiment of
:mod:`coupling.experiments` with a progress bar.  It prints the measured figures and
writes an HDF5 file and a PNG of the profiles: MD slabs, SPH rows and the analytic
solution on one plot, with the band shaded.

File layout ``hybrid-coupled/1``::

    /                    attrs: layout, kind, engine, provenance (hybrid.provenance), demo (JSON of
                         the parameters), summary (the printed lines), balance (JSON of
                         CoupledChannel.balance: the ledger checks and its recount audit),
                         resumed_from_step (the checkpoint's step this invocation went on
                         from; 0: it ran from the start)
    /values              attrs: every measured number (and its _err)
    /md, /sph            profile means and block standard errors (y, rho, ux, kT, sxy, qy, ...)
    /flux_blocks/<name>  (blocks, 3) per-block fluxes Px, Py, E per area and time
    /ledger/<field>      the coupling ledger, one row per coupling step (coupling.ledger)
    /boundary_force      d_max, F (and r, g of the fit) with attrs rho, kT
    /startup             (Couette) t, y, runs (runs, nt, ny), exact (nt, ny), attr nu
    /analytic            attrs of the analytic solution plotted

Checkpoints: the coupled demos keep their whole state in ``OUT.ckpt.0``/``.1`` beside
``--out`` (:mod:`hybrid.core.checkpoint`), every ``--checkpoint-every`` seconds and at
SIGINT/SIGTERM; the same command continues from it to the same numbers, bit for bit at the
same thread count with the native engine, statistically with ``--engine lammps``
(:meth:`hybrid.lammps.zone.LammpsZone.get_state`).  The file is removed once the output is written.  ``crack`` does the same
at every sample of its loading runs (:func:`hybrid.crack.run_crack`): bit for bit with the
native engine, statistically with LAMMPS.

The edge-force fit takes about 20 s.  It is cached as JSON under ``--cache``
(default ``$XDG_CACHE_HOME/hybrid`` or ``~/.cache/hybrid``), keyed by its settings.
"""

from __future__ import annotations

import argparse
import json
import math
import os
from pathlib import Path

import numpy as np

from hybrid.commands import add_checkpoint_options, add_engine_option, checked_engine, open_checkpoint

#: The solid handshake's stress laws (``--law``), those of :data:`coupling.solid_band.LAWS` (kept here so that
#: building the parser imports no engine; ``tests/test_cauchy_born.py`` holds them equal).
LAWS = ("jaumann", "cauchy-born")


def _common(p: argparse.ArgumentParser, out: str, dr: float = 2.5) -> None:
    """The coupled demos' shared options; ``dr`` is the demo's own default range (3 for the Couette demo,
    where at 2.5 spacings the SPH zone's eta is 9 % above its law, README "Remedies measured")."""
    p.add_argument("--nx", type=int, default=12, help="SPH particles per row; width = nx * spacing (default 12)")
    p.add_argument("--md-height", type=float, default=20.0, help="MD zone height below the interface (default 20)")
    p.add_argument("--sph-rows", type=int, default=12, help="SPH fluid rows (default 12)")
    p.add_argument("--buffer", type=float, default=3.0, help="buffer width above the interface (default 3)")
    p.add_argument("--kernel", default="lucy", help="SPH weight function: lucy, monaghan, cusp (default lucy)")
    p.add_argument("--dr", type=float, default=dr, help=f"weight-function range (default {dr:g})")
    p.add_argument("--window", type=float, default=2.0, help="ghost averaging time constant (default 2)")
    p.add_argument("--interval", type=int, default=40, help="MD steps per coupling step (default 40)")
    p.add_argument("--background-pressure", default="0",
                   help="SPH background pressure P_b subtracted in the equation of motion: a number >= 0 "
                        "(default 0: the paper's form) or 'auto' (the EOS pressure at rho, kT, which takes the "
                        "lattice's shear stiffness out)")
    p.add_argument("--blocks", type=int, default=None, help="averaging blocks")
    p.add_argument("--block-time", type=float, default=None, help="length of each block")
    p.add_argument("--transport", default=None,
                   help="HDF5 file with the MD transport table (/transport, sph.transport_table); "
                        "default: the current MD estimate coupling.channel.MD_TRANSPORT")
    p.add_argument("--eos-table", default=None, help="EOS table file (hybrid eos table); default: the paper's fit")
    p.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    p.add_argument("--out", default=out, help=f"HDF5 output (default {out})")
    p.add_argument("--png", default=None, help="PNG of the profiles (default: --out with .png)")
    p.add_argument("--cache", default=None, help="directory of the edge-force fit cache")
    p.add_argument("--quick", action="store_true", help="a short smoke run (numbers are not converged)")
    add_engine_option(p)
    add_checkpoint_options(p)


def register(sub) -> None:
    demo = sub.add_parser("demo", help="coupled MD + SPH demonstrations")
    dsub = demo.add_subparsers(dest="demo_command", metavar="DEMO", required=True)
    heat = dsub.add_parser("coupled-heat", help="heat conduction: hot MD wall, cold SPH wall")
    heat.add_argument("--hot", type=float, default=1.2, help="MD wall temperature (default 1.2)")
    heat.add_argument("--cold", type=float, default=0.8, help="SPH wall temperature (default 0.8)")
    _common(heat, "coupled-heat.h5")
    heat.set_defaults(handler=heat_command)
    cou = dsub.add_parser("coupled-couette", help="Couette start-up and steady flow: MD wall at rest, SPH wall moving")
    cou.add_argument("--u-top", type=float, default=1.5, help="SPH wall velocity (default 1.5)")
    cou.add_argument("--runs", type=int, default=4, help="independent start-ups for the ensemble (default 4)")
    cou.add_argument("--startup-time", type=float, default=100.0, help="start-up duration sampled (default 100)")
    _common(cou, "coupled-couette.h5", dr=3.0)
    cou.set_defaults(handler=couette_command)
    _crack_parser(dsub)
    _handshake_parsers(dsub)


def _crack_options(c, d) -> None:
    """The strip's options of ``crack`` and ``coupled-crack`` (defaults from the CrackParams ``d``)."""
    c.add_argument("--potential", default=d.potential, help=f"holian-lj or lj (default {d.potential})")
    c.add_argument("--height", type=float, default=d.height, help=f"strip height h [sigma] (default {d.height:g})")
    c.add_argument("--length", type=float, default=d.length, help=f"strip length L [sigma] (default {d.length:g})")
    c.add_argument("--crack-length", type=float, default=d.crack_length,
                   help=f"seed crack a0 from the left edge [sigma] (default {d.crack_length:g})")
    c.add_argument("--kT", type=float, default=d.kT, help=f"temperature (default {d.kT:g})")
    c.add_argument("--strain-rate", type=float, default=d.strain_rate,
                   help=f"grip strain rate (default {d.strain_rate:g})")
    c.add_argument("--hold-at", type=float, default=None, help="stop the ramp at this strain and hold")
    c.add_argument("--hold-time", type=float, default=d.hold_time, help=f"time held (default {d.hold_time:g})")
    c.add_argument("--max-strain", type=float, default=d.max_strain,
                   help=f"end of the ramp if the crack has not run through (default {d.max_strain:g})")
    c.add_argument("--seeds", type=int, default=d.seeds, help=f"independent runs (default {d.seeds})")
    c.add_argument("--seed", type=int, default=d.seed, help=f"random seed (default {d.seed})")
    c.add_argument("--dt", type=float, default=d.dt, help=f"time step (default {d.dt:g})")
    c.add_argument("--therm-time", type=float, default=d.therm_time,
                   help=f"Langevin thermalisation before loading (default {d.therm_time:g})")


#: CrackParams fields set by :func:`_crack_options` (the options' dests).
STRIP_OPTIONS = ("potential", "height", "length", "crack_length", "kT", "strain_rate", "hold_at", "hold_time",
                 "max_strain", "seeds", "seed", "dt", "therm_time")


def _strip_params(opts: dict, **extra):
    """The :class:`hybrid.crack.CrackParams` of the parsed :func:`_crack_options` ``opts`` (``vars(args)``)."""
    from hybrid.crack import CrackParams

    return CrackParams(**{k: opts[k] for k in STRIP_OPTIONS}, **extra)


def _crack_parser(dsub) -> None:
    from hybrid.crack import CrackParams

    d = CrackParams()
    c = dsub.add_parser("crack", help="full-MD brittle crack in a triangular strip pulled by grips (hybrid.crack)")
    _crack_options(c, d)
    add_engine_option(c)
    c.add_argument("--quasistatic", action="store_true",
                   help="also find the lattice-trapping bound eps_+ by kT = 0 relaxations at rising strain")
    c.add_argument("--qs-step", type=float, default=d.qs_step,
                   help=f"strain step of --quasistatic (default {d.qs_step:g})")
    c.add_argument("--qs-tol", type=float, default=d.qs_tol,
                   help=f"width to which --quasistatic bisects the bracket of eps_+ (default {d.qs_tol:g})")
    c.add_argument("--solid", default=None, metavar="FILE.h5",
                   help="the crystal at --kT ('hybrid solid props --kT ... --out FILE.h5'): the strip's lattice "
                        "constant, eps_G and c_R from it (default at kT > 0: computed at the start, minutes; "
                        "kT = 0: lattice sums)")
    c.add_argument("--json", action="store_true", help="print one JSON object only")
    c.add_argument("--out", default="crack.h5", help="HDF5 output (default crack.h5)")
    c.add_argument("--png", default=None, help="PNG snapshot (default: --out with .png)")
    c.add_argument("--xyz", default=None, help="extxyz of the last frames (default: --out with .xyz)")
    add_checkpoint_options(c)
    c.set_defaults(handler=crack_command)
    _coupled_crack_parser(dsub)


#: ``coupled-crack --quick``: a strip just tall enough for the least band, loaded fast, one seed each.
QUICK_COUPLED_CRACK = {"height": 90.0, "length": 60.0, "crack_length": 20.0, "strain_rate": 1e-3, "seeds": 1,
                       "therm_time": 5.0, "band": 32.0}
#: ``coupled-crack --quick`` without ``--solid``: the crystal at kT from a small ``hybrid solid props`` run.
QUICK_SOLID = {"n": 64, "steps": 1600, "equil": 400}


def _coupled_crack_parser(dsub) -> None:
    from hybrid.coupled_crack import CoupledCrackParams
    from sph.material import SHARES

    d = CoupledCrackParams()
    c = dsub.add_parser("coupled-crack", help="the crack through an atom band, coarse SPH solid above and below, "
                                              "beside the full-MD strip (hybrid.coupled_crack)")
    _crack_options(c, d.crack)
    c.add_argument("--band", type=float, default=d.band, help=f"half-width of the atom band [sigma] (default {d.band:g})")
    c.add_argument("--spacing", type=int, default=d.spacing, help=f"SPH spacing in lattice constants, 4..8 (default {d.spacing})")
    c.add_argument("--overlap", type=int, default=d.overlap, help=f"overlap width in SPH spacings (default {d.overlap})")
    c.add_argument("--dr", type=float, default=d.dr, help=f"SPH weight-function range in SPH spacings (default {d.dr:g})")
    c.add_argument("--substeps", type=int, default=d.substeps, help=f"MD steps per SPH step (default {d.substeps})")
    c.add_argument("--artificial-stress", type=float, default=d.artificial_stress,
                   help=f"Monaghan's artificial stress of the SPH solid against its tensile instability "
                        f"(default {d.artificial_stress:g}; typically 0.3)")
    c.add_argument("--artificial-stress-share", choices=SHARES, default=d.artificial_stress_share,
                   help="kept: Monaghan's form, the term carries its share of a tension (the SPH passes 0.80-0.85 "
                        "of it); returned: that share given back, the SPH passes its law's tension whole "
                        f"(default {d.artificial_stress_share})")
    c.add_argument("--law", choices=LAWS, default=d.law,
                   help=f"the SPH solid's stress law: jaumann (the crystal's linear shear, its EOS) or cauchy-born "
                        f"(the crystal's bonds, every order of the strain; default {d.law})")
    c.add_argument("--solid", default=None, metavar="FILE.h5",
                   help="the crystal at --kT for the SPH solid: a file of 'hybrid solid props --kT ... --out FILE.h5' "
                        "(default: computed at the start, about a minute; --quick: a small run, "
                        + ", ".join(f"{k} {v}" for k, v in QUICK_SOLID.items()) + ")")
    c.add_argument("--full-md-file", default=None,
                   help="HDF5 of a hybrid demo crack run of the same options, reused instead of running the full strip")
    c.add_argument("--quick", action="store_true",
                   help="smoke run, where not given: " + ", ".join(f"{k.replace('_', '-')} {v:g}" for k, v in QUICK_COUPLED_CRACK.items())
                        + " (numbers are not converged)")
    c.add_argument("--json", action="store_true", help="print one JSON object only")
    c.add_argument("--out", default="coupled-crack.h5", help="HDF5 output (default coupled-crack.h5)")
    c.add_argument("--png", default=None, help="PNG snapshot (default: --out with .png)")
    c.add_argument("--xyz", default=None, help="extxyz of the MD zone's last frames (default: --out with .xyz)")
    c.add_argument("--gif", default=None, help="animation of seed 0 (default: --out with .gif; needs Pillow)")
    add_engine_option(c)
    add_checkpoint_options(c)
    c.set_defaults(handler=coupled_crack_command)


def coupled_crack_command(args: argparse.Namespace) -> int:
    import numba

    from hybrid import __version__
    from hybrid.commands import check_output
    from hybrid.core.resumable import saver
    from hybrid.coupled_crack import (COST_GOALS, CoupledCrackParams, SeedStopped, TOLERANCES, animate, json_summary,
                                      load_full, plot, prepare, run_coupled_crack, solid_record, write,
                                      write_xyz)
    from hybrid.provenance import provenance

    opts = vars(args).copy()
    if args.quick:  # the quick sizes where the option was left at its default
        d = CoupledCrackParams()
        default = {**d.crack.todict(), "band": d.band}
        opts.update({k: v for k, v in QUICK_COUPLED_CRACK.items() if opts[k] == default[k]})
    p = _strip_params(opts, engine=checked_engine(args.engine))
    cp = CoupledCrackParams(p, band=opts["band"], spacing=args.spacing, dr=args.dr, overlap=args.overlap,
                            substeps=args.substeps, artificial_stress=args.artificial_stress,
                            artificial_stress_share=args.artificial_stress_share, law=args.law)
    for path, name in ((args.out, "--out"), (args.png, "--png"), (args.xyz, "--xyz"), (args.gif, "--gif")):
        check_output(path, name)
    if args.full_md_file is not None and not Path(args.full_md_file).is_file():
        raise ValueError(f"full-md-file: no such file {args.full_md_file}")
    if args.solid is not None and not Path(args.solid).is_file():
        raise ValueError(f"solid: no such file {args.solid}")
    solid = args.solid
    if solid is None and args.quick and p.kT > 0:
        from hybrid.solid import SolidParams

        solid = SolidParams(potential=p.potential, kT=p.kT, height=p.height, **QUICK_SOLID)
    if args.full_md_file is not None:
        load_full(args.full_md_file, p)  # a stored strip of other options is refused before the run
    say = (lambda m: None) if args.json else (lambda m: print(m, flush=True))
    prepared = prepare(cp, solid, say)
    if args.full_md_file is not None:
        load_full(args.full_md_file, p, prepared[1].a)  # and one laid on another lattice
    ckpt, state = open_checkpoint(args, args.out, "coupled-crack", {
        "coupled_crack": cp.todict(), "solid": solid_record(prepared[2], None)["data"],
        "full_md_file": None if args.full_md_file is None else str(Path(args.full_md_file).resolve()),
        "threads": numba.get_num_threads(), "version": __version__})
    try:
        with ckpt.guard():
            res = run_coupled_crack(cp, args.full_md_file, progress=not args.json, say=say, resume=state,
                                    at_boundary=saver(ckpt), prepared=prepared)
    except SeedStopped as exc:  # what ran is kept: the seeds so far, the last up to the stop (and the checkpoint)
        write(args.out, {"runs": exc.runs, "full": None, "summary": {"stopped": str(exc)}}, cp, provenance())
        raise
    png = args.png or str(Path(args.out).with_suffix(".png"))
    xyz = args.xyz or str(Path(args.out).with_suffix(".xyz"))
    gif = args.gif or str(Path(args.out).with_suffix(".gif"))
    write(args.out, res, cp, provenance(), 0 if state is None else ckpt.step)
    plot(res, png)
    write_xyz(xyz, res)
    note = animate(res, gif)
    ckpt.discard()
    if args.json:
        print(json.dumps(json_summary(res)))
        return 0
    s = res["summary"]
    f = lambda v: "n/a" if v is None or not np.isfinite(v) else f"{v:.4g}"
    pm = lambda k: f"{f(s[k])} +/- {f(s[k + '_err'])}"
    print(f"{'':22s} {'coupled':>22s} {'full MD':>22s}  difference (tolerance)")
    for label, key, tol in (("grip stress / strain", "modulus", TOLERANCES["modulus"]),
                            ("initiation strain", "eps_init", TOLERANCES["eps_init"]),
                            ("crack speed / c_R", "v_tip_over_cR", TOLERANCES["v_tip"])):
        c = s["checks"][key]
        verdict = "n/a" if not np.isfinite(c["relative_difference"]) else \
            f"{100 * c['relative_difference']:+.2f}% ({'within' if c['within'] else 'NOT within'} {100 * tol:g}%)"
        print(f"{label:22s} {pm(key):>22s} {pm(key + '_full'):>22s}  {verdict}")
    lo, hi = s["v_matched_strains"]
    print(f"{'  at common strains':22s} {pm('v_matched'):>22s} {pm('v_matched_full'):>22s}  "
          + (f"{100 * s['v_matched_rel']:+.2f}% +/- {100 * s['v_matched_rel_err']:.2f}% (grip strains {f(lo)} to {f(hi)})"
           if np.isfinite(s["v_matched_rel"]) else "n/a (a crack did not run)"))
    goal = lambda r, g: f"(goal at the validation size <= {g:g}: {'met' if r <= g else 'NOT met'})"
    ra = s['atoms'] / s['atoms_full']
    print(f"{'atoms':22s} {s['atoms']:>22d} {s['atoms_full']:>22d}  ratio {ra:.3f} {goal(ra, COST_GOALS['atoms'])}, "
          f"+ {s['sph_particles']} SPH particles")
    rw = s['wall_s'] / s['wall_s_full']
    print(f"{'wall [s]':22s} {s['wall_s']:>22.0f} {s['wall_s_full']:>22.0f}  ratio {rw:.3f} "
          f"{goal(rw, COST_GOALS['wall'])}" if np.isfinite(s["wall_s_full"]) else "wall: the full run's not stored")
    print(f"tip advance against time: largest difference of the means {s['tip_max_deviation']:.3g} sigma, "
          f"{'within' if s['checks']['tip']['within'] else 'NOT within'} max(3 a, 5% of the run) + the seeds' spread")
    print(f"seeds: {s['seeds']} coupled, {s['seeds_full']} full; coupled crack left the mid-plane: "
          f"{', '.join('yes' if v else 'no' for v in s['left_midplane'])}; ledger |W - dE - A - delta_int| / W <= "
          f"{s['ledger_rel']:.2g} (round-off), the integrators' |delta_int| / W <= {s['integrator_rel']:.2g}")
    dis = ", ".join("never" if not np.isfinite(v) else f"t = {v:.0f}" for v in s["sph_disorder_t"])
    end = ", ".join(f"{v:.0f}" for v in s["tip_end_t"])
    print(f"SPH lattice disordered (two particles closer than s/2): {dis}; the crack's run ended at t = {end}")
    print(f"wrote {args.out}, {png}, {xyz}" + (f"; {note}" if note else f", {gif}"))
    return 0


def crack_command(args: argparse.Namespace) -> int:
    import time

    import numba

    from hybrid import __version__
    from hybrid.core.resumable import saver
    from hybrid.crack import json_summary, plot, run_crack, write, write_xyz
    from hybrid.provenance import provenance

    p = _strip_params(vars(args), engine=checked_engine(args.engine), qs_step=args.qs_step,
                      qs_tol=args.qs_tol, solid=args.solid)
    if not Path(args.out).resolve().parent.is_dir():
        raise ValueError(f"out: directory of {args.out} does not exist")
    say = (lambda m: None) if args.json else (lambda m: print(m, flush=True))
    t0 = time.time()
    ckpt, state = open_checkpoint(args, args.out, "crack", {
        "crack": p.todict(), "quasistatic": args.quasistatic, "threads": numba.get_num_threads(),
        "version": __version__})
    with ckpt.guard():
        res = run_crack(p, args.quasistatic, progress=not args.json, say=say, resume=state,
                        at_boundary=saver(ckpt))
    wall_s = time.time() - t0  # read by coupled-crack --full-md-file
    png = args.png or str(Path(args.out).with_suffix(".png"))
    xyz = args.xyz or str(Path(args.out).with_suffix(".xyz"))
    write(args.out, res, p, provenance(), 0 if state is None else ckpt.step, wall_s)
    plot(res, png)
    write_xyz(xyz, res)
    ckpt.discard()
    s = res["summary"]
    if args.json:
        print(json.dumps(json_summary(res)))
        return 0
    f = lambda v: "n/a" if v is None or not np.isfinite(v) else f"{v:.4g}"
    seeds = lambda key: ", ".join(f(e) for e in s[key + "_seeds"])
    print(f"per seed: first advance (tip one spacing on) {seeds('eps_advance')}; initiation (5 sigma) {seeds('eps_init')}")
    eps_g = f(s["eps_griffith"]) + (f" +/- {f(s['eps_griffith_err'])}" if s["eps_griffith_err"] else "")
    print(f"eps_advance = {f(s['eps_advance'])} +/- {f(s['eps_advance_err'])}; eps_init = {f(s['eps_init'])} +/- "
          f"{f(s['eps_init_err'])} (spread {f(s['eps_init_spread'])}): the grips pulled "
          f"{s['eps_init'] - s['eps_advance']:.2g} on while the tip ran from one spacing to 5 sigma "
          f"({(s['eps_init'] - s['eps_advance']) / p.strain_rate:.3g} time units at rate {p.strain_rate:g})")
    print(f"zero grip stress at grip strain eps_zero_stress = {f(s['eps_zero_stress'])} +/- "
          f"{f(s['eps_zero_stress_err'])} (a parabola through the ramp's stress, biased at fast rates; the strip is "
          f"laid on the run's-kT lattice, a = {s['a']:.5f}, to start unstressed: hybrid.crack.rest_stress); "
          f"eps_G = {eps_g} ({s['eps_griffith_source']})")
    for line in bracket_report(s, p):
        print("  " + line)
    print(f"v_tip / c_R = {f(s['v_tip_over_cR'])} +/- {f(s['v_tip_over_cR_err'])} (c_R = {s['c_R']:.4g}; "
          f"Abraham et al.: limit near 0.57, instability near 0.33)")
    print(f"crack left the mid-plane while running: {', '.join('yes' if v else 'no' for v in s['left_midplane'])}; "
          f"kinked where it stopped: {', '.join('yes' if v else 'no' for v in s['kinked_at_stop'])} "
          f"(at x = {', '.join(f'{v:.0f}' for v in s['stop_x'])} of L = {p.length:g})")
    print(f"ledger: |W - dK - dU - Q - delta_int| / W <= {s['ledger_rel']:.2g} (round-off); the integrator's "
          f"own error |delta_int| / W <= {s['integrator_rel']:.2g} (O(dt^2))")
    print(f"{s['n_atoms']} atoms, wall {time.time() - t0:.0f} s; wrote {args.out}, {png}, {xyz}")
    return 0


def bracket_report(s: dict, p) -> list[str]:
    """The demo's check of the initiation strain against the bracket [eps_G, eps_+] (README, "Initiation
    against the bracket"), each line decided or saying why not, from the summary ``s`` of
    :func:`hybrid.crack.run_crack` with ``p`` its :class:`hybrid.crack.CrackParams`.

    Lower end, at any rate: a ramp only delays initiation, so eps_init below eps_G by more than
    3 combined SE would refute Griffith's bound.  Upper end: eps_init of a ramp overshoots the
    rate-free strain by the ramp's delay, so a ramp's eps_init above eps_+ decides nothing; a hold
    (``--hold-at`` at or below eps_+) decides it: a crack that initiates at the held strain in
    every seed starts at or below it.
    """
    fmt = lambda v: "n/a" if v is None or not np.isfinite(v) else f"{v:.5g}"
    e, de, g, dg = s["eps_init"], s["eps_init_err"], s["eps_griffith"], s["eps_griffith_err"]
    se = math.hypot(de if np.isfinite(de) else 0.0, dg)
    out = []
    if np.isfinite(e):
        z = (e - g) / se if se > 0 else float("inf") * np.sign(e - g)
        out.append(f"eps_G <= eps_init (any rate: a ramp only delays initiation): {'yes' if z > -3 else 'NO'} "
                   f"(eps_init - eps_G = {e - g:+.3g}, {z:+.1f} combined SE)")
    plus = s.get("eps_plus")
    if s.get("strain_held") is not None and np.isfinite(s["strain_held"]):
        h, k, n = s["strain_held"], sum(s["init_in_hold"]), len(s["init_in_hold"])
        where = "no eps_+ (add --quasistatic)" if plus is None else \
            f"{'<=' if h <= plus else '>'} eps_+ = {fmt(plus)}"
        if h < g:
            where += f", below eps_G = {fmt(g)}"
        out.append(f"held at strain {fmt(h)} ({where}) for {p.hold_time:g}: the crack initiated during the hold in "
                   f"{k} of {n} seeds" + (f", after {fmt(s['t_in_hold_mean'])} +/- {fmt(s['t_in_hold_err'])}"
                                          if k else ""))
        if h < g:
            out.append(f"eps_G <= eps_init (no initiation while held below eps_G): {'yes' if k == 0 else 'NO'}")
        if plus is not None and g <= h <= plus:
            out.append("eps_init <= eps_+ (initiation at a held strain at or below eps_+): " +
                       ("yes, decided in every seed" if k == n else
                        f"not decided: trapped over the hold in {n - k} of {n} seeds (hold longer, or higher)"))
        elif plus is not None and h > plus and k == n:
            out.append(f"eps_init <= {fmt(h)} = {h / plus:.4f} eps_+ (decided by the hold); eps_init <= eps_+ itself "
                       f"needs a hold at or below eps_+")
    elif plus is not None and np.isfinite(e):
        out.append(f"eps_init <= eps_+ = {fmt(plus)} at rate {p.strain_rate:g}: {'yes' if e <= plus else 'NO'} "
                   f"(by {e - plus:+.3g}); a ramp overshoots the rate-free strain, so this does not decide the "
                   f"bracket: --hold-at STRAIN <= eps_+ does (or the rate -> 0 limit, examples/crack_initiation_rate.py)")
    return out


# ---------------------------------------------------------------------------------------
def _handshake_options(c) -> None:
    c.add_argument("--potential", default="holian-lj", help="holian-lj or lj (default holian-lj)")
    c.add_argument("--spacing", type=int, default=4, help="SPH spacing in lattice constants, 4..8 (default 4)")
    c.add_argument("--dr", type=float, default=2.0, help="SPH weight-function range in SPH spacings, <= 3 (default 2)")
    c.add_argument("--overlap", type=int, default=8, help="overlap width in SPH spacings (default 8)")
    c.add_argument("--damping", type=float, default=1.0, help="fine-scale damping rate (default 1)")
    c.add_argument("--substeps", type=int, default=10, help="MD steps per SPH step (default 10)")
    c.add_argument("--json", action="store_true", help="print one JSON object only")
    c.add_argument("--png", default=None, help="PNG (default: --out with .png)")
    add_engine_option(c)


def _handshake_parsers(dsub) -> None:
    w = dsub.add_parser("wave-transmission", help="reflected, transmitted and absorbed energy of wave packets "
                                                  "through the solid handshake (coupling.waves)")
    w.add_argument("--wavelengths", default=None,
                   help="wavelengths in SPH spacings, comma separated (default 2,4,8,16,32)")
    w.add_argument("--quick", action="store_true", help="wavelengths 2 and 4 spacings only (a smoke run)")
    w.add_argument("--out", default="wave-transmission.h5", help="HDF5 output (default wave-transmission.h5)")
    w.add_argument("--law", choices=LAWS, default="jaumann",
                   help="the SPH solid's stress law (default jaumann: the crystal's linear constants)")
    _handshake_options(w)
    w.set_defaults(handler=waves_command)
    pt = dsub.add_parser("solid-patch", help="patch tests of the solid handshake at kT = 0 or at --kT "
                                             "(coupling.patch)")
    pt.add_argument("--strain", type=float, default=None,
                    help="patch strain, in (0, 0.01] at kT = 0 and (0, 0.1] at kT > 0 (default 1e-4 at kT = 0, 1e-2 at "
                         "kT > 0)")
    pt.add_argument("--mode", choices=("uniaxial", "shear"), default=None,
                    help="kT > 0: run this patch only (default both)")
    pt.add_argument("--kT", type=float, default=0.0, help="temperature of the run, >= 0 (default 0); kT > 0 needs "
                                                          "--solid")
    pt.add_argument("--solid", default=None, metavar="FILE.h5",
                    help="the crystal at --kT: a file of 'hybrid solid props --kT ... --out FILE.h5'")
    pt.add_argument("--transits", type=float, default=100.0, help="sound transit times held (default 100)")
    pt.add_argument("--out", default="solid-patch.h5", help="HDF5 output (default solid-patch.h5)")
    pt.add_argument("--law", choices=LAWS, default=None,
                    help="the SPH solid's stress law: cauchy-born (the crystal's bonds, every order of the strain) or "
                         "jaumann (the linear constants); default cauchy-born at kT = 0, jaumann at kT > 0")
    _handshake_options(pt)
    pt.set_defaults(handler=patch_command)


def _handshake_params(args):
    from hybrid.commands import check_output
    from hybrid.handshake import band_params

    check_output(args.out, "--out")
    check_output(args.png, "--png")
    kT = getattr(args, "kT", 0.0)
    law = args.law if args.law is not None else ("cauchy-born" if kT == 0 else "jaumann")
    return band_params(args.potential, spacing=args.spacing, kT=kT, solid=getattr(args, "solid", None), dr=args.dr,
                       overlap=args.overlap, damping=args.damping, substeps=args.substeps, law=law)


def waves_command(args: argparse.Namespace) -> int:
    from hybrid.handshake import QUICK_WAVELENGTHS, WAVELENGTHS, band_atoms, plot_waves, wave_table, write
    from hybrid.provenance import provenance

    if args.wavelengths is not None:
        try:
            lams = tuple(float(v) for v in args.wavelengths.split(","))
        except ValueError:
            raise ValueError(f"wavelengths: must be numbers separated by commas, got {args.wavelengths!r}") from None
        if not lams or min(lams) < 2 or max(lams) > 64:
            raise ValueError(f"wavelengths: must lie in 2..64 SPH spacings, got {args.wavelengths!r}")
    else:
        lams = QUICK_WAVELENGTHS if args.quick else WAVELENGTHS
    p = _handshake_params(args)
    tab = wave_table(p, lams, progress=not args.json, atoms=band_atoms(checked_engine(args.engine)))
    png = args.png or str(Path(args.out).with_suffix(".png"))
    write(args.out, "waves", p, tab, provenance())
    plot_waves(tab, png)
    if args.json:
        print(json.dumps({k: v for k, v in tab.items() if not k.startswith("_")}))
        return 0
    f = lambda v: "   n/a" if v is None else f"{100 * v:6.2f}"
    print(f"SPH spacing s = {p.s:.4g} sigma ({p.spacing} a), dr = {p.dr:g} s, {p.substeps} MD steps per SPH step")
    print("lambda/s  pol.   direction   R [%]   T [%]   A [%]   B [%]")
    for r in tab["_rows"]:
        d = "MD->SPH" if r["direction"] == "md_to_sph" else "SPH->MD"
        cells = [f(r[k] if np.isfinite(r[k]) else None) for k in ("R", "T", "A", "B")]
        note = "" if r["carried"] else ("  (no SPH wave at this frequency)" if not np.isfinite(r["R"])
                                        else "  (not through the band before an end)")
        print(f"{r['wavelength'] / p.s:8.3g}  {r['polarization'][:5]}  {d:9s} " + "  ".join(cells) + note)
    g = tab["goals"]
    long = {True: "met", False: "NOT met", None: "no such rows"}[g["long_waves"]]
    print(f"goals: lambda >= 8 s R < 2% and T >= 97%: {long}; "
          f"R < 20% everywhere: {'met' if g['all_R_below_20pc'] else 'NOT met'}; "
          f"|R + T + A + B - 1| <= {g['max_energy_error']:.1e}")
    print(f"wrote {args.out}, {png}")
    return 0


def patch_command(args: argparse.Namespace) -> int:
    from hybrid.handshake import band_atoms, patch_suite, write
    from hybrid.provenance import provenance

    if not (args.kT >= 0 and np.isfinite(args.kT)):
        raise ValueError(f"kT: must be >= 0, got {args.kT}")
    if args.strain is None:
        args.strain = 1e-4 if args.kT == 0 else 1e-2
    top = 0.01 if args.kT == 0 else 0.1
    if not (0 < abs(args.strain) <= top):
        raise ValueError(f"strain: must be in (0, {top:g}] in magnitude at kT = {args.kT:g}, got {args.strain}")
    if args.mode is not None and args.kT == 0:
        raise ValueError("mode: kT > 0 only (the kT = 0 suite runs both patches)")
    if not args.transits > 0:
        raise ValueError(f"transits: must be > 0, got {args.transits}")
    p = _handshake_params(args)
    atoms = band_atoms(checked_engine(args.engine))
    if p.kT > 0:
        return _thermal_patch(args, p, atoms)
    res = patch_suite(p, strain=args.strain, transits=args.transits,
                      progress=None if args.json else (lambda m: print(m, flush=True)), atoms=atoms)
    arrays = {}
    for mode, r in res["modes"].items():
        for key in ("md_y", "md", "sph_y", "sph"):
            arrays[f"profile/{mode}/{key}"] = r["profile"][key]
    write(args.out, "patch", p, res, provenance(), arrays)
    png = args.png or str(Path(args.out).with_suffix(".png"))
    _plot_patch(res, png)
    if args.json:
        print(json.dumps(res, default=float))
        return 0
    for mode, r in res["modes"].items():
        fs, f = r["forces_small"], r["forces"]
        print(f"{mode}: net force on the band / (sigma Lx) = {fs['net']:.2e} at strain {res['small_strain']:g}, "
              f"{f['net']:.2e} at {res['strain']:g}; added by the coupling {max(fs['coupling'], f['coupling']):.1e}; "
              f"largest single force {f['max_particle']:.2e}")
        pr = r["profile"]
        print(f"  static equilibrium: atoms' stress within {pr['md_deviation']:.2%}, SPH's within "
              f"{pr['sph_deviation']:.2%} of the far field")
        h = r["hold"]
        print(f"  held {res['transits']:g} transits: drift {h['drift']:.2g} sigma "
              f"({h['drift_over_strain_displacement']:.1e} of the strain's displacement), speed {h['speed']:.2g}")
        rp = r["ramp"]
        print(f"  driven ramp to {10 * res['strain']:g}: W = {rp['work']:.5g}, W - dE - A = {rp['residual']:.2g} "
              f"({rp['residual_over_work']:.1e} of W); W / (C eps^2 V / 2) = {rp['work_over_strain_energy']:.4f}")
    print(f"wrote {args.out}, {png}")
    return 0


def _thermal_patch(args, p, atoms) -> int:
    """``hybrid demo solid-patch --kT``: :func:`hybrid.handshake.thermal_patch_suite`, its table, HDF5 and PNG."""
    from hybrid.handshake import thermal_patch_suite, write
    from hybrid.provenance import provenance

    res = thermal_patch_suite(p, strain=args.strain, transits=args.transits,
                              progress=None if args.json else (lambda m: print(m, flush=True)), atoms=atoms,
                              modes=(args.mode,) if args.mode else ("uniaxial", "shear"))
    arrays = {f"series/{mode}/{k}": v for mode, r in res["modes"].items() for k, v in r.pop("series").items()}
    write(args.out, "patch", p, res, provenance(), arrays)
    png = args.png or str(Path(args.out).with_suffix(".png"))
    _plot_thermal(res, arrays, png)
    if args.json:
        print(json.dumps(res, default=float))
        return 0
    for mode, r in res["modes"].items():
        e = lambda d, f=".2%": f"{d['mean']:+{f}} +/- {d['err']:{f}}"
        print(f"{mode} at kT = {res['kT']:g}, strain {r['strain']:g}, {res['law']} law, {r['time']:.0f} time units "
              f"({res['transits']:g} transits):")
        print(f"  net force on the band / (sigma Lx) = {e(r['net'], '.1e')}")
        print(f"  stress: atoms (pure MD, virial) {e(r['md_stress'], '.4f')}, SPH (across a plane) "
              f"{e(r['sph_plane'], '.4f')}; difference {e(r['stress_difference'])} of sigma = {r['sigma']:.4f} "
              f"(error from blocks of whole periods of its {r['stress_difference_periods']['period']:.1f}-time-unit "
              f"oscillation: {r['stress_difference_periods']['err']:.2%})")
        print(f"  atoms across their plane {e(r['md_plane'], '.4f')} (less the SPH's: {e(r['plane_difference'])}); "
              f"SPH rows' kappa sigma {e(r['sph_stress'], '.4f')} (atoms less it: {e(r['law_difference'])})")
        print(f"  drift of the pure MD along the load: {r['drift']['difference']:+.2g} sigma "
              f"({r['drift']['over_error']:+.1f} standard errors)")
        print("  kT / bath kT by atom weight: " + ", ".join(f"{k}: {v['mean']:.3f} +/- {v['err']:.3f}"
                                                       for k, v in r["kT_classes"].items()))
        print(f"  free SPH kinetic energy per particle / kT: {e(r['sph_kinetic'], '.2f')}")
        led = r["ledger"]
        print(f"  ledger: W = {led['work']:.4g}, dE = {led['dE']:.4g}, A = {led['absorbed']:.4g}, the integrators' "
              f"delta_int = {led['delta_int']:.4g} (atoms {led['delta_md']:.3g}, SPH {led['delta_sph']:.3g}, kicks "
              f"{led['delta_kicks']:.3g}), W - dE - A - delta_int = {led['residual']:.3g}")
    print(f"wrote {args.out}, {png}")
    return 0


def _plot_thermal(res: dict, arrays: dict, png: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, len(res["modes"]), figsize=(5.5 * len(res["modes"]), 4), squeeze=False)
    for ax, (mode, r) in zip(axs[0], res["modes"].items()):
        t = arrays[f"series/{mode}/time"]
        k = max(1, t.size // 100)  # block means of k samples
        m = t.size // k * k
        block = lambda y: np.asarray(y)[:m].reshape(-1, k).mean(axis=1)
        for key, label in (("md", "atoms (pure MD, virial)"), ("sph_plane", "SPH (force across a plane)")):
            ax.plot(block(t), block(arrays[f"series/{mode}/{key}"]) / r["sigma"], label=label)
        ax.axhline(1.0, color="k", lw=0.8, ls=":")
        d, dp = r["stress_difference"], r["stress_difference_periods"]
        ax.set_title(f"{mode}, kT = {res['kT']:g}, strain {r['strain']:g}: md - sph = {100 * d['mean']:+.2f}% sigma\n"
                     f"+/- {100 * d['err']:.2f}% (blocking), {100 * dp['err']:.2f}% (whole periods of "
                     f"{dp['period']:.1f})", fontsize=9)
        ax.set_xlabel("time")
        ax.set_ylabel(f"stress / (C eps), block means of {k} samples")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def _plot_patch(res: dict, png: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    for ax, (mode, r) in zip(axs, res["modes"].items()):
        pr = r["profile"]
        ref = pr["reference"]
        ax.plot(np.array(pr["md_y"]), np.array(pr["md"]) / ref, ".", ms=3, label="atoms (row means, weight >= 0.1)")
        ax.plot(np.array(pr["sph_y"]), np.array(pr["sph"]) / ref, "o", mfc="none", ms=4, label="SPH particles")
        ax.axhspan(0.99, 1.01, color="0.9")
        ax.set_xlabel("y [sigma]")
        ax.set_ylabel("stress / far-field SPH stress")
        ax.set_title(f"{mode}, strain {res['strain']:g}: static equilibrium")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def background_pressure_option(text: str):
    """``--background-pressure``: 'auto' (the EOS pressure) or a number (ChannelParams checks the range)."""
    if text == "auto":
        return text
    try:
        return float(text)
    except ValueError:
        raise ValueError(f"background_pressure: must be 'auto' or a number >= 0, got {text!r}") from None


def _channel(args):
    """The channel the options describe; checks the options the dataclasses do not see first."""
    from coupling.channel import ChannelParams, md_transport

    from hybrid.commands import check_hdf5_input, check_output

    if args.seed < 0:
        raise ValueError(f"seed: must be >= 0, got {args.seed}")
    check_output(args.out, "--out")
    check_output(args.png, "--png")
    if args.transport:
        check_hdf5_input(args.transport, "--transport")
    eos = None
    if args.eos_table:
        from hybrid.eos.table import load_eos

        eos = load_eos(args.eos_table)
    transport = md_transport()
    if args.transport:
        from sph.transport_table import TransportTable

        transport = TransportTable.read(args.transport)
    kw = dict(nx=args.nx, md_height=args.md_height, sph_rows=args.sph_rows, buffer=args.buffer,
              kernel=args.kernel, dr=args.dr, window=args.window, interval=args.interval,
              transport=transport, seed=args.seed, background_pressure=background_pressure_option(args.background_pressure))
    if eos is not None:
        kw["eos"] = eos
    return ChannelParams(**kw)


def _cache_dir(args) -> Path:
    if args.cache:
        return Path(args.cache)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "hybrid"


def _fit_settings(rho: float, kT: float, quick: bool) -> dict:
    return {"rho": round(float(rho), 6), "kT": round(float(kT), 6), "iterations": 1 if quick else 3,
            "steps": 10_000 if quick else 20_000, "slab_steps": 40_000 if quick else 100_000,
            "version": 1}


def edge_force_cache(rho: float, kT: float, cache: Path, quick: bool = False) -> Path:
    """The cache file of the edge-force fit at ``(rho, kT)`` (named by its settings)."""
    settings = _fit_settings(rho, kT, quick)
    return Path(cache) / ("edge_force_" + "_".join(f"{k}{v}" for k, v in settings.items()) + ".json")


def store_edge_force(bf, path: Path) -> None:
    """Write ``bf`` as :func:`boundary_force` reads it back (floats as JSON: exact)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({**bf.todict(), "r": bf.r.tolist(), "g": bf.g.tolist()}))


def boundary_force(rho: float, kT: float, cache: Path, quick: bool = False):
    """The fitted edge force at ``(rho, kT)``, from the JSON cache when present."""
    from coupling.walls import BoundaryForce, fit_boundary_force

    path = edge_force_cache(rho, kT, cache, quick)
    if path.exists():
        data = json.loads(path.read_text())
        return BoundaryForce(data["d_max"], np.array(data["F"]), data["rho"], data["kT"],
                             np.array(data["r"]), np.array(data["g"]))
    settings = _fit_settings(rho, kT, quick)
    bf = fit_boundary_force(rho, kT, iterations=settings["iterations"], steps=settings["steps"],
                            slab_steps=settings["slab_steps"])
    try:
        store_edge_force(bf, path)
    except OSError:
        pass  # an unwritable cache only costs the refit next time
    return bf


def _md_zone(args):
    """The MD zone's engine of ``--engine``: the native zone or LAMMPS's (hybrid.lammps.zone)."""
    if checked_engine(args.engine) == "lammps":
        from hybrid.lammps.zone import LammpsZone

        return LammpsZone
    from coupling.md_zone import MDZone

    return MDZone


def _write(path: str, res: dict, bf, demo, engine: str, resumed_from: int = 0) -> None:
    import h5py

    from hybrid.provenance import provenance

    with h5py.File(path, "w") as f:
        f.attrs["layout"] = "hybrid-coupled/1"
        f.attrs["kind"] = res["kind"]
        f.attrs["engine"] = engine
        for k, v in provenance().items():
            f.attrs[k] = v
        f.attrs["demo"] = json.dumps(demo.todict(), default=float)
        f.attrs["summary"] = "\n".join(res["summary"])
        f.attrs["balance"] = json.dumps(res["balance"])
        f.attrs["resumed_from_step"] = resumed_from
        g = f.create_group("values")
        for k, v in res["values"].items():
            g.attrs[k] = json.dumps(v) if isinstance(v, dict) else v
        for zone in ("md", "sph"):
            g = f.create_group(zone)
            for k, v in res[zone].items():
                g.create_dataset(k, data=np.asarray(v, dtype=np.float64))
        g = f.create_group("flux_blocks")
        for k, v in res["flux_blocks"].items():
            g.create_dataset(k, data=v)
        res["ledger"].write(f.create_group("ledger"))
        g = f.create_group("boundary_force")
        g.attrs.update({"d_max": bf.d_max, "rho": bf.rho, "kT": bf.kT, "virial_pressure": bf.pressure()})
        for k in ("F", "r", "g"):
            g.create_dataset(k, data=getattr(bf, k))
        g = f.create_group("geometry")
        g.attrs.update(res["geometry"])
        g = f.create_group("analytic")
        g.attrs.update({k: v for k, v in res.get("analytic", {}).items()})
        if "startup" in res:
            g = f.create_group("startup")
            for k, v in res["startup"].items():
                if isinstance(v, np.ndarray):
                    g.create_dataset(k, data=v)
                else:
                    g.attrs[k] = v


def _shade(ax, geo: dict) -> None:
    ax.axvspan(geo["band_lo"], geo["y_edge"], color="0.85", zorder=0, label="overlap band")
    ax.axvline(geo["y_interface"], color="0.5", lw=0.8, ls=":")


def _plot_heat(res: dict, png: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    md, sph, geo, v = res["md"], res["sph"], res["geometry"], res["values"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ax = axes[0]
    _shade(ax, geo)
    sel = md["y"] < geo["y_edge"]
    ax.errorbar(md["y"][sel], md["kT"][sel], md["kT_err"][sel], fmt="o", ms=3, label="MD slabs")
    ax.errorbar(sph["y"], sph["kT"], sph["kT_err"], fmt="s", ms=3, label="SPH rows")
    y = np.linspace(0, geo["y_top"], 50)
    a = res["analytic"]
    ax.plot(y, a["offset"] + a["slope"] * y, "k-", lw=1,
            label=f"Fourier, kappa = {v['kappa_input']:g}, measured Q")
    demo = res["demo"]
    ax.plot([0, geo["y_top"]], [demo["kT_hot"], demo["kT_cold"]], "kx", ms=8, label="wall temperatures")
    ax.set_xlabel("y")
    ax.set_ylabel("kT")
    ax.legend(fontsize=7)
    ax.set_title("temperature")
    ax = axes[1]
    _shade(ax, geo)
    ax.errorbar(md["y"][sel], md["qy"][sel], md["qy_err"][sel], fmt="o", ms=3, label="MD (IK, slabs)")
    ax.errorbar(sph["y"], sph["qy"], sph["qy_err"], fmt="s", ms=3, mfc="none",
                label="SPH -kappa<grad T> (two-step diagnostic)")
    ax.errorbar([geo["y_plane"]], [v["Q_sph"]], [v["Q_sph_err"]], fmt="D", ms=7, color="C1",
                label="SPH flux across its mid-plane (dynamics)")
    ax.axhline(v["Q_interface"], color="k", lw=1, label="flux across the interface (ledger)")
    ax.set_xlabel("y")
    ax.set_ylabel("heat flux q_y")
    ax.legend(fontsize=7)
    ax.set_title("heat flux")
    fig.suptitle(f"coupled heat conduction: kappa_MD = {v['kappa_md']:.2f} +- {v['kappa_md_err']:.2f}, "
                 f"interface jump {v['jump']:+.3f} +- {v['jump_err']:.3f}", fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)


def _plot_couette(res: dict, png: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from coupling.analysis import couette_series

    md, sph, geo, v, st = res["md"], res["sph"], res["geometry"], res["values"], res["startup"]
    a = res["analytic"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    ax = axes[0]
    _shade(ax, geo)
    sel = md["y"] < geo["y_edge"]
    ax.errorbar(md["y"][sel], md["ux"][sel], md["ux_err"][sel], fmt="o", ms=3, label="MD slabs")
    ax.errorbar(sph["y"], sph["ux"], sph["ux_err"], fmt="s", ms=3, label="SPH rows")
    y = np.linspace(0, a["H"], 50)
    ax.plot(y, a["u0"] + (a["u1"] - a["u0"]) * y / a["H"], "k-", lw=1, label="no-slip Couette")
    ax.set_xlabel("y")
    ax.set_ylabel("u_x")
    ax.set_title(f"steady: eta_MD = {v['eta_md']:.2f} +- {v['eta_md_err']:.2f}")
    ax.legend(fontsize=7)
    ax = axes[1]
    _shade(ax, geo)
    ens = st["runs"].mean(axis=0)
    yy = np.linspace(0, a["H"], 200)
    series = couette_series(yy, st["t"], a["H"], a["u0"], a["u1"], st["nu"])
    picks = np.unique(np.linspace(0, st["t"].size - 1, 5).round().astype(int))
    for k, idx in enumerate(picks):
        c = f"C{k}"
        ax.plot(st["y"], ens[idx], "o", ms=2.5, color=c)
        ax.plot(yy, series[idx], "-", lw=1, color=c, label=f"t = {st['t'][idx]:.1f}")
    ax.set_xlabel("y")
    ax.set_ylabel("u_x")
    ax.set_title(f"start-up: {st['runs'].shape[0]}-run mean (points), series (lines)")
    ax.legend(fontsize=7)
    fig.suptitle(f"coupled Couette flow: start-up RMS error {100 * v['rms_ensemble']:.1f}% of U "
                 f"({st['runs'].shape[0]} runs)", fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=120)
    plt.close(fig)


def _report(res: dict, out: str, png: str) -> None:
    print("\n".join(res["summary"]))
    b = res["balance"]
    print("ledger balance (largest relative violation): " + ", ".join(f"{k} {v:.1e}" for k, v in b.items()))
    print(f"wrote {out} and {png}")


def _run_params(demo, bf, engine: str) -> dict:
    """What a checkpoint of a coupled demo must agree on: the demo, the edge force, the engine, the threads."""
    import hashlib

    import numba

    from hybrid import __version__

    return {"demo": demo.todict(), "edge_force_sha256": hashlib.sha256(bf.F.tobytes()).hexdigest(),
            "engine": engine, "threads": numba.get_num_threads(), "version": __version__}


def _run_demo(args, kind: str, run, demo, bf, plot, md_zone) -> int:
    """Run ``run(demo, bf)`` with the MD engine ``md_zone`` under the checkpoint of ``--out``,
    then write, plot and report."""
    ckpt, state = open_checkpoint(args, args.out, kind, _run_params(demo, bf, args.engine))
    resumed_from = 0 if state is None else ckpt.step
    with ckpt.guard():
        res = run(demo, bf, progress=True, checkpoint=ckpt, resume=state, md_zone=md_zone)
    png = args.png or str(Path(args.out).with_suffix(".png"))
    _write(args.out, res, bf, demo, args.engine, resumed_from)
    plot(res, png)
    ckpt.discard()
    _report(res, args.out, png)
    return 0


def heat_command(args: argparse.Namespace) -> int:
    from coupling.experiments import HeatDemo, run_heat

    ch = _channel(args)
    md_zone = _md_zone(args)
    kw = {"blocks": args.blocks or (4 if args.quick else 20), "block_time": args.block_time or (5.0 if args.quick else 100.0)}
    if args.quick:
        kw["warmup"] = 5.0
    demo = HeatDemo(kT_hot=args.hot, kT_cold=args.cold, channel=ch, **kw)
    bf = boundary_force(ch.rho, demo.channel.kT, _cache_dir(args), args.quick)
    return _run_demo(args, "coupled-heat", run_heat, demo, bf, _plot_heat, md_zone)


def couette_command(args: argparse.Namespace) -> int:
    from coupling.experiments import CouetteDemo, run_couette

    ch = _channel(args)
    md_zone = _md_zone(args)
    kw = {"blocks": args.blocks or (4 if args.quick else 24), "block_time": args.block_time or (5.0 if args.quick else 100.0)}
    if args.quick:
        kw.update(settle=5.0, sample_time=2.0)
    demo = CouetteDemo(u_top=args.u_top, runs=args.runs, startup_time=args.startup_time if not args.quick
                       else min(args.startup_time, 10.0), channel=ch, **kw)
    bf = boundary_force(ch.rho, ch.kT, _cache_dir(args), args.quick)
    return _run_demo(args, "coupled-couette", run_couette, demo, bf, _plot_couette, md_zone)
