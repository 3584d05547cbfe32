"""The normalized shape space of Figs. 10 and 11 (SPEC §5).

Every similarity class is mapped so that its longest edge is ``[0, 1]`` and its apex ``z`` lies
in ``Re z <= 1/2``, ``Im z > 0``.  All shapes then fill the region bounded by ``Re z = 1/2``,
``|z - 1| = 1`` and the real axis; the circle ``|z - 1/2| = 1/2`` separates obtuse shapes (inside)
from acute ones.
"""

from __future__ import annotations

import math

import numpy as np

from .orbit import Orbit

EQUILATERAL = (0.5, math.sqrt(3) / 2)


def apex_points(orbit: Orbit) -> np.ndarray:
    """``(K, 2)`` normalized apexes of the orbit's classes, in orbit order."""
    return np.array([c.apex for c in orbit.classes], np.float64).reshape(-1, 2)


def boundary_curves(samples: int = 200) -> dict[str, np.ndarray]:
    """Polylines ``(n, 2)`` of the region's boundary and of the right-angle circle."""
    th = np.linspace(0.0, math.pi / 3, samples)  # |z - 1| = 1 from z = 0 up to the equilateral apex
    outer = np.column_stack([1 - np.cos(th), np.sin(th)])
    ph = np.linspace(math.pi, math.pi / 2, samples)  # |z - 1/2| = 1/2 from 0 to 1/2 + i/2
    right = np.column_stack([0.5 + 0.5 * np.cos(ph), 0.5 * np.sin(ph)])
    return {
        "outer_arc": outer,
        "symmetry_line": np.array([[0.5, 0.0], list(EQUILATERAL)]),
        "base": np.array([[0.0, 0.0], [0.5, 0.0]]),
        "right_circle": right,
    }


def in_region(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Whether apexes lie in the closed normalized region (floating point, for drawing)."""
    x, y = np.asarray(x), np.asarray(y)
    return (x <= 0.5) & (y > 0) & ((x - 1) ** 2 + y**2 <= 1)


def log_apex(t: tuple[int, int, int]) -> tuple[float, float]:
    """``(Re z, log10 Im z)`` of the normalized apex of the sorted triple ``t``, from the integers.

    ``Im z = sqrt(16·Area²) / (2a)`` (``a`` the longest squared edge), so its logarithm is taken from the exact integers: it stays
    finite for needles whose ``Im z`` is far below the smallest float.
    """
    from . import exact

    a, b, c = t
    d = exact.area16(a, b, c)
    x = (a + c - b) / (2 * a)
    return (x, 0.5 * math.log10(d) - math.log10(2 * a))


def log_apex_points(orbit: Orbit) -> np.ndarray:
    """``(K, 2)`` of :func:`log_apex` for every class, in orbit order (the shape editor's coordinates)."""
    return np.array([log_apex(c.squared_edges) for c in orbit.classes], np.float64).reshape(-1, 2)
