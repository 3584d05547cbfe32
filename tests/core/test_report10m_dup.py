"""The duplicate-point check of a 10 M-element mesh (issue 20 item 1): its 5 M points have ~2 900
chance equal 32-bit hashes, where np.isin (which it used) sorts every hash again (1.0 s against
0.03 s for 500 k points).  The candidates are now found by a table of the hashes' top bits and a
binary search: the same positions as np.isin, checked here where they may differ (the ends of the
int32 range, hashes past the last or before the first equal one, repeated values, top bits shared
with no equal value)."""

from __future__ import annotations

import numpy as np

from fourtle.io.mesh_read import _duplicate_points, _positions_in


def test_the_candidates_are_np_isin_s():
    rng = np.random.default_rng(11)
    lo, hi = np.iinfo(np.int32).min, np.iinfo(np.int32).max
    for n, k in ((50, 3), (2000, 40), (200_000, 3000)):
        h = rng.integers(lo, hi, n, endpoint=True, dtype=np.int64).astype(np.int32)
        h[:4] = [lo, hi, 0, -1]
        rep = np.sort(np.r_[rng.choice(h, k), [lo, hi, 0, -1], rng.choice(h, 5)]).astype(np.int32)
        near = (rep[: k // 2].astype(np.int64) ^ 1).astype(np.int32)  # same top bits, other value
        h = np.r_[h, near, rep + 0]
        got = _positions_in(h, rep)
        assert np.array_equal(got, np.flatnonzero(np.isin(h, rep)))
        assert len(got) >= len(rep)
    rep = np.array([-5, 7], dtype=np.int32)  # every hash below, between and above them
    h = np.array([lo, -6, -5, 0, 7, 8, hi], dtype=np.int32)
    assert _positions_in(h, rep).tolist() == [2, 4]


def test_a_duplicate_among_chance_equal_hashes_is_found():
    """300 k random points: a few pairs of them have equal 32-bit hashes by chance (candidates that
    are not duplicates), and one real duplicate among them: the pair a lexsort of all points finds."""
    rng = np.random.default_rng(12)
    p = rng.random((300_000, 2))
    hs = np.sort(_hashes(p))
    assert (hs[1:] == hs[:-1]).sum() >= 3  # (chance equal hashes: candidates, no duplicate)
    assert _duplicate_points(p) is None
    p[250_000] = p[1234]
    p[7], p[8] = [-0.0, 0.25], [0.0, 0.25]  # equal as floats
    o = np.lexsort((p[:, 1], p[:, 0]))
    same = (p[o][1:] == p[o][:-1]).all(axis=1)
    k = int(np.argmax(same))
    assert _duplicate_points(p) == tuple(sorted((int(o[k]), int(o[k + 1])))) == (7, 8)
    p[8] = [0.5, 0.5]
    assert _duplicate_points(p) == (1234, 250_000)


def _hashes(p):  # (as _duplicate_points hashes the points)
    h1, h2 = np.uint64(0x9E3779B97F4A7C15), np.uint64(0xC2B2AE3D27D4EB4F)
    with np.errstate(over="ignore"):
        hx, hy = (p[:, 0] + 0.0).view(np.uint64), (p[:, 1] + 0.0).view(np.uint64)
        h = hx * h1 + (hy ^ (hy >> np.uint64(29))) * h2
    h ^= h >> np.uint64(32)
    return h.astype(np.uint32).view(np.int32)
