"""Colours and pens shared by every view, so a class has the same colour everywhere."""

from __future__ import annotations

from functools import lru_cache

from PySide6 import QtGui

# Okabe & Ito's colour-blind-safe qualitative palette (black left out: it is the highlight),
# ordered so neighbouring classes differ in hue and lightness for every kind of colour vision.
_PALETTE = ["#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442"]
#: colorcet's glasbey palettes (made for many categories, black and white left out), in turn: the
#: source of the classes past Okabe–Ito
GLASBEY = ("glasbey_bw_minc_20", "glasbey_bw_minc_20_maxl_70", "glasbey_bw_minc_20_minl_30")
#: CIELAB ΔE (CIE76): glasbey is taken in passes, each skipping the colours nearer than its distance
#: to a class colour taken before (so the first few dozen classes are far apart, later ones fill in) ...
MIN_DELTA_E = (20.0, 15.0, 10.0)
#: ... as is one nearer than these to the background (white) or the highlight (black)
MIN_DELTA_E_BACKGROUND, MIN_DELTA_E_HIGHLIGHT = 30.0, 25.0
#: neighbouring classes t_j, t_j+1 (and the last and the first, where the palette starts again)
#: are at least this far apart: a later colour is moved forward when the next one is nearer
MIN_DELTA_E_NEIGHBOUR = 25.0
#: the palette as derived (derive_class_palette), one hex colour a line: colorcet takes half a
#: second to import and brings matplotlib, which a launch should not wait for
PALETTE_FILE = "class_palette.txt"

OBTUSE = "#e8743b"  # warm: the shapes the refinement improves
NONOBTUSE = "#2f7ed8"  # cool: the classes the orbit ends in
HIGHLIGHT = "#000000"
HOLDS = "#c8ecc8"
FAILS = "#f6c4c4"
FAILS_OUTSIDE = "#ececec"  # a claim that fails where its hypothesis does not hold: no violation
DEGENERATE = "#c00000"
BACKGROUND = "w"
FOREGROUND = "k"


def lab(colours) -> "object":
    """CIELAB (D65) of ``colours`` (hex strings or ``QColor``s): an ``(n, 3)`` array in which
    Euclidean distance is the perceptual ΔE (CIE76)."""
    import numpy as np

    rgb = np.array([QtGui.QColor(c).getRgbF()[:3] for c in colours], dtype=np.float64).reshape(-1, 3)
    linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    m = np.array([[0.4124564, 0.3575761, 0.1804375], [0.2126729, 0.7151522, 0.0721750],
                  [0.0193339, 0.1191920, 0.9503041]])
    xyz = linear @ m.T / np.array([0.95047, 1.0, 1.08883])
    e = 6 / 29
    f = np.where(xyz > e ** 3, np.cbrt(xyz), xyz / (3 * e * e) + 4 / 29)
    return np.stack([116 * f[:, 1] - 16, 500 * (f[:, 0] - f[:, 1]), 200 * (f[:, 1] - f[:, 2])], axis=1)


def derive_class_palette() -> list[str]:
    """The class colours: Okabe–Ito, then every glasbey colour (:data:`GLASBEY`, in its order)
    at least :data:`MIN_DELTA_E` from each one taken before it and clear of the background and
    the highlight, reordered as little as it takes so neighbours are :data:`MIN_DELTA_E_NEIGHBOUR`
    apart (the few left over that cannot be are left out).  Needs colorcet; the result is stored in :data:`PALETTE_FILE` (a test checks it)."""
    import colorcet
    import numpy as np

    pool = [h for name in GLASBEY for h in colorcet.palette[name]]
    white, black = lab(["#ffffff", "#000000"])
    taken, taken_lab = [c.lower() for c in _PALETTE], list(lab(_PALETTE))
    for least in MIN_DELTA_E:
        for h, c in zip(pool, lab(pool)):
            if (h.lower() in taken or np.linalg.norm(c - white) < MIN_DELTA_E_BACKGROUND
                    or np.linalg.norm(c - black) < MIN_DELTA_E_HIGHLIGHT
                    or np.linalg.norm(np.array(taken_lab) - c, axis=1).min() < least):
                continue
            taken.append(h.lower())
            taken_lab.append(c)
    order = list(range(len(_PALETTE)))
    rest = list(range(len(_PALETTE), len(taken)))
    while rest:
        far = [i for i in rest if np.linalg.norm(taken_lab[i] - taken_lab[order[-1]]) >= MIN_DELTA_E_NEIGHBOUR
               and (len(rest) > 1 or np.linalg.norm(taken_lab[i] - taken_lab[0]) >= MIN_DELTA_E_NEIGHBOUR)]
        if not far:
            break
        rest.remove(far[0])
        order.append(far[0])
    return [taken[i] for i in order]


@lru_cache(maxsize=1)
def class_palette() -> tuple[QtGui.QColor, ...]:
    """Every class colour, in order (:func:`derive_class_palette`, as stored)."""
    from importlib import resources

    text = resources.files("fourtle").joinpath("resources", PALETTE_FILE).read_text("utf-8")
    return tuple(QtGui.QColor("#" + line.strip()) for line in text.splitlines()
                 if line.strip() and not line.startswith(";"))


def class_color(j: int, K: int | None = None) -> QtGui.QColor:
    """The colour of class ``t_j`` in every view: :func:`class_palette`'s ``j``-th, so the same
    class has the same colour whatever the orbit (``K`` is accepted and not needed).

    No two classes of an orbit share a colour unless it has more classes than the palette
    (~300); past that the palette starts again.
    """
    pal = class_palette()
    return QtGui.QColor(pal[int(j) % len(pal)])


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


def degrees(x: float, decimals: int = 3) -> str:
    """``x``° to ``decimals`` decimals, more for a small angle so it keeps three significant
    digits (a needle's 0.0004° is not printed "0.000°")."""
    import math

    d = int(decimals)
    if 0 < abs(x) < 1 and math.isfinite(x):
        d = max(d, min(15, 2 - int(math.floor(math.log10(abs(x))))))
    return f"{x:.{d}f}°"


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
