"""The float angles of the fast report (issue 20 item 1): ``90° - atan(x/y)`` in place of
``atan2(y, x)`` (a quarter of its cost), within the bound the report trusts, with ``atan2`` itself
only where the ratio is not a number."""

import numpy as np

from fourtle.core import mesh_analysis as MA
from fourtle.core import mesh_fast as F
from fourtle.io.mesh_read import from_arrays


def _spy(monkeypatch):
    calls = []
    real = np.arctan2

    def arctan2(y, x, *a, **k):
        calls.append(np.size(y))
        return real(y, x, *a, **k)

    monkeypatch.setattr(np, "arctan2", arctan2)
    return calls


def test_angles_are_atan2_within_their_bound_and_atan2_only_where_the_ratio_is_nan(monkeypatch):
    rng = np.random.default_rng(20)
    n = 20000
    y = np.abs(rng.standard_normal(n)) * 10.0 ** rng.integers(-30, 30, n)
    x = rng.standard_normal(n) * 10.0 ** rng.integers(-30, 30, n)
    special_y = np.array([0, 0, 0, 0, 1, 1, np.inf, np.inf, np.inf, 1, np.nan, 2.0, 3e-300, 5e-324])
    special_x = np.array([1, -1, 0, -0.0, 0, -0.0, 1, np.inf, -np.inf, -np.inf, 1, -7.0, 1e300, -1e-300])
    y, x = np.r_[y, special_y], np.r_[x, special_x]
    calls = _spy(monkeypatch)
    deg, err = F._angles(y, np.zeros(len(y)), x, np.zeros(len(y)))
    assert calls == [5]  # (0, 0), (0, -0), (inf, inf), (inf, -inf) and the NaN: no number as ratios
    with np.errstate(all="ignore"):  # (atan2 of y >= 0 in long double)
        ref = np.degrees(np.arctan(y.astype(np.longdouble) / x.astype(np.longdouble)))
        ref = np.where(x == 0, 90, np.where(x < 0, ref + 180, ref))
    fine = np.isfinite(y) & np.isfinite(x) & (y > 0)
    assert np.all(np.abs(deg[fine] - ref[fine]) <= 1e-13)
    assert np.all(err[fine] >= 1e-12)
    monkeypatch.undo()
    want = np.degrees(np.arctan2(y, x))
    assert np.array_equal(deg[~fine], want[~fine], equal_nan=True)  # the special values: atan2's


def test_a_report_calls_no_atan2_on_its_classes_floats(monkeypatch):
    import triangle

    t = triangle.triangulate({"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])}, "qa0.002")
    want = MA.analyze_mesh_exact(from_arrays(t["vertices"], t["triangles"])).to_json()
    mesh = from_arrays(t["vertices"], t["triangles"])
    calls = _spy(monkeypatch)
    r = MA.analyze_mesh(mesh)
    assert r.to_json() == want
    assert r._t.n_float_shapes > 0.99 * r._t.S  # (775 elements, 1 550 classes: nearly all decided by floats)
    assert sum(calls) < 20  # (the exact angles of the few other classes only; none over the floats)
