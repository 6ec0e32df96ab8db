"""Fuzzy sets and linguistic variables: small immutable values."""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import numpy as np

from .inference import Z_MAX
from .types import FloatArray
from .validation import as_finite_float, as_real_array

__all__ = ["MEAN_MAX", "SIGMA_MAX", "SIGMA_MIN", "Gaussian", "Variable"]

#: Smallest width of a set: ``1 / sigma`` and ``1 / sigma**2`` stay finite (at most 1e300).
SIGMA_MIN = 1e-150
#: Largest width of a set: a consequent's ``|c| * sigma`` stays at most 1e300.
SIGMA_MAX = 1e150
#: Largest ``|mean|`` of a set: a consequent's ``|c| * sigma`` stays at most 1e300.
MEAN_MAX = 1e150
_SIGMA_RANGE = "[1e-150, 1e150]"
_MEAN_RANGE = "[-1e150, 1e150]"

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
        Centre, in the variable's physical units, in ``[-1e150, 1e150]`` (``MEAN_MAX``).
    sigma : float
        Width, in ``[1e-150, 1e150]`` (``SIGMA_MIN``, ``SIGMA_MAX``).

    Notes
    -----
    The bounds hold wherever a skill is made (rule text, JSON, FLL, learning, refinement all
    build their sets here) and keep every intermediate of inference finite for every finite
    input (:mod:`rulebase.inference`): ``1 / sigma <= 1e150``, so ``(x - m) / sigma`` is never
    ``0 * inf``; the distance is clipped at ``Z_MAX = 1e150`` before squaring, so a log
    firing strength is at least ``-n_stimuli * 1e300``; a consequent's ``|c| * sigma <= 1e300``,
    so the centre of area's numerator stays finite for fewer than ``1e8`` SRUs, and its
    denominator is at least ``SIGMA_MIN`` (the most activated SRU has weight 1).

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
        mean = as_finite_float(self.mean, "Gaussian mean")
        if not abs(mean) <= MEAN_MAX:
            raise ValueError(
                f"Gaussian mean: expected a number in {_MEAN_RANGE}, "
                f"but got {mean!r}"
            )
        object.__setattr__(self, "mean", mean)
        sigma = as_finite_float(self.sigma, "Gaussian sigma")
        if sigma <= 0.0:
            raise ValueError(f"Gaussian sigma: expected a number > 0, but got {sigma!r}")
        if not SIGMA_MIN <= sigma <= SIGMA_MAX:
            raise ValueError(
                f"Gaussian sigma: expected a number in {_SIGMA_RANGE}, "
                f"but got {sigma!r}"
            )
        object.__setattr__(self, "sigma", sigma)

    def _distance(self, x: Any) -> FloatArray:
        """``|x - mean| / sigma`` clipped at ``Z_MAX`` (NaN passes through)."""
        with np.errstate(over="ignore"):
            z = np.abs(as_real_array(x, "Gaussian x") - self.mean) / self.sigma
        return np.minimum(z, Z_MAX)

    def __call__(self, x: Any) -> FloatArray:
        """Membership of ``x`` (any shape; NaN passes through; complex raises ``TypeError``)."""
        z = self._distance(x)
        return np.exp(-z * z)

    def log_membership(self, x: Any) -> FloatArray:
        """``log mu(x) = -((x - mean) / sigma) ** 2``, finite for every finite ``x``.

        The distance is clipped at ``Z_MAX = 1e150`` first, so the result is at least ``-1e300``.
        """
        z = self._distance(x)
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
        The variable's range, ``low < high``, with a finite span ``high - low``.  Learning
        and the resolution tree work in the normalised coordinate ``(x - low) / (high - low)``.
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
        if not math.isfinite(high - low):
            raise ValueError(
                f"Variable {self.name!r}: expected a range whose span high - low is finite, "
                f"but got low={low!r}, high={high!r}"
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
