"""The ``.rules`` text written from a skill: :func:`format_skill` (``str(skill)``), and
the words of one SRU (:func:`reading`, :func:`hedged_label`).

It reads a skill through :class:`SkillLike` and :class:`SRULike` (what it uses of
:class:`rulebase.Skill` and :class:`rulebase.SRU`), so that :mod:`rulebase.skill` can use it
without an import cycle; :mod:`rulebase.text` (the syntax, and the parser) re-exports it.
"""

from __future__ import annotations

import itertools
import re
from typing import Protocol

from .formats.numbers import NUMBER
from .sets import Gaussian, Variable

__all__ = ["KEYWORDS", "SRULike", "SkillLike", "format_skill", "hedged_label", "reading"]


class SRULike(Protocol):
    """What the writer reads of an SRU."""

    @property
    def name(self) -> str: ...

    @property
    def premise(self) -> tuple[Gaussian, ...]: ...

    @property
    def consequent(self) -> tuple[Gaussian, ...]: ...


class SkillLike(Protocol):
    """What the writer reads of a skill."""

    @property
    def name(self) -> str: ...

    @property
    def and_op(self) -> str: ...

    @property
    def or_op(self) -> str: ...

    @property
    def stimuli(self) -> tuple[Variable, ...]: ...

    @property
    def responses(self) -> tuple[Variable, ...]: ...

    @property
    def srus(self) -> tuple[SRULike, ...]: ...


#: The words of the syntax (a bare unit or label may not be one).
KEYWORDS = frozenset(
    {"skill", "stimulus", "response", "rule", "labels", "unit", "in", "if", "then", "and", "is"}
)
_BARE_UNIT = re.compile(r'^[^\s"#\[\](),:=]+$')


# ---------------------------------------------------------------------- writing
def _unit_text(unit: str) -> str:
    if not unit:
        return ""
    if _BARE_UNIT.match(unit) and unit.lower() not in KEYWORDS and not NUMBER.fullmatch(unit):
        return f" {unit}"
    return f' unit "{unit}"'


def _variable_line(kind: str, v: Variable) -> str:
    line = f"{kind} {v.name} in [{v.low!r}, {v.high!r}]{_unit_text(v.unit)}"
    if v.description:
        line += f' "{v.description}"'
    if v.labels:
        line += " labels " + " ".join(f"{w}={x!r}" for w, x in v.labels)
    return line


def _clauses(variables: tuple[Variable, ...], sets: tuple[Gaussian, ...]) -> str:
    return " AND ".join(
        f"{v.name} is G({g.mean!r}, {g.sigma!r})" for v, g in zip(variables, sets, strict=True)
    )


def format_skill(skill: SkillLike) -> str:
    """The skill as ``.rules`` text, with each SRU's reading as a comment above it.

    Parameters
    ----------
    skill : Skill

    Returns
    -------
    str
        Text that :func:`parse_skill` turns back into an equal skill.

    Examples
    --------
    >>> from rulebase import Gaussian, Variable, SRU, Skill
    >>> sk = Skill("demo", (Variable("x", 0.0, 1.0),), (Variable("y", 0.0, 1.0),),
    ...            (SRU((Gaussian(0.0, 0.3),), (Gaussian(1.0, 0.2),), "r1"),))
    >>> print(format_skill(sk))
    skill demo (and=min, or=sum)
    <BLANKLINE>
    stimulus x in [0.0, 1.0]
    response y in [0.0, 1.0]
    <BLANKLINE>
    # r1: IF x is low THEN y is high
    rule r1: IF x is G(0.0, 0.3)
        THEN y is G(1.0, 0.2)
    <BLANKLINE>
    """
    lines = [f"skill {skill.name} (and={skill.and_op}, or={skill.or_op})", ""]
    lines += [_variable_line("stimulus", v) for v in skill.stimuli]
    lines += [_variable_line("response", v) for v in skill.responses]
    lines.append("")
    for sru in skill.srus:
        lines.append(f"# {sru.name}: {reading(skill, sru)}")
        lines.append(f"rule {sru.name}: IF {_clauses(skill.stimuli, sru.premise)}")
        lines.append(f"    THEN {_clauses(skill.responses, sru.consequent)}")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------- reading
def _references(v: Variable) -> tuple[tuple[str, float], ...]:
    if v.labels:
        return v.labels
    return (("low", v.low), ("medium", 0.5 * (v.low + v.high)), ("high", v.high))


def _number(x: float, unit: str) -> str:
    text = f"{x:.3g}"
    return f"{text} {unit}" if unit else text


