"""Pictures of views: PNG of any widget or pyqtgraph item, SVG of pyqtgraph plots, the clipboard.

Everything has a bytes path (:func:`png_bytes`, :func:`svg_bytes`) so it is testable without
files or dialogs; :func:`export_png`, :func:`export_svg` and :func:`export_picture` write files
atomically; :func:`copy_to_clipboard` puts an image on the clipboard.

Targets: a ``QWidget`` (a view, the whole window), a pyqtgraph ``PlotWidget`` / ``GraphicsView``
(its plot item or scene), a ``PlotItem`` or any ``QGraphicsItem``, a ``QGraphicsScene``.

Two things this module works around (DESIGN.md, known pitfalls):

* pyqtgraph 0.14.0's ``SVGExporter`` fails on every plot with Qt 6.11+: Qt now ends closed
  sub-paths with ``Z`` and the exporter's coordinate rewriting expects ``x,y`` pairs only
  (pyqtgraph issue 3495, fixed upstream by "svg path: support Z closepath").  We keep the
  exporter, which clips each view box with a ``<clipPath>`` (``QSvgGenerator`` alone does not
  clip), and wrap its ``correctCoordinates`` so that ``Z`` commands are taken out before the
  rewrite and put back after it.
* Antialiasing makes exports of million-triangle meshes ~60x slower, so a picture whose
  vector complexity exceeds :data:`ANTIALIAS_LIMIT` is rendered without it.

A mesh too fine for a sensible vector file (more than :data:`MAX_SVG_ELEMENTS` path elements,
about 50 000 filled triangles, a ~5 MB SVG) is embedded in the SVG as a PNG image at twice the
picture's resolution, or refused with :class:`VectorTooComplexError` (``too_complex="refuse"``).

Views can tell the exporter how complex they are: an item with a method
``export_complexity() -> int`` (the number of path elements -- a filled triangle is 4 -- a vector
file of it would hold) is trusted; other items are measured (path element counts, or their
paint commands recorded into a ``QPicture``).
"""

from __future__ import annotations

import base64
import contextlib
import inspect
import os
import re
from typing import Any, Iterable, Iterator

from PySide6 import QtCore, QtGui, QtWidgets

from ..core.errors import FourtleError

# path elements (M/L/C…; a filled triangle is 4) above which an SVG embeds a raster image
MAX_SVG_ELEMENTS = 200_000
# path elements above which pictures are drawn without antialiasing (DESIGN.md pitfall)
ANTIALIAS_LIMIT = 20_000
# the raster image embedded in an SVG that is too complex has this many pixels per SVG unit
RASTER_IN_SVG_SCALE = 2.0
# QPicture bytes per path element (a QPainterPath element is stored as a type and two doubles)
_PICTURE_BYTES_PER_ELEMENT = 16

Size = tuple[int, int]


class ExportError(FourtleError):
    """A picture could not be made or written; the message says why."""


class VectorTooComplexError(ExportError):
    """The picture holds too many shapes for a sensible vector file."""


# =============================================================================== targets
def _pg():
    import pyqtgraph as pg

    return pg


def _graphics_root(target: Any) -> QtWidgets.QGraphicsItem | QtWidgets.QGraphicsScene | None:
    """The pyqtgraph item or scene to export for ``target``, or None for a plain widget."""
    pg = _pg()
    if isinstance(target, (QtWidgets.QGraphicsItem, QtWidgets.QGraphicsScene)):
        return target
    if isinstance(target, pg.PlotWidget):
        return target.getPlotItem()
    if isinstance(target, pg.GraphicsView):
        ci = getattr(target, "centralWidget", None)
        return ci if isinstance(ci, QtWidgets.QGraphicsItem) else target.scene()
    return None


def _scene_of(root) -> QtWidgets.QGraphicsScene:
    scene = root if isinstance(root, QtWidgets.QGraphicsScene) else root.scene()
    if scene is None:
        raise ExportError("The item to export is not in a scene (add it to a plot first).")
    return scene


def _items_under(root) -> list[QtWidgets.QGraphicsItem]:
    if isinstance(root, QtWidgets.QGraphicsScene):
        return list(root.items())
    out, todo = [], [root]
    while todo:
        it = todo.pop()
        out.append(it)
        todo.extend(it.childItems())
    return out


