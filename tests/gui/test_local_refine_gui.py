"""Local 4T-LE refinement in the Mesh workspace (issue 11), driven by real events: marks by a box
drag, the brush and clicks, criteria and indicators typed in the form, Refine marked (R) as one
undo step of the window, the per-step table, and scikit-fem's RGB refinement beside."""

from __future__ import annotations

import meshio
import numpy as np
import pytest
from PySide6 import QtCore, QtGui, QtWidgets

from fourtle.core import marking, rivara
from fourtle.gui.document import Document
from fourtle.gui.views import mesh_workspace as W
from fourtle.gui.worker import wait_for
from fourtle.io.mesh_read import read_mesh
from fourtle.io.samples import sample_path

L = QtCore.Qt.MouseButton.LeftButton
NoMod = QtCore.Qt.KeyboardModifier.NoModifier


def open_lshape(window, path=None):
    ws = window.mesh_workspace
    if path is None:
        next(a for a in window.mesh_actions.sample_menu.actions() if a.data() == "lshape").trigger()
    else:
        window.mesh_actions.open_mesh(str(path))
    assert wait_for(lambda: not ws.busy and ws.mesh is not None, 30000)
    assert wait_for(lambda: window.docks["workspace"].isVisible(), 5000)
    QtWidgets.QApplication.processEvents()
    wait_for(lambda: False, 100)  # the deferred room-making resize
    return ws


def pixel(ws, x, y) -> QtCore.QPoint:
    return ws.plot.mapFromScene(ws.vb.mapViewToScene(QtCore.QPointF(x, y)))


def data_at(ws, pix: QtCore.QPoint) -> tuple[float, float]:
    p = ws.vb.mapSceneToView(ws.plot.mapToScene(pix))
    return p.x(), p.y()


def send(vp, kind, pix, buttons, button=L, mods=NoMod):
    p = QtCore.QPointF(pix)
    ev = QtGui.QMouseEvent(kind, p, p, QtCore.QPointF(vp.mapToGlobal(pix)), button, buttons, mods)
    QtWidgets.QApplication.sendEvent(vp, ev)


def drag_on(qtbot, ws, points, mods=NoMod):
    """Press at the first data point, move through the others, release at the last (real events)."""
    vp = ws.plot.viewport()
    pix = [pixel(ws, x, y) for x, y in points]
    send(vp, QtCore.QEvent.Type.MouseButtonPress, pix[0], L, mods=mods)
    for d in (3, 6, 10):  # past the drag distance before the real path
        send(vp, QtCore.QEvent.Type.MouseMove, pix[0] + QtCore.QPoint(d, d), L, QtCore.Qt.MouseButton.NoButton, mods)
    for p in pix[1:]:
        send(vp, QtCore.QEvent.Type.MouseMove, p, L, QtCore.Qt.MouseButton.NoButton, mods)
    send(vp, QtCore.QEvent.Type.MouseButtonRelease, pix[-1], QtCore.Qt.MouseButton.NoButton, mods=mods)
    qtbot.wait(1)
    return pix


def click_on(qtbot, ws, x, y, mods=NoMod):
    vp = ws.plot.viewport()
    pix = pixel(ws, x, y)
    send(vp, QtCore.QEvent.Type.MouseButtonPress, pix, L, mods=mods)
    send(vp, QtCore.QEvent.Type.MouseButtonRelease, pix, QtCore.Qt.MouseButton.NoButton, mods=mods)
    qtbot.wait(1)
    return data_at(ws, pix)


def containing(points, tri, x, y):
    """Elements whose closed triangle holds (x, y), by sign tests (not the view's code)."""
    a, b, c = points[tri[:, 0]], points[tri[:, 1]], points[tri[:, 2]]
    d = [(v[:, 0] - u[:, 0]) * (y - u[:, 1]) - (v[:, 1] - u[:, 1]) * (x - u[:, 0]) for u, v in ((a, b), (b, c), (c, a))]
    d = np.stack(d, 1)
    return np.flatnonzero((d >= 0).all(1) | (d <= 0).all(1))


def edges_faces(tri):
    e = np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    return counts


