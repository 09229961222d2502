r"""The solid handshake end to end: ``hybrid demo wave-transmission`` and ``hybrid demo solid-patch``.

The crystal is the Holian-LJ (or truncated LJ) triangular crystal at kT = 0 (lattice sums,
:func:`coupling.solid_band.cold_solid`); the SPH solid is calibrated to it
(:mod:`coupling.solid_band`).  Lengths in sigma unless said; the SPH spacing ``s`` is
``spacing`` lattice constants.

* wave transmission (:mod:`coupling.waves`): R, T, A (and the band's remainder B) of packets at
  normal incidence, longitudinal and transverse, MD -> SPH and SPH -> MD, for wavelengths given in
  SPH spacings.  A row is ``carried`` when the packet passed the band before reaching an end; the
  SPH carries no wave above its largest frequency (crystal wavelengths below about 6 s at
  dr = 2 s), so SPH -> MD has no packet there (NaN).
* patch tests (:mod:`coupling.patch`) at kT = 0: net and largest forces of the uniformly strained
  band, the stress profile of its static equilibrium, its drift when held, and the ledger of the
  driven ramp; at kT > 0 (the crystal's data from ``hybrid solid props``): the time averages of
  :func:`coupling.patch.thermal_average` after a relaxation at kT (:func:`thermal_patch_suite`).

File layout ``hybrid-handshake/1`` (HDF5)::

    /        attrs: layout, kind ('waves' or 'patch'), params (JSON of BandParams), summary (JSON),
             provenance
    /waves   wavelength, R, T, A, B, incident, time (rows), polarization, direction (strings), carried
    /profile md_y, md, sph_y, sph per mode (patch, kT = 0)
    /series  time, md, sph, shift per mode (patch, kT > 0: the sampled atoms' and SPH's stress, the
             pure MD's mean displacement)
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np

LAYOUT = "hybrid-handshake/1"
#: Wavelengths of the default table, in SPH spacings.
WAVELENGTHS = (2, 4, 8, 16, 32)
QUICK_WAVELENGTHS = (2, 4)


def crystal(potential: str = "holian-lj", kT: float = 0.0, solid=None):
    """The SPH solid's data of the crystal of ``potential`` at ``kT``: ``(SolidData, eos)``.

    At kT = 0 from lattice sums (:func:`coupling.solid_band.cold_solid`, ``eos`` None: the band's linear
    law); at kT > 0 from ``solid``, a ``hybrid solid props`` file at that kT (zero-pressure density,
    isothermal constants, Mie-Grueneisen EOS; :func:`hybrid.solid.load`) or the dict of
    :func:`hybrid.solid.compute_props`.  The one source of the SPH solid for the handshake's demos and
    the coupled crack."""
    from coupling.solid_band import SolidData, cold_solid
    from md.potentials import make_potential

    if not (kT >= 0 and math.isfinite(kT)):
        raise ValueError(f"kT: must be >= 0, got {kT}")
    if solid is None:
        if kT > 0:
            raise ValueError(f"solid: kT = {kT:g} needs the crystal's data at that kT, a file of "
                             f"'hybrid solid props --potential {potential} --kT {kT:g} --out FILE.h5'")
        return cold_solid(make_potential(potential)), None
    from pathlib import Path

    from hybrid.solid import load, read

    if isinstance(solid, dict):
        res, name = solid, "the props given"
        eos, mod = solid["eos"], solid
    else:
        if not Path(solid).is_file():
            raise ValueError(f"solid: {solid} does not exist (write it with 'hybrid solid props --kT {kT:g} --out')")
        res, name = read(solid)["result"], str(solid)
        eos, mod = load(solid)
    if res["potential"] != potential or not math.isclose(res["kT"], kT, rel_tol=1e-9, abs_tol=1e-12):
        raise ValueError(f"solid: {name} holds {res['potential']} at kT = {res['kT']:g}, the run asks for "
                         f"{potential} at kT = {kT:g}")
    data = SolidData(mod["rho"], math.sqrt(2.0 / (math.sqrt(3.0) * mod["rho"])), mod["C11"], mod["C12"], mod["C66"])
    return data, (eos if kT > 0 else None)


def band_atoms(engine: str, style: str = "lepton"):
    """The band's engine for its atoms (:class:`coupling.solid_band.SolidBand`'s ``atoms``) of ``--engine``:
    :class:`coupling.solid_band.NativeAtoms`, or LAMMPS (:class:`hybrid.lammps.band.LammpsBand`) with
    ``pair_style`` ``style``, ``lepton`` (exact) by default: the kT = 0 handshake's packets of amplitude 1e-4
    would drown in a table's force error (4e-4 eps/sigma beyond r = sigma for Holian-LJ, :mod:`hybrid.lammps.md`),
    and a table's energy is not its force's integral, so the band's ledger would not close as the native one
    does (``coupled-crack --quick --kT 0 --max-strain 0.002``: ``delta_int`` -7.6e-3 of a work of 0.93 with
    the table, 1.57e-5 with lepton and natively)."""
    if engine == "native":
        from coupling.solid_band import NativeAtoms

        return NativeAtoms
    from hybrid.lammps.band import LammpsBand

    return LammpsBand(style)


def band_params(potential: str = "holian-lj", spacing: int = 4, kT: float = 0.0, solid=None, **options):
    """:class:`coupling.solid_band.BandParams` of the crystal of ``potential`` at ``kT`` (:func:`crystal`)."""
    from coupling.solid_band import BandParams
    from md.potentials import make_potential

    data, eos = crystal(potential, kT, solid)
    return BandParams(make_potential(potential), data, eos=eos, kT=kT, spacing=spacing, **options)


def wave_table(p, wavelengths_s, progress: bool = False, atoms=None) -> dict:
    """The transmission table (module docstring) as lists, the ``--json`` object's keys first; ``atoms``
    the band's engine for its atoms (None: native; :func:`band_atoms`)."""
    from hybrid.core.progress import progress_bar
    from coupling.solid_band import NativeAtoms
    from coupling.waves import DIRECTIONS, POLARIZATIONS, transmission

    runs = [(lam, pol, d) for lam in wavelengths_s for pol in POLARIZATIONS for d in DIRECTIONS]
    bar = progress_bar(len(runs), "wave packets", "packet", leave=False) if progress else None
    rows = []
    for lam, pol, d in runs:
        rows.append(transmission(p, lam * p.s, pol, d, atoms=atoms or NativeAtoms))
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    out = {"lambda": [float(lam * p.s) for lam in wavelengths_s], "lambda_over_s": [float(x) for x in wavelengths_s]}
    for key in ("R", "T", "A", "B"):
        for pol in POLARIZATIONS:
            for d in DIRECTIONS:
                name = f"{key}_{pol}" + ("" if d == "md_to_sph" else "_sph_to_md")
                out[name] = [_num(getattr(r, key)) for r in rows if r.polarization == pol and r.direction == d]
    for pol in POLARIZATIONS:
        for d in DIRECTIONS:
            name = f"carried_{pol}" + ("" if d == "md_to_sph" else "_sph_to_md")
            out[name] = [bool(r.carried) for r in rows if r.polarization == pol and r.direction == d]
    out.update(spacing_sph=float(p.s), lattice=float(p.solid.a), dr=float(p.dr * p.s), substeps=p.substeps,
               dt=p.dt, direction="R, T keys: MD -> SPH; *_sph_to_md: SPH -> MD")
    out["goals"] = goals(out)
    out["_rows"] = [r.todict() for r in rows]
    return out


