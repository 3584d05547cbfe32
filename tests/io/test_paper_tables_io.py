"""Tables 2–5 as CSV and LaTeX (io.paper_tables), computed for any triangle.

What a reader of a published table may rely on, checked here cell by cell: every number is one of
``fourtle analyze``'s (rounded), every "holds" follows from the row's own printed numbers, numbers
have the paper's 3 decimals unless fewer would break one of those two rules, and no cell carries
float noise.
"""

import csv
import io
import json
import math
import os
import random
import re
import subprocess
import sys
from decimal import Decimal

import pytest

from fourtle import Triangle, analyze, preset
from fourtle.io.paper_tables import TABLE_NAMES, paper_tables, table2, table3, table4, table5
from fourtle.io.tables import analysis_json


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
    # β_MAX over the obtuse t0 … t13 includes t13 (γ = 90.266°): 83.382°, not the printed 77.189°
    assert float(d5["beta_MAX_deg"]) == pytest.approx(83.382, abs=0.015)  # drift of the printed input
    assert d5["holds"] == "true" and d5["N"] == "14"


def test_table5_of_t2_is_over_the_obtuse_classes_before_the_first_nonobtuse():
    # the defect: table5 took t10, the obtuse class of the final cycle t9 ⇄ t10 (β = 43.446 > U =
    # 43.226) and still said holds; the paper's β_MAX is "while the triangle is obtuse", t0 … t8
    a = analyze(preset("T2"), 0)
    d5 = dict(zip(*parse(table5(a).csv())))
    assert d5 == {"beta0_deg": "5.423", "N": "9", "beta_MAX_deg": "26.310", "U_bound_deg": "43.226",
                  "holds": "true"}
    assert d5["beta_MAX_deg"] == f"{a.classes[8].angles_deg[1]:.3f}"  # the paper: 26.265, from rounded inputs
    assert a.classes[10].obtuse and a.classes[10].angles_deg[1] > a.bounds["beta_upper"].value


def test_table5_of_a_nonobtuse_triangle_has_no_beta_to_bound():
    # β₀ = 60° > U = 40.893° for the equilateral: printing β₀ as β_MAX beside "holds" would contradict
    a = analyze(preset("equilateral"), 0)
    d5 = dict(zip(*parse(table5(a).csv())))
    assert (d5["N"], d5["beta_MAX_deg"], d5["holds"]) == ("0", "", "true")
    assert "vacuously" in a.bounds["beta_upper"].note


# ------------------------------------------------------------------ a reader's checks

NUMBER = re.compile(r"^-?\d+(?:\.(\d+))?$")


def decimals(cell: str) -> int:
    m = NUMBER.match(cell)
    assert m, cell
    return len(m.group(1) or "")


def same(cell: str, value) -> bool:
    """Whether the printed ``cell`` is ``value`` rounded to the cell's own decimals."""
    if isinstance(value, bool) or value is None:
        return cell == {True: "true", False: "false", None: ""}[value]
    if isinstance(value, int):
        return cell == str(value)
    return cell == f"{value:.{decimals(cell)}f}"


def assert_tables_are_the_analysis(csvs: dict[str, str], doc: dict) -> None:
    """Every number of Tables 2–5 against the ``analyze --json`` document ``doc``."""
    b = doc["bounds"]
    rows = parse(csvs["table2"])
    head = rows[0]
    assert len(rows) == 1 + doc["K"]
    for r in rows[1:]:
        d = dict(zip(head, r))
        c = doc["classes"][int(d["n"])]
        for col, v in zip(("gamma_deg", "beta_deg", "alpha_deg"), c["angles_deg"]):
            assert same(d[col], v), (col, d, c)
        assert d["kind"] == ("obtuse" if c["obtuse"] else "right" if c["right"] else "acute")
    g, be, al = doc["input"]["angles_deg"]
    d3 = dict(zip(*parse(csvs["table3"])))
    assert all(same(d3[k], v) for k, v in (("gamma0_deg", g), ("beta0_deg", be), ("alpha0_deg", al))), d3
    for k in ("ri_bound", "improved_bound", "quasi_exact_bound", "lower_bound", "exact_procedure"):
        assert same(d3[k], b[k]["value"]), (k, d3)
    assert d3["K"] == str(doc["K"])
    d4 = dict(zip(*parse(csvs["table4"])))
    lo, hi = b["alpha_max_lower"], b["alpha_max_upper"]
    assert same(d4["alpha0_deg"], al) and same(d4["L_bound_deg"], lo["value"]), d4
    assert same(d4["alpha_MAX_deg"], lo["observed"]) and same(d4["alpha_MAX_deg"], hi["observed"]), d4
    assert same(d4["U_bound_deg"], hi["value"]), d4
    assert (d4["lower_holds"], d4["upper_holds"], d4["upper_hypothesis_met"]) == tuple(
        "true" if x else "false" for x in (lo["holds"], hi["holds"], hi["hypothesis_met"]))
    d5 = dict(zip(*parse(csvs["table5"])))
    up = b["beta_upper"]
    assert same(d5["beta0_deg"], be) and d5["N"] == str(doc["first_nonobtuse"]) and same(d5["U_bound_deg"], up["value"])
    assert same(d5["beta_MAX_deg"], up["observed"] if doc["first_nonobtuse"] > 0 else None), d5
    assert d5["holds"] == ("true" if up["holds"] else "false")


