"""The exact triples of a few elements (issue 20 item 1): stepped in Python, the same reduced
triples as :func:`mesh_analysis.element_triples`, whatever the coordinates' scale."""

import numpy as np
import pytest

from fourtle.core import mesh_analysis as MA
from fourtle.core import mesh_fast as F


@pytest.mark.parametrize("scale", [1.0, 2.0**-600, 2.0**500, 1e-7, 3.0])
def test_a_few_elements_give_element_triples_triples_without_it(monkeypatch, scale):
    rng = np.random.default_rng(7)
    pts = np.round(rng.uniform(-1, 1, (40, 2)), rng.integers(1, 12)) * scale + np.array([scale * 5, -scale])
    pts[:5] = np.array([[0, 0], [1, 0], [0, 1], [1, 1], [0.5, 0.5]]) * scale  # (right angles, ties)
    tri = np.array([[0, 1, 2], [1, 3, 2], [0, 1, 4], [4, 1, 3]] + [list(rng.choice(40, 3, replace=False))
                                                                    for _ in range(60)])
    want, degenerate = MA.element_triples(pts, tri)
    keep = [e for e in range(len(tri)) if want[e] is not None]
    assert len(keep) > 50
    el = np.array(keep[::-1][:F._FEW - 3], dtype=np.int64)  # (any order, repeated rows too)
    el = np.r_[el, el[:3]]
    monkeypatch.setattr(MA, "element_triples", None)  # (not called for so few)
    got = F.exact_triples(pts, tri, el)
    assert got == [want[e] for e in el.tolist()]


def test_a_degenerate_one_among_few_is_left_to_element_triples():
    pts = np.array([[0, 0], [1, 0], [2, 0], [0, 1.0]])
    tri = np.array([[0, 1, 3], [0, 1, 2]])
    assert F._few_triples(pts, tri, np.array([0, 1])) is None
    assert F.exact_triples(pts, tri, np.array([0, 1])) == MA.element_triples(pts, tri)[0] == [(2, 1, 1), None]
