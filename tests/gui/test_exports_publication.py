"""Exports ready for a paper: cropped to content, no UI on them, the mesh's key on the picture,
SVG geometry inside the picture, the atlas whole, and the export command's picture options."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from PySide6 import QtGui

from fourtle.cli import main
from fourtle.gui import export as ex
from fourtle.gui import style
from fourtle.gui.actions import export as ea

SVG = "{http://www.w3.org/2000/svg}"
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def pixels(path) -> np.ndarray:
    return ex._rgba_array(QtGui.QImage(str(path)))


def ink_box(px: np.ndarray) -> tuple[int, int, int, int]:
    """Bounding box of the pixels that are not the white background."""
    ys, xs = np.nonzero(np.any(px[..., :3] < 250, axis=2) & (px[..., 3] > 0))
    return xs.min(), ys.min(), xs.max(), ys.max()


@pytest.mark.parametrize("name", ["mesh", "strip", "evolution", "editor"])
def test_view_exports_are_cropped_to_their_content(window, tmp_path, name):
    out = tmp_path / f"{name}.png"
    done = ea.export_view(window, name, out, decorate=False)  # the plot's picture, cut to its drawing
    px = pixels(out)
    h, w = px.shape[:2]
    x0, y0, x1, y1 = ink_box(px)
    m = ex.CROP_MARGIN + 1
    assert x0 <= m and y0 <= m and x1 >= w - 1 - m and y1 >= h - 1 - m, ((x0, y0, x1, y1), (w, h))
    assert f"{w}x{h} pixels" in done
    if name == "mesh":  # it used to be ~90% white: now the drawing fills its view
        assert (np.any(px[..., :3] < 250, axis=2) & (px[..., 3] > 0)).mean() > 0.3


def test_mesh_export_carries_its_key_beside_it_and_no_selection_fade(window, tmp_path):
    window.doc.select(1)
    out = tmp_path / "mesh.png"
    ea.export_view(window, "mesh", out)
    px = pixels(out)
    a = window.doc.analysis
    # each class's swatch in the key beside the picture: a block of exactly its colour, opaque
    for j in range(min(a.level + 1, a.K)):
        rgb = np.array(style.class_color(j).getRgb()[:3])
        hit = np.all(px[..., :3] == rgb, axis=2) & (px[..., 3] == 255)
        rows = np.convolve(hit.any(1).astype(int), np.ones(8, int), "valid")
        assert hit.sum() >= 80 and rows.max() == 8, j
    # the view is back as it was: no key on the screen's picture, the fade back on
    assert not window.mesh_view._picture and window.mesh_view.item._selected == 1


def test_editor_export_has_no_handles(window, tmp_path):
    ed = window.editor
    if not hasattr(ed, "picture_mode"):
        pytest.skip("the editor has no picture_mode yet")
    plain = ex.svg_bytes(ed.plot).decode()
    assert "VertexHandle" in plain  # the control: on screen the handles are there
    ea.export_view(window, "editor", tmp_path / "e.svg")
    assert "VertexHandle" not in (tmp_path / "e.svg").read_text()
    assert all(h.isVisible() for h in ed.handles)  # and back after the picture


def _no_transform_elements(root):
    """Polylines and paths with no ``transform`` on them or on a group above them."""
    def walk(node, transformed):
        transformed = transformed or "transform" in node.attrib
        for child in node:
            tag = child.tag.replace(SVG, "")
            if tag in ("polyline", "path") and not (transformed or "transform" in child.attrib):
                if not any(p.tag == f"{SVG}clipPath" for p in [node]):
                    yield child
            yield from walk(child, transformed)
    yield from walk(root, False)


def test_evolution_svg_geometry_stays_inside_the_picture(window, tmp_path):
    out = tmp_path / "evo.svg"
    window.evolution_view.vb.setRange(xRange=(0.0, 0.1), yRange=(0.0, 0.1), padding=0)  # the circle runs out
    ea.export_view(window, "evolution", out)
    root = ET.parse(out).getroot()
    vx, vy, vw, vh = (float(v) for v in root.get("viewBox").split())
    n = 0
    for el in _no_transform_elements(root):
        nums = [float(v) for v in NUMBER.findall(el.get("points") or el.get("d") or "")]
        xs, ys = nums[0::2], nums[1::2]
        if xs:
            n += 1
            assert vx - 0.5 <= min(xs) and max(xs) <= vx + vw + 0.5, el.attrib
            assert vy - 0.5 <= min(ys) and max(ys) <= vy + vh + 0.5, el.attrib
    assert n > 10


def test_svg_clip_cuts_segments_exactly():
    text = ('<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 100 100"><clipPath id="c">'
            '<path d="M10,10 L90,10 L90,90 L10,90 Z"/></clipPath><g clip-path="url(#c)">'
            '<polyline points="0,50 50,50 50,200"/><path d="M200,200 L210,210"/></g></svg>')
    out = ET.fromstring(ex.clip_svg_to_views(text.encode()))
    lines = [p.get("points") for p in out.iter(f"{SVG}polyline")]
    assert lines == ["10,50 50,50 50,90"]
    assert [p for p in out.iter(f"{SVG}path") if p.get("d").startswith("M200")] == []


def test_atlas_export_holds_its_title_and_colour_bar(window, qtbot, tmp_path):
    from fourtle.gui.actions.export import laid_out

    dock = window.docks["atlas"]
    dock.show()
    dock.raise_()
    view = window.atlas_view
    assert view.wait_until_ready()
    pi = view.plot.getPlotItem()
    title_w = pi.titleLabel.item.boundingRect().width()
    with laid_out(view.plot, (200, 120)):  # a narrow, low dock
        out = tmp_path / "atlas.png"
        view.export_png(out)
    px = pixels(out)
    h, w = px.shape[:2]
    assert w >= title_w + 20 and h >= view.colorbar.getAxis("left").label.boundingRect().width() + 40


# ------------------------------------------------------------------------------ the command
def test_export_command_mesh_options(qapp, tmp_path, capsys):
    out = tmp_path / "m.png"
    assert main(["export", "--preset", "right-isosceles", "--level", "8", "--view", "mesh", "--zoom",
                 "0.1", "0.1", "0.2", "0.2", "--colour-by", "smallest-angle", "--stretch", "-o", str(out)]) == 0
    px = pixels(out)
    # zoomed into the inside of the triangle: the picture is mesh from border to border
    assert (px[..., 3] > 0).mean() > 0.9
    assert main(["export", "--preset", "T1", "--level", "3", "--view", "mesh", "--true-shape",
                 "-o", str(tmp_path / "t.png")]) == 0


@pytest.mark.parametrize("args, message", [
    (["--view", "mesh", "--zoom", "1", "0", "0", "1"], "X0 < X1"),
    (["--view", "mesh", "--zoom", "0", "0", "inf", "1"], "finite"),
    (["--view", "strip", "--stretch"], "--stretch applies to --view mesh"),
    (["--view", "evolution", "--colour-by", "class"], "--colour-by applies"),
    (["--view", "window", "--zoom", "0", "0", "1", "1"], "--zoom applies to one view"),
    (["--view", "mesh", "--colour-by", "hue"], "invalid choice"),
    (["--view", "mesh", "--stretch", "--true-shape"], "not allowed with"),
])
def test_export_command_refuses_bad_picture_options(qapp, tmp_path, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    try:
        status = main(["export", "--preset", "T1", *args, "-o", "x.png"])
    except SystemExit as e:
        status = e.code
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize("view", ["shape", "sequence-chart"])
def test_shape_and_sequence_chart_views_export(qapp, tmp_path, view):
    out = tmp_path / f"{view}.svg"
    assert main(["export", "--preset", "T2", "--view", view, "-o", str(out)]) == 0
    assert ET.parse(out).getroot().tag == f"{SVG}svg"


# ------------------------------------------------------------------------------ titles and keys
DECORATED = list(ea.VIEWS)
#: views whose key lists the classes drawn (one entry per class)
CLASS_KEYS = ("evolution", "mesh", "counts-plot", "shape")


def _texts(svg: bytes) -> list[str]:
    return ["".join(t.itertext()) for t in ET.fromstring(svg).iter(f"{SVG}text")]


def _classes_drawn(window, name) -> list[int]:
    """The classes view ``name`` draws, from the analysis (not from the key)."""
    a = window.doc.analysis
    if name in ("mesh", "counts-plot"):  # the classes present at levels 0 … m
        return list(range(min(a.level + 1, a.K)))
    if name == "shape":
        se = window.shape_editor
        r = se.vb.viewRect()
        pts = se.points.data
        return sorted({int(d) for x, y, d in zip(pts["x"], pts["y"], pts["data"]) if r.contains(float(x), float(y))})
    return list(range(a.K))


@pytest.mark.parametrize("name", DECORATED)
def test_every_view_export_has_a_title_a_key_outside_the_data_and_axis_labels(window, name):
    a = window.doc.analysis
    img, lay = ea.view_image(window, name, size=(760, 480))
    assert (img.width(), img.height()) == (760, 480)
    px = ex._rgba_array(img)
    # the title names the triangle and the view, in a band above the plot with ink in it
    title = lay.texts[0].text
    assert title.startswith("T4 (γ, β, α = ") and ea.view_title(name).split()[0].lower() in title.lower()
    band = px[: int(lay.plot.top())]
    assert (band[..., :3] < 100).all(2).sum() > 200  # dark text pixels
    assert lay.plot.top() >= lay.title_rect.bottom() - 0.5
    # a key with entries, beside or below the plot: never over its data area
    assert lay.swatches or lay.bar is not None
    assert not lay.data_rect.isEmpty()
    assert not lay.key_rect.intersects(lay.data_rect), (lay.key_rect, lay.data_rect)
    assert lay.key_rect.left() >= lay.plot.right() - 0.5 or lay.key_rect.top() >= lay.plot.bottom() - 0.5
    if name in CLASS_KEYS:
        keyed = [e.index for e, _r in lay.swatches if e.index is not None]
        assert keyed == _classes_drawn(window, name)[:len(keyed)] and keyed, (keyed, _classes_drawn(window, name))
        for e, r in lay.swatches:
            if e.index is not None:  # the swatch is painted in the class's colour
                c = px[int(r.center().y()), int(r.center().x())]
                want = np.array(style.class_color(e.index, a.K if name == "counts-plot" else None).getRgb()[:3])
                assert np.abs(c[:3].astype(int) - want).max() <= 2, (e.label, c, want)
    # the axes are labelled (the mesh's too: its view has none, its picture has; a stretch said on y,
    # the same as the subtitle's)
    assert len(lay.axis_labels) == 2 and all(lay.axis_labels), lay.axis_labels
    if name == "mesh":
        mv = window.mesh_view
        assert lay.axis_labels[0] == "x" and lay.axis_labels[1].startswith("y")
        if mv.stretch > 1.0:  # the axis says the stretch the subtitle says
            stretch = lay.axis_labels[1].split(" — drawn ")[1]
            assert any(f"stretched {stretch} " in t.text for t in lay.texts[:3]), (stretch, lay.texts[:3])
        assert not mv.plot.getPlotItem().getAxis("left").isVisible()  # the view is back without axes
    # and the view is back as it was: no label left on the screen's editor, the legend back
    if name == "editor":
        assert not window.editor.plot.getPlotItem().getAxis("bottom").labelText


@pytest.mark.parametrize("name", DECORATED)
def test_svg_export_parses_and_says_what_the_png_says(window, name):
    data, (w, h), _note, lay = ea.view_svg(window, name, size=(760, 480))
    root = ET.fromstring(data)
    assert root.tag == f"{SVG}svg" and (root.get("width"), root.get("height")) == ("760", "480")
    texts = _texts(data)
    _img, png_lay = ea.view_image(window, name, size=(760, 480))
    for t in png_lay.texts:  # the same title and key as the PNG
        assert t.text in texts, t.text
    for label in png_lay.axis_labels:
        assert any(label in t for t in texts), (label, texts[:20])
    vx, vy, vw, vh = (float(v) for v in root.get("viewBox").split())
    assert (vw, vh) == (760, 480)
    # the key's swatches are inside the picture, beside the plot
    for sw in root.iter(f"{SVG}rect"):
        if sw.get("class") == "swatch":
            x = float(sw.get("x"))
            assert vx <= x <= vx + vw


def test_mesh_colour_bar_range_is_the_views_data_range(window):
    a = window.doc.analysis
    window.mesh_view.set_colour_by("smallest-angle")
    n = min(a.level + 1, a.K)
    alphas = [a.classes[j].angles_deg[2] for j in range(n)]
    img, lay = ea.view_image(window, "mesh")
    bar = lay.bar
    assert bar is not None and (bar.lo, bar.hi) == (min(alphas), max(alphas))
    texts = [t.text for t in lay.texts]
    assert f"{min(alphas):.1f}°" in texts and f"{max(alphas):.1f}°" in texts
    assert "smallest angle α (°)" in texts and "coloured by smallest angle α" in " ".join(texts)
    assert not lay.bar_rect.intersects(lay.data_rect)
    # the bar's ends are the view's colour map's ends
    px = ex._rgba_array(img)
    r = lay.bar_rect
    horizontal = r.width() > r.height()
    lo_px = px[int(r.center().y()), int(r.left()) + 2] if horizontal else px[int(r.bottom()) - 2, int(r.center().x())]
    from fourtle.gui.views.mesh_view import _COLORMAP

    want = np.array(_COLORMAP.map(0.0, mode="byte")[:3])
    assert np.abs(lo_px[:3].astype(int) - want).max() <= 12, (lo_px, want)
    svg = ea.view_svg(window, "mesh")[0]
    assert f"{max(alphas):.1f}°" in _texts(svg) and b"fourtle-colour-bar" in svg


def test_flat_mesh_key_is_below_the_picture(qtbot, settings, monkeypatch):
    from fourtle import preset
    from fourtle.gui.document import Document
    from fourtle.gui.main_window import MainWindow

    win = MainWindow(Document(preset("T1"), level=4, throttle_ms=0), settings)
    qtbot.addWidget(win)
    win.resize(1400, 900)
    win.show()
    qtbot.waitExposed(win)
    win.mesh_view.true_shape.setChecked(True)  # a wide, low picture (the default stretches it to fill)
    notes = win.mesh_view.notes
    shown_keys = []
    real = notes.set_content
    monkeypatch.setattr(notes, "set_content", lambda note, rows, bar, show_key, *rest:
                        shown_keys.append((bool(rows), bar, show_key)) or real(note, rows, bar, show_key, *rest))
    img, lay = ea.view_image(win, "mesh")
    assert lay.key_below and lay.key_rect.top() >= lay.data_rect.bottom()
    assert "in true shape" in " ".join(t.text for t in lay.texts[:4])
    assert lay.axis_labels == [] and "longest" in " ".join(t.text for t in lay.texts[:4])  # cut to it: the unit said
    win.mesh_view.true_shape.setChecked(False)
    _img, lay = ea.view_image(win, "mesh")  # stretched: the key beside it, and the subtitle says so
    assert not lay.key_below and lay.key_rect.left() >= lay.data_rect.right()
    assert "stretched vertical ×" in " ".join(t.text for t in lay.texts[:3])
    assert [e.index for e, _r in lay.swatches] == list(range(5))
    assert lay.texts[0].text.startswith("T1 (γ, β, α = 145.455°, 32.595°, 1.950°) — mesh, level 4")
    # while the pictures were made the view drew no key of its own (it is beside them, once)
    assert shown_keys and all(k == (False, None, False) for k in shown_keys), shown_keys


def test_in_plot_legends_come_off_the_picture_and_back(window):
    legend = window.counts_panel.legend
    assert legend.isVisible()
    _img, lay = ea.view_image(window, "counts-plot")
    assert [e.label.split()[0] for e, _r in lay.swatches][:2] == ["t₀", "t₁"]
    assert legend.isVisible()
    seq = window.sequence_panel
    rows = seq.plot.getPlotItem().layout.rowCount()
    ea.view_svg(window, "sequence-chart")
    assert seq.legend.isVisible() and seq.legend.parentItem() is not None
    assert seq.plot.getPlotItem().layout.rowCount() == rows


def test_copy_puts_the_decorated_picture_on_the_clipboard(window):
    ea.copy_view(window, "strip")
    mime = QtGui.QGuiApplication.clipboard().mimeData()
    img = QtGui.QImage(mime.imageData())
    want, lay = ea.view_image(window, "strip")
    assert (img.width(), img.height()) == (want.width(), want.height())
    svg = bytes(mime.data("image/svg+xml"))
    assert lay.texts[0].text in _texts(svg)


def test_undecorated_export_is_the_plot_alone(window):
    img, lay = ea.view_image(window, "evolution", decorate=False)
    assert lay is None
    plot = window.evolution_view.plot
    assert img.width() <= plot.width() and img.height() <= plot.height()


def _text_boxes_inside(lay) -> bool:
    from fourtle.gui import export_frame as ef

    for t in lay.texts:
        w = QtGui.QFontMetricsF(ef.font(t.px, t.bold)).horizontalAdvance(t.text)
        x0 = t.x - (w if t.anchor == "end" else w / 2 if t.anchor == "middle" else 0)
        if x0 < -0.5 or x0 + w > lay.width + 0.5:
            return False
    return True


def test_a_squeezed_view_is_pictured_at_a_readable_size(window):
    """A dock squeezed by a small screen (a plot 220 x 90 px) still gives a picture to read: the
    plot laid out at least MIN_PICTURE for it, every text inside the picture."""
    with ea.laid_out(window.counts_panel.plot, (220, 90)):
        img, lay = ea.view_image(window, "counts-plot")
        assert window.counts_panel.plot.size().toTuple() == (220, 90)  # the screen's view stays as it is
    assert lay.plot.height() >= 300 and lay.plot.width() >= 600  # (cropped to its drawing)
    assert _text_boxes_inside(lay)
    for name in ("evolution", "mesh", "strip"):
        assert _text_boxes_inside(ea.view_image(window, name)[1]), name


def test_the_atlas_buttons_write_the_decorated_picture(window, qtbot, tmp_path, monkeypatch):
    """The atlas' own Export PNG/SVG and Copy are File > Export's picture (title, key), not the bare plot."""
    import fourtle.gui.actions.export as ex

    asked, exported, copied = [], [], []
    monkeypatch.setattr(ex, "ask_picture", lambda win, name, fmt="png": asked.append((name, fmt))
                        or ex.PictureOptions(str(tmp_path / f"a.{fmt}")))
    monkeypatch.setattr(ex, "export_view", lambda win, name, path, **kw: exported.append((name, path)) or "ok")
    monkeypatch.setattr(ex, "copy_view", lambda win, name: copied.append(name) or "ok")
    view = window.atlas_view
    view.act_png.trigger()
    view.act_svg.trigger()
    view.act_copy.trigger()
    assert asked == [("atlas", "png"), ("atlas", "svg")]
    assert exported == [("atlas", str(tmp_path / "a.png")), ("atlas", str(tmp_path / "a.svg"))]
    assert copied == ["atlas"]
