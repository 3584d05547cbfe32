"""``fourtle analyze --mesh FILE``: the exact report of a mesh under iterated 4T-LE (issue 10), or
under another longest-edge partition with ``--partition P`` (issue 18: every element's class graph,
:mod:`fourtle.core.mesh_family`).

:mod:`fourtle.commands.analyze` adds these options and hands over to :func:`run_mesh` when
``--mesh`` is given.
"""

from __future__ import annotations

import argparse
import sys

from ..core.errors import InvalidInputError
from ._common import level_from_args, number, partition_from_args, partition_given, plural, whole

MESH_TABLES = ("elements", "shapes", "histogram")
#: the smallest angle (degrees) below which a triangle counts as poor in the report
DEFAULT_THRESHOLD_DEG = 20.0


def add_mesh_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--skip-degenerate", action="store_true",
                   help="with --mesh: leave degenerate elements out (and say which) instead of refusing the mesh")
    p.add_argument("--claims", action="store_true",
                   help="with --mesh: every claim of the paper (SPEC §4) over the elements: how many it holds for, "
                        "fails for, and the first failing elements (evaluates each distinct shape: ~0.3 ms each)")
    p.add_argument("--threshold", type=number, default=None, metavar="DEG",
                   help="with --mesh: the fraction of triangles whose smallest angle is below DEG degrees "
                        f"(default {DEFAULT_THRESHOLD_DEG:g})")
    from ..core import limits as C  # the chunk sizes only: mesh_chunks imports numpy, this help does not

    g = p.add_argument_group(
        "large meshes (--mesh, 4T-LE report)",
        f"The report by chunks of elements gives the same text and JSON as the one-shot report. A mesh of more than "
        f"{C.AUTO_CHUNK_ELEMENTS:,} elements is reported by chunks even with one worker. Memory by chunks: "
        f"~{C.BYTES_PER_MESH_ELEMENT:,} bytes per element of the mesh in this process (the reader's peak) and "
        f"~{C.BYTES_PER_CHUNK_ELEMENT:,} bytes per element of a chunk in each worker, of its own (the default chunk of "
        f"{C.DEFAULT_CHUNK_ELEMENTS:,} elements: ~{C.DEFAULT_CHUNK_ELEMENTS * C.BYTES_PER_CHUNK_ELEMENT / 1e6:.0f} MB "
        f"per worker); the one-shot report: ~650 bytes per element in one process, about as fast as the "
        f"chunks in one process.")
    g.add_argument("--workers", type=whole, default=None, metavar="N",
                   help="split the report over N processes (concurrent.futures; default 1: this process)")
    g.add_argument("--chunk-elements", type=whole, default=None, metavar="K",
                   help=f"elements per chunk (default {C.DEFAULT_CHUNK_ELEMENTS:,}, or fewer so that each of several "
                        "workers gets ~4 chunks, not under 10,000; smaller: less memory per worker)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the chunks on Dask: local-dask (a local cluster of --workers processes) or "
                        "tcp://host:8786 (a running `dask scheduler`); needs pip install 'fourtle[dask]'")


def check_mesh_options(args: argparse.Namespace) -> bool:
    """Whether this is a mesh report; a mesh-only option without ``--mesh`` (or a triangle table
    with it) is one clear sentence."""
    mesh = getattr(args, "mesh", None)
    csv = getattr(args, "csv", None)
    if mesh is None:
        if csv in MESH_TABLES:
            raise InvalidInputError(f"--csv {csv} is a table of a mesh: give the mesh with --mesh FILE.")
        for opt, given in (("--skip-degenerate", args.skip_degenerate), ("--threshold", args.threshold is not None),
                           ("--claims", getattr(args, "claims", False)), *_chunk_options(args)):
            if given:
                raise InvalidInputError(f"{opt} is for a mesh: give the mesh with --mesh FILE.")
        return False
    if csv is not None and csv not in MESH_TABLES:
        raise InvalidInputError(f"--csv {csv} is a table of one triangle; a mesh has --csv elements, shapes or histogram.")
    return True


def _chunk_options(args) -> list:
    return [("--workers", getattr(args, "workers", None) is not None),
            ("--chunk-elements", getattr(args, "chunk_elements", None) is not None),
            ("--scheduler", getattr(args, "scheduler", None) is not None)]


