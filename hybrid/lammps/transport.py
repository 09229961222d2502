r"""LAMMPS cross-checks of the MD transport coefficients: Green-Kubo, Muller-Plathe, shear.

All start from a native :class:`md.MDState` (normally the output of
:func:`md.transport.nve_from_isokinetic`) in the system of :func:`hybrid.lammps.md.build_lammps`,
integrated with ``fix nve``.

* :func:`nve_currents`: an NVE run sampling the full pressure tensor
  (``compute pressure thermo_temp``: :math:`(\sum m v_a v_b + W_{ab})/V`) and the heat
  current of ``compute heat/flux`` (``ke/atom``, ``pe/atom``, ``stress/atom NULL
  virial``), which for a pair potential is the :math:`\mathbf J` of :mod:`md.transport`.
  Returns a :class:`md.transport.CurrentSeries`, so the Green-Kubo analysis is the
  same code for both engines.
* :func:`muller_plathe`: reverse NEMD [1].  ``fix viscosity`` swaps the x momenta
  (``fix thermal/conductivity``: the kinetic energies) of the extreme atoms of the
  bottom layer and of the middle layer every ``swap_every`` steps, in NVE (the swaps
  conserve momentum and energy).  The imposed flux is known exactly,
  :math:`j = \Delta/(2 t A)` with :math:`\Delta` the transferred momentum (energy),
  :math:`A = V/L_y` (a length in 2D) and the factor 2 for the two periodic paths;
  the response is the slope of the layer profile of :math:`v_x` (of
  :math:`kT = 2\langle ke\rangle/d`), fitted in both halves away from the swap layers:
  :math:`\eta = j / (\partial v_x/\partial y)`, :math:`\kappa = j / (\partial T/\partial y)`.
* :func:`homogeneous_shear`: planar shear by ``fix deform ... remap v`` with
  ``fix nvt/sllod`` or with ``fix nvt`` on the peculiar velocities (no SLLOD term), and
  an energy ledger [2].  Finding (LAMMPS 2025.7.22): LAMMPS keeps lab-frame velocities,
  for which exact SLLOD planar shear is just Newton's equation; ``fix nvt/sllod`` adds
  the SLLOD term :math:`-\dot\gamma v_y` on top, so it integrates
  :math:`\dot p_x = F_x - 2\dot\gamma p_y`.  The ledger shows the surplus energy equal
  to the kinetic-stress work :math:`\dot\gamma V\int(-P^K_{xy})dt` to 0.1%-7%, and the
  measured viscosity is :math:`\eta` plus the Green-Kubo cross integral of the stress
  with its kinetic part (:meth:`md.transport.CurrentSeries.viscosity_kinetic_cross`).
  Trust the ``fix nvt`` variant, which agrees with Green-Kubo and Muller-Plathe.

References
----------
1. F. Muller-Plathe, Phys. Rev. E 59, 4894 (1999), doi:10.1103/PhysRevE.59.4894;
   J. Chem. Phys. 106, 6082 (1997), doi:10.1063/1.473271
2. D. J. Evans and G. P. Morriss, *Statistical Mechanics of Nonequilibrium Liquids*,
   2nd ed. (Cambridge, 2008), sec. 6.3 (SLLOD planar Couette flow is Newton's
   equation in the laboratory frame), doi:10.1017/CBO9780511535307
"""

from __future__ import annotations

import tempfile
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from hybrid.core.checks import at_least, one_of, require

from .md import build_lammps

QUANTITIES = ("viscosity", "conductivity")


def _run(lmp, steps: int, segment: int, bar) -> None:
    """``run`` in chunks of ``segment`` steps (one setup; later chunks ``pre no``) for the bar."""
    done, pre = 0, "yes"
    while done < steps:
        chunk = min(segment, steps - done)
        lmp.command(f"run {chunk} pre {pre} post no")
        pre = "no"
        done += chunk
        bar.update(chunk)


