"""Start-up (issue 20 item 8): a command imports only what it uses.

``fourtle --version``, ``--help`` and each command's ``--help`` (analyze's and audit's too) import
neither numpy, meshio nor Qt;
``import fourtle`` is light and still gives every public name (PEP 562); a headless ``fourtle analyze``
imports no Qt.  Each check runs in a fresh interpreter (``sys.modules`` of this one has everything).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import fourtle

SRC = str(Path(fourtle.__file__).resolve().parents[1])
HOLE = str(Path(fourtle.__file__).resolve().parent / "resources" / "meshes" / "hole.msh")
HEAVY = ("numpy", "meshio", "PySide6", "shiboken6", "pyqtgraph", "scipy", "skfem", "matplotlib")
QT = ("PySide6", "shiboken6", "pyqtgraph")

#: runs fourtle.cli.main on each argv of sys.argv[1] (JSON), then prints the heavy modules imported
CHILD = r"""
import contextlib, io, json, sys
from fourtle.cli import main
out = {}
for argv in json.loads(sys.argv[1]):
    with contextlib.redirect_stdout(io.StringIO()) as text:
        code = main(argv)
    out[" ".join(argv)] = {"code": code, "chars": len(text.getvalue()),
                           "heavy": sorted({m.split(".")[0] for m in sys.modules} & set(json.loads(sys.argv[2])))}
print(json.dumps(out))
"""


def _run(argvs: list[list[str]], *, separately: bool = True) -> dict:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")]))
    env.pop("FOURTLE_STARTUP_PROBE", None)
    out = {}
    for group in ([a] for a in argvs) if separately else [argvs]:
        r = subprocess.run([sys.executable, "-c", CHILD, json.dumps(group), json.dumps(HEAVY)], env=env,
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        out.update(json.loads(r.stdout.strip().splitlines()[-1]))
    return out


def test_version_imports_no_numpy():
    r = _run([["--version"]])["--version"]
    assert r["code"] == 0 and r["chars"] > 0
    assert r["heavy"] == []  # numpy was imported by fourtle/__init__ -> core: 0.26 s of every --version


#: every command's --help, analyze's and audit's too: the limits they quote (the audits' sizes, the
#: large-mesh chunks) live in core.limits, not in the numpy modules that use them
COMMAND_HELPS = ["shot", "mesh", "export", "figures", "refine", "certify", "analyze", "audit"]


def test_help_and_every_command_help_import_nothing_heavy():
    from fourtle.cli import COMMANDS

    assert set(COMMAND_HELPS) == set(COMMANDS)  # a new command is checked here too
    # one interpreter for all of them: a module one of them imports stays in sys.modules, so the
    # last report is what all of them imported together
    res = _run([["--help"], ["-h"], *([c, "--help"] for c in COMMAND_HELPS)], separately=False)
    for argv, r in res.items():
        assert r["code"] == 0 and r["chars"] > 200, argv
    assert res[f"{COMMAND_HELPS[-1]} --help"]["heavy"] == []


def test_the_limits_the_helps_quote_are_the_modules_own():
    """``audit --help`` and ``analyze --help`` quote core.limits; the audits and the chunked report
    use the same objects under their own names (one number, in one place)."""
    from fourtle.core import audit, family_audit as fa, family_claims as fc, limits as L, mesh_chunks as C

    assert (audit.DEFAULT_MAX_CLASSES, audit.MAX_SAMPLES) == (L.AUDIT_DEFAULT_MAX_CLASSES, L.AUDIT_MAX_SAMPLES)
    assert fc.DEFAULT_MAX_CLASSES is L.CLAIMS_DEFAULT_MAX_CLASSES
    assert (fc.DEFAULT_TRISECTION_LEVELS, fc.DEFAULT_NSECTION_LEVELS) == (8, 6)
    assert fa.DEFAULT_LEVELS is L.FAMILY_AUDIT_DEFAULT_LEVELS and fa.DEFAULT_LEVELS["trisection"] == 8
    assert (fa.DEFAULT_GRID, fa.DEFAULT_SAMPLES, fa.MAX_GRID, fa.MAX_SAMPLES, fa.MAX_LEVELS) == (12, 200, 256, 100_000, 12)
    assert (C.DEFAULT_CHUNK_ELEMENTS, C.AUTO_CHUNK_ELEMENTS, C.BYTES_PER_MESH_ELEMENT, C.BYTES_PER_CHUNK_ELEMENT) == (
        L.DEFAULT_CHUNK_ELEMENTS, L.AUTO_CHUNK_ELEMENTS, L.BYTES_PER_MESH_ELEMENT, L.BYTES_PER_CHUNK_ELEMENT)


def test_a_command_help_still_lists_its_options():
    """Only the command named is built in full, and its help is the whole help."""
    import contextlib
    import io

    from fourtle.cli import build_parser, main

    with contextlib.redirect_stdout(io.StringIO()) as text:
        assert main(["mesh", "--help"]) == 0
    assert "--skip-degenerate" in text.getvalue() and "--partition" in text.getvalue()
    with contextlib.redirect_stdout(io.StringIO()) as text:
        assert main(["--help"]) == 0
    assert all(c in text.getvalue() for c in ("analyze", "audit", "refine", "certify"))
    full = build_parser()  # the whole parser, every command's options (tests/cli/test_cli_options.py)
    sub = next(a for a in full._actions if a.dest == "command")
    assert any(a.dest == "skip_degenerate" for a in sub.choices["mesh"]._actions)
    only = build_parser("analyze")
    sub = next(a for a in only._actions if a.dest == "command")
    assert not any(a.dest == "skip_degenerate" for a in sub.choices["mesh"]._actions)
    assert any(a.dest == "json" for a in sub.choices["analyze"]._actions)


def test_headless_analyze_imports_no_qt():
    res = _run([["analyze", "--preset", "T1"], ["analyze", "--mesh", HOLE, "--json"]], separately=False)
    for argv, r in res.items():
        assert r["code"] == 0 and r["chars"] > 500, argv
    # one interpreter: the report after the mesh is what both imported together
    assert not set(res[f"analyze --mesh {HOLE} --json"]["heavy"]) & set(QT)
    assert "numpy" in res["analyze --preset T1"]["heavy"]  # the analysis itself does use numpy


def test_no_screen_headless_answer_imports_no_qt():
    """``fourtle`` with no display server prints T1's headless analysis: the window's modules,
    imported while a server's handshake is awaited, are not imported when there is none."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "QT_QPA_PLATFORM")}
    env["PYTHONPATH"] = os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")])
    env.pop("FOURTLE_STARTUP_PROBE", None)
    r = subprocess.run([sys.executable, "-c", CHILD, json.dumps([[]]), json.dumps(HEAVY)], env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])[""]
    assert out["code"] == 0 and out["chars"] > 500 and "no screen found" in r.stderr
    assert not set(out["heavy"]) & set(QT)


