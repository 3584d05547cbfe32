"""The window's export and session actions: files, menus, context menus, shortcuts, bad sessions."""

import json
import os
import re
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle import Triangle, preset, refine
from fourtle.gui.actions import export as ea
from fourtle.gui.actions import sessions as sa
from fourtle.gui.document import Document
from fourtle.gui.main_window import MainWindow
from fourtle.io.session import Session, save_session

# conftest leaves test_export*.py to their own rules: these fail on Qt warnings like the rest
# (the offscreen platform cannot raise windows or grab the keyboard for a popup menu, and says so)
pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore(r"This plugin does not support (propagateSizeHints\(\)|raise\(\)|"
                                        r"grabbing the keyboard)", extend=True)]

SVG = "{http://www.w3.org/2000/svg}"
VIEWS = list(ea.VIEWS)
ODD = Triangle.from_vertices([(0.1, 0.2), (1.3333333333333333, 0.1000000000000001), (0.323456789012345, 0.287654321)])  # K = 6


@pytest.fixture(scope="module")
def shown(qapp, tmp_path_factory):
    """One window (T4, level 4) for the tests that only read it: building one costs 0.3 s."""
    settings = QtCore.QSettings(str(tmp_path_factory.mktemp("settings") / "fourtle.ini"),
                                QtCore.QSettings.Format.IniFormat)
    win = MainWindow(Document(preset("T4"), level=4, throttle_ms=0), settings)
    win.resize(1400, 900)
    win.show()
    QtCore.QCoreApplication.processEvents()
    yield win
    win.close()
    win.deleteLater()
    QtCore.QCoreApplication.processEvents()


def pixels(path):
    img = QtGui.QImage(str(path))
    assert not img.isNull(), f"{path} is not a PNG Qt can read"
    img = img.convertToFormat(QtGui.QImage.Format.Format_RGBA8888)
    a = np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine())
    return a[:, : 4 * img.width()].reshape(img.height(), img.width(), 4).copy()


def not_blank(px):
    """More than a background: many colours, and a good share of pixels unlike the corner."""
    flat = px.reshape(-1, 4)
    differs = np.abs(flat.astype(int) - flat[0].astype(int)).sum(1) > 30
    return len(np.unique(flat, axis=0)) > 8 and differs.mean() > 0.01


def subpaths(svg_file):
    """Closed sub-paths (``M … Z``) of every filled path of an SVG."""
    n = 0
    for p in ET.parse(svg_file).getroot().iter(f"{SVG}path"):
        d = p.get("d", "")
        n += len(re.findall(r"M[^M]*Z", d))
    return n


def polygons(svg_file):
    """Every ``<polygon>`` of an SVG in picture coordinates (through its group's matrix)."""
    for g in ET.parse(svg_file).getroot().iter(f"{SVG}g"):
        m = re.fullmatch(r"matrix\(([^)]*)\)", g.get("transform", "matrix(1,0,0,1,0,0)"))
        a, b, c, d, e, f = map(float, m.group(1).split(","))
        for poly in g.findall(f"{SVG}polygon"):
            pts = [tuple(map(float, xy.split(","))) for xy in poly.get("points").split()]
            yield [(a * x + c * y + e, b * x + d * y + f) for x, y in pts]


def messages(window):
    return [b for b in window.findChildren(QtWidgets.QMessageBox) if b.isVisible()]


def close_messages(window):
    for b in messages(window):
        b.done(0)


# ---------------------------------------------------------------------------------- pictures
@pytest.mark.parametrize("name", VIEWS)
def test_every_view_png_at_the_size_asked_and_not_blank(shown, tmp_path, name):
    out = tmp_path / f"{name}.png"
    before = ea.view_target(shown, name).size()
    done = ea.export_view(shown, name, out, size=(520, 360))
    px = pixels(out)
    assert px.shape[:2] == (360, 520)
    assert not_blank(px)
    assert "520x360" in done
    assert ea.view_target(shown, name).size() == before  # the view is put back


