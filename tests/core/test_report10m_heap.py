"""A large mesh's memory is given back when its work is done, or with FOURTLE_HEAP_TRIM=0 kept by the
process for the next (issue 20 item 1, the 10 M report: its second call in one process faulted 1.4 M
pages again when given back).  Checked on the real glibc in a fresh process (the settings are the
process's): kept, the pages a large work freed are those the next one takes, no new page faults."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

_CHILD = r"""
import json, resource, sys
import numpy as np
from fourtle.core import mesh_fast as F

F.HEAP_KEPT_ELEMENTS = 10  # (a "large" mesh: these 64 MiB stand for a 10 M-element report's arrays)
n = 8 << 20

def faults():
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt

with F.kept_heap(100):
    a = np.ones(n)  # (64 MiB: above glibc's mmap threshold, on the heap while kept)
    a += 1
    del a
with F.kept_heap(100):  # the next large work (the second report)
    f0 = faults()
    b = np.ones(n)
    took = faults() - f0
    del b
print(json.dumps({"faults": took, "pages": n * 8 // 4096, "glibc": F._mallopt() is not None}))
"""


def _second_work_faults(trim: str | None) -> dict:
    env = dict(os.environ)
    env.pop("FOURTLE_HEAP_TRIM", None)
    if trim is not None:
        env["FOURTLE_HEAP_TRIM"] = trim
    src = os.path.join(os.path.dirname(__file__), "..", "..", "src")
    env["PYTHONPATH"] = os.path.abspath(src) + os.pathsep + env.get("PYTHONPATH", "")
    r = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_the_next_large_work_takes_the_kept_memory_without_page_faults():
    kept = _second_work_faults("0")  # FOURTLE_HEAP_TRIM=0: kept for the next
    if not kept["glibc"]:
        pytest.skip("not glibc: nothing kept")
    assert kept["faults"] < kept["pages"] // 20  # (a few: numpy's own small allocations)
    given = _second_work_faults(None)  # by default given back after each, faulted again
    assert given["faults"] > kept["pages"] // 2
