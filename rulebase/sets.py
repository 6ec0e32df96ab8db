"""Fuzzy sets and linguistic variables: small immutable values."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._validation import as_finite_float
from .types import FloatArray

__all__ = ["Gaussian", "Variable"]

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
SQRT_PI = math.sqrt(math.pi)


@dataclass(frozen=True, slots=True)
class Gaussian:
    """A Gaussian fuzzy set ``mu(x) = exp(-((x - mean) / sigma) ** 2)``.

    FALCON's membership function (Lin & Lee).  Note the missing factor 2: fuzzylite and
    scikit-fuzzy write ``exp(-(x - m)**2 / (2 s**2))``, whose ``s`` is ``sigma / sqrt(2)``.

    Parameters
    ----------
    mean : float
        Centre, in the variable's physical units.
    sigma : float
        Width, finite and > 0.

    Examples
    --------
    >>> g = Gaussian(0.0, 2.0)
    >>> float(g(2.0))  # exp(-1)
    0.36787944117144233
    >>> g.area  # sqrt(pi) * sigma
    3.5449077018110318
    """

    mean: float
    sigma: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean", as_finite_float(self.mean, "Gaussian mean"))
        sigma = as_finite_float(self.sigma, "Gaussian sigma")
        if sigma <= 0.0:
            raise ValueError(f"Gaussian sigma: expected a number > 0, but got {sigma!r}")
        object.__setattr__(self, "sigma", sigma)

    def __call__(self, x: Any) -> FloatArray:
        """Membership of ``x`` (any shape; NaN passes through)."""
        z = (np.asarray(x, dtype=np.float64) - self.mean) / self.sigma
        return np.exp(-z * z)

    def log_membership(self, x: Any) -> FloatArray:
        """``log mu(x) = -((x - mean) / sigma) ** 2``, finite for every finite ``x``."""
        z = (np.asarray(x, dtype=np.float64) - self.mean) / self.sigma
        return -z * z

    @property
    def area(self) -> float:
        """Area under the membership function, ``sqrt(pi) * sigma``."""
        return SQRT_PI * self.sigma

    def __repr__(self) -> str:
        return f"Gaussian({self.mean!r}, {self.sigma!r})"


@dataclass(frozen=True, slots=True)
class Variable:
    """A stimulus or response: name, physical range, unit, and reference labels.

    Parameters
    ----------
    name : str
        An identifier (letters, digits, underscores; not starting with a digit).
    low, high : float
        The variable's range, ``low < high``.  Learning and the resolution tree work in
        the normalised coordinate ``(x - low) / (high - low)``.
    unit : str
        Unit for display (``"m"``, ``"deg"``, ``"rad/s"``); may be empty.
    labels : tuple of (str, float)
        Reference terms for reading a set in words, as ``(word, value)`` pairs sorted by
        value, e.g. ``(("near", 0.3), ("far", 2.0))``.  Words are single tokens
        (hyphens allowed).  Empty: the reading uses ``low``/``medium``/``high``.
    description : str
        A phrase naming what the variable is ("the right wall"), used in readings.

    Examples
    --------
    >>> v = Variable("right", 0.0, 4.0, "m", (("near", 0.3), ("far", 2.0)))
    >>> v.normalise(1.0)
    0.25
    """

    name: str
    low: float
    high: float
    unit: str = ""
    labels: tuple[tuple[str, float], ...] = ()
    description: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME.match(self.name):
            raise ValueError(
                f"Variable name: expected an identifier such as 'right_wall', but got {self.name!r}"
            )
        low = as_finite_float(self.low, f"Variable {self.name!r} low")
        high = as_finite_float(self.high, f"Variable {self.name!r} high")
        if not low < high:
            raise ValueError(
                f"Variable {self.name!r}: expected low < high, but got low={low!r}, high={high!r}"
            )
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)
        if not isinstance(self.unit, str) or any(c in self.unit for c in '\n"[]'):
            raise ValueError(
                f"Variable {self.name!r} unit: expected a short string without quotes, "
                f"brackets or newlines, but got {self.unit!r}"
            )
        if not isinstance(self.description, str) or any(c in self.description for c in '\n"'):
            raise ValueError(
                f"Variable {self.name!r} description: expected one line without double quotes, "
                f"but got {self.description!r}"
            )
        labels = []
        for item in self.labels:
            try:
                word, value = item
            except (TypeError, ValueError):
                raise ValueError(
                    f"Variable {self.name!r} labels: expected (word, value) pairs, but got {item!r}"
                ) from None
            if not isinstance(word, str) or not re.match(r"^[A-Za-z][A-Za-z0-9_-]*$", word):
                raise ValueError(
                    f"Variable {self.name!r} label: expected a single word, but got {word!r}"
                )
            labels.append((word, as_finite_float(value, f"Variable {self.name!r} label {word!r}")))
        if [v for _, v in labels] != sorted(v for _, v in labels):
            raise ValueError(
                f"Variable {self.name!r} labels: expected values in increasing order, "
                f"but got {labels!r}"
            )
        if len({w for w, _ in labels}) != len(labels):
            raise ValueError(
                f"Variable {self.name!r} labels: expected unique words, but got {labels!r}"
            )
        object.__setattr__(self, "labels", tuple(labels))

    @property
    def span(self) -> float:
        """``high - low``."""
        return self.high - self.low

    def normalise(self, x: Any) -> Any:
        """Map physical values to ``[0, 1]`` over the range (no clipping)."""
        out = (np.asarray(x, dtype=np.float64) - self.low) / self.span
        return float(out) if out.ndim == 0 else out

    def denormalise(self, u: Any) -> Any:
        """Inverse of :meth:`normalise`."""
        out = self.low + np.asarray(u, dtype=np.float64) * self.span
        return float(out) if out.ndim == 0 else out

    def __repr__(self) -> str:
        parts = [repr(self.name), repr(self.low), repr(self.high)]
        if self.unit or self.labels or self.description:
            parts.append(repr(self.unit))
        if self.labels or self.description:
            parts.append(repr(self.labels))
        if self.description:
            parts.append(repr(self.description))
        return f"Variable({', '.join(parts)})"
