"""The Mesh workspace: a triangulation from a file, every element coloured by what 4T-LE does to
it, the level's exact statistics, and a click that makes an element the document's triangle.

What is drawn comes from :func:`fourtle.core.mesh_analysis.analyze_mesh` (one report per mesh,
the per-element values from it), its statistics at level ``m`` and over the levels, and
:func:`fourtle.core.mesh_refine.refine_trimesh` for the refined mesh when it has at most
:data:`FACE_BUDGET` faces; beyond that the level-0 mesh is drawn and the level is statistics
only.  Reading, analysing and refining run in the frame's worker (:mod:`..worker`): the view
shows a progress bar with a Cancel button, and a job that ends late or was cancelled changes
nothing.

Drawing 64 000 elements: one ``QPainterPath`` per colour bin (:data:`N_BINS` of them), built
once per mesh and colour mode, with no outlines above :data:`OUTLINE_MAX` elements.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6 import QtCore, QtGui, QtWidgets

from ...core import mesh_analysis
from ...core.mesh_analysis import MAX_MESH_LEVEL, analyze_mesh
from ...core.triangle import Triangle
from ...io.mesh_read import grouped, read_mesh
from .. import style
from ..items import Caption, plain_plot
from ..worker import BackgroundJob

#: most faces of a refined mesh the workspace draws (the level's statistics are exact at any level)
FACE_BUDGET = 1_000_000
#: colour bins of a continuous quantity (one path each)
N_BINS = 64
#: element outlines are drawn up to this many faces (beyond, they would be a grey blur)
OUTLINE_MAX = 20_000
#: outlines are drawn when a typical element (square root of twice its area) is this wide on screen
OUTLINE_MIN_PX = 7
#: the levels of the worst/mean smallest angle plot
SERIES_LEVELS = tuple(range(0, 41)) + (60, 100, 200, 500, 1000)

#: (key, combo text, caption text) of the colour modes
MODES = (
    ("alpha_limit_deg", "Smallest angle in the limit", "the smallest angle of its descendants in the limit (°)"),
    ("alpha_now_deg", "Smallest angle now", "its smallest angle (°)"),
    ("alpha_min_deg", "Smallest angle ever", "the smallest angle any descendant will have (°)"),
    ("improvement", "Improvement (limit / now)", "smallest angle in the limit / smallest angle now"),
    ("K", "K (dissimilar classes)", "K, the number of dissimilar classes of its orbit"),
    ("ending_case", "Ending case", "how its orbit ends (SPEC §4)"),
)
_MODE_KEYS = [m[0] for m in MODES]
_BAR_LABELS = {"alpha_limit_deg": "limit (°)", "alpha_now_deg": "now (°)", "alpha_min_deg": "ever (°)",
               "improvement": "limit / now", "K": "K"}
_CMAP = pg.colormap.get("viridis")
_LEVEL0, _LEVELM, _LIMIT = "#c4c4c4", "#0072B2", "#D55E00"
_CATEGORY_COLOURS = ["#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#999999"]


# ================================================================================ data
def element_values(report, name: str) -> np.ndarray:
    """Per-element values of ``report`` (an array over its elements), from the report itself."""
    if hasattr(report, "per_element"):
        return np.asarray(report.per_element(name))
    s = np.asarray(report.element_shape)
    info = report.shape_info
    if name == "ending_case":
        return np.array([i["ending_case"] for i in info], dtype=object)[s]
    key = {"alpha_limit_deg": "alpha_limit_bulk_deg"}.get(name, name)
    if name == "improvement":
        per = np.array([i["alpha_limit_bulk_deg"] / i["alpha_now_deg"] for i in info], dtype=np.float64)
    else:
        per = np.array([i[key] for i in info], dtype=np.float64)
    return per[s]


def ending_case_name(code) -> str:
    """The ending case's name (SPEC §4's ``t(N−1) ⇄ t(N)`` …) for a code 1, 2, 3."""
    names = getattr(mesh_analysis, "ENDING_CASES", None)
    if names is not None and isinstance(code, (int, np.integer)) and 1 <= int(code) <= len(names):
        return f"({int(code)}) {names[int(code) - 1]}"
    return str(code)


@dataclass
class LevelStats:
    """What the workspace shows of level ``m``: exact counts (Python ints) and angles shown."""

    level: int
    triangles: int
    histogram: dict  # edges_deg, level_0, level_m, limit_fraction
    smallest_angle_deg: dict  # level_0, level_m, limit
    fraction_below: dict  # level_0, level_m, limit (Fractions)
    threshold_deg: float


def level_stats(mesh, report, m: int) -> LevelStats:
    """The level-``m`` statistics: the report's own (no orbits recomputed) when it offers them."""
    src = report.stats_at(m) if hasattr(report, "stats_at") else (report if report.level == m
                                                                  else analyze_mesh(mesh, m, threshold_deg=report.threshold_deg))

    def get(name, default=None):
        return src.get(name, default) if isinstance(src, dict) else getattr(src, name, default)

    n = report.n_elements
    return LevelStats(m, int(get("triangles", None) or n * 4**m), dict(get("histogram")),
                      dict(get("smallest_angle_deg")), dict(get("fraction_below", {}) or {}),
                      report.threshold_deg)


