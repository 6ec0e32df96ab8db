"""Files written whole or not at all (rulebase.files)."""

import os

import pytest

from rulebase.files import atomic_path, atomic_write, check_output, write_text


def test_write_text_replaces_only_when_complete(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_write(target) as f:
        f.write("half")
        raise RuntimeError("boom")
    assert target.read_text() == "old"
    assert sorted(os.listdir(tmp_path)) == ["a.txt"]
    write_text(target, "new")
    assert target.read_text() == "new"
    assert sorted(os.listdir(tmp_path)) == ["a.txt"]


def test_atomic_path_keeps_suffix_and_cleans_up(tmp_path):
    target = tmp_path / "fig.png"
    with pytest.raises(KeyboardInterrupt), atomic_path(target) as tmp:
        assert tmp.suffix == ".png" and tmp.parent == tmp_path
        tmp.write_bytes(b"x")
        raise KeyboardInterrupt
    assert os.listdir(tmp_path) == []


def test_check_output_names_the_problem(tmp_path):
    assert check_output(tmp_path / "x.csv", (".csv",), "-o") == tmp_path / "x.csv"
    with pytest.raises(ValueError, match=r"-o: expected a file name ending in \.csv"):
        check_output(tmp_path / "x.txt", (".csv",), "-o")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        check_output(tmp_path / "nodir" / "x.csv", (".csv",), "-o")
    with pytest.raises(ValueError, match="is a folder"):
        check_output(tmp_path, None, "-o")
