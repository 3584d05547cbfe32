"""The incremental local refinement (issue 20 item 3) against today's: ``refine_step`` keeps the
edges, their elements and the coordinates from step to step and updates them; the reference
below is the implementation it replaced (every step rebuilt and sorted the whole mesh's edges,
doubled every coordinate when the grid halved).  After random markings over many steps, on gmsh
and Triangle meshes, both give the same mesh bit for bit: points (exact and float), elements in
the same order, longest edges, origins, parents, bisected edges, statistics."""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from fourtle.core import rivara as R
from fourtle.core.errors import FourtleError
from fourtle.io.mesh_read import from_arrays, read_mesh

sys.path.insert(0, str(Path(__file__).parent))
from mesh_samples import gmsh_square_with_hole, grid_mesh  # noqa: E402


# ------------------------------------------------------------------ the reference (before issue 20)

def _ref_longest_float(P, tri):
    p = P[tri]
    eps = 2.0**-52
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        d = np.stack([p[:, 2] - p[:, 1], p[:, 0] - p[:, 2], p[:, 1] - p[:, 0]], axis=1)
        L = (d * d).sum(axis=2)
        M = np.abs(p).max(axis=(1, 2))
        err = 8 * eps * M[:, None] * np.abs(d).sum(axis=2) + 6 * eps * L + 1e-300
        k = np.argmax(L, axis=1)
        rows = np.arange(tri.shape[0])
        top, etop = L[rows, k], err[rows, k]
        gap = top[:, None] - L - etop[:, None] - err
        gap[rows, k] = np.inf
        sure = (gap > 0).all(axis=1) & np.isfinite(L).all(axis=1) & (top > 1e-290) & (M < 1e150)
    return k.astype(np.int8), ~sure


def _ref_longest(X, Y, tri, P=None):
    if tri.shape[0] == 0:
        return np.empty(0, np.int8)
    if P is not None:
        k, unsure = _ref_longest_float(P, tri)
        if unsure.any():
            k[unsure] = _ref_longest(X, Y, tri[unsure])
        return k
    e = R._squared_edges(X, Y, tri)
    k = np.zeros(tri.shape[0], np.int8)
    best = e[:, 0]
    for j in (1, 2):
        better = e[:, j] > best
        k[better] = j
        best = np.where(better, e[:, j], best)
    return k