def level_series(mesh, report, levels) -> dict | None:
    """``{"levels", "worst", "mean"}`` of the smallest angle per level, or None where the report
    cannot give it without recomputing every orbit per level."""
    if not hasattr(report, "level_series"):
        return None
    s = report.level_series(list(levels))
    get = (lambda k: s[k]) if isinstance(s, dict) else (lambda k: getattr(s, k))
    out = {"levels": list(levels)}
    for key, names in (("worst", ("worst", "worst_deg", "worst_smallest_deg")),
                       ("mean", ("mean", "mean_deg", "mean_smallest_deg"))):
        for nm in names:
            try:
                out[key] = [float(v) for v in get(nm)]
                break
            except (KeyError, AttributeError, TypeError):
                continue
    if "worst" not in out:
        return None
    return out


def _refine(mesh, m: int, report):
    from ...core import mesh_refine

    return mesh_refine.refine_trimesh(mesh, m, report=report)


def can_refine() -> bool:
    try:
        from ...core import mesh_refine  # noqa: F401
    except ImportError:
        return False
    return hasattr(mesh_refine, "refine_trimesh")


@dataclass
class Opened:
    mesh: Any
    report: Any
    series: dict | None


# ================================================================================ drawing
def _faces_path(points: np.ndarray, faces: np.ndarray) -> QtGui.QPainterPath:
    idx = np.concatenate([faces, faces[:, :1]], axis=1).ravel()
    conn = np.ones((len(faces), 4), np.int32)
    conn[:, 3] = 0
    return pg.arrayToQPath(points[idx, 0], points[idx, 1], connect=conn.ravel(), finiteCheck=False)


def _scale(p: QtGui.QPainter) -> float:
    """Pixels per data unit of the painter (the geometric mean of its two axes)."""
    t = p.deviceTransform()
    return abs(t.m11() * t.m22() - t.m12() * t.m21()) ** 0.5


