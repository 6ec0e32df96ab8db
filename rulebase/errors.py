"""The project's error types.

One small hierarchy, each subclassing the built-in a caller would expect, so that
``except ValueError`` keeps working.  Messages read "expected X, but got Y" and quote
the offending value or text.
"""

from __future__ import annotations

__all__ = [
    "FormatError",
    "NotFittedError",
    "ParameterError",
    "RuleSyntaxError",
    "UnknownVariableError",
]


class ParameterError(ValueError, TypeError):
    """A parameter outside its declared constraint (of the wrong type or out of range); a
    ``ValueError`` and a ``TypeError`` at once, so callers that catch either keep working
    (:mod:`rulebase.constraints` raises it)."""


class RuleSyntaxError(ValueError):
    """Malformed rule text, with the 1-based line and column where it went wrong.

    Parameters
    ----------
    message : str
        What was expected and what came.
    line, column : int
        1-based position of the offending text.
    text : str
        The offending line (or token).
    """

    def __init__(self, message: str, line: int = 0, column: int = 0, text: str = "") -> None:
        self.msg = message
        self.line = line
        self.column = column
        self.text = text
        where = f"line {line}, column {column}: " if line else ""
        shown = f"\n    {text}\n    {' ' * max(column - 1, 0)}^" if text else ""
        super().__init__(f"{where}{message}{shown}")

    def __reduce__(self):  # keep the fields through pickling (process pools)
        return (type(self), (self.msg, self.line, self.column, self.text))


class FormatError(ValueError):
    """A file that is truncated, foreign, of another version, or fails validation."""


class UnknownVariableError(KeyError):
    """A variable name that the skill does not declare."""

    def __str__(self) -> str:  # KeyError quotes its argument; keep the message readable
        return str(self.args[0]) if self.args else ""


class NotFittedError(ValueError, AttributeError):
    """An estimator used before ``fit``."""
