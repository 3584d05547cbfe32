"""The vectorized atlas against the scalar exact core (fourtle.core.orbit and bounds)."""

import math
import random

import numpy as np
import pytest

from fourtle.core import exact
from fourtle.core.atlas import (
    CLAIM_KEYS, QUANTITIES, STATUS_CAPPED, STATUS_FAILS, STATUS_HOLDS, STATUS_OUTSIDE,
    ComputationCancelled, compute_atlas, evaluate_triples,
)
from fourtle.core.bounds import evaluate
from fourtle.core.errors import InvalidInputError
from fourtle.core.orbit import compute_orbit
from fourtle.core.triangle import Triangle
from fourtle.io.atlas_data import atlas_csv_text, atlas_npz_bytes, csv_header, load_atlas_npz

INT_CLAIM_VALUES = ("ri_bound", "improved_bound", "lower_bound", "quasi_exact_bound", "exact_procedure")


@pytest.fixture(scope="module")
def atlas36():
    # resolution 36: x = i/70, y = j/40 * 7/8 … contains z = 1/5 + 2i/5 and 1/10 + 3i/10 (right angle)
    # and z = 1/5 + 3i/5 (on |z - 1| = 1, a = b), besides the isosceles column x = 1/2 (b = c)
    return compute_atlas(36)


def assert_matches_exact(r, i, t):
    o = compute_orbit(t)
    bd = evaluate(o)
    where = f"triple {t}"
    assert r["K"][i] == o.K, where
    assert r["N"][i] == o.first_nonobtuse, where
    assert r["cycle_start"][i] == o.cycle_start, where
    assert r["ending_case"][i] == o.ending_case, where
    for k in CLAIM_KEYS:
        assert r[f"holds:{k}"][i] == bd[k].holds, (k, where)
        assert r[f"hyp:{k}"][i] == bd[k].hypothesis_met, (k, where)
    for k in INT_CLAIM_VALUES:
        assert r[f"value:{k}"][i] == bd[k].value, (k, where)
    for k in ("alpha_max_lower", "alpha_max_upper", "alpha_min_half", "alpha_min_cor13", "beta_upper"):
        assert r[f"value:{k}"][i] == pytest.approx(bd[k].value, rel=1e-9, abs=1e-12), (k, where)
        assert r[f"observed:{k}"][i] == pytest.approx(bd[k].observed, rel=1e-9, abs=1e-12), (k, where)


def evaluate_list(triples, **kw):
    a, b, c = (np.array(v, np.int64) for v in zip(*triples))
    return evaluate_triples(a, b, c, **kw)


