"""Experiment 2 of the paper (§5.2): travelling around an ellipse and a circle, and their
common SRUs.

:func:`run` computes, :func:`write` writes the files:

1. demonstrations of the orbit follower (:class:`robot.demonstrators.OrbitFollower`, "keep
   the obstacle on the right at about 0.8 m") around the ellipse and around the circle;
2. each skill learned by FALCON (:class:`rulebase.SkillLearner`);
3. each skill's resolution binary tree, and every level run once, greedily, from the
   environments' default start (0.8 m from the edge, along the direction of travel);
4. each skill's level chosen (the paper's sizes, :data:`robot.experiments.paper.PAPER`) and
   refined by the adaptive heuristic critic over independent tests (:func:`planner.run_tests`);
   the refined skill is the tuned skill of the first test that succeeded;
5. the number of common-SRU candidates of the two refined skills against the ``S_rule``
   threshold (:func:`planner.verify.candidate_table`);
6. :func:`planner.verify.find_common_srus`: lower the threshold by 0.01 from the highest
   ``S_rule``, merge each candidate (eq. 1) in both skills, verify it by refinement tests on
   both tasks, keep it only if both achievement rates reach ``required_rate``;
7. one greedy lap of the demonstrator, the refined skill and the skill with the shared SRUs
   on each task's obstacle and on a smaller one (scale :data:`SMALLER_SCALE`, Fig. 16(e)-(h)).

:func:`write` writes the demonstrations, the rule files of both skills before and after
sharing, the skill graph with the shared SRUs, the figures (Figs. 16-17 as trajectories, the
common SRUs against the threshold) and MCAP logs of the shared skills' laps.

Notes
-----
Readings of the paper taken here (docs/readings/experiment2.md):

- skill a is the ellipse, b the circle: the harder task is verified first, so that a merge
  that breaks it is reverted without testing the circle;
- the paper's level of each skill is used if its refinement tests reach ``level_rate``;
  otherwise the next larger level, and so on; if none does, the level with the highest rate
  (the smaller on a tie);
- every trial of a refinement or verification test starts from a random pose drawn from the
  trial's seed (the environments' default), not from one fixed pose;
- the AHC's parameters are the library's default, ``RefineParams()`` (experiment2.md, "One
  parameter set");
- the threshold table counts the greedy one-to-one candidates of the two refined skills
  before verification, at every 0.01 from the highest ``S_rule`` down to 0 and at the
  paper's four thresholds.
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from planner import InlineExecutor, RefineParams, RefineResult, evaluate
from planner.verify import CommonSRUResult, candidate_table, find_common_srus
from rulebase import Skill, SkillGraph
from rulebase.common import similarity_matrix
from rulebase.constraints import (
    Boolean,
    Custom,
    Interval,
    Options,
    ParameterError,
    Tuple,
    check,
    validate,
)

from ..demonstrators import make_demonstrator
from ..envs import make_env
from ..plotting import plot_trajectories
from ..simulate import EpisodeResult, run_episode
from .artefacts import Artefacts
from .paper import PAPER
from .params import LearnerParams, OrbitDemonstratorParams, params_of, part
from .stages import (
    Demonstrations,
    LearningFigures,
    Progress,
    Resolution,
    SweepFigures,
    check_run,
    demonstrate,
    learn,
    no_progress,
    rbt,
    refinement_tests,
    seed_of,
    spawn_seeds,
    task_env,
)

__all__ = [
    "SMALLER_SCALE",
    "TASKS",
    "Exp2Config",
    "Experiment2Result",
    "Levels",
    "demonstrator",
    "planned_stages",
    "run",
    "stage_seeds",
    "write",
]

log = logging.getLogger(__name__)

#: The two tasks, skill a first.
TASKS = ("ellipse", "circle")

#: Scale of the smaller ellipse and circle of the paper's Fig. 16(e)-(h) (the "smaller
#: circle" of :class:`robot.envs.CircleTravelEnv`).
SMALLER_SCALE = 0.6


@dataclass(frozen=True)
class Levels:
    """The wanted number of SRUs of each task's skill (``levels[task]`` reads one)."""

    ellipse: int
    circle: int

    def __post_init__(self) -> None:
        for t in TASKS:
            object.__setattr__(self, t, check(getattr(self, t), Interval(int, 1, None),
                                              f"Levels {t}"))

    def __getitem__(self, task: str) -> int:
        if task not in TASKS:
            raise KeyError(task)
        return int(getattr(self, task))


