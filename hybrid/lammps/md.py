r"""The native MD system rebuilt in LAMMPS, for force, energy, virial and EOS cross-checks.

The system is identical to the native one: ``units lj``, ``dimension`` from the
state (2D: a thin periodic slab ``-0.5 < z < 0.5`` with ``fix enforce2d``),
``boundary`` ``p`` along periodic axes and ``f`` (fixed, non-periodic) along
bounded ones, with the box edges of :class:`hybrid.core.box.Box` (origin 0),
``atom_style atomic``, one atom type of the state's mass, atoms created at our
exact positions with our velocities and ids ``1..N`` in our order (so forces
compare index by index).  The pair potential is either

* ``style='lepton'``: ``pair_style lepton`` with the exact expression of the potential
  (:func:`lepton_expression`): the Posch form :math:`100\epsilon(1 - r^2/\sigma^2)^4`,
  truncated-shifted Lennard-Jones, or the Holian-Ravelo spline written piecewise
  with lepton's ``step()``;
* ``style='exact'``: the fastest exact style, ``pair_style lj/cut`` with
  ``pair_modify shift yes`` for Lennard-Jones, ``lepton`` otherwise; or
* ``style='table'``: ``pair_style table linear 2000`` from a file written here with
  ``N 2000 RSQ r_in r_c``: values on a grid uniform in :math:`r^2`, which LAMMPS
  then uses as they are (its internal grid coincides) and interpolates linearly in
  :math:`r^2` for :math:`\phi` and :math:`F/r`.  For the Posch potential
  :math:`F/r = 800\epsilon t^3/\sigma^2` with :math:`t = 1 - r^2/\sigma^2`, so the
  pair-force error is at most
  :math:`r\,\delta^2/8\,\max_{bin}|d^2(F/r)/d(r^2)^2| = 600\,\epsilon\,\delta^2\, r (t + \delta)/\sigma^6`
  (the largest :math:`t` in the bin), :math:`\delta = (r_c^2 - r_{in}^2)/1999`:
  :math:`5.8\times10^{-5}\epsilon/\sigma` near :math:`r = \sigma/\sqrt3`, i.e. 3.0e-7 of the
  peak pair force :math:`190.4\,\epsilon/\sigma`; the pair-energy error is at most
  :math:`150\,\epsilon\,\delta^2 (t + \delta)^2 \le 3.8\times10^{-5}\epsilon`
  (:func:`table_force_error` measures the force error; ``tests/test_lammps.py`` checks
  LAMMPS's own table forces against the bound).

Neighbours: ``neighbor 0.3 bin`` and ``neigh_modify every 1 delay 0 check yes``
(rebuild as soon as an atom has moved more than skin/2, the native policy).
Integration: ``fix nvk`` (Zhang's Gaussian-isokinetic splitting, the scheme of
:class:`md.GaussianIsokinetic`, without its final rescale).  ``fix nvk`` divides by
:math:`\sum F^2`, so it gives NaN when all forces vanish: a perfect lattice, and also
the jittered lattice of :func:`md.lattice_state` below rho = 1 (spacing
:math:`a > 1.07\sigma`, no pair inside the cutoff).  :func:`start_isokinetic` therefore
advances a force-free start by free flight (``fix nve``, identical to the isokinetic
equations while :math:`F = 0`) up to the first contact, restores :math:`K` exactly
(``velocity all scale``) and only then switches on ``fix nvk``.

Conventions: LAMMPS's ``temp`` counts :math:`dN - d` degrees of freedom, so the
state with the paper's :math:`K = N kT` (2D) has ``T_lammps = N kT/(N - 1)``
(:func:`lammps_temperature`).  We compare energies and pressures through
:math:`K`, :math:`U` and the virial, never through LAMMPS's temperature.
LAMMPS's virial-only pressure tensor is :math:`W_{ab}/V` with
:math:`W_{ab} = \sum_{pairs} F_a d_b`, the native convention.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from . import new_lammps
from .parallel import bcast, collective, world

#: Verlet skin [sigma], the native default.
SKIN = 0.3
#: Points of the ``pair_style table`` grid (uniform in r^2).
TABLE_POINTS = 2000
#: Inner end of the table [sigma]; LAMMPS stops with an error for a pair closer than
#: this (phi(0.01) = 99.96 eps: never reached at the temperatures studied).
TABLE_INNER = 0.01
#: Inner end of the table for the Lennard-Jones forms [sigma]: their r^-12 core makes a
#: table from 0.01 sigma useless; phi(0.75 sigma) = 104 eps is never reached in a solid.
TABLE_INNER_LJ = 0.75


def table_inner(potential) -> float:
    """Inner end of the LAMMPS table of ``potential`` [sigma units of the potential]."""
    from md.potentials import HOLIAN_LJ, LJ

    if potential.kind in (LJ, HOLIAN_LJ):
        return TABLE_INNER_LJ * float(potential.params[1])
    return TABLE_INNER
STYLES = ("exact", "lepton", "table")
#: ``pair_style`` of LAMMPS's production runs (the crack of :mod:`hybrid.crack`, the MD zone
#: of :mod:`hybrid.lammps.zone`): the table.  ``lepton`` is exact but slower: twice the
#: table's time per atom and a fixed cost of about 0.2 ms of CPU a step in the PyPI build,
#: which dominates small systems (Posch, CPU per step: 215 against 9 us for 200 atoms,
#: 1.36 against 0.61 ms for 10,000, measured side by side).  The table's pair force is
#: within 3.0e-7 of its peak for Posch; for the Holian-LJ spline within 3.5e-5 of its peak
#: (at 0.75 sigma) and 4e-4 eps/sigma beyond r = sigma, its energy within 2.3e-5 eps there
#: (:func:`table_force_error`, :func:`table_model`).
RUN_STYLE = "table"


def lammps_temperature(kT: float, n: int, dim: int = 2) -> float:
    """LAMMPS's ``temp`` for our kinetic temperature: :math:`dNkT/(dN - d)` (``dN - d`` dof)."""
    return dim * n * kT / (dim * n - dim)