def _graphics_views(widget: QtWidgets.QWidget) -> list[QtWidgets.QGraphicsView]:
    views = widget.findChildren(QtWidgets.QGraphicsView)
    if isinstance(widget, QtWidgets.QGraphicsView):
        views.insert(0, widget)
    return views


# =============================================================================== complexity
def item_complexity(item: QtWidgets.QGraphicsItem) -> int:
    """Path elements a vector export of ``item`` alone (not its children) would hold."""
    hook = getattr(item, "export_complexity", None)
    if callable(hook):
        return int(hook())
    if not item.isVisible():
        return 0
    pg = _pg()
    if isinstance(item, QtWidgets.QGraphicsPathItem):
        return item.path().elementCount()
    if isinstance(item, QtWidgets.QGraphicsPolygonItem):
        return item.polygon().size()
    if isinstance(item, pg.PlotCurveItem):
        n = 0 if item.xData is None else len(item.xData)
        return 2 * n if item.opts.get("fillLevel") is not None or item.opts.get("brush") is not None else n
    if isinstance(item, pg.ScatterPlotItem):
        return 5 * len(item.data)  # a symbol is a small closed path
    if isinstance(item, (pg.ImageItem, pg.AxisItem, pg.ViewBox, pg.PlotItem, pg.LabelItem,
                         pg.GraphicsLayout, pg.TextItem, pg.ButtonItem)):
        return 0  # images are embedded as one image; axes and labels are a few dozen elements
    if type(item).paint is QtWidgets.QGraphicsItem.paint:
        return 0
    return _recorded_complexity(item)


def _recorded_complexity(item: QtWidgets.QGraphicsItem) -> int:
    """Record an unknown item's paint commands in a QPicture and size them."""
    pic = QtGui.QPicture()
    p = QtGui.QPainter(pic)
    try:
        opt = QtWidgets.QStyleOptionGraphicsItem()
        opt.exposedRect = item.boundingRect()
        item.paint(p, opt, None)
    except Exception:  # pragma: no cover - an item that cannot paint here: count it as simple
        return 0
    finally:
        p.end()
    return pic.size() // _PICTURE_BYTES_PER_ELEMENT


def vector_complexity(target: Any) -> int:
    """Path elements a vector file of ``target`` would hold (visible items only)."""
    root = _graphics_root(target)
    if root is not None:
        roots = [root]
    elif isinstance(target, QtWidgets.QWidget):
        roots = [v.scene() for v in _graphics_views(target) if v.isVisible() and v.scene() is not None]
    else:
        raise ExportError(f"Cannot export a {type(target).__name__}: give a widget, a plot or a scene.")
    return sum(item_complexity(it) for r in roots for it in _items_under(r)
               if isinstance(it, QtWidgets.QGraphicsItem) and it.isVisible())


# =============================================================================== PNG
def _output_size(natural: QtCore.QSizeF, size: Size | None, scale: float) -> tuple[int, int]:
    if size is not None:
        w, h = int(size[0]), int(size[1])
    else:
        if not scale or scale <= 0:
            raise ExportError(f"The scale factor must be positive, got {scale!r}.")
        w, h = round(natural.width() * scale), round(natural.height() * scale)
    if w <= 0 or h <= 0:
        raise ExportError(f"Cannot make a picture of {w}x{h} pixels; the view may not be shown yet "
                          "or the size asked for is empty.")
    if w * h > 400_000_000:
        raise ExportError(f"A picture of {w}x{h} pixels is too large (at most 400 megapixels).")
    return w, h


@contextlib.contextmanager
def _export_mode(items: Iterable[QtWidgets.QGraphicsItem], opts: dict) -> Iterator[None]:
    """pyqtgraph items read ``_exportOpts`` (antialias, background) while painting for export."""
    touched = [it for it in items if hasattr(it, "setExportMode")]
    for it in touched:
        it.setExportMode(True, opts)
    try:
        yield
    finally:
        for it in touched:
            it.setExportMode(False)


