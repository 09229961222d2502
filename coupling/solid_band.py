r"""A crystal band joined to coarse SPH elastic solid above and below: the solid handshake.

Geometry (2D, periodic in x with width :math:`l_x = n_c s`, bounded in y), bottom to top:

.. code-block:: text

    top boundary rows    (programmed velocity: the drive)      SPH
    free SPH rows                                             SPH, alpha = 1
    y_top    ----------- last atom row below, last slaved row ----------
             top overlap, L_o: alpha 1 -> 0 (smooth step)     atoms + slaved SPH
             ghost rows (alpha = 0), dr + s deep              atoms + slaved SPH
             pure MD                                           atoms
             ghost rows, bottom overlap (alpha 0 -> 1)        atoms + slaved SPH
    y_bottom ----------- first atom row above, first slaved row --------
    free SPH rows, bottom boundary rows (the drive)            SPH

The SPH spacing is ``spacing`` lattice constants (s = 4..8 a) and its weight function
reaches ``dr`` spacings (:math:`\le 3`; default 2, Monaghan's cubic spline).  Every SPH row between
an atom edge and the end of its ghost rows is *slaved* to the atoms (:mod:`coupling.bridging`: the
bridging domain, energies blended by :math:`\alpha`, kernel-averaged velocities tied by eliminated
Lagrange multipliers, fine-scale damping).  The engines do the physics: the atoms' weighted pair
forces are :func:`md.forces.weighted_pair_forces`, the SPH's weighted rates
:class:`sph.system.SPHSystem` (``weight=``).

**Matching the two solids.**  The SPH solid takes the crystal's constants (:math:`\mu = C_{66}`,
:math:`K_2 = (C_{11} + C_{12})/2`, :mod:`sph.material`) divided by :math:`\kappa^2`, the square of
its lattice's velocity-gradient factor (:func:`gradient_factor`; 1.0122 at dr = 2 s), so that its
long waves and the stress it passes across a plane (:math:`\kappa` times its law's) are the
crystal's; mass :math:`\rho s^2` per particle.  At kT > 0 the EOS is the crystal's Mie-Grueneisen law
from ``hybrid solid props``, divided by :math:`\kappa^2` the same way (:class:`CalibratedEOS`): built at
:math:`e(\rho, kT)` under a strain it gives the isothermal stress (a static strain in the bath),
its waves are adiabatic.  The stress weights of the SPH particles are
:math:`\tilde\alpha = \alpha - \delta\alpha''` (:func:`smear_difference`): the SPH's pair sums smear a
weight gradient further than the atoms' bonds, and the correction makes the two ghost-force
densities cancel to third order; inertia keeps :math:`\alpha`.

**Time steps (r-RESPA, Tuckerman, Berne and Martyna 1992).**  One SPH step :math:`\Delta t = k\,dt`
(default k = 10 MD steps of dt = 0.005, so :math:`\Delta t = 0.05`):

1. fine-scale damping over :math:`\Delta t/2` (:func:`coupling.bridging.damp`; applied where the
   atoms' velocities are in step with the SPH's: inside the sub-steps the atoms feel their own forces
   only, and the balance with the SPH's comes with the outer kicks);
2. half kick by the SPH forces: free SPH particles :math:`\mathbf v \mathrel{+}= \tfrac12\Delta t\,\mathbf a`,
   atoms :math:`\tfrac12\Delta t\,M_{eff}^{-1}\phi^T\mathbf F_C` (the forces on the slaved particles);
3. k velocity-Verlet steps of the atoms with the slaved particles' inertia (:func:`md_substeps`);
4. free and boundary SPH particles drift over :math:`\Delta t`; slaved ones follow the atoms,
   :math:`\mathbf x_C = \mathbf X_C + \phi(\mathbf x - \mathbf X)` (exactly the integral of their velocity);
5. energies and history (deviatoric stress, carried density) by the midpoint rule: the SPH rates at
   the mid positions with the step's mean velocities, the mid history and energy iterated to
   :math:`(h_n + h_{n+1})/2` and :math:`(e_n + e_{n+1})/2` (one pass left an energy drift of 2e-4 of a
   wave's energy per time unit; the energy at the step's start, read by a Mie-Grueneisen pressure at
   kT > 0, an error :math:`\tfrac12\Gamma\rho\,\Delta e` in P that the coarse thermal motion's compression
   rates average to a steady power :math:`\propto \Gamma\sigma\langle(\nabla\cdot v)^2\rangle`, whatever
   the step: the ledger of the kT patch band of ``tests/test_solid_handshake_kT.py`` drifted by
   -8.0e-4 per time unit, with the mid energy -6e-6, README);
6. the SPH forces at the new state, the closing half kick, damping over :math:`\Delta t/2`.

For the linear waves this is the Stoermer-Verlet scheme with the stresses as positions: the SPH's
energy error stays bounded, :math:`O(\Delta t^2)`, without drift.

**Ledger.**  :math:`E = \sum_i \tfrac12\mu_i v_i^2 + U_c + \sum_K m_K(\tfrac12\alpha_K V_K^2 + \tilde\alpha_K e_K)`
(atoms' weighted kinetic and pair energy, SPH's weighted energy, the overlap counted once by the
weights); the atoms' and the slaved particles' kinetic energy together are :math:`K = \tfrac12\mathbf v^T
M_{eff}\mathbf v`.  The drive's work :math:`W` is booked from the pair rates between the boundary rows and
the rest (:meth:`sph.system.SPHSystem.pair_rates`), exactly as the kicks and the midpoint rule apply them:
:math:`W_{kick}` on the free particles' kinetic energy, the heat :math:`H_b` into the weighted energies; the
damping's and the bath's take :math:`A` as the kinetic energy they removed (and the pure-MD atoms' Langevin's
where :attr:`SolidBand.interior_rate` > 0, the coupled crack's thermalisation).  Then
:math:`W = \Delta E + A + \delta_{int} + \text{round-off}`, with :math:`\delta_{int}` the integrators' own error,
booked from the scheme's own quantities as :mod:`md.loading` books the full-MD crack's: the energy change
that the forces' trapezoid work along the discrete path misses, and the kicks' kinetic offsets,

.. math::
    \delta_{int} = \underbrace{-(\Delta U_c + D_f)}_{\text{atoms}}
    \;\underbrace{-\,(\Delta I - H_b + D_S)}_{\text{SPH}}
    \;\underbrace{-\,(\Delta B + \Delta B_S + C)}_{\text{kicks}},

with :math:`I = \sum_K\tilde\alpha_K m_K e_K` and

* :math:`D_f = \sum_n \tfrac{dt}2(\mathbf f^n + \mathbf f^{n+1})\cdot\mathbf v^{n+1/2}` over every MD sub-step, the
  weighted pair forces' trapezoid work along the atoms' path, and
  :math:`B = \tfrac{dt^2}8(\mathbf f + \mathbf g)\cdot M_{eff}^{-1}(\mathbf f + \mathbf g)`, its change
  :math:`\Delta B` over each sub-cycle (:func:`md_substeps`, in its loop): the k velocity-Verlet steps change
  :math:`K` by exactly :math:`D_f + \mathbf g\cdot\Delta\mathbf x + \Delta B` (the kicks' algebra);
* :math:`D_S = \sum_{steps}\tfrac12(\mathbf F_i^n + \mathbf F_i^{n+1})\cdot\Delta t\,\mathbf V^{n+1/2}
  + \tfrac12(\mathbf F_C^n + \mathbf F_C^{n+1})\cdot\Delta\mathbf X_C`, the SPH forces' trapezoid work along the
  SPH step: on the free particles (:math:`\mathbf F_i` the force of their pairs without a boundary row) and on the
  slaved ones (:math:`\Delta\mathbf X_C = \phi\,\Delta\mathbf x`, the atoms' move); :math:`\Delta I - H_b`
  is what the midpoint rule put into the weighted energies from those pairs, so this row is the
  midpoint rule's energy against the trapezoid rule's forces;
* :math:`B_S = \tfrac{\Delta t^2}8\sum_{free}\mathbf F_i\cdot\mathbf F/m` (the two half kicks change the free
  particles' kinetic energy by :math:`W_{kick} + \tfrac12(\mathbf F_i^n + \mathbf F_i^{n+1})\cdot\Delta\mathbf X
  + \Delta B_S`), and :math:`C = \tfrac{\Delta t}2\Delta\mathbf F_C\cdot\bar{\mathbf V}_C
  - \tfrac12\Delta\mathbf F_C\cdot\Delta\mathbf X_C` per step: the slaved particles' force acts as :math:`\mathbf F_C^n` through the sub-steps
  (work :math:`\mathbf F_C^n\cdot\Delta\mathbf X_C`) and the closing kick by :math:`\Delta\mathbf F_C =
  \mathbf F_C^{n+1} - \mathbf F_C^n` adds :math:`\tfrac{\Delta t}2\Delta\mathbf F_C\cdot\bar{\mathbf V}_C` (mean slaved
  velocity over that kick), the trapezoid's share plus :math:`C`.

Each part is a quadrature error of :math:`O(dt^3)` per step or a bounded offset, :math:`O(dt^2)` over a run
for smooth motion (at kT = 0.01 the row falls 4.5x when dt halves; its SPH part, the smallest, does not:
README).  Summing the kicks' exact kinetic changes, :math:`W - \Delta E - A - \delta_{int}` is zero in exact
arithmetic: the residual (:meth:`SolidBand.ledger`) checks the bookkeeping (the masses of the kicks against the
kinetic energy, the slaved particles' positions against the atoms', the boundary rows' work, the damping's
and the bath's take, the overlap once), not true by construction.  It is round-off: 1.5e-12 of the absorbed
energy at kT = 0.01 in the kT patch band of ``tests/test_solid_handshake_kT.py``, 2.1e-12 and 2.5e-12 in the
demo's (README), where the row is 1.6e-3 and 0.40% / 0.56%.  The damping and the bath change only
velocities, and their take is the kinetic change itself; the midpoint history and energy enter only through
:math:`\Delta I` (their iteration's error is part of the SPH row): none leaves a term unbooked.  One term that
is not the integrators' lands in the SPH row: :meth:`SolidBand.set_motion` moves the atoms by hand and leaves
the slaved particles where they were until the first step puts them on :math:`\mathbf X_C + \phi(\mathbf x -
\mathbf X)`; the midpoint rule books that jump's stress power in their energies, the same at any step (README).

References
----------
1. M. Tuckerman, B. J. Berne and G. J. Martyna, J. Chem. Phys. 97, 1990 (1992), doi:10.1063/1.463137
2. S. P. Xiao and T. Belytschko, Comput. Methods Appl. Mech. Eng. 193, 1645 (2004),
   doi:10.1016/j.cma.2003.12.053
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from numba import njit

from hybrid.core.box import Box
from hybrid.core.checks import at_least, count, in_range, integer_in, one_of, positive, require
from hybrid.core.kernels import WeightFunction
from hybrid.core.neighbours import cell_plan, max_displacement2, pair_rows, prune_half_list
from md.forces import weighted_pair_forces
from md.integrators import close_open_drift, kick, kick_drift
from md.loading import langevin_step
from md.potentials import PairPotential
from md.simulation import PRUNE_FRACTION, SimulationUnstable, skin_list
from sph.eos import LinearEOS
from sph.material import SHARES, elastic, elastic_energy
from sph.state import SPHState, history, unpack
from sph.system import SPHParams, SPHSystem

from .bridging import Bridge, accelerate, bath_factors, blend, damp, damp_bath, hat_basis, row_filter

SYSTEM, BOUNDARY = 0, 1
#: The SPH solid's stress laws (:class:`BandParams` ``law``): the hypoelastic Jaumann solid with the
#: crystal's linear constants, or the crystal's Cauchy-Born law (:mod:`coupling.cauchy_born`).
LAWS = ("jaumann", "cauchy-born")


@njit(cache=True)
def _effective_acceleration(ops, f, g, fg, a, v):
    r"""``a`` = :math:`M_{eff}^{-1}(\mathbf f + \mathbf g)` (:func:`coupling.bridging.accelerate`; ``fg`` a work array);
    returns :math:`\mathbf f\cdot\mathbf v` (:func:`_dot`'s sum, in the same pass over ``f``)."""
    n, dim = f.shape
    s = 0.0
    for i in range(n):
        for k in range(dim):
            fg[i, k] = f[i, k] + g[i, k]
            s += f[i, k] * v[i, k]
    accelerate(ops, fg, a)
    return s


@njit(cache=True)
def _dot(a, b):
    r""":math:`\sum_{ik} a_{ik} b_{ik}` of two (n, dim) arrays."""
    s = 0.0
    for i in range(a.shape[0]):
        for k in range(a.shape[1]):
            s += a[i, k] * b[i, k]
    return s


@njit(cache=True)
def md_substeps(kind, params, r_cut, skin, prune, x, v, f, g, c, lengths, periodic, ops, dt, nsub, lst, side, path):
    r"""``nsub`` velocity-Verlet steps of the atoms with the slaved particles' inertia.

    Per step: half kick :math:`\tfrac{dt}{2}\mathbf a`, :math:`\mathbf a = M_{eff}^{-1}(\mathbf f + \mathbf g)`
    (:func:`coupling.bridging.accelerate`; ``g`` a constant generalized force, the SPH's on the slaved
    particles handed over), drift, weighted pair forces (:func:`md.forces.weighted_pair_forces`, the
    energy only on the last step), half kick.  The engine's kernels do all but the effective mass:
    the kicks and drift are :func:`md.integrators.kick_drift` and :func:`md.integrators.kick` on the
    accelerations (unit masses: :math:`\mathbf v + h\,\mathbf a` exactly; between two steps the closing kick
    and the next opening kick and drift are one pass, :func:`md.integrators.close_open_drift`, the same arithmetic), the lists
    the engine's two
    levels (:mod:`md.simulation`): the outer one :func:`md.simulation.skin_list` (radius
    ``r_cut + skin``) rebuilt when an atom has moved more than skin/2 since its build, the force loop
    reading the inner one :func:`hybrid.core.neighbours.prune_half_list` pruned from it to
    ``r_cut + prune``, picked again when an atom has moved prune/2 (or less, so that the outer list's
    skin/2 is never passed unseen): the same pairs in the same order as over the outer list, so the
    same forces bit for bit, and the outer list rebuilt at the same steps.  (The band's crystal holds
    its second shell in the outer list, half its pairs.)  The acceleration of a step's closing kick is
    the next step's opening one.  ``x`` stays unwrapped; the lists
    ``lst = (start, jlist, image, shifts, x_ref, offset, start_o, jlist_o, image_o, x_build, book)``
    (inner, its shifts and prune positions, the wrap offset, outer, its build positions, and ``book``
    = (squared drift from ``x_ref`` that calls a prune, rebuilds, prunes)) are built from the wrapped
    positions ``x - offset`` (``x_ref``, ``offset``, ``x_build``, ``book`` updated in place); the pairs
    across a seed crack cut (``side``; length 0: none).  Work arrays are made once per call.

    The ledger's books (:class:`SolidBand`, module docstring), added to ``path`` (2,) in place, bookkeeping
    only (the trajectory is the same bit for bit): ``path[0]`` the weighted pair forces' trapezoid work along
    the path the steps took, :math:`D_f = \sum_n \tfrac{dt}2(\mathbf f^n + \mathbf f^{n+1})\cdot\mathbf v^{n+1/2}`,
    and ``path[1]`` the change of the kicks' kinetic offset over the call,
    :math:`\Delta B`, :math:`B = \tfrac{dt^2}8(\mathbf f + \mathbf g)\cdot\mathbf a`: exactly in the kicks'
    algebra the kinetic energy :math:`\tfrac12\mathbf v^T M_{eff}\mathbf v` changes by
    :math:`D_f + \mathbf g\cdot\Delta\mathbf x + \Delta B`.
    Returns ``(lst, U)``.
    """
    start, jlist, image, shifts, x_ref, offset, start_o, jlist_o, image_o, x_build, book = lst
    rows = pair_rows(start)  # the flat pair loop's row of each pair, made again with the inner list
    n, dim = x.shape
    a = np.empty_like(x)
    fg = np.empty_like(x)
    xw = np.empty_like(x)
    ones = np.ones(n)
    w = np.zeros((dim, dim))
    w_none = np.zeros((0, 0))  # forces only
    none = np.zeros(0)
    plan = cell_plan(lengths, periodic, r_cut + skin)
    half_skin2 = 0.25 * skin * skin
    shifted = np.any(offset != 0.0)  # else the wrapped positions are x itself
    u = 0.0
    _effective_acceleration(ops, f, g, fg, a, v)
    b0 = _dot(fg, a)
    work = 0.0
    far = 0.0
    if nsub > 0:  # the first opening kick and drift
        far = kick_drift(False, v, a, ones, ones, 0.5 * dt, 0.0, x, dt, x_ref)[1]
        work += _dot(f, v)  # f^n . v^(n+1/2)
    for step in range(nsub):
        event = far > book[0]
        if event:
            d2 = max_displacement2(x, x_build)
            if d2 > half_skin2:
                xw[:, :] = x
                start_o, jlist_o, image_o, shifts = skin_list(xw, lengths, periodic, r_cut + skin, plan, side)
                offset[:, :] = x - xw
                shifted = np.any(offset != 0.0)
                x_build[:, :] = x
                book[1] += 1
                d2 = 0.0
        if shifted:
            for i in range(n):
                for k in range(dim):
                    xw[i, k] = x[i, k] - offset[i, k]
        if event:
            start, jlist, image = prune_half_list(xw if shifted else x, lengths, start_o, jlist_o, image_o, shifts,
                                                  r_cut + prune)
            rows = pair_rows(start)
            x_ref[:, :] = x
            book[2] += 1
            reach = min(0.5 * prune, 0.5 * skin - np.sqrt(d2))
            book[0] = reach * reach
        u = weighted_pair_forces(kind, params, xw if shifted else x, lengths, start, jlist, image, shifts, c, f,
                                 w if step == nsub - 1 else w_none, none, rows)
        work += _effective_acceleration(ops, f, g, fg, a, v)  # and f^(n+1) . v^(n+1/2)
        if step < nsub - 1:  # the closing kick with the next step's opening kick and drift
            far, fv = close_open_drift(v, a, f, x, x_ref, 0.5 * dt, dt)
            work += fv  # f^n . v^(n+1/2) of the next step
        else:
            kick(False, v, a, ones, ones, 0.5 * dt, 0.0)
    path[0] += 0.5 * dt * work
    path[1] += 0.125 * dt * dt * (_dot(fg, a) - b0)
    return (start, jlist, image, shifts, x_ref, offset, start_o, jlist_o, image_o, x_build, book), u


def band_lists(x, box, r_cut, skin, prune, side):
    """The lists of :func:`md_substeps` afresh at the atoms' unwrapped positions ``x``: the outer list and
    the inner one pruned from it, built now."""
    xw = x.copy()
    start_o, jlist_o, image_o, shifts = skin_list(xw, box.lengths, box.periodic, r_cut + skin,
                                                  cell_plan(box.lengths, box.periodic, r_cut + skin), side)
    start, jlist, image = prune_half_list(xw, box.lengths, start_o, jlist_o, image_o, shifts, r_cut + prune)
    book = np.array([0.25 * prune * prune, 0.0, 0.0])
    return (start, jlist, image, shifts, x.copy(), x - xw, start_o, jlist_o, image_o, x.copy(), book)


class NativeAtoms:
    r"""The band's atoms in the native engine, the default of :class:`SolidBand` (its engine seam).

    The seam: :class:`SolidBand` holds the SPH, the bridge and the ledger and drives the atoms only
    through these members; ``hybrid.lammps.band.LammpsBand`` is the other engine behind it.

    * ``coupled_only`` (class attribute): False: the bridge's operators act on every atom (rows of
      atoms no hat reaches are empty, so they act as the identity there); True: on the coupled atoms
      only (those with hats), which are then all that crosses between the engine and the coupling.
    * built with keywords ``X`` (reference positions, the start), ``v`` (velocities), ``c`` (energy
      weights), ``mu`` (weighted masses), ``side`` (seed-crack labels, length 0: none), ``box``,
      ``potential``, ``dt``, ``skin``, ``index`` (the atoms the operators act on: None for all, else
      their indices) and ``ops`` (:attr:`coupling.bridging.Bridge.ops` over those atoms);
    * ``coupled_x()``, ``coupled_v()``: positions (unwrapped) and velocities of the operators' atoms;
      ``put_v(v)`` writes the latter back after the coupling changed them;
    * ``forces()``: weighted pair forces and energy ``U`` afresh (a new neighbour list);
      ``substeps(g, nsub)``: :func:`md_substeps` with the generalized force ``g`` on the operators' atoms;
    * ``path`` (2,): the ledger's books of every ``substeps`` so far, the weighted pair forces' trapezoid work
      along the steps' path :math:`D_f` and the change of the kicks' kinetic offset :math:`\Delta B`
      (:func:`md_substeps`);
    * ``kinetic()`` (:math:`\tfrac12\sum_i\mu_i v_i^2`), ``U`` (weighted pair energy), ``site_energies()``,
      ``finite()``; ``x``, ``v`` (every atom, band order; settable), ``f`` (weighted pair forces);
      ``pair_list()``: a half list of every atom's pairs within the cutoff and the positions it was built
      on, ``(start, jlist, image, shifts, xw)`` (observables that sum pair terms: :mod:`coupling.patch`);
    * ``get_state()``, ``set_state(state)``, ``close()``.

    Here everything is the engine's own arrays: ``coupled_v()`` is ``v`` itself, changed in place.
    """

    coupled_only = False

    def __init__(self, X, v, c, mu, side, box, potential, dt, skin, index, ops):
        self.x = np.array(X, dtype=np.float64)
        self.v = np.array(v, dtype=np.float64)
        self.c, self.mu, self.side, self.box, self.pot = c, mu, side, box, potential
        self.dt, self.skin, self.ops = dt, skin, ops
        self.prune = PRUNE_FRACTION * skin  # the engine's inner skin (md.simulation)
        self.path = np.zeros(2)
        self.forces()

    def coupled_x(self) -> np.ndarray:
        return self.x

    def coupled_v(self) -> np.ndarray:
        return self.v

    def put_v(self, v: np.ndarray) -> None:
        self.v = v

    def forces(self) -> None:
        """Weighted pair forces at the atoms' positions, with a fresh neighbour list."""
        box = self.box
        self._lst = band_lists(self.x, box, self.pot.r_cut, self.skin, self.prune, self.side)
        self.f = np.empty_like(self.x)
        self.U = weighted_pair_forces(self.pot.kind, self.pot.params, self.x - self._lst[5], box.lengths,
                                      *self._lst[:4], self.c, self.f, np.zeros((2, 2)), np.zeros(0))

    def substeps(self, g: np.ndarray, nsub: int) -> None:
        box = self.box
        self._lst, self.U = md_substeps(
            self.pot.kind, self.pot.params, self.pot.r_cut, self.skin, self.prune, self.x, self.v, self.f, g, self.c,
            box.lengths, box.periodic, self.ops, self.dt, nsub, self._lst, self.side, self.path)

    def kinetic(self) -> float:
        return 0.5 * float(np.sum(self.mu[:, None] * self.v ** 2))

    def site_energies(self) -> np.ndarray:
        """Weighted potential energy of each atom (sums to the weighted pair energy)."""
        e = np.empty(self.x.shape[0])
        weighted_pair_forces(self.pot.kind, self.pot.params, self.x - self._lst[5], self.box.lengths,
                             *self._lst[:4], self.c, np.empty_like(self.x), np.zeros((2, 2)), e)
        return e

    def finite(self) -> bool:
        return bool(np.all(np.isfinite(self.v)))

    def pair_list(self):
        start, jlist, image, shifts, _, offset = self._lst[:6]  # the inner list: every pair within the cutoff
        return start, jlist, image, shifts, self.x - offset

    def get_state(self) -> dict:
        """Positions, velocities, forces, pair energy and the neighbour list as built: a band restored
        from it continues bit for bit."""
        return {"x": self.x.copy(), "v": self.v.copy(), "f": self.f.copy(), "U": float(self.U),
                "lst": [np.array(a, copy=True) for a in self._lst], "path": self.path.copy()}

    def set_state(self, state: dict) -> None:
        for key in ("x", "v", "f"):
            setattr(self, key, np.array(state[key], dtype=np.float64))
        self._lst = tuple(np.asarray(a) for a in state["lst"])
        self.U = float(state["U"])
        self.path = np.array(state["path"], dtype=np.float64)

    def close(self) -> None:
        """Nothing to release."""


@dataclass(frozen=True)
class SolidData:
    """The crystal's continuum data: number density ``rho`` [sigma^-2] (m = 1), lattice constant
    ``a`` [sigma], 2D elastic constants [eps/sigma^2].  At kT > 0 the zero-pressure density and the
    isothermal (stress-strain) constants of ``hybrid solid props``: a static strain in the bath is
    isothermal; the SPH's waves are adiabatic through its EOS (:class:`CalibratedEOS`)."""

    rho: float
    a: float
    C11: float
    C12: float
    C66: float

    @property
    def K2(self) -> float:
        """2D bulk modulus (C11 + C12)/2."""
        return 0.5 * (self.C11 + self.C12)

    @property
    def c_l(self) -> float:
        return math.sqrt(self.C11 / self.rho)

    @property
    def c_t(self) -> float:
        return math.sqrt(self.C66 / self.rho)


def cold_solid(potential: PairPotential) -> SolidData:
    """:class:`SolidData` of the potential's triangular crystal at kT = 0 (lattice sums, :mod:`md.elastic`)."""
    from md.elastic import lattice_sums, zero_pressure_density

    rho = zero_pressure_density(potential)
    B = lattice_sums(potential, rho)["B"]
    return SolidData(rho, math.sqrt(2.0 / (math.sqrt(3.0) * rho)), float(0.5 * (B[0] + B[3])), float(B[1]),
                     float(B[2]))


@dataclass(frozen=True, eq=False)
class CalibratedEOS:
    r"""The crystal's equation of state as the band's SPH solid takes it:
    :math:`P(\rho, e) = [P_0(\rho, e) - P_{ref}]/\kappa^2` (``eos`` :math:`P_0`, ``scale`` :math:`1/\kappa^2`).

    The SPH passes :math:`\kappa` times its law's stress across a plane and strains its density by
    :math:`\kappa` times the true strain (:func:`gradient_factor`), so dividing by :math:`\kappa^2`
    gives the crystal's bulk response, isothermal for a state built at :math:`e_0(\rho, kT)` and
    adiabatic for its waves.  ``p_ref`` is the fit's own pressure at the crystal's measured
    zero-pressure state (:class:`SolidBand`: :math:`P_0(\rho_0, e_0(\rho_0, kT))`), so the unstrained band
    is unstressed in both engines.  Temperature, energy and heat capacity are those of ``eos``;
    :math:`c^2 = (\partial P/\partial\rho)_e + (P/\rho^2)(\partial P/\partial e)_\rho` of the scaled law.
    """

    eos: object
    scale: float
    p_ref: float = 0.0

    @property
    def name(self) -> str:
        return f"calibrated {getattr(self.eos, 'name', type(self.eos).__name__)}"

    def pressure(self, rho, e):
        return self.scale * (np.asarray(self.eos.pressure(rho, e), dtype=np.float64) - self.p_ref)

    def temperature(self, rho, e):
        return self.eos.temperature(rho, e)

    def energy(self, rho, kT):
        return self.eos.energy(rho, kT)

    def heat_capacity(self, rho, e):
        return self.eos.heat_capacity(rho, e)

    def sound_speed(self, rho, e):
        rho, e = np.asarray(rho, dtype=np.float64), np.asarray(e, dtype=np.float64)
        p0 = np.asarray(self.eos.pressure(rho, e), dtype=np.float64)
        h = 1e-6 * np.maximum(np.abs(e), 1.0)
        dpde = (np.asarray(self.eos.pressure(rho, e + h)) - np.asarray(self.eos.pressure(rho, e - h))) / (2.0 * h)
        c2 = np.asarray(self.eos.sound_speed(rho, e), dtype=np.float64) ** 2
        c2 = self.scale * (c2 + (self.pressure(rho, e) - p0) * dpde / (rho * rho))
        return np.sqrt(c2)

    def todict(self) -> dict:
        return {"name": self.name, "eos": self.eos.todict(), "scale": self.scale, "p_ref": self.p_ref}


def check_scales(spacing, dr) -> None:
    """The scale separation of the handshake (issue 15): an SPH spacing of 4 to 8 lattice constants and
    a weight-function range in (1, 3] spacings; one-line ValueErrors (:mod:`hybrid.core.checks`).
    :class:`BandParams` checks its own with it, and so may a caller that sets them before building one."""
    integer_in("spacing", spacing, 4, 8, " lattice constants")
    in_range("dr", dr, 1.0, 3.0, low_open=True, note=" SPH spacings")


def ghost_rows(dr: float) -> int:
    """Weightless slaved rows inside the atoms for a weight-function range ``dr`` (SPH spacings): its
    reach plus one hat."""
    return int(math.ceil(dr)) + 1


def gradient_factor(kernel: WeightFunction, spacing: float, rho: float) -> float:
    r"""The SPH lattice's velocity-gradient factor :math:`\kappa`: :math:`\langle\nabla v\rangle = \kappa\nabla v`
    for a linear field on the square lattice of ``spacing`` (masses :math:`\rho s^2`).

    Measured with the engine (:meth:`sph.system.SPHSystem.fields`) at the centre of a periodic
    block.  The same lattice sum sets the traction a uniform stress passes across a plane,
    :math:`\kappa\sigma`, so the SPH solid's long-wave moduli are :math:`\kappa^2` times its
    input (1.0032 for Monaghan's function at dr = 2.5 s, 1.0246 at 2 s); :class:`SolidBand` divides
    its moduli by :math:`\kappa^2` so that SPH and atoms have the same stiffness.
    """
    n = 4 * int(math.ceil(kernel.dr / spacing)) + 4
    x = (np.stack(np.meshgrid(np.arange(n), np.arange(n), indexing="xy"), -1).reshape(-1, 2) + 0.5) * spacing
    law = elastic(1.0)
    st = SPHState(x, 0.0, 0.0, rho * spacing ** 2, Box([n * spacing] * 2), h=law.initial_history(n * n, 2, rho))
    sys = SPHSystem(st, SPHParams(kernel, LinearEOS(1.0, rho), law=law))
    c = int(np.argmin(((x - 0.5 * n * spacing) ** 2).sum(axis=1)))
    st.v[:, 1] = x[:, 1] - x[c, 1]
    return float(sys.fields(st.pack()).grad_v[c, 1, 1])


def grip_offset(kernel: WeightFunction, spacing: float, rho: float, rows: int = 24) -> float:
    r"""Where the SPH solid's grips hold it: the distance [sigma] behind a grip's inner row at which the
    uniform strain of the material it holds, continued, reaches the grip's displacement.

    A grip is ``ceil(dr)`` boundary rows with a programmed velocity (:class:`SolidBand`); under the elastic
    law without a clamp their stress follows the velocity gradient their neighbours give them
    (:mod:`sph.material`).  The inner row's gradient sums its rigid neighbour behind it and the moving
    material in front alike, so it strains as part of the material and the grip acts behind it.  For
    Monaghan's function at dr = 2 s this is exactly s/2: only the rows at one spacing enter a particle's
    sums, so in uniaxial strain the rows split into two interleaved chains (the odd-even pattern of the
    stress-free zigzag), each row's stress set by its two neighbours of the other chain.  The chain through
    the inner row is held at it; the other is held through the inner row's stress, the first free row
    against the outer row, so one spacing further back, at the outer row; the uniform field's zero lies
    between them, s/2 behind the inner row: the grips of an SPH column of N free rows pass
    :math:`C_{11}\Delta/((N+2)s)`, not :math:`C_{11}\Delta/((N+1)s)`.  (A crystal's grip of rigid atom rows
    acts at its inner row: with nearest-neighbour bonds the affine field is the equilibrium.)

    Measured with the engine, as :func:`gradient_factor`: a periodic column of ``rows`` free rows between two
    grips in uniaxial strain (x-uniform y displacements), its static equilibrium solved from the linear
    forces (:meth:`sph.system.SPHSystem.rhs`) of each row's unit displacement, the stress at every
    particle, boundary rows included, the one its own gradient of the displacement builds
    (:meth:`sph.system.SPHSystem.fields`); the free rows' field fitted by a line plus the zigzag
    :math:`(-1)^k`, away from the grips, and the line continued to the grips' displacements.
    """
    s, nb = spacing, int(math.ceil(kernel.dr / spacing))
    cols = 2 * nb + 2
    ys = (np.arange(rows + 2 * nb) + 0.5) * s
    x = np.array([[(c + 0.5) * s, y] for y in ys for c in range(cols)])
    k_row = np.repeat(np.arange(rows + 2 * nb) - nb, cols)  # free rows 0..rows-1, grips below and above
    grip = (k_row < 0) | (k_row >= rows)
    law = elastic(0.5)
    n = len(x)
    st = SPHState(x, 0.0, 0.0, rho * s * s, Box([cols * s, (rows + 2 * nb + 8) * s], periodic=[True, False]),
                  boundary=grip, kT_wall=np.where(grip, 1.0, np.nan), h=law.initial_history(n, 2, rho))
    sys = SPHSystem(st, SPHParams(kernel, LinearEOS(0.5, rho), law=law))

    def forces(u, amplitude=1e-6):
        """Mean y force per free row for y displacements ``u`` (n,), per unit displacement (the linear part:
        the carried density is nonlinear in the gradient)."""
        y = st.pack()
        v = unpack(y, n, 2, sys.n_history)[1]
        v[:, 1] = amplitude * u
        g = sys.fields(y).grad_v[:, 1, 1]  # d u_y / d y as the SPH sums it, every particle
        v[:, 1] = 0.0
        h = history(y, n, 2, sys.n_history)
        h[:, 0], h[:, 3] = -0.5 * g, 0.5 * g  # deviatoric stress 2 mu (eps - tr eps / 2), mu = 1/2
        h[:, 4] = rho / (1.0 + g)
        acc = unpack(sys.rhs(0.0, y), n, 2, sys.n_history)[1][:, 1]
        return np.array([acc[k_row == k].mean() for k in range(rows)]) / amplitude

    K = np.column_stack([forces((k_row == k).astype(float)) for k in range(rows)])
    u = np.linalg.solve(K, -forces((k_row >= rows).astype(float)))  # the top grip moved by 1, the bottom at rest
    k = np.arange(rows)
    mid = (k >= 2 * nb + 2) & (k < rows - 2 * nb - 2)
    a, b = np.linalg.lstsq(np.column_stack([np.ones(mid.sum()), k[mid], (-1.0) ** k[mid]]), u[mid], rcond=None)[0][:2]
    return float(0.5 * ((1.0 - a) / b - rows - (-a / b) - 1.0) * s)  # beyond the inner rows k = -1, rows


def smear_difference(potential: PairPotential, solid: SolidData, dr: float, kernel: str, spacing: float) -> float:
    r""":math:`\delta = c_S - c_M` [sigma^2]: how much further the SPH's pair sums smear a weight gradient
    than the atoms' bonds (third over first y moment of each, over 6).

    A weight :math:`\alpha(y)` gives the SPH particles the force density
    :math:`\sigma\,d(\alpha + c_S\alpha'')/dy` (Taylor expansion of the pair sum, even moments
    vanish), with :math:`c_S = \sum_J \Delta y^3\partial_y w / (6\sum_J \Delta y\,\partial_y w)` on
    the square lattice, and the atoms :math:`-\sigma\,d(\alpha + c_M\alpha'')/dy` with the same
    moments of the bonds' force response to a strain along y.  Stress weights
    :math:`\tilde\alpha = \alpha - \delta\alpha''` on the SPH side make the two cancel to this
    order, so the coupling zone carries a uniform stress uniformly.
    """
    W = WeightFunction(kernel, dr, 2)
    k = int(math.ceil(dr / spacing))
    g = np.arange(-k, k + 1) * spacing
    X, Y = np.meshgrid(g, g, indexing="xy")
    r = np.hypot(X, Y).ravel()
    dy = Y.ravel()
    ok = r > 0
    dwy = W.derivative(r[ok]) * dy[ok] / r[ok]
    c_s = np.sum(dy[ok] ** 3 * dwy) / (6.0 * np.sum(dy[ok] * dwy))
    # bonds of the triangular crystal within the cutoff, and their force response to a strain eps_yy
    a = solid.a
    n = int(math.ceil(potential.r_cut / a)) + 1
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1), indexing="xy")
    bx = (a * (i + 0.5 * (j % 2))).ravel()
    by = (a * math.sqrt(3.0) / 2.0 * j).ravel()
    h = 1e-6

    def fy(e):
        y = by * (1.0 + e)
        rr = np.hypot(bx, y)
        use = (rr > 0) & (rr < potential.r_cut)
        F = np.zeros_like(rr)
        F[use] = potential(rr[use])[1]
        return np.where(use, F * y / np.where(rr > 0, rr, 1.0), 0.0)

    dfy = (fy(h) - fy(-h)) / (2.0 * h)
    c_m = np.sum(by ** 3 * dfy) / (6.0 * np.sum(by * dfy))
    return float(c_s - c_m)


