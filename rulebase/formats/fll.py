"""The ``.fll`` skill file: fuzzylite's FuzzyLite Language, a Takagi-Sugeno engine.

:func:`dumps` writes an engine that reproduces :meth:`Skill.act` in pyfuzzylite;
:func:`loads` reads an engine of that shape back into a skill with the same outputs (names,
units and labels of the ``.rules`` text are not carried).

How a skill becomes a fuzzylite engine.  A skill's response is
``y_o = sum_k c_ko s_ko g_ko / sum_k s_ko g_ko`` (see :mod:`rulebase.skill`): a Takagi-Sugeno
weighted average with constant outputs ``c`` and rule weights proportional to the
consequent widths.  So each response gets an ``OutputVariable`` with ``Constant`` terms (one
per distinct consequent set) and the ``WeightedAverage`` defuzzifier, and its own
``RuleBlock`` whose rule ``k`` carries the weight ``w_k = s_k / max_k s_k``; conjunction
``Minimum`` or ``AlgebraicProduct`` by ``and_op``.  With ``or_op="sum"`` there is no
aggregation (fuzzylite sums repeated activations of a term); with ``or_op="max"`` the
output's aggregation is ``Maximum``, which takes the largest activation of the rules that
share a term.  fuzzylite's Gaussian is ``exp(-(x-m)^2 / (2 sd^2))``, so ``sd = sigma / sqrt 2``.
pyfuzzylite computes memberships in the linear domain: far from every rule all firings
underflow and it returns NaN where :meth:`Skill.act` (log domain) still answers.
"""

from __future__ import annotations

import math
import re
from typing import Any

from ..errors import FormatError
from ..sets import Gaussian, Variable
from ..skill import SRU, Skill
from .numbers import parse_number

__all__ = ["SQRT2", "dumps", "loads", "term_names"]

SQRT2 = math.sqrt(2.0)


def term_names(
    skill: Skill,
) -> tuple[list[dict[tuple[float, float], str]], list[dict[tuple[float, float], str]]]:
    """Names of the distinct premise sets per stimulus and consequent sets per response."""
    ins: list[dict[tuple[float, float], str]] = [{} for _ in skill.stimuli]
    outs: list[dict[tuple[float, float], str]] = [{} for _ in skill.responses]
    for sru in skill.srus:
        for table, sets, prefix in ((ins, sru.premise, "t"), (outs, sru.consequent, "c")):
            for d, g in zip(table, sets, strict=True):
                d.setdefault((g.mean, g.sigma), f"{prefix}{len(d) + 1}")
    return ins, outs


def dumps(skill: Skill) -> str:
    """The skill as a fuzzylite engine in FLL (see the module docstring)."""
    ins, outs = term_names(skill)
    conj = "Minimum" if skill.and_op == "min" else "AlgebraicProduct"
    agg = "Maximum" if skill.or_op == "max" else "none"
    lines = [
        f"# fuzzy-skills skill {skill.name}: Takagi-Sugeno weighted average, "
        f"and={skill.and_op}, or={skill.or_op}",
        f"Engine: {skill.name}",
    ]
    for v, terms in zip(skill.stimuli, ins, strict=True):
        lines += [f"InputVariable: {v.name}"]
        if v.description:
            lines.append(f"  description: {v.description}")
        lines += ["  enabled: true", f"  range: {v.low!r} {v.high!r}", "  lock-range: false"]
        lines += [f"  term: {n} Gaussian {m!r} {s / SQRT2!r}" for (m, s), n in terms.items()]
    for v, terms in zip(skill.responses, outs, strict=True):
        lines += [f"OutputVariable: {v.name}"]
        if v.description:
            lines.append(f"  description: {v.description}")
        lines += [
            "  enabled: true",
            f"  range: {v.low!r} {v.high!r}",
            "  lock-range: false",
            f"  aggregation: {agg}",
            "  defuzzifier: WeightedAverage",
            "  default: nan",
            "  lock-previous: false",
        ]
        lines += [f"  term: {n} Constant {m!r}" for (m, _), n in terms.items()]
    for o, v in enumerate(skill.responses):
        smax = max(s.consequent[o].sigma for s in skill.srus)
        lines += [
            f"RuleBlock: {v.name}",
            f"  # fuzzy-skills sigma-scale: {smax!r}",
            "  enabled: true",
            f"  conjunction: {conj}",
            "  disjunction: none",
            "  implication: none",
            "  activation: General",
        ]
        for sru in skill.srus:
            ante = " and ".join(
                f"{x.name} is {ins[i][(g.mean, g.sigma)]}"
                for i, (x, g) in enumerate(zip(skill.stimuli, sru.premise, strict=True))
            )
            c = sru.consequent[o]
            w = c.sigma / smax
            lines.append(
                f"  rule: if {ante} then {v.name} is {outs[o][(c.mean, c.sigma)]} with {w!r}"
                f"  # {sru.name}"
            )
    return "\n".join(lines) + "\n"