@contextlib.contextmanager
def _views_prepared(views: list[QtWidgets.QGraphicsView], antialias: bool, transparent: bool):
    """Temporarily turn off antialiasing and/or the background of every graphics view."""
    saved = [(v, v.renderHints(), v.backgroundBrush(), v.viewport().autoFillBackground(),
              v.scene().backgroundBrush() if v.scene() is not None else None,
              QtGui.QPalette(v.viewport().palette())) for v in views]
    none = QtGui.QBrush(QtCore.Qt.BrushStyle.NoBrush)
    try:
        for v in views:
            if not antialias:
                v.setRenderHint(QtGui.QPainter.RenderHint.Antialiasing, False)
            if transparent:
                # a view without a brush draws the scene's, so both go
                v.setBackgroundBrush(none)
                v.viewport().setAutoFillBackground(False)
                pal = QtGui.QPalette(v.viewport().palette())
                for role in (QtGui.QPalette.ColorRole.Window, QtGui.QPalette.ColorRole.Base):
                    pal.setColor(role, QtGui.QColor(0, 0, 0, 0))
                v.viewport().setPalette(pal)
                if v.scene() is not None:
                    v.scene().setBackgroundBrush(none)
        yield
    finally:
        for v, hints, brush, fill, scene_brush, palette in saved:
            v.setRenderHints(hints)
            v.viewport().setPalette(palette)
            v.setBackgroundBrush(brush)
            v.viewport().setAutoFillBackground(fill)
            if scene_brush is not None and v.scene() is not None:
                v.scene().setBackgroundBrush(scene_brush)


def _background_color(scene: QtWidgets.QGraphicsScene) -> QtGui.QColor:
    views = scene.views()
    brush = views[0].backgroundBrush() if views else scene.backgroundBrush()
    if brush.style() == QtCore.Qt.BrushStyle.NoBrush:
        return QtGui.QColor(0, 0, 0, 0)
    return QtGui.QColor(brush.color())


def _new_image(w: int, h: int, fill: QtGui.QColor) -> QtGui.QImage:
    img = QtGui.QImage(w, h, QtGui.QImage.Format.Format_ARGB32_Premultiplied)
    if img.isNull():
        raise ExportError(f"Not enough memory for a picture of {w}x{h} pixels.")
    img.fill(fill)
    return img


def render_image(target: Any, *, size: Size | None = None, scale: float = 1.0,
                 transparent: bool = False, antialias: bool | None = None) -> QtGui.QImage:
    """A ``QImage`` of ``target``.

    ``size`` is the output in pixels ``(w, h)``; otherwise the target's own size times ``scale``
    (a scale of 2 gives a sharper picture of the same layout, not a bigger layout).
    ``transparent`` leaves the background out.  ``antialias=None`` decides by complexity
    (off above :data:`ANTIALIAS_LIMIT` path elements).
    """
    if antialias is None:
        antialias = vector_complexity(target) <= ANTIALIAS_LIMIT
    root = _graphics_root(target)
    if root is not None and not isinstance(target, QtWidgets.QWidget):
        return _render_graphics(root, size, scale, transparent, antialias)
    if isinstance(target, QtWidgets.QWidget):
        return _render_widget(target, size, scale, transparent, antialias)
    raise ExportError(f"Cannot export a {type(target).__name__}: give a widget, a plot or a scene.")


def _render_widget(widget: QtWidgets.QWidget, size, scale, transparent, antialias) -> QtGui.QImage:
    natural = QtCore.QSizeF(widget.size())
    w, h = _output_size(natural, size, scale)
    img = _new_image(w, h, QtGui.QColor(0, 0, 0, 0) if transparent else widget.palette().window().color())
    sx, sy = w / natural.width(), h / natural.height()
    uniform = abs(sx - sy) < 1e-9
    if uniform:
        img.setDevicePixelRatio(sx)  # widgets draw text and lines at the higher resolution
    flags = QtWidgets.QWidget.RenderFlag.DrawChildren
    if not transparent:
        flags |= QtWidgets.QWidget.RenderFlag.DrawWindowBackground
    views = _graphics_views(widget)
    items = [it for v in views if v.scene() is not None for it in v.scene().items()]
    p = QtGui.QPainter(img)
    try:
        p.setRenderHint(QtGui.QPainter.RenderHint.Antialiasing, antialias)
        if not uniform:
            p.scale(sx, sy)
        with _views_prepared(views, antialias, transparent), \
                _export_mode(items, {"antialias": antialias, "painter": p,
                                     "background": QtGui.QColor(0, 0, 0, 0) if transparent else None}):
            for v in views:
                if hasattr(v.scene(), "prepareForPaint"):
                    v.scene().prepareForPaint()
            # QWidget.render: QGraphicsView overrides render() with a scene-rendering signature
            QtWidgets.QWidget.render(widget, p, QtCore.QPoint(), QtGui.QRegion(), flags)
    finally:
        p.end()
    img.setDevicePixelRatio(1.0)
    return img


