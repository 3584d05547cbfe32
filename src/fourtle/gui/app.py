"""Start the desktop application: ``fourtle`` with no arguments."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile
from typing import Iterator


def _ensure_platform() -> None:
    """Fall back to offscreen rendering when there is no display (SSH, CI, containers)."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")


def application(argv: list[str] | None = None):
    """The running ``QApplication`` (created, with fourtle's names and pyqtgraph's options, if needed)."""
    _ensure_platform()
    import pyqtgraph as pg
    from PySide6 import QtWidgets

    app = QtWidgets.QApplication.instance()
    if app is None:
        app = QtWidgets.QApplication(["fourtle", *(argv or [])])
    app.setOrganizationName("fourtle")
    app.setApplicationName("fourtle")
    app.setApplicationDisplayName("fourtle")
    # antialiasing makes million-face meshes many times slower to paint (DESIGN.md pitfalls)
    pg.setConfigOptions(antialias=False, foreground="k", background="w")
    return app


def build_window(triangle=None, level: int = 6, settings=None):
    """A :class:`~fourtle.gui.main_window.MainWindow` on a new document (not shown)."""
    from .document import Document
    from .main_window import MainWindow

    doc = Document(triangle, level)
    win = MainWindow(doc, settings)
    doc.setParent(win)
    return win


#: what the offscreen platform says about itself on every window: not news for a user
_PLATFORM_NOTES = ("This plugin does not support propagateSizeHints()",)


@contextlib.contextmanager
def quiet_platform_notes() -> Iterator[None]:
    """Keep Qt's notes about the offscreen platform off stderr; every other message goes on."""
    from PySide6 import QtCore

    previous = None

    def handler(mode, context, message):
        if message in _PLATFORM_NOTES:
            return
        if callable(previous):
            previous(mode, context, message)
        else:
            sys.stderr.write(message + "\n")

    previous = QtCore.qInstallMessageHandler(handler)
    try:
        yield
    finally:
        QtCore.qInstallMessageHandler(previous)


@contextlib.contextmanager
def offscreen_window(triangle, level: int, size: tuple[int, int], *, session=None,
                     session_name: str = "session", select: int | None = None):
    """``(app, window)``: the real window shown offscreen, for pictures without a screen.

    It has fresh settings (the default layout, never the user's last session), then ``session``
    applied and class ``select`` highlighted if given; it is closed afterwards.
    """
    # a picture never needs a screen, and must not flash a window on one
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from PySide6 import QtCore

    from ..core.errors import InvalidInputError

    app = application()
    with tempfile.TemporaryDirectory() as tmp, quiet_platform_notes():
        settings = QtCore.QSettings(os.path.join(tmp, "fourtle.ini"), QtCore.QSettings.Format.IniFormat)
        win = build_window(triangle, level, settings)
        try:
            win.resize(*size)
            win.show()
            for _ in range(3):
                app.processEvents()
            if session is not None:
                from .session_actions import apply_session

                apply_session(win, session, name=session_name)
                app.processEvents()
            if select is not None:
                K = win.doc.analysis.K
                if not 0 <= select < K:
                    raise InvalidInputError(f"--select {select}: the triangle has classes t0 … t{K - 1}.")
                win.doc.select(select)
                app.processEvents()
            yield app, win
        finally:
            win.mesh_view.set_playing(False)
            win.close()
            win.deleteLater()
            app.processEvents()


def run_app(argv: list[str]) -> int:
    """Open the window and run the event loop; the exit status of the application."""
    app = application(argv)
    win = build_window()
    win.show()
    return int(app.exec())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run_app(sys.argv[1:]))
