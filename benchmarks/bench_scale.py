"""fourtle at scale against its peers (issue 20): the issue's whole table, in one run.

Rows (``--works``, default all four):

* **report**: what ``fourtle analyze --mesh F --json`` does, file in, JSON out (``read_mesh(F)`` →
  ``analyze_mesh(mesh)`` → ``report.to_json()``) against the float floor, ``meshio.read(F)`` and
  the three float angles of every element with numpy; 10 k / 100 k / 1 M elements (10 M with
  ``--10m``); and whether the cost per element is flat (±30 % of its median over the sizes).
* **uniform**: uniform refinement of a whole mesh (arrays in: ``from_arrays`` → ``refine_trimesh``)
  to levels 1–4 against matplotlib's ``UniformTriRefiner`` and scikit-fem's ``MeshTri.refined(L)``
  (the same faces, counted) and against a copy of fourtle's output arrays; cases of more than
  ``--max-faces`` output faces are left out (said below the table).  From ``bench_refine.run_uniform``
  when that exists (``--own`` uses the one here).
* **local**: local refinement, the disc ``0.3·0.7^k`` at the re-entrant corner of a gmsh L-shape,
  step after step up to the largest size's elements (10 M with ``--10m``), against scikit-fem's
  red-green-blue refinement of the same marking; µs per touched element (the elements a step cuts
  and makes).
  From ``bench_local.run_local`` when that exists (``--own`` uses the one here).
* **triangle**: ``refine(preset("T1"), 10)`` (1 048 576 faces), cold (the first call of a fresh
  process) and cached, against a copy of its output arrays.

Every measurement runs in fresh subprocesses (``--repeat`` rounds; the round alternates fourtle
and its peers, the order reversed every other round): *cold* is a process's first call (after its
imports, which are not timed), *warm* its next calls (at least 1, up to 5 within a second); the table
gives the medians over the rounds.  Peak memory is the process's peak resident size during the
first call (``VmHWM``, reset before it) minus its size before it, per element (per face, per touched
element); not ``ru_maxrss``, which a child inherits from this script's own peak.
The load average (1 min) is beside every number: this machine has 2 cores shared by many people,
so the ratios measured in one run are the result, not the seconds.

Each row has the issue's target and a *holds* column, PASS or MISS, decided from the ratios as
printed (two decimals; both cold and warm where the target applies to both), so the table agrees
with its own numbers.

``--lock FILE`` takes ``flock FILE`` for the rounds and holds it at most 4.5 minutes at a time (a
long run lets others measure in between; no round runs without it).  ``--append`` merges the rows into the JSON already
written (a run split by ``--sizes`` or ``--works``); ``--table`` prints the table of the JSON without
measuring (the README's Performance table).

    python benchmarks/bench_scale.py [--repeat 3] [--10m] [--sizes 10k,100k,1m] [--works report,uniform,local,triangle]
        [--quick] [--lock /work/wt/notes/bench.lock] [--append] [--table]

Prints the table and writes benchmarks/results/bench_scale.json.
"""

from __future__ import annotations

import argparse
import contextlib
import hashlib
import io
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

from _timing import peak_rss, reset_peak, rss_now  # benchmarks/ is on sys.path when a script runs

HERE = Path(__file__).resolve().parent

#: Triangle's maximum area per size (unit square): about 1 k (tests), 10 k, 100 k, 1 M, 10 M elements
AREAS = {"1k": 1.55e-3, "10k": 1.55e-4, "100k": 1.55e-5, "1m": 1.55e-6, "10m": 1.55e-7}
SIZE_ELEMENTS = {"1k": 1_000, "10k": 10_000, "100k": 100_000, "1m": 1_000_000, "10m": 10_000_000}

#: the issue's targets: work -> (measure, op, bound, applies to); measure "a/b" is a's time over b's
TARGETS = {
    "report": ("fourtle/floor", "<=", 5.0, "both"),
    "report flat": ("max |µs/el - median|/median", "<=", 0.30, "both"),
    "uniform matplotlib": ("matplotlib/fourtle", ">=", 2.0, "both"),
    "uniform scikit-fem": ("scikit-fem/fourtle", None, None, "both"),
    "uniform copy": ("fourtle/copy", "<=", 10.0, "both"),
    "local": ("scikit-fem/fourtle", ">=", 1.5, "both"),
    "local linear": ("max |µs/touched - median|/median", None, None, "both"),
    "triangle": ("fourtle/copy", "<=", 3.0, "cold"),
}

COLUMNS = ["work", "size", "elements", "case", "fourtle s cold / warm", "µs per", "µs cold / warm", "vs",
           "vs s cold / warm", "measure", "ratio cold / warm", "target", "holds", "peak B/el", "load"]


def load() -> float:
    return os.getloadavg()[0]




# ------------------------------------------------------------------ the table and its verdicts
def shown(x: float | None) -> float | None:
    """A ratio as the table prints it (two decimals): the verdict is taken on this."""
    return None if x is None else round(float(x), 2)


def meets(value: float | None, op: str | None, bound: float | None) -> bool | None:
    if value is None or op is None:
        return None
    return value <= bound if op == "<=" else value >= bound


