"""Rayleigh-Benard onset: SPH growth rates against the linear-stability solver, and Nu against Clever & Busse.

Runs (or continues, or reads when complete) the three cases ``rayleigh_benard_onset_{15,20,30}.toml``
at 1.5, 2 and 3 times the solver's threshold of their layer (hybrid.flows.stability) and the
two Nusselt cases ``rayleigh_benard_ra5000.toml`` and ``rayleigh_benard.toml`` (Ra = 1e4), and prints

* per case: Ra, Ra/Ra_c, the SPH growth rate of the seeded two-roll mode (matrix-pencil fit of
  the roll amplitude, hybrid.flows.validation.roll_growth) and its oscillation frequency, the
  solver's growth rate, their ratio;
* the onset from the zero of a straight-line fit of the growth rate against Ra, for the SPH
  and for the solver's own rates at the same three Ra (the fit is biased: the growth rate is
  concave in Ra), and against sqrt(Ra) (nearly straight for the solver);
* the shear modulus G of a Kelvin-Voigt layer (hybrid.flows.stability.Layer(shear_modulus=G)) whose
  growth rates fit the SPH's best, the rates and frequencies it predicts, and the largest G at
  which the growth rate at each Ra stays within 10 % of the fluid's (what a remedy of the
  lattice's stiffness must reach);
* Nu at Ra = 5000 and 1e4 beside Clever & Busse (1974), Table 1 (rigid walls, rolls of
  wavenumber 3.117, Boussinesq): Pr = 0.71 gives 2.116 and 2.661, Pr = 7 gives 2.112 and 2.618.

Usage: ``python examples/rayleigh_benard_onset.py [--out-dir DIR]`` (one core: about 5 min per
onset case and 8-12 min per Nusselt case; files in DIR are reused).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from hybrid.flows import config, output, runner, stability, validation

HERE = Path(__file__).resolve().parent
ONSET = ("rayleigh_benard_onset_15", "rayleigh_benard_onset_20", "rayleigh_benard_onset_30")
NUSSELT = {"rayleigh_benard_ra5000": {0.71: 2.116, 7.0: 2.112}, "rayleigh_benard": {0.71: 2.661, 7.0: 2.618}}


def figures(case: str, out_dir: Path) -> dict:
    """Run ``examples/<case>.toml`` into ``out_dir`` (continuing a partial file) and validate it."""
    cfg = config.load(HERE / f"{case}.toml")
    out = out_dir / f"{case}.h5"
    runner.run_flow(cfg, out, progress=True, command_line=f"python examples/rayleigh_benard_onset.py ({case})")
    return validation.validate(output.Run(out))


def zero_of_line(x: np.ndarray, y: np.ndarray) -> float:
    """Where the least-squares straight line through ``(x, y)`` crosses zero."""
    b, a = np.polyfit(x, y, 1)
    return float(-a / b)


def onset_table(figs: list[dict]) -> dict:
    """The onset estimates of the docstring from the figures of the onset cases."""
    Ra = np.array([f["Ra"] for f in figs])
    sph = np.array([f["growth_rate"] for f in figs])
    lin = np.array([f["growth_rate_linear"] for f in figs])
    return {"Ra_c": figs[0]["Ra_c"],
            "sph_line": zero_of_line(Ra, sph), "linear_line": zero_of_line(Ra, lin),
            "sph_sqrt": zero_of_line(np.sqrt(Ra), sph) ** 2, "linear_sqrt": zero_of_line(np.sqrt(Ra), lin) ** 2}


def lattice_model(figs: list[dict]) -> dict:
    """The Kelvin-Voigt fit of the docstring: ``G`` (least squares on the three growth rates),
    its predictions, and per case the largest G with a growth rate within 10 % of the fluid's."""
    layer = stability.Layer.from_config(config.load(HERE / f"{ONSET[0]}.toml"))
    Ra, kH = [f["Ra"] for f in figs], figs[0]["kH_seed"]
    G = stability.fit_shear_modulus(layer, Ra, kH, [f["growth_rate"] for f in figs])
    base = stability.base_state(layer)
    return {"G": G, "P_mean": float(base.w @ base.P) / layer.H,
            "predicted": stability.solid_rates(layer, G, Ra, kH),
            "G_max": [stability.max_shear_modulus(layer, ra, kH) for ra in Ra]}


