"""The shipped example rule files: every one loads, runs on the task it is written for (the
``# run:`` line of its comment header), and the README's console block is their real output."""

from __future__ import annotations

import json
import re
import shlex
from pathlib import Path

import pytest

from planner import evaluate
from robot.cli import main
from robot.experiments.stages import hallway_env
from rulebase import load_skill, parse_skill
from rulebase.io import example_names, example_path

ROOT = Path(__file__).parents[2]


@pytest.mark.parametrize("name", example_names())
def test_every_example_loads_and_round_trips(name):
    skill = load_skill(example_path(name))
    assert skill.n_srus >= 1
    assert parse_skill(str(skill)) == skill  # the text export reads back exactly


def _run_line(name: str) -> list[str]:
    """The arguments of the ``# run: fuzzy-skills simulate FILE ...`` line of an example's
    header, with FILE replaced by the shipped file."""
    lines = [line for line in example_path(name).read_text().splitlines()
             if line.startswith("# run:")]
    assert len(lines) == 1, f"{name}: expected one '# run:' line in its header, got {lines}"
    argv = shlex.split(lines[0][len("# run:"):])
    assert argv[:2] == ["fuzzy-skills", "simulate"], lines[0]
    return ["simulate", str(example_path(name)), *argv[3:]]


@pytest.mark.parametrize("name", example_names())
def test_every_example_passes_the_run_its_header_states(name, capsys):
    argv = _run_line(name)
    code = main([*argv, "--json"])
    captured = capsys.readouterr()
    assert code == 0, (argv, captured.out, captured.err)
    out = json.loads(captured.out)
    assert out["success"] and out["steps"] > 50, out


def test_the_refined_example_states_the_straight_hallway_from_30_degrees():
    argv = _run_line("hallway_refined_8")
    assert "--straight" in argv
    assert argv[argv.index("--start-angle") + 1] == "30"


@pytest.mark.parametrize("angle", [30.0, 60.0, -30.0, -45.0, -60.0, 45.0])
def test_the_refined_hallway_example_passes_experiment1s_hallway_greedily(angle):
    skill = load_skill(example_path("hallway_refined_8"))
    env = hallway_env()
    try:
        assert skill.stimulus_names == tuple(v.name for v in env.stimuli)
        outcome, steps = evaluate(skill, env, options={"start_angle_deg": angle}, seed=0,
                                  max_steps=1200)
    finally:
        env.close()
    assert outcome == "success", (angle, outcome, steps)
    assert skill.n_srus == 8


def _readme_console_block() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = re.search(r"## Rules a person reads\n\n```console\n(.*?)```", text, re.S)
    assert section, "README.md: expected a console block under '## Rules a person reads'"
    return section.group(1).splitlines()


def _line_pattern(line: str) -> re.Pattern[str]:
    """A README line as a pattern: each ``...`` in it stands for any text."""
    return re.compile(".*".join(re.escape(part) for part in line.split("...")) + r"\Z")


def _matches(expected: list[str], actual: list[str]) -> bool:
    """Whether ``actual`` is ``expected`` with each line ``...`` standing for any lines."""
    if not expected:
        return not actual
    if expected[0] == "...":
        return any(_matches(expected[1:], actual[i:]) for i in range(len(actual) + 1))
    return bool(actual) and bool(_line_pattern(expected[0]).match(actual[0])) and _matches(
        expected[1:], actual[1:])


def test_matching_allows_elisions_and_nothing_else():
    assert _matches(["a", "...", "d ... f"], ["a", "b", "c", "d e f"])
    assert _matches(["a", "...", "b"], ["a", "b"])
    assert not _matches(["a", "...", "d ... f"], ["a", "b", "d e g"])
    assert not _matches(["a"], ["a", "extra"])


def test_the_readme_console_block_is_the_real_output(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    block = _readme_console_block()
    starts = [i for i, line in enumerate(block) if line.startswith("$ ")]
    assert starts and starts[0] == 0, block
    ran = []
    for k, i in enumerate(starts):
        command = block[i][2:].split(" #")[0]
        argv = shlex.split(command)
        assert argv[0] == "fuzzy-skills", command
        code = main(argv[1:])
        captured = capsys.readouterr()
        assert code == 0, (command, captured.err)
        expected = block[i + 1 : starts[k + 1] if k + 1 < len(starts) else len(block)]
        actual = captured.out.splitlines()
        assert _matches(expected, actual), (command, expected, actual)
        ran.append(argv[1])
    assert ran[:2] == ["example", "show"] and "simulate" in ran
