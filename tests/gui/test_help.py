"""Help: the shortcuts made from the window's actions, every view's "what this view shows" (menu,
F1, What's This, the dock's context menu), and the first-start hint (once, not modal)."""

import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle import preset
from fourtle.gui.actions import help as ha
from fourtle.gui.document import Document
from fourtle.gui.main_window import MainWindow

# a popup menu offscreen: the platform cannot raise it or grab the keyboard for it, and says so
POPUP_NOTES = pytest.mark.qt_log_ignore(r"This plugin does not support (propagateSizeHints\(\)|raise\(\)|"
                                        r"grabbing the keyboard)", extend=True)


def with_shortcut(window):
    return [a for a in window.findChildren(QtGui.QAction) if any(not k.isEmpty() for k in a.shortcuts())]


def test_shortcuts_dialog_lists_every_action_with_a_shortcut(window, qtbot):
    window.activateWindow()
    qtbot.keyClick(window, QtCore.Qt.Key.Key_Slash, QtCore.Qt.KeyboardModifier.ControlModifier)
    dlg = window.help_actions.shortcuts_dialog
    assert dlg is not None and dlg.isVisible() and not dlg.isModal()
    entries = dlg.entries()
    actions = with_shortcut(window)
    assert len(actions) >= 25
    assert len(entries) == len(actions)
    keys = sorted(e[2] for e in entries)
    want = sorted(", ".join(k.toString(QtGui.QKeySequence.SequenceFormat.NativeText) for k in a.shortcuts())
                  for a in actions)
    assert keys == want
    # by menu, in the menu bar's order, each action under the menu that holds it
    groups = list(dict.fromkeys(e[0] for e in entries))
    assert groups[:3] == ["File", "File › Export", "Edit"] and "Help" in groups
    by_name = {e[1]: (e[0], e[2]) for e in entries}
    assert by_name["Open session"] == ("File", "Ctrl+O")
    assert by_name["Quit"] == ("File", "Ctrl+Q")
    assert by_name["Undo"] == ("Edit", "Ctrl+Z")  # not "Undo Move vertex C"
    assert by_name["Next level"] == ("View", "PgUp")
    assert by_name["Refine marked"] == ("Mesh workspace", "R")  # in no menu: by its view
    assert by_name["What this view shows"] == ("Help", "F1")


def test_a_new_shortcut_appears_without_editing_the_help(window):
    a = QtGui.QAction("Something new", window)
    a.setShortcut(QtGui.QKeySequence("Ctrl+Alt+N"))
    window.addAction(window.menuBar().actions()[0].menu().addAction(a) or a)
    dlg = window.help_actions.show_shortcuts()
    assert ("File", "Something new", "Ctrl+Alt+N") in dlg.entries()
    dlg.filter.setText("ctrl+alt+n")
    tree = dlg.tree
    shown = [tree.topLevelItem(i).child(j).text(0) for i in range(tree.topLevelItemCount())
             for j in range(tree.topLevelItem(i).childCount()) if not tree.topLevelItem(i).child(j).isHidden()]
    assert shown == ["Something new"]


def test_every_view_has_its_help_text_everywhere(window):
    helper = window.help_actions
    views = set(window.docks) | {"editor", "shape"}
    assert views <= set(ha.VIEW_HELP), views - set(ha.VIEW_HELP)
    menu_keys = [a.data() for a in helper.view_menu.actions()]
    assert set(menu_keys) == views | {"classes"}
    for key in views:
        w = ha.view_widget(window, key)
        target = w.widget() if isinstance(w, QtWidgets.QDockWidget) else w
        assert target.whatsThis() == ha.help_html(key), key  # What's This (Shift+F1, click)
        # Help > What each view shows > the view
        next(a for a in helper.view_menu.actions() if a.data() == key).trigger()
        dlg = helper.view_dialog
        assert dlg.isVisible() and not dlg.isModal() and dlg.key == key
        assert ha.VIEW_HELP[key][0] in dlg.text.toPlainText()
    for key, dock in window.docks.items():
        menu = helper.dock_menu(key)
        last = menu.actions()[-1]
        assert last.data() == key and "What this view shows" in last.text()
        last.trigger()
        assert helper.view_dialog.key == key
        menu.deleteLater()


