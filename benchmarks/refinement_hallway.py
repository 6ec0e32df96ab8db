"""AHC refinement of experiment 1's resolution levels on the hallway: the paper's figures.

Builds the levels as ``fuzzy-skills reproduce`` does (experiment 1's stages and seeds:
demonstrations, FALCON, the resolution tree; ``--config`` changes :class:`Exp1Config`
fields, e.g. the demonstrator, the hallway or the tree's normalisation), or reads them from
a folder of ``level_NNN.rules`` files, then runs :func:`planner.run_tests` on the chosen
levels and start angles in the experiment's hallway and prints the achievement rate, the
mean and population variance of the trials used, and the time taken.

Run::

    /work/venv/bin/python benchmarks/refinement_hallway.py --levels 8 4 2 --angles 30 60 \\
        --tests 10 --trials 100 --config '{"rbt_ranges": "variables"}'

``--first-trials`` first runs every level (and the demonstrator) once from each angle, as the
experiment's stage 4 does, and prints whether it passes, its zig-zag (heading reversals per
metre), sweep (m), command variation (rad/s per m) and turn away from the walls (rad/s);
``--tests 0`` stops there (a demonstrator given in ``--config`` replaces the whole dict)::

    /work/venv/bin/python benchmarks/refinement_hallway.py --first-trials --tests 0 \\
        --config '{"demonstrator": {"follow_through": false, "graded": true, "near": 0.9,
        "close": 0.45, "front": 1.3, "align": 0.5}}'

``--params`` is a JSON object of :class:`planner.RefineParams` fields (default: experiment
1's; ``'{}'``: ``RefineParams()``), or ``paper`` for :meth:`planner.RefineParams.paper`;
``--max-steps`` caps a trial's control steps (default:
experiment 1's); ``--steps`` also prints each test's outcomes (``f``ailure, ``t``imeout,
``s``uccess) and control steps per trial.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path


def build_levels(config: object, seed: int = 0) -> dict[int, object]:
    """The resolution levels of experiment 1 under ``config`` (its stages and seeds)."""
    from robot.experiments.experiment1 import demonstrate, learn, stage_seeds, tree
    from rulebase.resolution import tree_levels

    s_demo, s_learn, s_tree, _, _ = stage_seeds(seed)
    demos = demonstrate(config, s_demo)
    skill = learn(config, demos, s_learn).skill_
    levels = tree_levels(tree(config, skill, demos.X, s_tree))
    print(f"{skill.n_srus} initial SRUs, levels {sorted(levels, reverse=True)}")
    return levels


def first_trials(config: object, levels: dict[int, object], seed: int) -> None:
    """Print the demonstrator's and every level's first trial from each of the config's
    angles (experiment 1's stage 4, :func:`robot.experiments.experiment1.first_trials`)."""
    from robot.experiments.experiment1 import first_trials, stage_seeds
    from robot.experiments.stages import EpisodeFigures
    from robot.simulate import run_episode

    env = config.env_factory()()
    try:
        profiles, rows, _ = first_trials(config, levels, env, seed=seed)
        s_demo, _, _, s_eval, _ = stage_seeds(seed)
        demo = []
        for angle in config.angles:
            r = run_episode(config.make_demonstrator(s_demo), env, seed=s_eval,
                            options={"start_angle_deg": angle})
            demo.append(("demo", angle, EpisodeFigures.of(r), profiles["demonstrator"].turn_away))
    finally:
        env.close()
    table = demo + [(str(r.srus), r.start_angle_deg, r.episode, r.turn_away_rad_s) for r in rows]
    for srus, angle, ep, away in table:
        print(f"{srus:>5} {angle:5.1f} deg: "
              f"{'pass' if ep.first_trial_success else 'fail'}  zig-zag "
              f"{ep.zigzag:.2f}  sweep {ep.sweep_m:.2f}  command variation "
              f"{ep.command_variation:.2f}  turn away {away:.2f}",
              flush=True)


def main(argv: list[str] | None = None) -> int:
    from dataclasses import replace

    from planner import RefineParams, run_tests
    from robot.experiments.experiment1 import Exp1Config
    from rulebase import load_skill

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=int, nargs="+", default=[8, 4, 2])
    ap.add_argument("--angles", type=float, nargs="+", default=[30.0, 60.0])
    ap.add_argument("--tests", type=int, default=10)
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--params", default=None,
                    help="JSON object of RefineParams fields ('{}': RefineParams()), or "
                         "'paper' (RefineParams.paper()); default: experiment 1's parameters "
                         "(Exp1Config().refine_params)")
    ap.add_argument("--max-steps", type=int, default=None,
                    help="cap on a trial's control steps (default: the config's)")
    ap.add_argument("--rules-dir", type=Path, default=None,
                    help="read level_NNN.rules from here instead of building the levels")
    ap.add_argument("--config", default="{}",
                    help="JSON object of Exp1Config fields for the levels and the hallway "
                         "(default: the experiment's)")
    ap.add_argument("--first-trials", action="store_true",
                    help="first run every level and the demonstrator once from each angle")
    ap.add_argument("--steps", action="store_true",
                    help="also print every test's control steps per trial")
    ap.add_argument("--pipeline-seed", type=int, default=0,
                    help="seed of the demonstrations, learning and tree (reproduce's --seed)")
    args = ap.parse_args(argv)
    if args.tests < 0 or (args.tests == 0 and not args.first_trials):
        ap.error(f"--tests: expected an integer >= 1 (0 with --first-trials), but got "
                 f"{args.tests}")
    config = replace(Exp1Config(), **json.loads(args.config))
    if args.params is None:
        params = config.refine_params
    elif args.params == "paper":
        params = RefineParams.paper()
    else:
        fields = json.loads(args.params)
        if not isinstance(fields, dict):
            ap.error(f"--params: expected a JSON object of RefineParams fields or 'paper', "
                     f"but got {args.params!r}")
        params = RefineParams(**fields)
    if args.rules_dir is not None:
        levels = {n: load_skill(args.rules_dir / f"level_{n:03d}.rules") for n in args.levels}
    else:
        levels = build_levels(config, args.pipeline_seed)
    if args.first_trials:
        first_trials(replace(config, angles=tuple(args.angles)), levels, args.pipeline_seed)
    max_steps = config.max_steps if args.max_steps is None else args.max_steps
    print(f"params {params}; {args.tests} tests x {args.trials} "
          f"trials, max_steps {max_steps}, seed {args.seed}")
    for n in args.levels if args.tests else []:
        for angle in args.angles:
            t0 = time.perf_counter()
            st = run_tests(levels[n], config.env_factory(), n_tests=args.tests, seed=args.seed,
                           max_trials=args.trials, options={"start_angle_deg": angle},
                           params=params, max_steps=max_steps, workers=args.workers)
            steps = sum(r.total_steps for r in st.results)
            print(f"{n:3d} SRUs {angle:5.1f} deg: rate {st.achievement_rate:.2f}  "
                  f"mean {st.trials_mean:6.2f}  var {st.trials_var:7.2f}  "
                  f"({time.perf_counter() - t0:5.1f} s, {steps} steps)  "
                  f"used {[r.trials_used if r.success else None for r in st.results]}",
                  flush=True)
            for i, r in enumerate(st.results if args.steps else ()):
                print(f"    test {i}: {''.join(o[0] for o in r.outcomes)} steps "
                      f"{list(r.steps)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
