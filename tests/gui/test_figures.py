"""The paper's figures (gui.figures) and ``fourtle figures``: cropped, clipped, legible, every format."""

from __future__ import annotations

import csv
import os
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import pytest
from PySide6 import QtCore, QtGui

from fourtle import Triangle, analyze, preset
from fourtle.core.counts import counts_table
from fourtle.gui.figures.canvas import Axes, Figure, clip_polygon, clip_polyline, nice_ticks
from fourtle.gui.figures.paper import FIG5_EXAMPLE, FIGURES, MAX_RUN_BANDS, fig4_strip, fig5_runs, fig7_fractions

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
    assert not [n for n in os.listdir(tmp_path) if "fourtle-tmp" in n]
    # the set is replaced whole: the SVGs of the first run are gone with it
    assert sorted(os.listdir(out)) == sorted([f"{n}.png" for n in NAMES] + [f"table{k}.{e}" for k in (2, 3, 4, 5)
                                              for e in ("csv", "tex")])


@pytest.mark.parametrize("args,msg", [(["-o", "/proc/nope/x"], "Could not"), (["--format", "gif", "-o", "x"], "invalid choice"),
                                      (["--scale", "100", "-o", "x"], "--scale"),
                                      # the set replaces its folder: never the one the user stands in
                                      (["-o", "."], "current folder"), (["-o", ""], "needs a folder"),
                                      (["-o", ".."], "current folder")])
def test_fourtle_figures_refuses_in_one_line(tmp_path, args, msg):
    r = subprocess.run([sys.executable, "-m", "fourtle", "figures", "--preset", "T1", *args],
                       capture_output=True, text=True, timeout=60, cwd=tmp_path,
                       env={**os.environ, "QT_QPA_PLATFORM": "offscreen"})
    assert r.returncode == 2 and msg in r.stderr and r.stderr.count("\n") == 1
    assert os.listdir(tmp_path) == []


# ------------------------------------------------------------------ Fig. 5: the runs

def _paint(fig: Figure) -> QtGui.QImage:
    img = QtGui.QImage(fig.width, fig.height, QtGui.QImage.Format.Format_ARGB32)
    img.fill(QtGui.QColor("white"))
    p = QtGui.QPainter(img)
    fig.paint(p, QtCore.QRectF(0, 0, fig.width, fig.height))
    p.end()
    return img


def _bands(ax: Axes) -> list[tuple[float, float]]:
    """The line pairs (r, s) drawn, from the primitives' geometry: the heights of the horizontal
    lines (the segment cos β on r and the lines themselves), paired bottom-up in twos."""
    ys = sorted({round(b[2], 12) for b in (pr.bounds for pr in ax.prims)
                 if b is not None and b[2] == b[3] and b[0] < b[1]})
    assert len(ys) % 2 == 0, ys
    return [(ys[i], ys[i + 1]) for i in range(0, len(ys), 2)]


def _polygons(ax: Axes) -> list[tuple[float, float, float, float]]:
    return [pr.bounds for pr in ax.prims if pr.bounds is not None and pr.bounds[0] < pr.bounds[1]
            and pr.bounds[2] < pr.bounds[3]]


def _assert_runs_drawn(fig: Figure, a) -> None:
    """One band per run drawn, and every triangle of a run between its band's two lines, touching both."""
    ax = fig.axes[0]
    runs = a.strip.runs
    drawn = list(range(len(runs))) if len(runs) <= MAX_RUN_BANDS else list(range(MAX_RUN_BANDS - 1)) + [len(runs) - 1]
    bands = _bands(ax)[::-1]  # top (run 1) first
    assert len(bands) == len(drawn)
    polys = _polygons(ax)
    n_tris = sum(runs[k].last - runs[k].first + 1 for k in drawn)
    turns = sum((k > 0) + (k < len(runs) - 1) for k in drawn)
    assert len(polys) == n_tris + turns  # each triangle once, the turning ones outlined again
    for (r, s), k in zip(bands, drawn):
        assert s - r == pytest.approx(runs[k].height, rel=1e-9)
        inside = [b for b in polys if r - 1e-9 <= b[2] and b[3] <= s + 1e-9]
        assert len(inside) == runs[k].last - runs[k].first + 1 + (k > 0) + (k < len(runs) - 1)
        assert all(b[2] == pytest.approx(r, abs=1e-9) and b[3] == pytest.approx(s, abs=1e-9) for b in inside)


