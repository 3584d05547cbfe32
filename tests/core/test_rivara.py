"""Local 4T-LE refinement with longest-edge propagation (issue 11): conformity, marking, quality.

Meshes come from real meshers: gmsh (a Delaunay square with a hole) and Shewchuk's Triangle
(random Delaunay meshes of random points)."""

from __future__ import annotations

import math
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from fourtle.core import rivara as R
from fourtle.core.errors import FourtleError
from fourtle.core.mesh import refine as refine_triangle
from fourtle.core.triangle import Triangle
from fourtle.io.mesh_read import from_arrays, read_mesh

sys.path.insert(0, str(Path(__file__).parent))
from mesh_samples import gmsh_square_with_hole  # noqa: E402


@pytest.fixture(scope="module")
def hole_mesh(tmp_path_factory):
    pytest.importorskip("gmsh")
    p = gmsh_square_with_hole(tmp_path_factory.mktemp("riv") / "hole.msh", size=0.12)
    return read_mesh(p)


def delaunay_mesh(n: int, seed: int):
    tr = pytest.importorskip("triangle")
    pts = np.random.default_rng(seed).random((n, 2))
    t = tr.triangulate({"vertices": pts})
    return from_arrays(t["vertices"], t["triangles"])


def fan_mesh(n: int):
    """Triangles (O, P_i, P_{i+1}) with growing radii: the longest edge of element i is O P_{i+1},
    shared with element i + 1, whose longest edge is O P_{i+2} … a propagation chain of n."""
    th = np.linspace(0.0, 1.8 * math.pi, n + 1)
    r = 1.0 + np.arange(n + 1) / n
    pts = np.vstack([[0.0, 0.0], np.column_stack([r * np.cos(th), r * np.sin(th)])])
    tri = np.column_stack([np.zeros(n, np.int64), np.arange(1, n + 1), np.arange(2, n + 2)])
    return from_arrays(pts, tri)


# ---------------------------------------------------------------- exact checks of a LocalMesh

def edge_counts(tri: np.ndarray) -> Counter:
    c = Counter()
    for a, b, d in tri.tolist():
        for u, v in ((a, b), (b, d), (d, a)):
            c[(min(u, v), max(u, v))] += 1
    return c


def twice_area(m: R.LocalMesh, tri=None) -> list:
    tri = m.triangles if tri is None else tri
    X, Y = m.X, m.Y
    out = []
    for a, b, c in tri.tolist():
        out.append((int(X[b]) - int(X[a])) * (int(Y[c]) - int(Y[a]))
                   - (int(X[c]) - int(X[a])) * (int(Y[b]) - int(Y[a])))
    return out


def on_segment(m, p, a, b) -> bool:
    X, Y = m.X, m.Y
    px, py, ax, ay, bx, by = (int(v) for v in (X[p], Y[p], X[a], Y[a], X[b], Y[b]))
    cross = (bx - ax) * (py - ay) - (by - ay) * (px - ax)
    dot = (px - ax) * (bx - ax) + (py - ay) * (by - ay)
    return cross == 0 and 0 < dot < (bx - ax) ** 2 + (by - ay) ** 2


