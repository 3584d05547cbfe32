"""Nothing lost: what "unsaved" means, the question on quit and its three answers, the mesh in the
session at the next start, levels that are not undo steps, and quitting by a signal.

The question (``sessions.ask_unsaved``) is replaced by a function that answers: no test waits in a
modal loop.  ``ask_before_close`` is what the interactive ``fourtle`` turns on.
"""

import os
import signal

import pytest
from PySide6 import QtCore, QtWidgets

from fourtle import preset
from fourtle.gui.actions import sessions as sa
from fourtle.gui.app import QuitOnSignal
from fourtle.gui.document import Document
from fourtle.gui.main_window import MainWindow
from fourtle.gui.worker import wait_for
from fourtle.io.samples import sample_path
from fourtle.io.session import load_session


def new_window(qtbot, settings, doc=None):
    win = MainWindow(doc or Document(preset("T4"), level=4, throttle_ms=0), settings)
    qtbot.addWidget(win)
    win.resize(1000, 700)
    win.show()
    qtbot.waitExposed(win)
    return win


@pytest.fixture
def asking(window):
    """The test window as the interactive ``fourtle`` has it: it asks before closing."""
    window.session_actions.ask_before_close = True
    yield window
    window.session_actions.ask_before_close = False


def answer(monkeypatch, reply):
    """Replace the question by ``reply``; the list of the questions' texts asked."""
    asked = []
    monkeypatch.setattr(sa, "ask_unsaved", lambda win: asked.append(sa.unsaved_text(win)) or reply)
    return asked


def edit(win):
    win.doc.load_preset("T2")
    win.doc.set_level(3)
    win.doc.select(2)


def state(win):
    d = win.doc
    return d.triangle, d.level, d.selected, d.undo_stack.count(), d.undo_stack.index()


# ---------------------------------------------------------------------------------- what is unsaved
def test_a_level_change_is_no_undo_step_but_is_unsaved(window):
    doc, acts = window.doc, window.session_actions
    assert not acts.modified() and not window.windowTitle().endswith("*")
    doc.set_level(7)
    assert doc.level == 7 and doc.undo_stack.count() == 0
    assert acts.modified() and window.windowTitle().endswith(" *")
    doc.set_level(4)  # back to what the window started with: nothing unsaved
    assert not acts.modified() and not window.windowTitle().endswith("*")
    # undoing every edit keeps the level
    doc.load_preset("T2")
    doc.set_level(6)
    doc.load_preset("T3")
    while doc.undo_stack.canUndo():
        doc.undo_stack.undo()
    assert doc.triangle == preset("T4") and doc.level == 6
    assert acts.modified()  # the level still differs from the start
    doc.undo_stack.redo()
    assert doc.triangle.name == "T2" and doc.level == 6


def test_selection_and_saving_follow_the_same_rule_as_the_title(window, tmp_path):
    acts = window.session_actions
    window.doc.select(1)
    assert acts.modified() and window.windowTitle().endswith(" *")
    sa.save_session_file(window, tmp_path / "s.fourtle.json")
    assert not acts.modified() and not window.windowTitle().endswith("*")
    window.doc.load_preset("T1")
    assert acts.modified()
    window.doc.undo_stack.undo()  # back to the saved triangle (the selection is kept): saved again
    assert not acts.modified() and not window.windowTitle().endswith("*")
    window.mesh_view.true_shape.setChecked(not window.mesh_view.true_shape.isChecked())
    assert not acts.modified()  # a view option is no work (the settings keep it)
    assert sa.work_changes(acts.saved_work, sa.work_of(window)) == []
    window.doc.set_level(2)
    window.doc.select(-1)
    assert sa.work_changes(acts.saved_work, sa.work_of(window)) == ["the level", "the selected class"]


# ---------------------------------------------------------------------------------- the question
def test_no_question_when_nothing_changed(asking, monkeypatch):
    asked = answer(monkeypatch, sa.CANCEL)
    asking.act_quit.trigger()
    assert asked == [] and not asking.isVisible()


