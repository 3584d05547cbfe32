"""Put the atlas and the audit into the main window: docks, View menu toggles, their connection."""

from __future__ import annotations

from PySide6 import QtCore, QtWidgets


def _view_menu(window: QtWidgets.QMainWindow) -> QtWidgets.QMenu | None:
    for a in window.menuBar().actions():
        m = a.menu()
        if m is not None and a.text().replace("&", "") == "View":
            return m
    return None


def _scrolled(widget: QtWidgets.QWidget) -> QtWidgets.QScrollArea:
    """``widget`` in a scroll area: a tab's minimum width is its whole group's, and the atlas'
    and the audit's rows of controls would otherwise widen the evolution's and the bounds' dock
    beyond what a 1280 px window can give them."""
    area = QtWidgets.QScrollArea()
    area.setWidgetResizable(True)
    area.setFrameShape(QtWidgets.QFrame.Shape.NoFrame)
    area.setWidget(widget)
    return area


def install_atlas(window) -> None:
    """Add the atlas dock (tabbed with the evolution) and the audit dock (tabbed with the bounds).

    Call it while the window is built, after its docks and menus and before it saves its default
    arrangement and restores the user's (:meth:`MainWindow.restore_settings`).

    The atlas computes on the first show of its dock, so the window opens at once.  Selecting a
    claim in the audit paints its failures in the atlas; the two views only meet here.
    """
    C = QtCore.Qt
    app = QtWidgets.QApplication.instance()

    def atlas():
        from ..views.atlas_view import AtlasView

        view = AtlasView(window.doc)
        if app is not None:
            app.aboutToQuit.connect(view.shutdown)
        return view

    def audit():
        from ..views.audit_panel import AuditPanel

        panel = AuditPanel(window.doc)
        # the atlas is asked for (and built) when a claim is first selected
        panel.claimSelected.connect(lambda key: window.atlas_view.set_failure_claim(key or None))
        if app is not None:
            app.aboutToQuit.connect(panel.shutdown)
        return panel

    # the main window builds each view when its dock is first shown or it is asked for
    lazy = getattr(window, "lazy_view", None)
    if not callable(lazy):
        window.atlas_view, window.audit_panel = atlas(), audit()

    # the docks join the window while it is being built, before its default arrangement is saved
    # and the user's restored: a restoreState after tabifying leaves stray tab bars behind
    specs = (("atlas", "Shape atlas", "atlas_view", atlas, "evolution", C.DockWidgetArea.BottomDockWidgetArea),
             ("audit", "Audit of the claims", "audit_panel", audit, "bounds", C.DockWidgetArea.RightDockWidgetArea))
    for name, title, attr, factory, neighbour, area in specs:
        d = QtWidgets.QDockWidget(title, window)
        d.setObjectName(f"dock_{name}")  # saveState() keys docks by object name
        if callable(lazy):
            window.docks[name] = d
            lazy(name, attr, factory, _scrolled)
        else:
            d.setWidget(_scrolled(getattr(window, attr)))
        other = window.docks.get(neighbour)
        if other is not None:
            window.tabifyDockWidget(other, d)
            other.raise_()  # the existing view stays in front; the new one is a tab away
        else:
            window.addDockWidget(area, d)
        window.docks[name] = d

    menu = _view_menu(window)
    if menu is not None:
        acts = menu.actions()
        reset = getattr(window, "act_reset", None)
        anchor = None
        if reset in acts:
            i = acts.index(reset)
            anchor = acts[i - 1] if i > 0 and acts[i - 1].isSeparator() else reset
        for name in ("atlas", "audit"):
            a = window.docks[name].toggleViewAction()
            if anchor is not None:
                menu.insertAction(anchor, a)
            else:
                menu.addAction(a)

