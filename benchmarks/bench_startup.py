"""Start-up: how long a user waits for ``fourtle --version``, ``--help``, a headless analysis, and the
window's first paint, beside a bare PySide6 + pyqtgraph window on the same host in the same run.

Every row is a fresh process of the real console entry ``fourtle`` (the script next to this Python,
with this checkout's ``src`` first on ``PYTHONPATH``), timed from just before it is spawned:

* ``python -c pass``: the interpreter alone, the floor under every row;
* ``fourtle --version``, ``fourtle --help``, ``fourtle analyze --help``: until the process exits;
* ``fourtle analyze --preset T1``: the headless report, until the process exits;
* ``window``: ``fourtle`` (no arguments: the paper's T1, the default layout) until its first frame is
  on the screen, and ``bare``: a ``QMainWindow`` holding one pyqtgraph ``PlotWidget``, of the same
  size, until its first frame is on the screen;
* ``window: fourtle, every view drawn``: the same runs of ``fourtle`` until the frame that shows the
  views it builds after its first frame (the mesh and the strip, ``MainWindow.AFTER_FIRST_FRAME``;
  the first frame has the menus, the toolbar and the two editors with the triangle), the probe's
  ``fourtle-views-drawn`` line.

**First paint** is measured the same way in both: ``FOURTLE_STARTUP_PROBE=quit`` makes the window
install an application-wide event filter (:class:`fourtle.gui.app.FirstPaintProbe`); on the first
``Paint`` event of a widget of the window it starts a zero timer, which runs once that whole frame
(every widget, then the flush to the screen) is done, prints ``fourtle-first-paint <time.monotonic()>``
on stderr and quits.  The bare window runs the same filter (copied below, so it imports no fourtle).
``time.monotonic()`` is the system's monotonic clock, shared by this process and its children.

Where a window's time goes: with its time the probe prints the seconds of CPU the process has had,
its main thread's, and how long the main thread waited, ready, for a core (``/proc/…/schedstat``);
the rest of the main thread's wall time is what it slept (a blocking wait: the X server, a lock, a
file, a timer).  Printed as medians under the table.  (Session 11: both windows sleep ~0.03 s before
their first paint; what the clock adds to the CPU time is the wait for a core, the other processes'
load, and it grows with the CPU time.)  Each round's ratio to the bare window of the same round is
printed beside the ratio of the medians: the machine's speed swings between rounds.

The window rows run on a real X server through the xcb platform: ``DISPLAY`` if set, else a private
``Xvfb`` started here (``--display :N`` to choose).  Each window run has a fresh ``HOME`` (no saved
layout, no last session, the first-start hint already shown), as ``tools/screenshots.py`` does.

Bytecode: this host sets ``PYTHONDONTWRITEBYTECODE=1``, which would make every run compile fourtle
from source (2 s of a window start); a user's install has its ``.pyc`` files.  So the children run
with bytecode written to a private ``PYTHONPYCACHEPREFIX``, and one unmeasured run of each row
first fills it (and the file cache).

The rows are alternated (one run of each row per round), medians of ``--repeat`` rounds (default 7);
the load average (1 min) is printed beside every number.  Prints a table and writes
``benchmarks/results/bench_startup.json``.

``--against SRC`` adds the window of another checkout (its ``src``, e.g. main's before a change), run
the same way in the same rounds, so a change is measured against what it changes in one run.

    python benchmarks/bench_startup.py [--repeat 7] [--display :66] [--only window] [--against SRC]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGET_RATIO = 1.3  # the window's first paint within 1.3× the bare window's (issue 20, item 8)
#: the row of ``--against SRC``: the same window from another checkout, alternated with this one's
AGAINST = "window: fourtle (against)"

#: the bare window: PySide6 + pyqtgraph, one PlotWidget in a QMainWindow, the probe of FirstPaintProbe
BARE = r"""
import sys, time
from PySide6 import QtCore, QtWidgets
import pyqtgraph as pg

app = QtWidgets.QApplication(["bare"])
pg.setConfigOptions(antialias=False, foreground="k", background="w")
win = QtWidgets.QMainWindow()
win.setWindowTitle("bare")
plot = pg.PlotWidget()
plot.plot([0, 1, 0.05, 0], [0, 0, 0.03, 0])
win.setCentralWidget(plot)
win.resize(int(sys.argv[1]), int(sys.argv[2]))
painted = []