_FLL_SCALE = re.compile(r"^fuzzy-skills sigma-scale:\s*(\S+)$")
_FLL_RULE = re.compile(
    r"^if\s+(?P<ante>.+?)\s+then\s+(?P<var>\S+)\s+is\s+(?P<term>\S+)"
    r"(?:\s+with\s+(?P<w>\S+))?$"
)


def _number(token: str, ln: int, raw: str, what: str) -> float:
    value = parse_number(token)
    if value is None:
        raise FormatError(
            f"FLL line {ln}, column {raw.find(token) + 1}: expected {what} as a finite number "
            f"in ASCII digits (such as 0.25 or -1e-3), but got {token!r:.40}"
        )
    return value


def loads(text: str) -> Skill:
    """Read an FLL engine of the shape :func:`dumps` writes.

    The skill has the same outputs as the exported one (to rounding): premise widths are
    ``sd * sqrt 2`` and consequent widths are the rule weights times the block's
    ``# fuzzy-skills sigma-scale:`` comment (1 without it; only the ratios matter for the
    outputs).  Rule names come from the comment after each rule, else ``r1, r2, ...``.
    Units and labels are not carried by FLL.  Other FLL engines (other terms, Mamdani
    defuzzifiers, hedges, ``or`` in antecedents) raise :class:`FormatError`, as do numbers
    that are not finite or not in ASCII digits (see :mod:`rulebase.formats.numbers`).
    """
    engine = ""
    blocks: list[tuple[str, str, int, dict[str, Any]]] = []  # (kind, name, line, fields)
    lines = text.split("\n")
    for ln, raw in enumerate(lines, start=1):
        line, _, comment = raw.partition("#")
        line, comment = line.strip(), comment.strip()
        if not line:
            scale = _FLL_SCALE.match(comment)
            if scale and blocks and blocks[-1][0] == "RuleBlock":
                blocks[-1][3]["scale"] = _number(scale[1], ln, raw, "the sigma-scale")
            continue
        key, sep, value = line.partition(":")
        key, value = key.strip(), value.strip()
        if not sep:
            raise FormatError(f"FLL line {ln}: expected 'key: value', but got {raw.strip()!r:.80}")
        if key == "Engine":
            engine = value
        elif key in ("InputVariable", "OutputVariable", "RuleBlock"):
            blocks.append((key, value, ln, {"terms": {}, "rules": []}))
        elif not blocks:
            if key != "description":
                raise FormatError(
                    f"FLL line {ln}: expected 'Engine:' or a variable, but got {key!r}"
                )
        else:
            fields = blocks[-1][3]
            if key == "term":
                parts = value.split()
                kind = blocks[-1][0]
                want = "Gaussian" if kind == "InputVariable" else "Constant"
                n_args = 4 if want == "Gaussian" else 3
                if len(parts) != n_args or parts[1] != want:
                    raise FormatError(
                        f"FLL line {ln}: expected 'term: NAME {want} ...' in an "
                        f"{kind}, but got {value!r:.80}"
                    )
                fields["terms"][parts[0]] = tuple(
                    _number(p, ln, raw, "the term's parameter") for p in parts[2:]
                )
            elif key == "rule":
                fields["rules"].append((ln, value, comment))
            elif key == "range":
                ends = value.split()
                if len(ends) != 2:
                    raise FormatError(
                        f"FLL line {ln}: expected 'range: LOW HIGH' for {blocks[-1][1]!r}, but "
                        f"got {value!r:.80}"
                    )
                fields["range"] = tuple(_number(e, ln, raw, "the range's end") for e in ends)
            else:
                fields[key] = value
    if not engine:
        raise FormatError("FLL: expected an 'Engine: NAME' line, but got none")
    stimuli, responses = [], []
    in_terms: dict[str, dict[str, tuple[float, ...]]] = {}
    out_terms: dict[str, dict[str, tuple[float, ...]]] = {}
    rule_blocks = []
    try:
        for kind, name, ln, fields in blocks:
            if kind == "RuleBlock":
                rule_blocks.append((name, ln, fields))
                continue
            rng = fields.get("range")
            if rng is None:
                raise FormatError(
                    f"FLL line {ln}: expected 'range: LOW HIGH' for {name!r}, but got "
                    "no range line"
                )
            var = Variable(name, rng[0], rng[1], "", (), fields.get("description", ""))
            if kind == "InputVariable":
                stimuli.append(var)
                in_terms[name] = fields["terms"]
            else:
                if fields.get("defuzzifier", "").split()[:1] != ["WeightedAverage"]:
                    raise FormatError(
                        f"FLL line {ln}: expected 'defuzzifier: WeightedAverage' for "
                        f"{name!r}, but got {fields.get('defuzzifier')!r}"
                    )
                responses.append(var)
                out_terms[name] = fields["terms"]
        aggs = {
            blocks_f.get("aggregation", "none")
            for k, _, _, blocks_f in blocks
            if k == "OutputVariable"
        }
        conjs = {f.get("conjunction", "none") for _, _, f in rule_blocks}
        if len(aggs) != 1 or not aggs <= {"none", "Maximum"}:
            raise FormatError(
                f"FLL: expected one aggregation, none or Maximum, but got {sorted(aggs)}"
            )
        if len(conjs) != 1 or not conjs <= {"Minimum", "AlgebraicProduct"}:
            raise FormatError(
                f"FLL: expected one conjunction, Minimum or AlgebraicProduct, but got "
                f"{sorted(conjs)}"
            )
        names_in = [v.name for v in stimuli]
        rules: list[list[tuple[tuple[str, ...], str, float]]] = []  # per response
        for v in responses:
            block = [b for b in rule_blocks if b[0] == v.name]
            if len(block) != 1:
                raise FormatError(
                    f"FLL: expected one RuleBlock named {v.name!r}, but got {len(block)}"
                )
            parsed = []
            scale = block[0][2].get("scale", 1.0)
            for ln, rule, comment in block[0][2]["rules"]:
                m = _FLL_RULE.match(rule)
                if not m or m["var"] != v.name or m["term"] not in out_terms[v.name]:
                    raise FormatError(
                        f"FLL line {ln}: expected 'if ... then {v.name} is TERM [with W]', "
                        f"but got {rule!r:.80}"
                    )
                terms = {}
                for clause in re.split(r"\s+and\s+", m["ante"]):
                    words = clause.split()
                    if (
                        len(words) != 3
                        or words[1] != "is"
                        or words[0] not in in_terms
                        or words[2] not in in_terms[words[0]]
                        or words[0] in terms
                    ):
                        raise FormatError(
                            f"FLL line {ln}: expected 'INPUT is TERM' over the input "
                            f"variables {names_in}, but got {clause!r:.80}"
                        )
                    terms[words[0]] = words[2]
                if set(terms) != set(names_in):
                    raise FormatError(
                        f"FLL line {ln}: expected every input variable {names_in} in "
                        f"the rule, but got {sorted(terms)}"
                    )
                parsed.append(
                    (
                        tuple(terms[n] for n in names_in),
                        m["term"],
                        (_number(m["w"], ln, lines[ln - 1], "the rule's weight") if m["w"] else 1.0)
                        * scale,
                        comment,
                    )
                )
            rules.append(parsed)
        if not rules or len({len(r) for r in rules}) != 1:
            raise FormatError(
                "FLL: expected the same number of rules in every RuleBlock, but got "
                f"{[len(r) for r in rules]}"
            )
        srus = []
        for k in range(len(rules[0])):
            antes = {r[k][0] for r in rules}
            if len(antes) != 1:
                raise FormatError(
                    f"FLL: expected rule {k + 1} to have the same antecedent in every "
                    f"RuleBlock, but got {sorted(antes)}"
                )
            premise = tuple(
                Gaussian(in_terms[n][t][0], in_terms[n][t][1] * SQRT2)
                for n, t in zip(names_in, rules[0][k][0], strict=True)
            )
            consequent = tuple(
                Gaussian(out_terms[v.name][r[k][1]][0], r[k][2])
                for v, r in zip(responses, rules, strict=True)
            )
            names = {r[k][3] for r in rules}
            name = names.pop() if len(names) == 1 else ""
            srus.append(SRU(premise, consequent, name or f"r{k + 1}"))
        return Skill(
            engine,
            tuple(stimuli),
            tuple(responses),
            tuple(srus),
            and_op="min" if conjs == {"Minimum"} else "product",
            or_op="max" if aggs == {"Maximum"} else "sum",
        )
    except FormatError:
        raise
    except (ValueError, TypeError, KeyError, IndexError) as exc:
        raise FormatError(f"FLL: invalid engine: {exc}") from None