def _ref_edges(tri):
    T = tri.shape[0]
    a = np.concatenate([tri[:, 1], tri[:, 2], tri[:, 0]])
    b = np.concatenate([tri[:, 2], tri[:, 0], tri[:, 1]])
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    n = int(tri.max()) + 1 if T else 1
    uniq, inv = np.unique(lo * n + hi, return_inverse=True)
    return np.column_stack([uniq // n, uniq % n]), inv.reshape(3, T).T.copy()


def _ref_edge_elements(E, n_edges):
    T = E.shape[0]
    flat = E.ravel()
    owner = np.repeat(np.arange(T, dtype=np.int64), 3)
    order = np.argsort(flat, kind="stable")
    fe, fo = flat[order], owner[order]
    out = np.full((n_edges, 2), -1, np.int64)
    first = np.ones(fe.size, bool)
    first[1:] = fe[1:] != fe[:-1]
    out[fe[first], 0] = fo[first]
    out[fe[~first], 1] = fo[~first]
    return out


def reference_step(m, mask):
    """Today's ``refine_step`` before issue 20, on the arrays of a mesh ``m`` (a namespace of X, Y,
    exp, triangles, longest, P, step); returns the same namespace for the new mesh and the info."""
    tri = m.triangles
    T = tri.shape[0]
    ends, E = _ref_edges(tri)
    edge_elems = _ref_edge_elements(E, ends.shape[0])
    cut = np.zeros(ends.shape[0], bool)
    longest_edge = E[np.arange(T), m.longest]
    front = np.unique(E[mask].ravel())
    cut[front] = True
    while front.size:
        elems = edge_elems[front].ravel()
        elems = np.unique(elems[elems >= 0])
        le = longest_edge[elems]
        new = np.unique(le[~cut[le]])
        cut[new] = True
        front = new
    ce = np.flatnonzero(cut)
    a, b = ends[ce, 0], ends[ce, 1]
    X, Y, exp = m.X, m.Y, m.exp
    sx, sy = X[a] + X[b], Y[a] + Y[b]
    if sx.size and (np.any(sx % 2 != 0) or np.any(sy % 2 != 0)):
        X, Y, exp = X * 2, Y * 2, exp - 1
        mx, my = sx, sy
    else:
        mx, my = sx // 2, sy // 2
    n0 = X.shape[0]
    X = R._coords(np.concatenate([X, mx]))
    Y = R._coords(np.concatenate([Y, my]))
    Pf = np.concatenate([m.P, R._floats(mx, my, exp)])
    mid = np.full(ends.shape[0], -1, np.int64)
    mid[ce] = n0 + np.arange(ce.size)
    L = m.longest.astype(np.int64)
    rows = np.arange(T)
    A, B, C = tri[rows, L], tri[rows, (L + 1) % 3], tri[rows, (L + 2) % 3]
    m_bc, n_ca, n_ab = mid[E[rows, L]], mid[E[rows, (L + 1) % 3]], mid[E[rows, (L + 2) % 3]]
    split = m_bc >= 0
    has_ab, has_ca = n_ab >= 0, n_ca >= 0
    assert not np.any(~split & (has_ab | has_ca))
    keep = ~split
    two, ab = split & ~has_ab & ~has_ca, split & has_ab & ~has_ca
    ca, four = split & ~has_ab & has_ca, split & has_ab & has_ca
    pieces, parents = [tri[keep]], [rows[keep]]

    def add(sel, *faces):
        for f in faces:
            pieces.append(np.column_stack([v[sel] for v in f]))
            parents.append(rows[sel])

    add(two, (A, B, m_bc), (A, m_bc, C))
    add(ab, (A, n_ab, m_bc), (n_ab, B, m_bc), (A, m_bc, C))
    add(ca, (A, B, m_bc), (A, m_bc, n_ca), (n_ca, m_bc, C))
    add(four, (A, n_ab, m_bc), (n_ab, B, m_bc), (A, m_bc, n_ca), (n_ca, m_bc, C))
    new_tri = np.concatenate(pieces).astype(np.int64)
    parent = np.concatenate(parents).astype(np.int64)
    origin = np.where(mask[parent], R.MARKED, R.PROPAGATED).astype(np.int8)
    n_keep = int(keep.sum())
    origin[:n_keep] = R.KEPT
    longest = np.empty(new_tri.shape[0], np.int8)
    longest[:n_keep] = m.longest[keep]
    longest[n_keep:] = _ref_longest(X, Y, new_tri[n_keep:], Pf)
    out = SimpleNamespace(X=X, Y=Y, exp=exp, triangles=new_tri, longest=longest, origin=origin, parent=parent,
                          P=Pf, step=m.step + 1, bisected=np.column_stack([a, b, mid[ce]]).astype(np.int64))
    info = {"marked": int(mask.sum()), "bisected_edges": int(ce.size), "kept": n_keep,
            "cut_by_propagation": int(split.sum() - mask.sum()),
            "from_marked": int((origin == R.MARKED).sum()), "from_propagation": int((origin == R.PROPAGATED).sum())}
    return out, info


def as_reference(lm: R.LocalMesh):
    return SimpleNamespace(X=lm.X, Y=lm.Y, exp=lm.exp, triangles=lm.triangles, longest=lm.longest,
                           origin=lm.origin, parent=lm.parent, P=lm.points(), step=lm.step, bisected=lm.bisected)


def assert_same(new: R.LocalMesh, ref) -> None:
    assert new.exp == ref.exp and new.step == ref.step and new.n_points == ref.X.shape[0]
    assert new.X.dtype == ref.X.dtype and new.Y.dtype == ref.Y.dtype
    assert new.X.tolist() == ref.X.tolist() and new.Y.tolist() == ref.Y.tolist()
    assert np.array_equal(new.points().view(np.int64), ref.P.view(np.int64))  # bit for bit
    for name in ("triangles", "longest", "origin", "parent", "bisected"):
        a, b = getattr(new, name), getattr(ref, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name


def run_both(trimesh, steps: int, seed: int, pick):
    """``steps`` steps of both implementations with markings ``pick(rng, mesh)``; compares each."""
    rng = np.random.default_rng(seed)
    new = R.from_trimesh(trimesh)
    ref = as_reference(new)
    for _ in range(steps):
        mask = pick(rng, new)
        new, info = R.refine_step(new, mask)
        ref, ref_info = reference_step(ref, mask)
        assert info == ref_info
        assert_same(new, ref)
    return new


def random_few(rng, m):
    mask = rng.random(m.n_elements) < max(3 / m.n_elements, 0.02)
    mask[rng.integers(m.n_elements)] = True
    return mask


def near_corner(rng, m):
    """The disc benchmark's marking: the elements near a point, the radius shrinking."""
    from fourtle.core import marking

    x, y = rng.random(2) * 0.2
    return marking.near_point(m.points(), m.triangles, x, y, 0.05 + 0.1 * rng.random())


def delaunay(n, seed, scale=1.0, shift=0.0):
    tr = pytest.importorskip("triangle")
    pts = np.random.default_rng(seed).random((n, 2)) * scale + shift
    t = tr.triangulate({"vertices": pts})
    return from_arrays(t["vertices"], t["triangles"])


@pytest.fixture(scope="module")
def hole_mesh(tmp_path_factory):
    pytest.importorskip("gmsh")
    return read_mesh(gmsh_square_with_hole(tmp_path_factory.mktemp("lf") / "hole.msh", size=0.15))


# ------------------------------------------------------------------ the tests

def test_gmsh_random_markings_equal_reference(hole_mesh):
    m = run_both(hole_mesh, 8, 1, random_few)
    assert m.n_elements > 3 * hole_mesh.n_elements


def test_gmsh_disc_markings_equal_reference(hole_mesh):
    run_both(hole_mesh, 7, 2, near_corner)


@pytest.mark.parametrize("seed", [3, 4])
def test_triangle_random_markings_equal_reference(seed):
    run_both(delaunay(120, seed), 10, seed, random_few)


def test_triangle_big_marking_and_far_coordinates():
    """Most elements marked (many 4T, propagation across the mesh) on coordinates far from the
    origin (the float filter's error bound grows; more rows go to the exact integers)."""
    run_both(delaunay(60, 5, scale=1e-3, shift=1e6), 4, 5, lambda rng, m: rng.random(m.n_elements) < 0.6)


def test_small_int64_grid_equal_reference():
    """A grid mesh of small integers: int64 coordinates, many isosceles ties for the longest edge."""
    pts, tri = grid_mesh(4, 4)
    new = run_both(from_arrays(pts * 4, tri), 6, 6, random_few)
    assert new.X.dtype == np.int64


@pytest.mark.parametrize("block", [1, 7, 32])
def test_float_longest_edges_in_blocks_equal_reference(block, monkeypatch, hole_mesh):
    """The float filter block after block (its temporaries in the cache) says what the one pass over
    the whole mesh said, at every block boundary: the refinement with tiny blocks equals the reference,
    and so does the filter itself on far and tied coordinates."""
    monkeypatch.setattr(R, "LONGEST_BLOCK", block)
    run_both(hole_mesh, 4, 9, near_corner)
    m = delaunay(80, 8, scale=1e-3, shift=1e6)
    pts, tri = grid_mesh(5, 5)  # isosceles ties: every right triangle's legs
    for P, t in ((m.points, m.triangles), (pts.astype(float), tri)):
        got, want = R._longest_float(P, t), _ref_longest_float(P, t)
        assert got[0].dtype == want[0].dtype and np.array_equal(got[0][~want[1]], want[0][~want[1]])
        assert np.array_equal(got[1], want[1])
        assert t.shape[0] > block


def _big_ints(rng, n, bits):
    """``n`` random integers of magnitude below 2^(bits-1) (Python integers)."""
    words = rng.integers(0, 2**32, (n, 3)).tolist()
    return np.array([((w[0] << 64 | w[1] << 32 | w[2]) % (1 << bits)) - (1 << (bits - 1)) for w in words], dtype=object)


def test_limbs_against_python_integers():
    """Coordinates between 2^30 and 2^84 as int64 limbs: every operation a step does on them equals
    the same operation on Python integers (sums, parity, halving, shifts, floats rounded as float())."""
    rng = np.random.default_rng(11)
    for bits in (31, 52, 63, 70, 82):
        a, b = _big_ints(rng, 400, bits), _big_ints(rng, 400, bits)
        a[:4] = [0, -1, 1, -(1 << (bits - 1))]
        la, lb = R._to_limbs(a), R._to_limbs(b)
        assert la.dtype == np.int64 and (la[:, 1] >= 0).all() and (la[:, 1] < 2**32).all()
        assert R._from_limbs(la).tolist() == a.tolist()
        sm = R._limbs_sum(la, lb)
        assert R._from_limbs(sm).tolist() == (a + b).tolist()
        assert R._limbs_odd(sm).tolist() == [bool(v & 1) for v in (a + b).tolist()]
        even = (a + b) - ((a + b) & 1)
        assert R._from_limbs(R._limbs_half(R._to_limbs(even))).tolist() == (even >> 1).tolist()
        for sh in (1, 5, 31, 33) if bits <= 50 else (1,):
            assert R._from_limbs(R._limbs_shifted(la, sh)).tolist() == (a << sh).tolist()
        for e in (0, -70, 40):
            want = np.ldexp(a.astype(np.float64), e)
            assert np.array_equal(R._limbs_float(la, e).view(np.int64), want.view(np.int64))


def _far_grid_mesh():
    """Points whose common grid needs 2^82: 1 and a point 2^-30·(1 + 2^-52) from the origin."""
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0], [2.0**-30 * (1 + 2.0**-52), 0.5],
                    [0.5, 2.0**-30 * (1 + 2.0**-52)], [0.37, 0.61]])
    tri = np.array([[0, 4, 6], [4, 2, 6], [2, 3, 6], [3, 1, 6], [1, 5, 6], [5, 0, 6]])
    return from_arrays(pts, tri)