def test_png_scale_and_transparency_of_a_view(shown, tmp_path):
    out = tmp_path / "strip.png"
    w, h = shown.strip_view.plot.width(), shown.strip_view.plot.height()
    # cropping and the title and key around the plot: test_exports_publication
    ea.export_view(shown, "strip", out, scale=2, transparent=True, crop=False, decorate=False)
    px = pixels(out)
    assert px.shape[:2] == (2 * h, 2 * w)
    assert (px[..., 3] == 0).mean() > 0.3  # the background is left out
    assert (px[..., 3] == 255).mean() > 0.01  # the drawing is not


def test_whole_window_png_and_svg(shown, tmp_path):
    ea.export_view(shown, "window", tmp_path / "w.png", scale=0.5)
    px = pixels(tmp_path / "w.png")
    assert px.shape[:2] == (round(shown.height() / 2), round(shown.width() / 2))
    assert not_blank(px)
    done = ea.export_view(shown, "window", tmp_path / "w.svg")
    root = ET.parse(tmp_path / "w.svg").getroot()
    assert (root.get("width"), root.get("height")) == (str(shown.width()), str(shown.height()))
    assert root.find(f"{SVG}image").get("{http://www.w3.org/1999/xlink}href").startswith("data:image/png;base64,")
    assert "embedded as an image" in done


@pytest.mark.parametrize("name", VIEWS)
def test_every_view_svg_is_xml_of_the_view_at_the_size_asked(shown, tmp_path, name):
    out = tmp_path / f"{name}.svg"
    ea.export_view(shown, name, out, size=(500, 400))
    root = ET.parse(out).getroot()
    assert root.tag == f"{SVG}svg"
    assert (root.get("width"), root.get("height")) == ("500", "400")
    assert root.find(f".//{SVG}image") is None  # vector, not an embedded picture
    assert root.find(f".//{SVG}clipPath") is not None  # clipped to the view


def test_svgs_contain_the_triangles(shown, tmp_path):
    a = shown.doc.analysis
    ea.export_view(shown, "mesh", tmp_path / "mesh.svg")
    assert subpaths(tmp_path / "mesh.svg") >= 4**a.level  # every face of the level-4 mesh
    ea.export_view(shown, "strip", tmp_path / "strip.svg")
    assert subpaths(tmp_path / "strip.svg") >= len(a.strip.triangles)
    # the editor's triangle: its vertices, mapped to the picture, are points of an SVG path
    # (the plot alone: labelled axes around it, as a decorated picture has, move the view box)
    ea.export_view(shown, "editor", tmp_path / "editor.svg", decorate=False)
    vb = shown.editor.vb
    origin = shown.editor.plot.getPlotItem().sceneBoundingRect().topLeft()
    want = [vb.mapViewToScene(QtCore.QPointF(x, y)) - origin for x, y in shown.doc.triangle.vertices]
    drawn = list(polygons(tmp_path / "editor.svg"))
    assert any(len(poly) == 3 and all(np.hypot(*(np.array(p) - q.toTuple())) < 0.5 for p, q in zip(poly, want))
               for poly in drawn), (drawn, want)
    # evolution: one apex per class
    ea.export_view(shown, "evolution", tmp_path / "evo.svg")
    assert subpaths(tmp_path / "evo.svg") >= a.K


def test_too_fine_mesh_svg_is_an_image_and_says_so(window, tmp_path):
    window.doc.set_level(8)  # 65,536 faces: more path elements than a sensible SVG
    done = ea.export_view(window, "mesh", tmp_path / "m.svg")
    root = ET.parse(tmp_path / "m.svg").getroot()
    # finer than level 6 the mesh view draws an image of the faces: the SVG holds it, nested
    assert root.find(f".//{SVG}image") is not None
    assert "embedded as an image" in done
    assert os.path.getsize(tmp_path / "m.svg") < 5e6


def test_bad_picture_requests_raise_with_a_sentence(shown, tmp_path):
    with pytest.raises(ea.ex.ExportError, match=r"\.png or \.svg"):
        ea.export_view(shown, "strip", tmp_path / "x.jpg")
    with pytest.raises(ea.ex.ExportError, match="no view called"):
        ea.export_view(shown, "atlas-of-nothing", tmp_path / "x.png")
    with pytest.raises(ea.ex.ExportError, match="Could not write"):
        ea.export_view(shown, "strip", tmp_path / "missing" / "x.png")
    assert not (tmp_path / "missing").exists()


