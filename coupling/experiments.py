r"""The coupled experiments: equilibrium, heat conduction, Couette start-up and steady flow.

Each experiment is a frozen parameter set plus a function that builds the
:class:`coupling.channel.CoupledChannel`, runs it in independent time blocks, and returns
a result dictionary.  The dictionary holds the measured numbers (with block standard
errors), the profiles of both zones and the analytic reference; ``summary`` lists the
lines the CLI prints.  Statistics: each quantity is measured per block, and the error is
the standard error of the block means.  The blocks are at least 50 time units long,
much longer than the slowest correlation time of the channel (the thermal relaxation
:math:`H^2/\pi^2\chi \approx 13`).

Zones of the profile fits: the MD interior ``[md_fit_lo, y_I]``, at least ``d_max + 1``
above the outer wall.  The SPH interior, the fluid rows ``[y_I, y_top - dr]``.  The buffer
``[y_I, y_e]`` and the ghost rows are shaded in the plots.

The SPH zone's effective viscosity in the steady Couette flow (``eta_sph_own``) is measured
from the SPH side alone: per block, the x-momentum that the SPH's pair forces carry down across
the mid-plane :attr:`coupling.channel.CoupledChannel.y_plane` per area and time
(:meth:`coupling.sph_zone.SPHZone.plane_flux`, sampled with the velocity profiles) over the
slope of the SPH rows' mean velocity, :math:`\eta = \sigma_{xy}/(du/dy)`, then the block mean and
its standard error.  The flux is the whole pair sum, the pressure pairs included, so it holds
every stress the discrete fluid carries, the elastic stress of a sheared lattice too (particles
at rest are a solid with a shear modulus proportional to :math:`P - P_b`); no input viscosity
enters it, and in the steady state it equals the stress at the interface and at the wall on
average (momentum balance).  ``eta_sph`` divides the interface stress instead, the MD's noisier
share: the same mean within errors, an error several times larger (README, "Coupling MD and SPH").
"""

from __future__ import annotations

from contextlib import closing
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from hybrid.core.checks import at_least, in_range, integer_in, real, require

from .analysis import block_fits, couette_series, mean_err
from .channel import ChannelParams, CoupledChannel
from .md_zone import MDZone, OuterWall


def _check_channel(demo) -> float:
    """One-line ``ValueError`` unless ``demo.channel`` is a :class:`ChannelParams`; its coupling step."""
    if not isinstance(demo.channel, ChannelParams):
        raise ValueError(f"channel: must be a ChannelParams, got {type(demo.channel).__name__}")
    return demo.channel.h


def _at_least_step(name: str, value, h: float) -> None:
    """A time ``value`` of at least one coupling step ``h``."""
    require(name, real(value) and value >= h, f">= the coupling step {h:g}", value)


def _progress(total: int, desc: str, progress: bool, done: int = 0):
    from hybrid.core.progress import progress_bar

    return progress_bar(total, desc, "step", progress, leave=False, initial=done)


class _Saver:
    """The ``callback`` of every coupling step of an experiment: its checkpoint's chance to save.

    ``state()`` is the experiment's whole state, ``count()`` the coupling steps done so far;
    ``checkpoint`` None: nothing to do.
    """

    def __init__(self, checkpoint, state, count):
        self.checkpoint, self.state, self.count = checkpoint, state, count

    def __call__(self, ch: CoupledChannel) -> None:
        if self.checkpoint is not None and self.checkpoint.due():
            self.checkpoint.save(self.state(), self.count())


def _run_to(ch: CoupledChannel, target: int, bar, hook) -> None:
    """Run ``ch`` up to its coupling step ``target`` (no SPH profiles), calling ``hook`` after each."""
    ch.run(max(target - ch.steps, 0), bar=bar, callback=hook)


