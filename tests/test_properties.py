"""Property-based tests (hypothesis) of the two foundations every engine uses.

* Neighbour lists (:mod:`hybrid.core.neighbours`): for random boxes in 2D and 3D, each axis
  bounded or periodic, random list radii (cutoff + skin, also larger than the box) and
  random positions (on bounded axes also far outside the box, below and above), the half
  list holds exactly the pairs of an all-pairs search over every periodic image.
* Weight functions (:mod:`hybrid.core.kernels`): integral 1 over the support in 1D, 2D and
  3D by a Cartesian lattice sum (independent of the radial moments the normalisation uses),
  and the gradient against central finite differences of ``w``.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid.core.kernels import NAMES, WeightFunction
from hybrid.core.neighbours import bin_particles, build_half_list

PROPERTY = settings(max_examples=60, deadline=None)


# ------------------------------------------------------------------ neighbour lists

def all_pairs(x, lengths, periodic, r):
    """Every (i, j, S) with |x_i - x_j - S L| < r, each pair once (i < j, or i == j with S > -S)."""
    n, dim = x.shape
    reach = [int(np.ceil(r / L)) + 1 if p else 0 for L, p in zip(lengths, periodic)]
    found = set()
    for s in itertools.product(*[range(-k, k + 1) for k in reach]):
        shift = np.array(s, float) * lengths
        d = x[:, None, :] - x[None, :, :] - shift
        d0, d1 = d[..., 0], d[..., 1]
        r2 = d0 * d0 + d1 * d1 + (d[..., 2] * d[..., 2] if dim == 3 else 0.0)
        for i, j in zip(*np.nonzero(r2 < r * r)):
            if i < j or (i == j and s > tuple(-np.array(s))):
                found.add((int(i), int(j), s))
    return found


def listed_pairs(x, lengths, periodic, r):
    start, jlist, image, shifts = build_half_list(x, lengths, periodic, r)
    out = set()
    for i in range(x.shape[0]):
        for p in range(start[i], start[i + 1]):
            j, s = int(jlist[p]), tuple(int(v) for v in shifts[image[p]])
            neg = tuple(-v for v in s)
            key = (j, i, neg) if i > j else ((i, j, max(s, neg)) if i == j else (i, j, s))
            out.add(key)
    assert len(out) == len(jlist), "a pair was listed twice"
    return out


@st.composite
def boxes(draw):
    dim = draw(st.sampled_from([2, 3]))
    lengths = np.array([draw(st.floats(0.5, 8.0)) for _ in range(dim)])
    periodic = np.array([draw(st.booleans()) for _ in range(dim)])
    r_cut = draw(st.floats(0.2, 3.0))
    skin = draw(st.floats(0.0, 1.0))
    n = draw(st.integers(1, 30 if dim == 2 else 20))
    # periodic axes: anywhere (the builder wraps); bounded axes: inside and far outside both edges
    lo = np.where(periodic, -2.0, -2.5) * lengths
    hi = np.where(periodic, 3.0, 3.5) * lengths
    frac = np.array([[draw(st.floats(0.0, 1.0)) for _ in range(dim)] for _ in range(n)])
    inside = np.array([[draw(st.booleans()) for _ in range(dim)] for _ in range(n)])
    x = np.where(inside, frac * lengths, lo + frac * (hi - lo))
    return x, lengths, periodic, r_cut + skin


@PROPERTY
@given(boxes())
def test_half_list_is_all_pairs(case):
    x, lengths, periodic, r_list = case
    x = x.copy()
    got = listed_pairs(x, lengths, periodic, r_list)  # wraps x in place along periodic axes
    assert np.all((x >= 0) & (x < lengths) | ~periodic), "periodic coordinates not wrapped into the box"
    assert got == all_pairs(x, lengths, periodic, r_list)


@PROPERTY
@given(boxes())
def test_cells_stay_in_the_grid(case):
    """Every particle lands in a cell of the grid, also far below or above a bounded axis, and the
    counting sort is a permutation (a negative cell index used to corrupt it)."""
    x, lengths, periodic, r_list = case
    ncell = np.maximum(1, (lengths // r_list).astype(np.int64))
    cell_of, start, order = bin_particles(x, lengths, ncell)
    assert np.all((cell_of >= 0) & (cell_of < ncell.prod()))
    assert sorted(order.tolist()) == list(range(x.shape[0]))
    assert np.array_equal(np.diff(start), np.bincount(cell_of, minlength=ncell.prod()))
    for c in range(ncell.prod()):
        assert np.all(cell_of[order[start[c]:start[c + 1]]] == c)


def test_below_the_first_cell_by_more_than_a_cell():
    """The bug hypothesis found: y < -(cell width) on a bounded axis truncated to cell -1."""
    lengths, periodic = np.array([6.0, 6.0]), np.array([True, False])
    x = np.array([[1.0, -2.5], [1.5, -2.0], [1.0, 0.5], [4.0, 3.0]])
    got = listed_pairs(x.copy(), lengths, periodic, 1.0)
    assert got == all_pairs(x, lengths, periodic, 1.0) == {(0, 1, (0, 0))}


def test_nan_coordinates_are_binned_not_written_out_of_bounds():
    x = np.array([[np.nan, 1.0], [1.0, 1.0], [1.2, 1.0]])
    cell_of, start, order = bin_particles(x, np.array([4.0, 4.0]), np.array([2, 2]))
    assert np.all((cell_of >= 0) & (cell_of < 4)) and sorted(order.tolist()) == [0, 1, 2]


# ------------------------------------------------------------------ weight functions

@PROPERTY
@given(name=st.sampled_from(NAMES), dim=st.sampled_from([1, 2, 3]), dr=st.floats(0.3, 5.0),
       offset=st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3))
def test_weight_integrates_to_one(name, dim, dr, offset):
    """A lattice sum h^d sum_i w(|x_i|) over a grid of spacing h = dr/m, shifted by a random offset."""
    W = WeightFunction(name, dr, dim)
    m = {1: 1000, 2: 60, 3: 24}[dim]
    h = dr / m
    axis = (np.arange(-m - 1, m + 2))
    grids = np.meshgrid(*[(axis + offset[a]) * h for a in range(dim)], indexing="ij")
    r = np.sqrt(sum(g * g for g in grids))
    total = W(r).sum() * h ** dim
    # largest errors seen over 600 random cases: 9e-7 (1D), 8e-6 (2D), 6e-6 (3D); a wrong C_d is off by %
    assert total == pytest.approx(1.0, abs={1: 1e-5, 2: 5e-5, 3: 5e-5}[dim])


@PROPERTY
@given(name=st.sampled_from(NAMES), dim=st.sampled_from([1, 2, 3]), dr=st.floats(0.3, 5.0),
       direction=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3), x=st.floats(0.01, 0.99))
def test_gradient_matches_finite_differences(name, dim, dr, direction, x):
    """grad w(|r|) = (dw/dr) r/|r| against central differences of w along each axis."""
    W = WeightFunction(name, dr, dim)
    u = np.array(direction[:dim])
    if np.linalg.norm(u) < 1e-3:
        u = np.eye(dim)[0]
    point = x * dr * u / np.linalg.norm(u)
    r = np.linalg.norm(point)
    grad = W.derivative(np.array([r]))[0] * point / r
    h = 1e-6 * dr
    fd = np.empty(dim)
    for a in range(dim):
        e = np.eye(dim)[a] * h
        fd[a] = (W(np.array([np.linalg.norm(point + e)]))[0] - W(np.array([np.linalg.norm(point - e)]))[0]) / (2 * h)
    scale = W.norm / dr  # the size of dw/dr
    np.testing.assert_allclose(grad, fd, rtol=0, atol=1e-5 * scale)