@dataclass(frozen=True)
class Exp2Config:
    """Settings of experiment 2 (the paper's budgets are the defaults of the full run).

    Attributes
    ----------
    demo_seconds : float
        Demonstration time per task (s, at 10 Hz).
    levels : Levels
        The wanted number of SRUs of each skill (the paper's: ellipse 16, circle 8; a dict
        of both is built into one).
    n_tests, max_trials : int
        Refinement tests of each skill and of each verification, and their trial limit
        (the paper, in simulation: 100 x 100).
    required_rate : float
        A common SRU is kept if both tasks reach this achievement rate (the paper: 1).
    level_rate : float
        A level is used if its refinement reaches this rate (see the module's Notes).
    max_steps : int or None
        Cap on the control steps of a trial (None: the environments' 90 s per lap).
    learner : LearnerParams
        Parameters of :class:`rulebase.SkillLearner` (a dict is built into one).
    demonstrator : OrbitDemonstratorParams
        Parameters of :class:`robot.demonstrators.OrbitFollower` (a dict is built into one).
    refine_params : RefineParams or None
        The AHC's parameters (None: ``RefineParams()``); default ``RefineParams()``.
    method : {"lin-lee", "exact"}
        ``|A n B|`` of ``S_rule``.
    verify_thresholds : tuple of float or None
        The thresholds of the verified search (None: every 0.01 from the highest
        ``S_rule`` down, the paper's procedure); e.g. ``(0.4, 0.38, 0.27, 0.05)``.
    rematch : bool
        :func:`planner.verify.find_common_srus`'s ``rematch``: let the SRUs of a reverted
        pair find other partners (default False: the fixed greedy matching).
    plots : bool
        Write the figures and MCAP logs (the JSON figures do not depend on it).
    """

    demo_seconds: float = 240.0
    levels: Levels = field(default_factory=lambda: Levels(**PAPER.experiment2.levels))
    n_tests: int = 100
    max_trials: int = 100
    required_rate: float = 1.0
    level_rate: float = 1.0
    max_steps: int | None = None
    learner: LearnerParams = field(default_factory=LearnerParams)
    demonstrator: OrbitDemonstratorParams = field(default_factory=OrbitDemonstratorParams)
    refine_params: RefineParams | None = field(default_factory=RefineParams)
    method: str = "lin-lee"
    verify_thresholds: tuple[float, ...] | None = None
    rematch: bool = False
    plots: bool = True

    @classmethod
    def quick(cls) -> Exp2Config:
        """4 tests x 15 trials."""
        return cls(n_tests=4, max_trials=15)

    def __post_init__(self) -> None:
        validate(self, EXP2_CONSTRAINTS, "Exp2Config")

    def budget(self) -> dict[str, object]:
        """The tests, trials, rates and levels (``experiment2.budget`` of ``summary.json``)."""
        return {"demo_seconds": float(self.demo_seconds), "n_tests": int(self.n_tests),
                "max_trials": int(self.max_trials), "required_rate": float(self.required_rate),
                "level_rate": float(self.level_rate), "rematch": self.rematch,
                "levels": {t: int(self.levels[t]) for t in TASKS}}


def _levels(value: object, label: str) -> Levels:
    """``value`` (a :class:`Levels` or a dict of a level per task) as a :class:`Levels`."""
    if isinstance(value, Levels):
        return value
    if not isinstance(value, Mapping) or set(value) != set(TASKS):
        raise ParameterError(f"{label}: expected a level for each of {TASKS}, "
                             f"but got {value!r}")
    return Levels(**{t: check(value[t], Interval(int, 1, None), f"{label}[{t!r}]")
                     for t in TASKS})


#: :class:`Exp2Config`'s declared constraints (:func:`rulebase.constraints.validate`).
EXP2_CONSTRAINTS: Mapping[str, object] = MappingProxyType({
    "demo_seconds": Interval(float, 0, None, closed="neither"),
    "levels": Custom(_levels),
    "n_tests": Interval(int, 1, None),
    "max_trials": Interval(int, 1, None),
    "required_rate": Interval(float, 0, 1),
    "level_rate": Interval(float, 0, 1),
    "max_steps": [None, Interval(int, 1, None)],
    "learner": part(LearnerParams),
    "demonstrator": part(OrbitDemonstratorParams),
    "refine_params": params_of(RefineParams, optional=True),
    "method": Options("lin-lee", "exact"),
    "verify_thresholds": [None, Tuple(Interval(float, 0, 1),
                                      text="a tuple of numbers in [0, 1]")],
    "rematch": Boolean(),
    "plots": Boolean(),
})


