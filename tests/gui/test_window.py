"""The window, driven the way a user drives it: real mouse events, keys, menus."""

from __future__ import annotations

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle import preset, presets
from fourtle.gui.views.mesh_view import MAX_DRAWN_LEVEL

L = QtCore.Qt.MouseButton.LeftButton


def to_pixel(editor, x, y) -> QtCore.QPoint:
    """Viewport pixel of the data point ``(x, y)`` in the editor's plot."""
    scene = editor.vb.mapViewToScene(QtCore.QPointF(x, y))
    return editor.plot.mapFromScene(scene)


def mouse(widget, kind, pos, buttons):
    """Send one real QMouseEvent to ``widget`` (what a window system would deliver)."""
    p = QtCore.QPointF(pos)
    g = QtCore.QPointF(widget.mapToGlobal(pos))
    button = L if kind != QtCore.QEvent.Type.MouseMove else QtCore.Qt.MouseButton.NoButton
    ev = QtGui.QMouseEvent(kind, p, p, g, button, buttons, QtCore.Qt.KeyboardModifier.NoModifier)
    QtWidgets.QApplication.sendEvent(widget, ev)


def drag(qtbot, editor, k, path):
    """Press on vertex ``k``, move through the data points ``path``, release at the last one."""
    vp = editor.plot.viewport()
    x0, y0 = editor.doc.triangle.vertices[k]
    start = to_pixel(editor, x0, y0)
    mouse(vp, QtCore.QEvent.Type.MouseButtonPress, start, L)
    # pyqtgraph starts a drag only after a few pixels: get going before the real path
    for d in (2, 4, 8):
        mouse(vp, QtCore.QEvent.Type.MouseMove, start + QtCore.QPoint(d, 0), L)
    for x, y in path:
        mouse(vp, QtCore.QEvent.Type.MouseMove, to_pixel(editor, x, y), L)
    end = to_pixel(editor, *path[-1])
    mouse(vp, QtCore.QEvent.Type.MouseButtonRelease, end, QtCore.Qt.MouseButton.NoButton)
    qtbot.wait(1)


def bounds_cells(win):
    t = win.bounds_panel.table
    return [[t.item(r, c).text() for c in range(t.columnCount())] for r in range(t.rowCount())]


def counts_cells(win):
    m = win.counts_panel.model
    return [[m.data(m.index(r, c)) for c in range(m.columnCount())] for r in range(m.rowCount())]


def test_mouse_drag_changes_document_bounds_and_counts(qtbot, window):
    doc = window.doc
    before_vertices = doc.triangle.vertices
    before_bounds, before_counts = bounds_cells(window), counts_cells(window)
    assert doc.analysis.K == 4
    seen = []
    doc.changed.connect(lambda a: seen.append(a.K))
    # drag the apex of T4 (obtuse, K = 4) up to an acute shape (K = 2)
    x, y = before_vertices[2]
    path = [(x + (0.5 - x) * s, y + (0.6 - y) * s) for s in np.linspace(0.1, 1, 12)]
    drag(qtbot, window.editor, 2, path)
    assert len(seen) >= 5, "the views were not updated live during the drag"
    assert doc.triangle.vertices[2] != before_vertices[2]
    assert doc.triangle.vertices[:2] == before_vertices[:2]
    assert abs(doc.triangle.vertices[2][0] - 0.5) < 0.02 and abs(doc.triangle.vertices[2][1] - 0.6) < 0.02
    assert not doc.triangle.obtuse and doc.analysis.K == 2
    assert doc.undo_stack.count() == 1, "one finished drag is one undo step"
    assert bounds_cells(window) != before_bounds
    assert "K = 2" in window.bounds_panel.header.text()
    after_counts = counts_cells(window)
    assert after_counts != before_counts
    assert len(after_counts[0]) == 2  # t0, t1; eq. (4) does not apply to an acute t0
    assert "does not" in window.counts_panel.note.text() or "needs" in window.counts_panel.note.text()
    assert window.mesh_view.mesh.n_faces == 4**4


