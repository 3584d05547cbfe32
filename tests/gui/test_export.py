import os

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

import re  # noqa: E402
import xml.etree.ElementTree as ET  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import pyqtgraph as pg  # noqa: E402
from PySide6 import QtCore, QtGui, QtWidgets  # noqa: E402

from fourtle import preset, refine  # noqa: E402
from fourtle.gui import export as ex  # noqa: E402

SVG = "{http://www.w3.org/2000/svg}"


def mesh_path_item(level, color="y"):
    m = refine(preset("T4"), level)
    path = QtGui.QPainterPath()
    for f in m.faces:
        path.addPolygon(QtGui.QPolygonF([QtCore.QPointF(*p) for p in m.points[f]]))
        path.closeSubpath()
    item = QtWidgets.QGraphicsPathItem(path)
    item.setBrush(pg.mkBrush(color))
    item.setPen(pg.mkPen("b", width=0))
    return item, m


@pytest.fixture
def plot(qtbot):
    w = pg.PlotWidget()
    qtbot.addWidget(w)
    w.resize(400, 300)
    item, m = mesh_path_item(3)
    w.addItem(item)
    far = QtWidgets.QGraphicsPathItem()
    p = QtGui.QPainterPath()
    p.addRect(50, 50, 1, 1)  # far outside the view range set below
    far.setPath(p)
    far.setBrush(pg.mkBrush("r"))
    w.addItem(far)
    w.setXRange(0, 1, padding=0)
    w.setYRange(0, 0.2, padding=0)
    w.show()
    qtbot.waitExposed(w)
    w.mesh, w.far = m, far
    return w


def image(data):
    img = QtGui.QImage.fromData(data, "PNG")
    assert not img.isNull()
    return img


def colors(img):
    img = img.convertToFormat(QtGui.QImage.Format.Format_RGBA8888)
    a = np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine())[:, : 4 * img.width()]
    return a.reshape(img.height(), img.width(), 4).copy()  # copy: the QImage's buffer dies with it


def test_png_of_widget_scale_and_not_blank(plot):
    img = image(ex.png_bytes(plot, scale=2))
    assert (img.width(), img.height()) == (800, 600)
    px = colors(img)
    yellow = (px[..., 0] > 200) & (px[..., 1] > 200) & (px[..., 2] < 80)
    assert 0.05 < yellow.mean() < 0.9  # the mesh is there, and not everywhere
    assert len(np.unique(px.reshape(-1, 4), axis=0)) > 3


def test_png_chosen_size_of_plot_item_and_transparency(plot):
    img = image(ex.png_bytes(plot.getPlotItem(), size=(321, 123), transparent=True))
    assert (img.width(), img.height()) == (321, 123)
    px = colors(img)
    assert px[0, -1, 3] == 0  # a corner outside the mesh is transparent
    assert (px[..., 3] == 255).mean() > 0.05  # the mesh is opaque


def test_transparent_widget_export_restores_the_view(plot):
    before = colors(image(ex.png_bytes(plot)))
    t = colors(image(ex.png_bytes(plot, transparent=True)))
    assert t[5, 200, 3] == 0 and before[5, 200, 3] == 255
    after = colors(image(ex.png_bytes(plot)))
    np.testing.assert_array_equal(before, after)


def test_png_file_and_bad_sizes(plot, tmp_path):
    ex.export_png(plot, tmp_path / "a.png", size=(200, 100))
    assert QtGui.QImage(str(tmp_path / "a.png")).size() == QtCore.QSize(200, 100)
    with pytest.raises(ex.ExportError, match="0x10"):
        ex.png_bytes(plot, size=(0, 10))
    with pytest.raises(ex.ExportError, match="scale factor"):
        ex.png_bytes(plot, scale=-1)


def _paths(root):
    return [p for p in root.iter(f"{SVG}path")]


def _path_points(d):
    return [tuple(map(float, m)) for m in re.findall(r"(-?[\d.]+(?:e-?\d+)?),(-?[\d.]+(?:e-?\d+)?)", d)]


def test_svg_parses_contains_the_triangles_and_is_clipped(plot):
    data = ex.svg_bytes(plot)
    root = ET.fromstring(data)
    assert root.tag == f"{SVG}svg" and root.get("width") == "400"
    # the mesh: one path with 64 closed triangles (Qt 6.11+ writes Z, pyqtgraph 0.14 choked on it)
    mesh = [p for p in _paths(root) if p.get("d").count("Z") == 64]
    assert len(mesh) == 1
    # every triangle vertex sits inside the plot area
    pts = np.array(_path_points(mesh[0].get("d")))
    assert pts.shape == (64 * 4, 2) and pts[:, 0].min() > 0 and pts[:, 0].max() <= 400
    # the view box clips its children
    clip = root.find(f".//{SVG}clipPath")
    assert clip is not None
    cx = np.array(_path_points(clip.find(f"{SVG}path").get("d")))
    groups = [g for g in root.iter(f"{SVG}g") if g.get("clip-path") == f"url(#{clip.get('id')})"]
    assert len(groups) == 1
    inside = {id(e) for e in groups[0].iter()}
    assert id(mesh[0]) in inside
    # the item far outside the view range is either absent or inside the clipped group and
    # entirely outside the clip rectangle
    far = [p for p in _paths(root) if "#ff0000" in (p.get("fill") or "") or _red_parent(root, p)]
    for p in far:
        assert id(p) in inside
        fp = np.array(_path_points(p.get("d")))
        assert (fp[:, 0].min() > cx[:, 0].max()) or (fp[:, 1].max() < cx[:, 1].min())