def test_fig5_draws_every_run_of_t2_between_its_own_lines(qapp):
    a = analyze(preset("T2"), 0)
    assert [(r.first, r.last) for r in a.strip.runs] == [(0, 9), (9, 10)]
    fig = fig5_runs(a)
    _assert_runs_drawn(fig, a)
    assert "T2" in fig.axes[0].title


def test_fig5_of_a_one_run_triangle_shows_the_example_and_says_so(qapp):
    # T1's strip is one run (t14 is acute, Remark 7 (1)): Fig. 5 was Fig. 4 without its labels
    a = analyze(preset("T1"), 0)
    assert len(a.strip.runs) == 1
    ex = analyze(Triangle.from_angles(*FIG5_EXAMPLE), 0)
    # the example turns as the paper's Fig. 5 does: its first run ends in an obtuse triangle
    assert len(ex.strip.runs) == 2 and ex.classes[ex.strip.runs[0].last].obtuse
    assert ex.strip.runs[0].last == 3  # t3, the paper's ΔDEF
    fig5 = fig5_runs(a)
    _assert_runs_drawn(fig5, ex)
    labels = [lab for lab, *_ in fig5.axes[0].legend]
    assert any(lab.startswith("T1's own strip is one run, t0 … t14") for lab in labels)
    fig4 = fig4_strip(a)
    assert len(_bands(fig4.axes[0])) == 1
    assert _paint(fig4) != _paint(fig5)


@pytest.mark.parametrize("name", ["T3", "T4", "needle"])
def test_fig4_and_fig5_are_never_the_same_picture(qapp, name):
    a = analyze(preset(name), 0)
    f4, f5 = fig4_strip(a), fig5_runs(a)
    assert len(_bands(f5.axes[0])) >= 2 and len(_bands(f4.axes[0])) == 1
    assert _paint(f4) != _paint(f5)


def test_fig5_of_many_runs_draws_the_first_and_the_last(qapp):
    # found by a random search: 6 runs in K = 8 classes, turning at t2, t3, t4, t5, t6
    a = analyze(Triangle.from_angles(179.3715, 180 - 179.3715 - 0.1743, 0.1743), 0)
    assert len(a.strip.runs) == 6 > MAX_RUN_BANDS
    fig = fig5_runs(a)
    _assert_runs_drawn(fig, a)
    assert any("not drawn" in lab for lab, *_ in fig.axes[0].legend)


# ------------------------------------------------------------------ keys outside the data

@pytest.mark.parametrize("name", ["T1", "T2"])
def test_fig7_key_hides_no_curve(qapp, name):
    a = analyze(preset(name), 0)
    fig = fig7_fractions(a)
    _paint(fig)
    ax = fig.axes[0]
    key, plot = ax.legend_rect, ax._plot_rect
    assert key is not None and not key.intersects(plot)
    # every point of every curve, and the cycle classes' approach to ½ at the right end, is seen
    rows = counts_table(a.orbit, 40)
    for j in range(a.K):
        for m, r in enumerate(rows):
            c = ax.to_px(m, (r[j] if j < len(r) else 0) / 4**m)
            assert plot.adjusted(-1, -1, 1, 1).contains(c) and not key.contains(c), (j, m)
    assert rows[40][a.K - 1] / 4**40 == pytest.approx(0.5, abs=0.01)


@pytest.mark.parametrize("name", ["T1", "T2", "needle"])
def test_every_figures_key_is_outside_its_plot(qapp, name):
    a = analyze(preset(name), 6)
    for fig_name, make in FIGURES.items():
        fig = make(a)
        _paint(fig)
        for ax in fig.axes:
            if ax.legend:
                assert ax.legend_rect is not None and not ax.legend_rect.intersects(ax._plot_rect), fig_name
                assert QtCore.QRectF(0, 0, fig.width, fig.height).contains(ax.legend_rect), fig_name