def test_limbs_used_then_outgrown_equal_reference():
    """A mesh whose grid starts below 2^84 keeps limbs, and when its halvings take the grid past 2^84
    the new chunks are Python integers; every step equals the reference (which never had limbs)."""
    m = _far_grid_mesh()
    lm = R.from_trimesh(m)
    assert lm.xy.limbs and 2**80 < lm.xy.top < 2**84
    seen = []
    rng = np.random.default_rng(12)
    new, ref = lm, as_reference(lm)
    for _ in range(6):
        mask = np.ones(new.n_elements, bool)
        new, info = R.refine_step(new, mask)
        ref, ref_info = reference_step(ref, mask)
        assert info == ref_info
        assert_same(new, ref)
        seen.append(new.xy.limbs)
    assert seen[0] and not seen[-1], seen  # limbs, then Python integers
    # a mesh refined from limbs refines on: a random marking from the last one
    mask = rng.random(new.n_elements) < 0.3
    new2, _ = R.refine_step(new, mask)
    ref2, _ = reference_step(ref, mask)
    assert_same(new2, ref2)


def test_gmsh_coordinates_keep_limbs(hole_mesh):
    """gmsh's coordinates (53-bit mantissas at several exponents) need 2^62 and more: limbs, every step."""
    new = R.from_trimesh(hole_mesh)
    assert new.xy.limbs and new.xy.top >= 2**40
    new = run_both(hole_mesh, 5, 13, near_corner)
    assert new.xy.limbs


