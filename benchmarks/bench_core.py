"""Speed of the core: uniform refinement, exact counts, a long orbit.

Refinement to level 10 (1 048 576 triangles) is timed next to two peers in the same run:
matplotlib's ``UniformTriRefiner.refine_triangulation(subdiv=10)`` (the regular 4-split a user
would otherwise reach for) and a plain numpy copy of our output arrays (the floor: touching the
output once).  Ratios, not absolute times, are the result: the machines are shared and noisy.

The refinement is timed twice, cold first: **cold** is the first call in a fresh process (the
median over ``--cold-runs`` processes, imports and the orbit not timed; nothing of level 10 is
cached anywhere, every call builds its points, faces and labels), next to a copy of its output
arrays made right after it in that process (**cold copy**: fresh memory too, the issue's measure
for one triangle: at most 3×); **warm** is the median of ``--repeat`` calls after it in this
process (their memory recycled by the allocator, as the warm copy's is).  The load average
(1 min) is printed beside every number.

    python benchmarks/bench_core.py [--level 10] [--repeat 7] [--cold-runs 3]

Prints a table and writes benchmarks/results/bench_core.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

from _timing import compile_sources, timed  # benchmarks/ is on sys.path when a script runs
from fourtle import Triangle, class_counts, preset, refine
from fourtle.core.orbit import compute_orbit


#: a fresh process: imports and T1's orbit untimed, then the first refine call timed
COLD = """
import json, os, sys, time
from fourtle import preset, refine
from fourtle.core.orbit import compute_orbit
t = preset("T1"); orbit = compute_orbit(t.squared_edges)
l0 = os.getloadavg()[0]; t0 = time.perf_counter()
m = refine(t, int(sys.argv[1]), orbit=orbit)
s = time.perf_counter() - t0
t0 = time.perf_counter()
c = (m.points.copy(), m.faces.copy(), m.labels.copy())
copy = time.perf_counter() - t0
print(json.dumps({"s": s, "copy_s": copy, "load": (l0 + os.getloadavg()[0]) / 2, "faces": m.n_faces}))
"""


def load() -> float:
    return os.getloadavg()[0]


def cold_call(level: int) -> dict:
    env = dict(os.environ)
    src = str(Path(__file__).resolve().parent.parent / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    r = subprocess.run([sys.executable, "-c", COLD, str(level)], env=env, capture_output=True, text=True, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def with_load(fn):
    """``fn()``'s result and the mean load average over its run."""
    l0 = load()
    out = fn()
    return out, (l0 + load()) / 2


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", type=int, default=10)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--cold-runs", type=int, default=3, help="fresh processes for the cold call (median)")
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "bench_core.json"))
    args = ap.parse_args()
    print(compile_sources(Path(__file__).resolve().parent.parent / "src"))
    L = args.level
    t = preset("T1")
    orbit = compute_orbit(t.squared_edges)

    colds = [cold_call(L) for _ in range(args.cold_runs)]
    assert all(c["faces"] == 4**L for c in colds)
    cold, cold_min = statistics.median(c["s"] for c in colds), min(c["s"] for c in colds)
    cold_load = statistics.mean(c["load"] for c in colds)
    copy_cold, copy_cold_min = statistics.median(c["copy_s"] for c in colds), min(c["copy_s"] for c in colds)
    cold_ratio = statistics.median(c["s"] / c["copy_s"] for c in colds)  # each process against its own copy
    loads = {}
    m = refine(t, L, orbit=orbit)  # this process's first call (the warm calls recycle its memory)
    (ref_med, ref_min, m), loads["warm"] = with_load(lambda: timed(lambda: refine(t, L, orbit=orbit), args.repeat))
    (copy_med, copy_min, _), loads["copy"] = with_load(
        lambda: timed(lambda: (m.points.copy(), m.faces.copy(), m.labels.copy()), args.repeat))

    from matplotlib.tri import Triangulation, UniformTriRefiner

    v = np.asarray(t.vertices)
    tri = Triangulation(v[:, 0], v[:, 1], [[0, 1, 2]])
    (mpl_med, mpl_min, mt), loads["mpl"] = with_load(
        lambda: timed(lambda: UniformTriRefiner(tri).refine_triangulation(subdiv=L), max(1, args.repeat // 3)))
    assert len(mt.triangles) == m.n_faces == 4**L

    # peak memory of one refinement (numpy reports its buffers to tracemalloc)
    tracemalloc.start()
    m2 = refine(t, L, orbit=orbit)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    out_bytes = m2.nbytes
    del m2

    (cnt_med, cnt_min, c), loads["counts"] = with_load(lambda: timed(lambda: class_counts(t, 2000), args.repeat))
    assert sum(c) == 4**2000
    n = 200_000
    needle = Triangle.from_vertices([(0, 0), (1, 0), (1 / n, 1 / n)])
    (orb_med, orb_min, o), loads["orbit"] = with_load(lambda: timed(lambda: compute_orbit(needle.squared_edges), 3))

    rows = [
        ("refine T1 to level %d (fourtle, cold: fresh process)" % L, cold, cold_min, cold_load),
        ("numpy copy of the output arrays, cold (same processes)", copy_cold, copy_cold_min, cold_load),
        ("refine T1 to level %d (fourtle, warm: later calls)" % L, ref_med, ref_min, loads["warm"]),
        ("matplotlib UniformTriRefiner subdiv=%d" % L, mpl_med, mpl_min, loads["mpl"]),
        ("numpy copy of the output arrays", copy_med, copy_min, loads["copy"]),
        ("exact counts of T1 at level 2000", cnt_med, cnt_min, loads["counts"]),
        ("orbit of a needle, K = %d" % o.K, orb_med, orb_min, loads["orbit"]),
    ]
    ratios = {
        "matplotlib_over_fourtle_cold": mpl_med / cold,
        "matplotlib_over_fourtle": mpl_med / ref_med,
        "fourtle_cold_over_copy_cold": cold_ratio,
        "fourtle_cold_over_copy": cold / copy_med,
        "fourtle_over_copy": ref_med / copy_med,
        "fourtle_over_copy_best_of_each": ref_min / copy_min,
        "peak_memory_over_output": peak / out_bytes,
    }
    targets = {
        "matplotlib_over_fourtle_cold": (">=", 3.0),
        "matplotlib_over_fourtle": (">=", 3.0),
        "fourtle_cold_over_copy_cold": ("<=", 3.0),
        "fourtle_cold_over_copy": ("<=", 5.0),
        "fourtle_over_copy": ("<=", 5.0),
        "counts_level_2000_ms": ("<", 50.0),
        "peak_memory_over_output": ("<", 2.0),
    }
    measured = dict(ratios, counts_level_2000_ms=cnt_med * 1e3)
    print(f"{'what':52s} {'median ms':>10s} {'min ms':>10s} {'load':>5s}")
    for name, med, mn, ld in rows:
        print(f"{name:52s} {med * 1e3:10.2f} {mn * 1e3:10.2f} {ld:5.1f}")
    print()
    print(f"{'target':32s} {'measured':>10s}  {'goal':>8s}  met")
    for k, (op, goal) in targets.items():
        val = measured[k]
        ok = val >= goal if op == ">=" else val <= goal if op == "<=" else val < goal
        print(f"{k:32s} {val:10.2f}  {op}{goal:7g}  {'yes' if ok else 'NO'}")
    print(f"(cold {cold / ref_med:.2f}x warm; output {out_bytes / 2**20:.1f} MiB, peak {peak / 2**20:.1f} MiB; "
          f"load {load():.2f} at the end)")
    res = {
        "machine": {"python": platform.python_version(), "numpy": np.__version__, "cpu": platform.processor(),
                    "cpus": os.cpu_count()},
        "level": L,
        "times_s": {name: {"median": med, "min": mn, "load": ld} for name, med, mn, ld in rows},
        "ratios": ratios,
        "counts_level_2000_ms": cnt_med * 1e3,
        "output_bytes": out_bytes,
        "peak_bytes": peak,
        "targets": {k: {"op": op, "goal": g, "measured": measured[k]} for k, (op, g) in targets.items()},
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(res, indent=1))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
