"""The paper's Tables 2–5 for any triangle, as CSV and LaTeX, computed by fourtle.

Each table has the paper's columns (Table 2: the sequence of dissimilar triangles; Table 3: the
bounds on their number; Table 4: the bounds on the largest smallest angle; Table 5: the bound on
the second largest angle), filled from an :class:`~fourtle.core.analysis.Analysis`.  For the
paper's test triangles Table 2 also carries the printed angles beside the computed ones, so a
reader sees where the two agree; nothing is ever copied from the paper into a computed column.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..core.sequence import angle_decimals, printed_deviation, printed_table2, sequence_rows
from .tables import csv_cell as _csv_cell

if TYPE_CHECKING:  # pragma: no cover
    from ..core.analysis import Analysis

TABLE_NAMES = ("table2", "table3", "table4", "table5")


@dataclass(frozen=True)
class Table:
    """One table: machine names for CSV, typeset names for LaTeX, rows of Python values."""

    name: str
    caption: str
    columns: tuple[str, ...]
    latex_columns: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]
    decimals: int = 3

    def csv(self) -> str:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(self.columns)
        for r in self.rows:
            w.writerow([_csv_cell(x) for x in r])
        return buf.getvalue()

    def latex(self) -> str:
        """A ``table`` environment with a booktabs ``tabular`` (needs ``\\usepackage{booktabs}``)."""
        align = "".join("r" if _numeric_column(self.rows, i) else "l" for i in range(len(self.columns)))
        lines = [r"\begin{table}[htbp]", r"\centering", rf"\caption{{{_tex_escape(self.caption)}}}",
                 rf"\begin{{tabular}}{{{align}}}", r"\toprule",
                 " & ".join(self.latex_columns) + r" \\", r"\midrule"]
        for r in self.rows:
            lines.append(" & ".join(_tex_cell(x, self.decimals) for x in r) + r" \\")
        lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
        return "\n".join(lines)


def table2(a: "Analysis") -> Table:
    """Table 2: one row per class (n, γₙ, βₙ, αₙ, kind, φₙ, run), and the printed angles if any."""
    rows = sequence_rows(a.orbit)
    printed = printed_table2(a.triangle.name)
    dev = printed_deviation(rows, printed)
    cols = ["n", "gamma_deg", "beta_deg", "alpha_deg", "kind", "phi", "run"]
    tex = ["$n$", r"$\gamma_n$", r"$\beta_n$", r"$\alpha_n$", "kind", r"$\varphi_n$", "run"]
    if printed is not None:
        cols += ["printed_gamma_deg", "printed_beta_deg", "printed_alpha_deg", "max_deviation_deg"]
        tex += [r"printed $\gamma_n$", r"printed $\beta_n$", r"printed $\alpha_n$", r"max $|\Delta|$"]
    out = []
    for r, d in zip(rows, dev):
        row: list[Any] = [r.n, *r.angles_deg, r.kind, float(r.phi), r.run]
        if printed is not None:
            row += [*(printed[r.n] if d is not None else (None, None, None)), d]
        out.append(tuple(row))
    name = a.triangle.name or "the triangle"
    return Table("table2", f"Sequence of dissimilar triangles of {name} under 4T-LE (K = {a.K}; "
                 f"the orbit cycles from t{a.cycle_start}; angles in degrees)",
                 tuple(cols), tuple(tex), tuple(out), max(3, angle_decimals(rows)))


def table3(a: "Analysis") -> Table:
    """Table 3: the bounds on the number of dissimilar triangles against the exact K."""
    g, b, al = a.triangle.angles_deg
    bd = a.bounds
    row = (g, b, al, bd["ri_bound"].value, bd["improved_bound"].value, bd["quasi_exact_bound"].value,
           bd["lower_bound"].value, bd["exact_procedure"].value, a.K)
    return Table("table3", f"Bounds on the number of dissimilar triangles of {a.triangle.name or 'the triangle'}",
                 ("gamma0_deg", "beta0_deg", "alpha0_deg", "ri_bound", "improved_bound", "quasi_exact_bound",
                  "lower_bound", "exact_procedure", "K"),
                 (r"$\gamma_0$", r"$\beta_0$", r"$\alpha_0$", "RI bound (1)", "improved (2)",
                  "quasi-exact (Thm 8)", "lower (3)", "Thm 9", "$K$"),
                 (row,))


def table4(a: "Analysis") -> Table:
    """Table 4: eq. (9)'s bounds on the largest smallest angle α_MAX against the exact one."""
    lo, hi = a.bounds["alpha_max_lower"], a.bounds["alpha_max_upper"]
    row = (a.triangle.angles_deg[2], lo.value, lo.observed, hi.value, lo.holds, hi.holds, hi.hypothesis_met)
    return Table("table4", "Lower and upper bound of eq. (9) for the largest smallest angle "
                 f"of {a.triangle.name or 'the triangle'} (degrees)",
                 ("alpha0_deg", "L_bound_deg", "alpha_MAX_deg", "U_bound_deg", "lower_holds", "upper_holds",
                  "upper_hypothesis_met"),
                 (r"$\alpha_0$", r"$L_{\mathrm{Bound}}$", r"$\alpha_{\mathrm{MAX}}$", r"$U_{\mathrm{Bound}}$",
                  "lower holds", "upper holds", "hypothesis met"),
                 (row,))


def table5(a: "Analysis") -> Table:
    """Table 5: eq. (10)'s bound on the second largest angle of the obtuse classes."""
    up = a.bounds["beta_upper"]
    obtuse = [c.angles_deg[1] for c in a.classes if c.obtuse]
    beta_max = max(obtuse) if obtuse else None
    row = (a.triangle.angles_deg[1], beta_max, up.value, up.holds)
    return Table("table5", "Upper bound of eq. (10) for the second largest angle of the obtuse classes "
                 f"of {a.triangle.name or 'the triangle'} (degrees)",
                 ("beta0_deg", "beta_MAX_deg", "U_bound_deg", "holds"),
                 (r"$\beta_0$", r"$\beta_{\mathrm{MAX}}$", r"$U_{\mathrm{Bound}}$", "holds"),
                 (row,))


TABLES = {"table2": table2, "table3": table3, "table4": table4, "table5": table5}


def paper_tables(a: "Analysis") -> list[Table]:
    """Tables 2–5 for this analysis, in order."""
    return [f(a) for f in TABLES.values()]


def _tex_cell(v: Any, decimals: int) -> str:
    if v is None:
        return "--"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not math.isfinite(v):
            return r"$\infty$" if v > 0 else "--"
        return f"{v:.{decimals}f}"
    if isinstance(v, int):
        return str(v)
    return _tex_escape(str(v))


def _numeric_column(rows, i: int) -> bool:
    vals = [r[i] for r in rows if r[i] is not None]
    return bool(vals) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in vals)


_TEX = {"&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{", "}": r"\}",
        "~": r"\textasciitilde{}", "^": r"\textasciicircum{}", "\\": r"\textbackslash{}"}


def _tex_escape(text: str) -> str:
    return "".join(_TEX.get(ch, ch) for ch in text)
