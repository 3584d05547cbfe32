"""File > Open mesh…, a mesh file dropped on the window, Help > Open sample mesh, and the Mesh
workspace dock they show (tabbed with the mesh view, hidden until a mesh is opened).

A mesh that cannot be read or analysed is reported in a message box with the reader's sentence
(:class:`~fourtle.core.errors.MeshError`); the window keeps everything it showed.  The dialog and
the message box are module functions (:func:`ask_mesh_path`, :func:`show_error`) tests replace.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

from PySide6 import QtCore, QtGui, QtWidgets

from .export import find_menu

if TYPE_CHECKING:  # imported when the workspace is built, not with the window (issue 20 item 8)
    from ..views.mesh_workspace import MeshWorkspace

#: file name endings of the formats meshio reads that can hold triangles
MESH_SUFFIXES = (".msh", ".vtu", ".vtk", ".obj", ".off", ".ply", ".stl", ".mesh", ".xdmf", ".xmf", ".med",
                 ".inp", ".dat", ".node", ".ele", ".e", ".exo", ".ugrid", ".su2", ".f3grid", ".tri", ".wkt",
                 ".avs", ".bdf", ".fem", ".nas", ".h5m", ".vol", ".svg", ".dxf", ".mdpa", ".1", ".2", ".3")
#: the dialog's filter: the common formats first, then everything
MESH_FILTER = ("Triangle meshes (*.msh *.vtu *.vtk *.obj *.off *.ply *.stl *.mesh *.xdmf *.xmf *.med *.inp "
               "*.su2 *.ugrid *.node *.ele *.e *.exo *.avs *.bdf *.fem *.nas *.h5m *.vol *.mdpa *.wkt);;"
               "Gmsh (*.msh);;VTK (*.vtu *.vtk);;OBJ, OFF, PLY, STL (*.obj *.off *.ply *.stl);;All files (*)")


def looks_like_mesh(path: str) -> bool:
    return os.path.isfile(path) and path.lower().endswith(MESH_SUFFIXES)


def ask_mesh_path(window) -> str | None:
    """An open-file dialog; ``None`` when cancelled.  Replaced in tests."""
    path, _ = QtWidgets.QFileDialog.getOpenFileName(window, "Open mesh", os.path.expanduser("~"), MESH_FILTER)
    return path or None


def show_error(window, title: str, text: str) -> None:
    """The message box of a refused mesh (and the status bar).  Replaced in tests."""
    window.statusBar().showMessage(text, 10000)
    QtWidgets.QMessageBox.warning(window, title, text)


def _samples():
    try:
        from ...io import samples
    except ImportError:
        return None
    return samples


class MeshActions(QtCore.QObject):
    """The mesh actions of one window (``window.mesh_actions``); filters drops on the window."""

    def __init__(self, window, dock: QtWidgets.QDockWidget):
        super().__init__(window)
        self.window, self.dock = window, dock
        when_built = getattr(window, "when_built", None) or (lambda attr, f: f(getattr(window, attr)))
        when_built("mesh_workspace", self._connect)  # built when first shown or asked for
        a = QtGui.QAction("Open &mesh…", window)
        a.setShortcut(QtGui.QKeySequence("Ctrl+Shift+O"))
        a.setStatusTip("Open a triangulation (Gmsh .msh, .vtu, .obj, .off, .ply, .stl …) in the Mesh workspace")
        a.setToolTip("Open a triangle mesh in the Mesh workspace (Ctrl+Shift+O)")
        a.triggered.connect(lambda _c=False: self.open_mesh())
        window.addAction(a)
        self.act_open = a
        file_menu = find_menu(window, "File") or window.menuBar().addMenu("&File")
        first = file_menu.actions()[0] if file_menu.actions() else None
        file_menu.insertAction(first, a)
        file_menu.insertSeparator(first)
        self.sample_menu = QtWidgets.QMenu("Open &sample mesh", window)
        self.sample_menu.setObjectName("sampleMeshMenu")
        self.sample_actions: list[QtGui.QAction] = []
        samples = _samples()
        for name, text in (samples.SAMPLES.items() if samples is not None else ()):
            s = self.sample_menu.addAction(f"{name} — {text}")
            s.setData(name)
            s.setStatusTip(text)
            s.triggered.connect(lambda _c=False, n=name: self.open_sample(n))
            self.sample_actions.append(s)
        if not self.sample_actions:
            self.sample_menu.addAction("No sample meshes installed").setEnabled(False)
        help_menu = find_menu(window, "Help") or window.menuBar().addMenu("&Help")
        help_first = help_menu.actions()[0] if help_menu.actions() else None
        help_menu.insertMenu(help_first, self.sample_menu)
        help_menu.insertSeparator(help_first)
        window.setAcceptDrops(True)
        window.installEventFilter(self)

    @property
    def workspace(self) -> MeshWorkspace:
        return self.window.mesh_workspace

    def _connect(self, workspace: MeshWorkspace) -> None:
        workspace.meshOpened.connect(self._opened)
        workspace.failed.connect(self._failed)
        workspace.message.connect(lambda text: self.window.statusBar().showMessage(text, 10000))

    # ---------------------------------------------------------------- opening
    def open_mesh(self, path: str | None = None) -> bool:
        path = path or ask_mesh_path(self.window)
        if not path:
            return False
        # until the open ends (a million elements take half a minute): the workspace is shown at
        # once, with its progress bar and Cancel, not only when the mesh is read and analysed
        # (the file's name: a whole path ran under the status bar's permanent labels at 1280x800)
        self.window.statusBar().showMessage(f"Opening the mesh {os.path.basename(path)}…")
        pending = getattr(self.window, "first_frame_pending", lambda: False)
        if self.window.isVisible() and not pending():
            # (a mesh named at start is shown when it is read: the window's first arrangement
            # is made with the workspace hidden, tests/gui/test_fit_screen.py)
            self._shown_for_open = self._show_dock()
        self.workspace.open_path(path)
        return True

    def open_sample(self, name: str) -> bool:
        samples = _samples()
        return self.open_mesh(str(samples.sample_path(name)))

    _shown_for_open = False  # the dock was shown by the open under way (hidden again if it fails)

    def _opened(self, path: str) -> None:
        from ...io.mesh_read import grouped  # (loaded with the workspace by now)

        self._shown_for_open = False
        self._show_dock()
        ws = self.workspace
        self.window.statusBar().showMessage(
            f"Opened the mesh {os.path.basename(path)}: {grouped(ws.mesh.n_elements)} elements, "
            f"{grouped(len(ws.report.shapes))} distinct shapes.", 8000)  # (its comma kept: only the numbers grouped)

    def _show_dock(self) -> bool:
        """Show and raise the workspace's dock (tabbed with the mesh view, given room the first
        time); whether it was hidden."""
        was_shown = self.dock.isVisible()
        neighbour = self.window.docks.get("mesh")
        if not was_shown and not self.dock.isFloating() and neighbour is not None and neighbour.isVisible() \
                and not neighbour.isFloating() and self.dock not in self.window.tabifiedDockWidgets(neighbour):
            # tabbed with the mesh view only now: a hidden dock in a tab group still holds the
            # group's minimum height (a 900x600 window became 900x691)
            self.window.tabifyDockWidget(neighbour, self.dock)
        self.dock.show()
        self.dock.raise_()
        if not was_shown and not self.dock.isFloating():
            QtCore.QTimer.singleShot(0, self._make_room)  # once the shown dock is laid out
        return not was_shown

    def _make_room(self) -> None:
        """A mesh and its statistics need more room than the single triangle's mesh view.

        In the compact arrangement the workspace is a tab of the full-height column, which takes
        all the width the two editors can spare; side by side, the row below gives up height,
        but no less than its plots and the counts' six rows need."""
        from .. import fit

        w = self.window
        H, V = QtCore.Qt.Orientation.Horizontal, QtCore.Qt.Orientation.Vertical
        compact = getattr(w, "arrangement", None) == "compact"
        editors = max(2 * fit.MIN_EDITOR_WIDTH + 40, int(w.width() * (0.45 if compact else 0.36)))
        rest = max(w.width() - editors, 300)
        if compact:
            w.resizeDocks([self.dock], [rest], H)
        else:
            bounds = w.docks.get("bounds")
            if bounds is not None and bounds.isVisible() and not bounds.isFloating():
                w.resizeDocks([self.dock, bounds], [int(rest * 0.6), rest - int(rest * 0.6)], H)
            else:
                w.resizeDocks([self.dock], [rest], H)
            below = [d for d in (w.docks.get("strip"), w.docks.get("evolution"), w.docks.get("counts"))
                     if d is not None and d.isVisible() and not d.isFloating()]
            if below:  # the row below gives up height: the workspace's mesh and plots need it more
                w.resizeDocks(below, [max(int(w.height() * 0.30), fit.MIN_PLOT + 110)] * len(below), V)
            else:
                w.resizeDocks([self.dock], [int(w.height() * 0.68)], V)
        QtCore.QTimer.singleShot(0, lambda: w.share_editors() if hasattr(w, "share_editors") else None)
        split = self.workspace.split
        total = sum(split.sizes())
        top = int(total * 0.52)  # the mesh a little more than its statistics (tabs below it)
        split.setSizes([top, total - top])
        self.workspace.fit()

    def _failed(self, text: str) -> None:
        self.window.statusBar().clearMessage()
        if self._shown_for_open and getattr(self.workspace, "mesh", None) is None:
            self.dock.hide()  # shown for an open that failed, with no mesh to show: as it was
        self._shown_for_open = False
        show_error(self.window, "Open mesh", text)

    # ---------------------------------------------------------------- drag and drop
    @staticmethod
    def _dropped_mesh(ev) -> str | None:
        md = ev.mimeData()
        if md is None or not md.hasUrls():
            return None
        for url in md.urls():
            if url.isLocalFile() and looks_like_mesh(url.toLocalFile()):
                return url.toLocalFile()
        return None

    def eventFilter(self, obj, ev) -> bool:  # noqa: N802 - Qt's name
        t = ev.type()
        if obj is self.window and t in (QtCore.QEvent.Type.DragEnter, QtCore.QEvent.Type.DragMove):
            if self._dropped_mesh(ev):
                ev.acceptProposedAction()
                return True
        elif obj is self.window and t == QtCore.QEvent.Type.Drop:
            path = self._dropped_mesh(ev)
            if path:
                ev.acceptProposedAction()
                self.open_mesh(path)
                return True
        return False


