"""File > Open session…, Save session, Save session as…, Open Recent, the last session at start,
and the question on quit.

A session (:mod:`fourtle.io.session`) holds the exact vertices, the level, the partition, the selected class,
the mesh file of the Mesh workspace, the views' options and the window arrangement.  Opening one
checks everything first -- the file (``load_session``), the view options, the arrangement, and
that the document can analyse the triangle at that level -- and only then changes the window,
its triangle as one undo step; a bad file is reported and changes nothing.  Saving is atomic.

**Unsaved** means: the *work* a session would save now -- the triangle, the level, the partition,
the selected class and the mesh file -- differs from what was last saved or opened (or, with neither, from
what the window started with).  Going back by hand or by undo to the saved state is saved again;
a level or partition change (not an undo step) is unsaved.  The view options and the arrangement are not work:
they are kept in the window's settings at every close anyway, and asking about a moved dock would
teach users to answer without reading.  The window title's "*" follows :meth:`SessionActions.modified`.

Closing the window (File > Quit, Ctrl+Q, its close button) with unsaved work asks Save / Discard
/ Cancel (:func:`ask_unsaved`, replaced in tests) when :attr:`SessionActions.ask_before_close` is
on -- only the interactive ``fourtle`` turns it on, so pictures, exports, tests and scripts never
wait on a question.  Save is File > Save session (a cancelled file dialog cancels the quit).
SIGINT/SIGTERM never ask: unsaved work goes to a recovery session beside the settings file
(:meth:`SessionActions.quit_without_asking`), which the next start shows again, unsaved, and says so.

QSettings group ``Sessions``: ``recent`` (a JSON list of paths, newest first, at most
:data:`MAX_RECENT`; missing files are pruned when the menu opens), ``last`` (the session last
opened or saved, whose triangle, level, mesh and options come back at the next start; the
arrangement comes from the window's own settings, which are newer) and ``recovery`` /
``recoveryReason`` (the session a signal saved, until the next start has shown it).

The dialogs are module functions (:func:`ask_open_path`, :func:`ask_save_path`,
:func:`ask_unsaved`) that tests replace; :func:`open_session_file` and :func:`save_session_file` take a path.
"""

from __future__ import annotations

import contextlib
import json
import os
import struct
import sys
from typing import TYPE_CHECKING, Any, Mapping

from PySide6 import QtCore, QtGui, QtWidgets

from ...core.errors import FourtleError
from .export import find_menu

if TYPE_CHECKING:
    from ...io.session import Session, SessionError

MAX_RECENT = 8
SESSION_FILTER = "fourtle sessions (*.fourtle.json *.json);;All files (*)"
SETTINGS_GROUP = "Sessions"
#: QMainWindow.saveState() starts with this marker, then the state version (big-endian int32)
_STATE_MARKER = b"\x00\x00\x00\xff"


def _io():
    """:mod:`fourtle.io.session`, imported when a session is first read, written or compared, not
    when the window starts (issue 20 item 8)."""
    from ...io import session

    return session


# io.session's functions as this module's own names (what it always offered, what a test may replace),
# each importing io.session when first called
def load_session(*args, **kwargs):
    return _io().load_session(*args, **kwargs)


def save_session(*args, **kwargs):
    return _io().save_session(*args, **kwargs)


def mesh_path(*args, **kwargs):
    return _io().mesh_path(*args, **kwargs)


def encode_window_state(*args, **kwargs):
    return _io().encode_window_state(*args, **kwargs)


def decode_window_state(*args, **kwargs):
    return _io().decode_window_state(*args, **kwargs)


