"""What each exported view says besides its plot: the title, the key and the axis labels.

:func:`decorated` is a context manager around the export of one view of the window: it labels
the axes a view leaves bare (in the units of the drawing), takes the keys a view draws inside
its plot off the picture (they would sit over the data), and gives the :class:`Decoration`
(:mod:`fourtle.gui.export_frame`) that the exporter draws beside the plot instead.  The key's
colours are read from what the view drew (its points' brushes, its curves' pens, the mesh
view's own key rows), so the key is the picture's, not a copy of the palette.
"""

from __future__ import annotations

import contextlib
import math
from typing import Iterator

from PySide6 import QtCore, QtGui

from .. import style
from ..export_frame import ColourBar, Decoration, KeyEntry

#: classes listed one by one in a key; the rest are summed up in one line
MAX_KEY_CLASSES = 24
#: the views' names in titles
VIEW_TITLES = {
    "editor": "vertex editor", "shape": "shape editor", "mesh": "mesh", "strip": "strip",
    "evolution": "evolution", "counts-plot": "counts plot", "sequence-chart": "sequence chart (Table 2)",
    "atlas": "shape atlas",
}


def class_angles(a, j: int) -> tuple[float, float, float]:
    """``(γ, β, α)`` in degrees of class ``j`` of a 4T-LE analysis or of any partition's."""
    return tuple(a.classes[j].angles_deg) if is_4tle(a) else tuple(a.angles_deg[j])


def is_4tle(a) -> bool:
    p = getattr(a, "partition", None)
    return p is None or p.is_4tle


def partition_words(a) -> str:
    """`` — under LE bisection`` for a partition other than 4T-LE (the paper's, said by nothing)."""
    return "" if is_4tle(a) else f" under {a.partition.label}"


def triangle_title(a) -> str:
    """``T1 (γ, β, α = 145.455°, 32.595°, 1.950°)``: the preset's name, or the triangle's angles."""
    angles = style.angles_text(class_angles(a, 0), max(3, key_decimals(a, [0])))
    name = getattr(a.triangle, "name", None)
    return f"{name} (γ, β, α = {angles})" if name else f"Triangle γ, β, α = {angles}"


def title_for(a, name: str) -> str:
    """The picture's title: the triangle, the partition when it is not 4T-LE, the view."""
    return f"{triangle_title(a)}{partition_words(a)} — {VIEW_TITLES.get(name, name)}"


def cap_words(a) -> str:
    """A sentence for a subtitle when the partition's class search stopped at a cap ('' if not)."""
    text = getattr(a, "cap_text", None)
    return f" The class search {text}." if text else ""


def _unit(a) -> str:
    """The length unit of the triangle's coordinates, as an axis label says it."""
    v = a.triangle.vertices
    longest = max(math.dist(v[i], v[(i + 1) % 3]) for i in range(3))
    return "longest side = 1" if abs(longest - 1.0) < 1e-9 else "the vertices' length unit"


def _pen_colour(pen) -> QtGui.QColor:
    return QtGui.QColor(pen.color()) if pen is not None else QtGui.QColor(0, 0, 0)


def _kind_of_pen(pen) -> str:
    s = pen.style() if pen is not None else QtCore.Qt.PenStyle.SolidLine
    return {QtCore.Qt.PenStyle.DashLine: "dash", QtCore.Qt.PenStyle.DotLine: "dot"}.get(s, "line")


def key_decimals(a, classes) -> int:
    """Decimals for the angles of ``classes`` in a key: enough to tell them apart (as
    :func:`fourtle.core.sequence.angle_decimals` does for Table 2), at least one, and enough to
    give the smallest angle two significant digits (0.040°, not 0.0°); at most 4."""
    triples = {class_angles(a, j) for j in classes}
    d = next((d for d in range(1, 5) if len({tuple(f"{x:.{d}f}" for x in t) for t in triples}) == len(triples)), 4)
    smallest = min((class_angles(a, j)[2] for j in classes), default=1.0)
    if smallest > 0:
        d = max(d, math.ceil(-math.log10(smallest)) + 1)
    return max(1, min(int(d), 4))


