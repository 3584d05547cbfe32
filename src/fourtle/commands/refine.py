"""``fourtle refine``: local 4T-LE refinement of a mesh where a criterion marks (issue 11 part 4).

Each step marks elements of the current mesh (a criterion is evaluated again on it; an indicator
of the initial elements is inherited by their pieces), refines them by 4T-LE and restores
conformity by longest-edge propagation (:mod:`fourtle.core.rivara`).  Prints a table of the steps
(or ``--json``) and writes the final mesh with cell data ``origin`` (0 kept, 1 marked,
2 propagation, of the last step) and ``element`` (the initial element each face lies in).  A mesh
with tags (physical groups, cell data, named boundary lines: :mod:`fourtle.core.tags`) is written
with them (:mod:`fourtle.io.tagged`): each child its parent's, each boundary line split with its
edge, and ``parent`` (the initial element's number in the file); also as ``.xdmf``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from ..core.errors import FourtleError, InvalidInputError
from ._common import number

HELP = "refine a mesh locally by 4T-LE with longest-edge propagation (Rivara), where a criterion marks"

#: how many steps one command may run (each at most doubles… the marked part; a bound for typos)
MAX_STEPS = 100
WRITE_FORMATS = {".vtu": "vtu", ".vtk": "vtk", ".msh": "gmsh", ".xdmf": "xdmf"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--mesh", required=True, metavar="FILE", help="the mesh to refine (any format meshio reads)")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--mark-angle-below", type=number, metavar="DEG",
                   help="mark the elements whose smallest angle is below DEG degrees")
    g.add_argument("--mark-circle", type=number, nargs=3, metavar=("X", "Y", "R"),
                   help="mark the elements that meet the disc of radius R around (X, Y)")
    g.add_argument("--mark-box", type=number, nargs=4, metavar=("X0", "Y0", "X1", "Y1"),
                   help="mark the elements that meet the box [X0, X1] × [Y0, Y1]")
    g.add_argument("--mark-field", metavar="NAME",
                   help="mark by an indicator: a cell-data field of the mesh file, or a .npy/.csv file "
                        "of one value per element (with --threshold, --fraction or --bulk)")
    p.add_argument("--threshold", type=number, metavar="T", help="with --mark-field: mark where the indicator > T")
    p.add_argument("--fraction", type=number, metavar="F",
                   help="with --mark-field: mark the fraction F of elements with the largest indicator (0.2 = worst 20%%)")
    p.add_argument("--bulk", type=number, metavar="θ",
                   help="with --mark-field: Dörfler (bulk) marking, the fewest elements whose indicators "
                        "(squared error indicators η²) sum to at least θ of the total, 0 < θ ≤ 1")
    p.add_argument("--column", metavar="NAME", help="with --mark-field FILE.csv: the column to read")
    p.add_argument("--shrink", type=number, default=1.0, metavar="S",
                   help="with --mark-circle: multiply the radius by S after each step (default 1)")
    p.add_argument("--steps", type=int, default=1, metavar="N", help=f"refinement steps (default 1, at most {MAX_STEPS})")
    p.add_argument("--skip-degenerate", action="store_true", help="leave degenerate elements out instead of refusing")
    p.add_argument("-o", "--output", metavar="FILE", help="write the refined mesh (.vtu, .vtk or .msh)")
    p.add_argument("--json", action="store_true", help="print the statistics per step as JSON")


def _check(args) -> None:
    if not 1 <= args.steps <= MAX_STEPS:
        raise InvalidInputError(f"--steps {args.steps} is not between 1 and {MAX_STEPS}.")
    if args.mark_field is None:
        for opt, v in (("--threshold", args.threshold), ("--fraction", args.fraction), ("--bulk", args.bulk),
                       ("--column", args.column)):
            if v is not None:
                raise InvalidInputError(f"{opt} is for --mark-field.")
    elif sum(v is not None for v in (args.threshold, args.fraction, args.bulk)) != 1:
        raise InvalidInputError("--mark-field needs --threshold T, --fraction F or --bulk θ (one of them).")
    if args.shrink != 1.0 and args.mark_circle is None:
        raise InvalidInputError("--shrink is for --mark-circle.")
    if not 0 < args.shrink <= 1e6:
        raise InvalidInputError(f"--shrink {args.shrink:g} is not a positive factor.")
    if args.output is not None:
        from pathlib import Path

        if Path(args.output).suffix.lower() not in WRITE_FORMATS:
            raise InvalidInputError(f"Cannot write {args.output}: use .vtu, .vtk or .msh (they keep the cell data), or .xdmf.")


def run(args: argparse.Namespace) -> int:
    import numpy as np  # here, not at the top: `fourtle refine --help` imports no numpy (issue 20 item 8)

    from ..core import marking, rivara
    from ..core.tags import LocalTags
    from ..io.mesh_read import read_mesh

    _check(args)
    if args.output:
        from ..io.atomic import writable_problem

        problem = writable_problem(args.output)
        if problem:
            raise FourtleError(f"Could not write {args.output}: {problem}.")
    mesh = read_mesh(args.mesh, skip_degenerate=args.skip_degenerate)
    indicator = None
    if args.mark_field is not None:
        from ..io.indicator import read_indicator

        indicator = read_indicator(args.mark_field, mesh, column=args.column)
    lm = rivara.from_trimesh(mesh)
    track = None if mesh.tags is None else LocalTags(mesh.tags)  # the file's tags, followed step by step
    initial = np.arange(lm.n_elements, dtype=np.int64)  # initial element of each current element
    rows = [rivara.stats(lm).as_dict() | {"seconds": 0.0}]
    radius = args.mark_circle[2] if args.mark_circle else None
    stopped = None
    for k in range(args.steps):
        pts, e = rivara.unit_points(lm)  # from the exact grid: no overflow at 1e300, no collapse at 1e-320
        if args.mark_angle_below is not None:
            mask = marking.angle_below(rivara.smallest_angles_deg(lm), args.mark_angle_below)
        elif args.mark_circle is not None:
            mask = marking.near_point(pts, lm.triangles, args.mark_circle[0], args.mark_circle[1], radius, exp=e)
        elif args.mark_box is not None:
            mask = marking.in_box(pts, lm.triangles, *args.mark_box, exp=e)
        elif args.bulk is not None:
            mask = marking.bulk(indicator[initial], args.bulk)
        else:
            mask = marking.by_indicator(indicator[initial], threshold=args.threshold, fraction=args.fraction)
        if not mask.any():
            if k == 0:
                raise FourtleError("The marking names no element of the mesh: nothing to refine.")
            stopped = f"step {k + 1} marks no element: stopped after {k} steps"
            break
        t = time.perf_counter()
        lm, info = rivara.refine_step(lm, mask)
        dt = time.perf_counter() - t
        initial = initial[lm.parent]
        if track is not None:
            track.step(lm)
        rows.append(rivara.stats(lm, info).as_dict() | {"seconds": round(dt, 6)})
        if radius is not None:
            radius *= args.shrink
    if args.output:
        _write(lm, initial, args.output, track)
    if args.json:
        out = {"file": mesh.path, "steps": rows, "output": args.output}
        if stopped:
            out["stopped"] = stopped
        sys.stdout.write(json.dumps(out, indent=2) + "\n")
    else:
        sys.stdout.write(_table(rows))
        if stopped:
            print(stopped)
    if args.output:
        print(f"wrote {args.output}: {lm.n_elements} triangles, {lm.n_points} points; cell data 'origin' "
              "(0 kept, 1 marked, 2 propagation) and 'element' (the initial element)"
              + ("; the file's tags kept (each piece its parent's, boundary lines split with their edges) with "
                 "'parent' (the initial element's number in the file); points are the exact grid values rounded "
                 "to floats" if track is not None else ""), file=sys.stderr)
    return 0


def _table(rows) -> str:
    head = f"{'step':>4} {'elements':>9} {'marked':>7} {'from marked':>11} {'propagation':>11} " \
           f"{'smallest angle':>14} {'shapes':>7} {'time':>8}\n"
    lines = [head]
    for r in rows:
        lines.append(f"{r['step']:>4} {r['elements']:>9} {r['marked']:>7} {r['from_marked']:>11} "
                     f"{r['from_propagation']:>11} {r['smallest_angle_deg']:>13.4f}° {r['distinct_shapes']:>7} "
                     f"{r['seconds'] * 1000:>6.1f}ms\n")
    return "".join(lines)


def _write(lm, initial, path, track=None) -> None:
    from pathlib import Path

    import meshio
    import numpy as np

    from ..io.meshes import write_meshio

    if track is not None or str(path).lower().endswith(".xdmf"):
        from ..core.tags import no_tags
        from ..io.tagged import write_tagged

        if track is not None:
            tags = track.tags()
        else:  # no tags (XDMF): the elements' initial numbers and the last step's origin
            tags = no_tags(np.arange(int(initial.max()) + 1))
            tags.triangle = tags.triangle.take(initial, origin=lm.origin)
        write_tagged(path, lm.points(), lm.triangles, tags, {"element": initial})
        return
    pts = np.zeros((lm.n_points, 3))
    pts[:, :2] = lm.points()
    m = meshio.Mesh(pts, [("triangle", lm.triangles.astype(np.int32))],
                    cell_data={"origin": [lm.origin.astype(np.int32)], "element": [initial.astype(np.int32)]})
    write_meshio(m, path, WRITE_FORMATS[Path(path).suffix.lower()])
