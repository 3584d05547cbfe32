"""Speed of the mesh workspace's core (issue 10): the report of a gmsh mesh, its level-1000
statistics, and the uniform refinement of a whole mesh against two peers.

(a) ``analyze_mesh`` of a ~64 000-element gmsh mesh (target < 2 s) and the level-1000 statistics
    of it (``report.stats_at(1000)`` where the report has it, else ``analyze_mesh(level=1000)``;
    target < 1 s).
(b) ``refine_trimesh(mesh, 3)`` of a ~10 000-element gmsh mesh (640 000 faces) against
    matplotlib's ``UniformTriRefiner(tri).refine_triangulation(subdiv=3)`` and scikit-fem's
    ``MeshTri(p, t).refined(3)`` on the same mesh in the same run, medians of ``--repeat`` runs
    (target: at least 3x faster than the faster peer).  Each peer's face count is checked.
    refine_trimesh is timed from the checked TriMesh alone (orbits, roles, numbering, points
    and labels all inside the timing), and also given the mesh report.

(c) What a user runs, file in: ``read_mesh(F)`` → ``analyze_mesh`` (the report) and ``read_mesh(F)`` →
    ``refine_trimesh(mesh, 3)`` with its shape numbers (``fourtle refine --mesh F``), on the 64 000-
    and the 10 000-element files, so the exact-triple step ``read_mesh`` does before (a) and (b) is in
    these numbers (issue 20 item 7).

The 1-minute load average is printed beside every number.  This script is the workspace's few
cases; the uniform refinement at every size (10 k to 1 M elements) and level (1 to 4), file and
arrays in, cold and warm, against matplotlib, is ``benchmarks/bench_refine.py``, and the mesh report
at scale ``benchmarks/bench_scale.py``.

    python benchmarks/bench_mesh.py [--repeat 7]

Prints a table and writes benchmarks/results/bench_mesh.json.  The machines are shared and
noisy: the ratios measured in one run are the result.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
from pathlib import Path

import numpy as np

from _timing import timed  # benchmarks/ is on sys.path when a script runs

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "core"))
from mesh_samples import gmsh_square_with_hole  # noqa: E402  (the tests' gmsh generator)

from fourtle.core.mesh_analysis import analyze_mesh  # noqa: E402
from fourtle.core.mesh_refine import refine_trimesh  # noqa: E402
from fourtle.io.mesh_read import read_mesh  # noqa: E402

#: gmsh sizes giving about 64 000 and 10 000 elements on the square with a hole
SIZE_64K = 0.00578
SIZE_10K = 0.0145


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "bench_mesh.json"))
    args = ap.parse_args()
    import os

    def load():
        return os.getloadavg()[0]

    rows, res = [], {"python": platform.python_version(), "repeat": args.repeat}
    d = tempfile.mkdtemp()
    big_path = gmsh_square_with_hole(Path(d) / "big.msh", SIZE_64K)
    small_path = gmsh_square_with_hole(Path(d) / "small.msh", SIZE_10K)
    big, small = read_mesh(big_path), read_mesh(small_path)

    # (a) the report and level 1000
    rep_r = max(1, args.repeat // 2)
    t_rep, t_rep_min, report = timed(lambda: analyze_mesh(big, 0), rep_r)
    if hasattr(report, "stats_at"):
        how = "report.stats_at(1000)"
        t_1000, t_1000_min, _ = timed(lambda: report.stats_at(1000), rep_r)
    else:  # pragma: no cover - an older report
        how = "analyze_mesh(mesh, 1000)"
        t_1000, t_1000_min, _ = timed(lambda: analyze_mesh(big, 1000), rep_r)
    res["report"] = {"elements": big.n_elements, "seconds_median": t_rep, "seconds_min": t_rep_min,
                     "target_seconds": 2.0, "met": t_rep < 2.0}
    res["level_1000"] = {"elements": big.n_elements, "how": how, "seconds_median": t_1000,
                         "seconds_min": t_1000_min, "target_seconds": 1.0, "met": t_1000 < 1.0}
    rows.append((f"analyze_mesh, {big.n_elements:,} elements", t_rep, f"< 2 s; load {load():.1f}"))
    rows.append((f"{how}, {big.n_elements:,} elements", t_1000, f"< 1 s; load {load():.1f}"))

    # (c) file in: read_mesh included
    def refine_file(path):
        r = refine_trimesh(read_mesh(path), 3)
        r.shape  # what `fourtle refine --mesh` writes
        return r

    res["file_in"] = {}
    for name, fn, m in (("read_mesh + analyze_mesh", lambda: analyze_mesh(read_mesh(big_path), 0), big),
                        ("read_mesh + refine_trimesh(3)", lambda: refine_file(small_path), small)):
        med, mn, _ = timed(fn, rep_r)
        res["file_in"][name] = {"elements": m.n_elements, "seconds_median": med, "seconds_min": mn, "load": load()}
        rows.append((f"{name}, {m.n_elements:,} elements (file in)", med, f"load {load():.1f}"))

    # (b) uniform refinement to level 3 against matplotlib and scikit-fem
    import matplotlib.tri as mtri
    import skfem

    p, t = small.points, small.triangles
    want = small.n_elements * 64

    def ours():
        return refine_trimesh(small, 3)

    small_report = analyze_mesh(small, 0)

    def ours_report():
        return refine_trimesh(small, 3, report=small_report)

    def mpl():
        return mtri.UniformTriRefiner(mtri.Triangulation(p[:, 0], p[:, 1], t)).refine_triangulation(subdiv=3)

    def skf():
        return skfem.MeshTri(np.ascontiguousarray(p.T), np.ascontiguousarray(t.T)).refined(3)

    faces = {"fourtle": lambda r: r.triangles.shape[0], "fourtle (with report)": lambda r: r.triangles.shape[0],
             "matplotlib": lambda r: r.triangles.shape[0], "scikit-fem": lambda r: r.t.shape[1]}
    times = {}
    for name, fn in (("fourtle", ours), ("fourtle (with report)", ours_report), ("matplotlib", mpl),
                     ("scikit-fem", skf)):
        med, mn, out = timed(fn, args.repeat)
        nf = faces[name](out)
        if nf != want:
            raise SystemExit(f"{name} made {nf:,} faces, not {want:,}")
        times[name] = {"seconds_median": med, "seconds_min": mn, "faces": nf, "load": load()}
    peer = min(times["matplotlib"]["seconds_median"], times["scikit-fem"]["seconds_median"])
    ratio = peer / times["fourtle"]["seconds_median"]
    res["refine_level_3"] = {"elements": small.n_elements, "faces": want, **times,
                             "speedup_vs_faster_peer": ratio, "target_speedup": 3.0, "met": ratio >= 3.0}
    for name, v in times.items():
        rows.append((f"level 3 ({want:,} faces): {name}", v["seconds_median"],
                     (f"load {v['load']:.1f}" if not name.startswith("fourtle") else
                      f"{peer / v['seconds_median']:.1f}x faster peer; load {v['load']:.1f}")))

    w = max(len(r[0]) for r in rows)
    print(f"{'what':<{w}}  {'median s':>9}  note")
    for what, sec, note in rows:
        print(f"{what:<{w}}  {sec:9.4f}  {note}")
    print(f"refine_trimesh vs the faster peer: {ratio:.2f}x (target >= 3x); "
          f"matplotlib {times['matplotlib']['seconds_median'] / times['fourtle']['seconds_median']:.2f}x, "
          f"scikit-fem {times['scikit-fem']['seconds_median'] / times['fourtle']['seconds_median']:.2f}x")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(res, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