def _segments(ch: CoupledChannel, begin: int, count: int, length: int, done: list, record, bar,
              hook, sph_every: int) -> None:
    """Segments ``len(done)..count-1`` of ``length`` coupling steps, the k-th from the channel's step
    ``begin + k length``, each profiled afresh; ``record(ch, length)`` of each is appended to ``done``.

    A channel restored part-way through a segment (its profiles since the segment began are part
    of its state, :meth:`CoupledChannel.get_state`) runs only that segment's remaining steps.
    """
    for k in range(len(done), count):
        start = begin + k * length
        if ch.steps == start:
            ch.reset_profiles()
        ch.run(start + length - ch.steps, sph_profile_every=sph_every, bar=bar, callback=hook)
        done.append(record(ch, length))


def _block_record(ch: CoupledChannel, length: int) -> dict:
    """Profiles of the block just run and the means of its ``length`` ledger rows (:func:`run_blocks`)."""
    p, L = ch.params, ch.ledger
    pr = ch.profiles()
    rec = {zone: {k: v for k, v in pr[zone].items() if isinstance(v, np.ndarray)} for zone in ("md", "sph")}
    sl = slice(len(L) - length, None)
    norm = p.lx * p.h
    rec["flux"] = {"outer": np.append(L["outer_P"][sl].mean(0), L["outer_E"][sl].mean()) / norm,
                   "cross": np.append(L["cross_P"][sl].mean(0), L["cross_E"][sl].mean()) / norm,
                   "wall": -np.append(L["wall_P"][sl].mean(0), L["wall_E"][sl].mean()) / norm,
                   "plane": pr["sph"]["plane_flux"]}
    return rec


def run_blocks(ch: CoupledChannel, nblocks: int, block_time: float, bar, sph_every: int = 10,
               callback=None, done: list | None = None, begin: int | None = None) -> dict:
    """Run ``nblocks`` blocks of ``block_time``; per-block profiles and ledger flux means.

    ``callback(ch)`` (optional) runs after every coupling step.  To resume: ``done``, the
    blocks' records so far (appended to as blocks finish), and ``begin``, the channel step
    where the first block began (default: now).

    Fluxes per area and time, upward (+y) positive for the energy ``E`` and
    momentum components ``Px``, ``Py``: ``outer`` (what the MD outer wall gave the MD),
    ``cross`` (what crossed the interface into the SPH), ``wall`` (minus what the SPH
    top wall gave the fluid, i.e. what left through it), ``plane`` (SPH mid-plane).
    """
    p = ch.params
    steps = int(round(block_time / p.h))
    if steps < 1:
        raise ValueError(f"block time: must be >= the coupling step {p.h:g}, got {block_time}")
    done = [] if done is None else done
    _segments(ch, ch.steps if begin is None else begin, nblocks, steps, done, _block_record, bar,
              callback, sph_every)
    out = {zone: {key: np.array([r[zone][key] for r in done]) for key in done[0][zone] if key != "y"}
           for zone in ("md", "sph")}
    for zone in ("md", "sph"):
        out[zone]["y"] = done[-1][zone]["y"]
    out["flux"] = {k: np.array([r["flux"][k] for r in done]) for k in ("outer", "cross", "wall", "plane")}
    return out


def _fit_ranges(p: ChannelParams, md_y: np.ndarray, sph_y: np.ndarray, d_max: float):
    md = (md_y >= d_max + 1.0) & (md_y <= p.y_interface)
    sph = sph_y <= p.y_top - p.dr
    return md, sph


def _flux_line(name: str, blocks: np.ndarray, col: int, unit: str = "") -> tuple[str, float, float]:
    m, e = mean_err(blocks[:, col])
    return f"{name:34s} {m:9.5f} +- {e:.5f}{unit}", float(m), float(e)


# ---------------------------------------------------------------------------------------
class _WarmupBlocks:
    """Run length and parameter record of a demo made of a warm-up and averaging blocks."""

    def _check_blocks(self) -> None:
        at_least("warmup", self.warmup, 0)
        integer_in("blocks", self.blocks, 4)

    @property
    def steps(self) -> int:
        return int(round((self.warmup + self.blocks * self.block_time) / self.channel.h))

    def todict(self) -> dict:
        d = {k: v for k, v in asdict(self).items() if k != "channel"}
        return {**d, "channel": self.channel.todict()}


