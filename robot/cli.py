"""The ``fuzzy-skills`` command line (also ``python -m robot``).

Each module of :mod:`robot.commands` contributes sub-commands through a function
``register(subparsers)`` that adds its parsers and sets ``func`` on them; ``func(args)``
returns the exit status.

:func:`main` is the one error boundary of the command line:

- a bad argument, and every expected failure (the library's own errors, bad or
  unreadable files, a missing optional extra, ...), ends the command with one line
  ``fuzzy-skills CMD: error: ...`` and status 2;
- Ctrl-C ends it with status 130, after the commands' context managers have closed their
  files (an MCAP log is closed and kept);
- a closed pipe (``fuzzy-skills similar a b | head -1``) ends it quietly, status 1;
- any other exception is a bug: one line says so and where to report it, status 1; ``-v``
  shows its traceback.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import pkgutil
import sys
import traceback
import zipfile
from collections.abc import Sequence
from typing import Any, NoReturn

__all__ = ["EXPECTED_ERRORS", "build_parser", "main"]

#: Exceptions that are failures of the input or the environment, not bugs: each ends the
#: command with a one-line message and status 2.  The library's own errors
#: (:mod:`rulebase.errors`) subclass ValueError and KeyError.
EXPECTED_ERRORS: tuple[type[BaseException], ...] = (
    ValueError,
    KeyError,
    TypeError,
    OSError,
    ArithmeticError,  # OverflowError, ZeroDivisionError, FloatingPointError
    RecursionError,
    EOFError,
    MemoryError,
    zipfile.BadZipFile,
    ImportError,
)

#: Optional extras: the top-level module a missing import names -> the install command.
EXTRAS = {"distributed": 'pip install -e ".[dask]"', "dask": 'pip install -e ".[dask]"'}

REPORT_TO = "the fuzzy-skills issue tracker"


def _version() -> str:
    from importlib import metadata

    try:
        return metadata.version("fuzzy-skills")
    except metadata.PackageNotFoundError:
        return "(version unknown: the package is not installed; pip install -e .)"


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line: ``PROG: error: --opt: ...``."""

    def error(self, message: str) -> NoReturn:
        if message.startswith("argument "):
            message = message[len("argument "):]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} -h)\n")


def build_parser() -> argparse.ArgumentParser:
    from . import commands

    parser = _Parser(
        prog="fuzzy-skills",
        description="Learn robot skills as readable fuzzy rules, reduce, refine and combine them.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0,
                        help="more logging; tracebacks of errors")
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        module.register(sub)
    return parser


def _library_error(exc: BaseException) -> bool:
    """Errors of the libraries the commands drive (gymnasium, mcap), if they are loaded."""
    gym_error = sys.modules.get("gymnasium.error")
    mcap_error = sys.modules.get("mcap.exceptions")
    kinds = tuple(
        k
        for k in (getattr(gym_error, "Error", None), getattr(mcap_error, "McapError", None))
        if isinstance(k, type)
    )
    return bool(kinds) and isinstance(exc, kinds)


def _message(exc: BaseException) -> str:
    if isinstance(exc, KeyError) and exc.args:
        msg = str(exc.args[0])
    else:
        msg = str(exc) or type(exc).__name__
    if isinstance(exc, ImportError):
        top = (exc.name or "").split(".")[0]
        hint = EXTRAS.get(top)
        if hint is not None and hint not in msg:
            msg = f"{msg}; the optional extra is installed with: {hint}"
    elif isinstance(exc, RecursionError):
        msg = f"the input is nested too deeply to read ({msg})"
    elif isinstance(exc, MemoryError):
        msg = f"not enough memory for the input ({msg})"
    elif isinstance(exc, (EOFError, zipfile.BadZipFile)):
        msg = f"a truncated or foreign file ({type(exc).__name__}: {msg})"
    return msg


def _quiet_stdout() -> None:
    """After a closed pipe: point stdout at devnull, so the exit's flush writes nowhere."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # stdout without a descriptor (captured)
        sys.stdout = open(os.devnull, "w")


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``fuzzy-skills`` with ``argv`` (default ``sys.argv[1:]``); return the exit status.

    Returns
    -------
    int
        0 success; 1 a run that did not succeed (``simulate``), a closed pipe or a bug;
        2 a bad argument or input, or a failure of the environment; 130 Ctrl-C.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    logging.basicConfig(level=logging.WARNING - 10 * min(args.verbose, 2),
                        format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    name = f"fuzzy-skills {args.command}"
    try:
        status = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, inside the boundary
        return status
    except KeyboardInterrupt:
        print(f"{name}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        _quiet_stdout()
        return 1
    except Exception as exc:
        if args.verbose:
            traceback.print_exc()
        if isinstance(exc, EXPECTED_ERRORS) or _library_error(exc):
            print(f"{name}: error: {_message(exc)}", file=sys.stderr)
            return 2
        print(
            f"{name}: internal error: {type(exc).__name__}: {_one_line(exc)}. This is a bug in "
            f"fuzzy-skills {_version()}; please report it to {REPORT_TO} with the command "
            "line" + ("." if args.verbose else "; run it again with -v for the traceback."),
            file=sys.stderr,
        )
        return 1


def _one_line(exc: Any) -> str:
    text = " ".join(str(exc).split())
    return text[:300] + (" ..." if len(text) > 300 else "")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
