"""Sweeps of seeded tests: statistics, and independence of the executor."""

from __future__ import annotations

import functools
import math
import sys

import gymnasium as gym
import numpy as np
import pytest
from toyenv import BAND_ID, BandEnv, drifting_skill, make_band, make_band_2d

from planner import InlineExecutor, RefineParams, make_executor, refine, run_tests, sweep_seeds

SKILL = drifting_skill(1)
KW = {"n_tests": 12, "seed": 5, "max_trials": 30}


def _key(stats):
    return (stats.figures(), [r.steps for r in stats.results],
            [r.outcomes for r in stats.results], stats.skill)


@pytest.fixture(scope="module")
def serial():
    return run_tests(SKILL, make_band, workers=0, **KW)


def test_test_seeds_depend_only_on_seed_and_index():
    assert sweep_seeds(0, 3) == sweep_seeds(0, 7)[:3]
    assert sweep_seeds(0, 3) != sweep_seeds(1, 3)
    assert len(set(sweep_seeds(0, 50))) == 50


def test_statistics_are_the_papers(serial):
    assert serial.n_tests == 12 and serial.max_trials == 30 and len(serial.results) == 12
    used = [r.trials_used for r in serial.results if r.success]
    assert serial.achievement_rate == pytest.approx(len(used) / 12)
    assert serial.achievement_rate > 0.5
    assert serial.trials_mean == pytest.approx(np.mean(used))
    assert serial.trials_var == pytest.approx(np.var(used))  # population variance
    assert serial.trials_std == pytest.approx(math.sqrt(np.var(used)))
    fig = serial.figures()
    assert fig["achievement_rate"] == serial.achievement_rate and fig["tests"] == 12


def test_each_test_is_refine_with_its_seed(serial):
    seeds = sweep_seeds(5, 12)
    for i in (0, 3):
        r = refine(SKILL, BandEnv(1), max_trials=30, seed=seeds[i])
        assert serial.results[i].seed == seeds[i]
        assert serial.results[i].steps == r.steps
    assert serial.skill == refine(SKILL, BandEnv(1), max_trials=30, seed=seeds[0]).skill
    # test 0 and the successful tests keep their tuned skill, the failed ones do not
    assert all((r.skill is not None) == r.success for r in serial.results[1:])
    first = serial.first_success
    assert first is not None and first.success and first.skill is not None
    assert first is next(r for r in serial.results if r.success)


def test_serial_one_and_two_workers_agree(serial):
    one = run_tests(SKILL, make_band, workers=1, **KW)
    two = run_tests(SKILL, make_band, workers=2, **KW)
    assert _key(one) == _key(serial) == _key(two)


def test_chunking_and_a_given_executor_do_not_change_results(serial):
    with make_executor(2) as ex:
        a = run_tests(SKILL, make_band, executor=ex, chunk_size=1, **KW)
        b = run_tests(SKILL, make_band, executor=ex, chunk_size=5, **KW)
    c = run_tests(SKILL, make_band, executor=InlineExecutor(), chunk_size=12, **KW)
    assert _key(a) == _key(b) == _key(c) == _key(serial)


def test_progress_counts_every_test():
    done = []
    run_tests(SKILL, make_band, n_tests=5, seed=0, max_trials=3, workers=0, chunk_size=2,
              progress=done.append)
    assert sorted(done) == [1, 2, 2]


def test_no_success_gives_nan_statistics():
    stats = run_tests(SKILL, make_band, n_tests=3, seed=0, max_trials=2, workers=0,
                      options={"start": 1.5})
    assert stats.achievement_rate == 0.0
    assert math.isnan(stats.trials_mean) and math.isnan(stats.trials_var)
    assert stats.figures()["trials_mean"] is None


def test_partial_of_a_class_is_a_valid_factory(serial):
    stats = run_tests(SKILL, functools.partial(BandEnv, 1), workers=2, **KW)
    assert _key(stats) == _key(serial)


def test_partial_of_gymnasium_make_is_a_valid_factory(serial):
    # "module:id" imports the module that registers the id, also in a fresh worker
    factory = functools.partial(gym.make, "toyenv:" + BAND_ID)
    stats = run_tests(SKILL, factory, workers=2, **KW)
    assert _key(stats) == _key(serial)


