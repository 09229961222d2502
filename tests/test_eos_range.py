"""The paper EOS's declared range against the MD, and the coupled-heat demo's ghost states inside it.

The paper fits its quadratic forms "in the vicinity of" rho = kT = 1 without a range.  The range
that :class:`sph.eos.QuadraticEOS` declares for it (beyond which, by more than half its width, an
evaluation warns) is where the MD measures the forms to hold.  The coupled-heat demo's ghosts start
from the MD's samples of about 20 atoms each; their temperatures spread by about 0.13 about the
MD's, and over a run reach kT 0.6-1.65, which the earlier range (rho, kT in [0.9, 1.1]) called far
outside the fit.
"""

import warnings

import numpy as np
import pytest

from hybrid.eos.point import PointParams, run_state_point
from sph.eos import PAPER, QuadraticEOS


@pytest.mark.parametrize("rho, kT, end", [(0.85, 0.8, 0), (1.15, 1.4, 1)])
def test_declared_range_is_where_the_md_holds_the_paper_forms(rho, kT, end):
    """Isokinetic MD (N = 400, 2e4 steps) at the range's corners: E/N is the declared e bound (to
    4 SE + 0.005, half its last digit), and the paper's forms at the MD's (rho, E/N) give the MD's
    kT to 0.015 and its pressure to 2% (the N = 400 table over the range: 0.013 and 1.6%)."""
    sp = run_state_point(PointParams(rho=rho, kT=kT, n=400, steps=20_000, equil=4_000, seed=3))
    assert abs(sp.E - PAPER.e_range[end]) < 4 * sp.E_err + 0.005
    assert PAPER.rho_range[end] == rho
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a corner is inside the declared range
        kT_fit = float(PAPER.temperature(rho, sp.E))
        P_fit = float(PAPER.pressure(rho, sp.E))
    assert abs(kT_fit - kT) < 0.015
    assert abs(P_fit / sp.P - 1) < 0.02  # StatePoint.P is the pressure


def test_coupled_heat_ghosts_start_inside_the_eos_range():
    """The demo's channel (walls 1.2 / 0.8, its command line's geometry): after the thermalization
    the ghosts start from the MD's samples (kT about 1 at the interface, spread 0.1-0.2 over the
    60 ghosts), and their energies e(rho_g, kT_g) spread so that the states 5 standard
    deviations out (what 60 ghosts over a long run reach) are still inside the range the EOS
    declares (no warning).  With the earlier range they were not (e up to 2.12 warned)."""
    from coupling.channel import CoupledChannel
    from coupling.walls import fit_boundary_force
    from hybrid.validation_claims import demo_channel
    from sph.boundaries import boundary_energies

    p = demo_channel("coupled-heat")
    assert p.eos is PAPER
    edge = fit_boundary_force(1.0, 1.0, iterations=1, n_atoms=200, steps=4000, equil=1000, slab_steps=20_000)
    ch = CoupledChannel(p, edge)
    ch.step()
    g = ch.ghost_fields()
    assert 0.1 < g["kT"].std(ddof=1) < 0.2 and abs(g["kT"].mean() - 1.0) < 0.1  # the MD's, noisy
    eos = QuadraticEOS(p=PAPER.p, t=PAPER.t, e=PAPER.e, name="paper copy")  # fresh warn-once state
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        e = boundary_energies(eos, g["rho"], g["kT"], "temperature")
        spread = np.array([-5.0, 5.0]) * e.std(ddof=1)
        eos.temperature(np.array([g["rho"].min(), g["rho"].max()]), e.mean() + spread)
    old = QuadraticEOS(p=PAPER.p, t=PAPER.t, e=PAPER.e, rho_range=(0.9, 1.1), e_range=(1.18, 1.78))
    with pytest.warns(RuntimeWarning, match="far outside"):
        old.temperature(1.0, e.mean() + spread)
