"""The atomic writer: binary content, recognisable temporary names, and no temporary file that
outlives a killed save once the folder is written to (or a session opened) again."""

import os
import subprocess
import sys
import time

import pytest

from fourtle import preset
from fourtle.io import atomic
from fourtle.io.session import Session, load_session, save_session


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_binary_content_and_a_writer_function(tmp_path):
    png = bytes(range(256)) * 10
    atomic.atomic_write_bytes(tmp_path / "a.png", png)
    assert (tmp_path / "a.png").read_bytes() == png
    atomic.atomic_write_bytes(tmp_path / "a.png", lambda f: f.write(b"\x89PNG new"))
    assert (tmp_path / "a.png").read_bytes() == b"\x89PNG new"
    with atomic.atomic_path(tmp_path / "b.svg") as tmp:
        assert tmp.name.startswith(".b.svg.fourtle-tmp-") and tmp.suffix == ".svg"
        tmp.write_text("<svg/>")
    assert (tmp_path / "b.svg").read_text() == "<svg/>"
    assert sorted(os.listdir(tmp_path)) == ["a.png", "b.svg"]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    atomic.atomic_write_bytes(tmp_path / "a.bin", b"old")

    def fail(f):
        f.write(b"half")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError):
        atomic.atomic_write_bytes(tmp_path / "a.bin", fail)
    assert (tmp_path / "a.bin").read_bytes() == b"old" and os.listdir(tmp_path) == ["a.bin"]


def test_stale_temporary_files_are_removed_and_nothing_else(tmp_path):
    dead = _dead_pid()
    stale_dead = tmp_path / atomic.temp_name("s.json", ".json", pid=dead)
    stale_old = tmp_path / atomic.temp_name("m.vtu", ".vtu", pid=os.getppid())  # alive, but untouched for long
    obj_src = tmp_path / (atomic.temp_name("m.obj", ".obj", pid=dead) + ".src")  # write_mesh's side file
    young_alive = tmp_path / atomic.temp_name("x.png", ".png", pid=os.getppid())
    foreign = [tmp_path / ".s.json.abc12345.json", tmp_path / "notes.fourtle-tmp-1-ab.txt",
               tmp_path / ".keep.fourtle-tmp-x-zz"]
    for f in [stale_dead, stale_old, obj_src, young_alive, *foreign]:
        f.write_bytes(b"partial")
    old = time.time() - atomic.STALE_SECONDS - 10
    os.utime(stale_old, (old, old))
    (tmp_path / "a-folder.fourtle-tmp-1-abcdef12").mkdir()

    removed = atomic.remove_stale_temp_files(tmp_path)
    assert sorted(removed) == sorted(f.name for f in (stale_dead, stale_old, obj_src))
    assert young_alive.exists() and all(f.exists() for f in foreign)
    assert (tmp_path / "a-folder.fourtle-tmp-1-abcdef12").is_dir()


def test_the_next_save_or_open_removes_stale_files(tmp_path):
    path = tmp_path / "s.json"
    save_session(path, Session(preset("T1"), 3))
    good = path.read_bytes()
    leftover = tmp_path / atomic.temp_name("s.json", ".json", pid=_dead_pid())
    leftover.write_bytes(good[:40])
    load_session(path)
    assert not leftover.exists()
    leftover.write_bytes(good[:40])
    other = tmp_path / atomic.temp_name("other.vtu", ".vtu", pid=_dead_pid())
    other.write_bytes(b"x")
    save_session(tmp_path / "t.json", Session(preset("T2"), 3))
    assert not leftover.exists() and not other.exists()
    assert path.read_bytes() == good and sorted(os.listdir(tmp_path)) == ["s.json", "t.json"]


SLOW_SAVE = r"""
import sys, time
from fourtle.io.atomic import atomic_write_bytes

def writer(f):
    f.write(b"x" * 100000)
    f.flush()
    print("writing", flush=True)
    time.sleep(60)

atomic_write_bytes(sys.argv[1], writer)
"""


def test_kill_9_during_a_save_keeps_the_target_and_the_next_save_cleans_up(tmp_path):
    path = tmp_path / "s.json"
    save_session(path, Session(preset("T1"), 3))
    good = path.read_bytes()
    with subprocess.Popen([sys.executable, "-c", SLOW_SAVE, str(path)], stdout=subprocess.PIPE, text=True) as p:
        try:
            assert p.stdout.readline().strip() == "writing"
        finally:
            p.kill()  # SIGKILL: no cleanup handler runs
            p.wait(10)
    left = [n for n in os.listdir(tmp_path) if n != "s.json"]
    assert len(left) == 1 and left[0].startswith(".s.json.fourtle-tmp-") and str(p.pid) in left[0]
    assert path.read_bytes() == good  # the target is intact
    assert load_session(path).level == 3  # opening already cleans up
    assert os.listdir(tmp_path) == ["s.json"]


def test_writable_problem(tmp_path):
    assert atomic.writable_problem(tmp_path / "x.png") is None
    assert "does not exist" in atomic.writable_problem(tmp_path / "no" / "x.png")
    assert atomic.writable_problem(tmp_path) == "it is a directory"
    (tmp_path / "f").write_text("")
    assert "is not a folder" in atomic.writable_problem(tmp_path / "f" / "x.png")
