import json
import subprocess
import sys

import pytest

from fourtle.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_text_output_has_the_paper_numbers_for_T1(capsys):
    code, out, err = run(capsys, "analyze", "--preset", "T1", "--level", "4")
    assert code == 0 and not err
    assert "K = 15" in out and "ending case (1)" in out
    # Table 2 first row and Table 3 values, as computed
    assert "145.455" in out and "32.595" in out and "1.950" in out
    for title, value in [("RI bound", "45"), ("Improved bound", "30"), ("Quasi-exact bound", "16"),
                         ("Exact procedure", "15")]:
        assert any(ln.strip().startswith(title) and ln.split()[-2] == value for ln in out.splitlines()), title
    assert "agrees" in out and "DIFFERS" not in out


def test_json_has_the_design_schema(capsys):
    code, out, _ = run(capsys, "analyze", "--angles", "114.624", "54.900", "10.475", "--level", "3", "--json")
    d = json.loads(out)
    assert set(d) >= {"input", "K", "cycle_start", "first_nonobtuse", "classes", "bounds", "counts"}
    assert d["K"] == 4 and d["cycle_start"] == 2 and d["first_nonobtuse"] == 2
    assert len(d["input"]["vertices"]) == 3 and len(d["input"]["angles_deg"]) == 3
    assert d["classes"][0]["index"] == 0 and d["classes"][0]["obtuse"] is True
    for k, b in d["bounds"].items():
        assert set(b) >= {"value", "observed", "holds", "hypothesis_met", "ref"}
    assert d["counts"]["levels"] == [[1], [2, 2], [4, 8, 4], [8, 24, 24, 8]]
    assert d["counts"]["prop10"][3] == [8, 24, 24, 8]


def test_json_keeps_big_counts_as_integers(capsys):
    code, out, _ = run(capsys, "analyze", "--preset", "T4", "--level", "80", "--json")
    d = json.loads(out)
    last = d["counts"]["levels"][80]
    assert all(isinstance(x, int) for x in last) and sum(last) == 4**80


def test_vertices_input(capsys):
    code, out, _ = run(capsys, "analyze", "--vertices", "0", "0", "1", "0", "0.5", "0.5", "--json")
    assert json.loads(out)["K"] == 1  # right isosceles from exact grid vertices


@pytest.mark.parametrize("argv,msg", [
    (["analyze", "--vertices", "0", "0", "1", "1", "2", "2"], "degenerate"),
    (["analyze", "--angles", "0", "90", "90"], "positive"),
    (["analyze", "--preset", "nope"], "Unknown preset"),
    (["analyze", "--preset", "T1", "--level", "-3"], "level"),
    (["analyze", "--angles", "1", "2"], "expected 3"),
    (["analyze"], "required"),
    (["analyze", "--vertices", "0", "0", "1", "0", "nan", "1"], "finite"),
])
def test_bad_arguments_give_one_line_and_status_2(argv, msg):
    p = subprocess.run([sys.executable, "-m", "fourtle", *argv], capture_output=True, text=True)
    assert p.returncode == 2
    assert msg in p.stderr and "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and p.stdout == ""


def test_long_orbits_are_abbreviated(capsys):
    code, out, _ = run(capsys, "analyze", "--vertices", "0", "0", "1", "0", "0.001", "0.001", "--level", "2")
    assert code == 0 and "more rows" in out


def test_session_input_takes_the_sessions_level_unless_given(tmp_path, capsys):
    from fourtle import preset
    from fourtle.io.session import Session, save_session

    f = tmp_path / "s.json"
    save_session(f, Session(preset("T4"), level=3))
    code, out, _ = run(capsys, "analyze", "--session", str(f), "--json")
    d = json.loads(out)
    assert d["K"] == 4 and len(d["counts"]["levels"]) == 4
    code, out, _ = run(capsys, "analyze", "--session", str(f), "--level", "1", "--json")
    assert len(json.loads(out)["counts"]["levels"]) == 2


