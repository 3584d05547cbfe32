"""The window on a real X server (Xvfb, the xcb platform), and the fallbacks without a usable one.

Every run is a subprocess with a temporary HOME and XDG_CONFIG_HOME, so the user's settings are
never read or written.  The X tests need ``xvfb-run`` (and ``xauth``), which CI installs.
"""

from __future__ import annotations

import configparser
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

DRIVER = Path(__file__).with_name("x11_driver.py")
FOURTLE = Path(sys.executable).with_name("fourtle")  # the console entry of this venv
HEADLESS_LINE = "so here is the headless analysis of the paper's T1 instead"

needs_xvfb = pytest.mark.skipif(shutil.which("xvfb-run") is None or shutil.which("xauth") is None,
                                reason="xvfb-run and xauth are not installed (apt-get install xvfb xauth)")


def clean_env(home: Path, **extra: str) -> dict[str, str]:
    """The environment of a user with no screen variables and a home of the test's own."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM", "XAUTHORITY", "XDG_SESSION_TYPE")}
    (home / ".config").mkdir(parents=True, exist_ok=True)
    env.update(HOME=str(home), XDG_CONFIG_HOME=str(home / ".config"), **extra)
    return env


def xvfb(args: list[str], env: dict[str, str], timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24", *args], env=env,
                          capture_output=True, text=True, timeout=timeout)


@needs_xvfb
def test_window_on_x11_drag_screenshot_quit(tmp_path):
    shot = tmp_path / "x11.png"
    p = xvfb([sys.executable, str(DRIVER), "window", str(shot)], clean_env(tmp_path, QT_QPA_PLATFORM="xcb"))
    assert p.returncode == 0, (p.stdout, p.stderr)
    assert p.stderr == ""  # no Qt warning, nothing else either
    r = json.loads(p.stdout.strip().splitlines()[-1])
    assert r["platform"] == "xcb" and r["qt_messages"] == []
    assert r["before"] != r["after"]  # the drag moved vertex C
    assert r["after"][0] > r["before"][0] and r["after"][1] > r["before"][1]
    assert r["title"].count("fourtle") == 1 and r["title"].endswith("custom triangle *")
    assert not r["visible_after_quit"]
    from PySide6 import QtGui

    img = QtGui.QImage(str(shot))
    assert (img.width(), img.height()) == (1600, 1000)
    colours = {img.pixel(x, y) for x in range(0, 1600, 40) for y in range(0, 1000, 40)}
    assert len(colours) > 10  # a real window was drawn, not a blank screen


@needs_xvfb
@pytest.mark.parametrize("signame", ["SIGTERM", "SIGINT"])
def test_fourtle_on_x11_quits_on_signal_and_saves_layout(tmp_path, signame):
    """The real ``fourtle`` opens its window on X, and SIGTERM/SIGINT close it as File > Quit does."""
    assert FOURTLE.exists(), FOURTLE
    p = xvfb([sys.executable, str(DRIVER), "watch", signame, str(FOURTLE)],
             clean_env(tmp_path, QT_QPA_PLATFORM="xcb"))
    assert p.returncode == 0, (p.stdout, p.stderr)
    r = json.loads(p.stdout.strip().splitlines()[-1])
    assert r["title"] is not None, r  # its window was mapped on the X server
    assert r["title"] == "fourtle — 4T-LE Explorer — T1"  # the application name is not appended again
    assert r["returncode"] == 0, r
    assert r["stderr"] == "" and r["stdout"] == ""  # no Qt warning, no headless fallback
    conf = tmp_path / ".config" / "fourtle" / "fourtle.conf"
    assert conf.exists()
    ini = configparser.ConfigParser(interpolation=None)
    ini.read(conf, encoding="utf-8")
    assert ini.has_option("MainWindow", "state") and ini.has_option("MainWindow", "geometry")


@needs_xvfb
def test_x_server_refusing_the_connection_falls_back(tmp_path):
    p = xvfb(["env", "XAUTHORITY=/nonexistent", str(FOURTLE)], clean_env(tmp_path))
    assert p.returncode == 0, p.stderr
    err = p.stderr.strip().splitlines()
    assert len(err) == 1 and "refused the connection" in err[0] and HEADLESS_LINE in err[0], err
    assert p.stdout.strip()  # the headless analysis followed


def _free_display() -> str:
    n = 97
    while os.path.exists(f"/tmp/.X11-unix/X{n}") or os.path.exists(f"/tmp/.X{n}-lock"):
        n += 1
    return f":{n}"


@pytest.mark.parametrize("screen, reason", [
    ({}, "no screen found"),
    ({"DISPLAY": "stale"}, "no X server answers"),
    ({"WAYLAND_DISPLAY": "wayland-bogus", "XDG_RUNTIME_DIR": "runtime"}, "no Wayland compositor answers"),
    ({"DISPLAY": "stale", "QT_QPA_PLATFORM": "xcb"}, "no X server answers"),
    ({"WAYLAND_DISPLAY": "wayland-bogus", "XDG_RUNTIME_DIR": "runtime", "QT_QPA_PLATFORM": "wayland"},
     "no Wayland compositor answers"),
    ({"DISPLAY": "not a display"}, "is not an X display name"),
])
def test_no_usable_screen_falls_back_to_headless(tmp_path, screen, reason):
    extra = dict(screen)
    if extra.get("DISPLAY") == "stale":
        extra["DISPLAY"] = _free_display()
    if "XDG_RUNTIME_DIR" in extra:
        (tmp_path / "runtime").mkdir()
        extra["XDG_RUNTIME_DIR"] = str(tmp_path / "runtime")
    p = subprocess.run([str(FOURTLE)], env=clean_env(tmp_path, **extra), capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    err = p.stderr.strip().splitlines()
    assert len(err) == 1 and reason in err[0] and HEADLESS_LINE in err[0], err
    assert "T1" in p.stdout and "K" in p.stdout  # the headless analysis followed


def _report_on_x(tmp_path, size: str, args: list[str]) -> dict:
    """The real ``fourtle ARGS`` on an Xvfb screen of ``size``, its window's report (x11_driver.py)."""
    out = tmp_path / "report.json"
    p = subprocess.run(["xvfb-run", "-a", "-s", f"-screen 0 {size}x24", sys.executable, str(DRIVER), "report",
                        str(out), str(FOURTLE), *args], env=clean_env(tmp_path, QT_QPA_PLATFORM="xcb"),
                       capture_output=True, text=True, timeout=240)
    assert p.returncode == 0, (p.stdout, p.stderr)
    r = json.loads(p.stdout.strip().splitlines()[-1])
    assert r["returncode"] == 0 and r["stderr"] == "", r  # quit on SIGTERM, no Qt warning
    assert r["mapped"] and r["report"] is not None, r  # its window was mapped on the X server
    return r["report"]


