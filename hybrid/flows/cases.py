r"""Build the paper's three SPH test flows (section 4, Figure 2; section 6, Figure 3) from a config.

All three are the channel of Figure 2: fluid between two horizontal walls, periodic
along x, each wall a block of ``wall_rows`` rows of boundary particles (default
``ceil(2 dr/spacing)``: every fluid particle and every wall particle within reach
of the fluid sees a full weight-function range, so no density deficit at the
walls; a bare wall would halve the summation density next to it).  The wall
particles carry the planes of the wall surfaces ``y = 0`` and ``y = H``
(``SPHState.wall_normal``, ``wall_surface``), on which ``[channel] walls =
"extrapolated"`` puts the wall velocity and temperature (:mod:`sph.boundaries`).

* ``heat_conduction``: walls at rest at ``T_bottom`` and ``T_top``;
* ``couette``: walls moving along x at ``u_bottom`` and ``u_top``;
* ``rayleigh_benard``: gravity ``g`` along -y, hot bottom wall, started from the
  conduction state.

The rows are placed in mechanical (hydrostatic) equilibrium,

.. math:: \frac{dP}{dy} = -\rho g,\qquad P = P(\rho, T(y)),

for the initial temperature :math:`T(y)`: ``[fluid] kT`` if given, else the
linear conduction profile; the wall blocks continue the profile at their own
wall temperature (their pressure is that of :math:`e(\rho_b, T_\mathrm{wall})`,
as the engine computes it).  Equal-mass particles sit on rows ``spacing`` apart
in x (alternate rows shifted by half of it on the hexagonal lattice) whose
vertical spacing is the mean row spacing times ``rho_mean / rho(y)``, so the
summation density follows :math:`\rho(y)`; :func:`balance_rows` then moves the
fluid rows until the SPH forces balance gravity exactly, and the fluid's energies
are set from its summation densities and :math:`T(y)`.  With ``g = 0`` and a uniform
temperature the square lattice is that of :func:`sph.channel`.

The cusp weight function makes the square lattice mechanically unstable (a
perturbed periodic square lattice of the ideal gas at rest reaches speeds of
0.01-0.03 within 300 steps, at dr = 2.5 and 4 spacings; the hexagonal lattice
stays at rest), so the Rayleigh-Benard example uses the hexagonal lattice.

Coordinates: the user's frame has the bottom wall surface at ``y = 0`` and the
top one at ``y = H``; the engine's box starts half a row below the lowest wall
row, ``y_engine = y + y0``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from . import analytic
from .config import FlowConfig


@dataclass
class Flow:
    """A built test flow: engine state and parameters plus what the analysis needs."""

    cfg: FlowConfig
    state: object             # sph.SPHState
    params: object            # sph.SPHParams
    y0: float                 # engine y of the bottom wall surface
    reference: dict = field(default_factory=dict)

    @property
    def H(self) -> float:
        return self.cfg.height

    @property
    def width(self) -> float:
        return self.cfg.channel.width

    def y(self, x_engine: np.ndarray) -> np.ndarray:
        """Heights above the bottom wall surface of engine positions ``(n, 2)``."""
        return x_engine[:, 1] - self.y0


def temperature_profile(cfg: FlowConfig, y: np.ndarray) -> np.ndarray:
    """Initial temperature at heights ``y``: walls at their own temperature, the fluid at
    ``[fluid] kT`` or on the conduction profile: linear, except for rayleigh_benard, whose
    profile is the steady hydrostatic conduction state of its transport law
    (:func:`hybrid.flows.stability.base_state`; with constant ``chi`` the conductivity
    follows the density and the profile is nearly geometric)."""
    y = np.asarray(y, dtype=np.float64)
    H = cfg.height
    if cfg.fluid.kT is not None:
        inside = cfg.fluid.kT
    elif cfg.case == "rayleigh_benard":
        inside = _conduction_state(cfg).temperature(np.clip(y, 0, H))
    else:
        inside = analytic.conduction_profile(np.clip(y, 0, H), H, cfg.bottom.kT, cfg.top.kT)
    return np.where(y < 0, cfg.bottom.kT, np.where(y > H, cfg.top.kT, inside))


@functools.lru_cache(maxsize=8)
def _conduction_state(cfg: FlowConfig):
    """The linear-stability solver's conduction state of a rayleigh_benard case (cached: every
    row placement asks for it)."""
    from .stability import Layer, base_state

    return base_state(Layer.from_config(cfg))


def _pressure(eos, rho, kT, wall):
    """P(rho, T): the fluid's from its own temperature function, the walls' from ``eos.energy``."""
    e = np.where(wall, eos.energy(rho, kT), analytic.fluid_energy(eos, rho, kT))
    return np.asarray(eos.pressure(rho, e), dtype=np.float64)


def _density(eos, P, kT, wall, rho0):
    """Invert ``P = _pressure(rho, T)`` for rho by Newton's method (vectorised)."""
    rho = np.full_like(P, rho0)
    for _ in range(60):
        h = 1e-7 * rho
        f = _pressure(eos, rho, kT, wall) - P
        fp = (_pressure(eos, rho + h, kT, wall) - _pressure(eos, rho - h, kT, wall)) / (2 * h)
        if np.any(fp <= 0):
            raise ValueError("fluid: the equation of state is mechanically unstable ((dP/drho)_T <= 0) "
                             "on the hydrostatic profile; reduce g or the temperature difference")
        step = f / fp
        rho = rho - step
        if np.all(np.abs(step) < 1e-14 * rho):
            return rho
    raise ValueError("fluid: no hydrostatic density profile found (Newton did not converge)")


