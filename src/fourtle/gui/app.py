"""The application and its lifecycle: one QApplication, a clean Qt teardown, SIGINT/SIGTERM as Quit.

PySide destroys a ``QApplication`` still alive at interpreter exit by visiting every Python
wrapper it knows, and pyqtgraph's graphics items then run Python overrides while Python is
being finalized: a segfault (status 139) *after* the work is done, in some runs only (DESIGN.md
pitfalls).  So nothing is left for that step: :func:`dispose_window` deletes a window at once
(a ``deleteLater`` outside an event loop would wait until exit), and :func:`shutdown_application`
deletes what is left and then the application, from an ``atexit`` hook, which Python runs
before PySide's own clean-up.
"""

from __future__ import annotations

import atexit
import contextlib
import gc
import signal
import socket
import sys
from typing import Iterator


#: version of the dock arrangement the window saves (QMainWindow.saveState); bump it when the docks change
#: (5: the class graph and comparison docks)
STATE_VERSION = 5


def application(argv: list[str] | None = None):
    """The running ``QApplication`` (created, with fourtle's names and pyqtgraph's options, if needed).

    The platform is whatever ``QT_QPA_PLATFORM`` says; :mod:`fourtle.gui.display` chooses it
    for the window, and pictures use ``offscreen``.
    """
    import pyqtgraph as pg
    from PySide6 import QtWidgets

    app = QtWidgets.QApplication.instance()
    if app is None:
        app = QtWidgets.QApplication(["fourtle", *(argv or [])])
        _register_shutdown()
        app.setStyle(icon_caching_style())
    app.setOrganizationName("fourtle")
    app.setApplicationName("fourtle")
    # no setApplicationDisplayName: once set, X11 and Wayland append it to every window title
    # ("fourtle — 4T-LE Explorer — T1 — fourtle"), and the title already starts with it
    # antialiasing makes million-face meshes many times slower to paint (DESIGN.md pitfalls)
    pg.setConfigOptions(antialias=False, foreground="k", background="w")
    return app


def icon_caching_style():
    """The platform's default style (a ``QProxyStyle`` of it) that makes the docks' title-bar icons once.

    Qt's styles build the close and float icons of a dock's title bar anew each time they are asked
    for (Fusion reads each of their sizes from its resources and probes the image plugins for it), and
    a ``QDockWidget`` asks on every layout of its title bar: ~250 k instructions a time, ~130 times in
    the window's start (38 M of its ~2 570 M, issue 20 item 8).  This style keeps the first answer
    for those two icons (the same icon: they depend on nothing else) and leaves everything else to
    the default style, so every pixel is the default style's.
    """
    from PySide6 import QtWidgets

    SP = QtWidgets.QStyle.StandardPixmap
    cached = (SP.SP_TitleBarCloseButton, SP.SP_TitleBarNormalButton)

    class IconCachingStyle(QtWidgets.QProxyStyle):
        def __init__(self):
            super().__init__()  # on the application's default style
            self._icons: dict = {}

        def standardIcon(self, standard, option=None, widget=None):  # noqa: N802 - Qt's name
            if standard not in cached:
                return super().standardIcon(standard, option, widget)
            icon = self._icons.get(standard)
            if icon is None:
                icon = self._icons[standard] = super().standardIcon(standard, option, widget)
            return icon

    return IconCachingStyle()


def quick_feature_checks() -> bool:
    """Make PySide's check of every module imported after it read the file, not the source lines.

    Once ``shiboken6`` is imported, PySide's import hook (``shibokensupport.feature``, for ``from
    __feature__ import snake_case``) asks of each module imported afterwards, once, whether its source
    mentions ``PySide6``, by ``inspect.getsource``: ``linecache`` reads and decodes the whole file
    into lines, which are kept for the rest of the process.  For the window's start that is ~250
    modules (pyqtgraph's, fourtle's, and the standard library's imported again there), ~55-90 ms of
    its ~1.4 s (issue 20 item 8).  This replaces that check (``_mod_uses_pyside``) with the same
    question asked of the file's bytes: the same answer for every module (``PySide6`` is ASCII, and
    an ASCII text is the same bytes in UTF-8 and every other source encoding Python reads; a module
    without a source file, a zip's, a builtin one, is asked PySide's own way), so the hook records
    the same thing for each module.  Once; a PySide without that check is left alone.  Whether it
    is in place.
    """
    import inspect

    import shiboken6  # noqa: F401  installs the hook and loads its module

    feature = sys.modules.get("shibokensupport.feature")
    original = getattr(feature, "_mod_uses_pyside", None)
    if original is None:
        return False
    if getattr(original, "fourtle_quick", False):
        return True
    code = getattr(original, "__code__", None)
    if code is None or "getsource" not in code.co_names or "PySide6" not in code.co_consts:
        return False  # another check than the one this stands for (checked on PySide 6.12): left alone

    def _mod_uses_pyside(module) -> bool:
        try:
            path = inspect.getsourcefile(module)
        except TypeError:  # a builtin module: no source (as inspect.getsource says)
            return False
        if path:
            try:
                with open(path, "rb") as f:
                    return b"PySide6" in f.read()
            except OSError:
                pass
        return original(module)

    _mod_uses_pyside.fourtle_quick = True
    feature._mod_uses_pyside = _mod_uses_pyside
    return True


