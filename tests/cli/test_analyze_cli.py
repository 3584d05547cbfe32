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
