"""Kinetic temperature of the atoms by distance from the mid-plane: the coupled band against the full strip
through the thermalisation and the loading, and the coupled band at rest under variants of its bath (issue 17,
README "The band's interior was colder").

kT_bin / kT = <m |v - v_load|^2> / (2 kT) (2D, m = 1) in 4-sigma bins of |y - y_mid| (v_load = the loading's
homogeneous streaming velocity, zero while thermalising).  h = 100, kT = 0.01, rate 2e-4, the demo's defaults.

**Follow** (default): seed ``--seed`` of the full strip (``--only full``) and of the coupled band (``--only
coupled``), one snapshot per call of each run (a thermalisation segment, then a sample), and the means over the
thermalisation's calls and over the samples.  The full strip holds every free atom in its Langevin bath while it
thermalises, then its grip layers; the coupled band its pure-MD atoms in the same Langevin while it thermalises
and its coupling zones in the handshake's bath (``--damping-ramp``, default the demo's 2 SPH spacings; 8 was the
ramp before, when the band's interior, without the thermalisation's Langevin, fell to 0.78-0.83 kT by sample 12;
now the atoms of weight 1 are at 0.98 kT over the thermalisation and 0.99 over samples 1-24, seed 0, README):

    python examples/coupled_crack_temperature.py --solid solid01.h5 --samples 24    # ~3 min a strip, one core

**At rest** (``--rest V1,V2,...``): the coupled band without its seed crack and without loading, from its thermal
start, for ``--time`` time units per variant, profiles averaged over windows of 2 time units (every 5th SPH step)
with the bath's net take per time (and a pure-MD Langevin's supply), then the mean over the second half.
Variants: ``default`` (the demo's), ``ramp:R`` (the damping ramped over R SPH spacings; 8: as it was),
``canonical`` (every coupled atom's bath at kT instead of c_i kT, the fine-scale bath off: the blended
Hamiltonian's own canonical state), ``langevin:RATE`` (plus a Langevin at kT on the pure-MD atoms, the ramp of
8), ``ghost-bath:RATE`` (the fine-scale bath at RATE on the coupling zones' weight-1 atoms, the ramp of 8),
``damping-floor:G`` (the damping at least G on every coupled atom, the ramp of 8):

    python examples/coupled_crack_temperature.py --solid solid01.h5 --rest ramp:8,default --time 40   # ~3 min

Seed 0, the mean of the bins within 24 sigma (the atoms of weight 1, |y - y_mid| < 22 sigma, and the overlap's
first sigma) over t = 20-40: ``ramp:8`` 0.794 kT, ``default`` 0.978,
``canonical`` 0.988 (the outer rows at 56 kT), ``langevin:1`` 0.913, ``ghost-bath:1`` 0.959, ``damping-floor:1``
0.983 (README, "The band's interior was colder").
"""

import argparse
from dataclasses import replace

import numpy as np

import hybrid.coupled_crack as cc
from hybrid.crack import CrackParams, SeedRun


def follow(run, x_v, y_mid, rate, kT, samples: int, label: str) -> None:
    """Advance ``run`` to ``samples`` samples of the loading, printing the profile after every call, then the
    means over the thermalisation's calls and over the samples."""
    print(f"{label}: kT_bin / kT in bins of |y - y_mid| from {cc.REST_EDGES.tolist()}")
    rows = {"therm": [], "load": []}
    while run.phase == "therm" or len(run.rows["strain"]) < samples:
        phase = run.phase
        run.advance()
        x, v = x_v()
        v = v.copy()
        if run.phase != "therm":
            v[:, 1] -= rate * (x[:, 1] - run.yc)
        prof = cc.temperature_bins(x, v, y_mid, kT)
        rows[phase].append(prof)
        print(f"  {phase:5s} sample {len(run.rows['strain']):3d}", np.round(prof, 3).tolist(), flush=True)
    for phase, r in rows.items():
        if r:
            m = np.mean(r, axis=0)
            print(f"  mean over the {phase} calls ({len(r)}):", np.round(m, 3).tolist(),
                  f"0-24 sigma {np.mean(m[:6]):.3f}")