def test_every_element_marked_is_uniform():
    pts, tri = grid_mesh(3, 3, jitter=0.2, seed=1)
    run_both(from_arrays(pts, tri), 3, 7, lambda rng, m: np.ones(m.n_elements, bool))


def test_branching_from_an_older_mesh(hole_mesh):
    """Refining one mesh twice (undo, then another marking) gives each result as from scratch:
    the edge structures a step hands on are new arrays, never the older mesh's changed."""
    rng = np.random.default_rng(8)
    m0 = R.from_trimesh(hole_mesh)
    m1, _ = R.refine_step(m0, random_few(rng, m0))
    first_mask, second_mask = random_few(rng, m1), random_few(rng, m1)
    a, _ = R.refine_step(m1, first_mask)
    a2, _ = R.refine_step(a, random_few(rng, a))
    b, _ = R.refine_step(m1, second_mask)
    ref_b, _ = reference_step(as_reference(m1), second_mask)
    assert_same(b, ref_b)
    ref_a, _ = reference_step(as_reference(m1), first_mask)
    assert_same(a, ref_a)


def test_adjacency_handed_on_matches_a_rebuild(hole_mesh):
    """The updated edges and their elements are those a rebuild from the triangles finds."""
    rng = np.random.default_rng(9)
    m = R.from_trimesh(hole_mesh)
    for _ in range(4):
        m, _ = R.refine_step(m, random_few(rng, m))
    E, ends, ee = m.cache["adjacency"]
    got = {}
    for e, (p, q) in enumerate(ends.tolist()):
        got[e] = (p, q)
    for t, row in enumerate(m.triangles.tolist()):
        for k in range(3):
            p, q = row[(k + 1) % 3], row[(k + 2) % 3]
            e = int(E[t, k])
            assert got[e] == (min(p, q), max(p, q))
            assert t in ee[e].tolist()
    used = np.unique(E)
    assert used.size == ends.shape[0]  # no dead edge: a bisected edge's number is its first half's
    counts = np.bincount(E.ravel(), minlength=ends.shape[0])
    assert ((ee[:, 0] >= 0).astype(int) + (ee[:, 1] >= 0)).tolist() == counts.tolist()


