"""The window fits the screen it opens on, and every view keeps a usable size (issue 16, item 1).

The real console entry (the venv's ``fourtle``) is started as a user starts it, on an offscreen
screen of a given size (Qt's ``offscreen:configfile=`` platform) or on Xvfb (test_x11.py); with
``FOURTLE_WINDOW_REPORT`` it writes, once laid out, where the window is and what each view got
(fourtle.gui.fit.layout_report: every dock brought in front of its tab group in turn).  In-process
tests check the arrangement at sizes a screen cannot give a subprocess cheaply.
"""

from __future__ import annotations

import pytest
from PySide6 import QtCore

from fourtle.gui import fit

from window_process import FOURTLE, HOLE, clean_env, inside, run_window, screen  # noqa: E402,F401


def usable(report: dict) -> list[str]:
    """What is too small, as sentences; the Mesh workspace's own statistics plots are the
    workspace's (mesh_workspace.py) and not counted here, its mesh picture is."""
    return [u for u in report["undersized"]
            if not (u.startswith("workspace: plot") and "'workspacePlot'" not in u)]


@pytest.mark.parametrize("w, h", [(1280, 800), (1920, 1080), (2560, 1440)])
def test_the_real_fourtle_fits_the_screen_and_every_view_is_usable(tmp_path, w, h):
    rc, err, r = run_window(["--preset", "T1"], clean_env(tmp_path, QT_QPA_PLATFORM=screen(tmp_path, w, h)),
                            tmp_path)
    assert rc == 0 and r is not None, err
    assert r["available"] == [0, 0, w, h]
    assert inside(r["frame"], r["available"]), r["frame"]
    # the screen's area (the frame fills it), at most the old default of 1600×1000
    if w <= 1600:
        assert r["frame"] == [0, 0, w, h]
    else:
        assert r["geometry"][2:] == [1600, 1000]
    assert usable(r) == [], r["undersized"]
    v = r["views"]
    assert min(v["editor"]["width"], v["shape_editor"]["width"]) >= fit.MIN_EDITOR_WIDTH
    for name in ("mesh", "strip", "evolution", "counts", "sequence", "atlas"):
        assert v[name]["plots"], name  # each was measured in front of its tabs
    for name in ("bounds", "sequence", "counts", "audit"):
        assert v[name]["tables"] and all(t["rows"] >= fit.MIN_TABLE_ROWS for t in v[name]["tables"]), name


def test_with_qt_scale_factor_2_nothing_is_cut(tmp_path):
    """A 2560×1600 screen at scale 2 is 1280×800 logical pixels: the window fits and no view is
    below its usable size, in logical pixels."""
    env = clean_env(tmp_path, QT_QPA_PLATFORM=screen(tmp_path, 2560, 1600), QT_SCALE_FACTOR="2")
    rc, err, r = run_window(["--preset", "needle"], env, tmp_path)
    assert rc == 0 and r is not None, err
    assert r["device_pixel_ratio"] == 2.0 and r["available"] == [0, 0, 1280, 800]
    assert inside(r["frame"], r["available"])
    assert usable(r) == [], r["undersized"]
    assert all(not v["scrolled"] for v in r["views"].values())


def test_a_mesh_opened_at_1280x800_leaves_every_view_usable(tmp_path):
    env = clean_env(tmp_path, QT_QPA_PLATFORM=screen(tmp_path, 1280, 800))
    rc, err, r = run_window([str(HOLE)], env, tmp_path)
    assert rc == 0 and r is not None, err
    assert r["mesh"]["path"] == str(HOLE) and r["mesh"]["dock_in_front"]
    assert inside(r["frame"], r["available"])
    # before, the workspace squeezed the counts to 2 rows and the editors to ~150 px
    assert usable(r) == [], r["undersized"]
    assert r["views"]["workspace"]["width"] >= 600


@pytest.mark.parametrize("saved", [(2500, 1400), (1700, 1000)])
def test_a_geometry_saved_on_a_larger_screen_is_fitted(qapp, tmp_path, saved):
    """The layout saved by a larger window (side by side; tabbed, as at 1280×800, but larger),
    restored by the real fourtle on a 1280×800 screen: fitted, and the docks sized anew (the
    editors absorbed all the shrinking, 188 px wide)."""
    from fourtle.gui.launch import build_window

    conf = tmp_path / "home" / ".config" / "fourtle" / "fourtle.conf"
    conf.parent.mkdir(parents=True)
    settings = QtCore.QSettings(str(conf), QtCore.QSettings.Format.IniFormat)
    win = build_window(settings=settings)
    win.resize(*saved)
    win.move(30, 20)
    win.show()
    qapp.processEvents()
    assert win.arrangement == ("wide" if saved[0] > 2000 else "compact")
    win.save_settings()
    win.close()
    win.deleteLater()
    qapp.processEvents()
    env = clean_env(tmp_path / "home", QT_QPA_PLATFORM=screen(tmp_path, 1280, 800))
    rc, err, r = run_window([], env, tmp_path)
    assert rc == 0 and r is not None, err
    assert inside(r["frame"], [0, 0, 1280, 800]), r["frame"]
    assert r["arrangement"] == "compact"  # side-by-side docks would not fit
    assert usable(r) == [], r["undersized"]


