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


# ------------------------------------------------------------ per-element colours of a mesh
#: colour bins of a continuous per-element quantity (the Mesh workspace and its figure)
MESH_BINS = 64
#: categories (ending cases, where a piece came from), in the order of their sorted codes
CATEGORY_COLOURS = [*_PALETTE, "#999999"]
#: the histogram's level 0, level m and limit
MESH_LEVEL0, MESH_LEVELM, MESH_LIMIT = "#c4c4c4", "#0072B2", "#D55E00"


@lru_cache(maxsize=4)
def viridis_bins(n: int = MESH_BINS) -> tuple[QtGui.QColor, ...]:
    """``n`` colours evenly along viridis, one per bin of :func:`value_bins`."""
    import pyqtgraph as pg

    lut = pg.colormap.get("viridis").getLookupTable(0.0, 1.0, nPts=n)
    return tuple(QtGui.QColor(int(r), int(g), int(b)) for r, g, b in lut[:, :3])


def value_bins(values, lo: float, hi: float, *, integer: bool = False, n: int = MESH_BINS):
    """The colour bin of each value over ``[lo, hi]``; ``integer`` values (K) by rounding, so
    each integer has a colour of its own."""
    import numpy as np

    v = np.asarray(values, dtype=np.float64)
    if integer:
        return np.rint((v - lo) / max(hi - lo, 1.0) * (n - 1)).astype(np.int64)
    span = hi - lo if hi > lo else 1.0
    return np.clip(((v - lo) / span * n).astype(np.int64), 0, n - 1)


def category_bins(values) -> tuple[list, "object"]:
    """``(codes, bins)``: the sorted distinct codes and each value's index among them."""
    import numpy as np

    vals = list(values.tolist() if hasattr(values, "tolist") else values)
    codes = sorted(set(vals), key=str)
    index = {c: i for i, c in enumerate(codes)}
    return codes, np.array([index[v] for v in vals], dtype=np.int64)


def category_colours(k: int) -> list[str]:
    return [CATEGORY_COLOURS[i % len(CATEGORY_COLOURS)] for i in range(k)]


def ending_case_name(code) -> str:
    """The ending case's name (SPEC §4's ``t(N−1) ⇄ t(N)`` …) for a code 1, 2, 3."""
    from ..core.mesh_analysis import ENDING_CASES

    if isinstance(code, int) or type(code).__name__.startswith(("int", "uint")):
        c = int(code)
        if 1 <= c <= len(ENDING_CASES):
            return f"({c}) {ENDING_CASES[c - 1]}"
    return str(code)
