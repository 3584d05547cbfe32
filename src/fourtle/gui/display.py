"""Is there a screen the window can open on?  Decided before Qt is loaded.

Qt aborts the process (status 134) when its platform plugin cannot start: no X server behind
``DISPLAY``, a ``WAYLAND_DISPLAY`` without a compositor, an X server refusing the connection, or
a system library of the xcb plugin missing -- and for the last it names ``libxcb-cursor0``
whatever is really missing.  :func:`choose_platform` checks each of these the way the plugin
will (the same libraries, the same connection) and either names the platform to use or says in
one sentence why there is no screen, so ``fourtle`` can fall back to its headless output.

This module imports no Qt.
"""

from __future__ import annotations

import ctypes
import os
import re
import socket
import sys
import tempfile
import threading
from dataclasses import dataclass

#: the system libraries Qt's xcb platform plugin (``libqxcb.so``, ``libQt6XcbQpa.so.6``) loads,
#: from ``ldd``/``objdump -p`` on PySide6-Essentials 6.12, and the Debian/Ubuntu package of each
XCB_LIBRARIES = {
    "libxcb.so.1": "libxcb1",
    "libX11.so.6": "libx11-6",
    "libX11-xcb.so.1": "libx11-xcb1",
    "libxcb-cursor.so.0": "libxcb-cursor0",
    "libxcb-icccm.so.4": "libxcb-icccm4",
    "libxcb-image.so.0": "libxcb-image0",
    "libxcb-keysyms.so.1": "libxcb-keysyms1",
    "libxcb-randr.so.0": "libxcb-randr0",
    "libxcb-render.so.0": "libxcb-render0",
    "libxcb-render-util.so.0": "libxcb-render-util0",
    "libxcb-shape.so.0": "libxcb-shape0",
    "libxcb-shm.so.0": "libxcb-shm0",
    "libxcb-sync.so.1": "libxcb-sync1",
    "libxcb-util.so.1": "libxcb-util1",
    "libxcb-xfixes.so.0": "libxcb-xfixes0",
    "libxcb-xkb.so.1": "libxcb-xkb1",
    "libxcb-glx.so.0": "libxcb-glx0",
    "libxkbcommon.so.0": "libxkbcommon0",
    "libxkbcommon-x11.so.0": "libxkbcommon-x11-0",
    "libglib-2.0.so.0": "libglib2.0-0",
}

#: the same for the Wayland plugin (``libqwayland.so``)
WAYLAND_LIBRARIES = {
    "libwayland-client.so.0": "libwayland-client0",
    "libwayland-cursor.so.0": "libwayland-cursor0",
    "libwayland-egl.so.1": "libwayland-egl1",
    "libxkbcommon.so.0": "libxkbcommon0",
}

#: seconds to wait for a display server to answer before calling it unusable
TIMEOUT_S = 5.0
#: seconds the X connection handshake may take: on a loaded machine libxcb's handshake with a
#: healthy local Xvfb took over 5 s, and the window fell back to the headless analysis
HANDSHAKE_TIMEOUT_S = 30.0


@dataclass(frozen=True)
class Choice:
    """``platform``: the ``QT_QPA_PLATFORM`` to use (``""``: Qt's own choice, on Windows and
    macOS), or ``None`` with ``reason`` saying why there is no usable screen."""

    platform: str | None
    reason: str = ""


def missing_libraries(libraries: dict[str, str]) -> list[str]:
    """The sonames among ``libraries`` the dynamic loader cannot load."""
    missing = []
    for soname in libraries:
        try:
            ctypes.CDLL(soname)
        except OSError:
            missing.append(soname)
    return missing


def _missing_reason(kind: str, missing: list[str], libraries: dict[str, str]) -> str:
    packages = " ".join(dict.fromkeys(libraries[m] for m in missing))
    return (f"the {kind} display needs system libraries that are missing ({', '.join(missing)}); "
            f"install them with `sudo apt-get install {packages}`")


# ================================================================================ X11
def parse_x_display(name: str) -> tuple[str, int] | None:
    """``(host, display number)`` of an X display name ``[host]:N[.S]``; ``None`` if malformed."""
    m = re.fullmatch(r"(?:(?P<proto>[A-Za-z]+)/)?(?P<host>[^:]*?):(?P<tcp>:)?(?P<n>\d+)(?:\.\d+)?", name)
    if not m:
        return None
    return m.group("host"), int(m.group("n"))


def _reachable_x(host: str, number: int) -> bool:
    """Something listens where Xlib would connect (a local socket, or TCP port 6000 + N)."""
    if host in ("", "unix"):
        path = f"/tmp/.X11-unix/X{number}"
        addresses = [path]
        if sys.platform.startswith("linux"):
            addresses.insert(0, "\0" + path)  # X servers on Linux listen on the abstract name too
        for addr in addresses:
            with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
                s.settimeout(TIMEOUT_S)
                try:
                    s.connect(addr)
                    return True
                except OSError:
                    continue
        if host == "unix":
            return False
        host = "localhost"  # Xlib tries TCP when the local socket fails
    try:
        with socket.create_connection((host, 6000 + number), timeout=TIMEOUT_S):
            return True
    except OSError:
        return False