def hanging_points(points, tri):
    """Points that lie strictly inside an edge of some face (a non-conforming mesh has them)."""
    e = np.unique(np.sort(np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1), axis=0)
    used = np.unique(tri)
    out = []
    for i in used:
        p = points[i]
        a, b = points[e[:, 0]], points[e[:, 1]]
        ab, ap = b - a, p - a
        cross = ab[:, 0] * ap[:, 1] - ab[:, 1] * ap[:, 0]
        t = (ap * ab).sum(1) / (ab * ab).sum(1)
        hit = (np.abs(cross) <= 1e-12 * (ab * ab).sum(1)) & (t > 1e-9) & (t < 1 - 1e-9)
        if hit.any():
            out.append(int(i))
    return out


def press_key(qtbot, window, widget, key, mods=NoMod):
    window.activateWindow()
    widget.setFocus()
    qtbot.keyClick(widget, key, mods)


def type_into(qtbot, edit, text):
    edit.setFocus()
    edit.selectAll()
    qtbot.keyClicks(edit, text)


def largest_centroid(points, tri, among):
    u, v = points[tri[among, 1]] - points[tri[among, 0]], points[tri[among, 2]] - points[tri[among, 0]]
    e = int(among[int(np.argmax(np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])))])
    return e, points[tri[e]].mean(0)


def test_box_drag_clicks_refine_by_R_undo_and_redo(qtbot, window):
    ws = open_lshape(window)
    mesh = read_mesh(sample_path("lshape"))
    p, t = mesh.points, mesh.triangles
    assert ws.marked.shape == (mesh.n_elements,) and not ws.marked.any()

    qtbot.mouseClick(ws.tool_buttons["box"], L)
    assert ws.tool == "box"
    pix = drag_on(qtbot, ws, [(-0.6, -0.5), (-0.3, -0.3), (-0.1, 0.4)])
    (x0, y0), (x1, y1) = data_at(ws, pix[0]), data_at(ws, pix[-1])
    want = marking.in_box(p, t, x0, y0, x1, y1)
    assert want.any() and np.array_equal(ws.marked, want)
    assert ws.faces.marked_drawn and f"{int(want.sum())}</b> marked" in ws.mark_label.text()

    # Mark tool: a click toggles an unmarked element on, and a marked one off again
    qtbot.mouseClick(ws.tool_buttons["mark"], L)
    e_on, c_on = largest_centroid(p, t, np.flatnonzero(~want))
    at = click_on(qtbot, ws, *c_on)
    assert list(containing(p, t, *at)) == [e_on] and ws.marked[e_on]
    e_off, c_off = largest_centroid(p, t, np.flatnonzero(want))
    click_on(qtbot, ws, *c_off)
    assert not ws.marked[e_off]
    marked = ws.marked.copy()
    assert np.array_equal(marked, (want | (np.arange(len(t)) == e_on)) & (np.arange(len(t)) != e_off))

    before = ws.state
    undo_count = window.doc.undo_stack.count()
    press_key(qtbot, window, ws.plot, QtCore.Qt.Key.Key_R)
    assert wait_for(lambda: not ws.busy and ws.step == 1, 30000)
    after = ws.state
    assert window.doc.undo_stack.count() == undo_count + 1
    local = after.local
    assert ws.mesh.n_elements == local.n_elements > mesh.n_elements
    # conforming: every edge on one face (boundary) or two, and no point inside an edge
    counts = edges_faces(local.triangles)
    assert set(counts.tolist()) <= {1, 2}
    assert hanging_points(local.points(), local.triangles) == []
    # every marked element split into its four 4T-LE pieces
    pieces = np.bincount(local.parent, minlength=mesh.n_elements)
    assert (pieces[marked] == 4).all()
    assert (local.origin[np.isin(local.parent, np.flatnonzero(marked))] == rivara.MARKED).all()
    assert (pieces[~marked & (pieces > 1)] >= 2).all()
    assert not ws.marked.any()  # a new mesh starts unmarked
    assert ws.colour_box.findData("origin") >= 0

    press_key(qtbot, window, window, QtCore.Qt.Key.Key_Z, QtCore.Qt.KeyboardModifier.ControlModifier)
    assert ws.state is before and ws.step == 0
    assert np.array_equal(ws.mesh.triangles, t) and np.array_equal(ws.mesh.points, p)
    assert ws.colour_box.findData("origin") < 0
    press_key(qtbot, window, window, QtCore.Qt.Key.Key_Z,
              QtCore.Qt.KeyboardModifier.ControlModifier | QtCore.Qt.KeyboardModifier.ShiftModifier)
    assert ws.state is after and ws.step == 1
    assert np.array_equal(ws.mesh.triangles, local.triangles)
    ws.set_mode("origin")
    assert sorted(ws.categories) == sorted(rivara.ORIGIN_NAMES) and ws.legend.isVisible()