# ---------------------------------------------------------------------------------- data files
def test_tables_json_and_mesh_files(shown, tmp_path):
    a = shown.doc.analysis
    ea.export_table(shown, "bounds", tmp_path / "b.csv")
    rows = (tmp_path / "b.csv").read_text().splitlines()
    assert rows[0].startswith("key,title,claim") and len(rows) == 1 + len(a.bounds)
    ea.export_table(shown, "counts", tmp_path / "c.csv")
    rows = (tmp_path / "c.csv").read_text().splitlines()
    assert len(rows) == 1 + a.level + 1 and rows[-1].split(",")[1] == str(4**a.level)
    ea.export_analysis(shown, tmp_path / "a.json")
    assert json.loads((tmp_path / "a.json").read_text())["K"] == a.K
    done = ea.export_mesh(shown, tmp_path / "m.vtu")
    m = meshio.read(tmp_path / "m.vtu")
    ref = refine(shown.doc.triangle, a.level)
    np.testing.assert_array_equal(m.cells[0].data, ref.faces)
    np.testing.assert_array_equal(m.cell_data["class"][0], ref.labels)
    assert "256 triangles" in done


# ---------------------------------------------------------------------------------- menus and actions
def menu_texts(menu):
    return [a.text().replace("&", "") for a in menu.actions()]


def test_file_menu_has_sessions_and_export(shown):
    file_menu = ea.find_menu(shown, "File")
    texts = menu_texts(file_menu)
    for t in ("Open session…", "Open Recent", "Save session", "Save session as…", "Export", "Quit"):
        assert t in texts
    export = menu_texts(shown.export_actions.menu)
    for name in ("Editor", "Mesh", "Strip", "Evolution", "Counts plot", "Whole window"):
        assert f"{name} as PNG…" in export and f"{name} as SVG…" in export
    for t in ("Bounds table as CSV…", "Counts table as CSV…", "Analysis as JSON…", "Mesh file (VTU, MSH, OBJ)…"):
        assert t in export
    # one action per shortcut: the window's picture action gave Ctrl+S to the session
    keys = [s.toString() for a in shown.findChildren(QtGui.QAction) for s in a.shortcuts()]
    for k in ("Ctrl+S", "Ctrl+Shift+S", "Ctrl+O", "Ctrl+Shift+E", "Ctrl+Shift+C"):
        assert keys.count(k) == 1, k


def test_export_actions_run_without_dialogs(window, tmp_path, monkeypatch):
    asked = []

    def fake_picture(win, name, fmt="png"):
        asked.append((name, fmt))
        return ea.PictureOptions(str(tmp_path / f"{name}.{fmt}"), size=(300, 200), scale=1.0)

    monkeypatch.setattr(ea, "ask_picture", fake_picture)
    monkeypatch.setattr(ea, "ask_path", lambda win, title, default, filters: str(tmp_path / default))
    acts = window.export_actions
    for (name, fmt), act in acts.picture_actions.items():
        act.trigger()
        assert (tmp_path / f"{name}.{fmt}").stat().st_size > 1000
    assert len(asked) == 2 * len(ea.PICTURES)
    assert pixels(tmp_path / "counts-plot.png").shape[:2] == (200, 300)
    for act in (*acts.table_actions.values(), acts.act_json, acts.act_mesh):
        act.trigger()
    for f in ("fourtle-bounds.csv", "fourtle-counts.csv", "fourtle-analysis.json", "fourtle-mesh.vtu"):
        assert (tmp_path / f).is_file(), f
    assert "mesh" in window.statusBar().currentMessage()
    assert not messages(window)


def test_cancelled_dialog_writes_nothing(window, tmp_path, monkeypatch):
    monkeypatch.setattr(ea, "ask_picture", lambda *a, **k: None)
    assert window.export_actions.export_picture("strip") is False
    assert not messages(window)


