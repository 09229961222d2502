"""HDF5 output of a test-flow run: snapshots, sampled series, the whole config and provenance.

Layout ``hybrid-flow/1`` (h5py, reduced units; positions in the engine's frame, so
that a resumed run restarts from bit-identical numbers: the bottom wall surface is
at ``y = y0``, the user's height is ``x[:, 1] - y0``)::

    /                   attrs: layout, case, config_toml (the case file's text),
                        config (JSON of the checked config), params (JSON of the
                        engine's SPHParams), reference (JSON of the continuum numbers,
                        hybrid.flows.cases.reference_numbers), y0 (engine y of the
                        bottom wall), dt, created
    /static             m, boundary, kT_wall (n,); attrs box (lengths), periodic
    /snapshots/<step>   9-digit step: x, v (n, 2), e, rho, kT, P (n,);
                        attrs step, t
    /series             t, step, kinetic, internal, vmax, Nu (k,): fluid totals every
                        sample_every steps (Nu is NaN without a temperature difference)
    /runs/<k>           attrs: provenance of the k-th invocation (hybrid.provenance.provenance:
                        utc, command_line, versions, git revision) and start_step

Crash safety: every snapshot is written to a copy of the file, flushed and renamed
over it with :func:`os.replace` (atomic), so the file always holds complete
snapshots only; an interrupted run resumes from the last one.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from hybrid.core.atomic import h5_edit

LAYOUT = "hybrid-flow/1"
SERIES = ("t", "step", "kinetic", "internal", "vmax", "Nu")
FIELDS = ("x", "v", "e", "rho", "kT", "P")


def _json(obj) -> str:
    return json.dumps(obj, default=lambda o: o.tolist() if hasattr(o, "tolist") else float(o))


def create(path, flow, config_text: str) -> None:
    """A new file holding the static data and config of ``flow`` (a :class:`~hybrid.flows.cases.Flow`)."""
    path = Path(path)
    st = flow.state
    with h5_edit(path, new=True) as f:
        f.attrs.update({"layout": LAYOUT, "case": flow.cfg.case, "config_toml": config_text,
                        "config": _json(flow.cfg.todict()), "params": _json(flow.params.todict()),
                        "reference": _json(flow.reference), "y0": flow.y0, "dt": flow.cfg.run.dt})
        g = f.create_group("static")
        g["m"], g["boundary"], g["kT_wall"] = st.m, st.boundary, st.kT_wall
        g.attrs["box"], g.attrs["periodic"] = st.box.lengths, st.box.periodic
        f.create_group("snapshots")
        s = f.create_group("series")
        for key in SERIES:
            s.create_dataset(key, data=np.zeros(0), maxshape=(None,))
        f.create_group("runs")


def stored_config(path) -> dict:
    with h5py.File(path, "r") as f:
        if f.attrs.get("layout") != LAYOUT:
            raise ValueError(f"out: {path} is not a {LAYOUT} file")
        return json.loads(f.attrs["config"])


def add_run(path, provenance: dict, start_step: int) -> None:
    with h5_edit(Path(path)) as f:
        g = f["runs"].create_group(str(len(f["runs"])))
        g.attrs.update({k: str(v) for k, v in provenance.items()})
        g.attrs["start_step"] = start_step


def write_snapshot(path, flow, fields, series: dict) -> None:
    """Append the current state of ``flow`` (with its ``fields``) and the series up to now."""
    st = flow.state
    with h5_edit(Path(path)) as f:
        g = f["snapshots"].create_group(f"{st.step:09d}")
        for key, val in zip(FIELDS, (st.x, st.v, st.e, fields.rho, fields.kT, fields.P)):
            g.create_dataset(key, data=np.asarray(val, dtype=np.float64))
        g.attrs["step"], g.attrs["t"] = st.step, st.t
        for key in SERIES:
            d = f["series"][key]
            d.resize((len(series[key]),))
            d[...] = np.asarray(series[key], dtype=np.float64)


class Run:
    """Read access to a run file (plots and analysis read files only)."""

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.is_file() or not h5py.is_hdf5(self.path):
            raise ValueError(f"out: {self.path} is not an HDF5 file")
        with h5py.File(self.path, "r") as f:
            if f.attrs.get("layout") != LAYOUT:
                raise ValueError(f"out: {self.path} is not a {LAYOUT} file")
            self.case = str(f.attrs["case"])
            self.config = json.loads(f.attrs["config"])
            self.config_toml = str(f.attrs["config_toml"])
            self.params = json.loads(f.attrs["params"])
            self.reference = json.loads(f.attrs["reference"])
            self.y0, self.dt = float(f.attrs["y0"]), float(f.attrs["dt"])
            self.m = f["static/m"][...]
            self.boundary = f["static/boundary"][...]
            self.kT_wall = f["static/kT_wall"][...]
            self.box = f["static"].attrs["box"][...]
            self.steps = sorted(int(k) for k in f["snapshots"])
            self.times = np.array([float(f["snapshots"][f"{s:09d}"].attrs["t"]) for s in self.steps])
            self.series = {k: f["series"][k][...] for k in SERIES}
            self.runs = [dict(f["runs"][k].attrs) for k in sorted(f["runs"], key=int)]

    @property
    def fluid(self) -> np.ndarray:
        return ~self.boundary

    def snapshot(self, step: int | None = None) -> dict:
        """Arrays of one snapshot (default: the last), plus ``step`` and ``t``."""
        if not self.steps:
            raise ValueError(f"out: {self.path} holds no snapshot")
        step = self.steps[-1] if step is None else step
        with h5py.File(self.path, "r") as f:
            g = f["snapshots"][f"{step:09d}"]
            out = {k: g[k][...] for k in FIELDS}
            out["step"], out["t"] = int(g.attrs["step"]), float(g.attrs["t"])
        return out

    def nearest(self, t: float) -> dict:
        """The snapshot closest in time to ``t``."""
        return self.snapshot(self.steps[int(np.argmin(np.abs(self.times - t)))])
