"""Graphics helpers shared by the views: reused items and a framing rule for live drags.

A live drag re-draws every view up to 60 times a second; creating and destroying pyqtgraph
items on each frame costs more than drawing them, so views keep pools and change only what
changed.
"""

from __future__ import annotations

import math
import sys
import weakref
from typing import Callable

import numpy as np
import pyqtgraph as pg
from pyqtgraph import functions as fn
from PySide6 import QtCore, QtGui, QtWidgets

from . import style
from .export import clip_segment


#: the widest range handed to pyqtgraph: it computes widths, paddings and pixel sizes of a range,
#: and those must stay finite (a triangle at 1e308 would give inf and "Cannot set range")
MAX_RANGE = 1e300


def round_step(x: float) -> int:
    """The least of 1, 2, 5, 10, 20, 50, … at least ``x`` (1 for ``x`` ≤ 1 or NaN; at most 10¹⁸, so
    an infinite ``x`` ends too): a step of ticks or labels to thin to."""
    if not x > 1:
        return 1
    x = min(x, 1e18)
    k = 1
    while True:
        for m in (1, 2, 5):
            if k * m >= x:
                return k * m
        k *= 10


def safe_range(lo: float, hi: float, pad: float) -> tuple[float, float]:
    """``(lo - pad, hi + pad)`` as a range pyqtgraph can hold: finite, non-empty, at most
    :data:`MAX_RANGE` wide (a triangle wider than that is shown around its centre)."""
    lo, hi, pad = float(lo), float(hi), float(pad)
    centre = lo / 2 + hi / 2
    half = min((hi / 2 - lo / 2) + pad, MAX_RANGE / 2)
    if not math.isfinite(centre):
        centre = 0.0
    # a range narrower than the floats near its centre can resolve is empty to pyqtgraph
    half = max(half, abs(centre) * 1e-12, 1e-300)
    centre = max(-1e307, min(1e307, centre))
    return centre - half, centre + half


class ClassBrushes:
    """``brushes[j]``: the brush of class ``j``, one brush object per colour, not per class.

    pyqtgraph's scatter keys its symbol atlas by brush object, and a needle's 20 000 classes
    share ~260 colours: a brush per class made a drag's changing sample render and re-pack dozens
    of new symbols a frame.
    """

    def __init__(self):
        self._brushes: list = []
        self._by_colour: dict = {}

    def __getitem__(self, j: int):
        brushes = self._brushes
        for i in range(len(brushes), j + 1):
            col = style.class_color(i)
            b = self._by_colour.get(col.rgba())
            if b is None:
                b = self._by_colour[col.rgba()] = pg.mkBrush(col)
            brushes.append(b)
        return brushes[j]


class DoubleClickFits:
    """A ``pg.ViewBox`` mixin: a double-click on the background calls ``self._editor.fit()``."""

    def mouseClickEvent(self, ev):  # noqa: N802 - pyqtgraph's name
        if ev.double() and ev.button() == QtCore.Qt.MouseButton.LeftButton:
            ev.accept()
            self._editor.fit()
            return
        super().mouseClickEvent(ev)


def equal_aspect_plot(x_label: str | None = None, y_label: str | None = None, *,
                      widget: pg.PlotWidget | None = None, axes: bool = True,
                      cache: bool = True) -> tuple[pg.PlotWidget, pg.PlotItem, pg.ViewBox]:
    """The plot the views of shapes draw on: :func:`plain_plot` with equal aspect."""
    plot, pi, vb = plain_plot(x_label, y_label, widget=widget, axes=axes, cache=cache)
    pi.setAspectLocked(True)
    lock_axis_widths(pi)
    return plot, pi, vb


def lock_axis_widths(pi: pg.PlotItem) -> None:
    """Axis text space that grows but never shrinks by itself.  With the aspect locked, a narrower
    left axis widens the view, which changes the range, which changes the tick labels back to
    wider ones: the window relaid and repainted such a plot ~30 times a second while idle (the
    vertex editor squeezed by the mesh workspace at 1280x800)."""
    for name in ("left", "bottom"):
        pi.getAxis(name).setStyle(autoReduceTextSpace=False)


class QuietAxis(pg.AxisItem):
    """``pg.AxisItem`` that sets its label's rich text only when that text changes.

    pyqtgraph lays the label's HTML out anew on every change of the axis' range, pens or label
    (six times while an axis is made, twice per change of its view's range), the same text each
    time but for a new SI prefix or label: ~0.15 M instructions a time, ~150 times in the start
    of the window.  The text, the size and the repaint are as pyqtgraph's.
    """

    def _updateLabel(self):  # noqa: N802 - pyqtgraph's name
        html = self.labelString()
        if self.__dict__.get("_fourtle_label") != html:
            self.label.setHtml(html)
            self._fourtle_label = html
        self._adjustSize()
        self.picture = None
        self.update()


class FastAxis(QuietAxis):
    """``pg.AxisItem`` whose bounding rectangle is kept while its geometry and its view's stay.

    pyqtgraph maps both rectangles anew on every call, and the scene asks each axis (its grid
    covers the view) about six times a frame of a drag.
    """

    def boundingRect(self):  # noqa: N802 - Qt's name
        lv = self.linkedView()
        key = (self.geometry(), None if lv is None else lv.geometry(), self.grid,
               self.style["tickLength"], self.style["hideOverlappingLabels"])
        c = self.__dict__.get("_fourtle_rect")
        if c is not None and c[0] == key:
            return c[1]
        rect = super().boundingRect()
        self._fourtle_rect = (key, rect)
        return rect


def fast_axis_items() -> dict:
    """``axisItems`` for a new :func:`plot_widget`: :class:`FastAxis` on the left and bottom."""
    return {"left": FastAxis("left"), "bottom": FastAxis("bottom")}


