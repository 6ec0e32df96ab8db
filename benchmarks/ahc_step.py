"""CPU cost of the AHC's control step under experiment 1's refinement options.

Runs :func:`planner.refine` with ``robot.experiments.experiment1.default_refine_params()``
on two of ``benchmarks/refinement.py``'s tasks and prints control steps per CPU second
(``time.process_time``, so that a shared machine's load matters less than for wall time):

- ``null-8``: the example 8-SRU hallway skill on an environment of random stimuli that never
  ends (200-step trials): the AHC's own cost per step;
- ``hallway``: ``fuzzy_skills/HallwayPass-v0`` from 60 degrees: the simulation and the AHC.

The step counts are printed too: the same code of the AHC gives the same counts, so two
checkouts compare on the same work (run each in turn, a few times, to see the noise).

Run::

    PYTHONPATH=. /work/venv/bin/python benchmarks/ahc_step.py [--tests 6] [--trials 10]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import refinement as bench  # noqa: E402

import planner  # noqa: E402
from robot.experiments.experiment1 import default_refine_params  # noqa: E402
from rulebase import load_skill  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tests", type=int, default=6, help="tests per task (seeds 0..N-1)")
    ap.add_argument("--trials", type=int, default=10, help="trials per test at most")
    args = ap.parse_args()
    params = default_refine_params()
    skill = load_skill(str(bench.EXAMPLE))
    env = bench.make_null(str(bench.EXAMPLE))
    t0, steps = time.process_time(), 0
    for s in range(args.tests):
        steps += sum(planner.refine(skill, env, max_trials=args.trials, params=params,
                                    seed=s).steps)
    null = time.process_time() - t0
    henv = bench.make_hallway()
    hskill = bench.hallway_skill(henv)
    t0, hsteps = time.process_time(), 0
    for s in range(args.tests):
        hsteps += sum(planner.refine(hskill, henv, max_trials=max(1, args.trials // 2),
                                     params=params, seed=s,
                                     options={"start_angle_deg": 60}).steps)
    hall = time.process_time() - t0
    print(f"null-8: {steps / null:,.0f} steps per CPU second ({steps} steps); "
          f"hallway: {hsteps / hall:,.0f} steps per CPU second ({hsteps} steps)")


if __name__ == "__main__":
    main()
