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
