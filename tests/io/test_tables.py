import csv
import io
import json

import pytest

from fourtle import InvalidInputError, analyze, preset
from fourtle.io.tables import (
    BOUNDS_COLUMNS, bounds_csv, classes_csv, counts_csv, write_csv, write_json_file,
)


def _rows(text):
    return list(csv.reader(io.StringIO(text)))


@pytest.fixture(scope="module")
def t1():
    return analyze(preset("T1"), level=60)


def test_bounds_csv_has_every_claim_with_paper_and_exact_values(t1):
    rows = _rows(bounds_csv(t1))
    assert rows[0] == BOUNDS_COLUMNS
    by_key = {r[0]: dict(zip(rows[0], r)) for r in rows[1:]}
    assert set(by_key) == set(t1.bounds)
    # Table 3 for T1: RI 45, improved 30, quasi-exact 16; K = 15
    assert by_key["ri_bound"]["value"] == "45"
    assert by_key["improved_bound"]["value"] == "30"
    assert by_key["quasi_exact_bound"]["value"] == "16"
    assert by_key["exact_procedure"]["observed"] == "15"
    assert by_key["ri_bound"]["holds"] == "true"
    # floats round-trip exactly (repr precision)
    b = t1.bounds["alpha_max_lower"]
    assert float(by_key["alpha_max_lower"]["value"]) == b.value
    assert float(by_key["alpha_max_lower"]["observed"]) == b.observed


def test_counts_csv_keeps_huge_counts_exact(t1):
    rows = _rows(counts_csv(t1))
    header = rows[0]
    assert header[:2] == ["level", "total"] and header[2] == "t0" and header[1 + t1.K] == f"t{t1.K - 1}"
    assert len(rows) == 1 + 61  # header and levels 0 … 60
    last = rows[-1]
    total = int(last[1])
    assert total == 4**60  # 37 digits: a float would have lost the last ones
    counts = [int(x) for x in last[2:2 + t1.K]]
    assert counts == [int(x) for x in t1.counts.levels[60]] and sum(counts) == total
    # classes not yet present are 0, not blank
    assert rows[2][2:2 + t1.K] == ["2", "2"] + ["0"] * (t1.K - 2)
    assert header[-1] == "eq4_agrees" and all(r[-1] == "true" for r in rows[1:])


def test_classes_csv_rows_match_orbit(t1):
    rows = _rows(classes_csv(t1))
    assert len(rows) == 1 + t1.K
    head = rows[0]
    r0 = dict(zip(head, rows[1]))
    assert r0["kind"] == "obtuse"
    assert (int(r0["a"]), int(r0["b"]), int(r0["c"])) == t1.classes[0].squared_edges
    assert float(r0["gamma_deg"]) == t1.classes[0].angles_deg[0]
    assert int(dict(zip(head, rows[-1]))["next"]) == t1.cycle_start


def test_write_csv_to_stream_and_unknown_table(t1):
    buf = io.StringIO()
    write_csv(t1, "counts", buf)
    assert buf.getvalue() == counts_csv(t1)
    with pytest.raises(InvalidInputError, match="Unknown table 'edges'"):
        write_csv(t1, "edges", io.StringIO())


def test_json_file_is_the_design_document_and_written_atomically(tmp_path, t1):
    path = tmp_path / "t1.json"
    path.write_text("old")
    write_json_file(t1, path)
    doc = json.loads(path.read_text())
    assert doc["K"] == 15 and doc["counts"]["levels"][60][0] == t1.counts.levels[60][0]
    assert isinstance(doc["counts"]["levels"][60][-1], int)
    assert doc == json.loads(json.dumps(t1.to_json()))
    assert [p.name for p in tmp_path.iterdir()] == ["t1.json"]  # no temporary file left


def test_cli_csv_counts(capsys):
    from fourtle.cli import main

    assert main(["analyze", "--preset", "T4", "--level", "3", "--csv", "counts"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[:2] == ["level,total,t0,t1,t2,t3,eq4_agrees", "0,1,1,0,0,0,true"]