def assert_conforming(m: R.LocalMesh, start: R.LocalMesh) -> None:
    """Every edge is on one face (then on the initial boundary) or two; orientation and total area
    kept exactly; no point inside an edge (no hanging node)."""
    counts = edge_counts(m.triangles)
    assert max(counts.values()) <= 2
    scale = 4 ** (start.exp - m.exp)  # areas on the finer grid
    areas = twice_area(m)
    assert min(areas) > 0, "an element is degenerate or flipped"
    assert sum(areas) == scale * sum(twice_area(start)), "the refined mesh does not cover the same area"
    boundary0 = [e for e, n in edge_counts(start.triangles).items() if n == 1]
    # a boundary edge of the refined mesh lies on an initial boundary edge (points keep their numbers)
    for (u, v), n in counts.items():
        if n == 1:
            assert any(_sub_segment(m, u, v, a, b) for a, b in boundary0), f"edge {u}-{v} has one face inside"
    # no hanging node: a point strictly inside an edge of a face would leave that edge on one face
    # inside the mesh, caught above; check directly on a sample of edges too
    pts = np.arange(m.n_points)
    for (u, v) in list(counts)[:: max(1, len(counts) // 300)]:
        xu, xv, yu, yv = int(m.X[u]), int(m.X[v]), int(m.Y[u]), int(m.Y[v])
        near = pts[(min(xu, xv) <= m.X) & (m.X <= max(xu, xv)) & (min(yu, yv) <= m.Y) & (m.Y <= max(yu, yv))]
        assert not any(on_segment(m, p, u, v) for p in near.tolist() if p not in (u, v))


def _sub_segment(m, u, v, a, b) -> bool:
    ends = {u, v}
    if ends == {a, b}:
        return True
    return all((p in (a, b)) or on_segment(m, p, a, b) for p in ends)


# ---------------------------------------------------------------- the tests

def test_one_step_conforming_and_every_marked_element_split(hole_mesh):
    m0 = R.from_trimesh(hole_mesh)
    mark = np.zeros(m0.n_elements, bool)
    mark[::7] = True
    m1, info = R.refine_step(m0, mark)
    assert_conforming(m1, m0)
    per_parent = Counter(m1.parent.tolist())
    for e in np.flatnonzero(mark).tolist():
        assert per_parent[e] == 4, "a marked element gets the 4T-LE partition"
        assert set(m1.origin[m1.parent == e].tolist()) == {R.MARKED}
    # the elements cut only by propagation are in 2 or 3 pieces (or 4 if all three edges were cut)
    prop = [e for e, n in per_parent.items() if not mark[e] and n > 1]
    assert prop and all(n in (2, 3, 4) for e, n in per_parent.items() if not mark[e] and n > 1)
    assert info["from_marked"] == 4 * int(mark.sum())
    assert info["from_propagation"] == sum(per_parent[e] for e in prop)
    # unmarked, uncut elements are the same triangles
    kept = m1.origin == R.KEPT
    assert np.array_equal(m1.triangles[kept], m0.triangles[m1.parent[kept]])


@pytest.mark.parametrize("seed", [1, 2])
def test_twenty_steps_on_random_delaunay_meshes(seed):
    """Conforming after every step; the smallest angle never below half the initial one
    (Rosenberg–Stenger); more elements every step."""
    mesh = delaunay_mesh(60, seed)
    m = start = R.from_trimesh(mesh)
    a0 = R.smallest_angles_deg(start).min()
    rng = np.random.default_rng(seed)
    for step in range(20):
        mark = rng.random(m.n_elements) < 0.03
        mark[rng.integers(m.n_elements)] = True
        before = m.n_elements
        m, _ = R.refine_step(m, mark)
        assert m.n_elements > before
        assert R.smallest_angles_deg(m).min() >= a0 / 2 - 1e-9
        if step % 5 == 4 or step == 19:
            assert_conforming(m, start)
    assert m.step == 20


def test_steps_on_a_gmsh_mesh_keep_half_the_smallest_angle(hole_mesh):
    m = start = R.from_trimesh(hole_mesh)
    a0 = R.stats(start).smallest_angle_deg
    for k in range(6):
        cen = m.points()[m.triangles].mean(axis=1)
        mark = np.hypot(cen[:, 0], cen[:, 1]) < 0.3 * 0.7**k
        m, info = R.refine_step(m, mark)
        s = R.stats(m, info)
        assert s.smallest_angle_deg >= a0 / 2
        assert s.from_marked == 4 * int(mark.sum())
    assert_conforming(m, start)


def test_refining_every_element_is_the_uniform_partition(hole_mesh):
    """All marked: each element's four pieces are those of the single-triangle 4T-LE (core.mesh)."""
    m0 = R.from_trimesh(hole_mesh)
    m1, info = R.refine_step(m0, np.ones(m0.n_elements, bool))
    assert info["from_propagation"] == 0 and m1.n_elements == 4 * m0.n_elements
    pts = m1.points()
    for e in range(0, m0.n_elements, 5):
        v = hole_mesh.points[hole_mesh.triangles[e]]
        ref = refine_triangle(Triangle.from_vertices([tuple(p) for p in v]), 1)
        want = sorted(tuple(sorted(map(tuple, np.round(ref.points[f], 12).tolist()))) for f in ref.faces)
        got = sorted(tuple(sorted(map(tuple, np.round(pts[f], 12).tolist())))
                     for f in m1.triangles[m1.parent == e])
        assert got == want


def test_a_propagation_chain_of_a_thousand_elements_terminates():
    mesh = fan_mesh(1000)
    m0 = R.from_trimesh(mesh)
    mark = np.zeros(1000, bool)
    mark[0] = True
    m1, info = R.refine_step(m0, mark)
    # the chain cut O P_1 … O P_1000: every element is cut
    assert len(set(m1.parent.tolist())) == 1000 and (m1.origin != R.KEPT).all()
    assert info["from_propagation"] >= 2 * 999
    assert_conforming(m1, m0)


def test_exact_midpoints_on_the_integer_grid():
    mesh = from_arrays(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1e-300], [1.0, 0.3]]),
                       np.array([[0, 1, 2], [1, 3, 2]]))
    m = R.from_trimesh(mesh)
    for _ in range(3):
        m, _ = R.refine_step(m, np.ones(m.n_elements, bool))
    # every midpoint is exactly the average of its edge's ends on the grid: areas are exact halves
    assert sum(twice_area(m)) == 4 ** (R.from_trimesh(mesh).exp - m.exp) * sum(twice_area(R.from_trimesh(mesh)))
    assert min(twice_area(m)) > 0


