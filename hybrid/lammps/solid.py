r"""Canonical LAMMPS runs of the 2D crystal for the elastic-constant and surface-energy cross-check.

The system is :func:`hybrid.lammps.md.build_lammps`'s (same positions, box, potential;
``pair_style lepton`` for the Holian-Ravelo spline), integrated by ``fix nve`` with
``fix langevin`` on every atom (canonical sampling at kT, as the native
:func:`md.elastic.sample_nvt`).  Sampled every ``sample_every`` steps by ``fix ave/time``:
the potential energy, the virial pressure tensor (``compute pressure NULL virial``) and
LAMMPS's own Born term, ``compute born/matrix numdiff`` (finite differences of the virial
under strains of ``BORN_DELTA``: ``pair_style lepton`` has no analytic Born matrix).  Its
output is the Born sum :math:`\sum\kappa\,d_ad_bd_cd_d` (energy units; we divide by the area),
Voigt order C11, C22, C33, C44, C55, C66, C12, ...; the z components of a 2D run are unused.

A force that jumps at r_c (truncated-shifted LJ) gives an impulsive Born term that a
numerical derivative of the virial sees only when a pair crosses r_c inside the tiny
strain: the cross-check is meant for the smooth spline.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

#: Strain of LAMMPS's numerical Born term.
BORN_DELTA = 1e-5
#: Columns sampled: pe, Pxx, Pyy, Pxy (virial), Born C11, C22, C66, C12.
_COLUMNS = "c_thermo_pe c_vir[1] c_vir[2] c_vir[4] c_born[1] c_born[2] c_born[6] c_born[7]"


def born_tensor(c11, c22, c66, c12) -> np.ndarray:
    """2D stiffness tensors (ns, 2, 2, 2, 2) from Voigt components (ns,)."""
    c = np.zeros((len(c11), 2, 2, 2, 2))
    c[:, 0, 0, 0, 0], c[:, 1, 1, 1, 1] = c11, c22
    c[:, 0, 0, 1, 1] = c[:, 1, 1, 0, 0] = c12
    for a, b, d, e in ((0, 1, 0, 1), (1, 0, 1, 0), (0, 1, 1, 0), (1, 0, 0, 1)):
        c[:, a, b, d, e] = c66
    return c


def sample_nvt_lammps(state, potential, kT: float, steps: int, equil: int = 2000, dt: float = 0.005,
                      sample_every: int = 10, damping: float = 1.0, seed: int = 1,
                      born: bool = True) -> dict:
    """LAMMPS counterpart of :func:`md.elastic.sample_nvt`: ``U``, ``W`` (ns, 2, 2), ``born``."""
    from lammps import LMP_STYLE_GLOBAL  # noqa: F401  (fails early without LAMMPS)

    from md.simulation import SimulationUnstable

    from .md import build_lammps

    if state.dim != 2:
        raise ValueError("dim: the solid cross-check is 2D")
    lmp = build_lammps(state, potential, "lepton", dt=dt)
    volume = state.box.volume
    try:
        lmp.commands_list(["fix nve all nve",
                           f"fix bath all langevin {kT!r} {kT!r} {damping!r} {int(seed)}",
                           "unfix 2d", "fix 2d all enforce2d"])  # enforce2d last
        cols = _COLUMNS if born else _COLUMNS.split(" c_born")[0]
        if born:
            lmp.command(f"compute born all born/matrix numdiff {BORN_DELTA!r} vir")
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "samples.txt"
            lmp.command(f"fix samples all ave/time {sample_every} 1 {sample_every} {cols} "
                        f'start {equil} file {out} format " %.17g"')
            lmp.command(f"run {equil + steps}")
            lmp.command("unfix samples")
            data = np.atleast_2d(np.loadtxt(out, comments="#"))
    finally:
        lmp.close()
    data = data[data[:, 0] > equil]
    if not np.all(np.isfinite(data)):
        raise SimulationUnstable("LAMMPS gave non-finite samples; reduce --dt")
    w = np.zeros((len(data), 2, 2))
    w[:, 0, 0], w[:, 1, 1] = data[:, 2] * volume, data[:, 3] * volume
    w[:, 0, 1] = w[:, 1, 0] = data[:, 4] * volume
    res = {"U": data[:, 1], "W": w}
    if born:
        res["born"] = born_tensor(data[:, 5], data[:, 6], data[:, 7], data[:, 8])
    return res


def lammps_solid(native: dict, p, seed_offset: int = 1) -> dict:
    """C11, C12, C66 and gamma from LAMMPS at the native run's ``rho`` and ``p.kT``.

    ``native`` is :func:`hybrid.solid.compute_props`'s result for :class:`hybrid.solid.SolidParams`
    ``p``; the LAMMPS runs use seeds ``p.seed + seed_offset`` (independent of the native ones).
    """
    from hybrid.solid import _mean_err, slab
    from md.elastic import stress_strain_moduli
    from md.state import MDState, maxwell_velocities

    pot = p.make_potential()
    rho = native["rho"]
    rng = np.random.default_rng(p.seed + seed_offset)
    x, box, xs, sbox = slab(p.n, rho, p.vacuum)
    m = np.ones(p.n)
    out = {}
    st = MDState(x, maxwell_velocities(m, 2, p.kT, rng), m, box)
    r = sample_nvt_lammps(st, pot, p.kT, p.steps, p.equil, p.dt, p.sample_every, p.damping,
                          int(rng.integers(1, 900_000_000)))
    ser = stress_strain_moduli(r["born"], r["W"], box.volume, p.n, p.kT)["series"]
    for key, s in (("C11", 0.5 * (ser[:, 0] + ser[:, 3])), ("C12", ser[:, 1]), ("C66", ser[:, 2])):
        out[key], out[key + "_err"] = _mean_err(s)
    u_bulk, e_bulk = _mean_err(r["U"])
    st = MDState(xs, maxwell_velocities(m, 2, p.kT, rng), m, sbox)
    rs = sample_nvt_lammps(st, pot, p.kT, p.steps, p.equil, p.dt, p.sample_every, p.damping,
                           int(rng.integers(1, 900_000_000)), born=False)
    u_slab, e_slab = _mean_err(rs["U"])
    out["gamma"] = (u_slab - u_bulk) / (2 * box.lengths[0])
    out["gamma_err"] = float(np.hypot(e_slab, e_bulk) / (2 * box.lengths[0]))
    return out
