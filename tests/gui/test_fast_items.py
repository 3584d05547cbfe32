"""The items that replace pyqtgraph's where a drag repaints them every frame (items.Curve,
items.Scatter, LabelsItem's prepared texts) draw and bound what pyqtgraph's own would."""

from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
import pytest
from PySide6 import QtCore, QtGui

from fourtle.gui.items import Curve, LabelsItem, Scatter, move_points


@pytest.fixture
def plot(qtbot):
    w = pg.PlotWidget(background="w")
    w.resize(300, 240)
    qtbot.addWidget(w)
    w.show()
    qtbot.waitExposed(w)
    w.getPlotItem().hideAxis("left")
    w.getPlotItem().hideAxis("bottom")
    return w


def dark_pixels(plot) -> np.ndarray:
    img = plot.grab().toImage().convertToFormat(QtGui.QImage.Format.Format_RGB32)
    a = np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine() // 4, 4)[:, : img.width()]
    return a[..., :3].max(axis=2) < 100


def test_curve_draws_the_same_pixels_as_plot_curve_item(qtbot, plot):
    vb = plot.getViewBox()
    x, y = np.linspace(0, 1, 50), np.sin(np.linspace(0, 6, 50))
    theirs = pg.PlotCurveItem(x, y, pen=pg.mkPen("k", width=1))
    vb.addItem(theirs)
    vb.setRange(xRange=(-0.1, 1.1), yRange=(-1.2, 1.2), padding=0)
    ref = dark_pixels(plot)
    vb.removeItem(theirs)
    assert not dark_pixels(plot).any()
    ours = Curve(x, y, pen=pg.mkPen("k", width=1))
    vb.addItem(ours)
    mine = dark_pixels(plot)
    assert ref.sum() > 200 and (mine == ref).mean() > 0.995


def test_curve_data_connect_and_non_finite_points():
    c = Curve()
    assert c.path().isEmpty() and len(c.getData()[0]) == 0
    c.setData([0, 1, 2, 3], [0, 1, 0, 1], connect="pairs")
    xs, ys = c.getData()
    assert list(xs) == [0, 1, 2, 3] and list(ys) == [0, 1, 0, 1] and c.xData is xs
    # two separate segments: two move-tos
    el = [c.path().elementAt(i) for i in range(c.path().elementCount())]
    assert [e.isMoveTo() for e in el] == [True, False, True, False]
    c.setData([0, 1, math.nan, 3, 4], [0, 1, 2, 3, 4])  # a NaN breaks the line, draws nothing there
    el = [c.path().elementAt(i) for i in range(c.path().elementCount())]
    assert all(math.isfinite(e.x) and math.isfinite(e.y) for e in el)
    assert sum(e.isMoveTo() for e in el) == 2
    c.setData([], [])
    assert c.path().isEmpty()


def test_curve_pen_is_cosmetic_and_an_equal_pen_changes_nothing():
    c = Curve(pen=pg.mkPen("#d62728", width=2))
    assert c.pen().isCosmetic() and c.pen().widthF() == 2
    before = c.pen()
    c.setPen("#d62728", width=2)
    assert c.pen() == before
    c.setPen(pg.mkPen("k", width=3))
    assert c.pen().widthF() == 3 and c.pen().color() == QtGui.QColor("#000000")


def test_scatter_bounding_rect_follows_its_points_and_the_view(qtbot, plot):
    vb = plot.getViewBox()
    s = Scatter(size=9)
    vb.addItem(s)
    s.setData([0.0, 1.0], [0.0, 2.0])
    vb.setRange(xRange=(-1, 2), yRange=(-1, 3), padding=0)
    qtbot.wait(10)

    def uncached():
        s.bounds = [None, None]
        r = pg.ScatterPlotItem.boundingRect(s)
        s._fourtle_rect = None
        return r

    first = s.boundingRect()
    assert s.boundingRect() is first  # kept while nothing changes
    assert first == uncached()
    assert move_points(s, np.array([0.5, 4.0]), np.array([-2.0, 1.0]))
    moved = s.boundingRect()
    assert moved.right() > 4.0 and moved.top() < -2.0 and moved == uncached()
    vb.setRange(xRange=(-10, 10), yRange=(-10, 10), padding=0)  # a pixel is larger in data units
    vb.updateMatrix()
    zoomed = s.boundingRect()
    assert zoomed.width() > moved.width() and zoomed == uncached()
    s.setData([], [])
    assert s.boundingRect() == uncached()


def test_labels_item_prepares_each_text_once_and_draws_it(qtbot, plot):
    vb = plot.getViewBox()
    vb.setRange(xRange=(0, 10), yRange=(0, 10), padding=0)
    lab = LabelsItem(10.0, background=False)
    vb.addItem(lab)
    lab.set_labels([(5, 5, "t12", "#000000", True)])
    qtbot.wait(10)
    plot.grab()
    assert list(lab.placed_texts) == ["t12"] and len(lab._static) == 1
    px = dark_pixels(plot)
    box = lab.placed[0]
    ys, xs = np.nonzero(px)
    assert len(xs) > 20  # the text is drawn ...
    assert box.left() - 1 <= xs.min() and xs.max() <= box.right() + 1  # ... inside its box
    assert box.top() - 1 <= ys.min() and ys.max() <= box.bottom() + 1
    lab.set_labels([(5, 5, "t12", "#000000", True), (2, 2, "r", "#000000", False)])
    plot.grab()
    assert len(lab._static) == 2


