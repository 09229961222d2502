r"""``hybrid lyapunov ...``: Lyapunov spectra of small MD systems, written to HDF5 and drawn like Figure 4.

``hybrid lyapunov md`` runs one case per ``--state`` (Posch potential, 2D,
periodic box, Newtonian dynamics at the energy of the isokinetic state, or
Gaussian-isokinetic with ``--isokinetic``) through
:func:`hybrid.core.lyapunov.lyapunov_spectrum` on :class:`md.ode.MDODE`, prints
the convergence report of each, and writes every case to one HDF5 file and
one PNG (exponent :math:`\lambda_i` against :math:`i/2f`, all cases on one
plot).  ``hybrid lyapunov plot`` draws several files on one plot and
``hybrid lyapunov show`` prints a stored report.

File layout ``hybrid-lyapunov/1`` (h5py, reduced units)::

    /                       attrs: layout, and the provenance of the run: utc, command_line,
                            hybrid, git_revision, python, numpy, numba, h5py, hdf5, lammps, platform
    /cases/<label>          attrs: the case (system, label, n, rho, kT, steps, transient, equil,
                            dt, renorm_every, offset, seed, isokinetic), dim, T, total, total_err,
                            contraction, contraction_err (isokinetic only), near_zero (1-based
                            indices), gap, kT_mean, kT_err, E_drift (per atom), psi6_mean,
                            msd_final, seconds, report (the text report)
        exponents, errors, converged      (2f,)  lambda_i, standard errors, plateau flags
        pair_sums, pair_sum_errors        (f,)   lambda_i + lambda_(2f+1-i)
        t                                 (m,)   end time of each renormalisation interval
        local                             (m, 2f) per-interval exponents ln(R_kk/delta_0)/tau
        running                           (m, 2f) running estimates (cumulative means of local)
        observations                      (m, k) reference-trajectory observables, attr columns
        divergence                        (m,)   interval-mean phase-space divergence (isokinetic)
        offset_scan/                      (with --offset auto) offsets, spectra, deltas; attrs
                                          window, chosen, tol
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict, dataclass

import numpy as np

LAYOUT = "hybrid-lyapunov/1"

#: Allowed numbers of atoms (the cost grows as N^3: 2f + 1 trajectories of N^2/2 pairs).
N_RANGE = (16, 36)


@dataclass(frozen=True)
class MDCase:
    """One MD Lyapunov case: system, equilibration and spectrum settings (reduced units)."""

    label: str = "fluid"
    n: int = 16
    rho: float = 1.0
    kT: float = 1.0
    steps: int = 20_000
    transient: int = 2_000
    equil: int = 4_000
    dt: float = 0.005
    renorm_every: int = 10
    offset: float = 1e-7
    seed: int = 1
    isokinetic: bool = False
    system: str = "md"

    def __post_init__(self):
        checks = [
            ("n", N_RANGE[0] <= self.n <= N_RANGE[1], f"in [{N_RANGE[0]}, {N_RANGE[1]}]"),
            ("rho", np.isfinite(self.rho) and self.rho > 0, "> 0"),
            ("kT", np.isfinite(self.kT) and self.kT > 0, "> 0"),
            ("dt", np.isfinite(self.dt) and 0 < self.dt <= 0.02, "in (0, 0.02]"),
            ("equil", self.equil >= 20, ">= 20"),
            ("label", self.label.isidentifier(), "a name of letters, digits and _"),
        ]
        for name, ok, allowed in checks:
            if not ok:
                raise ValueError(f"{name}: must be {allowed}, got {getattr(self, name)!r}")
        self.lyapunov_params()  # validates steps, transient, renorm_every, offset, seed

    def lyapunov_params(self, offset: float | None = None):
        from hybrid.core.lyapunov import LyapunovParams

        return LyapunovParams(dt=self.dt, steps=self.steps, renorm_every=self.renorm_every,
                              transient=self.transient, offset=self.offset if offset is None else offset,
                              seed=self.seed)

    def todict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True, eq=False)
class CaseResult:
    """A finished case: its settings, spectrum, summary numbers and optional offset scan."""

    case: MDCase
    spectrum: object
    summary: dict
    scan: object = None


def run_md_case(case: MDCase, scan_offsets: bool = False, progress: bool = False) -> CaseResult:
    """Equilibrate, optionally choose the offset by :func:`offset_scan`, and measure the spectrum."""
    from dataclasses import replace

    from hybrid.core.lyapunov import lyapunov_spectrum, offset_scan
    from hybrid.core.stats import block_average
    from md.ode import MDODE, posch_system

    t0 = time.perf_counter()
    ode, y0 = posch_system(case.n, case.rho, case.kT, case.seed, case.equil, case.dt)
    if case.isokinetic:
        ode = MDODE(ode.potential, ode.box, ode.m, isokinetic=True)
        ode.unpack(y0)[1][:] *= np.sqrt(case.n * case.kT / ode.energies(y0)[0][0])  # K = N kT (2D)
    scan = None
    if scan_offsets:
        short = replace(case.lyapunov_params(), steps=max(1000 // case.renorm_every, 16) * case.renorm_every,
                        transient=0)
        scan = offset_scan(ode.rhs, y0, short, progress=progress)
        case = replace(case, offset=scan.chosen)
    q0 = ode.unpack(y0)[0].copy()

    def observe(t, y):
        msd = np.mean(np.sum((ode.unpack(y)[0] - q0) ** 2, axis=1))
        return np.concatenate([ode.observe(t, y), [ode.psi6(y), msd]])

    spec = lyapunov_spectrum(ode.rhs, y0, case.lyapunov_params(), observe=observe,
                             divergence=ode.divergence if case.isokinetic else None,
                             progress=progress, desc=f"lyapunov {case.label}")
    obs = spec.observations
    kin, pot = obs[:, 0], obs[:, 1]
    e0 = float(np.sum(ode.energies(y0)))
    kt = block_average(kin / (0.5 * ode.dim * ode.n))
    nz, gap = spec.near_zero()
    tot = spec.total()
    summary = {"dim": spec.dim, "T": float(spec.t[-1]), "total": tot.mean, "total_err": tot.err,
               "near_zero": (nz + 1).tolist(), "gap": gap, "kT_mean": kt.mean, "kT_err": kt.err,
               "E_drift": float((kin[-1] + pot[-1] - e0) / case.n), "psi6_mean": float(obs[:, -2].mean()),
               "msd_final": float(obs[-1, -1]), "seconds": time.perf_counter() - t0,
               "report": spec.report(expected_total=None if case.isokinetic else 0.0)}
    c = spec.contraction()
    if c is not None:
        summary["contraction"], summary["contraction_err"] = c.mean, c.err
    return CaseResult(case, spec, summary, scan)


def format_case(res: CaseResult) -> str:
    """The printed block for one case: system line, spectrum report, MD checks."""
    c, s = res.case, res.summary
    head = (f"== {c.label}: N = {c.n}, rho = {c.rho:g}, kT = {c.kT:g} "
            f"({'Gaussian isokinetic' if c.isokinetic else 'Newtonian at E(kT)'}), seed {c.seed}, "
            f"{s['seconds']:.0f} s")
    lines = [head]
    if res.scan is not None:
        lines.append(res.scan.report())
    lines.append(s["report"])
    lines.append(f"<kT> = {s['kT_mean']:.4f} +/- {s['kT_err']:.4f}; energy drift {s['E_drift']:+.2e} per atom; "
                 f"psi6 = {s['psi6_mean']:.3f}; final mean-square displacement {s['msd_final']:.4f}")
    return "\n".join(lines)


def write_h5(path: str, results: list[CaseResult], command_line: str | None = None) -> None:
    """Write every case to ``path`` (layout in the module docstring)."""
    import h5py

    from hybrid.eos.table import provenance

    with h5py.File(path, "w") as f:
        f.attrs["layout"] = LAYOUT
        for k, v in provenance(command_line).items():
            f.attrs[k] = v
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
            obs.attrs["columns"] = ["K", "U", "Px", "Py", "psi6", "msd"]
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

    out = []
    with h5py.File(path, "r") as f:
        if f.attrs.get("layout") != LAYOUT:
            raise ValueError(f"file: {path} is not a {LAYOUT} file")
        for label, g in f["cases"].items():
            d = {k: (v.item() if hasattr(v, "item") and np.ndim(v) == 0 else v) for k, v in g.attrs.items()}
            for name in ("exponents", "errors", "pair_sums", "pair_sum_errors"):
                d[name] = g[name][()]
            d["source"] = path
            out.append(d)
    return out


def plot_spectra(cases: list[dict], png: str, title: str | None = None) -> None:
    """Figure 4 style: lambda_i against i/(2f), one marker per case, error bars, all on one plot."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    markers = ["o", "x", "s", "+", "^", "d"]
    for k, c in enumerate(cases):
        lam, err = np.asarray(c["exponents"]), np.asarray(c["errors"])
        x = np.arange(1, lam.size + 1) / lam.size
        m = markers[k % len(markers)]
        label = (f"{c['label']}: N = {c['n']}, rho = {c['rho']:g}, kT = {c['kT']:g}"
                 + (" (isokinetic)" if c.get("isokinetic") else ""))
        ax.errorbar(x, lam, yerr=err, fmt=m, ms=4, mfc="none" if m in "osd^" else None, lw=0.6,
                    capsize=0, label=label)
    ax.axhline(0.0, color="0.6", lw=0.5)
    ax.set_xlabel(r"$i/2f$")
    ax.set_ylabel(r"Lyapunov exponent $\lambda_i$  [$(m\sigma^2/\epsilon)^{-1/2}$]")
    ax.set_xlim(0, 1)
    ax.set_title(title or "Lyapunov spectra, Posch potential, 2D periodic")
    ax.legend(fontsize=8, frameon=False)
    fig.tight_layout()
    fig.savefig(png, dpi=130)
    plt.close(fig)


