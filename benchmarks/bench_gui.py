"""How fast the window follows a dragged vertex, at small and large K, and how fast it first appears.

Drag rows: the apex of a triangle moves on a small circle (``Document.drag_to``, the editor's call
during a mouse drag), 1920×1080 window (the docks side by side, so the editor, mesh, strip,
evolution and counts are all on screen and all repaint; a smaller window tabs them), offscreen, the document's frame throttle off so every move
is analysed and drawn.  Two measures per move, median and 95th percentile:

* **app**: move → event queue drained, i.e. what the application itself repaints (the widgets
  whose content changed); this is the measure of the targets;
* **cpu**: the process CPU time (``time.process_time``) of the same span as *app*: on a shared
  machine the wall time includes waiting for a core, the CPU time does not, so before/after
  comparisons under load read this column (the targets are on the wall time *app*);
* **all**: then every visible widget that did not paint yet repainted too (a move that leaves one
  of the five view plots unpainted is an error).

Rows ``K`` are T1 (K = 15), a needle with K ≈ 1 000 and one with K ≈ 20 000 at level 6; rows
``mesh`` are T1 at levels 6, 9 and 12 (what the mesh view draws during the drag is in the table).
Then loading the K ≈ 20 000 shape, an undo/redo of it at level 9, and the launch → first paint
time of a fresh process.  The views degrade during the drag as they do for a user; their captions
say how.  The tables (bounds, counts, Table 2) wait for the pointer to rest (``items.REST_MS``)
or the drag to end, which a bench drag never does: they are marked stale (listed per row).  Prints a table and writes ``benchmarks/results/bench_gui.json``.

    QT_QPA_PLATFORM=offscreen python benchmarks/bench_gui.py [--moves 120] [--launches 3]
        [--profile NAME]   # cProfile the drag of one row (e.g. K20000) and print the top functions

Rows ``mesh1m`` (``--mesh-rows``, alone: ``--rows`` with no names and ``--launches 0`` skip the rest): a
1 M-element mesh in the Mesh workspace (Triangle, unit square, area 1.55e-6, made once in
``--mesh-cache`` as benchmarks/bench_scale.py does; or ``--mesh-file``), 1600x1000 window:
opening it (the worker's seconds, the GUI thread's longest stall meanwhile, the first picture),
then per event, p50/p95/max over ``--mesh-moves``: a pan (1 % of the view), a zoom (×0.97 / ×1.03
about the centre), each the event → queue drained (the view painted), a pick (the element under a
point: ``element_at``) and a pick shown (pick, highlight, caption, plot repainted), and the level
change 0 → 1 → 0 (the GUI thread's longest stall, and seconds until the new colours are drawn).
A GUI thread stall is the longest gap between the ticks of a 1 ms timer: what a user feels; cpu is
the GUI thread's own CPU time (``time.thread_time``) of the event, which waiting for a core (a
loaded machine) and the worker thread do not count.

    QT_QPA_PLATFORM=offscreen python benchmarks/bench_gui.py --mesh-rows --rows --launches 0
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

FIRST_PAINT_TARGET_S = 1.5

#: name -> (vertices or preset, level, relative radius of the apex circle, target p95 ms (app))
ROWS = {
    "K15": ("T1", 6, None, 25.0),
    "K1000": ([(0.0, 0.0), (1.0, 0.0), (1 / 2000, 1 / 2000)], 6, 0.01, 25.0),
    "K20000": ([(0.0, 0.0), (1.0, 0.0), (1 / 40000, 1 / 40000)], 6, 0.005, 100.0),
    "mesh6": ("T1", 6, None, 25.0),
    "mesh9": ("T1", 9, None, 25.0),
    "mesh12": ("T1", 12, None, 25.0),
}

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


def _triangle(spec):
    from fourtle import Triangle, preset

    return preset(spec) if isinstance(spec, str) else Triangle.from_vertices(spec)


def _window():
    from PySide6 import QtCore

    from fourtle.gui.app import application
    from fourtle.gui.document import Document
    from fourtle.gui.main_window import MainWindow

    app = application()
    settings = QtCore.QSettings(os.path.join(tempfile.mkdtemp(), "f.ini"), QtCore.QSettings.Format.IniFormat)
    doc = Document(_triangle("T1"), level=6, throttle_ms=0)
    win = MainWindow(doc, settings)
    win.resize(1920, 1080)  # side by side: every view of the row on screen (issue 16's compact tabs below 1800x960)
    win.show()
    for _ in range(5):
        app.processEvents()
    return app, doc, win


def _plain(widget) -> str:
    from PySide6 import QtGui

    d = QtGui.QTextDocument()
    d.setHtml(widget.text())
    return " ".join(d.toPlainText().split())


def drag_circle(doc, radius):
    """The apex's path of a drag row: move ``i`` puts vertex C at this point of a small circle
    round where it starts (``radius`` relative to its height; T1's 0.004 when None)."""
    x0, y0 = doc.triangle.vertices[2]
    r = 0.004 if radius is None else radius * y0

    def point(i: int) -> tuple[float, float]:
        th = 2 * math.pi * i / 50
        return (x0 + r * math.cos(th), y0 + r * math.sin(th))

    return point


def bench_drag(app, doc, win, name, moves, profile=None):
    from PySide6 import QtWidgets

    spec, level, radius, target = ROWS[name]
    doc.set_triangle(_triangle(spec))
    doc.set_level(level)
    app.processEvents()
    win.repaint()
    app.processEvents()
    widgets = [w for w in win.findChildren(QtWidgets.QWidget)
               if w.isVisible() and not w.visibleRegion().isEmpty()]
    log = _PaintLog(widgets)
    plots = [getattr(win, n).plot.viewport() for n in
             ("editor", "mesh_view", "strip_view", "evolution_view", "counts_panel")]
    point = drag_circle(doc, radius)
    times, app_times, app_views, Ks, cpu_times = [], [], [], [], []
    captions = {}
    prof = None
    if profile:
        import cProfile

        prof = cProfile.Profile()
    doc.begin_drag(2)
    for i in range(moves + 10):
        p = point(i)
        log.clear()
        if prof is not None and i >= 10:
            prof.enable()
        t0, c0 = time.perf_counter(), time.process_time()
        doc.drag_to(2, p)
        app.processEvents()  # what the event loop does: lay out, paint what changed
        t_app, c_app = time.perf_counter(), time.process_time()
        if prof is not None:
            prof.disable()
        views_painted = sum(id(vp) in log.painted for vp in plots)
        rest = log.unpainted()
        for w in rest:
            w.update()
        app.processEvents()
        t1 = time.perf_counter()
        if log.unpainted() or any(id(vp) not in log.painted for vp in plots):
            raise RuntimeError(f"{name}: a move left widgets unpainted: " + ", ".join(
                f"{type(w).__name__} {w.objectName()!r}" for w in log.unpainted()))
        if i >= 10:  # the first moves warm caches (fonts, paths)
            times.append((t1 - t0) * 1000)
            app_times.append((t_app - t0) * 1000)
            cpu_times.append((c_app - c0) * 1000)
            app_views.append(views_painted)
            Ks.append(doc.analysis.K)
    captions = _captions(win)
    stale = {name: bool(getattr(getattr(win, name), attr, False)) for name, attr in
             (("bounds_panel", "table_stale"), ("counts_panel", "pending"), ("sequence_panel", "table_stale"))}
    log.remove()
    drawn = getattr(win.mesh_view, "drawn_level", None)
    doc.end_drag()
    t0 = time.perf_counter()
    app.processEvents()
    win.repaint()
    settle = (time.perf_counter() - t0) * 1000
    if prof is not None:
        import pstats

        print(f"--- profile of {name}: {moves} moves, drag_to + processEvents ---")
        pstats.Stats(prof).sort_stats("cumulative").print_stats(40)
    p95 = percentile(app_times, 0.95)
    return {
        "name": name, "level": level, "K_min": min(Ks), "K_max": max(Ks), "moves": moves,
        "mesh_drawn_level_during_drag": drawn,
        "app_median_ms": statistics.median(app_times), "app_p95_ms": p95,
        "cpu_median_ms": statistics.median(cpu_times), "cpu_p95_ms": percentile(cpu_times, 0.95),
        "all_median_ms": statistics.median(times), "all_p95_ms": percentile(times, 0.95),
        "max_ms": max(app_times), "after_drag_ms": settle, "target_p95_ms": target,
        "meets_target": p95 < target, "app_views_repainted_min": min(app_views),
        "captions_during_drag": captions, "stale_during_drag": stale,
        "load_1min": os.getloadavg()[0],  # the machine's load as the row ended (a shared machine)
    }


def _captions(win) -> dict:
    out = {}
    for name in ("mesh_view", "strip_view", "evolution_view", "shape_editor", "sequence_panel", "counts_panel"):
        view = getattr(win, name, None)
        cap = getattr(view, "caption", None) or getattr(view, "status", None) or getattr(view, "header", None)
        if cap is not None and hasattr(cap, "text"):
            out[name] = _plain(cap)
    return out


def bench_load_undo(app, doc, win, repeat=3):
    """Loading the K ≈ 20 000 shape at level 9 (from T1), then undo / redo of a vertex move on it."""
    spec = ROWS["K20000"][0]
    load, undo = [], []
    for i in range(repeat):
        doc.set_triangle(_triangle("T1"))
        doc.set_level(9)
        app.processEvents()
        t0 = time.perf_counter()
        doc.set_triangle(_triangle([spec[0], spec[1], (spec[2][0] * (1 + 1e-3 * (i + 1)), spec[2][1])]))
        app.processEvents()
        load.append((time.perf_counter() - t0) * 1000)
    x, y = doc.triangle.vertices[2]
    doc.move_vertex(2, (x * 1.001, y))
    app.processEvents()
    for _ in range(repeat):
        for step in (doc.undo_stack.undo, doc.undo_stack.redo):
            t0 = time.perf_counter()
            step()
            app.processEvents()
            undo.append((time.perf_counter() - t0) * 1000)
    return {"load_K20000_level9_ms": statistics.median(load), "undo_redo_K20000_level9_ms": statistics.median(undo),
            "K": doc.analysis.K}


def bench_launch(n):
    """Seconds from starting a process to its first painted window, ``n`` times.

    As on a user's desktop, Python keeps the compiled bytecode of fourtle's sources between
    launches (an editable install compiles nothing at install; these machines set
    PYTHONDONTWRITEBYTECODE, which made every launch compile them again, ~0.2 s): one launch,
    not counted, writes it first.
    """
    out = []
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    subprocess.run([sys.executable, "-c", _CHILD], env=env, stdout=subprocess.DEVNULL, timeout=60)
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


MESH_AREA_1M = 1.55e-6
MESH_TARGET_MS = 100.0  # pan, zoom, level change: p95 (issue 20, item 6)
PICK_TARGET_MS = 50.0


class _Heartbeat:
    """The GUI thread's stalls: the gaps between the ticks of a 1 ms timer."""

    def __init__(self):
        from PySide6 import QtCore

        self.ticks: list[float] = []
        self.timer = QtCore.QTimer()
        self.timer.setInterval(1)
        self.timer.timeout.connect(lambda: self.ticks.append(time.perf_counter()))

    def __enter__(self):
        self.ticks = [time.perf_counter()]
        self.timer.start()
        return self

    def __exit__(self, *exc):
        self.timer.stop()
        self.ticks.append(time.perf_counter())

    @property
    def longest_ms(self) -> float:
        t = self.ticks
        return max((b - a for a, b in zip(t, t[1:])), default=0.0) * 1000


def _mesh_file(args) -> Path:
    if args.mesh_file:
        return Path(args.mesh_file)
    path = Path(args.mesh_cache) / "triangle_1m.msh"
    if not path.exists():
        sys.path.insert(0, str(Path(__file__).parent))
        from bench_scale import make_mesh

        path.parent.mkdir(parents=True, exist_ok=True)
        make_mesh(path, MESH_AREA_1M)
    return path


def _stats(xs) -> dict:
    return {"p50_ms": statistics.median(xs), "p95_ms": percentile(xs, 0.95), "max_ms": max(xs), "n": len(xs)}


def bench_mesh(path: Path, moves: int) -> dict:
    """The rows ``mesh1m``: open, pan, zoom, pick, level change of a large mesh in the workspace."""
    from PySide6 import QtCore

    from fourtle.gui.app import application
    from fourtle.gui.document import Document
    from fourtle.gui.main_window import MainWindow
    from fourtle.gui.worker import wait_for

    app = application()
    settings = QtCore.QSettings(os.path.join(tempfile.mkdtemp(), "f.ini"), QtCore.QSettings.Format.IniFormat)
    doc = Document(_triangle("T1"), level=4, throttle_ms=0)
    win = MainWindow(doc, settings)
    win.resize(1600, 1000)
    win.show()
    for _ in range(5):
        app.processEvents()
    ws = win.mesh_workspace
    faces = ws.faces
    out: dict = {"file": str(path), "load_before": os.getloadavg()[0]}

    def picture_pending():
        return bool(getattr(faces, "render_pending", False))

    def drawn():
        return not ws.busy and not picture_pending()

    hb = _Heartbeat()
    with hb:
        t0 = time.perf_counter()
        ws.open_path(path)
        if not wait_for(lambda: not ws.busy and ws.mesh is not None, 900_000):
            raise RuntimeError("the mesh did not open")
        t_open = time.perf_counter()
        wait_for(drawn, 120_000)
        app.processEvents()
        ws.plot.viewport().repaint()
        t_drawn = time.perf_counter()
    out["elements"] = ws.mesh.n_elements
    out["open"] = {"worker_s": t_open - t0, "to_first_picture_s": t_drawn - t0, "gui_longest_stall_ms": hb.longest_ms,
                   "load": os.getloadavg()[0]}
    out["caption"] = _plain(ws.caption)
    # pan and zoom: the event, then the queue drained (the view painted)
    vp = ws.plot.viewport()

    def timed_moves(step):
        xs, cs = [], []
        with _Heartbeat() as h:
            for i in range(moves):
                t, c = time.perf_counter(), time.thread_time()
                step(i)
                app.processEvents()
                xs.append((time.perf_counter() - t) * 1000)
                cs.append((time.thread_time() - c) * 1000)
        return {**_stats(xs), "cpu_p95_ms": percentile(cs, 0.95), "gui_longest_stall_ms": h.longest_ms,
                "load": os.getloadavg()[0]}

    ws.fit()
    app.processEvents()
    (x0, x1), _ = ws.vb.viewRange()
    out["pan"] = timed_moves(lambda i: ws.vb.translateBy(x=(x1 - x0) * 0.01 * (1 if (i // 10) % 2 == 0 else -1)))
    out["zoom"] = timed_moves(lambda i: ws.vb.scaleBy((0.97, 0.97) if (i // 10) % 2 == 0 else (1 / 0.97, 1 / 0.97)))
    ws.show_region(0.40, 0.44, 0.40, 0.44)  # zoomed in: a picture of the region in view, then pans there
    app.processEvents()
    wait_for(drawn, 60_000)
    out["pan_zoomed_in"] = timed_moves(lambda i: ws.vb.translateBy(x=0.0004 * (1 if (i // 10) % 2 == 0 else -1)))
    wait_for(drawn, 60_000)
    out["caption_zoomed_in"] = _plain(ws.caption)
    ws.fit()
    app.processEvents()
    wait_for(drawn, 60_000)
    # picks: points spread over the mesh
    rng = __import__("random").Random(1)
    pts = [(rng.uniform(0.01, 0.99), rng.uniform(0.01, 0.99)) for _ in range(moves)]
    xs, ys, cx, cy = [], [], [], []
    for x, y in pts:
        t, c = time.perf_counter(), time.thread_time()
        e = ws.element_at(x, y)
        xs.append((time.perf_counter() - t) * 1000)
        cx.append((time.thread_time() - c) * 1000)
        t, c = time.perf_counter(), time.thread_time()
        e = ws.element_at(x, y)
        faces.set_highlight(ws.mesh.points[ws.mesh.triangles[e]][:, :2])
        ws.selected = e
        ws._caption()
        app.processEvents()
        vp.repaint()
        ys.append((time.perf_counter() - t) * 1000)
        cy.append((time.thread_time() - c) * 1000)
    out["pick"] = {**_stats(xs), "cpu_p95_ms": percentile(cx, 0.95), "load": os.getloadavg()[0]}
    out["pick_shown"] = {**_stats(ys), "cpu_p95_ms": percentile(cy, 0.95), "load": os.getloadavg()[0]}
    t = time.perf_counter()
    ws.select_element(e)
    app.processEvents()
    out["select_as_document_ms"] = (time.perf_counter() - t) * 1000
    # level changes 0 -> 1 -> 0
    lv = {}
    for m in (1, 0, 1, 0):
        with _Heartbeat() as h:
            t = time.perf_counter()
            ws.set_level(m)
            app.processEvents()
            t_req = time.perf_counter()
            wait_for(lambda m=m: not ws.busy and ws.shown_level == m and not picture_pending(), 600_000)
            vp.repaint()
            t_done = time.perf_counter()
        lv.setdefault(m, []).append({"request_ms": (t_req - t) * 1000, "drawn_s": t_done - t,
                                     "gui_longest_stall_ms": h.longest_ms})
    out["level"] = {f"to {m}": {k: max(r[k] for r in rs) for k in rs[0]} for m, rs in lv.items()}
    out["level"]["load"] = os.getloadavg()[0]
    out["caption_level_1"] = ""
    ws.set_level(1)
    wait_for(lambda: not ws.busy and ws.shown_level == 1, 600_000)
    out["caption_level_1"] = _plain(ws.caption)
    win.close()
    return out


def print_mesh(r: dict) -> None:
    print(f"Mesh workspace, {r['elements']:,} elements ({r['file']}), 1600x1000 window, offscreen")
    o = r["open"]
    print(f"  open: worker {o['worker_s']:.1f} s, first picture {o['to_first_picture_s']:.1f} s, GUI thread's "
          f"longest stall {o['gui_longest_stall_ms']:.0f} ms (load {o['load']:.2f})")
    print(f"  {'event':<22} {'p50 ms':>8} {'p95 ms':>8} {'max ms':>8} {'cpu p95':>8} {'stall ms':>9} {'target':>7}  load")
    for key, target in (("pan", MESH_TARGET_MS), ("zoom", MESH_TARGET_MS), ("pan_zoomed_in", MESH_TARGET_MS),
                        ("pick", PICK_TARGET_MS), ("pick_shown", PICK_TARGET_MS)):
        x = r[key]
        ok = "ok" if x["p95_ms"] < target else "MISSED"
        print(f"  {key:<22} {x['p50_ms']:>8.1f} {x['p95_ms']:>8.1f} {x['max_ms']:>8.1f} {x['cpu_p95_ms']:>8.1f} "
              f"{x.get('gui_longest_stall_ms', float('nan')):>9.0f} {'<' + format(target, 'g'):>5} {ok:<6} {x['load']:.2f}")
    for m, x in r["level"].items():
        if m == "load":
            continue
        ok = "ok" if x["gui_longest_stall_ms"] < MESH_TARGET_MS else "MISSED"
        print(f"  level {m:<16} request {x['request_ms']:.0f} ms, GUI thread's longest stall {x['gui_longest_stall_ms']:.0f} ms "
              f"(<{MESH_TARGET_MS:g} {ok}), drawn after {x['drawn_s']:.2f} s (worker: statistics; load {r['level']['load']:.2f})")
    print(f"  select an element as the document's triangle (every view follows): {r['select_as_document_ms']:.0f} ms")
    print(f"  caption: {r['caption'][:400]}")
    print(f"  caption zoomed in: {r['caption_zoomed_in'][:400]}")
    print(f"  caption level 1: {r['caption_level_1'][:400]}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moves", type=int, default=120)
    ap.add_argument("--launches", type=int, default=3)
    ap.add_argument("--rows", nargs="*", default=list(ROWS), choices=list(ROWS))
    ap.add_argument("--mesh-rows", action="store_true", help="the 1 M-element mesh in the workspace")
    ap.add_argument("--mesh-file", help="that mesh (default: made once in --mesh-cache)")
    ap.add_argument("--mesh-cache", default="/tmp/fourtle_bench_scale")
    ap.add_argument("--mesh-moves", type=int, default=60)
    ap.add_argument("--profile", choices=list(ROWS), help="cProfile the drag of this row")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "bench_gui.json"))
    args = ap.parse_args(argv)
    mesh = bench_mesh(_mesh_file(args), args.mesh_moves) if args.mesh_rows else None
    if mesh is not None:
        print_mesh(mesh)
    if not args.rows:
        out = Path(args.out).with_name("bench_gui_mesh.json") if args.out.endswith("bench_gui.json") else Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps({"mesh1m": mesh, "machine": {"python": sys.version.split()[0],
                                   "platform": platform.platform(), "qpa": os.environ.get("QT_QPA_PLATFORM")}},
                                  indent=1, default=str) + "\n")
        print(f"wrote {out}")
        return 0
    app, doc, win = _window()
    rows = [bench_drag(app, doc, win, n, args.moves, args.profile == n) for n in args.rows]
    load = bench_load_undo(app, doc, win)
    win.close()
    launches = bench_launch(args.launches) if args.launches else []
    print(f"vertex move -> repainted (offscreen, {args.moves} moves, 1920x1080 window, throttle off); "
          "app = as the application repaints (the target), cpu = its process CPU time, all = every visible widget repainted")
    print(f"{'row':>7} {'level':>5} {'K':>13} {'app med':>8} {'app p95':>8} {'cpu med':>8} {'cpu p95':>8} {'all p95':>8} {'max':>7} "
          f"{'target':>7} {'after drag':>10} {'load':>5}  mesh drawn during the drag")
    for r in rows:
        ok = "ok" if r["meets_target"] else "MISSED"
        K = f"{r['K_min']}" if r["K_min"] == r["K_max"] else f"{r['K_min']}–{r['K_max']}"
        mesh = r["captions_during_drag"].get("mesh_view", "")
        print(f"{r['name']:>7} {r['level']:>5} {K:>13} {r['app_median_ms']:>8.1f} {r['app_p95_ms']:>8.1f} "
              f"{r['cpu_median_ms']:>8.1f} {r['cpu_p95_ms']:>8.1f} {r['all_p95_ms']:>8.1f} {r['max_ms']:>7.1f} {'<' + format(r['target_p95_ms'], 'g'):>5} {ok:<6} "
              f"{r['after_drag_ms']:>7.0f} ms {r['load_1min']:>5.2f}  level {r['mesh_drawn_level_during_drag']}: {mesh[:90]}")
    print("marked stale at the end of the drag (they catch up when the pointer rests): " + "; ".join(
        f"{r['name']}: {', '.join(k for k, v in r['stale_during_drag'].items() if v) or 'none'}" for r in rows))
    print("captions during the drag (the views that degrade say so):")
    for r in rows:
        if r["name"] == "K20000":
            for k, v in r["captions_during_drag"].items():
                print(f"  {k}: {v[:160]}")
    print(f"load K≈20000 at level 9: {load['load_K20000_level9_ms']:.0f} ms; undo/redo there: "
          f"{load['undo_redo_K20000_level9_ms']:.0f} ms (median)")
    med = statistics.median(launches) if launches else float("nan")
    if launches:
        print(f"launch -> first painted window: median {med:.2f} s over {len(launches)} "
              f"({', '.join(f'{x:.2f}' for x in launches)}), target < {FIRST_PAINT_TARGET_S} s"
              f"{' ok' if med < FIRST_PAINT_TARGET_S else ' MISSED'} (bytecode cached, as after a first launch)")
    result = {
        "drag": rows, "load_undo": load, "mesh1m": mesh,
        "first_paint_s": {"runs": launches, "median": med, "target": FIRST_PAINT_TARGET_S},
        "machine": {"python": sys.version.split()[0], "platform": platform.platform(),
                    "qpa": os.environ.get("QT_QPA_PLATFORM")},
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=1, default=str) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
