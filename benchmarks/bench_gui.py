"""How fast the window follows a dragged vertex, and how fast it first appears.

For levels 4, 6 and 8: the time from one vertex move (``Document.drag_to``, the editor's call
during a mouse drag) to every view repainted (the event queue drained, which lays out and paints what changed, then
every visible widget that did not paint yet repainted too, offscreen), median and 95th
percentile over 200 moves; a move that leaves a plot unpainted is an error.  The document's
frame throttle is off, so every move is analysed and drawn; the views degrade during the drag
as they do for a user, and the table says how.  Then the time from launching a fresh Python process to
the window's first paint.  Prints a table and writes ``benchmarks/results/bench_gui.json``.

    QT_QPA_PLATFORM=offscreen python benchmarks/bench_gui.py [--moves 200] [--launches 3]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

TARGETS_MS = {4: None, 6: 16.0, 8: 50.0}
FIRST_PAINT_TARGET_S = 1.5

_CHILD = r"""
import time, os, sys, tempfile
t_import = time.perf_counter()
from fourtle.gui.app import application
from fourtle.gui.launch import build_window
from PySide6 import QtCore
app = application()
settings = QtCore.QSettings(os.path.join(tempfile.mkdtemp(), "f.ini"), QtCore.QSettings.Format.IniFormat)
win = build_window(settings=settings)

class FirstPaint(QtCore.QObject):
    def eventFilter(self, obj, ev):
        if ev.type() == QtCore.QEvent.Type.Paint:
            # children paint in the same cycle; report when the loop is back
            QtCore.QTimer.singleShot(0, self.done)
            obj.removeEventFilter(self)
        return False
    def done(self):
        print("painted", flush=True)
        app.quit()

f = FirstPaint()
win.installEventFilter(f)
win.resize(1600, 1000)
win.show()
app.exec()
"""


def percentile(xs, q):
    s = sorted(xs)
    k = (len(s) - 1) * q
    lo, hi = math.floor(k), math.ceil(k)
    return s[lo] + (s[hi] - s[lo]) * (k - lo)


class _PaintLog:
    """Which widgets received a paint event since :meth:`clear`."""

    def __init__(self, widgets):
        from PySide6 import QtCore

        painted = self.painted = set()

        class Filter(QtCore.QObject):
            def eventFilter(self, obj, ev):  # noqa: N802
                if ev.type() == QtCore.QEvent.Type.Paint:
                    painted.add(id(obj))
                return False

        self._filter = Filter()
        self.widgets = list(widgets)
        for w in self.widgets:
            w.installEventFilter(self._filter)

    def clear(self) -> None:
        self.painted.clear()

    def unpainted(self) -> list:
        return [w for w in self.widgets if id(w) not in self.painted]

    def remove(self) -> None:
        for w in self.widgets:
            w.removeEventFilter(self._filter)


def bench_moves(levels, moves):
    from PySide6 import QtCore, QtWidgets

    from fourtle import preset
    from fourtle.gui.app import application
    from fourtle.gui.document import Document
    from fourtle.gui.main_window import MainWindow
    from fourtle.gui.views import mesh_view

    app = application()
    tmp = tempfile.mkdtemp()
    settings = QtCore.QSettings(os.path.join(tmp, "f.ini"), QtCore.QSettings.Format.IniFormat)
    doc = Document(preset("T1"), level=4, throttle_ms=0)
    win = MainWindow(doc, settings)
    win.resize(1600, 1000)
    win.show()
    for _ in range(5):
        app.processEvents()
    rows = []
    x0, y0 = doc.triangle.vertices[2]
    for level in levels:
        doc.set_level(level)
        app.processEvents()
        win.repaint()
        # widgets with something on screen (a frame covered by its viewport never paints)
        widgets = [w for w in win.findChildren(QtWidgets.QWidget)
                   if w.isVisible() and not w.visibleRegion().isEmpty()]
        log = _PaintLog(widgets)
        plots = [getattr(win, n).plot.viewport() for n in
                 ("editor", "mesh_view", "strip_view", "evolution_view", "counts_panel")]
        times = []
        app_times = []  # move -> event queue drained: what the application itself repaints
        app_views = []  # how many of the five view plots the application repainted by then
        forced = []
        doc.begin_drag(2)
        for i in range(moves + 10):
            # a small circle around the apex: T1 stays obtuse with K near 15
            th = 2 * math.pi * i / 50
            p = (x0 + 0.004 * math.cos(th), y0 + 0.004 * math.sin(th))
            log.clear()
            t0 = time.perf_counter()
            doc.drag_to(2, p)
            app.processEvents()  # what the event loop does: lay out, paint what changed
            t_app = time.perf_counter()
            views_painted = sum(id(vp) in log.painted for vp in plots)
            # then every widget that did not paint yet paints too (QWidget.repaint() on the
            # window would skip its opaque children, the plots among them)
            rest = log.unpainted()
            for w in rest:
                w.update()
            app.processEvents()
            t1 = time.perf_counter()
            if log.unpainted() or any(id(vp) not in log.painted for vp in plots):
                raise RuntimeError(f"level {level}: a move left widgets unpainted: "
                                   + ", ".join(f"{type(w).__name__} {w.objectName()!r} {w.size().toTuple()}" for w in log.unpainted()))
            if i >= 10:  # the first moves warm caches (fonts, paths)
                times.append((t1 - t0) * 1000)
                app_times.append((t_app - t0) * 1000)
                app_views.append(views_painted)
                forced.append(len(rest))
        log.remove()
        drawn = win.mesh_view.drawn_level
        doc.end_drag()
        t0 = time.perf_counter()
        app.processEvents()
        win.repaint()
        settle = (time.perf_counter() - t0) * 1000
        rows.append({
            "level": level, "moves": moves, "drawn_level_during_drag": drawn,
            "median_ms": statistics.median(times), "p95_ms": percentile(times, 0.95),
            "max_ms": max(times), "final_redraw_ms": settle,
            "app_median_ms": statistics.median(app_times), "app_p95_ms": percentile(app_times, 0.95),
            "app_views_repainted_min": min(app_views), "widgets": len(widgets),
            "widgets_repainted_by_the_app_median": len(widgets) - statistics.median(forced), "target_p95_ms": TARGETS_MS.get(level),
        })
    win.close()
    config = {"DRAG_LEVEL": mesh_view.DRAG_LEVEL, "MAX_DRAWN_LEVEL": mesh_view.MAX_DRAWN_LEVEL,
              "painted_every_move": "every visible widget", "degraded_during_drag": _degraded()}
    return rows, config


def _degraded() -> list[str]:
    """What the window draws differently while a vertex is dragged, from the views' settings."""
    from fourtle.gui.views import counts_panel, mesh_view

    out = [f"mesh drawn at level {mesh_view.DRAG_LEVEL} at most, without face outlines "
           f"(the chosen level when the drag ends)"]
    if hasattr(mesh_view, "RATIO_SLACK"):
        out.append(f"a flat triangle's vertical stretch in the mesh view kept while within "
                   f"{mesh_view.RATIO_SLACK:.0%} of the exact one")
    if hasattr(counts_panel, "DRAG_INTERVAL_MS"):
        out.append(f"counts table and fractions plot rebuilt at most every "
                   f"{counts_panel.DRAG_INTERVAL_MS} ms when K changes")
    from fourtle.gui.views import strip_view
    if hasattr(strip_view, "DRAG_LINE_WIDTH"):
        out.append(f"strip outlines and lines r, s {strip_view.DRAG_LINE_WIDTH:g} px wide "
                   f"({strip_view.LINE_WIDTH:g} px when the drag ends)")
    out.append("the shape atlas, hidden behind the evolution tab, moves its orbit only when shown")
    out.append("views keep their zoom while the picture fits; bounds table columns fitted at the end")
    return out


