r"""Patch tests of the solid handshake: a uniform strain through the band (:mod:`coupling.solid_band`).

* :func:`patch_forces` -- the uniformly strained band as built (every particle mapped affinely,
  the SPH in the state its own law gives): the net force on the particles of the bottom coupling
  zone (atoms and slaved SPH, every coupling force included), that force less the tractions the
  engines pass across the zone's faces (the MD's in the pure MD above, the SPH's in the free SPH
  below), and the largest force on one particle of the zone (the blend's ghost forces);
* :func:`relax` -- the static equilibrium under that strain (every velocity damped);
  :func:`stress_profile` -- the atoms' virial stress row by row and each SPH particle's, against
  the stress far away in the SPH;
* :func:`hold` -- the relaxed band left to itself for many transit times: no drift;
* :func:`ramp` -- the band strained from rest by its boundary rows (programmed velocities) and held:
  the drive's work against the change of energy and the damping's take (the ledger), and against
  the strain energy :math:`\tfrac12 C\varepsilon^2` of the sample between the drives;
* :func:`crystal_stress` -- the crystal's own stress under a finite uniaxial strain (a lattice virial),
  the reference of the net force's second-order part;
* :func:`thermal_average` -- the patch tests at kT > 0: time averages with standard errors of the net
  force, the atoms' and the SPH's stress, the temperature by weight and the drift.

Stresses in reduced units (2D: force per length); the reference force :math:`\sigma L_x` is the
stress times the band's cross-section (its width in 2D).
"""

from __future__ import annotations

import math

import numpy as np

from hybrid.core.neighbours import pair_displacements
from hybrid.core.stats import block_average, dominant_period, period_average

from .solid_band import SolidBand

MODES = ("uniaxial", "shear")


def strain_tensor(mode: str, strain: float) -> np.ndarray:
    """Displacement gradient of a uniform uniaxial strain :math:`\\varepsilon_{yy}` or simple shear
    :math:`\\partial u_x/\\partial y` (both keep the periodic width)."""
    if mode not in MODES:
        raise ValueError(f"mode: must be one of {', '.join(MODES)}, got {mode!r}")
    e = np.zeros((2, 2))
    e[(1, 1) if mode == "uniaxial" else (0, 1)] = strain
    return e


def component(mode: str) -> tuple[int, int]:
    """The stress component a mode loads: (y, y) or (x, y)."""
    return (1, 1) if mode == "uniaxial" else (0, 1)


def applied_stress(band: SolidBand, mode: str, strain: float) -> float:
    """:math:`C_{11}\\varepsilon` or :math:`C_{66}\\gamma` of the crystal (linear)."""
    return (band.p.solid.C11 if mode == "uniaxial" else band.p.solid.C66) * strain


def crystal_stress(potential, rho: float, strain: float) -> float:
    r"""The crystal's :math:`\sigma_{yy}` at kT = 0 under the uniform uniaxial strain :math:`\varepsilon_{yy}`, with
    every nonlinear term: the virial :math:`-W_{yy}/V` of the periodic triangular lattice at ``rho``
    (:func:`md.elastic.configuration_sums`; rows along x, as in the band) stretched along y with its box.
    Independent of the band: its second-order part against the SPH law's is the net force of
    :func:`patch_forces` at finite strain (README)."""
    from hybrid.core.box import Box
    from md.elastic import configuration_sums
    from md.state import triangular_lattice

    a = math.sqrt(2.0 / (math.sqrt(3.0) * rho))
    nx = int(math.ceil(2.0 * potential.r_cut / a)) + 1
    ny = 2 * (int(math.ceil(2.0 * potential.r_cut / (math.sqrt(3.0) * a))) + 1)
    x, box = triangular_lattice(nx * ny, rho)
    x[:, 1] *= 1.0 + strain
    box = Box([box.lengths[0], box.lengths[1] * (1.0 + strain)])
    _, w, _ = configuration_sums(x, box, potential)
    return float(-w[1, 1] / box.volume)


