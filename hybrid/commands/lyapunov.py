r"""``hybrid lyapunov ...``: Lyapunov spectra of small MD and SPH systems, to HDF5 and drawn like Figures 4-5.

``hybrid lyapunov md`` runs one case per ``--state`` (Posch potential, 2D,
periodic box, Newtonian dynamics at the energy of the isokinetic state, or
Gaussian-isokinetic with ``--isokinetic``) on :class:`md.ode.MDODE`;
``hybrid lyapunov sph`` runs one case per ``--case`` and ``--dr`` (the
16-particle ideal gas of :mod:`sph.ode`).  Both go through
:func:`hybrid.core.lyapunov.lyapunov_spectrum`, print the convergence report of
each case, and write every case to one HDF5 file and one PNG (exponent
:math:`\lambda_i` against :math:`i/2f`, all cases on one plot).
``hybrid lyapunov plot`` draws several files on one plot and
``hybrid lyapunov show`` prints the stored reports.

File layout ``hybrid-lyapunov/1`` (h5py, reduced units)::

    /                       attrs: layout, and the provenance of the run: utc, command_line,
                            hybrid, git_revision, python, numpy, numba, h5py, hdf5, lammps, platform;
                            resumed_from_step (the checkpoint's step this invocation went on from;
                            0: it ran from the start)
    /cases/<label>          attrs: the case settings (system = "md" or "sph", label, title, steps,
                            transient, dt, renorm_every, offset, seed, scan_steps; md: n, rho, kT, equil,
                            isokinetic; sph: internal, kinetic, dr, kernel), dim, T, total,
                            total_err, near_zero (1-based indices), gap, E_drift (per particle),
                            seconds, report (the text report); md: kT_mean, kT_err, psi6_mean,
                            msd_final (+ contraction, contraction_err if isokinetic); sph:
                            contraction, contraction_err, total_exact, entropy_drift
        exponents, errors, converged      (2f,)  lambda_i, standard errors, plateau flags
        pair_sums, pair_sum_errors        (f,)   lambda_i + lambda_(2f+1-i)
        t                                 (m,)   end time of each renormalisation interval
        local                             (m, 2f) per-interval exponents ln(R_kk/delta_0)/tau
        running                           (m, 2f) running estimates (cumulative means of local)
        observations                      (m, k) reference-trajectory observables, attr columns
        divergence                        (m,)   interval-mean phase-space divergence (if any)
        offset_scan/                      (with --offset auto) offsets, spectra, deltas; attrs
                                          window, chosen, tol

Checkpoints: every ``--checkpoint-every`` seconds (default 300) and at SIGINT/SIGTERM, at the
end of an orthonormalisation interval, the state of every case begun (companions, time,
local exponents and observations so far, the offset scan's spectra, the SPH system's
neighbour list) goes to ``OUT.ckpt.0``/``.1`` beside ``--out`` (:mod:`hybrid.core.checkpoint`);
the same command continues from it to the same numbers, bit for bit, and removes it once the
output is written.  ``--restart`` starts over; other settings are refused.
"""

from __future__ import annotations

import argparse
import copy
import time
from dataclasses import asdict, dataclass

import numpy as np

from hybrid.commands import add_checkpoint_options, open_checkpoint
from hybrid.core.checks import at_least, in_range, positive, require

LAYOUT = "hybrid-lyapunov/1"

#: Allowed numbers of atoms (the cost grows as N^3: 2f + 1 trajectories of N^2/2 pairs).
N_RANGE = (16, 36)


def _check_label_and_scan(case) -> None:
    """The checks both kinds of case make of ``scan_steps`` and ``label`` (an HDF5 group name)."""
    at_least("scan_steps", case.scan_steps, 1)
    require("label", case.label.isidentifier(), "a name of letters, digits and _", case.label)


