"""``fourtle mesh``: write the uniformly refined mesh of one triangle, or of a whole triangulation
(``--mesh FILE``), to a VTU, VTK, Gmsh MSH or OBJ file.

``--partition P`` refines the triangle by another longest-edge partition
(:func:`fourtle.core.partition_mesh.refine_partition`): bisection and n-section meshes are not
conforming (hanging nodes) and are written as they are, each face labelled by its class.
"""

from __future__ import annotations

import argparse
import sys

from ..core.errors import InvalidInputError
from ..core.limits import MAX_MESH_LEVEL as MAX_LEVEL  # core.mesh's MAX_LEVEL; core.mesh imports numpy
from ._common import (add_level_argument, add_partition_argument, add_triangle_arguments, level_from_args,
                      partition_from_args, partition_given, plural, triangle_from_args)

HELP = ("write the 4T-LE (or --partition) refined mesh of a triangle or of a mesh file with its class labels "
        "(.vtu, .vtk, .msh or .obj, by extension)")


def max_level(pieces: int) -> int:
    """The finest level of a refinement into ``pieces`` per triangle: at most as many triangles as
    4T-LE's finest level (:data:`MAX_LEVEL`)."""
    top = 4**MAX_LEVEL
    m = 0
    while pieces ** (m + 1) <= top:
        m += 1
    return m


def add_arguments(p: argparse.ArgumentParser) -> None:
    # --mesh is one more way to say what to refine: in the same one-of group as the triangle options
    add_triangle_arguments(p, session=True).add_argument(
        "--mesh", metavar="FILE",
        help="a triangulation (.msh, .vtu, .vtk, .obj, .off, .ply, .stl …): refine every element uniformly "
             "(conforming) and write cell data class, shape and element")
    add_level_argument(p, default=6, maximum=MAX_LEVEL)
    add_partition_argument(p, f"; a partition of p pieces per triangle goes to the level of at most "
                              f"4^{MAX_LEVEL} triangles (bisection {max_level(2)}, trisection {max_level(3)}); "
                              "bisection and n-section meshes are not conforming, written as they are")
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
    # a bad extension or an unwritable path fails before any refinement work; .xdmf: a mesh's tags (io.tagged)
    fmt = "xdmf" if args.mesh and str(args.output).lower().endswith(".xdmf") else mesh_format(args.output)
    problem = writable_problem(args.output)
    if problem:
        raise MeshWriteError(f"Could not write {args.output}: {problem}.")
    partition = partition_from_args(args)
    if not partition.is_4tle:
        args._level_maximum = max_level(partition.pieces)
    level = level_from_args(args)
    if not partition.is_4tle and not args.mesh:
        from ..core import partition_mesh

        partition_mesh.check_level(partition, level)  # a partition it cannot mesh, or too many faces
    if args.mesh:
        if not partition.is_4tle:
            raise InvalidInputError(f"mesh --mesh refines by 4T-LE (conforming); --partition {partition.key} "
                                    "refines one triangle (give it with --preset, --angles, --vertices or "
                                    "--squared-edges).")
        return _run_mesh(args, level, fmt)
    triangle = triangle_from_args(args)
    _check_memory(1, level, fmt, "triangle", partition.pieces)
    if partition.is_4tle:
        mesh = refine(triangle, level)
    else:
        mesh = _refine_partition(triangle, partition, level)
    write_mesh(mesh, args.output)
    how = f"{partition.label}, " if partition_given(args) else ""
    hanging = "" if partition.conforming else " (the partition is not conforming: hanging nodes kept as they are)"
    print(f"wrote {args.output}: {how}level {level}, {plural(mesh.n_faces, 'triangle')}, "
          f"{plural(mesh.points.shape[0], 'point')}{hanging}; class labels {labels_written(args.output)}",
          file=sys.stderr)
    return 0


def _refine_partition(triangle, partition, level: int):
    from ..core.partition_mesh import refine_partition

    return refine_partition(triangle, partition, level)


def _check_memory(elements: int, level: int, fmt: str, kind: str, pieces: int = 4) -> None:
    """The whole command's peak (the refinement and the writer) within the memory budget, before
    any work: the refinement's own estimate leaves the writer out."""
    from ..core import limits

    faces = elements * pieces**level
    need = limits.MESH_COMMAND_BYTES_PER_FACE[kind][fmt] * faces
    limits.check_memory(need, f"Level {level} ({faces:,} triangles) written as {fmt.upper()}")


def _write_refined(mesh, r, path) -> str:
    """Write the refined mesh ``r`` of ``mesh``, with the file's tags if it has any (io.tagged)."""
    from ..io.meshes import labels_written, write_mesh

    extra = {"class": r.cls, "shape": r.shape, "element": r.element_ids[r.element]}
    xdmf = str(path).lower().endswith(".xdmf")
    if mesh.tags is not None and str(path).lower().endswith((".msh", ".vtu", ".vtk")) or xdmf:
        from ..core.tags import no_tags, refine_uniform
        from ..io.tagged import write_tagged

        tags = no_tags(mesh.element_ids) if mesh.tags is None else mesh.tags
        write_tagged(path, r.points, r.triangles, refine_uniform(tags, r), extra)
        if mesh.tags is None:
            return "cell data 'class', 'shape', 'element', 'parent' and 'origin' (XDMF, data inline)"
        return ("cell data 'class', 'shape' and 'element', and the file's tags (each face its element's, "
                "boundary lines split with their edges) with 'parent' and 'origin'")
    write_mesh(r, path)
    return labels_written(path, refined=True)


def _run_mesh(args: argparse.Namespace, level: int, fmt: str) -> int:
    from ..core.mesh_refine import refine_trimesh
    from ..io.mesh_read import read_mesh

    mesh = read_mesh(args.mesh, skip_degenerate=args.skip_degenerate)
    _check_memory(mesh.n_elements, level, "gmsh" if fmt == "xdmf" else fmt, "mesh")
    r = refine_trimesh(mesh, level)  # checks the memory it needs before any work
    written = _write_refined(mesh, r, args.output)
    skipped = (f"; skipped {plural(len(mesh.skipped), 'degenerate element')}" if mesh.skipped else "")
    print(f"wrote {args.output}: {args.mesh} refined to level {level}: "
          f"{plural(mesh.n_elements, 'element')} -> {plural(r.n_faces, 'triangle')}, "
          f"{plural(r.points.shape[0], 'point')}, {plural(len(r.shapes), 'distinct shape')}{skipped}; "
          f"{written}", file=sys.stderr)
    return 0
