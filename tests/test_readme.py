"""The README's library example runs as written, and its CLI lines parse."""

import re
import shlex
from pathlib import Path

import pytest

README = (Path(__file__).resolve().parents[1] / "README.md").read_text("utf-8")


def test_readme_python_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", README, re.S)
    assert blocks
    ns: dict = {}
    for b in blocks:
        exec(compile(b, "README.md", "exec"), ns)
    a, mesh = ns["a"], ns["mesh"]
    assert mesh.n_faces == 4**8 and int(mesh.labels.max()) == min(8, a.K - 1)
    assert sum(ns["class_counts"](ns["t"], 1000)) == 4**1000


@pytest.mark.parametrize("line", [ln for b in re.findall(r"```sh\n(.*?)```", README, re.S)
                                  for ln in b.splitlines() if ln.startswith("fourtle analyze")])
def test_readme_cli_examples_run(line, capsys):
    from fourtle.cli import main

    argv = shlex.split(line.split("#")[0])[1:]
    assert main(argv) == 0
    assert capsys.readouterr().out