def test_lazy_captions_take_their_texts_in_turn_during_a_drag_and_all_at_its_end(qtbot):
    from PySide6 import QtWidgets

    from fourtle.gui.items import Caption

    caps = [Caption(2, lazy=True) for _ in range(3)]
    live = Caption(2)
    for c in caps + [live]:
        qtbot.addWidget(c)
        c.resize(300, 40)
        c.setText("before")
    assert all(c.shown_text() == "before" for c in caps)
    Caption.hold(True)
    try:
        for i, c in enumerate(caps):
            c.setText(f"move {i}")
        live.setText("move")
        assert live.shown_text() == "move"  # a caption that is not lazy follows at once
        assert [c.text() for c in caps] == ["move 0", "move 1", "move 2"]  # the newest text ...
        assert all(c.shown_text() == "before" for c in caps)  # ... waits for its turn
        QtWidgets.QApplication.processEvents()  # one pass of the event loop: one caption laid out
        assert [c.shown_text() for c in caps] == ["move 0", "before", "before"]
        caps[2].setText("before")  # back to what it shows: nothing waits for it any more
        qtbot.waitUntil(lambda: caps[1].shown_text() == "move 1", timeout=1000)
        assert caps[2].shown_text() == caps[2].text() == "before"
        caps[0].setText("again")
        caps[1].setText("again")
    finally:
        Caption.hold(False)
    assert [c.shown_text() for c in caps] == ["again", "again", "before"]  # the end shows them all
    caps[0].setText("after")
    assert caps[0].shown_text() == "after"  # outside a drag at once


def test_the_views_axes_keep_their_rects_and_follow_a_resize(qtbot, window):
    from fourtle.gui.items import FastAxis

    for name in ("editor", "shape_editor", "strip_view", "evolution_view", "counts_panel", "sequence_panel"):
        pi = getattr(window, name).plot.getPlotItem()
        assert all(isinstance(pi.getAxis(a), FastAxis) for a in ("left", "bottom")), name
    ax = window.strip_view.plot.getPlotItem().getAxis("left")
    first = ax.boundingRect()
    assert ax.boundingRect() is first and first == pg.AxisItem.boundingRect(ax)
    window.resize(window.width() - 120, window.height() - 80)
    qtbot.wait(50)
    assert ax.boundingRect() == pg.AxisItem.boundingRect(ax)


def test_labels_item_keeps_off_curves_markers_and_says_what_it_left_out(qtbot, plot):
    vb = plot.getViewBox()
    vb.setRange(xRange=(0, 10), yRange=(0, 10), padding=0)
    # a crowd: a line through the point, a cross of lines, spots all round it
    lines = [Curve([0, 10], [5, 5], pen=pg.mkPen("k", width=2)), Curve([5, 5], [0, 10], pen=pg.mkPen("k", width=2))]
    spots = Scatter(x=[5, 5.3, 4.7, 5.3, 4.7], y=[5, 5.3, 5.3, 4.7, 4.7], size=9, brush=pg.mkBrush("k"))
    for it in lines + [spots]:
        vb.addItem(it)
    lab = LabelsItem(9.0, background=False)
    lab.drop = True
    lab.avoid(lines + [spots])
    vb.addItem(lab)
    shown = []
    lab.placedChanged.connect(lambda s, t: shown.append((s, t)))
    lab.set_labels([(5, 5, "t0", "#000000", True), (5.3, 5.3, "t1", "#000000", False)])
    qtbot.wait(10)
    plot.grab()
    assert lab.placed_texts == ["t0", "t1"]
    img = dark_pixels(plot)  # the marks' pixels, the labels drawn too: compare against the marks alone
    vb.removeItem(lab)
    marks = dark_pixels(plot)
    vb.addItem(lab)
    for box in lab.placed:
        r = box.toAlignedRect().adjusted(1, 1, -1, -1)
        assert not marks[r.top():r.bottom() + 1, r.left():r.right() + 1].any(), box  # nothing under it
    a, b = lab.placed
    assert not a.intersects(b)
    assert img.sum() > marks.sum()  # and the labels are drawn
    # a label pushed away from its point gets a leader line that ends on its box
    for line in lab.leaders:
        assert any(box.adjusted(-0.5, -0.5, 0.5, 0.5).contains(line.p2()) for box in lab.placed)
    # a view too full for a label: it is left out and the count says so
    lab.set_labels([(5, 5, f"label {i}", "#000000", False) for i in range(60)])
    plot.grab()
    assert lab.dropped and len(lab.placed) + len(lab.dropped) == 60
    assert shown[-1] == (len(lab.placed), 60)


def test_round_step_is_1_2_5_and_ends_for_any_number():
    from fourtle.gui.items import round_step

    assert [round_step(x) for x in (0, 1, 1.5, 2, 3, 7, 10, 11, 49, 51, 999)] == [1, 1, 2, 2, 5, 10, 10, 20, 50, 100, 1000]
    assert round_step(float("nan")) == 1 and round_step(-5) == 1
    assert round_step(float("inf")) == 10**18  # a thinning step never loops for ever