#: The stages of each task, in :func:`stage_seeds`' order.
TASK_STAGES = ("demo", "learn", "tree", "eval", "refine")


def stage_seeds(seed: int) -> dict[str, dict[str, int]]:
    """Seeds of each task's stages (demonstrations, learning, tree, evaluation, refinement)
    and of the common-SRU search, all from one seed.

    Examples
    --------
    >>> s = stage_seeds(0)
    >>> sorted(s), sorted(s["circle"])
    (['circle', 'common', 'ellipse'], ['demo', 'eval', 'learn', 'refine', 'tree'])
    """
    *tasks, common = np.random.SeedSequence(seed).spawn(len(TASKS) + 1)
    out = {task: dict(zip(TASK_STAGES, spawn_seeds(child, len(TASK_STAGES)), strict=True))
           for task, child in zip(TASKS, tasks, strict=True)}
    return {**out, "common": {"verify": seed_of(common)}}


@dataclass(frozen=True)
class LevelTrial:
    """A level's greedy first trial from the environment's default start."""

    srus: int
    real_srus: int
    outcome: str
    steps: int

    def summary(self) -> dict[str, object]:
        return {"srus": self.srus, "real_srus": self.real_srus,
                "first_trial_success": self.outcome == "success", "outcome": self.outcome,
                "steps": self.steps}


@dataclass(frozen=True)
class TriedLevel:
    """Refinement tests of one level in the level choice."""

    srus: int
    real_srus: int
    figures: SweepFigures

    def summary(self) -> dict[str, object]:
        return {"srus": self.srus, "real_srus": self.real_srus, **self.figures.summary()}


@dataclass(frozen=True)
class TaskResult:
    """One task's skill: demonstrations, learning, levels, the level choice, the refined skill."""

    demos: Demonstrations
    initial: Skill
    learning: LearningFigures
    resolution: Resolution
    levels: tuple[LevelTrial, ...]
    wanted_srus: int
    used_srus: int
    tried: tuple[TriedLevel, ...]
    refined: Skill
    tuned: bool

    def refinement(self) -> dict[str, object]:
        return {"wanted_srus": self.wanted_srus, "used_srus": self.used_srus,
                "used_real_srus": self.resolution.levels[self.used_srus].n_srus,
                "refined": self.tuned, "tried": [t.summary() for t in self.tried]}


@dataclass(frozen=True)
class Similarity:
    """``S_rule`` of the two refined skills: the highest, and the candidates by threshold."""

    method: str
    max: float
    table: tuple[tuple[float, int], ...]
    paper_thresholds: tuple[tuple[float, int], ...]

    def summary(self) -> dict[str, object]:
        paper = PAPER.experiment2.thresholds
        return {"method": self.method, "max": self.max,
                "table": [{"threshold": t, "candidates": c} for t, c in self.table],
                "paper_thresholds": [{"threshold": t, "candidates": c, "paper": paper[t]}
                                     for t, c in self.paper_thresholds]}


