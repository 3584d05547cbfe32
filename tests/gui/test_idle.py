"""A window left alone does nothing: no plot relaid or repainted over and over while idle.

Found at 1280x800 with a mesh open: the vertex editor, squeezed, oscillated between two left-axis
widths (its aspect is locked, so a narrower axis changed the range and the tick labels back),
~30 repaints a second of an idle window."""

from __future__ import annotations

import time

import pytest
from PySide6 import QtCore

from fourtle.io.samples import sample_path


def _idle(qtbot, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        qtbot.wait(20)


class _Count(QtCore.QObject):
    def __init__(self):
        super().__init__()
        self.n = 0

    def eventFilter(self, obj, ev):  # noqa: N802 - Qt's name
        if ev.type() in (QtCore.QEvent.Type.Paint, QtCore.QEvent.Type.LayoutRequest):
            self.n += 1
        return False


@pytest.mark.parametrize("below", [0.22, 0.26, 0.30])
def test_an_idle_window_with_a_mesh_open_does_not_repaint(qtbot, settings, below):
    from fourtle.gui.launch import build_window

    win = build_window(settings=settings)  # as a user's window is built: T1, level 6, default arrangement
    qtbot.addWidget(win)
    win.resize(1280, 800)
    win.show()
    qtbot.waitExposed(win)
    win.mesh_actions.open_mesh(str(sample_path("lshape")))
    qtbot.waitUntil(lambda: win.mesh_workspace.mesh is not None and not win.mesh_workspace.busy, timeout=30000)
    _idle(qtbot, 0.5)  # the workspace makes room for itself once shown
    docks = [win.docks[k] for k in ("strip", "evolution", "counts")]
    win.resizeDocks(docks, [int(800 * below)] * 3, QtCore.Qt.Orientation.Vertical)  # the user drags a splitter
    _idle(qtbot, 1.0)  # settle: layouts, deferred fits
    c = _Count()
    app = QtCore.QCoreApplication.instance()
    app.installEventFilter(c)
    try:
        _idle(qtbot, 0.6)
    finally:
        app.removeEventFilter(c)
    assert c.n <= 4, f"{c.n} paint/layout events in 0.6 s of an idle window"