@dataclass(frozen=True)
class HeatDemo(_WarmupBlocks):
    """Coupled heat conduction: hot diffuse MD wall at ``kT_hot``, cold SPH wall at ``kT_cold``."""

    kT_hot: float = 1.2
    kT_cold: float = 0.8
    warmup: float = 100.0
    blocks: int = 20
    block_time: float = 100.0
    channel: ChannelParams = field(default_factory=ChannelParams)

    def __post_init__(self):
        _check_channel(self)
        in_range("kT_hot", self.kT_hot, 0.3, 3)
        in_range("kT_cold", self.kT_cold, 0.3, 3)
        self._check_blocks()
        at_least("block_time", self.block_time, 1)
        ch = replace(self.channel, outer=OuterWall("diffuse", self.kT_hot), kT_top=self.kT_cold,
                     u_top=0.0, kT_profile=(self.kT_hot, self.kT_cold),
                     kT=0.5 * (self.kT_hot + self.kT_cold))
        object.__setattr__(self, "channel", ch)



def run_heat(demo: HeatDemo, boundary_force, progress: bool = False, checkpoint=None,
             resume: dict | None = None, md_zone=MDZone) -> dict:
    """Run :class:`HeatDemo`; fluxes, profiles, conductivities, temperature jumps (module doc).

    ``checkpoint`` (a :class:`hybrid.core.checkpoint.Checkpoint`, optional) is offered the whole
    state after every coupling step; ``resume``, a state it saved, continues that run.
    ``md_zone``: the MD engine (:class:`coupling.channel.CoupledChannel`).
    """
    p = demo.channel
    if resume is None:
        ch, blocks = CoupledChannel(p, boundary_force, md_zone=md_zone), []
    else:
        ch = CoupledChannel.restored(p, boundary_force, resume["channel"], md_zone=md_zone)
        blocks = resume["blocks"]
    warmup = int(round(demo.warmup / p.h))
    hook = _Saver(checkpoint, lambda: {"channel": ch.get_state(), "blocks": blocks}, lambda: ch.steps)
    with closing(ch):
        with _progress(demo.steps, "coupled heat", progress, ch.steps) as bar:
            _run_to(ch, warmup, bar, hook)
            res = run_blocks(ch, demo.blocks, demo.block_time, bar, callback=hook, done=blocks, begin=warmup)
        balance = ch.balance()
    md, sph, flux = res["md"], res["sph"], res["flux"]
    mfit, sfit = _fit_ranges(p, md["y"], sph["y"], boundary_force.d_max)
    tm = block_fits(md["y"][mfit], md["kT"][:, mfit], p.y_interface)
    ts = block_fits(sph["y"][sfit], sph["kT"][:, sfit], p.y_interface)
    q_md_blocks = np.nanmean(md["qy"][:, mfit], axis=1)
    lines = []
    values = {}
    for name, key, blocks, col in (("heat flux in at the hot MD wall", "Q_hot", flux["outer"], 2),
                                   ("heat flux across the interface", "Q_interface", flux["cross"], 2),
                                   ("heat flux out at the cold SPH wall", "Q_cold", flux["wall"], 2),
                                   ("MD interior heat flux (IK)", "Q_md", q_md_blocks[:, None], 0),
                                   ("SPH mid-plane heat flux", "Q_sph", flux["plane"], 2)):
        text, m, e = _flux_line(name, blocks, col)
        lines.append(text)
        values[key], values[key + "_err"] = m, e
    Q, Qe = values["Q_interface"], values["Q_interface_err"]
    kappa_md = Q / -tm["slope"]
    kappa_md_err = abs(kappa_md) * np.hypot(Qe / Q, tm["slope_err"] / tm["slope"])
    kappa_sph = Q / -ts["slope"]
    kappa_sph_err = abs(kappa_sph) * np.hypot(Qe / Q, ts["slope_err"] / ts["slope"])
    jump = ts["at"] - tm["at"]
    jump_err = float(np.hypot(ts["at_err"], tm["at_err"]))
    ratio, ratio_err = mean_err(q_md_blocks / flux["plane"][:, 2])  # per block: shared noise cancels
    kappa_gk = _coefficient(ch, 2)
    ratio, ratio_err = float(ratio), float(ratio_err)
    values.update(kappa_md=kappa_md, kappa_md_err=kappa_md_err, kappa_sph=kappa_sph,
                  kappa_sph_err=kappa_sph_err, kappa_input=kappa_gk, jump=jump, jump_err=jump_err,
                  flux_ratio=ratio, flux_ratio_err=ratio_err, slope_md=tm["slope"], slope_md_err=tm["slope_err"],
                  slope_sph=ts["slope"], slope_sph_err=ts["slope_err"], T_interface_md=tm["at"],
                  T_interface_sph=ts["at"], T_md_at_wall=float(np.mean(tm["blocks"][:, 1])),
                  T_sph_at_wall=float(np.mean(ts["blocks"][:, 0] * p.y_top + ts["blocks"][:, 1])))
    lines += [
        f"{'MD interior / SPH mid-plane flux':34s} {ratio:9.4f} +- {ratio_err:.4f}  (goal: 1 within 5%)",
        f"{'dT/dy MD interior':34s} {tm['slope']:9.5f} +- {tm['slope_err']:.5f}",
        f"{'dT/dy SPH interior':34s} {ts['slope']:9.5f} +- {ts['slope_err']:.5f}",
        f"{'kappa = Q/|dT/dy| in the MD':34s} {kappa_md:9.3f} +- {kappa_md_err:.3f}   (Green-Kubo input {kappa_gk:g})",
        f"{'kappa = Q/|dT/dy| in the SPH':34s} {kappa_sph:9.3f} +- {kappa_sph_err:.3f}   (SPH law {kappa_gk:g})",
        f"{'interface jump T_SPH - T_MD at y_I':34s} {jump:+9.5f} +- {jump_err:.5f}",
        f"{'wall jumps: MD(0) - T_hot, SPH(top) - T_cold':34s} {values['T_md_at_wall'] - demo.kT_hot:+.4f}, "
        f"{values['T_sph_at_wall'] - demo.kT_cold:+.4f}",
    ]
    y_all = np.concatenate([md["y"][mfit], sph["y"][sfit]])
    t_all = np.concatenate([md["kT"][:, mfit].mean(0), sph["kT"][:, sfit].mean(0)])
    offset = float(np.mean(t_all + Q / kappa_gk * y_all))
    return {"kind": "heat", "demo": demo.todict(), "values": values, "summary": lines,
            "md": _profile_summary(md), "sph": _profile_summary(sph),
            "flux_blocks": flux, "analytic": {"slope": -Q / kappa_gk, "offset": offset},
            "ledger": ch.ledger, "balance": balance, "geometry": _geometry(ch)}


