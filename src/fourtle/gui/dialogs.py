"""Dialogs: type a triangle exactly (vertices or angles)."""

from __future__ import annotations

from fractions import Fraction

from PySide6 import QtCore, QtWidgets

from ..core.errors import FourtleError
from ..core.triangle import Triangle


def parse_number(text: str) -> float:
    """A typed number: decimal (``0.05``), exponent (``1e-3``) or fraction (``1/3``)."""
    t = text.strip().replace("−", "-")
    if not t:
        raise ValueError("empty")
    if "/" in t:
        return float(Fraction(t.replace(" ", "")))
    return float(t)


class ExactEntryDialog(QtWidgets.QDialog):
    """Enter the three vertices, or the three angles in degrees, of the triangle exactly.

    :meth:`triangle` is the result after ``accept()``; the dialog stays open with a message
    while the input is not a triangle.
    """

    def __init__(self, triangle: Triangle, parent: QtWidgets.QWidget | None = None, level: int = 0):
        super().__init__(parent)
        self._level = level
        self.setWindowTitle("Enter the triangle exactly")
        self._result: Triangle | None = None
        self.tabs = QtWidgets.QTabWidget()
        vw = QtWidgets.QWidget()
        grid = QtWidgets.QGridLayout(vw)
        self.vertex_edits: list[tuple[QtWidgets.QLineEdit, QtWidgets.QLineEdit]] = []
        grid.addWidget(QtWidgets.QLabel("x"), 0, 1)
        grid.addWidget(QtWidgets.QLabel("y"), 0, 2)
        for k, (x, y) in enumerate(triangle.vertices):
            ex, ey = QtWidgets.QLineEdit(repr(x)), QtWidgets.QLineEdit(repr(y))
            for e in (ex, ey):
                e.setToolTip("A decimal (0.05, 1e-3) or a fraction (1/3)")
            grid.addWidget(QtWidgets.QLabel(f"Vertex {'ABC'[k]}"), k + 1, 0)
            grid.addWidget(ex, k + 1, 1)
            grid.addWidget(ey, k + 1, 2)
            self.vertex_edits.append((ex, ey))
        self.tabs.addTab(vw, "Vertices")
        aw = QtWidgets.QWidget()
        form = QtWidgets.QFormLayout(aw)
        self.angle_edits = []
        for name, v in zip(("γ (largest)", "β", "α (smallest)"), triangle.angles_deg):
            e = QtWidgets.QLineEdit(f"{v:.6f}")
            e.setToolTip("Degrees, any order; the three are rescaled to sum 180°")
            form.addRow(name, e)
            self.angle_edits.append(e)
        form.addRow(QtWidgets.QLabel("Angles in degrees, in any order; rescaled to sum 180°.\n"
                                     "The triangle is laid out with its longest edge [0, 1]."))
        self.tabs.addTab(aw, "Angles")
        self.error = QtWidgets.QLabel()
        self.error.setObjectName("entryError")
        self.error.setStyleSheet("color: #c00000")
        self.error.setWordWrap(True)
        buttons = QtWidgets.QDialogButtonBox(QtWidgets.QDialogButtonBox.StandardButton.Ok
                                             | QtWidgets.QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        lay = QtWidgets.QVBoxLayout(self)
        lay.addWidget(self.tabs)
        lay.addWidget(self.error)
        lay.addWidget(buttons)
        self.setMinimumWidth(420)

    def triangle(self) -> Triangle | None:
        return self._result

    def _build(self) -> Triangle:
        if self.tabs.currentIndex() == 0:
            pts = [(parse_number(ex.text()), parse_number(ey.text())) for ex, ey in self.vertex_edits]
            return Triangle.from_vertices(pts)
        return Triangle.from_angles(*(parse_number(e.text()) for e in self.angle_edits))

    def accept(self) -> None:
        try:
            t = self._build()
        except FourtleError as e:
            return self._refuse(str(e))
        except (ValueError, ZeroDivisionError, OverflowError, ArithmeticError):
            return self._refuse("Every field must be a number, e.g. 0.25 or 1/4.")
        # the window analyses what it is given: refuse here, in the dialog, what it cannot analyse
        try:
            from .document import analyze_for_window

            analyze_for_window(t, self._level)
        except FourtleError as e:
            return self._refuse(str(e))
        except Exception as e:  # noqa: BLE001 - shown to the user; the window keeps its triangle
            return self._refuse(f"fourtle cannot analyse this triangle ({type(e).__name__}: {e}).")
        self._result = t
        super().accept()

    def _refuse(self, message: str) -> None:
        """Keep the dialog open with ``message`` under the fields."""
        self._result = None
        self.error.setText(message)


class AboutDialog(QtWidgets.QMessageBox):
    def __init__(self, parent=None):
        from .. import __version__

        super().__init__(parent)
        self.setWindowTitle("About fourtle")
        self.setTextFormat(QtCore.Qt.TextFormat.RichText)
        self.setText(f"<b>fourtle {__version__}</b> — the 4T-LE Explorer<br><br>"
                     "The four-triangles longest-edge partition, computed exactly in integer "
                     "arithmetic: the orbit of dissimilar triangles, the paper's bounds against the "
                     "exact values, the per-level counts, and the refined meshes.<br><br>"
                     "Plaza, Suárez, Padrón, Falcón, Amieiro, <i>Mesh quality improvement and other "
                     "properties in the four-triangles longest-edge partition</i>, CAGD 2004.")
