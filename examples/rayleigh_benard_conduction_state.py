"""Is the conduction state under gravity stationary?  A Rayleigh-Benard case without seed, 5 H^2/chi.

Takes a Rayleigh-Benard case file (default ``rayleigh_benard_onset_15.toml``, 1.5 times the
layer's threshold), narrows it to 8 spacings (no two-roll mode fits: the conduction state is
linearly stable there), removes the seed and the noise and runs it for ``--diffusion-times``
(default 5) H^2/chi, chi = kappa/(rho c_v) the engine's diffusivity (H^2/chi = 2000 for the
examples' layer, 11 111 steps of 0.9).  Prints, over all snapshots, the largest

* fluid speed, in units of chi_p/H (the scale of the rolls' speed);
* change of a row-mean temperature from the initial state, in units of the wall difference dT;
* particle displacement from the initial position, in spacings;
* the same for the row-mean density, relative to the mean density.

Usage: ``python examples/rayleigh_benard_conduction_state.py [CASE.toml] [--out-dir DIR]
[--diffusion-times 5]`` (one core: about 3 min).  Options of the case (e.g. ``shifting``) are
the file's.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import numpy as np

from hybrid.flows import config, output, runner

HERE = Path(__file__).resolve().parent


def narrow_case(src: Path, out_dir: Path, diffusion_times: float) -> Path:
    """``src`` at width 8, without seed or noise, for ``diffusion_times`` H^2/chi: the new file's path."""
    cfg = config.load(src)
    steps = int(round(diffusion_times * cfg.height ** 2 / cfg.fluid.chi / cfg.run.dt))
    text = src.read_text()
    for key, val in (("width", "8.0"), ("amplitude", "0.0"), ("noise", "0.0"), ("steps", str(steps)),
                     ("snapshot_every", str(max(1, steps // 50)))):
        text, n = re.subn(rf"^{key}\s*=.*$", f"{key} = {val}", text, flags=re.M)
        if n != 1 and key not in ("noise",):
            raise ValueError(f"{src.name}: expected one '{key} =' line, found {n}")
    path = out_dir / f"{src.stem}_conduction.toml"
    path.write_text(text)
    return path


def stationarity(run: output.Run) -> dict:
    """The largest changes of the docstring over the snapshots of ``run``."""
    ref, fl = run.reference, run.fluid
    H, dT = ref["H"], ref["dT"]
    first = run.snapshot(run.steps[0])
    y0 = first["x"][fl, 1]
    rows = np.unique(np.round(y0, 6), return_inverse=True)[1]
    count = np.bincount(rows)

    def row_mean(a):
        return np.bincount(rows, a) / count

    T0, rho0 = row_mean(first["kT"][fl]), row_mean(first["rho"][fl])
    out = {"v": 0.0, "T": 0.0, "x": 0.0, "rho": 0.0}
    for step in run.steps[1:]:
        s = run.snapshot(step)
        out["v"] = max(out["v"], float(np.linalg.norm(s["v"][fl], axis=1).max() / (ref["chi_p"] / H)))
        out["T"] = max(out["T"], float(np.abs(row_mean(s["kT"][fl]) - T0).max() / dT))
        d = s["x"][fl] - first["x"][fl]
        d[:, 0] -= run.box[0] * np.round(d[:, 0] / run.box[0])
        out["x"] = max(out["x"], float(np.linalg.norm(d, axis=1).max() / run.config["channel"]["spacing"]))
        out["rho"] = max(out["rho"], float(np.abs(row_mean(s["rho"][fl]) - rho0).max() / run.config["fluid"]["rho"]))
    out["t_over_diffusion"] = float(run.times[-1] * run.config["fluid"]["chi"] / H ** 2)
    return out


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
    print(json.dumps(stationarity(output.Run(out))))


if __name__ == "__main__":
    main()
