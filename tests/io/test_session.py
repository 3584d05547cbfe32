import json
import math
import os

import pytest

import fourtle
from fourtle import FourtleError, Triangle, analyze, preset
from fourtle.io import atomic, session as S
from fourtle.io.session import Session, SessionError, load_session, save_session

VERTS = [(0.1, 0.2), (1.0000000000000002, -3.3333333333333335e-07), (0.30000000000000004, 0.05)]


def good_doc(**changes):
    doc = {"format": "fourtle-session", "version": 1, "vertices": [list(v) for v in VERTS],
           "level": 7, "view_options": {"mesh": {"edges": True}}, "window_state": None,
           "selected_class": 1}
    doc.update(changes)
    return doc


def test_round_trip_restores_exact_vertices_level_and_options(tmp_path):
    s = Session(Triangle.from_vertices(VERTS), level=9, view_options={"strip": {"runs": 3}, "zoom": 1.5},
                window_state=S.encode_window_state(b"\x00\xffQt state"), selected_class=4)
    path = tmp_path / "a.fourtle"
    save_session(path, s)
    back = load_session(path)
    assert back.triangle.vertices == tuple(VERTS)  # bit for bit
    assert back.level == 9 and back.selected_class == 4
    assert back.view_options == {"strip": {"runs": 3}, "zoom": 1.5}
    assert S.decode_window_state(back.window_state) == b"\x00\xffQt state"
    assert back == s


@pytest.mark.parametrize("name", list(fourtle.presets()))
def test_presets_keep_their_exact_shape(tmp_path, name):
    t = preset(name)
    save_session(tmp_path / "p.json", Session(t, 3))
    back = load_session(tmp_path / "p.json").triangle
    assert back.edge_squares == t.edge_squares and back.name == name
    assert analyze(back, 1).K == analyze(t, 1).K  # 30-60-90 stays exactly right (K = 1)


def test_common_session_option_uses_it(tmp_path):
    from fourtle.cli import main

    save_session(tmp_path / "s.json", Session(preset("T4"), 2))
    assert main(["analyze", "--session", str(tmp_path / "s.json"), "--json"]) == 0


BAD = {
    "corrupt": (b"{this is not json", "not valid JSON"),
    "truncated": (json.dumps(good_doc()).encode()[:-25], "cut short"),
    "empty": (b"", "empty"),
    "binary": (b"\xff\xfe\x00garbage", "not a text"),
    "not an object": (b"[1, 2, 3]", "expected a JSON object"),
    "other program": (json.dumps({"vertices": [], "level": 1}).encode(), "not a fourtle session"),
    "newer version": (json.dumps(good_doc(version=2)).encode(), "schema version 2 (written by a newer fourtle)"),
    "version missing": (json.dumps({k: v for k, v in good_doc().items() if k != "version"}).encode(),
                        "\"version\" is missing"),
    "version text": (json.dumps(good_doc(version="1")).encode(), "must be a whole number"),
    "vertices missing": (json.dumps({k: v for k, v in good_doc().items() if k != "vertices"}).encode(),
                         "\"vertices\" is missing"),
    "two vertices": (json.dumps(good_doc(vertices=[[0, 0], [1, 0]])).encode(), "three [x, y] pairs"),
    "text coordinate": (json.dumps(good_doc(vertices=[[0, 0], [1, "0"], [0, 1]])).encode(),
                        "vertex 2 has a coordinate that is the text '0'"),
    "bool coordinate": (json.dumps(good_doc(vertices=[[0, 0], [1, 0], [True, 1]])).encode(), "not a number"),
    "degenerate": (json.dumps(good_doc(vertices=[[0, 0], [1, 1], [2, 2]])).encode(), "degenerate"),
    "coincident": (json.dumps(good_doc(vertices=[[0, 0], [0, 0], [1, 2]])).encode(), "degenerate"),
    "NaN": (json.dumps(good_doc()).replace("0.05", "NaN").encode(), "NaN, which is not a finite number"),
    "Infinity": (json.dumps(good_doc()).replace("0.05", "-Infinity").encode(), "not a finite number"),
    "overflow": (json.dumps(good_doc()).replace("0.05", "1e999").encode(), "not a finite number"),
    "negative level": (json.dumps(good_doc(level=-1)).encode(), "\"level\" must be between 0 and 10,000, got -1"),
    "float level": (json.dumps(good_doc(level=2.5)).encode(), "\"level\" must be a whole number"),
    "huge level": (json.dumps(good_doc(level=10**9)).encode(), "\"level\" must be at most 10,000"),
    "options list": (json.dumps(good_doc(view_options=[1])).encode(), "\"view_options\" must be a JSON object"),
    "options inf": (json.dumps(good_doc()).replace('"edges": true', '"edges": 1e400').encode(), "not finite"),
    "window state": (json.dumps(good_doc(window_state="not base64!")).encode(), "not valid base64"),
    "window state number": (json.dumps(good_doc(window_state=5)).encode(), "base64 string or null"),
    "selected class": (json.dumps(good_doc(selected_class=-2)).encode(), "\"selected_class\" must be"),
    "stale edges": (json.dumps(good_doc(edge_squares=[1, 1, 1])).encode(), "does not match the vertices"),
    "bad edges": (json.dumps(good_doc(edge_squares=[1, 2, 9])).encode(), "\"edge_squares\" is unusable"),
}


