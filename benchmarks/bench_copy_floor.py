"""Why the uniform refinement's warm rows miss "at most 10x a copy of its output" (issue 20 item 2):
what numpy's sort and this code's fixed cost take against that copy, in one process, alternated.

For each mesh (Shewchuk's Triangle meshes of the unit square, as in ``bench_scale.py``) and level, one
fresh process times, round after round (``--repeat``), each of:

* ``fourtle``: the warm uniform refinement, ``refine_trimesh(from_arrays(points, triangles), L)``
  (bench_scale's uniform work, after one cold call);
* ``copy``: a copy of every array its result holds (points, triangles, element, cls, edges), into the
  memory the copy before it freed (the warm copy of bench_scale's rows);
* ``sort``: numpy's sort of the ``3T`` int64 edge keys ``(lower·2^vb + higher)·2^ib + position``
  the refinement numbers its edges by (``mesh_refine._edge_numbers``): one step any edge numbering by
  sorting has, timed alone (the keys copied before the clock starts);
* ``fixed``: the same work on a one-element mesh at the same level (what a call of this code costs
  whatever the mesh: its ~300 numpy calls of argument checks, dispatch and small arrays).

It prints each one's median milliseconds and their ratios to the copy: ``sort/copy + fixed/copy`` is the
part of the 10x budget these two spend before any other work (the squared edges, the checks of
``from_arrays``, the level-1 roles, the midpoints, the faces).  ``sort`` is numpy's own price for one
step of any sort-based numbering; ``fixed`` is this implementation's (a one-element mesh need not take
every branch a large one does): above 10 the bound is out of reach of this code's structure whatever
the rest costs, and only fewer numpy calls or compiled code would reach it.  No target is asserted
here: it is an explanation, measured.

    flock /work/wt/notes/bench.lock python benchmarks/bench_copy_floor.py [--sizes 10k,100k,1m] [--levels 1,2] [--repeat 7]

Writes benchmarks/results/bench_copy_floor.json (``--out`` elsewhere); ``--quick``: 1 k elements, 3 rounds.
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
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from _timing import compile_sources  # noqa: E402

PARTS = ("fourtle", "copy", "sort", "fixed")


def load() -> float:
    try:
        return os.getloadavg()[0]
    except OSError:  # pragma: no cover
        return float("nan")


def edge_keys(tri, V: int):
    """The ``3T`` int64 keys ``mesh_refine._edge_numbers`` sorts (edge-major positions ``k·T + t``)."""
    import numpy as np

    T = tri.shape[0]
    n = 3 * T
    ib = max(n - 1, 1).bit_length()
    vb = max(V - 1, 1).bit_length()
    if 2 * vb + ib > 63:
        raise SystemExit(f"the keys of {T:,} elements on {V:,} points do not fit in 63 bits")
    key = np.empty((3, T), np.int64)
    for r, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):
        np.minimum(tri[:, i], tri[:, j], out=key[r])
        key[r] <<= vb
        key[r] |= np.maximum(tri[:, i], tri[:, j])
        key[r] <<= ib
    key = key.reshape(n)
    key |= np.arange(n, dtype=np.int64)
    return key


def out_arrays(r) -> list:
    return [r.points, r.triangles, r.element, r.cls] + ([r.edges] if r.edges is not None else [])


def measure(points, triangles, level: int, repeat: int) -> dict:
    """Every part's seconds, ``repeat`` rounds alternated in this process (each part once a round)."""
    import numpy as np

    from fourtle.core.mesh_refine import refine_trimesh
    from fourtle.io.mesh_read import from_arrays

    p1 = np.array([[0.0, 0.0], [1.0, 0.0], [0.3, 0.7]])
    t1 = np.array([[0, 1, 2]])
    key = edge_keys(np.asarray(triangles, np.int64), len(points))
    r = refine_trimesh(from_arrays(points, triangles), level)  # the cold call (not timed here)
    faces = int(r.triangles.shape[0])
    arrays = out_arrays(r)
    out_bytes = sum(a.nbytes for a in arrays)
    del r
    refine_trimesh(from_arrays(p1, t1), level)
    times = {k: [] for k in PARTS}
    loads = [load()]
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = refine_trimesh(from_arrays(points, triangles), level)
        times["fourtle"].append(time.perf_counter() - t0)
        arrays = out_arrays(r)
        for _ in range(5):  # (the median of 5 copies, as bench_refine's warm copy)
            t0 = time.perf_counter()
            for a in arrays:
                a.copy()
            times["copy"].append(time.perf_counter() - t0)
        del r, arrays
        k = key.copy()
        t0 = time.perf_counter()
        k.sort()
        times["sort"].append(time.perf_counter() - t0)
        del k
        t0 = time.perf_counter()
        refine_trimesh(from_arrays(p1, t1), level)
        times["fixed"].append(time.perf_counter() - t0)
        loads.append(load())
    med = {k: statistics.median(v) for k, v in times.items()}
    return {"elements": int(len(triangles)), "level": level, "faces": faces, "keys": int(key.size),
            "output_bytes": int(out_bytes), **{f"{k}_s": v for k, v in med.items()},
            "load": statistics.mean(loads)}


