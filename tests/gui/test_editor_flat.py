"""The vertex editor on the paper's flat triangles, driven with real mouse, wheel and key events:
zoom to fit, a zoom that stays, precision drags, zoom-scaled nudges, the nearest handle, labels
clear of the handles, and pictures without UI."""

from __future__ import annotations

import math

import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle import Triangle, preset
from fourtle.gui.document import SHAPE, Document
from fourtle.gui.views.editor import GRAB_PX, HANDLE_SIZE, TriangleEditor

E = QtCore.QEvent.Type
L = QtCore.Qt.MouseButton.LeftButton
R = QtCore.Qt.MouseButton.RightButton
NOB = QtCore.Qt.MouseButton.NoButton
NO = QtCore.Qt.KeyboardModifier.NoModifier
SHIFT = QtCore.Qt.KeyboardModifier.ShiftModifier


def mouse(widget, kind, pos, buttons, mods=NO, button=L):
    p = QtCore.QPointF(pos)
    g = QtCore.QPointF(widget.mapToGlobal(pos))
    b = NOB if kind == E.MouseMove else button
    QtWidgets.QApplication.sendEvent(widget, QtGui.QMouseEvent(kind, p, p, g, b, buttons, mods))


def wheel(widget, pos, notches: int):
    """``notches`` clicks of a mouse wheel at ``pos`` (positive: away from the user, zoom in)."""
    for _ in range(abs(notches)):
        p = QtCore.QPointF(pos)
        ev = QtGui.QWheelEvent(p, QtCore.QPointF(widget.mapToGlobal(pos)), QtCore.QPoint(0, 0),
                               QtCore.QPoint(0, 120 if notches > 0 else -120), NOB, NO,
                               QtCore.Qt.ScrollPhase.NoScrollPhase, False)
        QtWidgets.QApplication.sendEvent(widget, ev)


def pixel(ed, x, y) -> QtCore.QPoint:
    return ed.plot.mapFromScene(ed.vb.mapViewToScene(QtCore.QPointF(x, y)))


def drag_pixels(qtbot, ed, start: QtCore.QPoint, dx, dy, mods=NO, button=L):
    """Press at ``start``, get pyqtgraph's drag going, release ``(dx, dy)`` pixels from the press."""
    vp = ed.plot.viewport()
    buttons = button
    mouse(vp, E.MouseButtonPress, start, buttons, mods, button)
    for d in (3, 6, 9):
        mouse(vp, E.MouseMove, start + QtCore.QPoint(d, -d), buttons, mods)
    end = start + QtCore.QPoint(dx, dy)
    mouse(vp, E.MouseMove, end, buttons, mods)
    mouse(vp, E.MouseButtonRelease, end, NOB, mods, button)
    qtbot.wait(1)


def zoom_of(ed):
    """What the user sees: the view's centre and its data units per pixel (both axes alike)."""
    (x0, x1), (y0, y1) = ed.vb.viewRange()
    px, py = ed.vb.viewPixelSize()
    return (x0 + x1) / 2, (y0 + y1) / 2, px, py


def same_zoom(a, b) -> bool:
    return all(math.isclose(u, v, rel_tol=1e-9, abs_tol=1e-9 * abs(a[2])) for u, v in zip(a, b))


def visible(ed, x, y) -> bool:
    (x0, x1), (y0, y1) = ed.vb.viewRange()
    return x0 <= x <= x1 and y0 <= y <= y1


@pytest.fixture
def editor(qtbot):
    def make(triangle, size=(640, 480)):
        doc = Document(triangle, level=0, throttle_ms=0)
        ed = TriangleEditor(doc)
        qtbot.addWidget(ed)
        ed.resize(*size)
        ed.show()
        qtbot.waitExposed(ed)
        return ed
    return make


FLAT = [("T2", lambda: preset("T2")), ("179-0.6-0.4", lambda: Triangle.from_angles(179, 0.6, 0.4))]


def apex(ed) -> int:
    """The vertex at the largest angle."""
    a = ed.doc.triangle.vertex_angles_deg
    return max(range(3), key=lambda k: a[k])


