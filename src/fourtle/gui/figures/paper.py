"""The paper's figures for any triangle, drawn from an :class:`~fourtle.core.analysis.Analysis`.

* Fig. 4 (``fig4-strip``): the first run of the strip construction, between the lines r and s,
  with the segment ``cos β₀`` cut into ``φ₀`` pieces ``|AC| = sin α₀ / sin γ₀`` and the height
  ``sin β₀`` marked (Lemma 6).
* Fig. 5 (``fig5-runs``): where the pattern turns (Remark 7): each run in a band of its own, between
  its own lines; for a triangle whose strip is one run, the runs of :data:`FIG5_EXAMPLE`, said so.
* Fig. 7 (``fig7-fractions``): ``t_j^(m) / 4^m`` against the level ``m`` up to 40 whatever the
  window's level, with Corollary 11's limits.
* Fig. 10 (``fig10-normalization``): every class mapped onto the shared longest edge ``[0, 1]``,
  drawn as triangles.
* Fig. 11 (``fig11-evolution``): the apexes of the normalized classes in their region, in order, and
  a zoom on them where they fill little of it.

Only drawing happens here; every number comes from the analysis (and, for Fig. 7, the exact
counts of :mod:`fourtle.core.counts`).
"""

from __future__ import annotations

import math

import numpy as np

from ...core.counts import counts_table, limit_fractions
from ...core.shape_space import EQUILATERAL, boundary_curves
from .. import style
from .canvas import Axes, Figure

FIG7_LEVELS = 40
OBTUSE, NONOBTUSE = style.OBTUSE, style.NONOBTUSE
RUN_COLOURS = ("#444444", "#9467bd", "#17becf", "#bcbd22", "#8c564b")
#: classes labelled in the figures with many triangles: the first, the cycle and run starts
MAX_LABELS = 24


def _name(a) -> str:
    return a.triangle.name or "the triangle"


def _strip_axes(a, runs: range, title: str, annotate: bool) -> Axes:
    strip = a.strip
    ax = Axes(title=title, equal=True, axes_visible=False, inner_pad=24, legend_loc="below")
    tris = [t for t in strip.triangles if any(strip.runs[r].first <= t.index <= strip.runs[r].last for r in runs)]
    for t in tris:
        fill = OBTUSE if t.obtuse else NONOBTUSE
        ax.polygon(t.vertices, fill=fill, stroke=fill, width=1.0, alpha=90)
    for r in runs:
        run = strip.runs[r]
        o, d, n = (np.asarray(v) for v in (run.origin, run.direction, run.normal))
        verts = np.array([strip.triangles[k].vertices for k in range(run.first, run.last + 1)]).reshape(-1, 2)
        along = (verts - o) @ d
        t0, t1 = min(along.min(), 0.0), max(along.max(), run.projection)
        ext = 0.06 * (t1 - t0)
        colour = RUN_COLOURS[r % len(RUN_COLOURS)]
        for off, nm in ((0.0, "r"), (run.height, "s")):
            a0, b0 = o + n * off + d * (t0 - ext), o + n * off + d * (t1 + ext)
            ax.line([a0, b0], stroke=colour, width=1.2)
            lab = o + n * off + d * (t0 - ext)
            ax.text(lab[0], lab[1], f"{nm}{'' if r == 0 else r + 1}", color=colour, size=10, bold=True,
                    anchor=(1.2, 0.5))
        end = o + d * run.projection
        ax.line([o, end], stroke="#d62728", width=2.5)
        k = np.arange(int(math.floor(run.phi + 1e-12)) + 1)
        h = 0.035 * max(run.height, run.projection) * n
        for m in np.vstack([o + np.outer(k * run.base, d), end]):
            ax.line([m - h, m + h], stroke="#d62728", width=1.5)
        if annotate:
            mid = o + d * run.projection / 2 - 2.5 * h
            ax.text(mid[0], mid[1], f"cos β₀ = {run.projection:.4f} = φ₀·|AC|, φ₀ = {run.phi:.4f}",
                    color="#d62728", size=9, anchor=(0.5, 0.0), background=True)
            first = o + d * (run.base / 2) + 1.2 * h
            ax.text(first[0], first[1], f"|AC| = sin α₀/sin γ₀ = {run.base:.4f}", size=8.5,
                    anchor=(0.0, 1.0), background=True)
            # the height between r and s, at the far end of the run
            foot = o + d * (t1 + ext * 0.5)
            ax.line([foot, foot + n * run.height], stroke="#000000", width=1.0, dash=True)
            lab = foot + n * run.height / 2
            ax.text(lab[0], lab[1], f"sin β₀ = {run.height:.4f} ", size=8.5, anchor=(1.0, 0.5), background=True)
        elif r > 0:
            c = np.mean(strip.triangles[run.first].vertices, axis=0)
            ax.text(c[0], c[1], f"new run at t{run.first}", color=colour, size=8.5, anchor=(0.5, 1.4),
                    background=True)
    marked = sorted({tris[0].index, tris[-1].index} | {strip.runs[r].first for r in runs})
    for j in marked[:MAX_LABELS]:
        c = np.mean(strip.triangles[j].vertices, axis=0)
        ax.text(c[0], c[1], f"t{j}", size=8.5, background=True, optional=j != 0)
    ax.add_legend("obtuse", fill=OBTUSE, stroke=OBTUSE)
    ax.add_legend("non-obtuse", fill=NONOBTUSE, stroke=NONOBTUSE)
    ax.add_legend("cos β₀ in pieces |AC|", stroke="#d62728", width=2.5)
    return ax