def _red_parent(root, node):
    for g in root.iter(f"{SVG}g"):
        if g.get("fill") == "#ff0000" and node in list(g):
            return True
    return False


def test_svg_of_plot_item_and_file(plot, tmp_path):
    ex.export_svg(plot.getPlotItem(), tmp_path / "a.svg", size=(800, 600))
    root = ET.parse(tmp_path / "a.svg").getroot()
    assert root.get("viewBox") == "0 0 800 600"
    assert any(p.get("d").count("Z") == 64 for p in _paths(root))
    assert os.listdir(tmp_path) == ["a.svg"]


def test_pyqtgraph_exporter_is_restored_after_export(plot):
    import importlib

    mod = importlib.import_module("pyqtgraph.exporters.SVGExporter")
    original = mod.correctCoordinates
    ex.svg_bytes(plot)
    assert mod.correctCoordinates is original


def test_fine_mesh_is_embedded_as_image_or_refused(qtbot):
    w = pg.PlotWidget()
    qtbot.addWidget(w)
    w.resize(300, 200)
    item, m = mesh_path_item(7)  # 16,384 triangles: 65,536 path elements
    w.addItem(item)
    w.show()
    qtbot.waitExposed(w)
    # the threshold is a parameter (ex.MAX_SVG_ELEMENTS by default): a smaller one keeps this test quick
    limit = 50_000
    assert limit < ex.vector_complexity(w) < ex.MAX_SVG_ELEMENTS
    data = ex.svg_bytes(w, max_elements=limit)
    assert len(data) < 1_000_000  # the vector file is about 2.3 MB
    root = ET.fromstring(data)
    imgs = list(root.iter(f"{SVG}image"))
    assert len(imgs) == 1 and not _paths(root)
    href = imgs[0].get("{http://www.w3.org/1999/xlink}href")
    assert href.startswith("data:image/png;base64,")
    import base64

    embedded = QtGui.QImage.fromData(base64.b64decode(href.split(",", 1)[1]), "PNG")
    assert (embedded.width(), embedded.height()) == (600, 400)
    assert "path elements" in root.find(f"{SVG}desc").text
    with pytest.raises(ex.VectorTooComplexError, match="export it as PNG"):
        ex.svg_bytes(w, too_complex="refuse", max_elements=limit)
    # under the default threshold the same mesh is vector
    vec = ET.fromstring(ex.svg_bytes(w))
    assert any(p.get("d").count("Z") == 4**7 for p in _paths(vec))


def test_big_mesh_png_is_drawn_without_antialiasing(qtbot, monkeypatch):
    w = pg.PlotWidget()
    qtbot.addWidget(w)
    item, _ = mesh_path_item(6)
    w.addItem(item)
    w.show()
    qtbot.waitExposed(w)
    seen = []
    real = ex._render_widget
    monkeypatch.setattr(ex, "_render_widget", lambda *a: seen.append(a[4]) or real(*a))
    monkeypatch.setattr(ex, "ANTIALIAS_LIMIT", 1000)
    ex.png_bytes(w)
    monkeypatch.setattr(ex, "ANTIALIAS_LIMIT", 10**9)
    ex.png_bytes(w)
    assert seen == [False, True]


def test_complexity_hook_is_trusted(plot):
    class Heavy(pg.GraphicsObject):
        def boundingRect(self):
            return QtCore.QRectF(0, 0, 1, 1)

        def paint(self, p, *args):
            p.drawRect(self.boundingRect())

        def export_complexity(self):
            return 10**7

    plot.addItem(Heavy())
    assert ex.vector_complexity(plot) > 10**7
    assert b"<image" in ex.svg_bytes(plot)


def test_plain_widget_svg_is_an_image_and_clipboard(qtbot):
    w = QtWidgets.QLabel("fourtle")
    qtbot.addWidget(w)
    w.resize(120, 40)
    w.show()
    qtbot.waitExposed(w)
    root = ET.fromstring(ex.svg_bytes(w))
    assert len(list(root.iter(f"{SVG}image"))) == 1
    img = ex.copy_to_clipboard(w, scale=2)
    got = QtGui.QGuiApplication.clipboard().image()
    assert (got.width(), got.height()) == (240, 80) == (img.width(), img.height())


def test_export_picture_by_extension(plot, tmp_path):
    assert ex.export_picture(plot, tmp_path / "x.PNG", scale=0.5) == "png"
    assert QtGui.QImage(str(tmp_path / "x.PNG")).width() == 200
    assert ex.export_picture(plot, tmp_path / "x.svg") == "svg"
    ET.parse(tmp_path / "x.svg")
    with pytest.raises(ex.ExportError, match=r"\.png or \.svg"):
        ex.export_picture(plot, tmp_path / "x.pdf")
