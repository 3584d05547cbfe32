"""Refinement benchmarks (issue 20 items 2, 4 and 7; issue 11): what a user runs, against a peer in the
same run, cold and warm, with the load average beside every number.

**Uniform refinement of a mesh** (default; ``run_uniform``): Shewchuk's Triangle meshes of the unit
square (10 k / 100 k / 1 M elements, made and cached as ``bench_scale.make_mesh`` does), levels 1–4,
each of three works against matplotlib's ``UniformTriRefiner.refine_triangulation(subdiv=L)``:

* ``file``: ``read_mesh(F)`` → ``refine_trimesh(mesh, L)`` and its ``shape`` numbers (made on first use;
  what ``fourtle refine --mesh F --level L`` computes before writing) against ``meshio.read(F)`` →
  ``Triangulation`` → refine;
* ``arrays``: ``from_arrays(points, triangles)`` → ``refine_trimesh`` against ``Triangulation(x, y, t)``
  → refine;
* ``mesh``: ``refine_trimesh(mesh, L)`` of the checked mesh (what the workspace runs on a level change)
  against refine of a new ``Triangulation`` of the same arrays (matplotlib keeps its edge tables on
  the Triangulation object, so a reused one would be cached work).

Each (size, level, work, side) runs in fresh subprocesses, ``--rounds`` rounds of one child per side
(default ``--repeat``; the order reversed every other round; as many as fit in ``--budget`` seconds per
case, at least one): *cold* is the median of the children's first calls (after the imports and, for
``mesh``/``arrays``, after reading the file), *warm* the median of the ``--repeat`` calls after them
(the rows keep each round's ``ratio_rounds``).  ``copy_s`` is a copy of every array fourtle's result holds: points, triangles and the
labels ``element`` and ``cls``, and ``edges`` (``shape`` is made on first use), in the same process, made
in the same state of memory as the call it is set against: the warm row's the median of 5 copies
(each reusing the memory the one before freed, as the warm calls do), the cold row's
``copy_cold_s``, the median of 3 copies into memory mapped fresh for them (the cold call's output
is fresh pages too; on this VM a fresh 4 KiB page costs ~2.7 µs, a recycled one nothing).  The faces and points of both sides are checked equal (both refine every
element into ``4^L`` faces and share the points of shared edges).  Combinations over
``--max-faces`` output faces (60 M) are skipped and said so.

**One triangle** (``run_one_triangle``): ``refine(triangle, 10)`` (1 048 576 faces), cold (the first
call in a fresh process) and warm, against a copy of its output arrays (points, faces, labels) and
matplotlib's refinement of the same triangle (``subdiv=10``).

Row keys (stable; ``bench_scale`` imports these functions): work, size, elements, level, faces,
run (cold/warm), fourtle_s, peer, peer_s, ratio (= peer_s / fourtle_s: how many times faster fourtle
is; target ≥ 2), copy_s, copy_ratio (= fourtle_s / copy_s; target ≤ 10, ≤ 3 for one triangle),
load (1-min load average during the fourtle calls), peer_load, points, peer_points.

    python benchmarks/bench_refine.py [--sizes 10k,100k,1m] [--levels 1,2,3,4] [--repeat 3]
                                      [--works file,arrays,mesh] [--no-triangle] [--no-uniform]
                                      [--src SRC] [--before OTHER_SRC]
    python benchmarks/bench_refine.py --local [--size 0.2] [--steps 15] [--repeat 3]

The second form is the local refinement towards a corner (issue 11): fourtle's 4T-LE +
longest-edge propagation against scikit-fem's red-green-blue refinement, the same marking
sequence.  A gmsh Delaunay mesh of the L-shape ``[-1, 1]² \\ (0, 1] × [-1, 0)`` (re-entrant corner
at the origin); step ``k = 0 … 14`` marks the elements that meet the disc of radius ``0.3·0.7^k``
around the corner (:func:`fourtle.core.marking.near_point`, evaluated on each method's own mesh) and
refines them.  Per step and method: elements, smallest angle, distinct shapes (exact reduced
squared-edge triples: of fourtle's exact coordinates, of scikit-fem's float ones) and the time of
the refinement call (median of ``--repeat`` runs of that step from the same mesh).  Writes
``benchmarks/results/bench_refine_local.json``.

Uniform and one-triangle results: a table, and ``benchmarks/results/bench_refine.json``.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
from pathlib import Path

import numpy as np

from _timing import timed  # benchmarks/ is on sys.path when a script runs

ROOT = Path(__file__).resolve().parent


def lshape_mesh(path: Path, size: float) -> str:
    import gmsh

    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("lshape")
        geo = gmsh.model.geo
        xy = [(0, 0), (1, 0), (1, 1), (-1, 1), (-1, -1), (0, -1)]
        p = [geo.addPoint(x, y, 0, size) for x, y in xy]
        lines = [geo.addLine(p[i], p[(i + 1) % len(p)]) for i in range(len(p))]
        geo.addPlaneSurface([geo.addCurveLoop(lines)])
        geo.synchronize()
        gmsh.option.setNumber("Mesh.Algorithm", 5)  # Delaunay
        gmsh.model.mesh.generate(2)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return str(path)


def smallest_angle(points, tri) -> float:
    p = points[tri]
    a = np.linalg.norm(p[:, 1] - p[:, 2], axis=1)
    b = np.linalg.norm(p[:, 2] - p[:, 0], axis=1)
    c = np.linalg.norm(p[:, 0] - p[:, 1], axis=1)
    e = np.sort(np.stack([a, b, c], 1), axis=1)
    cosa = (e[:, 1] ** 2 + e[:, 2] ** 2 - e[:, 0] ** 2) / (2 * e[:, 1] * e[:, 2])
    return float(np.degrees(np.arccos(np.clip(cosa, -1, 1))).min())


def distinct_shapes(points, tri) -> int:
    from fourtle.core.mesh_analysis import element_triples

    triples, degenerate = element_triples(points, tri)
    return len({t for t in triples if t is not None})


def main_local(argv=None) -> int:
    ap = argparse.ArgumentParser(description="local refinement towards a corner (--local)")
    ap.add_argument("--local", action="store_true")
    ap.add_argument("--size", type=float, default=0.2)
    ap.add_argument("--steps", type=int, default=15)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)

    import skfem

    from fourtle.core import marking, rivara
    from fourtle.io.mesh_read import read_mesh

    import tempfile

    path = lshape_mesh(Path(tempfile.mkdtemp()) / "lshape.msh", args.size)
    mesh = read_mesh(path)
    ours = rivara.from_trimesh(mesh)
    theirs = skfem.MeshTri(mesh.points.T.copy(), mesh.triangles.T.copy())
    rows = []

    def row(step, radius, name, pts, tri, marked, seconds, exact_shapes=None):
        floats = distinct_shapes(pts, tri)
        rows.append({"step": step, "radius": radius, "method": name, "elements": int(tri.shape[0]),
                     "marked": int(marked), "smallest_angle_deg": smallest_angle(pts, tri),
                     "distinct_shapes": floats if exact_shapes is None else exact_shapes,
                     "distinct_shapes_of_floats": floats, "seconds": seconds})

    def exact(m):
        return len(set(rivara.reduced_triples(m)))

    row(0, None, "fourtle 4T-LE", ours.points(), ours.triangles, 0, 0.0, exact(ours))
    row(0, None, "scikit-fem RGB", theirs.p.T, theirs.t.T, 0, 0.0)
    for k in range(args.steps):
        r = 0.3 * 0.7**k
        m_ours = marking.near_point(ours.points(), ours.triangles, 0.0, 0.0, r)
        t_ours, _, (ours_next, _) = timed(lambda: rivara.refine_step(ours, m_ours), args.repeat)
        m_theirs = marking.near_point(theirs.p.T, theirs.t.T, 0.0, 0.0, r)
        idx = np.flatnonzero(m_theirs)
        t_theirs, _, theirs_next = timed(lambda: theirs.refined(idx), args.repeat)
        ours, theirs = ours_next, theirs_next
        row(k + 1, r, "fourtle 4T-LE", ours.points(), ours.triangles, m_ours.sum(), t_ours, exact(ours))
        row(k + 1, r, "scikit-fem RGB", theirs.p.T, theirs.t.T, m_theirs.sum(), t_theirs)
        print(f"  step {k + 1}: {rows[-2]['elements']} / {rows[-1]['elements']} elements, "
              f"{t_ours * 1000:.1f} / {t_theirs * 1000:.1f} ms", file=sys.stderr, flush=True)

    print(f"L-shape, gmsh Delaunay size {args.size} ({mesh.n_elements} elements), disc 0.3·0.7^k at the "
          f"re-entrant corner, {args.steps} steps; time = median of {args.repeat} runs of the step")
    print(f"{'step':>4} {'radius':>8} | {'fourtle 4T-LE':^44} | {'scikit-fem RGB':^44}")
    sub = f"{'elements':>9} {'marked':>7} {'min angle':>9} {'shapes':>7} {'ms':>7}"
    print(f"{'':>4} {'':>8} | {sub} | {sub}")
    for k in range(args.steps + 1):
        a, b = rows[2 * k], rows[2 * k + 1]
        rad = f"{a['radius']:.5f}" if a["radius"] else "-"

        def cell(x):
            return (f"{x['elements']:>9} {x['marked']:>7} {x['smallest_angle_deg']:>8.3f}° {x['distinct_shapes']:>7} "
                    f"{x['seconds'] * 1000:>7.1f}")

        print(f"{k:>4} {rad:>8} | {cell(a)} | {cell(b)}")
    a0 = rows[0]["smallest_angle_deg"]
    print(f"initial smallest angle {a0:.3f}°; Rosenberg–Stenger bound for 4T-LE: {a0 / 2:.3f}°")
    print("shapes: fourtle's exact (its points are exact dyadic midpoints; written as floats its last mesh has "
          f"{rows[-2]['distinct_shapes_of_floats']} because the floats round); scikit-fem's of its float coordinates")
    out = ROOT / "results" / "bench_refine_local.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"machine": platform.platform(), "python": sys.version.split()[0],
                               "size": args.size, "initial_elements": mesh.n_elements, "rows": rows}, indent=2))
    print(f"wrote {out}")
    return 0




# ====================================================================== uniform refinement (issue 20)
SIZES = ("10k", "100k", "1m")
LEVELS = (1, 2, 3, 4)
WORKS = ("file", "arrays", "mesh")
MAX_FACES = 60_000_000
CACHE = Path("/tmp/fourtle_bench_scale")


def load() -> float:
    import os

    return os.getloadavg()[0]


def mesh_path(size: str) -> Path:
    """The cached Triangle mesh of the unit square of ``size`` (bench_scale's, made once)."""
    from bench_scale import AREAS, make_mesh

    CACHE.mkdir(parents=True, exist_ok=True)
    path = CACHE / f"triangle_{size}.msh"
    if not path.exists():
        make_mesh(path, AREAS[size])
    return path


def _warm_calls(fn, repeat: int, loads: list) -> tuple[list, list]:
    """``repeat`` calls of ``fn`` after the cold one: their wall and CPU seconds (the load after
    each appended to ``loads``)."""
    import time

    warm, wcpu = [], []
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        r = fn()
        warm.append(time.perf_counter() - t0)
        wcpu.append(time.process_time() - c0)
        del r
        loads.append(load())
    return warm, wcpu


def _child_uniform(path: str, level: int, side: str, work: str, repeat: int) -> dict:
    import statistics
    import time
    import warnings

    import numpy as np

    if side == "fourtle":
        from fourtle.core.mesh_refine import refine_trimesh
        from fourtle.io.mesh_read import from_arrays, read_mesh

        import meshio  # noqa: F401  (read_mesh imports it inside)
        mesh = read_mesh(path)
        p, t = mesh.points, mesh.triangles
        def from_file():  # what `fourtle refine --mesh F` computes before writing: its shape numbers too
            r = refine_trimesh(read_mesh(path), level)
            r.shape
            return r

        fn = {"file": from_file,
              "arrays": lambda: refine_trimesh(from_arrays(p, t), level),
              "mesh": lambda: refine_trimesh(mesh, level)}[work]

        def counts(r):
            return r.triangles.shape[0], r.points.shape[0]
    else:
        import matplotlib.tri as mtri
        import meshio

        def read():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                m = meshio.read(path)
            return np.asarray(m.points)[:, :2], np.concatenate([c.data for c in m.cells if c.type == "triangle"])

        p, t = read()

        def mpl(p, t):
            return mtri.UniformTriRefiner(mtri.Triangulation(p[:, 0], p[:, 1], t)).refine_triangulation(subdiv=level)

        fn = {"file": lambda: mpl(*read()), "arrays": lambda: mpl(p, t), "mesh": lambda: mpl(p, t)}[work]

        def counts(r):
            return r.triangles.shape[0], r.x.shape[0]
    loads = [load()]
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn()
    cold, cold_cpu = time.perf_counter() - t0, time.process_time() - c0
    loads.append(load())
    faces, points = counts(out)
    copy = None
    if side == "fourtle":
        # the arrays refine_trimesh returns (``shape`` is made on first use: not in the arrays work)
        arrays = [out.points, out.triangles, out.element, out.cls] + ([out.edges] if out.edges is not None else [])
        cs = []
        for _ in range(5):
            t0 = time.perf_counter()
            for a in arrays:
                a.copy()
            cs.append(time.perf_counter() - t0)
        copy = statistics.median(cs)
        copy_cold = statistics.median(_fresh_copy(arrays) for _ in range(3))
    del out
    warm, wcpu = _warm_calls(fn, repeat, loads)
    return {"cold_s": cold, "warm_s": statistics.median(warm) if warm else cold, "warm_all_s": warm,
            "cold_cpu_s": cold_cpu, "warm_cpu_s": statistics.median(wcpu) if wcpu else cold_cpu,
            "faces": int(faces), "points": int(points), "copy_s": copy, "load": statistics.mean(loads),
            **({"copy_cold_s": copy_cold} if side == "fourtle" else {})}


def _fresh_copy(arrays) -> float:
    """Seconds to copy ``arrays`` into memory the kernel maps fresh for them (an anonymous ``mmap``
    each, on 4 KiB pages, untouched before): what writing the output costs a cold call, whose
    output is fresh pages too (the copies of ``copy_s`` reuse the memory the copies before them
    freed)."""
    import mmap
    import time

    maps = [mmap.mmap(-1, max(a.nbytes, 1)) for a in arrays]
    dst = [np.frombuffer(m, a.dtype, a.size).reshape(a.shape) for m, a in zip(maps, arrays)]
    t0 = time.perf_counter()
    for d, a in zip(dst, arrays):
        np.copyto(d, a)
    seconds = time.perf_counter() - t0
    d = None  # (no view of a map left: then each closes)
    dst.clear()
    for m in maps:
        m.close()
    return seconds


def _child_triangle(level: int, side: str, repeat: int) -> dict:
    import statistics
    import time

    import numpy as np

    verts = [[0.0, 0.0], [1.0, 0.0], [0.3, 0.8]]
    if side == "fourtle":
        from fourtle import Triangle
        from fourtle.core.mesh import refine

        tri = Triangle.from_vertices(verts)

        def fn():
            return refine(tri, level)

        def arrays(r):
            return (r.points, r.faces, r.labels)

        def counts(r):
            return r.faces.shape[0], r.points.shape[0]
    else:
        import matplotlib.tri as mtri

        v = np.array(verts)

        def fn():
            return mtri.UniformTriRefiner(mtri.Triangulation(v[:, 0], v[:, 1], [[0, 1, 2]])).refine_triangulation(
                subdiv=level)

        def arrays(r):
            return (r.x, r.y, r.triangles)

        def counts(r):
            return r.triangles.shape[0], r.x.shape[0]
    loads = [load()]
    c0, t0 = time.process_time(), time.perf_counter()
    out = fn()
    cold, cold_cpu = time.perf_counter() - t0, time.process_time() - c0
    t0 = time.perf_counter()
    for a in arrays(out):
        a.copy()
    copy_cold = time.perf_counter() - t0
    loads.append(load())
    faces, points = counts(out)
    cs = []
    for _ in range(5):
        t0 = time.perf_counter()
        for a in arrays(out):
            a.copy()
        cs.append(time.perf_counter() - t0)
    del out
    warm, wcpu = _warm_calls(fn, repeat, loads)
    return {"cold_s": cold, "warm_s": statistics.median(warm) if warm else cold, "warm_all_s": warm,
            "cold_cpu_s": cold_cpu, "warm_cpu_s": statistics.median(wcpu) if wcpu else cold_cpu,
            "faces": int(faces), "points": int(points), "copy_s": statistics.median(cs), "copy_cold_s": copy_cold,
            "load": statistics.mean(loads)}


#: the fourtle sources the children run (``--src``: e.g. another checkout, for a before/after)
SRC = [str(ROOT.parent / "src")]


#: ``--before SRC``: fourtle sources timed as a third side in the same run (before/after a change)
BEFORE: list = [None]


def _run_child(*args, src=None) -> dict:
    import os
    import subprocess

    env = dict(os.environ)
    src = src or SRC[0]
    env["PYTHONPATH"] = src + os.pathsep + str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    r = subprocess.run([sys.executable, __file__, "--child", *map(str, args)], env=env, capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(f"bench_refine child {args} failed:\n{r.stderr}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def _rows(work, size, elements, level, ours, theirs, peer, copy_s=None, before=None, cold_copy=False):
    rows = []
    for run in ("cold", "warm"):
        f, p = ours[f"{run}_s"], theirs[f"{run}_s"]
        c = copy_s if copy_s is not None else ours["copy_s"]
        if cold_copy and run == "cold" and ours.get("copy_cold_s"):
            c = ours["copy_cold_s"]  # (the cold call against the copy into fresh pages)
        rows.append({"work": work, "size": size, "elements": elements, "level": level, "faces": ours["faces"],
                     "run": run, "fourtle_s": f, "peer": peer, "peer_s": p, "ratio": p / f, "copy_s": c,
                     "copy_ratio": f / c, "load": ours["load"], "peer_load": theirs["load"],
                     "points": ours["points"], "peer_points": theirs["points"],
                     "fourtle_cpu_s": ours[f"{run}_cpu_s"], "peer_cpu_s": theirs[f"{run}_cpu_s"],
                     "cpu_ratio": theirs[f"{run}_cpu_s"] / max(ours[f"{run}_cpu_s"], 1e-9),
                     **({"copy_cold_s": ours["copy_cold_s"]} if "copy_cold_s" in ours else {})})
        if before is not None:
            rows[-1].update({"before_s": before[f"{run}_s"], "before_cpu_s": before[f"{run}_cpu_s"],
                             "before_load": before["load"], "speedup": before[f"{run}_s"] / f,
                             "cpu_speedup": before[f"{run}_cpu_s"] / max(ours[f"{run}_cpu_s"], 1e-9)})
    return rows


def _print_row(r) -> None:
    print(f"{r['work']:>12} {r['size']:>5} {r['elements']:>9,} {r['level']:>2} {r['faces']:>11,} {r['run']:>4} "
          f"{r['fourtle_s']:9.4f} {r['load']:5.1f} {r['peer_s']:9.4f} {r['peer_load']:5.1f} {r['ratio']:7.2f} "
          f"{r['copy_s']:8.4f} {r['copy_ratio']:6.1f} {r['fourtle_cpu_s']:9.4f} {r['peer_cpu_s']:9.4f} "
          f"{r['cpu_ratio']:7.2f}" + (f" {r['before_s']:9.4f} {r['before_cpu_s']:9.4f} {r['cpu_speedup']:6.2f}"
                                      if "before_s" in r else ""), flush=True)


HEADER = (f"{'work':>12} {'size':>5} {'elements':>9} {'L':>2} {'faces':>11} {'run':>4} {'fourtle s':>9} {'load':>5} "
          f"{'peer s':>9} {'load':>5} {'peer/us':>7} {'copy s':>8} {'/copy':>6} {'cpu s':>9} {'peer cpu':>9} "
          f"{'cpu p/u':>7}")
HEADER_BEFORE = f" {'before s':>9} {'bef. cpu':>9} {'cpu b/a':>6}"


#: the most seconds one (size, level, work) case spends in rounds of children (at least one round)
ROUND_BUDGET = 40.0


def _merged(runs: list) -> dict:
    """One side's children of a case's rounds as one: the median cold call (and its CPU time), the
    median of every warm call, the median copy, the mean load; ``rounds`` and each round's cold and
    warm seconds beside them."""
    import statistics

    warm = [w for r in runs for w in r["warm_all_s"]] or [r["cold_s"] for r in runs]
    med = statistics.median
    out = {"cold_s": med(r["cold_s"] for r in runs), "warm_s": med(warm), "warm_all_s": warm,
           "cold_cpu_s": med(r["cold_cpu_s"] for r in runs), "warm_cpu_s": med(r["warm_cpu_s"] for r in runs),
           "faces": runs[0]["faces"], "points": runs[0]["points"], "load": statistics.mean(r["load"] for r in runs),
           "rounds": len(runs), "cold_rounds_s": [r["cold_s"] for r in runs],
           "warm_rounds_s": [r["warm_s"] for r in runs]}
    for k in ("copy_s", "copy_cold_s"):
        copies = [r[k] for r in runs if r.get(k) is not None]
        out[k] = med(copies) if copies else None
    return out


def run_uniform(sizes=SIZES, levels=LEVELS, repeat=3, works=WORKS, max_faces=MAX_FACES, echo=False,
                rounds=None, budget=None) -> list[dict]:
    """Rows of the uniform refinement of the Triangle meshes of ``sizes`` to ``levels`` (see the module
    docstring), fourtle against matplotlib (and ``--before``'s sources), each (size, level, work, side)
    in fresh subprocesses: ``rounds`` rounds (default ``repeat``) of one child per side, the order
    reversed every other round, as many as fit in ``budget`` seconds per case (:data:`ROUND_BUDGET`;
    at least one); cold = the median of the rounds' first calls, warm = the median of all their
    ``repeat`` later calls (the machine's speed swings between processes: one child per side made a
    single cold sample of each)."""
    import time

    rounds = max(1, repeat if rounds is None else rounds)
    budget = ROUND_BUDGET if budget is None else budget
    rows = []
    for size in sizes:
        path = mesh_path(size)
        for level in levels:
            for work in works:
                sides = [("fourtle", None), ("matplotlib", None)] + ([("before", BEFORE[0])] if BEFORE[0] else [])
                got = {name: [] for name, _ in sides}
                t0 = time.monotonic()
                for r in range(rounds):
                    for name, src in (sides if r % 2 == 0 else sides[::-1]):
                        got[name].append(_run_child("uniform", path, level, "matplotlib" if name == "matplotlib"
                                                    else "fourtle", work, repeat, src=src))
                    spent = time.monotonic() - t0
                    if got["fourtle"][0]["faces"] > max_faces or spent * (r + 2) / (r + 1) > budget:
                        break
                ours, theirs = _merged(got["fourtle"]), _merged(got["matplotlib"])
                before = _merged(got["before"]) if BEFORE[0] else None
                elements = ours["faces"] // 4**level
                if ours["faces"] > max_faces:  # pragma: no cover - guarded below before running
                    continue
                if (theirs["faces"], theirs["points"]) != (ours["faces"], ours["points"]):
                    raise SystemExit(f"{size} level {level}: matplotlib made {theirs['faces']:,} faces and "
                                     f"{theirs['points']:,} points, fourtle {ours['faces']:,} and {ours['points']:,}")
                new = _rows(work, size, elements, level, ours, theirs, "matplotlib UniformTriRefiner", before=before,
                            cold_copy=True)
                for row in new:
                    run = row["run"]
                    row["rounds"] = ours["rounds"]
                    # each round's ratio (peer / fourtle of the same round): how far the median ratio is to trust
                    row["ratio_rounds"] = [p / f for p, f in zip(theirs[f"{run}_rounds_s"], ours[f"{run}_rounds_s"])]
                    row["fourtle_rounds_s"] = ours[f"{run}_rounds_s"]
                    row["peer_rounds_s"] = theirs[f"{run}_rounds_s"]
                rows += new
                if echo:
                    for r in new:
                        _print_row(r)
    return rows


def skipped(sizes, levels, max_faces=MAX_FACES) -> list[tuple]:
    """(size, level, faces) of the combinations over ``max_faces`` (approximate element counts)."""
    approx = {"10k": 10_000, "100k": 100_000, "1m": 1_000_000, "10m": 10_000_000}
    return [(s, L, approx[s] * 4**L) for s in sizes for L in levels if approx[s] * 4**L > max_faces]


def run_one_triangle(level=10, repeat=3, echo=False) -> list[dict]:
    """Rows of ``refine(triangle, level)`` cold and warm against a copy of its output and matplotlib.

    Each run against the copy made in the same state of memory: the cold row's ``copy_s`` is the
    first copy in the fresh process, right after the cold call (``copy_cold_s``: fresh pages, as
    the cold call's output is), the warm row's the median of the 5 copies after it (recycled
    memory, as the warm calls' is); ``copy_ratio`` = fourtle_s / that copy_s (issue 20 item 4:
    at most 3 cold)."""
    ours = _child_triangle_run(level, "fourtle", repeat)
    theirs = _child_triangle_run(level, "matplotlib", repeat)
    before = _run_child("triangle", level, "fourtle", repeat, src=BEFORE[0]) if BEFORE[0] else None
    if (theirs["faces"], theirs["points"]) != (ours["faces"], ours["points"]):
        raise SystemExit(f"one triangle level {level}: matplotlib {theirs['faces']:,} faces, "
                         f"{theirs['points']:,} points; fourtle {ours['faces']:,}, {ours['points']:,}")
    rows = _rows("one triangle", "1", 1, level, ours, theirs, "matplotlib UniformTriRefiner", before=before)
    for r in rows:
        if r["run"] == "cold" and r.get("copy_cold_s"):
            r["copy_s"] = r["copy_cold_s"]
            r["copy_ratio"] = r["fourtle_s"] / r["copy_s"]
    if echo:
        for r in rows:
            _print_row(r)
    return rows


def _child_triangle_run(level, side, repeat):
    return _run_child("triangle", level, side, repeat)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "--child":
        kind, *a = argv[1:]
        if kind == "uniform":
            out = _child_uniform(a[0], int(a[1]), a[2], a[3], int(a[4]))
        else:
            out = _child_triangle(int(a[0]), a[1], int(a[2]))
        print(json.dumps(out))
        return 0
    if "--local" in argv:
        return main_local(argv)
    import os
    import time

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default=",".join(SIZES))
    ap.add_argument("--levels", default=",".join(map(str, LEVELS)))
    ap.add_argument("--works", default=",".join(WORKS))
    ap.add_argument("--repeat", type=int, default=3, help="warm calls per child, and rounds of children")
    ap.add_argument("--rounds", type=int, default=None, help="rounds of children per case (default --repeat)")
    ap.add_argument("--budget", type=float, default=ROUND_BUDGET, help="most seconds of rounds per case")
    ap.add_argument("--max-faces", type=int, default=MAX_FACES)
    ap.add_argument("--triangle-level", type=int, default=10)
    ap.add_argument("--no-triangle", action="store_true")
    ap.add_argument("--no-uniform", action="store_true")
    ap.add_argument("--src", default=SRC[0], help="the fourtle sources to time (default: this checkout's)")
    ap.add_argument("--before", default=None, help="other fourtle sources timed in the same run (before/after)")
    ap.add_argument("--out", default=str(ROOT / "results" / "bench_refine.json"))
    args = ap.parse_args(argv)
    SRC[0] = str(Path(args.src).resolve())
    BEFORE[0] = str(Path(args.before).resolve()) if args.before else None
    sizes = [s.strip().lower() for s in args.sizes.split(",") if s.strip()]
    levels = [int(x) for x in args.levels.split(",") if x.strip()]
    works = [w.strip() for w in args.works.split(",") if w.strip()]
    res = {"machine": platform.platform(), "python": sys.version.split()[0], "cpus": os.cpu_count(),
           "repeat": args.repeat, "started": time.strftime("%Y-%m-%d %H:%M:%S"), "load_start": load(),
           "mesh": "Triangle qaA of the unit square, Gmsh 4.1 binary (meshio)", "src": SRC[0], "before_src": BEFORE[0], "rows": [],
           "skipped": []}
    print(f"fourtle from {SRC[0]}; peer/us = peer s / fourtle s (target >= 2); /copy = fourtle s / copy s (target <= 10;"
          " <= 3 one triangle); load = 1-min load average; cpu = process CPU seconds (less sensitive to the load)")
    print(HEADER + (HEADER_BEFORE if BEFORE[0] else ""))
    if BEFORE[0]:
        print(f"before = fourtle from {BEFORE[0]} in the same run; cpu b/a = before CPU s / fourtle CPU s")
    if not args.no_uniform:
        skip = skipped(sizes, levels, args.max_faces)
        res["skipped"] = [{"size": s, "level": L, "faces_about": f} for s, L, f in skip]
        for s in sizes:
            lv = [L for L in levels if (s, L) not in {(a, b) for a, b, _ in skip}]
            for L in lv:  # the JSON rewritten after every level: a run cut short keeps what it measured
                res["rows"] += run_uniform([s], [L], args.repeat, works, args.max_faces, echo=True,
                                           rounds=args.rounds, budget=args.budget)
                Path(args.out).parent.mkdir(parents=True, exist_ok=True)
                Path(args.out).write_text(json.dumps(res, indent=2) + "\n")
        for s, L, f in skip:
            print(f"skipped: {s} level {L} (about {f:,} faces, over {args.max_faces:,})")
    if not args.no_triangle:
        res["rows"] += run_one_triangle(args.triangle_level, args.repeat, echo=True)
    res["load_end"] = load()
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(res, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