class LightPlotItem(pg.PlotItem):
    """``pg.PlotItem`` whose options menu ("Plot Options": transforms, downsampling, average, alpha,
    grid, points) is built when first used, and whose hidden top and right axes are
    :class:`QuietAxis`.

    pyqtgraph builds that menu, a form of ~50 widgets, for every plot (~7 M instructions, a third
    of a plot); fourtle's plots never show it (:func:`plain_plot`), and only a few of its settings
    are asked for (``setLogMode``, a ``PlotDataItem`` added through the plot): those build it then,
    as anything reading ``ctrl``, ``ctrlMenu`` or ``stateGroup`` does.  ``showGrid`` sets the axes'
    grids as pyqtgraph's does without it, and the menu, once built, says the same grid.

    ``__init__`` is pyqtgraph 0.14's ``PlotItem.__init__`` without the menu (:data:`LIGHT_PLOT_ITEM`:
    another pyqtgraph gets its own ``PlotItem``); tests/gui/test_startup_plots.py holds the two to
    the same state.
    """

    def __init__(self, parent=None, name=None, labels=None, title=None, viewBox=None, axisItems=None,
                 enableMenu=True, **kwargs):
        pg.GraphicsWidget.__init__(self, parent)
        self._light_menu = None  # (ctrl, ctrlMenu, stateGroup) once built
        self._light_grid = (False, False, 128)  # the menu's grid checks and alpha slider, until it is built
        P = QtWidgets.QSizePolicy.Policy
        self.setSizePolicy(P.Expanding, P.Expanding)
        self.autoBtn = pg.ButtonItem(pg.icons.getGraphPixmap("auto"), 14, self)
        self.autoBtn.mode = "auto"
        self.autoBtn.clicked.connect(self.autoBtnClicked)
        self.buttonsHidden = False
        self.mouseHovering = False
        self.layout = QtWidgets.QGraphicsGridLayout()
        self.layout.setContentsMargins(1, 1, 1, 1)
        self.setLayout(self.layout)
        self.layout.setHorizontalSpacing(0)
        self.layout.setVerticalSpacing(0)
        if viewBox is None:
            viewBox = pg.ViewBox(parent=self, enableMenu=enableMenu)
        self.vb = viewBox
        self.vb.sigStateChanged.connect(self.viewStateChanged)
        self.setMenuEnabled(enableMenu, None)
        if name is not None:
            self.vb.register(name)
        self.vb.sigRangeChanged.connect(self.sigRangeChanged)
        self.vb.sigXRangeChanged.connect(self.sigXRangeChanged)
        self.vb.sigYRangeChanged.connect(self.sigYRangeChanged)
        self.vb.sigRangeChangedManually.connect(self.sigRangeChangedManually)
        self.layout.addItem(self.vb, 2, 1)
        self.alpha = 1.0
        self.autoAlpha = True
        self.spectrumMode = False
        self.legend = None
        self.axes = {}
        given = dict(axisItems or {})
        # (no parent: the layout takes them in pyqtgraph's order, top, bottom, left, right)
        quiet = {k: QuietAxis(k) for k in ("top", "right") if k not in given}
        self.setAxisItems({**given, **quiet})
        for k in quiet:  # pyqtgraph shows the axes it is given: hidden, as its own top and right are
            self.showAxis(k, False)
        self.titleLabel = pg.LabelItem("", size="11pt", parent=self)
        self.layout.addItem(self.titleLabel, 0, 1)
        self.setTitle(None)
        for i in range(4):
            self.layout.setRowPreferredHeight(i, 0)
            self.layout.setRowMinimumHeight(i, 0)
            self.layout.setRowSpacing(i, 0)
            self.layout.setRowStretchFactor(i, 1)
        for i in range(3):
            self.layout.setColumnPreferredWidth(i, 0)
            self.layout.setColumnMinimumWidth(i, 0)
            self.layout.setColumnSpacing(i, 0)
            self.layout.setColumnStretchFactor(i, 1)
        self.layout.setRowStretchFactor(2, 100)
        self.layout.setColumnStretchFactor(1, 100)
        self.items = []
        self.curves = []
        self.itemMeta = weakref.WeakKeyDictionary()
        self.dataItems = []
        self.paramList = {}
        self.avgCurves = {}
        self.avgPen = pg.mkPen((0, 200, 0))
        self.avgShadowPen = pg.mkPen((0, 0, 0), width=4)
        self.fileDialog = None
        if labels is None:
            labels = {}
        for label in list(self.axes.keys()):
            if label in kwargs:
                labels[label] = kwargs[label]
                del kwargs[label]
        for k in labels:
            if isinstance(labels[k], str):
                labels[k] = (labels[k],)
            self.setLabel(k, *labels[k])
        if title is not None:
            self.setTitle(title)
        if kwargs:
            self.plot(**kwargs)

    def _menu(self) -> tuple:
        """``(ctrl, ctrlMenu, stateGroup)``: built now, as pyqtgraph's ``PlotItem.__init__`` builds them."""
        if self._light_menu is not None:
            return self._light_menu
        mod = sys.modules[pg.PlotItem.__module__]
        translate = QtCore.QCoreApplication.translate
        w = QtWidgets.QWidget()
        c = mod.ui_template.Ui_Form()
        c.setupUi(w)
        x, y, alpha = self._light_grid  # what showGrid set before the menu was there
        c.xGridCheck.setChecked(x)
        c.yGridCheck.setChecked(y)
        c.gridAlphaSlider.setValue(alpha)
        menuItems = [
            (translate("PlotItem", "Transforms"), c.transformGroup),
            (translate("PlotItem", "Downsample"), c.decimateGroup),
            (translate("PlotItem", "Average"), c.averageGroup),
            (translate("PlotItem", "Alpha"), c.alphaGroup),
            (translate("PlotItem", "Grid"), c.gridGroup),
            (translate("PlotItem", "Points"), c.pointsGroup),
        ]
        menu = QtWidgets.QMenu(translate("PlotItem", "Plot Options"))
        for name, grp in menuItems:
            sm = menu.addMenu(name)
            act = QtWidgets.QWidgetAction(self)
            act.setDefaultWidget(grp)
            sm.addAction(act)
        group = mod.WidgetGroup()
        for _name, grp in menuItems:
            group.autoAdd(grp)
        self._light_menu = (c, menu, group)
        c.alphaGroup.toggled.connect(self.updateAlpha)
        c.alphaSlider.valueChanged.connect(self.updateAlpha)
        c.autoAlphaCheck.toggled.connect(self.updateAlpha)
        c.xGridCheck.toggled.connect(self.updateGrid)
        c.yGridCheck.toggled.connect(self.updateGrid)
        c.gridAlphaSlider.valueChanged.connect(self.updateGrid)
        c.fftCheck.toggled.connect(self.updateSpectrumMode)
        c.subtractMeanCheck.toggled.connect(self.updateSubtractMeanMode)
        c.logXCheck.toggled.connect(self.updateLogMode)
        c.logYCheck.toggled.connect(self.updateLogMode)
        c.derivativeCheck.toggled.connect(self.updateDerivativeMode)
        c.phasemapCheck.toggled.connect(self.updatePhasemapMode)
        c.downsampleSpin.valueChanged.connect(self.updateDownsampling)
        c.downsampleCheck.toggled.connect(self.updateDownsampling)
        c.autoDownsampleCheck.toggled.connect(self.updateDownsampling)
        c.subsampleRadio.toggled.connect(self.updateDownsampling)
        c.meanRadio.toggled.connect(self.updateDownsampling)
        c.clipToViewCheck.toggled.connect(self.updateDownsampling)
        c.avgParamList.itemClicked.connect(self.avgParamListClicked)
        c.averageGroup.toggled.connect(self.avgToggled)
        c.maxTracesCheck.toggled.connect(self._handle_max_traces_toggle)
        c.forgetTracesCheck.toggled.connect(self.updateDecimation)
        c.maxTracesSpin.valueChanged.connect(self.updateDecimation)
        return self._light_menu

    def close(self):
        if self._light_menu is None:  # never built: not built to be closed
            self._light_menu = (None, _ClosedMenu(), None)
        super().close()

    def menu_built(self) -> bool:
        """Whether the options menu has been built (by a use of it)."""
        return self._light_menu is not None

    ctrl = property(lambda self: self._menu()[0])
    stateGroup = property(lambda self: self._menu()[2])

    @property
    def ctrlMenu(self):  # noqa: N802 - pyqtgraph's name
        return self._menu()[1]

    @ctrlMenu.setter
    def ctrlMenu(self, menu):  # noqa: N802 - close() drops it
        c, _menu, group = self._menu()
        self._light_menu = (c, menu, group)

    def showGrid(self, x=None, y=None, alpha=None):  # noqa: N802 - pyqtgraph's name
        """pyqtgraph's ``showGrid``; without the menu, the grid its checks and slider would give, set
        as they set it: once for each of them that changes, in their order."""
        if self._light_menu is not None:
            return super().showGrid(x, y, alpha)
        if x is None and y is None and alpha is None:
            raise ValueError("Must specify at least one of x, y, or alpha.")
        gx, gy, ga = self._light_grid
        if x is not None and bool(x) != gx:
            gx = bool(x)
            self._light_grid = (gx, gy, ga)
            self._apply_grid()
        if y is not None and bool(y) != gy:
            gy = bool(y)
            self._light_grid = (gx, gy, ga)
            self._apply_grid()
        if alpha is not None:  # the slider's value (0 … 255), as pyqtgraph sets it
            v = min(max(int(fn.clip_scalar(alpha, 0, 1) * 255), 0), 255)
            if v != ga:
                self._light_grid = (gx, gy, v)
                self._apply_grid()

    def updateGrid(self, *args):  # noqa: N802 - pyqtgraph's name
        if self._light_menu is not None:
            return super().updateGrid(*args)
        self._apply_grid()

    def _apply_grid(self) -> None:
        gx, gy, alpha = self._light_grid
        x = alpha if gx else False
        y = alpha if gy else False
        self.getAxis("top").setGrid(x)
        self.getAxis("bottom").setGrid(x)
        self.getAxis("left").setGrid(y)
        self.getAxis("right").setGrid(y)


class _ClosedMenu:
    """What ``PlotItem.close`` takes for the options menu of a :class:`LightPlotItem` that never built it."""

    def setParent(self, _parent):  # noqa: N802 - Qt's name
        pass


#: the pyqtgraph whose ``PlotItem.__init__`` :class:`LightPlotItem` repeats (another one: pyqtgraph's own)
LIGHT_PLOT_ITEM = pg.__version__ == "0.14.0"


