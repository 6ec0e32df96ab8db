"""Experiment 2 of the paper: travelling around an ellipse and a circle, and their common SRUs.

The pipeline of the paper's §5.2 (skill synthesis, part 1: common SRUs), end to end:

1. record demonstrations of the orbit follower (:class:`robot.demonstrators.OrbitFollower`,
   "keep the obstacle on the right at about 0.8 m") around the ellipse and around the
   circle at 10 Hz;
2. learn each skill with FALCON (:class:`rulebase.SkillLearner`);
3. build each skill's resolution binary tree and run every level once, greedily, from the
   environments' default start (0.8 m from the edge, along the direction of travel): does
   it complete a lap on the first trial;
4. choose each skill's level (the paper's sizes: ellipse 16, circle 8) and refine it by the
   adaptive heuristic critic over independent tests (:func:`planner.run_tests`); the
   refined skill is the tuned skill of the first test that succeeded;
5. the number of common-SRU candidates of the two refined skills against the ``S_rule``
   threshold (the paper: above 0.4 none, 0.38 one, 0.27 four, 0.05 eight);
6. :func:`planner.verify.find_common_srus`: lower the threshold by 0.01 from the highest
   ``S_rule``, merge each candidate (eq 1) in both skills, verify it by refinement tests on
   both tasks, keep it only if both achievement rates are 1;
7. one greedy lap of the demonstrator, the refined skill and the skill with the shared SRUs
   on each task's obstacle and on a smaller one (scale :data:`SMALLER_SCALE`, the paper's
   Fig. 16(e)-(h));
8. rule files of both skills before and after sharing, the skill graph with the shared
   SRUs (GraphML and node-link JSON), figures (``figures/``: Figs. 16-17 as trajectories,
   the common SRUs against the threshold) and MCAP logs of the shared skills' laps.

Readings of the paper taken here:

- *Skill a is the ellipse, b the circle.*  The harder task (the ellipse: its 4-SRU level
  fails, the circle passes with 1 SRU) is verified first, so that a merge that breaks it is
  reverted without testing the circle (``stop_early`` of :func:`find_common_srus`).
- *Level choice.*  The paper's level of each skill is used if its refinement tests reach
  the achievement rate ``level_rate`` (default 1); otherwise the next larger level of the
  tree is tried, and so on; if none does, the level with the highest rate (the smaller on
  a tie).  ``result["refinement"][task]`` says which level was used and what each tried
  level measured.
- *Start poses.*  Every trial of a refinement or verification test starts from a random
  pose drawn from the trial's seed (anywhere around the obstacle, distance 0.8 +- 0.15 m,
  heading within +-20 degrees of the direction of travel: the environments' default), not
  from one fixed pose: the skills must travel around from anywhere.
- *AHC parameters.*  Those of experiment 1 (the paper's rates, gamma and exploration with
  the options of :mod:`planner.ahc` measured there).  Measured with the quick
  pipeline's skills, 5 tests x 20 trials from random starts: the ellipse's 16 SRUs reached
  an achievement rate of 1.0 with them and 0.4 with :meth:`planner.RefineParams.paper`;
  the circle's 8 SRUs 1.0 with both.
- *The threshold table* counts the greedy one-to-one candidates of the two refined skills
  before verification (:func:`planner.verify.candidate_table`), at every 0.01 from the
  highest ``S_rule`` down to 0 and at the paper's four thresholds.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "PAPER_THRESHOLDS",
    "SMALLER_SCALE",
    "TASKS",
    "Exp2Config",
    "circle_env",
    "ellipse_env",
    "run_experiment2",
]

log = logging.getLogger(__name__)

#: The two tasks, skill a first.
TASKS = ("ellipse", "circle")

#: Scale of the smaller ellipse and circle of the paper's Fig. 16(e)-(h) (the "smaller
#: circle" of :class:`robot.envs.CircleTravelEnv`).
SMALLER_SCALE = 0.6

#: The paper's thresholds with their common-SRU counts (0.41 stands for "above 0.4").
PAPER_THRESHOLDS: dict[float, int] = {0.41: 0, 0.38: 1, 0.27: 4, 0.05: 8}


@dataclass(frozen=True)
class Exp2Config:
    """Settings of experiment 2 (the paper's budgets are the defaults of the full run).

    Measured on this project's 2-core machine, serial (one process), seed 0: the full
    configuration (100 tests x 100 trials) took 874 s of wall time (524 s of CPU, at nice
    19 beside other jobs), about 7.5 min of it verifying the one reverted candidate, whose
    failing tests each run all 100 trials; :meth:`quick` takes about 20 s.

    Attributes
    ----------
    demo_seconds : float
        Demonstration time per task (s, at 10 Hz).
    levels : dict
        The wanted number of SRUs of each skill (the paper: ellipse 16, circle 8).
    n_tests, max_trials : int
        Refinement tests of each skill and of each verification, and their trial limit
        (the paper, in simulation: 100 x 100).
    required_rate : float
        A common SRU is kept if both tasks reach this achievement rate (the paper: 1).
    level_rate : float
        A level is used if its refinement reaches this rate (see the module docstring).
    max_steps : int or None
        Cap on the control steps of a trial (None: the environments' 90 s per lap).
    learner : dict
        Parameters of :class:`rulebase.SkillLearner`.
    demonstrator : dict
        Parameters of :class:`robot.demonstrators.OrbitFollower`.
    refine_params : RefineParams or None
        The AHC's parameters (None: the paper's); default experiment 1's.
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
    levels: dict[str, int] = field(default_factory=lambda: {"ellipse": 16, "circle": 8})
    n_tests: int = 100
    max_trials: int = 100
    required_rate: float = 1.0
    level_rate: float = 1.0
    max_steps: int | None = None
    learner: dict[str, Any] = field(default_factory=dict)
    demonstrator: dict[str, Any] = field(default_factory=dict)
    refine_params: Any = field(default_factory=lambda: _default_refine_params())
    method: str = "lin-lee"
    verify_thresholds: tuple[float, ...] | None = None
    rematch: bool = False
    plots: bool = True

    @classmethod
    def quick(cls) -> Exp2Config:
        """4 tests x 15 trials: the whole experiment in about 20 s on one core."""
        return cls(n_tests=4, max_trials=15)

    def __post_init__(self) -> None:
        if set(self.levels) != set(TASKS):
            raise ValueError(f"Exp2Config levels: expected a level for each of {TASKS}, "
                             f"but got {self.levels!r}")
        for task, n in self.levels.items():
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
                raise ValueError(f"Exp2Config levels[{task!r}]: expected an integer >= 1, "
                                 f"but got {n!r}")
        for name in ("n_tests", "max_trials"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"Exp2Config {name}: expected an integer >= 1, but got {v!r}")
        for name in ("required_rate", "level_rate"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0.0 <= v <= 1.0:
                raise ValueError(f"Exp2Config {name}: expected a number in [0, 1], "
                                 f"but got {v!r}")
        for name in ("plots", "rematch"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"Exp2Config {name}: expected a bool, "
                                 f"but got {getattr(self, name)!r}")
        if self.verify_thresholds is not None:
            ts = self.verify_thresholds
            if isinstance(ts, (str, bytes)) or not isinstance(ts, (tuple, list)) or not ts or \
                    not all(isinstance(t, (int, float)) and not isinstance(t, bool)
                            and 0.0 <= t <= 1.0 for t in ts):
                raise ValueError(f"Exp2Config verify_thresholds: expected None or a tuple of "
                                 f"numbers in [0, 1], but got {ts!r}")
            object.__setattr__(self, "verify_thresholds", tuple(float(t) for t in ts))
        if not (isinstance(self.demo_seconds, (int, float)) and self.demo_seconds > 0):
            raise ValueError(f"Exp2Config demo_seconds: expected a number > 0, "
                             f"but got {self.demo_seconds!r}")


def _default_refine_params() -> Any:
    from planner import RefineParams

    return RefineParams(clipped_reference=True, critic_terms=7, premise_step="natural",
                        actor_trace=0.9, lam=0.8, beta=0.5)


def ellipse_env() -> Any:
    """A fresh ellipse environment (module level, so process pools and Dask can pickle it)."""
    from .envs import make_env

    return make_env("ellipse")


def circle_env() -> Any:
    """A fresh circle environment (module level, so process pools and Dask can pickle it)."""
    from .envs import make_env

    return make_env("circle")


_FACTORIES: dict[str, Callable[[], Any]] = {"ellipse": ellipse_env, "circle": circle_env}


def stage_seeds(seed: int) -> dict[str, dict[str, int]]:
    """Seeds of each task's stages (demonstrations, learning, tree, evaluation, refinement)
    and of the common-SRU search, all from one seed.

    Examples
    --------
    >>> s = stage_seeds(0)
    >>> sorted(s), sorted(s["circle"])
    (['circle', 'common', 'ellipse'], ['demo', 'eval', 'learn', 'refine', 'tree'])
    """
    root = np.random.SeedSequence(seed)
    out: dict[str, dict[str, int]] = {}
    for task, child in zip((*TASKS, "common"), root.spawn(len(TASKS) + 1), strict=True):
        if task == "common":
            out[task] = {"verify": int(child.generate_state(1)[0])}
            continue
        names = ("demo", "learn", "tree", "eval", "refine")
        out[task] = {n: int(c.generate_state(1)[0])
                     for n, c in zip(names, child.spawn(len(names)), strict=True)}
    return out


def _figures_of(stats: Any) -> dict[str, Any]:
    f = stats.figures()
    return {k: f[k] for k in ("tests", "max_trials", "achievement_rate", "trials_mean",
                              "trials_var", "trials_used")}


def _choose_level(task: str, levels: dict[int, Any], wanted: int, config: Exp2Config,
                  seed: int, ex: Any, tick: Callable[[str, int], Any]
                  ) -> tuple[int, Any, list[dict[str, Any]]]:
    """Refine the wanted level, then larger ones until one reaches ``level_rate``."""
    from planner import run_tests

    if wanted not in levels:
        raise ValueError(f"experiment 2 {task}: expected a level of its resolution tree "
                         f"{sorted(levels)}, but got {wanted!r}")
    order = [wanted, *sorted(n for n in levels if n > wanted)]
    tried: list[tuple[int, Any]] = []
    rows: list[dict[str, Any]] = []
    for n in order:
        stats = run_tests(levels[n], _FACTORIES[task], n_tests=config.n_tests,
                          seed=seed + n, max_trials=config.max_trials,
                          params=config.refine_params, max_steps=config.max_steps,
                          executor=ex)
        tried.append((n, stats))
        rows.append({"srus": n, "real_srus": levels[n].n_srus, **_figures_of(stats)})
        tick("refinement", 1)
        log.info("experiment 2 %s: %d SRUs refine to rate %.3f", task, n,
                 stats.achievement_rate)
        if stats.achievement_rate >= config.level_rate:
            return n, stats, rows
    best_n, best = max(tried, key=lambda t: (t[1].achievement_rate, -t[0]))
    return best_n, best, rows


def run_experiment2(
    config: Exp2Config,
    out: Path,
    *,
    seed: int = 0,
    executor: Any = None,
    progress: Callable[[str, int], Any] | None = None,
) -> dict[str, Any]:
    """Run experiment 2 and write its files into ``out``.

    Parameters
    ----------
    config : Exp2Config
    out : Path
        Folder for demonstrations, rule files, the skill graph, figures and logs (created).
    seed : int
        Everything random derives from it (:func:`stage_seeds`).
    executor : concurrent.futures.Executor, optional
        Where the refinement and verification tests run (default: in this process).
    progress : callable, optional
        ``progress(stage, n)`` after each piece of work.

    Returns
    -------
    dict
        The experiment's figures, JSON-ready (the ``experiment2`` part of ``summary.json``):
        ``tasks``, ``budget`` (the configuration's tests, trials, rates and levels),
        ``demonstrations``, ``learning``, ``resolution``, ``levels`` (first greedy trial of
        every level), ``refinement`` (per task: the wanted and the used level, every tried
        level's test figures), ``similarity`` (the highest ``S_rule``, the candidate counts
        against the threshold, at the paper's thresholds too), ``common`` (the search:
        :meth:`planner.verify.CommonSRUResult.figures`), ``after_sharing`` (SRUs per
        skill, pool sizes, achievement rates), ``laps`` (per task, the greedy lap of
        ``demonstrator``, ``refined`` and ``shared`` on the ``task`` obstacle and the
        ``smaller`` one) and ``smaller_scale``; plus ``_skills`` (objects for the report,
        not serialised).
    """
    from planner import InlineExecutor, evaluate
    from planner.verify import candidate_table, find_common_srus
    from rulebase import SkillLearner, save_skill
    from rulebase.common import similarity_matrix
    from rulebase.resolution import resolution_tree, tree_levels

    from .demonstrators import make_demonstrator, record_demonstrations
    from .envs import make_env
    from .mcap_log import McapLogger
    from .simulate import run_episode

    if not isinstance(config, Exp2Config):
        raise TypeError(f"config: expected an Exp2Config, but got {type(config).__name__}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: expected an integer >= 0, but got {seed!r}")
    tick = progress or (lambda stage, n: None)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = stage_seeds(int(seed))
    ex = executor if executor is not None else InlineExecutor()
    result: dict[str, Any] = {
        "tasks": list(TASKS),
        "budget": {"demo_seconds": float(config.demo_seconds), "n_tests": int(config.n_tests),
                   "max_trials": int(config.max_trials),
                   "required_rate": float(config.required_rate),
                   "level_rate": float(config.level_rate), "rematch": config.rematch,
                   "levels": {t: int(config.levels[t]) for t in TASKS}},
        "demonstrations": {}, "learning": {}, "resolution": {}, "levels": {}, "refinement": {}}
    initial: dict[str, Any] = {}
    all_levels: dict[str, dict[int, Any]] = {}
    refined: dict[str, Any] = {}

    for task in TASKS:
        s = seeds[task]
        # 1. demonstrations ------------------------------------------------------------
        demo = make_demonstrator(task, seed=s["demo"], **config.demonstrator)
        X, Y, names = record_demonstrations(task, seconds=config.demo_seconds,
                                            seed=s["demo"], demonstrator=demo)
        np.savetxt(out / f"{task}_demos.csv", np.hstack([X, Y]), delimiter=",",
                   header=",".join(names), comments="", fmt="%.10g")
        result["demonstrations"][task] = {"samples": int(X.shape[0]),
                                          "seconds": float(X.shape[0] * 0.1)}
        tick("demonstrations", 1)

        # 2. FALCON --------------------------------------------------------------------
        env = _FACTORIES[task]()
        learner = SkillLearner(random_state=s["learn"], name=task, **config.learner)
        learner.fit(X, Y, stimuli=env.stimuli, responses=env.responses)
        sk = learner.skill_
        initial[task] = sk
        rmse = np.atleast_1d(learner.rmse_)
        result["learning"][task] = {
            "initial_srus": sk.n_srus,
            "candidate_rules": int(learner.n_candidate_rules_),
            "epochs": int(learner.n_iter_),
            "rmse": [float(v) for v in rmse],
            "rmse_fraction_of_range": [float(v) / r.span
                                       for v, r in zip(rmse, sk.responses, strict=True)],
        }
        save_skill(sk, out / f"{task}_initial.rules")
        tick("learning", 1)

        # 3. resolution tree, every level's first greedy trial ----------------------------
        levels = tree_levels(resolution_tree(sk, seed=s["tree"]))
        all_levels[task] = levels
        result["resolution"][task] = {"leaves": max(levels), "dummies": max(levels) - sk.n_srus,
                                      "levels": sorted(levels, reverse=True)}
        rows = []
        for n in sorted(levels, reverse=True):
            outcome, steps = evaluate(levels[n], env, options={"start_angle_deg": 0.0},
                                      seed=s["eval"], max_steps=config.max_steps)
            rows.append({"srus": n, "real_srus": levels[n].n_srus,
                         "first_trial_success": outcome == "success", "outcome": outcome,
                         "steps": int(steps)})
        env.close()
        result["levels"][task] = rows
        tick("levels", 1)

        # 4. level choice and refinement -------------------------------------------------------
        wanted = int(config.levels[task])
        used, stats, tried = _choose_level(task, levels, wanted, config, s["refine"], ex, tick)
        first = stats.first_success
        base = levels[used]
        tuned = first.skill if first is not None and first.skill is not None else base
        refined[task] = replace(tuned, name=task)
        result["refinement"][task] = {
            "wanted_srus": wanted,
            "used_srus": used,
            "used_real_srus": base.n_srus,
            "refined": first is not None,
            "tried": tried,
        }
        save_skill(base, out / f"{task}_{used:03d}.rules")
        save_skill(refined[task], out / f"{task}_{used:03d}_refined.rules")

    skill_a, skill_b = (refined[t] for t in TASKS)
    # 5. candidates against the threshold ----------------------------------------------------
    S = similarity_matrix(skill_a, skill_b, config.method)
    table = candidate_table(skill_a, skill_b, method=config.method)
    paper = candidate_table(skill_a, skill_b, list(PAPER_THRESHOLDS), method=config.method)
    result["similarity"] = {
        "method": config.method,
        "max": float(S.max()),
        "table": [{"threshold": t, "candidates": c} for t, c in table],
        "paper_thresholds": [{"threshold": t, "candidates": c, "paper": PAPER_THRESHOLDS[t]}
                             for t, c in paper],
    }
    tick("similarity", 1)

    # 6. verified common SRUs ------------------------------------------------------------------
    common = find_common_srus(
        skill_a, _FACTORIES[TASKS[0]], skill_b, _FACTORIES[TASKS[1]],
        n_tests=config.n_tests, max_trials=config.max_trials,
        required_rate=config.required_rate, params=config.refine_params,
        seed=seeds["common"]["verify"], max_steps=config.max_steps, method=config.method,
        thresholds=config.verify_thresholds, rematch=config.rematch, executor=ex,
        progress=tick)
    result["common"] = common.figures()
    result["after_sharing"] = {
        "srus": {TASKS[0]: common.skill_a.n_srus, TASKS[1]: common.skill_b.n_srus},
        "common_srus": common.n_common,
        "pool_before": common.pool_before,
        "pool_after": common.pool_after,
        "achievement_rate": {TASKS[0]: common.rate_a, TASKS[1]: common.rate_b},
    }

    # 7. one greedy lap of each skill, on the task's obstacle and on a smaller one ---------------
    shared = {TASKS[0]: common.skill_a, TASKS[1]: common.skill_b}
    runs: dict[tuple[str, str, float], Any] = {}
    for task in TASKS:
        s = seeds[task]
        for scale in (1.0, SMALLER_SCALE):
            env = make_env(task, scale=scale)
            demo = make_demonstrator(task, seed=s["demo"], **config.demonstrator)
            for who, controller in (("demonstrator", demo), ("refined", refined[task]),
                                    ("shared", shared[task])):
                runs[(task, who, scale)] = run_episode(controller, env, seed=s["eval"],
                                                       options={"start_angle_deg": 0.0},
                                                       max_steps=config.max_steps)
            env.close()
    result["laps"] = {
        task: {
            f"{who}_{'task' if scale == 1.0 else 'smaller'}": {
                "success": bool(r.success), "reason": r.reason, "steps": int(r.steps),
                "laps": float(r.progress)}
            for (t, who, scale), r in runs.items() if t == task
        }
        for task in TASKS
    }
    result["smaller_scale"] = SMALLER_SCALE
    tick("laps", 1)

    # 8. files -----------------------------------------------------------------------------------
    for task, sk in shared.items():
        save_skill(sk, out / f"{task}_shared.rules")
    common.graph.to_graphml(out / "skill_graph.graphml")
    common.graph.to_node_link(out / "skill_graph.json")
    if config.plots:
        _figures(out / "figures", runs, result, config)
        logs = out / "logs"
        logs.mkdir(exist_ok=True)
        for task in TASKS:
            env = make_env(task)
            with McapLogger(logs / f"{task}_shared.mcap") as logger:
                run_episode(shared[task], env, seed=seeds[task]["eval"],
                            options={"start_angle_deg": 0.0}, logger=logger,
                            max_steps=config.max_steps)
            env.close()
    tick("files", 1)
    result["_skills"] = {"initial": initial, "levels": all_levels, "refined": refined,
                         "shared": {TASKS[0]: common.skill_a, TASKS[1]: common.skill_b},
                         "graph": common.graph}
    return result


def _figures(folder: Path, runs: dict[tuple[str, str, float], Any], result: dict[str, Any],
             config: Exp2Config) -> None:
    """Fig. 16 (demonstrator and refined skill on each obstacle and a smaller one), Fig. 17
    (the skills with the shared SRUs) and the candidate counts against the threshold."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .envs import make_env
    from .plotting import plot_trajectories

    folder.mkdir(parents=True, exist_ok=True)

    def label(who: str, r: Any) -> str:
        return f"{who} ({'lap' if r.success else r.reason})"

    for task in TASKS:
        n = result["refinement"][task]["used_srus"]
        for scale, tag in ((1.0, "task"), (SMALLER_SCALE, "smaller")):
            env = make_env(task, scale=scale)
            who = ("demonstrator", "refined", "shared")
            fig = plot_trajectories(
                env.world, [runs[(task, w, scale)].trajectory for w in who],
                labels=[label(w if w != "refined" else f"refined {n} SRUs", runs[(task, w, scale)])
                        for w in who],
                title=f"Figs. 16-17: {task}" + ("" if scale == 1.0 else f", scale {scale:g}"))
            fig.savefig(folder / f"fig16_17_{task}_{tag}.png", dpi=110)
            plt.close(fig)
            env.close()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    table = result["similarity"]["table"]
    ax.step([r["threshold"] for r in table], [r["candidates"] for r in table], where="post",
            label="candidates (this run)")
    walk = result["common"]["thresholds"]
    ax.step([r["threshold"] for r in walk], [r["accepted"] for r in walk], where="post",
            label="verified common SRUs (this run)")
    ax.plot(list(PAPER_THRESHOLDS), list(PAPER_THRESHOLDS.values()), "o", label="paper")
    ax.invert_xaxis()
    ax.set_xlabel("S_rule threshold")
    ax.set_ylabel("common SRUs")
    ax.set_title(f"Common SRUs of the {TASKS[0]} and {TASKS[1]} skills ({config.method})")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "common_srus_vs_threshold.png", dpi=110)
    plt.close(fig)