def _undersized(report: dict) -> list[str]:
    # the Mesh workspace's own statistics plots are its widget's (mesh_workspace.py); its mesh counts
    return [u for u in report["undersized"] if not (u.startswith("workspace: plot") and "workspacePlot" not in u)]


@needs_xvfb
@pytest.mark.parametrize("args", [["--preset", "T1"], ["--preset", "needle"]], ids=["T1", "needle"])
def test_fourtle_on_a_1280x800_x_screen_fits_and_every_view_is_usable(tmp_path, args):
    """The window the real entry opens on a 1280×800 X screen is no larger than the screen, and every
    view, brought in front of its tabs, has editors >= 300 px wide, tables >= 6 rows, plots >= 250 px
    (at 1600×1000 it stood 320 px beyond the screen's right and bottom edges)."""
    r = _report_on_x(tmp_path, "1280x800", args)
    x, y, w, h = r["frame"]
    assert r["screen"] == [0, 0, 1280, 800] and x >= 0 and y >= 0 and x + w <= 1280 and y + h <= 800, r["frame"]
    assert (w, h) == (1280, 800)  # all of the screen
    assert r["arrangement"] == "compact"
    assert _undersized(r) == [], r["undersized"]
    assert set(r["views"]) >= {"editor", "shape_editor", "mesh", "bounds", "sequence", "strip", "evolution",
                               "counts", "atlas", "audit"}
    assert r["triangle"]["name"] == args[1]


@needs_xvfb
def test_fourtle_on_a_mesh_at_1280x800_on_x(tmp_path):
    hole = Path(__file__).resolve().parents[2] / "src" / "fourtle" / "resources" / "meshes" / "hole.msh"
    r = _report_on_x(tmp_path, "1280x800", [str(hole), "--level", "1"])
    x, y, w, h = r["frame"]
    assert x + w <= 1280 and y + h <= 800
    assert r["mesh"]["path"] == str(hole) and r["mesh"]["level"] == 1 and r["mesh"]["dock_in_front"]
    assert _undersized(r) == [], r["undersized"]
