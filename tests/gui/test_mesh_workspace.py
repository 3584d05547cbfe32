"""The Mesh workspace in the whole window, driven by real events: open a mesh (sample, gmsh-written,
dropped), click an element, colour modes, the level slider's exact statistics, bad meshes, sessions."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle import Triangle
from fourtle.core.mesh_analysis import analyze_mesh
from fourtle.gui.actions import mesh as mesh_actions
from fourtle.gui.actions.sessions import open_session_file, save_session_file
from fourtle.gui.views import mesh_workspace as W
from fourtle.gui.worker import wait_for
from fourtle.io.mesh_read import read_mesh
from fourtle.io.samples import SAMPLES, sample_path
from mesh_samples import gmsh_square_with_hole, write

L = QtCore.Qt.MouseButton.LeftButton


def wait_opened(ws, path=None, timeout=30000):
    assert wait_for(lambda: not ws.busy and ws.mesh is not None and (path is None or ws.path == str(path)), timeout)


def click_view_point(qtbot, ws, x, y):
    """A real press and release on the workspace's plot at the data point (x, y)."""
    vp = ws.plot.viewport()
    scene = ws.vb.mapViewToScene(QtCore.QPointF(x, y))
    pix = ws.plot.mapFromScene(scene)
    for kind, buttons in ((QtCore.QEvent.Type.MouseButtonPress, L),
                          (QtCore.QEvent.Type.MouseButtonRelease, QtCore.Qt.MouseButton.NoButton)):
        p = QtCore.QPointF(pix)
        ev = QtGui.QMouseEvent(kind, p, p, QtCore.QPointF(vp.mapToGlobal(pix)), L, buttons,
                               QtCore.Qt.KeyboardModifier.NoModifier)
        QtWidgets.QApplication.sendEvent(vp, ev)
    # where the press went, mapped back before the event loop runs again: a deferred resize of the
    # dock (the room given to it once shown) may move the view after the click, which took the
    # mapping it had (CI, under load: the centroid's pixel mapped back into a neighbour)
    at = ws.vb.mapSceneToView(ws.plot.mapToScene(pix))
    qtbot.wait(1)
    return at


def containing(mesh, x, y):
    """Elements whose closed triangle holds (x, y), from the mesh itself (not the view)."""
    p, t = mesh.points, mesh.triangles
    out = []
    for e, (i, j, k) in enumerate(t):
        a, b, c = p[i], p[j], p[k]
        d = [(v[0] - u[0]) * (y - u[1]) - (v[1] - u[1]) * (x - u[0]) for u, v in ((a, b), (b, c), (c, a))]
        if min(d) >= 0 or max(d) <= 0:
            out.append(e)
    return out


@pytest.fixture
def errors(monkeypatch):
    """Message boxes the window shows, recorded instead of shown."""
    seen = []
    monkeypatch.setattr(QtWidgets.QMessageBox, "warning", lambda parent, title, text, *a: seen.append((title, text)))
    return seen


def state_of(win):
    ws = win.mesh_workspace
    return (win.doc.triangle, win.doc.level, win.doc.undo_stack.count(), ws.path, ws.mesh,
            win.docks["workspace"].isVisible(), ws.caption.text())


