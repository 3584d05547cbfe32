"""``fourtle figures``: the paper's figures and tables for one triangle, into a folder.

Writes ``fig4-strip``, ``fig5-runs``, ``fig7-fractions``, ``fig10-normalization`` and
``fig11-evolution`` (PNG, SVG or PDF) and ``table2`` … ``table5`` as CSV and LaTeX, all computed by
fourtle for the triangle given; every file is written atomically (an interrupted run leaves the
previous files whole).
"""

from __future__ import annotations

import argparse
import os
import sys

from ..core.errors import InvalidInputError
from ._common import add_level_argument, add_triangle_arguments, level_from_args, triangle_from_args

HELP = "write the paper's figures (Figs. 4, 5, 7, 10, 11) and Tables 2-5 for one triangle into a folder"

FORMATS = ("png", "svg", "pdf")


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_triangle_arguments(p, session=True)
    add_level_argument(p, default=6)
    p.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="folder to write into (created if missing)")
    p.add_argument("--format", default="png", type=str.lower, choices=FORMATS,
                   help="picture format of the figures (default png)")
    p.add_argument("--scale", type=float, default=2.0, metavar="F",
                   help="PNG only: pixels per layout pixel (default 2)")


def run(args: argparse.Namespace) -> int:
    from ..io.atomic import writable_problem

    if not (0.5 <= args.scale <= 6):
        raise InvalidInputError(f"--scale must be between 0.5 and 6, got {args.scale:g}.")
    out = args.output
    if os.path.exists(out) and not os.path.isdir(out):
        raise InvalidInputError(f"-o {out!r} is a file; give a folder.")
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as e:
        raise InvalidInputError(f"Could not create the folder {out!r}: {e.strerror or e}.") from None
    problem = writable_problem(os.path.join(out, "table2.csv"))
    if problem:
        raise InvalidInputError(f"Could not write into {out!r}: {problem}.")
    triangle = triangle_from_args(args)
    level = level_from_args(args)

    from ..core.analysis import analyze
    from ..io.paper_tables import paper_tables

    a = analyze(triangle, level)
    written = []
    for t in paper_tables(a):
        for ext, text in (("csv", t.csv()), ("tex", t.latex())):
            path = os.path.join(out, f"{t.name}.{ext}")
            _write_text(path, text)
            written.append(path)

    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from ..gui.app import application, quiet_platform_notes
    from ..gui.figures.paper import FIGURES

    application()
    with quiet_platform_notes():
        for name, make in FIGURES.items():
            path = os.path.join(out, f"{name}.{args.format}")
            _write_figure(make(a), path, args.format, args.scale)
            written.append(path)
    print(f"wrote {len(written)} files to {out}: " + ", ".join(os.path.basename(w) for w in written),
          file=sys.stderr)
    return 0


def _write_text(path: str, text: str) -> None:
    from ..io.atomic import atomic_write_text

    try:
        atomic_write_text(path, text)
    except OSError as e:
        raise InvalidInputError(f"Could not write {path}: {e.strerror or e}.") from None


def _write_figure(fig, path: str, fmt: str, scale: float) -> None:
    from ..io.atomic import atomic_path

    try:
        with atomic_path(path) as tmp:
            fig.save(str(tmp), fmt, scale=scale)
    except OSError as e:
        raise InvalidInputError(f"Could not write {path}: {e.strerror or e}.") from None
