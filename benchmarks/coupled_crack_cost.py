"""The coupled crack's cost per sample at a (reduced) validation size: the band against the full strip, one process.

System: seed 0 of ``hybrid demo coupled-crack`` at ``--height`` (default 800 sigma), SPH spacing ``--spacing``
(8 a), band half-width ``--band`` (64 sigma, the least for that spacing), kT 0.01, the SPH step ``--substeps``
MD steps (default 10, the demo's), thermalised for ``--therm-time`` (2 here, 10 in the demo), and the full-MD
strip of the same options (:class:`hybrid.crack.SeedRun`), both in this process.  After the thermalisation and
one sample each (compilation), ``--samples`` samples of the loading (one time unit each: 200 MD steps), the two
runs' samples interleaved so that a change of load hits both alike; each timed by this process's CPU time
(``time.process_time``), one thread.  Printed: the medians per sample and per atom-step, the atom ratio and the
time ratio per sample (the issue's goals: atoms <= 1/5, wall time <= 1/4), and the load average.  The crystal at
kT comes from ``--solid`` (a ``hybrid solid props --kT 0.01`` file; without it a props run first).  Example::

    python benchmarks/coupled_crack_cost.py --solid solid01.h5 --samples 8
"""

from __future__ import annotations

import argparse
import os
import statistics
import time


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--height", type=float, default=800.0, help="strip height [sigma] (default 800)")
    ap.add_argument("--spacing", type=int, default=8, help="SPH spacing [lattice constants] (default 8)")
    ap.add_argument("--band", type=float, default=64.0, help="band half-width [sigma] (default 64)")
    ap.add_argument("--substeps", type=int, default=10, help="MD steps per SPH step (default 10)")
    ap.add_argument("--therm-time", type=float, default=2.0, help="thermalisation time (default 2)")
    ap.add_argument("--samples", type=int, default=8, help="timed samples of each run (default 8)")
    ap.add_argument("--solid", default=None, help="hybrid solid props file of the crystal at kT 0.01")
    args = ap.parse_args(argv)
    import hybrid.coupled_crack as cc
    from hybrid.crack import CrackParams, SeedRun

    p = CrackParams(height=args.height, therm_time=args.therm_time, seeds=1, solid=args.solid)
    cp = cc.CoupledCrackParams(p, band=args.band, spacing=args.spacing, substeps=args.substeps)
    _, strip_full, geo, _ = cc.prepare(cp, solid=args.solid)
    runs = (cc.CoupledSeedRun(cp, geo, 0), SeedRun(p, strip_full, 0))
    for r in runs:
        while r.phase == "therm":
            r.advance()
        r.advance()
    times = ([], [])
    load0 = os.getloadavg()[0]
    for _ in range(args.samples):
        for r, store in zip(runs, times):
            t0 = time.process_time()
            r.advance()
            store.append(time.process_time() - t0)
    c, f = (statistics.median(t) for t in times)
    band, full = runs[0].band, runs[1]
    nc, nf = len(band.x), full.st.n
    print(f"coupled {nc} atoms + {band.sph.n} SPH (substeps {args.substeps}): {c:.4f} s per sample "
          f"({1e6 * c / (nc * runs[0].chunk * args.substeps):.4f} us per atom-step)")
    print(f"full    {nf} atoms: {f:.4f} s per sample ({1e6 * f / (nf * full.chunk):.4f} us per atom-step)")
    print(f"atoms {nc / nf:.3f} (goal <= 0.2), time per sample {c / f:.3f} (goal <= 0.25); medians of {args.samples}, "
          f"CPU time, 1 thread, load {load0:.1f} -> {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