def md_pairs(band: SolidBand):
    """Unweighted pair data of the atoms at their positions: ``(i, j, d, f)``, ``d = x_i - x_j`` and
    ``f`` the pair force on i (the potential's own evaluation, :class:`md.potentials.PairPotential`)."""
    start, jlist, image, shifts, xw = band.atoms.pair_list()
    d = pair_displacements(xw, band.md_box.lengths, start, jlist, image, shifts)
    i = np.repeat(np.arange(xw.shape[0]), np.diff(start))
    j = np.asarray(jlist, dtype=np.int64)
    r = np.linalg.norm(d, axis=1)
    F = np.zeros_like(r)
    inside = r < band.pot.r_cut
    F[inside] = band.pot(r[inside])[1]
    return i, j, d, (F / np.where(r > 0, r, 1.0))[:, None] * d


def md_traction(band: SolidBand, y_plane: float) -> np.ndarray:
    """Force (2,) the atoms above the plane ``y = y_plane`` exert on those below (method of planes,
    unweighted; the plane lies in the pure MD)."""
    i, j, _, f = md_pairs(band)
    yi, yj = band.X[i, 1], band.X[j, 1]
    return f[(yi < y_plane) & (yj > y_plane)].sum(axis=0) - f[(yj < y_plane) & (yi > y_plane)].sum(axis=0)


def sph_traction(band: SolidBand, y_plane: float) -> np.ndarray:
    """Force (2,) the SPH particles above ``y = y_plane`` exert on those below (the engine's pair rates)."""
    band.sph.rhs(band.t, band.y)
    label = np.where(band.Xs[:, 1] < y_plane, 0, 1)
    acc, _ = band.sph.pair_rates(label, 0, 1)
    below = (label == 0) & ~band.boundary
    return ((band.ms * band.beta)[below, None] * acc[below]).sum(axis=0)


def _zone(band: SolidBand):
    """Masks of the bottom coupling zone's atoms and slaved SPH particles, and its top face (between
    two atom rows)."""
    lay = band.lay
    top = lay.y_bottom + lay.overlap + lay.ghost
    rows = np.unique(band.X[:, 1])
    k = np.searchsorted(rows, top + 1e-9)
    face = 0.5 * (rows[k - 1] + rows[k])
    atoms = band.X[:, 1] < face
    sph = band.slaved & (band.Xs[:, 1] < face)
    return atoms, sph, face


def patch_forces(band: SolidBand, mode: str, strain: float) -> dict:
    """Forces of a band built under the uniform ``strain`` (module docstring), relative to :math:`\\sigma L_x`.

    ``net`` (2,): resultant on the bottom coupling zone (the issue's "net force on band
    particles"): the load the MD passes in minus the one the SPH passes on, zero if the two carry
    the same uniform stress.  ``coupling`` (2,): ``net`` less the tractions the engines' own pair
    forces pass across the zone's faces, what the handshake adds (round-off, if it transmits and
    creates no force).  ``max_particle``: the largest single force on a particle of the zone (an
    atom's with its slaved particles' share), the blend's ghost force.
    """
    if band.steps:
        raise ValueError("band: patch_forces reads the state as built (before any step)")
    lay, p = band.lay, band.p
    if lay.y_top - lay.y_bottom < 2 * (lay.overlap + lay.ghost) + p.dr * p.s:
        raise ValueError(f"md_rows: the two coupling zones must be apart by the SPH's range, need md_rows >= "
                         f"{2 * p.ghost_rows + int(math.ceil(p.dr))}, got {p.md_rows}")
    sigma = applied_stress(band, mode, strain)
    scale = abs(sigma) * band.lay.lx
    atoms, sph, face = _zone(band)
    in_zone = np.isin(band.Cidx, np.flatnonzero(sph))
    net = band.f[atoms].sum(axis=0) + band.F_C[in_zone].sum(axis=0)
    outside = md_traction(band, face) - sph_traction(band, band.lay.y_bottom - 0.5 * band.p.s)
    g = band.f + band.generalized_force()
    return {"mode": mode, "strain": strain, "sigma": sigma, "net": (net / scale).tolist(),
            "coupling": ((net - outside) / scale).tolist(),
            "max_particle": float(np.abs(g[atoms]).max() / scale)}


