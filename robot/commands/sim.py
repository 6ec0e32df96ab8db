"""Simulation commands: ``demo``, ``simulate``, ``mcap-recover``, ``mcap-info``.

- ``fuzzy-skills demo --task hallway --seconds 120 -o demos.csv`` records a demonstrator's
  stimuli and responses at 10 Hz (CSV with a header of column names, or ``.npz``).
- ``fuzzy-skills simulate SKILL.rules --task hallway --start-angle 30 --mcap run.mcap
  --png run.png`` runs a skill as the controller and reports the outcome.
- ``--rosbag DIR`` (``demo``, ``simulate``) also writes the run as a ROS 2 bag (MCAP
  storage; :mod:`robot.bags`), written whole or not at all.
- ``fuzzy-skills mcap-recover BROKEN OUT`` rewrites a killed run's MCAP file into a valid one.
- ``fuzzy-skills mcap-info FILE`` prints topics, schemas and message counts.
"""

from __future__ import annotations

import argparse
import contextlib
import json
from pathlib import Path
from typing import Any

from ..world import HEADING_AXES
from ._args import (
    angle_list,
    check_outputs,
    degrees,
    finite_float,
    load_skill,
    positive_float,
    seed,
)

__all__ = ["DEMO_SUFFIXES", "TASK_CHOICES", "register", "write_columns"]

TASK_CHOICES = ("hallway", "circle", "ellipse", "hallway-obstacle", "obstacle")
DEMO_SUFFIXES = (".csv", ".npz")


def write_columns(path: Path, X: Any, Y: Any, names: tuple[str, ...]) -> None:
    """Write the columns to ``path`` (.csv with a header, or .npz) whole or not at all."""
    import numpy as np

    from rulebase.files import atomic_path, atomic_write

    data = np.hstack([X, Y])
    suffix = path.suffix.lower()
    if suffix == ".npz":
        with atomic_path(path) as tmp:
            np.savez(tmp, **{n: data[:, i] for i, n in enumerate(names)})
    elif suffix == ".csv":
        with atomic_write(path, "w", newline="") as f:
            f.write(",".join(names) + "\n")
            for row in data:
                f.write(",".join(repr(float(v)) for v in row) + "\n")
    else:
        raise ValueError(f"-o: expected a .csv or .npz file name, but got {str(path)!r}")


def _demo(args: argparse.Namespace) -> int:
    from ..demonstrators import record_demonstrations

    (out,) = check_outputs((args.output, DEMO_SUFFIXES, "-o"))
    bag = _check_rosbag(args, out)
    env_kwargs = {"scale": _scale(args)} if args.scale is not None else {}
    env_kwargs.update(_straight(args))
    with _rosbag_logger(bag) as log:
        try:
            X, Y, names = record_demonstrations(
                args.task, seconds=args.seconds, seed=args.seed, start_angles=args.start_angles,
                env_kwargs=env_kwargs, logger=log,
            )
        except RuntimeError as exc:  # the demonstrator failed every episode
            raise ValueError(f"{exc}; expected --start-angles (and --scale) the demonstrator "
                             "can drive from") from None
        write_columns(out, X, Y, names)
    print(
        f"wrote {X.shape[0]} samples ({X.shape[0] / 10:.1f} s at 10 Hz) of "
        f"{', '.join(names)} to {out}"
    )
    if bag is not None:
        print(f"wrote the demonstrations as a ROS 2 bag (MCAP) to {bag}")
    return 0


def _check_rosbag(args: argparse.Namespace, *others: Path | None) -> Path | None:
    """``--rosbag DIR``: a new bag folder, checked before any work (no other output's name)."""
    if args.rosbag is None:
        return None
    from ..bags import check_bag_output

    bag = check_bag_output(args.rosbag, "mcap", "--rosbag")
    for o in others:
        if o is not None and o.resolve() == bag.resolve():
            raise ValueError(f"--rosbag: expected a folder other than the command's other "
                             f"outputs, but got {str(bag)!r}")
    return bag


@contextlib.contextmanager
def _rosbag_logger(bag: Path | None) -> Any:
    """A :class:`robot.bags.RosbagLogger` for ``bag`` (None: no logger); the bag is moved
    into place when the block ends normally and not written at all when it raises."""
    if bag is None:
        yield None
        return
    from ..bags import RosbagLogger

    with RosbagLogger(bag, storage="mcap") as log:
        yield log


