"""A small figure canvas painted with QPainter: one drawing, written as PNG, SVG or PDF.

The paper's figures are drawn here rather than grabbed from the window's views: a figure has no
handles, no selection, no buttons, margins just wide enough for its tick labels and axis titles,
a legend, and every primitive clipped to its axes, so the SVG and the PDF are what the PNG shows.
An :class:`Axes` records primitives in data coordinates; :meth:`Figure.paint` lays the axes out
for the device's size and paints them, the same code for every file format.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Callable, Sequence

from PySide6 import QtCore, QtGui

FONT_FAMILY = "DejaVu Sans"
FORMATS = ("png", "svg", "pdf")


#: the most ticks an axis gets, whatever its range: every tick loop ends for any finite input
MAX_TICKS = 200
#: the largest magnitude a limit of an axes takes (widths are computed as sums of halves)
MAX_LIMIT = 1.7976931348623157e308


def nice_ticks(lo: float, hi: float, target: int = 6, integer: bool = False) -> list[float]:
    """Round tick values (1-2-5 steps) covering ``[lo, hi]``; whole numbers only if ``integer``.

    Ticks are ``k · step`` for whole ``k`` (no running sum), and the step is never finer than a
    few units in the last place of the ends: a finer step would not move a tick (``v + step ==
    v``).  So the list is finite and short for any finite input, also at 1e-320 or 1e308."""
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return [lo] if math.isfinite(lo) else []
    if hi <= lo:
        return [lo]
    target = max(int(target), 1)
    least = 4 * math.ulp(max(abs(lo), abs(hi)))
    raw = min(max((hi / 2 - lo / 2) * (2 / target), least), 1e308)  # halves: hi - lo may overflow
    mag = 10.0 ** math.floor(math.log10(raw))
    step = next((m * mag for m in (1, 2, 5, 10) if m * mag >= raw and math.isfinite(m * mag)), raw)
    if integer:
        step = max(1.0, float(round(step)))
    k0 = math.ceil(lo / step - 1e-9)
    k1 = math.floor(hi / step + 1e-9)
    if k1 - k0 >= MAX_TICKS:  # unreachable for a 1-2-5 step of the range; a bound all the same
        k1 = k0 + MAX_TICKS - 1
    return [k * step if k else 0.0 for k in range(k0, k1 + 1)] or [lo]


def tick_text(v: float, step: float) -> str:
    if not (math.isfinite(v) and math.isfinite(step) and step > 0):
        return f"{v:g}"
    if v == 0:
        return "0"
    if v and (abs(v) >= 1e15 or step < 1e-12 or (step < 1e-6 and abs(v) < 1e-3)):
        # far from 1 fixed decimals would be hundreds of digits: the digits the step resolves
        digits = max(0, math.floor(math.log10(abs(v))) - math.floor(math.log10(step) + 1e-9))
        return f"{v:.{min(digits, 17)}e}"
    if step >= 1 and abs(v - round(v)) < 1e-9:
        return str(int(round(v)))
    # nice_ticks steps are 1, 2 or 5 times a power of ten: that power's decimals suffice
    decimals = max(0, -int(math.floor(math.log10(step) + 1e-9)))
    return f"{v:.{decimals}f}"


def _half(lim) -> float:
    """Half the width of limits (always a float, also for limits at ±1.8e308)."""
    return lim[1] / 2 - lim[0] / 2


def usable_limits(lo: float, hi: float) -> tuple[float, float]:
    """``(lo, hi)`` as limits an axes can map to pixels: finite and at least a few units in the
    last place wide (so pixels per unit are finite; half the width is always a float)."""
    lo = min(max(lo, -MAX_LIMIT), MAX_LIMIT) if math.isfinite(lo) else (-MAX_LIMIT if lo < 0 else 0.0)
    hi = min(max(hi, -MAX_LIMIT), MAX_LIMIT) if math.isfinite(hi) else (MAX_LIMIT if hi > 0 else 1.0)
    if lo > hi:
        lo, hi = hi, lo
    least = 64 * math.ulp(max(abs(lo), abs(hi)))
    if hi / 2 - lo / 2 < least / 2:
        mid = lo / 2 + hi / 2
        lo, hi = mid - least / 2, mid + least / 2
    return lo, hi


#: where a label placed ``around`` its point may go: right, left, above, below, then the four
#: corners, each :data:`_GAP` pixels clear of the point
_AROUND = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1))
_GAP = 5.0


@dataclass
class _Prim:
    draw: Callable  # (painter, to_px) -> None
    bounds: tuple[float, float, float, float] | None  # x0, x1, y0, y1 in data units


@dataclass
class Axes:
    """One plot: primitives in data coordinates, limits, labels and a legend."""

    title: str = ""
    xlabel: str = ""
    ylabel: str = ""
    equal: bool = False
    axes_visible: bool = True
    integer_x: bool = False
    xlim: tuple[float, float] | None = None
    ylim: tuple[float, float] | None = None
    prims: list = field(default_factory=list)
    legend: list = field(default_factory=list)  # (label, pen, brush)
    #: "upper right", "upper left", "lower …" (inside the plot), "outside right" or "below" (beside
    #: it, never on the data)
    legend_loc: str = "upper right"
    #: with ``equal``, where the data stays when the other direction grows: "center" or "bottom"
    equal_anchor: str = "center"
    #: pixels between the data and the plot's frame: room for labels at the data's edge
    inner_pad: float = 0.0

    # -------------------------------------------------------------- primitives
    def polygon(self, pts, fill=None, stroke="#000000", width=1.0, alpha=255) -> None:
        pts = [(float(x), float(y)) for x, y in pts]
        brush = _brush(fill, alpha)
        pen = _pen(stroke, width)

        def draw(p, to_px):
            poly = clip_polygon([to_px(x, y) for x, y in pts], self._plot_rect)
            if len(poly) >= 3:
                p.setPen(pen)
                p.setBrush(brush)
                p.drawPolygon(QtGui.QPolygonF(poly))
        self.prims.append(_Prim(draw, _bounds(pts)))

    def line(self, pts, stroke="#000000", width=1.0, dash=False) -> None:
        pts = [(float(x), float(y)) for x, y in pts if math.isfinite(x) and math.isfinite(y)]
        if len(pts) < 2:
            return
        pen = _pen(stroke, width, dash)

        def draw(p, to_px):
            p.setPen(pen)
            p.setBrush(QtCore.Qt.BrushStyle.NoBrush)
            for piece in clip_polyline([to_px(x, y) for x, y in pts], self._plot_rect):
                p.drawPolyline(QtGui.QPolygonF(piece))
        self.prims.append(_Prim(draw, _bounds(pts)))

    def hline(self, y: float, stroke="#555555", width=1.0, dash=True) -> None:
        """A horizontal line across the whole axes (does not widen the limits in x)."""
        pen = _pen(stroke, width, dash)

        def draw(p, to_px):
            (x0, x1), (y0, y1) = self._lims
            if y0 <= y <= y1:
                p.setPen(pen)
                p.drawLine(to_px(x0, y), to_px(x1, y))
        self.prims.append(_Prim(draw, (math.nan, math.nan, y, y)))

    def points(self, pts, fill="#000000", size=5.0, stroke="#000000") -> None:
        pts = [(float(x), float(y)) for x, y in pts]
        brush, pen = _brush(fill, 255), _pen(stroke, 0.8)

        def draw(p, to_px):
            p.setPen(pen)
            p.setBrush(brush)
            for x, y in pts:
                c = to_px(x, y)
                if self._plot_rect.contains(c):
                    p.drawEllipse(c, size / 2, size / 2)
                    self._marks.append(QtCore.QRectF(c.x() - size / 2 - 1, c.y() - size / 2 - 1, size + 2, size + 2))
        self.prims.append(_Prim(draw, _bounds(pts)))

    def text(self, x: float, y: float, s: str, color="#000000", size=9.0, anchor=(0.5, 0.5),
             bold=False, background=False, optional=False, around=False) -> None:
        """Text at a data point; ``anchor`` (0..1, 0..1) is the point of the text box placed there.

        An ``optional`` label is left out where it would overlap a label already drawn (labels
        are drawn in the order given, so give the important ones first).  With ``around`` a label
        that would overlap a label or a marker drawn before it moves to the first free place
        around its point (right, left, above, below, the corners), and only then gives way.
        """
        def draw(p, to_px):
            f = _font(size, bold)
            p.setFont(f)
            fm = QtGui.QFontMetricsF(f)
            w, h = fm.horizontalAdvance(s), fm.height()
            c = to_px(x, y)
            taken = self._placed + (self._marks if around else [])
            rects = [QtCore.QRectF(c.x() - anchor[0] * w, c.y() - anchor[1] * h, w, h)]
            if around:
                rects += [QtCore.QRectF(c.x() + dx * (w / 2 + _GAP) - w / 2, c.y() - dy * (h / 2 + _GAP) - h / 2, w, h)
                          for dx, dy in _AROUND]
            free = [r for r in rects if self._plot_rect.contains(r) and not any(r.intersects(o) for o in taken)
                    and (not around or self._nearest_is(c, r.center()))]
            r = free[0] if free else rects[0]
            if not self._plot_rect.contains(r):
                return  # a label is drawn whole or not at all
            if not free:
                if optional:
                    return
            self._placed.append(r)
            self.labels.append((s, r))
            if background:
                p.setPen(QtCore.Qt.PenStyle.NoPen)
                p.setBrush(QtGui.QColor(255, 255, 255, 200))
                p.drawRect(r.adjusted(-1, 0, 1, 0))
            p.setPen(QtGui.QColor(color))
            p.drawText(r, QtCore.Qt.AlignmentFlag.AlignCenter, s)
        self.prims.append(_Prim(draw, (x, x, y, y)))

    def _nearest_is(self, own: QtCore.QPointF, at: QtCore.QPointF) -> bool:
        """Whether no marker is nearer to ``at`` than the point ``own`` (a label a reader could
        give to another point is no label)."""
        d = (at.x() - own.x()) ** 2 + (at.y() - own.y()) ** 2
        return all((at.x() - m.center().x()) ** 2 + (at.y() - m.center().y()) ** 2 >= d - 1e-6 for m in self._marks)

    def add_legend(self, label: str, stroke=None, fill=None, width=1.5, dash=False) -> None:
        self.legend.append((label, _pen(stroke, width, dash) if stroke else None, _brush(fill, 255) if fill else None))

    # -------------------------------------------------------------- layout
    def limits(self) -> tuple[tuple[float, float], tuple[float, float]]:
        xs, ys = [], []
        for pr in self.prims:
            if pr.bounds is None:
                continue
            x0, x1, y0, y1 = pr.bounds
            xs += [v for v in (x0, x1) if math.isfinite(v)]
            ys += [v for v in (y0, y1) if math.isfinite(v)]
        xl = self.xlim or ((min(xs), max(xs)) if xs else (0.0, 1.0))
        yl = self.ylim or ((min(ys), max(ys)) if ys else (0.0, 1.0))
        if xl[1] <= xl[0]:
            xl = (xl[0] - 0.5, xl[0] + 0.5)
        if yl[1] <= yl[0]:
            yl = (yl[0] - 0.5, yl[0] + 0.5)
        if self.xlim is None:
            pad = 0.08 * _half(xl)
            xl = (xl[0] - pad, xl[1] + pad)
        if self.ylim is None:
            pad = 0.08 * _half(yl)
            yl = (yl[0] - pad, yl[1] + pad)
        return usable_limits(*xl), usable_limits(*yl)

    def paint(self, p: QtGui.QPainter, rect: QtCore.QRectF) -> None:
        xl, yl = self.limits()
        f_tick, f_label = _font(8.5), _font(9.5)
        fm_t, fm_l = QtGui.QFontMetricsF(f_tick), QtGui.QFontMetricsF(f_label)
        xt = nice_ticks(*xl, integer=self.integer_x) if self.axes_visible else []
        yt = nice_ticks(*yl) if self.axes_visible else []
        xstep = (xt[1] - xt[0]) if len(xt) > 1 else 1.0
        ystep = (yt[1] - yt[0]) if len(yt) > 1 else 1.0
        ytexts = [tick_text(v, ystep) for v in yt]
        top = (fm_l.height() * 1.4) if self.title else 6
        left = 6 + ((max((fm_t.horizontalAdvance(s) for s in ytexts), default=0) + 6
                     + (fm_l.height() + 4 if self.ylabel else 0)) if self.axes_visible else 0)
        bottom = 6 + ((fm_t.height() + 4 + (fm_l.height() + 2 if self.xlabel else 0)) if self.axes_visible else 0)
        right = 10 + (self._legend_size()[0] + 8 if self.legend and self.legend_loc == "outside right" else 0)
        legend_rows = self._legend_rows(rect.width() - left - right) if self.legend_loc == "below" else []
        bottom += (QtGui.QFontMetricsF(_font(8.5)).height() + 4) * len(legend_rows) + (4 if legend_rows else 0)
        frame = QtCore.QRectF(rect.left() + left, rect.top() + top, rect.width() - left - right,
                              rect.height() - top - bottom)
        pad = self.inner_pad
        plot = frame.adjusted(pad, pad, -pad, -pad)
        if self.equal:
            # one data unit the same length in x and y: shrink one direction, centred (compared
            # as ratios of widths: pixels per unit overflow for data 1e-320 wide)
            hx, hy = _half(xl), _half(yl)
            want = max(plot.width(), 1.0) / max(plot.height(), 1.0)
            if hx < hy * want:
                extra = hy * want - hx  # on each side
                xl = usable_limits(xl[0] - extra, xl[1] + extra)
            else:
                extra = hx / want - hy
                yl = usable_limits(*((yl[0], yl[1] + extra + extra) if self.equal_anchor == "bottom" else
                                     (yl[0] - extra, yl[1] + extra)))
            xt = nice_ticks(*xl) if self.axes_visible else []
            yt = nice_ticks(*yl) if self.axes_visible else []
            xstep = (xt[1] - xt[0]) if len(xt) > 1 else 1.0
            ystep = (yt[1] - yt[0]) if len(yt) > 1 else 1.0
            ytexts = [tick_text(v, ystep) for v in yt]
        # the data fill `plot`; the frame, the clipping and the grid are `frame`, `inner_pad` wider
        if pad:
            fx = 2 * (_half(xl) / max(plot.width(), 1.0)) * pad
            fy = 2 * (_half(yl) / max(plot.height(), 1.0)) * pad
            xl, yl = usable_limits(xl[0] - fx, xl[1] + fx), usable_limits(yl[0] - fy, yl[1] + fy)
            plot = frame
            if self.axes_visible:
                xt, yt = nice_ticks(*xl, integer=self.integer_x), nice_ticks(*yl)
                xstep = (xt[1] - xt[0]) if len(xt) > 1 else 1.0
                ystep = (yt[1] - yt[0]) if len(yt) > 1 else 1.0
                ytexts = [tick_text(v, ystep) for v in yt]
        self._lims = (xl, yl)
        self._plot_rect = plot
        self._placed: list[QtCore.QRectF] = []
        self._marks: list[QtCore.QRectF] = []  # the markers drawn (points), for labels that avoid them
        self.labels: list[tuple[str, QtCore.QRectF]] = []  # the texts drawn and where, for checks
        self.legend_rect: QtCore.QRectF | None = None  # where the key was painted, for checks

        hx, hy = _half(xl), _half(yl)

        def to_px(x, y):  # in halves: exact as x - x0 for ordinary floats, finite up to ±1.8e308
            return QtCore.QPointF(plot.left() + (x / 2 - xl[0] / 2) / hx * plot.width(),
                                  plot.bottom() - (y / 2 - yl[0] / 2) / hy * plot.height())
        self.to_px = to_px  # the last paint's data-to-pixel map, for checks of the layout

        p.save()
        if self.title:
            p.setFont(_font(10, True))
            p.setPen(QtGui.QColor("#000000"))
            p.drawText(QtCore.QRectF(rect.left(), rect.top(), rect.width(), top),
                       QtCore.Qt.AlignmentFlag.AlignCenter, self.title)
        if self.axes_visible:
            grid = _pen("#e6e6e6", 0.8)
            p.setPen(grid)
            for v in xt:
                a, b = to_px(v, yl[0]), to_px(v, yl[1])
                p.drawLine(a, b)
            for v in yt:
                a, b = to_px(xl[0], v), to_px(xl[1], v)
                p.drawLine(a, b)
        p.setClipRect(plot)
        for pr in self.prims:
            pr.draw(p, to_px)
        p.setClipping(False)
        if self.axes_visible:
            p.setPen(_pen("#000000", 1.0))
            p.setBrush(QtCore.Qt.BrushStyle.NoBrush)
            p.drawRect(plot)
            p.setFont(f_tick)
            for v in xt:
                c = to_px(v, yl[0])
                s = tick_text(v, xstep)
                w = fm_t.horizontalAdvance(s)
                p.drawLine(c, c + QtCore.QPointF(0, 3))
                p.drawText(QtCore.QRectF(c.x() - w / 2 - 2, c.y() + 3, w + 4, fm_t.height()),
                           QtCore.Qt.AlignmentFlag.AlignCenter, s)
            for v, s in zip(yt, ytexts):
                c = to_px(xl[0], v)
                w = fm_t.horizontalAdvance(s)
                p.drawLine(c, c - QtCore.QPointF(3, 0))
                p.drawText(QtCore.QRectF(c.x() - w - 5, c.y() - fm_t.height() / 2, w + 2, fm_t.height()),
                           QtCore.Qt.AlignmentFlag.AlignRight | QtCore.Qt.AlignmentFlag.AlignVCenter, s)
            p.setFont(f_label)
            if self.xlabel:  # above a legend below the axes
                below = (QtGui.QFontMetricsF(_font(8.5)).height() + 4) * len(legend_rows) + (4 if legend_rows else 0)
                p.drawText(QtCore.QRectF(plot.left(), rect.bottom() - below - fm_l.height() - 2, plot.width(),
                                         fm_l.height()),
                           QtCore.Qt.AlignmentFlag.AlignCenter, self.xlabel)
            if self.ylabel:
                p.save()
                p.translate(rect.left() + 4 + fm_l.height() / 2, plot.center().y())
                p.rotate(-90)
                p.drawText(QtCore.QRectF(-plot.height() / 2, -fm_l.height() / 2, plot.height(), fm_l.height()),
                           QtCore.Qt.AlignmentFlag.AlignCenter, self.ylabel)
                p.restore()
        if self.legend and self.legend_loc == "below":
            self._paint_legend_below(p, plot, legend_rows, rect.bottom())
        elif self.legend:
            self._paint_legend(p, plot)
        p.restore()

    def _legend_rows(self, width: float) -> list[list[int]]:
        """Legend entries laid out left to right in rows no wider than ``width``."""
        fm = QtGui.QFontMetricsF(_font(8.5))
        rows: list[list[int]] = [[]]
        used = 0.0
        for i, (lab, *_rest) in enumerate(self.legend):
            w = fm.horizontalAdvance(lab) + 46
            if rows[-1] and used + w > width:
                rows.append([])
                used = 0.0
            rows[-1].append(i)
            used += w
        return rows if rows[0] else []

    def _paint_legend_below(self, p: QtGui.QPainter, plot: QtCore.QRectF, rows, bottom: float) -> None:
        f = _font(8.5)
        fm = QtGui.QFontMetricsF(f)
        lh = fm.height() + 4
        p.setFont(f)
        y = bottom - lh * len(rows) - 2
        for row in rows:
            widths = [fm.horizontalAdvance(self.legend[i][0]) + 46 for i in row]
            x = plot.center().x() - sum(widths) / 2
            cy = y + lh / 2
            for i, w in zip(row, widths):
                _legend_entry(p, self.legend[i], x, cy, w, lh)
                x += w
            y += lh
        self.legend_rect = QtCore.QRectF(plot.left(), bottom - lh * len(rows) - 2, plot.width(), lh * len(rows))

    def _legend_size(self) -> tuple[float, float]:
        fm = QtGui.QFontMetricsF(_font(8.5))
        lh = fm.height() + 2
        return max(fm.horizontalAdvance(lab) for lab, *_ in self.legend) + 34, lh * len(self.legend) + 6

    def _paint_legend(self, p: QtGui.QPainter, plot: QtCore.QRectF) -> None:
        f = _font(8.5)
        fm = QtGui.QFontMetricsF(f)
        lh = fm.height() + 2
        w, h = self._legend_size()
        if self.legend_loc == "outside right":
            x, y = plot.right() + 8, plot.top()
        else:
            x = plot.right() - w - 6 if "right" in self.legend_loc else plot.left() + 6
            y = plot.top() + 6 if "upper" in self.legend_loc else plot.bottom() - h - 6
        box = self.legend_rect = QtCore.QRectF(x, y, w, h)
        p.setPen(_pen("#999999", 0.8))
        p.setBrush(QtGui.QColor(255, 255, 255, 225))
        p.drawRect(box)
        p.setFont(f)
        for i, entry in enumerate(self.legend):
            _legend_entry(p, entry, x + 2, y + 3 + lh * i + lh / 2, w - 2, lh)


def _legend_entry(p: QtGui.QPainter, entry, x: float, cy: float, w: float, lh: float) -> None:
    """One legend entry at ``x``, centred on ``cy``: a swatch (filled box or line), then its label."""
    lab, pen, brush = entry
    if brush is not None:
        p.setPen(pen or QtCore.Qt.PenStyle.NoPen)
        p.setBrush(brush)
        p.drawRect(QtCore.QRectF(x + 4, cy - 5, 18, 10))
    elif pen is not None:
        p.setPen(pen)
        p.drawLine(QtCore.QPointF(x + 3, cy), QtCore.QPointF(x + 23, cy))
    p.setPen(QtGui.QColor("#000000"))
    p.drawText(QtCore.QRectF(x + 28, cy - lh / 2, w - 28, lh),
               QtCore.Qt.AlignmentFlag.AlignLeft | QtCore.Qt.AlignmentFlag.AlignVCenter, lab)


@dataclass
class Figure:
    """Axes side by side (``columns``), written at ``width × height`` layout pixels."""

    axes: Sequence[Axes]
    width: int = 720
    height: int = 480
    columns: int = 0
    #: for one equal-aspect axes: change ``height`` (or, for a tall drawing, ``width``) so the
    #: drawing fills the figure instead of floating in white
    crop: bool = False

    def __post_init__(self) -> None:
        if not (self.crop and len(self.axes) == 1 and self.axes[0].equal):
            return
        ax = self.axes[0]
        (x0, x1), (y0, y1) = ax.limits()
        # room for tick labels, titles, the legend below and the inner padding, roughly
        mx = 16 + (70 if ax.axes_visible else 0) + 2 * ax.inner_pad
        my = (30 if ax.title else 10) + (45 if ax.axes_visible else 0) + 2 * ax.inner_pad \
            + (24 if ax.legend and ax.legend_loc == "below" else 0)
        aspect = _half((y0, y1)) / _half((x0, x1))
        h = my + (self.width - mx) * aspect
        if h <= 1.6 * self.width:
            self.height = int(max(h, 160))
        else:  # tall: keep the height, narrow the figure
            self.width = int(max(mx + (self.height - my) / aspect, 240))

    def paint(self, p: QtGui.QPainter, rect: QtCore.QRectF) -> None:
        p.setRenderHint(QtGui.QPainter.RenderHint.Antialiasing, True)
        p.setRenderHint(QtGui.QPainter.RenderHint.TextAntialiasing, True)
        n = len(self.axes)
        cols = self.columns or n
        rows = math.ceil(n / cols)
        cw, rh = rect.width() / cols, rect.height() / rows
        for i, ax in enumerate(self.axes):
            r, c = divmod(i, cols)
            ax.paint(p, QtCore.QRectF(rect.left() + c * cw, rect.top() + r * rh, cw, rh))

    def save(self, path: str | os.PathLike, fmt: str | None = None, scale: float = 2.0) -> None:
        """Write the figure; the format is ``fmt`` or the file's extension (png, svg, pdf)."""
        path = os.fspath(path)
        fmt = (fmt or os.path.splitext(path)[1].lstrip(".")).lower()
        if fmt not in FORMATS:
            raise ValueError(f"unknown figure format {fmt!r}")
        rect = QtCore.QRectF(0, 0, self.width, self.height)
        if fmt == "png":
            img = QtGui.QImage(int(self.width * scale), int(self.height * scale), QtGui.QImage.Format.Format_ARGB32)
            img.fill(QtGui.QColor("white"))
            p = QtGui.QPainter(img)
            p.scale(scale, scale)
            self.paint(p, rect)
            p.end()
            if not img.save(path, "PNG"):
                raise OSError(f"could not write {path}")
        elif fmt == "svg":
            from PySide6 import QtSvg

            gen = QtSvg.QSvgGenerator()
            gen.setFileName(path)
            gen.setSize(QtCore.QSize(self.width, self.height))
            gen.setViewBox(rect)
            gen.setTitle("fourtle figure")
            p = QtGui.QPainter(gen)
            self.paint(p, rect)
            p.end()
        else:
            writer = QtGui.QPdfWriter(path)
            writer.setResolution(72)
            writer.setPageSize(QtGui.QPageSize(QtCore.QSizeF(self.width, self.height), QtGui.QPageSize.Unit.Point))
            writer.setPageMargins(QtCore.QMarginsF(0, 0, 0, 0))
            p = QtGui.QPainter(writer)
            self.paint(p, rect)
            p.end()


