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


def compile_sources(*dirs) -> str:
    """Compile fourtle's modules to bytecode before anything is timed, as a user's install has them.

    ``pip install`` compiles a package's modules, and an editable install's first run writes their
    ``__pycache__``; only then are starts and first calls what a user sees again and again.  A
    process run with ``PYTHONDONTWRITEBYTECODE=1`` (this project's shared machines set it) never
    writes them, so without this every fresh process would compile fourtle's ~100 modules from source
    (~0.3 s of a window's start, ~10 ms of a small mesh's report) while the peers' (numpy,
    matplotlib, PySide6, pyqtgraph) bytecode came with their wheels.  ``dirs``: source trees to
    compile besides the ``fourtle`` package this process imports.  Returns a line saying what it did.
    """
    import compileall
    import importlib.util
    import os
    from pathlib import Path

    spec = importlib.util.find_spec("fourtle")
    trees = [Path(p) for p in (spec.submodule_search_locations or [])] if spec else []
    trees += [Path(d) / "fourtle" if (Path(d) / "fourtle").is_dir() else Path(d) for d in dirs]
    done = []
    for t in dict.fromkeys(p.resolve() for p in trees if p.is_dir()):
        compileall.compile_dir(str(t), quiet=1, workers=1)
        done.append(str(t))
    said = "PYTHONDONTWRITEBYTECODE=1 here, so " if os.environ.get("PYTHONDONTWRITEBYTECODE") else ""
    return (f"bytecode: {said}fourtle's modules compiled before timing ({', '.join(done) or 'none found'}), "
            "as an installed fourtle has them")


def rss_now() -> int:
    """This process's resident size in bytes now (Linux ``/proc/self/statm``)."""
    import os

    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def reset_peak() -> bool:
    """Make this process's peak resident size its present size (Linux ≥ 4.0: ``/proc/self/clear_refs``),
    so that :func:`peak_rss` then tells the peak of what runs after; False where it cannot."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
        return True
    except OSError:
        return False


def peak_rss() -> int:
    """This process's own peak resident size in bytes since it started (or since :func:`reset_peak`).

    Not ``getrusage(...).ru_maxrss``: Linux carries a process's maximum over ``fork`` and ``exec``,
    so a child started by a benchmark that already held gigabytes reports the parent's peak, not
    its own (measured: a child of a 2 GB parent says 2 073 MB, its ``VmHWM`` 8 MB).  ``VmHWM`` of
    ``/proc/self/status`` is the process's own; ``ru_maxrss`` only where there is no ``/proc``."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
