"""``fourtle shot``: render the whole window offscreen to a PNG (a picture of the app without a screen).

Everything the command can check is checked before the window is built (rendering takes
seconds): the output path, the size, the level, the selected class's sign.  The PNG is written
atomically, so a full disk leaves the old picture whole.
"""

from __future__ import annotations

import argparse
import re
import sys

from ..core import limits
from ..core.errors import InvalidInputError
from ._common import add_level_argument, add_triangle_arguments, level_from_args, triangle_from_args, whole

HELP = "render the whole window offscreen to a PNG file"

#: the largest picture a command renders, in pixels (512 MiB as 32-bit pixels), checked before
#: any work: --size and --scale multiply
MAX_PICTURE_PIXELS = 1 << 27


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_triangle_arguments(p, required=False)
    add_level_argument(p, maximum=limits.MAX_WINDOW_LEVEL)
    p.add_argument("--size", default="1600x1000", metavar="WxH",
                   help="window size in pixels, 320x240 to 8000x8000 (default 1600x1000)")
    add_select_argument(p)
    p.add_argument("-o", "--output", required=True, metavar="FILE.png", help="the PNG to write")


def add_select_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--select", type=whole, default=None, metavar="J",
                   help="highlight class t_J (0, 1, …) in every view")


def parse_size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d{1,9})\s*[xX×]\s*(\d{1,9})\s*", text)
    if not m:
        shown = text if len(text) <= 40 else text[:37] + "..."
        raise InvalidInputError(f"--size must look like 1600x1000, got {shown!r}.")
    w, h = int(m.group(1)), int(m.group(2))
    if not (320 <= w <= 8000 and 240 <= h <= 8000):
        raise InvalidInputError(f"--size {w}x{h} is outside 320x240 … 8000x8000.")
    return w, h


def check_pixels(w: int, h: int, scale: float = 1.0) -> None:
    """Refuse a picture of more than :data:`MAX_PICTURE_PIXELS` before rendering it."""
    pw, ph = round(w * scale), round(h * scale)
    if pw * ph > MAX_PICTURE_PIXELS:
        at = f" at --scale {scale:g}" if scale != 1 else ""
        raise InvalidInputError(f"A picture of {w}x{h}{at} would be {pw}x{ph} pixels; at most "
                                f"{MAX_PICTURE_PIXELS:,} pixels are allowed (smaller --size or --scale).")


def check_select(select: int | None) -> None:
    if select is not None and select < 0:
        raise InvalidInputError(f"--select must be a class number 0, 1, …, got {select}.")


def window_level(args: argparse.Namespace) -> int:
    """The level, checked against the window's finest level."""
    from ..core.errors import LevelTooLargeError

    if isinstance(args.level, int) and args.level < 0:
        raise InvalidInputError(f"--level must be 0 or more, got {args.level}.")
    try:
        return level_from_args(args)
    except LevelTooLargeError as e:
        top = f"{limits.MAX_WINDOW_LEVEL:,}"
        raise LevelTooLargeError(str(e).replace(f"at most {top}", f"at most {top} (the window's finest "
                                                "level)", 1)) from None


def check_output(path: str, extensions: tuple[str, ...]) -> str:
    """The lower-case extension of ``path`` if it is one of ``extensions`` and the file can be
    written there; else one sentence, before any rendering."""
    import os

    from ..io.atomic import writable_problem

    ext = os.path.splitext(path)[1].lower()
    if ext not in extensions:
        names = " or ".join(extensions)
        raise InvalidInputError(f"-o must name a {names} file, got {path!r}.")
    problem = writable_problem(path)
    if problem:
        raise InvalidInputError(f"Could not write {path}: {problem}.")
    return ext


def run(args: argparse.Namespace) -> int:
    from ..core.presets import preset

    out = args.output
    check_output(out, (".png",))
    w, h = parse_size(args.size)
    check_pixels(w, h)
    check_select(args.select)
    level = window_level(args)
    has_triangle = args.angles or args.vertices or args.preset
    triangle = triangle_from_args(args) if has_triangle else preset("T1")

    from ..gui.launch import offscreen_window
    from ..gui.export import ExportError, image_png_bytes
    from ..io.atomic import atomic_write_bytes

    with offscreen_window(triangle, level, (w, h), select=args.select) as (_app, win):
        data = image_png_bytes(win.grab().toImage())
    try:
        atomic_write_bytes(out, data)
    except OSError as e:
        raise ExportError(f"Could not write {out}: {e.strerror or e}.") from None
    print(f"wrote {out} ({w}x{h}, {triangle.name or 'custom triangle'}, level {level})", file=sys.stderr)
    return 0