@pytest.mark.parametrize("kind", list(BAD))
def test_bad_file_is_refused_with_its_message_and_left_alone(tmp_path, kind):
    data, message = BAD[kind]
    path = tmp_path / "bad.json"
    path.write_bytes(data)
    before = (path.stat().st_mtime_ns, path.stat().st_size)
    with pytest.raises(SessionError) as info:
        load_session(path)
    text = str(info.value)
    assert message in text
    assert str(path) in text  # names the file
    assert isinstance(info.value, FourtleError)
    assert path.read_bytes() == data and (path.stat().st_mtime_ns, path.stat().st_size) == before
    assert os.listdir(tmp_path) == ["bad.json"]


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(SessionError, match="no such file"):
        load_session(tmp_path / "nope.json")
    with pytest.raises(SessionError, match="directory"):
        load_session(tmp_path)


def test_failed_load_leaves_the_current_session_untouched(tmp_path):
    current = load_session(_save(tmp_path / "good.json", Session(preset("T1"), 6)))
    (tmp_path / "bad.json").write_text('{"format": "fourtle-session", "version": 1, "vertices": [[0,0],[1,1],[2,2]], "level": 3}')
    state = current
    try:
        state = load_session(tmp_path / "bad.json")
    except SessionError:
        pass
    assert state is current and state.level == 6 and state.triangle.name == "T1"


def _save(path, s):
    save_session(path, s)
    return path


def test_saving_is_atomic_when_writing_fails(tmp_path, monkeypatch):
    path = tmp_path / "s.json"
    save_session(path, Session(preset("T1"), 6))
    old = path.read_bytes()

    real_fsync = os.fsync

    def failing_fsync(fd):  # the disk fills up after the temporary file was written
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "fsync", failing_fsync)
    with pytest.raises(SessionError, match=r"Could not save the session to .*s\.json: No space left"):
        save_session(path, Session(preset("T2"), 8))
    monkeypatch.setattr(atomic.os, "fsync", real_fsync)
    assert path.read_bytes() == old
    assert os.listdir(tmp_path) == ["s.json"]  # no temporary file left behind
    assert load_session(path).triangle.name == "T1"


def test_saving_is_atomic_on_interrupt_during_write(tmp_path, monkeypatch):
    path = tmp_path / "s.json"
    save_session(path, Session(preset("T1"), 6))
    old = path.read_bytes()
    real_open = open

    class Half:
        def __init__(self, f):
            self.f = f

        def write(self, data):
            self.f.write(data[: len(data) // 2])
            raise KeyboardInterrupt  # the program is killed half-way through the write

        def __getattr__(self, name):
            return getattr(self.f, name)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.f.close()

    def half_open(file, mode="r", *a, **k):
        f = real_open(file, mode, *a, **k)
        return Half(f) if "w" in mode else f

    monkeypatch.setattr("builtins.open", half_open)
    with pytest.raises(KeyboardInterrupt):
        save_session(path, Session(preset("T2"), 8))
    monkeypatch.undo()
    assert path.read_bytes() == old
    assert os.listdir(tmp_path) == ["s.json"]


def test_invalid_session_is_not_written(tmp_path):
    path = tmp_path / "s.json"
    with pytest.raises(SessionError, match="\"level\" must be between 0 and 10,000, got -3"):
        save_session(path, Session(preset("T1"), -3))
    with pytest.raises(SessionError, match="view_options"):
        Session(preset("T1"), 2, {"zoom": math.inf})
    with pytest.raises(SessionError, match="JSON cannot store"):
        Session(preset("T1"), 2, {"f": object()})
    assert not path.exists()


def test_saved_file_permissions_follow_umask(tmp_path):
    path = tmp_path / "s.json"
    save_session(path, Session(preset("T1"), 1))
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_io_never_imports_qt():
    import subprocess
    import sys

    code = ("import sys, fourtle.io.session, fourtle.io.tables, fourtle.io.meshes, fourtle.commands.mesh;"
            "print([m for m in sys.modules if m.startswith(('PySide6', 'pyqtgraph'))])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
