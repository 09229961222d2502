"""Kinetic temperature of the atoms by distance from the mid-plane, through the thermalisation and the first
samples of the loading: the coupled band against the full strip (issue 17, README "the band's atoms colder").

The full strip holds every free atom in its Langevin bath while it thermalises and then its grip layers; the
coupled band holds only its coupling zones, in the handshake's fine-scale bath.  Printed per call of the run:
the phase, the sample, and kT_bin / kT = <m |v - v_load|^2> / (2 kT) (2D, m = 1) in 8-sigma bins of
|y - y_mid| (v_load = the loading's homogeneous streaming velocity, zero while thermalising).  Seed ``--seed``
of each (h = 100, kT = 0.01, rate 2e-4, the demo's defaults):

    python examples/coupled_crack_temperature.py --solid solid01.h5 --samples 12    # ~3 min a strip, one core
"""

import argparse

import numpy as np

import hybrid.coupled_crack as cc
from hybrid.crack import CrackParams, SeedRun

BINS = (0, 8, 16, 24, 32, 40)


def profile(x, v, y_mid, kT) -> list:
    """kT_bin / kT in the 8-sigma bins of |y - y_mid| (nan where a bin holds fewer than 10 atoms)."""
    d = np.abs(x[:, 1] - y_mid)
    out = []
    for a, b in zip(BINS[:-1], BINS[1:]):
        sel = (d >= a) & (d < b)
        out.append(round(0.5 * float(np.mean(np.sum(v[sel] ** 2, axis=1))) / kT, 3) if sel.sum() >= 10 else None)
    return out


def follow(run, x_v, y_mid, rate, kT, samples: int, label: str) -> None:
    """Advance ``run`` to ``samples`` samples of the loading, printing the profile after every call."""
    print(f"{label}: kT_bin / kT in bins of |y - y_mid| {list(BINS)}")
    while run.phase == "therm" or len(run.rows["strain"]) < samples:
        run.advance()
        x, v = x_v()
        v = v.copy()
        if run.phase != "therm":
            v[:, 1] -= rate * (x[:, 1] - run.yc)
        print(f"  {run.phase:5s} sample {len(run.rows['strain']):3d}", profile(x, v, y_mid, kT), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solid", help="hybrid solid props file at the run's kT (else computed, about a minute)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--samples", type=int, default=12, help="samples of the loading to follow")
    a = ap.parse_args()
    p = CrackParams(height=100.0, seeds=a.seed + 1)
    cp = cc.CoupledCrackParams(p)
    _, strip, geo, _ = cc.prepare(cp, solid=a.solid)
    full = SeedRun(p, strip, a.seed)
    free = ~full.grips
    follow(full, lambda: (full.st.x[free], full.st.v[free]), strip.y_mid, p.strain_rate, p.kT,
           a.samples, "full strip, free atoms")
    run = cc.CoupledSeedRun(cp, geo, a.seed)
    follow(run, lambda: (run.band.x, run.band.v), run.strip.y_mid, run.rate_free, p.kT, a.samples,
           "coupled band, all atoms")
    run.band.close()


if __name__ == "__main__":
    main()
