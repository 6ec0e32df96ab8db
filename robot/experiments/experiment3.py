"""Experiment 3 of the paper (§5.3): passing the hallway with a round obstacle by skill
synthesis.

:func:`run` computes, :func:`write` writes the files:

1. the learned skills (:func:`learn_skills`): the hallway-passing skill (the shared stages'
   demonstrations and FALCON learning, :mod:`robot.experiments.stages`) and the
   circle-traveling skill (the :class:`robot.demonstrators.OrbitFollower` around a circle),
   or two skills given by the caller;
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

- the obstacle hallway is 3 m wide (``Exp3Config.obstacle_env``);
- the hallway-passing skill is learned from experiment 1's demonstrator (the rule graded
  as a person steers) in the hallway where it is used: the obstacle task's, without the
  obstacle (``Exp3Config.hallway_world``);
- the circle-traveling skill is learned around a circle of the obstacle's radius, the
  demonstrator keeping 0.3 m from its edge, from five start angles including -90 degrees
  (heading straight at the circle), with the learner's overlap 1;
- the SOS states are a uniform grid over the stimuli (:data:`STATE_GRID`), in which every
  skill is applicable (``applicable_firing=None``), not the winner SRU;
- ``epsilon=0.01`` (the paper gives none) and ``give_up=False``: a singular state where no
  candidate got away is abandoned rather than ending the test;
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
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np

from planner import InlineExecutor, sweep_seeds
from planner.composite import CompositeSkill, compress_decisions, count_switches
from planner.sos import PolicyRun, SOSParams, SOSResult, check_skills, run_policy, synthesize
from rulebase import Skill

from ..envs import make_env
from .artefacts import Artefacts
from .paper import PAPER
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

__all__ = ["STATE_GRID", "Exp3Config", "Experiment3Result", "learn_skills", "obstacle_env",
           "run", "stage_seeds", "write"]

#: The grid of the SOS states: the distance to the obstacle's edge in 0.5 m cells up to 4 m,
#: the heading relative to its edge in 45-degree cells, and each wall near (< 0.3 m), close
#: (< 0.6 m) or farther.
STATE_GRID = (("obstacle_distance", 8, 0.0, 4.0), ("obstacle_heading", 8),
              ("right_wall", 3, 0.0, 0.9), ("left_wall", 3, 0.0, 0.9))


def default_sos_params() -> SOSParams:
    """Experiment 3's SOS parameters: the state grid, every skill applicable, epsilon 0.01,
    a singular state without escape abandoned rather than ending the test."""
    return SOSParams(state_grid=STATE_GRID, applicable_firing=None, epsilon=0.01,
                     give_up=False)


@dataclass(frozen=True)
class Exp3Config:
    """Settings of experiment 3 (the module's Notes give the readings).

    The full run (the defaults) is 20 tests of up to 100 trials, the paper's robot's number
    of tests; :meth:`quick` is 3 tests of up to 60 trials.
    """

    #: Seconds of hallway demonstrations.
    hallway_demo_seconds: float = 240.0
    #: Keyword arguments of the hallway skill's :class:`rulebase.SkillLearner`.
    hallway_learner: dict[str, object] = field(default_factory=dict)
    #: Parameters of :class:`robot.demonstrators.HallwayDemonstrator`: experiment 1's
    #: (:data:`~robot.experiments.stages.GRADED_RULE`, the rule graded as a person steers).
    hallway_demonstrator: dict[str, object] = field(default_factory=lambda: dict(GRADED_RULE))
    #: The hallway of the hallway skill's demonstrations (:class:`robot.envs.HallwayPassEnv`
    #: arguments over :data:`~robot.experiments.stages.HALLWAY_WORLD`): the obstacle task's,
    #: 3 m wide with the right turn at its end, without the obstacle (change it with
    #: :attr:`obstacle_env`: they are not tied).
    hallway_world: dict[str, object] = field(
        default_factory=lambda: {"width": 3.0, "turn_length": 4.0, "turn_back_deg": None})
    #: Seconds of circle demonstrations.
    circle_demo_seconds: float = 120.0
    #: Keyword arguments of :class:`robot.envs.CircleTravelEnv` for the demonstrations.
    circle_env: dict[str, object] = field(
        default_factory=lambda: {"radius": 0.45, "distance": 1.0})
    #: Parameters of :class:`robot.demonstrators.OrbitFollower`.
    circle_demonstrator: dict[str, object] = field(default_factory=lambda: {"distance": 0.3})
    #: Start angles (degrees) of the circle demonstrations.
    circle_angles: tuple[float, ...] = (0.0, -30.0, -60.0, -90.0, 30.0)
    #: Keyword arguments of the circle skill's :class:`rulebase.SkillLearner`.
    circle_learner: dict[str, object] = field(default_factory=lambda: {"overlap": 1.0})
    #: Keyword arguments of :class:`robot.envs.HallwayObstacleEnv`.
    obstacle_env: dict[str, object] = field(default_factory=lambda: {"width": 3.0})
    #: ``reset`` options of every trial.
    options: dict[str, float] = field(default_factory=lambda: {"start_angle_deg": 0.0})
    #: Independent SOS tests (the paper's robot: 20).
    n_tests: int = 20
    #: Trials per test at most.
    max_trials: int = 100
    #: Control steps per trial at most (150 s at 10 Hz, the environment's own limit).
    max_steps: int | None = 1500
    #: The SOS parameters (:func:`default_sos_params`).
    sos_params: SOSParams = field(default_factory=default_sos_params)

    @classmethod
    def quick(cls) -> Exp3Config:
        """3 tests of up to 60 trials; the hallway skill is learned in full."""
        return cls(n_tests=3, max_trials=60)

    def __post_init__(self) -> None:
        # to be declared in rulebase/constraints.py's table when it lands
        for name in ("n_tests", "max_trials"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"Exp3Config {name}: expected an integer >= 1, but got {v!r}")
        for name in ("hallway_demo_seconds", "circle_demo_seconds"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    np.isfinite(v) and v > 0):
                raise ValueError(f"Exp3Config {name}: expected seconds > 0, but got {v!r}")
        if not self.circle_angles:
            raise ValueError("Exp3Config circle_angles: expected at least one angle, "
                             "but got none")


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


def _sos_test(skills: tuple[Skill, ...], env_kwargs: Mapping[str, object], seed: int,
              kwargs: Mapping[str, object]) -> SOSResult:
    """One SOS test in a fresh environment (module level: runs in any executor)."""
    env = obstacle_env(**env_kwargs)
    try:
        return synthesize(list(skills), env, seed=seed, **kwargs)
    finally:
        env.close()


def _composite_run(r: SOSResult, env_kwargs: Mapping[str, object], seed: int,
                   options: Mapping[str, object], max_steps: int | None) -> dict[str, object]:
    """A test's synthesized skill through its text file form, run greedily once."""
    composite = CompositeSkill.from_text(r.composite("obstacle_pass").to_text())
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
        "trials_using": {name: sum(name in s for s in r.sequences) for name in r.options},
        "seed": f["seed"],
    }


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
    skills_source : {"learned", "given"}
    hallway, circle : Skill
    tests : tuple of SOSResult
        One per test, in test order.
    reported : int
        The reported test (the first that succeeded, else 0).
    replay : PolicyRun
        The greedy replay of the reported test's policy.
    composite_runs : tuple of (int, dict)
        Per test that succeeded, ``(test, run)``: its synthesized skill
        (:meth:`planner.sos.SOSResult.composite`) read back from its text form and run
        greedily once: outcome, steps, decisions, switches and the compressed sequence.
    """

    config: Exp3Config
    skills_source: str
    hallway: Skill
    circle: Skill
    tests: tuple[SOSResult, ...]
    reported: int
    replay: PolicyRun
    composite_runs: tuple[tuple[int, dict[str, object]], ...] = ()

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
                       "sequence": list(self.replay.sequence)},
            "files": {"new_srus": "new_srus.rules" if new is not None else None,
                      "graphml": "skill_graph.graphml", "node_link": "skill_graph.json",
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


def run(config: Exp3Config, *, seed: int = 0, executor: cf.Executor | None = None,
        progress: Progress | None = None,
        skills: tuple[Skill, Skill] | None = None) -> Experiment3Result:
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
        The hallway-passing and circle-traveling skills; default: learned here (stage 1).

    Raises
    ------
    ValueError
        If ``seed`` is not an integer >= 0, or the skills do not fit the environment.
    """
    seed = check_run(config, Exp3Config, seed)
    tick = progress or no_progress
    s_skills, s_eval, s_tests = stage_seeds(seed)
    # 1. the learned skills
    hallway, circle = learn_skills(config, s_skills) if skills is None else _given(skills)
    tick("skills", 1)
    # check the skills against the environment here, with a clear error, before any test
    probe = obstacle_env(**config.obstacle_env)
    try:
        check_skills([hallway, circle], probe, params=config.sos_params)
    finally:
        probe.close()
    # 2. the SOS tests
    kwargs = {"max_trials": config.max_trials, "params": config.sos_params,
              "options": dict(config.options), "max_steps": config.max_steps}
    ex = executor if executor is not None else InlineExecutor()
    futures = {ex.submit(_sos_test, (hallway, circle), dict(config.obstacle_env), s, kwargs): i
               for i, s in enumerate(sweep_seeds(int(s_tests), config.n_tests))}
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
    finally:
        env.close()
    # 4. each passing test's synthesized skill, through its file form, run greedily
    composite_runs = tuple(
        (i, _composite_run(r, config.obstacle_env, s_eval, config.options, config.max_steps))
        for i, r in enumerate(ordered) if r.success)
    tick("report", 1)
    return Experiment3Result(config, "learned" if skills is None else "given", hallway, circle,
                             ordered, pick, replay, composite_runs)


def write(result: Experiment3Result, out: Path) -> None:
    """Write experiment 3's files into ``out``: the skills (``hallway.rules``,
    ``circle.rules``), the reported test's new SRUs (``new_srus.rules``, when there are any)
    and its skill graph."""
    files = Artefacts(out)
    files.skills({"hallway": result.hallway, "circle": result.circle})
    if result.new_skill is not None:
        files.skill("new_srus", result.new_skill)
    files.graph(result.reported_result.graph)