def test_undo_redo_restore_exact_vertices(qtbot, window):
    doc = window.doc
    v0 = doc.triangle.vertices
    x, y = v0[1]
    drag(qtbot, window.editor, 1, [(x - 0.05, y + 0.02), (x - 0.1, y + 0.05)])
    v1 = doc.triangle.vertices
    assert v1 != v0
    window.act_undo.trigger()
    assert doc.triangle.vertices == v0  # exactly, float for float
    assert doc.analysis.triangle.edge_squares == preset("T4").edge_squares
    window.act_redo.trigger()
    assert doc.triangle.vertices == v1
    # and through the keyboard: Ctrl+Z / Ctrl+Shift+Z
    window.activateWindow()
    window.editor.plot.setFocus()
    qtbot.keyClick(window.editor.plot, QtCore.Qt.Key.Key_Z, QtCore.Qt.KeyboardModifier.ControlModifier)
    assert doc.triangle.vertices == v0
    qtbot.keyClick(window.editor.plot, QtCore.Qt.Key.Key_Z,
                   QtCore.Qt.KeyboardModifier.ControlModifier | QtCore.Qt.KeyboardModifier.ShiftModifier)
    assert doc.triangle.vertices == v1


def test_level_stepping_sets_face_count(qtbot, window):
    doc, mv = window.doc, window.mesh_view
    for m in range(0, 8):
        doc.set_level(m)
        assert mv.mesh.n_faces == 4**m
        assert mv.drawn_level == m
        assert window.counts_panel.model.rowCount() == m + 1
    window.activateWindow()
    window.editor.plot.setFocus()
    qtbot.keyClick(window.editor.plot, QtCore.Qt.Key.Key_PageDown)
    assert doc.level == 6 and mv.mesh.n_faces == 4**6
    qtbot.keyClick(window.editor.plot, QtCore.Qt.Key.Key_PageUp)
    assert doc.level == 7 and mv.mesh.n_faces == 4**7
    mv.spin.setValue(3)
    assert doc.level == 3 and mv.mesh.n_faces == 4**3 and mv.slider.value() == 3
    mv.slider.setValue(5)
    assert doc.level == 5 and mv.spin.value() == 5
    # levels choose what is looked at: no undo step (undoing an edit keeps the level)
    assert doc.undo_stack.count() == 0 and not window.act_undo.isEnabled()


def test_above_drawable_level_counts_stay_exact(qtbot, window):
    doc, mv = window.doc, window.mesh_view
    doc.set_level(MAX_DRAWN_LEVEL + 3)
    # above the polygon levels the chosen level itself is drawn, pixel by pixel (core.raster)
    assert mv.drawn_level == MAX_DRAWN_LEVEL + 3 and mv.mode == "image" and mv.mesh is None
    assert "drawn pixel by pixel" in mv.status.text()
    model = window.counts_panel.model
    last = [int(model.data(model.index(model.rowCount() - 1, c))) for c in range(model.n_classes)]
    assert sum(last) == 4 ** (MAX_DRAWN_LEVEL + 3)


def test_presets_load_from_menu_and_toolbar(qtbot, window):
    doc = window.doc
    for a in window.preset_actions:
        a.trigger()
        t = preset(a.data())
        assert doc.triangle == t
        assert f"K = {doc.analysis.K}" in window.bounds_panel.header.text()
        assert doc.triangle.name in window.windowTitle()
    assert doc.undo_stack.count() == len(presets())  # each differs from the one before
    box = window.preset_box
    i = box.findData("T2")
    box.activated.emit(i)
    assert doc.triangle == preset("T2") and doc.analysis.K == 11


def test_drag_through_degenerate_position_raises_nothing(qtbot, window):
    doc, editor = window.doc, window.editor
    editor.set_snap(True, 1 / 16)  # snapping makes the vertex land exactly on the line AB
    k_before = []
    doc.changed.connect(lambda a: k_before.append(a))
    x, y = doc.triangle.vertices[2]
    vp = editor.plot.viewport()
    start = to_pixel(editor, x, y)
    mouse(vp, QtCore.QEvent.Type.MouseButtonPress, start, L)
    for d in (2, 4, 8):
        mouse(vp, QtCore.QEvent.Type.MouseMove, start + QtCore.QPoint(d, 0), L)
    mouse(vp, QtCore.QEvent.Type.MouseMove, to_pixel(editor, 0.25, 0.125), L)
    last_valid = doc.analysis
    assert doc.triangle.vertices[2] == (0.25, 0.125)
    mouse(vp, QtCore.QEvent.Type.MouseMove, to_pixel(editor, 0.25, 0.01), L)  # snaps to y = 0
    assert doc.preview is not None and doc.preview.error
    assert "Degenerate" in editor.info.text()
    assert doc.analysis is last_valid, "the other views keep the last valid analysis"
    assert window.bounds_panel.header.text().startswith(f"<b>K = {last_valid.K}</b>")
    mouse(vp, QtCore.QEvent.Type.MouseMove, to_pixel(editor, 0.3, -0.125), L)  # through, to the other side
    assert doc.preview.error is None and doc.triangle.vertices[2] == (0.3125, -0.125)
    mouse(vp, QtCore.QEvent.Type.MouseMove, to_pixel(editor, 0.5, 0.0), L)  # and end degenerate
    mouse(vp, QtCore.QEvent.Type.MouseButtonRelease, to_pixel(editor, 0.5, 0.0), QtCore.Qt.MouseButton.NoButton)
    assert doc.preview is None and not doc.dragging
    assert doc.triangle.vertices[2] == (0.3125, -0.125)  # the last valid position is kept
    assert "Degenerate" not in editor.info.text()
    assert doc.undo_stack.count() == 1


