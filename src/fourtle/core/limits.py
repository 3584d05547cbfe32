"""The largest work fourtle accepts, in one place: the CLI, the window and sessions check the same numbers.

Every size a user can type (a level, a sample count, a picture size) is checked against these
*before* any work starts, so a too-large request is one clear sentence, never a machine out of
memory or a traceback.  The numbers are fixed (not the momentarily free memory), so the same
command passes or fails the same way every time on a given machine.
"""

from __future__ import annotations

import os

from .errors import InvalidInputError, LevelTooLargeError

#: highest level for exact class counts (``class_counts``, ``analyze``): counts at level m have
#: about 0.6·m digits, and the recurrence costs about K·m big-integer additions
MAX_COUNT_LEVEL = 10_000

#: highest level whose every row (levels 0 … m) an ``Analysis`` keeps and prints; above it the
#: table stops here and the requested level's counts are given on their own
MAX_TABLE_LEVEL = 1_000

#: the table of every level also stops before its rows hold more than this many digits in all
#: (row m has min(m + 1, K) counts of about 0.6·m digits): long orbits get a shorter table, so
#: an analysis and its JSON stay tens of megabytes, not gigabytes
MAX_TABLE_DIGITS = 20_000_000

#: highest level the window's level control offers (counts exact; the mesh is drawn coarser)
MAX_WINDOW_LEVEL = 40

#: highest level :func:`fourtle.core.mesh.refine` builds (4**13 = 67 million faces; the grid
#: ids of level 15 would overflow int32)
MAX_MESH_LEVEL = 13

#: peak bytes per final face of ``refine``, measured (``/proc`` VmHWM in a fresh process minus
#: its resident size before the call, tests/core/test_limits.py): 29–30 B for T1, T2 and the right
#: isosceles triangle at level 10, 26 B for the equilateral and the needle at level 11, 25.5 B for T1
#: at level 12 (the output itself is 24 B: points, int32 faces, labels); 36 keeps a 20 % margin
MESH_BYTES_PER_FACE = 36

#: the mesh memory budget is this fraction of the machine's physical memory, capped below:
#: fixed for a machine, so the same command passes or fails the same way every time
MESH_MEMORY_FRACTION = 0.5
MESH_MEMORY_CAP = 8 << 30

#: peak bytes of ``fourtle mesh`` per written face, the refinement and the writer together
#: (``resource`` maxrss in a fresh process minus the imports, levels 9–11 of T1 and 7–8 of a
#: 32-element mesh): T1 132 B (VTU), 114 (MSH), 99 (VTK), 75 (OBJ); a mesh file 159, 190, 130,
#: 118 (its cell data class, shape and element are written too); about 12 % above each
MESH_COMMAND_BYTES_PER_FACE = {
    "triangle": {"vtu": 150, "gmsh": 130, "vtk": 115, "obj": 95},
    "mesh": {"vtu": 180, "gmsh": 215, "vtk": 150, "obj": 135},
}

#: peak bytes per element of the mesh a local refinement step makes (``rivara.refine_step`` and
#: its statistics: the old and new meshes, the edges, the exact triples as Python integers),
#: measured at 415 B on int64 grids (32 × 4^5 … 4^7 elements); Python-integer coordinates add
#: about 6 integers of the squared edges' size per element (2 000 B at 1 000-bit grids)
LOCAL_BYTES_PER_ELEMENT = 480
LOCAL_BYTES_PER_BIG_INT = 40
#: and about 1 MiB whatever the size (``tracemalloc`` of a step making 2 048 elements: 1.9 MB)
LOCAL_STEP_FIXED_BYTES = 2 << 20

#: --- the sizes the audits and the large-mesh report quote in ``fourtle audit --help`` and
#: ``fourtle analyze --help``: here, not in their numpy modules, so that the help imports no numpy
#: (issue 20 item 8); the modules take them from here under their own names

#: the paper audit (:mod:`fourtle.core.audit`): orbits longer than this are not tested, and at most
#: this many random triangles
AUDIT_DEFAULT_MAX_CLASSES = 100_000
AUDIT_MAX_SAMPLES = 10_000_000