def hedged_label(v: Variable, g: Gaussian) -> str:
    """The set ``g`` of variable ``v`` in words: a reference label with a hedge.

    The mean is placed among the variable's reference labels (``low``/``medium``/``high``
    over the range when it has none).  Close to a label it reads as the label ("near");
    a little towards the next one, "fairly near"; halfway between two labels, "around 1.5
    m"; beyond the outermost label, "very near".  A set with ``sigma`` of half the range
    or more (membership still above exp(-1) at both ends) reads "anything".

    Examples
    --------
    >>> v = Variable("d", 0.0, 4.0, "m", (("near", 0.3), ("medium", 1.0), ("far", 3.0)))
    >>> hedged_label(v, Gaussian(0.3, 0.1)), hedged_label(v, Gaussian(0.45, 0.1))
    ('near', 'fairly near')
    >>> hedged_label(v, Gaussian(2.0, 0.1)), hedged_label(v, Gaussian(0.0, 0.1))
    ('around 2 m', 'very near')
    """
    if g.sigma >= 0.5 * v.span:
        return "anything"
    refs = _references(v)
    m = g.mean
    values = [x for _, x in refs]
    if len(refs) == 1:
        word, x = refs[0]
        t = abs(m - x) / v.span
        if t < 0.1:
            return word
        return f"around {_number(m, v.unit)}"
    if m <= values[0] or m >= values[-1]:
        j = 0 if m <= values[0] else len(refs) - 1
        gap = abs(values[1] - values[0]) if j == 0 else abs(values[-1] - values[-2])
        gap = gap or v.span
        out = abs(m - values[j]) / gap
        return refs[j][0] if out < 0.15 else f"very {refs[j][0]}"
    j = max(i for i, x in enumerate(values[:-1]) if x <= m)
    (w0, x0), (w1, x1) = refs[j], refs[j + 1]
    t = (m - x0) / (x1 - x0) if x1 > x0 else 0.0
    word, d = (w0, t) if t <= 0.5 else (w1, 1.0 - t)
    if d < 0.15:
        return word
    if d < 0.42:
        return f"fairly {word}"
    return f"around {_number(m, v.unit)}"


def _phrase(v: Variable, g: Gaussian) -> tuple[str, bool]:
    words = hedged_label(v, g)
    desc = v.description or v.name.replace("_", " ")
    if "{}" in desc:
        return desc.replace("{}", words), True
    return f"{desc} is {words}", False


def reading(skill: SkillLike, sru: SRULike) -> str:
    """One SRU in words, from the variables' reference labels and hedges.

    Parameters
    ----------
    skill : Skill
        Gives the variables (ranges, units, labels, descriptions).
    sru : SRU
        One of its SRUs (or any SRU over the same variables).

    Returns
    -------
    str
        "IF <stimulus phrases joined by AND> THEN <response phrases>".  A premise set
        that reads "anything" (see :func:`hedged_label`) is left out.  Two neighbouring
        response phrases from descriptions with ``{}`` are joined by a space ("turn fairly
        left at slow speed"), others by ``AND``.

    Examples
    --------
    >>> from rulebase import Gaussian, Variable, SRU, Skill
    >>> wall = Variable("right_wall", 0.0, 4.0, "m", (("near", 0.3), ("far", 3.0)),
    ...                 "the right wall")
    >>> turn = Variable("turn_rate", -0.8, 0.8, "rad/s",
    ...                 (("right", -0.5), ("straight", 0.0), ("left", 0.5)), "turn {}")
    >>> speed = Variable("speed", 0.0, 1.2, "m/s", (("slow", 0.2), ("fast", 1.0)),
    ...                  "at {} speed")
    >>> sk = Skill("s", (wall,), (turn, speed), (SRU((Gaussian(0.8, 0.2),),
    ...            (Gaussian(0.4, 0.1), Gaussian(0.2, 0.1)), "r1"),))
    >>> reading(sk, sk.srus[0])
    'IF the right wall is fairly near THEN turn fairly left at slow speed'
    """
    premise = (
        " AND ".join(
            _phrase(v, g)[0]
            for v, g in zip(skill.stimuli, sru.premise, strict=True)
            if g.sigma < 0.5 * v.span
        )
        or "ALWAYS"
    )
    parts = [_phrase(v, g) for v, g in zip(skill.responses, sru.consequent, strict=True)]
    then = parts[0][0]
    for (_, prev_template), (text, template) in itertools.pairwise(parts):
        then += (" " if prev_template and template else " AND ") + text
    return f"IF {premise} THEN {then}"
