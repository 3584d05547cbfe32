"""Screenshots of the real window on a real X server, as a user's desktop shows it.

    python tools/screenshots.py --size 1280x800 -o window.png -- --preset T2
    python tools/screenshots.py --size 1920x1080 -o mesh.png -- src/fourtle/resources/meshes/hole.msh

Starts Xvfb (Debian's ``xvfb``) at the given size on a free display, runs the console entry
``fourtle`` next to this Python (the venv's) with the xcb platform, a fresh HOME (no saved layout,
no last session) and the arguments after ``--``, waits until its window is mapped and then
``--settle`` seconds for the views and background jobs, grabs the whole screen with ImageMagick's
``import`` and quits the window with SIGTERM (which fourtle handles as File > Quit).  No window
manager: the window sits where Qt puts it, as on a bare X server.  Exit status 0 only when the
picture was written and fourtle exited 0.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _free_display() -> int:
    for n in range(40, 99):
        if not Path(f"/tmp/.X11-unix/X{n}").exists() and not Path(f"/tmp/.X{n}-lock").exists():
            return n
    raise SystemExit("screenshots: no free X display number in :40 … :98")


def _window_mapped(env: dict) -> bool:
    r = subprocess.run(["xdotool", "search", "--onlyvisible", "--name", "fourtle"], env=env,
                       capture_output=True, text=True)
    return r.returncode == 0 and r.stdout.strip() != ""


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if "--" in argv:
        i = argv.index("--")
        own, app_args = argv[:i], argv[i + 1:]
    else:
        own, app_args = argv, []
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--size", default="1280x800", help="screen size WxH (default 1280x800)")
    p.add_argument("-o", "--output", required=True, help="PNG to write")
    p.add_argument("--settle", type=float, default=4.0, help="seconds to wait after the window maps")
    p.add_argument("--timeout", type=float, default=60.0, help="seconds to wait for the window")
    args = p.parse_args(own)
    for tool in ("Xvfb", "import", "xdotool"):
        if shutil.which(tool) is None:
            raise SystemExit(f"screenshots: {tool} is not installed (apt-get install xvfb imagemagick xdotool)")
    fourtle = Path(sys.executable).with_name("fourtle")
    n = _free_display()
    xvfb = subprocess.Popen(["Xvfb", f":{n}", "-screen", "0", f"{args.size}x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    home = tempfile.mkdtemp(prefix="fourtle-shot-")
    env = dict(os.environ, DISPLAY=f":{n}", QT_QPA_PLATFORM="xcb", HOME=home,
               XDG_CONFIG_HOME=os.path.join(home, ".config"))
    # a fresh HOME is a first start: its one-time hint is not what the picture is of
    os.makedirs(os.path.join(home, ".config", "fourtle"))
    with open(os.path.join(home, ".config", "fourtle", "fourtle.conf"), "w") as f:
        f.write("[Help]\nfirstStartShown=true\n")
    app = None
    try:
        time.sleep(1.0)
        app = subprocess.Popen([str(fourtle), *app_args], env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
        t0 = time.monotonic()
        while not _window_mapped(env):
            if app.poll() is not None:
                print(f"screenshots: fourtle exited {app.returncode} before its window showed:\n"
                      f"{app.stderr.read()}", file=sys.stderr)
                return 1
            if time.monotonic() - t0 > args.timeout:
                print("screenshots: the window never showed", file=sys.stderr)
                return 1
            time.sleep(0.2)
        time.sleep(args.settle)
        subprocess.run(["import", "-window", "root", args.output], env=env, check=True)
        app.send_signal(signal.SIGTERM)
        try:
            out, err = app.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            app.kill()
            out, err = app.communicate()
        if err.strip():
            print(err.strip(), file=sys.stderr)
        print(f"{args.output}: {args.size}, fourtle exit {app.returncode}")
        return 0 if app.returncode == 0 else 1
    finally:
        if app is not None and app.poll() is None:
            app.kill()
        xvfb.terminate()
        xvfb.wait()
        shutil.rmtree(home, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