# ------------------------------------------------------------------ numbers as typed
def test_negative_numbers_in_exponent_form_are_numbers(capsys):
    code, out, err = run(capsys, "analyze", "--vertices", "0", "0", "1", "0", "0.5", "-1e-3", "--json")
    assert code == 0, err
    assert json.loads(out)["input"]["vertices"][2] == [0.5, -0.001]
    for value in ("-inf", "-nan", "-Infinity"):
        code, out, err = run(capsys, "analyze", "--vertices", "0", "0", "1", "0", "0.5", value)
        assert code == 2 and "finite" in err and "expected 6" not in err, (value, err)
    code, out, err = run(capsys, "analyze", "--vertices", "0", "0", "1", "0", "-1/3", "-2E+0", "--json")
    assert code == 0 and json.loads(out)["input"]["vertices"][2] == [-1 / 3, -2.0]


def test_fractions_are_exact_then_rounded_once(capsys):
    from fractions import Fraction

    from fourtle import Triangle

    code, out, _ = run(capsys, "analyze", "--angles", "1/3", "1/3", "1/3", "--json")
    assert code == 0 and json.loads(out)["K"] == 2  # exactly equilateral
    code, out, _ = run(capsys, "analyze", "--vertices", "0", "0", "1", "0", "1/3", "2/7", "--json")
    want = Triangle.from_vertices([(0, 0), (1, 0), (float(Fraction(1, 3)), float(Fraction(2, 7)))])
    assert json.loads(out)["input"]["squared_edges"] == list(want.squared_edges)


@pytest.mark.parametrize("value, msg", [("abc", "expected a number, got 'abc'"), ("1/0", "divides by zero"),
                                        ("1/2/3", "fraction like 1/3"), ("", "empty"),
                                        ("1" * 500, "500 characters"), ("1" + "0" * 309 + "/1", "too large")])
def test_bad_numbers_are_one_line(capsys, value, msg):
    code, out, err = run(capsys, "analyze", "--angles", "90", "45", value)
    assert code == 2 and out == "" and msg in err and len(err.splitlines()) == 1, err


@pytest.mark.parametrize("argv, msg", [
    (["--level", "10001"], "--level must be at most 10,000, got 10,001."),
    (["--level", "1" + "0" * 30], "--level must be at most 10,000, got 1,000,000,000,000,000,000,000,000,000,000."),
    (["--level", "2.5"], "expected a whole number, got '2.5'"),
    (["--level", "-1"], "--level must be between 0 and 10,000, got -1."),
    (["--max-rows", "-1"], "--max-rows must be between 0 and"),
    (["--max-rows", "x"], "expected a whole number"),
])
def test_out_of_range_options_are_refused_at_once(capsys, argv, msg):
    import time

    t0 = time.perf_counter()
    code, out, err = run(capsys, "analyze", "--preset", "T1", *argv)
    assert time.perf_counter() - t0 < 1.0
    assert code == 2 and out == "" and msg in err and len(err.splitlines()) == 1, err


def _table_rows(out: str, title: str) -> list[str]:
    """The data lines of the table under ``title`` (after its header and rule)."""
    lines = out.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith(title)) + 3
    rows = []
    while i < len(lines) and lines[i].strip() and not lines[i].startswith("  ("):
        rows.append(lines[i])
        i += 1
    return rows