def cpu_accounting():  # fourtle.gui.app.cpu_accounting
    import os
    t = os.times()
    out = f"cpu={t.user + t.system:.3f}"
    try:
        with open(f"/proc/self/task/{os.getpid()}/schedstat") as f:
            run_ns, queued_ns = (int(v) for v in f.read().split()[:2])
    except (OSError, ValueError):
        return out
    return f"{out} main={run_ns / 1e9:.3f} queued={queued_ns / 1e9:.3f}"


def report():
    print(f"fourtle-first-paint {time.monotonic():.6f} {cpu_accounting()}", file=sys.stderr, flush=True)
    win.close()
    app.quit()


class Probe(QtCore.QObject):
    def eventFilter(self, obj, ev):
        if ev.type() == QtCore.QEvent.Type.Paint and not painted:
            if isinstance(obj, QtWidgets.QWidget) and obj.window() is win:
                painted.append(True)
                QtCore.QTimer.singleShot(0, report)
        return False


probe = Probe()
app.installEventFilter(probe)
win.show()
sys.exit(app.exec())
"""

#: the window's size at start on the benchmark's screen: printed by the window itself (see _window_size)
SIZE_CHILD = r"""
import os, sys, tempfile
from PySide6 import QtCore
from fourtle.gui import fit
from fourtle.gui.app import application
app = application()
from PySide6 import QtWidgets
w = QtWidgets.QWidget()
g = fit.first_geometry(fit.available(w))
print(g.width(), g.height())
"""


def load() -> float:
    return os.getloadavg()[0]


def child_env(extra: dict | None = None) -> dict:
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env["PYTHONPYCACHEPREFIX"] = PYCACHE
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), *filter(None, [os.environ.get("PYTHONPATH")])])
    env.pop("FOURTLE_STARTUP_PROBE", None)
    env.update(extra or {})
    return env


def fresh_home() -> tuple[str, dict]:
    home = tempfile.mkdtemp(prefix="fourtle-startup-")
    cfg = os.path.join(home, ".config")
    os.makedirs(os.path.join(cfg, "fourtle"))
    with open(os.path.join(cfg, "fourtle", "fourtle.conf"), "w") as f:
        f.write("[Help]\nfirstStartShown=true\n")
    return home, {"HOME": home, "XDG_CONFIG_HOME": cfg}


def timed_run(cmd: list[str], **env_extra) -> tuple[float, float, subprocess.CompletedProcess]:
    """``(time.monotonic() at spawn, seconds from spawn to exit, the process)`` of ``cmd`` in a fresh
    home (its output discarded, its standard error kept), with ``env_extra`` in its environment."""
    home, env = fresh_home()
    env.update(env_extra)
    try:
        t0 = time.monotonic()
        r = subprocess.run(cmd, env=child_env(env), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                           text=True, timeout=300)
        return t0, time.monotonic() - t0, r
    finally:
        shutil.rmtree(home, ignore_errors=True)


def run_exit(cmd: list[str]) -> float:
    """Seconds from spawn to exit of ``cmd`` (its output discarded; a failure is an error)."""
    _, t, r = timed_run(cmd)
    if r.returncode != 0:
        raise SystemExit(f"bench_startup: {' '.join(cmd)} exited {r.returncode}:\n{r.stderr}")
    return t


def accounting(line: str, wall: float) -> dict:
    """The probe's ``cpu=… main=… queued=…`` of one line, and what is left of the main thread's
    ``wall`` seconds, ``slept``: the time it waited for something other than a core."""
    acc = {k: float(v) for k, v in (w.split("=", 1) for w in line.split()[2:] if "=" in w)}
    if "main" in acc and "queued" in acc:
        acc["slept"] = wall - acc["main"] - acc["queued"]
    return acc


def run_window(cmd: list[str], display: str, tries: int = 3, **env_extra) -> tuple[float, float, float | None, dict]:
    """``(first paint s, exit s, every view drawn s or None, the CPU accounting at the first paint)``
    from spawn of ``cmd``, a window that prints the probe's lines (``env_extra`` in its environment)."""
    for attempt in range(tries):
        t0, t_exit, r = timed_run(cmd, DISPLAY=display, QT_QPA_PLATFORM="xcb", FOURTLE_STARTUP_PROBE="quit",
                                  **env_extra)
        stamps = [line for line in r.stderr.splitlines() if line.startswith("fourtle-first-paint ")]
        views = [float(line.split()[1]) for line in r.stderr.splitlines() if line.startswith("fourtle-views-drawn ")]
        if r.returncode == 0 and stamps:
            first = float(stamps[0].split()[1]) - t0
            return first, t_exit, (views[0] - t0 if views else None), accounting(stamps[0], first)
        # a loaded X server sometimes refuses one connection: fourtle then falls back to the
        # headless report (exit 0, no stamp); try again, then give up with what it said
        print(f"  (run {attempt + 1} of {' '.join(cmd[-2:])} gave no first paint, exit {r.returncode}; again)",
              file=sys.stderr)
    raise SystemExit(f"bench_startup: {' '.join(cmd)} never painted (exit {r.returncode}):\n{r.stderr}")


