r"""Python work on each rank's own atoms inside every LAMMPS step, through ``fix external``.

LAMMPS integrates with ``fix nve`` (velocity Verlet): ``initial_integrate`` gives
:math:`\mathbf v^{n+1/2} = \mathbf v^n + \tfrac{dt}{2}\mathbf a^n` and
:math:`\mathbf x^{n+1} = \mathbf x^n + dt\,\mathbf v^{n+1/2}`; the pair forces follow;
``fix external`` calls :meth:`StepHook._callback` in ``post_force``, with the atoms this
rank owns; ``final_integrate`` closes the step with
:math:`\mathbf v^{n+1} = \mathbf v^{n+1/2} + \tfrac{dt}{2}\mathbf a^{n+1}`.  Inside the
callback the force of the step is known (the pair force plus what the hook adds), so the
end-of-step velocity is too, and an operation that the native engines apply to
:math:`\mathbf v^{n+1}` *after* the step (a thermostat's Ornstein-Uhlenbeck update, a
wall's reflection or re-emission) is applied exactly by changing the half-step velocity:

.. math::
    \mathbf v^{n+1} = \mathbf v^{n+1/2} + \tfrac{dt}{2}\mathbf a^{n+1} \;\to\; \mathbf v'
    \quad\Longleftrightarrow\quad
    \mathbf v^{n+1/2} \;\to\; \mathbf v^{n+1/2} + (\mathbf v' - \mathbf v^{n+1}),

(:meth:`StepHook.end_velocity`).  The hook therefore
carries the native thermostat, grips' work and walls into LAMMPS unchanged, each rank on
its own atoms (no gather), and the energy it books is exactly the change of the kinetic
energy that LAMMPS's own ``ke`` then reports.

LAMMPS also calls ``post_force`` once in the setup of every ``run`` (at the step the
previous run ended); the hook tells the two apart by the step number and then only
supplies its forces (:meth:`StepHook.setup`).  Runs that use a hook keep ``pre yes`` (the
default): ``run N pre no`` skips that setup call (measured), so forces the hook adds
would not follow a change made between runs.  An exception inside the callback cannot
cross LAMMPS; it is kept and raised after the run by :meth:`StepHook.check` on every rank.
"""

from __future__ import annotations

import ctypes

import numpy as np
from numba import njit

from md.loading import langevin_step

from .parallel import allreduce_sum


