"""extxyz output via ASE round-trips positions, velocities, box and extra fields."""

import ase.io
import numpy as np

from hybrid.atomsio import write_extxyz
from md import lattice_state


def test_extxyz_round_trip(tmp_path):
    st = lattice_state(100, 1.0, 1.0, seed=2)
    path = tmp_path / "frames.xyz"
    rho = np.linspace(0.9, 1.1, st.n)
    write_extxyz(str(path), st.x, st.box.lengths, st.box.periodic, st.v, st.m, info={"step": 0},
                 rho=rho)
    write_extxyz(str(path), st.x + 0.1, st.box.lengths, st.box.periodic, st.v, st.m, append=True,
                 info={"step": 10}, rho=rho)
    frames = ase.io.read(str(path), index=":")
    assert len(frames) == 2 and frames[1].info["step"] == 10
    a = frames[0]
    np.testing.assert_allclose(a.positions[:, :2], st.x, atol=1e-8)
    np.testing.assert_allclose(a.positions[:, 2], 0.0)
    np.testing.assert_allclose(a.get_velocities()[:, :2], st.v, rtol=1e-7, atol=1e-8)
    np.testing.assert_allclose(np.diag(a.cell)[:2], st.box.lengths, rtol=1e-12)
    assert list(a.pbc) == [True, True, False]
    np.testing.assert_allclose(a.arrays["rho"], rho, rtol=1e-8)
