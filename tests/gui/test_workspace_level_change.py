"""A level change in the Mesh workspace keeps the window live (issue 20, item 6): the level job
bins the colours and makes the picture's colour table in the worker (the GUI thread only
assigns them), and its progress bar lies over the mesh plot, so showing and hiding it resizes
no plot (a row of the layout re-fitted and repainted every plot of the workspace twice).

What is drawn stays what the GUI thread's own colouring draws: the same bins, range and pixels.
Small meshes (the picture threshold lowered to 500 faces); the 1 M-element mesh is
benchmarks/bench_gui.py --mesh-rows."""

from __future__ import annotations

import threading

import numpy as np
import pytest
from PySide6 import QtGui

from fourtle.gui import style
from fourtle.gui.views import mesh_workspace as W
from fourtle.gui.worker import wait_for
from test_large_mesh import _open, _pixel, square_mesh, write_mesh


@pytest.fixture
def large(monkeypatch, tmp_path):
    """A ~2 000-element mesh file, drawn as a picture (the threshold lowered to 500 faces)."""
    monkeypatch.setattr(W, "IMAGE_FACES", 500)
    pts, tri = square_mesh(8e-4)
    return write_mesh(tmp_path / "square2k.msh", pts, tri)


def _gui_reference(ws):
    """What the GUI thread's own colouring draws now: bins, range, colour table."""
    lut, bins, rng = ws.faces._lut.copy(), np.asarray(ws.face_bins).copy(), ws.value_range
    ws._recolour()  # no precomputed colours: the reference path
    return (lut, bins, rng), (ws.faces._lut, np.asarray(ws.face_bins), ws.value_range)


def test_level_job_bins_the_colours_in_the_worker_and_draws_what_the_gui_thread_would(
        qtbot, window, large, monkeypatch):
    ws = _open(window, large)
    seen = []
    real = style.value_bins

    def spy(*a, **k):
        seen.append(threading.current_thread() is threading.main_thread())
        return real(*a, **k)

    monkeypatch.setattr(style, "value_bins", spy)
    ws.set_level(30)  # statistics only (4^30 faces an element): the level-0 elements coloured
    assert wait_for(lambda: not ws.busy and ws.shown_level == 30, 20000)
    assert ws.refined is None and ws.faces.image_mode
    assert seen and not any(seen), "the colours were binned in the GUI thread"
    (lut, bins, rng), (lut2, bins2, rng2) = _gui_reference(ws)
    assert rng == rng2 and np.array_equal(bins, bins2) and np.array_equal(lut, lut2)
    assert "level 30 is not drawn face by face" in ws.caption.text()
    assert W.bar_label(ws.mode, ws.level) == ws.colorbar.axis.labelText
    # the picture's pixels are the faces' colours at this level
    base = ws.faces.base
    img = ws.faces._image(base)
    j, i = np.argwhere(~base.edge)[len(base.fid) * 5]
    want = QtGui.QColor(ws.face_colours[int(ws.face_bins[int(base.fid[j, i])])]).getRgb()[:3]
    assert _pixel(img, int(i), int(j)) == want


def test_level_job_colours_equal_the_gui_threads_in_every_value_mode(qtbot, window, large):
    ws = _open(window, large)
    for mode in ("alpha_limit_deg", "K", "improvement", "alpha_now_deg"):
        ws.set_mode(mode)
        for m in (2, 0):
            ws.set_level(m)
            assert wait_for(lambda m=m: not ws.busy and ws.shown_level == m, 20000)
            (lut, bins, rng), (lut2, bins2, rng2) = _gui_reference(ws)
            assert rng == rng2 and np.array_equal(bins, bins2) and np.array_equal(lut, lut2), (mode, m)


def test_value_colours_is_the_bins_and_table_of_the_reference():
    v = np.array([3.0, 1.0, 2.0, 2.0, 7.0])
    rgba = W.viridis_rgba()
    (lo, hi), bins, lut = W.value_colours(v, "alpha_now_deg", rgba)
    assert (lo, hi) == (1.0, 7.0) and np.array_equal(bins, style.value_bins(v, 1.0, 7.0))
    assert lut is None  # 5 faces: drawn as paths, no picture
    big = np.linspace(0, 1, W.IMAGE_FACES + 1)
    (_, _), bins, lut = W.value_colours(big, "K", rgba)
    assert np.array_equal(bins, style.value_bins(big, 0.0, 1.0, integer=True))
    assert lut.shape == (len(big) + 1, 4) and np.array_equal(lut[:-1], rgba[bins]) and not lut[-1].any()
    assert np.array_equal(rgba[:, :3], [c.getRgb()[:3] for c in style.viridis_bins()])


