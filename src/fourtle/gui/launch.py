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

from .app import QuitOnSignal, application, dispose_window, quiet_platform_notes, shutdown_application, startup_probe


def build_window(triangle=None, level: int = 6, settings=None, restore_session: bool = True, partition=None):
    """A :class:`~fourtle.gui.main_window.MainWindow` on a new document (not shown), under
    ``partition`` (a :class:`~fourtle.core.partition.Partition` or its name; 4T-LE when None);
    with ``restore_session`` false the last session is not reopened over it."""
    from .document import Document
    from .main_window import MainWindow

    doc = Document(triangle, level, partition=partition)
    win = MainWindow(doc, settings, restore_session=restore_session)
    doc.setParent(win)
    return win


@contextlib.contextmanager
def offscreen_window(triangle, level: int, size: tuple[int, int], *, session=None,
                     session_name: str = "session", select: int | None = None, partition=None):
    """``(app, window)``: the real window shown offscreen, for pictures without a screen.

    It has fresh settings (the default layout, never the user's last session), then ``session``
    applied and class ``select`` highlighted if given, under ``partition`` if given (else the
    session's, else 4T-LE); it is closed and deleted afterwards.
    """
    from PySide6 import QtCore, QtWidgets

    from ..core.errors import InvalidInputError

    if QtWidgets.QApplication.instance() is None:
        # a picture never needs a screen, and must not flash a window on one
        os.environ["QT_QPA_PLATFORM"] = "offscreen"
    app = application()
    with tempfile.TemporaryDirectory() as tmp, quiet_platform_notes():
        settings = QtCore.QSettings(os.path.join(tmp, "fourtle.ini"), QtCore.QSettings.Format.IniFormat)
        win = build_window(triangle, level, settings, partition=partition if session is None else None)
        try:
            win.resize(*size)
            win.show()
            for _ in range(3):
                app.processEvents()
            if session is not None:
                from .actions.sessions import apply_session

                apply_session(win, session, name=session_name)
                if partition is not None:
                    win.doc.set_partition(partition)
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


def run_app(argv: list[str], start=None) -> int:
    """Open the window (on ``start``, a :class:`fourtle.commands.start.Start`, if given) and run
    the event loop; the exit status of the application.

    Quitting by the menu, by closing the window, or by SIGINT/SIGTERM all save the layout and
    exit 0; Qt is torn down before returning.  A session that the window refuses (checked
    before it is shown) raises its :class:`~fourtle.core.errors.FourtleError`, and no window
    was shown.
    """
    from . import fit

    app = application(argv)
    named = start is not None and start.named
    level = start.level if start is not None and start.level is not None and start.session is None else 6
    partition = start.partition if start is not None else None
    win = build_window(start.triangle if start is not None else None, level, restore_session=not named,
                       partition=partition)
    try:
        if start is not None and start.session is not None:
            from .actions.sessions import apply_session

            apply_session(win, start.session, name=start.session_path, undoable=False)
            if start.level is not None and start.level != win.doc.level:
                win.doc.set_level(start.level)  # a level is a view of the session, not an edit
            if partition is not None:
                win.doc.set_partition(partition)  # like the level: a view of the session
            win.session_actions.path = start.session_path
            win.session_actions.remember(start.session_path)
            win.session_actions.mark_saved()
        elif partition is not None and win.doc.partition.key != partition.key:
            # the last session came back under its own partition: the one named is shown, and
            # what the user named to start with is no unsaved work (as --level with a session)
            win.doc.set_partition(partition)
            win.session_actions.mark_saved()
    except BaseException:
        dispose_window(win)
        shutdown_application()
        raise
    quit_on_signal = QuitOnSignal(app, win)
    try:
        win.session_actions.ask_before_close = True  # only here: nothing else may wait for an answer
        if start is not None and start.mesh is not None:
            _open_mesh(win, start.mesh, start.mesh_level)
        report = fit.report_requested()
        if report:
            fit.report_when_ready(win, report, start.mesh_level if start is not None and start.mesh else None)
        probe = startup_probe(app, win)  # noqa: F841  kept alive while the loop runs
        win.show()
        win.help_actions.first_start()
        status = int(app.exec())
    finally:
        win.session_actions.ask_before_close = False  # the user has answered; tearing down asks nothing
        quit_on_signal.restore()
        dispose_window(win)
        shutdown_application()
    return status


def _open_mesh(win, path: str, level: int) -> None:
    """Open ``path`` in the Mesh workspace as File > Open mesh does, then go to ``level``."""
    ws = win.mesh_workspace
    if level:
        def at_level(_path: str) -> None:
            ws.meshOpened.disconnect(at_level)
            ws.set_level(level)

        ws.meshOpened.connect(at_level)
    win.mesh_actions.open_mesh(path)
    win.session_actions.started_on(path)  # what the user named is no unsaved work


if __name__ == "__main__":  # pragma: no cover
    sys.exit(run_app(sys.argv[1:]))
