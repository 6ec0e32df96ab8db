"""Argument types and output checks shared by the sub-commands.

The type functions are given to ``argparse`` (``type=seed``); a bad value ends the command
with argparse's one-line usage error, which names the option: ``argument --seed: expected
an integer >= 0, but got '-1'``.  :func:`check_outputs` checks every output path of a
command before any work is done.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import re
import zipfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

__all__ = [
    "angle_list",
    "check_outputs",
    "count",
    "degrees",
    "finite_float",
    "load_skill",
    "positive_float",
    "positive_int",
    "reading",
    "save_checked",
    "seed",
    "workers",
]


def _int(text: str, what: str) -> int:
    t = text.strip()
    if not re.fullmatch(r"[+-]?[0-9]+", t):
        raise argparse.ArgumentTypeError(f"expected {what}, but got {text!r}")
    return int(t)


def seed(text: str) -> int:
    """A seed: an integer in [0, 2**64) written in ASCII digits."""
    what = "an integer in [0, 2**64)"
    value = _int(text, what) if len(text.strip()) <= 30 else -1
    if not 0 <= value < 2**64:
        raise argparse.ArgumentTypeError(f"expected {what}, but got {text!r}")
    return value


def workers(text: str) -> int:
    """A worker count: an integer in [0, 1024] (0: in this process)."""
    what = "an integer in [0, 1024]"
    value = _int(text, what) if len(text.strip()) <= 10 else -1
    if not 0 <= value <= 1024:
        raise argparse.ArgumentTypeError(f"expected {what}, but got {text!r}")
    return value


def count(text: str) -> int:
    """An integer >= 0 (a number of epochs)."""
    value = _int(text, "an integer >= 0") if len(text.strip()) <= 30 else -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, but got {text!r}")
    return value


def positive_int(text: str) -> int:
    """An integer >= 1."""
    value = _int(text, "an integer >= 1") if len(text.strip()) <= 30 else 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, but got {text!r}")
    return value


def _float(text: str, what: str) -> float:
    try:
        if not text.strip().isascii():
            raise ValueError(text)
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, but got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected {what}, but got {text!r}")
    return value


def degrees(text: str) -> float:
    """An angle: a finite number of degrees."""
    return _float(text, "a finite number of degrees")


def finite_float(text: str) -> float:
    """A finite number (metres, an offset)."""
    return _float(text, "a finite number")


def positive_float(text: str) -> float:
    """A finite number > 0 (seconds, a scale)."""
    value = _float(text, "a finite number > 0")
    if value <= 0:
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, but got {text!r}")
    return value


def angle_list(text: str) -> tuple[float, ...]:
    """Comma-separated angles: one or more finite numbers of degrees."""
    parts = [p for p in text.split(",") if p.strip()]
    if not parts:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated finite numbers of degrees, but got {text!r}"
        )
    out = []
    for p in parts:
        try:
            out.append(degrees(p))
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(
                f"expected comma-separated finite numbers of degrees, but got {p.strip()!r} "
                f"in {text!r}"
            ) from None
    return tuple(out)


def check_outputs(*outputs: tuple[str | None, Iterable[str], str]) -> list[Path | None]:
    """Check each ``(path, suffixes, option)`` with :func:`rulebase.files.check_output`.

    ``None`` paths (an option not given) are skipped and returned as ``None``.  Two options
    naming the same file are refused too.

    Raises
    ------
    ValueError, FileNotFoundError, PermissionError
        As :func:`rulebase.files.check_output`, or two outputs that are the same file.
    """
    from rulebase.files import check_output

    checked: list[Path | None] = []
    seen: dict[str, str] = {}
    for path, suffixes, option in outputs:
        if path is None:
            checked.append(None)
            continue
        p = check_output(path, suffixes, option)
        key = os.path.normcase(os.path.realpath(p))
        if key in seen:
            raise ValueError(
                f"{option}: expected a file other than {seen[key]}'s, but got {str(p)!r} for both"
            )
        seen[key] = option
        checked.append(p)
    return checked


def save_checked(skill: Any, path: Path) -> Path:
    """Write ``skill`` to ``path`` (checked by :func:`check_outputs`) whole or not at all.

    The skill goes to a temporary file beside ``path`` with the same suffix (so
    :func:`rulebase.io.save_skill` picks the same format), renamed to ``path`` when written.
    """
    from rulebase.files import atomic_path
    from rulebase.io import save_skill

    with atomic_path(path) as tmp:
        save_skill(skill, tmp)
    return path


@contextlib.contextmanager
def reading(path: str | os.PathLike[str]) -> Iterator[None]:
    """Errors of a reader that do not say which file failed become a FormatError that does.

    A number too large for a float, input nested too deeply, a truncated or foreign archive
    (``OverflowError``, ``RecursionError``, ``EOFError``, ``zipfile.BadZipFile``).
    """
    from rulebase.errors import FormatError

    try:
        yield
    except (OverflowError, RecursionError, EOFError, zipfile.BadZipFile) as exc:
        why = {
            OverflowError: "a number too large",
            RecursionError: "data nested too deeply",
            EOFError: "a truncated or empty file",
            zipfile.BadZipFile: "a truncated or foreign archive",
        }
        kind = next(v for k, v in why.items() if isinstance(exc, k))
        raise FormatError(
            f"{os.fspath(path)}: expected a readable file, but got {kind} "
            f"({type(exc).__name__}: {exc})"
        ) from None


def load_skill(path: str | os.PathLike[str]) -> Any:
    """:func:`rulebase.io.load_skill`, with every failure naming the file."""
    from rulebase.io import load_skill as load

    with reading(path):
        return load(path)