@dataclass(frozen=True)
class MDCase:
    """One MD Lyapunov case: system, equilibration and spectrum settings (reduced units)."""

    label: str = "fluid"
    n: int = 16
    rho: float = 1.0
    kT: float = 1.0
    steps: int = 20_000
    transient: int = 2_000
    equil: int = 20_000
    dt: float = 0.005
    renorm_every: int = 10
    offset: float = 1e-7
    seed: int = 1
    isokinetic: bool = False
    scan_steps: int = 1000
    system: str = "md"

    def __post_init__(self):
        in_range("n", self.n, *N_RANGE)
        positive("rho", self.rho)
        positive("kT", self.kT)
        in_range("dt", self.dt, 0, 0.02, low_open=True)
        at_least("equil", self.equil, 20)
        _check_label_and_scan(self)
        self.lyapunov_params()  # validates steps, transient, renorm_every, offset, seed

    def lyapunov_params(self):
        from hybrid.core.lyapunov import LyapunovParams

        return LyapunovParams(dt=self.dt, steps=self.steps, renorm_every=self.renorm_every,
                              transient=self.transient, offset=self.offset, seed=self.seed)

    @property
    def title(self) -> str:
        return (f"{self.label}: N = {self.n}, rho = {self.rho:g}, kT = {self.kT:g}"
                + (" (isokinetic)" if self.isokinetic else ""))

    def todict(self) -> dict:
        return {**asdict(self), "title": self.title}


@dataclass(frozen=True)
class SPHCase:
    """One SPH Lyapunov case of Figure 5 (:func:`sph.ode.paper_gas`) and its spectrum settings."""

    label: str = "e16k1"
    internal: float = 16.0
    kinetic: float = 1.0
    dr: float = 2.5
    kernel: str = "lucy"
    steps: int = 1_000
    transient: int = 100
    dt: float = 0.1
    renorm_every: int = 2
    offset: float = 1e-7
    seed: int = 1
    scan_steps: int = 100
    system: str = "sph"

    def __post_init__(self):
        from hybrid.core.kernels import NAMES

        positive("internal", self.internal)
        positive("kinetic", self.kinetic)
        positive("dr", self.dr)
        require("kernel", str(self.kernel).lower() in NAMES, f"one of {', '.join(NAMES)}", self.kernel)
        in_range("dt", self.dt, 0, 0.2, low_open=True)
        _check_label_and_scan(self)
        self.lyapunov_params()

    lyapunov_params = MDCase.lyapunov_params

    @property
    def title(self) -> str:
        return (f"{self.label}: SPH {self.kernel} dr = {self.dr:g}, "
                f"E_int = {self.internal:g}, K = {self.kinetic:g}")

    def todict(self) -> dict:
        return {**asdict(self), "title": self.title}


#: The paper's two SPH cases: (internal, kinetic) energies.
SPH_CASES = {"e16k1": (16.0, 1.0), "e1k16": (1.0, 16.0)}


@dataclass(frozen=True, eq=False)
class CaseResult:
    """A finished case: settings, spectrum, summary numbers, observation names, optional offset
    scan, and the case's final state (``state``: resuming from it rebuilds this result)."""

    case: MDCase | SPHCase
    spectrum: object
    summary: dict
    columns: tuple
    scan: object = None
    state: dict | None = None

    def plot_case(self) -> dict:
        """What :func:`plot_spectra` needs: the case's fields, title, exponents and errors."""
        return {**self.case.todict(), "exponents": self.spectrum.exponents, "errors": self.spectrum.errors}


def _stage(at_boundary, t0: float, wrap, steps_before: int = 0):
    """A :data:`hybrid.core.resumable.Boundary` for one stage of a case: it offers the case's
    state, ``wrap(stage state)`` plus the seconds spent so far, to ``at_boundary``, at the
    case's step (``steps_before``: those of the stages before)."""
    if at_boundary is None:
        return None

    def hook(capture, step):
        at_boundary(lambda: {**wrap(capture()), "seconds": time.perf_counter() - t0}, steps_before + step)

    return hook


