"""Options shared by commands: which triangle, which level, and the number types every option uses.

Numbers are parsed by our own type functions so that a bad one is one clear line (argparse adds
``argument --x:`` in front), and ranges are checked with :mod:`fourtle.core.limits` before any
work starts.
"""

from __future__ import annotations

import argparse
import re
from fractions import Fraction

from ..core import limits
from ..core.errors import InvalidInputError
from ..core.presets import preset, presets
from ..core.triangle import Triangle

_FRACTION = re.compile(r"[+-]?\d+/\d+")
_INTEGER = re.compile(r"[+-]?\d+")
# a typed number longer than this is not a coordinate anyone means (and int() of it is slow)
_MAX_NUMBER_CHARS = 400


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


def add_triangle_arguments(p: argparse.ArgumentParser, *, session: bool = False, required: bool = True,
                           mesh: bool = False) -> argparse._MutuallyExclusiveGroup:
    """The one-of group of the ways to give a triangle (returned, so a command can add its own way)."""
    g = p.add_mutually_exclusive_group(required=required)
    g.add_argument("--angles", nargs=3, type=number, metavar=("G", "B", "A"),
                   help="three angles in degrees, any order (rescaled to sum 180); fractions like 1/3 allowed")
    g.add_argument("--vertices", nargs=6, type=number, metavar=("X1", "Y1", "X2", "Y2", "X3", "Y3"),
                   help="three vertices; fractions like 1/3 allowed")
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
    if getattr(args, "angles", None):
        return Triangle.from_angles(*args.angles)
    if getattr(args, "vertices", None):
        v = args.vertices
        return Triangle.from_vertices([(v[0], v[1]), (v[2], v[3]), (v[4], v[5])])
    if getattr(args, "preset", None):
        return preset(args.preset)
    if getattr(args, "session", None):
        return _session(args).triangle
    raise InvalidInputError("Give a triangle with --angles, --vertices or --preset.")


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
