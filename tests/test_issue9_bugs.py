"""Bad input and silent failures of issue 9: each test failed before its fix.

References: the sign of the pair heating computed by hand from its two coefficients,
the one-line message contract of the developers' guide (parameter name and range),
and the random streams of single zones run alone.
"""

import warnings

import numpy as np
import pytest

from hybrid.core.kernels import WeightFunction
from sph.eos import IsentropicGas
from sph.system import SPHParams, SPHSystem
from sph.state import SPHState
from sph.transport import KinematicTransport, Transport
from hybrid.core.box import Box


# --- pair viscosity: heating >= 0 needs eta_bulk <= (1 + 2/d) eta --------------------------
@pytest.mark.parametrize("dim", [2, 3])
def test_pair_viscosity_refuses_bulk_beyond_the_heating_bound(dim):
    W = WeightFunction("lucy", 1.6, dim)
    eta = 0.5
    bound = (1 + 2 / dim) * eta
    SPHParams(W, IsentropicGas(K=1e-300), Transport(eta=eta, eta_bulk=bound), viscosity="pair")
    for law in (Transport(eta=eta, eta_bulk=1.01 * bound), KinematicTransport(nu=eta, nu_bulk=1.01 * bound)):
        with pytest.raises(ValueError, match=r"^transport\.(eta|nu)_bulk: must be <= \(1 \+ 2/d\)") as e:
            SPHParams(W, IsentropicGas(K=1e-300), law, viscosity="pair")
        assert "\n" not in str(e.value)
    # the stress form has no such bound
    SPHParams(W, IsentropicGas(K=1e-300), Transport(eta=eta, eta_bulk=2 * bound), viscosity="stress")


def test_pair_heating_is_negative_beyond_the_bound():
    """Why the bound: two particles sliding past each other (v_ij normal to d) are heated by
    a_ij v_ij^2 alone, a_ij = eta (1 + 2/d) - eta_b; just beyond the bound they cool."""
    from sph.viscosity import pair_viscosity

    W = WeightFunction("lucy", 2.0, 2)
    x = np.array([[1.0, 1.0], [2.0, 1.0]])
    v = np.array([[0.0, 0.5], [0.0, -0.5]])  # relative velocity normal to the separation
    st = SPHState(x, v, 1.0, np.ones(2), Box([10.0, 10.0], periodic=[True, True]))
    sys_ = SPHSystem(st, SPHParams(W, IsentropicGas(K=1e-300), Transport(eta=1.0), viscosity="pair"))
    sys_.fields(st.pack())
    cp = sys_._pairs
    rho = sys_._rho
    for eta_b, sign in ((1.9, 1.0), (2.1, -1.0)):  # bound = 2 in 2D
        acc, de = np.zeros((2, 2)), np.zeros(2)
        pair_viscosity(*cp, v, np.ones(2), rho, np.ones(2), np.full(2, eta_b), 0.0, acc, de)
        assert np.all(sign * de > 0), (eta_b, de)


# --- ChannelParams and the demo parameters: one line, never ZeroDivisionError ------------
@pytest.mark.parametrize("kw, name", [
    ({"sample_every": 0}, "sample_every"), ({"sample_every": -10}, "sample_every"),
    ({"interval": 0}, "interval"), ({"interval": -40}, "interval"), ({"spacing": 0.0}, "spacing"),
    ({"spacing": float("nan")}, "spacing"), ({"nx": 0}, "nx"), ({"nx": 12.5}, "nx"),
    ({"sph_rows": 0}, "sph_rows"), ({"buffer": 0.0}, "buffer"), ({"md_height": -1.0}, "md_height"),
    ({"bin_width": 0.0}, "bin_width"), ({"relax": 0.0}, "relax"), ({"seed": -1}, "seed"),
    ({"kT_profile": (1.0,)}, "kT_profile"), ({"kT_profile": (1.0, 0.0)}, "kT_profile"),
    ({"dt": "0.002"}, "dt"), ({"interval": 35}, "interval")])
