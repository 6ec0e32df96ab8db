"""Saving and loading skills, by file suffix.

=========  ============  =====================================================================
suffix     load / save   format module
=========  ============  =====================================================================
``.rules`` both          :mod:`rulebase.formats.rules`, the text a person reads; exact round
                         trip
``.json``  both          :mod:`rulebase.formats.json`, validated on load; exact round trip
``.fll``   both          :mod:`rulebase.formats.fll`, fuzzylite's FuzzyLite Language; loading
                         gives a skill with the same outputs (names, units and labels of the
                         ``.rules`` text are not carried)
``.fcl``   save          :mod:`rulebase.formats.fcl`, IEC 61131-7 Fuzzy Control Language
``.tex``   save          :mod:`rulebase.formats.tex`, LaTeX of each response
=========  ============  =====================================================================

The shipped example rule files are found by :func:`example_path` and :func:`example_names`.
"""

from __future__ import annotations

from collections.abc import Callable
from importlib import resources
from pathlib import Path

from .errors import FormatError, RuleSyntaxError
from .files import check_output, write_text
from .formats import fcl, fll, json, rules, tex
from .formats.json import variable_from_json, variable_to_json  # noqa: F401 (rulebase.graph)
from .skill import Skill

__all__ = [
    "SUFFIXES",
    "example_names",
    "example_path",
    "load_skill",
    "save_skill",
]


# ---------------------------------------------------------------------- files
SUFFIXES: dict[str, tuple[Callable[[Skill], str], Callable[[str], Skill]]] = {
    ".rules": (rules.dumps, rules.loads),
    ".json": (json.dumps, json.loads),
    ".fll": (fll.dumps, fll.loads),
    ".fcl": (fcl.dumps, fcl.loads),
    ".tex": (tex.dumps, tex.loads),
}
"""File suffix -> ``(dumps, loads)`` of its format module in :mod:`rulebase.formats`."""


def _format(path: Path, what: str) -> tuple[Callable[[Skill], str], Callable[[str], Skill]]:
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(
            f"{what}: expected a file name ending in one of {', '.join(SUFFIXES)}, "
            f"but got {str(path)!r}"
        )
    return SUFFIXES[suffix]


def save_skill(skill: Skill, path: str | Path) -> Path:
    """Write ``skill`` to ``path`` in the format its suffix names; returns the path.

    The path is checked first (:func:`rulebase.files.check_output`: a known suffix, an
    existing writable folder), then the text is rendered and written whole or not at all
    (:func:`rulebase.files.write_text`): a failing save leaves an existing file as it was.

    Raises
    ------
    ValueError
        For an unknown suffix, or a path that is a folder.
    FileNotFoundError, PermissionError
        The folder does not exist or is not writable.
    """
    path = Path(path)
    save, _ = _format(path, "save_skill")
    if not isinstance(skill, Skill):
        raise TypeError(f"save_skill: expected a Skill, but got {type(skill).__name__}")
    check_output(path, SUFFIXES, "save_skill")
    write_text(path, save(skill))
    return path


def load_skill(path: str | Path) -> Skill:
    """Read a skill from a ``.rules``, ``.json`` or ``.fll`` file (UTF-8, with or without a BOM).

    Raises
    ------
    ValueError
        For an unknown suffix or an export-only format (``.fcl``, ``.tex``).
    RuleSyntaxError
        Malformed ``.rules`` text (a ``ValueError``), with the path, line and column.
    FormatError
        Text that is not UTF-8, or a truncated, foreign, other-version, too deeply nested
        or invalid ``.json`` / ``.fll`` file; the message starts with the path.
    OSError
        The file cannot be read.
    """
    path = Path(path)
    _, load = _format(path, "load_skill")
    try:
        text = path.read_text(encoding="utf-8-sig")  # a leading byte order mark is dropped
    except UnicodeDecodeError as exc:
        raise FormatError(
            f"{path}: expected UTF-8 text, but got {exc.reason} at byte {exc.start}"
        ) from None
    try:
        return load(text)
    except RuleSyntaxError as exc:
        raise RuleSyntaxError(f"{path}: {exc.msg}", exc.line, exc.column, exc.text) from None
    except FormatError as exc:
        raise FormatError(f"{path}: {exc}") from None


# ---------------------------------------------------------------------- examples
def example_names() -> list[str]:
    """Names of the example rule files that ship in the package (without suffix)."""
    folder = resources.files("rulebase") / "examples"
    return sorted(p.name[: -len(".rules")] for p in folder.iterdir() if p.name.endswith(".rules"))


def example_path(name: str = "hallway_example") -> Path:
    """Path of a shipped example rule file, e.g. ``example_path("hallway_example")``.

    ``name`` may omit ``_example`` and ``.rules``.
    """
    names = example_names()
    base = name[: -len(".rules")] if name.endswith(".rules") else name
    for candidate in (base, f"{base}_example"):
        if candidate in names:
            return Path(str(resources.files("rulebase") / "examples" / f"{candidate}.rules"))
    raise ValueError(f"example: expected one of {names}, but got {name!r}")
