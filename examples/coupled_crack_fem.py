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
crystal's softening in tension: ``uniaxial_slope`` is the crystal's in uniaxial strain (its lattice sums, the
Cauchy stress of the bonds), the least-squares slope of sigma_yy over the strains of each window over C11.

    PYTHONPATH=. python examples/coupled_crack_fem.py                      # h = 100, L = 160 and 320
    PYTHONPATH=. python examples/coupled_crack_fem.py --height 200 --lengths 160 --h 0.5
    PYTHONPATH=. python examples/coupled_crack_fem.py --lengths 160 --md-static      # + the full strip's CG (~2 min)

``--md-static``: the full strip's static modulus beside, with and without the crack: :func:`hybrid.crack.relaxer`
(CG of the free atoms, the grips rigid) at grip strains +-1e-3 from :func:`hybrid.crack.pulled`, the grip stress
:func:`hybrid.crack.grip_stress` of the relaxed atoms, their difference over 2e-3.
"""

from __future__ import annotations

import argparse
import json

from hybrid.coupled_crack import CoupledCrackParams, full_heights, geometry
from hybrid.crack import CrackParams, build_strip, crystal, lattice
from hybrid.handshake import crystal as solid_data
from hybrid.strip_fem import modulus

#: Strain windows of ``uniaxial_slope``: 0.2-0.8 of the loading runs' 0.02 and of 0.004.
WINDOWS = ((0.004, 0.016), (0.0008, 0.0032))


def uniaxial_slope(potential, a: float, C11: float, lo: float, hi: float) -> float:
    """The kT = 0 triangular crystal's sigma_yy in uniaxial strain along y (its Cauchy-Born stress, the bonds'
    lattice sums: :func:`coupling.cauchy_born.crystal_law`, :func:`sph.material.cauchy_born_stress`): the slope
    of a line through it over strains ``lo``..``hi``, over ``C11``."""
    import math

    import numpy as np

    from coupling.cauchy_born import crystal_law
    from sph.material import cauchy_born_stress

    law = crystal_law(potential, 2.0 / (math.sqrt(3.0) * a * a))
    e = np.linspace(lo, hi, 41)
    F = np.zeros((e.size, 4))
    F[:, 0], F[:, 3] = 1.0, 1.0 + e  # F = diag(1, 1 + e), row-major
    out = np.empty((e.size, 4))
    cauchy_born_stress(law.params, F, np.zeros(e.size), out)
    return float(np.polyfit(e, out[:, 3], 1)[0] / C11)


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
    out["uniaxial_slope"] = {f"{lo:g}-{hi:g}": uniaxial_slope(p.make_potential(), a, C[0], lo, hi)
                             for lo, hi in WINDOWS}
    out["coupled_over_full"] = out["coupled"]["crack"] / out["full"]["crack"]
    out["coupled_over_full_no_crack"] = out["coupled"]["no_crack"] / out["full"]["no_crack"]
    return out


def static_full(height: float, length: float, crack_length: float, crack: bool, e: float = 1e-3) -> float:
    """The full strip's static modulus at kT = 0 (``--md-static``): CG at grip strains +-``e``."""
    import numpy as np

    from hybrid.crack import grip_stress, pulled, relaxer
    from md.integrators import VelocityVerlet
    from md.simulation import Simulation
    from md.state import MDState

    p = CrackParams(height=height, length=length, crack_length=crack_length, kT=0.0, seeds=1, max_strain=0.02)
    strip = build_strip(p, lattice(crystal(p, None)[0]))
    if not crack:
        strip.side[:] = 0
    relax = relaxer(p, strip)
    sim = Simulation(MDState(strip.x.copy(), np.zeros_like(strip.x), np.ones(len(strip.x)), strip.box),
                     p.make_potential(), VelocityVerlet(p.dt), crack=strip.side)
    s = [grip_stress(p, strip, sim.compute(relax(pulled(strip, strip.x, sign * e))[0])[1]) for sign in (1, -1)]
    return (s[0] - s[1]) / (2 * e)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--height", type=float, default=100.0)
    ap.add_argument("--lengths", type=float, nargs="+", default=[160.0, 320.0])
    ap.add_argument("--crack-length", type=float, default=40.0)
    ap.add_argument("--h", type=float, default=0.25, help="element size [sigma]")
    ap.add_argument("--md-static", action="store_true", help="the full strip's CG modulus beside (minutes)")
    a = ap.parse_args()
    for L in a.lengths:
        out = strips(a.height, L, a.crack_length, a.h)
        if a.md_static:
            for crack, key in ((True, "crack"), (False, "no_crack")):
                out["full"][f"md_static_{key}"] = static_full(a.height, L, a.crack_length, crack)
                out["full"][f"fem_over_md_static_{key}"] = out["full"][key] / out["full"][f"md_static_{key}"]
        print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
