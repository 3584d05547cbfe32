"""The strip construction of Lemma 6 and Remark 7 (the paper's Figs. 4 and 5)."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtGui, QtWidgets

from ...core import family_views as fv
from .. import style
from ..document import Document
from ..items import Caption, Curve, ItemPool, LabelsItem, equal_aspect_plot, frame, round_step, set_text

_RUN_COLOURS = ("#444444", "#9467bd", "#17becf", "#bcbd22")
#: Width of the triangles' outlines and the lines r, s; during a drag 1, which the raster engine
#: draws on its fast path (a wider pen is stroked as a polygon: four times the paint of the view).
LINE_WIDTH, DRAG_LINE_WIDTH = 1.2, 1.0
#: Triangles drawn while a vertex is dragged (the first ones of the strip; all, up to the
#: strip's 2 000, when the drag ends): a needle's strip is thousands of chained triangles.
DRAG_TRIANGLES = 50
#: Most ticks on the segment cos β of one run while a vertex is dragged (every k-th of them)
DRAG_TICKS = 400
#: Ticks closer than this (pixels) merge into a bar: every k-th is drawn instead (k = 2, 5, 10, …)
MIN_TICK_PX = 5.0
#: A strip flatter than this (the height / width of its triangles' bounding box, or the width /
#: height of a tall one) is drawn stretched across its short side: a needle's strip is a line in a
#: view at equal aspect (K = 5, (0.4, 0.0004): 0.001 high and 1 wide).  T2's (0.095) is not.
FLAT = 1 / 12
#: ... when that makes it at least this much taller (wider) on screen ...
MIN_STRETCH = 1.5
#: ... to fill the view, but its short side drawn at most this share of its long side (a flat
#: strip stays flat, a tall one tall); before the view is laid out, to this share
MAX_DRAWN, STRETCHED = 1 / 2, 1 / 4
#: During a drag the stretch is kept while the one that fills the view stays within this fraction
#: of it (a new aspect re-zooms the whole view on every frame)
RATIO_SLACK = 0.25
#: ... and when the view is resized, within this one: a resize that a caption's new line or an
#: export's axis label makes frames the picture anew but keeps the stretch (and what says it)
RESIZE_SLACK = 0.1
#: The colour that says the picture is stretched (the mesh view's note)
STRETCH_COLOUR = "#960000"


def _triangles_path(verts: np.ndarray) -> QtGui.QPainterPath:
    """One path of closed triangles ``verts`` (n, 3, 2): each a subpath of its 3 vertices and the first again."""
    if not len(verts):
        return QtGui.QPainterPath()
    closed = np.concatenate([verts, verts[:, :1]], axis=1).reshape(-1, 2)
    connect = np.ones(len(closed), np.int32)
    connect[3::4] = 0  # a triangle's closing point does not lead to the next one
    # built from the arrays at once (a QPolygonF of QPointFs per triangle was a tenth of a drag's strip)
    return pg.arrayToQPath(closed[:, 0], closed[:, 1], connect=connect)


class StripView(QtWidgets.QWidget):
    """The chained orbit triangles between the parallel lines ``r`` and ``s`` of each run.

    Draws what :attr:`Analysis.strip` holds: obtuse and non-obtuse triangles in two colours,
    the division of the segment ``cos β₀`` into pieces of the shortest edge, and a new pair of
    lines where the pattern turns.  Clicking a triangle selects its class.
    """

    def __init__(self, document: Document, parent: QtWidgets.QWidget | None = None):
        super().__init__(parent)
        self.doc = document
        self.plot, _, self.vb = equal_aspect_plot()
        self._obtuse_item = self._group_item(style.OBTUSE)
        self._nonobtuse_item = self._group_item(style.NONOBTUSE)
        self._lines = ItemPool(self.vb, Curve)
        self._ticks = ItemPool(self.vb, lambda: Curve(pen=pg.mkPen("#d62728", width=2)))
        # every label in one item, which keeps them apart (and drops what finds no free place)
        self._labels = LabelsItem(9.0, centred=True)
        self._labels.drop = True
        self._labels.setZValue(40)
        self.vb.addItem(self._labels)
        self._base_labels: list = []
        self._pools = (self._lines, self._ticks)
        self._strip = None
        self._runs: list = []  # per run: what its ticks are made of (drawn by _draw_ticks)
        self._anchors: list = []  # the places of the lines' names (view coordinates)
        self._tick_step, self._outlines_only = 1, False
        #: the factor the picture is drawn stretched by across its short side (1: true shape) and
        #: that side, "y" (a flat strip, drawn taller) or "x" (a tall one, drawn wider)
        self.stretch, self.stretch_axis = 1.0, "y"
        self._flat = False  # the strip is flat (or tall) enough to be stretched when that gains
        self._axis_said: str | None = None  # the stretch the axis label says (None: no label)
        self._ratio = 1.0  # the view box's locked aspect (equal_aspect_plot's)
        self._sel_item = QtWidgets.QGraphicsPathItem()
        self._sel_item.setPen(pg.mkPen(style.HIGHLIGHT, width=3, cosmetic=True))
        self._sel_item.setZValue(30)
        self.vb.addItem(self._sel_item)
        self._labels.avoid(_PoolItems(self))
        self._labels.placedChanged.connect(lambda *_: self._show_caption(), QtCore.Qt.ConnectionType.QueuedConnection)
        self._caption_text = ""
        # the ticks' spacing is in pixels: a zoom or a resize thins them anew
        self.vb.sigRangeChanged.connect(lambda *_: self._draw_ticks())
        # the stretch that fills the view depends on the view's shape (a flat strip only)
        self.vb.sigResized.connect(lambda *_: self._resized())
        self.caption = Caption(3, lazy=True)
        self.caption.setObjectName("stripCaption")
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        # in the plot's place for a partition other than 4T-LE: the strip is the 4T-LE orbit's
        self.note = QtWidgets.QLabel()
        self.note.setObjectName("stripNote")
        self.note.setAlignment(QtCore.Qt.AlignmentFlag.AlignCenter)
        self.note.setWordWrap(True)
        self.note.setTextFormat(QtCore.Qt.TextFormat.RichText)
        self.note.setContentsMargins(24, 24, 24, 24)
        self.note.setStyleSheet("QLabel#stripNote { color: #333; font-size: 11pt; }")
        self.note.hide()
        lay.addWidget(self.caption)
        lay.addWidget(self.plot, 1)
        lay.addWidget(self.note, 1)
        self.plot.scene().sigMouseClicked.connect(self._clicked)
        document.changed.connect(self._on_changed)
        document.selectionChanged.connect(self._on_selection)
        # the start and the end of a drag change no state (nothing is emitted) but what is drawn:
        # at the start the caption takes the lines its "while dragging" text needs, before the
        # captions are held for the drag (items.Caption.hold); at the end the pens' width
        document.dragStateChanged.connect(lambda d: self._on_changed(self.doc.analysis))
        self._on_changed(document.analysis)

    def _show_note(self, a) -> None:
        """For a partition other than 4T-LE, a note in the plot's place: no strip is drawn."""
        label = a.partition.label
        self._strip = None
        self._verts = np.zeros((0, 3, 2))
        self._runs, self._base_labels, self._caption_text = [], [], ""
        self._anchors = []
        self._set_stretch(1.0, "y")  # no strip: nothing stretched (an axis would say so)
        self._say_stretch()
        self.plot.hide()
        self.caption.hide()  # the note says it all, in the middle of the view
        self.note.show()
        self.note.setText(
            f"<p><b>The strip construction (Figs. 4–5) is the 4T-LE orbit's.</b></p>"
            f"<p>It chains the orbit t₀ → t₁ → … of the 4T-LE partition between the parallel lines r and s "
            f"(Lemma 6, Remark 7); {label} has no such orbit.</p>"
            f"<p>Switch to 4T-LE (the partition selector in the toolbar) to see it; the classes of "
            f"{label} are in the counts, evolution and sequence views.</p>")

    def _on_changed(self, a) -> None:
        if fv.is_family(a):
            return self._show_note(a)
        if self.note.isVisibleTo(self):
            self.note.hide()
            self.caption.show()
            self.plot.show()
        self._labels.quick = self.doc.dragging
        live = self.doc.dragging and a.K > DRAG_TRIANGLES
        strip = a.strip_prefix(DRAG_TRIANGLES) if live else a.strip
        self._strip = strip
        tris = strip.triangles
        self._verts = np.array([t.vertices for t in tris], float)  # (n, 3, 2)
        self._width = DRAG_LINE_WIDTH if self.doc.dragging else LINE_WIDTH
        # filling hundreds of long, overlapping translucent triangles is most of this view's paint
        # when K is large: during such a drag the triangles are outlined only (the caption says so)
        self._outlines_only = live
        for item, colour in ((self._obtuse_item, style.OBTUSE), (self._nonobtuse_item, style.NONOBTUSE)):
            if item.pen().widthF() != self._width:
                pen = item.pen()
                pen.setWidthF(self._width)
                item.setPen(pen)
            fill = QtCore.Qt.BrushStyle.NoBrush if live else QtCore.Qt.BrushStyle.SolidPattern
            if item.brush().style() != fill:
                item.setBrush(QtGui.QBrush(QtCore.Qt.BrushStyle.NoBrush) if live else _fill(colour))
        obtuse = np.array([t.obtuse for t in tris], bool)
        self._obtuse_item.setPath(_triangles_path(self._verts[obtuse]))
        self._nonobtuse_item.setPath(_triangles_path(self._verts[~obtuse]))
        self._lines.begin()
        labels: list = []
        self._runs, self._anchors = [], []
        for r, run in enumerate(strip.runs):
            self._draw_run(r, run, self._verts[run.first:run.last + 1], labels)
        self._lines.end()
        # chained triangles share vertices and their centroids crowd: label only the first,
        # the cycle at the end and where a run starts (the selected one is labelled on select);
        # index labels first (t0 and the cycle before the rest), then r, s, then "new run"
        marked = {0, a.cycle_start, len(tris) - 1} | {r.first for r in strip.runs}
        centroids = self._verts.mean(axis=1)
        first = [k for k in (0, a.cycle_start, a.cycle_start + 1, len(tris) - 1) if k < len(tris)]
        order = list(dict.fromkeys(first + sorted(j for j in marked if j < len(tris))))
        index_labels = [(centroids[k, 0], centroids[k, 1], f"t{k}", "#000000", False) for k in order]
        self._base_labels = index_labels + labels
        self._fit()
        self._draw_ticks()
        r0 = strip.runs[0]
        more = ""
        if len(strip.runs) > 1:  # said here, not written on the turn (it would cover its triangles)
            turns = ", ".join(f"<span style='color:{_RUN_COLOURS[r % len(_RUN_COLOURS)]}'>at t{run.first}: "
                              f"r{r + 1}, s{r + 1}</span>" for r, run in enumerate(strip.runs) if r > 0)
            more = f"; the pattern turns (new lines) {turns}"
        shown = "" if len(tris) == a.K else f" (first {len(tris)} of K = {a.K})"
        if live:
            shown = (f" (first {len(tris)} of K = {a.K}, outlined, while dragging; up to "
                     f"{min(a.K, 2000)} filled when the drag ends)")
        self._caption_text = (
            f"<span style='color:{style.OBTUSE}'>■</span> obtuse &nbsp;"
            f"<span style='color:{style.NONOBTUSE}'>■</span> non-obtuse &nbsp;·&nbsp; "
            f"{len(tris)} triangles{shown} between r and s; <span style='color:#d62728'>cos β₀ = "
            f"{r0.projection:.4f}</span> holds φ₀ = {r0.phi:.3f} pieces |AC| = {r0.base:.4f}; "
            f"height sin β₀ = {r0.height:.4f}{more}")
        self._show_caption()
        self._on_selection(self.doc.selected)

    def _fit(self, slack: float | None = None) -> None:
        """Frame the triangles, at equal aspect or, a flat (tall) strip, stretched across its
        short side to fill the view (:meth:`_fill_stretch`; the caption and the axis say so).
        The stretch is kept while the one that fills the view is within ``slack`` of it
        (default: :data:`RATIO_SLACK` during a drag, else 0)."""
        lo, hi = self._verts.reshape(-1, 2).min(0), self._verts.reshape(-1, 2).max(0)
        w, h = float(hi[0] - lo[0]), float(hi[1] - lo[1])
        self._flat = bool(0 < min(w, h) < FLAT * max(w, h)) and np.isfinite(w) and np.isfinite(h)
        axis = "y" if h < w else "x"
        stretch = 1.0
        if self._flat:
            slo, shi = self._stretched_bounds()
            stretch = self._fill_stretch(float(shi[0] - slo[0]), float(shi[1] - slo[1]))
            if stretch > 1.0:
                lo, hi = slo, shi
        live = self.doc.dragging
        if slack is None:
            slack = RATIO_SLACK if live else 0.0
        if (stretch > 1.0 and self.stretch > 1.0 and axis == self.stretch_axis
                and abs(stretch / self.stretch - 1) < slack):
            stretch = self.stretch  # kept: a new aspect re-zooms the whole view
        if stretch != self.stretch or (stretch > 1.0 and axis != self.stretch_axis):
            live = False  # a new aspect: framed anew (at equal aspect the axis is no matter)
        self._set_stretch(stretch, axis)
        scale = self._scale()
        # the room around the picture, the same on screen on both sides
        pad = 0.05 * max((hi - lo) * scale)
        px, py = pad / scale[0], pad / scale[1]
        frame(self.vb, lo[0] - px, hi[0] + px, lo[1] - py, hi[1] + py, live)
        self._say_stretch()

    def _stretched_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The corners of what a stretched picture frames: the triangles and the places of the
        lines' names (stretched, a run's lines that turn a little leave the triangles' box
        steeply, and a name outside the view is left out)."""
        pts = self._verts.reshape(-1, 2)
        if self._anchors:
            pts = np.vstack([pts, self._anchors])
        return pts.min(0), pts.max(0)

    def _fill_stretch(self, w: float, h: float) -> float:
        """The factor across the short side of the triangles' bounding box ``w`` × ``h`` that
        makes a flat (tall) strip fill the view, its short side drawn at most :data:`MAX_DRAWN`
        of its long side; 1 for a strip not flatter than :data:`FLAT` or where it gains little."""
        if not self._flat:
            return 1.0
        W, H = self.vb.width(), self.vb.height()
        if W > 20 and H > 20:
            k = (H * w) / (W * h) if h < w else (W * h) / (H * w)
        else:  # not laid out yet
            k = STRETCHED * max(w, h) / min(w, h)
        k = min(k, MAX_DRAWN * max(w, h) / min(w, h))
        return k if k >= MIN_STRETCH else 1.0

    def _set_stretch(self, stretch: float, axis: str) -> None:
        self.stretch, self.stretch_axis = stretch, axis
        # pyqtgraph's ratio: the pixels of one unit along x per those of one unit along y
        ratio = 1.0 if stretch == 1.0 else (1.0 / stretch if axis == "y" else stretch)
        if ratio != self._ratio:
            self.vb.setAspectLocked(True, ratio=ratio)
            self._ratio = ratio

    def _scale(self) -> np.ndarray:
        """Drawn length per true length along x and y (in the units of the unstretched axis)."""
        if self.stretch == 1.0:
            return np.ones(2)
        return np.array([1.0, self.stretch] if self.stretch_axis == "y" else [self.stretch, 1.0])

    def stretch_words(self) -> str:
        """The stretch as the axis says it, e.g. "stretched ×140" ("" at equal aspect)."""
        if self.stretch == 1.0:
            return ""
        k = f"{self.stretch:,.0f}" if self.stretch >= 100 else f"{self.stretch:.3g}"
        return f"stretched ×{k}"

    def stretch_note(self, html: bool = False) -> str:
        """What the caption (and an exported picture's subtitle) says first of a stretched
        picture ("" at equal aspect)."""
        if self.stretch == 1.0:
            return ""
        k = self.stretch_words().split("×")[1]
        way, shape = ("vertically", "flatter") if self.stretch_axis == "y" else ("horizontally", "narrower")
        head = f"Not to scale: drawn {way} ×{k}"
        return (f"{f'<b>{head}</b>' if html else head}, to be legible (the triangles are {k} times "
                f"{shape}; the axes give true lengths).")

    def axis_names(self, x: str, y: str) -> tuple[str, str]:
        """The axes' names ``x`` and ``y``, the stretched one's saying its stretch."""
        said = self.stretch_words()
        if not said:
            return x, y
        return (x, f"{y}, {said}") if self.stretch_axis == "y" else (f"{x}, {said}", y)

    def _say_stretch(self) -> None:
        """The stretched axis's label says the stretch; no label at equal aspect."""
        said = self.stretch_words() or None
        if said == self._axis_said:
            return
        pi = self.plot.getPlotItem()
        for side in ("left", "bottom"):
            ax = pi.getAxis(side)
            if said is not None and side == ("left" if self.stretch_axis == "y" else "bottom"):
                ax.setLabel(self.axis_names("x", "y")[side == "left"], color=STRETCH_COLOUR)
            elif ax.label.isVisible():
                ax.showLabel(False)
        self._axis_said = said

    def _resized(self) -> None:
        """A flat strip is stretched anew to fill the view's new shape."""
        if not self._flat or self._strip is None or self.doc.dragging:
            return
        said = self.stretch
        self._fit(RESIZE_SLACK)
        if self.stretch != said:
            self._draw_ticks()
            self._show_caption()

    def _show_caption(self) -> None:
        notes = []
        if self._tick_step > 1:
            notes.append(f"1 tick in {self._tick_step} drawn (they would merge)")
        shown, total = self._labels._shown
        if total > shown:
            notes.append(f"{total - shown} of {total} labels left out for want of room")
        txt = self._caption_text + ("; " + "; ".join(notes) if notes else "")
        if self.stretch > 1.0:  # first: a newcomer must not take the drawn shapes for the true ones
            txt = f"<span style='color:{STRETCH_COLOUR}'>{self.stretch_note(html=True)}</span> " + txt
        set_text(self.caption, txt)

    def _draw_run(self, r: int, run, verts: np.ndarray, labels: list) -> None:
        o, d, n = (np.asarray(x) for x in (run.origin, run.direction, run.normal))
        colour = _RUN_COLOURS[r % len(_RUN_COLOURS)]
        along = (verts.reshape(-1, 2) - o) @ d
        t0, t1 = min(along.min(), 0.0), max(along.max(), run.projection)
        ext = 0.08 * (t1 - t0)
        for off, name in ((0.0, "r"), (run.height, "s")):
            a = o + n * off + d * (t0 - ext)
            b = o + n * off + d * (t1 + ext)
            line = self._lines.take()
            line.setData([a[0], b[0]], [a[1], b[1]])
            line.setPen(pg.mkPen(colour, width=self._width))  # solid: dashed pens are slow to rasterize
            # at the run's own far end (past its last triangle), where no other run's lines are
            at = o + n * off + d * (t1 + 0.5 * ext)
            self._anchors.append(at)
            labels.append((at[0], at[1], f"{name}{'' if r == 0 else str(r + 1)}", colour, True, 10.0))
        # the segment cos β on r, cut into pieces of the shortest edge (Lemma 6)
        end = o + d * run.projection
        seg = self._lines.take()
        seg.setData([o[0], end[0]], [o[1], end[1]])
        seg.setPen(pg.mkPen("#d62728", width=3))
        self._runs.append((o, d, n, run, end, 0.04 * max(run.height, run.projection)))

    def _draw_ticks(self) -> None:
        """The pieces of cos β on r, a tick each; every k-th when they would be closer than
        :data:`MIN_TICK_PX` (a needle's φ₀ is about K: thousands of ticks, tens to a pixel)."""
        self._ticks.begin()
        px, py = self.vb.viewPixelSize() if self.vb.width() > 0 else (0.0, 0.0)
        self._tick_step = 1
        scale = self._scale()
        for o, d, n, run, end, h in self._runs:
            n_ticks = int(np.floor(run.phi + 1e-12)) + 1
            if self.stretch == 1.0:
                step = round_step(MIN_TICK_PX * px / run.base) if px > 0 and run.base > 0 else 1
            else:  # the pieces' length on screen along r, and ticks as long on screen as unstretched
                on_screen = run.base * np.hypot(d[0] / px, d[1] / py) if px > 0 and py > 0 else 0.0
                step = round_step(MIN_TICK_PX / on_screen) if on_screen > 0 else 1
                across = np.hypot(*(n * scale))
                h = 0.04 * max(run.height * across, run.projection * np.hypot(*(d * scale))) / across
            if self._outlines_only and n_ticks > DRAG_TICKS:
                step = max(step, round_step(n_ticks / DRAG_TICKS))
            self._tick_step = max(self._tick_step, step)
            k = np.arange(0, n_ticks, step)
            marks = np.vstack([o + np.outer(k * run.base, d), end])
            # ticks as short segments across r: one curve item, far cheaper than a scatter per frame
            seg_pts = np.empty((2 * len(marks), 2))
            seg_pts[0::2] = marks - h * n
            seg_pts[1::2] = marks + h * n
            tick = self._ticks.take()
            tick.setData(seg_pts[:, 0], seg_pts[:, 1], connect="pairs")
            every = "" if step == 1 else f" (1 tick in {step} drawn)"
            tick.setToolTip(f"cos β of t{run.first} on r, cut into pieces of length |AC| = {run.base:.4g}: "
                            f"φ = {run.phi:.4f}{every}")
        self._ticks.end()
        if self._caption_text:
            self._show_caption()

    def _on_selection(self, j: int) -> None:
        if self._strip is None:  # no strip (another partition's classes): nothing to select here
            return
        labels = list(self._base_labels)
        if 0 <= j < len(self._verts):
            self._sel_item.setPath(_poly_path(self._verts[j]))
            c = self._verts[j].mean(0)
            # the selected class first: it always gets its place; its plain label goes
            labels = [(c[0], c[1], f"t{j}", "#000000", True)] + [lab for lab in labels if lab[2] != f"t{j}"]
        else:
            self._sel_item.setPath(QtGui.QPainterPath())
        self._labels.set_labels(labels)

    def _group_item(self, colour: str) -> QtWidgets.QGraphicsPathItem:
        item = QtWidgets.QGraphicsPathItem()
        item.setBrush(_fill(colour))
        item.setPen(pg.mkPen(colour, width=LINE_WIDTH, cosmetic=True))
        self.vb.addItem(item)
        return item

    def triangle_at(self, x: float, y: float) -> int:
        """Index of the strip triangle under ``(x, y)``, -1 if none."""
        v = self._verts
        if not len(v):
            return -1
        a, b, c = v[:, 0], v[:, 1], v[:, 2]

        def side(p, q):
            return (q[:, 0] - p[:, 0]) * (y - p[:, 1]) - (q[:, 1] - p[:, 1]) * (x - p[:, 0])

        s = np.stack([side(a, b), side(b, c), side(c, a)])
        hit = np.flatnonzero((s >= 0).all(0) | (s <= 0).all(0))
        return int(hit[-1]) if hit.size else -1

    def _clicked(self, ev) -> None:
        if ev.button() != QtCore.Qt.MouseButton.LeftButton:
            return
        p = self.vb.mapSceneToView(ev.scenePos())
        j = self.triangle_at(p.x(), p.y())
        if j >= 0:
            self.doc.select(-1 if j == self.doc.selected else j)


class _PoolItems:
    """The strip's marks the labels avoid: outlines, lines, ticks, the selection (the pools'
    items as they are at each paint)."""

    def __init__(self, view: StripView):
        self._view = view

    def __iter__(self):
        v = self._view
        yield from (v._obtuse_item, v._nonobtuse_item, v._sel_item)
        for pool in v._pools:
            yield from pool._items



def _poly_path(v: np.ndarray) -> QtGui.QPainterPath:
    path = QtGui.QPainterPath()
    path.addPolygon(QtGui.QPolygonF([QtCore.QPointF(x, y) for x, y in np.vstack([v, v[:1]])]))
    return path


def _fill(colour: str) -> QtGui.QBrush:
    """The translucent fill of the strip's triangles (they overlap: the overlaps read darker)."""
    c = QtGui.QColor(colour)
    c.setAlpha(90)
    return QtGui.QBrush(c)
