"""Colours and pens shared by every view, so a class has the same colour everywhere."""

from __future__ import annotations

from PySide6 import QtGui

# A qualitative palette (Tableau 20 reordered so neighbouring classes differ strongly): orbit
# classes are compared side by side, so adjacent indices must never look alike.
_PALETTE = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf",
    "#bcbd22", "#7f7f7f", "#aec7e8", "#ffbb78", "#98df8a", "#ff9896", "#c5b0d5", "#c49c94",
    "#f7b6d2", "#9edae5", "#dbdb8d", "#393b79",
]

OBTUSE = "#e8743b"  # warm: the shapes the refinement improves
NONOBTUSE = "#2f7ed8"  # cool: the classes the orbit ends in
HIGHLIGHT = "#000000"
HOLDS = "#c8ecc8"
FAILS = "#f6c4c4"
FAILS_OUTSIDE = "#ececec"  # a claim that fails where its hypothesis does not hold: no violation
DEGENERATE = "#c00000"
BACKGROUND = "w"
FOREGROUND = "k"


def class_color(j: int) -> QtGui.QColor:
    """The colour of class ``t_j`` in every view (the palette repeats after 20 classes)."""
    return QtGui.QColor(_PALETTE[j % len(_PALETTE)])


def class_name(j: int) -> str:
    """``t₁₂`` style label of class ``j``."""
    sub = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")
    return "t" + str(j).translate(sub)


def angles_text(angles_deg) -> str:
    """``γ, β, α`` of one class, the way the paper's Table 2 prints them."""
    g, b, a = angles_deg
    return f"{g:.3f}°, {b:.3f}°, {a:.3f}°"
