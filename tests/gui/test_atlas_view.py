"""The atlas view and the audit panel: worker, progress, cancel, clicks, overlay, exports."""

from __future__ import annotations

import csv
import threading
import xml.dom.minidom

import numpy as np
import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle import preset
from fourtle.core import exact
from fourtle.core.atlas import STATUS_FAILS, ComputationCancelled
from fourtle.gui.views import atlas_view as av
from fourtle.gui.views.atlas_view import AtlasView
from fourtle.gui.worker import BackgroundJob
from fourtle.gui.views.audit_panel import AuditPanel
from fourtle.gui.document import Document
from fourtle.gui.export import ExportError
from fourtle.io.atlas_data import csv_header, load_atlas_npz

L = QtCore.Qt.MouseButton.LeftButton
RES = 128


@pytest.fixture
def doc():
    return Document(preset("T4"), level=3, throttle_ms=0)


@pytest.fixture
def view(qtbot, doc):
    v = AtlasView(doc, autostart=False)
    qtbot.addWidget(v)
    v.resize(760, 700)
    v.show()
    qtbot.waitExposed(v)
    yield v
    v.shutdown()


@pytest.fixture
def ready(qtbot, view):
    with qtbot.waitSignal(view.atlasReady, timeout=10_000):
        view.start(RES)
    return view


@pytest.fixture
def compute_calls(monkeypatch):
    """Record, for each atlas computation, the thread it ran in and how it ended."""
    calls = []
    real = av.compute_atlas

    def spy(*args, **kwargs):
        rec = {"thread": threading.get_ident(), "end": None}
        calls.append(rec)
        try:
            out = real(*args, **kwargs)
        except ComputationCancelled:
            rec["end"] = "cancelled"
            raise
        rec["end"] = "done"
        return out

    monkeypatch.setattr(av, "compute_atlas", spy)
    return calls


def viewport_pos(view, x, y) -> QtCore.QPoint:
    scene = view.vb.mapViewToScene(QtCore.QPointF(x, y))
    return view.plot.mapFromScene(scene)


def mouse(widget, kind, pos, button=L, buttons=L):
    p = QtCore.QPointF(pos)
    ev = QtGui.QMouseEvent(kind, p, p, QtCore.QPointF(widget.mapToGlobal(pos)), button, buttons,
                           QtCore.Qt.KeyboardModifier.NoModifier)
    QtWidgets.QApplication.sendEvent(widget, ev)


def click(qtbot, view, x, y):
    vp = view.plot.viewport()
    pos = viewport_pos(view, x, y)
    mouse(vp, QtCore.QEvent.Type.MouseButtonPress, pos)
    mouse(vp, QtCore.QEvent.Type.MouseButtonRelease, pos, buttons=QtCore.Qt.MouseButton.NoButton)
    qtbot.wait(1)


def red_pixels(rgba) -> int:
    return int(np.count_nonzero(np.all(rgba == av.FAIL_COLOR, axis=-1)))


# ---------------------------------------------------------------------------- computing
def test_atlas_computes_in_a_worker_and_is_shown(qtbot, view, compute_calls):
    progress = []
    view.progressChanged.connect(progress.append)
    assert view.atlas is None and view.message.isVisible()
    with qtbot.waitSignal(view.atlasReady, timeout=10_000) as blocker:
        view.start(RES)
        assert view.computing and view.progress.isVisible() and view.cancel_button.isVisible()
    atlas = blocker.args[0]
    assert view.atlas is atlas and not view.computing
    assert atlas.shape == (RES, RES)
    assert compute_calls[0]["thread"] != threading.get_ident(), "the atlas was computed in the GUI thread"
    # progress: several steps, increasing, ending at 1
    assert len(progress) >= 4 and progress == sorted(progress) and progress[-1] == pytest.approx(1.0)
    img = view.image.image
    assert img.shape == (RES, RES, 4)
    painted = img[..., 3] > 0
    assert np.array_equal(painted, atlas.mask), "exactly the region is painted"
    assert len(np.unique(img[painted].reshape(-1, 4), axis=0)) > 20, "K varies over the region"
    assert not view.message.isVisible() and not view.progress.isVisible()
    assert f"{RES} × {RES}" in view.readout.text()
    # K on a log scale by default, labelled on the colour bar
    assert view.colour_key == ("field", "K") and view.log_box.isChecked() and view.colorbar.isVisible()
    assert "log" in view.colorbar.getAxis("left").labelText