def test_errors_unchanged(hole_mesh):
    m = R.from_trimesh(hole_mesh)
    with pytest.raises(FourtleError, match="names no element"):
        R.refine_step(m, np.zeros(m.n_elements, bool))
    with pytest.raises(R.MemoryBudgetError, match="Step 1 of the local refinement"):
        R.refine_step(m, [0], max_bytes=1000)
    assert "adjacency" in m.cache  # the step refused kept the mesh as it was
    m1, _ = R.refine_step(m, [0])
    ref, _ = reference_step(as_reference(m), np.isin(np.arange(m.n_elements), [0]))
    assert_same(m1, ref)


def test_a_step_keeps_glibcs_freed_memory_by_its_mesh_size(monkeypatch):
    """A step runs inside mesh_fast.kept_heap with its mesh's size (from 2 M elements glibc keeps the
    memory numpy frees: a step's whole-mesh temporaries are not fresh pages each), and the setting
    ends whatever the step does, also when it refuses."""
    import contextlib

    seen = []

    @contextlib.contextmanager
    def spy(n):
        seen.append(("in", n))
        try:
            yield
        finally:
            seen.append(("out", n))

    monkeypatch.setattr(R, "kept_heap", spy)
    pts, tri = grid_mesh(3, 3)
    lm = R.from_trimesh(from_arrays(pts, tri))
    out, _ = R.refine_step(lm, np.ones(lm.n_elements, bool))
    assert seen == [("in", 18), ("out", 18)]
    with pytest.raises(FourtleError):
        R.refine_step(out, np.zeros(out.n_elements, bool))
    assert seen[2:] == [("in", out.n_elements), ("out", out.n_elements)]


def _angles_reference(lm):
    """Today's smallest angles: the Python integers' edge vectors of every element, nothing carried."""
    d = R._edge_vectors(lm.X, lm.Y, lm.triangles)
    k = np.argmin((d * d).sum(axis=2), axis=1)
    rows = np.arange(d.shape[0])
    u, v = d[rows, (k + 2) % 3], -d[rows, (k + 1) % 3]
    return np.degrees(np.arctan2(np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]), (u * v).sum(axis=1)))


