"""Command line: ``fourtle`` opens the window; ``fourtle <command> …`` runs headless.

Each command lives in :mod:`fourtle.commands` as a module with ``add_arguments(parser)`` and
``run(args) -> int``.  Errors fourtle raises on purpose become one line on stderr and exit
status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import re
import sys

from .core.errors import FourtleError

# command name -> module in fourtle.commands
COMMANDS = {
    "analyze": "analyze",
    "audit": "audit",
    "shot": "shot",
    "mesh": "mesh",
    "export": "export",
}


# What argparse takes for a number rather than an option after an option that wants values:
# its own pattern (``-1``, ``-.5``) misses exponents, infinities and fractions, so
# ``--vertices 0 0 1 0 0.5 -1e-3`` was refused as "expected 6 arguments".
NEGATIVE_NUMBER = re.compile(
    r"^-(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|\d+/\d+|inf(?:inity)?|nan)$", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message: str):  # one line, status 2, as argparse does, but never a usage dump
        self.exit(2, f"fourtle: error: {' '.join(message.split())}\n")


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    p = _Parser(prog="fourtle", description="4T-LE Explorer: the four-triangles longest-edge partition, "
                "computed exactly. With no command, opens the window.")
    p.add_argument("--version", action="version", version=f"fourtle {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, module in COMMANDS.items():
        mod = importlib.import_module(f"fourtle.commands.{module}")
        sp = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(sp)
        sp.set_defaults(_run=mod.run)
    return p


def _have_screen() -> bool:
    import os

    if os.environ.get("QT_QPA_PLATFORM") or sys.platform in ("win32", "darwin"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def main(argv: list[str] | None = None) -> int:
    # exact counts above level ~7 100 have more than 4 300 digits, Python's default limit for
    # int <-> str; the CLI prints them in full (the commands bound the levels themselves)
    if hasattr(sys, "set_int_max_str_digits"):
        sys.set_int_max_str_digits(0)
    parser = build_parser()
    args = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        if args.command is None:
            if not _have_screen():
                print("fourtle: no screen found (DISPLAY/WAYLAND_DISPLAY not set), so here is the "
                      "headless analysis of the paper's T1 instead; see `fourtle analyze --help`.",
                      file=sys.stderr)
                return main(["analyze", "--preset", "T1"])
            from .gui.app import run_app

            return run_app([])
        return int(args._run(args) or 0)
    except FourtleError as e:
        print(f"fourtle: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # pragma: no cover
        return 130
    except BrokenPipeError:  # pragma: no cover - e.g. piped into head
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