def test_cancel_stops_the_worker_and_keeps_the_view_usable(qtbot, view, compute_calls):
    ticks = []
    timer = QtCore.QTimer()
    timer.timeout.connect(lambda: ticks.append(1))
    timer.start(1)
    with qtbot.waitSignal(view.progressChanged, timeout=10_000):
        view.start(1024, chunk_rows=2)
    assert view.computing
    qtbot.mouseClick(view.cancel_button, L)
    assert not view.computing and view.atlas is None
    qtbot.waitUntil(lambda: not BackgroundJob._alive, timeout=10_000)
    timer.stop()
    assert compute_calls[-1]["end"] == "cancelled", "the worker ran to the end despite the cancel"
    assert ticks, "the event loop did not run while the atlas was computing"
    assert view.atlas is None and "Cancelled" in view.readout.text()
    assert view.compute_button.isVisible() and view.compute_button.isEnabled()
    # and it computes again afterwards
    with qtbot.waitSignal(view.atlasReady, timeout=10_000):
        qtbot.mouseClick(view.compute_button, L)
    assert view.atlas.shape == (1024, 1024)


def test_changing_the_resolution_recomputes(qtbot, ready):
    box = ready.resolution_box
    with qtbot.waitSignal(ready.atlasReady, timeout=10_000):
        box.setCurrentIndex(box.findData(256))
        box.activated.emit(box.currentIndex())
    assert ready.atlas.shape == (256, 256) and ready.image.image.shape == (256, 256, 4)


def test_wait_until_ready_starts_and_waits(view):
    assert view.wait_until_ready(10_000)
    assert view.atlas is not None and view.atlas.shape == (256, 256)  # the default resolution


# ---------------------------------------------------------------------------- mouse
def test_click_loads_that_shape_exactly_as_one_undo_step(qtbot, ready, doc):
    atlas = ready.atlas
    before = doc.triangle
    i, j = atlas.pixel_at(0.3, 0.3)
    assert atlas.mask[j, i]
    click(qtbot, ready, float(atlas.x[i]), float(atlas.y[j]))
    assert doc.triangle == atlas.triangle(i, j)
    assert doc.triangle.squared_edges == atlas.squared_edges(i, j)
    assert doc.undo_stack.count() == 1 and doc.undo_stack.text(0) == "Atlas shape"
    np.testing.assert_allclose(doc.analysis.apexes[0], (atlas.x[i], atlas.y[j]), atol=1e-12)
    doc.undo_stack.undo()
    assert doc.triangle == before


def test_click_outside_the_region_changes_nothing(qtbot, ready, doc):
    before = doc.triangle
    click(qtbot, ready, 0.08, 0.8)  # left of |z - 1| = 1
    assert doc.triangle == before and doc.undo_stack.count() == 0


def test_click_before_the_atlas_exists_uses_the_apex(qtbot, view, doc):
    click(qtbot, view, 0.25, 0.4)
    assert doc.undo_stack.count() == 1
    np.testing.assert_allclose(doc.analysis.apexes[0], (0.25, 0.4), atol=0.01)


def test_hover_tells_the_shape_and_its_K(qtbot, ready):
    atlas = ready.atlas
    i, j = atlas.pixel_at(0.2, 0.1)
    pos = viewport_pos(ready, float(atlas.x[i]), float(atlas.y[j]))
    mouse(ready.plot.viewport(), QtCore.QEvent.Type.MouseMove, pos, QtCore.Qt.MouseButton.NoButton,
          QtCore.Qt.MouseButton.NoButton)
    text = ready.readout.text()
    assert f"K = {int(atlas.fields['K'][j, i])}" in text
    assert f"{atlas.x[i]:.4f} + {atlas.y[j]:.4f}i" in text
    ready.set_colour("alpha0_deg")
    assert "α₀ = " in ready.describe(float(atlas.x[i]), float(atlas.y[j]))
    assert "outside" in ready.describe(0.05, 0.8)


