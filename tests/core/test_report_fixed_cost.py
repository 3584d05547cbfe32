"""The fixed cost of a small mesh's report (issue 20 item 1): the few-at-a-time paths on Python
integers give the values of the array paths, field by field and bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from fourtle.core import mesh_analysis as MA
from fourtle.core import mesh_fast as F
from fourtle.core.orbit import compute_orbit


def _needle(n):
    """A shape whose obtuse run is about ``n`` classes long."""
    for k in range(2, 4000, 3):  # the vertices (0, 0), (k, 0), (m, 1)
        m = k // 3
        t = MA.exact.reduce_triple(MA.exact.sort_desc(k * k, m * m + 1, (k - m) ** 2 + 1))
        if compute_orbit(t).first_nonobtuse >= n:
            return t
    raise AssertionError(n)


def _shapes(seed=11, n=40):
    rng = np.random.default_rng(seed)
    pts = rng.random((30, 2)) * 1e5
    tri = np.array([rng.choice(30, 3, replace=False) for _ in range(n)], dtype=np.int64)
    shapes = list(dict.fromkeys(t for t in MA.element_triples(pts, tri)[0] if t is not None))
    return shapes + [(2, 1, 1), (3, 2, 2), (1, 1, 1), (10**40 + 1, 10**40, 3), (5, 4, 1), (10, 5, 1)]


def _fields(b):
    return (b.K.tobytes(), b.cs.tobytes(), b.N.tobytes(), b.case.tobytes(), b.shape.tobytes(), b.j.tobytes(),
            b.A.tolist(), b.B.tolist(), b.C.tolist(), b.trip, b.alpha.tobytes(), b.bs.tobytes(),
            b.bg.tobytes(), b.r.tobytes(), b.K.dtype, b.bs.dtype, b.bg.dtype, b.r.dtype, b.alpha.dtype)


@pytest.mark.parametrize("which", ["mesh", "needles", "one", "none", "bins"])
def test_exact_base_of_a_few_shapes_as_the_arrays(monkeypatch, which):
    bins, big = MA.SMALLEST_BINS, MA.LARGEST_BINS
    if which == "mesh":
        shapes = _shapes()
    elif which == "needles":  # obtuse runs past the arrays' one-at-a-time limit (64), and 2-cycles
        shapes = [_needle(70), _needle(8), (2, 1, 1), (9, 8, 2), _needle(30)]
    elif which == "one":
        shapes = [(5, 4, 1)]
    elif which == "none":
        shapes = []
    else:  # bins of steps that are not integers, a class on a bin edge (30°, 90°)
        shapes = _shapes(3, 20) + [(3, 1, 1), (4, 3, 1)]
        bins, big = [i * 7.5 for i in range(9)], [60 + i * 15.0 for i in range(9)]
    assert len(shapes) <= MA.FEW_SHAPES
    calls = []
    real = MA._exact_base_few
    monkeypatch.setattr(MA, "_exact_base_few", lambda *a: calls.append(1) or real(*a))
    got = _fields(MA._exact_base(shapes, lambda s: s, bins, big))
    assert calls
    monkeypatch.setattr(MA, "FEW_SHAPES", -1)
    assert got == _fields(MA._exact_base(shapes, lambda s: s, bins, big))


def test_a_long_obtuse_run_takes_the_arrays_path(monkeypatch):
    t = _needle(40)
    monkeypatch.setattr(MA, "_FEW_RUN", 20)
    assert MA._exact_base_few([t, (2, 1, 1)], lambda s: s, MA.SMALLEST_BINS, MA.LARGEST_BINS) is None
    assert MA._exact_base_few([(2, 1, 1)], lambda s: s, MA.SMALLEST_BINS, MA.LARGEST_BINS) is not None


def test_a_degenerate_shape_is_said_as_before():
    with pytest.raises(MA.MeshError, match="Element 7: .*degenerate"):
        MA._exact_base([(2, 1, 1), (4, 1, 1)], lambda s: 7, MA.SMALLEST_BINS, MA.LARGEST_BINS)


@pytest.mark.parametrize("d", [
    {"a": 1, "b": [1, 2.5, -0.0, 1e300, 1e-320, True, False, None], "c": {}, "d": [], "e": {"x": [[], [{}]]}},
    {"file": "é\u2028\"\\\n\t\x00 ∞", "n": [float("nan"), float("inf"), -float("inf")], "t": (1, "two", (3,))},
    {1: "int key", 2.5: "float key", True: "true key", None: "none key", False: [0.1, 1 / 3]},
    {"deep": [[[[[1, [2, {"k": [3]}]]]]]], "big": 10**40, "neg": -7, "s": ""},
])
def test_the_indented_json_is_json_dumps(d):
    import json

    assert MA._dumps_indented(d) == json.dumps(d, indent=2, ensure_ascii=False)


def test_a_value_json_does_not_know_is_said_by_json():
    import json

    with pytest.raises(TypeError, match="int64"):
        MA._dumps_indented({"a": [np.int64(3)]})
    loop: list = []
    loop.append(loop)
    with pytest.raises(ValueError, match="Circular"):
        MA._dumps_indented({"a": loop})
    assert MA._dumps_indented({"a": np.float64(0.1)}) == json.dumps({"a": np.float64(0.1)}, indent=2)


def test_the_join_of_a_few_and_of_many_numbers(monkeypatch):
    sep = ",\n    "
    rng = np.random.default_rng(5)
    cases = [np.array([0]), np.array([0, 1, 9, 10, 99, 100, 999, 1000, 10**17]), np.arange(MA._JOIN_FEW + 3),
             rng.integers(0, 10**6, 50), np.sort(rng.choice(10**6, 30, replace=False))]
    for few in (MA._JOIN_FEW, 0):
        monkeypatch.setattr(MA, "_JOIN_FEW", few)
        for v in cases:
            assert MA._join_ints(v.astype(np.int64), sep) == sep.join(map(str, v.tolist()))


@pytest.mark.parametrize("n", [0, 1, 2, 5, 64, 65])
def test_the_inverses_of_a_few_residues(monkeypatch, n):
    rng = np.random.default_rng(n)
    x = rng.integers(0, F._P, n)
    x[: n // 3] = 0
    got = F._invmod_batch(x)
    monkeypatch.setattr(F, "_INV_FEW", -1)
    assert got.dtype == np.int64 and np.array_equal(got, F._invmod_batch(x))
    assert np.array_equal(got, np.where(x == 0, 0, F._invmod(x)))
    assert ((got * x) % F._P == (x != 0)).all()


def _square(area):
    triangle = pytest.importorskip("triangle")
    r = triangle.triangulate({"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])}, area)
    return r["vertices"], r["triangles"].astype(np.int64)


def _flat_grid():
    """Class 0 of one shape is class 1 of another, exactly (a flat dyadic grid)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from mesh_samples import grid_mesh

    pts, tri = grid_mesh(6, 2, jitter=0.1, seed=0)
    pts = np.round(pts * 64) / 64
    pts[:, 1] *= 0.02
    return pts, tri


