"""The level-1 undecided elements in one pass of forms (issue 20 item 2): residues modulo 2^64 from
the coordinates scaled to int64 exactly (``_residues_short``), every level-1 sign read off twelve
forms of the unsorted squared edges (``_level1_undecided_fast``), against the exact codes of the
elements' exact roles and triples, on ties, right angles and near-ties one unit apart at exponents
from 2^-1000 to 2^1000 (where the floats or the int64 scaling do not apply: the reference path)."""

import math

import numpy as np
import pytest

from fourtle.core import mesh_refine as MR
from fourtle.core.mesh_analysis import element_triples

#: integer triangles: isosceles, right, right isosceles, near-ties one unit apart (e02 - e12 = ±4·2^51,
#: |e| ~ 2^104: no float decides them), a near right angle, scalene ones, obtuse ones
#: (d - b < 0 < d - c), isosceles and near; an isosceles one and a near one whose squared edges
#: are near 2^104 units of their grid (read modulo p too)
BASE = [((0, 0), (2, 0), (1, 3)), ((0, 0), (4, 0), (2, 1)), ((0, 0), (3, 0), (0, 4)), ((0, 0), (2, 0), (1, 1)),
        ((0, 0), (1, 0), (0, 1)), ((0, 0), (2**52, 0), (2**51 + 1, 2**50)), ((0, 0), (2**52, 0), (2**51 - 1, 2**50)),
        ((0, 0), (2**52, 0), (2**51 + 1, 2**51)), ((5, 1), (5 + 2**40, 1), (5 + 2**39, 2**39 + 1)),
        ((0, 0), (7, 1), (3, 5)), ((1, 2), (9, 3), (4, 11)), ((0, 0), (3, 4), (4, 3)), ((0, 0), (3, 4), (-4, 3)),
        ((0, 0), (10, 0), (2, 1)), ((0, 0), (10, 0), (5, 1)), ((0, 0), (10 * 2**48, 0), (2 * 2**48 + 1, 2**48)),
        ((2**52 + 1, 2**52 + 1), (2**53 - 1, 2**52 + 1), (2**52 + 2**51, 2**53 - 4)),
        ((2**52 + 1, 2**52 + 1), (2**53 - 1, 2**52 + 1), (2**52 + 2**51 + 1, 2**53 - 4))]


def adversarial():
    """``(pts, tri, triples, meta)``: every base triangle at every exponent, shifted or not (its coordinates' exponents
    then far apart: past the int64 scaling), each triangle on its own three points;
    ``meta``: each triangle's (base, exponent, shift)."""
    pts, meta = [], []
    for b, tri in enumerate(BASE):
        for e in (-1000, -700, -300, -60, 0, 60, 300, 700, 900):
            for shift in (0, 2**10, 2**60):
                p = [(float(x + shift) * 2.0**e, float(y) * 2.0**e) for x, y in tri]
                if all(np.isfinite(p).ravel()) and len({tuple(q) for q in p}) == 3:
                    pts += p
                    meta.append((b, e, shift))
    pts = np.array(pts)
    tri = np.arange(len(pts)).reshape(-1, 3)
    triples, bad = element_triples(pts, tri)
    keep = np.setdiff1d(np.arange(len(tri)), [e for e, _ in bad])  # (a shift that rounds flat)
    return pts, tri[keep], [triples[k] for k in keep], [meta[k] for k in keep]


def exact_codes(pts, tri, triples):
    """The level-1 face codes and the class after class 0 from the exact roles and triples."""
    roles = MR.element_roles(pts, tri)
    index: dict = {}
    es = np.fromiter((index.setdefault(t, len(index)) for t in triples), np.int64, len(triples))
    _, nx, ra, rb = MR._per_element_tables(MR._classes(list(index), 1), es, 1)
    ra, rb = ra[:, 0], rb[:, 0]
    code = (roles[:, 0] * 3 + roles[:, 1]) * 81 + (ra[:, 0] * 3 + ra[:, 1]) * 9 + rb[:, 0] * 3 + rb[:, 1]
    return code, nx[:, 0]


def test_one_pass_equals_the_exact_codes_and_leaves_only_the_far_rows(monkeypatch):
    pts, tri, triples, meta = adversarial()
    left = []
    real = MR._level1_undecided
    monkeypatch.setattr(MR, "_level1_undecided", lambda p, t, f: left.extend(t[:, 0].tolist()) or real(p, t, f))
    code, nx0 = MR._level1_undecided_fast(pts, tri, lambda i: triples[i])
    want_code, want_nx = exact_codes(pts, tri, triples)
    np.testing.assert_array_equal(code, want_code)
    np.testing.assert_array_equal(nx0, want_nx)
    assert code.dtype == np.int64 and nx0.dtype == np.int32
    # the one pass settles every row at moderate exponents whose coordinates' exponents are at most 9
    # apart (ties, right angles and near-ties included, which no float decides); the others (floats
    # out of range, coordinates too far apart for int64 on their grid) and only they go to the
    # reference path
    def spread(k):  # the exponents of its coordinates' leading bits apart
        q = [math.frexp(float(x))[1] for x in pts[tri[k]].ravel() if x != 0]
        return max(q) - min(q)

    far = np.array([abs(e) > 300 or spread(k) > 9 for k, (_, e, _) in enumerate(meta)])
    assert 0 < far.sum() < len(far) - 40
    np.testing.assert_array_equal(np.isin(tri[:, 0], left), far)
    _, sure = MR._level1_by_floats(pts, tri)
    near = np.array([b in (5, 6, 7) for b, _, _ in meta])
    assert not sure[near & ~far].any() and (near & ~far).sum() >= 20


