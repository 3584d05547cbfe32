"""Start the desktop application: ``fourtle`` with no arguments."""

from __future__ import annotations

import os
import sys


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


def run_app(argv: list[str]) -> int:
    """Open the window and run the event loop; the exit status of the application."""
    app = application(argv)
    win = build_window()
    win.show()
    return int(app.exec())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run_app(sys.argv[1:]))
