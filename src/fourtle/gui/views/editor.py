"""The triangle editor: three draggable vertices, live angle and edge labels.

Made for the flat triangles of the paper as much as for the round ones.  The picture is always
true to shape (equal aspect; the editor has no stretch option).  Fit the triangle with F, a
double-click on the plot or the Fit button; a preset or a typed triangle (any change that does not
move just one vertex, or that moves one out of sight) is fitted by itself.  Otherwise the zoom is
the user's (wheel: zoom about the pointer; right-, middle- or left-drag on the background: pan),
kept across nudges, undo, redo and level changes.  Shift while dragging moves the vertex by a
tenth of the mouse's motion (a precision drag); the arrow keys move the selected vertex by 1% of
the visible width (Shift: 10%), on the grid when snapping.  A press where handles overlap takes
the one whose centre is nearest (ties: the selected vertex).  Vertex labels sit outside the
triangle, clear of every handle; :meth:`TriangleEditor.picture_mode` hides the handles (and the
selection highlight) while a picture is taken.
"""

from __future__ import annotations

import contextlib
import math
from typing import Iterator

import numpy as np
import pyqtgraph as pg
from pyqtgraph import functions as fn
from PySide6 import QtCore, QtGui, QtWidgets

from .. import style
from ..document import Document, Preview
from ..items import (MAX_RANGE, Caption, Curve, DoubleClickFits, LabelsItem, equal_aspect_plot, fast_axis_items,
                     light_plot_item, safe_range, set_text)

VERTEX_NAMES = "ABC"
GRID_STEPS = (1 / 16, 1 / 64, 1 / 256, 1 / 1024)  # powers of two: snapped vertices stay exact
#: a Shift-drag moves the vertex by this fraction of the mouse's motion
PRECISION = 0.1
#: an arrow nudge moves the vertex by this fraction of the visible width (Shift: ten times more)
NUDGE = 0.01
#: the handles' diameter, and the radius (pixels) around a handle's centre a press grabs it in
HANDLE_SIZE = 13
GRAB_PX = 9.0
#: room (pixels) a handle takes on screen: its radius and its pen
HANDLE_RADIUS_PX = HANDLE_SIZE / 2 + 1.5
#: gap (pixels) between a handle and its vertex's label
LABEL_GAP_PX = 4.0
#: a fit leaves this many pixels beside and above/below the triangle for the vertex labels
FIT_ROOM_PX = (112.0, 40.0)
#: ... but never more than this fraction of the plot on each side
FIT_ROOM_MAX = 0.3
#: a plot narrower than this (pixels) has smaller vertex labels
NARROW_PX = 300


def _span(lo: np.ndarray, hi: np.ndarray) -> float:
    """The larger side of the box ``lo … hi``, finite (halves first, so ±1e308 do not overflow)."""
    half = max(hi[0] / 2 - lo[0] / 2, hi[1] / 2 - lo[1] / 2)
    return 2 * float(min(half, MAX_RANGE / 2)) if math.isfinite(half) else MAX_RANGE


def _unit(a: np.ndarray) -> np.ndarray:
    """``a`` scaled to length 1; zeros when it has no finite direction (zero, inf or NaN)."""
    with np.errstate(all="ignore"):
        n = np.hypot(*a)
        if not math.isfinite(n) or n <= 0:
            m = np.max(np.abs(a)) if np.all(np.isfinite(a)) else 0.0
            if m > 0:  # a finite vector whose length overflows: scale it first
                return _unit(a / m)
            return np.zeros(2)
        return a / n


