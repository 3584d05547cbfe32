"""``fourtle audit``: every published claim tested on many random triangles."""

from __future__ import annotations

import argparse
import json
import sys

from ._common import check_count, plural, whole

# what core.audit.run_audit accepts
MAX_SEED = 2**63 - 1
MAX_CLASSES = 10**7

HELP = "test every published claim (SPEC §4) on random triangles and report counterexamples"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ..core.audit import DEFAULT_MAX_CLASSES, MAX_SAMPLES

    p.add_argument("--samples", type=whole, default=10_000, metavar="N",
                   help=f"number of random triangles, 1 to {MAX_SAMPLES:,} (default 10000)")
    p.add_argument("--seed", type=whole, default=0, metavar="S", help="random seed, 0 to 2**63-1 (default 0)")
    p.add_argument("--max-classes", type=whole, default=None, metavar="K",
                   help=f"orbits longer than this are not tested, 1 to {MAX_CLASSES:,} "
                        f"(default {DEFAULT_MAX_CLASSES})")
    p.add_argument("--json", action="store_true", help="print the report as JSON")


def run(args: argparse.Namespace) -> int:
    from ..core import audit

    samples = check_count(args.samples, "--samples", 1, audit.MAX_SAMPLES)
    seed = check_count(args.seed, "--seed", 0, MAX_SEED)
    mc = audit.DEFAULT_MAX_CLASSES if args.max_classes is None else args.max_classes
    mc = check_count(mc, "--max-classes", 1, MAX_CLASSES)
    report = audit.run_audit(samples, seed, max_classes=mc, progress=_progress(samples))
    # the whole answer first, then one write: an error never leaves half a report on stdout
    if args.json:
        text = json.dumps(report.to_json(), indent=1, ensure_ascii=False) + "\n"
    else:
        text = format_text(report)
    sys.stdout.write(text)
    return 0


def _progress(samples: int):
    """On a terminal, how far a long audit got, on one line of stderr rewritten in place (and
    erased at the end); in a pipe or a file nothing, so stderr stays clean for scripts."""
    if samples < 200_000 or not sys.stderr.isatty():
        return None

    def show(fraction: float) -> None:
        end = "\r\033[K" if fraction >= 1.0 else ""
        sys.stderr.write(f"\raudit: {fraction:4.0%} of {samples:,} triangles{end}" if not end else end)
        sys.stderr.flush()
    return show


def _table(header: list[str], rows: list[list[str]], left: set[int]) -> list[str]:
    w = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]

    def fmt(cells):
        return "  ".join(c.ljust(w[i]) if i in left else c.rjust(w[i]) for i, c in enumerate(cells)).rstrip()

    return [fmt(header), "  ".join("-" * x for x in w)] + [fmt(r) for r in rows]


def _angles(ce) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in ce.angles_deg) + ")"


def format_text(report) -> str:
    from ..core.audit import KIND_TEXT

    out = [f"Audit of the published claims: {plural(report.samples, 'triangle')}, seed {report.seed}, "
           f"{report.seconds:.1f} s"]
    for kind, n in report.kinds.items():
        out.append(f"  {n:>9,}  {KIND_TEXT[kind]}")
    if report.capped:
        out.append(f"  {plural(report.capped, 'triangle')} with more than {plural(report.max_classes, 'class', 'classes')} "
                   f"{'was' if report.capped == 1 else 'were'} not tested")
    out.append("")
    rows = []
    for key, c in report.claims.items():
        ce = c.counterexample
        rows.append([key, c.ref, f"{c.tested:,}", f"{c.hypothesis_met:,}", f"{c.violations:,}",
                     f"{c.violations_any - c.violations:,}",
                     "—" if ce is None else f"{ce.severity:.4g} {c.unit.split(' ')[0]}",
                     "—" if ce is None else _angles(ce)])
    out += ["  " + x for x in _table(
        ["claim", "ref", "tested", "hyp. met", "violations", "+ outside hyp.", "worst by", "worst counterexample γ, β, α (deg)"],
        rows, left={0, 1, 7})]
    out.append("")
    out.append("  violations: the claim fails with its hypothesis met; + outside hyp.: it also fails where the")
    out.append("  hypothesis does not hold. 'worst by' is how far the worst one is off (classes or degrees).")
    out.append("")
    out.append("Counterexamples (re-checked with exact integers by fourtle.core.orbit and bounds)")
    for key, c in report.claims.items():
        ce = c.counterexample
        if ce is None:
            continue
        v = ", ".join(f"({x:.17g}, {y:.17g})" for x, y in ce.vertices)
        out.append(f"  {key}: K = {ce.K}, paper {_fmt(ce.value)}, exact {_fmt(ce.observed)}; "
                   f"{'confirmed' if ce.confirmed else 'NOT CONFIRMED'} by the exact core "
                   f"({c.confirmed}/{c.checked} of the worst confirmed); {ce.kind}")
        out.append(f"      vertices {v}" + ("" if ce.vertices_exact else "  (rounded; exact squared edges "
                                                                     f"{list(ce.squared_edges)})"))
        kinds = ", ".join(f"{k} {n:,}" for k, n in c.by_kind.items() if n)
        out.append(f"      violations by sample kind: {kinds}")
        if "violations_robust_to_rounding" in c.extra:
            out.append(f"      decided in floating point; {c.extra['violations_robust_to_rounding']:,} of "
                       f"{c.violations:,} violations are far (> 1e-6) from the rounding threshold")
        if "violations_with_upper_line_hypothesis" in c.extra:
            out.append(f"      with the hypothesis of the upper line of eq. (9) also met: "
                       f"{c.extra['violations_with_upper_line_hypothesis']:,} violations")
        if c.extra.get("fails_for_paper_triangles"):
            out.append(f"      also fails for the paper's {', '.join(c.extra['fails_for_paper_triangles'])}")
    dis = {k: c.crosscheck_disagreements for k, c in report.claims.items() if c.crosscheck_disagreements}
    out.append("")
    out.append(f"Cross-check: {report.crosscheck:,} random samples re-evaluated by the scalar exact core: "
               + ("every claim agrees." if not dis else f"DISAGREEMENTS {dis}"))
    out.append("")
    return "\n".join(out)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)