@dataclass(frozen=True)
class Experiment2Result:
    """Everything experiment 2 computed (:func:`run`); :meth:`summary` is its part of
    ``summary.json``.

    ``laps`` maps ``(task, who, scale)`` to the greedy lap of ``who`` (``"demonstrator"``,
    ``"refined"``, ``"shared"``) on the task's obstacle (scale 1) or the smaller one.
    """

    config: Exp2Config
    seeds: Mapping[str, Mapping[str, int]]
    tasks: Mapping[str, TaskResult]
    similarity: Similarity
    common: CommonSRUResult
    laps: Mapping[tuple[str, str, float], EpisodeResult]

    @property
    def shared(self) -> dict[str, Skill]:
        """The skills with the shared SRUs, by task."""
        return {TASKS[0]: self.common.skill_a, TASKS[1]: self.common.skill_b}

    @property
    def graph(self) -> SkillGraph:
        return self.common.graph

    def summary(self) -> dict[str, object]:
        """The JSON-ready figures (the ``experiment2`` part of ``summary.json``)."""
        t, c = self.tasks, self.common
        return {
            "tasks": list(TASKS),
            "budget": self.config.budget(),
            "demonstrations": {k: {"samples": r.demos.samples, "seconds": r.demos.seconds}
                               for k, r in t.items()},
            "learning": {k: r.learning.summary() for k, r in t.items()},
            "resolution": {k: r.resolution.summary() for k, r in t.items()},
            "levels": {k: [row.summary() for row in r.levels] for k, r in t.items()},
            "refinement": {k: r.refinement() for k, r in t.items()},
            "similarity": self.similarity.summary(),
            "common": c.figures(),
            "after_sharing": {
                "srus": {k: sk.n_srus for k, sk in self.shared.items()},
                "common_srus": c.n_common, "pool_before": c.pool_before,
                "pool_after": c.pool_after,
                "achievement_rate": {TASKS[0]: c.rate_a, TASKS[1]: c.rate_b}},
            "laps": {task: {
                f"{who}_{'task' if scale == 1.0 else 'smaller'}": {
                    "success": bool(r.success), "reason": r.reason, "steps": int(r.steps),
                    "laps": float(r.progress)}
                for (k, who, scale), r in self.laps.items() if k == task} for task in TASKS},
            "smaller_scale": SMALLER_SCALE,
        }


def _choose_level(task: str, levels: Mapping[int, Skill], wanted: int, config: Exp2Config,
                  seed: int, ex: cf.Executor, tick: Progress
                  ) -> tuple[int, RefineResult | None, tuple[TriedLevel, ...]]:
    """Refine the wanted level, then larger ones until one reaches ``level_rate``; the used
    level, its first successful test (None: none succeeded), the tries."""
    if wanted not in levels:
        raise ValueError(f"experiment 2 {task}: expected a level of its resolution tree "
                         f"{sorted(levels)}, but got {wanted!r}")
    order = [wanted, *sorted(n for n in levels if n > wanted)]
    tried = []
    rows: list[TriedLevel] = []
    for n in order:
        stats = refinement_tests(levels[n], task_env(task), n_tests=config.n_tests,
                                 seed=seed + n, max_trials=config.max_trials,
                                 params=config.refine_params, max_steps=config.max_steps,
                                 executor=ex)
        tried.append((n, stats))
        rows.append(TriedLevel(n, levels[n].n_srus, SweepFigures.of(stats)))
        tick("refinement", 1)
        log.info("experiment 2 %s: %d SRUs refine to rate %.3f", task, n,
                 stats.achievement_rate)
        if stats.achievement_rate >= config.level_rate:
            break
    else:
        n, stats = max(tried, key=lambda t: (t[1].achievement_rate, -t[0]))
    return n, stats.first_success, tuple(rows)


@dataclass(frozen=True)
class _Learned:
    """Stages 1-3 of one task (:func:`_learn_task`): what the refinement starts from."""

    demos: Demonstrations
    initial: Skill
    learning: LearningFigures
    resolution_levels: dict[int, Skill]  # the Resolution's fields, picklable
    resolution_leaves: int
    resolution_dummies: int
    levels: tuple[LevelTrial, ...]

    @property
    def resolution(self) -> Resolution:
        return Resolution(MappingProxyType(dict(self.resolution_levels)),
                          self.resolution_leaves, self.resolution_dummies)


def _learn_task(task: str, config: Exp2Config, s: Mapping[str, int]) -> _Learned:
    """Stages 1-3 of one task: demonstrations, learning, the resolution tree and each
    level's first greedy trial (module level: runs in any executor; a function of its
    arguments alone)."""
    demos = demonstrate(task, seconds=config.demo_seconds, seed=s["demo"],
                        demonstrator=config.demonstrator.as_dict())
    env = make_env(task)
    try:
        learner = learn(demos, env, name=task, seed=s["learn"], params=config.learner.as_dict())
        sk = learner.skill_
        resolution = Resolution.of(sk, rbt(sk, demos.X, seed=s["tree"], ranges="variables"))
        levels = resolution.levels
        rows = []
        for n in resolution.sizes:
            outcome, steps = evaluate(levels[n], env, options={"start_angle_deg": 0.0},
                                      seed=s["eval"], max_steps=config.max_steps)
            rows.append(LevelTrial(n, levels[n].n_srus, outcome, int(steps)))
    finally:
        env.close()
    return _Learned(demos, sk, LearningFigures.of(learner), dict(resolution.levels),
                    resolution.leaves, resolution.dummies, tuple(rows))


