"""The shipped sample meshes (issue 10, part 7): each reads, analyses, and is what it says it is."""

import numpy as np
import pytest

from fourtle.core.errors import FourtleError
from fourtle.core.mesh_analysis import analyze_mesh
from fourtle.io.mesh_read import read_mesh
from fourtle.io.samples import SAMPLES, sample_path


def _edge_lengths(mesh):
    p = mesh.points[mesh.triangles]
    return np.stack([np.hypot(*(p[:, (k + 1) % 3] - p[:, k]).T) for k in range(3)], axis=1)


@pytest.mark.parametrize("name", list(SAMPLES))
def test_every_sample_reads_and_analyses(name):
    path = sample_path(name)
    assert path.is_file() and path.suffix == ".msh" and path.stat().st_size < 200_000
    mesh = read_mesh(path)
    assert 300 <= mesh.n_elements <= 5000
    assert not mesh.skipped and not mesh.notes  # only triangles are saved
    r = analyze_mesh(mesh, 3)
    assert sum(r.histogram["level_m"]) == mesh.n_elements * 4**3
    assert f"{mesh.n_elements:,}".replace(",", " ") in SAMPLES[name]  # the description's count is true
    # a conforming triangulation of one connected domain: every interior edge in exactly two elements
    e = np.sort(mesh.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    _, k = np.unique(e, axis=0, return_counts=True)
    assert set(k.tolist()) <= {1, 2}


def test_hole_is_a_delaunay_mesh_with_a_hole():
    mesh = read_mesh(sample_path("hole"))
    P, T = len(mesh.points), mesh.n_elements
    e = np.sort(mesh.triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    E = len(np.unique(e, axis=0))
    assert P - E + T == 0  # Euler characteristic of a disc with one hole
    c = mesh.points[mesh.triangles].mean(axis=1)
    assert not (np.hypot(c[:, 0] - 0.7, c[:, 1] - 0.5) < 0.28).any()  # nothing inside the hole
    r = analyze_mesh(mesh)
    assert r.K_max == 2  # a Delaunay mesh of a smooth domain: acute elements
    assert r.smallest_angle_deg["level_0"] > 25


def test_lshape_is_graded_towards_its_reentrant_corner():
    mesh = read_mesh(sample_path("lshape"))
    p = mesh.points
    assert p[:, 0].min() == -1 and p[:, 1].max() == 1
    assert not ((p[:, 0] > 1e-12) & (p[:, 1] < -1e-12)).any()  # the quadrant x > 0, y < 0 is cut away
    d = np.hypot(*mesh.points[mesh.triangles].mean(axis=1).T)
    size = _edge_lengths(mesh).max(axis=1)
    near, far = size[d < 0.05], size[d > 0.5]
    assert len(near) >= 50 and near.max() < far.min()
    rings = [size[(d >= lo) & (d < hi)].mean() for lo, hi in [(0, 0.05), (0.05, 0.2), (0.2, 0.5), (0.5, 2)]]
    assert rings == sorted(rings) and rings[-1] > 10 * rings[0]


def test_slivers_is_poor_long_orbits_and_degrading_elements():
    mesh = read_mesh(sample_path("slivers"))
    r = analyze_mesh(mesh, 1000)
    assert r.smallest_angle_deg["level_0"] < 1
    assert r.K_max >= 15
    assert float(r.fraction_below["level_0"]) > 0.9  # nearly every element below 20°
    assert r.fraction_below["limit"] < r.fraction_below["level_0"]  # refinement improves the bulk …
    assert r.degrading_elements  # … but some elements have worse descendants
    assert r.distinct_shapes_ever > 5 * len(r.shapes)


def test_an_unknown_sample_is_one_clear_error():
    with pytest.raises(FourtleError, match="There is no sample mesh 'nope': the samples are hole, lshape, slivers"):
        sample_path("nope")


def test_the_shipped_files_are_what_the_script_makes(tmp_path):
    pytest.importorskip("gmsh")
    import runpy
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "tools" / "make_sample_meshes.py"
    if not script.is_file():
        pytest.skip("tools/ is not part of this installation")
    mod = runpy.run_path(str(script))
    assert mod["main"]([str(tmp_path)]) == 0
    for name in SAMPLES:
        a, b = read_mesh(tmp_path / f"{name}.msh"), read_mesh(sample_path(name))
        assert np.array_equal(a.points, b.points) and np.array_equal(a.triangles, b.triangles), name
