import math

import numpy as np
import pytest

from fourtle import analyze, preset
from fourtle.core.shape_space import EQUILATERAL, apex_points, boundary_curves, in_region


def area(v):
    (x0, y0), (x1, y1), (x2, y2) = v
    return 0.5 * abs((x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0))


def test_strip_of_T1_has_15_triangles_of_equal_area_and_base_between_parallel_lines():
    a = analyze(preset("T1"), 0)
    s = a.strip
    assert len(s.triangles) == 15 == a.K
    g0, b0, a0 = a.classes[0].angles
    areas = [area(t.vertices) for t in s.triangles]
    assert np.allclose(areas, areas[0], rtol=1e-9)
    assert areas[0] == pytest.approx(0.5 * math.sin(b0) * math.sin(a0) / math.sin(g0))
    run = s.runs[0]
    assert len(s.runs) == 1 and (run.first, run.last) == (0, 14)
    assert run.base == pytest.approx(math.sin(a0) / math.sin(g0))
    assert run.height == pytest.approx(math.sin(b0))
    assert run.projection == pytest.approx(math.cos(b0))
    assert run.phi == pytest.approx(math.cos(b0) * math.sin(g0) / math.sin(a0))
    o, d, nrm = (np.array(x) for x in (run.origin, run.direction, run.normal))
    for t in s.triangles:
        P, Q, X = (np.array(v) for v in t.vertices)
        assert math.dist(Q, X) == pytest.approx(run.base)  # the shortest edge is the base
        heights = sorted(np.dot(np.array(t.vertices) - o, nrm))
        # two vertices on one line, one on the other: r (height 0) and s (height sin b0)
        assert heights[0] == pytest.approx(0, abs=1e-9) and heights[2] == pytest.approx(run.height)
    # consecutive triangles share the edge P X
    for prev, nxt in zip(s.triangles, s.triangles[1:]):
        assert len({prev.vertices[0], prev.vertices[2]} & set(nxt.vertices)) == 2
    assert [t.obtuse for t in s.triangles] == [c.obtuse for c in a.classes]


def test_strip_turns_into_a_new_run_for_T2():
    a = analyze(preset("T2"), 0)
    runs = a.strip.runs
    assert len(runs) >= 2
    assert runs[1].first == runs[0].last  # the turning triangle starts the next run
    assert runs[0].phi == pytest.approx(a.bounds["lower_bound"].value, abs=1)


def test_T1_apexes_lie_in_the_normalized_region():
    a = analyze(preset("T1"), 0)
    z = apex_points(a.orbit)
    assert z.shape == (15, 2)
    assert in_region(z[:, 0], z[:, 1]).all()
    inside = (z[:, 0] - 0.5) ** 2 + z[:, 1] ** 2 < 0.25
    assert inside.tolist() == [c.obtuse for c in a.classes]


def test_equilateral_apex_and_boundary_curves():
    z = apex_points(analyze(preset("equilateral"), 0).orbit)
    assert z[0] == pytest.approx(EQUILATERAL)
    curves = boundary_curves(50)
    arc = curves["outer_arc"]
    assert np.allclose(np.hypot(arc[:, 0] - 1, arc[:, 1]), 1)
    assert np.allclose(arc[-1], EQUILATERAL)
    rc = curves["right_circle"]
    assert np.allclose(np.hypot(rc[:, 0] - 0.5, rc[:, 1]), 0.5)
