"""The triangle editor: three draggable vertices, live angle and edge labels."""

from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtGui, QtWidgets

from .. import style
from ..document import Document, Preview
from ..items import MAX_RANGE, Caption, LabelsItem, equal_aspect_plot, safe_range, set_text

VERTEX_NAMES = "ABC"
GRID_STEPS = (1 / 16, 1 / 64, 1 / 256, 1 / 1024)  # powers of two: snapped vertices stay exact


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
    degenerate positions are all decided in one place.
    """

    def __init__(self, k: int, editor: "TriangleEditor"):
        super().__init__(pos=(0, 0), size=13, symbol="o", pen=pg.mkPen("k", width=1.5),
                         brush=pg.mkBrush(255, 255, 255, 230), hoverPen=pg.mkPen("#d62728", width=2),
                         hoverBrush=pg.mkBrush("#ffd0d0"), movable=True)
        self.k = k
        self._editor = editor
        self._offset = None
        self.setZValue(20)
        self.setToolTip(f"Vertex {VERTEX_NAMES[k]}: drag it; click it (or press "
                        f"{VERTEX_NAMES[k]}) and the arrow keys nudge it (Shift: ×10)")

    def mouseDragEvent(self, ev):  # noqa: N802 - pyqtgraph's name
        if ev.button() != QtCore.Qt.MouseButton.LeftButton:
            return
        ev.accept()
        if ev.isStart():
            self._offset = self.pos() - self.mapToView(ev.buttonDownPos())
            self._editor._drag_started(self.k)
        if self._offset is None:
            return
        p = self._offset + self.mapToView(ev.pos())
        self._editor._drag_moved(self.k, (p.x(), p.y()))
        if ev.isFinish():
            self._offset = None
            self._editor._drag_finished(self.k)

    def mouseClickEvent(self, ev):  # noqa: N802
        if ev.button() == QtCore.Qt.MouseButton.LeftButton:
            ev.accept()
            self._editor.set_selected_vertex(self.k)


class _EditorPlot(pg.PlotWidget):
    """The plot, with arrow keys routed to the editor (before QGraphicsView scrolls with them)."""

    def __init__(self, editor: "TriangleEditor"):
        super().__init__(background=style.BACKGROUND)
        self._editor = editor
        self.setFocusPolicy(QtCore.Qt.FocusPolicy.StrongFocus)

    def keyPressEvent(self, ev):  # noqa: N802
        if not self._editor.handle_key(ev):
            super().keyPressEvent(ev)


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
        self.plot, pi, self.vb = equal_aspect_plot(widget=_EditorPlot(self))
        self.plot.setToolTip("")
        pi.showGrid(x=True, y=True, alpha=0.25)
        self.vb.disableAutoRange()

        self._fill = QtWidgets.QGraphicsPolygonItem()
        self._fill.setBrush(QtGui.QBrush(QtGui.QColor(47, 126, 216, 40)))
        self._fill.setPen(pg.mkPen("#1a1a1a", width=2, cosmetic=True))
        self.vb.addItem(self._fill)
        self._longest = pg.PlotCurveItem(pen=pg.mkPen(style.OBTUSE, width=5))
        self._longest.setZValue(5)
        self.vb.addItem(self._longest)
        self._arc = pg.PlotCurveItem(pen=pg.mkPen("#d62728", width=2.5))
        self._arc.setZValue(6)
        self.vb.addItem(self._arc)
        self._attempt = pg.PlotCurveItem(pen=pg.mkPen(style.DEGENERATE, width=2,
                                                      style=QtCore.Qt.PenStyle.DashLine))
        self._attempt.setZValue(7)
        self.vb.addItem(self._attempt)
        self.handles = [VertexHandle(k, self) for k in range(3)]
        for h in self.handles:
            self.vb.addItem(h)
        # the three angles and three lengths, one item (placed apart from each other)
        self.labels = LabelsItem(10.0, centred=True)
        self.labels.setZValue(15)
        self.vb.addItem(self.labels)
        self.info = Caption(3)
        self.info.setObjectName("editorInfo")
        self.info.setToolTip("The triangle t₀ being edited: sorted angles γ ≥ β ≥ α")
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addWidget(self.info)
        lay.addWidget(self.plot, 1)

        self._vertices = document.triangle.vertices
        self._error: str | None = None
        self.vb.sigRangeChanged.connect(self._place_labels)
        self._user_view = False
        self.vb.sigRangeChangedManually.connect(self._user_moved_view)
        self.vb.sigResized.connect(self._resized)
        document.changed.connect(self._on_changed)
        document.previewChanged.connect(self._on_preview)
        document.selectionChanged.connect(lambda _j: self._update_info())
        self._show(document.triangle.vertices, None, recentre=True)

    # ------------------------------------------------------------------ document -> view
    def _on_changed(self, _analysis) -> None:
        t = self.doc.triangle
        self._show(t.vertices, None, recentre=not self.doc.dragging)

    def _on_preview(self, preview: Preview | None) -> None:
        if preview is None:  # drag over: back to the document's triangle
            self._show(self.doc.triangle.vertices, None, recentre=False)
        elif preview.error:
            self._show(preview.vertices, preview.error, recentre=False)

    def _show(self, vertices, error: str | None, recentre: bool) -> None:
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
        if recentre:
            self._recentre(np.asarray(vertices))
        self._place_labels()
        self._update_info()

    def _user_moved_view(self, *_):
        self._user_view = True

    def _resized(self, *_):
        if not self._user_view and not self.doc.dragging:
            self._recentre(np.asarray(self._vertices), force=True)

    def _draw_arc(self, t, v) -> None:
        """The obtuse (or right) angle, marked with an arc at its vertex."""
        if not (t.obtuse or t.right):
            self._arc.setData([], [])
            return
        _, _, x = t.roles()
        o = v[x]
        with np.errstate(all="ignore"):
            a, b = v[(x + 1) % 3] - o, v[(x + 2) % 3] - o
            r = 0.25 * min(np.hypot(*a), np.hypot(*b))
            if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and math.isfinite(r)):
                self._arc.setData([], [])  # beyond the floats (coordinates near 1e308)
                return
            t0, t1 = math.atan2(a[1], a[0]), math.atan2(b[1], b[0])
            d = (t1 - t0 + math.pi) % (2 * math.pi) - math.pi
            th = t0 + np.linspace(0, d, 40)
            xs, ys = o[0] + r * np.cos(th), o[1] + r * np.sin(th)
        self._arc.setData(xs, ys)

    def _recentre(self, v: np.ndarray, force: bool = False) -> None:
        with np.errstate(all="ignore"):  # coordinates near the float limits: checked below instead
            lo, hi = v.min(0), v.max(0)
            size = max(hi - lo)
            vr = self.vb.viewRange()
            inside = (vr[0][0] <= lo[0] and hi[0] <= vr[0][1] and vr[1][0] <= lo[1] and hi[1] <= vr[1][1])
            view_size = max(vr[0][1] - vr[0][0], vr[1][1] - vr[1][0])
            if inside and size > 0.4 * view_size and not force and math.isfinite(size):
                return  # a nudge or an undo nearby: keep the user's view still
        # room for the vertex labels, which are wider than tall
        self.vb.setRange(xRange=safe_range(lo[0], hi[0], 0.4 * _span(lo, hi)),
                         yRange=safe_range(lo[1], hi[1], 0.14 * _span(lo, hi)), padding=0)
        self._user_view = False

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
        # coordinates near the float limits overflow on the way to pixels: every direction is
        # checked and replaced when it is not finite, so nothing warns and nothing NaN is drawn
        with np.errstate(all="ignore"):
            c = (v / 3).sum(0)
            scr = (v - c) / np.array([px, py])  # screen pixels: directions measured as the user sees them
            for k in range(3):
                # outside the triangle along the external bisector, so labels of two vertices that
                # are close on screen (a flat triangle) go to opposite sides
                u = _unit(scr[(k + 1) % 3] - scr[k])
                w = _unit(scr[(k + 2) % 3] - scr[k])
                d = _unit(-(u + w))
                if not d.any():
                    d = _unit(scr[k])
                if not d.any():
                    d = np.array([0.0, 1.0])
                off = d * np.array([48, 16])  # labels are wide and short
                txt = f"{VERTEX_NAMES[k]}  {angles[k]:.3f}°" if valid else VERTEX_NAMES[k]
                lx, ly = v[k, 0] + off[0] * px, v[k, 1] + off[1] * py
                if math.isfinite(lx) and math.isfinite(ly):
                    angle_labels.append((lx, ly, txt, "#000000", True, 11.0, k == self.selected_vertex))
                i, j = (k + 1) % 3, (k + 2) % 3
                e = scr[j] - scr[i]
                nrm = _unit(np.array([-e[1], e[0]]))
                mid = scr[i] / 2 + scr[j] / 2
                if np.dot(nrm, mid) < 0:
                    nrm = -nrm
                longest = valid and {i, j} == {p, q}
                # an edge shorter on screen than its label would hide a vertex label: the info line
                # above the plot lists every length anyway
                on_screen = np.hypot(*e)
                if valid and nrm.any() and math.isfinite(on_screen) and on_screen > 90:
                    ex_, ey_ = v[i] / 2 + v[j] / 2 + nrm * 14 * np.array([px, py])
                    if math.isfinite(ex_) and math.isfinite(ey_):
                        edge_labels.append((ex_, ey_, f"{lengths[k]:.4g}{' (longest)' if longest else ''}",
                                            style.OBTUSE if longest else "#333333", False, 10.0))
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
        txt = (f"<b>t₀</b>: γ = {g:.3f}°, β = {b:.3f}°, α = {a:.3f}° ({kind}{mark})<br>"
               + ", &nbsp;".join(edges))
        if self.snap:
            txt += f" &nbsp;·&nbsp; snapping to 1/{round(1 / self.grid_step)}"
        set_text(self.info, txt)

    # ------------------------------------------------------------------ view -> document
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

    def nudge(self, dx: int, dy: int, big: bool = False) -> bool:
        """Move the selected vertex by one step (the grid step when snapping) — one undo step."""
        t = self.doc.triangle
        step = self.grid_step if self.snap else max(t.edge_lengths) / 512
        step *= 10 if big else 1
        x, y = t.vertices[self.selected_vertex]
        p = self._snapped((x + dx * step, y + dy * step))
        return self.doc.move_vertex(self.selected_vertex, p,
                                    f"Nudge vertex {VERTEX_NAMES[self.selected_vertex]}")

    def handle_key(self, ev: QtGui.QKeyEvent) -> bool:
        keys = {QtCore.Qt.Key.Key_Left: (-1, 0), QtCore.Qt.Key.Key_Right: (1, 0),
                QtCore.Qt.Key.Key_Up: (0, 1), QtCore.Qt.Key.Key_Down: (0, -1)}
        if ev.key() in keys:
            big = bool(ev.modifiers() & QtCore.Qt.KeyboardModifier.ShiftModifier)
            self.nudge(*keys[ev.key()], big=big)
            return True
        # Tab belongs to focus navigation; A, B, C (or 1, 2, 3) pick the vertex the arrows move
        picks = {QtCore.Qt.Key.Key_A: 0, QtCore.Qt.Key.Key_B: 1, QtCore.Qt.Key.Key_C: 2,
                 QtCore.Qt.Key.Key_1: 0, QtCore.Qt.Key.Key_2: 1, QtCore.Qt.Key.Key_3: 2}
        if ev.key() in picks and not ev.modifiers() & QtCore.Qt.KeyboardModifier.ControlModifier:
            self.set_selected_vertex(picks[ev.key()])
            return True
        return False