def ratios(row: dict) -> dict:
    """Each part over the copy, and ``sort + fixed`` over it (from the row's own seconds)."""
    c = row["copy_s"]
    out = {f"{k}/copy": row[f"{k}_s"] / c for k in ("fourtle", "sort", "fixed")}
    out["(sort+fixed)/copy"] = out["sort/copy"] + out["fixed/copy"]
    out["beyond reach"] = out["(sort+fixed)/copy"] > 10.0
    return out


def child_main(args: str) -> None:
    import numpy as np

    a = json.loads(args)
    compile_sources()
    with np.load(a["npz"]) as z:
        p, t = z["points"], z["triangles"]
    rows = []
    for L in a["levels"]:
        row = measure(p, t, L, a["repeat"])
        row["size"] = a["size"]
        rows.append(row)
    print(json.dumps(rows))


def run_size(npz: Path, size: str, levels: list, repeat: int) -> list:
    r = subprocess.run([sys.executable, __file__, "--child",
                        json.dumps({"npz": str(npz), "size": size, "levels": levels, "repeat": repeat})],
                       env={**os.environ, "PYTHONPATH": str(HERE.parent / "src") + os.pathsep
                            + os.environ.get("PYTHONPATH", "")}, capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(f"{size} failed:\n{r.stderr}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def table(rows: list) -> str:
    head = ("size", "level", "faces", "fourtle ms", "copy ms", "sort ms", "fixed ms", "fourtle/copy",
            "sort/copy", "fixed/copy", "(sort+fixed)/copy", "beyond reach", "load")
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    for r in rows:
        q = ratios(r)
        cells = (r["size"], str(r["level"]), f"{r['faces']:,}", *(f"{1e3 * r[f'{k}_s']:.3g}" for k in PARTS),
                 *(f"{q[k]:.2f}" for k in ("fourtle/copy", "sort/copy", "fixed/copy", "(sort+fixed)/copy")),
                 "yes" if q["beyond reach"] else "no", f"{r['load']:.1f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="10k,100k,1m")
    ap.add_argument("--levels", default="1,2")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--quick", action="store_true", help="1 k elements, levels 1-2, 3 rounds")
    ap.add_argument("--cache", default="/tmp/fourtle_bench_scale")
    ap.add_argument("--out", default=str(HERE / "results" / "bench_copy_floor.json"))
    ap.add_argument("--child", nargs=1, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.child:
        child_main(a.child[0])
        return 0
    from bench_scale import triangle_mesh

    sizes = ["1k"] if a.quick else a.sizes.split(",")
    levels = [int(x) for x in a.levels.split(",")]
    repeat = 3 if a.quick else a.repeat
    cache = Path(a.cache)
    cache.mkdir(parents=True, exist_ok=True)
    rows = []
    t0 = time.time()
    for s in sizes:
        path, _ = triangle_mesh(cache, s)
        rows += run_size(path.with_suffix(".npz"), s, levels, repeat)
    print(table(rows))
    out = {"started": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(t0)), "seconds": time.time() - t0,
           "command": "python benchmarks/bench_copy_floor.py " + " ".join(argv if argv is not None else sys.argv[1:]),
           "machine": {"cpus": os.cpu_count(), "python": platform.python_version()},
           "rows": [{**r, **ratios(r)} for r in rows]}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out, indent=1))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