def test_channel_params_refuse_zero_and_negative_counts(kw, name):
    from coupling.channel import ChannelParams

    with pytest.raises(ValueError, match=rf"^{name}: must be") as e:
        ChannelParams(**kw)
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("cls, kw, name", [
    ("HeatDemo", {"blocks": 0}, "blocks"), ("HeatDemo", {"block_time": 0.0}, "block_time"),
    ("HeatDemo", {"warmup": -1.0}, "warmup"), ("HeatDemo", {"kT_hot": float("nan")}, "kT_hot"),
    ("CouetteDemo", {"runs": 0}, "runs"), ("CouetteDemo", {"sample_time": 0.01}, "sample_time"),
    ("CouetteDemo", {"block_time": 0.0}, "block_time"), ("CouetteDemo", {"kT": 0.0}, "kT"),
    ("CouetteDemo", {"startup_time": 1.0}, "startup_time"), ("CouetteDemo", {"settle": -1.0}, "settle"),
    ("EquilibriumDemo", {"kT": -1.0}, "kT"), ("EquilibriumDemo", {"warmup": -5.0}, "warmup"),
    ("EquilibriumDemo", {"block_time": 0.0}, "block_time"), ("EquilibriumDemo", {"blocks": 2}, "blocks"),
    ("HeatDemo", {"channel": None}, "channel")])
def test_demo_params_refuse_bad_values(cls, kw, name):
    from coupling import experiments

    with pytest.raises(ValueError, match=rf"^{name}: must be") as e:
        getattr(experiments, cls)(**kw)
    assert "\n" not in str(e.value)


# --- per-zone random generators -------------------------------------------------------------
def _diffuse_zone(seed, kT_wall=1.3):
    from coupling.md_zone import MDZone, OuterWall
    from coupling.walls import BoundaryForce
    from md import Posch, lattice_state

    st = lattice_state(100, 0.8, 1.0, seed=5)
    lx, ly = st.box.lengths
    bf = BoundaryForce(1.0, np.linspace(0.5, 0.0, 11))
    return MDZone(st.x, st.v, st.m, lx, ly, 0.5 * ly, Posch(), bf, OuterWall("diffuse", kT_wall), 0.002,
                  seed=seed)


def _advance(zone, steps):
    from coupling.md_zone import GhostSampler, SlabBins
    from coupling.walls import _NoKernel

    zone.advance(steps, GhostSampler(np.zeros(0), 1, 1.0, _NoKernel), SlabBins(zone.box.lengths[1], 0.5),
                 10, False)


def test_two_md_zones_in_one_process_draw_as_each_alone():
    """The diffuse wall's numbers come from the zone's own generator: interleaving two zones
    (built one after the other, advanced in turn) gives each the trajectory it has alone."""
    alone = {}
    for seed in (1, 2):
        z = _diffuse_zone(seed)
        for _ in range(4):
            _advance(z, 200)
        alone[seed] = z
    assert alone[1].book[2] != 0.0  # the diffuse wall did exchange energy (atoms were re-emitted)
    a, b = _diffuse_zone(1), _diffuse_zone(2)
    for _ in range(4):
        _advance(a, 200)
        _advance(b, 200)
    for z, ref in ((a, alone[1]), (b, alone[2])):
        np.testing.assert_array_equal(z.v, ref.v)
        np.testing.assert_array_equal(z.book, ref.book)
    assert not np.array_equal(a.v, b.v)