def test_dask_local_cluster_agrees(serial):
    pytest.importorskip("distributed")
    with make_executor(2, scheduler="local") as ex:
        stats = run_tests(SKILL, make_band, executor=ex, **KW)
    assert _key(stats) == _key(serial)


def test_missing_dask_is_a_clear_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ImportError, match=r"dask\[distributed\]"):
        make_executor(2, scheduler="tcp://127.0.0.1:8786")


def test_bad_arguments_fail_early():
    with pytest.raises(ValueError, match=r"observation_space: expected shape \(1,\)"):
        run_tests(SKILL, make_band_2d, n_tests=2, seed=0, workers=0)
    with pytest.raises(ValueError, match="n_tests"):
        run_tests(SKILL, make_band, n_tests=0, seed=0)
    with pytest.raises(ValueError, match="seed"):
        run_tests(SKILL, make_band, n_tests=1, seed=-3)
    with pytest.raises(TypeError, match="env_factory"):
        run_tests(SKILL, "fuzzy_skills/HallwayPass-v0", n_tests=1, seed=0)
    with pytest.raises(ValueError, match="workers"):
        make_executor(-1)
    with pytest.raises(ValueError, match="scheduler"):
        make_executor(1, scheduler="")


def test_errors_in_a_worker_keep_their_type():
    class Broken(BandEnv):
        def step(self, action):
            raise RuntimeError("broken actuator")

    with pytest.raises(RuntimeError, match="broken actuator"):
        run_tests(SKILL, Broken, n_tests=2, seed=0, workers=0)


@pytest.mark.slow
def test_two_responses_are_learned_in_most_tests():
    stats = run_tests(drifting_skill(2), make_band_2d, n_tests=20, seed=1, max_trials=100,
                      workers=2)
    assert stats.achievement_rate >= 0.5
    assert stats.trials_mean > 1.0


def test_keep_skills_returns_every_tests_tuned_skill(serial):
    kept = run_tests(SKILL, make_band, workers=0, keep_skills=True, **KW)
    assert serial.skills is None  # the default keeps the results as they were
    assert _key(kept) == _key(serial)
    assert len(kept.skills) == 12
    seeds = sweep_seeds(5, 12)
    for i, (r, sk) in enumerate(zip(kept.results, kept.skills, strict=True)):
        assert (sk is None) == (not r.success)
        if i in (0, 1, 5) and sk is not None:
            assert sk == refine(SKILL, BandEnv(1), max_trials=30, seed=seeds[i]).skill
    assert any(sk is not None for sk in kept.skills[1:])
    two = run_tests(SKILL, make_band, workers=2, keep_skills=True, **KW)
    assert two.skills == kept.skills
    with pytest.raises(TypeError, match="keep_skills"):
        run_tests(SKILL, make_band, workers=0, keep_skills="yes", **KW)


def test_a_tile_critic_gives_the_same_figures_with_one_and_two_workers():
    params = RefineParams(critic_tiles=6, actor_trace=0.5)
    kw = {**KW, "n_tests": 6}
    one = run_tests(SKILL, make_band, workers=1, params=params, **kw)
    two = run_tests(SKILL, make_band, workers=2, params=params, **kw)
    assert _key(one) == _key(two)


def test_sweeps_started_together_give_what_each_gives_alone(serial):
    """start_tests submits at once: sweeps started before any is collected share the
    workers and give the figures run_tests gives; a cancelled sweep cannot be collected."""
    from planner.sweep import start_tests

    other = {**KW, "seed": 6}
    with make_executor(2) as ex:
        a = start_tests(SKILL, make_band, executor=ex, **KW)
        b = start_tests(SKILL, make_band, executor=ex, **other)
        dropped = start_tests(SKILL, make_band, executor=ex, **KW)
        dropped.cancel()
        assert _key(b.result()) == _key(run_tests(SKILL, make_band, workers=0, **other))
        assert _key(a.result()) == _key(serial)
        assert a.result() is a.result()
    with pytest.raises(RuntimeError, match="cancelled"):
        dropped.result()