# ================================================================================ teardown
def _flush_deletes() -> None:
    """Run every pending ``deleteLater`` now (outside an event loop Qt would keep them to exit)."""
    from PySide6 import QtCore

    QtCore.QCoreApplication.sendPostedEvents(None, QtCore.QEvent.Type.DeferredDelete)
    QtCore.QCoreApplication.processEvents()
    QtCore.QCoreApplication.sendPostedEvents(None, QtCore.QEvent.Type.DeferredDelete)
    gc.collect()


def stop_window(win) -> None:
    """Stop everything of ``win`` that runs by itself: the level animation and the workers."""
    import shiboken6

    if not shiboken6.isValid(win):
        return
    built = getattr(win, "built_view", None)  # a view not built yet (MainWindow.LazyView) has nothing to stop
    mesh_view = built("mesh") if callable(built) else getattr(win, "mesh_view", None)
    if mesh_view is not None and shiboken6.isValid(mesh_view):
        mesh_view.set_playing(False)
    docks = {"atlas_view": "atlas", "audit_panel": "audit", "mesh_workspace": "workspace",
             "comparison_view": "comparison", "class_graph_view": "graph"}
    for name, dock in docks.items():
        view = built(dock) if callable(built) else getattr(win, name, None)
        if view is not None and shiboken6.isValid(view) and callable(getattr(view, "shutdown", None)):
            view.shutdown()


def dispose_window(win) -> None:
    """Close ``win`` (its settings are saved as File > Quit saves them) and delete it now."""
    import shiboken6

    if not shiboken6.isValid(win):
        return
    stop_window(win)
    if win.isVisible():
        win.close()
    win.deleteLater()
    _flush_deletes()


def shutdown_application() -> None:
    """Delete every window, pyqtgraph's stray items and the ``QApplication``, while Python runs.

    Called when the event loop has ended (``run_app``) and at exit (``atexit``, which runs
    before PySide's clean-up).  After it nothing of Qt is left for interpreter finalization.
    """
    import shiboken6
    from PySide6 import QtWidgets

    from .worker import BackgroundJob

    app = QtWidgets.QApplication.instance()
    if app is None:
        return
    BackgroundJob.release_all()
    # fourtle's windows (main windows on a document); not imported, the frame never imports them
    for w in app.topLevelWidgets():
        if isinstance(w, QtWidgets.QMainWindow) and hasattr(w, "doc"):
            dispose_window(w)
    # what has no parent is left: pyqtgraph's view-box menus, dialogs, ...
    for w in app.topLevelWidgets():
        if shiboken6.isValid(w) and w.parent() is None:
            w.close()
            w.deleteLater()
    _flush_deletes()
    # graphics items in no scene belong to their Python wrappers; delete them now, while their
    # Python overrides can still run
    for o in gc.get_objects():
        try:
            stray = (isinstance(o, QtWidgets.QGraphicsItem) and shiboken6.isValid(o)
                     and o.scene() is None and o.parentItem() is None)
        except (RuntimeError, ReferenceError):  # a wrapper whose C++ object has just gone
            continue
        if stray:
            shiboken6.delete(o)
    _flush_deletes()
    with contextlib.suppress(Exception):
        app.clipboard().clear()
    app.shutdown()  # PySide6: deletes the application now; a new one may be created afterwards
    gc.collect()


_shutdown_registered = False


def _register_shutdown() -> None:
    global _shutdown_registered
    if not _shutdown_registered:
        _shutdown_registered = True
        atexit.register(shutdown_application)


# ================================================================================ pictures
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


# ================================================================================ start-up probe
#: ``FOURTLE_STARTUP_PROBE=1``: the window prints ``fourtle-first-paint <time.monotonic()> <cpu_accounting()>``
#: on stderr once its first frame is painted, and ``fourtle-views-drawn <…>`` once the frame that
#: shows the views built after it (``MainWindow.AFTER_FIRST_FRAME``: the mesh, the strip) is painted
#: (``=quit``: and then quits, as File > Quit); benchmarks/bench_startup.py
PROBE_ENV = "FOURTLE_STARTUP_PROBE"


