"""Run a test flow: RK4 segments between snapshots, sampled series, checkpoint and resume.

The run is cut into segments that end at the snapshot steps (every
``snapshot_every`` steps, at each ``[analysis] times`` and at the last step).  Every
segment starts a fresh :class:`sph.SPHSimulation` from the state, so a run resumed
from a snapshot repeats the uninterrupted run bit for bit (same neighbour lists,
same summation order).  ``run_flow`` on an existing output file continues from its
last snapshot, after checking that the file was written for the same config
(``[run] steps`` may differ).  A blow-up (:class:`sph.SPHUnstable`: non-finite
numbers or a particle jumping more than ``dr/2``) raises :class:`FlowUnstable`
naming the step, with advice; the file keeps every snapshot written before it.
"""

from __future__ import annotations

import shlex
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hybrid.core.progress import progress_bar
from sph.state import unpack

from . import analytic, cases, output
from .config import FlowConfig


class FlowUnstable(RuntimeError):
    """The run blew up; the message names the step, the last good snapshot and what to change."""


@dataclass
class RunResult:
    path: Path
    start_step: int
    end_step: int
    seconds: float


def checkpoints(cfg: FlowConfig, steps: int) -> list[int]:
    """Snapshot steps of a run of ``steps`` steps (0 included)."""
    every = cfg.run.snapshot_every
    marks = set(range(0, steps + 1, every)) | {steps}
    marks |= {int(round(t / cfg.run.dt)) for t in cfg.analysis.times if round(t / cfg.run.dt) <= steps}
    return sorted(marks)


def _same_config(stored: dict, cfg: FlowConfig) -> list[str]:
    """Keys (``[table] key``) whose values differ, ``[run] steps`` excepted."""
    new = cfg.todict()
    diffs = []
    for table in sorted(set(stored) | set(new)):
        a, b = stored.get(table), new.get(table)
        if table == "run":
            a = {k: v for k, v in (a or {}).items() if k != "steps"}
            b = {k: v for k, v in (b or {}).items() if k != "steps"}
        if a != b:
            if isinstance(a, dict) and isinstance(b, dict):
                diffs += [f"[{table}] {k}" for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
            else:
                diffs.append(table)
    return diffs


def _sampler(flow):
    """Fluid totals of a simulation; Nu (volume average) when the walls differ in temperature."""
    ref = flow.reference
    fl = flow.state.fluid
    m = flow.state.m[fl]
    dT = ref["dT"]
    area = ref["width"] * ref["H"]

    def sample(sim) -> dict:
        tot = sim.system.totals(sim.y)
        v = unpack(sim.y, sim.system.n, sim.system.dim)[1][fl]
        nu = np.nan
        if flow.cfg.case == "rayleigh_benard" and dT != 0:
            f = sim.fields()
            h = f.e[fl] + f.P[fl] / f.rho[fl]
            nu = analytic.nusselt(m, v[:, 1], h, area, ref["H"], ref["kappa_conduction"], dT)
        return {"t": sim.state.t, "step": sim.state.step, "kinetic": tot["kinetic"],
                "internal": tot["internal"], "vmax": float(np.sqrt(np.max(np.sum(v * v, axis=1)))),
                "Nu": nu}
    return sample


def run_flow(cfg: FlowConfig, out, steps: int | None = None, progress: bool = True,
             command_line: str | None = None, config_text: str | None = None) -> RunResult:
    """Run (or continue) the flow ``cfg`` to ``steps`` steps (default ``[run] steps``), writing ``out``."""
    import time

    from hybrid.provenance import provenance
    from sph import SPHSimulation, SPHUnstable

    name = Path(cfg.source).name
    target = cfg.run.steps if steps is None else int(steps)
    if target < 1:
        raise ValueError(f"steps: must be >= 1, got {target}")
    out = Path(out)
    flow = cases.build(cfg)
    st, dt = flow.state, cfg.run.dt
    series = {k: [] for k in output.SERIES}
    if out.exists():
        diffs = _same_config(output.stored_config(out), cfg)
        if diffs:
            raise ValueError(f"out: {out} was written for a different configuration ({', '.join(diffs)}); "
                             f"choose another --out or delete the file")
        run = output.Run(out)
        if run.steps:
            snap = run.snapshot()
            st.x, st.v, st.e = snap["x"], snap["v"], snap["e"]
            st.step, st.t = snap["step"], snap["t"]
            keep = run.series["step"] <= st.step
            series = {k: list(run.series[k][keep]) for k in output.SERIES}
    else:
        if config_text is None:
            config_text = Path(cfg.source).read_text() if Path(cfg.source).is_file() else ""
        output.create(out, flow, config_text)
    start = st.step
    try:
        SPHSimulation(st.copy(), flow.params, dt, check_dt=cfg.run.check_dt and start == 0)
    except ValueError as exc:
        raise ValueError(f"{name}: [run] {exc.args[0]}") from None
    if start == 0 and not output.Run(out).steps:
        output.write_snapshot(out, flow, SPHSimulation(st.copy(), flow.params, dt, check_dt=False).fields(),
                              series)
    if start >= target:
        return RunResult(out, start, start, 0.0)
    output.add_run(out, provenance(command_line if command_line is not None else shlex.join(sys.argv)),
                   start)
    sample = _sampler(flow)
    every = cfg.run.sample_every
    t0 = time.perf_counter()
    bar = progress_bar(target, f"{cfg.case} N={st.fluid.sum()}", "step", progress, initial=start)
    last_good = start
    try:
        for mark in [c for c in checkpoints(cfg, target) if c > start]:
            sim = SPHSimulation(st, flow.params, dt, check_dt=False)
            seg_start = st.step
            while st.step < mark:
                sim.step()
                bar.update(1)
                if st.step % every == 0:
                    for k, val in sample(sim).items():
                        series[k].append(val)
            sim.sync()
            output.write_snapshot(out, flow, sim.fields(), series)
            last_good = st.step
    except SPHUnstable as exc:
        raise FlowUnstable(
            f"{exc.args[0].split(';')[0]}; the snapshots up to step {last_good} are kept in {out}; "
            f"reduce [run] dt (stable estimate {sim.limit.dt:.4g} at step {seg_start}) or raise the "
            f"viscosity, and write a new output file") from None
    finally:
        bar.close()
    return RunResult(out, start, st.step, time.perf_counter() - t0)
