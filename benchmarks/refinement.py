"""Speed of AHC refinement: trials and control steps per second on one core, tests per
second batched (``planner.run_tests`` stepping a chunk of tests together through the vector
environment) against one at a time, and the speed-up of ``planner.run_tests`` with 2
workers over 1.

Run: ``/work/venv/bin/python benchmarks/refinement.py [--tests N] [--seed S] [--batched-only]``;
``--rules FILE --task TASK [--angle DEG] [--trials T]`` gives the
batched rows alone for a skill of a reproduce run (e.g. experiment 2's
``circle_shared.rules`` on ``circle``: its verification's sweep) on a task of
:func:`robot.envs.make_env`.

The batched rows run ``run_tests(..., workers=0, chunk_size=c)`` in this process for
several ``c`` (1: one test at a time; the robot's tests of one chunk are stepped together)
and give the CPU seconds (``time.process_time``), tests and control steps per CPU second,
and whether the figures equal those of ``c = 1``.

Tasks measured:

- ``band``: the 1-D band task of the planner tests (tests/planner/toyenv.py), from a skill
  that fails it; 2 SRUs.  The environment is nearly free, so this is the AHC's own cost.
- ``null-8``: the example hallway skill (8 SRUs, 4 stimuli, 2 responses:
  rulebase/examples/hallway_example.rules) on an environment that returns random stimuli
  and never ends (200-step trials): the AHC's per-step cost at the paper's size.
- ``hallway``: ``fuzzy_skills/HallwayPass-v0`` from the robot package, from 60 degrees,
  with the example skill moved onto the environment's variables (heading in radians).
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import os
import sys
import time
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "planner"))

from toyenv import drifting_skill, make_band  # noqa: E402

import planner  # noqa: E402
from rulebase import load_skill  # noqa: E402

EXAMPLE = ROOT / "rulebase" / "examples" / "hallway_example.rules"


class NullEnv(gym.Env):
    """Random stimuli inside the skill's ranges; never fails, truncates after ``horizon``."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, low: Any, high: Any, n_actions: int, horizon: int = 200) -> None:
        self.low, self.high = np.asarray(low, float), np.asarray(high, float)
        self.observation_space = spaces.Box(self.low, self.high, dtype=np.float64)
        self.action_space = spaces.Box(-10.0, 10.0, (n_actions,), np.float64)
        self.horizon = horizon
        self._t = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._t = 0
        return self.np_random.uniform(self.low, self.high), {}

    def step(self, action):
        self._t += 1
        obs = self.np_random.uniform(self.low, self.high)
        return obs, 0.0, False, self._t >= self.horizon, {}


def make_null(skill_path: str) -> NullEnv:
    skill = load_skill(skill_path)
    return NullEnv([v.low for v in skill.stimuli], [v.high for v in skill.stimuli],
                   len(skill.responses))


def make_hallway() -> Any:
    return gym.make("robot:fuzzy_skills/HallwayPass-v0")  # "robot:" registers the ids


def hallway_skill(env: Any) -> Any:
    """The example skill on the environment's own variables (heading in rad, not deg)."""
    example = load_skill(EXAMPLE)
    pm, ps, cm, cs = example.arrays()
    col = example.stimulus_names.index("heading")
    pm[:, col] = np.deg2rad(pm[:, col])
    ps[:, col] = np.deg2rad(ps[:, col])
    base = dataclasses.replace(example, stimuli=tuple(env.unwrapped.stimuli),
                               responses=tuple(env.unwrapped.responses))
    return base.with_arrays((pm, ps, cm, cs))


def one_core(name: str, skill: Any, factory: Any, n_tests: int, max_trials: int, seed: int,
             options: Any = None) -> None:
    env = factory()
    trials = steps = wins = 0
    t0 = time.perf_counter()
    for s in planner.sweep_seeds(seed, n_tests):
        r = planner.refine(skill, env, max_trials=max_trials, seed=s, options=options)
        trials += r.trials_used
        steps += r.total_steps
        wins += r.success
    dt = time.perf_counter() - t0
    print(f"{name:8s} one core: {n_tests} tests, {trials} trials, {steps} steps in {dt:.2f} s: "
          f"{trials / dt:8.1f} trials/s, {steps / dt:8.0f} steps/s "
          f"({1e6 * dt / steps:.0f} us/step), {wins}/{n_tests} tests succeeded")


