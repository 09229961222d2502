"""Neighbour lists against brute force over explicit periodic images; block errors."""

import itertools

import numpy as np
import pytest

from hybrid.core.box import Box
from hybrid.core.neighbours import (bin_particles, build_half_list, pair_displacements, pair_rows,
                                    prune_half_list)
from hybrid.core.stats import block_average, dominant_period, period_average


def brute_force_pairs(x, box, r):
    """All (i, j, S) with |x_i - x_j - S L| < r, each unordered pair once, by enumeration."""
    n, dim = x.shape
    reach = [int(np.ceil(r / L)) + 1 if p else 0 for L, p in zip(box.lengths, box.periodic)]
    found = set()
    for i in range(n):
        for j in range(i, n):
            for s in itertools.product(*[range(-k, k + 1) for k in reach]):
                s = np.array(s, float)
                if i == j and not (s != 0).any():
                    continue
                d = x[i] - x[j] - s * box.lengths
                if d @ d < r * r:
                    key = (i, j, tuple(s)) if i != j else (i, j, max(tuple(s), tuple(-s)))
                    found.add(key)
    return found


def canonical(i, j, s):
    """(i, j, S) and (j, i, -S) are one pair: order it i <= j, and S >= -S for self-images."""
    neg = tuple(-np.array(s))
    if i > j:
        return (j, i, neg)
    return (i, j, max(s, neg)) if i == j else (i, j, s)


def listed_pairs(x, box, r):
    start, jlist, image, shifts = build_half_list(x, box.lengths, box.periodic, r)
    out = set()
    for i in range(x.shape[0]):
        for p in range(start[i], start[i + 1]):
            j, s = int(jlist[p]), tuple(shifts[image[p]])
            out.add(canonical(i, j, s))
    assert len(out) == len(jlist), "a pair was listed twice"
    return out, (start, jlist, image, shifts)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("lengths_over_r", [7.3, 2.5, 1.6, 0.7])
def test_half_list_matches_brute_force(dim, lengths_over_r):
    rng = np.random.default_rng(3)
    r = 1.0
    lengths = lengths_over_r * r * (1.0 + 0.3 * np.arange(dim))
    box = Box(lengths)
    n = 40 if dim == 2 else 30
    x = rng.uniform(0, 1, (n, dim)) * lengths
    got, _ = listed_pairs(x.copy(), box, r)
    assert got == brute_force_pairs(box.wrap(x), box, r)


def test_half_list_bounded_axis():
    """A wall-bounded axis (SPH channel): no images across it, particles outside binned at the edge."""
    rng = np.random.default_rng(5)
    box = Box([5.0, 4.0], periodic=[True, False])
    x = rng.uniform(0, 1, (60, 2)) * [5.0, 4.6] - [0.0, 0.3]
    got, _ = listed_pairs(x.copy(), box, 1.1)
    assert got == brute_force_pairs(box.wrap(x), box, 1.1)


def test_pair_displacements_are_minimum_image_in_large_box():
    rng = np.random.default_rng(7)
    box = Box([10.0, 9.0])
    x = rng.uniform(0, 1, (200, 2)) * box.lengths
    _, nl = listed_pairs(x, box, 1.0)
    d = pair_displacements(x, box.lengths, *nl)
    start, jlist = nl[0], nl[1]
    i = np.repeat(np.arange(200), np.diff(start))
    ref = x[i] - x[jlist]
    ref -= box.lengths * np.round(ref / box.lengths)
    np.testing.assert_allclose(d, ref, atol=1e-12)


@pytest.mark.parametrize("dim", [2, 3])
def test_pruned_list_is_the_pair_set_within_its_radius_in_list_order(dim):
    """Outer list at radius 1.3, atoms then moved by up to 0.07 (< (1.3 - 1.1)/2), pruned at 1.1:
    exactly the brute-force pairs within 1.1 at the new positions, in the outer list's order,
    the same list from 1, 2 and 3 threads."""
    rng = np.random.default_rng(13)
    box = Box(np.full(dim, 4.2))
    x = rng.uniform(0, 1, (60 if dim == 2 else 45, dim)) * box.lengths
    _, (start, jlist, image, shifts) = listed_pairs(x, box, 1.3)
    moved = x + rng.uniform(-0.04, 0.04, x.shape)  # |dx| < 0.07 in 3D too
    lists = [prune_half_list(moved, box.lengths, start, jlist, image, shifts, 1.1, k) for k in (1, 2, 3)]
    s1, j1, i1 = lists[0]
    got = {canonical(i, int(j1[p]), tuple(shifts[i1[p]])) for i in range(len(x)) for p in range(s1[i], s1[i + 1])}
    assert got == brute_force_pairs(moved, box, 1.1) and len(got) == len(j1)
    d = pair_displacements(moved, box.lengths, start, jlist, image, shifts)
    keep = (d * d).sum(1) < 1.1 ** 2
    assert np.array_equal(j1, jlist[keep]) and np.array_equal(i1, image[keep])
    for s, j, i in lists[1:]:
        assert np.array_equal(s, s1) and np.array_equal(j, j1) and np.array_equal(i, i1)


