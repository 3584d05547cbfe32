"""Help > Keyboard shortcuts, Help > What this view shows, What's this?, and the first-start hint.

* **Keyboard shortcuts** (Ctrl+/) lists every action of the window that has a shortcut, made from
  the actions themselves (``window.findChildren(QAction)``), grouped by the menu that holds each
  (actions in no menu by the view they belong to), so the list cannot drift from the keys.
* **What this view shows** (F1: the view with the focus) explains each view in one paragraph,
  without the paper: :data:`VIEW_HELP` holds every text.  Each view's widget carries its text as
  What's This (Shift+F1, then click a view), and each dock's context menu (a right click on its
  title or its tab) ends with "What this view shows".
* **The first-start hint** is a banner over the bottom of the editors, not a dialog: shown once,
  on the very first interactive start on a screen (``run_app`` calls
  :meth:`HelpActions.first_start`; QSettings ``Help/firstStartShown``), never in pictures,
  exports or tests unless asked (``tools/screenshots.py`` marks its fresh HOME as shown).

Every window shows these dialogs without ``exec``: nothing here waits in a modal loop.
"""

from __future__ import annotations

from PySide6 import QtCore, QtGui, QtWidgets

from ..items import escape_html
from .export import find_menu

SETTINGS_KEY = "Help/firstStartShown"

