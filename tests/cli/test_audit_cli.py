import json

import pytest

from fourtle.cli import COMMANDS, main
from fourtle.core.atlas import CLAIM_KEYS


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_registered():
    assert COMMANDS["audit"] == "audit"


def test_json_has_the_issue_schema(capsys):
    code, out, err = run(capsys, "audit", "--samples", "800", "--seed", "3", "--json")
    assert code == 0 and not err
    d = json.loads(out)
    assert list(d) == ["claims"] and list(d["claims"]) == list(CLAIM_KEYS)
    some = False
    for key, c in d["claims"].items():
        for k in ("tested", "hypothesis_met", "violations"):
            assert isinstance(c[k], int) and c[k] >= 0, (key, k)
        assert c["tested"] == 800 and c["violations"] <= c["hypothesis_met"] <= c["tested"]
        ce = c["counterexample"]
        assert (ce is None) == (c["violations"] == 0)
        if ce is not None:
            some = True
            assert len(ce["vertices"]) == 3 and all(len(p) == 2 and all(isinstance(v, float) for v in p)
                                                    for p in ce["vertices"])
            g, b, a = ce["angles_deg"]
            assert g >= b >= a > 0 and g + b + a == pytest.approx(180)
            assert ce["confirmed"] is True
    assert some
    # deterministic for a seed
    _, again, _ = run(capsys, "audit", "--samples", "800", "--seed", "3", "--json")
    assert again == out


def test_text_table_lists_every_claim(capsys):
    code, out, _ = run(capsys, "audit", "--samples", "400", "--seed", "1")
    assert code == 0
    lines = out.splitlines()
    assert lines[0].startswith("Audit of the published claims: 400 triangles, seed 1")
    for key in CLAIM_KEYS:
        assert any(ln.strip().startswith(key + " ") for ln in lines), key
    assert "Cross-check" in out and "every claim agrees" in out


@pytest.mark.parametrize("argv, word", [(["--samples", "0"], "--samples"), (["--seed", "-3"], "--seed"),
                                        (["--max-classes", "0"], "--max-classes")])
def test_bad_arguments_exit_2_with_a_sentence(capsys, argv, word):
    code, out, err = run(capsys, "audit", *argv)
    assert code == 2 and not out
    assert err.startswith("fourtle: error:") and word in err


@pytest.mark.parametrize("argv, msg", [
    (["--samples", "-1"], "--samples must be between 1 and 10,000,000, got -1."),
    (["--samples", "10000001"], "--samples must be between 1 and 10,000,000, got 10,000,001."),
    (["--samples", "1" + "0" * 40], "--samples must be between 1 and 10,000,000, got 10,000,000,000,000,000,000,000,000,000,000,000,000,000."),
    (["--samples", "1e3"], "expected a whole number, got '1e3'"),
    (["--seed", str(2**63)], "--seed must be between 0 and 9,223,372,036,854,775,807"),
    (["--max-classes", "10000001"], "--max-classes must be between 1 and 10,000,000"),
])
def test_every_count_is_bounded_with_one_line(capsys, argv, msg):
    code, out, err = run(capsys, "audit", *argv)
    assert code == 2 and not out and msg in err and len(err.splitlines()) == 1, err


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5])
def test_a_handful_of_samples_works(capsys, n):
    code, out, err = run(capsys, "audit", "--samples", str(n), "--seed", "2")
    assert code == 0, err
    assert out.startswith(f"Audit of the published claims: {n} triangle{'' if n == 1 else 's'}, seed 2")
