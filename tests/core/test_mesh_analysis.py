"""The mesh report (issue 10) against the single-triangle core and against actual refinement."""

import math
import time
from fractions import Fraction

import numpy as np
import pytest
from mesh_samples import gmsh_square_with_hole, grid_mesh

import fourtle
from fourtle import Triangle
from fourtle.core import exact
from fourtle.core.errors import LevelTooLargeError
from fourtle.core.mesh_analysis import SMALLEST_BINS, analyze_mesh
from fourtle.io.mesh_read import from_arrays, read_mesh


@pytest.fixture(scope="module")
def gmsh_mesh(tmp_path_factory):
    pytest.importorskip("gmsh")
    return read_mesh(gmsh_square_with_hole(tmp_path_factory.mktemp("m") / "sq.msh", 0.2))


def poor_mesh():
    """A stretched, jittered grid: obtuse slivers with longer orbits (K up to a dozen or so)."""
    pts, tri = grid_mesh(8, 3, jitter=0.35, seed=3)
    pts[:, 1] *= 0.08
    return from_arrays(pts, tri)


def meshes(gmsh_mesh):
    return [gmsh_mesh, poor_mesh()]


def _smallest_angle_deg(p):
    """Smallest angle (degrees) of each face from float vertices ``p (F, 3, 2)``."""
    e = [p[:, 1] - p[:, 2], p[:, 2] - p[:, 0], p[:, 0] - p[:, 1]]
    L = [np.hypot(v[:, 0], v[:, 1]) for v in e]
    ang = []
    for k in range(3):  # angle at vertex k, between the edges k->k+1 and k->k+2
        u, w = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
        ang.append(np.degrees(np.arctan2(np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]),
                                         (u * w).sum(axis=1))))
    return np.min(ang, axis=0)


def test_per_element_orbit_equals_the_single_triangle_core(gmsh_mesh):
    for mesh in meshes(gmsh_mesh):
        r = analyze_mesh(mesh, 2)
        assert r.n_elements == mesh.n_elements
        for e, (tri, s) in enumerate(zip(mesh.triangles, r.element_shape)):
            a = fourtle.analyze(Triangle.from_vertices(mesh.points[tri]), level=0)
            info = r.shape_info[s]
            assert (info["K"], info["cycle_start"], info["ending_case"]) == (a.K, a.cycle_start, a.ending_case), e
            alphas = [c.angles_deg[2] for c in a.classes]
            assert info["alpha_now_deg"] == pytest.approx(alphas[0], abs=1e-9)
            assert info["alpha_min_deg"] == pytest.approx(min(alphas), abs=1e-9)
            assert info["alpha_max_deg"] == pytest.approx(max(alphas), abs=1e-9)
            assert info["degrades"] == (min(alphas) < alphas[0] - 1e-9)
        assert r.K_max == max(s["K"] for s in r.shape_info)
        assert sum(r.multiplicity) == mesh.n_elements
    assert poor_mesh().n_elements and analyze_mesh(poor_mesh()).K_max >= 5


@pytest.mark.parametrize("m", [0, 1, 2, 3])
def test_level_m_counts_and_histogram_equal_actual_refinement(gmsh_mesh, m):
    for mesh in meshes(gmsh_mesh):
        r = analyze_mesh(mesh, m)
        counts: dict = {}
        angles = []
        for tri, s in zip(mesh.triangles, r.element_shape):
            refined = fourtle.refine(Triangle.from_vertices(mesh.points[tri]), m)
            seq = r.orbits[s].triples
            for j, n in enumerate(np.bincount(refined.labels)):
                if n:
                    counts[seq[j]] = counts.get(seq[j], 0) + int(n)
            angles.append(_smallest_angle_deg(refined.points[refined.faces]))
        assert counts == r.class_counts
        # rounded as the report rounds (to 1e-9°): gmsh makes right isosceles elements, exactly 45°,
        # which the float angles of the refined faces put at 44.99999999999999°
        hist, _ = np.histogram(np.round(np.concatenate(angles), 9), bins=SMALLEST_BINS)
        assert hist.tolist() == r.histogram["level_m"]
        assert sum(r.histogram["level_m"]) == mesh.n_elements * 4**m
        worst = float(np.concatenate(angles).min())
        assert r.smallest_angle_deg["level_m"] == pytest.approx(worst, abs=1e-6)


