"""The worst smallest angle of a level (issue 20 item 1): at level 0 and from the last record's
level on, the one :meth:`MeshReport._fixed` found (no second search of the classes), the same as
a search of the level's active records."""

import numpy as np
import pytest

from fourtle.core import mesh_analysis as MA
from fourtle.io.mesh_read import from_arrays


def _mesh():
    import triangle

    t = triangle.triangulate({"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])}, "qa0.01")
    return from_arrays(t["vertices"], t["triangles"])


@pytest.mark.parametrize("analyze", [MA.analyze_mesh, MA.analyze_mesh_exact])
def test_the_worst_of_level_0_and_of_late_levels_is_found_once(analyze, monkeypatch):
    r = analyze(_mesh())
    t = r._t
    top = int(t.rec_j.max())
    assert top >= 1
    want = {}
    for m in (0, 1, top - 1, top, top + 3, 40):
        act = r._active_records(m)
        k, a = t.argmin_alpha(act)
        want[m] = (a, k, int(t.j[act[k]]))
    calls = []
    real = type(t).argmin_alpha
    monkeypatch.setattr(type(t), "argmin_alpha", lambda self, idx: calls.append(len(idx)) or real(self, idx))
    for m, w in want.items():
        calls.clear()
        st = r.stats_at(m)
        assert (st.smallest_angle_deg["level_m"], st.worst_where["level_m"]) == (w[0], r._where(w[1], w[2]))
        assert len(calls) == (1 if 0 < m < top else 0)
    assert r.stats_at(0).smallest_angle_deg["level_m"] == r.smallest_angle_deg["level_0"]
    assert r.stats_at(40).worst_where["level_m"] == r.worst_where["limit"]
