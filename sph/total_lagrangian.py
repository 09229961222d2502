r"""Total-Lagrangian SPH solid: reference configuration and neighbours kept, corrected reference gradients.

``SPHParams(formulation='total-lagrangian')`` (:func:`sph.make_system` builds this system) evaluates
the same material (:mod:`sph.material`: the equation of state plus the hypoelastic Jaumann law) on
the reference configuration :math:`X` of the state at :math:`t = 0`, as LAMMPS MACHDYN
``smd/tlsph`` does (Ganzenmueller 2015).  Neighbours, volumes :math:`V^0_j = m_j/\rho^0_j`
(:math:`\rho^0` the law's carried density at :math:`t = 0`) and the corrected reference kernel
gradients are computed once:

.. math::
    \tilde\nabla W_{ij} = L_i^{-1}\nabla_{X_i}W(|X_i - X_j|),\qquad
    L_i = \sum_j V^0_j\,\nabla_{X_i}W_{ij}\otimes(X_j - X_i)

(Bonet and Lok 1999 in the reference configuration; :func:`sph.correction.gradient_correction`
computes :math:`L_i^{-1}`).  Every evaluation gives the deformation gradient and its rate,

.. math::
    F_i = \sum_j V^0_j\,(\mathbf x_j - \mathbf x_i)\otimes\tilde\nabla W_{ij},\qquad
    \dot F_i = \sum_j V^0_j\,(\mathbf v_j - \mathbf v_i)\otimes\tilde\nabla W_{ij},

exact for any affine motion :math:`\mathbf x = A X + \mathbf b` at every particle, surfaces
included (:func:`deformation`).

**Constitutive law.**  The Cauchy stress is the existing material's,
:math:`\sigma = -P(\rho, e)I + S`, with :math:`\rho = \rho^0/J`, :math:`J = \det F`, and
:math:`S` advanced by the same Jaumann rate (:func:`sph.material.history_rate`) from the
velocity gradient :math:`L = \dot F F^{-1}`; the first Piola-Kirchhoff stress is
:math:`P = J\sigma F^{-T}`.  Why this rather than a St Venant-Kirchhoff law
(:math:`\mu = C_{66}`, :math:`\lambda = C_{12}`): the pressure stays the EOS's (the
Mie-Grueneisen fit with its thermal part, the energy equation's temperature), a prestressed
initial state (the tension check) needs no stress-free reference, and the two formulations
differ in the discretisation only, which is what the comparison measures.  At small strain
both laws are the same linear solid.  (A carried density in the history is still advanced,
:math:`\dot\rho = -\rho\,\mathrm{tr}L`, and agrees with :math:`\rho^0/J` to the RK4 error;
the EOS reads :math:`\rho^0/J`.)

**Forces and energy** (variations of :math:`\sum_i V^0_i\,w(F_i)`):

.. math::
    m_i\dot{\mathbf v}_i = \sum_j V^0_iV^0_j\,\big(P_iL_i^{-1} + P_jL_j^{-1}\big)\nabla_{X_i}W_{ij},
    \qquad m_i\dot e_i = V^0_i\,P_i:\dot F_i,

antisymmetric pair by pair (momentum to round-off), :math:`\sum m(v^2/2 + e)` exact in the
semi-discrete sums (the :math:`\dot F_i` of the energy is the one the force's variation gives),
and the torque :math:`\sum_i V^0_i\,\epsilon:(P_iF_i^T) = \sum_i V^0_iJ_i\,\epsilon:\sigma_i = 0`:
angular momentum to round-off.  Tension pulls a particle toward its neighbours
(:math:`\nabla_{X_i}W_{ij}` points to :math:`j`).  No tensile instability: the neighbours and
gradients are those of the reference, so particles cannot clump by the kernel's curvature.

**Hourglass control** (Ganzenmueller 2015, eq. 24; ``smd/tlsph``'s hourglass coefficient):
the zero-energy modes that :math:`F_i` does not see are penalised through the error of each
pair, :math:`\boldsymbol\epsilon^i_{ij} = F_iX_{ij} - \mathbf x_{ij}`
(:math:`X_{ij} = X_j - X_i`, :math:`\mathbf x_{ij} = \mathbf x_j - \mathbf x_i`), projected on
the current bond, :math:`\delta^i_{ij} = \boldsymbol\epsilon^i_{ij}\cdot\hat{\mathbf x}_{ij}`:

.. math::
    \mathbf f^{HG}_i = -\frac{\alpha}{2}\sum_j \frac{V^0_iV^0_jW_{ij}E}{|X_{ij}|^2}
        \big(\delta^i_{ij} + \delta^j_{ji}\big)\,\hat{\mathbf x}_{ij},

central (momentum and angular momentum exact) and zero for affine motion.  :math:`E` is the
2D Young's modulus :math:`E_2 = 4K\mu/(K + \mu)` (:math:`= (C_{11}^2 - C_{12}^2)/C_{11}`) with
:math:`K = \rho^0c^2` of the EOS at each particle's reference state (a pair takes the mean).  Its
work is booked as heat, half to each particle,
:math:`m_i\dot e_i \mathrel{-}= \tfrac12\mathbf f^{HG}_i\cdot\mathbf v_{ij}`, so the total energy stays exact.

Boundary particles move with their programmed velocity (dv/dt = 0, de/dt = 0).  Without a clamp
they are part of the reference body: a block of them held at :math:`X` is a clamp with zero
displacement whose stress follows from its :math:`F` (the held block).  With a
:class:`sph.clamp.Clamp` they are rigid (no stress, no history rate, left out of the hourglass
pairs) and the solid's displacement and velocity are continued through the face as in
:mod:`sph.clamp`: in the pair of a solid particle ``a`` and a clamp particle ``B``,
:math:`\mathbf u_a - \mathbf u_B \to \beta_{aB}(\mathbf u_a - \mathbf u_B)`,
:math:`\beta = 1 + d_B/d_a` (:func:`sph.clamp.clamp_pairs` on the reference pairs), in
:math:`F_a` and :math:`\dot F_a`; the adjoint force is the pair force of those pairs with
:math:`w'/r` replaced by :math:`(\beta - 1)w'/r`, so the energy stays exact.

Positions are never wrapped: the pairs keep the periodic image
they had in the reference.

References
----------
G. C. Ganzenmueller, Eur. J. Mech. A/Solids 49, 50 (2015), doi:10.1016/j.euromechsol.2014.05.006;
J. Bonet and T.-S. L. Lok, Comput. Methods Appl. Mech. Eng. 180, 97 (1999).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from hybrid.core.box import wrap_inplace
from hybrid.core.neighbours import build_half_list

from .clamp import clamp_pairs
from .correction import gradient_correction, right_multiply
from .equations import summation_density
from .material import RATE_JAUMANN, history_rate
from .state import SPHState, history, unpack
from .system import Fields, SPHParams, SPHSystem
from .timestep import StableStep, stable_step

@njit(cache=True)
def deformation(pstart, pj, pf, pd, shift, x, v, V0, B, F, Fdot):
    r"""Overwrite ``F``, ``Fdot`` (n, dim, dim) with :math:`F_i`, :math:`\dot F_i` of the module docstring.

    Reference pairs in the compact layout of :func:`sph.equations.summation_density` (``pf``
    :math:`w'(r)/r`, ``pd`` :math:`X_i - X_j` with its image), ``shift`` (pairs, dim) the image
    part of ``pd``, so that :math:`\mathbf x_i - \mathbf x_j` + ``shift`` is the current pair
    vector; ``B`` :math:`L_i^{-1}`.  :math:`\nabla_{X_i}W_{ij}` = ``pf pd`` and
    :math:`\nabla_{X_j}W_{ji}` = -``pf pd``.
    """
    n, dim = x.shape
    F[:, :, :] = 0.0
    Fdot[:, :, :] = 0.0
    d = np.empty(dim)
    u = np.empty(dim)
    gi = np.empty(dim)
    gj = np.empty(dim)
    for i in range(n):
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            for a in range(dim):
                d[a] = x[i, a] - x[j, a] + shift[k, a]
                u[a] = v[i, a] - v[j, a]
            for b in range(dim):
                si = sj = 0.0
                for c in range(dim):
                    w = pf[k] * pd[k, c]
                    si += B[i, b, c] * w
                    sj += B[j, b, c] * w
                gi[b] = si
                gj[b] = sj
            for a in range(dim):
                for b in range(dim):  # (x_j - x_i) (x) B_i grad_i W and (x_i - x_j) (x) B_j grad_j W
                    F[i, a, b] -= V0[j] * d[a] * gi[b]
                    F[j, a, b] -= V0[i] * d[a] * gj[b]
                    Fdot[i, a, b] -= V0[j] * u[a] * gi[b]
                    Fdot[j, a, b] -= V0[i] * u[a] * gj[b]


@njit(cache=True)
def piola_forces(pstart, pj, pf, pd, V0, PB, f):
    r"""Overwrite ``f`` (n, dim) with :math:`\sum_j V^0_iV^0_j(P_iL_i^{-1} + P_jL_j^{-1})\nabla_{X_i}W_{ij}`,
    ``PB`` (n, dim, dim) holding :math:`P_iL_i^{-1}` (module docstring)."""
    n, dim = f.shape
    f[:, :] = 0.0
    for i in range(n):
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            vv = V0[i] * V0[j] * pf[k]
            for a in range(dim):
                t = 0.0
                for b in range(dim):
                    t += (PB[i, a, b] + PB[j, a, b]) * pd[k, b]
                f[i, a] += vv * t
                f[j, a] -= vv * t


@njit(cache=True)
def hourglass(pstart, pj, pd, shift, wref, x, v, V0, F, E, coeff, skip, f, power):
    r"""Add Ganzenmueller's hourglass force (module docstring) to ``f`` (n, dim) and its heating to ``power`` (n,).

    ``wref`` (pairs,) the reference :math:`W_{ij}`, ``E`` (n,) the Young's modulus (the pair takes
    :math:`(E_i + E_j)/2`), ``coeff`` :math:`\alpha/2`, ``skip`` (n,) particles whose pairs are left out
    (a rigid clamp's); ``power`` receives
    :math:`m_i\dot e_i` (energy per time), :math:`-\tfrac12\mathbf f^{HG}_{ij}\cdot\mathbf v_{ij}` on each side.
    """
    n, dim = x.shape
    for i in range(n):
        for k in range(pstart[i], pstart[i + 1]):
            j = pj[k]
            if skip[i] or skip[j]:
                continue
            r2 = R2 = 0.0
            for a in range(dim):  # x_ij = x_j - x_i, X_ij = X_j - X_i = -pd
                xa = x[j, a] - x[i, a] - shift[k, a]
                r2 += xa * xa
                R2 += pd[k, a] * pd[k, a]
            r = np.sqrt(r2)
            dsum = 0.0  # delta^i_ij + delta^j_ji = ((F_i + F_j) X_ij - 2 x_ij) . x_hat
            for a in range(dim):
                fx = 0.0
                for b in range(dim):
                    fx -= (F[i, a, b] + F[j, a, b]) * pd[k, b]
                xa = x[j, a] - x[i, a] - shift[k, a]
                dsum += (fx - 2.0 * xa) * xa / r
            mag = -coeff * 0.5 * (E[i] + E[j]) * V0[i] * V0[j] * wref[k] / R2 * dsum
            p = 0.0
            for a in range(dim):
                fa = mag * (x[j, a] - x[i, a] - shift[k, a]) / r
                f[i, a] += fa
                f[j, a] -= fa
                p += fa * (v[i, a] - v[j, a])
            power[i] -= 0.5 * p
            power[j] -= 0.5 * p


@njit(cache=True)
def piola_stress(F, Fdot, h, P_eos, sigma, P1, gv):
    r"""From ``F``, ``Fdot`` and the history ``h`` (:math:`S` row-major) with the EOS pressure ``P_eos``:
    Cauchy ``sigma`` :math:`= -PI + S`, ``P1`` :math:`= J\sigma F^{-T}`,
    ``gv`` :math:`= L^T` (:math:`L = \dot FF^{-1}`, ``gv[i, a, b]`` :math:`= \partial v_b/\partial x_a`);
    2D or 3D.  The pair sums' :math:`P L^{-1}` is :func:`sph.correction.right_multiply`."""
    n, dim = F.shape[0], F.shape[1]
    Finv = np.empty((dim, dim))
    for i in range(n):
        _inverse(F[i], Finv)
        J = _det(F[i])
        for a in range(dim):
            for b in range(dim):
                s = h[i, a * dim + b]
                if a == b:
                    s -= P_eos[i]
                sigma[i, a, b] = s
        for a in range(dim):
            for b in range(dim):
                t = 0.0  # P = J sigma F^-T: P_ab = J sigma_ac Finv_bc
                l = 0.0  # L_ab = Fdot_ac Finv_cb; gv[b, a] = L_ab
                for c in range(dim):
                    t += sigma[i, a, c] * Finv[b, c]
                    l += Fdot[i, a, c] * Finv[c, b]
                P1[i, a, b] = J * t
                gv[i, b, a] = l


@njit(cache=True, inline="always")
def _det(A):
    if A.shape[0] == 2:
        return A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0]
    return (A[0, 0] * (A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]) - A[0, 1] * (A[1, 0] * A[2, 2] - A[1, 2] * A[2, 0])
            + A[0, 2] * (A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]))