def test_short_residues_equal_the_residues_where_fine():
    pts, tri, _, _ = adversarial()
    X = np.stack(MR._squared_edges(pts, tri))
    top = X.max(axis=0)
    (R0, R1, scale), fine = MR._residues_short(pts, tri, top, 1)
    W0, W1, wscale = MR._residues(pts, tri, top, 1)
    assert 0 < fine.sum() < len(tri)
    np.testing.assert_array_equal(R0[:, fine], W0[:, fine])
    np.testing.assert_array_equal(scale[fine], wscale[fine])
    assert W1 is not None  # (the rows that need them modulo p too)
    if W1 is not None:
        need = fine & (W1[0] >= 0)
        assert R1 is not None
        np.testing.assert_array_equal(R1[:, need], W1[:, need])


def test_one_pass_on_a_triangle_mesh_needs_no_reference_rows(monkeypatch):
    tr = pytest.importorskip("triangle")
    rng = np.random.default_rng(1)
    box = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    r = tr.triangulate({"vertices": np.vstack([box, rng.random((12, 2)) * 0.9 + 0.05])}, "qa0.002")
    pts, tri = r["vertices"], r["triangles"].astype(np.int64)
    _, sure = MR._level1_by_floats(pts, tri)
    u = np.flatnonzero(~sure)
    assert u.size  # Triangle's ties and right angles
    triples = element_triples(pts, tri)[0]
    monkeypatch.setattr(MR, "_level1_undecided", lambda *a: pytest.fail("the reference path was taken"))
    code, nx0 = MR._level1_undecided_fast(pts, tri[u], lambda i: triples[int(u[i])])
    want_code, want_nx = exact_codes(pts, tri[u], [triples[k] for k in u])
    np.testing.assert_array_equal(code, want_code)
    np.testing.assert_array_equal(nx0, want_nx)


def _near_ties_on_fine_grids():
    """Isosceles-but-one-unit triangles ``(0, 0), (2^52, 0), (2^51 + 1, 2^k)`` (``e02 - e12 = 2^53``) and
    exact isosceles ones ``(2^51, 2^k)``: their grid unit is ``2^(k - 52)``, so their largest squared edge is
    ``2^(208 - 2k)`` units (2^108 … 2^114 for k = 50 … 47) and the near tie ``2^(157 - 2k)`` units."""
    pts, ks = [], []
    for k in (50, 49, 48, 47):
        for apex in (2.0**51 + 1, 2.0**51):
            pts += [(0.0, 0.0), (2.0**52, 0.0), (apex, 2.0**k)]
            ks.append(k)
    pts = np.array(pts)
    return pts, np.arange(len(pts)).reshape(-1, 3), np.array(ks)


def test_one_pass_settles_near_ties_whose_bounds_stay_below_2_63_units(monkeypatch):
    pts, tri, ks = _near_ties_on_fine_grids()
    triples = element_triples(pts, tri)[0]
    _, sure = MR._level1_by_floats(pts, tri)
    assert not sure.any()  # no float decides them
    left = []
    real = MR._level1_undecided_mod
    monkeypatch.setattr(MR, "_level1_undecided_mod", lambda p, t, f, X: left.extend(t[:, 0].tolist()) or real(p, t, f, X))
    code, nx0 = MR._level1_undecided_fast(pts, tri, lambda i: triples[i])
    want_code, want_nx = exact_codes(pts, tri, triples)
    np.testing.assert_array_equal(code, want_code)
    np.testing.assert_array_equal(nx0, want_nx)
    # up to 2^110 units (k >= 49) every sign is read modulo 2^64 (the forms' bounds below 2^63 units, though
    # the largest squared edge is past _L1_GRID_TOP); at 2^112 units the exact tie's too (its float form is 0,
    # its bound 14.02u·2^112 ~ 2^62.8 units), the near tie's not (2^61 units more); beyond, the residues modulo p
    assert 2.0**(208 - 2 * 49) > MR._L1_GRID_TOP
    near = np.arange(len(ks)) % 2 == 0
    np.testing.assert_array_equal(np.isin(tri[:, 0], left), (ks <= 47) | ((ks == 48) & near))


def test_the_twelve_forms_in_floats_and_modulo_2_64():
    rng = np.random.default_rng(3)
    K = np.array(MR._L1_ALL)
    X = rng.integers(-(2**40), 2**40, (3, 40))
    np.testing.assert_array_equal(MR._level1_forms_of(X.astype(np.float64), np.empty((12, 40))), K @ X)
    U = rng.integers(0, 2**63, (3, 40), dtype=np.uint64) | np.uint64(1 << 63)
    got = MR._level1_forms_of(U, np.empty((12, 40), np.uint64))
    want = [[sum(int(k) * int(U[i, j]) for i, k in enumerate(f)) % 2**64 for j in range(40)] for f in MR._L1_ALL]
    assert got.tolist() == want
