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

VIEW_CHOICES = ("window", "editor", "shape", "mesh", "strip", "evolution", "counts-plot", "sequence-chart", "atlas")
WINDOW_SIZE = "1600x1000"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_triangle_arguments(p, session=True)
    add_level_argument(p, maximum=limits.MAX_WINDOW_LEVEL)
    p.add_argument("--view", required=True, choices=VIEW_CHOICES, type=str.lower,
                   help="what to draw: the whole window or one view")
    p.add_argument("--size", metavar="WxH",
                   help=f"picture size in pixels: the view is laid out at this size "
                        f"(default: its size in a {WINDOW_SIZE} window; for --view window, {WINDOW_SIZE})")
    p.add_argument("--scale", type=number, default=1.0, metavar="F",
                   help="PNG only: pixels per layout pixel, 0.1 to 8, for a sharper picture (default 1)")
    p.add_argument("--transparent", action="store_true", help="leave the background out")
    add_select_argument(p)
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
        if args.view == "atlas":
            done = _export_atlas(win, app, out, ext, size, args.scale, args.transparent)
        else:
            # a window smaller than its docks allow keeps its minimum size: scale that to the size asked
            done = export_view(win, args.view, out, size=size,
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
