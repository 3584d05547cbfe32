"""The Counts plot's key sits outside its data (issue 16 item 7: keys outside the data)."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6 import QtCore

from fourtle import preset
from fourtle.gui.document import Document
from fourtle.gui.views.counts_panel import CountsPanel


@pytest.mark.parametrize("name, level, width", [("T1", 16, 520), ("T2", 12, 520), ("needle", 8, 520),
                                                ("T1", 6, 330), ("T1", 16, 1100)])
def test_the_key_is_outside_the_plotted_fractions(qtbot, name, level, width):
    doc = Document(preset(name), level)
    panel = CountsPanel(doc)
    qtbot.addWidget(panel)
    panel.resize(width, 560)
    panel.show()
    qtbot.waitExposed(panel)
    qtbot.wait(10)
    key = panel.legend.sceneBoundingRect()
    data = panel.vb.sceneBoundingRect()
    assert panel.legend.isVisible() and panel.legend.items, "the key names the classes"
    assert not key.intersects(data), (key, data)
    # the key's entries do not run into each other (rows were packed 8 px into one another):
    # entries of one column are at least a line of their font apart
    from PySide6 import QtGui

    labels = [label for _, label in panel.legend.items]
    line = QtGui.QFontMetricsF(labels[0].item.font()).height()
    for i, b in enumerate(labels):
        for c in labels[i + 1:]:
            pb, pc = b.scenePos(), c.scenePos()
            if abs(pb.x() - pc.x()) < 1:
                assert abs(pb.y() - pc.y()) >= line, (b.text, c.text)
            else:  # entries of one row do not overlap sideways
                left, right = (b, c) if pb.x() < pc.x() else (c, b)
                assert left.scenePos().x() + left.item.boundingRect().width() <= right.scenePos().x() + 1
    # Corollary 11's limits are named in the key and the caption, no text is drawn over the data
    texts = " ".join(label.text for label in labels)
    assert "Cor. 11" in texts
    assert all(getattr(line_, "label", None) is None for line_ in panel._limits)
    limits = {v for v in doc.analysis.counts.limits if v}
    assert all(f"limit {v:g}" in panel.note.text() for v in limits), panel.note.text()
    # the whole level range is in sight: a key wider than the plot cut the axes off
    x0, x1 = panel.vb.viewRange()[0]
    assert x0 <= 0 and x1 >= level
    assert panel.plot.mapFromScene(panel.vb.sceneBoundingRect()).boundingRect().right() <= panel.plot.width()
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
    if name == "T1" and level >= 14:
        names = " ".join(label.text for _, label in panel.legend.items)
        assert "t₀" in names and "t₁₄" in names
        last = [float(np.asarray(c.getData()[1])[-1]) for c in panel._curves[13:15]]
        assert all(0 < v < 0.5 for v in last)
