"""The tests of a chunk refined with stacked arrays (:func:`planner.lockstep.refine_lockstep`,
which :func:`planner.run_tests` takes on the robot's tasks): every test's result is the one
:func:`planner.refine` gives it alone, bit for bit, under the options the loop covers; the
others go to the generators."""

from __future__ import annotations

import dataclasses
from dataclasses import replace

import pytest
from test_lockstep_sweep import BARE, SKILL, WRAPPED

from planner import RefineParams, refine, run_tests, sweep_seeds
from planner.lockstep import DECLINED_PARAMS, HANDLED_PARAMS, refine_lockstep
from planner.sweep import _lockstep_env

#: Experiment 2's reading (the critic over SRUs and stimulus terms, the actor trace), with
#: more exploration so that a few trials end every way.
EXP2 = replace(RefineParams.paper(), clipped_reference=True, critic_terms=7,
               premise_step="natural", actor_trace=0.9, lam=0.8, beta=0.5, exploration=1.0)
#: Experiment 1's: capped steps, correlated noise on the turn rate only, no actor trace.
EXP1 = replace(RefineParams.paper(), clipped_reference=True, critic_terms=7,
               premise_step="natural", lam=0.8, beta=0.5, max_step=0.02, exploration=1.0,
               noise_correlation=0.5, response_exploration=(1.0, 0.0))
#: The SRUs' critic alone, a greedy first trial, timeouts bootstrapped, rates per 0.2 s,
#: the plain reference.
PLAIN = RefineParams(critic_tiles=0, greedy_first_trial=True, punish_timeout=False,
                     time_step=0.2, exploration=1.0, clipped_reference=False)
OPTIONS = {"start_angle_deg": 80}
SKILL_PRODUCT = replace(SKILL, and_op="product")


def _alone(skill, factory, params, max_steps, n_tests=5, max_trials=3):
    return [refine(skill, factory(), seed=s, max_trials=max_trials, options=OPTIONS,
                   params=params, max_steps=max_steps)
            for s in sweep_seeds(0, n_tests)]


def _same(a, b) -> None:
    assert (a.success, a.trials_used, a.steps, a.outcomes, a.seed, a.critic) == (
        b.success, b.trials_used, b.steps, b.outcomes, b.seed, b.critic)
    for x, y in zip(a.skill.arrays(), b.skill.arrays(), strict=True):
        assert x.tobytes() == y.tobytes()


@pytest.mark.parametrize(("skill", "params", "env", "max_steps"), [
    (SKILL, EXP2, "bare", 400), (SKILL, EXP1, "bare", 400), (SKILL, PLAIN, "wrapped", None),
    (SKILL_PRODUCT, EXP2, "wrapped", None), (SKILL, EXP2, "wrapped", 120),
])
def test_stacked_tests_give_each_tests_result_alone(skill, params, env, max_steps):
    factory = BARE if env == "bare" else WRAPPED
    alone = _alone(skill, factory, params, max_steps)
    envs = [factory() for _ in alone]
    vec = _lockstep_env(envs)
    got = refine_lockstep(skill, envs, vec, sweep_seeds(0, len(alone)), max_trials=3,
                          params=params, options=OPTIONS, max_steps=max_steps)
    assert got is not None  # the stacked loop, not the generators
    for a, b in zip(alone, got, strict=True):
        _same(a, b)
    st = run_tests(skill, factory, n_tests=5, seed=0, max_trials=3, options=OPTIONS,
                   params=params, max_steps=max_steps, chunk_size=3, workers=0,
                   keep_skills=True)
    for i, (a, b) in enumerate(zip(alone, st.results, strict=True)):
        assert (a.steps, a.outcomes, a.critic) == (b.steps, b.outcomes, b.critic)
        if a.success:
            for x, y in zip(a.skill.arrays(), st.skills[i].arrays(), strict=True):
                assert x.tobytes() == y.tobytes()


def test_the_stacked_tests_end_every_way():
    """(So that the cases above compare every branch: collisions, step caps and time
    limits, passes.)"""
    outcomes = {o for params, factory, ms in ((EXP2, BARE, 400), (PLAIN, WRAPPED, None))
                for r in _alone(SKILL, factory, params, ms) for o in r.outcomes}
    assert outcomes == {"success", "failure", "timeout"}


def test_callbacks_are_called_after_each_trial_of_each_test():
    calls = {}
    envs = [BARE() for _ in range(3)]
    seeds = sweep_seeds(0, 3)
    res = refine_lockstep(SKILL, envs, _lockstep_env(envs), seeds, max_trials=3, params=EXP2,
                          options=OPTIONS, max_steps=400,
                          callback=lambda t, o, n: calls.setdefault(len(calls), (t, o, n)))
    expected = sorted((t + 1, o, n) for r in res
                      for t, (o, n) in enumerate(zip(r.outcomes, r.steps, strict=True)))
    assert sorted(calls.values()) == expected


@pytest.mark.parametrize("params", [RefineParams(), replace(EXP2, rate_stimulus_sigma=0.0)])
def test_options_the_stacked_loop_does_not_cover_go_to_the_generators(params):
    envs = [BARE() for _ in range(2)]
    assert refine_lockstep(SKILL, envs, _lockstep_env(envs), sweep_seeds(0, 2), max_trials=2,
                           params=params, options=OPTIONS) is None


def test_the_stacked_loop_knows_every_refine_option():
    """A new RefineParams field must be read by the stacked loop as refine reads it, then
    named in HANDLED_PARAMS, or named in DECLINED_PARAMS (set to other than its default, its
    tests go to the generators)."""
    assert {f.name for f in dataclasses.fields(RefineParams)} == HANDLED_PARAMS | DECLINED_PARAMS
    assert not HANDLED_PARAMS & DECLINED_PARAMS


def test_an_unknown_option_at_its_default_keeps_the_stacked_loop(monkeypatch):
    """A field outside HANDLED_PARAMS at its default (which must leave refine as it was)
    keeps the stacked loop; set otherwise, the tests go to the generators."""
    import planner.lockstep as lockstep

    envs = [BARE() for _ in range(2)]
    seeds = sweep_seeds(0, 2)
    kw = {"max_trials": 1, "options": OPTIONS, "max_steps": 50}
    monkeypatch.setattr(lockstep, "HANDLED_PARAMS", HANDLED_PARAMS - {"exploration"})
    assert refine_lockstep(SKILL, envs, _lockstep_env(envs), seeds, params=replace(
        EXP2, exploration=RefineParams().exploration), **kw) is not None
    assert refine_lockstep(SKILL, envs, _lockstep_env(envs), seeds, params=EXP2, **kw) is None
