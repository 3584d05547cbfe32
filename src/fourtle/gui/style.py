"""Colours and pens shared by every view, so a class has the same colour everywhere."""

from __future__ import annotations

from functools import lru_cache

from PySide6 import QtGui

# Okabe & Ito's colour-blind-safe qualitative palette (black left out: it is the highlight),
# ordered so neighbouring classes differ in hue and lightness for every kind of colour vision.
_PALETTE = ["#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442"]
#: Golden-ratio steps along the colour map for classes past the palette when K is not given:
#: never a repeat, and neighbours far apart on the map.
_GOLDEN = 0.6180339887498949

OBTUSE = "#e8743b"  # warm: the shapes the refinement improves
NONOBTUSE = "#2f7ed8"  # cool: the classes the orbit ends in
HIGHLIGHT = "#000000"
HOLDS = "#c8ecc8"
FAILS = "#f6c4c4"
FAILS_OUTSIDE = "#ececec"  # a claim that fails where its hypothesis does not hold: no violation
DEGENERATE = "#c00000"
BACKGROUND = "w"
FOREGROUND = "k"


@lru_cache(maxsize=1)
def _colour_map() -> list[tuple[int, int, int]]:
    import pyqtgraph as pg

    lut = pg.colormap.get("viridis").getLookupTable(0.0, 0.92, nPts=4096)  # its last yellow is too pale
    return [tuple(int(c) for c in row[:3]) for row in lut]


def class_color(j: int, K: int | None = None) -> QtGui.QColor:
    """The colour of class ``t_j`` in every view.

    The first classes take the qualitative palette; classes past it take the viridis colour
    map, sampled evenly over ``t_7 … t_{K-1}`` when ``K`` is given, by golden-ratio steps
    otherwise.  No two classes of an orbit share a colour unless K is in the hundreds.
    """
    j = int(j)
    n = len(_PALETTE)
    if j < n:
        return QtGui.QColor(_PALETTE[j])
    cmap = _colour_map()
    if K is not None and K > n:
        f = (j - n) / max(K - n - 1, 1)
    else:
        f = ((j - n) * _GOLDEN) % 1.0
    r, g, b = cmap[min(len(cmap) - 1, max(0, int(round(f * (len(cmap) - 1)))))]
    return QtGui.QColor(r, g, b)


def class_name(j: int) -> str:
    """``t₁₂`` style label of class ``j``."""
    sub = str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉")
    return "t" + str(j).translate(sub)


def angles_text(angles_deg, decimals: int = 3) -> str:
    """``γ, β, α`` of one class, the way the paper's Table 2 prints them (to ``decimals``, 3 by
    default; :func:`fourtle.core.sequence.angle_decimals` gives the decimals that keep every
    class of an orbit apart)."""
    g, b, a = angles_deg
    d = int(decimals)
    return f"{g:.{d}f}°, {b:.{d}f}°, {a:.{d}f}°"


def plural(n: int, one: str, many: str | None = None) -> str:
    """``1 class``, ``2 classes``: ``n`` and the word that goes with it."""
    return f"{n:,} {one if n == 1 else (many or one + 's')}"