def _chunk_settings(args) -> tuple:
    """``(explicit, workers, chunk_elements, scheduler)`` of the large-mesh options, checked."""
    from ..core import mesh_chunks as C

    explicit = [opt for opt, given in _chunk_options(args) if given]
    workers = 1 if args.workers is None else args.workers
    if not 1 <= workers <= C.MAX_WORKERS:
        raise InvalidInputError(f"--workers must be a whole number from 1 to {C.MAX_WORKERS:,}, got {workers}.")
    k = args.chunk_elements
    if k is not None and k < 1:
        raise InvalidInputError(f"--chunk-elements must be at least 1 element, got {k}.")
    sched = args.scheduler
    if sched is not None and not sched.strip():
        raise InvalidInputError("--scheduler needs an address: local-dask or tcp://host:8786.")
    return explicit, workers, k, sched


def run_mesh(args: argparse.Namespace) -> int:
    from ..core import mesh_chunks as C
    from ..core.limits import check_level
    from ..core.mesh_analysis import MAX_MESH_LEVEL

    partition = partition_from_args(args)
    explicit, workers, k, sched = _chunk_settings(args)
    if not partition.is_4tle:
        if explicit:
            raise InvalidInputError(f"{explicit[0]} is for the 4T-LE mesh report; under {partition.label} the "
                                    "report runs in one process.")
        return run_mesh_partition(args, partition)
    if getattr(args, "max_classes", None) is not None:
        raise InvalidInputError("--max-classes with --mesh is for a partition other than 4t-le (each shape's "
                                "class search); a mesh's 4T-LE orbits are not capped.")
    level = check_level(level_from_args(args), "--level", MAX_MESH_LEVEL)
    thr = DEFAULT_THRESHOLD_DEG if args.threshold is None else args.threshold
    if explicit and args.csv:
        raise InvalidInputError(f"--csv {args.csv} lists every element or shape of the whole mesh: it is made in "
                                f"one process, without {explicit[0]}.")
    if explicit and args.claims:
        raise InvalidInputError(f"--claims evaluates every distinct shape of the whole mesh in one process: "
                                f"leave out {explicit[0]}.")
    if sched is not None:
        C.import_distributed()  # said before the mesh is read
    mesh = C.read_mesh_arrays(args.mesh, skip_degenerate=args.skip_degenerate)
    if not explicit and (args.csv or args.claims or mesh.n_elements <= C.AUTO_CHUNK_ELEMENTS):
        k = mesh.n_elements  # today's one-shot report
    report = C.analyze_chunked(mesh, level, threshold_deg=thr, chunk_elements=k, workers=workers, scheduler=sched)
    claims = report.claims_summary() if args.claims else None
    if args.json:
        if claims is None and not partition_given(args):
            text = report.to_json()
        else:
            import json

            d = report.as_dict()
            if partition_given(args):
                d = {"file": d.pop("file"), "partition": "4t-le", **d}
            if claims is not None:
                d["claims"] = claims
            text = json.dumps(d, indent=2, ensure_ascii=False) + "\n"
    elif args.csv:
        if claims is not None:
            raise InvalidInputError("--claims is part of the text or JSON report, not of a CSV table.")
        text = report.csv(args.csv)
    else:
        text = format_text(report, getattr(args, "max_rows", 60))
        if claims is not None:
            text += format_claims(claims, report)
    sys.stdout.write(text)
    return 0


def run_mesh_partition(args: argparse.Namespace, partition) -> int:
    """``analyze --mesh FILE --partition P`` (P not 4T-LE): every shape's class graph under P."""
    from ..core.limits import check_level
    from ..core.mesh_family import DEFAULT_SHAPE_CLASSES, MAX_PARTITION_MESH_LEVEL, analyze_mesh_partition
    from ..io.mesh_read import read_mesh

    if getattr(args, "claims", False):
        raise InvalidInputError(f"--claims with --mesh evaluates the paper's 4T-LE claims; under {partition.label} "
                                f"use `fourtle audit --partition {partition.key}` or analyze one element's shape.")
    level = check_level(level_from_args(args), "--level", MAX_PARTITION_MESH_LEVEL)
    thr = DEFAULT_THRESHOLD_DEG if args.threshold is None else args.threshold
    cap = getattr(args, "max_classes", None)
    cap = DEFAULT_SHAPE_CLASSES if cap is None else cap
    if not 1 <= cap <= 10**7:
        raise InvalidInputError(f"--max-classes must be between 1 and 10,000,000, got {cap}.")
    mesh = read_mesh(args.mesh, skip_degenerate=args.skip_degenerate)
    report = analyze_mesh_partition(mesh, partition, level, threshold_deg=thr, max_classes=cap)
    if args.json:
        text = report.to_json()
    elif args.csv:
        text = report.csv(args.csv)
    else:
        text = format_partition_text(report, getattr(args, "max_rows", 60))
    sys.stdout.write(text)
    return 0


