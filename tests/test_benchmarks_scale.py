"""benchmarks/bench_scale.py: its PASS/MISS column agrees with the numbers it prints, and its
children measure what they say (in-process, on a tiny mesh).  No timing is asserted."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"
sys.path.insert(0, str(BENCH))
import bench_scale as bs  # noqa: E402


def report_row(size, n, f, v, load=1.0):
    return bs.make_row("report", work="report", size=size, elements=n, case="file → JSON", units=n,
                       unit="element", f_cold=f[0], f_warm=f[1], vs="floor", v_cold=v[0], v_warm=v[1],
                       peak=100 * n, load_avg=load)


def synthetic_rows():
    rows = [report_row("10k", 10_000, (0.05, 0.04), (0.01, 0.008)),       # 5.00 / 5.00: PASS
            report_row("100k", 100_000, (0.5, 0.4), (0.1, 0.0799)),       # 5.00 / 5.01: MISS
            report_row("1m", 1_000_000, (4.996, 3.5), (1.0, 1.0))]        # 5.00 (4.996) / 3.50: PASS
    common = dict(work="uniform", size="10k", elements=10_000, case="level 2, 160,000 faces", units=160_000,
                  unit="face", f_cold=0.1, f_warm=0.05, peak=8e6, load_avg=2.0)
    rows += [bs.make_row("uniform matplotlib", vs="matplotlib", v_cold=0.1996, v_warm=0.2, **common),  # 2.00 (1.996)
             bs.make_row("uniform scikit-fem", vs="scikit-fem", v_cold=0.3, v_warm=0.1, **common),
             bs.make_row("uniform copy", vs="copy", v_cold=0.0049, v_warm=0.0049, **common)]       # 20.41 / 10.20
    rows.append(bs.make_row("local", work="local", size="≤1,000,000", elements=500_000, case="step 9", units=40_000,
                            unit="touched", peak_units=600_000, f_cold=0.3, f_warm=0.2, vs="scikit-fem RGB",
                            v_cold=0.5, v_warm=0.29, peak=6e7, load_avg=2.0))                        # 1.67 / 1.45
    rows.append(bs.make_row("triangle", work="triangle", size="1", elements=1, case="T1", units=4**10, unit="face",
                            f_cold=0.06, f_warm=0.09, vs="copy", v_cold=0.02, v_warm=0.02, peak=5e7,
                            load_avg=2.0))                                                           # 3.00 / 4.50
    rows.append(bs.flat_row(rows))
    return rows


def test_verdicts_of_synthetic_rows():
    rows = synthetic_rows()
    got = {(r["target_key"], r["size"]): r["holds"] for r in rows}
    assert got[("report", "10k")] == "PASS"
    assert got[("report", "100k")] == "MISS"        # warm 5.006 prints 5.01
    assert got[("report", "1m")] == "PASS"          # cold 4.996 prints 5.00
    assert got[("uniform matplotlib", "10k")] == "PASS"   # cold 1.996 prints 2.00
    assert got[("uniform scikit-fem", "10k")] == "—"      # no target
    assert got[("uniform copy", "10k")] == "MISS"
    assert got[("local", "≤1,000,000")] == "MISS"   # warm 1.45 < 1.5
    assert got[("triangle", "1")] == "PASS"         # the target is on the cold call only
    flat = rows[-1]
    # µs per element 5 / 4, 5 / 4, 5 / 3.5 (cold / warm): the cold ones flat, the warm within 12.5 %
    assert flat["ratio_cold"] == 0 and flat["ratio_warm"] == pytest.approx(0.125)
    assert flat["holds"] == "PASS"
    assert rows[2]["peak_bytes_per_element"] == 100 and rows[6]["peak_bytes_per_element"] == 100


def _printed_verdict(cell: dict) -> str:
    if cell["target"] == "—":
        return "—"
    op, bound = cell["target"].split()[:2]
    ratios = [None if x == "—" else float(x) for x in cell["ratio cold / warm"].split(" / ")]
    if "(cold)" in cell["target"]:
        ratios = ratios[:1]
    ok = [r <= float(bound) if op == "≤" else r >= float(bound) for r in ratios if r is not None]
    return "—" if not ok else "PASS" if all(ok) else "MISS"


def test_holds_column_matches_the_printed_numbers():
    rows = synthetic_rows()
    text = bs.table(rows)
    printed = bs.parse_table(text)
    assert len(printed) == len(rows)
    assert [p["holds"] for p in printed] == [r["holds"] for r in rows]
    for p in printed:
        assert p["holds"] == _printed_verdict(p), p
    # the flat row's spread from the report rows' printed µs per element
    rep = [p for p in printed if p["work"] == "report" and p["case"] == "file → JSON"]
    flat = next(p for p in printed if p["case"] == "µs per element flat")
    for i, k in enumerate(("cold", "warm")):
        us = [float(p["µs cold / warm"].split(" / ")[i]) for p in rep]
        med = sorted(us)[len(us) // 2]
        assert float(flat["ratio cold / warm"].split(" / ")[i]) == pytest.approx(
            max(abs(u - med) for u in us) / med, abs=0.0051)
    # a row whose printed ratio is changed across the bound reads differently
    broken = dict(printed[0], **{"ratio cold / warm": "5.01 / 5.00"})
    assert _printed_verdict(broken) == "MISS" != printed[0]["holds"]


def test_summary_and_table_from_json(tmp_path, capsys):
    rows = bs.ordered(synthetic_rows()[::-1])
    assert [r["work"] for r in rows][:4] == ["report"] * 4
    assert [r["size"] for r in rows][:4] == ["10k", "100k", "1m", "10k…1m"]  # the spread row after the sizes
    s = bs.summary(rows)
    assert "report               ≤ 5          PASS 2/3; MISS: 100k file → JSON" in s
    assert "triangle             ≤ 3 (cold)   PASS 1/1" in s
    out = tmp_path / "r.json"
    out.write_text(json.dumps({"rows": rows}))
    assert bs.main(["--table", "--out", str(out)]) == 0
    assert bs.parse_table(capsys.readouterr().out)[3]["holds"] == "PASS"
    assert bs.main(["--table", "--readme", "--out", str(out)]) == 0
    short = bs.parse_table(capsys.readouterr().out)
    assert list(short[0]) == bs.README_COLUMNS and len(short) == len(rows)
    for p in short:
        assert p["holds"] == _printed_verdict(p), p
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{bs.README_BEGIN} x -->\nold table\n{bs.README_END}\nafter\n")
    assert bs.main(["--table", "--readme", "--out", str(out), "--readme-file", str(readme)]) == 0
    text = readme.read_text()
    assert "old table" not in text and text.startswith("intro\n") and text.endswith(f"{bs.README_END}\nafter\n")
    assert bs.parse_table(text) == short


def test_readme_says_how_its_table_was_measured(tmp_path):
    """Under the README's table: each run's command line (no machine paths), its start and length, and the
    load over the rows, from the JSON: a sentence written by hand went stale (it named a run of the day before)."""
    rows = bs.ordered(synthetic_rows())
    runs = [{"argv": ["--repeat", "2", "--lock", "/secret/bench.lock", "--out", "/tmp/x.json"],
             "started": "2026-12-24 03:00:00", "seconds": 516.0, "notes": []},
            {"argv": ["--works", "report", "--append", "--lock=/secret/l"], "started": "2026-12-24 03:09:00",
             "seconds": 75.0, "notes": []}]
    out = tmp_path / "r.json"
    out.write_text(json.dumps({"rows": rows, "runs": runs}))
    readme = tmp_path / "README.md"
    readme.write_text(f"intro\n{bs.README_BEGIN} x -->\nold\n{bs.README_END}\n")
    assert bs.main(["--table", "--readme", "--out", str(out), "--readme-file", str(readme)]) == 0
    text = readme.read_text()
    said = text[text.index("Measured by"):text.index(bs.README_END)]
    assert "`python benchmarks/bench_scale.py --repeat 2 --lock …` (started 2026-12-24 03:00:00, 8.6 min)" in said
    assert "`python benchmarks/bench_scale.py --works report --append` (started 2026-12-24 03:09:00, 1.2 min)" in said
    assert "/secret" not in said and "x.json" not in said
    loads = [r["load"] for r in rows if r["load"] is not None]
    assert f"over the rows {min(loads):.1f}–{max(loads):.1f}." in said


def test_children_measure_in_process(tmp_path):
    pytest.importorskip("triangle")
    path, n = bs.triangle_mesh(tmp_path, "1k")
    assert 900 < n < 1200 and path.with_suffix(".npz").exists()
    fl = bs.measure("report-floor", {"path": str(path)}, warm_max=1)
    ft = bs.measure("report-fourtle", {"path": str(path)}, warm_max=1)
    from fourtle.core.mesh_analysis import analyze_mesh
    from fourtle.io.mesh_read import read_mesh
    import hashlib

    want = hashlib.sha256(analyze_mesh(read_mesh(str(path)), 0).to_json().encode()).hexdigest()[:16]
    assert ft["sha256"] == want and "sha256" not in fl
    for r in (fl, ft):
        assert r["cold_s"] > 0 and len(r["warm_s"]) == 1 and r["load"] >= 0 and r["copy_s"] == []
    u = bs.measure("uniform-fourtle", {"npz": str(path.with_suffix(".npz")), "level": 1}, warm_max=1)
    assert u["faces"] == 4 * n and len(u["copy_s"]) == 6
    t = bs.measure("triangle", {"level": 3}, warm_max=1)
    assert t["faces"] == 64 and t["copy_s"]


def test_lock_is_held_in_rounds_and_let_go_past_its_budget(tmp_path):
    import fcntl

    path = str(tmp_path / "bench.lock")

    def free() -> bool:
        with open(path, "a") as f:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                return False
            fcntl.flock(f, fcntl.LOCK_UN)
            return True

    lock = bs.Lock(path, budget=1000)
    with bs.held(lock):
        assert not free()
        first = lock.f
    with bs.held(lock):  # within the budget: the same hold
        assert lock.f is first and not free()
    lock.budget = 0      # past it: let go before the round, taken again
    with bs.held(lock):
        assert lock.f is not first and not free()
    lock.release()
    assert free()
    with bs.held(None):
        assert free()


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="VmHWM is Linux's")
def test_child_peak_is_its_own_not_its_parents():
    """A fresh child's peak memory is its own: ``ru_maxrss`` carries the parent's peak over ``exec``, so after
    a 10 M-element run the one-triangle row once said 5 487 B per face (5.7 GB) where its child used ~46."""
    import numpy as np

    big = np.ones(300 * 2**20 // 8)  # this process's peak goes 300 MB up, and stays there when it is freed
    del big
    got = bs.run_child("triangle", {"level": 4})
    assert got["faces"] == 4**4
    assert got["peak_bytes"] < 100 * 2**20, got["peak_bytes"]


def test_reset_peak_forgets_what_was_freed():
    import subprocess

    code = ("import sys; sys.path.insert(0, sys.argv[1]); import _timing, numpy as np\n"
            "a = np.ones(200 * 2**20 // 8); del a\n"
            "before = _timing.peak_rss(); ok = _timing.reset_peak(); after = _timing.peak_rss()\n"
            "print(before, ok, after)")
    out = subprocess.run([sys.executable, "-c", code, str(BENCH)], capture_output=True, text=True, check=True)
    before, ok, after = out.stdout.split()
    assert int(before) > 200 * 2**20
    if ok == "True":
        assert int(after) < int(before) - 150 * 2**20
