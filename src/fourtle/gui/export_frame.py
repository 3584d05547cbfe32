"""A title, a key or colour bar and room for axis labels around an exported view (issue 16).

An exported view is its plot (:mod:`fourtle.gui.export`); on its own it does not say which
triangle it shows, what the colours mean or in which units the axes run.  A
:class:`Decoration` says it: a title (the triangle and the view), a line of what the picture
shows, the key's entries (one per class shown, or the lines and areas the view draws) or a
colour bar with its quantity and range.  :func:`plan` lays the decoration out around the plot's
picture, the key beside the plot (or below a wide, low one), never over it; the same
:class:`Layout` is painted into the PNG (:func:`compose_image`) and written into the SVG
(:func:`compose_svg`), so both files say the same.

The plot keeps its own coordinates in the SVG: the title and the key are placed at coordinates
outside the plot's rectangle and the picture's ``viewBox`` is widened to hold them, so nothing of
the plot is moved or transformed.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from xml.sax.saxutils import escape

from PySide6 import QtCore, QtGui

FONT_FAMILY = "DejaVu Sans"
TITLE_PX, TEXT_PX = 14, 11
#: blank layout pixels around the texts
MARGIN = 8
#: a key's entry: the swatch's width, the gap after it, the row's height
SWATCH_W, SWATCH_GAP, ROW_H = 20, 6, 17
#: a picture wider than this many times its height gets its key below it
KEY_BELOW_ASPECT = 2.4
#: the colour bar's width and its smallest height
BAR_W, BAR_MIN_H = 16, 90


@dataclass(frozen=True)
class KeyEntry:
    """One line of a key: a swatch drawn as ``kind`` in ``colour``, and what it stands for.

    ``kind``: ``box`` (an area), ``line``, ``dash``, ``dot`` (a dotted line), ``marker`` (a
    filled point with a dark rim), ``ring`` (an open circle), ``star``, or ``text`` (no swatch).
    """

    label: str
    colour: QtGui.QColor | None = None
    kind: str = "box"
    #: the class this entry stands for, if it is one (tests compare it with the view's colours)
    index: int | None = None


@dataclass(frozen=True)
class ColourBar:
    """A continuous colouring: ``colours`` run from ``lo`` to ``hi`` of ``quantity``."""

    quantity: str
    lo: float
    hi: float
    colours: tuple
    unit: str = ""
    decimals: int = 1

    def text(self, v: float) -> str:
        return f"{v:.{self.decimals}f}{self.unit}"


@dataclass
class Decoration:
    """What an exported view says besides its plot."""

    title: str
    subtitle: str = ""
    key: list = field(default_factory=list)
    bar: ColourBar | None = None

    def texts(self) -> list[str]:
        """Every text the decoration writes (the title, the key's labels, the bar's numbers)."""
        out = [self.title, self.subtitle, *(e.label for e in self.key)]
        if self.bar is not None:
            out += [self.bar.quantity, self.bar.text(self.bar.lo), self.bar.text(self.bar.hi)]
        return [t for t in out if t]


def font(px: int, bold: bool = False) -> QtGui.QFont:
    f = QtGui.QFont(FONT_FAMILY)
    f.setPixelSize(px)
    f.setBold(bold)
    return f


def wrap(text: str, f: QtGui.QFont, width: float) -> list[str]:
    """``text`` broken at spaces into lines no wider than ``width`` (a longer word stays whole)."""
    fm = QtGui.QFontMetricsF(f)
    lines: list[str] = []
    for para in text.split("\n"):
        cur = ""
        for word in para.split(" "):
            trial = f"{cur} {word}" if cur else word
            if cur and fm.horizontalAdvance(trial) > width:
                lines.append(cur)
                cur = word
            else:
                cur = trial
        lines.append(cur)
    return [ln for ln in lines if ln] or []


# ============================================================================ layout
@dataclass
class Text:
    text: str
    x: float  # left
    y: float  # baseline
    px: int
    bold: bool = False
    anchor: str = "start"  # or "end", "middle"


@dataclass
class Layout:
    """Where everything goes, in layout pixels; the plot's picture is at ``plot``."""

    width: float
    height: float
    plot: QtCore.QRectF
    texts: list = field(default_factory=list)
    title_rect: QtCore.QRectF = field(default_factory=QtCore.QRectF)
    key_rect: QtCore.QRectF = field(default_factory=QtCore.QRectF)
    swatches: list = field(default_factory=list)  # (KeyEntry, QRectF)
    bar_rect: QtCore.QRectF = field(default_factory=QtCore.QRectF)
    bar: ColourBar | None = None
    key_below: bool = False
    #: the plot's data area (its view box) in the picture, and its axis labels (set by the exporter)
    data_rect: QtCore.QRectF = field(default_factory=QtCore.QRectF)
    axis_labels: list = field(default_factory=list)


