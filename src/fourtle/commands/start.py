"""``fourtle [FILE] [--preset NAME | --angles G B A | --vertices … | --mesh FILE] [--level M]
[--partition P]``: what the window opens on, and under which partition.

Everything is checked here, before Qt starts, with the headless commands' own parsing
(:mod:`fourtle.commands._common`): the preset, the numbers, the triangle (a degenerate one is
refused), the level, and the file -- a session (``.json``, ``.fourtle``) is read and validated,
a mesh is read by the mesh reader.  A bad argument is one line on stderr and exit status 2, and
no window opens.  :class:`Start` is what the window is then given.
"""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass

from ..core import limits
from ..core.errors import InvalidInputError
from ._common import (add_partition_argument, add_triangle_arguments, triangle_argv, triangle_from_args,
                      triangle_given, whole)

#: file name endings of a session file; any other file is given to the mesh reader
SESSION_SUFFIXES = (".json", ".fourtle")

USAGE = ("fourtle [FILE] [--preset NAME | --angles G B A | --vertices X1 Y1 X2 Y2 X3 Y3 | --mesh FILE] "
         "[--level M] [--partition P]")


@dataclass(frozen=True)
class Start:
    """What the window opens on; every field already checked."""

    triangle: object = None            # a Triangle, or None for the default (or the session's)
    level: int | None = None           # the document's level (None: the default or the session's)
    mesh: str | None = None            # a mesh file opened in the Mesh workspace
    mesh_level: int = 0                # the workspace's level for that mesh
    session: object = None             # a loaded fourtle.io.session.Session
    session_path: str | None = None
    what: str = "the paper's T1"       # for the headless fallback's sentence
    partition: object = None           # a core.partition.Partition (None: 4T-LE, or the session's)

    @property
    def named(self) -> bool:
        """Whether the user named something (then the last session is not restored over it)."""
        return self.triangle is not None or self.mesh is not None or self.session is not None


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", nargs="?", metavar="FILE",
                   help="a mesh (.msh, .vtu, .obj, .off, .ply, .stl …) opened in the Mesh workspace, or a "
                        "saved session (.json, .fourtle)")
    g = add_triangle_arguments(p, required=False)
    g.add_argument("--mesh", metavar="FILE", help="a triangulation opened in the Mesh workspace")
    p.add_argument("--level", type=whole, default=None, metavar="M",
                   help=f"the refinement level shown, 0 to {limits.MAX_WINDOW_LEVEL} (default 6, or the "
                        "session's); with a mesh, the Mesh workspace's level (default 0)")
    add_partition_argument(p, "; with a session, shown instead of the session's")


def build_parser(parser_class) -> argparse.ArgumentParser:
    p = parser_class(prog="fourtle", usage=USAGE,
                     description="Open the window on a triangle, a mesh or a saved session.")
    add_arguments(p)
    return p


def _level(value: int, maximum: int) -> int:
    if value < 0:
        raise InvalidInputError(f"--level must be 0 or more, got {value}.")
    return limits.check_level(value, "--level", maximum)


def _file_kind(path: str, commands) -> str:
    """``"session"`` or ``"mesh"``; a name that is no file is one sentence (a mistyped command too)."""
    if not os.path.exists(path):
        if "." not in os.path.basename(path) and os.sep not in path:
            raise InvalidInputError(f"{path!r} is neither a command ({', '.join(commands)}) nor a file.")
        raise InvalidInputError(f"There is no file {path}.")
    if not os.path.isfile(path):
        raise InvalidInputError(f"{path} is not a file.")
    if not os.access(path, os.R_OK):
        raise InvalidInputError(f"{path} cannot be read (permission denied).")
    return "session" if path.lower().endswith(SESSION_SUFFIXES) else "mesh"


def resolve(args: argparse.Namespace, commands=()) -> Start:
    """The checked :class:`Start` of parsed window arguments; :class:`FourtleError` if one is bad."""
    import dataclasses

    start = _resolve(args, commands)
    p = getattr(args, "partition", None)
    return dataclasses.replace(start, partition=p) if p is not None else start


def _resolve(args: argparse.Namespace, commands=()) -> Start:
    has_triangle = triangle_given(args)
    kind = _file_kind(args.file, commands) if args.file else None
    if args.mesh is not None:
        if kind is not None:
            raise InvalidInputError(f"Give one file: {args.file} and --mesh {args.mesh}.")
        _file_kind(args.mesh, commands)
        kind, args.file = "mesh", args.mesh
    if kind == "session":
        if has_triangle:
            raise InvalidInputError(f"The session {args.file} names its own triangle: give it alone "
                                    "(with --level if you like).")
        from ..io.session import load_session

        session = load_session(args.file)
        level = _level(args.level if args.level is not None else session.level, limits.MAX_WINDOW_LEVEL)
        return Start(session=session, session_path=os.path.abspath(args.file), level=level,
                     what=f"the session {os.path.basename(args.file)}")
    triangle = triangle_from_args(args) if has_triangle else None
    if kind == "mesh":
        from ..core.mesh_analysis import MAX_MESH_LEVEL  # with numpy: only when a mesh is named
        from ..io.mesh_read import read_mesh

        mesh_level = _level(args.level, MAX_MESH_LEVEL) if args.level is not None else 0
        read_mesh(args.file)  # a file the reader refuses is its one sentence, before any window
        return Start(triangle=triangle, mesh=os.path.abspath(args.file), mesh_level=mesh_level,
                     what=f"the mesh {os.path.basename(args.file)}")
    level = _level(args.level, limits.MAX_WINDOW_LEVEL) if args.level is not None else None
    if triangle is None:
        return Start(level=level)
    return Start(triangle=triangle, level=level, what=triangle.name or "the triangle you named")


def headless_argv(start: Start, args: argparse.Namespace) -> list[str]:
    """The ``fourtle analyze`` arguments that analyse what the window would have opened on."""
    out = _headless_argv(start, args)
    if start.partition is not None and start.mesh is None:
        out += ["--partition", start.partition.key]
    return out


def _headless_argv(start: Start, args: argparse.Namespace) -> list[str]:
    if start.session is not None:
        out = ["analyze", "--session", start.session_path]
        return out + (["--level", str(start.level)] if args.level is not None else [])
    if start.mesh is not None:
        return ["analyze", "--mesh", start.mesh, "--level", str(start.mesh_level)]
    out = ["analyze", *(triangle_argv(args) or ["--preset", "T1"])]
    return out + (["--level", str(start.level)] if start.level is not None else [])
