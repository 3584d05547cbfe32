"""Instructions per vertex move of a window drag, counted by valgrind's callgrind.

bench_gui.py times a drag in wall time, the measure of its targets; on a shared machine the same
code measures up to twice as slow from one minute to the next.  The number of instructions a
move executes does not change with the machine's load, so this script is how two versions of the
code are compared (run it on each; a 5 % change is visible, where wall times differ by 30 %).
It counts what bench_gui's drag rows do (same window, same shapes, same circle of moves, the
document's throttle off), with instrumentation switched on only around the measured moves.

Needs valgrind and a C compiler with valgrind's headers (Debian: ``valgrind``, ``gcc``;
callgrind.h is in the valgrind package).  A row takes about a minute (the window runs ~50×
slower under valgrind; the tables' rest timers and the mesh view's settle timer are lengthened so
that they do not fire between moves that take a second each, which a real drag's moves never allow).

    QT_QPA_PLATFORM=offscreen python benchmarks/bench_gui_callgrind.py [--rows K15 K1000] [--moves 20]
        [--hide mesh_view]   # disconnect a view from the document: what it costs per move
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).parent

_HELPER = r"""
#include <valgrind/callgrind.h>
void cg_on(void) { CALLGRIND_ZERO_STATS; CALLGRIND_START_INSTRUMENTATION; }
void cg_off(void) { CALLGRIND_STOP_INSTRUMENTATION; CALLGRIND_DUMP_STATS; }
"""

_CHILD = r"""
import ctypes, os, sys
sys.path.insert(0, {here!r})
import bench_gui as bg
app, doc, win = bg._window()
from fourtle.gui.items import DragDeferral
for d in win.findChildren(DragDeferral):
    d._timer.setInterval(10**8)  # under valgrind a move takes a second: the pointer would 'rest'
settle = getattr(win.mesh_view, "_settle_timer", None)
if settle is not None:  # ... and the mesh view would draw its exact picture (MeshView.settle) each move
    settle.setInterval(10**8)
for name in {hide!r}:
    doc.changed.disconnect(getattr(win, name)._on_changed)
spec, level, radius, _target = bg.ROWS[{row!r}]
doc.set_triangle(bg._triangle(spec)); doc.set_level(level); app.processEvents(); win.repaint(); app.processEvents()
point = bg.drag_circle(doc, radius)
doc.begin_drag(2)
def moves(i0, n):
    for i in range(i0, i0 + n):
        doc.drag_to(2, point(i))
        app.processEvents()
moves(0, 10)  # caches warm, as in bench_gui
lib = ctypes.CDLL({lib!r})
lib.cg_on()
moves(10, {moves})
lib.cg_off()
doc.end_drag(); app.processEvents()
"""


def _helper(tmp: str) -> str:
    src, lib = os.path.join(tmp, "cgctl.c"), os.path.join(tmp, "cgctl.so")
    Path(src).write_text(_HELPER)
    subprocess.run(["gcc", "-O1", "-shared", "-fPIC", "-o", lib, src], check=True)
    return lib


def count(row: str, moves: int, hide: list[str], lib: str, tmp: str) -> int:
    """Instructions executed by ``moves`` drag moves of bench_gui's ``row``."""
    out = os.path.join(tmp, f"cg.{row}.%p")
    child = _CHILD.format(here=str(HERE), hide=list(hide), row=row, lib=lib, moves=moves)
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen", PYTHONHASHSEED="0")
    subprocess.run(["valgrind", "--tool=callgrind", "--instr-atstart=no", f"--callgrind-out-file={out}",
                    sys.executable, "-c", child], env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=1800)
    files = [f for f in glob.glob(out.replace("%p", "*")) if os.path.getsize(f)]
    dump = max(files, key=os.path.getsize)  # the dump of the measured moves
    text = subprocess.run(["callgrind_annotate", dump], capture_output=True, text=True, check=True).stdout
    m = re.search(r"([\d,]+) \(100\.0%\)\s+PROGRAM TOTALS", text) or re.search(r"([\d,]+)\s+PROGRAM TOTALS", text)
    if m is None:
        raise RuntimeError(f"no totals in {dump}")
    return int(m.group(1).replace(",", ""))


def main(argv=None) -> int:
    sys.path.insert(0, str(HERE))
    from bench_gui import ROWS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", nargs="+", default=["K15", "K1000"], choices=list(ROWS))
    ap.add_argument("--moves", type=int, default=20)
    ap.add_argument("--hide", nargs="*", default=[], help="views to disconnect (e.g. mesh_view strip_view)")
    ap.add_argument("--out", default=str(HERE / "results" / "bench_gui_callgrind.json"))
    args = ap.parse_args(argv)
    missing = [t for t in ("valgrind", "callgrind_annotate", "gcc") if shutil.which(t) is None]
    if missing:
        print(f"bench_gui_callgrind: needs {', '.join(missing)} (Debian: apt-get install valgrind gcc)",
              file=sys.stderr)
        return 2
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        lib = _helper(tmp)
        for row in args.rows:
            n = count(row, args.moves, args.hide, lib, tmp)
            rows.append({"row": row, "moves": args.moves, "hidden": args.hide,
                         "instructions_per_move": n / args.moves})
            print(f"{row:>7}  {n / args.moves / 1e6:8.2f} M instructions per move"
                  + (f"  (without {', '.join(args.hide)})" if args.hide else ""), flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps({"rows": rows}, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
