"""Work limits are checked before any work, with FourtleErrors that say what is allowed (issue 8)."""

import json
import subprocess
import sys
import time

import pytest

from fourtle import (FourtleError, InvalidInputError, LevelTooLargeError, OrbitTooLongError, Triangle, analyze,
                     class_counts, preset, refine)
from fourtle.core import limits, mesh
from fourtle.core.counts import counts_at, counts_table
from fourtle.core.orbit import compute_orbit


@pytest.mark.parametrize("level", [10**30, 10**5000, 845, 14], ids=["1e30", "1e5000", "845", "14"])
def test_refine_refuses_huge_levels_instantly(level):
    t0 = time.perf_counter()
    with pytest.raises(LevelTooLargeError, match="at most 13"):
        refine(preset("T1"), level)
    assert time.perf_counter() - t0 < 0.1


@pytest.mark.parametrize("level", [-1, -10**400, 2.5, float("nan"), float("inf"), True, "3", None, [1]])
def test_bad_levels_are_invalid_input_everywhere(level):
    for f in (refine, analyze, class_counts):
        with pytest.raises(InvalidInputError):
            f(preset("T1"), level)


@pytest.mark.parametrize("level", [10**30, 10**5000, limits.MAX_COUNT_LEVEL + 1], ids=["1e30", "1e5000", "max+1"])
def test_counts_refuse_levels_past_the_limit_before_work(level):
    t0 = time.perf_counter()
    for f in (analyze, class_counts):
        with pytest.raises(LevelTooLargeError, match="at most 10,000"):
            f(preset("T1"), level)
    assert time.perf_counter() - t0 < 0.1


def test_messages_never_print_a_huge_number_in_full():
    with pytest.raises(LevelTooLargeError) as e:
        refine(preset("T1"), 10**5000)
    assert "digits" in str(e.value) and len(str(e.value)) < 200


