r"""The coupled crack at the validation size (issue 17): both runs in one process, their cost side by side.

``hybrid demo coupled-crack`` with the strip ``--height 800`` sigma (default here) and the SPH spacing
``--spacing 8`` lattice constants, the band at its least half-width for that spacing
(:meth:`hybrid.coupled_crack.CoupledCrackParams.min_band`: overlap, ghost rows and two spacings of pure
MD either side, 62.9 sigma on the cold lattice: 64 here), the full-MD strip of the same options run after it in the same process
(no ``--full-md-file``), so that the atoms and the wall times are measured in the same run; the
command prints them with their ratios beside the goals (coupled over full: atoms <= 1/5, wall time
<= 1/4) under the side-by-side table of the figures.  The issue's least height, 400 sigma, cannot meet
the atom goal at this spacing: the least band holds 2 x 62.9 / 400 = 0.31 of the strip's atoms
(without the ghost rows); at 800 sigma 0.16.

Checkpoints: the command's, ``OUT.ckpt.0/.1`` beside ``--out``, every ``--checkpoint-every`` seconds
(default 300 s) and at SIGINT/SIGTERM (exit 130/143); the same command continues from the last one, bit
for bit (the wall times add up over the invocations); ``--restart`` starts over.

Measured (quiet 2-core machine, 1 seed, ``--solid`` a ``hybrid solid props --kT 0.01`` file): 18,432 atoms
in the band (+ SPH) against 117,832 in the full strip (0.156); the band at 1.06 s per sample (200 MD
steps: 0.29 us per atom-step), the full strip at 0.077 us per atom-step: a wall ratio near 0.6.  The
crack left the least band at t = 126 (broken bonds 19.8 sigma below the mid-plane, exit 3): the h = 800
crack wanders farther from the mid-plane than the least band allows; ``--band 100`` (0.25 of the atoms)
or a taller strip is the next try.  (Cut at the end of the measurement, :data:`hybrid.coupled_crack.END_LIGAMENT`,
that crack still stops with exit 3: it left the band 56 sigma from the free end.)  Reduced (therm-time 2, 10
samples of the loading, CPU time of one process on the loaded machine, the band's pruned list in): the coupled
seed 0.674 s per sample, the full strip 1.199 s: 0.56 (README, cost of the coupled crack).

Example::

    python examples/coupled_crack_validation.py --seeds 4 --out validation.h5
    python examples/coupled_crack_validation.py --seeds 4 --out validation.h5   # after a stop: continues
    python examples/coupled_crack_validation.py --height 400 --out v400.h5       # the issue's least height

Any other option of ``hybrid demo coupled-crack`` passes through (``--kT``, ``--length``, ...).
"""

from __future__ import annotations

import argparse
import math
import sys

from hybrid.cli import main

#: The validation size: height [sigma], SPH spacing [lattice constants].
HEIGHT, SPACING = 800.0, 8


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
            "--band", f"{band:g}", "--seeds", str(args.seeds), "--out", args.out, *rest]


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--height", type=float, default=HEIGHT, help=f"strip height [sigma] (default {HEIGHT:g})")
    ap.add_argument("--spacing", type=int, default=SPACING, help=f"SPH spacing in lattice constants (default {SPACING})")
    ap.add_argument("--band", type=float, default=None, help="band half-width [sigma] (default: the least)")
    ap.add_argument("--seeds", type=int, default=1, help="seeds of each run (default 1)")
    ap.add_argument("--out", default="coupled-crack-validation.h5", help="HDF5 output (checkpoints beside it)")
    args, rest = ap.parse_known_args()
    sys.exit(main(argv(args, rest)))