class StepHook:
    """Base of a ``fix external`` callback (module docstring); subclasses override :meth:`step` and :meth:`setup`.

    They get this rank's atoms: ``tag`` (ids), and views (nlocal, 3) of ``x``, ``v``, ``f``
    (the pair forces) and ``fext`` (the forces the hook adds; zeroed before each call).  In
    2D (``dim = 2``) the third components stay zero (``fix enforce2d``): a hook changes only
    the first ``dim``.
    """

    def __init__(self, lmp, dim: int, fix_id: str = "hook", group: str = "all"):
        self.lmp = lmp
        self.dim = int(dim)
        self.fix_id = fix_id
        self.dt = float(lmp.extract_global("dt"))
        masses = lmp.numpy.extract_atom("mass")
        self.m = float(masses[1])  # one atom type (hybrid.lammps.md.build_lammps)
        self.last = int(lmp.extract_global("ntimestep"))
        self.error: BaseException | None = None
        self._views: dict = {}
        # the library's own entry points, called with raw pointers: the lammps module's
        # wrappers build new numpy arrays on every call (measured: most of a small zone's step)
        self._extract = lmp.lib["lammps_extract_atom"]
        self._extract.argtypes = [ctypes.c_void_p, ctypes.c_char_p]
        self._extract.restype = ctypes.POINTER(ctypes.c_void_p)
        self._tag_bytes = ctypes.sizeof(lmp.c_tagint)
        self._cfunc = lmp.FIX_EXTERNAL_CALLBACK_FUNC(self._callback)  # kept: LAMMPS holds the pointer
        lmp.command(f"fix {fix_id} {group} external pf/callback 1 1")
        lmp.lib.lammps_set_fix_external_callback(lmp.lmp, fix_id.encode(), self._cfunc, None)

    def _view(self, name: str, address: int, n: int, cols: int, dtype=np.float64) -> np.ndarray:
        """A numpy view (n, cols) of the per-atom block at ``address``, kept while it stays there."""
        key = (address, n)
        view = self._views.get(name)
        if view is None or view[0] != key:
            size = n * cols * np.dtype(dtype).itemsize
            buf = (ctypes.c_char * size).from_address(address) if size else bytearray()
            view = (key, np.frombuffer(buf, dtype=dtype).reshape(n, cols) if cols > 1 else
                    np.frombuffer(buf, dtype=dtype))
            self._views[name] = view
        return view[1]

    def _atom_array(self, name: str, n: int) -> np.ndarray:
        """This rank's ``name`` (``v``, ``f``): ``double **`` in LAMMPS, a view (n, 3) here."""
        rows = self._extract(self.lmp.lmp, name.encode())
        return self._view(name, rows[0], n, 3)

    def _callback(self, caller, step, nlocal, tag_ptr, x_ptr, fext_ptr):
        try:
            tag = self._view("tag", ctypes.cast(tag_ptr, ctypes.c_void_p).value, nlocal, 1,
                             np.int64 if self._tag_bytes == 8 else np.int32)
            x = self._view("x", ctypes.cast(x_ptr[0], ctypes.c_void_p).value, nlocal, 3)
            fext = self._view("fext", ctypes.cast(fext_ptr[0], ctypes.c_void_p).value, nlocal, 3)
            v, f = self._atom_array("v", nlocal), self._atom_array("f", nlocal)
            fext[:, :] = 0.0
            if step == self.last:
                self.setup(tag, x, v, f, fext)
            else:
                self.last = int(step)
                self.step(int(step), tag, x, v, f, fext)
        except BaseException as exc:  # noqa: BLE001 (raised again after the run, by check)
            if self.error is None:
                self.error = exc

    def setup(self, tag, x, v, f, fext) -> None:
        """Forces only, in the setup of a run (override)."""

    def step(self, step, tag, x, v, f, fext) -> None:
        """The work of one step (override)."""

    def end_velocity(self, v, f, fext) -> np.ndarray:
        """:math:`\\mathbf v^{n+1}` of the atoms given (the step's closing half kick applied to a copy)."""
        return v + (0.5 * self.dt / self.m) * (f + fext)

    def check(self) -> None:
        """Raise the callback's exception (on every rank, once any rank had one)."""
        failed = allreduce_sum(1.0 if self.error is not None else 0.0)
        if failed:
            exc, self.error = self.error, None
            if exc is None:
                raise RuntimeError("LAMMPS step hook: the callback failed on another MPI rank")
            raise exc

    def remove(self) -> None:
        self.lmp.command(f"unfix {self.fix_id}")


@njit(cache=True)
def grip_bath_step(tag, v, f, fext, grip, bath, dim, half, m, c1, kT, pool, drawn):
    """One step of :class:`GripBathHook` on this rank's atoms; returns ``(P, Q, Fv, G, R)``.

    Before anything changes: the grips' power ``P = -sum_grips F.v`` (before ``fix setforce``
    zeroes their forces), the forces' power on every atom ``Fv = sum F.v`` and
    ``G = sum_free |F|^2/m`` (:func:`md.loading.force_powers`; ``F`` the step's force
    ``f + fext``).  Then the bath atoms' end-of-step velocities get the native OU update
    (:func:`md.loading.langevin_step`) with the next rows of ``pool`` (standard normals;
    ``drawn[0]`` counts the rows used), applied through ``v`` (module docstring): its heat
    ``Q`` and ``R = sum_bath F . (v' - v)``, the forces' power on the change it makes.
    """
    n = tag.shape[0]
    p = 0.0
    fv = 0.0
    g = 0.0
    nb = 0
    for i in range(n):
        t = tag[i]
        for a in range(dim):
            fv += (f[i, a] + fext[i, a]) * v[i, a]
        if grip[t]:
            for a in range(dim):
                p -= f[i, a] * v[i, a]
        else:
            for a in range(dim):
                g += (f[i, a] + fext[i, a]) ** 2 / m
        if bath[t]:
            nb += 1
    if kT <= 0.0 or nb == 0:
        return p, 0.0, fv, g, 0.0
    idx = np.empty(nb, np.int64)
    ve = np.empty((nb, dim))
    k = 0
    for i in range(n):
        if bath[tag[i]]:
            idx[k] = i
            for a in range(dim):
                ve[k, a] = v[i, a] + half * (f[i, a] + fext[i, a])
            k += 1
    ve0 = ve.copy()
    start = drawn[0]
    drawn[0] += nb
    q = langevin_step(ve, np.full(nb, m), np.arange(nb), pool[start:start + nb], c1, kT)
    r = 0.0
    for k in range(nb):
        i = idx[k]
        for a in range(dim):
            dv = ve[k, a] - ve0[k, a]
            v[i, a] += dv
            r += (f[i, a] + fext[i, a]) * dv
    return p, q, fv, g, r


