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
    done = ea.export_view(window, name, out)
    px = pixels(out)
    h, w = px.shape[:2]
    x0, y0, x1, y1 = ink_box(px)
    m = ex.CROP_MARGIN + 1
    assert x0 <= m and y0 <= m and x1 >= w - 1 - m and y1 >= h - 1 - m, ((x0, y0, x1, y1), (w, h))
    assert f"{w}x{h} pixels" in done
    if name == "mesh":  # it used to be ~90% white: now the drawing fills its view
        assert (np.any(px[..., :3] < 250, axis=2) & (px[..., 3] > 0)).mean() > 0.3


def test_mesh_export_carries_its_key_and_no_selection_fade(window, tmp_path):
    window.doc.select(1)
    out = tmp_path / "mesh.png"
    ea.export_view(window, "mesh", out)
    px = pixels(out)
    a = window.doc.analysis
    # each class's swatch in the key: a 10 x 10 block of exactly its colour, fully opaque
    for j in range(min(a.level + 1, a.K)):
        rgb = np.array(style.class_color(j).getRgb()[:3])
        hit = np.all(px[..., :3] == rgb, axis=2) & (px[..., 3] == 255)
        rows = np.convolve(hit.any(1).astype(int), np.ones(10, int), "valid")
        assert hit.sum() >= 100 and rows.max() == 10, j
    # the view is back as it was: the key is off the screen's picture, the fade back on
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