def test_brush_and_shift_drag_add_to_the_marks(qtbot, window):
    ws = open_lshape(window)
    mesh = read_mesh(sample_path("lshape"))
    p, t = mesh.points, mesh.triangles
    # Shift+drag with the Select tool: a box
    pix = drag_on(qtbot, ws, [(0.2, 0.4), (0.6, 0.8)], QtCore.Qt.KeyboardModifier.ShiftModifier)
    (x0, y0), (x1, y1) = data_at(ws, pix[0]), data_at(ws, pix[-1])
    box = marking.in_box(p, t, x0, y0, x1, y1)
    assert box.any() and np.array_equal(ws.marked, box)
    # the brush: every element under the path is added
    qtbot.mouseClick(ws.tool_buttons["brush"], L)
    path = [(-0.8, 0.2 + 0.05 * k) for k in range(12)]
    pix = drag_on(qtbot, ws, path)
    under = set()
    for q in pix[1:]:
        under.update(containing(p, t, *data_at(ws, q)).tolist())
    assert under and all(ws.marked[e] for e in under)
    assert (ws.marked & box).sum() == box.sum()  # the box's marks are kept
    qtbot.mouseClick(ws.clear_button, L)
    assert not ws.marked.any() and not ws.faces.marked_drawn


def test_criteria_typed_in_the_form_mark_what_core_marking_says(qtbot, window):
    ws = open_lshape(window)
    mesh = read_mesh(sample_path("lshape"))
    p, t = mesh.points, mesh.triangles
    qtbot.mouseClick(ws.tabs.tabBar(), L, pos=ws.tabs.tabBar().tabRect(1).center())
    assert ws.tabs.currentIndex() == 1
    box = ws.criterion_box
    box.setFocus()
    assert box.currentData() == "angle"
    (theta,) = ws.criterion_fields["angle"]
    type_into(qtbot, theta, "40")
    qtbot.mouseClick(ws.mark_button, L)
    want = marking.angle_below(rivara.smallest_angles_deg(rivara.from_trimesh(mesh)), 40)
    assert want.any() and np.array_equal(ws.marked, want)

    qtbot.mouseClick(ws.clear_button, L)
    box.setFocus()
    qtbot.keyClick(box, QtCore.Qt.Key.Key_Down)
    assert box.currentData() == "circle"
    x, y, r = ws.criterion_fields["circle"]
    type_into(qtbot, x, "-0.5")
    type_into(qtbot, y, "0.25")
    type_into(qtbot, r, "0.2")
    qtbot.keyClick(r, QtCore.Qt.Key.Key_Return)
    want = marking.near_point(p, t, -0.5, 0.25, 0.2)
    assert want.any() and np.array_equal(ws.marked, want)

    # a circle outside the mesh names no element; a bad number is refused: nothing changed
    before = ws.marked.copy()
    type_into(qtbot, x, "5")
    type_into(qtbot, y, "5")
    qtbot.mouseClick(ws.mark_button, L)
    assert "names no element" in window.statusBar().currentMessage()
    assert np.array_equal(ws.marked, before)
    type_into(qtbot, r, "abc")
    qtbot.mouseClick(ws.mark_button, L)
    assert "'abc' is not a number" in window.statusBar().currentMessage()
    assert np.array_equal(ws.marked, before)
    # nothing marked: R says so and makes no step
    qtbot.mouseClick(ws.clear_button, L)
    n = window.doc.undo_stack.count()
    press_key(qtbot, window, ws.plot, QtCore.Qt.Key.Key_R)
    assert "No element is marked" in window.statusBar().currentMessage()
    assert not ws.busy and ws.step == 0 and window.doc.undo_stack.count() == n


