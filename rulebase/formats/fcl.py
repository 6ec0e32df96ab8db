"""The ``.fcl`` skill file: IEC 61131-7 Fuzzy Control Language, export only.

Gaussian input terms are written ``gauss mean sd`` (the jFuzzyLogic extension; the standard
itself has only point lists), with ``sd = sigma / sqrt 2``; outputs are singletons
defuzzified by COGS, rule ``k`` weighted ``WITH w_k`` as in :mod:`rulebase.formats.fll`.
"""

from __future__ import annotations

from ..skill import Skill
from . import refuse_export_only
from .fll import SQRT2, term_names

__all__ = ["dumps", "loads"]


def dumps(skill: Skill) -> str:
    """The skill in IEC 61131-7 FCL: singleton outputs, COGS, rule weights ``WITH w``.

    Gaussian input terms are written ``gauss mean sd`` (the jFuzzyLogic extension; the
    standard itself has only point lists), with ``sd = sigma / sqrt 2``.  ``ACCU : NSUM``
    (for ``or=sum``; the normalisation cancels in COGS) or ``MAX``.
    """
    ins, outs = term_names(skill)
    lines = [
        f"(* fuzzy-skills skill {skill.name}: and={skill.and_op}, or={skill.or_op} *)",
        f"FUNCTION_BLOCK {skill.name}",
        "",
        "VAR_INPUT",
    ]
    lines += [
        f"    {v.name} : REAL; (* RANGE({v.low!r} .. {v.high!r}) {v.unit} *)" for v in skill.stimuli
    ]
    lines += ["END_VAR", "", "VAR_OUTPUT"]
    lines += [
        f"    {v.name} : REAL; (* RANGE({v.low!r} .. {v.high!r}) {v.unit} *)"
        for v in skill.responses
    ]
    lines += ["END_VAR", ""]
    for v, terms in zip(skill.stimuli, ins, strict=True):
        lines.append(f"FUZZIFY {v.name}")
        lines += [f"    TERM {n} := gauss {m!r} {s / SQRT2!r};" for (m, s), n in terms.items()]
        lines += ["END_FUZZIFY", ""]
    for v, terms in zip(skill.responses, outs, strict=True):
        lines.append(f"DEFUZZIFY {v.name}")
        lines += [f"    TERM {n} := {m!r};" for (m, _), n in terms.items()]
        lines += [
            "    METHOD : COGS;",
            f"    DEFAULT := {0.5 * (v.low + v.high)!r};",
            f"    RANGE := ({v.low!r} .. {v.high!r});",
            "END_DEFUZZIFY",
            "",
        ]
    for o, v in enumerate(skill.responses):
        smax = max(s.consequent[o].sigma for s in skill.srus)
        lines += [
            f"RULEBLOCK {v.name}",
            f"    AND : {'MIN' if skill.and_op == 'min' else 'PROD'};",
            f"    ACCU : {'MAX' if skill.or_op == 'max' else 'NSUM'};",
        ]
        for k, sru in enumerate(skill.srus, start=1):
            ante = " AND ".join(
                f"{x.name} IS {ins[i][(g.mean, g.sigma)]}"
                for i, (x, g) in enumerate(zip(skill.stimuli, sru.premise, strict=True))
            )
            c = sru.consequent[o]
            lines.append(
                f"    RULE {k} : IF {ante} THEN {v.name} IS {outs[o][(c.mean, c.sigma)]} "
                f"WITH {c.sigma / smax!r}; (* {sru.name} *)"
            )
        lines += ["END_RULEBLOCK", ""]
    lines.append("END_FUNCTION_BLOCK")
    return "\n".join(lines) + "\n"


def loads(text: str) -> Skill:
    """Refuse: FCL is written, not read.

    Raises
    ------
    ValueError
        Always (the message names the formats that can be read).
    """
    refuse_export_only(".fcl")