def _num(x) -> float | None:
    return None if x is None or not np.isfinite(x) else float(x)


def goals(tab: dict) -> dict:
    """The issue's goals on the table: for lambda >= 8 s, R < 2% and T >= 97%; R < 20% at every
    lambda; R + T + A + B = 1 to 1e-3 (rows with a packet)."""
    lam = np.array(tab["lambda_over_s"])
    ok_long, ok_all, worst_sum, any_long = True, True, 0.0, False
    for pol in ("longitudinal", "transverse"):
        for suffix in ("", "_sph_to_md"):
            R = np.array([np.nan if v is None else v for v in tab[f"R_{pol}{suffix}"]], float)
            T = np.array([np.nan if v is None else v for v in tab[f"T_{pol}{suffix}"]], float)
            A = np.array([np.nan if v is None else v for v in tab[f"A_{pol}{suffix}"]], float)
            B = np.array([np.nan if v is None else v for v in tab[f"B_{pol}{suffix}"]], float)
            have = np.isfinite(R)
            long = have & (lam >= 8)
            any_long |= bool(long.any())
            ok_long &= bool(np.all(R[long] < 0.02) and np.all(T[long] >= 0.97))
            ok_all &= bool(np.all(R[have] < 0.2))
            if have.any():
                worst_sum = max(worst_sum, float(np.max(np.abs(R + T + A + B - 1.0)[have])))
    return {"long_waves": ok_long if any_long else None, "all_R_below_20pc": ok_all, "max_energy_error": worst_sum}


