"""``hybrid run CASE.toml``: one of the paper's SPH test flows, with HDF5 snapshots, PNGs and validation figures.

Cases (see :mod:`hybrid.flows.config` for the file format and ``examples/*.toml``):
heat conduction between fixed walls, plane Couette flow (steady profile, viscous
heating, start-up transient) and Rayleigh-Benard convection; and the SPH elastic
solid's checks (:mod:`hybrid.flows.elastic`: elastic_wave, cantilever), which print
their figures and write no file.  ``--json`` prints a case's validation figures as
one JSON object (:data:`hybrid.flows.validation.JSON_FIGURES`) and nothing else on
stdout.  On an existing
output file the run continues from its last snapshot.  Exit status: 0 done,
2 bad input (one line naming the key), 3 blow-up (the last good snapshot is kept).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("run", help="run an SPH test flow from a TOML case file",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("case", help="case file (examples/heat_conduction.toml, couette.toml, rayleigh_benard.toml)")
    p.add_argument("--out", help="HDF5 output (default: CASE.h5 in the current directory); "
                                 "an existing file is continued")
    p.add_argument("--steps", type=int, help="total steps (default [run] steps of the case)")
    p.add_argument("--no-plots", action="store_true", help="write no PNG files")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the validation figures as one JSON object "
                                                       "(nothing else on stdout)")
    p.set_defaults(handler=run_command,
                   on_interrupt="any snapshots written so far are kept in the output file; "
                                "the same command continues from the last one")


def _pct(x: float) -> str:
    return f"{x:.2f} %"


def report_lines(fig: dict, case: str) -> list[str]:
    """Human-readable validation figures (``fig`` from :func:`hybrid.flows.validation.validate`)."""
    if case == "heat_conduction":
        lines = [f"heat conduction: interior |T - T_linear| max {_pct(fig['dev_T'])} of the temperature "
                 f"difference (all rows {_pct(fig['dev_T_all'])}; goal < 0.5 %)",
                 f"  where the interior's line meets the wall values: {fig['delta'][0]:.3f} behind the bottom surface,"
                 f" {fig['delta'][1]:.3f} behind the top one; fluid speed max {fig['vmax']:.2e}"]
        if "last_change_T" in fig:
            lines.append(f"  change over the last snapshot interval: {_pct(fig['last_change_T'])}")
        return lines
    if case == "couette":
        lines = [f"Couette steady velocity: interior |u - u_linear| max {_pct(fig['dev_u'])} of u (all rows "
                 f"{_pct(fig['dev_u_all'])}; goal < 0.5 %); departure from its own straight line "
                 f"{_pct(fig['linearity_u'])}",
                 f"  where the interior's line meets the wall speeds: {fig['delta'][0]:.3f} behind the bottom surface, "
                 f"{fig['delta'][1]:.3f} behind the top one",
                 f"viscous heating: interior |T - T_parabola| max {_pct(fig['dev_heating'])} of the rise "
                 f"{fig['rise']:.4g} (all rows {_pct(fig['dev_heating_all'])}; criterion < 5 %); "
                 f"SPH rise {fig['rise_sph']:.4g}"]
        for s in fig["startup"]:
            lines.append(f"start-up t = {s['t']:.4g} (t nu/H^2 = {s['t_nu_H2']:.4f}): interior |u - u_series| "
                         f"max {_pct(s['dev'])} of u (all rows {_pct(s['dev_all'])}; goal < 1 % from t nu/H^2 = 0.02)")
        return lines
    modes = ", ".join(f"{k} {v['Ra_c']:.1f}" for k, v in fig["modes"].items())
    lines = [f"Rayleigh-Benard: Ra = {fig['Ra']:.4g} (superadiabatic {fig['Ra_superadiabatic']:.4g}), "
             f"Pr = {fig['Pr']:.3g}, gH/c^2 = {fig['gH_over_c2']:.3g}; Boussinesq rigid-wall onset for this box: "
             f"{modes}",
             f"  linear stability of this compressible layer: Ra_c = {fig['Ra_c']:.1f} (superadiabatic "
             f"{fig['Ra_superadiabatic_c']:.1f}) at kH = {fig['kH_c']:.3f}; seeded rolls (kH = {fig['kH_seed']:.3f}) "
             f"grow at {fig['growth_rate_linear']:+.3g} chi/H^2"]
    if "Nu_end" in fig:
        verdict = "convection" if fig["convecting"] else "conduction (velocities decay)"
        lines += [f"  t = {fig['t_end']:.4g} = {fig['t_end_over_diffusion']:.3f} H^2/chi: kinetic energy "
                  f"{fig['ke_start']:.3g} -> {fig['ke_end']:.3g} (max {fig['ke_max']:.3g}), its growth rate "
                  f"{fig['ke_rate']:+.3g} chi/H^2 in the second half",
                  f"  SPH seeded rolls grow at {fig['growth_rate']:+.3g} chi/H^2 (oscillating at "
                  f"{fig['growth_frequency']:.3g}; fitted over t chi/H^2 = {fig['growth_window'][0]:.3g}-"
                  f"{fig['growth_window'][1]:.3g}, halves differ by {fig['growth_spread']:.2g}); linear theory "
                  f"{fig['growth_rate_linear']:+.3g}",
                  f"  Nu = {fig['Nu_end']:.4f} +- {fig['Nu_err']:.4f} at the end (max {fig['Nu_max']:.4f}), "
                  f"{fig['rolls']} rolls: {verdict}"]
    return lines


def run_command(args: argparse.Namespace) -> int:
    from hybrid.commands import check_hdf5_input, check_output
    from hybrid.flows import config, output, runner, validation

    from hybrid.flows import elastic

    if elastic.is_case(args.case):  # the SPH solid's checks: figures only, no output file
        try:
            fig = elastic.run_case(elastic.load_case(args.case))
        except elastic.SolidUnstable as exc:
            print(f"hybrid: unstable: {exc}", file=sys.stderr)
            return 3
        print(json.dumps(fig) if args.json else "\n".join(elastic.report_lines(fig)))
        return 0
    cfg = config.load(args.case)
    out = Path(args.out) if args.out else Path(Path(args.case).stem + ".h5")
    check_output(out, "--out")
    if out.exists():  # to be continued: it must be a flow file (its layout is checked on reading)
        check_hdf5_input(out, "--out")
    try:
        res = runner.run_flow(cfg, out, steps=args.steps, progress=not args.quiet)
    except runner.FlowUnstable as exc:
        print(f"hybrid: unstable: {exc}", file=sys.stderr)
        return 3
    run = output.Run(out)
    fig = validation.validate(run)
    say = (lambda line: print(line, file=sys.stderr)) if args.json else print
    say(f"{cfg.case}: {run.reference['N_fluid']} fluid particles, steps {res.start_step} -> {res.end_step} "
        f"({res.seconds:.1f} s), {len(run.steps)} snapshots in {out}")
    if args.json:
        print(json.dumps(validation.json_figures(cfg.case, fig)))
    else:
        for line in report_lines(fig, cfg.case):
            print(line)
    if not args.no_plots:
        from hybrid.flows import plots

        for png in plots.plot_run(run, fig, out.with_suffix("")):
            say(f"wrote {png}")
    return 0
