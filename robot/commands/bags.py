"""``fuzzy-skills demo-from-bag``: a task's demonstrations from a robot's ROS bag.

``fuzzy-skills demo-from-bag BAG --task hallway [--scan /scan --cmd /cmd_vel --odom /odom]
-o demos.csv`` reads a ROS 1 ``.bag`` or a ROS 2 bag folder (sqlite3 or MCAP), resamples it
at 10 Hz and writes the stimuli and responses as ``fuzzy-skills demo`` does, for
``fuzzy-skills learn``.  The rules (resampling, scans, headings) are
:mod:`robot.bags`'s.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from ._args import check_outputs, degrees, positive_float

__all__ = ["register"]


def _demo_from_bag(args: argparse.Namespace) -> int:
    from ..bags import demonstrations_from_bag
    from .sim import DEMO_SUFFIXES, write_columns

    (out,) = check_outputs((args.output, DEMO_SUFFIXES, "-o"))
    d = demonstrations_from_bag(
        args.bag, task=args.task, scan=args.scan, cmd=args.cmd, odom=args.odom,
        heading=args.heading, hallway_direction=math.radians(args.hallway_direction),
        max_age=args.max_age, allow_gaps=not args.no_gaps, base_frame=args.base_frame,
    )
    write_columns(out, d.X, d.Y, d.names)
    n = d.X.shape[0]
    print(f"wrote {n} samples ({n / 10:.1f} s at 10 Hz) of {', '.join(d.names)} to {out}")
    if d.gaps:
        shown = "; ".join(str(g) for g in d.gaps[:5])
        more = f"; and {len(d.gaps) - 5} more" if len(d.gaps) > 5 else ""
        print(f"dropped {len(d.gaps)} span(s) for gaps longer than {args.max_age:g} s: "
              f"{shown}{more}")
    return 0


def register(subparsers: Any) -> None:
    """Add ``demo-from-bag``."""
    p = subparsers.add_parser(
        "demo-from-bag", help="a task's demonstrations (10 Hz) from a ROS 1 or ROS 2 bag",
        description="Read a robot's recording (ROS 1 .bag, or ROS 2 bag folder with sqlite3 or "
                    "MCAP storage), resample it at 10 Hz (each topic's last message held up "
                    "to --max-age; longer silences are dropped and reported) and write the "
                    "task's stimuli and responses for `fuzzy-skills learn`. Needs the extra: "
                    'pip install -e ".[ros]".')
    p.add_argument("bag", metavar="BAG", help="a ROS 1 .bag file or a ROS 2 bag folder")
    p.add_argument("--task", choices=("hallway",), default="hallway")
    p.add_argument("--scan", default="/scan", help="sensor_msgs/LaserScan topic (/scan)")
    p.add_argument("--cmd", default="/cmd_vel",
                   help="geometry_msgs/Twist or TwistStamped topic (/cmd_vel)")
    p.add_argument("--odom", default="/odom",
                   help="nav_msgs/Odometry topic, or a tf2_msgs/TFMessage topic (/odom)")
    p.add_argument("--base-frame", default="base_link",
                   help="the robot's frame in a TFMessage --odom topic (base_link)")
    p.add_argument("--heading", choices=("odom", "scan"), default="odom",
                   help="heading relative to the hallway from the odometry and "
                        "--hallway-direction, or from the scan's wall lines (default odom)")
    p.add_argument("--hallway-direction", type=degrees, default=0.0,
                   help="the hallway's direction in the odometry frame, degrees (default 0)")
    p.add_argument("--max-age", type=positive_float, default=0.25,
                   help="seconds a message is held; longer silences are gaps (default 0.25)")
    p.add_argument("--no-gaps", action="store_true", help="fail on a gap instead of dropping it")
    p.add_argument("-o", "--output", required=True, help="output .csv or .npz")
    p.set_defaults(func=_demo_from_bag)
