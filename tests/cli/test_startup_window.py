"""Start-up of the window (issue 20 item 8): the views behind tabs are built when first shown.

The window builds the editors and paints its first frame; the mesh view and the strip (in front at
start) are built right after that frame (MainWindow.AFTER_FIRST_FRAME), and the bounds, sequence,
evolution, counts, class graph, comparison, atlas, audit and Mesh workspace later (MainWindow.LazyView):
their modules are not even imported.  A view is built when its dock is
shown or when anything asks for it, decorated then (the export context menu), and sessions see no
unsaved work in a workspace that was never built.  Each check runs in a fresh offscreen interpreter.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import fourtle

SRC = str(Path(fourtle.__file__).resolve().parents[1])

LAZY_MODULES = ("bounds_panel", "sequence_panel", "evolution_view", "counts_panel", "class_graph_view",
                "comparison_view", "atlas_view", "audit_panel", "mesh_workspace")

CHILD = r"""
import json, os, sys, tempfile
from PySide6 import QtCore, QtWidgets
from fourtle.gui.app import application
from fourtle.gui.launch import build_window
app = application()
settings = QtCore.QSettings(os.path.join(tempfile.mkdtemp(), "f.ini"), QtCore.QSettings.Format.IniFormat)
win = build_window(settings=settings)
before_show = {"built": sorted(win._built_views), "pending": win.first_frame_pending(),
               "modules": sorted(m.rsplit(".", 1)[1] for m in sys.modules if m.startswith("fourtle.gui.views."))}
win.resize(1280, 760)
win.show()
for _ in range(3):
    app.processEvents()
out = {"before_show": before_show, "pending": win.first_frame_pending(),
       "mesh_in_dock": win.docks["mesh"].widget() is win.mesh_view,
       "strip_in_dock": win.docks["strip"].widget() is win.strip_view,
       "built": sorted(win._built_views),
       "modules": sorted(m.rsplit(".", 1)[1] for m in sys.modules if m.startswith("fourtle.gui.views.")),
       "arrangement": win.arrangement,
       "placeholders": sorted(n for n, d in win.docks.items() if d.widget().objectName().startswith("placeholder_")),
       "modified": win.session_actions.modified()}
counts = win.counts_panel                       # asked for: built now, in its dock, with its menu
out["counts_in_dock"] = win.docks["counts"].widget() is counts
out["counts_menu"] = counts.contextMenuPolicy() == QtCore.Qt.ContextMenuPolicy.CustomContextMenu
out["counts_width"] = counts.table.horizontalHeader().width()
out["counts_again"] = win.counts_panel is counts
win.go_to("comparison")                         # shown: built
app.processEvents()
out["after_go_to"] = sorted(win._built_views)
out["comparison_in_dock"] = win.docks["comparison"].widget() is win.comparison_view
ws = win.mesh_workspace                         # the Mesh workspace: asked for, built, connected
out["workspace_in_dock"] = win.docks["workspace"].widget() is ws and win.mesh_actions.workspace is ws
out["modified_after"] = win.session_actions.modified()
win.close()
print(json.dumps(out))
"""


def _child(code: str, **env) -> dict:
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", PYTHONPATH=os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")]),
               **env)
    env.pop("FOURTLE_STARTUP_PROBE", None)
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_the_views_behind_tabs_are_built_when_first_shown_or_asked_for():
    out = _child(CHILD)
    # before its first frame the window has the editors only: the mesh and the strip come after it
    assert out["before_show"]["built"] == [] and out["before_show"]["pending"] is True
    assert not {"mesh_view", "strip_view"} & set(out["before_show"]["modules"])
    assert {"editor", "shape_editor"} <= set(out["before_show"]["modules"])
    assert out["pending"] is False and out["mesh_in_dock"] and out["strip_in_dock"]
    assert out["arrangement"] == "compact"  # 1280×760: mesh and strip in front, every other view a tab
    assert out["built"] == ["mesh", "strip"]  # the views behind tabs (and the optional ones) are not built
    assert not set(out["modules"]) & set(LAZY_MODULES), out["modules"]  # nor imported
    assert {"editor", "mesh_view", "strip_view", "shape_editor"} <= set(out["modules"])
    assert set(out["placeholders"]) == {"bounds", "sequence", "evolution", "counts", "graph", "comparison",
                                        "atlas", "audit", "workspace"}
    assert out["modified"] is False
    assert out["counts_in_dock"] and out["counts_menu"] and out["counts_again"]
    assert out["counts_width"] > 100  # laid out at its tab group's size, though behind a tab
    assert out["after_go_to"] == ["comparison", "counts", "mesh", "strip"]
    assert out["comparison_in_dock"] and out["workspace_in_dock"]
    assert out["modified_after"] is False  # an empty workspace is no unsaved work


def test_the_first_paint_probe_reports_and_quits():
    """``FOURTLE_STARTUP_PROBE=quit`` (benchmarks/bench_startup.py): the window prints the time of its
    first painted frame and quits as File > Quit does (exit 0)."""
    import tempfile

    home = tempfile.mkdtemp()
    os.makedirs(os.path.join(home, ".config", "fourtle"))
    with open(os.path.join(home, ".config", "fourtle", "fourtle.conf"), "w") as f:
        f.write("[Help]\nfirstStartShown=true\n")
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", FOURTLE_STARTUP_PROBE="quit", HOME=home,
               XDG_CONFIG_HOME=os.path.join(home, ".config"),
               PYTHONPATH=os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, "-m", "fourtle", "--preset", "T2"], env=env, capture_output=True, text=True,
                       timeout=180)
    assert r.returncode == 0, r.stderr
    stamps = [line for line in r.stderr.splitlines() if line.startswith("fourtle-first-paint ")]
    assert len(stamps) == 1 and float(stamps[0].split()[1]) > 0
    # with where the time went: the process's CPU, its main thread's and that thread's wait for a core
    acct = dict(w.split("=") for w in stamps[0].split()[2:])
    has_schedstat = os.path.exists(f"/proc/self/task/{os.getpid()}/schedstat")
    assert set(acct) == ({"cpu", "main", "queued"} if has_schedstat else {"cpu"})
    assert 0 < float(acct["cpu"]) < 600 and all(float(v) >= 0 for v in acct.values())
    # and the frame with the mesh and the strip, built after the first one
    drawn = [line for line in r.stderr.splitlines() if line.startswith("fourtle-views-drawn ")]
    assert len(drawn) == 1 and float(drawn[0].split()[1]) >= float(stamps[0].split()[1])


def test_a_view_after_the_first_frame_is_built_when_asked_for_and_play_reaches_it():
    """Anything asking for the mesh view before the first frame (a session, an export, a test) gets it
    built then; the Play action, the play interval saved and the tooltip's level are the view's."""
    code = r"""