def start(config: Exp2Config, *, seed: int = 0, executor: cf.Executor | None = None
          ) -> dict[str, cf.Future]:
    """Submit the tasks' stages 1-3 (:func:`_learn_task`) to ``executor`` and return their
    futures at once, for :func:`run`'s ``started``: they depend on ``config`` and ``seed``
    alone, so :func:`~robot.experiments.report.reproduce` starts them while the experiments
    before this one run."""
    seed = check_run(config, Exp2Config, seed)
    seeds = stage_seeds(seed)
    ex = executor if executor is not None else InlineExecutor()
    return {task: ex.submit(_learn_task, task, config, seeds[task]) for task in TASKS}


def _task(task: str, config: Exp2Config, s: Mapping[str, int], learned: _Learned,
          ex: cf.Executor, tick: Progress) -> TaskResult:
    """Stage 4 of one task (the level's refinement) after stages 1-3 ``learned``."""
    tick("demonstrations", 1)
    tick("learning", 1)
    tick("levels", 1)
    resolution = learned.resolution
    levels = resolution.levels
    wanted = int(config.levels[task])
    used, first, tried = _choose_level(task, levels, wanted, config, s["refine"], ex, tick)
    tuned = first.skill if first is not None and first.skill is not None else levels[used]
    return TaskResult(learned.demos, learned.initial, learned.learning, resolution,
                      learned.levels, wanted, used, tried, replace(tuned, name=task),
                      first is not None)


def planned_stages(config: Exp2Config) -> dict[str, int]:
    """The ``progress`` calls :func:`run` makes per stage, as far as ``config`` tells them
    before it runs: per task one each for the demonstrations, the learning and the levels,
    and one refinement of the paper's level (more when a larger level must be tried);
    the similarity; the common SRUs' baseline and one verification per SRU of the smaller
    level (the most pairs it can share; fewer when candidates run out); the laps.

    Examples
    --------
    >>> planned_stages(Exp2Config())["verify"]
    8
    """
    return {"demonstrations": len(TASKS), "learning": len(TASKS), "levels": len(TASKS),
            "refinement": len(TASKS), "similarity": 1, "baseline": 1,
            "verify": min(int(config.levels[t]) for t in TASKS), "laps": 1}


def run(config: Exp2Config, *, seed: int = 0, executor: cf.Executor | None = None,
        progress: Progress | None = None,
        started: Mapping[str, cf.Future] | None = None) -> Experiment2Result:
    """Run experiment 2 (no files: :func:`write` writes them).

    Parameters
    ----------
    config : Exp2Config
    seed : int
        Everything random derives from it (:func:`stage_seeds`).
    executor : concurrent.futures.Executor, optional
        Where the refinement and verification tests run (default: in this process).
    progress : callable, optional
        ``progress(stage, n)`` after each piece of work.
    started : mapping of str to Future, optional
        What :func:`start` returned for the same ``config`` and ``seed`` (default: started
        here); the results are the same either way.
    """
    seed = check_run(config, Exp2Config, seed)
    tick = progress or no_progress
    seeds = stage_seeds(seed)
    ex = executor if executor is not None else InlineExecutor()
    if started is None:
        started = start(config, seed=seed, executor=ex)
    tasks = {task: _task(task, config, seeds[task], started[task].result(), ex, tick)
             for task in TASKS}
    skill_a, skill_b = (tasks[t].refined for t in TASKS)
    # 5. candidates against the threshold
    S = similarity_matrix(skill_a, skill_b, config.method)
    similarity = Similarity(
        config.method, float(S.max()),
        tuple(candidate_table(skill_a, skill_b, method=config.method)),
        tuple(candidate_table(skill_a, skill_b, list(PAPER.experiment2.thresholds),
                              method=config.method)))
    tick("similarity", 1)
    # 6. verified common SRUs
    common = find_common_srus(
        skill_a, task_env(TASKS[0]), skill_b, task_env(TASKS[1]),
        n_tests=config.n_tests, max_trials=config.max_trials,
        required_rate=config.required_rate, params=config.refine_params,
        seed=seeds["common"]["verify"], max_steps=config.max_steps, method=config.method,
        thresholds=config.verify_thresholds, rematch=config.rematch, executor=ex,
        progress=tick)
    # 7. one greedy lap of each skill, on the task's obstacle and on a smaller one
    shared = {TASKS[0]: common.skill_a, TASKS[1]: common.skill_b}
    laps: dict[tuple[str, str, float], EpisodeResult] = {}
    for task in TASKS:
        s = seeds[task]
        for scale in (1.0, SMALLER_SCALE):
            env = make_env(task, scale=scale)
            demo = demonstrator(config, task, s["demo"])
            for who, controller in (("demonstrator", demo), ("refined", tasks[task].refined),
                                    ("shared", shared[task])):
                laps[(task, who, scale)] = run_episode(controller, env, seed=s["eval"],
                                                       options={"start_angle_deg": 0.0},
                                                       max_steps=config.max_steps)
            env.close()
    tick("laps", 1)
    return Experiment2Result(config, MappingProxyType(seeds), MappingProxyType(tasks),
                             similarity, common, MappingProxyType(laps))