def relax(band: SolidBand, steps: int, rate: float = 0.2) -> None:
    """Damp every velocity (atoms, free SPH) by :math:`f = e^{-\\mathrm{rate}\\,\\Delta t}` after each step:
    the static equilibrium after ``steps`` steps (an analysis tool, not part of the handshake; the
    ledger is restarted after).  At the band's kT > 0 the atoms' velocities get the matching noise,
    :math:`\\mathbf v \\to f\\mathbf v + \\sqrt{(1 - f^2)kT/m}\\,\\boldsymbol\\eta` (a Langevin bath at the
    crystal's kT whatever the weight, as :meth:`SolidBand._maxwell`), and their weighted mean velocity is
    removed at the end: the static equilibrium at kT in the mean."""
    _, v, _, _ = band._views(band.y)
    f = math.exp(-rate * band.p.dt * band.p.substeps)
    kT = band.p.kT
    rng = np.random.default_rng([band.p.seed, 3])
    for _ in range(steps):
        band.step()
        band.v *= f
        if kT > 0:
            band.v += math.sqrt((1.0 - f * f) * kT) * rng.standard_normal(band.v.shape)
        v[band.free] *= f
    if kT > 0:
        band.v -= (band.mu @ band.v) / band.mu.sum()
    band.restart()


def md_stress(band: SolidBand) -> np.ndarray:
    """Each atom's unweighted virial stress (n, 2, 2), :math:`-\\tfrac{1}{2V_a}\\sum_j \\mathbf d_{ij}\\otimes\\mathbf f_{ij}`
    plus the kinetic part :math:`-m\\mathbf v\\mathbf v/V_a`, with :math:`V_a` the strained area per atom."""
    i, j, d, f = md_pairs(band)
    n = band.x.shape[0]
    w = np.zeros((n, 2, 2))
    pair = 0.5 * np.einsum("pa,pb->pab", d, f)
    np.add.at(w, i, pair)
    np.add.at(w, j, pair)
    va = (1.0 / band.p.solid.rho) * (1.0 + np.trace(band.strain))
    return -(w + np.einsum("ia,ib->iab", band.v, band.v)) / va


def stress_profile(band: SolidBand, mode: str, weight_min: float = 0.1) -> dict:
    r"""The loaded stress component by height: atoms (mean over each row, rows whose weight is at least
    ``weight_min``) and SPH system particles (stress weight at least ``weight_min``), and the far-field
    SPH stress (the median of the bottom free SPH rows) they are compared with.  The SPH's is the
    stress it passes across a plane, :math:`\kappa` times its law's (:func:`coupling.solid_band.gradient_factor`)."""
    a, c = component(mode)
    sm = md_stress(band)[:, a, c]
    rows = np.unique(np.round(band.X[:, 1], 9))
    key = np.searchsorted(rows, np.round(band.X[:, 1], 9))
    md = np.bincount(key, sm) / np.bincount(key)
    w_row = np.bincount(key, band.c) / np.bincount(key)
    keep = w_row >= weight_min
    fields = band.sph.fields(band.y)
    ss = band.kappa * fields.stress[:, a, c]  # what crosses a plane (SolidBand: kappa times the law's stress)
    use = ~band.boundary & (band.beta >= weight_min)
    free = band.free & (band.Xs[:, 1] < band.lay.y_bottom)
    ref = float(np.median(ss[free]))
    return {"md_y": rows[keep], "md": md[keep], "sph_y": band.Xs[use, 1], "sph": ss[use], "reference": ref,
            "md_deviation": float(np.abs(md[keep] / ref - 1.0).max()),
            "sph_deviation": float(np.abs(ss[use] / ref - 1.0).max())}


def hold(band: SolidBand, transits: float, every: int = 50) -> dict:
    """Run ``transits`` sound transit times (:math:`L_y/c_l`) from the present state; the largest
    displacement of any particle from where it started and the largest speed, sampled every ``every``
    steps, and the ledger at the end."""
    sol = band.p.solid
    steps = int(math.ceil(transits * band.lay.ly / sol.c_l / (band.p.dt * band.p.substeps)))
    x0, xs0 = band.x.copy(), band._views(band.y)[0].copy()
    drift, speed = 0.0, 0.0

    def watch(b):
        nonlocal drift, speed
        xs, vs = b._views(b.y)[:2]
        drift = max(drift, float(np.abs(b.x - x0).max()), float(np.abs(xs - xs0)[~b.boundary].max()))
        speed = max(speed, float(np.abs(b.v).max()), float(np.abs(vs[b.free]).max()))

    band.run(steps, every, watch)
    return {"steps": steps, "time": band.t, "drift": drift, "speed": speed, **band.ledger()}