def band_at_rest(cp: cc.CoupledCrackParams, geo: cc.Geometry, variant: str, seed: int, time: float) -> None:
    """The coupled band of ``geo`` at rest without its seed crack under ``variant`` (module docstring;
    :func:`hybrid.coupled_crack.band_at_rest`, :func:`hybrid.coupled_crack.rest_profile`)."""
    name, _, arg = variant.partition(":")
    if name not in ("default", "ramp", "canonical", "langevin", "ghost-bath", "damping-floor"):
        raise SystemExit(f"rest: unknown variant {variant!r}")
    if name != "default":  # the ramp given, or the bath's other variants on the ramp as it was
        geo = replace(geo, band=replace(geo.band, damping_ramp=float(arg) if name == "ramp" else 8.0))
    b = cc.band_at_rest(cp, geo, seed)
    kT = cp.crack.kT
    if name == "canonical":
        b._bath_T[:] = kT
        b._bath_rate[:] = 0.0
    elif name == "langevin":
        b.interior_rate = float(arg)  # the pure-MD Langevin, booked in the bath's take
    elif name == "ghost-bath":
        one = b.coupled[b.atom_index] & (b.c[b.atom_index] == 1.0)
        b._bath_rate[one] = np.maximum(b._bath_rate[one], float(arg))
    elif name == "damping-floor":
        gamma = b.bridge.ops[10]  # the damping's rates, read by the compiled operators
        gamma[:] = np.where(b.bridge.ops[11], np.maximum(gamma, float(arg)), gamma)
        ci = b.c[b.atom_index]
        b._bath_rate[:] = gamma * (1.0 - ci) / ci
    y_mid = 0.5 * (b.lay.y_bottom + b.lay.y_top)
    print(f"at rest, {variant}, seed {seed}: kT_bin / kT (kin) and <c m v^2> / (2 kT) (w) in bins of |y - y_mid| "
          f"from {cc.REST_EDGES.tolist()}; pure MD (no hat) to {np.abs(b.X[~b.coupled, 1] - y_mid).max():.2f} sigma, "
          f"weight 1 to {np.abs(b.X[b.c == 1.0, 1] - y_mid).max():.2f}")
    r = cc.rest_profile(b, time, say=lambda t, k, w, take: print(
        f"  t {t:6.2f} kin {np.round(k, 3).tolist()} w {np.round(w, 3).tolist()} bath's take per time {take:+.3f}",
        flush=True))
    print(f"  mean over the second half: kin {np.round(r['kin'], 3).tolist()}, 0-24 sigma {r['inner']:.3f}, "
          f"0-8 {r['pure_md']:.3f}; w {np.round(r['w'], 3).tolist()}; take per time {r['take']:+.3f}")
    b.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solid", help="hybrid solid props file at the run's kT (else computed, about a minute)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--samples", type=int, default=12, help="samples of the loading to follow")
    ap.add_argument("--only", choices=("both", "full", "coupled"), default="both")
    ap.add_argument("--damping-ramp", type=float, default=cc.CoupledCrackParams.damping_ramp)
    ap.add_argument("--rest", help="variants of the band at rest, comma-separated (module docstring)")
    ap.add_argument("--time", type=float, default=40.0, help="time units at rest per variant")
    a = ap.parse_args()
    p = CrackParams(height=100.0, seeds=a.seed + 1)
    cp = cc.CoupledCrackParams(p, damping_ramp=a.damping_ramp)
    _, strip, geo, _ = cc.prepare(cp, solid=a.solid)
    if a.rest:
        for variant in a.rest.split(","):
            band_at_rest(cp, geo, variant, a.seed, a.time)
        return
    if a.only in ("both", "full"):
        full = SeedRun(p, strip, a.seed)
        free = ~full.grips
        follow(full, lambda: (full.st.x[free], full.st.v[free]), strip.y_mid, p.strain_rate, p.kT,
               a.samples, "full strip, free atoms")
    if a.only in ("both", "coupled"):
        run = cc.CoupledSeedRun(cp, geo, a.seed)
        follow(run, lambda: (run.band.x, run.band.v), run.strip.y_mid, run.rate_free, p.kT, a.samples,
               f"coupled band, all atoms (damping ramp {cp.damping_ramp:g})")
        run.band.close()


if __name__ == "__main__":
    main()
