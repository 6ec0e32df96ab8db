"""Experiment 3 of the paper: passing the hallway with a round obstacle by skill synthesis.

The pipeline of the paper's section 5.3:

1. the learned skills: the hallway-passing skill (experiment 1's demonstrations and FALCON
   learning, :func:`robot.experiment1.demonstrate` and :func:`robot.experiment1.learn`) and the
   circle-traveling skill (the :class:`robot.demonstrators.OrbitFollower` around a circle,
   learned with :class:`rulebase.SkillLearner`), or two skills given by the caller;
2. independent tests of the SOS algorithm (:func:`planner.sos.synthesize`) on
   :class:`robot.envs.HallwayObstacleEnv`, whose observation holds both skills' stimuli (the
   hallway's four and the orbit's two), each test from its own seed, up to ``max_trials``
   trials, stopping at the first pass (S12);
3. the figures: trials until sequencing succeeds, singular states and where they were (the
   new SRUs' premises), the trials that created new SRUs (paper: between 10 and 26), the
   achievement rate, mean and variance of the trials over the tests (paper, robot: 35 and
   3.4); the new SRUs of the reported test as a ``.rules`` file and its skill graph (with the
   learned transitions) as GraphML and node-link JSON, plus a greedy replay of its policy.

Readings of the paper taken here (beyond :mod:`planner.sos`'s):

- *The hallway's width.*  The paper does not give the proportions of its obstacle hallway. In
  our 2 m hallway the gaps beside the 0.45 m obstacle are 0.55 m for the 0.455 x 0.381 m
  robot: measured (seed 0, with the earlier hallway skill below), no switch from the learned
  hallway skill to the orbit demonstrator itself (:class:`robot.demonstrators.OrbitFollower`,
  about 300 settings of distance, gains, speed, turn limit and switch point) got past it, the
  robot always touching the far wall while it swings onto the orbit; in a 3 m hallway (1.05 m
  gaps) the demonstrator passes from switch points 7.5 to 8.5 m, and the learned skills,
  switched by hand (circle from x = 6 or 7 m, back to the hallway skill at 10 m), pass.  So
  the obstacle task is ``HallwayObstacleEnv(width=3.0)`` (``Exp3Config.obstacle_env``).
- *The hallway-passing skill.*  The paper's comes from experiment 1.  Ours is learned from
  experiment 1's demonstrator (the rule graded as a person steers) in the hallway where it
  is used: the obstacle task's without the obstacle (3 m wide, with the right turn at its
  end; ``Exp3Config.hallway_world``).  Until 2026-12-15 it was learned from the rule as
  worded (bang-bang, turning away within 0.55 m) in a 2 m hallway, and the full config passed
  5, 2 and 11 of 20 tests (seeds 0, 1, 2); now 18, 1 and 17 (below).  Why is not settled.
  Started past the obstacle (x = 11 or 12 m, five lateral positions, headings -60 to 60
  degrees) in the 3 m hallway, the earlier skill passed from 7 of 50 poses, all heading along
  the hallway, the present ones from 11, 23 and 22 (seeds 0, 1, 2), which does not follow
  their SOS rates.  Alone from the start, the present skills go past the obstacle to the
  hallway's end and back (seed 0, a collision at x = 0.3 m), hit the left wall at 7.6 m
  (seed 1), or stop at the obstacle (seed 2, the time limit).  Tried and not kept: the
  bang-bang rule in the 3 m hallway (some of its demonstration episodes collide; 0 of 20
  tests pass) and experiment 1's straight hallway 3 m wide (no turn learned, the paper's
  story of new SRUs at the end: singular states in all 20 tests, no new SRU, no pass; seed
  0).  The graded rule also collides in a demonstration episode now and then
  (:func:`robot.demonstrators.record_demonstrations` drops it; one at seed 1).
- *The circle-traveling skill.*  The paper's circle skill comes from experiment 2.  Ours is
  learned around a circle of the obstacle's radius (0.45 m), the demonstrator keeping
  0.3 m from its edge; the episodes start 1 m from the edge at 0, -30, -60, -90 and 30
  degrees (-90: heading straight at the circle, as the robot meets the obstacle in the
  hallway; without it the learned skill does not turn away and hits the obstacle from
  every switch point), and the learner's overlap is 1.
- *States and applicability* (measured with the earlier hallway skill).  With the winner SRU
  as the state (falcon.md 15) one hallway SRU wins over the first 6 m of the approach, where
  the switch to the circle skill must happen, and on the centre line the circle skill's
  strongest SRU fires below 0.06 all the way to the obstacle (measured, seed 0), so
  ``applicable_firing`` at 0.2 makes it applicable only where it owns the winner SRU, about
  1.7 m before the obstacle's edge: too late to get round it.  Experiment 3 therefore takes
  falcon.md 15's alternative, a uniform grid (:data:`STATE_GRID`: the distance to the
  obstacle's edge in 0.5 m cells up to 4 m, the heading relative to its edge in 45-degree
  cells, each wall within 0.3 m, 0.6 m or farther: 576 cells) in which every skill is
  applicable (``applicable_firing=None``).
- *Exploration and S11.*  ``epsilon=0.01`` (the paper gives none; with the earlier hallway
  skill 0.1 switched skills so often on the way that few trials got past the obstacle), and
  ``give_up=False``: a singular state where no candidate got away (the cells just before a
  collision) is abandoned rather than ending the test.
- *What was measured* (with the earlier hallway skill, see above; seed 0's skills, 3 or 5
  tests of 100 trials each unless a count is given, one core; rate = tests that passed): the
  paper's readings in the 2 m hallway 0.00 (every test ends at S11); 3 m hallway, circle demos
  with -90 degrees, winner-SRU states: applicable_firing 0.2 -> 0.00 (3 tests; singular states
  and 3-4 new SRUs per test, none passes), 0.0 -> 0.00 (3), 0.0 with ``min_segment_steps`` 10
  or 20 -> 0.00 (3 each), 0.2 with 10 -> 0.00 (3); the grid, every skill applicable: epsilon
  0.1 -> 0.00 (3), epsilon 0.02 -> 0.20 (5; the passing test at trial 91; 0.15 over the 20
  tests of the full config), epsilon 0.01 -> 0.40 (5), 0.25 (20), epsilon 0 -> 0.00 (5);
  epsilon 0.02 with ``direct_fail`` -> the same 0.20, with ``charge_steps=15`` (and
  ``direct_fail``) -> 0.00 (3), with ``min_segment_steps=5`` -> 0.00 (3), without new SRUs
  (``create_srus=False``, epsilon 0.02) -> 0.20 (5); coarser grids (distance and edge heading
  only, or with the hallway heading in 4 or 5 cells) -> 0.00 (3 each); ``q_init`` 0 instead of
  0.01 -> 0.25 (20).  Over the first 10 tests of the full config the trials ended before 6 m
  in 14 %, at the obstacle (9-9.5 m) in 37 %, and past it (from 10.5 m) in 35 %, nearly all of
  them collisions.
- *Measured with the present hallway skill* (the full config, 20 tests of up to 100 trials):
  seeds 0, 1, 2 pass 18, 1 and 17 of 20 tests (49.4, 80 and 31.1 trials on average).
  Singular states appear in 19, 20 and 3 tests; at seed 1 eight tests recorded a new SRU
  (trials 38-62), at seeds 0 and 2 none (with the earlier skill the outer loop had learned
  to keep out of the singular states before they got their 20 inner trials; not measured
  again).  The greedy replay of the reported test
  (epsilon 0, from the learned Q) did not pass at seed 0 (the time limit, 1,500 steps) nor
  at seed 2 (a collision after 152 steps).
- *The start.*  Every trial starts at the hallway's default pose (x = 1 m, on the centre line,
  heading along it, ``start_angle_deg=0``): the earlier hallway skill then drove into the
  obstacle, as in the paper's first trials (the present ones: above).
- *A test* is one call of :func:`planner.sos.synthesize` from the learned skills with the seed
  ``planner.sweep_seeds(seed_tests, n_tests)[i]``; it builds its own environment, so results do
  not depend on the executor or the number of workers.  "Trials until sequencing succeeds"
  is the first successful trial of a test; mean and variance (``ddof=0``) are over the tests
  that succeeded, as for experiment 1.
- *The reported test* (files, replay): the first test in test order that succeeded, else
  test 0.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["PAPER", "STATE_GRID", "Exp3Config", "learn_skills", "obstacle_env", "run_experiment3",
           "stage_seeds"]

log = logging.getLogger(__name__)

#: The paper's figures for experiment 3 (section 5.3), for comparison in the report.
PAPER = {
    "simulation_sequencing_trials": 10,
    "new_sru_trials": [10, 26],
    "robot_trials_mean": 35.0,
    "robot_trials_var": 3.4,
    "candidates": 16,
}


#: The grid of the SOS states (see the module docstring): the distance to the obstacle's
#: edge in 0.5 m cells up to 4 m, the heading relative to its edge in 45-degree cells, and
#: each wall near (< 0.3 m), close (< 0.6 m) or farther.
STATE_GRID = (("obstacle_distance", 8, 0.0, 4.0), ("obstacle_heading", 8),
              ("right_wall", 3, 0.0, 0.9), ("left_wall", 3, 0.0, 0.9))


def _exp1_demonstrator() -> dict[str, Any]:
    from .experiment1 import Exp1Config

    return dict(Exp1Config().demonstrator)


def _default_sos_params() -> Any:
    from planner.sos import SOSParams

    return SOSParams(state_grid=STATE_GRID, applicable_firing=None, epsilon=0.01,
                     give_up=False)


@dataclass(frozen=True)
class Exp3Config:
    """Settings of experiment 3 (see the module docstring for the readings).

    The full run (the defaults) is 20 tests of up to 100 trials: 82 s on one core with the
    skills' learning (``fuzzy-skills reproduce --experiments experiment3 --workers 1``, seed
    0: achievement rate 0.90, trials 49.4 on average, variance 631, no new SRUs; seeds 1 and
    2: 0.05 and 0.85).  ``quick()`` is 3 tests of up to 60 trials: about 20 s on one core
    (seeds 0, 1, 2: 1, 0 and 3 of 3 tests pass).
    """

    #: Seconds of hallway demonstrations.
    hallway_demo_seconds: float = 240.0
    #: Keyword arguments of the hallway skill's :class:`rulebase.SkillLearner`.
    hallway_learner: dict[str, Any] = field(default_factory=dict)
    #: Parameters of :class:`robot.demonstrators.HallwayDemonstrator`: experiment 1's
    #: (:attr:`robot.experiment1.Exp1Config.demonstrator`, the rule graded as a person steers).
    hallway_demonstrator: dict[str, Any] = field(default_factory=_exp1_demonstrator)
    #: The hallway of the hallway skill's demonstrations (:class:`robot.envs.HallwayPassEnv`
    #: arguments): the obstacle task's, 3 m wide with the right turn at its end, without the
    #: obstacle (change it with :attr:`obstacle_env`: they are not tied).
    hallway_world: dict[str, Any] = field(
        default_factory=lambda: {"width": 3.0, "turn_length": 4.0, "turn_back_deg": None})
    #: Seconds of circle demonstrations.
    circle_demo_seconds: float = 120.0
    #: Keyword arguments of :class:`robot.envs.CircleTravelEnv` for the demonstrations.
    circle_env: dict[str, Any] = field(
        default_factory=lambda: {"radius": 0.45, "distance": 1.0})
    #: Parameters of :class:`robot.demonstrators.OrbitFollower`.
    circle_demonstrator: dict[str, Any] = field(default_factory=lambda: {"distance": 0.3})
    #: Start angles (degrees) of the circle demonstrations.
    circle_angles: tuple[float, ...] = (0.0, -30.0, -60.0, -90.0, 30.0)
    #: Keyword arguments of the circle skill's :class:`rulebase.SkillLearner`.
    circle_learner: dict[str, Any] = field(default_factory=lambda: {"overlap": 1.0})
    #: Keyword arguments of :class:`robot.envs.HallwayObstacleEnv`.
    obstacle_env: dict[str, Any] = field(default_factory=lambda: {"width": 3.0})
    #: ``reset`` options of every trial.
    options: dict[str, Any] = field(default_factory=lambda: {"start_angle_deg": 0.0})
    #: Independent SOS tests (the paper's robot: 20).
    n_tests: int = 20
    #: Trials per test at most.
    max_trials: int = 100
    #: Control steps per trial at most (150 s at 10 Hz, the environment's own limit).
    max_steps: int | None = 1500
    #: The SOS parameters (:class:`planner.sos.SOSParams`).
    sos_params: Any = field(default_factory=_default_sos_params)

    @classmethod
    def quick(cls) -> Exp3Config:
        """3 tests of up to 60 trials (about 20 s on one core).  The hallway skill is learned
        in full: cut to 30 epochs, 0, 0 and 1 of 3 tests passed (seeds 0, 1, 2)."""
        return cls(n_tests=3, max_trials=60)

    def __post_init__(self) -> None:
        for name in ("n_tests", "max_trials"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"Exp3Config {name}: expected an integer >= 1, but got {v!r}")
        for name in ("hallway_demo_seconds", "circle_demo_seconds"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v > 0):
                raise ValueError(f"Exp3Config {name}: expected seconds > 0, but got {v!r}")
        if not self.circle_angles:
            raise ValueError("Exp3Config circle_angles: expected at least one angle, "
                             "but got none")


def stage_seeds(seed: int) -> tuple[int, int, int]:
    """Seeds of the stages (the skills' demonstrations and learning, the greedy replay, the
    tests) from one seed."""
    a, b, c = (int(s.generate_state(1)[0]) for s in np.random.SeedSequence(seed).spawn(3))
    return a, b, c


def obstacle_env(**kwargs: Any) -> Any:
    """A fresh hallway-with-obstacle environment (module level: picklable for pools)."""
    from .envs import make_env

    return make_env("hallway-obstacle", **kwargs)


def learn_skills(config: Exp3Config, seed: int) -> tuple[Any, Any]:
    """Stage 1: the hallway and circle skills learned from their demonstrators."""
    from rulebase import SkillLearner

    from .demonstrators import make_demonstrator, record_demonstrations
    from .envs import make_env
    from .experiment1 import Exp1Config, demonstrate, learn

    s_hd, s_hl, s_cd, s_cl = (int(s.generate_state(1)[0])
                              for s in np.random.SeedSequence(seed).spawn(4))
    c1 = Exp1Config(demo_seconds=config.hallway_demo_seconds,
                    learner=dict(config.hallway_learner),
                    demonstrator=dict(config.hallway_demonstrator),
                    world=dict(config.hallway_world))
    X, Y, _ = demonstrate(c1, s_hd)
    hallway = learn(c1, X, Y, s_hl).skill_
    demo = make_demonstrator("circle", seed=s_cd % (2**31), **config.circle_demonstrator)
    Xc, Yc, _ = record_demonstrations("circle", seconds=config.circle_demo_seconds,
                                      seed=s_cd % (2**31), start_angles=config.circle_angles,
                                      env_kwargs=dict(config.circle_env), demonstrator=demo)
    env = make_env("circle", **config.circle_env)
    learner = SkillLearner(random_state=s_cl, name="circle", **config.circle_learner)
    circle = learner.fit(Xc, Yc, stimuli=env.stimuli, responses=env.responses).skill_
    env.close()
    return hallway, circle


def _sos_test(skills: tuple[Any, ...], env_kwargs: dict[str, Any], seed: int,
              kwargs: dict[str, Any]) -> Any:
    """One SOS test in a fresh environment (module level: runs in any executor)."""
    from planner.sos import synthesize

    env = obstacle_env(**env_kwargs)
    try:
        return synthesize(list(skills), env, seed=seed, **kwargs)
    finally:
        env.close()


def _test_row(r: Any, i: int) -> dict[str, Any]:
    f = r.figures()
    return {
        "test": i,
        "success": f["success"],
        "trials": f["trials"],
        "first_success": f["first_success"],
        "singular": bool(r.singular_states),
        "singular_states": f["singular_states"],
        "singular_trials": f["singular_trials"],
        "new_srus": f["new_srus"],
        "new_sru_trials": f["new_sru_trials"],
        "new_sru_actions": f["new_sru_actions"],
        "terminated": f["terminated"],
        "abandoned_states": f["abandoned_states"],
        "trials_using": {name: sum(name in s for s in r.sequences) for name in r.options},
        "seed": f["seed"],
    }


def _stats(values: list[float]) -> tuple[float | None, float | None]:
    if not values:
        return None, None
    a = np.asarray(values, dtype=np.float64)
    return float(a.mean()), float(a.var(ddof=0))


def run_experiment3(
    config: Exp3Config,
    out: Path,
    *,
    seed: int = 0,
    executor: Any = None,
    progress: Callable[[str, int], Any] | None = None,
    skills: tuple[Any, Any] | None = None,
) -> dict[str, Any]:
    """Run experiment 3 and write its files into ``out``.

    Parameters
    ----------
    config : Exp3Config
    out : Path
        Folder for the rule files and the skill graph (created).
    seed : int
        Everything random derives from it: demonstrations, learning, the tests.
    executor : concurrent.futures.Executor, optional
        Where the SOS tests run (default: in this process).  The results do not depend on it.
    progress : callable, optional
        ``progress(stage, n)`` after each piece of work.
    skills : (Skill, Skill), optional
        The hallway-passing and circle-traveling skills; default: learned here (stage 1).

    Returns
    -------
    dict
        The experiment's figures, JSON-ready (the ``experiment3`` part of ``summary.json``),
        plus ``_skills`` and ``_result`` (objects for the report; not serialised).

    Raises
    ------
    ValueError
        If ``seed`` is not an integer >= 0, or the skills do not fit the environment.
    """
    import concurrent.futures as cf

    from planner import InlineExecutor, sweep_seeds
    from planner.sos import check_skills, run_policy
    from rulebase import Skill, save_skill

    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: expected an integer >= 0, but got {seed!r}")
    if not isinstance(config, Exp3Config):
        raise TypeError(f"config: expected an Exp3Config, but got {config!r}")
    tick = progress or (lambda stage, n: None)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    s_skills, s_eval, s_tests = stage_seeds(int(seed))
    result: dict[str, Any] = {}

    # 1. the learned skills ----------------------------------------------------------------
    if skills is None:
        hallway, circle = learn_skills(config, s_skills)
        result["skills_source"] = "learned"
    else:
        try:
            hallway, circle = skills
        except (TypeError, ValueError):
            raise ValueError(f"skills: expected (hallway skill, circle skill), "
                             f"but got {skills!r}") from None
        for sk in (hallway, circle):
            if not isinstance(sk, Skill):
                raise TypeError(f"skills: expected rulebase.Skill objects, but got {sk!r}")
        result["skills_source"] = "given"
    save_skill(hallway, out / "hallway.rules")
    save_skill(circle, out / "circle.rules")
    result["skills"] = {
        sk.name: {"srus": sk.n_srus, "stimuli": list(sk.stimulus_names)}
        for sk in (hallway, circle)
    }
    tick("skills", 1)
    # check the skills against the environment here, with a clear error, before any test
    probe = obstacle_env(**config.obstacle_env)
    try:
        check_skills([hallway, circle], probe, params=config.sos_params)
    finally:
        probe.close()

    # 2. the SOS tests -------------------------------------------------------------------
    seeds = sweep_seeds(int(s_tests), config.n_tests)
    kwargs = {"max_trials": config.max_trials, "params": config.sos_params,
              "options": dict(config.options), "max_steps": config.max_steps}
    ex = executor if executor is not None else InlineExecutor()
    futures = {ex.submit(_sos_test, (hallway, circle), dict(config.obstacle_env), s, kwargs): i
               for i, s in enumerate(seeds)}
    results: dict[int, Any] = {}
    for fut in cf.as_completed(futures):
        results[futures[fut]] = fut.result()
        tick("tests", 1)
    ordered = [results[i] for i in range(config.n_tests)]

    # 3. figures -----------------------------------------------------------------------------
    rows = [_test_row(r, i) for i, r in enumerate(ordered)]
    used = [float(r.first_success) for r in ordered if r.success]
    mean, var = _stats(used)
    first_new = [float(r.new_sru_trials[0]) for r in ordered if r.new_sru_trials]
    result["tests"] = rows
    result["summary"] = {
        "tests": config.n_tests,
        "max_trials": config.max_trials,
        "achievement_rate": len(used) / config.n_tests,
        "trials_mean": mean,
        "trials_var": var,
        "trials_used": [r.first_success for r in ordered],
        "singular_rate": sum(bool(r.singular_states) for r in ordered) / config.n_tests,
        "new_sru_rate": sum(bool(r.new_states) for r in ordered) / config.n_tests,
        "first_new_sru_trial_mean": _stats(first_new)[0],
        "new_sru_trials": sorted(t for r in ordered for t in r.new_sru_trials),
        "terminated": sum(r.terminated for r in ordered),
        "candidates": int(ordered[0].candidates.shape[0]),
    }
    result["paper"] = dict(PAPER)
    result["params"] = {
        k: (list(v) if isinstance(v, tuple) else v)
        for k, v in ((f, getattr(config.sos_params, f))
                     for f in config.sos_params.__dataclass_fields__)
    }
    result["options"] = dict(config.options)

    # the reported test: its new SRUs, graph and a greedy replay ------------------------------
    pick = next((i for i, r in enumerate(ordered) if r.success), 0)
    rep = ordered[pick]
    env = obstacle_env(**config.obstacle_env)
    try:
        replay = run_policy(rep, env, seed=s_eval, options=dict(config.options),
                            max_steps=config.max_steps)
    finally:
        env.close()
    new = rep.new_skill
    where = []
    if new is not None:
        save_skill(new, out / "new_srus.rules")
        for sru, s, t in zip(new.srus, rep.new_states, rep.new_sru_trials, strict=True):
            where.append({
                "sru": sru.name,
                "state": rep.states[s],
                "trial": t,
                "stimuli": {v.name: float(g.mean) for v, g in zip(new.stimuli, sru.premise,
                                                                  strict=True)},
                "response": {v.name: float(g.mean) for v, g in zip(new.responses,
                                                                   sru.consequent,
                                                                   strict=True)},
            })
    rep.graph.to_graphml(out / "skill_graph.graphml")
    rep.graph.to_node_link(out / "skill_graph.json")
    result["reported_test"] = {
        "test": pick,
        "first_success": rep.first_success,
        "outcomes": list(rep.outcomes),
        "steps": list(rep.steps),
        "last_sequence": list(rep.sequences[-1]) if rep.sequences else [],
        "policy": rep.policy(),
        "new_srus": where,
        "replay": {"outcome": replay.outcome, "steps": replay.steps,
                   "sequence": list(replay.sequence)},
        "files": {"new_srus": "new_srus.rules" if new is not None else None,
                  "graphml": "skill_graph.graphml", "node_link": "skill_graph.json",
                  "skills": ["hallway.rules", "circle.rules"]},
    }
    tick("report", 1)
    result["_skills"] = {"hallway": hallway, "circle": circle, "new": new}
    result["_result"] = rep
    return result
