"""Experiment 3's obstacle hallway for the paper's inputs: which worlds the two skills fit.

For each world (:class:`robot.envs.HallwayObstacleEnv` arguments, a JSON object per
argument) and each hallway skill, runs greedily from experiment 3's start (x = 1 m, on the
centre line, heading along it; reset seed 0, up to 1,500 steps):

- the hallway skill alone and the circle skill alone (how each ends, and where), and with
  ``--seeds N`` how many of N reset seeds (0 to N - 1; the heading noise differs) the
  hallway skill alone passes in;
- the two switched by hand: the hallway skill until the obstacle's edge is nearer than
  ``d`` m, the circle skill until the robot is past ``x_back`` m, then the hallway skill
  again, for ``d`` in 0.5-3 m and ``x_back`` at the obstacle's x and 1 and 2 m beyond
  (21 switches): how many pass, how many get 2 m past the obstacle, and how many of those
  then fail at the hallway's end (their last pose within ``width + 1`` m of the end wall);
- the hallway skill alone from poses past the obstacle (``--after``; x = 1.5 m beyond the
  obstacle's edge, y at -0.5, 0 and 0.5 of the half-width less 0.4 m, headings -60, -30,
  0 and 30 degrees: 12 poses): how many pass, and how many fail at the end, i.e. whether
  the situations the robot leaves the orbit in are ones the hallway skill can finish from
  (docs/readings/experiment3.md, "A world for any hallway skill", criterion 4).

The skills are the shipped examples of experiment 3's inputs
(:func:`robot.experiments.experiment3.example_skills`); ``--hallway LABEL=FILE``
(repeatable) checks other hallway skills (rule files), ``--circle FILE`` another circle
skill; ``--from DIR`` takes a ``reproduce`` folder's ``experiment1/final_8.rules`` and
``experiment2/circle_008_refined.rules``.  ``--json FILE`` also writes the figures.  Run::

    /work/venv/bin/python benchmarks/exp3_worlds.py '{"width": 3.0}' \\
        '{"width": 2.5, "obstacle_y": -0.4}'
    /work/venv/bin/python benchmarks/exp3_worlds.py --after \\
        --hallway rp0=/tmp/skills/default0/experiment3_hallway.rules '{"width": 2.5}'
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
from pathlib import Path

from planner.binding import SkillBinding
from planner.sos import check_skills
from robot.envs import make_env
from robot.experiments.experiment3 import default_sos_params, example_skills, paper_skills
from robot.simulate import run_episode
from rulebase import load_skill
from rulebase.files import write_text

SWITCH_DISTANCES = (0.5, 0.8, 1.0, 1.3, 1.6, 2.0, 3.0)
BACK_AFTER = (0.0, 1.0, 2.0)
AFTER_Y = (-0.5, 0.0, 0.5)
AFTER_HEADINGS = (-60.0, -30.0, 0.0, 30.0)


class HandSwitch:
    """The hallway skill, then the circle skill within ``d`` m of the obstacle's edge, then
    the hallway skill again past ``x_back``."""

    def __init__(self, hallway, circle, env, d: float, x_back: float) -> None:
        self.h, self.c = SkillBinding(hallway, env), SkillBinding(circle, env)
        self.env, self.d, self.x_back, self.phase = env, d, x_back, 0

    def reset(self, seed=None) -> None:
        self.phase = 0

    def __call__(self, obs):
        x = float(self.env.unwrapped.pose[0])
        if self.phase == 0 and obs[4] < self.d:
            self.phase = 1
        if self.phase == 1 and x > self.x_back:
            self.phase = 2
        return (self.c if self.phase == 1 else self.h).policy(obs)


def _end(r) -> str:
    t = r.trajectory
    return f"{r.reason} after {r.steps} steps at x={t.x[-1]:.2f} y={t.y[-1]:.2f}"


def _at_end(r, spec) -> bool:
    """True if the run failed with its last pose within ``width + 1`` m of the end wall."""
    return (not r.success) and float(r.trajectory.x[-1]) > spec.length - spec.width - 1.0


def measure(world: dict, hallway, circle, *, after: bool = False, seeds: int = 1) -> dict:
    """The figures of one world and one pair of skills (see the module's docstring)."""
    env = make_env("hallway-obstacle", **world)
    try:
        check_skills([hallway, circle], env, params=default_sos_params())
        spec = env.unwrapped.world.hallway
        ox, _oy, rad = env.unwrapped.world.circles[0]
        start = {"start_angle_deg": 0.0}
        alone = {name: run_episode(sk, env, seed=0, options=start, max_steps=1500)
                 for name, sk in (("hallway", hallway), ("circle", circle))}
        alone_seeds = [alone["hallway"]] + [
            run_episode(hallway, env, seed=s, options=start, max_steps=1500)
            for s in range(1, seeds)]
        runs = [(d, back, run_episode(HandSwitch(hallway, circle, env, d, ox + back), env,
                                      seed=0, options=start, max_steps=1500))
                for d, back in itertools.product(SWITCH_DISTANCES, BACK_AFTER)]
        afters = []
        if after:
            half = 0.5 * spec.width - 0.4
            for fy, deg in itertools.product(AFTER_Y, AFTER_HEADINGS):
                pose = (ox + rad + 1.5, fy * half, math.radians(deg))
                afters.append(run_episode(hallway, env, seed=0, options={"start_pose": pose},
                                          max_steps=1500))
    finally:
        env.close()
    past = [r for _, _, r in runs if float(max(r.trajectory.x)) > ox + 2.0]
    out = {
        "world": world,
        "hallway_alone": _end(alone["hallway"]), "hallway_alone_passes":
            bool(alone["hallway"].success),
        "hallway_alone_seeds_pass": sum(r.success for r in alone_seeds),
        "hallway_alone_seeds_fail_at_end": sum(_at_end(r, spec) for r in alone_seeds),
        "hallway_alone_seeds": len(alone_seeds),
        "circle_alone": _end(alone["circle"]), "circle_alone_passes":
            bool(alone["circle"].success),
        "by_hand_pass": sum(r.success for _, _, r in runs), "by_hand_of": len(runs),
        "by_hand_past": len(past),
        "by_hand_past_fail_at_end": sum(_at_end(r, spec) for r in past),
        "by_hand_passing": [(d, b) for d, b, r in runs if r.success],
    }
    if after:
        out.update(after_pass=sum(r.success for r in afters), after_of=len(afters),
                   after_fail_at_end=sum(_at_end(r, spec) for r in afters))
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("worlds", nargs="+", type=json.loads)
    p.add_argument("--from", dest="folder", type=Path, default=None)
    p.add_argument("--hallway", action="append", default=[], metavar="LABEL=FILE")
    p.add_argument("--circle", type=Path, default=None)
    p.add_argument("--after", action="store_true")
    p.add_argument("--seeds", type=int, default=1)
    p.add_argument("--json", type=Path, default=None)
    args = p.parse_args(argv)
    ex_hallway, ex_circle = example_skills()
    if args.folder is not None:
        ex_hallway, ex_circle = paper_skills(
            load_skill(args.folder / "experiment1" / "final_8.rules"),
            load_skill(args.folder / "experiment2" / "circle_008_refined.rules"))
    circle_skill = ex_circle if args.circle is None else load_skill(args.circle)
    pairs = {}
    for item in args.hallway:
        label, sep, path = item.partition("=")
        if not sep or not label or not path:
            p.error(f"--hallway: expected LABEL=FILE, but got {item!r}")
        pairs[label] = paper_skills(load_skill(Path(path)), circle_skill)
    if not pairs:
        pairs["example" if args.folder is None else str(args.folder)] = paper_skills(
            ex_hallway, circle_skill)
    results = []
    for world in args.worlds:
        print(json.dumps(world), flush=True)
        for label, (hallway, circle) in pairs.items():
            m = measure(world, hallway, circle, after=args.after, seeds=args.seeds)
            m["hallway_skill"] = label
            results.append(m)
            line = (f"  [{label}] hallway alone: {m['hallway_alone']} (passes from "
                    f"{m['hallway_alone_seeds_pass']} of {m['hallway_alone_seeds']} reset "
                    f"seeds, fails at the end from {m['hallway_alone_seeds_fail_at_end']}); "
                    "circle alone: "
                    f"{m['circle_alone']}; by hand {m['by_hand_pass']} of {m['by_hand_of']} "
                    f"pass, {m['by_hand_past']} 2 m past the obstacle, of which "
                    f"{m['by_hand_past_fail_at_end']} fail at the end")
            if args.after:
                line += (f"; from past the obstacle {m['after_pass']} of {m['after_of']} "
                         f"pass, {m['after_fail_at_end']} fail at the end")
            print(line, flush=True)
    if args.json is not None:
        write_text(args.json, json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
