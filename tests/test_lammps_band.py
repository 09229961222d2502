"""The solid handshake's atoms in LAMMPS (``hybrid.lammps.band``, issue 16) against the native engine.

At kT = 0 the band has no random numbers, and with ``pair_style lepton`` LAMMPS's pair forces are the
native ones to round-off; the correction of the weighted pairs and the effective mass are the native
kernels on the coupled atoms.  So the LAMMPS band (in this process, and under ``mpirun -np 2`` with the
atoms spread over two ranks) must follow the native trajectory, and its ledger must close as the native
one does, up to round-off: (a) a wave packet through the top coupling zone of the small periodic band
(tests/mpi_runs.py ``band``), (b) the patch test's forces on the band under a uniform strain of 1e-7
(``patch``), (c) the quick coupled crack's band at half length (free ends, the seed
crack's cut pairs, the grips' drive; ``crack``).  In this process the crack band is also resumed
half-way from its saved state (:meth:`hybrid.coupled_crack.CoupledSeedRun.get_state`) in a new LAMMPS
instance: at kT = 0 the continuation stays on the trajectory to round-off (at kT > 0 it is statistical,
as LAMMPS's lists and per-rank order are rebuilt and the bath's noise goes on from the band's generator).

Tolerances.  Positions: 1e-10 sigma absolute (measured 2.7e-13 for the packet of amplitude 1e-4 after
20 SPH steps, 2.5e-13 for the crack band after 40, at 1 and 2 ranks); a single pair left uncorrected
moves its atoms by dt^2 F ~ 1e-5 in one step.  Energy changes: 3e-13 of the band's total energy |E|
(sums over some 10^4 pairs in another order: measured up to 3.4e-14 |E| for the crack band, 4.7e-15 |E|
for the packet's).  The books of work and absorbed energy (differences of kinetic energies): 1e-10 of the
packet's kinetic energy (measured 2e-12), 1e-12 of the crack's largest work (measured 2e-14), as the
grips' stress of its largest value.
"""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from hybrid.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parent))
import mpi_runs  # noqa: E402
from test_mpi import mpi, one_json  # noqa: E402

OPTS = {"steps": 20, "max_strain": 0.0015}


@pytest.fixture(scope="module")
def native():
    return mpi_runs.solid({"engine": "native", **OPTS})


@pytest.fixture(scope="module", params=[1, 2], ids=["1 rank", "2 ranks"])
def lammps(request):
    opts = {"engine": "lammps", "style": "lepton", **OPTS}
    if request.param == 1:
        return mpi_runs.solid({**opts, "resume_after": 1})
    return one_json(mpi(2, "tests/mpi_runs.py", "solid", json.dumps(opts)))


def close(a, b, tol, name):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape and np.abs(a - b).max() <= tol, (name, np.abs(a - b).max(), tol)


def test_lammps_band_follows_the_native_wave_packet(native, lammps):
    """The packet's band: atoms, their velocities and the SPH's state on the native trajectory; the
    ledger's work, absorbed energy and residual as the native ones."""
    nat, lam = native["band"], lammps["band"]
    assert lam["atoms"] == nat["atoms"] and 0 < lam["coupled"] < lam["atoms"]
    close(lam["x"], nat["x"], 1e-10, "x")
    close(lam["v"], nat["v"], 1e-8, "v")  # velocities of the packet ~1e-4 omega: 1e-10 / dt
    close(lam["y"], nat["y"], 1e-10, "SPH state")
    for key in ("dE", "delta_int", "delta_md", "residual"):
        close(lam["ledger"][key], nat["ledger"][key], 3e-13 * abs(nat["energy"]["total"]), key)
    for key in ("work", "absorbed"):
        close(lam["ledger"][key], nat["ledger"][key], 1e-10 * nat["energy0"]["md_kinetic"], key)
    assert nat["ledger"]["absorbed"] > 0  # the damping took part


def test_lammps_band_patch_forces_are_the_native_ones(native, lammps):
    """Uniform uniaxial strain and shear 1e-7: the net force on the coupling zone below 1e-6 sigma L_x (the
    issue's bound) and, with what the coupling adds and the largest single force, the native figures within
    1e-8 sigma L_x: the round-off of the zone's forces (its atoms' pair forces, O(1) each, against
    sigma L_x = 3e-5; measured differences up to 2.7e-9)."""
    for mode, comp in (("uniaxial", 1), ("shear", 0)):
        nat, lam = native["patch"][mode], lammps["patch"][mode]
        assert abs(lam["net"][comp]) < 1e-6, (mode, lam["net"])
        close(lam["net"], nat["net"], 1e-8, f"{mode} net")
        close(lam["coupling"], nat["coupling"], 1e-8, f"{mode} coupling")
        close(lam["max_particle"], nat["max_particle"], 1e-8, f"{mode} max_particle")


def test_lammps_band_follows_the_native_coupled_crack(native, lammps):
    """The coupled crack's band under load (at 1 rank resumed after its first sample): grip stress, books
    and atoms as natively; its ledger closes the same way: the integrators' row delta_int below 1e-4 of W (measured
    7.5e-6 natively), the residual W - dE - A - delta_int below the issue's 1e-6 of W (3.0e-12 natively)."""
    nat, lam = native["crack"], lammps["crack"]
    assert lam["atoms"] == nat["atoms"] and len(lam["t"]) == len(nat["t"]) >= 2
    close(lam["final_x"], nat["final_x"], 1e-10, "atoms")
    close(lam["stress"], nat["stress"], 1e-12 * np.abs(nat["stress"]).max(), "stress")
    for key in ("work", "absorbed"):
        close(lam[key], nat[key], 1e-12 * np.abs(nat["work"]).max(), key)
    for key in ("dE", "delta_int", "residual"):
        close(lam[key], nat[key], 3e-13 * abs(nat["energy"]), key)
    for res in (nat, lam):
        assert abs(res["delta_int"][-1]) < 1e-4 * res["work"][-1]
        assert np.abs(res["residual"]).max() < 1e-6 * np.abs(res["work"]).max()  # the bound (3.0e-12 natively)


@pytest.mark.parametrize("demo,extra", [("wave-transmission", []), ("coupled-crack", []), ("solid-patch", [])])
def test_engine_switch_bad_input_is_one_line_exit_2(tmp_path, capsys, demo, extra):
    """An unknown engine is one line naming --engine, exit 2, before any run."""
    assert main(["demo", demo, "--engine", "gromacs", *extra, "--out", str(tmp_path / "x.h5")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "engine" in err[0] and "gromacs" in err[0], err