def test_errors_become_a_message_box_not_a_traceback(window, tmp_path, monkeypatch):
    monkeypatch.setattr(ea, "ask_picture", lambda win, name, fmt="png": ea.PictureOptions(
        str(tmp_path / "no" / "such" / "dir.png")))
    assert window.export_actions.export_picture("strip") is False
    boxes = messages(window)
    assert len(boxes) == 1 and "Could not write" in boxes[0].text()
    assert "Could not write" in window.statusBar().currentMessage()
    close_messages(window)
    window.doc.set_level(12)
    monkeypatch.setattr(ea, "ask_path", lambda *a: str(tmp_path / "fine.vtu"))
    assert window.export_actions.export_mesh() is False
    assert "finest drawn level" in messages(window)[0].text()
    assert not (tmp_path / "fine.vtu").exists()
    close_messages(window)


def test_picture_dialog_options(shown, tmp_path):
    dlg = ea.PictureDialog(shown, "strip", str(tmp_path / "s.png"))
    dlg.fmt.setCurrentIndex(1)
    assert dlg.path.text().endswith("s.svg")
    assert not dlg.scale.isEnabled()  # the scale is for pixels
    dlg.resize_box.setChecked(True)
    dlg.width_box.setValue(640)
    dlg.height_box.setValue(480)
    dlg.transparent.setChecked(True)
    assert dlg.options() == ea.PictureOptions(str(tmp_path / "s.svg"), (640, 480), 1.0, True)
    dlg.deleteLater()


@pytest.mark.parametrize("name", VIEWS)
def test_context_menu_on_each_view(window, qtbot, name):
    view = ea.view_widget(window, name)
    # what the platform sends on a right click (offscreen, a synthetic click makes none)
    vp = view.plot.viewport()
    pos = QtCore.QPoint(30, 30)
    QtWidgets.QApplication.sendEvent(vp, QtGui.QContextMenuEvent(
        QtGui.QContextMenuEvent.Reason.Mouse, pos, vp.mapToGlobal(pos)))
    menu = window.export_actions.last_menu
    assert menu is not None and menu.isVisible()
    texts = menu_texts(menu)
    title = ea.VIEWS[name][0].lower()
    assert texts[:3] == [f"Export the {title} view as PNG…", f"Export the {title} view as SVG…",
                         f"Copy the {title} view"]
    QtGui.QGuiApplication.clipboard().clear()
    menu.actions()[2].trigger()
    menu.close()
    img = QtGui.QGuiApplication.clipboard().image()
    assert not img.isNull() and img.size() == ea.view_image(window, name)[0].size()  # the exported picture
    assert QtGui.QGuiApplication.clipboard().mimeData().hasFormat("image/svg+xml")


def test_context_menu_picture_goes_through_the_dialog(window, tmp_path, monkeypatch):
    monkeypatch.setattr(ea, "ask_picture", lambda win, name, fmt="png": ea.PictureOptions(
        str(tmp_path / f"{name}.{fmt}")))
    menu = window.export_actions.context_menu("evolution")
    menu.actions()[1].trigger()
    menu.deleteLater()
    ET.parse(tmp_path / "evolution.svg")


def test_shortcuts_export_and_copy_the_view_with_focus(window, qtbot, tmp_path, monkeypatch):
    asked = []
    monkeypatch.setattr(ea, "ask_picture", lambda win, name, fmt="png": asked.append(name) or
                        ea.PictureOptions(str(tmp_path / f"{name}.png")))
    window.activateWindow()
    window.strip_view.plot.setFocus()
    qtbot.keyClick(window.strip_view.plot, QtCore.Qt.Key.Key_E,
                   QtCore.Qt.KeyboardModifier.ControlModifier | QtCore.Qt.KeyboardModifier.ShiftModifier)
    assert asked == ["strip"] and (tmp_path / "strip.png").is_file()
    QtGui.QGuiApplication.clipboard().clear()
    window.mesh_view.plot.setFocus()
    qtbot.keyClick(window.mesh_view.plot, QtCore.Qt.Key.Key_C,
                   QtCore.Qt.KeyboardModifier.ControlModifier | QtCore.Qt.KeyboardModifier.ShiftModifier)
    assert QtGui.QGuiApplication.clipboard().image().size() == ea.view_image(window, "mesh")[0].size()


