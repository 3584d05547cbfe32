"""The main window: the editor in the middle, every other view in a dock, menus and toolbar."""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from ..core import partition as partitions
from ..core.presets import presets
from .actions.atlas import install_atlas
from .actions.mesh import install_mesh
from . import fit
from .app import STATE_VERSION
from .document import Document
from .views.editor import GRID_STEPS, TriangleEditor
from .actions.export import install_export
from .actions.help import install_help
from .items import Caption, set_text
from .views.shape_editor import ShapeEditor
from .actions.sessions import install_sessions
# the views of the docks behind tabs at start (bounds, sequence, evolution, counts, class graph,
# comparison) are imported and built when their dock is first shown or the view first asked for
# (LazyView); the mesh and the strip, in front at start, right after the window's first frame
# (AFTER_FIRST_FRAME): the window paints first (issue 20 item 8)

#: Default widths (px) below which the layout does not squeeze the two editors, and the mesh
#: dock (picture, controls and legend; its level slider needs about 80 px of it).
EDITORS_MIN_WIDTH = 480
MESH_MIN_WIDTH = 400


def _optional_view(module: str, name: str):
    """A view class of another module, or None while that module is not there (the class graph
    and the comparison views were written beside the window)."""
    import importlib

    try:
        return getattr(importlib.import_module(f"{__package__}.views.{module}"), name)
    except (ImportError, AttributeError):
        return None


def _view_title(view, default: str) -> str:
    """The dock title a view's module names (its ``TITLE``), else ``default``."""
    import sys

    return getattr(sys.modules.get(type(view).__module__), "TITLE", default) if view is not None else default


#: dock name -> (the window's attribute, module in gui.views, class, dock title or None: the module's
#: ``TITLE``, optional: the module may be missing); the views built on demand, in the dock order
LAZY_VIEWS = {
    "mesh": ("mesh_view", "mesh_view", "MeshView", "Mesh", False),
    "strip": ("strip_view", "strip_view", "StripView", "Strip (Figs. 4–5)", False),
    "bounds": ("bounds_panel", "bounds_panel", "BoundsPanel", "Bounds", False),
    "sequence": ("sequence_panel", "sequence_panel", "SequencePanel", "Sequence (Table 2)", False),
    "evolution": ("evolution_view", "evolution_view", "EvolutionView", "Evolution (Figs. 10–11)", False),
    "counts": ("counts_panel", "counts_panel", "CountsPanel", "Counts (Prop. 10, Fig. 7)", False),
    "graph": ("class_graph_view", "class_graph_view", "ClassGraphView", None, True),
    "comparison": ("comparison_view", "comparison_view", "ComparisonView", None, True),
}
#: the lazy views in front at start: built just after the window's first frame is on the screen (the
#: menus, the toolbar and the two editors with the triangle), not when their docks are first shown,
#: which is before it; anything asking for one earlier builds it then
AFTER_FIRST_FRAME = ("mesh", "strip")
#: the highest level the mesh view draws (``views.mesh_view.MAX_DRAWN_LEVEL``, checked by
#: tests/cli/test_startup_window.py): the Play action says it before that module is imported
MAX_DRAWN_LEVEL = 9
#: the titles of the optional views' docks: their modules' ``TITLE`` (not imported to read it)
_DEFAULT_TITLES = {"graph": "Class graph", "comparison": "Compare partitions"}


#: what the views of AFTER_FIRST_FRAME add to their plot's size hint: the mesh view its margins (2 a
#: side), the spacing (6) and the legend's column (170 at most) beside the plot, and the level controls
#: and the two captions below it; the strip its margins and its caption (3 lines) above the plot.
#: Only an estimate for the placeholders (placeholder_hint): the window checks it once the views are in
HINT_EXTRA = {"mesh": (180, 109), "strip": (4, 56)}


def plot_hint() -> QtCore.QSize:
    """The size hint of a pyqtgraph plot (its ``GraphicsView``'s: 640×480 within ¾ of the screen),
    from a bare ``GraphicsView``, which takes a millisecond to build where a ``PlotWidget`` takes
    tens."""
    import pyqtgraph as pg
    import shiboken6

    view = pg.GraphicsView()
    try:
        return view.sizeHint()
    finally:
        shiboken6.delete(view)


def placeholder_hint(name: str) -> QtCore.QSize:
    """The size hint of the view of dock ``name`` (one of AFTER_FIRST_FRAME), without building it."""
    plot = plot_hint()
    dw, dh = HINT_EXTRA[name]
    return QtCore.QSize(plot.width() + dw, plot.height() + dh)


class Placeholder(QtWidgets.QWidget):
    """The empty content of a dock until its view is built (LazyView).

    ``hint``: the size hint of the view it stands for (AFTER_FIRST_FRAME): the window's first
    arrangement gives the docks the sizes they keep once the views are in (before its first layout
    the window gives the mesh dock its content's size hint, and the editors share the rest), so the
    first frame is arranged as the settled window and nothing is arranged or painted a second time.
    """

    def __init__(self, hint: QtCore.QSize | None = None):
        super().__init__()
        self.hint = hint

    def sizeHint(self) -> QtCore.QSize:  # noqa: N802
        return QtCore.QSize(self.hint) if self.hint is not None else super().sizeHint()


class LazyView:
    """A window attribute (``win.counts_panel``) whose view is built on first use.

    The dock holds an empty placeholder until the view is built; the view is built when its dock
    is first shown (a tab brought in front, View > Go to, a restored layout), or when anything
    asks for the attribute (an export, a session, a test), and from then on it is an ordinary
    attribute of the window.  A view built later starts from the document's present state, as
    every view does when it is made.
    """

    def __init__(self, dock: str):
        self.dock = dock

    def __set_name__(self, owner, name):
        self.attr = name

    def __get__(self, win, owner=None):
        if win is None:
            return self
        return win.build_view(self.dock)


def partition_choices() -> list[tuple[str, str, str]]:
    """The partition selector's entries: ``(key, label, tooltip)``; ``nsection`` stands for every
    n-section (its n from the spin box beside the selector).  7T-LE only when the core has it."""
    P = partitions
    out = [(p.key, p.label, p.description) for p in (P.FOUR_T_LE, P.BISECTION, P.TRISECTION)]
    out.append(("nsection", "LE n-section", "the longest edge in n equal parts, each point joined to the "
                                            "opposite vertex (n from the box beside)"))
    try:
        seven = P.get("7t-le")
    except Exception:  # noqa: BLE001 - not in this core
        seven = None
    if seven is not None:
        out.append((seven.key, seven.label, seven.description))
    return out