def posch_expression(epsilon: float, sigma: float) -> str:
    """Lepton expression of the Posch potential ``100 eps (1 - r^2/sigma^2)^4`` (numbers exact)."""
    return f"{100.0 * epsilon!r}*(1-r^2/{sigma * sigma!r})^4"


def _lj_expression(epsilon: float, sigma: float) -> str:
    return f"{4.0 * epsilon!r}*(({sigma!r}/r)^12-({sigma!r}/r)^6)"


def lepton_expression(potential) -> str:
    """Lepton expression of an analytic potential of :mod:`md.potentials` (numbers exact).

    Lennard-Jones: the LJ form minus its value at r_c; Holian-Ravelo:
    ``step(r_s - r) * LJ + (1 - step(r_s - r)) * (A (r_c - r)^2 + B (r_c - r)^3)``
    (``step(x) = 1`` for ``x >= 0``).  Lepton differentiates it analytically.
    """
    from md.potentials import HOLIAN_LJ, LJ, POSCH

    p = [float(v) for v in potential.params]
    if potential.kind == POSCH:
        return posch_expression(p[0], p[1])
    if potential.kind == LJ:
        return f"{_lj_expression(p[0], p[1])}-({p[7]!r})"
    if potential.kind == HOLIAN_LJ:
        rs, rc, a, b = float(np.sqrt(p[7])), p[2], p[8], p[9]
        return (f"step({rs!r}-r)*{_lj_expression(p[0], p[1])}"
                f"+(1-step({rs!r}-r))*(({a!r})*({rc!r}-r)^2+({b!r})*({rc!r}-r)^3)")
    raise ValueError(f"style: 'lepton' needs the Posch potential or a Lennard-Jones form "
                     f"(posch, lj, holian-lj), got {potential.name!r}; use style='table'")


def table_grid(r_cut: float, n_points: int = TABLE_POINTS, r_inner: float = TABLE_INNER) -> np.ndarray:
    """Distances of the table, uniform in ``r^2`` from ``r_inner^2`` to ``r_cut^2``."""
    return np.sqrt(np.linspace(r_inner * r_inner, r_cut * r_cut, n_points))


