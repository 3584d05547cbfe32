"""What a drag draws to keep up with the mouse, checked as behaviour (speed is measured in
benchmarks/bench_gui.py): the mesh view paints a cached picture of the mesh during a drag (the
same mesh: same colours, same level), made once and not on every move, and the exact picture
once the pointer rests (``MeshView.settle``, called here directly rather than by its timer) or
the drag ends; the labels' batched placement places exactly what the one-label-at-a-time
reference places."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtCore, QtGui

from fourtle import Triangle, preset
from fourtle.core.raster import locate
from fourtle.gui import items
from fourtle.gui.views import mesh_view as M


@pytest.fixture
def view(mesh_view_of):
    return lambda triangle, level, size=(520, 360): mesh_view_of(triangle, level, size)


def shot(mv) -> np.ndarray:
    img = mv.plot.grab().toImage().convertToFormat(QtGui.QImage.Format.Format_RGB32)
    a = np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine() // 4, 4)
    return a[:, :img.width(), :3].astype(np.int16).copy()


def circle(doc, r=0.004):
    x, y = doc.triangle.vertices[2]
    return [(x + r * np.cos(t), y + r * np.sin(t)) for t in np.linspace(0, 2 * np.pi, 9)[1:]]


def test_a_vector_drag_paints_one_cached_picture_of_the_same_mesh_and_the_exact_one_when_it_rests(view):
    mv = view(preset("T1"), 6)
    doc = mv.doc
    assert mv.mode == "vector" and not mv.item.raster
    doc.begin_drag(2)
    pts = circle(doc)
    doc.drag_to(2, pts[0])
    first = shot(mv)
    assert mv.item.raster and mv.item.raster_renders == 1 and mv.item.raster_size() is not None
    for p in pts[1:]:
        doc.drag_to(2, p)
        drag = shot(mv)
    # one picture for the whole drag: moving the triangle does not paint its 4,096 faces again
    assert mv.item.raster_renders == 1 and mv.drawn_level == 6 and mv.mode == "vector"
    assert not np.array_equal(first, drag)  # ... yet it follows the triangle
    mv.settle()  # the pointer rests: the faces' paths themselves
    assert mv.settled and not mv.item.raster
    exact = shot(mv)
    # the cached picture is the same mesh: the same colours at most pixels, the differences a
    # pixel wide along edges (the picture is resampled through the triangle's map), and each
    # colour covering the same share of the picture
    differ = np.abs(drag - exact).max(axis=2) > 40
    assert 0 < differ.mean() < 0.12
    def shares(a):
        cols, n = np.unique(a.reshape(-1, 3), axis=0, return_counts=True)
        return {tuple(c): k / a.shape[0] / a.shape[1] for c, k in zip(cols, n) if k > 0.01 * n.sum()}
    ds, es = shares(drag), shares(exact)
    assert len(es) >= 5 and set(ds) == set(es)  # white, the class colours
    assert all(abs(ds[c] - es[c]) < 0.02 for c in es)
    # the next move draws the cached picture again, without making it anew
    doc.drag_to(2, pts[0])
    assert mv.item.raster and not mv.settled and mv.item.raster_renders == 1
    doc.end_drag()
    assert not mv.item.raster
    end = shot(mv)
    fresh = view(doc.triangle, 6)
    assert np.array_equal(end, shot(fresh))  # what the drag leaves is the view's own picture


def class_near(a, level: int, x: float, y: float) -> int:
    """The class of the face holding ``(x, y)``, -1 outside or on an edge (a point a hair's
    breadth away in another face: either is right; the picture of the unit square puts pixel
    centres on the grid's lines)."""
    v = np.asarray(a.triangle.vertices, np.float64)
    eps = 1e-9 * float(np.ptp(v, axis=0).max())
    labels = locate(a.triangle, a.orbit, level, [x, x + eps, x - eps, x, x], [y, y, y, y + eps, y - eps]).labels
    return int(labels[0]) if len(set(labels.tolist())) == 1 else -1


def test_an_image_drag_computes_the_picture_of_the_unit_square_once_and_pixels_are_exact(view, monkeypatch):
    mv = view(preset("T4"), 8)
    doc = mv.doc
    calls = []
    real = M.locate
    monkeypatch.setattr(M, "locate", lambda *a, **k: calls.append(1) or real(*a, **k))
    doc.begin_drag(2)
    x, y = doc.triangle.vertices[2]
    for i in range(1, 6):
        doc.drag_to(2, (x + 0.001 * i, y - 0.0005 * i))
    assert mv.mode == "image" and mv.drawn_level == 8
    assert len(calls) == 1  # the faces stayed (the same topology): one picture for the drag
    a = doc.analysis
    img = mv.image.image
    H, W = img.shape[:2]
    rgba = M._class_rgba(a.K)
    checked = 0
    # a grid of places: the picture's resolution follows the measured cost of a pixel (the
    # machine's load), and at a low one outlines cover more of a few fixed places
    for fx in np.linspace(0.02, 0.98, 40):
        for fy in np.linspace(0.02, 0.98, 40):
            i, j = int(fy * H), int(fx * W)
            at = mv.image.mapToParent(QtCore.QPointF(j + 0.5, i + 0.5))  # through the triangle's map
            cls = class_near(a, 8, at.x(), at.y())
            if cls < 0 or mv.outline_mask is not None and mv.outline_mask[i, j]:
                continue
            assert tuple(img[i, j]) == tuple(rgba[cls]), (fx, fy)
            checked += 1
    assert checked >= 30
    mv.settle()  # the pointer rests: the visible region at full resolution, as outside a drag
    assert mv.render_scale == 1.0 and len(calls) == 2
    assert mv.image.mapRectToParent(mv.image.boundingRect()).isValid()
    doc.end_drag()  # the view is framed exactly again: what is drawn is the view's own picture
    fresh = view(doc.triangle, 8)
    assert np.array_equal(fresh.image.image, mv.image.image)


def test_a_partition_drag_paints_from_the_cached_picture_too(view):
    mv = view(preset("T1"), 4)
    doc = mv.doc
    doc.set_partition("bisection")
    doc.begin_drag(2)
    for p in circle(doc):
        doc.drag_to(2, p)
    assert mv.item.raster and mv.item.raster_renders <= 2
    mv.settle()
    assert not mv.item.raster
    doc.end_drag()
    assert not mv.item.raster


def test_the_settle_timer_is_restarted_by_every_move_and_stopped_by_the_end_of_the_drag(view, qtbot):
    mv = view(preset("T1"), 6)
    doc = mv.doc
    doc.begin_drag(2)
    doc.drag_to(2, circle(doc)[0])
    assert mv._settle_timer.isActive() and mv._settle_timer.interval() == items.REST_MS
    qtbot.waitUntil(lambda: mv.settled, timeout=1500)  # the pointer rested
    assert not mv.item.raster
    doc.drag_to(2, circle(doc)[1])
    assert mv._settle_timer.isActive() and not mv.settled
    doc.end_drag()
    assert not mv._settle_timer.isActive()


def placements(lab) -> tuple:
    return ([b.getRect() for b in lab.placed], list(lab.placed_texts), list(lab.dropped),
            [(ln.x1(), ln.y1(), ln.x2(), ln.y2()) for ln in lab.leaders])


def both_placements(monkeypatch, lab, plot) -> list:
    """``lab``'s placements as the batched and the reference placement paint them, in that order."""
    got = []
    for batched in (True, False):
        monkeypatch.setattr(items.LabelsItem, "batched", batched)
        plot.grab()
        got.append(placements(lab))
    return got


@pytest.mark.parametrize("vertices", [None, [(0.0, 0.0), (1.0, 0.0), (1 / 2000, 1 / 2000)]])
def test_batched_label_placement_places_what_the_reference_places(window, monkeypatch, vertices):
    doc = window.doc
    if vertices is not None:
        doc.set_triangle(Triangle.from_vertices(vertices))
    labels = [window.strip_view._labels, window.evolution_view._labels]
    plots = [window.strip_view.plot, window.evolution_view.plot]
    compared = 0

    def check():
        nonlocal compared
        for lab, plot in zip(labels, plots):
            got = both_placements(monkeypatch, lab, plot)
            assert got[0] == got[1]
            assert got[0][0] or got[0][2]  # something was placed or dropped
            compared += 1

    check()  # outside a drag: the tidy leaders
    doc.begin_drag(2)
    x, y = doc.triangle.vertices[2]
    for i in range(3):
        doc.drag_to(2, (x + 0.002 * i * y, y + 0.001 * i * y))
        check()  # during one: the nearest free place
    doc.end_drag()
    assert compared == 8


def test_spots_marked_one_by_one_cover_the_cells_the_box_filter_covers(qtbot, monkeypatch):
    import pyqtgraph as pg

    plot = pg.PlotWidget()
    qtbot.addWidget(plot)
    plot.resize(300, 200)
    plot.show()
    vb = plot.getViewBox()
    vb.setRange(xRange=(0, 10), yRange=(0, 10), padding=0)
    rng = np.random.default_rng(3)
    # spots inside, on the edges and just outside the view, of two sizes
    sc = pg.ScatterPlotItem(x=rng.uniform(-1, 11, 60), y=rng.uniform(-1, 11, 60), size=rng.choice([5, 11], 60))
    vb.addItem(sc)
    lab = items.LabelsItem()
    vb.addItem(lab)
    plot.grab()
    t = sc.itemTransform(lab)[0] * vb.childGroup.sceneTransform() * QtGui.QTransform()
    view = QtCore.QRectF(0, 0, 300, 200)
    one = lab._marker_cells(sc, t, view, 102, 69)
    monkeypatch.setattr(items, "SPOTS_ONE_BY_ONE", -1)
    boxed = lab._marker_cells(sc, t, view, 102, 69)
    assert one.any() and np.array_equal(one, boxed)


@pytest.mark.parametrize("quick", [False, True])
@pytest.mark.parametrize("drop", [False, True])
def test_batched_placement_of_crowded_labels_is_the_reference_placement(qtbot, monkeypatch, quick, drop):
    import pyqtgraph as pg

    plot = pg.PlotWidget()
    qtbot.addWidget(plot)
    plot.resize(320, 220)
    plot.show()
    vb = plot.getViewBox()
    vb.setRange(xRange=(0, 10), yRange=(0, 10), padding=0)
    line = items.Curve([0, 10, 3], [1, 9, 0], pen=pg.mkPen("k", width=2))
    vb.addItem(line)
    lab = items.LabelsItem(9.0, centred=True)
    lab.avoid([line])
    lab.drop, lab.quick = drop, quick
    vb.addItem(lab)
    rng = np.random.default_rng(7)
    # crowded: most places of a label are taken by the labels placed before it
    lab.set_labels([(float(x), float(y), f"t{i}", "#000000", i % 3 == 0)
                    for i, (x, y) in enumerate(rng.normal(5, 1.2, (40, 2)))] + [(np.inf, 1.0, "far", "#000000", False)])
    got = both_placements(monkeypatch, lab, plot)
    assert got[0] == got[1]
    assert len(got[0][0]) >= 15 and "far" in got[0][2] and (got[0][3] or quick)
    assert (len(got[0][2]) > 1) == drop  # crowded enough that some find no free place


def test_a_cheap_mesh_is_painted_exactly_during_a_drag(view):
    mv = view(preset("T1"), 3)  # 64 faces: their edges are a few thousand pixels
    doc = mv.doc
    doc.begin_drag(2)
    for p in circle(doc)[:3]:
        doc.drag_to(2, p)
        live = shot(mv)
    assert mv.item.raster and mv.item.raster_renders == 0 and mv.item.raster_size() is None
    mv.settle()
    assert np.array_equal(shot(mv), live)  # the paths themselves all along


def test_zoomed_in_past_the_pictures_size_a_drag_paints_the_paths(view):
    mv = view(preset("T1"), 6)
    doc = mv.doc
    v = np.asarray(doc.triangle.vertices)
    c = v.mean(axis=0)
    w, h = np.ptp(v, axis=0) / 40
    mv.zoom_to(c[0] - w, c[1] - h, c[0] + w, c[1] + h)  # the unit square is ~10,000 px on screen
    doc.begin_drag(2)
    for p in circle(doc, 0.0005)[:3]:
        doc.drag_to(2, p)
        shot(mv)
    assert mv.item.raster and mv.item.raster_renders == 0
