"""Large K in the window: a drag through a needle with K ≥ 1 000 updates every view, the views that
draw a sample during the drag say so and draw everything after it, the class cap speaks to a GUI
user, and the strip and evolution labels never overlap.  (Speed is measured in
benchmarks/bench_gui.py, never asserted here.)"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle import Triangle, preset
from fourtle.gui import document as document_mod
from fourtle.gui import style
from fourtle.gui.document import SHAPE, Document, cap_message
from fourtle.gui.views import evolution_view, sequence_panel, shape_editor, strip_view
from fourtle.gui.views.evolution_view import EvolutionView
from fourtle.gui.views.strip_view import StripView

L = QtCore.Qt.MouseButton.LeftButton
NO = QtCore.Qt.KeyboardModifier.NoModifier
NEEDLE_1500 = (1 / 3000, 1 / 3000)  # the shape (0, 0), (1, 0), z with K ≈ 1 500


def mouse(widget, kind, pos, buttons):
    p = QtCore.QPointF(pos)
    g = QtCore.QPointF(widget.mapToGlobal(pos))
    button = L if kind != QtCore.QEvent.Type.MouseMove else QtCore.Qt.MouseButton.NoButton
    QtWidgets.QApplication.sendEvent(widget, QtGui.QMouseEvent(kind, p, p, g, button, buttons, NO))


def plain(caption) -> str:
    d = QtGui.QTextDocument()
    d.setHtml(caption.text())
    return " ".join(d.toPlainText().split())


def handle_pixel(ed) -> QtCore.QPoint:
    x, v = ed.handle_pos()
    return ed.plot.mapFromScene(ed.vb.mapViewToScene(QtCore.QPointF(x, v)))


def degraded_texts(win):
    return {"strip": plain(win.strip_view.caption), "evolution": plain(win.evolution_view.caption),
            "shape": plain(win.shape_editor.caption), "sequence": plain(win.sequence_panel.header)}


def test_a_mouse_drag_through_a_needle_updates_every_view_and_says_what_it_samples(qtbot, window):
    doc, ed = window.doc, window.shape_editor
    window.docks["sequence"].raise_()  # its tab in front: a tab behind another is drawn when shown
    doc.set_shape(NEEDLE_1500)
    ed.fit()
    qtbot.wait(1)
    K0 = doc.analysis.K
    assert K0 >= 1000
    vp = ed.plot.viewport()
    start = handle_pixel(ed)
    rest = rest_timers(window)
    assert window.sequence_panel.deferral._timer in rest
    for t in rest:  # the pointer rests when the test says so, not when the machine is slow
        t.setInterval(24 * 3600 * 1000)
    mouse(vp, QtCore.QEvent.Type.MouseButtonPress, start, L)
    for d in (2, 4, 8):  # pyqtgraph starts a drag after a few pixels
        mouse(vp, QtCore.QEvent.Type.MouseMove, start + QtCore.QPoint(d, 0), L)
    seen_K = set()
    for d in (12, 18, 24, 30):
        mouse(vp, QtCore.QEvent.Type.MouseMove, start + QtCore.QPoint(d, -d // 2), L)
        qtbot.wait(1)
        a = doc.analysis
        seen_K.add(a.K)
        assert doc.dragging and a.K >= 1000
        # every view draws the current analysis ...
        texts = degraded_texts(window)
        assert f"K = {a.K}" in texts["strip"] and f"K = {a.K}" in texts["shape"]
        assert f"t{a.K - 1}" in texts["evolution"] and f"{a.K} dissimilar" in texts["sequence"]
        assert win_counts_K(window) == a.K and window.editor.doc.analysis is a
        # ... and the ones that draw a sample of it say so
        assert f"first {strip_view.DRAG_TRIANGLES} of K = {a.K}, outlined, while dragging" in texts["strip"]
        assert len(window.strip_view._verts) == strip_view.DRAG_TRIANGLES
        assert window.strip_view._obtuse_item.brush().style() == QtCore.Qt.BrushStyle.NoBrush  # outlined
        # φ₀ ≈ K ticks on cos β₀: one in k during the drag, and the caption says which k
        sv = window.strip_view
        n_ticks = sum(len(it.xData) // 2 for it in sv._ticks._items if it.isVisible())
        phi0 = sv._strip.runs[0].phi
        assert n_ticks <= len(sv._strip.runs) * (strip_view.DRAG_TICKS + 2) < phi0
        assert f"1 tick in {sv._tick_step}" in texts["strip"] and sv._tick_step > 1
        assert "While dragging" in texts["evolution"] and "While dragging" in texts["shape"]
        # Table 2 (its rows are exact angles) waits for the pointer to rest, and says it is stale
        sp = window.sequence_panel
        assert sp.table_stale and all(b.isVisible() for b in sp.stale_badges)
        assert "stale while dragging" in sp.stale_badges[0].text()
        assert sp.model.rowCount() == K0 and len(sp.curves["γ"].xData) == K0  # the shape the drag left
        n_evo = len(window.evolution_view.points.data)
        assert 0 < n_evo <= evolution_view.DRAG_POINTS + 1 < a.K
        assert 0 < len(ed.points.data) <= shape_editor.DRAG_POINTS + 1
        # the drawn points are the current classes where they are now (moved in place when the
        # sample is unchanged), in their class colours, one brush object per colour
        ev = window.evolution_view
        idx = ev.points.data["data"].astype(int)
        assert np.allclose(np.c_[ev.points.data["x"], ev.points.data["y"]], a.apexes_at(idx), rtol=0, atol=1e-12)
        sidx = ed.points.data["data"].astype(int)
        assert np.allclose(np.c_[ed.points.data["x"], ed.points.data["y"]], a.log_apexes_at(sidx), rtol=0, atol=1e-12)
        for item, ids in ((ev.points, idx), (ed.points, sidx)):
            brushes = list(item.data["brush"])
            assert [b.color().rgba() for b in brushes] == [style.class_color(j).rgba() for j in ids.tolist()]
            assert len({id(b) for b in brushes}) == len({b.color().rgba() for b in brushes})
    assert len(seen_K | {K0}) > 1  # the drag went through shapes of different K
    # the pointer rests: Table 2 catches up while the drag goes on, its chart a sample (it says so)
    assert sp.deferral._timer.isActive() and sp.table_stale  # armed by the last move, not fired
    for t in rest:
        t.setInterval(0)
        if t.isActive():
            t.start()
    qtbot.waitUntil(lambda: not sp.table_stale)
    a = doc.analysis
    assert doc.dragging and not any(b.isVisible() for b in sp.stale_badges)
    assert sp.model.rowCount() == a.K  # the table has every row, lazily
    assert len(sp.curves["γ"].xData) <= sequence_panel.DRAG_POINTS + 1
    assert "While dragging" in plain(sp.header)
    end = start + QtCore.QPoint(30, -15)
    mouse(vp, QtCore.QEvent.Type.MouseButtonRelease, end, QtCore.Qt.MouseButton.NoButton)
    qtbot.wait(1)
    a = doc.analysis
    assert not doc.dragging and doc.undo_stack.count() >= 1
    texts = degraded_texts(window)
    assert all("dragging" not in t for t in texts.values()), texts
    assert window.strip_view._obtuse_item.brush().style() == QtCore.Qt.BrushStyle.SolidPattern  # filled again
    assert len(window.strip_view._verts) == min(a.K, 2000)
    n_ticks = sum(len(it.xData) // 2 for it in window.strip_view._ticks._items if it.isVisible())
    # every tick again, but 1 in k where they would be closer than MIN_TICK_PX (not the drag's sample)
    px = window.strip_view.vb.viewPixelSize()[0]
    want = 0
    for run in (t[3] for t in window.strip_view._runs):
        step = strip_view.round_step(strip_view.MIN_TICK_PX * px / run.base) if run.base > 0 else 1
        want += len(range(0, int(np.floor(run.phi + 1e-12)) + 1, step)) + 1  # and the end
    assert n_ticks == want
    assert len(window.evolution_view.points.data) == a.K and len(ed.points.data) == a.K
    assert len(window.sequence_panel.curves["γ"].xData) == a.K
    # the counts plot (its curves set only where they changed during the drag) draws this analysis
    cp = window.counts_panel
    assert not cp.pending
    for j, curve in enumerate(cp._curves[: min(a.level + 1, a.K)]):
        want = [a.counts.levels[k][j] / 4**k if j < len(a.counts.levels[k]) else 0.0 for k in range(a.level + 1)]
        assert list(curve.getData()[1]) == want
        assert curve.opts["pen"].color().rgba() == style.class_color(j, a.K).rgba()
        assert curve.opts["symbolBrush"].color().rgba() == style.class_color(j, a.K).rgba()


def rest_timers(win) -> list:
    """The timers of the window's drag deferrals: each fires once the pointer has rested."""
    from fourtle.gui.items import DragDeferral

    return [d._timer for d in win.findChildren(DragDeferral)]