@pytest.mark.parametrize("which", ["hole", "far", "far-big"])
def test_smallest_angles_from_limbs_and_carried_equal_reference(which, hole_mesh, monkeypatch):
    """The smallest angles from limbs (int64 passes) and, after a step, the kept elements' carried from
    the mesh before: bit for bit today's from Python integers over the whole mesh, step after step, also
    across the grid outgrowing the limbs ("far-big": blocks of 5 elements)."""
    if which == "far-big":
        monkeypatch.setattr(R, "LONGEST_BLOCK", 5)
    lm = R.from_trimesh(hole_mesh if which == "hole" else _far_grid_mesh())
    rng = np.random.default_rng(14)
    for step in range(6):
        got = R.smallest_angles_deg(lm)
        want = _angles_reference(lm)
        assert np.array_equal(got.view(np.int64), want.view(np.int64)), (which, step)
        if lm.xy.limbs:
            ev = R._edge_vectors_limbs(lm.xy, lm.exp, lm.triangles)
            assert np.array_equal(ev.view(np.int64), R._edge_vectors(lm.X, lm.Y, lm.triangles).view(np.int64))
        mask = rng.random(lm.n_elements) < (0.3 if which == "hole" else 1.0)
        mask[0] = True
        lm, _ = R.refine_step(lm, mask)
        assert ("smallest_from" in lm.cache) == True  # noqa: E712  (the angles were asked for before the step)


def test_edge_vectors_from_limbs_at_bit_length_boundaries():
    """Differences just below and at powers of two, negative and positive (where a negative number's
    magnitude has one bit less than its high limb suggests), with random ones: the same floats."""
    rng = np.random.default_rng(15)
    specials = []
    for k in (31, 32, 33, 59, 60, 61, 62, 64, 70, 83):
        specials += [1 << k, (1 << k) - 1, (1 << k) + 1]
    vals = specials + [-v for v in specials] + _big_ints(rng, 60, 80).tolist()
    n = len(vals)
    X = np.array([0] + vals + [5] * n, dtype=object)  # point 0 at the origin: the edges to it are -v
    Y = np.array([0] + [3] * n + vals[::-1], dtype=object)
    idx = np.arange(1, n + 1)
    tri = np.column_stack([np.zeros(n, np.int64), idx, idx + n])
    top = max(abs(int(v)) for v in list(X) + list(Y))
    assert R._limbs_for(top)
    xy = R._Coords([(R._to_limbs(X), R._to_limbs(Y), -3)], top)
    want = R._edge_vectors(X, Y, tri)
    got = R._edge_vectors_limbs(xy, -3, tri)
    assert np.array_equal(got.view(np.int64), want.view(np.int64))


def _unit_points_reference(lm):
    X, Y = lm.X, lm.Y
    top = max(abs(int(X.max())), abs(int(X.min())), abs(int(Y.max())), abs(int(Y.min())), 1)
    bits = top.bit_length()
    k = max(0, bits - 62)
    X = np.array([v >> k for v in X.tolist()], dtype=np.int64)
    Y = np.array([v >> k for v in Y.tolist()], dtype=np.int64)
    return np.column_stack([np.ldexp(X.astype(np.float64), k - bits), np.ldexp(Y.astype(np.float64), k - bits)]), \
        lm.exp + bits


@pytest.mark.parametrize("which", ["hole", "far"])
def test_unit_points_from_limbs_equal_reference(which, hole_mesh):
    """The unit points every step of `fourtle refine` marks on: from the limbs, the same floats and
    exponent as from the Python integers (and after the grid outgrows the limbs, that path itself)."""
    lm = R.from_trimesh(hole_mesh if which == "hole" else _far_grid_mesh())
    kinds = []
    for _ in range(5):
        U, e = R.unit_points(lm)
        Ur, er = _unit_points_reference(lm)
        assert e == er and np.array_equal(U.view(np.int64), Ur.view(np.int64))
        kinds.append(lm.xy.limbs)
        lm, _ = R.refine_step(lm, np.ones(lm.n_elements, bool))
    assert kinds[0]
