"""The Mesh workspace: a triangulation from a file, every element coloured by what 4T-LE does to
it, the level's exact statistics, and a click that makes an element the document's triangle.

What is drawn comes from :func:`fourtle.core.mesh_analysis.analyze_mesh` (one report per mesh,
the per-element values from it), its statistics at level ``m`` and over the levels, and
:func:`fourtle.core.mesh_refine.refine_trimesh` for the refined mesh when it has at most
:data:`FACE_BUDGET` faces; beyond that the level-0 mesh is drawn and the level is statistics
only.  Reading, analysing and refining run in the frame's worker (:mod:`..worker`): the view
shows a progress bar with a Cancel button, and a job that ends late or was cancelled changes
nothing.

Drawing up to :data:`IMAGE_FACES` faces: one ``QPainterPath`` per colour bin (:data:`N_BINS` of
them), built once per mesh and colour mode, with no outlines above :data:`OUTLINE_MAX` elements.
More faces (a 1 M-element mesh) are drawn as a picture, level of detail (:class:`FacesItem`): each
pixel the colour of the face at its centre, rendered by :func:`rasterize` in a worker thread for the
whole mesh at the view's resolution and again for the region in view once zoomed in past it, with
the outlines of the faces at least :data:`OUTLINE_MIN_PX` wide; the caption says so.  A click finds
its element through an :class:`ElementGrid` of the elements' boxes (made in the worker with the
mesh): the same element a test of every element finds.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyqtgraph as pg
import shiboken6
from PySide6 import QtCore, QtGui, QtWidgets

from ...core import marking, rivara
from ...core.mesh_analysis import MAX_MESH_LEVEL, analyze_mesh
from ...core.triangle import Triangle
from ...io.indicator import read_indicator
from ...io.mesh_read import from_local, grouped, read_mesh
from .. import style
from ..items import Caption, equal_aspect_plot, plain_plot, safe_range
from ..worker import BackgroundJob, while_alive
from ..certificate_panel import CERT_BAR_LABELS, CERT_KEYS, CERT_MODES, CertificatePanel

#: most faces of a refined mesh the workspace draws (the level's statistics are exact at any level)
FACE_BUDGET = 1_000_000
#: colour bins of a continuous quantity (one path each)
N_BINS = style.MESH_BINS
#: element outlines are kept up to this many faces (drawn only where elements are wide enough)
OUTLINE_MAX = 200_000
#: outlines are drawn when a typical element (square root of twice its area) is this wide on screen
OUTLINE_MIN_PX = 7
#: a mesh of more faces than this is drawn as a picture (level of detail): each pixel the colour of
#: the face at its centre, rendered in a worker thread for the region in view; up to it, as paths
#: (~1.5 µs a face a paint: 50 000 paint in ~75 ms, a million took a second)
IMAGE_FACES = 50_000
#: the picture of the whole mesh has at most this many pixels on its longer side ...
BASE_PX = 1600
#: ... and the region in view is rendered again at the screen's resolution when the view shows a
#: picture magnified more than this (zoomed in), with this margin round it (a share of the view per side)
MAGNIFY = 1.25
VIEW_MARGIN = 0.15
#: the least size of a mesh plot (fourtle's and scikit-fem's beside it) and of a statistics plot,
#: so that at 1280x800 the comparison is two meshes, not two stamps
MESH_PLOT_MIN = (270, 180)  # its title, axis and colour bar need ~270 px
STATS_PLOT_MIN = (140, 120)
#: the step table shows at least this many rows
STEP_ROWS_MIN = 6
#: the levels of the worst/mean smallest angle plot
SERIES_LEVELS = tuple(range(0, 41)) + (60, 100, 200, 500, 1000)
#: the slider's levels 0 … SLIDER_LEVELS; its last position is the limit (higher levels are typed)
SLIDER_LEVELS = 12
#: the level box's value that stands for the limit (one above the highest level)
LIMIT_LEVEL = MAX_MESH_LEVEL + 1

#: (key, combo text, caption text) of the colour modes; the first, the smallest angle at the level
#: shown, is the default: the others say what an element's orbit does and do not change with it
MODES = (
    ("alpha_now_deg", "Smallest angle at this level", "the smallest angle at the level shown (°)"),
    ("alpha_limit_deg", "Smallest angle in the limit", "the smallest angle of its descendants in the limit (°)"),
    ("alpha_min_deg", "Smallest angle ever", "the smallest angle any descendant will have (°)"),
    ("improvement", "Improvement (limit / now)", "smallest angle in the limit / smallest angle now"),
    ("K", "K (dissimilar classes)", "K, the number of dissimilar classes of its orbit"),
    ("ending_case", "Ending case", "how its orbit ends (SPEC §4)"),
)
_BAR_LABELS = {"alpha_limit_deg": "limit (°)", "alpha_now_deg": "now (°)", "alpha_min_deg": "ever (°)",
               "improvement": "limit / now", "K": "K", **CERT_BAR_LABELS}


def level_name(level: int | None) -> str:
    """``"level 3"``, or ``"the limit"`` for ``None``."""
    return "the limit" if level is None else f"level {level}"


def bar_label(mode: str, level: int | None) -> str:
    """The colour bar's label: the smallest angle names its level."""
    if mode != "alpha_now_deg":
        return _BAR_LABELS[mode]
    return "smallest angle, limit (°)" if level is None else f"smallest angle, level {level} (°)"


def mode_text(mode: str, level: int | None, per_face: bool) -> str:
    """What colours an element (the caption's words), for the level shown."""
    if mode != "alpha_now_deg" or level == 0:
        return dict((k, t) for k, _, t in MODES + CERT_MODES + (ORIGIN_MODE,))[mode]
    if per_face:
        return f"each level-{level} face's own smallest angle (°)"
    if level is None:
        return "the smallest angle its descendants ever reach (°)"
    return f"the worst smallest angle of its level-{level} descendants, from the counts (°)"


def element_values(report, mode: str, level: int | None) -> np.ndarray:
    """One value per element of ``report`` for colour ``mode`` at ``level`` (``None``: the limit):
    the smallest angle of its descendants at that level (:meth:`MeshReport.smallest_at_level`),
    else what its orbit does (the same at every level)."""
    if mode == "alpha_now_deg":
        return report.smallest_at_level(level)
    return report.per_element(mode)


def face_values(report, mode: str, refined) -> np.ndarray:
    """One value per face of ``refined`` (a uniform refinement of ``report``'s mesh): a face's own
    smallest angle (its class of its element's orbit), else its element's value."""
    if mode == "alpha_now_deg":
        return report.class_smallest_deg(refined.element, refined.cls)
    return report.per_element(mode)[np.asarray(refined.element)]


@dataclass
class Colouring:
    """What one mesh plot draws: faces, a value per face (``None`` for categories) and the
    element outlines; ``per_face`` when the values are the refined faces' own."""

    points: np.ndarray
    triangles: np.ndarray
    values: np.ndarray | None
    per_face: bool
    outlines: tuple | None


def colouring(mesh, report, mode: str, level: int | None, refined=None) -> Colouring:
    """The faces drawn for ``mesh`` at ``level``: the refined faces (``refined``, within the face
    budget) with their own values, else the level-0 elements with their level values."""
    pts, tri = np.asarray(mesh.points)[:, :2], np.asarray(mesh.triangles)
    if refined is not None:
        faces, fpts = np.asarray(refined.triangles), np.asarray(refined.points)[:, :2]
        values = face_values(report, mode, refined) if mode not in ("ending_case", ORIGIN_MODE[0]) else None
        # the level-0 elements outlined over their faces: the faces show by their colours
        outlines = (pts, tri) if len(tri) <= OUTLINE_MAX else None
        return Colouring(fpts, faces, values, mode == "alpha_now_deg", outlines)
    values = element_values(report, mode, level) if mode not in ("ending_case", ORIGIN_MODE[0]) else None
    return Colouring(pts, tri, values, False, (pts, tri) if len(tri) <= OUTLINE_MAX else None)


def cert_colouring(mesh, per, refined=None) -> Colouring:
    """The faces drawn in a certificate colour mode: ``per`` (one value per element of ``mesh``,
    ``None`` while the certificate is computed) on the elements, or on the refined faces of each."""
    pts, tri = np.asarray(mesh.points)[:, :2], np.asarray(mesh.triangles)
    outlines = (pts, tri) if len(tri) <= OUTLINE_MAX else None
    if refined is not None:
        values = None if per is None else np.asarray(per, dtype=np.float64)[np.asarray(refined.element)]
        return Colouring(np.asarray(refined.points)[:, :2], np.asarray(refined.triangles), values, False, outlines)
    return Colouring(pts, tri, None if per is None else np.asarray(per, dtype=np.float64), False, outlines)
#: the colour modes of integer values (each integer a colour of its own)
INTEGER_MODES = ("K", "cert_classes")
#: the colour modes whose faces :func:`colouring` computes (the others: the certificate's)
COLOURINGS = tuple(k for k, _, _ in MODES) + ("origin",)
_CMAP = pg.colormap.get("viridis")
_LEVEL0, _LEVELM, _LIMIT = style.MESH_LEVEL0, style.MESH_LEVELM, style.MESH_LIMIT


# ================================================================================ data
ending_case_name = style.ending_case_name


def _refine(mesh, m: int, report):
    from ...core import mesh_refine

    return mesh_refine.refine_trimesh(mesh, m, report=report)


def can_refine() -> bool:
    try:
        from ...core import mesh_refine  # noqa: F401
    except ImportError:
        return False
    return hasattr(mesh_refine, "refine_trimesh")


#: (key, text) of the marking criteria of the local refinement; each evaluated on the mesh of its step
CRITERIA = (
    ("angle", "Smallest angle below θ"),
    ("circle", "Inside a circle (x, y, r)"),
    ("box", "Inside a box (x0, y0, x1, y1)"),
    ("point", "Within a distance of a point (x, y, d)"),
    ("field", "Indicator: a cell-data field of the mesh file"),
    ("file", "Indicator: a .npy / .csv file"),
)
#: the numbers each criterion's form asks for: (label, default)
CRITERION_FIELDS = {
    "angle": (("θ (°)", "25"),),
    "circle": (("x", "0"), ("y", "0"), ("r", "0.3")),
    "box": (("x0", "-0.25"), ("y0", "-0.25"), ("x1", "0.25"), ("y1", "0.25")),
    "point": (("x", "0"), ("y", "0"), ("d", "0.1")),
}
#: the "where from" colour mode, offered once a local refinement step has been made
ORIGIN_MODE = ("origin", "Where from (kept / marked / propagation)",
               "where the last step made it: kept, refined as marked, or cut by the propagation")
_ORIGIN_COLOURS = ("#c8c8c8", "#D55E00", "#0072B2")
_STEP_COLOURS = {"elements": "#0072B2", "distinct_shapes": "#009E73", "from_marked": "#D55E00",
                 "from_propagation": "#CC79A7", "smallest_angle_deg": "#000000"}


def skfem_available() -> bool:
    """Whether scikit-fem is installed, found without importing it: importing it (and scipy)
    took 0.6 s of every launch, for a comparison made only when a user asks for it."""
    import importlib.util

    try:
        return importlib.util.find_spec("skfem") is not None
    except (ImportError, ValueError):
        return False


def _mesh_plot(name: str):
    """A plot of a mesh's faces, true to aspect, with a colour bar at its right: the workspace's
    and scikit-fem's beside it.  Returns the widget, its PlotItem, ViewBox, FacesItem and bar."""
    plot, pi, vb = equal_aspect_plot(cache=False)
    plot.setObjectName(name)
    plot.setMinimumSize(*MESH_PLOT_MIN)
    faces = FacesItem()
    vb.addItem(faces)
    bar = pg.ColorBarItem(values=(0, 1), colorMap=_CMAP, interactive=False, colorMapMenu=False, width=14)
    pi.layout.addItem(bar, 2, 5)
    pi.layout.setColumnFixedWidth(4, 5)
    return plot, pi, vb, faces, bar


def cell_fields(path) -> list[str]:
    """The cell-data fields of a mesh file that can be indicators (not gmsh's or VTK's own)."""
    import contextlib
    import io
    import warnings

    import meshio

    if not path:
        return []
    said = io.StringIO()
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            warnings.simplefilter("ignore")
            m = meshio.read(os.fspath(path))
    except (Exception, SystemExit):  # noqa: BLE001 - the mesh was read already; no fields then
        return []
    return sorted(k for k in m.cell_data if not k.startswith(("gmsh:", "vtk")))


def criterion_mask(spec: dict, points, triangles, smallest_deg, initial) -> np.ndarray:
    """The elements a criterion marks on a mesh (``smallest_deg()`` its smallest angles,
    ``initial[e]`` the element of the opened mesh that ``e`` lies in): :mod:`fourtle.core.marking`."""
    kind = spec["kind"]
    if kind == "angle":
        return marking.angle_below(smallest_deg(), spec["deg"])
    if kind in ("circle", "point"):
        return marking.near_point(points, triangles, *spec["numbers"])
    if kind == "box":
        return marking.in_box(points, triangles, *spec["numbers"])
    values = np.asarray(spec["values"])[np.asarray(initial)]
    return marking.by_indicator(values, threshold=spec.get("threshold"), fraction=spec.get("fraction"))


def describe(spec: dict) -> str:
    kind = spec["kind"]
    if kind == "angle":
        return f"smallest angle below {spec['deg']:g}°"
    if kind == "circle":
        return "inside the circle ({:g}, {:g}), r = {:g}".format(*spec["numbers"])
    if kind == "point":
        return "within {2:g} of ({0:g}, {1:g})".format(*spec["numbers"])
    if kind == "box":
        return "inside the box [{:g}, {:g}] × [{:g}, {:g}]".format(*(spec["numbers"][i] for i in (0, 2, 1, 3)))
    how = (f"worst {spec['fraction']:.0%}" if spec.get("fraction") is not None else f"above {spec['threshold']:g}")
    return f"indicator {spec['source']}, {how}"


def locate(points, triangles, xy) -> np.ndarray:
    """The triangle holding each point of ``xy (N, 2)`` (points inside the mesh: the centroids of
    scikit-fem's elements): scikit-fem's own element finder, the library this comparison needs
    anyway (matplotlib is not a dependency of the window)."""
    import skfem

    m = skfem.MeshTri(np.ascontiguousarray(points[:, :2].T), np.ascontiguousarray(triangles.T))
    return np.asarray(m.element_finder()(xy[:, 0].copy(), xy[:, 1].copy()), dtype=np.int64)


@dataclass
class Alternative:
    """scikit-fem's red-green-blue refinement (``MeshTri.refined(marked)``) of the same marking
    sequence: its mesh after each step and a row of statistics per step."""

    meshes: list
    rows: list
    angles: np.ndarray  # the smallest angle of each element of the last mesh
    mesh: Any = None  # the last mesh as a TriMesh (exact triples) and its report: the colour modes of
    report: Any = None  # fourtle's own mesh, the same quantity on both sides
    refined: Any = None  # its uniform refinement at the level shown, within the face budget


def _alt_local(m):
    from types import SimpleNamespace

    return rivara.from_trimesh(SimpleNamespace(points=np.asarray(m.p.T), triangles=np.asarray(m.t.T)))


def _alt_row(m, step: int, marked: int) -> tuple[dict, np.ndarray]:
    lm = _alt_local(m)
    st = rivara.stats(lm)
    row = {"step": step, "elements": st.elements, "marked": marked, "from_marked": None, "from_propagation": None,
           "smallest_angle_deg": st.smallest_angle_deg, "distinct_shapes": st.distinct_shapes}
    return row, rivara.smallest_angles_deg(lm)