def test_workspace_hidden_until_a_sample_opens_and_click_makes_the_element_the_document(qtbot, window):
    ws = window.mesh_workspace
    dock = window.docks["workspace"]
    assert not dock.isVisible() and ws.mesh is None
    menu = window.mesh_actions.sample_menu
    assert [a.data() for a in menu.actions() if a.data()] == list(SAMPLES)
    next(a for a in menu.actions() if a.data() == "lshape").trigger()
    wait_opened(ws, sample_path("lshape"))
    qtbot.waitUntil(dock.isVisible)
    qtbot.wait(300)  # the dock's first layout and the room it is given (a deferred resize)
    mesh = read_mesh(sample_path("lshape"))
    assert "lshape.msh" in ws.caption.text() and f"{mesh.n_elements:,}".replace(",", " ") in ws.caption.text()
    # the largest element: a pixel's rounding keeps its centroid inside it
    p, t = mesh.points, mesh.triangles
    u, v = p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]]
    area = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
    e = int(np.argmax(area))
    cx, cy = p[t[e]].mean(0)
    at = click_view_point(qtbot, ws, cx, cy)
    assert containing(mesh, at.x(), at.y()) == [e]
    assert ws.selected == e and ws.faces.highlighted
    want = Triangle.from_vertices([tuple(v) for v in p[t[e]]])
    report = analyze_mesh(mesh, 0)
    assert window.doc.triangle.edge_squares == want.edge_squares
    # the exact triple: the element's reduced squared edges, largest first, as the report has them
    assert tuple(sorted(window.doc.triangle.edge_squares, reverse=True)) == report.shapes[report.element_shape[e]]
    assert window.doc.triangle.angles_deg == pytest.approx(want.angles_deg, abs=1e-12)
    assert window.doc.analysis.K == report.shape_info[report.element_shape[e]]["K"]
    assert "the document's triangle" in ws.caption.text()
    # the other views follow the document; the highlight stays when the level changes
    window.doc.set_level(3)
    assert ws.faces.highlighted and ws.selected == e
    window.doc.undo_stack.undo()
    window.doc.undo_stack.undo()  # back to T4: the element stays highlighted, no longer the document's
    assert ws.faces.highlighted and "the document's triangle" not in ws.caption.text()


def test_gmsh_mesh_by_shortcut_colour_modes_and_their_colour_bar(qtbot, window, tmp_path, monkeypatch):
    path = gmsh_square_with_hole(tmp_path / "sq.msh", size=0.2)
    monkeypatch.setattr(mesh_actions, "ask_mesh_path", lambda w: path)
    window.activateWindow()
    qtbot.keyClick(window, QtCore.Qt.Key.Key_O,
                   QtCore.Qt.KeyboardModifier.ControlModifier | QtCore.Qt.KeyboardModifier.ShiftModifier)
    ws = window.mesh_workspace
    wait_opened(ws, path)
    report = analyze_mesh(read_mesh(path), 0)
    info = [report.shape_info[s] for s in report.element_shape.tolist()]
    expected = {
        "alpha_limit_deg": [i["alpha_limit_bulk_deg"] for i in info],
        "alpha_now_deg": [i["alpha_now_deg"] for i in info],
        "alpha_min_deg": [i["alpha_min_deg"] for i in info],
        "improvement": [i["alpha_limit_bulk_deg"] / i["alpha_now_deg"] for i in info],
        "K": [i["K"] for i in info],
    }
    ws.colour_box.setFocus()
    seen = [ws.mode]
    for _ in range(len(W.MODES) - 1):
        qtbot.keyClick(ws.colour_box, QtCore.Qt.Key.Key_Down)
        seen.append(ws.mode)
        if ws.mode == "ending_case":
            cases = {W.ending_case_name(i["ending_case"]) for i in info}
            assert not ws.colorbar.isVisible() and ws.legend.isVisible()
            assert sorted(ws.categories) == sorted(cases) and len(ws.legend.items) == len(cases)
        else:
            v = expected[ws.mode]
            lo, hi = ws.colorbar.levels()
            assert ws.colorbar.isVisible() and ws.value_range == pytest.approx((min(v), max(v)), rel=1e-12)
            if max(v) > min(v):
                assert (lo, hi) == pytest.approx((min(v), max(v)), rel=1e-12)
        assert dict((k, c) for k, _, c in W.MODES)[ws.mode] in ws.caption.text()
    assert seen == [k for k, _, _ in W.MODES]


