"""A mesh report is freed as soon as nothing holds it (issue 20 item 1): no reference cycle keeps
its arrays (hundreds of MB at 1 M elements) until the garbage collector runs, so a second report
in the same process reuses the first one's memory instead of faulting in fresh pages."""

import gc
import weakref

import numpy as np
import pytest

from fourtle.core import mesh_analysis as MA
from fourtle.io.mesh_read import from_arrays


def _mesh():
    pts = np.array([[0, 0], [1, 0], [0, 1], [1, 1.0], [2.1, 0.3]])
    return from_arrays(pts, np.array([[0, 1, 2], [1, 3, 2], [1, 4, 3]]))


@pytest.mark.parametrize("analyze", [MA.analyze_mesh, MA.analyze_mesh_exact])
def test_a_report_is_freed_without_the_garbage_collector(analyze):
    was = gc.isenabled()
    gc.disable()
    try:
        mesh = _mesh()
        r = analyze(mesh)
        text = r.to_json()
        assert r.orbits[0] is r.orbits[0]  # (the items are kept by the report, whichever list reads them)
        assert r.shape_info[1] is r.shape_info[1]
        assert len(r.orbits) == len(r.shape_info) == len(r.shapes)
        refs = [weakref.ref(x) for x in (r, r._t, mesh)]
        del r, mesh
        assert [x() for x in refs] == [None, None, None]
    finally:
        if was:
            gc.enable()
    assert analyze(_mesh()).to_json() == text
