"""Start the window: ``fourtle`` with no command, and the offscreen window of ``shot``/``export``.

The one module that builds a :class:`~fourtle.gui.main_window.MainWindow`; the frame (``app``:
the application, its teardown and signals) does not import the window, so nothing below the
window depends on it.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile

from .app import QuitOnSignal, application, dispose_window, quiet_platform_notes, shutdown_application


def build_window(triangle=None, level: int = 6, settings=None):
    """A :class:`~fourtle.gui.main_window.MainWindow` on a new document (not shown)."""
    from .document import Document
    from .main_window import MainWindow

    doc = Document(triangle, level)
    win = MainWindow(doc, settings)
    doc.setParent(win)
    return win


@contextlib.contextmanager
def offscreen_window(triangle, level: int, size: tuple[int, int], *, session=None,
                     session_name: str = "session", select: int | None = None):
    """``(app, window)``: the real window shown offscreen, for pictures without a screen.

    It has fresh settings (the default layout, never the user's last session), then ``session``
    applied and class ``select`` highlighted if given; it is closed and deleted afterwards.
    """
    from PySide6 import QtCore, QtWidgets

    from ..core.errors import InvalidInputError

    if QtWidgets.QApplication.instance() is None:
        # a picture never needs a screen, and must not flash a window on one
        os.environ["QT_QPA_PLATFORM"] = "offscreen"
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
                from .actions.sessions import apply_session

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
            dispose_window(win)


def run_app(argv: list[str]) -> int:
    """Open the window and run the event loop; the exit status of the application.

    Quitting by the menu, by closing the window, or by SIGINT/SIGTERM all save the layout and
    exit 0; Qt is torn down before returning.
    """
    app = application(argv)
    win = build_window()
    quit_on_signal = QuitOnSignal(app, win)
    try:
        win.session_actions.ask_before_close = True  # only here: nothing else may wait for an answer
        win.show()
        win.help_actions.first_start()
        status = int(app.exec())
    finally:
        win.session_actions.ask_before_close = False  # the user has answered; tearing down asks nothing
        quit_on_signal.restore()
        dispose_window(win)
        shutdown_application()
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run_app(sys.argv[1:]))