#: the claims of a longest-edge partition (:mod:`fourtle.core.family_claims`): default caps, classes
#: for the finite partitions, levels for the others
CLAIMS_DEFAULT_MAX_CLASSES = 10_000
CLAIMS_DEFAULT_TRISECTION_LEVELS = 8
CLAIMS_DEFAULT_NSECTION_LEVELS = 6

#: the audit of a partition (:mod:`fourtle.core.family_audit`): grid resolution (columns = rows) of
#: the shape region, samples by default, and their bounds
FAMILY_AUDIT_DEFAULT_GRID = 12
FAMILY_AUDIT_DEFAULT_SAMPLES = 200
FAMILY_AUDIT_MAX_GRID = 256
FAMILY_AUDIT_MAX_SAMPLES = 100_000
FAMILY_AUDIT_MAX_LEVELS = 12
#: level caps of the audit (per shape) by default: an n-section's graph grows like n^level
#: (a trisection's much slower: most children are classes already found)
FAMILY_AUDIT_DEFAULT_LEVELS = {"trisection": CLAIMS_DEFAULT_TRISECTION_LEVELS, "nsection": 5}

#: the mesh report by chunks (:mod:`fourtle.core.mesh_chunks`):
#: the default number of elements per chunk (a worker's working set ~4 KB per element: ~400 MB)
DEFAULT_CHUNK_ELEMENTS = 100_000
#: meshes of more elements are reported by chunks even with one worker: the one-shot report's peak is
#: ~1.2 KB per element (1 M elements: 1.16 GB, bench_parallel), ~14 GB here; by chunks the reading
#: process peaks at ~0.7 KB per element (the reader's own peak: meshio and the checks) and each worker at
#: ~4 KB per element of its chunk; in one process the chunks cost about the one-shot report's time
#: (bench_parallel, 1 M elements: 5.23 s against 5.18 s)
AUTO_CHUNK_ELEMENTS = 12_000_000
#: the reading process's peak per element when the report goes by chunks (measured, bench_parallel:
#: 301 MB at 1 M elements, 2.41 GB at 10 M, its imports included)
BYTES_PER_MESH_ELEMENT = 300
#: a worker's own memory per element of its chunks (measured on Triangle meshes of the unit square, private
#: pages after a chunk, imports included: 170 MB for chunks of 83 k at 1 M, 256 MB for chunks of 100 k at 10 M;
#: a forked worker's resident size also counts the inherited mesh's pages it reads, shared with the reader)
BYTES_PER_CHUNK_ELEMENT = 2_600

#: largest squared edge accepted, in bits (float vertices give at most about 4 300 bits)
MAX_EDGE_BITS = 100_000

#: an orbit's classes may hold at most this many bits of squared edges in all (memory)
MAX_ORBIT_BITS = 1 << 31


def physical_memory() -> int | None:
    """Total physical memory in bytes, or None where the system does not say."""
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        return None
    return pages * size if pages > 0 and size > 0 else None


def mesh_memory_budget() -> int:
    """Bytes a command may use: half the physical memory, at most 8 GiB (2 GiB if unknown), or
    less when the environment variable ``FOURTLE_MEMORY_BUDGET`` says so (``500M``, ``2G``)."""
    phys = physical_memory()
    budget = 2 << 30 if phys is None else min(int(phys * MESH_MEMORY_FRACTION), MESH_MEMORY_CAP)
    text = os.environ.get("FOURTLE_MEMORY_BUDGET", "").strip()
    if text:
        return min(budget, _size(text))
    return budget


def _size(text: str) -> int:
    units = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30}
    t = text.upper().removesuffix("B").removesuffix("I")
    unit = t[-1:] if t[-1:] in units and t[-1:] else ""
    digits = t[:-1] if unit else t
    if not digits.isdigit() or len(digits) > 15:
        raise InvalidInputError(f"FOURTLE_MEMORY_BUDGET={_short(text)} is not a size like 500M or 2G.")
    return int(digits) * units[unit]


