"""Experiment 3 of the paper (§5.3): passing the hallway with a round obstacle by skill
synthesis.

:func:`run` computes, :func:`write` writes the files:

1. the skills: by default the paper's inputs, experiment 1's refined 8-SRU hallway skill and
   experiment 2's refined 8-SRU circle skill (those of the same
   :func:`robot.experiments.report.reproduce` run, else the shipped examples,
   :func:`example_skills`); or the skills learned here (:func:`learn_skills`: the hallway
   skill from the shared stages' demonstrations and FALCON learning,
   :mod:`robot.experiments.stages`, the circle skill from the
   :class:`robot.demonstrators.OrbitFollower` around a circle); or two skills given by the
   caller;
2. independent tests of the SOS algorithm (:func:`planner.sos.synthesize`) on
   :class:`robot.envs.HallwayObstacleEnv`, whose observation holds both skills' stimuli (the
   hallway's four and the orbit's two), each test from its own seed, up to ``max_trials``
   trials, stopping at the first pass (S12);
3. the figures: trials until sequencing succeeds, singular states, the trials that created
   new SRUs, the achievement rate, mean and variance of the trials over the tests; the
   reported test's new SRUs, its skill graph (with the learned transitions) and a greedy
   replay of its policy.

Notes
-----
Readings of the paper taken here, beyond :mod:`planner.sos`'s (docs/readings/experiment3.md
says what each measured):

- the skills are the paper's inputs, "two different 8 significant SRUs" of experiments 1 and
  2 (``Exp3Config.skills_from="paper"``): experiment 1's final 8 SRUs, learned in its
  straight hallway (they never met the turn at the end), and experiment 2's refined circle
  skill, which keeps 0.8 m from the edge of a circle of radius 1 m;
- the obstacle hallway is experiment 1's 2 m hallway, with the right turn at its end, and
  the obstacle (radius 0.45 m) moved against its right wall, 0.55 m right of the centre
  line (``Exp3Config.obstacle_env``), so that the circle skill's orbit fits in the 1.1 m on
  its left, and the hallway skill meets the walls it was refined between; alone, it runs
  into the obstacle;
- in the turn leg the heading stimulus is relative to the leg, "the orientation relative
  to the hallway" (``heading_axis="segment"``, docs/readings/synthesis.md section 18), so
  that after the right turn the hallway skill is in its possible initial states again;
- with ``skills_from="learned"`` (:meth:`Exp3Config.learned`: the 3 m hallway, the obstacle
  centred), the hallway skill is learned from experiment 1's demonstrator (the rule graded
  as a person steers) in the hallway where it is used, the obstacle task's without the
  obstacle (``Exp3Config.hallway_world``), and the circle skill around a circle of the
  obstacle's radius, the demonstrator keeping 0.3 m from its edge, from five start angles
  including -90 degrees (heading straight at the circle), with the learner's overlap 1;
- the SOS states are a uniform grid over the stimuli (:data:`STATE_GRID`), in which every
  skill is applicable (``applicable_firing=None``), not the winner SRU;
- ``epsilon=0.01`` (the paper gives none) and ``give_up=False``: a singular state where no
  candidate got away is abandoned rather than ending the test;
- so that the saved synthesized skill, run greedily, does what the passing trials did
  (docs/readings/synthesis.md section 9): ``q_init=0``, ``greedy_ties`` and ``keep_option``,
  ``min_segment_steps=5``, ``charge_steps=20``, S7 and S10 as written
  (``restart_at_singular``, ``record_on_escape``), and a test stops at a pass
  (``Exp3Config.passes_to_stop`` 1, S12) only once the values that pass started with pass 3
  greedy runs from the start, each with a fresh reset seed, as the saved skill runs them
  (``confirm_runs``, ``confirm_values="pass"``; synthesis.md sections 10 and 16: the task
  passed "with the learned new skill"); its trials to pass are still its first pass's;
- S5-S12 as synthesis.md sections 13-15 read them (:func:`default_sos_params`): a state is
  singular after 5 failures charged to it once each learned skill has had one there, the
  trial after S5 starts where the singular state was entered, the new SRU is recorded once
  the robot has kept safe 60 steps after it, with the states the robot passed through from
  there to safety (S10's "set of new SRUs", ``inner_chain``), and it then acts alone in its
  state;
- every trial starts at the hallway's default pose (x = 1 m, on the centre line, heading
  along it);
- a test is one call of :func:`planner.sos.synthesize` with the seed
  ``planner.sweep_seeds(seed_tests, n_tests)[i]`` in its own environment, so results do not
  depend on the executor; "trials until sequencing succeeds" is a test's first successful
  trial, mean and variance (``ddof=0``) are over the tests that succeeded;
- the reported test (files, replay) is the first test in test order that succeeded, else
  test 0.
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType

import gymnasium as gym
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from planner import InlineExecutor, sweep_seeds
from planner.binding import episode_outcome
from planner.composite import CompositeSkill, compress_decisions, count_switches
from planner.sos import (
    NEW_OPTION,
    PolicyRun,
    SOSParams,
    SOSResult,
    check_skills,
    run_policy,
    synthesize,
)
from rulebase import Skill
from rulebase.constraints import Interval, Options, Tuple, validate
from rulebase.graph_drawing import draw_policy

from ..envs import make_env
from ..simulate import run_episode
from ..trajectory import Trajectory
from .artefacts import Artefacts
from .paper import PAPER
from .params import (
    CircleEnvParams,
    HallwayDemonstratorParams,
    HallwayWorldParams,
    LearnerParams,
    ObstacleEnvParams,
    OrbitDemonstratorParams,
    ResetOptions,
    params_of,
    part,
)
from .stages import (
    GRADED_RULE,
    HALLWAY_WORLD,
    Progress,
    check_run,
    demonstrate,
    hallway_env,
    learn,
    no_progress,
    spawn_seeds,
)

__all__ = ["EXAMPLE_SKILLS", "STATE_GRID", "Exp3Config", "Experiment3Result", "example_skills",
           "learn_skills", "obstacle_env", "option_runs", "paper_skills", "planned_stages",
           "replay_options", "run", "skill_files", "sos_kwargs", "sos_test_seeds", "stage_seeds",
           "write"]

#: The shipped example rule files (``rulebase/examples/``) of the paper's inputs, experiment
#: 1's refined 8-SRU hallway skill and experiment 2's refined 8-SRU circle skill, that
#: experiment 3 runs on when it runs without experiments 1 and 2
#: (:func:`robot.experiments.examples.write_examples` makes them).
EXAMPLE_SKILLS: Mapping[str, str] = MappingProxyType(
    {"hallway": "experiment3_hallway", "circle": "experiment3_circle"})

#: The grid of the SOS states: the distance to the obstacle's edge in 0.5 m cells up to 4 m,
#: the heading relative to its edge in 45-degree cells, each wall near (< 0.3 m), close
#: (< 0.6 m) or farther, and the way ahead (the laser's centre beam) in 0.8 m cells up to
#: 3.2 m, so that the end wall is a state (docs/readings/synthesis.md sections 13 and 15).
STATE_GRID = (("obstacle_distance", 8, 0.0, 4.0), ("obstacle_heading", 8),
              ("right_wall", 3, 0.0, 0.9), ("left_wall", 3, 0.0, 0.9), ("centre", 4, 0.0, 3.2))


def default_sos_params() -> SOSParams:
    """Experiment 3's SOS parameters: the state grid, every skill applicable, epsilon 0.01,
    a singular state without escape abandoned rather than ending the test; ``Q`` from 0,
    ties broken in learning as in the greedy run, the running skill kept on ties, options
    run at least 5 control steps, a failure charged to the decision 20 steps before it, and
    S7 and S10 as written (``restart_at_singular``, ``record_on_escape``), and a test that
    would stop goes on unless the values its pass started with pass 3 greedy runs from the
    start (``confirm_runs``, ``confirm_values="pass"``, docs/readings/synthesis.md sections
    10 and 16).  A state is singular after 5
    failures (``n_accept``) once every learned skill has had a failure charged there
    (``direct_fail``); the inner loop breaks ties among its candidates at random
    (``inner_random_ties``), records the new SRU once the robot has kept safe for 60 steps
    (``record_safe_steps``) with new SRUs in the states it went through from there
    (``inner_chain``), and restarts the trial after S5 where the singular state was entered
    (``restart_new_singular``); a new SRU then acts alone in its state (``bind_new_srus``;
    sections 13-16)."""
    return SOSParams(state_grid=STATE_GRID, applicable_firing=None, epsilon=0.01,
                     give_up=False, q_init=0.0, greedy_ties=True, keep_option=True,
                     min_segment_steps=5, charge_steps=20, restart_at_singular=True,
                     record_on_escape=True, confirm_runs=3, confirm_values="pass",
                     n_accept=5, direct_fail=True, inner_random_ties=True,
                     record_safe_steps=60, inner_chain=True, restart_new_singular=True,
                     bind_new_srus=True)


@dataclass(frozen=True)
class Exp3Config:
    """Settings of experiment 3 (the module's Notes give the readings).

    The full run (the defaults) is 20 tests of up to 100 trials, the paper's robot's number
    of tests; :meth:`quick` is 3 tests of up to 60 trials.
    """

    #: Seconds of hallway demonstrations (this and the fields down to ``circle_learner``:
    #: the skills learned here, ``skills_from="learned"``).
    hallway_demo_seconds: float = 240.0
    #: Keyword arguments of the hallway skill's :class:`rulebase.SkillLearner`.
    hallway_learner: LearnerParams = field(default_factory=LearnerParams)
    #: Parameters of :class:`robot.demonstrators.HallwayDemonstrator`: experiment 1's
    #: (:data:`~robot.experiments.stages.GRADED_RULE`, the rule graded as a person steers).
    hallway_demonstrator: HallwayDemonstratorParams = field(
        default_factory=lambda: HallwayDemonstratorParams.of(GRADED_RULE))
    #: The hallway of the hallway skill's demonstrations (:class:`robot.envs.HallwayPassEnv`
    #: arguments over :data:`~robot.experiments.stages.HALLWAY_WORLD`): :meth:`learned`'s
    #: obstacle task's, 3 m wide with the right turn at its end, without the obstacle
    #: (change it with :attr:`obstacle_env`: they are not tied).
    hallway_world: HallwayWorldParams = field(
        default_factory=lambda: HallwayWorldParams(width=3.0, turn_length=4.0,
                                                   turn_back_deg=None))
    #: Seconds of circle demonstrations.
    circle_demo_seconds: float = 120.0
    #: Keyword arguments of :class:`robot.envs.CircleTravelEnv` for the demonstrations.
    circle_env: CircleEnvParams = field(
        default_factory=lambda: CircleEnvParams(radius=0.45, distance=1.0))
    #: Parameters of :class:`robot.demonstrators.OrbitFollower`.
    circle_demonstrator: OrbitDemonstratorParams = field(
        default_factory=lambda: OrbitDemonstratorParams(distance=0.3))
    #: Start angles (degrees) of the circle demonstrations.
    circle_angles: tuple[float, ...] = (0.0, -30.0, -60.0, -90.0, 30.0)
    #: Keyword arguments of the circle skill's :class:`rulebase.SkillLearner`.
    circle_learner: LearnerParams = field(
        default_factory=lambda: LearnerParams(overlap=1.0))
    #: Keyword arguments of :class:`robot.envs.HallwayObstacleEnv`: experiment 1's 2 m
    #: hallway, with the obstacle against its right wall (0.55 m right of the centre line),
    #: so that the circle skill's orbit fits beside it on the left
    #: (docs/readings/synthesis.md section 15), and the heading perceived relative to the
    #: turn leg once the robot is in it (``heading_axis="segment"``, section 18;
    #: :meth:`learned`: 3 m, centred, the heading relative to the corridor).
    obstacle_env: ObstacleEnvParams = field(
        default_factory=lambda: ObstacleEnvParams(width=2.0, obstacle_y=-0.55,
                                                  heading_axis="segment"))
    #: ``reset`` options of every trial.
    options: ResetOptions = field(
        default_factory=lambda: ResetOptions(start_angle_deg=0.0))
    #: Independent SOS tests (the paper's robot: 20).
    n_tests: int = 20
    #: Trials per test at most.
    max_trials: int = 100
    #: Control steps per trial at most (150 s at 10 Hz, the environment's own limit).
    max_steps: int | None = 1500
    #: The SOS parameters (:func:`default_sos_params`).
    sos_params: SOSParams = field(default_factory=default_sos_params)
    #: A test stops once this many consecutive trials passed
    #: (:func:`planner.sos.synthesize`'s ``passes_to_stop``; 1: at a pass, S12, which with
    #: ``SOSParams.confirm_runs`` is a pass its greedy check confirmed).
    passes_to_stop: int = 1
    #: Where the skills come from when :func:`run` is not given them: ``"paper"``, the
    #: paper's inputs, experiment 1's refined 8-SRU hallway skill and experiment 2's
    #: refined 8-SRU circle skill (:func:`robot.experiments.report.reproduce` hands over
    #: those of the same run; alone, the shipped examples, :func:`example_skills`), or
    #: ``"learned"``: learned here from the demonstrators (:func:`learn_skills`).
    skills_from: str = "paper"
    #: The values of the synthesized skill that is saved and run greedily
    #: (:meth:`planner.composite.CompositeSkill.from_result`'s ``values``): ``"final"``, the
    #: values at the end of the test, or ``"pass"``, those the last passing trial started with;
    #: ``"checked"`` (docs/readings/synthesis.md section 13e): the values the greedy check
    #: (``SOSParams.confirm_runs``, ``confirm_values``) confirmed if the test stopped on a
    #: confirmed pass, else those the last passing trial started with
    #: (``SOSResult.confirmed``).
    composite_values: str = "checked"

    @classmethod
    def quick(cls) -> Exp3Config:
        """3 tests of up to 60 trials (with :meth:`learned`'s skills, the hallway skill is
        learned in full)."""
        return cls(n_tests=3, max_trials=60)

    @classmethod
    def learned(cls, **changes: object) -> Exp3Config:
        """The skills learned here (:func:`learn_skills`), in the 3 m hallway with the
        obstacle on its centre line, where they were measured (experiment 3 before it took
        the paper's inputs); ``changes`` override fields."""
        return cls(**{"skills_from": "learned",
                      "obstacle_env": ObstacleEnvParams(width=3.0), **changes})

    def __post_init__(self) -> None:
        validate(self, EXP3_CONSTRAINTS, "Exp3Config")


_SECONDS = Interval(float, 0, None, closed="neither", text="seconds > 0")

#: :class:`Exp3Config`'s declared constraints (:func:`rulebase.constraints.validate`).
EXP3_CONSTRAINTS: Mapping[str, object] = MappingProxyType({
    "hallway_demo_seconds": _SECONDS,
    "hallway_learner": part(LearnerParams),
    "hallway_demonstrator": part(HallwayDemonstratorParams),
    "hallway_world": part(HallwayWorldParams),
    "circle_demo_seconds": _SECONDS,
    "circle_env": part(CircleEnvParams),
    "circle_demonstrator": part(OrbitDemonstratorParams),
    "circle_angles": Tuple(Interval(float), text="at least one angle (degrees)"),
    "circle_learner": part(LearnerParams),
    "obstacle_env": part(ObstacleEnvParams),
    "options": part(ResetOptions),
    "n_tests": Interval(int, 1, None),
    "max_trials": Interval(int, 1, None),
    "max_steps": [None, Interval(int, 1, None)],
    "sos_params": params_of(SOSParams),
    "passes_to_stop": Interval(int, 1, None),
    "composite_values": Options("final", "pass", "checked"),
    "skills_from": Options("paper", "learned"),
})


def stage_seeds(seed: int) -> tuple[int, int, int]:
    """Seeds of the stages (the skills' demonstrations and learning, the greedy replay, the
    tests) from one seed."""
    a, b, c = spawn_seeds(seed, 3)
    return a, b, c


def obstacle_env(**kwargs: object) -> gym.Env:
    """A fresh hallway-with-obstacle environment (module level: picklable for pools)."""
    return make_env("hallway-obstacle", **kwargs)


def learn_skills(config: Exp3Config, seed: int) -> tuple[Skill, Skill]:
    """Stage 1: the hallway and circle skills learned from their demonstrators."""
    s_hd, s_hl, s_cd, s_cl = spawn_seeds(seed, 4)
    demos = demonstrate("hallway", seconds=config.hallway_demo_seconds, seed=s_hd,
                        demonstrator=config.hallway_demonstrator,
                        env_kwargs={**HALLWAY_WORLD, **config.hallway_world})
    env = hallway_env(**config.hallway_world)
    try:
        hallway = learn(demos, env, name="hallway", seed=s_hl,
                        params=config.hallway_learner).skill_
    finally:
        env.close()
    demos = demonstrate("circle", seconds=config.circle_demo_seconds, seed=s_cd % (2**31),
                        demonstrator=config.circle_demonstrator, env_kwargs=config.circle_env,
                        start_angles=config.circle_angles)
    env = make_env("circle", **config.circle_env)
    try:
        circle = learn(demos, env, name="circle", seed=s_cl, params=config.circle_learner).skill_
    finally:
        env.close()
    return hallway, circle


def paper_skills(hallway: Skill, circle: Skill) -> tuple[Skill, Skill]:
    """The paper's inputs as experiment 3 runs them: experiment 1's refined 8-SRU hallway
    skill and experiment 2's refined 8-SRU circle skill, renamed ``hallway`` and
    ``circle`` (the SOS options' names)."""
    hallway, circle = _given((hallway, circle))
    return replace(hallway, name="hallway"), replace(circle, name="circle")


def example_skills() -> tuple[Skill, Skill]:
    """The shipped examples of the paper's inputs (:data:`EXAMPLE_SKILLS`), as
    :func:`paper_skills` names them."""
    return skill_files()


def skill_files(hallway: str | Path | None = None,
                circle: str | Path | None = None) -> tuple[Skill, Skill]:
    """The paper's inputs read from rule files (``fuzzy-skills reproduce``'s
    ``experiment3/hallway.rules``, ``circle.rules`` or any skill file), the shipped example
    (:data:`EXAMPLE_SKILLS`) where a file is None, as :func:`paper_skills` names them."""
    from rulebase import load_skill
    from rulebase.io import example_path

    files = {"hallway": hallway, "circle": circle}
    return paper_skills(*(load_skill(example_path(EXAMPLE_SKILLS[k]) if files[k] is None
                                     else files[k]) for k in ("hallway", "circle")))


def sos_test_seeds(config: Exp3Config, seed: int = 0) -> list[int]:
    """The seed of each SOS test of :func:`run` at ``seed`` (test ``i`` takes entry ``i``)."""
    return sweep_seeds(int(stage_seeds(seed)[2]), config.n_tests)


def sos_kwargs(config: Exp3Config) -> dict[str, object]:
    """The keyword arguments of :func:`planner.sos.synthesize` in every SOS test of
    :func:`run` (all but the skills, the environment and the seed)."""
    return {"max_trials": config.max_trials, "params": config.sos_params,
            "options": dict(config.options), "max_steps": config.max_steps,
            "passes_to_stop": config.passes_to_stop}


def _sos_test(skills: tuple[Skill, ...], env_kwargs: Mapping[str, object], seed: int,
              kwargs: Mapping[str, object]) -> SOSResult:
    """One SOS test in a fresh environment (module level: runs in any executor)."""
    env = obstacle_env(**env_kwargs)
    try:
        return synthesize(list(skills), env, seed=seed, **kwargs)
    finally:
        env.close()


def _composite(r: SOSResult, config: Exp3Config) -> CompositeSkill:
    """A test's synthesized skill, with the values ``config.composite_values`` names."""
    return CompositeSkill.from_result(r, "obstacle_pass",
                                      config.composite_values if r.success else "final")


def _composite_run(r: SOSResult, config: Exp3Config, seed: int) -> dict[str, object]:
    """A test's synthesized skill through its text file form, run greedily once."""
    env_kwargs, options, max_steps = config.obstacle_env, config.options, config.max_steps
    composite = CompositeSkill.from_text(_composite(r, config).to_text())
    env = obstacle_env(**env_kwargs)
    try:
        outcome, steps, decisions = composite.run(env, seed=seed, options=dict(options),
                                                  max_steps=max_steps)
    finally:
        env.close()
    return {"outcome": outcome, "steps": steps, "decisions": len(decisions),
            "switches": count_switches(decisions), "sequence": compress_decisions(decisions)}


def _test_row(r: SOSResult, i: int) -> dict[str, object]:
    f = r.figures()
    return {
        "test": i,
        **{k: f[k] for k in ("success", "trials", "first_success")},
        "singular": bool(r.singular_states),
        **{k: f[k] for k in ("singular_states", "singular_trials", "new_srus", "new_sru_trials",
                             "new_sru_actions", "terminated", "abandoned_states")},
        "confirmations": [list(c) for c in r.confirmations],
        "trials_using": {name: sum(name in s for s in r.sequences) for name in r.options},
        "seed": f["seed"],
    }


def replay_options(skills: tuple[Skill, ...], env: gym.Env,
                   trajectory: Trajectory) -> tuple[str, ...]:
    """The option that commanded each control step of a greedy replay in ``env``.

    A step belongs to the learned skill whose action on that step's stimuli (reordered to
    the environment's responses and clipped to its action space, as the SOS executes a
    skill) is the command given; where two skills give it, to the one of the step before,
    else the first; where none does, to :data:`planner.sos.NEW_OPTION` (a new SRU's or a
    candidate's crisp action).

    Examples
    --------
    >>> option_runs(("hallway", "hallway", "circle", "hallway"))
    (('hallway', 2), ('circle', 1), ('hallway', 1))
    """
    base = env.unwrapped
    names = [v.name for v in base.responses]
    low = np.asarray(env.action_space.low, dtype=np.float64)
    high = np.asarray(env.action_space.high, dtype=np.float64)
    index = {n: j for j, n in enumerate(trajectory.stimulus_names)}
    X = np.asarray(trajectory.stimuli, dtype=np.float64)
    actions = np.asarray(trajectory.actions, dtype=np.float64)
    commands = []
    for sk in skills:
        cols = [index[n] for n in sk.stimulus_names]
        order = [sk.response_names.index(n) for n in names]
        y = np.atleast_2d(sk.act(X[: len(actions)][:, cols]))[:, order]
        commands.append(np.clip(y, low, high).astype(env.action_space.dtype))
    out: list[str] = []
    for k, a in enumerate(actions):
        match = [sk.name for sk, y in zip(skills, commands, strict=True)
                 if np.allclose(y[k], a, rtol=1e-5, atol=1e-6)]
        if not match:
            out.append(NEW_OPTION)
        else:
            out.append(out[-1] if out and out[-1] in match else match[0])
    return tuple(out)


def option_runs(options: tuple[str, ...]) -> tuple[tuple[str, int], ...]:
    """Runs of the same option: ``(name, steps)`` in order."""
    return tuple((name, len(list(run))) for name, run in itertools.groupby(options))


def _mean_var(values: list[float]) -> tuple[float | None, float | None]:
    if not values:
        return None, None
    a = np.asarray(values, dtype=np.float64)
    return float(a.mean()), float(a.var(ddof=0))


@dataclass(frozen=True)
class Experiment3Result:
    """Everything experiment 3 computed (:func:`run`); :meth:`summary` is its part of
    ``summary.json``.

    Attributes
    ----------
    config : Exp3Config
    skills_source : str
        ``"learned"`` (:func:`learn_skills`), ``"examples"`` (:func:`example_skills`), or
        what the caller of :func:`run` named the skills it gave (default ``"given"``).
    hallway, circle : Skill
    tests : tuple of SOSResult
        One per test, in test order.
    reported : int
        The reported test (the first that succeeded, else 0).
    replay : PolicyRun
        The greedy replay of the reported test's policy.
    replay_trajectory : Trajectory or None
        Its path, stimuli and commands.
    replay_options : tuple of str
        The option that commanded each of its control steps (:func:`replay_options`).
    replay_seed : int
        The seed of the replay's ``env.reset`` (:func:`write` replays it again to log it).
    composite_runs : tuple of (int, dict)
        Per test that succeeded, ``(test, run)``: its synthesized skill
        (:meth:`planner.sos.SOSResult.composite`) read back from its text form and run
        greedily once: outcome, steps, decisions, switches and the compressed sequence.
    skills_alone : tuple of (str, dict)
        Each given skill run alone in the obstacle hallway (:func:`skills_alone`): whether
        the task needs sequencing at all with these skills.
    """

    config: Exp3Config
    skills_source: str
    hallway: Skill
    circle: Skill
    tests: tuple[SOSResult, ...]
    reported: int
    replay: PolicyRun
    replay_trajectory: Trajectory | None = None
    replay_options: tuple[str, ...] = ()
    replay_seed: int = 0
    composite_runs: tuple[tuple[int, dict[str, object]], ...] = ()
    skills_alone: tuple[tuple[str, dict[str, object]], ...] = ()

    @property
    def reported_result(self) -> SOSResult:
        return self.tests[self.reported]

    @property
    def new_skill(self) -> Skill | None:
        """The reported test's new SRUs (None: it created none)."""
        return self.reported_result.new_skill

    def summary(self) -> dict[str, object]:
        """The JSON-ready figures (the ``experiment3`` part of ``summary.json``)."""
        c, tests = self.config, self.tests
        used = [float(r.first_success) for r in tests if r.success]
        mean, var = _mean_var(used)
        first_new = [float(r.new_sru_trials[0]) for r in tests if r.new_sru_trials]
        p = c.sos_params
        return {
            "skills_source": self.skills_source,
            "world": dict(c.obstacle_env),
            "skills": {sk.name: {"srus": sk.n_srus, "stimuli": list(sk.stimulus_names)}
                       for sk in (self.hallway, self.circle)},
            "tests": [_test_row(r, i) for i, r in enumerate(tests)],
            "summary": {
                "tests": c.n_tests, "max_trials": c.max_trials,
                "achievement_rate": len(used) / c.n_tests,
                "trials_mean": mean, "trials_var": var,
                "trials_used": [r.first_success for r in tests],
                "singular_rate": sum(bool(r.singular_states) for r in tests) / c.n_tests,
                "new_sru_rate": sum(bool(r.new_states) for r in tests) / c.n_tests,
                "first_new_sru_trial_mean": _mean_var(first_new)[0],
                "new_sru_trials": sorted(t for r in tests for t in r.new_sru_trials),
                "terminated": sum(r.terminated for r in tests),
                "candidates": int(tests[0].candidates.shape[0]),
            },
            "paper": PAPER.experiment3.summary(),
            "params": {f: (list(v) if isinstance(v, tuple) else v)
                       for f, v in ((f, getattr(p, f)) for f in p.__dataclass_fields__)},
            "options": dict(c.options),
            "reported_test": self._reported_summary(),
            "composite_runs": {
                "passes": sum(run["outcome"] == "success" for _, run in self.composite_runs),
                "of": len(self.composite_runs),
                "runs": [{"test": i, **run} for i, run in self.composite_runs],
            },
            "skills_alone": {name: dict(run) for name, run in self.skills_alone},
        }

    def _reported_summary(self) -> dict[str, object]:
        rep, new = self.reported_result, self.new_skill
        where = [] if new is None else [
            {"sru": sru.name, "state": rep.states[s], "trial": t,
             "stimuli": {v.name: float(g.mean) for v, g in zip(new.stimuli, sru.premise,
                                                               strict=True)},
             "response": {v.name: float(g.mean) for v, g in zip(new.responses, sru.consequent,
                                                                strict=True)}}
            for sru, s, t in zip(new.srus, rep.new_states, rep.new_sru_trials, strict=True)]
        return {
            "test": self.reported,
            "first_success": rep.first_success,
            "outcomes": list(rep.outcomes),
            "steps": list(rep.steps),
            "last_sequence": list(rep.sequences[-1]) if rep.sequences else [],
            "policy": rep.policy(),
            "new_srus": where,
            "replay": {"outcome": self.replay.outcome, "steps": self.replay.steps,
                       "sequence": list(self.replay.sequence),
                       "runs": [[n, c] for n, c in option_runs(self.replay_options)]},
            "files": {"new_srus": "new_srus.rules" if new is not None else None,
                      "graphml": "skill_graph.graphml", "node_link": "skill_graph.json",
                      "graph_figure": "figures/skill_graph.png",
                      "skills": ["hallway.rules", "circle.rules"]},
        }


def _given(skills: object) -> tuple[Skill, Skill]:
    try:
        hallway, circle = skills  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ValueError(f"skills: expected (hallway skill, circle skill), "
                         f"but got {skills!r}") from None
    for sk in (hallway, circle):
        if not isinstance(sk, Skill):
            raise TypeError(f"skills: expected rulebase.Skill objects, but got {sk!r}")
    return hallway, circle


def skills_alone(skills: tuple[Skill, Skill], config: Exp3Config, seed: int
                 ) -> tuple[tuple[str, dict[str, object]], ...]:
    """Each skill run alone, greedily, in the obstacle hallway from the trials' start
    (``config.options``, reset seed ``seed``, at most ``config.max_steps``): ``(name,
    {"outcome", "reason", "steps", "x", "y"})``, the last two the robot's final position (m).

    A hallway skill that passes alone needs no sequencing in this world, and SOS's figures
    then say nothing about sequencing (docs/readings/experiment3.md, "A world for any
    hallway skill")."""
    env = obstacle_env(**config.obstacle_env)
    out = []
    try:
        for sk in skills:
            r = run_episode(sk, env, seed=seed, options=dict(config.options),
                            max_steps=config.max_steps)
            outcome = episode_outcome(r.failure, {"success": r.success})
            t = r.trajectory
            out.append((sk.name, {"outcome": outcome, "reason": r.reason, "steps": r.steps,
                                  "x": round(float(t.x[-1]), 3),
                                  "y": round(float(t.y[-1]), 3)}))
    finally:
        env.close()
    return tuple(out)


def planned_stages(config: Exp3Config) -> dict[str, int]:
    """The ``progress`` calls :func:`run` makes per stage: the skills, one per SOS test, the
    report.

    Examples
    --------
    >>> planned_stages(Exp3Config.quick())
    {'skills': 1, 'tests': 3, 'report': 1}
    """
    return {"skills": 1, "tests": config.n_tests, "report": 1}


def start(config: Exp3Config, *, seed: int = 0, executor: cf.Executor | None = None
          ) -> cf.Future | None:
    """Submit what depends on ``config`` and ``seed`` alone, for :func:`run`'s ``started``:
    on learned skills (``skills_from="learned"``) their learning (:func:`learn_skills`, with
    the seed :func:`run` would give it), so that
    :func:`~robot.experiments.report.reproduce` starts it while the experiments before this
    one run.  None on the paper's inputs, which wait for experiments 1 and 2 (or are the
    shipped examples)."""
    seed = check_run(config, Exp3Config, seed)
    if config.skills_from != "learned":
        return None
    ex = executor if executor is not None else InlineExecutor()
    return ex.submit(learn_skills, config, stage_seeds(seed)[0])


def run(config: Exp3Config, *, seed: int = 0, executor: cf.Executor | None = None,
        progress: Progress | None = None,
        skills: tuple[Skill, Skill] | None = None,
        skills_source: str = "given",
        started: cf.Future | None = None) -> Experiment3Result:
    """Run experiment 3 (no files: :func:`write` writes them).

    Parameters
    ----------
    config : Exp3Config
    seed : int
        Everything random derives from it: demonstrations, learning, the tests.
    executor : concurrent.futures.Executor, optional
        Where the SOS tests run (default: in this process).  The results do not depend on it.
    progress : callable, optional
        ``progress(stage, n)`` after each piece of work.
    skills : (Skill, Skill), optional
        The hallway-passing and circle-traveling skills; default: as
        ``config.skills_from`` says, the shipped examples of the paper's inputs
        (:func:`example_skills`) or learned here (:func:`learn_skills`).
    skills_source : str
        What the result records as the given skills' source (``skills_source``; e.g.
        ``"experiments 1 and 2"`` when :func:`robot.experiments.report.reproduce` hands over
        those of the same run); without ``skills``: ``"examples"`` or ``"learned"``.
    started : Future, optional
        What :func:`start` returned for the same ``config`` and ``seed``: the learned skills
        (``skills_from="learned"`` only; ignored when ``skills`` is given).

    Raises
    ------
    ValueError
        If ``seed`` is not an integer >= 0, or the skills do not fit the environment.
    """
    seed = check_run(config, Exp3Config, seed)
    tick = progress or no_progress
    s_skills, s_eval, _ = stage_seeds(seed)
    if started is not None and config.skills_from != "learned":
        raise ValueError(f"started: expected None with skills_from={config.skills_from!r} "
                         f"(start() submits nothing then), but got {started!r}")
    # 1. the learned skills
    if skills is not None:
        hallway, circle = _given(skills)
        source = str(skills_source)
    elif config.skills_from == "learned":
        hallway, circle = (learn_skills(config, s_skills) if started is None
                           else started.result())
        source = "learned"
    else:
        hallway, circle = example_skills()
        source = "examples"
    tick("skills", 1)
    # check the skills against the environment here, with a clear error, before any test
    probe = obstacle_env(**config.obstacle_env)
    try:
        check_skills([hallway, circle], probe, params=config.sos_params)
    finally:
        probe.close()
    # 2. the SOS tests
    kwargs = sos_kwargs(config)
    ex = executor if executor is not None else InlineExecutor()
    futures = {ex.submit(_sos_test, (hallway, circle), dict(config.obstacle_env), s, kwargs): i
               for i, s in enumerate(sos_test_seeds(config, seed))}
    results: dict[int, SOSResult] = {}
    for fut in cf.as_completed(futures):
        results[futures[fut]] = fut.result()
        tick("tests", 1)
    ordered = tuple(results[i] for i in range(config.n_tests))
    # 3. the reported test and its greedy replay
    pick = next((i for i, r in enumerate(ordered) if r.success), 0)
    env = obstacle_env(**config.obstacle_env)
    try:
        replay = run_policy(ordered[pick], env, seed=s_eval, options=dict(config.options),
                            max_steps=config.max_steps)
        path = env.unwrapped.trajectory
        steps = replay_options((hallway, circle), env, path)
    finally:
        env.close()
    # 4. each passing test's synthesized skill, through its file form, run greedily
    composite_runs = tuple(
        (i, _composite_run(r, config, s_eval))
        for i, r in enumerate(ordered) if r.success)
    alone = skills_alone((hallway, circle), config, int(s_eval))
    tick("report", 1)
    return Experiment3Result(config, source, hallway, circle,
                             ordered, pick, replay, path, steps, int(s_eval),
                             composite_runs, alone)


#: Colours of the options in the replay's figure.
_OPTION_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")


def _plot_learning(result: Experiment3Result) -> Figure:
    """Each test's trials: the control steps each lasted, its first pass starred, and the
    trials each test took to pass (a test that did not pass drawn apart, at the cap)."""
    c = result.config
    fig = Figure(figsize=(9.6, 3.8))
    FigureCanvasAgg(fig)
    curve, bars = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3, 2]})
    for i, r in enumerate(result.tests):
        trials = np.arange(1, len(r.steps) + 1)
        line, = curve.plot(trials, r.steps, lw=0.9, label=f"test {i}")
        if r.first_success is not None:
            curve.plot([r.first_success], [r.steps[r.first_success - 1]], "*", ms=10,
                       color=line.get_color())
    curve.set_xlabel("trial")
    curve.set_ylabel("control steps of the trial")
    curve.set_title("SOS learning: each test's trials (* its first pass)", fontsize=9)
    if len(result.tests) <= 10:
        curve.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    used = [r.first_success for r in result.tests]
    xs = np.arange(len(used))
    passed = [u is not None for u in used]
    if any(passed):
        bars.bar(xs[passed], [u for u in used if u is not None], color="tab:blue",
                 label="trials to pass")
    if not all(passed):
        bars.bar(xs[~np.asarray(passed)], [c.max_trials] * (len(used) - sum(passed)),
                 color="none", edgecolor="tab:red", hatch="//",
                 label=f"no pass within {c.max_trials} trials")
    p = PAPER.experiment3
    bars.axhline(p.robot_trials_mean, color="0.3", ls="--", lw=0.9,
                 label=f"paper (robot): {p.robot_trials_mean:g}")
    bars.set_xlabel("test")
    bars.set_xticks(xs)
    bars.set_ylabel("trials")
    bars.set_ylim(0, max(c.max_trials, p.robot_trials_mean) * 1.15)
    bars.set_title("Trials to pass, per test", fontsize=9)
    bars.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2)
    fig.tight_layout()
    return fig