def test_save_writes_the_session_and_closes(asking, monkeypatch, tmp_path):
    path = tmp_path / "work.fourtle.json"
    asked = answer(monkeypatch, sa.SAVE)
    monkeypatch.setattr(sa, "ask_save_path", lambda win: str(path))
    edit(asking)
    asking.act_quit.trigger()
    assert len(asked) == 1 and "the triangle, the level and the selected class" in asked[0]
    assert not asking.isVisible()
    s = load_session(path)
    assert (s.triangle, s.level, s.selected_class) == (preset("T2"), 3, 2)
    assert asking.settings.value("Sessions/last") == str(path)


def test_cancelled_save_dialog_cancels_the_quit(asking, monkeypatch, tmp_path):
    answer(monkeypatch, sa.SAVE)
    monkeypatch.setattr(sa, "ask_save_path", lambda win: None)
    edit(asking)
    before = state(asking)
    assert asking.close() is False
    assert asking.isVisible() and state(asking) == before and asking.session_actions.modified()
    assert list(tmp_path.glob("*.json")) == []


def test_discard_closes_without_writing(asking, monkeypatch, tmp_path):
    asked = answer(monkeypatch, sa.DISCARD)
    monkeypatch.setattr(sa, "ask_save_path", lambda win: pytest.fail("Discard asked for a file"))
    edit(asking)
    asking.close()  # the window's close button
    assert len(asked) == 1 and not asking.isVisible()
    assert list(tmp_path.rglob("*.json")) == []
    assert asking.settings.value("Sessions/last") is None


def test_cancel_keeps_the_window_and_its_state(asking, monkeypatch, qtbot):
    asked = answer(monkeypatch, sa.CANCEL)
    edit(asking)
    before = state(asking)
    asking.activateWindow()
    qtbot.keyClick(asking, QtCore.Qt.Key.Key_Q, QtCore.Qt.KeyboardModifier.ControlModifier)  # Ctrl+Q
    assert len(asked) == 1
    assert asking.isVisible() and state(asking) == before
    assert asking.windowTitle().endswith(" *") and asking.session_actions.modified()


def test_save_to_the_known_file_asks_no_path(asking, monkeypatch, tmp_path):
    path = tmp_path / "known.fourtle.json"
    sa.save_session_file(asking, path)
    asking.doc.set_level(6)
    answer(monkeypatch, sa.SAVE)
    monkeypatch.setattr(sa, "ask_save_path", lambda win: pytest.fail("asked for a file again"))
    assert "Save writes it to known.fourtle.json" in sa.unsaved_text(asking)
    asking.close()
    assert not asking.isVisible() and load_session(path).level == 6


def test_the_real_question_maps_its_buttons(window, monkeypatch):
    """``ask_unsaved`` itself, with the box's answer given instead of a modal loop."""
    window.doc.set_level(2)
    B = QtWidgets.QMessageBox.StandardButton
    seen = []

    def fake_exec(box):
        seen.append((box.text(), box.defaultButton() is box.button(B.Save)))
        return int(reply.value)

    monkeypatch.setattr(QtWidgets.QMessageBox, "exec", fake_exec)
    got = []
    for reply in (B.Save, B.Discard, B.Cancel, B.NoButton):  # NoButton: the box closed by its title bar
        got.append(sa.ask_unsaved(window))
    assert got == [sa.SAVE, sa.DISCARD, sa.CANCEL, sa.CANCEL]
    assert all("unsaved changes (the level)" in text and default for text, default in seen)


def test_windows_that_do_not_ask_close_at_once(window, monkeypatch):
    """Tests, scripts and pictures (ask_before_close off, the default) never wait for an answer."""
    answer(monkeypatch, sa.CANCEL)
    monkeypatch.setattr(sa, "ask_unsaved", lambda win: pytest.fail("asked"))
    edit(window)
    window.close()
    assert not window.isVisible()


def test_offscreen_pictures_never_ask(monkeypatch):
    from fourtle.gui.launch import offscreen_window

    monkeypatch.setattr(sa, "ask_unsaved", lambda win: pytest.fail("a picture asked"))
    with offscreen_window(preset("T1"), 3, (800, 600)) as (_app, win):
        win.doc.set_level(5)
        win.doc.select(2)
        assert win.session_actions.modified()
        assert not win.help_actions.hint.isVisible()  # nor any first-start hint