@pytest.mark.parametrize("name,make", FLAT, ids=[n for n, _ in FLAT])
def test_zoomed_on_the_apex_a_precision_one_pixel_drag_is_fine(editor, qtbot, name, make):
    ed = editor(make())
    k = apex(ed)
    g0 = ed.doc.triangle.angles_deg[0]
    # unzoomed, a plain one-pixel drag upwards changes γ by a lot (the complaint of the issue)
    drag_pixels(qtbot, ed, pixel(ed, *ed.doc.triangle.vertices[k]), 0, -1)
    coarse = abs(ed.doc.triangle.angles_deg[0] - g0)
    assert coarse > 0.1, (name, coarse)
    ed.doc.undo_stack.undo()
    # the user zooms in on the apex with the wheel
    wheel(ed.plot.viewport(), pixel(ed, *ed.doc.triangle.vertices[k]), 8)
    assert visible(ed, *ed.doc.triangle.vertices[k])
    px, py = ed.vb.viewPixelSize()
    assert px == pytest.approx(py, rel=1e-6)  # still true to shape
    zoom = zoom_of(ed)
    for dx, dy in ((1, 0), (0, -1), (0, 1)):
        before = ed.doc.triangle.angles_deg[0]
        drag_pixels(qtbot, ed, pixel(ed, *ed.doc.triangle.vertices[k]), dx, dy, SHIFT)
        change = abs(ed.doc.triangle.angles_deg[0] - before)
        assert 0 < change < 0.05, (name, dx, dy, change)
        assert same_zoom(zoom_of(ed), zoom)  # the drag kept the zoom
    assert ed.doc.undo_stack.count() == 3  # one undo step per drag (the undone first drag is dropped)


def test_precision_drag_is_a_tenth_of_the_motion(editor, qtbot):
    ed = editor(preset("T2"))
    k = apex(ed)
    x0, y0 = ed.doc.triangle.vertices[k]
    drag_pixels(qtbot, ed, pixel(ed, x0, y0), 40, -30)
    coarse = (ed.doc.triangle.vertices[k][0] - x0, ed.doc.triangle.vertices[k][1] - y0)
    px, py = ed.vb.viewPixelSize()
    assert coarse[0] == pytest.approx(40 * px, rel=0.05) and coarse[1] == pytest.approx(30 * py, rel=0.05)
    ed.doc.undo_stack.undo()
    drag_pixels(qtbot, ed, pixel(ed, x0, y0), 40, -30, SHIFT)
    fine = (ed.doc.triangle.vertices[k][0] - x0, ed.doc.triangle.vertices[k][1] - y0)
    assert fine[0] == pytest.approx(0.1 * coarse[0], rel=1e-6) and fine[1] == pytest.approx(0.1 * coarse[1], rel=1e-6)


@pytest.mark.parametrize("name,make", FLAT, ids=[n for n, _ in FLAT])
def test_the_zoom_survives_nudges_undo_redo_and_levels(editor, qtbot, name, make):
    ed = editor(make())
    k = apex(ed)
    ed.set_selected_vertex(k)
    wheel(ed.plot.viewport(), pixel(ed, *ed.doc.triangle.vertices[k]), 6)
    zoom = zoom_of(ed)
    ed.plot.setFocus()
    for key, mods in ((QtCore.Qt.Key.Key_Up, NO), (QtCore.Qt.Key.Key_Right, SHIFT), (QtCore.Qt.Key.Key_Down, NO)):
        qtbot.keyClick(ed.plot, key, mods)
        assert same_zoom(zoom_of(ed), zoom)
    assert ed.doc.undo_stack.count() == 3
    ed.doc.undo_stack.undo()
    ed.doc.undo_stack.undo()
    assert same_zoom(zoom_of(ed), zoom)
    ed.doc.undo_stack.redo()
    assert same_zoom(zoom_of(ed), zoom)
    ed.doc.set_level(4)
    ed.doc.undo_stack.undo()
    assert same_zoom(zoom_of(ed), zoom)
    # a pan with the right button, then the middle one, keeps the aspect and the zoom's scale
    scale = ed.vb.viewPixelSize()
    drag_pixels(qtbot, ed, ed.plot.viewport().rect().center(), 30, 10, button=R)
    panned = zoom_of(ed)
    assert panned[0] == pytest.approx(zoom[0] - 30 * scale[0], rel=1e-6)  # the picture follows the mouse
    assert panned[1] == pytest.approx(zoom[1] + 10 * scale[1], rel=1e-6)
    assert ed.vb.viewPixelSize() == pytest.approx(scale, rel=1e-9)
    drag_pixels(qtbot, ed, ed.plot.viewport().rect().center(), -30, 0, button=QtCore.Qt.MouseButton.MiddleButton)
    assert zoom_of(ed)[0] == pytest.approx(zoom[0], rel=1e-6)
    assert ed.vb.viewPixelSize() == pytest.approx(scale, rel=1e-9)
    assert ed.doc.undo_stack.count() == 3  # pans edit nothing


