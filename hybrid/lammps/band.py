r"""The atoms of the solid handshake in LAMMPS: the engine seam of :class:`coupling.solid_band.SolidBand`.

``hybrid demo wave-transmission | solid-patch | coupled-crack --engine lammps`` build the band with
``atoms=LammpsBand(style)`` instead of :class:`coupling.solid_band.NativeAtoms`; the SPH, the bridge
(:mod:`coupling.bridging`), the r-RESPA step and the ledger of :class:`coupling.solid_band.SolidBand` do not
change.  LAMMPS holds every atom (``fix nve``, its neighbour lists and, under ``mpirun -np K``, its
domain decomposition); the band's own physics enters each MD sub-step through ``fix external``
(:class:`BandHook`, :mod:`hybrid.lammps.hook`).

**What LAMMPS is told.**  The native sub-step (:func:`coupling.solid_band.md_substeps`) is velocity Verlet
on :math:`\mathbf a = M_{eff}^{-1}(\mathbf f_c + \mathbf g)`: :math:`\mathbf f_c` the weighted pair forces
(:func:`md.forces.weighted_pair_forces`, pair weights :math:`\bar c_{ij} = (c_i + c_j)/2`), :math:`\mathbf g` the
SPH's generalized force, :math:`M_{eff}` the slaved particles' inertia (:func:`coupling.bridging.accelerate`).
LAMMPS's ``f`` holds the unweighted pair forces :math:`\mathbf f`; the two differ only for pairs with an
atom of weight :math:`c < 1`, and :math:`M_{eff}^{-1}` differs from :math:`m^{-1}` only on the atoms the hats
reach (the *coupled* atoms, the bridge's rows; ``SolidBand.coupled``).  So each step, in ``post_force``,
the coupled atoms' ids, positions and pair forces are gathered onto rank 0
(:func:`hybrid.lammps.parallel.gather_rows`), which evaluates with the native kernels

.. math::
    \mathbf f_c = \mathbf f + [\mathbf f_c - \mathbf f]_{coupled},\qquad
    \mathbf f^{ext} = m\,M_{eff}^{-1}(\mathbf f_c + \mathbf g) - \mathbf f,

the bracket one :func:`md.forces.weighted_pair_forces` call over the coupled atoms alone with the weights
:math:`c - 1` (the weighted sum is linear in the weights: its pairs carry :math:`\bar c - 1`, zero where
both atoms have :math:`c = 1`; every pair with :math:`\bar c < 1` lies among the coupled atoms, checked at
the start: the atoms outside are :math:`c = 1` and further than the cutoff plus skin from any
:math:`c < 1` atom; its neighbour list follows the native skin rule, :func:`md.simulation.skin_list`, on
the unwrapped positions), and scatters :math:`\mathbf f^{ext}` back.  LAMMPS's own velocity Verlet then integrates exactly the native
accelerations; the atoms away from the coupling zones move by LAMMPS alone.  The energy is
:math:`U_c = U + [U_c - U]_{coupled}` (LAMMPS's ``pe`` and the same call).  Each ``run`` of a
sub-cycle begins with LAMMPS's setup, whose ``post_force`` applies the new :math:`\mathbf g`, as the
native sub-cycle's first acceleration does.

**The ledger's books** (``path``, the seam's; :func:`coupling.solid_band.md_substeps` natively): the weighted
pair forces' trapezoid work along the sub-steps' path and the change of the kicks' kinetic offset.  The
hook sees each step's force with the half-step velocity :math:`\mathbf v^{k-1/2}` (and the setup's with
:math:`\mathbf v^0`), so it sums the trapezoid by the powers it sees,
:math:`\sum_k \tfrac h2\mathbf f^k\cdot(\mathbf v^{k-1/2} + \mathbf v^{k+1/2})` with
:math:`\mathbf v^{k+1/2} = \mathbf v^{k-1/2} + h\mathbf a^k` (the first and last halves apart), each rank over its
own atoms and rank 0 over the coupled ones, no atom's history kept (LAMMPS moves atoms between ranks).

**What crosses per SPH step.**  Only the coupled atoms: their velocities for the damping, the SPH's
kicks and the slaved velocities (gathered onto rank 0 by id, and broadcast back), their positions for
the slaved SPH particles; the weighted kinetic energy is a sum over each rank's own atoms.  Every atom
crosses only where a caller asks for all of them (``x``, ``v``, :meth:`LammpsAtoms.site_energies`,
:meth:`LammpsAtoms.pair_list`: the wave regions' energies, the crack's tip and bonds, the patch tests'
tractions, a checkpoint, :func:`coupling.patch.relax`'s velocity scaling).  Positions from LAMMPS are wrapped
into its box; the band's are unwrapped, taken to the nearest image of the reference lattice along a
periodic x (a solid's displacements are a small fraction of the width).

Why rank 0 for the coupling and the correction, and not every rank on its own atoms with ghosts:
:math:`M_{eff}^{-1}` is a global (banded) solve over the coupled atoms, so their forces meet somewhere
each step anyway; the SPH lives on rank 0 (:mod:`hybrid.lammps.parallel`).

Round-off: the forces are the native ones to round-off (``pair_style lepton`` exact, the correction a
difference of two sums), so at kT = 0 a band follows the native trajectory as long as that round-off
stays small (``tests/test_lammps_band.py``).  Checkpoints resume statistically only
(:meth:`LammpsAtoms.get_state`: positions and velocities; LAMMPS's lists and per-rank order are rebuilt),
as with :class:`hybrid.lammps.zone.LammpsZone`.
"""

