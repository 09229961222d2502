r"""The coupled crack (``hybrid demo coupled-crack``): the crack runs through atoms, the far field is SPH.

The strip of :mod:`hybrid.crack` (same material, options and protocol), with atoms only in a band
of half-width ``band`` around the mid-plane and the coarse SPH elastic solid of the solid handshake
(:class:`coupling.solid_band.SolidBand`, free ends along x) above and below it; the grips are the
SPH's boundary rows with programmed velocities.  Reduced units sigma = eps = m = 1.

Geometry (``s`` = ``spacing`` lattice constants ``a`` of the SPH solid's crystal, :func:`sph_solid`):

* columns: ``round(L / s)`` (so the band's rows hold ``spacing`` times that many atoms, within
  a/2 per end of the full strip's ``round(L / a)``); the atoms' seed crack as the full strip's
  (``crack_length`` from the first atom column, pairs across the mid-plane cut);
* heights: the atoms fill ``2 * band`` rounded to whole spacings (two overlaps of ``overlap``
  spacings, the ghost rows, and the pure MD about the mid-plane, at least two spacings either side
  beyond the ghost rows); SPH rows above and below up to the grips, as many either side as bring the
  span between the planes where the SPH grips hold the solid (:math:`d` below) nearest the full strip's
  (:func:`rows`: within s, at h = 100 to 0.01 sigma; the rows-times-spacing heights matched before left
  the coupled strip 9.5% taller there);
* the grips move apart at the speed that strains the material between them at the full strip's rate,
  and the coupled run's grip strain is quoted on the full strip's scale,
  :math:`\varepsilon = \Delta\mathrm{gap}\;g_0/(d\,d^{full})` with :math:`g_0` the full strip's grip
  gap and :math:`d`, :math:`d^{full}` the spans between the planes where the grips hold the material
  (what a uniform strain of the material between the grips stretches): the two strains are equal when
  the two deformable regions are strained alike.  The rule is the same for both strips: a grip holds
  the material where the uniform strain of a periodic column between two such grips, continued,
  reaches the grip's displacement.  The full strip's rigid atom rows hold it at their inner rows (with
  nearest-neighbour bonds the affine field is the equilibrium), :math:`d^{full} = h^{full}_{free} +
  a\sqrt3/2`; the SPH's boundary rows :func:`coupling.solid_band.grip_offset` behind their inner rows
  (s/2 at dr = 2 s: the inner row's stress follows its own gradient, which counts it as material),
  :math:`d = h_{free} + s + 2\delta_{grip}`.  (Between the inner rows, :math:`d = h_{free} + s`, the
  coupled strip read its strain 4.5% high at h = 100, s = 4 a: its grip-stress modulus 4.1% below the
  full strip's and its initiation strain 4.8% above at kT = 0.01; in a periodic column of the coupled
  strip's layout, kT = 0, the grips passed 0.948 C11 with that span, the extra 5.44 sigma the same at
  h = 200, band 40, twice the ramp time or columns, 2.81 and 3.77 sigma at s = 2 a and 3 a.  Scaled
  by the heights :math:`h_{free}`, before, it read 3.7% higher still.)

The two solids at the run's kT (:func:`sph_solid`, through :func:`hybrid.handshake.crystal`, the source of
``hybrid demo solid-patch --kT --solid``): at kT > 0 the crystal's zero-pressure density, isothermal
constants and Mie-Grueneisen EOS from ``hybrid solid props`` at that kT (``--solid FILE``, or computed
at the start, about a minute); at kT = 0 the lattice sums.  The band is laid out on that crystal's
lattice (at kT = 0.01 0.09% wider than the cold one), and so is the full-MD reference (:func:`prepare`:
one :func:`hybrid.crack.crystal` for both): atoms, SPH and full strip start unstressed.  (Mapped
onto the cold lattice instead, both started under the crystal's thermal pressure and the
initiation strain came out 4.4% above the full strip's, against 2.7% laid out so, 1 seed each at
h = 100, when the full strip was still laid on the cold lattice.)

Protocol: the atoms start at their lattice sites with Maxwell velocities at 2 kT, their coarse part
removed (the band's thermal start, :meth:`coupling.solid_band.SolidBand._maxwell`; equipartition halves a harmonic crystal's kinetic energy; the SPH carries no thermal
motion), and the band runs ``therm_time`` with the grips at rest, the handshake's fine-scale
bath at kT in the coupling zones (each atom's at its weight times kT, :mod:`coupling.bridging`) and the full
strip's thermalisation on the pure-MD atoms (those no hat reaches): its Langevin at kT with its relaxation
time ``damping`` (:meth:`coupling.solid_band.SolidBand._interior_bath`, booked in the bath's take), as the
full strip's on every free atom.  Loading: the grips
move, every particle gets the homogeneous velocity profile :math:`v_y = \dot\epsilon_{free}(y - y_c)`,
and the ledger starts (:meth:`coupling.solid_band.SolidBand.ledger`: the grips' work = change of
energy + the bath's take + the integrators' error ``delta_int``, booked from the band's own quantities, and a
``residual`` of round-off).  The full strip keeps
its Langevin layers next to the grips; the coupled one its bath in the coupling zones, away from
the crack in both, the zones' damping ramped over ``damping_ramp`` = 2 SPH spacings from their MD end
(:class:`CoupledCrackParams`: with the wave tests' 8 the zones' weight-1 rows were left without bath and the
band's interior sank to 0.79 kT).  The SPH solid carries Monaghan's artificial stress (``artificial_stress``, default
0.3, :func:`sph.material.elastic`): without it the SPH breaks up under the tension around the running
crack (its tensile instability: at h = 100, kT = 0.01 two SPH particles came within 0.44 sigma and one
left its equation of state at t = 213, exit 3; with 0.3 the least distance stayed at 4.34 sigma = 0.97 s).
It softens the SPH under tension: the term is 1 at the nearest neighbours, which carry 0.674 of the lattice
sum at dr = 2 s, so 0.3 takes a fifth off the tension the SPH passes; at kT = 0 (h = 100, no crack, max
strain 0.02) the grip-stress modulus is 2.0% above the full strip's without it and 2.2% below with 0.3
(over the inner rows' span, before :func:`coupling.solid_band.grip_offset`: 1.5% and 6.1% below;
``examples/coupled_crack_modulus.py``).  ``artificial_stress_share`` 'returned' (default 'kept') gives the term's
share of a tension back (:func:`sph.equations.artificial_stress_share`): the SPH passes its law's tension whole
and stays ordered; at h = 100, kT = 0.01, 8 seeds, the initiation strain -1.4% and the speed +3.4% from the full
strip's, the modulus +5.7% (the stiffening the softening had offset; README), so it is not the default.

Crack tip: :func:`hybrid.crack.crack_tip` on the atoms (the same tracker as the full strip), within
``min(h/4, band - 3)`` of the mid-plane.  The crack leaves the band when an atom of weight above 1/2
inside a coupling zone (where the hats reach) has lost a bond since the start: the run stops with
:class:`md.simulation.SimulationUnstable` (exit 3) and what to change.  The measurement ends at the first
sample with less than :data:`END_LIGAMENT` of ligament left ahead of the tip, in both runs: the coupled seed
stops there, the full strip's rows are cut there for the comparison (:func:`measured`).  Figures
(:func:`hybrid.crack.analyse`): initiation strain, tip speed over the run of the crack.

File layout ``hybrid-coupled-crack/1``::

    /              attrs: layout, provenance, params (JSON), summary (JSON: the --json keys and more),
                   solid (JSON: the SPH solid's data and EOS, and where they came from)
    /seed_<k>      t, strain, stress, tip_x, tip_y, work, dE, absorbed, delta_int, residual, sph_min_spacing; attrs eps_init, v_tip,
                   left_midplane, ledger_rel, integrator_rel
    /final_<k>     atoms_x, coordination, sph_x, sph_syy of the last frame
    /frames_0      t, tip_x, tip_y, atoms_x, coordination, sph_x, sph_syy of seed 0 every FRAME_EVERY samples
                   (the animation's frames, with the last one)
    /full/seed_<k> t, strain, stress, tip_x of the full-MD strip (run here or from --full-md-file), to its own
                   end; attrs eps_init, v_tip over them (the summary's are to the end of the measurement)

Engines (``--engine``, :class:`hybrid.crack.CrackParams`): ``native``, or ``lammps`` for the atoms of both
the band (:class:`hybrid.lammps.band.LammpsBand`, ``pair_style lepton``: exact forces, so that the band's
ledger closes as the native one does) and the full strip (:func:`hybrid.crack.run_seed_lammps`), under
``mpirun -np K`` too; the SPH and the coupling run on rank 0 (:mod:`hybrid.lammps.parallel`).

A run stopped because the crack left the band or the SPH solid left its equation of state (its
tensile instability; exit 3) writes the seeds so far (the last one up to the stop) and ``summary``
``{"stopped": message}``, without the full strip; the checkpoint stays.
"""

