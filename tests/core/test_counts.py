from fractions import Fraction

import numpy as np
import pytest

from fourtle import Triangle, analyze, class_counts, preset, refine
from fourtle.core.counts import compute_counts, counts_at, counts_table, prop10_applies, prop10_counts
from fourtle.core.orbit import compute_orbit

from geometry_reference import exact_points, refine_counts, triple_shape


@pytest.mark.parametrize("name", ["T1", "T2", "T3", "T4", "equilateral", "30-60-90", "needle"])
def test_counts_match_real_refined_meshes_up_to_level_8(name):
    t = preset(name)
    o = compute_orbit(t.squared_edges)
    rows = counts_table(o, 8)
    for m in range(9):
        labels = refine(t, m).labels
        got = np.bincount(labels, minlength=o.K)[: len(rows[m])].tolist()
        assert got == rows[m], (name, m)
        assert sum(rows[m]) == 4**m


def test_counts_match_geometric_subdivision():
    t = Triangle.from_vertices(preset("T4").vertices)
    o = compute_orbit(t.squared_edges)
    for m in range(5):
        geo = refine_counts(exact_points(t.vertices), m)
        ours = counts_at(o, m)
        assert {triple_shape(c.squared_edges): n for c, n in zip(o.classes, ours) if n} == geo


@pytest.mark.parametrize("name", ["T1", "T2", "T3", "T4"])
def test_prop10_agrees_with_recurrence(name):
    o = compute_orbit(preset(name).squared_edges)
    ok, _ = prop10_applies(o)
    assert ok
    rows = counts_table(o, 60)
    for m in range(61):
        full = counts_at(o, m)
        assert prop10_counts(o, m) == full
        assert rows[m] == full[: len(rows[m])]


def test_prop10_not_applicable_is_said():
    for name in ["equilateral", "right-isosceles", "needle"]:
        c = compute_counts(compute_orbit(preset(name).squared_edges), 3)
        assert c.prop10 is None and "eq. (4)" in c.prop10_note


def test_corollary11_limits():
    o = compute_orbit(preset("T1").squared_edges)
    c = counts_at(o, 400)
    frac = [Fraction(x, 4**400) for x in c]
    lim = compute_counts(o, 0).limits
    assert lim[13] == lim[14] == 0.5 and not any(lim[:13])
    assert all(abs(float(f) - l) < 1e-3 for f, l in zip(frac, lim))
    # a right fixed point takes everything
    assert compute_counts(compute_orbit(preset("needle").squared_edges), 0).limits[-1] == 1.0


def test_counts_are_exact_python_ints_at_level_2000():
    c = class_counts(preset("T1"), 2000)
    assert sum(c) == 4**2000 and all(type(x) is int for x in c)
    assert c[0] == 2**2000  # the first class: 2^m C(m, 0)


def test_bad_level_is_refused():
    from fourtle import InvalidInputError

    with pytest.raises(InvalidInputError):
        class_counts(preset("T1"), -1)
    with pytest.raises(InvalidInputError):
        analyze(preset("T1"), 2.5)
