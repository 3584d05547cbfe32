"""The uniform refinement's passes made in blocks of elements (issue 20 item 2: the temporaries stay in
the cache and are not fresh memory): every value equals the one pass over the whole mesh, bit for bit,
whatever the block size (blocks of a few elements here, so that a small mesh has many, the last one
short), and equals the one pass that was there before (kept below as the reference)."""

import numpy as np
import pytest
from mesh_samples import grid_mesh

from fourtle.core import mesh_analysis as MA
from fourtle.core import mesh_fast as MF


def _one_pass(points: np.ndarray, triangles: np.ndarray, order: bool = False):
    """The one pass of session 12's start (4e2a657), kept as the reference."""
    pts = np.asarray(points, dtype=np.float64)
    tri = np.asarray(triangles, dtype=np.int64)
    i0, i1, i2 = tri[:, 0], tri[:, 1], tri[:, 2]
    with np.errstate(all="ignore"):
        # (each coordinate gathered once; the differences in the gathered arrays where they are free)
        px, py = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
        x0, x1, x2 = px[i0], px[i1], px[i2]
        fx01 = x1 - x0
        fx12 = np.subtract(x2, x1, out=x1)
        fx02 = np.subtract(x2, x0, out=x2)
        y0, y1, y2 = py[i0], py[i1], py[i2]
        fy01 = y1 - y0
        fy12 = np.subtract(y2, y1, out=y1)
        fy02 = np.subtract(y2, y0, out=y2)
        del x0, y0
        if MF._all_safe(pts[:, :2]):  # (nearly always: no per-element check)
            safe = None
        else:
            safe = np.ones(len(tri), dtype=bool)
            for v in (fx01, fy01, fx02, fy02, fx12, fy12):
                av = np.abs(v)
                safe &= (av == 0) | ((av >= MA._SAFE_LO) & (av <= MA._SAFE_HI))
        left, right = fx01 * fy02, fy01 * fx02
        det = left - right
        np.abs(left, out=left)
        np.abs(right, out=right)
        det_err = np.add(left, right, out=left)
        det_err *= MA._CCW_BOUND
        del right
        sure = np.abs(det) > det_err
        if safe is not None:
            sure &= safe
        x = np.multiply(fx12, fx12, out=fx12)
        x += np.multiply(fy12, fy12, out=fy12)
        y = np.multiply(fx02, fx02, out=fx02)
        y += np.multiply(fy02, fy02, out=fy02)
        z = np.multiply(fx01, fx01, out=fx01)
        z += np.multiply(fy01, fy01, out=fy01)
        del fy12, fy02, fy01
        if order:  # (x, y, z: e12, e02, e01)
            od = MF.edge_order(z, x, y)
        # a sorting network: values moved, none rounded
        m1 = np.maximum(x, y)
        n1 = np.minimum(x, y, out=x)
        La = np.maximum(m1, z)
        t = np.minimum(m1, z, out=m1)
        Lb = np.maximum(n1, t, out=y)
        Lc = np.minimum(n1, t, out=z)
        del t, n1
        apart = (La - Lb) > MA._LEN_REL * La
        apart &= (Lb - Lc) > MA._LEN_REL * Lb
        if safe is not None:
            apart &= safe
    # a repeated vertex makes a squared edge 0 (or NaN): the vertices compared there only
    same = np.zeros(len(tri), bool)
    q = np.flatnonzero(~(Lc > 0))
    if q.size:
        tq = tri[q]
        same[q] = (tq[:, 0] == tq[:, 1]) | (tq[:, 1] == tq[:, 2]) | (tq[:, 0] == tq[:, 2])
    if order:
        return (La, Lb, Lc), det, det_err, same, sure, apart, od
    return (La, Lb, Lc), det, det_err, same, sure, apart


def _cases():
    pts, tri = grid_mesh(9, 7, jitter=0.3, seed=5)
    rng = np.random.default_rng(3)
    tri = np.concatenate([tri, rng.integers(0, len(pts), (300, 3))])  # every order, repeated vertices too
    tri[:5, 1] = tri[:5, 0]
    # differences past the float filters' range (their products still finite and normal): the
    # per-element check decides
    huge = pts * 2.0**483
    tiny = pts * 2.0**-483
    nan = pts.copy()
    nan[3] = np.nan
    assert not MF._all_safe(huge) and not MF._all_safe(tiny) and MF._all_safe(pts)
    return {"plain": (pts, tri), "huge": (huge, tri), "tiny": (tiny, tri), "nan": (nan, tri),
            "3-d": (np.c_[pts, np.zeros(len(pts))], tri)}


def _flat(floats):
    return [*floats[0], *floats[1:]]


@pytest.mark.parametrize("name", ["plain", "huge", "tiny", "nan", "3-d"])
@pytest.mark.parametrize("block", [1, 7, 64])
def test_element_floats_in_blocks_equal_one_pass(monkeypatch, name, block):
    pts, tri = _cases()[name]
    for order in (False, True):
        want = _flat(_one_pass(pts, tri, order=order))
        for size in (block, 1 << 30):  # many blocks, and one
            monkeypatch.setattr(MF, "_EF_BLOCK", size)
            got = _flat(MF.element_floats(pts, tri, order=order))
            assert len(got) == len(want) == (9 if order else 8)
            for k, (a, b) in enumerate(zip(got, want)):
                assert a.dtype == b.dtype and a.shape == b.shape == (len(tri),), k
                assert a.tobytes() == b.tobytes(), (name, size, order, k)