#: the view's key (a dock's name in ``window.docks``, or the two editors) → (title, paragraph).
#: The one place the window explains itself; plain words first, symbols after.
VIEW_HELP: dict[str, tuple[str, str]] = {
    "classes": (
        "Classes, the orbit and K",
        "The <b>4T-LE partition</b> cuts a triangle into four: the midpoint of its longest edge is joined "
        "to the opposite vertex and to the midpoints of the two other edges. Two of the four children "
        "have the parent's shape and two have a new one. Cutting every triangle again and again, only "
        "finitely many shapes ever appear: the <b>classes</b> t<sub>0</sub> (your triangle), "
        "t<sub>1</sub> (the new shape), t<sub>2</sub> (the new shape of t<sub>1</sub>), … until a shape "
        "repeats. That sequence is the <b>orbit</b>, and <b>K</b> is the number of classes in it. The "
        "<b>level</b> m is how many times every triangle was cut (4<sup>m</sup> triangles); class "
        "t<sub>j</sub> first appears at level j. Angles are written γ ≥ β ≥ α (largest to smallest); a "
        "triangle is obtuse when γ &gt; 90°. fourtle computes the orbit exactly, with whole numbers "
        "(the squared edge lengths), so two classes are the same only when they truly are. "
        "Other partitions (the toolbar's selector, Ctrl+Shift+P) have classes too: see its What's This."),
    "editor": (
        "Triangle editor",
        "The triangle itself, true to shape, with its vertices A, B, C and the angle at each. Drag a "
        "vertex (Shift: ten times finer) or nudge the selected one with the arrow keys (A/B/C picks it); "
        "the longest edge and the obtuse angle are marked. Every other view follows at once. The wheel "
        "zooms, a right or middle drag pans, F or a double-click frames the triangle, Ctrl+E types it "
        "exactly, Ctrl+G snaps to a grid, Ctrl+Z undoes an edit (one step per drag). Changing the level "
        "is not an edit: undo keeps it."),
    "shape": (
        "Shape editor",
        "The shape of the triangle, with its size and position forgotten. Lay the longest edge on [0, 1] "
        "with the apex above it, on the left half: the apex is then one point <b>z</b> = x + iy, the "
        "<i>normalized apex</i>, and every shape is exactly one such point of the region x ≤ ½, "
        "|z − 1| ≤ 1. The equilateral triangle is z = ½ + i√3/2; right triangles lie on the circle "
        "|z − ½| = ½ and obtuse ones inside it. The height Im z runs on a <b>log scale</b>, so a needle "
        "with Im z = 10<sup>−6</sup> is as easy to edit as a fat triangle. Drag the ring to change the "
        "shape; the other classes of the orbit are the points around it. F fits the shape, Shift+F the "
        "whole orbit."),
    "mesh": (
        "Mesh",
        "Your triangle cut level times (PageUp/PageDown, the slider, or Play): 4<sup>level</sup> "
        "triangles, each coloured by its class (the legend) or by its smallest angle. A low level shows "
        "few colours because class t<sub>j</sub> first appears at level j. Up to level 6 the faces are "
        "polygons; finer levels are drawn pixel by pixel, exactly. Hover a face for its class, click it to "
        "select that class in every view. A flat triangle is drawn true to shape unless you choose to "
        "stretch it, and the picture then says by how much."),
    "strip": (
        "Strip (Figs. 4–5)",
        "The classes laid side by side, each drawn at twice its child's size so that consecutive "
        "triangles share an edge. While they stay obtuse they sit between two parallel lines: <b>r</b> "
        "under them and <b>s</b> over them, all with the same base |AC| and the same height. The longest "
        "edge of t<sub>0</sub> (length 1) casts a shadow of length <b>cos β<sub>0</sub></b> on r, and "
        "the ticks cut that shadow into pieces of length |AC|: there are φ<sub>0</sub> of them, and about "
        "that many obtuse classes follow. When the pattern turns, a new <b>run</b> begins, with lines of "
        "its own (r2, s2, …) and a label where it starts."),
    "evolution": (
        "Evolution (Figs. 10–11)",
        "Every class placed on the same longest edge [0, 1], apex up and left: each is its normalized apex "
        "<b>z</b> (as in the shape editor), and the points t<sub>0</sub>, t<sub>1</sub>, … are joined in "
        "order, the path the shapes take as the triangle is cut. The black curves bound the region "
        "every shape lies in (Re z = ½, the arc |z − 1| = 1 and the real axis); the "
        "<b>right-angle circle</b> |z − ½| = ½ holds the right triangles, with the obtuse ones inside "
        "it and the acute ones outside. The path climbs towards the circle and ends in a cycle on or "
        "across it."),
    "bounds": (
        "Bounds",
        "Every claim the paper makes about a triangle like this one, as printed: bounds on K (the "
        "number of classes), on the smallest angles that refinement ever produces (α<sub>min</sub>, "
        "α<sub>MAX</sub>) and on the middle angles β. Beside each, the exact value fourtle computes, "
        "✓ when the printed claim holds for this triangle, ✗ when this triangle is a counterexample, and "
        "whether the claim's hypothesis is met at all."),
    "sequence": (
        "Sequence (Table 2)",
        "One row per class t<sub>n</sub>: its angles γ<sub>n</sub> ≥ β<sub>n</sub> ≥ α<sub>n</sub>, "
        "whether it is obtuse, right or acute, its run in the strip and the final cycle, and "
        "<b>φ<sub>n</sub></b> = cos β<sub>n</sub> · sin γ<sub>n</sub> / sin α<sub>n</sub>: how many "
        "pieces |AC| fit into the shadow cos β<sub>n</sub> in the strip, roughly how many obtuse classes "
        "are still to come. For the paper's T1–T4 its printed rows stand beside fourtle's. The chart "
        "below plots the three angles against n with the printed bounds on α<sub>MAX</sub> and on β."),
    "counts": (
        "Counts (Prop. 10, Fig. 7)",
        "How many triangles of each class the mesh holds at every level, exactly (4<sup>m</sup> in all at "
        "level m): each triangle of class j gives two of its own class and two of the next. The paper's "
        "closed formula (eq. 4) stands beside the counts where it applies. The plot shows each class's "
        "share against the level: the early classes die out, and the two classes of the final cycle "
        "tend to one half each (Corollary 11)."),
    "atlas": (
        "Shape atlas",
        "All shapes at once: every point z of the normalized region (the shape editor's) is coloured "
        "by what that shape's orbit does, by default K, the number of classes, on a log scale (it grows "
        "without bound towards the flat triangles at the bottom), or by where a published claim fails. "
        "Your triangle's orbit is drawn on top. Click a point to make that shape the triangle. It is "
        "computed in the background the first time the dock is shown."),
    "audit": (
        "Audit of the claims",
        "Is a printed claim true for every triangle, or only for the paper's four? Run audit draws as "
        "many random triangles as you ask (the seed makes it repeatable) and tests every published "
        "claim on each. The upper table has one row per claim: how many triangles were tested, how "
        "many met its hypothesis, how many violate it (also regardless of the hypothesis) and whether "
        "an exact re-check confirms them. The lower table lists the worst counterexamples found, with "
        "the paper's value beside the exact one. Click a claim to see where it fails in the shape "
        "atlas; click a counterexample to load that triangle into every view."),
    "graph": (
        "Class graph",
        "The classes of your triangle under the chosen partition as a graph: each class is a node, drawn "
        "as a small triangle of its shape, and an arrow from a class to each class its pieces have, "
        "labelled with how many pieces. Classes that only lead to themselves (terminal classes) and the "
        "cycle(s) every refinement ends in are marked. For 4T-LE it is the paper's chain t<sub>0</sub> → "
        "t<sub>1</sub> → … and its final cycle. When the search stopped at a cap the graph is the part found."),
    "comparison": (
        "Compare partitions",
        "The partitions side by side for the current triangle: how many classes each makes (or how many new "
        "ones appear per level when there are infinitely many), the smallest angle at every level, and how "
        "many triangles each level holds. The partition chosen in the toolbar is the one the other views show."),
    "workspace": (
        "Mesh workspace",
        "Your own triangulation (File > Open mesh…, or Help > Open sample mesh). Every element is "
        "analysed exactly as a triangle of its own, so the workspace knows what cutting every element "
        "again and again does to the whole mesh at any level without cutting it: the smallest angle of "
        "each element now, at the chosen level and in the limit, the histograms, the worst element. The "
        "level slider draws the refined mesh while it is small enough. Mark elements (click, box, brush "
        "or a criterion) and Refine marked (R) for one step of local refinement (Rivara's algorithm), "
        "optionally beside scikit-fem's red-green-blue refinement of the same marks. Click an element "
        "to make it the window's triangle."),
}

