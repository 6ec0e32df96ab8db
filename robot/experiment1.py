"""Experiment 1 of the paper: the hallway-passing skill, decomposed into SRUs.

The pipeline of the paper's §5.1, end to end:

1. record demonstrations of the hallway rule ("when the robot approaches a wall, it will
   turn toward the other side", :class:`robot.demonstrators.HallwayDemonstrator`) at 10 Hz;
2. learn the initial SRUs with FALCON (:class:`rulebase.SkillLearner`, 5 terms per stimulus,
   10 per response);
3. build the resolution binary tree (:func:`rulebase.resolution_tree`) and take every level;
4. run every level once from 30 and 60 degrees: does it pass on the first trial, and how much
   does it zig-zag (:func:`robot.simulate.zigzag`, heading reversals per metre,
   :func:`robot.simulate.lateral_sweep`, how far it swings from side to side, and
   :func:`robot.simulate.command_variation`, how much its turn command zig-zags), and how hard
   it turns away from the walls (:func:`turn_profile`);
5. refine the levels of 8, 4 and 2 SRUs by the adaptive heuristic critic over independent
   tests of up to ``max_trials`` trials from 30 and 60 degrees (:func:`planner.run_tests`);
6. test the refined 8-SRU skill from -30, -45, -60 and 45 degrees (further refinement tests
   that start from it, and a greedy first trial);
7. count SRU activations across the hallway by lateral position, summed over headings from
   -90 to 90 degrees in 10 degree steps, for 128, 32 and 8 SRUs (the paper's Fig. 15);
8. the final 8 SRUs as rules with their readings (Table I).

The hallway, the demonstrator, the tree's distance and the AHC (measured; the figures are
8 SRUs' achievement rates from 30 / 60 degrees over 20 tests of up to 100 trials, seed 1,
``benchmarks/refinement_hallway.py --levels 8 --tests 20 --config ... --params ...`` on the
levels of seed 0; the first three items were measured before the last three, without the
turn-back failure, with the speed explored, ``exploration=0.1`` and, in the second and third,
``actor_trace=0.9`` and no cap):

- *A straight hallway* (:data:`HALLWAY_WORLD`).  The paper's experiment 3 says that the
  hallway-passing skill never met the end of the hallway: "the robot bumped against the
  wall at the end of the hallway ... (this situation has not been ever learned in
  experiments 1 and 2)".  With a right turn at the end (``world={"turn_length": 4.0}``),
  the merged SRUs of the small levels carry the end's "way ahead closes, turn right" into
  the corridor: refinement tests failed over and over with the robot turned about 90-150
  degrees right into the right wall, and the full run's 8 SRUs reached 0.69 / 0.55 (100 tests).
- *The rule graded, as a person steers* (``graded=True``): the turn away grows from 0 at
  0.9 m from the nearer wall to 1 rad/s at 0.45 m, and nothing turns the robot back toward
  the hallway's direction, so it sweeps from wall to wall as the paper's demonstrator does
  (0.28 heading reversals per metre from 30 degrees) and the large levels copy the sweep.
  The rule as worded (bang-bang at 0.55 m): 0.90 / 0.90; graded: 1.00 / 0.85.  A heading
  term ``align`` (rad/s per rad of heading) made the refinement easy (0.3: 1.00 / 0.65, 0.5:
  1.00 / 0.95, 0.75: 1.00 / 1.00, 1.0: every level down to 4 SRUs passes on its first
  trial), but with 0.75 the demonstrator hardly zig-zags (0.06 reversals per metre) and the
  levels of 32 to 8 SRUs zig-zag more than it (0.17-0.28), the opposite of the paper's
  observation.
- *The tree's distance normalised over the demonstrations' range* (``rbt_ranges="data"``),
  as the paper's Table I is "normalized by real data": over the laser's 0-8 m range the
  2 m hallway's wall distances fill a quarter of the unit and the clusters follow the long
  centre range (``"variables"``, graded with ``align`` 0: 1.00 / 0.90 in 29.7 trials from
  30 degrees; ``"data"``: 1.00 / 0.85 in 1.75).
- *A robot that has turned back has failed* (``turn_back_deg=90`` in :data:`HALLWAY_WORLD`).
  From 60 degrees the AHC of the earlier default (the speed explored, each update capped at
  0.02, no actor trace) reached 0.90; in a failing test it had turned the robot round, and
  it spun on the spot until the 90 s timeout in 67 of its 100 trials, a behaviour that never
  fails and whose one -1 at the timeout the critic cannot trace back to the turn.
- *Only the turn rate is explored and tuned* (``response_exploration=(1, 0)``): with the
  turn-back failure alone, still 0.90; the failing tests had slowed some SRUs to 0.04-0.09
  m/s (from 0.5), for a critic that only counts failures a slower robot fails later, and it
  crawled into the wall.  Holding the speed: 1.00 in 40.4 trials (variance 724), without the
  turn-back failure 0.90.
- *The exploration of the turn rate at 0.3* (normalised; the paper's 0.1), *correlated
  from step to step* (``noise_correlation=0.5``): 100 tests of up to 100 trials from 60 / 30
  degrees, seeds 1 and 5 (the levels of seed 0): white noise of 0.3 gave 0.99 in 21.1 /
  4.2 trials (variance 137 at 60 degrees) and 1.00 in 22.8 / 4.5 (138); 0.4: 1.00 in 21.6 /
  6.8 (133) and 1.00 in 21.1 / 6.7 (94); with the correlation 0.5: 1.00 in 16.9 / 8.5
  (52) and 1.00 in 17.3 / 8.55 (49); 0.8: 1.00 in 26.0 / 20.4 and 26.4 / 19.9 (at 30
  degrees the first trials fail more often under a perturbation that lasts).  Each
  parameter's step stays capped at 0.02 (``max_step``, normalised units): 0.03 (white
  noise of 0.3): 0.99 in 22.5 / 4.6 (seed 1).  On the earlier levels (graded with
  ``align`` 0.75) the full run without the cap had failed one test of 100 from 60 degrees
  after over-correcting (the robot turned into the right wall for 96 trials); capped at
  0.02, 100 tests (seed 3) of up to 50 trials 1.00, 0.03: 0.99, 0.04: 0.98.  The paper's
  values alone (``RefineParams.paper()``, ``--params '{}'``): 0.60 / 0.00 (on the earlier
  levels 0.35 from 60 degrees).

Readings of the paper taken here:

- *"Fewer SRUs zig-zag less"* ("less zig-zag actions ... a more straight-line hallway passing
  skill", for the levels below the tree's bottom): reproduced in the actions, not in the
  path, and the cause is measured.  Each merge of the tree (eq. 1, unweighted) averages an
  SRU that turns with one that goes straight, so the small levels turn away from the nearer
  wall (at heading 0, ``turn_profile``'s ``turn_away``) more weakly than the large ones,
  though not at every step down: seed 0, demonstrator 0.67 rad/s, 256 SRUs 0.32, 128 0.24,
  64 0.20, 32 0.15, 16 and 8 0.08, 4 0.04; seed 1, 0.39, 0.27, 0.20, 0.17, 0.09, 0.05;
  seed 2, 0.39, 0.29, 0.20, 0.27, 0.23, 0.09.  The rule has no term that turns the robot
  back to the hallway's direction, so its path is an undamped swing.  From 30 degrees (seed
  0) the levels of 256 to 32 SRUs reverse 0.28-0.34 times per metre and sweep 0.10-0.14 m
  (the turn away halves from 256 to 32 and the swing does not change); 16 and 8, turning
  away at a quarter of the bottom level's rate, reverse 0.17 per metre and sweep 0.29 and
  0.38 m; 4 hit the wall.  At seeds 1 and 2 every level that passes reverses 0.33-0.34 per
  metre, and the levels that turn away at 0.05-0.09 rad/s hit the wall (seed 1's 16 and 8,
  seed 2's 8), where seed 0's 16 and 8 (0.08) got through.
  A pass of about 18 m reverses a whole number of times (5 or 6 for the demonstrator), so
  the figure moves in steps of about 0.06: 0.28 against 0.34 is one reversal in one run.
  The commands do zig-zag less: the turn command's variation falls from 0.24 rad/s per metre
  at 256 SRUs to 0.06 at 8 (seed 0; the demonstrator's own, with its turn noise, 0.74),
  from 0.19 at 256 to 0.12 at 32 (seed 1) and 0.23 to 0.14 at 16 (seed 2), not at every
  step (seed 0's 32: 0.19 after 64's 0.18; seed 1's 128: 0.21; seed 2's 32: 0.20).  A
  demonstrator with a heading term damps the swing, and the merges lose that: ``align``
  0.3, the levels of 256 to 64 SRUs reverse 0.06 per metre as it does, 32 0.17, 16 0.34,
  8 0.22 (sweep 0.06 to 0.20 m), 4 fail; ``align`` 0.5, 128 and 64 0.06, 32 0.34, 16
  0.45, 8 0.40, 4 0.51 (sweep 0.20 m), 2 fail (``benchmarks/refinement_hallway.py
  --first-trials --tests 0 --angles 30 --config '{"demonstrator": {"follow_through": false,
  "graded": true, "near": 0.9, "close": 0.45, "front": 1.3, "align": 0.5}}'``; without
  ``align``, the defaults).  So with a memoryless simulated rule the small levels pass
  slower and wider, or wobble more, but not straighter; the paper's demonstrations (a
  Pioneer in Purdue's EE building) are not available to try.

- *Which 8-SRU skill is "final"* (Table I, the other angles): of the tuned skills of the
  successful refinement tests from 30 and 60 degrees, the one that passes greedily from the
  most start angles of the experiment (30, 60, -30, -45, -60, 45), then sweeps least from
  side to side (``summary.json`` ``experiment1.final`` says which test, its greedy outcomes,
  sweep and zig-zag, and how many tests were checked).  The paper's Fig. 14 shows one skill
  passing from each angle, and its aim is a skill that passes "without moving in a zig-zag
  fashion".
- *Fig. 15's "activated"*: an SRU is activated at a pose when its firing strength is at least
  :data:`ACTIVATION_THRESHOLD`; poses lie on a grid over the straight part of the hallway.
- *The other angles* (Fig. 14 only shows trajectories): we report both the greedy first
  trial of the refined skill and refinement tests that start from it.
"""