def light_plot_item(**kwargs) -> dict:
    """``{"plotItem": LightPlotItem(**kwargs)}``: the arguments that give a ``pg.PlotWidget`` (subclass)
    a :class:`LightPlotItem` (with another pyqtgraph, ``kwargs`` for its own plot item)."""
    return {"plotItem": LightPlotItem(**kwargs)} if LIGHT_PLOT_ITEM else kwargs


def plot_widget(parent=None, background=None, **kwargs) -> pg.PlotWidget:
    """``pg.PlotWidget(parent, background, **kwargs)`` on a :class:`LightPlotItem` (``kwargs`` are the
    plot item's: ``viewBox``, ``axisItems``, ``enableMenu`` …), on the views' background by default."""
    if background is None:
        background = style.BACKGROUND
    return pg.PlotWidget(parent, background=background, **light_plot_item(**kwargs))


def plain_plot(x_label: str | None = None, y_label: str | None = None, *,
               widget: pg.PlotWidget | None = None, axes: bool = True,
               cache: bool = True) -> tuple[pg.PlotWidget, pg.PlotItem, pg.ViewBox]:
    """The plot every view draws on: no buttons or context menu, plain axis numbers.

    Parameters
    ----------
    x_label, y_label : the bottom and left axis labels, if any.
    widget : a ``PlotWidget`` (subclass) to set up instead of a new one on the views' background
        (made with ``axisItems=fast_axis_items()`` for axes that keep their bounding rectangles).
    axes : False hides the left and bottom axes (a picture without coordinates).
    cache : paint the axes from pixmaps (:func:`cache_axes`).

    Returns
    -------
    The widget, its ``PlotItem`` and its ``ViewBox``.
    """
    # no context menu: made without pyqtgraph's view-box menu, which it builds (16 ms a plot) to drop it
    plot = widget if widget is not None else plot_widget(axisItems=fast_axis_items(), enableMenu=False)
    # items move on every frame of a drag: a BSP index re-sorts them each time, and a plot holds
    # a few dozen items, which a linear walk finds as fast
    plot.scene().setItemIndexMethod(QtWidgets.QGraphicsScene.ItemIndexMethod.NoIndex)
    pi = plot.getPlotItem()
    pi.hideButtons()
    pi.setMenuEnabled(False)
    # the top and right axes are never shown: without an SI prefix to follow, a change of the view's
    # range does not set their (hidden) labels' rich text again (twice per range change and plot)
    for ax in ("top", "right"):
        pi.getAxis(ax).enableAutoSIPrefix(False)
    if not axes:
        pi.hideAxis("left")
        pi.hideAxis("bottom")
    else:
        if x_label is not None:
            pi.setLabel("bottom", x_label)
        if y_label is not None:
            pi.setLabel("left", y_label)
        for ax in ("left", "bottom"):
            pi.getAxis(ax).enableAutoSIPrefix(False)
        if cache:
            cache_axes(pi)
    return plot, pi, pi.getViewBox()


def move_points(item: pg.ScatterPlotItem, x, y) -> bool:
    """Move the spots of ``item`` to ``(x, y)`` in place; False (nothing done) if their number differs.

    ``setData`` rebuilds every spot (its style, its place in the symbol atlas) on each call, which
    during a drag costs more than drawing them; the spots' looks stay, only their places change.
    """
    d = item.data
    if len(d) != len(x) or len(d) == 0:
        return False
    d["x"] = x
    d["y"] = y
    item.prepareGeometryChange()
    item.informViewBoundsChanged()
    item.bounds = [None, None]
    item.invalidate()
    return True


def restyle_points(item: pg.ScatterPlotItem, x, y, brushes: list, data) -> bool:
    """Give the spots of ``item`` new places, brushes and data in place; False (nothing done) if
    their number differs.

    During a drag through shapes of changing K the sampled classes change from one frame to the
    next while their number stays: ``setData`` would rebuild every spot and look each one up in
    the symbol atlas again; here only the spots whose brush object changed are looked up.
    """
    d = item.data
    if len(d) != len(x) or len(d) == 0:
        return False
    old = d["brush"]
    changed = [i for i, b in enumerate(brushes) if b is not old[i]]
    d["data"] = data
    if changed:
        for i in changed:
            old[i] = brushes[i]
        d["sourceRect"][changed] = 0  # looked up again by updateSpots
        item.updateSpots(d)
    return move_points(item, x, y)


class Curve(QtWidgets.QGraphicsPathItem):
    """A polyline that Qt draws and bounds by itself: the part of ``pg.PlotCurveItem`` the views use.

    ``PlotCurveItem``'s ``paint`` and ``boundingRect`` are Python: the scene asks an item for its
    bounds a dozen times a frame (dirty regions, culling), and a changed curve recomputes them
    from its data and the view's pixel size (~40 µs a call; with :class:`Scatter`, 5 % of the
    instructions of a T1 drag frame, benchmarks/bench_gui_callgrind.py).  This item keeps its
    path and lets Qt do the rest.
    Its pen is cosmetic (``pg.mkPen``), so widths are in pixels as in pyqtgraph.

    ``setData(x, y, connect=...)``, ``getData()``, ``xData``/``yData`` and ``setPen(...)``
    (a ``QPen`` or ``pg.mkPen`` arguments) behave as ``PlotCurveItem``'s; ``connect`` is
    ``"all"``, ``"pairs"``, ``"finite"`` or a per-point array (``pg.arrayToQPath``); points
    that are not finite break the line.
    """

    def __init__(self, x=None, y=None, pen=None, connect="all"):
        super().__init__()
        self.setPen(pen if pen is not None else pg.mkPen("k"))
        self.xData = self.yData = np.zeros(0)
        if x is not None:
            self.setData(x, y, connect=connect)

    def setPen(self, *args, **kwargs) -> None:  # noqa: N802 - Qt's name
        pen = args[0] if len(args) == 1 and not kwargs and isinstance(args[0], QtGui.QPen) else pg.mkPen(*args, **kwargs)
        if pen != self.pen():  # an equal pen would still re-stroke the shape and repaint
            super().setPen(pen)

    def setData(self, x, y, connect="all") -> None:  # noqa: N802 - pyqtgraph's name
        x = np.asarray(x, np.float64).ravel()
        y = np.asarray(y, np.float64).ravel()
        self.xData, self.yData = x, y
        if not len(x):
            self.setPath(QtGui.QPainterPath())
            return
        if isinstance(connect, str) and connect == "all" and not (np.isfinite(x).all() and np.isfinite(y).all()):
            connect = "finite"
        self.setPath(pg.arrayToQPath(x, y, connect=connect))

    def getData(self):  # noqa: N802 - pyqtgraph's name
        return self.xData, self.yData


class Scatter(pg.ScatterPlotItem):
    """``pg.ScatterPlotItem`` whose bounding rectangle is kept until its spots or the view change.

    pyqtgraph recomputes it on every call (its data bounds and the view's pixel size: ~40 µs),
    and the scene calls it about ten times a frame.  pyqtgraph replaces ``self.bounds`` by a
    new list whenever the spots, their sizes or the view's transform change: that list is the key.
    """

    def boundingRect(self):  # noqa: N802 - Qt's name
        c = self.__dict__.get("_fourtle_rect")
        key = (self._maxSpotWidth, self._maxSpotPxWidth)
        if c is not None and c[0] is self.bounds and c[1] == key:
            return c[2]
        rect = super().boundingRect()
        self._fourtle_rect = (self.bounds, key, rect)
        return rect


class ItemPool:
    """Items of one kind in one view box, reused from one redraw to the next.

    Call :meth:`begin`, then :meth:`take` for each item the picture needs, then :meth:`end`,
    which hides the ones not taken this time.
    """

    def __init__(self, vb: pg.ViewBox, factory: Callable[[], object]):
        self._vb, self._factory = vb, factory
        self._items: list = []
        self._used = 0

    def begin(self) -> None:
        self._used = 0

    def take(self):
        if self._used < len(self._items):
            item = self._items[self._used]
        else:
            item = self._factory()
            self._vb.addItem(item)
            self._items.append(item)
        self._used += 1
        item.setVisible(True)
        return item

    def end(self) -> None:
        for item in self._items[self._used:]:
            item.setVisible(False)


