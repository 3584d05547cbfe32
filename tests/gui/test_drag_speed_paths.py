"""What the window does to keep a drag fast, checked as behaviour (speed itself is measured in
benchmarks/bench_gui.py, never asserted here): the tables that wait for the pointer to rest say
they are stale and catch up when it rests and when the drag ends; the views that keep their
range during a drag (framed with room to move) are fitted exactly again when it ends."""

from __future__ import annotations

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle.gui import style
from fourtle.gui.document import Document
from fourtle.gui.items import LIVE_ROOM
from fourtle.gui.views.bounds_panel import BoundsPanel

L = QtCore.Qt.MouseButton.LeftButton
MOVE, PRESS, RELEASE = (QtCore.QEvent.Type.MouseMove, QtCore.QEvent.Type.MouseButtonPress,
                        QtCore.QEvent.Type.MouseButtonRelease)


def mouse(widget, kind, pos, buttons):
    p = QtCore.QPointF(pos)
    g = QtCore.QPointF(widget.mapToGlobal(pos))
    button = L if kind != MOVE else QtCore.Qt.MouseButton.NoButton
    ev = QtGui.QMouseEvent(kind, p, p, g, button, buttons, QtCore.Qt.KeyboardModifier.NoModifier)
    QtWidgets.QApplication.sendEvent(widget, ev)


class Drag:
    """A mouse drag of vertex ``k`` in the vertex editor, one real event at a time."""

    def __init__(self, editor, k: int):
        self.ed, self.vp = editor, editor.plot.viewport()
        x, y = editor.doc.triangle.vertices[k]
        start = self.pixel(x, y)
        mouse(self.vp, PRESS, start, L)
        for d in (2, 4, 8):  # pyqtgraph starts a drag after a few pixels
            mouse(self.vp, MOVE, start + QtCore.QPoint(d, 0), L)
        self.last = start + QtCore.QPoint(8, 0)

    def pixel(self, x, y) -> QtCore.QPoint:
        return self.ed.plot.mapFromScene(self.ed.vb.mapViewToScene(QtCore.QPointF(x, y)))

    def to(self, x, y) -> None:
        self.last = self.pixel(x, y)
        mouse(self.vp, MOVE, self.last, L)

    def release(self) -> None:
        mouse(self.vp, RELEASE, self.last, QtCore.Qt.MouseButton.NoButton)


def cells(table) -> list[list[str]]:
    return [[table.item(r, c).text() for c in range(table.columnCount())] for r in range(table.rowCount())]


def fresh_bounds(qtbot, doc) -> list[list[str]]:
    """The bounds table of a panel that drew the document's triangle outside any drag."""
    panel = BoundsPanel(Document(doc.triangle, level=doc.level))
    qtbot.addWidget(panel)
    return cells(panel.table)


def counts_cells(model) -> list[list]:
    return [[model.data(model.index(r, c)) for c in range(model.columnCount())] for r in range(model.rowCount())]


def test_bounds_table_is_marked_stale_in_a_drag_and_catches_up_when_the_pointer_rests(qtbot, window):
    doc, bp = window.doc, window.bounds_panel
    before = cells(bp.table)
    assert not bp.table_stale and not bp.stale_badge.isVisible() and bp.table.isEnabled()
    x, y = doc.triangle.vertices[2]
    d = Drag(window.editor, 2)
    d.to(x + 0.05, y + 0.3)
    assert doc.dragging and doc.analysis.K != 4
    # the header follows the drag; the table still shows the triangle the drag started from and says so
    assert f"K = {doc.analysis.K}" in bp.header.text()
    assert bp.table_stale and bp.stale_badge.isVisible() and not bp.table.isEnabled()
    assert "stale while dragging" in bp.stale_badge.text()
    assert cells(bp.table) == before != fresh_bounds(qtbot, doc)
    # the badge lies inside the table's viewport (above its scroll bar), all of it
    vp = bp.table.viewport().geometry()
    assert vp.contains(bp.stale_badge.geometry())
    # the pointer rests: the table is brought up to date while the drag goes on
    qtbot.waitUntil(lambda: not bp.table_stale, timeout=3000)
    assert doc.dragging and not bp.stale_badge.isVisible() and bp.table.isEnabled()
    assert cells(bp.table) == fresh_bounds(qtbot, doc)
    # the next move makes it stale again; the end of the drag brings it up to date
    rested = cells(bp.table)
    d.to(0.5, 0.6)
    assert bp.table_stale and cells(bp.table) == rested
    d.release()
    assert not doc.dragging and not bp.table_stale and not bp.stale_badge.isVisible()
    assert cells(bp.table) == fresh_bounds(qtbot, doc) != rested