def _spectrum_stage(rhs, y0, case, scan_offsets, progress, resume, at_boundary, t0, extra=dict, **kw):
    """The stages every case shares: the optional offset scan, then the spectrum.

    ``resume`` is the case's state (``scan``: the scan's, ``run``: the spectrum run's);
    ``extra()`` adds the state of the system the stages drive (the SPH neighbour list).
    Returns the case with its chosen offset, the spectrum, the scan and the final state.
    """
    from dataclasses import replace

    from hybrid.core.lyapunov import LyapunovRun, offset_scan

    scan, scan_state, scan_steps = None, {}, 0
    if scan_offsets:
        short = replace(case.lyapunov_params(), steps=max(case.scan_steps // case.renorm_every, 16)
                        * case.renorm_every, transient=0)
        scan = offset_scan(rhs, y0, short, progress=progress, resume=resume.get("scan"),
                           at_boundary=_stage(at_boundary, t0, lambda s: {"scan": s, **extra()}))
        case = replace(case, offset=scan.chosen)
        scan_state = {"scan": {"spectra": scan.spectra}}
        scan_steps = scan.offsets.size * short.steps
    run = LyapunovRun(rhs, y0, case.lyapunov_params(), **kw)
    if "run" in resume:
        run.set_state(resume["run"])
    wrap = lambda s: {**scan_state, "run": s, **extra()}
    run.run(progress, f"lyapunov {case.label}", _stage(at_boundary, t0, wrap, scan_steps))
    final = copy.deepcopy({**wrap(run.get_state()), "seconds": time.perf_counter() - t0})  # no live arrays
    return case, run.spectrum(), scan, final


def run_md_case(case: MDCase, scan_offsets: bool = False, progress: bool = False, resume: dict | None = None,
                at_boundary=None) -> CaseResult:
    """Equilibrate, optionally choose the offset by :func:`offset_scan`, and measure the spectrum.

    ``at_boundary`` (:data:`hybrid.core.resumable.Boundary`) is offered the case's state
    after every interval of the scan and of the spectrum; ``resume`` continues from one
    (the equilibration is deterministic and repeated).
    """
    from hybrid.core.stats import block_average
    from md.ode import MDODE, posch_system

    resume = resume or {}
    t0 = time.perf_counter() - resume.get("seconds", 0.0)
    ode, y0 = posch_system(case.n, case.rho, case.kT, case.seed, case.equil, case.dt)
    if case.isokinetic:
        ode = MDODE(ode.potential, ode.box, ode.m, isokinetic=True)
        ode.unpack(y0)[1][:] *= np.sqrt(case.n * case.kT / ode.energies(y0)[0][0])  # K = N kT (2D)
    q0 = ode.unpack(y0)[0].copy()

    def observe(t, y):
        msd = np.mean(np.sum((ode.unpack(y)[0] - q0) ** 2, axis=1))
        return np.concatenate([ode.observe(t, y), [ode.psi6(y), msd]])

    case, spec, scan, state = _spectrum_stage(ode.rhs, y0, case, scan_offsets, progress, resume, at_boundary, t0,
                                              observe=observe,
                                              divergence=ode.divergence if case.isokinetic else None)
    obs = spec.observations
    kin, pot = obs[:, 0], obs[:, 1]
    e0 = float(np.sum(ode.energies(y0)))
    kt = block_average(kin / (0.5 * ode.dim * ode.n))
    nz, gap = spec.near_zero()
    tot = spec.total()
    summary = {"dim": spec.dim, "T": float(spec.t[-1]), "total": tot.mean, "total_err": tot.err,
               "near_zero": (nz + 1).tolist(), "gap": gap, "kT_mean": kt.mean, "kT_err": kt.err,
               "E_drift": float((kin[-1] + pot[-1] - e0) / case.n), "psi6_mean": float(obs[:, -2].mean()),
               "msd_final": float(obs[-1, -1]), "seconds": state["seconds"],
               "report": spec.report(expected_total=None if case.isokinetic else 0.0)}
    c = spec.contraction()
    if c is not None:
        summary["contraction"], summary["contraction_err"] = c.mean, c.err
    return CaseResult(case, spec, summary, ("K", "U", "Px", "Py", "psi6", "msd"), scan, state)


def run_sph_case(case: SPHCase, scan_offsets: bool = False, progress: bool = False, resume: dict | None = None,
                 at_boundary=None) -> CaseResult:
    """The SPH spectrum of one Figure-5 case, with the exact-sum and entropy checks of :mod:`sph.ode`.

    ``resume``, ``at_boundary``: as for :func:`run_md_case`; the case's state includes the
    state of the system (:meth:`sph.SPHSystem.get_state`: its neighbour list's build position
    and cell order, which the sums depend on in their last bits).
    """
    from sph.ode import divergence, entropies, paper_gas

    resume = resume or {}
    t0 = time.perf_counter() - resume.get("seconds", 0.0)
    system, y0 = paper_gas(case.dr, case.internal, case.kinetic, case.seed, case.kernel)
    s0 = entropies(system, y0)  # on the fresh system, before any stage: the same on resume
    if "system" in resume:
        system.set_state(resume["system"])

    def observe(t, y):
        tot = system.totals(y)
        return np.concatenate([[tot["kinetic"], tot["internal"]], tot["momentum"],
                               [np.abs(entropies(system, y) / s0 - 1).max()]])

    case, spec, scan, state = _spectrum_stage(system.rhs, y0, case, scan_offsets, progress, resume, at_boundary,
                                              t0, extra=lambda: {"system": system.get_state()},
                                              observe=observe, divergence=lambda t, y: divergence(system, y))
    obs = spec.observations
    nz, gap = spec.near_zero()
    tot, c = spec.total(), spec.contraction()
    summary = {"dim": spec.dim, "T": float(spec.t[-1]), "total": tot.mean, "total_err": tot.err,
               "contraction": c.mean, "contraction_err": c.err,
               "near_zero": (nz + 1).tolist(), "gap": gap,
               "E_drift": float((obs[-1, 0] + obs[-1, 1] - case.internal - case.kinetic) / 16),
               "entropy_drift": float(obs[:, -1].max()), "seconds": state["seconds"],
               "report": spec.report(),
               # the exact sum over the measured span: sum_i ln(rho_i(end)/rho_i(start)) / T
               "total_exact": float(np.log(system.fields(spec.y_final).rho / system.fields(spec.y_start).rho)
                                    .sum() / spec.t[-1])}
    return CaseResult(case, spec, summary, ("K", "E_internal", "Px", "Py", "max_rel_entropy_change"), scan, state)


def format_case(res: CaseResult) -> str:
    """The printed block for one case: system line, spectrum report, checks."""
    c, s = res.case, res.summary
    lines = [f"== {c.title}, seed {c.seed}, {s['seconds']:.0f} s"]
    if res.scan is not None:
        lines.append(res.scan.report())
    lines.append(s["report"])
    if c.system == "md":
        drift = "" if c.isokinetic else f"; energy drift {s['E_drift']:+.2e} per atom"
        lines.append(f"{'Gaussian isokinetic' if c.isokinetic else 'Newtonian'}: <kT> = {s['kT_mean']:.4f} "
                     f"+/- {s['kT_err']:.4f}{drift}; psi6 = {s['psi6_mean']:.3f}; "
                     f"final mean-square displacement {s['msd_final']:.4f}")
    else:
        exact = f" (exact sum_i ln(rho_i(T)/rho_i(0))/T = {s['total_exact']:+.6f})"
        lines.append(f"sum of exponents {s['total']:+.6f} vs time-averaged divergence {s['contraction']:+.6f}"
                     f"{exact}; energy drift {s['E_drift']:+.2e} per particle; max relative change of "
                     f"the entropies e_i/rho_i {s['entropy_drift']:.1e}")
    return "\n".join(lines)


def write_h5(path: str, results: list[CaseResult], command_line: str | None = None,
             resumed_from: int = 0) -> None:
    """Write every case to ``path`` (layout in the module docstring)."""
    import h5py

    from hybrid.provenance import provenance

    with h5py.File(path, "w") as f:
        f.attrs["layout"] = LAYOUT
        for k, v in provenance(command_line).items():
            f.attrs[k] = v
        f.attrs["resumed_from_step"] = resumed_from
        for res in results:
            g = f.create_group(f"cases/{res.case.label}")
            for k, v in {**res.case.todict(), **res.summary}.items():
                g.attrs[k] = v
            s = res.spectrum
            sums, errs = s.pair_sums()
            for name, data in [("exponents", s.exponents), ("errors", s.errors), ("converged", s.converged),
                               ("pair_sums", sums), ("pair_sum_errors", errs), ("t", s.t),
                               ("local", s.local), ("running", s.running)]:
                g.create_dataset(name, data=data, compression="gzip" if np.ndim(data) == 2 else None)
            obs = g.create_dataset("observations", data=s.observations, compression="gzip")
            obs.attrs["columns"] = list(res.columns)
            if s.divergence is not None:
                g.create_dataset("divergence", data=s.divergence)
            if res.scan is not None:
                h = g.create_group("offset_scan")
                for name in ("offsets", "spectra", "deltas"):
                    h.create_dataset(name, data=getattr(res.scan, name))
                h.attrs["window"], h.attrs["chosen"], h.attrs["tol"] = res.scan.window, res.scan.chosen, res.scan.tol


def read_cases(path: str) -> list[dict]:
    """Cases of a ``hybrid-lyapunov/1`` file: dicts of attrs plus exponents, errors, pair sums."""
    import h5py

    from hybrid.commands import check_hdf5_input

    check_hdf5_input(path, "file")
    out = []
    with h5py.File(path, "r") as f:
        if f.attrs.get("layout") != LAYOUT:
            raise ValueError(f"file: {path} is not a {LAYOUT} file")
        if "cases" not in f or not len(f["cases"]):
            raise ValueError(f"file: {path} holds no cases (a damaged {LAYOUT} file)")
        for label, g in f["cases"].items():
            missing = [k for k in ("exponents", "errors", "pair_sums", "pair_sum_errors") if k not in g]
            missing += [k for k in ("title", "report") if k not in g.attrs]
            if missing:
                raise ValueError(f"file: {path}: case {label} lacks {', '.join(missing)} (a damaged {LAYOUT} file)")
            d = {k: (v.item() if hasattr(v, "item") and np.ndim(v) == 0 else v) for k, v in g.attrs.items()}
            for name in ("exponents", "errors", "pair_sums", "pair_sum_errors"):
                d[name] = g[name][()]
            d["source"] = path
            out.append(d)
    return out


def plot_spectra(cases: list[dict], png: str, title: str | None = None, normalise: bool = False) -> None:
    """Figures 4-5 style: lambda_i against i/(2f), one marker per case, error bars, all on one plot.

    With ``normalise`` the exponents are divided by each case's lambda_1, to
    compare the shapes of spectra whose scales differ (MD and SPH).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    markers = ["o", "x", "s", "+", "^", "d"]
    for k, c in enumerate(cases):
        lam, err = np.asarray(c["exponents"]), np.asarray(c["errors"])
        scale = lam[0] if normalise else 1.0
        x = np.arange(1, lam.size + 1) / lam.size
        m = markers[k % len(markers)]
        ax.errorbar(x, lam / scale, yerr=err / scale, fmt=m, ms=4, mfc="none" if m in "osd^" else None,
                    lw=0.6, capsize=0, label=c["title"])
    ax.axhline(0.0, color="0.6", lw=0.5)
    ax.set_xlabel(r"$i/2f$")
    ax.set_ylabel(r"$\lambda_i/\lambda_1$" if normalise else r"Lyapunov exponent $\lambda_i$ (reduced units)")
    ax.set_xlim(0, 1)
    ax.set_title(title or "Lyapunov spectra")
    ax.legend(fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(png, dpi=130)
    plt.close(fig)


def _add_common(p, steps: int, transient: int, dt: float, renorm: int, scan_steps: int) -> None:
    p.add_argument("--steps", type=int, default=steps, help=f"measured RK4 steps (default {steps})")
    p.add_argument("--transient", type=int, default=transient,
                   help=f"steps before measuring, for the frame to align (default {transient})")
    p.add_argument("--dt", type=float, default=dt, help=f"RK4 time step (default {dt:g})")
    p.add_argument("--renorm-every", type=int, default=renorm,
                   help=f"steps between Gram-Schmidt orthonormalisations (default {renorm})")
    p.add_argument("--offset", default="1e-7",
                   help="satellite offset length, or 'auto' to choose it by an offset scan (default 1e-7)")
    p.add_argument("--scan-steps", type=int, default=scan_steps,
                   help=f"steps of each of the 13 runs of the offset scan (default {scan_steps})")
    p.add_argument("--seed", type=int, default=1, help="seed of the initial velocities and frame (default 1)")
    p.add_argument("--out", required=True, help="HDF5 output file (spectrum.h5)")
    p.add_argument("--png", default=None, help="figure (default: OUT with .png)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_checkpoint_options(p)


def register(sub) -> None:
    from md.ode import STATES

    lya = sub.add_parser("lyapunov", help="Lyapunov spectra of small MD and SPH systems (paper section 8)")
    lsub = lya.add_subparsers(dest="lyapunov_command", metavar="SYSTEM", required=True)

    md = lsub.add_parser("md", help="2D Posch-potential atoms in a periodic box (Figure 4)")
    md.add_argument("--state", nargs="+", default=["fluid"], choices=sorted(STATES),
                    help="named state(s), one case each: " + "; ".join(
                        f"{k}: rho = {v['rho']:g}, kT = {v['kT']:g}" for k, v in STATES.items())
                    + " (default fluid)")
    md.add_argument("--n", type=int, default=16, help=f"atoms, {N_RANGE[0]}..{N_RANGE[1]} (default 16)")
    md.add_argument("--rho", type=float, default=None, help="number density (overrides the state's)")
    md.add_argument("--kT", type=float, default=None, help="temperature (overrides the state's)")
    md.add_argument("--equil", type=int, default=20_000,
                    help="isokinetic equilibration steps; U is averaged over the second half (default 20000)")
    md.add_argument("--isokinetic", action="store_true",
                    help="Gaussian isokinetic dynamics (K = N kT) instead of Newtonian")
    _add_common(md, 20_000, 2_000, 0.005, 10, MDCase.scan_steps)
    md.set_defaults(handler=md_command)

    sph = lsub.add_parser("sph", help="16-particle periodic SPH ideal gas, Lucy weight function (Figure 5)")
    sph.add_argument("--case", nargs="+", default=sorted(SPH_CASES), choices=sorted(SPH_CASES),
                     help="initial internal/kinetic energies: e16k1 = 16/1, e1k16 = 1/16 (default both)")
    sph.add_argument("--dr", type=float, nargs="+", default=[2.5],
                     help="weight-function range(s), one case each (default 2.5)")
    sph.add_argument("--kernel", default="lucy", help="weight function: lucy, monaghan or cusp (default lucy)")
    _add_common(sph, 1_000, 100, 0.1, 2, SPHCase.scan_steps)
    sph.set_defaults(handler=sph_command)

    plot = lsub.add_parser("plot", help="draw the spectra of one or more files on one plot")
    plot.add_argument("files", nargs="+")
    plot.add_argument("--png", required=True)
    plot.add_argument("--title", default=None)
    plot.add_argument("--normalise", action="store_true", help="plot lambda_i / lambda_1 (compare shapes)")
    plot.set_defaults(handler=plot_command)

    show = lsub.add_parser("show", help="print the stored reports of a file")
    show.add_argument("file")
    show.set_defaults(handler=show_command)


def _offset(args) -> tuple[float, bool]:
    if args.offset == "auto":
        return 1e-7, True
    try:
        return float(args.offset), False
    except ValueError:
        raise ValueError(f"offset: must be a length > 0 or 'auto', got {args.offset!r}") from None


def _png(args) -> str:
    return args.png or (args.out.rsplit(".", 1)[0] + ".png")


def _check_outputs(args) -> None:
    """Before any case runs: both output files can be written (they are written at the end)."""
    from hybrid.commands import check_output

    check_output(args.out, "--out")
    check_output(_png(args), "--png")


def _finish(args, results: list[CaseResult], resumed_from: int = 0) -> int:
    write_h5(args.out, results, resumed_from=resumed_from)
    png = _png(args)
    plot_spectra([r.plot_case() for r in results], png)
    print(f"wrote {args.out} and {png}")
    return 0


def _run(args, kind: str, cases: list, scan_offsets: bool) -> int:
    """Run the cases under the checkpoint of ``--out`` (module docstring), then write the output."""
    from hybrid import __version__
    from hybrid.core.resumable import saver

    _check_outputs(args)
    params = {"cases": {c.label: c.todict() for c in cases}, "offset_auto": scan_offsets, "version": __version__}
    ckpt, state = open_checkpoint(args, args.out, kind, params)
    with ckpt.guard():
        results = run_cases(cases, scan_offsets, not args.quiet, resume=state, at_boundary=saver(ckpt))
    rc = _finish(args, results, 0 if state is None else ckpt.step)
    ckpt.discard()
    return rc


def run_cases(cases: list, scan_offsets: bool, progress: bool, resume: dict | None = None, at_boundary=None,
              say=lambda text: print(text, flush=True)) -> list[CaseResult]:
    """Run the cases in order, printing each one's block (:func:`format_case`) as it ends.

    The state offered to ``at_boundary`` (:data:`hybrid.core.resumable.Boundary`) is
    ``{"cases": {"0": ..., "1": ...}}``: the final state of every finished case and the
    state of the one running; ``resume`` continues from it (finished cases are rebuilt
    from their final states without running again).
    """
    begun = dict((resume or {}).get("cases", {}))
    results: list[CaseResult] = []
    for k, case in enumerate(cases):
        hook = None
        if at_boundary is not None:
            def hook(capture, step, k=k):
                at_boundary(lambda: {"cases": {**{str(j): r.state for j, r in enumerate(results)},
                                               str(k): capture()}}, step)
        runner = run_md_case if case.system == "md" else run_sph_case
        results.append(runner(case, scan_offsets, progress, begun.get(str(k)), hook))
        say(format_case(results[-1]))
    return results


def md_command(args: argparse.Namespace) -> int:
    from md.ode import STATES

    if (args.rho is not None or args.kT is not None) and len(args.state) > 1:
        raise ValueError("state: --rho/--kT override a single --state, got "
                         f"{len(args.state)} states")
    offset, auto = _offset(args)
    cases = [MDCase(label=state, n=args.n, rho=STATES[state]["rho"] if args.rho is None else args.rho,
                    kT=STATES[state]["kT"] if args.kT is None else args.kT, steps=args.steps,
                    transient=args.transient, equil=args.equil, dt=args.dt, renorm_every=args.renorm_every,
                    offset=offset, seed=args.seed, isokinetic=args.isokinetic, scan_steps=args.scan_steps)
             for state in args.state]
    return _run(args, "lyapunov-md", cases, auto)


def sph_command(args: argparse.Namespace) -> int:
    offset, auto = _offset(args)
    cases = [SPHCase(label=f"{name}_dr{dr:g}".replace(".", "p"), internal=SPH_CASES[name][0],
                     kinetic=SPH_CASES[name][1], dr=dr, kernel=args.kernel, steps=args.steps,
                     transient=args.transient, dt=args.dt, renorm_every=args.renorm_every, offset=offset,
                     seed=args.seed, scan_steps=args.scan_steps) for name in args.case for dr in args.dr]
    return _run(args, "lyapunov-sph", cases, auto)


def plot_command(args: argparse.Namespace) -> int:
    from hybrid.commands import check_output

    cases = [c for path in args.files for c in read_cases(path)]
    check_output(args.png, "--png")
    plot_spectra(cases, args.png, args.title, args.normalise)
    print(f"wrote {args.png} ({len(cases)} cases)")
    return 0


def show_command(args: argparse.Namespace) -> int:
    for c in read_cases(args.file):
        print(f"== {c['title']}")
        print(c["report"])
    return 0
