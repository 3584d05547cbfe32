"""benchmarks/bench_copy_floor.py: it times the refinement's own edge keys, its ratios are those of
the seconds it prints, and a row's parts are what they say (in-process, on a tiny mesh).  No
timing is asserted."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from mesh_samples import grid_mesh

BENCH = Path(__file__).resolve().parent.parent / "benchmarks"
sys.path.insert(0, str(BENCH))
import bench_copy_floor as cf  # noqa: E402

from fourtle.core import mesh_refine as MR  # noqa: E402
from fourtle.io.mesh_read import from_arrays  # noqa: E402


def test_the_keys_sorted_are_the_refinements_edge_keys():
    pts, tri = grid_mesh(5, 4, jitter=0.3, seed=2)
    key = cf.edge_keys(tri, len(pts))
    assert key.dtype == np.int64 and key.size == 3 * len(tri) and np.unique(key).size == key.size
    n = key.size
    ib, vb = (n - 1).bit_length(), (len(pts) - 1).bit_length()
    k = np.sort(key) >> ib  # without the positions: the edges in the refinement's order
    u, w, eid, edges = MR._edge_numbers(tri, len(pts))
    ukey = np.unique(k)
    assert np.array_equal(ukey >> vb, u) and np.array_equal(ukey & ((1 << vb) - 1), w)
    # each position's key names the edge _edge_numbers gives that element's edge
    pos = key & ((1 << ib) - 1)
    rank = np.searchsorted(ukey, key >> ib)
    assert np.array_equal(eid.T.reshape(-1)[pos], rank)


def test_a_row_measures_its_parts():
    pts, tri = grid_mesh(4, 3, jitter=0.2, seed=1)
    row = cf.measure(pts, tri, 2, repeat=2)
    assert row["faces"] == 16 * len(tri) and row["keys"] == 3 * len(tri)
    got = MR.refine_trimesh(from_arrays(pts, tri), 2)
    assert row["output_bytes"] == sum(a.nbytes for a in cf.out_arrays(got))
    assert all(row[f"{p}_s"] > 0 for p in cf.PARTS)


def test_ratios_and_the_verdict_are_the_rows_own_numbers():
    row = {"size": "10k", "level": 1, "faces": 40, "fourtle_s": 4e-3, "copy_s": 1e-4, "sort_s": 6e-4,
           "fixed_s": 4.5e-4, "load": 0.5}
    q = cf.ratios(row)
    assert q["fourtle/copy"] == pytest.approx(40) and q["(sort+fixed)/copy"] == pytest.approx(10.5)
    assert q["beyond reach"] is True
    row["fixed_s"] = 3.9e-4  # 6 + 3.9 = 9.9: within reach of the 10x bound by these two
    assert cf.ratios(row)["beyond reach"] is False
    text = cf.table([row])
    cells = [c.strip() for c in text.splitlines()[2].strip("|").split("|")]
    assert cells[7:12] == ["40.00", "6.00", "3.90", "9.90", "no"]
