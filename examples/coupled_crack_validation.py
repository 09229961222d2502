r"""The coupled crack at the validation size (issue 17): both runs in one process, their cost side by side.

``hybrid demo coupled-crack`` with the strip ``--height 2000`` sigma (default here; ``--length`` 160 as
the demo's: a short crack in a tall sample, the case a hybrid is for), loaded at ``--strain-rate 4.5e-5``
(default here: the demo's 2e-4 times sqrt(100/2000); at 2e-4 the h = 2000 crack left the least band at
t = 120, broken bonds 19.9 sigma off the mid-plane), the SPH spacing ``--spacing 8`` lattice constants, the
band at its least half-width for that spacing
(:meth:`hybrid.coupled_crack.CoupledCrackParams.min_band`: overlap, ghost rows and two spacings of pure
MD either side, 62.9 sigma on the cold lattice: 64 here), the full-MD strip of the same options run after it in the same process
(no ``--full-md-file``), so that the atoms and the wall times are measured in the same run; the
command prints them with their ratios beside the goals (coupled over full: atoms <= 1/5, wall time
<= 1/4) under the side-by-side table of the figures.  The issue's least height, 400 sigma, cannot meet
the atom goal at this spacing: the least band holds 2 x 62.9 / 400 = 0.31 of the strip's atoms
(without the ghost rows); at 800 sigma 0.16, at 2000 sigma 0.063.

Checkpoints: the command's, ``OUT.ckpt.0/.1`` beside ``--out``, every ``--checkpoint-every`` seconds
(default 300 s) and at SIGINT/SIGTERM (exit 130/143); the same command continues from the last one, bit
for bit (the wall times add up over the invocations); ``--restart`` starts over.

Measured (22 Dec, 2-core AMD EPYC shared with niced jobs, load 2-4; ``--solid`` a ``hybrid solid props --kT
0.01`` file; 1 seed): 18,432 atoms in the band against 292,236 in the full strip (0.063), wall 303 s against
1382 s (0.219, both under that load); initiation strain 0.013722 against 0.012171 (+12.7%: Monaghan's
artificial stress as it is softens the SPH, which is 94% of this strip), crack speed 0.2782 against 0.2781
c_R.  With ``--artificial-stress-share returned`` (the coupled seed alone, the same seed, against this full
strip): initiation 0.011875 (-2.4%), speed 0.2818 c_R (+1.3%); grip-stress slopes over 0.2-0.8 eps_init
58.83 (returned) and 50.18 (kept) against 56.18.  With ``--law cauchy-born --artificial-stress-share returned``
(the same way): initiation 0.012055 (-1.0%), speed 0.2826 c_R (+1.6%), slope 57.34 (+2.1%).  Before, at h = 800 (rate 2e-4), the crack left the least
band at t = 126 (broken bonds 19.8 sigma below the mid-plane, exit 3).

Example::

    python examples/coupled_crack_validation.py --solid solid01.h5 --out validation.h5   # 1 seed, ~30 min
    python examples/coupled_crack_validation.py --solid solid01.h5 --out validation.h5   # after a stop: continues
    python examples/coupled_crack_validation.py --solid solid01.h5 --artificial-stress-share returned --out vr.h5

Any other option of ``hybrid demo coupled-crack`` passes through (``--kT``, ``--length``, ...).
"""

from __future__ import annotations

import argparse
import math
import sys

from hybrid.cli import main

#: The validation size: height [sigma], SPH spacing [lattice constants], strain rate (module docstring).
HEIGHT, SPACING, RATE = 2000.0, 8, 4.5e-5


def least_band(spacing: int, potential: str = "holian-lj") -> float:
    """The least band half-width [sigma] for ``spacing``: the kT = 0 lattice's plus 1% (the band is laid out
    on the crystal's lattice at the run's kT, expanded by less than that up to kT ~ 0.1), rounded up."""
    from hybrid.coupled_crack import CoupledCrackParams
    from hybrid.crack import CrackParams, material

    a = material(CrackParams(potential=potential))["a"]
    return float(math.ceil(1.01 * CoupledCrackParams(spacing=spacing).min_band(spacing * a)))


def argv(args: argparse.Namespace, rest: list) -> list:
    band = args.band if args.band is not None else least_band(args.spacing)
    return ["demo", "coupled-crack", "--height", f"{args.height:g}", "--spacing", str(args.spacing),
            "--band", f"{band:g}", "--strain-rate", f"{args.strain_rate:g}", "--seeds", str(args.seeds),
            "--out", args.out, *rest]


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--height", type=float, default=HEIGHT, help=f"strip height [sigma] (default {HEIGHT:g})")
    ap.add_argument("--spacing", type=int, default=SPACING, help=f"SPH spacing in lattice constants (default {SPACING})")
    ap.add_argument("--band", type=float, default=None, help="band half-width [sigma] (default: the least)")
    ap.add_argument("--strain-rate", type=float, default=RATE, help=f"grip strain rate (default {RATE:g})")
    ap.add_argument("--seeds", type=int, default=1, help="seeds of each run (default 1)")
    ap.add_argument("--out", default="coupled-crack-validation.h5", help="HDF5 output (checkpoints beside it)")
    args, rest = ap.parse_known_args()
    sys.exit(main(argv(args, rest)))