def fig4_strip(a) -> Figure:
    """Fig. 4: the first run between r and s, annotated as Lemma 6 reads it."""
    run = a.strip.runs[0]
    ax = _strip_axes(a, range(1), f"Fig. 4 — strip construction of {_name(a)}: t{run.first} … t{run.last} "
                     "between r and s", annotate=True)
    return Figure([ax], 900, 520, crop=True)


#: a triangle whose strip turns as the paper's Fig. 5 draws it (Remark 7 (2)): its first run
#: t0 … t3 ends in t3, obtuse (129.3°) at a vertex that is not its last, and t3 starts a second run
#: between new lines.  None of T1–T4 turns that way, so Fig. 5 of a one-run triangle shows this one.
FIG5_EXAMPLE = (173.5, 5.0, 1.5)
#: runs drawn in Fig. 5, one band each: the first ones and the last
MAX_RUN_BANDS = 4


def fig5_runs(a, example=None) -> Figure:
    """Fig. 5: where the pattern turns (Remark 7), every run in its own band between its own lines.

    Each run is turned so its lines r and s are horizontal and drawn at one common scale; the
    triangle a run ends on starts the next run, and is outlined in both bands.  A triangle whose
    strip is one run (T1: its last triangle t14 is not obtuse, Remark 7 (1)) has no turn to show:
    its Fig. 5 draws the runs of ``example`` (default :data:`FIG5_EXAMPLE`) and says so.
    """
    runs = a.strip.runs
    if len(runs) > 1:
        title = f"Fig. 5 — {_name(a)}: {len(a.strip.triangles)} triangles in {len(runs)} runs, one band each"
        return _runs_figure(a, title)
    if example is None:
        from ...core.analysis import analyze
        from ...core.triangle import Triangle

        example = analyze(Triangle.from_angles(*FIG5_EXAMPLE), 0)
    last = runs[0].last
    kind = "obtuse" if a.classes[last].obtuse else "not obtuse"
    g, b, al = example.triangle.angles_deg
    title = (f"Fig. 5 — where the pattern turns (Remark 7), for the triangle ({g:.1f}°, {b:.1f}°, {al:.1f}°): "
             f"{len(example.strip.runs)} runs")
    note = f"{_name(a)}'s own strip is one run, t{runs[0].first} … t{last} (Fig. 4); t{last} is {kind}: it never turns"
    return _runs_figure(example, title, note)


def run_bands(n: int, most: int = MAX_RUN_BANDS) -> list[int]:
    """The runs drawn of ``n``: all of them, or the first ``most - 1`` and the last."""
    return list(range(n)) if n <= most else list(range(most - 1)) + [n - 1]


def _in_run_frame(run, pts) -> np.ndarray:
    """Points in the run's frame: x along its lines from its origin, y from r towards s."""
    o, d, n = (np.asarray(v) for v in (run.origin, run.direction, run.normal))
    rel = np.asarray(pts, np.float64) - o
    return np.column_stack([rel @ d, rel @ n])