def test_counts_are_marked_stale_when_a_drag_changes_them_and_rebuilt_at_rest(qtbot, window):
    doc, cp = window.doc, window.counts_panel
    before = counts_cells(cp.model)
    assert doc.analysis.K == 4 and cp.model.n_classes == 4 and not cp.pending
    d = Drag(window.editor, 2)
    d.to(0.5, 0.6)  # an acute shape: K = 2, other counts
    assert doc.dragging and doc.analysis.K == 2
    assert cp.pending and cp.stale_badge.isVisible() and not cp.table.isEnabled()
    assert "stale while dragging" in cp.note.text()
    assert counts_cells(cp.model) == before and cp.model.n_classes == 4  # the earlier counts, greyed
    qtbot.waitUntil(lambda: not cp.pending, timeout=3000)
    assert doc.dragging and not cp.stale_badge.isVisible() and cp.table.isEnabled()
    assert "stale" not in cp.note.text()
    a = doc.analysis
    assert cp.model.n_classes == 2
    lv = a.counts.levels
    assert [[cp.model.data(cp.model.index(m, j)) for j in range(2)] for m in range(a.level + 1)] == \
        [[str(lv[m][j]) if j < len(lv[m]) else "" for j in range(2)] for m in range(a.level + 1)]
    for j, curve in enumerate(cp._curves[:2]):
        assert list(curve.getData()[1]) == [lv[m][j] / 4**m if j < len(lv[m]) else 0.0 for m in range(a.level + 1)]
    # back to a shape with the counts shown: nothing to wait for, nothing stale
    d.to(0.5, 0.61)
    assert not cp.pending
    d.release()
    assert not cp.pending and cp.table.isEnabled()


def _inside(rng, lo, hi) -> bool:
    (x0, x1), (y0, y1) = rng
    return x0 <= lo[0] and hi[0] <= x1 and y0 <= lo[1] and hi[1] <= y1


def test_views_keep_their_range_during_a_drag_and_are_fitted_exactly_after_it(qtbot, window):
    doc, sv, ev, mv = window.doc, window.strip_view, window.evolution_view, window.mesh_view
    x, y = doc.triangle.vertices[2]
    d = Drag(window.editor, 2)
    d.to(x + 0.2, y + 0.4)  # far: the strip leaves its view and is framed again, with room
    assert doc.dragging
    framed = sv.vb.viewRange()
    v = sv._verts.reshape(-1, 2)
    lo, hi = v.min(0), v.max(0)
    assert _inside(framed, lo, hi)
    # the picture fills about 1 / LIVE_ROOM of the view in its tighter direction, not all of it
    fill = max((hi[0] - lo[0]) / np.ptp(framed[0]), (hi[1] - lo[1]) / np.ptp(framed[1]))
    assert 0.5 < fill < 1 / LIVE_ROOM + 0.02
    # small moves keep the range (no re-zoom, no axis re-layout) while the picture stays inside it
    for s in (0.002, 0.004, 0.006):
        d.to(x + 0.2 + s, y + 0.4 + s)
        v = sv._verts.reshape(-1, 2)
        assert _inside(sv.vb.viewRange(), v.min(0), v.max(0))
        assert sv.vb.viewRange() == framed
    during = {"strip": sv.vb.viewRange(), "evolution": ev.vb.viewRange(), "mesh": mv.vb.viewRange()}
    d.release()
    assert not doc.dragging
    after = {"strip": sv.vb.viewRange(), "evolution": ev.vb.viewRange(), "mesh": mv.vb.viewRange()}
    assert after["strip"] != during["strip"]  # the room of the drag is gone ...
    # ... and each view is fitted as outside a drag: fitting again changes nothing
    sv._on_changed(doc.analysis)
    ev._frame()
    mv._frame(doc.analysis, draw=False)
    for name, vb in (("strip", sv.vb), ("evolution", ev.vb), ("mesh", mv.vb)):
        assert np.allclose(vb.viewRange(), after[name], rtol=1e-9, atol=0), name
    v = sv._verts.reshape(-1, 2)
    lo, hi = v.min(0), v.max(0)
    pad = 0.05 * max(hi - lo)
    (x0, x1), (y0, y1) = after["strip"]
    # exact: the picture and its 5% pad touch the view in one direction (the other follows the aspect)
    assert min(abs(x0 - (lo[0] - pad)) + abs(x1 - (hi[0] + pad)),
               abs(y0 - (lo[1] - pad)) + abs(y1 - (hi[1] + pad))) < 1e-6 * max(hi - lo)


def test_shape_editor_brings_the_shape_back_in_sight_after_a_vertex_drag(qtbot, window):
    doc, se = window.doc, window.shape_editor
    assert se._visible(se._pts[0])
    d = Drag(window.editor, 2)
    for s in np.linspace(0.1, 1, 5):
        x, y = doc.triangle.vertices[2]
        d.to(x + (0.5 - x) * s, y + (0.6 - y) * s)
    d.release()
    assert not doc.dragging and doc.analysis.K == 2
    assert se._visible(se._pts[0]), "the current shape is drawn where the shape editor shows it"


def sequence_rows(model) -> list[list]:
    return [[model.data(model.index(r, c)) for c in range(model.columnCount())] for r in range(model.rowCount())]