def test_nudges_are_one_percent_of_the_visible_width(editor, qtbot):
    ed = editor(preset("T2"))
    ed.plot.setFocus()
    qtbot.keyClick(ed.plot, QtCore.Qt.Key.Key_C)
    (x0, x1), _ = ed.vb.viewRange()
    cx, cy = ed.doc.triangle.vertices[2]
    qtbot.keyClick(ed.plot, QtCore.Qt.Key.Key_Right)
    assert ed.doc.triangle.vertices[2][0] - cx == pytest.approx(0.01 * (x1 - x0), rel=1e-9)
    qtbot.keyClick(ed.plot, QtCore.Qt.Key.Key_Down, SHIFT)
    assert cy - ed.doc.triangle.vertices[2][1] == pytest.approx(0.1 * (x1 - x0), rel=1e-6)
    ed.doc.undo_stack.undo()
    ed.doc.undo_stack.undo()
    wheel(ed.plot.viewport(), pixel(ed, cx, cy), 10)
    (x0, x1), _ = ed.vb.viewRange()
    qtbot.keyClick(ed.plot, QtCore.Qt.Key.Key_Up)
    assert ed.doc.triangle.vertices[2][1] - cy == pytest.approx(0.01 * (x1 - x0), rel=1e-9)
    # snapping: whole grid steps, at least one
    ed.set_snap(True, 1 / 64)
    qtbot.keyClick(ed.plot, QtCore.Qt.Key.Key_Up)
    x, y = ed.doc.triangle.vertices[2]
    assert (x * 64).is_integer() and (y * 64).is_integer()
    before = y
    qtbot.keyClick(ed.plot, QtCore.Qt.Key.Key_Up)
    assert ed.doc.triangle.vertices[2][1] - before == 1 / 64  # 1% of this zoom is less than a grid step


def test_on_the_needle_a_press_on_a_moves_a(editor, qtbot):
    ed = editor(preset("needle"), size=(320, 300))
    a, c = ed.doc.triangle.vertices[0], ed.doc.triangle.vertices[2]
    pa, pc = pixel(ed, *a), pixel(ed, *c)
    # the handles overlap and C (drawn on top) covers A's centre: Qt gives the press to C
    assert math.hypot(pa.x() - pc.x(), pa.y() - pc.y()) < HANDLE_SIZE / 2
    items = [i for i in ed.plot.items(pa) if i in ed.handles]
    assert items and items[0] is ed.handles[2]
    drag_pixels(qtbot, ed, pa, -20, 15)
    v = ed.doc.triangle.vertices
    assert v[0] != a and v[2] == c and v[1] == (1.0, 0.0)
    assert ed.selected_vertex == 0
    ed.doc.undo_stack.undo()
    # ... and a press on C's centre still takes C
    drag_pixels(qtbot, ed, pixel(ed, *c), 10, -10)
    v = ed.doc.triangle.vertices
    assert v[2] != c and v[0] == a


def test_ties_go_to_the_selected_vertex(editor, qtbot):
    ed = editor(preset("T2"))
    (ax, ay), (bx, by), _ = ed.doc.triangle.vertices
    # a press half-way between two handles drawn on top of each other
    ed.vb.setRange(xRange=(-5000, 5000), yRange=(-5000, 5000), padding=0)
    centre = ed.vb.mapViewToScene(QtCore.QPointF(0.5, 0.0))
    ed.set_selected_vertex(1)
    assert ed.pick(centre) == 1
    ed.set_selected_vertex(0)
    assert ed.pick(centre) == 0
    far = centre + QtCore.QPointF(GRAB_PX + 20, 0)
    assert ed.pick(far) is None


def _press_keys_and_clicks_fit(ed, qtbot, how):
    if how == "F":
        ed.plot.setFocus()
        qtbot.keyClick(ed.plot, QtCore.Qt.Key.Key_F)
    elif how == "double-click":
        vp = ed.plot.viewport()
        p = QtCore.QPoint(8, 8)  # a corner of the plot: background, no handle
        for kind in (E.MouseButtonPress, E.MouseButtonRelease, E.MouseButtonDblClick, E.MouseButtonRelease):
            mouse(vp, kind, p, NOB if kind == E.MouseButtonRelease else L)
    else:
        qtbot.mouseClick(ed.fit_button, L)


