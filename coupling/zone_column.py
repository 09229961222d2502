r"""The coupled Couette's SPH zone alone: a sheared column whose ghosts carry MD-like noise.

Why: in the coupled Couette flow the SPH zone's own viscosity (the pair momentum flux across its
mid-plane over the slope of its rows' mean velocity, :mod:`coupling.experiments`) stands about 9 %
above its law.  This column is that zone (:class:`coupling.sph_zone.SPHZone` with the geometry,
weight function, step and transport law of :class:`coupling.channel.ChannelParams`) with no MD:
ghost rows at rest, the top wall at ``u_top``.  The ghosts' velocities, densities and
temperatures may carry the MD's sampling noise, each an Ornstein-Uhlenbeck process of standard
deviation ``noise_u``, ``noise_rho``, ``noise_kT`` and correlation time ``tau`` (the channel's
averaging window), independent from ghost to ghost.  The rows keep their heights: the coupled
run's rows follow the MD material, whose motion is correlated from row to row, and rows given
independent noise collide (:class:`coupling.sph_zone.ZoneUnstable`).

Per sample, with :math:`\dot\gamma` the slope of the rows' mean velocity (rows binned by the
particles' heights, fitted over ``[y_I + fit_lo, y_top - dr]`` as in the coupled run), the
column measures :math:`\sigma/\dot\gamma` for

* ``eta_pair``: the pair flux across the mid-plane (:meth:`coupling.sph_zone.SPHZone.plane_flux`),
  the coupled run's estimator;
* ``eta_pressure``: its pressure pairs' share, the same flux with every velocity set to zero
  (the pair viscosity is linear in the velocities, the pressure terms do not depend on them):
  the elastic stress of the particle arrangement;
* ``eta_total``: ``eta_pair`` plus the convective (Reynolds) flux
  :math:`-\sum_i m_i\,\delta v_{x,i} v_{y,i}/(L_x H)` of the velocity fluctuations about the rows'
  mean;
* ``eta_wall``: the momentum the top wall hands the fluid per area and time (the zone's booked
  :math:`P_W`), equal to the total flux on average in the steady state;

and the fluid's ``disorder``, the RMS height of its particles about their lattice rows' mean
heights.  Block means and standard errors (:func:`coupling.analysis.mean_err`).

:func:`linear_shear_eta` is the static counterpart: the pair viscosity's flux of an exact linear
shear on the lattice and on randomly displaced sets, over its rate.  On the lattice it is the
lattice sum of the pair form (the :math:`\int r\,w'\,dV = -d` of :mod:`sph.viscosity` as a sum).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from hybrid.core.checks import at_least, in_range, integer_in, real, require

from .analysis import line_fit, mean_err
from .channel import ChannelParams, CoupledChannel
from .experiments import CouetteDemo
from .sph_zone import SPHZone

#: The estimators of :func:`run_zone_column`, in their column order.
ESTIMATORS = ("eta_pair", "eta_total", "eta_wall", "eta_pressure")


@dataclass(frozen=True)
class ZoneColumn:
    """A noisy SPH-zone column (module docstring); the zone is ``channel``'s, with P_b replaced."""

    u_top: float = 0.5
    background_pressure: float = 0.0
    noise_u: float = 0.0
    noise_rho: float = 0.0
    noise_kT: float = 0.0
    tau: float = 2.0
    fit_lo: float = 0.0
    equilibrate: int = 1500
    blocks: int = 8
    block: int = 60
    every: int = 5
    seed: int = 3
    channel: ChannelParams = field(default_factory=ChannelParams)

    def __post_init__(self):
        require("u_top", real(self.u_top) and 0 < abs(self.u_top) <= 3, "in (0, 3] in magnitude", self.u_top)
        at_least("background_pressure", self.background_pressure, 0.0)
        in_range("noise_u", self.noise_u, 0.0, 1.0)
        in_range("noise_rho", self.noise_rho, 0.0, 0.2)
        in_range("noise_kT", self.noise_kT, 0.0, 0.3)
        at_least("tau", self.tau, self.channel.h, note=" (the coupling step)")
        in_range("fit_lo", self.fit_lo, 0.0, self.channel.sph_rows * self.channel.spacing / 2)
        integer_in("equilibrate", self.equilibrate, 0)
        integer_in("blocks", self.blocks, 2)
        integer_in("block", self.block, 1)
        integer_in("every", self.every, 1)