@pytest.mark.parametrize("max_rows", [1, 2, 3, 4, 5, 6, 10, 15, 16, 17])
def test_max_rows_prints_that_many_rows_head_and_tail(capsys, max_rows):
    # T1: K = 15 classes (16 rows with the closing "= t13"); level 20: 21 count rows
    code, out, err = run(capsys, "analyze", "--preset", "T1", "--level", "20", "--max-rows", str(max_rows))
    assert code == 0, err
    for title, n, unit in [("Sequence of dissimilar", 15, "row"), ("Triangles of each class", 21, "level")]:
        rows = _table_rows(out, title)
        more = [r for r in rows if "…" in r]
        data = [r for r in rows if "…" not in r]
        if title.startswith("Sequence"):
            assert data[-1].split()[0] == "15" and "= t13" in data[-1]
            data = data[:-1]
        firsts = [int(r.split()[0]) for r in data]
        assert len(firsts) == min(n, max_rows) and len(set(firsts)) == len(firsts)
        assert firsts == sorted(firsts) and firsts[0] == 0 and all(0 <= f < n for f in firsts)
        if n > max_rows:
            assert len(more) == 1
            left = n - max_rows
            assert f"… {left} more {unit}{'' if left == 1 else 's'}" in more[0]
            tail = min(5, max_rows // 2)
            assert firsts[max_rows - tail:] == list(range(n - tail, n))
            assert firsts[: max_rows - tail] == list(range(max_rows - tail))
            # the "…" line sits between the head and the tail
            k = rows.index(more[0])
            assert int(rows[k - 1].split()[0]) == max_rows - tail - 1
        else:
            assert not more and firsts == list(range(n))
    code, out, _ = run(capsys, "analyze", "--preset", "T1", "--level", "20", "--max-rows", "0")
    assert "more" not in out and len(_table_rows(out, "Triangles of each class")) == 21


def test_singular_and_plural(capsys):
    code, out, _ = run(capsys, "analyze", "--preset", "right-isosceles", "--level", "0")
    assert "K = 1 dissimilar triangle;" in out and "(level 0: 1 triangle)" in out
    code, out, _ = run(capsys, "analyze", "--preset", "T1", "--level", "2", "--max-rows", "14")
    assert "… 1 more row " in out and "1 more rows" not in out


def test_json_is_written_only_once_the_whole_answer_is_known(capsys, monkeypatch):
    from fourtle.core.analysis import Analysis

    real = Analysis.to_json

    def broken(self):  # a number JSON cannot hold, at the very end of the document
        d = real(self)
        d["counts"]["limits"] = [float("nan")]
        return d

    monkeypatch.setattr(Analysis, "to_json", broken)
    code, out, err = run(capsys, "analyze", "--preset", "T1", "--level", "30", "--json")
    assert code == 2 and out == "" and len(err.splitlines()) == 1 and "JSON" in err


def test_csv_is_written_only_once_the_whole_table_is_known(capsys, monkeypatch):
    from fourtle.io import tables

    def broken(a):
        yield ["level", "total"]
        raise tables.ExportError("table broke half-way")

    monkeypatch.setitem(tables._ROWS, "counts", lambda a: list(broken(a)))
    code, out, err = run(capsys, "analyze", "--preset", "T1", "--csv", "counts")
    assert code == 2 and out == "" and "half-way" in err


def test_levels_above_the_table_print_exact_counts(capsys):
    from fourtle.core.limits import MAX_COUNT_LEVEL, MAX_TABLE_LEVEL

    code, out, err = run(capsys, "analyze", "--preset", "T1", "--level", "7200", "--json")
    assert code == 0, err
    d = json.loads(out)["counts"]
    assert d["level"] == 7200 and len(d["levels"]) == MAX_TABLE_LEVEL + 1
    assert sum(d["at_level"]) == 4**7200 and len(str(d["at_level"][13])) > 4300  # past Python's default limit
    code, out, err = run(capsys, "analyze", "--preset", "T1", "--level", str(MAX_COUNT_LEVEL), "--csv", "counts")
    assert code == 0, err
    last = out.splitlines()[-1].split(",")
    assert last[0] == str(MAX_COUNT_LEVEL) and int(last[1]) == 4**MAX_COUNT_LEVEL == sum(map(int, last[2:17]))
    code, out, err = run(capsys, "analyze", "--preset", "T4", "--level", "7200")
    assert code == 0, err
    at = [int(ln.split("=")[1]) for ln in out.splitlines() if ln.startswith("    t") and " = " in ln]
    assert "the counts at level 7,200 follow" in out and len(at) == 4 and sum(at) == 4**7200
