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

from .core.errors import FourtleError  # pure Python, no numpy (tests/cli/test_startup_imports.py)

# command name -> module in fourtle.commands
COMMANDS = {
    "analyze": "analyze",
    "audit": "audit",
    "shot": "shot",
    "mesh": "mesh",
    "export": "export",
    "figures": "figures",
    "refine": "refine",
    "certify": "certify",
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


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The ``fourtle`` parser: every command's options, or with ``command`` only that command's.

    ``fourtle --help`` needs only each command's ``HELP``, ``fourtle analyze …`` only analyze's
    options: the others' ``add_arguments`` (and what they import) are left out (start-up, issue 20).
    """
    from . import __version__

    from .commands.start import USAGE

    p = _Parser(prog="fourtle", usage=f"{USAGE}\n       fourtle COMMAND ...",
                description="4T-LE Explorer: the four-triangles longest-edge partition, computed exactly, "
                "and the longest-edge family beside it (--partition bisection, trisection, nsection:N, 7t-le on "
                "analyze, mesh, export, shot; a triangle exactly by --squared-edges A B C). With no command, opens the window: on FILE (a mesh or a saved session) or the triangle "
                "named, if given (`fourtle --preset T2`, `fourtle domain.msh --level 2`).")
    p.add_argument("--version", action="version", version=f"fourtle {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, module in COMMANDS.items():
        mod = importlib.import_module(f"fourtle.commands.{module}")
        sp = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        if command is None or command == name:
            mod.add_arguments(sp)
        sp.set_defaults(_run=mod.run)
    return p


def _have_screen() -> bool:
    """Whether the window can open here (see :func:`fourtle.gui.display.choose_platform`)."""
    from .gui.display import choose_platform

    return choose_platform().platform is not None


def main(argv: list[str] | None = None) -> int:
    # exact counts above level ~7 100 have more than 4 300 digits, Python's default limit for
    # int <-> str; the CLI prints them in full (the commands bound the levels themselves)
    if hasattr(sys, "set_int_max_str_digits"):
        sys.set_int_max_str_digits(0)
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv == ["--version"]:  # what argparse's version action prints, without building any parser
        from . import __version__

        print(f"fourtle {__version__}")
        return 0
    if not argv or argv[0] not in COMMANDS and argv[0] not in ("-h", "--help", "--version"):
        return _window(argv)  # no command: the window (its own parser; no command's is built)
    # only the command named is built in full: `fourtle --version`, `--help` and `analyze --help`
    # import no command's heavy modules (the commands import numpy, meshio, Qt in run)
    parser = build_parser(argv[0] if argv and argv[0] in COMMANDS else "")
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # a usage error (one line, already printed), --help or --version
        return e.code if isinstance(e.code, int) else 0 if e.code is None else 2
    try:
        if args.command is None:
            return _window([])
        code = int(args._run(args) or 0)
        sys.stdout.flush()  # a full disk behind `> out.json` is an error here, not at exit
        return code
    except FourtleError as e:
        return _fail(f"fourtle: error: {e}", 2)
    except KeyboardInterrupt:  # pragma: no cover
        return 130
    except BrokenPipeError:  # e.g. piped into head: the reader has what it wanted
        _discard_stdout()
        return 0
    except OSError as e:  # the output could not be written (stdout to a full disk, a closed pipe)
        _discard_stdout()
        where = f" ({e.filename})" if getattr(e, "filename", None) else ""
        return _fail(f"fourtle: error: could not write the output{where}: {e.strerror or e}.", 2)
    except Exception as e:  # a bug: still one line, unless asked for the traceback
        import os

        if os.environ.get("FOURTLE_DEBUG"):
            raise
        return _fail(f"fourtle: internal error (a bug; FOURTLE_DEBUG=1 shows the traceback): "
                     f"{type(e).__name__}: {e}", 1)


def _window(argv: list[str]) -> int:
    """``fourtle [FILE] [triangle options] [--level M]``: check what is named, then open the window
    on it (or, with no screen, analyse it headless)."""
    import os

    from .commands import start as start_args

    try:
        args = start_args.build_parser(_Parser).parse_args(argv)
    except SystemExit as e:  # a usage error (one line, already printed) or --help
        return e.code if isinstance(e.code, int) else 0 if e.code is None else 2
    try:
        start = start_args.resolve(args, COMMANDS)
        # probed before Qt connects: Qt aborts (134) on a display it cannot use; the probe waits
        # for the display server's handshake, the window's modules load meanwhile
        choice = _probe_screen_while_importing()
        if choice.platform is None:
            print(f"fourtle: {choice.reason}, so here is the headless analysis of {start.what} "
                  "instead; see `fourtle analyze --help`.", file=sys.stderr)
            return main(start_args.headless_argv(start, args))
        if choice.platform:
            os.environ["QT_QPA_PLATFORM"] = choice.platform
        from .gui.launch import run_app

        return run_app([], start)
    except FourtleError as e:
        return _fail(f"fourtle: error: {e}", 2)
    except KeyboardInterrupt:  # pragma: no cover
        return 130
    except Exception as e:  # a bug: still one line, unless asked for the traceback
        import os

        if os.environ.get("FOURTLE_DEBUG"):
            raise
        return _fail(f"fourtle: internal error (a bug; FOURTLE_DEBUG=1 shows the traceback): "
                     f"{type(e).__name__}: {e}", 1)


#: what the window imports before it makes any Qt object (nothing of it needs a display); numpy and
#: the core first: once shiboken6 is loaded, its import hook reads the source of every module imported
#: (made cheaper right after shiboken6 by fourtle.gui.app.quick_feature_checks, where a display server is
#: named: without one nothing is imported here, and the window's own imports keep PySide's check)
WINDOW_MODULES = ("numpy", "fourtle.core.analysis", "fourtle.core.family", "shiboken6",
                  "PySide6.QtWidgets", "pyqtgraph", "fourtle.gui.launch", "fourtle.gui.main_window")


def _probe_screen_while_importing():
    """:func:`fourtle.gui.display.choose_platform`, in a thread, while this one imports
    :data:`WINDOW_MODULES`: the server's handshake (a quarter of a second on a loaded host) and the
    imports overlap (issue 20 item 8).  Importing Qt's modules opens no display; an import that
    fails here fails again, with its own message, where the window imports it."""
    import os
    import threading

    from .gui.display import choose_platform

    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        # no display server to wait for: nothing to overlap, and the headless answer needs no Qt
        return choose_platform()
    box: list = []

    def probe() -> None:
        try:
            box.append(choose_platform())
        except BaseException as e:  # noqa: BLE001 - raised again in the caller's thread
            box.append(e)

    t = threading.Thread(target=probe, name="fourtle-screen-probe", daemon=True)
    t.start()
    for name in WINDOW_MODULES:
        try:
            importlib.import_module(name)
            if name == "shiboken6":
                from .gui.app import quick_feature_checks

                quick_feature_checks()
        except Exception:  # noqa: BLE001 - see above
            break
    t.join()
    if isinstance(box[0], BaseException):
        raise box[0]
    return box[0]


def _fail(message: str, code: int) -> int:
    """``message`` as exactly one line on stderr; returns ``code``."""
    line = " ".join(message.split())
    if len(line) > 2000:
        line = line[:1997] + "..."
    print(line, file=sys.stderr)
    return code


def _discard_stdout() -> None:
    """Point stdout at /dev/null so Python's flush at exit does not fail a second time."""
    import os

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # pragma: no cover - stdout is not a file
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
