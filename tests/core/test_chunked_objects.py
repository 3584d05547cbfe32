"""The object-integer steps done in blocks (so a worker thread lets the window run between them)
give exactly what one call gives: small blocks crossing the input against one block."""
import math

import numpy as np
import pytest

from fourtle.core import mesh_analysis as MA
from fourtle.core import rivara


def _objects(rng, n, bits):
    return np.array([int(v) << bits for v in rng.integers(-1000, 1000, n)], dtype=object) + \
        np.array([int(v) for v in rng.integers(0, 1 << 40, n)], dtype=object)


@pytest.fixture
def data():
    rng = np.random.default_rng(7)
    P, T = 60, 203
    X, Y = _objects(rng, P, 80), _objects(rng, P, 80)
    tri = np.array([rng.choice(P, 3, replace=False) for _ in range(T)], dtype=np.int64)
    return X, Y, tri


@pytest.mark.parametrize("chunk", [1, 7, 64, 202, 203])
def test_rivara_blocks_equal_one_call(data, monkeypatch, chunk):
    X, Y, tri = data
    want_t, want_v = rivara._triples_of(X, Y, tri), rivara._edge_vectors(X, Y, tri)
    assert want_v.dtype == np.float64 and len(want_t) == len(tri)
    monkeypatch.setattr(rivara, "OBJ_CHUNK", chunk)
    assert rivara._triples_of(X, Y, tri) == want_t
    got = rivara._edge_vectors(X, Y, tri)
    assert got.shape == want_v.shape and got.tobytes() == want_v.tobytes()


@pytest.mark.parametrize("chunk", [1, 5, 50, 99])
def test_atan2_deg_blocks_equal_one_call(monkeypatch, chunk):
    rng = np.random.default_rng(3)
    d = [int(v) for v in rng.integers(1, 1 << 60, 90)] + [1, 10**400, 1, 5, 7, 1 << 2000, 3, 0, 2, 4]
    x = [int(v) for v in rng.integers(-(1 << 30), 1 << 30, 90)] + [0, 1, -(10**300), 10**200, -3, 1, 1 << 1100, 5, -7, 9]
    d, x = np.array(d, dtype=object), np.array(x, dtype=object)
    want = MA._atan2_deg(d, x)
    monkeypatch.setattr(MA, "_OBJ_CHUNK", chunk)
    got = MA._atan2_deg(d, x)
    assert got.tobytes() == want.tobytes()
    from fourtle.core import exact
    ref = [math.degrees(exact._atan2_exact(int(p), int(q))) for p, q in zip(d, x)]
    assert got.tolist() == ref


@pytest.mark.parametrize("chunk", [1, 4, 33])
def test_element_triples_blocks_equal_one_call(monkeypatch, chunk):
    rng = np.random.default_rng(5)
    pts = rng.random((40, 2)) * 1e6
    pts[5] = pts[6]  # a repeated point: a degenerate element
    tri = np.array([rng.choice(40, 3, replace=False) for _ in range(99)] + [[5, 6, 7]], dtype=np.int64)
    want = MA.element_triples(pts, tri)
    assert want[0][-1] is None and want[1]
    monkeypatch.setattr(MA, "_OBJ_CHUNK", chunk)
    assert MA.element_triples(pts, tri) == want


@pytest.mark.parametrize("chunk", [1, 3, 10, 11])
def test_distinct_in_blocks_equals_the_set(monkeypatch, chunk):
    t = [(5, 4, 1), (3, 2, 2), (5, 4, 1), (10**30, 7, 1), (3, 2, 2), (1, 1, 1), (5, 4, 1),
         (10**30, 7, 1), (9, 8, 2), (1, 1, 1), (2, 1, 1)]
    monkeypatch.setattr(rivara, "OBJ_CHUNK", chunk)
    assert rivara._distinct_count(t) == len(set(t)) == 6
    assert rivara._distinct_count([]) == 0


def _shapes():
    rng = np.random.default_rng(11)
    pts = rng.random((30, 2)) * 1e5
    tri = np.array([rng.choice(30, 3, replace=False) for _ in range(60)], dtype=np.int64)
    shapes = list(dict.fromkeys(t for t in MA.element_triples(pts, tri)[0] if t is not None))
    shapes += [(2, 1, 1), (3, 2, 2), (1, 1, 1), (10**40 + 1, 10**40, 3)]  # right, acute, equilateral, huge
    return shapes


def _base_fields(b):
    return (b.K.tobytes(), b.cs.tobytes(), b.N.tobytes(), b.case.tobytes(), b.shape.tobytes(), b.j.tobytes(),
            b.A.tolist(), b.B.tolist(), b.C.tolist(), b.trip, b.alpha.tobytes(), b.bs.tobytes(),
            b.bg.tobytes(), b.r.tobytes())


def test_exact_base_blocks_equal_one_call(monkeypatch):
    shapes = _shapes()
    bins = [i * 7.5 for i in range(9)]
    big = [60 + i * 15.0 for i in range(9)]
    n = len(shapes)
    want = _base_fields(MA._exact_base(shapes, lambda s: s, bins, big))
    assert len(want[9]) > n  # the classes of every orbit
    for chunk in range(1, n + 2):
        monkeypatch.setattr(MA, "_OBJ_CHUNK", chunk)
        assert _base_fields(MA._exact_base(shapes, lambda s: s, bins, big)) == want, chunk


@pytest.mark.parametrize("chunk", [1, 2, 5])
def test_floats_in_blocks(monkeypatch, chunk):
    x = np.array([3, -(1 << 60) - 1, 7, 10**20 + 1, 5], dtype=object)
    monkeypatch.setattr(MA, "_OBJ_CHUNK", chunk)
    assert MA._floats(x).tobytes() == x.astype(np.float64).tobytes()
    with pytest.raises(OverflowError):
        MA._floats(np.array([1, 2, 3, 10**400, 4], dtype=object))
    assert MA._floats(np.array([], dtype=object)).dtype == np.float64