def _coefficient(ch: CoupledChannel, which: int) -> float:
    """The SPH transport law's eta (0), eta_bulk (1) or kappa (2) at the channel's mean state."""
    p = ch.params
    rho = np.array([p.rho])
    return float(p.transport.coefficients(rho, ch.sph.energy(rho, np.array([p.kT])), p.eos)[which][0])


def _profile_summary(zone: dict) -> dict:
    out = {"y": zone["y"]}
    for key, val in zone.items():
        if key != "y" and isinstance(val, np.ndarray) and val.ndim == 2:
            out[key], out[key + "_err"] = mean_err(val)
    return out


def _geometry(ch: CoupledChannel) -> dict:
    p = ch.params
    lo, hi = p.band
    return {"y_interface": p.y_interface, "band_lo": lo, "y_edge": ch.md.y_edge, "y_top": p.y_top,
            "lx": p.lx, "dr": p.dr, "y_plane": ch.y_plane}


# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CouetteDemo:
    """Coupled Couette flow: MD outer wall at rest, SPH top wall moving with ``u_top``.

    ``runs`` independent start-ups (seeds ``seed + k``) are sampled every ``sample_time``
    up to ``startup_time`` against the series solution.  The first run then continues
    to the steady state (``settle``) and is averaged over ``blocks`` x ``block_time``.
    """

    u_top: float = 1.5
    kT: float = 1.0
    runs: int = 4
    startup_time: float = 100.0
    sample_time: float = 5.0
    settle: float = 100.0
    blocks: int = 24
    block_time: float = 100.0
    channel: ChannelParams = field(default_factory=ChannelParams)

    def __post_init__(self):
        h = _check_channel(self)
        require("u_top", real(self.u_top) and 0 < abs(self.u_top) <= 3, "in (0, 3] in magnitude", self.u_top)
        in_range("kT", self.kT, 0.2, 5)
        integer_in("runs", self.runs, 1)
        integer_in("blocks", self.blocks, 4)
        _at_least_step("sample_time", self.sample_time, h)
        require("startup_time", real(self.startup_time) and self.startup_time >= self.sample_time,
                f">= sample_time {self.sample_time}", self.startup_time)
        _at_least_step("block_time", self.block_time, h)
        at_least("settle", self.settle, 0)
        ch = replace(self.channel, outer=OuterWall("diffuse", self.kT, 0.0), kT_top=self.kT,
                     u_top=self.u_top, kT=self.kT, kT_profile=None)
        object.__setattr__(self, "channel", ch)

    @property
    def steps(self) -> int:
        h = self.channel.h
        return int(round((self.runs * self.startup_time + self.settle + self.blocks * self.block_time) / h))

    def todict(self) -> dict:
        d = {k: v for k, v in asdict(self).items() if k != "channel"}
        return {**d, "channel": self.channel.todict()}


