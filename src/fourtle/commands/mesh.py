"""``fourtle mesh``: write the uniformly refined mesh of one triangle, or of a whole triangulation
(``--mesh FILE``), to a VTU, VTK, Gmsh MSH or OBJ file."""

from __future__ import annotations

import argparse
import sys

from ..core.errors import InvalidInputError
from ..core.mesh import MAX_LEVEL
from ._common import add_level_argument, add_triangle_arguments, level_from_args, plural, triangle_from_args

HELP = ("write the 4T-LE refined mesh of a triangle or of a mesh file with its class labels "
        "(.vtu, .vtk, .msh or .obj, by extension)")


def add_arguments(p: argparse.ArgumentParser) -> None:
    # --mesh is one more way to say what to refine: in the same one-of group as the triangle options
    add_triangle_arguments(p, session=True).add_argument(
        "--mesh", metavar="FILE",
        help="a triangulation (.msh, .vtu, .vtk, .obj, .off, .ply, .stl …): refine every element uniformly "
             "(conforming) and write cell data class, shape and element")
    add_level_argument(p, default=6, maximum=MAX_LEVEL)
    p.add_argument("--skip-degenerate", action="store_true",
                   help="with --mesh: leave degenerate elements out (and say which) instead of refusing the mesh")
    p.add_argument("-o", "--output", required=True, metavar="FILE",
                   help="output file: .vtu (ParaView), .vtk, .msh (Gmsh) or .obj")


def run(args: argparse.Namespace) -> int:
    from ..core.mesh import refine
    from ..io.atomic import writable_problem
    from ..io.meshes import MeshWriteError, labels_written, mesh_format, write_mesh

    if args.skip_degenerate and not args.mesh:
        raise InvalidInputError("--skip-degenerate is for a mesh: give the mesh with --mesh FILE.")
    fmt = mesh_format(args.output)  # a bad extension or an unwritable path fails before any refinement work
    problem = writable_problem(args.output)
    if problem:
        raise MeshWriteError(f"Could not write {args.output}: {problem}.")
    level = level_from_args(args)
    if args.mesh:
        return _run_mesh(args, level, fmt)
    triangle = triangle_from_args(args)
    _check_memory(1, level, fmt, "triangle")
    mesh = refine(triangle, level)
    write_mesh(mesh, args.output)
    print(f"wrote {args.output}: level {level}, {plural(mesh.n_faces, 'triangle')}, "
          f"{plural(mesh.points.shape[0], 'point')}; class labels {labels_written(args.output)}",
          file=sys.stderr)
    return 0


def _check_memory(elements: int, level: int, fmt: str, kind: str) -> None:
    """The whole command's peak (the refinement and the writer) within the memory budget, before
    any work: the refinement's own estimate leaves the writer out."""
    from ..core import limits

    faces = elements * 4**level
    need = limits.MESH_COMMAND_BYTES_PER_FACE[kind][fmt] * faces
    limits.check_memory(need, f"Level {level} ({faces:,} triangles) written as {fmt.upper()}")


def _run_mesh(args: argparse.Namespace, level: int, fmt: str) -> int:
    from ..core.mesh_refine import refine_trimesh
    from ..io.mesh_read import read_mesh
    from ..io.meshes import labels_written, write_mesh

    mesh = read_mesh(args.mesh, skip_degenerate=args.skip_degenerate)
    _check_memory(mesh.n_elements, level, fmt, "mesh")
    r = refine_trimesh(mesh, level)  # checks the memory it needs before any work
    write_mesh(r, args.output)
    skipped = (f"; skipped {plural(len(mesh.skipped), 'degenerate element')}" if mesh.skipped else "")
    print(f"wrote {args.output}: {args.mesh} refined to level {level}: "
          f"{plural(mesh.n_elements, 'element')} -> {plural(r.n_faces, 'triangle')}, "
          f"{plural(r.points.shape[0], 'point')}, {plural(len(r.shapes), 'distinct shape')}{skipped}; "
          f"{labels_written(args.output, refined=True)}", file=sys.stderr)
    return 0
