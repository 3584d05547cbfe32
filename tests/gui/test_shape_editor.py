"""The shape editor, driven with real mouse events and keys on the flat triangles of the paper."""

from __future__ import annotations

import math

import numpy as np
import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle import Triangle, preset
from fourtle.core.shape_space import log_apex, log_apex_points
from fourtle.gui.document import Document
from fourtle.gui.views.shape_editor import (TICK_GAP_PX, ShapeEditor, clamp_to_region, log_ticks, region_curves,
                                            tick_text)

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


# ------------------------------------------------------------------ default view, ticks, drags
def plot_rgb(ed):
    img = ed.plot.grab().toImage().convertToFormat(QtGui.QImage.Format.Format_RGB32)
    b = np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine() // 4, 4)
    return b[:, : img.width(), 2::-1].astype(int)


def unfitted(qtbot, triangle, size=(640, 520)):
    """An editor as the window makes it: no fit called after it was built."""
    ed = ShapeEditor(Document(triangle, level=0, throttle_ms=0))
    qtbot.addWidget(ed)
    ed.resize(*size)
    ed.show()
    qtbot.waitExposed(ed)
    return ed


@pytest.mark.parametrize("name", ["T1", "T2", "needle"])
def test_the_default_view_shows_the_whole_orbit(qtbot, name):
    ed = unfitted(qtbot, preset(name))
    a = ed.doc.analysis
    pts = log_apex_points(a.orbit)
    (x0, x1), (y0, y1) = ed.vb.viewRange()
    inside = (pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1)
    assert inside.all() and ed.in_view() == a.K
    if name == "T1":
        assert a.K == 15
    assert "classes in view" not in ed.caption.text()
    # F zooms onto the shape and its next classes; the caption says how many are left out
    ed.fit()
    assert ed.in_view() < a.K
    assert f"{ed.in_view()} of the K = {a.K} classes in view (Shift+F or Orbit: all)" in ed.caption.text()
    ed.orbit_button.click()
    assert ed.in_view() == a.K and "classes in view" not in ed.caption.text()


def nice(y: float, step: float) -> bool:
    """``y`` is a whole multiple of ``step``, and ``step`` is 1, 2 or 5 × 10^k."""
    m = step / 10 ** math.floor(math.log10(step) + 1e-12)
    return round(m, 9) in (1, 2, 5) and abs(y / step - round(y / step)) < 1e-6


@pytest.mark.parametrize("rng", [(-1.504, -1.3865), (-3.0, -0.06), (-10.0, -0.06), (-305.0, 0.4),
                                 (-1.6, -0.1), (-3.5, -3.2), (-1.49, -1.48), (-250.0, -240.0)])
def test_log_ticks_are_nice_numbers_apart_with_short_labels(rng):
    v0, v1 = rng
    for pixels in (180, 400, 900):
        ticks = log_ticks(v0, v1, pixels)
        assert len(ticks) >= 2 or pixels < 200, (rng, pixels, ticks)
        gaps = np.diff(ticks) / (v1 - v0) * pixels
        assert (gaps >= TICK_GAP_PX - 1e-6).all(), (rng, pixels)
        labels = [tick_text(v) for v in ticks]
        assert all(len(t) <= 7 for t in labels), labels
        decades = all(abs(v - round(v)) < 1e-9 for v in ticks)
        if not decades:  # Im z values: 1, 2, 5 × 10^k, or multiples of one such step
            ys = [10.0 ** v for v in ticks]
            steps = [10 ** math.floor(math.log10(y) + 1e-12) for y in ys]
            step = min(np.diff(ys)) if len(ys) > 1 else ys[0]
            assert all(nice(y, s) for y, s in zip(ys, steps)) or all(nice(y, float(f"{step:.1g}")) for y in ys), labels
        for t, v in zip(labels, ticks):  # the label is the value
            assert float(t) == pytest.approx(10.0 ** v, rel=1e-6) if v > -300 else t.endswith(f"e{round(v)}")


def test_the_drawn_axis_uses_the_nice_ticks(qtbot):
    ed = unfitted(qtbot, preset("T1"))
    ax = ed.plot.getPlotItem().getAxis("left")
    (_, _), (y0, y1) = ed.vb.viewRange()
    levels = ax.tickValues(y0, y1, ed.vb.height())
    ticks = levels[0][1]
    assert ticks == log_ticks(y0, y1, ed.vb.height()) and len(ticks) >= 3
    assert ax.tickStrings(ticks, 1, 1) == [tick_text(v) for v in ticks]
    assert "0.03311" not in ax.tickStrings(ticks, 1, 1)


def test_the_editor_draws_the_shape_during_a_vertex_drag(qtbot):
    ed = unfitted(qtbot, preset("T1"))
    ed.fit()  # zoomed onto the shape: a vertex drag soon takes it out of this view
    doc = ed.doc
    before = plot_rgb(ed)
    x, y = doc.triangle.vertices[2]
    doc.begin_drag(2)
    frames = []
    for i in range(1, 6):
        doc.drag_to(2, (x + 0.01 * i, y + 0.01 * i))
        assert doc.dragging and ed._visible(ed._pts[0]), i  # the ring stays in sight
        frames.append(plot_rgb(ed))
    # the picture follows: the frames differ from the start and from each other, and the ring
    # (dark pixels) is drawn where the shape is
    assert (np.abs(frames[-1] - before).sum(-1) > 0).mean() > 0.01
    assert (np.abs(frames[-1] - frames[0]).sum(-1) > 0).mean() > 0.001
    x_, v_ = ed.handle_pos()
    hp = ed.plot.mapFromScene(ed.vb.mapViewToScene(QtCore.QPointF(x_, v_)))
    patch = frames[-1][hp.y() - 12:hp.y() + 13, hp.x() - 12:hp.x() + 13]
    assert (patch.max(-1) < 60).sum() > 20
    doc.end_drag()
    assert ed._visible(ed._pts[0])


@pytest.mark.parametrize("name", ["needle", "k1000"])
def test_re_z_labels_do_not_run_into_each_other_in_a_narrow_editor(qtbot, name):
    t = preset("needle") if name == "needle" else Triangle.from_vertices([(0, 0), (1, 0), (0.0005, 0.0005)])
    ed = unfitted(qtbot, t, size=(170, 420))
    ax = ed.plot.getPlotItem().getAxis("bottom")
    (x0, x1), _ = ed.vb.viewRange()
    ticks = ax.tickValues(x0, x1, ed.vb.width())[0][1]
    texts = ax.tickStrings(ticks, 1, 1)
    assert len(ticks) >= 2
    fm = QtGui.QFontMetricsF(QtGui.QFont())
    px = [(v - x0) / (x1 - x0) * ed.vb.width() for v in ticks]
    for (a, ta), (b, tb) in zip(zip(px, texts), zip(px[1:], texts[1:])):
        assert b - a >= (fm.horizontalAdvance(ta) + fm.horizontalAdvance(tb)) / 2 + 4, texts
    assert all(float(t_) == pytest.approx(v, abs=1e-12) for t_, v in zip(texts, ticks))
