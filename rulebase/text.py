"""The ``.rules`` text: a skill as a person reads and writes it.

``str(skill)`` (:func:`format_skill`, written in :mod:`rulebase.wording`) writes it;
:func:`parse_skill` reads it back, and ``parse_skill(str(skill)) == skill`` holds exactly,
since every number is written with ``repr``.  :func:`reading` puts one SRU in words.

The syntax
----------
::

    # a comment runs from '#' to the end of the line
    skill hallway (and=min, or=sum)

    stimulus right_wall in [0.0, 4.0] m "the right wall" labels near=0.3 medium=1.0 far=3.0
    stimulus heading in [0.0, 360.0] deg "the heading"
    response turn_rate in [-0.8, 0.8] rad/s "turn {}" labels right=-0.5 straight=0.0 left=0.5

    # r1: IF the right wall is fairly near AND the heading is around 150 deg THEN turn left
    rule r1: IF right_wall is G(0.42, 0.11) AND heading is G(150.0, 20.0)
        THEN turn_rate is G(0.3, 0.05)

- ``skill NAME`` comes first, optionally followed by ``(and=min|product, or=sum|max)``
  (defaults ``min`` and ``sum``, either order).
- ``stimulus`` / ``response NAME in [LOW, HIGH]`` declare the variables, in column order,
  then optionally a unit, a description in double quotes and reference labels
  ``labels WORD=VALUE ...`` (values increasing).  A unit is one bare token (``m``,
  ``rad/s``, ``deg``); a unit with spaces or punctuation is written ``unit "m s^-1"``.
- ``rule NAME: IF var is G(mean, sigma) AND ... THEN var is G(mean, sigma) AND ...`` is
  one SRU.  ``G(m, s)`` is the Gaussian ``exp(-((x - m) / s) ** 2)``.  Every stimulus
  appears once after ``IF`` and every response once after ``THEN``, in any order.
- Keywords ``IF``, ``THEN``, ``AND``, ``is`` are case-insensitive; line breaks and
  indentation are free (a rule may span lines).  Numbers are decimal floats in ASCII
  digits (``0.1``, ``-3``, ``1e-300``; see :mod:`rulebase.formats.numbers`: other
  scripts' digits, underscores, ``inf``, ``nan`` and complex-looking text are not numbers).

A description may contain ``{}``: the reading then puts the hedged label there instead
of writing "description is label" (``"turn {}"`` reads "turn fairly left").  The readings
that :func:`format_skill` writes above each rule are comments, so the parser ignores them.

Errors are :class:`~rulebase.errors.RuleSyntaxError` with the 1-based line and column and
the offending line, and the parser raises nothing else, whatever the text.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

from .errors import RuleSyntaxError
from .formats.numbers import NUMBER
from .sets import Gaussian, Variable
from .skill import AND_OPS, OR_OPS, SRU, Skill
from .wording import KEYWORDS, format_skill, hedged_label, reading

__all__ = ["format_skill", "hedged_label", "parse_skill", "reading"]

_PUNCT = "[](),:="


# ---------------------------------------------------------------------- parsing
@dataclass(frozen=True, slots=True)
class _Token:
    kind: str  # "word", "string", "punct", "end"
    text: str
    line: int
    column: int


def _describe(tok: _Token) -> str:
    if tok.kind == "end":
        return "the end of the text"
    if tok.kind == "string":
        return f'the string "{tok.text}"'
    return repr(tok.text)


def _tokenize(text: str) -> Iterator[_Token]:
    lines = text.split("\n")
    for ln, raw in enumerate(lines, start=1):
        line = raw.rstrip("\r")
        i, n = 0, len(line)
        while i < n:
            c = line[i]
            if c.isspace():
                i += 1
            elif c == "#":
                break
            elif c == '"':
                j = line.find('"', i + 1)
                if j < 0:
                    raise RuleSyntaxError(
                        "expected a closing '\"' on the same line, but got the end of the line",
                        ln,
                        i + 1,
                        line,
                    )
                yield _Token("string", line[i + 1 : j], ln, i + 1)
                i = j + 1
            elif c in _PUNCT:
                yield _Token("punct", c, ln, i + 1)
                i += 1
            else:
                j = i
                while (
                    j < n
                    and not line[j].isspace()
                    and line[j] not in _PUNCT
                    and line[j] not in '"#'
                ):
                    j += 1
                yield _Token("word", line[i:j], ln, i + 1)
                i = j
    last = lines[-1] if lines else ""
    yield _Token("end", "", len(lines), len(last.rstrip("\r")) + 1)


class _Parser:
    def __init__(self, text: str) -> None:
        self.lines = text.split("\n")
        self.tokens = list(_tokenize(text))
        self.pos = 0

    # -- helpers
    def peek(self, ahead: int = 0) -> _Token:
        return self.tokens[min(self.pos + ahead, len(self.tokens) - 1)]

    def error(self, message: str, tok: _Token) -> RuleSyntaxError:
        line = self.lines[tok.line - 1].rstrip("\r") if 0 < tok.line <= len(self.lines) else ""
        return RuleSyntaxError(message, tok.line, tok.column, line)

    def next(self) -> _Token:
        tok = self.peek()
        if tok.kind != "end":
            self.pos += 1
        return tok

    def is_keyword(self, word: str, ahead: int = 0) -> bool:
        tok = self.peek(ahead)
        return tok.kind == "word" and tok.text.lower() == word

    def expect_keyword(self, word: str, shown: str | None = None) -> _Token:
        tok = self.next()
        if tok.kind != "word" or tok.text.lower() != word:
            raise self.error(f"expected {shown or repr(word)}, but got {_describe(tok)}", tok)
        return tok

    def expect_punct(self, char: str, context: str = "") -> _Token:
        tok = self.next()
        if tok.kind != "punct" or tok.text != char:
            where = f" {context}" if context else ""
            raise self.error(f"expected '{char}'{where}, but got {_describe(tok)}", tok)
        return tok

    def expect_word(self, what: str) -> _Token:
        tok = self.next()
        if tok.kind != "word":
            raise self.error(f"expected {what}, but got {_describe(tok)}", tok)
        return tok

    def expect_number(self, what: str) -> float:
        tok = self.next()
        if tok.kind != "word" or not NUMBER.fullmatch(tok.text):
            raise self.error(
                f"expected {what} (a number such as 0.25 or -1e-3), but got {_describe(tok)}", tok
            )
        value = float(tok.text)
        if not math.isfinite(value):
            raise self.error(f"expected {what} to be a finite number, but got {tok.text!r}", tok)
        return value

    # -- grammar
    def skill(self) -> Skill:
        self.expect_keyword("skill", "'skill NAME' at the start")
        name_tok = self.expect_word("the skill's name")
        ops = {"and": "min", "or": "sum"}
        if self.peek().kind == "punct" and self.peek().text == "(":
            self.next()
            seen: set[str] = set()
            while True:
                key_tok = self.expect_word("'and' or 'or'")
                key = key_tok.text.lower()
                if key not in ops or key in seen:
                    what = "a repeated" if key in seen else "an unknown"
                    raise self.error(
                        f"expected 'and=' or 'or=', but got {what} option {key_tok.text!r}", key_tok
                    )
                seen.add(key)
                self.expect_punct("=", f"after {key!r}")
                val_tok = self.expect_word(f"the {key} operator")
                allowed = AND_OPS if key == "and" else OR_OPS
                if val_tok.text not in allowed:
                    raise self.error(
                        f"expected {key}= one of {', '.join(allowed)}, but got {val_tok.text!r}",
                        val_tok,
                    )
                ops[key] = val_tok.text
                tok = self.next()
                if tok.kind == "punct" and tok.text == ")":
                    break
                if tok.kind != "punct" or tok.text != ",":
                    raise self.error(
                        f"expected ',' or ')' in the skill's options, but got {_describe(tok)}", tok
                    )
        stimuli: list[Variable] = []
        responses: list[Variable] = []
        names: dict[str, str] = {}
        while self.is_keyword("stimulus") or self.is_keyword("response"):
            kind = self.next().text.lower()
            var = self.variable(kind, names)
            names[var.name] = kind
            (stimuli if kind == "stimulus" else responses).append(var)
        if not stimuli or not responses:
            tok = self.peek()
            missing = "stimulus" if not stimuli else "response"
            raise self.error(
                f"expected at least one '{missing} NAME in [LOW, HIGH]' "
                f"declaration, but got {_describe(tok)}",
                tok,
            )
        srus: list[SRU] = []
        rule_names: set[str] = set()
        while self.is_keyword("rule"):
            srus.append(self.rule(stimuli, responses, rule_names))
        tok = self.peek()
        if tok.kind != "end":
            expected = "'rule NAME: IF ...'" if srus else "'stimulus', 'response' or 'rule'"
            raise self.error(f"expected {expected}, but got {_describe(tok)}", tok)
        if not srus:
            raise self.error(
                "expected at least one 'rule NAME: IF ... THEN ...', but got none", tok
            )
        try:
            return Skill(
                name_tok.text,
                tuple(stimuli),
                tuple(responses),
                tuple(srus),
                and_op=ops["and"],
                or_op=ops["or"],
            )
        except (ValueError, TypeError) as exc:
            raise self.error(str(exc), name_tok) from None

    def variable(self, kind: str, names: dict[str, str]) -> Variable:
        name_tok = self.expect_word(f"the {kind}'s name")
        if name_tok.text in names:
            raise self.error(
                f"expected a new variable name, but {name_tok.text!r} is already "
                f"declared as a {names[name_tok.text]}",
                name_tok,
            )
        self.expect_keyword("in", f"'in [LOW, HIGH]' after {name_tok.text!r}")
        self.expect_punct("[", "to open the range")
        low = self.expect_number("the range's low end")
        self.expect_punct(",", "between the range's ends")
        high = self.expect_number("the range's high end")
        self.expect_punct("]", "to close the range")
        unit = ""
        tok = self.peek()
        if self.is_keyword("unit") and self.peek(1).kind == "string":
            self.next()
            unit = self.next().text
        elif tok.kind == "word" and tok.text.lower() not in KEYWORDS:
            unit = self.next().text
        description = ""
        if self.peek().kind == "string":
            description = self.next().text
        labels: list[tuple[str, float]] = []
        if self.is_keyword("labels"):
            self.next()
            while (
                self.peek().kind == "word"
                and self.peek(1).kind == "punct"
                and self.peek(1).text == "="
            ):
                word = self.next().text
                self.next()
                labels.append((word, self.expect_number(f"the value of label {word!r}")))
            if not labels:
                tok = self.peek()
                raise self.error(
                    f"expected labels as WORD=VALUE after 'labels', but got {_describe(tok)}", tok
                )
        try:
            return Variable(name_tok.text, low, high, unit, tuple(labels), description)
        except (ValueError, TypeError) as exc:
            raise self.error(str(exc), name_tok) from None

    def sets(
        self, variables: list[Variable], other: list[Variable], part: str, rule_tok: _Token
    ) -> tuple[Gaussian, ...]:
        by_name = {v.name: i for i, v in enumerate(variables)}
        other_names = {v.name for v in other}
        kind = "stimulus" if part == "IF" else "response"
        found: dict[int, Gaussian] = {}
        while True:
            var_tok = self.expect_word(f"a {kind} name")
            if var_tok.text not in by_name:
                if var_tok.text in other_names:
                    hint = (
                        f"{var_tok.text!r} is a {'response' if kind == 'stimulus' else 'stimulus'}"
                    )
                else:
                    hint = f"the unknown variable {var_tok.text!r}"
                raise self.error(
                    f"expected one of the {kind} names {sorted(by_name)} after "
                    f"{part}, but got {hint}",
                    var_tok,
                )
            index = by_name[var_tok.text]
            if index in found:
                raise self.error(
                    f"expected each {kind} once in a rule, but {var_tok.text!r} repeats", var_tok
                )
            self.expect_keyword("is", f"'is' after {var_tok.text!r}")
            g_tok = self.next()
            if g_tok.kind != "word" or g_tok.text != "G":
                raise self.error(
                    f"expected a set 'G(mean, sigma)', but got {_describe(g_tok)}", g_tok
                )
            self.expect_punct("(", "after 'G'")
            mean = self.expect_number("the set's mean")
            self.expect_punct(",", "between mean and sigma")
            sigma_tok = self.peek()
            sigma = self.expect_number("the set's sigma")
            self.expect_punct(")", "to close the set")
            try:
                found[index] = Gaussian(mean, sigma)
            except (ValueError, TypeError) as exc:
                raise self.error(str(exc), sigma_tok) from None
            if not self.is_keyword("and"):
                break
            self.next()
        if len(found) != len(variables):
            missing = [v.name for i, v in enumerate(variables) if i not in found]
            tok = self.peek()
            raise self.error(
                f"expected a set for every {kind} in rule {rule_tok.text!r}, but "
                f"{missing} are missing before {_describe(tok)}",
                tok,
            )
        return tuple(found[i] for i in range(len(variables)))

    def rule(self, stimuli: list[Variable], responses: list[Variable], names: set[str]) -> SRU:
        self.next()  # 'rule'
        name_tok = self.expect_word("the rule's name")
        if name_tok.text in names:
            raise self.error(f"expected a new rule name, but {name_tok.text!r} repeats", name_tok)
        names.add(name_tok.text)
        self.expect_punct(":", f"after the rule name {name_tok.text!r}")
        self.expect_keyword("if", "'IF'")
        premise = self.sets(stimuli, responses, "IF", name_tok)
        self.expect_keyword("then", "'AND' or 'THEN'")
        consequent = self.sets(responses, stimuli, "THEN", name_tok)
        try:
            return SRU(premise, consequent, name_tok.text)
        except (ValueError, TypeError) as exc:
            raise self.error(str(exc), name_tok) from None


def parse_skill(text: str) -> Skill:
    """Read ``.rules`` text (see the module docstring for the syntax).

    Parameters
    ----------
    text : str

    Returns
    -------
    Skill

    Raises
    ------
    RuleSyntaxError
        For any malformed text, with line, column and the offending line; the message
        names what was expected and what came.

    Examples
    --------
    >>> sk = parse_skill('''
    ... skill demo
    ... stimulus x in [0, 1]
    ... response y in [-1, 1] "the output"
    ... rule r1: IF x is G(0.5, 0.2) THEN y is G(1, 0.1)   # a comment
    ... ''')
    >>> sk.srus[0].premise
    (Gaussian(0.5, 0.2),)
    >>> parse_skill(str(sk)) == sk
    True
    """
    if not isinstance(text, str):
        raise TypeError(f"parse_skill: expected rule text as str, but got {type(text).__name__}")
    return _Parser(text).skill()