def test_indicators_from_a_file_and_a_field_and_their_refusals(qtbot, window, tmp_path, monkeypatch):
    mesh = read_mesh(sample_path("lshape"))
    n = mesh.n_elements
    rng = np.random.default_rng(3)
    err = rng.random(n)
    vtu = tmp_path / "with_error.vtu"
    meshio.Mesh(np.column_stack([mesh.points[:, :2], np.zeros(len(mesh.points))]), [("triangle", mesh.triangles)],
                cell_data={"error": [err]}).write(vtu)
    ws = open_lshape(window, vtu)
    assert [ws.field_box.itemText(i) for i in range(ws.field_box.count())] == ["error"]
    ws.criterion_box.setCurrentIndex(ws.criterion_box.findData("field"))
    how, value = ws.criterion_fields["field"]
    assert how.currentData() == "fraction"
    type_into(qtbot, value, "0.2")
    qtbot.mouseClick(ws.mark_button, L)
    want = marking.by_indicator(err, fraction=0.2)
    assert want.sum() == int(np.ceil(0.2 * n)) and np.array_equal(ws.marked, want)

    qtbot.mouseClick(ws.clear_button, L)
    ws.field_box.setEditText("nosuch")
    qtbot.mouseClick(ws.mark_button, L)
    said = window.statusBar().currentMessage()
    assert "no cell-data field 'nosuch'" in said and "error" in said and not ws.marked.any()

    # a .npy of the wrong length: a message, nothing changed
    short = tmp_path / "short.npy"
    np.save(short, err[:-3])
    good = tmp_path / "good.npy"
    np.save(good, err[::-1].copy())
    ws.criterion_box.setCurrentIndex(ws.criterion_box.findData("file"))
    monkeypatch.setattr(W, "ask_indicator_path", lambda parent: str(short))
    qtbot.mouseClick(ws.file_button, L)
    qtbot.mouseClick(ws.mark_button, L)
    said = window.statusBar().currentMessage()
    assert f"has {n - 3} values, but the mesh has {n} elements" in said
    assert not ws.marked.any() and ws.recipe == []
    monkeypatch.setattr(W, "ask_indicator_path", lambda parent: str(good))
    qtbot.mouseClick(ws.file_button, L)
    how, value = ws.criterion_fields["file"]
    how.setCurrentIndex(how.findData("threshold"))
    type_into(qtbot, value, "0.9")
    qtbot.mouseClick(ws.mark_button, L)
    assert np.array_equal(ws.marked, err[::-1] > 0.9)


def _table(ws):
    tb = ws.step_table
    return [[tb.item(r, c).text() for c in range(tb.columnCount())] for r in range(tb.rowCount())]


def _fmt(row):
    g = lambda v: f"{v:,}".replace(",", " ")  # noqa: E731
    return [str(row["step"]), g(row["elements"]), g(row["marked"]), g(row["from_marked"]), g(row["from_propagation"]),
            f"{row['smallest_angle_deg']:.3f}", g(row["distinct_shapes"])]


def _circle_steps(qtbot, window, ws, radii):
    ws.criterion_box.setCurrentIndex(ws.criterion_box.findData("circle"))
    x, y, r = ws.criterion_fields["circle"]
    type_into(qtbot, x, "0")
    type_into(qtbot, y, "0")
    for k, rad in enumerate(radii):
        type_into(qtbot, r, repr(rad))
        qtbot.mouseClick(ws.mark_button, L)
        press_key(qtbot, window, ws.plot, QtCore.Qt.Key.Key_R)
        assert wait_for(lambda k=k: not ws.busy and ws.step == k + 1, 60000)


def test_step_table_equals_rivara_stats(qtbot, window):
    ws = open_lshape(window)
    radii = [0.3, 0.3 * 0.7]
    _circle_steps(qtbot, window, ws, radii)
    lm = rivara.from_trimesh(read_mesh(sample_path("lshape")))
    rows = [rivara.stats(lm).as_dict()]
    for rad in radii:
        lm, info = rivara.refine_step(lm, marking.near_point(lm.points(), lm.triangles, 0.0, 0.0, rad))
        rows.append(rivara.stats(lm, info).as_dict())
    assert np.array_equal(ws.state.local.triangles, lm.triangles)
    assert _table(ws) == [_fmt(r) for r in rows]
    assert ws.state.rows == rows
    # the plots hold one point per step
    curves = [it for it in ws.angle_pi.listDataItems()]
    assert list(curves[0].getData()[1]) == [r["smallest_angle_deg"] for r in rows]


