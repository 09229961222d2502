"""The Cauchy-Born crystal law (sph.material.cauchy_born, its data from coupling.cauchy_born).

References: the crystal's own stress under finite strain (the lattice virial of
coupling.patch.crystal_stress, and a direct sum of the potential's bond forces over the sheared
lattice), a finite difference of the law's energy (hyperelasticity), the conservation of momentum and
of sum m (v^2/2 + e) by the engine, and the SPH lattice's gradient factor measured with the engine.
Material: the Holian-LJ triangular crystal at kT = 0 (eps = sigma = m = 1).
"""

import math

import numpy as np
import pytest

from coupling.cauchy_born import crystal_law, gradient_response
from coupling.patch import crystal_stress
from coupling.solid_band import BandParams, cold_solid, gradient_factor
from hybrid.core.box import Box
from hybrid.core.kernels import WeightFunction
from hybrid.core.rk4 import rk4_step
from md import HolianLJ
from sph import SPHParams, SPHState, SPHSystem, lattice_mass, square_lattice, unpack
from sph.eos import LinearEOS
from sph.material import cauchy_born, cauchy_born_energy, cauchy_born_stress

POT = HolianLJ()
SOLID = cold_solid(POT)


@pytest.fixture(scope="module")
def law():
    return crystal_law(POT, SOLID.rho)


def stress(law, F):
    out = np.empty((1, 4))
    cauchy_born_stress(law.params, np.asarray(F, dtype=np.float64).reshape(1, 4), np.zeros(1), out)
    return out[0].reshape(2, 2)


def lattice_virial(F):
    """The crystal's Cauchy stress under F by a direct sum of the potential's bond forces over every
    lattice vector (rows along x) within the cutoff: -(1 / (2 J Omega0)) sum_j d (x) f."""
    a = SOLID.a
    i, j = np.meshgrid(np.arange(-4, 5), np.arange(-4, 5), indexing="xy")
    b = np.column_stack([(a * (i + 0.5 * j)).ravel(), (a * math.sqrt(3.0) / 2.0 * j).ravel()]) @ np.asarray(F).T
    r = np.hypot(b[:, 0], b[:, 1])
    use = (r > 0) & (r < POT.r_cut)
    f = POT(r[use])[1]  # the radial force -phi'(r); the pair force is f d / r
    d = b[use]
    return -0.5 * np.einsum("p,pa,pb->ab", f / r[use], d, d) / (np.linalg.det(F) / SOLID.rho)


@pytest.mark.parametrize("eps", [1e-3, 3e-2, -3e-2])
def test_uniaxial_stress_is_the_crystals_to_round_off(law, eps):
    """sigma_yy of the law at F = diag(1, 1 + eps) against the lattice virial of coupling.patch.crystal_stress
    (every nonlinear term): agreement to 1e-12 (the quintic table of phi); sigma_xx against the direct
    bond sum; the linear law C11 eps is off by 0.8% at 1e-3 (so the test resolves the nonlinearity)."""
    s = stress(law, [[1.0, 0.0], [0.0, 1.0 + eps]])
    ref = crystal_stress(POT, SOLID.rho, eps)
    assert s[1, 1] == pytest.approx(ref, rel=1e-12)
    assert s[0, 0] == pytest.approx(lattice_virial(np.diag([1.0, 1.0 + eps]))[0, 0], rel=1e-11)
    assert abs(s[0, 1]) < 1e-14
    assert abs(SOLID.C11 * eps / ref - 1.0) > 0.007


