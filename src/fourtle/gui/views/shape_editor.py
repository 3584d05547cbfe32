"""The shape editor: drag the normalized apex z of the triangle in its region, at any zoom.

Every shape is one point ``z = x + iy`` of the region ``Re z ≤ 1/2``, ``|z − 1| ≤ 1``, ``Im z > 0``
(SPEC §5; the evolution view's coordinates), and the triangle ``(0, 0), (1, 0), z`` has exactly
that shape.  The ``Im z`` axis is logarithmic, so a needle with ``Im z = 1e-6`` (or ``1e-200``) is as
easy to edit as an equilateral triangle: the zoom has no floor.  The region's boundary, the
right-angle circle and the current orbit are drawn in the same coordinates.

Drag the ring (Shift: a precision drag, ×0.1), nudge with the arrow keys (a step is 1% of what is
visible; Shift: 10%), fit onto the shape with F, a double-click or the Fit button (the whole orbit:
Shift+F or Orbit, the default view; the caption says how many classes a closer zoom shows); the
zoom is the user's until they fit again, kept across nudges, undo and level changes (a preset or
typed triangle that lands outside the view shows its orbit; a vertex drag that takes the shape out
of sight follows it, with room to move).  The ``Im z`` ticks are nice numbers (1, 2, 5 × 10^k or
decades), labelled short.
"""

from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtGui, QtWidgets

from ...core import family_views as fv
from ...core.shape_space import log_apex_points
from .. import style
from ..document import SHAPE, Document
from ..items import (LIVE_ROOM, Caption, ClassBrushes, Curve, DoubleClickFits, FastAxis, Scatter, cached, escape_html,
                     move_points, plain_plot, plot_widget, restyle_points, set_text)

#: lowest log10 Im z the editor goes to (a float apex below 1e-300 would underflow its square)
LOG_Y_MIN = -300.0
LOG_Y_MAX = math.log10(math.sqrt(3) / 2)
X_MIN = 1e-300
#: the ring is grabbed within this many pixels
GRAB_PX = 14
PRECISION = 0.1
#: Orbit points drawn while the shape is dragged (a sample: t₀ and its next classes, the cycle,
#: the selected class and evenly spaced ones; all when the drag ends)
DRAG_POINTS = 150
#: Class points drawn of a partition's graph at rest (a sample beyond, as the evolution view's)
FAMILY_POINTS = 3000