def verdict(row: dict) -> str:
    """PASS / MISS / '—' (no target or no number) of ``row``'s printed ratios against its target."""
    _, op, bound, applies = TARGETS[row["target_key"]]
    if op is None:
        return "—"
    which = ("ratio_cold", "ratio_warm") if applies == "both" else (f"ratio_{applies}",)
    got = [meets(shown(row.get(k)), op, bound) for k in which]
    got = [g for g in got if g is not None]
    if not got:
        return "—"
    return "PASS" if all(got) else "MISS"


def target_text(key: str) -> str:
    _, op, bound, applies = TARGETS[key]
    if op is None:
        return "—"
    return f"{'≤' if op == '<=' else '≥'} {bound:g}" + (f" ({applies})" if applies != "both" else "")


def ratio(measure: str, f: float | None, v: float | None) -> float | None:
    if f is None or v is None or f <= 0 or v <= 0:
        return None
    return f / v if measure.startswith("fourtle/") else v / f


def make_row(target_key: str, *, work: str, size: str, elements: int | None, case: str, units: int | None,
             unit: str | None = None, f_cold=None, f_warm=None, vs="", v_cold=None, v_warm=None, peak=None,
             peak_units: int | None = None, load_avg=None, ratio_cold=None, ratio_warm=None, **extra) -> dict:
    """One printed row; the ratios from the times unless given (the spread rows), then the verdict.

    ``units``: what the µs are per (``unit``: element, face, touched); ``peak`` bytes are per
    ``peak_units`` (default ``units``: the output's elements)."""
    peak_units = peak_units or units
    measure = TARGETS[target_key][0]
    row = {"work": work, "size": size, "elements": elements, "case": case, "units": units,
           "fourtle_cold_s": f_cold, "fourtle_warm_s": f_warm, "vs": vs, "vs_cold_s": v_cold, "vs_warm_s": v_warm,
           "measure": measure, "target_key": target_key,
           "ratio_cold": ratio_cold if ratio_cold is not None else ratio(measure, f_cold, v_cold),
           "ratio_warm": ratio_warm if ratio_warm is not None else ratio(measure, f_warm, v_warm),
           "target": target_text(target_key), "unit": unit,
           "peak_bytes_per_element": None if peak is None or not peak_units else peak / peak_units,
           "load": load_avg, **extra}
    for k in ("cold", "warm"):
        s = row[f"fourtle_{k}_s"]
        row[f"us_per_unit_{k}"] = None if s is None or not units else 1e6 * s / units
    row["holds"] = verdict(row)
    return row


def spread(values: list) -> float | None:
    """max |v − median| / median of the values as printed (µs, two decimals)."""
    vals = [round(v, 2) for v in values if v is not None]
    if len(vals) < 2:
        return None
    med = statistics.median(vals)
    return max(abs(v - med) for v in vals) / med if med > 0 else None


def _num(x, fmt: str) -> str:
    return "—" if x is None else format(x, fmt)


def _pair(a, b, fmt: str) -> str:
    return f"{_num(a, fmt)} / {_num(b, fmt)}"


def cells(row: dict) -> list:
    """The printed cells of a row: seconds to 4 significant digits, µs and ratios to two decimals."""
    return [row["work"], row["size"], f"{row['elements']:,}" if row["elements"] else "—", row["case"],
            _pair(row["fourtle_cold_s"], row["fourtle_warm_s"], ".4g"), row.get("unit") or "—",
            _pair(row["us_per_unit_cold"], row["us_per_unit_warm"], ".2f"), row["vs"] or "—",
            _pair(row["vs_cold_s"], row["vs_warm_s"], ".4g"), row["measure"],
            _pair(row["ratio_cold"], row["ratio_warm"], ".2f"), row["target"], row["holds"],
            _num(row["peak_bytes_per_element"], ".0f"), _num(row["load"], ".1f")]


#: the README's columns (the same cells, fewer of them)
README_COLUMNS = ["work", "size", "case", "fourtle s cold / warm", "µs per", "µs cold / warm", "vs", "ratio cold / warm",
                  "target", "holds", "peak B/el", "load"]


def table(rows: list, columns: list = COLUMNS) -> str:
    """The rows as a Markdown table (aligned, so it reads in a terminal too)."""
    pick = [COLUMNS.index(c) for c in columns]
    body = [columns] + [[cells(r)[i] for i in pick] for r in rows]
    w = [max(len(str(b[i])) for b in body) for i in range(len(columns))]
    line = lambda c: "| " + " | ".join(str(x).ljust(w[i]) for i, x in enumerate(c)) + " |"  # noqa: E731
    return "\n".join([line(columns), "|" + "|".join("-" * (n + 2) for n in w) + "|"] + [line(c) for c in body[1:]])


def parse_table(text: str) -> list:
    """The printed table back as dicts of strings (what a reader sees), one per row."""
    out = []
    columns = COLUMNS
    for ln in text.splitlines():
        if not ln.startswith("| "):
            continue
        got = [c.strip() for c in ln.strip().strip("|").split(" | ")]
        if got[0] == COLUMNS[0]:
            columns = got
            continue
        out.append(dict(zip(columns, got)))
    return out


# ------------------------------------------------------------------ the works (in the children)
def _meshio_quiet():
    return contextlib.redirect_stdout(io.StringIO())


def work_report_fourtle(path: str) -> str:
    from fourtle.core.mesh_analysis import analyze_mesh
    from fourtle.io.mesh_read import read_mesh

    return analyze_mesh(read_mesh(path), 0).to_json()