# ---------------------------------------------------------------------------------- the mesh
def test_the_open_mesh_is_there_again_at_the_next_start(qtbot, settings, tmp_path, monkeypatch):
    path = tmp_path / "with-mesh.fourtle.json"
    win = new_window(qtbot, settings)
    win.session_actions.ask_before_close = True
    mesh = str(sample_path("hole"))
    win.mesh_actions.open_mesh(mesh)
    assert wait_for(lambda: not win.mesh_workspace.busy and win.mesh_workspace.path == mesh, 30000)
    assert win.session_actions.modified() and sa.work_changes(win.session_actions.saved_work,
                                                              sa.work_of(win)) == ["the mesh"]
    answer(monkeypatch, sa.SAVE)
    monkeypatch.setattr(sa, "ask_save_path", lambda w: str(path))
    win.close()
    assert not win.isVisible() and load_session(path).mesh == os.path.abspath(mesh)

    again = new_window(qtbot, settings)
    assert again.session_actions.path == str(path)
    assert not again.session_actions.modified()  # the mesh being read is the session's
    ws = again.mesh_workspace
    assert wait_for(lambda: not ws.busy and ws.path == mesh, 30000)
    assert ws.mesh.n_elements == win.mesh_workspace.mesh.n_elements
    assert again.docks["workspace"].isVisible()
    assert not again.session_actions.modified() and not again.windowTitle().endswith("*")


def test_local_refinement_steps_are_saved_and_replayed_exactly(qtbot, settings, tmp_path):
    path = tmp_path / "steps.fourtle.json"
    win = new_window(qtbot, settings)
    ws, acts = win.mesh_workspace, win.session_actions
    mesh = str(sample_path("hole"))
    win.mesh_actions.open_mesh(mesh)
    assert wait_for(lambda: not ws.busy and ws.path == mesh, 30000)
    sa.save_session_file(win, path)
    assert not acts.modified() and "mesh_steps" not in path.read_text()  # no steps: no key
    for ids in ([0, 5, 9], [1, 2, 40, 41]):
        assert ws.mark_elements(ids)
        assert ws.refine_marked()
        assert wait_for(lambda: not ws.busy and ws.step == len(ws.state.marks) and ws.marked.sum() == 0, 60000)
    assert ws.step == 2 and acts.modified()
    assert sa.work_changes(acts.saved_work, sa.work_of(win)) == ["the mesh"]
    win.doc.undo_stack.undo()
    win.doc.undo_stack.undo()  # both steps undone: the saved mesh again
    assert ws.step == 0 and not acts.modified()
    win.doc.undo_stack.redo()
    win.doc.undo_stack.redo()
    assert ws.step == 2 and acts.modified()
    want_points, want_tris = ws.mesh.points.copy(), ws.mesh.triangles.copy()
    sa.save_session_file(win, path)
    saved = load_session(path)
    assert [list(ids) for ids in saved.mesh_steps] == [list(m) for m in ws.state.marks]
    assert len(saved.mesh_steps) == 2 and not acts.modified()

    again = new_window(qtbot, settings)
    ws2 = again.mesh_workspace
    assert not again.session_actions.modified()
    assert wait_for(lambda: not ws2.busy and ws2.step == 2, 60000)
    assert (ws2.mesh.points == want_points).all() and (ws2.mesh.triangles == want_tris).all()  # bit for bit
    assert [r["elements"] for r in ws2.state.rows] == [r["elements"] for r in ws.state.rows]
    assert not again.session_actions.modified() and not again.windowTitle().endswith("*")
    assert again.doc.undo_stack.count() == 0  # the session is where the history starts


# ---------------------------------------------------------------------------------- signals
class _App:
    """The application as QuitOnSignal uses it, except ``quit``: a test has no event loop to end,
    and ending the application's would end every later test's waits."""

    def __init__(self):
        self.quits = 0

    def topLevelWidgets(self):  # noqa: N802 - Qt's name
        return QtWidgets.QApplication.topLevelWidgets()

    def quit(self):
        self.quits += 1


