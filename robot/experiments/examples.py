"""The shipped example skills of experiment 3's inputs (``rulebase/examples/``), made from a
seed: experiment 1's refined 8-SRU hallway skill (its final skill,
:func:`robot.experiments.experiment1.final_skill`) and experiment 2's refined 8-SRU circle
skill (the tuned skill of its circle's first successful refinement test).

Experiment 3 runs on them when it runs without experiments 1 and 2
(:func:`robot.experiments.experiment3.example_skills`; docs/readings/experiment3.md, "The
paper's inputs").  The shipped ones were made, and are remade, with::

    python -m robot.experiments.examples --seed 0 --quick --out rulebase/examples

(``--quick``: experiments 1 and 2 on their quick settings, without it their full ones;
``--workers N``: where their tests run, which does not change the skills).  A slow test
checks that the shipped files are what this command makes.  ``--refine-params default``
makes experiment 1 refine with ``RefineParams()`` instead of its own set
(``experiment1.default_refine_params()``; experiment 2 refines with ``RefineParams()``
either way), to make the skills experiment 3's world is checked on
(docs/readings/experiment3.md, "A world for any hallway skill"); the shipped files are not
made so.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
from dataclasses import replace
from pathlib import Path

from planner import RefineParams
from rulebase import Skill
from rulebase.files import write_text
from rulebase.formats import rules

from . import experiment1, experiment2
from .experiment3 import EXAMPLE_SKILLS, paper_skills

__all__ = ["REFINE_CHOICES", "example_texts", "main", "paper_inputs", "write_examples"]

#: What ``refine`` may name: experiment 1's own refinement set, or ``RefineParams()``.
REFINE_CHOICES = ("own", "default")


def paper_inputs(seed: int = 0, *, quick: bool = False,
                 executor: cf.Executor | None = None,
                 refine: str = "own") -> tuple[Skill, Skill]:
    """Experiment 1's final 8-SRU hallway skill and experiment 2's refined circle skill
    (named as :func:`robot.experiments.experiment3.paper_skills` names them), from runs of
    both at ``seed`` (their full settings, or ``quick()``'s), experiment 1 refined with its
    own set (``refine="own"``) or with ``RefineParams()`` (``"default"``).

    Raises
    ------
    ValueError
        If ``refine`` is not one of :data:`REFINE_CHOICES`.
    RuntimeError
        If experiment 1 has no final skill (no refinement test of its 8 SRUs succeeded).
    """
    if refine not in REFINE_CHOICES:
        raise ValueError(f"refine: expected one of {REFINE_CHOICES}, but got {refine!r}")
    c1 = experiment1.Exp1Config.quick() if quick else experiment1.Exp1Config()
    c2 = experiment2.Exp2Config.quick() if quick else experiment2.Exp2Config()
    if refine == "default":
        c1 = replace(c1, refine_params=RefineParams())
    r1 = experiment1.run(c1, seed=seed, executor=executor)
    if r1.final_skill is None:
        raise RuntimeError(f"experiment 1 at seed {seed}: expected a final 8-SRU skill, but "
                           "no refinement test of its 8 SRUs succeeded")
    r2 = experiment2.run(c2, seed=seed, executor=executor)
    return paper_skills(r1.final_skill, r2.tasks["circle"].refined)


def example_texts(hallway: Skill, circle: Skill, *, seed: int, quick: bool,
                  refine: str = "own") -> dict[str, str]:
    """The example files' texts (file stem -> text): each skill's rule text below a comment
    header that says what it is, the command that made it and the run a test checks it on
    (the ``# run:`` line)."""
    made = (f"`python -m robot.experiments.examples --seed {seed}"
            f"{' --quick' if quick else ''}"
            f"{' --refine-params default' if refine == 'default' else ''}"
            " --out rulebase/examples`")
    settings = "quick settings" if quick else "full settings"
    heads = {
        "hallway": [
            f"# Experiment 3's hallway-passing skill: experiment 1's refined {hallway.n_srus} "
            "SRUs (its final skill), learned in experiment 1's straight hallway,",
            "# which has no turn at the end: the skill has never learned the right turn.",
            f"# Made by {made} (experiments 1 and 2 at seed {seed}, {settings}).",
            "# run: fuzzy-skills simulate FILE --straight --start-angle 30",
        ],
        "circle": [
            f"# Experiment 3's circle-traveling skill: experiment 2's refined {circle.n_srus} "
            "SRUs, learned keeping 0.8 m from the edge of a circle of radius 1 m.",
            f"# Made by {made} (experiments 1 and 2 at seed {seed}, {settings}).",
            "# run: fuzzy-skills simulate FILE --task circle",
        ],
    }
    skills = {"hallway": hallway, "circle": circle}
    return {EXAMPLE_SKILLS[k]: "\n".join(heads[k]) + "\n\n" + rules.dumps(skills[k])
            for k in ("hallway", "circle")}


def write_examples(out: Path, *, seed: int = 0, quick: bool = False,
                   executor: cf.Executor | None = None, refine: str = "own") -> list[Path]:
    """Run experiments 1 and 2 at ``seed`` (refined as ``refine`` says, see
    :func:`paper_inputs`) and write the two example files into ``out`` (each whole: a
    temporary file, then renamed)."""
    hallway, circle = paper_inputs(seed, quick=quick, executor=executor, refine=refine)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    texts = example_texts(hallway, circle, seed=seed, quick=quick, refine=refine)
    return [write_text(out / f"{stem}.rules", text) for stem, text in texts.items()]


def main(argv: list[str] | None = None) -> int:
    """``python -m robot.experiments.examples [--seed N] [--quick] [--workers N]
    [--refine-params own|default] --out DIR``."""
    from planner import make_executor

    p = argparse.ArgumentParser(prog="python -m robot.experiments.examples",
                                description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quick", action="store_true")
    p.add_argument("--workers", type=int, default=None)
    p.add_argument("--refine-params", choices=REFINE_CHOICES, default="own",
                   help="experiment 1's own refinement set (the shipped files) or "
                        "RefineParams()")
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args(argv)
    ex = make_executor(args.workers, None)
    try:
        for path in write_examples(args.out, seed=args.seed, quick=args.quick, executor=ex,
                                   refine=args.refine_params):
            print(path)
    finally:
        ex.shutdown(wait=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