def register(sub) -> None:
    from md.ode import STATES

    lya = sub.add_parser("lyapunov", help="Lyapunov spectra of small MD systems (paper section 8)")
    lsub = lya.add_subparsers(dest="lyapunov_command", metavar="SYSTEM", required=True)

    md = lsub.add_parser("md", help="2D Posch-potential atoms in a periodic box (Figure 4)")
    md.add_argument("--state", nargs="+", default=["fluid"], choices=sorted(STATES),
                    help="named state(s), one case each: " + "; ".join(
                        f"{k}: rho = {v['rho']:g}, kT = {v['kT']:g}" for k, v in STATES.items())
                    + " (default fluid)")
    md.add_argument("--n", type=int, default=16, help=f"atoms, {N_RANGE[0]}..{N_RANGE[1]} (default 16)")
    md.add_argument("--rho", type=float, default=None, help="number density (overrides the state's)")
    md.add_argument("--kT", type=float, default=None, help="temperature (overrides the state's)")
    md.add_argument("--steps", type=int, default=20_000, help="measured RK4 steps (default 20000)")
    md.add_argument("--transient", type=int, default=2_000,
                    help="steps before measuring, for the frame to align (default 2000)")
    md.add_argument("--equil", type=int, default=4_000, help="isokinetic equilibration steps (default 4000)")
    md.add_argument("--dt", type=float, default=0.005, help="RK4 time step (default 0.005)")
    md.add_argument("--renorm-every", type=int, default=10, help="steps between Gram-Schmidt (default 10)")
    md.add_argument("--offset", default="1e-7",
                    help="satellite offset length, or 'auto' to choose it by an offset scan (default 1e-7)")
    md.add_argument("--seed", type=int, default=1, help="seed of the lattice jitter, velocities and frame")
    md.add_argument("--isokinetic", action="store_true",
                    help="Gaussian isokinetic dynamics (K = N kT) instead of Newtonian")
    md.add_argument("--out", required=True, help="HDF5 output file (spectrum.h5)")
    md.add_argument("--png", default=None, help="figure (default: OUT with .png)")
    md.add_argument("--quiet", action="store_true", help="no progress bar")
    md.set_defaults(handler=md_command)

    plot = lsub.add_parser("plot", help="draw the spectra of one or more files on one plot")
    plot.add_argument("files", nargs="+")
    plot.add_argument("--png", required=True)
    plot.add_argument("--title", default=None)
    plot.set_defaults(handler=plot_command)

    show = lsub.add_parser("show", help="print the stored reports of a file")
    show.add_argument("file")
    show.set_defaults(handler=show_command)