from __future__ import annotations

import numpy as np

from coupling.bridging import accelerate
from hybrid.core.neighbours import cell_plan, pair_rows
from md.forces import weighted_pair_forces
from md.simulation import SimulationUnstable, skin_list

from .hook import StepHook
from .md import RUN_STYLE, _gather, build_lammps, run, total_energy
from .parallel import CollectiveObject, RootOnly, allreduce_sum, collective_method, gather_rows, scatter_rows, world


class LammpsBand:
    """The factory :class:`coupling.solid_band.SolidBand` takes as ``atoms``: LAMMPS with ``style``
    (:func:`hybrid.lammps.md.build_lammps`; ``lepton`` is exact, ``table`` the production style)."""

    coupled_only = True

    def __init__(self, style: str = RUN_STYLE):
        self.style = style

    def __call__(self, **kw) -> "LammpsAtoms":
        return LammpsAtoms(style=self.style, **{**kw, "ops": RootOnly(kw["ops"])})


class BandHook(StepHook):
    """The weighted forces, the SPH's force and the effective mass inside LAMMPS's steps (module docstring)."""

    def __init__(self, lmp, atoms: "LammpsAtoms"):
        self.atoms = atoms
        super().__init__(lmp, 2, fix_id="band")

    def setup(self, tag, x, v, f, fext) -> None:
        self.atoms._apply(tag, x, v, f, fext, 0)

    def step(self, step, tag, x, v, f, fext) -> None:
        self.atoms._apply(tag, x, v, f, fext, 2 if step == self.atoms._end else 1)


