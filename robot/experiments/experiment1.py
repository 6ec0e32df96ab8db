"""Experiment 1 of the paper (§5.1): the hallway-passing skill, decomposed into SRUs.

:func:`run` computes, :func:`write` writes the files:

1. demonstrations of the hallway rule ("when the robot approaches a wall, it will turn toward
   the other side", :class:`robot.demonstrators.HallwayDemonstrator`) at 10 Hz;
2. the initial SRUs by FALCON (:class:`rulebase.SkillLearner`);
3. the resolution binary tree (:func:`rulebase.resolution_tree`) and every level of it;
4. every level once, greedily, from each start angle: does it pass, how much it zig-zags
   (:func:`robot.simulate.zigzag`, :func:`robot.simulate.lateral_sweep`,
   :func:`robot.simulate.command_variation`) and how hard it turns away from the walls
   (:func:`turn_profile`);
5. the levels of 8, 4 and 2 SRUs refined by the adaptive heuristic critic over independent
   tests from each start angle (:func:`planner.run_tests`);
6. the refined 8-SRU skill from the other start angles (a greedy first trial, and
   refinement tests that start from it);
7. SRU activations across the hallway by lateral position, summed over headings
   (Fig. 15, :func:`activation_profile`);
8. the final 8 SRUs as rules with their readings (Table I).

Notes
-----
Readings of the paper taken here (docs/readings/experiment1.md gives the paper's sentences,
the readings considered, what each measured and with which command):

- the hallway is straight and open at its far end (:data:`HALLWAY_WORLD`); a robot that has
  turned more than 90 degrees from the hallway's direction has turned back, and failed;
- the demonstrator reads the rule as a person steers: memoryless, the turn away graded by
  the distance to the nearer wall, nothing that turns it back to the hallway's direction;
- the tree's distance is normalised over the demonstrations' range (Table I is "normalized
  by real data"), :attr:`Exp1Config.rbt_ranges`;
- the AHC runs with the options of :mod:`planner.ahc` listed at
  :func:`default_refine_params`;
- the "final" 8-SRU skill (Table I, the other angles) is, of the tuned skills of the
  successful refinement tests, the one that passes greedily from the most start angles, then
  sweeps least (:func:`final_skill`);
- an SRU is "activated" (Fig. 15) when its firing strength is at least
  :data:`ACTIVATION_THRESHOLD`; poses lie on a grid over the straight part of the hallway;
- the other angles (Fig. 14 only shows trajectories): both the greedy first trial of the
  refined skill and refinement tests that start from it.
"""

from __future__ import annotations

import concurrent.futures as cf
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType

import gymnasium as gym
import networkx as nx
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from planner import InlineExecutor, RefineParams
from planner.sweep import PendingSweep, SweepStats
from rulebase import Skill, SkillGraph, SkillLearner
from rulebase.constraints import Interval, Options, check, validate
from rulebase.resolution import resolution_provenance
from rulebase.text import reading
from rulebase.types import FloatArray

from ..demonstrators import make_demonstrator
from ..laser import hallway_stimuli
from ..plotting import plot_refinement_trials, plot_trajectories
from ..simulate import EpisodeResult, as_policy, run_episode
from .artefacts import ALL_FORMATS, Artefacts
from .params import (
    HallwayDemonstratorParams,
    HallwayWorldParams,
    LearnerParams,
    params_of,
    part,
    sequence_of,
)
from .stages import (
    GRADED_RULE,
    HALLWAY_WORLD,
    Demonstrations,
    EpisodeFigures,
    LearningFigures,
    Progress,
    Resolution,
    SweepFigures,
    check_run,
    hallway_env,
    no_progress,
    rbt,
    spawn_seeds,
    start_refinement_tests,
)

__all__ = [
    "ACTIVATION_THRESHOLD",
    "HALLWAY_WORLD",
    "ActivationProfile",
    "Exp1Config",
    "Experiment1Result",
    "FinalChoice",
    "LevelTrial",
    "TurnProfile",
    "activation_profile",
    "default_refine_params",
    "demonstrate",
    "final_skill",
    "first_trials",
    "hallway_env",
    "learn",
    "planned_stages",
    "run",
    "stage_seeds",
    "tree",
    "turn_profile",
    "write",
]

#: Firing strength at which an SRU counts as activated (Fig. 15).
ACTIVATION_THRESHOLD = 0.5