def random_apex_triples(L, n, rng):
    out = []
    while len(out) < n:
        X, Y = rng.randint(1, L // 2), rng.randint(1, L)
        if (L - X) ** 2 + Y * Y <= L * L:
            out.append(exact.sort_desc(L * L, (L - X) ** 2 + Y * Y, X * X + Y * Y))
    return out


def test_random_grid_points_equal_the_exact_orbit_and_claims():
    atlas = compute_atlas(128)
    jj, ii = np.nonzero(atlas.mask)
    rng = np.random.default_rng(5)
    pick = rng.choice(ii.size, 300, replace=False)
    for p in pick:
        i, j = int(ii[p]), int(jj[p])
        t = atlas.squared_edges(i, j)
        o = compute_orbit(t)
        bd = evaluate(o)
        assert atlas.fields["K"][j, i] == o.K
        assert atlas.fields["N"][j, i] == o.first_nonobtuse
        assert atlas.fields["ending_case"][j, i] == o.ending_case
        assert atlas.fields["exact_procedure"][j, i] == bd["exact_procedure"].value
        for k in CLAIM_KEYS:
            assert atlas.holds[k][j, i] == bd[k].holds, (k, i, j)
            assert atlas.hypothesis_met[k][j, i] == bd[k].hypothesis_met, (k, i, j)
        amax = max(c.angles[2] for c in o.classes)
        assert atlas.fields["alpha_max_ratio"][j, i] == pytest.approx(amax / o.classes[0].angles[2], rel=1e-12)


def test_pixel_apex_is_the_exact_shape_and_the_float_axes(atlas36):
    i, j = 14, 16
    tri = atlas36.triangle(i, j)
    x, y = tri.vertices[2]
    assert (x, y) == pytest.approx((atlas36.x[i], atlas36.y[j]), abs=1e-15)
    assert (atlas36.x[i], atlas36.y[j]) == pytest.approx((0.2, 0.4), abs=1e-15)
    assert atlas36.X[i] * 5 == atlas36.denominator and atlas36.Y[j] * 5 == 2 * atlas36.denominator


def test_fine_random_apexes_use_the_exact_fallbacks():
    # coordinates X / 2**29: the degree-4 claim tests leave int64 and the angles need exact areas
    rng = random.Random(11)
    ts = random_apex_triples(2**29, 250, rng)
    r = evaluate_list(ts)
    for i, t in enumerate(ts):
        assert_matches_exact(r, i, t)


def test_needles_near_the_degenerate_corner():
    L = 2**29
    rng = random.Random(3)
    ts = []
    for _ in range(40):
        rho, th = 10 ** rng.uniform(-3, -1), rng.uniform(0.05, math.pi / 2)
        X, Y = int(rho * math.cos(th) * L), max(1, int(rho * math.sin(th) * L))
        ts.append(exact.sort_desc(L * L, (L - X) ** 2 + Y * Y, X * X + Y * Y))
    ts.append(Triangle.from_vertices([(0, 0), (1, 0), (1 / 512, 1 / 512)]).squared_edges)  # K ~ 256
    r = evaluate_list(ts)
    assert r["K"].max() > 100
    for i, t in enumerate(ts):
        assert_matches_exact(r, i, t)


def test_boundary_curves_are_decided_exactly():
    rng = random.Random(2)
    right = [exact.sort_desc(b + c, b, c) for b, c in ((rng.randint(1, 10**8), rng.randint(1, 10**8)) for _ in range(60))]
    arc = []
    for _ in range(60):
        a = rng.randint(2, 10**8)
        arc.append((a, a, rng.randint(1, a)))
    sym = []
    for _ in range(60):
        c = rng.randint(1, 10**8)
        sym.append((rng.randint(c, 4 * c - 1), c, c))
    presets = [(2, 1, 1), (4, 3, 1), (1, 1, 1), (3, 1, 1), (25, 16, 9)]
    ts = right + arc + sym + presets
    r = evaluate_list(ts)
    for i, t in enumerate(ts):
        assert_matches_exact(r, i, t)
    n = len(right)
    assert np.all(r["K"][:n] == 1) and np.all(r["ending_case"][:n] == 2)
    assert np.all(r["holds:improved_bound"][:n])


def test_grid_points_on_the_boundary_curves(atlas36):
    L = atlas36.denominator
    # exact right angles on the grid: K = 1, while every neighbour (not right) has K >= 2
    right = [(i, j) for j in range(36) for i in range(36)
             if atlas36.mask[j, i] and atlas36.X[i] ** 2 - atlas36.X[i] * L + atlas36.Y[j] ** 2 == 0]
    assert {(14, 16), (7, 12), (35, 20)} <= set(right)  # 35, 20: the right isosceles z = (1 + i)/2
    for i, j in right:
        assert atlas36.fields["K"][j, i] == 1 and atlas36.fields["ending_case"][j, i] == 2
        for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            if 0 <= i + di < 36 and atlas36.mask[j + dj, i + di]:
                assert atlas36.fields["K"][j + dj, i + di] >= 2
    # on |z - 1| = 1 (a = b) and on Re z = 1/2 (b = c): compare with the exact core
    a, b, c = atlas36.squared_edges(14, 24)
    assert a == b
    column = [(35, j) for j in range(1, 36) if atlas36.mask[j, 35]]
    for i, j in [(14, 24)] + column:
        t = atlas36.squared_edges(i, j)
        o = compute_orbit(t)
        bd = evaluate(o)
        assert atlas36.fields["K"][j, i] == o.K
        for k in CLAIM_KEYS:
            assert atlas36.holds[k][j, i] == bd[k].holds
    assert all(atlas36.squared_edges(i, j)[1] == atlas36.squared_edges(i, j)[2] for i, j in column)


def test_region_mask_is_exact(atlas36):
    L = atlas36.denominator
    X, Y = np.meshgrid(atlas36.X, atlas36.Y)
    inside = (Y > 0) & ((L - X) ** 2 + Y**2 <= L * L)
    assert np.array_equal(atlas36.mask, inside)
    assert not atlas36.mask[0].any()  # y = 0 is degenerate
    assert atlas36.mask[24, 14]  # on the outer arc: closed region
    assert np.all(atlas36.fields["K"][~atlas36.mask] == 0)
    assert np.all(atlas36.fields["K"][atlas36.mask] >= 1)


def test_long_orbits_are_capped_and_marked():
    atlas = compute_atlas(64, max_classes=4)
    full = compute_atlas(64)
    cap = atlas.capped
    assert cap.any() and not full.capped.any()
    assert np.array_equal(cap, full.mask & (full.fields["K"] > 4))
    assert not any(atlas.holds[k][cap].any() or atlas.hypothesis_met[k][cap].any() for k in CLAIM_KEYS)
    ok = atlas.evaluated
    assert np.array_equal(atlas.fields["K"][ok], full.fields["K"][ok])
    assert np.all(atlas.claim_status("ri_bound")[cap] == STATUS_CAPPED)
    assert np.all(np.isnan(atlas.image("alpha_max_ratio")[cap]))
    r = evaluate_list([Triangle.from_vertices([(0, 0), (1, 0), (1 / 64, 1 / 64)]).squared_edges], max_classes=10)
    assert r["capped"][0] and not r["holds:lower_bound"][0]


def test_progress_reaches_one_and_cancel_stops():
    seen = []
    compute_atlas(40, progress=seen.append, chunk_rows=8)
    assert seen == sorted(seen) and seen[-1] == 1.0 and len(seen) == 5
    calls = []

    def cancel():
        calls.append(1)
        return len(calls) > 2

    with pytest.raises(ComputationCancelled):
        compute_atlas(40, cancel=cancel, chunk_rows=8)


def test_view_api(atlas36):
    assert set(atlas36.fields) == {q.key for q in QUANTITIES}
    assert set(atlas36.holds) == set(atlas36.hypothesis_met) == set(CLAIM_KEYS)
    for q in QUANTITIES:
        img = atlas36.image(q.key)
        assert img.shape == (36, 36) and img.dtype == np.float64
        assert np.all(np.isnan(img[~atlas36.mask])) and not np.isnan(img[atlas36.mask]).any()
    assert atlas36.quantity("K").log_scale
    x0, x1, y0, y1 = atlas36.extent
    assert x0 < 0 < 0.5 < x1 and y0 < 0 < 0.875 < y1
    assert atlas36.pixel_at(atlas36.x[14] + 1e-4, atlas36.y[16]) == (14, 16)
    assert atlas36.pixel_at(5.0, 0.3) is None
    with pytest.raises(ValueError):
        atlas36.fields["K"][1, 1] = 7  # read-only: the atlas is frozen data
    st = atlas36.claim_status("improved_bound")
    assert np.all(st[~atlas36.mask] == STATUS_OUTSIDE)
    assert (st == STATUS_FAILS).any() and (st == STATUS_HOLDS).any()  # a known finding: eq. (2) fails
    with pytest.raises(InvalidInputError):
        atlas36.image("nope")
    with pytest.raises(InvalidInputError):
        atlas36.triangle(0, 0)


@pytest.mark.parametrize("res", [1, 0, 10**6, 2.5, (10,), "64"])
def test_bad_resolution_is_a_clear_error(res):
    with pytest.raises(InvalidInputError):
        compute_atlas(res)


def test_bad_triples_are_rejected():
    with pytest.raises(InvalidInputError):
        evaluate_list([(1, 2, 1)])  # unsorted
    with pytest.raises(InvalidInputError):
        evaluate_list([(4, 1, 1)])  # degenerate: a = (√b + √c)²
    with pytest.raises(InvalidInputError):
        evaluate_list([(2**61, 2**61, 1)])  # beyond int64 iteration


def test_npz_round_trip_and_csv(atlas36):
    back = load_atlas_npz(atlas_npz_bytes(atlas36))
    assert back.denominator == atlas36.denominator and back.extent == atlas36.extent
    assert np.array_equal(back.mask, atlas36.mask) and np.array_equal(back.X, atlas36.X)
    for k in atlas36.fields:
        assert np.array_equal(back.fields[k], atlas36.fields[k]) and back.fields[k].dtype == atlas36.fields[k].dtype
    for k in CLAIM_KEYS:
        assert np.array_equal(back.holds[k], atlas36.holds[k])
        assert np.array_equal(back.hypothesis_met[k], atlas36.hypothesis_met[k])
    assert back.squared_edges(14, 16) == atlas36.squared_edges(14, 16)
    with pytest.raises(InvalidInputError):
        load_atlas_npz(b"not an npz")

    lines = atlas_csv_text(atlas36).splitlines()
    assert lines[0].split(",") == csv_header()
    assert len(lines) - 1 == int(atlas36.mask.sum())
    hdr = csv_header()
    row = next(ln.split(",") for ln in lines[1:] if ln.startswith("14,16,"))
    assert float(row[hdr.index("x")]) == atlas36.x[14] and int(row[hdr.index("K")]) == 1
    assert row[hdr.index("holds_lower_bound")] == "1"


def test_orbit_only_preview_matches_the_exact_orbit():
    rng = random.Random(8)
    ts = random_apex_triples(2**20, 200, rng) + [(2, 1, 1), (1, 1, 1)]
    ts.append(Triangle.from_vertices([(0, 0), (1, 0), (1 / 256, 1 / 256)]).squared_edges)
    r = evaluate_list(ts, claims=False)
    assert "holds:ri_bound" not in r
    for i, t in enumerate(ts):
        o = compute_orbit(t)
        assert (r["K"][i], r["N"][i], r["cycle_start"][i], r["ending_case"][i]) == (
            o.K, o.first_nonobtuse, o.cycle_start, o.ending_case), t
    assert evaluate_list(ts[-1:], claims=False, max_classes=20)["capped"][0]
