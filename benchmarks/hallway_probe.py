"""Where a hallway skill drives: its greedy run from a grid of start poses in a hallway.

Runs each skill file (``.rules``, :func:`rulebase.load_skill`) greedily in
:class:`robot.envs.HallwayPassEnv` (``--width`` m wide, a right turn of ``--turn-length`` m at
its end, 0 for an open end; ``--heading-axis`` its ``heading_axis``) from every start pose
``(--x, y, heading)`` with ``y`` in ``--ys``
(m, + is left of the centre line) and heading in ``--headings`` (degrees, + is to the left),
and prints one line per start: the outcome, the end's reason, where the run ended, and the
lateral position the skill holds (``y`` where the robot crosses ``--hold-x``; ``-`` if it
never gets there).  The hold position is what experiment 3 meets after the obstacle: a skill
that holds a wall at a small distance, or leaves the hallway's end straight, has to be
corrected there by new SRUs (docs/readings/synthesis.md section 15).  Run::

    PYTHONPATH=. /work/venv/bin/python benchmarks/hallway_probe.py \\
        benchmarks/data/full_runs/seed_*/hallway.rules --width 2.5
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from robot.commands._args import angle_list, finite_float, positive_float
from robot.envs import HallwayPassEnv
from robot.simulate import run_episode
from robot.world import HEADING_AXES
from rulebase import load_skill


def _metres(text: str) -> list[float]:
    """Comma-separated finite numbers (m)."""
    return [finite_float(v) for v in text.split(",")]


def hold_y(x: np.ndarray, y: np.ndarray, at: float) -> float | None:
    """``y`` where the path ``(x, y)`` first crosses ``x = at`` (linear between samples),
    None if it never does."""
    idx = np.flatnonzero((x[:-1] < at) & (x[1:] >= at))
    if idx.size == 0:
        return None
    i = int(idx[0])
    f = (at - x[i]) / (x[i + 1] - x[i])
    return float(y[i] + f * (y[i + 1] - y[i]))


def probe(path: str, *, width: float, turn_length: float, x0: float, ys: list[float],
          headings: list[float], hold_x: float, seed: int,
          heading_axis: str = "first_leg") -> list[dict]:
    """One row per start pose of the skill in ``path``."""
    skill = load_skill(path)
    env = HallwayPassEnv(width=width, turn_length=turn_length, heading_axis=heading_axis)
    rows = []
    try:
        for y0 in ys:
            for h in headings:
                r = run_episode(skill, env, seed=seed,
                                options={"start_pose": (x0, y0, math.radians(h))})
                px, py = r.trajectory.x, r.trajectory.y
                rows.append({"y": y0, "heading": h, "success": r.success, "reason": r.reason,
                             "end": (float(px[-1]), float(py[-1])),
                             "hold": hold_y(px, py, hold_x)})
    finally:
        env.close()
    return rows


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("rules", nargs="+", help="hallway skill files (.rules)")
    ap.add_argument("--width", type=positive_float, default=2.5, help="hallway width, m (2.5)")
    ap.add_argument("--turn-length", type=finite_float, default=4.0,
                    help="the end's right turn, m (4; 0: open end)")
    ap.add_argument("--x", type=finite_float, default=11.0, help="start x, m (11)")
    ap.add_argument("--ys", type=_metres, default=[-0.6, 0.0, 0.3, 0.6],
                    help="start y values, m (-0.6,0,0.3,0.6)")
    ap.add_argument("--headings", type=angle_list, default=[-20.0, 0.0, 20.0, 35.0],
                    help="start headings, degrees (-20,0,20,35)")
    ap.add_argument("--hold-x", type=finite_float, default=15.0,
                    help="where the held lateral position is read, m (15)")
    ap.add_argument("--seed", type=int, default=0, help="the episodes' reset seed (0)")
    ap.add_argument("--heading-axis", choices=HEADING_AXES, default="first_leg",
                    help="what the heading stimulus is relative to (first_leg; segment: the "
                         "turn leg's direction in the leg)")
    args = ap.parse_args(argv)
    if not args.x < args.hold_x:
        ap.error(f"--hold-x: expected more than --x ({args.x}), but got {args.hold_x}")
    for path in args.rules:
        rows = probe(path, width=args.width, turn_length=args.turn_length, x0=args.x,
                     ys=args.ys, headings=args.headings, hold_x=args.hold_x, seed=args.seed,
                     heading_axis=args.heading_axis)
        n = sum(r["success"] for r in rows)
        holds = [r["hold"] for r in rows if r["hold"] is not None]
        held = f"{np.mean(holds):+.2f} m (sd {np.std(holds):.2f})" if holds else "-"
        print(f"{path}: {n} of {len(rows)} pass; y held at x = {args.hold_x:g}: {held}")
        for r in rows:
            hold = "-" if r["hold"] is None else f"{r['hold']:+.2f}"
            print(f"  start y {r['y']:+.2f} heading {r['heading']:+5.1f}: "
                  f"{'pass' if r['success'] else 'fail'} ({r['reason']}) at "
                  f"({r['end'][0]:.2f}, {r['end'][1]:+.2f}); y held {hold}")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
