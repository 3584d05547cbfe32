"""``fourtle export``: every view to PNG and SVG offscreen; bad arguments exit 2 with one line."""

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from PySide6 import QtGui

from fourtle import analyze, preset
from fourtle.cli import main
from fourtle.io.session import Session, save_session

SVG = "{http://www.w3.org/2000/svg}"
VIEWS = ["window", "editor", "mesh", "strip", "evolution", "counts-plot"]


def pixels(path):
    img = QtGui.QImage(str(path))
    assert not img.isNull()
    img = img.convertToFormat(QtGui.QImage.Format.Format_RGBA8888)
    a = np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine())
    return a[:, : 4 * img.width()].reshape(img.height(), img.width(), 4).copy()


@pytest.mark.parametrize("view", VIEWS + ["atlas"])
def test_each_view_as_png_at_the_size_asked(qapp, tmp_path, capsys, view):
    out = tmp_path / f"{view}.png"
    assert main(["export", "--preset", "T1", "--level", "3", "--view", view, "--size", "640x400",
                 "-o", str(out)]) == 0
    px = pixels(out)
    assert px.shape[:2] == (400, 640)
    assert len(np.unique(px.reshape(-1, 4), axis=0)) > 8  # a picture, not a blank
    assert f"wrote {'the window' if view == 'window' else 'the'}" in capsys.readouterr().err


@pytest.mark.parametrize("view", VIEWS)
def test_each_view_as_svg(qapp, tmp_path, view):
    out = tmp_path / f"{view}.svg"
    assert main(["export", "--angles", "120", "40", "20", "--level", "3", "--view", view, "-o", str(out)]) == 0
    root = ET.parse(out).getroot()
    assert root.tag == f"{SVG}svg"
    if view == "window":
        assert root.find(f"{SVG}image") is not None  # several views: one embedded picture
    else:
        assert root.find(f".//{SVG}image") is None and root.find(f".//{SVG}clipPath") is not None


def test_atlas_svg_has_the_map_and_vector_curves(qapp, tmp_path):
    out = tmp_path / "atlas.svg"
    assert main(["export", "--preset", "T1", "--view", "atlas", "-o", str(out)]) == 0
    root = ET.parse(out).getroot()
    # the map of K is a raster by nature; the region's curves and the orbit stay vectors
    assert len(list(root.iter(f"{SVG}image"))) >= 1
    assert len(list(root.iter(f"{SVG}path"))) > 10 and root.find(f".//{SVG}clipPath") is not None


def test_mesh_svg_holds_every_face(qapp, tmp_path):
    out = tmp_path / "m.svg"
    assert main(["export", "--preset", "T4", "--level", "4", "--view", "mesh", "-o", str(out)]) == 0
    closed = sum(len(re.findall(r"M[^M]*Z", p.get("d", ""))) for p in ET.parse(out).getroot().iter(f"{SVG}path"))
    assert closed >= 4**4


def test_scale_transparent_and_session(qapp, tmp_path):
    session = tmp_path / "s.fourtle.json"
    save_session(session, Session(preset("T2"), 2, {"mesh": {"true_shape": True}}, None, 1))
    out = tmp_path / "m.png"
    assert main(["export", "--session", str(session), "--view", "strip", "--size", "400x300",
                 "--scale", "2", "--transparent", "-o", str(out)]) == 0
    px = pixels(out)
    assert px.shape[:2] == (600, 800)
    assert (px[..., 3] == 0).mean() > 0.2 and (px[..., 3] == 255).mean() > 0.005


def test_same_pixels_as_the_window_export(qapp, qtbot, tmp_path, settings):
    """The command draws what File > Export draws for the same window size."""
    from fourtle.gui.actions import export as ea
    from fourtle.gui.document import Document
    from fourtle.gui.main_window import MainWindow

    assert main(["export", "--preset", "T3", "--level", "3", "--view", "counts-plot", "--size", "500x300",
                 "-o", str(tmp_path / "cli.png")]) == 0
    win = MainWindow(Document(preset("T3"), 3), settings)
    qtbot.addWidget(win)
    win.resize(1600, 1000)
    win.show()
    qtbot.waitExposed(win)
    qtbot.wait(50)  # pyqtgraph sizes its axes to their labels at the first paints
    ea.export_view(win, "counts-plot", tmp_path / "gui.png", size=(500, 300))
    a, b = pixels(tmp_path / "cli.png"), pixels(tmp_path / "gui.png")
    d = np.abs(a.astype(int) - b.astype(int)).sum(2) > 0
    ys, xs = np.nonzero(d)
    assert not d.any(), (d.mean(), ys.min(), ys.max(), xs.min(), xs.max())