from __future__ import annotations

import functools
import logging
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from rulebase.types import FloatArray

__all__ = [
    "ACTIVATION_THRESHOLD",
    "HALLWAY_WORLD",
    "Exp1Config",
    "activation_profile",
    "first_trials",
    "hallway_env",
    "run_experiment1",
    "turn_profile",
]

log = logging.getLogger(__name__)

ACTIVATION_THRESHOLD = 0.5

#: Experiment 1's hallway (:class:`robot.envs.HallwayPassEnv` arguments): straight, open at
#: its far end, passed 1.5 m before it.  The paper's hallway-passing skill has never met the
#: right turn at the end of the hallway: in experiment 3 "the robot bumped against the wall
#: at the end of the hallway ... (this situation has not been ever learned in experiments 1
#: and 2)", and the SOS algorithm creates new SRUs for it.  A robot that has turned more
#: than 90 degrees from the hallway's direction has turned back, and failed.
HALLWAY_WORLD: dict[str, Any] = {"turn_length": 0.0, "turn_back_deg": 90.0}


@dataclass(frozen=True)
class Exp1Config:
    """Settings of experiment 1 (the paper's are the defaults of the full run)."""

    demo_seconds: float = 480.0
    angles: tuple[float, ...] = (30.0, 60.0)
    other_angles: tuple[float, ...] = (-30.0, -45.0, -60.0, 45.0)
    refine_levels: tuple[int, ...] = (8, 4, 2)
    #: Levels of Fig. 15; one above the tree's bottom level counts as the bottom level.
    activation_levels: tuple[int, ...] = (128, 32, 8)
    n_tests: int = 100
    max_trials: int = 100
    other_tests: int = 100
    learner: dict[str, Any] = field(default_factory=dict)
    #: Cap on the control steps of a refinement trial (a timeout): 90 s at 10 Hz, about
    #: twice what a pass at the demonstrator's speeds takes (~45 s), so a robot that has
    #: learned to stop or to spin on the spot does not run to the env's 120 s.
    max_steps: int | None = 900
    #: The AHC's parameters (None: :meth:`planner.RefineParams.paper`).  Default: the
    #: paper's rates, gamma and exploration, with the options of :mod:`planner.ahc` that the
    #: measurements there support (clipped reference, stimulus terms in the critic,
    #: natural-gradient premise steps, the critic's lambda 0.8 -- the value the paper's OCR
    #: also shows -- and beta 0.5, each update capped at 0.02 (normalised), no actor trace
    #: as in the paper; only the turn rate explored and tuned, at 0.3 with noise correlated
    #: at 0.5; the module docstring says why).
    refine_params: Any = field(default_factory=lambda: _default_refine_params())
    #: Parameters of the demonstrator (:class:`robot.demonstrators.HallwayDemonstrator`):
    #: the paper's rule, memoryless and graded as a person steers (the nearer the wall, the
    #: harder the turn away; nothing turns it back toward the hallway's direction, so it
    #: sweeps from wall to wall); the module docstring says why.
    demonstrator: dict[str, Any] = field(
        default_factory=lambda: {"follow_through": False, "graded": True, "near": 0.9,
                                 "close": 0.45, "front": 1.3})
    #: The hallway: :data:`HALLWAY_WORLD` with these overrides (``{"turn_length": 4.0,
    #: "turn_back_deg": None}``: the hallway with the right turn at the end; experiment 3's
    #: hallway skill adds ``"width": 3.0``).
    world: dict[str, Any] = field(default_factory=dict)
    #: T2's distance of the resolution tree normalised over ``"data"``, the range of the
    #: demonstrations (the paper's Table I is "normalized by real data"), or ``"variables"``,
    #: the stimuli's ranges (the laser's 0-8 m).
    rbt_ranges: str = "data"

    @classmethod
    def quick(cls) -> Exp1Config:
        """Fewer tests and trials: the whole experiment in about a minute on 2 cores."""
        return cls(n_tests=6, max_trials=40, other_tests=2)

    def __post_init__(self) -> None:
        if self.rbt_ranges not in ("data", "variables"):
            raise ValueError(f"Exp1Config rbt_ranges: expected 'data' or 'variables', "
                             f"but got {self.rbt_ranges!r}")

    @property
    def hallway(self) -> dict[str, Any]:
        """The hallway environment's arguments (:class:`robot.envs.HallwayPassEnv`)."""
        return {**HALLWAY_WORLD, **self.world}

    def make_demonstrator(self, seed: int | None, **overrides: Any) -> Any:
        """The experiment's demonstrator (:attr:`demonstrator`, updated by ``overrides``;
        ``noise=0.0`` gives the rule without its turn noise)."""
        from .demonstrators import make_demonstrator

        return make_demonstrator("hallway", seed=seed, **{**self.demonstrator, **overrides})

    def env_factory(self) -> Callable[[], Any]:
        """A picklable factory of fresh hallway environments (for the refinement tests)."""
        return functools.partial(hallway_env, **self.world)


