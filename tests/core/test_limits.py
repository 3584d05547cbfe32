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
