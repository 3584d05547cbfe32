"""Library fuzz test: the public API raises only FourtleError subclasses on any input (issue 8).

Inputs mix the values that broke it before (0, -0.0, 1e-320, 5e-324, 1e308, nan, ±inf, huge
integers, bools, strings, None), random floats, and triangles that are collinear, nearly
collinear, duplicated or needles.  For every triangle that is accepted the angles are finite,
positive and sum to π, and the analysis is JSON without NaN or infinities.  pytest turns warnings
into errors, so a numpy RuntimeWarning fails the test too.
"""

import json
import math
import sys

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fourtle import FourtleError, Triangle, analyze, class_counts, refine

SPECIAL = [0, 0.0, -0.0, 1e-320, -1e-320, 5e-324, 1e308, -1e308, 1.7976931348623157e308, math.nan, math.inf,
           -math.inf, 10**400, -10**400, 10**5000, True, False, "x", "1.5", "", None, [], 1, -1, 0.5, 1e-200, 1e200]
SETTINGS = settings(max_examples=150, deadline=None, database=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
MAX_CLASSES = 3000  # long orbits are refused quickly (OrbitTooLongError) instead of analysed for seconds

number = st.one_of(st.sampled_from(SPECIAL), st.floats(allow_nan=True, allow_infinity=True),
                   st.floats(-10, 10), st.integers(-10**6, 10**6))
finite = st.one_of(st.floats(-1e6, 1e6), st.sampled_from([0.0, -0.0, 1e-320, 5e-324, 1e-200, 1e308, -1e308]))
level = st.one_of(st.integers(-3, 6), st.sampled_from([10**30, 10**5000, -10**400, 845, 14, 10_001, 2.5, math.nan,
                                                       None, "3", True, [2]]))


@st.composite
def vertices(draw):
    kind = draw(st.sampled_from(["any", "finite", "collinear", "nearly", "duplicate", "needle"]))
    if kind == "any":
        return draw(st.one_of(st.lists(st.tuples(number, number), min_size=0, max_size=4),
                              st.sampled_from([None, "abc", 5, [(0, 0, 0)] * 3]),
                              st.lists(st.lists(number, min_size=1, max_size=3), min_size=3, max_size=3)))
    p = [(draw(finite), draw(finite)) for _ in range(3)]
    if kind == "collinear":
        (x0, y0), (x1, y1) = p[0], p[1]
        s = draw(st.floats(-3, 3))
        p[2] = (x0 + s * (x1 - x0), y0 + s * (y1 - y0))
    elif kind == "nearly":
        (x0, y0), (x1, y1) = p[0], p[1]
        s, e = draw(st.floats(-3, 3)), draw(st.sampled_from([1e-300, 1e-200, 1e-100, 1e-16, 5e-324]))
        p[2] = (x0 + s * (x1 - x0), y0 + s * (y1 - y0) + e)
    elif kind == "duplicate":
        p[draw(st.integers(0, 2))] = p[draw(st.integers(0, 2))]
    elif kind == "needle":
        p = [(0.0, 0.0), (1.0, 0.0), (draw(st.floats(0, 1)), draw(st.sampled_from([1e-300, 1e-200, 1e-9, 5e-324])))]
    return p


def check_triangle(t):
    angles = t.angles
    assert all(math.isfinite(x) and x > 0 for x in angles), angles
    assert abs(sum(angles) - math.pi) <= 1e-9 * math.pi
    assert all(math.isfinite(v) for p in t.vertices for v in p)


def check_analysis(t, lv):
    try:
        a = analyze(t, lv, max_classes=MAX_CLASSES)
    except FourtleError:
        return
    for c in a.classes[:50]:
        assert all(math.isfinite(x) and x > 0 for x in c.angles)
    old = sys.get_int_max_str_digits()
    sys.set_int_max_str_digits(0)  # as the CLI does: bounds of needles can be huge exact integers
    try:
        json.dumps(a.to_json(), allow_nan=False)
    finally:
        sys.set_int_max_str_digits(old)
    a.strip, a.apexes  # the pictures' geometry: no warning, no error


def only_fourtle_errors(f, *args, **kw):
    try:
        return f(*args, **kw)
    except FourtleError as e:
        assert str(e) and len(str(e)) < 400
        return None


@SETTINGS
@given(vertices(), level)
def test_from_vertices_and_analyze(pts, lv):
    t = only_fourtle_errors(Triangle.from_vertices, pts)
    if t is not None:
        check_triangle(t)
        check_analysis(t, lv)


@SETTINGS
@given(st.lists(number, min_size=0, max_size=4), level)
def test_from_angles_and_class_counts(angles, lv):
    t = only_fourtle_errors(Triangle.from_angles, *angles)
    if t is not None:
        check_triangle(t)
        counts = only_fourtle_errors(class_counts, t, lv, max_classes=MAX_CLASSES)
        if counts is not None:
            assert sum(counts) == 4**lv


@st.composite
def positive_angles(draw):
    kind = draw(st.sampled_from(["any", "near180", "equal"]))
    if kind == "near180":
        e = draw(st.floats(1e-300, 1.0))
        return (180 - 2 * e, e, e) if draw(st.booleans()) else (180 - e - e / 3, e, e / 3)
    pos = st.floats(min_value=5e-324, max_value=1.7e308)
    if kind == "equal":
        x, y = draw(pos), draw(pos)
        return (x, x, y)
    return (draw(pos), draw(pos), draw(pos))


@SETTINGS
@given(positive_angles())
def test_from_angles_positive_inputs_are_accurate_or_refused(angles):
    from fractions import Fraction

    t = only_fourtle_errors(Triangle.from_angles, *angles)
    if t is None:
        return
    check_triangle(t)
    fr = [Fraction(x) for x in angles]
    want = sorted((float(x * 180 / sum(fr)) for x in fr), reverse=True)
    for got, w in zip(t.angles_deg, want):
        assert abs(got - w) <= 1e-9 * w, (angles, t.angles_deg, want)


@SETTINGS
@given(st.lists(st.one_of(number, st.integers(1, 10**30), st.integers(10**300, 10**400)), min_size=3, max_size=3),
       level)
def test_from_squared_edges(edges, lv):
    t = only_fourtle_errors(Triangle.from_squared_edges, *edges)
    if t is not None:
        check_triangle(t)
        check_analysis(t, lv)


@SETTINGS
@given(vertices(), level, st.one_of(st.none(), st.sampled_from([0, 1, 10**6, 1 << 40, -5, 2.5, "x"])))
def test_refine(pts, lv, max_bytes):
    t = only_fourtle_errors(Triangle.from_vertices, pts)
    if t is None:
        return
    if isinstance(lv, int) and not isinstance(lv, bool) and 4 < lv <= 13:
        lv = 4  # keep the test fast: levels 5 … 13 build millions of faces (tested in test_mesh)
    mesh = only_fourtle_errors(refine, t, lv, max_bytes=max_bytes, max_classes=MAX_CLASSES)
    if mesh is not None:
        assert mesh.n_faces == 4**lv and mesh.labels.size == mesh.n_faces
        assert mesh.points.shape[1] == 2 and all(math.isfinite(v) for v in mesh.points.ravel().tolist()[:1000])


@SETTINGS
@given(st.one_of(st.sampled_from(SPECIAL), st.integers()), st.one_of(st.sampled_from(SPECIAL), st.integers(-5, 10**7)))
def test_non_triangles_and_max_classes(thing, max_classes):
    # a non-Triangle argument and any max_classes value are clear errors
    t = Triangle.from_vertices([(0, 0), (1, 0), (0.3, 0.1)])
    only_fourtle_errors(analyze, thing, 2)
    only_fourtle_errors(class_counts, thing, 2)
    only_fourtle_errors(analyze, t, 2, max_classes=max_classes if max_classes != 10**7 else 10**7)
