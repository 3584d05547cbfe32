"""fourtle, the 4T-LE Explorer: the four-triangles longest-edge partition, computed exactly.

    from fourtle import Triangle, analyze, refine, class_counts
"""

from .core.analysis import Analysis, analyze, class_counts
from .core.errors import (
    DegenerateTriangleError,
    FourtleError,
    InvalidInputError,
    LevelTooLargeError,
    OrbitTooLongError,
)
from .core.mesh import Mesh, refine
from .core.presets import preset, presets
from .core.triangle import Triangle

__version__ = "0.1.0"

__all__ = [
    "Analysis", "DegenerateTriangleError", "FourtleError", "InvalidInputError", "LevelTooLargeError",
    "Mesh", "OrbitTooLongError", "Triangle", "analyze", "class_counts", "preset", "presets", "refine",
]
