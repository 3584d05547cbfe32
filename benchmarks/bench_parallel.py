"""The mesh report by chunks and over both cores (issue 20 item 5): what ``fourtle analyze --mesh F --json``
does, file in, JSON out, in one process (one shot: today's report), in one process by chunks, in 2 processes
(``concurrent.futures``, ``--workers 2``) and on a local Dask cluster of 2 worker processes
(``--scheduler local-dask --workers 2``), all by the chunks fourtle makes for 2 workers, at 100 k and 1 M elements (10 M with ``--10m``: by chunks only,
2 processes; the one-shot report of 10 M elements is ~10 times the memory and ~2 times the lock's 5 minutes).

Each (size, mode) runs in a fresh subprocess, once (cold: start-up of the pool or cluster included, imports
not); seconds, the speed-up over the one-shot report of the same size, the peak resident size of the main
process and of each worker (``ru_maxrss``: imports included, ~80 MB per process) and their sum, and the
load average (1 min) before and after.  The JSONs' sha256 are printed: every mode gives the same text.

Each worker process starts its own session (``os.setsid``; ``BENCH_SETSID=0`` not): this kernel schedules by
autogroup, the processes of one session sharing one session's CPU time when others load the machine, which would
make two workers as fast as one whatever the code does (a report run from two shells would not be).

The meshes are Shewchuk's Triangle meshes of the unit square (``qaA``), as in ``bench_scale.py``, kept in
``--cache``.

    flock /work/wt/notes/bench.lock python benchmarks/bench_parallel.py [--sizes 100k,1m] [--10m] [--modes ...]

Prints a table and writes benchmarks/results/bench_parallel.json (the rows of this run merged into the file's
rows of other sizes).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_scale import AREAS, make_mesh  # noqa: E402

MODES = {
    "one-shot": "1 process, one shot (today)",
    "chunks": "1 process, chunks",
    "workers2": "2 processes (concurrent.futures)",
    "dask2": "Dask local cluster, 2 workers",
}


def load() -> float:
    return os.getloadavg()[0]


def child(path: str, mode: str, chunk: int) -> None:
    import fourtle.core.mesh_analysis  # noqa: F401
    import fourtle.io.mesh_read  # noqa: F401
    import meshio  # noqa: F401
    from fourtle.core import mesh_chunks as C

    if mode == "dask2":
        import dask.distributed  # noqa: F401  (the import is not the report's)
    if os.environ.get("BENCH_SETSID", "1") == "1":
        # each worker its own session: with autogroup scheduling the processes of one session share one
        # session's CPU time, so on a machine loaded by others two workers would get one worker's time
        C.WORKER_INITIALIZER = os.setsid
    l0 = load()
    t0 = time.perf_counter()
    workers = {}
    if mode == "one-shot":
        from fourtle.core.mesh_analysis import analyze_mesh
        from fourtle.io.mesh_read import read_mesh

        rep = analyze_mesh(read_mesh(path), 0)
        out, n = rep.to_json(), rep.n_elements
        t_read = None
    else:
        mesh = C.read_mesh_arrays(path)
        t_read = time.perf_counter() - t0
        kw = {"chunks": {}, "workers2": {"workers": 2}, "dask2": {"workers": 2, "scheduler": "local-dask"}}[mode]
        # the chunks of the 2-worker run in every mode (the comparison is then of the engines alone)
        k = chunk or C.default_chunk(mesh.n_elements, 2)
        r = C.analyze_chunked(mesh, 0, chunk_elements=k, **kw)
        out, n = r.to_json(), r.n_elements
        workers = {str(p): v for p, v in getattr(r, "workers", {}).items() if p != os.getpid()}
        chunks = getattr(r, "chunks", 1)
    sec = time.perf_counter() - t0
    main_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    print(json.dumps({"elements": n, "seconds": sec, "read_s": t_read, "load_before": l0, "load_after": load(),
                      "main_peak_bytes": main_peak, "worker_peak_bytes": workers,
                      "chunks": None if mode == "one-shot" else chunks,
                      "sha256": hashlib.sha256(out.encode()).hexdigest()[:16]}))


def run_child(path: Path, mode: str, chunk: int) -> dict:
    env = dict(os.environ)
    src = str(Path(__file__).resolve().parent.parent / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    r = subprocess.run([sys.executable, __file__, "--child", str(path), mode, str(chunk)], env=env,
                       capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(f"{mode} on {path} failed:\n{r.stderr}")
    return json.loads(r.stdout.strip().splitlines()[-1])


def mb(b) -> str:
    return f"{b / 1e6:,.0f}"


def save(out: Path, rows: list) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    old = json.loads(out.read_text())["rows"] if out.exists() else []
    done = {(x["size"], x["mode"]) for x in rows}
    keep = [r for r in old if (r["size"], r["mode"]) not in done]
    out.write_text(json.dumps({"machine": {"node": platform.node(), "cores": os.cpu_count(),
                                           "python": platform.python_version()},
                               "rows": keep + rows}, indent=2) + "\n")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="100k,1m")
    ap.add_argument("--10m", dest="ten_m", action="store_true", help="also 10 M elements (2 processes only)")
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--chunk", type=int, default=0, help="elements per chunk (default: fourtle's default)")
    ap.add_argument("--cache", default="/tmp/fourtle_bench_scale", help="where the meshes are kept")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parent / "results" / "bench_parallel.json"))
    ap.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        return child(args.child[0], args.child[1], int(args.child[2]))
    sizes = [s for s in args.sizes.split(",") if s]
    if args.ten_m and "10m" not in sizes:
        sizes.append("10m")
    cache = Path(args.cache)
    cache.mkdir(parents=True, exist_ok=True)
    rows = []
    print(f"bench_parallel: {platform.node()}, {os.cpu_count()} cores, python {platform.python_version()}")
    head = f"{'size':>6} {'elements':>10}  {'mode':<34} {'s':>8} {'speed-up':>8} {'main MB':>8} " \
           f"{'workers MB':>14} {'total MB':>9} {'B/elem':>7}  load      sha256"
    print(head)
    for s in sizes:
        path = cache / f"triangle_{s}.msh"
        if not path.exists():
            make_mesh(path, AREAS[s])
        modes = [m for m in args.modes.split(",") if m]
        if s == "10m":
            modes = [m for m in modes if m == "workers2"] or ["workers2"]
        base = None
        for mode in modes:
            r = run_child(path, mode, args.chunk)
            n = r["elements"]
            if mode == "one-shot":
                base = r["seconds"]
            wk = list(r["worker_peak_bytes"].values())
            total = r["main_peak_bytes"] + sum(wk)
            sp = base / r["seconds"] if base else None
            row = {"size": s, "mode": mode, "mode_name": MODES[mode], **r,
                   "total_peak_bytes": total, "speedup_vs_one_shot": sp}
            rows.append(row)
            wtxt = "+".join(mb(w) for w in wk) or "-"
            print(f"{s:>6} {n:>10,}  {MODES[mode]:<34} {r['seconds']:8.2f} {(f'{sp:.2f}×' if sp else '-'):>8} "
                  f"{mb(r['main_peak_bytes']):>8} {wtxt:>14} {mb(total):>9} {total / n:7.0f}  "
                  f"{r['load_before']:.1f}→{r['load_after']:.1f}  {r['sha256']}", flush=True)
        save(Path(args.out), rows)  # after each size (a run cut short keeps the sizes done)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