#: the partition selector's What's This (Shift+F1, then click it): what the partitions are
PARTITION_HELP = (
        "fourtle shows one <b>longest-edge "
        "partition</b> at a time, chosen in the toolbar (Ctrl+Shift+P, or Alt+Shift+1 … to pick one): "
        "<b>4T-LE</b>, the paper's four triangles; <b>LE bisection</b>, the "
        "midpoint of the longest edge joined to the opposite vertex (two children); <b>LE trisection</b>, "
        "the longest edge in three equal parts (three children); <b>LE n-section</b> with n parts; and "
        "<b>7T-LE</b>, seven triangles. Under bisection and 4T-LE every triangle makes finitely many classes; "
        "under trisection almost every triangle makes infinitely many, so fourtle finds them up to a cap "
        "(100 000, in the background with a progress bar and Cancel; 2 000 while you drag) and the status bar "
        "says when it stopped there and to which level the numbers are exact. The choice is saved with the "
        "session and named in every exported picture; it is not an edit (undo keeps it).")


#: views that are widgets of the window rather than docks
_WIDGETS = {"editor": "editor", "shape": "shape_editor"}


def view_widget(window, key: str) -> QtWidgets.QWidget | None:
    """The widget that shows view ``key``: its dock, or the editor itself."""
    if key in _WIDGETS:
        return getattr(window, _WIDGETS[key], None)
    return window.docks.get(key)


def view_keys(window) -> list[str]:
    """The views of ``window`` that have a help text, in :data:`VIEW_HELP`'s order."""
    return [k for k in VIEW_HELP if k == "classes" or view_widget(window, k) is not None]


def help_html(key: str) -> str:
    title, text = VIEW_HELP[key]
    return f"<h3>{escape_html(title)}</h3><p>{text}</p>"


# ================================================================================ shortcuts
def _menu_paths(window) -> dict[QtGui.QAction, str]:
    """Every action of the menu bar → the path of the menu it is in ("File › Export"), in the
    menus' order."""
    paths: dict[QtGui.QAction, str] = {}

    def walk(menu: QtWidgets.QMenu, path: str) -> None:
        for a in menu.actions():
            sub = a.menu()
            if sub is not None:
                walk(sub, f"{path} › {a.text().replace('&', '')}")
            elif not a.isSeparator() and a not in paths:
                paths[a] = path

    for a in window.menuBar().actions():
        if a.menu() is not None:
            walk(a.menu(), a.text().replace("&", ""))
    return paths


