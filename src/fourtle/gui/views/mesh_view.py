"""The uniformly refined mesh at the current level, faces filled by class."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtGui, QtWidgets

from ...core.errors import LevelTooLargeError
from ...core.mesh import Mesh, refine
from .. import style
from ..document import MAX_LEVEL, Document
from ..items import Caption, equal_aspect_plot, frame, set_text

#: Finest level drawn (4^9 = 262,144 faces, ~0.3 s to draw); above it the view says so.
MAX_DRAWN_LEVEL = 9
#: Finest level drawn while a vertex is dragged: 256 faces are refined and painted in well under
#: a millisecond, so the whole window keeps up with the mouse; 1,024 take 3 ms of a 16 ms frame.
DRAG_LEVEL = 4
#: During a drag the vertical stretch of a flat triangle is kept while the exact one stays
#: within this fraction of it.
RATIO_SLACK = 0.25
#: Face outlines are drawn up to this level; finer, they would only darken the fill.
EDGES_LEVEL = 4
#: Triangles flatter than this (height / width) are stretched vertically unless "true shape"
#: is checked: at equal aspect the paper's T2 is a single line of pixels.
FLAT = 1 / 8
#: ... and stretched to this height / width.
STRETCHED = 1 / 4


class MeshItem(pg.GraphicsObject):
    """All faces of a mesh as one path per class: a million faces are a few paths, not items.

    Its shape is its bounding box, so hover and click hit-tests never walk the paths.
    """

    def __init__(self):
        super().__init__()
        self._paths: list[tuple[int, QtGui.QPainterPath]] = []
        self._rect = QtCore.QRectF()
        self._selected = -1
        self._edges = False

    def set_mesh(self, mesh: Mesh | None, edges: bool) -> None:
        self.prepareGeometryChange()
        self._paths = []
        self._edges = edges
        if mesh is None:
            self._rect = QtCore.QRectF()
            self.update()
            return
        labels = mesh.labels
        # refine() keeps faces grouped by class; the boundaries are where the label changes
        cuts = np.flatnonzero(np.diff(labels)) + 1
        starts = np.concatenate([[0], cuts])
        ends = np.concatenate([cuts, [labels.size]])
        pts = mesh.points
        for s, e in zip(starts, ends):
            f = mesh.faces[s:e]
            idx = np.concatenate([f, f[:, :1]], axis=1).ravel()
            conn = np.ones((e - s, 4), np.int32)
            conn[:, 3] = 0  # each triangle is its own closed subpath
            path = pg.arrayToQPath(pts[idx, 0], pts[idx, 1], connect=conn.ravel(), finiteCheck=False)
            self._paths.append((int(labels[s]), path))
        lo, hi = pts.min(0), pts.max(0)
        with np.errstate(all="ignore"):  # near the float limits a width overflows: clamp it
            wh = np.minimum(hi - lo, 1e300)
        self._rect = QtCore.QRectF(lo[0], lo[1], wh[0], wh[1])
        self.update()

    def set_selected(self, j: int) -> None:
        self._selected = j
        self.update()

    def boundingRect(self) -> QtCore.QRectF:  # noqa: N802
        return self._rect

    def shape(self) -> QtGui.QPainterPath:
        p = QtGui.QPainterPath()
        p.addRect(self._rect)
        return p

    def paint(self, p: QtGui.QPainter, *_):
        edge_pen = pg.mkPen(20, 20, 20, 150, width=1, cosmetic=True) if self._edges \
            else QtGui.QPen(QtCore.Qt.PenStyle.NoPen)
        # fade the others only if the selected class is drawn at this level
        fade = any(j == self._selected for j, _ in self._paths)
        for j, path in self._paths:
            c = style.class_color(j)
            if fade and j != self._selected:
                c.setAlpha(55)  # the selected class stands out, the others stay legible
            p.setBrush(QtGui.QBrush(c))
            p.setPen(edge_pen)
            p.drawPath(path)
        if fade and self._edges:  # finer, an outline per tiny face would paint the class black
            for j, path in self._paths:
                if j == self._selected:
                    p.setBrush(QtCore.Qt.BrushStyle.NoBrush)
                    p.setPen(pg.mkPen(style.HIGHLIGHT, width=1.5, cosmetic=True))
                    p.drawPath(path)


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
        self._ratio = None
        self._ratio_stale = False
        self.mesh: Mesh | None = None
        self._mesh_key = None

        self.plot, _, self.vb = equal_aspect_plot(axes=False)
        self.item = MeshItem()
        self.vb.addItem(self.item)
        self.outline = pg.PlotCurveItem(pen=pg.mkPen("k", width=2))
        self.vb.addItem(self.outline)
        self.plot.scene().sigMouseMoved.connect(self._hover)
        self.plot.scene().sigMouseClicked.connect(self._clicked)

        self.legend = QtWidgets.QListWidget()
        self.legend.setObjectName("meshLegend")
        self.legend.setToolTip("Classes present at this level: click one to highlight it everywhere")
        self.legend.setMinimumWidth(120)
        self.legend.setMaximumWidth(170)
        self.legend.itemClicked.connect(self._legend_clicked)

        self.slider = QtWidgets.QSlider(QtCore.Qt.Orientation.Horizontal)
        self.slider.setRange(0, MAX_DRAWN_LEVEL + 3)
        self.slider.setPageStep(1)
        self.slider.setToolTip("Refinement level (PageUp / PageDown)")
        self.spin = QtWidgets.QSpinBox()
        self.spin.setRange(0, MAX_LEVEL)
        self.spin.setPrefix("level ")
        self.spin.setToolTip(f"Refinement level; counts stay exact up to {MAX_LEVEL}, the mesh is "
                             f"drawn up to level {MAX_DRAWN_LEVEL}")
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
        self.status = Caption(3)
        self.status.setObjectName("meshStatus")
        self.hover_label = Caption(1)
        self.hover_label.setObjectName("meshHover")
        self.true_shape = QtWidgets.QCheckBox("true shape")
        self.true_shape.setObjectName("meshTrueShape")
        self.true_shape.setToolTip("Equal aspect always; unchecked, very flat triangles are stretched "
                                   "vertically so their faces can be seen")
        self.true_shape.toggled.connect(lambda _on: self._frame(self.doc.analysis))

        controls = QtWidgets.QHBoxLayout()
        controls.addWidget(self.play)
        controls.addWidget(self.slider, 1)
        controls.addWidget(self.spin)
        controls.addWidget(self.true_shape)
        left = QtWidgets.QVBoxLayout()
        left.addWidget(self.plot, 1)
        left.addLayout(controls)
        left.addWidget(self.status)
        left.addWidget(self.hover_label)
        lay = QtWidgets.QHBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addLayout(left, 1)
        lay.addWidget(self.legend)

        document.changed.connect(self._on_changed)
        document.dragStateChanged.connect(lambda _d: self._on_changed(self.doc.analysis))
        document.selectionChanged.connect(self._on_selection)
        self._on_changed(document.analysis)

    # ------------------------------------------------------------------ drawing
    def _target_level(self) -> int:
        m = min(self.doc.level, MAX_DRAWN_LEVEL)
        return min(m, DRAG_LEVEL) if self.doc.dragging else m

    def _on_changed(self, a) -> None:
        for w, v in ((self.slider, min(a.level, self.slider.maximum())), (self.spin, a.level)):
            if w.value() != v:
                w.blockSignals(True)
                w.setValue(v)
                w.blockSignals(False)
        level = self._target_level()
        key = (a.triangle, level)
        if key == self._mesh_key and self._ratio_stale and not self.doc.dragging:
            self._frame(a)  # the drag is over: the exact stretch
        if key != self._mesh_key:
            try:
                self.mesh = refine(a.triangle, level, orbit=a.orbit)
            except LevelTooLargeError:
                self.mesh = None
            self._mesh_key = key
            self.drawn_level = level if self.mesh is not None else None
            # no outlines on the coarse stand-in of a drag: it keeps the look of the finer mesh
            coarse = level < min(a.level, MAX_DRAWN_LEVEL)
            self.item.set_mesh(self.mesh, edges=level <= EDGES_LEVEL and not coarse)
            v = np.asarray(a.triangle.vertices)
            loop = np.vstack([v, v[:1]])
            self.outline.setData(loop[:, 0], loop[:, 1])
            self._frame(a)
        self._update_status(a)
        self._update_legend(a)

    def _frame(self, a) -> None:
        from ..items import safe_range

        v = np.asarray(a.triangle.vertices)
        with np.errstate(all="ignore"):
            w, h = np.ptp(v[:, 0]), np.ptp(v[:, 1])
        if not (np.isfinite(w) and np.isfinite(h)):  # coordinates near ±1e308: no stretch, a safe range
            (x0, x1), (y0, y1) = (safe_range(v[:, k].min(), v[:, k].max(), 0.0) for k in (0, 1))
            frame(self.vb, x0, x1, y0, y1, self.doc.dragging)
            self._update_status(a)
            return
        stretch = 1.0
        if not self.true_shape.isChecked() and min(w, h) < FLAT * max(w, h):
            stretch = STRETCHED * max(w, h) / min(w, h)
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
        pw, ph = 0.04 * (w or 1), 0.04 * (h or 1)
        frame(self.vb, v[:, 0].min() - pw, v[:, 0].max() + pw, v[:, 1].min() - ph, v[:, 1].max() + ph, live)
        self._update_status(a)

    def _update_status(self, a) -> None:
        m, d = a.level, self.drawn_level
        n = 4**m
        if d is None:
            txt = f"Level {m}: {n:,} triangles — too many to draw; the counts stay exact."
        elif d == m:
            txt = f"Level {m}: {n:,} triangles, {min(m + 1, a.K)} of the K = {a.K} classes present."
        elif self.doc.dragging:
            txt = (f"Level {m}: {n:,} triangles — drawn at level {d} while dragging; "
                   f"level {m} when the drag ends.")
        else:
            txt = (f"Level {m}: {n:,} triangles — finer than level {MAX_DRAWN_LEVEL}, the finest drawn; "
                   f"shown at level {d}. The counts stay exact.")
        if getattr(self, "stretch", 1.0) > 1.0:
            txt += f" Stretched ×{self.stretch:.3g} across its longest side to be seen (see “true shape”)."
        set_text(self.status, txt)

    def _update_legend(self, a) -> None:
        present = min(a.level + 1, a.K) if self.drawn_level is None else min(self.drawn_level + 1, a.K)
        counts = a.counts.levels[self.drawn_level if self.drawn_level is not None else a.level]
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
            g, b, al = c.angles_deg
            set_text(it, f"{style.class_name(j)}  {g:.1f}° {b:.1f}° {al:.1f}°")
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

    def _icon(self, j: int) -> QtGui.QIcon:
        pm = QtGui.QPixmap(14, 14)
        pm.fill(style.class_color(j))
        return QtGui.QIcon(pm)

    def _on_selection(self, j: int) -> None:
        self.item.set_selected(j)
        for i in range(self.legend.count()):
            it = self.legend.item(i)
            it.setSelected(it.data(QtCore.Qt.ItemDataRole.UserRole) == j)

    # ------------------------------------------------------------------ interaction
    def face_at(self, x: float, y: float) -> int:
        """Class of the drawn face under ``(x, y)``, -1 outside the mesh."""
        m = self.mesh
        if m is None:
            return -1
        tri = m.points[m.faces]  # (F, 3, 2)
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]

        def side(p, q):
            return (q[:, 0] - p[:, 0]) * (y - p[:, 1]) - (q[:, 1] - p[:, 1]) * (x - p[:, 0])

        s1, s2, s3 = side(a, b), side(b, c), side(c, a)
        inside = ((s1 >= 0) & (s2 >= 0) & (s3 >= 0)) | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))
        hit = np.flatnonzero(inside)
        return int(m.labels[hit[0]]) if hit.size else -1

    def _hover(self, pos) -> None:
        if self.mesh is None or not self.vb.sceneBoundingRect().contains(pos):
            return
        p = self.vb.mapSceneToView(pos)
        j = self.face_at(p.x(), p.y())
        if j < 0:
            self.hover_label.setText(" ")
            return
        c = self.doc.analysis.classes[j]
        self.hover_label.setText(f"Face under the pointer: class {style.class_name(j)} "
                                 f"(γ, β, α = {style.angles_text(c.angles_deg)})")

    def _clicked(self, ev) -> None:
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
