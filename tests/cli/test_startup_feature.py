"""Start-up of the window (issue 20 item 8): PySide's import hook asks each module's file, not its lines.

Once ``shiboken6`` is imported, PySide's hook asks of every module imported afterwards whether its
source mentions ``PySide6`` (``shibokensupport.feature``), by ``inspect.getsource``, which reads and
decodes each whole file into ``linecache`` and keeps it there.  ``fourtle`` (the window's imports
beside the display probe, ``cli._probe_screen_while_importing``) asks the file's bytes instead
(``gui.app.quick_feature_checks``).  Checked in a fresh interpreter, as the window starts: the hook
records for every module what PySide's own check says of it, and no module's source is left in
``linecache``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import fourtle

SRC = str(Path(fourtle.__file__).resolve().parents[1])

CHILD = r"""
import json, linecache, sys
from fourtle import cli
# the window's imports, as `fourtle` makes them beside the display probe (no X server at :98)
choice = cli._probe_screen_while_importing()
import shibokensupport.feature as feature
quick = feature._mod_uses_pyside
original = getattr(quick, "original", quick)
records = dict(feature.pyside_feature_dict)
cached = sorted(f for f in linecache.cache if "pyqtgraph" in f or f.endswith(("main_window.py", "items.py")))
checked = {name: value for name, value in records.items() if name in sys.modules and value in (0, -1)}
said = {name: (0 if original(sys.modules[name]) else -1) for name in checked}
print(json.dumps({"platform": choice.platform, "quick": bool(getattr(quick, "fourtle_quick", False)),
                  "checked": len(checked), "differ": sorted(n for n in checked if checked[n] != said[n]),
                  "mentions": sorted(n for n, v in checked.items() if v == 0),
                  "window_modules": [m for m in cli.WINDOW_MODULES if m not in sys.modules],
                  "cached": cached}))
"""


def _child(code: str) -> dict:
    env = dict(os.environ, DISPLAY=":98", QT_QPA_PLATFORM="xcb",
               PYTHONPATH=os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")]))
    env.pop("WAYLAND_DISPLAY", None)
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_the_window_imports_keep_no_module_source_and_pyside_records_the_same():
    out = _child(CHILD)
    assert out["platform"] is None  # nothing listens at :98: the headless answer, after the imports
    assert out["window_modules"] == []  # every module of the window was imported beside the probe
    assert out["quick"] is True
    # PySide's hook asked of pyqtgraph's and fourtle's modules (hundreds), and recorded for each what
    # its own check says: 0 for a module that mentions PySide6, -1 for one that does not
    assert out["checked"] > 150
    assert out["differ"] == []
    assert "fourtle.gui.items" in out["mentions"] and "pyqtgraph.Qt" in out["mentions"]
    # and no source was read into linecache for it (inspect.getsource keeps every file it reads;
    # PySide's own check above, asked afterwards, reads them)
    assert out["cached"] == []