def _xcb_accepts(display: str, timeout: float | None = None) -> tuple[bool | None, str]:
    """Whether the X server completes the connection handshake (authorization included), and
    what it said when it refused; ``None`` when it did not answer within ``timeout`` seconds
    (:data:`HANDSHAKE_TIMEOUT_S`).

    libxcb itself does it, as Qt's plugin will; in a thread, so a server that accepts the socket
    and never answers cannot hang the start.
    """
    try:
        xcb = ctypes.CDLL("libxcb.so.1")
    except OSError:
        return False, ""
    xcb.xcb_connect.restype = ctypes.c_void_p
    xcb.xcb_connect.argtypes = [ctypes.c_char_p, ctypes.c_void_p]
    xcb.xcb_connection_has_error.argtypes = [ctypes.c_void_p]
    xcb.xcb_disconnect.argtypes = [ctypes.c_void_p]
    result: list[int] = []

    def connect() -> None:
        conn = xcb.xcb_connect(display.encode(), None)
        try:
            result.append(xcb.xcb_connection_has_error(conn) if conn else 1)
        finally:
            if conn:
                xcb.xcb_disconnect(conn)

    # libxcb writes the server's refusal ("Authorization required, …") to fd 2 itself: keep it
    # for the message instead of letting it make a second line
    with tempfile.TemporaryFile() as said:
        saved = os.dup(2)
        try:
            sys.stderr.flush()
            os.dup2(said.fileno(), 2)
            t = threading.Thread(target=connect, name="fourtle-x-probe", daemon=True)
            t.start()
            t.join(HANDSHAKE_TIMEOUT_S if timeout is None else timeout)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        said.seek(0)
        words = said.read(500).decode("utf-8", "replace").split()
    if not result:
        return None, ""
    return result[0] == 0, " ".join(words)


def check_x11(display: str | None) -> Choice:
    """``Choice("xcb")`` if the X server at ``display`` takes a connection, else the reason."""
    if not display:
        return Choice(None, "DISPLAY is not set")
    missing = missing_libraries(XCB_LIBRARIES)
    if missing:
        return Choice(None, _missing_reason("X11", missing, XCB_LIBRARIES))
    parsed = parse_x_display(display)
    if parsed is None:
        return Choice(None, f"DISPLAY={display} is not an X display name")
    if not _reachable_x(*parsed):
        return Choice(None, f"no X server answers at DISPLAY={display}")
    accepted, said = _xcb_accepts(display)
    if accepted is None:
        return Choice(None, f"the X server at DISPLAY={display} did not complete the connection "
                            f"within {HANDSHAKE_TIMEOUT_S:g} s")
    if not accepted:
        said = said.rstrip(".") or "not authorized? see `xauth list`"
        return Choice(None, f"the X server at DISPLAY={display} refused the connection ({said})")
    return Choice("xcb")


# ================================================================================ Wayland
def wayland_socket(name: str | None, runtime_dir: str | None) -> str | None:
    """Where a Wayland client connects for ``WAYLAND_DISPLAY=name``."""
    if not name:
        return None
    if os.path.isabs(name):
        return name
    if not runtime_dir:
        return None
    return os.path.join(runtime_dir, name)


def check_wayland(name: str | None, runtime_dir: str | None) -> Choice:
    """``Choice("wayland")`` if a compositor listens on the socket, else the reason."""
    if not name:
        return Choice(None, "WAYLAND_DISPLAY is not set")
    path = wayland_socket(name, runtime_dir)
    if path is None:
        return Choice(None, f"WAYLAND_DISPLAY={name} but XDG_RUNTIME_DIR is not set")
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
        s.settimeout(TIMEOUT_S)
        try:
            s.connect(path)
        except OSError:
            return Choice(None, f"no Wayland compositor answers at WAYLAND_DISPLAY={name}")
    missing = missing_libraries(WAYLAND_LIBRARIES)
    if missing:
        return Choice(None, _missing_reason("Wayland", missing, WAYLAND_LIBRARIES))
    return Choice("wayland")


# ================================================================================ the choice
#: platforms that need no display server: the user asked for them, so they get them
_HEADLESS_PLATFORMS = ("offscreen", "minimal", "vnc", "eglfs", "linuxfb", "vkkhrdisplay")


def choose_platform(environ: os._Environ | dict | None = None, platform: str | None = None) -> Choice:
    """The Qt platform the window should use here, or why there is no usable screen.

    A ``QT_QPA_PLATFORM`` the user set is checked (``xcb``, ``wayland``) or obeyed (others);
    otherwise Wayland is used in a Wayland session, X11 where an X server answers, Wayland if
    only a compositor answers.
    """
    env = os.environ if environ is None else environ
    plat = sys.platform if platform is None else platform
    if not plat.startswith(("linux", "freebsd", "openbsd", "netbsd")):
        return Choice(env.get("QT_QPA_PLATFORM") or "")  # Qt's native platform; nothing to probe
    display, wl, runtime = env.get("DISPLAY"), env.get("WAYLAND_DISPLAY"), env.get("XDG_RUNTIME_DIR")
    asked = (env.get("QT_QPA_PLATFORM") or "").strip()
    if asked:
        first = asked.split(";")[0].split(":")[0].strip().lower()
        if first == "xcb":
            return check_x11(display)
        if first.startswith("wayland"):
            return check_wayland(wl, runtime)
        return Choice(asked)
    if not display and not wl:
        return Choice(None, "no screen found (DISPLAY and WAYLAND_DISPLAY are not set)")
    wayland = check_wayland(wl, runtime) if wl else None
    if wayland is not None and wayland.platform and env.get("XDG_SESSION_TYPE") == "wayland":
        return wayland
    x11 = check_x11(display) if display else None
    if x11 is not None and x11.platform:
        return x11
    if wayland is not None and wayland.platform:
        return wayland
    reasons = [c.reason for c in (x11, wayland) if c is not None]
    return Choice(None, "; ".join(reasons))
