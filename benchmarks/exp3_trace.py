"""One test of experiment 3 (SOS) trial by trial: how each trial ended, where, and the state
its failure was charged to.

Runs test ``--test K`` of :func:`robot.experiments.experiment3.run` at ``--seed S`` (the same
test seed, skills, world and parameters, so its trials are that test's) on the hallway skill
of ``--hallway FILE`` and the circle skill of ``--circle FILE`` (default: the shipped
examples), with ``--sos JSON`` fields of
:func:`~robot.experiments.experiment3.default_sos_params` replaced.  One line per trial: the
trial, ``s_new`` if it started in a singular state (S7), its outcome and control steps, the
robot's pose at its end ``(x, y, theta)``, the state its failure was charged to
(:attr:`planner.sos.SOSResult.charged_states`) and the options it ran; then the singular
states and the new SRUs with their trials (docs/readings/synthesis.md section 14).  Run::

    PYTHONPATH=. /work/venv/bin/python benchmarks/exp3_trace.py --seed 1 --test 1 \\
        --hallway RUN/experiment3/hallway.rules --circle RUN/experiment3/circle.rules \\
        '{"width": 2.5, "obstacle_y": -0.4}'
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

from planner.sos import SOSResult, synthesize
from robot.experiments.experiment3 import (
    Exp3Config,
    default_sos_params,
    obstacle_env,
    skill_files,
    sos_kwargs,
    sos_test_seeds,
)
from robot.experiments.params import ObstacleEnvParams


def trace(world: dict, hallway, circle, *, seed: int, test: int, sos: dict | None = None
          ) -> tuple[list[str], SOSResult]:
    """The lines of test ``test`` at ``seed`` in ``world``, and its :class:`SOSResult`."""
    config = Exp3Config(n_tests=test + 1, obstacle_env=ObstacleEnvParams(**world),
                        sos_params=replace(default_sos_params(), **(sos or {})))
    env = obstacle_env(**config.obstacle_env)
    ends: list[tuple[float, ...]] = []
    try:
        result = synthesize(
            [hallway, circle], env, seed=sos_test_seeds(config, seed)[test],
            callback=lambda *_: ends.append(tuple(env.unwrapped.pose)), **sos_kwargs(config))
    finally:
        env.close()
    restarted = set(result.restarted)
    lines = []
    for t, (outcome, n, seq, pose, cs) in enumerate(zip(
            result.outcomes, result.steps, result.sequences, ends, result.charged_states,
            strict=True), 1):
        start = "s_new" if t in restarted else "start"
        where = "-" if cs is None else result.states[cs]
        lines.append(f"{t:4d} {start:5s} {outcome:8s} {n:5d} "
                     f"({pose[0]:6.2f}, {pose[1]:5.2f}, {pose[2]:5.2f}) {where:18s} "
                     + " ".join(seq))
    lines.append("singular: " + ", ".join(f"{result.states[s]} at {t}" for s, t in
                                          zip(result.singular_states,
                                              result.singular_trials, strict=True)))
    lines.append("new SRUs: " + ", ".join(
        f"{result.states[s]} at {t} (candidate {a}: {result.candidates[a].tolist()})"
        for s, t, a in zip(result.new_states, result.new_sru_trials, result.new_actions,
                           strict=True)))
    return lines, result


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("world", type=json.loads)
    p.add_argument("--hallway", type=Path, default=None)
    p.add_argument("--circle", type=Path, default=None)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--test", type=int, default=0)
    p.add_argument("--sos", type=json.loads, default=None)
    args = p.parse_args(argv)
    if args.test < 0:
        p.error(f"--test: expected a test index >= 0, but got {args.test}")
    hallway, circle = skill_files(args.hallway, args.circle)
    lines, _ = trace(args.world, hallway, circle, seed=args.seed, test=args.test,
                     sos=args.sos)
    print(json.dumps(args.world), json.dumps(args.sos or {}), f"seed {args.seed}, "
          f"test {args.test}")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
