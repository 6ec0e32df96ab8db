"""The shipped example rule files: every one loads, and the robot-ready one drives the robot."""

from __future__ import annotations

import pytest

from planner import evaluate
from robot.experiment1 import hallway_env
from rulebase import load_skill, parse_skill
from rulebase.io import example_names, example_path


@pytest.mark.parametrize("name", example_names())
def test_every_example_loads_and_round_trips(name):
    skill = load_skill(example_path(name))
    assert skill.n_srus >= 1
    assert parse_skill(str(skill)) == skill  # the text export reads back exactly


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