def class_entries(colours: dict[int, QtGui.QColor], kind: str, a, what: str = "") -> list[KeyEntry]:
    """One entry per class in ``colours`` (index -> the colour drawn), the first
    :data:`MAX_KEY_CLASSES` of them, and a line for the rest."""
    order = sorted(colours)
    d = key_decimals(a, order[:MAX_KEY_CLASSES])
    out = []
    for j in order[:MAX_KEY_CLASSES]:
        label = f"{style.class_name(j)}{what}  {style.angles_text(class_angles(a, j), d)}"
        out.append(KeyEntry(label, QtGui.QColor(colours[j]), kind, index=j))
    if len(order) > MAX_KEY_CLASSES:
        rest = order[MAX_KEY_CLASSES:]
        out.append(KeyEntry(f"… and {len(rest):,} more classes ({style.class_name(rest[0])} … "
                            f"{style.class_name(rest[-1])})", None, "text"))
    return out


def scatter_classes(scatter, vb=None) -> dict[int, QtGui.QColor]:
    """The class index -> colour of a scatter's points (inside ``vb``'s range if given)."""
    data = scatter.data
    if data is None or not len(data):
        return {}
    rect = vb.viewRect() if vb is not None else None
    out: dict[int, QtGui.QColor] = {}
    for x, y, brush, j in zip(data["x"], data["y"], data["brush"], data["data"]):
        if j is None or (rect is not None and not rect.contains(QtCore.QPointF(float(x), float(y)))):
            continue
        b = brush if brush is not None else scatter.opts.get("brush")
        out.setdefault(int(j), QtGui.QColor(QtGui.QBrush(b).color()))
    return out


def legend_entries(legend) -> list[KeyEntry]:
    """The entries of a ``pg.LegendItem``: its labels with their samples' pens or brushes."""
    import pyqtgraph as pg

    out = []
    for sample, label in getattr(legend, "items", []):
        item = getattr(sample, "item", sample)
        text = label.text if hasattr(label, "text") else str(label)
        opts = getattr(item, "opts", {})
        pen = opts.get("pen")
        if isinstance(item, pg.ScatterPlotItem):
            out.append(KeyEntry(text, QtGui.QBrush(pg.mkBrush(opts.get("brush"))).color(), "box"))
        elif pen is not None:
            p = pg.mkPen(pen)
            if p.style() == QtCore.Qt.PenStyle.NoPen:
                out.append(KeyEntry(text, None, "text"))
            else:
                out.append(KeyEntry(text, _pen_colour(p), _kind_of_pen(p)))
        elif opts.get("symbol") is not None:
            out.append(KeyEntry(text, QtGui.QBrush(pg.mkBrush(opts.get("symbolBrush"))).color(), "marker"))
        else:
            out.append(KeyEntry(text, None, "text"))
    return out


# ============================================================================ temporary changes
@contextlib.contextmanager
def axis_labels(pi, x: str | None, y: str | None, show: bool = False) -> Iterator[None]:
    """The bottom and left axes of ``pi`` labelled ``x`` and ``y`` (None: as they are), and shown
    if ``show``, while the block runs."""
    saved = []
    for name, text in (("bottom", x), ("left", y)):
        ax = pi.getAxis(name)
        saved.append((name, ax, ax.isVisible(), ax.labelText, ax.labelUnits, ax.labelUnitPrefix,
                      dict(ax.labelStyle), ax.label.isVisible()))
        if show and not ax.isVisible():
            pi.showAxis(name)
        if text is not None and ax.isVisible():
            ax.setLabel(text)
    # the axes take the label's room now, not at the next layout pass: the picture is made first
    pi.layout.activate()
    try:
        yield
    finally:
        for name, ax, visible, text, units, prefix, lstyle, shown in saved:
            ax.setLabel(text, units, prefix, **lstyle)
            ax.showLabel(shown)
            if not visible:
                pi.hideAxis(name)
        pi.layout.activate()


@contextlib.contextmanager
def hidden(items) -> Iterator[None]:
    """``items`` hidden while the block runs (a key drawn over the data), then shown again."""
    shown = [it for it in items if it is not None and it.isVisible()]
    for it in shown:
        it.setVisible(False)
    try:
        yield
    finally:
        for it in shown:
            it.setVisible(True)


