"""benchmarks/refinement_tasks.py: the control tasks, their start skills, the table (tiny)."""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from planner import evaluate
from planner.binding import SkillBinding
from rulebase import SRU, Gaussian, Skill

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "refinement_tasks.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("refinement_tasks", BENCH)
    module = importlib.util.module_from_spec(spec)
    sys.modules["refinement_tasks"] = module  # the factories pickle by module name
    spec.loader.exec_module(module)
    return module


def _run(env, policy, seed=0):
    obs, _ = env.reset(seed=seed)
    n = 0
    while True:
        obs, _, term, trunc, info = env.step(policy(obs))
        n += 1
        if term or trunc:
            return term, trunc, bool(info["success"]), n


def test_tasks_declare_variables_and_say_success_and_failure(bench):
    for name, spec in bench.TASKS.items():
        env = spec.factory()
        names = [v.name for v in env.stimuli]
        assert env.observation_space.shape == (len(names),), name
        assert env.action_space.shape == (len(env.responses),), name
        # a skill binds by name: one SRU on the stimuli in reversed order
        rev = tuple(reversed(env.stimuli))
        sru = SRU(tuple(Gaussian(v.low + v.span / 2, v.span) for v in rev),
                  tuple(Gaussian(0.0, 0.1 * v.span) for v in env.responses), "r")
        binding = SkillBinding(Skill(name, rev, env.responses, (sru,)), env, complete=True)
        assert binding.columns.tolist() == list(range(len(names)))[::-1]
    mc, pend, cart = (bench.TASKS[n].factory() for n in ("mountaincar", "pendulum", "cartpole"))
    assert _run(mc, lambda o: np.array([0.0])) == (False, True, False, 200)  # a timeout
    assert _run(mc, lambda o: np.array([1.0 if o[1] >= 0 else -1.0]))[:3] == (True, False, True)
    assert _run(pend, lambda o: np.array([0.0]))[:3] == (True, False, False)  # it falls
    assert _run(pend, lambda o: np.array([np.clip(-10 * o[0] - 2 * o[1], -2, 2)])) \
        == (True, False, True, 200)
    assert _run(cart, lambda o: np.array([10.0]))[:3] == (True, False, False)
    assert _run(cart, cart.demonstrator) == (True, False, True, 500)


def test_start_skill_is_small_and_fails_its_first_trial(bench):
    spec = bench.TASKS["pendulum"]
    skill, n_full, first = bench.start_skill(spec, 0)
    assert skill.n_srus <= 16 and skill.n_srus < n_full and first in ("failure", "timeout")
    assert evaluate(skill, spec.factory(), seed=0)[0] == first
    assert bench.start_skill(spec, 0)[0] == skill  # seeded


def test_the_table_at_a_tiny_budget(bench, capsys):
    assert bench.main(["--seeds", "2", "--trials", "2", "--tasks", "pendulum", "--workers", "0",
                       "--params", "default", "paper", "--extra", '{"critic_tiles": 4}']) == 0
    out = capsys.readouterr().out
    rows = re.findall(r"^\| pendulum +\| (\S+) +\| +(\d)/2 \| +(\S+) \| +(\S+) \| +[\d.]+ s \|",
                      out, re.M)
    assert [r[0] for r in rows] == ["default", "paper", '{"critic_tiles":4}']


def test_bad_flags_are_clear_errors(bench, capsys):
    for argv, msg in ((["--seeds", "0"], "--seeds: expected an integer >= 1"),
                      (["--trials", "-2"], "--trials: expected an integer >= 1"),
                      (["--params", "best"], "expected 'default' or 'paper'"),
                      (["--extra", "[1]"], "expected a JSON object")):
        with pytest.raises(SystemExit):
            bench.main(argv)
        assert msg in capsys.readouterr().err
