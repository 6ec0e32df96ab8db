"""Refinement tests stepped in lockstep through the vector environment
(:func:`planner.run_tests` on the robot's tasks): every test's result is the one it gives
alone by :func:`planner.refine`, bit for bit, whatever the chunking and the workers."""

from __future__ import annotations

import dataclasses
import functools
import sys
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import robot  # noqa: F401  (registers the ids)
from planner import RefineParams, refine, run_tests, sweep_seeds
from planner.sweep import _lockstep_env
from robot.envs import make_env
from robot.vector_env import HallwayPassVectorEnv
from rulebase import load_skill

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "planner"))
from toyenv import make_band  # noqa: E402

#: A short straight hallway: a start at 80 degrees gives collisions, passes and, under a
#: cap of steps (400), timeouts within a few trials.
WORLD = {"length": 5.0, "doors": (), "turn_length": 0.0}
BARE = functools.partial(make_env, "hallway", **WORLD)
WRAPPED = functools.partial(gymnasium.make, "fuzzy_skills/HallwayPass-v0", max_episode_steps=250,
                            **WORLD)  # TimeLimit, OrderEnforcing, PassiveEnvChecker
PARAMS = RefineParams(greedy_first_trial=False, exploration=1.0, beta_per_visit=False)
KW = {"n_tests": 5, "seed": 0, "max_trials": 3, "options": {"start_angle_deg": 80},
      "params": PARAMS}


def _skill():
    """The example hallway skill on the environment's variables (heading in rad)."""
    example = load_skill(ROOT / "rulebase" / "examples" / "hallway_example.rules")
    env = BARE()
    pm, ps, cm, cs = example.arrays()
    col = example.stimulus_names.index("heading")
    pm[:, col] = np.deg2rad(pm[:, col])
    ps[:, col] = np.deg2rad(ps[:, col])
    base = dataclasses.replace(example, stimuli=env.stimuli, responses=env.responses)
    return base.with_arrays((pm, ps, cm, cs))


SKILL = _skill()


def _alone(factory, max_steps):
    """Each test by refine, one environment of its own."""
    return [refine(SKILL, factory(), seed=s, max_trials=KW["max_trials"], options=KW["options"],
                   params=PARAMS, max_steps=max_steps)
            for s in sweep_seeds(KW["seed"], KW["n_tests"])]


@pytest.fixture(scope="module")
def alone():
    return {"bare": _alone(BARE, 400), "wrapped": _alone(WRAPPED, None)}


def _same(a, b, keep: bool) -> None:
    assert (a.success, a.trials_used, a.steps, a.outcomes, a.seed, a.critic) == (
        b.success, b.trials_used, b.steps, b.outcomes, b.seed, b.critic)
    if keep:
        for x, y in zip(a.skill.arrays(), b.skill.arrays(), strict=True):
            assert np.array_equal(x, y)


def test_the_reference_tests_end_every_way(alone):
    outcomes = {o for rs in alone.values() for r in rs for o in r.outcomes}
    assert outcomes == {"success", "failure", "timeout"}
    assert any(r.success for r in alone["bare"]) and not all(r.success for r in alone["bare"])


def test_robot_envs_are_stepped_together_and_others_are_not():
    assert isinstance(_lockstep_env([BARE(), BARE()]), HallwayPassVectorEnv)
    vec = _lockstep_env([WRAPPED(), WRAPPED()])
    assert isinstance(vec, HallwayPassVectorEnv) and vec.max_episode_steps == 250
    assert _lockstep_env([BARE(), make_env("hallway")]) is None  # two worlds
    assert _lockstep_env([BARE(), WRAPPED()]) is None  # two time limits
    assert _lockstep_env([make_band(), make_band()]) is None  # not a robot
    assert _lockstep_env([gymnasium.wrappers.ClipAction(BARE())]) is None  # a wrapper that acts


@pytest.mark.parametrize(("env", "chunk_size", "workers"), [
    ("bare", 1, 0), ("bare", 2, 0), ("bare", 5, 0), ("bare", 3, 2), ("bare", None, 2),
    ("wrapped", 5, 0), ("wrapped", 2, 1),
])
def test_lockstep_results_are_each_tests_alone(alone, env, chunk_size, workers):
    factory, max_steps = (BARE, 400) if env == "bare" else (WRAPPED, None)
    st = run_tests(SKILL, factory, chunk_size=chunk_size, workers=workers, max_steps=max_steps,
                   keep_skills=True, **KW)
    for i, (a, b) in enumerate(zip(alone[env], st.results, strict=True)):
        _same(a, b, keep=i == 0 or a.success)
        if a.success:
            for x, y in zip(a.skill.arrays(), st.skills[i].arrays(), strict=True):
                assert np.array_equal(x, y)
