"""The audit: deterministic samples, counts that add up, counterexamples the exact core confirms."""

import json

import numpy as np
import pytest

from fourtle.core import exact
from fourtle.core.atlas import CLAIM_KEYS
from fourtle.core.audit import KIND_FRACTIONS, MAX_SAMPLES, run_audit, sample_triangles
from fourtle.core.bounds import evaluate
from fourtle.core.errors import InvalidInputError
from fourtle.core.orbit import compute_orbit
from fourtle.core.triangle import Triangle


@pytest.fixture(scope="module")
def report():
    return run_audit(3000, 7, crosscheck=300, confirm=5)


def test_same_seed_same_report_other_seed_other_samples(report):
    again = run_audit(3000, 7, crosscheck=300, confirm=5)
    assert json.dumps(again.to_json(), sort_keys=True) == json.dumps(report.to_json(), sort_keys=True)
    s1, s2 = sample_triangles(500, 7), sample_triangles(500, 8)
    assert np.array_equal(s1.a, sample_triangles(500, 7).a) and np.array_equal(s1.b, sample_triangles(500, 7).b)
    assert not np.array_equal(s1.b, s2.b)


def test_samples_are_valid_exact_and_of_every_kind():
    s = sample_triangles(2000, 3)
    assert len(s) == 2000
    counts = np.bincount(s.kind, minlength=len(KIND_FRACTIONS))
    for (name, frac), n in zip(KIND_FRACTIONS, counts):
        assert abs(n - frac * 2000) <= 1, name
    assert np.all(s.a >= s.b) and np.all(s.b >= s.c) and np.all(s.c > 0)
    for i in range(0, 2000, 37):
        verts, is_exact = s.vertices(i)
        t = exact.reduce_triple(s.triple(i))
        if is_exact:  # the printed vertices are exactly the triangle tested
            assert Triangle.from_vertices(verts).squared_edges == t
        else:
            a, b, c = t
            assert a == b + c or a == b or b == c
    deg = s.apex[s.kind == 1]
    assert deg[:, 1].min() < 1e-5  # really near-degenerate
    near = s.apex[s.kind == 2]
    dist = np.abs(np.hypot(near[:, 0] - 0.5, near[:, 1]) - 0.5)
    assert np.median(dist) < 1e-4 and dist.max() < 0.011


def test_counts_add_up(report):
    assert set(report.claims) == set(CLAIM_KEYS)
    assert sum(report.kinds.values()) == report.samples == 3000
    for key, c in report.claims.items():
        assert c.tested == report.samples - report.capped
        assert 0 <= c.violations <= c.hypothesis_met <= c.tested, key
        assert c.violations <= c.violations_any, key
        assert (c.counterexample is None) == (c.violations == 0), key
        assert (c.counterexample_any is None) == (c.violations_any == 0), key
        assert sum(c.by_kind.values()) == c.violations
        assert c.confirmed == c.checked  # every re-checked violation is one for the exact core too
        assert c.crosscheck_disagreements == 0, key


def test_every_counterexample_is_confirmed_by_a_direct_exact_computation(report):
    found = 0
    for key, c in report.claims.items():
        for ce in (c.counterexample, c.counterexample_any):
            if ce is None:
                continue
            found += 1
            tri = Triangle.from_vertices(ce.vertices) if ce.vertices_exact else Triangle.from_squared_edges(*ce.squared_edges)
            assert tri.squared_edges == tuple(ce.squared_edges)
            bd = evaluate(compute_orbit(tri.squared_edges))
            assert not bd[key].holds, key
            assert bd[key].hypothesis_met == ce.hypothesis_met, key
            assert ce.confirmed
            assert compute_orbit(tri.squared_edges).K == ce.K
            assert sum(ce.angles_deg) == pytest.approx(180)
    assert found >= 4


def test_known_findings_and_theorems(report):
    c = report.claims
    # theorems that hold: never violated, also not on exact right/isosceles shapes
    for key in ("lower_bound", "alpha_min_half", "quasi_exact_bound", "exact_procedure", "ri_bound"):
        assert c[key].violations_any == 0, key
    # published claims that fail for real triangles, far from any rounding
    assert c["improved_bound"].violations > 0
    assert c["improved_bound"].extra["violations_robust_to_rounding"] == c["improved_bound"].violations
    assert c["alpha_min_cor13"].violations > 0 and "T4" in c["alpha_min_cor13"].extra["fails_for_paper_triangles"]
    assert c["alpha_max_lower"].violations > 0 and "T2" in c["alpha_max_lower"].extra["fails_for_paper_triangles"]
    # the paper's excuse for T2: under the upper line's hypothesis the lower bound holds
    assert c["alpha_max_lower"].extra["violations_with_upper_line_hypothesis"] == 0
    worst = c["improved_bound"].counterexample
    assert worst.severity >= 1 and worst.K > worst.value


def test_json_is_serializable_and_keeps_the_schema(report):
    d = json.loads(json.dumps(report.to_json()))
    assert list(d) == ["claims"]
    for key, c in d["claims"].items():
        assert {"tested", "hypothesis_met", "violations", "counterexample"} <= set(c)
        ce = c["counterexample"]
        if ce is not None:
            assert len(ce["vertices"]) == 3 and all(len(p) == 2 for p in ce["vertices"])
            assert len(ce["angles_deg"]) == 3


@pytest.mark.parametrize("kw", [{"samples": 0}, {"samples": 2.5}, {"seed": -1}, {"max_classes": 0}])
def test_bad_arguments_are_clear_errors(kw):
    args = {"samples": 10, "seed": 0, **kw}
    with pytest.raises(InvalidInputError):
        run_audit(args.pop("samples"), args.pop("seed"), **args)


@pytest.mark.parametrize("n", range(1, 13))
def test_every_small_sample_count_works(n):
    # kinds with a share that rounds to no sample used to fail ("need at least one array")
    r = run_audit(samples=n, crosscheck=3, confirm=2)
    assert r.samples == n and sum(r.kinds.values()) == n
    assert all(c.tested <= n for c in r.claims.values())


@pytest.mark.parametrize("bad", [0, -1, 10**5000, 2.5, True, MAX_SAMPLES + 1], ids=["0", "-1", "1e5000", "2.5", "True", "max+1"])
def test_sample_count_bounds_are_checked_up_front(bad):
    with pytest.raises(InvalidInputError) as e:
        run_audit(samples=bad)
    assert len(str(e.value)) < 200