# ---------------------------------------------------------------------------------- sessions
def edit_state(window):
    doc = window.doc
    doc.set_triangle(ODD, "odd")
    doc.set_level(5)
    doc.select(2)
    window.mesh_view.true_shape.setChecked(True)
    window.evolution_view.zoom.setChecked(False)


def snapshot(window):
    st = window.doc.undo_stack
    return (window.doc.triangle, window.doc.level, window.doc.selected, st.count(), st.index(),
            [st.text(i) for i in range(st.count())], window.mesh_view.true_shape.isChecked(),
            bytes(window.saveState(1)))


def test_session_round_trip_through_the_actions(window, tmp_path, monkeypatch):
    path = tmp_path / "odd.fourtle.json"
    monkeypatch.setattr(sa, "ask_save_path", lambda win: str(path))
    monkeypatch.setattr(sa, "ask_open_path", lambda win: str(path))
    edit_state(window)
    window.docks["strip"].hide()
    acts = window.session_actions
    acts.act_save_as.trigger()
    assert path.is_file() and not window.session_actions.modified()
    assert json.loads(path.read_text())["vertices"] == [list(v) for v in ODD.vertices]

    window.doc.load_preset("T2")
    window.doc.set_level(3)
    window.doc.select(-1)
    window.mesh_view.true_shape.setChecked(False)
    window.evolution_view.zoom.setChecked(True)
    window.docks["strip"].show()
    n = window.doc.undo_stack.count()
    acts.act_open.trigger()
    assert not messages(window)
    assert window.doc.triangle.vertices == ODD.vertices  # bit for bit
    assert window.doc.triangle.edge_squares == ODD.edge_squares
    assert (window.doc.level, window.doc.selected) == (5, 2)
    assert window.mesh_view.true_shape.isChecked() and not window.evolution_view.zoom.isChecked()
    assert window.docks["strip"].isHidden()  # the arrangement came back
    assert window.doc.undo_stack.count() == n + 1  # one undo step: the triangle (levels are none)
    assert "Opened the session" in window.statusBar().currentMessage()
    window.doc.undo_stack.undo()
    assert window.doc.triangle.name == "T2" and window.doc.level == 5
    # Save (Ctrl+S) writes to the same file without asking again
    monkeypatch.setattr(sa, "ask_save_path", lambda win: pytest.fail("asked for a file again"))
    window.doc.set_level(3)
    acts.act_save.trigger()
    assert sa.load_session(path).level == 3


def _session_text(**changes):
    doc = Session(preset("T1"), 4).to_json()
    doc.update(changes)
    return json.dumps(doc)


BAD_SESSIONS = {
    "not JSON": ("this is not a session", "not valid JSON"),
    "truncated": (_session_text()[:70], "truncated"),
    "empty": ("", "empty"),
    "wrong version": (_session_text(version=7), "schema version 7"),
    "not a session": (json.dumps({"hello": 1}), "not a fourtle session"),
    "degenerate vertices": (_session_text(vertices=[[0, 0], [1, 0], [2, 0]], edge_squares=None), "unusable"),
    "level as text": (_session_text(level="six"), "\"level\" must be a whole number"),
    "level beyond the window": (_session_text(level=41), "beyond the window's finest level"),
    "no such class": (_session_text(selected_class=99), "only 15 classes"),
    "bad view option": (_session_text(view_options={"mesh": {"true_shape": "yes"}}), "true or false"),
    "bad grid step": (_session_text(view_options={"editor": {"grid_step": 0.3}}), "grid_step"),
    "bad arrangement": (_session_text(window_state="aGVsbG8gd29ybGQh"), "not a window arrangement"),
    "non-finite": (_session_text().replace('"level": 4', '"level": NaN'), "not a finite number"),
}


