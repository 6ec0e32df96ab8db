"""Experiment 3's obstacle hallway for the paper's inputs: which worlds the two skills fit.

For each world (:class:`robot.envs.HallwayObstacleEnv` arguments, a JSON object per
argument), runs greedily from experiment 3's start (x = 1 m, on the centre line, heading
along it; reset seed 0, up to 1,500 steps):

- the hallway skill alone and the circle skill alone (how each ends, and where);
- the two switched by hand: the hallway skill until the obstacle's edge is nearer than
  ``d`` m, the circle skill until the robot is past ``x_back`` m, then the hallway skill
  again, for ``d`` in 0.5-3 m and ``x_back`` at the obstacle's x and 1 and 2 m beyond
  (21 switches): how many pass, and how many get 2 m past the obstacle.

The skills are the shipped examples of experiment 3's inputs
(:func:`robot.experiments.experiment3.example_skills`), or, with ``--from DIR``, a
``reproduce`` folder's ``experiment1/final_8.rules`` and
``experiment2/circle_008_refined.rules``.  Run::

    /work/venv/bin/python benchmarks/exp3_worlds.py '{"width": 3.0}' \\
        '{"width": 2.5, "obstacle_y": -0.4}'
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

from planner.binding import SkillBinding
from planner.sos import check_skills
from robot.envs import make_env
from robot.experiments.experiment3 import default_sos_params, example_skills, paper_skills
from robot.simulate import run_episode
from rulebase import load_skill

SWITCH_DISTANCES = (0.5, 0.8, 1.0, 1.3, 1.6, 2.0, 3.0)
BACK_AFTER = (0.0, 1.0, 2.0)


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


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("worlds", nargs="+", type=json.loads)
    p.add_argument("--from", dest="folder", type=Path, default=None)
    args = p.parse_args(argv)
    if args.folder is None:
        hallway, circle = example_skills()
    else:
        hallway, circle = paper_skills(
            load_skill(args.folder / "experiment1" / "final_8.rules"),
            load_skill(args.folder / "experiment2" / "circle_008_refined.rules"))
    for world in args.worlds:
        env = make_env("hallway-obstacle", **world)
        try:
            check_skills([hallway, circle], env, params=default_sos_params())
            ox = float(world.get("obstacle_x", 10.0))
            alone = {name: run_episode(sk, env, seed=0, options={"start_angle_deg": 0.0},
                                       max_steps=1500)
                     for name, sk in (("hallway", hallway), ("circle", circle))}
            runs = []
            for d, back in itertools.product(SWITCH_DISTANCES, BACK_AFTER):
                r = run_episode(HandSwitch(hallway, circle, env, d, ox + back), env, seed=0,
                                options={"start_angle_deg": 0.0}, max_steps=1500)
                runs.append((d, back, r))
        finally:
            env.close()
        passed = [(d, b) for d, b, r in runs if r.success]
        past = sum(float(max(r.trajectory.x)) > ox + 2.0 for _, _, r in runs)
        print(json.dumps(world))
        for name, r in alone.items():
            print(f"  {name} alone: {_end(r)}")
        print(f"  switched by hand: {len(passed)} of {len(runs)} pass, {past} get 2 m past "
              f"the obstacle; passing (d, x_back - obstacle x): {passed}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