from __future__ import annotations

import functools
import json
import math
import time
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from hybrid.core.checks import in_range, integer_in, one_of, positive, require
from hybrid.crack import ADVANCE, COLD, CrackParams, Strip, advance_to_end
from md.simulation import SimulationUnstable
from sph.eos import UnphysicalState
from sph.material import SHARES

LAYOUT = "hybrid-coupled-crack/1"
JSON_KEYS = ("eps_init", "eps_init_err", "eps_init_full", "eps_init_full_err", "v_tip_over_cR",
             "v_tip_over_cR_err", "v_tip_over_cR_full", "v_tip_over_cR_full_err", "atoms", "atoms_full",
             "wall_s", "wall_s_full")
#: Tolerances of the comparison (issue 17): relative, relative, relative, and the tip's absolute floor in a.
TOLERANCES = {"modulus": 0.03, "eps_init": 0.05, "v_tip": 0.05, "tip_lattice": 3.0, "tip_fraction": 0.05}
#: Cost goals at the validation size (issue 17: h >= 400 sigma, SPH spacing 8 a), coupled over full: atoms, wall time.
COST_GOALS = {"atoms": 0.2, "wall": 0.25}
#: The measurement ends when the ligament ahead of the tip, from the tip to the strip's last atom column, is
#: shorter than this [sigma], in both runs (:func:`measured`).  Near the free end the crack no longer runs as
#: in a long strip: at h = 100 (kT = 0.01, strain rate 2e-4, 4 seeds each) the full strip's cracks broke bonds
#: 16 to 28 sigma off the mid-plane with 8 to 12 sigma of ligament left (2 of 4 seeds, the other two had
#: deviated before), and the coupled cracks left the band of 32 sigma with 25, 20, 13 and 9 sigma left,
#: each 3 to 14 samples after its tip came within 30 sigma of the end.  Not before initiation (:func:`end_line`).
END_LIGAMENT = 30.0


def end_line(strip: Strip, tip0: float) -> float:
    """Where the measurement ends: a tip beyond this x (:data:`END_LIGAMENT` short of the strip's last atom
    column, and past initiation, ``tip0 + ADVANCE``: a seed crack that starts nearer the end is loaded to
    its initiation)."""
    return max(strip.x_right - END_LIGAMENT, tip0 + ADVANCE)


@dataclass(frozen=True)
class CoupledCrackParams:
    r"""Settings of ``hybrid demo coupled-crack``: the full strip's (``crack``) and the band's.

    ``damping_ramp`` [SPH spacings]: the handshake's damping rises from 0 at the MD end of each coupling zone to
    ``damping`` over this length (:meth:`coupling.solid_band.Layout.damping`).  Why 2, not the solid handshake's 8
    (set for its wave tests' overlap of 8 spacings): the band's atoms follow the blended Hamiltonian
    :math:`H_w = \sum_i \tfrac12\mu_i v_i^2 + \sum_{ij} w_{ij}\phi_{ij}` (:math:`\mu_i = c_i m`), whose own
    canonical state :math:`e^{-H_w/\theta}` has :math:`\langle\mu_i v_{i,a}^2\rangle = \theta`.  The bath
    holds each coupled atom at :math:`T_i = c_i kT` on its weighted mass (:func:`coupling.bridging.damp`): at the
    crystal's kT by its own velocity (the right thermal displacements and pressure), but in :math:`H_w`'s terms
    at :math:`\theta_i = c_i kT`, a reservoir colder than kT by the factor :math:`c_i` in the overlap, into
    which the weighted dynamics conducts the weight-1 atoms' heat and where the bath takes it.  The one
    reservoir at :math:`\theta = kT` is the bath on the zone's weight-1 atoms (the ghost rows, :math:`c = 1`),
    so the interior settles between the two, :math:`\theta_{int} \approx (G_1 kT + G_o\bar\theta_o)/(G_1 + G_o)`
    with :math:`G_1`, :math:`G_o` its thermal conductances into the weight-1 bath and into the overlap.  The
    crack's zones are 5 spacings deep (``overlap`` 2, 3 ghost rows): the ramp of 8 left the damping below 0.1 on
    the ghost rows and at 0.64 on the outermost row (:math:`G_1 \approx 0`), and the band at rest at kT
    (no crack, no loading, h = 100, seed 0 and 1) sank to 0.79 and 0.80 kT in 40 time units (the same sink drained
    the grips' work and the crack's heat during the loading); a ramp of 2 puts the full rate on the ghost
    rows from 2 spacings past the zone's MD end and holds the weight-1 atoms at 0.978 and 0.984 kT (0.993 and
    0.996 within 8 sigma of the mid-plane; README, "colder").  (:math:`H_w`'s own canonical bath, :math:`T_i = kT`
    on every coupled atom, removes the sink too, the interior at 0.988 kT, but puts the weakly weighted atoms at
    :math:`kT/c_i`, 56-58 kT on the outer rows: a hot overlap, far above melting.)
    """

    crack: CrackParams = field(default_factory=lambda: CrackParams(height=100.0))
    band: float = 32.0
    spacing: int = 4
    dr: float = 2.0
    overlap: int = 2
    substeps: int = 10
    damping: float = 1.0
    damping_ramp: float = 2.0
    artificial_stress: float = 0.3
    artificial_stress_share: str = "kept"
    law: str = "jaumann"

    def __post_init__(self):
        from coupling.solid_band import LAWS, check_scales  # the band's own checks, before the band is built

        check_scales(self.spacing, self.dr)
        one_of("law", self.law, LAWS)
        integer_in("overlap", self.overlap, 2, 16, " SPH spacings")
        integer_in("substeps", self.substeps, 1, 40)
        in_range("artificial-stress", self.artificial_stress, 0.0, 1.0, note=" (Monaghan's epsilon, typically 0.3)")
        one_of("artificial-stress-share", self.artificial_stress_share, SHARES)
        require("artificial-stress", self.artificial_stress_share == "kept" or self.artificial_stress < 1.0,
                "< 1 with --artificial-stress-share returned", self.artificial_stress)
        positive("band", self.band, " sigma")
        positive("damping-ramp", self.damping_ramp, " SPH spacings")

    @property
    def ghost_rows(self) -> int:
        from coupling.solid_band import ghost_rows

        return ghost_rows(self.dr)

    def min_band(self, s: float) -> float:
        """Least half-width: overlap, ghost rows and two spacings of pure MD beyond them, either side."""
        return (self.overlap + self.ghost_rows + 2) * s

    def todict(self) -> dict:
        out = asdict(self)
        out["crack"] = self.crack.todict()
        return out


@dataclass
class Geometry:
    """The coupled strip: the band's parameters and how its heights map onto the full strip's."""

    band: object  # coupling.solid_band.BandParams
    md_rows: int
    sph_rows: int
    h_free: float
    h_free_full: float
    gap0_full: float
    span: float  # distance between the planes where the SPH grips hold the material: h_free + s + 2 grip_offset
    span_full: float  # the full strip's, between its grips' inner rows: h_free_full + a sqrt(3)/2
    ell: float  # reference length of the quoted strain: gap0_full * span / span_full
    track: float  # half-width of the tip tracker


def full_heights(strip: Strip) -> tuple[float, float]:
    """Deformable height between the grips (rows times their spacing) and the grips' gap of the full strip."""
    free = ~(strip.bottom | strip.top)
    dy = strip.a * math.sqrt(3.0) / 2.0
    y = strip.x[:, 1]
    return float(y[free].max() - y[free].min() + dy), float(y[strip.top].mean() - y[strip.bottom].mean())


@functools.lru_cache(maxsize=None)
def _held(kernel: str, dr: float, s: float, rho: float) -> float:
    from coupling.solid_band import grip_offset
    from hybrid.core.kernels import WeightFunction

    return grip_offset(WeightFunction(kernel, dr * s, 2), s, rho)


def held_behind(cp: CoupledCrackParams, a: float) -> float:
    """:func:`coupling.solid_band.grip_offset` of the band's SPH (its kernel, ``dr`` spacings of ``spacing``
    lattice constants ``a``, the lattice's density): where its grips hold the solid behind their inner rows."""
    from coupling.solid_band import BandParams

    return _held(BandParams.kernel, cp.dr, cp.spacing * a, 2.0 / (math.sqrt(3.0) * a * a))