@pytest.mark.parametrize("kind", list(BAD_SESSIONS))
def test_bad_session_is_refused_and_nothing_changes(window, tmp_path, monkeypatch, kind):
    text, message = BAD_SESSIONS[kind]
    bad = tmp_path / "bad.json"
    bad.write_text(text)
    monkeypatch.setattr(sa, "ask_open_path", lambda win: str(bad))
    window.doc.load_preset("T2")
    window.doc.set_level(3)
    window.doc.select(1)
    window.doc.undo_stack.undo()  # a redo step too: opening must not drop it
    before = snapshot(window)
    window.session_actions.act_open.trigger()
    boxes = messages(window)
    assert len(boxes) == 1, kind
    assert message in boxes[0].text() and str(bad) in boxes[0].text()
    assert message in window.statusBar().currentMessage()
    assert snapshot(window) == before
    assert window.doc.undo_stack.canRedo()
    assert window.session_actions.recent_files() == []
    close_messages(window)


def test_missing_session_file(window, tmp_path):
    before = snapshot(window)
    assert window.session_actions.open_session(str(tmp_path / "gone.json")) is False
    assert "no such file" in messages(window)[0].text()
    assert snapshot(window) == before
    close_messages(window)


def test_recent_files_newest_first_capped_and_pruned(window, tmp_path):
    paths = []
    for i in range(sa.MAX_RECENT + 2):
        p = tmp_path / f"s{i}.fourtle.json"
        window.doc.set_level(i % 5)
        sa.save_session_file(window, p)
        paths.append(str(p))
    acts = window.session_actions
    assert acts.recent_files() == paths[::-1][:sa.MAX_RECENT]
    os.remove(paths[-1])
    acts.recent_menu.aboutToShow.emit()
    entries = [a for a in acts.recent_menu.actions() if a.data()]
    assert [a.data() for a in entries] == paths[-2::-1][:sa.MAX_RECENT - 1]
    assert entries[0].text() == f"&1 {os.path.basename(paths[-2])}"
    entries[3].trigger()  # opens s{n-5}
    assert window.doc.level == (len(paths) - 5) % 5
    assert acts.recent_files()[0] == paths[-5]


def test_last_session_is_restored_at_start(qtbot, settings, tmp_path):
    path = tmp_path / "last.fourtle.json"
    save_session(path, Session(ODD, 5, {"mesh": {"true_shape": True}}, None, 3))
    settings.setValue("Sessions/last", str(path))
    win = MainWindow(Document(throttle_ms=0), settings)
    qtbot.addWidget(win)
    assert win.doc.triangle.vertices == ODD.vertices and win.doc.level == 5 and win.doc.selected == 3
    assert win.mesh_view.true_shape.isChecked()
    assert win.doc.undo_stack.count() == 0  # nothing to undo at start
    assert "Restored the last session" in win.statusBar().currentMessage()
    assert win.session_actions.path == str(path)


def test_corrupt_last_session_is_reported_and_the_default_shown(qtbot, settings, tmp_path):
    path = tmp_path / "last.fourtle.json"
    path.write_text('{"format": "fourtle-session", "version": 1, "vertices": [[0, 0], [1, 0]')
    settings.setValue("Sessions/last", str(path))
    win = MainWindow(Document(throttle_ms=0), settings)
    qtbot.addWidget(win)
    assert win.doc.triangle.name == "T1"
    msg = win.statusBar().currentMessage()
    assert "could not be restored" in msg and "truncated" in msg
    assert not messages(win)  # reported in the status bar, no box at start


def test_the_real_picture_dialog_exports(window, qtbot, tmp_path):
    out = tmp_path / "dialog.png"

    def fill_in():
        dlg = QtWidgets.QApplication.activeModalWidget()
        assert isinstance(dlg, ea.PictureDialog)
        dlg.path.setText(str(out))
        dlg.resize_box.setChecked(True)
        dlg.width_box.setValue(300)
        dlg.height_box.setValue(200)
        dlg.scale.setValue(1.5)
        dlg.accept()

    QtCore.QTimer.singleShot(0, fill_in)
    assert window.export_actions.export_picture("evolution") is True
    assert pixels(out).shape[:2] == (300, 450)  # laid out at 300 x 200, drawn at 1.5 x
