"""GUI tests: offscreen Qt, real mouse events, and any Qt warning fails the test."""

import os

# before anything imports Qt: there is no screen on CI machines
os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import pyqtgraph as pg  # noqa: E402
import pytest  # noqa: E402
from PySide6 import QtCore  # noqa: E402

# pyqtgraph drops mouse moves closer together than 10 ms; a test drags faster than a hand
pg.setConfigOption("mouseRateLimit", -1)
pg.setConfigOptions(antialias=False, foreground="k", background="w")

# the offscreen platform plugin cannot resize a window to its size hints and says so once per
# window; it is a property of the test platform, not of fourtle
BENIGN = (r"This plugin does not support propagateSizeHints\(\)",)


def pytest_collection_modifyitems(config, items):
    """Every GUI test of this suite fails on a Qt warning (pytest-qt's own markers).

    The exporters' tests (test_export*.py) belong to another component and keep their own rules.
    """
    for item in items:
        path = str(item.path)
        if os.sep + os.path.join("tests", "gui") + os.sep in path and "test_export" not in os.path.basename(path):
            item.add_marker(pytest.mark.qt_log_level_fail("WARNING"))
            item.add_marker(pytest.mark.qt_log_ignore(*BENIGN, extend=True))


@pytest.fixture
def settings(tmp_path):
    """A settings file of the test's own: the user's fourtle settings are never read or written."""
    return QtCore.QSettings(str(tmp_path / "fourtle.ini"), QtCore.QSettings.Format.IniFormat)


@pytest.fixture
def mesh_view_of(qtbot):
    """``make(triangle, level, size=(640, 420))``: a MeshView of its own Document, shown and fitted."""
    from fourtle.gui.document import Document
    from fourtle.gui.views.mesh_view import MeshView

    def make(triangle, level, size=(640, 420)):
        mv = MeshView(Document(triangle, level=level, throttle_ms=0))
        qtbot.addWidget(mv)
        mv.resize(*size)
        mv.show()
        qtbot.waitExposed(mv)
        mv.fit()
        return mv

    return make


@pytest.fixture
def window(qtbot, settings):
    """The whole window on the paper's T4 at level 4, shown offscreen."""
    from fourtle import preset
    from fourtle.gui.document import Document
    from fourtle.gui.main_window import MainWindow

    doc = Document(preset("T4"), level=4, throttle_ms=0)
    win = MainWindow(doc, settings)
    qtbot.addWidget(win)
    win.resize(1400, 900)
    win.show()
    qtbot.waitExposed(win)
    yield win
    win.mesh_view.set_playing(False)
