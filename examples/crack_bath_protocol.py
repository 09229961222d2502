"""The full strip's loading bath and its crack speed (issue 17; README, "The coupled crack", "The full strip's
loading bath").

``hybrid demo crack`` thermalises every free atom, then during loading keeps its Langevin bath
(:class:`md.loading.Langevin`, damping ``CrackParams.damping``) on a ``bath`` layer next to each grip: it damps
those atoms towards v = 0 in the lab frame although they move with the grips, so it drags them, and it absorbs the
waves the running crack sends to the grips.  The coupled strip has no such layer (its SPH grips reflect).  This
runs seeds of the full strip (h = 100, L = 160, a0 = 40, kT = 0.01, rate 2e-4 by default) with the loading bath

* ``a``: as ``hybrid demo crack`` (the reference);
* ``b``: none (NVE from the start of loading; the thermalisation as ``a``);
* ``c``: damped towards the programmed streaming velocity :math:`u_y = 2 v_g (y - y_c)/g` (g the grips' gap,
  :math:`v_g` their speed), :math:`v \\leftarrow u + c_1 (v - u) + \\sqrt{(1 - c_1^2) kT}\\,g`: no drag, still absorbing
  (u taken at the start of every compiled chunk of steps; it changes by 2e-4 of itself over one);
* ``d``: ``--slow``-times longer damping time (default 10: a tenth of the drag and of the absorption rate);

each seed from the same thermalised start as ``a`` (the seeds' streams are the command's), and prints per variant the
speed / c_R, initiation strain and grip-stress modulus over the measurement of the coupled comparison
(:func:`hybrid.coupled_crack.measured`, :func:`hybrid.coupled_crack.modulus`), and the grip stress less
46 times the strain averaged over strains 0.004-0.02 (before initiation: the drag shows as an offset) and the
grip work per length (``--length``) at strain 0.016.

    python examples/crack_bath_protocol.py --variants a b c d --seeds 0 1 2 3 --solid solid01.h5 --out bath.json
    # ~1-2 min a seed on a quiet core; the variants and seeds can be split over processes and merged with --merge
"""

import argparse
import json
import math
import time

import numpy as np

import hybrid.coupled_crack as cc
import hybrid.crack as hc
from coupling import analysis
from hybrid.crack import CrackParams, SeedRun, loading_simulation

VARIANTS = ("a", "b", "c", "d")


class _Streaming:
    """A bath generator whose normals carry :math:`(1 - c_1) u / s` (variant ``c``): the Langevin update
    :math:`v \\leftarrow c_1 v + s g` of :func:`md.loading.langevin_step` then damps towards the streaming velocity u."""

    def __init__(self, rng, st, strip, speed: float, c1: float, kT: float):
        self.rng, self.st, self.strip, self.speed, self.c1 = rng, st, strip, speed, c1
        self.idx = np.flatnonzero(strip.bath)  # the bath's rows of the noise (md.simulation: sorted indices)
        self.s = math.sqrt((1.0 - c1 * c1) * kT)

    @property
    def bit_generator(self):
        return self.rng.bit_generator

    def standard_normal(self, shape):
        g = self.rng.standard_normal(shape)
        x = self.st.x
        top, bot = x[self.strip.top, 1].mean(), x[self.strip.bottom, 1].mean()
        u = 2.0 * self.speed * (x[self.idx, 1] - 0.5 * (top + bot)) / (top - bot)
        g[:, :, 1] += (1.0 - self.c1) * u[None, :] / self.s
        return g


class BathRun(SeedRun):
    """:class:`hybrid.crack.SeedRun` with the loading bath of ``variant`` (module docstring)."""

    def __init__(self, p: CrackParams, strip, seed: int, variant: str, slow: float):
        self.variant, self.slow = variant, slow
        super().__init__(p, strip, seed)

    def _load_sim(self, speed: float):
        from md.integrators import VelocityVerlet
        from md.loading import Grip, Langevin
        from md.simulation import Simulation

        p, strip, st = self.p, self.strip, self.st
        if self.variant in ("a", "c"):
            sim = loading_simulation(p, strip, st, speed, self.bath_seed)
            if self.variant == "c":
                th = sim.thermostat
                th.rng = _Streaming(th.rng, st, strip, speed, math.exp(-p.dt / th.damping), p.kT)
            return sim
        th = Langevin(p.kT, self.slow * p.damping, strip.bath, seed=self.bath_seed) if self.variant == "d" else None
        return Simulation(st, p.make_potential(), VelocityVerlet(p.dt),
                          grips=[Grip(strip.bottom, [0.0, -speed]), Grip(strip.top, [0.0, speed])],
                          thermostat=th, crack=strip.side)