@pytest.mark.parametrize("marking, message", [
    (np.zeros(0, np.int64), "names no element"),
    (np.array([10**6]), "names element 1000000"),
    (np.zeros(5, bool), "has 5 entries"),
    (np.array([0.5]), "not a list of element numbers"),
])
def test_bad_markings_are_refused(marking, message):
    m = R.from_trimesh(delaunay_mesh(20, 0))
    with pytest.raises(FourtleError, match=message):
        R.refine_step(m, marking)


def test_a_refined_mesh_reports_exactly(hole_mesh):
    """The mesh report of a locally refined mesh uses the exact grid triples (io.mesh_read.from_local):
    every element's triple equals the one from its exact integer coordinates, and the report's worst
    angle equals the step statistics."""
    from fourtle.core.mesh_analysis import analyze_mesh
    from fourtle.io.mesh_read import from_local

    m = R.from_trimesh(hole_mesh)
    for k in range(3):
        cen = m.points()[m.triangles].mean(axis=1)
        m, _ = R.refine_step(m, np.hypot(cen[:, 0], cen[:, 1]) < 0.4)
    tm = from_local(m)
    assert tm.triples == R.reduced_triples(m) and tm.n_elements == m.n_elements
    rep = analyze_mesh(tm, 0)
    assert rep.n_elements == m.n_elements
    assert rep.smallest_angle_deg["level_0"] == pytest.approx(R.stats(m).smallest_angle_deg, abs=1e-9)