class LammpsAtoms(CollectiveObject):
    """The band's atoms in LAMMPS (module docstring; the seam's members: :class:`coupling.solid_band.NativeAtoms`).

    Collective (:mod:`hybrid.lammps.parallel`): built on every rank, every method runs on every rank and
    answers on rank 0, where the band is.  ``index``: the coupled atoms (band order); ``ops`` (rank 0's)
    the bridge's operators over them.
    """

    def __init__(self, X, v, c, mu, side, box, potential, dt, skin, index, ops, style: str = RUN_STYLE):
        from md.state import MDState

        X = np.array(X, dtype=np.float64)
        self.n = n = len(X)
        self.X, self.c, self.mu = X, np.asarray(c, dtype=np.float64), np.asarray(mu, dtype=np.float64)
        self.box, self.pot, self.dt, self.skin = box, potential, float(dt), float(skin)
        self.index = np.asarray(index, dtype=np.int64)
        self.ops = ops.value
        outside = np.ones(n, bool)
        outside[self.index] = False
        if np.any(self.c[outside] != 1.0) or np.any(self.mu[outside] != 1.0):
            raise ValueError("atoms: LAMMPS needs weight 1 and unit mass on every atom the hats do not reach")
        light = ~outside & (self.c < 1.0)
        if light.any() and outside.any():
            yl = np.sort(X[light, 1])  # each outside atom's nearest weighted one in y
            yo = X[outside, 1]
            k = np.clip(np.searchsorted(yl, yo), 1, len(yl) - 1)
            gap = float(np.minimum(np.abs(yo - yl[k - 1]), np.abs(yo - yl[k])).min())
            if gap <= potential.r_cut + self.skin:
                raise ValueError(f"atoms: an atom outside the coupling zones lies {gap:.3g} sigma from a weighted one "
                                 f"(needs > r_cut + skin = {potential.r_cut + self.skin:.3g}); add ghost rows (--dr)")
        self.in_T = np.zeros(n + 1, bool)  # by LAMMPS id (1-based)
        self.in_T[self.index + 1] = True
        self.pos = np.full(n + 1, -1, np.int64)
        self.pos[self.index + 1] = np.arange(len(self.index))
        self.wT = self.c[self.index] - 1.0  # the correction's weights (module docstring)
        self.XT = X[self.index]
        self._tlist = None
        side = np.asarray(side)
        self.side = side.astype(np.int64)
        self.sideT = side[self.index].astype(np.int64) if side.shape[0] else np.zeros(0, np.int64)
        self.r_list = potential.r_cut + self.skin
        self.plan = cell_plan(box.lengths, box.periodic, self.r_list)
        self.g = np.zeros((len(self.index), 2))
        self.dU = 0.0
        self.fcT = np.zeros((len(self.index), 2))
        self.xT = X[self.index].copy()
        self.path = np.zeros(2)  # the ledger's books (the seam; module docstring)
        self._end = None  # the step at which the sub-steps under way end (None: a setup run)
        self._tally = np.zeros(3)  # this rank's part of the books of those sub-steps: D_f, Q at start, Q at end
        self.lmp = build_lammps(MDState(X, np.asarray(v, dtype=np.float64), np.ones(n), box), potential, style, dt=dt,
                                skin=skin)
        try:
            from hybrid.crack import _ids

            if side.shape[0] and np.any(side != 0):
                for name, mask in (("lower", side < 0), ("upper", side > 0)):
                    for ids in _ids(mask):
                        self.lmp.command(f"group {name} id {ids}")
                self.lmp.command("neigh_modify exclude group lower upper")
            self.lmp.commands_list(["fix nve all nve", "compute peatom all pe/atom",
                                    "compute pesum all reduce sum c_peatom",
                                    "thermo_style custom step pe c_ke c_pesum"])
            self.hook = BandHook(self.lmp, self)
        except Exception:
            self.lmp.close()
            raise
        self._run(0)

    # ---------------------------------------------------------------- inside LAMMPS's steps
    def _correction(self, xT: np.ndarray, site: bool = False):
        """:math:`[\\mathbf f_c - \\mathbf f]` and :math:`[U_c - U]` over the coupled atoms at (wrapped) ``xT``
        (rank 0), and with ``site`` the weighted less the plain site energies: the pair sum with the
        weights :math:`c - 1` on a list kept by the skin rule (module docstring)."""
        pot, box = self.pot, self.box
        xu = self._unwrap(xT, self.XT)
        if self._tlist is None or np.max(np.sum((xu - self._tlist[4]) ** 2, axis=1)) > 0.25 * self.skin ** 2:
            xw = xu.copy()
            nl = skin_list(xw, box.lengths, box.periodic, self.r_list, self.plan, self.sideT)
            self._tlist = (*nl, xu.copy(), xu - xw, pair_rows(nl[0]))  # the flat pair loop's rows, once per list
        k = len(xu)
        df, s = np.empty((k, 2)), (np.empty(k) if site else np.zeros(0))
        du = weighted_pair_forces(pot.kind, pot.params, xu - self._tlist[5], box.lengths, *self._tlist[:4], self.wT, df,
                                  np.zeros((2, 2)), s, self._tlist[6])
        return df, du, (s if site else None)

    def _apply(self, tag, x, v, f, fext, phase: int) -> None:
        """``post_force`` on this rank's atoms (module docstring): gather, evaluate on rank 0, scatter; in the
        sub-steps (``phase`` 0 their setup, 1 a step, 2 the last) the ledger's tally (:meth:`substeps`)."""
        sel = self.in_T[tag]
        rows, counts = gather_rows(np.column_stack([tag[sel], x[sel, :2], f[sel, :2], v[sel, :2]]))
        out = None
        book = self._end is not None
        P = R = Q = 0.0
        if world().root:
            order = self.pos[rows[:, 0].astype(np.int64)]
            xT, fl, vT = np.empty((len(order), 2)), np.empty((len(order), 2)), np.empty((len(order), 2))
            xT[order], fl[order], vT[order] = rows[:, 1:3], rows[:, 3:5], rows[:, 5:7]
            df, self.dU, _ = self._correction(xT)
            self.xT = xT
            self.fcT = fl + df
            a = np.empty_like(fl)
            accelerate(self.ops, self.fcT + self.g, a)
            out = (a - fl)[order]  # unit mass
            if book:
                P, R = float(np.sum(self.fcT * vT)), float(np.sum(self.fcT * a))
                Q = float(np.sum((self.fcT + self.g) * a))
        fext[sel, :2] = scatter_rows(out, counts)
        if book:  # the atoms outside: weight 1, unit mass, no SPH force (a = f)
            fo, vo = f[~sel, :2], v[~sel, :2]
            P, ff = P + float(np.sum(fo * vo)), float(np.sum(fo * fo))
            R, Q = R + ff, Q + ff
            h = self.dt
            if phase == 0:
                self._tally += (0.5 * h * P + 0.25 * h * h * R, Q, 0.0)
            elif phase == 1:
                self._tally[0] += h * P + 0.5 * h * h * R
            else:
                self._tally += (0.5 * h * P, 0.0, Q)

    def _run(self, nsteps: int) -> None:
        try:
            run(self.lmp, f"run {int(nsteps)} post no", f"reduce the MD time step (now {self.dt:g})")
        except SimulationUnstable:
            self.hook.check()
            raise
        self.hook.check()
        self.U_lammps = total_energy(self.lmp)[0]

    # ---------------------------------------------------------------- the seam
    @property
    def U(self) -> float:
        return self.U_lammps + self.dU

    def _local(self, name: str):
        nlocal = int(self.lmp.extract_global("nlocal"))
        tag = np.asarray(self.lmp.numpy.extract_atom("id")[:nlocal], dtype=np.int64)
        return tag, self.lmp.numpy.extract_atom(name)[:nlocal]

    def _coupled(self, name: str) -> np.ndarray | None:
        tag, a = self._local(name)
        sel = self.in_T[tag]
        rows, _ = gather_rows(np.column_stack([tag[sel], a[sel, :2]]))
        if not world().root:
            return None
        out = np.empty((len(self.index), 2))
        out[self.pos[rows[:, 0].astype(np.int64)]] = rows[:, 1:3]
        return out

    def _unwrap(self, x: np.ndarray, X: np.ndarray) -> np.ndarray:
        """``x`` (wrapped) as the reference ``X``'s nearest image along periodic axes."""
        d = x - X
        for k in range(2):
            if self.box.periodic[k]:
                L = self.box.lengths[k]
                d[:, k] -= L * np.round(d[:, k] / L)
        return X + d

    @collective_method
    def coupled_x(self) -> np.ndarray | None:
        x = self._coupled("x")
        return None if x is None else self._unwrap(x, self.X[self.index])

    @collective_method
    def coupled_v(self) -> np.ndarray | None:
        return self._coupled("v")

    @collective_method
    def put_v(self, v: np.ndarray) -> None:
        tag, vl = self._local("v")
        sel = self.in_T[tag]
        vl[sel, :2] = np.asarray(v)[self.pos[tag[sel]]]

    @collective_method
    def forces(self) -> None:
        """Forces and energies afresh (``run 0``: a new neighbour list)."""
        self._run(0)

    @collective_method
    def substeps(self, g: np.ndarray, nsub: int) -> None:
        """``nsub`` steps of LAMMPS's velocity Verlet with the SPH's generalized force ``g`` (coupled atoms), and
        their books added to ``path`` (module docstring)."""
        self.g = np.array(g, dtype=np.float64)
        self._end = int(self.lmp.extract_global("ntimestep")) + int(nsub)
        self._tally[:] = 0.0
        try:
            self._run(nsub)
        finally:
            self._end = None
        D, q0, q1 = allreduce_sum(self._tally)
        self.path += (D, 0.125 * self.dt * self.dt * (q1 - q0))

    @collective_method
    def kinetic(self) -> float:
        tag, v = self._local("v")
        return float(allreduce_sum(0.5 * float(np.sum(self.mu[tag - 1] * np.sum(v[:, :2] ** 2, axis=1)))))

    @collective_method
    def finite(self) -> bool:
        _, v = self._local("v")
        return bool(allreduce_sum(0.0 if np.all(np.isfinite(v)) else 1.0) == 0.0)

    @collective_method
    def site_energies(self) -> np.ndarray | None:
        """Weighted site energies: LAMMPS's ``pe/atom`` (tallied at the end of every run) and the
        correction over the coupled atoms."""
        from lammps import LMP_STYLE_ATOM, LMP_TYPE_VECTOR

        nlocal = int(self.lmp.extract_global("nlocal"))
        tag = np.asarray(self.lmp.numpy.extract_atom("id")[:nlocal], dtype=np.int64)
        pe = self.lmp.numpy.extract_compute("peatom", LMP_STYLE_ATOM, LMP_TYPE_VECTOR)[:nlocal]
        rows, _ = gather_rows(np.column_stack([tag, pe]))
        if not world().root:
            return None
        e = np.empty(self.n)
        e[rows[:, 0].astype(np.int64) - 1] = rows[:, 1]
        e[self.index] += self._correction(self.xT, site=True)[2]
        return e

    @collective_method
    def _get(self, name: str) -> np.ndarray:
        a = _gather(self.lmp, name, 2)
        return self._unwrap(a, self.X) if name == "x" else a

    @collective_method
    def _set(self, name: str, a: np.ndarray) -> None:
        a3 = np.zeros((self.n, 3))
        a3[:, :2] = self.box.wrap(a) if name == "x" else a
        self.lmp.scatter_atoms(name, 1, 3, np.ctypeslib.as_ctypes(a3.ravel()))

    @property
    def x(self) -> np.ndarray:
        return self._get("x")

    @x.setter
    def x(self, value) -> None:
        self._set("x", np.asarray(value, dtype=np.float64))

    @property
    def v(self) -> np.ndarray:
        return self._get("v")

    @v.setter
    def v(self, value) -> None:
        self._set("v", np.asarray(value, dtype=np.float64))

    @property
    def f(self) -> np.ndarray:
        """Weighted pair forces (n, 2) of the last evaluation (LAMMPS's outside the coupled atoms)."""
        f = self._get("f")
        f[self.index] = self.fcT
        return f

    def pair_list(self):
        """A half list of every atom's pairs, built here on the gathered positions (an observation, rank 0)."""
        x = self.x
        xw = x.copy()
        plan = cell_plan(self.box.lengths, self.box.periodic, self.r_list)
        side = self.side if self.side.shape[0] else np.zeros(0, np.int64)
        return (*skin_list(xw, self.box.lengths, self.box.periodic, self.r_list, plan, side), xw)

    def get_state(self) -> dict:
        """Positions and velocities: a band given them continues statistically (module docstring)."""
        return {"x": self.x, "v": self.v, "path": self.path.copy()}

    def set_state(self, state: dict) -> None:
        self.x = state["x"]
        self.v = state["v"]
        self.path = np.array(state["path"], dtype=np.float64)
        self.forces()

    def _close(self) -> None:
        self.lmp.close()