def hydrostatic_profile(cfg: FlowConfig, eos, y: np.ndarray) -> np.ndarray:
    r"""Density :math:`\rho(y)` in mechanical equilibrium on an increasing grid ``y`` that holds 0 and H.

    ``P(y) = P_0 - g\int_0^y \rho``, with :math:`P_0` chosen so that the fluid's mean
    density is ``[fluid] rho``; solved by fixed-point iteration (contraction
    :math:`\sim gH/c^2`).
    """
    g, rho_mean, H = cfg.fluid.g, cfg.fluid.rho, cfg.height
    kT = temperature_profile(cfg, y)
    wall = (y < 0) | (y > H)
    fluid = ~wall
    i0 = int(np.searchsorted(y, 0.0))
    rho = np.full_like(y, rho_mean)

    def fluid_mean(r):
        return np.trapezoid(r[fluid], y[fluid]) / H

    P_guess = float(_pressure(eos, np.array([rho_mean]), np.array([kT[i0]]), np.array([False]))[0])
    for _ in range(100):
        cum = np.concatenate([[0.0], np.cumsum(0.5 * (rho[1:] + rho[:-1]) * np.diff(y))])
        weight = cum - np.interp(0.0, y, cum)          # int_0^y rho
        floor = g * weight.max()                       # P > 0 everywhere above this
        P0 = brentq(lambda P0: fluid_mean(_density(eos, P0 - g * weight, kT, wall, rho_mean)) - rho_mean,
                    floor + 0.05 * P_guess, floor + 5.0 * P_guess, xtol=1e-15 * P_guess, rtol=1e-15)
        new = _density(eos, P0 - g * weight, kT, wall, rho_mean)
        if np.max(np.abs(new - rho)) < 1e-13 * rho_mean:
            return new
        rho = new
    raise ValueError("fluid: hydrostatic profile did not converge; reduce g")


def profile_grid(cfg: FlowConfig, per: int = 40) -> np.ndarray:
    """The grid of :func:`hydrostatic_profile` for the rows: ``per`` points per spacing, from
    ``2 (wall_rows + 2)`` spacings below the bottom wall surface to as far above the top one."""
    s, H = cfg.row_spacing, cfg.height
    reach = 2.0 * (cfg.wall_rows + 2) * s
    nw, nf = int(np.ceil(reach / s)) * per, int(round(H / s)) * per
    return np.concatenate([np.linspace(-reach, 0.0, nw + 1), np.linspace(0.0, H, nf + 1)[1:],
                           np.linspace(H, H + reach, nw + 1)[1:]])


