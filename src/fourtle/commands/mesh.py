"""``fourtle mesh``: write the uniformly refined mesh to a VTU, Gmsh MSH or OBJ file."""

from __future__ import annotations

import argparse
import sys

from ..core.mesh import MAX_LEVEL
from ._common import add_level_argument, add_triangle_arguments, level_from_args, plural, triangle_from_args

HELP = "write the 4T-LE refined mesh with its class labels (.vtu, .msh or .obj, by extension)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_triangle_arguments(p, session=True)
    add_level_argument(p, default=6, maximum=MAX_LEVEL)
    p.add_argument("-o", "--output", required=True, metavar="FILE",
                   help="output file: .vtu (ParaView), .msh (Gmsh) or .obj")


def run(args: argparse.Namespace) -> int:
    from ..core.mesh import refine
    from ..io.atomic import writable_problem
    from ..io.meshes import MeshWriteError, labels_written, mesh_format, write_mesh

    mesh_format(args.output)  # a bad extension or an unwritable path fails before any refinement work
    problem = writable_problem(args.output)
    if problem:
        raise MeshWriteError(f"Could not write {args.output}: {problem}.")
    level = level_from_args(args)
    mesh = refine(triangle_from_args(args), level)
    write_mesh(mesh, args.output)
    print(f"wrote {args.output}: level {level}, {plural(mesh.n_faces, 'triangle')}, "
          f"{plural(mesh.points.shape[0], 'point')}; class labels {labels_written(args.output)}",
          file=sys.stderr)
    return 0
