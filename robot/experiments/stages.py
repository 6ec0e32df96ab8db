"""The stages the experiments share: seeds, task environments, demonstrations, FALCON
learning, the resolution tree and its levels, refinement tests and the figures of each.

Each stage computes and returns values (frozen dataclasses); none writes a file
(:mod:`robot.experiments.artefacts` does).

Notes
-----
Every stage's seed derives from the experiment's one seed through
:class:`numpy.random.SeedSequence` (:func:`spawn_seeds`), so a stage's result does not depend
on what ran before it, nor on the executor of the tests.
"""

from __future__ import annotations

import concurrent.futures as cf
import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType

import gymnasium as gym
import networkx as nx
import numpy as np

from planner import RefineParams
from planner.sweep import PendingSweep, SweepStats, start_tests
from rulebase import Skill, SkillLearner, resolution_tree
from rulebase.constraints import Interval, check
from rulebase.resolution import tree_levels
from rulebase.types import FloatArray

from ..demonstrators import make_demonstrator, record_demonstrations
from ..envs import HALLWAY_WORLD, make_env
from ..simulate import EpisodeResult

__all__ = [
    "GRADED_RULE",
    "HALLWAY_WORLD",
    "Demonstrations",
    "EpisodeFigures",
    "LearningFigures",
    "Progress",
    "Resolution",
    "SweepFigures",
    "check_run",
    "demonstrate",
    "hallway_env",
    "learn",
    "no_progress",
    "rbt",
    "refinement_tests",
    "seed_of",
    "spawn_seeds",
    "start_refinement_tests",
    "task_env",
]

#: ``progress(stage, n)`` after each piece of work.
Progress = Callable[[str, int], object]

#: The hallway rule as a person steers (:class:`robot.demonstrators.HallwayDemonstrator`
#: parameters): memoryless, the turn away graded from 0 at 0.9 m from the nearer wall to
#: full at 0.45 m, nothing that turns it back to the hallway's direction (experiments 1 and 3;
#: docs/readings/experiment1.md).
GRADED_RULE: Mapping[str, object] = MappingProxyType(
    {"follow_through": False, "graded": True, "near": 0.9, "close": 0.45, "front": 1.3})


def no_progress(stage: str, n: int) -> None:
    """The default ``progress``: report nothing."""


def seed_of(seq: np.random.SeedSequence) -> int:
    """The first 32-bit word of ``seq``'s state, as an int seed."""
    return int(seq.generate_state(1)[0])


def spawn_seeds(seed: int | np.random.SeedSequence, n: int) -> tuple[int, ...]:
    """``n`` independent int seeds spawned from ``seed``.

    Examples
    --------
    >>> a = spawn_seeds(0, 3)
    >>> len(set(a)), a == spawn_seeds(0, 3)
    (3, True)
    """
    seq = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return tuple(seed_of(s) for s in seq.spawn(n))


def task_env(task: str, **kwargs: object) -> Callable[[], gym.Env]:
    """A picklable factory of fresh ``task`` environments (:func:`robot.envs.make_env`), for
    process pools and Dask."""
    return functools.partial(make_env, task, **kwargs)


def hallway_env(**world: object) -> gym.Env:
    """A fresh environment of experiment 1's hallway, :data:`HALLWAY_WORLD` updated by
    ``world`` (module level, so process pools and Dask can pickle it)."""
    return make_env("hallway", **{**HALLWAY_WORLD, **world})


@dataclass(frozen=True)
class Demonstrations:
    """Demonstrations at 10 Hz: stimuli ``X`` (n, p), responses ``Y`` (n, q), column names."""

    X: FloatArray
    Y: FloatArray
    names: tuple[str, ...]

    @property
    def samples(self) -> int:
        return int(self.X.shape[0])

    @property
    def seconds(self) -> float:
        return float(self.X.shape[0] * 0.1)


def demonstrate(task: str, *, seconds: float, seed: int, demonstrator: Mapping[str, object],
                env_kwargs: Mapping[str, object] | None = None,
                start_angles: tuple[float, ...] | None = None) -> Demonstrations:
    """``seconds`` of ``task``'s demonstrator (``demonstrator``: its parameters) at 10 Hz."""
    demo = make_demonstrator(task, seed=seed, **demonstrator)
    kwargs: dict[str, object] = {}
    if env_kwargs is not None:
        kwargs["env_kwargs"] = dict(env_kwargs)
    if start_angles is not None:
        kwargs["start_angles"] = start_angles
    X, Y, names = record_demonstrations(task, seconds=seconds, seed=seed, demonstrator=demo,
                                        **kwargs)
    return Demonstrations(X, Y, tuple(names))


@dataclass(frozen=True)
class LearningFigures:
    """What FALCON learned: SRUs, candidate rules, epochs, training RMSE per response."""

    initial_srus: int
    candidate_rules: int
    epochs: int
    rmse: tuple[float, ...] | None
    rmse_fraction_of_range: tuple[float, ...] | None

    @classmethod
    def of(cls, learner: SkillLearner) -> LearningFigures:
        skill = learner.skill_
        rmse = getattr(learner, "rmse_", None)
        values = None if rmse is None else tuple(float(v) for v in np.atleast_1d(rmse))
        return cls(
            initial_srus=skill.n_srus,
            candidate_rules=int(learner.n_candidate_rules_),
            epochs=int(learner.n_iter_),
            rmse=values,
            rmse_fraction_of_range=None if values is None else tuple(
                v / r.span for v, r in zip(values, skill.responses, strict=True)),
        )

    def summary(self) -> dict[str, object]:
        return {"initial_srus": self.initial_srus, "candidate_rules": self.candidate_rules,
                "epochs": self.epochs,
                "rmse": None if self.rmse is None else list(self.rmse),
                "rmse_fraction_of_range": None if self.rmse_fraction_of_range is None
                else list(self.rmse_fraction_of_range)}


