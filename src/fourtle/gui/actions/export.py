"""File > Export, the views' context menus and the export shortcuts of the main window.

Every action is a dialog in front of a plain function that takes a path (:func:`export_view`,
:func:`export_table`, :func:`export_analysis`, :func:`export_mesh`, :func:`copy_view`), so tests
and scripts run the same code without dialogs.  The dialogs themselves are module functions
(:func:`ask_picture`, :func:`ask_path`) that a test can replace.

A view's picture is its plot: the same pixels as on screen for PNG, vector for SVG (see
:mod:`fourtle.gui.export`).  A size in pixels lays the view out at that size for the export
(the plot is resized, rendered, and put back), so an aspect-locked picture is never stretched.
Errors become a message box and a status message, never a traceback.
"""

from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass
from typing import Callable, Iterator

from PySide6 import QtCore, QtGui, QtWidgets

from ...core.errors import FourtleError
from .. import export as ex

#: name -> (menu title, attribute of the window holding the view); the view's ``.plot`` is drawn
VIEWS: dict[str, tuple[str, str]] = {
    "editor": ("Editor", "editor"),
    "shape": ("Shape editor", "shape_editor"),
    "mesh": ("Mesh", "mesh_view"),
    "strip": ("Strip", "strip_view"),
    "evolution": ("Evolution", "evolution_view"),
    "counts-plot": ("Counts plot", "counts_panel"),
    "sequence-chart": ("Sequence chart", "sequence_panel"),
}
#: views exported by name that have their own export buttons, not File > Export's
OTHER_VIEWS: dict[str, tuple[str, str]] = {"atlas": ("Atlas", "atlas_view")}
#: what ``export_view`` accepts: every view and the whole window
PICTURES = (*VIEWS, "window")
TABLES = {"bounds": "Bounds table", "counts": "Counts table"}
MESH_FILTER = "VTK XML (*.vtu);;Gmsh (*.msh);;Wavefront OBJ (*.obj)"
#: smallest and largest side of a picture laid out at a chosen size
MIN_SIDE, MAX_SIDE = 16, 8000
#: a decorated view smaller than this on screen is laid out at least this large for its picture
MIN_PICTURE = (640, 420)


@dataclass(frozen=True)
class PictureOptions:
    """What the picture dialog asks: where, and how big."""

    path: str
    size: tuple[int, int] | None = None  # lay the view out at this size (pixels / SVG units)
    scale: float = 1.0                   # PNG only: pixels per screen pixel
    transparent: bool = False


# ================================================================================ targets
def view_widget(window, name: str) -> QtWidgets.QWidget:
    """The whole view (plot, caption, controls) called ``name`` in ``window``."""
    if name == "window":
        return window
    try:
        return getattr(window, (VIEWS.get(name) or OTHER_VIEWS[name])[1])
    except KeyError:
        raise ex.ExportError(f"There is no view called {name!r}; choose one of {', '.join(PICTURES)}.") from None


def view_target(window, name: str) -> QtWidgets.QWidget:
    """What a picture of ``name`` shows: the view's plot, or the whole window."""
    w = view_widget(window, name)
    if name == "window":
        return w
    if callable(getattr(w, "picture_target", None)):
        w.picture_target()  # brings what it draws up to date (the atlas' overlay of the orbit)
    return w.plot


@contextlib.contextmanager
def laid_out(widget: QtWidgets.QWidget, size: tuple[int, int] | None) -> Iterator[None]:
    """Give ``widget`` the size ``size`` while the block runs, then put it back.

    A resize reaches a shown widget at once (pyqtgraph re-frames its view boxes in its resize
    handlers), and no layout runs until the event loop does, so nothing else moves meanwhile.
    """
    if size is None or (widget.width(), widget.height()) == tuple(size):
        yield
        return
    w, h = int(size[0]), int(size[1])
    if not (MIN_SIDE <= w <= MAX_SIDE and MIN_SIDE <= h <= MAX_SIDE):
        raise ex.ExportError(f"A picture of {w}x{h} is outside {MIN_SIDE}x{MIN_SIDE} … {MAX_SIDE}x{MAX_SIDE}.")
    old_geom, old_min = widget.geometry(), widget.minimumSize()
    widget.setMinimumSize(0, 0)
    widget.resize(w, h)
    _prepare(widget)
    try:
        yield
    finally:
        widget.setMinimumSize(old_min)
        widget.setGeometry(old_geom)
        _prepare(widget)