def hydrostatic_background(cfg: FlowConfig, eos, y0: float):
    r"""``background_pressure = "hydrostatic"``: the continuum pressure :math:`P_h(y)` of the
    initial state (:func:`hydrostatic_profile`, walls included), as a
    :class:`sph.BackgroundProfile` in the engine frame (``y + y0``): every tenth point of the
    rows' grid (four per spacing), with the exact slope :math:`-\rho g`.  :func:`balance_rows`
    then places the rows so that this form's forces vanish: their summation densities and
    pressures follow the profile, so :math:`P - P_h` starts near zero."""
    from sph import BackgroundProfile

    y = profile_grid(cfg)
    rho = hydrostatic_profile(cfg, eos, y)
    P = _pressure(eos, rho, temperature_profile(cfg, y), (y < 0) | (y > cfg.height))
    return BackgroundProfile(1, y[::10] + y0, P[::10], -cfg.fluid.g * rho[::10])


def row_heights(cfg: FlowConfig, eos) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Heights of the fluid rows, the bottom wall rows and the top wall rows (user frame)."""
    s, rows, ny = cfg.row_spacing, cfg.wall_rows, cfg.ny
    y = profile_grid(cfg)
    rho = hydrostatic_profile(cfg, eos, y)
    count = np.concatenate([[0.0], np.cumsum(0.5 * (rho[1:] + rho[:-1]) * np.diff(y))]) / (cfg.fluid.rho * s)
    count -= np.interp(0.0, y, count)                  # rows below y: 0 at the bottom wall surface
    k = np.arange(rows) + 0.5
    fluid = np.interp(np.arange(ny) + 0.5, count, y)
    bottom = np.interp(-k, count, y)
    top = np.interp(ny + k, count, y)
    if bottom.min() <= y[0] or top.max() >= y[-1]:
        raise ValueError("fluid: the hydrostatic density varies too much to place the wall rows; reduce g")
    return fluid, bottom, top


def row_sites(cfg: FlowConfig, ncol: int, nrows: int, n_bottom: int) -> np.ndarray:
    """x of ``ncol`` sites per row for the rows in build order (fluid rows, bottom wall rows
    downwards, top wall rows upwards); on the hexagonal lattice rows of odd index, counted
    upwards from the lowest fluid row, are shifted by half a spacing."""
    a, ny = cfg.channel.spacing, cfg.ny
    index = np.concatenate([np.arange(ny), -1 - np.arange(n_bottom), ny + np.arange(nrows - ny - n_bottom)])
    shift = 0.5 * (index % 2) if cfg.channel.lattice == "hexagonal" else np.zeros(nrows)
    return ((np.arange(ncol)[None, :] + 0.5 + shift[:, None]) * a).ravel()


def lattice_mass(cfg: FlowConfig, W) -> float:
    """Particle mass whose summation density on the undistorted lattice is ``[fluid] rho``.

    The square or hexagonal lattice of ``spacing`` along x and the mean row spacing
    ``H/ny`` along y, summed over a periodic patch wider than ``2 dr`` (self term included).
    """
    from hybrid.core.box import Box
    from sph import SPHParams, SPHState, SPHSystem

    a, b = cfg.channel.spacing, cfg.row_spacing
    ncol = 2 * int(np.ceil(W.dr / a)) + 2
    nrow = 2 * int(np.ceil(W.dr / b)) + 2
    shift = 0.5 * (np.arange(nrow) % 2) if cfg.channel.lattice == "hexagonal" else np.zeros(nrow)
    x = np.column_stack([((np.arange(ncol)[None, :] + 0.5 + shift[:, None]) * a).ravel(),
                         np.repeat((np.arange(nrow) + 0.5) * b, ncol)])
    st = SPHState(x, 0.0, 1.0, 1.0, Box([ncol * a, nrow * b]))
    return float(cfg.fluid.rho / SPHSystem(st, SPHParams(W)).fields(st.pack()).rho[0])


def balance_rows(cfg: FlowConfig, eos, params, m: float, fluid_y: np.ndarray, bottom_y: np.ndarray,
                 top_y: np.ndarray, tol: float = 1e-11) -> np.ndarray:
    r"""Fluid row heights at which the SPH forces balance gravity exactly (the wall rows fixed).

    The continuum profile of :func:`row_heights` leaves residual accelerations of a
    few ``g``: the summation density of a lattice stretched along y differs from
    :math:`m/(s_x s_y)` by lattice-sum errors of order 1 %, which is a pressure
    error of the order of :math:`\rho g H`.  Newton's method on the row heights
    (finite-difference Jacobian; a narrow periodic strip of the same rows, since all
    particles of a row are equivalent) zeroes the vertical acceleration of every
    fluid row with the fluid at the temperature profile :math:`T(y)`.
    """
    from hybrid.core.box import Box
    from sph import SPHState, SPHSystem

    s, dr = cfg.row_spacing, params.kernel.dr
    ncol = min(cfg.channel.nx, int(np.ceil(dr / cfg.channel.spacing)) + 1)
    ny, nb = fluid_y.size, bottom_y.size
    gap_b = bottom_y[-2] - bottom_y[-1] if nb > 1 else s
    gap_t = top_y[-1] - top_y[-2] if top_y.size > 1 else s
    y0 = 0.5 * gap_b - bottom_y[-1]
    box = Box([ncol * cfg.channel.spacing, top_y[-1] + 0.5 * gap_t + y0], periodic=[True, False])
    walls_y = np.concatenate([bottom_y, top_y])
    kind = np.repeat([0, 1, 2], [ny, nb, top_y.size])
    kT_wall = np.repeat(np.where(kind == 1, cfg.bottom.kT, np.where(kind == 2, cfg.top.kT, np.nan)), ncol)
    boundary = np.repeat(kind > 0, ncol)
    xs = row_sites(cfg, ncol, kind.size, nb)
    fl = ~boundary

    def accel(rows):
        y = np.repeat(np.concatenate([rows, walls_y]), ncol) + y0
        kT = temperature_profile(cfg, y - y0)
        st = SPHState(np.column_stack([xs, y]), 0.0, eos.energy(cfg.fluid.rho, kT), m, box,
                      boundary, kT_wall)
        rho = SPHSystem(st, params).fields(st.pack()).rho
        st.e[fl] = analytic.fluid_energy(eos, rho[fl], kT[fl])
        a = SPHSystem(st, params).fields(st.pack()).accel[fl, 1]
        return a.reshape(ny, ncol).mean(axis=1)

    rows = fluid_y.copy()
    kT_mid = float(temperature_profile(cfg, np.array([0.5 * cfg.height]))[0])
    P_mid = float(eos.pressure(cfg.fluid.rho, analytic.fluid_energy(eos, cfg.fluid.rho, kT_mid)))
    scale = max(cfg.fluid.g, P_mid / (cfg.fluid.rho * dr))   # gravity or a pressure-force scale
    for _ in range(20):
        a = accel(rows)
        if np.max(np.abs(a)) < tol * scale:
            return rows
        h = 1e-6 * s
        J = np.empty((ny, ny))
        for k in range(ny):
            shifted = rows.copy()
            shifted[k] += h
            J[:, k] = (accel(shifted) - a) / h
        rows = rows - np.linalg.solve(J, a)
    raise ValueError(f"fluid: the rows could not be balanced (residual acceleration "
                     f"{np.max(np.abs(a)):.3g}); reduce g or the temperature difference")


def _roll_seed(cfg: FlowConfig, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    r"""Divergence-free roll velocities from :math:`\psi = (A/k)\sin^2(\pi y/H)\sin kx`,
    ``k = pi rolls/width`` (both components vanish at the walls; peak vertical speed A), plus noise."""
    p, H = cfg.perturbation, cfg.height
    k = np.pi * p.rolls / cfg.channel.width
    z = np.pi * y / H
    v = np.zeros((x.size, 2))
    v[:, 0] = p.amplitude / k * (np.pi / H) * np.sin(2 * z) * np.sin(k * x)
    v[:, 1] = -p.amplitude * np.sin(z) ** 2 * np.cos(k * x)
    if p.noise > 0:
        v += np.random.default_rng(p.seed).normal(0.0, p.noise / np.sqrt(2), v.shape)
    return v


def _shifting(cfg: FlowConfig) -> dict:
    """The ``shifting`` arguments of :class:`sph.SPHParams` for ``cfg`` (its time: ``[run] dt`` by default)."""
    f = cfg.fluid
    if f.shifting in (None, "none"):
        return {}
    return {"shifting": f.shifting, "shifting_pressure": f.shifting_pressure,
            "shifting_time": cfg.run.dt if f.shifting_time is None else f.shifting_time}


def build(cfg: FlowConfig) -> Flow:
    """Particles, walls, parameters and reference numbers of the flow ``cfg`` describes."""
    from hybrid.core.kernels import WeightFunction
    from sph import BackgroundProfile, SPHParams

    eos = cfg.eos()
    W = WeightFunction(cfg.kernel.name, cfg.kernel.dr, 2)
    s = cfg.row_spacing
    fluid_y, bottom_y, top_y = row_heights(cfg, eos)
    m = lattice_mass(cfg, W)
    # the box edges lie half a local row spacing beyond the outermost wall rows
    gap_b = bottom_y[-2] - bottom_y[-1] if bottom_y.size > 1 else s
    gap_t = top_y[-1] - top_y[-2] if top_y.size > 1 else s
    y0 = 0.5 * gap_b - bottom_y[-1]
    Pb = cfg.fluid.background_pressure
    if Pb == "hydrostatic":
        Pb = hydrostatic_background(cfg, eos, y0)
    elif Pb == "auto":  # the pressure at the top wall less the hydrostatic head of half the layer
        rho_top = hydrostatic_profile(cfg, eos, np.linspace(0.0, cfg.height, 401))[-1:]
        Pb = float(_pressure(eos, rho_top, np.array([float(temperature_profile(cfg, cfg.height))]),
                             np.array([False]))[0]) - 0.5 * cfg.fluid.rho * cfg.fluid.g * cfg.height
    try:
        params = SPHParams(W, eos, cfg.fluid.transport(), gravity=(0.0, -cfg.fluid.g),
                           viscosity=cfg.fluid.viscosity, background_pressure=Pb, walls=cfg.channel.walls,
                           **_shifting(cfg))
    except ValueError as exc:
        raise ValueError(f"{Path(cfg.source).name}: [channel] {exc.args[0]}") from None
    for second in (False, True):
        fluid_y = balance_rows(cfg, eos, params, m, fluid_y, bottom_y, top_y)
        state = _place(cfg, eos, params, m, fluid_y, bottom_y, top_y, y0, gap_t)
        if not isinstance(Pb, BackgroundProfile) or second:
            break
        params = replace(params, background_pressure=wall_rows_background(Pb, state, params, y0, cfg.height))
    flow = Flow(cfg=cfg, state=state, params=params, y0=y0)
    flow.reference = reference_numbers(cfg, eos)
    return flow


def wall_rows_background(profile, state, params, y0: float, H: float):
    """``profile`` inside the fluid (engine y0 to y0 + H) and, beyond, a node at each wall row within
    reach of the fluid at its own pressure (slope -rho g): the wall particles start with P - P_b = 0.

    The wall blocks are held at the wall temperatures, and their outer rows lack neighbours: their
    pressures differ from the fluid's continuum profile continued, and that difference would enter
    the fluid's pair sums next to the walls."""
    from sph import BackgroundProfile, SPHSystem

    f = SPHSystem(state, params).fields(state.pack())
    walls = state.boundary & f.active
    y, row = np.unique(state.x[walls, 1], return_inverse=True)
    count = np.bincount(row)
    P, rho = np.bincount(row, f.P[walls]) / count, np.bincount(row, f.rho[walls]) / count
    h = np.asarray(profile.height)
    inside = (h >= y0) & (h <= y0 + H)
    heights = np.concatenate([h[inside], y])
    order = np.argsort(heights)
    return BackgroundProfile(1, heights[order], np.concatenate([np.asarray(profile.pressure)[inside], P])[order],
                             np.concatenate([np.asarray(profile.slope)[inside], params.gravity[1] * rho])[order])