def rows(cp: CoupledCrackParams, strip_full: Strip, a: float) -> tuple[int, int]:
    r"""Atom rows (in SPH spacings ``s`` of ``spacing`` lattice constants ``a``) and SPH rows either side of the
    band; a one-line ValueError if the band does not fit (checked first at the full strip's ``a``, before the
    SPH solid is computed).

    The atoms fill ``2 band`` rounded to whole spacings, ``n`` rows; the SPH rows ``ns`` either side are those
    whose span between where the grips hold the solid, :math:`d = (2 n_s + n + 2)\,s + 2\delta_{grip}`
    (:class:`Geometry` ``span``), comes nearest the full strip's, between its grips' inner rows: the two strips
    then hold the same height of solid.  It is matched to within ``s`` (steps of 2 s, the rows either side
    alike); at h = 100, s = 4 a to 0.01 sigma.  (Before, the rows-times-spacing heights were matched,
    :math:`(2 n_s + n + 1)\,s` to the full strip's free rows: the held span 103.27 sigma against 94.29, 9.5%
    taller; at h = 100, kT = 0.01 the crack ran 9.4% faster than the full strip's, matched 7.5%.)"""
    p = cp.crack
    s = cp.spacing * a
    w_min = cp.min_band(s)
    if cp.band < w_min:
        raise ValueError(f"band: must be >= {w_min:.4g} sigma (overlap {cp.overlap} + ghost rows {cp.ghost_rows} "
                         f"+ 2 SPH spacings of {s:.4g} either side of the crack), got {cp.band}")
    n_atom_rows = int(round(2 * cp.band / s))
    y = strip_full.x[:, 1]
    reach = (float(y[strip_full.top].min() - y[strip_full.bottom].max()) - 2.0 * held_behind(cp, a)) / s
    ns = math.floor(0.5 * (reach - n_atom_rows - 2) + 0.5)
    if ns < 1:
        raise ValueError(f"band: must leave an SPH row above and below it, below "
                         f"{0.5 * (math.floor(reach - 3) + 0.5) * s:.4g} sigma at height {p.height:g}, got {cp.band}")
    return n_atom_rows, ns


def geometry(cp: CoupledCrackParams, solid, strip_full: Strip, eos=None) -> Geometry:
    """:class:`Geometry` of ``cp`` (:func:`rows`) with the SPH solid ``solid``
    (:class:`coupling.solid_band.SolidData`, its lattice the band's) and its ``eos`` (None: linear, kT = 0)."""
    from coupling.solid_band import BandParams

    p = cp.crack
    s = cp.spacing * solid.a
    n_atom_rows, ns = rows(cp, strip_full, solid.a)
    md_rows = n_atom_rows - 2 * cp.overlap
    h_free_full, gap0 = full_heights(strip_full)
    h_free = (2 * ns + n_atom_rows + 1) * s
    columns = int(round(p.length / s))
    bp = BandParams(p.make_potential(), solid, eos=eos, kT=p.kT, spacing=cp.spacing, dr=cp.dr, columns=columns,
                    sph_rows=ns, overlap=cp.overlap, md_rows=md_rows, dt=p.dt, substeps=cp.substeps,
                    damping=cp.damping, damping_ramp=cp.damping_ramp, artificial_stress=cp.artificial_stress,
                    artificial_stress_share=cp.artificial_stress_share, seed=p.seed, free_x=True, law=cp.law)
    track = min(0.25 * p.height, 0.5 * n_atom_rows * s - 3.0)
    held = held_behind(cp, solid.a)
    span, span_full = h_free + s + 2.0 * held, h_free_full + strip_full.a * math.sqrt(3.0) / 2.0
    return Geometry(bp, md_rows, ns, h_free, h_free_full, gap0, span, span_full, gap0 * span / span_full, track)


def periodic_column(cp: CoupledCrackParams, strain: float = 1e-3) -> dict:
    """The coupled strip's layout (rows, band, overlaps, SPH grips; 4 columns) periodic in x at kT = 0, where
    the reference is exact: in uniaxial strain the grips pass C11 times the strain of the material between
    the planes where they hold it (the full strip's rigid atom rows hold it at their inner rows:
    nearest-neighbour bonds, the affine field is the equilibrium).  The grips are ramped to ``strain`` over 4
    transit times (a quintic smooth step, :func:`coupling.patch.ramp_drive`) and held 2 more; returns the
    grip stress over the hold over C11 times the gap change over the span between where the grips hold
    (:class:`Geometry` ``span``) and over the span between their inner rows (the reading before
    :func:`coupling.solid_band.grip_offset`), and the extra height either implies [sigma]."""
    from coupling.patch import ramp_drive
    from coupling.solid_band import SolidBand
    from hybrid.crack import build_strip
    from hybrid.handshake import crystal as solid_data

    sol, _ = solid_data(cp.crack.potential, 0.0)
    geo = geometry(cp, sol, build_strip(replace(cp.crack, kT=0.0), sol.a))
    band = SolidBand(replace(geo.band, free_x=False, columns=4, kT=0.0))
    t_c = band.lay.ly / sol.c_l
    band.drive = ramp_drive(band, "uniaxial", strain, 4 * t_c)[0]
    dt = band.p.dt * band.p.substeps
    gap0 = _gap(band)
    band.run(int(math.ceil(4 * t_c / dt)))
    rows = []
    for _ in range(int(math.ceil(2 * t_c / dt))):
        band.step()
        rows.append((_grip_stress(band, band.lay.lx), _gap(band) - gap0))
    band.close()
    stress, gap = np.mean(rows, axis=0)
    inner = geo.h_free + geo.band.s
    out = {"span": geo.span, "span_inner_rows": inner, "s": geo.band.s, "sph_rows": geo.sph_rows}
    for key, span in (("", geo.span), ("_inner_rows", inner)):
        k = stress / (gap / span) / sol.C11
        out[f"stress_over_C11_strain{key}"] = float(k)
        out[f"extra_span{key}"] = float((1.0 / k - 1.0) * span)
    return out


def sph_solid(p: CrackParams, crystal: tuple) -> tuple:
    """``(SolidData, eos, source)`` of the SPH solid (:func:`hybrid.handshake.crystal`) from
    :func:`hybrid.crack.crystal`'s ``(props, source)``, the full strip's source: at kT > 0 the props of
    a ``hybrid solid props`` file at that kT, its dict, or computed at the start; at kT = 0 the lattice
    sums (or a file or dict at kT = 0 given)."""
    from hybrid.handshake import crystal as solid_data

    props, source = crystal
    if source == COLD:
        return (*solid_data(p.potential, 0.0), COLD)
    return (*solid_data(p.potential, p.kT, props), source)


def band_at_rest(cp: CoupledCrackParams, geo: Geometry, seed: int):
    """Seed ``seed``'s coupled band (:class:`CoupledSeedRun`'s, the same bath draws) without its seed crack, at rest
    from the band's thermal start: the check of its bath (README "The band's interior was colder")."""
    from coupling.solid_band import SolidBand

    p = cp.crack
    bp = replace(geo.band, seed=int(np.random.default_rng([p.seed, seed, 17]).integers(2 ** 31)))
    return SolidBand(bp, crack_length=None)


#: Bins of |y - y_mid| [sigma] of :func:`rest_profile`.
REST_EDGES = np.arange(0.0, 36.0, 4.0)


def temperature_bins(x, v, y_mid: float, kT: float, weight=None, least: int = 10) -> list:
    r"""kT_bin / kT = :math:`\langle m v^2\rangle/(2kT)` (2D, m = 1; with ``weight`` (n,) the weighted
    :math:`\langle c\,m v^2\rangle/(2kT)`) of the atoms at ``x`` with velocities ``v`` in the bins
    :data:`REST_EDGES` of :math:`|y - y_{mid}|`, NaN in a bin of fewer than ``least`` atoms."""
    d = np.abs(x[:, 1] - y_mid)
    v2 = np.sum(v ** 2, axis=1) * (1.0 if weight is None else weight)
    out = []
    for a, b in zip(REST_EDGES[:-1], REST_EDGES[1:]):
        sel = (d >= a) & (d < b)
        out.append(0.5 * float(np.mean(v2[sel])) / kT if sel.sum() >= least else float("nan"))
    return out