def triangles_text(pieces: int, level: int) -> str:
    """``pieces^level`` triangles, in full while short, as a power beyond 10^24."""
    n = pieces ** level
    if n < 10**24:
        return f"{n:,} triangles"
    return f"{pieces}^{level} ≈ {float(n):.3e} triangles" if n < 10**300 else f"{pieces}^{level} triangles"


class MainWindow(QtWidgets.QMainWindow):
    """One window, every view live.

    Parameters
    ----------
    document : the state every view draws; a new one (the paper's T1) when omitted.
    settings : where the dock arrangement and view options are saved; the user's fourtle
        settings when omitted.  Pass ``QSettings`` on a temporary file in tests and screenshots.
    """

    _first_frame = False  # whether the window has painted its first frame (AFTER_FIRST_FRAME)
    mesh_view = LazyView("mesh")
    strip_view = LazyView("strip")
    bounds_panel = LazyView("bounds")
    sequence_panel = LazyView("sequence")
    evolution_view = LazyView("evolution")
    counts_panel = LazyView("counts")
    class_graph_view = LazyView("graph")
    comparison_view = LazyView("comparison")
    mesh_workspace = LazyView("workspace")  # install_mesh
    atlas_view = LazyView("atlas")  # install_atlas
    audit_panel = LazyView("audit")  # install_atlas

    def __init__(self, document: Document | None = None, settings: QtCore.QSettings | None = None,
                 parent: QtWidgets.QWidget | None = None, *, restore_session: bool = True):
        super().__init__(parent)
        self.doc = document if document is not None else Document(parent=self)
        self.settings = settings if settings is not None else QtCore.QSettings("fourtle", "fourtle")
        self.setWindowTitle("fourtle — 4T-LE Explorer")  # the application's display name is never set (app.py)
        self.setDockOptions(QtWidgets.QMainWindow.DockOption.AllowTabbedDocks
                            | QtWidgets.QMainWindow.DockOption.AllowNestedDocks)

        self.editor = TriangleEditor(self.doc)
        self.shape_editor = ShapeEditor(self.doc)
        # the two editors side by side: vertices, and the shape's normalized apex z
        self.editors = QtWidgets.QSplitter(QtCore.Qt.Orientation.Horizontal)
        self.editors.setObjectName("editors")
        self.editors.setChildrenCollapsible(False)
        self.editors.addWidget(self.editor)
        self.editors.addWidget(self.shape_editor)
        for w in (self.editor, self.shape_editor):
            w.setMinimumSize(60, 120)  # a small window (or a picture at a small size) still fits
        self.editors.setStretchFactor(0, 3)
        self.editors.setStretchFactor(1, 2)
        self.setCentralWidget(self.editors)
        self._built_views: dict[str, QtWidgets.QWidget | None] = {}  # dock name -> view (LazyView)
        self._when_built: dict[str, list] = {}  # dock name -> callbacks waiting for its view
        self._factories: dict[str, tuple] = {}  # dock name -> (attribute, factory) of lazy_view
        self.docks: dict[str, QtWidgets.QDockWidget] = {}
        self._build_docks()
        self._build_actions()
        self._build_menus()
        self._build_toolbar()
        self._build_status()
        # the atlas and audit docks before the default arrangement is saved (see install_atlas)
        install_atlas(self)
        install_mesh(self)  # the Mesh workspace dock, hidden until a mesh is opened
        self._build_go_to()
        self.doc.changed.connect(self._on_changed)
        self.doc.message.connect(lambda m: self.statusBar().showMessage(m, 6000))
        self.doc.previewChanged.connect(self._on_preview)
        # captions keep their heights during a drag (no window layout per frame), reflow after
        self.doc.dragStateChanged.connect(Caption.hold)
        self._clean = True  # whether the work is saved: set by install_sessions (its modifiedChanged)
        self._on_changed(self.doc.analysis)
        # the first window takes its screen's available area, at most the default size
        first = fit.first_geometry(fit.available(self))
        self.place_docks(fit.arrangement_for(first.size()))
        # after the docks are placed: before, stacked one above the other, they held the window
        # above a 1280×800 screen's height
        self.resize(first.size())
        self.move(first.topLeft())
        self._chosen_geometry: QtCore.QRect | None = self.geometry()  # fitted again once the frame is known
        self._default_state = self.saveState(STATE_VERSION)
        self.restore_settings()
        install_export(self)
        install_sessions(self, restore=restore_session)
        install_help(self)

    # ------------------------------------------------------------------ construction
    def _view_class(self, name: str):
        """The class of the lazy view of dock ``name`` (its module imported now), or None."""
        _attr, module, cls, _title, optional = LAZY_VIEWS[name]
        if optional:
            return _optional_view(module, cls)
        import importlib

        return getattr(importlib.import_module(f"{__package__}.views.{module}"), cls)

    def lazy_view(self, name: str, attr: str, factory, wrap=None) -> None:
        """Make ``factory()`` the view of dock ``name`` (the window's attribute ``attr``, a
        :class:`LazyView` of the class), built when the dock is first shown or ``attr`` asked for.
        The dock (created by the caller, in ``self.docks``) holds a placeholder until then, then
        the view (or ``wrap(view)``, e.g. a scroll area around it)."""
        self._factories[name] = (attr, factory, wrap)
        dock = self.docks.get(name)
        if dock is not None:
            self._hold_place(name, dock)

    def _hold_place(self, name: str, dock: QtWidgets.QDockWidget) -> None:
        placeholder = Placeholder(placeholder_hint(name) if name in AFTER_FIRST_FRAME else None)
        placeholder.setObjectName(f"placeholder_{name}")
        dock.setWidget(placeholder)
        dock.visibilityChanged.connect(lambda visible, n=name: self._on_dock_shown(n, visible))

    def build_view(self, name: str):
        """The view of dock ``name`` (a lazy one), built now if it is not yet."""
        built = self._built_views
        if name in built:
            return built[name]
        wrap = None
        if name in self._factories:
            attr, factory, wrap = self._factories[name]
            view = factory()
        else:
            attr = LAZY_VIEWS[name][0]
            cls = self._view_class(name)
            view = cls(self.doc) if cls is not None else None
        built[name] = view
        setattr(self, attr, view)  # an instance attribute now: LazyView is asked no more
        dock = self.docks.get(name)
        if view is not None and dock is not None:
            placeholder = dock.widget()
            widget = wrap(view) if wrap is not None else view
            dock.setWidget(widget)
            if placeholder is not None:
                if placeholder.whatsThis() and not widget.whatsThis():
                    widget.setWhatsThis(placeholder.whatsThis())  # the view's help (install_help)
                placeholder.deleteLater()
            if dock.isVisible():
                # laid out now, as if it had been there from the start (a dock behind a tab is
                # visible, off the window): Qt would show it from the event loop, and a view asked
                # for now (an export, a click) would have no size yet
                widget.show()
                if dock.visibleRegion().isEmpty():
                    # behind a tab Qt keeps a dock off the window at the size of its placeholder:
                    # lay the view out at the size of the tab in front, where it will be shown
                    front = next((o for o in self.tabifiedDockWidgets(dock) if not o.visibleRegion().isEmpty()),
                                 None)
                    dock.resize(front.size() if front is not None else dock.sizeHint())
                dock.layout().activate()
                for w in (widget, view):
                    if w.layout() is not None:
                        w.layout().activate()
        for callback in self._when_built.pop(name, ()):
            if view is not None:
                callback(view)
        return view

    def build_views(self) -> None:
        """Build every view not built yet (what lists every action of the window needs them all)."""
        for name in (*LAZY_VIEWS, *self._factories):
            self.build_view(name)

    def when_built(self, attr: str, callback) -> None:
        """Call ``callback(view)`` with the window's view ``attr`` (``"counts_panel"``) once it is
        built: now if it is (or is no lazy view), else when its dock is first shown or it is asked
        for.  What decorates a view (a context menu) waits with it, and builds nothing."""
        name = next((n for n, spec in LAZY_VIEWS.items() if spec[0] == attr), None) or next(
            (n for n, (a, *_f) in self._factories.items() if a == attr), None)
        if name is None or name in self._built_views:
            view = getattr(self, attr, None)
            if view is not None:
                callback(view)
            return
        self._when_built.setdefault(name, []).append(callback)

    def built_view(self, name: str):
        """The view of dock ``name`` if it is built (None if not): for what must not build it."""
        if name in LAZY_VIEWS or name in self._factories:
            return self._built_views.get(name)
        return getattr(self, {"mesh": "mesh_view", "strip": "strip_view"}.get(name, name), None)

    def _on_dock_shown(self, name: str, visible: bool) -> None:
        if visible and name not in self._built_views:
            if name in AFTER_FIRST_FRAME and not self._first_frame:
                return  # shown with the window: built once its first frame is painted
            self.build_view(name)

    #: emitted once the views of AFTER_FIRST_FRAME are built (after the first frame; the probe of
    #: benchmarks/bench_startup.py times the frame that shows them)
    firstFrameFilled = QtCore.Signal()

    _arrange_again = False  # set by showEvent: arranged with placeholders for AFTER_FIRST_FRAME
    _default_start = True  # no saved dock state was restored: the first arrangement starts from the default one

    def _after_first_frame(self) -> None:
        held = {name: self.docks[name].widget() for name in AFTER_FIRST_FRAME if name in self.docks}
        # a view put in a dock on the screen is painted twice: once when it is in, and again, whole,
        # once the dock and the window have laid it out (events Qt posts from setWidget): with the
        # docks' updates off until those events are done, the views are painted once
        quiet = [self.docks[n] for n in held if self.docks[n].updatesEnabled()]
        for dock in quiet:
            dock.setUpdatesEnabled(False)
        try:
            for name in AFTER_FIRST_FRAME:
                self.build_view(name)
            QtCore.QCoreApplication.sendPostedEvents()
        finally:
            for dock in quiet:
                dock.setUpdatesEnabled(True)
        ws = self.docks.get("workspace")
        if self._arrange_again and self._default_start and self._places_held(held):
            self._arrange_again = False
        if self._arrange_again and (ws is None or ws.isHidden()):
            # (placeholders whose hints were not the views', or docks restored from the settings)
            # (a Mesh workspace shown since, with a mesh named at start, has arranged the docks anew)
            # the arrangement of the first show, as it is with the views in: before its first layout
            # the window gives the mesh dock its size hint (the mesh view's) and the editors the
            # rest, and _arrange shares the editors from there (issue 20 item 8: the same pixels)
            self._arrange_again = False
            mesh = self.docks["mesh"]
            self.resizeDocks([mesh], [mesh.sizeHint().width()], QtCore.Qt.Orientation.Horizontal)
            self.layout().activate()
            self._arrange()
            self.hide_stray_tab_bars()
            # the layout this arrangement posts is done now, not after the next events (a press on
            # an editor then met the editors at their old size: tests/gui/test_large_k's drag)
            QtCore.QCoreApplication.sendPostedEvents()
        self.firstFrameFilled.emit()

    def _places_held(self, held: dict) -> bool:
        """Whether the placeholders ``held`` (dock name -> the placeholder it had) kept the places of
        the views now in: the first arrangement took the mesh view's size hint (its width is what the
        arrangement uses), and no view needs more room than its placeholder had."""
        import shiboken6

        mesh = self.built_view("mesh")
        hint = getattr(held.get("mesh"), "hint", None)
        if mesh is None or hint is None or mesh.sizeHint().width() != hint.width():
            return False
        for name, placeholder in held.items():
            view = self.built_view(name)
            if view is not None and shiboken6.isValid(placeholder):
                need, had = view.minimumSizeHint(), placeholder.size()
                if need.width() > had.width() or need.height() > had.height():
                    return False
        return True

    def first_frame_pending(self) -> bool:
        """Whether views of :data:`AFTER_FIRST_FRAME` are still to be built after the first frame."""
        return any(n not in self._built_views for n in AFTER_FIRST_FRAME)

    def _build_docks(self) -> None:
        C = QtCore.Qt
        R, B = C.DockWidgetArea.RightDockWidgetArea, C.DockWidgetArea.BottomDockWidgetArea

        def lazy(name: str):
            """(title, None) of a lazy view's dock; None when its optional module is missing."""
            _attr, module, cls, title, optional = LAZY_VIEWS[name]
            if optional:  # found, not imported (tests/gui: the titles are the modules' TITLE)
                import importlib.util

                if importlib.util.find_spec(f"{__package__}.views.{module}") is None:
                    return None
                title = _DEFAULT_TITLES[name]
            return title, None

        specs = (
            ("mesh", lazy("mesh"), R),
            ("bounds", lazy("bounds"), R),
            ("sequence", lazy("sequence"), R),
            ("strip", lazy("strip"), B),
            ("evolution", lazy("evolution"), B),
            ("counts", lazy("counts"), B),
            # the comparison starts in the right area too: in the bottom one its minimum width
            # squeezed the docks tabbed there (their size behind the tabs is from this first layout)
            ("graph", lazy("graph"), R),
            ("comparison", lazy("comparison"), R),
        )
        for name, spec, area in specs:
            if spec is None:
                self._built_views[name] = None  # an optional view that is not there
                continue
            title, widget = spec
            d = QtWidgets.QDockWidget(title, self)
            d.setObjectName(f"dock_{name}")  # saveState() keys docks by object name
            if widget is None:  # a LazyView: a placeholder until the dock is first shown
                self._hold_place(name, d)
            else:
                d.setWidget(widget)
            self.addDockWidget(area, d)
            self.docks[name] = d
        self._placed = False

    @property
    def arrangement(self) -> str | None:
        """``"wide"`` or ``"compact"`` (see :meth:`place_docks`); read from the layout itself, so a
        state restored from the settings or a session says which it is."""
        if not self._placed:
            return None
        right = QtCore.Qt.DockWidgetArea.RightDockWidgetArea
        return "compact" if self.corner(QtCore.Qt.Corner.BottomRightCorner) == right else "wide"

    def place_docks(self, kind: str) -> None:
        """Put every dock where the arrangement ``kind`` (:func:`fit.arrangement_for`) wants it.

        ``wide``: the mesh (tabbed with the class graph) and the bounds (tabbed with the sequence
        and the audit) beside the editors, the strip, the evolution (tabbed with the atlas) and the
        counts (tabbed with the comparison) below.
        ``compact``: one full-height column of tabs beside the editors (mesh, bounds, sequence,
        atlas, audit) and one row of tabs under them (strip, evolution, counts), so each view in
        front has the room of a 1280×800 screen's half.  A hidden Mesh workspace stays out of
        the groups (a hidden dock in a tab group still holds the group's minimum size).
        """
        if kind == self.arrangement:
            return
        C = QtCore.Qt
        R, B = C.DockWidgetArea.RightDockWidgetArea, C.DockWidgetArea.BottomDockWidgetArea
        H = C.Orientation.Horizontal
        d = self.docks
        wide = kind == "wide"
        # out of every group first: tabifying a dock that is in another group does not always move it
        shown = {name: not dock.isHidden() for name, dock in d.items()}
        for dock in d.values():
            self.removeDockWidget(dock)
        self.setCorner(C.Corner.BottomLeftCorner, B)
        self.setCorner(C.Corner.BottomRightCorner, B if wide else R)

        def tabs(first: str, *others: str) -> None:
            for name in others:
                if name in d:
                    self.tabifyDockWidget(d[first], d[name])

        self.addDockWidget(R, d["mesh"])
        self.addDockWidget(B, d["strip"])
        if wide:
            self.addDockWidget(R, d["bounds"])
            self.splitDockWidget(d["mesh"], d["bounds"], H)
            tabs("mesh", "graph")
            tabs("bounds", "sequence", "audit")
            self.addDockWidget(B, d["evolution"])
            self.splitDockWidget(d["strip"], d["evolution"], H)
            self.addDockWidget(B, d["counts"])
            self.splitDockWidget(d["evolution"], d["counts"], H)
            tabs("evolution", "atlas")
            tabs("counts", "comparison")
        else:
            tabs("mesh", "graph", "bounds", "sequence", "atlas", "audit", "comparison")
            tabs("strip", "evolution", "counts")
        ws = d.get("workspace")
        if ws is not None:
            if shown["workspace"]:
                tabs("mesh", "workspace")
            else:
                self.addDockWidget(R, ws)
        for name, dock in d.items():
            dock.setVisible(shown[name])
        for name in ("mesh", "bounds", "evolution", "counts") if wide else ("mesh", "strip"):
            d[name].raise_()  # the tabs in front; the others are a click away
        self._placed = True

    def _arrange(self) -> None:
        """Default sizes for this window size and arrangement.

        ``wide``: the editors top left, the mesh and the bounds beside them, the strip, the
        evolution and the counts below; the editors get at least :data:`EDITORS_MIN_WIDTH`, the
        mesh at least :data:`MESH_MIN_WIDTH` (its level slider and controls under the picture),
        the bounds the rest.  ``compact``: the editors half the width (at least two usable
        editors), the column of tabs the other half, the row of tabs under the editors a little
        less than half the height.
        """
        w, h = self.width(), self.height()
        if self.arrangement == "compact":
            editors = max(2 * fit.MIN_EDITOR_WIDTH + 40, int(w * 0.5))
            self.resizeDocks([self.docks["mesh"]], [max(w - editors, 200)], QtCore.Qt.Orientation.Horizontal)
            self.resizeDocks([self.docks["strip"]], [int(h * 0.46)], QtCore.Qt.Orientation.Vertical)
            share = 0.52
        else:
            mesh = max(MESH_MIN_WIDTH, int(w * 0.27))
            editors = max(EDITORS_MIN_WIDTH, int(w * 0.38))
            bounds = max(w - editors - mesh, 320)
            self.resizeDocks([self.docks["mesh"], self.docks["bounds"]], [mesh, bounds],
                             QtCore.Qt.Orientation.Horizontal)
            self.resizeDocks([self.docks["strip"], self.docks["evolution"], self.docks["counts"]],
                             [int(w * 0.30), int(w * 0.32), int(w * 0.38)], QtCore.Qt.Orientation.Horizontal)
            # the top row (editors, mesh, bounds) takes a little more than half the height
            self.resizeDocks([self.docks["strip"]], [int(h * 0.42)], QtCore.Qt.Orientation.Vertical)
            share = 0.56
        self.share_editors(share)

    def share_editors(self, share: float = 0.54) -> None:
        """Split the editors' width: ``share`` to the vertex editor, but each keeps
        :data:`fit.MIN_EDITOR_WIDTH` when the two have room for it."""
        total = sum(self.editors.sizes())
        if total <= 0:
            return
        first = int(total * share)
        if total >= 2 * fit.MIN_EDITOR_WIDTH:
            first = min(max(first, fit.MIN_EDITOR_WIDTH), total - fit.MIN_EDITOR_WIDTH)
        self.editors.setSizes([first, total - first])

    def _action(self, text: str, slot, shortcut=None, tip: str = "", checkable: bool = False) -> QtGui.QAction:
        a = QtGui.QAction(text, self)
        if shortcut is not None:
            if isinstance(shortcut, (list, tuple)):
                a.setShortcuts([QtGui.QKeySequence(s) for s in shortcut])
            else:
                a.setShortcut(QtGui.QKeySequence(shortcut))
        a.setCheckable(checkable)
        keys = a.shortcut().toString(QtGui.QKeySequence.SequenceFormat.NativeText)
        a.setToolTip(f"{tip or text.replace('&', '').rstrip('…')}" + (f" ({keys})" if keys else ""))
        a.setStatusTip(tip or text.replace("&", ""))
        (a.toggled if checkable else a.triggered).connect(slot)
        self.addAction(a)  # shortcuts work whichever view has focus
        return a

    def _build_actions(self) -> None:
        S = QtGui.QKeySequence.StandardKey
        st = self.doc.undo_stack
        self.act_undo = st.createUndoAction(self, "&Undo")
        self.act_undo.setShortcut(QtGui.QKeySequence("Ctrl+Z"))
        self.act_redo = st.createRedoAction(self, "&Redo")
        self.act_redo.setShortcuts([QtGui.QKeySequence("Ctrl+Shift+Z"), QtGui.QKeySequence("Ctrl+Y")])
        for a, tip in ((self.act_undo, "Undo the last edit (Ctrl+Z)"),
                       (self.act_redo, "Redo (Ctrl+Shift+Z)")):
            a.setToolTip(tip)
            self.addAction(a)
        self.act_exact = self._action("&Enter triangle exactly…", self.enter_exactly, "Ctrl+E",
                                      "Type the vertices or the angles exactly")
        self.act_snap = self._action("&Snap to grid", self.editor.set_snap, "Ctrl+G",
                                     "Snap dragged and nudged vertices to the grid", checkable=True)
        self.grid_group = QtGui.QActionGroup(self)
        self.grid_actions = []
        for step in GRID_STEPS:
            a = QtGui.QAction(f"Grid 1/{round(1 / step)}", self, checkable=True)
            a.setData(step)
            a.triggered.connect(lambda _c=False, s=step: self.editor.set_snap(self.editor.snap, s))
            self.grid_group.addAction(a)
            self.grid_actions.append(a)
        self.act_prev = self._action("&Previous level", lambda: self.doc.set_level(self.doc.level - 1),
                                     "PgDown", "One refinement level coarser")
        self.act_next = self._action("&Next level", lambda: self.doc.set_level(self.doc.level + 1),
                                     "PgUp", "One refinement level finer")
        self.act_play = self._action("&Play levels", lambda on: self.mesh_view.set_playing(on), "Ctrl+P",
                                     f"Animate the levels 0 … {MAX_DRAWN_LEVEL}", checkable=True)
        self.when_built("mesh_view", lambda v: v.play.toggled.connect(self.act_play.setChecked))
        self.act_clear = self._action("&Clear selection", lambda: self.doc.select(-1), "Esc",
                                      "Highlight no class")
        self.act_reset = self._action("&Reset layout", self.reset_layout, None, "Put every view back in place")
        self.act_picture = self._action("Save window &picture…", self.save_picture, S.Save,
                                        "Save a PNG of the whole window")
        self.act_quit = self._action("&Quit", self.close, S.Quit)
        self.act_about = self._action("&About fourtle", self._about)
        self.preset_actions = []
        for i, (name, p) in enumerate(presets().items()):
            a = self._action(f"{name} — {p.title}", lambda _c=False, n=name: self.doc.load_preset(n),
                             f"Ctrl+{i + 1}" if i < 9 else None, f"Load preset {name}: {p.title}")
            a.setData(name)
            self.preset_actions.append(a)
        self.editor.snapChanged.connect(self._sync_snap)

    #: the docks View > Go to brings in front, in the order of their shortcuts Alt+1 … Alt+9
    GO_TO = ("mesh", "bounds", "sequence", "atlas", "audit", "workspace", "strip", "evolution", "counts")
    #: docks of View > Go to beyond Alt+9, with their own keys (Alt+letters no menu uses)
    GO_TO_MORE = (("graph", "Alt+G"), ("comparison", "Alt+C"))

    def _build_go_to(self) -> None:
        """View > Go to: one entry per view (Alt+1 … Alt+9, Alt+0 the editors) that shows it and
        brings it in front of its tabs -- the keyboard's way between the tabs of a small screen."""
        menu = QtWidgets.QMenu("&Go to", self)
        menu.setObjectName("goToMenu")
        self.go_to_actions: dict[str, QtGui.QAction] = {}
        a = self._action("Triangle &editors", lambda: self.editor.plot.setFocus(), "Alt+0",
                         "Put the keyboard focus in the triangle editor")
        menu.addAction(a)
        self.go_to_actions["editors"] = a
        for i, name in enumerate(n for n in self.GO_TO if n in self.docks):
            title = self.docks[name].windowTitle()
            a = self._action(title, lambda _c=False, n=name: self.go_to(n), f"Alt+{i + 1}",
                             f"Show {title} in front of its tabs")
            menu.addAction(a)
            self.go_to_actions[name] = a
        for name, key in self.GO_TO_MORE:
            if name not in self.docks:
                continue
            title = self.docks[name].windowTitle()
            a = self._action(title, lambda _c=False, n=name: self.go_to(n), key, f"Show {title} in front of its tabs")
            menu.addAction(a)
            self.go_to_actions[name] = a
        view = next((a.menu() for a in self.menuBar().actions() if a.text().replace("&", "") == "View"), None)
        if view is not None:
            acts = view.actions()
            anchor = acts[3] if len(acts) > 3 else None  # after the levels' entries
            view.insertMenu(anchor, menu) if anchor is not None else view.addMenu(menu)

    def go_to(self, name: str) -> None:
        """Show the dock ``name``, bring it in front of its tab group and give it the focus."""
        d = self.docks[name]
        d.show()
        d.raise_()
        d.widget().setFocus(QtCore.Qt.FocusReason.ShortcutFocusReason)

    def _build_menus(self) -> None:
        mb = self.menuBar()
        m = mb.addMenu("&File")
        m.addAction(self.act_picture)
        m.addSeparator()
        m.addAction(self.act_quit)
        m = mb.addMenu("&Edit")
        m.addAction(self.act_undo)
        m.addAction(self.act_redo)
        m.addSeparator()
        m.addAction(self.act_exact)
        m.addAction(self.act_snap)
        g = m.addMenu("Grid step")
        for a in self.grid_actions:
            g.addAction(a)
        m.addSeparator()
        m.addAction(self.act_clear)
        m = mb.addMenu("&Presets")
        for a in self.preset_actions:
            m.addAction(a)
        m = mb.addMenu("&View")
        m.addAction(self.act_next)
        m.addAction(self.act_prev)
        m.addAction(self.act_play)
        m.addSeparator()
        for d in self.docks.values():
            m.addAction(d.toggleViewAction())
        m.addSeparator()
        m.addAction(self.act_reset)
        m = mb.addMenu("&Help")
        m.addAction(self.act_about)

    def _build_toolbar(self) -> None:
        tb = self.addToolBar("Main")
        tb.setObjectName("toolbar_main")
        tb.setToolButtonStyle(QtCore.Qt.ToolButtonStyle.ToolButtonTextOnly)
        tb.addAction(self.act_undo)
        tb.addAction(self.act_redo)
        tb.addSeparator()
        self.preset_box = QtWidgets.QComboBox()
        self.preset_box.setObjectName("presetBox")
        self.preset_box.setToolTip("Load a preset triangle (Presets menu, Ctrl+1 …)")
        self.preset_box.addItem("Preset…", None)
        for name, p in presets().items():
            self.preset_box.addItem(name, name)
            self.preset_box.setItemData(self.preset_box.count() - 1, p.title, QtCore.Qt.ItemDataRole.ToolTipRole)
        self.preset_box.activated.connect(self._preset_chosen)
        tb.addWidget(self.preset_box)
        tb.addAction(self.act_exact)
        tb.addAction(self.act_snap)
        tb.addSeparator()
        tb.addAction(self.act_prev)
        tb.addAction(self.act_next)
        tb.addAction(self.act_play)
        tb.addSeparator()
        tb.addAction(self.act_clear)
        tb.addSeparator()
        self._build_partition_box(tb)
        self.toolbar = tb

    def _build_partition_box(self, tb: QtWidgets.QToolBar) -> None:
        """The partition selector (Ctrl+Shift+P; Alt+Shift+1 … picks an entry) and n's spin box."""
        label = QtWidgets.QLabel(" Partition: ")
        box = self.partition_box = QtWidgets.QComboBox()
        box.setObjectName("partitionBox")
        label.setBuddy(box)
        self.partition_actions: list[QtGui.QAction] = []
        for i, (key, text, tip) in enumerate(partition_choices()):
            box.addItem(text, key)
            box.setItemData(i, tip, QtCore.Qt.ItemDataRole.ToolTipRole)
            a = self._action(f"Partition: {text}", lambda _c=False, k=key: self.choose_partition(k),
                             f"Alt+Shift+{i + 1}", f"Show every view under the {text} partition")
            self.partition_actions.append(a)
        box.setToolTip("The longest-edge partition every view shows: 4T-LE (the paper's), LE bisection, "
                       "LE trisection, LE n-section or 7T-LE (Ctrl+Shift+P; Alt+Shift+1 … picks one)")
        spin = self.partition_n = QtWidgets.QSpinBox()
        spin.setObjectName("partitionN")
        spin.setRange(4, partitions.MAX_NSECTION)
        spin.setValue(4)
        spin.setPrefix("n = ")
        spin.setToolTip(f"n of the LE n-section: the longest edge in n equal parts (4 … {partitions.MAX_NSECTION})")
        spin.setKeyboardTracking(False)  # typing 12 is not n = 1, then 12
        box.activated.connect(lambda _i: self.choose_partition(box.currentData()))
        spin.valueChanged.connect(lambda _n: self.choose_partition("nsection")
                                  if box.currentData() == "nsection" else None)
        tb.addWidget(label)
        tb.addWidget(box)
        self.partition_n_action = tb.addWidget(spin)
        self.act_partition = self._action("Choose &partition…", self.focus_partition, "Ctrl+Shift+P",
                                          "Choose the longest-edge partition every view shows")
        self.doc.partitionChanged.connect(self._sync_partition)
        self._sync_partition(self.doc.partition)

    def choose_partition(self, key: str) -> bool:
        """Show every view under the partition ``key`` (``nsection``: n from the spin box)."""
        if key == "nsection":
            key = f"nsection:{self.partition_n.value()}"
        ok = self.doc.set_partition(key)
        self._sync_partition(self.doc.partition)  # a refused partition puts the selector back
        return ok

    def focus_partition(self) -> None:
        self.partition_box.setFocus(QtCore.Qt.FocusReason.ShortcutFocusReason)
        self.partition_box.showPopup()

    def _sync_partition(self, p) -> None:
        box, spin = self.partition_box, self.partition_n
        key = "nsection" if p.key.startswith("nsection:") else p.key
        i = box.findData(key)
        box.blockSignals(True)
        spin.blockSignals(True)
        box.setCurrentIndex(max(i, 0))
        if key == "nsection":
            spin.setValue(p.n)
        spin.blockSignals(False)
        box.blockSignals(False)
        self.partition_n_action.setVisible(key == "nsection")

    def _build_status(self) -> None:
        self.status_label = QtWidgets.QLabel()
        self.status_label.setObjectName("statusSummary")
        # fixed in both directions: Qt re-runs the layouts up to the main window's on every
        # setText of a label unless its size is fixed, once per frame of a drag
        sample = "custom triangle: γ = 179.999°, β = 179.999°, α = 179.999°  ·  K = 99999  ·  level 40: 1,208,925,819,614,629,174,706,176 triangles"
        self.status_label.setFixedSize(self.status_label.fontMetrics().horizontalAdvance(sample) + 8,
                                       self.status_label.sizeHint().height())
        self.status_label.setAlignment(QtCore.Qt.AlignmentFlag.AlignRight | QtCore.Qt.AlignmentFlag.AlignVCenter)
        self.status_label.setAutoFillBackground(True)
        # the partition's cap, when its class search stopped at one (PartitionAnalysis.cap_text)
        self.cap_label = QtWidgets.QLabel()
        self.cap_label.setObjectName("statusCap")
        self.cap_label.setFixedSize(self.cap_label.fontMetrics().horizontalAdvance(
            "LE 64-section stopped at the cap of 100,000 classes; levels 0 … 241 are exact") + 8,
                                    self.cap_label.sizeHint().height())
        self.cap_label.setStyleSheet("#statusCap { color: #8a4b00; }")
        self.cap_label.hide()
        # the worker's class search: its progress and Cancel
        self.analysis_progress = QtWidgets.QProgressBar()
        self.analysis_progress.setObjectName("analysisProgress")
        self.analysis_progress.setFixedWidth(160)
        self.analysis_progress.setTextVisible(True)
        self.analysis_cancel = QtWidgets.QPushButton("Cancel")
        self.analysis_cancel.setObjectName("analysisCancel")
        self.analysis_cancel.setToolTip("Stop searching for more classes; the classes found first stay shown")
        self.analysis_cancel.clicked.connect(self.doc.cancel_analysis)
        self.analysis_progress.hide()
        self.analysis_cancel.hide()
        sb = self.statusBar()
        sb.addPermanentWidget(self.analysis_progress)
        sb.addPermanentWidget(self.analysis_cancel)
        sb.addPermanentWidget(self.cap_label)
        sb.addPermanentWidget(self.status_label)
        self.doc.analysisRunning.connect(self._on_analysis_running)
        self.doc.analysisProgress.connect(self._on_analysis_progress)

    # ------------------------------------------------------------------ reactions
    def _on_changed(self, a) -> None:
        t = a.triangle
        g, b, al = t.angles_deg
        name = t.name or "custom triangle"
        p = a.partition
        K = f"K = {a.K}" if getattr(a, "finite", True) else f"K > {a.K}"
        set_text(self.status_label, f"{name}: γ = {g:.3f}°, β = {b:.3f}°, α = {al:.3f}°  ·  {K}"
                                  f"  ·  level {a.level}: {triangles_text(p.pieces, a.level)}")
        cap = getattr(a, "cap_text", None)
        if cap:
            self.cap_label.setToolTip(f"{p.label}: {cap}")
            if a.cap is not None:  # the same sentence, short enough for the status bar
                cap = (f"{p.label} stopped at the cap of {a.cap:,} classes; levels 0 … "
                       f"{a.exact_level} are exact")
            set_text(self.cap_label, self.cap_label.fontMetrics().elidedText(
                cap, QtCore.Qt.TextElideMode.ElideRight, self.cap_label.width() - 8))
        if bool(cap) != self.cap_label.isVisible():
            self.cap_label.setVisible(bool(cap))
        dirty = "" if self._clean else " *"
        under = "" if p.is_4tle else f" — {p.label}"
        self.setWindowTitle(f"fourtle — 4T-LE Explorer — {name}{under}{dirty}")

    def _on_analysis_running(self, running: bool) -> None:
        self.analysis_progress.setVisible(running)
        self.analysis_cancel.setVisible(running)
        if running:
            self.analysis_progress.setRange(0, 100)
            self.analysis_progress.setValue(0)

    def _on_analysis_progress(self, found: int, cap: int) -> None:
        self.analysis_progress.setValue(int(100 * found / max(cap, 1)))
        self.analysis_progress.setFormat(f"{found:,} of {cap:,} classes".replace(",", " "))

    def _on_clean_changed(self, clean: bool) -> None:
        self._clean = clean
        self._on_changed(self.doc.analysis)

    def _on_preview(self, p) -> None:
        if p is not None and p.error:
            self.statusBar().showMessage(p.error, 3000)

    def _preset_chosen(self, i: int) -> None:
        name = self.preset_box.itemData(i)
        if name:
            self.doc.load_preset(name)
        self.preset_box.setCurrentIndex(0)

    def _sync_snap(self, on: bool) -> None:
        self.act_snap.blockSignals(True)
        self.act_snap.setChecked(on)
        self.act_snap.blockSignals(False)
        for a in self.grid_actions:
            a.setChecked(a.data() == self.editor.grid_step)

    def _about(self, _checked: bool = False) -> None:
        from .dialogs import AboutDialog  # imported when first opened (issue 20 item 8)

        AboutDialog(self).exec()

    def enter_exactly(self) -> None:
        from .dialogs import ExactEntryDialog  # imported when first opened (issue 20 item 8)

        dlg = ExactEntryDialog(self.doc.triangle, self, level=self.doc.level)
        if dlg.exec() == QtWidgets.QDialog.DialogCode.Accepted and dlg.triangle() is not None:
            self.doc.set_triangle(dlg.triangle(), "Enter triangle")

    def save_picture(self) -> None:
        path, _ = QtWidgets.QFileDialog.getSaveFileName(self, "Save window picture", "fourtle.png",
                                                        "PNG images (*.png)")
        if path:
            self.grab().save(path, "PNG")

    def reset_layout(self) -> None:
        """Every view back in place, in the arrangement for the window's present size."""
        self.restoreState(self._default_state, STATE_VERSION)
        ws = getattr(self, "mesh_workspace", None)
        for name, d in self.docks.items():
            # the Mesh workspace only with a mesh in it (it is shown when one opens)
            d.setVisible(name != "workspace" or (ws is not None and ws.mesh is not None))
        self.place_docks(fit.arrangement_for(self.size()))
        self._arrange()

    # ------------------------------------------------------------------ settings
    def restore_settings(self) -> None:
        """Geometry, docks and view options, one QSettings group per component."""
        s = self.settings
        s.beginGroup("MainWindow")
        geom = s.value("geometry", None)
        state = s.value("state", None)
        saved_size = s.value("stateSize", None)  # the window's size when its docks were saved
        s.endGroup()
        s.beginGroup("Editor")
        snap = s.value("snap", False, type=bool)
        step = s.value("gridStep", GRID_STEPS[1], type=float)
        s.endGroup()
        s.beginGroup("MeshView")
        self._play_interval = s.value("playIntervalMs", 700, type=int)
        s.endGroup()
        self.when_built("mesh_view", lambda v: v.play_timer.setInterval(self._play_interval))
        self.editor.set_snap(snap, step if step in GRID_STEPS else GRID_STEPS[1])
        self._sync_snap(snap)
        restored = False
        if isinstance(geom, QtCore.QByteArray) and not geom.isEmpty():
            self.restoreGeometry(geom)
            fit.fit_window(self)  # saved on a larger screen: this one's area
            self._chosen_geometry = self.geometry()
        if isinstance(state, QtCore.QByteArray) and not state.isEmpty():
            restored = self.restoreState(state, STATE_VERSION)
            # the docks' sizes before the first arrangement are the saved ones, not the placeholders'
            # size hints: arranged again once the views are in, as always (_after_first_frame)
            self._default_start = not restored
        kind = fit.arrangement_for(self.size())
        if self.arrangement != kind:
            # docks saved side by side on a larger screen would not fit this one
            restored = False
            self.place_docks(kind)
        # docks only take sizes once laid out: arrange at the first show; the sizes of docks
        # saved in a larger window are arranged anew (the editors would absorb all the shrinking)
        self._needs_arrange = not restored or saved_size != self.size()

    def save_settings(self) -> None:
        s = self.settings
        s.beginGroup("MainWindow")
        s.setValue("geometry", self.saveGeometry())
        s.setValue("state", self.saveState(STATE_VERSION))
        s.setValue("stateSize", self.size())
        s.endGroup()
        s.beginGroup("Editor")
        s.setValue("snap", self.editor.snap)
        s.setValue("gridStep", self.editor.grid_step)
        s.endGroup()
        s.beginGroup("MeshView")
        mesh_view = self.built_view("mesh")
        s.setValue("playIntervalMs", mesh_view.play_timer.interval() if mesh_view is not None else self._play_interval)
        s.endGroup()
        s.sync()

    def showEvent(self, ev: QtGui.QShowEvent) -> None:  # noqa: N802
        super().showEvent(ev)
        if self._needs_arrange:
            self._needs_arrange = False
            # resized after it was built (a test, a picture): the arrangement of the size shown
            self.place_docks(fit.arrangement_for(self.size()))
            self._arrange()
            # the docks took sizes from their contents' size hints, placeholders for the views built
            # after the first frame that say those views' hints (Placeholder): arranged again once
            # the views are in only if a view's hint is not its placeholder's, or the docks started
            # from a saved state (_after_first_frame)
            self._arrange_again = self.first_frame_pending()
        if self._chosen_geometry is not None:
            if self._chosen_geometry.size() == self.size():
                # the window manager's frame is known once the window is mapped (some send it a
                # little later): the frame fits too
                for ms in (0, 400):
                    QtCore.QTimer.singleShot(ms, self, lambda: fit.fit_window(self))
            self._chosen_geometry = None  # sized by the caller (a test, a picture): left alone
        self.hide_stray_tab_bars()

    def event(self, ev: QtCore.QEvent) -> bool:
        if not self._first_frame and ev.type() == QtCore.QEvent.Type.Paint:
            # the window's first frame: it is painted in this pass of the event loop and then put
            # on the screen; a zero timer runs once that is done
            self._first_frame = True
            QtCore.QTimer.singleShot(0, self, self._after_first_frame)
        done = super().event(ev)
        if ev.type() == QtCore.QEvent.Type.LayoutRequest:
            self.hide_stray_tab_bars()
        return done

    def hide_stray_tab_bars(self) -> list[QtWidgets.QTabBar]:
        """Hide the dock tab bars Qt left over; returns those hidden.

        Qt 6 leaves a tab bar behind, shown and never moved again, when a second group of
        tabbed docks is formed or a state restored (two bars for one group, one of them floating
        over another dock).  The bar of a group sits in a strip of its own beside the group's
        dock, so a bar overlapping a shown dock or the editors belongs to no group.
        """
        hidden = []
        docks = [d.geometry() for d in self.docks.values() if d.isVisible() and not d.isFloating()]
        central = self.centralWidget()
        if central is not None:
            docks.append(central.geometry())
        # nor does a bar over the menu bar or a toolbar: one was left at the window's top left
        # corner, over File and Edit, after the scikit-fem comparison opened beside a refined mesh
        docks.extend(w.geometry() for w in (self.menuWidget(), *self.findChildren(QtWidgets.QToolBar))
                     if w is not None and w.isVisible())
        for bar in self.findChildren(QtWidgets.QTabBar, options=QtCore.Qt.FindChildOption.FindDirectChildrenOnly):
            # a bar Qt keeps off the window (with the tabs behind others) floats over nothing;
            # hiding it made Qt show it again at once, a relayout on every pass of the event loop
            # a bar without tabs is one Qt keeps for later after the docks were re-placed
            # (place_docks): it belongs to no group wherever it is
            if bar.isVisible() and (bar.count() == 0 or self.rect().intersects(bar.geometry())
                                    and any(bar.geometry().intersects(r) for r in docks)):
                bar.hide()
                hidden.append(bar)
            elif bar.elideMode() != QtCore.Qt.TextElideMode.ElideNone:
                # whole titles ("Me…", "Bo…" told a newcomer nothing at 1280×800), scrolled with
                # arrows where a group has more tabs than room
                bar.setElideMode(QtCore.Qt.TextElideMode.ElideNone)
                bar.setUsesScrollButtons(True)
        return hidden

    def closeEvent(self, ev: QtGui.QCloseEvent) -> None:  # noqa: N802
        sessions = getattr(self, "session_actions", None)
        if sessions is not None and not sessions.confirm_close():  # Save / Discard / Cancel
            ev.ignore()
            return
        mesh_view = self.built_view("mesh")
        if mesh_view is not None:
            mesh_view.set_playing(False)
        self.save_settings()
        super().closeEvent(ev)