@pytest.mark.parametrize("name", ["slivers", "hole"])
def test_level_slider_statistics_equal_analyze_mesh(qtbot, window, name):
    ws = window.mesh_workspace
    window.mesh_actions.open_sample(name)
    wait_opened(ws)
    mesh = read_mesh(sample_path(name))
    ws.level_slider.setFocus()
    for m in (1, 2):
        qtbot.keyClick(ws.level_slider, QtCore.Qt.Key.Key_PageUp)
        assert wait_for(lambda: not ws.busy and ws.stats.level == m, 30000)
        want = analyze_mesh(mesh, m)
        assert ws.stats.histogram["level_m"] == want.histogram["level_m"]
        assert ws.stats.histogram["level_0"] == want.histogram["level_0"]
        assert ws.stats.smallest_angle_deg == want.smallest_angle_deg
        assert ws.stats.triangles == mesh.n_elements * 4**m
        assert f"Level {m}</b>" in ws.stats_caption.text()
        if W.can_refine():
            assert ws.refined is not None and len(ws.refined.triangles) == mesh.n_elements * 4**m
            assert f"level {m} drawn" in ws.caption.text()
        else:
            assert "not drawn face by face" in ws.caption.text()
    # far beyond what can be drawn: the level-0 mesh, exact statistics, a caption that says so
    ws.level_box.setFocus()
    qtbot.keyClick(ws.level_box, QtCore.Qt.Key.Key_A, QtCore.Qt.KeyboardModifier.ControlModifier)
    qtbot.keyClicks(ws.level_box, "1000")
    qtbot.keyClick(ws.level_box, QtCore.Qt.Key.Key_Return)
    assert wait_for(lambda: not ws.busy and ws.stats.level == 1000, 20000)
    want = analyze_mesh(mesh, 1000)
    assert ws.stats.histogram["level_m"] == want.histogram["level_m"]
    assert ws.stats.smallest_angle_deg == want.smallest_angle_deg
    assert ws.refined is None and "level 1000 is not drawn face by face" in ws.caption.text()
    assert ws.level_slider.value() == W.SLIDER_LEVELS  # the slider's last level, the limit beyond it


def _bad_meshes(tmp_path):
    pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]]
    degenerate = write(tmp_path / "degenerate.vtu", pts, [("triangle", [[0, 1, 2], [0, 1, 3]])])
    lines = write(tmp_path / "lines.vtu", pts[:3], [("line", [[0, 1], [1, 2]])])
    junk = tmp_path / "junk.msh"
    junk.write_text("this is not a mesh\n")
    return {"degenerate": (degenerate, "element 1 is degenerate"), "no triangles": (lines, "holds no triangles"),
            "unreadable": (str(junk), "cannot read")}


def test_bad_meshes_are_refused_with_a_message_and_the_window_unchanged(qtbot, window, tmp_path, errors):
    ws = window.mesh_workspace
    for kind, (path, text) in _bad_meshes(tmp_path).items():
        before = state_of(window)
        window.mesh_actions.open_mesh(path)
        assert wait_for(lambda: len(errors) > 0 and not ws.busy, 20000), kind
        title, said = errors.pop()
        assert title == "Open mesh" and text in said and path in said, (kind, said)
        assert state_of(window) == before, kind
    # with a mesh open, a bad one leaves it there
    window.mesh_actions.open_sample("slivers")
    wait_opened(ws)
    before = state_of(window)
    path, text = _bad_meshes(tmp_path)["degenerate"]
    window.mesh_actions.open_mesh(path)
    assert wait_for(lambda: len(errors) > 0 and not ws.busy, 20000)
    assert text in errors[-1][1] and state_of(window) == before


def _drop(window, path, kind):
    md = QtCore.QMimeData()
    md.setUrls([QtCore.QUrl.fromLocalFile(str(path))])
    pos = QtCore.QPointF(window.width() / 2, window.height() / 2)
    acts = QtCore.Qt.DropAction.CopyAction
    if kind == "enter":
        ev = QtGui.QDragEnterEvent(pos, acts, md, L, QtCore.Qt.KeyboardModifier.NoModifier)
    else:
        ev = QtGui.QDropEvent(pos, acts, md, L, QtCore.Qt.KeyboardModifier.NoModifier)
    QtWidgets.QApplication.sendEvent(window, ev)
    return ev