def _owner(window, a: QtGui.QAction) -> str:
    """Where an action in no menu belongs: the title of the dock that holds it, or "Window"."""
    for o in a.associatedObjects():
        w = o if isinstance(o, QtWidgets.QWidget) else None
        while w is not None and w is not window:
            if isinstance(w, QtWidgets.QDockWidget):
                return w.windowTitle()
            w = w.parentWidget()
    p = a.parent()
    while isinstance(p, QtWidgets.QWidget) and p is not window:
        if isinstance(p, QtWidgets.QDockWidget):
            return p.windowTitle()
        p = p.parentWidget()
    return "Window"


def key_text(a: QtGui.QAction) -> str:
    return ", ".join(k.toString(QtGui.QKeySequence.SequenceFormat.NativeText) for k in a.shortcuts())


def shortcut_rows(window) -> list[tuple[str, str, str, str, QtGui.QAction]]:
    """``(group, action text, keys, what it does, action)`` for every action of ``window`` with a
    shortcut, grouped by menu in the menu bar's order, then the actions in no menu."""
    paths = _menu_paths(window)
    order = {p: i for i, p in enumerate(dict.fromkeys(paths.values()))}
    position = {a: i for i, a in enumerate(paths)}
    fixed = {getattr(window, n): t for n, t in (("act_undo", "Undo"), ("act_redo", "Redo")) if hasattr(window, n)}
    build = getattr(window, "build_views", None)
    if callable(build):  # the views behind tabs are built when first shown: their actions too
        build()
    rows = []
    for a in window.findChildren(QtGui.QAction):
        if not any(not k.isEmpty() for k in a.shortcuts()):
            continue
        group = paths.get(a) or _owner(window, a)
        # the undo stack's actions name the command they would undo ("Undo Preset T2")
        text = fixed.get(a) or a.text().replace("&", "").rstrip("…").strip() or a.toolTip()
        rows.append((group, text, key_text(a), a.statusTip() or a.toolTip(), a))
    rows.sort(key=lambda r: (order.get(r[0], len(order)), r[0] if r[0] not in order else "",
                             position.get(r[4], len(position))))
    return rows


class ShortcutsDialog(QtWidgets.QDialog):
    """Every shortcut of the window by menu, with a filter; rebuilt each time it is shown."""

    def __init__(self, window):
        super().__init__(window)
        self.window_ = window
        self.setObjectName("shortcutsDialog")
        self.setWindowTitle("Keyboard shortcuts")
        self.filter = QtWidgets.QLineEdit()
        self.filter.setPlaceholderText("Filter (an action or a key)")
        self.filter.setClearButtonEnabled(True)
        self.filter.textChanged.connect(self._filter)
        self.tree = QtWidgets.QTreeWidget()
        self.tree.setObjectName("shortcutsTree")
        self.tree.setColumnCount(2)
        self.tree.setHeaderLabels(["Action", "Shortcut"])
        self.tree.setRootIsDecorated(False)
        self.tree.setAlternatingRowColors(True)
        note = QtWidgets.QLabel("Inside a view more keys work: the arrows, F, A/B/C in the editors (F1 says "
                                "which for the view with the focus).")
        note.setWordWrap(True)
        buttons = QtWidgets.QDialogButtonBox(QtWidgets.QDialogButtonBox.StandardButton.Close)
        buttons.rejected.connect(self.close)
        lay = QtWidgets.QVBoxLayout(self)
        lay.addWidget(self.filter)
        lay.addWidget(self.tree)
        lay.addWidget(note)
        lay.addWidget(buttons)
        self.resize(600, 640)

    def rebuild(self) -> None:
        self.tree.clear()
        groups: dict[str, QtWidgets.QTreeWidgetItem] = {}
        bold = self.tree.font()
        bold.setBold(True)
        for group, text, keys, tip, _a in shortcut_rows(self.window_):
            g = groups.get(group)
            if g is None:
                g = groups[group] = QtWidgets.QTreeWidgetItem(self.tree, [group])
                g.setFont(0, bold)
                g.setFirstColumnSpanned(True)
                g.setFlags(QtCore.Qt.ItemFlag.ItemIsEnabled)
            item = QtWidgets.QTreeWidgetItem(g, [text, keys])
            for c in (0, 1):
                item.setToolTip(c, tip)  # what it does, when the name does not say it all
        self.tree.expandAll()
        self.tree.resizeColumnToContents(0)
        self._filter(self.filter.text())

    def entries(self) -> list[tuple[str, str, str]]:
        """``(group, action, keys)`` as the dialog lists them."""
        out = []
        for i in range(self.tree.topLevelItemCount()):
            g = self.tree.topLevelItem(i)
            out.extend((g.text(0), g.child(j).text(0), g.child(j).text(1)) for j in range(g.childCount()))
        return out

    def _filter(self, text: str) -> None:
        t = text.strip().lower()
        for i in range(self.tree.topLevelItemCount()):
            g = self.tree.topLevelItem(i)
            shown = 0
            for j in range(g.childCount()):
                c = g.child(j)
                hide = bool(t) and not any(t in c.text(k).lower() for k in range(2)) and t not in g.text(0).lower()
                c.setHidden(hide)
                shown += not hide
            g.setHidden(shown == 0)