def _prepare(widget: QtWidgets.QWidget) -> None:
    """Bring the view boxes' transforms up to date now: pyqtgraph updates them lazily at the next
    paint, and the SVG exporter reads them without painting."""
    views = widget.findChildren(QtWidgets.QGraphicsView)
    if isinstance(widget, QtWidgets.QGraphicsView):
        views.append(widget)
    for v in views:
        scene = v.scene()
        if scene is not None and hasattr(scene, "prepareForPaint"):
            scene.prepareForPaint()


def _check_format(path: str) -> str:
    ext = os.path.splitext(path)[1].lower()
    if ext not in ex.PICTURE_FORMATS:
        raise ex.ExportError(f"Cannot tell the picture format of {path}; the name must end in .png or .svg.")
    return ext[1:]


# ================================================================================ the functions
def export_view(window, name: str, path: str | os.PathLike, *, size: tuple[int, int] | None = None,
                scale: float = 1.0, transparent: bool = False, crop: bool | None = None,
                decorate: bool = True) -> str:
    """Write a picture of view ``name`` (or ``"window"``) to ``path``; PNG or SVG by extension.

    A view's picture carries a title (the triangle, the view, what it shows), a key or colour bar
    beside its plot and labelled axes (:mod:`fourtle.gui.actions.export_keys`; ``decorate=False``: the
    plot alone).  ``size`` is the whole picture in pixels: the plot is laid out at what the title
    and the key leave of it (the whole window is scaled to it instead); ``scale`` multiplies a
    PNG's resolution.  The view is drawn as a picture: a view with a ``picture_mode()`` context
    manager (the editors: no handles or selection highlight; the mesh: no selection fade) is in it
    while the picture is made.  ``crop`` (default: when no ``size`` is asked for, and not for the
    whole window) cuts the plot's picture to its content.
    Returns a sentence saying what was written.
    Raises :class:`fourtle.gui.export.ExportError` with a message for the user.
    """
    path = os.fspath(path)
    fmt = _check_format(path)
    if name == "window":
        return _export_window(window, path, fmt, size, scale, transparent)
    view_widget(window, name)  # an unknown name: a sentence, before any work
    what = f"the {view_title(name).lower()} view"
    if fmt == "png":
        img, _lay = view_image(window, name, size=size, scale=scale, transparent=transparent, crop=crop,
                               decorate=decorate)
        ex._write(path, ex.image_png_bytes(img))
        return f"Wrote {what} to {path} ({img.width()}x{img.height()} pixels)."
    data, (w, h), note, _lay = view_svg(window, name, size=size, transparent=transparent, crop=crop,
                                        decorate=decorate)
    ex._write(path, data)
    return f"Wrote {what} to {path} ({w:g}x{h:g}){note}."


def _export_window(window, path: str, fmt: str, size, scale: float, transparent: bool) -> str:
    _prepare(window)
    if fmt == "png":
        img = ex.render_image(window, size=size, scale=scale, transparent=transparent)
        ex._write(path, ex.image_png_bytes(img))
        return f"Wrote the window to {path} ({img.width()}x{img.height()} pixels)."
    ex._write(path, ex.svg_bytes(window, size=size, transparent=transparent))
    w, h = size if size else (window.width(), window.height())
    return f"Wrote the window to {path} ({w}x{h}) (several views: embedded as an image)."


def view_title(name: str) -> str:
    return (VIEWS.get(name) or OTHER_VIEWS[name])[0]


