"""A seeded corpus of hostile command lines: every one ends with status 0, or with status 2 and
exactly one line on stderr; never a traceback, never a signal.

Most run in-process through ``fourtle.cli.main`` (fast); a few dozen, and the ``shot``/``export``
argument errors, run as real ``python -m fourtle`` processes to see exit statuses and signals.
Work is kept small: levels that are accepted stay low except for short orbits (presets), where
the highest levels are cheap, so the whole corpus runs in well under a minute.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import random
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

from fourtle.cli import main

SEED = 8

# numbers as a user (or a script gone wrong) might type them
NUMBERS = ["0", "-0", "1", "2", "0.5", "-1e-3", "1e-320", "-1e-320", "5e-324", "1e-200", "1e308", "-1e308",
           "1.7976931348623157e308", "1e309", "nan", "-nan", "inf", "-inf", "Infinity", "1/3", "-2/7", "1/0",
           "1/2/3", "abc", "", " ", "0x10", "1e", "1,5", "1_000", "١", "٣/٤", "−1", "1e999", "9" * 400, "--"]
LEVELS = ["0", "1", "2", "3", "-1", "-0", "1e3", "2.5", "nan", "", "abc", str(10**30), "100000", "10001",
          "-" + "9" * 50, "9" * 5000]
HIGH_LEVELS = ["7200", "10000", "1000", "1001"]  # accepted: only with short orbits
PRESETS = ["T1", "t2", "T3", "T4", "equilateral", "right-isosceles", "30-60-90", "needle", "nope", "", "T1 "]

VERTICES = [
    "0 0 1 0 0.5 -1e-3", "0 0 1 1 2 2", "0 0 1 0 0.5 1e-300", "0 0 1 0 0.5 1e-17", "0 0 0 0 1 1",
    "0 0 1 0 1 0", "0 0 0 0 0 0", "0 0 1 0 0 5e-324", "0 0 1e200 0 1 1e200", "0 0 1e308 0 0 1e308",
    "-1e308 -1e308 1e308 1e308 1e308 -1e308", "0 0 1e-320 0 0 1e-320", "0 0 1 0 0.5 1e-200",
    "0 0 1 0 0.3 0.05", "0 0 1 0 1/3 2/7", "0 0 1 0 0.5 nan", "0 0 1 0 0.5 inf", "0 0 1 0 0.5",
    "0 0 1 0 0.5 0.5 7", "1 1 1 1 1 1", "0 0 1 0 0.5 1e-160", "0 0 1 0 2 1e-300", "0 0 1 0 -1 1e-10",
    "1e-300 0 0 1e-300 -1e-300 0", "0 0 1 0 0.5 0.8660254037844386",
]
ANGLES = [
    "180 0 0", "179.9999 0.00005 0.00005", "179.99998 1e-5 1e-5", "1e308 0.004 1e308", "1e307 1e307 1e307",
    "150 30 1e-13", "3.37e16 90 90", "1 1 1e-300", "90 45 45", "1/3 1/3 1/3", "-1 90 91", "0 90 90",
    "1e-320 1e-320 1e-320", "60 60 60", "90 90 0", "inf 1 1", "nan 1 1", "1 2", "5e-324 1 1", "1e308 1e308 1",
    "0.006 1e-9 45", "179 0.5 0.5",
]


def _bad_sessions(d) -> list[str]:
    """Session files of every broken kind, and two good ones."""
    from fourtle import Triangle, preset
    from fourtle.io.session import Session, save_session

    files = {}

    def put(name, data: bytes):
        p = d / name
        p.write_bytes(data)
        files[name] = str(p)

    save_session(d / "good.json", Session(preset("T1"), 6))
    files["good.json"] = str(d / "good.json")
    save_session(d / "big.json", Session(Triangle.from_vertices([(0, 0), (1e200, 0), (1, 1e200)]), 6))
    files["big.json"] = str(d / "big.json")
    head = b'{"format": "fourtle-session", "version": 1, "vertices": [[0, 0], [1, 0], [0, 1]], '
    put("corrupt.json", b"{not json")
    put("empty.json", b"")
    put("binary.json", b"\xff\xfe\x00\x01")
    put("deep.json", head + b'"level": 1, "view_options": {"a": ' + b"[" * 900 + b"]" * 900 + b"}}")
    put("deeper.json", b"[" * 50_000 + b"]" * 50_000)
    put("bigint.json", head + b'"level": 1' + b"0" * 40000 + b"}")
    put("bigcoord.json", head.replace(b"[0, 1]]", b"[0, 1" + b"0" * 400 + b"]]") + b'"level": 1}')
    put("level.json", head + b'"level": 100000}')
    put("edges.json", head + b'"level": 1, "edge_squares": [2, 1, 2]}')
    put("nan.json", head.replace(b"[0, 1]]", b"[0, NaN]]") + b'"level": 1}')
    put("version.json", b'{"format": "fourtle-session", "version": 99}')
    put("array.json", b"[1, 2]")
    (d / "adir.json").mkdir()
    files["adir.json"] = str(d / "adir.json")
    return list(files.values()) + ["/proc/x.json", str(d / "missing.json"), "/dev/null", ""]


def _outputs(d, exts) -> list[str]:
    (d / "out-dir.vtu").mkdir(exist_ok=True)
    good = [str(d / f"o{k}{e}") for k, e in enumerate(exts)]
    return good + ["/proc/x.vtu", "/proc/x.json", str(d / "out-dir.vtu"), str(d / "no" / "dir" / "x.vtu"),
                   str(d / "noext"), str(d / "x.stl"), "", "/"]


def _pick(rng, seq, n):
    return [rng.choice(seq) for _ in range(n)]


def _triangle(rng, sessions, *, short_orbit=False) -> list[str]:
    if short_orbit:
        return ["--preset", rng.choice(["T1", "T2", "T3", "T4", "equilateral", "right-isosceles", "30-60-90"])]
    kind = rng.randrange(7)
    if kind == 0:
        return ["--vertices", *_pick(rng, NUMBERS, 6)]
    if kind == 1:
        return ["--angles", *_pick(rng, NUMBERS, 3)]
    if kind == 2:
        return ["--vertices", *rng.choice(VERTICES).split()]
    if kind == 3:
        return ["--angles", *rng.choice(ANGLES).split()]
    if kind == 4:
        return ["--preset", rng.choice(PRESETS)]
    if kind == 5:
        return ["--session", rng.choice(sessions)]
    # two triangles, or none, or an unknown option
    return rng.choice([["--preset", "T1", "--angles", "1", "2", "3"], [], ["--triangle", "T1"], ["--vertices"]])


def corpus(d) -> list[list[str]]:
    rng = random.Random(SEED)
    sessions = _bad_sessions(d)
    mesh_out = _outputs(d, [".vtu", ".msh", ".obj"])
    cases: list[list[str]] = []
    for _ in range(170):  # analyze
        high = rng.random() < 0.12
        argv = ["analyze", *_triangle(rng, sessions, short_orbit=high)]
        if high:
            argv += ["--level", rng.choice(HIGH_LEVELS)]
        elif rng.random() < 0.7:
            argv += ["--level", rng.choice(LEVELS)]
        r = rng.random()
        if r < 0.25:
            argv.append("--json")
        elif r < 0.45:
            argv += ["--csv", rng.choice(["bounds", "counts", "classes", "nope", ""])]
        if rng.random() < 0.2:
            argv += ["--max-rows", rng.choice(["0", "1", "2", "3", "5", "-1", "x", str(10**30)])]
        if rng.random() < 0.03:
            argv += ["--json", "--csv", "bounds"]
        cases.append(argv)
    for _ in range(90):  # mesh: accepted levels stay small
        if rng.random() < 0.3:  # a valid request, to see the success path too
            cases.append(["mesh", *_triangle(rng, sessions, short_orbit=True), "--level",
                          rng.choice(["0", "1", "3"]), "-o", rng.choice(mesh_out[:3])])
            continue
        argv = ["mesh", *_triangle(rng, sessions)]
        if rng.random() < 0.8:
            argv += ["--level", rng.choice(["0", "1", "2", "3", "14", "13x", "-1", "nan", str(10**30), "7200",
                                            "100000", "", "1e3"])]
        elif "--session" in argv:
            argv += ["--level", "2"]  # the session's own level may be 6 or more: keep it quick
        if rng.random() < 0.95:
            argv += ["-o", rng.choice(mesh_out)]
        cases.append(argv)
    for _ in range(50):  # audit: accepted sample counts stay small
        argv = ["audit"]
        if rng.random() < 0.9:
            argv += ["--samples", rng.choice(["0", "-1", "1", "2", "3", "5", "40", "nan", "inf", "1e3", "",
                                              str(10**30), "10000001", "-0", "1/2"])]
        else:
            argv += ["--samples", "20"]
        if rng.random() < 0.4:
            argv += ["--seed", rng.choice(["0", "-1", "7", str(2**63), str(2**63 - 1), "x", "1e3"])]
        if rng.random() < 0.3:
            argv += ["--max-classes", rng.choice(["0", "1", "2", "10", "10000001", "-5", "y"])]
        if rng.random() < 0.3:
            argv.append("--json")
        cases.append(argv)
    # a few fixed ones the random draw may miss
    cases += [
        ["analyze", "--preset", "T1", "--level", "7200", "--json"],
        ["analyze", "--preset", "T1", "--level", "10000", "--csv", "counts"],
        ["analyze", "--preset", "T1", "--level", "10001"],
        ["analyze", "--vertices", "0", "0", "1", "0", "0.5", "1e-200"],
        ["analyze", "--vertices", "0", "0", "1", "0", "0", "5e-324"],
        ["analyze", "--angles", "1e308", "0.004", "1e308"],
        ["analyze", "--angles", "179.99998", "1e-5", "1e-5"],
        ["mesh", "--level", "100000", "--preset", "T1", "-o", mesh_out[0]],
        ["mesh", "--level", str(10**30), "--preset", "T1", "-o", mesh_out[0]],
        ["audit", "--samples", "1"],
        ["analyze", "--session", sessions[1], "--level", "2"],
        ["analyze", "--help"], ["--version"], ["nope"], ["analyze", "--level"],
    ]
    return cases


SHOT_EXPORT = [  # argument errors that fail before anything is rendered
    ["shot", "--preset", "nope", "-o", "x.png"],
    ["shot", "--preset", "T1", "--level", str(10**30), "-o", "x.png"],
    ["shot", "--preset", "T1", "--size", "0x0", "-o", "x.png"],
    ["shot", "--preset", "T1", "--select", "-1", "-o", "x.png"],
    ["shot", "--vertices", "0", "0", "1", "1", "2", "2", "-o", "x.png"],
    ["export", "--preset", "T1", "--view", "nope", "-o", "x.png"],
    ["export", "--preset", "T1", "--view", "mesh", "--scale", "nan", "-o", "x.png"],
    ["export", "--preset", "T1", "--view", "mesh", "--scale", "1e308", "-o", "x.png"],
    ["export", "--preset", "T1", "--view", "mesh", "-o", "x.gif"],
    ["export", "--preset", "T1", "--view", "strip", "--level", "-1", "-o", "x.svg"],
]


def _check(argv, code, out, err):
    where = f"fourtle {' '.join(argv)[:300]!s}: status {code}, stderr {err[:500]!r}"
    assert "Traceback" not in err and "Traceback" not in out, where
    assert code in (0, 2), where
    if code == 2:
        assert len(err.splitlines()) == 1 and err.startswith("fourtle: error: "), where
        assert out == "", where
    else:
        lines = err.splitlines()
        assert all(ln.startswith("wrote ") for ln in lines) and len(lines) <= 1, where


def _run_in_process(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(argv))
        except SystemExit as e:  # main returns; a SystemExit escaping it is a finding too
            code = ("SystemExit", e.code)
    return code, out.getvalue(), err.getvalue()


def test_corpus_is_large_and_seeded(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a, b = corpus(tmp_path / "a"), corpus(tmp_path / "b")
    assert len(a) >= 300
    assert [[x.replace(str(tmp_path / "a"), "") for x in c] for c in a] == \
           [[x.replace(str(tmp_path / "b"), "") for x in c] for c in b]


@pytest.fixture
def corpus_dir(tmp_path):
    d = tmp_path / "fuzz"
    d.mkdir()
    return d


def test_every_command_line_ends_cleanly_in_process(corpus_dir, monkeypatch):
    monkeypatch.chdir(corpus_dir)
    monkeypatch.delenv("FOURTLE_DEBUG", raising=False)
    failures = []
    for argv in corpus(corpus_dir):
        code, out, err = _run_in_process(argv)
        try:
            _check(argv, code, out, err)
            if code == 0 and "--json" in argv and "--help" not in argv:
                json.loads(out)  # a whole document, never a partial one
        except AssertionError as e:
            failures.append(str(e).splitlines()[0])
    assert not failures, f"{len(failures)} failing command lines:\n" + "\n".join(failures[:40])


@pytest.mark.slow
def test_a_sample_as_real_processes_no_signal(corpus_dir):
    rng = random.Random(SEED + 1)
    cases = corpus(corpus_dir)
    picked = rng.sample(cases, 16) + [c for c in cases[-15:] if c[:1] != ["--version"]] + SHOT_EXPORT
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    env.pop("FOURTLE_DEBUG", None)

    def run(argv):
        try:
            p = subprocess.run([sys.executable, "-m", "fourtle", *argv], capture_output=True, text=True,
                               timeout=60, env=env, cwd=corpus_dir)
        except subprocess.TimeoutExpired:
            return argv, "timeout", "", ""
        return argv, p.returncode, p.stdout, p.stderr

    failures = []
    with ThreadPoolExecutor(2) as pool:
        for argv, code, out, err in pool.map(run, picked):
            try:
                assert code not in ("timeout",) and not (isinstance(code, int) and code < 0), \
                    f"fourtle {' '.join(argv)[:300]}: {'signal ' + str(-code) if code != 'timeout' else code}"
                _check(argv, code, out, err)
            except AssertionError as e:
                failures.append(str(e).splitlines()[0])
    assert not failures, f"{len(failures)} failing command lines:\n" + "\n".join(failures)


# ------------------------------------------------------------------ mesh files (issue 17)
def _mesh_files(d) -> dict[str, str]:
    """Malformed and extreme mesh files of every kind the fuzz campaign found, written here."""
    files = {}

    def put(name, text):
        p = d / name
        p.write_bytes(text.encode() if isinstance(text, str) else text)
        files[name] = str(p)

    def square(s):
        return f"v 0 0 0\nv {s!r} 0 0\nv {s!r} {s!r} 0\nv 0 {s!r} 0\nf 1 2 3\nf 1 3 4\n"

    for name, s in (("unit", 1.0), ("e300", 1e300), ("e308", 1.7e308), ("em300", 1e-300), ("em320", 1e-320),
                    ("denorm", 5e-324 * 7)):
        put(f"{name}.obj", square(s))
    put("ulp.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 2 1.0000000000000002 0\nf 1 2 3\nf 4 5 6\n")
    put("neg308.obj", "v -1.7e308 -1.7e308 0\nv 1.7e308 -1.7e308 0\nv 1.7e308 1.7e308 0\nv -1.7e308 1.7e308 0\n"
                      "f 1 2 3\nf 1 3 4\n")
    put("relative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf -3/1/1 -2/1/1 -1/1/1\n")
    put("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n")
    put("beyond.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n")
    put("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n")
    put("tag0.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n4\n1 0 0 0\n2 1 0 0\n3 1 1 0\n4 0 1 0\n"
                    "$EndNodes\n$Elements\n2\n1 2 2 0 1 1 2 3\n2 2 2 0 1 1 3 0\n$EndElements\n")
    put("int62.vtk", "# vtk DataFile Version 4.2\nx\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n"
                     "0 0 0 1 0 0 1 1 0 0 1 0\nCELLS 3 12\n3 0 1 2\n3 0 2 3\n3 0 3 4611686018427387905\n"
                     "CELL_TYPES 3\n5\n5\n5\n")
    stl = "solid s\n" + "".join(
        f"facet normal 0 0 1\n outer loop\n  vertex {i} 0 0\n  vertex {i + 1} 0 0\n  vertex {i} 1 0\n endloop\nendfacet\n"
        for i in range(8)) + "endsolid s\n"
    put("whole.stl", stl)
    put("truncated.stl", stl[: len(stl) * 3 // 4])
    put("binary.msh", b"\x00\xff" * 64)
    put("empty.vtu", "")
    fifo = d / "pipe.obj"
    os.mkfifo(fifo)
    files["pipe.obj"] = str(fifo)
    return files


#: files that must be refused (exit 2, one line); the others must be accepted
MESH_REFUSED = {"zero.obj", "beyond.obj", "nan.obj", "tag0.msh", "int62.vtk", "truncated.stl", "binary.msh",
                "empty.vtu", "pipe.obj"}


def _mesh_commands(name: str, path: str) -> list[list[str]]:
    """The commands a file is given: a refused file is refused by the reading every command
    shares, so one reader command suffices (two for the pipe); an extreme one gets them all."""
    if name in MESH_REFUSED:
        return [["analyze", "--mesh", path]] + ([["refine", "--mesh", path, "--mark-angle-below", "30"]]
                                                if name == "pipe.obj" else [])
    out = [["analyze", "--mesh", path, "--level", "3"],
           ["refine", "--mesh", path, "--mark-circle", "0", "0", "1e-300", "--steps", "3", "-o", name + ".vtu"],
           ["mesh", "--mesh", path, "--level", "2", "-o", name + "-m.vtu"]]
    if name in ("unit.obj", "e308.obj", "em320.obj", "neg308.obj", "ulp.obj"):
        out += [["refine", "--mesh", path, "--mark-circle", "1e308", "1e308", "1"],
                ["refine", "--mesh", path, "--mark-angle-below", "50", "--steps", "2"],
                ["export", "--mesh", path, "--view", "workspace", "-o", name + ".png"]]
    return out


@pytest.mark.slow
def test_mesh_files_as_real_processes_with_warnings_as_errors(corpus_dir):
    """Every command on every hostile mesh file, as a user's script runs it (``-W error``, so a
    numpy or pyqtgraph warning is a failure): a clean end, no hang on a pipe, no signal."""
    files = _mesh_files(corpus_dir)
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    env.pop("FOURTLE_DEBUG", None)
    cases = [(name, argv) for name, path in files.items() for argv in _mesh_commands(name, path)]

    def run(case):
        name, argv = case
        try:
            p = subprocess.run([sys.executable, "-W", "error", "-m", "fourtle", *argv], capture_output=True,
                               text=True, timeout=120, env=env, cwd=corpus_dir)
        except subprocess.TimeoutExpired:
            return name, argv, "timeout", "", ""
        return name, argv, p.returncode, p.stdout, p.stderr

    failures = []
    with ThreadPoolExecutor(2) as pool:
        for name, argv, code, out, err in pool.map(run, cases):
            try:
                assert code != "timeout" and not (isinstance(code, int) and code < 0), \
                    f"fourtle {' '.join(argv)[:200]}: {code if code == 'timeout' else 'signal ' + str(-code)}"
                _check(argv, code, out, err)
                if name in MESH_REFUSED:
                    assert code == 2, f"fourtle {' '.join(argv)[:200]}: accepted a malformed file"
                elif argv[:1] != ["refine"] or "1e308" not in argv:
                    assert code == 0, f"fourtle {' '.join(argv)[:200]}: refused {name}: {err.strip()[:200]}"
            except AssertionError as e:
                failures.append(str(e).splitlines()[0])
    assert not failures, f"{len(failures)} failing mesh commands:\n" + "\n".join(failures)


def test_scaled_meshes_refine_alike_as_real_processes(corpus_dir):
    """The unit square at 1 and 1e300 with the circle scaled alike: the same table (nan angles and a
    doubling marked set before)."""
    files = _mesh_files(corpus_dir)
    tables = []
    for name, r in (("unit", "1e-300"), ("e300", "1")):
        p = subprocess.run([sys.executable, "-W", "error", "-m", "fourtle", "refine", "--mesh", files[name + ".obj"],
                            "--mark-circle", "0", "0", r, "--steps", "8", "--json"],
                           capture_output=True, text=True, timeout=120, cwd=corpus_dir)
        assert p.returncode == 0 and p.stderr == "", p.stderr
        rows = json.loads(p.stdout)["steps"]
        tables.append([(s["elements"], s["marked"], s["smallest_angle_deg"], s["distinct_shapes"]) for s in rows])
    assert tables[0] == tables[1]
    assert all(r[1] == 2 and r[2] == 45.0 for r in tables[1][1:])


def test_a_refinement_over_the_budget_stops_in_one_line_and_writes_nothing(corpus_dir):
    files = _mesh_files(corpus_dir)
    env = dict(os.environ, FOURTLE_MEMORY_BUDGET="8M")
    p = subprocess.run([sys.executable, "-W", "error", "-m", "fourtle", "refine", "--mesh", files["unit.obj"],
                        "--mark-angle-below", "60", "--steps", "100", "-o", "out.vtu"],
                       capture_output=True, text=True, timeout=120, cwd=corpus_dir, env=env)
    assert p.returncode == 2 and p.stdout == "" and len(p.stderr.splitlines()) == 1, p.stderr
    assert "of the local refinement (after" in p.stderr and "8 MiB allowed" in p.stderr
    assert not (corpus_dir / "out.vtu").exists()
