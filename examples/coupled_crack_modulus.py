r"""Where the coupled crack's grip-stress modulus parts from the full strip's (issue 17).

``periodic``: :func:`hybrid.coupled_crack.periodic_column`, the coupled strip's layout periodic in x at
kT = 0, its grip stress against C11 times the strain over the grips' span and over their inner rows'.
``--any-spacing`` lets ``--spacing`` go below the handshake's 4 a (a diagnosis only: the band's scale
separation is not checked).

``full``, ``coupled``: one loading run of the full-MD strip (``hybrid demo crack``) or of the coupled one
(``hybrid demo coupled-crack``), with or without the seed crack, at kT = 0 (deterministic) or at ``--kT``
with the crystal of ``--solid`` (a ``hybrid solid props`` file at that kT; seed index ``--seed``); prints the grip-stress
modulus (least squares through the samples with strain in (0.2, 0.8) ``--max-strain``, as
:func:`hybrid.coupled_crack.modulus`) and the strain profile along y: the mean y displacement of the
material in the middle third of the length, differenced over height bins, against the nominal strain,
so that the compliance can be located (grips, SPH, handshake, atoms).  With ``--at E1 E2 ...``, at each
strain: the grip stress, the secant (stress / strain) and tangent moduli (the slope of a straight line through
the samples within ``--window`` of it, and of a parabola through those with strain in (0.1, 1) ``--max-strain``,
the full strip's grip stress being noisy at kT > 0), the grips' work per length (rows ``work``: the coupled strip's over its width,
the full strip's over ``--length``) and the energy change per length (coupled: the band's ledger ``dE``;
full: U + K less their values at the start of loading), and their ratios to the first strain's: how the
energy stored at a grip strain grows with it (issue 17, the held cracks).  Reduced units sigma = eps = m = 1.

    PYTHONPATH=. python examples/coupled_crack_modulus.py periodic --artificial-stress 0 --max-strain 1e-3
    PYTHONPATH=. python examples/coupled_crack_modulus.py full --no-crack
    PYTHONPATH=. python examples/coupled_crack_modulus.py coupled --law cauchy-born
    PYTHONPATH=. python examples/coupled_crack_modulus.py coupled --kT 0.01 --solid solid01.h5 --max-strain 0.02
    PYTHONPATH=. python examples/coupled_crack_modulus.py coupled --no-crack --kT 0.01 --solid solid01.h5 \
        --max-strain 0.035 --at 0.0275 0.031
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from hybrid.coupled_crack import CoupledCrackParams, CoupledSeedRun, _gap, periodic_column, prepare
from hybrid.crack import CrackParams, SeedRun, build_strip, crystal, lattice


def fit(strain, stress, emax):
    sel = (strain > 0.2 * emax) & (strain < 0.8 * emax)
    return float(np.polyfit(strain[sel], stress[sel], 1)[0])


def at_strains(rows: dict, width: float, at, window: float, emax: float) -> dict:
    """Grip stress, secant and tangent moduli (slope of the samples within ``window`` of the strain; and of the
    parabola ``quadratic`` through the samples with strain in (0.1, 1) ``emax``, its coefficients c0, c1, c2), work
    and energy change per length (``rows["energy"]``) at each strain of ``at``, and the work's and energy's ratios
    to the first strain's."""
    e, s = np.asarray(rows["strain"]), np.asarray(rows["stress"])
    sel = (e > 0.1 * emax) & (e < emax)
    c2, c1, c0 = np.polyfit(e[sel], s[sel], 2)
    out = {"at": list(at), "window": window, "quadratic": [float(c0), float(c1), float(c2)],
           "stress": [], "secant": [], "tangent": [], "tangent_quadratic": [], "work_per_length": [],
           "energy_per_length": []}
    for x in at:
        if not e[0] <= x <= e[-1]:
            raise SystemExit(f"at: {x} is outside the run's strains {e[0]:.4g}..{e[-1]:.4g}")
        near = np.abs(e - x) <= window
        st = float(np.interp(x, e, s))
        out["stress"].append(st)
        out["secant"].append(st / x)
        out["tangent"].append(float(np.polyfit(e[near], s[near], 1)[0]))
        out["tangent_quadratic"].append(float(c1 + 2 * c2 * x))
        for key, row in (("work_per_length", "work"), ("energy_per_length", "energy")):
            out[key].append(float(np.interp(x, e, np.asarray(rows[row])) / width))
    for key in ("work_per_length", "energy_per_length"):
        out[key.replace("per_length", "ratio")] = [v / out[key][0] for v in out[key]]
    return out