def __getattr__(name: str):
    if name in ("Session", "SessionError"):  # io.session's classes, as this module offered them
        return getattr(_io(), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ================================================================================ view options
def view_options(window) -> dict[str, dict[str, Any]]:
    """What the views let the user choose, as plain JSON."""
    return {
        "mesh": {"true_shape": window.mesh_view.true_shape.isChecked()},
        "evolution": {"zoom_to_orbit": window.evolution_view.zoom.isChecked()},
        "editor": {"snap": bool(window.editor.snap), "grid_step": float(window.editor.grid_step)},
    }


def _options_problem(options: Mapping[str, Any]) -> str | None:
    """Why hand-edited view options cannot be applied; unknown keys are ignored (newer files)."""
    from ..views.editor import GRID_STEPS

    bools = {("mesh", "true_shape"), ("evolution", "zoom_to_orbit"), ("editor", "snap")}
    for section, values in options.items():
        if section in ("mesh", "evolution", "editor") and not isinstance(values, Mapping):
            return f"\"view_options.{section}\" must be a JSON object"
    for section, key in bools:
        v = options.get(section, {}).get(key)
        if v is not None and not isinstance(v, bool):
            return f"\"view_options.{section}.{key}\" must be true or false, found {v!r}"
    step = options.get("editor", {}).get("grid_step")
    if step is not None and (isinstance(step, bool) or not isinstance(step, (int, float))
                             or not any(abs(step - s) < 1e-12 for s in GRID_STEPS)):
        steps = ", ".join(f"{s:g}" for s in GRID_STEPS)
        return f"\"view_options.editor.grid_step\" must be one of {steps}, found {step!r}"
    return None


def _apply_view_options(window, options: Mapping[str, Any]) -> None:
    from ..views.editor import GRID_STEPS

    mesh, evo, ed = (options.get(k, {}) for k in ("mesh", "evolution", "editor"))
    if "true_shape" in mesh:
        window.mesh_view.true_shape.setChecked(mesh["true_shape"])
    if "zoom_to_orbit" in evo:
        window.evolution_view.zoom.setChecked(evo["zoom_to_orbit"])
    if "snap" in ed or "grid_step" in ed:
        step = ed.get("grid_step", window.editor.grid_step)
        step = min(GRID_STEPS, key=lambda s: abs(s - step))  # the very float the editor offers
        window.editor.set_snap(ed.get("snap", window.editor.snap), step)


# ================================================================================ state <-> session
def _state_version() -> int:
    from ..app import STATE_VERSION

    return STATE_VERSION


def current_session(window) -> Session:
    """The window as a session: the document, the views' options, the arrangement."""
    doc = window.doc
    state = encode_window_state(bytes(window.saveState(_state_version())))
    return _io().Session(doc.triangle, doc.level, view_options(window), state,
                   doc.selected if doc.selected >= 0 else None, _mesh_of(window), _steps_of(window),
                   _partition_of(window))


def _partition_of(window) -> str:
    p = getattr(window.doc, "partition", None)
    return p.key if p is not None else "4t-le"


def _built_workspace(window):
    """The window's Mesh workspace if it is built, else None: the main window builds it when its
    dock is first shown or it is asked for (MainWindow.lazy_view); not built is no mesh open."""
    built = getattr(window, "built_view", None)
    return built("workspace") if callable(built) else getattr(window, "mesh_workspace", None)


def _steps_of(window) -> tuple:
    """The elements marked at each local refinement step of the workspace's mesh (a session's
    own while it is being replayed)."""
    sessions = getattr(window, "session_actions", None)
    if getattr(sessions, "pending_mesh", None):
        return sessions.pending_steps
    state = getattr(_built_workspace(window), "state", None)
    return tuple(tuple(int(i) for i in ids) for ids in state.marks) if state is not None else ()


def _mesh_of(window) -> str | None:
    """The mesh file a session of ``window`` names: the workspace's, or the one a session is
    opening in the worker."""
    sessions = getattr(window, "session_actions", None)
    pending = getattr(sessions, "pending_mesh", None)
    if pending:
        return pending
    workspace = _built_workspace(window)
    mesh = workspace.path if workspace is not None else None
    return os.path.abspath(mesh) if mesh else None


def work_of(window) -> tuple:
    """What of ``window`` counts as work, to compare with what was saved: the triangle (exact
    vertices, edges and name), the level, the selected class, the mesh (its file and its
    local refinement: the workspace's state itself once a step is made, cheap to compare) and
    the partition's name."""
    doc = window.doc
    sessions = getattr(window, "session_actions", None)
    state = getattr(_built_workspace(window), "state", None)
    if getattr(sessions, "pending_mesh", None):
        steps = ("replaying", sessions.pending_steps)
    else:
        steps = state if state is not None and state.step > 0 else None
    return (doc.triangle, doc.level, doc.selected, (_mesh_of(window), steps), _partition_of(window))


def work_of_session(session: Session, path: str | None = None) -> tuple:
    """:func:`work_of` a window that shows ``session`` (read from ``path``)."""
    mesh = mesh_path(session, path)
    return (session.triangle, session.level, -1 if session.selected_class is None else session.selected_class,
            (os.path.abspath(mesh) if mesh else None, ("replaying", session.mesh_steps) if session.mesh_steps else None),
            session.partition)


def work_changes(before: tuple, now: tuple) -> list[str]:
    """The names of what differs between two :func:`work_of` tuples."""
    names = ("the triangle", "the level", "the selected class", "the mesh", "the partition")
    return [n for n, a, b in zip(names, before, now) if a != b]


def _arrangement(session: Session, fail) -> bytes | None:
    """The saved window state if this window can use it; ``None`` if it is from another layout."""
    if session.window_state is None:
        return None
    data = decode_window_state(session.window_state)
    if len(data) < 8 or data[:4] != _STATE_MARKER:
        raise fail("\"window_state\" is not a window arrangement saved by fourtle")
    if struct.unpack(">i", data[4:8])[0] != _state_version():
        return None  # a layout of another fourtle: keep this window's arrangement
    return data


def apply_session(window, session: Session, *, name: str = "session", arrangement: bool = True,
                  undoable: bool = True) -> list[str]:
    """Make ``window`` show ``session`` (one undo step), after checking it can.

    Raises :class:`SessionError` -- with nothing changed -- when the document refuses the
    triangle or the level, the selected class does not exist, or the options or the arrangement
    are nonsense.  Returns notes for the status bar (an arrangement that was not applied).
    """
    from ..document import MAX_LEVEL, analyze_for_window

    def fail(problem: str) -> SessionError:
        return _io().SessionError(f"Cannot open session {name}: {problem}.")

    doc = window.doc
    if session.level > MAX_LEVEL:
        raise fail(f"level {session.level} is beyond the window's finest level ({MAX_LEVEL})")
    problem = _options_problem(session.view_options)
    if problem:
        raise fail(problem)
    state = _arrangement(session, fail) if arrangement else None
    try:
        a = analyze_for_window(session.triangle, session.level, session.partition)
    except FourtleError as e:
        raise fail(f"the window cannot show its triangle: {str(e).rstrip('.')}") from None
    # a class beyond a capped search's first classes may be found by the worker's: not refused
    if session.selected_class is not None and session.selected_class >= a.K and getattr(a, "finite", True):
        raise fail(f"\"selected_class\" is {session.selected_class}, but the triangle has only "
                   f"{a.K} classes (t0 … t{a.K - 1})")

    # everything is checked: from here on nothing fails.  Only 4T-LE may refuse a triangle (a
    # needle of too many classes), so the partition comes first unless it is 4T-LE: then the
    # session's triangle, which 4T-LE takes, comes first
    partition = getattr(doc, "partition", None)
    to_4tle = session.partition == "4t-le"
    if partition is not None and not to_4tle:
        doc.set_partition(session.partition)
    if session.triangle != doc.triangle:
        doc.set_triangle(session.triangle, f"Open session {os.path.basename(name)}")
        if not undoable:
            doc.undo_stack.clear()
    if partition is not None and to_4tle:
        doc.set_partition(session.partition)
    doc.set_level(session.level)  # not an undo step (the document's rule)
    doc.select(-1 if session.selected_class is None else session.selected_class)
    _apply_view_options(window, session.view_options)
    notes = []
    if arrangement and session.window_state is not None:
        if state is None or not window.restoreState(QtCore.QByteArray(state), _state_version()):
            notes.append("its window arrangement is from another version of fourtle and was not applied")
        elif hasattr(window, "place_docks"):
            from .. import fit

            kind = fit.arrangement_for(window.size())
            if window.arrangement != kind:  # docks side by side from a larger window would not fit
                window.place_docks(kind)
                window._arrange()
                notes.append(f"its window arrangement was made for a window of another size, so the {kind} one "
                             "of this window is used")
    notes.extend(_reopen_mesh(window, session, name))
    return notes


def _reopen_mesh(window, session: Session, name: str) -> list[str]:
    """Open the session's mesh file in the Mesh workspace (read in the worker; a mesh that fails
    to read is reported by the workspace); a note when the file is gone."""
    actions = getattr(window, "mesh_actions", None)
    path = mesh_path(session, name if os.path.isfile(name) else None)
    if path is None or actions is None:
        return []
    if not os.path.isfile(path):
        return [f"its mesh file {path} is missing, so the Mesh workspace was left as it was"]
    workspace = window.mesh_workspace
    if workspace.path is not None and os.path.abspath(workspace.path) == os.path.abspath(path) \
            and _steps_of(window) == session.mesh_steps:
        return []
    if session.mesh_steps:
        window.statusBar().showMessage(f"Opening the mesh {os.path.basename(path)} and its {len(session.mesh_steps)} local "
                                       "refinement steps…", 4000)
        workspace.open_path(path, steps=session.mesh_steps)
    else:
        actions.open_mesh(path)
    sessions = getattr(window, "session_actions", None)
    if sessions is not None:  # the mesh is the session's while it is read in the worker
        sessions.pending_mesh = os.path.abspath(path)
        sessions.pending_steps = session.mesh_steps
    steps = f" and its {len(session.mesh_steps)} refinement steps" if session.mesh_steps else ""
    return [f"opening its mesh {os.path.basename(path)}{steps}"]


# ================================================================================ files
def save_session_file(window, path: str | os.PathLike) -> str:
    """Save the window as a session at ``path`` (atomically); the sentence for the status bar."""
    path = os.fspath(path)
    save_session(path, current_session(window))
    sessions = window.session_actions
    sessions.path = path
    sessions.remember(path)
    sessions.mark_saved()
    return f"Saved the session to {path}."


def open_session_file(window, path: str | os.PathLike) -> str:
    """Open the session at ``path`` in ``window``; :class:`SessionError` and no change if it is bad."""
    path = os.fspath(path)
    session = load_session(path)
    notes = apply_session(window, session, name=path)
    sessions = window.session_actions
    sessions.path = path
    sessions.remember(path)
    sessions.mark_saved()
    t = session.triangle
    under = "" if session.partition == "4t-le" else f", {window.doc.partition.label}"
    return (f"Opened the session {path}: {t.name or 'custom triangle'}{under}, level {session.level}"
            + "".join(f"; {n}" for n in notes) + ".")


def ask_open_path(window) -> str | None:
    """An open-file dialog; ``None`` when cancelled.  Replaced in tests."""
    path, _ = QtWidgets.QFileDialog.getOpenFileName(window, "Open session", _start_dir(window), SESSION_FILTER)
    return path or None


def ask_save_path(window) -> str | None:
    """A save-file dialog; ``None`` when cancelled.  Replaced in tests."""
    start = os.path.join(_start_dir(window), f"{window.doc.triangle.name or 'triangle'}.fourtle.json")
    path, _ = QtWidgets.QFileDialog.getSaveFileName(window, "Save session", start, SESSION_FILTER)
    return path or None


#: the answers of :func:`ask_unsaved`
SAVE, DISCARD, CANCEL = "save", "discard", "cancel"


def unsaved_text(window) -> str:
    """The question on quit: what is unsaved, and where Save would write it."""
    sessions = window.session_actions
    changed = work_changes(sessions.saved_work, work_of(window))
    what = ", ".join(changed[:-1]) + (" and " if len(changed) > 1 else "") + changed[-1] if changed else "the work"
    where = (f"Save writes it to {os.path.basename(sessions.path)}." if sessions.path
             else "Save asks for a session file.")
    last = window.settings.value(f"{SETTINGS_GROUP}/last", "", type=str)
    after = ("the next start shows the last saved session" if last
             else "the next start shows the paper's T1")
    return (f"The session has unsaved changes ({what}).\n\nSave them before quitting? {where} "
            f"Discard quits without saving; {after}.")


def ask_unsaved(window) -> str:
    """Save / Discard / Cancel before the window closes: :data:`SAVE`, :data:`DISCARD` or
    :data:`CANCEL` (also when the box is closed).  Replaced in tests."""
    B = QtWidgets.QMessageBox.StandardButton
    box = QtWidgets.QMessageBox(QtWidgets.QMessageBox.Icon.Warning, "Quit fourtle", unsaved_text(window),
                                B.Save | B.Discard | B.Cancel, window)
    box.setObjectName("unsavedBox")
    box.setDefaultButton(B.Save)
    box.setEscapeButton(B.Cancel)
    answer = box.exec()
    box.deleteLater()
    return {B.Save: SAVE, B.Discard: DISCARD}.get(B(answer), CANCEL)


def recovery_path(window) -> str:
    """Where a signal saves unsaved work: beside the window's settings file."""
    folder = os.path.dirname(os.path.abspath(window.settings.fileName()))
    return os.path.join(folder, "recovery.fourtle.json")


def _start_dir(window) -> str:
    current = window.session_actions.path
    if current and os.path.isdir(os.path.dirname(current)):
        return os.path.dirname(current)
    return os.path.expanduser("~")


# ================================================================================ the actions
class SessionActions(QtCore.QObject):
    """The session actions and recent files of one window (``window.session_actions``), and
    whether its work is saved (``modifiedChanged``)."""

    #: True when the work becomes unsaved, False when it is saved again
    modifiedChanged = QtCore.Signal(bool)

    def __init__(self, window):
        super().__init__(window)
        self.window = window
        self.path: str | None = None  # the session file the window was last saved to or opened from
        #: ask Save / Discard / Cancel when the window closes with unsaved work (the interactive
        #: ``fourtle`` turns it on; off, closing never waits for an answer)
        self.ask_before_close = False
        self.pending_mesh: str | None = None  # a session's mesh, while the worker reads it
        self.pending_steps: tuple = ()  # and its refinement steps, replayed there
        self.saved_work: tuple = work_of(window)  # what the session file holds (or the start)
        self._modified = False
        self._closing_without_asking = False
        self._build()
        doc = window.doc
        doc.changed.connect(self._update)
        doc.selectionChanged.connect(self._update)
        when_built = getattr(window, "when_built", None) or (lambda attr, f: f(getattr(window, attr, None)))
        when_built("mesh_workspace", self._connect_workspace)  # once built (MainWindow.lazy_view)

    def _connect_workspace(self, ws) -> None:
        if ws is not None:
            ws.meshOpened.connect(self._mesh_done)
            ws.failed.connect(self._mesh_done)
            ws.stepChanged.connect(self._update)  # a step made, undone or redone

    # ---------------------------------------------------------------- unsaved work
    def modified(self) -> bool:
        """Whether a session saved now would differ, in its work, from the one last saved or opened."""
        return work_of(self.window) != self.saved_work

    def mark_saved(self) -> None:
        """What the window shows now is what the session file holds."""
        self.saved_work = work_of(self.window)
        self.window.doc.undo_stack.setClean()  # for whoever reads the stack's own flag
        self._update()

    def started_on(self, mesh: str) -> None:
        """The window was started on ``mesh`` (``fourtle FILE``, ``--mesh``), which the workspace is
        reading: what the user named to start with is no unsaved work."""
        self.pending_mesh, self.pending_steps = os.path.abspath(mesh), ()
        self.mark_saved()

    def _mesh_done(self, *_):
        # the session's mesh has arrived: saved before it arrived, saved with it
        was_saved = self.pending_mesh is not None and not self.modified()
        self.pending_mesh, self.pending_steps = None, ()
        if was_saved:
            self.saved_work = work_of(self.window)
        self._update()

    def _update(self, *_):
        m = self.modified()
        if m != self._modified:
            self._modified = m
            self.modifiedChanged.emit(m)

    def confirm_close(self) -> bool:
        """Whether the window may close now: True unless the user cancels (or cancels saving)."""
        if self._closing_without_asking or not self.ask_before_close or not self.modified():
            return True
        answer = ask_unsaved(self.window)
        if self._closing_without_asking:  # a signal arrived while the question was open
            return True
        if answer == SAVE:
            return self.save()
        return answer == DISCARD

    def quit_without_asking(self, reason: str) -> str | None:
        """Close without the question (SIGINT/SIGTERM): unsaved work is saved to the recovery
        session, shown again at the next start; its path, or None when nothing was unsaved."""
        self._closing_without_asking = True
        if not self.modified():
            return None
        path = recovery_path(self.window)
        try:
            os.makedirs(os.path.dirname(path), exist_ok=True)  # the settings' folder, before their first sync
            save_session(path, current_session(self.window))
        except (FourtleError, OSError) as e:
            print(f"fourtle: {reason}: the unsaved work could not be kept: {e}", file=sys.stderr)
            return None
        s = self.window.settings
        s.setValue(f"{SETTINGS_GROUP}/recovery", path)
        s.setValue(f"{SETTINGS_GROUP}/recoveryReason", reason)
        s.sync()
        return path

    # ---------------------------------------------------------------- settings
    def recent_files(self) -> list[str]:
        """Recent sessions, newest first; a list the settings garbled reads as empty."""
        raw = self.window.settings.value(f"{SETTINGS_GROUP}/recent", "[]", type=str)
        try:
            paths = json.loads(raw)
        except (TypeError, ValueError):
            return []
        if not isinstance(paths, list):
            return []
        return [p for p in paths if isinstance(p, str) and p][:MAX_RECENT]

    def _set_recent(self, paths: list[str]) -> None:
        s = self.window.settings
        s.setValue(f"{SETTINGS_GROUP}/recent", json.dumps(paths[:MAX_RECENT]))
        s.sync()

    def remember(self, path: str) -> None:
        """``path`` goes to the top of the recent files and becomes the last session."""
        path = os.path.abspath(path)
        self._set_recent([path] + [p for p in self.recent_files() if p != path])
        self.window.settings.setValue(f"{SETTINGS_GROUP}/last", path)
        self.window.settings.sync()

    def prune_recent(self) -> list[str]:
        """Drop recent files that no longer exist; the ones left."""
        paths = self.recent_files()
        kept = [p for p in paths if os.path.isfile(p)]
        if kept != paths:
            self._set_recent(kept)
        return kept

    # ---------------------------------------------------------------- dialogs in front of functions
    def open_session(self, path: str | None = None) -> bool:
        path = path or ask_open_path(self.window)
        if not path:
            return False
        return self._run("Open session", lambda: open_session_file(self.window, path))

    def save(self) -> bool:
        if self.path is None:
            return self.save_as()
        return self._run("Save session", lambda: save_session_file(self.window, self.path))

    def save_as(self) -> bool:
        path = ask_save_path(self.window)
        if not path:
            return False
        return self._run("Save session", lambda: save_session_file(self.window, path))

    def _run(self, title: str, fn) -> bool:
        from .export import run_reported

        return run_reported(self.window, title, fn)

    def restore_recovery(self) -> str | None:
        """Show the work a signal saved at the last quit, unsaved, and say so; the message, if any."""
        s = self.window.settings
        path = s.value(f"{SETTINGS_GROUP}/recovery", "", type=str)
        if not path:
            return None
        reason = s.value(f"{SETTINGS_GROUP}/recoveryReason", "a signal", type=str)
        s.remove(f"{SETTINGS_GROUP}/recovery")
        s.remove(f"{SETTINGS_GROUP}/recoveryReason")
        s.sync()
        try:
            session = load_session(path)
            notes = apply_session(self.window, session, name=path, arrangement=False, undoable=False)
        except Exception as e:  # noqa: BLE001 - a bad recovery file must never stop the window from starting
            print(f"fourtle: the work recovered from {path} could not be shown: {e}", file=sys.stderr)
            return None
        last = s.value(f"{SETTINGS_GROUP}/last", "", type=str)
        self.path = last or None  # Save writes the user's own session file, not the recovery
        with contextlib.suppress(FourtleError):  # unsaved against the last saved session, else the start
            self.saved_work = work_of_session(load_session(last), last) if last else self.saved_work
        self._update()
        with contextlib.suppress(OSError):
            os.remove(path)  # the window holds it now; quitting asks about it again
        msg = (f"Recovered the unsaved changes (fourtle was stopped by {reason}), still unsaved: Ctrl+S "
               "saves them" + "".join(f"; {n}" for n in notes) + ".")
        self.window.statusBar().showMessage(msg, 20000)
        print(f"fourtle: {msg}", file=sys.stderr)
        return msg

    def restore_last(self) -> str | None:
        """Reopen the last session (not as an undo step), or the work a signal saved; the status
        message, if any."""
        recovered = self.restore_recovery()
        if recovered:
            return recovered
        last = self.window.settings.value(f"{SETTINGS_GROUP}/last", "", type=str)
        if not last:
            return None
        try:
            session = load_session(last)
            # the dock arrangement comes from the window's own settings, saved at its last close;
            # on a fresh document the session is where the history starts, not an undo step
            notes = apply_session(self.window, session, name=last, arrangement=False,
                                  undoable=self.window.doc.undo_stack.count() > 0)
        except Exception as e:  # noqa: BLE001 - a bad saved session must never stop the window from starting
            why = str(e) if isinstance(e, FourtleError) else f"{type(e).__name__}: {e}"
            msg = " ".join(f"The last session {last} could not be restored, so the default triangle "
                           f"is shown. {why}".split())
            self.window.statusBar().showMessage(msg, 15000)
            print(f"fourtle: {msg}", file=sys.stderr)
            return msg
        self.path = last
        self.mark_saved()
        msg = f"Restored the last session {last}" + "".join(f"; {n}" for n in notes) + "."
        self.window.statusBar().showMessage(msg, 8000)
        return msg

    # ---------------------------------------------------------------- construction
    def _action(self, text: str, slot, shortcut: str | None, tip: str) -> QtGui.QAction:
        a = QtGui.QAction(text, self.window)
        if shortcut:
            a.setShortcut(QtGui.QKeySequence(shortcut))
        a.setStatusTip(tip)
        a.setToolTip(f"{tip} ({shortcut})" if shortcut else tip)
        a.triggered.connect(lambda _checked=False: slot())
        self.window.addAction(a)
        return a

    def _build(self) -> None:
        w = self.window
        # the window's picture action had Ctrl+S; a shortcut on two actions fires neither
        picture = getattr(w, "act_picture", None)
        if picture is not None and picture.shortcut() == QtGui.QKeySequence("Ctrl+S"):
            picture.setShortcut(QtGui.QKeySequence())
            picture.setToolTip("Save a PNG of the whole window")
        quit_ = getattr(w, "act_quit", None)
        if quit_ is not None and quit_.shortcut().isEmpty():
            # QKeySequence.Quit is empty on some platforms (offscreen, Windows): Ctrl+Q everywhere
            quit_.setShortcut(QtGui.QKeySequence("Ctrl+Q"))
        self.act_open = self._action("&Open session…", self.open_session, "Ctrl+O",
                                     "Open a saved session: triangle, level, views and arrangement")
        self.act_save = self._action("&Save session", self.save, "Ctrl+S",
                                     "Save the session to its file (asks for one the first time)")
        self.act_save_as = self._action("Save session &as…", self.save_as, "Ctrl+Shift+S",
                                        "Save the session to a new file")
        self.recent_menu = QtWidgets.QMenu("Open &Recent", w)
        self.recent_menu.setObjectName("recentMenu")
        self.recent_menu.aboutToShow.connect(self.rebuild_recent_menu)
        file_menu = find_menu(w, "File")
        if file_menu is None:
            file_menu = w.menuBar().addMenu("&File")
        first = file_menu.actions()[0] if file_menu.actions() else None
        for item in (self.act_open, self.recent_menu, self.act_save, self.act_save_as):
            if isinstance(item, QtWidgets.QMenu):
                file_menu.insertMenu(first, item)
            else:
                file_menu.insertAction(first, item)
        file_menu.insertSeparator(first)
        self.rebuild_recent_menu()

    def rebuild_recent_menu(self) -> None:
        m = self.recent_menu
        m.clear()
        paths = self.prune_recent()
        for i, p in enumerate(paths):
            a = m.addAction(f"&{i + 1} {os.path.basename(p)}")
            a.setData(p)
            a.setToolTip(p)
            a.setStatusTip(p)
            a.triggered.connect(lambda _c=False, path=p: self.open_session(path))
        if not paths:
            m.addAction("No recent sessions").setEnabled(False)
        m.addSeparator()
        clear = m.addAction("Clear recent sessions")
        clear.setEnabled(bool(paths))
        clear.triggered.connect(lambda: (self._set_recent([]), self.rebuild_recent_menu()))


def install_sessions(window, restore: bool = True) -> SessionActions:
    """Add the session actions and recent files to ``window`` and (with ``restore``) reopen the
    last session."""
    actions = SessionActions(window)
    window.session_actions = actions
    window.quit_without_asking = actions.quit_without_asking  # for QuitOnSignal (app.py)
    actions.modifiedChanged.connect(lambda m: window._on_clean_changed(not m))
    if restore:
        actions.restore_last()
    return actions
