"""``fuzzy-skills show``, ``convert`` and ``example``: rule files on the command line.

- ``fuzzy-skills show FILE`` prints the skill as ``.rules`` text, each rule with its
  reading in words (any readable format: ``.rules``, ``.json``, ``.fll``).
- ``fuzzy-skills convert IN OUT`` reads ``IN`` and writes ``OUT``, formats by suffix
  (``.rules``, ``.json``, ``.fll``, ``.fcl``, ``.tex``).
- ``fuzzy-skills example [NAME] [-o FILE]`` prints a rule file that ships with the package
  (default ``hallway_example``), or writes it to ``FILE`` in the format of its suffix.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ._args import check_outputs, load_skill, save_checked

__all__ = ["register"]


def _show(args: argparse.Namespace) -> int:

    sys.stdout.write(str(load_skill(args.file)))
    return 0


def _convert(args: argparse.Namespace) -> int:
    from rulebase.io import SUFFIXES

    (out,) = check_outputs((args.output, SUFFIXES, "OUT"))
    skill = load_skill(args.input)
    path = save_checked(skill, out)
    print(
        f"wrote {path} ({skill.n_srus} SRUs, {len(skill.stimuli)} stimuli, "
        f"{len(skill.responses)} responses)"
    )
    return 0


def _example(args: argparse.Namespace) -> int:
    from rulebase.io import SUFFIXES, example_path

    (checked,) = check_outputs((args.output, SUFFIXES, "-o"))
    path = example_path(args.name)
    if checked is None:
        sys.stdout.write(path.read_text(encoding="utf-8"))
        return 0
    out = save_checked(load_skill(path), checked)
    print(f"wrote {out}")
    return 0


def register(subparsers: Any) -> None:
    """Add ``show``, ``convert`` and ``example`` to the ``fuzzy-skills`` parser."""
    p = subparsers.add_parser(
        "show",
        help="print a skill's rules with their readings in words",
        description="Print a skill (.rules, .json or .fll) as rule text, "
        "each rule with its reading in words.",
    )
    p.add_argument("file", metavar="FILE", help="a .rules, .json or .fll file")
    p.set_defaults(func=_show)

    p = subparsers.add_parser(
        "convert",
        help="convert a skill between formats (by suffix)",
        description="Read IN and write OUT; formats by suffix: .rules, "
        ".json, .fll (read and write), .fcl, .tex (write).",
    )
    p.add_argument("input", metavar="IN", help="a .rules, .json or .fll file")
    p.add_argument("output", metavar="OUT", help="a .rules, .json, .fll, .fcl or .tex file")
    p.set_defaults(func=_convert)

    p = subparsers.add_parser(
        "example",
        help="print or write a rule file shipped with the package",
        description="Print a shipped example rule file, or write it to "
        "FILE in the format of FILE's suffix.",
    )
    p.add_argument(
        "name",
        nargs="?",
        default="hallway_example",
        metavar="NAME",
        help="example name (default: hallway_example)",
    )
    p.add_argument(
        "-o",
        "--output",
        metavar="FILE",
        default=None,
        help="write to FILE (.rules, .json, .fll, .fcl, .tex) instead of printing",
    )
    p.set_defaults(func=_example)
