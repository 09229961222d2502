r"""A compression pulse from the SPH zone through the band into the MD zone: reflected fraction vs wavelength.

Acceptance item 4 of the coupling issue.  A single compression hump of length lambda runs
down the SPH zone of :func:`coupling.pulse.pulse_channel` (44 SPH rows over a 30 sigma MD
zone with a specular floor, ghost rows following the MD material) into the MD zone.  Each
seed's equilibrated state is copied into a run with the pulse and a twin without it; the
difference of the two isolates the pulse from the MD noise.  The reflected amplitude is the
least-squares projection of the up-running difference on the incident wave's shape, measured
as the wave arrives (``r_band``), divided by the amplitude ``a`` that the same hump keeps
after the same path through open fluid (the SPH fluid damps short waves strongly), see
:mod:`coupling.pulse`.  The table gives, per wavelength, r +- SE over seeds, the reflected
energy fraction R = r^2 with its two-SE upper end, and whether R < 5% is decided at two
standard errors.  Diagnostics: the windowed difference energy W (biased up by the twins'
decorrelated noise), the SPH top wall's own reflection ``r_wall`` (same normalisation), the
wave's measured speed, and the first example's two estimators over all rows (energy
difference, which can come out negative; squared amplitude difference, biased up).

Measured (``--runs 32``, seeds 1-32, amplitude 0.05; a from seeds 1-4): R = 0.065 +- 0.010,
0.054 +- 0.010 and 0.045 +- 0.006 at lambda = 2, 4 and 8 dr (r = 0.255 +- 0.020, 0.232 +- 0.022,
0.213 +- 0.013; a = 0.62, 0.70, 0.82).  The reflected energy is at the 5% level: at two SE it is
below 8.7%, 7.6% and 5.7%, and 32 runs do not decide whether it is below 5%.  The first
example's estimators on 16 runs at amplitude 0.02 (its default): energy difference +0.22 +- 0.30,
-0.01 +- 0.15, +0.01 +- 0.10; squared amplitude difference 0.17 +- 0.12, 0.18 +- 0.04,
0.27 +- 0.03.

Example::

    python examples/coupled_pulse.py --runs 32
"""

from __future__ import annotations

import argparse
import json
import sys

from coupling.pulse import R_LIMIT, pulse_channel, pulse_reflection


def table(res: dict) -> list[str]:
    """Lines of the result table of :func:`coupling.pulse.pulse_reflection`."""
    ch, s0, lim = res["channel"], res["seed"], format(R_LIMIT, ".0%")
    out = [f"sound speed c = {res['c']:.3f}, P = {res['P']:.3f}; dr = {ch['dr']}, h = {ch['h']:g}, "
           f"ghost window {ch['window']:g}, ghost rows {ch['ghost_rows']}, amplitude {res['amplitude']:g}, "
           f"{res['runs']} paired runs (seeds {s0}-{s0 + res['runs'] - 1})",
           "r = r_band / a: amplitude ratio at the band (r_band on the lossless incident shape, a = the "
           f"same path's attenuation in open fluid, seeds {s0}-{s0 + res['attenuation_runs'] - 1}); "
           "R = r^2, R_hi = (|r| + 2 SE)^2",
           f"{'lambda':>6} {'/dr':>4} | {'r_band +- SE':>16} {'a +- SE':>14} | {'r +- SE':>16} | "
           f"{'R':>6} {'R_hi':>6} | {'R<' + lim + '?':>9} | {'W +- SE':>15} {'r_wall':>6} {'c_eff':>5} | "
           f"{'energy diff':>15} {'ampl diff':>15}"]

    def pm(r, key, fmt):
        return f"{format(r[key], fmt)} +- {r[key + '_se']:.3f}"

    for r in res["rows"]:
        out.append(f"{r['lam']:6.1f} {r['lam_dr']:4.1f} | {pm(r, 'r', '+7.3f')} {pm(r, 'attenuation', '5.3f')} | "
                   f"{pm(r, 'r_rel', '+7.3f')} | {r['R']:6.4f} {r['R_hi']:6.4f} | {r['decided']:>9} | "
                   f"{pm(r, 'W', '6.3f')} {r['r_wall']:6.3f} {r['c_eff']:5.2f} | "
                   f"{pm(r, 'energy_difference', '+6.3f')} {pm(r, 'amplitude_difference', '6.3f')}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--wavelengths", type=float, nargs="+", default=[5.0, 10.0, 20.0])
    ap.add_argument("--runs", type=int, default=32, help="paired runs (seeds), >= 2")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--amplitude", type=float, default=0.05,
                    help="crest delta rho / rho (the signal over the MD noise grows with it)")
    ap.add_argument("--window", type=float, default=0.1, help="ghost window (must follow the wave)")
    ap.add_argument("--ghost-rows", default="follow", help="fixed or follow (default follow)")
    ap.add_argument("--equilibrate", type=float, default=20.0, help="coupled run before the pulse")
    ap.add_argument("--attenuation-runs", type=int, default=4,
                    help="seeds of the open-fluid runs that give a")
    ap.add_argument("--json", default=None, help="also write the result (with per-run values) to this file")
    args = ap.parse_args(argv)
    try:
        ch = pulse_channel(window=args.window, ghost_rows=args.ghost_rows)
        res = pulse_reflection(args.wavelengths, args.runs, seed=args.seed, amplitude=args.amplitude,
                               channel=ch, equilibrate=args.equilibrate,
                               attenuation_runs=args.attenuation_runs, progress=sys.stderr.isatty())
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
