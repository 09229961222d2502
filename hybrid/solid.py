r"""Material data of a 2D triangular crystal for the continuum (``hybrid solid props``).

Reduced units eps = sigma = m = k = 1 (mass density = number density).  For a pair
potential (``holian-lj`` or ``lj``) at a temperature kT:

* zero-pressure density :math:`\rho_0` and lattice constant :math:`a = (2/(\sqrt3\rho_0))^{1/2}`.
  kT = 0: the zero of the lattice-sum pressure (= the lattice-energy minimum).  kT > 0:
  canonical runs at :data:`EOS_POINTS` times the cold density give the thermal pressure
  and energy; the Mie-Grueneisen fit through them (:class:`sph.eos.MieGruneisen`) is
  solved for P = 0 (``rho_eos``, the fit's error propagated); the fluctuation run there
  measures P once more and one Newton step with the EOS's :math:`(\partial P/\partial\rho)_T`
  gives ``rho`` (its error from that P's error);
* elastic constants (stress-strain coefficients) C11, C12, C66 at :math:`\rho_0`: lattice
  sums at kT = 0, the stress-fluctuation formula at kT > 0 (:mod:`md.elastic`; canonical,
  so **isothermal**).  The adiabatic ones add :math:`\Gamma^2\rho c_v kT` to C11 and C12
  (:math:`C^S - C^T = T V\lambda\lambda/C_V` with :math:`\lambda = -(\partial P/\partial T)_V = -\Gamma\rho c_v`);
  C11 is the mean of the xx and yy constants (equal by symmetry);
* wave speeds :math:`c_l = \sqrt{C_{11}/\rho}`, :math:`c_t = \sqrt{C_{66}/\rho}` (adiabatic
  constants) and the Rayleigh speed from :func:`rayleigh_ratio`;
* surface energy :math:`\gamma` of the close-packed (x-directed) surface: a slab with vacuum
  (box bounded along y) against the periodic crystal, :math:`\gamma = (U_{slab} - U_{bulk})/(2L_x)`
  (kT = 0: relaxed by L-BFGS; kT > 0: canonical averages, the surface excess energy),
  :math:`G_c = 2\gamma` and the Griffith strain of a strip of height h between fixed grips,
  :math:`\epsilon_G = \sqrt{4\gamma/(C_{11} h)}` (isothermal C11: slow loading in a bath);
* the Mie-Grueneisen EOS, cold curve from lattice sums fitted over
  :data:`COLD_RANGE`, thermal part from the runs, and the check
  :math:`\rho\,(\partial P/\partial\rho)_s = (C^S_{11} + C^S_{12})/2` at :math:`\rho_0`.

File layout ``hybrid-solid/1`` (HDF5)::

    /            attrs: layout, result (JSON of the --json object), params (JSON), provenance
                 attrs prov_<key> (hybrid.provenance)
    /eos         attrs: the MieGruneisen parameters (rho_ref, cold, gamma, c_v, rho_range)
    /eos_points  rho, P, P_err, e, e_err (the thermal runs; empty at kT = 0)

:func:`load` returns the EOS and the moduli for SPH.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from hybrid.core.checks import at_least, in_range, integer_in, one_of, positive

LAYOUT = "hybrid-solid/1"
POTENTIALS = ("holian-lj", "lj")
#: Densities of the thermal runs, in units of the cold zero-pressure density: they cover
#: 0.93..1.03 rho_0(kT) while thermal expansion keeps rho_0(kT) within 3% of the cold one.
EOS_POINTS = (0.90, 0.935, 0.97, 1.0, 1.03)
#: Densities of the cold-curve fit, in units of the cold zero-pressure density (covers
#: 0.93..1.03 rho_0 for any rho_0(kT) within 3% below the cold one).
COLD_RANGE = (0.89, 1.07)
COLD_DEGREE = 8
JSON_KEYS = ("potential", "kT", "a", "rho", "C11", "C12", "C66", "C11_err", "C12_err", "C66_err",
             "c_l", "c_t", "c_R", "gamma", "G_c")


@dataclass(frozen=True)
class SolidParams:
    """Settings of ``hybrid solid props`` (each checked; a bad one is a one-line error)."""

    potential: str = "holian-lj"
    r_cut: float | None = None
    kT: float = 0.0
    n: int = 400
    steps: int = 40_000
    equil: int = 4_000
    dt: float = 0.005
    sample_every: int = 10
    damping: float = 1.0
    seed: int = 1
    height: float = 100.0
    vacuum: float = 6.0

    def __post_init__(self):
        one_of("potential", self.potential, POTENTIALS)
        if self.r_cut is not None and self.potential != "lj":
            raise ValueError(f"r-cut: only the 'lj' potential takes a cutoff, got --r-cut with {self.potential!r}")
        in_range("kT", self.kT, 0, 0.3, note=" (the crystal melts near 0.4)")
        integer_in("n", self.n, 64, 100_000)
        at_least("steps", self.steps, 16 * self.sample_every, " (16 samples)")
        at_least("equil", self.equil, 0)
        in_range("dt", self.dt, 0, 0.02, low_open=True)
        if not (self.sample_every >= 1 and 1000 % self.sample_every == 0):
            raise ValueError(f"sample-every: must divide 1000, got {self.sample_every}")
        positive("damping", self.damping)
        positive("height", self.height)
        at_least("vacuum", self.vacuum, 3, " sigma (beyond the cutoff)")
        from md.state import lattice_shape

        lattice_shape(self.n)  # n = nx * ny with ny even
        make = self.make_potential()  # checks r_cut
        if self.vacuum <= make.r_cut:
            raise ValueError(f"vacuum: must exceed r_cut = {make.r_cut:g}, got {self.vacuum}")

    def make_potential(self):
        from md.potentials import make_potential

        return make_potential(self.potential, r_cut=self.r_cut)

    def todict(self) -> dict:
        return asdict(self)


def rayleigh_ratio(ct_over_cl: float) -> float:
    r"""Root :math:`\xi = c_R/c_t` in (0, 1) of :math:`(2 - \xi^2)^2 = 4\sqrt{1 - \xi^2}\sqrt{1 - \xi^2 c_t^2/c_l^2}`.

    :math:`\xi = 0` is a trivial root; for :math:`c_t < c_l` the left side minus the right is
    :math:`-2(1 - c_t^2/c_l^2)\xi^2 < 0` near 0 and 1 at :math:`\xi = 1`, so the physical root
    is bracketed in :math:`(\xi_{min}, 1)` (scipy ``brentq``).
    """
    from scipy.optimize import brentq

    k = float(ct_over_cl) ** 2
    if not 0 <= k < 1:
        raise ValueError(f"c_t/c_l: must be in [0, 1), got {ct_over_cl}")
    f = lambda xi: (2 - xi * xi) ** 2 - 4 * np.sqrt(1 - xi * xi) * np.sqrt(1 - xi * xi * k)
    return float(brentq(f, 1e-3, 1.0, xtol=1e-15))


def griffith_strain(gamma: float, c11: float, h: float) -> float:
    """Griffith strain ``sqrt(4 gamma / (C11 h))`` of a strip of height h between fixed grips."""
    return float(np.sqrt(4.0 * gamma / (c11 * h)))


def _mean_err(series) -> tuple[float, float]:
    from hybrid.core.stats import block_average

    e = block_average(series)
    return e.mean, e.err


def cold_eos_coefficients(potential, rho_c: float) -> np.ndarray:
    """Polynomial (in x = rho/rho_c - 1, lowest power first) of the lattice energy per atom."""
    from md.elastic import lattice_sums

    x = np.linspace(COLD_RANGE[0] - 1, COLD_RANGE[1] - 1, 41)
    e = np.array([lattice_sums(potential, rho_c * (1 + xi))["e"] for xi in x])
    return np.polynomial.Polynomial.fit(x, e, COLD_DEGREE, domain=[-1, 1], window=[-1, 1]).coef


def slab(n: int, rho: float, vacuum: float):
    """The periodic crystal of :func:`md.triangular_lattice` and the same rows as a slab.

    The slab's box is bounded along y and ``vacuum`` taller on each side; the two
    close-packed (x-directed) surfaces face the vacuum.
    """
    from hybrid.core.box import Box
    from md.state import triangular_lattice

    x, box = triangular_lattice(n, rho)
    ly = box.lengths[1] + 2 * vacuum
    xs = x + np.array([0.0, vacuum])
    return x, box, xs, Box([box.lengths[0], ly], periodic=[True, False])


def relaxed_energy(x, box, potential) -> float:
    """Energy after L-BFGS relaxation of all positions (kT = 0 surface relaxation)."""
    from scipy.optimize import minimize

    from md.elastic import configuration_sums
    from md.integrators import VelocityVerlet
    from md.simulation import Simulation
    from md.state import MDState

    st = MDState(np.array(x), np.zeros_like(x), np.ones(len(x)), box)
    sim = Simulation(st, potential, VelocityVerlet(0.005))

    def fun(flat):
        u, f, _ = sim.compute(flat.reshape(x.shape))
        return u, -f.ravel()

    res = minimize(fun, np.ravel(x), jac=True, method="L-BFGS-B",
                   options={"gtol": 1e-10, "ftol": 1e-15, "maxiter": 5000})
    return float(configuration_sums(res.x.reshape(x.shape), box, potential)[0])


def _eos_fit(potential, rho_c, cold, kT, runs):
    """Mie-Grueneisen thermal part from the runs: Gamma quadratic in x (weighted), constant c_v.

    (A linear Gamma misses the thermal pressure at rho_0 by about 1.5% at kT = 0.01, four
    times the runs' error bar.)
    """
    from sph.eos import MieGruneisen

    base = MieGruneisen(rho_c, cold, [1.0], 2.0)
    rho = runs["rho"]
    ec = base._cold(rho)[0]
    pc = base.cold_pressure(rho)
    eth = runs["e"] - ec
    y = (runs["P"] - pc) / (rho * eth)
    y_err = np.hypot(runs["P_err"] / (rho * eth), y * runs["e_err"] / eth)
    x = rho / rho_c - 1
    A = np.column_stack([np.ones_like(x), x, x * x]) / y_err[:, None]
    g, *_ = np.linalg.lstsq(A, y / y_err, rcond=None)
    cov = np.linalg.inv(A.T @ A)
    cv_i, cv_err = eth / kT, runs["e_err"] / kT
    wts = 1 / cv_err ** 2
    c_v = float(np.sum(wts * cv_i) / wts.sum())
    return MieGruneisen(rho_c, cold, g, c_v, (float(rho.min()), float(rho.max()))), cov


def compute_props(p: SolidParams, progress: bool = False) -> dict:
    """All material data of :class:`SolidParams` ``p`` (the module docstring); returns a dict.

    The dict holds the JSON keys (:data:`JSON_KEYS`) and more: errors of a and rho, the
    moduli's kind, adiabatic C11_S, C12_S, eps_G for ``p.height``, the EOS check and
    the EOS itself (``eos``, a :class:`sph.eos.MieGruneisen`) with its run data.
    """
    from scipy.optimize import brentq

    from md.elastic import (lattice_sums, sample_nvt, stress_strain_moduli, configuration_sums,
                            zero_pressure_density)
    from md.state import MDState, maxwell_velocities
    from sph.eos import MieGruneisen

    pot = p.make_potential()
    say = (lambda msg: print(msg, flush=True)) if progress else (lambda msg: None)
    rho_c = zero_pressure_density(pot)
    cold = cold_eos_coefficients(pot, rho_c)
    out = {"potential": p.potential, "r_cut": pot.r_cut, "kT": p.kT, "n": p.n}
    rng = np.random.default_rng(p.seed)
    seeds = rng.integers(1, 2 ** 31, size=len(EOS_POINTS) + 2)  # one per run: bath and velocities

    def thermal_state(rho, seed, x=None, box=None):
        from md.state import triangular_lattice

        if x is None:
            x, box = triangular_lattice(p.n, rho)
        m = np.ones(len(x))
        v = maxwell_velocities(m, 2, p.kT, np.random.default_rng([seed, 1]))
        return MDState(np.array(x), v, m, box)

    if p.kT == 0:
        rho0, rho0_err = rho_c, 0.0
        eos = MieGruneisen(rho_c, cold, [0.0], 2.0, (COLD_RANGE[0] * rho_c, COLD_RANGE[1] * rho_c))
        lat = lattice_sums(pot, rho0)
        c11 = 0.5 * (lat["B"][0] + lat["B"][3])
        c12, c66 = lat["B"][1], lat["B"][2]
        errs = (0.0, 0.0, 0.0)
        runs = {k: np.zeros(0) for k in ("rho", "P", "P_err", "e", "e_err")}
        x, box, xs, sbox = slab(p.n, rho0, p.vacuum)
        u_bulk = configuration_sums(x, box, pot)[0]
        u_slab = relaxed_energy(xs, sbox, pot)
        gamma, gamma_err = (u_slab - u_bulk) / (2 * box.lengths[0]), 0.0
        out["P"], out["P_err"] = float(lat["P"]), 0.0
    else:
        runs = {k: [] for k in ("rho", "P", "P_err", "e", "e_err")}
        for k, s in enumerate(EOS_POINTS):
            rho = rho_c * s
            st = thermal_state(rho, seeds[k])
            r = sample_nvt(st, pot, p.kT, p.steps // 2, p.equil, p.dt, p.sample_every, p.damping,
                           int(seeds[k]), born=False)
            v = st.box.volume
            P = np.trace(r["W"], axis1=1, axis2=2) / (2 * v) + p.n * p.kT / v
            runs["rho"].append(rho)
            for key, series in (("P", P), ("e", r["U"] / p.n + p.kT)):
                m, e = _mean_err(series)
                runs[key].append(m)
                runs[key + "_err"].append(e)
            say(f"  EOS run rho = {rho:.5f}: P = {runs['P'][-1]:+.5f} +/- {runs['P_err'][-1]:.5f}, "
                f"e = {runs['e'][-1]:.5f} +/- {runs['e_err'][-1]:.5f}")
        runs = {k: np.array(v) for k, v in runs.items()}
        eos, cov = _eos_fit(pot, rho_c, cold, p.kT, runs)
        p_of = lambda rho: float(eos.pressure(rho, eos.energy(rho, p.kT)))
        rho0 = brentq(p_of, EOS_POINTS[0] * rho_c, EOS_POINTS[-1] * rho_c, xtol=1e-14)
        # error: the fitted thermal pressure's error at rho0 over dP/drho at constant kT
        x0 = rho0 / rho_c - 1
        eth0 = eos.c_v * p.kT
        dP = rho0 * eth0 * np.sqrt(np.array([1, x0, x0 * x0]) @ cov @ np.array([1, x0, x0 * x0]))
        slope = (p_of(rho0 * (1 + 1e-6)) - p_of(rho0 * (1 - 1e-6))) / (2e-6 * rho0)
        rho0_err = float(dP / abs(slope))
        st = thermal_state(rho0, seeds[-2])
        r = sample_nvt(st, pot, p.kT, p.steps, p.equil, p.dt, p.sample_every, p.damping,
                       int(seeds[-2]), born=True)
        mod = stress_strain_moduli(r["born"], r["W"], st.box.volume, p.n, p.kT)
        ser = mod["series"]
        c11, c11e = _mean_err(0.5 * (ser[:, 0] + ser[:, 3]))
        c12, c12e = _mean_err(ser[:, 1])
        c66, c66e = _mean_err(ser[:, 2])
        errs = (c11e, c12e, c66e)
        out["P"], out["P_err"] = _mean_err(mod["P"])
        # the fluctuation run measures P(rho_eos) directly: one Newton step to P = 0 (the
        # constants, stress-strain coefficients under the measured P, stay those of rho_eos)
        out["rho_eos"], out["rho_eos_err"] = float(rho0), rho0_err
        rho_run = rho0
        rho0 = rho_run - out["P"] / slope
        rho0_err = float(out["P_err"] / abs(slope))
        u_bulk, u_bulk_err = _mean_err(r["U"])
        say(f"  fluctuation run at rho = {rho_run:.6f}: P = {out['P']:+.5f} +/- {out['P_err']:.5f}")
        x, box, xs, sbox = slab(p.n, rho_run, p.vacuum)
        st = thermal_state(rho_run, seeds[-1], xs, sbox)
        rs = sample_nvt(st, pot, p.kT, p.steps, p.equil, p.dt, p.sample_every, p.damping,
                        int(seeds[-1]), born=False)
        u_slab, u_slab_err = _mean_err(rs["U"])
        gamma = (u_slab - u_bulk) / (2 * box.lengths[0])
        gamma_err = float(np.hypot(u_slab_err, u_bulk_err) / (2 * box.lengths[0]))
    g0 = float(eos.grueneisen(rho0))
    d_ad = g0 * g0 * rho0 * eos.c_v * p.kT
    c11s, c12s = c11 + d_ad, c12 + d_ad
    e0 = float(eos.energy(rho0, p.kT))
    k_eos = float(rho0 * eos.sound_speed(rho0, e0) ** 2)
    k_el = 0.5 * (c11s + c12s)
    c_l, c_t = np.sqrt(c11s / rho0), np.sqrt(c66 / rho0)
    xi = rayleigh_ratio(c_t / c_l)
    a = np.sqrt(2 / (np.sqrt(3) * rho0))
    out.update({
        "a": float(a), "a_err": float(0.5 * a * rho0_err / rho0), "rho": float(rho0),
        "rho_err": float(rho0_err), "moduli": "isothermal (C11, C12, C66); adiabatic C11_S, C12_S",
        "C11": float(c11), "C12": float(c12), "C66": float(c66),
        "C11_err": float(errs[0]), "C12_err": float(errs[1]), "C66_err": float(errs[2]),
        "C11_S": float(c11s), "C12_S": float(c12s),
        "isotropy": float(c66 - 0.5 * (c11 - c12)),
        "c_l": float(c_l), "c_t": float(c_t), "c_R": float(xi * c_t), "c_R_over_c_t": xi,
        "gamma": float(gamma), "gamma_err": float(gamma_err), "G_c": float(2 * gamma),
        "G_c_err": float(2 * gamma_err), "h": p.height,
        "eps_G": griffith_strain(gamma, c11, p.height),
        "K_S_eos": k_eos, "K_S_elastic": float(k_el), "K_S_rel_diff": float(k_eos / k_el - 1),
        "grueneisen": g0, "c_v": float(eos.c_v),
    })
    out["eos"] = eos
    out["eos_points"] = runs
    return out


def json_summary(res: dict) -> dict:
    """The ``--json`` object: the issue's keys first, then the other scalars."""
    keys = list(JSON_KEYS) + [k for k in res if k not in JSON_KEYS and k not in ("eos", "eos_points")]
    return {k: res[k] for k in keys}


def write(path, res: dict, params: SolidParams, prov: dict) -> None:
    """Write the ``hybrid-solid/1`` file (crash-safe, :func:`hybrid.core.atomic.h5_edit`)."""
    from hybrid.core.atomic import h5_edit

    path = Path(path)
    if not path.parent.is_dir():
        raise FileNotFoundError(f"out: directory {path.parent} does not exist")
    with h5_edit(path, new=True) as f:
        f.attrs["layout"] = LAYOUT
        f.attrs["result"] = json.dumps(json_summary(res))
        f.attrs["params"] = json.dumps(params.todict())
        for k, v in prov.items():
            f.attrs[f"prov_{k}"] = str(v)
        g = f.create_group("eos")
        for k, v in res["eos"].todict().items():
            g.attrs[k] = np.asarray(v) if isinstance(v, list) else v
        pts = f.create_group("eos_points")
        for k, v in res["eos_points"].items():
            pts[k] = np.asarray(v, dtype=np.float64)


def read(path) -> dict:
    """The result object, parameters, provenance and EOS parameters of a ``hybrid-solid/1`` file."""
    import h5py

    path = Path(path)
    if not path.is_file() or not h5py.is_hdf5(path):
        raise ValueError(f"file: {path} is not an HDF5 file")
    with h5py.File(path, "r") as f:
        if f.attrs.get("layout") != LAYOUT:
            raise ValueError(f"file: {path} is not a {LAYOUT} file")
        return {"result": json.loads(f.attrs["result"]), "params": json.loads(f.attrs["params"]),
                "provenance": {k[5:]: str(v) for k, v in f.attrs.items() if k.startswith("prov_")},
                "eos": {k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in f["eos"].attrs.items()},
                "eos_points": {k: f["eos_points"][k][()] for k in f["eos_points"]}}


def load(path):
    """``(eos, moduli)`` for SPH: the :class:`sph.eos.MieGruneisen` and a dict of rho, C's, speeds."""
    from sph.eos import MieGruneisen

    d = read(path)
    e = d["eos"]
    eos = MieGruneisen(float(e["rho_ref"]), e["cold"], e["gamma"], float(e["c_v"]),
                       tuple(e["rho_range"]), str(e["name"]))
    keys = ("rho", "kT", "C11", "C12", "C66", "C11_S", "C12_S", "c_l", "c_t", "c_R", "gamma", "G_c")
    return eos, {k: d["result"][k] for k in keys}