class FacesItem(pg.GraphicsObject):
    """Faces as one filled path per colour, optional outlines and one highlighted element."""

    def __init__(self):
        super().__init__()
        self._paths: list[tuple[QtGui.QColor, QtGui.QPainterPath]] = []
        self._outlines = QtGui.QPainterPath()
        self._highlight = QtGui.QPainterPath()
        self._rect = QtCore.QRectF()
        self._outline_size = 0.0

    def set_faces(self, points: np.ndarray, faces: np.ndarray, bins: np.ndarray, colours: list,
                  outlines: tuple[np.ndarray, np.ndarray] | None) -> None:
        self.prepareGeometryChange()
        order = np.argsort(bins, kind="stable")
        sb = bins[order]
        cuts = np.flatnonzero(np.diff(sb)) + 1
        starts = np.concatenate([[0], cuts]).astype(int)
        ends = np.concatenate([cuts, [sb.size]]).astype(int)
        self._paths = [(QtGui.QColor(colours[int(sb[s])]), _faces_path(points, faces[order[s:e]]))
                       for s, e in zip(starts, ends)]
        self._outlines = _faces_path(*outlines) if outlines is not None else QtGui.QPainterPath()
        if outlines is not None:  # the typical element's size: outlines only where elements are wide enough
            op, ot = outlines
            d = op[ot[:, 1]] - op[ot[:, 0]]
            e = op[ot[:, 2]] - op[ot[:, 0]]
            self._outline_size = float(np.median(np.abs(d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0]))) ** 0.5
        lo, hi = points.min(0), points.max(0)
        self._rect = QtCore.QRectF(lo[0], lo[1], hi[0] - lo[0], hi[1] - lo[1])
        self.update()

    def set_highlight(self, vertices: np.ndarray | None) -> None:
        p = QtGui.QPainterPath()
        if vertices is not None:
            p.addPolygon(QtGui.QPolygonF([QtCore.QPointF(float(x), float(y)) for x, y in vertices]))
            p.closeSubpath()
        self._highlight = p
        self.update()

    @property
    def highlighted(self) -> bool:
        return not self._highlight.isEmpty()

    def path_count(self) -> int:
        return len(self._paths)

    def boundingRect(self) -> QtCore.QRectF:  # noqa: N802
        return self._rect

    def shape(self) -> QtGui.QPainterPath:
        p = QtGui.QPainterPath()
        p.addRect(self._rect)
        return p

    def paint(self, p: QtGui.QPainter, *_):
        p.setPen(QtGui.QPen(QtCore.Qt.PenStyle.NoPen))
        for c, path in self._paths:
            p.setBrush(QtGui.QBrush(c))
            p.drawPath(path)
        p.setBrush(QtCore.Qt.BrushStyle.NoBrush)
        if not self._outlines.isEmpty() and self._outline_size * _scale(p) >= OUTLINE_MIN_PX:
            p.setPen(pg.mkPen(255, 255, 255, 110, width=1, cosmetic=True))
            p.drawPath(self._outlines)
        if not self._highlight.isEmpty():
            p.setPen(pg.mkPen(255, 255, 255, 255, width=5, cosmetic=True))
            p.drawPath(self._highlight)
            p.setPen(pg.mkPen(style.HIGHLIGHT, width=2.5, cosmetic=True))
            p.drawPath(self._highlight)


class _LevelSlider(QtWidgets.QSlider):
    """The workspace's level slider: with the focus it keeps its keys (PgUp/PgDown step the
    document's level everywhere else in the window)."""

    _KEYS = {QtCore.Qt.Key.Key_PageUp, QtCore.Qt.Key.Key_PageDown, QtCore.Qt.Key.Key_Home, QtCore.Qt.Key.Key_End,
             QtCore.Qt.Key.Key_Left, QtCore.Qt.Key.Key_Right, QtCore.Qt.Key.Key_Up, QtCore.Qt.Key.Key_Down}

    def event(self, ev: QtCore.QEvent) -> bool:
        if ev.type() == QtCore.QEvent.Type.ShortcutOverride and ev.key() in self._KEYS:
            ev.accept()
            return True
        return super().event(ev)


