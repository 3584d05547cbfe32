"""The float pieces of the fast mesh report (issue 20 item 1) against the plain numpy code they
replaced: the element floats (each coordinate gathered once, the range check by the points),
the ranks of two-class orbits by their row layout, and the class arrays written without masks."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from fourtle.core import mesh_analysis as MA
from fourtle.core import mesh_fast as F
from fourtle.core.mesh_analysis import analyze_mesh, analyze_mesh_exact
from fourtle.io.mesh_read import from_arrays

sys.path.insert(0, str(Path(__file__).parent))
from mesh_samples import grid_mesh  # noqa: E402


def _element_floats_reference(pts, tri):
    """element_floats as it was: every difference checked against the filters' range."""
    i0, i1, i2 = tri[:, 0], tri[:, 1], tri[:, 2]
    with np.errstate(all="ignore"):
        px, py = pts[:, 0], pts[:, 1]
        p0x, p0y = px[i0], py[i0]
        fx01, fy01 = px[i1] - p0x, py[i1] - p0y
        fx02, fy02 = px[i2] - p0x, py[i2] - p0y
        fx12, fy12 = px[i2] - px[i1], py[i2] - py[i1]
        safe = np.ones(len(tri), dtype=bool)
        for v in (fx01, fy01, fx02, fy02, fx12, fy12):
            av = np.abs(v)
            safe &= (av == 0) | ((av >= MA._SAFE_LO) & (av <= MA._SAFE_HI))
        left, right = fx01 * fy02, fy01 * fx02
        det = left - right
        det_err = MA._CCW_BOUND * (np.abs(left) + np.abs(right))
        sure = safe & (np.abs(det) > det_err)
        x, y, z = fx12 * fx12 + fy12 * fy12, fx02 * fx02 + fy02 * fy02, fx01 * fx01 + fy01 * fy01
        m1, n1 = np.maximum(x, y), np.minimum(x, y)
        La, t = np.maximum(m1, z), np.minimum(m1, z)
        Lb, Lc = np.maximum(n1, t), np.minimum(n1, t)
        apart = safe & (La - Lb > MA._LEN_REL * La) & (Lb - Lc > MA._LEN_REL * Lb)
    same = (i0 == i1) | (i1 == i2) | (i0 == i2)
    return (La, Lb, Lc), det, det_err, same, sure, apart


def _bits(v):
    return np.asarray(v).view(np.uint8).tobytes()


@pytest.mark.parametrize("scale", [1.0, 2.0**-420, 1e-300, 1e-140, 2.0**470, 2.0**479, 2.0**480, 1e300])
def test_element_floats_as_with_every_difference_checked(scale):
    rng = np.random.default_rng(5)
    pts = rng.uniform(-1, 1, (300, 2)) * scale
    pts[:5] = 0
    pts[5:9] = pts[9:13]
    tri = rng.integers(0, 300, (3000, 3))
    tri[:20, 1] = tri[:20, 0]  # repeated vertices
    got, ref = F.element_floats(pts, tri), _element_floats_reference(pts, tri)
    assert all(_bits(a) == _bits(b) for a, b in zip(got[0], ref[0]))
    assert all(_bits(a) == _bits(b) for a, b in zip(got[1:], ref[1:]))


def test_all_safe_by_the_points():
    ok = np.array([[0.0, 1.0], [2.0**-428, -(2.0**479)]])
    assert F._all_safe(ok)
    for bad in (2.0**-429, 2.0**480, 5e-324, np.inf, np.nan):
        p = ok.copy()
        p[0, 1] = bad
        assert not F._all_safe(p)
    # near the bounds every difference is in range indeed
    rng = np.random.default_rng(1)
    for s in (2.0**-427, 2.0**478):
        p = (1 + rng.random((200, 2))) * s * rng.choice([-1, 1], (200, 2))
        assert F._all_safe(p)
        d = np.abs(p[:, None, :] - p[None, :, :]).ravel()
        assert ((d == 0) | ((d >= MA._SAFE_LO) & (d <= MA._SAFE_HI))).all()


def test_ranks_by_the_row_layout_as_by_placing_every_row():
    rng = np.random.default_rng(2)
    F_ = 3000
    K = rng.choice([0, 1, 2, 2, 2, 3], F_)
    sh = [np.arange(F_)]
    jj = [np.zeros(F_, dtype=np.int64)]
    for j in (1, 2):
        s = rng.permutation(np.flatnonzero(K > j))
        sh.append(s)
        jj.append(np.full(len(s), j))
    sh, jj = np.concatenate(sh), np.concatenate(jj)
    key = rng.integers(1, 40, len(sh)) * 1.0  # ties in some orbits: not proven apart
    Ek = np.full(len(sh), 1e-12)
    a = F._ranks(key, Ek, sh, jj, K, lead=True)
    b = F._ranks(key, Ek, sh, jj, K)
    rows = K[sh] > 0
    assert np.array_equal(a[0][rows], b[0][rows]) and np.array_equal(a[1][rows], b[1][rows])
    assert (~a[1][rows]).sum() > 10


def test_class_arrays_of_a_mesh_with_shapes_not_proven():
    """Right angles, ties and bin edges (slow shapes) among float ones: the class arrays equal
    the exact path's."""
    pts, tri = grid_mesh(14, 9, jitter=0.3, seed=4)  # (right angles at the border)
    fast = analyze_mesh(from_arrays(pts, tri))._t
    ref = analyze_mesh_exact(from_arrays(pts, tri))._t
    assert 0 < fast.n_float_shapes < fast.S  # both kinds
    for name in ("shape", "j", "bs", "bg", "below", "cid", "jmin", "jmax", "jcyc", "rec_cls"):
        assert np.array_equal(getattr(fast, name), getattr(ref, name)), name
    known = ~np.isnan(fast._alpha_known)
    assert np.array_equal(fast._alpha_c[known], ref.alpha[known])
    assert (np.abs(fast._alpha_c - ref.alpha) <= fast._alpha_e).all()