def test_large_refinements_run_on_small_pages(monkeypatch):
    """numpy's huge-page advice is off while ``refine_trimesh`` makes SMALL_PAGES_FACES faces or more
    (mesh_fast.small_pages), as it was below that and after; ``from_arrays`` leaves it as it is;
    FOURTLE_HUGE_PAGES=1 keeps it."""
    import fourtle.io.mesh_read as RD
    from fourtle.core import mesh_refine as MR

    get = MF.huge_page_advice
    if get() is None or MF._madvise_switch() is None:
        pytest.skip("this numpy has no huge-page switch")
    seen = {"read": [], "refine": []}
    real_floats, real_edges = RD.element_floats, MR._edge_numbers

    def floats(*a, **k):
        seen["read"].append(get())
        return real_floats(*a, **k)

    def edges(*a, **k):
        seen["refine"].append(get())
        return real_edges(*a, **k)

    monkeypatch.setattr(RD, "element_floats", floats)
    monkeypatch.setattr(MR, "_edge_numbers", edges)
    pts, tri = grid_mesh(4, 3, jitter=0.2, seed=1)
    monkeypatch.setattr(MR, "SMALL_PAGES_FACES", len(tri) * 16)  # level 2 and above
    was = MF._madvise_switch()(True)
    try:
        for setting, expected in ((None, False), ("1", True)):
            if setting is None:
                monkeypatch.delenv("FOURTLE_HUGE_PAGES", raising=False)
            else:
                monkeypatch.setenv("FOURTLE_HUGE_PAGES", setting)
            for v in seen.values():
                v.clear()
            mesh = RD.from_arrays(pts, tri)
            assert get() is True
            for level in (1, 2, 3):
                MR.refine_trimesh(mesh, level)
                assert get() is True
            assert seen["read"] == [True] and seen["refine"] == [True, expected, expected]
    finally:
        MF._madvise_switch()(was)


def test_a_level_too_large_is_said_before_any_other_work():
    """refine_trimesh checks the level first (the small-pages choice counts faces from it): a level of
    2^70 or 1e300 is one clear error, not a computation of 4^level."""
    import fourtle.io.mesh_read as RD
    from fourtle.core import mesh_refine as MR
    from fourtle.core.errors import FourtleError, LevelTooLargeError

    mesh = RD.from_arrays(np.array([[0, 0], [1, 0], [0.3, 0.8]]), np.array([[0, 1, 2]]))
    for level in (2**70, 1e300, 10**8):
        with pytest.raises(LevelTooLargeError, match="at most|between"):
            MR.refine_trimesh(mesh, level)
    for level in (-1, "a", 2.5):
        with pytest.raises(FourtleError, match="mesh level"):
            MR.refine_trimesh(mesh, level)


def _edge_cases():
    pts, tri = grid_mesh(9, 7, jitter=0.3, seed=5)
    fan = np.array([[0, 1, k] for k in range(2, 40)])  # one edge (0, 1) in 38 elements: a run over blocks
    rng = np.random.default_rng(8)
    return {"grid": (tri, len(pts)), "fan": (np.concatenate([fan, tri[:9]]), len(pts)),
            "random": (rng.integers(0, 30, (500, 3)), 30), "one": (tri[:1], len(pts))}


@pytest.mark.parametrize("name", ["grid", "fan", "random", "one"])
@pytest.mark.parametrize("block", [1, 2, 5, 64])
def test_edge_numbers_in_blocks_equal_np_unique(monkeypatch, name, block):
    from test_uniform_forms import _unique_numbering

    from fourtle.core import mesh_refine as MR

    tri, V = _edge_cases()[name]
    tri = np.asarray(tri, np.int64)
    want = _unique_numbering(tri, V)
    calls = []
    real = MR._edge_numbers_blocked
    monkeypatch.setattr(MR, "_edge_numbers_blocked", lambda *a: calls.append(1) or real(*a))
    for size in (block, 1 << 30):  # many blocks (runs of equal keys across them), and the one pass
        monkeypatch.setattr(MR, "_EDGE_BLOCK", size)
        calls.clear()
        for first, step in ((0, 1), (V, 1), (V - 1, 7), (2**31 - 1 - 3 * len(tri), 1), (2**31 - 3 * len(tri), 1)):
            u, w, eid, edges = MR._edge_numbers(tri, V, first, step)
            assert np.array_equal(u, want[0]) and np.array_equal(w, want[1])
            assert np.array_equal(edges, np.stack([want[0], want[1]], axis=1))
            # in blocks int32 where every number fits (first + step·3T below 2^31), else int64
            small = len(tri) > size and first + step * 3 * len(tri) < 2**31
            assert eid.dtype == (np.int32 if small else np.int64) and eid.shape == (len(tri), 3)
            assert np.array_equal(eid, first + step * want[2]), (size, first, step)
        assert len(calls) == (5 if len(tri) > size else 0)