def test_drop_a_mesh_file_on_the_window(qtbot, window, tmp_path):
    path = sample_path("hole")
    assert _drop(window, path, "enter").isAccepted()
    assert not _drop(window, tmp_path, "enter").isAccepted()  # a folder is no mesh
    text = tmp_path / "notes.txt"
    text.write_text("x")
    assert not _drop(window, text, "enter").isAccepted()
    assert _drop(window, path, "drop").isAccepted()
    wait_opened(window.mesh_workspace, path)
    assert window.docks["workspace"].isVisible()


def test_session_remembers_the_mesh_and_a_missing_mesh_loads_the_rest(qtbot, window, tmp_path, settings):
    from fourtle import preset
    from fourtle.gui.document import Document
    from fourtle.gui.main_window import MainWindow

    src = tmp_path / "copy.msh"
    src.write_bytes(sample_path("slivers").read_bytes())
    window.mesh_actions.open_mesh(str(src))
    ws = window.mesh_workspace
    wait_opened(ws, src)
    ws.select_element(3)
    session = tmp_path / "s.fourtle.json"
    save_session_file(window, session)
    assert json.loads(session.read_text())["mesh"] == os.path.abspath(src)

    other = MainWindow(Document(preset("T1"), level=2, throttle_ms=0),
                       QtCore.QSettings(str(tmp_path / "other.ini"), QtCore.QSettings.Format.IniFormat))
    qtbot.addWidget(other)
    other.show()
    said = open_session_file(other, session)
    assert "opening its mesh copy.msh" in said
    wait_opened(other.mesh_workspace, os.path.abspath(src))
    assert other.doc.triangle.edge_squares == window.doc.triangle.edge_squares
    assert other.docks["workspace"].isVisible()

    src.unlink()
    third = MainWindow(Document(preset("T1"), level=2, throttle_ms=0),
                       QtCore.QSettings(str(tmp_path / "third.ini"), QtCore.QSettings.Format.IniFormat))
    qtbot.addWidget(third)
    said = open_session_file(third, session)
    assert "mesh file" in said and "missing" in said
    assert third.doc.triangle.edge_squares == window.doc.triangle.edge_squares  # the rest loaded
    assert third.mesh_workspace.mesh is None and not third.mesh_workspace.busy
    for w in (other, third):
        w.mesh_view.set_playing(False)


def test_cancel_keeps_what_is_shown(qtbot, window):
    ws = window.mesh_workspace
    window.mesh_actions.open_sample("slivers")
    wait_opened(ws)
    shown = (ws.mesh, ws.stats, ws.caption.text())
    window.mesh_actions.open_sample("hole")
    assert ws.busy and ws.progress_row.isVisibleTo(ws)
    qtbot.mouseClick(ws.cancel_button, L)
    assert not ws.busy and not ws.progress_row.isVisibleTo(ws)
    qtbot.wait(300)
    assert (ws.mesh, ws.stats, ws.caption.text()) == shown


def _cli_json(argv) -> dict:
    """``fourtle analyze … --json`` as a user runs it: a separate process."""
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "fourtle", *argv, "--json"], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def _element_level_worst(report, m):
    """The worst smallest angle of each element's level-m descendants, shape by shape in plain Python
    from the orbit triples (a second computation of MeshReport.smallest_at_level)."""
    import math

    from fourtle.core import exact

    out = []
    for s in report.element_shape.tolist():
        seq = report.orbits[s].triples
        top = len(seq) - 1 if m is None else min(m, len(seq) - 1)
        out.append(min(math.degrees(exact.angles(t)[2]) for t in seq[:top + 1]))
    return np.array(out)