@pytest.fixture
def settings(tmp_path):
    from PySide6 import QtCore

    return QtCore.QSettings(str(tmp_path / "fourtle.ini"), QtCore.QSettings.Format.IniFormat)


@pytest.mark.parametrize("args, message", [
    (["--preset", "T1", "--view", "strip", "-o", "x.jpg"], "must name a .png or .svg"),
    (["--preset", "T1", "--view", "strip", "--size", "big", "-o", "x.png"], "--size must look like"),
    (["--preset", "T1", "--view", "strip", "--size", "10x10", "-o", "x.png"], "outside"),
    (["--preset", "T1", "--view", "strip", "--level", "-1", "-o", "x.png"], "--level must be 0 or more"),
    (["--preset", "T1", "--view", "strip", "--level", "41", "-o", "x.png"], "finest level"),
    (["--preset", "T1", "--view", "strip", "--scale", "0", "-o", "x.png"], "--scale"),
    (["--preset", "T1", "--view", "strip", "--scale", "2", "-o", "x.svg"], "applies to PNG"),
    (["--preset", "T1", "--view", "strip", "--select", "99", "-o", "x.png"], "t0 … t14"),
    (["--preset", "nope", "--view", "strip", "-o", "x.png"], "nope"),
    (["--vertices", "0", "0", "1", "0", "2", "0", "--view", "strip", "-o", "x.png"], "ollinear"),
    (["--session", "missing.json", "--view", "strip", "-o", "x.png"], "no such file"),
    (["--preset", "T1", "--view", "strip", "-o", "no/such/dir/x.png"], "Could not write"),
    (["--preset", "T1", "--view", "nonsense", "-o", "x.png"], "invalid choice"),
    (["--view", "strip", "-o", "x.png"], "one of the arguments"),
])
def test_bad_arguments_exit_2_with_one_line(qapp, tmp_path, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    try:
        status = main(["export", *args])
    except SystemExit as e:  # argparse's own errors (a choice, a missing option)
        status = e.code
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("fourtle: error:") and message in err[0], err
    assert not list(tmp_path.glob("**/x.*"))


def test_bad_session_file_exits_2(qapp, tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "fourtle-session", "version": 99}')
    assert main(["export", "--session", str(bad), "--view", "mesh", "-o", str(tmp_path / "x.png")]) == 2
    assert "schema version 99" in capsys.readouterr().err


AXIS_LABELS = {
    "editor": ["x (longest side = 1)", "y (longest side = 1)"], "shape": ["Re z", "Im z (log scale)"],
    "strip": ["x (t₀'s longest edge = 1)", "y (t₀'s longest edge = 1)"], "evolution": ["Re z", "Im z"],
    "counts-plot": ["level m", "fraction"], "sequence-chart": ["class n", "angle (degrees)"],
    "atlas": ["Re z", "Im z"],
}
TITLED = ["editor", "shape", "mesh", "strip", "evolution", "counts-plot", "sequence-chart", "atlas"]


@pytest.mark.parametrize("view", TITLED)
def test_each_view_says_what_it_is(qapp, tmp_path, view):
    """A view's picture names the triangle and the view, has a key or colour bar and labelled
    axes, in the SVG's texts; the PNG has the same title band above the plot."""
    from fourtle.gui.actions.export_keys import VIEW_TITLES

    out = tmp_path / f"{view}.svg"
    args = ["export", "--preset", "T2", "--level", "3", "--view", view, "-o", str(out)]
    if view == "mesh":
        args[-2:-2] = ["--colour-by", "smallest-angle"]
    assert main(args) == 0
    root = ET.parse(out).getroot()
    texts = ["".join(t.itertext()) for t in root.iter(f"{SVG}text")]
    title = next(t for t in texts if t.startswith("T2 (γ, β, α = 173.972°, 5.423°, 0.605°)"))
    assert VIEW_TITLES[view] in title
    swatches = [el for el in root.iter() if el.get("class") in ("swatch", "colour-bar")]
    assert swatches
    if view == "mesh":  # the colour bar's ends: the smallest angles of the classes present at level 3
        a = analyze(preset("T2"), 3)
        alphas = [a.classes[j].angles_deg[2] for j in range(min(4, a.K))]
        d = 1 if max(alphas) - min(alphas) >= 1 else 3  # decimals that tell a narrow range's ends apart
        assert f"{min(alphas):.{d}f}°" in texts and f"{max(alphas):.{d}f}°" in texts, texts
    else:  # both axes labelled, lengths with their unit
        for label in AXIS_LABELS[view]:
            assert any(label in t for t in texts), (label, texts)
    png = tmp_path / f"{view}.png"
    assert main(args[:-1] + [str(png)]) == 0
    px = pixels(png)
    assert (px[:18, :, :3] < 100).all(2).sum() > 100  # the title's ink at the top