# ---------------------------------------------------------------------------- overlay
def test_overlay_follows_the_document_live_without_recomputing(qtbot, ready, doc):
    atlas = ready.atlas
    img = ready.image.image.copy()
    doc.set_triangle(preset("T1"))
    xs, ys = ready.path.getData()
    assert len(xs) == doc.analysis.K == 15
    np.testing.assert_allclose(np.column_stack([xs, ys]), doc.analysis.apexes)
    ax, ay = ready.apex.getData()
    np.testing.assert_allclose((ax[0], ay[0]), doc.analysis.apexes[0])
    # a live drag moves the overlay on every step; the atlas stays the same object
    doc.begin_drag(2)
    for x in (0.30, 0.35, 0.40):
        doc.drag_to(2, (x, 0.2))
        ax, ay = ready.apex.getData()
        np.testing.assert_allclose((ax[0], ay[0]), doc.analysis.apexes[0])
    doc.end_drag()
    assert ready.atlas is atlas and not ready.computing
    assert np.array_equal(ready.image.image, img)


# ---------------------------------------------------------------------------- claims
def test_failures_of_a_claim_are_painted_red(ready):
    atlas = ready.atlas
    fails = int(np.count_nonzero(atlas.claim_status("beta_upper") == STATUS_FAILS))
    assert fails > 0  # eq. (10) fails for near-degenerate obtuse shapes (a paper finding)
    assert not ready.failures.isVisible()
    ready.set_failure_claim("beta_upper")
    assert ready.failures.isVisible()
    assert red_pixels(ready.failures.image) == fails
    assert any("fails" in label.text for _, label in ready.legend.items)
    ready.set_failure_claim(None)
    assert not ready.failures.isVisible()
    # the claim's own map: holds / fails / hypothesis not met
    ready.set_colour("claim:beta_upper")
    assert red_pixels(ready.image.image) == fails
    assert not ready.colorbar.isVisible() and ready.legend.isVisible()
    labels = [label.text for _, label in ready.legend.items]
    assert any(t.startswith("holds") for t in labels) and any(t.startswith("fails, hypothesis met") for t in labels)


def test_every_quantity_can_colour_the_map(ready):
    for i in range(ready.colour_box.count()):
        data = ready.colour_box.itemData(i)
        if data is None:
            continue  # the separator
        ready.colour_box.setCurrentIndex(i)
        img = ready.image.image
        assert img.shape == (RES, RES, 4)
        assert not np.any(img[~ready.atlas.mask, 3]), f"{data} paints outside the region"


# ---------------------------------------------------------------------------- audit
@pytest.fixture
def panel(qtbot, doc):
    p = AuditPanel(doc)
    qtbot.addWidget(p)
    p.resize(900, 600)
    p.show()
    qtbot.waitExposed(p)
    yield p
    p.shutdown()


def test_audit_panel_runs_and_a_clicked_counterexample_is_loaded(qtbot, panel, doc):
    with qtbot.waitSignal(panel.reportReady, timeout=20_000) as blocker:
        panel.run(500, 1)
        assert panel.running and not panel.run_button.isEnabled()
    report = blocker.args[0]
    assert report.samples == 500 and report.seed == 1 and not panel.running
    t = panel.claims
    assert t.rowCount() == len(report.claims)
    for row, (key, r) in enumerate(report.claims.items()):
        assert t.item(row, 2).text() == f"{r.tested:,}"
        assert t.item(row, 4).text() == f"{r.violations:,}"
    failing = [k for k, r in report.claims.items() if r.counterexample is not None]
    assert failing and panel.counterexample_count >= len(failing)
    # a real click on the first counterexample's row
    c = panel.counterexamples
    rect = c.visualItemRect(c.item(0, 0))
    qtbot.mouseClick(c.viewport(), L, pos=rect.center())
    key, ce = panel.counterexample(0)
    assert doc.triangle.squared_edges == exact.reduce_triple(exact.sort_desc(*ce.squared_edges))
    assert doc.undo_stack.count() == 1
    b = doc.analysis.bounds[key]
    assert not b.holds and b.hypothesis_met == ce.hypothesis_met, "the exact core confirms the counterexample"
    assert panel.selected_claim() == key


def test_audit_cancel(qtbot, panel):
    panel.run(200_000, 3)
    qtbot.mouseClick(panel.cancel_button, L)
    assert not panel.running and panel.report is None and "cancelled" in panel.summary.text()
    qtbot.waitUntil(lambda: not BackgroundJob._alive, timeout=20_000)
    assert panel.report is None  # a late result of the cancelled run is not shown