def clip_polyline(pts: list[QtCore.QPointF], rect: QtCore.QRectF) -> list[list[QtCore.QPointF]]:
    """The parts of a polyline inside ``rect`` (the SVG exporter's Liang–Barsky clipping)."""
    from ..export import clip_polyline as clip_points

    pieces = clip_points([(p.x(), p.y()) for p in pts], (rect.left(), rect.top(), rect.right(), rect.bottom()))
    return [[QtCore.QPointF(x, y) for x, y in piece] for piece in pieces if len(piece) >= 2]


def clip_polygon(pts: list[QtCore.QPointF], rect: QtCore.QRectF) -> list[QtCore.QPointF]:
    """The polygon cut to ``rect`` (Sutherland–Hodgman)."""
    out = [(p.x(), p.y()) for p in pts]
    edges = ((0, rect.left(), 1), (0, rect.right(), -1), (1, rect.top(), 1), (1, rect.bottom(), -1))
    for axis, v, sign in edges:
        src, out = out, []
        if not src:
            break
        for i, cur in enumerate(src):
            prev = src[i - 1]
            cin, pin = sign * (cur[axis] - v) >= 0, sign * (prev[axis] - v) >= 0
            if cin != pin:
                t = (v - prev[axis]) / (cur[axis] - prev[axis])
                out.append((prev[0] + t * (cur[0] - prev[0]), prev[1] + t * (cur[1] - prev[1])))
            if cin:
                out.append(cur)
    return [QtCore.QPointF(x, y) for x, y in out]


