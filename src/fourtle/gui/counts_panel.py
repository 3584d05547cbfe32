"""Exact counts per level and class, Proposition 10 beside them, and the fractions (Fig. 7)."""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtGui, QtWidgets

from . import style
from .document import Document
from .items import fixed_lines

#: Fraction curves drawn for at most this many classes (the table keeps them all).
MAX_CURVES = 40


class CountsModel(QtCore.QAbstractTableModel):
    """Rows: levels ``0 … m``; columns: classes present, then eq. (4)'s verdict if it applies."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self._a = None
        self._ncls = 0
        self._prop = False
        self.selected = -1

    def set_analysis(self, a) -> None:
        self.beginResetModel()
        self._a = a
        self._ncls = min(a.K, a.level + 1)
        self._prop = a.counts.prop10_agrees is not None
        self.endResetModel()

    def set_selected(self, j: int) -> None:
        self.selected = j
        if self.rowCount() and self.columnCount():
            self.dataChanged.emit(self.index(0, 0), self.index(self.rowCount() - 1, self.columnCount() - 1),
                                  [QtCore.Qt.ItemDataRole.BackgroundRole])

    @property
    def n_classes(self) -> int:
        return self._ncls

    def rowCount(self, parent=QtCore.QModelIndex()) -> int:  # noqa: N802
        return 0 if self._a is None or parent.isValid() else self._a.level + 1

    def columnCount(self, parent=QtCore.QModelIndex()) -> int:  # noqa: N802
        return 0 if self._a is None or parent.isValid() else self._ncls + (1 if self._prop else 0)

    def data(self, index, role=QtCore.Qt.ItemDataRole.DisplayRole):
        a = self._a
        if a is None or not index.isValid():
            return None
        m, j = index.row(), index.column()
        if j < self._ncls:
            if role == QtCore.Qt.ItemDataRole.DisplayRole:
                row = a.counts.levels[m]
                return str(row[j]) if j < len(row) else ""
            if role == QtCore.Qt.ItemDataRole.TextAlignmentRole:
                return int(QtCore.Qt.AlignmentFlag.AlignRight | QtCore.Qt.AlignmentFlag.AlignVCenter)
            if role == QtCore.Qt.ItemDataRole.BackgroundRole and j == self.selected:
                return QtGui.QBrush(QtGui.QColor("#fff2a8"))
            if role == QtCore.Qt.ItemDataRole.ToolTipRole:
                row = a.counts.levels[m]
                n = row[j] if j < len(row) else 0
                tip = f"level {m}, {style.class_name(j)}: {n:,} of {4**m:,} triangles (exact)"
                if a.counts.prop10 is not None:
                    tip += f"; eq. (4) gives {a.counts.prop10[m][j]}"
                return tip
            return None
        ok = a.counts.prop10_agrees[m]
        if role == QtCore.Qt.ItemDataRole.DisplayRole:
            return "✓ agrees" if ok else "✗ differs"
        if role == QtCore.Qt.ItemDataRole.BackgroundRole:
            return QtGui.QBrush(QtGui.QColor(style.HOLDS if ok else style.FAILS))
        if role == QtCore.Qt.ItemDataRole.ToolTipRole:
            return f"Proposition 10, eq. (4), at level {m}: " + ", ".join(str(x) for x in a.counts.prop10[m])
        if role == QtCore.Qt.ItemDataRole.TextAlignmentRole:
            return int(QtCore.Qt.AlignmentFlag.AlignCenter)
        return None

    def headerData(self, section, orientation, role=QtCore.Qt.ItemDataRole.DisplayRole):  # noqa: N802
        if self._a is None:
            return None
        if orientation == QtCore.Qt.Orientation.Vertical:
            if role == QtCore.Qt.ItemDataRole.DisplayRole:
                return f"m = {section}"
            return None
        if section < self._ncls:
            if role == QtCore.Qt.ItemDataRole.DisplayRole:
                return style.class_name(section)
            if role == QtCore.Qt.ItemDataRole.DecorationRole:
                pm = QtGui.QPixmap(10, 10)
                pm.fill(style.class_color(section))
                return QtGui.QIcon(pm)
            if role == QtCore.Qt.ItemDataRole.ToolTipRole:
                c = self._a.classes[section]
                return f"{style.class_name(section)}: γ, β, α = {style.angles_text(c.angles_deg)}; click to select"
            return None
        if role == QtCore.Qt.ItemDataRole.DisplayRole:
            return "eq. (4)"
        if role == QtCore.Qt.ItemDataRole.ToolTipRole:
            return "Does Proposition 10's closed form agree with the exact counts at this level?"
        return None


class CountsPanel(QtWidgets.QWidget):
    """The exact counts table above the plot of ``t_j^(m) / 4^m`` with Corollary 11's limits."""

    def __init__(self, document: Document, parent: QtWidgets.QWidget | None = None):
        super().__init__(parent)
        self.doc = document
        self.model = CountsModel(self)
        self.table = QtWidgets.QTableView()
        self.table.setObjectName("countsTable")
        self.table.setModel(self.model)
        self.table.setEditTriggers(QtWidgets.QAbstractItemView.EditTrigger.NoEditTriggers)
        self.table.setSelectionMode(QtWidgets.QAbstractItemView.SelectionMode.NoSelection)
        # fitted when the table changes shape, not re-measured on every change (see _on_changed)
        self.table.horizontalHeader().setSectionResizeMode(QtWidgets.QHeaderView.ResizeMode.Interactive)
        self.table.verticalHeader().setSectionResizeMode(QtWidgets.QHeaderView.ResizeMode.Fixed)
        self.table.verticalHeader().setDefaultSectionSize(20)
        self.table.horizontalHeader().sectionClicked.connect(self._header_clicked)
        self.note = QtWidgets.QLabel()
        self.note.setObjectName("countsNote")
        self.note.setWordWrap(True)
        fixed_lines(self.note, 2)
        self.plot = pg.PlotWidget(background=style.BACKGROUND)
        pi = self.plot.getPlotItem()
        pi.hideButtons()
        pi.setMenuEnabled(False)
        for ax in ("left", "bottom"):
            pi.getAxis(ax).enableAutoSIPrefix(False)
        pi.setLabel("bottom", "level m")
        pi.setLabel("left", "fraction t_j^(m) / 4^m")
        pi.showGrid(x=True, y=True, alpha=0.2)
        pi.setYRange(0, 1.02, padding=0)
        self.vb = pi.getViewBox()
        self.vb.setMouseEnabled(x=False, y=False)
        self._curves: list[pg.PlotDataItem] = []
        self._key = None
        self._limits: list = []
        self.plot.setToolTip("Fraction of each class per level (Fig. 7); dashed: Corollary 11's limits")
        split = QtWidgets.QSplitter(QtCore.Qt.Orientation.Vertical)
        top = QtWidgets.QWidget()
        tl = QtWidgets.QVBoxLayout(top)
        tl.setContentsMargins(0, 0, 0, 0)
        tl.addWidget(self.note)
        tl.addWidget(self.table, 1)
        split.addWidget(top)
        split.addWidget(self.plot)
        split.setSizes([200, 200])
        self.splitter = split
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addWidget(split)
        document.changed.connect(self._on_changed)
        document.selectionChanged.connect(self._on_selection)
        self._on_changed(document.analysis)

    def _on_changed(self, a) -> None:
        # the counts depend only on the orbit's shape (K, the cycle) and the level: during a drag
        # they rarely change, and then nothing here needs redoing
        key = (a.level, a.K, a.cycle_start, a.counts.prop10_note)
        if key == self._key:
            self.model._a = a  # tooltips show this analysis' angles
            return
        self._key = key
        self.model.set_analysis(a)
        self.table.resizeColumnsToContents()
        self.model.selected = self.doc.selected
        levels = a.counts.levels
        m = np.arange(a.level + 1)
        n = min(self.model.n_classes, MAX_CURVES)
        while len(self._curves) < n:
            c = pg.PlotDataItem(symbol="o", symbolSize=5)
            self.plot.addItem(c)
            self._curves.append(c)
        for j, curve in enumerate(self._curves):
            if j >= n:
                curve.setData([], [])
                continue
            frac = [levels[k][j] / 4**k if j < len(levels[k]) else 0.0 for k in range(a.level + 1)]
            col = style.class_color(j)
            curve.setData(m, frac)
            curve.setPen(pg.mkPen(col, width=3 if j == self.doc.selected else 1.5))
            curve.setSymbolBrush(pg.mkBrush(col))
            curve.setSymbolPen(pg.mkPen(col))
        for it in self._limits:
            self.plot.removeItem(it)
        self._limits = []
        lim = a.counts.limits
        by_value: dict[float, list[int]] = {}
        for j, v in enumerate(lim):
            if v:
                by_value.setdefault(v, []).append(j)
        for v, js in by_value.items():
            names = ", ".join(f"t{j}" for j in js)
            line = pg.InfiniteLine(pos=v, angle=0, pen=pg.mkPen("#444", width=1.2, style=QtCore.Qt.PenStyle.DashLine),
                                   label=f"Cor. 11 limit {v:g} ({names})",
                                   labelOpts={"position": 0.98, "color": "#333", "anchors": [(1, 1), (1, 1)]})
            self.plot.addItem(line)
            self._limits.append(line)
        self.plot.getPlotItem().setXRange(0, max(1, a.level), padding=0.03)
        note = f"Exact counts t_j^(m) per level m (rows) and class (columns). Proposition 10: {a.counts.prop10_note}"
        if a.counts.prop10_agrees is not None:
            note += " — " + ("agrees at every level" if all(a.counts.prop10_agrees)
                             else "differs at some levels")
        self.note.setText(note)

    def _on_selection(self, j: int) -> None:
        self.model.set_selected(j)
        for i, c in enumerate(self._curves):
            c.setPen(pg.mkPen(style.class_color(i), width=3 if i == j else 1.5))

    def _header_clicked(self, section: int) -> None:
        if section < self.model.n_classes:
            self.doc.select(-1 if section == self.doc.selected else section)
