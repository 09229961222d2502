"""PNG figures of a test-flow run, drawn from its file (matplotlib, Agg backend).

* heat conduction: temperature profile against the linear solution, and its deviation;
* Couette: the start-up profiles at the analysis times against the series solution,
  the steady profile, and the viscous-heating temperature against the parabola;
* Rayleigh-Benard: a snapshot like the paper's Figure 3 (particles coloured by
  temperature, velocity arrows) and the Nusselt-number and kinetic-energy series.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .output import Run


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(f, png: Path, dpi: int = 100) -> Path:
    """Lay out, write and close the figure ``f``; returns ``png``."""
    f.tight_layout()
    f.savefig(png, dpi=dpi)
    _pyplot().close(f)
    return png


def _heights(run: Run, snap: dict) -> np.ndarray:
    return snap["x"][:, 1] - run.y0


def plot_heat(run: Run, fig: dict, png: Path) -> Path:
    plt = _pyplot()
    cfg, ref = run.config, run.reference
    H, Tb, Tt = ref["H"], cfg["walls"]["bottom"]["kT"], cfg["walls"]["top"]["kT"]
    sn = run.snapshot()
    fl = run.fluid
    p = fig["profile"]
    f, (a, b) = plt.subplots(1, 2, figsize=(8, 4.2), sharey=True)
    a.plot(sn["kT"][fl], _heights(run, sn)[fl], ".", ms=2, color="0.7", label="SPH particles")
    a.plot(p["T"], p["y"], "o", ms=4, mfc="none", color="C0", label="SPH, row averages")
    a.plot([Tb, Tt], [0, H], "-", color="C3", label="continuum: linear")
    a.axhline(0, color="k", lw=0.8)
    a.axhline(H, color="k", lw=0.8)
    a.set_xlabel(r"temperature $kT/\epsilon$")
    a.set_ylabel(r"height $y/\sigma$ (walls at 0 and H)")
    a.legend(fontsize=8, loc="upper right")
    a.set_title(f"heat conduction, t = {sn['t']:.0f}", fontsize=10)
    b.plot(p["dev"], p["y"], "o-", ms=3, color="C0")
    margin = cfg["analysis"].get("margin", cfg["kernel"]["dr"])
    b.axhspan(margin, H - margin, color="C2", alpha=0.1, label="interior")
    for s in (-0.5, 0.5):
        b.axvline(s, color="C3", ls="--", lw=0.8)
    b.axvline(0, color="k", lw=0.6)
    b.set_xlabel(r"$(T - T_\mathrm{linear})/\Delta T$  [%]")
    b.set_title(f"interior max {fig['dev_T']:.2f} % (goal 0.5 %)", fontsize=10)
    b.legend(fontsize=8)
    return _save(f, png)


def plot_couette(run: Run, fig: dict, png: Path) -> Path:
    from .analytic import couette_startup, viscous_heating_profile

    plt = _pyplot()
    cfg, ref = run.config, run.reference
    H, u, nu = ref["H"], ref["u"], ref["nu"]
    wb, wt = cfg["walls"]["bottom"], cfg["walls"]["top"]
    f, (a, b) = plt.subplots(1, 2, figsize=(9, 4.4), sharey=True)
    yy = np.linspace(0, H, 400)
    every = max(1, len(fig["profile"]["y"]) // 40)     # at most ~40 symbols per profile
    for k, s in enumerate(fig["startup"]):
        a.plot(s["u"][::every] / u, s["y"][::every], "o", ms=3, mfc="none", color=f"C{k}")
        a.plot(couette_startup(yy, s["t"], H, nu, wb["u"], wt["u"]) / u, yy, "-", color=f"C{k}",
               label=f"t $\\nu/H^2$ = {s['t_nu_H2']:.3f}: max {s['dev']:.2f} %")
    p = fig["profile"]
    a.plot(p["u"][::every] / u, p["y"][::every], "s", ms=3, mfc="none", color="k")
    a.plot(np.array([wb["u"], wt["u"]]) / u, [0, H], "k-", lw=0.8, label=f"steady: max {fig['dev_u']:.2f} %")
    a.set_xlabel(r"$u_x/u$  (symbols SPH rows, lines series solution)")
    a.set_ylabel(r"height $y/\sigma$ (walls at 0 and H)")
    a.set_title(f"Couette start-up, walls at $\\pm u$ = {u:g}", fontsize=10)
    a.legend(fontsize=7, loc="upper left")
    T_ref = viscous_heating_profile(yy, H, ref["eta"], ref["kappa"], wb["u"], wt["u"], wb["kT"], wt["kT"])
    b.plot(p["T"][::every], p["yT"][::every], "o", ms=3, mfc="none", color="C3", label="SPH rows")
    b.plot(T_ref, yy, "-", color="C3", label="continuum parabola")
    b.set_xlabel(r"temperature $kT/\epsilon$")
    b.set_title(f"viscous heating: max {fig['dev_heating']:.2f} % of the rise {fig['rise']:.3g}", fontsize=10)
    b.legend(fontsize=8)
    return _save(f, png)


def plot_snapshot(run: Run, png: Path, step: int | None = None) -> Path:
    """Figure-3-like picture: fluid particles coloured by temperature, velocity arrows, walls grey."""
    plt = _pyplot()
    ref = run.reference
    H, W = ref["H"], ref["width"]
    sn = run.snapshot(step)
    fl = run.fluid
    x, y = sn["x"][:, 0], _heights(run, sn)
    f, a = plt.subplots(figsize=(8, 4.6))
    near = run.boundary & (y > -run.config["kernel"]["dr"]) & (y < H + run.config["kernel"]["dr"])
    a.plot(x[near], y[near], ".", ms=3, color="0.6")
    sc = a.scatter(x[fl], y[fl], c=sn["kT"][fl], s=9, cmap="coolwarm", vmin=ref["kT_mean"] - 0.5 * ref["dT"],
                   vmax=ref["kT_mean"] + 0.5 * ref["dT"])
    v = sn["v"][fl]
    speed = np.sqrt((v * v).sum(1))
    sel = np.arange(fl.sum()) % 2 == 0
    scale = max(float(speed.max()), 1e-30) / (0.06 * W)
    a.quiver(x[fl][sel], y[fl][sel], v[sel, 0], v[sel, 1], angles="xy", scale_units="xy", scale=scale,
             width=0.0025, color="k")
    a.set_aspect("equal")
    a.set_xlim(0, W)
    a.set_ylim(-run.config["kernel"]["dr"], H + run.config["kernel"]["dr"])
    a.set_xlabel(r"$x/\sigma$ (periodic)")
    a.set_ylabel(r"$y/\sigma$ (hot wall below 0, cold above H)")
    a.set_title(f"Rayleigh-Benard, Ra = {ref['Ra']:.3g}, t = {sn['t']:.0f} = "
                f"{sn['t'] / ref['diffusion_time']:.2f} $H^2/\\chi$; arrows: velocity (max {speed.max():.2g})",
                fontsize=9)
    f.colorbar(sc, ax=a, label=r"$kT/\epsilon$", shrink=0.8)
    return _save(f, png, dpi=85)


def plot_nusselt(run: Run, fig: dict, png: Path) -> Path:
    plt = _pyplot()
    ref, s = run.reference, run.series
    tau = s["t"] / ref["diffusion_time"]
    f, (a, b) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    a.plot(tau, s["Nu"], "-", color="C3")
    a.axhline(1.0, color="k", lw=0.6)
    a.set_ylabel("Nusselt number Nu")
    a.set_title(f"Rayleigh-Benard, Ra = {ref['Ra']:.3g}: Nu = {fig.get('Nu_end', np.nan):.3f} at the end",
                fontsize=10)
    b.semilogy(tau, np.maximum(s["kinetic"], 1e-300), "-", color="C0")
    b.set_ylabel(r"kinetic energy $\sum m v^2/2$  [$\epsilon$]")
    b.set_xlabel(r"time $t\chi/H^2$")
    return _save(f, png)


def plot_run(run: Run, fig: dict, stem) -> list[Path]:
    """The case's PNGs, named ``<stem>_<what>.png``; returns their paths."""
    stem = Path(stem)
    if run.case == "heat_conduction":
        return [plot_heat(run, fig, stem.with_name(stem.name + "_profile.png"))]
    if run.case == "couette":
        return [plot_couette(run, fig, stem.with_name(stem.name + "_profiles.png"))]
    return [plot_snapshot(run, stem.with_name(stem.name + "_snapshot.png")),
            plot_nusselt(run, fig, stem.with_name(stem.name + "_nusselt.png"))]