def _alt_analysis(m) -> tuple[Any, Any]:
    """scikit-fem's mesh as a TriMesh and its exact report (level 0)."""
    mesh = from_local(_alt_local(m), path="scikit-fem")
    return mesh, analyze_mesh(mesh, 0)


def alternative_marks(recipe, m, ours, base) -> np.ndarray:
    """The marking ``recipe`` of one step (criteria and hand marks, in order) on scikit-fem's mesh
    ``m``: each criterion evaluated on ``m``; for hand marks, its elements whose centroids lie in
    the hand-marked elements of ``ours`` (our mesh of that step)."""
    p, t = np.asarray(m.p.T), np.asarray(m.t.T)
    cent = p[t].mean(axis=1)
    mask = np.zeros(t.shape[0], bool)
    initial = in_ours = None
    for kind, payload in recipe:
        if kind == "criterion":
            if payload["kind"] in ("field", "file") and initial is None:
                initial = locate(base.points[:, :2], base.triangles, cent)
            mask |= criterion_mask(payload, p, t, lambda: _alt_row(m, 0, 0)[1], initial)
            continue
        if in_ours is None:
            in_ours = locate(ours.points(), ours.triangles, cent)
        hit = np.isin(in_ours, np.asarray(payload, dtype=np.int64))
        if kind == "hand_add":
            mask |= hit
        else:  # "hand_toggle"
            mask ^= hit
    return mask


def run_alternative(state, prev: Alternative | None = None, cancel=lambda: False) -> Alternative | None:
    """scikit-fem's RGB refinement through the marking recipes of ``state``'s steps (continuing
    ``prev`` when it holds all steps but the last)."""
    from skfem import MeshTri

    n = len(state.recipes)
    if prev is not None and len(prev.meshes) == n:
        meshes, rows, angles = list(prev.meshes), list(prev.rows), prev.angles
    else:
        base = state.base
        m0 = MeshTri(np.ascontiguousarray(base.points[:, :2].T), np.ascontiguousarray(base.triangles.T))
        row, angles = _alt_row(m0, 0, 0)
        meshes, rows = [m0], [row]
    for k in range(len(meshes) - 1, n):
        if cancel():
            return None
        m = meshes[-1]
        mask = alternative_marks(state.recipes[k], m, state.locals_[k], state.base)
        m2 = m.refined(np.flatnonzero(mask)) if mask.any() else m
        row, angles = _alt_row(m2, k + 1, int(mask.sum()))
        meshes.append(m2)
        rows.append(row)
    if cancel():
        return None
    return Alternative(meshes, rows, angles, *_alt_analysis(meshes[-1]))


@dataclass(eq=False)
class MeshState:
    """What the workspace shows of one mesh after some local refinement steps: one undo step
    swaps one state for another (identity matters, so no ``__eq__``)."""

    session: int
    base: Any  # the TriMesh opened
    local: Any  # rivara.LocalMesh now
    mesh: Any  # the TriMesh drawn and analysed (``base`` before any step)
    report: Any
    series: dict | None
    initial: np.ndarray  # the element of ``base`` each element lies in
    rows: list  # StepStats.as_dict() of step 0 … now
    recipes: list = field(default_factory=list)  # the marking of each step made
    locals_: list = field(default_factory=list)  # our mesh before each step
    fields: list = field(default_factory=list)  # the cell-data fields of the file
    alt: Alternative | None = None
    marks: list = field(default_factory=list)  # the element ids marked at each step (a session keeps them)
    grid: Any = None  # an ElementGrid of ``mesh`` (picking; the picture of a large mesh), made in the worker
    # the open job's level-0 statistics and colours of the mode shown, ``(stats, (mode, colouring,
    # binned))``: handed to :meth:`MeshWorkspace._apply_state` once (then None)
    opened: Any = None

    @property
    def step(self) -> int:
        return len(self.recipes)


def _replay_step(before: MeshState, k: int, ids: np.ndarray, levels) -> MeshState:
    """Step ``k`` of a session again: the elements ``ids`` of ``before`` refined as
    :meth:`MeshWorkspace.refine_marked` refines them (scikit-fem's comparison gets them as hand marks)."""
    from ...core.errors import FourtleError

    n = before.mesh.n_elements
    if ids.size == 0 or ids.min() < 0 or ids.max() >= n:
        raise FourtleError(f"The session's local refinement step {k + 1} marks element {int(ids.max())}, but the "
                           f"mesh has {n} elements at that step: was the mesh file changed since?")
    mask = np.zeros(n, bool)
    mask[ids] = True
    local, info = rivara.refine_step(before.local, mask)
    mesh = from_local(local, path=before.base.path)
    report = analyze_mesh(mesh, 0)
    return MeshState(before.session, before.base, local, mesh, report, report.level_series(list(levels)),
                     np.asarray(before.initial)[local.parent], before.rows + [rivara.stats(local, info).as_dict()],
                     before.recipes + [[("hand_add", ids)]], before.locals_ + [before.local], before.fields,
                     marks=before.marks + [ids])


class _StepCommand(QtGui.QUndoCommand):
    """One local refinement step of the workspace, on the window's undo stack."""

    def __init__(self, ws: "MeshWorkspace", before: MeshState, after: MeshState, text: str):
        super().__init__(text)
        self.ws, self.before, self.after = ws, before, after

    def redo(self) -> None:
        if self.ws.state is self.before:  # another mesh opened since: nothing of this one to redo
            self.ws._apply_state(self.after)

    def undo(self) -> None:
        if self.ws.state is self.after:
            self.ws._apply_state(self.before)


# ================================================================================ large meshes
# Qt-free (they run in the worker thread): a uniform grid of the elements' bounding boxes for
# picking and for the faces in a region, and a raster of the faces (one face id per pixel).
def _min3(a: np.ndarray) -> np.ndarray:
    return np.minimum(np.minimum(a[:, 0], a[:, 1]), a[:, 2])


def _max3(a: np.ndarray) -> np.ndarray:
    return np.maximum(np.maximum(a[:, 0], a[:, 1]), a[:, 2])