class VertexHandle(pg.TargetItem):
    """A vertex the user drags; it reports start, moves and finish, and never moves itself.

    The editor places the handle where the document says the vertex is, so snapping, undo and
    degenerate positions are all decided in one place.  Where handles overlap, the editor decides
    which vertex a press takes (the nearest centre), whichever handle Qt gave the event to.
    """

    def __init__(self, k: int, editor: "TriangleEditor"):
        super().__init__(pos=(0, 0), size=HANDLE_SIZE, symbol="o", pen=pg.mkPen("k", width=1.5),
                         brush=pg.mkBrush(255, 255, 255, 230), hoverPen=pg.mkPen("#d62728", width=2),
                         hoverBrush=pg.mkBrush("#ffd0d0"), movable=True)
        self.k = k
        self._editor = editor
        self.setZValue(20)
        self.setToolTip(f"Vertex {VERTEX_NAMES[k]}: drag it (Shift: precision ×{PRECISION:g}); click it "
                        f"(or press {VERTEX_NAMES[k]}) and the arrow keys nudge it by 1% of the visible "
                        "width (Shift: 10%)")

    def hoverEvent(self, ev):  # noqa: N802 - pyqtgraph's name
        # only the handle a press would take lights up
        if not ev.isExit() and self._editor.pick(ev.scenePos()) != self.k:
            self.setMouseHover(False)
            return
        super().hoverEvent(ev)

    def mouseDragEvent(self, ev):  # noqa: N802 - pyqtgraph's name
        if ev.button() != QtCore.Qt.MouseButton.LeftButton or not self._editor._drag_event(ev):
            ev.ignore()

    def mouseClickEvent(self, ev):  # noqa: N802
        if ev.button() == QtCore.Qt.MouseButton.LeftButton:
            k = self._editor.pick(ev.scenePos())
            ev.accept()
            self._editor.set_selected_vertex(self.k if k is None else k)


class _EditorViewBox(DoubleClickFits, pg.ViewBox):
    """Zoom and pan that keep the aspect: the wheel zooms both axes about the pointer, a right,
    middle or left drag on the background pans, a double-click fits; a left drag near a vertex
    moves that vertex."""

    def __init__(self, editor: "TriangleEditor"):
        super().__init__(enableMenu=False)  # plain_plot has no menu: pyqtgraph's is not built to be dropped
        self._editor = editor

    def wheelEvent(self, ev, axis=None):  # noqa: N802 - pyqtgraph's name
        super().wheelEvent(ev, None)  # over an axis too: both axes, or the picture would stretch

    def mouseDragEvent(self, ev, axis=None):  # noqa: N802
        b = ev.button()
        if b == QtCore.Qt.MouseButton.LeftButton and self._editor._drag_event(ev):
            return
        if b == QtCore.Qt.MouseButton.RightButton:  # pyqtgraph's right drag scales; here it pans
            ev.accept()
            tr = fn.invertQTransform(self.childGroup.transform())
            d = tr.map(ev.lastPos()) - tr.map(ev.pos())
            self._resetTarget()
            self.translateBy(x=d.x(), y=d.y())
            self.sigRangeChangedManually.emit(self.state["mouseEnabled"])
            return
        super().mouseDragEvent(ev, None)



class _EditorPlot(pg.PlotWidget):
    """The plot, with arrow keys routed to the editor (before QGraphicsView scrolls with them)."""

    def __init__(self, editor: "TriangleEditor"):
        super().__init__(background=style.BACKGROUND, **light_plot_item(viewBox=_EditorViewBox(editor),
                                                                       axisItems=fast_axis_items()))
        self._editor = editor
        self.setFocusPolicy(QtCore.Qt.FocusPolicy.StrongFocus)

    def keyPressEvent(self, ev):  # noqa: N802
        if not self._editor.handle_key(ev):
            super().keyPressEvent(ev)