def _layout_legend_off(pi, legend):
    """A legend in the plot's layout (under the axes) is taken out while the block runs: hidden
    it would keep its rows."""
    @contextlib.contextmanager
    def cm():
        lay = pi.layout
        where = None
        for i in range(lay.count()):
            if lay.itemAt(i) is legend:
                where = i
        if where is None or not legend.isVisible():
            yield
            return
        row, col = _grid_position(lay, legend)
        lay.removeItem(legend)
        legend.setVisible(False)
        try:
            yield
        finally:
            lay.addItem(legend, row, col)
            legend.setVisible(True)
    return cm()


def _grid_position(lay, item) -> tuple[int, int]:
    for r in range(lay.rowCount()):
        for c in range(lay.columnCount()):
            if lay.itemAt(r, c) is item:
                return r, c
    return lay.rowCount(), 0


# ============================================================================ the views
def _a(window):
    return window.doc.analysis


def describe_editor(window) -> Decoration:
    ed, a = window.editor, _a(window)
    g = class_angles(a, 0)[0]
    key = [KeyEntry("the triangle t₀ = ABC", _over_white(ed._fill.brush().color()), "box")]
    if ed._longest.isVisible():
        key.append(KeyEntry("its longest side", _pen_colour(ed._longest.pen()), "line"))
    if ed._arc.isVisible() and not ed._arc.path().isEmpty():
        key.append(KeyEntry("the obtuse angle's arc", _pen_colour(ed._arc.pen()), "line"))
    right = a.classes[0].right if is_4tle(a) else abs(g - 90.0) < 1e-9
    kind = "right" if right else "obtuse" if g > 90.0 else "acute"
    return Decoration(title_for(a, "editor"),
                      f"The triangle ({kind}) with its angles and its sides' lengths ({_unit(a)}).", key)


def describe_shape(window) -> Decoration:
    se, a = window.shape_editor, _a(window)
    shown = scatter_classes(se.points, se.vb)
    key = class_entries(shown, "marker", a)
    from ..views.shape_editor import region_curves

    key.append(KeyEntry("the shape of t₀ (the handle)", QtGui.QColor(0, 0, 0), "ring"))
    if is_4tle(a):
        key.append(KeyEntry("the orbit, in order", QtGui.QColor("#666666"), "line"))
    key += _region_entries(region_curves(), se.vb.viewRect())
    K = f"K = {a.K}" if getattr(a, "finite", True) else f"first {a.K:,}"
    return Decoration(title_for(a, "shape"),
                      f"The apex z of each class's shape (longest side [0, 1]); {len(shown)} of the "
                      f"{K} classes in the picture." + cap_words(a), key)


def describe_mesh(window) -> Decoration:
    mv, a = window.mesh_view, _a(window)
    note, rows, bar = mv.picture_key(a)
    m = a.level
    n = min(m + 1, a.K)
    mode = "smallest angle α" if mv.colour_by == "smallest-angle" else "class"
    shape = f"stretched {note} to fill the picture (not true shape)" if note else "in true shape"
    if is_4tle(a):
        present = f"{n} of the K = {a.K} classes present"
    elif a.shown_level == m:
        found = f"{'' if a.finite else 'first '}{a.K:,}"
        present = f"{sum(1 for c in a.counts_at_level if c):,} of the {found} classes present"
    else:
        present = f"the classes are known exactly to level {a.shown_level}"
    sub = (f"Level {m}: {a.partition.pieces ** m:,} triangles coloured by {mode}; {present}; "
           f"drawn {shape}, {_unit(a)}." + cap_words(a))
    deco = Decoration(title_for(a, "mesh") + f", level {m}", sub)
    if bar is not None:
        from ..views import mesh_view

        cmap = mesh_view.colormap()
        colours = tuple(cmap.map(s / 8, mode="qcolor") for s in range(9))
        lo, hi = bar
        deco.bar = ColourBar("smallest angle α (°)", lo, hi, colours, "°", 1 if hi - lo >= 1 else 3)
    else:
        # the view's own rows give the colours it drew; the angles get the key's decimals
        drawn = {int(text.split()[0][1:].translate(_SUBS)): QtGui.QColor(colour)
                 for colour, text in rows if colour is not None}
        deco.key = class_entries(drawn, "box", a)
        if n > len(drawn):
            deco.key.append(KeyEntry(f"… and {n - len(drawn):,} more classes", None, "text"))
    return deco