def _default_refine_params() -> Any:
    from planner import RefineParams

    return RefineParams(clipped_reference=True, critic_terms=7, premise_step="natural",
                        lam=0.8, beta=0.5, max_step=0.02, exploration=0.3,
                        noise_correlation=0.5, response_exploration=(1.0, 0.0))


def stage_seeds(seed: int) -> tuple[int, int, int, int, int]:
    """Seeds of the stages (demonstrations, learning, tree, evaluation, tests) from one seed."""
    a, b, c, d, e = (int(s.generate_state(1)[0]) for s in np.random.SeedSequence(seed).spawn(5))
    return a, b, c, d, e


def demonstrate(config: Exp1Config, seed: int) -> tuple[Any, Any, tuple[str, ...]]:
    """Stage 1: ``config.demo_seconds`` of the demonstrator at 10 Hz, ``(X, Y, names)``."""
    from .demonstrators import record_demonstrations

    demo = config.make_demonstrator(seed)
    return record_demonstrations("hallway", seconds=config.demo_seconds, seed=seed,
                                 demonstrator=demo, env_kwargs=config.hallway)


def learn(config: Exp1Config, X: Any, Y: Any, seed: int) -> Any:
    """Stage 2: the fitted :class:`rulebase.SkillLearner` on the hallway's variables."""
    from rulebase import SkillLearner

    env = hallway_env(**config.world)
    learner = SkillLearner(random_state=seed, name="hallway", **config.learner)
    return learner.fit(X, Y, stimuli=env.stimuli, responses=env.responses)