def _runs_figure(a, title: str, note: str | None = None) -> Figure:
    strip = a.strip
    runs = strip.runs
    shown = run_bands(len(runs))
    frames = []
    for k in shown:
        run = runs[k]
        tris = [_in_run_frame(run, strip.triangles[j].vertices) for j in range(run.first, run.last + 1)]
        xs = np.concatenate([t[:, 0] for t in tris] + [np.array([0.0, run.projection])])
        frames.append((k, run, tris, float(xs.min()), float(xs.max())))
    width = max(x1 for *_, x1 in frames) - min(x0 for *_, x0, _ in frames)
    unit = width / 780  # data units per pixel, roughly: the bands' gaps are pixels
    ax = Axes(title=title, equal=True, axes_visible=False, inner_pad=22, legend_loc="below")
    left = min(x0 for *_, x0, _ in frames) - 40 * unit
    y = 0.0
    for band, (k, run, tris, x0, x1) in enumerate(frames):
        y -= run.height
        _run_band(ax, a, k, run, tris, x0, x1, y, unit, left, band)
        y -= 46 * unit
    ax.add_legend("obtuse", fill=OBTUSE, stroke=OBTUSE)
    ax.add_legend("non-obtuse", fill=NONOBTUSE, stroke=NONOBTUSE)
    ax.add_legend("the turn: ends one run, starts the next", stroke="#000000", width=2.2)
    ax.add_legend("cos β of the run in pieces of its shortest edge", stroke="#d62728", width=2.0)
    ax.add_legend("each run turned so that its lines are horizontal, all at one scale", stroke=None)
    if len(shown) < len(runs):
        ax.add_legend(f"(runs {MAX_RUN_BANDS} … {len(runs) - 1} not drawn)", stroke=None)
    if note:
        ax.add_legend(note, stroke=None)
    return Figure([ax], 900, 480, crop=True)


def _run_band(ax, a, k, run, tris, x0, x1, y, unit, left, band) -> None:
    """Run ``k`` between y (its line r) and y + height (its line s)."""
    def at(pts):
        return [(px, py + y) for px, py in pts]

    colour = RUN_COLOURS[k % len(RUN_COLOURS)]
    ends = run.last < len(a.strip.triangles) - 1 or k < len(a.strip.runs) - 1
    for j, t in zip(range(run.first, run.last + 1), tris):
        fill = OBTUSE if a.classes[j].obtuse else NONOBTUSE
        ax.polygon(at(t), fill=fill, stroke=fill, width=1.0, alpha=90)
    turns = ([0] if k > 0 else []) + ([len(tris) - 1] if ends else [])
    for i in turns:
        ax.polygon(at(tris[i]), fill=None, stroke="#000000", width=2.2)
    ext = 14 * unit
    names = ("r", "s") if k == 0 else (f"r{k + 1}", f"s{k + 1}")
    for off, nm in zip((0.0, run.height), names):
        ax.line([(x0 - ext, y + off), (x1 + ext, y + off)], stroke=colour, width=1.2)
        ax.text(x0 - ext, y + off, nm, color=colour, size=10, bold=True, anchor=(1.2, 0.5))
    ax.line([(0.0, y), (run.projection, y)], stroke="#d62728", width=2.0)
    h = 4 * unit
    n_pieces = int(math.floor(run.phi + 1e-12)) if math.isfinite(run.phi) else 0
    for m in [i * run.base for i in range(min(n_pieces, 400) + 1)] + [run.projection]:
        ax.line([(m, y - h), (m, y + h)], stroke="#d62728", width=1.2)
    for i in sorted(set([0, len(tris) - 1] + turns)):
        c = np.mean(tris[i], axis=0)
        ax.text(c[0], c[1] + y, f"t{run.first + i}", size=8.5, background=True, optional=i not in turns)
    last = run.last
    if k < len(a.strip.runs) - 1:
        how = f"t{last} {'obtuse' if a.classes[last].obtuse else 'not obtuse'}: the pattern turns, a new run starts from it"
    else:
        how = f"then t{a.K} = t{a.cycle_start}: the orbit repeats"
    ax.text(left, y + run.height + 6 * unit, f"({chr(97 + band)}) run {k + 1}: t{run.first} … t{last} between "
            f"{names[0]} and {names[1]}, φ = {run.phi:.3f}; {how}", size=9, anchor=(0.0, 1.0))


def fig7_fractions(a, levels: int = FIG7_LEVELS) -> Figure:
    """Fig. 7: the fraction of each class per level, to ``levels``, with Corollary 11's limits."""
    rows = counts_table(a.orbit, levels)
    K = a.K
    ax = Axes(title=f"Fig. 7 — fractions t_j^(m) / 4^m of {_name(a)} (K = {K})", xlabel="level m",
              ylabel="fraction of the 4^m triangles", integer_x=True, xlim=(0, len(rows) - 1), ylim=(0, 1.02))
    shown = list(range(K)) if K <= 20 else sorted({0, 1, 2, K - 3, K - 2, K - 1} & set(range(K)))
    for j in shown:
        ys = [(r[j] if j < len(r) else 0) / 4**m for m, r in enumerate(rows)]
        col = style.class_color(j).name()
        ax.line(list(zip(range(len(rows)), ys)), stroke=col, width=1.8)
        ax.add_legend(f"t{j}", stroke=col, width=2)
    for lim in sorted(set(limit_fractions(a.orbit))):
        if lim > 0:
            ax.hline(lim, stroke="#555555", dash=True)
    ax.add_legend("Cor. 11 limit", stroke="#555555", dash=True, width=1)
    if K > 20:
        ax.add_legend(f"({K - len(shown)} classes not drawn)", stroke=None)
    ax.legend_loc = "outside right"  # the curves converge to ½ at the right: the key must not hide them
    return Figure([ax], 820, 480)