def test_level_0_and_limit(gmsh_mesh):
    for mesh in meshes(gmsh_mesh):
        r = analyze_mesh(mesh, 0, threshold_deg=25)
        assert r.histogram["level_0"] == r.histogram["level_m"]
        assert sum(r.limit_fractions.values()) == 1
        assert sum(Fraction(x) for x in r.histogram["limit_fraction_exact"]) == 1
        assert r.smallest_angle_deg["limit"] <= r.smallest_angle_deg["level_0"]
        below = sum(1 for s in r.element_shape if r.shape_info[s]["alpha_now_deg"] < 25)
        assert r.fraction_below["level_0"] == Fraction(below, mesh.n_elements)
        ever = set().union(*(o.triples for o in r.orbits))
        assert r.distinct_shapes_ever == len(ever) >= len(r.shapes)


def test_level_1000_is_exact_and_the_worst_angle_reaches_the_limit():
    mesh = poor_mesh()
    r = analyze_mesh(mesh, 1000)
    assert sum(r.class_counts.values()) == mesh.n_elements * 4**1000
    assert sum(r.histogram["level_m"]) == mesh.n_elements * 4**1000
    assert r.smallest_angle_deg["level_m"] == r.smallest_angle_deg["limit"]  # every K <= 1000
    with pytest.raises(LevelTooLargeError):
        analyze_mesh(mesh, 1001)


def test_similar_elements_share_one_shape():
    pts, tri = grid_mesh(4, 4)  # every element a right isosceles triangle (coordinates k/4: exact)
    r = analyze_mesh(from_arrays(pts, tri), 4)
    assert len(r.shapes) == 1 and r.multiplicity == [32] and r.K_max == 1 and r.distinct_shapes_ever == 1
    assert r.smallest_angle_deg["level_0"] == pytest.approx(45) == r.smallest_angle_deg["limit"]
    assert r.histogram["level_m"][9] == 32 * 4**4  # 45° is in the bin [45, 50)
    assert not r.degrading_elements


def test_report_json_has_the_issue_schema(gmsh_mesh):
    import json

    d = json.loads(analyze_mesh(gmsh_mesh, 5).to_json())
    for k in ["elements", "skipped", "distinct_shapes", "distinct_shapes_ever", "K_max", "level",
              "smallest_angle_deg", "histogram"]:
        assert k in d
    assert set(d["smallest_angle_deg"]) == {"level_0", "level_m", "limit"}
    assert d["level"] == 5 and d["elements"] == gmsh_mesh.n_elements


def test_a_50000_element_mesh(tmp_path):
    """A gmsh mesh of more than 50 000 elements: per-element K, cycle and smallest angles equal the
    single-triangle core (on every 20th element, ~2 500 of them), and the level-1 prediction equals
    the actually refined mesh (refine_trimesh, 4 faces an element).  Times are printed, not asserted
    (speed targets are benchmarks/bench_mesh.py's job)."""
    pytest.importorskip("gmsh")
    from fourtle.core.mesh_refine import refine_trimesh

    t0 = time.perf_counter()
    path = gmsh_square_with_hole(tmp_path / "big.msh", 0.0064)
    t1 = time.perf_counter()
    mesh = read_mesh(path)
    t2 = time.perf_counter()
    r = analyze_mesh(mesh, 1000)
    t3 = time.perf_counter()
    assert mesh.n_elements >= 50_000
    assert sum(r.histogram["level_m"]) == mesh.n_elements * 4**1000
    assert math.isfinite(r.smallest_angle_deg["limit"])
    K = r.per_element("K")
    now = r.per_element("alpha_now_deg")
    ever = r.per_element("alpha_min_deg")
    for e in range(0, mesh.n_elements, 20):
        a = fourtle.analyze(Triangle.from_vertices(mesh.points[mesh.triangles[e]]), level=0)
        assert K[e] == a.K
        assert r.shape_info[r.element_shape[e]]["cycle_start"] == a.cycle_start
        assert now[e] == pytest.approx(a.classes[0].angles_deg[2], rel=1e-12)
        assert ever[e] == pytest.approx(min(c.angles_deg[2] for c in a.classes), rel=1e-12)
    one = refine_trimesh(mesh, 1, report=r)
    got = np.bincount(np.digitize(np.round(_smallest_deg(one.points, one.triangles), 9), SMALLEST_BINS[1:-1]),
                      minlength=len(SMALLEST_BINS) - 1)
    assert got.tolist() == analyze_mesh(mesh, 1).histogram["level_m"]
    print(f"\n{mesh.n_elements} elements ({len(r.shapes)} distinct shapes, K_max {r.K_max}): gmsh {t1 - t0:.2f} s, "
          f"read + check {t2 - t1:.2f} s, report at level 1000 {t3 - t2:.2f} s")