def default_refine_params() -> RefineParams:
    """Experiment 1's AHC parameters.

    :meth:`planner.RefineParams.paper` (the paper's rates, gamma and exploration schedule;
    not the library's default ``RefineParams()``, under which this experiment's 4- and 2-SRU
    levels and experiment 2's paper sizes pass less often), with these options of
    :mod:`planner.ahc`: the clipped reference, stimulus terms in the critic (7),
    natural-gradient premise steps, the critic's lambda 0.8 (the value the paper's OCR also
    shows) and beta 0.5, each update capped at 0.02 (normalised), no actor trace as in the
    paper; only the turn rate explored and tuned, at 0.3, with noise correlated at 0.5
    (docs/readings/experiment1.md).
    """
    return replace(RefineParams.paper(), clipped_reference=True, critic_terms=7,
                   premise_step="natural", lam=0.8, beta=0.5, max_step=0.02, exploration=0.3,
                   noise_correlation=0.5, response_exploration=(1.0, 0.0))


@dataclass(frozen=True)
class Exp1Config:
    """Settings of experiment 1 (the paper's are the defaults of the full run).

    Attributes
    ----------
    demo_seconds : float
        Seconds of demonstrations (10 Hz).
    angles : tuple of float
        Start angles (degrees) of the first trials and the refinement tests.
    other_angles : tuple of float
        Start angles of the refined 8 SRUs' further tests (Fig. 14).
    refine_levels : tuple of int
        Levels refined by the AHC.
    activation_levels : tuple of int
        Levels of Fig. 15; one above the tree's bottom level counts as the bottom level.
    n_tests, max_trials, other_tests : int
        Refinement tests per level and angle, their trials at most, and the tests per other
        angle.
    learner : LearnerParams
        Keyword arguments of :class:`rulebase.SkillLearner` (a dict is built into one).
    max_steps : int or None
        Cap on the control steps of a trial: 90 s at 10 Hz, about twice what a pass at the
        demonstrator's speeds takes, so a robot that has learned to stop or to spin on the
        spot does not run to the environment's 120 s.
    refine_params : RefineParams or None
        The AHC's parameters (None: ``RefineParams()``; default
        :func:`default_refine_params`).
    demonstrator : HallwayDemonstratorParams
        Parameters of :class:`robot.demonstrators.HallwayDemonstrator`: the paper's rule,
        memoryless and graded as a person steers (:data:`~robot.experiments.stages.GRADED_RULE`).
    world : HallwayWorldParams
        Overrides of :data:`HALLWAY_WORLD` (``{"turn_length": 4.0, "turn_back_deg": None}``:
        the hallway with the right turn at the end).
    rbt_ranges : {"data", "variables"}
        T2's distance of the resolution tree normalised over the demonstrations' range or
        over the stimuli's ranges (the laser's 0-8 m).
    """

    demo_seconds: float = 480.0
    angles: tuple[float, ...] = (30.0, 60.0)
    other_angles: tuple[float, ...] = (-30.0, -45.0, -60.0, 45.0)
    refine_levels: tuple[int, ...] = (8, 4, 2)
    activation_levels: tuple[int, ...] = (128, 32, 8)
    n_tests: int = 100
    max_trials: int = 100
    other_tests: int = 100
    learner: LearnerParams = field(default_factory=LearnerParams)
    max_steps: int | None = 900
    refine_params: RefineParams | None = field(default_factory=default_refine_params)
    demonstrator: HallwayDemonstratorParams = field(
        default_factory=lambda: HallwayDemonstratorParams.of(GRADED_RULE))
    world: HallwayWorldParams = field(default_factory=HallwayWorldParams)
    rbt_ranges: str = "data"

    @classmethod
    def quick(cls) -> Exp1Config:
        """Fewer tests and trials (6 x 40, 2 per other angle)."""
        return cls(n_tests=6, max_trials=40, other_tests=2)

    def __post_init__(self) -> None:
        validate(self, EXP1_CONSTRAINTS, "Exp1Config")

    @property
    def hallway(self) -> dict[str, object]:
        """The hallway environment's arguments (:class:`robot.envs.HallwayPassEnv`)."""
        return {**HALLWAY_WORLD, **self.world.as_dict()}

    def make_demonstrator(self, seed: int | None, **overrides: object) -> object:
        """The experiment's demonstrator (:attr:`demonstrator`, updated by ``overrides``;
        ``noise=0.0`` gives the rule without its turn noise)."""
        return make_demonstrator("hallway", seed=seed,
                                 **{**self.demonstrator.as_dict(), **overrides})

    def env_factory(self) -> Callable[[], gym.Env]:
        """A picklable factory of fresh hallway environments (for the refinement tests)."""
        import functools

        return functools.partial(hallway_env, **self.world.as_dict())


#: :class:`Exp1Config`'s declared constraints (:func:`rulebase.constraints.validate`).
EXP1_CONSTRAINTS: Mapping[str, object] = MappingProxyType({
    "demo_seconds": Interval(float, 0, None, closed="neither"),
    "angles": sequence_of(Interval(float)),
    "other_angles": sequence_of(Interval(float)),
    "refine_levels": sequence_of(Interval(int, 1, None)),
    "activation_levels": sequence_of(Interval(int, 1, None)),
    "n_tests": Interval(int, 1, None),
    "max_trials": Interval(int, 1, None),
    "other_tests": Interval(int, 0, None),
    "learner": part(LearnerParams),
    "max_steps": [None, Interval(int, 1, None)],
    "refine_params": params_of(RefineParams, optional=True),
    "demonstrator": part(HallwayDemonstratorParams),
    "world": part(HallwayWorldParams),
    "rbt_ranges": Options("data", "variables"),
})


