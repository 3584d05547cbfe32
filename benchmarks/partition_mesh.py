"""Peak memory and time of core.partition_mesh.refine_partition, each case in a fresh process.

    PYTHONPATH=src python benchmarks/partition_mesh.py [--quick]

Prints a table (partition, triangle, level, faces, seconds, peak MiB over the imports, bytes per
face) and writes benchmarks/results/partition_mesh.json.  BYTES_PER_FACE in
core/partition_mesh.py is the largest bytes per face here, with a margin.
"""

import json
import os
import subprocess
import sys

CHILD = r"""
import json, os, sys, time
from fourtle import Triangle
from fourtle.core.class_graph import class_graph
from fourtle.core.partition_mesh import refine_partition
verts = {"T1": [(0, 0), (1, 0), (0.3, 0.45)], "needle": [(0, 0), (1, 0), (0.0005, 0.0005)]}
p, name, level = sys.argv[1], sys.argv[2], int(sys.argv[3])
t = Triangle.from_vertices(verts[name])
g = class_graph(t.squared_edges, p, max_depth=level)
def rss():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
def hwm():  # this process's own peak (getrusage's ru_maxrss starts from the parent's: kept over exec)
    with open("/proc/self/status") as f:
        return next(int(l.split()[1]) * 1024 for l in f if l.startswith("VmHWM:"))
base = rss()
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")  # the peak from here on
t0 = time.perf_counter()
m = refine_partition(t, p, level, graph=g)
dt = time.perf_counter() - t0
peak = hwm()
print(json.dumps({"partition": p, "triangle": name, "level": level, "faces": m.n_faces,
                  "points": int(m.points.shape[0]), "seconds": dt, "peak_bytes": peak - base,
                  "bytes_per_face": (peak - base) / m.n_faces}))
"""

CASES = [("bisection", "T1", 18), ("bisection", "T1", 20), ("bisection", "T1", 22), ("bisection", "needle", 20),
         ("trisection", "T1", 12), ("trisection", "T1", 13), ("trisection", "needle", 13),
         ("nsection:4", "T1", 10), ("nsection:4", "T1", 11)]
QUICK = [("bisection", "T1", 18), ("trisection", "T1", 12), ("nsection:4", "T1", 9)]


def main() -> None:
    cases = QUICK if "--quick" in sys.argv else CASES
    rows = []
    env = dict(os.environ)
    print(f"{'partition':<12} {'triangle':<7} {'level':>5} {'faces':>11} {'s':>7} {'peak MiB':>9} {'B/face':>7}")
    for p, name, level in cases:
        out = subprocess.run([sys.executable, "-c", CHILD, p, name, str(level)], capture_output=True,
                             text=True, env=env, check=True).stdout
        r = json.loads(out)
        rows.append(r)
        print(f"{p:<12} {name:<7} {level:>5} {r['faces']:>11,} {r['seconds']:>7.2f} "
              f"{r['peak_bytes'] / 2**20:>9,.0f} {r['bytes_per_face']:>7.0f}")
    os.makedirs(os.path.join(os.path.dirname(__file__), "results"), exist_ok=True)
    with open(os.path.join(os.path.dirname(__file__), "results", "partition_mesh.json"), "w") as fh:
        json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
