"""Demonstration files (CSV, NPZ): what loads, and that every malformed file is a FormatError."""

from __future__ import annotations

import numpy as np
import pytest

from rulebase import FormatError
from rulebase.demos import load_demonstrations, read_columns


def test_a_utf8_bom_at_the_start_of_a_csv_file_is_accepted(tmp_path):
    path = tmp_path / "d.csv"
    path.write_bytes(b"\xef\xbb\xbfa,y\n0.5,1\n1.5,2\n")
    X, Y, _, _ = load_demonstrations(path, ["a"], ["y"])
    np.testing.assert_array_equal(X, [[0.5], [1.5]])
    np.testing.assert_array_equal(Y, [[1.0], [2.0]])
    assert list(read_columns(path)) == ["a", "y"]


@pytest.mark.parametrize(
    "cell", ["\u0663", "\uff11.5", "1_000", "1+2j", "(1+2j)", "2j", "0x10", "nan", "-inf"]
)
def test_only_ascii_decimal_numbers_are_numbers_in_csv(tmp_path, cell):
    path = tmp_path / "d.csv"
    path.write_text(f"a,y\n0.5,1\n1.5,{cell}\n", encoding="utf-8")
    with pytest.raises(FormatError, match=r"line 3, column 'y': expected a .*number.* \(cell 2; "):
        load_demonstrations(path, ["a"], ["y"])


def test_csv_numbers_may_have_spaces_around_them(tmp_path):
    path = tmp_path / "d.csv"
    path.write_text("a, y\n 0.5 ,-1e-3\n+2., .5\n")
    X, Y, _, _ = load_demonstrations(path, ["a"], ["y"])
    np.testing.assert_array_equal(np.hstack([X, Y]), [[0.5, -1e-3], [2.0, 0.5]])


# ------------------------------------------------------------------ NPZ archives
def _zip(path, members):
    import zipfile

    with zipfile.ZipFile(path, "w") as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return path


def _npy(array):
    import io

    buf = io.BytesIO()
    np.save(buf, array, allow_pickle=True)
    return buf.getvalue()


def _foreign_npz(tmp_path, kind):
    path = tmp_path / "d.npz"
    good = _npy(np.arange(3.0))
    if kind == "empty":
        path.write_bytes(b"")
    elif kind == "text":
        path.write_bytes(b"a,y\n1,2\n")
    elif kind == "npy":
        path.write_bytes(good)
    elif kind == "truncated":
        np.savez(path, a=np.arange(50.0), y=np.arange(50.0))
        path.write_bytes(path.read_bytes()[:300])
    elif kind == "no arrays":
        _zip(path, {})
    elif kind == "not npy":
        _zip(path, {"a.txt": b"hello"})
    elif kind == "object":
        _zip(path, {"a.npy": _npy(np.array([1, None], dtype=object))})
    elif kind == "complex":
        np.savez(path, a=np.array([1 + 2j, 3.0]))
    elif kind == "strings":
        np.savez(path, a=np.array(["1", "2"]))
    elif kind == "2-D":
        np.savez(path, a=np.ones((2, 2)))
    elif kind == "unequal":
        np.savez(path, a=np.ones(2), y=np.ones(3))
    elif kind == "huge shape":
        data = good.replace(b"(3,)", b"(300000000000000,)")
        _zip(path, {"a.npy": data})
    elif kind == "bad header":
        _zip(path, {"a.npy": good.replace(b"(3,)", b"((3,")})
    elif kind == "short data":
        _zip(path, {"a.npy": good[:-8]})
    elif kind == "non-finite":
        np.savez(path, a=np.array([0.0, np.inf]))
    return path


NPZ_CASES = [
    ("empty", "expected an NPZ archive"),
    ("text", "expected an NPZ archive"),
    ("npy", "expected an NPZ archive"),
    ("truncated", "expected an NPZ archive"),
    ("no arrays", "expected at least one column"),
    ("not npy", r"member 'a.txt': expected a \.npy array"),
    ("object", r"array 'a': expected a 1-D column of integers or floats, but got dtype object"),
    ("complex", r"array 'a': expected a 1-D column of integers or floats, but got dtype complex"),
    ("strings", r"array 'a': expected a 1-D column of integers or floats, but got dtype <U1"),
    ("2-D", r"array 'a': expected a 1-D column .* shape \(2, 2\)"),
    ("unequal", "expected columns of equal length"),
    ("huge shape", r"array 'a': expected .* bytes of data for shape \(300000000000000,\)"),
    ("bad header", "expected an NPZ archive .* but got: TokenError"),
    ("short data", r"array 'a': expected .* bytes of data for shape \(3,\)"),
    ("non-finite", r"array 'a': expected finite values, but got inf at row 1"),
]


@pytest.mark.parametrize(("kind", "pattern"), NPZ_CASES)
def test_every_malformed_npz_is_a_format_error_naming_the_file(tmp_path, kind, pattern):
    path = _foreign_npz(tmp_path, kind)
    with pytest.raises(FormatError, match=pattern) as info:
        load_demonstrations(path, ["a"], ["y"])
    assert str(path) in str(info.value)


def test_npz_columns_of_every_numeric_type_load(tmp_path):
    path = tmp_path / "d.npz"
    np.savez_compressed(path, a=np.arange(3, dtype=">i2"), y=np.arange(3, dtype=np.float32))
    X, Y, _, _ = load_demonstrations(path, ["a"], ["y"])
    np.testing.assert_array_equal(np.hstack([X, Y]), [[0, 0], [1, 1], [2, 2]])
    assert X.dtype == np.float64


# ------------------------------------------------------------------ CSV files
def test_csv_that_is_not_utf8_is_a_format_error(tmp_path):
    path = tmp_path / "d.csv"
    path.write_bytes(b"a,y\n1,\xff\n")
    with pytest.raises(FormatError, match=r"d.csv'?: expected UTF-8 text"):
        load_demonstrations(path, ["a"], ["y"])


def test_csv_with_a_huge_field_is_a_format_error(tmp_path):
    path = tmp_path / "d.csv"
    path.write_text('a,y\n1,"' + "1" * 200_000 + '"\n')
    with pytest.raises(FormatError, match=r"d.csv'? line 2: expected CSV"):
        load_demonstrations(path, ["a"], ["y"])


def test_csv_with_a_row_of_the_wrong_length_is_a_format_error(tmp_path):
    path = tmp_path / "d.csv"
    path.write_text("a,y\n1,2,3\n")
    with pytest.raises(FormatError, match="line 2: expected 2 cells, but got 3"):
        load_demonstrations(path, ["a"], ["y"])
