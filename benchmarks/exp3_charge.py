"""Experiment 3: where ``SOSParams.charge_escape`` charges a collision.

Runs tests of experiment 3's full configuration at seed 0 on the shipped example skills in
the world ``WORLD`` (a JSON object of :class:`robot.experiments.params.ObstacleEnvParams`
fields), with :func:`robot.experiments.experiment3.default_sos_params` changed by ``PARAMS``
(JSON), and wraps :func:`planner.sos._escapable` (a private helper, wrapped here only to
observe it) to record, per collision, how many control steps before the contact the last
decision began and the charged one began (None: no replay got away, the ``charge_steps``
fallback), their states, and the poses there (with ``"escape_motion": "recorded"`` in
``PARAMS``, each pose followed by the speed and turn rate the replays start with).  Prints,
per test, its trials, singular states and new SRUs, and a count of the (last, charged) step
pairs.  Run::

    PYTHONPATH=$PWD /work/venv/bin/python benchmarks/exp3_charge.py \\
        '{"width": 2.75, "obstacle_y": -0.4}' '{"charge_escape": 30}' 1,5

docs/readings/synthesis.md section 11 gives what it measured.
"""

from __future__ import annotations

import collections
import json
import sys
from dataclasses import replace
from typing import Any

import planner.sos as sos
from robot.experiments import experiment3 as e3
from robot.experiments.params import ObstacleEnvParams


def main() -> None:
    world, over = json.loads(sys.argv[1]), json.loads(sys.argv[2])
    tests = [int(x) for x in sys.argv[3].split(",")]
    log: list[tuple[Any, ...]] = []
    orig = sos._escapable

    def wrap(mach, st, env, reset_seed, options, starts, poses, contact):  # type: ignore[no-untyped-def]
        j = orig(mach, st, env, reset_seed, options, starts, poses, contact)
        log.append((st.trial, contact, contact - starts[-1][0],
                    None if j is None else contact - starts[j][0],
                    mach.states[starts[-1][1]], None if j is None else mach.states[starts[j][1]],
                    [round(v, 2) for v in poses[-1]],
                    None if j is None else [round(v, 2) for v in poses[j]]))
        return j

    sos._escapable = wrap
    c = e3.Exp3Config(obstacle_env=ObstacleEnvParams(**world),
                      sos_params=replace(e3.default_sos_params(), **over))
    skills = e3.example_skills()
    seeds = e3.sos_test_seeds(c)
    kw = e3.sos_kwargs(c)
    for t in tests:
        log.clear()
        r = e3._sos_test(skills, dict(c.obstacle_env), seeds[t], kw)
        print("test", t, "trials", r.trials, "first pass", r.first_success, "singular",
              [r.states[s] for s in r.singular_states], r.singular_trials, "new SRUs",
              [r.states[s] for s in r.new_states], r.new_sru_trials)
        pairs = collections.Counter((x[2], x[3]) for x in log)
        print("  collisions", len(log), "without an escape", sum(x[3] is None for x in log),
              "(steps back of the last decision, of the charged one):", pairs.most_common())
        for x in log:
            print("   ", x)


if __name__ == "__main__":
    main()