@contextlib.contextmanager
def _view_as_picture(window, name: str, size, decorate: bool, crop: bool):
    """The view laid out (at what the decoration leaves of ``size``; at ``size`` when it is to be
    cropped), in picture mode, its axes labelled and in-plot keys off; yields ``(target,
    decoration or None)``."""
    from .. import export_frame as ef
    from . import export_keys as ek

    target = view_target(window, name)
    plot_size = size
    if decorate and size is not None and not crop:
        plot_size = ef.plot_size_for(ek.DESCRIBE[name](window), *size)
    elif decorate and size is None and (target.width() < MIN_PICTURE[0] or target.height() < MIN_PICTURE[1]):
        # a view squeezed into a small dock (a 1280x800 screen) is pictured at a readable size
        plot_size = (max(target.width(), MIN_PICTURE[0]), max(target.height(), MIN_PICTURE[1]))
    view = view_widget(window, name)
    # a view drawn without axes (the mesh) gets them in its decorated picture, before the key and
    # the subtitle are read: they say the stretch of the view framed in what the axes leave
    axes = getattr(view, "axes_shown", None)
    with laid_out(target, plot_size), \
            (axes() if decorate and callable(axes) else contextlib.nullcontext()), \
            (ek.decorated(window, name) if decorate else contextlib.nullcontext()) as deco, \
            picture_mode(view):
        _prepare(target)
        yield target, deco


def view_image(window, name: str, *, size=None, scale: float = 1.0, transparent: bool = False,
               crop: bool | None = None, decorate: bool = True):
    """``(image, layout)``: the PNG picture of view ``name`` (see :func:`export_view`); the layout
    (:class:`fourtle.gui.export_frame.Layout`, None undecorated) says where its parts are."""
    from .. import export_frame as ef

    crop = size is None if crop is None else crop
    with _view_as_picture(window, name, size, decorate, crop) as (target, deco):
        img = ex.render_image(target, scale=scale, transparent=transparent)
        x0 = y0 = 0
        if crop:
            box = ex.content_box(img)
            if box is not None:
                x0, y0, x1, y1 = ex._padded(box, img.width(), img.height(), max(1, round(ex.CROP_MARGIN * scale)))
                img = img.copy(x0, y0, x1 - x0, y1 - y0)
        if deco is None:
            return img, None
        lay = ef.plan(deco, img.width() / scale, img.height() / scale, None if crop else size)
        _record(lay, target, x0 / scale, y0 / scale)
        return ef.compose_image(img, lay, scale, transparent), lay


def view_svg(window, name: str, *, size=None, transparent: bool = False, crop: bool | None = None,
             decorate: bool = True):
    """``(svg bytes, (width, height), note, layout)`` of view ``name`` (see :func:`export_view`)."""
    from .. import export_frame as ef

    crop = size is None if crop is None else crop
    with _view_as_picture(window, name, size, decorate, crop) as (target, deco):
        raster = ex.vector_complexity(target) > ex.MAX_SVG_ELEMENTS
        note = ""
        if raster:
            note = " (too fine for a vector file: the picture is embedded as an image)"
        elif getattr(view_widget(window, name), "mode", None) == "image":
            note = " (faces drawn pixel by pixel: embedded as an image; outline and key stay vector)"
        data = ex.svg_bytes(target, transparent=transparent)
        w, h = target.width(), target.height()
        x0 = y0 = 0
        if crop and not raster:
            box = ex.content_box(ex.render_image(target, transparent=transparent))
            if box is not None:
                box = ex._padded(box, w, h, ex.CROP_MARGIN)
                data = ex.crop_svg(data, box)
                x0, y0, w, h = box[0], box[1], box[2] - box[0], box[3] - box[1]
        if deco is None:
            return data, (w, h), note, None
        lay = ef.plan(deco, w, h, None if crop else size)
        _record(lay, target, x0, y0)
        return ef.compose_svg(data, lay, transparent), (lay.width, lay.height), note, lay