def stage_seeds(seed: int) -> tuple[int, int, int, int, int]:
    """Seeds of the stages (demonstrations, learning, tree, evaluation, tests) from one seed."""
    a, b, c, d, e = spawn_seeds(seed, 5)
    return a, b, c, d, e


def demonstrate(config: Exp1Config, seed: int) -> Demonstrations:
    """Stage 1: ``config.demo_seconds`` of the demonstrator at 10 Hz."""
    from .stages import demonstrate as record

    return record("hallway", seconds=config.demo_seconds, seed=seed,
                  demonstrator=config.demonstrator.as_dict(), env_kwargs=config.hallway)


def learn(config: Exp1Config, demos: Demonstrations, seed: int) -> SkillLearner:
    """Stage 2: the fitted :class:`rulebase.SkillLearner` on the hallway's variables."""
    from .stages import learn as fit

    env = hallway_env(**config.world.as_dict())
    try:
        return fit(demos, env, name="hallway", seed=seed, params=config.learner.as_dict())
    finally:
        env.close()


def tree(config: Exp1Config, skill: Skill, X: FloatArray, seed: int) -> nx.DiGraph:
    """Stage 3: the resolution tree of ``skill``, distances normalised as ``config`` says."""
    return rbt(skill, X, seed=seed, ranges=config.rbt_ranges)


# --------------------------------------------------------------------------- hallway profiles
def _across_hallway(
    env: gym.Env, n_positions: int, x: float, headings_deg: tuple[float, ...], seed: int
) -> tuple[FloatArray, list[FloatArray]]:
    """Lateral positions across ``env``'s hallway (kept 0.25 m, the robot's half width, from
    the walls) and, at each, the observations the laser gives at every heading."""
    from rulebase.validation import as_finite_float

    n_positions = check(n_positions, Interval(int, 2, None), "n_positions")
    x = as_finite_float(x, "x")
    headings_deg = tuple(as_finite_float(h, "heading (degrees)") for h in headings_deg)
    half = 0.5 * env.world.hallway.width
    margin = 0.25
    ys = np.linspace(-half + margin, half - margin, n_positions)
    rng = np.random.default_rng(seed)
    caster = env.caster
    # the stimuli the laser would give at each pose (the body is not placed, so poses that a
    # real robot could not take across the hallway are allowed)
    obs = [
        np.array([
            hallway_stimuli(caster.scan(x, float(y), math.radians(h), rng), math.radians(h), 0.0,
                            caster.spec.max_range)
            for h in headings_deg
        ])
        for y in ys
    ]
    return ys / half, obs


@dataclass(frozen=True)
class ActivationProfile:
    """Activated SRUs (count) at each lateral position (normalised, -1 right wall, +1 left)."""

    position: tuple[float, ...]
    activated: tuple[int, ...]

    def summary(self) -> dict[str, object]:
        return {"position": list(self.position), "activated": list(self.activated)}


@dataclass(frozen=True)
class TurnProfile:
    """The turn rate (rad/s, left positive) at each lateral position (normalised, -1 right
    wall, +1 left) and ``turn_away``, its mean away from the nearer wall."""

    position: tuple[float, ...]
    turn_rate: tuple[float, ...]
    turn_away: float

    def summary(self) -> dict[str, object]:
        return {"position": list(self.position), "turn_rate": list(self.turn_rate),
                "turn_away": self.turn_away}


def activation_profile(
    skill: Skill,
    *,
    n_positions: int = 21,
    x: float = 6.0,
    headings_deg: tuple[float, ...] = tuple(range(-90, 91, 10)),
    threshold: float = ACTIVATION_THRESHOLD,
    seed: int = 0,
    world: Mapping[str, object] | None = None,
) -> ActivationProfile:
    """The paper's Fig. 15: activated SRUs across the hallway, summed over headings.

    Parameters
    ----------
    skill : Skill
        A hallway skill.
    n_positions : int
        Lateral positions from the right wall (-1) to the left wall (+1), normalised by the
        half width, kept 0.25 m away from the walls (the robot's half width).
    x : float
        Position along the hallway (m), in its straight part.
    headings_deg : tuple of float
        Headings summed over.
    threshold : float
        Firing strength at which an SRU counts as activated.
    seed : int
        Seed of the laser's noise.
    world : dict, optional
        Overrides of :data:`HALLWAY_WORLD`.
    """
    env = hallway_env(**(world or {}))
    try:
        position, obs = _across_hallway(env, n_positions, x, headings_deg, seed)
        counts = tuple(int((skill.firing(X) >= threshold).sum()) for X in obs)
    finally:
        env.close()
    return ActivationProfile(tuple(float(v) for v in position), counts)


