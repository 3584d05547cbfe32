"""The mesh view draws the truth: true shape, the chosen level during a drag, exact pixels,
outlines by on-screen face size, colour by smallest angle, a zoom that refines, a live hover."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle import Triangle, preset
from fourtle.core.raster import locate
from fourtle.gui import style
from fourtle.gui.views import mesh_view as M

L = QtCore.Qt.MouseButton.LeftButton
RIGHT = Triangle.from_vertices([(0, 0), (1, 0), (0, 1)])


@pytest.fixture
def view(mesh_view_of):
    return mesh_view_of


def pixel(mv, x, y) -> QtCore.QPointF:
    return mv.vb.mapViewToScene(QtCore.QPointF(x, y))


def drawn_ratio(mv) -> float:
    """Longest edge over the height onto it, measured in screen pixels."""
    v = [pixel(mv, *p) for p in mv.doc.triangle.vertices]
    pts = np.array([(p.x(), p.y()) for p in v])
    e = np.roll(pts, -1, axis=0) - pts
    longest = np.hypot(*e.T).max()
    area2 = abs(e[0, 0] * e[1, 1] - e[0, 1] * e[1, 0])
    return longest / (area2 / longest)


def true_ratio(t: Triangle) -> float:
    pts = np.array(t.vertices)
    e = np.roll(pts, -1, axis=0) - pts
    longest = np.hypot(*e.T).max()
    return longest / (abs(e[0, 0] * e[1, 1] - e[0, 1] * e[1, 0]) / longest)


def wheel(widget, pos: QtCore.QPoint, notches: int) -> None:
    g = QtCore.QPointF(widget.mapToGlobal(pos))
    ev = QtGui.QWheelEvent(QtCore.QPointF(pos), g, QtCore.QPoint(0, 0), QtCore.QPoint(0, 120 * notches),
                           QtCore.Qt.MouseButton.NoButton, QtCore.Qt.KeyboardModifier.NoModifier,
                           QtCore.Qt.ScrollPhase.NoScrollPhase, False)
    QtWidgets.QApplication.sendEvent(widget, ev)


def move(widget, pos: QtCore.QPoint) -> None:
    p = QtCore.QPointF(pos)
    ev = QtGui.QMouseEvent(QtCore.QEvent.Type.MouseMove, p, p, QtCore.QPointF(widget.mapToGlobal(pos)),
                           QtCore.Qt.MouseButton.NoButton, QtCore.Qt.MouseButton.NoButton,
                           QtCore.Qt.KeyboardModifier.NoModifier)
    QtWidgets.QApplication.sendEvent(widget, ev)


def outline_fraction(mv) -> float:
    img = mv.image.image
    inside = img[..., 3] > 0
    if mv.outline_mask is None:
        return 0.0
    return float(mv.outline_mask.sum() / max(inside.sum(), 1))


def test_a_flat_triangle_is_stretched_by_default_labelled_and_true_shape_is_one_click(view, qtbot):
    t1 = preset("T1")
    mv = view(t1, 4)
    assert not mv.true_shape.isChecked() and mv.stretch > 1.0
    assert mv.notes.note == f"vertical ×{mv.stretch:.3g}"
    v = np.array([(q.x(), q.y()) for q in (pixel(mv, *p) for p in t1.vertices)])
    tv = np.array(t1.vertices)
    # heights drawn ×stretch: the bounding box's pixel aspect is the triangle's times the factor
    assert np.ptp(v[:, 1]) / np.ptp(v[:, 0]) == pytest.approx(np.ptp(tv[:, 1]) / np.ptp(tv[:, 0]) * mv.stretch,
                                                              rel=0.01)
    # the note is painted on the plot (dark red text), so exports carry it
    img = mv.plot.grab().toImage().convertToFormat(QtGui.QImage.Format.Format_RGB32)
    r = mv.notes.note_rect()
    red = [(x, y) for x in range(int(r.left()), int(r.right())) for y in range(int(r.top()), int(r.bottom()))
           if (c := img.pixelColor(x, y)).red() > 100 and c.green() < 80 and c.blue() < 80]
    assert len(red) > 30
    assert "Affine view: vertical ×" in mv.status.text()
    # the true shape: a real click on the checkbox
    qtbot.mouseClick(mv.true_shape, L, pos=QtCore.QPoint(8, mv.true_shape.height() // 2))
    assert mv.true_shape.isChecked() and mv.stretch == 1.0 and mv.notes.note == ""
    assert drawn_ratio(mv) == pytest.approx(true_ratio(t1), rel=0.01)  # 7.7 : 1, as the triangle is


def test_outlines_follow_the_size_of_a_face_on_screen(view, qtbot):
    mv = view(RIGHT, 7)
    assert mv.mode == "image" and mv.drawn_level == 7
    # unzoomed, level-7 faces are ~2 px: outlines only at a coarser level, a thin share of pixels
    assert mv.outline_level is not None and mv.outline_level < 7
    assert outline_fraction(mv) > 0
    vp = mv.plot.viewport()
    centre = mv.plot.mapFromScene(pixel(mv, 0.2, 0.2))
    for _ in range(12):
        wheel(vp, centre, 1)
    qtbot.waitUntil(lambda: mv.outline_level == 7, timeout=2000)
    qtbot.waitUntil(lambda: outline_fraction(mv) > 0.02, timeout=2000)
    # a tiny view: not even t0 is 6 px tall, no outlines at all
    mv.true_shape.setChecked(True)
    mv.fit()
    mv.resize(40, 40)
    mv.plot.setFixedSize(10, 10)
    qtbot.waitUntil(lambda: mv.vb.width() < 12, timeout=2000)
    mv.fit()
    assert mv.outline_level is None and mv.outline_mask is None and "px tall" in mv.status.text()


def class_near(a, level: int, x: float, y: float) -> int:
    """The class of the face holding ``(x, y)``, -1 outside or where a point a hair's breadth
    away is in another face (a pixel's centre on an edge: either face is right; a drag's picture
    of the unit square puts centres on the grid's lines)."""
    v = np.asarray(a.triangle.vertices, np.float64)
    eps = 1e-9 * float(np.ptp(v, axis=0).max())
    xs = [x, x + eps, x - eps, x, x]
    ys = [y, y, y, y + eps, y - eps]
    labels = set(locate(a.triangle, a.orbit, level, xs, ys).labels.tolist())
    return labels.pop() if len(labels) == 1 else -1


def test_level_drawn_during_a_drag_is_the_chosen_level_and_pixels_are_exact(view, qtbot):
    mv = view(preset("T4"), 8)
    doc = mv.doc
    seen = []
    doc.changed.connect(lambda a: seen.append((mv.drawn_level, mv.mode)))
    x, y = doc.triangle.vertices[2]
    doc.begin_drag(2)
    assert mv.drawn_level == 8
    for i in range(1, 8):
        doc.drag_to(2, (x + 0.01 * i, y - 0.005 * i))
    assert seen and set(seen) == {(8, "image")}  # no swap to a coarser level
    a = doc.analysis
    img = mv.image.image
    H, W = img.shape[:2]
    rgba = M._class_rgba(a.K)
    checked = 0
    # a grid of places: during a drag the picture's resolution follows the measured cost of a
    # pixel (the machine's load), and at a low one outlines cover more of a few fixed places
    for fx, fy in [(fx / 40, fy / 40) for fx in range(1, 40) for fy in range(1, 40)]:
        i, j = int(fy * H), int(fx * W)
        # the pixel's centre where the image is drawn (a drag draws a picture of the unit square
        # through the triangle's affine map: the image's transform, not a rectangle of the view)
        at = mv.image.mapToParent(QtCore.QPointF(j + 0.5, i + 0.5))
        cls = class_near(a, 8, at.x(), at.y())
        if cls < 0 or mv.outline_mask is not None and mv.outline_mask[i, j]:
            continue
        assert tuple(img[i, j]) == tuple(rgba[cls]), (fx, fy, cls)
        checked += 1
    assert checked >= 20
    doc.end_drag()
    assert mv.drawn_level == 8 and mv.render_scale == 1.0


def test_vector_faces_during_a_drag_stay_at_the_level(view, qtbot):
    mv = view(preset("T1"), 6)
    doc = mv.doc
    x, y = doc.triangle.vertices[2]
    doc.begin_drag(2)
    doc.drag_to(2, (x + 0.01, y))
    assert mv.mode == "vector" and mv.drawn_level == 6 and mv.mesh.n_faces == 4**6
    assert sum(p.elementCount() for _, p in mv.item._paths) == 4 * 4**6  # every level-6 face (M + 3 L)
    doc.end_drag()
    assert mv.drawn_level == 6


def test_colour_by_smallest_angle_uses_the_analysis_angles(view, qtbot):
    mv = view(preset("T1"), 3)
    mv.colour_box.setCurrentIndex(mv.colour_box.findData("smallest-angle"))
    assert mv.colour_by == "smallest-angle"
    a = mv.doc.analysis
    alphas = [a.classes[j].angles_deg[2] for j in range(4)]
    lo, hi = min(alphas), max(alphas)
    assert mv.notes.bar == (lo, hi)
    for j in range(4):
        want = M._COLORMAP.map((alphas[j] - lo) / (hi - lo), mode="byte")
        assert mv.item._colours[j].getRgb()[:3] == tuple(int(v) for v in want[:3])
    # the colour bar is on the picture, beside the triangle
    r = mv.notes.key_rect()
    assert not r.isEmpty()
    tri = mv.item.mapRectToItem(mv.vb, mv.item.boundingRect())
    assert not r.intersects(tri)
    mv.colour_box.setCurrentIndex(mv.colour_box.findData("class"))
    assert mv.item._colours[1].getRgb() == style.class_color(1).getRgb()


def test_wheel_zoom_rerenders_the_visible_region_at_full_resolution(view, qtbot):
    mv = view(preset("T4"), 10)
    before = mv.image.image.shape
    vp = mv.plot.viewport()
    c = mv.plot.mapFromScene(pixel(mv, 0.4, 0.06))  # a point inside T4
    for _ in range(8):
        wheel(vp, c, 1)

    def rerendered():
        (x0, x1), _ = mv.vb.viewRange()
        r = mv.image.mapRectToParent(mv.image.boundingRect())
        return r.width() < 0.9 * (x1 - x0) + 1e-9 or abs(r.left() - x0) < 1e-9

    qtbot.waitUntil(rerendered, timeout=2000)
    (x0, x1), (y0, y1) = mv.vb.viewRange()
    rect = mv.image.mapRectToParent(mv.image.boundingRect())
    sx, sy = mv.vb.viewPixelSize()
    H, W = mv.image.image.shape[:2]
    assert rect.left() >= x0 - 1e-9 and rect.right() <= x1 + 1e-9
    assert abs(W - rect.width() / sx) <= 1.5 and abs(H - rect.height() / sy) <= 1.5  # one image pixel per screen pixel
    assert (x1 - x0) < 0.5 and W * H > 0.3 * before[0] * before[1]  # a magnifier, not an enlargement
    # double-click fits the whole triangle again
    mv.fit()
    assert mv.vb.viewRange()[0][1] - mv.vb.viewRange()[0][0] > 1.0


def test_hover_readout_follows_a_triangle_change(view, qtbot):
    mv = view(preset("T4"), 4)
    mv.zoom_to(-0.1, -0.1, 1.1, 0.7)  # a zoom of the user's own is kept across triangle changes
    a = mv.doc.analysis
    # a point whose face is not class t0 in T4
    pts = [(x, y) for x in np.linspace(0.05, 0.95, 25) for y in np.linspace(0.02, 0.5, 25)]
    target = next(p for p in pts if mv.face_at(*p) > 0)
    vp = mv.plot.viewport()
    move(vp, mv.plot.mapFromScene(pixel(mv, *target)))
    j = mv.face_at(*target)
    assert f"class {style.class_name(j)}" in mv.hover_label.text() and j > 0
    # the right isosceles triangle has one class: whatever is under the pointer is t0 now
    mv.doc.set_triangle(Triangle.from_vertices([(0, 0), (1.2, 0), (0, 1.2)]))
    assert mv.doc.analysis.K == 1 and a.K == 4
    assert mv.face_at(*target) == 0
    assert f"class {style.class_name(0)}" in mv.hover_label.text()
