"""A per-element indicator that the user's own code wrote, for marking (issue 11 part 2).

Three sources, one value per element of the mesh as :func:`fourtle.io.mesh_read.read_mesh` numbers
them (all triangle blocks of the file, in order):

* a cell-data field of the mesh file itself (``name``: e.g. ``error`` written by a solver);
* a ``.npy`` file holding a 1-D array;
* a ``.csv``/``.txt`` file: one number per line, or a header row and the column ``column`` (the
  first column by default).

A missing field lists the fields the file has; an array of the wrong length, a non-number or a
NaN is refused with a sentence naming where.
"""

from __future__ import annotations

import contextlib
import csv
import io
import os
import warnings
from pathlib import Path

import numpy as np

from ..core.errors import FourtleError

ARRAY_SUFFIXES = (".npy", ".csv", ".txt")


def is_array_file(source: str) -> bool:
    return Path(source).suffix.lower() in ARRAY_SUFFIXES


def read_indicator(source: str, mesh, *, column: str | None = None) -> np.ndarray:
    """The indicator ``(T,) float64`` for the elements of ``mesh`` (a TriMesh) from ``source``:
    a ``.npy``/``.csv`` file, else the name of a cell-data field of ``mesh.path``."""
    if is_array_file(source):
        values = _read_array(Path(source), column)
        n_file = mesh.n_elements + len(getattr(mesh, "skipped", []))
        if values.size == n_file and n_file != mesh.n_elements:
            values = values[np.asarray(mesh.element_ids)]
        where = source
    else:
        values = _read_field(mesh.path, source)[np.asarray(mesh.element_ids)]
        where = f"the field {source!r} of {mesh.path}"
    if values.size != mesh.n_elements:
        raise FourtleError(f"{where} has {values.size} values, but the mesh has {mesh.n_elements} elements.")
    bad = ~np.isfinite(values)
    if bad.any():
        e = int(np.argmax(bad))
        raise FourtleError(f"{where}: the value of element {e} is {float(values[e])!r}, not a finite number.")
    return values


def _read_array(p: Path, column: str | None) -> np.ndarray:
    if not p.is_file():
        raise FourtleError(f"There is no indicator file {p}.")
    if p.suffix.lower() == ".npy":
        try:
            a = np.load(p, allow_pickle=False)
        except Exception as e:  # noqa: BLE001 - numpy raises several kinds for a bad file
            raise FourtleError(f"{p} is not a NumPy array file: {e}") from None
        a = np.asarray(a)
        if a.ndim != 1 and not (a.ndim == 2 and 1 in a.shape):
            raise FourtleError(f"{p} holds an array of shape {a.shape}; an indicator is one value per element.")
        if not (np.issubdtype(a.dtype, np.number) or a.dtype == bool):
            raise FourtleError(f"{p} holds {a.dtype} values, not numbers.")
        return a.astype(np.float64).ravel()
    rows = list(csv.reader(p.read_text(encoding="utf-8", errors="replace").splitlines()))
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise FourtleError(f"{p} holds no values.")
    col = 0
    start = 0
    if not _is_number(rows[0][0]) or (len(rows[0]) > 1 and not all(_is_number(c) for c in rows[0])):
        header = [c.strip() for c in rows[0]]
        start = 1
        if column is not None:
            if column not in header:
                raise FourtleError(f"{p} has no column {column!r}; its columns are {', '.join(header)}.")
            col = header.index(column)
    out = []
    for k, r in enumerate(rows[start:], start=start + 1):
        if col >= len(r) or not _is_number(r[col]):
            got = r[col] if col < len(r) else "nothing"
            raise FourtleError(f"{p}, line {k}: {got!r} is not a number.")
        out.append(float(r[col]))
    return np.array(out, dtype=np.float64)


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def _read_field(path, name: str) -> np.ndarray:
    import meshio

    if not path:
        raise FourtleError(f"The mesh has no file to read the field {name!r} from.")
    said = io.StringIO()
    try:
        with warnings.catch_warnings(), contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            warnings.simplefilter("ignore")
            m = meshio.read(os.fspath(path))
    except (Exception, SystemExit) as e:  # noqa: BLE001 - meshio raises many kinds
        raise FourtleError(f"meshio cannot read {path}: {e}") from None
    fields = sorted(k for k in m.cell_data if not k.startswith(("gmsh:", "vtk")))
    if name not in m.cell_data:
        have = f"its cell-data fields are {', '.join(fields)}" if fields else "it has no cell-data fields"
        raise FourtleError(f"{path} has no cell-data field {name!r}; {have} "
                           "(or give a .npy or .csv file of one value per element).")
    parts = []
    for cb, data in zip(m.cells, m.cell_data[name]):
        if cb.type == "triangle":
            d = np.asarray(data)
            if d.ndim > 1:
                if d.shape[1] != 1:
                    raise FourtleError(f"The field {name!r} of {path} has {d.shape[1]} components per element; "
                                       "an indicator is one number.")
                d = d[:, 0]
            parts.append(d.astype(np.float64))
    return np.concatenate(parts) if parts else np.zeros(0)