def turn_profile(
    controller: object,
    *,
    n_positions: int = 11,
    x: float = 6.0,
    heading_deg: float = 0.0,
    seed: int = 0,
    world: Mapping[str, object] | None = None,
) -> TurnProfile:
    """The turn rate a controller commands across the hallway at one heading.

    Read beside the zig-zag figures: the rule "turn toward the other side" says how hard to
    turn away from a wall, and each merge of the resolution tree averages a turning SRU with
    a straight one.  ``turn_away`` sums the profile up: the mean turn rate away from the
    nearer wall over the positions off the centre (rad/s; negative turns toward it).

    Parameters
    ----------
    controller : Skill or callable
        A hallway skill or a policy ``obs -> action`` (a demonstrator, made without noise
        for a clean profile; one with ``reset`` is reset at every position).
    heading_deg : float
        The robot's heading relative to the hallway (degrees, left positive).
    n_positions, x, seed, world : int, float, int, dict
        As for :func:`activation_profile` (``n_positions`` at least 2).
    """
    env = hallway_env(**(world or {}))
    try:
        policy, skill, _ = as_policy(controller, env)
        position, obs = _across_hallway(env, n_positions, x, (heading_deg,), seed)
        reset = getattr(controller, "reset", None) if skill is None else None
        turn = []
        for X in obs:
            if callable(reset):  # a policy with memory starts afresh at every pose
                reset(seed)
            turn.append(float(np.asarray(policy(X[0]), dtype=np.float64)[0]))
    finally:
        env.close()
    away = [-np.sign(p) * w for p, w in zip(position, turn, strict=True) if abs(p) > 1e-9]
    return TurnProfile(tuple(float(v) for v in position), tuple(turn),
                       float(np.mean(away)) if away else 0.0)


# --------------------------------------------------------------------------- stage 4
@dataclass(frozen=True)
class LevelTrial:
    """A level's greedy first trial from one start angle, and its turn away from the walls."""

    srus: int
    real_srus: int
    start_angle_deg: float
    episode: EpisodeFigures
    turn_away_rad_s: float
    reason: str
    progress_m: float

    def summary(self) -> dict[str, object]:
        return {"srus": self.srus, "real_srus": self.real_srus,
                "start_angle_deg": self.start_angle_deg, **self.episode.summary(),
                "turn_away_rad_s": self.turn_away_rad_s, "reason": self.reason,
                "progress_m": self.progress_m}


def first_trials(
    config: Exp1Config,
    levels: Mapping[int, Skill],
    env: gym.Env,
    *,
    seed: int = 0,
    progress: Callable[[], object] | None = None,
) -> tuple[dict[str, TurnProfile], tuple[LevelTrial, ...], dict[tuple[int, float], EpisodeResult]]:
    """Stage 4: every level once from each of ``config.angles``, greedily, and the turn each
    level (and the demonstrator, without its noise) commands across the hallway.

    Parameters
    ----------
    config : Exp1Config
    levels : mapping of int to Skill
        The resolution tree's levels by number of SRUs.
    env : gymnasium.Env
        Experiment 1's hallway.
    seed : int
        The experiment's seed (the stages' seeds derive from it, :func:`stage_seeds`).
    progress : callable, optional
        Called after each level.

    Returns
    -------
    profiles : dict
        :func:`turn_profile` of ``"demonstrator"`` and of every level (keys ``str(n)``).
    rows : tuple of LevelTrial
        Per level (largest first) and angle.
    runs : dict
        The :class:`robot.simulate.EpisodeResult` of each ``(n, angle)``.
    """
    s_demo, _, _, s_eval, _ = stage_seeds(seed)
    profiles = {"demonstrator": turn_profile(config.make_demonstrator(s_demo, noise=0.0),
                                             seed=s_eval, world=config.world)}
    profiles.update({str(n): turn_profile(levels[n], seed=s_eval, world=config.world)
                     for n in sorted(levels, reverse=True)})
    rows = []
    runs: dict[tuple[int, float], EpisodeResult] = {}
    for n in sorted(levels, reverse=True):
        for angle in config.angles:
            r = run_episode(levels[n], env, seed=s_eval, options={"start_angle_deg": angle})
            runs[(n, angle)] = r
            rows.append(LevelTrial(n, levels[n].n_srus, angle, EpisodeFigures.of(r),
                                   profiles[str(n)].turn_away, r.reason, float(r.progress)))
        if progress is not None:
            progress()
    return profiles, tuple(rows), runs


