"""Local refinement at scale (issue 20 item 3): fourtle's 4T-LE step against scikit-fem's
red-green-blue refinement, the disc-at-a-corner benchmark, to 10 M elements, in one run.

A gmsh Delaunay mesh of the L-shape ``[-1, 1]² \\ (0, 1] × [-1, 0)`` (``--size``, 0.07: 1 712
elements); step ``k = 0, 1, …`` marks the elements that meet the disc of radius ``0.3·0.7^k``
around the re-entrant corner (:func:`fourtle.core.marking.near_point`, on each method's own mesh,
not timed) and refines them: ``rivara.refine_step(mesh, mask)`` against
``skfem.MeshTri.refined(indices)``, the two alternated ``--repeat`` times from the same mesh
(medians).  The steps go on until one makes at least ``--max-elements``.

Per step: elements in and out, *touched* (the elements the step cuts plus those it makes: the
work of a local step), the seconds of both and their ratio, fourtle's µs per touched element,
its peak memory during the step per element made (the process's high-water resident size,
reset before the step, minus the resident size before it) and the bytes the new mesh holds per
element (its arrays, the edge structures handed to the next step, the exact coordinates), and the
1-minute load average.  Prints a table, writes ``benchmarks/results/bench_local.json``.

    python benchmarks/bench_local.py [--max-elements 1000000] [--repeat 1] [--size 0.07]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT))
from _timing import peak_rss, reset_peak, rss_now  # noqa: E402


def _load() -> float:
    return os.getloadavg()[0]


def held_bytes(m) -> int:
    """The bytes a LocalMesh holds: its arrays, the edge structures, the exact coordinates (a
    Python integer of a coordinate's size per object entry)."""
    total = sum(a.nbytes for a in (m.triangles, m.longest, m.origin, m.parent, m.points()))
    total += sum(a.nbytes for a in m.cache.get("adjacency", ()))
    if m.bisected is not None:
        total += m.bisected.nbytes
    for X, Y, _ in m.xy.chunks:
        for V in (X, Y):
            total += V.nbytes
            if V.dtype == object and V.size:
                total += V.size * sys.getsizeof(int(V[V.size // 2]))
    return total


def run_local(max_elements: int = 1_000_000, repeat: int = 1, size: float = 0.07) -> list[dict]:
    """The table's rows, one per step (see the module docstring for the keys)."""
    import skfem

    from bench_refine import lshape_mesh
    from fourtle.core import marking, rivara
    from fourtle.io.mesh_read import read_mesh

    mesh = read_mesh(lshape_mesh(Path(tempfile.mkdtemp()) / "lshape.msh", size))
    ours = rivara.from_trimesh(mesh)
    theirs = skfem.MeshTri(mesh.points.T.copy(), mesh.triangles.T.copy())
    budget = 1 << 40  # the benchmark measures memory, the step's budget check must not refuse it
    rows = []
    k = 0
    while ours.n_elements < max_elements:
        r = 0.3 * 0.7**k
        m_ours = marking.near_point(ours.points(), ours.triangles, 0.0, 0.0, r)
        idx = np.flatnonzero(marking.near_point(theirs.p.T, theirs.t.T, 0.0, 0.0, r))
        t_ours, t_theirs, loads = [], [], []
        peak = None
        for i in range(repeat):
            loads.append(_load())
            before = rss_now()
            ok = reset_peak()
            t0 = time.perf_counter()
            nxt, info = rivara.refine_step(ours, m_ours, max_bytes=budget)
            t_ours.append(time.perf_counter() - t0)
            if i == 0 and ok:
                peak = peak_rss() - before
            if i < repeat - 1:
                del nxt
            t0 = time.perf_counter()
            their_next = theirs.refined(idx)
            t_theirs.append(time.perf_counter() - t0)
            if i < repeat - 1:
                del their_next
        loads.append(_load())
        fo, sk = statistics.median(t_ours), statistics.median(t_theirs)
        T_in, T_out, kept = ours.n_elements, nxt.n_elements, info["kept"]
        touched = (T_in - kept) + (T_out - kept)
        row = {"step": k + 1, "radius": r, "elements_in": T_in, "elements_out": T_out, "marked": info["marked"],
               "touched": touched, "fourtle_s": fo, "skfem_s": sk, "ratio": sk / fo,
               "us_per_touched": fo / touched * 1e6, "us_per_element_out": fo / T_out * 1e6,
               "peak_bytes_per_element": None if peak is None else peak / T_out,
               "held_bytes_per_element": held_bytes(nxt) / T_out,
               "skfem_elements_out": int(their_next.t.shape[1]), "load": statistics.mean(loads)}
        rows.append(row)
        print(f"  step {k + 1}: {T_out:,} / {row['skfem_elements_out']:,} elements, {fo:.3f} / {sk:.3f} s, "
              f"load {row['load']:.2f}", file=sys.stderr, flush=True)
        ours, theirs = nxt, their_next
        del nxt, their_next
        k += 1
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-elements", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--size", type=float, default=0.07)
    args = ap.parse_args(argv)
    rows = run_local(args.max_elements, args.repeat, args.size)
    print(f"disc 0.3·0.7^k at the re-entrant corner of a gmsh L-shape (size {args.size}); "
          f"time = median of {args.repeat} alternated runs of the step; ratio = scikit-fem / fourtle")
    print(f"{'step':>4} {'elements in':>11} {'out':>11} {'touched':>10} {'fourtle s':>9} {'skfem s':>8} "
          f"{'ratio':>6} {'µs/touched':>10} {'peak B/el':>9} {'held B/el':>9} {'skfem out':>10} {'load':>5}")
    for r in rows:
        pk = "-" if r["peak_bytes_per_element"] is None else f"{r['peak_bytes_per_element']:.0f}"
        print(f"{r['step']:>4} {r['elements_in']:>11,} {r['elements_out']:>11,} {r['touched']:>10,} "
              f"{r['fourtle_s']:>9.3f} {r['skfem_s']:>8.3f} {r['ratio']:>6.2f} {r['us_per_touched']:>10.3f} "
              f"{pk:>9} {r['held_bytes_per_element']:>9.0f} {r['skfem_elements_out']:>10,} {r['load']:>5.2f}")
    out = ROOT / "results" / "bench_local.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"machine": platform.platform(), "python": sys.version.split()[0],
                               "command": " ".join(["python", "benchmarks/bench_local.py"] + sys.argv[1:]),
                               "size": args.size, "repeat": args.repeat, "rows": rows}, indent=2))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