def test_table2_in_front_is_stale_in_a_drag_and_follows_when_the_pointer_rests(qtbot, window):
    doc, sp = window.doc, window.sequence_panel
    window.docks["sequence"].raise_()
    qtbot.waitUntil(lambda: not sp.visibleRegion().isEmpty(), timeout=3000)
    before = sequence_rows(sp.model)
    assert len(before) == doc.analysis.K == 4 and not sp.table_stale
    d = Drag(window.editor, 2)
    d.to(0.5, 0.6)  # acute: K = 2
    assert doc.dragging and doc.analysis.K == 2
    assert "2 dissimilar triangles" in sp.header.text()  # the header follows the drag ...
    assert sp.table_stale and all(b.isVisible() for b in sp.stale_badges) and not sp.table.isEnabled()
    assert sequence_rows(sp.model) == before and len(sp.curves["γ"].xData) == 4  # ... the rows wait
    qtbot.waitUntil(lambda: not sp.table_stale, timeout=3000)
    a = doc.analysis
    assert doc.dragging and sp.table.isEnabled() and not any(b.isVisible() for b in sp.stale_badges)
    assert sp.model.rowCount() == 2 and list(sp.curves["γ"].yData) == [c.angles_deg[0] for c in a.classes]
    d.to(0.5, 0.62)
    assert sp.table_stale
    d.release()
    assert not sp.table_stale and sp.table.isEnabled()
    assert list(sp.curves["γ"].yData) == [c.angles_deg[0] for c in doc.analysis.classes]


def legend_texts(mv) -> list[str]:
    return [mv.legend.item(i).text() for i in range(mv.legend.count())]


def test_mesh_legend_waits_for_the_pointer_to_rest_marked_stale(qtbot, window):
    doc, mv = window.doc, window.mesh_view
    before = legend_texts(mv)
    assert not mv.legend_deferral.stale and not mv.legend_badge.isVisible()
    d = Drag(window.editor, 2)
    d.to(0.5, 0.6)  # an acute shape: other angles, K = 2
    assert doc.dragging and doc.analysis.K == 2
    assert mv.legend_deferral.stale and mv.legend_badge.isVisible()
    assert legend_texts(mv) == before  # the earlier angles, said to be stale
    qtbot.waitUntil(lambda: not mv.legend_deferral.stale, timeout=3000)
    a = doc.analysis
    want = [f"{style.class_name(j)}  " + " ".join(f"{x:.1f}°" for x in a.classes[j].angles_deg)
            for j in range(min(a.level + 1, a.K))]
    assert doc.dragging and legend_texts(mv) == want != before and not mv.legend_badge.isVisible()
    d.to(0.45, 0.62)
    assert mv.legend_deferral.stale
    d.release()
    a = doc.analysis
    assert not mv.legend_deferral.stale and not mv.legend_badge.isVisible()
    assert legend_texts(mv) == [f"{style.class_name(j)}  " + " ".join(f"{x:.1f}°" for x in a.classes[j].angles_deg)
                                for j in range(min(a.level + 1, a.K))]


def test_counts_stay_marked_stale_when_a_drag_comes_back_to_them_until_the_pointer_rests(qtbot, window):
    # greying and un-greying the table as K flickers repainted the whole window on each change
    doc, cp = window.doc, window.counts_panel
    before = counts_cells(cp.model)
    x0, y0 = doc.triangle.vertices[2]
    d = Drag(window.editor, 2)
    d.to(0.5, 0.6)  # K = 2: the counts shown are K = 4's
    assert cp.pending and not cp.table.isEnabled()
    d.to(x0, y0)  # the shape the counts were made for
    assert doc.analysis.K == 4 and counts_cells(cp.model) == before
    assert cp.pending and cp.stale_badge.isVisible() and not cp.table.isEnabled()  # still marked
    qtbot.waitUntil(lambda: not cp.pending, timeout=3000)
    assert doc.dragging and cp.table.isEnabled() and not cp.stale_badge.isVisible()
    assert counts_cells(cp.model) == before
    d.release()
    assert not cp.pending and cp.table.isEnabled()


def test_claims_are_not_evaluated_during_a_drag_and_the_header_says_when_they_are(qtbot, window):
    doc, bp = window.doc, window.bounds_panel

    def verdict(text):
        return any(v in text for v in ("claim fails", "claims fail", "every claim whose hypothesis holds, holds"))

    assert verdict(bp.header.text())
    d = Drag(window.editor, 2)
    d.to(0.5, 0.6)
    d.to(0.2, 0.3)  # an obtuse shape
    a = doc.analysis
    assert doc.dragging and bp.table_stale and not a.bounds_evaluated  # nothing asked for them
    assert "claims checked when the pointer rests" in bp.header.text()
    assert f"K = {a.K}</b>" in bp.header.text()  # the rest of the header is live
    qtbot.waitUntil(lambda: not bp.table_stale, timeout=3000)
    assert a.bounds_evaluated and "claims checked" not in bp.header.text() and verdict(bp.header.text())
    d.release()
    assert cells(bp.table) == fresh_bounds(qtbot, doc)
