"""Ticks, limits and scales of the figures terminate and stay finite for any finite input (issue 17
items 1 and 2): a tick loop that never advanced (step below the rounding unit) filled the memory,
and pixels per unit of a mesh 1e-320 wide divided by zero."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from PySide6 import QtCore, QtGui

from fourtle.gui.figures.canvas import MAX_TICKS, Axes, Figure, nice_ticks, tick_text, usable_limits

TINY = 5e-324
# ends that broke a tick loop or a scale: below the rounding unit, denormal, near the float range
EXTREME = [(45.0, math.nextafter(45.0, 99)), (1.0, 1.0000000000000002), (0.0, TINY), (0.0, 1e-320),
           (-1e-320, 1e-320), (1e-320, 1.5e-320), (-1.7976931348623157e308, 1.7976931348623157e308),
           (1e308, 1.7976931348623157e308), (-1e308, -1e307), (1e300, 1e300 * (1 + 4e-16)), (0.0, 1e308),
           (2.0**-1074, 2.0**-1073), (-5.0, 5.0), (1e15, 1e15 + 2), (123456789.0, 123456789.00000001)]


def _in_child(code: str, timeout: float = 60) -> str:
    """Run ``code`` in a fresh interpreter with a memory cap, so an endless tick loop fails the
    test (timeout or MemoryError) instead of filling the machine."""
    prog = "import resource; resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))\n" + textwrap.dedent(code)
    try:
        p = subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"did not end within {timeout} s")
    assert p.returncode == 0, p.stderr[-2000:]
    return p.stdout


def test_nice_ticks_end_and_are_few_finite_and_increasing_for_extreme_ends():
    out = _in_child(f"""
        import math
        from fourtle.gui.figures.canvas import nice_ticks, tick_text
        for lo, hi in {EXTREME!r}:
            for target in (1, 5, 6, 1000):
                for integer in (False, True):
                    t = nice_ticks(lo, hi, target=target, integer=integer)
                    step = t[1] - t[0] if len(t) > 1 else 1.0
                    print(len(t), all(map(math.isfinite, t)), all(b > a for a, b in zip(t, t[1:])),
                          max((len(tick_text(v, step)) for v in t), default=0))
    """)
    rows = [ln.split() for ln in out.splitlines()]
    assert len(rows) == len(EXTREME) * 8
    for n, finite, increasing, longest in rows:
        assert int(n) <= MAX_TICKS and finite == "True" and increasing == "True"
        assert int(longest) <= 30  # a label, not 320 decimals


@pytest.mark.parametrize("lo,hi", EXTREME)
def test_ticks_lie_in_the_range_and_resolve(lo, hi):
    t = nice_ticks(lo, hi)
    assert t, (lo, hi)
    inside = [v for v in t if lo <= v <= hi]
    assert inside or hi - lo < 8 * math.ulp(max(abs(lo), abs(hi))), (lo, hi, t)
    assert len(set(t)) == len(t)  # each tick a distinct float: the step is above the rounding unit


def test_ordinary_ticks_unchanged():
    assert nice_ticks(0, 40, integer=True) == [0, 10, 20, 30, 40]
    assert nice_ticks(-1, 1) == pytest.approx([-1.0, -0.6, -0.2, 0.2, 0.6, 1.0]) or \
        nice_ticks(-1, 1) == pytest.approx([-1.0, -0.5, 0.0, 0.5, 1.0])
    assert tick_text(0.2, 0.2) == "0.2" and tick_text(30.0, 10.0) == "30"
    assert tick_text(1.5e-320, 5e-321) == "1.5e-320"


@pytest.mark.parametrize("lo,hi", EXTREME + [(0.0, 0.0), (1e-320, 1e-320), (float("-inf"), float("inf"))])
def test_usable_limits_are_finite_non_empty_and_keep_an_ordinary_range(lo, hi):
    a, b = usable_limits(lo, hi)
    assert math.isfinite(a) and math.isfinite(b) and math.isfinite(b / 2 - a / 2) and b > a
    assert usable_limits(-2.0, 3.0) == (-2.0, 3.0)


def _picture(scale: float) -> np.ndarray:
    """An equal-aspect figure of a right triangle scaled by ``scale``, as grey levels."""
    ax = Axes(equal=True, axes_visible=False)
    ax.polygon([(0, 0), (scale, 0), (0, 0.5 * scale)], fill="#000000", stroke=None)
    fig = Figure([ax], 200, 160)
    img = QtGui.QImage(200, 160, QtGui.QImage.Format.Format_ARGB32)
    img.fill(QtGui.QColor("white"))
    p = QtGui.QPainter(img)
    fig.paint(p, QtCore.QRectF(0, 0, 200, 160))
    p.end()
    ptr = img.constBits()
    return np.frombuffer(ptr, np.uint8).reshape(160, 200, 4)[..., 0].copy()


@pytest.mark.parametrize("k", [-1064, -1060, -1000, -500, 500, 1000, 1020])
def test_an_equal_aspect_figure_is_the_same_picture_at_any_scale(qapp, k):
    base = _picture(1.0)
    dark = base < 128
    assert 0.2 < dark.mean() < 0.6  # the triangle fills its half of the plot
    other = _picture(2.0**k)
    # denormal coordinates keep fewer digits: a few pixels of the antialiased edge may differ
    assert (np.abs(other.astype(int) - base) > 64).mean() < 0.01, k