# ================================================================================ the view
class MeshWorkspace(QtWidgets.QWidget):
    """The workspace of one mesh file (``doc`` is the window's document).

    Signals: ``meshOpened(path)`` when a mesh has been read and analysed, ``failed(text)`` when
    reading or analysing refused it (the workspace then still shows what it showed before).
    """

    meshOpened = QtCore.Signal(str)
    failed = QtCore.Signal(str)

    def __init__(self, doc, parent: QtWidgets.QWidget | None = None):
        super().__init__(parent)
        self.doc = doc
        self.mesh = None
        self.report = None
        self.series: dict | None = None
        self.stats: LevelStats | None = None
        self.refined = None  # the drawn refined mesh (level > 0 within the budget)
        self.drawn_level = 0
        self.selected: int | None = None  # element index (0 … n-1) in the mesh's arrays
        self.value_range: tuple[float, float] | None = None
        self.categories: list[str] = []
        self._job: BackgroundJob | None = None
        self._job_kind = ""
        self._pending_level: int | None = None
        self._build()
        self.doc.changed.connect(self._on_document)
        self._show_placeholder()

    # ---------------------------------------------------------------- construction
    def _build(self) -> None:
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.setSpacing(3)
        self.caption = Caption(2, max_lines=4)
        self.caption.setObjectName("workspaceCaption")
        lay.addWidget(self.caption)

        row = QtWidgets.QHBoxLayout()
        row.addWidget(QtWidgets.QLabel("Colour:"))
        self.colour_box = QtWidgets.QComboBox()
        self.colour_box.setObjectName("workspaceColourBy")
        for key, text, _ in MODES:
            self.colour_box.addItem(text, key)
        self.colour_box.setToolTip("What colours each element")
        self.colour_box.currentIndexChanged.connect(lambda _i: self._recolour())
        row.addWidget(self.colour_box, 1)
        row.addWidget(QtWidgets.QLabel("Level:"))
        self.level_slider = _LevelSlider(QtCore.Qt.Orientation.Horizontal)
        self.level_slider.setObjectName("workspaceLevelSlider")
        self.level_slider.setRange(0, MAX_MESH_LEVEL)
        self.level_slider.setPageStep(1)
        self.level_slider.setToolTip(f"Refinement level 0 … {MAX_MESH_LEVEL}: drawn while the refined mesh has at "
                                     f"most {grouped(FACE_BUDGET)} faces, statistics at every level")
        row.addWidget(self.level_slider, 2)
        self.level_box = QtWidgets.QSpinBox()
        self.level_box.setObjectName("workspaceLevel")
        self.level_box.setRange(0, MAX_MESH_LEVEL)
        self.level_box.setKeyboardTracking(False)
        row.addWidget(self.level_box)
        self.level_slider.valueChanged.connect(self.level_box.setValue)
        self.level_box.valueChanged.connect(self.level_slider.setValue)
        self.level_box.valueChanged.connect(self._level_requested)
        lay.addLayout(row)

        prow = QtWidgets.QHBoxLayout()
        self.progress = QtWidgets.QProgressBar()
        self.progress.setObjectName("workspaceProgress")
        self.progress.setTextVisible(True)
        self.progress.setMaximumHeight(16)
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.setObjectName("workspaceCancel")
        self.cancel_button.clicked.connect(self.cancel)
        prow.addWidget(self.progress, 1)
        prow.addWidget(self.cancel_button)
        self.progress_row = QtWidgets.QWidget()
        self.progress_row.setLayout(prow)
        prow.setContentsMargins(0, 0, 0, 0)
        self.progress_row.setVisible(False)
        lay.addWidget(self.progress_row)

        # the mesh on top (true aspect, its colour bar or legend), the statistics below it
        self.split = QtWidgets.QSplitter(QtCore.Qt.Orientation.Vertical)
        self.split.setChildrenCollapsible(False)
        self.plot, self.pi, self.vb = plain_plot(cache=False)
        self.pi.setAspectLocked(True)
        self.plot.setObjectName("workspacePlot")
        self.plot.setMinimumSize(160, 70)
        self.faces = FacesItem()
        self.vb.addItem(self.faces)
        self.colorbar = pg.ColorBarItem(values=(0, 1), colorMap=_CMAP, interactive=False, colorMapMenu=False, width=14)
        self.pi.layout.addItem(self.colorbar, 2, 5)
        self.pi.layout.setColumnFixedWidth(4, 5)
        self.legend = pg.LegendItem(offset=(8, 8), brush=pg.mkBrush(255, 255, 255, 225), pen=pg.mkPen("#888"),
                                    labelTextColor="k", labelTextSize="8pt")
        self.legend.setParentItem(self.vb)
        self.legend.setVisible(False)
        self.placeholder = pg.TextItem(anchor=(0.5, 0.5), color="k")
        self.vb.addItem(self.placeholder)
        self.plot.scene().sigMouseClicked.connect(self._clicked)
        self.split.addWidget(self.plot)

        below = QtWidgets.QWidget()
        bl = QtWidgets.QVBoxLayout(below)
        bl.setContentsMargins(0, 0, 0, 0)
        bl.setSpacing(2)
        self.stats_caption = Caption(2, max_lines=4)
        self.stats_caption.setObjectName("workspaceStats")
        bl.addWidget(self.stats_caption)
        plots = QtWidgets.QHBoxLayout()
        plots.setSpacing(2)
        self.hist_plot, self.hist_pi, _ = plain_plot("smallest angle (°)", "share", cache=False)
        self.hist_plot.setObjectName("workspaceHistogram")
        self.hist_plot.setMinimumSize(120, 95)
        self.bars0 = pg.BarGraphItem(x=[], height=[], width=1, brush=pg.mkBrush(_LEVEL0), pen=pg.mkPen("#888"))
        self.barsm = pg.BarGraphItem(x=[], height=[], width=1, brush=pg.mkBrush(_LEVELM), pen=None)
        self.limit_curve = pg.PlotDataItem([], [], pen=pg.mkPen(_LIMIT, width=2), symbol="o", symbolSize=5,
                                           symbolBrush=_LIMIT, symbolPen=None)
        for it in (self.bars0, self.barsm, self.limit_curve):
            self.hist_pi.addItem(it)
        plots.addWidget(self.hist_plot, 1)
        self.series_plot, self.series_pi, _ = plain_plot("level", "angle (°)", cache=False)
        self.series_plot.setObjectName("workspaceSeries")
        self.series_plot.setMinimumSize(120, 95)
        self.worst_curve = self.series_pi.plot([], [], pen=pg.mkPen(_LIMIT, width=2))
        self.mean_curve = self.series_pi.plot([], [], pen=pg.mkPen(_LEVELM, width=2))
        self.level_line = pg.InfiniteLine(0, angle=90, pen=pg.mkPen("#555", style=QtCore.Qt.PenStyle.DashLine))
        self.series_pi.addItem(self.level_line)
        plots.addWidget(self.series_plot, 1)
        bl.addLayout(plots, 1)
        self.split.addWidget(below)
        self.split.setStretchFactor(0, 1)
        self.split.setStretchFactor(1, 1)
        lay.addWidget(self.split, 1)
        self._set_enabled(False)

    def _set_enabled(self, on: bool) -> None:
        for w in (self.colour_box, self.level_slider, self.level_box):
            w.setEnabled(on)

    def _show_placeholder(self) -> None:
        self.placeholder.setText("No mesh open: File > Open mesh… (Ctrl+Shift+O),\n"
                                 "drop a mesh file on the window, or Help > Open sample mesh")
        self.placeholder.setPos(0, 0)
        self.vb.setRange(xRange=(-1, 1), yRange=(-1, 1))
        self.colorbar.setVisible(False)
        self.caption.setText("<b>Mesh workspace</b>: no mesh open.")
        self.stats_caption.setText("")

    # ---------------------------------------------------------------- reading
    @property
    def path(self) -> str | None:
        return None if self.mesh is None else self.mesh.path

    @property
    def busy(self) -> bool:
        return self._job is not None

    def open_path(self, path, skip_degenerate: bool = False) -> None:
        """Read, check and analyse ``path`` in the worker; ``meshOpened`` or ``failed`` follows."""
        path = os.fspath(path)
        levels = SERIES_LEVELS

        def work(progress, cancel):
            progress(0.05)
            mesh = read_mesh(path, skip_degenerate=skip_degenerate)
            if cancel():
                return None
            progress(0.3)
            report = analyze_mesh(mesh, 0)
            if cancel():
                return None
            progress(0.8)
            series = level_series(mesh, report, levels)
            progress(1.0)
            return Opened(mesh, report, series)

        self._start("open", f"Reading and analysing {os.path.basename(path)}…", work)

    def cancel(self) -> None:
        """Cancel the running job: what is shown stays as it was."""
        if self._job is not None:
            self._job.detach()
            self._job = None
            self._pending_level = None
            self.progress_row.setVisible(False)
            self._caption()

    def _start(self, kind: str, text: str, work) -> None:
        if self._job is not None:
            self._job.detach()
        job = BackgroundJob(work)
        self._job, self._job_kind = job, kind
        job.attach(self, progressed=self._progressed, succeeded=lambda r, j=job: self._done(j, r),
                   cancelled=lambda j=job: self._ended(j), failed=lambda t, j=job: self._failed(j, t))
        self.progress.setFormat(text + " %p%")
        self.progress.setValue(0)
        self.progress_row.setVisible(True)
        job.start()

    def _progressed(self, f: float) -> None:
        self.progress.setValue(int(round(100 * f)))

    def _ended(self, job) -> None:
        if job is self._job:
            self._job = None
            self.progress_row.setVisible(False)
            if self._pending_level is not None:
                m, self._pending_level = self._pending_level, None
                self._start_level(m)

    def _failed(self, job, text: str) -> None:
        if job is not self._job:
            return
        kind = self._job_kind
        self._ended(job)
        if kind == "open":
            self.failed.emit(text)
        else:
            self.stats_caption.setText(f"Level {self.level_box.value()}: {text}")

    def _done(self, job, result) -> None:
        if job is not self._job:
            return
        kind = self._job_kind
        self._job = None
        self.progress_row.setVisible(False)
        if result is None:
            return
        if kind == "open":
            self._opened(result)
        else:
            self._level_done(*result)
        if self._pending_level is not None and self._job is None:
            m, self._pending_level = self._pending_level, None
            self._start_level(m)

    def _opened(self, r: Opened) -> None:
        self.mesh, self.report, self.series = r.mesh, r.report, r.series
        self.refined, self.drawn_level, self.selected = None, 0, None
        self.placeholder.setText("")
        self.stats = level_stats(self.mesh, self.report, 0)
        self._set_enabled(True)
        self.level_box.blockSignals(True)
        self.level_slider.blockSignals(True)
        self.level_box.setValue(0)
        self.level_slider.setValue(0)
        self.level_box.blockSignals(False)
        self.level_slider.blockSignals(False)
        self.faces.set_highlight(None)
        self._recolour(fit=True)
        self._draw_stats()
        self._draw_series()
        self.meshOpened.emit(self.mesh.path or "")

    # ---------------------------------------------------------------- levels
    def set_level(self, m: int) -> None:
        self.level_box.setValue(int(m))

    def _level_requested(self, m: int) -> None:
        if self.mesh is None:
            return
        if self._job is not None:
            if self._job_kind == "open":
                return
            self._pending_level = m  # the latest wins; a job in flight is not interrupted mid-refine
            return
        self._start_level(m)

    def drawable(self, m: int) -> bool:
        return self.mesh is not None and self.mesh.n_elements * 4**m <= FACE_BUDGET and can_refine()

    def _start_level(self, m: int) -> None:
        mesh, report = self.mesh, self.report
        draw = m > 0 and self.drawable(m)

        def work(progress, cancel):
            progress(0.1)
            stats = level_stats(mesh, report, m)
            if cancel():
                return None
            progress(0.4)
            refined = _refine(mesh, m, report) if draw else None
            progress(1.0)
            return m, stats, refined

        self._start("level", f"Level {m}…", work)

    def _level_done(self, m: int, stats: LevelStats, refined) -> None:
        self.stats = stats
        self.refined = refined
        self.drawn_level = m if refined is not None else 0
        self._recolour()
        self._draw_stats()
        self.level_line.setValue(m)

    # ---------------------------------------------------------------- colours
    @property
    def mode(self) -> str:
        return self.colour_box.currentData()

    def set_mode(self, key: str) -> None:
        self.colour_box.setCurrentIndex(_MODE_KEYS.index(key))

    def _recolour(self, fit: bool = False) -> None:
        if self.mesh is None:
            return
        mode = self.mode
        values = element_values(self.report, mode)
        if mode == "ending_case":
            codes = sorted({v for v in values.tolist()}, key=str)
            self.categories = [ending_case_name(c) for c in codes]
            index = {c: i for i, c in enumerate(codes)}
            ebins = np.array([index[v] for v in values.tolist()], dtype=np.int64)
            colours = [_CATEGORY_COLOURS[i % len(_CATEGORY_COLOURS)] for i in range(len(codes))]
            self.value_range = None
        else:
            v = values.astype(np.float64)
            lo, hi = float(v.min()), float(v.max())
            self.value_range = (lo, hi)
            self.categories = []
            if mode == "K":
                span = max(hi - lo, 1.0)
                ebins = np.rint((v - lo) / span * (N_BINS - 1)).astype(np.int64)
            else:
                span = hi - lo if hi > lo else 1.0
                ebins = np.clip(((v - lo) / span * N_BINS).astype(np.int64), 0, N_BINS - 1)
            lut = _CMAP.getLookupTable(0.0, 1.0, nPts=N_BINS)
            colours = [QtGui.QColor(int(r), int(g), int(b)) for r, g, b in lut[:, :3]]
        pts = self.mesh.points
        if self.refined is not None:
            faces = np.asarray(self.refined.triangles)
            fpts = np.asarray(self.refined.points)
            fbins = ebins[np.asarray(self.refined.element)]
        else:
            faces, fpts, fbins = self.mesh.triangles, pts, ebins
        outlines = (pts, self.mesh.triangles) if self.mesh.n_elements <= OUTLINE_MAX else None
        self.faces.set_faces(fpts, faces, fbins, colours, outlines)
        self._draw_key(mode, colours)
        if fit:
            self._fit()
        self._caption()

    def _draw_key(self, mode: str, colours) -> None:
        self.legend.clear()
        if self.value_range is None:
            self.colorbar.setVisible(False)
            for c, name in zip(colours, self.categories):
                self.legend.addItem(pg.BarGraphItem(x=[0], height=[0], width=1, brush=pg.mkBrush(c)), name)
            self.legend.setVisible(True)
        else:
            lo, hi = self.value_range
            if hi <= lo:
                hi = lo + (1.0 if mode == "K" else 1e-9)
            self.colorbar.setLevels((lo, hi))
            self.colorbar.axis.setLabel(_BAR_LABELS[mode])
            self.colorbar.setVisible(True)
            self.legend.setVisible(False)

    def _fit(self) -> None:
        pts = self.mesh.points
        lo, hi = pts.min(0), pts.max(0)
        pad = 0.02 * float(max(hi - lo))
        self.vb.setRange(xRange=(lo[0] - pad, hi[0] + pad), yRange=(lo[1] - pad, hi[1] + pad), padding=0)

    # ---------------------------------------------------------------- captions and plots
    def _caption(self) -> None:
        if self.mesh is None:
            return
        n = self.mesh.n_elements
        name = os.path.basename(self.mesh.path or "mesh")
        m = self.level_box.value()
        what = dict((k, t) for k, _, t in MODES)[self.mode]
        if self.refined is not None:
            drawn = (f"level {m} drawn: {grouped(len(self.refined.triangles))} faces, each coloured by its "
                     f"level-0 element")
        elif m > 0:
            why = (f"more than {grouped(FACE_BUDGET)} faces" if n * 4**m > FACE_BUDGET or not can_refine()
                   else "being refined")
            drawn = f"level {m} is shown as statistics only ({why}): the level-0 mesh is drawn"
        else:
            drawn = "level 0"
        sel = ""
        if self.selected is not None:
            eid = int(self.mesh.element_ids[self.selected])
            sel = f" · element {grouped(eid)} selected" + (" (the document's triangle)" if self.selection_is_document()
                                                           else "")
        skipped = f", {grouped(len(self.mesh.skipped))} degenerate skipped" if self.mesh.skipped else ""
        self.caption.setText(f"<b>{name}</b>: {grouped(n)} elements{skipped} · {drawn} · colour: {what}{sel}")

    def selection_is_document(self) -> bool:
        if self.selected is None:
            return False
        mine = tuple(self.report.shapes[int(self.report.element_shape[self.selected])])
        return tuple(sorted(self.doc.triangle.edge_squares, reverse=True)) == mine

    def _draw_stats(self) -> None:
        st = self.stats
        if st is None:
            return
        h = st.histogram
        edges = np.asarray(h["edges_deg"], dtype=np.float64)
        centres = (edges[:-1] + edges[1:]) / 2
        w = np.diff(edges)
        n = self.report.n_elements
        f0 = np.array([c / n for c in h["level_0"]], dtype=np.float64)
        total = st.triangles
        fm = np.array([c / total for c in h["level_m"]], dtype=np.float64)
        fl = np.asarray(h["limit_fraction"], dtype=np.float64)
        self.bars0.setOpts(x=centres - w * 0.2, height=f0, width=w * 0.38)
        self.barsm.setOpts(x=centres + w * 0.2, height=fm, width=w * 0.38)
        self.limit_curve.setData(centres, fl)
        self.hist_pi.setTitle(f"<span style='color:#888'>■</span> level 0 &nbsp;<span style='color:{_LEVELM}'>■"
                              f"</span> level {st.level} &nbsp;<span style='color:{_LIMIT}'>●</span> limit",
                              size="8pt", color="k")
        self.hist_pi.setXRange(float(edges[0]), float(edges[-1]), padding=0.02)
        self.hist_pi.setYRange(0, max(float(f0.max()), float(fm.max()), float(fl.max()), 1e-9) * 1.08, padding=0)
        a = st.smallest_angle_deg
        tri = (f"{grouped(total)}" if total < 10**15 else f"{grouped(n)} × 4^{st.level}")
        below = ""
        if st.fraction_below:
            fb = st.fraction_below
            below = (f"<br>below {st.threshold_deg:g}°: level 0 {float(fb['level_0']):.2%}, level {st.level} "
                     f"{float(fb['level_m']):.2%}, limit {float(fb['limit']):.2%}")
        self.stats_caption.setText(
            f"<b>Level {st.level}</b> (exact): {tri} triangles · worst smallest angle {a['level_m']:.3f}° "
            f"(level 0: {a['level_0']:.3f}°, limit: {a['limit']:.3f}°){below}")

    def _draw_series(self) -> None:
        s = self.series
        if s is None:
            self.worst_curve.setData([], [])
            self.mean_curve.setData([], [])
            self.series_pi.setTitle("worst and mean smallest angle: not available", size="8pt", color="k")
            return
        self.series_pi.setTitle(f"<span style='color:{_LIMIT}'>━</span> worst &nbsp;<span style='color:{_LEVELM}'>"
                                f"━</span> mean smallest angle", size="8pt", color="k")
        lv = np.asarray(s["levels"], dtype=np.float64)
        keep = lv <= 40  # the levels beyond are the limit, within the plot's width
        self.worst_curve.setData(lv[keep], np.asarray(s["worst"])[keep])
        if "mean" in s:
            self.mean_curve.setData(lv[keep], np.asarray(s["mean"])[keep])

    # ---------------------------------------------------------------- picking
    def element_at(self, x: float, y: float) -> int | None:
        """The element (index into the mesh's arrays) whose closed triangle holds ``(x, y)``."""
        if self.mesh is None:
            return None
        p = self.mesh.points
        t = self.mesh.triangles
        a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]

        def side(u, v):
            return (v[:, 0] - u[:, 0]) * (y - u[:, 1]) - (v[:, 1] - u[:, 1]) * (x - u[:, 0])

        s1, s2, s3 = side(a, b), side(b, c), side(c, a)
        inside = ((s1 >= 0) & (s2 >= 0) & (s3 >= 0)) | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))
        hits = np.flatnonzero(inside)
        return int(hits[0]) if hits.size else None

    def _clicked(self, ev) -> None:
        if self.mesh is None or ev.button() != QtCore.Qt.MouseButton.LeftButton:
            return
        if not self.vb.sceneBoundingRect().contains(ev.scenePos()):
            return
        pt = self.vb.mapSceneToView(ev.scenePos())
        e = self.element_at(pt.x(), pt.y())
        if e is not None:
            ev.accept()
            self.select_element(e)

    def select_element(self, e: int) -> None:
        """Element ``e`` (index into the mesh's arrays) becomes the document's triangle."""
        verts = self.mesh.points[self.mesh.triangles[e]]
        self.selected = int(e)
        self.faces.set_highlight(verts)
        eid = int(self.mesh.element_ids[e])
        tri = Triangle.from_vertices([(float(x), float(y)) for x, y in verts], name=f"element {grouped(eid)}")
        self.doc.set_triangle(tri, f"Mesh element {grouped(eid)}")
        self._caption()

    def _on_document(self, _a) -> None:
        if self.selected is not None:
            self._caption()

    def shutdown(self) -> None:
        if self._job is not None:
            self._job.detach()
            self._job = None