def _place(cfg: FlowConfig, eos, params, m: float, fluid_y, bottom_y, top_y, y0: float, gap_t: float):
    """The engine state of the rows: lattice, walls, seed, the fluid's energies from its summation
    densities and the temperature profile."""
    from hybrid.core.box import Box
    from sph import SPHState, SPHSystem

    nx = cfg.channel.nx
    rows_y = np.concatenate([fluid_y, bottom_y, top_y])
    kind = np.repeat([0, 1, 2], [fluid_y.size, bottom_y.size, top_y.size])
    x = np.column_stack([row_sites(cfg, nx, rows_y.size, bottom_y.size), np.repeat(rows_y, nx)])
    kind = np.repeat(kind, nx)
    box = Box([cfg.channel.width, top_y[-1] + 0.5 * gap_t + y0], periodic=[True, False])
    boundary = kind > 0
    kT_wall = np.where(kind == 1, cfg.bottom.kT, np.where(kind == 2, cfg.top.kT, np.nan))
    v = np.zeros_like(x)
    v[kind == 1, 0] = cfg.bottom.u
    v[kind == 2, 0] = cfg.top.u
    fl = kind == 0
    if cfg.perturbation.amplitude > 0 or cfg.perturbation.noise > 0:
        v[fl] = _roll_seed(cfg, x[fl, 0], x[fl, 1])
    kT0 = temperature_profile(cfg, x[:, 1])
    e = np.asarray(eos.energy(np.full(x.shape[0], cfg.fluid.rho), kT0), dtype=np.float64)
    x_engine = x + [0.0, y0]
    normal = np.zeros_like(x)  # the wall surfaces y = 0 and y = H (engine y0 and y0 + H)
    normal[kind == 1, 1], normal[kind == 2, 1] = 1.0, -1.0
    surface = np.where(kind == 1, y0, np.where(kind == 2, -(y0 + cfg.height), 0.0))
    state = SPHState(x_engine, v, e, m, box, boundary, kT_wall, wall_normal=normal, wall_surface=surface)
    rho = SPHSystem(state, params).fields(state.pack()).rho
    state.e[fl] = analytic.fluid_energy(eos, rho[fl], kT0[fl])
    return state


