"""AHC refinement on standard Gymnasium control tasks that are not the robot's.

Each task is a small wrapper over a Gymnasium classic-control environment that declares its
stimuli and responses as :class:`rulebase.Variable` (``env.unwrapped.stimuli`` /
``responses``, as ``robot/envs.py`` does), ends a trial in failure (``terminated`` without
``info["success"]``) or success (``info["success"] = True``), and has a weak hand-written
demonstrator.  The start skill of a task is learned from the demonstrator's actions
(:class:`rulebase.SkillLearner`) and reduced by the resolution tree
(:func:`rulebase.resolution_levels`) to the largest level of at most 16 SRUs whose greedy
first trial fails.  Every task then runs ``--seeds`` tests of up to ``--trials`` trials
(:func:`planner.run_tests`) under each parameter set and prints a table of successes, trials
used (mean and population variance over the successful tests) and wall time.

Tasks:

- ``mountaincar``: MountainCarContinuous-v0's dynamics; success is the goal within 200
  steps, a timeout (punished as a failure by the critic) otherwise.  Demonstrator: push
  with half the force in the direction of motion (it reaches the goal in time in about 6
  of 10 starts).
- ``pendulum``: Pendulum-v1 balanced from near upright (angle within 0.3 rad, rate within
  0.5 rad/s); failure beyond 0.6 rad, success after 200 steps (10 s).  Demonstrator: a
  proportional torque without damping, ``-6 angle`` (it keeps the pendulum swinging).
- ``cartpole``: CartPole-v1's dynamics with a continuous force in [-10, 10] N; failure as
  CartPole's (pole beyond 12 degrees, cart beyond 2.4 m), success after 500 steps.
  Demonstrator: a PD law on the pole alone, blind to the cart.

Run::

    PYTHONPATH=$PWD /work/venv/bin/python benchmarks/refinement_tasks.py --seeds 10 \\
        --trials 100 --tasks mountaincar pendulum cartpole --params default paper \\
        --extra '{"critic_tiles": 6}'

``--params`` names parameter sets (``default``: ``RefineParams()``, ``paper``:
``RefineParams.paper()``); each ``--extra`` JSON object of RefineParams fields is one more.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from planner import RefineParams, evaluate, run_tests
from rulebase import SkillLearner, Variable, resolution_levels
from rulebase.skill import Skill

__all__ = ["TASKS", "CartPoleTask", "MountainCarTask", "PendulumTask", "TaskSpec", "main",
           "run_table", "start_skill"]


class _Task(gym.Env):
    """Common machinery: declared Variables, Box spaces from them, a step limit, the control
    period ``dt`` in seconds (what ``RefineParams(time_step=...)`` scales by)."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}
    stimuli: tuple[Variable, ...]
    responses: tuple[Variable, ...]
    horizon: int
    dt: float

    def _spaces(self) -> None:
        self.observation_space = spaces.Box(
            np.array([v.low for v in self.stimuli]), np.array([v.high for v in self.stimuli]),
            dtype=np.float64)
        self.action_space = spaces.Box(
            np.array([v.low for v in self.responses]),
            np.array([v.high for v in self.responses]), dtype=np.float64)
        self._t = 0

    def _obs(self, s: Sequence[float]) -> np.ndarray:
        lo, hi = self.observation_space.low, self.observation_space.high
        return np.clip(np.asarray(s, dtype=np.float64), lo, hi)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """The inner task's own start, seeded; the step count from 0."""
        super().reset(seed=seed)
        obs, _ = self.inner.reset(seed=seed)
        self._t = 0
        return self._obs(obs), {}

    def demonstrator(self, obs: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError


class MountainCarTask(_Task):
    """MountainCarContinuous-v0: reach the goal within ``horizon`` steps."""

    def __init__(self, horizon: int = 200) -> None:
        self.inner = gym.make("MountainCarContinuous-v0").unwrapped
        self.stimuli = (Variable("position", -1.2, 0.6), Variable("velocity", -0.07, 0.07))
        self.responses = (Variable("force", -1.0, 1.0),)
        self.horizon = horizon
        # its dynamics have no time unit; Gymnasium shows one step per frame at render_fps
        self.dt = 1.0 / float(self.inner.metadata["render_fps"])  # 1/30 s
        self._spaces()

    def step(self, action: Any):
        obs, _, reached, _, _ = self.inner.step(np.asarray(action, dtype=np.float32))
        self._t += 1
        success = bool(reached)
        return (self._obs(obs), 0.0, success, not success and self._t >= self.horizon,
                {"success": success})

    def demonstrator(self, obs: np.ndarray) -> np.ndarray:
        """Push with half the force in the direction of motion (right when at rest)."""
        return np.array([0.5 if obs[1] >= 0.0 else -0.5])


class PendulumTask(_Task):
    """Pendulum-v1 balanced from near upright: fail beyond ``limit`` rad, succeed after
    ``horizon`` steps."""

    def __init__(self, horizon: int = 200, limit: float = 0.6) -> None:
        self.inner = gym.make("Pendulum-v1").unwrapped
        self.limit = limit
        self.stimuli = (Variable("angle", -limit, limit), Variable("rate", -4.0, 4.0))
        self.responses = (Variable("torque", -2.0, 2.0),)
        self.horizon = horizon
        self.dt = float(self.inner.dt)  # 0.05 s
        self._spaces()

    def _state(self) -> np.ndarray:
        th, thdot = self.inner.state
        return np.array([(th + math.pi) % (2 * math.pi) - math.pi, thdot])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        gym.Env.reset(self, seed=seed)  # its own start, not _Task's (the inner one's)
        self.inner.reset(seed=seed)
        self.inner.state = np.array([self.np_random.uniform(-0.3, 0.3),
                                     self.np_random.uniform(-0.5, 0.5)])
        self._t = 0
        return self._obs(self._state()), {}

    def step(self, action: Any):
        self.inner.step(np.asarray(action, dtype=np.float32).reshape(1))
        self._t += 1
        s = self._state()
        failed = bool(abs(s[0]) > self.limit)
        success = not failed and self._t >= self.horizon
        return self._obs(s), 0.0, failed or success, False, {"success": success}

    def demonstrator(self, obs: np.ndarray) -> np.ndarray:
        """A proportional torque without damping: ``-6 angle``."""
        return np.array([np.clip(-6.0 * obs[0], -2.0, 2.0)])


class CartPoleTask(_Task):
    """CartPole-v1 with a continuous force: succeed after ``horizon`` steps."""

    def __init__(self, horizon: int = 500) -> None:
        self.inner = gym.make("CartPole-v1").unwrapped
        self.stimuli = (Variable("x", -2.4, 2.4), Variable("x_dot", -3.0, 3.0),
                        Variable("theta", -0.21, 0.21), Variable("theta_dot", -3.5, 3.5))
        self.responses = (Variable("force", -10.0, 10.0),)
        self.horizon = horizon
        self.dt = float(self.inner.tau)  # 0.02 s
        self._spaces()

    def step(self, action: Any):
        f = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -10.0, 10.0))
        self.inner.force_mag = abs(f)  # CartPole pushes +-force_mag; its sign is the action
        obs, _, failed, _, _ = self.inner.step(1 if f > 0.0 else 0)
        self._t += 1
        success = not failed and self._t >= self.horizon
        return self._obs(obs), 0.0, bool(failed) or success, False, {"success": success}

    def demonstrator(self, obs: np.ndarray) -> np.ndarray:
        """A PD law on the pole alone, blind to the cart: ``40 theta + 4 theta_dot``."""
        return np.array([np.clip(40.0 * obs[2] + 4.0 * obs[3], -10.0, 10.0)])


