"""The fuzzy AHC: its pieces, and refinement of a failing skill on a toy task."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from gymnasium.wrappers import TimeLimit
from toyenv import BandEnv, drifting_skill

from planner import OUTCOMES, RefineParams, evaluate, exploration_sigma, refine
from planner.ahc import FuzzyAHC
from rulebase import SRU, Gaussian, Skill, Variable
from rulebase.network import forward

# ------------------------------------------------------------------ the pieces


def test_exploration_sigma_follows_the_formula():
    k = 0.1
    for p in (-1.0, -0.5, 0.0, 0.3):
        assert exploration_sigma(p, k) == pytest.approx(k / (1.0 + math.exp(2.0 * p)))
    assert exploration_sigma(0.0, k) == pytest.approx(0.05)
    assert exploration_sigma(-1.0, k) == pytest.approx(0.0880797, rel=1e-6)
    # a more pessimistic critic explores more
    assert exploration_sigma(-1.0, k) > exploration_sigma(-0.2, k) > exploration_sigma(0.0, k)
    assert exploration_sigma(1e6, k) == 0.0


def _paper(**fields: Any) -> RefineParams:
    """The paper's values with ``fields`` changed."""
    return replace(RefineParams.paper(), **fields)


def test_params_default_to_the_one_set_of_the_readings():
    p = RefineParams()
    assert (p.rate_response_mean, p.rate_response_sigma) == (0.3, 0.3)
    assert (p.rate_stimulus_mean, p.rate_stimulus_sigma) == (0.3, 0.3)
    assert (p.exploration, p.gamma, p.beta, p.lam) == (0.3, 0.95, 0.5, 0.8)
    assert (p.critic_tiles, p.critic_tilings, p.actor_trace) == (6, 8, 0.9)
    assert (p.clipped_reference, p.premise_step, p.noise_correlation, p.max_step) == (
        True, "natural", 0.5, 0.1)
    assert (p.critic_terms, p.time_step, p.response_exploration) == (0, None, None)
    assert p.punish_timeout and p.greedy_first_trial
    assert p.beta_per_visit
    assert p.response_width_step == "plain" and p.response_mean_step == "plain"


@pytest.mark.parametrize("kw", [{"gamma": 1.5}, {"beta": -0.1}, {"lam": float("nan")},
                                {"exploration": "0.1"}, {"min_sigma": 0.0},
                                {"punish_timeout": "yes"}, {"max_step": 0.0},
                                {"premise_step": "fisher"}, {"actor_trace": 1.5},
                                {"response_exploration": (1.0, -1.0)},
                                {"response_exploration": (float("nan"),)},
                                {"response_exploration": ()}, {"response_exploration": "10"},
                                {"greedy_first_trial": "yes"}, {"greedy_first_trial": 1},
                                {"beta_per_visit": 1}, {"response_width_step": "fisher"},
                                {"response_width_step": None},
                                {"response_mean_step": "natural"}])
def test_params_reject_bad_values(kw):
    with pytest.raises(ValueError, match="expected"):
        RefineParams(**kw)


def _one_rule_ahc(params: RefineParams, k: int = 3) -> FuzzyAHC:
    pm = np.linspace(0.0, 1.0, k)[:, None]
    arrays = (pm, np.full((k, 1), 0.4), np.linspace(0.2, 0.8, k)[:, None], np.full((k, 1), 0.2))
    return FuzzyAHC(arrays, "min", params)


def test_critic_traces_and_weights_follow_ace():
    params = _paper(beta=0.5, lam=0.8, gamma=0.9)
    ahc = _one_rule_ahc(params)
    phi1 = np.array([1.0, 0.0, 0.0])
    phi2 = np.array([0.0, 0.5, 0.5])
    ahc.trace(phi1)
    np.testing.assert_allclose(ahc.xbar, 0.2 * phi1)
    # r = 0, p_new = 0.3, p_old = 0.1: rhat = 0.9 * 0.3 - 0.1
    rhat = ahc.critic(0.0, 0.3, 0.1)
    assert rhat == pytest.approx(0.17)
    np.testing.assert_allclose(ahc.v, 0.5 * 0.17 * 0.2 * phi1)
    v1 = ahc.v.copy()
    ahc.trace(phi2)
    np.testing.assert_allclose(ahc.xbar, 0.8 * 0.2 * phi1 + 0.2 * phi2)
    # failure: r = -1, p_new = 0
    rhat = ahc.critic(-1.0, 0.0, 0.05)
    assert rhat == pytest.approx(-1.05)
    np.testing.assert_allclose(ahc.v, v1 + 0.5 * -1.05 * (0.16 * phi1 + 0.2 * phi2))
    ahc.reset_traces()
    assert not ahc.xbar.any()


def test_critic_prediction_uses_normalised_firing():
    ahc = _one_rule_ahc(RefineParams.paper())
    ahc.v[:] = [-1.0, 0.0, 1.0]
    x = np.array([[0.1]])
    f, phibar, p = ahc.forward(x)
    phi = np.exp(f.log_firing[0])
    np.testing.assert_allclose(phibar, phi / phi.sum())
    assert p == pytest.approx(float(ahc.v @ phibar))
    assert phibar.sum() == pytest.approx(1.0)


