"""The window's style (app.icon_caching_style) makes the docks' title-bar icons once and is
otherwise the default style: the same icons, the same palette, the same pixels (issue 20 item 8)."""

from __future__ import annotations

import numpy as np
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle.gui.app import icon_caching_style

SP = QtWidgets.QStyle.StandardPixmap


def _pixels(w) -> np.ndarray:
    QtWidgets.QApplication.processEvents()
    img = w.grab().toImage().convertToFormat(QtGui.QImage.Format.Format_RGB32)
    return np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine() // 4, 4).copy()


def _dock(qtbot, style=None):
    win = QtWidgets.QMainWindow()
    dock = QtWidgets.QDockWidget("Mesh view", win)
    if style is not None:
        for w in (win, dock):
            w.setStyle(style)
    dock.setWidget(QtWidgets.QLabel("level 6"))
    win.addDockWidget(QtCore.Qt.DockWidgetArea.LeftDockWidgetArea, dock)
    win.setCentralWidget(QtWidgets.QLabel("editors"))
    qtbot.addWidget(win)
    win.resize(320, 200)
    win.show()
    qtbot.waitExposed(win)
    return win, dock


def test_the_title_bar_icons_are_made_once_and_are_the_default_styles(qtbot):
    style = icon_caching_style()
    base = QtWidgets.QApplication.style()
    assert style.baseStyle().name() == base.name()
    for sp in (SP.SP_TitleBarCloseButton, SP.SP_TitleBarNormalButton):
        first, again = style.standardIcon(sp), style.standardIcon(sp, None, None)
        assert first.cacheKey() == again.cacheKey()  # made once (the default style makes a new one each time)
        assert base.standardIcon(sp).cacheKey() != base.standardIcon(sp).cacheKey()
        for size in (10, 13, 16, 24):
            a = first.pixmap(size, size).toImage()
            b = base.standardIcon(sp).pixmap(size, size).toImage()
            assert a == b
    # every other icon is the default style's, made as it makes it
    a, b = style.standardIcon(SP.SP_DialogOkButton), base.standardIcon(SP.SP_DialogOkButton)
    assert a.pixmap(16, 16).toImage() == b.pixmap(16, 16).toImage()
    assert style.standardPalette() == base.standardPalette()


def test_a_dock_looks_the_same_in_it(qtbot):
    style = icon_caching_style()
    theirs, _ = _dock(qtbot)
    ours, dock = _dock(qtbot, style)
    assert dock.style() is style
    assert (_pixels(ours) == _pixels(theirs)).all()
