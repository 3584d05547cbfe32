"""Run the real ``fourtle`` on a screen of a given size and read what its window reported
(helpers of test_fit_screen.py and test_start.py; not a test module)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from fourtle.gui import fit

FOURTLE = Path(sys.executable).with_name("fourtle")  # the console entry of this venv
HOLE = Path(__file__).resolve().parents[2] / "src" / "fourtle" / "resources" / "meshes" / "hole.msh"


def clean_env(home: Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM", "XAUTHORITY", "XDG_SESSION_TYPE",
                        "QT_SCALE_FACTOR", fit.REPORT_ENV)}
    (home / ".config").mkdir(parents=True, exist_ok=True)
    env.update(HOME=str(home), XDG_CONFIG_HOME=str(home / ".config"), **extra)
    return env


def screen(tmp_path: Path, w: int, h: int) -> str:
    """A ``QT_QPA_PLATFORM`` value: the offscreen platform with one screen of w×h pixels."""
    conf = tmp_path / f"screen-{w}x{h}.json"
    conf.write_text(json.dumps({"screens": [{"name": "fit", "x": 0, "y": 0, "width": w, "height": h,
                                             "logicalDpi": 96, "logicalBaseDpi": 96, "dpr": 1}]}))
    return f"offscreen:configfile={conf}"


def run_window(args: list[str], env: dict[str, str], tmp_path: Path, timeout: float = 120):
    """Start ``fourtle ARGS``; once its window reported itself, SIGTERM it (File > Quit's path).

    Returns ``(returncode, stderr, report or None)``; no report means no window was laid out.
    The offscreen platform's note on every window is left out of stderr."""
    out = tmp_path / "report.json"
    if out.exists():
        out.unlink()
    proc = subprocess.Popen([str(FOURTLE), *args], env=dict(env, **{fit.REPORT_ENV: str(out)}),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None and not out.exists():
        time.sleep(0.1)
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    try:
        _stdout, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        _stdout, err = proc.communicate()
    report = json.loads(out.read_text()) if out.exists() else None
    # what the offscreen platform says of every window: not fourtle's
    err = "".join(line for line in err.splitlines(keepends=True)
                  if line.strip() != "This plugin does not support propagateSizeHints()")
    return proc.returncode, err, report


def inside(rect: list[int], area: list[int]) -> bool:
    x, y, w, h = rect
    ax, ay, aw, ah = area
    return ax <= x and ay <= y and x + w <= ax + aw and y + h <= ay + ah