_SUBS = str.maketrans("₀₁₂₃₄₅₆₇₈₉", "0123456789")


def describe_strip(window) -> Decoration:
    sv, a = window.strip_view, _a(window)
    if not is_4tle(a):
        return Decoration(title_for(a, "strip"),
                          f"The strip of Lemma 6 chains 4T-LE's orbit; {a.partition.label} has no such orbit.", [])
    strip = a.strip
    key = [KeyEntry("obtuse class", _over_white(sv._obtuse_item.brush().color()), "box"),
           KeyEntry("non-obtuse class", _over_white(sv._nonobtuse_item.brush().color()), "box")]
    from ..views import strip_view

    for r, _run in enumerate(strip.runs):
        colour = QtGui.QColor(strip_view._RUN_COLOURS[r % len(strip_view._RUN_COLOURS)])
        name = "lines r, s" if r == 0 else f"lines r{r + 1}, s{r + 1} (a new run)"
        key.append(KeyEntry(name, colour, "line"))
        if r >= 3:
            break
    key.append(KeyEntry("pieces of the shortest edge on cos β₀", QtGui.QColor("#d62728"), "line"))
    run = strip.runs[0]
    stretched = sv.stretch_note()  # a flat strip's picture is drawn stretched: said first
    return Decoration(title_for(a, "strip"),
                      (stretched + " " if stretched else "")
                      + f"The orbit's {len(strip.triangles):,} triangles chained between the lines r and s "
                      f"(Lemma 6); cos β₀ holds φ₀ = {run.phi:.3f} pieces; t₀'s longest edge = 1.", key)


def describe_evolution(window) -> Decoration:
    ev, a = window.evolution_view, _a(window)
    key = class_entries(scatter_classes(ev.points), "marker", a)
    from ...core.shape_space import EQUILATERAL, boundary_curves

    rect = ev.vb.viewRect()
    if is_4tle(a):
        key.append(KeyEntry("the orbit, in order", QtGui.QColor("#666666"), "line"))
    key += _region_entries(boundary_curves(), rect)
    if rect.contains(QtCore.QPointF(*EQUILATERAL)):
        key.append(KeyEntry("equilateral apex", QtGui.QColor("#ffd700"), "star"))
    if not is_4tle(a):
        ends = a.graph.terminal
        end = ("; refinement ends in " + ", ".join("{" + ", ".join(style.class_name(j) for j in c[:6])
                                                   + (", …" if len(c) > 6 else "") + "}" for c in ends[:3])
               if ends else "")
        return Decoration(title_for(a, "evolution"),
                          f"The apex z of the {'' if a.finite else 'first '}{a.K:,} classes on the longest edge "
                          f"[0, 1], in the order found{end}." + cap_words(a), key)
    cyc = " ⇄ ".join(style.class_name(j) for j in range(a.cycle_start, a.K))
    return Decoration(title_for(a, "evolution"),
                      f"The apex z of t₀ … {style.class_name(a.K - 1)} on the longest edge [0, 1], joined in "
                      f"orbit order; the orbit ends in {cyc}.", key)


def describe_counts(window) -> Decoration:
    import pyqtgraph as pg

    cp, a = window.counts_panel, _a(window)
    # every class drawn (the view's own legend lists the first few), in its curve's colour
    drawn = {j: _pen_colour(pg.mkPen(c.opts["pen"])) for j, c in enumerate(getattr(cp, "_curves", []))
             if c.xData is not None and len(c.xData)}
    key = class_entries(drawn, "line", a) if drawn else legend_entries(cp.legend)
    if not is_4tle(a):
        n = a.partition.pieces
        return Decoration(title_for(a, "counts-plot"),
                          f"The share of each class among the {n}ᵐ triangles of level m = 0 … {a.shown_level}"
                          + ("; dashed: the limit shares." if a.limits is not None else ".") + cap_words(a), key)
    return Decoration(title_for(a, "counts-plot"),
                      f"The share tⱼ⁽ᵐ⁾ / 4ᵐ of each class among the 4ᵐ triangles of level m = 0 … {a.level}; "
                      "dashed: the limits of Cor. 11.", key)