def write_table(path: Path, potential, n_points: int = TABLE_POINTS,
                r_inner: float | None = None) -> str:
    """Write a LAMMPS ``pair_style table`` file of ``potential`` (``RSQ`` grid); return its keyword.

    ``r_inner`` defaults to :func:`table_inner`.
    """
    r_inner = table_inner(potential) if r_inner is None else r_inner
    r = table_grid(potential.r_cut, n_points, r_inner)
    phi, force = potential(r)
    header = (f"# {potential.name} pair potential, {n_points} points uniform in r^2 (hybrid.lammps.md)"
              f"\n\nPAIR\nN {n_points} RSQ {r_inner!r} {potential.r_cut!r}\n")
    rows = np.column_stack([np.arange(1, n_points + 1), r, phi, force])
    np.savetxt(path, rows, fmt=["%d", "%.17g", "%.17g", "%.17g"], header=header, comments="")
    return "PAIR"


def table_model(potential, r: np.ndarray, n_points: int = TABLE_POINTS,
                r_inner: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(phi, F)`` at ``r`` as LAMMPS's linear table computes them: linear in ``r^2`` for
    ``phi`` and ``F/r`` between the grid values of :func:`table_grid`."""
    r_inner = table_inner(potential) if r_inner is None else r_inner
    grid = table_grid(potential.r_cut, n_points, r_inner)
    phi_k, f_k = potential(grid)
    r = np.asarray(r, dtype=np.float64)
    r2 = r * r
    phi = np.interp(r2, grid * grid, phi_k)
    f = r * np.interp(r2, grid * grid, f_k / grid)
    outside = r >= potential.r_cut
    return np.where(outside, 0.0, phi), np.where(outside, 0.0, f)


def table_force_error(potential, n_points: int = TABLE_POINTS, r_inner: float | None = None,
                      samples: int = 200_001) -> tuple[float, float]:
    """Largest pair-force error of the linear table against the exact potential.

    Returns ``(max |F_table - F|, max |F_table - F| / max |F|)`` over
    ``r_inner <= r <= r_cut`` sampled at ``samples`` points.
    """
    r_inner = table_inner(potential) if r_inner is None else r_inner
    r = np.linspace(r_inner, potential.r_cut, samples)
    exact = potential(r)[1]
    err = np.abs(table_model(potential, r, n_points, r_inner)[1] - exact)
    return float(err.max()), float(err.max() / np.abs(exact).max())


def _check_state(state) -> None:
    if state.dim not in (2, 3):
        raise ValueError(f"dim: must be 2 or 3 for LAMMPS, got {state.dim}")
    if not np.all(state.m == state.m[0]):
        raise ValueError("m: the LAMMPS bridge needs equal masses (one atom type)")
    bounded = ~state.box.periodic
    inside = (state.x >= 0.0) & (state.x < state.box.lengths)
    if not inside[:, bounded].all():
        raise ValueError("x: along bounded axes every atom must lie inside [0, L) for LAMMPS "
                         "(boundary f loses atoms outside the box)")


def _pair_commands(potential, style: str, workdir: Path) -> list[str]:
    from md.potentials import LJ

    rc = float(potential.r_cut)
    if style == "exact" and potential.kind == LJ:
        eps, sigma = float(potential.params[0]), float(potential.params[1])
        return [f"pair_style lj/cut {rc!r}", f"pair_coeff * * {eps!r} {sigma!r} {rc!r}",
                "pair_modify shift yes"]
    if style in ("exact", "lepton"):
        return [f"pair_style lepton {rc!r}",
                f'pair_coeff * * "{lepton_expression(potential)}" {rc!r}']
    path = workdir / "pair.table"
    keyword = write_table(path, potential)
    return [f"pair_style table linear {TABLE_POINTS}", f"pair_coeff * * {path} {keyword} {rc!r}"]


def build_lammps(state, potential, style: str = "lepton", dt: float = 0.002, skin: float = SKIN,
                 threads: int = 1, shrink: bool = False):
    """A LAMMPS instance holding ``state`` with ``potential``, time step ``dt``, no integrator yet.

    See the module docstring for the settings; :func:`start_isokinetic` adds ``fix nvk``.  Computes defined: ``vir``
    (``pressure NULL virial``: :math:`W_{ab}/V`) and ``ke`` (:math:`\\sum m v^2/2`);
    ``thermo_pe`` is LAMMPS's own.  ``shrink``: bounded axes are shrink-wrapped with the
    box as minimum (``boundary m``) instead of fixed (``f``, where an atom that leaves is an
    error), for walls that let an atom stand one step beyond them.  Inside a collective call
    (``mpirun``) the atoms are rank 0's and LAMMPS spreads them over the ranks.  The caller
    closes the instance (``lmp.close()``).
    """
    if style not in STYLES:
        raise ValueError(f"style: must be one of {', '.join(STYLES)}, got {style!r}")
    if not (dt > 0 and np.isfinite(dt)):
        raise ValueError(f"dt: must be > 0, got {dt}")
    if not skin > 0:
        raise ValueError(f"skin: must be > 0, got {skin}")
    _check_state(state)
    n, dim = state.n, state.dim
    lengths = [float(a) for a in state.box.lengths] + ([1.0] if dim == 2 else [])
    lo_z = 0.0 if dim == 3 else -0.5
    lmp = new_lammps(threads)
    try:
        lmp.commands_list([
            "units lj", f"dimension {dim}", "atom_style atomic", "atom_modify map array",
            "boundary " + " ".join("p" if p else "m" if shrink else "f" for p in state.box.periodic)
            + (" p" if dim == 2 else ""),
            f"region box block 0 {lengths[0]!r} 0 {lengths[1]!r} {lo_z!r} {lo_z + lengths[2]!r}",
            "create_box 1 box", f"mass 1 {float(state.m[0])!r}"])
        x = np.zeros((n, 3))
        v = np.zeros((n, 3))
        x[:, :dim] = state.box.wrap(state.x)
        v[:, :dim] = state.v
        x, v = bcast((x, v))  # every rank passes the same atoms; each keeps those in its domain
        created = lmp.create_atoms(n, np.arange(1, n + 1), np.ones(n, dtype=np.int32),
                                   x.ravel(), v.ravel())
        if created != n:
            raise RuntimeError(f"LAMMPS created {created} of {n} atoms")
        with tempfile.TemporaryDirectory() as tmp:  # LAMMPS reads the table in pair_coeff
            lmp.commands_list(_pair_commands(potential, style, Path(tmp)))
        lmp.commands_list([
            f"neighbor {skin!r} bin", "neigh_modify every 1 delay 0 check yes",
            f"timestep {dt!r}"] + (["fix 2d all enforce2d"] if dim == 2 else []) + [
            "compute vir all pressure NULL virial", "compute ke all ke",
            "thermo_style custom step pe c_ke c_vir c_vir[1] c_vir[2] c_vir[4]"])
    except Exception:
        lmp.close()
        raise
    return lmp


def _gather(lmp, name: str, dim: int) -> np.ndarray:
    """Per-atom vector ``name`` (x, v, f) ordered by atom id, shape (n, dim)."""
    data = np.ctypeslib.as_array(lmp.gather_atoms(name, 1, 3))
    return data.reshape(-1, 3)[:, :dim].copy()


def run(lmp, command: str, hint: str) -> None:
    """``command`` (a LAMMPS ``run``); an error inside it, an unstable run, becomes
    :class:`md.simulation.SimulationUnstable` naming LAMMPS's step, its message and ``hint``
    (what to change).  An error that one MPI rank met alone ends the job (:func:`hybrid.lammps.parallel.abort`).
    """
    try:
        lmp.command(command)
    except Exception as exc:
        from md.simulation import SimulationUnstable

        from .parallel import abort, in_collective

        text = str(exc.args[0]) if exc.args else str(exc)
        message = f"LAMMPS step {int(lmp.extract_global('ntimestep'))}: {text.splitlines()[0]}; {hint}"
        if type(exc).__name__ == "MPIAbortException" and in_collective():
            abort(message)
        raise SimulationUnstable(message) from None


def total_energy(lmp) -> tuple[float, float]:
    """Potential and kinetic energy of all atoms (totals, not per atom) where the last run ended."""
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR

    return (float(lmp.extract_compute("thermo_pe", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)),
            float(lmp.extract_compute("ke", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)))


def _virial(lmp, dim: int, volume: float) -> np.ndarray:
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

    p = lmp.numpy.extract_compute("vir", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR)  # xx yy zz xy xz yz
    t = np.array([[p[0], p[3], p[4]], [p[3], p[1], p[5]], [p[4], p[5], p[2]]])
    return t[:dim, :dim] * volume


def start_isokinetic(lmp, state, max_steps: int) -> int:
    """Switch on ``fix nvk``, first leaving a force-free start by free flight if needed.

    If all forces vanish, runs ``fix nve`` (exact isokinetic motion while F = 0) until
    the first step with a non-zero force, at most ``max_steps``, then rescales the
    velocities to the kinetic energy of ``state`` (``velocity all scale`` at LAMMPS's
    temperature :math:`2K/(dN - d)`).  Returns the number of steps taken.
    """
    lmp.command("run 0 post no")
    if lmp.get_thermo("fnorm") == 0.0:
        lmp.commands_list(["fix free all nve", "variable fnorm equal fnorm",
                           "fix contact all halt 1 v_fnorm > 0.0 error continue",
                           f"run {max_steps} post no", "unfix contact", "unfix free"])
    steps = int(lmp.extract_global("ntimestep"))
    if steps < max_steps:
        if steps:
            t_lammps = lammps_temperature(state.kT(), state.n, state.dim)
            lmp.command(f"velocity all scale {t_lammps!r}")
        lmp.command("fix nvk all nvk")
    return steps


def lammps_compute(state, potential, style: str = "lepton") -> tuple[float, np.ndarray, np.ndarray]:
    """Potential energy, forces (n, dim) in our atom order and virial tensor (dim, dim) from LAMMPS.

    The virial is :math:`W_{ab} = \\sum_{pairs} F_a d_b`, as :meth:`md.Simulation.compute`.
    """
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR

    lmp = build_lammps(state, potential, style)
    try:
        lmp.command("run 0")
        u = float(lmp.extract_compute("thermo_pe", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR))
        f = _gather(lmp, "f", state.dim)
        w = _virial(lmp, state.dim, state.box.volume)
    finally:
        lmp.close()
    return u, f, w


@collective
def run_isokinetic_series(p, progress: bool = False, style: str = "lepton",
                          segment: int = 2_000) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """LAMMPS isokinetic run of state point ``p`` (:class:`hybrid.eos.point.PointParams`).

    Starts from the native initial state ``md.lattice_state(p.n, p.rho, p.kT, seed=p.seed)``,
    runs ``p.equil`` steps, then ``p.steps`` steps sampled every ``p.sample_every`` by
    ``fix ave/time`` (full precision, to a temporary file).  Returns the series
    ``P = 2K/(dV) + tr(W)/(dV)`` (kinetic part with LAMMPS's own :math:`K = \\sum m v^2/2`,
    which ``fix nvk`` holds at the initial :math:`N kT`), ``E = (K + U)/N`` and ``U/N``.

    Collective (:mod:`hybrid.lammps.parallel`): under ``mpirun -np K`` every rank takes part
    and LAMMPS spreads the atoms; rank 0 (where LAMMPS writes the samples) gets the series,
    the other ranks None.
    """
    from hybrid.core.progress import progress_bar

    from md import lattice_state
    from md.simulation import SimulationUnstable

    state = lattice_state(p.n, p.rho, p.kT, seed=p.seed)
    n, dim, volume = state.n, state.dim, state.box.volume
    every = p.sample_every
    lmp = build_lammps(state, p.make_potential(), style, dt=p.dt)
    root = world().root
    bar = progress_bar(p.equil + p.steps, f"LAMMPS ({style})", "step", progress and root, leave=False)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "samples.txt"
            lmp.command(f"fix samples all ave/time {every} 1 {every} c_thermo_pe c_ke c_vir "
                        f'start {p.equil} file {out} format " %.17g"')
            total = p.equil + p.steps
            done = start_isokinetic(lmp, state, total)
            bar.update(done)
            pre = "yes"
            while done < total:  # one setup; later chunks keep fix nvk's K target (pre no)
                chunk = min(segment, total - done)
                run(lmp, f"run {chunk} pre {pre} post no", f"reduce --dt (now {p.dt:g})")
                pre = "no"
                done += chunk
                bar.update(chunk)
            lmp.command("unfix samples")
            data = np.atleast_2d(np.loadtxt(out, comments="#")) if root else None
    finally:
        bar.close()
        lmp.close()
    if not root:
        return None
    step, u, k, w = data[:, 0], data[:, 1], data[:, 2], data[:, 3]
    keep = step > p.equil  # ave/time also samples step p.equil itself
    u, k, w = u[keep], k[keep], w[keep]
    bad = ~np.isfinite(u + k + w)
    if bad.any():
        raise SimulationUnstable(
            f"step {int(step[keep][bad][0])}: LAMMPS gave non-finite energy or pressure "
            f"(dt={p.dt}); reduce --dt or check the initial state")
    return 2.0 * k / (dim * volume) + w, (k + u) / n, u / n
