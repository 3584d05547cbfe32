"""The strip view stretches a flat (or tall) strip across its short side, says so, and draws
ordinary strips at equal aspect.

The K = 5 needle (0, 0) (1, 0) (0.4, 0.0004) has a strip 0.001 high and 1 wide: at equal aspect
it was a line in a mostly white view.
"""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle import Triangle, preset
from fourtle.gui.document import Document
from fourtle.gui.views import strip_view
from fourtle.gui.views.strip_view import StripView

FLAT_NEEDLE = ((0.0, 0.0), (1.0, 0.0), (0.4, 0.0004))  # K = 5, three runs
TALL = ((0.0, 0.0), (1.0, 0.0), (0.999, 0.02))  # K = 3: a strip 0.05 wide and 1 high
RIGHT_NEEDLE = ((0.0, 0.0), (1.0, 0.0), (0.0005, 0.0005))  # K = 1001: 0.71 by 0.71


def _view(qtbot, triangle, w=640, h=420):
    doc = Document(triangle, 3, throttle_ms=0)
    view = StripView(doc)
    qtbot.addWidget(view)
    view.resize(w, h)
    view.show()
    qtbot.waitExposed(view)
    _settle(view)
    return doc, view


def _settle(view):
    """Lay the view out and run what its resize queued (no timer is waited for)."""
    for _ in range(3):
        view.layout().activate()
        QtWidgets.QApplication.processEvents()


def _plain(html: str) -> str:
    d = QtGui.QTextDocument()
    d.setHtml(html)
    return d.toPlainText()


def _pixels(view, pts) -> np.ndarray:
    """Points in view coordinates as pixels of the view box."""
    m = view.vb.childTransform()
    return np.array([[q.x(), q.y()] for q in (m.map(QtCore.QPointF(float(x), float(y))) for x, y in pts)])


def _drawn_box(view) -> tuple[float, float]:
    """Width and height (pixels) of the drawn triangles."""
    px = _pixels(view, view._verts.reshape(-1, 2))
    return float(np.ptp(px[:, 0])), float(np.ptp(px[:, 1]))


def _units(view) -> tuple[float, float]:
    """Pixels per unit along x and along y."""
    o, x, y = _pixels(view, [(0, 0), (1, 0), (0, 1)])
    return float(np.hypot(*(x - o))), float(np.hypot(*(y - o)))


def test_a_flat_needles_strip_fills_the_view_stretched_and_says_so(qtbot):
    doc, view = _view(qtbot, Triangle.from_vertices(FLAT_NEEDLE))
    assert doc.analysis.K == 5
    w, h = _drawn_box(view)
    W, H = view.vb.width(), view.vb.height()
    # at equal aspect it was under 1 pixel high (0.003 of a 1-wide picture); now most of the view
    assert h >= 0.5 * H and w >= 0.7 * W
    # drawn taller by the factor it says, and that factor is the one the pixels have
    ux, uy = _units(view)
    assert view.stretch > 50 and view.stretch_axis == "y"
    assert uy / ux == pytest.approx(view.stretch, rel=1e-6)
    k = f"{view.stretch:,.0f}"
    text = _plain(view.caption.text())
    assert text.startswith(f"Not to scale: drawn vertically ×{k}, to be legible")
    assert f"the triangles are {k} times flatter" in text
    left = view.plot.getPlotItem().getAxis("left")
    assert left.label.isVisible() and left.labelText == f"y, stretched ×{k}"
    assert not view.plot.getPlotItem().getAxis("bottom").label.isVisible()
    # still a strip: drawn wider than tall
    assert h <= strip_view.MAX_DRAWN * w + 1


def test_stretched_ticks_stay_short_and_apart_and_every_label_is_shown(qtbot):
    # the size of the strip dock on a 1920x1080 screen (there r2's name was left out: stretched,
    # the line r2 leaves the triangles' box steeply)
    doc, view = _view(qtbot, Triangle.from_vertices(FLAT_NEEDLE), 800, 460)
    W, H = view.vb.width(), view.vb.height()
    run0 = view._ticks._items[0]
    px = _pixels(view, np.column_stack([run0.xData, run0.yData]))
    lengths = np.hypot(*(px[1::2] - px[0::2]).T)
    # as long on screen as unstretched (4 % of the run's drawn size), not ×stretch taller
    assert lengths.max() < 0.2 * H
    assert lengths.min() > 5
    # the pieces of |AC| = 0.4 are far apart on screen: every tick drawn
    assert view._tick_step == 1 and len(lengths) == 4  # 0, 0.4, 0.8 and the end, cos β₀ = 1
    # the names of all six lines and the triangles' labels have their places (none left out)
    view.grab()
    assert view._labels.dropped == []
    assert {"r", "s", "r2", "s2", "r3", "s3"} <= set(view._labels.placed_texts)
    boxes = view._labels.placed
    assert not [(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1:] if a.intersects(b)]


