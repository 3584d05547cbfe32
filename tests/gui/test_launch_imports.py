"""Opening the window does not import what only an explicit action needs (a launch is the
first thing every user waits for)."""

from __future__ import annotations

import os
import subprocess
import sys

CHILD = r"""
import os, sys, tempfile
from PySide6 import QtCore
from fourtle.gui.app import application
from fourtle.gui.launch import build_window
app = application()
settings = QtCore.QSettings(os.path.join(tempfile.mkdtemp(), "f.ini"), QtCore.QSettings.Format.IniFormat)
win = build_window(settings=settings)
win.show()
app.processEvents()
print(sorted(m for m in ("skfem", "scipy", "matplotlib", "gmsh", "triangle") if m in sys.modules))
win.close()
"""


def test_the_window_opens_without_importing_scikit_fem_or_scipy():
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    out = subprocess.run([sys.executable, "-c", CHILD], env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    # scikit-fem (with scipy) is imported when the workspace compares with it, not at launch:
    # importing it was 0.6 s of every launch
    assert out.stdout.strip().splitlines()[-1] == "[]"
