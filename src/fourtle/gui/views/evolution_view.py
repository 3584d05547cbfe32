"""The normalized evolution of the orbit in shape space (the paper's Figs. 10 and 11)."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6 import QtWidgets

from ...core.shape_space import EQUILATERAL, boundary_curves
from .. import style
from ..document import Document
from ..items import Caption, LabelsItem, cached, equal_aspect_plot, frame, move_points, set_text

#: Apexes labelled with their index up to this many.
MAX_LABELS = 30


class EvolutionView(QtWidgets.QWidget):
    """Every class on the shared longest edge ``[0, 1]``: the apex trajectory in its region.

    The region's boundary (``Re z = 1/2``, ``|z − 1| = 1``), the right-angle circle
    ``|z − 1/2| = 1/2`` (obtuse inside) and the equilateral apex are drawn once; the apexes of
    :attr:`Analysis.apexes` are joined in orbit order.  Clicking an apex selects its class.
    """

    def __init__(self, document: Document, parent: QtWidgets.QWidget | None = None):
        super().__init__(parent)
        self.doc = document
        self.plot, _, self.vb = equal_aspect_plot("Re z", "Im z")
        curves = boundary_curves()
        pen = pg.mkPen("k", width=1.5)
        for key in ("outer_arc", "symmetry_line", "base"):
            c = curves[key]
            self.vb.addItem(cached(pg.PlotCurveItem(c[:, 0], c[:, 1], pen=pen)))
        rc = curves["right_circle"]
        self.vb.addItem(cached(pg.PlotCurveItem(rc[:, 0], rc[:, 1],
                                                pen=pg.mkPen("#d62728", width=1.5))))  # solid: dashes cost a frame
        eq = pg.ScatterPlotItem([EQUILATERAL[0]], [EQUILATERAL[1]], symbol="star", size=16,
                                brush=pg.mkBrush("#ffd700"), pen=pg.mkPen("k"))
        eq.setToolTip("The equilateral apex 1/2 + i√3/2")
        self.vb.addItem(eq)
        for txt, x, y, anchor in (("|z − 1| = 1", 0.2, 0.66, (1, 0.5)),
                                  ("Re z = 1/2", 0.5, 0.72, (-0.05, 0.5)),
                                  ("|z − ½| = ½ (right angle)", 0.36, 0.49, (0.5, 1.0)),
                                  ("obtuse", 0.27, 0.18, (0.5, 0.5)),
                                  ("acute", 0.4, 0.6, (0.5, 0.5)),
                                  ("equilateral", 0.5, 0.866, (-0.15, 0.5))):
            t = pg.TextItem(html=f"<span style='font-size:9pt; color:#555'>{txt}</span>", anchor=anchor)
            t.setPos(x, y)
            self.vb.addItem(cached(t))
        self.path = pg.PlotCurveItem(pen=pg.mkPen("#666666", width=1))
        self.vb.addItem(self.path)
        self.points = pg.ScatterPlotItem(size=9, pen=pg.mkPen("k", width=0.8), hoverable=True,
                                         tip=self._tip)
        self.points.sigClicked.connect(self._clicked)
        self.vb.addItem(self.points)
        self.selected_point = pg.ScatterPlotItem(size=20, brush=None, pen=pg.mkPen(style.HIGHLIGHT, width=2.5))
        self.vb.addItem(self.selected_point)
        self._labels = LabelsItem(8.0, background=False)
        self._labels.setZValue(5)
        self.vb.addItem(self._labels)
        self._z = np.zeros((0, 2))
        self._brushes: list = []
        self.caption = Caption(2)
        self.caption.setObjectName("evolutionCaption")
        self.zoom = QtWidgets.QCheckBox("zoom to the orbit")
        self.zoom.setObjectName("evolutionZoom")
        self.zoom.setChecked(True)
        self.zoom.setToolTip("Frame the apexes of this orbit; unchecked, the whole region")
        self.zoom.toggled.connect(lambda _on: self._frame())
        top = QtWidgets.QHBoxLayout()
        top.addWidget(self.caption, 1)
        top.addWidget(self.zoom)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addLayout(top)
        lay.addWidget(self.plot, 1)
        document.changed.connect(self._on_changed)
        document.selectionChanged.connect(self._on_selection)
        self._on_changed(document.analysis)

    def _tip(self, x, y, data):
        c = self.doc.analysis.classes[int(data)]
        return f"{style.class_name(c.index)}: γ, β, α = {style.angles_text(c.angles_deg)}"

    def _on_changed(self, a) -> None:
        z = a.apexes
        self._z = z
        self.path.setData(z[:, 0], z[:, 1])
        # point j is always class j's colour: the same number of points only moves them
        if not move_points(self.points, z[:, 0], z[:, 1]):
            while len(self._brushes) < len(z):
                self._brushes.append(pg.mkBrush(style.class_color(len(self._brushes))))
            brushes = self._brushes[:len(z)]
            self.points.setData(x=z[:, 0], y=z[:, 1], brush=brushes, data=np.arange(len(z)))
        labels = []
        if len(z) <= MAX_LABELS:
            # the cycle first: its points sit close together and must not hide each other's index
            order = list(range(a.cycle_start, len(z))) + list(range(min(a.cycle_start, len(z))))
            labels = [(z[j, 0], z[j, 1], str(j), "#000000", j >= a.cycle_start) for j in order]
        self._labels.set_labels(labels)
        self._frame()
        cyc = " ⇄ ".join(f"t{j}" for j in range(a.cycle_start, a.K))
        set_text(self.caption, f"Apexes of t₀ … t{a.K - 1} on the longest edge [0, 1], joined in orbit "
                             f"order; ends in {cyc}")
        self._on_selection(self.doc.selected)

    def _frame(self) -> None:
        if not self.zoom.isChecked() or not len(self._z):
            self.vb.setRange(xRange=(-0.02, 0.62), yRange=(-0.02, 0.9), padding=0)
            return
        lo, hi = self._z.min(0), self._z.max(0)
        size = max(float(max(hi - lo)), 0.05)
        c = (lo + hi) / 2
        h = 0.6 * size
        frame(self.vb, c[0] - h, c[0] + h, max(-0.01, c[1] - h), c[1] + h, self.doc.dragging)

    def _on_selection(self, j: int) -> None:
        if 0 <= j < len(self._z):
            x, y = self._z[j:j + 1, 0], self._z[j:j + 1, 1]
            if not move_points(self.selected_point, x, y):
                self.selected_point.setData(x, y)
        else:
            self.selected_point.setData([], [])

    def _clicked(self, _item, points, _ev) -> None:
        if len(points):
            j = int(points[0].data())
            self.doc.select(-1 if j == self.doc.selected else j)
