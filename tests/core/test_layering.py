"""fourtle.core and fourtle.io never import Qt (the rule an import-linter contract would keep)."""

import pkgutil
import subprocess
import sys

import fourtle.core
import fourtle.io


def test_core_and_io_import_no_qt():
    mods = [f"fourtle.core.{m.name}" for m in pkgutil.iter_modules(fourtle.core.__path__)]
    mods += [f"fourtle.io.{m.name}" for m in pkgutil.iter_modules(fourtle.io.__path__)]
    code = (
        "import sys\n"
        + "".join(f"import {m}\n" for m in mods)
        + "bad = [m for m in sys.modules if m.split('.')[0] in ('PySide6', 'shiboken6', 'pyqtgraph')"
        " or m.startswith('fourtle.gui')]\n"
        "print(','.join(bad))\n"
    )
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert p.stdout.strip() == "", p.stdout
    assert len(mods) >= 8


def test_fourtle_top_level_imports_no_qt():
    p = subprocess.run([sys.executable, "-c", "import sys, fourtle, fourtle.cli; "
                        "print([m for m in sys.modules if m.startswith(('PySide6', 'pyqtgraph'))])"],
                       capture_output=True, text=True, check=True)
    assert p.stdout.strip() == "[]"