def _record(lay, target, x0: float, y0: float) -> None:
    """Note in ``lay`` where the plot's data area is in the picture (the plot's picture starts at
    ``(x0, y0)`` of the target) and the axis labels it shows: what tests and scripts check."""
    pi = target.getPlotItem() if hasattr(target, "getPlotItem") else None
    if pi is None:
        return
    origin = pi.sceneBoundingRect().topLeft()
    r = pi.getViewBox().sceneBoundingRect().translated(-origin.x() - x0, -origin.y() - y0)
    lay.data_rect = r.translated(lay.plot.topLeft()).intersected(lay.plot)
    lay.axis_labels = [ax.labelText for ax in (pi.getAxis("bottom"), pi.getAxis("left"))
                       if ax.isVisible() and ax.label.isVisible() and ax.labelText]


def picture_mode(view) -> contextlib.AbstractContextManager:
    """The view's ``picture_mode()`` (no handles, no selection highlight) if it has one, else
    nothing.  A view that can leave its own key off the picture (the mesh) does: the exporter
    draws the key beside the plot."""
    pm = getattr(view, "picture_mode", None)
    if not callable(pm):
        return contextlib.nullcontext()
    import inspect

    return pm(key=False) if "key" in inspect.signature(pm).parameters else pm()


def copy_view(window, name: str) -> str:
    """Put a picture of view ``name`` on the clipboard: the decorated image, and its SVG."""
    if name == "window":
        ex.copy_to_clipboard(window)
        return "Copied the window to the clipboard."
    img, _lay = view_image(window, name)
    svg, *_rest = view_svg(window, name)
    mime = QtCore.QMimeData()
    mime.setImageData(img)
    mime.setData("image/svg+xml", QtCore.QByteArray(svg))
    QtGui.QGuiApplication.clipboard().setMimeData(mime)
    ex._release_clipboard_at_exit()
    return f"Copied the {view_title(name).lower()} view to the clipboard."


def export_table(window, which: str, path: str | os.PathLike) -> str:
    """Write the bounds or the counts table of the current analysis as CSV."""
    from ...io.tables import write_csv_file

    if which not in TABLES:
        raise ex.ExportError(f"There is no table called {which!r}; choose bounds or counts.")
    write_csv_file(window.doc.analysis, which, path)
    return f"Wrote the {which} table to {os.fspath(path)}."


def export_analysis(window, path: str | os.PathLike) -> str:
    """Write the whole analysis as the JSON of DESIGN.md (what ``fourtle analyze --json`` prints)."""
    from ...io.tables import write_json_file

    write_json_file(window.doc.analysis, path)
    return f"Wrote the analysis (JSON) to {os.fspath(path)}."


def export_mesh(window, path: str | os.PathLike) -> str:
    """Write the refined mesh at the document's level with meshio (format by extension)."""
    from ...core.mesh import refine
    from ...io.meshes import labels_written, mesh_format, write_mesh
    from ..views.mesh_view import MAX_DRAWN_LEVEL

    mesh_format(path)  # a bad extension fails before any work
    doc, view = window.doc, window.mesh_view
    level = doc.level
    if level > MAX_DRAWN_LEVEL:
        raise ex.ExportError(f"Level {level} has {4**level:,} triangles, more than the finest drawn level "
                             f"({MAX_DRAWN_LEVEL}); choose level {MAX_DRAWN_LEVEL} or less to write the mesh.")
    mesh = view.mesh if getattr(view, "drawn_level", None) == level and view.mesh is not None \
        else refine(doc.triangle, level, orbit=doc.analysis.orbit)
    write_mesh(mesh, path)
    return (f"Wrote the level-{level} mesh ({mesh.n_faces:,} triangles) to {os.fspath(path)}; "
            f"class labels {labels_written(path)}.")