def assert_holds_follow_from_the_printed_numbers(csvs: dict[str, str], doc: dict) -> None:
    """A reader with only the printed strings reaches every verdict the table prints (Tables 4, 5),
    and from Table 3's printed counts every verdict ``analyze`` gives on them."""
    d3 = {k: int(v) for k, v in zip(*parse(csvs["table3"])) if NUMBER.match(v) and "." not in v}
    K, b = d3["K"], doc["bounds"]
    for key, reads in (("ri_bound", K <= d3.get("ri_bound", K)), ("improved_bound", K <= d3["improved_bound"]),
                       ("quasi_exact_bound", K <= d3.get("quasi_exact_bound", -1)),
                       ("lower_bound", d3["lower_bound"] <= K), ("exact_procedure", d3.get("exact_procedure") == K)):
        assert reads == b[key]["holds"], (key, d3)
    d4 = dict(zip(*parse(csvs["table4"])))
    L, amax, U = (Decimal(d4[k]) for k in ("L_bound_deg", "alpha_MAX_deg", "U_bound_deg"))
    assert d4["lower_holds"] == ("true" if L <= amax else "false"), d4
    assert d4["upper_holds"] == ("true" if amax <= U else "false"), d4
    d5 = dict(zip(*parse(csvs["table5"])))
    if d5["N"] == "0":
        assert d5["beta_MAX_deg"] == "" and d5["holds"] == "true"
    else:
        assert d5["holds"] == ("true" if Decimal(d5["beta_MAX_deg"]) <= Decimal(d5["U_bound_deg"]) else "false"), d5


def assert_rounded_as_the_paper_prints(a) -> None:
    """No float noise: decimals are 3, or the fewest that keep the table's promises."""
    tables = paper_tables(a)
    for t in tables:
        for line in (t.csv().splitlines()[1:]):
            for cell in next(csv.reader([line])):
                if NUMBER.match(cell):
                    assert decimals(cell) in (0, *range(3, 16)), (t.name, cell)
        tex = t.latex().split(r"\midrule")[1]
        for cell in re.split(r" & | \\\\\n?", tex):
            assert not re.search(r"\d\.\d{16,}|e-\d|99999999|00000000\d", cell), (t.name, cell)
    b = a.bounds
    lo, hi, up = b["alpha_max_lower"], b["alpha_max_upper"], b["beta_upper"]
    claims = {"table4": [(lo.value, lo.observed, lo.holds), (hi.observed, hi.value, hi.holds)],
              "table5": [(up.observed, up.value, up.holds)] if a.first_nonobtuse else []}
    keys = {"table4": ("L_bound_deg", "alpha_MAX_deg", "U_bound_deg"), "table5": ("beta_MAX_deg", "U_bound_deg")}
    for t in tables[2:]:
        d = dict(zip(*parse(t.csv())))
        ds = {decimals(d[k]) for k in keys[t.name] if d[k]}
        assert len(ds) <= 1, d
        n = ds.pop() if ds else 3
        if n > 3:  # one decimal fewer would print a wrong verdict, or two different sides alike
            def reads(x, y, holds, k=n - 1):
                px, py = Decimal(f"{x:.{k}f}"), Decimal(f"{y:.{k}f}")
                return (px <= py) == holds and (px != py or abs(x - y) <= 1e-9)
            assert not all(reads(*c) for c in claims[t.name]), (t.name, d)