def win_counts_K(win) -> int:
    """K as the bounds panel's document reports it (the panel draws doc.analysis)."""
    return win.bounds_panel.doc.analysis.K


def test_past_the_class_cap_the_window_says_what_to_do(qtbot, monkeypatch):
    monkeypatch.setattr(document_mod, "MAX_CLASSES", 2_000)  # a cap reached in milliseconds
    msg = cap_message()
    assert "more than 2 000 dissimilar classes" in msg and "drag the apex" in msg
    assert "fourtle analyze" in msg and "max_classes" not in msg and "cap" not in msg.lower()
    doc = Document(preset("T1"), level=4, throttle_ms=0)
    ed = shape_editor.ShapeEditor(doc)
    qtbot.addWidget(ed)
    ed.resize(700, 500)
    ed.show()
    messages = []
    doc.message.connect(messages.append)
    before = doc.triangle
    doc.set_shape((1 / 6000, 1 / 6000))  # K ≈ 3 000
    assert messages == [msg] and doc.triangle == before and doc.undo_stack.count() == 0
    # dragged there: the preview says it, the editor shows it, the last valid shape stays
    doc.begin_drag(SHAPE)
    doc.drag_to(SHAPE, (1 / 6000, 1 / 6000))
    assert doc.preview.error == msg and doc.analysis.triangle == before
    assert "Not analysed: This shape has more than 2 000 dissimilar classes" in plain(ed.caption)
    doc.drag_to(SHAPE, (0.3, 0.2))
    assert doc.preview.error is None and "Not analysed" not in plain(ed.caption)
    doc.end_drag()
    assert doc.undo_stack.count() == 1