def _source_rect(root) -> QtCore.QRectF:
    if isinstance(root, QtWidgets.QGraphicsScene):
        views = root.views()
        if views:
            v = views[0]
            return v.mapToScene(v.viewport().rect()).boundingRect()
        return root.sceneRect()
    return root.sceneBoundingRect()


def _render_graphics(root, size, scale, transparent, antialias) -> QtGui.QImage:
    scene = _scene_of(root)
    if hasattr(scene, "prepareForPaint"):
        scene.prepareForPaint()
    source = _source_rect(root)
    w, h = _output_size(source.size(), size, scale)
    bg = QtGui.QColor(0, 0, 0, 0) if transparent else _background_color(scene)
    img = _new_image(w, h, bg)
    p = QtGui.QPainter(img)
    try:
        p.setRenderHint(QtGui.QPainter.RenderHint.Antialiasing, antialias)
        # as pyqtgraph's ImageExporter does, but with the antialias choice ours
        with _export_mode(_items_under(root), {"antialias": antialias, "background": bg, "painter": p,
                                              "resolutionScale": w / max(source.width(), 1e-9)}):
            scene.render(p, QtCore.QRectF(0, 0, w, h), source,
                         QtCore.Qt.AspectRatioMode.IgnoreAspectRatio)
    finally:
        p.end()
    return img


def image_png_bytes(img: QtGui.QImage) -> bytes:
    buf = QtCore.QBuffer()
    buf.open(QtCore.QIODevice.OpenModeFlag.WriteOnly)
    if not img.save(buf, "PNG"):
        raise ExportError("Qt could not encode the picture as PNG.")
    return bytes(buf.data())


def png_bytes(target: Any, *, size: Size | None = None, scale: float = 1.0,
              transparent: bool = False, antialias: bool | None = None) -> bytes:
    """The PNG file of :func:`render_image` as bytes."""
    return image_png_bytes(render_image(target, size=size, scale=scale,
                                        transparent=transparent, antialias=antialias))


def export_png(target: Any, path: str | os.PathLike, size: Size | None = None, scale: float = 1.0,
               transparent: bool = False, antialias: bool | None = None) -> None:
    """Write a PNG of ``target`` to ``path`` (atomically)."""
    _write(path, png_bytes(target, size=size, scale=scale, transparent=transparent, antialias=antialias))


# =============================================================================== SVG
def _split_closepath(d: str) -> tuple[str, list[int]]:
    """``d`` without its ``Z`` commands, and where they stood (index among the other tokens)."""
    d = re.sub(r"([Zz])", r" \1 ", d)
    tokens, closes = [], []
    for tok in d.split():
        if tok in ("Z", "z"):
            closes.append(len(tokens))
        else:
            tokens.append(tok)
    return " ".join(tokens), closes


def _join_closepath(d: str, closes: list[int]) -> str:
    tokens = d.split()
    for i in reversed(closes):
        tokens.insert(i, "Z")
    return " ".join(tokens)


def _closepath_safe(original):
    """pyqtgraph's ``correctCoordinates`` taught to pass ``Z`` through (issue 3495)."""

    def correct(node, defs, item, options):
        saved = []
        for path in node.getElementsByTagName("path"):
            d = path.getAttribute("d")
            if "Z" in d or "z" in d:
                stripped, closes = _split_closepath(d)
                path.setAttribute("d", stripped)
                saved.append((path, closes))
        original(node, defs, item, options)
        for path, closes in saved:
            if path.getAttribute("d").strip():
                path.setAttribute("d", _join_closepath(path.getAttribute("d"), closes))

    return correct