def _scale(args: argparse.Namespace) -> float:
    if args.task not in ("circle", "ellipse"):
        raise ValueError(f"--scale: expected --task circle or ellipse, but got {args.task!r}")
    return float(args.scale)


def _straight(args: argparse.Namespace) -> dict[str, Any]:
    """``--straight``: experiment 1's hallway (:data:`robot.envs.HALLWAY_WORLD`):
    without the right turn at the end, and turning back is a failure."""
    if not args.straight:
        return {}
    if args.task != "hallway":
        raise ValueError(f"--straight: expected --task hallway, but got {args.task!r}")
    from ..envs import HALLWAY_WORLD

    return dict(HALLWAY_WORLD)


def _hallway_only(args: argparse.Namespace, flag: str) -> None:
    """Refuse ``flag`` on a task without a hallway."""
    if args.task not in ("hallway", "hallway-obstacle", "obstacle"):
        raise ValueError(f"{flag}: expected --task hallway, hallway-obstacle or obstacle, "
                         f"but got {args.task!r}")


def _width(args: argparse.Namespace) -> dict[str, Any]:
    """``--width``: the hallway's width (m) of a hallway task (experiment 3's is 2 m)."""
    if args.width is None:
        return {}
    _hallway_only(args, "--width")
    return {"width": float(args.width)}


def _obstacle_y(args: argparse.Namespace) -> dict[str, Any]:
    """``--obstacle-y``: the obstacle's offset (m) from the hallway's centre line, +y to the
    left (the obstacle task; experiment 3's is -0.55)."""
    if args.obstacle_y is None:
        return {}
    if args.task not in ("hallway-obstacle", "obstacle"):
        raise ValueError(f"--obstacle-y: expected --task hallway-obstacle or obstacle, "
                         f"but got {args.task!r}")
    return {"obstacle_y": float(args.obstacle_y)}


def _heading_axis(args: argparse.Namespace) -> dict[str, Any]:
    """``--heading-axis``: what a hallway task's heading stimulus is relative to
    (:attr:`robot.envs.HallwayPassEnv.heading_axis`; experiment 3's is ``segment``)."""
    if args.heading_axis is None:
        return {}
    _hallway_only(args, "--heading-axis")
    return {"heading_axis": args.heading_axis}


def _simulate(args: argparse.Namespace) -> int:

    from ..envs import make_env
    from ..mcap_log import McapLogger
    from ..simulate import as_policy, run_episode

    mcap, png = check_outputs(
        (args.mcap, (".mcap",), "--mcap"), (args.png, (".png",), "--png")
    )
    bag = _check_rosbag(args, mcap, png)
    from planner.composite import is_composite_path, load_composite

    if is_composite_path(args.skill):  # a synthesized skill, run greedily
        from ._args import reading

        with reading(args.skill):
            skill = load_composite(args.skill)
    else:
        skill = load_skill(args.skill)
    kwargs: dict[str, Any] = {}
    if args.scale is not None:
        kwargs["scale"] = _scale(args)
    if args.seconds is not None:
        kwargs["time_limit"] = args.seconds
    kwargs.update(_straight(args))
    kwargs.update(_width(args))
    kwargs.update(_obstacle_y(args))
    kwargs.update(_heading_axis(args))
    env = make_env(args.task, **kwargs)
    # the task observes the skill's stimuli and takes its responses
    controller = skill.policy_for(env) if hasattr(skill, "policy_for") else skill
    as_policy(controller, env)
    options = {"start_angle_deg": args.start_angle}
    created = mcap is not None and not mcap.exists()
    try:
        with _rosbag_logger(bag) as bag_log:
            if mcap is not None:
                with McapLogger(mcap) as log:
                    loggers = log if bag_log is None else _Both(log, bag_log)
                    result = run_episode(controller, env, seed=args.seed, options=options,
                                         logger=loggers)
            else:
                result = run_episode(controller, env, seed=args.seed, options=options,
                                     logger=bag_log)
        if png is not None:
            from rulebase.files import atomic_path

            from ..plotting import plot_trajectories

            outcome = (
                "success" if result.success else ("failure" if result.failure else "truncated")
            )
            with atomic_path(png) as tmp:
                plot_trajectories(
                    env.world,
                    result.trajectory,
                    tmp,
                    title=f"{skill.name} on {args.task}, start {args.start_angle:g} deg: "
                    f"{outcome} ({result.reason})",
                )
    except Exception:
        # a failure after the run (the figure) leaves none of the command's new files; a
        # log interrupted by Ctrl-C is closed by McapLogger and kept
        if created and mcap is not None:
            with contextlib.suppress(OSError):
                mcap.unlink()
        if bag is not None and bag.is_dir():  # checked not to exist before the run
            import shutil

            shutil.rmtree(bag, ignore_errors=True)
        raise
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