def install_mesh(window) -> MeshActions:
    """Add the Mesh workspace dock (hidden; tabbed with the mesh view when a mesh opens), File > Open mesh…, Help >
    Open sample mesh and drops of mesh files.  Call it while the window is built, with
    ``install_atlas``: before the default arrangement is saved and the user's restored."""
    d = QtWidgets.QDockWidget("Mesh workspace", window)
    d.setObjectName("dock_workspace")
    window.addDockWidget(QtCore.Qt.DockWidgetArea.RightDockWidgetArea, d)
    window.docks["workspace"] = d
    d.hide()

    def workspace() -> MeshWorkspace:
        from ..views.mesh_workspace import MeshWorkspace

        ws = MeshWorkspace(window.doc)
        app = QtWidgets.QApplication.instance()
        if app is not None:
            app.aboutToQuit.connect(ws.shutdown)
        return ws

    lazy = getattr(window, "lazy_view", None)
    if callable(lazy):  # the main window builds it when the dock is first shown or it is asked for
        lazy("workspace", "mesh_workspace", workspace)
    else:
        window.mesh_workspace = workspace()
        d.setWidget(window.mesh_workspace)
    view = find_menu(window, "View")
    if view is not None:
        reset = getattr(window, "act_reset", None)
        acts = view.actions()
        anchor = None
        if reset in acts:
            i = acts.index(reset)
            anchor = acts[i - 1] if i > 0 and acts[i - 1].isSeparator() else reset
        view.insertAction(anchor, d.toggleViewAction()) if anchor is not None else view.addAction(d.toggleViewAction())
    actions = MeshActions(window, d)
    window.mesh_actions = actions
    return actions
