"""The window never floods stderr or stops: extreme coordinates, degenerate drags, bad exact
entries, and a saved session that cannot be restored (pytest turns every warning into an error,
and pytest-qt fails a test on any exception in a Qt callback)."""

from __future__ import annotations

import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle import Triangle

L = QtCore.Qt.MouseButton.LeftButton


def _pixel(editor, x, y) -> QtCore.QPoint:
    return editor.plot.mapFromScene(editor.vb.mapViewToScene(QtCore.QPointF(x, y)))


def _mouse(widget, kind, pos, buttons):
    p = QtCore.QPointF(pos)
    button = L if kind != QtCore.QEvent.Type.MouseMove else QtCore.Qt.MouseButton.NoButton
    ev = QtGui.QMouseEvent(kind, p, p, QtCore.QPointF(widget.mapToGlobal(pos)), button, buttons,
                           QtCore.Qt.KeyboardModifier.NoModifier)
    QtWidgets.QApplication.sendEvent(widget, ev)


@pytest.mark.parametrize("vertices", [
    [(0, 0), (1e300, 0), (1, 1e300)],
    [(0, 0), (1e200, 0), (1, 1e200)],
    [(-1e308, 0), (1e308, 0), (0, 1e308)],
    [(1e15, 1e15), (1e15, 1.000001e15), (1.0000001e15, 1e15)],
])
def test_extreme_coordinates_draw_without_warnings(qtbot, window, vertices):
    window.doc.set_triangle(Triangle.from_vertices(vertices), "Extreme")
    qtbot.wait(20)
    window.resize(1300, 850)
    qtbot.wait(20)
    assert window.doc.triangle.vertices == tuple(tuple(map(float, v)) for v in vertices)
    lo, hi = window.editor.vb.viewRange()[0]
    assert lo < hi and all(map(lambda z: z == z and abs(z) < float("inf"), (lo, hi)))


def test_a_degenerate_drag_warns_nothing(qtbot, window):
    editor, doc = window.editor, window.doc
    vp = editor.plot.viewport()
    (ax, ay), (bx, by), (cx, cy) = doc.triangle.vertices
    start = _pixel(editor, cx, cy)
    _mouse(vp, QtCore.QEvent.Type.MouseButtonPress, start, L)  # a real drag begins
    for d in (2, 4, 8):
        _mouse(vp, QtCore.QEvent.Type.MouseMove, start + QtCore.QPoint(d, 0), L)
    assert doc.dragging
    # then exactly onto A and along the line AB (pixels cannot hit a line exactly): zero area
    for p in ((ax, ay), (ax, ay), ((ax + bx) / 2, (ay + by) / 2), (bx, by), (2 * bx - ax, 2 * by - ay)):
        doc.drag_to(2, p)
        qtbot.wait(1)
        assert editor._error  # the editor shows the degenerate attempt
    _mouse(vp, QtCore.QEvent.Type.MouseButtonRelease, start, QtCore.Qt.MouseButton.NoButton)
    qtbot.wait(5)
    assert doc.triangle.vertices[2] != (bx, by)


def test_exact_entry_shows_errors_in_the_dialog(qtbot, window, monkeypatch):
    from fourtle.core import analysis
    from fourtle.gui.dialogs import ExactEntryDialog

    dlg = ExactEntryDialog(window.doc.triangle, window, level=window.doc.level)
    qtbot.addWidget(dlg)
    dlg.vertex_edits[0][0].setText("abc")
    dlg.accept()
    assert dlg.triangle() is None and "must be a number" in dlg.error.text()
    dlg.vertex_edits[0][0].setText("1/3")
    dlg.vertex_edits[2][0].setText("1/3")
    dlg.vertex_edits[2][1].setText("0")
    dlg.vertex_edits[0][1].setText("0")
    dlg.accept()
    assert dlg.triangle() is None and dlg.error.text()  # collinear: refused with the library's sentence

    def boom(*_a, **_k):
        raise ZeroDivisionError("float division by zero")

    from fourtle.gui import document

    monkeypatch.setattr(analysis, "analyze", boom)
    monkeypatch.setattr(document, "analyze", boom)  # the dialog analyses as the window does
    dlg.vertex_edits[2][1].setText("1")
    dlg.accept()
    assert dlg.triangle() is None and "cannot analyse this triangle" in dlg.error.text()
    assert dlg.result() != QtWidgets.QDialog.DialogCode.Accepted


def test_a_session_that_cannot_be_restored_never_stops_the_window(qtbot, settings, tmp_path, monkeypatch, capsys):
    from fourtle.gui.actions import sessions as session_actions
    from fourtle.gui.document import Document
    from fourtle.gui.main_window import MainWindow

    bad = tmp_path / "bad.fourtle.json"
    bad.write_text("{}")
    settings.setValue("Sessions/last", str(bad))

    def overflow(_path):
        raise OverflowError("int too large to convert to float")

    monkeypatch.setattr(session_actions, "load_session", overflow)
    win = MainWindow(Document(throttle_ms=0), settings)
    qtbot.addWidget(win)
    assert win.doc.triangle.name == "T1"  # the default triangle
    assert "could not be restored" in win.statusBar().currentMessage()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "OverflowError" in err[0]


def test_the_1e200_session_saves_reopens_and_restarts_the_window(qtbot, settings, tmp_path):
    from fourtle.gui.document import Document
    from fourtle.gui.main_window import MainWindow
    from fourtle.gui.actions.sessions import open_session_file, save_session_file

    t = Triangle.from_vertices([(0, 0), (1e200, 0), (1, 1e200)])
    win = MainWindow(Document(throttle_ms=0), settings)
    qtbot.addWidget(win)
    win.doc.set_triangle(t, "Enter triangle")
    path = tmp_path / "big.fourtle.json"
    save_session_file(win, path)
    open_session_file(win, path)  # reopens in the same window
    assert win.doc.triangle.vertices == t.vertices
    win.close()
    again = MainWindow(Document(throttle_ms=0), settings)  # the next start restores it
    qtbot.addWidget(again)
    assert again.doc.triangle.vertices == t.vertices
    assert "Restored the last session" in again.statusBar().currentMessage()
