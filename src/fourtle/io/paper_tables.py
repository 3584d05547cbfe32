"""The paper's Tables 2–5 for any triangle, as CSV and LaTeX, computed by fourtle.

Each table has the paper's columns (Table 2: the sequence of dissimilar triangles; Table 3: the
bounds on their number; Table 4: the bounds on the largest smallest angle; Table 5: the bound on
the second largest angle), filled from an :class:`~fourtle.core.analysis.Analysis`: every number
is one of ``fourtle analyze``'s.  For the paper's test triangles Table 2 also carries the printed
angles beside the computed ones, so a reader sees where the two agree; nothing is ever copied from
the paper into a computed column.

Numbers are printed as the paper prints them, with 3 decimals, and with more only where 3 would
mislead: distinct classes that would print alike (Table 2), and a "holds" that a reader could not
recover from the row's own printed numbers (Tables 4 and 5: a failing ``L ≤ α_MAX`` whose two sides
round to the same 3 decimals).  CSV and LaTeX print the same decimal strings.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Sequence

from ..core.sequence import angle_decimals, printed_deviation, printed_table2, sequence_rows
from .tables import csv_cell as _csv_cell

if TYPE_CHECKING:  # pragma: no cover
    from ..core.analysis import Analysis

TABLE_NAMES = ("table2", "table3", "table4", "table5")
#: the paper prints its angles and bounds with 3 decimals
PAPER_DECIMALS = 3
MAX_DECIMALS = 15
#: two sides of a claim closer than this (degrees) print alike: they are equal to float precision
SAME = 1e-9


@dataclass(frozen=True)
class Table:
    """One table: machine names for CSV, typeset names for LaTeX, rows of cells.

    A number with decimals is a :class:`~decimal.Decimal` already rounded to the decimals it is
    printed with, so the CSV and the LaTeX show the very same digits.
    """

    name: str
    caption: str
    columns: tuple[str, ...]
    latex_columns: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]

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
            lines.append(" & ".join(_tex_cell(x) for x in r) + r" \\")
        lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}", ""]
        return "\n".join(lines)


def rounded(x: float | None, decimals: int = PAPER_DECIMALS) -> Decimal | float | None:
    """``x`` correctly rounded to ``decimals`` (a non-finite float or None stays as it is)."""
    if x is None or not math.isfinite(x):
        return x
    return Decimal(f"{x:.{decimals}f}")


def verdict_decimals(claims: Sequence[tuple[float, float, bool]], minimum: int = PAPER_DECIMALS) -> int:
    """The fewest decimals (at least ``minimum``) at which every claim ``x ≤ y`` printed reads as
    its exact verdict and shows the two sides apart.

    For each ``(x, y, holds)``: ``rounded(x) ≤ rounded(y)`` iff ``holds``, and the two print
    differently unless they agree to :data:`SAME` (then they are one number as far as floating
    point can tell: the formulas' sines and arctangents carry errors near 1e-14°).  Rounding is
    monotone, so a claim that holds never reads false; a failing one, or a true one whose sides
    round alike, gets more decimals.
    """
    def reads(d: int) -> bool:
        for x, y, holds in claims:
            rx, ry = rounded(x, d), rounded(y, d)
            if (rx <= ry) != holds or (rx == ry and abs(x - y) > SAME):
                return False
        return True

    return next((d for d in range(minimum, MAX_DECIMALS + 1) if reads(d)), MAX_DECIMALS)


def _fraction_decimals(q: Fraction, minimum: int) -> int:
    """Decimals at which ``q`` printed keeps its floor, its ceiling and whether its fractional part
    is at most ½ (what Lemma 6 and Theorems 8–9 read off φ)."""
    fl = math.floor(q)
    for d in range(minimum, MAX_DECIMALS + 1):
        p = Fraction(rounded(float(q), d))
        if math.floor(p) == fl and math.ceil(p) == math.ceil(q) and (p - fl <= Fraction(1, 2)) == (q - fl <= Fraction(1, 2)):
            return d
    return MAX_DECIMALS


def _kind_decimals(rows, minimum: int) -> int:
    """Decimals (at least ``minimum``) at which each printed γ reads as the row's exact kind:
    above 90 for obtuse, 90 for right, below for acute, wherever the floats allow it."""
    want = {"obtuse": 1, "right": 0, "acute": -1}

    def ok(d: int) -> bool:
        for r in rows:
            g = rounded(r.angles_deg[0], d)
            if g is None or not isinstance(g, Decimal):
                continue
            side = (g > 90) - (g < 90)
            float_side = (r.angles_deg[0] > 90) - (r.angles_deg[0] < 90)
            if side != want[r.kind] and float_side == want[r.kind]:
                return False
        return True

    return next((d for d in range(minimum, MAX_DECIMALS + 1) if ok(d)), minimum)


def table2(a: "Analysis") -> Table:
    """Table 2: one row per class (n, γₙ, βₙ, αₙ, kind, φₙ, run), and the printed angles if any."""
    rows = sequence_rows(a.orbit)
    printed = printed_table2(a.triangle.name)
    dev = printed_deviation(rows, printed)
    d = _kind_decimals(rows, angle_decimals(rows, minimum=PAPER_DECIMALS))
    cols = ["n", "gamma_deg", "beta_deg", "alpha_deg", "kind", "phi", "run"]
    tex = ["$n$", r"$\gamma_n$", r"$\beta_n$", r"$\alpha_n$", "kind", r"$\varphi_n$", "run"]
    if printed is not None:
        cols += ["printed_gamma_deg", "printed_beta_deg", "printed_alpha_deg", "max_deviation_deg"]
        tex += [r"printed $\gamma_n$", r"printed $\beta_n$", r"printed $\alpha_n$", r"max $|\Delta|$"]
    out = []
    for r, dv in zip(rows, dev):
        row: list[Any] = [r.n, *(rounded(x, d) for x in r.angles_deg), r.kind,
                          rounded(float(r.phi), _fraction_decimals(r.phi, PAPER_DECIMALS)), r.run]
        if printed is not None:
            row += [*((rounded(x) for x in printed[r.n]) if dv is not None else (None, None, None)),
                    rounded(dv, d)]
        out.append(tuple(row))
    name = a.triangle.name or "the triangle"
    return Table("table2", f"Sequence of dissimilar triangles of {name} under 4T-LE (K = {a.K}; "
                 f"the orbit cycles from t{a.cycle_start}; angles in degrees)",
                 tuple(cols), tuple(tex), tuple(out))


def table3(a: "Analysis") -> Table:
    """Table 3: the bounds on the number of dissimilar triangles against the exact K."""
    g, b, al = a.triangle.angles_deg
    bd = a.bounds
    row = (rounded(g), rounded(b), rounded(al), bd["ri_bound"].value, bd["improved_bound"].value,
           bd["quasi_exact_bound"].value, bd["lower_bound"].value, bd["exact_procedure"].value, a.K)
    return Table("table3", f"Bounds on the number of dissimilar triangles of {a.triangle.name or 'the triangle'}",
                 ("gamma0_deg", "beta0_deg", "alpha0_deg", "ri_bound", "improved_bound", "quasi_exact_bound",
                  "lower_bound", "exact_procedure", "K"),
                 (r"$\gamma_0$", r"$\beta_0$", r"$\alpha_0$", "RI bound (1)", "improved (2)",
                  "quasi-exact (Thm 8)", "lower (3)", "Thm 9", "$K$"),
                 (row,))


def table4(a: "Analysis") -> Table:
    """Table 4: eq. (9)'s bounds on the largest smallest angle α_MAX against the exact one.

    ``lower_holds`` reads ``L ≤ α_MAX`` and ``upper_holds`` ``α_MAX ≤ U`` on the printed numbers."""
    lo, hi = a.bounds["alpha_max_lower"], a.bounds["alpha_max_upper"]
    d = verdict_decimals([(lo.value, lo.observed, lo.holds), (hi.observed, hi.value, hi.holds)])
    row = (rounded(a.triangle.angles_deg[2]), rounded(lo.value, d), rounded(lo.observed, d), rounded(hi.value, d),
           lo.holds, hi.holds, hi.hypothesis_met)
    return Table("table4", "Lower and upper bound of eq. (9) for the largest smallest angle "
                 f"of {a.triangle.name or 'the triangle'} (degrees)",
                 ("alpha0_deg", "L_bound_deg", "alpha_MAX_deg", "U_bound_deg", "lower_holds", "upper_holds",
                  "upper_hypothesis_met"),
                 (r"$\alpha_0$", r"$L_{\mathrm{Bound}}$", r"$\alpha_{\mathrm{MAX}}$", r"$U_{\mathrm{Bound}}$",
                  "lower holds", "upper holds", "hypothesis met"),
                 (row,))


def table5(a: "Analysis") -> Table:
    """Table 5: eq. (10)'s bound on the second largest angle "while the triangle is obtuse".

    β_MAX is the largest β of the obtuse ``t_0 … t_{N−1}`` (``N`` the first non-obtuse class, as
    ``fourtle analyze`` reports it), not of the obtuse classes of the final cycle; with ``N = 0``
    there is none, the cell is empty and the claim holds vacuously.  ``holds`` reads
    ``β_MAX ≤ U`` on the printed numbers."""
    up = a.bounds["beta_upper"]
    N = a.first_nonobtuse
    beta_max = up.observed if N > 0 else None
    d = verdict_decimals([(beta_max, up.value, up.holds)] if N > 0 else [])
    row = (rounded(a.triangle.angles_deg[1]), N, rounded(beta_max, d), rounded(up.value, d), up.holds)
    return Table("table5", "Upper bound of eq. (10) for the second largest angle of the obtuse classes "
                 f"t0 … t(N-1) of {a.triangle.name or 'the triangle'} (degrees)",
                 ("beta0_deg", "N", "beta_MAX_deg", "U_bound_deg", "holds"),
                 (r"$\beta_0$", "$N$", r"$\beta_{\mathrm{MAX}}$", r"$U_{\mathrm{Bound}}$", "holds"),
                 (row,))


TABLES = {"table2": table2, "table3": table3, "table4": table4, "table5": table5}


def paper_tables(a: "Analysis") -> list[Table]:
    """Tables 2–5 for this analysis, in order."""
    return [f(a) for f in TABLES.values()]


def _tex_cell(v: Any) -> str:
    if v is None:
        return "--"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):  # only non-finite floats are left unrounded
        return r"$\infty$" if v > 0 else "--"
    if isinstance(v, (int, Decimal)):
        return str(v)
    return _tex_escape(str(v))


def _numeric_column(rows, i: int) -> bool:
    vals = [r[i] for r in rows if r[i] is not None]
    return bool(vals) and all(isinstance(x, (int, float, Decimal)) and not isinstance(x, bool) for x in vals)


_TEX = {"&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#", "_": r"\_", "{": r"\{", "}": r"\}",
        "~": r"\textasciitilde{}", "^": r"\textasciicircum{}", "\\": r"\textbackslash{}"}


def _tex_escape(text: str) -> str:
    return "".join(_TEX.get(ch, ch) for ch in text)