def plot(figs: list[dict], lm: dict, png: Path) -> None:
    """Roll amplitude of each onset case against time, with the fluid's and the Kelvin-Voigt layer's
    exponentials drawn from the amplitude's first peak in the fitted window."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f, ax = plt.subplots(figsize=(7, 4.2))
    for i, (fig, (rate, freq)) in enumerate(zip(figs, lm["predicted"])):
        tau = fig["diffusion_time"]
        t, a = fig["roll_amplitude"]["t"] / tau, np.abs(fig["roll_amplitude"]["a"])
        ax.semilogy(t, a, "-", color=f"C{i}", lw=1.2, label=f"SPH, Ra = {fig['Ra'] / fig['Ra_c']:.1f} Ra_c")
        near = (t >= fig["growth_window"][0]) & (t <= fig["growth_window"][0] + 0.1)   # an envelope peak
        j = np.flatnonzero(near)[np.argmax(a[near])]
        t0, a0 = t[j], a[j]
        tt = np.linspace(t0, t[-1], 50)
        ax.semilogy(tt, a0 * np.exp(fig["growth_rate_linear"] * (tt - t0)), "--", color=f"C{i}", lw=0.8)
        ax.semilogy(tt, a0 * np.exp(rate * (tt - t0)), ":", color=f"C{i}", lw=1.0)
    ax.set_ylim(1e-8, 1e-2)
    ax.set_xlabel(r"time $t\chi_p/H^2$")
    ax.set_ylabel("roll amplitude |a| (peak vertical speed)")
    ax.set_title(f"dashed: linear theory of the fluid; dotted: Kelvin-Voigt layer, G = {lm['G']:.2g}", fontsize=9)
    ax.legend(fontsize=8, loc="lower left")
    f.tight_layout()
    f.savefig(png, dpi=100)
    plt.close(f)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out-dir", default=".", help="where the HDF5 files go (default: here)")
    p.add_argument("--plot", help="write the roll amplitudes against time to this PNG")
    args = p.parse_args(argv)
    out_dir = Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    figs = [figures(c, out_dir) for c in ONSET]
    print(f"linear stability of the layer: Ra_c = {figs[0]['Ra_c']:.1f} (superadiabatic "
          f"{figs[0]['Ra_superadiabatic_c']:.1f}) at kH = {figs[0]['kH_c']:.3f}; seeded rolls at kH = "
          f"{figs[0]['kH_seed']:.3f}; rates in chi_p/H^2")
    print("| Ra | Ra/Ra_c | SPH growth rate | SPH frequency | linear growth rate | SPH/linear |")
    print("|---|---|---|---|---|---|")
    for f in figs:
        print(f"| {f['Ra']:.0f} | {f['Ra'] / f['Ra_c']:.2f} | {f['growth_rate']:+.2f} (halves differ by "
              f"{f['growth_spread']:.2f}) | {f['growth_frequency']:.1f} | {f['growth_rate_linear']:+.2f} | "
              f"{f['growth_rate'] / f['growth_rate_linear']:+.2f} |")
    t = onset_table(figs)
    print(f"onset, zero of a line through the rates against Ra: SPH {t['sph_line']:.0f} "
          f"({t['sph_line'] / t['Ra_c']:.2f} Ra_c), linear theory's own rates {t['linear_line']:.0f} "
          f"({t['linear_line'] / t['Ra_c']:.2f} Ra_c)")
    print(f"onset, zero of a line against sqrt(Ra): SPH {t['sph_sqrt']:.0f} ({t['sph_sqrt'] / t['Ra_c']:.2f} Ra_c), "
          f"linear theory {t['linear_sqrt']:.0f} ({t['linear_sqrt'] / t['Ra_c']:.3f} Ra_c)")
    lm = lattice_model(figs)
    print(f"Kelvin-Voigt fit: the SPH rates are those of the layer with a shear modulus G = {lm['G']:.3g} "
          f"({lm['G'] / lm['P_mean']:.2g} of the mean pressure):")
    for f, (rate, freq), gm in zip(figs, lm["predicted"], lm["G_max"]):
        print(f"  Ra/Ra_c = {f['Ra'] / f['Ra_c']:.2f}: predicted {rate:+.2f} at frequency {freq:.1f} (SPH "
              f"{f['growth_rate']:+.2f} at {f['growth_frequency']:.1f}); within 10 % of the fluid's "
              f"{f['growth_rate_linear']:+.2f} needs G < {gm:.2g}")
    if args.plot:
        plot(figs, lm, Path(args.plot))
        print(f"wrote {args.plot}")
    print("| Ra | SPH Nu | rolls | Clever & Busse Pr = 0.71 | Pr = 7 |")
    print("|---|---|---|---|---|")
    for case, ref in NUSSELT.items():
        f = figures(case, out_dir)
        print(f"| {f['Ra']:.0f} | {f['Nu_end']:.3f} +- {f['Nu_err']:.3f} | {f['rolls']} | {ref[0.71]} | {ref[7.0]} |")


if __name__ == "__main__":
    main()