# ---------------------------------------------------------------------------- exports
def test_exports_png_svg_npz_csv(ready, tmp_path):
    atlas = ready.atlas
    ready.set_failure_claim("alpha_max_lower")
    png = tmp_path / "atlas.png"
    ready.export_png(png)
    img = QtGui.QImage(str(png))
    assert not img.isNull() and img.width() > 200 and img.height() > 200
    colours = {img.pixelColor(x, y).name() for x in range(0, img.width(), 7) for y in range(0, img.height(), 7)}
    assert QtGui.QColor(*av.FAIL_COLOR[:3]).name() in colours, "the failures are in the picture"
    assert len(colours) > 15, "the colour map is in the picture"

    svg = tmp_path / "atlas.svg"
    ready.export_svg(svg)
    dom = xml.dom.minidom.parse(str(svg))
    assert dom.getElementsByTagName("image"), "the map is embedded in the SVG"
    assert len(dom.getElementsByTagName("path")) + len(dom.getElementsByTagName("polyline")) >= 4

    npz = tmp_path / "atlas.npz"
    ready.export_npz(npz)
    back = load_atlas_npz(npz)
    assert back.shape == atlas.shape and np.array_equal(back.fields["K"], atlas.fields["K"])
    assert np.array_equal(back.holds["alpha_max_lower"], atlas.holds["alpha_max_lower"])

    path = tmp_path / "atlas.csv"
    n = ready.export_csv(path)
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    assert rows[0] == csv_header() and len(rows) - 1 == n == int(atlas.mask.sum())
    row = dict(zip(rows[0], rows[1]))
    i, j = int(row["i"]), int(row["j"])
    assert int(row["K"]) == int(atlas.fields["K"][j, i])


def test_data_export_before_the_atlas_says_why(view, tmp_path):
    with pytest.raises(ExportError, match="not computed"):
        view.export_npz(tmp_path / "a.npz")
    assert not (tmp_path / "a.npz").exists()


def test_context_menu_offers_every_export(view):
    texts = [a.text() for a in view.plot.actions()]
    assert texts == ["Export PNG…", "Export SVG…", "Export data as NPZ…", "Export data as CSV…", "Copy picture"]
    assert view.plot.contextMenuPolicy() == QtCore.Qt.ContextMenuPolicy.ActionsContextMenu


# ---------------------------------------------------------------------------- in the window
def test_window_has_atlas_and_audit_docks_connected(qtbot, window):
    atlas_dock, audit_dock = window.docks["atlas"], window.docks["audit"]
    assert atlas_dock.objectName() == "dock_atlas" and audit_dock.objectName() == "dock_audit"
    # a tab of the evolution's group side by side, of the column beside the editors when tabbed
    # (the window fixture's 1400x900 is the compact arrangement, issue 16)
    atlas_group = "evolution" if window.arrangement == "wide" else "mesh"
    assert window.arrangement == "compact"
    assert atlas_dock in window.tabifiedDockWidgets(window.docks[atlas_group])
    assert audit_dock in window.tabifiedDockWidgets(window.docks["bounds"])
    view_menu = next(a.menu() for a in window.menuBar().actions() if a.text() == "&View")
    assert atlas_dock.toggleViewAction() in view_menu.actions()
    assert audit_dock.toggleViewAction() in view_menu.actions()
    assert window.atlas_view.wait_until_ready(10_000)
    # selecting a claim in the audit paints its failures in the atlas (connected by install_atlas)
    panel = window.audit_panel
    with qtbot.waitSignal(panel.reportReady, timeout=20_000):
        panel.run(300, 2)
    panel.select_claim("beta_upper")
    assert window.atlas_view.failure_claim == "beta_upper" and window.atlas_view.failures.isVisible()
    panel.select_claim(None)
    assert window.atlas_view.failure_claim is None


def test_colour_bar_is_labelled_in_the_quantity_itself(ready):
    major = ready.colorbar.axis._tickLevels[0]  # the ticks set_ticks gave the bar
    K = ready.atlas.fields["K"][ready.atlas.mask]
    lo, hi = ready.colorbar.levels()
    assert lo == pytest.approx(np.log10(K.min())) and hi == pytest.approx(np.log10(K.max()))
    expected = [v for v in (1, 2, 5, 10, 20, 50, 100, 200, 500) if K.min() <= v <= K.max()]
    assert [t for _, t in major] == [str(v) for v in expected]
    np.testing.assert_allclose([p for p, _ in major], np.log10(expected))
    ready.set_colour("N")  # N = 0 for acute shapes: a log scale of N + 1, still labelled by N
    labels = [t for _, t in ready.colorbar.axis._tickLevels[0]]
    assert labels[:3] == ["0", "1", "2"]
    ready.log_box.setChecked(False)
    assert ready.colorbar.axis._tickLevels is None