class FirstPaintProbe:
    """Notes the end of the window's first painted frame, and of the frame with every view in front.

    An application-wide event filter sees the first ``Paint`` event of a widget of ``win``; the
    rest of that frame (every other widget, then the flush to the screen) is painted in the same
    pass of the event loop, so a zero timer started there runs once the frame is on the screen.
    A window that builds views after its first frame (``first_frame_pending()``, the signal
    ``firstFrameFilled``) is watched the same way once they are built: the next ``Paint`` is the
    frame that shows them.  ``time.monotonic()`` is the system's monotonic clock, the one the
    benchmark started from.
    """

    def __init__(self, app, win, quit_after: bool = False):
        from PySide6 import QtCore, QtWidgets

        class _Filter(QtCore.QObject):
            def eventFilter(inner, obj, ev):  # noqa: N802, N805
                if ev.type() == QtCore.QEvent.Type.Paint and not self.painted:
                    widget = obj if isinstance(obj, QtWidgets.QWidget) else None
                    if widget is not None and widget.window() is win:
                        self.painted = True
                        QtCore.QTimer.singleShot(0, self._report)
                return False

        self.app, self.win, self.quit_after = app, win, quit_after
        self.painted = False
        self.at: float | None = None
        self.views_at: float | None = None
        self._line = "fourtle-first-paint"
        self._filter = _Filter()
        app.installEventFilter(self._filter)

    def _report(self) -> None:
        import time

        at = time.monotonic()
        self.app.removeEventFilter(self._filter)
        print(f"{self._line} {at:.6f} {cpu_accounting()}", file=sys.stderr, flush=True)
        if self.at is None:
            self.at = at
            pending = getattr(self.win, "first_frame_pending", None)
            if callable(pending) and pending():
                self.win.firstFrameFilled.connect(self._views_built)
                return
        else:
            self.views_at = at
        if self.quit_after:
            self.win.close()
            self.app.quit()

    def _views_built(self) -> None:
        """The views after the first frame are built: the next frame shows them."""
        self.win.firstFrameFilled.disconnect(self._views_built)
        self._line, self.painted = "fourtle-views-drawn", False
        self.app.installEventFilter(self._filter)


def cpu_accounting() -> str:
    """``cpu=S main=S queued=S``: the seconds of CPU this process has had (every thread), its main
    thread's, and how long its main thread waited, ready to run, for a core (Linux's
    ``/proc/self/task/<pid>/schedstat``); the probe prints them beside its time, so the benchmark
    splits a start's wall time into the main thread's work, its wait for a core (other processes: the
    load) and the rest, the time it slept (a blocking wait: the X server, a lock, a file, a timer)."""
    import os

    t = os.times()
    out = f"cpu={t.user + t.system:.3f}"
    try:
        with open(f"/proc/self/task/{os.getpid()}/schedstat") as f:
            run_ns, queued_ns = (int(v) for v in f.read().split()[:2])
    except (OSError, ValueError):  # (no schedstat: a kernel without CONFIG_SCHED_INFO, a sandbox)
        return out
    return f"{out} main={run_ns / 1e9:.3f} queued={queued_ns / 1e9:.3f}"


def startup_probe(app, win):
    """The :class:`FirstPaintProbe` ``FOURTLE_STARTUP_PROBE`` asks for, else None."""
    import os

    value = os.environ.get(PROBE_ENV, "")
    if not value or value == "0":
        return None
    return FirstPaintProbe(app, win, quit_after=value == "quit")


# ================================================================================ the window
class QuitOnSignal:
    """SIGINT and SIGTERM close the window as File > Quit does (layout saved), then quit.

    They never ask about unsaved work (nobody may be there to answer): the window's
    ``quit_without_asking(reason)``, if it has one, keeps that work for the next start first.

    Python runs a signal handler only between bytecodes, and none run while Qt waits for
    events; the C-level handler writes the signal number to a socket (``signal.set_wakeup_fd``)
    that a ``QSocketNotifier`` watches, so the event loop wakes up and Python gets to run.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, app, win):
        from PySide6 import QtCore

        self.app, self.win = app, win
        self.received: int | None = None
        self._read, self._write = socket.socketpair()
        for s in (self._read, self._write):
            s.setblocking(False)
        self._old_fd = signal.set_wakeup_fd(self._write.fileno(), warn_on_full_buffer=False)
        self._old = {s: signal.signal(s, self._handle) for s in self.SIGNALS}
        self._notifier = QtCore.QSocketNotifier(self._read.fileno(), QtCore.QSocketNotifier.Type.Read)
        self._notifier.activated.connect(self._drain)

    def _drain(self, *_):
        with contextlib.suppress(OSError):
            while self._read.recv(64):
                pass

    def _handle(self, signum, _frame):
        from PySide6 import QtCore

        # Python runs this between any two bytecodes, also inside a paint event of a view: closing
        # the window there destroyed its native window mid-paint, and Qt then flushed a backing
        # store that had no handle ("QBackingStore::flush() called for QWidgetWindow … which does
        # not have a handle", seen under load).  Quit from the event loop instead.
        self.received = signum
        QtCore.QTimer.singleShot(0, self._quit)

    def _quit(self) -> None:
        from PySide6 import QtWidgets

        keep = getattr(self.win, "quit_without_asking", None)
        if callable(keep) and self.received is not None:
            keep(signal.Signals(self.received).name)
        for w in self.app.topLevelWidgets():  # a modal dialog's own event loop would keep running
            if isinstance(w, QtWidgets.QDialog) and w.isVisible():
                w.reject()
        self.win.close()  # closeEvent saves the layout, as File > Quit does
        self.app.quit()

    def restore(self) -> None:
        self._notifier.setEnabled(False)
        self._notifier.deleteLater()
        signal.set_wakeup_fd(self._old_fd)
        for s, h in self._old.items():
            signal.signal(s, h)
        self._read.close()
        self._write.close()
