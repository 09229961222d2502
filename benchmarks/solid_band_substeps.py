"""The solid handshake's MD sub-steps against the plain MD engine, per atom-step, on the same atoms.

System: the band of ``hybrid demo coupled-crack --quick`` (Holian LJ triangular crystal, SPH spacing
4 a, dr = 2 s, overlap 2 s, free ends along x, a seed crack), the band's thermal start at kT = 0.01
(:meth:`coupling.solid_band.SolidBand._maxwell`), dt = 0.005.  Timed, each per CPU second of this
process (``time.process_time``: other processes on a shared machine do not count), one thread:

* ``substeps``: :func:`coupling.solid_band.md_substeps` (``SolidBand._md_substeps``, 10 steps a call),
  timed inside coupled steps (``SolidBand.run``: the damping and bath keep the light atoms of the
  coupling zones at their temperature), the part of a coupled step that scales with the atoms; the
  whole coupled step too;
* ``md engine``: :class:`md.simulation.Simulation` (velocity Verlet, samples every 100 steps) on the
  same positions, velocities, box and crack;
* with ``--profile``, the parts of a sub-step alone: the effective-mass kick
  (:func:`coupling.bridging.accelerate`), the weighted pair forces over the inner (pruned) list, a list
  build (per build; the rebuilds and prunes per step are printed, the band's from
  :func:`coupling.solid_band.md_substeps`'s book).

Each figure is the median of ``--repeats`` runs of ``--steps`` MD steps after a warm-up
(compilation).  Example::

    python benchmarks/solid_band_substeps.py --steps 2000 --repeats 3 --profile
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def quick_band():
    """The coupled-crack quick band (:data:`hybrid.commands.demo.QUICK_COUPLED_CRACK`) at kT = 0.01."""
    from hybrid.commands.demo import QUICK_COUPLED_CRACK as Q
    from hybrid.coupled_crack import CoupledCrackParams, geometry
    from hybrid.crack import CrackParams, build_strip
    from coupling.solid_band import SolidBand, cold_solid

    p = CrackParams(height=Q["height"], length=Q["length"], crack_length=Q["crack_length"], kT=0.01)
    cp = CoupledCrackParams(p, band=Q["band"])
    solid = cold_solid(p.make_potential())
    geo = geometry(cp, solid, build_strip(p, solid.a))
    return SolidBand(geo.band, crack_length=p.crack_length)


def time_substeps(band, steps: int) -> tuple[float, float, float, float]:
    """CPU seconds per atom-step of the sub-steps and of the whole coupled step (the SPH, damping and
    bath included) over ``steps`` MD steps of ``band.run``, and list rebuilds and prunes per MD step
    (:func:`coupling.solid_band.md_substeps`'s book)."""
    calls = max(1, steps // band.p.substeps)
    inner = [0.0]
    substeps = band._md_substeps
    book0 = band._lst[-1].copy()

    def timed():
        t = time.process_time()
        substeps()
        inner[0] += time.process_time() - t

    band._md_substeps = timed
    t0 = time.process_time()
    band.run(calls)
    whole = time.process_time() - t0
    del band._md_substeps
    per = calls * band.p.substeps * len(band.x)
    rebuilds, prunes = (band._lst[-1][1:] - book0[1:]) / (calls * band.p.substeps)
    return inner[0] / per, whole / per, rebuilds, prunes


def md_engine(band):
    from md.integrators import VelocityVerlet
    from md.simulation import Simulation
    from md.state import MDState

    st = MDState(band.md_box.wrap(band.x), band.v.copy(), np.ones(len(band.x)), band.md_box)
    return Simulation(st, band.pot, VelocityVerlet(band.p.dt), skin=band.p.skin, threads=1,
                      crack=band.side if band.side.size else None)


def time_engine(sim, steps: int) -> float:
    t0 = time.process_time()
    sim.run(steps, sample_every=100, segment=max(100, steps // 100 * 100))
    return (time.process_time() - t0) / (steps * sim.state.n)


def profile(band, reps: int = 2000) -> dict:
    """CPU seconds per atom of one effective-mass kick, one weighted force pass, one list build."""
    from coupling.bridging import accelerate
    from hybrid.core.neighbours import build_half_list
    from md.forces import weighted_pair_forces

    n = len(band.x)
    box, pot = band.md_box, band.pot
    g = band.bridge.transfer(band.F_C) + band.f
    a = np.empty_like(g)
    out = {}
    t0 = time.process_time()
    for _ in range(reps):
        accelerate(band.bridge.ops, g, a)
    out["kick (accelerate)"] = (time.process_time() - t0) / (reps * n)
    start, jlist, image, shifts, _, offset = band._lst[:6]
    xw = band.x - offset
    f, w, none = np.empty_like(xw), np.zeros((2, 2)), np.zeros(0)
    t0 = time.process_time()
    for _ in range(reps):
        weighted_pair_forces(pot.kind, pot.params, xw, box.lengths, start, jlist, image, shifts, band.c, f, w, none)
    out["weighted forces"] = (time.process_time() - t0) / (reps * n)
    r = max(1, reps // 10)
    t0 = time.process_time()
    for _ in range(r):
        build_half_list(box.wrap(band.x), box.lengths, box.periodic, pot.r_cut + band.p.skin)
    out["list build (per build)"] = (time.process_time() - t0) / (r * n)
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="MD steps per timed run (default 2000)")
    ap.add_argument("--repeats", type=int, default=3, help="timed runs, median taken (default 3)")
    ap.add_argument("--profile", action="store_true", help="also time the parts of a sub-step")
    args = ap.parse_args(argv)
    band = quick_band()
    sim = md_engine(band)
    n = len(band.x)
    time_substeps(band, 10 * band.p.substeps)  # compile
    time_engine(sim, 100)
    sub, whole, eng = [], [], []
    rebuilds = prunes = 0.0
    for _ in range(args.repeats):  # interleaved: load changes hit both alike
        s, c, rebuilds, prunes = time_substeps(band, args.steps)
        sub.append(s)
        whole.append(c)
        eng.append(time_engine(sim, args.steps))
    s, c, e = statistics.median(sub), statistics.median(whole), statistics.median(eng)
    print(f"atoms {n}, SPH particles {band.sph.n}, dt {band.p.dt}, {args.steps} steps x {args.repeats}, "
          f"1 thread, CPU time")
    print(f"md_substeps      {1e6 * s:7.3f} us per atom-step  (list rebuilds per step {rebuilds:.3f}, prunes "
          f"{prunes:.3f})")
    print(f"coupled step     {1e6 * c:7.3f} us per atom-step  (SPH, damping, bath included)")
    print(f"md engine step   {1e6 * e:7.3f} us per atom-step  (list rebuilds per step "
          f"{sim.rebuilds / max(1, sim.state.step):.3f}, prunes {sim.prunes / max(1, sim.state.step):.3f})")
    print(f"ratio substeps / engine {s / e:7.2f}")
    if args.profile:
        for name, t in profile(band).items():
            print(f"  {name:24s} {1e6 * t:7.3f} us per atom")


if __name__ == "__main__":
    main()
