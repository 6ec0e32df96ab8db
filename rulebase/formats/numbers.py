"""What counts as a number in the project's text formats (``.rules``, ``.fll``, CSV).

A number is an optional sign, ASCII decimal digits with an optional point and an optional
exponent: ``0.1``, ``-3``, ``.5``, ``1e-300``.  Python's :func:`float` accepts more --
Arabic-Indic and fullwidth digits, underscores (``1_000``), ``nan``, ``inf`` and
``infinity`` -- and none of those is a number here; neither is complex-looking text
(``1+2j``).
"""

from __future__ import annotations

import math
import re

__all__ = ["NUMBER", "parse_number"]

NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?", re.ASCII)
"""The pattern of a number (match it whole, with ``fullmatch``)."""


def parse_number(text: str) -> float | None:
    """The finite float that ``text`` spells, or None if it is not a number here.

    ``text`` is taken as it is (no surrounding space is stripped).  A number whose value
    overflows a float (``1e999``) is not finite and gives None.

    Examples
    --------
    >>> parse_number("-1.5e3"), parse_number("\\uff11"), parse_number("1_0"), parse_number("inf")
    (-1500.0, None, None, None)
    """
    if not NUMBER.fullmatch(text):
        return None
    value = float(text)
    return value if math.isfinite(value) else None
