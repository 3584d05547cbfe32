"""Read a .msh with DOLFINx's gmsh reader (dolfinx.io.gmshio) and print per-tag measures as JSON."""
import json, sys
import gmsh
from mpi4py import MPI
from dolfinx.io import gmshio
from dolfinx import fem
import ufl

path = sys.argv[1]
gmsh.initialize(["-noenv"], readConfigFiles=False)
gmsh.option.setNumber("General.Terminal", 0)
gmsh.merge(path)
groups = {gmsh.model.getPhysicalName(d, t): [d, t] for d, t in gmsh.model.getPhysicalGroups()}
# read_from_msh of DOLFINx 0.5 returns before it builds the mesh (a bug fixed in 0.6); it is this call:
mesh, ct, ft = gmshio.model_to_mesh(gmsh.model, MPI.COMM_WORLD, 0, gdim=2)
gmsh.finalize()
dx = ufl.Measure("dx", domain=mesh, subdomain_data=ct)
ds = ufl.Measure("ds", domain=mesh, subdomain_data=ft)
one = fem.Constant(mesh, 1.0)
out = {"cells": int(mesh.topology.index_map(2).size_local), "groups": groups, "measure": {}}
for name, (d, t) in groups.items():
    m = dx(t) if d == 2 else ds(t)
    out["measure"][name] = float(fem.assemble_scalar(fem.form(one * m)))
out["cell_tags"] = sorted(set(int(v) for v in ct.values))
out["facet_tags"] = sorted(set(int(v) for v in ft.values))
print(json.dumps(out))