def tree(config: Exp1Config, skill: Any, X: Any, seed: int) -> Any:
    """Stage 3: the resolution tree of ``skill``, distances normalised as ``config`` says."""
    from rulebase import resolution_tree

    ranges = np.c_[X.min(axis=0), X.max(axis=0)] if config.rbt_ranges == "data" else None
    return resolution_tree(skill, seed=seed, ranges=ranges)


def hallway_env(**world: Any) -> Any:
    """A fresh environment of experiment 1's hallway, :data:`HALLWAY_WORLD` updated by
    ``world`` (module level, so process pools and Dask can pickle it)."""
    from .envs import make_env

    return make_env("hallway", **{**HALLWAY_WORLD, **world})


def _across_hallway(
    env: Any, n_positions: int, x: float, headings_deg: tuple[float, ...], seed: int
) -> tuple[FloatArray, list[FloatArray]]:
    """Lateral positions across ``env``'s hallway (kept 0.25 m, the robot's half width, from
    the walls) and, at each, the observations the laser gives at every heading."""
    from rulebase._validation import as_finite_float

    from .laser import hallway_stimuli

    if isinstance(n_positions, bool) or not isinstance(n_positions, (int, np.integer)) \
            or n_positions < 2:
        raise ValueError(f"n_positions: expected an integer >= 2, but got {n_positions!r}")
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