@pytest.mark.parametrize("signame", ["SIGTERM", "SIGINT"])
def test_a_signal_never_asks_and_the_work_comes_back(qtbot, settings, monkeypatch, tmp_path, signame):
    saved = tmp_path / "saved.fourtle.json"
    win = new_window(qtbot, settings)
    win.session_actions.ask_before_close = True
    sa.save_session_file(win, saved)  # T4 at level 4: the user's own session
    monkeypatch.setattr(sa, "ask_unsaved", lambda w: pytest.fail("a signal asked"))
    edit(win)
    app = _App()
    quitter = QuitOnSignal(app, win)
    try:
        os.kill(os.getpid(), getattr(signal, signame))
        assert wait_for(lambda: app.quits == 1, 5000)  # QuitOnSignal quits from the event loop
    finally:
        quitter.restore()
    assert not win.isVisible() and app.quits == 1
    recovery = sa.recovery_path(win)
    assert load_session(recovery).level == 3
    assert settings.value("Sessions/recoveryReason") == signame

    again = new_window(qtbot, settings)
    d = again.doc
    assert (d.triangle, d.level, d.selected) == (preset("T2"), 3, 2)
    assert again.session_actions.modified() and again.windowTitle().endswith(" *")  # still unsaved
    # unsaved against the user's last session, which Save writes (not the recovery file)
    assert sa.work_changes(again.session_actions.saved_work, sa.work_of(again)) == [
        "the triangle", "the level", "the selected class"]
    assert again.session_actions.path == str(saved)
    msg = again.statusBar().currentMessage()
    assert f"stopped by {signame}" in msg and "still unsaved" in msg
    assert not os.path.exists(recovery) and settings.value("Sessions/recovery") is None
    third = new_window(qtbot, settings)  # recovered once: the next start shows the last session
    assert (third.doc.triangle, third.doc.level) == (preset("T4"), 4) and not third.session_actions.modified()


def test_a_signal_during_the_question_closes_without_waiting(asking, monkeypatch):
    app = _App()
    quitter = QuitOnSignal(app, asking)

    def question(win):
        os.kill(os.getpid(), signal.SIGTERM)  # arrives while the box would be open: its loop runs on
        assert wait_for(lambda: app.quits == 1, 5000)
        return sa.CANCEL  # what the rejected box answers

    monkeypatch.setattr(sa, "ask_unsaved", question)
    edit(asking)
    try:
        asking.close()
    finally:
        quitter.restore()
    assert not asking.isVisible() and app.quits == 1
    assert load_session(sa.recovery_path(asking)).triangle == preset("T2")


def test_a_signal_with_nothing_unsaved_writes_nothing(window):
    app = _App()
    quitter = QuitOnSignal(app, window)
    try:
        os.kill(os.getpid(), signal.SIGTERM)
        assert wait_for(lambda: app.quits == 1, 5000)
    finally:
        quitter.restore()
    assert not window.isVisible() and not os.path.exists(sa.recovery_path(window))


def test_the_recovery_is_kept_before_the_settings_folder_exists(qtbot, tmp_path):
    """On a first run the settings' folder does not exist until the settings are first written."""
    settings = QtCore.QSettings(str(tmp_path / "new" / "fourtle.ini"), QtCore.QSettings.Format.IniFormat)
    win = new_window(qtbot, settings)
    win.doc.set_level(2)
    path = win.session_actions.quit_without_asking("SIGTERM")
    assert path == str(tmp_path / "new" / "recovery.fourtle.json") and load_session(path).level == 2


def test_a_mesh_the_window_was_started_on_is_no_unsaved_work(qtbot, settings, monkeypatch):
    from fourtle.gui import launch

    win = new_window(qtbot, settings)
    mesh = str(sample_path("hole"))
    launch._open_mesh(win, mesh, 0)  # as `fourtle hole.msh` does
    assert not win.session_actions.modified()
    assert wait_for(lambda: not win.mesh_workspace.busy and win.mesh_workspace.path == mesh, 30000)
    assert not win.session_actions.modified() and not win.windowTitle().endswith("*")
    win.doc.set_level(2)
    assert sa.work_changes(win.session_actions.saved_work, sa.work_of(win)) == ["the level"]
