"""A large mesh in the Mesh workspace (issue 20, item 6): picking through a grid of the elements'
boxes (the same element as a test of every element), the picture (level of detail) that replaces
a path per colour past ``IMAGE_FACES`` faces: each pixel the face at its centre, outlines of the
faces wide on screen, re-rendered for the region in view, re-coloured without a new raster.

Small meshes here (~2 k / 20 k elements, the threshold lowered): the 1 M-element mesh is
benchmarks/bench_gui.py --mesh-rows."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtGui

from fourtle.gui.views import mesh_workspace as W
from fourtle.gui.worker import wait_for


def square_mesh(area: float):
    """Shewchuk's Triangle on the unit square (quality, maximum area): points (N, 2), triangles."""
    triangle = pytest.importorskip("triangle")
    r = triangle.triangulate({"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])}, f"qa{area:.12f}")
    return np.asarray(r["vertices"], np.float64), np.asarray(r["triangles"], np.int64)


@pytest.fixture(scope="module")
def mesh20k():
    return square_mesh(7.75e-5)  # ~20 000 elements


def write_mesh(path, pts, tri):
    import meshio

    meshio.write(str(path), meshio.Mesh(pts, [("triangle", tri)]), file_format="gmsh")
    return path


def test_grid_picks_the_element_a_scan_of_every_element_picks(mesh20k):
    pts, tri = mesh20k
    assert len(tri) > 15_000
    g = W.ElementGrid(pts, tri)
    rng = np.random.default_rng(7)
    # random points, the vertices (shared by several elements: the lowest index wins), edge
    # midpoints (two elements), points just outside the square
    probes = list(rng.uniform(0, 1, (60, 2)))
    probes += list(pts[rng.choice(len(pts), 30)])
    e = tri[rng.choice(len(tri), 30)]
    probes += list((pts[e[:, 0]] + pts[e[:, 1]]) / 2)
    probes += [(-1e-9, 0.5), (0.5, 1 + 1e-9), (2.0, 2.0), (1.0, 1.0), (0.0, 0.0)]
    for x, y in probes:
        want = W.first_containing(pts, tri, float(x), float(y))
        assert W.first_containing(pts, tri, float(x), float(y), g.at(float(x), float(y))) == want
    # the faces whose boxes meet a rectangle, from the grid's cells = from every box
    lo, hi = pts[tri].min(1), pts[tri].max(1)
    for r in ((0.1, 0.2, 0.15, 0.22), (0.0, 0.0, 1.0, 1.0), (0.5, 0.5, 0.5, 0.5), (-1, -1, -0.5, 2)):
        want = np.flatnonzero((hi[:, 0] >= r[0]) & (lo[:, 0] <= r[2]) & (hi[:, 1] >= r[1]) & (lo[:, 1] <= r[3]))
        assert np.array_equal(g.in_rect(*r), want)


def _edge_functions(pts, tri, ids, qx, qy):
    """The three edge functions of triangles ``ids`` at the points, scaled to distances."""
    t = pts[tri[ids]]
    out = []
    for k in range(3):
        a, b = t[:, k], t[:, (k + 1) % 3]
        s = (b[:, 0] - a[:, 0]) * (qy - a[:, 1]) - (b[:, 1] - a[:, 1]) * (qx - a[:, 0])
        out.append(s / np.hypot(b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]))
    return np.stack(out, 1)


def test_raster_pixels_are_the_faces_at_their_centres_and_outlines_on_wide_faces(mesh20k):
    pts, tri = mesh20k
    g = W.ElementGrid(pts, tri)
    for rect, (w, h), outlined in (((0.0, 0.0, 1.0, 1.0), (120, 120), False),  # faces < 1 px
                                   ((0.3, 0.2, 0.36, 0.25), (240, 200), True)):  # faces ~25 px
        fid, edge = W.rasterize(pts, tri, g.in_rect(*rect), rect, w, h)
        assert fid.shape == (h, w) and (fid >= 0).all()  # the mesh covers the square
        jj, ii = np.mgrid[0:h, 0:w]
        qx = rect[0] + (ii.ravel() + 0.5) * (rect[2] - rect[0]) / w
        qy = rect[1] + (jj.ravel() + 0.5) * (rect[3] - rect[1]) / h
        d = _edge_functions(pts, tri, fid.ravel(), qx, qy)
        px = (rect[2] - rect[0]) / w
        tol = 1e-9 * px
        inside = (d >= -tol).all(1) | (d <= tol).all(1)
        assert inside.all(), f"{(~inside).sum()} pixels not in their face"
        assert edge.any() == outlined
        if outlined:  # an outline pixel lies on an edge of its own face (within a pixel's half-diagonal)
            near = np.abs(d[edge.ravel()]).min(1)
            assert (near <= 0.75 * px).all()
            assert 0.02 < edge.mean() < 0.3
    # a face smaller than a pixel still shows: at its centroid's pixel
    fid, _ = W.rasterize(pts, tri, np.array([5]), (0.0, 0.0, 1.0, 1.0), 10, 10)
    c = pts[tri[5]].mean(0)
    assert fid[int(c[1] * 10), int(c[0] * 10)] == 5 and (fid >= 0).sum() >= 1


@pytest.fixture
def large(monkeypatch, tmp_path):
    """A ~2 000-element mesh file, drawn as a picture (the threshold lowered to 500 faces)."""
    monkeypatch.setattr(W, "IMAGE_FACES", 500)
    pts, tri = square_mesh(8e-4)
    return write_mesh(tmp_path / "square2k.msh", pts, tri)


def _open(window, path):
    ws = window.mesh_workspace
    ws.open_path(path)
    assert wait_for(lambda: not ws.busy and ws.mesh is not None, 30000)
    assert wait_for(lambda: not ws.faces.render_pending and ws.faces.base is not None, 30000)
    return ws


def _pixel(img: QtGui.QImage, i: int, j: int) -> tuple:
    return QtGui.QColor(img.pixel(i, j)).getRgb()[:3]


def test_large_mesh_drawn_as_a_picture_that_says_so_and_zooms_in(qtbot, window, large):
    from test_mesh_workspace import click_view_point, containing

    ws = _open(window, large)
    faces = ws.faces
    assert faces.image_mode and faces.path_count() == 0
    assert ws.state.grid is not None and ws.state.grid.n == ws.mesh.n_elements  # made in the worker
    text = ws.caption.text()
    assert "as a picture" in text and "of the whole mesh" in text and "each pixel the colour of the face" in text
    # the picture's pixels are the faces' colours (the outline pixels lighter)
    base = faces.base
    img = faces._image(base)
    h, w = base.fid.shape
    inner = np.argwhere(~base.edge)
    for j, i in inner[np.linspace(0, len(inner) - 1, 5).astype(int)]:
        e = int(base.fid[j, i])
        want = QtGui.QColor(ws.face_colours[int(ws.face_bins[e])]).getRgb()[:3]
        assert _pixel(img, int(i), int(j)) == want
    # zoomed in: the region in view rendered at the screen's pixels, with outlines, said so
    ws.show_region(0.40, 0.46, 0.40, 0.46)
    qtbot.wait(1)
    ws.plot.viewport().repaint()
    assert wait_for(lambda: not faces.render_pending and faces.view is not None, 30000)
    ws.plot.viewport().repaint()
    v = faces.view
    assert faces.drawn_picture() is v and v.density > faces.base.density * W.MAGNIFY
    assert v.edge.any() and "of the region in view" in ws.caption.text()
    x0, y0, x1, y1 = v.rect
    assert x0 <= 0.40 and y0 <= 0.40 and x1 >= 0.46 and y1 >= 0.46
    # a click picks the element under it: the first whose closed triangle holds the point
    for x, y in ((0.411, 0.423), (0.45, 0.402)):
        p = click_view_point(qtbot, ws, x, y)
        assert ws.selected == containing(ws.mesh, p.x(), p.y())[0]
    assert ws.faces.highlighted


def test_recolour_and_level_change_of_a_picture(qtbot, window, large):
    ws = _open(window, large)
    faces = ws.faces
    base = faces.base
    before = faces._image(base).copy()
    ws.set_mode("K")  # new colours: the same raster (face ids), a new image
    assert faces.base is base and not faces.render_pending
    after = faces._image(base)
    assert after != before
    j, i = np.argwhere(~base.edge)[len(base.fid) * 7]
    want = QtGui.QColor(ws.face_colours[int(ws.face_bins[int(base.fid[j, i])])]).getRgb()[:3]
    assert _pixel(after, int(i), int(j)) == want
    # level 1: the refined faces (4 per element) drawn, as a picture of them
    ws.set_mode("alpha_now_deg")
    ws.set_level(1)
    assert wait_for(lambda: not ws.busy and ws.shown_level == 1, 30000)
    assert ws.refined is not None and faces.image_mode
    assert wait_for(lambda: not faces.render_pending and faces.base is not None, 30000)
    assert faces.base is not base and int(faces.base.fid.max()) >= ws.mesh.n_elements  # faces of level 1
    assert "level 1 drawn" in ws.caption.text() and "as a picture" in ws.caption.text()


def test_small_meshes_keep_their_paths(qtbot, window, tmp_path):
    pts, tri = square_mesh(8e-4)
    ws = _open_paths(window, write_mesh(tmp_path / "small.msh", pts, tri))
    assert not ws.faces.image_mode and ws.faces.path_count() > 0 and "as a picture" not in ws.caption.text()


def _open_paths(window, path):
    ws = window.mesh_workspace
    ws.open_path(path)
    assert wait_for(lambda: not ws.busy and ws.mesh is not None, 30000)
    return ws
