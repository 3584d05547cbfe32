"""The Counts plot's key sits outside its data (issue 16 item 7: keys outside the data)."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtCore

from fourtle import preset
from fourtle.gui.document import Document
from fourtle.gui.views.counts_panel import CountsPanel


@pytest.mark.parametrize("name, level", [("T1", 16), ("T2", 12), ("needle", 8)])
def test_the_key_is_outside_the_plotted_fractions(qtbot, name, level):
    doc = Document(preset(name), level)
    panel = CountsPanel(doc)
    qtbot.addWidget(panel)
    panel.resize(520, 560)
    panel.show()
    qtbot.waitExposed(panel)
    qtbot.wait(10)
    key = panel.legend.sceneBoundingRect()
    data = panel.vb.sceneBoundingRect()
    assert panel.legend.isVisible() and panel.legend.items, "the key names the classes"
    assert not key.intersects(data), (key, data)
    # and every curve point is drawn inside the data area, so none is under the key
    for c in panel._curves:
        x, y = c.getData()
        if x is None or len(x) == 0:
            continue
        pts = [panel.vb.mapViewToScene(QtCore.QPointF(float(a), float(b))) for a, b in zip(x, y)]
        assert all(data.contains(p) for p in pts)
        assert not any(key.contains(p) for p in pts)
    # T1's cycle classes t13 and t14 are drawn (growing towards 1/2, Fig. 7's point), the key is
    # the first classes and "… t14"
    if name == "T1":
        names = " ".join(label.text for _, label in panel.legend.items)
        assert "t₀" in names and "t₁₄" in names
        last = [float(np.asarray(c.getData()[1])[-1]) for c in panel._curves[13:15]]
        assert all(0 < v < 0.5 for v in last)