# ================================================================================ dialogs
def ask_path(window, title: str, default_name: str, filters: str) -> str | None:
    """A save-file dialog; ``None`` when cancelled.  Replaced in tests."""
    start = os.path.join(_last_dir(window), default_name)
    path, _ = QtWidgets.QFileDialog.getSaveFileName(window, title, start, filters)
    if path:
        _remember_dir(window, path)
    return path or None


class PictureDialog(QtWidgets.QDialog):
    """File, format, size or scale, and transparency of one picture."""

    def __init__(self, window, name: str, default_path: str):
        super().__init__(window)
        self.setObjectName("pictureDialog")
        self._window, self._name = window, name
        target = view_target(window, name)
        title = "the whole window" if name == "window" else f"the {VIEWS[name][0].lower()} view"
        self.setWindowTitle(f"Export {title}")
        self.path = QtWidgets.QLineEdit(default_path)
        self.path.setObjectName("picturePath")
        browse = QtWidgets.QPushButton("Browse…")
        browse.clicked.connect(self._browse)
        self.fmt = QtWidgets.QComboBox()
        self.fmt.setObjectName("pictureFormat")
        self.fmt.addItem("PNG (pixels)", "png")
        self.fmt.addItem("SVG (vector)", "svg")
        self.fmt.setCurrentIndex(1 if default_path.lower().endswith(".svg") else 0)
        self.width_box, self.height_box = QtWidgets.QSpinBox(), QtWidgets.QSpinBox()
        for box, v in ((self.width_box, target.width()), (self.height_box, target.height())):
            box.setRange(MIN_SIDE, MAX_SIDE)
            box.setSuffix(" px")
            box.setValue(max(MIN_SIDE, v))
        self.resize_box = QtWidgets.QCheckBox("lay the view out at this size")
        self.resize_box.setToolTip("Unchecked, the picture is the view as it is on screen")
        self.resize_box.setVisible(name != "window")
        self.scale = QtWidgets.QDoubleSpinBox()
        self.scale.setObjectName("pictureScale")
        self.scale.setRange(0.25, 8.0)
        self.scale.setSingleStep(0.5)
        self.scale.setValue(2.0)
        self.scale.setSuffix(" ×")
        self.scale.setToolTip("PNG resolution: 2 × gives a sharper picture of the same layout")
        self.transparent = QtWidgets.QCheckBox("transparent background")
        self.transparent.setObjectName("pictureTransparent")
        size_row = QtWidgets.QHBoxLayout()
        size_row.addWidget(self.width_box)
        size_row.addWidget(QtWidgets.QLabel("×"))
        size_row.addWidget(self.height_box)
        size_row.addWidget(self.resize_box)
        path_row = QtWidgets.QHBoxLayout()
        path_row.addWidget(self.path, 1)
        path_row.addWidget(browse)
        form = QtWidgets.QFormLayout()
        form.addRow("File", path_row)
        form.addRow("Format", self.fmt)
        form.addRow("Size", size_row)
        form.addRow("Scale", self.scale)
        form.addRow("", self.transparent)
        buttons = QtWidgets.QDialogButtonBox(QtWidgets.QDialogButtonBox.StandardButton.Save
                                             | QtWidgets.QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        lay = QtWidgets.QVBoxLayout(self)
        lay.addLayout(form)
        lay.addWidget(buttons)
        self.fmt.currentIndexChanged.connect(self._format_changed)
        self.resize_box.toggled.connect(self._sync)
        self._sync()

    def _format_changed(self) -> None:
        fmt = self.fmt.currentData()
        stem, ext = os.path.splitext(self.path.text())
        if ext.lower() in ex.PICTURE_FORMATS:
            self.path.setText(f"{stem}.{fmt}")
        self._sync()

    def _sync(self) -> None:
        png = self.fmt.currentData() == "png"
        self.scale.setEnabled(png)
        chosen = self.resize_box.isChecked() and self._name != "window"
        self.width_box.setEnabled(chosen)
        self.height_box.setEnabled(chosen)

    def _browse(self) -> None:
        fmt = self.fmt.currentData()
        filt = "PNG images (*.png)" if fmt == "png" else "SVG images (*.svg)"
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, self.windowTitle(), self.path.text(), filt)
        if path:
            self.path.setText(path)

    def options(self) -> PictureOptions:
        path = self.path.text().strip()
        fmt = self.fmt.currentData()
        if not os.path.splitext(path)[1]:
            path += f".{fmt}"
        chosen = self.resize_box.isChecked() and self._name != "window"
        size = (self.width_box.value(), self.height_box.value()) if chosen else None
        return PictureOptions(path, size, self.scale.value() if fmt == "png" else 1.0,
                              self.transparent.isChecked())