def write(path: str, kind: str, p, summary: dict, prov: dict, arrays: dict | None = None) -> None:
    """HDF5 layout ``hybrid-handshake/1`` (module docstring)."""
    import h5py

    with h5py.File(path, "w") as f:
        f.attrs["layout"] = LAYOUT
        f.attrs["kind"] = kind
        f.attrs["params"] = json.dumps(p.todict(), default=float)
        f.attrs["summary"] = json.dumps({k: v for k, v in summary.items() if not k.startswith("_")}, default=float)
        for k, v in prov.items():
            f.attrs[k] = v
        if kind == "waves":
            rows = summary["_rows"]
            g = f.create_group("waves")
            for key in ("wavelength", "R", "T", "A", "B", "incident", "time"):
                g.create_dataset(key, data=np.array([r[key] for r in rows], float))
            g.create_dataset("carried", data=np.array([r["carried"] for r in rows], bool))
            for key in ("polarization", "direction"):
                g.create_dataset(key, data=np.array([r[key] for r in rows], dtype=h5py.string_dtype()))
        for name, data in (arrays or {}).items():
            f.create_dataset(name, data=np.asarray(data))


def plot_waves(tab: dict, png: str) -> None:
    """R(lambda), T(lambda) and A(lambda) for both polarizations and directions, goals marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lam = np.array(tab["lambda_over_s"])
    fig, axs = plt.subplots(1, 3, figsize=(13, 4))
    styles = {("longitudinal", ""): ("C0", "-o"), ("transverse", ""): ("C1", "-s"),
              ("longitudinal", "_sph_to_md"): ("C0", "--o"), ("transverse", "_sph_to_md"): ("C1", "--s")}
    for (pol, suf), (col, st) in styles.items():
        label = f"{pol[:5]}. {'MD->SPH' if not suf else 'SPH->MD'}"
        for ax, key in zip(axs, ("R", "T", "A")):
            y = np.array([np.nan if v is None else v for v in tab[f"{key}_{pol}{suf}"]], float)
            ax.plot(lam, y, st, color=col, mfc="none" if suf else col, label=label)
    axs[0].axhline(0.02, color="k", ls=":", lw=1)
    axs[0].axhline(0.2, color="k", ls="--", lw=1)
    axs[0].set_yscale("log")
    axs[1].axhline(0.97, color="k", ls=":", lw=1)
    axs[2].set_yscale("log")
    for ax, name in zip(axs, ("reflected R", "transmitted T", "absorbed A")):
        ax.set_xscale("log", base=2)
        ax.axvline(8, color="0.7", lw=1)
        ax.set_xlabel("wavelength / SPH spacing")
        ax.set_title(name)
    axs[0].legend(fontsize=8)
    fig.suptitle(f"solid handshake, s = {tab['spacing_sph']:.3g} sigma = {tab['spacing_sph'] / tab['lattice']:.0f} a, "
                 f"dr = {tab['dr'] / tab['spacing_sph']:.2g} s; dotted: goals (R < 2%, T >= 97% for lambda >= 8 s; "
                 f"R < 20%)", fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def patch_suite(p, strain: float = 1e-4, small_strain: float = 1e-7, relax_steps: int = 3000,
                transits: float = 100.0, ramp_transits: float = 10.0, progress=None, atoms=None) -> dict:
    """The kT = 0 patch tests of :mod:`coupling.patch` for uniaxial strain and shear, on ``p``'s
    material and numerics with a compact geometry (6 free SPH rows a side, the pure MD just wide
    enough to keep the coupling zones apart).  The ramp goes to ten times ``strain`` over
    ``ramp_transits`` and holds two.  ``atoms``: the bands' engine (:func:`band_atoms`; None: native)."""
    from coupling.patch import hold, patch_forces, ramp, relax, stress_profile, strain_tensor
    from coupling.solid_band import NativeAtoms, SolidBand

    atoms = atoms or NativeAtoms

    p = replace(p, md_rows=max(p.md_rows, 2 * p.ghost_rows + int(math.ceil(p.dr))), sph_rows=6)
    out = {"strain": strain, "small_strain": small_strain, "transits": transits, "modes": {}}
    say = progress or (lambda m: None)
    for mode in ("uniaxial", "shear"):
        r = {}
        for eps, key in ((small_strain, "forces_small"), (strain, "forces")):
            fb = SolidBand(p, strain=strain_tensor(mode, eps), atoms=atoms)
            f = patch_forces(fb, mode, eps)
            fb.close()
            comp = 1 if mode == "uniaxial" else 0
            r[key] = {"net": f["net"][comp], "coupling": float(np.max(np.abs(f["coupling"]))),
                      "max_particle": f["max_particle"]}
        say(f"{mode}: forces done")
        b = SolidBand(p, strain=strain_tensor(mode, strain), atoms=atoms)
        relax(b, relax_steps)
        prof = stress_profile(b, mode)
        r["profile"] = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in prof.items()}
        say(f"{mode}: relaxed; stress within {max(prof['md_deviation'], prof['sph_deviation']):.2%}")
        h = hold(b, transits)
        scale = abs(strain) * 0.5 * b.lay.ly
        r["hold"] = {**h, "drift_over_strain_displacement": h["drift"] / scale}
        say(f"{mode}: held {transits:g} transits; drift {h['drift']:.2g}")
        b.close()
        rb = SolidBand(p, atoms=atoms)
        c = p.solid.c_l if mode == "uniaxial" else p.solid.c_t
        tr = rb.lay.ly / c
        rr = ramp(rb, mode, 10 * strain, ramp_transits * tr, 2 * tr)
        rb.close()
        r["ramp"] = {**rr, "residual_over_work": rr["residual"] / rr["work"],
                     "delta_int_over_work": rr["delta_int"] / rr["work"], "work_over_strain_energy":
                     rr["work"] / rr["strain_energy"]}
        say(f"{mode}: ramp ledger residual {rr['residual'] / rr['work']:.2g} of the work (the integrators' row "
            f"{rr['delta_int'] / rr['work']:.2g})")
        out["modes"][mode] = r
    return out


