"""The shape editor, driven with real mouse events and keys on the flat triangles of the paper."""

from __future__ import annotations

import math

import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle import Triangle, preset
from fourtle.core.shape_space import log_apex
from fourtle.gui.document import Document
from fourtle.gui.views.shape_editor import ShapeEditor, clamp_to_region, region_curves

L = QtCore.Qt.MouseButton.LeftButton
NO = QtCore.Qt.KeyboardModifier.NoModifier
SHIFT = QtCore.Qt.KeyboardModifier.ShiftModifier


def mouse(widget, kind, pos, buttons, mods=NO):
    p = QtCore.QPointF(pos)
    g = QtCore.QPointF(widget.mapToGlobal(pos))
    button = L if kind != QtCore.QEvent.Type.MouseMove else QtCore.Qt.MouseButton.NoButton
    QtWidgets.QApplication.sendEvent(widget, QtGui.QMouseEvent(kind, p, p, g, button, buttons, mods))


def handle_pixel(ed) -> QtCore.QPoint:
    x, v = ed.handle_pos()
    return ed.plot.mapFromScene(ed.vb.mapViewToScene(QtCore.QPointF(x, v)))


def drag_pixels(qtbot, ed, dx, dy, mods=NO):
    """Press on the ring, get pyqtgraph's drag going, end ``(dx, dy)`` pixels from the start."""
    vp = ed.plot.viewport()
    start = handle_pixel(ed)
    mouse(vp, QtCore.QEvent.Type.MouseButtonPress, start, L, mods)
    for d in (3, 6, 9):
        mouse(vp, QtCore.QEvent.Type.MouseMove, start + QtCore.QPoint(d, -d), L, mods)
    end = start + QtCore.QPoint(dx, dy)
    mouse(vp, QtCore.QEvent.Type.MouseMove, end, L, mods)
    mouse(vp, QtCore.QEvent.Type.MouseButtonRelease, end, QtCore.Qt.MouseButton.NoButton, mods)
    qtbot.wait(1)


@pytest.fixture
def editor(qtbot):
    def make(triangle):
        doc = Document(triangle, level=0, throttle_ms=0)
        ed = ShapeEditor(doc)
        qtbot.addWidget(ed)
        ed.resize(640, 520)
        ed.show()
        qtbot.waitExposed(ed)
        ed.fit()
        return ed
    return make


FLAT = [("T2", lambda: preset("T2")), ("179-0.6-0.4", lambda: Triangle.from_angles(179, 0.6, 0.4))]


@pytest.mark.parametrize("name,make", FLAT, ids=[n for n, _ in FLAT])
def test_a_one_pixel_drag_after_fit_is_fine(editor, qtbot, name, make):
    ed = editor(make())
    g0 = ed.doc.triangle.angles_deg[0]
    for dx, dy in ((1, 0), (0, -1)):
        before = ed.doc.triangle.angles_deg[0]
        drag_pixels(qtbot, ed, dx, dy)
        change = abs(ed.doc.triangle.angles_deg[0] - before)
        assert 0 < change < 0.05, (name, dx, dy, change)
    assert ed.doc.undo_stack.count() == 2  # one undo step per drag
    ed.doc.undo_stack.undo()
    ed.doc.undo_stack.undo()
    assert ed.doc.triangle.angles_deg[0] == pytest.approx(g0, abs=1e-12)


def test_the_drag_moves_the_shape_where_the_mouse_goes(editor, qtbot):
    ed = editor(preset("T2"))
    start = handle_pixel(ed)
    target = ed.vb.mapSceneToView(QtCore.QPointF(ed.plot.mapToScene(start + QtCore.QPoint(40, -30))))
    drag_pixels(qtbot, ed, 40, -30)
    x, v = log_apex(ed.doc.triangle.squared_edges)
    # one pixel of slack: the pixel grid
    (x0, x1), (y0, y1) = ed.vb.viewRange()
    assert abs(x - target.x()) < (x1 - x0) / 300 and abs(v - target.y()) < (y1 - y0) / 200
    # the document's triangle is (0, 0), (1, 0), z: exactly that shape
    assert ed.doc.triangle.vertices[:2] == ((0.0, 0.0), (1.0, 0.0))


def test_precision_drag_is_ten_times_finer(editor, qtbot):
    ed = editor(preset("T2"))
    x0, v0 = ed.handle_pos()
    drag_pixels(qtbot, ed, 50, 0)
    coarse = ed.handle_pos()[0] - x0
    ed.doc.undo_stack.undo()
    drag_pixels(qtbot, ed, 50, 0, SHIFT)
    fine = ed.handle_pos()[0] - x0
    assert fine == pytest.approx(coarse * 0.1, rel=0.05)