def framed(ed, margin_px=8) -> bool:
    """All three vertices in view, at least ``margin_px`` from its edges, and the triangle not tiny."""
    vp = ed.plot.viewport().rect()
    inner = vp.adjusted(margin_px, margin_px, -margin_px, -margin_px)
    pts = [pixel(ed, *v) for v in ed.doc.triangle.vertices]
    if not all(inner.contains(p) for p in pts):
        return False
    w = max(p.x() for p in pts) - min(p.x() for p in pts)
    return w > 0.3 * vp.width()


@pytest.mark.parametrize("how", ["F", "double-click", "button"])
@pytest.mark.parametrize("name,make", FLAT + [("needle", lambda: preset("needle"))], ids=["T2", "179", "needle"])
def test_f_double_click_and_the_button_fit(editor, qtbot, how, name, make):
    ed = editor(make())
    assert framed(ed)
    wheel(ed.plot.viewport(), QtCore.QPoint(5, 5), 15)  # far into a corner: the triangle is gone
    assert not framed(ed)
    _press_keys_and_clicks_fit(ed, qtbot, how)
    assert framed(ed), (how, name)
    px, py = ed.vb.viewPixelSize()
    assert px == pytest.approx(py, rel=1e-6)


def test_a_preset_or_typed_triangle_is_fitted_on_load(editor, qtbot):
    ed = editor(preset("T4"))
    wheel(ed.plot.viewport(), pixel(ed, *ed.doc.triangle.vertices[2]), 10)
    ed.doc.load_preset("T2")
    assert framed(ed)
    ed.doc.set_triangle(Triangle.from_vertices([(10, 10), (14, 10), (12, 10.01)]), "Typed")
    assert framed(ed)
    ed.doc.undo_stack.undo()  # back to T2: every vertex moves, fitted again
    assert framed(ed)
    # the shape editor sets (0, 0), (1, 0), z: fitted once, then its small moves keep the view
    ed.doc.set_triangle(Triangle.from_vertices([(3, 3), (5, 3), (3.1, 3.05)]), "Typed")
    ed.doc.begin_drag(SHAPE)
    ed.doc.drag_to(SHAPE, (0.2, 0.02))
    assert framed(ed)
    view = ed.vb.viewRange()
    ed.doc.drag_to(SHAPE, (0.21, 0.021))
    assert ed.vb.viewRange() == view
    ed.doc.end_drag()
    # a single vertex moved out of sight (by another view) is fitted too
    wheel(ed.plot.viewport(), pixel(ed, *ed.doc.triangle.vertices[2]), 10)
    ed.doc.move_vertex(0, (-3.0, 0.0))
    assert framed(ed)


def _label_boxes(ed):
    ed.plot.grab()  # paints: the labels' places are decided on screen
    vp_to_scene = ed.plot.mapToScene
    return [vp_to_scene(b.toAlignedRect()).boundingRect() for b in ed.labels.placed]


@pytest.mark.parametrize("name,make", FLAT + [("needle", lambda: preset("needle")), ("T1", lambda: preset("T1")),
                                               ("K1000", lambda: Triangle.from_vertices([(0, 0), (1, 0),
                                                                                         (1 / 1024, 1 / 1024)]))],
                         ids=["T2", "179", "needle", "T1", "K1000"])
@pytest.mark.parametrize("size", [(640, 480), (420, 360)])
def test_labels_are_not_covered_by_the_handles(editor, qtbot, name, make, size):
    ed = editor(make(), size=size)
    boxes = _label_boxes(ed)
    assert len(boxes) >= 3
    degree = [b for b, text in zip(boxes, ed.labels.placed_texts) if "°" in text]
    assert len(degree) == 3  # the three angles are shown
    handles = [h.sceneBoundingRect() for h in ed.handles]
    for b in boxes:
        for h in handles:
            assert not b.intersects(h), (name, b, h)
    for i, b in enumerate(boxes):
        for o in boxes[i + 1:]:
            assert not b.intersects(o)
    # the angle labels are inside the plot after a fit (nothing cut off)
    view = ed.vb.sceneBoundingRect()
    for b in degree:
        assert view.adjusted(-1, -1, 1, 1).contains(b), (name, b, view)
    # outside the triangle: a vertex label does not cover the triangle's centroid
    c = pixel(ed, *[sum(p[i] for p in ed.doc.triangle.vertices) / 3 for i in (0, 1)])
    for b in degree:
        assert not b.contains(QtCore.QPointF(ed.plot.mapToScene(c)))


