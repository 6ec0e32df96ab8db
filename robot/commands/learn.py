"""``fuzzy-skills learn``: learn a skill from demonstrations (FALCON's hybrid learning).

``fuzzy-skills learn DEMOS --stimuli a,b,c,d --responses x,y -o skill.rules`` reads the
demonstrations (a CSV file with a header, or an NPZ file of columns), fits a
:class:`rulebase.SkillLearner`, writes the skill in the format of the output's suffix and
prints a one-line summary: SRUs and the training RMSE per response.

With ``--task hallway`` (or ``circle``, ``ellipse``, ``obstacle``) the stimuli and responses
are the task environment's own variables (names, ranges, units, labels), and the columns
of DEMOS are looked up by those names.
"""

from __future__ import annotations

import argparse
from typing import Any

from ._args import check_outputs, count, positive_int, reading, save_checked, seed

__all__ = ["TASKS", "register", "task_variables"]

TASKS = {
    "hallway": "fuzzy_skills/HallwayPass-v0",
    "circle": "fuzzy_skills/CircleTravel-v0",
    "ellipse": "fuzzy_skills/EllipseTravel-v0",
    "obstacle": "fuzzy_skills/HallwayObstacle-v0",
}


def task_variables(task: str) -> tuple[tuple[Any, ...], tuple[Any, ...]]:
    """The stimuli and responses (tuples of :class:`rulebase.Variable`) of a task's environment."""
    if task not in TASKS:
        raise ValueError(f"--task: expected one of {sorted(TASKS)}, but got {task!r}")
    import gymnasium as gym

    import robot  # noqa: F401  (registers the environments)

    try:
        env = gym.make(TASKS[task])
    except gym.error.Error as exc:
        raise ValueError(f"--task {task}: expected the environment {TASKS[task]} to be "
                         f"registered, but got: {exc}") from None
    try:
        u = env.unwrapped
        stimuli, responses = tuple(u.stimuli), tuple(u.responses)  # type: ignore[attr-defined]
    except AttributeError:
        raise ValueError(f"--task {task}: expected the environment to declare its stimuli and "
                         "responses, but it does not") from None
    finally:
        env.close()
    return stimuli, responses


def _split(text: str | None) -> list[str] | None:
    if text is None:
        return None
    return [s.strip() for s in text.split(",") if s.strip()]


def _learn(args: argparse.Namespace) -> int:
    from rulebase.demos import load_demonstrations
    from rulebase.io import SUFFIXES
    from rulebase.learning import SkillLearner

    (out,) = check_outputs((args.output, SUFFIXES, "-o"))
    stim_vars: Any = None
    resp_vars: Any = None
    snames, rnames = _split(args.stimuli), _split(args.responses)
    if args.task is not None:
        stim_vars, resp_vars = task_variables(args.task)
        by_name = {v.name: v for v in stim_vars + resp_vars}
        snames = snames or [v.name for v in stim_vars]
        rnames = rnames or [v.name for v in resp_vars]
        stim_vars = [by_name.get(n, n) for n in snames]
        resp_vars = [by_name.get(n, n) for n in rnames]
    if not snames or not rnames:
        raise ValueError("learn: expected --stimuli and --responses (comma-separated column "
                         "names) or --task, but got neither")
    with reading(args.demos):
        X, Y, snames_t, rnames_t = load_demonstrations(args.demos, snames, rnames)
    learner = SkillLearner(
        n_stimulus_terms=args.terms, n_response_terms=args.response_terms, and_op=args.and_op,
        method=args.method, epochs=args.epochs, random_state=args.seed, name=args.name,
        progress=not args.no_progress,
    )
    learner.fit(X, Y, stimuli=stim_vars or list(snames_t), responses=resp_vars or list(rnames_t))
    path = save_checked(learner.skill_, out)
    errs = ", ".join(
        f"{v.name} {r:.4g}{(' ' + v.unit) if v.unit else ''} ({100 * r / v.span:.2f}% of range)"
        for v, r in zip(learner.skill_.responses, learner.rmse_, strict=True)
    )
    print(f"learned {learner.skill_.n_srus} SRUs (of {learner.n_candidate_rules_} candidates) from "
          f"{X.shape[0]} samples in {learner.fit_time_:.1f} s; RMSE {errs}; wrote {path}")
    return 0


def register(subparsers: Any) -> None:
    """Add ``learn`` to the ``fuzzy-skills`` parser."""
    p = subparsers.add_parser(
        "learn", help="learn a skill from demonstrations (FALCON hybrid learning)",
        description="Learn a skill from demonstrations (CSV with a header, or NPZ of columns) "
                    "with FALCON's hybrid learning, and write it (.rules, .json, .fll, .fcl, "
                    ".tex).")
    p.add_argument("demos", metavar="DEMOS", help="a .csv (with a header) or .npz file")
    p.add_argument("--stimuli", metavar="A,B,...", default=None,
                   help="comma-separated stimulus columns, in order")
    p.add_argument("--responses", metavar="X,Y,...", default=None,
                   help="comma-separated response columns, in order")
    p.add_argument("--task", choices=sorted(TASKS), default=None,
                   help="take the variables (ranges, units, labels) from this task's environment")
    p.add_argument("-o", "--output", metavar="FILE", required=True,
                   help="where to write the skill (format by suffix)")
    p.add_argument("--terms", type=positive_int, default=5,
                   help="fuzzy terms per stimulus (default 5)")
    p.add_argument("--response-terms", type=positive_int, default=10,
                   help="fuzzy terms per response (default 10)")
    p.add_argument("--and", dest="and_op", choices=("min", "product"), default="min",
                   help="layer-3 AND (default min)")
    p.add_argument("--method", choices=("backprop", "lbfgs"), default="backprop",
                   help="phase-2 optimiser (default backprop)")
    p.add_argument("--epochs", type=count, default=100,
                   help="maximum epochs of phase 2 (default 100)")
    p.add_argument("--seed", type=seed, default=0, help="random seed (default 0)")
    p.add_argument("--name", default="learned", help="name of the learned skill")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_learn)