@dataclass(frozen=True, eq=False)
class BandParams:
    """Geometry, material and numerics of the band (reduced units eps = sigma = m = 1).

    Lengths are in SPH spacings ``s = spacing * a`` unless said otherwise.  ``eos`` defaults to
    :class:`sph.eos.LinearEOS` with :math:`K_2` of ``solid``; the SPH solid's shear modulus is
    ``C66`` (:func:`sph.material.elastic`).  ``kT`` is the fine-scale bath's temperature (0: the
    damping only absorbs); at kT > 0 ``solid`` and ``eos`` must be the crystal's at that kT (``hybrid
    solid props``, :func:`hybrid.solid.load`: zero-pressure density, isothermal constants, the
    Mie-Grueneisen EOS), the SPH takes ``eos`` as :class:`CalibratedEOS` and starts with
    ``eos.energy(rho, kT)``, the atoms with Maxwell velocities at 2 kT on the lattice (:meth:`SolidBand._maxwell`).
    ``free_x``: free ends along x instead of the period (:class:`Layout`).  ``artificial_stress_share``: the
    SPH law's (:class:`sph.material.StressLaw`; 'returned' gives the artificial stress's share of a tension
    back, so the SPH passes its law's traction whole).
    """

    potential: PairPotential
    solid: SolidData
    eos: object = None
    kT: float = 0.0
    spacing: int = 4
    kernel: str = "monaghan"
    dr: float = 2.0
    columns: int = 1
    sph_rows: int = 12
    sph_rows_top: int | None = None
    overlap: int = 8
    md_rows: int = 4
    dt: float = 0.005
    substeps: int = 10
    damping: float = 1.0
    artificial_stress: float = 0.0
    artificial_stress_share: str = "kept"
    skin: float = 0.3
    seed: int = 1
    moment_correction: bool = True
    midpoint_iterations: int = 2
    filter_rows: int = 4
    damping_ramp: float = 8.0
    free_x: bool = False
    law: str = "jaumann"

    def __post_init__(self):
        check_scales(self.spacing, self.dr)
        integer_in("columns", self.columns, 1)
        integer_in("sph_rows", self.sph_rows, 1)
        require("sph_rows_top", self.sph_rows_top is None or count(self.sph_rows_top), "None or an integer >= 1",
                self.sph_rows_top)
        integer_in("overlap", self.overlap, 2)
        integer_in("md_rows", self.md_rows, 0)
        in_range("dt", self.dt, 0.0, 0.02, low_open=True)
        integer_in("substeps", self.substeps, 1)
        positive("damping_ramp", self.damping_ramp, " SPH spacings")
        integer_in("filter_rows", self.filter_rows, 0, 8)
        integer_in("midpoint_iterations", self.midpoint_iterations, 1)
        in_range("damping", self.damping, 0.0, 0.5 / (self.dt * self.substeps),
                 note=" (damping times the SPH step <= 0.5)")
        at_least("kT", self.kT, 0.0)
        at_least("artificial_stress", self.artificial_stress, 0.0)
        one_of("artificial_stress_share", self.artificial_stress_share, SHARES)
        positive("skin", self.skin)
        require("free_x", isinstance(self.free_x, bool), "True or False", self.free_x)
        one_of("kernel", self.kernel, ("monaghan", "lucy", "cusp"))
        one_of("law", self.law, LAWS)
        require("law", self.law != "cauchy-born" or (self.kT > 0) == (self.eos is not None),
                "'jaumann' where 'cauchy-born' lacks its data: the crystal's eos at kT > 0 (none at kT = 0)", self.law)

    @property
    def s(self) -> float:
        """SPH spacing [sigma]."""
        return self.spacing * self.solid.a

    @property
    def boundary_rows(self) -> int:
        return int(math.ceil(self.dr))

    @property
    def ghost_rows(self) -> int:
        return ghost_rows(self.dr)

    def todict(self) -> dict:
        out = {k: getattr(self, k) for k in ("kT", "spacing", "kernel", "dr", "columns", "sph_rows", "sph_rows_top", "overlap",
                                             "md_rows", "dt", "substeps", "damping", "artificial_stress",
                                             "artificial_stress_share", "skin",
                                             "seed", "free_x", "law")}
        out.update(potential=self.potential.todict(), solid=vars(self.solid),
                   eos=(self.eos.todict() if self.eos is not None else "linear"))
        return out


