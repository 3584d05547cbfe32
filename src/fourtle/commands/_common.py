"""Options shared by commands: which triangle, which level, which partition, and the number types
every option uses.

Numbers are parsed by our own type functions so that a bad one is one clear line (argparse adds
``argument --x:`` in front), and ranges are checked with :mod:`fourtle.core.limits` before any
work starts.
"""

from __future__ import annotations

import argparse
import math
import re
from fractions import Fraction
from typing import TYPE_CHECKING

from ..core import limits
from ..core.errors import DegenerateTriangleError, InvalidInputError

if TYPE_CHECKING:
    from ..core.triangle import Triangle
# the presets and Triangle are imported where used: `fourtle --help` needs neither (issue 20 item 8)

_FRACTION = re.compile(r"[+-]?\d+/\d+")
_INTEGER = re.compile(r"[+-]?\d+")
# a typed number longer than this is not a coordinate anyone means (and int() of it is slow)
_MAX_NUMBER_CHARS = 400
# an exact squared edge may be long (a needle's have thousands of digits; limits.MAX_EDGE_BITS)
_MAX_EXACT_CHARS = 32_000
_DECIMAL = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d{1,4})?")


def number(text: str) -> float:
    """A typed number as a float: decimal (``0.05``), exponent (``-1e-3``) or fraction (``1/3``).

    A fraction is evaluated exactly and rounded once (``1/3`` is the double nearest to one
    third), as the window's entry dialog does.  ``inf`` and ``nan`` pass through as floats, so
    the triangle check says what is wrong with them.
    """
    t = text.strip().replace("−", "-").replace(" ", "")
    if not t:
        raise argparse.ArgumentTypeError("expected a number, got an empty text")
    if len(t) > _MAX_NUMBER_CHARS:
        raise argparse.ArgumentTypeError(f"expected a number, got a text of {len(t):,} characters")
    if "/" in t:
        if not _FRACTION.fullmatch(t):
            raise argparse.ArgumentTypeError(f"expected a number or a fraction like 1/3, got {t!r}")
        num, den = t.split("/")
        if int(den) == 0:
            raise argparse.ArgumentTypeError(f"the fraction {t} divides by zero")
        try:
            return float(Fraction(int(num), int(den)))
        except OverflowError:
            raise argparse.ArgumentTypeError(f"the fraction {t} is too large for a float") from None
    try:
        return float(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def whole(text: str) -> int:
    """A typed whole number (a level, a count, a seed); its range is checked by the command."""
    t = text.strip().replace("−", "-").replace("_", "")
    if not _INTEGER.fullmatch(t):
        shown = text if len(text) <= 40 else text[:37] + "..."
        raise argparse.ArgumentTypeError(f"expected a whole number, got {shown!r}")
    digits = len(t.lstrip("+-"))
    if digits > _MAX_NUMBER_CHARS:
        raise argparse.ArgumentTypeError(f"expected a whole number of reasonable size, got one of {digits:,} digits")
    return int(t)


def exact_number(text: str) -> Fraction:
    """A typed number kept exact: a whole number (``3``), a fraction (``3/2``) or a decimal
    (``1.5`` is exactly 3/2; ``2e3`` is 2000).  For ``--squared-edges``."""
    t = text.strip().replace("−", "-").replace(" ", "").replace("_", "")
    if not t:
        raise argparse.ArgumentTypeError("expected a number, got an empty text")
    if len(t) > _MAX_EXACT_CHARS:
        raise argparse.ArgumentTypeError(f"expected a number, got a text of {len(t):,} characters")
    shown = t if len(t) <= 40 else t[:37] + "..."
    if "/" in t:
        if not _FRACTION.fullmatch(t):
            raise argparse.ArgumentTypeError(f"expected a whole number or a fraction like 3/2, got {shown!r}")
        num, den = t.split("/")
        if int(den) == 0:
            raise argparse.ArgumentTypeError(f"the fraction {shown} divides by zero")
        return Fraction(int(num), int(den))
    if _INTEGER.fullmatch(t):
        return Fraction(int(t))
    if _DECIMAL.fullmatch(t):
        return Fraction(t)
    raise argparse.ArgumentTypeError(f"expected a whole number or a fraction like 3/2, got {shown!r}")


def squared_edges_triangle(values) -> Triangle:
    """The triangle whose squared edges are proportional to the three exact numbers ``values``
    (Fractions allowed: scaled to integers exactly by the lcm of the denominators)."""
    vals = [Fraction(v) for v in values]
    if len(vals) != 3:
        raise InvalidInputError(f"A triangle has three squared edges; {len(vals)} were given.")
    for v in vals:
        if v <= 0:
            raise InvalidInputError(f"--squared-edges needs three positive numbers; {_short_fraction(v)} is not.")
    den = math.lcm(*(v.denominator for v in vals))
    ints = [int(v * den) for v in vals]
    g = math.gcd(*ints)
    ints = [x // g for x in ints]
    from ..core import exact
    from ..core.triangle import Triangle

    a, b, c = exact.sort_desc(*ints)
    if exact.area16(a, b, c) <= 0:
        raise DegenerateTriangleError(
            f"--squared-edges {' '.join(_short_fraction(v) for v in vals)} is a degenerate triangle: the edges "
            f"(their square roots) fail the triangle inequality, √a < √b + √c, so it has no area and no angles.")
    return Triangle.from_squared_edges(*ints)


def _short_fraction(v: Fraction) -> str:
    s = str(v)
    return s if len(s) <= 40 else s[:37] + "..."


def add_partition_argument(p: argparse.ArgumentParser, help_extra: str = "") -> None:
    """``--partition NAME`` (parsed by :func:`fourtle.core.partition.get`; a bad name is its
    sentence, one line, exit 2).  Not given: ``args.partition`` is None (4T-LE, or the session's)."""
    from ..core.partition import PARTITION_HELP

    p.add_argument("--partition", type=partition_type, default=None, metavar="P",
                   help=f"the longest-edge partition: {PARTITION_HELP} (default 4t-le){help_extra}")


def partition_type(text: str):
    """argparse type of ``--partition``: the :class:`~fourtle.core.partition.Partition`."""
    from ..core.partition import get

    try:
        return get(text)
    except InvalidInputError as e:
        raise argparse.ArgumentTypeError(str(e).rstrip(".")) from None


def partition_from_args(args: argparse.Namespace):
    """The partition asked for: ``--partition``, else the session's (with ``--session``, if it
    records one), else 4T-LE."""
    from ..core.partition import FOUR_T_LE, get

    p = getattr(args, "partition", None)
    if p is not None:
        return get(p)
    if getattr(args, "session", None):
        sp = getattr(_session(args), "partition", None)
        if sp is not None:
            return get(sp)
    return FOUR_T_LE


def partition_given(args: argparse.Namespace) -> bool:
    """Whether ``--partition`` was given (a 4T-LE command then adds the family's keys)."""
    return getattr(args, "partition", None) is not None


#: the dests of the triangle options of :func:`add_triangle_arguments` (not --session, --mesh)
TRIANGLE_OPTIONS = ("angles", "vertices", "squared_edges", "preset")


def triangle_given(args: argparse.Namespace) -> bool:
    """Whether one of --angles, --vertices, --squared-edges or --preset was given."""
    return any(getattr(args, k, None) for k in TRIANGLE_OPTIONS)


def triangle_argv(args: argparse.Namespace) -> list[str]:
    """The command-line words that name the triangle given (to hand to another command), or []."""
    if getattr(args, "preset", None):
        return ["--preset", args.preset]
    if getattr(args, "angles", None):
        return ["--angles", *map(repr, args.angles)]
    if getattr(args, "vertices", None):
        return ["--vertices", *map(repr, args.vertices)]
    if getattr(args, "squared_edges", None):
        return ["--squared-edges", *map(str, args.squared_edges)]
    return []


def add_triangle_arguments(p: argparse.ArgumentParser, *, session: bool = False, required: bool = True,
                           mesh: bool = False) -> argparse._MutuallyExclusiveGroup:
    """The one-of group of the ways to give a triangle (returned, so a command can add its own way)."""
    from ..core.presets import presets

    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument("--angles", nargs=3, type=number, metavar=("G", "B", "A"),
                   help="three angles in degrees, any order (rescaled to sum 180); fractions like 1/3 allowed")
    g.add_argument("--vertices", nargs=6, type=number, metavar=("X1", "Y1", "X2", "Y2", "X3", "Y3"),
                   help="three vertices; fractions like 1/3 allowed")
    g.add_argument("--squared-edges", nargs=3, type=exact_number, metavar=("A", "B", "C"),
                   help="the three squared edge lengths, any order, exact: whole numbers or fractions like 3/2 "
                        "(the 1 : √2 : √3 triangle is --squared-edges 3 2 1)")
    g.add_argument("--preset", metavar="NAME", help=f"a named triangle: {', '.join(presets())}")
    if session:
        g.add_argument("--session", metavar="FILE", help="a saved session file")
    if mesh:
        g.add_argument("--mesh", metavar="FILE", help="a triangulation (.msh, .vtu, .vtk, .obj, .off, .ply, .stl …): "
                       "the report of every element and of the whole mesh at --level")
    return g


def add_level_argument(p: argparse.ArgumentParser, default: int = 6, maximum: int = limits.MAX_COUNT_LEVEL) -> None:
    p.add_argument("--level", type=whole, default=None, metavar="M",
                   help=f"refinement level, 0 to {maximum:,} (default {default}, or the session's)")
    p.set_defaults(_level_default=default, _level_maximum=maximum)


def _session(args: argparse.Namespace):
    """The session named by ``--session``, read once per command."""
    s = getattr(args, "_session_loaded", None)
    if s is None:
        from ..io.session import load_session

        s = load_session(args.session)
        args._session_loaded = s
    return s


def triangle_from_args(args: argparse.Namespace) -> Triangle:
    from ..core.presets import preset
    from ..core.triangle import Triangle

    if getattr(args, "angles", None):
        return Triangle.from_angles(*args.angles)
    if getattr(args, "vertices", None):
        v = args.vertices
        return Triangle.from_vertices([(v[0], v[1]), (v[2], v[3]), (v[4], v[5])])
    if getattr(args, "squared_edges", None):
        return squared_edges_triangle(args.squared_edges)
    if getattr(args, "preset", None):
        return preset(args.preset)
    if getattr(args, "session", None):
        return _session(args).triangle
    raise InvalidInputError("Give a triangle with --angles, --vertices, --squared-edges or --preset.")


def level_from_args(args: argparse.Namespace) -> int:
    """``--level`` if given, else the session's level (with ``--session``), else the default;
    checked against the command's largest level before any work starts."""
    maximum = args._level_maximum
    if args.level is not None:
        return limits.check_level(args.level, "--level", maximum)
    if getattr(args, "session", None):
        return limits.check_level(_session(args).level, f"The session's level (from {args.session})", maximum)
    return limits.check_level(args._level_default, "--level", maximum)


def check_count(value: int, option: str, lo: int = 1, hi: int = 10**9) -> int:
    """A count option (``--samples``, ``--max-rows``…) in ``lo … hi``, else one clear sentence."""
    return limits.check_int(value, option, lo, hi)


def plural(n: int, word: str, many: str | None = None) -> str:
    """``1 class``, ``2 classes``: the count with the noun in the right number."""
    return f"{n:,} {word if n == 1 else (many or word + 's')}"
