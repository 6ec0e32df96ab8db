"""Simulation commands: ``demo``, ``simulate``, ``mcap-recover``, ``mcap-info``.

- ``fuzzy-skills demo --task hallway --seconds 120 -o demos.csv`` records a demonstrator's
  stimuli and responses at 10 Hz (CSV with a header of column names, or ``.npz``).
- ``fuzzy-skills simulate SKILL.rules --task hallway --start-angle 30 --mcap run.mcap
  --png run.png`` runs a skill as the controller and reports the outcome.
- ``fuzzy-skills mcap-recover BROKEN OUT`` rewrites a killed run's MCAP file into a valid one.
- ``fuzzy-skills mcap-info FILE`` prints topics, schemas and message counts.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

__all__ = ["TASK_CHOICES", "register"]

TASK_CHOICES = ("hallway", "circle", "ellipse", "hallway-obstacle", "obstacle")


def _write_columns(path: Path, X: Any, Y: Any, names: tuple[str, ...]) -> None:
    import numpy as np

    data = np.hstack([X, Y])
    suffix = path.suffix.lower()
    if suffix == ".npz":
        np.savez(path, **{n: data[:, i] for i, n in enumerate(names)})
    elif suffix == ".csv":
        with open(path, "w", encoding="utf-8", newline="") as f:
            f.write(",".join(names) + "\n")
            for row in data:
                f.write(",".join(repr(float(v)) for v in row) + "\n")
    else:
        raise ValueError(f"-o: expected a .csv or .npz file name, but got {str(path)!r}")


def _demo(args: argparse.Namespace) -> int:
    from ..demonstrators import record_demonstrations

    angles = (
        None
        if args.start_angles is None
        else tuple(float(a) for a in args.start_angles.split(",") if a.strip())
    )
    env_kwargs = {"scale": args.scale} if args.scale is not None else {}
    env_kwargs.update(_straight(args))
    X, Y, names = record_demonstrations(
        args.task, seconds=args.seconds, seed=args.seed, start_angles=angles, env_kwargs=env_kwargs
    )
    out = Path(args.output)
    _write_columns(out, X, Y, names)
    print(
        f"wrote {X.shape[0]} samples ({X.shape[0] / 10:.1f} s at 10 Hz) of "
        f"{', '.join(names)} to {out}"
    )
    return 0


def _straight(args: argparse.Namespace) -> dict[str, Any]:
    """``--straight``: experiment 1's hallway (:data:`robot.experiment1.HALLWAY_WORLD`):
    without the right turn at the end, and turning back is a failure."""
    if not args.straight:
        return {}
    if args.task != "hallway":
        raise ValueError(f"--straight: expected --task hallway, but got {args.task!r}")
    from ..experiment1 import HALLWAY_WORLD

    return dict(HALLWAY_WORLD)


def _simulate(args: argparse.Namespace) -> int:
    from rulebase.io import load_skill

    from ..envs import make_env
    from ..mcap_log import McapLogger
    from ..simulate import run_episode

    skill = load_skill(args.skill)
    kwargs: dict[str, Any] = {}
    if args.scale is not None:
        if args.task not in ("circle", "ellipse"):
            raise ValueError(f"--scale: expected --task circle or ellipse, but got {args.task!r}")
        kwargs["scale"] = args.scale
    if args.seconds is not None:
        kwargs["time_limit"] = args.seconds
    kwargs.update(_straight(args))
    env = make_env(args.task, **kwargs)
    options = {"start_angle_deg": args.start_angle}
    if args.mcap:
        with McapLogger(args.mcap) as log:
            result = run_episode(skill, env, seed=args.seed, options=options, logger=log)
    else:
        result = run_episode(skill, env, seed=args.seed, options=options)
    if args.png:
        from ..plotting import plot_trajectories

        outcome = "success" if result.success else ("failure" if result.failure else "truncated")
        plot_trajectories(
            env.world,
            result.trajectory,
            args.png,
            title=f"{skill.name} on {args.task}, start {args.start_angle:g} deg: "
            f"{outcome} ({result.reason})",
        )
    summary = {
        "skill": skill.name,
        "task": args.task,
        "start_angle_deg": args.start_angle,
        "success": result.success,
        "failure": result.failure,
        "reason": result.reason,
        "steps": result.steps,
        "time": round(result.time, 3),
        "progress": round(result.progress, 3),
        "zigzag": round(result.zigzag, 4),
    }
    print(
        json.dumps(summary)
        if args.json
        else f"{skill.name} on {args.task} from {args.start_angle:g} deg: "
        f"{'success' if result.success else 'failure' if result.failure else 'truncated'} "
        f"({result.reason}) after {result.time:.1f} s, zig-zag {result.zigzag:.3f} reversals/m"
    )
    return 0 if result.success else 1


def _recover(args: argparse.Namespace) -> int:
    from ..mcap_log import recover, summarise

    n = recover(args.broken, args.out)
    before = summarise(args.broken)
    print(
        f"recovered {n} messages from {args.broken} "
        f"({'complete' if before.complete else 'incomplete'}) into {args.out}"
    )
    return 0


def _info(args: argparse.Namespace) -> int:
    from ..mcap_log import summarise

    s = summarise(args.file)
    if args.json:
        print(
            json.dumps(
                {
                    "complete": s.complete,
                    "message_count": s.message_count,
                    "channel_counts": s.channel_counts,
                    "schemas": s.schemas,
                    "start_time": s.start_time,
                    "end_time": s.end_time,
                },
                sort_keys=True,
            )
        )
    else:
        print(f"{args.file}: {s}")
    return 0


def register(subparsers: Any) -> None:
    """Add ``demo``, ``simulate``, ``mcap-recover`` and ``mcap-info``."""
    p = subparsers.add_parser("demo", help="record a demonstrator's stimuli and responses (10 Hz)")
    p.add_argument("--task", choices=("hallway", "circle", "ellipse"), default="hallway")
    p.add_argument("--seconds", type=float, default=120.0, help="demonstration time (s)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--start-angles",
        default=None,
        help="comma-separated start angles in degrees (default: the task's set)",
    )
    p.add_argument("--scale", type=float, default=None, help="obstacle scale (circle, ellipse)")
    p.add_argument("--straight", action="store_true",
                   help="experiment 1's hallway: no right turn at the end, turning back fails")
    p.add_argument("-o", "--output", required=True, help="output .csv or .npz")
    p.set_defaults(func=_demo)

    p = subparsers.add_parser("simulate", help="run a skill as the controller of a task")
    p.add_argument("skill", help="a skill file (.rules, .json, .fll)")
    p.add_argument("--task", choices=TASK_CHOICES, default="hallway")
    p.add_argument(
        "--start-angle",
        type=float,
        default=0.0,
        help="initial orientation in degrees (relative to the hallway or the edge)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scale", type=float, default=None, help="obstacle scale (circle, ellipse)")
    p.add_argument("--seconds", type=float, default=None, help="time limit (s)")
    p.add_argument("--straight", action="store_true",
                   help="experiment 1's hallway: no right turn at the end, turning back fails")
    p.add_argument("--mcap", default=None, help="write the run to this MCAP file")
    p.add_argument("--png", default=None, help="draw the trajectory over the map")
    p.add_argument("--json", action="store_true", help="print the outcome as JSON")
    p.set_defaults(func=_simulate)

    p = subparsers.add_parser(
        "mcap-recover", help="rewrite a killed run's MCAP file into a valid one"
    )
    p.add_argument("broken")
    p.add_argument("out")
    p.set_defaults(func=_recover)

    p = subparsers.add_parser(
        "mcap-info", help="topics, schemas and message counts of an MCAP file"
    )
    p.add_argument("file")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_info)
