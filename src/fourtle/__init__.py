"""fourtle, the 4T-LE Explorer: the four-triangles longest-edge partition, computed exactly.

    from fourtle import Triangle, analyze, refine, class_counts
    from fourtle import class_graph, partition      # any longest-edge partition
    g = class_graph(Triangle.from_angles(60, 60, 60).squared_edges, "bisection")   # 3 classes

Importing ``fourtle`` is light: each name below is imported from its module on first use (PEP 562),
so ``fourtle --version`` and ``--help`` load neither numpy nor Qt (issue 20, item 8).
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

#: public name -> (module, attribute in it); ``None``: the module itself
_LAZY: dict[str, tuple[str, str | None]] = {
    "Analysis": (".core.analysis", "Analysis"),
    "analyze": (".core.analysis", "analyze"),
    "class_counts": (".core.analysis", "class_counts"),
    "ClassGraph": (".core.class_graph", "ClassGraph"),
    "class_graph": (".core.class_graph", "class_graph"),
    "DegenerateTriangleError": (".core.errors", "DegenerateTriangleError"),
    "FourtleError": (".core.errors", "FourtleError"),
    "InvalidInputError": (".core.errors", "InvalidInputError"),
    "LevelTooLargeError": (".core.errors", "LevelTooLargeError"),
    "OrbitTooLongError": (".core.errors", "OrbitTooLongError"),
    "PartitionAnalysis": (".core.family", "PartitionAnalysis"),
    "analyze_partition": (".core.family", "analyze_partition"),
    "Mesh": (".core.mesh", "Mesh"),
    "refine": (".core.mesh", "refine"),
    "Partition": (".core.partition", "Partition"),
    "partition": (".core.partition", "get"),
    "preset": (".core.presets", "preset"),
    "presets": (".core.presets", "presets"),
    "Triangle": (".core.triangle", "Triangle"),
    # the Python API (issue 19): read, report, certify, mark, refine, write, convert
    "api": (".api", None),
    **{name: (".api", name) for name in (
        "read", "sample", "from_arrays", "report", "certify",
        "mark_circle", "mark_box", "mark_angle", "mark_field", "mark_bulk",
        "refine_uniform", "refine_local", "initial_elements", "tags_of", "write",
        "orbit", "counts", "bounds", "smallest_angles",
        "to_skfem", "from_skfem", "to_meshio", "from_meshio", "picture",
    )},
}

__all__ = [
    "Analysis", "ClassGraph", "DegenerateTriangleError", "FourtleError", "InvalidInputError", "LevelTooLargeError",
    "Mesh", "OrbitTooLongError", "Partition", "PartitionAnalysis", "Triangle", "analyze", "analyze_partition",
    "class_counts", "class_graph", "partition", "preset", "presets", "refine",
]
# fourtle.api.__all__, in its order (tests/cli/test_startup_imports.py checks the two agree)
__all__ += ["api", *(name for name, (module, attr) in _LAZY.items() if module == ".api" and attr is not None)]


def __getattr__(name: str):
    """The public name ``name``, imported from its module on first use, then kept here."""
    try:
        module, attr = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    mod = importlib.import_module(module, __name__)
    value = mod if attr is None else getattr(mod, attr)
    globals()[name] = value  # the next lookup is an ordinary attribute
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