def ramp_drive(band: SolidBand, mode: str, strain: float, time: float):
    """Programmed velocities of the boundary rows that strain the sample between them by ``strain``
    over ``time`` (a smooth step in time), then hold: the top rows move by :math:`+\\ell\\varepsilon/2`,
    the bottom rows by :math:`-\\ell\\varepsilon/2`, :math:`\\ell` the distance between them."""
    ys = band.Xs[band.boundary, 1]
    top, bottom = ys[ys > 0.5 * band.lay.ly], ys[ys < 0.5 * band.lay.ly]
    ell = float(top.min() - bottom.max())
    comp = 1 if mode == "uniaxial" else 0

    def drive(t):
        xi = min(max(t / time, 0.0), 1.0)
        rate = 30.0 * xi * xi * (1.0 - xi) ** 2 / time  # d/dt of the quintic smooth step
        v = np.zeros(2)
        v[comp] = 0.5 * ell * strain * rate
        return -v, v

    return drive, ell


def ramp(band: SolidBand, mode: str, strain: float, time: float, hold_time: float) -> dict:
    """Strain the band at rest by its boundary rows (:func:`ramp_drive`) and hold (module docstring).

    Returns the ledger (``work``, ``dE``, ``absorbed``, ``residual``) and ``strain_energy``,
    :math:`\\tfrac12 C\\varepsilon^2 L_x \\ell` of the sample between the drives with the crystal's
    constant: the work's reference, which counts the overlap once.
    """
    drive, ell = ramp_drive(band, mode, strain, time)
    band.drive = drive
    Dt = band.p.dt * band.p.substeps
    band.run(int(math.ceil((time + hold_time) / Dt)))
    sigma = applied_stress(band, mode, strain)
    return {**band.ledger(), "strain_energy": 0.5 * sigma * strain * band.lay.lx * ell, "length": ell}


#: Weight classes of the temperature profile (:func:`thermal_average`): lower bounds of the atoms' weight c.
WEIGHT_CLASSES = (0.95, 0.2, 0.05, 0.0)


#: The ledger's rows :func:`thermal_average` samples (:meth:`coupling.solid_band.SolidBand.ledger`).
LEDGER_SERIES = ("work", "dE", "absorbed", "delta_int", "delta_md", "delta_sph", "delta_kicks", "residual")