@contextlib.contextmanager
def _patched_svg_exporter():
    import importlib

    # the module, not the class of the same name that pyqtgraph.exporters re-exports
    mod = importlib.import_module("pyqtgraph.exporters.SVGExporter")

    original = mod.correctCoordinates
    params = list(inspect.signature(original).parameters)
    if params != ["node", "defs", "item", "options"]:  # pragma: no cover - a pyqtgraph we do not know
        raise ExportError("This pyqtgraph's SVG exporter is not the one fourtle knows how to fix; "
                          "export PNG instead.")
    mod.correctCoordinates = _closepath_safe(original)
    try:
        yield mod
    finally:
        mod.correctCoordinates = original


def _svg_size(root, size: Size | None) -> tuple[float, float]:
    natural = _source_rect(root).size()
    if size is None:
        return natural.width(), natural.height()
    return float(size[0]), float(size[1])


def _vector_svg(root, width: float, height: float, transparent: bool) -> bytes:
    with _patched_svg_exporter() as mod:
        exp = mod.SVGExporter(root)
        exp.params.param("width").setValue(width, blockSignal=exp.widthChanged)
        exp.params.param("height").setValue(height, blockSignal=exp.heightChanged)
        if transparent:
            exp.params.param("background").setValue(QtGui.QColor(0, 0, 0, 0))
        data = exp.export(toBytes=True)
    # pyqtgraph writes ' viewBox ="…"', legal XML; give viewers a size as well
    text = data.decode("utf-8")
    # an empty item (a cleared highlight) becomes d="", which Qt's own SVG reader calls invalid
    text = re.sub(r'[ \t]*<path\b[^>]*\sd=""[^>]*/>\n?', "", text)
    text = text.replace(' viewBox ="', f' width="{width:g}" height="{height:g}" viewBox="', 1)
    # QSvgGenerator and pyqtgraph clip with <clipPath> only: cut the geometry itself too
    return clip_svg_to_views(text.encode("utf-8"))


def _raster_svg(target, width: float, height: float, transparent: bool, reason: str) -> bytes:
    w, h = max(1, round(width * RASTER_IN_SVG_SCALE)), max(1, round(height * RASTER_IN_SVG_SCALE))
    png = png_bytes(target, size=(w, h), transparent=transparent, antialias=False)
    b64 = base64.b64encode(png).decode("ascii")
    # here, not at the top: xml.sax.saxutils imports urllib.request, http.client, email and ssl,
    # a quarter of a second of every window start (issue 20 item 8)
    from xml.sax.saxutils import escape as _xml_escape

    desc = _xml_escape(reason)
    return (
        '<?xml version="1.0" encoding="UTF-8" standalone="no"?>\n'
        '<svg xmlns="http://www.w3.org/2000/svg" xmlns:xlink="http://www.w3.org/1999/xlink" '
        f'version="1.1" width="{width:g}" height="{height:g}" viewBox="0 0 {width:g} {height:g}">\n'
        "<title>fourtle export</title>\n"
        f"<desc>{desc}</desc>\n"
        f'<image x="0" y="0" width="{width:g}" height="{height:g}" preserveAspectRatio="none" '
        f'xlink:href="data:image/png;base64,{b64}"/>\n'
        "</svg>\n"
    ).encode("utf-8")