def describe_sequence(window) -> Decoration:
    sp, a = window.sequence_panel, _a(window)
    what = (f"of the K = {a.K} classes (Table 2) and the paper's bounds" if is_4tle(a)
            else f"of the {'' if a.finite else 'first '}{a.K:,} classes")
    return Decoration(title_for(a, "sequence-chart"), f"The angles γₙ, βₙ, αₙ {what}." + cap_words(a),
                      legend_entries(sp.legend))


def describe_atlas(window) -> Decoration:
    av, a = window.atlas_view, _a(window)
    key = legend_entries(av.legend) if av.legend.isVisible() else []
    key.append(KeyEntry(f"{getattr(a.triangle, 'name', None) or 'this triangle'}'s shape t₀", QtGui.QColor(0, 0, 0),
                        "ring"))
    return Decoration(title_for(a, "atlas"),
                      "Every shape of the region (apex z, longest side [0, 1]) coloured by the quantity "
                      "named above the map.", key)


def _region_entries(curves: dict, rect: QtCore.QRectF) -> list[KeyEntry]:
    """Key entries for the region's curves that cross the picture's rectangle ``rect``."""
    def seen(*keys):
        return any(rect.contains(QtCore.QPointF(float(x), float(y))) for k in keys if k in curves
                   for x, y in curves[k])
    out = []
    if seen("outer_arc", "symmetry_line"):
        out.append(KeyEntry("region: |z − 1| = 1, Re z = ½", QtGui.QColor(0, 0, 0), "line"))
    if seen("right_circle"):
        out.append(KeyEntry("right angle |z − ½| = ½ (obtuse inside)", QtGui.QColor("#d62728"), "line"))
    return out


DESCRIBE = {
    "editor": describe_editor, "shape": describe_shape, "mesh": describe_mesh, "strip": describe_strip,
    "evolution": describe_evolution, "counts-plot": describe_counts, "sequence-chart": describe_sequence,
    "atlas": describe_atlas,
}


def _over_white(c: QtGui.QColor) -> QtGui.QColor:
    """A translucent fill as it looks on the white background (the key's swatch is opaque)."""
    c = QtGui.QColor(c)
    f = c.alphaF()
    return QtGui.QColor(round(255 + (c.red() - 255) * f), round(255 + (c.green() - 255) * f),
                        round(255 + (c.blue() - 255) * f))


@contextlib.contextmanager
def decorated(window, name: str) -> Iterator[Decoration]:
    """While the block runs, view ``name`` is ready for a decorated picture: axes labelled,
    in-plot keys off.  Yields its :class:`Decoration` (read once the view is so)."""
    a = _a(window)
    unit = _unit(a)
    with contextlib.ExitStack() as stack:
        if name == "editor":
            pi = window.editor.plot.getPlotItem()
            stack.enter_context(axis_labels(pi, f"x ({unit})", f"y ({unit})"))
        elif name == "strip":
            pi = window.strip_view.plot.getPlotItem()
            names = window.strip_view.axis_names("x (t₀'s longest edge = 1)", "y (t₀'s longest edge = 1)")
            stack.enter_context(axis_labels(pi, *names))  # the stretched axis says its stretch
        elif name == "counts-plot":
            deco = describe_counts(window)  # read before the legend goes
            stack.enter_context(hidden([window.counts_panel.legend]))
            yield deco
            return
        elif name == "sequence-chart":
            deco = describe_sequence(window)
            sp = window.sequence_panel
            stack.enter_context(_layout_legend_off(sp.plot.getPlotItem(), sp.legend))
            yield deco
            return
        elif name == "atlas":
            deco = describe_atlas(window)
            stack.enter_context(hidden([window.atlas_view.legend]))
            yield deco
            return
        yield DESCRIBE[name](window)
