"""The few elements that neither the floats nor the level-1 signs decide (exact right angles, ties)
take their roles and class tables from their exact integers (``mesh_refine._few_exact``) instead
of the residues' walk: the same roles and triples as the exact functions, the same refinement as
the reference, and the walk no longer runs for them."""

import numpy as np
import pytest
from test_uniform_forms import meshes, triangle_mesh

from fourtle.core import mesh_refine as MR
from fourtle.core.mesh_fast import exact_triples


def test_few_exact_equals_the_exact_roles_and_triples():
    rng = np.random.default_rng(5)
    for name, mesh in meshes().items():
        tri = np.asarray(mesh.triangles, np.int64)
        d = np.sort(rng.choice(len(tri), size=min(40, len(tri)), replace=False))
        roles, triples = MR._few_exact(mesh.points, tri, d)
        assert roles.dtype == np.int64 and np.array_equal(roles, MR.element_roles(mesh.points, tri[d])), name
        assert triples == exact_triples(mesh.points, tri, d), name
        assert triples == [mesh.triples[int(e)] for e in d], name


def test_few_exact_says_none_for_a_degenerate_element():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.25, 0.5], [2.0, 0.0]])
    tri = np.array([[0, 1, 2], [0, 1, 3]])  # the second one collinear
    assert MR._few_exact(pts, tri, np.array([0])) is not None
    assert MR._few_exact(pts, tri, np.array([0, 1])) is None


@pytest.mark.parametrize("level", [2, 3])
def test_the_few_left_skip_the_walk_and_refine_as_the_reference(monkeypatch, level):
    import uniform_reference as ref

    mesh = triangle_mesh(0.004)  # its corners are exact right angles: left to the exact path
    want = ref.refine_trimesh(mesh, level)
    few, res = [], []
    real_few, real_res = MR._few_exact, MR._residues
    monkeypatch.setattr(MR, "_few_exact", lambda p, t, d: few.append(len(d)) or real_few(p, t, d))
    monkeypatch.setattr(MR, "_residues", lambda p, t, *a: res.append(len(t)) or real_res(p, t, *a))
    got = MR.refine_trimesh(mesh, level)
    assert few and 0 < few[0] <= MR._FEW_LEFT and not res  # taken, and no residues at all
    for f in ("points", "triangles", "element", "cls", "edges"):
        assert np.array_equal(getattr(got, f), getattr(want, f)), f
    monkeypatch.setattr(MR, "_FEW_LEFT", 0)  # the residues' walk for them: the same refinement
    few.clear()
    again = MR.refine_trimesh(mesh, level)
    assert not few and res
    for f in ("points", "triangles", "element", "cls", "edges"):
        assert np.array_equal(getattr(again, f), getattr(want, f)), f