def svg_bytes(target: Any, *, size: Size | None = None, transparent: bool = False,
              too_complex: str = "raster", max_elements: int = MAX_SVG_ELEMENTS) -> bytes:
    """An SVG of ``target``: vector and clipped to each view for pyqtgraph plots.

    ``size`` is the SVG's width and height (default: the target's size on screen).  When the
    picture holds more than ``max_elements`` path elements, ``too_complex="raster"`` embeds it
    as a PNG image (at :data:`RASTER_IN_SVG_SCALE` times the size) and ``"refuse"`` raises
    :class:`VectorTooComplexError`.  A widget that is not a pyqtgraph view (the whole window)
    has no vector form here and is always embedded as an image.
    """
    if too_complex not in ("raster", "refuse"):
        raise ExportError(f"too_complex must be 'raster' or 'refuse', got {too_complex!r}.")
    root = _graphics_root(target)
    if root is None:
        if not isinstance(target, QtWidgets.QWidget):
            raise ExportError(f"Cannot export a {type(target).__name__}: give a widget, a plot or a scene.")
        natural = target.size()
        width, height = (natural.width(), natural.height()) if size is None else size
        if width <= 0 or height <= 0:
            raise ExportError("Cannot make an SVG of an empty widget (is it shown?).")
        return _raster_svg(target, width, height, transparent,
                           "A window with several views, embedded as an image.")
    width, height = _svg_size(root, size)
    if width <= 0 or height <= 0:
        raise ExportError("Cannot make an SVG of an empty view (is it shown?).")
    n = vector_complexity(root)
    if n > max_elements:
        reason = (f"The picture holds about {n:,} path elements, more than the {max_elements:,} "
                  f"a sensible vector file holds (about {max_elements // 4:,} triangles)")
        if too_complex == "refuse":
            raise VectorTooComplexError(reason + "; export it as PNG, or choose a lower level.")
        return _raster_svg(root, width, height, transparent, reason + ", so it is embedded as an image.")
    return _vector_svg(root, width, height, transparent)


def export_svg(target: Any, path: str | os.PathLike, *, size: Size | None = None,
               transparent: bool = False, too_complex: str = "raster",
               max_elements: int = MAX_SVG_ELEMENTS) -> None:
    """Write an SVG of ``target`` to ``path`` (atomically); see :func:`svg_bytes`."""
    _write(path, svg_bytes(target, size=size, transparent=transparent,
                           too_complex=too_complex, max_elements=max_elements))


# =============================================================================== cropping, clipping
#: blank pixels kept around the content of a cropped picture (per unit of scale)
CROP_MARGIN = 4


def _rgba_array(img: QtGui.QImage):
    import numpy as np

    img = img.convertToFormat(QtGui.QImage.Format.Format_RGBA8888)
    w, h = img.width(), img.height()
    a = np.frombuffer(img.constBits(), np.uint8, count=img.sizeInBytes())
    # a copy: the array must not outlive the converted image's memory
    return a.reshape(h, img.bytesPerLine())[:, : 4 * w].reshape(h, w, 4).copy()


def content_box(img: QtGui.QImage) -> tuple[int, int, int, int] | None:
    """``(x0, y0, x1, y1)`` (exclusive ends) of the pixels that differ from the background, taken
    as the colour of the picture's corners (transparent pictures: the non-transparent pixels);
    None for a blank picture."""
    import numpy as np

    a = _rgba_array(img)
    if a.size == 0:
        return None
    corners = np.array([a[0, 0], a[0, -1], a[-1, 0], a[-1, -1]])
    vals, counts = np.unique(corners, axis=0, return_counts=True)
    bg = vals[np.argmax(counts)]
    differs = (a[..., 3] > 0) if bg[3] == 0 else np.any(a != bg, axis=2)
    ys, xs = np.nonzero(differs)
    if ys.size == 0:
        return None
    return int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1


def _padded(box, w: int, h: int, margin: int) -> tuple[int, int, int, int]:
    x0, y0, x1, y1 = box
    return max(0, x0 - margin), max(0, y0 - margin), min(w, x1 + margin), min(h, y1 + margin)


def crop_to_content(img: QtGui.QImage, margin: int = CROP_MARGIN) -> QtGui.QImage:
    """``img`` cut to its content (see :func:`content_box`) plus ``margin`` pixels."""
    box = content_box(img)
    if box is None:
        return img
    x0, y0, x1, y1 = _padded(box, img.width(), img.height(), margin)
    return img.copy(x0, y0, x1 - x0, y1 - y0)