def test_workspace_at_level_3_shows_level_3_and_its_range_is_analyzes(qtbot, window):
    """Issue 16 item 4: at level 3 the hole sample's faces are the refined ones, each coloured by its
    own smallest angle, and the colour bar runs over level 3's smallest angles: its low end is
    `fourtle analyze --mesh hole.msh --level 3 --json`'s worst angle at level 3, its high end in
    the highest non-empty bin of that level's histogram; beyond the face budget each element takes
    the exact worst angle of its level-m descendants."""
    path = sample_path("hole")
    ws = window.mesh_workspace
    window.mesh_actions.open_sample("hole")
    wait_opened(ws)
    assert ws.mode == "alpha_now_deg"  # the default: the smallest angle at the level shown
    lo0, hi0 = ws.value_range
    cli0 = _cli_json(["analyze", "--mesh", str(path), "--level", "0"])
    assert lo0 == cli0["smallest_angle_deg"]["level_m"]
    ws.set_level(3)
    assert wait_for(lambda: not ws.busy and ws.shown_level == 3, 60000)
    cli = _cli_json(["analyze", "--mesh", str(path), "--level", "3"])
    lo, hi = ws.value_range
    assert lo == cli["smallest_angle_deg"]["level_m"] != lo0
    h = cli["histogram"]
    top = max(i for i, c in enumerate(h["level_m"]) if c)
    assert h["edges_deg"][top] <= hi <= h["edges_deg"][top + 1]
    assert ws.colorbar.levels() == pytest.approx((lo, hi), rel=1e-12)
    assert ws.colorbar.axis.labelText == "smallest angle, level 3 (°)"
    # the faces drawn are level 3's, each its own class's smallest angle
    n = ws.mesh.n_elements
    assert ws.drawn.per_face and len(ws.drawn.triangles) == n * 64
    assert int(np.count_nonzero(np.diff(np.sort(ws.drawn.values)))) + 1 > len(np.unique(
        ws.report.per_element("alpha_now_deg")))  # more values than the level-0 elements have
    assert "each level-3 face's own smallest angle" in ws.caption.text()
    # the histogram's key names level 0, level 3 and the limit once each
    title = ws.hist_pi.titleLabel.text
    assert title.count("level 0") == 1 and title.count("level 3") == 1 and ws.barsm.isVisible()
    # beyond the budget: each element coloured by its descendants' exact worst angle, from the counts
    report = ws.report
    for m in (1, None):
        assert np.array_equal(report.smallest_at_level(m), _element_level_worst(report, m))
    ws.set_level(None)
    assert wait_for(lambda: not ws.busy and ws.shown_level is None, 60000)
    assert not ws.drawn.per_face and np.array_equal(ws.drawn.values, _element_level_worst(report, None))
    assert ws.value_range[0] == cli["smallest_angle_deg"]["limit"]
    assert ws.level_slider.value() == W.SLIDER_LEVELS + 1 and ws.level_box.text() == "limit"
    assert "The limit" in ws.stats_caption.text() and not ws.barsm.isVisible()
    # at level 0 the key does not name level 0 twice
    ws.set_level(0)
    assert wait_for(lambda: not ws.busy and ws.shown_level == 0, 60000)
    assert ws.hist_pi.titleLabel.text.count("level 0") == 1 and not ws.barsm.isVisible()


def test_level_slider_has_levels_0_to_12_and_the_limit_and_typed_levels_beyond(qtbot, window):
    ws = window.mesh_workspace
    window.mesh_actions.open_sample("slivers")
    wait_opened(ws)
    assert (ws.level_slider.minimum(), ws.level_slider.maximum()) == (0, W.SLIDER_LEVELS + 1) == (0, 13)
    ws.level_slider.setFocus()
    qtbot.keyClick(ws.level_slider, QtCore.Qt.Key.Key_End)  # the right end: the limit
    assert wait_for(lambda: not ws.busy and ws.shown_level is None, 30000)
    assert ws.level is None and ws.level_box.text() == "limit"
    qtbot.keyClick(ws.level_slider, QtCore.Qt.Key.Key_PageDown)
    assert wait_for(lambda: not ws.busy and ws.shown_level == 12, 30000)
    # typed beyond the slider: the slider rests at its last level, the level is the one typed
    ws.level_box.setFocus()
    qtbot.keyClick(ws.level_box, QtCore.Qt.Key.Key_A, QtCore.Qt.KeyboardModifier.ControlModifier)
    qtbot.keyClicks(ws.level_box, "40")
    qtbot.keyClick(ws.level_box, QtCore.Qt.Key.Key_Return)
    assert wait_for(lambda: not ws.busy and ws.shown_level == 40, 30000)
    assert ws.level_slider.value() == W.SLIDER_LEVELS and ws.stats.level == 40
    want = analyze_mesh(read_mesh(sample_path("slivers")), 40)
    assert ws.value_range[0] == want.smallest_angle_deg["level_m"]
    qtbot.keyClick(ws.level_box, QtCore.Qt.Key.Key_A, QtCore.Qt.KeyboardModifier.ControlModifier)
    qtbot.keyClicks(ws.level_box, "limit")
    qtbot.keyClick(ws.level_box, QtCore.Qt.Key.Key_Return)
    assert wait_for(lambda: not ws.busy and ws.shown_level is None, 30000)
    assert ws.level_slider.value() == W.SLIDER_LEVELS + 1