def test_arrow_keys_nudge_selected_vertex(qtbot, window):
    doc, editor = window.doc, window.editor
    editor.plot.setFocus()
    qtbot.keyClick(editor.plot, QtCore.Qt.Key.Key_B)
    assert editor.selected_vertex == 1
    x, y = doc.triangle.vertices[1]
    qtbot.keyClick(editor.plot, QtCore.Qt.Key.Key_Right)
    x1, y1 = doc.triangle.vertices[1]
    assert x1 > x and y1 == y
    qtbot.keyClick(editor.plot, QtCore.Qt.Key.Key_Up, QtCore.Qt.KeyboardModifier.ShiftModifier)
    x2, y2 = doc.triangle.vertices[1]
    assert x2 == x1 and y2 - y > 5 * (x1 - x)  # Shift moves ten steps
    editor.set_snap(True, 1 / 64)
    qtbot.keyClick(editor.plot, QtCore.Qt.Key.Key_Left)
    x3, y3 = doc.triangle.vertices[1]
    assert (x3 * 64).is_integer() and (y3 * 64).is_integer()
    assert doc.undo_stack.count() == 3


def test_selection_is_highlighted_in_every_view(qtbot, window):
    doc = window.doc
    # a click on a counts column header selects the class
    header = window.counts_panel.table.horizontalHeader()
    pos = QtCore.QPoint(header.sectionViewportPosition(2) + 5, header.height() // 2)
    qtbot.mouseClick(header.viewport(), L, pos=pos)
    assert doc.selected == 2
    assert window.counts_panel.model.selected == 2
    assert window.mesh_view.item._selected == 2
    assert window.mesh_view.legend.selectedItems()[0].data(QtCore.Qt.ItemDataRole.UserRole) == 2
    assert not window.strip_view._sel_item.path().isEmpty()
    assert len(window.evolution_view.selected_point.data) == 1
    assert "selected <b>t₂</b>" in window.bounds_panel.header.text()
    # legend entry, evolution point
    window.mesh_view._legend_clicked(window.mesh_view.legend.item(1))
    assert doc.selected == 1
    pts = window.evolution_view.points.points()
    window.evolution_view._clicked(None, [pts[3]], None)
    assert doc.selected == 3
    window.act_clear.trigger()
    assert doc.selected == -1 and window.strip_view._sel_item.path().isEmpty()


def test_hover_tells_face_class(qtbot, window):
    mv = window.mesh_view
    v = np.asarray(window.doc.triangle.vertices)
    c = v.mean(0)
    j = mv.face_at(*c)
    assert 0 <= j < window.doc.analysis.K
    mv._hover(mv.vb.mapViewToScene(QtCore.QPointF(*c)))
    assert "class t" in mv.hover_label.text()
    assert mv.face_at(10.0, 10.0) == -1


def test_exact_entry_dialog(qtbot, window):
    from fourtle.gui.dialogs import ExactEntryDialog

    dlg = ExactEntryDialog(window.doc.triangle, window)
    qtbot.addWidget(dlg)
    (ax, ay), (bx, by), (cx, cy) = dlg.vertex_edits
    for e, t in ((ax, "0"), (ay, "0"), (bx, "1"), (by, "0"), (cx, "1/4"), (cy, "1/8")):
        e.setText(t)
    dlg.accept()
    assert dlg.result() == QtWidgets.QDialog.DialogCode.Accepted
    assert dlg.triangle().vertices == ((0.0, 0.0), (1.0, 0.0), (0.25, 0.125))
    bad = ExactEntryDialog(window.doc.triangle, window)
    qtbot.addWidget(bad)
    for e in bad.vertex_edits[2]:
        e.setText("0")
    bad.vertex_edits[0][1].setText("0")
    bad.vertex_edits[1][1].setText("0")
    bad.accept()
    assert bad.triangle() is None and "degenerate" in bad.error.text().lower()
    bad.tabs.setCurrentIndex(1)
    for e, t in zip(bad.angle_edits, ("90", "45", "45")):
        e.setText(t)
    bad.accept()
    assert bad.triangle().right


def test_play_button_animates_levels(qtbot, window):
    mv = window.mesh_view
    window.doc.set_level(MAX_DRAWN_LEVEL - 3)
    mv.play.click()
    assert mv.play.isChecked() and mv.play_timer.isActive()
    mv.play_timer.stop()  # the ticks are driven here, not by the clock (a loaded machine is slow to fire)
    for k in range(1, 4):
        mv.play_timer.timeout.emit()
        assert window.doc.level == MAX_DRAWN_LEVEL - 3 + k and mv.play.isChecked()
    mv.play_timer.timeout.emit()  # the tick after the last level stops the animation
    assert not mv.play.isChecked() and not mv.play_timer.isActive()
    qtbot.waitUntil(lambda: mv.mesh.n_faces == 4**MAX_DRAWN_LEVEL, timeout=60_000)
    assert window.doc.level == MAX_DRAWN_LEVEL


def test_dock_layout_saved_and_restored(qtbot, window, settings):
    from fourtle.gui.main_window import MainWindow

    window.docks["strip"].hide()
    window.editor.set_snap(True, 1 / 256)
    window.close()
    again = MainWindow(None, settings)
    qtbot.addWidget(again)
    again.show()
    assert again.docks["strip"].isHidden()
    assert again.editor.snap and again.editor.grid_step == 1 / 256 and again.act_snap.isChecked()
    again.reset_layout()
    assert not again.docks["strip"].isHidden()


def test_live_drag_keeps_the_level(qtbot, window):
    doc, mv = window.doc, window.mesh_view
    for level, mode in ((6, "vector"), (8, "image")):
        doc.set_level(level)
        x, y = doc.triangle.vertices[2]
        doc.begin_drag(2)
        doc.drag_to(2, (x + 0.01, y))
        assert mv.drawn_level == level and mv.mode == mode  # no swap to a coarser level
        doc.end_drag()
        assert mv.drawn_level == level
    assert mv.mesh is None or mv.mesh.n_faces == 4**8


def test_shot_command_writes_png(qtbot, tmp_path):
    from fourtle.cli import main

    out = tmp_path / "w.png"
    assert main(["shot", "--preset", "T2", "--level", "3", "--size", "900x600", "-o", str(out)]) == 0
    img = QtGui.QImage(str(out))
    assert (img.width(), img.height()) == (900, 600)
    assert main(["shot", "--size", "9", "-o", str(out)]) == 2


def test_bounds_panel_tells_violations_from_failures_outside_the_hypothesis(qtbot, window):
    from fourtle import preset
    from fourtle.gui.views.bounds_panel import claim_status

    panel = window.bounds_panel
    # T4: Cor 13 fails with its hypothesis met, a real violation
    a = window.doc.analysis
    assert claim_status(a.bounds["alpha_min_cor13"]) == "violated"
    assert "1 claim fails" in panel.header.text()
    row = list(a.bounds).index("alpha_min_cor13")
    assert panel.table.item(row, 3).text() == "✗" and panel.table.item(row, 3).data(QtCore.Qt.ItemDataRole.UserRole) == "violated"
    # right isosceles: Cor 13 fails, but the triangle is not obtuse, so it is no violation
    window.doc.load_preset("right-isosceles")
    qtbot.wait(1)
    a = window.doc.analysis
    assert not a.bounds["alpha_min_cor13"].holds and not a.bounds["alpha_min_cor13"].hypothesis_met
    assert "claim fails" not in panel.header.text() and "claims fail" not in panel.header.text()
    assert "(1 fails outside its hypothesis)" in panel.header.text()
    assert "every claim whose hypothesis holds, holds" in panel.header.text()
    assert panel.table.item(row, 3).data(QtCore.Qt.ItemDataRole.UserRole) == "outside"
    assert preset("right-isosceles").right