def zone(channel: ChannelParams, u_top: float, background_pressure: float) -> SPHZone:
    """The SPH zone of ``channel`` (its shifting included) at rho = kT = 1 with its top wall at ``u_top``
    and the background pressure ``background_pressure``."""
    params = channel.sph_params(background_pressure)
    return SPHZone(params, channel.spacing, channel.nx, channel.sph_rows, channel.y_interface, 1.0, 1.0, 1.0,
                   u_top)


def shear_flux(z: SPHZone, y_plane: float) -> tuple[float, float, float]:
    """Downward x-momentum flux per length across ``y_plane`` of all pairs, of the pressure pairs alone and of
    the transport velocity's flux A alone (zero without shifting).

    The pressure pairs' share is the flux of the same positions and energies with every velocity
    zero (module docstring; A vanishes with the velocities).  The zone's velocities are restored.
    """
    lx = z.box.lengths[0]
    pair = -z.plane_flux(y_plane)[0][0] / lx
    up = z.x[:, 1] + z.y0 >= y_plane
    transport = -float(z.m[up] @ z.system.transport_accel((~up).astype(np.int64), 1, 0)[up, 0]) / lx
    v = z.v.copy()
    z.v[:] = 0.0
    pressure = -z.plane_flux(y_plane)[0][0] / lx
    z.v[:] = v
    return float(pair), float(pressure), transport


def linear_shear_flux(z: SPHZone, y_plane: float, rate: float = 0.01) -> float:
    r"""The pair viscosity's x-momentum flux per length and per unit shear rate across ``y_plane`` for
    :math:`v_x = \dot\gamma (y - y_{plane})` on every particle of ``z``'s current arrangement (positions and
    energies as they are; the same set at rest subtracted): the eta a linear shear would show on this set,
    the estimator :func:`linear_shear_eta` averages over displaced sets.  The zone's velocities are restored."""
    lx = z.box.lengths[0]
    v = z.v.copy()
    z.v[:] = 0.0
    base = z.plane_flux(y_plane)[0][0]
    z.v[:, 0] = rate * (z.x[:, 1] + z.y0 - y_plane)
    flux = z.plane_flux(y_plane)[0][0]
    z.v[:] = v
    return float(-(flux - base) / (lx * rate))


def row_sums(z: SPHZone, channel: ChannelParams) -> tuple[np.ndarray, np.ndarray]:
    """Per fluid row (binned by height, :meth:`ChannelParams.sph_row`): the sum of the particles' x-velocities
    and their count."""
    fl = z.fluid
    r = channel.sph_row(z.x[fl, 1] + z.y0)
    return np.bincount(r, z.v[fl, 0], channel.sph_rows), np.bincount(r, minlength=channel.sph_rows).astype(float)


def row_slope(z: SPHZone, channel: ChannelParams, fit_lo: float = 0.0, sums=None) -> tuple[float, np.ndarray]:
    """Slope of the fluid rows' mean x-velocity (rows binned by height) over ``[y_I + fit_lo, y_top - dr]``,
    and the rows' means (NaN for an empty row, left out of the fit).  ``sums``: :func:`row_sums` pooled over
    samples (the channel's profiles' means, :meth:`CoupledChannel.profiles`) instead of the zone's now."""
    c = channel
    yc = c.sph_row_y
    total, count = row_sums(z, c) if sums is None else sums
    um = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    fit = (yc <= c.y_top - c.dr) & (yc >= c.y_interface + fit_lo) & (count > 0)
    return line_fit(yc[fit], um[fit])[0], um


def row_disorder(y: np.ndarray, ny: int, nx: int) -> float:
    """RMS height of the fluid particles about their lattice rows' mean heights; ``y`` the fluid's heights
    in lattice order (:func:`sph.boundaries.square_lattice`: ``ny`` rows of ``nx``, row by row)."""
    row = np.repeat(np.arange(ny), nx)
    return float(np.sqrt(np.mean((y - (np.bincount(row, y, ny) / nx)[row]) ** 2)))