# ================================================================================ view help
class ViewHelpDialog(QtWidgets.QDialog):
    """The views on the left, the chosen one's paragraph on the right; not modal."""

    def __init__(self, window):
        super().__init__(window)
        self.setObjectName("viewHelpDialog")
        self.setWindowTitle("What this view shows")
        self.list = QtWidgets.QListWidget()
        self.list.setObjectName("viewHelpList")
        self.keys = view_keys(window)
        for k in self.keys:
            self.list.addItem(VIEW_HELP[k][0])
        self.list.setMaximumWidth(self.list.sizeHintForColumn(0) + 24)
        self.text = QtWidgets.QTextBrowser()
        self.text.setObjectName("viewHelpText")
        self.text.setOpenExternalLinks(False)
        self.list.currentRowChanged.connect(self._show_row)
        buttons = QtWidgets.QDialogButtonBox(QtWidgets.QDialogButtonBox.StandardButton.Close)
        buttons.rejected.connect(self.close)
        split = QtWidgets.QHBoxLayout()
        split.addWidget(self.list)
        split.addWidget(self.text, 1)
        lay = QtWidgets.QVBoxLayout(self)
        lay.addLayout(split)
        lay.addWidget(buttons)
        self.resize(720, 400)

    @property
    def key(self) -> str | None:
        row = self.list.currentRow()
        return self.keys[row] if 0 <= row < len(self.keys) else None

    def show_key(self, key: str) -> None:
        self.list.setCurrentRow(self.keys.index(key))
        self._show_row(self.list.currentRow())

    def _show_row(self, row: int) -> None:
        if 0 <= row < len(self.keys):
            self.text.setHtml(help_html(self.keys[row]))


# ================================================================================ first start
class FirstStartHint(QtWidgets.QFrame):
    """A banner over the bottom of the editors (not a dialog: the window stays usable); "Got it" hides it."""

    def __init__(self, window, helper: "HelpActions"):
        super().__init__(window)
        self.window_ = window
        self.setObjectName("firstStartHint")
        self.setFrameShape(QtWidgets.QFrame.Shape.StyledPanel)
        self.setAutoFillBackground(True)
        self.setStyleSheet("#firstStartHint { background: #fff8dc; border: 1px solid #b8a55a; border-radius: 4px; }")
        self.text = text = QtWidgets.QLabel(
            "<b>Welcome to fourtle.</b> Drag a vertex (left) or the shape's ring (right): every view "
            "follows. Presets: Ctrl+1 … Ctrl+8, levels: PageUp/PageDown, the partition: Ctrl+Shift+P "
            "(4T-LE, bisection, trisection, …). <b>F1</b> explains the view you are in, <b>Ctrl+/</b> "
            "lists every shortcut.")
        text.setWordWrap(True)
        text.setTextFormat(QtCore.Qt.TextFormat.RichText)
        views = QtWidgets.QPushButton("What the views show")
        views.clicked.connect(lambda: helper.show_view_help("classes"))
        keys = QtWidgets.QPushButton("Shortcuts")
        keys.clicked.connect(helper.show_shortcuts)
        ok = QtWidgets.QPushButton("Got it")
        ok.setObjectName("firstStartHintClose")
        ok.clicked.connect(self.hide)
        row = QtWidgets.QHBoxLayout()
        row.addStretch(1)
        for b in (views, keys, ok):
            row.addWidget(b)
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(10, 6, 8, 6)
        lay.setSpacing(4)
        lay.addWidget(text)
        lay.addLayout(row)
        window.installEventFilter(self)
        self.hide()

    def place(self) -> None:
        """At the bottom of the editors, where their plots have the most room to spare (the
        captions at their top say what the triangle is)."""
        w = self.window_
        area = w.centralWidget().geometry() if w.centralWidget() is not None else w.rect()
        width = max(300, min(720, area.width() - 16))
        self.setFixedWidth(width)
        lay = self.layout()
        m = lay.contentsMargins()
        # the wrapped label's own height for this width: the layout's heightForWidth under-counts it
        text_h = self.text.heightForWidth(width - m.left() - m.right())
        buttons_h = lay.itemAt(1).sizeHint().height()
        self.setFixedHeight(m.top() + text_h + lay.spacing() + buttons_h + m.bottom() + 2)
        x = area.left() + 8
        y = max(area.top() + 8, area.bottom() - self.height() - 8)
        self.move(x, y)
        self.raise_()

    def eventFilter(self, obj, ev) -> bool:  # noqa: N802 - Qt's name
        if obj is self.window_ and ev.type() in (QtCore.QEvent.Type.Resize, QtCore.QEvent.Type.LayoutRequest) \
                and self.isVisible():
            self.place()
        return False