@POPUP_NOTES
def test_a_right_click_on_a_dock_offers_its_help(window, qtbot):
    dock = window.docks["strip"]
    pos = QtCore.QPoint(20, 8)  # on its title
    ev = QtGui.QContextMenuEvent(QtGui.QContextMenuEvent.Reason.Mouse, pos, dock.mapToGlobal(pos))
    QtWidgets.QApplication.sendEvent(dock, ev)
    menus = [m for m in QtWidgets.QApplication.topLevelWidgets()
             if isinstance(m, QtWidgets.QMenu) and m.objectName() == "dockMenu_strip" and m.isVisible()]
    assert len(menus) == 1
    texts = [a.text() for a in menus[0].actions()]
    assert texts[-1] == "What this view shows: Strip (Figs. 4–5)"
    assert any(a.text() == window.docks["bounds"].windowTitle() for a in menus[0].actions())  # the window's list
    menus[0].close()

    # the tab of a tabbed dock: the Bounds tab beside the Sequence and the Audit
    bars = [b for b in window.findChildren(QtWidgets.QTabBar) if b.isVisible()
            and any(b.tabText(i) == window.docks["bounds"].windowTitle() for i in range(b.count()))]
    assert bars, "the Bounds dock is tabbed"
    bar = bars[0]
    i = next(i for i in range(bar.count()) if bar.tabText(i) == window.docks["bounds"].windowTitle())
    at = bar.mapTo(window, bar.tabRect(i).center())
    ev = QtGui.QContextMenuEvent(QtGui.QContextMenuEvent.Reason.Mouse, at, window.mapToGlobal(at))
    QtWidgets.QApplication.sendEvent(window, ev)
    menus = [m for m in QtWidgets.QApplication.topLevelWidgets()
             if isinstance(m, QtWidgets.QMenu) and m.objectName() == "dockMenu_bounds" and m.isVisible()]
    assert len(menus) == 1 and menus[0].actions()[-1].data() == "bounds"
    menus[0].close()


def test_f1_explains_the_view_with_the_focus(window, qtbot):
    window.activateWindow()
    for key, widget in (("evolution", window.evolution_view.plot), ("editor", window.editor.plot),
                        ("sequence", window.sequence_panel.table)):
        widget.setFocus()
        assert QtWidgets.QApplication.focusWidget() is widget
        qtbot.keyClick(widget, QtCore.Qt.Key.Key_F1)
        assert window.help_actions.view_dialog.key == key


def test_the_texts_explain_z_r_s_and_phi_without_the_paper():
    shape, strip, seq, evo = (ha.VIEW_HELP[k][1] for k in ("shape", "strip", "sequence", "evolution"))
    assert "normalized apex" in shape and "log scale" in shape and "<b>z</b>" in shape
    assert "<b>r</b>" in strip and "<b>s</b>" in strip and "cos β<sub>0</sub>" in strip and "run" in strip
    assert "φ<sub>n</sub></b> = cos β<sub>n</sub> · sin γ<sub>n</sub> / sin α<sub>n</sub>" in seq
    assert "right-angle circle" in evo and "|z − ½| = ½" in evo
    assert "K</b> is the number of classes" in ha.VIEW_HELP["classes"][1]
    for title, text in ha.VIEW_HELP.values():
        assert 250 < len(text) < 1400, title  # one paragraph


def test_first_start_hint_shows_once_and_is_not_modal(qtbot, settings, monkeypatch):
    monkeypatch.setattr(ha, "on_a_screen", lambda: True)  # as on X11 or Wayland
    win = MainWindow(Document(preset("T1"), level=3, throttle_ms=0), settings)
    qtbot.addWidget(win)
    win.resize(1280, 800)
    win.show()
    qtbot.waitExposed(win)
    hint = win.help_actions.hint
    assert not hint.isVisible()  # a window not started by `fourtle` shows nothing by itself
    assert win.help_actions.first_start() is True
    assert hint.isVisible() and hint.parent() is win and QtWidgets.QApplication.activeModalWidget() is None
    assert win.centralWidget().geometry().contains(hint.geometry())  # over the editors, not the docks
    assert win.rect().contains(hint.geometry())
    win.resize(900, 600)
    qtbot.wait(1)
    assert win.rect().contains(hint.geometry())  # follows the window
    qtbot.mouseClick(hint.findChild(QtWidgets.QPushButton, "firstStartHintClose"), QtCore.Qt.MouseButton.LeftButton)
    assert not hint.isVisible()
    win.close()

    again = MainWindow(Document(preset("T1"), level=3, throttle_ms=0), settings)
    qtbot.addWidget(again)
    again.show()
    assert again.help_actions.first_start() is False and not again.help_actions.hint.isVisible()
    assert again.help_actions.first_start(force=True) is True  # when asked


def test_no_hint_offscreen_even_on_a_first_start(window, settings):
    """The real ``fourtle`` on the offscreen platform (tests of the console entry, pictures)."""
    assert not ha.on_a_screen()
    assert window.help_actions.first_start() is False and not window.help_actions.hint.isVisible()
    assert settings.value(ha.SETTINGS_KEY) is None  # the one showing is still to come
