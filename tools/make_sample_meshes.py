"""Make the sample meshes shipped in ``src/fourtle/resources/meshes`` with the gmsh Python package.

    .venv/bin/python tools/make_sample_meshes.py [OUTDIR]

Deterministic: gmsh runs single-threaded with fixed options and a fixed random factor, so the
same gmsh version writes the same files.  Each mesh is written as Gmsh 4.1 ASCII with only its
surface triangles (and the boundary lines, which fourtle reports and ignores, are not saved:
``Mesh.SaveAll = 0`` with one physical surface).

* ``hole.msh``: a Delaunay mesh (``Mesh.Algorithm = 5``) of the rectangle [0, 2] x [0, 1] minus a
  disc of radius 0.3 centred at (0.7, 0.5), uniform size 0.06.
* ``lshape.msh``: the L-shape [-1, 1]^2 minus [0, 1] x [-1, 0], Frontal-Delaunay, graded towards the
  re-entrant corner (0, 0): the size grows linearly from 0.004 at the corner to 0.2 at distance 0.8
  (a Distance + Threshold background field).
* ``slivers.msh``: a deliberately poor mesh: a structured (transfinite) mesh of a thin strip
  [0, 4] x [0, 0.08] with 61 nodes along each long side, graded by a geometric progression of
  ratio 1.04 along each side's own direction (so the node columns lean), and 4 nodes across; its
  skewed quadrilaterals are cut into flat obtuse triangles and slivers (smallest angles well
  below 1°, long orbits).
"""

from __future__ import annotations

import sys
from pathlib import Path

import gmsh

OUT = Path(__file__).resolve().parent.parent / "src" / "fourtle" / "resources" / "meshes"


def _start(name: str) -> None:
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.option.setNumber("Mesh.RandomFactor", 1e-9)
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.option.setNumber("Mesh.SaveAll", 0)
    gmsh.model.add(name)


def _finish(path: Path, surfaces) -> None:
    gmsh.model.addPhysicalGroup(2, list(surfaces), 1)
    gmsh.model.mesh.generate(2)
    gmsh.write(str(path))
    gmsh.finalize()


def hole(path: Path) -> None:
    _start("hole")
    occ = gmsh.model.occ
    r = occ.addRectangle(0, 0, 0, 2, 1)
    d = occ.addDisk(0.7, 0.5, 0, 0.3, 0.3)
    out, _ = occ.cut([(2, r)], [(2, d)])
    occ.synchronize()
    gmsh.option.setNumber("Mesh.Algorithm", 5)  # Delaunay
    gmsh.option.setNumber("Mesh.MeshSizeMin", 0.06)
    gmsh.option.setNumber("Mesh.MeshSizeMax", 0.06)
    _finish(path, [t for dim, t in out if dim == 2])


def lshape(path: Path) -> None:
    _start("lshape")
    geo = gmsh.model.geo
    xy = [(0, 0), (1, 0), (1, 1), (-1, 1), (-1, -1), (0, -1)]
    p = [geo.addPoint(x, y, 0) for x, y in xy]
    lines = [geo.addLine(p[i], p[(i + 1) % len(p)]) for i in range(len(p))]
    s = geo.addPlaneSurface([geo.addCurveLoop(lines)])
    geo.synchronize()
    f = gmsh.model.mesh.field
    dist = f.add("Distance")
    f.setNumbers(dist, "PointsList", [p[0]])
    th = f.add("Threshold")
    f.setNumber(th, "InField", dist)
    f.setNumber(th, "SizeMin", 0.004)
    f.setNumber(th, "SizeMax", 0.2)
    f.setNumber(th, "DistMin", 0.0)
    f.setNumber(th, "DistMax", 0.8)
    f.setAsBackgroundMesh(th)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay
    _finish(path, [s])


def slivers(path: Path) -> None:
    _start("slivers")
    geo = gmsh.model.geo
    L, H = 4.0, 0.08
    p = [geo.addPoint(x, y, 0) for x, y in [(0, 0), (L, 0), (L, H), (0, H)]]
    lines = [geo.addLine(p[i], p[(i + 1) % 4]) for i in range(4)]
    s = geo.addPlaneSurface([geo.addCurveLoop(lines)])
    # both long sides graded by the same progression along their own direction (they run
    # opposite ways round the loop): the node columns lean, the quadrilaterals are skewed
    geo.mesh.setTransfiniteCurve(lines[0], 61, "Progression", 1.04)
    geo.mesh.setTransfiniteCurve(lines[2], 61, "Progression", 1.04)
    geo.mesh.setTransfiniteCurve(lines[1], 4)
    geo.mesh.setTransfiniteCurve(lines[3], 4)
    geo.mesh.setTransfiniteSurface(s, "Alternate")
    geo.synchronize()
    _finish(path, [s])


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else OUT
    out.mkdir(parents=True, exist_ok=True)
    for make in (hole, lshape, slivers):
        path = out / f"{make.__name__}.msh"
        make(path)
        print(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