# ------------------------------------------------------------------ the set is written whole or not at all

SET = sorted([f"{n}.svg" for n in NAMES] + [f"table{k}.{e}" for k in (2, 3, 4, 5) for e in ("csv", "tex")])
GAMMA0 = {"145.455": "T1", "173.972": "T2"}


def _figures(out, *args, **kw):
    return [sys.executable, "-m", "fourtle", "figures", "-o", str(out), "--format", "svg", "--level", "0", *args]


def _which_set(folder) -> str:
    """The triangle of the complete set in ``folder``; fails on a missing file or on a mix."""
    assert sorted(os.listdir(folder)) == SET
    d = dict(zip(*csv.reader((folder / "table3.csv").read_text().splitlines())))
    name = GAMMA0[d["gamma0_deg"]]
    other = {"T1": "T2", "T2": "T1"}[name]
    for n in NAMES:
        text = (folder / f"{n}.svg").read_text(encoding="utf-8")
        assert name in text and other not in text, (n, name)
    assert f"of {name}" in (folder / "table2.tex").read_text()
    return name


ENV = {**os.environ, "QT_QPA_PLATFORM": "offscreen"}


def test_a_failing_figures_run_leaves_no_folder_and_an_old_set_whole(tmp_path):
    out = tmp_path / "figs"
    r = subprocess.run(_figures(out, "--vertices", "1", "1", "1", "1", "1", "1"), capture_output=True, text=True,
                       env=ENV, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert os.listdir(tmp_path) == []  # was: an empty folder figs
    deep = tmp_path / "a" / "b" / "figs"
    r = subprocess.run(_figures(deep, "--vertices", "0", "0", "1", "0", "2", "0"), capture_output=True, text=True, env=ENV,
                       timeout=120)
    assert r.returncode == 2 and os.listdir(tmp_path) == []
    assert subprocess.run(_figures(out, "--preset", "T1"), env=ENV, timeout=180, capture_output=True).returncode == 0
    before = {n: (out / n).read_bytes() for n in os.listdir(out)}
    r = subprocess.run(_figures(out, "--vertices", "1", "1", "1", "1", "1", "1"), capture_output=True, env=ENV,
                       timeout=120)
    assert r.returncode == 2 and {n: (out / n).read_bytes() for n in os.listdir(out)} == before
    # a folder that holds anything else is refused, untouched
    (out / "notes.txt").write_text("mine")
    r = subprocess.run(_figures(out, "--preset", "T2"), capture_output=True, text=True, env=ENV, timeout=120)
    assert r.returncode == 2 and "notes.txt" in r.stderr and r.stderr.count("\n") == 1
    assert (out / "notes.txt").read_text() == "mine" and _which_set_with(out, "notes.txt") == "T1"


def _which_set_with(folder, extra):
    (folder / extra).rename(folder.parent / extra)
    try:
        return _which_set(folder)
    finally:
        (folder.parent / extra).rename(folder / extra)


def test_a_failure_while_writing_keeps_the_old_set(qapp, tmp_path, monkeypatch):
    from fourtle.cli import main
    from fourtle.gui.figures import paper

    out = tmp_path / "figs"
    assert main(_figures(out, "--preset", "T1")[3:]) == 0
    before = {n: (out / n).read_bytes() for n in os.listdir(out)}

    def broken(a):
        raise OSError(28, "No space left on device")

    monkeypatch.setitem(paper.FIGURES, "fig11-evolution", broken)  # the last file: the tables are written
    assert main(_figures(out, "--preset", "T2")[3:]) == 2
    assert {n: (out / n).read_bytes() for n in os.listdir(out)} == before
    assert os.listdir(tmp_path) == ["figs"]  # no temporary folder left
    assert main(_figures(tmp_path / "new", "--preset", "T2")[3:]) == 2
    assert os.listdir(tmp_path) == ["figs"]


def test_kill_9_leaves_the_old_set_or_the_new_one(tmp_path):
    out = tmp_path / "figs"
    assert subprocess.run(_figures(out, "--preset", "T1"), env=ENV, timeout=180, capture_output=True).returncode == 0
    held = _which_set(out)
    outcomes = []
    # kill when the temporary folder holds k of the 13 files (13: while the set is fsynced and swapped)
    for k in (0, 3, 8, 11, 13):
        new = {"T1": "T2", "T2": "T1"}[held]
        proc = subprocess.Popen(_figures(out, "--preset", new), env=ENV, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 120
        while proc.poll() is None and time.monotonic() < deadline:
            # this run's own temporary folder (a killed run's stays until the next run's start)
            temps = [e for e in os.scandir(tmp_path) if f"fourtle-tmp-{proc.pid}-" in e.name and e.is_dir()]
            if temps and len(os.listdir(temps[0].path)) >= k:
                break
            time.sleep(0.002)
        proc.kill()  # SIGKILL: no cleanup of any kind
        proc.wait(timeout=60)
        now = _which_set(out)
        assert now in (held, new)
        outcomes.append((k, proc.returncode, now == new))
        held = now
    # most kills landed mid-write (the run had not finished): the old set stayed whole
    assert sum(1 for _, rc, _ in outcomes if rc == -9) >= 4, outcomes
    # the killed runs' temporary folders are removed by the next run
    assert subprocess.run(_figures(out, "--preset", "T2"), env=ENV, timeout=180, capture_output=True).returncode == 0
    assert sorted(os.listdir(tmp_path)) == ["figs"] and _which_set(out) == "T2"


@pytest.mark.parametrize("name", ["T1", "T2", "needle"])
def test_figs_10_and_11_label_each_point_beside_it_and_on_no_marker(qapp, name):
    from fourtle.gui.figures.paper import fig10_normalization, fig11_evolution

    a = analyze(preset(name), 0)
    for make in (fig10_normalization, fig11_evolution):
        fig = make(a)
        _paint(fig)
        for ax in fig.axes:  # Fig. 11: the region and, for T1 and the needle, the zoom on the orbit
            marks = ax._marks
            labels = [(t, r) for t, r in ax.labels if re.fullmatch(r"t\d+", t)]
            assert {"t0", f"t{a.K - 1}"} <= {t for t, _ in labels}, make.__name__
            for t, r in labels:
                assert not any(r.intersects(m) for m in marks), (make.__name__, t)
                own = ax.to_px(*a.apexes[int(t[1:])])
                # the point a reader gives the label to, the nearest marker, is its own
                nearest = min(marks, key=lambda m: (m.center().x() - r.center().x()) ** 2
                              + (m.center().y() - r.center().y()) ** 2)
                assert abs(nearest.center().x() - own.x()) < 0.5 and abs(nearest.center().y() - own.y()) < 0.5, t


@pytest.mark.parametrize("name,zoomed", [("T1", True), ("needle", True), ("T2", False)])
def test_fig11_zooms_on_an_orbit_that_fills_little_of_the_region(qapp, name, zoomed):
    from fourtle.gui.figures.paper import fig11_evolution

    a = analyze(preset(name), 0)
    fig = fig11_evolution(a)
    assert len(fig.axes) == (2 if zoomed else 1)
    if zoomed:
        _paint(fig)
        near = fig.axes[1]
        plot = near._plot_rect
        px = [near.to_px(x, y) for x, y in a.apexes]
        assert all(plot.contains(p) for p in px)
        xs, ys = [p.x() for p in px], [p.y() for p in px]
        # the orbit spans most of the zoom's plot in its long direction
        assert max(max(xs) - min(xs), max(ys) - min(ys)) > 0.7 * max(plot.width(), plot.height()) * 0.8
        # every class of T1 is labelled in the zoom (in the region 4 of 15 were)
        if name == "T1":
            assert {t for t, _ in near.labels} >= {f"t{j}" for j in range(a.K)}