def learn(demos: Demonstrations, env: gym.Env, *, name: str, seed: int,
          params: Mapping[str, object]) -> SkillLearner:
    """The fitted :class:`rulebase.SkillLearner` (``params``) on ``env``'s variables."""
    learner = SkillLearner(random_state=seed, name=name, **params)
    return learner.fit(demos.X, demos.Y, stimuli=env.stimuli, responses=env.responses)


def rbt(skill: Skill, X: FloatArray, *, seed: int, ranges: str) -> nx.DiGraph:
    """The resolution tree of ``skill``, its distances normalised over ``"data"`` (the
    range of the demonstrations ``X``) or ``"variables"`` (the stimuli's ranges)."""
    if ranges not in ("data", "variables"):
        raise ValueError(f"ranges: expected 'data' or 'variables', but got {ranges!r}")
    data = np.c_[X.min(axis=0), X.max(axis=0)] if ranges == "data" else None
    return resolution_tree(skill, seed=seed, ranges=data)


@dataclass(frozen=True)
class Resolution:
    """A skill's resolution levels: SRUs -> skill, the tree's leaves and dummy SRUs."""

    levels: Mapping[int, Skill]
    leaves: int
    dummies: int

    @classmethod
    def of(cls, skill: Skill, tree: nx.DiGraph) -> Resolution:
        levels = tree_levels(tree)
        return cls(MappingProxyType(dict(levels)), max(levels), max(levels) - skill.n_srus)

    @property
    def sizes(self) -> list[int]:
        """The levels' numbers of SRUs, largest first."""
        return sorted(self.levels, reverse=True)

    def summary(self) -> dict[str, object]:
        return {"leaves": self.leaves, "dummies": self.dummies, "levels": self.sizes}


@dataclass(frozen=True)
class SweepFigures:
    """Figures of a sweep of refinement tests (:func:`planner.run_tests`)."""

    __test__ = False  # not a pytest class

    tests: int
    max_trials: int
    achievement_rate: float
    trials_mean: float | None
    trials_var: float | None
    trials_used: tuple[int | None, ...]
    success: tuple[bool, ...] = ()

    @classmethod
    def of(cls, stats: SweepStats) -> SweepFigures:
        f = stats.figures()
        return cls(f["tests"], f["max_trials"], f["achievement_rate"], f["trials_mean"],
                   f["trials_var"], tuple(f["trials_used"]), tuple(f["success"]))

    def summary(self) -> dict[str, object]:
        return {"tests": self.tests, "max_trials": self.max_trials,
                "achievement_rate": self.achievement_rate, "trials_mean": self.trials_mean,
                "trials_var": self.trials_var, "trials_used": list(self.trials_used)}


def refinement_tests(skill: Skill, factory: Callable[[], gym.Env], *, n_tests: int, seed: int,
                     max_trials: int, params: RefineParams | None, max_steps: int | None,
                     executor: cf.Executor,
                     start_angle_deg: float | None = None) -> SweepStats:
    """:func:`planner.run_tests` of ``skill`` (from ``start_angle_deg``, if given)."""
    return start_refinement_tests(skill, factory, n_tests=n_tests, seed=seed,
                                  max_trials=max_trials, params=params, max_steps=max_steps,
                                  executor=executor, start_angle_deg=start_angle_deg).result()


def start_refinement_tests(skill: Skill, factory: Callable[[], gym.Env], *, n_tests: int,
                           seed: int, max_trials: int, params: RefineParams | None,
                           max_steps: int | None, executor: cf.Executor,
                           start_angle_deg: float | None = None) -> PendingSweep:
    """:func:`refinement_tests` submitted (:func:`planner.sweep.start_tests`): sweeps
    started together share the executor's workers; ``.result()`` collects one."""
    options = None if start_angle_deg is None else {"start_angle_deg": start_angle_deg}
    return start_tests(skill, factory, n_tests=n_tests, seed=seed, max_trials=max_trials,
                       options=options, params=params, max_steps=max_steps, executor=executor)


@dataclass(frozen=True)
class EpisodeFigures:
    """How a greedy episode went: passed, heading reversals per metre, sweep (m), the turn
    command's variation per metre."""

    first_trial_success: bool
    zigzag: float
    sweep_m: float
    command_variation: float

    @classmethod
    def of(cls, r: EpisodeResult) -> EpisodeFigures:
        return cls(bool(r.success), float(r.zigzag), float(r.sweep), float(r.command_variation))

    def summary(self) -> dict[str, object]:
        return {"first_trial_success": self.first_trial_success, "zigzag": self.zigzag,
                "sweep_m": self.sweep_m, "command_variation": self.command_variation}



def check_run(config: object, kind: type, seed: object) -> int:
    """``seed`` as an int, after checking that ``config`` is a ``kind`` and ``seed`` an
    integer >= 0 (clear errors before any work)."""
    if not isinstance(config, kind):
        raise TypeError(f"config: expected an {kind.__name__}, but got {config!r}")
    return int(check(seed, Interval(int, 0, None), "seed"))