def _window_size(display: str) -> tuple[int, int]:
    r = subprocess.run([sys.executable, "-c", SIZE_CHILD], env=child_env({"DISPLAY": display, "QT_QPA_PLATFORM": "xcb"}),
                       capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        raise SystemExit(f"bench_startup: could not read the window size:\n{r.stderr}")
    w, h = r.stdout.split()[-2:]
    return int(w), int(h)


def main(argv: list[str] | None = None) -> int:
    global PYCACHE
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=7, help="rounds (default 7); medians over them")
    ap.add_argument("--display", default=None, help="X display for the window rows (default: $DISPLAY, "
                    "else a private Xvfb)")
    ap.add_argument("--only", choices=("cli", "window"), default=None, help="only the command rows or the window rows")
    ap.add_argument("--against", default=None, metavar="SRC",
                    help="also time the window of another checkout's src directory (e.g. main's), alternated "
                         "with this one's in the same rounds: its rows are named 'window: fourtle (against)'")
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "bench_startup.json"))
    args = ap.parse_args(argv)

    fourtle = str(Path(sys.executable).with_name("fourtle"))
    py = sys.executable
    PYCACHE = tempfile.mkdtemp(prefix="fourtle-pycache-")
    xvfb = None
    display = args.display or os.environ.get("DISPLAY")
    rows: dict[str, tuple] = {}
    if args.only in (None, "cli"):
        rows.update({
            "python -c pass": ("exit", [py, "-c", "pass"]),
            "fourtle --version": ("exit", [fourtle, "--version"]),
            "fourtle --help": ("exit", [fourtle, "--help"]),
            "fourtle analyze --help": ("exit", [fourtle, "analyze", "--help"]),
            "fourtle analyze --preset T1": ("exit", [fourtle, "analyze", "--preset", "T1"]),
        })
    try:
        if args.only in (None, "window"):
            if not display:
                if shutil.which("Xvfb") is None:
                    raise SystemExit("bench_startup: no DISPLAY and no Xvfb for the window rows")
                n = next(n for n in range(70, 99) if not Path(f"/tmp/.X11-unix/X{n}").exists())
                display = f":{n}"
                xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", "1280x800x24", "-nolisten", "tcp"],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                time.sleep(1.5)
            w, h = _window_size(display)
            if args.against:
                rows[AGAINST] = ("window", [fourtle], {"PYTHONPATH": str(Path(args.against).resolve())})
            rows["window: fourtle"] = ("window", [fourtle])
            rows["window: bare PySide6 + pyqtgraph"] = ("window", [py, "-c", BARE, str(w), str(h)])
        print(f"# bench_startup: {platform.node()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
              f"{args.repeat} rounds alternated" + (f", windows on {display} (xcb)" if display else ""))
        samples: dict[str, list] = {k: [] for k in rows}
        loads: dict[str, list] = {k: [] for k in rows}
        exits: dict[str, list] = {k: [] for k in rows}
        views: dict[str, list] = {k: [] for k in rows}  # every-view-drawn stamps of fourtle's window rows
        accts: dict[str, list] = {k: [] for k in rows}  # the CPU accounting at each first paint
        for name, (kind, cmd, *extra) in rows.items():  # unmeasured: fills the bytecode and the file cache
            run_window(cmd, display, **(extra[0] if extra else {})) if kind == "window" else run_exit(cmd)
        for _ in range(args.repeat):
            for name, (kind, cmd, *extra) in rows.items():
                l0 = load()
                if kind == "window":
                    t, t_exit, t_views, acct = run_window(cmd, display, **(extra[0] if extra else {}))
                    exits[name].append(t_exit)
                    accts[name].append(acct)
                    if t_views is not None:
                        views[name].append(t_views)
                else:
                    t = run_exit(cmd)
                samples[name].append(t)
                loads[name].append((l0 + load()) / 2)
    finally:
        if xvfb is not None:
            xvfb.terminate()
            xvfb.wait()
        shutil.rmtree(PYCACHE, ignore_errors=True)

    med = {k: statistics.median(v) for k, v in samples.items()}
    BARE_ROW = "window: bare PySide6 + pyqtgraph"
    bare = med.get(BARE_ROW)

    def paired(name: str) -> list[float]:
        """Each round's first paint of ``name`` over the bare window's in the same round."""
        return [a / b for a, b in zip(samples[name], samples[BARE_ROW])] if bare else []
    out_rows = []
    print(f"{'row':<36} {'median s':>9} {'min s':>7} {'max s':>7} {'load':>5}  note")
    for name in rows:
        note = ""
        if name.startswith("fourtle") and "python -c pass" in med:
            note = f"{med[name] - med['python -c pass']:+.3f} s over the interpreter"
        if name in ("window: fourtle", AGAINST) and bare:
            note = (f"{med[name] / bare:.2f}× the bare window (target ≤ {TARGET_RATIO}×; round by round "
                    f"median {statistics.median(paired(name)):.2f}×)")
        if exits.get(name):
            note += f"; exit after {statistics.median(exits[name]):.2f} s"
        print(f"{name:<36} {med[name]:9.3f} {min(samples[name]):7.3f} {max(samples[name]):7.3f} "
              f"{statistics.mean(loads[name]):5.1f}  {note}")
        row_views = views.get(name)
        if row_views:
            v = statistics.median(row_views)
            vnote = f"{v / bare:.2f}× the bare window's first paint" if bare else ""
            print(f"{name + ', every view drawn':<36} {v:9.3f} {min(row_views):7.3f} {max(row_views):7.3f} "
                  f"{statistics.mean(loads[name]):5.1f}  {vnote}")
        out_rows.append({"row": name, "command": rows[name][1] if name != "window: bare PySide6 + pyqtgraph"
                         else ["python", "-c", "<BARE>", *rows[name][1][3:]],
                         "kind": "first paint" if rows[name][0] == "window" else "exit",
                         "median_s": med[name], "min_s": min(samples[name]), "max_s": max(samples[name]),
                         "samples_s": samples[name], "load": statistics.mean(loads[name]),
                         "exit_median_s": statistics.median(exits[name]) if exits.get(name) else None,
                         **({"pythonpath": rows[name][2]["PYTHONPATH"]} if len(rows[name]) > 2 else {}),
                         **({"every_view_drawn": {"median_s": statistics.median(row_views), "min_s": min(row_views),
                                                  "max_s": max(row_views), "samples_s": row_views,
                                                  "ratio_to_bare": statistics.median(row_views) / bare if bare else None}}
                            if row_views else {})})
    window_rows = [n for n in rows if accts.get(n) and all("slept" in a for a in accts[n])]
    if window_rows:
        # where the main thread's time to the first paint went: its work, its wait for a core (the
        # load of other processes) and its sleep (waiting on the X server, a lock, a file, a timer)
        print("# to the first paint, medians s: the process's CPU (every thread), the main thread's, its wait "
              "for a core, its sleep (wall - main - queued)")
        for name in window_rows:
            a = accts[name]
            cols = "  ".join(f"{k} {statistics.median(x[k] for x in a):.3f}" for k in ("cpu", "main", "queued", "slept"))
            ratio = ""
            if name != BARE_ROW and BARE_ROW in window_rows:
                ratio = (f"  (main thread's CPU {statistics.median(x['main'] for x in a) / statistics.median(x['main'] for x in accts[BARE_ROW]):.2f}×"
                         f" the bare window's)")
            print(f"  {name:<34} {cols}{ratio}")
        for row in out_rows:
            if row["row"] in window_rows:
                row["accounting"] = accts[row["row"]]
                if row["row"] != BARE_ROW and bare:
                    row["paired_ratios"] = paired(row["row"])
    result = {"host": platform.node(), "cores": os.cpu_count(), "python": platform.python_version(),
              "rounds": args.repeat, "display": display, "rows": out_rows}
    if "window: fourtle" in med and bare:
        result["window_ratio"] = med["window: fourtle"] / bare
        result["window_ratio_paired_median"] = statistics.median(paired("window: fourtle"))
        result["target_ratio"] = TARGET_RATIO
        v = views.get("window: fourtle")
        if v:
            result["every_view_drawn"] = {"median_s": statistics.median(v), "min_s": min(v), "max_s": max(v),
                                          "samples_s": v, "ratio_to_bare": statistics.median(v) / bare}
    Path(args.json).parent.mkdir(parents=True, exist_ok=True)
    Path(args.json).write_text(json.dumps(result, indent=1) + "\n")
    print(f"# wrote {args.json}")
    return 0


PYCACHE = ""

if __name__ == "__main__":
    sys.exit(main())
