"""Tables 2–5 as CSV and LaTeX (io.paper_tables), computed for any triangle."""

import csv
import io

import pytest

from fourtle import analyze, preset
from fourtle.io.paper_tables import TABLE_NAMES, paper_tables, table2, table3, table4, table5


def parse(text):
    return list(csv.reader(io.StringIO(text)))


def test_table3_of_t1_is_computed():
    rows = parse(table3(analyze(preset("T1"), 0)).csv())
    head, row = rows
    d = dict(zip(head, row))
    assert (d["ri_bound"], d["improved_bound"], d["quasi_exact_bound"], d["K"]) == ("45", "30", "16", "15")
    assert float(d["gamma0_deg"]) == pytest.approx(145.455, abs=5e-4)


def test_table2_carries_the_printed_rows_beside_the_computed():
    a = analyze(preset("T2"), 0)
    rows = parse(table2(a).csv())
    head = rows[0]
    assert head[:7] == ["n", "gamma_deg", "beta_deg", "alpha_deg", "kind", "phi", "run"]
    assert "printed_gamma_deg" in head
    assert len(rows) == 1 + a.K
    body = [dict(zip(head, r)) for r in rows[1:]]
    assert body[0]["printed_gamma_deg"] == "173.972"
    assert float(body[0]["max_deviation_deg"]) < 5e-4
    # computed columns are fourtle's: the late rows of T2 drift from the printed ones (SPEC §6)
    assert float(body[-1]["gamma_deg"]) != float(body[-1]["printed_gamma_deg"])
    assert [b["kind"] for b in body].count("acute") == 1  # t9 only: t10 obtuse closes the cycle


def test_table2_without_printed_rows():
    t = table2(analyze(preset("equilateral"), 0))
    assert "printed_gamma_deg" not in t.columns
    assert len(t.rows) == 2


def test_table4_and_5_of_t1():
    a = analyze(preset("T1"), 0)
    d4 = dict(zip(*parse(table4(a).csv())))
    assert float(d4["L_bound_deg"]) < float(d4["alpha_MAX_deg"]) < float(d4["U_bound_deg"])
    d5 = dict(zip(*parse(table5(a).csv())))
    # β_MAX over the obtuse classes includes t13 (γ = 90.266°): 83.382°, not the printed 77.189°
    assert float(d5["beta_MAX_deg"]) == pytest.approx(83.382, abs=0.015)  # drift of the printed input
    assert d5["holds"] == "true"


@pytest.mark.parametrize("name", ["T1", "T3", "needle"])
def test_latex_is_a_well_formed_table(name):
    for t in paper_tables(analyze(preset(name), 0)):
        tex = t.latex()
        assert tex.count(r"\begin{tabular}") == 1 and tex.count(r"\end{tabular}") == 1
        body = tex.split(r"\midrule")[1].split(r"\bottomrule")[0].strip().splitlines()
        assert len(body) == len(t.rows)
        spec = tex.split(r"\begin{tabular}{")[1].split("}")[0]
        for line in body:
            assert line.endswith(r"\\")
            # every row has one cell per column, and no unescaped special character
            assert line[:-2].count(" & ") == len(spec) - 1
            assert "_" not in line.replace(r"\_", "")
    assert [t.name for t in paper_tables(analyze(preset(name), 0))] == list(TABLE_NAMES)