def test_the_window_cap_admits_a_needle_of_20000_classes():
    assert document_mod.MAX_CLASSES >= 20_000


LABEL_SHAPES = {
    "T1": lambda: preset("T1"), "T2": lambda: preset("T2"), "needle": lambda: preset("needle"),
    "K1024": lambda: Triangle.from_vertices([(0, 0), (1, 0), (1 / 1024, 1 / 1024)]),
    "turning": lambda: Triangle.from_vertices([(0, 0), (1, 0), (0.3, 1e-4)]),
}


def _overlaps(rects):
    return [(i, j) for (i, r), (j, s) in itertools.combinations(enumerate(rects), 2) if r.intersects(s)]


@pytest.mark.parametrize("name", list(LABEL_SHAPES))
@pytest.mark.parametrize("view_cls", [StripView, EvolutionView], ids=["strip", "evolution"])
def test_labels_never_overlap_at_600x400(qtbot, name, view_cls):
    doc = Document(LABEL_SHAPES[name](), level=4, throttle_ms=0)
    view = view_cls(doc)
    qtbot.addWidget(view)
    view.resize(600, 400)
    view.show()
    qtbot.waitExposed(view)
    a = doc.analysis
    for sel in (-1, a.K - 1, a.K // 2):
        doc.select(sel)
        view.grab()  # paints: the labels item places its boxes
        labels = view._labels
        assert labels.placed and not _overlaps(labels.placed), (name, sel, labels.placed_texts)
        texts = labels.placed_texts
        if view_cls is EvolutionView:
            must = {"0"} | {str(j) for j in range(a.cycle_start, a.K)} | ({str(sel)} if sel >= 0 else set())
        else:
            must = {"t0"} | ({f"t{sel}"} if 0 <= sel < len(view._verts) else set())
        assert must <= set(texts), (name, sel, texts)


def _pixels(widget):
    img = widget.grab().toImage().convertToFormat(QtGui.QImage.Format.Format_RGBA8888)
    return np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.width(), 4).astype(int)


def test_a_drag_moves_the_mesh_paths_by_the_affine_map_and_draws_the_same_picture(qtbot, window):
    doc, ed, mv = window.doc, window.shape_editor, window.mesh_view
    doc.set_shape((0.3, 0.45))
    ed.fit()
    qtbot.wait(1)
    vp = ed.plot.viewport()
    start = handle_pixel(ed)
    mouse(vp, QtCore.QEvent.Type.MouseButtonPress, start, L)
    for d in (2, 4, 8, 10, 12):
        mouse(vp, QtCore.QEvent.Type.MouseMove, start + QtCore.QPoint(d, 0), L)
        qtbot.wait(1)
    assert doc.dragging and mv.mode == "vector"
    assert mv.item._transform is not None  # paths on the grid coordinates, moved by a transform
    live = _pixels(mv.plot)
    live_range = mv.vb.viewRange()
    mouse(vp, QtCore.QEvent.Type.MouseButtonRelease, start + QtCore.QPoint(12, 0), QtCore.Qt.MouseButton.NoButton)
    qtbot.wait(1)
    assert not doc.dragging and mv.item._transform is None  # the exact paths again
    assert sum(p.elementCount() for _, p in mv.item._paths) == 4 * 4**doc.level
    # the drag framed the picture with room to move (items.frame), its end fits it exactly:
    # the exact paths compared in the drag's range
    mv.vb.setRange(xRange=live_range[0], yRange=live_range[1], padding=0)
    qtbot.wait(1)
    exact_px = _pixels(mv.plot)
    assert live.shape == exact_px.shape
    differ = (np.abs(live - exact_px).max(-1) > 24).mean()
    assert differ < 0.002, differ
