"""The uniformly refined mesh at the current level, drawn truthfully.

* A flat triangle fills its view: by default it is drawn in an affine view, stretched across
  its longest side until its bounding box fills the plot, and the picture says so (the factor,
  and an inset with the true shape).  "true shape" (one click) draws it at equal aspect; fat
  triangles are always drawn at equal aspect.
* The chosen level is the level drawn, during a drag too.  Up to :data:`VECTOR_LEVEL` the faces
  are polygons (one path per class); finer, every pixel is coloured by the class of the face that
  holds it (:func:`fourtle.core.raster.locate`, exact at any level).  During a drag the image may
  be computed at a lower resolution to keep up with the mouse (the caption says so).
* During a drag the mesh is drawn from a picture of it in grid coordinates, moved by the
  triangle's affine map (a drag keeps the faces and their classes: :func:`.mesh.topology_key`):
  a vector mesh costly to fill is painted once into an image, the pixel levels compute one image
  of the whole triangle, each anew only when the faces change.  The same mesh, the same colours,
  the same level; once the pointer rests (:meth:`MeshView.settle`) or the drag ends, the exact
  picture.
* Outlines are chosen by the size of a face on screen (:func:`fourtle.core.raster.outline_level`),
  not by level: faces at least ~6 px across get them, so zooming in brings them back.
* Colour by class or by the class's smallest angle (a colour bar in degrees on the picture).
* Wheel / drag zoom into the mesh; the image is re-rendered for the visible region at full
  pixel resolution (a magnifier).  Double-click fits the triangle again.
* Under a partition other than 4T-LE (the document's, :attr:`Document.partition`) the refined
  triangle of :func:`fourtle.core.partition_mesh.refine_partition` is drawn as polygons coloured
  by class (the kernel's numbering, the same palette): at the document's level, or at the finest
  level with at most :data:`PARTITION_FACES` faces (:data:`PARTITION_DRAG_FACES` while dragging),
  the caption saying which.  LE bisection and n-section meshes are not conforming: the faces are
  drawn as they are, each outlined (when the outlines leave the picture legible), so a vertex
  inside a neighbour's edge shows as the T it is.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import time

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtGui, QtWidgets

from ...core.errors import FourtleError
from ...core.mesh import Mesh, grid_coordinates, refine, topology_key
from ...core.partition import FOUR_T_LE
from ...core.partition_mesh import can_mesh, grid_points, refine_partition
from ...core.partition_mesh import topology_key as partition_topology
from ...core.raster import MAX_ID_LEVEL, locate, outline_ink, outline_level, outline_level_by_ink
from ...core.sequence import angle_decimals
from .. import style
from ..document import MAX_LEVEL, Document
from ..items import REST_MS, Caption, Curve, DragDeferral, StaleBadge, equal_aspect_plot, frame, safe_range, set_text

#: Finest level the play button steps to and a mesh file is written at (4^9 = 262,144 faces).
MAX_DRAWN_LEVEL = 9
#: Up to this level faces are vector polygons (4^6 = 4,096 faces paint in a few ms); finer, an image.
VECTOR_LEVEL = 6
#: ... and only while their faces are at least this many pixels across on screen
MIN_VECTOR_FACE_PX = 1.5
#: During a drag an image frame should cost at most this long; its resolution is lowered to fit.
DRAG_BUDGET_S = 0.018
#: ... but never below this fraction of the screen resolution (per side).
MIN_DRAG_SCALE = 0.25
#: During a drag the mesh is painted from a picture of it in grid coordinates, drawn through the
#: triangle's affine map (:class:`MeshItem`'s raster); that picture is made again when the
#: resolution it needs on screen leaves this range of the one it has (per side) ...
RASTER_SLACK = (0.8, 1.25)
#: ... and is at most this many pixels per side (zoomed in further: the paths).  Only a costly
#: paint is replaced by it: one whose faces' edges are longer on screen than this many pixels in
#: all (√faces × the triangle's perimeter; filling antialiased faces costs by the pixels their
#: edges cross: T1's 4,096 faces stretched across a 336×392 view are ~80,000 px, 24 ms, where a
#: level-4 mesh is a few ms)
MAX_RASTER_PX = 2048
RASTER_EDGE_PX = 30_000
#: During a drag the vertical stretch of a flat triangle is kept while the exact one stays
#: within this fraction of it.
RATIO_SLACK = 0.25
#: Triangles flatter than this (height / width of the bounding box) are stretched unless
#: "true shape" is ticked ...
FLAT = 1 / 4
#: ... when that makes them at least this much taller on screen ...
MIN_STRETCH = 1.5
#: ... to fill the view (before the view is laid out: to this height / width), but not past this
#: height / width (a narrow view)
STRETCHED = 1 / 4
MAX_STRETCHED = 2.0
#: Room around a stretched triangle, in pixels (it fills the rest of the view)
STRETCH_MARGIN_PX = 3.0
#: Faces at least this many pixels across get outlines (vector faces) ...
OUTLINE_PIXELS = 6.0
#: ... and in a pixel picture, where an outline is one whole pixel of its own colour
IMAGE_OUTLINE_PIXELS = 10.0
#: ... and only while the outlines (1 px pens) cover at most this share of the picture (vector
#: faces: a half-transparent pen; pixels: an opaque grey) ...
MAX_INK = 0.2
IMAGE_MAX_INK = 0.2
#: ... measured on this level's faces (finer levels double it)
INK_LEVEL = 5
#: Colour modes
COLOUR_BY = ("class", "smallest-angle")
#: Classes listed in the key drawn on the picture
KEY_ROWS = 12
_OUTLINE_RGBA = (25, 25, 25, 200)
#: the one colour of outline pixels in a pixel picture: a grey, so that no pixel shows a colour
#: that is neither a class nor an outline (a blend of blue and yellow reads as a class of olive)
IMAGE_OUTLINE_RGB = (70, 70, 70)
#: the triangle's own outline: black, or a thin grey where the triangle is a few pixels tall
#: (a 2 px black pen over a sliver paints the whole mesh black)
THIN_OUTLINE_PX = 6.0
_FADED_ALPHA = 55
#: A partition other than 4T-LE is drawn as polygons at the finest level <= the document's with
#: at most this many faces (LE bisection level 14, trisection 8, 4-section 7) ...
PARTITION_FACES = 16_384
#: ... and while a vertex is dragged at most this many (bisection level 11, trisection 6): a
#: bisection drag then costs no more than a 4T-LE drag at level 6 (benchmarks/mesh_view_drag_partition.py)
PARTITION_DRAG_FACES = 2_048


def partition_of(a):
    """The partition an analysis is of (4T-LE's :class:`~fourtle.core.analysis.Analysis` has none)."""
    return getattr(a, "partition", FOUR_T_LE)


def partition_level(pieces: int, level: int, faces: int) -> int:
    """The finest level ``<= level`` whose ``pieces^m`` faces are at most ``faces`` (at least 0)."""
    m = 0
    while m < level and pieces ** (m + 1) <= faces:
        m += 1
    return m


def _class_rgba(n: int) -> np.ndarray:
    """``(n, 4)`` uint8 colours of classes ``0 … n-1`` (style.class_color)."""
    have = _class_rgba.cache
    if have.shape[0] < n:
        extra = [style.class_color(j).getRgb() for j in range(have.shape[0], n)]
        _class_rgba.cache = have = np.vstack([have, np.array(extra, np.uint8).reshape(-1, 4)])
    return have[:n]


_class_rgba.cache = np.zeros((0, 4), np.uint8)


def colormap() -> pg.ColorMap:
    """viridis, the colours of the smallest angle: read (pyqtgraph parses it from a file, ~17 M
    instructions) when first asked for, not when the module is imported (issue 20 item 8)."""
    cm = colormap.cache
    if cm is None:
        cm = colormap.cache = pg.colormap.get("viridis")
    return cm


colormap.cache = None


def __getattr__(name: str):
    if name == "_COLORMAP":  # the module's old constant, for code that reads it
        return colormap()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class MeshItem(pg.GraphicsObject):
    """All faces of a mesh as one path per colour, plus the outlines of a (coarser) level.

    Its shape is its bounding box, so hover and click hit-tests never walk the paths.

    With :attr:`raster` on (the view sets it during a drag) paths built on grid coordinates (see
    :meth:`set_mesh`) are painted once into an image of the unit square, at the resolution they
    have on screen, and each paint draws that image through the triangle's affine map: a drag
    moves the triangle without changing its faces, and filling thousands of antialiased faces
    stretched across the view was most of a move.  The image is made again when the paths, the
    colours, the selection or the resolution needed (beyond :data:`RASTER_SLACK`) change.  A
    cheap paint (faces' edges under :data:`RASTER_EDGE_PX` on screen) stays exact.  With it off
    (the drag settled, or ended) the paths are painted exactly.
    """

    def __init__(self):
        super().__init__()
        self._paths: list[tuple[int, QtGui.QPainterPath]] = []
        self._colours: dict[int, QtGui.QColor] = {}
        self._outlines = QtGui.QPainterPath()
        self._rect = QtCore.QRectF()
        self._selected = -1
        self._transform: QtGui.QTransform | None = None
        self.raster = False
        self._raster: QtGui.QImage | None = None  # the unit square's picture while raster is on
        self.raster_renders = 0  # pictures made (tests: a drag makes one, not one per move)
        self.faces = 0

    def set_mesh(self, mesh: Mesh | None, colours: dict[int, QtGui.QColor] | None = None,
                 outlines: Mesh | None = None, unit: tuple | None = None,
                 transform: QtGui.QTransform | None = None) -> None:
        """Draw ``mesh`` (faces by class) and the faces of ``outlines``.

        With ``unit = (points, outline_points)`` the paths are built on those points instead (the
        grid coordinates of :func:`.mesh.grid_coordinates`) and painted through ``transform``,
        which maps them onto the triangle: a drag then moves the paths with :meth:`set_transform`
        while the faces stay the same (:func:`.mesh.topology_key`).
        """
        self.prepareGeometryChange()
        self._paths = []
        self._colours = colours or {}
        self._outlines = QtGui.QPainterPath()
        self._transform = transform if unit is not None else None
        self._raster = None
        self.faces = 0
        if mesh is None:
            self._rect = QtCore.QRectF()
            self.update()
            return
        pts, opts = unit if unit is not None else (mesh.points, None if outlines is None else outlines.points)
        labels = mesh.labels
        # refine() keeps faces grouped by class; the boundaries are where the label changes
        cuts = np.flatnonzero(np.diff(labels)) + 1
        starts = np.concatenate([[0], cuts])
        ends = np.concatenate([cuts, [labels.size]])
        for s, e in zip(starts, ends):
            self._paths.append((int(labels[s]), _faces_path(pts, mesh.faces[s:e])))
        self.faces = len(mesh.faces)
        if outlines is not None:
            self._outlines = _faces_path(opts, outlines.faces)
        self._rect = _points_rect(mesh.points)
        self.update()

    def set_transform(self, transform: QtGui.QTransform, points: np.ndarray) -> None:
        """Move the paths built on unit points (see :meth:`set_mesh`) onto another triangle,
        ``points`` its vertices (the bounding box)."""
        self.prepareGeometryChange()
        self._transform = transform
        self._rect = _points_rect(points)
        self.update()

    def set_colours(self, colours: dict[int, QtGui.QColor]) -> None:
        if _rgba_of(colours) != _rgba_of(self._colours):
            self._raster = None
        self._colours = colours
        self.update()

    def set_selected(self, j: int) -> None:
        if j != self._selected:
            self._raster = None
            self._selected = j
            self.update()

    def set_raster(self, on: bool) -> None:
        """Paint from the cached picture (on) or the paths themselves (off); see the class."""
        if on != self.raster:
            self.raster = on
            self.update()

    def raster_size(self) -> tuple[int, int] | None:
        """Width and height of the cached picture, None when there is none."""
        r = self._raster
        return None if r is None else (r.width(), r.height())

    def has_outlines(self) -> bool:
        return not self._outlines.isEmpty()

    def export_complexity(self) -> int:
        return sum(p.elementCount() for _, p in self._paths) + self._outlines.elementCount()

    def boundingRect(self) -> QtCore.QRectF:  # noqa: N802
        return self._rect

    def shape(self) -> QtGui.QPainterPath:
        p = QtGui.QPainterPath()
        p.addRect(self._rect)
        return p

    def paint(self, p: QtGui.QPainter, *_):
        if self._transform is not None:
            p.save()
            p.setTransform(self._transform, True)
            try:
                if not (self.raster and self._paint_raster(p)):
                    self._paint(p)
            finally:
                p.restore()
        else:
            self._paint(p)

    def _paint_raster(self, p: QtGui.QPainter) -> bool:
        """Draw the picture of the unit square (made anew when needed) through the painter's
        transform (grid coordinates to the device); False when it cannot (a degenerate map)."""
        t = p.transform()
        o, a, b = t.map(QtCore.QPointF(0, 0)), t.map(QtCore.QPointF(1, 0)), t.map(QtCore.QPointF(0, 1))
        sides = [math.hypot(q.x() - r.x(), q.y() - r.y()) for q, r in ((a, o), (b, o), (a, b))]
        if not all(math.isfinite(n) and n >= 1.0 for n in sides[:2]):
            return False
        if math.sqrt(self.faces) * sum(sides) <= RASTER_EDGE_PX or max(sides[:2]) > MAX_RASTER_PX:
            return False  # cheap enough, or zoomed in past the picture's size: the paths themselves
        need = [math.ceil(n) for n in sides[:2]]
        r = self._raster
        lo, hi = RASTER_SLACK
        if r is None or not all(lo * have <= want <= hi * have for want, have in zip(need, (r.width(), r.height()))):
            r = self._raster = self._render_raster(*need, p.renderHints())
        p.save()
        p.setRenderHint(QtGui.QPainter.RenderHint.SmoothPixmapTransform, False)
        p.setTransform(QtGui.QTransform.fromScale(1.0 / r.width(), 1.0 / r.height()), True)
        p.drawImage(QtCore.QPointF(0, 0), r)
        p.restore()
        return True

    def _render_raster(self, w: int, h: int, hints) -> QtGui.QImage:
        img = QtGui.QImage(w, h, QtGui.QImage.Format.Format_ARGB32_Premultiplied)
        img.fill(QtCore.Qt.GlobalColor.transparent)
        qp = QtGui.QPainter(img)
        try:
            qp.setRenderHints(hints)
            qp.setTransform(QtGui.QTransform.fromScale(w, h))
            self._paint(qp)
        finally:
            qp.end()
        self.raster_renders += 1
        return img

    def _paint(self, p: QtGui.QPainter) -> None:
        fade = any(j == self._selected for j, _ in self._paths)
        p.setPen(QtGui.QPen(QtCore.Qt.PenStyle.NoPen))
        for j, path in self._paths:
            c = QtGui.QColor(self._colours.get(j, style.class_color(j)))
            if fade and j != self._selected:
                c.setAlpha(_FADED_ALPHA)  # the selected class stands out, the others stay legible
            p.setBrush(QtGui.QBrush(c))
            p.drawPath(path)
        if not self._outlines.isEmpty():
            p.setBrush(QtCore.Qt.BrushStyle.NoBrush)
            p.setPen(pg.mkPen(*_OUTLINE_RGBA[:3], 150, width=1, cosmetic=True))
            p.drawPath(self._outlines)


def _rgba_of(colours: dict[int, QtGui.QColor]) -> dict[int, int]:
    return {j: c.rgba() for j, c in colours.items()}


def _colour_groups(labels: np.ndarray, present: np.ndarray, rgba: np.ndarray, selected: int):
    """The faces grouped by colour, one path each: ``(order, group of each face in that order,
    {group: QColor}, the selected class's group or -1)``.  Classes of one colour share a path
    (the palette has ~300 colours: an n-section's thousands of classes would be thousands of
    paths to build and paint); the selected class gets a group of its own, so that it alone stands
    out."""
    if not present.size:
        return np.zeros(0, np.int64), np.zeros(0, np.int32), {}, -1
    uniq, inv = np.unique(np.asarray(rgba, np.uint8), axis=0, return_inverse=True)
    lut = np.zeros(int(present.max()) + 1, np.int64)
    lut[present] = inv.ravel()
    sel_group = -1
    if 0 <= selected < lut.size and present[np.searchsorted(present, selected) % present.size] == selected:
        sel_group = len(uniq)
        uniq = np.vstack([uniq, rgba[np.searchsorted(present, selected)][None]])
        lut[selected] = sel_group
    g = lut[labels]
    order = np.argsort(g, kind="stable")
    colours = {i: QtGui.QColor(*map(int, c)) for i, c in enumerate(uniq)}
    return order, g[order].astype(np.int32), colours, sel_group


def _points_rect(pts: np.ndarray) -> QtCore.QRectF:
    pts = np.asarray(pts, np.float64)
    lo, hi = pts.min(0), pts.max(0)
    with np.errstate(all="ignore"):  # near the float limits a width overflows: clamp it
        wh = np.minimum(hi - lo, 1e300)
    return QtCore.QRectF(lo[0], lo[1], wh[0], wh[1])


def _unit_transform(vertices) -> QtGui.QTransform | None:
    """The affine map of grid coordinates ``(s, t)`` onto the triangle (``v0 + s·(v1 − v0) +
    t·(v2 − v0)``), or None where its terms overflow (coordinates near ±1e308)."""
    v = np.asarray(vertices, np.float64)
    with np.errstate(all="ignore"):
        e1, e2 = v[1] - v[0], v[2] - v[0]
    if not (np.isfinite(e1).all() and np.isfinite(e2).all()):
        return None
    return QtGui.QTransform(e1[0], e1[1], e2[0], e2[1], v[0, 0], v[0, 1])


def _faces_path(points: np.ndarray, faces: np.ndarray) -> QtGui.QPainterPath:
    idx = np.concatenate([faces, faces[:, :1]], axis=1).ravel()
    conn = np.ones((len(faces), 4), np.int32)
    conn[:, 3] = 0  # each triangle is its own closed subpath
    return pg.arrayToQPath(points[idx, 0], points[idx, 1], connect=conn.ravel(), finiteCheck=False)


class PictureNotes(pg.GraphicsObject):
    """What the picture itself must say, drawn in the view box's pixels: a note on a stretched
    picture (its factor, and an inset with the true shape) in a corner the triangle leaves free,
    and a key at the top right (the classes, or a colour bar in degrees)."""

    PAD = 6

    def __init__(self, vb: pg.ViewBox):
        super().__init__()
        self.setParentItem(vb)
        self.setZValue(1e6)
        self._vb = vb
        self.note = ""
        self.rows: list[tuple[QtGui.QColor, str]] = []
        self.bar: tuple[float, float] | None = None  # colour bar from, to (degrees)
        self.show_key = False
        self.below = False
        self.anchor: tuple[float, float] | None = None
        #: the triangle's vertices (view coordinates): drawn in true shape in the note's inset,
        #: and the note is placed where it covers none of it
        self.vertices: np.ndarray | None = None
        self._font = QtGui.QFont()
        self._font.setPointSizeF(9)
        vb.sigResized.connect(self._resized)

    def _resized(self, *_):
        self.prepareGeometryChange()
        self.update()

    def set_content(self, note: str, rows, bar, show_key: bool, vertices=None) -> None:
        v = None if vertices is None else np.asarray(vertices, np.float64)
        same_v = (v is None) == (self.vertices is None) and (v is None or np.array_equal(v, self.vertices))
        if (note, rows, bar, show_key) != (self.note, self.rows, self.bar, self.show_key) or not same_v:
            self.note, self.rows, self.bar, self.show_key, self.vertices = note, rows, bar, show_key, v
            self.update()

    #: the inset's width as shares of the view's, tried in turn until the note fits a free corner
    INSET_SHARES = (0.3, 0.22, 0.15)
    INSET_LABEL = "true shape:"

    def note_size(self, share: float | None = None) -> tuple[float, float, float, float]:
        """Width and height of the note's box and the width and height of its inset (pixels)."""
        fm = QtGui.QFontMetricsF(self._font)
        lh = fm.lineSpacing()
        W, H = self._vb.width(), self._vb.height()
        w = fm.horizontalAdvance(self.note) + 2 * self.PAD
        if self.vertices is None:
            return w, lh + self.PAD, 0.0, 0.0
        iw = min(max((self.INSET_SHARES[0] if share is None else share) * W, 60.0), 260.0)
        ext = np.ptp(self.vertices, axis=0)
        ih = 0.0
        if ext[0] > 0 and ext[1] > 0:
            ih = iw * ext[1] / ext[0]
            if ih > 0.3 * H:  # a tall triangle: its inset is fitted by height
                iw, ih = 0.3 * H * ext[0] / ext[1], 0.3 * H
        w = max(w, iw + 2 * self.PAD, fm.horizontalAdvance(self.INSET_LABEL) + 2 * self.PAD)
        return w, 2 * lh + max(ih, 1.0) + self.PAD + 4, iw, ih

    def _note_place(self) -> tuple[QtCore.QRectF, float]:
        """The note's box (view box pixels) and its inset's share: the first corner (top right,
        top left, bottom right, bottom left; then beside or under the key) where it covers
        neither the triangle nor the key, with the widest inset that fits there."""
        tri = QtGui.QPainterPath()
        if self.vertices is not None:
            tri.addPolygon(QtGui.QPolygonF([self._vb.mapFromView(QtCore.QPointF(*map(float, p)))
                                            for p in self.vertices]))
            tri.closeSubpath()
        key = self.key_rect()
        r = self._vb.boundingRect()
        first = None
        for share in self.INSET_SHARES:
            w, h, _, _ = self.note_size(share)
            corners = [QtCore.QRectF(r.right() - w - 2, r.top() + 2, w, h),
                       QtCore.QRectF(r.left() + 2, r.top() + 2, w, h),
                       QtCore.QRectF(r.right() - w - 2, r.bottom() - h - 2, w, h),
                       QtCore.QRectF(r.left() + 2, r.bottom() - h - 2, w, h)]
            if not key.isEmpty():  # beside the key or under it, where a corner is the key's
                corners += [QtCore.QRectF(key.left() - w - 4, r.top() + 2, w, h),
                            QtCore.QRectF(r.right() - w - 2, key.bottom() + 4, w, h)]
            first = first or (corners[1], share)
            for c in corners:
                if not tri.intersects(c) and not c.intersects(key):
                    return c, share
        return first

    def note_rect(self) -> QtCore.QRectF:
        """Where the note is drawn (view box pixels); empty when there is none."""
        return self._note_place()[0] if self.note else QtCore.QRectF()

    def key_width(self) -> float:
        fm = QtGui.QFontMetricsF(self._font)
        if self.bar is not None:
            return 14 + 6 + fm.horizontalAdvance("179.999°") + 2 * self.PAD
        if not self.rows:
            return 0.0
        return 16 + max(fm.horizontalAdvance(t) for _, t in self.rows) + 2 * self.PAD

    def key_height(self) -> float:
        fm = QtGui.QFontMetricsF(self._font)
        lh = fm.lineSpacing()
        if self.bar is not None:
            return min(120.0, max(60.0, self._vb.height() - 4 * lh)) + 2 * lh + 2 * self.PAD
        return len(self.rows) * lh + 2 * self.PAD if self.rows else 0.0

    def key_rect(self) -> QtCore.QRectF:
        """Where the key is drawn (view box pixels); empty when there is none.  A colour bar sits
        at the top right; a list of classes at the top right or, below a wide flat triangle, at the
        bottom left (:attr:`below`)."""
        if not (self.show_key or self.bar is not None) or (self.bar is None and not self.rows):
            return QtCore.QRectF()
        w, h = self.key_width(), self.key_height()
        r = self._vb.boundingRect()
        if self.anchor is not None:  # beside the framed triangle (view coordinates)
            p = self._vb.mapFromView(QtCore.QPointF(*self.anchor))
            x = min(max(p.x() + 4, r.left() + 2), r.right() - w - 2)
            y = min(max(p.y() + (4 if self.below else 0), r.top() + 2), r.bottom() - h - 2)
            return QtCore.QRectF(x, y, w, h)
        return QtCore.QRectF(r.right() - w - 2, r.top() + 2, w, h)

    def boundingRect(self) -> QtCore.QRectF:  # noqa: N802
        return self._vb.boundingRect()

    def paint(self, p: QtGui.QPainter, *_):
        p.setFont(self._font)
        fm = QtGui.QFontMetricsF(self._font)
        lh = fm.lineSpacing()
        box = QtGui.QColor(255, 255, 255, 225)
        if self.note:
            self._paint_note(p, fm, box)
        r = self.key_rect()
        if r.isEmpty():
            return
        p.setPen(pg.mkPen(120, 120, 120))
        p.setBrush(box)
        p.drawRect(r)
        x, y = r.left() + self.PAD, r.top() + self.PAD
        p.setPen(QtGui.QColor(0, 0, 0))
        if self.bar is not None:
            lo, hi = self.bar
            p.drawText(QtCore.QPointF(x, y + fm.ascent()), "α (°)")
            top, bottom = y + lh + 4, r.bottom() - self.PAD - lh
            grad = QtGui.QLinearGradient(0, bottom, 0, top)
            for s in np.linspace(0, 1, 9):
                grad.setColorAt(float(s), colormap().map(float(s), mode="qcolor"))
            p.setPen(QtCore.Qt.PenStyle.NoPen)
            p.setBrush(QtGui.QBrush(grad))
            p.drawRect(QtCore.QRectF(x, top, 14, bottom - top))
            p.setPen(QtGui.QColor(0, 0, 0))
            digits = 1 if hi - lo >= 1 else 3
            for s, v in ((0.0, lo), (0.5, (lo + hi) / 2), (1.0, hi)):
                yy = bottom - s * (bottom - top)
                p.drawLine(QtCore.QPointF(x + 14, yy), QtCore.QPointF(x + 18, yy))
                p.drawText(QtCore.QPointF(x + 20, yy + fm.ascent() / 2 - 1), f"{v:.{digits}f}°")
            return
        for c, text in self.rows:
            if c is not None:
                p.fillRect(QtCore.QRectF(x, y + (lh - 10) / 2, 10, 10), c)
            p.drawText(QtCore.QPointF(x + 16, y + fm.ascent()), text)
            y += lh

    def _paint_note(self, p: QtGui.QPainter, fm: QtGui.QFontMetricsF, box: QtGui.QColor) -> None:
        r, share = self._note_place()
        _, _, iw, ih = self.note_size(share)
        lh = fm.lineSpacing()
        p.setPen(pg.mkPen(120, 120, 120) if self.vertices is not None else QtCore.Qt.PenStyle.NoPen)
        p.setBrush(box)
        p.drawRect(r)
        x, y = r.left() + self.PAD, r.top() + self.PAD / 2
        p.setPen(QtGui.QColor(150, 0, 0))
        p.drawText(QtCore.QPointF(x, y + fm.ascent()), self.note)
        if self.vertices is None:
            return
        p.setPen(QtGui.QColor(0, 0, 0))
        p.drawText(QtCore.QPointF(x, y + lh + fm.ascent()), self.INSET_LABEL)
        v = self.vertices
        lo, ext = v.min(0), np.ptp(v, axis=0)
        s_ = min(iw / ext[0] if ext[0] > 0 else math.inf, ih / ext[1] if ext[1] > 0 else math.inf)
        if not math.isfinite(s_):
            return
        top = y + 2 * lh + 2
        # y up, as in the view; one scale for both directions, whatever the triangle's size
        pts = [QtCore.QPointF(x + (a - lo[0]) * s_, top + max(ih, 1.0) - (b - lo[1]) * s_) for a, b in v]
        p.setPen(pg.mkPen(60, 60, 60, width=1, cosmetic=True))
        p.setBrush(style.class_color(0))
        p.drawPolygon(QtGui.QPolygonF(pts))



def _fraction(a: float, b: float, lo: float, hi: float) -> float:
    """``(b - a) / (hi - lo)`` for any finite numbers, computed on halves so that neither width overflows."""
    den = hi * 0.5 - lo * 0.5
    return (b * 0.5 - a * 0.5) / den if den > 0 else 0.0

class MeshView(QtWidgets.QWidget):
    """The refined mesh with its legend, the level controls and a play button.

    Parameters
    ----------
    document : the window's :class:`Document`; levels are changed with ``set_level`` and classes
        selected with ``select``.
    """

    def __init__(self, document: Document, parent: QtWidgets.QWidget | None = None):
        super().__init__(parent)
        self.doc = document
        self.drawn_level: int | None = None
        self.outline_level: int | None = None
        self.mode = "vector"
        self.render_scale = 1.0       # image pixels per screen pixel (per side) of the last frame
        self.stretch = 1.0
        self.colour_by = "class"
        self.last_render_s = 0.0
        self._ratio = None
        self._ratio_stale = False
        self._mesh_cache: tuple | None = None
        self._live_key: tuple | None = None  # what the paths moved by a transform during a drag show
        self._image_key = None
        self._user_zoom = False
        self._framing = False
        self._picture = False
        self._picture_selection = True
        self._picture_key = True
        self._cost_per_px: dict[int, float] = {}
        self._hover_scene: QtCore.QPointF | None = None
        self._angles_cache: tuple | None = None
        self.outline_mask: np.ndarray | None = None  # image pixels darkened as outlines
        #: under a partition other than 4T-LE: the mesh drawn (at :attr:`drawn_level`), its key
        self.partition_mesh = None
        self._pmesh_key = None
        self._pol_held = None
        self._plive = None  # (topology key, outline level) of the paths a drag moves

        self.plot, _, self.vb = equal_aspect_plot(axes=False)
        self.vb.setMouseEnabled(True, True)
        self.item = MeshItem()
        self.vb.addItem(self.item)
        self.image = pg.ImageItem(axisOrder="row-major")
        self.image.setVisible(False)
        self.vb.addItem(self.image)
        self.outline = Curve(pen=pg.mkPen("k", width=2))
        self.vb.addItem(self.outline)
        self.notes = PictureNotes(self.vb)
        self.plot.scene().sigMouseMoved.connect(self._hover)
        self.plot.scene().sigMouseClicked.connect(self._clicked)
        self.vb.sigRangeChangedManually.connect(self._zoomed_by_user)
        self.vb.sigRangeChanged.connect(self._range_changed)
        self.vb.sigResized.connect(self._range_changed)
        self.vb.sigResized.connect(self._resized)
        self._rerender = QtCore.QTimer(self)
        self._rerender.setSingleShot(True)
        self._rerender.setInterval(15)
        self._rerender.timeout.connect(lambda: self._draw(self.doc.analysis))
        # a drag paints the mesh from a cached picture (MeshItem.raster, the unit image); once
        # the pointer rests the exact picture is drawn (settle)
        self.settled = False
        self._settle_timer = QtCore.QTimer(self)
        self._settle_timer.setSingleShot(True)
        self._settle_timer.setInterval(REST_MS)
        self._settle_timer.timeout.connect(self.settle)

        self.legend = QtWidgets.QListWidget()
        self.legend.setObjectName("meshLegend")
        self.legend.setToolTip("Classes present at this level: click one to highlight it everywhere")
        self.legend.setMinimumWidth(120)
        # as wide as its rows need (angles get the decimals that tell classes apart), within bounds
        self.legend.setMaximumWidth(170)
        self.legend.itemClicked.connect(self._legend_clicked)
        # the legend's angles change on every frame of a drag, and repainting the list is a tenth
        # of the frame: like the tables it waits for the pointer to rest, marked stale meanwhile
        self.legend_badge = StaleBadge(self.legend, "stale while dragging")
        self.legend_deferral = DragDeferral(document, lambda: self._update_legend(self.doc.analysis),
                                            [self.legend_badge], parent=self)

        self.slider = QtWidgets.QSlider(QtCore.Qt.Orientation.Horizontal)
        self.slider.setRange(0, MAX_DRAWN_LEVEL + 3)
        self.slider.setPageStep(1)
        self.slider.setToolTip("Refinement level (PageUp / PageDown)")
        self.spin = QtWidgets.QSpinBox()
        self.spin.setRange(0, MAX_LEVEL)
        self.spin.setPrefix("level ")
        self.spin.setToolTip(f"Refinement level 0 … {MAX_LEVEL}: every level is drawn exactly (finer "
                             f"than {VECTOR_LEVEL}, pixel by pixel); zoom in to see small faces")
        self.play = QtWidgets.QToolButton()
        self.play.setCheckable(True)
        self.play.setText("▶")
        self.play.setToolTip(f"Play: step through levels 0 … {MAX_DRAWN_LEVEL}")
        self.play_timer = QtCore.QTimer(self)
        self.play_timer.setInterval(700)
        self.play_timer.timeout.connect(self._play_step)
        self.play.toggled.connect(self.set_playing)
        self.slider.valueChanged.connect(self.doc.set_level)
        self.spin.valueChanged.connect(self.doc.set_level)
        self.status = Caption(3, lazy=True)
        self.status.setObjectName("meshStatus")
        self.hover_label = Caption(1)
        self.hover_label.setObjectName("meshHover")
        self.true_shape = QtWidgets.QCheckBox("true shape")
        self.true_shape.setObjectName("meshTrueShape")
        self.true_shape.setChecked(False)
        self.true_shape.setToolTip("Checked: equal aspect, the triangle as it is (a flat one is a sliver). "
                                   "Unchecked (the default): a flat triangle is stretched across its longest "
                                   "side to fill the view, and the picture says by how much and shows the "
                                   "true shape in an inset; fat triangles are drawn at equal aspect")
        self.true_shape.toggled.connect(self._true_shape_toggled)
        self.colour_box = QtWidgets.QComboBox()
        self.colour_box.setObjectName("meshColourBy")
        self.colour_box.addItem("by class", "class")
        self.colour_box.addItem("by smallest angle", "smallest-angle")
        self.colour_box.setMaximumWidth(170)
        self.colour_box.setToolTip("Colour each face by its class, or by its class's smallest angle "
                                   "(a colour bar in degrees on the picture)")
        self.colour_box.currentIndexChanged.connect(lambda _i: self.set_colour_by(self.colour_box.currentData()))
        self.fit_button = QtWidgets.QToolButton()
        self.fit_button.setText("Fit")
        self.fit_button.setObjectName("meshFit")
        self.fit_button.setToolTip("Show the whole triangle again (or double-click the mesh)")
        self.fit_button.clicked.connect(self.fit)

        controls = QtWidgets.QHBoxLayout()
        controls.addWidget(self.play)
        controls.addWidget(self.slider, 1)
        controls.addWidget(self.spin)
        left = QtWidgets.QVBoxLayout()
        left.addWidget(self.plot, 1)
        left.addLayout(controls)
        left.addWidget(self.status)
        left.addWidget(self.hover_label)
        # the picture's options sit above the legend: the column is there anyway, and the
        # controls row stays as narrow as it was
        options = QtWidgets.QHBoxLayout()
        options.addWidget(self.true_shape, 1)
        options.addWidget(self.fit_button)
        right = QtWidgets.QVBoxLayout()
        right.addLayout(options)
        right.addWidget(self.colour_box)
        right.addWidget(self.legend, 1)
        lay = QtWidgets.QHBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addLayout(left, 1)
        lay.addLayout(right)

        document.changed.connect(self._on_changed)
        document.dragStateChanged.connect(self._drag_state)
        document.selectionChanged.connect(self._on_selection)
        self._on_changed(document.analysis)

    # ------------------------------------------------------------------ public
    @property
    def mesh(self) -> Mesh | None:
        """The refined mesh at the drawn level (made on demand; None past :data:`MAX_DRAWN_LEVEL`)."""
        a, m = self.doc.analysis, self.drawn_level
        p = partition_of(a)
        if not p.is_4tle:
            # the document's level, as 4T-LE's (a level drawn coarser is not the level's mesh)
            if m is None or m != a.level or p.pieces ** m > 4**MAX_DRAWN_LEVEL:
                return None
            return self.partition_mesh
        if m is None or m > MAX_DRAWN_LEVEL:
            return None
        key = (a.triangle, m)
        if self._mesh_cache is None or self._mesh_cache[0] != key:
            self._mesh_cache = (key, refine(a.triangle, m, orbit=a.orbit))
        return self._mesh_cache[1]

    def set_colour_by(self, mode: str) -> None:
        """``"class"`` or ``"smallest-angle"``."""
        if mode not in COLOUR_BY:
            raise FourtleError(f"Colour by must be one of {', '.join(COLOUR_BY)}, got {mode!r}.")
        i = self.colour_box.findData(mode)
        if self.colour_box.currentIndex() != i:
            self.colour_box.setCurrentIndex(i)  # comes back here through the signal
            return
        if mode != self.colour_by:
            self.colour_by = mode
            self._image_key = None
            self._draw(self.doc.analysis)
            self._frame(self.doc.analysis)  # the colour bar takes room at the right

    def fit(self) -> None:
        """Frame the whole triangle (forgets the user's zoom)."""
        self._user_zoom = False
        self._frame(self.doc.analysis)

    def zoom_to(self, x0: float, y0: float, x1: float, y1: float) -> None:
        """Show the data rectangle ``[x0, x1] × [y0, y1]`` (kept like a wheel zoom)."""
        self._user_zoom = True
        self._framing = True
        try:
            self.vb.setRange(xRange=(min(x0, x1), max(x0, x1)), yRange=(min(y0, y1), max(y0, y1)), padding=0)
            self.vb.updateMatrix()
        finally:
            self._framing = False
        self._draw(self.doc.analysis)

    @contextlib.contextmanager
    def picture_mode(self, selection: bool = False, key: bool = True):
        """While the block runs the view is a picture: the key is drawn on it, the selection is
        not highlighted (unless ``selection``), the image is rendered at full resolution whenever
        the view is laid out anew, and the triangle is framed with room for the key.  ``key=False``
        leaves the key and the note off the picture (an export draws them beside it:
        :meth:`picture_key`)."""
        self._picture, self._picture_selection, self._picture_key = True, selection, key
        self._rerender.stop()
        try:
            self._draw(self.doc.analysis)
            if not self._user_zoom:
                self._frame(self.doc.analysis)
            yield self
        finally:
            self._picture, self._picture_selection, self._picture_key = False, True, True
            self._draw(self.doc.analysis)
            if not self._user_zoom:
                self._frame(self.doc.analysis)

    def settle(self) -> None:
        """The pointer rests during a drag: draw the exact picture of the triangle as it is (the
        faces' paths, or the image of the visible region at full resolution) instead of the
        cached one a move draws.  The next move draws the cached picture again; the end of the
        drag draws the exact one too.  Called by a timer restarted by every move (the pointer
        rested :data:`~fourtle.gui.items.REST_MS`), or directly."""
        self._settle_timer.stop()
        if self.doc.dragging and not self.settled:
            self.settled = True
            self._image_key = None
            self._draw(self.doc.analysis)

    # ------------------------------------------------------------------ drawing
    def _on_changed(self, a) -> None:
        if self.doc.dragging:  # a move: the cached picture until the pointer rests
            self.settled = False
            self._settle_timer.start()
        for w, v in ((self.slider, min(a.level, self.slider.maximum())), (self.spin, a.level)):
            if w.value() != v:
                w.blockSignals(True)
                w.setValue(v)
                w.blockSignals(False)
        new_triangle = self._mesh_cache is None or getattr(self, "_triangle", None) != a.triangle
        self._triangle = a.triangle
        if new_triangle:
            v = np.asarray(a.triangle.vertices)
            loop = np.vstack([v, v[:1]])
            self.outline.setData(loop[:, 0], loop[:, 1])
        if new_triangle or self._ratio_stale and not self.doc.dragging:
            self._frame(a, draw=False)
        self._draw(a)
        if self.legend_deferral.due():
            self._update_legend(a)
        self._refresh_hover()

    def _drag_state(self, dragging: bool) -> None:
        a = self.doc.analysis
        self._settle_timer.stop()
        self.settled = False
        if not dragging:  # the drag framed with room to move (items.frame): fit exactly again
            self._frame(a, draw=False)
        self._image_key = None  # the end of a drag brings the full resolution
        self._draw(a)

    def _true_shape_toggled(self, _on: bool) -> None:
        self._frame(self.doc.analysis)

    def _resized(self, *_):
        # the stretch that fills the view depends on the view's shape
        if not self.true_shape.isChecked() and not self._user_zoom and not self._framing:
            self._frame(self.doc.analysis, draw=self._picture)  # a picture is drawn now, the view soon

    def _zoomed_by_user(self, *_):
        self._user_zoom = True

    def _range_changed(self, *_):
        if self._framing:
            return
        if self._picture:
            self._draw(self.doc.analysis)
        else:
            self._rerender.start()

    def _frame(self, a, draw: bool = True) -> None:
        v = np.asarray(a.triangle.vertices)
        with np.errstate(all="ignore"):
            w, h = np.ptp(v[:, 0]), np.ptp(v[:, 1])
        self._framing = True
        try:
            if not (np.isfinite(w) and np.isfinite(h)):  # coordinates near ±1e308: no stretch, a safe range
                (x0, x1), (y0, y1) = (safe_range(v[:, k].min(), v[:, k].max(), 0.0) for k in (0, 1))
                self.stretch = 1.0
                frame(self.vb, x0, x1, y0, y1, self.doc.dragging)
                return
            stretch = self._fill_stretch(w, h)
            # pyqtgraph's ratio is the view's y-pixels per x-pixel of one data unit
            ratio = 1.0 / stretch if h < w else stretch
            live = self.doc.dragging
            self._ratio_stale = False
            if live and self._ratio is not None and stretch > 1.0 and abs(ratio / self._ratio - 1) < RATIO_SLACK:
                # the stretch follows the shape, which changes on every frame of a drag: a new
                # aspect re-zooms the whole view each time; keep it until the drag ends
                ratio, self._ratio_stale = self._ratio, True
                stretch = 1.0 / ratio if h < w else ratio
            self.stretch = stretch
            if ratio != self._ratio:
                self.vb.setAspectLocked(True, ratio=ratio)
                self._ratio = ratio
                live = False
            if self._user_zoom and not self._picture:
                return
            pw, ph = 0.04 * (w or 1), 0.04 * (h or 1)
            W, H = self.vb.width(), self.vb.height()
            if stretch > 1.0 and W > 20 and H > 20:  # the triangle fills the view but for a few pixels
                pw, ph = (STRETCH_MARGIN_PX / (W - 2 * STRETCH_MARGIN_PX) * (w or 1),
                          STRETCH_MARGIN_PX / (H - 2 * STRETCH_MARGIN_PX) * (h or 1))
            x0, x1 = v[:, 0].min() - pw, v[:, 0].max() + pw
            y0, y1 = v[:, 1].min() - ph, v[:, 1].max() + ph
            x0, x1, y0, y1, moved = self._room_for_key(x0, x1, y0, y1)
            frame(self.vb, x0, x1, y0, y1, live and not moved)
        finally:
            self._framing = False
            if draw:
                self._draw(a)

    def _fill_stretch(self, w: float, h: float) -> float:
        """The factor across the longest side that makes a flat triangle's bounding box fill the
        view (1 in true shape, for fat triangles, and where it would not gain much)."""
        if self.true_shape.isChecked() or not min(w, h) < FLAT * max(w, h) or min(w, h) <= 0:
            return 1.0
        W, H = self.vb.width(), self.vb.height()
        if not (W > 20 and H > 20):  # not laid out yet
            return STRETCHED * max(w, h) / min(w, h)
        k = (H * w) / (W * h) if h < w else (W * h) / (H * w)
        # a flat triangle drawn much taller than it is long reads as another shape
        k = min(k, MAX_STRETCHED * max(w, h) / min(w, h))
        return k if k >= MIN_STRETCH else 1.0

    def _room_for_key(self, x0, x1, y0, y1):
        """Widen the framed rectangle so the key drawn on the picture leaves the triangle free:
        room at the right, or below when that leaves the triangle bigger."""
        notes = self.notes
        if not (self._picture or self.colour_by != "class"):
            return x0, x1, y0, y1, False
        kw, kh = notes.key_width() + 6, notes.key_height() + 6
        W, H = self.vb.width(), self.vb.height()
        sx, sy = self.vb.viewPixelSize()
        notes.anchor = None
        if kw <= 6 or not (W > kw + 20 and H > 20 and sx > 0 and sy > 0):
            return x0, x1, y0, y1, False
        A = ((y1 - y0) / sy) / max((x1 - x0) / sx, 1e-300)  # height / width of the picture in pixels
        at_right = min(W - kw, H / A)
        below = min(W, (H - kh) / A) if notes.bar is None and H > kh + 20 else 0.0
        notes.below = below > at_right
        if notes.below:
            # the triangle's final scale is set by its width: the key goes right under it
            unit_y = sy / sx * (x1 - x0) / below  # data y per pixel once framed
            notes.anchor = (x0, y0)
            y0 = y0 - kh * unit_y
        else:
            unit_x = (x1 - x0) / at_right
            notes.anchor = (x1, y1)
            x1 = x1 + kw * unit_x
        return x0, x1, y0, y1, True

    def _face_pixels(self, a) -> float:
        """The height of t₀ (across its longest side) on screen, in pixels."""
        sx, sy = self.vb.viewPixelSize()
        if not (sx > 0 and sy > 0 and math.isfinite(sx) and math.isfinite(sy)):
            return 0.0
        with np.errstate(all="ignore"):  # coordinates near ±1e308 overflow in pixels: no outlines then
            v = np.asarray(a.triangle.vertices, np.float64) / np.array([sx, sy])
            e = np.roll(v, -1, axis=0) - v
            longest = np.hypot(e[:, 0], e[:, 1]).max()
            area2 = abs(e[0, 0] * e[1, 1] - e[0, 1] * e[1, 0])
            hpx = area2 / longest
        return float(hpx) if np.isfinite(hpx) else 0.0

    def _class_colours(self, a, n: int) -> np.ndarray:
        """``(n, 4)`` uint8 colours of classes ``0 … n-1`` in the current colour mode."""
        if self.colour_by == "class":
            return _class_rgba(n).copy()
        if not partition_of(a).is_4tle:
            return self._partition_angle_rgba(n)
        alphas = self._smallest_angles(a, n)
        lo, hi = self._angle_range(a, n)
        s = np.zeros(n) if hi <= lo else (alphas - lo) / (hi - lo)
        return colormap().map(s, mode="byte").astype(np.uint8)

    def _smallest_angles(self, a, n: int) -> np.ndarray:
        key = (a.triangle, n)
        if self._angles_cache is None or self._angles_cache[0] != key:
            self._angles_cache = (key, np.array([a.classes[j].angles_deg[2] for j in range(n)], np.float64))
        return self._angles_cache[1]

    def _angle_range(self, a, n: int) -> tuple[float, float]:
        al = self._smallest_angles(a, n)
        return float(al.min()), float(al.max())

    def _present(self, a) -> int:
        return min(a.level + 1, a.K)

    def _draw(self, a) -> None:
        """Draw level ``a.level``: polygons or an image, with outlines where faces are big enough."""
        self._rerender.stop()
        p = partition_of(a)
        if not p.is_4tle:
            self._draw_partition(a, p)
            return
        self.partition_mesh = self._pmesh_key = self._plive = None
        level = a.level
        self.drawn_level = level
        n = self._present(a)
        face_px = self._face_pixels(a)
        self.outline_level = self._choose_outline_level(a, level, face_px)
        self._outline_pen(face_px)
        rgba = self._class_colours(a, n)
        # faces thinner than a pixel are drawn pixel by pixel too: antialiased polygons blend the
        # classes that share a pixel into colours of no class
        if level <= VECTOR_LEVEL and face_px / 2**level >= MIN_VECTOR_FACE_PX:
            self.mode = "vector"
            self.render_scale = 1.0
            self.image.setVisible(False)
            self._image_key = None
            colours = {j: QtGui.QColor(*map(int, rgba[j])) for j in range(n)}
            ol = self.outline_level
            transform = _unit_transform(a.triangle.vertices) if self.doc.dragging and not self._picture else None
            if transform is not None:
                # a drag: the faces mostly stay (same topology key), the paths built once on the
                # grid coordinates are moved by the triangle's affine map (identical pictures:
                # refine's points are that map of the grid, see core.mesh.grid_coordinates)
                live_key = (topology_key(a.triangle, a.orbit, level), ol, self.colour_by)
                if self._live_key != live_key:
                    lines = refine(a.triangle, ol, orbit=a.orbit) if ol else None
                    unit = (grid_coordinates(level), grid_coordinates(ol) if ol else None)
                    self.item.set_mesh(self.mesh, colours, lines, unit=unit, transform=transform)
                    self._live_key = live_key
                else:
                    self.item.set_transform(transform, np.asarray(a.triangle.vertices, np.float64))
                    self.item.set_colours(colours)
                self.item.set_raster(not self.settled)
                self._vector_key = None  # the exact paths once the drag ends
            else:
                self._live_key = None
                self.item.set_raster(False)
                key = (a.triangle, level, ol, self.colour_by)
                if getattr(self, "_vector_key", None) != key:
                    lines = refine(a.triangle, ol, orbit=a.orbit) if ol else None
                    self.item.set_mesh(self.mesh, colours, lines)
                    self._vector_key = key
            self.item.set_selected(self.doc.selected if self._picture_selection else -1)
            self.item.setVisible(True)
        else:
            self.mode = "image"
            self._vector_key = self._live_key = None
            self.item.set_mesh(None)
            self._draw_image(a, level, rgba)
        self._update_notes(a, n)
        self._update_status(a)

    def _choose_outline_level(self, a, level: int, face_px: float) -> int | None:
        """The finest level whose outlines are big enough on screen (by ``t₀``'s size) and cover
        little of the picture (by the ink of the actual faces: a stretched flat mesh has faces
        much thinner than ``t₀``).  None: the triangle's own outline only."""
        vector = level <= VECTOR_LEVEL and face_px / 2**level >= MIN_VECTOR_FACE_PX
        ol = outline_level(level, face_px, OUTLINE_PIXELS if vector else IMAGE_OUTLINE_PIXELS)
        if not ol:
            return None
        held = getattr(self, "_ol_held", None)
        if self.doc.dragging and held is not None and held[0] == (level, ol, vector):
            return held[1]  # a drag moves a vertex a little: the ink is measured again when it ends
        at = min(ol, INK_LEVEL)
        key = topology_key(a.triangle, a.orbit, at)
        if getattr(self, "_ink_cache", (None,))[0] != key:
            self._ink_cache = (key, grid_coordinates(at), refine(a.triangle, at, orbit=a.orbit).faces)
        _, unit, faces = self._ink_cache
        sx, sy = self.vb.viewPixelSize()
        v = np.asarray(a.triangle.vertices, np.float64)
        with np.errstate(all="ignore"):
            pts = v[0] + unit[:, :1] * (v[1] - v[0]) + unit[:, 1:] * (v[2] - v[0])
            pts = pts / np.array([sx, sy])
        ink = outline_ink(pts, faces)
        chosen = outline_level_by_ink(ol, ink, at, MAX_INK if vector else IMAGE_MAX_INK)
        self._ol_held = ((level, ol, vector), chosen)
        return chosen

    def _outline_pen(self, face_px: float) -> None:
        thin = face_px < THIN_OUTLINE_PX
        if getattr(self, "_thin_outline", None) != thin:
            self._thin_outline = thin
            self.outline.setPen(pg.mkPen(110, 110, 110, width=1) if thin else pg.mkPen("k", width=2))

    def _draw_image(self, a, level: int, rgba: np.ndarray) -> None:
        v = np.asarray(a.triangle.vertices, np.float64)
        if (self.doc.dragging and not self.settled and not self._picture and not self._user_zoom
                and self._draw_unit_image(a, level, rgba, v)):
            return
        (vx0, vx1), (vy0, vy1) = self.vb.viewRange()
        x0, x1 = max(vx0, v[:, 0].min()), min(vx1, v[:, 0].max())
        y0, y1 = max(vy0, v[:, 1].min()), min(vy1, v[:, 1].max())
        sx, sy = self.vb.viewPixelSize()
        if not (x1 > x0 and y1 > y0 and sx > 0 and sy > 0):
            self.image.setVisible(False)
            return
        # the drawn part's size in pixels as a fraction of the view's own (halves: a range near
        # ±1.8e308 has no float width, and width / pixel size overflowed for a 1e300 triangle)
        full_w = max(1, min(4096, math.ceil(_fraction(x0, x1, vx0, vx1) * self.vb.width())))
        full_h = max(1, min(4096, math.ceil(_fraction(y0, y1, vy0, vy1) * self.vb.height())))
        scale = 1.0
        if self.doc.dragging and not self._picture and not self.settled:
            cost = self._cost_per_px.get(level)
            if cost:
                scale = min(1.0, max(MIN_DRAG_SCALE, math.sqrt(DRAG_BUDGET_S / (cost * full_w * full_h))))
        W, H = max(1, round(full_w * scale)), max(1, round(full_h * scale))
        sel = self.doc.selected if self._picture_selection else -1
        key = (a.triangle, level, self.outline_level, self.colour_by, sel, (x0, x1, y0, y1), W, H)
        self.render_scale = scale
        if key == self._image_key:
            self.image.setVisible(True)
            return
        t0 = time.perf_counter()
        tx, ty = (np.arange(W) + 0.5) / W, (np.arange(H) + 0.5) / H
        xs, ys = x0 * (1 - tx) + x1 * tx, y0 * (1 - ty) + y1 * ty  # finite for any finite ends
        X, Y = np.meshgrid(xs, ys)
        img = self._class_image(a, level, rgba, X, Y, sel)
        self.image.setImage(img, autoLevels=False, levels=(0, 255))
        self.image.setRect(QtCore.QRectF(x0, y0, x1 - x0, y1 - y0))
        self.image.setVisible(True)
        self._image_key = key
        dt = time.perf_counter() - t0
        self.last_render_s = dt
        self._cost_per_px[level] = dt / (W * H)

    def _class_image(self, a, level: int, rgba: np.ndarray, X: np.ndarray, Y: np.ndarray, sel: int) -> np.ndarray:
        """``(H, W, 4)`` uint8: the colour of the class of the face holding each point ``(X, Y)``
        (transparent outside the triangle), the outline pixels grey."""
        H, W = X.shape
        ol = self.outline_level
        loc = locate(a.triangle, a.orbit, level, X, Y, id_level=min(ol, MAX_ID_LEVEL) if ol else 0)
        labels = loc.labels.reshape(H, W)
        inside = labels >= 0
        lut = rgba.copy()
        if 0 <= sel < len(lut):
            lut[:, 3] = _FADED_ALPHA
            lut[sel, 3] = 255
        img = np.zeros((H, W, 4), np.uint8)
        img[inside] = lut[labels[inside]]
        if ol:
            ids = loc.ids.reshape(H, W)
            edge = np.zeros((H, W), bool)
            edge[:, :-1] |= (ids[:, :-1] != ids[:, 1:]) & inside[:, :-1] & inside[:, 1:]
            edge[:-1, :] |= (ids[:-1, :] != ids[1:, :]) & inside[:-1, :] & inside[1:, :]
            # one grey, not the class darkened: a darkened yellow beside a darkened blue is a colour
            # of no class; the outlines are a few pixels in ten (faces ≥ IMAGE_OUTLINE_PIXELS)
            img[edge, :3] = IMAGE_OUTLINE_RGB
            img[edge, 3] = 255
        self.outline_mask = edge if ol else None
        return img

    def _draw_unit_image(self, a, level: int, rgba: np.ndarray, v: np.ndarray) -> bool:
        """During a drag: the picture of the unit square in grid coordinates (the class of the
        face holding each pixel's point), drawn through the triangle's affine map.  Its classes
        depend on the faces and labels only (:func:`.mesh.topology_key`), which a drag mostly
        keeps: it is computed again only when they change (or the resolution needed leaves
        :data:`RASTER_SLACK`), not on every move.  False where the map is degenerate."""
        transform = _unit_transform(v)
        sx, sy = self.vb.viewPixelSize()
        if transform is None or not (sx > 0 and sy > 0):
            return False
        with np.errstate(all="ignore"):
            px = [math.hypot(e[0] / sx, e[1] / sy) for e in (v[1] - v[0], v[2] - v[0])]
        if not all(math.isfinite(n) and n >= 1.0 for n in px):
            return False
        full_w, full_h = (min(4096, math.ceil(n)) for n in px)
        sel = self.doc.selected if self._picture_selection else -1
        base = ("unit", topology_key(a.triangle, a.orbit, level), level, self.outline_level, self.colour_by, sel)
        have = self._image_key
        lo, hi = RASTER_SLACK
        if have is not None and have[0] == base and all(
                lo * n * have[3] <= m <= hi * n * have[3] for n, m in zip((full_w, full_h), have[1:3])):
            W, H, scale = have[1], have[2], have[3]
        else:
            scale = 1.0
            cost = self._cost_per_px.get(level)
            if cost:  # half the unit square is outside the triangle: its pixels cost little
                scale = min(1.0, max(MIN_DRAG_SCALE, math.sqrt(2 * DRAG_BUDGET_S / (cost * full_w * full_h))))
            W, H = max(1, round(full_w * scale)), max(1, round(full_h * scale))
        self.render_scale = scale
        self.image.setTransform(QtGui.QTransform.fromScale(1.0 / W, 1.0 / H) * transform)
        self.image.setVisible(True)
        key = (base, W, H, scale)
        if key == have:
            return True
        t0 = time.perf_counter()
        s_, t_ = np.meshgrid((np.arange(W) + 0.5) / W, (np.arange(H) + 0.5) / H)
        with np.errstate(all="ignore"):
            X = v[0, 0] + s_ * (v[1, 0] - v[0, 0]) + t_ * (v[2, 0] - v[0, 0])
            Y = v[0, 1] + s_ * (v[1, 1] - v[0, 1]) + t_ * (v[2, 1] - v[0, 1])
        img = self._class_image(a, level, rgba, X, Y, sel)
        self.image.setImage(img, autoLevels=False, levels=(0, 255))
        self._image_key = key
        dt = time.perf_counter() - t0
        self.last_render_s = dt
        self._cost_per_px[level] = dt / (W * H)
        return True

    @contextlib.contextmanager
    def axes_shown(self):
        """While the block runs the plot has labelled left and bottom axes (an export's; the view
        shows none).  Their tick values are the true coordinates; a stretch is said on the
        stretched axis, after the view is framed again in the room the axes leave.  In true shape
        the picture is cut to the triangle (a flat one is a thin band) and says its unit in its
        subtitle instead: axes would leave it mostly white."""
        if self.true_shape.isChecked():
            yield self
            return
        pi = self.plot.getPlotItem()
        for side in ("bottom", "left"):
            pi.showAxis(side, True)
            pi.getAxis(side).enableAutoSIPrefix(False)
        pi.layout.activate()
        self._frame(self.doc.analysis)
        v = np.asarray(self.doc.analysis.triangle.vertices, np.float64)
        with np.errstate(all="ignore"):
            flat_y = bool(np.ptp(v[:, 1]) < np.ptp(v[:, 0]))

        def label() -> None:
            said = f" — drawn {self._stretch_words()}" if self.stretch > 1.0 else ""
            pi.setLabel("bottom", "x" + ("" if flat_y else said))
            pi.setLabel("left", "y" + (said if flat_y else ""))

        label()
        # pyqtgraph sizes an axis from the tick labels it last painted: paint once, then lay the
        # plot out again, or the label is drawn over the ticks of a width measured without it;
        # the stretch of the view framed anew is the one the label says
        self.plot.grab()
        pi.layout.activate()
        self._frame(self.doc.analysis)
        label()
        try:
            yield self
        finally:
            for side in ("bottom", "left"):
                pi.getAxis(side).setLabel(None)
                pi.getAxis(side).showLabel(False)
                pi.showAxis(side, False)
            pi.layout.activate()
            self._frame(self.doc.analysis)

    def _stretch_words(self) -> str:
        v = np.asarray(self.doc.analysis.triangle.vertices, np.float64)
        w, h = np.ptp(v[:, 0]), np.ptp(v[:, 1])
        k = f"{self.stretch:,.0f}" if self.stretch >= 100 else f"{self.stretch:.3g}"
        return f"{'vertical' if h < w else 'horizontal'} ×{k}"

    def picture_key(self, a=None, rows: bool = True) -> tuple[str, list, tuple[float, float] | None]:
        """``(note, rows, bar)`` the picture says: the stretch, the classes present as ``(colour,
        text)`` rows (colour None: a row of text; none unless ``rows``), or the colour bar's range
        in degrees."""
        a = a if a is not None else self.doc.analysis
        if not partition_of(a).is_4tle:
            return self._partition_key(rows)
        n = self._present(a)
        note = self._stretch_words() if self.stretch > 1.0 else ""
        bar = self._angle_range(a, n) if self.colour_by == "smallest-angle" else None
        want_rows, rows = rows, []
        if bar is None and want_rows:
            shown = min(n, KEY_ROWS)
            d = self._decimals(a, shown)
            rows = [(style.class_color(j), f"{style.class_name(j)}  "
                     f"{' '.join(f'{x:.{d}f}°' for x in a.classes[j].angles_deg)}") for j in range(shown)]
            if n > shown:
                rows.append((None, f"… {n - shown} more classes"))
        return note, rows, bar

    def _update_notes(self, a, n: int) -> None:
        key = self._picture_key  # off: an export draws the key beside the picture
        note, rows, bar = self.picture_key(a, rows=self._picture and key)
        vertices = a.triangle.vertices if self.stretch > 1.0 else None
        self.notes.set_content(note, rows, bar if key else None, self._picture and key, vertices)

    def _decimals(self, a, n: int) -> int:
        """Decimals for the angles of classes ``0 … n-1``: enough that distinct classes never
        print alike (:func:`.sequence.angle_decimals`, from one) and that the smallest angle
        shows a digit that is not 0 (0.04°, never 0.0°)."""
        key = (a.triangle, n)
        if getattr(self, "_decimals_cache", (None,))[0] != key:
            classes = [a.classes[j] for j in range(n)]
            d = angle_decimals(classes, minimum=1, maximum=12)
            smallest = min((x for c in classes for x in c.angles_deg if x > 0), default=1.0)
            d = max(d, min(12, -math.floor(math.log10(smallest)))) if smallest < 1 else d
            self._decimals_cache = (key, d)
        return self._decimals_cache[1]

    def _update_status(self, a) -> None:
        m = a.level
        n = 4**m
        how = "" if self.mode == "vector" else " (drawn pixel by pixel)"
        txt = f"Level {m}: {n:,} triangles{how}, {min(m + 1, a.K)} of the K = {a.K} classes present."
        if self.mode == "image" and self.render_scale < 1.0:
            txt += f" Drawn at {self.render_scale:.0%} resolution while dragging."
        tall = self._face_pixels(a)
        if self.stretch > 1.0:
            txt += f" Affine view: {self._stretch_words()}, to fill the view (“true shape”: equal aspect)."
        if tall < 12 and self.stretch == 1.0 and not self._user_zoom:
            hint = "uncheck “true shape”" if self.true_shape.isChecked() else "zoom in"
            txt += f" Flat: {tall:.0f} px tall in true shape; wheel to zoom in, or {hint}."
        elif self.outline_level:
            txt += f" Outlines: level-{self.outline_level} faces."
        else:
            px = OUTLINE_PIXELS if m <= VECTOR_LEVEL else IMAGE_OUTLINE_PIXELS
            txt += f" No outlines: faces under {px:.0f} px (zoom in)."
        if tall / 2**m < 1 and m > 0:
            txt += " Faces are smaller than a pixel: each pixel shows the class at its centre."
        set_text(self.status, txt)

    def _update_legend(self, a) -> None:
        if not partition_of(a).is_4tle:
            self._update_partition_legend()
            return
        present = self._present(a)
        counts = a.counts_at_level
        shown = min(present, 60)  # a legend of thousands helps nobody; the counts table has them
        rows = shown + (1 if present > shown else 0)
        self.legend.blockSignals(True)
        # items are reused: rebuilding the list on every frame of a drag is what costs
        while self.legend.count() > rows:
            self.legend.takeItem(self.legend.count() - 1)
        while self.legend.count() < rows:
            self.legend.addItem(QtWidgets.QListWidgetItem())
        for j in range(shown):
            c = a.classes[j]
            it = self.legend.item(j)
            if it.data(QtCore.Qt.ItemDataRole.UserRole) != j:
                it.setData(QtCore.Qt.ItemDataRole.UserRole, j)
                it.setIcon(self._icon(j))
            d = self._decimals(a, shown)
            set_text(it, f"{style.class_name(j)}  " + " ".join(f"{x:.{d}f}°" for x in c.angles_deg))
            cnt = counts[j] if j < len(counts) else 0
            it.setToolTip(f"{style.class_name(j)}: γ, β, α = {style.angles_text(c.angles_deg)} "
                          f"({'obtuse' if c.obtuse else 'right' if c.right else 'acute'}); "
                          f"{cnt:,} faces at this level")
            if it.isSelected() != (j == self.doc.selected):
                it.setSelected(j == self.doc.selected)
        if present > shown:
            it = self.legend.item(shown)
            it.setData(QtCore.Qt.ItemDataRole.UserRole, None)
            it.setIcon(QtGui.QIcon())
            set_text(it, f"… {present - shown} more classes")
        self.legend.blockSignals(False)
        self._fit_legend_width()

    def _fit_legend_width(self) -> None:
        """As wide as the legend's rows need, within 170 … 240 pixels."""
        fm = self.legend.fontMetrics()
        need = max((fm.horizontalAdvance(self.legend.item(i).text()) for i in range(self.legend.count())), default=0)
        width = int(min(max(170, need + 14 + 24 + self.legend.frameWidth() * 2), 240))
        if width != self.legend.maximumWidth():
            self.legend.setMaximumWidth(width)

    def _icon(self, j: int) -> QtGui.QIcon:
        pm = QtGui.QPixmap(14, 14)
        pm.fill(style.class_color(j))
        return QtGui.QIcon(pm)

    def _on_selection(self, j: int) -> None:
        if not partition_of(self.doc.analysis).is_4tle:
            self._draw(self.doc.analysis)  # the selected class has a path of its own
        else:
            self.item.set_selected(j)
        if self.mode == "image":
            self._draw(self.doc.analysis)
        for i in range(self.legend.count()):
            it = self.legend.item(i)
            it.setSelected(it.data(QtCore.Qt.ItemDataRole.UserRole) == j)

    # ------------------------------------------------------------------ other partitions
    def _draw_partition(self, a, p) -> None:
        """The refined triangle under ``p`` (not 4T-LE): polygons by class at the document's level,
        or at the finest level with at most :data:`PARTITION_FACES` faces (fewer while dragging)."""
        self._vector_key = self._live_key = self._image_key = None
        self.image.setVisible(False)
        self.outline_mask = None
        self.mode = "vector"
        self.render_scale = 1.0
        level = a.level
        if not can_mesh(p):
            self._no_partition_mesh(a, p, f"the {p.label} mesh is not drawn yet; the classes and "
                                          "counts in the other views are exact")
            return
        live = self.doc.dragging and not self._picture
        d = partition_level(p.pieces, level, PARTITION_DRAG_FACES if live else PARTITION_FACES)
        key = (a.triangle, p.key, d)
        graph = getattr(a, "graph", None)
        transform = _unit_transform(a.triangle.vertices) if live else None
        topo = None
        if transform is not None and graph is not None and self._plive is not None:
            with contextlib.suppress(FourtleError):
                topo = partition_topology(a.triangle, p, d, graph)
        moved = topo is not None and self._plive[0] == topo
        if moved and self._pmesh_key != key:
            # a drag that keeps the faces and labels: the same mesh on the new triangle's points
            old = self.partition_mesh
            self.partition_mesh = dataclasses.replace(
                old, points=grid_points(a.triangle, old.grid, old.denominator), graph=graph)
            self._pmesh_key = key
        elif self._pmesh_key != key:
            try:
                mesh = refine_partition(a.triangle, p, d, graph=graph)
            except FourtleError as e:
                self._no_partition_mesh(a, p, str(e))
                return
            self.partition_mesh, self._pmesh_key = mesh, key
        mesh = self.partition_mesh
        self.drawn_level = d
        present = self._partition_present()
        rgba = self._partition_rgba(present)
        sel = self.doc.selected if self._picture_selection else -1
        order, glabels, colours, sel_group = _colour_groups(mesh.labels, present, rgba, sel)
        groups = Mesh(mesh.points, mesh.faces[order], glabels, d)
        gkey = (order.tobytes(), glabels.tobytes())
        self._outline_pen(self._face_pixels(a))
        ol = self._partition_outline_level(a, p, mesh)
        self.outline_level = ol
        self.item.set_raster(transform is not None and not self.settled)
        if moved and self._plive[1] == (ol, gkey):
            # the paths built on the grid coordinates are moved by the triangle's affine map
            self.item.set_transform(transform, np.asarray(a.triangle.vertices, np.float64))
            self.item.set_colours(colours)
        else:
            lines = None
            if ol:
                lines = mesh if ol == d else refine_partition(a.triangle, p, ol, graph=mesh.graph)
            if transform is not None:
                unit = (mesh.grid / mesh.denominator, None if lines is None else lines.grid / lines.denominator)
                self.item.set_mesh(groups, colours, lines, unit=unit, transform=transform)
                if graph is not None:
                    with contextlib.suppress(FourtleError):
                        topo = topo or partition_topology(a.triangle, p, d, graph)
                self._plive = None if topo is None else (topo, (ol, gkey))
            else:
                self.item.set_mesh(groups, colours, lines)
                self._plive = None
        self.item.set_selected(sel_group)
        self.item.setVisible(True)
        self._update_notes(a, len(present))
        self._update_partition_status(a, p)

    def _no_partition_mesh(self, a, p, why: str) -> None:
        self.partition_mesh = self._pmesh_key = self._plive = None
        self.drawn_level = self.outline_level = None
        self.item.set_mesh(None)
        self._update_notes(a, 0)
        set_text(self.status, f"{p.label}, level {a.level}: {why[:1].lower() + why[1:]}".rstrip(".") + ".")

    def _partition_present(self) -> np.ndarray:
        """The classes of the drawn faces, ascending."""
        m = self.partition_mesh
        return np.zeros(0, np.int64) if m is None else np.unique(m.labels)

    def _pclass_angles(self, j: int) -> tuple[float, float, float]:
        """``(γ, β, α)`` of class ``j`` of the drawn mesh's graph, in degrees."""
        return tuple(math.degrees(x) for x in self.partition_mesh.graph.angles[j])  # type: ignore[return-value]

    def _partition_alpha_range(self, present) -> tuple[float, float]:
        al = [self._pclass_angles(int(j))[2] for j in present] or [0.0]
        return float(min(al)), float(max(al))

    def _partition_rgba(self, present: np.ndarray) -> np.ndarray:
        """``(len(present), 4)`` uint8 colours of the classes ``present``: their class colours, or
        their smallest angles on the colour bar."""
        if self.colour_by == "class":
            return _class_rgba(int(present.max()) + 1 if present.size else 0)[present]
        al = np.array([self._pclass_angles(int(j))[2] for j in present], np.float64)
        lo, hi = self._partition_alpha_range(present)
        s = np.zeros(len(al)) if hi <= lo else (al - lo) / (hi - lo)
        return colormap().map(s, mode="byte").astype(np.uint8)

    def _partition_angle_rgba(self, n: int) -> np.ndarray:
        present = np.arange(n)
        return self._partition_rgba(present) if self.partition_mesh is not None else _class_rgba(n).copy()

    def _partition_outline_level(self, a, p, mesh) -> int | None:
        """The finest level ``<=`` the drawn one whose face outlines cover at most :data:`MAX_INK`
        of the picture (one-pixel pens; by the actual faces' edge length over their area on
        screen), None when even level 1's would not.  Held during a drag."""
        d = mesh.level
        if d == 0:
            return None
        held = self._pol_held
        if self.doc.dragging and held is not None and held[0] == (p.key, d):
            return held[1]
        sx, sy = self.vb.viewPixelSize()
        chosen = None
        if sx > 0 and sy > 0 and math.isfinite(sx) and math.isfinite(sy):
            m, cur = d, mesh
            while m >= 1:
                with np.errstate(all="ignore"):
                    ink = outline_ink(cur.points / np.array([sx, sy]), cur.faces)
                if math.isfinite(ink) and ink <= MAX_INK:
                    chosen = m
                    break
                m -= 1
                if m >= 1:
                    cur = refine_partition(a.triangle, p, m, graph=mesh.graph)
        self._pol_held = ((p.key, d), chosen)
        return chosen

    def _partition_key(self, rows: bool) -> tuple[str, list, tuple[float, float] | None]:
        present = self._partition_present()
        note = self._stretch_words() if self.stretch > 1.0 else ""
        bar = self._partition_alpha_range(present) if self.colour_by == "smallest-angle" and present.size else None
        out = []
        if bar is None and rows and present.size:
            shown = present[:KEY_ROWS]
            d = self._partition_decimals(present[:60])
            out = [(style.class_color(int(j)), f"{style.class_name(int(j))}  "
                    f"{' '.join(f'{x:.{d}f}°' for x in self._pclass_angles(int(j)))}") for j in shown]
            if present.size > shown.size:
                out.append((None, f"… {present.size - shown.size} more classes"))
        return note, out, bar

    def _partition_decimals(self, present) -> int:
        """Decimals at which the classes ``present`` print apart, and the smallest angle shows a digit."""
        angles = {self._pclass_angles(int(j)) for j in present}
        d = 12
        for k in range(1, 13):
            if len({tuple(f"{x:.{k}f}" for x in t) for t in angles}) == len(angles):
                d = k
                break
        smallest = min((x for t in angles for x in t if x > 0), default=1.0)
        return max(d, min(12, -math.floor(math.log10(smallest)))) if smallest < 1 else d

    def _update_partition_status(self, a, p) -> None:
        m, d = a.level, self.drawn_level
        faces = p.pieces ** m
        n = len(self._partition_present())
        txt = f"{p.label}, level {m}: {faces:,} triangles"
        if d != m:
            why = "while dragging" if self.doc.dragging and not self._picture else "as polygons"
            txt += (f"; drawn at level {d} ({p.pieces ** d:,} triangles, the most drawn {why}; "
                    "the counts are the level's)")
        txt += f", coloured by {'class' if self.colour_by == 'class' else 'smallest angle'}: "
        txt += f"{n} {'class' if n == 1 else 'classes'} in the picture."
        if not p.conforming and d:
            txt += " Not conforming: hanging vertices (inside a neighbour's edge) drawn as they are."
        if self.stretch > 1.0:
            txt += f" Affine view: {self._stretch_words()}, to fill the view (“true shape”: equal aspect)."
        if self.outline_level:
            txt += f" Outlines: level-{self.outline_level} faces."
        elif d:
            txt += " No outlines: faces too small on screen (zoom in)."
        cap = getattr(a, "cap_text", None)
        if cap:
            txt += f" Class search {cap}."
        set_text(self.status, txt)

    def _update_partition_legend(self) -> None:
        m = self.partition_mesh
        present = self._partition_present()
        counts = np.bincount(m.labels) if m is not None else np.zeros(0, np.int64)
        shown = present[:60]
        rows = shown.size + (1 if present.size > shown.size else 0)
        self.legend.blockSignals(True)
        while self.legend.count() > rows:
            self.legend.takeItem(self.legend.count() - 1)
        while self.legend.count() < rows:
            self.legend.addItem(QtWidgets.QListWidgetItem())
        d = self._partition_decimals(shown) if shown.size else 1
        for i, j in enumerate(int(x) for x in shown):
            it = self.legend.item(i)
            if it.data(QtCore.Qt.ItemDataRole.UserRole) != j:
                it.setData(QtCore.Qt.ItemDataRole.UserRole, j)
                it.setIcon(self._icon(j))
            ang = self._pclass_angles(j)
            set_text(it, f"{style.class_name(j)}  " + " ".join(f"{x:.{d}f}°" for x in ang))
            kind = "obtuse" if ang[0] > 90 + 1e-9 else "acute" if ang[0] < 90 - 1e-9 else "right (or nearly)"
            it.setToolTip(f"{style.class_name(j)}: γ, β, α = {style.angles_text(ang)} ({kind}); "
                          f"{int(counts[j]):,} faces at level {self.drawn_level}")
            if it.isSelected() != (j == self.doc.selected):
                it.setSelected(j == self.doc.selected)
        if present.size > shown.size:
            it = self.legend.item(shown.size)
            it.setData(QtCore.Qt.ItemDataRole.UserRole, None)
            it.setIcon(QtGui.QIcon())
            set_text(it, f"… {present.size - shown.size} more classes")
        self.legend.blockSignals(False)
        self._fit_legend_width()

    def _partition_face_at(self, x: float, y: float) -> int:
        """Class of the drawn face holding ``(x, y)`` (-1 outside): a point-in-triangle test on
        the drawn faces (at most :data:`PARTITION_FACES`)."""
        m = self.partition_mesh
        if m is None:
            return -1
        t = m.points[m.faces]  # (F, 3, 2)
        with np.errstate(all="ignore"):
            d = [(t[:, (k + 1) % 3, 0] - t[:, k, 0]) * (y - t[:, k, 1])
                 - (t[:, (k + 1) % 3, 1] - t[:, k, 1]) * (x - t[:, k, 0]) for k in range(3)]
        inside = ((d[0] >= 0) & (d[1] >= 0) & (d[2] >= 0)) | ((d[0] <= 0) & (d[1] <= 0) & (d[2] <= 0))
        hit = np.flatnonzero(inside)
        return int(m.labels[hit[0]]) if hit.size else -1

    # ------------------------------------------------------------------ interaction
    def face_at(self, x: float, y: float) -> int:
        """Class of the drawn level's face under ``(x, y)``, -1 outside the triangle."""
        a = self.doc.analysis
        if self.drawn_level is None:
            return -1
        if not partition_of(a).is_4tle:
            return self._partition_face_at(x, y)
        loc = locate(a.triangle, a.orbit, self.drawn_level, [x], [y], id_level=0)
        return int(loc.labels[0])

    def _hover(self, pos) -> None:
        if not self.vb.sceneBoundingRect().contains(pos):
            return
        self._hover_scene = QtCore.QPointF(pos)
        self._refresh_hover()

    def _refresh_hover(self) -> None:
        """The readout for the point under the pointer in the current triangle."""
        if self._hover_scene is None:
            return
        p = self.vb.mapSceneToView(self._hover_scene)
        j = self.face_at(p.x(), p.y())
        if j < 0:
            set_text(self.hover_label, " ")
            return
        a = self.doc.analysis
        if not partition_of(a).is_4tle:
            set_text(self.hover_label, f"Face under the pointer (level {self.drawn_level}): class "
                                       f"{style.class_name(j)} (γ, β, α = "
                                       f"{style.angles_text(self._pclass_angles(j))})")
            return
        c = a.classes[j]
        set_text(self.hover_label, f"Face under the pointer: class {style.class_name(j)} "
                                   f"(γ, β, α = {style.angles_text(c.angles_deg)})")

    def _clicked(self, ev) -> None:
        if ev.double():
            self.fit()
            return
        if ev.button() != QtCore.Qt.MouseButton.LeftButton:
            return
        p = self.vb.mapSceneToView(ev.scenePos())
        j = self.face_at(p.x(), p.y())
        self.doc.select(-1 if j == self.doc.selected else j)

    def _legend_clicked(self, it: QtWidgets.QListWidgetItem) -> None:
        j = it.data(QtCore.Qt.ItemDataRole.UserRole)
        if j is not None:
            self.doc.select(-1 if j == self.doc.selected else int(j))

    def set_playing(self, on: bool) -> None:
        """Animate levels 0 … MAX_DRAWN_LEVEL (one level change per tick, merged into one undo)."""
        if self.play.isChecked() != on:
            self.play.setChecked(on)
            return
        self.play.setText("⏸" if on else "▶")
        if on:
            if self.doc.level >= MAX_DRAWN_LEVEL:
                self.doc.set_level(0)
            self.play_timer.start()
        else:
            self.play_timer.stop()

    def _play_step(self) -> None:
        if self.doc.level >= MAX_DRAWN_LEVEL:
            self.set_playing(False)
            return
        self.doc.set_level(self.doc.level + 1)