# --------------------------------------------------------------------------- stage 5 and 6
@dataclass(frozen=True)
class RefinementRow:
    """Refinement tests of one level from one start angle."""

    srus: int
    start_angle_deg: float
    figures: SweepFigures

    def summary(self) -> dict[str, object]:
        return {"srus": self.srus, "start_angle_deg": self.start_angle_deg,
                **self.figures.summary()}


@dataclass(frozen=True)
class OtherAngleRow:
    """The refined 8 SRUs from another start angle: a greedy first trial and tests."""

    start_angle_deg: float
    episode: EpisodeFigures
    figures: SweepFigures

    def summary(self) -> dict[str, object]:
        return {"srus": 8, "start_angle_deg": self.start_angle_deg, **self.episode.summary(),
                **self.figures.summary()}


@dataclass(frozen=True)
class FinalChoice:
    """The tuned 8-SRU skill the later stages use, and why it was chosen (:func:`final_skill`).

    Attributes
    ----------
    skill : Skill
    start_angle_deg, test, trials_used
        The refinement test it comes from and the trial it passed on.
    greedy_outcomes : mapping of str to str
        Start angle -> ``"success"`` or ``"failure"`` of its greedy episode.
    greedy_pass : bool
        It passes greedily from every angle.
    greedy_sweep_m, greedy_zigzag : float or None
        Means over the angles it passes from (None: it passes from none).
    tests_checked : int
        Successful tests whose tuned skills were compared.
    """

    skill: Skill
    start_angle_deg: float
    test: int
    trials_used: int | None
    greedy_outcomes: Mapping[str, str]
    greedy_pass: bool
    greedy_sweep_m: float | None
    greedy_zigzag: float | None
    tests_checked: int

    def summary(self) -> dict[str, object]:
        return {"start_angle_deg": self.start_angle_deg, "test": self.test,
                "trials_used": self.trials_used, "greedy_outcomes": dict(self.greedy_outcomes),
                "greedy_pass": self.greedy_pass, "greedy_sweep_m": self.greedy_sweep_m,
                "greedy_zigzag": self.greedy_zigzag, "tests_checked": self.tests_checked}


def _greedy_episode(skill: Skill, factory: Callable[[], gym.Env], seed: int, angle: float,
                    max_steps: int | None) -> EpisodeResult:
    """One greedy episode of ``skill`` from ``angle`` in a fresh environment (module level:
    runs in any executor)."""
    env = factory()
    try:
        return run_episode(skill, env, seed=seed, options={"start_angle_deg": angle},
                           max_steps=max_steps)
    finally:
        env.close()


def final_skill(runs: Mapping[float, SweepStats], env: gym.Env, config: Exp1Config,
                seed: int, executor: cf.Executor | None = None) -> FinalChoice | None:
    """The refined 8-SRU skill that the later stages use (the other angles, Table I).

    ``runs`` maps start angles to the refinement statistics of the 8 SRUs from there, in
    the order of ``config.angles``.  Every successful test's tuned skill is run greedily (no
    exploration, no learning) from every start angle of the experiment, ``config.angles``
    and ``config.other_angles``; the choice is the one that passes from the most angles,
    then sweeps least from side to side (the mean of :func:`robot.simulate.lateral_sweep`
    over the angles it passes from), then comes first (angle by angle, in test order, so it
    does not depend on the executor).  A test succeeds on a learning trial, with exploration
    on, and its tuned skill (the parameters after that trial) need not pass without it.
    With ``executor``, the greedy episodes run there, each in a fresh environment of
    ``config`` (an episode depends only on its seed and start, so the choice is the same).
    """
    best: tuple[tuple[int, float], dict[str, object]] | None = None
    checked = 0
    angles = (*config.angles, *config.other_angles)
    tuned = [(angle, i, r) for angle, stats in runs.items()
             for i, r in enumerate(stats.results) if r.success and r.skill is not None]
    if executor is not None:
        factory = config.env_factory()
        pending = [[executor.submit(_greedy_episode, r.skill, factory, seed, a, config.max_steps)
                    for a in angles] for _, _, r in tuned]
        episodes = [[f.result() for f in row] for row in pending]
    else:
        episodes = [[run_episode(r.skill, env, seed=seed, options={"start_angle_deg": a},
                                 max_steps=config.max_steps) for a in angles]
                    for _, _, r in tuned]
    for (angle, i, r), row_eps in zip(tuned, episodes, strict=True):
        checked += 1
        eps = {f"{a:g}": e for a, e in zip(angles, row_eps, strict=True)}
        passed = [e for e in eps.values() if e.success]
        sweep = float(np.mean([e.sweep for e in passed])) if passed else math.inf
        key = (-len(passed), sweep)
        if best is None or key < best[0]:
            row = {"skill": r.skill, "start_angle_deg": angle, "test": i,
                   "trials_used": r.trials_used,
                   "greedy_outcomes": MappingProxyType(
                       {a: "success" if e.success else "failure" for a, e in eps.items()}),
                   "greedy_pass": len(passed) == len(angles),
                   "greedy_sweep_m": sweep if passed else None,
                   "greedy_zigzag": (float(np.mean([e.zigzag for e in passed]))
                                     if passed else None)}
            best = (key, row)
    return None if best is None else FinalChoice(**best[1], tests_checked=checked)


