"""Options shared by commands: which triangle, which level."""

from __future__ import annotations

import argparse

from ..core.errors import InvalidInputError
from ..core.presets import preset, presets
from ..core.triangle import Triangle


def add_triangle_arguments(p: argparse.ArgumentParser, *, session: bool = False, required: bool = True) -> None:
    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument("--angles", nargs=3, type=float, metavar=("G", "B", "A"),
                   help="three angles in degrees, any order (rescaled to sum 180)")
    g.add_argument("--vertices", nargs=6, type=float, metavar=("X1", "Y1", "X2", "Y2", "X3", "Y3"),
                   help="three vertices")
    g.add_argument("--preset", metavar="NAME", help=f"a named triangle: {', '.join(presets())}")
    if session:
        g.add_argument("--session", metavar="FILE", help="a saved session file")


def add_level_argument(p: argparse.ArgumentParser, default: int = 6) -> None:
    p.add_argument("--level", type=int, default=None, metavar="M",
                   help=f"refinement level (default {default}, or the session's)")
    p.set_defaults(_level_default=default)


def triangle_from_args(args: argparse.Namespace) -> Triangle:
    if getattr(args, "angles", None):
        return Triangle.from_angles(*args.angles)
    if getattr(args, "vertices", None):
        v = args.vertices
        return Triangle.from_vertices([(v[0], v[1]), (v[2], v[3]), (v[4], v[5])])
    if getattr(args, "preset", None):
        return preset(args.preset)
    if getattr(args, "session", None):
        from ..io.session import load_session

        return load_session(args.session).triangle
    raise InvalidInputError("Give a triangle with --angles, --vertices or --preset.")


def level_from_args(args: argparse.Namespace) -> int:
    """``--level`` if given, else the session's level (with ``--session``), else the default."""
    level = args.level
    if level is None and getattr(args, "session", None):
        from ..io.session import load_session

        level = load_session(args.session).level
    if level is None:
        level = args._level_default
    if level < 0:
        raise InvalidInputError(f"--level must be 0 or more, got {level}.")
    return level
