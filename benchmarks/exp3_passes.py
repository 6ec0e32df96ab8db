"""Experiment 3: the policy of each pass of one test, before and after that pass's updates.

Runs test ``--test K`` of experiment 3's full configuration at ``--seed S`` on the hallway
skill of ``--hallway FILE`` and the circle skill of ``--circle FILE`` (default: the shipped
examples), with :func:`robot.experiments.experiment3.default_sos_params` changed by
``--params`` (a JSON object of :class:`planner.sos.SOSParams` fields) and :class:`Exp3Config`
by ``--config``.  For every trial ``T`` that passed from the environment's start, the test
is run again to trial ``T`` (the same seed, so the same trials) and its synthesized skill,
read back from its text form, is run greedily with the values at the end of trial ``T``
(``final``) and with those trial ``T`` started with (``pass``), from experiment 3's
evaluation seed and the 10 other reset seeds of ``benchmarks/exp3_greedy.py`` (the first
``--others N``).  One line per pass and values: the trial, the values, the outcome from the
evaluation seed and from the others (first letters).  Run::

    PYTHONPATH=$PWD /work/venv/bin/python benchmarks/exp3_passes.py --seed 1 --test 3 \\
        --hallway benchmarks/data/full_runs/seed_1/hallway.rules \\
        --circle benchmarks/data/full_runs/seed_1/circle.rules

docs/readings/synthesis.md section 16 gives what it measured.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from exp3_greedy import greedy_run, other_seeds

from planner.composite import CompositeSkill
from planner.sos import SOSResult, synthesize
from robot.experiments import experiment3 as e3


def pass_lines(c: e3.Exp3Config, hallway, circle, *, seed: int, test: int,
               others: int = 10) -> list[str]:
    """The lines of test ``test`` at ``seed`` (see the module's docstring)."""
    s_eval = int(e3.stage_seeds(seed)[1])
    others = other_seeds()[:others]
    ts = e3.sos_test_seeds(replace(c, n_tests=max(c.n_tests, test + 1)), seed)[test]

    def upto(trials: int) -> SOSResult:
        env = e3.obstacle_env(**c.obstacle_env)
        try:
            return synthesize([hallway, circle], env, seed=ts,
                              **{**e3.sos_kwargs(c), "max_trials": trials})
        finally:
            env.close()

    full = upto(c.max_trials)
    passes = [t for t, o in enumerate(full.outcomes, 1)
              if o == "success" and t not in full.restarted]
    lines = [f"seed {seed}, test {test}: passes from the start {passes}, "
             f"checks {[list(x) for x in full.confirmations]}"]
    for t in passes:
        r = full if t == full.trials else upto(t)  # a test that stopped at this pass
        for values in ("final", "pass"):
            comp = CompositeSkill.from_text(CompositeSkill.from_result(r, "p", values).to_text())
            outs = [greedy_run(comp, c, s)["o"] for s in (s_eval, *others)]
            lines.append(f"{t:4d} {values:5s} {outs[0]} {''.join(outs[1:])}")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--test", type=int, default=0)
    ap.add_argument("--others", type=int, choices=range(11), default=10, metavar="0-10",
                    help="how many of the 10 other reset seeds")
    ap.add_argument("--params", default="{}", help="SOSParams changes (JSON)")
    ap.add_argument("--config", default="{}", help="Exp3Config changes (JSON)")
    ap.add_argument("--hallway", type=Path, default=None, help="hallway skill file")
    ap.add_argument("--circle", type=Path, default=None, help="circle skill file")
    a = ap.parse_args(argv)
    if a.test < 0:
        ap.error(f"--test: expected a test index >= 0, but got {a.test}")
    c = e3.Exp3Config(**json.loads(a.config))
    c = replace(c, sos_params=replace(c.sos_params, **json.loads(a.params)))
    hallway, circle = e3.skill_files(a.hallway, a.circle)
    for line in pass_lines(c, hallway, circle, seed=a.seed, test=a.test, others=a.others):
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