def demonstrator(config: Exp2Config, task: str, seed: int) -> object:
    """The task's orbit follower with ``config.demonstrator``'s parameters."""
    return make_demonstrator(task, seed=seed, **config.demonstrator)


def _threshold_figure(result: Experiment2Result) -> Figure:
    """The candidates and the verified common SRUs against the threshold, with the paper's."""
    fig = Figure(figsize=(6.4, 3.6))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    table = result.similarity.table
    ax.step([t for t, _ in table], [c for _, c in table], where="post",
            label="candidates (this run)")
    walk = result.common.thresholds
    ax.step([r.threshold for r in walk], [r.accepted for r in walk], where="post",
            label="verified common SRUs (this run)")
    paper = PAPER.experiment2.thresholds
    ax.plot(list(paper), list(paper.values()), "o", label="paper")
    ax.invert_xaxis()
    ax.set_xlabel("S_rule threshold")
    ax.set_ylabel("common SRUs")
    ax.set_title(f"Common SRUs of the {TASKS[0]} and {TASKS[1]} skills "
                 f"({result.config.method})")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def write(result: Experiment2Result, out: Path) -> None:
    """Write experiment 2's files into ``out``: each task's demonstrations, its rule files
    (initial, the used level, refined, shared), the skill graph with the shared SRUs and,
    if ``config.plots``, the figures (Figs. 16-17, the common SRUs against the threshold)
    and MCAP logs of the shared skills' laps."""
    config = result.config
    files = Artefacts(out)
    for task, t in result.tasks.items():
        files.demonstrations(f"{task}_demos", t.demos)
        files.skill(f"{task}_initial", t.initial)
        files.skill(f"{task}_{t.used_srus:03d}", t.resolution.levels[t.used_srus])
        files.skill(f"{task}_{t.used_srus:03d}_refined", t.refined)
    files.skills({f"{task}_shared": sk for task, sk in result.shared.items()})
    files.graph(result.graph)
    if not config.plots:
        return
    for task in TASKS:
        n = result.tasks[task].used_srus
        for scale, tag in ((1.0, "task"), (SMALLER_SCALE, "smaller")):
            env = make_env(task, scale=scale)
            runs = [(w, result.laps[(task, w, scale)]) for w in ("demonstrator", "refined",
                                                                  "shared")]
            files.figure(f"fig16_17_{task}_{tag}", plot_trajectories(
                env.world, [r.trajectory for _, r in runs],
                labels=[f"{w if w != 'refined' else f'refined {n} SRUs'} "
                        f"({'lap' if r.success else r.reason})" for w, r in runs],
                title=f"Figs. 16-17: {task}" + ("" if scale == 1.0 else f", scale {scale:g}")))
            env.close()
    files.figure("common_srus_vs_threshold", _threshold_figure(result))
    for task, sk in result.shared.items():
        env = make_env(task)
        try:
            files.episode_log(f"{task}_shared", sk, env, seed=result.seeds[task]["eval"],
                              start_angle_deg=0.0, max_steps=config.max_steps)
        finally:
            env.close()