def test_progress_bar_over_the_plot_resizes_nothing(qtbot, window, large, monkeypatch):
    ws = _open(window, large)
    qtbot.wait(5)
    sizes = [(ws.plot.size(), ws.hist_plot.size(), ws.series_plot.size())]
    resized = []
    ws.vb.sigResized.connect(lambda *_: resized.append(1))
    go = threading.Event()  # the job's refinement waits for it: the bar is looked at while the job runs,
    real = W._refine  # however fast the machine refines

    def held(*args):
        held.calls += 1
        go.wait(20)
        return real(*args)

    held.calls = 0

    monkeypatch.setattr(W, "_refine", held)
    ws.set_level(3)
    try:
        qtbot.wait(1)  # the layout settles with the bar shown
        assert ws.busy and ws.progress_row.isVisibleTo(ws)
        sizes.append((ws.plot.size(), ws.hist_plot.size(), ws.series_plot.size()))
        g = ws.progress_row.geometry()
        assert ws.progress_row.parent() is ws.plot and g.top() >= 0 and g.width() > ws.plot.width() // 2
        assert ws.cancel_button.isVisibleTo(ws)
    finally:
        go.set()  # (the job goes on whatever was found)
    assert wait_for(lambda: not ws.busy and ws.shown_level == 3, 20000) and held.calls == 1
    qtbot.wait(1)
    sizes.append((ws.plot.size(), ws.hist_plot.size(), ws.series_plot.size()))
    assert not ws.progress_row.isVisibleTo(ws)
    assert sizes[0] == sizes[1] == sizes[2] and not resized
    # it follows the plot's width
    window.resize(window.width() - 120, window.height())
    qtbot.wait(5)
    ws.set_level(0)
    qtbot.wait(1)
    assert ws.progress_row.geometry().width() == ws.plot.width() - 4
    assert wait_for(lambda: not ws.busy and ws.shown_level == 0, 20000)


def test_first_level_change_resizes_nothing(qtbot, window, large, monkeypatch):
    """The caption takes level 1's lines at open: its first change (a line longer at a million
    elements) laid out and repainted every plot of the workspace."""
    monkeypatch.setattr(W, "FACE_BUDGET", 1000)  # level 1 not drawn face by face, as at 1 M elements
    ws = _open(window, large)
    qtbot.wait(5)
    level0 = ws.caption.text()
    h0 = ws.caption.height()
    sizes = (ws.plot.size(), ws.hist_plot.size(), ws.series_plot.size())
    resized = []
    ws.vb.sigResized.connect(lambda *_: resized.append(1))
    ws.set_level(1)
    assert wait_for(lambda: not ws.busy and ws.shown_level == 1, 20000)
    qtbot.wait(1)
    assert "level 1 is not drawn face by face" in ws.caption.text()
    assert ws.caption.height() == h0 >= ws.caption.needed_height()
    assert (ws.plot.size(), ws.hist_plot.size(), ws.series_plot.size()) == sizes and not resized
    # the level-0 text alone needs fewer lines: the height was taken for level 1's
    ws.set_level(0)
    assert wait_for(lambda: not ws.busy and ws.shown_level == 0, 20000)
    assert ws.caption.text() == level0 and ws.caption.needed_height() < h0
    assert ws.caption.height() == h0 and not resized


def test_open_job_makes_level_0_stats_and_colours_in_the_worker(qtbot, window, large, monkeypatch):
    from fourtle.core import mesh_analysis as MA

    seen = []
    for name in ("stats_at", "smallest_at_level"):
        real = getattr(MA.MeshReport, name)

        def spy(self, *a, _real=real, _name=name, **k):
            seen.append((_name, threading.current_thread() is threading.main_thread()))
            return _real(self, *a, **k)

        monkeypatch.setattr(MA.MeshReport, name, spy)
    ws = _open(window, large)
    assert ws.faces.image_mode  # handed over once
    assert {n for n, _ in seen} == {"stats_at", "smallest_at_level"}
    assert not any(gui for _, gui in seen), seen
    stats = ws.stats.as_dict() if hasattr(ws.stats, "as_dict") else ws.stats
    (lut, bins, rng), (lut2, bins2, rng2) = _gui_reference(ws)
    assert rng == rng2 and np.array_equal(bins, bins2) and np.array_equal(lut, lut2)
    ref = ws.report.stats_at(0)
    assert (ref.as_dict() if hasattr(ref, "as_dict") else ref) == stats


def test_fit_finds_the_bounds_once_a_mesh(qtbot, window, large, monkeypatch):
    ws = _open(window, large)
    calls = []
    real = W._lo_hi
    monkeypatch.setattr(W, "_lo_hi", lambda p: calls.append(p) or real(p))
    ws._fit()
    ws._fit()
    assert len(calls) <= 1
    (x0, x1), (y0, y1) = ws.vb.viewRange()
    lo, hi = real(ws.mesh.points)
    assert x0 <= lo[0] and x1 >= hi[0] and y0 <= lo[1] and y1 >= hi[1]