def test_the_workspace_shows_its_progress_while_a_mesh_opens_and_hides_again_if_it_fails(qtbot, window, tmp_path,
                                                                                        errors, monkeypatch):
    """A large mesh takes half a minute to open: the workspace is shown at once, with its progress bar
    and Cancel, and the status bar says what is opening until it is done (it showed nothing before)."""
    ws = window.mesh_workspace
    dock = window.docks["workspace"]
    gate = {"open": False}
    real = W.read_mesh

    def slow_read(*a, **k):  # the worker waits here until the test has looked at the window
        assert wait_for(lambda: gate["open"], 20000)
        return real(*a, **k)

    monkeypatch.setattr(W, "read_mesh", slow_read)
    qtbot.waitUntil(lambda: not window.first_frame_pending())  # a user's open: the window is up
    assert not dock.isVisible()
    window.mesh_actions.open_sample("slivers")
    qtbot.wait(50)
    assert dock.isVisible() and ws.busy and ws.mesh is None
    assert ws.progress_row.isVisible()
    assert "Opening the mesh" in window.statusBar().currentMessage()
    gate["open"] = True
    wait_opened(ws)
    assert dock.isVisible() and "Opened the mesh" in window.statusBar().currentMessage()

    # an open that fails, from a window whose workspace was hidden and empty: hidden again
    dock.hide()
    ws2_path = _bad_meshes(tmp_path)["unreadable"][0]
    ws.mesh = None
    gate["open"] = False
    window.mesh_actions.open_mesh(ws2_path)
    qtbot.wait(50)
    assert dock.isVisible()
    gate["open"] = True
    assert wait_for(lambda: len(errors) > 0 and not ws.busy, 20000)
    assert not dock.isVisible() and "Opening" not in window.statusBar().currentMessage()


def test_the_open_messages_name_the_file_and_fit_beside_the_status_labels(qtbot, window):
    """The status bar's message sits left of its permanent labels (the triangle, the level): a whole
    path there was cut at 1280x800 ("…/meshes/hole.msh: 1 32"); the file's name and its counts fit."""
    window.resize(1280, 800)
    qtbot.waitUntil(lambda: not window.first_frame_pending())
    ws = window.mesh_workspace
    path = str(sample_path("hole"))
    window.mesh_actions.open_mesh(path)
    assert "Opening the mesh hole.msh" in window.statusBar().currentMessage()
    wait_opened(ws)
    qtbot.wait(20)
    sb = window.statusBar()
    text = sb.currentMessage()
    assert text.startswith("Opened the mesh hole.msh: ") and os.path.dirname(path) not in text
    n = f"{ws.mesh.n_elements:,}".replace(",", " ")
    assert f": {n} elements, " in text  # ("1 320 elements, 1 316 distinct shapes": the sentence's comma kept)
    labels = [w for w in sb.findChildren(QtWidgets.QWidget) if w.isVisible() and w.parent() is sb]
    assert labels  # (the triangle's and the level's labels at least)
    left = min(w.geometry().left() for w in labels)
    assert sb.fontMetrics().horizontalAdvance(text) < left, (text, left)