def work_report_floor(path: str):
    import warnings

    import meshio
    import numpy as np

    with warnings.catch_warnings(), _meshio_quiet():
        warnings.simplefilter("ignore")
        m = meshio.read(path)
    p = np.asarray(m.points)[:, :2]
    t = np.concatenate([c.data for c in m.cells if c.type == "triangle"])
    P0, P1, P2 = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    out = []
    for a, b, c in ((P0, P1, P2), (P1, P2, P0), (P2, P0, P1)):
        u, v = b - a, c - a
        cross = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
        out.append(np.arctan2(cross, (u * v).sum(axis=1)))
    return np.degrees(np.stack(out, axis=1))


def _arrays(npz: str):
    import numpy as np

    with np.load(npz) as z:
        return z["points"], z["triangles"]


def work_uniform_fourtle(inp):
    from fourtle.core.mesh_refine import refine_trimesh
    from fourtle.io.mesh_read import from_arrays

    (p, t), level = inp
    return refine_trimesh(from_arrays(p, t), level)


def work_uniform_matplotlib(inp):
    from matplotlib.tri import Triangulation, UniformTriRefiner

    (p, t), level = inp
    return UniformTriRefiner(Triangulation(p[:, 0], p[:, 1], t)).refine_triangulation(subdiv=level)


def work_uniform_skfem(inp):
    import numpy as np
    import skfem

    (p, t), level = inp
    return skfem.MeshTri(np.ascontiguousarray(p.T), np.ascontiguousarray(t.T)).refined(level)


def work_triangle(level: int):
    from fourtle import preset, refine

    return refine(preset("T1"), level)


def _out_arrays(out) -> list:
    import numpy as np

    return [v for v in vars(out).values() if isinstance(v, np.ndarray)]


def _faces(out) -> int:
    if hasattr(out, "triangles"):
        return int(out.triangles.shape[0])
    if hasattr(out, "faces"):
        return int(out.faces.shape[0])
    return int(out.t.shape[1])  # scikit-fem


def _setup(kind: str, a: dict):
    """``(work function, its input, copy the output?)`` of a child ``kind``; imports inside."""
    if kind == "report-fourtle":
        import fourtle.core.mesh_analysis  # noqa: F401
        import fourtle.io.mesh_read  # noqa: F401
        import meshio  # noqa: F401  (read_mesh imports it inside)
        return work_report_fourtle, a["path"], False
    if kind == "report-floor":
        import meshio  # noqa: F401
        import numpy  # noqa: F401
        return work_report_floor, a["path"], False
    if kind.startswith("uniform-"):
        fn = {"uniform-fourtle": work_uniform_fourtle, "uniform-matplotlib": work_uniform_matplotlib,
              "uniform-skfem": work_uniform_skfem}[kind]
        if kind == "uniform-fourtle":
            import fourtle.core.mesh_refine  # noqa: F401
            import fourtle.io.mesh_read  # noqa: F401
        elif kind == "uniform-matplotlib":
            import matplotlib.tri  # noqa: F401
        else:
            import skfem  # noqa: F401
        return fn, (_arrays(a["npz"]), a["level"]), kind == "uniform-fourtle"
    if kind == "triangle":
        import fourtle  # noqa: F401
        return work_triangle, a["level"], True
    raise SystemExit(f"unknown child {kind!r}")


def measure(kind: str, a: dict, *, warm_max: int = 5, warm_budget: float = 1.0) -> dict:
    """One fresh process's measurement (run in the child; the tests call it in-process)."""
    t0 = time.perf_counter()
    fn, inp, copy = _setup(kind, a)
    t_setup = time.perf_counter() - t0
    base = rss_now()
    reset_peak()  # the call's own peak, not the set-up's (reading the mesh)
    loads = [load()]
    t0 = time.perf_counter()
    out = fn(inp)
    cold = time.perf_counter() - t0
    peak = peak_rss() - base
    loads.append(load())
    res = {"kind": kind, "setup_s": t_setup, "cold_s": cold, "peak_bytes": peak}
    if isinstance(out, str):
        res["sha256"] = hashlib.sha256(out.encode()).hexdigest()[:16]
    elif not kind.startswith("report"):
        res["faces"] = _faces(out)
    warm, copies = [], []

    def copy_out(o):
        arrays = _out_arrays(o)
        for _ in range(3):
            t0 = time.perf_counter()
            c = [x.copy() for x in arrays]
            copies.append(time.perf_counter() - t0)
            del c

    if copy:
        copy_out(out)
    del out
    while len(warm) < 1 or (len(warm) < warm_max and sum(warm) < warm_budget):
        loads.append(load())
        t0 = time.perf_counter()
        out = fn(inp)
        warm.append(time.perf_counter() - t0)
        if copy:
            copy_out(out)
        del out
    loads.append(load())
    res.update(warm_s=warm, copy_s=copies, load=statistics.mean(loads))
    return res


def child_main(kind: str, args: str) -> None:
    print(json.dumps(measure(kind, json.loads(args))))


