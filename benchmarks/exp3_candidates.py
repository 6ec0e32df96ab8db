"""Which of S6's candidates, run from a pose of experiment 3's hallway, let a learned skill
take the robot on: for each candidate, its outcome and where the robot stopped.

Each run resets experiment 3's obstacle hallway (``WORLD``, a JSON object of
:class:`robot.experiments.params.ObstacleEnvParams`) at ``--pose X,Y,THETA`` at rest, takes
the candidate's crisp action for ``--steps K`` control steps, then the skill named by
``--then`` (``hallway`` or ``circle``, from ``--hallway FILE`` / ``--circle FILE``, default
the shipped examples) greedily until the episode ends (at most ``--max-steps``).  One line
per ``K``: ``a:O@X`` for each candidate ``a`` (``O`` the outcome's first letter: ``s``
success, ``f`` failure, ``t`` timeout; ``X`` the robot's x in metres at the end).  It shows
whether the singular states of a run have an escape at all (docs/readings/synthesis.md
section 13).  Run::

    PYTHONPATH=. /work/venv/bin/python benchmarks/exp3_candidates.py \\
        --hallway DIR/experiment3/hallway.rules --circle DIR/experiment3/circle.rules \\
        --pose 8.0,0,0 --steps 5,10,20 '{"width": 2.5, "obstacle_y": -0.4}'
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from planner.binding import episode_outcome
from planner.sos import SOSMachine, SOSParams
from robot.experiments.experiment3 import STATE_GRID, obstacle_env, skill_files
from rulebase import SkillGraph


def _floats(text: str, n: int | None = None) -> list[float]:
    try:
        out = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, but got "
                                         f"{text!r}") from None
    if n is not None and len(out) != n:
        raise argparse.ArgumentTypeError(f"expected {n} numbers, but got {text!r}")
    return out


def candidate_runs(world: dict, hallway, circle, pose, steps: int, then: str,
                   max_steps: int = 1500, seed: int = 0) -> list[tuple[str, float]]:
    """``(outcome, x at the end)`` for each candidate run ``steps`` steps from ``pose``,
    then skill ``then`` greedily."""
    env = obstacle_env(**world)
    try:
        mach = SOSMachine(SkillGraph.from_skills(hallway, circle), env, None,
                          SOSParams(state_grid=STATE_GRID, applicable_firing=None))
        m = mach.option_names.index(then)
        out = []
        for a in range(mach.centres.shape[0]):
            obs, _ = env.reset(seed=seed, options={"start_pose": tuple(pose)})
            outcome, n = "timeout", 0
            while n < max_steps:
                x, _, _ = mach.observe(obs)
                y = mach.crisp_action(a) if n < steps else mach.skill_action(m, x)
                obs, _, terminated, truncated, info = env.step(y.astype(mach.dtype))
                n += 1
                if terminated or truncated:
                    outcome = episode_outcome(bool(terminated), info)
                    break
            out.append((outcome, float(env.unwrapped.pose[0])))
        return out
    finally:
        env.close()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("world", type=json.loads)
    p.add_argument("--hallway", type=Path, default=None)
    p.add_argument("--circle", type=Path, default=None)
    p.add_argument("--pose", type=lambda t: _floats(t, 3), required=True)
    p.add_argument("--steps", type=lambda t: [int(v) for v in _floats(t)], default=[5])
    p.add_argument("--then", choices=("hallway", "circle"), default="hallway")
    p.add_argument("--max-steps", type=int, default=1500)
    args = p.parse_args(argv)
    hallway, circle = skill_files(args.hallway, args.circle)
    print(json.dumps(args.world), f"pose {args.pose}, then {args.then}")
    for k in args.steps:
        runs = candidate_runs(args.world, hallway, circle, args.pose, k, args.then,
                              args.max_steps)
        print(f"  {k:3d} steps: " + " ".join(f"{a}:{o[0]}@{x:.1f}"
                                             for a, (o, x) in enumerate(runs)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
