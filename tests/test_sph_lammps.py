r"""Section 7 against LAMMPS: the isentropic SPH gas is MD with ``pair_style table`` of 2 K m^2 w(r).

LAMMPS's linear table (:mod:`hybrid.lammps.md`: 2000 points uniform in :math:`r^2`,
linear interpolation of :math:`F/r`) is modelled exactly by
:func:`hybrid.lammps.md.table_model`, so the force on atom ``i`` may differ from the
exact (SPH) one by at most :math:`\sum_j |F_\mathrm{table}(r_{ij}) - F(r_{ij})|` over its
neighbours.  For Lucy's function with ``dr = 2.5`` and ``A = 4`` that pair error is
below 1.4e-6 (2e-6 of the largest pair force) for ``r > 0.55``.
"""

import numpy as np
import pytest

pytest.importorskip("lammps")

from hybrid.core.neighbours import build_half_list, pair_displacements  # noqa: E402
from hybrid.lammps.md import build_lammps, lammps_compute, table_model  # noqa: E402
from hybrid.core.kernels import WeightFunction  # noqa: E402
from md import MDState, Simulation, VelocityVerlet  # noqa: E402
from md.potentials import WeightFunctionPotential  # noqa: E402
from sph import IsentropicGas, SPHParams, SPHState, SPHSystem  # noqa: E402
from test_sph_md_equivalence import DR, K, M, gas  # noqa: E402


def table_bound(pot, x, box):
    """Per-atom bound sum_j |F_table(r_ij) - F(r_ij)| of LAMMPS's table force error."""
    nl = build_half_list(x.copy(), box.lengths, box.periodic, pot.r_cut)
    r = np.linalg.norm(pair_displacements(x, box.lengths, *nl), axis=1)
    err = np.abs(table_model(pot, r)[1] - pot(r)[1])
    i = np.repeat(np.arange(len(x)), np.diff(nl[0]))
    return np.bincount(i, err, len(x)) + np.bincount(nl[1], err, len(x))


def test_forces_equal_lammps_table_within_the_bound():
    x, v, box = gas(2)
    pot = WeightFunctionPotential(2 * K * M * M, DR, "lucy", 2)
    state = SPHState(x, v, 1.0, M, box)
    accel = SPHSystem(state, SPHParams(WeightFunction("lucy", DR, 2), IsentropicGas(K))).fields(
        state.pack()).accel
    u, force, _ = lammps_compute(MDState(x.copy(), v.copy(), np.full(len(x), M), box), pot, "table")
    bound = table_bound(pot, box.wrap(x), box)
    err = np.linalg.norm(force - M * accel, axis=1)
    assert np.all(err <= bound + 1e-12), (err.max(), bound.max())
    assert err.max() > 0  # the table really was used


def test_lammps_nve_run_follows_native_md():
    """250 velocity-Verlet steps (t = 5) of a cold lattice (v = 0.1, no pair closer than 0.55):
    LAMMPS and the native engine differ by less than the first-order response to the table
    error, 1/2 t^2 max_i sum_j |dF_ij| / m (no chaotic amplification at this temperature)."""
    x, v, box = gas(2, speed=0.1, jitter=0.05)
    pot = WeightFunctionPotential(2 * K * M * M, DR, "lucy", 2)
    dt, steps = 0.02, 250
    lmp = build_lammps(MDState(x.copy(), v.copy(), np.full(len(x), M), box), pot, "table", dt=dt)
    try:
        lmp.commands_list(["fix nve all nve", f"run {steps}"])
        xl = np.ctypeslib.as_array(lmp.gather_atoms("x", 1, 3)).reshape(-1, 3)[:, :2].copy()
    finally:
        lmp.close()
    native = Simulation(MDState(x.copy(), v.copy(), np.full(len(x), M), box), pot, VelocityVerlet(dt))
    native.run(steps, sample_every=10, segment=steps)
    dx = native.state.x - xl
    dx -= box.lengths * np.round(dx / box.lengths)
    t = dt * steps
    bound = 0.5 * t * t * table_bound(pot, native.state.x, box).max() / M
    assert np.abs(dx).max() < bound, (np.abs(dx).max(), bound)
    assert np.abs(native.state.x - box.wrap(x)).max() > 0.05  # the atoms did move
