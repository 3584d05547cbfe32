"""``fourtle shot``: render the whole window offscreen to a PNG (a picture of the app without a screen)."""

from __future__ import annotations

import argparse
import re

from ..core.errors import InvalidInputError
from ._common import add_level_argument, add_triangle_arguments, level_from_args, triangle_from_args

HELP = "render the whole window offscreen to a PNG file"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_triangle_arguments(p, required=False)
    add_level_argument(p)
    p.add_argument("--size", default="1600x1000", metavar="WxH",
                   help="window size in pixels (default 1600x1000)")
    p.add_argument("--select", type=int, default=-1, metavar="J",
                   help="highlight class t_J in every view")
    p.add_argument("-o", "--output", required=True, metavar="FILE.png", help="the PNG to write")


def parse_size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", text)
    if not m:
        raise InvalidInputError(f"--size must look like 1600x1000, got {text!r}.")
    w, h = int(m.group(1)), int(m.group(2))
    if not (320 <= w <= 8000 and 240 <= h <= 8000):
        raise InvalidInputError(f"--size {w}x{h} is outside 320x240 … 8000x8000.")
    return w, h


def run(args: argparse.Namespace) -> int:
    from ..core.presets import preset

    has_triangle = args.angles or args.vertices or args.preset
    triangle = triangle_from_args(args) if has_triangle else preset("T1")
    level = level_from_args(args)
    w, h = parse_size(args.size)
    out = args.output
    if not out.lower().endswith(".png"):
        raise InvalidInputError(f"-o must name a .png file, got {out!r}.")
    from ..gui.app import offscreen_window

    select = args.select if args.select >= 0 else None
    with offscreen_window(triangle, level, (w, h), select=select) as (_app, win):
        ok = win.grab().save(out, "PNG")
    if not ok:
        raise InvalidInputError(f"Could not write {out!r}.")
    print(f"wrote {out} ({w}x{h}, {triangle.name or 'custom triangle'}, level {level})")
    return 0
