"""Grip work per length before initiation: the coupled strip (its layout, and with ``--extra-rows`` more SPH rows
either side) against the full strip, at the same quoted strain (README, "The held span was not what made the
crack fast").

A strip of held height d at strain eps stores about E eps^2 d / 2 per length; the running crack's energy release
rate G follows it.  This loads seed ``--seed`` of each strip to ``--max-strain`` (below initiation; h = 100,
kT = 0.01, rate 2e-4 by default) and prints the grips' work (rows ``work``) per length at the strains
``--at``: the coupled band's width (columns times the SPH spacing), the full strip's ``--length``, and the
grip-stress modulus over strains 0.2-0.8 ``--max-strain``.

    python examples/coupled_crack_energy.py --solid solid01.h5        # ~2 min a strip on a quiet core
"""

import argparse
import dataclasses
import json

import numpy as np

import hybrid.coupled_crack as cc
from hybrid.crack import CrackParams, SeedRun


def with_rows(geo: cc.Geometry, extra: int) -> cc.Geometry:
    """``geo`` with ``extra`` more SPH rows either side (the held span 2 s longer for each)."""
    s = geo.band.s
    ns, span = geo.sph_rows + extra, geo.span + 2 * extra * s
    return dataclasses.replace(geo, band=dataclasses.replace(geo.band, sph_rows=ns), sph_rows=ns,
                               h_free=geo.h_free + 2 * extra * s, span=span, ell=geo.gap0_full * span / geo.span_full)


def loaded(run, width: float, at, max_strain: float) -> dict:
    """Run to its end: the grip work per length at the strains ``at`` and the grip-stress modulus
    (:func:`hybrid.coupled_crack.modulus`, strains 0.2-0.8 ``max_strain``)."""
    while run.phase != "done":
        run.advance()
    rows = {k: np.asarray(run.rows[k]) for k in ("strain", "stress", "work")}
    return {"work_per_length": [float(np.interp(e, rows["strain"], rows["work"]) / width) for e in at],
            "modulus": float(cc.modulus(rows, max_strain))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--solid", default=None, help="hybrid solid props file at the run's kT")
    ap.add_argument("--height", type=float, default=100.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--max-strain", type=float, default=0.02)
    ap.add_argument("--at", type=float, nargs="+", default=[0.016, 0.02])
    ap.add_argument("--extra-rows", type=int, default=1, help="SPH rows added either side for the second coupled strip")
    args = ap.parse_args()
    p = CrackParams(height=args.height, seeds=args.seed + 1, max_strain=args.max_strain)
    cp = cc.CoupledCrackParams(p)
    _, strip_full, geo, _ = cc.prepare(cp, solid=args.solid)
    out = {"span_full": geo.span_full}
    for name, g in (("coupled", geo), (f"coupled_{args.extra_rows}_rows_more", with_rows(geo, args.extra_rows))):
        run = cc.CoupledSeedRun(cp, g, args.seed)
        try:
            out[name] = {"span": g.span, **loaded(run, g.band.columns * g.band.s, args.at, args.max_strain)}
        finally:
            run.band.close()
    out["full"] = loaded(SeedRun(p, strip_full, args.seed), p.length, args.at, args.max_strain)
    out["at"] = args.at
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