def bench_launch(n):
    out = []
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    for _ in range(n):
        t0 = time.perf_counter()
        p = subprocess.Popen([sys.executable, "-c", _CHILD], stdout=subprocess.PIPE, text=True, env=env)
        line = p.stdout.readline()
        t1 = time.perf_counter()
        p.wait(timeout=30)
        if line.strip() != "painted":
            raise RuntimeError("the window did not report its first paint")
        out.append(t1 - t0)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moves", type=int, default=200)
    ap.add_argument("--launches", type=int, default=3)
    ap.add_argument("--levels", type=int, nargs="+", default=[4, 6, 8])
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "bench_gui.json"))
    args = ap.parse_args(argv)
    rows, config = bench_moves(args.levels, args.moves)
    launches = bench_launch(args.launches)
    print(f"vertex move -> every view repainted (offscreen, T1, {args.moves} moves, 1600x1000 window, "
          f"every visible widget painted per move, throttle off)")
    print("degraded during a drag: " + "; ".join(config["degraded_during_drag"]))
    print(f"{'level':>5}  {'drawn':>5}  {'median ms':>9}  {'p95 ms':>7}  {'max ms':>7}  {'target p95':>10}  "
          f"{'after drag ms':>13}")
    for r in rows:
        tgt = f"< {r['target_p95_ms']:g}" if r["target_p95_ms"] else "—"
        ok = "" if not r["target_p95_ms"] else (" ok" if r["p95_ms"] < r["target_p95_ms"] else " MISSED")
        print(f"{r['level']:>5}  {r['drawn_level_during_drag']:>5}  {r['median_ms']:>9.2f}  {r['p95_ms']:>7.2f}  "
              f"{r['max_ms']:>7.2f}  {tgt:>10}{ok}  {r['final_redraw_ms']:>13.1f}")
    print("as the application repaints (move -> event queue drained: the widgets whose content "
          "changed repaint, unchanged ones such as the menu bar do not):")
    print(f"{'level':>5}  {'median ms':>9}  {'p95 ms':>7}  {'views repainted (of 5), fewest':>31}")
    for r in rows:
        print(f"{r['level']:>5}  {r['app_median_ms']:>9.2f}  {r['app_p95_ms']:>7.2f}  {r['app_views_repainted_min']:>31}")
    med = statistics.median(launches)
    print(f"launch -> first painted window: median {med:.2f} s over {len(launches)} "
          f"({', '.join(f'{x:.2f}' for x in launches)}), target < {FIRST_PAINT_TARGET_S} s"
          f"{' ok' if med < FIRST_PAINT_TARGET_S else ' MISSED'}")
    result = {
        "moves": rows, "config": config,
        "first_paint_s": {"runs": launches, "median": med, "target": FIRST_PAINT_TARGET_S},
        "machine": {"python": sys.version.split()[0], "platform": platform.platform(),
                    "qpa": os.environ.get("QT_QPA_PLATFORM")},
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