def run_zone_column(col: ZoneColumn) -> dict:
    """Run the column; block means and standard errors of the estimators (module docstring)."""
    c = col.channel
    rng = np.random.default_rng(col.seed)
    z = zone(c, col.u_top, col.background_pressure)
    fl, ng = z.fluid, len(z.ghost_index)
    ny, s, y_i, h = c.sph_rows, c.spacing, c.y_interface, c.h
    lx, height = c.nx * s, ny * s
    y_mid = y_i + height / 2
    z.v[fl, 0] = col.u_top * (z.x[fl, 1] + z.y0 - y_i) / height
    yc = c.sph_row_y
    a = np.exp(-h / col.tau)
    sd = np.array([col.noise_u, col.noise_u, col.noise_rho, col.noise_kT])
    noise = np.zeros((ng, 4))  # u_x, u_y, rho, kT
    samples = []
    for k in range(col.equilibrate + col.blocks * col.block * col.every):
        noise = a * noise + np.sqrt(1 - a * a) * sd * rng.normal(size=(ng, 4))
        z.set_ghosts(1.0 + noise[:, 2], noise[:, :2], 1.0 + noise[:, 3])
        book = z.step(h)
        if k < col.equilibrate or (k - col.equilibrate) % col.every:
            continue
        pair, pressure, _ = shear_flux(z, y_mid)
        y = z.x[fl, 1] + z.y0
        slope, um = row_slope(z, c, col.fit_lo)
        reynolds = -float(z.m[fl] @ ((z.v[fl, 0] - np.interp(y, yc, um)) * z.v[fl, 1])) / (lx * height)
        samples.append((pair, pair + reynolds, book[3] / (h * lx), pressure, slope, row_disorder(y, ny, c.nx)))
    b = np.array(samples).reshape(col.blocks, col.block, 6).mean(axis=1)
    out = {}
    for name, flux in zip(ESTIMATORS, b[:, :4].T):
        out[name], out[name + "_err"] = (float(x) for x in mean_err(flux / b[:, 4]))
    for name, x in (("slope", b[:, 4]), ("disorder", b[:, 5])):
        out[name], out[name + "_err"] = (float(v) for v in mean_err(x))
    out["eta_law"] = float(c.transport.eta)
    return out