def crop_svg(data: bytes, box: tuple[float, float, float, float]) -> bytes:
    """The SVG ``data`` with its ``width``, ``height`` and ``viewBox`` set to ``box`` (x0, y0, x1, y1
    in the SVG's own units): the picture shows that rectangle only."""
    x0, y0, x1, y1 = box
    w, h = x1 - x0, y1 - y0
    text = data.decode("utf-8")
    head_end = text.index(">", text.index("<svg"))
    head = text[:head_end]
    head = re.sub(r'\swidth="[^"]*"', f' width="{w:g}"', head, count=1)
    head = re.sub(r'\sheight="[^"]*"', f' height="{h:g}"', head, count=1)
    head = re.sub(r'\sviewBox\s*="[^"]*"', f' viewBox="{x0:g} {y0:g} {w:g} {h:g}"', head, count=1)
    text = head + text[head_end:]
    # the background rectangle follows the picture
    text = re.sub(r'<rect width="100%" height="100%"',
                  f'<rect x="{x0:g}" y="{y0:g}" width="{w:g}" height="{h:g}"', text, count=1)
    return text.encode("utf-8")


_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def clip_segment(x0, y0, x1, y1, r):
    """Liang–Barsky: the part of segment ``(x0, y0)–(x1, y1)`` inside ``r = (l, t, r, b)``, or None."""
    left, top, right, bottom = r
    dx, dy = x1 - x0, y1 - y0
    t0, t1 = 0.0, 1.0
    for p, q in ((-dx, x0 - left), (dx, right - x0), (-dy, y0 - top), (dy, bottom - y0)):
        if p == 0:
            if q < 0:
                return None
            continue
        t = q / p
        if p < 0:
            if t > t1:
                return None
            t0 = max(t0, t)
        else:
            if t < t0:
                return None
            t1 = min(t1, t)
    return x0 + t0 * dx, y0 + t0 * dy, x0 + t1 * dx, y0 + t1 * dy


def clip_polyline(points: list[tuple[float, float]], rect) -> list[list[tuple[float, float]]]:
    """The pieces of a polyline inside ``rect = (left, top, right, bottom)``."""
    pieces: list[list[tuple[float, float]]] = []
    cur: list[tuple[float, float]] = []
    for (ax, ay), (bx, by) in zip(points, points[1:]):
        seg = clip_segment(ax, ay, bx, by, rect)
        if seg is None:
            if cur:
                pieces.append(cur)
                cur = []
            continue
        p, q = (seg[0], seg[1]), (seg[2], seg[3])
        if cur and cur[-1] == p:
            cur.append(q)
        else:
            if cur:
                pieces.append(cur)
            cur = [p, q]
        if q != (bx, by):  # left the rectangle
            pieces.append(cur)
            cur = []
    if cur:
        pieces.append(cur)
    return pieces


def clip_svg_to_views(data: bytes) -> bytes:
    """Cut the geometry of each clipped group of a pyqtgraph SVG to its view rectangle.

    pyqtgraph clips a view box with a ``<clipPath>``; viewers that do not implement it (SVG Tiny,
    Qt's own renderer, some editors) draw everything past the view, over the axes.  Here the
    polylines are cut to the rectangle exactly (Liang–Barsky), paths wholly outside are dropped
    and the points of paths that cross the border are moved onto it.  Elements carrying their
    own ``transform`` are left alone (their coordinates are not the clip rectangle's).
    """
    from xml.dom import minidom

    text = data.decode("utf-8")
    if "clip-path" not in text:
        return data
    doc = minidom.parseString(data)
    rects = {}
    for cp in doc.getElementsByTagName("clipPath"):
        nums = [float(v) for v in re.findall(_NUMBER, " ".join(p.getAttribute("d")
                                                              for p in cp.getElementsByTagName("path")))]
        if len(nums) >= 4:
            xs, ys = nums[0::2], nums[1::2]
            rects[cp.getAttribute("id")] = (min(xs), min(ys), max(xs), max(ys))
    for g in doc.getElementsByTagName("g"):
        m = re.fullmatch(r"url\(#(.+)\)", g.getAttribute("clip-path") or "")
        if not m or m.group(1) not in rects:
            continue
        r = rects[m.group(1)]
        for el in list(g.getElementsByTagName("polyline")):
            if _has_transform(el, g):
                continue
            nums = [float(v) for v in re.findall(_NUMBER, el.getAttribute("points"))]
            pts = list(zip(nums[0::2], nums[1::2]))
            pieces = clip_polyline(pts, r)
            parent = el.parentNode
            for piece in pieces:
                new = el.cloneNode(False)
                new.setAttribute("points", " ".join(f"{x:.6g},{y:.6g}" for x, y in piece))
                parent.insertBefore(new, el)
            parent.removeChild(el)
        for el in list(g.getElementsByTagName("path")):
            if _has_transform(el, g):
                continue
            d = el.getAttribute("d")
            nums = [float(v) for v in re.findall(_NUMBER, d)]
            if len(nums) < 2:
                continue
            xs, ys = nums[0::2], nums[1::2]
            if min(xs) >= r[0] and max(xs) <= r[2] and min(ys) >= r[1] and max(ys) <= r[3]:
                continue
            if max(xs) < r[0] or min(xs) > r[2] or max(ys) < r[1] or min(ys) > r[3]:
                el.parentNode.removeChild(el)
                continue
            it = iter(range(len(nums)))
            clamped = []
            for i in it:
                lo, hi = (r[0], r[2]) if i % 2 == 0 else (r[1], r[3])
                clamped.append(min(hi, max(lo, nums[i])))
            vals = iter(clamped)
            el.setAttribute("d", re.sub(_NUMBER, lambda _m: f"{next(vals):.6g}", d))
    return doc.toxml(encoding="utf-8")