def local_step_bytes(elements: int, coordinate_bits: int) -> int:
    """Peak bytes of a local refinement step that makes ``elements`` elements on a grid of
    ``coordinate_bits``-bit integers (int64 up to 30 bits, Python integers above)."""
    per = LOCAL_BYTES_PER_ELEMENT
    if coordinate_bits > 30:
        per += 6 * (LOCAL_BYTES_PER_BIG_INT + coordinate_bits // 4)
    return per * elements + LOCAL_STEP_FIXED_BYTES


def check_memory(need: int, what: str, error=LevelTooLargeError, budget: int | None = None) -> None:
    """Refuse work that needs more than the memory budget: ``error`` saying ``what`` needs how much."""
    why = "the budget given" if budget is not None else (
        "FOURTLE_MEMORY_BUDGET" if os.environ.get("FOURTLE_MEMORY_BUDGET", "").strip() else
        "half the physical memory, at most 8 GiB")
    budget = mesh_memory_budget() if budget is None else budget
    if need > budget:
        raise error(f"{what} needs about {_bytes(need)} of memory, more than the {_bytes(budget)} allowed ({why}).")


def _bytes(n: int) -> str:
    return f"{n / 2**30:,.1f} GiB" if n >= 2**30 else f"{n / 2**20:,.0f} MiB"


def check_int(value, what: str, lo: int, hi: int, error=InvalidInputError) -> int:
    """``value`` as an int in ``lo … hi``, else ``error`` saying what is allowed.

    Refuses bools, non-integral floats, NaN and infinities without ever formatting a huge number
    in full (Python refuses ``str()`` of integers over 4 300 digits).
    """
    if isinstance(value, bool):
        raise InvalidInputError(f"{what} must be a whole number, got {value!r}.")
    if isinstance(value, (str, bytes)):
        raise InvalidInputError(f"{what} must be a whole number, got {_short(value)}.")
    if not isinstance(value, int):
        try:
            f = float(value)
        except (TypeError, ValueError, OverflowError):
            raise InvalidInputError(f"{what} must be a whole number, got {_short(value)}.") from None
        if f != f or f in (float("inf"), float("-inf")) or f != int(f):
            raise InvalidInputError(f"{what} must be a whole number, got {_short(value)}.")
        value = int(f)
    if value < lo:
        raise InvalidInputError(f"{what} must be between {lo:,} and {hi:,}, got {_short(value)}.")
    if value > hi:
        raise error(f"{what} must be between {lo:,} and {hi:,}, got {_short(value)}.")
    return value


def check_level(level, what: str = "The level", maximum: int = MAX_COUNT_LEVEL) -> int:
    """A refinement level in ``0 … maximum``: ``LevelTooLargeError`` above it,
    ``InvalidInputError`` for a negative or non-whole level.  Costs nothing for any size."""
    if isinstance(level, int) and not isinstance(level, bool) and level > maximum:
        raise LevelTooLargeError(f"{what} must be at most {maximum:,}, got {_short(level)}.")
    return check_int(level, what, 0, maximum, error=LevelTooLargeError)


def table_level(K: int, level: int) -> int:
    """The last level of the table of every level that an analysis of an orbit with ``K``
    classes keeps for ``level``: at most ``level`` and :data:`MAX_TABLE_LEVEL`, and at most
    :data:`MAX_TABLE_DIGITS` digits of counts in all (never below level 0)."""
    top = min(level, MAX_TABLE_LEVEL)
    digits = 0
    for m in range(top + 1):
        digits += min(m + 1, K) * (m * 0.60206 + 1)  # 4^m has 0.602·m + 1 digits
        if digits > MAX_TABLE_DIGITS:
            return max(0, m - 1)
    return top


def plural(n: int, word: str, many: str | None = None) -> str:
    """``"1 class"``, ``"2 classes"``: a count with its noun in the right number."""
    if n == 1:
        return f"1 {word}"
    return f"{_short(n)} {many or (word + 'es' if word.endswith(('s', 'x', 'ch', 'sh')) else word + 's')}"


def _short(value) -> str:
    """A number as text, abbreviated when it is huge (never hits the int-to-str limit)."""
    if isinstance(value, int) and not isinstance(value, bool):
        bits = abs(value).bit_length()
        if bits > 200:
            return f"{'-' if value < 0 else ''}a number of about {int(bits * 0.30103) + 1:,} digits"
        return f"{value:,}"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