@contextmanager
def _session(state, potential, style: str, dt: float, steps: int, desc: str, progress: bool):
    """``(lmp, bar, tmp)``: LAMMPS on ``state``, a progress bar over ``steps`` and a scratch folder
    for its output files, all closed (removed) on leaving, whatever happens inside."""
    from hybrid.core.progress import progress_bar

    lmp = build_lammps(state, potential, style, dt=dt)
    bar = progress_bar(steps, desc, "step", progress, leave=False)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            yield lmp, bar, Path(tmp)
    finally:
        bar.close()
        lmp.close()


def _nve(lmp) -> None:
    lmp.command("fix nve all nve")


def nve_currents(state, potential, steps: int, sample_every: int = 10, dt: float = 0.002,
                 style: str = "table", progress: bool = False, segment: int = 50_000):
    """LAMMPS NVE run from ``state``: pressure tensor and heat current every ``sample_every``.

    ``style='table'`` (default) is ten times faster than ``'lepton'`` here, with a
    pair-force error of 8e-7 of the peak force (:func:`hybrid.lammps.md.table_force_error`).
    Returns a :class:`md.transport.CurrentSeries` (``t`` from 0 at the start).
    """
    from md.transport import CurrentSeries

    if steps < sample_every or sample_every < 1:
        raise ValueError(f"steps: must be >= sample_every = {sample_every} >= 1, got {steps}")
    n, dim, volume = state.n, state.dim, state.box.volume
    with _session(state, potential, style, dt, steps, f"LAMMPS NVE ({style})", progress) as (lmp, bar, tmp):
        _nve(lmp)
        out = tmp / "currents.txt"
        lmp.commands_list([
            "compute ptens all pressure thermo_temp", "compute kea all ke/atom",
            "compute pea all pe/atom", "compute sa all stress/atom NULL virial",
            "compute flux all heat/flux kea pea sa",
            f"fix samples all ave/time {sample_every} 1 {sample_every} c_ptens[*] c_flux[1] "
            f'c_flux[2] c_flux[3] c_ke c_vir[*] start 1 file {out} format " %.17g"'])
        _run(lmp, steps, segment, bar)
        lmp.command("unfix samples")
        data = np.atleast_2d(np.loadtxt(out, comments="#"))
    step, p6, flux, ke, w6 = data[:, 0], data[:, 1:7], data[:, 7:10], data[:, 10], data[:, 11:17]
    if not np.all(np.isfinite(data)):
        raise RuntimeError(f"LAMMPS gave non-finite pressure or heat flux (dt={dt}); reduce dt")
    full, vir = _tensor(p6, dim), _tensor(w6, dim)
    return CurrentSeries(step * dt, full, full - vir, flux[:, :dim], 2.0 * ke / (dim * n), n,
                         volume, sample_every * dt)


def _tensor(p6: np.ndarray, dim: int) -> np.ndarray:
    """LAMMPS's (xx, yy, zz, xy, xz, yz) columns (ns, 6) as tensors (ns, dim, dim)."""
    full = np.stack([p6[:, [0, 3, 4]], p6[:, [3, 1, 5]], p6[:, [4, 5, 2]]], axis=1)
    return full[:, :dim, :dim]


@dataclass(frozen=True)
class MullerPlathe:
    """A Muller-Plathe result: coefficient ``value +/- err`` from flux over gradient.

    ``gradient`` is :math:`\\partial v_x/\\partial y` (viscosity) or
    :math:`\\partial T/\\partial y` (conductivity) [1/time or 1/sigma] between the bottom
    and the middle layer (positive: the middle layer receives the momentum or energy);
    ``flux`` the magnitude of the imposed momentum or energy flux; ``kT`` the mean thermal
    temperature (kinetic energy of the mean streaming profile removed); ``profile`` the
    mean layer profile at layer centres ``y``.
    """

    quantity: str
    swap_every: int
    value: float
    err: float
    gradient: float
    gradient_err: float
    flux: float
    kT: float
    n: int
    steps: int
    dt: float
    nbins: int
    y: np.ndarray
    profile: np.ndarray

    def todict(self) -> dict:
        out = asdict(self)
        out["y"], out["profile"] = self.y.tolist(), self.profile.tolist()
        return out


