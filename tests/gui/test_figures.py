"""The paper's figures (gui.figures) and ``fourtle figures``: cropped, clipped, legible, every format."""

from __future__ import annotations

import csv
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest
from PySide6 import QtCore, QtGui

from fourtle import analyze, preset
from fourtle.gui.figures.canvas import Axes, Figure, clip_polygon, clip_polyline, nice_ticks
from fourtle.gui.figures.paper import FIGURES

NAMES = ["fig4-strip", "fig5-runs", "fig7-fractions", "fig10-normalization", "fig11-evolution"]


def test_the_figures_are_the_papers():
    assert list(FIGURES) == NAMES


def test_clipping_helpers():
    r = QtCore.QRectF(0, 0, 10, 10)
    P = QtCore.QPointF
    pieces = clip_polyline([P(-5, 5), P(5, 5), P(15, 5)], r)
    assert len(pieces) == 1 and pieces[0][0] == P(0, 5) and pieces[0][-1] == P(10, 5)
    assert clip_polyline([P(-5, -5), P(-1, -1)], r) == []
    poly = clip_polygon([P(-5, -5), P(5, -5), P(5, 5), P(-5, 5)], r)
    xs, ys = [p.x() for p in poly], [p.y() for p in poly]
    assert min(xs) == 0 and max(xs) == 5 and min(ys) == 0 and max(ys) == 5


def test_ticks_are_round():
    assert nice_ticks(0, 40, integer=True) == [0, 10, 20, 30, 40]
    assert nice_ticks(0, 1.02) == pytest.approx([0, 0.2, 0.4, 0.6, 0.8, 1.0])


def _svg_numbers(path):
    """Every coordinate pair of the SVG's polylines, polygons and text anchors, in picture units."""
    root = ET.parse(path).getroot()
    vb = [float(v) for v in root.get("viewBox").split()]
    pts = []

    def walk(el, m):
        t = el.get("transform")
        if t and t.startswith("matrix("):
            a, b, c, d, e, f = (float(v) for v in t[7:-1].split(","))
            m0 = m
            m = (m0[0] * a + m0[2] * b, m0[1] * a + m0[3] * b, m0[0] * c + m0[2] * d, m0[1] * c + m0[3] * d,
                 m0[0] * e + m0[2] * f + m0[4], m0[1] * e + m0[3] * f + m0[5])
        tag = el.tag.split("}")[-1]
        local = []
        if tag in ("polyline", "polygon"):
            nums = [float(v) for v in re.split(r"[ ,]+", el.get("points").strip()) if v]
            local = list(zip(nums[0::2], nums[1::2]))
        elif tag == "text":
            local = [(float(el.get("x")), float(el.get("y")))]
        pts.extend((m[0] * x + m[2] * y + m[4], m[1] * x + m[3] * y + m[5]) for x, y in local)
        for child in el:
            walk(child, m)

    walk(root, (1.0, 0.0, 0.0, 1.0, 0.0, 0.0))
    return vb, pts


@pytest.mark.parametrize("name", ["T1", "T2", "needle"])
def test_every_figure_in_every_format(qapp, tmp_path, name):
    a = analyze(preset(name), 6)
    for fig_name, make in FIGURES.items():
        fig = make(a)
        for ext in ("png", "svg", "pdf"):
            path = tmp_path / f"{fig_name}.{ext}"
            fig.save(path)
            assert path.stat().st_size > 2000
        # SVG: nothing drawn outside the picture (QSvgGenerator writes no clip paths)
        vb, pts = _svg_numbers(tmp_path / f"{fig_name}.svg")
        assert pts
        assert all(vb[0] - 1 <= x <= vb[2] + 1 and vb[1] - 1 <= y <= vb[3] + 1 for x, y in pts), fig_name
        assert (tmp_path / f"{fig_name}.pdf").read_bytes()[:5] == b"%PDF-"
        # PNG: cropped to content (ink reaches close to every border), not blank
        img = QtGui.QImage(str(tmp_path / f"{fig_name}.png"))
        assert img.width() == int(fig.width * 2) and img.height() == int(fig.height * 2)
        box = _ink_box(img)
        assert box.left() < 0.1 * img.width() and box.right() > 0.9 * img.width(), fig_name
        assert box.top() < 0.1 * img.height() and box.bottom() > 0.9 * img.height(), fig_name


def _ink_box(img: QtGui.QImage) -> QtCore.QRect:
    """The bounding box of everything not white."""
    import numpy as np

    g = img.convertToFormat(QtGui.QImage.Format.Format_Grayscale8)
    a = np.frombuffer(g.constBits(), np.uint8).reshape(g.height(), g.bytesPerLine())[:, :g.width()]
    ys, xs = np.nonzero(a < 200)
    return QtCore.QRect(int(xs.min()), int(ys.min()), int(xs.max() - xs.min()), int(ys.max() - ys.min()))


def test_optional_labels_give_way(qapp, tmp_path):
    ax = Axes(xlim=(0, 1), ylim=(0, 1))
    ax.text(0.5, 0.5, "first")
    ax.text(0.5, 0.5, "second", optional=True)
    ax.text(0.1, 0.1, "third", optional=True)
    img = QtGui.QImage(200, 200, QtGui.QImage.Format.Format_ARGB32)
    p = QtGui.QPainter(img)
    Figure([ax], 200, 200).paint(p, QtCore.QRectF(0, 0, 200, 200))
    p.end()
    assert len(ax._placed) == 2  # "second" would sit on "first"


def test_fourtle_figures_writes_the_named_files(tmp_path):
    out = tmp_path / "figs"
    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen"}
    r = subprocess.run([sys.executable, "-m", "fourtle", "figures", "--preset", "T1", "-o", str(out),
                        "--format", "svg"], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout == "" and r.stderr.count("\n") == 1 and r.stderr.startswith("wrote 13 files")
    names = sorted(os.listdir(out))
    assert names == sorted([f"{n}.svg" for n in NAMES] + [f"table{k}.{e}" for k in (2, 3, 4, 5) for e in ("csv", "tex")])
    rows = list(csv.reader((out / "table3.csv").read_text().splitlines()))
    d = dict(zip(*rows))
    assert (d["ri_bound"], d["improved_bound"], d["quasi_exact_bound"], d["K"]) == ("45", "30", "16", "15")
    # a second run over the same folder replaces the files and leaves no temporary file
    r = subprocess.run([sys.executable, "-m", "fourtle", "figures", "--preset", "T1", "-o", str(out),
                        "--format", "png"], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    assert not [n for n in os.listdir(out) if "fourtle-tmp" in n]


@pytest.mark.parametrize("args,msg", [(["-o", "/proc/nope/x"], "Could not"), (["--format", "gif", "-o", "x"], "invalid choice"),
                                      (["--scale", "100", "-o", "x"], "--scale")])
def test_fourtle_figures_refuses_in_one_line(tmp_path, args, msg):
    r = subprocess.run([sys.executable, "-m", "fourtle", "figures", "--preset", "T1", *args],
                       capture_output=True, text=True, timeout=60, cwd=tmp_path,
                       env={**os.environ, "QT_QPA_PLATFORM": "offscreen"})
    assert r.returncode == 2 and msg in r.stderr and r.stderr.count("\n") == 1
