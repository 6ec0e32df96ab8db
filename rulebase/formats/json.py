"""The ``.json`` skill file: ``{"format": "fuzzy-skills.skill", "version": 1, ...}``.

Variables are objects (name, range, unit, labels, description), sets are ``[mean, sigma]``
pairs.  ``json.dumps`` writes floats with ``repr``, so ``loads(dumps(skill)) == skill``
exactly.  Loading validates the document: a foreign document, another version, a missing
key or a value of the wrong type is a :class:`~rulebase.errors.FormatError` naming the
place (``srus[2].premise[0]``).

The reader is bounded: a document nested deeper than :data:`MAX_DEPTH` (a skill document
is 4 deep) is refused before it is decoded, and every number must be finite as a float
(``NaN``, ``Infinity``, ``1e999`` and integers beyond the float range are refused), each a
:class:`~rulebase.errors.FormatError` with the line and column.
"""

from __future__ import annotations

import json
import math
import re
from typing import Any

from ..errors import FormatError
from ..sets import Gaussian, Variable
from ..skill import SRU, Skill

__all__ = [
    "FORMAT",
    "MAX_DEPTH",
    "VERSION",
    "dumps",
    "from_document",
    "loads",
    "to_document",
    "variable_from_json",
    "variable_to_json",
]

FORMAT = "fuzzy-skills.skill"
VERSION = 1
MAX_DEPTH = 32
"""The deepest nesting of arrays and objects :func:`loads` decodes."""

_BRACKETS = re.compile(r'"(?:[^"\\]|\\.)*"|[\[{\]}]')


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


def to_document(skill: Skill) -> dict[str, Any]:
    """The skill as a JSON-ready ``dict`` (format ``fuzzy-skills.skill``, version 1).

    Sets are ``[mean, sigma]`` pairs; ``json.dumps`` writes floats with ``repr``, so the
    round trip through :func:`from_document` is exact.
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
    try:
        out = float(value)
    except OverflowError:
        out = math.inf
    if not math.isfinite(out):
        raise FormatError(f"{where}: expected a finite number, but got {str(value)[:40]}")
    return out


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


def from_document(obj: Any) -> Skill:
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


def _position(text: str, index: int) -> str:
    line = text.count("\n", 0, index) + 1
    return f"line {line}, column {index - (text.rfind(chr(10), 0, index) + 1) + 1}"


def _check_depth(text: str) -> None:
    depth = 0
    for m in _BRACKETS.finditer(text):
        c = m.group()
        if c in "[{":
            depth += 1
            if depth > MAX_DEPTH:
                raise FormatError(
                    f"expected JSON nested at most {MAX_DEPTH} deep, but got deeper nesting "
                    f"at {_position(text, m.start())}"
                )
        elif c in "]}":
            depth -= 1


class _NotFinite(Exception):
    def __init__(self, literal: str) -> None:
        self.literal = literal


def _finite_float(literal: str) -> float:
    value = float(literal)
    if not math.isfinite(value):
        raise _NotFinite(literal)
    return value


def _finite_int(literal: str) -> int:
    if not math.isfinite(float(literal)):  # float() of a digit string overflows to inf
        raise _NotFinite(literal)
    return int(literal)


def _constant(literal: str) -> float:
    raise _NotFinite(literal)


def loads(text: str) -> Skill:
    """Read a ``.json`` skill file's text.

    Raises
    ------
    FormatError
        Malformed JSON, nesting deeper than :data:`MAX_DEPTH` or a number that is not
        finite as a float (each with line and column), or a document
        :func:`from_document` rejects.
    """
    _check_depth(text)
    try:
        obj = json.loads(
            text, parse_float=_finite_float, parse_int=_finite_int, parse_constant=_constant
        )
    except _NotFinite as exc:
        index = text.find(exc.literal)
        raise FormatError(
            f"expected a finite number (within +-1.8e308; no NaN or Infinity), but got "
            f"{exc.literal[:40]} at {_position(text, max(index, 0))}"
        ) from None
    except json.JSONDecodeError as exc:
        raise FormatError(
            f"expected a complete JSON document, but it is truncated or malformed at line "
            f"{exc.lineno}, column {exc.colno}: {exc.msg}"
        ) from None
    return from_document(obj)


def dumps(skill: Skill) -> str:
    """The skill as ``.json`` text (:func:`to_document`, indented by one space)."""
    return json.dumps(to_document(skill), indent=1, allow_nan=False) + "\n"