def activation_profile(
    skill: Any,
    *,
    n_positions: int = 21,
    x: float = 6.0,
    headings_deg: tuple[float, ...] = tuple(range(-90, 91, 10)),
    threshold: float = ACTIVATION_THRESHOLD,
    seed: int = 0,
    world: dict[str, Any] | None = None,
) -> dict[str, Any]:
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

    Returns
    -------
    dict
        ``position`` (normalised, -1 right to 1 left) and ``activated`` (count per position).
    """
    env = hallway_env(**(world or {}))
    try:
        position, obs = _across_hallway(env, n_positions, x, headings_deg, seed)
        counts = [int((skill.firing(X) >= threshold).sum()) for X in obs]
    finally:
        env.close()
    # the paper's axis: -1 at the right wall, +1 at the left wall; right is -y here
    return {"position": [float(v) for v in position], "activated": counts}


def turn_profile(
    controller: Any,
    *,
    n_positions: int = 11,
    x: float = 6.0,
    heading_deg: float = 0.0,
    seed: int = 0,
    world: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The turn rate a controller commands across the hallway at one heading.

    Read beside the zig-zag figures: the rule "turn toward the other side" says how hard to
    turn away from a wall, and each merge of the resolution tree averages a turning SRU with
    a straight one (the module docstring measures what that does to the path).
    ``turn_away`` sums the profile up: the mean turn rate away from the nearer wall (rad/s;
    negative turns toward it).

    Parameters
    ----------
    controller : Skill or callable
        A hallway skill or a policy ``obs -> action`` (a demonstrator, made without noise
        for a clean profile; one with ``reset`` is reset at every position).
    heading_deg : float
        The robot's heading relative to the hallway (degrees, left positive).
    n_positions, x, seed, world : int, float, int, dict
        As for :func:`activation_profile` (``n_positions`` at least 2).

    Returns
    -------
    dict
        ``position`` (normalised, -1 right wall to 1 left wall), ``turn_rate`` (rad/s, left
        positive, per position) and ``turn_away`` (rad/s, over the positions off the centre).
    """
    from .simulate import as_policy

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
    return {"position": [float(v) for v in position], "turn_rate": turn,
            "turn_away": float(np.mean(away)) if away else 0.0}


def first_trials(
    config: Exp1Config,
    levels: dict[int, Any],
    env: Any,
    *,
    seed: int = 0,
    progress: Callable[[], Any] | None = None,
) -> tuple[dict[str, Any], list[dict[str, Any]], dict[tuple[int, float], Any]]:
    """Stage 4: every level once from each of ``config.angles``, greedily, and the turn each
    level (and the demonstrator, without its noise) commands across the hallway.

    Parameters
    ----------
    config : Exp1Config
    levels : dict of int to Skill
        The resolution tree's levels by number of SRUs.
    env : gymnasium.Env
        Experiment 1's hallway.
    seed : int
        The experiment's seed (the stages' seeds derive from it, as in
        :func:`run_experiment1`).
    progress : callable, optional
        Called after each level.

    Returns
    -------
    profiles : dict
        :func:`turn_profile` of ``"demonstrator"`` and of every level (keys ``str(n)``).
    rows : list of dict
        Per level and angle: ``srus``, ``real_srus``, ``start_angle_deg``,
        ``first_trial_success``, ``zigzag``, ``sweep_m``, ``command_variation``,
        ``turn_away_rad_s``, ``reason``, ``progress_m``.
    runs : dict
        The :class:`robot.simulate.EpisodeResult` of each ``(n, angle)``.
    """
    from .simulate import run_episode

    s_demo, _, _, s_eval, _ = stage_seeds(seed)
    profiles = {"demonstrator": turn_profile(config.make_demonstrator(s_demo, noise=0.0),
                                             seed=s_eval, world=config.world)}
    profiles.update({str(n): turn_profile(levels[n], seed=s_eval, world=config.world)
                     for n in sorted(levels, reverse=True)})
    rows = []
    runs: dict[tuple[int, float], Any] = {}
    for n in sorted(levels, reverse=True):
        for angle in config.angles:
            r = run_episode(levels[n], env, seed=s_eval, options={"start_angle_deg": angle})
            runs[(n, angle)] = r
            rows.append({
                "srus": n,
                "real_srus": levels[n].n_srus,
                "start_angle_deg": angle,
                "first_trial_success": bool(r.success),
                "zigzag": float(r.zigzag),
                "sweep_m": float(r.sweep),
                "command_variation": float(r.command_variation),
                "turn_away_rad_s": profiles[str(n)]["turn_away"],
                "reason": r.reason,
                "progress_m": float(r.progress),
            })
        if progress is not None:
            progress()
    return profiles, rows, runs


def _figures_of(stats: Any) -> dict[str, Any]:
    f = stats.figures()
    return {
        k: f[k]
        for k in (
            "tests",
            "max_trials",
            "achievement_rate",
            "trials_mean",
            "trials_var",
            "trials_used",
        )
    }