class EditorLabels(LabelsItem):
    """The vertex and edge labels, each pushed out from its point along a direction of its own and
    kept clear of the handles, of each other and (when it can) of the plot's edges.

    ``set_labels`` takes ``(x, y, text, colour, bold, size, underline, dx, dy, gap)``: the label's
    box lies beyond ``gap`` pixels from ``(x, y)`` in the screen direction ``(dx, dy)`` (y down),
    or turned from it as little as it takes to clear what was placed before and the obstacles.
    """

    #: turns (degrees) tried from a label's own direction, nearest first, then further out
    TURNS = (0, 25, -25, 50, -50, 75, -75, 100, -100, 130, -130, 160, -160, 180)
    FURTHER = (0.0, 10.0, 24.0)

    def __init__(self):
        super().__init__(10.0, centred=True)
        self._obstacles: list[tuple[float, float]] = []
        self._obstacle_px = HANDLE_RADIUS_PX
        self.placed_texts: list[str] = []  # the texts of ``placed``, box for box (tests)

    def _label(self, a) -> tuple:
        # LabelsItem's label, then the direction (dx, dy) it leans and its gap from the point
        return (*super()._label(a), float(a[7]), float(a[8]), float(a[9]))

    def set_obstacles(self, points, radius_px: float) -> None:
        """Circles of ``radius_px`` pixels around the data points ``points`` no label may cover."""
        pts = [(float(x), float(y)) for x, y in points]
        if pts != self._obstacles or radius_px != self._obstacle_px:
            self._obstacles, self._obstacle_px = pts, float(radius_px)
            self.update()

    def paint(self, p: QtGui.QPainter, *_):
        tr = p.transform()
        vb = self.getViewBox()
        view = tr.mapRect(vb.viewRect()) if vb is not None else None
        if view is not None:
            self._make_grid(tr, view)  # the triangle's edges, its arc: labels stand beside them
        p.save()
        p.resetTransform()
        r = self._obstacle_px
        blocks = []
        for x, y in self._obstacles:
            c = tr.map(QtCore.QPointF(x, y))
            if math.isfinite(c.x()) and math.isfinite(c.y()):
                blocks.append(QtCore.QRectF(c.x() - r, c.y() - r, 2 * r, 2 * r))
        sized = []
        for x, y, text, colour, bold, size, underline, dx, dy, gap in self._labels:
            font, fm = self._font(bold, size, underline)
            sized.append((tr.map(QtCore.QPointF(x, y)), fm.horizontalAdvance(text) + 4, fm.height(), dx, dy, gap))
        # first every label that fits where it points (the apex of a flat triangle above it, say),
        # then the others, turned as little as they must
        boxes: list = [None] * len(sized)
        for i, (at, w, h, dx, dy, gap) in enumerate(sized):
            if view is not None and not view.contains(at):
                boxes[i] = False  # its point is out of sight: a label there would be cut
                continue
            box = self._place(at, w, h, dx, dy, gap, [b for b in boxes if isinstance(b, QtCore.QRectF)] + blocks, view,
                              turns=(0,), further=(0.0,))
            if box is not None:
                boxes[i] = box
        for i, (at, w, h, dx, dy, gap) in enumerate(sized):
            if boxes[i] is None:
                taken = [b for b in boxes if isinstance(b, QtCore.QRectF)] + blocks
                # turned, then (a plot too small to keep clear of the edges) over an edge rather
                # than over another label or a handle, then pushed inside the plot whatever it covers
                boxes[i] = (self._place(at, w, h, dx, dy, gap, taken, view)
                            or self._place(at, w, h, dx, dy, gap, taken, view, grid=False)
                            or self._place(at, w, h, dx, dy, gap, taken, view, grid=False, strict=False))
        placed: list[QtCore.QRectF] = []
        texts: list[str] = []
        for box, (_x, _y, text, colour, bold, size, underline, *_rest) in zip(boxes, self._labels):
            if box is False:
                continue
            font, _fm = self._font(bold, size, underline)
            placed.append(box)
            texts.append(text)
            self._draw_box(p, box, text, font, colour)
        p.restore()
        self.placed, self.placed_texts = placed, texts

    def _place(self, at, w, h, dx, dy, gap, blocks, view, turns=TURNS, further=FURTHER,
               strict=True, grid=True) -> QtCore.QRectF | None:
        """The box of a label: clear of ``blocks``, of the avoided items (if ``grid``) and inside
        ``view``; None if there is none and ``strict``, else the first clear box (or the first box)
        tried, moved inside ``view``."""
        base = math.atan2(dy, dx) if (dx or dy) else -math.pi / 2
        ax, ay = at.x(), at.y()
        # plain numbers, not a QRectF per candidate (QRectF.intersects and contains, written out):
        # a flat triangle's labels try dozens of places on every frame of a drag
        # a pixel apart at least: boxes that touch read as one text
        edges = [(o.left() - 1, o.top() - 1, o.right() + 1, o.bottom() + 1) for o in blocks]
        if view is not None:
            vl, vt, vr, vb = view.left(), view.top(), view.right(), view.bottom()
        first = clear = None
        # a box above or below its point may also slide sideways until its end is over the point
        # (a vertex near the plot's edge, where a centred box would not fit)
        slide = (0.0,) if strict and len(turns) == 1 else (0.0, -(w / 2 - 6), w / 2 - 6)
        for extra, turn, shift in ((e, t, s) for e in further for t in turns for s in slide):
            a = base + math.radians(turn)
            ux, uy = math.cos(a), math.sin(a)
            if shift and abs(uy) < 0.7:
                continue
            # the box's centre so far out that the whole box is beyond `gap` along (ux, uy)
            d = gap + extra + abs(ux) * w / 2 + abs(uy) * h / 2
            left, top = ax + ux * d - w / 2 + shift, ay + uy * d - h / 2
            right, bottom = left + w, top + h
            if first is None:
                first = (left, top)
            if any(left < orr and ol < right and top < ob and ot < bottom for ol, ot, orr, ob in edges) \
                    or (grid and not self._free_box(left, top, w, h)):
                continue
            if view is None or (vl <= left and right <= vr and vt <= top and bottom <= vb):
                return QtCore.QRectF(left, top, w, h)
            if clear is None:
                clear = (left, top)  # clear of everything, though past the plot's edge
        if strict:
            return None
        left, top = clear if clear is not None else first
        if view is not None:  # never cut: pushed inside the plot, even onto what it would avoid
            left = min(max(left, vl), vr - w) if w <= vr - vl else vl
            top = min(max(top, vt), vb - h) if h <= vb - vt else vt
        return QtCore.QRectF(left, top, w, h)


