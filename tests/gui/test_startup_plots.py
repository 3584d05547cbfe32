"""The window's plots start light (issue 20 item 8) and are still pyqtgraph's plots.

items.LightPlotItem builds pyqtgraph's "Plot Options" menu (a form of ~50 widgets, a third of a
plot's construction) only when something uses it, and items.QuietAxis lays its label's HTML out only
when that text changes.  Each test holds the light plot to a pyqtgraph ``PlotItem`` made the same
way: the same state, the same pixels, and the same menu once asked for.
"""

from __future__ import annotations

import numpy as np
import pyqtgraph as pg
import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle.gui import items
from fourtle.gui.items import LightPlotItem, QuietAxis, fast_axis_items, plain_plot, plot_widget

pytestmark = pytest.mark.skipif(not items.LIGHT_PLOT_ITEM, reason="LightPlotItem repeats pyqtgraph 0.14's PlotItem")


def _pair(qtbot, **kwargs):
    """A light plot and pyqtgraph's own, made with the same arguments, shown at the same size."""
    light = plot_widget(axisItems=fast_axis_items(), **kwargs)
    theirs = pg.PlotWidget(background=items.style.BACKGROUND, axisItems=fast_axis_items(), **kwargs)
    for w in (light, theirs):
        qtbot.addWidget(w)
        w.resize(320, 240)
        w.show()
        qtbot.waitExposed(w)
    return light, theirs


def _pixels(w) -> np.ndarray:
    # a scene with pyqtgraph's (BSP) index brings it up to date in a posted call after a grid turned
    # on: the first picture after it can miss the grid, pyqtgraph's own plot's as well as ours
    QtWidgets.QApplication.processEvents()
    w.grab()
    QtWidgets.QApplication.processEvents()
    img = w.grab().toImage().convertToFormat(QtGui.QImage.Format.Format_RGB32)
    return np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine() // 4, 4).copy()


def _state(pi: pg.PlotItem) -> dict:
    axes = {k: (pi.getAxis(k).isVisible(), pi.getAxis(k).grid, pi.getAxis(k).labelString(), pi.getAxis(k).zValue(),
                pi.getAxis(k).parentItem() is pi, pi.getAxis(k).geometry().getRect())
            for k in ("top", "bottom", "left", "right")}
    return {"axes": axes, "menu_enabled": pi.menuEnabled(), "vb_menu": pi.vb.menu is not None,
            "layout": ["axis" if isinstance(it, pg.AxisItem) else type(it).__name__
                       for it in (pi.layout.itemAt(i) for i in range(pi.layout.count()))],
            "title": pi.titleLabel.isVisible(), "alpha": (pi.alpha, pi.autoAlpha), "items": len(pi.items),
            "geometry": pi.vb.sceneBoundingRect().getRect()}


def test_the_options_menu_is_built_when_first_used_and_is_pyqtgraphs(qtbot):
    light, theirs = _pair(qtbot)
    pi, ref = light.getPlotItem(), theirs.getPlotItem()
    assert isinstance(pi, LightPlotItem) and not pi.menu_built()
    menu = pi.getContextMenus(None)  # what the scene asks for on a right click
    assert pi.menu_built() and menu is pi.ctrlMenu and pi.getMenu() is menu
    assert menu.title() == ref.ctrlMenu.title() == "Plot Options"
    assert [a.text() for a in menu.actions()] == [a.text() for a in ref.ctrlMenu.actions()]
    assert [a.text() for a in menu.actions()] == ["Transforms", "Downsample", "Average", "Alpha", "Grid", "Points"]
    # its controls work as pyqtgraph's: the grid check turns the grid on, the log check the log mode
    pi.ctrl.xGridCheck.setChecked(True)
    ref.ctrl.xGridCheck.setChecked(True)
    assert pi.getAxis("bottom").grid == ref.getAxis("bottom").grid == 128
    pi.ctrl.logYCheck.setChecked(True)
    ref.ctrl.logYCheck.setChecked(True)
    assert pi.vb.state["logMode"] == [False, True]
    assert pi.saveState() == ref.saveState()


