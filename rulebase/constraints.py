"""Parameters checked against a declared table, in the manner of scikit-learn's
``_parameter_constraints``.

A class (or a function) declares, per parameter, the values it accepts; :func:`validate`
checks them all with one message form, ``"<where> <name>: expected <what>, but got <value>"``,
and returns them converted (``int``, ``float``, ``bool``, ``tuple``)::

    TABLE = {"n_accept": Interval(int, 1, None), "alpha": Interval(float, 0, 1),
             "premise_step": Options("plain", "natural"), "firing": [None, Interval(float, 0, 1)]}
    validate(params, TABLE, "SOSParams")          # a frozen dataclass: fields set in place
    kw = validate({"seed": seed}, {"seed": Interval(int, 0, None)})   # keyword arguments

A list in the table accepts a value that any of its entries accepts; ``None`` in it accepts
None.  The error is :class:`ParameterError` (of :mod:`rulebase.errors`, re-exported here),
a ``ValueError`` and a ``TypeError`` at once, so callers that catch either keep working.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ParameterError

__all__ = ["Boolean", "Custom", "Interval", "Options", "ParameterError", "Tuple", "describe",
           "validate"]


class _Reject(Exception):
    """Raised by a constraint that does not accept a value."""


_CLOSED = ("both", "left", "right", "neither")


def _num(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else repr(float(v))


@dataclass(frozen=True, slots=True)
class Interval:
    """A number in a range.

    Parameters
    ----------
    kind : {int, float}
        ``int``: an integer (``bool`` excluded), returned as ``int``.  ``float``: a real
        number (``bool`` excluded), finite unless ``inf``, returned as ``float``.
    low, high : float or None
        The bounds; None is unbounded.
    closed : {"both", "left", "right", "neither"}
        Which bounds belong to the range.
    inf : bool
        Also accept ``+inf`` (described as ``"(or inf)"``).
    text : str, optional
        The description in messages, instead of the generated one.
    """

    kind: type
    low: float | None = None
    high: float | None = None
    closed: str = "both"
    inf: bool = False
    text: str | None = None

    def __post_init__(self) -> None:
        if self.kind not in (int, float):
            raise ValueError(f"Interval kind: expected int or float, but got {self.kind!r}")
        if self.closed not in _CLOSED:
            raise ValueError(f"Interval closed: expected one of {_CLOSED}, "
                             f"but got {self.closed!r}")

    def describe(self) -> str:
        if self.text is not None:
            return self.text
        what = "an integer" if self.kind is int else "a number"
        lo_in = self.closed in ("both", "left")
        hi_in = self.closed in ("both", "right")
        lo, hi = self.low, self.high
        if lo is not None and hi is not None:
            out = f"{what} in {'[' if lo_in else '('}{_num(lo)}, {_num(hi)}{']' if hi_in else ')'}"
        elif lo is not None:
            out = f"{what} {'>=' if lo_in else '>'} {_num(lo)}"
        elif hi is not None:
            out = f"{what} {'<=' if hi_in else '<'} {_num(hi)}"
        else:
            out = "an integer" if self.kind is int else "a finite number"
        return out + (" (or inf)" if self.inf else "")

    def convert(self, value: Any) -> Any:
        if self.kind is int:
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise _Reject
            v: Any = int(value)
        else:
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float,
                                                                           np.number)):
                raise _Reject
            v = float(value)
            if math.isnan(v) or (math.isinf(v) and not (self.inf and v > 0)):
                raise _Reject
        if self.low is not None and (v < self.low or (v == self.low and self.closed in (
                "right", "neither"))):
            raise _Reject
        if self.high is not None and (v > self.high or (v == self.high and self.closed in (
                "left", "neither"))):
            raise _Reject
        return v


@dataclass(frozen=True, slots=True, init=False)
class Options:
    """One of a few values (compared with ``==``), e.g. ``Options("plain", "natural")``.

    ``text`` overrides the description (default ``"'a' or 'b'"``, or ``"one of (...)"`` for
    more than two).
    """

    values: tuple[Any, ...]
    text: str | None

    def __init__(self, *values: Any, text: str | None = None) -> None:
        object.__setattr__(self, "values", tuple(values))
        object.__setattr__(self, "text", text)

    def describe(self) -> str:
        if self.text is not None:
            return self.text
        if len(self.values) == 2:
            return f"{self.values[0]!r} or {self.values[1]!r}"
        return f"one of {self.values!r}"

    def convert(self, value: Any) -> Any:
        try:
            if any(value == v and type(value) is type(v) for v in self.values):
                return value
        except (TypeError, ValueError):  # arrays and the like
            pass
        raise _Reject


@dataclass(frozen=True, slots=True)
class Boolean:
    """A ``bool`` (or ``numpy.bool_``), returned as ``bool``."""

    def describe(self) -> str:
        return "a bool"

    def convert(self, value: Any) -> Any:
        if not isinstance(value, (bool, np.bool_)):
            raise _Reject
        return bool(value)


@dataclass(frozen=True, slots=True)
class Tuple:
    """A non-empty sequence (not a string) whose items all meet ``item``, returned as a tuple.

    ``text`` overrides the description (default ``"a non-empty sequence of ..."``).
    """

    item: Any
    text: str | None = None

    def describe(self) -> str:
        return self.text if self.text is not None else \
            f"a non-empty sequence of {describe(self.item)}"

    def convert(self, value: Any) -> Any:
        if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) == 0:
            raise _Reject
        return tuple(_convert(self.item, v) for v in value)


@dataclass(frozen=True, slots=True)
class Custom:
    """A check of its own: ``check(value, label) -> converted``, raising its own errors
    (``label`` is ``"<where> <name>"`` for the message)."""

    check: Callable[[Any, str], Any]


def describe(constraint: Any) -> str:
    """The ``expected ...`` text of a constraint (or a list of them)."""
    if constraint is None:
        return "None"
    if isinstance(constraint, list):
        return " or ".join(describe(c) for c in constraint)
    return constraint.describe()


def _convert(constraint: Any, value: Any) -> Any:
    if constraint is None:
        if value is None:
            return None
        raise _Reject
    if isinstance(constraint, list):
        for c in constraint:
            try:
                return _convert(c, value)
            except _Reject:
                continue
        raise _Reject
    return constraint.convert(value)


def check(value: Any, constraint: Any, label: str) -> Any:
    """``value`` converted if ``constraint`` accepts it, else :class:`ParameterError` with the
    message ``"<label>: expected <what>, but got <value!r>"``."""
    if isinstance(constraint, Custom):
        return constraint.check(value, label)
    try:
        return _convert(constraint, value)
    except _Reject:
        raise ParameterError(f"{label}: expected {describe(constraint)}, "
                             f"but got {value!r}") from None


def validate(obj: Any, table: Mapping[str, Any], where: str = "") -> dict[str, Any]:
    """Check the parameters named in ``table``; return them converted.

    Parameters
    ----------
    obj : object or mapping
        A mapping of keyword arguments, or an object (e.g. a frozen dataclass in its
        ``__post_init__``) whose attributes are checked and then set to the converted values
        (with ``object.__setattr__``, so frozen dataclasses work).
    table : mapping of str to constraint
        Per parameter: an :class:`Interval`, :class:`Options`, :class:`Boolean`,
        :class:`Tuple`, :class:`Custom`, None (only None), or a list of these (any of them).
    where : str
        Prefix of the messages (the class name); ``""`` names the parameter alone.

    Returns
    -------
    dict
        Each parameter of ``table``, converted.

    Raises
    ------
    ParameterError
        At the first parameter (in table order) that its constraint rejects.

    Examples
    --------
    >>> validate({"n": 3, "rate": 1}, {"n": Interval(int, 1, None), "rate": Interval(float, 0, 1)})
    {'n': 3, 'rate': 1.0}
    >>> validate({"n": 0}, {"n": Interval(int, 1, None)}, "Params")
    Traceback (most recent call last):
    ...
    rulebase.errors.ParameterError: Params n: expected an integer >= 1, but got 0
    """
    is_map = isinstance(obj, Mapping)
    out = {}
    for name, constraint in table.items():
        value = obj[name] if is_map else getattr(obj, name)
        out[name] = check(value, constraint, f"{where} {name}" if where else name)
        if not is_map:
            object.__setattr__(obj, name, out[name])
    return out
