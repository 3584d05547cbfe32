"""``fourtle analyze --mesh F --workers N --chunk-elements K --scheduler ADDRESS`` (issue 20 item 5): the same
report as without them, and one-line refusals."""

import json
import os
import subprocess
import sys

import pytest

from fourtle.cli import main
from fourtle.core import mesh_chunks as C
from fourtle.io.samples import sample_path

SAMPLE = str(sample_path("lshape"))


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def plain_json():
    import io
    from contextlib import redirect_stdout

    buf = io.StringIO()
    with redirect_stdout(buf):
        assert main(["analyze", "--mesh", SAMPLE, "--level", "2", "--json"]) == 0
    return buf.getvalue()


@pytest.mark.parametrize("flags", [["--chunk-elements", "97"], ["--chunk-elements", "1_000"],
                                   ["--chunk-elements", "300", "--workers", "1"]])
def test_chunked_json_is_the_plain_json(capsys, plain_json, flags):
    code, out, err = run(capsys, "analyze", "--mesh", SAMPLE, "--level", "2", "--json", *flags)
    assert code == 0 and not err
    assert out == plain_json


def test_chunked_text_report_reads_like_the_plain_one(capsys):
    code, plain, _ = run(capsys, "analyze", "--mesh", SAMPLE, "--level", "3")
    code2, out, err = run(capsys, "analyze", "--mesh", SAMPLE, "--level", "3", "--chunk-elements", "200")
    assert code == code2 == 0 and not err
    assert out == plain


def test_partition_key_and_large_mesh_threshold(capsys, plain_json, monkeypatch):
    code, out, _ = run(capsys, "analyze", "--mesh", SAMPLE, "--level", "2", "--json", "--partition", "4t-le",
                       "--chunk-elements", "250")
    d = json.loads(out)
    assert code == 0 and list(d)[:2] == ["file", "partition"]
    assert {k: v for k, v in d.items() if k != "partition"} == json.loads(plain_json)
    # above the threshold a mesh is reported by chunks without being asked: the same JSON
    monkeypatch.setattr(C, "AUTO_CHUNK_ELEMENTS", 100)
    monkeypatch.setattr(C, "DEFAULT_CHUNK_ELEMENTS", 333)
    seen = []
    real = C.ChunkedReport.finish
    monkeypatch.setattr(C.ChunkedReport, "finish", lambda self: seen.append(self.chunks) or real(self))
    code, out, _ = run(capsys, "analyze", "--mesh", SAMPLE, "--level", "2", "--json")
    assert code == 0 and out == plain_json and seen == [3]


def test_two_worker_processes_through_the_command_line(plain_json):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in [os.environ.get("PYTHONPATH"),
                                                                  os.path.dirname(C.__file__) + "/../.."] if p))
    p = subprocess.run([sys.executable, "-m", "fourtle", "analyze", "--mesh", SAMPLE, "--level", "2", "--json",
                        "--workers", "2", "--chunk-elements", "400"], capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr
    assert p.stdout == plain_json and p.stderr == ""


@pytest.mark.parametrize("argv, said", [
    (["--workers", "0"], "--workers must be a whole number from 1 to 1,024, got 0."),
    (["--workers", "5000"], "--workers must be a whole number from 1 to 1,024, got 5000."),
    (["--chunk-elements", "0"], "--chunk-elements must be at least 1 element, got 0."),
    (["--scheduler", " "], "--scheduler needs an address: local-dask or tcp://host:8786."),
    (["--chunk-elements", "9", "--csv", "shapes"], "--csv shapes lists every element or shape of the whole mesh"),
    (["--workers", "2", "--claims"], "--claims evaluates every distinct shape of the whole mesh in one process"),
    (["--workers", "2", "--partition", "bisection"], "--workers is for the 4T-LE mesh report"),
])
def test_refusals_are_one_sentence(capsys, argv, said):
    code, out, err = run(capsys, "analyze", "--mesh", SAMPLE, *argv)
    assert code == 2 and out == ""
    assert err.startswith("fourtle: error: ") and said in err and err.count("\n") == 1 and "Traceback" not in err


def test_chunk_options_without_a_mesh(capsys):
    code, _, err = run(capsys, "analyze", "--squared-edges", "3", "2", "2", "--workers", "2")
    assert code == 2 and "--workers is for a mesh: give the mesh with --mesh FILE." in err


def test_a_bad_worker_count_type_is_a_usage_line(capsys):
    code, out, err = run(capsys, "analyze", "--mesh", SAMPLE, "--workers", "two")
    assert code == 2 and out == "" and "--workers: expected a whole number, got 'two'" in err


def test_unreachable_scheduler(capsys):
    pytest.importorskip("dask.distributed")
    code, out, err = run(capsys, "analyze", "--mesh", SAMPLE, "--json", "--scheduler", "tcp://127.0.0.1:1")
    assert code == 2 and out == ""
    assert err.startswith("fourtle: error: No Dask scheduler answers at tcp://127.0.0.1:1: ")
    assert "dask scheduler" in err and err.count("\n") == 1


def test_missing_dask(capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask", None)
    monkeypatch.setitem(sys.modules, "dask.distributed", None)
    code, out, err = run(capsys, "analyze", "--mesh", SAMPLE, "--scheduler", "local-dask")
    assert code == 2 and out == ""
    assert "Dask is not installed" in err and "pip install 'fourtle[dask]'" in err


def test_help_states_the_memory_bound(capsys):
    code, out, _ = run(capsys, "analyze", "--help")
    out = " ".join(out.split())
    assert code == 0
    for text in ("--workers N", "--chunk-elements K", "--scheduler ADDRESS", "bytes per element of a chunk in each worker",
                 f"{C.AUTO_CHUNK_ELEMENTS:,} elements", "local-dask"):
        assert text in out, text