def _plot_graph(result: Experiment3Result) -> Figure:
    """The reported test's skill graph: with a grid of states, each visited cell on its grid
    coloured by its greedy option, the switches and the new SRUs
    (:func:`rulebase.graph_drawing.draw_policy`, the grid's stimuli taken in turn for x and
    y); with SRU states, the whole graph."""
    rep = result.reported_result
    fig = Figure(figsize=(9.0, 7.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    grid = rep.params.state_grid
    if grid is None:
        rep.graph.draw(ax=ax, labels=False)
    else:
        names = tuple(e[0] for e in grid)
        draw_policy(rep.graph, x=names[0::2], y=names[1::2], ax=ax)
    return fig


def _plot_replay(result: Experiment3Result, world: object) -> Figure:
    """The greedy replay's path over the map, coloured by the option that commanded it."""
    from ..plotting import plot_trajectories

    path = result.replay_trajectory
    if path is None:
        raise ValueError("result: expected the replay's trajectory, but it has none")
    rp = result.replay
    fig = plot_trajectories(world, path, robot_every=0.0,
                            title=f"Greedy replay of test {result.reported}'s policy: "
                                  f"{rp.outcome} after {rp.steps} steps")
    ax = fig.axes[0]
    names = list(dict.fromkeys(result.replay_options))
    colour = {n: _OPTION_COLOURS[k % len(_OPTION_COLOURS)] for k, n in enumerate(names)}
    k = 0
    for name, n in option_runs(result.replay_options):
        # step j moves the robot from pose j to pose j + 1
        ax.plot(path.x[k:k + n + 1], path.y[k:k + n + 1], color=colour[name], lw=2.2,
                solid_capstyle="butt")
        k += n
    from matplotlib.lines import Line2D

    ax.legend([Line2D([], [], color=colour[n], lw=2.2) for n in names], names, fontsize=8,
              loc="upper left", bbox_to_anchor=(1.0, 1.0), title="option")
    fig.tight_layout()
    return fig


def write(result: Experiment3Result, out: Path) -> None:
    """Write experiment 3's files into ``out``: the skills (``hallway.rules``,
    ``circle.rules``), the reported test's new SRUs (``new_srus.rules``, when there are any),
    its synthesized skill (``obstacle_pass.composite`` and ``.composite.json``, which
    ``fuzzy-skills simulate FILE --task obstacle --width 2.0 --obstacle-y -0.55
    --heading-axis segment`` runs greedily in the default world), its skill graph, the
    figures (``figures/sos_learning.png``: every test's trials and the trials to pass;
    ``figures/skill_graph.png``: the skill graph, its greedy policy on the grid's cells;
    ``figures/replay.png``: the greedy replay's path coloured by option) and the MCAP log of
    the greedy replay (``logs/replay.mcap``, each switch an event)."""
    c = result.config
    files = Artefacts(out)
    files.skills({"hallway": result.hallway, "circle": result.circle})
    if result.new_skill is not None:
        files.skill("new_srus", result.new_skill)
    files.composite("obstacle_pass", _composite(result.reported_result, c))
    files.graph(result.reported_result.graph)
    files.figure("sos_learning", _plot_learning(result))
    files.figure("skill_graph", _plot_graph(result))
    env = obstacle_env(**c.obstacle_env)
    try:
        if result.replay_trajectory is not None:
            files.figure("replay", _plot_replay(result, env.world))
        files.policy_log(
            "replay", env,
            lambda e: run_policy(result.reported_result, e, seed=result.replay_seed,
                                 options=dict(c.options), max_steps=c.max_steps),
            options=dict(c.options), labels=result.replay_options)
    finally:
        env.close()
