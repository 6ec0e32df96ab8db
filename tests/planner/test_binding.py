"""planner.binding: one skill bound to an environment's columns, by name or by position."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from toyenv import BandEnv, drifting_skill

from planner import refine
from planner.binding import (
    OUTCOMES,
    SkillBinding,
    check_count,
    env_responses,
    env_stimuli,
    episode_outcome,
    seed_sequence,
)
from rulebase import SRU, Gaussian, Skill, Variable


class ReversedBand(gym.Wrapper):
    """BandEnv(2) with its columns reversed and named, so only a binding by name reads it."""

    def __init__(self, default: Any = None) -> None:
        super().__init__(BandEnv(2))
        self.stimuli = (Variable("x1", -1.0, 1.0), Variable("x0", -1.0, 1.0))
        self.responses = (Variable("u1", -1.0, 1.0), Variable("u0", -1.0, 1.0))
        if default is not None:
            self.default_action = np.asarray(default)

    @property
    def unwrapped(self) -> Any:  # the names live on the wrapper
        return self

    def reset(self, **kw: Any) -> Any:
        obs, info = self.env.reset(**kw)
        return obs[::-1].copy(), info

    def step(self, action: Any) -> Any:
        obs, r, term, trunc, info = self.env.step(np.asarray(action)[::-1])
        return obs[::-1].copy(), r, term, trunc, info


def _one_axis_skill(push: float = 0.5) -> Skill:
    x, u = Variable("x0", -1.0, 1.0), Variable("u0", -1.0, 1.0)
    return Skill("one", (x,), (u,), (SRU((Gaussian(0.0, 1.0),), (Gaussian(push, 0.1),), "r"),))


def test_by_position_when_the_environment_names_nothing():
    sk = drifting_skill(2, push=0.3)
    b = SkillBinding(sk, BandEnv(2), complete=True)
    assert b.columns.tolist() == [0, 1] and b.outputs.tolist() == [0, 1]
    assert b.default is None
    x = b.normalised_stimuli(np.array([-1.0, 0.5], dtype=np.float32))
    assert x.shape == (1, 2) and np.allclose(x, [[0.0, 0.75]])
    a, yhat = b.normalised_action(np.array([1.4, 0.25]))  # 1.4 -> 1.8 physical, clipped to 1
    assert np.allclose(a, [1.0, -0.5]) and np.allclose(yhat, [1.0, 0.25])
    arrays = sk.arrays()
    back = b.to_physical(b.to_normalised(arrays))
    for u, v in zip(back, arrays, strict=True):
        assert np.allclose(u, v)


def test_by_name_reorders_columns_and_fills_the_default_action():
    env = ReversedBand(default=[0.2, -0.7])
    b = SkillBinding(_one_axis_skill(0.5), env)
    assert b.columns.tolist() == [1] and b.outputs.tolist() == [1]
    assert np.allclose(b.observe([0.9, -0.1]), [-0.1])
    a = b.policy(np.array([0.9, 0.0]))
    assert a[0] == pytest.approx(0.2) and a[1] == pytest.approx(0.5, abs=1e-9)
    assert np.allclose(b.clip(np.array([3.0, -3.0])), [1.0, -1.0])


def test_refine_binds_by_name_so_reversed_columns_give_the_same_run():
    sk = drifting_skill(2, push=0.0)
    plain = refine(sk, BandEnv(2), max_trials=3, seed=4)
    named = refine(sk, ReversedBand(), max_trials=3, seed=4)
    assert plain.outcomes == named.outcomes and plain.steps == named.steps
    assert np.allclose(plain.skill.arrays()[2], named.skill.arrays()[2])


def test_errors_name_what_was_expected():
    env = ReversedBand()
    alien = Skill("alien", (Variable("z", 0, 1),), (Variable("u0", -1, 1),),
                  (SRU((Gaussian(0.5, 1.0),), (Gaussian(0.0, 0.1),)),))
    with pytest.raises(ValueError, match=r"skill 'alien' stimuli: .*\['z'\] are missing"):
        SkillBinding(alien, env)
    with pytest.raises(ValueError, match=r"responses: expected all of the environment's 2"):
        SkillBinding(_one_axis_skill(), env)  # drives one of two, and no default_action
    with pytest.raises(ValueError, match=r"skill 'one' responses: expected the environment's"):
        SkillBinding(_one_axis_skill(), env, all_responses=True)
    with pytest.raises(ValueError, match=r"observation_space: expected shape \(1,\)"):
        SkillBinding(_one_axis_skill(), BandEnv(2), complete=True)
    b = SkillBinding(drifting_skill(1), BandEnv(1))
    with pytest.raises(ValueError, match="expected finite values"):
        b.normalised_stimuli([np.nan])


def test_env_stimuli_and_responses():
    env = ReversedBand()
    assert [v.name for v in env_stimuli(env)] == ["x1", "x0"]
    assert [v.name for v in env_responses(env, [])] == ["u1", "u0"]
    with pytest.raises(ValueError, match="does not declare its stimuli"):
        env_stimuli(BandEnv(1))
    named = env_stimuli(BandEnv(1), ["x0"], [drifting_skill(1)])
    assert named == drifting_skill(1).stimuli
    other = env_stimuli(BandEnv(1), ["w"])
    assert (other[0].low, other[0].high) == (-2.0, 2.0)  # the observation space's bounds

    class Discrete(BandEnv):
        def __init__(self) -> None:
            super().__init__(1)
            self.action_space = spaces.Discrete(2)

    with pytest.raises(ValueError, match="action_space: expected a 1-D gymnasium Box"):
        env_responses(Discrete(), [drifting_skill(1)])


def test_outcome_seed_and_count():
    assert OUTCOMES == ("success", "failure", "timeout")
    assert episode_outcome(True, {"success": True}) == "success"
    assert episode_outcome(True, {}) == "failure"
    assert episode_outcome(False, {"success": False}) == "timeout"
    ss, s = seed_sequence(7)
    assert s == 7 and ss.entropy == 7
    _, drawn = seed_sequence(None)
    assert isinstance(drawn, int) and drawn >= 0
    with pytest.raises(ValueError, match=r"seed: expected None or an integer >= 0, but got -1"):
        seed_sequence(-1)
    assert check_count(3, "n", False) == 3 and check_count(None, "n", True) is None
    for bad in (0, True, 1.0, None):
        with pytest.raises(ValueError, match="n: expected an integer >= 1"):
            check_count(bad, "n", False)
