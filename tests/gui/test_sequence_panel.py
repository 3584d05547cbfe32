"""The sequence panel: Table 2 of the current triangle, linked to the selection, with its chart."""

from __future__ import annotations

import pytest
from PySide6 import QtCore

from fourtle import Triangle, preset
from fourtle.gui.document import Document
from fourtle.gui.views.sequence_panel import SequencePanel


@pytest.fixture
def panel(qtbot):
    def make(triangle, level=0):
        doc = Document(triangle, level=level, throttle_ms=0)
        p = SequencePanel(doc)
        qtbot.addWidget(p)
        p.resize(700, 700)
        p.show()
        qtbot.waitExposed(p)
        return p
    return make


def cell(p, r, c):
    return p.model.data(p.model.index(r, c))


def test_one_row_per_class_with_the_papers_rows_beside(panel):
    p = panel(preset("T1"))
    a = p.doc.analysis
    assert p.model.rowCount() == a.K == 15
    assert p.model.columns[-4:] == ("paper γₙ", "paper βₙ", "paper αₙ", "max |Δ|")
    for r, c in enumerate(a.classes):
        assert float(cell(p, r, 1)) == pytest.approx(c.angles_deg[0], abs=5e-4)
        assert float(cell(p, r, 3)) == pytest.approx(c.angles_deg[2], abs=5e-4)
    assert cell(p, 0, 7) == "145.455"
    assert cell(p, 13, 4).startswith("obtuse") and cell(p, 14, 4).startswith("acute")
    assert "↺" in cell(p, 13, 4) and "↺" not in cell(p, 12, 4)  # t13 ⇄ t14 is the final cycle


def test_a_moved_triangle_has_no_printed_rows(panel):
    p = panel(preset("T1"))
    v = p.doc.triangle.vertices
    p.doc.set_triangle(Triangle.from_vertices((v[0], v[1], (v[2][0] + 1e-3, v[2][1]))))
    assert "paper γₙ" not in p.model.columns
    assert p.model.rowCount() == p.doc.analysis.K


def test_selection_goes_both_ways(panel, qtbot):
    p = panel(preset("T2"))
    rect = p.table.visualRect(p.model.index(4, 2))
    qtbot.mouseClick(p.table.viewport(), QtCore.Qt.MouseButton.LeftButton, pos=rect.center())
    assert p.doc.selected == 4
    assert p.cursor.isVisible() and p.cursor.value() == 4
    p.doc.select(7)
    assert p.model.selected == 7 and p.cursor.value() == 7
    # a click on the chart near n = 2 selects t2
    scene = p.vb.mapViewToScene(QtCore.QPointF(2.2, 90))
    qtbot.mouseClick(p.plot.viewport(), QtCore.Qt.MouseButton.LeftButton, pos=p.plot.mapFromScene(scene))
    assert p.doc.selected == 2


def test_chart_draws_the_angles_and_the_papers_bounds(panel):
    p = panel(preset("T1"))
    a = p.doc.analysis
    x, y = p.curves["α"].getData()
    assert list(x) == list(range(a.K))
    assert list(y) == [c.angles_deg[2] for c in a.classes]
    assert p.lines["right"].value() == 90
    assert p.lines["alpha_max_lower"].value() == pytest.approx(a.bounds["alpha_max_lower"].value)
    assert p.lines["beta_upper"].value() == pytest.approx(a.bounds["beta_upper"].value)
    # every curve and bound has a legend entry
    labels = [lab.text for _s, lab in p.legend.items]
    assert len(labels) == 7 and "90°" in labels


def test_a_long_orbit_is_cheap(panel):
    t = Triangle.from_vertices([(0, 0), (1, 0), (1 / 1024, 1 / 1024)])
    p = panel(t)
    assert p.model.rowCount() == p.doc.analysis.K > 500
    assert p.curves["γ"].opts["symbol"] is None  # lines only past SYMBOL_LIMIT classes
