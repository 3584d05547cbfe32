"""What every benchmark here needs: run a function several times, keep the median and the best."""

import statistics
import time


def timed(fn, repeat):
    """``(median seconds, min seconds, last result)`` of ``repeat`` calls of ``fn``."""
    ts, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), min(ts), out
