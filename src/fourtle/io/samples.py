"""The sample meshes shipped with fourtle (issue 10, part 7), made by gmsh with
``tools/make_sample_meshes.py`` (which says exactly how each was made).

>>> from fourtle.io.samples import SAMPLES, sample_path
>>> from fourtle.io.mesh_read import read_mesh
>>> mesh = read_mesh(sample_path("lshape"))
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from ..core.errors import FourtleError

#: name -> one-line description, in the order a menu lists them
SAMPLES: dict[str, str] = {
    "hole": "Delaunay mesh of a rectangle with a circular hole (gmsh, uniform size; 1 320 elements)",
    "lshape": "L-shaped domain graded towards its re-entrant corner (gmsh Frontal-Delaunay; 710 elements)",
    "slivers": "deliberately poor mesh of a thin strip: flat obtuse slivers with long orbits (gmsh transfinite; "
               "360 elements)",
}


def sample_path(name: str) -> Path:
    """The file of the sample mesh ``name`` (a key of :data:`SAMPLES`)."""
    if name not in SAMPLES:
        raise FourtleError(f"There is no sample mesh {name!r}: the samples are {', '.join(SAMPLES)}.")
    ref = resources.files("fourtle").joinpath("resources", "meshes", f"{name}.msh")
    path = Path(str(ref))
    if not path.is_file():  # pragma: no cover - an installation without its package data
        raise FourtleError(f"The sample mesh {name!r} is missing from this installation ({path}).")
    return path