def test_mesh_budget_is_fixed_and_follows_physical_memory():
    phys = limits.physical_memory()
    assert phys and mesh.memory_limit() == min(phys // 2, 8 << 30)
    assert mesh.memory_limit() == mesh.memory_limit()  # not the momentarily free memory
    with pytest.raises(LevelTooLargeError, match="MiB"):
        refine(preset("T1"), 9, max_bytes=mesh.estimate_bytes(9) - 1)
    assert refine(preset("T1"), 9, max_bytes=mesh.estimate_bytes(9)).n_faces == 4**9


_PEAK = """
import sys
from fourtle import preset, refine
from fourtle.core.mesh import estimate_bytes
t = preset(sys.argv[1]); L = int(sys.argv[2])
refine(t, 2)
with open("/proc/self/statm") as f:
    base = int(f.read().split()[1]) * 4096
m = refine(t, L, max_bytes=1 << 40)
# VmHWM: this process's peak RSS since exec (getrusage's maxrss would include the parent's
# RSS at fork time, as Linux carries it over exec)
with open("/proc/self/status") as f:
    peak = next(int(line.split()[1]) * 1024 for line in f if line.startswith("VmHWM:"))
print(peak - base, estimate_bytes(L))
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("name", ["T1", "right-isosceles"])
def test_mesh_estimate_is_at_least_the_measured_peak(name):
    out = subprocess.run([sys.executable, "-c", _PEAK, name, "10"], capture_output=True, text=True, check=True)
    peak, est = map(int, out.stdout.split())
    assert 0.5 * est < peak <= est, (peak, est)


ORBITS = {
    "right": [(0, 0), (1, 0), (0, 0.5)],  # K = 1
    "acute": [(0, 0), (1, 0), (0.4, 0.8)],  # K = 2, cycle from t_0
    "T1": None, "T2": None, "T4": None, "needle": None, "30-60-90": None,
    "long": [(0, 0), (1, 0), (0.02, 0.02)],
    "obtuse-to-right": [(0, 0), (4, 0), (1, 1)],
}


@pytest.mark.parametrize("name", ORBITS)
def test_closed_form_counts_equal_the_recurrence(name):
    t = preset(name) if ORBITS[name] is None else Triangle.from_vertices(ORBITS[name])
    o = compute_orbit(t.squared_edges)
    rows = counts_table(o, 70)
    for m in range(71):
        c = counts_at(o, m)
        assert len(c) == o.K and c[: len(rows[m])] == rows[m] and not any(c[len(rows[m]):]), (name, m)
        assert sum(c) == 4**m


def test_analyze_at_level_7200_and_10000_keeps_table_and_exact_level():
    for level in (7200, 10_000):
        t0 = time.perf_counter()
        a = analyze(preset("T1"), level)
        assert time.perf_counter() - t0 < 5
        assert len(a.counts.levels) == limits.MAX_TABLE_LEVEL + 1
        at = a.counts_at_level
        assert at == class_counts(preset("T1"), level) and sum(at) == 4**level
        assert a.counts.agrees_at_level is True
        doc = a.to_json()  # builds without formatting any integer
        assert doc["counts"]["level"] == level and doc["counts"]["at_level"] == at
        assert set(doc["counts"]) >= {"levels", "prop10", "prop10_note", "limits", "level", "at_level"}
    old = sys.get_int_max_str_digits()
    sys.set_int_max_str_digits(0)
    try:
        back = json.loads(json.dumps(doc))
    finally:
        sys.set_int_max_str_digits(old)
    assert back["counts"]["at_level"][-1] == at[-1]


def test_long_orbits_get_a_shorter_table_not_gigabytes():
    t = Triangle.from_vertices([(0, 0), (1, 0), (0.0002, 0.0002)])  # K = 2501
    a = analyze(t, 1000)
    shown = len(a.counts.levels) - 1
    assert shown == limits.table_level(a.K, 1000) < 1000
    assert a.counts_at_level == counts_at(a.orbit, 1000)[:1001]
    assert all(len(p) == min(a.K, shown + 1) for p in a.counts.prop10)


def test_orbit_cap_message_names_the_library_parameter_and_singular():
    with pytest.raises(OrbitTooLongError) as e:
        analyze(preset("T1"), 0, max_classes=1)
    msg = str(e.value)
    assert "1 dissimilar class," in msg and "max_classes" in msg and "too close to degenerate" in msg
    assert "raise the cap" not in msg


def test_huge_squared_edges_are_refused_past_the_size_limit():
    with pytest.raises(InvalidInputError, match="bits"):
        Triangle.from_squared_edges(1 << 200_000, 1 << 200_000, 3)


def test_level_errors_are_fourtle_errors():
    with pytest.raises(FourtleError):
        refine(preset("T1"), 10**30)


# ------------------------------ issue 17 items 4, 10: estimates bound the measured peak; one budget
import os  # noqa: E402
import textwrap  # noqa: E402

import numpy as np  # noqa: E402


def _square_grid_obj(path, n: int = 4) -> str:
    lines = [f"v {i} {j} 0" for j in range(n + 1) for i in range(n + 1)]
    for j in range(n):
        for i in range(n):
            a = j * (n + 1) + i + 1
            lines += [f"f {a} {a + 1} {a + n + 2}", f"f {a} {a + n + 2} {a + n + 1}"]
    path.write_text("\n".join(lines) + "\n")
    return str(path)


# the process's own high-water mark: ru_maxrss would start from the parent's (kept across exec)
HWM = textwrap.dedent("""
    def hwm():
        for line in open("/proc/self/status"):
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) * 1024
""")


def _peak_of(argv_warm, argv, cwd) -> int:
    """Peak RSS growth (bytes) of the command ``argv`` in a fresh process, after ``argv_warm``
    (the same command on a tiny case) has imported everything it uses."""
    code = HWM + textwrap.dedent(f"""
        from fourtle.cli import main
        assert main({argv_warm!r}) == 0
        base = hwm()
        assert main({argv!r}) == 0
        print(hwm() - base)
    """)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=cwd)
    assert p.returncode == 0, p.stderr[-1500:]
    return int(p.stdout.split()[-1])


@pytest.mark.parametrize("ext,fmt", [(".vtu", "vtu"), (".msh", "gmsh"), (".vtk", "vtk"), (".obj", "obj")])
def test_the_mesh_commands_estimate_bounds_its_measured_peak(tmp_path, ext, fmt):
    # OBJ is written by meshio's Python loop (a million faces take minutes): level 9 only
    for level in ((9,) if fmt == "obj" else (9, 10)):
        peak = _peak_of(["mesh", "--preset", "T1", "--level", "1", "-o", "w" + ext],
                        ["mesh", "--preset", "T1", "--level", str(level), "-o", "m" + ext], tmp_path)
        est = limits.MESH_COMMAND_BYTES_PER_FACE["triangle"][fmt] * 4**level
        assert 0.3 * est < peak <= est, (level, fmt, peak, est)
    g = _square_grid_obj(tmp_path / "g.obj")
    for level in (7,):
        peak = _peak_of(["mesh", "--mesh", g, "--level", "1", "-o", "w" + ext],
                        ["mesh", "--mesh", g, "--level", str(level), "-o", "m" + ext], tmp_path)
        est = limits.MESH_COMMAND_BYTES_PER_FACE["mesh"][fmt] * 32 * 4**level
        assert 0.3 * est < peak <= est, (level, fmt, peak, est)


def test_the_mesh_command_refuses_over_the_budget_before_any_work(tmp_path):
    env = dict(os.environ, FOURTLE_MEMORY_BUDGET="100M")
    p = subprocess.run([sys.executable, "-m", "fourtle", "mesh", "--preset", "T1", "--level", "10", "-o", "m.vtu"],
                       capture_output=True, text=True, timeout=60, cwd=tmp_path, env=env)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "150 MiB" in p.stderr and "100 MiB" in p.stderr
    assert not (tmp_path / "m.vtu").exists()
    # level 13 of T1 written as VTU: 67 million faces at 150 B exceed the 8 GiB cap
    with pytest.raises(LevelTooLargeError, match="Level 13"):
        limits.check_memory(limits.MESH_COMMAND_BYTES_PER_FACE["triangle"]["vtu"] * 4**13, "Level 13",
                            budget=limits.MESH_MEMORY_CAP)


def test_a_local_refinement_step_estimate_bounds_its_traced_peak():
    import tracemalloc

    from fourtle.core import marking, rivara
    from fourtle.io.mesh_read import from_arrays

    n = 16
    xs, ys = np.meshgrid(np.arange(n + 1), np.arange(n + 1))
    pts = np.column_stack([xs.ravel(), ys.ravel()]).astype(float)
    tri = np.array([[j * (n + 1) + i, j * (n + 1) + i + 1, (j + 1) * (n + 1) + i + 1] for j in range(n) for i in range(n)]
                   + [[j * (n + 1) + i, (j + 1) * (n + 1) + i + 1, (j + 1) * (n + 1) + i] for j in range(n) for i in range(n)])
    for big in (False, True):
        p = pts.copy()
        if big:  # a grid of about 1 000 bits: Python-integer coordinates
            p[0, 0], p[1, 0] = 2.0**-600, 2.0**400
        lm = rivara.from_trimesh(from_arrays(p, tri))
        assert (lm.X.dtype == object) == big
        for _ in range(3):
            mask = np.ones(lm.n_elements, bool)
            tracemalloc.start()
            lm, info = rivara.refine_step(lm, mask)
            rivara.stats(lm, info)
            peak = tracemalloc.get_traced_memory()[1]
            tracemalloc.stop()
            top = max(abs(int(v)) for v in list(lm.X) + list(lm.Y))
            est = limits.local_step_bytes(lm.n_elements, top.bit_length() + 1)
            assert peak <= est, (big, lm.n_elements, peak, est)


def test_a_local_refinement_stops_before_the_budget_saying_how_far_it_got():
    from fourtle.core import rivara
    from fourtle.io.mesh_read import from_arrays

    lm = rivara.from_trimesh(from_arrays([[0, 0], [1, 0], [1, 1], [0, 1]], [[0, 1, 2], [0, 2, 3]]))
    for _ in range(4):
        lm, _info = rivara.refine_step(lm, np.ones(lm.n_elements, bool))
    assert lm.n_elements == 512
    budget = limits.local_step_bytes(1000, 8)
    assert limits.local_step_bytes(2048, 8) > budget
    with pytest.raises(rivara.MemoryBudgetError, match=r"Step 5 .*after 4 steps: 512 elements\) would make 2,048"):
        rivara.refine_step(lm, np.ones(lm.n_elements, bool), max_bytes=budget)
    assert rivara.refine_step(lm, np.arange(10), max_bytes=budget)[0].n_elements < 1000


def test_the_memory_budget_from_the_environment_only_lowers_it(monkeypatch):
    default = limits.mesh_memory_budget()
    monkeypatch.setenv("FOURTLE_MEMORY_BUDGET", "300M")
    assert limits.mesh_memory_budget() == min(default, 300 << 20)
    monkeypatch.setenv("FOURTLE_MEMORY_BUDGET", "1000G")
    assert limits.mesh_memory_budget() == default
    monkeypatch.setenv("FOURTLE_MEMORY_BUDGET", "a lot")
    with pytest.raises(InvalidInputError, match="not a size like 500M"):
        limits.mesh_memory_budget()


def test_the_audit_is_chunked_and_its_estimate_bounds_its_peak(tmp_path):
    from fourtle.core import audit

    code = HWM + textwrap.dedent("""
        from fourtle.core import audit
        audit.run_audit(2000, 1)  # imports, caches
        audit.AUDIT_CHUNK = 20_000  # three chunks of a small audit
        n = 50_001
        base = hwm()
        audit.run_audit(n, 3)
        print(hwm() - base, audit.estimate_bytes(n))
    """)
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-1500:]
    peak, est = map(int, p.stdout.split()[-2:])
    assert peak <= est, (peak, est)
    # the 10 million samples allowed fit the 8 GiB cap (one pass needed 8.25 GB)
    assert audit.estimate_bytes(audit.MAX_SAMPLES) < 2.5 * 2**30
