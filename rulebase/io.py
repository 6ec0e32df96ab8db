"""Saving and loading skills, by file suffix.

=========  ============  =====================================================================
suffix     load / save   what
=========  ============  =====================================================================
``.rules`` both          the text a person reads (:mod:`rulebase.text`); exact round trip
``.json``  both          ``{"format": "fuzzy-skills.skill", "version": 1, ...}``, validated on
                         load; exact round trip
``.fll``   both          fuzzylite's FuzzyLite Language, a Takagi-Sugeno engine that
                         reproduces :meth:`Skill.act` in pyfuzzylite; loading gives a skill
                         with the same outputs (names, units and labels of the ``.rules``
                         text are not carried)
``.fcl``   save          IEC 61131-7 Fuzzy Control Language (Gaussian terms written as
                         ``gauss mean sd``, the jFuzzyLogic extension)
``.tex``   save          LaTeX of each response as a sympy expression built from the numbers
=========  ============  =====================================================================

How a skill becomes a fuzzylite engine (``.fll``).  A skill's response is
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

import json
import math
import re
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import FormatError, RuleSyntaxError
from .sets import Gaussian, Variable
from .skill import SRU, Skill
from .text import format_skill, parse_skill

__all__ = [
    "FORMAT",
    "SUFFIXES",
    "VERSION",
    "example_names",
    "example_path",
    "from_fll",
    "from_json",
    "load_skill",
    "save_skill",
    "skill_expressions",
    "to_fcl",
    "to_fll",
    "to_json",
    "to_latex",
    "variable_from_json",
    "variable_to_json",
]

FORMAT = "fuzzy-skills.skill"
VERSION = 1
SQRT2 = math.sqrt(2.0)


# ---------------------------------------------------------------------- JSON
def variable_to_json(v: Variable) -> dict[str, Any]:
    """A variable as a JSON-ready ``dict`` (also the skill graph's node attribute)."""
    return {
        "name": v.name,
        "low": v.low,
        "high": v.high,
        "unit": v.unit,
        "labels": [[w, x] for w, x in v.labels],
        "description": v.description,
    }


def to_json(skill: Skill) -> dict[str, Any]:
    """The skill as a JSON-ready ``dict`` (format ``fuzzy-skills.skill``, version 1).

    Sets are ``[mean, sigma]`` pairs; ``json.dumps`` writes floats with ``repr``, so the
    round trip through :func:`from_json` is exact.
    """
    return {
        "format": FORMAT,
        "version": VERSION,
        "name": skill.name,
        "and_op": skill.and_op,
        "or_op": skill.or_op,
        "stimuli": [variable_to_json(v) for v in skill.stimuli],
        "responses": [variable_to_json(v) for v in skill.responses],
        "srus": [
            {
                "name": s.name,
                "premise": [[g.mean, g.sigma] for g in s.premise],
                "consequent": [[g.mean, g.sigma] for g in s.consequent],
            }
            for s in skill.srus
        ],
    }


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    return {
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "a list",
        dict: "an object",
    }.get(type(value), type(value).__name__)


def _get(obj: dict[str, Any], key: str, types: type | tuple[type, ...], where: str) -> Any:
    if key not in obj:
        raise FormatError(f"{where}: expected a key {key!r}, but it is missing")
    value = obj[key]
    ok = isinstance(value, types) and not (
        isinstance(value, bool) and bool not in (types if isinstance(types, tuple) else (types,))
    )
    if not ok:
        names = {
            str: "a string",
            list: "a list",
            dict: "an object",
            float: "a number",
            int: "a number",
        }
        want = names.get(types if isinstance(types, type) else types[0], str(types))
        raise FormatError(f"{where}.{key}: expected {want}, but got {_kind(value)} {value!r:.60}")
    return value


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise FormatError(f"{where}: expected a number, but got {_kind(value)} {value!r:.60}")
    return float(value)


def variable_from_json(obj: Any, where: str) -> Variable:
    """The inverse of :func:`variable_to_json`; ``FormatError`` names ``where`` it failed."""
    if not isinstance(obj, dict):
        raise FormatError(f"{where}: expected an object, but got {_kind(obj)}")
    labels = []
    for i, pair in enumerate(_get(obj, "labels", list, where) if "labels" in obj else []):
        if not (isinstance(pair, list) and len(pair) == 2 and isinstance(pair[0], str)):
            raise FormatError(f"{where}.labels[{i}]: expected [word, value], but got {pair!r:.60}")
        labels.append((pair[0], _number(pair[1], f"{where}.labels[{i}][1]")))
    return Variable(
        _get(obj, "name", str, where),
        _number(_get(obj, "low", (int, float), where), f"{where}.low"),
        _number(_get(obj, "high", (int, float), where), f"{where}.high"),
        _get(obj, "unit", str, where) if "unit" in obj else "",
        tuple(labels),
        _get(obj, "description", str, where) if "description" in obj else "",
    )


def _sets_from(obj: Any, where: str) -> tuple[Gaussian, ...]:
    if not isinstance(obj, list):
        raise FormatError(f"{where}: expected a list of [mean, sigma], but got {_kind(obj)}")
    out = []
    for i, pair in enumerate(obj):
        if not (isinstance(pair, list) and len(pair) == 2):
            raise FormatError(f"{where}[{i}]: expected [mean, sigma], but got {pair!r:.60}")
        out.append(
            Gaussian(_number(pair[0], f"{where}[{i}][0]"), _number(pair[1], f"{where}[{i}][1]"))
        )
    return tuple(out)


def from_json(obj: Any) -> Skill:
    """Validate a decoded JSON document and build the skill.

    Raises
    ------
    FormatError
        A foreign document, another version, a missing key, a value of the wrong type or
        one the skill rejects (the message names the place, e.g. ``srus[2].premise[0]``).
    """
    if not isinstance(obj, dict):
        raise FormatError(f'expected a JSON object with "format": {FORMAT!r}, but got {_kind(obj)}')
    fmt = obj.get("format")
    if fmt != FORMAT:
        raise FormatError(
            f'expected "format": {FORMAT!r}, but got {fmt!r} (not a fuzzy-skills skill file)'
        )
    version = obj.get("version")
    if version != VERSION or isinstance(version, bool):
        raise FormatError(f'expected "version": {VERSION}, but got {version!r}')
    try:
        stimuli = tuple(
            variable_from_json(v, f"stimuli[{i}]")
            for i, v in enumerate(_get(obj, "stimuli", list, "skill"))
        )
        responses = tuple(
            variable_from_json(v, f"responses[{i}]")
            for i, v in enumerate(_get(obj, "responses", list, "skill"))
        )
        srus = []
        for i, s in enumerate(_get(obj, "srus", list, "skill")):
            where = f"srus[{i}]"
            if not isinstance(s, dict):
                raise FormatError(f"{where}: expected an object, but got {_kind(s)}")
            srus.append(
                SRU(
                    _sets_from(_get(s, "premise", list, where), f"{where}.premise"),
                    _sets_from(_get(s, "consequent", list, where), f"{where}.consequent"),
                    _get(s, "name", str, where),
                )
            )
        return Skill(
            _get(obj, "name", str, "skill"),
            stimuli,
            responses,
            tuple(srus),
            and_op=_get(obj, "and_op", str, "skill") if "and_op" in obj else "min",
            or_op=_get(obj, "or_op", str, "skill") if "or_op" in obj else "sum",
        )
    except FormatError:
        raise
    except (ValueError, TypeError) as exc:
        raise FormatError(f"invalid skill: {exc}") from None


def _load_json(text: str) -> Skill:
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        raise FormatError(
            f"expected a complete JSON document, but it is truncated or malformed at line "
            f"{exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None
    return from_json(obj)


def _save_json(skill: Skill) -> str:
    return json.dumps(to_json(skill), indent=1, allow_nan=False) + "\n"


# ---------------------------------------------------------------------- FLL
def _fll_terms(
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


def to_fll(skill: Skill) -> str:
    """The skill as a fuzzylite engine in FLL (see the module docstring)."""
    ins, outs = _fll_terms(skill)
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


def from_fll(text: str) -> Skill:
    """Read an FLL engine of the shape :func:`to_fll` writes.

    The skill has the same outputs as the exported one (to rounding): premise widths are
    ``sd * sqrt 2`` and consequent widths are the rule weights times the block's
    ``# fuzzy-skills sigma-scale:`` comment (1 without it; only the ratios matter for the
    outputs).  Rule names come from the comment after each rule, else ``r1, r2, ...``.
    Units and labels are not carried by FLL.  Other FLL engines (other terms, Mamdani
    defuzzifiers, hedges, ``or`` in antecedents) raise :class:`FormatError`.
    """
    engine = ""
    blocks: list[tuple[str, str, int, dict[str, Any]]] = []  # (kind, name, line, fields)
    for ln, raw in enumerate(text.split("\n"), start=1):
        line, _, comment = raw.partition("#")
        line, comment = line.strip(), comment.strip()
        if not line:
            scale = _FLL_SCALE.match(comment)
            if scale and blocks and blocks[-1][0] == "RuleBlock":
                blocks[-1][3]["scale"] = scale[1]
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
                try:
                    fields["terms"][parts[0]] = tuple(float(p) for p in parts[2:])
                except ValueError:
                    raise FormatError(
                        f"FLL line {ln}: expected numbers, but got {value!r:.80}"
                    ) from None
            elif key == "rule":
                fields["rules"].append((ln, value, comment))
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
            rng = fields.get("range", "").split()
            if len(rng) != 2:
                raise FormatError(
                    f"FLL line {ln}: expected 'range: LOW HIGH' for {name!r}, but got "
                    f"{fields.get('range')!r}"
                )
            var = Variable(
                name, float(rng[0]), float(rng[1]), "", (), fields.get("description", "")
            )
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
            scale = float(block[0][2].get("scale", 1.0))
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
                        (float(m["w"]) if m["w"] else 1.0) * scale,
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


# ---------------------------------------------------------------------- FCL
def to_fcl(skill: Skill) -> str:
    """The skill in IEC 61131-7 FCL: singleton outputs, COGS, rule weights ``WITH w``.

    Gaussian input terms are written ``gauss mean sd`` (the jFuzzyLogic extension; the
    standard itself has only point lists), with ``sd = sigma / sqrt 2``.  ``ACCU : NSUM``
    (for ``or=sum``; the normalisation cancels in COGS) or ``MAX``.
    """
    ins, outs = _fll_terms(skill)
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


# ---------------------------------------------------------------------- sympy / LaTeX
def _expressions(skill: Skill, evaluate: bool) -> tuple[tuple[Any, ...], dict[str, Any], list[Any]]:
    import sympy as sp

    xs = tuple(sp.Symbol(v.name, real=True) for v in skill.stimuli)
    with sp.evaluate(evaluate):
        firing = []
        for sru in skill.srus:
            zs = [
                ((x - sp.Float(g.mean)) / sp.Float(g.sigma)) ** 2
                for x, g in zip(xs, sru.premise, strict=True)
            ]
            if skill.and_op == "product":
                firing.append(sp.exp(-sp.Add(*zs)))
            else:
                firing.append(sp.Min(*[sp.exp(-z) for z in zs]) if len(zs) > 1 else sp.exp(-zs[0]))
    return xs, _responses(skill, firing, evaluate), firing


def skill_expressions(skill: Skill) -> tuple[tuple[Any, ...], dict[str, Any]]:
    """Each response as a sympy expression of the stimuli, built from the numbers.

    Returns
    -------
    symbols : tuple of sympy.Symbol
        One per stimulus, named after it, in column order.
    expressions : dict of str to sympy.Expr
        Response name -> ``sum c s g / sum s g`` with the firing strengths written out.
        ``sympy.lambdify(symbols, expr)`` evaluates it (in the linear domain: far from
        every rule it underflows to ``0/0``, where :meth:`Skill.act` still answers).
    """
    xs, out, _ = _expressions(skill, evaluate=True)
    return xs, out


def _tex_escape(name: str) -> str:
    return name.replace("_", r"\_")


def _tex_name(name: str) -> str:
    return rf"\mathit{{{_tex_escape(name)}}}"


def to_latex(skill: Skill) -> str:
    """A LaTeX document: the firing strength of each SRU and each response in terms of them."""
    import sympy as sp

    xs, _, firing = _expressions(skill, evaluate=False)
    names = {x: _tex_name(x.name) for x in xs}
    phis = [sp.Symbol(f"varphi_{k}") for k in range(1, skill.n_srus + 1)]
    phi_names = {p: rf"\varphi_{{{k}}}" for k, p in enumerate(phis, start=1)}
    lines = [
        r"\documentclass{article}",
        r"\usepackage{amsmath}",
        r"\begin{document}",
        rf"\section*{{Skill \texttt{{{_tex_escape(skill.name)}}}}}",
        f"AND: {skill.and_op}, OR over rules sharing an output term: {skill.or_op}, centre of "
        r"area weighted by the terms' widths.  $\mu(x) = e^{-((x - m)/\sigma)^2}$.",
        r"\begin{align*}",
    ]
    rows = []
    for k, (sru, phi) in enumerate(zip(skill.srus, firing, strict=True), start=1):
        tex = sp.latex(phi, symbol_names=names)
        rows.append(rf"\varphi_{{{k}}} &= {tex} && \text{{({_tex_escape(sru.name)})}}")
    lines.append(" \\\\\n".join(rows))
    lines.append(r"\end{align*}")
    sub = _responses(skill, phis, evaluate=False)
    for v in skill.responses:
        name = _tex_name(v.name)
        lines += [
            r"\begin{equation*}",
            f"{name} = {sp.latex(sub[v.name], symbol_names=phi_names)}",
            r"\end{equation*}",
        ]
    lines.append(r"\end{document}")
    return "\n".join(lines) + "\n"


def _responses(skill: Skill, phis: list[Any], evaluate: bool) -> dict[str, Any]:
    """Layers 4-5 over the firing strengths ``phis`` (expressions or symbols)."""
    import sympy as sp

    out = {}
    with sp.evaluate(evaluate):
        for o, v in enumerate(skill.responses):
            groups: dict[tuple[float, float], list[Any]] = {}
            for sru, phi in zip(skill.srus, phis, strict=True):
                c = sru.consequent[o]
                groups.setdefault((c.mean, c.sigma), []).append(phi)
            if skill.or_op == "max":
                terms = [(c, s, sp.Max(*p) if len(p) > 1 else p[0]) for (c, s), p in groups.items()]
            else:
                terms = [(c, s, g) for (c, s), p in groups.items() for g in p]
            num = sp.Add(*[sp.Mul(sp.Float(c), sp.Float(s), g) for c, s, g in terms])
            den = sp.Add(*[sp.Mul(sp.Float(s), g) for _, s, g in terms])
            out[v.name] = num / den
    return out


# ---------------------------------------------------------------------- files
def _load_rules(text: str) -> Skill:
    return parse_skill(text)


def _export_only(suffix: str) -> Callable[[str], Skill]:
    def load(text: str) -> Skill:
        raise ValueError(
            f"load_skill: expected a file to read back (.rules, .json, .fll), but "
            f"{suffix} is an export-only format"
        )

    return load


SUFFIXES: dict[str, tuple[Callable[[Skill], str], Callable[[str], Skill]]] = {
    ".rules": (format_skill, _load_rules),
    ".json": (_save_json, _load_json),
    ".fll": (to_fll, from_fll),
    ".fcl": (to_fcl, _export_only(".fcl")),
    ".tex": (to_latex, _export_only(".tex")),
}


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

    Raises
    ------
    ValueError
        For an unknown suffix.
    """
    path = Path(path)
    save, _ = _format(path, "save_skill")
    if not isinstance(skill, Skill):
        raise TypeError(f"save_skill: expected a Skill, but got {type(skill).__name__}")
    path.write_text(save(skill), encoding="utf-8")
    return path


def load_skill(path: str | Path) -> Skill:
    """Read a skill from a ``.rules``, ``.json`` or ``.fll`` file.

    Raises
    ------
    ValueError
        For an unknown suffix or an export-only format (``.fcl``, ``.tex``).
    RuleSyntaxError
        Malformed ``.rules`` text (a ``ValueError``).
    FormatError
        A truncated, foreign, other-version or invalid ``.json`` / ``.fll`` file.
    OSError
        The file cannot be read.
    """
    path = Path(path)
    _, load = _format(path, "load_skill")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise FormatError(
            f"{path}: expected UTF-8 text, but got {exc.reason} at byte {exc.start}"
        ) from None
    try:
        return load(text)
    except RuleSyntaxError as exc:
        raise RuleSyntaxError(f"{path}: {exc.msg}", exc.line, exc.column, exc.text) from None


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
