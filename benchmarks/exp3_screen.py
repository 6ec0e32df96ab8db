"""A screen of experiment 3 (SOS) in one world on given skills: passes, trials, singular
states, new SRUs and where, greedy passes of the saved synthesized skills.

Runs :func:`robot.experiments.experiment3.run` with ``Exp3Config(n_tests=N,
obstacle_env=ObstacleEnvParams(**world))`` (every other field the default unless
``--config`` names it) on the hallway
skill of ``--hallway FILE`` (default: the shipped example) and the circle skill of
``--circle FILE`` (default: the shipped example), with ``--sos JSON`` fields of
:func:`~robot.experiments.experiment3.default_sos_params` and ``--config JSON`` fields of
:class:`Exp3Config` replaced, and prints one line of
figures; ``--json FILE`` also writes them with each test's row
(docs/readings/experiment3.md, "A world for any hallway skill").  Run::

    PYTHONPATH=. /work/venv/bin/python benchmarks/exp3_screen.py --tests 6 --seed 0 \\
        --hallway DIR/experiment3_hallway.rules '{"width": 2.5, "obstacle_y": -0.4}'
"""

from __future__ import annotations

import argparse
import collections
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from robot.experiments import experiment3
from robot.experiments.experiment3 import Exp3Config, default_sos_params, skill_files
from robot.experiments.params import ObstacleEnvParams
from rulebase.files import write_text


def screen(world: dict, hallway, circle, *, tests: int, seed: int, sos: dict | None = None,
           config: dict | None = None) -> dict:
    """The figures of ``tests`` SOS tests at ``seed`` in ``world`` on the two skills, with
    the ``sos`` fields of the default SOS parameters and the ``config`` fields of
    :class:`Exp3Config` replaced."""
    exp3 = replace(Exp3Config(n_tests=tests, obstacle_env=ObstacleEnvParams(**world),
                              sos_params=replace(default_sos_params(), **(sos or {}))),
                   **(config or {}))
    t0, c0 = time.perf_counter(), time.process_time()
    result = experiment3.run(exp3, seed=seed, skills=(hallway, circle),
                             skills_source="given")
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    firsts = [r.first_success for r in result.tests if r.success]
    cells = collections.Counter()
    new_cells = collections.Counter()
    for r in result.tests:
        cells.update(r.states[s] for s in r.singular_states)
        new_cells.update(r.states[s] for s in r.new_states)
    greedy = [run for _, run in result.composite_runs]
    by_30 = sum(bool(r.new_sru_trials) and min(r.new_sru_trials) <= 30 for r in result.tests)
    passing = [g for g in greedy if g["outcome"] == "success"]
    return {
        "world": world, "sos": sos or {}, "config": config or {}, "tests": tests, "seed": seed,
        "passes": len(firsts),
        "trials_mean": float(np.mean(firsts)) if firsts else None,
        "trials_var": float(np.var(firsts)) if firsts else None,
        "trials_run": [len(r.outcomes) for r in result.tests],
        "first_success": [r.first_success for r in result.tests],
        "singular_tests": sum(bool(r.singular_states) for r in result.tests),
        "singular_trials": [list(r.singular_trials) for r in result.tests],
        "singular_cells": dict(cells),
        "new_sru_tests": sum(bool(r.new_states) for r in result.tests),
        "new_sru_trials": [list(r.new_sru_trials) for r in result.tests],
        "new_sru_cells": dict(new_cells),
        "new_sru_tests_by_30": by_30,
        "greedy_passes": len(passing), "greedy_of": len(greedy),
        "greedy_switches": [g["switches"] for g in passing],
        "greedy_sequences": [g["sequence"] for g in greedy],
        "greedy_failed_tests": [i for i, g in result.composite_runs
                                if g["outcome"] != "success"],
        "wall_s": round(wall, 1), "cpu_s": round(cpu, 1),
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("world", type=json.loads)
    p.add_argument("--hallway", type=Path, default=None)
    p.add_argument("--circle", type=Path, default=None)
    p.add_argument("--tests", type=int, default=6)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--sos", type=json.loads, default=None)
    p.add_argument("--config", type=json.loads, default=None,
                   help="Exp3Config fields to replace (JSON), e.g. '{\"passes_to_stop\": 1}'")
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args(argv)
    hallway, circle = skill_files(args.hallway, args.circle)
    f = screen(args.world, hallway, circle, tests=args.tests, seed=args.seed, sos=args.sos,
               config=args.config)
    print(json.dumps(args.world), json.dumps(args.sos or {}), json.dumps(args.config or {}),
          f"hallway={args.hallway or 'example'}")
    print(f"  passes {f['passes']} of {f['tests']}, trials {f['trials_mean']} "
          f"(var {f['trials_var']}), first passes {f['first_success']}, run {f['trials_run']}; "
          f"singular states in {f['singular_tests']} tests {f['singular_cells']} "
          f"(trials {f['singular_trials']}); new SRUs in {f['new_sru_tests']} tests "
          f"({f['new_sru_tests_by_30']} by trial 30) {f['new_sru_cells']} (trials "
          f"{f['new_sru_trials']}); greedy {f['greedy_passes']} of {f['greedy_of']} "
          f"(failed: tests {f['greedy_failed_tests']}), switches {f['greedy_switches']}; "
          f"{f['wall_s']} s wall, {f['cpu_s']} s CPU", flush=True)
    if args.json is not None:
        write_text(args.json, json.dumps(f, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
