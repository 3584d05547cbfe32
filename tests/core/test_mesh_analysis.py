"""The mesh report (issue 10) against the single-triangle core and against actual refinement."""

import math
import time
from fractions import Fraction

import numpy as np
import pytest
from mesh_samples import gmsh_square_with_hole, grid_mesh

import fourtle
from fourtle import Triangle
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
    """Measured, not asserted (the issue's benchmarks are benchmarks/bench_mesh.py's job)."""
    pytest.importorskip("gmsh")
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
    print(f"\n{mesh.n_elements} elements ({len(r.shapes)} distinct shapes, K_max {r.K_max}): gmsh {t1 - t0:.2f} s, "
          f"read + check {t2 - t1:.2f} s, report at level 1000 {t3 - t2:.2f} s")