def format_partition_text(r, max_rows: int = 60) -> str:
    """The readable report of a mesh under a partition other than 4T-LE."""
    p = r.partition
    out = [f"Mesh {r.path or ''}".rstrip() + f" under {p.label} ({p.key}: {p.pieces} pieces, "
           f"{'conforming' if p.conforming else 'not conforming'})"]
    out.append(f"  {plural(r.n_elements, 'element')} analysed; {plural(len(r.shapes), 'distinct shape')} "
               f"(similarity classes), each with its class graph")
    if r.skipped:
        shown = ", ".join(f"{_g(e)} ({why})" for e, why in r.skipped[:10])
        more = f", … {len(r.skipped) - 10} more" if len(r.skipped) > 10 else ""
        out.append(f"  skipped {plural(len(r.skipped), 'degenerate element')}: {shown}{more}")
    out += [f"  {n}" for n in r.notes]
    if r.finite:
        out.append(f"  every shape's class graph closed: the refined mesh will ever hold "
                   f"{plural(r.distinct_classes, 'distinct class', 'distinct classes')}")
    else:
        out.append(f"  capped: {r.cap_note}")
        out.append(f"  {plural(r.distinct_classes, 'distinct class', 'distinct classes')} found (more exist)")
    if r.K_distribution:
        items = list(r.K_distribution.items())
        shown = ", ".join(f"K = {k}: {plural(n, 'element')}" for k, n in items[:12])
        more = f", … {len(items) - 12} more values" if len(items) > 12 else ""
        out.append(f"  classes per element (shapes whose graph closed): {shown}{more}; K_max = {r.K_max:,}")
    out.append("")
    sa, where = r.smallest_angle, r.worst_element
    m = r.shown_level
    out.append("Worst smallest angle (elements numbered from 0 in the file's order of triangles)")
    out.append(f"  level 0          {sa['level_0']:9.4f}°  element {_g(where['level_0']['element'])}")
    out.append(f"  level {m:<10,} {sa['level_m']:9.4f}°  element {_g(where['level_m']['element'])}")
    out.append(f"  ever             {sa['ever']:9.4f}°  element {_g(where['ever']['element'])}"
               + ("" if r.finite else " (of the classes found)"))
    if sa["limit"] is not None:
        out.append(f"  limit            {sa['limit']:9.4f}°  element {_g(where['limit']['element'])} "
                   "(the classes that keep a share at every level)")
    else:
        out.append("  limit            not known (a shape was capped)")
    if m != r.level:
        out.append(f"  (level {r.level:,} needs classes past the cap: level {m:,} is the last exact one)")
    fb = r.fraction_below
    out.append(f"  fraction of triangles with smallest angle below {r.threshold_deg:g}°: level 0 "
               f"{float(fb['level_0']):.6g}, level {m:,} {float(fb['level_m']):.6g}")
    out.append("")
    cl = r.curve_level
    out.append(f"Per level 0 … {cl:,}: distinct classes present in the mesh and the smallest angle")
    idx = list(range(cl + 1))
    if max_rows > 0 and len(idx) > max_rows:
        idx = idx[:max_rows - 5] + idx[-5:]
    w = max(len(f"{x:,}") for x in r.classes_by_level)
    out.append(f"  {'m':>5}  {'classes':>{max(w, 7)}}  smallest")
    prev = None
    for k in idx:
        if prev is not None and k != prev + 1:
            out.append(f"  … {plural(k - prev - 1, 'more level')}")
        out.append(f"  {k:>5}  {r.classes_by_level[k]:>{max(w, 7)},}  {r.smallest_angle_by_level[k]:.6g}°")
        prev = k
    out.append("")
    h = r.histogram
    out.append(f"Smallest angles: triangles per bin at level 0 and level {m:,} (exact; "
               f"{_total(r.triangles_at_level)} at level {m:,})")
    e = h["edges_deg"]
    head = ["bin", "level 0", f"level {m}"]
    rows = [[f"{e[k]:g}–{e[k + 1]:g}°", str(h["level_0"][k]), str(h["level_m"][k])] for k in range(len(e) - 1)]
    wd = [max(len(x[i]) for x in rows + [head]) for i in range(3)]
    out.append("  " + "  ".join(s.rjust(wd[i]) for i, s in enumerate(head)))
    out += ["  " + "  ".join(s.rjust(wd[i]) for i, s in enumerate(row)) for row in rows]
    out.append("")
    return "\n".join(out)