def ask_picture(window, name: str, fmt: str = "png") -> PictureOptions | None:
    """The picture dialog; ``None`` when cancelled.  Replaced in tests."""
    stem = "fourtle" if name == "window" else f"fourtle-{name}"
    dlg = PictureDialog(window, name, os.path.join(_last_dir(window), f"{stem}.{fmt}"))
    try:
        if dlg.exec() != QtWidgets.QDialog.DialogCode.Accepted or not dlg.path.text().strip():
            return None
        opts = dlg.options()
    finally:
        dlg.deleteLater()
    _remember_dir(window, opts.path)
    return opts


def _last_dir(window) -> str:
    d = window.settings.value("Export/lastDir", "", type=str)
    return d if d and os.path.isdir(d) else os.path.expanduser("~")


def _remember_dir(window, path: str) -> None:
    window.settings.setValue("Export/lastDir", os.path.dirname(os.path.abspath(path)))


# ================================================================================ reporting
def report_error(window, title: str, text: str) -> QtWidgets.QMessageBox:
    """A message box (window-modal, not blocking the caller) and the status bar say what failed."""
    window.statusBar().showMessage(text, 10000)
    box = QtWidgets.QMessageBox(QtWidgets.QMessageBox.Icon.Warning, title, text,
                                QtWidgets.QMessageBox.StandardButton.Ok, window)
    box.setObjectName("fourtleError")
    box.setAttribute(QtCore.Qt.WidgetAttribute.WA_DeleteOnClose)
    box.open()
    return box


def run_reported(window, title: str, fn: Callable[[], str]) -> bool:
    """Run ``fn``; its sentence goes to the status bar, any failure to :func:`report_error`."""
    try:
        done = fn()
    except FourtleError as e:
        report_error(window, title, str(e))
        return False
    except OSError as e:  # pragma: no cover - every writer turns these into FourtleError
        report_error(window, title, f"{title} failed: {e.strerror or e}.")
        return False
    window.statusBar().showMessage(done, 8000)
    return True