def batched(name: str, skill: Any, factory: Any, n_tests: int, max_trials: int, seed: int,
            options: Any = None, chunks: tuple[int, ...] = (1, 4, 8, 12, 24),
            params: Any = None) -> None:
    """Tests per CPU second of ``run_tests`` in this process by chunk size (1: one at a
    time)."""
    base = None
    for c in sorted({min(c, n_tests) for c in chunks}):
        t0 = time.process_time()
        stats = planner.run_tests(skill, factory, n_tests=n_tests, seed=seed,
                                  max_trials=max_trials, options=options, workers=0,
                                  chunk_size=c, params=params)
        dt = time.process_time() - t0
        key = (stats.figures(), [(r.steps, r.outcomes, r.critic) for r in stats.results])
        base = base or (key, dt)
        steps = sum(r.total_steps for r in stats.results)
        print(f"{name:8s} batched chunk {c:3d}: {n_tests} tests, {steps} steps in {dt:.2f} CPU s: "
              f"{n_tests / dt:6.2f} tests/s, {steps / dt:6.0f} steps/s, "
              f"{base[1] / dt:.2f}x one at a time (same results: {key == base[0]})")


def speedup(name: str, skill: Any, factory: Any, n_tests: int, max_trials: int, seed: int,
            options: Any = None, repeats: int = 3) -> None:
    times = {}
    figures = {}
    for workers in (1, 2):
        best = float("inf")
        for _ in range(repeats):  # best of: the machine may be shared
            t0 = time.perf_counter()
            stats = planner.run_tests(skill, factory, n_tests=n_tests, seed=seed,
                                      max_trials=max_trials, options=options, workers=workers)
            best = min(best, time.perf_counter() - t0)
        times[workers] = best
        figures[workers] = stats.figures()
    same = figures[1] == figures[2]
    print(f"{name:8s} run_tests {n_tests} tests (best of {repeats}): 1 worker {times[1]:.2f} s, "
          f"2 workers {times[2]:.2f} s, speed-up {times[1] / times[2]:.2f}x "
          f"on {os.cpu_count()} CPUs "
          f"(same figures: {same}; achievement rate {figures[1]['achievement_rate']:.2f})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tests", type=int, default=40)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--batched-only", action="store_true",
                    help="only the hallway's batched rows")
    ap.add_argument("--rules", default=None, help="batched rows of this skill (with --task)")
    ap.add_argument("--task", default="circle", help="make_env's task for --rules")
    ap.add_argument("--angle", type=float, default=None, help="start_angle_deg for --rules")
    ap.add_argument("--trials", type=int, default=100, help="max_trials for --rules")
    ap.add_argument("--chunks", type=int, nargs="+", default=[1, 4, 8, 16])
    args = ap.parse_args()
    if args.rules:
        from robot.experiments.stages import task_env

        opts = None if args.angle is None else {"start_angle_deg": args.angle}
        batched(Path(args.rules).stem[:8], load_skill(args.rules), task_env(args.task),
                args.tests, args.trials, args.seed, opts, tuple(args.chunks))
        return
    if args.batched_only:
        env = make_hallway()
        batched("hallway", hallway_skill(env), make_hallway, args.tests, 4, args.seed,
                {"start_angle_deg": 60})
        return

    band = drifting_skill(1)
    one_core("band", band, make_band, args.tests, 100, args.seed)
    speedup("band", band, make_band, 2 * args.tests, 100, args.seed)

    example = load_skill(EXAMPLE)
    null = functools.partial(make_null, str(EXAMPLE))
    one_core("null-8", example, null, max(2, args.tests // 10), 10, args.seed)
    speedup("null-8", example, null, max(4, args.tests // 2), 10, args.seed)

    try:
        env = make_hallway()
        skill = hallway_skill(env)
    except Exception as exc:  # the robot package may not have the environment
        print(f"hallway  skipped: {type(exc).__name__}: {exc}")
        return
    for angle in (30, 60):
        outcome, steps = planner.evaluate(skill, env, {"start_angle_deg": angle}, seed=0)
        print(f"hallway  greedy example skill from {angle} deg: {outcome} after {steps} steps")
    opts = {"start_angle_deg": 60}
    one_core("hallway", skill, make_hallway, max(2, args.tests // 10), 10, args.seed, opts)
    batched("hallway", skill, make_hallway, args.tests, 10, args.seed, opts)
    speedup("hallway", skill, make_hallway, max(4, args.tests // 4), 10, args.seed, opts)

if __name__ == "__main__":
    main()
