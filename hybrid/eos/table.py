"""EOS table files: state points, fits and provenance in one HDF5 file.

Layout ``hybrid-eos-table/1`` (h5py; all quantities in reduced units)::

    /                      attrs: layout = "hybrid-eos-table/1", created (UTC, ISO 8601),
                           the grid and run settings that identify the table:
                           rho (array), kT (array), n, steps, equil, dt, seed (base seed),
                           engine, sample_every, and seed_rule (how point seeds are derived)
    /points/<column>       one 1-D dataset per column, one row per finished state point,
                           rows in the order the points finished:
                           rho, kT, N, steps, equil, dt, seed (the point's own seed), engine,
                           sample_every, P, P_err, E, E_err, PE, PE_err, P_E_corr
                           (correlation of the errors of the means of P and E),
                           seconds (run time), finished (UTC), run (index into /runs)
    /runs/<k>              attrs: provenance of the k-th invocation that wrote to the table:
                           utc, command_line, hybrid, git_revision, python, numpy, numba,
                           h5py, hdf5, lammps, platform
    /fit                   attrs: run, utc, n_points, rho_range, kT_range, e_range
    /fit/<form>            form = PV_N, kT, e; datasets coef (5), cov (5, 5), residuals (n)
                           in standard errors and sigma (n) the effective standard deviations;
                           attrs form, formula, chi2, dof, iterations, paper (coefficients)

``P`` includes the kinetic part, ``E`` and ``PE`` are per particle (see
:mod:`hybrid.eos.point`); ``*_err`` are block-averaged standard errors.

Crash safety: every change (a new point, a run record, the fit) is written to a
copy of the table (``.<name>.<pid>.tmp`` beside it), flushed to disk and renamed
over the table with :func:`os.replace`, which is atomic.  The file on disk is
therefore always a complete table: a run killed at any moment loses at most the
points still running, and the rerun finds every finished point.  One writer per
table at a time.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from hybrid.core.atomic import h5_edit
from hybrid.eos.fit import FORMS, QuadraticFit, eos_from_fits, paper_coefficients
from hybrid.provenance import utc_now
from sph.eos import QuadraticEOS

LAYOUT = "hybrid-eos-table/1"

#: Root attributes that identify a table's grid and run settings.
GRID_KEYS = ("rho", "kT", "n", "steps", "equil", "dt", "seed", "engine", "sample_every")

_FLOAT, _INT, _STR = "f8", "i8", h5py.string_dtype()
#: Point columns and their HDF5 types.
POINT_COLUMNS = {
    "rho": _FLOAT, "kT": _FLOAT, "N": _INT, "steps": _INT, "equil": _INT, "dt": _FLOAT,
    "seed": _INT, "engine": _STR, "sample_every": _INT,
    "P": _FLOAT, "P_err": _FLOAT, "E": _FLOAT, "E_err": _FLOAT, "PE": _FLOAT, "PE_err": _FLOAT,
    "P_E_corr": _FLOAT, "seconds": _FLOAT, "finished": _STR, "run": _INT,
}
#: Columns that identify a state point: a stored point with the same key is not rerun.
KEY_COLUMNS = ("rho", "kT", "N", "steps", "equil", "dt", "seed", "engine", "sample_every")


def point_key(row: dict) -> tuple:
    """Identity of a state point (see :data:`KEY_COLUMNS`)."""
    return tuple(str(row[k]) if k == "engine" else float(row[k]) for k in KEY_COLUMNS)


@dataclass(frozen=True)
class EOSTable:
    """A table read from disk (see the module docstring for the layout)."""

    path: str
    grid: dict
    points: dict
    fits: dict
    fit_info: dict
    runs: tuple
    created: str

    def __len__(self) -> int:
        return int(self.points["rho"].size)

    @property
    def n_grid(self) -> int:
        return len(self.grid["rho"]) * len(self.grid["kT"])

    @property
    def complete(self) -> bool:
        return len(self) == self.n_grid

    def keys(self) -> set:
        return {point_key(self.row(i)) for i in range(len(self))}

    def row(self, i: int) -> dict:
        return {k: v[i] for k, v in self.points.items()}

    def eos(self) -> QuadraticEOS:
        """The fitted :class:`sph.eos.QuadraticEOS`, valid over the table's rho and e ranges."""
        if not self.fits:
            raise ValueError(f"{self.path}: table has no fit yet ({len(self)} of {self.n_grid} points); "
                             "rerun 'hybrid eos table' with the same arguments to finish it")
        info = self.fit_info
        return eos_from_fits(self.fits, info["rho_range"], info["e_range"], name=f"table {Path(self.path).name}")


def _attr(value):
    return value.decode() if isinstance(value, bytes) else value


def _read_group_attrs(g) -> dict:
    out = {}
    for k, v in g.attrs.items():
        v = _attr(v)
        out[k] = v.tolist() if isinstance(v, np.ndarray) else (v.item() if isinstance(v, np.generic) else v)
    return out


