"""The shape editor's Re z ticks (views.shape_editor.linear_ticks) are chosen with a few text
measurements, not one per label of every step tried (issue 20 item 8: ~1000 text layouts a paint),
and they are exactly the ticks the label-by-label search chose."""

from __future__ import annotations

import math
import random

from PySide6 import QtGui

from fourtle.gui.views import shape_editor
from fourtle.gui.views.shape_editor import _nice_steps, linear_ticks


def _reference(v0: float, v1: float, pixels: float, width) -> tuple[list[float], int]:
    """linear_ticks as it was: every label of every step measured."""
    span = v1 - v0
    if not (span > 0 and pixels > 0 and math.isfinite(span)):
        return [], 0
    for step in _nice_steps(span / 200, span * 10):
        d = max(0, -math.floor(math.log10(step) + 1e-9))
        ks = range(math.ceil(v0 / step - 1e-9), math.floor(v1 / step + 1e-9) + 1)
        ticks = [k * step for k in ks]
        texts = [f"{v:.{d}f}" for v in ticks]
        if step / span * pixels >= max((width(t) for t in texts), default=0) + 12:
            return ticks, d
    return [], 0


class Counted:
    def __init__(self, width):
        self.width, self.calls = width, 0

    def __call__(self, text: str) -> float:
        self.calls += 1
        return self.width(text)


def test_the_ticks_are_the_label_by_label_searchs_with_far_fewer_measurements(qtbot):
    fm = QtGui.QFontMetricsF(QtGui.QFont())
    rng = random.Random(20)
    widths = [fm.horizontalAdvance, lambda t: 6.5 * len(t), lambda t: sum(3.0 + (ord(c) % 7) for c in t)]
    ours = theirs = 0
    cases = [(-0.05, 0.55, 300.0), (0.0, 1.0, 0.5), (0.2, 0.2, 100.0), (0.0, 1e-9, 800.0), (-0.05, 0.55, 40.0)]
    cases += [(a, a + 10 ** rng.uniform(-8, 0.5), rng.uniform(20, 2000)) for a in (rng.uniform(-0.1, 0.5) for _ in range(15))]
    for v0, v1, px in cases:
        for width in widths:
            a, b = Counted(width), Counted(width)
            assert linear_ticks(v0, v1, px, a) == _reference(v0, v1, px, b), (v0, v1, px)
            ours, theirs = ours + a.calls, theirs + b.calls
    assert ours * 10 < theirs, (ours, theirs)


def test_a_painted_editor_measures_a_few_labels(qtbot, monkeypatch):
    calls = []
    real = shape_editor.linear_ticks

    def spy(v0, v1, pixels, width):
        counted = Counted(width)
        out = real(v0, v1, pixels, counted)
        calls.append(counted.calls)
        return out

    monkeypatch.setattr(shape_editor, "linear_ticks", spy)
    axis = shape_editor.LinearAxis("bottom")
    ticks = axis.tickValues(-0.05, 0.55, 300)
    assert ticks and calls and calls[-1] < 40, calls  # the old search measured ~1000 labels here
    assert ticks == [(1.0, _reference(-0.05, 0.55, 300, QtGui.QFontMetricsF(QtGui.QFont()).horizontalAdvance)[0])]
