"""Drive the real window on a real X server (run under ``xvfb-run`` by test_x11.py; not a test module).

``python x11_driver.py window OUT.png``: build the window as ``fourtle`` does (fourtle.gui.app),
show it on the xcb platform, drag vertex C with QTest's mouse events on the editor's viewport,
check the vertex moved, grab the screen (the X server's own pixels) to OUT.png, then File > Quit
and tear Qt down as ``run_app`` does.  Prints one JSON line; exit 0 when all went well.  Any Qt
message fails the run.

``python x11_driver.py report OUT.json FOURTLE [ARGS…]``: start ``FOURTLE ARGS…`` with
``FOURTLE_WINDOW_REPORT=OUT.json`` (the window writes what it shows and what each view got once
laid out, see fourtle.gui.fit), wait for the report or the process's end, note whether a window
was mapped on the X server, send SIGTERM, and print its exit status, stderr and the report.

``python x11_driver.py watch SIGNAL FOURTLE``: start the console entry ``FOURTLE`` (a real
``fourtle`` process), wait until its window is mapped on the X server (asked over libxcb), send
it SIGNAL, and print its exit status, its window's title and its stderr as one JSON line.
"""

from __future__ import annotations

import ctypes
import json
import os
import signal
import subprocess
import sys
import time


def drive_window(out: str) -> int:
    import pyqtgraph as pg
    from PySide6 import QtCore, QtTest, QtWidgets

    from fourtle.gui.app import application, shutdown_application
    from fourtle.gui.launch import build_window

    messages: list[str] = []
    QtCore.qInstallMessageHandler(lambda mode, ctx, msg: messages.append(msg))
    app = application()
    pg.setConfigOption("mouseRateLimit", -1)  # QTest moves faster than a hand (DESIGN.md pitfalls)
    settings = QtCore.QSettings(os.path.join(os.environ["HOME"], "driver.ini"), QtCore.QSettings.Format.IniFormat)
    win = build_window(settings=settings)
    win.resize(1400, 900)
    win.show()
    if not QtTest.QTest.qWaitForWindowExposed(win, 10_000):
        print(json.dumps({"error": "the window was never exposed"}))
        return 1
    QtTest.QTest.qWait(300)
    editor = win.editor
    vp = editor.plot.viewport()

    def pixel(x, y) -> QtCore.QPoint:
        return editor.plot.mapFromScene(editor.vb.mapViewToScene(QtCore.QPointF(x, y)))

    before = tuple(win.doc.triangle.vertices[2])
    start = pixel(*before)
    L = QtCore.Qt.MouseButton.LeftButton
    QtTest.QTest.mousePress(vp, L, QtCore.Qt.KeyboardModifier.NoModifier, start)
    for d in range(2, 82, 4):  # pyqtgraph starts a drag after a few pixels
        QtTest.QTest.mouseMove(vp, start + QtCore.QPoint(d, -d // 2), 5)
    end = start + QtCore.QPoint(80, -40)
    QtTest.QTest.mouseRelease(vp, L, QtCore.Qt.KeyboardModifier.NoModifier, end)
    QtTest.QTest.qWait(300)
    after = tuple(win.doc.triangle.vertices[2])
    screen = win.screen()
    shot = screen.grabWindow(0)  # the root window: what the X server shows
    shot.save(out, "PNG")
    title = win.windowTitle()
    platform = app.platformName()
    win.act_quit.trigger()  # File > Quit
    QtTest.QTest.qWait(100)
    visible_after_quit = win.isVisible()
    shutdown_application()
    result = {"platform": platform, "before": before, "after": after, "title": title,
              "visible_after_quit": visible_after_quit,
              "shot": [shot.width(), shot.height()], "qt_messages": messages}
    print(json.dumps(result))
    moved = before != after
    return 0 if (platform == "xcb" and moved and not visible_after_quit and not messages) else 1


# ================================================================================ watch a real fourtle
class _Xcb:
    """Just enough of libxcb to list the top-level windows, their titles and map states."""

    def __init__(self):
        x = ctypes.CDLL("libxcb.so.1")
        self.x = x
        vp, u32 = ctypes.c_void_p, ctypes.c_uint32
        x.xcb_connect.restype = vp
        x.xcb_connect.argtypes = [ctypes.c_char_p, vp]
        x.xcb_connection_has_error.argtypes = [vp]
        x.xcb_get_setup.restype = vp
        x.xcb_get_setup.argtypes = [vp]

        class ScreenIter(ctypes.Structure):
            _fields_ = [("data", ctypes.POINTER(u32)), ("rem", ctypes.c_int), ("index", ctypes.c_int)]

        class Cookie(ctypes.Structure):
            _fields_ = [("sequence", ctypes.c_uint)]

        self.Cookie = Cookie
        x.xcb_setup_roots_iterator.restype = ScreenIter
        x.xcb_setup_roots_iterator.argtypes = [vp]
        x.xcb_query_tree.restype = Cookie
        x.xcb_query_tree.argtypes = [vp, u32]
        x.xcb_query_tree_reply.restype = vp
        x.xcb_query_tree_reply.argtypes = [vp, Cookie, vp]
        x.xcb_query_tree_children.restype = ctypes.POINTER(u32)
        x.xcb_query_tree_children.argtypes = [vp]
        x.xcb_query_tree_children_length.argtypes = [vp]
        x.xcb_intern_atom.restype = Cookie
        x.xcb_intern_atom.argtypes = [vp, ctypes.c_uint8, ctypes.c_uint16, ctypes.c_char_p]
        x.xcb_intern_atom_reply.restype = vp
        x.xcb_intern_atom_reply.argtypes = [vp, Cookie, vp]
        x.xcb_get_property.restype = Cookie
        x.xcb_get_property.argtypes = [vp, ctypes.c_uint8, u32, u32, u32, u32, u32]
        x.xcb_get_property_reply.restype = vp
        x.xcb_get_property_reply.argtypes = [vp, Cookie, vp]
        x.xcb_get_property_value.restype = ctypes.c_void_p
        x.xcb_get_property_value.argtypes = [vp]
        x.xcb_get_property_value_length.argtypes = [vp]
        x.xcb_get_window_attributes.restype = Cookie
        x.xcb_get_window_attributes.argtypes = [vp, u32]
        x.xcb_get_window_attributes_reply.restype = vp
        x.xcb_get_window_attributes_reply.argtypes = [vp, Cookie, vp]
        libc = ctypes.CDLL(None)
        libc.free.argtypes = [vp]
        self.free = libc.free
        self.conn = x.xcb_connect(None, None)
        if x.xcb_connection_has_error(self.conn):
            raise RuntimeError("cannot connect to the X server")
        self.root = x.xcb_setup_roots_iterator(x.xcb_get_setup(self.conn)).data[0]
        name = b"_NET_WM_NAME"
        r = x.xcb_intern_atom_reply(self.conn, x.xcb_intern_atom(self.conn, 0, len(name), name), None)
        self.net_wm_name = ctypes.cast(r + 8, ctypes.POINTER(u32))[0]  # reply: 8 header bytes, then the atom
        self.free(r)

    def windows(self) -> list[tuple[int, str, int]]:
        """``(window, title, map_state)`` of every child of the root (2 = viewable)."""
        x, c = self.x, self.conn
        r = x.xcb_query_tree_reply(c, x.xcb_query_tree(c, self.root), None)
        if not r:
            return []
        kids = [x.xcb_query_tree_children(r)[i] for i in range(x.xcb_query_tree_children_length(r))]
        self.free(r)
        out = []
        for w in kids:
            p = x.xcb_get_property_reply(c, x.xcb_get_property(c, 0, w, self.net_wm_name, 0, 0, 4096), None)
            title = ""
            if p:
                n = x.xcb_get_property_value_length(p)
                title = ctypes.string_at(x.xcb_get_property_value(p), n).decode("utf-8", "replace")
                self.free(p)
            a = x.xcb_get_window_attributes_reply(c, x.xcb_get_window_attributes(c, w), None)
            state = -1
            if a:
                state = ctypes.cast(a, ctypes.POINTER(ctypes.c_uint8))[26]  # map_state
                self.free(a)
            out.append((w, title, state))
        return out


def watch(signame: str, fourtle: str) -> int:
    xcb = _Xcb()
    proc = subprocess.Popen([fourtle], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    title, deadline = None, time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        mapped = [t for _w, t, s in xcb.windows() if s == 2 and "4T-LE Explorer" in t]
        if mapped:
            title = mapped[0]
            break
        time.sleep(0.2)
    if title is not None:
        time.sleep(1.0)  # let the first frames paint, as a user would look first
        proc.send_signal(getattr(signal, signame))
    try:
        out, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    print(json.dumps({"returncode": proc.returncode, "title": title, "stderr": err, "stdout": out[:2000]}))
    return 0


def report(out: str, command: list[str], timeout: float = 90) -> int:
    xcb = _Xcb()
    env = dict(os.environ, FOURTLE_WINDOW_REPORT=out)
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None and not os.path.exists(out):
        time.sleep(0.2)
    mapped = [t for _w, t, s in xcb.windows() if s == 2 and "4T-LE Explorer" in t]
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    try:
        stdout, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        stdout, err = proc.communicate()
    data = None
    if os.path.exists(out):
        with open(out, encoding="utf-8") as f:
            data = json.load(f)
    print(json.dumps({"returncode": proc.returncode, "mapped": mapped, "stderr": err, "stdout": stdout[:2000],
                      "report": data}))
    return 0


if __name__ == "__main__":
    if sys.argv[1] == "report":
        sys.exit(report(sys.argv[2], sys.argv[3:]))
    if sys.argv[1] == "window":
        sys.exit(drive_window(sys.argv[2]))
    sys.exit(watch(sys.argv[2], sys.argv[3]))