def test_show_grid_without_the_menu_gives_pyqtgraphs_grid_and_the_menu_says_it(qtbot):
    light, theirs = _pair(qtbot)
    pi, ref = light.getPlotItem(), theirs.getPlotItem()
    for kwargs in ({"x": True, "y": True, "alpha": 0.15}, {"y": False}, {"alpha": 0.6}, {"x": False, "y": True}):
        pi.showGrid(**kwargs)
        ref.showGrid(**kwargs)
        assert not pi.menu_built()
        assert [pi.getAxis(k).grid for k in ("top", "bottom", "left", "right")] == \
               [ref.getAxis(k).grid for k in ("top", "bottom", "left", "right")], kwargs
    with pytest.raises(ValueError):
        pi.showGrid()
    assert (_pixels(light) == _pixels(theirs)).all()
    c = pi.ctrl  # built now: its checks and slider say the grid the axes have
    assert (c.xGridCheck.isChecked(), c.yGridCheck.isChecked(), c.gridAlphaSlider.value()) == \
           (ref.ctrl.xGridCheck.isChecked(), ref.ctrl.yGridCheck.isChecked(), ref.ctrl.gridAlphaSlider.value())
    pi.showGrid(x=True)  # and from here on it is pyqtgraph's own showGrid
    ref.showGrid(x=True)
    assert pi.getAxis("bottom").grid == ref.getAxis("bottom").grid


def test_a_light_plot_has_pyqtgraphs_state_and_pixels(qtbot):
    for kwargs in ({}, {"enableMenu": False}):
        light, theirs = _pair(qtbot, **kwargs)
        pi, ref = light.getPlotItem(), theirs.getPlotItem()
        for p in (pi, ref):
            p.setLabel("bottom", "Re z")
            p.setLabel("left", "Im z", units="m")
            p.showGrid(x=True, y=True, alpha=0.3)
            p.addItem(pg.PlotCurveItem([0, 1, 0.5, 0], [0, 0, 0.8, 0], pen=pg.mkPen("k", width=2)))
            p.setRange(xRange=(-0.1, 1.1), yRange=(-0.1, 0.9), padding=0)
        assert _state(pi) == _state(ref)
        assert (_pixels(light) == _pixels(theirs)).all()
        assert not pi.menu_built()


def test_a_plot_data_item_or_log_mode_builds_the_menu_and_works(qtbot):
    light, theirs = _pair(qtbot)
    pi, ref = light.getPlotItem(), theirs.getPlotItem()
    pi.setLogMode(False, True)
    ref.setLogMode(False, True)
    assert pi.menu_built() and pi.ctrl.logYCheck.isChecked()
    for p in (pi, ref):
        p.plot([1, 2, 3], [1, 10, 100], pen=pg.mkPen("k", width=2))
        p.setRange(xRange=(0.5, 3.5), yRange=(-0.2, 2.2), padding=0)
    assert len(pi.listDataItems()) == 1
    assert (_pixels(light) == _pixels(theirs)).all()


def test_plain_plots_close_without_building_the_menu(qtbot):
    w, pi, _ = plain_plot("x", "y")
    qtbot.addWidget(w)
    assert isinstance(pi, LightPlotItem) and not pi.menuEnabled() and pi.vb.menu is None
    w.close()
    pi.close()  # pyqtgraph's teardown: the axes and the view box go, nothing is built for it
    assert not pi.menu_built() or pi._light_menu[0] is None
    assert pi.vb is None and pi.axes is None
    pi.close()  # a second close is a no-op, as pyqtgraph's


def test_a_quiet_axis_lays_its_label_out_only_when_the_text_changes(qtbot):
    axis = QuietAxis("bottom")
    plot = pg.PlotWidget(axisItems={"bottom": axis})
    qtbot.addWidget(plot)
    axis.setLabel("Re z")
    calls = []
    set_html = axis.label.setHtml
    axis.label.setHtml = lambda html: (calls.append(html), set_html(html))
    for lo in range(5):  # ranges, pens: the same label text
        plot.getPlotItem().setXRange(lo, lo + 1, padding=0)
        axis.setPen("k")
    assert calls == []
    axis.setLabel("level m")
    assert len(calls) == 1 and "level m" in calls[0]
    assert axis.label.toPlainText().strip() == "level m"
    assert axis.labelString() == pg.AxisItem("bottom", text="level m").labelString()


def test_the_windows_plots_are_light(qtbot, window):
    """The editors, the mesh view and the strip start on light plots with no menu built."""
    plots = [w.getPlotItem() for w in window.findChildren(pg.PlotWidget)]
    assert len(plots) >= 2
    assert all(isinstance(p, LightPlotItem) for p in plots)
    assert not any(p.menu_built() for p in plots)
    # the editor's grid (showGrid at construction) is on its axes, the menu still not built
    se = window.shape_editor.plot.getPlotItem()
    assert se.getAxis("bottom").grid == se.getAxis("left").grid == int(0.15 * 255)
    assert not se.menu_built()
    assert QtCore.QCoreApplication.instance() is not None
