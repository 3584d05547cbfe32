"""The largest work fourtle accepts, in one place: the CLI, the window and sessions check the same numbers.

Every size a user can type (a level, a sample count, a picture size) is checked against these
*before* any work starts, so a too-large request is one clear sentence, never a machine out of
memory or a traceback.  The numbers are fixed (not the momentarily free memory), so the same
command passes or fails the same way every time on a given machine.
"""

from __future__ import annotations

from .errors import InvalidInputError, LevelTooLargeError

#: highest level for exact class counts (``class_counts``, ``analyze``): counts at level m have
#: about 0.6·m digits, and the recurrence costs about K·m big-integer additions
MAX_COUNT_LEVEL = 10_000

#: highest level whose every row (levels 0 … m) an ``Analysis`` keeps and prints; above it the
#: table stops here and the requested level's counts are given on their own
MAX_TABLE_LEVEL = 1_000

#: highest level the window's level control offers (counts exact; the mesh is drawn coarser)
MAX_WINDOW_LEVEL = 40


def check_int(value, what: str, lo: int, hi: int, error=InvalidInputError) -> int:
    """``value`` as an int in ``lo … hi``, else ``error`` saying what is allowed.

    Refuses bools, non-integral floats, NaN and infinities without ever formatting a huge number
    in full (Python refuses ``str()`` of integers over 4 300 digits).
    """
    if isinstance(value, bool):
        raise InvalidInputError(f"{what} must be a whole number, got {value!r}.")
    if not isinstance(value, int):
        try:
            f = float(value)
        except (TypeError, ValueError, OverflowError):
            raise InvalidInputError(f"{what} must be a whole number, got {_short(value)}.") from None
        if f != f or f in (float("inf"), float("-inf")) or f != int(f):
            raise InvalidInputError(f"{what} must be a whole number, got {_short(value)}.")
        value = int(f)
    if not lo <= value <= hi:
        raise error(f"{what} must be between {lo:,} and {hi:,}, got {_short(value)}.")
    return value


def check_level(level, what: str = "The level", maximum: int = MAX_COUNT_LEVEL) -> int:
    """A refinement level in ``0 … maximum`` (``LevelTooLargeError`` above it)."""
    if isinstance(level, int) and not isinstance(level, bool) and level > maximum:
        raise LevelTooLargeError(f"{what} must be at most {maximum:,}, got {_short(level)}.")
    return check_int(level, what, 0, maximum, error=LevelTooLargeError)


def _short(value) -> str:
    """A number as text, abbreviated when it is huge (never hits the int-to-str limit)."""
    if isinstance(value, int) and not isinstance(value, bool):
        bits = abs(value).bit_length()
        if bits > 200:
            return f"{'-' if value < 0 else ''}a number of about {int(bits * 0.30103) + 1:,} digits"
        return f"{value:,}"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
