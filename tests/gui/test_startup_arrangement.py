"""The window's first frame is arranged as the settled window (issue 20 item 8).

The mesh view and the strip are built after the first frame (MainWindow.AFTER_FIRST_FRAME); their
placeholders say the views' size hints, so the first arrangement already gives every dock and the
two editors the sizes they keep, and nothing is arranged (or painted) a second time once the views
are in.  A window whose dock state was restored from the settings started from the saved sizes,
not from the hints: it is arranged again once the views are in, as before.
"""

from __future__ import annotations

import pytest
from PySide6 import QtCore

from fourtle.gui import main_window as mw
from fourtle.gui.document import Document
from fourtle.gui.main_window import MainWindow


def _places(win):
    """The sizes the arrangement sets: every dock in front, and the two editors' split."""
    docks = {n: d.geometry().getRect() for n, d in win.docks.items()
             if d.isVisible() and not d.visibleRegion().isEmpty()}
    return docks, win.editors.sizes()


def _shown(qtbot, settings, size, early=False, monkeypatch=None):
    """A window of the default start shown at ``size``: ``(window, places at the first frame,
    number of arrangements made)``; ``early``: its mesh view and strip asked for before it is shown."""
    arranged = []
    if monkeypatch is not None:
        real = MainWindow._arrange
        monkeypatch.setattr(MainWindow, "_arrange", lambda self: (arranged.append(1), real(self))[1])
    win = MainWindow(Document(level=6, throttle_ms=0), settings)
    qtbot.addWidget(win)
    if early:
        win.mesh_view, win.strip_view  # noqa: B018 - asked for: built now, before the first frame
    first = {}
    real_after = win._after_first_frame

    def after_first_frame():
        first["places"] = _places(win)
        real_after()

    win._after_first_frame = after_first_frame
    win.resize(*size)
    win.show()
    qtbot.waitExposed(win)
    qtbot.waitUntil(lambda: not win.first_frame_pending())
    qtbot.wait(1)
    return win, first.get("places"), len(arranged)


@pytest.mark.parametrize("size", [(1280, 760), (1600, 1000)])
def test_the_first_frame_is_arranged_as_the_settled_window(qtbot, settings, tmp_path, monkeypatch, size):
    win, first, arranged = _shown(qtbot, settings, size, monkeypatch=monkeypatch)
    settled = _places(win)
    assert win.mesh_view is win.docks["mesh"].widget() and win.strip_view is win.docks["strip"].widget()
    # the placeholders gave the first arrangement the mesh view's size hint (its width is what the
    # arrangement takes), so that arrangement is the last one
    assert win.docks["mesh"].widget().sizeHint().width() == mw.placeholder_hint("mesh").width()
    assert first == settled
    assert arranged == 1
    # and it is the arrangement of a window whose views were there before its first frame
    other = QtCore.QSettings(str(tmp_path / "early.ini"), QtCore.QSettings.Format.IniFormat)
    early, _, _ = _shown(qtbot, other, size, early=True)
    assert _places(early) == settled


def test_the_placeholders_say_the_views_size_hints(qtbot):
    """What main_window estimates of the views it has not built is what they say once built."""
    doc = Document(level=6, throttle_ms=0)
    from fourtle.gui.views.mesh_view import MeshView
    from fourtle.gui.views.strip_view import StripView

    for name, cls in (("mesh", MeshView), ("strip", StripView)):
        view = cls(doc)
        qtbot.addWidget(view)
        assert view.sizeHint().width() == mw.placeholder_hint(name).width(), name
        placeholder = mw.Placeholder(mw.placeholder_hint(name))
        qtbot.addWidget(placeholder)
        assert placeholder.sizeHint() == mw.placeholder_hint(name)
    assert mw.Placeholder().sizeHint() == QtCore.QSize(-1, -1)  # the views behind tabs: no hint


def test_a_restored_layout_is_arranged_again_once_the_views_are_in(qtbot, settings, monkeypatch):
    """Docks restored from the settings start from the saved sizes, not the placeholders' hints: a
    window of another size than the one saved is arranged at its first show and again with the views
    in (the settled window as before)."""
    win, _, _ = _shown(qtbot, settings, (1280, 760))
    win.save_settings()
    win.close()
    again, first, arranged = _shown(qtbot, settings, (1280, 720), monkeypatch=monkeypatch)
    assert again._default_start is False
    assert arranged == 2
    assert again.mesh_view is again.docks["mesh"].widget()


def test_the_views_are_painted_once_when_they_come_in(qtbot, settings):
    """A view put in a dock on the screen was painted twice (once in, once more after the dock's
    layout); the docks' updates wait for that layout, so the mesh view and the strip are painted once."""
    from fourtle.gui.app import FirstPaintProbe

    win = MainWindow(Document(level=6, throttle_ms=0), settings)
    qtbot.addWidget(win)
    paints: dict = {"mesh": 0, "strip": 0}

    class Count(QtCore.QObject):
        def eventFilter(self, obj, ev):  # noqa: N802
            if ev.type() == QtCore.QEvent.Type.Paint:
                for name in paints:
                    if obj is win.built_view(name):
                        paints[name] += 1
            return False

    count = Count()
    app = QtCore.QCoreApplication.instance()
    app.installEventFilter(count)
    probe = FirstPaintProbe(app, win)  # the frame that shows the views: its time is views_at
    try:
        win.resize(1280, 760)
        win.show()
        qtbot.waitExposed(win)
        qtbot.waitUntil(lambda: probe.views_at is not None)
    finally:
        app.removeEventFilter(count)
    assert paints == {"mesh": 1, "strip": 1}