def _font(size: float, bold: bool = False) -> QtGui.QFont:
    f = QtGui.QFont(FONT_FAMILY)
    f.setPointSizeF(size)
    f.setBold(bold)
    return f


def _pen(color, width: float = 1.0, dash: bool = False) -> QtGui.QPen:
    if color is None:
        return QtGui.QPen(QtCore.Qt.PenStyle.NoPen)
    pen = QtGui.QPen(QtGui.QColor(color))
    pen.setWidthF(width)
    pen.setCosmetic(True)
    pen.setJoinStyle(QtCore.Qt.PenJoinStyle.RoundJoin)
    if dash:
        pen.setStyle(QtCore.Qt.PenStyle.DashLine)
    return pen


def _brush(color, alpha: int) -> QtGui.QBrush:
    if color is None:
        return QtGui.QBrush(QtCore.Qt.BrushStyle.NoBrush)
    c = QtGui.QColor(color)
    c.setAlpha(alpha)
    return QtGui.QBrush(c)


def _bounds(pts) -> tuple[float, float, float, float] | None:
    xs = [x for x, _ in pts if math.isfinite(x)]
    ys = [y for _, y in pts if math.isfinite(y)]
    if not xs or not ys:
        return None
    return (min(xs), max(xs), min(ys), max(ys))