# --------------------------------------------------------------------------- Table I
@dataclass(frozen=True)
class TableSet:
    """One set of an SRU: mean and width normalised over its variable's range, and physical."""

    m: float
    sigma: float
    m_physical: float
    sigma_physical: float


@dataclass(frozen=True)
class Table1Row:
    """One SRU of Table I: its name, its reading, its sets by variable name."""

    name: str
    reading: str
    sets: tuple[tuple[str, TableSet], ...]

    def summary(self) -> dict[str, object]:
        return {"name": self.name, "reading": self.reading,
                **{v: {"m": s.m, "sigma": s.sigma, "m_physical": s.m_physical,
                       "sigma_physical": s.sigma_physical} for v, s in self.sets}}


def table1(skill: Skill) -> tuple[Table1Row, ...]:
    """The SRUs' normalised means and widths, as the paper's Table I, with their readings."""
    return tuple(
        Table1Row(sru.name, reading(skill, sru), tuple(
            (v.name, TableSet((g.mean - v.low) / v.span, g.sigma / v.span, g.mean, g.sigma))
            for v, g in zip(skill.stimuli + skill.responses, sru.premise + sru.consequent,
                            strict=True)))
        for sru in skill.srus)


# --------------------------------------------------------------------------- the result
@dataclass(frozen=True)
class DemonstrationFigures:
    """The demonstrations, and the demonstrator's own greedy run from each start angle."""

    demos: Demonstrations
    runs: Mapping[float, EpisodeResult]
    turn_away_rad_s: float

    def summary(self) -> dict[str, object]:
        figs = {a: EpisodeFigures.of(r) for a, r in self.runs.items()}
        return {"samples": self.demos.samples, "seconds": self.demos.seconds,
                "zigzag": {f"{a:g}": f.zigzag for a, f in figs.items()},
                "sweep_m": {f"{a:g}": f.sweep_m for a, f in figs.items()},
                "command_variation": {f"{a:g}": f.command_variation for a, f in figs.items()},
                "passed": {f"{a:g}": f.first_trial_success for a, f in figs.items()},
                "turn_away_rad_s": self.turn_away_rad_s}


@dataclass(frozen=True)
class Experiment1Result:
    """Everything experiment 1 computed (:func:`run`); :meth:`summary` is its part of
    ``summary.json``."""

    config: Exp1Config
    seeds: tuple[int, int, int, int, int]
    demonstrations: DemonstrationFigures
    initial: Skill
    learning: LearningFigures
    resolution: Resolution
    graph: SkillGraph
    turn_profiles: Mapping[str, TurnProfile]
    levels: tuple[LevelTrial, ...]
    level_runs: Mapping[tuple[int, float], EpisodeResult]
    refinement: tuple[RefinementRow, ...]
    final: FinalChoice | None
    final_skill: Skill | None
    final_runs: Mapping[float, EpisodeResult]
    other_angles: tuple[OtherAngleRow, ...]
    activation: Mapping[str, ActivationProfile]
    table1: tuple[Table1Row, ...] | None

    def summary(self) -> dict[str, object]:
        """The JSON-ready figures (the ``experiment1`` part of ``summary.json``)."""
        out: dict[str, object] = {
            "demonstrations": self.demonstrations.summary(),
            "learning": self.learning.summary(),
            "resolution": self.resolution.summary(),
            "turn_profiles": {k: p.summary() for k, p in self.turn_profiles.items()},
            "levels": [r.summary() for r in self.levels],
            "refinement": [r.summary() for r in self.refinement],
        }
        if self.final is not None:
            out["final"] = self.final.summary()
        out["other_angles"] = [r.summary() for r in self.other_angles]
        out["activation"] = {k: p.summary() for k, p in self.activation.items()}
        if self.table1 is not None:
            out["table1"] = [r.summary() for r in self.table1]
        return out


def planned_stages(config: Exp1Config) -> dict[str, int]:
    """The ``progress`` calls :func:`run` makes per stage, known from ``config`` before it
    runs: one each for the demonstrations, the learning, the tree, the levels' first trials
    and the activations, one per refined level and angle and one per other angle (fewer when
    the tree has fewer levels or no 8-SRU test passed).

    Examples
    --------
    >>> sum(planned_stages(Exp1Config()).values())
    15
    """
    return {"demonstrations": 1, "learning": 1, "resolution": 1, "levels": 1,
            "refinement": len(config.refine_levels) * len(config.angles),
            "other angles": len(config.other_angles), "activation": 1}