def fig10_normalization(a) -> Figure:
    """Fig. 10: every class as a triangle on the shared longest edge [0, 1]."""
    ax = Axes(title=f"Fig. 10 — the {a.K} classes of {_name(a)} on the shared longest edge [0, 1]",
              xlabel="Re z", ylabel="Im z", equal=True, equal_anchor="bottom")
    pts = a.apexes
    for j, (x, y) in enumerate(pts):
        col = style.class_color(j).name()
        ax.polygon([(0, 0), (1, 0), (x, y)], fill=None, stroke=col, width=1.3)
    ax.points(pts, fill="#000000", size=4)
    for j in _labelled(a):
        x, y = pts[j]
        ax.text(x, y, f"t{j}", size=8.5, anchor=(-0.1, 1.0), background=True, optional=j not in (0, a.K - 1),
                around=True)
    ax.line([(0, 0), (1, 0)], stroke="#000000", width=2)
    return Figure([ax], 960, 420, crop=True)


def fig11_evolution(a) -> Figure:
    """Fig. 11: the apexes in the normalized region, joined in orbit order; when the orbit fills
    little of the region (T1's lies within 0.06 × 0.08 of it), a zoom on it beside, framed in both."""
    region = _evolution_axes(a, f"Fig. 11 — normalized evolution of {_name(a)}", (-0.02, 0.55), (-0.02, 0.9))
    region.add_legend("|z − 1| = 1, Re z = 1/2", stroke="#000000")
    region.add_legend("|z − 1/2| = 1/2 (right angle)", stroke="#d62728")
    region.add_legend("orbit t0 → t1 → …", stroke="#777777")
    region.add_legend("equilateral 1/2 + i√3/2", fill="#ffd700", stroke="#000000")
    region.legend_loc = "below"
    zoom = _zoom_box(a.apexes)
    if zoom is None:
        return Figure([region], 640, 720, crop=True)
    (x0, x1), (y0, y1) = zoom
    region.line([(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)], stroke="#555555", width=1.0, dash=True)
    region.add_legend("the zoom on the right", stroke="#555555", dash=True, width=1)
    near = _evolution_axes(a, f"zoom on the orbit, ×{0.57 / (x1 - x0):.0f}", zoom[0], zoom[1])
    return Figure([region, near], 1120, 760)


def _zoom_box(pts) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """Limits around the apexes when they span under a quarter of the region both ways, else None."""
    pts = np.asarray(pts, np.float64)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    size = np.maximum(hi - lo, 1e-12)
    if size[0] > 0.25 * 0.57 or size[1] > 0.25 * 0.92:
        return None
    pad = 0.08 * size.max()
    return (float(lo[0] - pad), float(hi[0] + pad)), (float(lo[1] - pad), float(hi[1] + pad))


def _evolution_axes(a, title: str, xlim, ylim) -> Axes:
    ax = Axes(title=title, xlabel="Re z", ylabel="Im z", equal=True, xlim=xlim, ylim=ylim)
    curves = boundary_curves()
    for key in ("outer_arc", "symmetry_line", "base"):
        ax.line(curves[key], stroke="#000000", width=1.3)
    ax.line(curves["right_circle"], stroke="#d62728", width=1.3)
    pts = a.apexes
    ax.line(pts, stroke="#777777", width=1.0)
    for j, (x, y) in enumerate(pts):
        ax.points([(x, y)], fill=style.class_color(j).name(), size=6)
    for j in _labelled(a):
        x, y = pts[j]
        ax.text(x, y, f"t{j}", size=8, anchor=(-0.15, 1.0), optional=j not in (0, a.K - 1), around=True)
    ax.points([EQUILATERAL], fill="#ffd700", size=9)
    return ax


def _labelled(a) -> list[int]:
    """Classes to label, the first and the last first (the others give way where they crowd)."""
    K = a.K
    rest = range(K) if K <= 16 else sorted(set(range(0, K, max(1, K // MAX_LABELS))) | {a.cycle_start})
    return [0, K - 1] + [j for j in rest if j not in (0, K - 1)] if K > 1 else [0]


FIGURES = {
    "fig4-strip": fig4_strip,
    "fig5-runs": fig5_runs,
    "fig7-fractions": fig7_fractions,
    "fig10-normalization": fig10_normalization,
    "fig11-evolution": fig11_evolution,
}
