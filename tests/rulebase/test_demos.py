"""Demonstration files (CSV, NPZ): what loads, and that every malformed file is a FormatError."""

from __future__ import annotations

import numpy as np

from rulebase.demos import load_demonstrations, read_columns


def test_a_utf8_bom_at_the_start_of_a_csv_file_is_accepted(tmp_path):
    path = tmp_path / "d.csv"
    path.write_bytes(b"\xef\xbb\xbfa,y\n0.5,1\n1.5,2\n")
    X, Y, _, _ = load_demonstrations(path, ["a"], ["y"])
    np.testing.assert_array_equal(X, [[0.5], [1.5]])
    np.testing.assert_array_equal(Y, [[1.0], [2.0]])
    assert list(read_columns(path)) == ["a", "y"]