@dataclass
class Layout:
    """Rows of the band (heights in sigma): SPH rows ``y_rows``, the atom edges, the overlaps.

    The material spans ``x0 <= x <= x0 + lx``: periodic in x (``periodic_x``, ``x0 = 0``) or with free
    ends, then inside a box ``box_x`` wide with a vacuum margin ``x0`` on either side (the SPH's
    range plus a spacing), the SPH columns at the centres of cells ``s`` wide, the atoms' rows
    across the same width.
    """

    lx: float
    ly: float
    y_rows: np.ndarray
    y_bottom: float
    y_top: float
    overlap: float
    ghost: float
    x0: float = 0.0
    periodic_x: bool = True

    @property
    def box_x(self) -> float:
        return self.lx + 2.0 * self.x0

    def alpha(self, y, derivative: int = 0) -> np.ndarray:
        """SPH energy weight at height ``y``: 1 outside the atoms, 0 in the MD, smooth steps between
        (or its y derivative of order ``derivative``)."""
        y = np.asarray(y, dtype=np.float64)
        up = blend(y, self.y_top - self.overlap, self.y_top, derivative)
        down = blend(y, self.y_bottom + self.overlap, self.y_bottom, derivative)
        mid = np.where(y > 0.5 * (self.y_bottom + self.y_top), up, down)
        outside = (y >= self.y_top) | (y <= self.y_bottom)
        return np.where(outside, 1.0 if derivative == 0 else 0.0, mid)

    def damping(self, y, ramp: float) -> np.ndarray:
        """Profile of the fine-scale damping: 0 at the MD end of each coupling zone, rising over ``ramp``
        (the same smooth step) to 1, and 1 on to the atom edge."""
        y = np.asarray(y, dtype=np.float64)
        reach = self.overlap + self.ghost
        up = blend(y, self.y_top - reach, self.y_top - reach + ramp)
        down = blend(y, self.y_bottom + reach, self.y_bottom + reach - ramp)
        return np.where(y > 0.5 * (self.y_bottom + self.y_top), up, down)

    def slaved(self, y) -> np.ndarray:
        """Heights inside a coupling zone (an atom edge to the end of its ghost rows)."""
        y = np.asarray(y, dtype=np.float64)
        reach = self.overlap + self.ghost
        eps = 1e-9
        return (((y >= self.y_bottom - eps) & (y <= self.y_bottom + reach + eps))
                | ((y <= self.y_top + eps) & (y >= self.y_top - reach - eps)))


