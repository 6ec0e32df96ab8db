"""Array aliases used across the project, and :func:`clip`, ``numpy.clip`` without its
Python wrappers (for small arrays on hot paths)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["FloatArray", "IntArray", "clip"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: ``clip(a, low, high[, out=...])``: the ufunc that ``numpy.clip(a, low, high)`` calls for an
#: array ``a`` with both bounds given, so the same values (signed zeros and NaN included),
#: without ``numpy.clip``'s argument handling (some 8 us a call, most of a small array's
#: clip).  ``numpy.clip`` itself where numpy does not expose the ufunc.
clip = getattr(getattr(getattr(np, "_core", None), "umath", None), "clip", None) or np.clip
