"""Weight functions: normalisation in 1D/2D/3D, gradients, values at the origin, conventions."""

import numpy as np
import pytest
from scipy.integrate import quad

from hybrid.core import kernels as K
from hybrid.core.kernels import NAMES, WeightFunction

SURFACE = {1: 2.0, 2: 2.0 * np.pi, 3: 4.0 * np.pi}


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("name", NAMES)
def test_normalised_numerically(name, dim):
    """int w dV = 1 by quadrature (break point of Monaghan's spline at dr/2)."""
    w = WeightFunction(name, 1.7, dim)
    total = sum(quad(lambda r: SURFACE[dim] * r ** (dim - 1) * float(w(r)), a, b,
                     epsabs=1e-12, epsrel=1e-12, limit=200)[0]
                for a, b in ((0.0, 0.85), (0.85, 1.7)))
    assert total == pytest.approx(1.0, abs=1e-10)


def test_paper_2d_values_at_origin():
    """Section 4: w(0) = 40/(7 pi dr^2), 5/(pi dr^2), 10/(pi dr^2)."""
    dr = 2.3
    expect = {"monaghan": 40 / (7 * np.pi), "lucy": 5 / np.pi, "cusp": 10 / np.pi}
    for name, c in expect.items():
        w = WeightFunction(name, dr, 2)
        assert float(w(0.0)) == pytest.approx(c / dr ** 2, rel=1e-15)
        assert w.w0 == pytest.approx(c / dr ** 2, rel=1e-15)


@pytest.mark.parametrize("dim, sigma", [(1, 2.0 / 3.0), (2, 10.0 / (7.0 * np.pi)), (3, 1.0 / np.pi)])
def test_monaghan_h_is_half_dr(dim, sigma):
    """Monaghan's M4 spline in his own h (support 2h) is ours with dr = 2h."""
    h = 0.8
    q = np.linspace(0.0, 2.2, 301)
    m4 = np.where(q < 1, 1 - 1.5 * q ** 2 + 0.75 * q ** 3, np.where(q < 2, 0.25 * (2 - q) ** 3, 0.0))
    w = WeightFunction("monaghan", 2 * h, dim)
    np.testing.assert_allclose(w(q * h), sigma / h ** dim * m4, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("name", NAMES)
def test_gradient_matches_finite_differences(name, dim):
    w = WeightFunction(name, 1.3, dim)
    r = np.linspace(0.01, 1.29, 97)
    r = r[np.abs(r - 0.65) > 1e-3]  # Monaghan's second derivative jumps at dr/2
    h = 1e-6
    fd = (w(r + h) - w(r - h)) / (2 * h)
    np.testing.assert_allclose(w.derivative(r), fd, rtol=1e-7, atol=1e-9 * w.w0)


@pytest.mark.parametrize("name", NAMES)
def test_second_derivative_matches_finite_differences(name):
    """``shape_second`` (the exact tangent map's w'') against central differences of f'."""
    code = K.kernel_code(name)
    x = np.linspace(0.01, 0.99, 97)
    x = x[np.abs(x - 0.5) > 1e-3]  # Monaghan's second derivative jumps at x = 1/2
    h = 1e-6
    fd = np.array([(K.shape_derivative(code, t + h) - K.shape_derivative(code, t - h)) / (2 * h) for t in x])
    exact = np.array([K.shape_second(code, t) for t in x])
    np.testing.assert_allclose(exact, fd, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("name", NAMES)
def test_compact_support_and_smoothness(name):
    """w and dw/dr vanish at dr; Monaghan's pieces join with matching value and slope."""
    w = WeightFunction(name, 1.0, 2)
    assert float(w(1.0)) == 0.0 and float(w(1.5)) == 0.0
    assert float(w.derivative(1.0)) == 0.0
    assert float(w.derivative(1.0 - 1e-9)) == pytest.approx(0.0, abs=1e-12)
    if name == "monaghan":
        lo, hi = w.evaluate(np.array([0.5 - 1e-12, 0.5]))
        np.testing.assert_allclose(lo[0], lo[1], rtol=1e-10)
        np.testing.assert_allclose(hi[0], hi[1], rtol=1e-10)


def test_lucy_inflection_and_cusp_slope():
    """Lucy's w'' = 0 at r = dr/3 (tensile-instability point); the cusp's slope at 0 is -3 C_2/dr^3."""
    lucy = WeightFunction("lucy", 1.0, 2)
    h = 1e-5
    d2 = (lucy.derivative(1 / 3 + h) - lucy.derivative(1 / 3 - h)) / (2 * h)
    assert abs(float(d2)) < 1e-8 * lucy.w0
    cusp = WeightFunction("cusp", 2.0, 2)
    assert float(cusp.derivative(0.0)) == pytest.approx(-3 * (10 / np.pi) / 2.0 ** 3, rel=1e-14)


def test_compiled_matches_python():
    x = np.linspace(0.0, 1.1, 23)
    for code in range(3):
        for xi in x:
            assert K.shape(code, xi) == K.shape.py_func(code, xi)
            assert K.shape_derivative(code, xi) == K.shape_derivative.py_func(code, xi)


@pytest.mark.parametrize("bad, key", [(dict(name="gauss", dr=1.0), "kernel"),
                                      (dict(name="lucy", dr=-1.0), "dr"),
                                      (dict(name="lucy", dr=1.0, dim=4), "dim")])
def test_bad_input(bad, key):
    with pytest.raises(ValueError, match=f"^{key}: must"):
        WeightFunction(**bad)