@pytest.mark.parametrize("make", [lambda: _square("qa0.004"), lambda: _square("qa0.0005"), _flat_grid])
def test_a_few_candidate_classes_compared_exactly_at_once(monkeypatch, make):
    """A few candidates skip the filters (their exact triples, one at a time); the numbers, the
    exact angles of the worst classes and the report are those of the filters and of the exact path."""
    from fourtle.core.mesh_analysis import analyze_mesh, analyze_mesh_exact
    from fourtle.io.mesh_read import from_arrays

    pts, tri = make()
    filtered: list = []
    real = F.FastTables._may_be_similar
    monkeypatch.setattr(F.FastTables, "_may_be_similar", lambda self, cl, run: filtered.append(len(cl)) or real(self, cl, run))
    r = analyze_mesh(from_arrays(pts, tri))
    u = r._t.uid
    text = r.to_json()
    assert not filtered  # (a few candidates: no filter)
    cl = np.arange(min(40, len(r._t.shape)))
    few_triples, few_alpha = r._t._class_triples(cl), r._t._exact_alpha_of(cl).tobytes()  # (the few path)
    monkeypatch.setattr(F, "_FEW_CLASSES", 0)
    r0 = analyze_mesh(from_arrays(pts, tri))
    assert filtered
    assert np.array_equal(u, r0._t.uid) and text == r0.to_json()
    assert np.array_equal(u, analyze_mesh_exact(from_arrays(pts, tri))._t.uid)
    assert few_triples == r0._t._class_triples(cl)  # (the arrays' path)
    assert few_alpha == r0._t._exact_alpha_of(cl).tobytes()


@pytest.mark.parametrize("least", [0, 10**9])
def test_the_residues_by_shifts_are_those_of_the_division(monkeypatch, least):
    monkeypatch.setattr(F, "_MODP_MIN", least)  # (by shifts, and by the division)
    P = F._P
    rng = np.random.default_rng(2)
    x = np.concatenate([rng.integers(0, 2**63 - 1, 5000, dtype=np.int64), rng.integers(0, 3 * P, 5000),
                        np.array([0, 1, P - 1, P, P + 1, 2 * P, 2**31, 2**32 - 1, 3 * 2**31, P * P, 2**62,
                                  2**63 - 1, (P - 1) ** 2 * 2], dtype=np.int64)])
    got = F._modp(x)
    assert got.dtype == np.int64 and np.array_equal(got, x % P)
    assert int(F._modp(np.int64(P + 5))) == 5
    a, b = rng.integers(0, P, 3000), rng.integers(0, P, 3000)
    assert np.array_equal(F._mulmod(a, b), (a * b) % P)


@pytest.mark.parametrize("scale", [1.0, 1e-5, 2.0**-1000, 1e300, 5e-324])
def test_the_residues_from_the_float_bits_are_those_of_frexp(scale):
    rng = np.random.default_rng(8)
    v = np.concatenate([(rng.random(6000) - 0.3) * scale, [0.0, -0.0, scale, -scale, 3 * scale]])
    if scale == 1.0:
        v[:5] = [1e-300, -2.5e-200, 1e300, 7.0, 0.0]  # (exponents far apart)
    got = F._residues(v)
    assert got.dtype == np.int64 and np.array_equal(got, F._residues_frexp(v))
    assert np.array_equal(F._residues(np.zeros(5)), np.zeros(5, dtype=np.int64))


def test_the_repeated_values_are_those_of_unique_counts():
    rng = np.random.default_rng(9)
    for h in (rng.integers(0, 50, 300), rng.integers(-1, 3, 20), np.array([5]), np.zeros(0, np.int64),
              np.array([7, 7]), rng.integers(0, 2**62, 1000)):
        _, inv, cnt = np.unique(h, return_inverse=True, return_counts=True)
        assert np.array_equal(F._repeated(h), (cnt[inv] > 1).reshape(-1))


def test_a_few_triples_of_a_point_that_is_not_finite_are_left_to_the_arrays():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.25, 0.5], [np.nan, 1.0], [np.inf, 0.0]])
    tri = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4]])
    assert F._few_triples(pts, tri, np.array([0])) == [(16, 13, 5)]  # (1.0625, 0.8125, 0.3125 times 16)
    assert F._few_triples(pts, tri, np.array([0, 1])) is None
    assert F._few_triples(pts, tri, np.array([2])) is None