def test_zoom_survives_a_nudge_and_an_undo(editor, qtbot):
    ed = editor(preset("T2"))
    ed.vb.scaleBy((0.5, 0.5), center=QtCore.QPointF(*ed.handle_pos()))  # the user zooms in on the shape
    zoom = ed.vb.viewRange()
    ed.setFocus()
    qtbot.keyClick(ed, QtCore.Qt.Key.Key_Right)
    assert ed.doc.undo_stack.count() == 1
    assert ed.vb.viewRange() == zoom
    ed.doc.undo_stack.undo()
    assert ed.vb.viewRange() == zoom
    ed.doc.set_level(3)
    assert ed.vb.viewRange() == zoom


def test_nudges_are_scaled_to_the_zoom(editor, qtbot):
    ed = editor(preset("T2"))
    ed.setFocus()
    x0, _ = ed.handle_pos()
    qtbot.keyClick(ed, QtCore.Qt.Key.Key_Right)
    big = ed.handle_pos()[0] - x0
    ed.doc.undo_stack.undo()
    ed.vb.scaleBy((0.1, 0.1), center=QtCore.QPointF(*ed.handle_pos()))
    qtbot.keyClick(ed, QtCore.Qt.Key.Key_Right)
    small = ed.handle_pos()[0] - x0
    assert small == pytest.approx(big * 0.1, rel=0.02)


@pytest.mark.parametrize("height", [1e-6, 1e-10])
def test_a_needle_is_editable(editor, qtbot, height):
    ed = editor(Triangle.from_vertices([(0, 0), (1, 0), (0.3, height)]))
    (_, _), (y0, y1) = ed.vb.viewRange()
    assert y0 < math.log10(height) < y1  # fitted: the needle is on screen
    g = ed.doc.triangle.angles_deg[0]
    drag_pixels(qtbot, ed, 0, -1)  # one pixel upwards: a little less flat, by a little
    x, v = log_apex(ed.doc.triangle.squared_edges)
    assert v > math.log10(height) and math.isfinite(v)
    assert 0 < g - ed.doc.triangle.angles_deg[0] < 0.05


def test_a_loaded_preset_outside_the_view_is_fitted(editor, qtbot):
    ed = editor(preset("T2"))
    ed.doc.load_preset("equilateral")
    x, v = ed.handle_pos()
    (x0, x1), (y0, y1) = ed.vb.viewRange()
    assert x0 <= x <= x1 and y0 <= v <= y1


def test_double_click_and_f_fit(editor, qtbot):
    ed = editor(preset("T1"))
    ed.vb.setRange(xRange=(0.3, 0.4), yRange=(-0.5, -0.2), padding=0)
    ed.setFocus()
    qtbot.keyClick(ed, QtCore.Qt.Key.Key_F)
    x, v = ed.handle_pos()
    (x0, x1), (y0, y1) = ed.vb.viewRange()
    assert x0 <= x <= x1 and y0 <= v <= y1
    ed.vb.setRange(xRange=(0.3, 0.4), yRange=(-0.5, -0.2), padding=0)
    vp = ed.plot.viewport()
    p = vp.rect().center()
    for kind in (QtCore.QEvent.Type.MouseButtonPress, QtCore.QEvent.Type.MouseButtonRelease,
                 QtCore.QEvent.Type.MouseButtonDblClick, QtCore.QEvent.Type.MouseButtonRelease):
        mouse(vp, kind, p, L if kind != QtCore.QEvent.Type.MouseButtonRelease else QtCore.Qt.MouseButton.NoButton)
    (x0, x1), (y0, y1) = ed.vb.viewRange()
    assert x0 <= x <= x1 and y0 <= v <= y1


def test_region_in_editor_coordinates():
    c = region_curves()
    # the right-angle circle lies below the outer arc everywhere, by √2 near the cusp
    assert (c["right_circle"][:, 1] < c["outer_arc"][:, 1]).all()
    assert c["outer_arc"][0, 1] - c["right_circle"][0, 1] == pytest.approx(0.5 * math.log10(2), abs=1e-6)
    # clamping keeps points in the region
    x, v = clamp_to_region(0.7, 0.0)
    assert x == 0.5 and v == pytest.approx(math.log10(math.sqrt(0.75)))
