"""``fourtle analyze --mesh FILE`` (issue 10): the report, its tables, and one-line refusals."""

import csv
import io
import json
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "core"))
from mesh_samples import gmsh_square_with_hole, grid_mesh, write  # noqa: E402

from fourtle.cli import main  # noqa: E402


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def msh(tmp_path_factory):
    pytest.importorskip("gmsh")
    return gmsh_square_with_hole(tmp_path_factory.mktemp("cli") / "sq.msh", 0.2)


def test_text_report(capsys, msh):
    code, out, err = run(capsys, "analyze", "--mesh", msh, "--level", "4")
    assert code == 0 and not err
    assert "elements analysed" in out and "distinct shape" in out and "level 4" in out and "limit" in out
    assert "Smallest angles: triangles per bin" in out


def test_json_schema(capsys, msh):
    code, out, err = run(capsys, "analyze", "--mesh", msh, "--level", "1000", "--json")
    assert code == 0 and not err
    d = json.loads(out)
    for k in ["elements", "skipped", "distinct_shapes", "distinct_shapes_ever", "K_max", "level",
              "smallest_angle_deg", "histogram"]:
        assert k in d, k
    assert d["level"] == 1000 and set(d["smallest_angle_deg"]) == {"level_0", "level_m", "limit"}
    assert sum(d["histogram"]["level_m"]) == d["elements"] * 4**1000


def test_csv_tables(capsys, msh):
    code, out, _ = run(capsys, "analyze", "--mesh", msh, "--csv", "elements")
    rows = list(csv.DictReader(io.StringIO(out)))
    assert code == 0 and len(rows) > 20 and {"element", "K", "alpha_min_ever_deg", "degrades"} <= set(rows[0])
    code, out, _ = run(capsys, "analyze", "--mesh", msh, "--csv", "shapes")
    assert code == 0 and out.startswith("shape,a,b,c,elements,K")
    code, out, _ = run(capsys, "analyze", "--mesh", msh, "--csv", "histogram", "--level", "2")
    assert code == 0 and out.splitlines()[0] == "from_deg,to_deg,level_0,level_2,limit_fraction"


def _bad_meshes(tmp_path):
    pts, tri = grid_mesh(30, 30)
    p3 = np.column_stack([pts, np.zeros(len(pts))])
    out = {}
    t = tri.copy()
    t[1207] = [0, 1, 2]
    out["degenerate"] = (write(tmp_path / "deg.vtu", p3, [("triangle", t)]), "element 1 207 is degenerate: its vertices are collinear")
    z = p3.copy()
    z[17, 2] = 1.0
    out["bent"] = (write(tmp_path / "bent.vtu", z, [("triangle", tri)]), "not planar: point 17 has z = 1.0")
    out["quads"] = (write(tmp_path / "q.vtu", p3[:4], [("quad", [[0, 1, 2, 3]])]),
                    "holds no triangles (it holds 1 quad cell)")
    nan = p3.copy()
    nan[5, 0] = np.nan
    out["nan"] = (write(tmp_path / "nan.vtu", nan, [("triangle", tri)]), "point 5 has a coordinate that is not a finite")
    extra = np.vstack([p3, [[9.0, 9.0, 0.0]]])
    out["unused"] = (write(tmp_path / "unused.vtu", extra, [("triangle", tri)]), "point 961 is used by no element")
    dup = np.vstack([p3, p3[40:41]])
    t2 = tri.copy()
    t2[t2 == 40] = 961
    t2 = np.vstack([t2, [[40, 41, 72]]])
    out["duplicate"] = (write(tmp_path / "dup.vtu", dup, [("triangle", t2)]), "points 40 and 961 are duplicates")
    garbage = tmp_path / "garbage.msh"
    garbage.write_text("not a mesh\n")
    out["unreadable"] = (str(garbage), "meshio cannot read")
    out["missing"] = (str(tmp_path / "none.msh"), "There is no mesh file")
    return out


@pytest.mark.parametrize("kind", ["degenerate", "bent", "quads", "nan", "unused", "duplicate", "unreadable", "missing"])
def test_bad_meshes_exit_2_with_one_line(capsys, tmp_path, kind):
    path, message = _bad_meshes(tmp_path)[kind]
    code, out, err = run(capsys, "analyze", "--mesh", path)
    assert code == 2 and not out
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert message in err, err


def test_skip_degenerate(capsys, tmp_path):
    path, _ = _bad_meshes(tmp_path)["degenerate"]
    code, out, err = run(capsys, "analyze", "--mesh", path, "--skip-degenerate", "--json")
    d = json.loads(out)
    assert code == 0 and d["elements"] == 1799
    assert d["skipped"] == [{"element": 1207, "reason": "its vertices are collinear"}]


@pytest.mark.parametrize("argv, message", [
    (["--preset", "T1", "--csv", "histogram"], "--csv histogram is a table of a mesh"),
    (["--preset", "T1", "--skip-degenerate"], "--skip-degenerate is for a mesh"),
    (["--mesh", "MESH", "--csv", "bounds"], "a mesh has --csv elements, shapes or histogram"),
    (["--mesh", "MESH", "--level", "1001"], "--level must be at most 1,000"),
    (["--mesh", "MESH", "--preset", "T1"], "not allowed with argument"),
])
def test_option_misuse(capsys, msh, argv, message):
    code, out, err = run(capsys, "analyze", *[msh if a == "MESH" else a for a in argv])
    assert code == 2 and not out and len(err.strip().splitlines()) == 1
    assert message in err, err


def test_claims_over_the_elements(capsys):
    """--claims: every claim of SPEC §4 over the elements of a shipped sample; each element counted
    once per claim, and a failing element named really fails it (the single-triangle core)."""
    from fourtle import Triangle, analyze
    from fourtle.io.mesh_read import read_mesh
    from fourtle.io.samples import sample_path

    path = str(sample_path("slivers"))
    code, out, err = run(capsys, "analyze", "--mesh", path, "--claims", "--json")
    assert code == 0 and not err
    d = json.loads(out)
    mesh = read_mesh(path)
    for key, c in d["claims"].items():
        assert c["holds"] + c["fails"] + c["hypothesis_not_met"] == d["elements"], key
        for e in c["failing_elements"][:2]:
            b = analyze(Triangle.from_vertices(mesh.points[mesh.triangles[e]]), 0).bounds[key]
            assert b.hypothesis_met and not b.holds, (key, e)
    assert any(c["fails"] for c in d["claims"].values())
    code, out, err = run(capsys, "analyze", "--mesh", path, "--claims")
    assert code == 0 and "Claims of the paper over the 360 elements" in out
    code, out, err = run(capsys, "analyze", "--preset", "T1", "--claims")
    assert code == 2 and "--claims is for a mesh" in err