def test_md_zone_random_state_restores_the_continuation():
    """Positions, velocities, forces and ``rng.bit_generator.state`` are all a resume needs."""
    z = _diffuse_zone(3)
    _advance(z, 300)
    saved = (z.x.copy(), z.v.copy(), z.f.copy(), z.rng.bit_generator.state)
    _advance(z, 500)
    r = _diffuse_zone(99)
    r.x[:], r.v[:], r.f[:] = saved[0], saved[1], saved[2]
    r.rng.bit_generator.state = saved[3]
    r.step = 300
    r._x_ref[:] = r.x
    from hybrid.core.neighbours import build_half_list

    r._list = build_half_list(r.x, r.lengths, r.periodic, r.potential.r_cut + r.skin)
    _advance(r, 500)
    np.testing.assert_allclose(r.v, z.v, rtol=0, atol=1e-9)



# --- equation of state out of its physical range: stop with particle, step, values ---------
def _paper():
    """A fresh copy of the paper's EOS (its far-from-the-fit warning fires once per object)."""
    from sph.eos import PAPER, QuadraticEOS

    return QuadraticEOS(p=PAPER.p, t=PAPER.t, e=PAPER.e, name="paper copy")


def _quadratic_lattice(e_kick=None, transport=None):
    """A 6 x 6 periodic lattice of the paper's fluid at rho = 1, kT = 1."""
    from sph import lattice_mass, square_lattice

    PAPER = _paper()

    W = WeightFunction("lucy", 2.5, 2)
    x = square_lattice(6, 6, 1.0)
    e = np.full(36, float(PAPER.energy(1.0, 1.0)))
    v = np.zeros_like(x)
    if e_kick is not None:
        v[e_kick[0]] = e_kick[1]
    st = SPHState(x, v, lattice_mass(W, 1.0, 1.0), e, Box([6.0, 6.0]))
    return st, SPHParams(W, PAPER, transport or Transport(eta=0.5, kappa=0.5))


def test_paper_eos_unstable_region_is_refused_not_clamped():
    """By hand from the printed coefficients: c^2 = P_rho + P P_e/rho^2 = -0.488 at rho = 0.3,
    e = -1; kT = 1 + 0.7 (e - 1.443) = -0.0101 at rho = 1, e = 0; c_v = 1/(0.7 - 0.5 dr) = -20 at
    rho = 2.5.  Each is refused with the particle and values (c^2 was clamped to 0 before)."""
    from sph.eos import UnphysicalState

    PAPER = _paper()
    rho, e = np.array([1.0, 0.3]), np.array([1.443, -1.0])
    dr, de = rho - 1, e - 1.443
    g = 5 + 8 * dr + 2.5 * de + 9 * dr ** 2 + 2 * dr * de
    c2 = g + rho * (8 + 18 * dr + 2 * de) + g * (2.5 + 2 * dr)  # P_rho + (P/rho^2) P_e, P = rho g
    assert c2[0] > 0 > c2[1]
    warnings.simplefilter("ignore", RuntimeWarning)  # far outside the fit: that is the point
    with pytest.raises(UnphysicalState, match=r"particle 1: c\^2 = -[\d.]+ < 0 \(thermodynamically "
                                              r"unstable\) at rho = 0\.3, e = -1") as exc:
        PAPER.sound_speed(rho, e)
    assert exc.value.value == pytest.approx(c2[1])
    with pytest.raises(UnphysicalState, match=r"particle 2: kT = -0\.0101 <= 0 at rho = 1, e = 0"):
        PAPER.temperature(np.ones(3), np.array([1.4, 1.0, 0.0]))
    with pytest.raises(UnphysicalState, match=r"particle 0: c_v = -20 <= 0 at rho = 2\.5"):
        PAPER.heat_capacity(np.array([2.5]), np.array([1.443]))
    assert np.all(PAPER.sound_speed(np.array([0.9, 1.1]), np.array([1.3, 1.6])) > 0)


