"""Checks done once at the public boundary, with messages that name what came."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .types import FloatArray

__all__ = ["as_finite_float", "as_matrix", "as_real_array"]


def as_finite_float(value: Any, what: str) -> float:
    """Return ``value`` as a finite Python float or raise ``ValueError``/``TypeError``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{what}: expected a real number, but got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"{what}: expected a finite number, but got {out!r}")
    return out


def as_real_array(X: Any, what: str) -> FloatArray:
    """Return ``X`` as a float64 array, or raise ``TypeError`` for complex or non-numeric input.

    numpy would cut a complex value to its real part (with a warning); here it is refused.
    NaN and infinities pass through.
    """
    try:
        arr = np.asarray(X)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"{what}: expected an array of real numbers, but got {type(X).__name__}: {exc}"
        ) from None
    if arr.dtype.kind == "c":
        raise TypeError(f"{what}: expected real numbers, but got complex values ({arr.dtype})")
    try:
        return np.asarray(arr, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"{what}: expected an array of real numbers, but got {type(X).__name__}: {exc}"
        ) from None


def as_matrix(X: Any, n_columns: int, what: str = "X") -> tuple[FloatArray, bool]:
    """Return ``X`` as a C-contiguous float64 ``(n, n_columns)`` array.

    A 1-D input of length ``n_columns`` is one sample; the flag says so.  Raises
    ``TypeError`` for complex or non-numeric input and ``ValueError`` for other shapes and for
    NaN or infinite entries, naming the first offending row and column.
    """
    arr = as_real_array(X, what)
    single = arr.ndim == 1
    if single:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or arr.shape[1] != n_columns:
        shape = f"(n_samples, {n_columns}) or ({n_columns},)"
        raise ValueError(f"{what}: expected shape {shape}, but got {np.shape(X)}")
    if not np.isfinite(arr).all():
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(
            f"{what}: expected finite values, but got {float(arr[bad[0], bad[1]])!r} "
            f"at row {bad[0]}, column {bad[1]}"
        )
    return np.ascontiguousarray(arr), single