def profile(y, uy, lo, hi, bins):
    """Mean y displacement in ``bins`` equal height bins from ``lo - w/2`` (``w`` = (hi - lo)/(bins - 1): one bin
    per SPH row when ``lo``, ``hi`` are the outer rows), and the strain between neighbouring bins."""
    w = (hi - lo) / (bins - 1)
    edges = lo - 0.5 * w + w * np.arange(bins + 1)
    k = np.digitize(y, edges) - 1
    ok = (k >= 0) & (k < bins)
    ym = np.array([y[ok & (k == i)].mean() for i in range(bins)])
    um = np.array([uy[ok & (k == i)].mean() for i in range(bins)])
    return ym, um, np.diff(um) / np.diff(ym)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("which", choices=("full", "coupled", "periodic"))
    ap.add_argument("--law", default="jaumann")
    ap.add_argument("--no-crack", action="store_true")
    ap.add_argument("--height", type=float, default=100.0)
    ap.add_argument("--length", type=float, default=160.0)
    ap.add_argument("--crack-length", type=float, default=40.0)
    ap.add_argument("--max-strain", type=float, default=0.005)
    ap.add_argument("--strain-rate", type=float, default=2e-4)
    ap.add_argument("--band", type=float, default=32.0)
    ap.add_argument("--dr", type=float, default=2.0)
    ap.add_argument("--artificial-stress", type=float, default=0.3)
    ap.add_argument("--artificial-stress-share", choices=("kept", "returned"), default="kept",
                    help="the SPH law's (sph.material.StressLaw; returned: the term's share of a tension given back)")
    ap.add_argument("--spacing", type=int, default=4, help="SPH spacing in lattice constants")
    ap.add_argument("--overlap", type=int, default=2, help="overlap in SPH spacings")
    ap.add_argument("--any-spacing", action="store_true", help="periodic only: allow --spacing below 4 (diagnosis)")
    ap.add_argument("--kT", type=float, default=0.0)
    ap.add_argument("--solid", default=None, help="hybrid solid props file at --kT (needed at kT > 0)")
    ap.add_argument("--seed", type=int, default=0, help="seed index (the demo's seeds 0, 1, ...)")
    ap.add_argument("--at", type=float, nargs="+", default=None,
                    help="full, coupled: strains at which to print stress, moduli, work and energy per length")
    ap.add_argument("--window", type=float, default=0.004, help="half-width in strain of the tangent modulus's fit")
    a = ap.parse_args()
    p = CrackParams(height=a.height, length=a.length, crack_length=a.crack_length, kT=a.kT, seeds=a.seed + 1,
                    max_strain=a.max_strain, strain_rate=a.strain_rate, solid=a.solid)
    out = {"which": a.which, "law": a.law, "crack": not a.no_crack, "kT": a.kT, "seed": a.seed}
    if a.any_spacing:  # a diagnosis below the handshake's scale separation: its check switched off
        if a.which != "periodic":
            ap.error("--any-spacing: for the periodic column only")
        import coupling.solid_band as sb

        sb.check_scales = lambda spacing, dr: None
    cp = CoupledCrackParams(crack=p, band=a.band, law=a.law, dr=a.dr, artificial_stress=a.artificial_stress,
                            artificial_stress_share=a.artificial_stress_share, spacing=a.spacing, overlap=a.overlap)
    if a.which == "periodic":
        if a.kT != 0:
            ap.error("--kT: the periodic column runs at kT = 0 only (its reference is C11 of the lattice sums)")
        out.update(crack=False, spacing=a.spacing, overlap=a.overlap, band=a.band, dr=a.dr,
                   artificial_stress=a.artificial_stress, artificial_stress_share=a.artificial_stress_share,
                   **periodic_column(cp, a.max_strain))
        print(json.dumps(out))
        return
    if a.which == "full":
        mat, _ = crystal(p, a.solid)
        strip = build_strip(p, lattice(mat))
        if a.no_crack:
            strip.side[:] = 0
        run = SeedRun(p, strip, a.seed)
        x0 = run.st.x.copy()
        while run.phase != "done":
            run.advance()
        r = run.rows
        x = run.st.x
        mid = (x0[:, 0] > strip.x_left + a.length / 3) & (x0[:, 0] < strip.x_left + 2 * a.length / 3)
        y, uy = x0[mid, 1], (x - x0)[mid, 1]
        lo, hi = x0[:, 1].min(), x0[:, 1].max()
        out["C11"] = float(mat["C11"])
        material_a = float(mat["a"])
        out["geometry"] = {"gap0": run.gap0}
        width = a.length
        energy = np.asarray(r["U"]) + np.asarray(r["K"]) - run.u0 - run.k0
    else:
        _, _, geo, _ = prepare(cp, a.solid)
        run = CoupledSeedRun(cp, geo, a.seed)
        band = run.band
        if a.no_crack:
            band.atoms.side = np.zeros(0, np.int64)
            band.side = band.atoms.side
            run.strip.side[:] = 0
            band.restart()
            run.gap0 = _gap(band)
        X0 = band.x.copy()
        XS0 = band._views(band.y)[0].copy()
        while run.phase != "done":
            run.advance()
        r = run.rows
        xs = band._views(band.y)[0]
        lx0 = band.lay.x0
        # SPH particles (every one: boundary, free, slaved) and atoms of the middle third
        y = np.concatenate([XS0[:, 1], X0[:, 1]])
        uy = np.concatenate([(xs - XS0)[:, 1], (band.x - X0)[:, 1]])
        xx = np.concatenate([XS0[:, 0], X0[:, 0]])
        mid = (xx > lx0 + band.lay.lx / 3) & (xx < lx0 + 2 * band.lay.lx / 3)
        # the SPH only outside the atoms, the atoms inside
        inside = (y > band.lay.y_bottom) & (y < band.lay.y_top)
        is_atom = np.arange(len(y)) >= len(XS0)
        use = mid & np.where(inside, is_atom, ~is_atom)
        y, uy = y[use], uy[use]
        lo, hi = y.min(), y.max()
        out["geometry"] = {"h_free": geo.h_free, "h_free_full": geo.h_free_full, "gap0_full": geo.gap0_full,
                           "ell": geo.ell, "gap0": run.gap0, "s": geo.band.s, "lx": band.lay.lx,
                           "y_bottom": band.lay.y_bottom, "y_top": band.lay.y_top, "kappa": band.kappa}
        width = band.lay.lx
        energy = np.asarray(r["dE"])
    e, s = np.asarray(r["strain"]), np.asarray(r["stress"])
    out["modulus"] = fit(e, s, a.max_strain)
    if a.at:
        out["at_strains"] = at_strains({**r, "energy": energy}, width, a.at, a.window, a.max_strain)
    out["strain_end"] = float(e[-1])
    out["stress_end"] = float(s[-1])
    bins = int(round((hi - lo) / (4 * material_a))) + 1 if a.which == "full" else int(round((hi - lo) / geo.band.s)) + 1
    ym, um, eps = profile(y, uy, lo, hi, bins)
    out["profile_y"] = [round(float(v), 2) for v in ym]
    out["profile_strain_over_nominal"] = [round(float(v) / float(e[-1]), 3) for v in eps]
    out["series"] = [[round(float(u), 6), round(float(v), 5)] for u, v in zip(e[::5], s[::5])]
    print(json.dumps(out))


if __name__ == "__main__":
    main()