def thermal_average(band: SolidBand, mode: str, strain: float, steps: int, every: int = 5) -> dict:
    r"""The patch tests at the band's kT > 0: time averages over ``steps`` SPH steps from the present state
    (relaxed at kT, :func:`relax`), sampled every ``every`` steps, each with its standard error
    (:func:`hybrid.core.stats.block_average`; ``converged`` False flags a series shorter than its
    correlation time).

    * ``net``: the resultant on the bottom coupling zone (as :func:`patch_forces`) over :math:`\sigma L_x`,
      :math:`\sigma` the crystal's isothermal stress :func:`applied_stress`;
    * ``md_stress``: the loaded component of the atoms' stress (virial and kinetic, :func:`md_stress`)
      averaged over the pure MD (atoms no hat reaches); ``sph_plane``: the stress the SPH passes, the
      force across a plane half a spacing below the atom edge over :math:`L_x` (:func:`sph_traction`);
      ``stress_difference``: the series md - sph_plane over :math:`\sigma` (its own standard error: the two
      share the load's slow fluctuations); ``stress_difference_periods``: the same with the error from blocks
      of whole periods of its dominant oscillation (:func:`hybrid.core.stats.period_average`; ``period`` in
      time units): the band's lowest shear mode swings the two stresses in antiphase;
    * ``sph_stress``, ``law_difference``: the free SPH rows' :math:`\kappa` times the law's stress and md less
      it; it is the flux only on a uniform lattice (after the relaxation the boundary rows keep the built
      stress and the rows next to them differ by percents at strain 1e-2, README);
    * ``md_plane``, ``plane_difference``: the atoms' force across the zone's top face (:func:`md_traction`)
      and it less sph_plane: the net force on the zone by the method of planes;
    * ``kT``: the atoms' temperature :math:`m\langle v_a^2\rangle` (unweighted) in the
      :data:`WEIGHT_CLASSES` of weight, over the bath's kT;
    * ``drift``: the pure MD's mean displacement along the load (y for uniaxial, x for shear) in the
      first and the last quarter of the run, and their difference over its standard error;
    * ``sph_kinetic``: the free SPH's kinetic energy per particle over kT (the coarse thermal motion
      that reaches the SPH as waves);
    * ``series``: the sampled stresses and shift, and the ledger (:data:`LEDGER_SERIES`,
      :meth:`coupling.solid_band.SolidBand.ledger`) at each sample.
    """
    if band.p.kT <= 0:
        raise ValueError(f"kT: thermal_average needs a band at kT > 0, got {band.p.kT}")
    a, b = component(mode)
    comp = 1 if mode == "uniaxial" else 0
    sigma = applied_stress(band, mode, strain)
    scale = abs(sigma) * band.lay.lx
    atoms, sph, face = _zone(band)
    in_zone = np.isin(band.Cidx, np.flatnonzero(sph))
    pure = ~band.coupled
    free = band.free
    classes = [(band.c >= lo) & (band.c < hi) & (band.c > 0) for lo, hi in zip(WEIGHT_CLASSES, (2.0,) + WEIGHT_CLASSES)]
    rec = {k: [] for k in ("net", "md", "sph", "md_plane", "sph_plane", "shift", "sph_kinetic")}
    rec["kT"], rec["ledger"] = [], []
    lx, below = band.lay.lx, band.lay.y_bottom - 0.5 * band.p.s

    def sample(bd):
        rec["net"].append((bd.f[atoms].sum(axis=0) + bd.F_C[in_zone].sum(axis=0))[comp] / scale)
        rec["md_plane"].append(float(md_traction(bd, face)[comp]) / lx)
        rec["sph_plane"].append(float(sph_traction(bd, below)[comp]) / lx)
        rec["md"].append(float(md_stress(bd)[pure, a, b].mean()))
        rec["sph"].append(float(bd.kappa * np.mean(bd.sph.fields(bd.y).stress[free, a, b])))
        rec["shift"].append(float(np.mean(bd.x[pure, comp] - bd.X[pure, comp])))
        _, vs, _, _ = bd._views(bd.y)
        rec["sph_kinetic"].append(0.5 * float(np.sum(bd.ms[free, None] * vs[free] ** 2)) / free.sum())
        v2 = 0.5 * np.sum(bd.v ** 2, axis=1)
        rec["kT"].append([float(v2[m].mean()) for m in classes])
        led = bd.ledger()
        rec["ledger"].append([led[k] for k in LEDGER_SERIES])

    band.run(steps, every, sample)
    kT = band.p.kT
    est = lambda series: block_average(np.asarray(series)).todict()
    md, sp, sph_plane = np.asarray(rec["md"]), np.asarray(rec["sph"]), np.asarray(rec["sph_plane"])
    shift = np.asarray(rec["shift"])
    q = shift.size // 4
    first, last = block_average(shift[:q], 8), block_average(shift[-q:], 8)
    gap = last.mean - first.mean
    temps = np.asarray(rec["kT"]) / kT
    Dt = band.p.dt * band.p.substeps
    diff = (md - sph_plane) / sigma
    period = dominant_period(diff)
    series = {"time": band.t - steps * Dt + every * Dt * np.arange(1, md.size + 1), "md": md, "sph": sp,
              "md_plane": np.asarray(rec["md_plane"]), "sph_plane": sph_plane, "shift": shift,
              **dict(zip(LEDGER_SERIES, np.asarray(rec["ledger"]).T))}
    return {"mode": mode, "strain": strain, "kT": kT, "sigma": sigma, "time": steps * Dt, "series": series,
            "samples": len(rec["net"]), "net": est(rec["net"]), "md_stress": est(md), "sph_stress": est(sp),
            "stress_difference": est(diff), "stress_difference_periods": {**period_average(diff, period).todict(),
                                                                          "period": period * every * Dt},
            "law_difference": est((md - sp) / sigma),
            "plane_difference": est((np.asarray(rec["md_plane"]) - sph_plane) / sigma),
            "md_plane": est(rec["md_plane"]), "sph_plane": est(rec["sph_plane"]),
            "kT_classes": {f"c >= {lo:g}": {"atoms": int(m.sum()), **est(temps[:, k])}
                           for k, (lo, m) in enumerate(zip(WEIGHT_CLASSES, classes))},
            "drift": {"first": first.todict(), "last": last.todict(), "difference": gap,
                      "over_error": gap / math.hypot(first.err, last.err)},
            "sph_kinetic": {**est(np.asarray(rec["sph_kinetic"]) / kT)}}
