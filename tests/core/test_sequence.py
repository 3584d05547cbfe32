"""Table 2 as data (core.sequence): rows, φ, runs, the printed values kept beside."""

import math

import pytest

from fourtle import Triangle, analyze, preset
from fourtle.core.sequence import angle_decimals, phi, printed_deviation, printed_table2, run_indices, sequence_rows
from fourtle.core.strip import strip_construction

from test_paper_tables import TABLE2


@pytest.mark.parametrize("name", ["T1", "T2", "T3", "T4"])
def test_printed_rows_are_the_papers(name):
    # the shipped data file and the test's own transcription of Table 2 agree row by row
    assert printed_table2(name) == tuple(TABLE2[name])
    assert printed_table2(name.lower()) == printed_table2(name)


def test_no_printed_rows_for_other_triangles():
    assert printed_table2("equilateral") is None
    assert printed_table2(None) is None


@pytest.mark.parametrize("name", ["T1", "T2", "T3", "T4"])
def test_rows_follow_the_orbit(name):
    a = analyze(preset(name), 0)
    rows = sequence_rows(a.orbit)
    assert [r.n for r in rows] == list(range(a.K))
    for r, c in zip(rows, a.classes):
        g, b, al = (math.radians(x) for x in r.angles_deg)
        # φ as the paper defines it, from the angles, against the exact rational
        assert float(r.phi) == pytest.approx(math.cos(b) * math.sin(g) / math.sin(al), rel=1e-9)
        assert r.kind == ("obtuse" if c.obtuse else "right" if c.right else "acute")
        assert r.in_cycle == (r.n >= a.cycle_start)
    # the first non-obtuse row is N
    assert next(r.n for r in rows if r.kind != "obtuse") == a.first_nonobtuse


def test_t1_rows_against_the_printed_table():
    rows = sequence_rows(analyze(preset("T1"), 0).orbit)
    dev = printed_deviation(rows, printed_table2("T1"))
    assert len(dev) == 15 and all(d is not None for d in dev)
    assert max(dev) < 0.02  # the printed input's rounding, amplified (test_paper_tables)
    assert rows[13].kind == "obtuse" and rows[14].kind == "acute"  # t13: γ = 90.266°


@pytest.mark.parametrize("name", ["T1", "T2", "needle"])
def test_runs_are_the_strip_constructions(name):
    a = analyze(preset(name), 0)
    strip = strip_construction(a.orbit)
    assert run_indices(a.orbit.triples)[: len(strip.triangles)] == [t.run for t in strip.triangles]


def test_phi_is_exact():
    # right isosceles: a = 2, b = c = 1 -> φ = (2 + 1 - 1)/2 = 1
    assert phi((2, 1, 1)) == 1
    assert phi((4, 3, 1)) == 1  # 30-60-90: cos 60° sin 90° / sin 30° = 1


def test_decimals_adapt_to_close_classes():
    # γ0 a hair above 90°: t0 (obtuse) and t1 (acute) agree to 5 decimals
    rows = sequence_rows(analyze(Triangle.from_vertices([(0, 0), (1, 0), (0.3, 0.45825756)]), 0).orbit)
    d = angle_decimals(rows)
    assert d == 6
    assert len({tuple(f"{x:.{d}f}" for x in r.angles_deg) for r in rows}) == 2
    assert len({tuple(f"{x:.{d - 1}f}" for x in r.angles_deg) for r in rows}) == 1


def test_decimals_keep_distinct_classes_apart():
    # a needle's late classes agree to many decimals; the chosen decimals print them apart
    t = Triangle.from_vertices([(0, 0), (1, 0), (0.001, 0.001)])
    rows = sequence_rows(analyze(t, 0).orbit)
    d = angle_decimals(rows)
    texts = {tuple(f"{x:.{d}f}" for x in r.angles_deg) for r in rows}
    assert len(texts) == len({r.angles_deg for r in rows})
    # t499 (acute) and t500 (obtuse) have the same float angles: only the exact kind separates them
    assert rows[499].angles_deg[0] == rows[500].angles_deg[0] == 90.0
    assert {rows[499].kind, rows[500].kind} == {"acute", "obtuse"}