def split_coupled(boundary_force, background_pressure, steps: int, equilibrate: int, every: int,
                  blocks: int, shifting_pressure: float = 0.0, shifting_time: float | None = None,
                  dr: float | None = None, md_height: float | None = None) -> dict:
    """The coupled Couette demo's SPH zone (:class:`coupling.experiments.CouetteDemo`'s channel and wall speed,
    its seed, ``boundary_force`` at the MD edge, ``background_pressure``) split as the column's: ``eta_pair``
    and its pressure pairs' share ``eta_pressure`` (:func:`shear_flux` across the channel's plane over
    :func:`row_slope` of each block's pooled rows, as the demo's profiles), sampled every ``every`` of ``steps``
    coupling steps after ``equilibrate``, block means
    over ``blocks`` blocks and their standard errors; and the ghosts' noise, the standard deviations over the
    ghosts of their fields (u_x about its row's mean), averaged over the steps after ``equilibrate``.
    ``shifting_pressure`` > 0 runs the SPH zone with the transport velocity (:class:`ChannelParams`
    ``shifting``, its ``shifting_time``, None: the coupling step); its flux A is then part of ``eta_pair``
    (zero in ``eta_pressure``, the particles at rest) and reported alone as ``eta_transport``, with the
    fluid's ``disorder`` (RMS height about its rows' mean heights) and ``eta_linear``, what a linear shear would
    carry on the same arrangements (:func:`linear_shear_flux`, block means); ``row_y``, ``row_u``: the fluid rows'
    heights and mean x-velocities pooled over all samples.  ``dr``, ``md_height`` replace the demo
    channel's weight-function range and MD height (None: the demo's; :class:`ChannelParams` checks them)."""
    demo = CouetteDemo()
    shift = {} if shifting_pressure == 0 else {"shifting": "transport-velocity", "shifting_pressure": shifting_pressure,
                                               "shifting_time": shifting_time}
    geometry = {k: v for k, v in (("dr", dr), ("md_height", md_height)) if v is not None}
    channel = replace(demo.channel, u_top=demo.u_top, background_pressure=background_pressure, **shift, **geometry)
    ch = CoupledChannel(channel, boundary_force)
    rows, noise = [], []
    nr, nx = ch.sph.n_ghost_rows, ch.params.nx
    fl = ch.sph.fluid
    for k in range(steps):
        ch.step()
        if k < equilibrate:
            continue
        g = ch.ghost_fields()
        u = g["u"].reshape(nr, nx, 2)
        noise.append((np.std(u[..., 0] - u[..., 0].mean(axis=1, keepdims=True)), np.std(u[..., 1]),
                      np.std(g["rho"]), np.std(g["kT"])))
        if (k - equilibrate) % every == 0:
            disorder = row_disorder(ch.sph.x[fl, 1], channel.sph_rows, nx)
            rows.append((*shear_flux(ch.sph, ch.y_plane), linear_shear_flux(ch.sph, ch.y_plane), disorder,
                         *np.concatenate(row_sums(ch.sph, ch.params))))
    a = np.array(rows)
    a = a[: len(a) // blocks * blocks].reshape(blocks, -1, a.shape[1])
    ny = channel.sph_rows
    slope = [row_slope(ch.sph, ch.params, sums=(blk[:, 5:5 + ny].sum(0), blk[:, 5 + ny:].sum(0)))[0] for blk in a]
    b = np.column_stack([a[:, :, :3].mean(axis=1), slope, a[:, :, 4].mean(axis=1), a[:, :, 3].mean(axis=1)])
    out = {"steps": steps, "equilibrate": equilibrate, "background_pressure": channel.background_pressure,
           "shifting_pressure": float(shifting_pressure), "shifting_time": channel.tau_shift, "dr": channel.dr,
           "md_height": channel.md_height,
           **dict(zip(("ghost_sd_ux", "ghost_sd_uy", "ghost_sd_rho", "ghost_sd_kT"), np.mean(noise, axis=0).tolist()))}
    total, count = a[:, :, 5:5 + ny].sum(axis=(0, 1)), a[:, :, 5 + ny:].sum(axis=(0, 1))
    out["row_y"] = channel.sph_row_y.tolist()
    out["row_u"] = np.where(count > 0, total / np.maximum(count, 1), np.nan).tolist()
    for name, col in (("eta_pair", b[:, 0] / b[:, 3]), ("eta_pressure", b[:, 1] / b[:, 3]),
                      ("eta_transport", b[:, 2] / b[:, 3]), ("slope", b[:, 3]), ("disorder", b[:, 4]),
                      ("eta_linear", b[:, 5])):
        out[name], out[name + "_err"] = (float(x) for x in mean_err(col))
    return out


def linear_shear_eta(disorder: float = 0.0, sets: int = 1, seed: int = 3,
                     channel: ChannelParams | None = None) -> tuple[float, float]:
    r"""Mean and standard error over ``sets`` displaced sets of the pair viscosity's flux across the
    zone's mid-plane for :math:`v_x = \dot\gamma (y - y_{mid})` on every particle, over :math:`\dot\gamma`.

    Every particle is displaced by a Gaussian of standard deviation ``disorder`` (lattice spacings
    times ``channel.spacing``); the pressure pairs' flux (the same set at rest) is subtracted.
    """
    at_least("disorder", disorder, 0.0)
    integer_in("sets", sets, 1)
    channel = ChannelParams() if channel is None else channel
    rng = np.random.default_rng(seed)
    z = zone(channel, 0.0, 0.0)
    x0 = z.x.copy()
    y_mid = channel.y_interface + channel.sph_rows * channel.spacing / 2
    eta = []
    for _ in range(sets):
        z.x = x0 + rng.normal(0.0, disorder, x0.shape)
        eta.append(linear_shear_flux(z, y_mid))
    if sets == 1:
        return float(eta[0]), 0.0
    m, e = mean_err(np.array(eta))
    return float(m), float(e)
