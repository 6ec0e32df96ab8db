"""Reading demonstrations (stimulus and response columns) from CSV or NPZ files.

A CSV file (UTF-8, with or without a byte order mark) has one header line of column
names and one sample per line; an NPZ file holds one 1-D array per column name
(``np.savez(path, right=..., left=..., ...)``).  Nothing is evaluated or unpickled: CSV
cells are numbers in ASCII digits (:mod:`rulebase.formats.numbers`; surrounding spaces
are allowed).  An NPZ file is read member by member through :mod:`zipfile` and
:mod:`numpy.lib.format`: each member's header is checked (a 1-D integer or float array, its
data exactly the bytes the shape declares) before its data is read, object arrays are
refused without unpickling, and an archive may declare at most :data:`MAX_NPZ_BYTES`.
"""

from __future__ import annotations

import csv
import os
import tokenize
import warnings
import zipfile
import zlib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .errors import FormatError, UnknownVariableError
from .formats.numbers import NUMBER, parse_number
from .types import FloatArray

__all__ = ["MAX_NPZ_BYTES", "load_demonstrations", "read_columns"]

MAX_NPZ_BYTES = 1 << 30
"""The most bytes of arrays an NPZ archive may declare (1 GiB, 134 million float64 values)."""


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
    FormatError
        Any malformed file, naming it and what was expected: text that is not UTF-8 or
        not CSV, a cell that is not a finite number (with its line and column), a row of
        the wrong length; an archive that is not numpy's NPZ, a member that is not a 1-D
        integer or float array of the size its header declares, non-finite values, no
        columns; columns of unequal length.
    ValueError
        An unknown suffix.
    OSError
        The file cannot be opened.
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
    where = f"demonstrations {str(p)!r}"
    try:
        with p.open(newline="", encoding="utf-8-sig") as fh:  # a leading BOM is dropped
            return _csv_columns(csv.reader(fh), where)
    except UnicodeDecodeError as exc:
        raise FormatError(f"{where}: expected UTF-8 text, but got {exc.reason} "
                          f"(byte {exc.start} of a decoded block)") from None


def _csv_columns(reader: Any, where: str) -> dict[str, FloatArray]:
    try:
        try:
            header = [h.strip() for h in next(reader)]
        except StopIteration:
            raise FormatError(f"{where}: expected a header line of column names, "
                              "but got an empty file") from None
        dup = sorted({h for h in header if header.count(h) > 1})
        if dup or not all(header):
            raise FormatError(f"{where}: expected distinct, non-empty column "
                              f"names in the header, but got {header!r:.200}")
        rows: list[list[float]] = []
        for row in reader:
            line = reader.line_num
            if not row or all(not c.strip() for c in row):
                continue
            if len(row) != len(header):
                raise FormatError(f"{where} line {line}: expected {len(header)} "
                                  f"cells, but got {len(row)}")
            vals = []
            for j, (name, cell) in enumerate(zip(header, row, strict=True), start=1):
                v = parse_number(cell.strip())
                if v is None:
                    what = "a finite number" if NUMBER.fullmatch(cell.strip()) else "a number"
                    raise FormatError(f"{where} line {line}, column {name!r}: "
                                      f"expected {what}, but got {cell!r:.60} (cell {j}; numbers "
                                      "are written in ASCII digits, such as 0.25 or -1e-3)")
                vals.append(v)
            rows.append(vals)
    except csv.Error as exc:
        raise FormatError(f"{where} line {reader.line_num}: expected CSV, but got: {exc}") from None
    data = np.array(rows, dtype=np.float64).reshape(len(rows), len(header))
    return {h: np.ascontiguousarray(data[:, j]) for j, h in enumerate(header)}


# what zipfile, zlib and numpy.lib.format raise on malformed archives and .npy headers
_NPZ_ERRORS = (OSError, EOFError, ValueError, zipfile.BadZipFile, zlib.error,
               NotImplementedError, RuntimeError, SyntaxError, TypeError, KeyError,
               tokenize.TokenError)


def _npy_column(zf: zipfile.ZipFile, info: zipfile.ZipInfo, where: str) -> FloatArray:
    """One ``.npy`` member as a float column, its header checked before any data is read."""
    name = info.filename[: -len(".npy")]
    with zf.open(info) as f:
        version = np.lib.format.read_magic(f)
        if version in ((1, 0), (2, 0)):
            with warnings.catch_warnings():  # numpy warns when it re-reads a header
                warnings.simplefilter("ignore", UserWarning)
                if version == (1, 0):
                    shape, _, dtype = np.lib.format.read_array_header_1_0(f)
                else:
                    shape, _, dtype = np.lib.format.read_array_header_2_0(f)
        else:
            raise FormatError(f"{where} array {name!r}: expected an .npy array of format "
                              f"version 1.0 or 2.0, but got {version}")
        if len(shape) != 1 or dtype.kind not in "iuf":
            raise FormatError(f"{where} array {name!r}: expected a 1-D column of integers or "
                              f"floats, but got dtype {dtype} and shape {shape}")
        nbytes = shape[0] * dtype.itemsize
        data = f.read(nbytes) if nbytes <= info.file_size else b""
        rest = len(f.read())  # to the end, so that the archive's checksum is verified
        if len(data) != nbytes or rest:
            raise FormatError(f"{where} array {name!r}: expected {nbytes} bytes of data for "
                              f"shape {shape} and dtype {dtype}, but the member holds "
                              f"{info.file_size} bytes in all")
    column = np.frombuffer(data, dtype=dtype).astype(np.float64)
    bad = np.flatnonzero(~np.isfinite(column))
    if bad.size:
        raise FormatError(f"{where} array {name!r}: expected finite values, "
                          f"but got {float(column[bad[0]])!r} at row {int(bad[0])}")
    return column


def _read_npz(p: Path) -> dict[str, FloatArray]:
    where = f"demonstrations {str(p)!r}"
    with p.open("rb") as fh:  # a missing or unreadable file stays an OSError
        return _npz_columns(fh, where)


def _npz_columns(fh: Any, where: str) -> dict[str, FloatArray]:
    out: dict[str, FloatArray] = {}
    try:
        with zipfile.ZipFile(fh) as zf:
            infos = zf.infolist()
            total = sum(i.file_size for i in infos)
            if total > MAX_NPZ_BYTES:
                raise FormatError(f"{where}: expected at most {MAX_NPZ_BYTES} bytes of "
                                  f"arrays, but the archive declares {total}")
            for info in infos:
                if not info.filename.endswith(".npy"):
                    raise FormatError(f"{where} member {info.filename!r:.80}: expected a .npy "
                                      "array (an archive written by numpy.savez)")
                out[info.filename[: -len(".npy")]] = _npy_column(zf, info, where)
    except FormatError:
        raise
    except _NPZ_ERRORS as exc:
        raise FormatError(f"{where}: expected an NPZ archive (numpy.savez) of 1-D numeric "
                          f"arrays, but got: {type(exc).__name__}: {str(exc)[:200]}") from None
    if not out:
        raise FormatError(f"{where}: expected at least one column (a 1-D array), but the "
                          "archive holds none")
    lengths = {k: v.shape[0] for k, v in out.items()}
    if len(set(lengths.values())) > 1:
        raise FormatError(f"{where}: expected columns of equal length, but got {lengths}")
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