@pytest.mark.parametrize("rhat, sign", [(0.5, 1.0), (-0.5, -1.0)])
def test_pseudo_error_moves_the_output_toward_rewarded_actions(rhat, sign):
    ahc = _one_rule_ahc(RefineParams(rate_stimulus_mean=0.05, rate_stimulus_sigma=0.05,
                                     rate_response_mean=0.05, rate_response_sigma=0.05))
    before = [a.copy() for a in ahc.arrays]
    x = np.array([[0.3]])
    f, _, _ = ahc.forward(x)
    y = f.y[0].copy()
    yhat = y + 0.1  # the explored action was above the network's output
    ahc.actor(x, f, yhat, y, 0.05, rhat)
    y_after = forward(tuple(ahc.arrays), x, "min").y[0]
    # rewarded (rhat > 0): toward yhat; punished: away from it
    assert sign * (y_after[0] - y[0]) > 0
    # premise and consequent means and widths all moved
    for a, b in zip(ahc.arrays, before, strict=True):
        assert not np.allclose(a, b)


def _actor_moves(net, rhat, x0=0.3):
    """One actor step at ``x0`` (applied action 0.1 above the output, sigma 0.05): the
    change of every parameter array."""
    x = np.array([[x0]])
    f, _, _ = net.forward(x)
    y = f.y[0].copy()
    before = [a.copy() for a in net.arrays]
    net.actor(x, f, y + 0.1, y, 0.05, rhat)
    return [a - b for a, b in zip(net.arrays, before, strict=True)]


def test_max_step_caps_every_change():
    cap = 1e-4
    ahc = _one_rule_ahc(_paper(max_step=cap))
    free = _one_rule_ahc(RefineParams.paper())
    change = {net: max(float(np.abs(m).max()) for m in _actor_moves(net, rhat=1.0))
              for net in (ahc, free)}
    assert change[ahc] == pytest.approx(cap)
    assert change[free] > 10 * cap


def test_paper_params_are_the_papers():
    p = RefineParams.paper()
    assert (p.rate_response_mean, p.rate_response_sigma) == (0.3, 0.3)
    assert (p.rate_stimulus_mean, p.rate_stimulus_sigma) == (0.3, 0.3)
    assert (p.exploration, p.gamma, p.beta, p.lam) == (0.1, 0.95, 0.1, 0.1)
    assert (p.premise_step, p.actor_trace, p.max_step) == ("plain", 0.0, math.inf)
    assert (p.critic_terms, p.critic_tiles, p.noise_correlation) == (0, 0, 0.0)
    assert not p.clipped_reference and p.time_step is None
    assert p.response_width_step == "plain" and p.response_mean_step == "plain"
    assert p != RefineParams()


def test_natural_premise_step_is_the_plain_one_times_the_inverse_fisher():
    plain = _one_rule_ahc(RefineParams.paper())
    natural = _one_rule_ahc(_paper(premise_step="natural"))
    moves = {net: _actor_moves(net, rhat=0.5) for net in (plain, natural)}
    s2 = 0.4**2  # every premise width of _one_rule_ahc
    np.testing.assert_allclose(moves[natural][0], s2 * moves[plain][0], atol=1e-15)
    np.testing.assert_allclose(moves[natural][1], 0.5 * s2 * moves[plain][1], atol=1e-15)
    np.testing.assert_allclose(moves[natural][2], moves[plain][2])  # consequents unchanged
    np.testing.assert_allclose(moves[natural][3], moves[plain][3])


def test_natural_response_width_step_scales_only_the_consequent_widths():
    plain = _one_rule_ahc(RefineParams.paper())
    natural = _one_rule_ahc(_paper(response_width_step="natural"))
    moves = {net: _actor_moves(net, rhat=0.5) for net in (plain, natural)}
    s2 = 0.2**2  # every consequent width of _one_rule_ahc
    assert np.abs(moves[plain][3]).max() > 0
    np.testing.assert_allclose(moves[natural][3], 0.5 * s2 * moves[plain][3], rtol=1e-12)
    for i in range(3):  # premises and consequent means as the plain step moves them
        np.testing.assert_array_equal(moves[natural][i], moves[plain][i])


@pytest.mark.parametrize("delta", [0.0, 0.9])
def test_normalised_response_mean_step_moves_the_output_by_rate_times_pseudo_error(delta):
    """Normalised steps divide the consequent means' step by the sum of the squared shares,
    so that the output at the state moves by ``rate * e`` (to first order: exactly, as the
    output is linear in the means); the other arrays move as under plain steps."""
    rate, rhat, sigma, dy = 0.01, 0.5, 0.05, 0.01
    fields = {"rate_response_mean": rate, "actor_trace": delta}
    plain = _one_rule_ahc(_paper(**fields))
    normalised = _one_rule_ahc(_paper(response_mean_step="normalised", **fields))
    x = np.array([[0.3]])
    moves, outputs = {}, {}
    for net in (plain, normalised):
        f, _, _ = net.forward(x)
        y = f.y[0].copy()
        before = [a.copy() for a in net.arrays]
        net.actor(x, f, y + dy, y, sigma, rhat)
        moves[net] = [a - b for a, b in zip(net.arrays, before, strict=True)]
        # the output at x with only the consequent means moved
        moved = [before[0], before[1], net.arrays[2], before[3]]
        outputs[net] = float(forward(moved, x, "min").y[0, 0] - y[0])
        h = f.weights[0] * before[3][:, 0] / f.S[0, 0]  # the shares at x
    norm = float((h * h).sum())
    assert 0.0 < norm < 1.0  # three SRUs share the state
    np.testing.assert_allclose(moves[normalised][2], moves[plain][2] / norm, rtol=1e-9)
    e = rhat * dy / sigma * (1.0 - delta)  # the pseudo-error (its trace's part at a fresh trace)
    assert outputs[normalised] == pytest.approx(rate * e, rel=1e-9)
    assert outputs[plain] == pytest.approx(rate * e * norm, rel=1e-9)
    for i in (0, 1, 3):
        np.testing.assert_array_equal(moves[normalised][i], moves[plain][i])