@pytest.mark.parametrize("gamma", [1e-3, 3e-2])
def test_shear_stress_is_the_crystals_and_the_law_is_hyperelastic(law, gamma):
    """Simple shear: every component against the direct bond sum to 1e-11; sigma_xy / gamma -> C66 of
    md.elastic at small shear; and sigma = J^-1 (dW/dF) F^T with dW/dF by central differences of the
    law's energy (cauchy_born_energy) to 1e-7 (the difference's own error)."""
    F = np.array([[1.0, gamma], [0.0, 1.0]])
    s = stress(law, F)
    np.testing.assert_allclose(s, lattice_virial(F), rtol=0, atol=1e-11 * abs(s[0, 1]))
    if gamma < 1e-2:
        assert s[0, 1] / gamma == pytest.approx(SOLID.C66, rel=1e-3)
    G = F + np.array([[0.01, -0.02], [0.015, 0.02]])
    d = 1e-6
    P = np.empty((2, 2))
    for a in range(2):
        for b in range(2):
            e = np.zeros((2, 2))
            e[a, b] = d
            P[a, b] = (cauchy_born_energy(law.params, G + e) - cauchy_born_energy(law.params, G - e)) / (2 * d)
    np.testing.assert_allclose(stress(law, G), P @ G.T / np.linalg.det(G), rtol=0, atol=1e-7 * np.abs(P).max())


def test_gradient_response_is_the_engines_factor_and_undone_by_the_law():
    """kappa of gradient_response is coupling.solid_band.gradient_factor's (1.0122 at dr = 2 s); the law
    with it hands over sym(sigma M^-1) = sigma / kappa at F = I + small strain, to first order."""
    s = 4 * SOLID.a
    kernel = WeightFunction("monaghan", 2 * s, 2)
    g = gradient_response(kernel, s, SOLID.rho)
    assert g[0] == pytest.approx(gradient_factor(kernel, s, SOLID.rho), rel=1e-12)
    assert g[0] == pytest.approx(1.0122, abs=1e-4) and 0.03 < g[1] < 0.05 and 0.05 < g[2] < 0.07 and 0.04 < g[3] < 0.056
    plain, scaled = crystal_law(POT, SOLID.rho), crystal_law(POT, SOLID.rho, g)
    F = np.diag([1.0, 1.0 + 1e-6])
    assert stress(scaled, F)[1, 1] == pytest.approx(stress(plain, F)[1, 1] / g[0], rel=1e-5)


def test_isolated_body_conserves_momentum_and_energy_to_rk4_order(law):
    """A free jittered block with random velocities and deformation gradients under the law: momentum to
    round-off; the error of sum m (v^2/2 + e) falls as dt^4 on halving the step (RK4; ratio 11-21)."""
    rng = np.random.default_rng(3)
    W = WeightFunction("monaghan", 2.5, 2)
    n = 48
    x = square_lattice(8, 6, 1.0) + rng.normal(0, 0.05, (n, 2)) + 10.0
    F = np.eye(2) + rng.normal(0, 0.01, (n, 2, 2))
    h = np.column_stack([F.reshape(-1, 4), SOLID.rho / np.linalg.det(F)])
    st = SPHState(x, rng.normal(0, 0.05 * SOLID.c_l, (n, 2)), 0.0, lattice_mass(W, 1.0, SOLID.rho),
                  Box([40.0, 40.0]), h=h)
    sys = SPHSystem(st, SPHParams(W, LinearEOS(SOLID.K2, SOLID.rho), law=law))
    y0 = st.pack()
    tot0 = sys.totals(y0)
    errors = []
    for nsteps in (80, 160):
        y, dt = y0.copy(), 0.5 / nsteps
        for k in range(nsteps):
            y = rk4_step(sys.rhs, k * dt, y, dt)
        tot = sys.totals(y)
        p_scale = tot0["mass"] * np.abs(unpack(y0, n, 2, 5)[1]).max()
        np.testing.assert_allclose(tot["momentum"], tot0["momentum"], rtol=0, atol=1e-14 * p_scale)
        errors.append(abs(tot["energy"] - tot0["energy"]))
    assert errors[1] > 0 and 11 < errors[0] / errors[1] < 21


@pytest.mark.parametrize("command", ["solid-patch", "wave-transmission", "coupled-crack"])
def test_cli_laws_are_the_bands_and_another_is_one_line_exit_2(command, tmp_path, capsys):
    from coupling.solid_band import LAWS
    from hybrid.cli import main
    from hybrid.commands.demo import LAWS as CLI_LAWS

    assert CLI_LAWS == LAWS
    with pytest.raises(SystemExit) as stop:
        main(["demo", command, "--law", "neo-hookean", "--out", str(tmp_path / "x.h5")])
    err = capsys.readouterr().err.strip()
    assert stop.value.code == 2 and "--law" in err and len(err.splitlines()) == 1