def read_table(path) -> EOSTable:
    """Read and validate a table; one-line ``FileNotFoundError``/``ValueError`` if it is not a readable one."""
    path = str(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    if os.path.isdir(path) or not h5py.is_hdf5(path):
        raise ValueError(f"{path}: not an EOS table (not an HDF5 file)")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        reason = str(exc).split("(", 1)[-1].rstrip(")") if "(" in str(exc) else str(exc)
        raise ValueError(f"{path}: cannot be read as HDF5 ({reason}): a truncated or damaged file") from None
    with f:
        layout = _attr(f.attrs.get("layout"))
        if layout is None:
            raise ValueError(f"{path}: not an EOS table (no 'layout' attribute)")
        if layout != LAYOUT:
            raise ValueError(f"{path}: table layout {layout!r} is not supported; this version reads {LAYOUT!r}")
        try:
            grid = {k: _attr(f.attrs[k]) for k in GRID_KEYS}
            grid.update({k: v.item() for k, v in grid.items() if isinstance(v, np.generic)})
            grid["rho"] = tuple(np.asarray(grid["rho"], dtype=float).tolist())
            grid["kT"] = tuple(np.asarray(grid["kT"], dtype=float).tolist())
            points = {}
            for k in POINT_COLUMNS:
                col = f["points"][k][()]
                points[k] = col.astype(str) if col.dtype == object else col
            lengths = {v.size for v in points.values()}
            if len(lengths) != 1:
                raise KeyError(f"point columns of unequal length {sorted(lengths)}")
            runs = tuple(_read_group_attrs(f["runs"][k]) for k in sorted(f["runs"], key=int))
            fits, fit_info = {}, {}
            if "fit" in f:
                fit_info = _read_group_attrs(f["fit"])
                for form, (key, _) in FORMS.items():
                    g = f["fit"][key]
                    fits[form] = QuadraticFit(form, g["coef"][()], g["cov"][()], g["residuals"][()],
                                              g["sigma"][()], float(g.attrs["chi2"]), int(g.attrs["dof"]),
                                              int(g.attrs["iterations"]))
            created = _attr(f.attrs["created"])
        except KeyError as exc:
            raise ValueError(f"{path}: half-written or damaged EOS table ({exc.args[0]})") from None
    return EOSTable(path, grid, points, fits, fit_info, runs, created)


def _grid_differences(stored: dict, grid: dict) -> list[str]:
    diffs = []
    for k in GRID_KEYS:
        a, b = stored[k], grid[k]
        same = np.array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float)) if k in ("rho", "kT") else a == b
        if not same:
            diffs.append(f"{k} {a!r} here, {b!r} asked")
    return diffs


def _add_run(f, prov: dict) -> int:
    runs = f.require_group("runs")
    k = len(runs)
    g = runs.create_group(str(k))
    for key, val in prov.items():
        g.attrs[key] = val
    return k


def open_for_grid(path, grid: dict, prov: dict) -> tuple[EOSTable, int]:
    """Create the table for ``grid`` or reopen an existing table of the same grid.

    Returns the table as it is on disk and the index of this invocation's run
    record.  An existing file that is not a table of exactly this grid and run
    settings is refused (``ValueError``) and left untouched.
    """
    path = Path(path)
    grid = {k: grid[k] for k in GRID_KEYS}
    if path.exists():
        table = read_table(path)
        diffs = _grid_differences(table.grid, grid)
        if diffs:
            raise ValueError(f"{path}: holds a table of another grid or run settings ({'; '.join(diffs)}); "
                             "refusing to overwrite it, choose another --out")
        with h5_edit(path) as f:
            run = _add_run(f, prov)
        return read_table(path), run
    if not path.parent.is_dir():
        raise FileNotFoundError(f"{path}: directory {path.parent} does not exist")
    with h5_edit(path, new=True) as f:
        f.attrs["layout"] = LAYOUT
        f.attrs["created"] = prov["utc"]
        for k in GRID_KEYS:
            f.attrs[k] = np.asarray(grid[k], dtype=float) if k in ("rho", "kT") else grid[k]
        f.attrs["seed_rule"] = ("point seed = 1 + (SeedSequence(entropy=seed, spawn_key=(round(1e6 rho), "
                                "round(1e6 kT))).generate_state(1)[0] mod 2^30)")
        pts = f.create_group("points")
        for k, dtype in POINT_COLUMNS.items():
            pts.create_dataset(k, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(64,))
        run = _add_run(f, prov)
    return read_table(path), run


def append_point(path, record: dict, run: int) -> None:
    """Store one finished state point (atomically; see the module docstring)."""
    row = dict(record, finished=utc_now(), run=run)
    missing = set(POINT_COLUMNS) - set(row)
    if missing:
        raise KeyError(f"point record lacks {sorted(missing)}")
    with h5_edit(Path(path)) as f:
        pts = f["points"]
        n = pts["rho"].shape[0]
        for k in POINT_COLUMNS:
            pts[k].resize((n + 1,))
            pts[k][n] = row[k]


def write_fits(path, fits: dict[str, QuadraticFit], run: int, table: EOSTable) -> None:
    """Store the fits of all of ``table``'s points (replacing an earlier fit)."""
    pts = table.points
    with h5_edit(Path(path)) as f:
        if "fit" in f:
            del f["fit"]
        g = f.create_group("fit")
        g.attrs["run"] = run
        g.attrs["utc"] = utc_now()
        g.attrs["n_points"] = len(table)
        for name, key in (("rho", "rho"), ("kT", "kT"), ("e", "E")):
            g.attrs[f"{name}_range"] = [float(pts[key].min()), float(pts[key].max())]
        for form, (key, formula) in FORMS.items():
            fit = fits[form]
            h = g.create_group(key)
            for name in ("coef", "cov", "residuals", "sigma"):
                h.create_dataset(name, data=getattr(fit, name))
            h.attrs.update({"form": form, "formula": formula, "chi2": fit.chi2, "dof": fit.dof,
                            "iterations": fit.iterations, "paper": paper_coefficients(form)})


def load_eos(path) -> QuadraticEOS:
    """The SPH equation of state fitted in the table at ``path``."""
    return read_table(path).eos()