def region_curves(samples: int = 400) -> dict[str, np.ndarray]:
    """The region's boundary and the right-angle circle in ``(Re z, log10 Im z)`` coordinates.

    Sampled geometrically towards ``z = 0``, where both curves run to ``−∞`` side by side
    (``Im z ≈ √(2x)`` and ``√x``): the cusp of the needles.
    """
    x = np.concatenate([np.geomspace(1e-300, 1e-3, samples // 2), np.linspace(1e-3, 0.5, samples // 2)[1:]])
    outer = np.column_stack([x, 0.5 * np.log10(2 * x - x * x)])  # |z − 1| = 1
    right = np.column_stack([x, 0.5 * np.log10(x * (1 - x))])  # |z − 1/2| = 1/2
    sym = np.array([[0.5, LOG_Y_MIN], [0.5, LOG_Y_MAX]])
    return {"outer_arc": outer, "right_circle": right, "symmetry_line": sym}


def clamp_to_region(x: float, v: float) -> tuple[float, float]:
    """The nearest point of the region (in editor coordinates ``x, v = log10 Im z``)."""
    x = min(max(x, X_MIN), 0.5)
    top = 0.5 * math.log10(2 * x - x * x)
    return x, min(max(v, LOG_Y_MIN), top)


#: tick labels of the Im z axis stay at least this many pixels apart
TICK_GAP_PX = 28.0
_STEPS = (1.0, 2.0, 5.0)


def _nice_steps(lo: float, hi: float):
    """1, 2, 5 × 10^k from below ``lo`` up to ``hi``, ascending."""
    k = math.floor(math.log10(lo))
    while True:
        for m in _STEPS:
            v = m * 10.0**k
            if v > hi:
                return
            if v >= lo / 10:
                yield v
        k += 1


def log_ticks(v0: float, v1: float, pixels: float) -> list[float]:
    """Tick positions (``log10 Im z``) between ``v0`` and ``v1`` on an axis ``pixels`` long, at nice
    values of ``Im z`` no closer than :data:`TICK_GAP_PX`: decades (every 1, 2, 5, 10 … of them)
    over wide ranges, else 1, 2, 5 × 10^k inside a decade, else multiples of a 1, 2, 5 step."""
    span = v1 - v0
    if not (span > 0 and pixels > 0 and math.isfinite(span)):
        return []
    per = pixels / span  # pixels per decade
    if per * math.log10(2) >= TICK_GAP_PX:  # 1, 2, 5 × 10^k: the closest pair (2 → 1) is log10(2) apart
        out = []
        for k in range(math.floor(v0) - 1, math.ceil(v1) + 1):
            for m in _STEPS:
                v = k + math.log10(m)
                if v0 <= v <= v1:
                    out.append(v)
        if span <= 1.2 and len(out) < 3:  # within about a decade: a linear step of Im z reads better
            return _linear_ticks(v0, v1, pixels) or out
        return out
    if per >= TICK_GAP_PX or span > 1.2:
        step = next(d for d in _nice_steps(1, 1e300) if d * per >= TICK_GAP_PX)
        step = max(1.0, step)
        return [float(k) for k in range(math.ceil(v0 / step) * int(step), math.floor(v1) + 1, int(step))
                if k % step == 0] if step < 1e15 else []
    return _linear_ticks(v0, v1, pixels)


def _linear_ticks(v0: float, v1: float, pixels: float) -> list[float]:
    """Multiples of the smallest 1, 2, 5 × 10^k step of ``Im z`` whose ticks stay apart (where
    they crowd most: at the top of a log axis)."""
    if v1 > 300 or v0 < -300:
        return []
    y0, y1 = 10.0**v0, 10.0**v1
    per = pixels / (v1 - v0)
    for step in _nice_steps((y1 - y0) / 50, y1 - y0):
        if y1 - step <= 0 or math.log10(y1 / (y1 - step)) * per >= TICK_GAP_PX:
            k0, k1 = math.ceil(y0 / step - 1e-9), math.floor(y1 / step + 1e-9)
            return [math.log10(k * step) for k in range(max(k0, 1), k1 + 1)]
    return []


def tick_text(v: float) -> str:
    """``Im z = 10**v`` as a short label: ``0.01``, ``0.035``, ``2e-7``, ``1e-250``."""
    e = math.floor(v + 1e-9)
    m = round(10.0 ** (v - e), 6)
    if m >= 10:
        m, e = m / 10, e + 1
    digits = f"{m:.6g}"
    if -4 <= e <= 0:
        return f"{m * 10.0**e:.{max(0, -e + len(digits.replace('.', '')) - 1)}f}".rstrip("0").rstrip(".") or "0"
    if 0 < e <= 3:
        return f"{m * 10.0**e:g}"
    return f"{digits}e{e}"


class LogAxis(FastAxis):
    """An axis over ``log10 Im z`` that prints ``Im z`` itself, at nice values of ``Im z``."""

    def tickValues(self, minVal, maxVal, size):  # noqa: N802 - pyqtgraph's name
        lo, hi = sorted((minVal, maxVal))
        ticks = log_ticks(lo, hi, size)
        if not ticks:
            return super().tickValues(minVal, maxVal, size)
        return [(1.0, ticks)]

    def tickStrings(self, values, scale, spacing):  # noqa: N802 - pyqtgraph's name
        return [tick_text(v) for v in values]


def linear_ticks(v0: float, v1: float, pixels: float, width) -> tuple[list[float], int]:
    """Ticks at multiples of the smallest 1, 2, 5 × 10^k step whose labels (``width(text)``
    pixels wide, and a gap) do not touch, and the decimals that print them."""
    span = v1 - v0
    if not (span > 0 and pixels > 0 and math.isfinite(span)):
        return [], 0
    for step in _nice_steps(span / 200, span * 10):
        room = step / span * pixels
        if room < 12:  # not even an empty label fits: nothing to measure (issue 20 item 8)
            continue
        d = max(0, -math.floor(math.log10(step) + 1e-9))
        ks = range(math.ceil(v0 / step - 1e-9), math.floor(v1 / step + 1e-9) + 1)
        ticks = [k * step for k in ks]
        texts = [f"{v:.{d}f}" for v in ticks]
        # the longest text first: one label too wide already rules the step out (a step of a
        # few hundred ticks was measured label by label, ~1000 text layouts a paint)
        if texts and room < width(max(texts, key=len)) + 12:
            continue
        if room >= max((width(t) for t in texts), default=0) + 12:
            return ticks, d
    return [], 0


class LinearAxis(FastAxis):
    """The ``Re z`` axis: ticks whose labels never run into each other in a narrow editor."""

    def tickValues(self, minVal, maxVal, size):  # noqa: N802 - pyqtgraph's name
        lo, hi = sorted((minVal, maxVal))
        fm = QtGui.QFontMetricsF(self.style.get("tickFont") or QtGui.QFont())
        ticks, self._decimals = linear_ticks(lo, hi, size, fm.horizontalAdvance)
        return [(1.0, ticks)] if ticks else super().tickValues(minVal, maxVal, size)

    def tickStrings(self, values, scale, spacing):  # noqa: N802 - pyqtgraph's name
        d = getattr(self, "_decimals", 3)
        return [f"{v:.{d}f}".replace("-0.", "0.") if abs(v) < 0.5 * 10.0**-d else f"{v:.{d}f}" for v in values]


class ShapeViewBox(DoubleClickFits, pg.ViewBox):
    """Pans and zooms as usual, except that a drag starting on the ring moves the shape."""

    def __init__(self, editor: "ShapeEditor"):
        super().__init__(enableMenu=False)  # plain_plot has no menu: pyqtgraph's is not built to be dropped
        self._editor = editor
        self._drag = None

    def mouseDragEvent(self, ev, axis=None):  # noqa: N802 - pyqtgraph's name
        ed = self._editor
        if ev.button() != QtCore.Qt.MouseButton.LeftButton:
            return super().mouseDragEvent(ev, axis)
        if ev.isStart():
            if not ed.near_handle(ev.buttonDownScenePos()):
                self._drag = None
                return super().mouseDragEvent(ev, axis)
            self._drag = (ed.handle_pos(), self.mapSceneToView(ev.buttonDownScenePos()))
            ed.doc.begin_drag(SHAPE)
        if self._drag is None:
            return super().mouseDragEvent(ev, axis)
        ev.accept()
        (x0, v0), start = self._drag
        p = self.mapSceneToView(ev.scenePos())
        f = PRECISION if ev.modifiers() & QtCore.Qt.KeyboardModifier.ShiftModifier else 1.0
        ed.drag_handle_to(x0 + f * (p.x() - start.x()), v0 + f * (p.y() - start.y()))
        if ev.isFinish():
            self._drag = None
            ed.doc.end_drag()



class ShapeEditor(QtWidgets.QWidget):
    """The normalized apex of the document's triangle, draggable, on a log-scale ``Im z`` axis."""

    def __init__(self, document: Document, parent: QtWidgets.QWidget | None = None):
        super().__init__(parent)
        self.doc = document
        self.setFocusPolicy(QtCore.Qt.FocusPolicy.StrongFocus)
        self.vb = ShapeViewBox(self)
        self.plot, pi, _ = plain_plot("Re z", "Im z (log scale)", widget=plot_widget(
            viewBox=self.vb, axisItems={"left": LogAxis("left"), "bottom": LinearAxis("bottom")}))
        self.plot.setObjectName("shapeEditorPlot")
        pi.showGrid(x=True, y=True, alpha=0.15)
        self.vb.setLimits(xMin=-0.05, xMax=0.55, yMin=LOG_Y_MIN - 5, yMax=LOG_Y_MAX + 0.5)
        curves = region_curves()
        # the region's curves never change: painted from pixmaps until the view zooms (their
        # 1.5 px pens are stroked as polygons, on every frame of a drag otherwise)
        self.vb.addItem(cached(Curve(*curves["outer_arc"].T, pen=pg.mkPen("k", width=1.5))))
        self.vb.addItem(cached(Curve(*curves["symmetry_line"].T, pen=pg.mkPen("k", width=1.5))))
        self.vb.addItem(cached(Curve(*curves["right_circle"].T, pen=pg.mkPen("#d62728", width=1.5))))
        self.path = Curve(pen=pg.mkPen("#666666", width=1))
        self.vb.addItem(self.path)
        self.points = Scatter(size=7, pen=pg.mkPen("k", width=0.6))
        self.points.sigClicked.connect(self._point_clicked)
        self.vb.addItem(self.points)
        self.selected_point = Scatter(size=18, brush=None, pen=pg.mkPen(style.HIGHLIGHT, width=2))
        self.vb.addItem(self.selected_point)
        self.handle = Scatter(size=2 * GRAB_PX - 4, brush=pg.mkBrush(255, 255, 255, 60),
                              pen=pg.mkPen("#000000", width=2.5))
        self.handle.setZValue(10)
        self.vb.addItem(self.handle)
        self.fit_button = QtWidgets.QToolButton()
        self.fit_button.setText("Fit")
        self.fit_button.setToolTip("Zoom onto the current shape and its next classes (F, or double-click the plot)")
        self.fit_button.clicked.connect(self.fit)
        self.orbit_button = QtWidgets.QToolButton()
        self.orbit_button.setText("Orbit")
        self.orbit_button.setToolTip("Zoom to the whole orbit t₀ … t_K−1 (Shift+F)")
        self.orbit_button.clicked.connect(self.fit_orbit)
        self.caption = Caption(2, max_lines=5, drag_spare=1)
        self.caption.setObjectName("shapeEditorCaption")
        self.caption.setToolTip("Im z is on a log scale; red: the right angle (obtuse shapes inside); "
                                "grey: the orbit t₀ → t₁ → …")
        # the caption gets the whole width (the editors share a narrow central area); the zoom
        # buttons sit in their own row under it
        buttons = QtWidgets.QHBoxLayout()
        buttons.setContentsMargins(0, 0, 0, 0)
        buttons.addStretch(1)
        buttons.addWidget(self.fit_button)
        buttons.addWidget(self.orbit_button)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.setSpacing(1)
        lay.addWidget(self.caption)
        lay.addLayout(buttons)
        lay.addWidget(self.plot, 1)
        self.plot.setToolTip("Drag the ring to change the shape (Shift: precision ×0.1); arrows nudge; "
                             "F or double-click fits; the wheel zooms")
        self._pts = np.zeros((0, 2))
        self._idx = np.zeros(0, np.intp)
        self._brushes = ClassBrushes()
        self._drawn_idx = None  # the class indices of the drawn points
        self._one_brush = pg.mkBrush(style.OBTUSE)
        self._degraded = False
        self._own_change = False
        document.changed.connect(self._on_changed)
        document.selectionChanged.connect(lambda _j: self._draw_selection())
        document.dragStateChanged.connect(self._drag_state)
        document.previewChanged.connect(self._on_preview)
        self.vb.sigRangeChanged.connect(self._range_changed)
        self._on_changed(document.analysis)
        self.fit_orbit()

    def _range_changed(self, *_):
        if not self.doc.dragging:  # how many classes are in view
            self._caption(self.doc.analysis, self._degraded)

    def _drag_state(self, dragging: bool) -> None:
        if dragging:
            if self.doc.analysis.K > DRAG_POINTS:
                # the sample from the start, and the caption's lines for what it says about it
                # taken now, before the captions are held for the drag (items.Caption.hold)
                self._on_changed(self.doc.analysis)
            return
        if self._degraded:  # a sample was drawn: the whole orbit now (and a fit if it is out of sight)
            self._on_changed(self.doc.analysis)
        elif not self._visible(self._pts[0]):  # a vertex drag took the shape out of sight
            self.fit_orbit()

    # ------------------------------------------------------------------ coordinates
    def handle_pos(self) -> tuple[float, float]:
        """The current shape in editor coordinates ``(Re z, log10 Im z)``."""
        return float(self._pts[0, 0]), float(self._pts[0, 1])

    def near_handle(self, scene_pos) -> bool:
        x, v = self.handle_pos()
        hp = self.vb.mapViewToScene(QtCore.QPointF(x, v))
        d = scene_pos - hp
        return math.hypot(d.x(), d.y()) <= GRAB_PX

    def drag_handle_to(self, x: float, v: float) -> None:
        x, v = clamp_to_region(x, v)
        self._own_change = True
        try:
            self.doc.drag_to(SHAPE, (x, 10.0 ** v))
        finally:
            self._own_change = False

    # ------------------------------------------------------------------ drawing
    def _on_changed(self, a) -> None:
        live = self.doc.dragging and a.K > DRAG_POINTS
        self._degraded = live
        family = fv.is_family(a)
        if family:
            # t₀ and the classes of the partition (t₀ is class 0: the ring is on it)
            sel = self.doc.selected
            self._idx = fv.sample(a, DRAG_POINTS if live else FAMILY_POINTS, [sel] if sel >= 0 else ())
            self._pts = fv.log_apexes_at(a, self._idx)
        elif live:
            sel = self.doc.selected
            self._idx = a.sample(DRAG_POINTS, keep=[sel] if sel >= 0 else ())
            self._pts = a.log_apexes_at(self._idx)
        else:
            self._idx = np.arange(a.K, dtype=np.intp)
            self._pts = log_apex_points(a.orbit)
        pts = self._pts
        # the 4T-LE orbit is a path t₀ → t₁ → …; a partition's classes in breadth-first order are not
        self.path.setData([] if family else pts[:, 0], [] if family else pts[:, 1])
        # the same brush objects from one frame to the next: the scatter renders one symbol per
        # new brush, and a drag through a needle would render hundreds a frame
        # the same classes as drawn last (a drag through a steady K): only their places change
        same = self._drawn_idx is not None and np.array_equal(self._idx, self._drawn_idx)
        if not same or not move_points(self.points, pts[:, 0], pts[:, 1]):
            colors = [self._brushes[j] for j in self._idx.tolist()] if len(pts) <= 2000 else self._one_brush
            # a drag through shapes of changing K: other classes, as many, mostly the same colours
            if not ((live or family) and isinstance(colors, list)
                    and restyle_points(self.points, pts[:, 0], pts[:, 1], colors, self._idx)):
                self.points.setData(pts[:, 0], pts[:, 1], brush=colors, data=self._idx)
        self._drawn_idx = self._idx
        self.handle.setData([pts[0, 0]], [pts[0, 1]])
        self._draw_selection()
        self._caption(a, live)
        part = a.partition.key if family else "4t-le"
        new_partition = getattr(self, "_partition_key", part) != part
        self._partition_key = part
        if new_partition and not self.doc.dragging:  # other classes: the whole of them in view
            self.fit_orbit()
        elif not self._own_change and not self._visible(pts[0]):
            # a preset, a typed triangle or a vertex drag took the shape out of sight: the orbit
            # (during a drag with room to move, so the view does not re-zoom on every frame)
            self._frame(pts, live=self.doc.dragging)

    def _caption(self, a, live: bool = False) -> None:
        x, v = self.handle_pos()
        g, b, al = a.triangle.angles_deg
        text = f"<b>z</b> = {x:.6g} + i·{_sci(v)}<br>γ, β, α = {g:.4g}°, {b:.4g}°, {al:.4g}° · K = {a.K}"
        if fv.is_family(a):
            text += f" · <b>{a.partition.label}</b>"
            if not a.finite:
                text += " <span style='color:#9a5b00'>(capped)</span>"
        if live:
            text += f"<br><b>While dragging: {len(self._idx)} of {a.K} points drawn</b>"
        elif len(self._idx) < a.K:  # a partition's graph of more classes than are drawn at rest
            text += f"<br><b>{len(self._idx):,} of {a.K:,} drawn</b> (a sample)"
        else:
            seen = self.in_view()
            if seen < a.K:
                text += f"<br>{seen} of the K = {a.K} classes in view (Shift+F or Orbit: all)"
        set_text(self.caption, text)

    def in_view(self) -> int:
        """How many of the drawn orbit's points lie in the view."""
        (x0, x1), (y0, y1) = self.vb.viewRange()
        p = self._pts
        return int(((p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)).sum())

    def _on_preview(self, preview) -> None:
        """A drag to where no triangle can be analysed (degenerate, or too many classes): say
        why in the caption, in place of its second line; the last valid shape stays drawn."""
        if preview is not None and preview.error:
            a = self.doc.analysis
            set_text(self.caption, f"<span style='color:#b00000'><b>Not analysed:</b> "
                                   f"{escape_html(preview.error)}</span> (showing K = {a.K})")
        else:
            self._caption(self.doc.analysis, self._degraded)

    def _draw_selection(self) -> None:
        j = self.doc.selected
        a = self.doc.analysis
        if 0 <= j < a.K:
            p = fv.log_apexes_at(a, [j]) if fv.is_family(a) else a.log_apexes_at([j])
            self.selected_point.setData([p[0, 0]], [p[0, 1]])
        else:
            self.selected_point.setData([], [])

    def _visible(self, p) -> bool:
        (x0, x1), (y0, y1) = self.vb.viewRange()
        return x0 <= p[0] <= x1 and y0 <= p[1] <= y1

    def fit(self) -> None:
        """Zoom onto the current shape and its next classes: what a drag or a nudge edits."""
        self._frame(self._pts[: min(3, len(self._pts))])

    def fit_orbit(self) -> None:
        """Zoom to the whole orbit."""
        self._frame(self._pts)

    def _frame(self, pts, live: bool = False) -> None:
        x0, x1 = float(pts[:, 0].min()), float(pts[:, 0].max())
        y0, y1 = float(pts[:, 1].min()), float(pts[:, 1].max())
        # at least a little room around a single point, scaled to where it is
        wx = max(x1 - x0, 0.02 * max(abs(x0), 1e-300), 1e-300)
        wy = max(y1 - y0, 0.05)
        if live:
            wx, wy = wx * LIVE_ROOM, wy * LIVE_ROOM
        self.vb.setRange(xRange=(max(x0 - 0.15 * wx, -0.05), min(x1 + 0.15 * wx, 0.55)),
                         yRange=(y0 - 0.15 * wy, min(y1 + 0.15 * wy, LOG_Y_MAX + 0.5)), padding=0)

    # ------------------------------------------------------------------ keys and clicks
    def keyPressEvent(self, ev: QtGui.QKeyEvent) -> None:  # noqa: N802
        key = ev.key()
        if key == QtCore.Qt.Key.Key_F:
            if ev.modifiers() & QtCore.Qt.KeyboardModifier.ShiftModifier:
                self.fit_orbit()
            else:
                self.fit()
            return
        steps = {QtCore.Qt.Key.Key_Left: (-1, 0), QtCore.Qt.Key.Key_Right: (1, 0),
                 QtCore.Qt.Key.Key_Up: (0, 1), QtCore.Qt.Key.Key_Down: (0, -1)}
        if key in steps:
            dx, dy = steps[key]
            (x0, x1), (y0, y1) = self.vb.viewRange()
            f = 0.1 if ev.modifiers() & QtCore.Qt.KeyboardModifier.ShiftModifier else 0.01
            x, v = self.handle_pos()
            x, v = clamp_to_region(x + dx * f * (x1 - x0), v + dy * f * (y1 - y0))
            self._own_change = True
            try:
                self.doc.set_shape((x, 10.0 ** v), "Nudge shape")
            finally:
                self._own_change = False
            return
        super().keyPressEvent(ev)

    def _point_clicked(self, _item, spots, _ev=None) -> None:
        if len(spots):
            self.doc.select(int(spots[0].data()))


def _sci(v: float) -> str:
    """``10**v`` as text, also where it is below the smallest float."""
    if v > -300:
        return f"{10.0 ** v:.6g}"
    e = math.floor(v)
    return f"{10.0 ** (v - e):.6g}e{e}"