def _window_record(ch: CoupledChannel, length: int) -> dict:
    """Velocity profiles of the start-up sampling window just run."""
    pr = ch.profiles()
    return {"md": pr["md"]["ux"], "sph": pr["sph"]["ux"], "md_y": pr["md"]["y"], "sph_y": pr["sph"]["y"]}


def _startup_series(demo: CouetteDemo, windows: list) -> dict:
    """One start-up's profiles, window by window, at the windows' mid-times."""
    return {"t": (np.arange(len(windows)) + 0.5) * demo.sample_time,
            "md": np.array([w["md"] for w in windows]), "sph": np.array([w["sph"] for w in windows]),
            "md_y": windows[-1]["md_y"], "sph_y": windows[-1]["sph_y"]}


def run_couette(demo: CouetteDemo, boundary_force, progress: bool = False, checkpoint=None,
                resume: dict | None = None, md_zone=MDZone) -> dict:
    """Run :class:`CouetteDemo`; start-up RMS error against the series and steady-state stresses.

    The start-ups run one after the other, run ``k`` from rest with seed ``seed + k``, its
    velocity profiles averaged over each sampling window; the first run's channel then goes
    on to the steady state.  ``checkpoint`` and ``resume`` as for :func:`run_heat`; the state
    holds the start-up in progress, the first run's channel and what is measured so far.
    ``md_zone``: the MD engine (:class:`coupling.channel.CoupledChannel`).
    """
    p = demo.channel
    eta = _coefficient(CoupledChannel(p, boundary_force, thermalize=0), 0)  # the SPH law only
    nu = eta / p.rho
    window = int(round(demo.sample_time / p.h))
    nwin = int(round(demo.startup_time / demo.sample_time))
    settled = nwin * window + int(round(demo.settle / p.h))  # first run's step where the blocks begin

    def params_of(k: int) -> ChannelParams:
        """The channel of start-up ``k`` (``k = runs``: the first again, going on to the steady state)."""
        return replace(p, seed=p.seed + k % demo.runs)

    if resume is None:
        st = {"run": 0, "current": CoupledChannel(params_of(0), boundary_force, md_zone=md_zone), "first": None,
              "windows": [], "starts": [], "blocks": []}
    else:
        st = dict(resume)
        st["current"] = CoupledChannel.restored(params_of(st["run"]), boundary_force, resume["current"],
                                                md_zone=md_zone)
        if resume["first"] is not None:
            st["first"] = CoupledChannel.restored(params_of(0), boundary_force, resume["first"], md_zone=md_zone)

    def state() -> dict:
        cur, first = st["current"], st["first"]
        return {**st, "current": cur.get_state(),
                "first": None if first is None or first is cur else first.get_state()}

    def count() -> int:
        return st["run"] * nwin * window + st["current"].steps - (st["run"] == demo.runs) * nwin * window

    hook = _Saver(checkpoint, state, count)
    with _progress(demo.steps, "coupled Couette", progress, count()) as bar:
        while st["run"] < demo.runs:
            _segments(st["current"], 0, nwin, window, st["windows"], _window_record, bar, hook, 5)
            st["starts"].append(_startup_series(demo, st["windows"]))
            if st["run"] == 0:
                st["first"] = st["current"]
            else:
                st["current"].close()
            st["run"] += 1
            st["windows"] = []
            st["current"] = (st["first"] if st["run"] == demo.runs
                             else CoupledChannel(params_of(st["run"]), boundary_force, md_zone=md_zone))
        with closing(st["current"]) as ch:
            _run_to(ch, settled, bar, hook)
            res = run_blocks(ch, demo.blocks, demo.block_time, bar, callback=hook, done=st["blocks"],
                             begin=settled)
            balance = ch.balance()
    starts = st["starts"]
    md, sph, flux = res["md"], res["sph"], res["flux"]
    # start-up against the series: MD slabs below the buffer and SPH rows
    s0 = starts[0]
    mgood = (s0["md_y"] > 0.5) & (s0["md_y"] < p.y_interface)
    y = np.concatenate([s0["md_y"][mgood], s0["sph_y"]])
    runs = np.array([np.concatenate([s["md"][:, mgood], s["sph"]], axis=1) for s in starts])
    exact = couette_series(y, s0["t"], p.y_top, 0.0, demo.u_top, nu)
    single = np.sqrt(np.nanmean((runs - exact[None]) ** 2, axis=(1, 2))) / abs(demo.u_top)
    ens = runs.mean(axis=0)
    ens_rms = float(np.sqrt(np.nanmean((ens - exact) ** 2)) / abs(demo.u_top))
    bias2 = max(ens_rms ** 2 - float(np.mean(single ** 2)) / demo.runs, 0.0)
    need = (float(np.mean(single ** 2)) / max(0.05 ** 2 - bias2, 1e-12)) if bias2 < 0.05 ** 2 else np.inf
    # steady state
    mfit, sfit = _fit_ranges(p, md["y"], sph["y"], boundary_force.d_max)
    um = block_fits(md["y"][mfit], md["ux"][:, mfit], p.y_interface)
    us = block_fits(sph["y"][sfit], sph["ux"][:, sfit], p.y_interface)
    s_md_blocks = np.nanmean(md["sxy"][:, mfit], axis=1)
    values = {}
    # shear stress sigma_xy = eta du/dy; x-momentum flows down from the moving top wall, so each
    # upward flux of x-momentum is -sigma_xy
    for key, blocks in (("s_wall_md", -flux["outer"][:, 0]), ("s_interface", -flux["cross"][:, 0]),
                        ("s_wall_sph", -flux["wall"][:, 0]), ("s_md", s_md_blocks),
                        ("s_sph", -flux["plane"][:, 0])):
        m, e = mean_err(blocks)
        values[key], values[key + "_err"] = float(m), float(e)
    S, Se = values["s_interface"], values["s_interface_err"]
    eta_md = S / um["slope"]
    eta_md_err = abs(eta_md) * np.hypot(Se / S, um["slope_err"] / um["slope"])
    eta_sph = S / us["slope"]
    eta_sph_err = abs(eta_sph) * np.hypot(Se / S, us["slope_err"] / us["slope"])
    # the SPH zone's own: its mid-plane pair flux over its own gradient, per block (shared noise cancels)
    eta_own, eta_own_err = (float(x) for x in mean_err(-flux["plane"][:, 0] / us["blocks"][:, 0]))
    ratio, ratio_err = mean_err(s_md_blocks / -flux["plane"][:, 0])  # per block: shared noise cancels
    jump = us["at"] - um["at"]
    jump_err = float(np.hypot(us["at_err"], um["at_err"]))
    ratio, ratio_err = float(ratio), float(ratio_err)
    values.update(eta_md=eta_md, eta_md_err=eta_md_err, eta_sph=eta_sph, eta_sph_err=eta_sph_err,
                  eta_sph_own=eta_own, eta_sph_own_err=eta_own_err, p_background=p.p_background,
                  eta_input=eta, stress_ratio=ratio, stress_ratio_err=ratio_err, jump=jump, jump_err=jump_err,
                  rate_md=um["slope"], rate_md_err=um["slope_err"], rate_sph=us["slope"],
                  rate_sph_err=us["slope_err"], rms_single=single.tolist(), rms_ensemble=ens_rms,
                  rms_bias=float(np.sqrt(bias2)), runs_for_5pct=need)
    lines = [f"{n:34s} {values[k]:9.5f} +- {values[k + '_err']:.5f}" for n, k in (
        ("shear stress at the MD wall", "s_wall_md"), ("shear stress across the interface", "s_interface"),
        ("shear stress at the SPH wall", "s_wall_sph"), ("MD interior shear stress (IK)", "s_md"),
        ("SPH mid-plane shear stress", "s_sph"))]
    lines += [
        f"{'MD interior / SPH mid-plane stress':34s} {ratio:9.4f} +- {ratio_err:.4f}  (goal: 1 within 5%)",
        f"{'du/dy MD interior':34s} {um['slope']:9.5f} +- {um['slope_err']:.5f}",
        f"{'du/dy SPH interior':34s} {us['slope']:9.5f} +- {us['slope_err']:.5f}",
        f"{'eta = sigma/(du/dy) in the MD':34s} {eta_md:9.3f} +- {eta_md_err:.3f}   (Green-Kubo input {eta:g})",
        f"{'eta = sigma/(du/dy) in the SPH':34s} {eta_sph:9.3f} +- {eta_sph_err:.3f}   (SPH law {eta:g})",
        f"{'SPH zone eta, its own stress/gradient':34s} {eta_own:9.3f} +- {eta_own_err:.3f}   (SPH law {eta:g}, "
        f"{100 * (eta_own / eta - 1):+.1f}% +- {100 * eta_own_err / eta:.1f}%; P_b = {p.p_background:g})",
        f"{'interface jump u_SPH - u_MD at y_I':34s} {jump:+9.5f} +- {jump_err:.5f}",
        f"{'start-up RMS error / U, single runs':34s} " + ", ".join(f"{v:.3f}" for v in single),
        f"{'start-up RMS error / U, ensemble':34s} {ens_rms:.3f} ({demo.runs} runs, bias part "
        f"{np.sqrt(bias2):.3f}); " + (f"runs for 5%: {need:.0f}" if np.isfinite(need)
                                       else "5% is out of reach (the bias alone exceeds it)"),
    ]
    return {"kind": "couette", "demo": demo.todict(), "values": values, "summary": lines,
            "md": _profile_summary(md), "sph": _profile_summary(sph), "flux_blocks": flux,
            "startup": {"t": s0["t"], "y": y, "runs": runs, "exact": exact, "nu": nu},
            "analytic": {"H": p.y_top, "u0": 0.0, "u1": demo.u_top},
            "ledger": ch.ledger, "balance": balance, "geometry": _geometry(ch)}


# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class EquilibriumDemo(_WarmupBlocks):
    """Both walls at ``kT`` and at rest: density and temperature across the interface."""

    kT: float = 1.0
    warmup: float = 50.0
    blocks: int = 10
    block_time: float = 100.0
    channel: ChannelParams = field(default_factory=ChannelParams)

    def __post_init__(self):
        h = _check_channel(self)
        in_range("kT", self.kT, 0.2, 5)
        self._check_blocks()
        _at_least_step("block_time", self.block_time, h)
        ch = replace(self.channel, outer=OuterWall("diffuse", self.kT), kT_top=self.kT, kT=self.kT,
                     u_top=0.0, kT_profile=None)
        object.__setattr__(self, "channel", ch)



def run_equilibrium(demo: EquilibriumDemo, boundary_force, progress: bool = False, callback=None,
                    md_zone=MDZone) -> dict:
    """Run :class:`EquilibriumDemo`; mean density and temperature of MD interior, band and SPH.

    ``callback(ch)`` (optional) runs after every coupling step of the averaging blocks
    (``examples/coupled_equilibrium.py`` records the ghost noise with it).  ``md_zone``: the
    MD engine (:class:`coupling.channel.CoupledChannel`).
    """
    p = demo.channel
    with closing(CoupledChannel(p, boundary_force, md_zone=md_zone)) as ch:
        with _progress(demo.steps, "coupled equilibrium", progress) as bar:
            ch.run(int(round(demo.warmup / p.h)), bar=bar)
            res = run_blocks(ch, demo.blocks, demo.block_time, bar, callback=callback)
        balance = ch.balance()
    md, sph = res["md"], res["sph"]
    lo = p.band[0]
    regions = {"MD interior": (md, (md["y"] >= boundary_force.d_max + 1.0) & (md["y"] < lo)),
               "MD band (ghost rows)": (md, (md["y"] >= lo) & (md["y"] < p.y_interface)),
               "MD buffer": (md, (md["y"] >= p.y_interface) & (md["y"] < ch.md.y_edge - boundary_force.d_max)),
               "SPH next to the interface": (sph, sph["y"] < p.y_interface + p.dr),
               "SPH interior": (sph, (sph["y"] >= p.y_interface + p.dr) & (sph["y"] <= p.y_top - p.dr))}
    values, lines = {}, []
    for name, (zone, sel) in regions.items():
        rho, rho_e = mean_err(np.nanmean(zone["rho"][:, sel], axis=1))
        kT, kT_e = mean_err(np.nanmean(zone["kT"][:, sel], axis=1))
        values[name] = {"rho": float(rho), "rho_err": float(rho_e), "kT": float(kT), "kT_err": float(kT_e)}
        lines.append(f"{name:28s} rho {rho:.4f} +- {rho_e:.4f}   kT {kT:.4f} +- {kT_e:.4f}")
    rhos = [v["rho"] for v in values.values()]
    kTs = [v["kT"] for v in values.values()]
    spread_rho = (max(rhos) - min(rhos)) / np.mean(rhos)
    spread_kT = (max(kTs) - min(kTs)) / np.mean(kTs)
    lines.append(f"largest difference between regions: rho {100 * spread_rho:.2f}%, kT {100 * spread_kT:.2f}% "
                 f"(goal: 2%)")
    d = md["rho"].mean(0)
    edge = (md["y"] > ch.md.y_edge - 1.0) & (md["y"] <= ch.md.y_edge)
    dip = float(np.nanmin(d[edge]) / values["MD interior"]["rho"]) if edge.any() else np.nan
    lines.append(f"density of the last sigma below the band edge / interior: {dip:.3f} (the near-interface dip)")
    return {"kind": "equilibrium", "demo": demo.todict(),
            "values": {"regions": values, "spread_rho": spread_rho, "spread_kT": spread_kT, "dip": dip},
            "summary": lines, "md": _profile_summary(md), "sph": _profile_summary(sph),
            "flux_blocks": res["flux"], "ledger": ch.ledger, "balance": balance,
            "geometry": _geometry(ch)}