# ================================================================================ the actions
def _show(dialog: QtWidgets.QDialog) -> None:
    """Show a dialog without a modal loop, in front when it was already open."""
    was_open = dialog.isVisible()
    dialog.show()
    if was_open and QtGui.QGuiApplication.platformName() != "offscreen":  # offscreen cannot raise
        dialog.raise_()
        dialog.activateWindow()


class HelpActions(QtCore.QObject):
    """The help actions and dialogs of one window (``window.help_actions``)."""

    def __init__(self, window):
        super().__init__(window)
        self.window = window
        self.shortcuts_dialog: ShortcutsDialog | None = None
        self.view_dialog: ViewHelpDialog | None = None
        self.hint = FirstStartHint(window, self)
        self._build()
        for key in view_keys(window):
            w = view_widget(window, key)
            if w is None:
                continue
            target = w.widget() if isinstance(w, QtWidgets.QDockWidget) and w.widget() is not None else w
            target.setWhatsThis(help_html(key))
            if isinstance(w, QtWidgets.QDockWidget):
                w.setWhatsThis(help_html(key))
                w.installEventFilter(self)
        box = getattr(window, "partition_box", None)
        if box is not None:
            box.setWhatsThis(f"<h3>The partition</h3><p>{PARTITION_HELP}</p>")
        window.installEventFilter(self)

    def _build(self) -> None:
        w = self.window
        m = find_menu(w, "Help") or w.menuBar().addMenu("&Help")
        self.act_shortcuts = QtGui.QAction("&Keyboard shortcuts…", w)
        self.act_shortcuts.setShortcut(QtGui.QKeySequence("Ctrl+/"))
        self.act_shortcuts.setStatusTip("Every shortcut of the window, by menu")
        self.act_shortcuts.triggered.connect(lambda _c=False: self.show_shortcuts())
        self.act_view_help = QtGui.QAction("&What this view shows", w)
        self.act_view_help.setShortcut(QtGui.QKeySequence(QtGui.QKeySequence.StandardKey.HelpContents))
        self.act_view_help.setStatusTip("What the view with the focus shows, in one paragraph; every view's too")
        self.act_view_help.triggered.connect(lambda _c=False: self.show_view_help())
        self.act_whats_this = QtWidgets.QWhatsThis.createAction(w)
        self.act_whats_this.setText("What's &this?")
        self.act_whats_this.setStatusTip("Click a view to read what it shows")
        self.view_menu = QtWidgets.QMenu("What &each view shows", w)
        self.view_menu.setObjectName("viewHelpMenu")
        for key in view_keys(w):
            a = self.view_menu.addAction(VIEW_HELP[key][0])
            a.setData(key)
            a.triggered.connect(lambda _c=False, k=key: self.show_view_help(k))
        first = m.actions()[0] if m.actions() else None
        for a in (self.act_view_help, self.act_whats_this, self.act_shortcuts):
            w.addAction(a)
            m.insertAction(first, a)
        m.insertMenu(first, self.view_menu)
        m.insertSeparator(first)

    # ---------------------------------------------------------------- dialogs
    def show_shortcuts(self) -> ShortcutsDialog:
        if self.shortcuts_dialog is None:
            self.shortcuts_dialog = ShortcutsDialog(self.window)
        self.shortcuts_dialog.rebuild()
        _show(self.shortcuts_dialog)
        return self.shortcuts_dialog

    def current_view(self) -> str:
        """The view with the focus (or under the pointer); "classes" when it is none of them."""
        app = QtWidgets.QApplication.instance()
        candidates = [app.focusWidget(), app.widgetAt(QtGui.QCursor.pos())]
        for w in candidates:
            if w is None:
                continue
            for key in view_keys(self.window):
                v = view_widget(self.window, key)
                if v is not None and (v is w or v.isAncestorOf(w)):
                    return key
        return "classes"

    def show_view_help(self, key: str | None = None) -> ViewHelpDialog:
        """The view help, on view ``key`` (the one with the focus when omitted)."""
        key = key or self.current_view()
        if self.view_dialog is None:
            self.view_dialog = ViewHelpDialog(self.window)
        self.view_dialog.show_key(key)
        _show(self.view_dialog)
        return self.view_dialog

    # ---------------------------------------------------------------- docks' context menus
    def dock_menu(self, key: str) -> QtWidgets.QMenu:
        """The menu of a right click on dock ``key``'s title: the window's (docks and toolbars to
        show) and "What this view shows"."""
        menu = self.window.createPopupMenu() or QtWidgets.QMenu(self.window)
        menu.setObjectName(f"dockMenu_{key}")
        menu.addSeparator()
        a = menu.addAction(f"What this view shows: {VIEW_HELP[key][0]}")
        a.setData(key)
        a.triggered.connect(lambda _c=False, k=key: self.show_view_help(k))
        menu.aboutToHide.connect(menu.deleteLater)
        return menu

    def tab_view(self, bar: QtWidgets.QTabBar, pos: QtCore.QPoint) -> str | None:
        """The view of the dock whose tab is at ``pos`` of a tab bar of tabbed docks."""
        i = bar.tabAt(pos)
        if i < 0:
            return None
        title = bar.tabText(i).replace("&&", "&")
        return next((k for k, d in self.window.docks.items() if d.windowTitle() == title and k in VIEW_HELP), None)

    def eventFilter(self, obj, ev) -> bool:  # noqa: N802 - Qt's name
        if ev.type() != QtCore.QEvent.Type.ContextMenu:
            return False
        if isinstance(obj, QtWidgets.QDockWidget):
            key = next((k for k, d in self.window.docks.items() if d is obj), None)
        elif obj is self.window:  # the tab bars of tabbed docks belong to the window
            bar = self.window.childAt(ev.pos())
            key = self.tab_view(bar, bar.mapFrom(self.window, ev.pos())) if isinstance(bar, QtWidgets.QTabBar) else None
        else:
            key = None
        if key in VIEW_HELP:
            self.dock_menu(key).popup(ev.globalPos())
            return True
        return False

    # ---------------------------------------------------------------- first start
    def first_start(self, force: bool = False) -> bool:
        """Show the hint if this is the very first start on a screen (or ``force``); whether it
        was shown.  The offscreen platform (tests of the real ``fourtle``, pictures) never
        shows it, nor spends the one time it is shown."""
        s = self.window.settings
        if not force and (s.value(SETTINGS_KEY, False, type=bool)
                          or not on_a_screen()):
            return False
        s.setValue(SETTINGS_KEY, True)
        s.sync()
        self.hint.show()
        self.hint.place()
        return True


def on_a_screen() -> bool:
    """Whether the window is on a screen someone looks at (not the offscreen platform).  Replaced in tests."""
    return QtGui.QGuiApplication.platformName() != "offscreen"


def install_help(window) -> HelpActions:
    """Add the help actions to the Help menu, What's This texts and dock menus, and the (hidden)
    first-start hint; call it after the docks and the other menus exist."""
    actions = HelpActions(window)
    window.help_actions = actions
    return actions