def run_experiment1(
    config: Exp1Config,
    out: Path,
    *,
    seed: int = 0,
    executor: Any = None,
    progress: Callable[[str, int], Any] | None = None,
) -> dict[str, Any]:
    """Run experiment 1 and write its files into ``out``.

    Parameters
    ----------
    config : Exp1Config
    out : Path
        Folder for rule files, figures, logs and the skill graph (created).
    seed : int
        Everything random derives from it: demonstrations, learning, the tree, the tests.
    executor : concurrent.futures.Executor, optional
        Where the refinement tests run (default: in this process).
    progress : callable, optional
        ``progress(stage, n)`` after each piece of work.

    Returns
    -------
    dict
        The experiment's figures, JSON-ready (the ``experiment1`` part of ``summary.json``),
        plus ``_skills`` and ``_trajectories`` (objects for the report; not serialised).
    """
    from planner import InlineExecutor, run_tests
    from rulebase import SkillGraph, save_skill
    from rulebase.resolution import resolution_provenance, tree_levels

    from .mcap_log import McapLogger
    from .plotting import plot_trajectories
    from .simulate import run_episode

    tick = progress or (lambda stage, n: None)
    out.mkdir(parents=True, exist_ok=True)
    s_demo, s_learn, s_tree, s_eval, s_tests = stage_seeds(seed)
    ex = executor if executor is not None else InlineExecutor()
    env = hallway_env(**config.world)
    make = config.env_factory()
    result: dict[str, Any] = {}

    # 1. demonstrations --------------------------------------------------------------
    X, Y, names = demonstrate(config, s_demo)
    np.savetxt(
        out / "demos.csv",
        np.hstack([X, Y]),
        delimiter=",",
        header=",".join(names),
        comments="",
        fmt="%.10g",
    )
    demo_runs = {}
    for angle in config.angles:
        demo = config.make_demonstrator(s_demo)
        demo_runs[angle] = run_episode(demo, env, seed=s_eval, options={"start_angle_deg": angle})
    result["demonstrations"] = {
        "samples": int(X.shape[0]),
        "seconds": float(X.shape[0] * 0.1),
        "zigzag": {f"{a:g}": float(r.zigzag) for a, r in demo_runs.items()},
        "sweep_m": {f"{a:g}": float(r.sweep) for a, r in demo_runs.items()},
        "command_variation": {f"{a:g}": float(r.command_variation) for a, r in demo_runs.items()},
        "passed": {f"{a:g}": bool(r.success) for a, r in demo_runs.items()},
    }
    tick("demonstrations", 1)

    # 2. FALCON ----------------------------------------------------------------------
    learner = learn(config, X, Y, s_learn)
    initial = learner.skill_
    rmse = getattr(learner, "rmse_", None)
    result["learning"] = {
        "initial_srus": initial.n_srus,
        "candidate_rules": int(learner.n_candidate_rules_),
        "epochs": int(learner.n_iter_),
        "rmse": [float(v) for v in np.atleast_1d(rmse)] if rmse is not None else None,
        "rmse_fraction_of_range": [
            float(v) / r.span for v, r in zip(np.atleast_1d(rmse), initial.responses, strict=True)
        ]
        if rmse is not None
        else None,
    }
    save_skill(initial, out / "initial.rules")
    tick("learning", 1)

    # 3. resolution tree ---------------------------------------------------------------
    rbt = tree(config, initial, X, s_tree)
    levels = tree_levels(rbt)
    graph = resolution_provenance(SkillGraph.from_skills(initial), rbt)
    result["resolution"] = {
        "leaves": max(levels),
        "dummies": max(levels) - initial.n_srus,
        "levels": sorted(levels, reverse=True),
    }
    for n, sk in levels.items():
        save_skill(sk, out / f"level_{n:03d}.rules")
    tick("resolution", 1)

    # 4. every level once from each angle ------------------------------------------------
    profiles, level_rows, level_runs = first_trials(
        config, levels, env, seed=seed, progress=lambda: tick("levels", 1))
    result["turn_profiles"] = profiles
    result["demonstrations"]["turn_away_rad_s"] = profiles["demonstrator"]["turn_away"]
    result["levels"] = level_rows

    # 5. AHC refinement of the small levels ------------------------------------------------
    refinement = []
    refined: dict[tuple[int, float], Any] = {}
    for n in config.refine_levels:
        if n not in levels:
            continue
        for angle in config.angles:
            stats = run_tests(
                levels[n],
                make,
                n_tests=config.n_tests,
                seed=s_tests + 1000 * n + int(angle) % 360,
                max_trials=config.max_trials,
                options={"start_angle_deg": angle},
                params=config.refine_params,
                max_steps=config.max_steps,
                executor=ex,
            )
            refined[(n, angle)] = stats
            row = {"srus": n, "start_angle_deg": angle, **_figures_of(stats)}
            refinement.append(row)
            tick("refinement", 1)
    result["refinement"] = refinement

    # 6. the refined 8-SRU skill from other angles -------------------------------------------
    final = None
    runs8 = {a: refined[(8, a)] for a in config.angles if (8, a) in refined}
    choice = _final_skill(runs8, env, config, s_eval) if runs8 else None
    if choice is not None:
        final = replace(choice["skill"], name="hallway_8")
        result["final"] = {k: v for k, v in choice.items() if k != "skill"}
    other_rows = []
    if final is not None:
        save_skill(final, out / "final_8.rules")
        for fmt in ("json", "fll", "fcl", "tex"):
            save_skill(final, out / f"final_8.{fmt}")
        for angle in config.other_angles:
            r = run_episode(final, env, seed=s_eval, options={"start_angle_deg": angle})
            stats = run_tests(
                final,
                make,
                n_tests=config.other_tests,
                seed=s_tests + 7 + int(angle) % 360,
                max_trials=config.max_trials,
                options={"start_angle_deg": angle},
                params=config.refine_params,
                max_steps=config.max_steps,
                executor=ex,
            )
            other_rows.append(
                {
                    "srus": 8,
                    "start_angle_deg": angle,
                    "first_trial_success": bool(r.success),
                    "zigzag": float(r.zigzag),
                    "sweep_m": float(r.sweep),
                    "command_variation": float(r.command_variation),
                    **_figures_of(stats),
                }
            )
            level_runs[("final", angle)] = r
            tick("other angles", 1)
        for angle in config.angles:
            level_runs[("final", angle)] = run_episode(
                final, env, seed=s_eval, options={"start_angle_deg": angle}
            )
        graph = graph.add_skill(final)
    result["other_angles"] = other_rows

    # 7. Fig. 15 ---------------------------------------------------------------------------
    # a level above the tree's bottom is read as the bottom (the paper's 128 is its bottom)
    bottom = max(levels)
    act_levels = {min(n, bottom): levels[min(n, bottom)] for n in config.activation_levels}
    if final is not None:
        act_levels = {**act_levels, 8: final}
    result["activation"] = {
        str(n): activation_profile(sk, seed=s_eval, world=config.world)
        for n, sk in act_levels.items()
    }
    tick("activation", 1)

    # 8. Table I ---------------------------------------------------------------------------
    table = final if final is not None else levels.get(8)
    if table is not None:
        result["table1"] = _table1(table)

    # files: skill graph, figures, MCAP logs -------------------------------------------------
    graph.to_graphml(out / "skill_graph.graphml")
    graph.to_node_link(out / "skill_graph.json")
    figs = out / "figures"
    figs.mkdir(exist_ok=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    world = env.world
    fig = plot_trajectories(
        world,
        [r.trajectory for r in demo_runs.values()],
        labels=[f"demonstrator, {a:g} deg" for a in demo_runs],
        title="Fig. 11(a): task example (demonstrator)",
    )
    fig.savefig(figs / "fig11_demonstration.png", dpi=110)
    plt.close(fig)
    for angle in config.angles:
        runs = [(n, level_runs[(n, angle)]) for n in sorted(levels, reverse=True) if n >= 8]
        fig = plot_trajectories(
            world,
            [r.trajectory for _, r in runs],
            labels=[f"{n} SRUs ({'pass' if r.success else r.reason})" for n, r in runs],
            title=f"Fig. 12: levels of the resolution tree, {angle:g} deg",
        )
        fig.savefig(figs / f"fig12_levels_{angle:g}deg.png", dpi=110)
        plt.close(fig)
    if final is not None:
        ang = [a for a in config.angles + config.other_angles if ("final", a) in level_runs]
        fig = plot_trajectories(
            world,
            [level_runs[("final", a)].trajectory for a in ang],
            labels=[f"refined 8 SRUs, {a:g} deg" for a in ang],
            title="Figs. 13-14: the refined 8 SRUs",
        )
        fig.savefig(figs / "fig13_14_refined.png", dpi=110)
        plt.close(fig)
    _plot_activation(result["activation"], figs / "fig15_activation.png")
    _plot_turn_profiles(profiles, figs / "turn_profiles.png")
    _plot_refinement(refinement, figs / "refinement_trials.png")
    logs = out / "logs"
    logs.mkdir(exist_ok=True)
    with McapLogger(logs / "demonstrator_30deg.mcap") as logger:
        run_episode(
            config.make_demonstrator(s_demo),
            env,
            seed=s_eval,
            options={"start_angle_deg": config.angles[0]},
            logger=logger,
        )
    for name, sk in (("level_008_30deg", levels.get(8)), ("final_8_30deg", final)):
        if sk is not None:
            with McapLogger(logs / f"{name}.mcap") as logger:
                run_episode(
                    sk,
                    env,
                    seed=s_eval,
                    options={"start_angle_deg": config.angles[0]},
                    logger=logger,
                )
    env.close()
    result["_skills"] = {"initial": initial, "levels": levels, "final": final}
    return result


def _final_skill(runs: dict[float, Any], env: Any, config: Exp1Config,
                 seed: int) -> dict[str, Any] | None:
    """The refined 8-SRU skill that the later stages use (the other angles, Table I).

    ``runs`` maps start angles to the refinement statistics of the 8 SRUs from there, in
    the order of ``config.angles``.  Every successful test's tuned skill is run greedily (no
    exploration, no learning) from every start angle of the experiment, ``config.angles``
    and ``config.other_angles``; the choice is the one that passes from the most angles,
    then sweeps least from side to side (the mean of :func:`robot.simulate.lateral_sweep`
    over the angles it passes from), then comes first (angle by angle, in test order, so it
    does not depend on the executor).  A test succeeds on a learning trial, with exploration
    on, and its tuned skill (the parameters after that trial) need not pass without it.
    """
    from .simulate import run_episode

    best: tuple[Any, ...] | None = None
    checked = 0
    angles = (*config.angles, *config.other_angles)
    for angle, stats in runs.items():
        for i, r in enumerate(stats.results):
            if not r.success or r.skill is None:
                continue
            checked += 1
            eps = {f"{a:g}": run_episode(r.skill, env, seed=seed, options={"start_angle_deg": a},
                                         max_steps=config.max_steps) for a in angles}
            passed = [e for e in eps.values() if e.success]
            sweep = float(np.mean([e.sweep for e in passed])) if passed else math.inf
            key = (-len(passed), sweep)
            if best is None or key < best[0]:
                row = {"skill": r.skill, "start_angle_deg": angle, "test": i,
                       "trials_used": r.trials_used,
                       "greedy_outcomes": {a: "success" if e.success else "failure"
                                           for a, e in eps.items()},
                       "greedy_pass": len(passed) == len(angles),
                       "greedy_sweep_m": sweep if passed else None,
                       "greedy_zigzag": (float(np.mean([e.zigzag for e in passed]))
                                         if passed else None)}
                best = (key, row)
    return None if best is None else {**best[1], "tests_checked": checked}


def _table1(skill: Any) -> list[dict[str, Any]]:
    """The SRUs' normalised means and widths, as the paper's Table I, with their readings."""
    from rulebase.text import reading

    rows = []
    for sru in skill.srus:
        row: dict[str, Any] = {"name": sru.name, "reading": reading(skill, sru)}
        for v, g in zip(
            skill.stimuli + skill.responses, sru.premise + sru.consequent, strict=True
        ):
            row[v.name] = {
                "m": (g.mean - v.low) / v.span,
                "sigma": g.sigma / v.span,
                "m_physical": g.mean,
                "sigma_physical": g.sigma,
            }
        rows.append(row)
    return rows


def _finish_plot(fig: Any, ax: Any, path: Path, xlabel: str, ylabel: str, title: str,
                 legend_size: float | None = None) -> None:
    """Label a figure's axes, add the legend, write it to ``path`` and close it."""
    import matplotlib.pyplot as plt

    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if ax.get_legend_handles_labels()[0]:  # a stage with nothing to plot has no legend
        ax.legend(fontsize=legend_size)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _plot_activation(activation: dict[str, Any], path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    styles = {"128": "--", "32": ":", "8": "-"}
    for n, prof in activation.items():
        ax.plot(prof["position"], prof["activated"], styles.get(n, "-."), label=f"{n} SRUs")
    _finish_plot(fig, ax, path, "lateral position (-1 right wall, +1 left wall)",
                 "activated SRUs (summed over headings)",
                 "Fig. 15: SRU activations across the hallway")


def _plot_turn_profiles(profiles: dict[str, Any], path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for name, prof in profiles.items():
        if name == "demonstrator" or int(name) >= 8:
            label = name if name == "demonstrator" else f"{name} SRUs"
            ax.plot(prof["position"], prof["turn_rate"], "k--" if name == "demonstrator" else ".-",
                    label=f"{label} (away {prof['turn_away']:.2f})")
    ax.axhline(0.0, color="0.8", lw=0.8)
    _finish_plot(fig, ax, path, "lateral position (-1 right wall, +1 left wall)",
                 "turn rate at heading 0 (rad/s, left +)", "The turn away from the walls, by level",
                 legend_size=7)


def _plot_refinement(rows: list[dict[str, Any]], path: Path) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for row in rows:
        used = [t if t is not None else math.nan for t in row["trials_used"]]
        ax.plot(sorted(used), ".-", label=f"{row['srus']} SRUs, {row['start_angle_deg']:g} deg")
    _finish_plot(fig, ax, path, "test (sorted)", "trials to pass",
                 "AHC refinement: trials per test", legend_size=7)