# ================================================================================ the actions
class ExportActions(QtCore.QObject):
    """The export actions of one window (``window.export_actions``)."""

    def __init__(self, window):
        super().__init__(window)
        self.window = window
        self.picture_actions: dict[tuple[str, str], QtGui.QAction] = {}
        self.table_actions: dict[str, QtGui.QAction] = {}
        self.last_menu: QtWidgets.QMenu | None = None
        self._build()

    # ---------------------------------------------------------------- dialogs in front of functions
    def export_picture(self, name: str, fmt: str = "png") -> bool:
        opts = ask_picture(self.window, name, fmt)
        if opts is None:
            return False
        return run_reported(self.window, "Export picture", lambda: export_view(
            self.window, name, opts.path, size=opts.size, scale=opts.scale, transparent=opts.transparent))

    def copy_picture(self, name: str) -> bool:
        return run_reported(self.window, "Copy picture", lambda: copy_view(self.window, name))

    def export_table(self, which: str) -> bool:
        path = ask_path(self.window, f"Export the {which} table", f"fourtle-{which}.csv", "CSV files (*.csv)")
        return path is not None and run_reported(self.window, "Export table",
                                                 lambda: export_table(self.window, which, path))

    def export_analysis(self) -> bool:
        path = ask_path(self.window, "Export the analysis", "fourtle-analysis.json", "JSON files (*.json)")
        return path is not None and run_reported(self.window, "Export analysis",
                                                 lambda: export_analysis(self.window, path))

    def export_mesh(self) -> bool:
        path = ask_path(self.window, "Export the mesh", "fourtle-mesh.vtu", MESH_FILTER)
        return path is not None and run_reported(self.window, "Export mesh",
                                                 lambda: export_mesh(self.window, path))

    def current_view(self) -> str:
        """The view holding the keyboard focus (or under the pointer); the editor otherwise."""
        w = self.window
        for probe in (QtWidgets.QApplication.focusWidget(),
                      QtWidgets.QApplication.widgetAt(QtGui.QCursor.pos())):
            while probe is not None:
                for name in VIEWS:
                    if probe is view_widget(w, name):
                        return name
                probe = probe.parentWidget()
        return "editor"

    # ---------------------------------------------------------------- construction
    def _action(self, text: str, slot, shortcut: str | None = None, tip: str = "") -> QtGui.QAction:
        a = QtGui.QAction(text, self.window)
        if shortcut:
            a.setShortcut(QtGui.QKeySequence(shortcut))
            a.setShortcutContext(QtCore.Qt.ShortcutContext.WindowShortcut)
        a.setStatusTip(tip or text.replace("&", "").rstrip("…"))
        a.triggered.connect(lambda _checked=False: slot())
        self.window.addAction(a)  # shortcuts work whichever view has focus
        return a

    def _build(self) -> None:
        w = self.window
        for name in PICTURES:
            title = "Whole window" if name == "window" else VIEWS[name][0]
            for fmt in ("png", "svg"):
                self.picture_actions[(name, fmt)] = self._action(
                    f"{title} as {fmt.upper()}…", lambda n=name, f=fmt: self.export_picture(n, f),
                    tip=f"Export a picture of {title.lower()} as {fmt.upper()}")
        for which, title in TABLES.items():
            self.table_actions[which] = self._action(f"{title} as CSV…", lambda k=which: self.export_table(k))
        self.act_json = self._action("Analysis as JSON…", self.export_analysis,
                                     tip="The whole analysis, as fourtle analyze --json prints it")
        self.act_mesh = self._action("Mesh file (VTU, MSH, OBJ)…", self.export_mesh,
                                     tip="The refined mesh at this level with its class labels (meshio)")
        self.act_export_current = self._action("Export current view…",
                                               lambda: self.export_picture(self.current_view()),
                                               "Ctrl+Shift+E", "Export the view with the focus as a picture")
        self.act_copy_current = self._action("Copy current view", lambda: self.copy_picture(self.current_view()),
                                             "Ctrl+Shift+C", "Copy the view with the focus to the clipboard")

        menu = QtWidgets.QMenu("&Export", w)
        menu.setObjectName("exportMenu")
        menu.addAction(self.act_export_current)
        menu.addAction(self.act_copy_current)
        menu.addSeparator()
        for name in PICTURES:
            if name == "window":
                menu.addSeparator()
            for fmt in ("png", "svg"):
                menu.addAction(self.picture_actions[(name, fmt)])
        menu.addSeparator()
        for a in self.table_actions.values():
            menu.addAction(a)
        menu.addAction(self.act_json)
        menu.addAction(self.act_mesh)
        self.menu = menu
        file_menu = find_menu(w, "File")
        if file_menu is None:
            file_menu = w.menuBar().addMenu("&File")
        acts = file_menu.actions()
        # above the window's own picture action (or else the first separator, before Quit)
        picture = getattr(w, "act_picture", None)
        before = picture if picture in acts else next((a for a in acts if a.isSeparator()), None)
        file_menu.insertMenu(before, menu) if before is not None else file_menu.addMenu(menu)

        # a view behind a tab is built when first shown (MainWindow.when_built): its menu then
        when_built = getattr(w, "when_built", None) or (lambda attr, f: f(getattr(w, attr, None)))
        for name in VIEWS:
            when_built(VIEWS[name][1], lambda view, n=name: self._install_context_menu(n, view))
        when_built("bounds_panel", self._install_bounds_menu)

    def _install_bounds_menu(self, bounds) -> None:
        if bounds is not None:
            bounds.setContextMenuPolicy(QtCore.Qt.ContextMenuPolicy.CustomContextMenu)
            bounds.customContextMenuRequested.connect(
                lambda pos: self._popup(self.bounds_menu(), bounds.mapToGlobal(pos)))

    def _install_context_menu(self, name: str, view=None) -> None:
        view = view if view is not None else view_widget(self.window, name)
        for widget in (view, view.plot):
            widget.setContextMenuPolicy(QtCore.Qt.ContextMenuPolicy.CustomContextMenu)
            widget.customContextMenuRequested.connect(
                lambda pos, n=name, src=widget: self.show_context_menu(n, src.mapToGlobal(pos)))

    def context_menu(self, name: str) -> QtWidgets.QMenu:
        """The context menu of view ``name`` (built each time: it is cheap)."""
        title = VIEWS[name][0].lower()
        m = QtWidgets.QMenu(self.window)
        m.setObjectName(f"contextMenu_{name}")
        m.setAttribute(QtCore.Qt.WidgetAttribute.WA_DeleteOnClose)
        m.addAction(f"Export the {title} view as PNG…", lambda: self.export_picture(name, "png"))
        m.addAction(f"Export the {title} view as SVG…", lambda: self.export_picture(name, "svg"))
        m.addAction(f"Copy the {title} view", lambda: self.copy_picture(name))
        if name == "counts-plot":
            m.addSeparator()
            m.addAction(self.table_actions["counts"])
        if name == "mesh":
            m.addSeparator()
            m.addAction(self.act_mesh)
        return m

    def bounds_menu(self) -> QtWidgets.QMenu:
        m = QtWidgets.QMenu(self.window)
        m.setObjectName("contextMenu_bounds")
        m.setAttribute(QtCore.Qt.WidgetAttribute.WA_DeleteOnClose)
        m.addAction(self.table_actions["bounds"])
        m.addAction(self.act_json)
        return m

    def show_context_menu(self, name: str, global_pos: QtCore.QPoint) -> QtWidgets.QMenu:
        return self._popup(self.context_menu(name), global_pos)

    def _popup(self, m: QtWidgets.QMenu, global_pos: QtCore.QPoint) -> QtWidgets.QMenu:
        self.last_menu = m
        m.popup(global_pos)
        return m


def find_menu(window, title: str) -> QtWidgets.QMenu | None:
    """The menu bar's menu whose title (without '&') is ``title``."""
    for a in window.menuBar().actions():
        if a.menu() is not None and a.text().replace("&", "") == title:
            return a.menu()
    return None


def install_export(window) -> ExportActions:
    """Add File > Export, the views' context menus and the export shortcuts to ``window``."""
    actions = ExportActions(window)
    window.export_actions = actions

    def decorate(atlas) -> None:
        if atlas is None:
            return
        # the atlas' own Export button and context menu write the same decorated picture as
        # File > Export (the view alone cannot: views do not import the actions)
        for act, slot in ((atlas.act_png, lambda: actions.export_picture("atlas", "png")),
                          (atlas.act_svg, lambda: actions.export_picture("atlas", "svg")),
                          (atlas.act_copy, lambda: actions.copy_picture("atlas"))):
            act.triggered.disconnect()
            act.triggered.connect(slot)

    when_built = getattr(window, "when_built", None)  # the atlas is built when its dock is first shown
    if callable(when_built):
        when_built("atlas_view", decorate)
    else:
        decorate(getattr(window, "atlas_view", None))
    return actions
