"""The ``.rules`` text as a file format (the grammar and the writer are :mod:`rulebase.text`).

``loads(dumps(skill)) == skill`` holds exactly, since every number is written with ``repr``.
"""

from __future__ import annotations

from ..skill import Skill
from ..text import format_skill, parse_skill

__all__ = ["dumps", "loads"]


def dumps(skill: Skill) -> str:
    """The skill as ``.rules`` text (:func:`rulebase.text.format_skill`)."""
    return format_skill(skill)


def loads(text: str) -> Skill:
    """Read ``.rules`` text (:func:`rulebase.text.parse_skill`).

    Raises
    ------
    RuleSyntaxError
        For any malformed text, with line, column and the offending line.
    """
    return parse_skill(text)