def random_triangles(n: int, seed: int = 20040716):
    """Obtuse, acute and right triangles of every shape, some given as small integer vertices (exact
    isosceles and right ones among them)."""
    rng = random.Random(seed)
    out = []
    while len(out) < n:
        if len(out) % 4 == 3:
            pts = [(0, 0), (rng.randint(1, 12), 0), (rng.randint(-6, 12), rng.randint(1, 9))]
            try:
                out.append(Triangle.from_vertices(pts))
            except Exception:  # collinear: not a triangle
                continue
        else:
            g = rng.uniform(60.5, 178.5) if len(out) % 4 else rng.uniform(90.2, 179.0)
            a = rng.uniform(min(0.3, (180 - g) / 3), (180 - g) / 2)
            out.append(Triangle.from_angles(g, 180 - g - a, a))
    return out


def _csvs(a) -> dict[str, str]:
    return {t.name: t.csv() for t in paper_tables(a)}


def test_200_random_triangles_tables_are_the_analysis_and_their_verdicts_read_right():
    kinds = set()
    for t in random_triangles(200):
        a = analyze(t, 0)
        kinds.add("obtuse" if t.obtuse else "right" if t.right else "acute")
        doc = json.loads(analysis_json(a))  # what analyze --json prints
        csvs = _csvs(a)
        assert_tables_are_the_analysis(csvs, doc)
        assert_holds_follow_from_the_printed_numbers(csvs, doc)
        assert_rounded_as_the_paper_prints(a)
    assert kinds == {"obtuse", "acute", "right"}


def test_fourtle_figures_tables_equal_fourtle_analyze_json_for_t1_to_t4(tmp_path):
    # separate processes, as a reader would run them (all at once: each mostly waits on Qt's start)
    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen"}
    names = ["T1", "T2", "T3", "T4"]
    figs = {n: subprocess.Popen([sys.executable, "-m", "fourtle", "figures", "--preset", n, "-o",
                                 str(tmp_path / n), "--format", "svg", "--level", "0"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env) for n in names}
    docs = {n: subprocess.Popen([sys.executable, "-m", "fourtle", "analyze", "--preset", n, "--json"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env) for n in names}
    for n in names:
        _, err = figs[n].communicate(timeout=300)
        assert figs[n].returncode == 0, err
        out, err = docs[n].communicate(timeout=300)
        assert docs[n].returncode == 0, err
        doc = json.loads(out)
        csvs = {t: (tmp_path / n / f"{t}.csv").read_text(encoding="utf-8") for t in TABLE_NAMES}
        assert_tables_are_the_analysis(csvs, doc)
        assert_holds_follow_from_the_printed_numbers(csvs, doc)
        for t in TABLE_NAMES:  # the LaTeX prints the CSV's very digits
            tex = (tmp_path / n / f"{t}.tex").read_text(encoding="utf-8")
            for line in csvs[t].splitlines()[1:]:
                for cell in next(csv.reader([line])):
                    if NUMBER.match(cell):
                        assert cell in tex, (n, t, cell)
        assert "99999999" not in "".join(csvs.values())  # 145.45499999999998 was γ0 of T1


def test_a_true_claim_whose_sides_round_alike_prints_them_apart():
    # the needle: α_MAX = 1.78991°, U = 1.79035°: both "1.790" at the paper's 3 decimals
    a = analyze(preset("needle"), 0)
    hi = a.bounds["alpha_max_upper"]
    assert hi.holds and f"{hi.observed:.3f}" == f"{hi.value:.3f}" and hi.observed != hi.value
    d4 = dict(zip(*parse(table4(a).csv())))
    assert decimals(d4["alpha_MAX_deg"]) == decimals(d4["U_bound_deg"]) == 4
    assert Decimal(d4["alpha_MAX_deg"]) < Decimal(d4["U_bound_deg"]) and d4["upper_holds"] == "true"
    # its L and α_MAX are one float (the same number): they print alike and L ≤ α_MAX reads true
    lo = a.bounds["alpha_max_lower"]
    assert lo.value == lo.observed and d4["L_bound_deg"] == d4["alpha_MAX_deg"] and d4["lower_holds"] == "true"


def test_a_failing_claim_whose_sides_round_alike_prints_the_difference():
    # found by bisection on α between a holding and a failing eq. (10): β_MAX exceeds U by 1.1e-5°
    g, al = 172.6406215984948, 0.89665322
    a = analyze(Triangle.from_angles(g, 180 - g - al, al), 0)
    up = a.bounds["beta_upper"]
    assert not up.holds and 0 < up.observed - up.value < 1e-4
    assert f"{up.observed:.3f}" == f"{up.value:.3f}"  # 3 decimals would print a tie, and a tie reads "holds"
    d5 = dict(zip(*parse(table5(a).csv())))
    assert d5["holds"] == "false" and Decimal(d5["beta_MAX_deg"]) > Decimal(d5["U_bound_deg"])
    assert decimals(d5["beta_MAX_deg"]) > 3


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