@njit(cache=True, inline="always")
def _inverse(A, out):
    dim = A.shape[0]
    det = _det(A)
    if dim == 2:
        out[0, 0], out[0, 1], out[1, 0], out[1, 1] = A[1, 1] / det, -A[0, 1] / det, -A[1, 0] / det, A[0, 0] / det
        return
    for a in range(3):
        for b in range(3):  # cofactor of A[b, a]
            r0, r1 = (b + 1) % 3, (b + 2) % 3
            c0, c1 = (a + 1) % 3, (a + 2) % 3
            out[a, b] = (A[r0, c0] * A[r1, c1] - A[r0, c1] * A[r1, c0]) / det


class TotalLagrangianSystem:
    """Right-hand side of the total-Lagrangian SPH solid (module docstring) for the particles of ``state``.

    The same interface as :class:`sph.SPHSystem` where a solid's drivers use it: ``rhs``,
    ``fields``, ``stable_step``, ``totals``, ``n_state``, ``n_history``.  The reference is
    ``state`` itself (positions, and densities from the law's carried density).
    """

    def __init__(self, state: SPHState, params: SPHParams):
        law = params.law
        if law.rate != RATE_JAUMANN:
            raise ValueError(f"law: the total-Lagrangian formulation is for the elastic solid "
                             f"(sph.elastic), got '{law.name}'")
        if law.density != "continuity":
            raise ValueError("density: the total-Lagrangian solid takes its reference density from the "
                             "law's carried density; use elastic(..., density='continuity')")
        if law.pair_terms:
            raise ValueError("artificial_stress, alpha, beta: the total-Lagrangian solid has neither "
                             "(its remedy is the hourglass control, SPHParams(hourglass=...)); set them to 0")
        if params.gravity != (0.0,) * state.dim or params.transport.viscous \
                or params.transport.conducting or params.background_pressure != 0.0:
            raise ValueError("formulation: 'total-lagrangian' takes a solid without gravity, transport or "
                             "background pressure")
        clamp = params.clamp
        if clamp is not None and (not state.boundary.any() or clamp.distance(state.x[state.boundary]).max() >= 0):
            raise ValueError("clamp: every boundary particle must lie behind the face (and there must be one)")
        nh = law.n_history(state.dim)
        if state.h.shape[1] != nh:
            raise ValueError(f"h: the stress law '{law.name}' carries {nh} history values per particle, "
                             f"the state has {state.h.shape[1]} (use law.initial_history(n, dim, rho))")
        self.params, self.kernel = params, params.kernel
        self.n, self.dim, self.n_history = state.n, state.dim, nh
        self.m = state.m.copy()
        self.boundary = state.boundary.copy()
        self.fluid = ~self.boundary
        self.weight = None
        n, d = self.n, self.dim
        self.X = state.x.copy()
        self.rho0 = state.h[:, d * d].copy()
        self.V0 = self.m / self.rho0
        k = self.kernel
        xb = self.X.copy()
        wrap_inplace(xb, state.box.lengths, state.box.periodic)
        start, jlist, image, shifts = build_half_list(xb, state.box.lengths, state.box.periodic, k.dr)
        cap = max(1, jlist.shape[0])
        ps, pj, pf, pd = (np.empty(n + 1, np.int64), np.empty(cap, np.int64), np.empty(cap), np.empty((cap, d)))
        npair = summation_density(k.code, k.dr, k.norm, xb, self.m, state.box.lengths, start, jlist, image, shifts,
                                  np.empty(n), ps, pj, pf, pd, np.zeros((n, d)), False, np.zeros((n, d, d)))
        self._pairs = (ps, pj[:npair].copy(), pf[:npair].copy(), pd[:npair].copy())
        i_of = np.repeat(np.arange(n), np.diff(ps))
        self._shift = self._pairs[3] - (self.X[i_of] - self.X[self._pairs[1]])
        self._wref = k(np.linalg.norm(self._pairs[3], axis=1))
        self.B = np.zeros((n, d, d))
        gradient_correction(*self._pairs, self.V0, np.ones(n), self.B, np.zeros((n, d, d)))
        c0 = np.asarray(params.eos.sound_speed(self.rho0, state.e), dtype=np.float64)
        K, mu = self.rho0 * c0 ** 2, law.shear_modulus
        self.youngs = 4.0 * K * mu / (K + mu)
        self._clamped = None
        self._rigid = np.zeros(n, np.bool_)  # the clamp's particles: no stress, no history rate, no hourglass
        if clamp is not None:
            self._clamped = clamp_pairs(*self._pairs, self.boundary, xb, np.array(clamp.point), np.array(clamp.normal),
                                        clamp.beta_max)
            self._rigid = self.boundary.copy()
        self._no_shift = np.zeros((self._clamped[1].shape[0] if clamp is not None else 0, d))
        self._dF, self._dFdot, self._df = np.empty((n, d, d)), np.empty((n, d, d)), np.empty((n, d))
        self._F, self._Fdot = np.empty((n, d, d)), np.empty((n, d, d))
        self._sigma, self._PB, self._gv = np.empty((n, d, d)), np.empty((n, d, d)), np.empty((n, d, d))
        self._P1, self._f, self._power = np.empty((n, d, d)), np.empty((n, d)), np.empty(n)
        self._dh = np.empty((n, nh))

    def _evaluate(self, y: np.ndarray):
        """F, stress, forces and rates at flat state ``y``; returns (rho, e, P, acc, de)."""
        n, d, nh = self.n, self.dim, self.n_history
        x, v, e = unpack(y, n, d, nh)
        h = np.ascontiguousarray(history(y, n, d, nh))
        ps, pj, pf, pd = self._pairs
        deformation(ps, pj, pf, pd, self._shift, x, v, self.V0, self.B, self._F, self._Fdot)
        rigid = self._rigid
        if self._clamped is not None:  # displacement and velocity continued through the face (module docstring)
            deformation(*self._clamped, self._no_shift, x - self.X, v, self.V0, self.B, self._dF, self._dFdot)
            self._F += self._dF
            self._Fdot += self._dFdot
            self._F[rigid] = np.eye(d)
            self._Fdot[rigid] = 0.0
        J = np.linalg.det(self._F)
        with np.errstate(invalid="ignore", divide="ignore"):  # an inverted particle: NaN, a blow-up for the driver
            rho = np.where(J > 0, self.rho0 / J, np.nan)
            P = np.asarray(self.params.eos.pressure(rho, e), dtype=np.float64)
        piola_stress(self._F, self._Fdot, h, P, self._sigma, self._P1, self._gv)
        right_multiply(self._P1, self.B, self._PB)
        f, power = self._f, self._power
        for a in (self._sigma, self._P1, self._PB):
            a[rigid] = 0.0
        piola_forces(ps, pj, pf, pd, self.V0, self._PB, f)
        if self._clamped is not None:  # the adjoint: (beta - 1) times the pair force of the solid-clamp pairs
            piola_forces(*self._clamped, self.V0, self._PB, self._df)
            f += self._df
        power[:] = self.V0 * np.einsum("iab,iab->i", self._P1, self._Fdot)
        alpha = self.params.hourglass
        if alpha > 0:
            hourglass(ps, pj, pd, self._shift, self._wref, x, v, self.V0, self._F, self.youngs, 0.5 * alpha, rigid,
                      f, power)
        history_rate(RATE_JAUMANN, self.params.law.params, self._gv, h, rigid, self._dh)
        acc, de = f / self.m[:, None], power / self.m
        acc[self.boundary] = 0.0
        de[self.boundary] = 0.0
        return rho, e, P, acc, de

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """``dy/dt`` of flat state ``y``, the layout of :func:`sph.state.pack`; ``t`` is unused."""
        y = np.asarray(y, dtype=np.float64)
        _, _, _, acc, de = self._evaluate(y)
        n, nd = self.n, self.n * self.dim
        out = np.empty(self.n_state)
        out[:nd] = y[nd:2 * nd]
        out[nd:2 * nd] = acc.ravel()
        out[2 * nd:2 * nd + n] = de
        out[2 * nd + n:] = self._dh.ravel()
        return out

    def fields(self, y: np.ndarray):
        """Per-particle fields at ``y`` (:class:`sph.system.Fields`; no transport, ``grad_v`` = :math:`L^T`)."""
        y = np.asarray(y, dtype=np.float64)
        rho, e, P, acc, de = self._evaluate(y)
        n, d = self.n, self.dim
        z, zd = np.zeros(n), np.zeros((n, d))
        c = np.asarray(self.params.eos.sound_speed(rho, e), dtype=np.float64)
        kT = np.asarray(self.params.eos.temperature(rho, e), dtype=np.float64)
        return Fields(rho=rho, e=e.copy(), P=P, kT=kT, c=c, eta=z, eta_bulk=z, kappa=z, grad_v=self._gv.copy(),
                      grad_kT=zd, stress=self._sigma.copy(), heat_flux=zd, accel=acc, de_dt=de,
                      active=np.ones(n, np.bool_), pairs=int(self._pairs[1].shape[0]), shift=zd, accel_transport=zd)

    def deformation_gradient(self, y: np.ndarray) -> np.ndarray:
        """:math:`F_i` (n, dim, dim) at flat state ``y``."""
        self._evaluate(np.asarray(y, dtype=np.float64))
        return self._F.copy()

    def stable_step(self, y: np.ndarray) -> StableStep:
        r"""Stable-step estimate at ``y`` (:func:`sph.timestep.stable_step`) with the wave speed
        :math:`c^2 = c_l^2 + \alpha E/(2\rho^0)`, :math:`c_l^2 = c^2_{EOS} + 2(1 - 1/d)\mu/\rho`.

        The hourglass term's share is measured: a periodic strip with random velocities (0.06 c_l)
        stays finite for 400 steps up to 3.5, 2.75, 1.5, 0.8 and 0.45 times the :math:`c_l` step at
        :math:`\alpha` = 0, 3, 10, 30, 100; with the :math:`\alpha E/2\rho^0` term it stays finite up
        to 2.5-3.5 times this estimate at every :math:`\alpha` (3-4 at 0)."""
        f = self.fields(y)
        v = unpack(np.asarray(y, dtype=np.float64), self.n, self.dim, self.n_history)[1]
        fl = self.fluid
        c2 = f.c[fl] ** 2 + 2.0 * (1.0 - 1.0 / self.dim) * self.params.law.shear_modulus / f.rho[fl]
        c = np.sqrt(c2 + 0.5 * self.params.hourglass * self.youngs[fl] / self.rho0[fl])
        z = np.zeros(int(fl.sum()))
        return stable_step(self.kernel.dr, c, np.linalg.norm(v[fl], axis=1), z, z,
                           np.linalg.norm(f.accel[fl], axis=1))

    totals = SPHSystem.totals
    n_state = SPHSystem.n_state