def make_mountaincar() -> MountainCarTask:
    """The mountain-car task (a picklable env factory)."""
    return MountainCarTask()


def make_pendulum() -> PendulumTask:
    """The pendulum task (a picklable env factory)."""
    return PendulumTask()


def make_cartpole() -> CartPoleTask:
    """The cart-pole task (a picklable env factory)."""
    return CartPoleTask()


@dataclass(frozen=True)
class TaskSpec:
    """A benchmark task: its env factory and how its start skill is learned."""

    name: str
    factory: Callable[[], _Task]
    demo_episodes: int = 30
    demo_noise: float = 0.3  # exploration of the demonstrations, fraction of the action span
    stimulus_terms: int = 5
    response_terms: int = 7


TASKS: dict[str, TaskSpec] = {
    "mountaincar": TaskSpec("mountaincar", make_mountaincar),
    "pendulum": TaskSpec("pendulum", make_pendulum),
    "cartpole": TaskSpec("cartpole", make_cartpole, demo_episodes=8, stimulus_terms=4),
}


def demonstrations(spec: TaskSpec, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """States visited by the demonstrator with exploration noise, and its (noise-free)
    actions there."""
    env = spec.factory()
    rng = np.random.default_rng(seed)
    span = env.action_space.high - env.action_space.low
    X, Y = [], []
    for ep in range(spec.demo_episodes):
        obs, _ = env.reset(seed=seed * 1000 + ep)
        done = False
        while not done:
            a = env.demonstrator(obs)
            X.append(obs)
            Y.append(a)
            noisy = np.clip(a + spec.demo_noise * span * rng.standard_normal(a.shape),
                            env.action_space.low, env.action_space.high)
            obs, _, term, trunc, _ = env.step(noisy)
            done = term or trunc
    return np.array(X), np.array(Y)


def start_skill(spec: TaskSpec, seed: int = 0, max_srus: int = 16) -> tuple[Skill, int, str]:
    """The task's start skill: learned from the demonstrations, reduced to the largest level
    of at most ``max_srus`` SRUs whose greedy first trial (reset seed 0) is not a success.

    Returns the skill, the number of SRUs learned, and the outcome of its first trial.
    """
    X, Y = demonstrations(spec, seed)
    env = spec.factory()
    learner = SkillLearner(n_stimulus_terms=spec.stimulus_terms,
                           n_response_terms=spec.response_terms, and_op="product", epochs=60,
                           random_state=seed, name=spec.name)
    learner.fit(X, Y, stimuli=env.stimuli, responses=env.responses)
    full = learner.skill_
    levels = resolution_levels(full, seed)
    for n in sorted((n for n in levels if n <= max_srus), reverse=True):
        skill = levels[n]
        outcome = evaluate(skill, env, seed=0)[0]
        if outcome != "success":
            return skill, full.n_srus, outcome
    raise RuntimeError(f"task {spec.name}: every level of at most {max_srus} SRUs passes its "
                       "first trial; expected a start skill that fails")


def parse_params(names: Sequence[str], extra: Sequence[str]) -> dict[str, RefineParams]:
    """The named parameter sets and the JSON ones."""
    out: dict[str, RefineParams] = {}
    for n in names:
        if n == "default":
            out[n] = RefineParams()
        elif n == "paper":
            out[n] = RefineParams.paper()
        else:
            raise ValueError(f"--params: expected 'default' or 'paper', but got {n!r}")
    for text in extra:
        fields = json.loads(text)
        if not isinstance(fields, dict):
            raise ValueError(f"--extra: expected a JSON object of RefineParams fields, "
                             f"but got {text!r}")
        out[json.dumps(fields, sort_keys=True, separators=(",", ":"))] = RefineParams(**fields)
    return out


def run_table(tasks: Sequence[str], params: dict[str, RefineParams], seeds: int, trials: int,
              workers: int = 2, seed: int = 0, out: Callable[[str], Any] = print
              ) -> list[dict[str, Any]]:
    """Run every task under every parameter set; print and return the table's rows."""
    rows = []
    for name in tasks:
        spec = TASKS[name]
        t0 = time.perf_counter()
        skill, n_full, first = start_skill(spec, seed)
        out(f"{name}: {n_full} SRUs learned, start skill {skill.n_srus} SRUs, greedy first "
            f"trial {first} ({time.perf_counter() - t0:.1f} s)")
        for label, p in params.items():
            t0 = time.perf_counter()
            st = run_tests(skill, spec.factory, n_tests=seeds, seed=seed, max_trials=trials,
                           params=p, workers=workers)
            wall = time.perf_counter() - t0
            row = {"task": name, "params": label, "srus": skill.n_srus,
                   "successes": sum(r.success for r in st.results), "seeds": seeds,
                   "trials_mean": st.trials_mean, "trials_var": st.trials_var,
                   "first_trial": [r.outcomes[0] for r in st.results], "wall_s": wall,
                   "used": [r.trials_used if r.success else None for r in st.results]}
            rows.append(row)
            out(f"| {name:11s} | {label[:60]:60s} | {row['successes']:2d}/{seeds} | "
                f"{st.trials_mean:6.2f} | {st.trials_var:8.2f} | {wall:6.1f} s | {row['used']}")
            sys.stdout.flush()
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="tests per task (default 10)")
    ap.add_argument("--trials", type=int, default=100, help="trials per test (default 100)")
    ap.add_argument("--tasks", nargs="+", default=list(TASKS), choices=list(TASKS))
    ap.add_argument("--params", nargs="*", default=["default", "paper"],
                    help="named parameter sets: default, paper")
    ap.add_argument("--extra", action="append", default=[],
                    help="a JSON object of RefineParams fields (repeatable)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0, help="seed of the sweeps and start skills")
    args = ap.parse_args(argv)
    for flag in ("seeds", "trials"):
        if getattr(args, flag) < 1:
            ap.error(f"--{flag}: expected an integer >= 1, but got {getattr(args, flag)}")
    if args.workers < 0:
        ap.error(f"--workers: expected an integer >= 0, but got {args.workers}")
    try:
        params = parse_params(args.params, args.extra)
    except (ValueError, TypeError) as exc:
        ap.error(str(exc))
    print("| task | params | successes | trials mean | trials var | wall | trials used |")
    run_table(args.tasks, params, args.seeds, args.trials, args.workers, args.seed)
    return 0


if __name__ == "__main__":
    sys.exit(main())
