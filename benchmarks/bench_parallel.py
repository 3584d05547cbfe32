"""The mesh report by chunks and over both cores (issue 20 item 5): what ``fourtle analyze --mesh F --json``
does, file in, JSON out, in one process (one shot: today's report), in one process by chunks, in 2 processes
(``concurrent.futures``, ``--workers 2``) and on a local Dask cluster of 2 worker processes
(``--scheduler local-dask --workers 2``), all by the chunks fourtle makes for 2 workers, at 100 k and 1 M elements (10 M with ``--10m``: the
one-shot report, 2 processes and Dask, once each: ~7 GB and ~1 minute for the one shot).

Each (size, mode) runs in a fresh subprocess (cold: start-up of the pool or cluster included, imports not),
``--repeat`` times, the modes alternated (one round of every mode, then the next round: a load that comes and
goes falls on every mode alike); each run prints its seconds, its CPU seconds (the main process and its
children: the workers), the peak resident size of the main process (``VmHWM``: its own, where ``ru_maxrss``
would start from this script's) and of each worker (forked: ``ru_maxrss`` is its own;
imports included, ~80 MB per process; a forked worker's counts the pages of the inherited mesh it read, shared
with the main process: the most memory of its own it held after a chunk, ``smaps_rollup``'s private pages, is
in the table after the runs) and the load average (1 min) before and after; the table after the
runs gives each mode's median seconds and its speed-up: the one-shot report's median over the mode's median,
of the same size; and its critical CPU seconds (:func:`critical`: the main process's CPU seconds and its
busiest worker's) with the one shot's over them: the speed-up on free cores (other users' processes take
cores, not CPU time: on this shared machine the wall-clock speed-up of two workers is bounded by the cores
the others leave).  The JSONs' sha256 are printed: every mode gives the same text.

Each worker process starts its own session (``os.setsid``; ``BENCH_SETSID=0`` not): this kernel schedules by
autogroup, the processes of one session sharing one session's CPU time when others load the machine, which would
make two workers as fast as one whatever the code does (a report run from two shells would not be).

The meshes are Shewchuk's Triangle meshes of the unit square (``qaA``), as in ``bench_scale.py``, kept in
``--cache``.

    flock /work/wt/notes/bench.lock python benchmarks/bench_parallel.py [--sizes 100k,1m] [--10m] [--modes ...] [--repeat 3]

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
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import peak_rss  # noqa: E402
from bench_scale import AREAS, make_mesh  # noqa: E402

MODES = {
    "one-shot": "1 process, one shot (today)",
    "chunks": "1 process, chunks",
    "workers2": "2 processes (concurrent.futures)",
    "dask2": "Dask local cluster, 2 workers",
}


def load() -> float:
    return os.getloadavg()[0]


def cpu() -> tuple[float, float]:
    """CPU seconds (user + system) of this process and of its children waited for (the pool's workers)."""
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime, c.ru_utime + c.ru_stime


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
    c0 = cpu()
    t0 = time.perf_counter()
    workers, workers_cpu, workers_private = {}, {}, {}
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
        workers_cpu = {str(p): v for p, v in getattr(r, "workers_cpu", {}).items() if p != os.getpid()}
        workers_private = {str(p): v for p, v in getattr(r, "workers_private", {}).items() if p != os.getpid()}
        chunks = getattr(r, "chunks", 1)
    sec = time.perf_counter() - t0
    c1 = cpu()
    main_peak = peak_rss()
    print(json.dumps({"elements": n, "seconds": sec, "read_s": t_read, "load_before": l0, "load_after": load(),
                      "cpu_main_s": c1[0] - c0[0], "cpu_children_s": c1[1] - c0[1], "worker_cpu_s": workers_cpu,
                      "worker_private_bytes": workers_private,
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


def critical(r: dict) -> float:
    """The CPU seconds on the run's longest path: the main process's, plus its busiest worker's (the workers run
    side by side; the main process waits for them).  On a machine whose cores are free, the run's seconds; on a
    loaded one, what the run would take on free cores (other users' processes take the cores, not CPU time)."""
    return r["cpu_main_s"] + max(r.get("worker_cpu_s", {}).values(), default=0.0)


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
    ap.add_argument("--10m", dest="ten_m", action="store_true", help="also 10 M elements (one shot, 2 processes, Dask: once each)")
    ap.add_argument("--modes", default=",".join(MODES))
    ap.add_argument("--repeat", type=int, default=3, help="runs of each mode, alternated (10 M: once)")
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
    from _timing import compile_sources  # benchmarks/ is on sys.path when a script runs

    print(compile_sources(Path(__file__).resolve().parent.parent / "src"))
    print(f"bench_parallel: {platform.node()}, {os.cpu_count()} cores, python {platform.python_version()}, "
          f"{args.repeat} run(s) of each mode, alternated")
    head = f"{'size':>6} {'elements':>10}  {'mode':<34} {'s':>7} {'cpu s':>11} {'main MB':>8} " \
           f"{'workers MB':>14} {'total MB':>9} {'B/elem':>7}  load      sha256"
    for s in sizes:
        path = cache / f"triangle_{s}.msh"
        if not path.exists():
            make_mesh(path, AREAS[s])
        modes = [m for m in args.modes.split(",") if m]
        repeat = args.repeat
        if s == "10m":
            modes = [m for m in modes if m in ("one-shot", "workers2", "dask2")] or ["workers2"]
            repeat = 1
        print(head)
        runs: dict = {m: [] for m in modes}
        for _ in range(repeat):
            for mode in modes:
                r = run_child(path, mode, args.chunk)
                runs[mode].append(r)
                wk = list(r["worker_peak_bytes"].values())
                total = r["main_peak_bytes"] + sum(wk)
                wtxt = "+".join(mb(w) for w in wk) or "-"
                n = r["elements"]
                cpu_txt = f"{r['cpu_main_s']:.2f}+{r['cpu_children_s']:.2f}"
                print(f"{s:>6} {n:>10,}  {MODES[mode]:<34} {r['seconds']:7.2f} {cpu_txt:>11} "
                      f"{mb(r['main_peak_bytes']):>8} {wtxt:>14} {mb(total):>9} {total / n:7.0f}  "
                      f"{r['load_before']:.1f}→{r['load_after']:.1f}  {r['sha256']}", flush=True)
        shas = {r["sha256"] for rs in runs.values() for r in rs}
        base = statistics.median(r["seconds"] for r in runs["one-shot"]) if runs.get("one-shot") else None
        base_cpu = statistics.median(critical(r) for r in runs["one-shot"]) if runs.get("one-shot") else None
        print(f"{s}: medians of {repeat} (the speed-up: the one shot's median over the mode's); "
              f"{'the same JSON in every run' if len(shas) == 1 else 'JSONs DIFFER: ' + ', '.join(sorted(shas))}")
        for mode in modes:
            rs = runs[mode]
            med = statistics.median(r["seconds"] for r in rs)
            total = max(r["main_peak_bytes"] + sum(r["worker_peak_bytes"].values()) for r in rs)
            sp = base / med if base else None
            loads = [r["load_before"] for r in rs] + [r["load_after"] for r in rs]
            crit = statistics.median(critical(r) for r in rs)
            sp_cpu = base_cpu / crit if base_cpu else None
            row = {"size": s, "mode": mode, "mode_name": MODES[mode], "runs": rs, "elements": rs[0]["elements"],
                   "seconds_median": med, "speedup_vs_one_shot": sp, "total_peak_bytes_max": total,
                   "critical_cpu_s_median": crit, "speedup_on_free_cores": sp_cpu,
                   "main_peak_bytes_max": max(r["main_peak_bytes"] for r in rs),
                   "worker_peak_bytes_max": max((max(r["worker_peak_bytes"].values(), default=0) for r in rs)),
                   "worker_private_bytes_max": max((max(r.get("worker_private_bytes", {}).values(), default=0)
                                                    for r in rs)),
                   "load_min": min(loads), "load_max": max(loads), "sha256": rs[0]["sha256"]}
            rows.append(row)
            print(f"    {MODES[mode]:<34} {med:7.2f} s  {(f'{sp:.2f}×' if sp else '-'):>6}  "
                  f"critical CPU {crit:6.2f} s {(f'{sp_cpu:.2f}×' if sp_cpu else '-'):>6}  "
                  f"main ≤ {mb(row['main_peak_bytes_max'])} MB, each worker ≤ {mb(row['worker_peak_bytes_max'])} MB "
                  f"({mb(row['worker_private_bytes_max'])} MB its own), "
                  f"total ≤ {mb(total)} MB  (load {min(loads):.1f}–{max(loads):.1f})", flush=True)
        save(Path(args.out), rows)  # after each size (a run cut short keeps the sizes done)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
