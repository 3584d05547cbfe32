"""The pieces of the uniform refinement's class walk (issue 20 item 2) against the slower ones they
replace: residues in the forms' layout equal _residue_edges'; the signs of forms are the same by one
matrix product, term by term and with per-column coefficients (floats and residues); the walk of
the shared orbit tree equals the exact per-shape tables on elements of every kind."""

import numpy as np
import pytest
import uniform_fast_reference as REF
from mesh_samples import grid_mesh

from fourtle.core import mesh_refine as MR
from fourtle.io.mesh_read import from_arrays, read_mesh
from fourtle.io.samples import sample_path


def meshes():
    pts, tri = grid_mesh(6, 3, jitter=0.35, seed=3)
    pts[:, 1] *= 0.08  # obtuse slivers: long orbits
    out = {"poor": from_arrays(pts, tri), "right grid": from_arrays(*grid_mesh(4, 3)),
           "slivers": read_mesh(sample_path("slivers"))}
    pts, tri = grid_mesh(3, 3, jitter=0.2, seed=1)
    out["huge grid"] = from_arrays(pts * 3.0**40, tri)  # large grid integers: residues mod p too
    far = pts.copy()
    far[:, 0] += 1e6
    out["far"] = from_arrays(far, tri)
    spread = pts.copy()
    spread[:, 0] += 3e-13  # coordinates 2^40 apart within an element: shifts of 40 bits on its grid
    out["spread"] = from_arrays(spread, tri)
    return out


@pytest.mark.parametrize("level", [1, 4])
def test_residues_in_the_forms_layout_equal_residue_edges(level):
    for name, mesh in meshes().items():
        pts, tri = mesh.points, np.asarray(mesh.triangles)
        X, ok, top, (R0, R1, scale) = MR._edges_and_residues(pts, tri, level)
        L_sq = np.stack(MR._squared_edges(pts, tri), axis=1)
        W0, W1, e0 = REF._residue_edges(pts, tri, L_sq, level)
        assert np.array_equal(X, L_sq.T) and np.array_equal(top, L_sq.max(axis=1)), name
        assert R0.dtype == np.uint64 and np.array_equal(R0, W0.T), name
        assert np.array_equal(scale, -2 * e0), name
        if R1 is None:
            assert (W1 == -1).all(), name
        else:
            assert np.array_equal(R1, W1.T), name
        # every element's residues mod p (as if every float bound were too large for mod 2^64 alone)
        R1 = MR._residues(pts, tri, np.full(tri.shape[0], np.inf), level)[1]
        assert np.array_equal(R1, REF._residue_edges(pts, tri)[1].T) and (R1 >= 0).all(), name


def _cases():
    """Columns of sorted squared edges with ties (exact zeros of forms) and their residues."""
    out = []
    for mesh in meshes().values():
        pts, tri = mesh.points, np.asarray(mesh.triangles)
        X, ok, top, res = MR._edges_and_residues(pts, tri, 2)
        roles = MR._exact_roles(pts, tri, X, top, res, ok)
        cols = np.stack([MR._EDGE_OF[roles[:, 0], roles[:, 1]], MR._EDGE_OF[roles[:, 0], roles[:, 2]],
                         MR._EDGE_OF[roles[:, 1], roles[:, 2]]])
        r = np.flatnonzero(ok)
        c = cols[:, r]
        R0, R1, scale = MR._take_res(res, r)
        out.append((np.take_along_axis(X[:, r], c, 0),
                    (np.take_along_axis(R0, c, 0), None if R1 is None else np.take_along_axis(R1, c, 0), scale)))
    return out


FORMS = [MR._L1_FORMS, ((1, -1, 0), (0, 0, 0), (-2, 2, 2), (0, 1, -1)), ((-3, 3, 6), (1, -1, -2), (0, 0, 0), (2, 0, -1))]


def test_signs_by_product_term_by_term_and_per_column_agree(monkeypatch):
    for X, res in _cases():
        for forms in FORMS:
            for r in (None, res):
                prod = MR._prove(forms, X, r)
                monkeypatch.setattr(MR, "_CHUNK", 0)  # term by term
                terms = MR._prove(forms, X, r)
                monkeypatch.undo()
                gi = np.arange(X.shape[1]) % len(FORMS)
                rows = MR._prove_rows(FORMS, gi, X, r)
                for a, b in zip(prod, terms):
                    assert np.array_equal(a, b)
                for g, f in enumerate(FORMS):
                    sel = gi == g
                    want = MR._prove(f, X[:, sel], MR._take_res(r, np.flatnonzero(sel)))
                    assert np.array_equal(rows[0][:, sel], want[0]) and np.array_equal(rows[1][:, sel], want[1])
        sign, unproved = MR._prove(FORMS[1], X, res)
        assert not unproved[1].any() and (sign[1] == 0).all()  # the zero form: 0, proved


def test_residues_prove_the_ties_floats_cannot():
    X, res = _cases()[1]  # the right grid: right-angled elements
    sign, unproved = MR._prove(MR._L1_FORMS, X, None)
    assert unproved[3].all()  # d - a = 2(b + c - a) = 0 at right angles: floats never prove it
    sign, unproved = MR._prove(MR._L1_FORMS, X, res)
    assert not unproved.any() and (sign[3] == 0).all()


def _exact_tables(mesh, L):
    index: dict = {}
    es = np.fromiter((index.setdefault(t, len(index)) for t in mesh.triples), np.int64, mesh.n_elements)
    return MR._per_element_tables(MR._classes(list(index), L), es, L)


@pytest.mark.parametrize("floats_first", [True, False])
def test_the_walk_equals_the_exact_tables(floats_first):
    for name, mesh in meshes().items():
        tri = np.asarray(mesh.triangles, np.int64)
        for L in (1, 3, 6):
            calls = []
            roles, leaves = MR._element_tables(mesh.points, tri, L, lambda i: calls.append(i) or mesh.triples[i],
                                               floats_first)
            np.testing.assert_array_equal(roles, MR.element_roles(mesh.points, tri), err_msg=name)
            for g, w in zip(leaves.tables(), _exact_tables(mesh, L)):
                assert np.array_equal(g, w), (name, L, floats_first)
            if name != "spread":  # (there grids of 2^40 times finer units leave some to the exact path)
                assert not calls, (name, L)  # floats and residues decided every element