def test_scikit_fem_beside_refines_the_same_marks(qtbot, window):
    skfem = pytest.importorskip("skfem")
    ws = open_lshape(window)
    assert ws.alt_box.isEnabled() and not ws.alt_plot.isVisible()
    qtbot.mouseClick(ws.alt_box, L)
    assert wait_for(lambda: not ws.busy and ws.state.alt is not None, 30000)
    assert ws.alt_plot.isVisible()
    mesh = read_mesh(sample_path("lshape"))
    # step 1: hand marks (a box drag): scikit-fem's elements whose centroids lie in ours
    qtbot.mouseClick(ws.tool_buttons["box"], L)
    drag_on(qtbot, ws, [(-0.5, -0.5), (0.1, 0.1)])
    ours = np.flatnonzero(ws.marked)
    assert ours.size
    press_key(qtbot, window, ws.plot, QtCore.Qt.Key.Key_R)
    assert wait_for(lambda: not ws.busy and ws.step == 1, 60000)
    m = skfem.MeshTri(mesh.points[:, :2].T.copy(), mesh.triangles.T.copy())
    cent = m.p[:, m.t].mean(axis=1).T
    hand = np.array([np.isin(containing(mesh.points, mesh.triangles, x, y), ours).any() for x, y in cent])
    m1 = m.refined(np.flatnonzero(hand))
    # step 2: a circle, evaluated on scikit-fem's own mesh
    _circle_steps_from = ws.step
    ws.criterion_box.setCurrentIndex(ws.criterion_box.findData("circle"))
    x, y, r = ws.criterion_fields["circle"]
    for e, v in ((x, "0"), (y, "0"), (r, "0.2")):
        type_into(qtbot, e, v)
    qtbot.mouseClick(ws.mark_button, L)
    press_key(qtbot, window, ws.plot, QtCore.Qt.Key.Key_R)
    assert wait_for(lambda: not ws.busy and ws.step == _circle_steps_from + 1, 60000)
    m2 = m1.refined(np.flatnonzero(marking.near_point(m1.p.T, m1.t.T, 0.0, 0.0, 0.2)))
    alt = ws.state.alt
    assert [row["elements"] for row in alt.rows] == [mesh.n_elements, m1.t.shape[1], m2.t.shape[1]]
    assert alt.meshes[-1].t.shape[1] == m2.t.shape[1]
    rgb = [row for row in _table(ws) if row[0].endswith("RGB")]
    assert [row[1] for row in rgb] == [f"{k:,}".replace(",", " ") for k in (mesh.n_elements, m1.t.shape[1],
                                                                             m2.t.shape[1])]
    assert str(m2.t.shape[1] // 1000) in ws.alt_pi.titleLabel.text.replace(" ", "")
    # the same colours for the smallest angle: one range over both meshes
    ws.set_mode("alpha_now_deg")
    lo, hi = ws.value_range
    both = np.concatenate([ws.report.per_element("alpha_now_deg"), alt.angles])
    assert (lo, hi) == pytest.approx((both.min(), both.max()))
    assert ws.alt_colorbar.levels() == pytest.approx((lo, hi))
    # toggled off: the plot and the rows go; undo keeps scikit-fem's side in step
    qtbot.mouseClick(ws.alt_box, L)
    assert not ws.alt_plot.isVisible() and not any(row[0].endswith("RGB") for row in _table(ws))
    window.doc.undo_stack.undo()
    assert ws.step == 1 and ws.state.alt is not None and ws.state.alt.meshes[-1].t.shape[1] == m1.t.shape[1]


def test_scikit_fem_toggle_disabled_with_a_tooltip_without_it(qtbot, monkeypatch):
    monkeypatch.setattr(W, "skfem_available", lambda: False)
    ws = W.MeshWorkspace(Document(throttle_ms=0))
    qtbot.addWidget(ws)
    assert not ws.alt_box.isEnabled() and "scikit-fem is not installed" in ws.alt_box.toolTip()


def test_scikit_fem_beside_same_quantity_one_scale_same_size_edges_and_level(qtbot, window):
    """Issue 16 item 4: fourtle's and scikit-fem's meshes are coloured by the same mode on one
    colour scale, in plots of one size, with the edges of the elements wide enough on screen;
    at a level both show that level's faces."""
    pytest.importorskip("skfem")
    window.resize(1280, 800)
    ws = open_lshape(window)
    qtbot.mouseClick(ws.alt_box, L)
    assert wait_for(lambda: not ws.busy and ws.state.alt is not None, 30000)
    _circle_steps(qtbot, window, ws, [0.3, 0.15])
    QtWidgets.QApplication.processEvents()
    alt = ws.state.alt
    assert alt.report.n_elements == alt.meshes[-1].t.shape[1]
    for mode in ("alpha_limit_deg", "K", "alpha_now_deg"):
        ws.set_mode(mode)
        ours = ws.report.per_element(mode)
        theirs = alt.report.per_element(mode)  # the same quantity, from scikit-fem's own mesh
        both = np.concatenate([ours, theirs])
        assert ws.value_range == (both.min(), both.max()), mode
        assert ws.colorbar.levels() == ws.alt_colorbar.levels() and ws.alt_colorbar.isVisible()
        assert ws.colorbar.axis.labelText == ws.alt_colorbar.axis.labelText
    # one size: the two view boxes, and both show the same data rectangle
    assert ws.plot.width() >= W.MESH_PLOT_MIN[0] and abs(ws.vb.width() - ws.alt_vb.width()) <= 1
    assert abs(ws.vb.height() - ws.alt_vb.height()) <= 1
    assert np.allclose(ws.vb.viewRange(), ws.alt_vb.viewRange())
    # edges: the coarse elements are outlined (a locally refined mesh's median element is tiny)
    px = 1.0 / ws.vb.viewPixelSize()[0]
    assert ws.faces.outlined(px) > 50 and ws.alt_faces.outlined(px) > 50
    # level 1: both drawn as their refined faces, each with its own smallest angle
    ws.set_level(1)
    assert wait_for(lambda: not ws.busy and ws.shown_level == 1, 60000)
    assert ws.alt_refined is not None and len(ws.alt_refined.triangles) == 4 * alt.report.n_elements
    lo = min(ws.report.stats_at(1).smallest_angle_deg["level_m"], alt.report.stats_at(1).smallest_angle_deg["level_m"])
    assert ws.value_range[0] == lo


def test_step_counts_log_axis_labels_whole_decades_that_do_not_overlap(qtbot, window):
    ws = open_lshape(window)
    _circle_steps(qtbot, window, ws, [0.3, 0.2, 0.1])
    ws.tabs.setCurrentIndex(2)
    QtWidgets.QApplication.processEvents()
    major, minor = ws.count_pi.getAxis("left")._tickLevels
    values = [v for v, _ in major]
    assert all(float(v).is_integer() for v in values)  # log10 of 1, 10, 100 …
    assert [t for _, t in major] == [f"{10**int(v):,}".replace(",", " ") for v in values]
    h = ws.count_plot.height()
    (y0, y1) = ws.count_pi.getViewBox().viewRange()[1]
    gap = (values[1] - values[0]) / (y1 - y0) * ws.count_pi.getViewBox().height() if len(values) > 1 else h
    assert gap >= 18  # one text line apart at least
    counts = [r["elements"] for r in ws.state.rows]
    assert values[0] <= np.log10(min(counts)) and values[-1] + (values[1] - values[0] if len(values) > 1 else 1) \
        >= np.log10(max(counts))


def test_refine_refused_by_the_core_is_said_and_changes_nothing(qtbot, window, monkeypatch):
    """A FourtleError from the local refinement (its memory budget) is a message; the mesh stays."""
    from fourtle.core.errors import FourtleError

    ws = open_lshape(window)
    before = ws.state
    seen = []
    ws.message.connect(seen.append)

    def refused(local, mask, *a, **k):
        raise FourtleError("Refining would need about 9 GB; at most 4 GB may be used: nothing was refined.")
    monkeypatch.setattr(rivara, "refine_step", refused)
    ws.mark_elements([0, 1])
    assert ws.refine_marked()
    assert wait_for(lambda: not ws.busy, 30000)
    assert ws.state is before and ws.step == 0 and seen and "nothing was refined" in seen[-1]
    assert window.doc.undo_stack.count() == 0