import json, os, tempfile
from PySide6 import QtCore
from fourtle.gui.app import application
from fourtle.gui.launch import build_window
from fourtle.gui import main_window
from fourtle.gui.views import mesh_view
app = application()
settings = QtCore.QSettings(os.path.join(tempfile.mkdtemp(), "f.ini"), QtCore.QSettings.Format.IniFormat)
settings.setValue("MeshView/playIntervalMs", 250)
win = build_window(settings=settings)
view = win.mesh_view
out = {"built": sorted(win._built_views), "in_dock": win.docks["mesh"].widget() is view,
       "interval": view.play_timer.interval(), "same_level": main_window.MAX_DRAWN_LEVEL == mesh_view.MAX_DRAWN_LEVEL,
       "tip": win.act_play.toolTip()}
win.act_play.setChecked(True)
out["playing"] = view.play.isChecked()
view.set_playing(False)
out["unchecked"] = not win.act_play.isChecked()
win.close()
print(json.dumps(out))
"""
    out = _child(code)
    assert out["built"] == ["mesh"] and out["in_dock"] and out["interval"] == 250
    assert out["same_level"] and "0 … 9" in out["tip"]
    assert out["playing"] and out["unchecked"]


LAZY_CHILD = r"""
import json, os, sys, tempfile
from PySide6 import QtCore
import pyqtgraph as pg
from fourtle.gui.app import application
from fourtle.gui.launch import build_window
app = application()
settings = QtCore.QSettings(os.path.join(tempfile.mkdtemp(), "f.ini"), QtCore.QSettings.Format.IniFormat)
win = build_window(settings=settings)
win.resize(1280, 760)
win.show()
for _ in range(5):
    app.processEvents()
heavy = ("html", "fourtle.io.session", "fourtle.gui.dialogs")
plots = [w.getPlotItem() for w in win.findChildren(pg.PlotWidget)]
out = {"pending": win.first_frame_pending(), "imported": [m for m in heavy if m in sys.modules],
       "style": [type(app.style()).__name__, app.style().baseStyle().name()],
       "viridis": "viridis" in pg.colormap._mapCache, "plots": len(plots),
       "menus_built": [p.menu_built() for p in plots],
       "about": win.act_about.text(), "exact": win.act_exact.text() if hasattr(win, "act_exact") else None}
from fourtle.gui.views import mesh_view
out["colormap_same"] = mesh_view._COLORMAP is mesh_view.colormap() is pg.colormap.get("viridis")
from fourtle.gui.actions.sessions import current_session
s = current_session(win)                        # a session asked for: io.session imported then
out["session"] = [type(s).__module__, s.level, "fourtle.io.session" in sys.modules]
out["help"] = "<h3>" in win.editor.whatsThis()
from fourtle.gui import dialogs                 # the About box: imported when first opened
shown = []
dialogs.AboutDialog.exec = lambda self: shown.append(self.windowTitle()) or 0
win.act_about.trigger()
out["about_shown"] = shown
win.close()
print(json.dumps(out))
"""


def test_the_window_starts_without_what_its_first_frames_do_not_use():
    """The dialogs, the session files' module, :mod:`html`, viridis and the plots' option menus are
    there when asked for, not loaded or built at start (issue 20 item 8)."""
    out = _child(LAZY_CHILD)
    assert out["pending"] is False and out["plots"] >= 4
    assert out["style"] == ["IconCachingStyle", "fusion"]  # the default style, its docks' icons made once
    assert out["imported"] == [] and out["viridis"] is False
    assert out["menus_built"] == [False] * out["plots"]
    assert out["about"] == "&About fourtle" and out["exact"] == "&Enter triangle exactly…"
    assert len(out["about_shown"]) == 1
    assert out["colormap_same"] is True
    assert out["session"] == ["fourtle.io.session", 6, True]
    assert out["help"] is True
