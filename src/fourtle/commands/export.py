"""``fourtle export``: a picture of one view, or of the whole window, without a screen.

The real window is built offscreen (as ``fourtle shot`` does) and the view is exported with the
window's own export code (:func:`fourtle.gui.actions.export.export_view`), so the file is what
File > Export writes.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys

from ..core import limits
from ..core.errors import InvalidInputError
from ._common import add_level_argument, add_triangle_arguments, number, triangle_from_args
from .shot import add_select_argument, check_output, check_pixels, check_select, parse_size, window_level

HELP = "write a picture (PNG or SVG) of one view or of the whole window, rendered offscreen"

#: the mesh view's colour modes (fourtle.gui.views.mesh_view.COLOUR_BY, without importing Qt)
COLOUR_BY = ("class", "smallest-angle")
#: views that a --zoom rectangle applies to (they have a data view box)
ZOOMABLE = ("editor", "shape", "mesh", "strip", "evolution", "counts-plot", "sequence-chart", "atlas")
VIEW_CHOICES = ("window", "editor", "shape", "mesh", "strip", "evolution", "counts-plot", "sequence-chart", "atlas")
WINDOW_SIZE = "1600x1000"
#: the layout size of one view exported without --size (then cropped to its content)
VIEW_SIZE = "900x600"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_triangle_arguments(p, session=True)
    add_level_argument(p, maximum=limits.MAX_WINDOW_LEVEL)
    p.add_argument("--view", required=True, choices=VIEW_CHOICES, type=str.lower,
                   help="what to draw: the whole window or one view")
    p.add_argument("--size", metavar="WxH",
                   help=f"picture size in pixels: the view is laid out at this size "
                        f"(default: a view is laid out at {VIEW_SIZE} and cropped to its content; "
                        f"the window at {WINDOW_SIZE})")
    p.add_argument("--scale", type=number, default=1.0, metavar="F",
                   help="PNG only: pixels per layout pixel, 0.1 to 8, for a sharper picture (default 1)")
    p.add_argument("--transparent", action="store_true", help="leave the background out")
    add_select_argument(p)
    shape = p.add_mutually_exclusive_group()
    shape.add_argument("--true-shape", dest="stretch", action="store_false", default=None,
                       help="mesh: draw the triangle at equal aspect (the default)")
    shape.add_argument("--stretch", dest="stretch", action="store_true", default=None,
                       help="mesh: stretch a very flat triangle across its longest side (labelled on the picture)")
    p.add_argument("--zoom", nargs=4, type=number, metavar=("X0", "Y0", "X1", "Y1"),
                   help="the data rectangle of the view to picture (mesh, editor, evolution, …); "
                        "the mesh is re-rendered at full resolution inside it")
    p.add_argument("--colour-by", choices=COLOUR_BY, type=str.lower, default=None,
                   help="mesh: colour faces by class (default) or by their class's smallest angle")
    p.add_argument("-o", "--output", required=True, metavar="FILE.(png|svg)",
                   help="the picture to write; PNG or SVG by extension")


def run(args: argparse.Namespace) -> int:
    # everything that can be checked is checked before the window is built (that takes seconds)
    out = args.output
    ext = check_output(out, (".png", ".svg"))
    if not (0.1 <= args.scale <= 8):
        raise InvalidInputError(f"--scale must be between 0.1 and 8, got {args.scale:g}.")
    if ext == ".svg" and args.scale != 1.0:
        raise InvalidInputError("--scale applies to PNG pictures; give an SVG its size with --size.")
    size = parse_size(args.size) if args.size else None
    check_pixels(*(size or parse_size(WINDOW_SIZE)), args.scale)
    check_select(args.select)
    check_view_options(args)
    level = window_level(args)
    session = None
    if args.session:
        from ..io.session import load_session

        session = dataclasses.replace(load_session(args.session), level=level)
        triangle = session.triangle
    else:
        triangle = triangle_from_args(args)

    from ..gui.launch import offscreen_window
    from ..gui.actions.export import export_view

    window_size = size if args.view == "window" and size else parse_size(WINDOW_SIZE)
    with offscreen_window(triangle, level, window_size, session=session, session_name=args.session,
                          select=args.select) as (app, win):
        apply_view_options(win, args)
        if args.view == "atlas":
            done = _export_atlas(win, app, out, ext, size, args.scale, args.transparent)
        else:
            # a window smaller than its docks allow keeps its minimum size: scale that to the size asked.
            # A view asked without a size is laid out at a picture's size (a dock in the default
            # window can be a few hundred pixels wide) and cropped to its content.
            crop = None
            if size is None and args.view != "window":
                size, crop = parse_size(VIEW_SIZE), True
            done = export_view(win, args.view, out, size=size, crop=crop,
                               scale=args.scale, transparent=args.transparent)
    print(done.replace("Wrote", "wrote", 1), file=sys.stderr)
    return 0


def _export_atlas(win, app, out, ext, size, scale, transparent) -> str:
    """The atlas computes on first show in a worker: bring its tab up, wait, then export it."""
    from ..core.errors import FourtleError
    from ..gui.actions.export import laid_out

    dock = win.docks["atlas"]
    dock.show()
    dock.raise_()
    app.processEvents()
    view = win.atlas_view
    if not view.wait_until_ready():
        raise FourtleError("The shape atlas did not finish computing; nothing was written.")
    with laid_out(view.plot, size):
        if ext == ".png":
            view.export_png(out, scale=scale, transparent=transparent)
        else:
            view.export_svg(out, transparent=transparent)
    return f"Wrote the atlas view to {out}."


def check_view_options(args: argparse.Namespace) -> None:
    """--stretch/--true-shape, --colour-by and --zoom: one sentence each when they cannot apply."""
    import math

    mesh_views = ("mesh", "window")
    if args.stretch is not None and args.view not in mesh_views:
        flag = "--stretch" if args.stretch else "--true-shape"
        raise InvalidInputError(f"{flag} applies to --view mesh (or window), not {args.view}.")
    if args.colour_by is not None and args.view not in mesh_views:
        raise InvalidInputError(f"--colour-by applies to --view mesh (or window), not {args.view}.")
    if args.zoom is not None:
        if args.view not in ZOOMABLE:
            raise InvalidInputError(f"--zoom applies to one view ({', '.join(ZOOMABLE)}), not {args.view}.")
        x0, y0, x1, y1 = args.zoom
        if not all(math.isfinite(v) for v in args.zoom):
            raise InvalidInputError("--zoom needs four finite numbers X0 Y0 X1 Y1.")
        if not (x1 > x0 and y1 > y0):
            raise InvalidInputError(f"--zoom X0 Y0 X1 Y1 needs X0 < X1 and Y0 < Y1, got {x0:g} {y0:g} {x1:g} {y1:g}.")
        if max(abs(v) for v in args.zoom) > 1e300 or (x1 - x0) < 1e-300 * max(1.0, abs(x0)) \
                or (y1 - y0) < 1e-300 * max(1.0, abs(y0)):
            raise InvalidInputError("--zoom's rectangle is too large or too small to draw.")


def apply_view_options(win, args: argparse.Namespace) -> None:
    """Set the mesh's shape and colour options and the view's zoom in the built window."""
    mv = win.mesh_view
    if args.stretch is not None:
        mv.true_shape.setChecked(not args.stretch)
    if args.colour_by is not None:
        mv.set_colour_by(args.colour_by)
    if args.zoom is not None:
        x0, y0, x1, y1 = args.zoom
        if args.view == "mesh":
            mv.zoom_to(x0, y0, x1, y1)
            return
        from ..gui.actions.export import view_widget

        view = win.atlas_view if args.view == "atlas" else view_widget(win, args.view)
        vb = getattr(view, "vb", None) or view.plot.getPlotItem().getViewBox()
        vb.setRange(xRange=(x0, x1), yRange=(y0, y1), padding=0)
        vb.updateMatrix()