class _Both:
    """Two loggers fed the same episode hooks (an MCAP log and a ROS bag)."""

    def __init__(self, *loggers: Any) -> None:
        self.loggers = loggers

    def start_episode(self, *a: Any, **k: Any) -> None:
        for log in self.loggers:
            log.start_episode(*a, **k)

    def log_step(self, *a: Any, **k: Any) -> None:
        for log in self.loggers:
            log.log_step(*a, **k)

    def end_episode(self, *a: Any, **k: Any) -> None:
        for log in self.loggers:
            log.end_episode(*a, **k)


def _recover(args: argparse.Namespace) -> int:
    from rulebase.files import atomic_path

    from ..mcap_log import recover, summarise

    (out,) = check_outputs((args.out, (".mcap",), "OUT"))
    if Path(args.broken).resolve() == out.resolve():
        raise ValueError(
            f"OUT: expected a file other than BROKEN, but got {args.out!r} for both"
        )
    before = summarise(args.broken)
    with atomic_path(out) as tmp:
        n = recover(args.broken, tmp)
    print(
        f"recovered {n} messages from {args.broken} "
        f"({'complete' if before.complete else 'incomplete'}) into {out}"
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
    p.add_argument("--seconds", type=positive_float, default=120.0,
                   help="demonstration time (s)")
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument(
        "--start-angles",
        type=angle_list,
        default=None,
        help="comma-separated start angles in degrees (default: the task's set)",
    )
    p.add_argument("--scale", type=positive_float, default=None,
                   help="obstacle scale (circle, ellipse)")
    p.add_argument("--straight", action="store_true",
                   help="experiment 1's hallway: no right turn at the end, turning back fails")
    p.add_argument("-o", "--output", required=True, help="output .csv or .npz")
    p.add_argument("--rosbag", metavar="DIR", default=None,
                   help="also write the demonstrations as a ROS 2 bag (MCAP) in this new folder")
    p.set_defaults(func=_demo)

    p = subparsers.add_parser("simulate", help="run a skill as the controller of a task")
    p.add_argument("skill", help="a skill file (.rules, .json, .fll) or a synthesized skill "
                   "(.composite, .composite.json), run greedily")
    p.add_argument("--task", choices=TASK_CHOICES, default="hallway")
    p.add_argument(
        "--start-angle",
        type=degrees,
        default=0.0,
        help="initial orientation in degrees (relative to the hallway or the edge)",
    )
    p.add_argument("--seed", type=seed, default=0)
    p.add_argument("--scale", type=positive_float, default=None,
                   help="obstacle scale (circle, ellipse)")
    p.add_argument("--seconds", type=positive_float, default=None, help="time limit (s)")
    p.add_argument("--straight", action="store_true",
                   help="experiment 1's hallway: no right turn at the end, turning back fails")
    p.add_argument("--width", type=positive_float, default=None,
                   help="the hallway's width in metres (hallway tasks; default 2, as "
                        "experiment 3's obstacle hallway)")
    p.add_argument("--obstacle-y", type=finite_float, default=None,
                   help="the obstacle's offset in metres from the hallway's centre line, "
                        "+ to the left (obstacle task; default 0, experiment 3's is -0.55)")
    p.add_argument("--heading-axis", choices=HEADING_AXES, default=None,
                   help="the heading stimulus relative to the corridor everywhere "
                        "(first_leg, the default) or to the part of the hallway the robot "
                        "is in (segment: the turn leg's direction there; experiment 3's)")
    p.add_argument("--mcap", default=None, help="write the run to this MCAP file")
    p.add_argument("--png", default=None, help="draw the trajectory over the map")
    p.add_argument("--rosbag", metavar="DIR", default=None,
                   help="write the run as a ROS 2 bag (MCAP) in this new folder")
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