class GripBathHook(StepHook):
    r"""Grips' work, a Langevin bath and the integrator's error, booked as :class:`md.simulation.Simulation` books them.

    Grips (atoms with ``grip[id]``): their pair forces are zeroed afterwards by ``fix
    setforce`` (defined after this fix); their power :math:`-\sum\mathbf F_i\cdot\mathbf v_i`
    before that is booked by the trapezoid rule over each step.  Bath (atoms with
    ``bath[id]``): the OU update at the end of each step (:func:`md.loading.langevin_step`,
    the native kernel) with normals from a pool of this rank's own generator, its heat
    booked (:func:`grip_bath_step`).  ``force_work``: the forces' work D along the discrete
    path (:mod:`md.loading`): at the callback of step n+1, ``v`` is
    :math:`\mathbf v^{n+1/2}` and ``f`` is :math:`\mathbf F^{n+1}`, so the step adds
    :math:`\tfrac h2(\mathbf F^n\cdot\mathbf v^{n+1/2} + \mathbf F^{n+1}\cdot\mathbf v^{n+1/2})`;
    the next step's first term is :math:`\mathbf F^{n+1}\cdot\mathbf v^{n+3/2} = Fv + R + hG`
    (the bath's change, then LAMMPS's closing and opening half kicks with the same forces),
    and in a run's setup (``v`` the full-step :math:`\mathbf v^n`) :math:`Fv + \tfrac h2 G`.
    ``offset``: the kinetic offset :math:`B = \tfrac{h^2}{8}G` at the last force evaluation.
    All are this rank's share (sum them over the ranks: :meth:`totals`).
    """

    def __init__(self, lmp, dim, grip: np.ndarray, bath: np.ndarray, kT: float, damping: float,
                 rng: np.random.Generator):
        self.grip = np.asarray(grip, dtype=bool)
        self.bath = np.asarray(bath, dtype=bool)
        self.kT = float(kT)
        self.rng = rng
        self.work = 0.0
        self.heat = 0.0
        self.force_work = 0.0
        self.offset = 0.0
        self.power = 0.0
        self.fv_open = 0.0  # F^n . v^(n+1/2) of the step under way
        self.pool = np.empty((0, dim))
        self.drawn = np.zeros(1, np.int64)
        super().__init__(lmp, dim, fix_id="gripbath")
        self.c1 = float(np.exp(-self.dt / damping))

    def setup(self, tag, x, v, f, fext) -> None:
        p, _, fv, g, _ = grip_bath_step(tag, v, f, fext, self.grip, self.bath, self.dim, 0.0, self.m, 0.0, 0.0,
                                        self.pool, self.drawn)
        self.power = p
        self.fv_open = fv + 0.5 * self.dt * g
        self.offset = 0.125 * self.dt ** 2 * g

    def step(self, step, tag, x, v, f, fext) -> None:
        if len(self.pool) - self.drawn[0] < len(tag):
            self.pool = self.rng.standard_normal((max(8 * len(tag), 4096), self.dim))
            self.drawn[0] = 0
        h = self.dt
        p, q, fv, g, r = grip_bath_step(tag, v, f, fext, self.grip, self.bath, self.dim, 0.5 * h / self.m, self.m,
                                        self.c1, self.kT, self.pool, self.drawn)
        self.work += 0.5 * h * (self.power + p)
        self.power = p
        self.heat += q
        self.force_work += 0.5 * h * (self.fv_open + fv)
        self.fv_open = fv + r + h * g
        self.offset = 0.125 * h * h * g

    def totals(self) -> tuple[float, float, float, float]:
        """Work, heat, force work D and kinetic offset B, summed over the ranks."""
        w, q, d, b = allreduce_sum(np.array([self.work, self.heat, self.force_work, self.offset]))
        return float(w), float(q), float(d), float(b)