def run(config: Exp1Config, *, seed: int = 0, executor: cf.Executor | None = None,
        progress: Progress | None = None) -> Experiment1Result:
    """Run experiment 1 (no files: :func:`write` writes them).

    Parameters
    ----------
    config : Exp1Config
    seed : int
        Everything random derives from it: demonstrations, learning, the tree, the tests.
    executor : concurrent.futures.Executor, optional
        Where the refinement tests run (default: in this process).
    progress : callable, optional
        ``progress(stage, n)`` after each piece of work (:func:`planned_stages` says how
        many).
    """
    seed = check_run(config, Exp1Config, seed)
    tick = progress or no_progress
    seeds = stage_seeds(seed)
    s_demo, s_learn, s_tree, s_eval, s_tests = seeds
    ex = executor if executor is not None else InlineExecutor()
    env = hallway_env(**config.world)
    make = config.env_factory()
    try:
        # 1. demonstrations
        demos = demonstrate(config, s_demo)
        demo_runs = {a: run_episode(config.make_demonstrator(s_demo), env, seed=s_eval,
                                    options={"start_angle_deg": a}) for a in config.angles}
        tick("demonstrations", 1)
        # 2. FALCON
        learner = learn(config, demos, s_learn)
        initial = learner.skill_
        tick("learning", 1)
        # 3. resolution tree
        rbt_ = tree(config, initial, demos.X, s_tree)
        resolution = Resolution.of(initial, rbt_)
        levels = resolution.levels
        graph = resolution_provenance(SkillGraph.from_skills(initial), rbt_)
        tick("resolution", 1)
        # 4. every level once from each angle
        profiles, level_rows, level_runs = first_trials(config, levels, env, seed=seed)
        tick("levels", 1)

        # 5. AHC refinement of the small levels
        def tests(skill: Skill, n: int, seed: int, angle: float) -> PendingSweep:
            return start_refinement_tests(skill, make, n_tests=n, seed=seed,
                                          max_trials=config.max_trials,
                                          params=config.refine_params,
                                          max_steps=config.max_steps, executor=ex,
                                          start_angle_deg=angle)

        # every sweep is submitted before any is collected, so that they share the workers
        pending = {(n, angle): tests(levels[n], config.n_tests,
                                     s_tests + 1000 * n + int(angle) % 360, angle)
                   for n in config.refine_levels if n in levels for angle in config.angles}
        refinement, refined = [], {}
        for (n, angle), sweep in pending.items():
            stats = sweep.result()
            refined[(n, angle)] = stats
            refinement.append(RefinementRow(n, angle, SweepFigures.of(stats)))
            tick("refinement", 1)
        # 6. the refined 8-SRU skill from other angles
        runs8 = {a: refined[(8, a)] for a in config.angles if (8, a) in refined}
        choice = final_skill(runs8, env, config, s_eval, executor=ex) if runs8 else None
        final = None if choice is None else replace(choice.skill, name="hallway_8")
        other_rows, final_runs = [], {}
        if final is not None:
            others = {angle: tests(final, config.other_tests, s_tests + 7 + int(angle) % 360,
                                   angle) for angle in config.other_angles}
            for angle, sweep in others.items():
                r = run_episode(final, env, seed=s_eval, options={"start_angle_deg": angle})
                stats = sweep.result()
                other_rows.append(OtherAngleRow(angle, EpisodeFigures.of(r),
                                                SweepFigures.of(stats)))
                final_runs[angle] = r
                tick("other angles", 1)
            for angle in config.angles:
                final_runs[angle] = run_episode(final, env, seed=s_eval,
                                                options={"start_angle_deg": angle})
            graph = graph.add_skill(final)
    finally:
        env.close()
    # 7. Fig. 15: a level above the tree's bottom is read as the bottom (the paper's 128 is
    # its bottom)
    bottom = max(levels)
    act_levels = {min(n, bottom): levels[min(n, bottom)] for n in config.activation_levels}
    if final is not None:
        act_levels = {**act_levels, 8: final}
    activation = {str(n): activation_profile(sk, seed=s_eval, world=config.world)
                  for n, sk in act_levels.items()}
    tick("activation", 1)
    # 8. Table I
    table = final if final is not None else levels.get(8)
    return Experiment1Result(
        config=config, seeds=seeds,
        demonstrations=DemonstrationFigures(demos, MappingProxyType(demo_runs),
                                            profiles["demonstrator"].turn_away),
        initial=initial, learning=LearningFigures.of(learner), resolution=resolution,
        graph=graph, turn_profiles=MappingProxyType(profiles), levels=level_rows,
        level_runs=MappingProxyType(level_runs), refinement=tuple(refinement), final=choice,
        final_skill=final, final_runs=MappingProxyType(final_runs),
        other_angles=tuple(other_rows), activation=MappingProxyType(activation),
        table1=None if table is None else table1(table))