def _smallest_deg(points, tri):
    p = points[tri]
    e = np.sort(np.stack([((p[:, i] - p[:, (i + 1) % 3]) ** 2).sum(1) for i in range(3)], 1), axis=1)
    c, b, a = e[:, 0], e[:, 1], e[:, 2]
    return np.degrees(np.arccos(np.clip((a + b - c) / (2 * np.sqrt(a * b)), -1, 1)))


# ------------------------------------------------------------ the fast path against the reference
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from fourtle.core.mesh_analysis import ENDING_CASES, PER_ELEMENT, _reference_analyze_mesh  # noqa: E402
from fourtle.io.samples import SAMPLES, sample_path  # noqa: E402


def assert_same_as_reference(mesh, level, threshold=20.0):
    """Every field of the report equals the shape-by-shape reference, floats bit for bit."""
    r = analyze_mesh(mesh, level, threshold_deg=threshold)
    ref = _reference_analyze_mesh(mesh, level, threshold_deg=threshold)
    assert r.shapes == ref["shapes"] and r.multiplicity == ref["multiplicity"]
    assert r.element_shape.tolist() == ref["element_shape"].tolist()
    assert list(r.shape_info) == ref["shape_info"]
    for o, p in zip(r.orbits, ref["orbits"]):
        assert (o.triples, o.cycle_start, o.first_nonobtuse, o.ending_case) == \
            (p.triples, p.cycle_start, p.first_nonobtuse, p.ending_case)
    for k in ("distinct_shapes_ever", "smallest_angle_deg", "worst_where", "histogram", "histogram_largest",
              "fraction_below", "class_counts", "limit_shares", "level", "n_elements"):
        assert getattr(r, k) == ref[k], k
    return r


def _random_mesh(seed, nx, ny, jitter, squash, grid):
    pts, tri = grid_mesh(nx, ny, jitter=jitter, seed=seed)
    if grid:  # coordinates on a dyadic grid: exact right and isosceles elements
        pts = np.round(pts * 64) / 64
    pts[:, 1] *= squash
    return from_arrays(pts, tri)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10**6), nx=st.integers(1, 7), ny=st.integers(1, 5),
       jitter=st.sampled_from([0.0, 0.1, 0.3, 0.45]), squash=st.sampled_from([1.0, 0.3, 0.02, 1e-4]),
       grid=st.booleans(), level=st.sampled_from([0, 1, 2, 5, 40, 1000]),
       threshold=st.sampled_from([0.0, 10.0, 20.0, 45.0, 60.0]))
def test_fast_report_equals_the_reference_on_random_meshes(seed, nx, ny, jitter, squash, grid, level, threshold):
    try:
        mesh = _random_mesh(seed, nx, ny, jitter, squash, grid)
    except fourtle.FourtleError:  # rounding to the grid can fold an element: not a mesh
        return
    assert_same_as_reference(mesh, level, threshold)


@pytest.mark.parametrize("level", [0, 3, 1000])
def test_fast_report_equals_the_reference_on_gmsh_and_sample_meshes(gmsh_mesh, level):
    for mesh in [gmsh_mesh, poor_mesh(), *(read_mesh(sample_path(n)) for n in SAMPLES)]:
        assert_same_as_reference(mesh, level)