@pytest.fixture
def bare_window(qapp, settings):
    from fourtle import preset
    from fourtle.gui.document import Document
    from fourtle.gui.main_window import MainWindow

    made = []

    def make(w: int, h: int):
        doc = Document(preset("T2"), level=6, throttle_ms=0)
        win = MainWindow(doc, settings)
        doc.setParent(win)
        win.resize(w, h)
        win.show()
        for _ in range(4):
            qapp.processEvents()
        made.append(win)
        return win

    yield make
    for win in made:
        win.close()
        win.deleteLater()
    qapp.processEvents()


def test_large_windows_use_the_room(bare_window):
    """At 1920×1080 and 2560×1440 the docks stand side by side (no tabs but the two small groups),
    every view usable, and each view of the larger window at least as large."""
    sizes = {}
    for w, h in ((1280, 800), (1920, 1080), (2560, 1440)):
        win = bare_window(w, h)
        assert win.arrangement == fit.arrangement_for(QtCore.QSize(w, h))
        views = fit.measure_views(win)
        assert fit.undersized(views) == [], (w, h)
        sizes[w] = views
    assert fit.arrangement_for(QtCore.QSize(1920, 1080)) == "wide"
    for name in ("editor", "shape_editor", "counts", "strip"):
        area = [sizes[w][name]["width"] * sizes[w][name]["height"] for w in (1280, 1920, 2560)]
        assert area[0] < area[2] and area[1] <= area[2], (name, area)


def test_reset_layout_takes_the_arrangement_of_the_present_size(bare_window, qapp):
    win = bare_window(1280, 800)
    assert win.arrangement == "compact"
    assert win.docks["atlas"] in win.tabifiedDockWidgets(win.docks["mesh"])
    win.resize(2400, 1300)
    qapp.processEvents()
    win.docks["counts"].hide()
    win.reset_layout()
    for _ in range(4):
        qapp.processEvents()
    assert win.arrangement == "wide" and win.docks["counts"].isVisible()
    assert win.docks["atlas"] in win.tabifiedDockWidgets(win.docks["evolution"])
    assert win.docks["workspace"].isHidden()  # no mesh open: reset shows no empty workspace
    assert fit.undersized(fit.measure_views(win)) == []
    assert not win.hide_stray_tab_bars()  # the bars left by the move were hidden as they appeared
    win.resize(1280, 800)
    win.reset_layout()
    for _ in range(4):
        qapp.processEvents()
    assert win.arrangement == "compact"
    assert fit.undersized(fit.measure_views(win)) == []


def test_fit_rect_shrinks_and_moves_into_the_area():
    area = QtCore.QRect(0, 0, 1280, 800)
    assert fit.fit_rect(QtCore.QRect(100, 50, 2560, 1440), area) == area
    assert fit.fit_rect(QtCore.QRect(900, 600, 800, 600), area) == QtCore.QRect(480, 200, 800, 600)
    assert fit.first_geometry(QtCore.QRect(0, 0, 2560, 1440)) == QtCore.QRect(480, 220, 1600, 1000)
    assert fit.first_geometry(QtCore.QRect(0, 30, 1280, 770)) == QtCore.QRect(0, 30, 1280, 770)


def test_go_to_brings_each_view_in_front_of_its_tabs(bare_window, qapp, qtbot):
    win = bare_window(1280, 800)
    names = [n for n in win.GO_TO if n != "workspace"]  # the workspace is shown by a mesh opening
    for name in names:
        others = [o for o in win.tabifiedDockWidgets(win.docks[name])]
        assert others, name  # a tab among others at 1280x800
        win.go_to_actions[name].trigger()
        qapp.processEvents()
        assert not win.docks[name].visibleRegion().isEmpty(), name
        assert all(o.visibleRegion().isEmpty() for o in others), name
    keys = [win.go_to_actions[n].shortcut().toString() for n in win.GO_TO]
    assert keys == [f"Alt+{i}" for i in range(1, 10)]
    # the shortcut itself, as typed
    win.activateWindow()
    qtbot.waitUntil(lambda: win.isActiveWindow(), timeout=3000)
    qtbot.keyClick(win.editor.plot, QtCore.Qt.Key.Key_3, QtCore.Qt.KeyboardModifier.AltModifier)
    qapp.processEvents()
    assert not win.docks["sequence"].visibleRegion().isEmpty()


def test_a_session_saved_side_by_side_opens_tabbed_in_a_small_window(bare_window, qapp):
    from fourtle.gui.actions.sessions import apply_session, current_session

    big = bare_window(2400, 1300)
    assert big.arrangement == "wide"
    session = current_session(big)
    small = bare_window(1280, 800)
    notes = apply_session(small, session, name="big.fourtle.json")
    for _ in range(4):
        qapp.processEvents()
    assert small.arrangement == "compact"
    assert any("another size" in n for n in notes), notes
    assert fit.undersized(fit.measure_views(small)) == []