def one(p: CrackParams, strip, c_R: float, seed: int, variant: str, slow: float) -> dict:
    t0 = time.time()
    r = BathRun(p, strip, seed, variant, slow).run()
    m = cc.measured(r, strip)
    e = m["eps_init"] if np.isfinite(m["eps_init"]) else p.max_strain
    sel = (r["strain"] > 0.004) & (r["strain"] < 0.02)
    return {"v_tip_over_cR": m["v_tip"] / c_R, "eps_init": m["eps_init"], "modulus": cc.modulus(m, e),
            "stress_offset": float(np.mean(r["stress"][sel] - 46.0 * r["strain"][sel])),
            "work_per_length": float(np.interp(0.016, r["strain"], r["work"]) / p.length),
            "left_midplane": bool(m["left_midplane"]), "ledger_rel": r["ledger_rel"], "wall_s": time.time() - t0}


def mean_err(vals) -> list:
    """Mean over the seeds and its standard error, the non-finite left out (:func:`coupling.analysis.mean_err`)."""
    return [float(x) for x in analysis.mean_err(vals)]


def report(res: dict) -> dict:
    out = {}
    for v, seeds in sorted(res.items()):
        ks = sorted(seeds, key=int)
        out[v] = {key: mean_err([seeds[k][key] for k in ks])
                  for key in ("v_tip_over_cR", "eps_init", "modulus", "stress_offset", "work_per_length")}
        out[v]["seeds"] = [int(k) for k in ks]
        out[v]["v_tip_over_cR_seeds"] = [seeds[k]["v_tip_over_cR"] for k in ks]
        out[v]["left_midplane"] = sum(seeds[k]["left_midplane"] for k in ks)
        ref = res.get("a", {})
        both = [k for k in ks if k in ref]
        if v != "a" and len(both) > 1:
            out[v]["paired_speed_difference"] = mean_err([seeds[k]["v_tip_over_cR"] - ref[k]["v_tip_over_cR"]
                                                          for k in both])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    ap.add_argument("--height", type=float, default=100.0)
    ap.add_argument("--slow", type=float, default=10.0, help="variant d: damping time over CrackParams.damping")
    ap.add_argument("--solid", default=None, help="hybrid solid props file at kT = 0.01 (default: computed, ~1 min)")
    ap.add_argument("--out", default=None, help="JSON of every seed's figures and the summary")
    ap.add_argument("--merge", nargs="+", default=None, metavar="JSON", help="merge earlier --out files, run nothing")
    args = ap.parse_args()
    if args.merge:
        res: dict = {}
        for path in args.merge:
            for v, seeds in json.load(open(path))["seeds"].items():
                res.setdefault(v, {}).update(seeds)
    else:
        p = CrackParams(height=args.height, seeds=max(args.seeds) + 1)
        props = hc.crystal(p, args.solid)[0]  # the crystal of hybrid.coupled_crack.prepare (and of its full strip)
        grif = hc.griffith(p, hc.material(p), props, "props")
        strip = hc.build_strip(p, hc.lattice(props))
        res = {}
        for v in args.variants:
            for k in args.seeds:
                res.setdefault(v, {})[str(k)] = one(p, strip, grif["c_R"], k, v, args.slow)
                print(v, k, json.dumps(res[v][str(k)]), flush=True)
                if args.out:
                    json.dump({"seeds": res, "summary": report(res)}, open(args.out, "w"), indent=1)
    summary = report(res)
    if args.out:
        json.dump({"seeds": res, "summary": summary}, open(args.out, "w"), indent=1)
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