def test_stats_at_any_level_equals_the_report_of_that_level():
    mesh = read_mesh(sample_path("slivers"))
    r = analyze_mesh(mesh, 0)
    for m in [0, 1, 4, 17, 25, 1000]:
        s, full = r.stats_at(m), analyze_mesh(mesh, m)
        assert s.level == m and s.triangles == mesh.n_elements * 4**m
        for k in ("smallest_angle_deg", "worst_where", "histogram", "histogram_largest", "fraction_below",
                  "class_counts"):
            assert getattr(s, k) == getattr(full, k), (m, k)
        exact_mean = sum(c * Fraction(math.degrees(exact.angles(u)[2]))
                         for u, c in s.class_counts.items()) / s.triangles
        assert s.mean_smallest_deg == pytest.approx(float(exact_mean), rel=1e-12)
    with pytest.raises(LevelTooLargeError):
        r.stats_at(1001)


def test_level_series_is_the_worst_and_mean_of_each_level():
    mesh = read_mesh(sample_path("slivers"))
    r = analyze_mesh(mesh)
    ser = r.level_series(range(41))
    assert ser["levels"] == list(range(41))
    for m in [0, 1, 2, 9, 20, 40]:
        s = r.stats_at(m)
        assert ser["worst"][m] == s.smallest_angle_deg["level_m"]
        assert ser["worst_where"][m] == s.worst_where["level_m"]
        assert ser["mean"][m] == s.mean_smallest_deg
    assert ser["worst"] == sorted(ser["worst"], reverse=True)  # classes only ever get added
    assert ser["worst"][0] == r.smallest_angle_deg["level_0"] and ser["worst"][40] == r.smallest_angle_deg["limit"]


def test_per_element_values():
    mesh = read_mesh(sample_path("slivers"))
    r = analyze_mesh(mesh)
    info = [r.shape_info[s] for s in r.element_shape]
    assert set(PER_ELEMENT) == {"K", "alpha_now_deg", "alpha_min_deg", "alpha_limit_deg", "improvement", "ending_case"}
    for name, key in [("K", "K"), ("alpha_now_deg", "alpha_now_deg"), ("alpha_min_deg", "alpha_min_deg"),
                      ("alpha_limit_deg", "alpha_limit_bulk_deg"), ("ending_case", "ending_case")]:
        v = r.per_element(name)
        assert v.shape == (mesh.n_elements,) and v.tolist() == [i[key] for i in info], name
    imp = r.per_element("improvement")
    assert imp.tolist() == [i["alpha_limit_bulk_deg"] / i["alpha_now_deg"] for i in info]
    assert set(r.per_element("ending_case").tolist()) <= {1, 2, 3} and len(ENDING_CASES) == 3
    assert (r.per_element("alpha_min_deg") <= r.per_element("alpha_now_deg")).all()
    assert (r.per_element("alpha_min_deg") <= r.per_element("alpha_limit_deg")).all()
    with pytest.raises(fourtle.FourtleError, match="no per-element value 'area'"):
        r.per_element("area")


def test_needles_long_orbits_and_orbits_too_long_match_the_reference():
    from fourtle.core.errors import MeshError

    def needle(k):  # apex (1 + i)/2^k over the edge [0, 1] (SPEC §2: K grows like 2^k / 2)
        h = 2.0**-k
        return from_arrays(np.array([[0, 0], [1, 0], [h, h], [0.5, -0.3]]), np.array([[0, 1, 2], [0, 3, 1]]))

    r = assert_same_as_reference(needle(6), 1000)  # K of tens: finished on its own
    assert r.K_max > 20
    r = assert_same_as_reference(needle(16), 3)  # past the loop's cap: handed to compute_orbit
    assert r.K_max > 20_000
    with pytest.raises(MeshError) as fast:
        analyze_mesh(needle(19))  # K ~ 2^18: more classes than fourtle analyses
    with pytest.raises(MeshError) as ref:
        _reference_analyze_mesh(needle(19))
    assert str(fast.value) == str(ref.value) and str(fast.value).startswith("Element 0: This triangle has more than")


def test_claims_per_element_and_over_the_mesh():
    from fourtle.core import bounds
    from fourtle.core.orbit import compute_orbit

    mesh = read_mesh(sample_path("slivers"))
    r = analyze_mesh(mesh)
    for e in (0, 7, mesh.n_elements - 1):
        want = bounds.evaluate(compute_orbit(mesh.triples[e]))
        got = r.claims_of(e)
        assert {k: (b.holds, b.hypothesis_met, b.value) for k, b in got.items()} == \
            {k: (b.holds, b.hypothesis_met, b.value) for k, b in want.items()}
    summary = r.claims_summary()
    assert set(summary) == set(r.claims_of(0))
    for key, d in summary.items():
        assert d["holds"] + d["fails"] + d["hypothesis_not_met"] == mesh.n_elements
        fails = [e for e in range(mesh.n_elements)
                 if r.claims_of(e)[key].hypothesis_met and not r.claims_of(e)[key].holds]
        assert d["fails"] == len(fails) and d["failing_elements"] == [int(mesh.element_ids[e]) for e in fails[:20]]
    assert any(d["fails"] for d in summary.values())  # the poor mesh shows findings
    with pytest.raises(fourtle.FourtleError, match="There is no element 360"):
        r.claims_of(360)