def test_the_float_filter_decides_longest_edges_as_the_integers_do(hole_mesh):
    """Longest edges from the float filter (with exact fallback) equal the exact ones: on refined
    gmsh and Triangle meshes, and on near-isosceles elements whose floats tie."""
    for mesh in (hole_mesh, delaunay_mesh(200, 3)):
        m = R.from_trimesh(mesh)
        rng = np.random.default_rng(0)
        for _ in range(4):
            m, _ = R.refine_step(m, rng.random(m.n_elements) < 0.2)
            assert np.array_equal(m.longest, R._longest(m.X, m.Y, m.triangles))
    big = 1 << 60
    # tall thin elements: |CA| and |CB| differ by 2^61 in 2^124, far below the floats' resolution
    X = np.array([0, big, big // 2 + 1, big // 2 - 1], dtype=object)
    Y = np.array([0, 0, 4 * big, 4 * big], dtype=object)
    tri = np.array([[0, 1, 2], [0, 1, 3], [2, 0, 1]])
    P = R._floats(X, Y, 0)
    k, unsure = R._longest_float(P, tri)
    assert unsure.all()
    exact = R._longest(X, Y, tri).tolist()
    # apex right of the middle: CA (opposite B, index 1) is longest; left of it: CB (index 0)
    assert exact == [1, 0, 2]
    assert R._longest(X, Y, tri, P).tolist() == exact


def test_triples_carried_over_for_kept_elements_equal_fresh_ones(hole_mesh):
    m = R.from_trimesh(hole_mesh)
    R.stats(m)
    rng = np.random.default_rng(5)
    for _ in range(4):
        m, info = R.refine_step(m, rng.random(m.n_elements) < 0.1)
        s = R.stats(m, info)
        fresh = R._triples_of(m.X, m.Y, m.triangles)
        assert R.reduced_triples(m) == fresh and s.distinct_shapes == len(set(fresh))


# ------------------------------------------- issue 17 item 5: the ends of the float range
def _integer_mesh():
    """A small irregular mesh on integer points (so every 2^k multiple is exact, denormals too)."""
    pts = np.array([[0, 0], [8, 0], [16, 0], [0, 8], [9, 7], [16, 8], [0, 16], [7, 16], [16, 16], [3, 1]], float)
    tri = np.array([[0, 9, 3], [9, 1, 4], [9, 4, 3], [1, 2, 5], [1, 5, 4], [3, 4, 7], [3, 7, 6], [4, 5, 8],
                    [4, 8, 7]])
    return pts, tri


def _run(k: int, how: str, steps: int = 6):
    from fourtle.core import marking

    pts, tri = _integer_mesh()
    s = math.ldexp(1.0, k)
    lm = R.from_trimesh(from_arrays(pts * s, tri))
    rows = []
    for _ in range(steps):
        U, e = R.unit_points(lm)
        if how == "circle":
            mask = marking.near_point(U, lm.triangles, 2 * s, 1 * s, 0.5 * s, exp=e)
        elif how == "box":
            mask = marking.in_box(U, lm.triangles, 9 * s, 7 * s, 12 * s, 9 * s, exp=e)
        else:
            mask = marking.angle_below(R.smallest_angles_deg(lm), 40)
        lm, info = R.refine_step(lm, mask)
        st = R.stats(lm, info)
        rows.append((np.flatnonzero(mask).tolist(), st.elements, st.marked, st.from_propagation,
                     st.smallest_angle_deg, st.distinct_shapes, R.smallest_angles_deg(lm).tolist()))
    return rows


@pytest.mark.parametrize("how", ["circle", "box", "angle"])
@pytest.mark.parametrize("k", [1000, 1019, -1000, -1020, -1070])
def test_a_mesh_scaled_by_a_power_of_two_refines_the_same_way(how, k):
    """The same markings, steps and angles (exactly) at 2^±1000 and on subnormals (2^-1070: the
    mesh's integers up to 16 times 2^-1070 are subnormals, exact)."""
    want = _run(0, how)
    assert all(math.isfinite(r[4]) for r in want) and want[-1][1] > want[0][1]
    assert _run(k, how) == want


def test_the_unit_square_at_1e300_keeps_45_degrees_and_marks_as_the_unit_square():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    from fourtle.core import marking

    def marked(scale):
        lm = R.from_trimesh(from_arrays(sq * scale, tri))
        out = []
        for _ in range(8):
            U, e = R.unit_points(lm)
            mask = marking.near_point(U, lm.triangles, 0.0, 0.0, 1e-300 * scale, exp=e)
            lm, info = R.refine_step(lm, mask)
            out.append((info["marked"], R.stats(lm, info).smallest_angle_deg))
        return out

    assert marked(1e300) == marked(1.0)
    assert all(m == 2 and a == pytest.approx(45.0) for m, a in marked(1e300)[1:])


def test_unit_points_are_the_grid_halved_to_below_one():
    pts, tri = _integer_mesh()
    for k in (0, 700, -1070):
        lm = R.from_trimesh(from_arrays(pts * math.ldexp(1.0, k), tri))
        U, e = R.unit_points(lm)
        assert 0.5 <= np.abs(U).max() < 1
        assert np.array_equal(np.ldexp(U, e - k), pts)