def rest_profile(band, time: float, every: int = 5, window: float = 2.0, say=None) -> dict:
    r"""Run ``band`` (:func:`band_at_rest`) for ``time`` and return the kinetic temperature by distance from the
    mid-plane: ``kin`` = :math:`\langle m v^2\rangle/(2kT)` (2D) and ``w`` = the weighted
    :math:`\langle c\,m v^2\rangle/(2kT)` in the bins :data:`REST_EDGES` of :math:`|y - y_{mid}|`, sampled every
    ``every`` SPH steps, averaged over windows of ``window`` time units (``say(t, kin, w, take)`` after each) and
    over the second half of them: ``kin``, ``w`` and ``take`` (the bath's net take per time); ``inner`` the mean of
    the bins within 24 sigma (the atoms of weight 1 at the coupled crack's defaults, and the overlap's first
    sigma), ``pure_md`` of those within 8 sigma (the atoms no hat reaches)."""
    kT = band.p.kT
    y_mid = 0.5 * (band.lay.y_bottom + band.lay.y_top)
    Dt = band.p.dt * band.p.substeps
    win, n = int(round(window / Dt)), int(round(time / Dt))
    kin, w, means, a0 = [], [], [], band.absorbed
    for k in range(1, n + 1):
        band.step()
        if k % every == 0:
            x, v = band.x, band.v
            kin.append(temperature_bins(x, v, y_mid, kT))
            w.append(temperature_bins(x, v, y_mid, kT, band.c))
        if k % win == 0:
            mk, mw, take = np.mean(kin, axis=0), np.mean(w, axis=0), (band.absorbed - a0) / (win * Dt)
            means.append((mk, mw, take))
            if say is not None:
                say(band.t, mk, mw, take)
            kin, w, a0 = [], [], band.absorbed
    half = means[len(means) // 2:]
    mk = np.mean([m[0] for m in half], axis=0)
    return {"kin": mk, "w": np.mean([m[1] for m in half], axis=0), "take": float(np.mean([m[2] for m in half])),
            "inner": float(np.mean(mk[REST_EDGES[1:] <= 24.0])), "pure_md": float(np.mean(mk[REST_EDGES[1:] <= 8.0]))}


def band_strip(band) -> Strip:
    """The band's atoms as a :class:`hybrid.crack.Strip` for the tip tracker (no grips or bath among them)."""
    X, side = band.X, band.side
    none = np.zeros(len(X), bool)
    y_mid = 0.5 * (band.lay.y_bottom + band.lay.y_top)
    return Strip(X.copy(), band.md_box, side.astype(np.int8), none, none, none, y_mid, float(X[:, 0].min()),
                 float(X[:, 0].max()), band.p.solid.a, float(X[side != 0, 0].max()))


def _grip_stress(band, lx: float) -> float:
    """Tension on the grips per length: the pair forces the boundary rows exert on the rest, top less bottom, halved."""
    ys = band.Xs[:, 1]
    top = ys > 0.5 * band.lay.ly
    f = (band.alpha * band.ms)[:, None] * band._acc_b
    sysm = ~band.boundary
    return float(0.5 * (f[sysm & top, 1].sum() - f[sysm & ~top, 1].sum()) / lx)


def sph_min_spacing(band) -> float:
    """Least distance between two SPH particles: the SPH lattice's order (``s`` at the start; a particle
    pair far closer than ``s`` is the SPH breaking down, e.g. its tensile instability)."""
    from scipy.spatial import cKDTree

    x = band._views(band.y)[0]
    d, _ = cKDTree(x).query(x, 2)
    return float(d[:, 1].min())


def _gap(band) -> float:
    x = band._views(band.y)[0]
    top = band.boundary & (band.Xs[:, 1] > 0.5 * band.lay.ly)
    bot = band.boundary & ~top
    return float(x[top, 1].mean() - x[bot, 1].mean())


#: SPH steps of one thermalisation call (a boundary where the run offers its state).
THERM_SEGMENT = 20

ROWS = ("t", "strain", "stress", "tip_x", "tip_y", "work", "dE", "absorbed", "delta_int", "sph_min_spacing")
#: Samples between two frames of seed 0's animation (the first sample, then every FRAME_EVERY-th).
FRAME_EVERY = 10
FRAME_KEYS = ("t", "tip_x", "tip_y", "atoms_x", "coordination", "sph_x", "sph_syy")


def snapshot(band, coord: np.ndarray) -> dict:
    """One frame: atom positions and bond counts ``coord``, SPH positions and sigma_yy as passed across a plane
    (kappa times the law's; NaN where the SPH left its equation of state)."""
    xs = band._views(band.y)[0]
    try:
        syy = band.kappa * band.sph.fields(band.y).stress[:, 1, 1]
    except UnphysicalState:  # a seed stopped by the SPH's breakdown: no stress at its last state
        syy = np.full(band.sph.n, np.nan)
    return {"atoms_x": band.x.copy(), "coordination": np.asarray(coord), "sph_x": xs.copy(), "sph_syy": syy}


class CoupledSeedRun:
    """One coupled loading run (module docstring), one sample at a time, with its complete state.

    Phases as :class:`hybrid.crack.SeedRun`'s: ``therm`` (the band at rest in its bath, in calls of
    :data:`THERM_SEGMENT` SPH steps), ``load`` (one sample per call), ``done``.  :meth:`get_state` holds
    the band's state (:meth:`coupling.solid_band.SolidBand.get_state`), the grips' speed, the loading
    protocol's numbers (bond counts after the thermalisation, initial gap, seed tip, hold) and the rows
    so far; :meth:`set_state` into a fresh run of the same settings continues bit for bit.
    """

    def __init__(self, cp: CoupledCrackParams, geo: Geometry, seed: int):
        from coupling.solid_band import SolidBand
        from hybrid.handshake import band_atoms

        p = cp.crack
        self.cp, self.geo, self.seed = cp, geo, seed
        bp = replace(geo.band, seed=int(np.random.default_rng([p.seed, seed, 17]).integers(2 ** 31)))
        self.speed = 0.0
        self.band = band = SolidBand(bp, drive=lambda t: (np.array([0.0, -self.speed]), np.array([0.0, self.speed])),
                                     crack_length=p.crack_length, atoms=band_atoms(p.engine))
        self.strip = band_strip(band)
        self.coupled = band.coupled  # the coupling zones' atoms: a bond broken there stops the seed
        self.Dt = bp.dt * bp.substeps
        self.n_therm = int(round(p.therm_time / self.Dt)) if p.kT > 0 else 0
        self.chunk = max(1, int(round(p.sample_time / self.Dt)))
        self.lx = band.lay.lx
        self.rate_free = p.strain_rate * geo.ell / geo.span
        self.yc = 0.5 * band.lay.ly
        self.rows = {k: [] for k in ROWS}
        self.frames = [] if seed == 0 else None
        self.held, self.t_hold = False, None
        self.phase = "therm"
        self._therm_bath()
        if self.n_therm == 0:
            self._start_loading()

    def _therm_bath(self) -> None:
        """The full strip's thermalisation on the pure-MD atoms: its Langevin (kT, relaxation time ``damping``)
        while thermalising, none during the loading (:meth:`coupling.solid_band.SolidBand._interior_bath`)."""
        p = self.cp.crack
        self.band.interior_rate = 1.0 / p.damping if self.phase == "therm" and p.kT > 0 else 0.0

    @property
    def samples(self) -> int:
        return len(self.rows["t"])

    def _profile(self, sign: float) -> None:
        """Add (``sign`` +1) or take away (-1) the homogeneous velocity profile of the loading."""
        band, r = self.band, sign * self.rate_free
        v = band.v.copy()  # the engine's (a copy from LAMMPS): set back whole
        v[:, 1] += r * (band.x[:, 1] - self.yc)
        band.v = v
        xs, vs = band._views(band.y)[:2]
        vs[band.free, 1] += r * (xs[band.free, 1] - self.yc)

    def _start_loading(self) -> None:
        """Bond counts for the band's watch, the grips and the velocity profile, the ledger and the clock from here."""
        from hybrid.crack import coordination, crack_tip

        band = self.band
        self.coord0 = coordination(band.x, self.strip.side)
        self.speed = 0.5 * self.rate_free * self.geo.span
        self._profile(1.0)
        band.restart()
        band.t = 0.0
        self.gap0 = _gap(band)
        self.tip0 = crack_tip(band.x, self.strip, band=self.geo.track)[0]
        self.phase = "load"
        self._therm_bath()

    def advance(self) -> None:
        """One thermalisation call or one sample of the loading; :class:`SeedStopped` when the crack
        reaches a coupling zone or the SPH solid leaves its equation of state."""
        from hybrid.crack import coordination, crack_tip

        band, strip, geo, p = self.band, self.strip, self.geo, self.cp.crack
        if self.phase == "therm":
            band.run(min(THERM_SEGMENT, self.n_therm - band.steps))
            if band.steps >= self.n_therm:
                self._start_loading()
            return
        try:
            band.run(self.chunk)
        except UnphysicalState as exc:
            raise SeedStopped(
                self.result(),
                f"sample {self.samples + 1} (t = {band.t:.4g}): the SPH solid left its equation of state ({exc}); "
                f"it breaks up under tension (the tensile instability): raise --artificial-stress (now "
                f"{self.cp.artificial_stress:g}) or lower --strain-rate") from None
        strain = (_gap(band) - self.gap0) / geo.ell
        coord = coordination(band.x, strip.side)
        tx, ty = crack_tip(band.x, strip, coord, band=geo.track)
        led = band.ledger()
        for k, val in (("t", band.t), ("strain", strain), ("stress", _grip_stress(band, self.lx)), ("tip_x", tx),
                       ("tip_y", ty), ("work", led["work"]), ("dE", led["dE"]), ("absorbed", led["absorbed"]),
                       ("delta_int", led["delta_int"]), ("sph_min_spacing", sph_min_spacing(band))):
            self.rows[k].append(val)
        if self.frames is not None and (self.samples - 1) % FRAME_EVERY == 0:
            self.frames.append({"t": band.t, "tip_x": tx, "tip_y": ty, **snapshot(band, coord)})
        lost = np.flatnonzero(self.coupled & (band.c > 0.5) & (coord < self.coord0))
        if lost.size:
            x_lost = band.x[lost]
            raise SeedStopped(
                self.result(),
                f"sample {self.samples} (t = {band.t:.4g}, strain {strain:.4g}): the crack left the band "
                f"(broken bonds in the handshake at x = {x_lost[0, 0] - strip.x_left:.1f}, "
                f"{x_lost[0, 1] - strip.y_mid:+.1f} from the mid-plane; the tip at x = {tx - strip.x_left:.1f}, "
                f"{ty - strip.y_mid:+.1f}); widen --band (now {self.cp.band:g}) "
                f"or lower --strain-rate")
        if tx > end_line(strip, self.tip0) or strain >= p.max_strain or \
                (self.held and band.t - self.t_hold >= p.hold_time):
            self.phase = "done"
        elif p.hold_at is not None and not self.held and strain >= p.hold_at:
            self.held, self.t_hold = True, band.t
            self.speed = 0.0
            self._profile(-1.0)

    def get_state(self) -> dict:
        out = {"phase": self.phase, "band": self.band.get_state(), "speed": self.speed}
        if self.phase != "therm":
            out.update({"coord0": self.coord0, "gap0": self.gap0, "tip0": self.tip0, "held": self.held,
                        "rows": {k: np.asarray(v, dtype=float) for k, v in self.rows.items()},
                        "frames": [] if self.frames is None else [dict(f) for f in self.frames]})
            if self.held:
                out["t_hold"] = self.t_hold
        return out

    def set_state(self, state: dict) -> None:
        self.phase = str(state["phase"])
        self.speed = float(state["speed"])
        if self.phase != "therm":
            self.coord0 = np.asarray(state["coord0"])
            self.gap0, self.tip0 = float(state["gap0"]), float(state["tip0"])
            self.held = bool(state["held"])
            self.t_hold = float(state["t_hold"]) if self.held else None
            self.rows = {k: [float(v) for v in state["rows"][k]] for k in ROWS}
            if self.frames is not None:
                self.frames = [{k: (float(f[k]) if k in ("t", "tip_x", "tip_y") else np.asarray(f[k]))
                                for k in FRAME_KEYS} for f in state["frames"]]
        self.band.set_state(state["band"])
        self._therm_bath()

    def run(self, progress: bool = False, at_boundary=None) -> dict:
        """Advance to the end, offering the state after every call (:data:`hybrid.core.resumable.Boundary`,
        the step its SPH steps); return the time series, figures and last frame (:func:`_package`)."""
        p = self.cp.crack
        total = int(np.ceil(p.max_strain / (p.strain_rate * self.chunk * self.Dt)))
        advance_to_end(self, total, f"coupled crack seed {self.seed}", progress, at_boundary, lambda: self.band.steps)
        return self.result()

    def result(self) -> dict:
        return _package(self.rows, self.tip0, self.band, self.strip, self.frames)


def _package(rows: dict, tip0: float, band, strip: Strip, frames: list | None = None) -> dict:
    """A seed's rows, figures (:func:`hybrid.crack.analyse`), last frame and its ``frames`` stacked (if any)."""
    from hybrid.crack import analyse, coordination

    out = {k: np.asarray(v, dtype=float) for k, v in rows.items()}
    out["residual"] = out["work"] - out["dE"] - out["absorbed"] - out["delta_int"]  # round-off (the band's ledger)
    out["tip0"] = tip0
    last = snapshot(band, coordination(band.x, strip.side))
    out["final_x"], out["final_coord"], out["sph_x"], out["sph_syy"] = (last[k] for k in ("atoms_x", "coordination",
                                                                                          "sph_x", "sph_syy"))
    if frames:
        out["frames"] = {k: np.array([f[k] for f in frames]) for k in FRAME_KEYS}
    out.update(analyse(out, tip0, strip))
    out["strip"] = strip
    out["lay"] = band.lay
    out["atoms"] = len(band.x)
    out["sph"] = band.sph.n
    broken = np.flatnonzero(out["sph_min_spacing"] < 0.5 * band.p.s)
    out["sph_disorder_t"] = float(out["t"][broken[0]]) if broken.size else float("nan")
    return out


def measured(run: dict, strip: Strip) -> dict:
    """A run's rows up to the end of the measurement (the first sample with the tip beyond :func:`end_line`,
    that sample included) and its figures over them
    (:func:`hybrid.crack.analyse`); the run itself where its tip never came so far.  The full strip runs
    on to its own end (2 ADVANCE short of the last column, ``hybrid demo crack``): the comparison takes
    both runs to the same end."""
    from hybrid.crack import ROWS as FULL_ROWS, analyse

    tip = np.nan_to_num(np.asarray(run["tip_x"], dtype=float), nan=-np.inf)
    end = np.flatnonzero(tip > end_line(strip, run["tip0"]))
    n = len(run["t"])
    if not end.size or end[0] == n - 1:
        return run
    k = int(end[0]) + 1
    rows = set(ROWS) | set(FULL_ROWS) | {"residual"}
    out = {key: (np.asarray(val)[:k] if key in rows else val) for key, val in run.items()}
    out.update(analyse(out, run["tip0"], strip))
    return out


class SeedStopped(SimulationUnstable):
    """A seed stopped (exit 3): the crack reached a coupling zone, or the SPH solid left its equation of
    state; ``partial`` holds the seed's rows and last frame so far, ``runs`` (set by
    :func:`run_coupled_crack`) the seeds finished before it and that one."""

    def __init__(self, partial: dict, message: str):
        super().__init__(message)
        self.partial = partial
        self.runs = [partial]


def _mean_err(a) -> tuple[float, float]:
    """Mean over the seeds and its standard error, the non-finite left out (:func:`coupling.analysis.mean_err`)."""
    from coupling.analysis import mean_err

    m, s = mean_err(a)
    return float(m), float(s)


def modulus(run: dict, eps_init: float) -> float:
    """Secant stiffness of the grip stress against strain before initiation: least squares through the
    samples with strain in (0.2, 0.8) eps_init (the start's transient and the tip's advance left out)."""
    e, s = run["strain"], run["stress"]
    sel = (e > 0.2 * eps_init) & (e < 0.8 * eps_init) & np.isfinite(s)
    if sel.sum() < 3:
        return float("nan")
    return float(np.polyfit(e[sel], s[sel], 1)[0])


def tip_comparison(runs: list[dict], full: list[dict], strip: Strip) -> dict:
    """Mean tip advance (from each run's seed tip) against time, coupled less full, over the times both cover
    after the first initiation; the allowance max(3 a, 5% of the distance run) plus the seed spread."""
    def grid(rs):
        return [(r["t"], r["tip_x"] - r["tip0"]) for r in rs]

    a = grid(runs)
    b = grid(full)
    t_end = min(min(t[-1] for t, _ in a), min(t[-1] for t, _ in b))
    t0 = min(r["t"][r["run_window"][0]] for r in runs + full if r["run_window"][1] > 0) \
        if any(r["run_window"][1] > 0 for r in runs + full) else t_end
    t = np.linspace(t0, t_end, 50) if t_end > t0 else np.array([t_end])
    A = np.array([np.interp(t, tt, np.nan_to_num(xx)) for tt, xx in a])
    B = np.array([np.interp(t, tt, np.nan_to_num(xx)) for tt, xx in b])
    dev = np.abs(A.mean(0) - B.mean(0))
    spread = np.zeros_like(t)
    for M in (A, B):
        if len(M) > 1:
            spread = np.maximum(spread, M.std(0, ddof=1))
    run = np.maximum(A.mean(0), B.mean(0))
    allow = np.maximum(TOLERANCES["tip_lattice"] * strip.a, TOLERANCES["tip_fraction"] * run) + spread
    return {"t": t, "coupled": A.mean(0), "full": B.mean(0), "deviation": dev, "allowance": allow,
            "max_deviation": float(dev.max()), "within": bool(np.all(dev <= allow))}


def load_full(path: str, p: CrackParams, a: float | None = None) -> dict:
    """A stored ``hybrid demo crack`` result (``hybrid-crack/1``) of the same options (its ``--solid``
    file aside) and, with ``a``, laid on the same lattice constant (:func:`prepare`'s full strip): runs and summary."""
    import h5py

    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise ValueError(f"full-md-file: cannot read {path} as HDF5 ({exc})") from None
    with f:
        if f.attrs.get("layout") != "hybrid-crack/1":
            raise ValueError(f"full-md-file: {path} is not a hybrid demo crack result (layout hybrid-crack/1)")
        stored = json.loads(f.attrs["params"])
        ours = p.todict()
        diff = [k for k in ours if k not in ("engine", "seeds", "solid") and stored.get(k) != ours[k]]
        if diff:
            k = diff[0]
            raise ValueError(f"full-md-file: {path} was run with {k.replace('_', '-')} = {stored.get(k)!r}, "
                             f"this run has {ours[k]!r}; give the same options or drop --full-md-file")
        summary = json.loads(f.attrs["summary"])
        if a is not None and not math.isclose(summary["a"], a, rel_tol=1e-12):
            raise ValueError(f"full-md-file: {path} was laid on the lattice a = {summary['a']:.6f}, this run's crystal "
                             f"at kT = {p.kT:g} has a = {a:.6f}; run it with the same --solid file")
        wall_s = float(f.attrs.get("wall_s", summary.get("wall_s", float("nan"))))
        runs = []
        if stored["seeds"] < p.seeds:
            raise ValueError(f"full-md-file: {path} holds {stored['seeds']} seeds, this run asks for {p.seeds}")
        for k in range(p.seeds):
            g = f[f"seed_{k}"]
            r = {name: g[name][()] for name in ("t", "strain", "stress", "tip_x", "tip_y", "work", "delta_int")}
            r.update(tip0=float(g.attrs["tip0"]), eps_init=float(g.attrs["eps_init"]), v_tip=float(g.attrs["v_tip"]),
                     run_window=tuple(int(i) for i in g.attrs["run_window"]))
            runs.append(r)
    # the stored wall time, the share of the seeds used (seeds of one run take about the same time)
    return {"runs": runs, "summary": summary, "wall_s": wall_s * p.seeds / stored["seeds"]}


def run_full(p: CrackParams, progress: bool, say, resume: dict | None = None, at_boundary=None,
             wall0: float = 0.0, solid=None) -> dict:
    """The full strip (:func:`hybrid.crack.run_crack` on the crystal ``solid``, :func:`prepare`'s props,
    resumable the same way); ``wall_s`` its wall time, ``wall0`` that of the invocations before a resume included."""
    from hybrid.crack import run_crack

    t0 = time.time()
    res = run_crack(p, progress=progress, say=say, resume=resume, at_boundary=at_boundary, solid=solid)
    res["wall_s"] = wall0 + time.time() - t0
    res["summary"]["wall_s"] = res["wall_s"]
    return res


#: Width of the grip-strain bins of :func:`speed_at_strain` (about 9 samples of the default ramp).
STRAIN_BIN = 1e-3


def speed_at_strain(runs: list[dict], lo: float, nb: int, width: float = STRAIN_BIN, min_samples: int = 4) -> np.ndarray:
    r"""Tip speed of each measured run (:func:`measured`) in ``nb`` grip-strain bins
    :math:`[lo + b w, lo + (b + 1) w)`: (runs, nb), the least-squares slope of tip x against t over the samples of the run's window
    (:func:`hybrid.crack.analyse`) in the bin, NaN with fewer than ``min_samples``.

    Why: under the ramp the grip strain rises while the crack runs, and the speed with it (at h = 100 by about
    0.09 c_R over 0.007 of strain), so a crack that starts at a higher strain runs its whole window faster.  The
    mean speed over the window (``v_tip``) then carries the difference of the initiation strains; in bins the
    two strips are compared at the same strain, as the held runs (``--hold-at``) compare them at one."""
    V = np.full((len(runs), nb), np.nan)
    for i, r in enumerate(runs):
        i0, i1 = r["run_window"]
        if i1 <= i0:
            continue
        t, e, x = (np.asarray(r[k], dtype=float)[i0:i1 + 1] for k in ("t", "strain", "tip_x"))
        ok = np.isfinite(x)
        for b in range(nb):
            s = ok & (e >= lo + b * width) & (e < lo + (b + 1) * width)
            if s.sum() >= min_samples:
                V[i, b] = np.polyfit(t[s], x[s], 1)[0]
    return V


def speed_matched(runs: list[dict], full: list[dict], c_R: float) -> dict:
    r"""Both strips' speeds at common grip strains (:func:`speed_at_strain`): the bins from the latest initiation
    strain of all seeds of both (every crack running) to the earliest end of a run's window (none stopping),
    those where every seed of both has a speed; per seed
    the mean over them, then the seeds' mean and standard error (the seeds are the independent samples):
    ``v_matched`` and ``v_matched_full`` (/ c_R, with ``_err``), ``v_matched_rel`` (coupled - full) / full with
    its error, ``v_matched_strains`` the bins' span, ``v_matched_slope`` and ``_slope_full`` the seeds' mean
    slope of a line through each seed's bins, d(v/c_R)/d(strain), with ``_err``."""
    both = runs + full
    lo = float(np.max([r["eps_init"] for r in both]))  # NaN where a crack did not start: no bins
    hi = min((float(np.asarray(r["strain"])[r["run_window"][1]]) for r in both if r["run_window"][1] > 0),
             default=lo)
    nb = max(int(np.floor((hi - lo) / STRAIN_BIN)), 0) if np.isfinite(lo) else 0
    Vc, Vf = speed_at_strain(runs, lo, nb) / c_R, speed_at_strain(full, lo, nb) / c_R
    common = np.all(np.isfinite(Vc), axis=0) & np.all(np.isfinite(Vf), axis=0)
    nan = float("nan")
    out = {"v_matched": nan, "v_matched_err": nan, "v_matched_full": nan, "v_matched_full_err": nan,
           "v_matched_rel": nan, "v_matched_rel_err": nan, "v_matched_strains": (nan, nan),
           "v_matched_slope": nan, "v_matched_slope_err": nan, "v_matched_slope_full": nan,
           "v_matched_slope_full_err": nan}
    if not common.any():
        return out
    b = np.flatnonzero(common)
    out["v_matched_strains"] = (float(lo + b[0] * STRAIN_BIN), float(lo + (b[-1] + 1) * STRAIN_BIN))
    c, ce = _mean_err(list(Vc[:, common].mean(axis=1)))
    f, fe = _mean_err(list(Vf[:, common].mean(axis=1)))
    out.update(v_matched=c, v_matched_err=ce, v_matched_full=f, v_matched_full_err=fe, v_matched_rel=(c - f) / f,
               v_matched_rel_err=float(np.hypot(ce / f, c * fe / f ** 2)))
    if b.size >= 2:  # each seed's line through its bins (at their mid-strains): the speed's rise with strain
        mid = lo + (b + 0.5) * STRAIN_BIN
        for key, V in (("v_matched_slope", Vc), ("v_matched_slope_full", Vf)):
            out[key], out[key + "_err"] = _mean_err([np.polyfit(mid, row[b], 1)[0] for row in V])
    return out


def compare(cp: CoupledCrackParams, runs: list[dict], full: dict, mat: dict, strip_full: Strip,
            wall_s: float) -> tuple[dict, dict]:
    """The side-by-side summary (the --json keys, the moduli, the verdicts) and the tip comparison."""
    c_R = float(mat["c_R"])
    full = {**full, "runs": [measured(r, strip_full) for r in full["runs"]]}
    runs = [measured(r, runs[0]["strip"]) for r in runs]  # the coupled seeds' strips are alike
    eps = [r["eps_init"] for r in runs]
    vt = [r["v_tip"] / c_R for r in runs]
    eps_f = [r["eps_init"] for r in full["runs"]]
    vt_f = [r["v_tip"] / c_R for r in full["runs"]]
    out = {}
    out["eps_init"], out["eps_init_err"] = _mean_err(eps)
    out["eps_init_full"], out["eps_init_full_err"] = _mean_err(eps_f)
    out["v_tip_over_cR"], out["v_tip_over_cR_err"] = _mean_err(vt)
    out["v_tip_over_cR_full"], out["v_tip_over_cR_full_err"] = _mean_err(vt_f)
    mod = [modulus(r, r["eps_init"] if np.isfinite(r["eps_init"]) else cp.crack.max_strain) for r in runs]
    mod_f = [modulus(r, r["eps_init"] if np.isfinite(r["eps_init"]) else cp.crack.max_strain) for r in full["runs"]]
    out["modulus"], out["modulus_err"] = _mean_err(mod)
    out["modulus_full"], out["modulus_full_err"] = _mean_err(mod_f)
    out["atoms"] = int(runs[0]["atoms"])
    out["sph_particles"] = int(runs[0]["sph"])
    out["atoms_full"] = int(len(strip_full.x))
    out["wall_s"] = float(wall_s)
    out["wall_s_full"] = float(full["wall_s"])
    tip = tip_comparison(runs, full["runs"], runs[0]["strip"])
    out["tip_max_deviation"] = tip["max_deviation"]
    out["tip_within"] = tip["within"]
    out["eps_init_seeds"], out["eps_init_full_seeds"] = eps, eps_f
    out["v_tip_over_cR_seeds"], out["v_tip_over_cR_full_seeds"] = vt, vt_f
    out["ledger_rel"] = float(max(r["ledger_rel"] for r in runs))
    out["integrator_rel"] = float(max(r["integrator_rel"] for r in runs))
    out["left_midplane"] = [bool(r["left_midplane"]) for r in runs]
    out["sph_disorder_t"] = [r["sph_disorder_t"] for r in runs]
    out["tip_end_t"] = [float(r["t"][r["run_window"][1]]) if r["run_window"][1] > 0 else float("nan") for r in runs]
    out.update(speed_matched(runs, full["runs"], c_R))
    out["c_R"] = c_R
    out["seeds"] = cp.crack.seeds
    out["seeds_full"] = len(full["runs"])
    checks = {}
    for key, tol in (("modulus", TOLERANCES["modulus"]), ("eps_init", TOLERANCES["eps_init"]),
                     ("v_tip_over_cR", TOLERANCES["v_tip"])):
        c, f = out[key], out[f"{key}_full"]
        rel = (c - f) / f if np.isfinite(c) and np.isfinite(f) and f != 0 else float("nan")
        checks[key] = {"relative_difference": rel, "tolerance": tol,
                       "within": bool(np.isfinite(rel) and abs(rel) <= tol)}
    checks["tip"] = {"max_deviation": tip["max_deviation"], "within": tip["within"]}
    out["checks"] = checks
    return out, tip


def run_seeds_kept(cp: CoupledCrackParams, geo: Geometry, seeds, progress: bool = False,
                   say=lambda msg: None) -> dict:
    """The coupled seeds ``seeds`` (indices; the command's seeds and streams), each run to its end, a seed
    that stops (:class:`SeedStopped`) kept with its figures up to the stop.

    ``hybrid demo coupled-crack`` stops at the first seed that ends with exit 3; for a comparison where
    the cracks of some seeds leave the band this keeps them all.  Returns
    ``{k: {"run", "stopped" (the message or None), "wall_s"}}``.
    """
    out = {}
    for k in seeds:
        t0, stop = time.time(), None
        run = CoupledSeedRun(cp, geo, k)
        try:
            r = run.run(progress=progress)
        except SeedStopped as exc:
            r, stop = exc.partial, str(exc)
        finally:
            run.band.close()
        out[k] = {"run": r, "stopped": stop, "wall_s": time.time() - t0}
        say(f"seed {k}: eps_init {r['eps_init']:.5g}, v_tip {r['v_tip']:.4g}, {stop or 'ran through'}")
    return out


def compare_kept(cp: CoupledCrackParams, geo: Geometry, kept: dict, full: dict, mat: dict,
                 strip_full: Strip) -> dict:
    """:func:`compare` of the seeds of :func:`run_seeds_kept` (merged from several processes or not:
    a run whose ``strip`` was dropped for storage gets it back), with their stops and wall times."""
    ks = sorted(kept)
    runs = [kept[k]["run"] for k in ks]
    if "strip" not in runs[0]:
        run = CoupledSeedRun(cp, geo, ks[0])
        runs[0] = {**runs[0], "strip": band_strip(run.band)}
        run.band.close()
    cp_n = replace(cp, crack=replace(cp.crack, seeds=len(ks)))
    out = compare(cp_n, runs, full, mat, strip_full, sum(kept[k]["wall_s"] for k in ks))[0]
    out["stopped"] = {k: kept[k]["stopped"] for k in ks}
    out["wall_s_seeds"] = [kept[k]["wall_s"] for k in ks]
    return out


def prepare(cp: CoupledCrackParams, solid=None, say=lambda msg: None) -> tuple:
    """``(crystal, full strip, Geometry, source of the SPH solid)`` of ``cp``: ``crystal`` the props of
    :func:`hybrid.crack.crystal` of ``solid`` (a file, a dict, :class:`hybrid.solid.SolidParams` or None),
    the one source of the SPH solid, the band's lattice and the full strip's (:func:`hybrid.crack.lattice`),
    which :func:`run_full` runs on."""
    from hybrid.crack import build_strip, crystal, lattice, material

    p = cp.crack
    a0 = material(p)["a"]
    rows(cp, build_strip(p, a0), a0)  # the band's fit, checked before the crystal at kT is computed
    props, source = crystal(p, solid, say)
    strip_full = build_strip(p, lattice(props))
    rows(cp, strip_full, strip_full.a)
    data, eos, source = sph_solid(p, (props, source))
    return props, strip_full, geometry(cp, data, strip_full, eos), source


def run_coupled_crack(cp: CoupledCrackParams, full_md_file: str | None = None, progress: bool = False,
                      say=lambda msg: None, solid=None, resume: dict | None = None, at_boundary=None,
                      prepared: tuple | None = None) -> dict:
    """Every coupled seed, then the full strip (run or read), and the comparison; ``solid`` as
    :func:`prepare`'s (or ``prepared``, its result).

    ``at_boundary`` (:data:`hybrid.core.resumable.Boundary`) is offered the demo's state after every
    sample: ``coupled`` (the final state of every finished coupled seed and the state of the one running,
    :meth:`CoupledSeedRun.get_state`), then ``full`` (:func:`hybrid.crack.run_crack`'s), and the wall
    times so far; ``resume`` continues from it, bit for bit (wall times aside).
    """
    mat, strip_full, geo, source = prepared if prepared is not None else prepare(cp, solid, say)
    full = load_full(full_md_file, cp.crack, strip_full.a) if full_md_file else None
    resume = resume or {}
    begun = dict(resume.get("coupled", {}))
    finals: dict = {}
    t0, wall0 = time.time(), float(resume.get("wall_s", 0.0))
    clock = lambda: wall0 + time.time() - t0
    runs = []
    for k in range(cp.crack.seeds):
        run = CoupledSeedRun(cp, geo, k)
        if str(k) in begun:
            run.set_state(begun[str(k)])
        hook = None
        if at_boundary is not None:
            def hook(capture, step, k=k):
                at_boundary(lambda: {"coupled": {**finals, str(k): capture()}, "wall_s": clock()}, step)
        try:
            runs.append(run.run(progress, hook))
            finals[str(k)] = run.get_state()
        except SeedStopped as exc:
            exc.runs = runs + [exc.partial]
            raise
        finally:
            run.band.close()
        r = runs[-1]
        say(f"coupled seed {k}: eps_init = {r['eps_init']:.4g}, v_tip/c_R = {r['v_tip'] / mat['c_R']:.3g}, "
            f"{r['atoms']} atoms + {r['sph']} SPH particles, ledger {r['ledger_rel']:.2g}")
    wall = clock()
    if full is None:
        say(f"full-MD strip ({len(strip_full.x)} atoms), {cp.crack.seeds} seeds")
        t1, wall0_full = time.time(), float(resume.get("wall_s_full", 0.0))
        hook = None
        if at_boundary is not None:
            def hook(capture, step):
                at_boundary(lambda: {"coupled": dict(finals), "wall_s": wall, "full": capture(),
                                     "wall_s_full": wall0_full + time.time() - t1}, step)
        full = run_full(cp.crack, progress, say, resume.get("full"), hook, wall0_full, mat)
    summary, tip = compare(cp, runs, full, mat, strip_full, wall)
    summary["geometry"] = {"spacing_sigma": geo.band.s, "columns": geo.band.columns, "md_rows": geo.md_rows,
                           "sph_rows": geo.sph_rows, "h_free": geo.h_free, "h_free_full": geo.h_free_full,
                           "strain_scale": geo.ell, "span": geo.span, "span_full": geo.span_full, "track": geo.track}
    return {"runs": runs, "full": full, "summary": summary, "tip": tip, "geometry": geo, "material": mat,
            "strip_full": strip_full, "solid": solid_record(geo, source)}


def solid_record(geo: Geometry, source) -> dict:
    """The SPH solid of the run as recorded in the HDF5 (``solid`` attribute): data, EOS, source."""
    bp = geo.band
    return {"source": source, "data": vars(bp.solid), "eos": bp.eos.todict() if bp.eos is not None else "linear"}


def json_summary(res: dict) -> dict:
    """The --json object: :data:`JSON_KEYS`, a figure that could not be measured as null."""
    num = lambda v: None if isinstance(v, float) and not math.isfinite(v) else v
    return {k: num(res["summary"][k]) for k in JSON_KEYS}


#: Summary keys written as attributes of their own: clock readings, which differ between a run and its resume.
CLOCK_KEYS = ("wall_s", "wall_s_full")


def write(path: str, res: dict, cp: CoupledCrackParams, prov: dict, resumed_from_step: int = 0) -> None:
    import h5py

    with h5py.File(path, "w") as f:
        f.attrs["layout"] = LAYOUT
        for k, v in prov.items():
            f.attrs[k] = v
        f.attrs["params"] = json.dumps(cp.todict())
        f.attrs["summary"] = json.dumps({k: v for k, v in res["summary"].items() if k not in CLOCK_KEYS},
                                        default=float)
        for k in CLOCK_KEYS:
            if k in res["summary"]:
                f.attrs[k] = float(res["summary"][k])
        f.attrs["resumed_from_step"] = int(resumed_from_step)
        if res.get("solid") is not None:
            f.attrs["solid"] = json.dumps(res["solid"], default=float)
        for k, r in enumerate(res["runs"]):
            g = f.create_group(f"seed_{k}")
            for name in ("t", "strain", "stress", "tip_x", "tip_y", "work", "dE", "absorbed", "delta_int", "residual",
                         "sph_min_spacing"):
                g.create_dataset(name, data=r[name])
            g.attrs.update({"eps_init": r["eps_init"], "v_tip": r["v_tip"], "tip0": r["tip0"],
                            "left_midplane": r["left_midplane"], "ledger_rel": r["ledger_rel"],
                            "integrator_rel": r["integrator_rel"]})
            g = f.create_group(f"final_{k}")
            g.create_dataset("atoms_x", data=r["final_x"])
            g.create_dataset("coordination", data=r["final_coord"])
            g.create_dataset("sph_x", data=r["sph_x"])
            g.create_dataset("sph_syy", data=r["sph_syy"])
            for name, data in r.get("frames", {}).items():
                f.create_dataset(f"frames_{k}/{name}", data=data)
        for k, r in enumerate(res["full"]["runs"] if res.get("full") else []):
            g = f.create_group(f"full/seed_{k}")
            for name in ("t", "strain", "stress", "tip_x"):
                g.create_dataset(name, data=r[name])
            g.attrs["eps_init"], g.attrs["v_tip"] = r["eps_init"], r["v_tip"]


def plot(res: dict, png: str) -> None:
    """Last frame of coupled seed 0 (atoms by bond count, SPH by sigma_yy, the band shaded, the tip marked),
    grip stress against strain and tip advance against time beside the full strip's."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r = res["runs"][0]
    lay = r["lay"]
    fig, axs = plt.subplots(3, 1, figsize=(9, 10), gridspec_kw={"height_ratios": [2, 1, 1]})
    ax = axs[0]
    ax.axhspan(lay.y_bottom, lay.y_top, color="0.92", zorder=0, label="atom band")
    xs = r["sph_x"]
    sc2 = ax.scatter(xs[:, 0], xs[:, 1], c=r["sph_syy"], s=12, cmap="coolwarm", marker="s", zorder=1)
    x = r["final_x"]
    sc = ax.scatter(x[:, 0], x[:, 1], c=np.minimum(r["final_coord"], 6), s=1.0, cmap="viridis", vmin=2, vmax=6,
                    zorder=2)
    ax.plot(r["tip_x"][-1], r["tip_y"][-1], "r+", ms=12, mew=2, label="tip", zorder=3)
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8)
    fig.colorbar(sc, ax=ax, label="bonds")
    fig.colorbar(sc2, ax=ax, label="SPH sigma_yy")
    for k, run in enumerate(res["runs"]):
        axs[1].plot(run["strain"], run["stress"], color="C0", label="coupled" if k == 0 else None)
    for k, run in enumerate(res["full"]["runs"]):
        axs[1].plot(run["strain"], run["stress"], color="C1", ls="--", label="full MD" if k == 0 else None)
    axs[1].set_xlabel("grip strain")
    axs[1].set_ylabel("grip stress")
    axs[1].legend()
    tip = res["tip"]
    axs[2].plot(tip["t"], tip["coupled"], label="coupled (mean)")
    axs[2].plot(tip["t"], tip["full"], "--", label="full MD (mean)")
    axs[2].fill_between(tip["t"], tip["full"] - tip["allowance"], tip["full"] + tip["allowance"], color="C1",
                        alpha=0.2, label="allowance")
    axs[2].set_xlabel("t")
    axs[2].set_ylabel("tip advance")
    axs[2].legend()
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def animate(res: dict, path: str) -> str | None:
    """Seed 0's frames and its last one as an animated GIF (matplotlib's FuncAnimation, PillowWriter): atoms by
    bond count, SPH by sigma_yy, the band shaded, the tip marked.  Returns None, or the note why nothing
    was written (no frames, or no Pillow writer)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import animation

    r = res["runs"][0]
    if "frames" not in r:
        return "no animation: seed 0 kept no frames"
    if not animation.writers.is_available("pillow"):
        return "no animation: matplotlib's Pillow writer is not available (pip install pillow)"
    fr = r["frames"]
    last = {"t": r["t"][-1], "tip_x": r["tip_x"][-1], "tip_y": r["tip_y"][-1], "atoms_x": r["final_x"],
            "coordination": r["final_coord"], "sph_x": r["sph_x"], "sph_syy": r["sph_syy"]}
    frames = [{k: fr[k][i] for k in FRAME_KEYS} for i in range(len(fr["t"]))] + [last]
    lay = r["lay"]
    syy = np.concatenate([f["sph_syy"] for f in frames])
    lim = float(np.nanmax(np.abs(syy))) if np.isfinite(syy).any() else 1.0
    fig, ax = plt.subplots(figsize=(9, 6))
    ax.axhspan(lay.y_bottom, lay.y_top, color="0.92", zorder=0)
    f0 = frames[0]
    sph = ax.scatter(f0["sph_x"][:, 0], f0["sph_x"][:, 1], c=f0["sph_syy"], s=12, cmap="coolwarm", marker="s",
                     vmin=-lim, vmax=lim, zorder=1)
    atoms = ax.scatter(f0["atoms_x"][:, 0], f0["atoms_x"][:, 1], c=np.minimum(f0["coordination"], 6), s=1.0,
                       cmap="viridis", vmin=2, vmax=6, zorder=2)
    tip, = ax.plot([f0["tip_x"]], [f0["tip_y"]], "r+", ms=12, mew=2, zorder=3)
    ax.set_aspect("equal")
    fig.colorbar(atoms, ax=ax, label="bonds")
    fig.colorbar(sph, ax=ax, label="SPH sigma_yy")
    title = ax.set_title("")

    def show(i):
        f = frames[i]
        sph.set_offsets(f["sph_x"])
        sph.set_array(f["sph_syy"])
        atoms.set_offsets(f["atoms_x"])
        atoms.set_array(np.minimum(f["coordination"], 6))
        tip.set_data([f["tip_x"]], [f["tip_y"]])
        title.set_text(f"coupled crack, seed 0, t = {f['t']:.0f}")
        return sph, atoms, tip, title

    anim = animation.FuncAnimation(fig, show, frames=len(frames), blit=False)
    try:
        anim.save(path, writer=animation.PillowWriter(fps=4), dpi=80)
    except (OSError, ValueError, RuntimeError) as exc:  # the animation is an extra: never the run's failure
        return f"no animation: {exc}"
    finally:
        plt.close(fig)
    return None


def write_xyz(path: str, res: dict) -> None:
    """Last frame of every coupled seed's MD zone as extxyz frames (ASE), bond count and crack labels as columns."""
    from hybrid.atomsio import write_extxyz

    for k, r in enumerate(res["runs"]):
        strip = r["strip"]
        write_extxyz(path, r["final_x"], strip.box.lengths, strip.box.periodic, append=k > 0,
                     info={"seed": k, "tip_x": r["tip_x"][-1], "tip_y": r["tip_y"][-1]},
                     coordination=r["final_coord"], crack_side=strip.side)