def test_csv_and_json_counts_agree_with_the_per_shape_fields(gmsh_mesh):
    import csv
    import io

    for mesh, m in [(gmsh_mesh, 2), (read_mesh(sample_path("slivers")), 30)]:
        r = analyze_mesh(mesh, m)
        rows = list(csv.reader(io.StringIO(r.csv("elements"))))
        assert len(rows) == mesh.n_elements + 1
        for (e, s, i), row in zip(r.element_rows(), rows[1:]):
            assert row == [str(v) for v in (e, s, i["K"], i["cycle_start"], i["ending_case"])] + \
                [f"{i[k]:.6f}" for k in ("alpha_now_deg", "alpha_min_deg", "alpha_max_deg", "alpha_limit_bulk_deg")] + \
                [str(int(i["improves"])), str(int(i["degrades"]))]
        d = r.as_dict()
        assert d["classes_at_level"] == len(r.class_counts) and d["limit_classes"] == len(r.limit_shares)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.lists(st.integers(0, 6), min_size=1, max_size=8), min_size=1, max_size=6),
       st.sampled_from([0, 2**60, 2**200, 10**400]))
def test_exact_ranks_within_orbits_also_where_the_floats_tie(segments, base):
    from fourtle.core.mesh_analysis import _dense_ranks, _obj

    keys = [base + k for seg in segments for k in seg]  # equal floats, different integers
    seg = np.repeat(np.arange(len(segments)), [len(s) for s in segments])
    got = _dense_ranks(_obj(keys), seg).tolist()
    want = []
    for s in segments:
        levels = sorted(set(s))
        want += [levels.index(k) for k in s]
    assert got == want


@pytest.mark.parametrize("h", [1e-160, 1e-300, 2.0**-1000])
def test_extremely_flat_elements_match_the_reference(h):
    """Angles whose tangent squared is subnormal, integers of thousands of bits."""
    mesh = from_arrays(np.array([[0, 0], [1, 0], [0.5, h], [0.5, -0.3]]), np.array([[0, 1, 2], [0, 3, 1]]))
    r = assert_same_as_reference(mesh, 5)
    assert 0 < r.smallest_angle_deg["level_0"] < 1e-150


@pytest.mark.parametrize("m", [0, 1, 2, 3])
def test_each_elements_level_m_worst_angle_equals_its_refined_descendants(gmsh_mesh, m):
    """MeshReport.smallest_at_level(m) (what the workspace colours an element by beyond its face
    budget) is the smallest angle of the element's level-m faces, refined for real; and
    class_smallest_deg of a uniform refinement's faces is each face's own smallest angle."""
    from fourtle.core.mesh_refine import refine_trimesh

    for mesh in meshes(gmsh_mesh):
        r = analyze_mesh(mesh, 0)
        per = r.smallest_at_level(m)
        for e, tri in enumerate(mesh.triangles):
            refined = fourtle.refine(Triangle.from_vertices(mesh.points[tri]), m)
            assert per[e] == pytest.approx(_smallest_angle_deg(refined.points[refined.faces]).min(), abs=1e-6)
        assert per.min() == analyze_mesh(mesh, m).smallest_angle_deg["level_m"]
        if m:
            rf = refine_trimesh(mesh, m, report=r)
            own = r.class_smallest_deg(rf.element, rf.cls)
            assert own == pytest.approx(_smallest_angle_deg(rf.points[rf.triangles]), abs=1e-6)
            assert np.array_equal(np.minimum.reduceat(own, np.arange(0, len(own), 4**m)), per)
    limit = r.smallest_at_level(None)
    assert np.array_equal(limit, r.per_element("alpha_min_deg"))
