"""Reading demonstrations (stimulus and response columns) from CSV or NPZ files.

A CSV file (UTF-8, with or without a byte order mark) has one header line of column
names and one sample per line; an NPZ file holds one 1-D array per column name
(``np.savez(path, right=..., left=..., ...)``).  Nothing is evaluated or unpickled: CSV
cells are numbers in ASCII digits (:mod:`rulebase.formats.numbers`; surrounding spaces
are allowed), NPZ files are read with ``allow_pickle=False``.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .errors import FormatError, UnknownVariableError
from .formats.numbers import NUMBER, parse_number
from .types import FloatArray

__all__ = ["load_demonstrations", "read_columns"]


def _names(spec: Any, what: str) -> list[str]:
    if isinstance(spec, str):
        spec = [s.strip() for s in spec.split(",") if s.strip()]
    try:
        out = [str(getattr(s, "name", s)) for s in spec]
    except TypeError:
        raise TypeError(f"{what}: expected a sequence of column names, but got {spec!r}") from None
    if not out:
        raise ValueError(f"{what}: expected at least one column name, but got none")
    return out


def read_columns(path: str | os.PathLike[str]) -> dict[str, FloatArray]:
    """All columns of a CSV (with a header) or NPZ file, as float arrays of equal length.

    Parameters
    ----------
    path : str or path-like
        ``*.csv`` or ``*.npz``.

    Returns
    -------
    dict of str to ndarray of shape (n_samples,)

    Raises
    ------
    ValueError
        A non-numeric CSV cell (naming its line and column), a row of the wrong length,
        columns of unequal length, or an unknown suffix.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".csv":
        return _read_csv(p)
    if suffix == ".npz":
        return _read_npz(p)
    raise ValueError(f"demonstrations {str(p)!r}: expected a .csv or .npz file, but got "
                     f"suffix {p.suffix!r}")


def _read_csv(p: Path) -> dict[str, FloatArray]:
    with p.open(newline="", encoding="utf-8-sig") as fh:  # a leading BOM is dropped
        reader = csv.reader(fh)
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise FormatError(f"demonstrations {str(p)!r}: expected a header line of column names, "
                              "but got an empty file") from None
        dup = sorted({h for h in header if header.count(h) > 1})
        if dup or not all(header):
            raise FormatError(f"demonstrations {str(p)!r}: expected distinct, non-empty column "
                              f"names in the header, but got {header!r}")
        rows: list[list[float]] = []
        for row in reader:
            line = reader.line_num
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != len(header):
                raise ValueError(f"demonstrations {str(p)!r} line {line}: expected {len(header)} "
                                 f"cells, but got {len(row)}")
            vals = []
            for j, (name, cell) in enumerate(zip(header, row, strict=True), start=1):
                v = parse_number(cell.strip())
                if v is None:
                    what = "a finite number" if NUMBER.fullmatch(cell.strip()) else "a number"
                    raise FormatError(f"demonstrations {str(p)!r} line {line}, column {name!r}: "
                                      f"expected {what}, but got {cell!r:.60} (cell {j}; numbers "
                                      "are written in ASCII digits, such as 0.25 or -1e-3)")
                vals.append(v)
            rows.append(vals)
    data = np.array(rows, dtype=np.float64).reshape(len(rows), len(header))
    return {h: np.ascontiguousarray(data[:, j]) for j, h in enumerate(header)}


def _read_npz(p: Path) -> dict[str, FloatArray]:
    try:
        npz = np.load(p, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise FormatError(f"demonstrations {str(p)!r}: expected an NPZ archive, "
                          f"but got: {exc}") from None
    out: dict[str, FloatArray] = {}
    with npz:
        for name in npz.files:
            a = npz[name]
            if a.ndim != 1 or not np.issubdtype(a.dtype, np.number):
                raise ValueError(f"demonstrations {str(p)!r} array {name!r}: expected a 1-D "
                                 f"numeric column, but got dtype {a.dtype} and shape {a.shape}")
            out[name] = np.asarray(a, dtype=np.float64)
    lengths = {k: v.shape[0] for k, v in out.items()}
    if len(set(lengths.values())) > 1:
        raise ValueError(f"demonstrations {str(p)!r}: expected columns of equal length, "
                         f"but got {lengths}")
    for name, a in out.items():
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise ValueError(f"demonstrations {str(p)!r} array {name!r}: expected finite values, "
                             f"but got {float(a[bad[0]])!r} at row {int(bad[0])}")
    return out


def load_demonstrations(path: str | os.PathLike[str], stimuli: Sequence[Any] | str,
                        responses: Sequence[Any] | str
                        ) -> tuple[FloatArray, FloatArray, tuple[str, ...], tuple[str, ...]]:
    """Demonstrations as arrays for :meth:`rulebase.SkillLearner.fit`.

    Parameters
    ----------
    path : str or path-like
        A CSV file with a header, or an NPZ file of 1-D columns.
    stimuli, responses : sequence of str (or of Variable), or a comma-separated str
        The columns to use, in order.

    Returns
    -------
    X : ndarray of shape (n_samples, n_stimuli)
    Y : ndarray of shape (n_samples, n_responses)
    stimulus_names, response_names : tuple of str

    Raises
    ------
    UnknownVariableError
        A name that is not a column of the file (the message lists the known ones).
    ValueError
        A non-numeric cell (with its line and column) or another malformed file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "demo.csv").write_text("a,b,y\\n0,1,2\\n3,4,5\\n")
    >>> X, Y, s, r = load_demonstrations(d / "demo.csv", ["a", "b"], ["y"])
    >>> X.shape, Y.tolist(), s
    ((2, 2), [[2.0], [5.0]], ('a', 'b'))
    """
    snames = _names(stimuli, "stimuli")
    rnames = _names(responses, "responses")
    both = snames + rnames
    dup = sorted({n for n in both if both.count(n) > 1})
    if dup:
        raise ValueError(f"load_demonstrations: expected each column once, but {dup} repeat")
    cols = read_columns(path)
    unknown = [n for n in both if n not in cols]
    if unknown:
        raise UnknownVariableError(f"demonstrations {str(path)!r}: expected columns among "
                                   f"{list(cols)}, but got unknown {unknown}")
    n = len(next(iter(cols.values()))) if cols else 0
    X = np.stack([cols[c] for c in snames], axis=1) if n else np.empty((0, len(snames)))
    Y = np.stack([cols[c] for c in rnames], axis=1) if n else np.empty((0, len(rnames)))
    return np.ascontiguousarray(X), np.ascontiguousarray(Y), tuple(snames), tuple(rnames)