def test_unphysical_state_stops_the_run_with_step_and_particle():
    """A particle thrown at its neighbour compresses the paper's fluid beyond its fit: the run
    stops at that step naming the particle and its values; the state is the last step reached."""
    from sph import SPHSimulation, SPHUnstable

    warnings.simplefilter("ignore", RuntimeWarning)

    st, params = _quadratic_lattice(e_kick=(14, [0.0, 0.0]))
    sim = SPHSimulation(st, params, 0.01)
    # drive particle 14's energy down until kT(rho, e) < 0 there (as a bad fit would)
    sim.y[-36 + 14] = -3.0
    with pytest.raises(SPHUnstable, match=r"^step 1: unphysical state at particle 14: kT = -[\d.]+ <= 0 "
                                          r"at rho = [\d.]+, e = -3;.*state kept at step 0"):
        sim.step()
    assert sim.state.step == 0


def test_unphysical_initial_state_is_bad_input():
    from sph import SPHSimulation

    warnings.simplefilter("ignore", RuntimeWarning)

    st, params = _quadratic_lattice()
    st.e[3] = -5.0
    with pytest.raises(ValueError, match=r"^state: unphysical state at particle 3: kT"):
        SPHSimulation(st, params, 0.01)


# --- progress bars: live on a terminal, a line a minute in a log ------------------------------
class _Stream:
    def __init__(self, tty):
        self.tty, self.parts = tty, []

    def isatty(self):
        return self.tty

    def write(self, s):
        self.parts.append(s)

    def flush(self):
        pass


def test_progress_bar_in_a_log_writes_lines_not_refreshes():
    """10^4 fast updates into a log stream: a start line and an end line (at most one a minute),
    no carriage returns; on a terminal the bar refreshes in place as tqdm does."""
    from hybrid.core.progress import progress_bar

    log = _Stream(False)
    with progress_bar(10_000, "demo", "step", stream=log) as bar:
        for _ in range(10_000):
            bar.update(1)
    text = "".join(log.parts)
    assert "\r" not in text
    lines = text.splitlines()
    assert 1 <= len(lines) <= 3, lines
    assert "10000/10000" in lines[-1]
    tty = _Stream(True)
    with progress_bar(100, "demo", "step", stream=tty) as bar:
        bar.update(100)
    assert "\r" in "".join(tty.parts)
    off = _Stream(False)
    with progress_bar(100, "demo", "step", enabled=False, stream=off) as bar:
        bar.update(100)
    assert off.parts == []


def test_every_progress_bar_comes_from_the_one_helper():
    """No module but hybrid.core.progress builds a tqdm bar itself."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    users = []
    for path in sorted(root.glob("[a-z]*/**/*.py")):
        if path.name == "progress.py" or ".venv" in path.parts or "tests" in path.parts:
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            mod = (node.module or "") if isinstance(node, ast.ImportFrom) else ""
            names = [a.name for a in node.names] if isinstance(node, (ast.Import, ast.ImportFrom)) else []
            if mod.startswith("tqdm") or any(n.startswith("tqdm") for n in names if isinstance(node, ast.Import)):
                users.append(str(path.relative_to(root)))
    assert users == [], users


def test_coupled_channel_stops_with_the_coupling_step_on_an_unphysical_sph_state():
    from coupling.channel import ChannelParams, CoupledChannel
    from coupling.walls import BoundaryForce
    from md.simulation import SimulationUnstable

    warnings.simplefilter("ignore", RuntimeWarning)
    p = ChannelParams(nx=8, md_height=11.0, buffer=2.5, sph_rows=8, dr=2.5, window=1.0, eos=_paper())
    ch = CoupledChannel(p, BoundaryForce(2.0, np.linspace(1.0, 0.0, 21)), thermalize=0)
    k = int(np.flatnonzero(ch.sph.fluid)[5])
    ch.sph.e[k] = -3.0  # kT(rho, e) < 0 there
    with pytest.raises(SimulationUnstable, match=r"^coupling step 1 \(t = 0\): SPH zone: unphysical state at "
                                                 r"particle \d+: kT = -[\d.]+ <= 0 at rho = [\d.]+, e = -3"):
        ch.step()