class TriangleEditor(QtWidgets.QWidget):
    """The triangle on an equal-aspect plot; vertices dragged, nudged and snapped.

    Parameters
    ----------
    document : the window's :class:`Document`; the editor writes to it only through its edits
        (``begin_drag`` / ``drag_to`` / ``end_drag`` and ``move_vertex``).
    """

    snapChanged = QtCore.Signal(bool)

    def __init__(self, document: Document, parent: QtWidgets.QWidget | None = None):
        super().__init__(parent)
        self.doc = document
        self.snap = False
        self.grid_step = GRID_STEPS[1]
        self.selected_vertex = 2
        self._highlight = True  # the selected vertex's label underlined (off in pictures)
        self.plot, pi, self.vb = equal_aspect_plot(widget=_EditorPlot(self))
        self.plot.setObjectName("editorPlot")
        self.plot.setToolTip(f"Drag a vertex (Shift: precision ×{PRECISION:g}); A, B, C pick the vertex the "
                             "arrow keys nudge by 1% of the visible width (Shift: 10%); F, a double-click or "
                             "Fit frames the triangle; the wheel zooms; right- or middle-drag pans")
        pi.showGrid(x=True, y=True, alpha=0.25)
        self.vb.disableAutoRange()

        self._fill = QtWidgets.QGraphicsPolygonItem()
        self._fill.setBrush(QtGui.QBrush(QtGui.QColor(47, 126, 216, 40)))
        self._fill.setPen(pg.mkPen("#1a1a1a", width=2, cosmetic=True))
        self.vb.addItem(self._fill)
        self._longest = Curve(pen=pg.mkPen(style.OBTUSE, width=5))
        self._longest.setZValue(5)
        self.vb.addItem(self._longest)
        self._arc = Curve(pen=pg.mkPen("#d62728", width=2.5))
        self._arc.setZValue(6)
        self.vb.addItem(self._arc)
        self._attempt = Curve(pen=pg.mkPen(style.DEGENERATE, width=2,
                                         style=QtCore.Qt.PenStyle.DashLine))
        self._attempt.setZValue(7)
        self.vb.addItem(self._attempt)
        self.handles = [VertexHandle(k, self) for k in range(3)]
        for h in self.handles:
            self.vb.addItem(h)
        # the three angles and three lengths, one item (placed apart from each other and the handles)
        self.labels = EditorLabels()
        self.labels.setZValue(15)
        self.labels.avoid([self._fill, self._longest, self._arc, self._attempt])
        self.vb.addItem(self.labels)
        self.info = Caption(3, max_lines=9)  # its lengths and angles whole in a narrow editor
        self.info.setObjectName("editorInfo")
        self.info.setToolTip("The triangle t₀ being edited: sorted angles γ ≥ β ≥ α")
        self.fit_button = QtWidgets.QToolButton()
        self.fit_button.setObjectName("editorFit")
        self.fit_button.setText("Fit")
        self.fit_button.setToolTip("Zoom onto the whole triangle (F, or double-click the plot)")
        self.fit_button.clicked.connect(self.fit)
        top = QtWidgets.QHBoxLayout()
        top.setContentsMargins(0, 0, 0, 0)
        top.addWidget(self.info, 1)
        top.addWidget(self.fit_button, 0, QtCore.Qt.AlignmentFlag.AlignTop)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addLayout(top)
        lay.addWidget(self.plot, 1)

        self._vertices = document.triangle.vertices
        self._error: str | None = None
        self._drag: tuple | None = None  # (k, vertex at the start, press point) of this editor's drag
        self._own = False  # the document is changing because of this editor's nudge
        self.vb.sigRangeChanged.connect(self._view_changed)
        self._user_view = False
        self._zoom: tuple | None = None  # the user's view: its centre and data units per pixel
        self.vb.sigRangeChangedManually.connect(self._user_moved_view)
        self.vb.sigResized.connect(self._resized)
        document.changed.connect(self._on_changed)
        document.previewChanged.connect(self._on_preview)
        document.selectionChanged.connect(lambda _j: self._update_info())
        self._show(document.triangle.vertices, None)
        self.fit()

    # ------------------------------------------------------------------ document -> view
    def _on_changed(self, _analysis) -> None:
        new = self.doc.triangle.vertices
        refit = not self._own and self._drag is None and self._needs_fit(self._vertices, new)
        self._show(new, None)
        if refit:
            self.fit()

    def _on_preview(self, preview: Preview | None) -> None:
        if preview is None:  # drag over: back to the document's triangle
            self._show(self.doc.triangle.vertices, None)
        elif preview.error:
            self._show(preview.vertices, preview.error)

    def _needs_fit(self, old, new) -> bool:
        """A change the user did not make here, to be fitted: more than one vertex moved (a
        preset, a typed triangle, a shape set in the shape editor), or a moved vertex is out of sight."""
        moved = [k for k in range(3) if tuple(old[k]) != tuple(new[k])]
        if len(moved) > 1:
            return True
        (x0, x1), (y0, y1) = self.vb.viewRange()
        return any(not (x0 <= new[k][0] <= x1 and y0 <= new[k][1] <= y1) for k in moved)

    def _show(self, vertices, error: str | None) -> None:
        self._vertices, self._error = vertices, error
        for h, v in zip(self.handles, vertices):
            h.setPos(v)
        t = self.doc.triangle
        v = np.asarray(t.vertices)
        if error is None:
            self._fill.setPolygon(QtGui.QPolygonF([QtCore.QPointF(x, y) for x, y in v]))
            self._fill.show()
            self._attempt.setData([], [])
            p, q, x = t.roles()
            self._longest.setData(v[[p, q], 0], v[[p, q], 1])
            self._draw_arc(t, v)
        else:
            # the last valid triangle stays faint; the attempted one is dashed red
            a = np.asarray(vertices)
            loop = np.vstack([a, a[:1]])
            self._attempt.setData(loop[:, 0], loop[:, 1])
            self._fill.hide()
            self._longest.setData([], [])
            self._arc.setData([], [])
        self._place_labels()
        self._update_info()

    def _user_moved_view(self, *_):
        (x0, x1), (y0, y1) = self.vb.viewRange()
        self._user_view = True
        self._zoom = ((x0 / 2 + x1 / 2, y0 / 2 + y1 / 2), (x1 - x0) / max(self.vb.width(), 1.0))

    def _resized(self, *_):
        """A fitted view is fitted again; the user's zoom keeps its centre and scale (an axis whose
        tick labels widen by a pixel would otherwise rescale it)."""
        if not self._user_view:
            if not self.doc.dragging:
                self.fit()
            return
        if self._zoom is not None:
            (cx, cy), s = self._zoom
            w, h = self.vb.width(), self.vb.height()
            if math.isfinite(s) and s > 0 and w > 0 and h > 0:
                self.vb.setRange(xRange=safe_range(cx, cx, s * w / 2), yRange=safe_range(cy, cy, s * h / 2),
                                 padding=0)

    def _view_changed(self, *_):
        if self._error is None:
            t = self.doc.triangle
            self._draw_arc(t, np.asarray(t.vertices))
        self._place_labels()

    def _draw_arc(self, t, v) -> None:
        """The obtuse (or right) angle, marked with an arc at its vertex: inside the triangle (at
        most 0.6 of the vertex's height over the longest edge) unless that is under 12 pixels."""
        if not (t.obtuse or t.right):
            self._arc.setData([], [])
            return
        _, _, x = t.roles()
        o = v[x]
        with np.errstate(all="ignore"):
            a, b = v[(x + 1) % 3] - o, v[(x + 2) % 3] - o
            r = 0.25 * min(np.hypot(*a), np.hypot(*b))
            height = abs(a[0] * b[1] - a[1] * b[0]) / np.hypot(*(b - a))
            px = self.vb.viewPixelSize()[0] if self.vb.width() > 0 else 0.0
            if math.isfinite(height) and math.isfinite(px):
                r = min(r, max(0.6 * height, 12 * px))
            if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and math.isfinite(r)):
                self._arc.setData([], [])  # beyond the floats (coordinates near 1e308)
                return
            t0, t1 = math.atan2(a[1], a[0]), math.atan2(b[1], b[0])
            d = (t1 - t0 + math.pi) % (2 * math.pi) - math.pi
            th = t0 + np.linspace(0, d, 40)
            xs, ys = o[0] + r * np.cos(th), o[1] + r * np.sin(th)
        self._arc.setData(xs, ys)

    # ------------------------------------------------------------------ zoom
    def fit(self) -> None:
        """Frame the whole triangle (the attempted one while a drag is degenerate), true to shape,
        with room around it for the vertex labels; the view is the editor's again (a resize refits)."""
        v = np.asarray(self._vertices, float)
        w, h = float(self.vb.width()), float(self.vb.height())
        if w < 40 or h < 40:  # not laid out yet: a plausible plot
            w, h = 600.0, 400.0
        mx = min(FIT_ROOM_PX[0], FIT_ROOM_MAX * w)
        my = min(FIT_ROOM_PX[1], FIT_ROOM_MAX * h)
        with np.errstate(all="ignore"):  # coordinates near the float limits: halves, checked below
            lo, hi = v.min(0), v.max(0)
            half = hi / 2 - lo / 2
            centre = lo / 2 + hi / 2
            if not (np.all(np.isfinite(half)) and np.all(np.isfinite(centre))):
                half = np.array([MAX_RANGE / 2] * 2)
                centre = np.zeros(2)
            # data per pixel, the same on both axes, so the triangle fits inside the room left
            s = max(float(half[0]) / ((w - 2 * mx) / 2), float(half[1]) / ((h - 2 * my) / 2))
        if not math.isfinite(s) or s <= 0:
            s = _span(lo, hi) / w if math.isfinite(_span(lo, hi)) else MAX_RANGE / w
        self.vb.setRange(xRange=safe_range(centre[0], centre[0], s * w / 2),
                         yRange=safe_range(centre[1], centre[1], s * h / 2), padding=0)
        self._user_view = False
        self._zoom = None

    # ------------------------------------------------------------------ labels
    def _place_labels(self, *_):
        v = np.asarray(self._vertices, float)
        px, py = self.vb.viewPixelSize() if self.vb.width() > 0 else (1e-3, 1e-3)
        if not (np.isfinite(px) and np.isfinite(py)) or px <= 0 or py <= 0:
            px = py = 1e-3
        valid = self._error is None
        t = self.doc.triangle
        angles = t.vertex_angles_deg if valid else (float("nan"),) * 3
        lengths = t.edge_lengths if valid else (float("nan"),) * 3
        p, q, x = t.roles() if valid else (-1, -1, -1)
        angle_labels, edge_labels = [], []
        gap = HANDLE_RADIUS_PX + LABEL_GAP_PX
        # a plot squeezed narrower than its labels' room: smaller labels, still whole and beside
        size = 11.0 if self.vb.width() >= NARROW_PX else 9.0
        # coordinates near the float limits overflow on the way to pixels: every direction is
        # checked and replaced when it is not finite, so nothing warns and nothing NaN is drawn
        with np.errstate(all="ignore"):
            c = (v / 3).sum(0)
            scr = (v - c) / np.array([px, py])  # pixels from the centroid, y up, as the user sees them
            for k in range(3):
                # outside the triangle along the external bisector (away from the centroid), so
                # labels of two vertices that are close on screen (a flat triangle) go to opposite sides
                u = _unit(scr[(k + 1) % 3] - scr[k])
                w = _unit(scr[(k + 2) % 3] - scr[k])
                d = _unit(-(u + w))
                if not d.any():
                    d = _unit(scr[k])
                if not d.any():
                    d = np.array([0.0, 1.0])
                txt = f"{VERTEX_NAMES[k]}  {style.degrees(angles[k])}" if valid else VERTEX_NAMES[k]
                if math.isfinite(v[k, 0]) and math.isfinite(v[k, 1]):
                    angle_labels.append((v[k, 0], v[k, 1], txt, "#000000", True, size,
                                         self._highlight and k == self.selected_vertex, d[0], -d[1], gap))
                i, j = (k + 1) % 3, (k + 2) % 3
                e = scr[j] - scr[i]
                nrm = _unit(np.array([-e[1], e[0]]))
                mid = scr[i] / 2 + scr[j] / 2
                if np.dot(nrm, mid) < 0:
                    nrm = -nrm
                longest = valid and {i, j} == {p, q}
                # an edge shorter on screen than its label would crowd the vertex labels: the info
                # line above the plot lists every length anyway
                on_screen = np.hypot(*e)
                if valid and nrm.any() and math.isfinite(on_screen) and on_screen > 90:
                    ex_, ey_ = v[i] / 2 + v[j] / 2
                    if math.isfinite(ex_) and math.isfinite(ey_):
                        edge_labels.append((ex_, ey_, f"{lengths[k]:.4g}{' (longest)' if longest else ''}",
                                            style.OBTUSE if longest else "#333333", False, 10.0, False,
                                            nrm[0], -nrm[1], 7.0))
        # labels of points out of sight would be cut at the plot's edge: left out
        (vx0, vx1), (vy0, vy1) = self.vb.viewRange()
        angle_labels, edge_labels = ([lab for lab in labs if vx0 <= lab[0] <= vx1 and vy0 <= lab[1] <= vy1]
                                     for labs in (angle_labels, edge_labels))
        self.labels.set_obstacles([xy for xy in self._vertices if all(map(math.isfinite, xy))], HANDLE_RADIUS_PX)
        self.labels.set_labels(angle_labels + edge_labels)

    def _update_info(self) -> None:
        if self._error:
            set_text(self.info, f"<b style='color:{style.DEGENERATE}'>Degenerate triangle:</b> "
                              f"{self._error} The other views keep the last valid triangle.")
            return
        t = self.doc.triangle
        g, b, a = t.angles_deg
        kind = "obtuse" if t.obtuse else "right" if t.right else "acute"
        L = t.edge_lengths
        p, q, _ = t.roles()
        edges = []
        for k in range(3):
            name = f"{VERTEX_NAMES[(k + 1) % 3]}{VERTEX_NAMES[(k + 2) % 3]}"
            e = f"|{name}| = {L[k]:.6g}"
            if {(k + 1) % 3, (k + 2) % 3} == {p, q}:
                e = f"<span style='color:{style.OBTUSE}'><b>{e}</b> (longest)</span>"
            edges.append(e)
        mark = ", arc at the obtuse angle" if t.obtuse else ", arc at the right angle" if t.right else ""
        txt = (f"<b>t₀</b>: γ = {style.degrees(g)}, β = {style.degrees(b)}, α = {style.degrees(a)} ({kind}{mark})<br>"
               + ", &nbsp;".join(edges))
        if self.snap:
            txt += f" &nbsp;·&nbsp; snapping to 1/{round(1 / self.grid_step)}"
        set_text(self.info, txt)

    # ------------------------------------------------------------------ pictures
    @contextlib.contextmanager
    def picture_mode(self, keep_highlight: bool = False) -> Iterator["TriangleEditor"]:
        """While the ``with`` block runs, the plot shows no UI: the vertex handles are hidden, and
        the selected vertex's highlight (its underlined label) too unless ``keep_highlight``.

        Everything is put back afterwards, also when the block raises; nested blocks are fine.
        The labels keep their places, so a picture shows them where the screen does.
        """
        shown = [h for h in self.handles if h.isVisible()]
        before = self._highlight
        for h in shown:
            h.hide()
        self._highlight = before and keep_highlight
        self._place_labels()
        try:
            yield self
        finally:
            for h in shown:
                h.show()
            self._highlight = before
            self._place_labels()

    # ------------------------------------------------------------------ view -> document
    def pick(self, scene_pos) -> int | None:
        """The vertex a press at ``scene_pos`` takes: the handle whose centre is nearest, within
        :data:`GRAB_PX` pixels; the selected vertex among those as near as the nearest."""
        best, dist = None, math.inf
        near = []
        for k, xy in enumerate(self._vertices):
            c = self.vb.mapViewToScene(QtCore.QPointF(*xy))
            dd = math.hypot(c.x() - scene_pos.x(), c.y() - scene_pos.y())
            if math.isfinite(dd) and dd <= GRAB_PX:
                near.append((dd, k))
                if dd < dist:
                    best, dist = k, dd
        if best is not None and any(k == self.selected_vertex and dd <= dist + 0.5 for dd, k in near):
            return self.selected_vertex
        return best

    def _drag_event(self, ev) -> bool:
        """A left-button drag from a handle or the plot: the picked vertex follows the mouse (a
        tenth of its motion with Shift, measured from the press). False if it is not a vertex drag."""
        if ev.isStart():
            k = self.pick(ev.buttonDownScenePos())
            if k is None:
                self._drag = None
                return False
            press = self.vb.mapSceneToView(ev.buttonDownScenePos())
            self._drag = (k, tuple(self._vertices[k]), (press.x(), press.y()))
            self._drag_started(k)
        if self._drag is None:
            return False
        ev.accept()
        k, (x0, y0), (sx, sy) = self._drag
        m = self.vb.mapSceneToView(ev.scenePos())
        f = PRECISION if ev.modifiers() & QtCore.Qt.KeyboardModifier.ShiftModifier else 1.0
        self._drag_moved(k, (x0 + f * (m.x() - sx), y0 + f * (m.y() - sy)))
        if ev.isFinish():
            self._drag = None
            self._drag_finished(k)
        return True

    def _snapped(self, p):
        if not self.snap:
            return p
        s = self.grid_step
        return (round(p[0] / s) * s, round(p[1] / s) * s)

    def _drag_started(self, k: int) -> None:
        self.set_selected_vertex(k)
        self.doc.begin_drag(k)

    def _drag_moved(self, k: int, p) -> None:
        self.doc.drag_to(k, self._snapped(p))

    def _drag_finished(self, k: int) -> None:
        self.doc.end_drag()

    def set_selected_vertex(self, k: int) -> None:
        """The vertex the arrow keys move."""
        self.selected_vertex = k
        for i, h in enumerate(self.handles):
            h.setBrush(pg.mkBrush("#ffe08a" if i == k else (255, 255, 255, 230)))
        self._place_labels()

    def set_snap(self, on: bool, step: float | None = None) -> None:
        self.snap = bool(on)
        if step is not None:
            self.grid_step = float(step)
        self._update_info()
        self.snapChanged.emit(self.snap)

    def nudge_step(self, big: bool = False) -> float:
        """How far an arrow key moves a vertex: 1% of the visible width (10% if ``big``); a whole
        number of grid steps (at least one) when snapping."""
        (x0, x1), _ = self.vb.viewRange()
        step = (x1 - x0) * NUDGE * (10 if big else 1)
        if not math.isfinite(step) or step <= 0:
            step = max(self.doc.triangle.edge_lengths) / 512 * (10 if big else 1)
        if self.snap:
            step = self.grid_step * max(1, round(step / self.grid_step))
        return step

    def nudge(self, dx: int, dy: int, big: bool = False) -> bool:
        """Move the selected vertex by one step (:meth:`nudge_step`) — one undo step; the view stays."""
        t = self.doc.triangle
        step = self.nudge_step(big)
        x, y = t.vertices[self.selected_vertex]
        p = self._snapped((x + dx * step, y + dy * step))
        self._own = True
        try:
            return self.doc.move_vertex(self.selected_vertex, p,
                                        f"Nudge vertex {VERTEX_NAMES[self.selected_vertex]}")
        finally:
            self._own = False

    def handle_key(self, ev: QtGui.QKeyEvent) -> bool:
        keys = {QtCore.Qt.Key.Key_Left: (-1, 0), QtCore.Qt.Key.Key_Right: (1, 0),
                QtCore.Qt.Key.Key_Up: (0, 1), QtCore.Qt.Key.Key_Down: (0, -1)}
        mods = ev.modifiers()
        if ev.key() in keys:
            big = bool(mods & QtCore.Qt.KeyboardModifier.ShiftModifier)
            self.nudge(*keys[ev.key()], big=big)
            return True
        plain = not mods & (QtCore.Qt.KeyboardModifier.ControlModifier | QtCore.Qt.KeyboardModifier.AltModifier
                            | QtCore.Qt.KeyboardModifier.MetaModifier)
        if ev.key() == QtCore.Qt.Key.Key_F and plain:
            self.fit()
            return True
        # Tab belongs to focus navigation; A, B, C (or 1, 2, 3) pick the vertex the arrows move
        picks = {QtCore.Qt.Key.Key_A: 0, QtCore.Qt.Key.Key_B: 1, QtCore.Qt.Key.Key_C: 2,
                 QtCore.Qt.Key.Key_1: 0, QtCore.Qt.Key.Key_2: 1, QtCore.Qt.Key.Key_3: 2}
        if ev.key() in picks and not mods & QtCore.Qt.KeyboardModifier.ControlModifier:
            self.set_selected_vertex(picks[ev.key()])
            return True
        return False
