"""Background computations for the views: a Python thread that never touches Qt.

The worker runs ``fn(progress, cancel)`` in a plain ``threading.Thread`` and only puts plain
values on a queue; a timer in the GUI thread takes them off and emits the job's signals there.
Earlier the job was a ``QThread`` emitting its signals from the worker, and the test suite
deadlocked now and then (the worker waiting for the GIL inside numpy while the GUI thread, inside
a Qt call building widgets, waited too): with no Qt call in the worker that cannot happen.
"""

from __future__ import annotations

import atexit
import queue
import threading
from typing import Any, Callable

from PySide6 import QtCore, QtWidgets

from ..core.atlas import ComputationCancelled
from ..core.errors import FourtleError

ProgressFn = Callable[[float], None]
CancelFn = Callable[[], bool]


class BackgroundJob(QtCore.QObject):
    """Run ``fn(progress, cancel)`` in a thread; results come back as signals in the GUI thread.

    Jobs have no Qt parent and are kept alive here until they have reported, so a view that is
    closed mid-computation only cancels its job.
    """

    progressed = QtCore.Signal(float)
    succeeded = QtCore.Signal(object)
    cancelled = QtCore.Signal()
    failed = QtCore.Signal(str)

    #: how often the GUI thread looks for news from the worker
    POLL_MS = 15
    _alive: set["BackgroundJob"] = set()

    def __init__(self, fn: Callable[[ProgressFn, CancelFn], Any]):
        super().__init__()
        self._fn = fn
        self._cancel = threading.Event()
        self._events: queue.SimpleQueue = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._run, name="fourtle-job", daemon=True)
        self._timer = QtCore.QTimer(self)
        self._timer.setInterval(self.POLL_MS)
        self._timer.timeout.connect(self._deliver)
        self._slots: tuple = ()
        BackgroundJob._alive.add(self)

    def attach(self, owner: QtCore.QObject, *, progressed, succeeded, cancelled, failed) -> None:
        """Connect ``owner``'s slots to the job's signals; the job is cancelled with ``owner``, and
        nothing reaches an owner that is gone (a result already on its way is dropped: its slots
        would touch deleted widgets)."""
        self._slots = ((self.progressed, progressed), (self.succeeded, succeeded),
                       (self.cancelled, cancelled), (self.failed, failed))
        for sig, slot in self._slots:
            sig.connect(slot)
        owner.destroyed.connect(self.detach)

    def detach(self, *_) -> None:
        """Cancel the job and disconnect the owner's slots: nothing more reaches the owner."""
        self.cancel()
        for sig, _slot in self._slots:
            # every slot at once: one job has one owner, and a bound method of an owner already
            # deleted cannot be named to disconnect it
            try:
                sig.disconnect()
            except (RuntimeError, TypeError, SystemError):
                pass
        self._slots = ()

    def start(self) -> None:
        """Start the worker; a job cancelled before it started never runs and is released."""
        if self._cancel.is_set():
            BackgroundJob._alive.discard(self)
            return
        self._thread.start()
        self._timer.start()

    def cancel(self) -> None:
        self._cancel.set()

    @property
    def is_cancelled(self) -> bool:
        return self._cancel.is_set()

    def isRunning(self) -> bool:  # noqa: N802 - the QThread name the views used
        return self._thread.is_alive()

    def wait(self, timeout_ms: int | None = None) -> bool:
        """Join the worker thread; True when it has ended."""
        if self._thread.ident is not None:
            self._thread.join(None if timeout_ms is None else timeout_ms / 1000)
        return not self._thread.is_alive()

    def _run(self) -> None:  # the worker thread: plain Python only, no Qt
        put = self._events.put
        try:
            result = self._fn(lambda f: put(("progress", float(f))), self._cancel.is_set)
        except Exception as e:  # noqa: BLE001 - reported to the user, not swallowed
            if isinstance(e, ComputationCancelled):
                put(("cancelled", None))
            elif isinstance(e, FourtleError):
                put(("failed", str(e)))
            else:
                put(("failed", f"{type(e).__name__}: {e}"))
            return
        put(("cancelled", None) if self._cancel.is_set() else ("succeeded", result))

    def _deliver(self) -> None:  # the GUI thread
        while True:
            try:
                kind, value = self._events.get_nowait()
            except queue.Empty:
                return
            if kind == "progress":
                self.progressed.emit(value)
                continue
            self._timer.stop()
            self._thread.join()
            if kind == "succeeded":
                self.succeeded.emit(value)
            elif kind == "cancelled":
                self.cancelled.emit()
            else:
                self.failed.emit(value)
            # released after this slot has returned: never delete an object inside its own signal
            QtCore.QTimer.singleShot(0, lambda job=self: BackgroundJob._alive.discard(job))
            return

    @classmethod
    def stop_all(cls, timeout_ms: int = 5000) -> None:
        """Cancel every running job and wait for it (at exit)."""
        for job in list(cls._alive):
            job.cancel()
        for job in list(cls._alive):
            job.wait(timeout_ms)


    @classmethod
    def release_all(cls, timeout_ms: int = 5000) -> None:
        """Stop every job and delete it and its timer now (before the application goes)."""
        cls.stop_all(timeout_ms)
        for job in list(cls._alive):
            job._timer.stop()
            job.deleteLater()
        cls._alive.clear()


atexit.register(BackgroundJob.stop_all)


def while_alive(owner):
    """A decorator of slots that do nothing once ``owner`` is deleted: Qt does not disconnect a
    lambda when its object goes, and a job that ends after its window (a picture taken while a
    mesh still opened) must reach nothing (the window's disposal detaches the job first:
    ``MeshWorkspace.shutdown``)."""
    import shiboken6

    def wrap(fn):
        def slot(*args):
            if shiboken6.isValid(owner):
                fn(*args)
        return slot
    return wrap


def wait_for(predicate: Callable[[], bool], timeout_ms: int) -> bool:
    """Run the event loop until ``predicate()`` is true or ``timeout_ms`` passed."""
    timer = QtCore.QElapsedTimer()
    timer.start()
    app = QtWidgets.QApplication.instance()
    while not predicate():
        if timer.elapsed() > timeout_ms:
            return False
        app.processEvents(QtCore.QEventLoop.ProcessEventsFlag.AllEvents, 20)
        QtCore.QThread.msleep(2)  # yield to the worker between event batches
    return True
