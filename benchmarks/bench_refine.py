"""Local refinement towards a corner: fourtle's 4T-LE + longest-edge propagation against
scikit-fem's red-green-blue refinement, the same marking sequence, in the same run (issue 11).

A gmsh Delaunay mesh of the L-shape ``[-1, 1]² \\ (0, 1] × [-1, 0)`` (re-entrant corner at the
origin); step ``k = 0 … 14`` marks the elements that meet the disc of radius ``0.3·0.7^k`` around
the corner (:func:`fourtle.core.marking.near_point`, evaluated on each method's own mesh) and
refines them.  Per step and method: elements, smallest angle, distinct shapes (exact reduced
squared-edge triples: of fourtle's exact coordinates, of scikit-fem's float ones) and the time of the refinement call (median of
``--repeat`` runs of that step from the same mesh).  Prints a table, writes
``benchmarks/results/bench_refine.json``.

    python benchmarks/bench_refine.py [--size 0.2] [--steps 15] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
from pathlib import Path

import numpy as np

from _timing import timed  # benchmarks/ is on sys.path when a script runs

ROOT = Path(__file__).resolve().parent


def lshape_mesh(path: Path, size: float) -> str:
    import gmsh

    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("lshape")
        geo = gmsh.model.geo
        xy = [(0, 0), (1, 0), (1, 1), (-1, 1), (-1, -1), (0, -1)]
        p = [geo.addPoint(x, y, 0, size) for x, y in xy]
        lines = [geo.addLine(p[i], p[(i + 1) % len(p)]) for i in range(len(p))]
        geo.addPlaneSurface([geo.addCurveLoop(lines)])
        geo.synchronize()
        gmsh.option.setNumber("Mesh.Algorithm", 5)  # Delaunay
        gmsh.model.mesh.generate(2)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return str(path)


def smallest_angle(points, tri) -> float:
    p = points[tri]
    a = np.linalg.norm(p[:, 1] - p[:, 2], axis=1)
    b = np.linalg.norm(p[:, 2] - p[:, 0], axis=1)
    c = np.linalg.norm(p[:, 0] - p[:, 1], axis=1)
    e = np.sort(np.stack([a, b, c], 1), axis=1)
    cosa = (e[:, 1] ** 2 + e[:, 2] ** 2 - e[:, 0] ** 2) / (2 * e[:, 1] * e[:, 2])
    return float(np.degrees(np.arccos(np.clip(cosa, -1, 1))).min())


def distinct_shapes(points, tri) -> int:
    from fourtle.core.mesh_analysis import element_triples

    triples, degenerate = element_triples(points, tri)
    return len({t for t in triples if t is not None})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=float, default=0.2)
    ap.add_argument("--steps", type=int, default=15)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)

    import skfem

    from fourtle.core import marking, rivara
    from fourtle.io.mesh_read import read_mesh

    import tempfile

    path = lshape_mesh(Path(tempfile.mkdtemp()) / "lshape.msh", args.size)
    mesh = read_mesh(path)
    ours = rivara.from_trimesh(mesh)
    theirs = skfem.MeshTri(mesh.points.T.copy(), mesh.triangles.T.copy())
    rows = []

    def row(step, radius, name, pts, tri, marked, seconds, exact_shapes=None):
        floats = distinct_shapes(pts, tri)
        rows.append({"step": step, "radius": radius, "method": name, "elements": int(tri.shape[0]),
                     "marked": int(marked), "smallest_angle_deg": smallest_angle(pts, tri),
                     "distinct_shapes": floats if exact_shapes is None else exact_shapes,
                     "distinct_shapes_of_floats": floats, "seconds": seconds})

    def exact(m):
        return len(set(rivara.reduced_triples(m)))

    row(0, None, "fourtle 4T-LE", ours.points(), ours.triangles, 0, 0.0, exact(ours))
    row(0, None, "scikit-fem RGB", theirs.p.T, theirs.t.T, 0, 0.0)
    for k in range(args.steps):
        r = 0.3 * 0.7**k
        m_ours = marking.near_point(ours.points(), ours.triangles, 0.0, 0.0, r)
        t_ours, _, (ours_next, _) = timed(lambda: rivara.refine_step(ours, m_ours), args.repeat)
        m_theirs = marking.near_point(theirs.p.T, theirs.t.T, 0.0, 0.0, r)
        idx = np.flatnonzero(m_theirs)
        t_theirs, _, theirs_next = timed(lambda: theirs.refined(idx), args.repeat)
        ours, theirs = ours_next, theirs_next
        row(k + 1, r, "fourtle 4T-LE", ours.points(), ours.triangles, m_ours.sum(), t_ours, exact(ours))
        row(k + 1, r, "scikit-fem RGB", theirs.p.T, theirs.t.T, m_theirs.sum(), t_theirs)
        print(f"  step {k + 1}: {rows[-2]['elements']} / {rows[-1]['elements']} elements, "
              f"{t_ours * 1000:.1f} / {t_theirs * 1000:.1f} ms", file=sys.stderr, flush=True)

    print(f"L-shape, gmsh Delaunay size {args.size} ({mesh.n_elements} elements), disc 0.3·0.7^k at the "
          f"re-entrant corner, {args.steps} steps; time = median of {args.repeat} runs of the step")
    print(f"{'step':>4} {'radius':>8} | {'fourtle 4T-LE':^44} | {'scikit-fem RGB':^44}")
    sub = f"{'elements':>9} {'marked':>7} {'min angle':>9} {'shapes':>7} {'ms':>7}"
    print(f"{'':>4} {'':>8} | {sub} | {sub}")
    for k in range(args.steps + 1):
        a, b = rows[2 * k], rows[2 * k + 1]
        rad = f"{a['radius']:.5f}" if a["radius"] else "-"

        def cell(x):
            return (f"{x['elements']:>9} {x['marked']:>7} {x['smallest_angle_deg']:>8.3f}° {x['distinct_shapes']:>7} "
                    f"{x['seconds'] * 1000:>7.1f}")

        print(f"{k:>4} {rad:>8} | {cell(a)} | {cell(b)}")
    a0 = rows[0]["smallest_angle_deg"]
    print(f"initial smallest angle {a0:.3f}°; Rosenberg–Stenger bound for 4T-LE: {a0 / 2:.3f}°")
    print("shapes: fourtle's exact (its points are exact dyadic midpoints; written as floats its last mesh has "
          f"{rows[-2]['distinct_shapes_of_floats']} because the floats round); scikit-fem's of its float coordinates")
    out = ROOT / "results" / "bench_refine.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps({"machine": platform.platform(), "python": sys.version.split()[0],
                               "size": args.size, "initial_elements": mesh.n_elements, "rows": rows}, indent=2))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
