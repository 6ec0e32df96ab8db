"""fuzzy-skills show / convert / example."""

from __future__ import annotations

import subprocess
import sys

import pytest

from robot.cli import main
from rulebase import load_skill, parse_skill
from rulebase.io import example_path


def test_example_prints_the_shipped_rules(capsys):
    assert main(["example"]) == 0
    out = capsys.readouterr().out
    assert out == example_path("hallway").read_text()
    assert parse_skill(out).name == "hallway"


def test_show_prints_rules_with_readings(capsys, tmp_path):
    path = tmp_path / "h.json"
    assert main(["example", "hallway", "-o", str(path)]) == 0
    capsys.readouterr()
    assert main(["show", str(path)]) == 0
    out = capsys.readouterr().out
    assert "# keep_off_right: IF the right wall is fairly near" in out
    assert parse_skill(out) == load_skill(example_path("hallway"))


@pytest.mark.parametrize("suffix", [".rules", ".json", ".fll", ".fcl", ".tex"])
def test_convert_by_suffix(tmp_path, capsys, suffix):
    out = tmp_path / f"out{suffix}"
    assert main(["convert", str(example_path("hallway")), str(out)]) == 0
    assert f"wrote {out} (8 SRUs, 4 stimuli, 2 responses)" in capsys.readouterr().out
    assert out.stat().st_size > 500


@pytest.mark.parametrize(
    ("argv", "pattern"),
    [
        (["show", "missing.rules"], "fuzzy-skills show: error: .*No such file"),
        (
            ["convert", "{ex}", "out.docx"],
            "fuzzy-skills convert: error: OUT: expected a file name ending in .rules",
        ),
        (["show", "{bad}"], "fuzzy-skills show: error: .*line 2, column 1"),
        (
            ["example", "nope"],
            r"fuzzy-skills example: error: example: expected one of "
            r"\['experiment3_circle', 'experiment3_hallway', 'hallway_example', "
            r"'hallway_refined_8'\]",
        ),
        (["show", "{tex}"], "export-only format"),
    ],
)
def test_errors_are_one_line_and_exit_2(tmp_path, capsys, argv, pattern):
    bad = tmp_path / "bad.rules"
    bad.write_text("skill x\nrule")
    tex = tmp_path / "x.tex"
    tex.write_text("")
    argv = [a.format(ex=example_path("hallway"), bad=bad, tex=tex) for a in argv]
    argv = [str(tmp_path / a) if a.endswith((".docx",)) else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("fuzzy-skills ")
    first = err.splitlines()[0]
    import re

    assert re.search(pattern, first), first


def test_python_dash_m_robot_runs_example():
    proc = subprocess.run(
        [sys.executable, "-m", "robot", "example"], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0 and proc.stdout.startswith("# fuzzy-skills example")
