"""A flat triangle fills the mesh view, and the picture says how it is drawn: measured on the
rendered pixels of the window's mesh view (T1, T2, the needles) at two window sizes, the true
shape one click away, outlines that never paint a flat mesh black, pixels of one class each,
legend angles that tell classes apart."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtCore, QtGui

from fourtle import Triangle, preset
from fourtle.core.raster import locate
from fourtle.gui import style
from fourtle.gui.document import Document
from fourtle.gui.main_window import MainWindow
from fourtle.gui.views import mesh_view as M

L = QtCore.Qt.MouseButton.LeftButton
#: the issue's needle: 179.9°, 0.06°, 0.04° (K = 5), and the needle preset (apex (1+i)/64)
NEEDLE = Triangle.from_angles(179.9, 0.06, 0.04)
FLAT = {"T1": lambda: preset("T1"), "T2": lambda: preset("T2"), "needle": lambda: preset("needle"),
        "179.9-0.06-0.04": lambda: NEEDLE}


@pytest.fixture
def open_window(qtbot, settings):
    def make(triangle, level, size):
        win = MainWindow(Document(triangle, level=level, throttle_ms=0), settings)
        qtbot.addWidget(win)
        win.resize(*size)
        win.show()
        qtbot.waitExposed(win)
        win.docks["mesh"].show()
        win.docks["mesh"].raise_()
        qtbot.wait(1)
        win.mesh_view.fit()
        return win
    yield make


def plot_pixels(mv) -> np.ndarray:
    """``(H, W, 3)`` RGB of the view box (the plot area) as rendered."""
    img = mv.plot.grab().toImage().convertToFormat(QtGui.QImage.Format.Format_RGB32)
    r = mv.plot.mapFromScene(mv.vb.sceneBoundingRect()).boundingRect()
    b = np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine() // 4, 4)
    b = b[max(r.top(), 0):r.bottom() + 1, max(r.left(), 0):r.right() + 1, 2::-1]  # BGRA -> RGB
    return b.astype(int)


def screen_vertices(mv) -> np.ndarray:
    pts = [mv.vb.mapViewToScene(QtCore.QPointF(*p)) for p in mv.doc.triangle.vertices]
    return np.array([(p.x(), p.y()) for p in pts])


def area(pts) -> float:
    e = np.roll(pts, -1, axis=0) - pts
    return abs(e[0, 0] * e[1, 1] - e[0, 1] * e[1, 0]) / 2


def aspect(pts) -> float:
    """Height onto the longest side over the longest side."""
    e = np.roll(pts, -1, axis=0) - pts
    longest = np.hypot(*e.T).max()
    return 2 * area(pts) / longest / longest


def class_pixels(px: np.ndarray, n: int) -> np.ndarray:
    rgb = M._class_rgba(n)[:, :3].astype(int)
    return (px[..., None, :] == rgb[None, None]).all(-1).any(-1)


@pytest.mark.parametrize("size", [(1600, 1000), (1280, 800)], ids=["default", "1280x800"])
@pytest.mark.parametrize("name", list(FLAT))
def test_a_flat_triangle_fills_the_view_and_the_picture_says_how(open_window, qtbot, name, size):
    win = open_window(FLAT[name](), 6, size)
    mv = win.mesh_view
    assert not mv.true_shape.isChecked() and mv.stretch > 1.0
    vb = mv.vb.sceneBoundingRect()
    plot_area = vb.width() * vb.height()
    # the geometry: the triangle spans the plot (a triangle in a rectangle covers at most half)
    tri = screen_vertices(mv)
    assert area(tri) / plot_area > 0.47
    # the pixels: the mesh's faces (class colours and their outlines) cover the same
    px = plot_pixels(mv)
    white = (px == 255).all(-1)
    faces = class_pixels(px, mv.doc.analysis.K)
    assert (~white).mean() > 0.48 and faces.mean() > 0.35
    # the picture says it is stretched, by how much, and shows the true shape
    k = f"{mv.stretch:,.0f}" if mv.stretch >= 100 else f"{mv.stretch:.3g}"
    assert mv.notes.note == f"vertical ×{k}" and "Affine view: vertical ×" in mv.status.text()
    tv = np.array(mv.doc.triangle.vertices)
    assert np.ptp(tri[:, 1]) / np.ptp(tri[:, 0]) == pytest.approx(
        np.ptp(tv[:, 1]) / np.ptp(tv[:, 0]) * mv.stretch, rel=1e-6)  # heights ×stretch, widths ×1
    note = mv.notes.note_rect()
    assert not note.isEmpty()
    path = QtGui.QPainterPath()
    path.addPolygon(QtGui.QPolygonF([mv.vb.mapFromScene(QtCore.QPointF(*p)) for p in tri]))
    assert not path.intersects(note)  # the note sits where the triangle is not
    red = (px[..., 0] > 110) & (px[..., 1] < 60) & (px[..., 2] < 60)
    y0, x0 = int(note.top()), int(note.left())
    assert red[y0:int(note.bottom()), x0:int(note.right())].sum() > 20  # its text is painted
    # one click: the true shape, at the triangle's own aspect (to the pixel)
    qtbot.mouseClick(mv.true_shape, L, pos=QtCore.QPoint(8, mv.true_shape.height() // 2))
    assert mv.true_shape.isChecked() and mv.stretch == 1.0 and mv.notes.note == ""
    tri = screen_vertices(mv)
    assert aspect(tri) == pytest.approx(aspect(np.array(mv.doc.triangle.vertices)), rel=1e-6)
    assert "Affine" not in mv.status.text()


def test_fat_triangles_stay_at_equal_aspect(open_window):
    t = preset("equilateral")
    mv = open_window(t, 4, (1280, 800)).mesh_view
    assert mv.stretch == 1.0 and mv.notes.note == ""
    assert aspect(screen_vertices(mv)) == pytest.approx(aspect(np.array(t.vertices)), rel=1e-6)


def test_the_stretch_follows_the_view_size(view_of):
    mv = view_of(preset("T1"), 4, (640, 420))
    k = mv.stretch
    mv.resize(640, 700)
    mv.plot.setMinimumHeight(600)
    for _ in range(5):
        QtCore.QCoreApplication.processEvents()
    assert mv.stretch > 1.3 * k
    v = screen_vertices(mv)
    r = mv.vb.sceneBoundingRect()
    assert np.ptp(v[:, 1]) > 0.95 * r.height() and np.ptp(v[:, 0]) > 0.95 * r.width()


@pytest.fixture
def view_of(mesh_view_of):
    return mesh_view_of


@pytest.mark.parametrize("true_shape", [False, True], ids=["stretched", "true shape"])
def test_the_needle_at_level_6_is_not_painted_black(view_of, true_shape):
    mv = view_of(NEEDLE, 6)
    mv.true_shape.setChecked(true_shape)
    px = plot_pixels(mv)
    inside = ~(px == 255).all(-1)
    dark = (px.max(-1) < 90) & inside
    assert inside.sum() > 0
    if not true_shape:
        assert inside.mean() > 0.45
        assert dark.sum() / inside.sum() < 0.2  # outlines thin out where faces are thin on screen
        assert class_pixels(px, mv.doc.analysis.K).sum() / inside.sum() > 0.6
    else:
        # a sliver under a pixel tall: no 2 px black pen over it, a thin grey line
        assert dark.sum() == 0 and mv.outline_level is None


def test_a_two_class_mesh_at_level_12_has_only_class_and_outline_colours(view_of):
    t = preset("equilateral")
    mv = view_of(t, 12)
    assert mv.mode == "image" and mv.doc.analysis.K == 2
    px = plot_pixels(mv)
    white = (px == 255).all(-1)
    classes = class_pixels(px, 2)
    grey = (px[..., 0] == px[..., 1]) & (px[..., 1] == px[..., 2])  # outlines
    assert classes.sum() > 0.3 * (~white).sum()
    other = ~(white | classes | grey)
    assert other.sum() == 0, np.unique(px[other], axis=0)[:5]
    # each pixel is the class at its centre (the raster descent), and the caption says so
    img, rect = mv.image.image, mv.image.mapRectToParent(mv.image.boundingRect())
    H, W = img.shape[:2]
    rng = np.random.default_rng(1)
    i, j = rng.integers(0, H, 300), rng.integers(0, W, 300)
    x = rect.left() + (j + 0.5) * rect.width() / W
    y = rect.top() + (i + 0.5) * rect.height() / H
    lab = locate(t, mv.doc.analysis.orbit, 12, x, y).labels
    keep = (lab >= 0) & ~mv.outline_mask[i, j]
    rgba = M._class_rgba(2)
    assert keep.sum() > 50 and (img[i[keep], j[keep]] == rgba[lab[keep]]).all()
    assert "smaller than a pixel" in mv.status.text()


def test_vector_faces_thinner_than_a_pixel_are_drawn_pixel_by_pixel(view_of):
    mv = view_of(preset("T2"), 6)
    assert mv.mode == "vector"
    mv.true_shape.setChecked(True)  # T2 in true shape: level-6 faces a tenth of a pixel tall
    assert mv.mode == "image" and mv.drawn_level == 6


def test_legend_angles_tell_classes_apart_and_never_print_zero(view_of):
    mv = view_of(NEEDLE, 6)
    a = mv.doc.analysis
    texts = [mv.legend.item(j).text() for j in range(min(a.K, 7))]
    assert len(set(t.split("  ", 1)[1] for t in texts)) == len(texts)
    for j, t in enumerate(texts):
        shown = [float(x.rstrip("°")) for x in t.split("  ", 1)[1].split()]
        assert all(s > 0 for s in shown), t  # 0.04°, never 0.0°
        assert shown == pytest.approx(a.classes[j].angles_deg, rel=0.3)
    with mv.picture_mode():
        rows = [text for _, text in mv.notes.rows if text.startswith(style.class_name(0))]
    assert rows and "0.0°" not in rows[0] and "0.04" in rows[0]


@pytest.mark.parametrize("colour_by", ["class", "smallest-angle"])
def test_the_note_in_a_picture_covers_neither_the_triangle_nor_its_key(view_of, colour_by):
    mv = view_of(preset("T2"), 8, (900, 600))
    mv.set_colour_by(colour_by)
    with mv.picture_mode():
        note, key = mv.notes.note_rect(), mv.notes.key_rect()
        assert not note.isEmpty() and not key.isEmpty()
        path = QtGui.QPainterPath()
        path.addPolygon(QtGui.QPolygonF([mv.vb.mapFromScene(QtCore.QPointF(*p)) for p in screen_vertices(mv)]))
        assert not path.intersects(note) and not note.intersects(key)
        assert not path.intersects(key)


def test_the_legend_is_as_wide_as_its_angles(view_of):
    mv = view_of(Triangle.from_vertices([(0, 0), (1, 0), (0.0005, 0.0005)]), 6, (900, 500))  # K = 1001
    assert mv.doc.analysis.K == 1001
    QtCore.QCoreApplication.processEvents()
    texts = [mv.legend.item(j).text() for j in range(mv.legend.count())]
    assert texts[0].endswith("0.03°") and len(set(t.split("  ", 1)[1] for t in texts)) == len(texts)
    assert not mv.legend.horizontalScrollBar().isVisible()
    fm = mv.legend.fontMetrics()
    assert mv.legend.viewport().width() >= max(fm.horizontalAdvance(t) for t in texts) + 14
