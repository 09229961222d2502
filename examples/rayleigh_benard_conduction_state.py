"""Is the conduction state under gravity stationary?  A Rayleigh-Benard case without seed, 5 H^2/chi.

Takes a Rayleigh-Benard case file (default ``rayleigh_benard_onset_15.toml``, 1.5 times the
layer's threshold), narrows it to 8 spacings (no two-roll mode fits: the conduction state is
linearly stable there), removes the seed and the noise and runs it for ``--diffusion-times``
(default 5) H^2/chi, chi = kappa/(rho c_v) the engine's diffusivity (H^2/chi = 2000 for the
examples' layer, 11 111 steps of 0.9).  Prints :func:`hybrid.flows.validation.stationarity`: the
largest fluid speed (chi_p/H), change of a row-mean temperature (dT) and density (mean density)
and particle displacement (spacings), from the start and over the second half (``*_late``).

Usage: ``python examples/rayleigh_benard_conduction_state.py [CASE.toml] [--out-dir DIR]
[--diffusion-times 5]`` (one core: about 3 min).  Options of the case (e.g. ``shifting``) are
the file's.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


from hybrid.flows import config, output, runner, validation

HERE = Path(__file__).resolve().parent


def narrow_case(src: Path, out_dir: Path, diffusion_times: float) -> Path:
    """``src`` narrowed (:func:`hybrid.flows.validation.conduction_case`): the new file's path."""
    path = out_dir / f"{src.stem}_conduction.toml"
    path.write_text(validation.conduction_case(src.read_text(), config.load(src), diffusion_times))
    return path


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("case", nargs="?", default=str(HERE / "rayleigh_benard_onset_15.toml"))
    p.add_argument("--out-dir", default=".", help="where the narrowed case and its HDF5 file go (default: here)")
    p.add_argument("--diffusion-times", type=float, default=5.0, help="run length in H^2/chi (default 5)")
    args = p.parse_args(argv)
    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = narrow_case(Path(args.case), out_dir, args.diffusion_times)
    out = path.with_suffix(".h5")
    runner.run_flow(config.load(path), out, progress=True,
                    command_line=f"python examples/rayleigh_benard_conduction_state.py {args.case}")
    print(json.dumps(validation.stationarity(output.Run(out))))


if __name__ == "__main__":
    main()