def test_actor_trace_credits_earlier_steps():
    delta = 0.9
    traced = _one_rule_ahc(_paper(actor_trace=delta))
    x = np.array([[0.3]])
    f, _, _ = traced.forward(x)
    y = f.y[0].copy()
    # a step with rhat = 0 changes nothing but fills the trace
    before = [a.copy() for a in traced.arrays]
    traced.actor(x, f, y + 0.1, y, 0.05, 0.0)
    for a, b in zip(traced.arrays, before, strict=True):
        np.testing.assert_array_equal(a, b)
    # the next step with the same activations: the trace is delta*(1-delta) g + (1-delta) g
    plain = _one_rule_ahc(RefineParams.paper())
    plain.actor(x, f, y + 0.1, y, 0.05, 0.1)  # small enough that no width is floored
    traced.actor(x, f, y + 0.1, y, 0.05, 0.1)
    scale = (1.0 - delta) * (1.0 + delta)
    for a, p, b in zip(traced.arrays[2:], plain.arrays[2:], before[2:], strict=True):
        np.testing.assert_allclose(a - b, scale * (p - b), rtol=1e-12)
    traced.reset_traces()
    assert all(not e.any() for e in traced.etrace)


def test_actor_floors_the_widths():
    params = RefineParams(min_sigma=0.05, rate_response_sigma=1e4, rate_stimulus_sigma=1e4)
    ahc = _one_rule_ahc(params)
    x = np.array([[0.3]])
    f, _, _ = ahc.forward(x)
    y = f.y[0].copy()
    for rhat in (5.0, -5.0):
        ahc.actor(x, f, y + 0.1, y, 0.05, rhat)
    assert ahc.arrays[1].min() >= 0.05 and ahc.arrays[3].min() >= 0.05


# ------------------------------------------------------------------ refine on the toy task


def test_refine_turns_a_failing_skill_into_a_succeeding_one():
    skill = drifting_skill(1)
    env = BandEnv(1)
    assert evaluate(skill, env, seed=0)[0] == "failure"
    result = refine(skill, env, max_trials=100, seed=0)
    assert result.success
    assert result.outcomes[-1] == "success"
    assert set(result.outcomes[:-1]) <= {"failure"}
    assert result.trials_used == len(result.steps) == len(result.outcomes) >= 2
    assert result.steps[-1] == env.horizon
    tuned = result.skill
    assert tuned.stimulus_names == skill.stimulus_names
    assert [s.name for s in tuned.srus] == [s.name for s in skill.srus]
    # it learned to push against the drift where the drift leads to failure (x near +1)
    assert tuned.act(np.array([0.8]))[0] < skill.act(np.array([0.8]))[0] - 0.2


def test_refine_succeeds_in_most_tests():
    skill = drifting_skill(1)
    env = BandEnv(1)
    wins = [refine(skill, env, max_trials=60, seed=s).success for s in range(10)]
    assert sum(wins) >= 7


def test_refine_is_deterministic_for_a_seed():
    skill = drifting_skill(1)
    a = refine(skill, BandEnv(1), max_trials=20, seed=7)
    b = refine(skill, BandEnv(1), max_trials=20, seed=7)
    c = refine(skill, BandEnv(1), max_trials=20, seed=8)
    assert a == b
    assert a.skill.arrays().consequent_mean.tolist() == b.skill.arrays().consequent_mean.tolist()
    assert (a.steps, a.skill) != (c.steps, c.skill)
    assert a.seed == 7


def test_refine_with_no_seed_records_one_that_repeats():
    skill = drifting_skill(1)
    a = refine(skill, BandEnv(1), max_trials=5)
    b = refine(skill, BandEnv(1), max_trials=5, seed=a.seed)
    assert a == b


def test_callback_sees_every_trial_and_the_test_stops_at_the_first_success():
    seen: list[tuple[int, str, int]] = []
    result = refine(drifting_skill(1), BandEnv(1), max_trials=100, seed=0,
                    callback=lambda *t: seen.append(t))
    assert seen == [(i + 1, o, n) for i, (o, n) in
                    enumerate(zip(result.outcomes, result.steps, strict=True))]
    assert [o for _, o, _ in seen].count("success") == 1


def test_max_trials_bounds_a_hopeless_test():
    # a start outside the band fails at once, every time
    result = refine(drifting_skill(1), BandEnv(1), max_trials=4, seed=0,
                    options={"start": 1.5})
    assert not result.success
    assert result.trials_used == 4
    assert result.outcomes == ("failure",) * 4


def test_timeouts_from_the_env_and_from_max_steps():
    skill = drifting_skill(1, push=-0.4)  # cancels the drift: never fails, never succeeds soon
    env = TimeLimit(BandEnv(1, horizon=10**6), max_episode_steps=15)
    result = refine(skill, env, max_trials=3, seed=0, params=RefineParams(exploration=0.0))
    assert result.outcomes == ("timeout",) * 3 and result.steps == (15, 15, 15)
    result = refine(skill, BandEnv(1, horizon=10**6), max_trials=2, seed=0, max_steps=7,
                    params=RefineParams(exploration=0.0))
    assert result.outcomes == ("timeout", "timeout") and result.steps == (7, 7)
    assert evaluate(skill, env, seed=0) == ("timeout", 15)
    assert evaluate(skill, BandEnv(1, horizon=10**6), max_steps=9) == ("timeout", 9)
    assert set(result.outcomes) <= set(OUTCOMES)