def test_picture_mode_hides_handles_and_the_highlight(editor, qtbot):
    ed = editor(preset("T2"))
    ed.set_selected_vertex(1)
    underlined = [lab[6] for lab in ed.labels._labels]
    assert underlined[1] and sum(underlined) == 1
    shown = ed.plot.grab().toImage()
    with ed.picture_mode() as same:
        assert same is ed
        assert not any(h.isVisible() for h in ed.handles)
        assert not any(lab[6] for lab in ed.labels._labels)
        picture = ed.plot.grab().toImage()
        with ed.picture_mode(keep_highlight=True):  # nested: still nothing (the outer one asked)
            assert not any(lab[6] for lab in ed.labels._labels)
        assert not any(h.isVisible() for h in ed.handles)
    assert all(h.isVisible() for h in ed.handles)
    assert [lab[6] for lab in ed.labels._labels] == underlined
    assert picture != shown
    # the handles' pixels are gone: the handle's centre now shows the triangle, not a white disc
    a = pixel(ed, *ed.doc.triangle.vertices[0])
    assert QtGui.QColor(shown.pixel(a)) != QtGui.QColor(picture.pixel(a))
    with ed.picture_mode(keep_highlight=True):
        assert not any(h.isVisible() for h in ed.handles)
        assert [lab[6] for lab in ed.labels._labels] == underlined
    with pytest.raises(RuntimeError):
        with ed.picture_mode():
            raise RuntimeError("export failed")
    assert all(h.isVisible() for h in ed.handles)


@pytest.mark.parametrize("vertices", [[(0, 0), (1e300, 0), (1, 1e300)], [(-1e308, 0), (1e308, 0), (0, 1e308)],
                                      [(1e15, 1e15), (1e15, 1.000001e15), (1.0000001e15, 1e15)]])
def test_fit_and_nudge_at_extreme_coordinates_warn_nothing(editor, qtbot, vertices):
    ed = editor(preset("T2"))
    ed.doc.set_triangle(Triangle.from_vertices(vertices), "Extreme")
    (x0, x1), (y0, y1) = ed.vb.viewRange()
    assert all(math.isfinite(z) for z in (x0, x1, y0, y1)) and x0 < x1 and y0 < y1
    ed.plot.setFocus()
    qtbot.keyClick(ed.plot, QtCore.Qt.Key.Key_F)
    qtbot.keyClick(ed.plot, QtCore.Qt.Key.Key_Left)
    ed.plot.grab()


def test_in_the_window_presets_are_fitted_and_f_fits(qtbot, window):
    ed = window.editor
    by_name = {a.data(): a for a in window.preset_actions}
    for name in ("T2", "needle", "equilateral"):
        wheel(ed.plot.viewport(), QtCore.QPoint(6, 6), 12)
        assert not framed(ed)
        by_name[name].trigger()
        assert framed(ed), name
    wheel(ed.plot.viewport(), QtCore.QPoint(6, 6), 12)
    window.activateWindow()
    ed.plot.setFocus()
    qtbot.keyClick(ed.plot, QtCore.Qt.Key.Key_F)
    assert framed(ed)
    # the zoom stays through the window's undo and level actions
    wheel(ed.plot.viewport(), pixel(ed, *window.doc.triangle.vertices[2]), 4)
    zoom = zoom_of(ed)
    qtbot.keyClick(ed.plot, QtCore.Qt.Key.Key_Up)
    window.act_undo.trigger()
    window.doc.set_level(2)
    qtbot.wait(5)
    assert same_zoom(zoom_of(ed), zoom)


def test_zoomed_in_no_label_is_cut_and_the_arc_stays_inside(editor, qtbot):
    ed = editor(Triangle.from_angles(179, 0.6, 0.4), size=(560, 420))
    k = apex(ed)
    wheel(ed.plot.viewport(), pixel(ed, *ed.doc.triangle.vertices[k]), 8)
    boxes = _label_boxes(ed)
    view = ed.vb.sceneBoundingRect().adjusted(-1, -1, 1, 1)
    assert boxes and all(view.contains(b) for b in boxes)  # the long edge's label, far away, is left out
    assert ed.labels.placed_texts[0].startswith("C") or any(t.startswith("ABC"[k]) for t in ed.labels.placed_texts)
    # the obtuse angle's arc lies inside the triangle (under the apex, above the longest edge)
    xs, ys = ed._arc.getData()
    assert len(xs) and ys.min() >= -1e-12 and ys.max() <= ed.doc.triangle.vertices[k][1] + 1e-12