def test_pair_rows_is_the_row_of_every_pair():
    """The flat pair loops' row of each pair against numpy's repeat of the row counts: empty rows
    inside and at both ends, no pairs at all, and a real list."""
    for start in ([0, 0, 2, 2, 2, 5, 6, 6], [0, 0, 0], [0]):
        start = np.array(start, np.int64)
        rows = pair_rows(start)
        assert rows.dtype == np.int32
        assert np.array_equal(rows, np.repeat(np.arange(len(start) - 1), np.diff(start)))
    rng = np.random.default_rng(5)
    box = Box([6.0, 5.0])
    start = build_half_list(rng.uniform(0, 1, (90, 2)) * box.lengths, box.lengths, box.periodic, 1.3)[0]
    assert np.array_equal(pair_rows(start), np.repeat(np.arange(90), np.diff(start)))


def test_cell_sort_is_the_stable_argsort_on_any_thread_count():
    """The counting sort against numpy's stable argsort of the cells; 1, 2 and 3 threads alike."""
    rng = np.random.default_rng(17)
    lengths = np.array([9.0, 7.0])
    x = rng.uniform(-0.5, 1.1, (500, 2)) * lengths  # some below and above the grid: clamped
    ncell = np.array([6, 5])
    sorts = [bin_particles(x, lengths, ncell, k) for k in (1, 2, 3)]
    cell_of, start, order = sorts[0]
    k = np.clip(np.floor(x * (ncell / lengths)), 0, ncell - 1).astype(np.int64)
    assert np.array_equal(cell_of, k[:, 0] + ncell[0] * k[:, 1])
    assert np.array_equal(order, np.argsort(cell_of, kind="stable"))
    assert np.array_equal(start, np.concatenate([[0], np.cumsum(np.bincount(cell_of, minlength=30))]))
    for got in sorts[1:]:
        assert all(np.array_equal(a, b) for a, b in zip(got, sorts[0]))


def test_block_average_of_ar1_process():
    """AR(1) with phi: the standard error of the mean is sqrt(tau_int var / n), known exactly."""
    rng = np.random.default_rng(11)
    phi, n, reps = 0.9, 2**16, 24
    errs, means = [], []
    for _ in range(reps):
        e = rng.normal(size=n)
        y = np.empty(n)
        y[0] = e[0] / np.sqrt(1 - phi**2)
        for k in range(1, n):
            y[k] = phi * y[k - 1] + e[k]
        est = block_average(y)
        errs.append(est.err)
        means.append(est.mean)
    exact = np.sqrt((1 + phi) / (1 - phi) / (1 - phi**2) / n)
    assert np.median(errs) == pytest.approx(exact, rel=0.15)
    # the error bars describe the actual scatter of the means
    assert np.std(means, ddof=1) == pytest.approx(exact, rel=0.4)


def test_period_average_of_an_underdamped_oscillation():
    """AR(2) with complex roots r exp(+-i w) (a noise-driven oscillator of period 2 pi / w, decay time 1/(1 - r)
    = 12 periods) plus white noise: the standard error of the mean is sqrt((1/(1 - a1 - a2)^2 + s^2) / n)
    exactly (the spectrum at zero frequency).  The blocking's largest level sits on the hump at half a period
    (five times the error); blocks of whole periods give the error, conservatively, and the means scatter by it."""
    from scipy.signal import lfilter

    rng = np.random.default_rng(12)
    r, period, s, n, reps = 0.9995, 165.0, 1.0, 2**15, 32
    a1, a2 = 2 * r * np.cos(2 * np.pi / period), -r * r
    exact = np.hypot(1.0 / (1 - a1 - a2), s) / np.sqrt(n)
    per, blk, means, found = [], [], [], []
    for _ in range(reps):
        y = lfilter([1.0], [1.0, -a1, -a2], rng.normal(size=n + 20000))[20000:] + s * rng.normal(size=n)
        per.append(period_average(y).err)
        blk.append(block_average(y).err)
        means.append(y.mean())
        found.append(dominant_period(y))
    assert np.median(found) == pytest.approx(period, rel=0.02)
    assert np.median(blk) > 3 * exact
    assert np.median(per) == pytest.approx(exact, rel=0.4)
    assert np.median(per) == pytest.approx(np.std(means, ddof=1), rel=0.35)


def test_block_average_needs_samples():
    with pytest.raises(ValueError, match="series"):
        block_average(np.ones(5))