def layout(p: BandParams) -> Layout:
    """Row heights of :class:`BandParams` (module docstring)."""
    s = p.s
    nb, ns = p.boundary_rows, p.sph_rows
    nt = ns if p.sph_rows_top is None else p.sph_rows_top
    n_atoms_rows = 2 * p.overlap + p.md_rows
    nrows = 2 * nb + ns + nt + n_atoms_rows + 1
    y_rows = (np.arange(nrows) + 0.5) * s
    y_bottom = y_rows[nb + ns]
    y_top = y_rows[nb + ns + n_atoms_rows]
    x0 = (math.ceil(p.dr) + 1) * s if p.free_x else 0.0
    return Layout(p.columns * s, nrows * s, y_rows, float(y_bottom), float(y_top), p.overlap * s,
                  p.ghost_rows * s, x0, not p.free_x)


def _strain_map(x: np.ndarray, strain: np.ndarray, origin: np.ndarray) -> np.ndarray:
    r"""Affine positions :math:`\mathbf x + \varepsilon(\mathbf x - \mathbf o)` (``strain`` 2 x 2 displacement gradient)."""
    return x + (x - origin) @ np.asarray(strain, dtype=np.float64).T


class SolidBand:
    """The coupled band of the module docstring, optionally under a uniform strain.

    ``strain`` (2 x 2 displacement gradient :math:`\\partial u_a/\\partial x_b`; periodic in x, only
    :math:`\\varepsilon_{yy}` and :math:`\\varepsilon_{xy}` keep the width) maps every
    particle affinely about the band's centre; the SPH starts with the stress of its law at that
    strain.  ``drive(t)`` returns the programmed velocities (bottom, top) of the boundary rows,
    each (2,) (default at rest).  ``crack_length`` (free ends only): a seed crack on the mid-plane
    from the left end, ``crack_length`` sigma long from the first atom column: the atoms of the
    faces carry ``side`` = -1 below, +1 above (0 the others) and pairs of opposite labels do not
    interact (:func:`md.loading.cut_pairs`, as :mod:`hybrid.crack`); the atom rows are then of
    even number, so that the mid-plane lies between two.  ``atoms``: the engine of the atoms
    (:class:`NativeAtoms`, the seam's members; ``hybrid.lammps.band.LammpsBand`` for LAMMPS); the band
    reaches them only through it, the coupled atoms' velocities and positions per SPH step.
    """

    def __init__(self, p: BandParams, strain=None, drive=None, crack_length: float | None = None,
                 atoms=NativeAtoms):
        self.p = p
        self.lay = lay = layout(p)
        self.drive = drive if drive is not None else (lambda t: (np.zeros(2), np.zeros(2)))
        sol = p.solid
        strain = np.zeros((2, 2)) if strain is None else np.asarray(strain, dtype=np.float64)
        if lay.periodic_x and (abs(strain[0, 0]) > 0 or abs(strain[1, 0]) > 0):
            raise ValueError("strain: only eps_yy and eps_xy (d u_x/d y) keep the periodic width")
        if crack_length is not None and (lay.periodic_x or not 0 < crack_length < lay.lx):
            raise ValueError(f"crack_length: needs free ends (free_x) and must be in (0, {lay.lx:g}), got {crack_length}")
        self.strain = strain
        origin = np.array([lay.x0 + 0.5 * lay.lx, 0.5 * (lay.y_bottom + lay.y_top)])
        self.rng = np.random.default_rng(p.seed)
        # atoms: close-packed rows along x between the two atom edges
        a, d = sol.a, sol.a * math.sqrt(3.0) / 2.0
        nx = p.columns * p.spacing
        nrow = int(math.floor((lay.y_top - lay.y_bottom) / d))
        if crack_length is not None:
            nrow -= nrow % 2
        i, j = np.meshgrid(np.arange(nx), np.arange(nrow), indexing="xy")
        X = np.column_stack([(lay.x0 + a * (i + 0.5 * (j % 2) + 0.25)).ravel(),
                             (lay.y_bottom + 0.5 * (lay.y_top - lay.y_bottom - (nrow - 1) * d) + d * j).ravel()])
        self.c = 1.0 - lay.alpha(X[:, 1])  # atoms' energy weights
        self.mu = self.c.copy()  # weighted masses (m = 1)
        X_ref = X
        X = _strain_map(X, strain, origin)
        self.X = X.copy()
        self.md_box = Box([lay.box_x, lay.ly], periodic=[lay.periodic_x, False])
        self.side = np.zeros(0, np.int64)
        if crack_length is not None:
            face = X_ref[:, 0] < X_ref[:, 0].min() + crack_length
            self.side = np.where(face, np.where(X[:, 1] > origin[1], 1, -1), 0).astype(np.int64)
        self.pot = p.potential
        # SPH: square lattice rows, the deep MD interior left out
        s = p.s
        ys = lay.y_rows
        inside = (ys > lay.y_bottom + 1e-9) & (ys < lay.y_top - 1e-9)
        keep = ~inside | lay.slaved(ys)
        cols = lay.x0 + (np.arange(p.columns) + 0.5) * s
        xs = np.array([[cx, y] for y in ys[keep] for cx in cols])
        nb = p.boundary_rows
        self.boundary = (xs[:, 1] < ys[nb] - 1e-9) | (xs[:, 1] > ys[-nb - 1] + 1e-9)
        self.alpha = lay.alpha(xs[:, 1])
        self.smear = smear_difference(self.pot, sol, p.dr * p.s, p.kernel, p.s) if p.moment_correction else 0.0
        self.beta = np.clip(self.alpha - self.smear * lay.alpha(xs[:, 1], 2), 0.0, 1.0)
        self.slaved = lay.slaved(xs[:, 1]) & ~self.boundary
        self.free = ~self.slaved & ~self.boundary
        self.weightless = self.slaved & (self.beta == 0.0)
        xs_ref = xs
        xs = _strain_map(xs, strain, origin)
        self.Xs = xs.copy()
        mass = sol.rho * s * s
        self.kernel = WeightFunction(p.kernel, p.dr * s, 2)
        self.kappa = kap = gradient_factor(self.kernel, s, sol.rho)
        ns = xs.shape[0]
        artificial = {"artificial_stress": p.artificial_stress, "spacing": (s if p.artificial_stress > 0 else None),
                      "artificial_stress_share": p.artificial_stress_share}
        if p.law == "cauchy-born":  # the crystal's bonds carry the elastic stress (coupling.cauchy_born)
            from .cauchy_born import ThermalPart, crystal_law, gradient_response

            eos = ThermalPart(LinearEOS(sol.K2, sol.rho) if p.eos is None else p.eos)
            thermal = {} if p.kT == 0 else {"constants": (sol.C11, sol.C12, sol.C66), "eos": eos, "kT": p.kT}
            law = crystal_law(self.pot, sol.rho, gradient_response(self.kernel, s, sol.rho), **thermal, **artificial)
            h = law.initial_history(ns, 2, sol.rho)
            F = np.eye(2) + strain  # the body's deformation (the law undoes the SPH's gradient factor)
            h[:, :4] = F.ravel()
            h[:, 4] = sol.rho / np.linalg.det(F)
        else:
            if p.eos is None:
                eos = LinearEOS(sol.K2 / kap ** 2, sol.rho)
            else:
                eos = CalibratedEOS(p.eos, 1.0 / kap ** 2,
                                    float(p.eos.pressure(sol.rho, p.eos.energy(sol.rho, p.kT))))
            law = elastic(sol.C66 / kap ** 2, **artificial)
            h = law.initial_history(ns, 2, sol.rho)
            eps = 0.5 * (strain + strain.T)
            tr = kap * np.trace(eps)  # the state the SPH's own gradients would have built
            S = 2.0 * sol.C66 / kap * (eps - 0.5 * np.trace(eps) * np.eye(2))
            h[:, :4] = S.ravel()
            h[:, 4] = sol.rho / (1.0 + tr)
        self._law = law
        e0 = self._isotherm(eos, h)
        # the boundary rows at the run's kT (their energy is the EOS's there; at kT = 0 the default barotropic
        # law ignores it, and the state wants kT_wall > 0)
        st = SPHState(xs, 0.0, e0, mass, Box([lay.box_x, lay.ly], periodic=[lay.periodic_x, False]),
                      boundary=self.boundary, kT_wall=np.where(self.boundary, p.kT if p.kT > 0 else 1.0, np.nan), h=h)
        self.sph = SPHSystem(st, SPHParams(self.kernel, eos, law=law), weight=self.beta)
        self.y = st.pack()
        self.ms = st.m.copy()
        self.label = np.where(self.boundary, BOUNDARY, SYSTEM)
        # the bridge between the atoms and the slaved SPH particles
        Cidx = np.flatnonzero(self.slaved)
        self.Cidx = Cidx
        N = hat_basis(X_ref, xs_ref[Cidx], s, lay.lx, lay.periodic_x)  # on the unstrained lattice: the map is affine
        self.gamma = p.damping * lay.damping(self.X[:, 1], p.damping_ramp * s) * (N.getnnz(axis=1) > 0)
        F = row_filter(xs_ref[Cidx], s, p.filter_rows)
        # the atoms the bridge's operators act on: every one (rows no hat reaches are empty), or the coupled
        # ones alone for an engine that hands only those across (NativeAtoms)
        self.coupled = np.asarray(abs(N).sum(axis=1)).ravel() > 0  # as Bridge's own mask
        index = np.flatnonzero(self.coupled) if atoms.coupled_only else None
        self.atom_index = np.arange(len(X)) if index is None else index
        ci = self.c[self.atom_index]
        self._bath_T = p.kT * ci  # each coupled atom's bath temperature (_damp)
        self._bath_rate = self.gamma[self.atom_index] * (1.0 - ci) / ci  # the fine-scale bath's rates (_damp)
        self._eta = np.empty((len(self.atom_index), 2))  # the damping's and the bath's normals, drawn in place
        self._eta_b = np.empty_like(self._eta)
        self._bath_h, self._bath_f = None, None  # the bath's factors (coupling.bridging.bath_factors) and their step
        #: The atoms no hat reaches (the pure MD) and the rate of a Langevin bath at kT on them (0: none;
        #: :meth:`_interior_bath`, e.g. the coupled crack's thermalisation, :mod:`hybrid.coupled_crack`).
        self.interior = ~self.coupled
        self._interior_slot = np.where(self.interior, np.cumsum(self.interior) - 1, -1)  # their noise rows
        self._n_interior = int(np.count_nonzero(self.interior))
        self.interior_rate = 0.0
        if index is not None:
            N = N[index]
        ia = self.atom_index
        self.bridge = Bridge(N, self.mu[ia], self.alpha[Cidx] * self.ms[Cidx], self.gamma[ia], F)
        v0 = self._maxwell(np.random.default_rng([p.seed, 2])) if p.kT > 0 else np.zeros_like(X)
        self.atoms = atoms(X=X, v=v0, c=self.c, mu=self.mu, side=self.side, box=self.md_box, potential=self.pot,
                           dt=p.dt, skin=p.skin, index=index, ops=self.bridge.ops)
        # state of the integrator
        self.t = 0.0
        self.steps = 0
        self.work = 0.0
        self.absorbed = 0.0
        nh = self.sph.n_history
        self._dh = np.zeros((ns, nh))
        self._evaluate_forces()
        self._start_ledger()

    def _isotherm(self, eos, h: np.ndarray):
        """Energy per mass on the bath's isotherm of particles with history ``h``: the EOS's at the carried
        density (0 at kT = 0 under the Jaumann law), plus the bonds' :math:`W(F)/\\rho_0` under the
        Cauchy-Born law (:func:`sph.material.elastic_energy`)."""
        e = np.asarray(eos.energy(h[:, 4], self.p.kT), dtype=np.float64) if self.p.kT > 0 else np.zeros(len(h))
        if self.p.law == "cauchy-born":
            w = np.empty(len(h))
            elastic_energy(self._law.params, np.ascontiguousarray(h), w)
            e = e + w
        return e

    def _maxwell(self, rng: np.random.Generator) -> np.ndarray:
        r"""Atom velocities for the crystal's kT from the perfect lattice, the thermal start of every band.

        Variance :math:`2kT/m` per component whatever the weight: equipartition between kinetic and
        (harmonic) potential energy leaves kT within a few vibrations, and the thermal pressure with it
        (at kT the crystal expanded by ``solid.rho`` is then at zero pressure).  In the coupling zones only
        the fine part, :math:`(I - N\phi)\mathbf v` (:mod:`coupling.bridging`), scaled by
        :math:`\sqrt{n_c/(n_c - n_K)}` for the :math:`n_K` coarse degrees of freedom per axis it takes from
        the :math:`n_c` coupled atoms: the atoms' thermal motion is not SPH kinetic energy, the slaved
        particles start at rest.  Measured with :func:`coupling.patch.thermal_average` from the start (the
        kT patch band of ``tests/test_solid_handshake_kT.py``, 300 SPH steps, 2 seeds): a full draw gave
        the slaved particles a coarse kinetic energy of 160 to 250 kT and the free SPH 4 to 7 kT per
        particle, this start 0.02 kT; the atoms' temperature 0.93 to 1.00 kT (full draw 0.98 to 1.05), the
        net force on the coupling zone within its standard error of zero for both.  The other atoms'
        weighted momentum removed (the coupled ones' is zero with their coarse part).  The bath then holds each
        atom at :math:`c_i kT` on its weighted mass :math:`c_i m` (:func:`coupling.bridging.damp`).
        """
        v = math.sqrt(2.0 * self.p.kT) * rng.standard_normal(self.X.shape)
        coupled = self.coupled
        nc = int(coupled.sum())
        if nc > 0:
            vc = v[self.atom_index]
            fine = (vc - self.bridge.N @ self.bridge.coarse(vc)) * math.sqrt(nc / (nc - self.bridge.n_slaved))
            v[self.atom_index] = np.where(self.bridge.ops[11][:, None], fine, vc)
        rest = ~coupled
        if rest.any():
            v[rest] -= (self.mu[rest] @ v[rest]) / self.mu[rest].sum()
        return v

    # ---------------------------------------------------------------- the atoms (the engine seam, NativeAtoms)
    @property
    def x(self) -> np.ndarray:
        """Atom positions (n, 2), unwrapped, in the band's order."""
        return self.atoms.x

    @x.setter
    def x(self, value) -> None:
        self.atoms.x = value

    @property
    def v(self) -> np.ndarray:
        return self.atoms.v

    @v.setter
    def v(self, value) -> None:
        self.atoms.v = value

    @property
    def f(self) -> np.ndarray:
        """Weighted pair forces on the atoms (n, 2)."""
        return self.atoms.f

    @property
    def U(self) -> float:
        """Weighted pair energy of the atoms."""
        return self.atoms.U

    @property
    def _lst(self):
        return self.atoms._lst

    def site_energies(self) -> np.ndarray:
        """Weighted potential energy of each atom (sums to the weighted pair energy)."""
        return self.atoms.site_energies()

    def generalized_force(self) -> np.ndarray:
        r"""The SPH's force on the atoms, :math:`\phi^T\mathbf F_C` (n, 2), zero on those the hats do not reach."""
        g = np.zeros_like(self.X)
        g[self.atom_index] = self.bridge.transfer(self.F_C)
        return g

    def close(self) -> None:
        """Release the atoms' engine (a LAMMPS instance)."""
        self.atoms.close()

    def _views(self, y):
        n, nh = self.sph.n, self.sph.n_history
        x, v, e = unpack(y, n, 2, nh)
        return x, v, e, history(y, n, 2, nh)

    def _sph_eval(self, y):
        """SPH rates at flat state ``y`` and the pair rates the boundary rows give the rest."""
        d = self.sph.rhs(self.t, y)
        acc_b, de_b = self.sph.pair_rates(self.label, SYSTEM, BOUNDARY)
        return d, acc_b, de_b

    def _evaluate_forces(self) -> None:
        """SPH forces at the current state: free accelerations, forces on the slaved particles."""
        _, v, _, _ = self._views(self.y)
        v[self.Cidx] = self.bridge.coarse(self.atoms.coupled_v())
        d, self._acc_b, _ = self._sph_eval(self.y)
        _, acc, _, dh = self._views(d)
        self.acc = acc.copy()
        if self.steps == 0:
            self._dh = dh.copy()
        b = self.beta[self.Cidx]
        self.F_C = (np.where(b > 0, b, 1.0) * self.ms[self.Cidx])[:, None] * acc[self.Cidx]

    def _start_ledger(self) -> None:
        """The ledger's reference energy and the integrators' books from here (module docstring, Ledger)."""
        e = self.energy()
        self.E0 = e["total"]
        self._xc = self.bridge.coarse(self.atoms.coupled_x() - self.X[self.atom_index])
        self._ref = np.array([e["md_potential"], e["sph_internal"], self._kick_offset(), *self.atoms.path])
        self._books = np.zeros(3)  # the boundary rows' heat, the SPH forces' trapezoid work, the slaved kick's term

    def _inner_acc(self) -> np.ndarray:
        r"""The free SPH particles' acceleration from their pairs without a boundary row (the ledger's
        :math:`\mathbf F_i` per weighted mass; module docstring)."""
        fr = self.free
        return self.acc[fr] - self._acc_b[fr]

    def _kick_offset(self) -> float:
        r"""The free SPH kicks' kinetic offset :math:`B_S = \tfrac{\Delta t^2}8\sum_{free}\mathbf F_i\cdot\mathbf F/m`
        (:math:`\mathbf F` the SPH force, :math:`\mathbf F_i` its part from the pairs without a boundary row)."""
        fr = self.free
        Dt = self.p.dt * self.p.substeps
        mw = (self.alpha * self.ms)[fr]
        return 0.125 * Dt * Dt * float(np.sum(mw[:, None] * self._inner_acc() * self.acc[fr]))

    def _slow_kick(self, h: float) -> None:
        """Half kick of the free SPH particles by the SPH forces; books the drive's work."""
        _, v, _, _ = self._views(self.y)
        fr = self.free
        v0 = v[fr].copy()
        v[fr] += h * self.acc[fr]
        mw = (self.alpha * self.ms)[fr]
        self.work += h * float(np.sum(mw[:, None] * self._acc_b[fr] * 0.5 * (v0 + v[fr])))

    def _md_substeps(self) -> None:
        self.atoms.substeps(self.bridge.transfer(self.F_C), self.p.substeps)

    def _damp(self, h: float, v: np.ndarray | None = None) -> None:
        r"""Fine-scale damping (and bath noise at kT > 0) over ``h`` (:func:`coupling.bridging.damp`) of the
        coupled atoms' velocities ``v`` (default: fetched from the engine), written back; at kT > 0 then the
        fine-scale bath (:func:`coupling.bridging.bath`), both in one call (:func:`coupling.bridging.damp_bath`,
        the bath's factors kept for the step length); their take, heat net of the noise at kT > 0, booked as
        absorbed.

        The bath's rate :math:`r_i = \gamma_i(1 - c_i)/c_i` tops the damping's :math:`\gamma_i` (on the weighted mass
        :math:`c_i m`) up to a friction :math:`\gamma_i m` of the atom's own mass: nothing at weight 1, 6600 per time
        unit on the outermost row of the kT patch (c = 1.5e-4), exact at any :math:`r_i h`.  With the damping alone
        the atoms of weight < 0.05 sat at 9 kT in the band of ``tests/test_solid_handshake_kT.py`` strained 1e-2 (its
        outermost rows, c = 1.5e-4 to 1.0e-2, at 40, 9.2, 3.3, 2.4 kT): their heavier neighbours' bonds (weights of
        neighbouring rows 2 to 9 times apart there) heat them at their vibration rate,
        :math:`\omega_i^2 = \sum_j \tfrac{c_i + c_j}{2c_i}\,k_{ij}`, 14-23 per time unit on those rows (12 in the pure
        MD), and the damping takes it at 1, so their weighted temperatures :math:`c_i T_i` (0.006 to 0.024 kT)
        followed their neighbours' instead of :math:`c_i kT` (README, "Solid handshake")."""
        p = self.p
        if v is None:
            v = self.atoms.coupled_v()
        if p.kT > 0:  # each atom's bath at c_i kT (coupling.bridging.damp), then the fine-scale bath, in one call
            if self._bath_h != h:  # the bath's decays and amplitudes, once per step length
                self._bath_h, self._bath_f = h, bath_factors(self._bath_rate, self.bridge.ops[11], h, p.kT)
            eta_d = self.rng.standard_normal(out=self._eta)
            taken = damp_bath(self.bridge.ops, v, h, self._bath_T, eta_d, *self._bath_f,
                              self.rng.standard_normal(out=self._eta_b))
            self.absorbed += taken[0]
            self.absorbed += taken[1]
        else:
            self.absorbed += damp(self.bridge.ops, v, h, np.zeros(0), np.zeros((1, 2)))
        self.atoms.put_v(v)
        if self.interior_rate > 0 and p.kT > 0:
            self._interior_bath(h)

    def _interior_bath(self, h: float) -> None:
        r"""The Langevin bath of the full-MD strip (:class:`md.loading.Langevin`; its
        :func:`md.loading.langevin_step`, the exact Ornstein-Uhlenbeck step
        :math:`\mathbf v \to e^{-rh}\mathbf v + \sqrt{kT(1 - e^{-2rh})/m}\,\boldsymbol\eta`) at the rate
        :attr:`interior_rate` on the atoms no hat reaches (weight 1, so their weighted mass is m and the step
        leaves every slaved velocity alone), over ``h``; its take (negative: the heat it supplies) booked as
        absorbed."""
        v = self.atoms.v
        noise = self.rng.standard_normal((self._n_interior, v.shape[1]))
        self.absorbed += langevin_step(v, self.mu, self._interior_slot, noise, math.exp(-self.interior_rate * h),
                                       self.p.kT)
        self.atoms.v = v

    def step(self) -> None:
        """One SPH step (``substeps`` MD steps; module docstring)."""
        p = self.p
        Dt = p.dt * p.substeps
        x, v, e, h = self._views(self.y)
        x0 = x.copy()
        self._damp(0.5 * Dt)
        self._slow_kick(0.5 * Dt)
        self._md_substeps()
        vbot, vtop = self.drive(self.t + 0.5 * Dt)
        top = self.boundary & (self.Xs[:, 1] > 0.5 * self.lay.ly)
        v[self.boundary & ~top] = vbot
        v[top] = vtop
        moving = self.free | self.boundary
        dX = Dt * v[self.free]  # the free particles' drift, for the ledger
        x[moving] += Dt * v[moving]
        C = self.Cidx
        xc = self.bridge.coarse(self.atoms.coupled_x() - self.X[self.atom_index])
        x[C] = self.Xs[C] + xc
        dXc, self._xc = xc - self._xc, xc  # the slaved particles' move: phi times the atoms'
        # midpoint rule for e and the history, the mid state iterated to (e_n + e_n+1)/2, (h_n + h_n+1)/2
        ym = self.y.copy()
        xm, vm, em, hm = self._views(ym)
        xm[:] = 0.5 * (x0 + x)
        vm[C] = (x[C] - x0[C]) / Dt
        h0 = h.copy()
        dh = self._dh
        sysm = ~self.boundary
        for _ in range(self.p.midpoint_iterations):
            hm[:] = h0 + 0.5 * Dt * dh
            d, _, de_b = self._sph_eval(ym)
            _, _, de, dh = self._views(d)
            dh = dh.copy()
            em[sysm] = e[sysm] + 0.5 * Dt * de[sysm]
        e[sysm] += Dt * de[sysm]
        h[:] = h0 + Dt * dh
        if p.kT > 0:  # weightless rows (beta = 0: no energy in the ledger, no stress in the forces) follow the
            # atoms on the bath's isotherm, so that their equation of state holds however far they are strained
            w = self.weightless
            e[w] = self._isotherm(self.sph.params.eos, h[w])
        self._dh = dh
        heat = Dt * float(np.sum((self.beta * self.ms)[sysm] * de_b[sysm]))
        self.work += heat
        self.t += Dt
        self.steps += 1
        F_old, fr = self.F_C, self.free
        Fi_old = self._inner_acc()
        self._evaluate_forces()
        self._slow_kick(0.5 * Dt)
        # the slaved particles' SPH force acted as a constant through the sub-steps; what it changed by
        v = self.atoms.coupled_v()
        dF = self.F_C - F_old
        V_before = self._views(self.y)[1][C]  # phi v, set by the force evaluation
        v += 0.5 * Dt * self.bridge.accelerate(self.bridge.transfer(dF))
        # the ledger's books (module docstring): the boundary rows' heat, the SPH forces' trapezoid work along
        # the step, the slaved particles' closing kick less its share of that work
        mw = (self.alpha * self.ms)[fr][:, None]
        kick = 0.25 * Dt * float(np.sum(dF * (V_before + self.bridge.coarse(v))))
        self._books += (heat, 0.5 * float(np.sum(mw * (Fi_old + self._inner_acc()) * dX)
                                          + np.sum((F_old + self.F_C) * dXc)),
                        kick - 0.5 * float(np.sum(dF * dXc)))
        self._damp(0.5 * Dt, v)  # one fetch and write-back of the coupled velocities for both
        if not (self.atoms.finite() and np.all(np.isfinite(self.y))):
            raise SimulationUnstable(f"step {self.steps}: the coupled state is no longer finite "
                                     f"(dt = {p.dt}, substeps = {p.substeps}); reduce dt or the substeps")

    def set_motion(self, u: np.ndarray, v: np.ndarray) -> None:
        """Displace the atoms by ``u`` and give them velocities ``v`` (each (n, 2)), e.g. a wave packet in
        the pure MD; forces and the ledger's reference energy are recomputed (the ledger restarts)."""
        self.x = self.X + np.asarray(u, dtype=np.float64)
        self.v = np.array(v, dtype=np.float64)
        self.restart()

    def restart(self) -> None:
        """Forces, history rates and the ledger afresh at the current state (after it was set by hand)."""
        self.atoms.forces()
        steps, self.steps = self.steps, 0
        self._evaluate_forces()
        self.steps = steps
        self.work = self.absorbed = 0.0
        self._start_ledger()

    def get_state(self) -> dict:
        """Everything the next :meth:`step` reads besides the parameters: atoms (positions, velocities,
        forces, pair energy, the neighbour list as built), the SPH's flat state and its list's build
        (:meth:`sph.system.SPHSystem.get_state`), the forces of the last evaluation, the history rates,
        clock, ledger and the bath's generator.  :meth:`set_state` into a band of the same parameters
        (and the same ``drive``) continues bit for bit."""
        return {**self.atoms.get_state(), "y": self.y.copy(),
                "sph": self.sph.get_state(), "acc": self.acc.copy(), "acc_b": self._acc_b.copy(),
                "F_C": self.F_C.copy(), "dh": self._dh.copy(), "t": self.t, "steps": self.steps,
                "work": self.work, "absorbed": self.absorbed, "E0": self.E0, "rng": self.rng.bit_generator.state,
                "xc": self._xc.copy(), "ledger_ref": self._ref.copy(), "ledger_books": self._books.copy()}

    def set_state(self, state: dict) -> None:
        """Restore a :meth:`get_state`."""
        self.atoms.set_state(state)
        for key in ("y", "acc", "F_C"):
            setattr(self, key, np.array(state[key], dtype=np.float64))
        self._acc_b = np.array(state["acc_b"], dtype=np.float64)
        self._dh = np.array(state["dh"], dtype=np.float64)
        self.sph.set_state(state["sph"])
        self.t, self.steps = float(state["t"]), int(state["steps"])
        self.work, self.absorbed, self.E0 = float(state["work"]), float(state["absorbed"]), float(state["E0"])
        self._xc = np.array(state["xc"], dtype=np.float64)
        self._ref = np.array(state["ledger_ref"], dtype=np.float64)
        self._books = np.array(state["ledger_books"], dtype=np.float64)
        self.rng.bit_generator.state = state["rng"]

    def run(self, nsteps: int, every: int = 0, observe=None) -> None:
        """``nsteps`` SPH steps; ``observe(self)`` after every ``every`` steps (0: never)."""
        for k in range(nsteps):
            self.step()
            if every and observe is not None and (k + 1) % every == 0:
                observe(self)

    # ---------------------------------------------------------------- observables
    def slaved_velocities(self) -> np.ndarray:
        return self.bridge.coarse(self.atoms.coupled_v())

    def energy(self) -> dict:
        """Energies of the ledger (module docstring): atoms kinetic and potential, SPH kinetic and internal."""
        _, v, e, _ = self._views(self.y)
        v = v.copy()
        v[self.Cidx] = self.slaved_velocities()
        sysm = ~self.boundary
        mk, me = (self.alpha * self.ms)[sysm], (self.beta * self.ms)[sysm]
        out = {"md_kinetic": self.atoms.kinetic(), "md_potential": float(self.U),
               "sph_kinetic": 0.5 * float(np.sum(mk[:, None] * v[sysm] ** 2)),
               "sph_internal": float(np.sum(me * e[sysm]))}
        out["total"] = sum(out.values())
        return out

    def ledger(self) -> dict:
        r"""Drive work :math:`W`, energy change, absorbed energy :math:`A`, the integrators' error
        :math:`\delta_{int}` with its three parts (module docstring, Ledger: ``delta_md`` the atoms' steps,
        ``delta_sph`` the SPH's, ``delta_kicks`` the kicks' kinetic offsets) and the residual
        :math:`W - \Delta E - A - \delta_{int}` (round-off)."""
        e = self.energy()
        dE = e["total"] - self.E0
        U0, I0, B0, D0, dB0 = self._ref
        heat, D_S, kick = self._books
        D_f, dB = self.atoms.path[0] - D0, self.atoms.path[1] - dB0
        md = -(e["md_potential"] - U0 + D_f)
        sph = -(e["sph_internal"] - I0 - heat + D_S)
        kicks = -(dB + self._kick_offset() - B0 + kick)
        delta = md + sph + kicks
        return {"work": self.work, "dE": dE, "absorbed": self.absorbed, "delta_int": float(delta),
                "delta_md": float(md), "delta_sph": float(sph), "delta_kicks": float(kicks),
                "residual": float(self.work - dE - self.absorbed - delta)}