def _read_chunks(path: Path, nbins: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``fix ave/chunk`` file -> (steps (ns,), counts (ns, nbins), values (ns, nbins))."""
    rows = [line.split() for line in path.read_text().splitlines() if line and line[0] != "#"]
    block = nbins + 1
    ns = len(rows) // block
    steps = np.array([float(rows[s * block][0]) for s in range(ns)])
    table = np.array([[float(v) for v in rows[s * block + 1 + b]] for s in range(ns)
                      for b in range(nbins)]).reshape(ns, nbins, -1)
    return steps, table[:, :, 2], table[:, :, 3]


def _half_slopes(y: np.ndarray, q: np.ndarray, nbins: int) -> np.ndarray:
    """Profile slope per sample: mean of the rising and (minus) the falling half.

    Each half is fitted away from the swap layers (layer 0 and ``nbins/2``) and
    their neighbours.
    """
    h = nbins // 2
    out = np.zeros(q.shape[0])
    for sign, idx in ((1.0, np.arange(2, h - 1)), (-1.0, np.arange(h + 2, nbins - 1))):
        yc = y[idx] - y[idx].mean()
        out += 0.5 * sign * ((q[:, idx] - q[:, idx].mean(axis=1, keepdims=True)) * yc).sum(axis=1) \
            / (yc * yc).sum()
    return out


def muller_plathe(state, potential, quantity: str, swap_every: int, steps: int, equil: int,
                  nbins: int = 20, sample_every: int = 100, n_blocks: int = 20, dt: float = 0.002,
                  style: str = "table", progress: bool = False, segment: int = 50_000) -> MullerPlathe:
    """Muller-Plathe reverse NEMD (module docstring) for ``quantity`` in LAMMPS.

    Parameters
    ----------
    state, potential
        Start (an equilibrated native state) and pair potential.
    quantity : {'viscosity', 'conductivity'}
    swap_every : int
        Steps between swaps: the exchange rate, hence the gradient, is ``1/swap_every``.
    steps, equil : int
        Production steps, and steps with swaps before it to reach the steady state
        (rounded up to a multiple of the sampling interval).
    nbins : int
        Layers along y (even, >= 12); also the swap layers of the fix.
    sample_every, n_blocks : int
        Profile sampling interval (raised to a multiple of ``swap_every``, when LAMMPS
        updates the transferred total) and blocks for the error bar.
    """
    one_of("quantity", quantity, QUANTITIES)
    at_least("swap_every", swap_every, 1)
    require("nbins", nbins >= 12 and nbins % 2 == 0, "even and >= 12", nbins)
    at_least("sample_every", sample_every, 1)
    require("steps", steps >= n_blocks * 4 * np.lcm(sample_every, swap_every),
            f">= {n_blocks * 4} sampling intervals lcm(sample_every, swap_every)", steps)
    at_least("equil", equil, 0)
    n, dim, volume = state.n, state.dim, state.box.volume
    area = volume / float(state.box.lengths[1])
    every = int(np.lcm(sample_every, swap_every))
    equil = -(-equil // every) * every  # production starts on a sampling step
    swap = (f"fix mp all viscosity {swap_every} x y {nbins}" if quantity == "viscosity"
            else f"fix mp all thermal/conductivity {swap_every} y {nbins}")
    value = "vx" if quantity == "viscosity" else "c_kea"
    with _session(state, potential, style, dt, equil + steps, f"LAMMPS Muller-Plathe {quantity} /{swap_every}",
                  progress) as (lmp, bar, tmp):
        _nve(lmp)
        lmp.commands_list(["compute kea all ke/atom", swap,
                           f"compute layers all chunk/atom bin/1d y lower {1.0 / nbins!r} units reduced"])
        _run(lmp, equil, segment, bar)
        prof, totals = tmp / "profile.txt", tmp / "totals.txt"
        lmp.commands_list([
            f"fix prof all ave/chunk {every} 1 {every} layers {value} "
            f'file {prof} format " %.17g"',
            f"fix totals all ave/time {every} 1 {every} f_mp c_ke "
            f'file {totals} format " %.17g"'])
        _run(lmp, steps, segment, bar)
        lmp.commands_list(["unfix prof", "unfix totals"])
        steps_p, counts, q = _read_chunks(prof, nbins)
        data = np.atleast_2d(np.loadtxt(totals, comments="#"))
    if not (steps_p[0] == data[0, 0] == equil and steps_p.size == data.shape[0]):
        raise RuntimeError("LAMMPS profile and totals samples are not aligned with the production start")
    transferred, ke = data[:, 1], data[:, 2]
    ly = float(state.box.lengths[1])
    y = (np.arange(nbins) + 0.5) * ly / nbins
    response = q if quantity == "viscosity" else 2.0 * q / dim
    # streaming energy from the mean profile (the instantaneous one carries kT/2 per layer of noise)
    k_flow = (0.5 * float(state.m[0]) * (counts.mean(axis=0) * q.mean(axis=0) ** 2).sum()
              if quantity == "viscosity" else 0.0)
    slopes = _half_slopes(y, response, nbins)
    # the first sample is the production start: differences of the cumulative transfer
    rate = np.diff(transferred) / (every * dt * 2.0 * area)
    slopes = slopes[1:]
    nb = rate.size // n_blocks
    fb = rate[: nb * n_blocks].reshape(n_blocks, nb).mean(axis=1)
    gb = slopes[: nb * n_blocks].reshape(n_blocks, nb).mean(axis=1)
    # the fixes count the transfer with opposite signs; the middle layer always gains, so the
    # gradient from layer 0 to the middle is positive in a sound run
    flux, grad = abs(float(fb.mean())), float(gb.mean())
    coef = flux / grad
    rel = (np.abs(fb) / flux - gb / grad).std(ddof=1) / np.sqrt(n_blocks)
    kT = float((2.0 * (ke - k_flow) / (dim * n)).mean())
    return MullerPlathe(quantity, swap_every, coef, abs(coef) * float(rel), grad,
                        float(gb.std(ddof=1) / np.sqrt(n_blocks)), flux, kT, n, steps, dt, nbins, y,
                        response.mean(axis=0))


@dataclass(frozen=True)
class HomogeneousShear:
    r"""Steady planar shear at ``rate`` in LAMMPS (``fix deform xy erate``, ``remap v``).

    ``eta = -<P_xy>/rate`` with the kinetic part of the peculiar velocities
    (``compute temp/deform`` bias removed), ``eta_lab`` with the lab velocities
    (``thermo_temp``); ``eta_kinetic = -<P^K_xy>/rate`` is the kinetic part alone.
    Energy ledger over the production run, exact along the trajectory up to the
    time discretisation (a few eps over 80 time units at N = 400, rate 0.1): ``heat`` removed by the Nose-Hoover thermostat (change of its
    energy), ``d_internal`` the change of :math:`H_0 = K_{peculiar} + U`, ``work =
    rate V \int(-P_{xy})dt`` the dissipation of planar shear and ``work_kinetic`` the same
    integral of the kinetic part alone.  ``excess = heat + d_internal - work`` is the
    energy put in beyond planar-shear dissipation: zero for exact shear dynamics.
    ``profile_slope``: fitted :math:`\partial\langle v_x\rangle/\partial y` over ``rate``.
    """

    sllod: bool
    rate: float
    eta: float
    err: float
    eta_lab: float
    eta_lab_err: float
    eta_kinetic: float
    heat: float
    d_internal: float
    work: float
    work_kinetic: float
    profile_slope: float
    kT: float
    n: int
    steps: int
    dt: float

    @property
    def excess(self) -> float:
        return self.heat + self.d_internal - self.work

    def todict(self) -> dict:
        return {**asdict(self), "excess": self.excess}


def homogeneous_shear(state, potential, rate: float, steps: int, equil: int, sllod: bool = True,
                      kT: float = 1.0, tdamp: float = 0.1, sample_every: int = 5, nbins: int = 20,
                      dt: float = 0.002, style: str = "table", progress: bool = False,
                      segment: int = 50_000) -> HomogeneousShear:
    r"""Planar shear of ``state`` in LAMMPS, with ``fix nvt/sllod`` or without the SLLOD term.

    Both start from the linear profile :math:`v_x = \dot\gamma y` (``velocity ramp``) in a
    triclinic box sheared by ``fix deform 1 xy erate rate remap v`` (atoms crossing the
    y boundary change :math:`v_x` by :math:`\pm\dot\gamma L_y`).  ``sllod=True``: ``fix
    nvt/sllod`` (its own ``temp/deform``); ``sllod=False``: ``fix nvt`` thermostatting the
    same ``temp/deform`` peculiar velocities, i.e. Newton's equations in the lab frame
    with Lees-Edwards boundaries.  LAMMPS stores lab-frame velocities, for which exact
    SLLOD planar shear *is* Newton's equation (:math:`m\ddot x = F_x` follows from
    :math:`\dot x = p_x/m + \dot\gamma y`, :math:`\dot p_x = F_x - \dot\gamma p_y`); the
    energy ledger of :class:`HomogeneousShear` shows which dynamics a run integrated.
    ``kT`` is our temperature (:math:`K = (d/2)NkT`); samples every ``sample_every`` steps;
    ``segment`` chunks only the equilibration (the production is one ``run``).
    """
    from hybrid.core.stats import block_average

    from .md import lammps_temperature

    if not (rate > 0 and np.isfinite(rate)):
        raise ValueError(f"rate: must be > 0, got {rate}")
    if steps < 64 * sample_every:
        raise ValueError(f"steps: must be >= {64 * sample_every} (64 samples), got {steps}")
    n, dim, volume = state.n, state.dim, state.box.volume
    ly = float(state.box.lengths[1])
    t_l = lammps_temperature(kT, n, dim)
    with _session(state, potential, style, dt, equil + steps, f"LAMMPS shear {'sllod' if sllod else 'nvt'} {rate}",
                  progress) as (lmp, bar, tmp):
        thermostat = ([f"fix th all nvt/sllod temp {t_l!r} {t_l!r} {tdamp!r}"] if sllod else
                      [f"fix th all nvt temp {t_l!r} {t_l!r} {tdamp!r}", "fix_modify th temp tdef"])
        lmp.commands_list([
            "change_box all triclinic", "compute tdef all temp/deform",
            f"velocity all ramp vx 0.0 {rate * ly!r} y 0.0 {ly!r} sum yes units box",
            f"fix def all deform 1 xy erate {rate!r} remap v", *thermostat,
            "compute ppec all pressure tdef", "compute plab all pressure thermo_temp",
            f"compute layers all chunk/atom bin/1d y lower {1.0 / nbins!r} units reduced"])
        _run(lmp, equil, segment, bar)
        out, prof = tmp / "shear.txt", tmp / "profile.txt"
        lmp.commands_list([
            f"fix s all ave/time {sample_every} 1 {sample_every} c_ppec[4] c_plab[4] c_vir[4] "
            f'f_th c_tdef c_thermo_pe file {out} format " %.17g"',
            f"fix prof all ave/chunk {sample_every * 20} 1 {sample_every * 20} layers vx "
            f'file {prof} format " %.17g"'])
        # one run command: the Nose-Hoover energy f_th jumps at every new run (even with
        # 'pre no'; measured: the ledger's surplus grew sevenfold in 10,000-step chunks)
        _run(lmp, steps, steps, bar)
        lmp.commands_list(["unfix s", "unfix prof"])
        data = np.atleast_2d(np.loadtxt(out, comments="#"))
        _, _, vx = _read_chunks(prof, nbins)
    t = data[:, 0] * dt
    p_pec, p_lab, p_vir, e_th, t_def, u = (data[:, k] for k in range(1, 7))
    eta, eta_lab = block_average(-p_pec / rate), block_average(-p_lab / rate)
    k_pec = 0.5 * (dim * n - dim) * t_def  # temp/deform counts dN - d degrees of freedom
    integral = lambda y: float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))
    y = (np.arange(nbins) + 0.5) * ly / nbins
    slope = np.polyfit(y, vx.mean(axis=0), 1)[0]
    return HomogeneousShear(
        sllod, rate, eta.mean, eta.err, eta_lab.mean, eta_lab.err,
        float(-(p_pec - p_vir).mean() / rate), float(e_th[-1] - e_th[0]),
        float(k_pec[-1] + u[-1] - k_pec[0] - u[0]), rate * volume * integral(-p_pec),
        rate * volume * integral(-(p_pec - p_vir)), float(slope / rate),
        float(t_def.mean() * (dim * n - dim) / (dim * n)), n, steps, dt)