def _has_transform(el, top) -> bool:
    node = el
    while node is not None and node is not top:
        if getattr(node, "hasAttribute", None) and node.hasAttribute("transform"):
            return True
        node = node.parentNode
    return False


# =============================================================================== files, clipboard
PICTURE_FORMATS = (".png", ".svg")


def picture_bytes(target: Any, fmt: str, **options) -> bytes:
    """``fmt`` is ``"png"`` or ``"svg"``; options as for :func:`png_bytes` / :func:`svg_bytes`."""
    fmt = fmt.lower().lstrip(".")
    if fmt == "png":
        return png_bytes(target, **options)
    if fmt == "svg":
        svg_opts = {k: v for k, v in options.items() if k in ("size", "transparent", "too_complex", "max_elements")}
        return svg_bytes(target, **svg_opts)
    raise ExportError(f"Cannot export a picture as '{fmt}'; use PNG or SVG.")


def export_picture(target: Any, path: str | os.PathLike, **options) -> str:
    """Write ``target`` as PNG or SVG, chosen by the extension of ``path``; return the format."""
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext not in PICTURE_FORMATS:
        raise ExportError(f"Cannot tell the picture format of {os.fspath(path)}; "
                          "the name must end in .png or .svg.")
    _write(path, picture_bytes(target, ext[1:], **options))
    return ext[1:]


def copy_to_clipboard(target: Any, *, size: Size | None = None, scale: float = 1.0,
                      transparent: bool = False, with_svg: bool = False) -> QtGui.QImage:
    """Put a picture of ``target`` on the clipboard (and an SVG beside it if ``with_svg``)."""
    img = render_image(target, size=size, scale=scale, transparent=transparent)
    clipboard = QtGui.QGuiApplication.clipboard()
    if with_svg:
        mime = QtCore.QMimeData()
        mime.setImageData(img)
        mime.setData("image/svg+xml", QtCore.QByteArray(svg_bytes(target, size=size, transparent=transparent)))
        clipboard.setMimeData(mime)
        _release_clipboard_at_exit()
    else:
        clipboard.setImage(img)
    return img


_clipboard_release_registered = False


def _release_clipboard_at_exit() -> None:
    """Empty the clipboard while Python is still alive if it holds mime data we made.

    A ``QMimeData`` created in Python is a shiboken wrapper; the offscreen platform keeps the
    clipboard in a C++ global destroyed after Python has finalized, and destroying the wrapper
    then crashes the process (SIGSEGV in ``Shiboken::Object::destroy``) after all work is done.
    """
    global _clipboard_release_registered
    if _clipboard_release_registered:
        return
    _clipboard_release_registered = True

    def release() -> None:
        if QtGui.QGuiApplication.instance() is not None:
            QtGui.QGuiApplication.clipboard().clear()

    import atexit

    atexit.register(release)


def _write(path: str | os.PathLike, data: bytes) -> None:
    from ..io.atomic import atomic_write_bytes

    try:
        atomic_write_bytes(path, data)
    except OSError as e:
        raise ExportError(f"Could not write {os.fspath(path)}: {e.strerror or e}.") from None