def test_a_tall_strip_is_stretched_across_and_says_so_on_the_x_axis(qtbot):
    doc, view = _view(qtbot, Triangle.from_vertices(TALL))
    assert view.stretch_axis == "x" and view.stretch > 1
    ux, uy = _units(view)
    assert ux / uy == pytest.approx(view.stretch, rel=1e-6)
    w, h = _drawn_box(view)
    assert w >= 0.4 * h  # was 0.05 of its height, ~14 px in this view
    assert w <= strip_view.MAX_DRAWN * h + 1  # a tall strip is still drawn taller than wide
    k = f"{view.stretch:.3g}"
    assert _plain(view.caption.text()).startswith(f"Not to scale: drawn horizontally ×{k}")
    bottom = view.plot.getPlotItem().getAxis("bottom")
    assert bottom.label.isVisible() and bottom.labelText == f"x, stretched ×{k}"


@pytest.mark.parametrize("triangle", [preset("T1"), preset("T2"), Triangle.from_vertices(RIGHT_NEEDLE)],
                         ids=["T1", "T2", "right-needle"])
def test_ordinary_strips_are_drawn_at_equal_aspect(qtbot, triangle):
    doc, view = _view(qtbot, triangle, 600, 600)  # T2 would fill a square view 10× taller
    ux, uy = _units(view)
    assert view.stretch == 1.0 and uy == pytest.approx(ux, rel=1e-9)
    assert "Not to scale" not in _plain(view.caption.text())
    pi = view.plot.getPlotItem()
    assert not pi.getAxis("left").label.isVisible() and not pi.getAxis("bottom").label.isVisible()


def test_a_flat_strip_back_to_T1_is_true_shape_again(qtbot):
    doc, view = _view(qtbot, Triangle.from_vertices(FLAT_NEEDLE))
    assert view.stretch > 1
    doc.load_preset("T1")
    _settle(view)
    ux, uy = _units(view)
    assert view.stretch == 1.0 and uy == pytest.approx(ux, rel=1e-9)
    assert not view.plot.getPlotItem().getAxis("left").label.isVisible()
    assert "Not to scale" not in _plain(view.caption.text())


def test_the_stretch_follows_the_views_shape(qtbot):
    doc, view = _view(qtbot, Triangle.from_vertices(FLAT_NEEDLE), 640, 240)
    before, low = view.stretch, view.vb.height()
    view.resize(640, 420)
    _settle(view)
    assert view.vb.height() > 1.5 * low and view.stretch > 1.5 * before
    w, h = _drawn_box(view)
    assert h >= 0.5 * view.vb.height()
    ux, uy = _units(view)
    assert uy / ux == pytest.approx(view.stretch, rel=1e-6)
    assert f"×{view.stretch:,.0f}" in _plain(view.caption.text())


def test_a_drag_keeps_the_stretch_and_clicks_still_find_the_triangles(qtbot):
    doc, view = _view(qtbot, Triangle.from_vertices(FLAT_NEEDLE))
    k = view.stretch
    doc.begin_drag(2)
    doc.drag_to(2, (0.4, 0.00042))  # throttle 0: drawn at once
    assert view.stretch == k  # within RATIO_SLACK: the view is not re-zoomed on every frame
    assert "Not to scale" in _plain(view.caption.text())
    doc.end_drag()
    _settle(view)
    # a click at a triangle's centroid on screen selects it, stretched or not
    j = 3
    c = view._verts[j].mean(0)
    p = view.vb.mapViewToScene(QtCore.QPointF(*c))
    q = view.vb.mapSceneToView(p)
    assert view.triangle_at(q.x(), q.y()) == j


def test_an_exported_picture_of_a_stretched_strip_says_its_stretch(qtbot):
    from types import SimpleNamespace

    from fourtle.gui.actions import export_keys as ek

    doc, view = _view(qtbot, Triangle.from_vertices(FLAT_NEEDLE))
    window = SimpleNamespace(doc=doc, strip_view=view)  # what the strip's decoration reads
    k = f"{view.stretch:,.0f}"
    with ek.decorated(window, "strip") as deco:
        assert deco.subtitle.startswith(f"Not to scale: drawn vertically ×{k}, to be legible")
        left = view.plot.getPlotItem().getAxis("left")
        assert left.labelText == f"y (t₀'s longest edge = 1), stretched ×{k}"
    assert left.labelText == f"y, stretched ×{k}"  # the view's own again
    # T1's picture says nothing of the kind
    doc.load_preset("T1")
    _settle(view)
    with ek.decorated(window, "strip") as deco:
        assert "Not to scale" not in deco.subtitle
        assert view.plot.getPlotItem().getAxis("left").labelText == "y (t₀'s longest edge = 1)"