class ElementGrid:
    """A uniform grid over the bounding boxes of a mesh's triangles, built once with numpy: per
    cell, the triangles whose box meets it (a CSR list).  A point's candidates are its cell's
    triangles (and those whose box spans more than :attr:`BIG` cells, always tried): every closed
    triangle holding the point is among them, since the cell of a coordinate is a monotone function
    of it (:meth:`_cells`), so a box holding the point has cells on both sides of the point's."""

    BIG = 64
    #: triangles per cell, on average
    PER_CELL = 6.0

    def __init__(self, points, triangles):
        p = np.asarray(points, np.float64)
        t = np.asarray(triangles, np.int64)
        n = self.n = len(t)
        xs, ys = p[:, 0][t], p[:, 1][t]
        self.lo = np.stack([_min3(xs), _min3(ys)], 1) if n else np.zeros((0, 2))
        self.hi = np.stack([_max3(xs), _max3(ys)], 1) if n else np.zeros((0, 2))
        g0 = self.lo.min(0) if n else np.zeros(2)
        g1 = self.hi.max(0) if n else np.ones(2)
        with np.errstate(all="ignore"):
            span = g1 - g0
        span = np.where(np.isfinite(span) & (span > 0), span, 1.0)
        cells = max(1.0, n / self.PER_CELL)
        nx = int(min(max(1, round((cells * span[0] / span[1]) ** 0.5)), 4096))
        ny = int(min(max(1, round(cells / nx)), 4096))
        self.origin, self.nx, self.ny = g0, nx, ny
        with np.errstate(all="ignore"):
            self.inv = np.array([nx / span[0], ny / span[1]])
        c0, c1 = self._cells(self.lo), self._cells(self.hi)
        w = c1[:, 0] - c0[:, 0] + 1
        cnt = w * (c1[:, 1] - c0[:, 1] + 1)
        big = cnt > self.BIG
        self.big = np.flatnonzero(big)
        idx = np.flatnonzero(~big) if self.big.size else None
        if idx is not None:
            c0, w, cnt = c0[idx], w[idx], cnt[idx]
        cid = c0[:, 1] * nx + c0[:, 0]
        one = cnt == 1
        if one.all():
            el, cell = np.arange(len(cid)), cid
        else:  # a box over several cells: one entry per cell
            many = np.flatnonzero(~one)
            cm = cnt[many]
            start = np.cumsum(cm) - cm
            off = np.arange(int(cm.sum()), dtype=np.int64) - np.repeat(start, cm)
            wm = np.repeat(w[many], cm)
            extra = np.repeat(cid[many], cm) + (off // wm) * nx + off % wm
            el = np.concatenate([np.flatnonzero(one), np.repeat(many, cm)])
            cell = np.concatenate([cid[one], extra])
        if idx is not None:
            el = idx[el]
        order = np.argsort(cell.astype(np.int32))  # nx, ny <= 4096: a cell id fits
        self.items = el[order]
        self.starts = np.searchsorted(cell[order], np.arange(nx * ny + 1))

    def _cells(self, xy) -> np.ndarray:
        with np.errstate(all="ignore"):
            c = np.floor((np.asarray(xy, np.float64) - self.origin) * self.inv)
        c = np.nan_to_num(c, nan=0.0, posinf=2.0**62, neginf=-(2.0**62))
        np.clip(c[:, 0], 0, self.nx - 1, out=c[:, 0])
        np.clip(c[:, 1], 0, self.ny - 1, out=c[:, 1])
        return c.astype(np.int64)

    def at(self, x: float, y: float) -> np.ndarray:
        """The triangles (ascending) that may hold ``(x, y)``: a superset of those that do."""
        (cx, cy), = self._cells(np.array([[x, y]], np.float64))
        k = cy * self.nx + cx
        cand = self.items[self.starts[k]:self.starts[k + 1]]
        return np.unique(np.concatenate([cand, self.big])) if self.big.size else np.sort(cand)

    def in_rect(self, x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
        """The triangles (ascending) whose bounding box meets the rectangle."""
        if not self.n:
            return np.zeros(0, np.int64)
        (cx0, cy0), (cx1, cy1) = self._cells(np.array([[x0, y0], [x1, y1]], np.float64))
        if cx0 == 0 and cy0 == 0 and cx1 == self.nx - 1 and cy1 == self.ny - 1:
            cand = np.arange(self.n)
        else:
            s, nx = self.starts, self.nx
            rows = [self.items[s[cy * nx + cx0]:s[cy * nx + cx1 + 1]] for cy in range(cy0, cy1 + 1)]
            cand = np.unique(np.concatenate(rows + [self.big]))
        lo, hi = self.lo[cand], self.hi[cand]
        keep = (hi[:, 0] >= x0) & (lo[:, 0] <= x1) & (hi[:, 1] >= y0) & (lo[:, 1] <= y1)
        return cand[keep]

    def in_view(self, rect) -> int:
        """How many triangles' boxes meet ``rect = (x0, y0, x1, y1)``."""
        return int(self.in_rect(*rect).size)


def first_containing(points, triangles, x: float, y: float, candidates=None) -> int | None:
    """The first triangle (lowest index) among ``candidates`` (all when None) whose closed triangle
    holds ``(x, y)``, by the signs of the three edge functions."""
    p = points
    t = triangles if candidates is None else triangles[candidates]
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]

    def side(u, v):
        return (v[:, 0] - u[:, 0]) * (y - u[:, 1]) - (v[:, 1] - u[:, 1]) * (x - u[:, 0])

    s1, s2, s3 = side(a, b), side(b, c), side(c, a)
    inside = ((s1 >= 0) & (s2 >= 0) & (s3 >= 0)) | ((s1 <= 0) & (s2 <= 0) & (s3 <= 0))
    hits = np.flatnonzero(inside)
    if not hits.size:
        return None
    return int(hits[0]) if candidates is None else int(candidates[hits[0]])


def rasterize(points, triangles, faces, rect, W: int, H: int, outline_px: float = OUTLINE_MIN_PX):
    """The faces ``faces`` (indices into ``triangles``) on a ``W x H`` pixel grid over ``rect =
    (x0, y0, x1, y1)``, row 0 at ``y0``: ``(fid, edge)``, the face at each pixel's centre (-1:
    none) and the pixels on the edges of the faces at least ``outline_px`` wide (square root of
    twice the area).  A face smaller than a pixel holds its centroid's pixel (so each face shows,
    a few of them over each pixel).  Numpy only, linear in the faces and the pixels: spans of
    pixel centres per face and row, filled along each row."""
    x0, y0, x1, y1 = rect
    sx, sy = W / (x1 - x0), H / (y1 - y0)
    fid = np.full(H * W, -1, np.int32)
    edge = np.zeros(H * W, bool)
    faces = np.asarray(faces, np.int64)
    if not len(faces):
        return fid.reshape(H, W), edge.reshape(H, W)
    tri = np.asarray(triangles)[faces]
    p = np.asarray(points, np.float64)
    X = (p[:, 0][tri] - x0) * sx
    Y = (p[:, 1][tri] - y0) * sy
    # 1. each face at its centroid's pixel
    cx = np.floor((X[:, 0] + X[:, 1] + X[:, 2]) * (1 / 3))
    cy = np.floor((Y[:, 0] + Y[:, 1] + Y[:, 2]) * (1 / 3))
    ok = (cx >= 0) & (cx < W) & (cy >= 0) & (cy < H)
    fid[(cy[ok] * W + cx[ok]).astype(np.int64)] = faces[ok]
    # 2. per face and pixel row through it, the span of pixel centres inside it
    r0 = np.maximum(np.ceil(_min3(Y) - 0.5), 0)
    r1 = np.minimum(np.floor(_max3(Y) - 0.5), H - 1)
    nr = np.where(r1 >= r0, r1 - r0 + 1, 0).astype(np.int64)
    sel = np.flatnonzero(nr)
    if sel.size:
        c = nr[sel]
        f = np.repeat(sel, c)
        start = np.cumsum(c) - c
        yc = np.repeat(r0[sel], c) + (np.arange(int(c.sum())) - np.repeat(start, c)) + 0.5
        del start
        Xf, Yf = X[f], Y[f]
        xl = np.full(len(f), np.inf)
        xr = np.full(len(f), -np.inf)
        for k in range(3):
            ya, yb = Yf[:, k], Yf[:, (k + 1) % 3]
            xa, xb = Xf[:, k], Xf[:, (k + 1) % 3]
            lo, hi = np.minimum(ya, yb), np.maximum(ya, yb)
            cross = (yc >= lo) & (yc <= hi) & (hi > lo)
            with np.errstate(all="ignore"):
                xk = xa + (yc - ya) * ((xb - xa) / (yb - ya))
            np.minimum(xl, np.where(cross, xk, np.inf), out=xl)
            np.maximum(xr, np.where(cross, xk, -np.inf), out=xr)
        del Xf, Yf
        # half-open [xl, xr): two faces side by side share no pixel (a span that started on the
        # other's start would cut it short)
        cl = np.maximum(np.ceil(xl - 0.5), 0)
        cr = np.minimum(np.ceil(xr - 0.5) - 1, W - 1)
        keep = cr >= cl
        f, row = f[keep], (yc[keep] - 0.5).astype(np.int64)
        cl, cr = cl[keep].astype(np.int64), cr[keep].astype(np.int32)
        # each span's start marked, carried along its row; a pixel up to that span's end is its face's
        at = np.full(H * W, -1, np.int32)
        at[row * W + cl] = np.arange(len(f), dtype=np.int32)
        at = at.reshape(H, W)
        pos = np.where(at >= 0, np.arange(W, dtype=np.int32)[None, :], np.int32(-1))
        np.maximum.accumulate(pos, axis=1, out=pos)
        span = np.where(pos >= 0, np.take_along_axis(at, np.maximum(pos, 0), axis=1), -1).ravel()
        good = np.flatnonzero(span >= 0)
        good = good[(good % W).astype(np.int32) <= cr[span[good]]]
        fid[good] = faces[f[span[good]]]
    # 3. the outlines of the wide faces: points along their edges, at most half a pixel apart
    with np.errstate(all="ignore"):
        area2 = np.abs((X[:, 1] - X[:, 0]) * (Y[:, 2] - Y[:, 0]) - (X[:, 2] - X[:, 0]) * (Y[:, 1] - Y[:, 0]))
    wide = np.flatnonzero(area2 >= outline_px ** 2)
    if wide.size:
        Xw, Yw = X[wide], Y[wide]
        ax, bx = Xw.ravel(), Xw[:, [1, 2, 0]].ravel()
        ay, by = Yw.ravel(), Yw[:, [1, 2, 0]].ravel()
        # clipped to the picture, so that an edge far longer than it costs no more than crossing it
        ta, tb = _clip_segments(ax, ay, bx, by, W, H)
        ax, ay, bx, by = ax + ta * (bx - ax), ay + ta * (by - ay), ax + tb * (bx - ax), ay + tb * (by - ay)
        n = np.where(tb >= ta, np.ceil(np.maximum(np.abs(bx - ax), np.abs(by - ay)) * 2).astype(np.int64) + 1, 0)
        st = np.cumsum(n) - n
        e = np.repeat(np.arange(len(n)), n)
        t = (np.arange(int(n.sum())) - np.repeat(st, n)) / np.maximum(np.repeat(n, n) - 1, 1)
        qx = np.floor(ax[e] + t * (bx[e] - ax[e]))
        qy = np.floor(ay[e] + t * (by[e] - ay[e]))
        ok = (qx >= 0) & (qx < W) & (qy >= 0) & (qy < H)
        edge[(qy[ok] * W + qx[ok]).astype(np.int64)] = True
    return fid.reshape(H, W), edge.reshape(H, W)


def face_lut(bins, rgba: np.ndarray) -> np.ndarray:
    """The picture's colour table: row ``i`` face ``i``'s colour ``rgba[bins[i]]`` (uint8 RGBA),
    then a transparent row for the pixels of no face (``fid`` -1)."""
    bins = np.asarray(bins, np.int64)
    lut = np.zeros((len(bins) + 1, 4), np.uint8)
    lut[:-1] = np.asarray(rgba, np.uint8)[bins]
    return lut


def value_colours(values: np.ndarray, mode: str, rgba: np.ndarray) -> tuple:
    """``((lo, hi), bins, lut)`` of the values of one mesh drawn alone: their range, colour bins
    (:func:`style.value_bins`) and, for a picture, each face's colour (:func:`face_lut`; None for
    the paths of a smaller mesh).  Qt-free: the level job makes it in the worker."""
    lo, hi = float(values.min()), float(values.max())
    bins = style.value_bins(values, lo, hi, integer=mode in INTEGER_MODES)
    return (lo, hi), bins, (face_lut(bins, rgba) if len(bins) > IMAGE_FACES else None)


def viridis_rgba() -> np.ndarray:
    """The colour bins of a continuous quantity (:func:`style.viridis_bins`) as uint8 RGBA rows."""
    return np.array([c.getRgb() for c in style.viridis_bins()], np.uint8).reshape(-1, 4)


def _clip_segments(ax, ay, bx, by, W, H):
    """Parameters ``(ta, tb)`` of the part of each segment inside ``[0, W] x [0, H]`` (Liang-Barsky;
    ``ta > tb``: none)."""
    ta, tb = np.zeros(len(ax)), np.ones(len(ax))
    for p0, d, hi in ((ax, bx - ax, W), (ay, by - ay, H)):
        with np.errstate(all="ignore"):
            t0, t1 = (0 - p0) / d, (hi - p0) / d
        lo_t, hi_t = np.minimum(t0, t1), np.maximum(t0, t1)
        flat = d == 0
        outside = flat & ((p0 < 0) | (p0 > hi))
        ta = np.where(flat, ta, np.maximum(ta, lo_t))
        tb = np.where(flat, tb, np.minimum(tb, hi_t))
        tb = np.where(outside, -1.0, tb)
    return ta, tb


# ================================================================================ drawing
def _faces_path(points: np.ndarray, faces: np.ndarray) -> QtGui.QPainterPath:
    idx = np.concatenate([faces, faces[:, :1]], axis=1).ravel()
    conn = np.ones((len(faces), 4), np.int32)
    conn[:, 3] = 0
    return pg.arrayToQPath(points[idx, 0], points[idx, 1], connect=conn.ravel(), finiteCheck=False)


def _same_array(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether ``a`` and ``b`` are the same array or the same view of one buffer (``np.asarray(mesh.points)[:, :2]``
    made twice): the same geometry, found without comparing a million rows."""
    if a is b:
        return True
    return (a.shape == b.shape and a.strides == b.strides and a.dtype == b.dtype
            and a.__array_interface__["data"][0] == b.__array_interface__["data"][0]
            and (a.base is not None and a.base is b.base))


def _lo_hi(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per column (x, y) the least and greatest coordinate: ``points.min(0)``, ``points.max(0)``
    of the first two columns, column by column (a strided reduction over a million rows took
    ~0.1 s, a contiguous one a few ms)."""
    cols = [np.ascontiguousarray(points[:, k]) for k in (0, 1)]
    return np.array([c.min() for c in cols]), np.array([c.max() for c in cols])


def _bounds(points: np.ndarray) -> QtCore.QRectF:
    lo, hi = _lo_hi(points)
    big = np.finfo(np.float64).max  # halves: the width of a mesh at ±1.7e308 is not a float
    w, h = (min(float(hi[k] / 2 - lo[k] / 2) * 2, big) for k in (0, 1))
    return QtCore.QRectF(lo[0], lo[1], w, h)


def _scale(p: QtGui.QPainter) -> float:
    """Pixels per data unit of the painter (the geometric mean of its two axes)."""
    t = p.deviceTransform()
    return abs(t.m11() * t.m22() - t.m12() * t.m21()) ** 0.5


@dataclass
class Raster:
    """One rendered picture of the faces: the face id at each pixel's centre (-1: none), the
    outline pixels, the region ``(x0, y0, x1, y1)`` it covers (row 0 at ``y0``) and its image in
    the current colours (made when painted)."""

    rect: tuple
    fid: np.ndarray
    edge: np.ndarray
    image: Any = None
    colours: int = -1  # the colouring the image is of

    @property
    def size(self) -> tuple[int, int]:
        return self.fid.shape[1], self.fid.shape[0]

    @property
    def density(self) -> float:
        """Pixels per data unit (the geometric mean of the two axes)."""
        x0, y0, x1, y1 = self.rect
        w, h = self.size
        return (w / (x1 - x0) * h / (y1 - y0)) ** 0.5


class FacesItem(pg.GraphicsObject):
    """Faces as one filled path per colour, optional outlines and one highlighted element.

    A mesh of more than :data:`IMAGE_FACES` faces is drawn as a picture instead (level of
    detail: a million paths cost a second a paint): :func:`rasterize` in a worker thread, once for
    the whole mesh (at most :data:`BASE_PX` pixels a side) and again for the region in view when
    it is zoomed in past that picture's pixels; a pan or zoom paints the pictures it has (a few
    ms) and asks for a new one, a change of colours re-colours the face ids (no new raster).
    ``rendered`` is emitted when a picture arrives.
    """

    rendered = QtCore.Signal()

    def __init__(self):
        super().__init__()
        self._paths: list[tuple[QtGui.QColor, QtGui.QPainterPath]] = []
        self._outline_data = None  # (points, triangles by decreasing size, their sizes)
        self._outline_paths: dict[int, QtGui.QPainterPath] = {}
        self._highlight = QtGui.QPainterPath()
        self._marked = QtGui.QPainterPath()
        self._rect = QtCore.QRectF()
        #: ``handler(ev) -> bool``: a drag on the faces the handler takes (else the view pans)
        self.drag_handler = None
        # the picture mode (None: paths)
        self._geom: tuple | None = None  # (points, triangles) drawn as a picture
        self._grid: ElementGrid | None = None
        self._lut: np.ndarray | None = None  # (faces + 1, 4) uint8: each face's colour, then "none"
        self._colouring = 0
        self._gen = 0  # the geometry's generation: a raster of an older one is dropped
        self.base: Raster | None = None
        self.view: Raster | None = None
        self._job: BackgroundJob | None = None
        self._job_request: tuple | None = None
        self._want: tuple | None = None  # (kind, rect, W, H) to render next
        self._density = 0.0  # screen pixels per data unit at the last paint
        self._view_rect: tuple | None = None  # the region in view at the last paint
        self._request_posted = False

    @property
    def image_mode(self) -> bool:
        """Whether the faces are drawn as a picture (more than :data:`IMAGE_FACES` of them)."""
        return self._geom is not None

    def set_faces(self, points: np.ndarray, faces: np.ndarray, bins: np.ndarray, colours: list,
                  outlines: tuple[np.ndarray, np.ndarray] | None, grid: "ElementGrid | None" = None,
                  lut: np.ndarray | None = None) -> None:
        """Draw ``faces`` of ``points`` in ``colours[bins[i]]``; ``grid`` (an :class:`ElementGrid`
        of these faces, when the caller has one) spares the picture mode building its own, and
        ``lut`` (:func:`face_lut` of ``bins`` and ``colours``, made in a worker) its colour table."""
        if len(faces) > IMAGE_FACES:
            self._set_picture(np.asarray(points), np.asarray(faces), np.asarray(bins), colours, grid, lut)
            return
        if self._geom is not None:
            self._drop_picture()
        self.prepareGeometryChange()
        order = np.argsort(bins, kind="stable")
        sb = bins[order]
        cuts = np.flatnonzero(np.diff(sb)) + 1
        starts = np.concatenate([[0], cuts]).astype(int)
        ends = np.concatenate([cuts, [sb.size]]).astype(int)
        self._paths = [(QtGui.QColor(colours[int(sb[s])]), _faces_path(points, faces[order[s:e]]))
                       for s, e in zip(starts, ends)]
        self._outline_paths = {}
        if outlines is not None:  # each element's size: outlines only of those wide enough on screen
            op, ot = outlines
            # in units of the largest coordinate: a cross product of a mesh at 1e308 overflows
            sc = float(np.abs(op).max()) or 1.0
            d = (op[ot[:, 1]] - op[ot[:, 0]] * 1.0) / sc if sc < 1e300 else op[ot[:, 1]] / sc - op[ot[:, 0]] / sc
            e = (op[ot[:, 2]] - op[ot[:, 0]] * 1.0) / sc if sc < 1e300 else op[ot[:, 2]] / sc - op[ot[:, 0]] / sc
            with np.errstate(over="ignore"):
                size = np.abs(d[:, 0] * e[:, 1] - d[:, 1] * e[:, 0]) ** 0.5 * sc
            order = np.argsort(-size, kind="stable")
            self._outline_data = (op, ot[order], size[order])
        else:
            self._outline_data = None
        self._rect = _bounds(points)
        self.update()

    # ---------------------------------------------------------------- the picture mode
    def _set_picture(self, points, faces, bins, colours, grid, lut=None) -> None:
        same = self._geom is not None and _same_array(self._geom[0], points) and _same_array(self._geom[1], faces)
        self._paths, self._outline_data, self._outline_paths = [], None, {}
        if not same:
            self.prepareGeometryChange()
            self._drop_picture()
            self._geom = (points, faces)
            self._grid = grid
            self._rect = _bounds(points)
        elif grid is not None and self._grid is None:
            self._grid = grid
        if lut is None or len(lut) != len(bins) + 1:
            lut = face_lut(bins, np.array([QtGui.QColor(c).getRgb() for c in colours], np.uint8).reshape(-1, 4))
        self._lut = lut
        self._colouring += 1
        self.update()
        if self.base is None:
            self._post_request()

    def _post_request(self) -> None:
        """Ask for the picture the view needs once the event loop is back (never inside a paint)."""
        if not self._request_posted:
            self._request_posted = True
            QtCore.QTimer.singleShot(0, self, self.request_render)  # dropped with the item

    def _drop_picture(self) -> None:
        if self._job is not None:
            self._job.detach()
        self._job = self._job_request = self._want = None
        self._geom = self._grid = self._lut = None
        self.base = self.view = None
        self._gen += 1

    @property
    def render_pending(self) -> bool:
        """Whether a picture is being rendered or asked for."""
        return self._job is not None or self._want is not None or self._request_posted

    @property
    def grid(self) -> "ElementGrid | None":
        return self._grid

    def _image(self, r: Raster) -> QtGui.QImage:
        """``r`` in the current colours: each pixel its face's colour, outlines lighter (as the
        paths' white pen)."""
        if r.image is None or r.colours != self._colouring:
            rgba = self._lut[r.fid]  # fid -1 is the last row: transparent
            if r.edge.any():
                e = rgba[r.edge]
                e[:, :3] = e[:, :3] + ((255 - e[:, :3].astype(np.int32)) * 110 // 255).astype(np.uint8)
                rgba[r.edge] = e
            h, w = r.fid.shape
            r.image = QtGui.QImage(rgba.data, w, h, 4 * w, QtGui.QImage.Format.Format_RGBA8888).copy()
            r.colours = self._colouring
        return r.image

    def wanted(self) -> tuple | None:
        """The picture the view needs now and does not have: ``(kind, rect, W, H)`` or None."""
        if self._geom is None or not self._rect.isValid():
            return None
        r = self._rect
        mesh = (r.left(), r.top(), r.right(), r.bottom())
        if not all(np.isfinite(mesh)) or r.width() <= 0 or r.height() <= 0:
            return None
        if self.base is None:  # the whole mesh at the resolution of the view fitted to it
            d = BASE_PX / max(r.width(), r.height())
            try:
                vb = self.getViewBox()
                if vb is not None and not shiboken6.isValid(vb):
                    return None
            except RuntimeError:  # the view is gone (a window closed)
                return None
            if vb is not None and vb.width() > 0 and vb.height() > 0:
                ratio = vb.scene().views()[0].devicePixelRatioF() if vb.scene() and vb.scene().views() else 1.0
                d = min(d, min(vb.width() / r.width(), vb.height() / r.height()) * ratio)
            W, H = max(1, int(round(r.width() * d))), max(1, int(round(r.height() * d)))
            return ("base", mesh, W, H)
        d, v = self._density, self._view_rect
        if d <= self.base.density * MAGNIFY or v is None:
            return None
        vx0, vy0, vx1, vy1 = v
        x0, y0 = max(vx0, mesh[0]), max(vy0, mesh[1])
        x1, y1 = min(vx1, mesh[2]), min(vy1, mesh[3])
        if x1 <= x0 or y1 <= y0:
            return None
        have = self.view
        if have is not None and have.density * MAGNIFY >= d and have.density <= d * MAGNIFY:
            hx0, hy0, hx1, hy1 = have.rect
            if hx0 <= x0 and hy0 <= y0 and hx1 >= x1 and hy1 >= y1:
                return None
        mx, my = (vx1 - vx0) * VIEW_MARGIN, (vy1 - vy0) * VIEW_MARGIN
        x0, y0 = max(vx0 - mx, mesh[0]), max(vy0 - my, mesh[1])
        x1, y1 = min(vx1 + mx, mesh[2]), min(vy1 + my, mesh[3])
        W, H = max(1, int(round((x1 - x0) * d))), max(1, int(round((y1 - y0) * d)))
        return ("view", (x0, y0, x1, y1), W, H)

    def request_render(self) -> None:
        """Start rendering the picture the view needs (when it needs one); one job at a time, the
        latest request next."""
        self._request_posted = False
        want = self.wanted()
        if want is None or want == self._job_request:
            self._want = None
            return
        if self._job is not None:
            self._want = want
            return
        self._want = None
        self._start_render(want)

    def _start_render(self, want) -> None:
        kind, rect, W, H = want
        points, faces = self._geom
        grid, gen = self._grid, self._gen

        def work(progress, cancel):
            g = grid if grid is not None else ElementGrid(points, faces)
            if cancel():
                return None
            ids = g.in_rect(*rect)
            progress(0.3)
            fid, edge = rasterize(points, faces, ids, rect, W, H)
            return gen, kind, g, Raster(rect, fid, edge)

        job = BackgroundJob(work)
        self._job, self._job_request = job, want
        job.attach(self, progressed=lambda _f: None, succeeded=lambda r, j=job: self._rendered(j, r),
                   cancelled=lambda j=job: self._render_ended(j), failed=lambda _t, j=job: self._render_ended(j))
        job.start()

    def _render_ended(self, job) -> None:
        if job is self._job:
            self._job = self._job_request = None
            if self._want is not None:
                self.request_render()

    def _rendered(self, job, result) -> None:
        if job is not self._job:
            return
        self._job = self._job_request = None
        if result is not None and result[0] == self._gen:
            _gen, kind, grid, raster = result
            self._grid = self._grid or grid
            setattr(self, kind, raster)
            self.update()
            self.rendered.emit()
        if self._want is not None or self.wanted() is not None:
            self.request_render()

    def render_now(self) -> None:
        """Render what the view needs in this thread (tests, pictures taken at once)."""
        for _ in range(3):
            want = self.wanted()
            if want is None:
                return
            if self._job is not None:
                self._job.detach()
                self._job = self._job_request = None
            kind, rect, W, H = want
            points, faces = self._geom
            if self._grid is None:
                self._grid = ElementGrid(points, faces)
            fid, edge = rasterize(points, faces, self._grid.in_rect(*rect), rect, W, H)
            setattr(self, kind, Raster(rect, fid, edge))
            self.update()
            self.rendered.emit()

    def set_view(self, rect: tuple, density: float) -> None:
        """The region in view ``(x0, y0, x1, y1)`` and its screen pixels per data unit (what a
        paint sees; for a picture rendered before the first paint)."""
        self._view_rect, self._density = rect, density

    def drawn_picture(self) -> Raster | None:
        """The finest picture painted now (the view's when it is finer than the whole mesh's and
        the view is zoomed in past the whole mesh's)."""
        if (self.view is not None and self.base is not None and self.view.density > self.base.density
                and self._density > self.base.density):
            return self.view
        return self.base

    def _paint_picture(self, p: QtGui.QPainter) -> None:
        vb = self.getViewBox()
        d = _scale(p)
        if vb is not None and 0 < d < np.inf:
            vr = vb.viewRect()
            self.set_view((vr.left(), vr.top(), vr.right(), vr.bottom()), d)
        for r in (self.base, self.view if self.view is not None and self.base is not None
                  and self.view.density > self.base.density and d > self.base.density else None):
            if r is None:
                continue
            x0, y0, x1, y1 = r.rect
            p.drawImage(QtCore.QRectF(x0, y0, x1 - x0, y1 - y0), self._image(r))
        if not self._request_posted and self.wanted() is not None:
            self._post_request()

    def set_highlight(self, vertices: np.ndarray | None) -> None:
        p = QtGui.QPainterPath()
        if vertices is not None:
            p.addPolygon(QtGui.QPolygonF([QtCore.QPointF(float(x), float(y)) for x, y in vertices]))
            p.closeSubpath()
        self._highlight = p
        self.update()

    def set_marked(self, points: np.ndarray | None, faces: np.ndarray | None) -> None:
        """The marked elements, drawn hatched with an outline over their colours."""
        self._marked = (_faces_path(points, faces) if faces is not None and len(faces)
                        else QtGui.QPainterPath())
        self.update()

    @property
    def marked_drawn(self) -> bool:
        return not self._marked.isEmpty()

    @property
    def highlighted(self) -> bool:
        return not self._highlight.isEmpty()

    def mouseDragEvent(self, ev) -> None:  # noqa: N802 - pyqtgraph's name
        if self.drag_handler is not None and self.drag_handler(ev):
            ev.accept()
        else:
            ev.ignore()

    def _outlines_at(self, px_per_unit: float) -> QtGui.QPainterPath:
        """The outlines of the elements at least :data:`OUTLINE_MIN_PX` wide at this zoom (a locally
        refined mesh keeps the edges of its coarse part), cached per quarter octave of zoom."""
        if self._outline_data is None or not 0 < px_per_unit < np.inf:
            return QtGui.QPainterPath()
        with np.errstate(all="ignore"):
            q = 4 * np.log2(OUTLINE_MIN_PX / px_per_unit)
        if not np.isfinite(q):
            return QtGui.QPainterPath()
        k = int(np.floor(q))
        path = self._outline_paths.get(k)
        if path is None:
            op, ot, size = self._outline_data
            n = int(np.searchsorted(-size, -(2.0 ** (k / 4)), side="right"))
            path = self._outline_paths[k] = _faces_path(op, ot[:n]) if n else QtGui.QPainterPath()
        return path

    def outlined(self, px_per_unit: float) -> int:
        """How many element outlines are drawn at ``px_per_unit`` pixels per data unit."""
        return self._outlines_at(px_per_unit).elementCount() // 4  # move, 3 lines

    def path_count(self) -> int:
        return len(self._paths)

    def boundingRect(self) -> QtCore.QRectF:  # noqa: N802
        return self._rect

    def shape(self) -> QtGui.QPainterPath:
        p = QtGui.QPainterPath()
        p.addRect(self._rect)
        return p

    def paint(self, p: QtGui.QPainter, *_):
        p.setPen(QtGui.QPen(QtCore.Qt.PenStyle.NoPen))
        if self._geom is not None:
            self._paint_picture(p)
        for c, path in self._paths:
            p.setBrush(QtGui.QBrush(c))
            p.drawPath(path)
        p.setBrush(QtCore.Qt.BrushStyle.NoBrush)
        outlines = self._outlines_at(_scale(p))
        if not outlines.isEmpty():
            p.setPen(pg.mkPen(255, 255, 255, 110, width=1, cosmetic=True))
            p.drawPath(outlines)
        if not self._marked.isEmpty():
            p.setBrush(QtGui.QBrush(QtGui.QColor(255, 255, 255, 110)))  # lighter under the hatching
            p.setPen(QtCore.Qt.PenStyle.NoPen)
            p.drawPath(self._marked)
            p.setBrush(QtGui.QBrush(QtGui.QColor(0, 0, 0, 170), QtCore.Qt.BrushStyle.BDiagPattern))
            p.setPen(pg.mkPen(0, 0, 0, 230, width=1.2, cosmetic=True))
            p.drawPath(self._marked)
            p.setBrush(QtCore.Qt.BrushStyle.NoBrush)
        if not self._highlight.isEmpty():
            p.setPen(pg.mkPen(255, 255, 255, 255, width=5, cosmetic=True))
            p.drawPath(self._highlight)
            p.setPen(pg.mkPen(style.HIGHLIGHT, width=2.5, cosmetic=True))
            p.drawPath(self._highlight)


class _KeptCaption(Caption):
    """The workspace's caption: it takes the lines its texts need and keeps them while its width
    and the mesh stay (:meth:`let_shrink`).  Its texts of levels 0 and 1, or before and after a
    picture is drawn, differ by a line: each change of height laid the workspace out again and
    resized, re-fitted and repainted every plot below it (~100 ms a level change of a 1 M-element
    mesh)."""

    _floor = 0
    #: a text soon shown (level 1's, at level 0): its lines are taken now, so the first level
    #: change lays nothing out (at 1 M elements that was most of its 150 ms freeze)
    _also = ""
    _also_doc = None
    _also_key = None

    def let_shrink(self) -> None:
        """The next text takes only the lines it needs (a new mesh)."""
        self._floor = 0
        self._also = ""

    def reserve(self, text: str) -> None:
        """Take the lines ``text`` needs too (it is not shown)."""
        self._also = text
        self._refit()

    def _also_height(self) -> int:
        key = (self._also, self.width())
        if key != self._also_key:
            if self._also_doc is None:
                self._also_doc = QtGui.QTextDocument(self)
                self._also_doc.setDocumentMargin(self._doc.documentMargin())
            self._also_doc.setDefaultFont(self.font())
            self._also_doc.setHtml(self._also)
            self._also_doc.setTextWidth(self.width())
            self._also_key, self._also_h = key, int(math.ceil(self._also_doc.size().height()))
        return min(self._also_h, self._lines_height(self._max_lines))

    def _fit_height(self, spare: int = 0) -> int:
        # never below the lines taken (a shrink and a regrowth would lay the workspace out twice)
        return max(super()._fit_height(spare), self._floor, self._also_height() if self._also else 0)

    def _refit(self, spare: int = 0) -> None:
        super()._refit(spare)
        if not Caption._held and self.width() > 0:
            self._floor = self._height

    def resizeEvent(self, ev) -> None:  # noqa: N802
        if ev.oldSize().width() != ev.size().width():
            self._floor = 0
        super().resizeEvent(ev)


class _LevelBox(QtWidgets.QSpinBox):
    """Levels 0 … 1 000 typed, and "limit" (the value :data:`LIMIT_LEVEL`)."""

    def textFromValue(self, v: int) -> str:  # noqa: N802 - Qt's name
        return "limit" if v == LIMIT_LEVEL else str(v)

    def valueFromText(self, text: str) -> int:  # noqa: N802
        t = text.strip().lower()
        return LIMIT_LEVEL if t.startswith("l") or t == "∞" else int(t)

    def validate(self, text: str, pos: int):
        t = text.strip().lower()
        if t and "limit".startswith(t):
            return (QtGui.QValidator.State.Acceptable if t == "limit" else QtGui.QValidator.State.Intermediate,
                    text, pos)
        return super().validate(text, pos)


class _LevelSlider(QtWidgets.QSlider):
    """The workspace's level slider: with the focus it keeps its keys (PgUp/PgDown step the
    document's level everywhere else in the window)."""

    _KEYS = {QtCore.Qt.Key.Key_PageUp, QtCore.Qt.Key.Key_PageDown, QtCore.Qt.Key.Key_Home, QtCore.Qt.Key.Key_End,
             QtCore.Qt.Key.Key_Left, QtCore.Qt.Key.Key_Right, QtCore.Qt.Key.Key_Up, QtCore.Qt.Key.Key_Down}

    def event(self, ev: QtCore.QEvent) -> bool:
        if ev.type() == QtCore.QEvent.Type.ShortcutOverride and ev.key() in self._KEYS:
            ev.accept()
            return True
        return super().event(ev)


# ================================================================================ the view
#: the tools of a press on the mesh: (key, text, tooltip)
TOOLS = (
    ("select", "Select", "A click makes the element the document's triangle; Shift+drag marks a box, Ctrl+click "
                         "toggles a mark"),
    ("mark", "Mark", "A click toggles the element's mark; Shift+drag marks a box"),
    ("box", "Box", "A drag marks the elements that meet its rectangle; a click toggles a mark"),
    ("brush", "Brush", "A drag marks the elements it passes over; a click toggles a mark"),
)
#: the brush's radius in pixels
BRUSH_PX = 9
_STEP_COLUMNS = (("step", "step"), ("elements", "elements"), ("marked", "marked"),
                 ("from_marked", "from\nmarked"), ("from_propagation", "from\npropag."),
                 ("smallest_angle_deg", "smallest\nangle (°)"), ("distinct_shapes", "distinct\nshapes"))


class MeshWorkspace(QtWidgets.QWidget):
    """The workspace of one mesh file (``doc`` is the window's document).

    Signals: ``meshOpened(path)`` when a mesh has been read and analysed, ``failed(text)`` when
    reading or analysing refused it (the workspace then still shows what it showed before),
    ``message(text)`` for the status bar (a marking that names nothing, a step refused, …).
    """

    meshOpened = QtCore.Signal(str)
    failed = QtCore.Signal(str)
    message = QtCore.Signal(str)
    #: a local refinement step was applied, undone or redone (the step number now)
    stepChanged = QtCore.Signal(int)

    def __init__(self, doc, parent: QtWidgets.QWidget | None = None):
        super().__init__(parent)
        self.doc = doc
        self.state: MeshState | None = None
        self.mesh = None
        self.report = None
        self.series: dict | None = None
        self.stats = None
        self.refined = None  # the drawn refined mesh (level > 0 within the budget)
        self.alt_refined = None  # scikit-fem's mesh refined to that level, when it is beside
        self.drawn_level = 0
        self._shown_level: int | None = 0  # the level of the statistics and colours (None: the limit)
        self.drawn: Colouring | None = None  # what the plot draws now (the figure draws it too)
        self.selected: int | None = None  # element index (0 … n-1) in the mesh's arrays
        self.value_range: tuple[float, float] | None = None
        self.categories: list[str] = []
        self.marked = np.zeros(0, bool)
        self.recipe: list = []  # how the marked set was made since the last step (replayed for scikit-fem)
        self._session = 0
        self._job: BackgroundJob | None = None
        self._job_kind = ""
        self._pending_level: tuple | None = None  # (level,) asked while a level job runs
        self._drag_kind: str | None = None
        self._brushed: set[int] = set()
        self._build()
        self.doc.changed.connect(self._on_document)
        self._show_placeholder()

    # ---------------------------------------------------------------- construction
    def _build(self) -> None:
        lay = QtWidgets.QVBoxLayout(self)
        lay.setContentsMargins(4, 4, 4, 4)
        lay.setSpacing(3)
        self.caption = _KeptCaption(2, max_lines=4)
        self.caption.setObjectName("workspaceCaption")
        lay.addWidget(self.caption)

        row = QtWidgets.QHBoxLayout()
        row.addWidget(QtWidgets.QLabel("Colour:"))
        self.colour_box = QtWidgets.QComboBox()
        self.colour_box.setObjectName("workspaceColourBy")
        for key, text, _ in MODES + CERT_MODES:
            self.colour_box.addItem(text, key)
        self.colour_box.setToolTip("What colours each element")
        # the whole mode name ("Smallest angle in the limit" was cut at 1280x800): the slider gives way
        self.colour_box.setSizeAdjustPolicy(QtWidgets.QComboBox.SizeAdjustPolicy.AdjustToContents)
        self.colour_box.currentIndexChanged.connect(lambda _i: self._recolour())
        row.addWidget(self.colour_box)
        row.addWidget(QtWidgets.QLabel("Level:"))
        # the levels that differ are the first few: the slider has 0 … 12 and the limit, the box
        # takes any level to 1 000 typed (and "limit")
        self.level_slider = _LevelSlider(QtCore.Qt.Orientation.Horizontal)
        self.level_slider.setObjectName("workspaceLevelSlider")
        self.level_slider.setRange(0, SLIDER_LEVELS + 1)
        self.level_slider.setPageStep(1)
        self.level_slider.setTickPosition(QtWidgets.QSlider.TickPosition.TicksBelow)
        self.level_slider.setTickInterval(1)
        self.level_slider.setMinimumWidth(100)
        self.level_slider.setToolTip(f"Refinement level 0 … {SLIDER_LEVELS}, and the limit at the right end (type "
                                     f"any level to {MAX_MESH_LEVEL} in the box): the refined faces are drawn while "
                                     f"there are at most {grouped(FACE_BUDGET)}, beyond that each element shows its "
                                     f"descendants' exact value; statistics at every level")
        row.addWidget(self.level_slider, 2)
        self.level_box = _LevelBox()
        self.level_box.setObjectName("workspaceLevel")
        self.level_box.setRange(0, LIMIT_LEVEL)
        self.level_box.setKeyboardTracking(False)
        self.level_box.setToolTip(f"The level: 0 … {MAX_MESH_LEVEL}, or limit")
        row.addWidget(self.level_box)
        self.level_slider.valueChanged.connect(self._slider_moved)
        self.level_box.valueChanged.connect(self._box_changed)
        lay.addLayout(row)

        # marking tools, the marked set, the step
        # a column of tools beside the mesh (the mesh keeps its aspect: the width is there, height is not)
        trow = QtWidgets.QVBoxLayout()
        trow.setSpacing(2)
        trow.setContentsMargins(0, 0, 0, 0)
        self.tool_group = QtWidgets.QButtonGroup(self)
        self.tool_group.setExclusive(True)
        self.tool_buttons: dict[str, QtWidgets.QToolButton] = {}
        for key, text, tip in TOOLS:
            b = QtWidgets.QToolButton()
            b.setText(text)
            b.setCheckable(True)
            b.setToolTip(tip)
            b.setObjectName(f"workspaceTool_{key}")
            b.setSizePolicy(QtWidgets.QSizePolicy.Policy.Expanding, QtWidgets.QSizePolicy.Policy.Fixed)
            self.tool_group.addButton(b)
            self.tool_buttons[key] = b
            trow.addWidget(b)
        self.tool_buttons["select"].setChecked(True)
        self.clear_button = QtWidgets.QToolButton()
        self.clear_button.setText("Clear marks")
        self.clear_button.setObjectName("workspaceClearMarks")
        self.clear_button.setToolTip("Unmark every element")
        self.clear_button.clicked.connect(self.clear_marks)
        self.clear_button.setSizePolicy(QtWidgets.QSizePolicy.Policy.Expanding, QtWidgets.QSizePolicy.Policy.Fixed)
        trow.addWidget(self.clear_button)
        self.mark_label = QtWidgets.QLabel("0 marked")
        self.mark_label.setObjectName("workspaceMarked")
        self.mark_label.setWordWrap(True)
        self.mark_label.setAlignment(QtCore.Qt.AlignmentFlag.AlignCenter)
        trow.addWidget(self.mark_label)
        trow.addStretch(1)
        self.act_refine = QtGui.QAction("Refine marked", self)
        self.act_refine.setShortcut(QtGui.QKeySequence("R"))
        self.act_refine.setShortcutContext(QtCore.Qt.ShortcutContext.WidgetWithChildrenShortcut)
        self.act_refine.setToolTip("One step of local 4T-LE refinement of the marked elements, conforming by "
                                   "longest-edge propagation (R; undo with Ctrl+Z)")
        self.act_refine.triggered.connect(lambda _c=False: self.refine_marked())
        self.addAction(self.act_refine)
        self.refine_button = QtWidgets.QToolButton()
        self.refine_button.setDefaultAction(self.act_refine)
        self.refine_button.setObjectName("workspaceRefine")
        self.act_refine.setIconText("Refine\nmarked (R)")
        self.refine_button.setSizePolicy(QtWidgets.QSizePolicy.Policy.Expanding, QtWidgets.QSizePolicy.Policy.Fixed)
        trow.addWidget(self.refine_button)
        self.alt_box = QtWidgets.QCheckBox("scikit-fem RGB beside")
        self.alt_box.setObjectName("workspaceAlternative")
        if skfem_available():
            self.alt_box.setToolTip("Run the same marking sequence with scikit-fem's MeshTri.refined (red-green-blue) "
                                    "and show its mesh beside this one, with its row in the step table")
        else:
            self.alt_box.setEnabled(False)
            self.alt_box.setToolTip("scikit-fem is not installed (pip install scikit-fem): its red-green-blue "
                                    "refinement cannot be shown beside")
        self.alt_box.toggled.connect(self._alt_toggled)
        self.tool_column = QtWidgets.QWidget()
        self.tool_column.setLayout(trow)
        self.tool_column.setMaximumWidth(84)

        prow = QtWidgets.QHBoxLayout()
        self.progress = QtWidgets.QProgressBar()
        self.progress.setObjectName("workspaceProgress")
        self.progress.setTextVisible(True)
        self.progress.setMaximumHeight(16)
        self.cancel_button = QtWidgets.QPushButton("Cancel")
        self.cancel_button.setObjectName("workspaceCancel")
        self.cancel_button.clicked.connect(self.cancel)
        prow.addWidget(self.progress, 1)
        prow.addWidget(self.cancel_button)
        # over the top of the mesh plot (placed by :meth:`_place_progress`), not a row of the layout:
        # a row shown and hidden around every job resized the plots below it, so a level change
        # re-fitted and repainted every plot of the workspace twice (~150 ms of a 1 M-element mesh)
        self.progress_row = QtWidgets.QFrame()
        self.progress_row.setObjectName("workspaceProgressRow")
        self.progress_row.setLayout(prow)
        self.progress_row.setAutoFillBackground(True)
        prow.setContentsMargins(2, 1, 2, 1)
        self.progress_row.setVisible(False)

        # the mesh on top (true aspect, its colour bar or legend; scikit-fem's beside), the statistics
        # and the steps below, as tabs
        self.split = QtWidgets.QSplitter(QtCore.Qt.Orientation.Vertical)
        self.split.setChildrenCollapsible(False)
        self.mesh_split = QtWidgets.QSplitter(QtCore.Qt.Orientation.Horizontal)
        self.mesh_split.setChildrenCollapsible(False)
        self.plot, self.pi, self.vb, self.faces, self.colorbar = _mesh_plot("workspacePlot")
        self.progress_row.setParent(self.plot)
        self.progress_row.setVisible(False)
        self.plot.installEventFilter(self)
        self.faces.drag_handler = self._drag
        self.faces.rendered.connect(self._caption)
        self.legend = pg.LegendItem(offset=(8, 8), brush=pg.mkBrush(255, 255, 255, 225), pen=pg.mkPen("#888"),
                                    labelTextColor="k", labelTextSize="8pt")
        self.legend.setParentItem(self.vb)
        self.legend.setVisible(False)
        self.placeholder = pg.TextItem(anchor=(0.5, 0.5), color="k")
        self.vb.addItem(self.placeholder)
        self.band = QtWidgets.QGraphicsRectItem()
        self.band.setPen(pg.mkPen("#D55E00", width=1.5, cosmetic=True, style=QtCore.Qt.PenStyle.DashLine))
        self.band.setBrush(pg.mkBrush(213, 94, 0, 40))
        self.band.setVisible(False)
        self.band.setZValue(20)
        self.vb.addItem(self.band, ignoreBounds=True)
        self.plot.scene().sigMouseClicked.connect(self._clicked)
        self._auto_fit = True
        self.vb.sigResized.connect(lambda *_: self._resized())
        self.vb.sigRangeChangedManually.connect(lambda *_: setattr(self, "_auto_fit", False))
        self.mesh_split.addWidget(self.plot)

        self.alt_plot, self.alt_pi, self.alt_vb, self.alt_faces, self.alt_colorbar = \
            _mesh_plot("workspaceAlternativePlot")
        # scikit-fem's view follows this one (one way: two aspect-locked views of different sizes linked
        # both ways push each other's ranges out)
        self.vb.sigRangeChanged.connect(lambda *_: self._follow())
        self.alt_plot.setVisible(False)
        self.mesh_split.addWidget(self.alt_plot)
        top = QtWidgets.QWidget()
        th = QtWidgets.QHBoxLayout(top)
        th.setContentsMargins(0, 0, 0, 0)
        th.setSpacing(2)
        th.addWidget(self.tool_column)
        th.addWidget(self.mesh_split, 1)
        self.split.addWidget(top)

        self.tabs = QtWidgets.QTabWidget()
        self.tabs.setObjectName("workspaceTabs")
        self.tabs.setDocumentMode(True)
        stats_tab = QtWidgets.QWidget()
        bl = QtWidgets.QHBoxLayout(stats_tab)
        bl.setContentsMargins(0, 2, 0, 0)
        bl.setSpacing(2)
        self.stats_caption = QtWidgets.QLabel()
        self.stats_caption.setObjectName("workspaceStats")
        self.stats_caption.setWordWrap(True)
        self.stats_caption.setAlignment(QtCore.Qt.AlignmentFlag.AlignTop | QtCore.Qt.AlignmentFlag.AlignLeft)
        self.stats_caption.setFixedWidth(150)  # beside the plots: they keep the height
        self.stats_caption.setSizePolicy(QtWidgets.QSizePolicy.Policy.Fixed, QtWidgets.QSizePolicy.Policy.Ignored)
        bl.addWidget(self.stats_caption)
        plots = QtWidgets.QHBoxLayout()
        plots.setSpacing(2)
        self.hist_plot, self.hist_pi, _ = plain_plot("smallest angle (°)", "share", cache=False)
        self.hist_plot.setObjectName("workspaceHistogram")
        self.hist_plot.setMinimumSize(*STATS_PLOT_MIN)
        self.bars0 = pg.BarGraphItem(x=[], height=[], width=1, brush=pg.mkBrush(_LEVEL0), pen=pg.mkPen("#888"))
        self.barsm = pg.BarGraphItem(x=[], height=[], width=1, brush=pg.mkBrush(_LEVELM), pen=None)
        self.limit_curve = pg.PlotDataItem([], [], pen=pg.mkPen(_LIMIT, width=2), symbol="o", symbolSize=5,
                                           symbolBrush=_LIMIT, symbolPen=None)
        for it in (self.bars0, self.barsm, self.limit_curve):
            self.hist_pi.addItem(it)
        plots.addWidget(self.hist_plot, 1)
        self.series_plot, self.series_pi, _ = plain_plot("level", "angle (°)", cache=False)
        self.series_plot.setObjectName("workspaceSeries")
        self.series_plot.setMinimumSize(*STATS_PLOT_MIN)
        self.series_pi.setLabel("left", "smallest angle (°)")
        self.worst_curve = self.series_pi.plot([], [], pen=pg.mkPen(_LIMIT, width=2))
        self.mean_curve = self.series_pi.plot([], [], pen=pg.mkPen(_LEVELM, width=2))
        self.level_line = pg.InfiniteLine(0, angle=90, pen=pg.mkPen("#555", style=QtCore.Qt.PenStyle.DashLine))
        self.series_pi.addItem(self.level_line)
        plots.addWidget(self.series_plot, 1)
        bl.addLayout(plots, 1)
        self.tabs.addTab(stats_tab, "Statistics")
        steps_tab, plots_tab = self._build_steps()
        self.tabs.addTab(steps_tab, "Steps")
        self.tabs.addTab(plots_tab, "Step plots")
        # the shape certificate of the mesh as opened (computed when the tab or one of its colour modes is shown)
        self.cert_panel = CertificatePanel()
        self.cert_panel.setObjectName("workspaceCertificate")
        self.tabs.addTab(self.cert_panel, "Certificate")
        self.tabs.setTabToolTip(self.tabs.count() - 1, "Every shape any local refinement of this mesh can make, and "
                                                       "the smallest angle they keep (a certified bound)")
        self.cert_panel.ready.connect(self._cert_ready)
        self.cert_panel.message.connect(self.message)
        self.tabs.currentChanged.connect(lambda _i: self._cert_wanted())
        self.tabs.setCornerWidget(self.alt_box, QtCore.Qt.Corner.TopRightCorner)
        self.split.addWidget(self.tabs)
        self.split.setStretchFactor(0, 3)
        self.split.setStretchFactor(1, 2)
        lay.addWidget(self.split, 1)
        self._set_enabled(False)

    def _build_steps(self) -> QtWidgets.QWidget:
        w = QtWidgets.QWidget()
        v = QtWidgets.QVBoxLayout(w)
        v.setContentsMargins(0, 2, 0, 0)
        v.setSpacing(2)
        # the criterion form: one row
        form = QtWidgets.QHBoxLayout()
        form.setSpacing(3)
        form.addWidget(QtWidgets.QLabel("Mark:"))
        self.criterion_box = QtWidgets.QComboBox()
        self.criterion_box.setObjectName("workspaceCriterion")
        for key, text in CRITERIA:
            self.criterion_box.addItem(text, key)
        self.criterion_box.setSizeAdjustPolicy(QtWidgets.QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.criterion_box.setMinimumContentsLength(10)
        form.addWidget(self.criterion_box, 2)
        self.criterion_pages = QtWidgets.QStackedWidget()
        self.criterion_fields: dict[str, list[QtWidgets.QLineEdit]] = {}
        for key, _ in CRITERIA:
            page = QtWidgets.QWidget()
            h = QtWidgets.QHBoxLayout(page)
            h.setContentsMargins(0, 0, 0, 0)
            h.setSpacing(2)
            edits = []
            for label, default in CRITERION_FIELDS.get(key, ()):
                h.addWidget(QtWidgets.QLabel(label))
                e = QtWidgets.QLineEdit(default)
                e.setObjectName(f"criterion_{key}_{label.split()[0]}")
                e.setMaximumWidth(64)
                e.setMinimumWidth(34)
                e.returnPressed.connect(self.mark_by_criterion)
                h.addWidget(e, 1)
                edits.append(e)
            if key == "field":
                self.field_box = QtWidgets.QComboBox()
                self.field_box.setObjectName("workspaceField")
                self.field_box.setEditable(True)
                self.field_box.setToolTip("A cell-data field of the mesh file, one value per element (type a name)")
                self.field_box.setMinimumContentsLength(8)
                h.addWidget(self.field_box, 1)
            elif key == "file":
                self.file_button = QtWidgets.QToolButton()
                self.file_button.setText("Choose…")
                self.file_button.setObjectName("workspaceIndicatorFile")
                self.file_button.setToolTip("A .npy (1-D array) or .csv (one value per line) file: one value per element")
                self.file_button.clicked.connect(self._choose_indicator)
                h.addWidget(self.file_button)
                self.file_label = QtWidgets.QLabel("")
                self.file_label.setMinimumWidth(40)
                h.addWidget(self.file_label, 1)
                self.indicator_path: str | None = None
            if key in ("field", "file"):
                how = QtWidgets.QComboBox()
                how.addItem("worst fraction", "fraction")
                how.addItem("above", "threshold")
                how.setObjectName(f"criterion_{key}_how")
                how.setToolTip("Mark the fraction of the elements with the largest values (Dörfler-style), or "
                               "every element whose value is above a threshold")
                h.addWidget(how)
                e = QtWidgets.QLineEdit("0.2")
                e.setObjectName(f"criterion_{key}_value")
                e.setMaximumWidth(64)
                e.setMinimumWidth(34)
                e.returnPressed.connect(self.mark_by_criterion)
                h.addWidget(e, 1)
                edits = [how, e]
            self.criterion_fields[key] = edits
            self.criterion_pages.addWidget(page)
        self.criterion_box.currentIndexChanged.connect(self.criterion_pages.setCurrentIndex)
        self.mark_button = QtWidgets.QPushButton("Mark")
        self.mark_button.setObjectName("workspaceMark")
        self.mark_button.setToolTip("Add the elements the criterion names to the marked set")
        self.mark_button.clicked.connect(self.mark_by_criterion)
        form.addWidget(self.mark_button)
        v.addLayout(form)
        # the criterion's numbers on a row of their own: one row held the workspace 520 px wide
        v.addWidget(self.criterion_pages)
        self.step_table = QtWidgets.QTableWidget(0, len(_STEP_COLUMNS))
        self.step_table.setObjectName("workspaceSteps")
        self.step_table.setHorizontalHeaderLabels([h for _, h in _STEP_COLUMNS])
        self.step_table.verticalHeader().setVisible(False)
        self.step_table.setEditTriggers(QtWidgets.QAbstractItemView.EditTrigger.NoEditTriggers)
        self.step_table.horizontalHeader().setSectionResizeMode(QtWidgets.QHeaderView.ResizeMode.ResizeToContents)
        self.step_table.verticalHeader().setDefaultSectionSize(18)
        f = self.step_table.font()
        f.setPointSizeF(max(7.0, f.pointSizeF() - 1))
        self.step_table.setFont(f)
        self.step_table.horizontalHeader().setFont(f)
        self.step_table.setMinimumWidth(200)
        self.step_table.setMinimumHeight(self.step_table.horizontalHeader().sizeHint().height() + 2
                                         + STEP_ROWS_MIN * self.step_table.verticalHeader().defaultSectionSize())
        v.addWidget(self.step_table, 1)
        pw = QtWidgets.QWidget()
        body = QtWidgets.QHBoxLayout(pw)
        body.setContentsMargins(0, 2, 0, 0)
        body.setSpacing(2)
        self.count_plot, self.count_pi, _ = plain_plot("step", "count", cache=False)
        self.count_pi.setLogMode(False, True)
        self.count_plot.setObjectName("workspaceStepCounts")
        self.count_plot.setMinimumSize(*STATS_PLOT_MIN)
        self.angle_plot, self.angle_pi, _ = plain_plot("step", "smallest angle (°)", cache=False)
        self.angle_plot.setObjectName("workspaceStepAngles")
        self.angle_plot.setMinimumSize(*STATS_PLOT_MIN)
        body.addWidget(self.count_plot, 1)
        body.addWidget(self.angle_plot, 1)
        return w, pw

    def _set_enabled(self, on: bool) -> None:
        for w in (self.colour_box, self.level_slider, self.level_box, self.clear_button, self.mark_button,
                  self.refine_button):
            w.setEnabled(on)
        self.act_refine.setEnabled(on)

    def _show_placeholder(self) -> None:
        self.placeholder.setText("No mesh open: File > Open mesh… (Ctrl+Shift+O),\n"
                                 "drop a mesh file on the window, or Help > Open sample mesh")
        self.placeholder.setPos(0, 0)
        self.vb.setRange(xRange=(-1, 1), yRange=(-1, 1))
        self.colorbar.setVisible(False)
        self.caption.setText("<b>Mesh workspace</b>: no mesh open.")
        self.stats_caption.setText("")

    # ---------------------------------------------------------------- reading
    @property
    def path(self) -> str | None:
        return None if self.mesh is None else self.mesh.path

    @property
    def busy(self) -> bool:
        return self._job is not None

    @property
    def step(self) -> int:
        return 0 if self.state is None else self.state.step

    def open_path(self, path, skip_degenerate: bool = False, steps=()) -> None:
        """Read, check and analyse ``path`` in the worker, then replay the local refinement
        ``steps`` (the elements marked at each, as :attr:`MeshState.marks`: a session's);
        ``meshOpened`` or ``failed`` follows."""
        path = os.fspath(path)
        steps = [np.asarray(ids, dtype=np.int64) for ids in steps]
        levels = SERIES_LEVELS
        session = self._session + 1
        alt = self.alt_box.isChecked()
        mode = self.mode
        rgba = viridis_rgba() if not alt else None  # plain RGBA: the worker touches no Qt

        def work(progress, cancel):
            progress(0.05)
            mesh = read_mesh(path, skip_degenerate=skip_degenerate)
            if cancel():
                return None
            progress(0.3)
            report = analyze_mesh(mesh, 0)
            if cancel():
                return None
            progress(0.7)
            series = report.level_series(list(levels))
            local = rivara.from_trimesh(mesh, report=report)  # (the elements' triples: the report's)
            rows = [rivara.stats(local).as_dict()]
            state = MeshState(session, mesh, local, mesh, report, series, np.arange(mesh.n_elements), rows,
                              fields=cell_fields(path))
            for k, ids in enumerate(steps):
                state = _replay_step(state, k, ids, levels)
                if cancel():
                    return None
            state.grid = ElementGrid(state.mesh.points, state.mesh.triangles)
            progress(0.9)
            if alt:
                state.alt = run_alternative(state, cancel=cancel)
            # level 0's statistics and colours here, not on the window's thread after the job
            # (a million elements: ~0.3 s of the freeze at open)
            col = colouring(state.mesh, state.report, mode, 0) if mode in COLOURINGS else None
            binned = value_colours(col.values, mode, rgba) if col is not None and col.values is not None \
                and rgba is not None else None
            state.opened = (state.report.stats_at(0), (mode, col, binned))
            progress(1.0)
            return state

        self._start("open", f"Reading and analysing {os.path.basename(path)}…", work)

    def cancel(self) -> None:
        """Cancel the running job: what is shown stays as it was."""
        if self._job is not None:
            kind = self._job_kind
            self._job.detach()
            self._job = None
            self._pending_level = None
            self.progress_row.setVisible(False)
            if kind == "alt":
                self.alt_box.blockSignals(True)
                self.alt_box.setChecked(False)
                self.alt_box.blockSignals(False)
            self._caption()

    def _start(self, kind: str, text: str, work) -> None:
        if self._job is not None:
            self._job.detach()
        job = BackgroundJob(work)
        self._job, self._job_kind = job, kind
        alive = while_alive(self)
        job.attach(self, progressed=alive(self._progressed), succeeded=alive(lambda r, j=job: self._done(j, r)),
                   cancelled=alive(lambda j=job: self._ended(j)), failed=alive(lambda t, j=job: self._failed(j, t)))
        self.progress.setFormat(text + " %p%")
        self.progress.setValue(0)
        self._place_progress()
        self.progress_row.setVisible(True)
        job.start()

    def eventFilter(self, obj, ev) -> bool:  # noqa: N802 - Qt's name
        if ev.type() == QtCore.QEvent.Type.Resize and obj is getattr(self, "plot", None):
            self._place_progress()
        return False

    def _place_progress(self) -> None:
        """The progress bar and Cancel across the top of the mesh plot."""
        h = self.progress_row.sizeHint().height()
        self.progress_row.setGeometry(2, 2, max(1, self.plot.width() - 4), h)
        self.progress_row.raise_()

    def _progressed(self, f: float) -> None:
        self.progress.setValue(int(round(100 * f)))

    def _ended(self, job) -> None:
        if job is self._job:
            self._job = None
            self.progress_row.setVisible(False)
            if self._pending_level is not None:
                (m,), self._pending_level = self._pending_level, None
                self._start_level(m)

    def _failed(self, job, text: str) -> None:
        if job is not self._job:
            return
        kind = self._job_kind
        self._ended(job)
        if kind == "open":
            self.failed.emit(text)
        elif kind == "level":
            self.stats_caption.setText(f"{level_name(self.level).capitalize()}: {text}")
        else:
            self.message.emit(text)

    def _done(self, job, result) -> None:
        if job is not self._job:
            return
        kind = self._job_kind
        self._job = None
        self.progress_row.setVisible(False)
        if result is None:
            return
        if kind == "open":
            self._opened(result)
        elif kind == "refine":
            before, after = result
            if before is self.state:
                self.doc.undo_stack.push(_StepCommand(self, before, after, f"Refine step {after.step}"))
        elif kind == "alt":
            state, alt = result
            state.alt = alt
            if state is self.state:
                self._draw_alternative()
                self._draw_steps()
                if self._shown_level != 0:  # its faces at the level shown, as fourtle's
                    self._pending_level = (self._shown_level,)
                else:
                    self._recolour()
        else:
            self._level_done(*result)
        if self._pending_level is not None and self._job is None:
            (m,), self._pending_level = self._pending_level, None
            self._start_level(m)

    def _opened(self, state: MeshState) -> None:
        self._session = state.session
        self.field_box.clear()
        self.field_box.addItems(state.fields)
        self._apply_state(state, fit=True)
        self.meshOpened.emit(self.mesh.path or "")

    def _apply_state(self, state: MeshState, fit: bool = False) -> None:
        """Show ``state``: its mesh at level 0, no marks; the undo commands call this."""
        self.state = state
        self.caption.let_shrink()
        self.mesh, self.report, self.series = state.mesh, state.report, state.series
        self.refined, self.alt_refined, self.drawn_level, self.selected = None, None, 0, None
        self._shown_level = 0
        self._pending_level = None
        self.marked = np.zeros(state.mesh.n_elements, bool)
        self.recipe = []
        self.placeholder.setText("")
        opened, state.opened = state.opened, None
        self.stats = opened[0] if opened is not None else self.report.stats_at(0)
        self._set_enabled(True)
        self.level_box.blockSignals(True)
        self.level_slider.blockSignals(True)
        self.level_box.setValue(0)
        self.level_slider.setValue(0)
        self.level_box.blockSignals(False)
        self.level_slider.blockSignals(False)
        self.level_line.setValue(0)
        self.faces.set_highlight(None)
        self.cert_panel.set_state(state)
        self._cert_wanted()
        self._sync_modes()
        self._draw_alternative()
        self._recolour(fit=fit, precomputed=opened[1] if opened is not None else (None, None, None))
        self._draw_marks()
        self._draw_stats()
        self._draw_series()
        self._draw_steps()
        if state.step and not fit and self.tabs.currentIndex() == 0:
            self.tabs.setCurrentIndex(1)
        self.stepChanged.emit(state.step)

    def _sync_modes(self) -> None:
        """The "where from" colour mode exists once a step has been made."""
        has = self.colour_box.findData(ORIGIN_MODE[0]) >= 0
        want = self.state is not None and self.state.step > 0
        if want and not has:
            self.colour_box.addItem(ORIGIN_MODE[1], ORIGIN_MODE[0])
        elif has and not want:
            self.colour_box.blockSignals(True)
            if self.mode == ORIGIN_MODE[0]:
                self.colour_box.setCurrentIndex(0)
            self.colour_box.removeItem(self.colour_box.findData(ORIGIN_MODE[0]))
            self.colour_box.blockSignals(False)

    # ---------------------------------------------------------------- levels
    def set_level(self, m: int | None) -> None:
        """Show level ``m`` (``None``: the limit)."""
        self.level_box.setValue(LIMIT_LEVEL if m is None else int(m))

    @property
    def level(self) -> int | None:
        """The level asked for (``None``: the limit)."""
        v = self.level_box.value()
        return None if v == LIMIT_LEVEL else v

    @property
    def shown_level(self) -> int | None:
        """The level whose statistics and colours are shown (``None``: the limit)."""
        return self._shown_level

    def _slider_position(self, v: int) -> int:
        return SLIDER_LEVELS + 1 if v == LIMIT_LEVEL else min(v, SLIDER_LEVELS)

    def _slider_moved(self, pos: int) -> None:
        v = LIMIT_LEVEL if pos > SLIDER_LEVELS else pos
        if self._slider_position(self.level_box.value()) != pos:
            self.level_box.setValue(v)

    def _box_changed(self, v: int) -> None:
        self.level_slider.blockSignals(True)
        self.level_slider.setValue(self._slider_position(v))
        self.level_slider.blockSignals(False)
        self._level_requested(None if v == LIMIT_LEVEL else v)

    def _level_requested(self, m: int | None) -> None:
        if self.mesh is None:
            return
        if self._job is not None:
            if self._job_kind != "level":
                return
            self._pending_level = (m,)  # the latest wins; a job in flight is not interrupted mid-refine
            return
        self._start_level(m)

    def drawable(self, m: int | None, mesh=None) -> bool:
        """Whether level ``m`` of ``mesh`` (the workspace's) is drawn as its refined faces."""
        mesh = self.mesh if mesh is None else mesh
        return m is not None and mesh is not None and mesh.n_elements * 4**m <= FACE_BUDGET and can_refine()

    def _start_level(self, m: int | None) -> None:
        mesh, report = self.mesh, self.report
        alt = self._alt_shown()
        draw = bool(m) and self.drawable(m)
        draw_alt = draw and alt is not None and alt.mesh is not None and self.drawable(m, alt.mesh)
        mode = self.mode
        # the viridis bins as plain RGBA (the worker touches no Qt); scikit-fem's mesh beside shares
        # the scale, so its colours are made with both meshes' values (in :meth:`_recolour`)
        rgba = viridis_rgba() if alt is None else None

        def work(progress, cancel):
            progress(0.1)
            stats = report.stats_at(0 if m is None else m)  # the limit: its histogram is level 0's report
            if cancel():
                return None
            progress(0.4)
            refined = _refine(mesh, m, report) if draw else None
            if cancel():
                return None
            progress(0.8)
            alt_refined = _refine(alt.mesh, m, alt.report) if draw_alt else None
            # the colours of the mode shown at this level (a million elements' values: ~0.2 s)
            col = colouring(mesh, report, mode, m, refined) if mode in COLOURINGS else None
            # and their colour bins and each face's colour (a million faces: ~40 ms the GUI thread
            # spent after the job, while the worker's Python held the interpreter half the time)
            binned = value_colours(col.values, mode, rgba) if col is not None and col.values is not None \
                and rgba is not None else None
            progress(1.0)
            return m, stats, refined, alt_refined, (mode, col, binned)

        self._start("level", f"{level_name(m).capitalize()}…", work)

    def _level_done(self, m: int | None, stats, refined, alt_refined=None, colours=(None, None, None)) -> None:
        self.stats = stats
        self.refined, self.alt_refined = refined, alt_refined
        self._shown_level = m
        self.drawn_level = m if refined is not None else 0
        self._recolour(precomputed=colours)
        self._draw_marks()
        self._draw_stats()
        self.level_line.setValue(SERIES_LEVELS[-1] if m is None else m)
        self.level_line.setVisible(m is None or m <= 40)

    # ---------------------------------------------------------------- colours
    @property
    def mode(self) -> str:
        return self.colour_box.currentData()

    def set_mode(self, key: str) -> None:
        i = self.colour_box.findData(key)
        if i < 0:
            raise ValueError(f"no colour mode {key!r} now")
        self.colour_box.setCurrentIndex(i)

    def _alt_shown(self) -> Alternative | None:
        """scikit-fem's mesh when it is shown beside this one."""
        alt = self.state.alt if self.state is not None and self.alt_box.isChecked() else None
        return alt if alt is not None and alt.report is not None else None

    def _category_codes(self, report, mode: str, col: Colouring, refined, origin=None) -> np.ndarray:
        """Per drawn face, the code of its category (an ending case, or where the last step made it)."""
        if mode == "ending_case":
            per = np.asarray(report.per_element(mode), dtype=np.int64)
        elif origin is not None:
            per = np.asarray(origin, dtype=np.int64)
        else:  # scikit-fem's mesh says nothing of where a triangle came from
            per = np.full(report.n_elements, -1, dtype=np.int64)
        return per[np.asarray(refined.element)] if refined is not None else per

    def _recolour(self, fit: bool = False, precomputed=(None, None, None)) -> None:
        """Colour the faces (and scikit-fem's beside, on the same scale) by the mode at the level shown."""
        if self.mesh is None:
            return
        mode, level = self.mode, self._shown_level
        alt = self._alt_shown()
        cert = mode in CERT_KEYS
        lut = pbinned = None
        if cert:  # the certificate's values (scikit-fem's mesh beside has none: drawn grey)
            self._cert_wanted()
            ours = cert_colouring(self.mesh, self.cert_panel.element_values(mode), self.refined)
            theirs = None
        else:
            pmode, pcol, pbinned = precomputed  # the level job's, of this mode
            mine = pmode == mode and pcol is not None
            ours = pcol if mine else colouring(self.mesh, self.report, mode, level, self.refined)
            theirs = colouring(alt.mesh, alt.report, mode, level, self.alt_refined) if alt is not None else None
            if not (mine and theirs is None):
                pbinned = None
        if ours.values is None:
            if cert:  # until the certificate is computed
                bins = np.zeros(len(ours.triangles), np.int64)
                self.categories = ["certificate being computed…" if self.cert_panel.busy
                                   else "no certificate (Certificate tab: Certify)"]
                colours = ["#cccccc"]
                alt_bins = None
            elif mode == "ending_case":
                a = self._category_codes(self.report, mode, ours, self.refined)
                b = (self._category_codes(alt.report, mode, theirs, self.alt_refined) if theirs is not None
                     else np.zeros(0, np.int64))
                codes, allbins = style.category_bins(np.concatenate([a, b]))
                self.categories = [ending_case_name(c) for c in codes]
                colours = style.category_colours(len(codes))
                bins, alt_bins = allbins[:len(a)], allbins[len(a):]
            else:
                bins = self._category_codes(self.report, mode, ours, self.refined, self.state.local.origin)
                self.categories = list(rivara.ORIGIN_NAMES)
                colours = list(_ORIGIN_COLOURS) + ["#eeeeee"]
                alt_bins = np.full(len(theirs.triangles) if theirs is not None else 0, len(_ORIGIN_COLOURS))
            self.value_range = None
        elif pbinned is not None:  # binned by the level job: the same numbers as below
            (lo, hi), bins, lut = pbinned
            self.value_range = (lo, hi)
            self.categories = []
            alt_bins = None
            colours = list(style.viridis_bins())
        else:
            both = [ours.values] + ([theirs.values] if theirs is not None else [])
            lo = float(min(v.min() for v in both))
            hi = float(max(v.max() for v in both))
            self.value_range = (lo, hi)
            self.categories = []
            integer = mode in INTEGER_MODES
            bins = style.value_bins(ours.values, lo, hi, integer=integer)
            alt_bins = style.value_bins(theirs.values, lo, hi, integer=integer) if theirs is not None else None
            colours = list(style.viridis_bins())
        self.drawn = ours
        self.face_bins, self.face_colours = np.asarray(bins), [QtGui.QColor(c).name() for c in colours]
        grid = self.state.grid if self.refined is None else None  # the level-0 elements' grid
        self.faces.set_faces(ours.points, ours.triangles, np.asarray(bins), colours, ours.outlines, grid=grid, lut=lut)
        if theirs is not None:
            self.alt_faces.set_faces(theirs.points, theirs.triangles, np.asarray(alt_bins), colours, theirs.outlines)
        elif alt is not None:  # a certificate mode: scikit-fem's mesh has no certificate, drawn grey
            geo = cert_colouring(alt.mesh, None, self.alt_refined)
            self.alt_faces.set_faces(geo.points, geo.triangles, np.zeros(len(geo.triangles), np.int64), ["#dddddd"],
                                     geo.outlines)
        self._draw_key(mode, colours)
        if fit:
            self.fit()
        self._caption()

    def _cert_wanted(self) -> None:
        """The certificate is computed once it is shown: its tab, or one of its colour modes."""
        if self.state is not None and (self.tabs.currentWidget() is self.cert_panel or self.mode in CERT_KEYS):
            self.cert_panel.ensure()

    def _cert_ready(self) -> None:
        if self.mode in CERT_KEYS:
            self._recolour()

    def _draw_key(self, mode: str, colours) -> None:
        """The colour bar (scikit-fem's beside shows the same one: one scale for both meshes, and the
        two plots keep one size) or the legend of the categories."""
        self.legend.clear()
        alt = self._alt_shown() is not None
        if self.value_range is None:
            self.colorbar.setVisible(False)
            self.alt_colorbar.setVisible(False)
            for c, name in zip(colours, self.categories):
                self.legend.addItem(pg.BarGraphItem(x=[0], height=[0], width=1, brush=pg.mkBrush(c)), name)
            self.legend.setVisible(True)
            return
        lo, hi = self.value_range
        if hi <= lo:
            hi = lo + (1.0 if mode == "K" else 1e-9)
        for bar in (self.colorbar, self.alt_colorbar):
            bar.setLevels((lo, hi))
            bar.axis.setLabel(bar_label(mode, self._shown_level))
        self.colorbar.setVisible(True)
        self.alt_colorbar.setVisible(alt and mode not in CERT_KEYS)  # scikit-fem's mesh has no certificate
        self.legend.setVisible(False)

    def fit(self) -> None:
        """Show the whole mesh (and follow the plot's size until the view is panned or zoomed)."""
        if self.mesh is not None:
            self._auto_fit = True
            self._fit()

    def show_region(self, x0: float, x1: float, y0: float, y1: float) -> None:
        """Show the region (as a zoom by the user would: the view then stays where it is)."""
        self._auto_fit = False
        self.vb.setRange(xRange=(x0, x1), yRange=(y0, y1), padding=0)

    def _resized(self) -> None:
        if self._auto_fit and self.mesh is not None:
            self._fit()

    def _fit(self) -> None:
        pts = self.mesh.points
        c = getattr(self, "_fit_bounds", None)  # each resize fits: the bounds once a mesh
        if c is None or c[0] is not pts:
            c = self._fit_bounds = (pts, *_lo_hi(pts))
        _, lo, hi = c
        pad = 0.04 * float(max(hi / 2 - lo / 2))
        # safe_range: pyqtgraph's pixels per unit overflow for a mesh 1e-320 wide (or 1e308)
        self.vb.setRange(xRange=safe_range(lo[0], hi[0], pad), yRange=safe_range(lo[1], hi[1], pad), padding=0)

    # ---------------------------------------------------------------- captions and plots
    def _caption(self) -> None:
        if self.mesh is None:
            return
        m = self._shown_level
        per_face = self.drawn is not None and self.drawn.per_face
        if m == 0:  # level 1's text takes its lines now: the first level change lays nothing out
            n4 = self.mesh.n_elements * 4
            self.caption.reserve(self._caption_text(1, n4 if self.drawable(1) else None, per_face))
        self.caption.setText(self._caption_text(m, None if self.refined is None else len(self.refined.triangles),
                                                per_face))

    def _caption_text(self, m: int | None, faces: int | None, per_face: bool) -> str:
        """The caption at level ``m`` with ``faces`` refined faces drawn (``None``: the level-0 elements)."""
        n = self.mesh.n_elements
        name = os.path.basename(self.mesh.path or "mesh")
        what = mode_text(self.mode, m, per_face)
        if faces is not None:
            drawn = f"level {m} drawn: {grouped(faces)} faces" + (
                "" if per_face else ", each coloured by its level-0 element")
        elif m is None:
            drawn = "the limit: the level-0 elements are drawn"
        elif m > 0:
            why = (f"more than {grouped(FACE_BUDGET)} faces" if n * 4**m > FACE_BUDGET or not can_refine()
                   else "being refined")
            drawn = f"level {m} is not drawn face by face ({why}): the level-0 elements are drawn"
        else:
            drawn = "level 0"
        sel = ""
        if self.selected is not None:
            eid = int(self.mesh.element_ids[self.selected])
            sel = f" · element {grouped(eid)} selected" + (" (the document's triangle)" if self.selection_is_document()
                                                           else "")
        skipped = f", {grouped(len(self.mesh.skipped))} degenerate skipped" if self.mesh.skipped else ""
        step = f" after {self.step} local step{'s' if self.step != 1 else ''}" if self.step else ""
        return (f"<b>{name}</b>{step}: {grouped(n)} elements{skipped} · {drawn}{self.picture_text()} · "
                f"colour: {what}{sel}")

    def picture_text(self) -> str:
        """What the plot draws of a large mesh (a picture, not the faces one by one), "" else."""
        if not self.faces.image_mode:
            return ""
        r = self.faces.drawn_picture()
        if r is None:
            return " (as a picture: being drawn…)"
        w, h = r.size
        where = "the region in view" if r is self.faces.view else "the whole mesh"
        return (f" (as a picture, {grouped(w)}×{grouped(h)} px of {where}: each pixel the colour of the face at its "
                f"centre, a face smaller than a pixel at its centre's; outlines where faces are ≥ {OUTLINE_MIN_PX} px "
                "wide: zoom in)")

    def selection_is_document(self) -> bool:
        if self.selected is None:
            return False
        mine = tuple(self.report.shapes[int(self.report.element_shape[self.selected])])
        return tuple(sorted(self.doc.triangle.edge_squares, reverse=True)) == mine

    def _draw_stats(self) -> None:
        st = self.stats
        if st is None:
            return
        h = st.histogram
        edges = np.asarray(h["edges_deg"], dtype=np.float64)
        centres = (edges[:-1] + edges[1:]) / 2
        w = np.diff(edges)
        n = self.report.n_elements
        f0 = np.array([c / n for c in h["level_0"]], dtype=np.float64)
        total = st.triangles
        fm = np.array([c / total for c in h["level_m"]], dtype=np.float64)
        fl = np.asarray(h["limit_fraction"], dtype=np.float64)
        level = self._shown_level
        same = level in (0, None)  # level 0 and the limit have no bars of their own
        if same:
            self.bars0.setOpts(x=centres, height=f0, width=w * 0.7)
        else:
            self.bars0.setOpts(x=centres - w * 0.2, height=f0, width=w * 0.38)
            self.barsm.setOpts(x=centres + w * 0.2, height=fm, width=w * 0.38)
        self.barsm.setVisible(not same)
        self.limit_curve.setData(centres, fl)
        key = "<span style='color:#888'>■</span> level 0"
        if not same:
            key += f" &nbsp;<span style='color:{_LEVELM}'>■</span> level {level}"
        self.hist_pi.setTitle(key + f" &nbsp;<span style='color:{_LIMIT}'>●</span> limit", size="8pt", color="k")
        self.hist_pi.setXRange(float(edges[0]), float(edges[-1]), padding=0.02)
        self.hist_pi.setYRange(0, max(float(f0.max()), float(fm.max()), float(fl.max()), 1e-9) * 1.08, padding=0)
        a = st.smallest_angle_deg
        fb = st.fraction_below
        if level is None:
            self.stats_caption.setText(
                f"<b>The limit</b> (exact, Corollary 11): worst smallest angle {a['limit']:.3f}° "
                f"(level 0: {a['level_0']:.3f}°)<br>below {st.threshold_deg:g}°: level 0 "
                f"{float(fb['level_0']):.2%}, limit {float(fb['limit']):.2%}")
            return
        tri = (f"{grouped(total)}" if total < 10**15 else f"{grouped(n)} × 4^{st.level}")
        lv = f", level {st.level} {float(fb['level_m']):.2%}" if st.level else ""
        below = f"<br>below {st.threshold_deg:g}°: level 0 {float(fb['level_0']):.2%}{lv}, limit {float(fb['limit']):.2%}"
        other = f"level 0: {a['level_0']:.3f}°, " if st.level else ""
        self.stats_caption.setText(
            f"<b>Level {st.level}</b> (exact): {tri} triangles<br>worst smallest angle {a['level_m']:.3f}° "
            f"({other}limit: {a['limit']:.3f}°){below}")

    def _draw_series(self) -> None:
        s = self.series
        if s is None:
            self.worst_curve.setData([], [])
            self.mean_curve.setData([], [])
            self.series_pi.setTitle("worst and mean smallest angle: not available", size="8pt", color="k")
            return
        self.series_pi.setTitle(f"<span style='color:{_LIMIT}'>━</span> worst &nbsp;<span style='color:{_LEVELM}'>"
                                f"━</span> mean", size="8pt", color="k")
        lv = np.asarray(s["levels"], dtype=np.float64)
        keep = lv <= 40  # the levels beyond are the limit, within the plot's width
        self.worst_curve.setData(lv[keep], np.asarray(s["worst"], dtype=np.float64)[keep])
        if "mean" in s:
            self.mean_curve.setData(lv[keep], np.asarray(s["mean"], dtype=np.float64)[keep])

    # ---------------------------------------------------------------- the steps
    def step_rows(self) -> list[tuple[str, dict]]:
        """The rows of the step table: ``("4T-LE", row)`` per step, with scikit-fem's after each."""
        if self.state is None:
            return []
        alt = self.state.alt if self.alt_box.isChecked() else None
        out = []
        for k, r in enumerate(self.state.rows):
            out.append(("4T-LE", r))
            if alt is not None and k < len(alt.rows):
                out.append(("RGB", alt.rows[k]))
        return out

    def _draw_steps(self) -> None:
        rows = self.step_rows()
        t = self.step_table
        t.setRowCount(len(rows))
        for i, (method, r) in enumerate(rows):
            for j, (key, _) in enumerate(_STEP_COLUMNS):
                if key == "step":
                    text = f"{r['step']}" if method == "4T-LE" else f"{r['step']} RGB"
                else:
                    v = r.get(key)
                    text = ("—" if v is None else f"{v:.3f}" if key == "smallest_angle_deg" else grouped(int(v)))
                it = QtWidgets.QTableWidgetItem(text)
                it.setTextAlignment(QtCore.Qt.AlignmentFlag.AlignRight | QtCore.Qt.AlignmentFlag.AlignVCenter)
                if method == "RGB":
                    it.setForeground(QtGui.QBrush(QtGui.QColor("#666")))
                t.setItem(i, j, it)
        if rows:
            t.scrollToBottom()
        # the plots: fourtle solid, scikit-fem dashed
        for pi in (self.count_pi, self.angle_pi):
            pi.clear()
        if self.state is None:
            return
        ours = self.state.rows
        alt = self.state.alt.rows if self.state.alt is not None and self.alt_box.isChecked() else None
        steps = np.arange(len(ours), dtype=np.float64)
        legend = []
        counts: list[float] = []
        for key, name in (("elements", "elements"), ("distinct_shapes", "shapes"), ("from_marked", "marked"),
                          ("from_propagation", "propag.")):
            c = _STEP_COLOURS[key]
            y = np.array([r[key] for r in ours], dtype=np.float64)
            counts.extend(y[y > 0].tolist())
            pos = y > 0  # a log axis: steps that made none are left out
            self.count_pi.plot(steps[pos], y[pos], pen=pg.mkPen(c, width=2), symbol="o", symbolSize=5,
                               symbolBrush=c, symbolPen=None)
            legend.append(f"<span style='color:{c}'>━</span> {name}")
            if alt is not None and key in ("elements", "distinct_shapes"):
                ya = np.array([r[key] for r in alt], dtype=np.float64)
                counts.extend(ya[ya > 0].tolist())
                self.count_pi.plot(np.arange(len(alt), dtype=np.float64), ya,
                                   pen=pg.mkPen(c, width=2, style=QtCore.Qt.PenStyle.DashLine))
        self._count_ticks(counts)
        self.count_pi.setTitle(" ".join(legend[:2]) + (" (RGB ╌)" if alt is not None else "") + "<br>new: "
                               + " ".join(legend[2:]), size="8pt", color="k")
        y = np.array([r["smallest_angle_deg"] for r in ours], dtype=np.float64)
        self.angle_pi.plot(steps, y, pen=pg.mkPen("k", width=2), symbol="o", symbolSize=5, symbolBrush="k",
                           symbolPen=None)
        half = ours[0]["smallest_angle_deg"] / 2
        self.angle_pi.addItem(pg.InfiniteLine(half, angle=0, pen=pg.mkPen("#999", style=QtCore.Qt.PenStyle.DotLine)))
        title = "<span style='color:#000'>━</span> fourtle <span style='color:#999'>┈</span> half of step 0"
        if alt is not None:
            ya = np.array([r["smallest_angle_deg"] for r in alt], dtype=np.float64)
            self.angle_pi.plot(np.arange(len(alt), dtype=np.float64), ya,
                               pen=pg.mkPen("#D55E00", width=2, style=QtCore.Qt.PenStyle.DashLine))
            title += "<br><span style='color:#D55E00'>╌</span> scikit-fem RGB"
        self.angle_pi.setTitle(title, size="8pt", color="k")
        n = max(len(ours), len(alt) if alt else 0)
        for pi in (self.count_pi, self.angle_pi):
            pi.setXRange(0, max(n - 1, 1), padding=0.06)
            every = max(1, (n - 1) // 8 + 1)  # whole steps, at most about 9 labels
            pi.getAxis("bottom").setTicks([[(float(k), str(k)) for k in range(0, max(n, 2), every)]])
        lo = min([half] + list(y) + ([r["smallest_angle_deg"] for r in alt] if alt else []))
        hi = max(list(y) + ([r["smallest_angle_deg"] for r in alt] if alt else []))
        self.angle_pi.setYRange(lo, hi, padding=0.1)

    def _count_ticks(self, counts: list[float]) -> None:
        """The log axis of the counts labelled at whole decades only (1, 10, 100, 1 000 …), every
        second or third when they would crowd: pyqtgraph's own log ticks printed 2 … 9 over them."""
        axis = self.count_pi.getAxis("left")
        if not counts:
            axis.setTicks(None)
            return
        lo, hi = int(np.floor(np.log10(min(counts)))), int(np.ceil(np.log10(max(counts))))
        hi = max(hi, lo + 1)
        room = max(1, int(self.count_plot.height() * 0.7) // 22)  # a label needs ~22 px of height
        every = max(1, -(-(hi - lo + 1) // room))
        major = [(float(k), grouped(10**k)) for k in range(lo, hi + 1) if (k - lo) % every == 0]
        minor = [(float(k), "") for k in range(lo, hi + 1) if (k - lo) % every]
        axis.setTicks([major, minor])
        self.count_pi.setYRange(lo, hi, padding=0.04)

    def _draw_alternative(self) -> None:
        """scikit-fem's plot beside fourtle's (or not), the two of one size, with their titles; the
        faces are coloured by :meth:`_recolour`."""
        alt = self._alt_shown()
        show = alt is not None
        if show and not self.alt_plot.isVisible():
            self.alt_plot.setVisible(True)
        self.alt_plot.setVisible(show)
        if show:
            self.equal_sizes()
            sa = self.state.rows[-1]["smallest_angle_deg"]
            self.pi.setTitle(f"fourtle 4T-LE<br>{grouped(self.mesh.n_elements)} elements · min {sa:.2f}°", size="8pt",
                             color="k")
            self.alt_pi.setTitle(f"scikit-fem RGB<br>{grouped(alt.mesh.n_elements)} elements · min "
                                 f"{alt.angles.min():.2f}°", size="8pt", color="k")
            self._follow()
        else:
            self.pi.setTitle(None)

    def equal_sizes(self) -> None:
        """fourtle's and scikit-fem's plots of one size (each keeps the room of a colour bar: one
        shows the scale both share)."""
        total = sum(self.mesh_split.sizes())
        if total > 0:
            self.mesh_split.setSizes([total // 2, total - total // 2])

    def _follow(self) -> None:
        if self.alt_plot.isVisible():
            (x0, x1), (y0, y1) = self.vb.viewRange()
            self.alt_vb.setRange(xRange=(x0, x1), yRange=(y0, y1), padding=0)

    def _alt_toggled(self, on: bool) -> None:
        if self.state is None:
            return
        if on and self.state.alt is None:
            if self._job is not None:
                self.message.emit("The workspace is busy; scikit-fem's refinement follows when it is done: toggle again.")
                self.alt_box.blockSignals(True)
                self.alt_box.setChecked(False)
                self.alt_box.blockSignals(False)
                return
            state = self.state

            def work(progress, cancel):
                progress(0.1)
                return state, run_alternative(state, cancel=cancel)

            self._start("alt", "scikit-fem RGB refinement…", work)
            return
        self._draw_alternative()
        self._draw_steps()
        if on and self._shown_level != 0:  # scikit-fem's faces at the level shown
            self._level_requested(self._shown_level)
        else:
            self._recolour()

    def refine_marked(self) -> bool:
        """One local refinement step of the marked elements, in the worker; the step is pushed on
        the window's undo stack when it is done.  False, with a message, when there is nothing to do."""
        if self.state is None:
            self.message.emit("Open a mesh first: there is nothing to refine.")
            return False
        if self._job is not None:
            self.message.emit("The workspace is busy: refine when it is done (or Cancel).")
            return False
        if not self.marked.any():
            self.message.emit("No element is marked: mark by a click, a box, the brush or a criterion first.")
            return False
        before, mask, recipe = self.state, self.marked.copy(), list(self.recipe)
        alt = self.alt_box.isChecked() and skfem_available()
        levels = SERIES_LEVELS

        def work(progress, cancel):
            progress(0.05)
            local, info = rivara.refine_step(before.local, mask)
            progress(0.3)
            mesh = from_local(local, path=before.base.path)
            report = analyze_mesh(mesh, 0)
            if cancel():
                return None
            progress(0.6)
            series = report.level_series(list(levels))
            after = MeshState(before.session, before.base, local, mesh, report, series,
                              np.asarray(before.initial)[local.parent], before.rows + [rivara.stats(local, info).as_dict()],
                              before.recipes + [recipe], before.locals_ + [before.local], before.fields,
                              marks=before.marks + [np.flatnonzero(mask)])
            after.grid = ElementGrid(mesh.points, mesh.triangles)
            progress(0.8)
            if alt:
                after.alt = run_alternative(after, before.alt, cancel=cancel)
            progress(1.0)
            return before, after

        self._start("refine", f"Refining {grouped(int(mask.sum()))} marked elements…", work)
        return True

    # ---------------------------------------------------------------- marking
    def _mark(self, mask: np.ndarray, entry, what: str) -> bool:
        """Add ``mask`` to the marked set (``entry`` is its step in the recipe)."""
        if not mask.any():
            self.message.emit(f"The marking ({what}) names no element: nothing marked.")
            return False
        self.marked = self.marked | mask
        self.recipe.append(entry)
        self._draw_marks()
        return True

    def mark_elements(self, ids, what: str = "by hand") -> bool:
        ids = np.asarray(sorted(set(int(i) for i in ids)), dtype=np.int64)
        mask = np.zeros(self.mesh.n_elements, bool)
        mask[ids] = True
        return self._mark(mask, ("hand_add", ids), what)

    def toggle_mark(self, e: int) -> None:
        self.marked[int(e)] = not self.marked[int(e)]
        self.recipe.append(("hand_toggle", np.array([int(e)], dtype=np.int64)))
        self._draw_marks()

    def clear_marks(self) -> None:
        if self.mesh is None:
            return
        self.marked = np.zeros(self.mesh.n_elements, bool)
        self.recipe = []
        self._draw_marks()

    def _draw_marks(self) -> None:
        n = int(self.marked.sum()) if self.mesh is not None else 0
        if n and self.drawn_level == 0:
            self.faces.set_marked(self.mesh.points, self.mesh.triangles[self.marked])
        elif n and self.refined is not None:  # the level-m faces of the marked elements
            sel = self.marked[np.asarray(self.refined.element)]
            self.faces.set_marked(np.asarray(self.refined.points), np.asarray(self.refined.triangles)[sel])
        else:
            self.faces.set_marked(None, None)
        total = self.mesh.n_elements if self.mesh is not None else 0
        self.mark_label.setText(f"<b>{grouped(n)}</b> marked" if total else "0 marked")
        self.mark_label.setToolTip(f"{grouped(n)} of the {grouped(total)} elements marked for the next step")

    def criterion_spec(self) -> dict:
        """The criterion of the form as numbers (FourtleError with a sentence when one is not)."""
        from ...core.errors import FourtleError

        kind = self.criterion_box.currentData()
        edits = self.criterion_fields[kind]
        if kind in CRITERION_FIELDS:
            nums = []
            for (label, _), e in zip(CRITERION_FIELDS[kind], edits):
                try:
                    v = float(e.text().replace(",", ".").strip())
                except ValueError:
                    raise FourtleError(f"{label} = {e.text()!r} is not a number.") from None
                nums.append(v)
            if kind == "angle":
                return {"kind": kind, "deg": nums[0]}
            return {"kind": kind, "numbers": nums}
        how, value = edits
        try:
            v = float(value.text().replace(",", ".").strip())
        except ValueError:
            raise FourtleError(f"The {how.currentData()} {value.text()!r} is not a number.") from None
        if kind == "field":
            source = self.field_box.currentText().strip()
            if not source:
                fields = self.state.fields if self.state is not None else []
                raise FourtleError("Name a cell-data field of the mesh file" + (
                    f" ({', '.join(fields)})." if fields else ": this file has none (choose a .npy/.csv file)."))
        else:
            source = self.indicator_path
            if not source:
                raise FourtleError("Choose a .npy or .csv indicator file first.")
        values = read_indicator(source, self.state.base)
        return {"kind": kind, "source": os.path.basename(source), how.currentData(): v, "values": values}

    def mark_by_criterion(self) -> bool:
        """Add the elements the form's criterion names (of the mesh shown) to the marked set."""
        from ...core.errors import FourtleError

        if self.state is None:
            self.message.emit("Open a mesh first: there is nothing to mark.")
            return False
        try:
            spec = self.criterion_spec()
            st = self.state
            mask = criterion_mask(spec, self.mesh.points, self.mesh.triangles,
                                  lambda: rivara.smallest_angles_deg(st.local), st.initial)
        except FourtleError as e:
            self.message.emit(str(e))
            return False
        return self._mark(mask, ("criterion", spec), describe(spec))

    def _choose_indicator(self) -> None:
        path = ask_indicator_path(self)
        if path:
            self.indicator_path = path
            self.file_label.setText(os.path.basename(path))
            self.file_label.setToolTip(path)

    # ---------------------------------------------------------------- picking
    def element_at(self, x: float, y: float) -> int | None:
        """The element (index into the mesh's arrays) whose closed triangle holds ``(x, y)``."""
        if self.mesh is None:
            return None
        # the candidates of the point's cell of the mesh's grid (made in the worker with the mesh;
        # here once for a state that has none), tested as every element was: the same answer
        st = self.state
        if st.grid is None or st.grid.n != self.mesh.n_elements:
            st.grid = ElementGrid(self.mesh.points, self.mesh.triangles)
        return first_containing(self.mesh.points, self.mesh.triangles, x, y, st.grid.at(x, y))

    @property
    def tool(self) -> str:
        for key, b in self.tool_buttons.items():
            if b.isChecked():
                return key
        return "select"

    def set_tool(self, key: str) -> None:
        self.tool_buttons[key].setChecked(True)

    def _clicked(self, ev) -> None:
        if self.mesh is None or ev.button() != QtCore.Qt.MouseButton.LeftButton:
            return
        if not self.vb.sceneBoundingRect().contains(ev.scenePos()):
            return
        pt = self.vb.mapSceneToView(ev.scenePos())
        e = self.element_at(pt.x(), pt.y())
        if e is None:
            return
        ev.accept()
        ctrl = bool(ev.modifiers() & QtCore.Qt.KeyboardModifier.ControlModifier)
        if self.tool == "select" and not ctrl:
            self.select_element(e)
        else:
            self.toggle_mark(e)

    def _drag(self, ev) -> bool:
        """A drag on the mesh: a box (the Box tool, or Shift) or the brush marks; else the view pans."""
        if self.mesh is None or ev.button() != QtCore.Qt.MouseButton.LeftButton:
            return False
        if ev.isStart():
            shift = bool(ev.modifiers() & QtCore.Qt.KeyboardModifier.ShiftModifier)
            kind = "brush" if self.tool == "brush" else "box" if (self.tool == "box" or shift) else None
            if kind is None:
                return False
            self._drag_kind = kind
            self._brushed = set()
        kind = self._drag_kind
        if kind is None:
            return False
        a, b = ev.buttonDownPos(), ev.pos()
        if kind == "box":
            rect = QtCore.QRectF(a, b).normalized()
            self.band.setRect(rect)
            self.band.setVisible(not ev.isFinish())
            if ev.isFinish():
                self._drag_kind = None
                mask = marking.in_box(self.mesh.points, self.mesh.triangles, a.x(), a.y(), b.x(), b.y())
                self._mark(mask, ("hand_add", np.flatnonzero(mask)), "the box")
            return True
        px = self.vb.viewPixelSize()
        r = BRUSH_PX * float(max(px[0], px[1]))
        pts = [a, b] if ev.isStart() else [b]
        for q in pts:
            hit = marking.near_point(self.mesh.points, self.mesh.triangles, q.x(), q.y(), r)
            self._brushed.update(np.flatnonzero(hit).tolist())
        if self._brushed:
            live = self.marked.copy()
            live[list(self._brushed)] = True
            self.faces.set_marked(self.mesh.points, self.mesh.triangles[live]) if self.drawn_level == 0 else None
        if ev.isFinish():
            self._drag_kind = None
            if self._brushed:
                self.mark_elements(self._brushed, "the brush")
            else:
                self.message.emit("The brush passed over no element: nothing marked.")
        return True

    def select_element(self, e: int) -> None:
        """Element ``e`` (index into the mesh's arrays) becomes the document's triangle."""
        verts = self.mesh.points[self.mesh.triangles[e]]
        self.selected = int(e)
        self.faces.set_highlight(verts)
        eid = int(self.mesh.element_ids[e])
        tri = Triangle.from_vertices([(float(x), float(y)) for x, y in verts], name=f"element {grouped(eid)}")
        self.doc.set_triangle(tri, f"Mesh element {grouped(eid)}")
        self._caption()

    def _on_document(self, _a) -> None:
        if self.selected is not None:
            self._caption()

    def shutdown(self) -> None:
        self.cert_panel.shutdown()
        if self._job is not None:
            self._job.detach()
            self._job = None


def ask_indicator_path(parent) -> str | None:
    """An open-file dialog for an indicator array; ``None`` when cancelled.  Replaced in tests."""
    path, _ = QtWidgets.QFileDialog.getOpenFileName(parent, "Indicator per element", os.path.expanduser("~"),
                                                    "Indicator arrays (*.npy *.csv *.txt);;All files (*)")
    return path or None