LIGHT = r"""
import json, sys
import fourtle
before = sorted({m.split(".")[0] for m in sys.modules} & set(json.loads(sys.argv[1])))
names = {n: type(getattr(fourtle, n)).__name__ for n in fourtle.__all__}
ns = {}
exec("from fourtle import *", ns)
print(json.dumps({"before": before, "names": names, "star": sorted(k for k in ns if not k.startswith("__")),
                  "dir": sorted(set(fourtle.__all__) - set(dir(fourtle)))}))
"""


def test_import_fourtle_is_light_and_every_name_resolves():
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([SRC, os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, "-c", LIGHT, json.dumps(HEAVY)], env=env, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["before"] == []  # `import fourtle` alone imports no numpy
    assert sorted(out["names"]) == sorted(fourtle.__all__) and out["star"] == sorted(fourtle.__all__)
    assert out["dir"] == []


def test_the_lazy_names_are_the_modules_objects():
    from fourtle import api
    from fourtle.core import analysis, errors, mesh, partition, presets, triangle

    assert fourtle.Triangle is triangle.Triangle and fourtle.analyze is analysis.analyze
    assert fourtle.partition is partition.get and fourtle.refine is mesh.refine
    assert fourtle.InvalidInputError is errors.InvalidInputError and fourtle.presets is presets.presets
    assert fourtle.api is api and fourtle.refine_local is api.refine_local
    assert [n for n in fourtle.__all__ if n in api.__all__] == list(api.__all__)  # the API's names, in order
    assert fourtle.__version__ == "0.1.0"
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        fourtle.nonsense  # noqa: B018
    from fourtle import Triangle, analyze  # noqa: F401  the documented import still works
