import json

import meshio
import numpy as np

from fourtle import Triangle, preset, refine
from fourtle.cli import main


def test_mesh_preset_vtu(tmp_path, capsys):
    out = tmp_path / "t4.vtu"
    assert main(["mesh", "--preset", "T4", "--level", "4", "-o", str(out)]) == 0
    m = meshio.read(out)
    ref = refine(preset("T4"), 4)
    np.testing.assert_array_equal(m.cells[0].data, ref.faces)
    np.testing.assert_array_equal(m.cell_data["class"][0], ref.labels)
    assert "256 triangles" in capsys.readouterr().err


def test_mesh_vertices_and_default_level(tmp_path):
    out = tmp_path / "v.msh"
    assert main(["mesh", "--vertices", "0", "0", "1", "0", "0.2", "0.1", "-o", str(out)]) == 0
    m = meshio.read(out)
    ref = refine(Triangle.from_vertices([(0, 0), (1, 0), (0.2, 0.1)]), 6)  # the README's default
    assert sum(len(c.data) for c in m.cells) == 4**6
    np.testing.assert_array_equal(np.sort(m.points[:, :2], axis=0), np.sort(ref.points, axis=0))


def test_mesh_from_session(tmp_path):
    from fourtle.io.session import Session, save_session

    s = tmp_path / "s.json"
    save_session(s, Session(preset("30-60-90"), level=2))
    out = tmp_path / "s.obj"
    assert main(["mesh", "--session", str(s), "--level", "3", "-o", str(out)]) == 0
    assert sum(1 for line in out.read_text().splitlines() if line.startswith("f ")) == 64


def test_mesh_bad_extension_exit_2(tmp_path, capsys):
    assert main(["mesh", "--preset", "T1", "-o", str(tmp_path / "x.stl")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("fourtle: error: Cannot tell the mesh format") and ".vtu" in err
    assert not (tmp_path / "x.stl").exists()


def test_mesh_bad_session_and_level(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"format": "fourtle-session", "version": 9}))
    assert main(["mesh", "--session", str(bad), "-o", str(tmp_path / "x.vtu")]) == 2
    assert "schema version 9" in capsys.readouterr().err
    assert main(["mesh", "--preset", "T1", "--level", "-1", "-o", str(tmp_path / "x.vtu")]) == 2
    assert "--level must be between 0 and 13, got -1." in capsys.readouterr().err
    assert main(["mesh", "--preset", "T1", "--level", "40", "-o", str(tmp_path / "x.vtu")]) == 2
    assert "--level must be at most 13, got 40." in capsys.readouterr().err
    assert not (tmp_path / "x.vtu").exists()


def test_mesh_unwritable_output_fails_before_any_work(tmp_path, capsys, monkeypatch):
    import fourtle.core.mesh as core_mesh

    def never(*a, **k):  # the refinement must not even start
        raise AssertionError("refine called")

    monkeypatch.setattr(core_mesh, "refine", never)
    (tmp_path / "dir.vtu").mkdir()
    for out, msg in [(tmp_path / "no" / "such" / "x.vtu", "does not exist"),
                     (tmp_path / "dir.vtu", "it is a directory")]:
        assert main(["mesh", "--preset", "T1", "--level", "13", "-o", str(out)]) == 2
        cap = capsys.readouterr()
        assert cap.out == "" and msg in cap.err and len(cap.err.splitlines()) == 1, cap.err


def test_mesh_reports_on_stderr_only(tmp_path, capsys):
    assert main(["mesh", "--preset", "right-isosceles", "--level", "0", "-o", str(tmp_path / "a.obj")]) == 0
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err.startswith("wrote ") and "1 triangle," in cap.err and "3 points" in cap.err
