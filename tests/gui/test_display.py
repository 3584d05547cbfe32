"""The display probe (fourtle.gui.display) and the system libraries the README installs."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from fourtle.gui import display

ROOT = Path(__file__).resolve().parents[2]


def _apt_packages(text: str) -> set[str]:
    """Every package named on an ``apt-get install`` line (continuations joined)."""
    text = text.replace("\\\n", " ")
    pkgs: set[str] = set()
    for m in re.finditer(r"apt-get install ([^\n&|;]*)", text):
        pkgs.update(w for w in m.group(1).split() if not w.startswith("-"))
    return pkgs


def _quick_start() -> str:
    readme = (ROOT / "README.md").read_text("utf-8")
    return readme[readme.index("## Quick start"):readme.index("\n## ", readme.index("## Quick start") + 5)]


@pytest.mark.parametrize("where", ["README quick start", ".ci/run"])
def test_install_lines_have_every_plugin_library_and_venv(where):
    text = _quick_start() if where.startswith("README") else (ROOT / ".ci" / "run").read_text("utf-8")
    pkgs = _apt_packages(text)
    needed = set(display.XCB_LIBRARIES.values()) | set(display.WAYLAND_LIBRARIES.values()) | {"python3-venv"}
    assert needed <= pkgs, sorted(needed - pkgs)
    if where == ".ci/run":
        assert {"xvfb", "xauth"} <= pkgs
        # python3-venv unconditionally: `python3 -m venv --help` works without it
        assert not re.search(r"venv --help.*\|\|", text)


def test_ci_runs_exactly_the_readme_test_command():
    readme_cmd = [ln for ln in _quick_start().splitlines() if "pip install -e '.[test]'" in ln]
    ci = (ROOT / ".ci" / "run").read_text("utf-8").splitlines()
    assert readme_cmd and readme_cmd[0] in ci


def _plugin_dir() -> Path:
    import PySide6

    return Path(PySide6.__file__).parent / "Qt"


@pytest.mark.skipif(shutil.which("objdump") is None and shutil.which("ldd") is None, reason="no objdump or ldd")
def test_the_library_list_covers_what_the_plugins_link():
    """Every system library libqxcb.so / libQt6XcbQpa / libqwayland.so need is in the lists (checked, not guessed)."""
    qt = _plugin_dir()
    plugins = [qt / "plugins" / "platforms" / "libqxcb.so", qt / "lib" / "libQt6XcbQpa.so.6",
               qt / "plugins" / "platforms" / "libqwayland.so"]
    needed: set[str] = set()
    for f in plugins:
        if shutil.which("objdump"):
            out = subprocess.run(["objdump", "-p", str(f)], capture_output=True, text=True, check=True).stdout
            needed |= {ln.split()[1] for ln in out.splitlines() if ln.strip().startswith("NEEDED")}
        else:
            out = subprocess.run(["ldd", str(f)], capture_output=True, text=True).stdout
            needed |= {ln.split()[0] for ln in out.splitlines() if "=>" in ln}
    ours = set(display.XCB_LIBRARIES) | set(display.WAYLAND_LIBRARIES)
    system_core = {"libc.so.6", "libm.so.6", "libstdc++.so.6", "libgcc_s.so.1", "ld-linux-x86-64.so.2",
                   "libGL.so.1", "libEGL.so.1", "libfontconfig.so.1", "libfreetype.so.6", "libdbus-1.so.3",
                   "libz.so.1", "libgthread-2.0.so.0", "libdl.so.2", "libpthread.so.0"}
    missing = {n for n in needed if not n.startswith("libQt6") and n not in ours and n not in system_core}
    assert not missing, sorted(missing)


def test_a_missing_library_names_its_debian_package(monkeypatch):
    libs = dict(display.XCB_LIBRARIES, **{"libxcb-nonesuch.so.9": "libxcb-nonesuch9"})
    monkeypatch.setattr(display, "XCB_LIBRARIES", libs)
    c = display.check_x11(":0")
    assert c.platform is None
    assert "libxcb-nonesuch.so.9" in c.reason and "sudo apt-get install libxcb-nonesuch9" in c.reason
    assert "cursor" not in c.reason  # not Qt's misleading libxcb-cursor0 text


@pytest.mark.parametrize("name, parsed", [
    (":0", ("", 0)), (":99.0", ("", 99)), ("unix:3", ("unix", 3)), ("localhost:10.0", ("localhost", 10)),
    ("host.example:2", ("host.example", 2)), ("garbage", None), (":", None), ("", None),
])
def test_parse_x_display(name, parsed):
    assert display.parse_x_display(name) == parsed


def test_choice_follows_the_environment(tmp_path):
    linux = "linux"
    assert display.choose_platform({}, linux).platform is None
    assert display.choose_platform({"QT_QPA_PLATFORM": "offscreen"}, linux).platform == "offscreen"
    assert display.choose_platform({}, "win32").platform == ""  # Qt's own choice, nothing probed
    c = display.choose_platform({"WAYLAND_DISPLAY": "w-0", "XDG_RUNTIME_DIR": str(tmp_path)}, linux)
    assert c.platform is None and "no Wayland compositor answers at WAYLAND_DISPLAY=w-0" in c.reason
    c = display.choose_platform({"WAYLAND_DISPLAY": "w-0"}, linux)
    assert c.platform is None and "XDG_RUNTIME_DIR is not set" in c.reason


def test_a_listening_wayland_socket_is_usable(tmp_path):
    import socket

    path = tmp_path / "wayland-7"
    with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
        s.bind(str(path))
        s.listen(1)
        c = display.choose_platform({"WAYLAND_DISPLAY": "wayland-7", "XDG_RUNTIME_DIR": str(tmp_path),
                                     "XDG_SESSION_TYPE": "wayland"}, "linux")
    if display.missing_libraries(display.WAYLAND_LIBRARIES):
        assert c.platform is None and "sudo apt-get install" in c.reason
    else:
        assert c.platform == "wayland"


def test_a_slow_handshake_is_not_called_a_refusal(monkeypatch):
    """An X server that takes the connection but has not answered yet (a loaded machine) is
    reported as slow, never as "refused the connection (not authorized?)"."""
    import socket

    server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    for n in range(57, 90):
        try:
            server.bind(("127.0.0.1", 6000 + n))
            break
        except OSError:
            continue
    else:
        pytest.skip("no free X TCP port")
    server.listen(1)  # accepts (the kernel does) and never says a word
    try:
        monkeypatch.setattr(display, "HANDSHAKE_TIMEOUT_S", 0.5)
        accepted, _ = display._xcb_accepts(f"127.0.0.1:{n}")
        assert accepted is None
        choice = display.check_x11(f"127.0.0.1:{n}")
        assert choice.platform is None
        assert "did not complete the connection within 0.5 s" in choice.reason
        assert "refused" not in choice.reason
    finally:
        server.close()
