"""``fourtle shot`` and ``fourtle export`` exit 0 every time (no segfault at interpreter exit).

PySide used to destroy the QApplication at exit and deliver events to pyqtgraph items whose
Python code then ran during finalization: status 139 in about a third of the runs, after the
file was written.  Each command runs 9 times (once per view) at each of the levels 0, 1 and 6, as separate
processes (the crash only shows at process exit), the export cycling through every ``--view``:
54 runs, where a crash in a third of the runs goes unseen with probability (2/3)^54 < 1e-9.
"""

from __future__ import annotations

import concurrent.futures
import itertools
import os
import subprocess
import sys
import time

import pytest

from fourtle.commands.export import VIEW_CHOICES

RUNS = len(VIEW_CHOICES)  # 9: every view at every level
LEVELS = (0, 1, 6)
WORKERS = 2


def _jobs(tmp_path):
    views = itertools.cycle(VIEW_CHOICES)
    for level in LEVELS:
        for i in range(RUNS):
            yield ("shot", level, None, ["shot", "--preset", "T1", "--level", str(level),
                                         "-o", str(tmp_path / f"shot-{level}-{i}.png")])
            view = next(views)
            ext = "svg" if i % 5 == 4 and view != "window" else "png"
            yield ("export", level, view, ["export", "--preset", "T1", "--level", str(level), "--view", view,
                                           "-o", str(tmp_path / f"export-{level}-{i}-{view}.{ext}")])


def _run(job):
    command, level, view, argv = job
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    p = subprocess.run([sys.executable, "-m", "fourtle", *argv], capture_output=True, text=True,
                       env=env, timeout=300)
    return command, level, view, argv, p


@pytest.mark.slow
@pytest.mark.skipif(os.environ.get("FOURTLE_SKIP_SLOW") == "1", reason="FOURTLE_SKIP_SLOW=1")
def test_shot_and_export_exit_0_every_time(tmp_path):
    jobs = list(_jobs(tmp_path))
    start = time.monotonic()
    with concurrent.futures.ThreadPoolExecutor(WORKERS) as pool:
        results = list(pool.map(_run, jobs))
    elapsed = time.monotonic() - start
    failures = [(argv, p.returncode, p.stderr[-500:]) for _c, _l, _v, argv, p in results if p.returncode != 0]
    assert not failures, f"{len(failures)}/{len(results)} runs failed: {failures[:5]}"
    for _c, _l, _v, argv, p in results:
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("wrote "), (argv, p.stderr)  # no Qt notes either
        assert os.path.getsize(argv[-1]) > 1000
    views = {(lvl, v) for c, lvl, v, _a, _p in results if c == "export"}
    assert views == {(lvl, v) for lvl in LEVELS for v in VIEW_CHOICES}  # every view at every level
    print(f"{len(results)} runs in {elapsed:.0f} s with {WORKERS} workers")
