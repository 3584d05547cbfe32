"""The window gives a large mesh's memory back when its work is done (FOURTLE_HEAP_TRIM=1 unless
the user said otherwise): the commands and the library keep it for the next large mesh."""

import pytest

from fourtle.core import mesh_fast
from fourtle.gui import launch


class _Stop(Exception):
    pass


def _start_until_the_application(monkeypatch):
    def stop(argv):
        raise _Stop

    monkeypatch.setattr(launch, "application", stop)
    with pytest.raises(_Stop):
        launch.run_app([])


def test_the_window_trims_the_heap_after_a_large_mesh(monkeypatch):
    monkeypatch.setenv("FOURTLE_HEAP_TRIM", "x")  # (so that the test leaves the variable as it found it)
    monkeypatch.delenv("FOURTLE_HEAP_TRIM")
    _start_until_the_application(monkeypatch)
    import os

    assert os.environ["FOURTLE_HEAP_TRIM"] == "1"
    # and kept_heap then gives the memory back: malloc_trim after a large mesh's work
    calls = []
    monkeypatch.setattr(mesh_fast, "_MALLOPT", [(lambda k, v: calls.append((k, v)), lambda pad: calls.append(("trim", pad)))])
    with mesh_fast.kept_heap(mesh_fast.HEAP_KEPT_ELEMENTS):
        pass
    assert calls[-1] == ("trim", 0)


def test_the_users_own_setting_is_kept(monkeypatch):
    monkeypatch.setenv("FOURTLE_HEAP_TRIM", "0")
    _start_until_the_application(monkeypatch)
    import os

    assert os.environ["FOURTLE_HEAP_TRIM"] == "0"
