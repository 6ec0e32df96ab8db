"""AHC refinement of experiment 2's paper-size levels (ellipse 16 SRUs, circle 8).

Builds each task's resolution levels as ``fuzzy-skills reproduce`` does (experiment 2's
stages and seeds: demonstrations, learning, the resolution tree), then runs
:func:`planner.run_tests` on the chosen level of each task with the experiment's sweep seed
(``stage_seeds(seed)[task]["refine"] + srus``, so test ``i`` is the experiment's test ``i``)
and its random start poses, and prints the achievement rate, the mean and population
variance of the trials used, the trials used per test (None: failed) and the time taken.

Run::

    PYTHONPATH=$PWD /work/venv/bin/python benchmarks/refinement_orbits.py --tests 20 \\
        --trials 15 --params '{}' exp2 '{"exploration": 0.2}'

``--params`` takes one or more parameter sets: ``{}``-style JSON objects of
:class:`planner.RefineParams` fields (over ``RefineParams()``), ``paper``
(:meth:`planner.RefineParams.paper`) or ``exp2`` (experiment 2's
``Exp2Config().refine_params``).  The quick run refines 4 tests x 15 trials, the full run
100 x 100; the level is kept when every test passes (``level_rate`` 1).
"""

from __future__ import annotations

import argparse
import json
import sys
import time


def build_levels(seed: int, tasks: list[str]) -> dict[str, tuple[dict[int, object], int]]:
    """The resolution levels and refinement seed of each of ``tasks`` under experiment 2's
    stages."""
    from robot.envs import make_env
    from robot.experiments.experiment2 import TASKS, Exp2Config, stage_seeds
    from robot.experiments.stages import Resolution, demonstrate, learn, rbt

    config = Exp2Config()
    seeds = stage_seeds(seed)
    out = {}
    for task in (t for t in TASKS if t in tasks):
        s = seeds[task]
        demos = demonstrate(task, seconds=config.demo_seconds, seed=s["demo"],
                            demonstrator=config.demonstrator.as_dict())
        env = make_env(task)
        try:
            sk = learn(demos, env, name=task, seed=s["learn"],
                       params=config.learner.as_dict()).skill_
        finally:
            env.close()
        resolution = Resolution.of(sk, rbt(sk, demos.X, seed=s["tree"], ranges="variables"))
        out[task] = (dict(resolution.levels), s["refine"])
        print(f"{task}: {sk.n_srus} SRUs learned, levels {sorted(resolution.levels)}")
    return out


def parse_params(text: str) -> object:
    """A parameter set named on the command line (see the module docstring)."""
    from planner import RefineParams
    from robot.experiments.experiment2 import Exp2Config

    if text == "paper":
        return RefineParams.paper()
    if text == "exp2":
        return Exp2Config().refine_params
    try:
        fields = json.loads(text)
    except json.JSONDecodeError:
        fields = None
    if not isinstance(fields, dict):
        raise ValueError(f"--params: expected a JSON object of RefineParams fields, 'paper' "
                         f"or 'exp2', but got {text!r}")
    return RefineParams(**{k: tuple(v) if isinstance(v, list) else v
                           for k, v in fields.items()})


def main(argv: list[str] | None = None) -> int:
    from planner import run_tests
    from robot.experiments.paper import PAPER
    from robot.experiments.stages import task_env

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", nargs="+", choices=["ellipse", "circle"],
                    default=["ellipse", "circle"])
    ap.add_argument("--srus", type=int, default=None,
                    help="level of every task (default: the paper's, ellipse 16, circle 8)")
    ap.add_argument("--tests", type=int, default=20)
    ap.add_argument("--trials", type=int, default=15)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0,
                    help="experiment 2's seed (reproduce's --seed)")
    ap.add_argument("--params", nargs="+", default=["{}"])
    args = ap.parse_args(argv)
    if args.tests < 1 or args.trials < 1:
        ap.error(f"--tests, --trials: expected integers >= 1, but got {args.tests} and "
                 f"{args.trials}")
    try:
        sets = [(text, parse_params(text)) for text in args.params]
    except (ValueError, TypeError) as err:
        ap.error(str(err))
    levels = build_levels(args.seed, args.tasks)
    for text, params in sets:
        for task in args.tasks:
            n = args.srus if args.srus is not None else int(PAPER.experiment2.levels[task])
            task_levels, seed = levels[task]
            if n not in task_levels:
                ap.error(f"--srus: expected a level of {task}'s tree {sorted(task_levels)}, "
                         f"but got {n}")
            t0 = time.perf_counter()
            st = run_tests(task_levels[n], task_env(task), n_tests=args.tests, seed=seed + n,
                           max_trials=args.trials, params=params, workers=args.workers)
            used = [r.trials_used if r.success else None for r in st.results]
            print(f"{task:8s} {n:3d} SRUs {text}: rate {st.achievement_rate:.3f}  mean "
                  f"{st.trials_mean:.2f}  var {st.trials_var:.2f}  "
                  f"({time.perf_counter() - t0:.1f} s)  used {used}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
