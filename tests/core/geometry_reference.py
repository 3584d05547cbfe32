"""An independent reference: 4T-LE subdivision of actual triangles with exact rational vertices.

Nothing here uses fourtle's class map ``f``; it cuts triangles the way Fig. 1(b) of the paper
draws them and compares shapes by their normalized squared edges.
"""

from __future__ import annotations

from fractions import Fraction

Point = tuple[Fraction, Fraction]


def sq(p: Point, q: Point) -> Fraction:
    return (p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2


def mid(p: Point, q: Point) -> Point:
    return ((p[0] + q[0]) / 2, (p[1] + q[1]) / 2)


def shape(tri) -> tuple[Fraction, Fraction]:
    """Similarity invariant: the two smaller squared edges divided by the largest."""
    e = sorted((sq(tri[0], tri[1]), sq(tri[1], tri[2]), sq(tri[0], tri[2])), reverse=True)
    return (e[1] / e[0], e[2] / e[0])


def split(tri):
    """The four children of the 4T-LE partition of ``tri`` (longest edge by exact comparison)."""
    a, b, c = tri
    edges = [(sq(a, b), (a, b, c)), (sq(b, c), (b, c, a)), (sq(a, c), (a, c, b))]
    _, (p, q, x) = max(edges, key=lambda e: e[0])
    m, n1, n2 = mid(p, q), mid(p, x), mid(q, x)
    return [(p, m, n1), (m, q, n2), (m, x, n1), (m, x, n2)]


def classes_by_subdivision(tri, max_depth: int = 200):
    """Shapes in order of first appearance when subdividing, one representative per shape."""
    order = [shape(tri)]
    frontier = [tri]
    for _ in range(max_depth):
        new = []
        for t in frontier:
            for ch in split(t):
                s = shape(ch)
                if s not in order:
                    order.append(s)
                    new.append(ch)
        if not new:
            return order
        frontier = new
    raise AssertionError("subdivision did not close")


def refine_counts(tri, level: int) -> dict[tuple[Fraction, Fraction], int]:
    """Number of triangles of each shape after ``level`` uniform subdivisions."""
    tris = [tri]
    for _ in range(level):
        tris = [ch for t in tris for ch in split(t)]
    out: dict = {}
    for t in tris:
        s = shape(t)
        out[s] = out.get(s, 0) + 1
    return out


def exact_points(vertices) -> tuple[Point, Point, Point]:
    return tuple((Fraction(x), Fraction(y)) for x, y in vertices)  # type: ignore[return-value]


def triple_shape(t) -> tuple[Fraction, Fraction]:
    a, b, c = t
    return (Fraction(b, a), Fraction(c, a))