def test_bad_input_is_one_line_naming_the_parameter():
    cases = [(lambda: cauchy_born(np.ones(3), np.ones((2, 6)), 1.0, 0.5, 0.1), "bonds"),
             (lambda: cauchy_born(np.ones((1, 2)), np.ones((2, 5)), 1.0, 0.5, 0.1), "table"),
             (lambda: cauchy_born(np.ones((1, 2)), np.ones((2, 6)), -1.0, 0.5, 0.1), "omega"),
             (lambda: cauchy_born(np.ones((1, 2)), np.ones((2, 6)), 1.0, 2.0, 0.1), "r0"),
             (lambda: crystal_law(POT, SOLID.rho, (0.0, 0.0, 0.0, 0.0)), "gradient_factor"),
             (lambda: BandParams(POT, SOLID, law="neo-hookean"), "law"),
             (lambda: BandParams(POT, SOLID, kT=0.01, law="cauchy-born"), "law")]
    for make, name in cases:
        with pytest.raises(ValueError) as err:
            make()
        assert str(err.value).startswith(name) and len(str(err.value).splitlines()) == 1


def test_at_kT_the_law_keeps_the_isothermal_constants_and_the_band_starts_unstressed():
    """kT = 0.01 with a Mie-Grueneisen thermal part (the fixture of tests/test_solid_handshake_kT.py): the
    quasi-harmonic law's isothermal tangent at F = I (e_th fixed) is the given C11, C12, C66 to 1e-6, its
    stress at the reference zero (the band's SPH unstressed, at the bath's kT); at strain 3e-2 the bonds
    soften sigma_yy below C11 eps by more than 10%, the nonlinearity the Jaumann law lacks."""
    from coupling.solid_band import SolidBand
    from sph.eos import MieGruneisen

    kT = 0.01
    eos = MieGruneisen(SOLID.rho, [0.0, 0.0, SOLID.K2 / SOLID.rho / 2.0, -20.0], [4.9, -7.5], 2.0)
    band = SolidBand(BandParams(POT, SOLID, eos=eos, kT=kT, md_rows=8, sph_rows=4, law="cauchy-born"))
    f = band.sph.fields(band.y)
    assert np.abs(f.stress[~band.boundary]).max() < 1e-12
    assert f.kT[~band.boundary] == pytest.approx(np.full((~band.boundary).sum(), kT), rel=1e-9)
    law, th = band._law, band.sph.params.eos
    e_th = float(th.energy(SOLID.rho, kT))
    kap = law.meta["gradient_factor"][0]

    def sig(F):
        out = np.empty((1, 4))
        P = np.atleast_1d(np.asarray(th.pressure(SOLID.rho / np.linalg.det(F), e_th), dtype=np.float64))
        cauchy_born_stress(law.params, np.asarray(F, dtype=np.float64).reshape(1, 4), P, out)
        return kap * out[0].reshape(2, 2)  # at F near I the law hands over sigma / kappa

    d = 1e-5
    up, dn = sig(np.diag([1.0, 1.0 + d])), sig(np.diag([1.0, 1.0 - d]))
    sp, sn = sig(np.array([[1.0, d], [0.0, 1.0]])), sig(np.array([[1.0, -d], [0.0, 1.0]]))
    assert (up[1, 1] - dn[1, 1]) / (2 * d) == pytest.approx(SOLID.C11, rel=1e-6)
    assert (up[0, 0] - dn[0, 0]) / (2 * d) == pytest.approx(SOLID.C12, rel=1e-6)
    assert (sp[0, 1] - sn[0, 1]) / (2 * d) == pytest.approx(SOLID.C66, rel=1e-6)
    assert sig(np.diag([1.0, 1.03]))[1, 1] < 0.9 * SOLID.C11 * 0.03