def _env() -> dict:
    env = dict(os.environ)
    src = str(HERE.parent / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def run_child(kind: str, a: dict) -> dict:
    r = subprocess.run([sys.executable, __file__, "--child", kind, json.dumps(a)], env=_env(),
                       capture_output=True, text=True)
    if r.returncode:
        raise SystemExit(f"{kind} {a} failed:\n{r.stderr}")
    return json.loads(r.stdout.strip().splitlines()[-1])


class Lock:
    """``flock`` on a file, held across rounds for at most ``budget`` seconds at a time: before a
    round that would take the hold past the budget (judged by the longest round so far), it is let go
    and taken again, so others measure in between."""

    def __init__(self, path: str | None, budget: float = 270.0):
        self.path, self.budget, self.f, self.since, self.longest = path, budget, None, 0.0, 0.0

    def acquire(self) -> None:
        import fcntl

        if self.f is None:
            self.f = open(self.path, "a")
            fcntl.flock(self.f, fcntl.LOCK_EX)
            self.since = time.monotonic()

    def release(self) -> None:
        import fcntl

        if self.f is not None:
            fcntl.flock(self.f, fcntl.LOCK_UN)
            self.f.close()
            self.f = None

    @contextlib.contextmanager
    def round(self):
        if not self.path:
            yield
            return
        if self.f is not None and time.monotonic() - self.since + self.longest > self.budget:
            self.release()
        self.acquire()
        t0 = time.monotonic()
        try:
            yield
        finally:
            self.longest = max(self.longest, time.monotonic() - t0)


def held(lock):
    """A round under ``lock`` (a :class:`Lock`, or None: no lock)."""
    return lock.round() if lock is not None else contextlib.nullcontext()


def rounds_of(kinds: list, a: dict, rounds: int, lock: str | None) -> dict:
    """``rounds`` rounds of fresh children, one per kind each, the order reversed every other round;
    per kind: the median cold, the median of the warm calls, the median copy, the median peak."""
    got = {k: [] for k in kinds}
    for r in range(rounds):
        with held(lock):
            for k in (kinds if r % 2 == 0 else kinds[::-1]):
                got[k].append(run_child(k, a))
    out = {}
    for k, rs in got.items():
        warm = [w for x in rs for w in x["warm_s"]]
        copies = [c for x in rs for c in x["copy_s"]]
        out[k] = {"cold_s": statistics.median(x["cold_s"] for x in rs), "warm_s": statistics.median(warm),
                  "copy_s": statistics.median(copies) if copies else None,
                  "peak_bytes": statistics.median(x["peak_bytes"] for x in rs),
                  "load": statistics.mean(x["load"] for x in rs), "faces": rs[0].get("faces"),
                  "sha256": sorted({x.get("sha256") for x in rs} - {None}), "runs": rs}
    return out


# ------------------------------------------------------------------ inputs
def make_mesh(path: Path, area: float) -> int:
    """Shewchuk's Triangle mesh of the unit square (``qa<area>``) written to ``path`` as Gmsh 4.1
    binary by meshio; its number of elements (bench_refine makes its meshes with this too)."""
    import meshio
    import numpy as np
    import triangle

    r = triangle.triangulate({"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])}, f"qa{area:.12f}")
    tri = r["triangles"].astype(np.int64)
    tmp = path.with_suffix(".tmp.msh")
    meshio.write(str(tmp), meshio.Mesh(r["vertices"], [("triangle", tri)]), file_format="gmsh")
    tmp.replace(path)
    return len(tri)


def triangle_mesh(cache: Path, size: str) -> tuple[Path, int]:
    """The Triangle mesh of the unit square for ``size`` (made once, :func:`make_mesh`) and its elements."""
    import meshio
    import numpy as np

    path = cache / f"triangle_{size}.msh"
    if not path.exists():
        make_mesh(path, AREAS[size])
    npz = path.with_suffix(".npz")
    if not npz.exists():
        with _meshio_quiet():
            m = meshio.read(str(path))
        t = np.concatenate([c.data for c in m.cells if c.type == "triangle"]).astype(np.int64)
        np.savez(npz.with_suffix(".tmp.npz"), points=np.asarray(m.points)[:, :2], triangles=t)
        npz.with_suffix(".tmp.npz").replace(npz)
    with np.load(npz) as z:
        return path, int(z["triangles"].shape[0])


# ------------------------------------------------------------------ the four works (in the parent)
def rows_report(cache: Path, sizes: list, rounds: int, lock) -> list:
    rows = []
    for s in sizes:
        with held(lock):  # a mesh made here (10 M: a few GB) is made under the lock too
            path, n = triangle_mesh(cache, s)
        m = rounds_of(["report-floor", "report-fourtle"], {"path": str(path)}, rounds if s != "10m" else 1, lock)
        f, v = m["report-fourtle"], m["report-floor"]
        rows.append(make_row("report", work="report", size=s, elements=n, case="file → JSON", units=n, unit="element",
                             f_cold=f["cold_s"], f_warm=f["warm_s"], vs="meshio + numpy angles",
                             v_cold=v["cold_s"], v_warm=v["warm_s"], peak=f["peak_bytes"],
                             load_avg=(f["load"] + v["load"]) / 2, sha256=f["sha256"],
                             floor_peak_bytes_per_element=v["peak_bytes"] / n))
        print(table(rows[-1:]).splitlines()[-1], flush=True)
    return rows


def flat_row(rows: list) -> dict | None:
    rep = [r for r in rows if r["work"] == "report" and r["target_key"] == "report"]
    if len(rep) < 2:
        return None
    c, w = spread([r["us_per_unit_cold"] for r in rep]), spread([r["us_per_unit_warm"] for r in rep])
    return make_row("report flat", work="report", size=f"{rep[0]['size']}…{rep[-1]['size']}", elements=None,
                    case="µs per element flat", units=None, ratio_cold=c, ratio_warm=w,
                    load_avg=statistics.mean(r["load"] for r in rep))


def own_uniform(cache: Path, sizes: list, levels: list, rounds: int, lock, max_faces: int) -> tuple[list, list]:
    rows, skipped = [], []
    for s in sizes:
        path, n = triangle_mesh(cache, s)
        for L in levels:
            faces = n * 4**L
            if faces > max_faces:
                skipped.append(f"uniform {s} level {L} ({faces:,} faces > --max-faces {max_faces:,})")
                continue
            a = {"npz": str(path.with_suffix(".npz")), "level": L}
            m = rounds_of(["uniform-fourtle", "uniform-matplotlib", "uniform-skfem"], a, rounds, lock)
            for k, x in m.items():
                if x["faces"] != faces:
                    raise SystemExit(f"{k} made {x['faces']:,} faces, not {faces:,}")
            f = m["uniform-fourtle"]
            ld = statistics.mean(x["load"] for x in m.values())
            common = dict(work="uniform", size=s, elements=n, case=f"level {L}, {faces:,} faces", units=faces,
                          unit="face",
                          f_cold=f["cold_s"], f_warm=f["warm_s"], peak=f["peak_bytes"], load_avg=ld, level=L,
                          faces=faces)
            for peer, key in (("matplotlib", "uniform-matplotlib"), ("scikit-fem", "uniform-skfem")):
                rows.append(make_row(f"uniform {peer}", vs=peer, v_cold=m[key]["cold_s"], v_warm=m[key]["warm_s"],
                                     **common))
            rows.append(make_row("uniform copy", vs="copy of the output", v_cold=f["copy_s"], v_warm=f["copy_s"],
                                 **common))
            print("\n".join(table(rows[-3:]).splitlines()[2:]), flush=True)
    return rows, skipped


def _paired(dicts: list, key) -> list:
    """The helpers' rows grouped by ``key``: ``(cold row or None, warm row)`` (rows without ``run``
    are warm)."""
    groups: dict = {}
    for d in dicts:
        groups.setdefault(key(d), {})[d.get("run", "warm")] = d
    return [(g.get("cold"), g.get("warm") or g.get("cold")) for g in groups.values()]


def _get(d, k):
    return None if d is None else d.get(k)


def helper_uniform(cache: Path, sizes, levels, repeat, max_faces, lock, works=("arrays",)) -> list | None:
    """Rows from the ``uniform`` helper's ``bench_refine.run_uniform`` (None when it is not there):
    fourtle against matplotlib and a copy; scikit-fem's ``refined(L)`` of the same arrays against
    fourtle's in children of this script (same meshes: ``make_mesh``; one round per case), whose
    fourtle child gives the peak memory."""
    import inspect

    try:
        import bench_refine
    except ImportError:
        return None
    fn = getattr(bench_refine, "run_uniform", None)
    if fn is None:
        return None
    rows = []
    has_works = "works" in inspect.signature(fn).parameters
    for s in sizes:
        path, n = triangle_mesh(cache, s)
        lv = [L for L in levels if n * 4**L <= max_faces]
        if not lv:
            continue
        with held(lock):
            got = fn([s], lv, repeat, works=tuple(works), max_faces=max_faces) if has_works else fn([s], lv, repeat)
        for cold, warm in _paired(got, lambda d: (d["work"], d["size"], d["level"])):
            faces, L = int(warm["faces"]), int(warm["level"])
            # scikit-fem (no target here, 5–20× slower than fourtle) against fourtle's arrays work in
            # this script's children, one round: fourtle's peak memory comes from there too
            m = rounds_of(["uniform-fourtle", "uniform-skfem"], {"npz": str(path.with_suffix(".npz")), "level": L},
                          1, lock)
            f, sk = m["uniform-fourtle"], m["uniform-skfem"]
            if sk["faces"] != faces or f["faces"] != faces:
                raise SystemExit(f"scikit-fem made {sk['faces']:,} faces, fourtle {f['faces']:,}, not {faces:,}")
            common = dict(work="uniform", size=str(warm["size"]), elements=int(warm["elements"]),
                          case=f"level {L}, {faces:,} faces" + (f" ({warm['work']})" if len(works) > 1 else ""),
                          units=faces, unit="face", f_cold=_get(cold, "fourtle_s"), f_warm=warm["fourtle_s"],
                          peak=warm.get("peak_bytes", f["peak_bytes"]), load_avg=warm.get("load"), level=L,
                          faces=faces, source="bench_refine.run_uniform", input=warm["work"])
            rows.append(make_row("uniform matplotlib", vs=warm["peer"], v_cold=_get(cold, "peer_s"),
                                 v_warm=warm["peer_s"], **common))
            rows.append(make_row("uniform scikit-fem", vs="scikit-fem", v_cold=sk["cold_s"], v_warm=sk["warm_s"],
                                 **dict(common, f_cold=f["cold_s"], f_warm=f["warm_s"],
                                        load_avg=(f["load"] + sk["load"]) / 2, source="bench_scale")))
            rows.append(make_row("uniform copy", vs="copy of the output",
                                 v_cold=_get(cold, "copy_cold_s") or _get(cold, "copy_s"), v_warm=warm["copy_s"],
                                 **common))
            print("\n".join(table(rows[-3:]).splitlines()[2:]), flush=True)
    return rows


def helper_triangle(level: int, repeat: int, lock) -> list | None:
    """The row of the ``uniform`` helper's ``bench_refine.run_one_triangle`` (None when it is not there)."""
    try:
        import bench_refine
    except ImportError:
        return None
    fn = getattr(bench_refine, "run_one_triangle", None)
    if fn is None:
        return None
    with held(lock):
        got = fn(level, repeat)
    mine = rounds_of(["triangle"], {"level": level}, 1, lock)["triangle"]  # its peak memory
    rows = []
    for cold, warm in _paired(got, lambda d: d["level"]):
        faces = int(warm["faces"])
        rows.append(make_row("triangle", work="triangle", size="1", elements=1,
                             case=f"one triangle to level {level}, {faces:,} faces", units=faces, unit="face",
                             f_cold=_get(cold, "fourtle_s"), f_warm=warm["fourtle_s"], vs="copy of the output",
                             v_cold=_get(cold, "copy_cold_s") or _get(cold, "copy_s"), v_warm=warm["copy_s"],
                             peak=warm.get("peak_bytes", mine["peak_bytes"]), load_avg=warm.get("load"),
                             level=level, source="bench_refine.run_one_triangle"))
    return rows


# ---- local refinement (own version: one fresh process per method runs every step)
def lshape(cache: Path, size: float = 0.07) -> Path:
    path = cache / f"lshape_{size}.msh"
    if not path.exists():
        sys.path.insert(0, str(HERE))
        from bench_refine import lshape_mesh

        lshape_mesh(path.with_suffix(".tmp.msh"), size)
        path.with_suffix(".tmp.msh").replace(path)
    return path


def local_child(method: str, a: dict) -> dict:
    """Every step of the disc benchmark for one method: per step the first run (cold) and the median
    of ``repeat`` runs from the same mesh; fourtle decides how many steps (``max_elements``)."""
    import numpy as np

    from fourtle.core import marking, rivara
    from fourtle.io.mesh_read import read_mesh

    mesh = read_mesh(a["path"])
    if method == "fourtle":
        cur = rivara.from_trimesh(mesh)
    else:
        import skfem

        cur = skfem.MeshTri(mesh.points.T.copy(), mesh.triangles.T.copy())
    base = rss_now()
    steps = []
    k = 0
    while True:
        r = 0.3 * 0.7**k
        n_in = cur.n_elements if method == "fourtle" else cur.t.shape[1]
        if method == "fourtle":
            mk = marking.near_point(cur.points(), cur.triangles, 0.0, 0.0, r)
            fn = lambda: rivara.refine_step(cur, mk)  # noqa: E731
        else:
            idx = np.flatnonzero(marking.near_point(cur.p.T, cur.t.T, 0.0, 0.0, r))
            fn = lambda: cur.refined(idx)  # noqa: E731
        l0, ts = load(), []
        for _ in range(a["repeat"]):
            t0 = time.perf_counter()
            out = fn()
            ts.append(time.perf_counter() - t0)
            if len(ts) < a["repeat"]:
                del out
        if method == "fourtle":
            cur, info = out
            n_out = cur.n_elements
            touched = (n_in - info["kept"]) + (n_out - info["kept"])  # cut and made (as bench_local)
        else:
            cur = out
            n_out, touched = cur.t.shape[1], None
        del out
        steps.append({"step": k + 1, "elements_in": n_in, "elements_out": n_out, "touched": touched,
                      "cold_s": ts[0], "warm_s": statistics.median(ts[1:] or ts),
                      "peak_bytes": peak_rss() - base, "load": (l0 + load()) / 2})
        k += 1
        if ("steps" in a and k >= a["steps"]) or ("steps" not in a and n_out >= a["max_elements"]) or k >= 40:
            return {"steps": steps}


def own_local(cache: Path, max_elements: int, repeat: int, lock) -> list:
    path = str(lshape(cache))
    with held(lock):
        ft = run_child("local-fourtle", {"path": path, "max_elements": max_elements, "repeat": max(2, repeat)})
    with held(lock):
        sk = run_child("local-skfem", {"path": path, "steps": len(ft["steps"]), "repeat": max(2, repeat)})
    rows = []
    for f, s in zip(ft["steps"], sk["steps"]):
        rows.append(make_row("local", work="local", size=f"≤{max_elements:,}", elements=f["elements_in"],
                             case=f"step {f['step']}: → {f['elements_out']:,} ({s['elements_out']:,} RGB)",
                             units=f["touched"], unit="touched", peak_units=f["elements_out"], f_cold=f["cold_s"], f_warm=f["warm_s"], vs="scikit-fem RGB",
                             v_cold=s["cold_s"], v_warm=s["warm_s"], peak=f["peak_bytes"],
                             load_avg=(f["load"] + s["load"]) / 2, step=f["step"], elements_out=f["elements_out"],
                             touched=f["touched"], skfem_elements_out=s["elements_out"]))
    return rows


def helper_local(max_elements: int, repeat: int, lock) -> list | None:
    """Rows from the ``local`` helper's ``bench_local.run_local`` (None when it is not there)."""
    try:
        import bench_local
    except ImportError:
        return None
    fn = getattr(bench_local, "run_local", None)
    if fn is None:
        return None
    rows = []
    with held(lock):
        got = fn(max_elements, repeat)
    for d in got:
        rows.append(make_row("local", work="local", size=f"≤{max_elements:,}", elements=int(d["elements_in"]),
                             case=f"step {d['step']}: → {int(d['elements_out']):,}", units=d.get("touched"), unit="touched",
                             peak_units=int(d["elements_out"]),
                             f_cold=d.get("fourtle_cold_s"), f_warm=d["fourtle_s"], vs="scikit-fem RGB",
                             v_cold=d.get("skfem_cold_s"), v_warm=d["skfem_s"],
                             peak=(d["peak_bytes_per_element"] * int(d["elements_out"])
                                   if d.get("peak_bytes_per_element") is not None else None),
                             load_avg=d.get("load"), step=d["step"], elements_out=d["elements_out"],
                             touched=d.get("touched")))
    return rows


def linear_row(rows: list) -> dict | None:
    """µs per touched element over the steps touching at least 10 000 elements."""
    loc = [r for r in rows if r["work"] == "local" and r["target_key"] == "local" and (r["units"] or 0) >= 10_000]
    if len(loc) < 2:
        return None
    return make_row("local linear", work="local", size=loc[0]["size"], elements=None,
                    case=f"µs per touched flat, steps {loc[0]['step']}–{loc[-1]['step']}", units=None,
                    ratio_cold=spread([r["us_per_unit_cold"] for r in loc]),
                    ratio_warm=spread([r["us_per_unit_warm"] for r in loc]),
                    load_avg=statistics.mean(r["load"] for r in loc if r["load"] is not None))


def rows_triangle(level: int, rounds: int, lock) -> list:
    m = rounds_of(["triangle"], {"level": level}, rounds, lock)["triangle"]
    faces = 4**level
    if m["faces"] != faces:
        raise SystemExit(f"refine made {m['faces']:,} faces, not {faces:,}")
    return [make_row("triangle", work="triangle", size="1", elements=1, case=f"T1 to level {level}, {faces:,} faces",
                     units=faces, unit="face", f_cold=m["cold_s"], f_warm=m["warm_s"], vs="copy of the output",
                     v_cold=m["copy_s"], v_warm=m["copy_s"], peak=m["peak_bytes"], load_avg=m["load"], level=level)]


# ------------------------------------------------------------------ main
def row_key(r: dict) -> tuple:
    return (r["work"], r["size"], r["case"], r["vs"])


ORDER = {"report": 0, "uniform": 1, "local": 2, "triangle": 3}


def ordered(rows: list) -> list:
    def k(r):
        size = r["size"].split("…")[0].lstrip("≤").replace(",", "")
        n = SIZE_ELEMENTS.get(size, int(size) if size.isdigit() else 0)
        return (ORDER.get(r["work"], 9), r["elements"] is None, n if r["work"] != "local" else 0, r.get("level") or 0,
                r.get("step") or 0, list(TARGETS).index(r["target_key"]))  # a work's spread row after its rows
    return sorted(rows, key=k)


README_BEGIN = "<!-- bench_scale: generated by"
README_END = "<!-- end bench_scale -->"


def readme_update(path: Path, text: str) -> None:
    """Replace what lies between the README's two bench_scale markers by ``text``."""
    s = path.read_text("utf-8")
    i = s.index(README_BEGIN)
    i = s.index("\n", i) + 1
    j = s.index(README_END, i)
    path.write_text(s[:i] + text + "\n" + s[j:], "utf-8")


def provenance(res: dict) -> str:
    """How the JSON's rows were measured, for the README under its table: each run's command line (the
    lock's and the output's paths left out), when it started, how long it took, and the load over the rows."""
    lines = []
    for run in res.get("runs", []):
        shown_argv, it = [], iter(run.get("argv", []))
        for a in it:
            if a in ("--lock", "--out"):  # a path of this machine: the lock shown as "…", the output not at all
                next(it, None)
                if a == "--lock":
                    shown_argv += [a, "…"]
            elif not a.startswith(("--lock=", "--out=")):
                shown_argv.append(a)
        cmd = " ".join(["python benchmarks/bench_scale.py"] + shown_argv)
        lines.append(f"`{cmd}` (started {run.get('started', '?')}, {run.get('seconds', 0) / 60:.1f} min)")
    loads = [r["load"] for r in res.get("rows", []) if r.get("load") is not None]
    said = f"Measured by {len(lines)} run{'s' if len(lines) != 1 else ''}: " + "; then ".join(lines) + "."
    if loads:
        said += f" Load average (1 min) over the rows {min(loads):.1f}–{max(loads):.1f}."
    return said


def summary(rows: list) -> str:
    judged = [r for r in rows if r["holds"] in ("PASS", "MISS")]
    out = []
    for key in TARGETS:
        rs = [r for r in judged if r["target_key"] == key]
        if rs:
            miss = [f"{r['size']} {r['case']}" for r in rs if r["holds"] == "MISS"]
            out.append(f"{key:<20} {target_text(key):<12} PASS {len(rs) - len(miss)}/{len(rs)}"
                       + (f"; MISS: {', '.join(miss)}" if miss else ""))
    return "\n".join(out)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "--child":
        kind, a = argv[1], json.loads(argv[2])
        if kind.startswith("local-"):
            print(json.dumps(local_child(kind.split("-", 1)[1], a)))
        else:
            print(json.dumps(measure(kind, a)))
        return 0
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="rounds of fresh processes per case (medians)")
    ap.add_argument("--sizes", default="10k,100k,1m")
    ap.add_argument("--10m", dest="ten_m", action="store_true",
                    help="add the 10 M-element mesh to the report and refine locally up to 10 M elements")
    ap.add_argument("--works", default="report,uniform,local,triangle")
    ap.add_argument("--levels", default="1,2,3,4", help="uniform refinement levels")
    ap.add_argument("--max-faces", type=int, default=30_000_000, help="largest uniform refinement run")
    ap.add_argument("--local-max", type=int, default=None,
                    help="local refinement up to this many elements (default: the largest size)")
    ap.add_argument("--quick", action="store_true", help="10 k and 100 k only, repeat 1, small cases (a smoke test)")
    ap.add_argument("--own", action="store_true", help="the uniform and local rows of this script, not the helpers'")
    ap.add_argument("--lock", default=None, help="flock this file for the rounds (held ≤ 4.5 min at a time)")
    ap.add_argument("--append", action="store_true", help="merge into the JSON already written")
    ap.add_argument("--table", action="store_true", help="print the table of the JSON, measure nothing")
    ap.add_argument("--readme", action="store_true", help="with --table: the README's columns")
    ap.add_argument("--readme-file", help="with --table --readme: put the table into this file between its markers")
    ap.add_argument("--cache", default="/tmp/fourtle_bench_scale", help="where the meshes are kept")
    ap.add_argument("--out", default=str(HERE / "results" / "bench_scale.json"))
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.table:
        res = json.loads(out.read_text())
        res["rows"] = ordered(res["rows"])
        text = table(res["rows"], README_COLUMNS if args.readme else COLUMNS)
        print(text)
        if not args.readme:
            print(summary(res["rows"]))
        else:
            print()
            print(provenance(res))
            if args.readme_file:
                readme_update(Path(args.readme_file), text + "\n\n" + provenance(res))
        return 0
    sizes = [s.strip().lower() for s in args.sizes.split(",") if s.strip()]
    if args.quick:
        sizes, args.repeat, args.max_faces = [s for s in sizes if s in ("1k", "10k", "100k")] or ["10k"], 1, 2_000_000
    if args.ten_m and "10m" not in sizes:
        sizes.append("10m")
    works = [w.strip() for w in args.works.split(",") if w.strip()]
    levels = [int(x) for x in args.levels.split(",")]
    cache = Path(args.cache)
    cache.mkdir(parents=True, exist_ok=True)
    sys.path.insert(0, str(HERE))
    t_start = time.time()
    rows, notes = [], []
    args.lock = Lock(args.lock) if args.lock else None
    from _timing import compile_sources

    notes.append(compile_sources(HERE.parent / "src"))
    print(notes[-1], flush=True)
    print(f"load {load():.2f} at the start; {os.cpu_count()} cpus; rounds {args.repeat}", flush=True)
    print(table([]), flush=True)
    if "report" in works:
        rows += rows_report(cache, sizes, args.repeat, args.lock)
    if "uniform" in works:
        usizes = [s for s in sizes if s != "10m"]
        got = None if args.own else helper_uniform(cache, usizes, levels, args.repeat, args.max_faces, args.lock)
        if got is None:
            got, skipped = own_uniform(cache, usizes, levels, args.repeat, args.lock, args.max_faces)
            notes += skipped
        else:
            notes.append("uniform rows: bench_refine.run_uniform")
        rows += got
    if "local" in works:
        biggest = max(SIZE_ELEMENTS[s] for s in sizes)
        mx = args.local_max or biggest
        got = None if args.own else helper_local(mx, args.repeat, args.lock)
        if got is None:
            got = own_local(cache, mx, args.repeat, args.lock)
        else:
            notes.append("local rows: bench_local.run_local")
        rows += got
    if "triangle" in works:
        got = None if args.own else helper_triangle(10, args.repeat, args.lock)
        if got is None:
            got = rows_triangle(10, args.repeat, args.lock)
        else:
            notes.append("triangle row: bench_refine.run_one_triangle")
        rows += got
    res = {"python": platform.python_version(), "cpus": os.cpu_count(), "rows": []}
    if args.append and out.exists():
        res = json.loads(out.read_text())
        keys = {row_key(r) for r in rows}
        res["rows"] = [r for r in res["rows"] if row_key(r) not in keys and r["target_key"] not in
                       ("report flat", "local linear")]
    res.setdefault("runs", []).append({"argv": argv, "started": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(t_start)),
                                       "seconds": time.time() - t_start, "notes": notes})
    res["rows"] = [r for r in res["rows"] if r["target_key"] not in ("report flat", "local linear")] + rows
    for extra in (flat_row(res["rows"]), linear_row(res["rows"])):
        if extra:
            res["rows"].append(extra)
    res["rows"] = ordered(res["rows"])
    if args.lock:
        args.lock.release()
    print()
    print(table(res["rows"]))
    for n in notes:
        print(f"note: {n}")
    print(summary(res["rows"]))
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=1) + "\n")
    print(f"wrote {out} ({time.time() - t_start:.0f} s, load {load():.2f} at the end)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