def _title_lines(deco: Decoration, width: float) -> list[tuple[str, int, bool]]:
    lines = [(ln, TITLE_PX, True) for ln in wrap(deco.title, font(TITLE_PX, True), width)]
    lines += [(ln, TEXT_PX, False) for ln in wrap(deco.subtitle, font(TEXT_PX), width)]
    return lines


def _lines_height(lines) -> float:
    return sum(QtGui.QFontMetricsF(font(px, b)).lineSpacing() for _, px, b in lines)


def _entry_width(e: KeyEntry) -> float:
    w = QtGui.QFontMetricsF(font(TEXT_PX)).horizontalAdvance(e.label)
    return math.ceil(w + (0 if e.kind == "text" else SWATCH_W + SWATCH_GAP)) + 10


def _bar_width(bar: ColourBar) -> float:
    fm = QtGui.QFontMetricsF(font(TEXT_PX))
    ticks = max(fm.horizontalAdvance(bar.text(v)) for v in (bar.lo, bar.hi, (bar.lo + bar.hi) / 2))
    return max(BAR_W + 6 + ticks, fm.horizontalAdvance(bar.quantity)) + 2 * MARGIN


def _key_columns(entries, height: float) -> list[list[KeyEntry]]:
    per = max(1, int((height - 2 * MARGIN) // ROW_H))
    return [entries[i:i + per] for i in range(0, len(entries), per)]


def _key_rows(entries, width: float) -> list[list[KeyEntry]]:
    rows: list[list[KeyEntry]] = [[]]
    used = 0.0
    for e in entries:
        w = _entry_width(e)
        if rows[-1] and used + w > width:
            rows.append([])
            used = 0.0
        rows[-1].append(e)
        used += w
    return rows if rows[0] else []


def _side_width(deco: Decoration, plot_h: float) -> float:
    if deco.bar is not None:
        return _bar_width(deco.bar)
    if not deco.key:
        return 0.0
    cols = _key_columns(deco.key, plot_h)
    return sum(max(_entry_width(e) for e in col) for col in cols) + 2 * MARGIN


def _below_height(deco: Decoration, width: float) -> float:
    if deco.bar is not None:
        return 2 * ROW_H + BAR_W + 2 * MARGIN
    rows = _key_rows(deco.key, width - 2 * MARGIN)
    return len(rows) * ROW_H + 2 * MARGIN if rows else 0.0


def key_below(deco: Decoration, plot_w: float, plot_h: float) -> bool:
    """A wide, low picture (a flat mesh) gets its key below; so does one too low for a bar."""
    if not deco.key and deco.bar is None:
        return False
    if deco.bar is not None:
        return plot_h < BAR_MIN_H + 3 * ROW_H
    return plot_w > KEY_BELOW_ASPECT * plot_h


def plot_size_for(deco: Decoration, width: int, height: int) -> tuple[int, int]:
    """The size to lay the plot out at so that the decorated picture is ``width × height``."""
    top = _lines_height(_title_lines(deco, width - 2 * MARGIN)) + 2 * MARGIN
    ph = height - top
    side = _side_width(deco, ph)
    if not key_below(deco, width - side, ph):
        return max(16, int(width - side)), max(16, int(ph))
    return max(16, int(width)), max(16, int(ph - _below_height(deco, width)))


def plan(deco: Decoration, plot_w: float, plot_h: float, size: tuple[int, int] | None = None) -> Layout:
    """The layout of ``deco`` around a plot picture of ``plot_w × plot_h`` layout pixels.

    With ``size`` the whole picture is that size (the plot laid out by :func:`plot_size_for`);
    otherwise it is as large as the plot and the decoration need.
    """
    below = key_below(deco, plot_w, plot_h)
    side = 0.0 if below else _side_width(deco, plot_h)
    width = float(size[0]) if size else max(plot_w + side, 240.0)
    if below and not size and deco.key:  # a key's widest entry fits the picture
        width = max(width, max(_entry_width(e) for e in deco.key) + 2 * MARGIN)
    lines = _title_lines(deco, width - 2 * MARGIN)
    top = _lines_height(lines) + 2 * MARGIN
    under = _below_height(deco, width) if below else 0.0
    if size:
        height = float(size[1])
    else:
        height = top + plot_h + under
    plot = QtCore.QRectF(0, top, plot_w, plot_h)
    lay = Layout(width, height, plot, bar=deco.bar, key_below=below)
    y = MARGIN
    for text, px, bold in lines:
        fm = QtGui.QFontMetricsF(font(px, bold))
        lay.texts.append(Text(text, MARGIN, y + fm.ascent(), px, bold))
        y += fm.lineSpacing()
    lay.title_rect = QtCore.QRectF(0, 0, width, top)
    if deco.bar is not None:
        _plan_bar(lay, deco.bar, below, plot, width)
    elif deco.key:
        _plan_key(lay, deco.key, below, plot, width)
    return lay


def _plan_key(lay: Layout, entries, below: bool, plot: QtCore.QRectF, width: float) -> None:
    fm = QtGui.QFontMetricsF(font(TEXT_PX))
    if below:
        rows = _key_rows(entries, width - 2 * MARGIN)
        box = QtCore.QRectF(0, plot.bottom(), width, len(rows) * ROW_H + 2 * MARGIN)
        placed = [(e, MARGIN + sum(_entry_width(o) for o in row[:i]), plot.bottom() + MARGIN + r * ROW_H)
                  for r, row in enumerate(rows) for i, e in enumerate(row)]
    else:
        cols = _key_columns(entries, plot.height())
        widths = [max(_entry_width(e) for e in col) for col in cols]
        h = max(len(c) for c in cols) * ROW_H + 2 * MARGIN
        box = QtCore.QRectF(plot.right(), plot.top(), sum(widths) + 2 * MARGIN, h)
        placed = [(e, plot.right() + MARGIN + sum(widths[:c]), plot.top() + MARGIN + r * ROW_H)
                  for c, col in enumerate(cols) for r, e in enumerate(col)]
    lay.key_rect = box
    for e, x, y in placed:
        base = y + (ROW_H + fm.ascent() - fm.descent()) / 2
        if e.kind == "text":
            lay.texts.append(Text(e.label, x, base, TEXT_PX))
            continue
        lay.swatches.append((e, QtCore.QRectF(x, y + 2, SWATCH_W, ROW_H - 4)))
        lay.texts.append(Text(e.label, x + SWATCH_W + SWATCH_GAP, base, TEXT_PX))


def _plan_bar(lay: Layout, bar: ColourBar, below: bool, plot: QtCore.QRectF, width: float) -> None:
    fm = QtGui.QFontMetricsF(font(TEXT_PX))
    if below:
        x0, x1 = MARGIN + 4, min(width - MARGIN - 4, MARGIN + 360)
        y = plot.bottom() + MARGIN
        lay.texts.append(Text(bar.quantity, x0, y + fm.ascent(), TEXT_PX))
        r = QtCore.QRectF(x0, y + ROW_H, x1 - x0, BAR_W)
        lay.bar_rect = r
        for v, anchor in ((bar.lo, "start"), (bar.hi, "end"), ((bar.lo + bar.hi) / 2, "middle")):
            x = {"start": r.left(), "end": r.right(), "middle": r.center().x()}[anchor]
            lay.texts.append(Text(bar.text(v), x, r.bottom() + 2 + fm.ascent(), TEXT_PX, anchor=anchor))
        lay.key_rect = QtCore.QRectF(0, plot.bottom(), width, r.bottom() + ROW_H + MARGIN - plot.bottom())
        return
    x = plot.right() + MARGIN
    y = plot.top() + MARGIN
    lay.texts.append(Text(bar.quantity, x, y + fm.ascent(), TEXT_PX))
    top = y + ROW_H + fm.ascent() / 2
    bottom = max(top + BAR_MIN_H, plot.bottom() - MARGIN - fm.ascent() / 2)
    r = QtCore.QRectF(x, top, BAR_W, bottom - top)
    lay.bar_rect = r
    for v, yy in ((bar.hi, r.top()), (bar.lo, r.bottom()), ((bar.lo + bar.hi) / 2, r.center().y())):
        lay.texts.append(Text(bar.text(v), r.right() + 6, yy + fm.ascent() / 2 - 1, TEXT_PX))
    lay.key_rect = QtCore.QRectF(plot.right(), plot.top(), _bar_width(bar), plot.height())


# ============================================================================ painting (PNG)
def _qt_pen(colour: QtGui.QColor, width: float, style=QtCore.Qt.PenStyle.SolidLine) -> QtGui.QPen:
    pen = QtGui.QPen(colour)
    pen.setWidthF(width)
    pen.setStyle(style)
    return pen


def paint(p: QtGui.QPainter, lay: Layout) -> None:
    """Paint the decoration of ``lay`` (not the plot) with ``p``, in layout pixels."""
    p.save()
    p.setRenderHint(QtGui.QPainter.RenderHint.Antialiasing, True)
    p.setRenderHint(QtGui.QPainter.RenderHint.TextAntialiasing, True)
    for e, r in lay.swatches:
        _paint_swatch(p, e, r)
    if lay.bar is not None and not lay.bar_rect.isEmpty():
        r = lay.bar_rect
        horizontal = r.width() > r.height()
        grad = QtGui.QLinearGradient(r.topLeft() if horizontal else r.bottomLeft(),
                                     r.topRight() if horizontal else r.topLeft())
        n = len(lay.bar.colours)
        for i, c in enumerate(lay.bar.colours):
            grad.setColorAt(i / max(n - 1, 1), QtGui.QColor(c))
        p.setPen(_qt_pen(QtGui.QColor(80, 80, 80), 0.8))
        p.setBrush(QtGui.QBrush(grad))
        p.drawRect(r)
    p.setPen(QtGui.QColor(0, 0, 0))
    for t in lay.texts:
        f = font(t.px, t.bold)
        p.setFont(f)
        w = QtGui.QFontMetricsF(f).horizontalAdvance(t.text)
        x = t.x - (w if t.anchor == "end" else w / 2 if t.anchor == "middle" else 0)
        p.drawText(QtCore.QPointF(x, t.y), t.text)
    p.restore()


def _paint_swatch(p: QtGui.QPainter, e: KeyEntry, r: QtCore.QRectF) -> None:
    c = QtGui.QColor(e.colour) if e.colour is not None else QtGui.QColor(0, 0, 0)
    cy = r.center().y()
    styles = {"line": QtCore.Qt.PenStyle.SolidLine, "dash": QtCore.Qt.PenStyle.DashLine,
              "dot": QtCore.Qt.PenStyle.DotLine}
    if e.kind in styles:
        p.setPen(_qt_pen(c, 2.0, styles[e.kind]))
        p.drawLine(QtCore.QPointF(r.left(), cy), QtCore.QPointF(r.right(), cy))
    elif e.kind in ("marker", "ring"):
        p.setPen(_qt_pen(QtGui.QColor(0, 0, 0) if e.kind == "marker" else c, 0.8 if e.kind == "marker" else 2.0))
        p.setBrush(c if e.kind == "marker" else QtCore.Qt.BrushStyle.NoBrush)
        p.drawEllipse(r.center(), 4.5, 4.5)
    elif e.kind == "star":
        p.setPen(_qt_pen(QtGui.QColor(0, 0, 0), 0.8))
        p.setBrush(c)
        p.drawPolygon(QtGui.QPolygonF([QtCore.QPointF(x, y) for x, y in _star(r.center().x(), cy, 6.5)]))
    else:
        p.setPen(_qt_pen(QtGui.QColor(90, 90, 90), 0.8))
        p.setBrush(c)
        p.drawRect(QtCore.QRectF(r.left() + 3, r.top() + 1, r.width() - 6, r.height() - 2))


def _star(cx: float, cy: float, R: float) -> list[tuple[float, float]]:
    return [(cx + (R if k % 2 == 0 else R * 0.45) * math.sin(k * math.pi / 5),
             cy - (R if k % 2 == 0 else R * 0.45) * math.cos(k * math.pi / 5)) for k in range(10)]


def compose_image(plot: QtGui.QImage, lay: Layout, scale: float, transparent: bool = False) -> QtGui.QImage:
    """The plot's image (``scale`` pixels per layout pixel) with the decoration around it."""
    w, h = max(1, round(lay.width * scale)), max(1, round(lay.height * scale))
    img = QtGui.QImage(w, h, QtGui.QImage.Format.Format_ARGB32_Premultiplied)
    img.fill(QtGui.QColor(0, 0, 0, 0) if transparent else QtGui.QColor(255, 255, 255))
    p = QtGui.QPainter(img)
    try:
        p.scale(scale, scale)
        p.drawImage(lay.plot, plot, QtCore.QRectF(0, 0, plot.width(), plot.height()))
        paint(p, lay)
    finally:
        p.end()
    return img


# ============================================================================ writing (SVG)
def _hex(c: QtGui.QColor) -> str:
    return QtGui.QColor(c).name(QtGui.QColor.NameFormat.HexRgb)


def _opacity(c: QtGui.QColor) -> str:
    a = QtGui.QColor(c).alphaF()
    return "" if a >= 1 else f' fill-opacity="{a:.3g}"'


def svg_elements(lay: Layout, dx: float = 0.0, dy: float = 0.0) -> str:
    """The decoration of ``lay`` as SVG elements, moved by ``(dx, dy)``."""
    out = ['<g id="fourtle-decoration">']
    for e, r in lay.swatches:
        out.append(_svg_swatch(e, r.translated(dx, dy)))
    if lay.bar is not None and not lay.bar_rect.isEmpty():
        r = lay.bar_rect.translated(dx, dy)
        horizontal = r.width() > r.height()
        coords = 'x1="0" y1="0" x2="1" y2="0"' if horizontal else 'x1="0" y1="1" x2="0" y2="0"'
        n = len(lay.bar.colours)
        stops = "".join(f'<stop offset="{i / max(n - 1, 1):.4g}" stop-color="{_hex(c)}"/>'
                        for i, c in enumerate(lay.bar.colours))
        out.append(f'<defs><linearGradient id="fourtle-colour-bar" {coords}>{stops}</linearGradient></defs>')
        out.append(f'<rect class="colour-bar" x="{r.x():.6g}" y="{r.y():.6g}" width="{r.width():.6g}" '
                   f'height="{r.height():.6g}" fill="url(#fourtle-colour-bar)" stroke="#505050" stroke-width="0.8"/>')
    for t in lay.texts:
        weight = ' font-weight="bold"' if t.bold else ""
        out.append(f'<text x="{t.x + dx:.6g}" y="{t.y + dy:.6g}" font-family="{FONT_FAMILY}" '
                   f'font-size="{t.px}" text-anchor="{t.anchor}" fill="#000000"{weight} '
                   f'xml:space="preserve">{escape(t.text)}</text>')
    out.append("</g>")
    return "\n".join(out)


def _svg_swatch(e: KeyEntry, r: QtCore.QRectF) -> str:
    c = e.colour if e.colour is not None else QtGui.QColor(0, 0, 0)
    col, cy, cx = _hex(c), r.center().y(), r.center().x()
    dash = {"line": "", "dash": ' stroke-dasharray="6,3"', "dot": ' stroke-dasharray="1.5,2.5"'}
    if e.kind in dash:
        return (f'<line class="swatch" x1="{r.left():.6g}" y1="{cy:.6g}" x2="{r.right():.6g}" y2="{cy:.6g}" '
                f'stroke="{col}" stroke-width="2"{dash[e.kind]}/>')
    if e.kind == "marker":
        return (f'<circle class="swatch" cx="{cx:.6g}" cy="{cy:.6g}" r="4.5" fill="{col}"{_opacity(c)} '
                f'stroke="#000000" stroke-width="0.8"/>')
    if e.kind == "ring":
        return f'<circle class="swatch" cx="{cx:.6g}" cy="{cy:.6g}" r="4.5" fill="none" stroke="{col}" stroke-width="2"/>'
    if e.kind == "star":
        pts = " ".join(f"{x:.4g},{y:.4g}" for x, y in _star(cx, cy, 6.5))
        return f'<polygon class="swatch" points="{pts}" fill="{col}" stroke="#000000" stroke-width="0.8"/>'
    return (f'<rect class="swatch" x="{r.left() + 3:.6g}" y="{r.top() + 1:.6g}" width="{r.width() - 6:.6g}" '
            f'height="{r.height() - 2:.6g}" fill="{col}"{_opacity(c)} stroke="#5a5a5a" stroke-width="0.8"/>')


_NUM = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def compose_svg(plot_svg: bytes, lay: Layout, transparent: bool = False) -> bytes:
    """The plot's SVG with the decoration around it.

    The plot's own elements keep their coordinates: its ``viewBox`` (the plot's rectangle, after a
    crop its content) is widened to the decorated picture and the decoration is written at the
    coordinates around it.
    """
    text = plot_svg.decode("utf-8")
    start = text.index("<svg")
    head_end = text.index(">", start)
    head = text[start:head_end]
    m = re.search(r'\sviewBox\s*="([^"]*)"', head)
    vx, vy, vw, vh = (float(v) for v in re.findall(_NUM, m.group(1))) if m else (0.0, 0.0, lay.plot.width(),
                                                                                  lay.plot.height())
    # one SVG unit is one layout pixel in both; the plot's rectangle starts at (vx, vy)
    dx, dy = vx - lay.plot.left(), vy - lay.plot.top()
    W, H = lay.width, lay.height
    head = re.sub(r'\swidth="[^"]*"', f' width="{W:g}"', head, count=1)
    head = re.sub(r'\sheight="[^"]*"', f' height="{H:g}"', head, count=1)
    box = f' viewBox="{dx:g} {dy:g} {W:g} {H:g}"'
    head = re.sub(r'\sviewBox\s*="[^"]*"', box, head, count=1) if m else head + box
    body = text[head_end + 1:]
    # a background of 100% (the uncropped plot's) is the plot's rectangle only
    body = re.sub(r'<rect width="100%" height="100%"',
                  f'<rect x="{vx:g}" y="{vy:g}" width="{vw:g}" height="{vh:g}"', body, count=1)
    ground = "" if transparent else (f'\n<rect class="background" x="{dx:g}" y="{dy:g}" width="{W:g}" '
                                     f'height="{H:g}" fill="#ffffff"/>')
    # what the plot draws past its rectangle (a label of a point out of view) was cut off by the
    # picture's edge; now the title or the key is there: the plot is clipped to its rectangle
    clip = (f'\n<clipPath id="fourtle-plot-area"><rect x="{vx:g}" y="{vy:g}" width="{vw:g}" height="{vh:g}"/>'
            f'</clipPath>\n<g clip-path="url(#fourtle-plot-area)">')
    end = body.rindex("</svg>")
    out = (text[:start] + head + ">" + ground + clip + body[:end] + "</g>\n" + svg_elements(lay, dx, dy)
           + "\n" + body[end:])
    return drop_texts_outside(out.encode("utf-8"), (vx, vy, vx + vw, vy + vh))


_MATRIX = re.compile(r"(matrix|translate|scale)\(([^)]*)\)")


def _transform(attr: str):
    """The affine map ``(a, b, c, d, e, f)`` of an SVG ``transform``; None for one not understood."""
    m = (1.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    rest = _MATRIX.sub("", attr).strip(" ,")
    if rest:
        return None
    for kind, args in _MATRIX.findall(attr):
        v = [float(x) for x in re.findall(_NUM, args)]
        if kind == "matrix" and len(v) == 6:
            t = tuple(v)
        elif kind == "translate" and v:
            t = (1.0, 0.0, 0.0, 1.0, v[0], v[1] if len(v) > 1 else 0.0)
        elif kind == "scale" and v:
            t = (v[0], 0.0, 0.0, v[1] if len(v) > 1 else v[0], 0.0, 0.0)
        else:
            return None
        a, b, c, d, e, f = m
        A, B, C, D, E, F = t
        m = (a * A + c * B, b * A + d * B, a * C + c * D, b * C + d * D, a * E + c * F + e, b * E + d * F + f)
    return m


def drop_texts_outside(data: bytes, rect: tuple[float, float, float, float]) -> bytes:
    """The SVG without the texts of the plot whose anchor lies outside ``rect`` (x0, y0, x1, y1).

    A PNG cuts them off at the plot's edge; in the decorated SVG they would print over the title
    or the key in viewers that ignore ``clipPath`` (Qt's own).  The decoration's texts stay.
    """
    from xml.dom import minidom

    doc = minidom.parseString(data)
    x0, y0, x1, y1 = rect
    gone = []

    def walk(node, m):
        for child in list(node.childNodes):
            if child.nodeType != child.ELEMENT_NODE or child.getAttribute("id") == "fourtle-decoration":
                continue
            cm = m
            if child.hasAttribute("transform") and m is not None:
                t = _transform(child.getAttribute("transform"))
                if t is None:
                    cm = None
                else:
                    a, b, c, d, e, f = m
                    A, B, C, D, E, F = t
                    cm = (a * A + c * B, b * A + d * B, a * C + c * D, b * C + d * D,
                          a * E + c * F + e, b * E + d * F + f)
            if child.tagName == "text" and cm is not None:
                try:
                    x, y = float(child.getAttribute("x") or 0), float(child.getAttribute("y") or 0)
                except ValueError:
                    continue
                a, b, c, d, e, f = cm
                X, Y = a * x + c * y + e, b * x + d * y + f
                if not (x0 - 0.5 <= X <= x1 + 0.5 and y0 - 0.5 <= Y <= y1 + 0.5):
                    gone.append(child)
                continue
            walk(child, cm)

    walk(doc.documentElement, (1.0, 0.0, 0.0, 1.0, 0.0, 0.0))
    if not gone:
        return data
    for el in gone:
        el.parentNode.removeChild(el)
    return doc.toxml(encoding="utf-8")