def _total(n: int) -> str:
    s = str(n)
    return plural(n, "triangle") if len(s) <= 30 else f"about 10^{len(s) - 1} triangles"


def format_claims(claims: dict, r) -> str:
    """The claims of SPEC §4 over the elements, one line each."""
    from ..core.bounds import evaluate

    titles = {k: b.title for k, b in evaluate(r.orbits[0]).items()} if r.shapes else {}
    out = [f"Claims of the paper over the {plural(r.n_elements, 'element')} (SPEC §4; n/a: the element does not meet "
           "the claim's hypothesis)"]
    w = max([len(titles.get(k, k)) for k in claims] + [5])
    for key, d in claims.items():
        line = f"  {titles.get(key, key):<{w}}  holds {_g(d['holds']):>7}  fails {_g(d['fails']):>7}  " \
               f"n/a {_g(d['hypothesis_not_met']):>7}"
        if d["failing_elements"]:
            line += "  first failing: " + ", ".join(_g(e) for e in d["failing_elements"][:5])
        out.append(line)
    out.append("")
    return "\n".join(out)


def _g(n: int) -> str:
    return f"{n:,}".replace(",", " ")


def format_text(r, max_rows: int = 60) -> str:
    out = [f"Mesh {r.path or ''}".rstrip()]
    out.append(f"  {plural(r.n_elements, 'element')} analysed; {plural(len(r.shapes), 'distinct shape')} "
               f"(similarity classes); the refined mesh will ever hold {plural(r.distinct_shapes_ever, 'distinct shape')}")
    if r.skipped:
        shown = ", ".join(f"{_g(e)} ({why})" for e, why in r.skipped[:10])
        more = f", … {len(r.skipped) - 10} more" if len(r.skipped) > 10 else ""
        out.append(f"  skipped {plural(len(r.skipped), 'degenerate element')}: {shown}{more}")
    out += [f"  {n}" for n in r.notes]
    out.append("  K (dissimilar triangles per element): " + ", ".join(
        f"K = {k}: {plural(n, 'element')}" for k, n in r.K_distribution.items()) + f"; K_max = {r.K_max}")
    out.append("")
    sa, where = r.smallest_angle_deg, r.worst_where
    out.append(f"Worst smallest angle (elements numbered from 0 in the file's order of triangles)")
    out.append(f"  level 0          {sa['level_0']:9.4f}°  element {_g(where['level_0']['element'])}")
    out.append(f"  level {r.level:<10,} {sa['level_m']:9.4f}°  element {_g(where['level_m']['element'])}, "
               f"class t{where['level_m']['class']}")
    out.append(f"  limit            {sa['limit']:9.4f}°  element {_g(where['limit']['element'])}, "
               f"class t{where['limit']['class']}")
    fb = r.fraction_below
    out.append(f"  fraction of triangles with smallest angle below {r.threshold_deg:g}°: level 0 {float(fb['level_0']):.6g}, "
               f"level {r.level:,} {float(fb['level_m']):.6g}, limit {float(fb['limit']):.6g}")
    deg = r.degrading_elements
    if deg:
        shown = ", ".join(_g(e) for e in deg[:20]) + (f", … {len(deg) - 20} more" if len(deg) > 20 else "")
        out.append(f"  {plural(len(deg), 'element')} will have descendants with a smaller smallest angle: {shown}")
    else:
        out.append("  no element has a descendant with a smaller smallest angle")
    out.append("")
    h = r.histogram
    out.append(f"Smallest angles: triangles per bin at level 0 and level {r.level:,} (exact), fraction in the limit")
    e = h["edges_deg"]
    rows = [[f"{e[k]:g}–{e[k + 1]:g}°", str(h["level_0"][k]), str(h["level_m"][k]), f"{h['limit_fraction'][k]:.6f}"]
            for k in range(len(e) - 1)]
    w = [max(len(x[i]) for x in rows + [["bin", "level 0", f"level {r.level}", "limit"]]) for i in range(4)]
    out.append("  " + "  ".join(s.rjust(w[i]) for i, s in enumerate(["bin", "level 0", f"level {r.level}", "limit"])))
    out += ["  " + "  ".join(s.rjust(w[i]) for i, s in enumerate(row)) for row in rows]
    out.append("")
    return "\n".join(out)