def test_timeouts_are_punished_unless_told_otherwise():
    skill = drifting_skill(1, push=-0.4)
    env = BandEnv(1, horizon=10**6)
    punished = refine(skill, env, max_trials=3, seed=0, max_steps=20,
                      params=RefineParams.paper())
    assert punished.outcomes == ("timeout",) * 3
    assert min(punished.critic) < 0  # the critic learned to predict the -1
    lenient = refine(skill, env, max_trials=3, seed=0, max_steps=20,
                     params=_paper(punish_timeout=False))
    assert lenient.outcomes == ("timeout",) * 3
    assert lenient.critic == (0.0, 0.0)  # r = 0 everywhere and p bootstrapped: nothing to learn
    assert lenient.skill == skill  # rhat = 0: the sets do not move either


class _Recorder(gym.Env):
    """Never ends by itself; records the actions it receives."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self) -> None:
        self.observation_space = spaces.Box(0.0, 1.0, (1,), np.float64)
        self.action_space = spaces.Box(-10.0, 10.0, (2,), np.float64)
        self.actions: list[np.ndarray] = []

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.array([0.5]), {}

    def step(self, action):
        self.actions.append(np.array(action, dtype=np.float64))
        return np.array([0.5]), 0.0, False, False, {}


def test_exploration_is_independent_per_response_and_scaled_by_its_range():
    x = Variable("x", 0.0, 1.0)
    u0, u1 = Variable("u0", -1.0, 1.0), Variable("u1", 0.0, 10.0)  # spans 2 and 10
    skill = Skill("const", (x,), (u0, u1),
                  (SRU((Gaussian(0.5, 0.3),), (Gaussian(0.0, 0.2), Gaussian(5.0, 1.0)), "only"),))
    # no learning at all: sigma_e stays k / 2 (the critic stays at 0)
    frozen = RefineParams(rate_response_mean=0, rate_response_sigma=0, rate_stimulus_mean=0,
                          rate_stimulus_sigma=0, beta=0, exploration=0.1,
                          greedy_first_trial=False)
    env = _Recorder()
    result = refine(skill, env, max_trials=1, max_steps=4000, seed=1, params=frozen)
    assert result.skill == skill
    noise = np.array(env.actions) - np.array([0.0, 5.0])
    np.testing.assert_allclose(noise.mean(axis=0), [0.0, 0.0], atol=0.03)
    np.testing.assert_allclose(noise.std(axis=0), [0.05 * 2, 0.05 * 10], rtol=0.05)
    assert abs(np.corrcoef(noise.T)[0, 1]) < 0.06


def _constant_skill() -> Skill:
    x = Variable("x", 0.0, 1.0)
    u0, u1 = Variable("u0", -1.0, 1.0), Variable("u1", 0.0, 10.0)
    return Skill("const", (x,), (u0, u1),
                 (SRU((Gaussian(0.5, 0.3),), (Gaussian(0.0, 0.2), Gaussian(5.0, 1.0)), "only"),))


def test_greedy_first_trial_runs_the_skill_as_given_then_explores():
    skill = _constant_skill()
    assert not RefineParams.paper().greedy_first_trial
    greedy = RefineParams(greedy_first_trial=True)
    # trial 1 (a timeout, punished): every action is the skill's own, no noise drawn; the
    # critic learns from the -1, the actor has nothing to credit
    env = _Recorder()
    one = refine(skill, env, max_trials=1, max_steps=50, seed=1, params=greedy)
    assert one.outcomes == ("timeout",)
    np.testing.assert_array_equal(np.array(env.actions), np.tile([0.0, 5.0], (50, 1)))
    assert one.skill == skill
    assert any(v < 0 for v in one.critic)
    # trial 2 explores: its actions are perturbed and the skill moves
    env = _Recorder()
    two = refine(skill, env, max_trials=2, max_steps=50, seed=1, params=greedy)
    assert two.outcomes == ("timeout",) * 2
    noise = np.array(env.actions[50:]) - np.array([0.0, 5.0])
    assert np.all(noise[:, 0] != 0.0) and np.all(noise[:, 1] != 0.0)
    assert two.skill != skill
    # with the field off, trial 1 already draws noise
    env = _Recorder()
    refine(skill, env, max_trials=1, max_steps=50, seed=1,
           params=replace(greedy, greedy_first_trial=False))
    assert np.all(np.array(env.actions) != np.array([0.0, 5.0]))


def test_greedy_first_trial_returns_a_passing_skill_unchanged_after_one_trial():
    skill = drifting_skill(1, push=-0.4)  # cancels the drift: passes greedily
    env = BandEnv(1)
    assert evaluate(skill, env, seed=0)[0] == "success"
    for seed in range(5):
        result = refine(skill, env, max_trials=20, seed=seed,
                        params=RefineParams(greedy_first_trial=True))
        assert result.success and result.trials_used == 1
        assert result.skill == skill
        assert result.steps == (env.horizon,)


def test_greedy_first_trial_still_refines_a_failing_skill():
    skill = drifting_skill(1)
    env = BandEnv(1)
    results = [refine(skill, env, max_trials=60, seed=s,
                      params=RefineParams(greedy_first_trial=True)) for s in range(10)]
    assert all(r.outcomes[0] == "failure" for r in results)
    assert sum(r.success for r in results) >= 7


def test_response_exploration_scales_each_response_and_zero_holds_it():
    x = Variable("x", 0.0, 1.0)
    u0, u1 = Variable("u0", -1.0, 1.0), Variable("u1", 0.0, 10.0)
    skill = Skill("const", (x,), (u0, u1),
                  (SRU((Gaussian(0.5, 0.3),), (Gaussian(0.0, 0.2), Gaussian(5.0, 1.0)), "only"),))
    frozen = RefineParams(rate_response_mean=0, rate_response_sigma=0, rate_stimulus_mean=0,
                          rate_stimulus_sigma=0, beta=0, exploration=0.1,
                          response_exploration=(2.0, 0.0), greedy_first_trial=False)
    env = _Recorder()
    refine(skill, env, max_trials=1, max_steps=4000, seed=1, params=frozen)
    noise = np.array(env.actions) - np.array([0.0, 5.0])
    np.testing.assert_allclose(noise[:, 0].std(), 2 * 0.05 * 2, rtol=0.05)
    assert np.all(noise[:, 1] == 0.0)
    # learning: the held response's consequents never move, the explored one's do
    learning = RefineParams(rate_response_mean=1.0, rate_response_sigma=1.0, exploration=0.3,
                            clipped_reference=True, response_exploration=(1.0, 0.0),
                            greedy_first_trial=False)
    base = skill.arrays()
    for seed in range(3):
        tuned = refine(skill, _Recorder(), max_trials=1, max_steps=200, seed=seed,
                       params=learning).skill.arrays()  # the timeout's -1
        assert np.array_equal(tuned.consequent_mean[:, 1], base.consequent_mean[:, 1])
        assert np.array_equal(tuned.consequent_sigma[:, 1], base.consequent_sigma[:, 1])
        assert not np.array_equal(tuned.consequent_mean[:, 0], base.consequent_mean[:, 0])
    with pytest.raises(ValueError, match=r"expected 2 factors .*'u0', 'u1'.*but got 1"):
        refine(skill, _Recorder(), max_trials=1, max_steps=5,
               params=RefineParams(response_exploration=(1.0,)))


def test_actions_are_clipped_to_the_action_space():
    skill = drifting_skill(1, push=5.0)  # outside the action space [-1, 1]
    seen = []

    class Clipcheck(BandEnv):
        def step(self, action):
            seen.append(float(action[0]))
            return super().step(action)

    refine(skill, Clipcheck(1), max_trials=2, seed=0)
    assert max(seen) <= 1.0 and min(seen) >= -1.0


# ------------------------------------------------------------------ bad input


def test_mismatched_spaces_are_a_clear_error():
    with pytest.raises(ValueError, match=r"observation_space: expected shape \(1,\).*\(2,\)"):
        refine(drifting_skill(1), BandEnv(2), max_trials=1, seed=0)
    env = BandEnv(1)
    env.action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
    with pytest.raises(ValueError, match=r"action_space: expected shape \(1,\).*\(3,\)"):
        refine(drifting_skill(1), env, max_trials=1, seed=0)
    env.action_space = spaces.Discrete(3)
    with pytest.raises(ValueError, match="expected a gymnasium Box"):
        evaluate(drifting_skill(1), env)


def test_bad_arguments():
    skill, env = drifting_skill(1), BandEnv(1)
    with pytest.raises(ValueError, match="max_trials"):
        refine(skill, env, max_trials=0)
    with pytest.raises(ValueError, match="seed"):
        refine(skill, env, seed=-1)
    with pytest.raises(ValueError, match="max_steps"):
        refine(skill, env, max_steps=0)
    with pytest.raises(TypeError, match="RefineParams"):
        refine(skill, env, params={"beta": 0.1})
    maxed = Skill(skill.name, skill.stimuli, skill.responses, skill.srus, or_op="max")
    with pytest.raises(ValueError, match="or_op"):
        refine(maxed, env)


def test_two_stimuli_two_responses_run():
    result = refine(drifting_skill(2), BandEnv(2), max_trials=5, seed=0,
                    params=RefineParams.paper())
    assert result.trials_used == len(result.steps) <= 5
    assert result.skill.arrays().premise_mean.shape == (4, 2)
    assert len(result.critic) == 4  # one weight per SRU
    tiled = refine(drifting_skill(2), BandEnv(2), max_trials=5, seed=0)  # the default
    assert len(tiled.critic) == 8 * 7**2  # one weight per tile


def test_trials_do_not_depend_on_max_trials():
    skill = drifting_skill(1)
    paper = RefineParams.paper()  # it takes more than 3 trials here
    short = refine(skill, BandEnv(1), max_trials=3, seed=0, params=paper)
    long = refine(skill, BandEnv(1), max_trials=100, seed=0, params=paper)
    assert short.trials_used == 3 and long.trials_used > 3
    assert long.steps[:3] == short.steps[:3]
    assert long.outcomes[:3] == short.outcomes[:3]


def test_critic_terms_add_stimulus_features_that_sum_to_one():
    ahc = _one_rule_ahc(_paper(critic_terms=5))
    assert ahc.v.shape == (3 + 5,) and ahc.xbar.shape == (8,)
    _, feats, _ = ahc.forward(np.array([[0.3]]))
    assert feats.shape == (8,)
    assert feats.sum() == pytest.approx(1.0)
    assert feats[3:].argmax() == 1  # the term centred at 0.25 is nearest to 0.3
    ahc.v[:] = np.arange(8.0)
    assert ahc.forward(np.array([[0.3]]))[2] == pytest.approx(float(np.arange(8.0) @ feats))
    with pytest.raises(ValueError, match="critic_terms"):
        RefineParams(critic_terms=-1)


def test_clipped_reference_keeps_consequents_in_range():
    # the skill pushes at the action bound; every trial fails against the drift
    skill = drifting_skill(1, push=0.95)
    env = BandEnv(1, drift=-2.0)
    rates = {"rate_response_mean": 3.0, "rate_response_sigma": 0.0, "rate_stimulus_mean": 0.0,
             "rate_stimulus_sigma": 0.0, "exploration": 0.5}
    means = {}
    for clipped in (False, True):
        r = refine(skill, env, max_trials=10, seed=3,
                   params=RefineParams(clipped_reference=clipped, **rates))
        means[clipped] = r.skill.arrays().consequent_mean
    assert np.all(np.abs(means[True]) <= 1.0 + 1e-12)
    assert np.abs(means[False]).max() > 1.0  # the literal reading runs past the bound


def test_correlated_exploration_is_still_unit_per_step_and_checked():
    skill = drifting_skill(1, push=0.0)
    frozen = {"rate_response_mean": 0.0, "rate_response_sigma": 0.0, "rate_stimulus_mean": 0.0,
              "rate_stimulus_sigma": 0.0, "greedy_first_trial": False}

    class Record(BandEnv):
        def step(self, action):
            self.actions.append(float(np.asarray(action)[0]))
            return super().step(action)

    out = {}
    for rho in (0.0, 0.95):
        env = Record(1, drift=0.0, dt=1e-5, noise=0.0, horizon=4000)  # never leaves the band
        env.actions = []
        refine(skill, env, max_trials=1, seed=5,
               params=RefineParams(noise_correlation=rho, exploration=0.2, **frozen))
        a = np.array(env.actions)
        out[rho] = (a.std(), np.corrcoef(a[:-1], a[1:])[0, 1])
    # sigma_e = 0.1 at p = 0, in normalised units of a response spanning 2
    for rho, (sd, _) in out.items():
        assert sd == pytest.approx(0.2, rel=0.15), rho
    assert abs(out[0.0][1]) < 0.1 and out[0.95][1] > 0.85
    with pytest.raises(ValueError, match="noise_correlation"):
        RefineParams(noise_correlation=1.0)


def test_critic_tiles_see_the_state_through_a_tile_coding():
    from planner.features import TileCoder

    ahc = _one_rule_ahc(RefineParams(critic_tiles=4, critic_tilings=8))
    coder = TileCoder(1, 4, 8)
    assert ahc.v.shape == ahc.xbar.shape == (coder.size,)
    _, feats, p = ahc.forward(np.array([[0.3]]))
    dense = np.zeros(coder.size)
    dense[feats[0]] = feats[1]
    np.testing.assert_array_equal(dense, coder.features(np.array([0.3])))
    assert p == 0.0
    ahc.v[:] = np.arange(coder.size, dtype=float)
    assert ahc.forward(np.array([[0.3]]))[2] == pytest.approx(float(ahc.v @ dense))
    # a failure after the state 0.3 lowers the prediction there, much less far away
    ahc.v[:] = 0.0
    ahc.trace(feats)
    ahc.critic(-1.0, 0.0, 0.0)
    here = ahc.forward(np.array([[0.3]]))[2]
    near, far = ahc.forward(np.array([[0.32]]))[2], ahc.forward(np.array([[0.9]]))[2]
    assert here < near < 0.5 * here < 0.0 and far == 0.0
    # the stimulus terms' critic and the tile critic exclude each other
    with pytest.raises(ValueError, match=r"critic_terms, critic_tiles.*critic_terms=3 and "
                                         r"critic_tiles=4"):
        RefineParams(critic_tiles=4, critic_terms=3)
    with pytest.raises(ValueError, match="critic_tiles=6"):
        RefineParams(critic_terms=7)  # the default critic_tiles is 6
    assert _one_rule_ahc(RefineParams(critic_tiles=0, critic_terms=3)).coder is None
    assert _one_rule_ahc(RefineParams(critic_tiles=0, critic_terms=3)).v.shape == (3 + 3,)
    with pytest.raises(ValueError, match="critic_tilings"):
        RefineParams(critic_tiles=4, critic_tilings=0)
    assert RefineParams.paper().critic_tiles == 0


@pytest.mark.parametrize("max_size", [2**16, 16])  # the plain grids, and hashed ones
def test_tile_critic_sparse_updates_equal_the_dense_ace(max_size):
    from planner.features import TileCoder

    params = RefineParams(critic_tiles=5, critic_tilings=4, lam=0.7, beta=0.3, gamma=0.9,
                          beta_per_visit=False)  # the dense ACE below moves v by beta
    ahc = FuzzyAHC(_one_rule_ahc(params).arrays, "min", params)
    ahc.coder = TileCoder(1, 5, 4, max_size=max_size)
    for name in ("v", "xbar", "seen"):
        setattr(ahc, name, np.zeros(ahc.coder.size, dtype=getattr(ahc, name).dtype))
    v, xbar = np.zeros(ahc.coder.size), np.zeros(ahc.coder.size)
    rng = np.random.default_rng(3)
    p_old = 0.0
    for step in range(60):
        if step % 20 == 0:
            ahc.reset_traces()
            xbar[:] = 0.0
        x = np.array([[rng.random()]])
        dense = ahc.coder.features(x[0])
        _, feats, p = ahc.forward(x)
        assert p == pytest.approx(float(v @ dense), rel=1e-12, abs=1e-15)
        ahc.trace(feats)
        xbar *= 0.7
        xbar += (1.0 - 0.7) * dense
        r = -1.0 if step % 7 == 6 else 0.0
        rhat = ahc.critic(r, p, p_old)
        v += 0.3 * rhat * xbar
        np.testing.assert_array_equal(ahc.xbar, xbar)
        np.testing.assert_array_equal(ahc.v, v)
        p_old = p
    assert v.any()


@pytest.mark.parametrize("tilings", [1, 4, 8])
def test_beta_per_visit_moves_the_prediction_at_a_visited_state_by_beta_whatever_the_tilings(
        tilings):
    beta, lam = 0.5, 0.8
    x = np.array([[0.3]])
    moved = {}
    for per_visit in (False, True):
        params = RefineParams(critic_tiles=4, critic_tilings=tilings, beta=beta, lam=lam,
                              beta_per_visit=per_visit)
        ahc = _one_rule_ahc(params)
        _, feats, p = ahc.forward(x)
        ahc.trace(feats)
        rhat = ahc.critic(-1.0, 0.0, p)
        moved[per_visit] = ahc.forward(x)[2] - p
        assert rhat == -1.0
    # features sum to 1, squared norm 1 / tilings: the plain update is beta (1 - lam) / tilings
    assert moved[False] == pytest.approx(-beta * (1 - lam) / tilings)
    assert moved[True] == pytest.approx(-beta * (1 - lam))  # as one box of the ACE
    # the same as beta times the tilings
    a = _one_rule_ahc(RefineParams(critic_tiles=4, critic_tilings=tilings, beta_per_visit=True))
    b = _one_rule_ahc(RefineParams(critic_tiles=4, critic_tilings=tilings, beta=0.5 * tilings,
                                   beta_per_visit=False))
    for ahc in (a, b):
        ahc.trace(ahc.forward(x)[1])
        ahc.critic(-1.0, 0.0, 0.0)
    np.testing.assert_array_equal(a.v, b.v)
    assert a.beta == b.beta == 0.5 * tilings


def test_beta_per_visit_is_used_only_by_the_tile_critic():
    assert not RefineParams.paper().beta_per_visit
    params = replace(RefineParams.paper(), beta_per_visit=True)  # critic_tiles=0: unused
    ahc, plain = _one_rule_ahc(params), _one_rule_ahc(RefineParams.paper())
    assert ahc.coder is None and ahc.beta == plain.beta == RefineParams.paper().beta
    for a in (ahc, plain):
        a.trace(a.forward(np.array([[0.3]]))[1])
        a.critic(-1.0, 0.0, 0.0)
    np.testing.assert_array_equal(ahc.v, plain.v)
    terms = RefineParams(critic_tiles=0, critic_terms=3, beta_per_visit=True)
    assert _one_rule_ahc(terms).beta == terms.beta


def test_refine_with_a_tile_critic_learns_and_repeats():
    skill = drifting_skill(1)
    params = RefineParams(critic_tiles=8, actor_trace=0.5)
    a = refine(skill, BandEnv(1), max_trials=60, seed=2, params=params)
    b = refine(skill, BandEnv(1), max_trials=60, seed=2, params=params)
    assert a == b and a.success
    assert len(a.critic) == 8 * 9  # one weight per tile
    assert min(a.critic) < 0.0  # the critic learned to predict failure somewhere


def test_time_step_scales_gamma_and_the_traces_to_the_control_period():
    base = RefineParams(gamma=0.95, lam=0.8, actor_trace=0.9)
    timed = replace(base, time_step=0.1)
    assert timed.per_step(0.1) == base  # at the reference period the values hold
    half = timed.per_step(0.05)
    assert half.time_step is None
    # the same horizon in seconds: two steps of 0.05 s discount as one of 0.1 s
    assert half.gamma ** 2 == pytest.approx(0.95) and half.gamma > 0.95
    assert half.lam ** 2 == pytest.approx(0.8) and half.actor_trace ** 2 == pytest.approx(0.9)
    assert half.beta == base.beta and half.exploration == base.exploration
    assert base.per_step(None) is base
    with pytest.raises(ValueError, match=r"time_step: expected the environment's control"):
        timed.per_step(None)
    with pytest.raises(ValueError, match="time_step"):
        RefineParams(time_step=0.0)
    assert RefineParams.paper().time_step is None


def test_refine_takes_the_period_from_the_env():
    skill = drifting_skill(1)
    base = RefineParams(gamma=0.9, lam=0.6, actor_trace=0.5, beta=0.3)
    env_dt = BandEnv(1).dt  # 0.1 s
    same = refine(skill, BandEnv(1), max_trials=5, seed=4, params=replace(base, time_step=env_dt))
    assert same == refine(skill, BandEnv(1), max_trials=5, seed=4, params=base)
    scaled = refine(skill, BandEnv(1), max_trials=5, seed=4,
                    params=replace(base, time_step=0.5 * env_dt))
    assert scaled == refine(skill, BandEnv(1), max_trials=5, seed=4,
                            params=replace(base, gamma=0.9 ** 2, lam=0.6 ** 2,
                                                   actor_trace=0.5 ** 2))
    assert scaled != same

    no_period = BandEnv(1)
    no_period.dt = None  # type: ignore[assignment]
    with pytest.raises(ValueError, match=r"env.unwrapped.dt"):
        refine(skill, no_period, max_trials=1, params=replace(base, time_step=0.1))


@pytest.mark.parametrize("kw", [{}, {"critic_terms": 7}, {"critic_tiles": 4}])
def test_predict_gives_forwards_prediction_and_its_terms_the_same_features(kw):
    """predict(x) (the critic's value before an update, without the network's outputs) is
    forward(x)'s p bit for bit, and forward(x, terms) with predict's terms gives the same
    features as forward(x) -- the plain critic, the stimulus terms' and the tiles'."""
    ahc = _one_rule_ahc(replace(RefineParams.paper(), **kw), k=4)
    rng = np.random.default_rng(2)
    ahc.v[:] = rng.normal(size=ahc.v.shape)
    for x in rng.random((20, 1, 1)):
        f, feats, p = ahc.forward(x)
        p2, terms = ahc.predict(x)
        f3, feats3, p3 = ahc.forward(x, terms)
        assert p2 == p == p3
        if isinstance(feats, tuple):  # tiles: (index, value)
            assert all(np.array_equal(a, b) for a, b in zip(feats, feats3, strict=True))
        else:
            assert feats.tobytes() == feats3.tobytes()
        assert all(a.tobytes() == b.tobytes() for a, b in zip(f[:4], f3[:4], strict=True))
        assert f.y.tobytes() == f3.y.tobytes()


def _reference_actor(arrays, and_op, params, x, fwd, yhat, y, sigma, rhat, etrace):
    """:meth:`FuzzyAHC.actor`'s update written on separate arrays with
    :func:`rulebase.network.gradients` (its general path): the reference of the lean path."""
    from rulebase.network import gradients
    from rulebase.skill import SkillArrays
    from rulebase.types import clip

    z = (yhat - y) / sigma
    delta = params.actor_trace
    if delta > 0.0:
        g = gradients(SkillArrays(*arrays), x, -z[None, :], and_op, fwd)
        for e, ga in zip(etrace, g, strict=True):
            e *= delta
            e += (1.0 - delta) * ga
        g = [rhat * e for e in etrace]
    else:
        g = list(gradients(SkillArrays(*arrays), x, -(rhat * z)[None, :], and_op, fwd))
    if params.premise_step == "natural":
        ps2 = arrays[1] * arrays[1]
        g[0] = g[0] * ps2
        g[1] = g[1] * (0.5 * ps2)
    rates = (params.rate_stimulus_mean, params.rate_stimulus_sigma, params.rate_response_mean,
             params.rate_response_sigma)
    for i, (a, ga, rate) in enumerate(zip(arrays, g, rates, strict=True)):
        if rate:
            step = rate * ga
            if params.max_step < math.inf:
                clip(step, -params.max_step, params.max_step, out=step)
            a -= step
            if i % 2:
                np.maximum(a, params.min_sigma, out=a)
            elif i == 2 and params.clipped_reference:
                clip(a, 0.0, 1.0, out=a)


@pytest.mark.parametrize("and_op", ["min", "product"])
@pytest.mark.parametrize("kw", [{}, {"premise_step": "plain", "actor_trace": 0.0,
                                     "max_step": math.inf, "clipped_reference": False},
                                {"rate_stimulus_sigma": 0.0, "critic_terms": 3,
                                 "critic_tiles": 0}])
@pytest.mark.parametrize("shape", [(1, 1, 1), (3, 2, 2), (8, 4, 2), (16, 2, 3), (70, 4, 2)])
def test_the_lean_one_sample_path_equals_the_general_functions_bit_for_bit(and_op, kw, shape):
    """FuzzyAHC's forward, predict and actor on one sample (its lean path on (K, p) arrays,
    the arrays views of one buffer) give the floats of rulebase's forward_rows and
    gradients (their general paths on (1, K, p) arrays) and of actor's loop over the four
    arrays, step after step; with inputs far from every set and signed zeros in the
    consequents.  The last size is beyond the lean path (the general code on the views)."""
    from rulebase.inference import forward_rows
    from rulebase.skill import SkillArrays

    K, p, q = shape
    params = replace(RefineParams(), **kw)
    rng = np.random.default_rng(K * 100 + p * 10 + q)
    arrays = [rng.random((K, p)), 0.05 + rng.random((K, p)) * 0.3, rng.random((K, q)),
              0.05 + rng.random((K, q)) * 0.3]
    arrays[2][0, 0] = -0.0
    ahc = FuzzyAHC(arrays, and_op, params)
    assert ahc._lean == (K * p < 256)
    ref = [a.copy() for a in arrays]
    etrace = [np.zeros_like(a) for a in ref]
    for step in range(30):
        x = rng.random((1, p)) * (3.0 if step % 7 else 40.0) - (1.0 if step % 7 else 20.0)
        f, _feats, pred = ahc.forward(x)
        g = forward_rows(SkillArrays(*ref), x, and_op)
        for a, b in zip(f, g, strict=True):
            assert (a is None and b is None) or a.tobytes() == b.tobytes()
        p2, _ = ahc.predict(x)
        assert p2 == pred
        y = g.y[0]
        yhat = np.clip(y + rng.normal(size=q) * 0.1, 0.0, 1.0)
        rhat = float(rng.normal())
        ahc.actor(x, f, yhat, y, 0.05, rhat)
        _reference_actor(ref, and_op, params, x, g, yhat, y, 0.05, rhat, etrace)
        for a, b in zip(ahc.arrays, ref, strict=True):
            assert a.tobytes() == b.tobytes()
        for a, b in zip(ahc.etrace, etrace, strict=True):
            assert a.tobytes() == b.tobytes()
