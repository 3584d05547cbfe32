import math

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from fourtle import Triangle, analyze, preset
from fourtle.core.bounds import KEYS, printed_algorithms_exact, printed_algorithms_float

apexes = st.tuples(st.floats(0.001, 0.5), st.floats(0.01, 0.5)).filter(
    lambda p: (p[0] - 1) ** 2 + p[1] ** 2 < 1 and (p[0] - 0.5) ** 2 + p[1] ** 2 < 0.25 - 1e-6)


def tri(p):
    return Triangle.from_vertices([(0, 0), (1, 0), p])


def test_every_spec_key_is_evaluated_with_its_fields():
    b = analyze(preset("T1"), 0).bounds
    assert tuple(b) == KEYS
    for k, v in b.items():
        assert v.key == k and v.ref and isinstance(v.holds, bool) and isinstance(v.hypothesis_met, bool)


@settings(max_examples=150, deadline=None)
@given(apexes)
def test_printed_algorithm_exact_and_float_agree_away_from_ties(p):
    t = tri(p)
    g, b, a = t.angles
    fl = printed_algorithms_float(g, b, a)
    ex = printed_algorithms_exact(t.squared_edges)
    # floats can only disagree where phi is within rounding of an integer or of a half
    phis = [r.phi for r in ex.runs]
    assume(all(min(abs(x - round(x)), abs(x - math.floor(x) - 0.5)) > 1e-6 for x in phis))
    assert (fl.U, fl.K) == (ex.U, ex.K)


@settings(max_examples=150, deadline=None)
@given(apexes)
def test_exact_decisions_agree_with_float_comparisons(p):
    an = analyze(tri(p), 0)
    for key in ("alpha_max_lower", "alpha_max_upper", "beta_upper", "alpha_min_half"):
        bd = an.bounds[key]
        margin = abs(bd.value - bd.observed)
        assume(margin > 1e-7)
        if key in ("alpha_max_lower", "alpha_min_half"):
            assert bd.holds == (bd.value <= bd.observed), key
        else:
            assert bd.holds == (bd.observed <= bd.value), key


def test_lower_bound_is_exact_on_a_right_isosceles_triangle():
    # in floats cos45·sin90/sin45 = 1.0000000000000002 and the ceiling would be 2 > K = 1
    b = analyze(preset("right-isosceles"), 0).bounds["lower_bound"]
    assert (b.value, b.observed, b.holds) == (1, 1, True)


def test_acute_and_right_cases_of_theorem5():
    for name, K in [("equilateral", 2), ("right-isosceles", 1), ("30-60-90", 1)]:
        b = analyze(preset(name), 0).bounds
        assert b["improved_bound"].value == K and b["improved_bound"].holds
        assert b["exact_procedure"].value == K and b["exact_procedure"].holds
        assert not b["ri_bound"].hypothesis_met  # Theorem 4 speaks of obtuse triangles only


def test_hypotheses_follow_the_paper():
    b = analyze(preset("T1"), 0).bounds
    assert b["alpha_max_upper"].hypothesis_met  # sin a0 / sin g0 = 0.06 <= sin b0 = 0.54
    assert not analyze(preset("T3"), 0).bounds["alpha_max_upper"].hypothesis_met  # 0.152 > 0.149
    isosceles = analyze(Triangle.from_squared_edges(3, 1, 1), 0).bounds
    assert not isosceles["beta_increasing"].hypothesis_met  # needs alpha0 < beta0 strictly


def test_cor13_equality_is_decided_exactly_on_isosceles_orbits():
    # (3,1,1) -> equilateral -> (3,1,1): alpha_N = 60, alpha_N/2 = 30 = alpha_0 exactly
    b = analyze(Triangle.from_squared_edges(3, 1, 1), 0).bounds["alpha_min_cor13"]
    assert b.holds
    assert b.value == pytest.approx(30) and b.observed == pytest.approx(30)