def thermal_patch_suite(p, strain: float = 1e-2, relax_steps: int = 1000, transits: float = 100.0,
                        md_rows: int = 16, every: int = 5, progress=None, atoms=None,
                        modes=("uniaxial", "shear")) -> dict:
    """The patch tests at ``p.kT`` > 0 (:func:`coupling.patch.thermal_average`) for uniaxial strain and shear
    (``modes``): each band built under ``strain``, relaxed at kT for ``relax_steps`` SPH steps
    (:func:`coupling.patch.relax`) and then left to the handshake's own bath for ``transits`` sound transit
    times (:math:`L_y/c_l`), the averages sampled every ``every`` steps.  Geometry: 6 free SPH rows a side,
    ``md_rows`` pure-MD rows (the pure MD's stress is the atoms' side of the comparison).  ``atoms``: as
    :func:`patch_suite`'s.  A band whose SPH solid leaves its equation of state stops with
    :class:`md.simulation.SimulationUnstable` (exit 3), naming the mode, step and what to change."""
    from coupling.patch import relax, strain_tensor, thermal_average
    from coupling.solid_band import NativeAtoms, SolidBand
    from md.simulation import SimulationUnstable
    from sph.eos import UnphysicalState

    atoms = atoms or NativeAtoms

    p = replace(p, md_rows=max(p.md_rows, md_rows), sph_rows=6)
    out = {"kT": p.kT, "strain": strain, "law": p.law, "transits": transits, "relax_steps": relax_steps, "modes": {}}
    say = progress or (lambda m: None)
    for mode in modes:
        b = SolidBand(p, strain=strain_tensor(mode, strain), atoms=atoms)
        steps = int(math.ceil(transits * b.lay.ly / p.solid.c_l / (p.dt * p.substeps)))
        try:
            relax(b, relax_steps)
            r = thermal_average(b, mode, strain, steps, every)
            r["ledger"] = b.ledger()
        except UnphysicalState as exc:
            raise SimulationUnstable(
                f"solid-patch {mode} at kT = {p.kT:g}, strain {strain:g}: SPH step {b.steps} (t = {b.t:.4g}): the SPH "
                f"solid left its equation of state ({exc}); lower --strain"
                + ("" if p.law == "cauchy-born" else " or use --law cauchy-born (the Jaumann law books shear work "
                   "as heat)")) from None
        finally:
            b.close()
        out["modes"][mode] = r
        say(f"{mode}: {r['time']:.0f} time units; atoms' - SPH's stress = ({r['stress_difference']['mean']:+.2%} +/- "
            f"{r['stress_difference']['err']:.2%}) sigma; net force {r['net']['mean']:+.1e} +/- {r['net']['err']:.1e}")
    return out


#: The variants of the README's comparison: BandParams options against the defaults.
VARIANTS = {"no damping": {"damping": 0.0}, "fine scale only": {"filter_rows": 0}, "default": {},
            "damping 2": {"damping": 2.0}}
#: Its packets, MD -> SPH: (wavelength in SPH spacings, polarization).
VARIANT_PACKETS = ((2, "longitudinal"), (4, "longitudinal"), (8, "longitudinal"), (8, "transverse"))


def alternatives(p=None) -> dict:
    """R and T of :data:`VARIANT_PACKETS` for each of :data:`VARIANTS` (about 6 min)."""
    from coupling.waves import transmission

    p = band_params() if p is None else p
    out = {}
    for name, options in VARIANTS.items():
        q = replace(p, **options)
        out[name] = {f"{lam}_{pol}": transmission(q, lam * q.s, pol, "md_to_sph").todict()
                     for lam, pol in VARIANT_PACKETS}
    return out
