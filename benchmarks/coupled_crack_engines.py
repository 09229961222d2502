"""The coupled crack's band with its atoms native or in LAMMPS (``--engine``): wall time of the loading.

System: seed 0 of ``hybrid demo coupled-crack --quick --kT 0`` (Holian-Ravelo spline, band half-width 32,
SPH spacing 4 a, h = 90; ``--length``, crack a quarter of it), loaded at rate 1e-3 to ``--max-strain``
(:class:`hybrid.coupled_crack.CoupledSeedRun`).  kT = 0 so that no ``hybrid solid props`` run is needed and
the three runs follow one trajectory (``tests/test_lammps_band.py``).  Configurations, each in its own
process, one after another: native (1 thread), LAMMPS ``pair_style lepton`` at 1 rank and at 2 ranks
(``mpirun -np K`` from this interpreter's directory).  Timed: the loading run alone (the band built, numba
loaded), by the wall clock; printed with the ratio to native, the ledger's |W - dE - A| / W and the load
average at start and end (on a shared machine the figures move with it).  Example::

    python benchmarks/coupled_crack_engines.py                 # L = 60, strain 0.005
    python benchmarks/coupled_crack_engines.py --length 120 --json
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MPIRUN = Path(sys.executable).with_name("mpirun")
CONFIGS = (("native", 1), ("lammps", 1), ("lammps", 2))


def one(engine: str, length: float, max_strain: float) -> dict:
    """Build the band, time its loading run; rank 0 returns the figures."""
    from hybrid.coupled_crack import CoupledCrackParams, CoupledSeedRun, prepare
    from hybrid.crack import CrackParams

    p = CrackParams(height=90.0, length=length, crack_length=length / 4, strain_rate=1e-3, seeds=1, kT=0.0,
                    max_strain=max_strain, engine=engine)
    cp = CoupledCrackParams(p, band=32.0)
    run = CoupledSeedRun(cp, prepare(cp)[2], 0)
    try:
        t0 = time.perf_counter()
        r = run.run()
        wall = time.perf_counter() - t0
    finally:
        run.band.close()
    return {"engine": engine, "atoms": int(r["atoms"]), "sph": int(r["sph"]), "sph_steps": run.band.steps,
            "wall_s": wall, "ledger_rel": float(r["ledger_rel"])}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--length", type=float, default=60.0, help="strip length L [sigma] (default 60)")
    ap.add_argument("--max-strain", type=float, default=0.005, help="end of the loading (default 0.005)")
    ap.add_argument("--json", action="store_true", help="also print one JSON line")
    ap.add_argument("--engine", default=None, help=argparse.SUPPRESS)  # one configuration, in this process
    a = ap.parse_args()
    if a.engine is not None:
        from hybrid.lammps.parallel import run_as_root

        res = run_as_root(one, a.engine, a.length, a.max_strain)
        if isinstance(res, dict):
            print(json.dumps(res))
        return
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p),
           "NUMBA_NUM_THREADS": "1"}
    print(f"load average at start: {os.getloadavg()[0]:.1f}")
    rows = []
    for engine, ranks in CONFIGS:
        cmd = [sys.executable, __file__, "--engine", engine, "--length", str(a.length), "--max-strain", str(a.max_strain)]
        if engine == "lammps":
            cmd = [str(MPIRUN), "-np", str(ranks)] + cmd
        out = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True).stdout.strip().splitlines()
        rows.append({**json.loads(out[-1]), "ranks": ranks})
    base = rows[0]["wall_s"]
    print(f"{rows[0]['atoms']} atoms + {rows[0]['sph']} SPH particles, {rows[0]['sph_steps']} SPH steps")
    for r in rows:
        print(f"{r['engine']:7s} {r['ranks']} {'rank ' if r['engine'] == 'lammps' else 'thread'}  {r['wall_s']:8.2f} s"
              f"  {r['wall_s'] / base:5.2f}x native  ledger {r['ledger_rel']:.2g}")
    print(f"load average at end: {os.getloadavg()[0]:.1f}")
    if a.json:
        print(json.dumps(rows))


if __name__ == "__main__":
    main()