def set_html(item: pg.TextItem, html: str) -> None:
    """``setHtml`` only when the text changes (re-laying out rich text is the slow part)."""
    if getattr(item, "_fourtle_html", None) != html:
        item.setHtml(html)
        item._fourtle_html = html


def escape_html(text: str) -> str:
    """``html.escape(text)``: ``&``, ``<``, ``>``, ``"`` and ``'`` as entities, the same text, without
    importing :mod:`html` (and its table of entities) at start (issue 20 item 8)."""
    return (text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;").replace("'", "&#x27;"))


def set_text(widget, text: str) -> None:
    """``setText`` on a label or table item only when the text changes."""
    if widget.text() != text:
        widget.setText(text)


#: How much larger than the picture a view is framed when a drag moves the picture out of it
#: (the picture then still fills 1 / LIVE_ROOM of it, more than the half ``frame`` keeps)
LIVE_ROOM = 1.25


def frame(vb: pg.ViewBox, x0: float, x1: float, y0: float, y1: float, live: bool) -> None:
    """Show ``[x0, x1] × [y0, y1]`` in ``vb``.

    During a drag (``live``) the view stays still while the picture fits and fills at least half
    of it: a view that re-zooms on every frame is hard to watch and re-lays out its axes.
    """
    if live:
        (vx0, vx1), (vy0, vy1) = vb.viewRange()
        inside = vx0 <= x0 and x1 <= vx1 and vy0 <= y0 and y1 <= vy1
        big = max((x1 - x0) / max(vx1 - vx0, 1e-300), (y1 - y0) / max(vy1 - vy0, 1e-300)) > 0.5
        if inside and big:
            return
        # refit with room to move: a picture fitted exactly leaves the view at the next move, and
        # every refit re-lays out both axes and repaints the whole view (the end of the drag
        # fits it exactly again)
        cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2 * LIVE_ROOM, (y1 - y0) / 2 * LIVE_ROOM
        x0, x1, y0, y1 = cx - hx, cx + hx, cy - hy, cy + hy
    vb.setRange(xRange=(x0, x1), yRange=(y0, y1), padding=0)
    apply_range(vb)


def apply_range(vb: pg.ViewBox) -> None:
    """Move the view now rather than when it next paints.

    pyqtgraph defers the new transform to the start of the next paint; the items then move
    during that paint, which dirties the scene again and paints the whole view a second time.
    """
    vb.updateMatrix()


def fixed_lines(label, lines: int) -> None:
    """Give a caption a fixed height of ``lines`` text lines.

    A label whose size may change makes its new text re-run the window's layout and repaint
    every dock, once per frame of a drag; a fixed size confines the repaint to the label.
    """
    # filled: a transparent label's every change repaints each ancestor under it
    label.setAutoFillBackground(True)
    fm = label.fontMetrics()
    label.setFixedHeight(lines * fm.lineSpacing() + 4)
    label.setAlignment(label.alignment() | QtCore.Qt.AlignmentFlag.AlignTop)


class Caption(QtWidgets.QWidget):
    """Wrapped text (rich text like a ``QLabel``'s) that takes the lines it needs and repaints
    only itself when a new text fits the lines it has.

    A ``QLabel``'s ``setText`` always re-runs its parent's layout, and that layout's parent's, up
    to the main window's (Qt skips it only for widgets fixed in both directions): once per frame
    of a drag, for every caption.  This widget's height changes only when the number of wrapped
    lines does (a new width, a longer text), and while :meth:`hold` is on (a drag) not at all:
    the captions then reflow once, when the drag ends.

    Parameters
    ----------
    lines : the fewest lines shown (the height it starts with).
    max_lines : the most: a window made very small still fits its views (the text is then cut).
    lazy : the caption of a view the pointer is not in: during a drag its new texts are shown in
        turn with the other lazy captions', one caption a frame (:data:`LAZY_FRAME_MS`), and all
        of them when the drag ends.  Laying out rich text is most of a caption's cost, and a
        needle's drag changes five captions' numbers on every frame; each still follows within
        a few frames, which no reader of a moving number can tell.  :meth:`text` is the newest
        text given, :meth:`shown_text` the one on screen.
    """

    _held = False
    _all: "weakref.WeakSet[Caption]" = weakref.WeakSet()
    #: the lazy captions with a text waiting, oldest first, and the timer that shows them in turn
    _queue: dict = {}
    _timer: QtCore.QTimer | None = None
    #: at most one lazy caption is laid out anew per this many milliseconds during a drag
    LAZY_FRAME_MS = 16

    def __init__(self, lines: int = 1, parent: QtWidgets.QWidget | None = None, max_lines: int = 6,
                 drag_spare: int = 0, lazy: bool = False):
        super().__init__(parent)
        self._text = ""
        self._lazy = bool(lazy)
        self._pending: str | None = None
        # lines taken beyond the text's when a drag starts: a caption whose text changes length
        # during the drag (numbers, "While dragging: …") then still shows all of it
        self._spare = max(0, int(drag_spare))
        self._min_lines = max(1, int(lines))
        self._max_lines = max(self._min_lines, int(max_lines))
        self._doc = QtGui.QTextDocument(self)
        self._doc.setDocumentMargin(2)
        self._doc.setDefaultFont(self.font())
        # opaque: a change repaints this widget only, not the dock under it
        self.setAutoFillBackground(True)
        self._height = self._lines_height(self._min_lines)
        self.setFixedHeight(self._height)
        self.setSizePolicy(QtWidgets.QSizePolicy.Policy.Ignored, QtWidgets.QSizePolicy.Policy.Fixed)
        Caption._all.add(self)

    @classmethod
    def hold(cls, on: bool) -> None:
        """Keep every caption's height while ``on`` (a drag); reflow them all when it ends."""
        if on and not cls._held:
            for c in list(cls._all):
                try:
                    if c._spare:
                        c._refit(c._spare)
                except RuntimeError:  # deleted on the C++ side
                    cls._all.discard(c)
        cls._held = bool(on)
        if not on:
            cls._flush(len(cls._queue))  # the drag is over: every caption shows its last text
            for c in list(cls._all):
                try:
                    c._refit()
                except RuntimeError:  # deleted on the C++ side
                    cls._all.discard(c)

    @classmethod
    def _flush(cls, n: int = 1) -> None:
        """Show the waiting texts of the ``n`` lazy captions that waited longest."""
        for _ in range(min(n, len(cls._queue))):
            c = next(iter(cls._queue))
            del cls._queue[c]
            text, c._pending = c._pending, None
            try:
                if text is not None:
                    c._show(text)
            except RuntimeError:  # deleted on the C++ side
                pass
        if cls._queue and cls._timer is not None:
            cls._timer.start(cls.LAZY_FRAME_MS)

    @classmethod
    def _kick(cls) -> None:
        try:
            if cls._timer is not None:
                cls._timer.isActive()
        except RuntimeError:  # its application was deleted (and a new one made)
            cls._timer = None
        if cls._timer is None:
            # parented to the application: it goes with it, never after it
            cls._timer = QtCore.QTimer(QtCore.QCoreApplication.instance())
            cls._timer.setSingleShot(True)
            cls._timer.timeout.connect(lambda: cls._flush(1))
        if not cls._timer.isActive():
            cls._timer.start(0)

    def _lines_height(self, lines: int) -> int:
        return lines * self.fontMetrics().lineSpacing() + 4

    def text(self) -> str:
        """The newest text given (a lazy caption shows it within a few frames of a drag)."""
        return self._text if self._pending is None else self._pending

    def shown_text(self) -> str:
        """The text on screen."""
        return self._text

    def setText(self, text: str) -> None:  # noqa: N802 - QLabel's name
        if self._lazy and Caption._held:
            if text == self._text:  # back to what is shown: nothing waits
                self._pending = None
                Caption._queue.pop(self, None)
                return
            self._pending = text
            Caption._queue.setdefault(self, None)  # a caption already waiting keeps its turn
            Caption._kick()
            return
        if self._pending is not None:
            self._pending = None
            Caption._queue.pop(self, None)
        self._show(text)

    def _show(self, text: str) -> None:
        if text == self._text:
            return
        self._text = text
        if QtGui.Qt.mightBeRichText(text):
            self._doc.setHtml(text)
        else:
            self._doc.setPlainText(text)
        self._refit()
        self.update()

    def needed_height(self, width: int | None = None) -> int:
        """The height the whole text needs at ``width`` (this widget's by default)."""
        width = self.width() if width is None else width
        if self._doc.textWidth() != width:
            self._doc.setTextWidth(width)
        return int(math.ceil(self._doc.size().height()))

    @property
    def clipped(self) -> bool:
        """True while the text needs more height than shown (during a drag, for a moment)."""
        return self.needed_height() > self.height()

    def _fit_height(self, spare: int = 0) -> int:
        """The height the text needs (and ``spare`` lines more), within the least and most lines."""
        return min(max(self._lines_height(self._min_lines),
                       self.needed_height() + spare * self.fontMetrics().lineSpacing()),
                   self._lines_height(self._max_lines))

    def _refit(self, spare: int = 0) -> None:
        if Caption._held or self.width() <= 0:
            return
        need = self._fit_height(spare)
        if need != self._height:
            self._height = need
            self.setFixedHeight(need)

    def resizeEvent(self, ev) -> None:  # noqa: N802
        super().resizeEvent(ev)
        if ev.oldSize().width() != ev.size().width():
            self._refit()

    def sizeHint(self) -> QtCore.QSize:  # noqa: N802
        return QtCore.QSize(240, self._height)

    def minimumSizeHint(self) -> QtCore.QSize:  # noqa: N802
        return QtCore.QSize(40, self._height)

    def changeEvent(self, ev: QtCore.QEvent) -> None:  # noqa: N802
        if ev.type() == QtCore.QEvent.Type.FontChange:
            self._doc.setDefaultFont(self.font())
            self._refit()
        super().changeEvent(ev)

    def paintEvent(self, _ev) -> None:  # noqa: N802
        p = QtGui.QPainter(self)
        if self._doc.textWidth() != self.width():  # a new width lays the whole text out again
            self._doc.setTextWidth(self.width())
        ctx = QtGui.QAbstractTextDocumentLayout.PaintContext()
        ctx.palette.setColor(QtGui.QPalette.ColorRole.Text, self.palette().color(QtGui.QPalette.ColorRole.WindowText))
        ctx.clip = QtCore.QRectF(self.rect())
        p.setClipRect(self.rect())
        self._doc.documentLayout().draw(p, ctx)
        p.end()


def cached(item):
    """Paint ``item`` from a pixmap of itself until it changes (or the view zooms).

    For the parts of a plot that a drag leaves alone (axes and grids, the region's curves, the
    counts' curves): every view is repainted each frame, and replaying their paths and text
    costs more than copying a pixmap.  Returns ``item``.
    """
    item.setCacheMode(QtWidgets.QGraphicsItem.CacheMode.DeviceCoordinateCache)
    return item


def cache_axes(plot_item) -> None:
    """:func:`cached` for every axis of a ``PlotItem`` (their grid lines included)."""
    for name in ("left", "bottom", "top", "right"):
        cached(plot_item.getAxis(name))


class LabelsItem(pg.GraphicsObject):
    """Short texts at points of a view, drawn by one item, kept apart on screen and off the
    picture's marks.

    One item instead of one ``TextItem`` per label: a drag repaints every label on every frame,
    and a text item each costs a rich-text layout and a transform.  Each label, in priority
    order, takes the nearest place around its point (rings of :data:`DIRECTIONS` at the
    distances :data:`RINGS` beyond ``gap`` pixels; first on the point itself when ``centred``)
    whose box lies inside the view and overlaps no label placed before it and none of the items
    given to :meth:`avoid` (their strokes and markers, on a grid of :data:`CELL` pixels).  A label
    that lands past the first rings gets a thin leader line to its point; one with no free place
    is left out when :attr:`drop` (its text is in :attr:`dropped`; :attr:`placedChanged` says how
    many were shown), else drawn at its first place.

    ``set_labels`` takes ``(x, y, text, colour, bold)`` tuples, or with a sixth element, a
    point size, and a seventh, underlined, in priority order.
    """

    #: directions (screen degrees, y down) tried around a point, in order: the corners first
    DIRECTIONS = (-45, -135, 45, 135, -90, 90, 0, 180, -20, -160, 20, 160, -68, -112, 68, 112)
    #: distances (pixels) beyond the gap, nearest first; the last is as far as a label may go
    RINGS = (0.0, 4.0, 10.0, 18.0, 30.0, 46.0, 66.0)
    #: rings past this many get a leader line
    NEAR_RINGS = 2
    #: pixels per cell of the grid the avoided items are drawn on, and the room kept from them
    CELL, MARGIN = 3, 1.0
    #: True: a label with no free place is not drawn (the earlier ones have priority)
    drop = False
    #: labels from this index on (the ones a view adds to fill in, after those that must be
    #: shown) are left out when their point is nearer than ``min_apart`` pixels to the point of a
    #: label drawn: a label would not tell which of the two it names
    fill_from, min_apart = 1 << 30, 8.0
    #: True (a view sets it during a drag, when labels move every frame): the nearest free place,
    #: crossed leaders or not
    quick = False
    #: False: place each label by testing all its places at once, label by label (the reference
    #: the faster batched placement is tested against: the same places, leaders and drops)
    batched = True
    #: (shown, total) after a paint whose number of shown labels differs from the last one's
    placedChanged = QtCore.Signal(int, int)

    def __init__(self, point_size: float = 9.0, centred: bool = False, background: bool = True,
                 gap: float = 3.0):
        super().__init__()
        self._labels: list = []
        self._size = point_size
        self._fonts: dict = {}
        self._sizes: dict = {}  # (text, bold, size, underline) -> the label's box width, height
        self._static: dict = {}  # (text, font key) -> its QStaticText, laid out once
        self._centred = centred
        self._background = background
        self._gap = float(gap)
        self._avoid: list = []
        self._rect = QtCore.QRectF()
        self._grid = None  # the avoided items' cells of the last paint: (summed table, x0, y0)
        self._shown = (0, 0)
        self.placed: list[QtCore.QRectF] = []  # the boxes of the last paint, in pixels (tests)
        self.placed_texts: list[str] = []  # their texts, box for box
        self.dropped: list[str] = []  # the texts left out at the last paint
        self.leaders: list[QtCore.QLineF] = []  # the leader lines of the last paint, in pixels
        d = np.radians(np.asarray(self.DIRECTIONS, float))
        r = np.repeat(np.asarray(self.RINGS, float), len(d))
        self._ux, self._uy = np.tile(np.cos(d), len(self.RINGS)), np.tile(np.sin(d), len(self.RINGS))
        self._ring, self._far = r, r > self.RINGS[self.NEAR_RINGS - 1]
        if centred:  # the point itself first, as near as can be
            self._ux, self._uy = np.r_[0.0, self._ux], np.r_[0.0, self._uy]
            self._ring, self._far = np.r_[-1.0, r], np.r_[False, self._far]

    def avoid(self, items) -> None:
        """The items (curves, path and polygon items, scatters) no label may cover: a list, or
        an iterable gone through at each paint (items a view makes as it needs them)."""
        self._avoid = items
        self.update()

    def _font(self, bold: bool, size: float, underline: bool = False):
        f = self._fonts.get((bold, size, underline))
        if f is None:
            font = QtGui.QFont()
            font.setPointSizeF(size)
            font.setBold(bold)
            font.setUnderline(underline)
            f = self._fonts[(bold, size, underline)] = (font, QtGui.QFontMetricsF(font))
        return f

    def _label(self, lab) -> tuple:
        """One label as the item keeps it: ``(x, y, text, colour, bold, size, underline)``."""
        return (float(lab[0]), float(lab[1]), str(lab[2]), QtGui.QColor(lab[3]), bool(lab[4]),
                float(lab[5]) if len(lab) > 5 else self._size, len(lab) > 6 and bool(lab[6]))

    def set_labels(self, labels) -> None:
        labels = [self._label(lab) for lab in labels]
        if labels == self._labels:
            return
        self.prepareGeometryChange()
        self._labels = labels
        self._update_rect()
        self.update()

    def _update_rect(self) -> None:
        vb = self.getViewBox()
        # the texts reach past their points by a number of pixels: cover the whole view
        self._rect = vb.viewRect() if vb is not None and self._labels else QtCore.QRectF()

    def viewTransformChanged(self) -> None:  # noqa: N802 - pyqtgraph's hook
        self.prepareGeometryChange()
        self._update_rect()

    def dataBounds(self, ax, frac=1.0, orthoRange=None):  # noqa: N802
        return [None, None]  # labels never widen an automatic range

    def boundingRect(self) -> QtCore.QRectF:  # noqa: N802
        return self._rect

    # ------------------------------------------------------------------ what labels avoid
    def _make_grid(self, tr: QtGui.QTransform, view: QtCore.QRectF) -> None:
        """Draw the avoided items' strokes and markers on a grid of cells over ``view`` (pixels)
        and keep its summed-area table, so a box is tested in four look-ups."""
        self._grid = None
        items = [it for it in self._avoid if it.isVisible()]
        if not items or not view.isValid() or not all(map(math.isfinite, view.getRect())):
            return
        c = self.CELL
        gw, gh = int(view.width() // c) + 2, int(view.height() // c) + 2
        if gw * gh > 4_000_000:
            return
        img = QtGui.QImage(gw, gh, QtGui.QImage.Format.Format_Grayscale8)
        img.fill(0)
        to_grid = QtGui.QTransform(1 / c, 0, 0, 1 / c, -view.left() / c, -view.top() / c)
        points = []
        qp = QtGui.QPainter(img)
        for it in items:
            t = it.itemTransform(self)[0] * tr
            if isinstance(it, pg.ScatterPlotItem):
                points.append((it, t))
                continue
            if isinstance(it, QtWidgets.QGraphicsPathItem):
                path = it.path()
            elif isinstance(it, QtWidgets.QGraphicsPolygonItem):
                path = QtGui.QPainterPath()
                path.addPolygon(it.polygon())
                path.closeSubpath()
            else:
                continue
            if path.isEmpty():
                continue
            r = t.mapRect(path.controlPointRect())
            if not all(map(math.isfinite, r.getRect())) or max(abs(r.left()), abs(r.right()), abs(r.top()),
                                                                abs(r.bottom())) > 1e6:
                path, t = self._clipped(path, t, view)
            pen = QtGui.QPen(QtGui.QColor(255, 255, 255))
            pen.setCosmetic(True)
            pen.setCapStyle(QtCore.Qt.PenCapStyle.SquareCap)
            pen.setWidthF(max(1.0, (it.pen().widthF() + 2 * self.MARGIN) / c))
            qp.setTransform(t * to_grid)
            qp.strokePath(path, pen)
        qp.end()
        occ = np.frombuffer(img.constBits(), np.uint8).reshape(gh, img.bytesPerLine())[:, :gw] > 0
        for it, t in points:
            occ |= self._marker_cells(it, t, view, gw, gh)
        table = np.zeros((gh + 1, gw + 1), np.int32)
        np.cumsum(np.cumsum(occ, axis=0, dtype=np.int32), axis=1, out=table[1:, 1:])
        self._grid = (table, view.left(), view.top())

    @staticmethod
    def _clipped(path: QtGui.QPainterPath, t: QtGui.QTransform, view: QtCore.QRectF):
        """``path`` mapped by ``t`` and cut to the segments near ``view`` (pixels): a triangle at
        a deep zoom is millions of pixels across, which the rasterizer should not walk."""
        out = QtGui.QPainterPath()
        room = view.adjusted(-50, -50, 50, 50)
        box = (room.left(), room.top(), room.right(), room.bottom())
        for poly in path.toSubpathPolygons(t):
            pts = [(q.x(), q.y()) for q in poly]
            for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
                if not all(map(math.isfinite, (x0, y0, x1, y1))):
                    continue
                seg = clip_segment(x0, y0, x1, y1, box)
                if seg is not None:
                    out.moveTo(seg[0], seg[1])
                    out.lineTo(seg[2], seg[3])
        return out, QtGui.QTransform()

    def _marker_cells(self, it: pg.ScatterPlotItem, t: QtGui.QTransform, view, gw: int, gh: int) -> np.ndarray:
        """The cells the visible spots of a scatter cover (the squares around their discs)."""
        occ = np.zeros((gh, gw), bool)
        d = it.data
        if not len(d):
            return occ
        keep = d["visible"] if "visible" in d.dtype.names else np.ones(len(d), bool)
        x, y = d["x"][keep], d["y"][keep]
        sx = t.m11() * x + t.m21() * y + t.m31()
        sy = t.m12() * x + t.m22() * y + t.m32()
        ok = np.isfinite(sx) & np.isfinite(sy)
        sizes = d["size"][keep]
        size = float(np.max(np.where(sizes < 0, it.opts["size"], sizes))) if len(sizes) else 0.0
        c = self.CELL
        ix = np.floor((sx[ok] - view.left()) / c).astype(np.int64)
        iy = np.floor((sy[ok] - view.top()) / c).astype(np.int64)
        inside = (ix >= -8) & (ix < gw + 8) & (iy >= -8) & (iy < gh + 8)
        ix, iy = ix[inside], iy[inside]
        k = int(math.ceil((size / 2 + 1 + self.MARGIN) / c))
        if len(ix) <= SPOTS_ONE_BY_ONE:
            # a few spots (a drag draws ~100): each one's square of cells, set directly
            for x_, y_ in zip((ix - k).tolist(), (iy - k).tolist()):
                occ[max(y_, 0):max(y_ + 2 * k + 1, 0), max(x_, 0):max(x_ + 2 * k + 1, 0)] = True
            return occ
        # each spot's cell, then grown by k cells each way (a box filter on the summed table)
        pad = np.zeros((gh + 2 * k + 16, gw + 2 * k + 16), np.int32)
        pad[iy + k + 8, ix + k + 8] = 1
        s = np.zeros((pad.shape[0] + 1, pad.shape[1] + 1), np.int32)
        np.cumsum(np.cumsum(pad, axis=0), axis=1, out=s[1:, 1:])
        y0, x0 = np.arange(gh) + 8, np.arange(gw) + 8  # pad rows/cols of cell (0, 0)'s box start
        y1, x1 = y0 + 2 * k + 1, x0 + 2 * k + 1
        box = s[y1][:, x1] - s[y0][:, x1] - s[y1][:, x0] + s[y0][:, x0]
        return box > 0

    def _free(self, left, top, w: float, h: float) -> np.ndarray:
        """True where the boxes (``left``, ``top``: arrays, pixels) cover none of the avoided cells."""
        if self._grid is None:
            return np.ones(len(left), bool)
        table, gx, gy = self._grid
        c, m = self.CELL, self.MARGIN
        gh, gw = table.shape[0] - 1, table.shape[1] - 1
        # np.clip is slow on arrays this short; minimum/maximum of the floored cells are not
        x0 = np.minimum(np.maximum(((left - m - gx) // c).astype(np.intp), 0), gw)
        y0 = np.minimum(np.maximum(((top - m - gy) // c).astype(np.intp), 0), gh)
        x1 = np.minimum(np.maximum(((left + w + m - gx) // c).astype(np.intp) + 1, 0), gw)
        y1 = np.minimum(np.maximum(((top + h + m - gy) // c).astype(np.intp) + 1, 0), gh)
        return (table[y1, x1] - table[y0, x1] - table[y1, x0] + table[y0, x0]) == 0

    def _free_box(self, left: float, top: float, w: float, h: float) -> bool:
        """:meth:`_free` for one box (plain numbers: a placer that tries boxes one by one)."""
        if self._grid is None:
            return True
        table, gx, gy = self._grid
        c, m = self.CELL, self.MARGIN
        gh, gw = table.shape[0] - 1, table.shape[1] - 1
        x0 = min(max(int(math.floor((left - m - gx) / c)), 0), gw)
        y0 = min(max(int(math.floor((top - m - gy) / c)), 0), gh)
        x1 = min(max(int(math.floor((left + w + m - gx) / c)) + 1, 0), gw)
        y1 = min(max(int(math.floor((top + h + m - gy) / c)) + 1, 0), gh)
        return int(table[y1, x1] - table[y0, x1] - table[y1, x0] + table[y0, x0]) == 0

    # ------------------------------------------------------------------ placing and painting
    def _candidates(self, ax: float, ay: float, w: float, h: float):
        """The lefts and tops of a label's places around its point, nearest first."""
        ux, uy = self._ux, self._uy
        d = np.where(self._ring < 0, 0.0, self._gap + self._ring + np.abs(ux) * (w / 2) + np.abs(uy) * (h / 2))
        return ax + ux * d - w / 2, ay + uy * d - h / 2

    @staticmethod
    def _tidy(ax: float, ay: float, left, top, w: float, h: float, far, boxes: np.ndarray, leaders: list) -> np.ndarray:
        """For each place: True if its leader (``far`` places have one) crosses no leader and no
        placed box, and its box covers no leader."""
        cx = np.minimum(np.maximum(ax, left), left + w)  # where each place's leader meets its box
        cy = np.minimum(np.maximum(ay, top), top + h)
        good = np.ones(len(left), bool)
        if leaders:
            segs = np.asarray(leaders, float)
            good &= ~(far & _crosses(ax, ay, cx, cy, segs).any(axis=1))
            good &= ~_boxes_cut(left, top, w, h, segs).any(axis=1)
        if len(boxes):
            bw, bh = boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1]
            cut = _boxes_cut(boxes[:, 0], boxes[:, 1], bw, bh, np.stack([np.full(len(cx), ax), np.full(len(cx), ay), cx, cy], 1))
            good &= ~(far & cut.any(axis=0))
        return good

    def paint(self, p: QtGui.QPainter, *_):
        tr = p.transform()
        vb = self.getViewBox()
        view = tr.mapRect(vb.viewRect()) if vb is not None else QtCore.QRectF()
        self._make_grid(tr, view)
        p.save()
        p.resetTransform()
        n = len(self._labels)
        boxes = np.zeros((max(n, 1), 4))  # the placed boxes' left, top, right, bottom
        k = 0
        placed, dropped, leaders = [], [], []
        leader_segs: list[tuple[float, float, float, float]] = []
        sizes = self._sizes
        vl, vt, vr, vbm = view.left(), view.top(), view.right(), view.bottom()
        points: list[tuple[float, float]] = []  # the drawn labels' points
        box_list: list[tuple[float, float, float, float]] = []  # boxes[:k], as tuples of floats
        metrics = []
        for x, y, text, colour, bold, size, underline in self._labels:
            font, fm = self._font(bold, size, underline)
            key = (text, bold, size, underline)
            wh = sizes.get(key)
            if wh is None:
                wh = sizes[key] = (fm.horizontalAdvance(text) + 4, fm.height())
            at = tr.map(QtCore.QPointF(x, y))
            metrics.append((font, wh, at))
        if self.batched and n:
            # every label's places at once, and the tests that do not depend on the labels placed
            # before it (inside the view, off the avoided marks): one numpy pass per paint, not
            # one per label; then per label the places, in order, clear of the boxes placed
            ax_all = np.array([m[2].x() for m in metrics])
            ay_all = np.array([m[2].y() for m in metrics])
            w_all = np.array([m[1][0] for m in metrics], float)[:, None]
            h_all = np.array([m[1][1] for m in metrics], float)[:, None]
            with np.errstate(all="ignore"):  # a point off to infinity: no place (and it is dropped)
                left_all, top_all = self._candidates(ax_all[:, None], ay_all[:, None], w_all, h_all)
                fixed_ok = ((left_all >= vl) & (left_all + w_all <= vr) & (top_all >= vt)
                            & (top_all + h_all <= vbm))
                if self._grid is not None:
                    fixed_ok &= self._free(np.where(fixed_ok, left_all, vl), np.where(fixed_ok, top_all, vt),
                                           w_all, h_all)
        for n_i, (x, y, text, colour, bold, size, underline) in enumerate(self._labels):
            font, (w, h), at = metrics[n_i]
            ax, ay = at.x(), at.y()
            if not (math.isfinite(ax) and math.isfinite(ay)) or (
                    n_i >= self.fill_from and any(abs(ax - px) < self.min_apart and abs(ay - py) < self.min_apart
                                                  for px, py in points)):
                dropped.append(text)
                continue
            if self.batched:
                left, top = left_all[n_i], top_all[n_i]
                free = _clear_of(left, top, w, h, np.flatnonzero(fixed_ok[n_i]), box_list,
                                 1 if self.quick else TIDY_TRIES)
            else:  # the reference: every test for every place, label by label
                left, top = self._candidates(ax, ay, w, h)
                ok = (left >= vl) & (left + w <= vr) & (top >= vt) & (top + h <= vbm) & self._free(left, top, w, h)
                if k:
                    b = boxes[:k]
                    # a pixel apart at least: boxes that touch read as one text
                    hit = ((left[:, None] < b[:, 2] + 1) & (b[:, 0] - 1 < left[:, None] + w)
                           & (top[:, None] < b[:, 3] + 1) & (b[:, 1] - 1 < top[:, None] + h)).any(axis=1)
                    ok &= ~hit
                free = np.flatnonzero(ok)
            if not len(free) and self.drop:  # no free place: leave it out rather than overprint
                dropped.append(text)
                continue
            i = int(free[0]) if len(free) else 0
            near_ok = not self._far[i] and not (leader_segs and _boxes_cut(
                left[i:i + 1], top[i:i + 1], w, h, np.asarray(leader_segs, float)).any())
            if len(free) and not near_ok and not self.quick:
                # of the first free places, the first whose leader crosses no other leader or label
                # and whose box covers no other leader (crossed leaders send the eye to the wrong point)
                sub = free[:TIDY_TRIES]
                tidy = self._tidy(ax, ay, left[sub], top[sub], w, h, self._far[sub], boxes[:k], leader_segs)
                if tidy.any():
                    i = int(sub[int(np.argmax(tidy))])
            box = QtCore.QRectF(float(left[i]), float(top[i]), w, h)
            boxes[k] = (box.left(), box.top(), box.right(), box.bottom())
            box_list.append((box.left(), box.top(), box.right(), box.bottom()))
            k += 1
            if self._far[i]:
                end = _nearest_on(box, at)
                leaders.append((QtCore.QLineF(at, end), colour))
                leader_segs.append((ax, ay, end.x(), end.y()))
            placed.append((box, text, font, colour))
            points.append((ax, ay))
        for line, colour in leaders:
            pen = QtGui.QPen(colour, 1.0)
            pen.setCosmetic(True)
            p.setPen(pen)
            p.drawLine(line)
        for box, text, font, colour in placed:
            self._draw_box(p, box, text, font, colour)
        p.restore()
        self.placed = [b[0] for b in placed]
        self.placed_texts = [b[1] for b in placed]
        self.dropped, self.leaders = dropped, [line for line, _c in leaders]
        shown = (len(placed), n)
        if shown != self._shown:
            self._shown = shown
            self.placedChanged.emit(*shown)

    def _draw_box(self, p: QtGui.QPainter, box: QtCore.QRectF, text: str, font, colour) -> None:
        """One label in its box (on the light background, if the item has one)."""
        if self._background:
            p.fillRect(box, QtGui.QColor(255, 255, 255, 200))
        p.setFont(font)
        p.setPen(colour)
        # a prepared static text per (text, font): drawText lays the string out anew on every
        # call, and the same few labels (t0, t1, r, s, angles) are painted on every frame
        key = (text, font.key())
        st = self._static.get(key)
        if st is None:
            if len(self._static) > 4096:
                self._static.clear()
            st = self._static[key] = QtGui.QStaticText(text)
            st.setTextFormat(QtCore.Qt.TextFormat.PlainText)
            st.prepare(QtGui.QTransform(), font)
        size = st.size()
        p.drawStaticText(QtCore.QPointF(box.center().x() - size.width() / 2,
                                        box.center().y() - size.height() / 2), st)


def _clear_of(left: np.ndarray, top: np.ndarray, w: float, h: float, cand: np.ndarray, placed: list,
              enough: int) -> np.ndarray:
    """Of the places ``cand`` (indices into ``left``, ``top``, in order), those whose box keeps a
    pixel from every box ``placed`` (left, top, right, bottom): the first ``enough`` of them, or
    all of them once the first few tried one by one are not ``enough``."""
    if not placed or not len(cand):
        return cand
    lf, tp = left[cand[:8]].tolist(), top[cand[:8]].tolist()
    out = []
    for j, l_, t_ in zip(cand[:8].tolist(), lf, tp):
        for b0, b1, b2, b3 in placed:  # boxes that touch read as one text
            if l_ < b2 + 1 and b0 - 1 < l_ + w and t_ < b3 + 1 and b1 - 1 < t_ + h:
                break
        else:
            out.append(j)
            if len(out) >= enough:
                return np.asarray(out, np.intp)
    if len(cand) <= 8:
        return np.asarray(out, np.intp)
    b = np.asarray(placed, float)
    lc, tc = left[cand][:, None], top[cand][:, None]
    hit = ((lc < b[:, 2] + 1) & (b[:, 0] - 1 < lc + w) & (tc < b[:, 3] + 1) & (b[:, 1] - 1 < tc + h)).any(axis=1)
    return cand[~hit]


def _nearest_on(box: QtCore.QRectF, at: QtCore.QPointF) -> QtCore.QPointF:
    """The point of ``box`` nearest ``at`` (where a leader line meets its label)."""
    return QtCore.QPointF(min(max(at.x(), box.left()), box.right()), min(max(at.y(), box.top()), box.bottom()))


def _crosses(ax: float, ay: float, bx, by, segs: np.ndarray) -> np.ndarray:
    """``(n, m)``: whether the segments from ``(ax, ay)`` to each ``(bx, by)`` properly cross each
    of the segments ``segs`` (m, 4) (sharing an end point is no crossing)."""
    bx, by = np.asarray(bx, float)[:, None], np.asarray(by, float)[:, None]
    x0, y0, x1, y1 = (segs[:, i][None, :] for i in range(4))

    def side(px, py, qx, qy, rx, ry):
        return (qx - px) * (ry - py) - (qy - py) * (rx - px)

    d1, d2 = side(x0, y0, x1, y1, ax, ay), side(x0, y0, x1, y1, bx, by)
    d3, d4 = side(ax, ay, bx, by, x0, y0), side(ax, ay, bx, by, x1, y1)
    return (d1 * d2 < 0) & (d3 * d4 < 0)


def _boxes_cut(left, top, w, h, segs: np.ndarray) -> np.ndarray:
    """``(n, m)``: whether each of the ``n`` boxes (arrays ``left``, ``top``; ``w``, ``h`` numbers
    or arrays) is entered by each of the segments ``segs`` (m, 4) (Liang–Barsky, a pixel in)."""
    left = np.asarray(left, float)[:, None] + 1
    top = np.asarray(top, float)[:, None] + 1
    right = left + np.asarray(w, float).reshape(-1, 1) - 2
    bottom = top + np.asarray(h, float).reshape(-1, 1) - 2
    x0, y0, dx, dy = segs[:, 0], segs[:, 1], segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1]
    # a zero direction is nudged: the segment is then a point, inside or not (no 0/0)
    dx = np.where(dx == 0, 1e-12, dx)
    dy = np.where(dy == 0, 1e-12, dy)
    ta, tb = (left - x0) / dx, (right - x0) / dx
    tc, td = (top - y0) / dy, (bottom - y0) / dy
    lo = np.maximum(np.maximum(np.minimum(ta, tb), np.minimum(tc, td)), 0.0)
    hi = np.minimum(np.minimum(np.maximum(ta, tb), np.maximum(tc, td)), 1.0)
    return lo <= hi


#: the free places of a label checked for crossed leaders (the first few: the nearest)
TIDY_TRIES = 10
#: up to this many spots of a scatter mark their cells one by one (more: a box filter, at once)
SPOTS_ONE_BY_ONE = 512


#: A drag whose pointer has not moved for this long is resting: the panels that wait for the end
#: of a drag catch up then (a pause to read them is longer than this, a move is far shorter)
REST_MS = 150


class StaleBadge(QtWidgets.QLabel):
    """A marker over a widget whose content lags the document while a drag goes on.

    A child of ``over`` outside its layout, so showing and hiding it repaints the badge and
    what it covers, never the window's layout.  It sits in the bottom right corner of ``area``
    (a callable giving a rectangle of ``over``: by default its viewport, above the scroll bars, for
    a scroll area, else all of it), or centred at its top with ``top=True``.
    """

    def __init__(self, over: QtWidgets.QWidget, text: str = "stale while dragging: updates when the pointer rests",
                 area: Callable[[], QtCore.QRect] | None = None, top: bool = False):
        super().__init__(text, over)
        self.setObjectName("staleBadge")
        self.setStyleSheet("QLabel { background: #fff3cd; color: #6b3f00; border: 1px solid #c08a00;"
                           " border-radius: 3px; padding: 1px 4px; font-weight: bold; }")
        self.setAttribute(QtCore.Qt.WidgetAttribute.WA_TransparentForMouseEvents)
        self._over = over
        if area is None:
            area = (lambda: over.viewport().geometry()) if isinstance(over, QtWidgets.QAbstractScrollArea) \
                else over.rect
        self._area, self._top = area, top
        self.hide()
        over.installEventFilter(self)

    def eventFilter(self, obj, ev) -> bool:  # noqa: N802 - Qt's name
        if obj is self._over and ev.type() == QtCore.QEvent.Type.Resize and self.isVisible():
            self._place()
        return False

    def _place(self) -> None:
        r = self._area()
        self.setWordWrap(False)  # the one-line size first (a wrapping label's hint is narrower)
        hint = self.sizeHint()
        self.setWordWrap(True)
        w = min(hint.width(), max(60, r.width() - 8))
        h = self.heightForWidth(w) if w < hint.width() else hint.height()  # wrapped when narrow
        self.resize(w, max(h, hint.height()))
        if self._top:
            self.move(r.left() + max(0, (r.width() - w) // 2), r.top() + 4)
        else:
            self.move(max(r.left(), r.right() - w - 4), max(r.top(), r.bottom() - self.height() - 4))

    def set_stale(self, stale: bool) -> None:
        if stale != self.isVisible():
            if stale:
                self._place()
                self.raise_()
            self.setVisible(stale)


class DragDeferral(QtCore.QObject):
    """Defers a panel's update while a drag goes on, to when the pointer rests or the drag ends.

    The panel calls :meth:`due` from its ``changed`` slot: outside a drag it is True (update
    now); during one it is False, the panel is marked stale (the badges shown) and ``update``
    runs once the pointer has rested :data:`REST_MS` or the drag has ended.
    """

    def __init__(self, document, update: Callable[[], None], badges=(), rest_ms: int = REST_MS,
                 parent: QtCore.QObject | None = None):
        super().__init__(parent)
        self.doc = document
        self._update = update
        self.badges = list(badges)
        self._stale = False
        self._timer = QtCore.QTimer(self)
        self._timer.setSingleShot(True)
        self._timer.setInterval(int(rest_ms))
        self._timer.timeout.connect(self.flush)
        document.dragStateChanged.connect(lambda d: None if d else self.flush())

    @property
    def stale(self) -> bool:
        """True while what the panel shows lags the document."""
        return self._stale

    def due(self) -> bool:
        if not self.doc.dragging:
            self._timer.stop()
            self._mark(False)
            return True
        self._mark(True)
        self._timer.start()  # restarted by every move: fires once the pointer rests
        return False

    def cancel(self) -> None:
        """The panel shows the document's state again without an update (a drag came back to it)."""
        self._timer.stop()
        self._mark(False)

    def flush(self) -> None:
        """Bring the panel up to date now, if it lags."""
        self._timer.stop()
        if self._stale:
            self._mark(False)
            self._update()

    def _mark(self, stale: bool) -> None:
        if stale != self._stale:
            self._stale = stale
            for b in self.badges:
                b.set_stale(stale)
