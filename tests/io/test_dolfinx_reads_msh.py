"""DOLFINx's gmsh reader reads the tagged .msh 4.1 fourtle writes (issue 19, part 2).

DOLFINx has no pip wheel: it runs where a system Python has it (Debian/Ubuntu:
``apt-get install python3-dolfinx python3-gmsh``), so this test drives ``/usr/bin/python3`` (or
``$FOURTLE_DOLFINX_PYTHON``) in a subprocess and skips, saying so, where that Python lacks it.
The script (``dolfinx_read.py``) builds the DOLFINx mesh with ``dolfinx.io.gmshio`` and integrates 1
over each physical group (``dx(tag)`` on the cell tags, ``ds(tag)`` on the facet tags).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from mesh_samples import TWO_SUBDOMAINS_GROUPS, gmsh_two_subdomains

from fourtle.core import rivara
from fourtle.core import tags as T
from fourtle.core.mesh_refine import refine_trimesh
from fourtle.io.mesh_read import read_mesh
from fourtle.io.tagged import write_tagged

SCRIPT = Path(__file__).with_name("dolfinx_read.py")
MEASURE = {"left": 1.0, "right": 1.0, "bottom": 2.0, "top": 2.0, "inlet": 1.0, "outlet": 1.0}


def _dolfinx_python() -> str:
    py = os.environ.get("FOURTLE_DOLFINX_PYTHON") or shutil.which("python3", path="/usr/bin")
    if not py:
        pytest.skip("no system python3 to run DOLFINx with")
    probe = subprocess.run([py, "-c", "import dolfinx.io.gmshio, gmsh, mpi4py"], capture_output=True, timeout=120)
    if probe.returncode != 0:
        pytest.skip(f"DOLFINx or gmsh not importable by {py} (apt-get install python3-dolfinx python3-gmsh)")
    return py


def _read(py: str, path: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    r = subprocess.run([py, str(SCRIPT), str(path)], capture_output=True, text=True, timeout=600, env=env,
                       cwd=path.parent)
    assert r.returncode == 0, r.stderr[-3000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_dolfinx_reads_uniform_and_local_refinements_with_every_tag(tmp_path):
    py = _dolfinx_python()
    pytest.importorskip("gmsh")
    mesh = read_mesh(gmsh_two_subdomains(tmp_path / "two.msh", 0.3))
    r = refine_trimesh(mesh, 2)
    write_tagged(tmp_path / "u.msh", r.points, r.triangles, T.refine_uniform(mesh.tags, r), None)
    lm, track = rivara.from_trimesh(mesh), T.LocalTags(mesh.tags)
    for k in range(5):
        c = lm.points()[lm.triangles].mean(axis=1)
        lm, _ = rivara.refine_step(lm, np.hypot(c[:, 0] - 1.0, c[:, 1]) < 0.6 * 0.7**k)
        track.step(lm)
    write_tagged(tmp_path / "l.msh", lm.points(), lm.triangles, track.tags(), None)
    want_groups = {name: [dim, tag] for name, (tag, dim) in TWO_SUBDOMAINS_GROUPS.items()}
    for path, n in ((tmp_path / "u.msh", r.n_faces), (tmp_path / "l.msh", lm.n_elements)):
        got = _read(py, path)
        assert got["cells"] == n, path.name
        assert got["groups"] == want_groups, path.name
        assert got["cell_tags"] == sorted(t for t, d in TWO_SUBDOMAINS_GROUPS.values() if d == 2)
        assert got["facet_tags"] == sorted(t for t, d in TWO_SUBDOMAINS_GROUPS.values() if d == 1)
        for name, want in MEASURE.items():
            assert got["measure"][name] == pytest.approx(want, rel=1e-12), (path.name, name)
