r"""A compression pulse from the SPH zone through the band into the MD zone: reflected fraction vs wavelength.

Acceptance item 4 of the coupling issue.  A single compression hump of length lambda runs
down the SPH zone of :func:`coupling.pulse.pulse_channel` (44 SPH rows over a 30 sigma MD
zone with a specular floor, ghost rows following the MD material) into the MD zone.  Each
seed's equilibrated state is copied into a run with the pulse and a twin without it; the
difference of the two isolates the pulse from the MD noise.  The reflected amplitude is the
least-squares projection of the up-running difference on the incident wave's shape, measured
as the wave arrives (:mod:`coupling.pulse`).  The table gives, per wavelength, the amplitude
ratio r +- SE over seeds, the reflected energy fraction R = r^2 with its two-SE upper end,
and whether R < 5% is decided at two standard errors.  Diagnostic columns: the windowed
difference energy W (an upper bound on the reflected energy of any shape, biased up by the
twins' decorrelated noise), the wave's measured speed, and the first example's two
estimators over all rows (energy difference; squared amplitude difference).

Example::

    python examples/coupled_pulse.py --runs 16
"""

from __future__ import annotations

import argparse
import json
import sys

from coupling.pulse import R_LIMIT, pulse_channel, pulse_reflection


def table(res: dict) -> list[str]:
    """Lines of the result table of :func:`coupling.pulse.pulse_reflection`."""
    out = [f"sound speed c = {res['c']:.3f}, P = {res['P']:.3f}; dr = {res['channel']['dr']}, "
           f"h = {res['channel']['h']:g}, ghost window {res['channel']['window']:g}, ghost rows "
           f"{res['channel']['ghost_rows']}, amplitude {res['amplitude']:g}, {res['runs']} paired runs "
           f"(seeds {res['seed']}-{res['seed'] + res['runs'] - 1})",
           f"{'lambda':>6} {'/dr':>4} | {'r +- SE':>16} | {'R = r^2':>7} {'R_hi':>6} | "
           f"{'R<' + format(R_LIMIT, '.0%') + '?':>9} | {'W +- SE':>15} | {'c_eff':>12} | "
           f"{'energy diff':>15} {'ampl diff':>15}"]
    for r in res["rows"]:
        out.append(f"{r['lam']:6.1f} {r['lam_dr']:4.1f} | {r['r']:+7.3f} +- {r['r_se']:.3f} | "
                   f"{r['R']:7.4f} {r['R_hi']:6.4f} | {r['decided']:>9} | {r['W']:6.3f} +- {r['W_se']:.3f} | "
                   f"{r['c_eff']:5.2f} +- {r['c_eff_se']:.2f} | {r['energy_difference']:+6.3f} +- "
                   f"{r['energy_difference_se']:.3f} {r['amplitude_difference']:6.3f} +- "
                   f"{r['amplitude_difference_se']:.3f}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--wavelengths", type=float, nargs="+", default=[5.0, 10.0, 20.0])
    ap.add_argument("--runs", type=int, default=16, help="paired runs (seeds), >= 2")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--amplitude", type=float, default=0.02)
    ap.add_argument("--window", type=float, default=0.1, help="ghost window (must follow the wave)")
    ap.add_argument("--ghost-rows", default="follow", help="fixed or follow (default follow)")
    ap.add_argument("--equilibrate", type=float, default=20.0, help="coupled run before the pulse")
    ap.add_argument("--json", default=None, help="also write the result (with per-run values) to this file")
    args = ap.parse_args(argv)
    try:
        ch = pulse_channel(window=args.window, ghost_rows=args.ghost_rows)
        res = pulse_reflection(args.wavelengths, args.runs, seed=args.seed, amplitude=args.amplitude,
                               channel=ch, equilibrate=args.equilibrate, progress=sys.stderr.isatty())
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print("\n".join(table(res)))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(res, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
