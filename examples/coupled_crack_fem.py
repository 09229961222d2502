r"""The crack strips' grip-stress modulus at kT = 0 from linear elasticity (issue 17's reference).

:mod:`hybrid.strip_fem` on the full strip of ``hybrid demo crack`` and on the coupled one of ``hybrid demo
coupled-crack`` as continua of the kT = 0 crystal (C11, C12, C66 of the lattice sums, :func:`hybrid.crack.crystal`):
held between the planes where their grips hold the solid (the full strip's inner grip rows, ``span_full``; the
coupled one's :class:`hybrid.coupled_crack.Geometry` ``span``), as wide as its material (the full strip's rows of
``round(L/a)`` atoms, ``round(L/a) a``; the coupled one's SPH columns, ``columns s``), the seed crack cut from the
free end to half a spacing beyond the seed tip, the grip stress per length as each demo quotes it (the full strip's
over ``--length``, the coupled one's over its width) and over the strain each quotes (the grips' centroid gap,
``gap0_full``; the coupled one's ``ell``).  Linear: the limit of small strains, what the strips' static moduli
(CG at strain -+1e-3) are compared with; their loading runs' moduli (strains 0.2-0.8 of 0.02) include the
crystal's softening in tension.

    PYTHONPATH=. python examples/coupled_crack_fem.py                      # h = 100, L = 160 and 320
    PYTHONPATH=. python examples/coupled_crack_fem.py --height 200 --lengths 160 --h 0.5
"""

from __future__ import annotations

import argparse
import json

from hybrid.coupled_crack import CoupledCrackParams, full_heights, geometry
from hybrid.crack import CrackParams, build_strip, crystal, lattice
from hybrid.handshake import crystal as solid_data
from hybrid.strip_fem import modulus


def strips(height: float, length: float, crack_length: float, h: float) -> dict:
    p = CrackParams(height=height, length=length, crack_length=crack_length, kT=0.0, seeds=1, max_strain=0.02)
    mat, _ = crystal(p, None)
    a = lattice(mat)
    strip = build_strip(p, a)
    C = (float(mat["C11"]), float(mat["C12"]), float(mat["C66"]))
    y = strip.x[:, 1]
    span_full = float(y[strip.top].min() - y[strip.bottom].max())
    gap0 = full_heights(strip)[1]
    width_full = round(length / a) * a
    cut = strip.seed_tip - strip.x_left + 0.5 * a
    sol, _ = solid_data(p.potential, 0.0)
    geo = geometry(CoupledCrackParams(crack=p), sol, strip)
    lx = geo.band.columns * geo.band.s
    out = {"height": height, "length": length, "C11": C[0], "C12": C[1], "C66": C[2], "cut": cut,
           "full": {"span": span_full, "width": width_full, "gap0": gap0},
           "coupled": {"span": geo.span, "width": lx, "ell": geo.ell}}
    for crack, key in ((cut, "crack"), (0.0, "no_crack")):
        m = modulus(*C, width=width_full, height=span_full, crack=crack, h=h, per_length=length)
        out["full"][key] = m * gap0 / span_full
        m = modulus(*C, width=lx, height=geo.span, crack=crack, h=h)
        out["coupled"][key] = m * geo.ell / geo.span
    out["coupled_over_full"] = out["coupled"]["crack"] / out["full"]["crack"]
    out["coupled_over_full_no_crack"] = out["coupled"]["no_crack"] / out["full"]["no_crack"]
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--height", type=float, default=100.0)
    ap.add_argument("--lengths", type=float, nargs="+", default=[160.0, 320.0])
    ap.add_argument("--crack-length", type=float, default=40.0)
    ap.add_argument("--h", type=float, default=0.25, help="element size [sigma]")
    a = ap.parse_args()
    for L in a.lengths:
        print(json.dumps(strips(a.height, L, a.crack_length, a.h)), flush=True)


if __name__ == "__main__":
    main()