# --------------------------------------------------------------------------- the files
def _axes(figsize: tuple[float, float] = (6.4, 3.6)) -> tuple[Figure, Axes]:
    fig = Figure(figsize=figsize)
    FigureCanvasAgg(fig)
    return fig, fig.subplots()


def _finish(fig: Figure, ax: Axes, xlabel: str, ylabel: str, title: str,
            legend_size: float | None = None) -> Figure:
    """Label a figure's axes and add the legend (a stage with nothing to plot has none)."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=legend_size)
    fig.tight_layout()
    return fig


def _plot_activation(activation: Mapping[str, ActivationProfile]) -> Figure:
    fig, ax = _axes()
    styles = {"128": "--", "32": ":", "8": "-"}
    for n, prof in activation.items():
        ax.plot(prof.position, prof.activated, styles.get(n, "-."), label=f"{n} SRUs")
    return _finish(fig, ax, "lateral position (-1 right wall, +1 left wall)",
                   "activated SRUs (summed over headings)",
                   "Fig. 15: SRU activations across the hallway")


def _plot_turn_profiles(profiles: Mapping[str, TurnProfile]) -> Figure:
    fig, ax = _axes()
    for name, prof in profiles.items():
        if name == "demonstrator" or int(name) >= 8:
            label = name if name == "demonstrator" else f"{name} SRUs"
            ax.plot(prof.position, prof.turn_rate, "k--" if name == "demonstrator" else ".-",
                    label=f"{label} (away {prof.turn_away:.2f})")
    ax.axhline(0.0, color="0.8", lw=0.8)
    return _finish(fig, ax, "lateral position (-1 right wall, +1 left wall)",
                   "turn rate at heading 0 (rad/s, left +)",
                   "The turn away from the walls, by level", legend_size=7)


def _plot_refinement(rows: tuple[RefinementRow, ...]) -> Figure:
    """Trials per test of every level and angle, failed tests drawn apart at the cap."""
    return plot_refinement_trials([
        {"srus": r.srus, "start_angle_deg": r.start_angle_deg, "max_trials": r.figures.max_trials,
         "success": list(r.figures.success),
         "trials_used": [r.figures.max_trials if t is None else t for t in r.figures.trials_used]}
        for r in rows])


def write(result: Experiment1Result, out: Path) -> None:
    """Write experiment 1's files into ``out``: the demonstrations (``demos.csv``), the rule
    files (initial, every level, the final 8 SRUs in every format), the skill graph, the
    figures (Figs. 11-15, turn profiles, refinement trials) and MCAP logs."""
    config, levels = result.config, result.resolution.levels
    s_demo, _, _, s_eval, _ = result.seeds
    files = Artefacts(out)
    files.demonstrations("demos", result.demonstrations.demos)
    files.skill("initial", result.initial)
    for n, sk in levels.items():
        files.skill(f"level_{n:03d}", sk)
    final = result.final_skill
    if final is not None:
        files.skill("final_8", final, formats=ALL_FORMATS)
    files.graph(result.graph)
    env = hallway_env(**config.world)
    try:
        world = env.world
        demo_runs = result.demonstrations.runs
        files.figure("fig11_demonstration", plot_trajectories(
            world, [r.trajectory for r in demo_runs.values()],
            labels=[f"demonstrator, {a:g} deg" for a in demo_runs],
            title="Fig. 11(a): task example (demonstrator)"))
        for angle in config.angles:
            runs = [(n, result.level_runs[(n, angle)]) for n in result.resolution.sizes
                    if n >= 8]
            files.figure(f"fig12_levels_{angle:g}deg", plot_trajectories(
                world, [r.trajectory for _, r in runs],
                labels=[f"{n} SRUs ({'pass' if r.success else r.reason})" for n, r in runs],
                title=f"Fig. 12: levels of the resolution tree, {angle:g} deg"))
        if final is not None:
            ang = [a for a in config.angles + config.other_angles if a in result.final_runs]
            files.figure("fig13_14_refined", plot_trajectories(
                world, [result.final_runs[a].trajectory for a in ang],
                labels=[f"refined 8 SRUs, {a:g} deg" for a in ang],
                title="Figs. 13-14: the refined 8 SRUs"))
        files.figure("fig15_activation", _plot_activation(result.activation))
        files.figure("turn_profiles", _plot_turn_profiles(result.turn_profiles))
        files.figure("refinement_trials", _plot_refinement(result.refinement))
        first = config.angles[0]
        files.episode_log("demonstrator_30deg", config.make_demonstrator(s_demo), env,
                          seed=s_eval, start_angle_deg=first)
        for name, sk in (("level_008_30deg", levels.get(8)), ("final_8_30deg", final)):
            if sk is not None:
                files.episode_log(name, sk, env, seed=s_eval, start_angle_deg=first)
    finally:
        env.close()