def reference_numbers(cfg: FlowConfig, eos) -> dict:
    """The continuum numbers each case is checked against (see :mod:`hybrid.flows.analytic`)."""
    f, H = cfg.fluid, cfg.height
    kT_mean = 0.5 * (cfg.bottom.kT + cfg.top.kT)
    th = analytic.thermodynamics(eos, f.rho, kT_mean)
    if f.kinematic:
        nu, kappa = f.nu, f.rho * th.cv * f.chi
    else:
        nu, kappa = f.eta / f.rho, f.kappa
    ref = {"H": H, "width": cfg.channel.width, "N_fluid": cfg.channel.nx * cfg.ny,
           "nu": nu, "eta": nu * f.rho, "kappa": kappa, "dT": cfg.bottom.kT - cfg.top.kT,
           "kT_mean": kT_mean, "thermo": th.todict()}
    if cfg.case == "couette":
        ref["u"] = 0.5 * abs(cfg.top.u - cfg.bottom.u)
        ref["rise"] = analytic.viscous_heating_rise(nu * f.rho, kappa, cfg.bottom.u, cfg.top.u)
    if cfg.case == "rayleigh_benard":
        chi_p = kappa / (f.rho * th.cp)
        dT = ref["dT"]
        dT_ad = analytic.adiabatic_difference(f.g, th.alpha, kT_mean, th.cp, H)
        modes = {}
        for n in (1, 2, 3):  # n wavelengths (2n rolls) across the width
            kH = 2 * np.pi * n * H / cfg.channel.width
            if kH <= 30:
                modes[f"{2 * n} rolls"] = {"kH": kH, "Ra_c": analytic.neutral_rayleigh(kH)}
        ref.update({"chi_p": chi_p, "alpha": th.alpha, "cp": th.cp, "dT_adiabatic": dT_ad,
                    "Ra": analytic.rayleigh_number(f.g, th.alpha, dT, H, nu, chi_p),
                    "Ra_superadiabatic": analytic.rayleigh_number(f.g, th.alpha, dT - dT_ad, H, nu, chi_p),
                    "Pr": nu / chi_p, "gH_over_c2": f.g * H / th.c ** 2,
                    "free_fall_mach": float(np.sqrt(f.g * th.alpha * dT * H)) / th.c,
                    "diffusion_time": H * H / chi_p, "modes": modes})
        from .stability import reference

        ref.update(reference(cfg))
    return ref