def md_command(args: argparse.Namespace) -> int:
    from md.ode import STATES

    if (args.rho is not None or args.kT is not None) and len(args.state) > 1:
        raise ValueError("state: --rho/--kT override a single --state, got "
                         f"{len(args.state)} states")
    auto = args.offset == "auto"
    try:
        offset = 1e-7 if auto else float(args.offset)
    except ValueError:
        raise ValueError(f"offset: must be a length > 0 or 'auto', got {args.offset!r}") from None
    results = []
    for state in args.state:
        d = STATES[state]
        case = MDCase(label=state, n=args.n, rho=d["rho"] if args.rho is None else args.rho,
                      kT=d["kT"] if args.kT is None else args.kT, steps=args.steps, transient=args.transient,
                      equil=args.equil, dt=args.dt, renorm_every=args.renorm_every, offset=offset,
                      seed=args.seed, isokinetic=args.isokinetic)
        res = run_md_case(case, scan_offsets=auto, progress=not args.quiet)
        print(format_case(res), flush=True)
        results.append(res)
    write_h5(args.out, results)
    png = args.png or (args.out.rsplit(".", 1)[0] + ".png")
    plot_spectra([{**r.case.todict(), "exponents": r.spectrum.exponents, "errors": r.spectrum.errors}
                  for r in results], png)
    print(f"wrote {args.out} and {png}")
    return 0


def plot_command(args: argparse.Namespace) -> int:
    cases = [c for path in args.files for c in read_cases(path)]
    plot_spectra(cases, args.png, args.title)
    print(f"wrote {args.png} ({len(cases)} cases)")
    return 0


def show_command(args: argparse.Namespace) -> int:
    for c in read_cases(args.file):
        print(f"== {c['label']}: N = {c['n']}, rho = {c['rho']:g}, kT = {c['kT']:g}")
        print(c["report"])
    return 0
