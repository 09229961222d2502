r"""A compression pulse from the SPH zone through the band into the MD zone: reflected fraction vs wavelength.

Acceptance item 4 of the coupling issue.  A single compression hump of length lambda runs
down the SPH zone of :func:`coupling.pulse.pulse_channel` (44 SPH rows over a 30 sigma MD
zone with a specular floor, ghost rows following the MD material) into the MD zone.  Each
seed's equilibrated state is copied into a run with a hump of amplitude +A and one with -A (an
antithetic pair); half their difference isolates the wave from the MD noise and cancels every
even order in A.  The reflected amplitude is the least-squares projection of the up-running odd
part on the incident wave's shape, measured as the wave arrives (``r_band``), divided by the
amplitude ``a`` that the same hump keeps after the same path through open fluid (the SPH fluid
damps short waves strongly), see :mod:`coupling.pulse`.  ``--launches`` pairs are laid one after
the other on each seed's trajectory (``--spacing`` apart).  The table gives, per wavelength,
r +- SE over seeds, the reflected energy fraction R = r^2 with its two-SE upper end, and whether
R < 5% is decided at two standard errors.  Diagnostics: the windowed odd-part energy W (biased
up by the decorrelated noise), the even part's projection ``r_even``, the SPH top wall's own
reflection ``r_wall`` (same normalisation) and the wave's measured speed.

Runs over disjoint seeds (``--seed``, ``--runs``, ``--json``) pool with ``--merge a.json b.json``.

Measured: see the README's coupled-demo table (pulse row).

Example::

    python examples/coupled_pulse.py --runs 32
"""

from __future__ import annotations

import argparse
import json
import sys

from coupling.pulse import R_LIMIT, merge, pulse_channel, pulse_reflection


def table(res: dict) -> list[str]:
    """Lines of the result table of :func:`coupling.pulse.pulse_reflection`."""
    ch, s0, lim = res["channel"], res["seed"], format(R_LIMIT, ".0%")
    out = [f"sound speed c = {res['c']:.3f}, P = {res['P']:.3f}; dr = {ch['dr']}, h = {ch['h']:g}, "
           f"ghost window {ch['window']:g}, ghost rows {ch['ghost_rows']}, amplitude +-{res['amplitude']:g}, "
           f"{res['runs']} seeds ({res['seeds']}) x {res['launches']} antithetic pairs {res['spacing']:g} apart",
           "r = r_band / a: amplitude ratio at the band (r_band on the lossless incident shape, a = the "
           f"same path's attenuation in open fluid, {len(res['rows'][0]['attenuation_per_seed'])} seeds); "
           "R = r^2, R_hi = (|r| + 2 SE)^2",
           f"{'lambda':>6} {'/dr':>4} | {'r_band +- SE':>16} {'a +- SE':>14} | {'r +- SE':>16} | "
           f"{'R':>6} {'R_hi':>6} | {'R<' + lim + '?':>9} | {'W +- SE':>15} {'r_even +- SE':>16} {'r_wall':>6} "
           f"{'c_eff':>5}"]

    def pm(r, key, fmt):
        return f"{format(r[key], fmt)} +- {r[key + '_se']:.3f}"

    for r in res["rows"]:
        out.append(f"{r['lam']:6.1f} {r['lam_dr']:4.1f} | {pm(r, 'r', '+7.3f')} {pm(r, 'attenuation', '5.3f')} | "
                   f"{pm(r, 'r_rel', '+7.3f')} | {r['R']:6.4f} {r['R_hi']:6.4f} | {r['decided']:>9} | "
                   f"{pm(r, 'W', '6.3f')} {pm(r, 'r_even', '+7.3f')} {r['r_wall']:6.3f} {r['c_eff']:5.2f}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--wavelengths", type=float, nargs="+", default=[5.0, 10.0, 20.0])
    ap.add_argument("--runs", type=int, default=32, help="seeds, >= 2")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--amplitude", type=float, default=0.05,
                    help="crest delta rho / rho of each pair's +- humps (0.1 asked the band's buffer for more "
                         "heat than it held)")
    ap.add_argument("--launches", type=int, default=2, help="antithetic pairs per seed, one after the other")
    ap.add_argument("--spacing", type=float, default=5.0, help="time between a seed's launches")
    ap.add_argument("--window", type=float, default=0.1, help="ghost window (must follow the wave)")
    ap.add_argument("--ghost-rows", default="follow", help="fixed or follow (default follow)")
    ap.add_argument("--equilibrate", type=float, default=20.0, help="coupled run before the pulse")
    ap.add_argument("--attenuation-runs", type=int, default=4,
                    help="seeds of the open-fluid runs that give a")
    ap.add_argument("--json", default=None, help="also write the result (with per-seed values) to this file")
    ap.add_argument("--merge", nargs="+", default=None, metavar="JSON",
                    help="print the table of these --json results of disjoint seeds, pooled; runs nothing")
    args = ap.parse_args(argv)
    try:
        if args.merge:
            res = merge([json.load(open(path)) for path in args.merge])
        else:
            ch = pulse_channel(window=args.window, ghost_rows=args.ghost_rows)
            res = pulse_reflection(args.wavelengths, args.runs, seed=args.seed, amplitude=args.amplitude,
                                   channel=ch, equilibrate=args.equilibrate, attenuation_runs=args.attenuation_runs,
                                   launches=args.launches, spacing=args.spacing, progress=sys.stderr.isatty())
    except (ValueError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print("\n".join(table(res)))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
