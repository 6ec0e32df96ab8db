"""Experiment 3 with ``SOSParams`` changed: passes, trials, new SRUs and where, greedy passes.

Runs :func:`robot.experiments.experiment3.run` on the shipped example skills with
``Exp3Config(n_tests=N, obstacle_env=ObstacleEnvParams(**WORLD),
sos_params=replace(default_sos_params(), **PARAMS))`` at ``--seed S`` (``WORLD`` and
``PARAMS`` JSON objects), in this process, and prints the passes, the mean (variance) of the
trials to the first pass, each test's new SRUs (their states, the trials that recorded them
and their premises' centres, i.e. the mean stimuli where the inner loop acted), the greedy
passes of the saved synthesized skills (experiment 3's ``composite_runs``) and the CPU time
(``time.process_time``).  ``--out FILE`` writes experiment 3's summary as JSON.  Run::

    PYTHONPATH=$PWD /work/venv/bin/python benchmarks/exp3_replay.py \\
        '{"width": 2.75, "obstacle_y": -0.4}' \\
        '{"charge_escape": 60, "escape_lookback": 100, "escape_motion": "recorded"}' \\
        --tests 6 --seed 0

docs/readings/synthesis.md section 11d gives what it measured.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from robot.experiments import experiment3 as e3
from robot.experiments.params import ObstacleEnvParams


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("world", type=json.loads)
    p.add_argument("params", type=json.loads)
    p.add_argument("--tests", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    if args.tests < 1:
        p.error(f"--tests: expected an integer >= 1, but got {args.tests}")
    t0 = time.process_time()
    config = e3.Exp3Config(n_tests=args.tests, obstacle_env=ObstacleEnvParams(**args.world),
                           sos_params=replace(e3.default_sos_params(), **args.params))
    result = e3.run(config, seed=args.seed)
    cpu = time.process_time() - t0
    d = result.summary()
    s = d["summary"]
    used = [t for t in s["trials_used"] if t is not None]
    print(f"world {json.dumps(args.world)} params {json.dumps(args.params)} seed {args.seed}")
    print(f"passes {len(used)} of {s['tests']}; trials to the first pass: mean "
          f"{s['trials_mean']} (var {s['trials_var']}); per test {s['trials_used']}")
    with_new = [r for r in result.tests if r.new_states]
    firsts = sorted(r.new_sru_trials[0] for r in with_new)
    print(f"tests with new SRUs {len(with_new)} of {s['tests']}; their first trials {firsts}; "
          f"by trial 30: {sum(t <= 30 for t in firsts)}")
    for i, r in enumerate(result.tests):
        if not r.new_states:
            continue
        new = r.new_skill
        names = [v.name for v in new.stimuli]
        for sru, st, tr in zip(new.srus, r.new_states, r.new_sru_trials, strict=True):
            centres = ", ".join(f"{n}={float(g.mean):.2f}" for n, g in
                                zip(names, sru.premise, strict=True))
            action = [round(float(g.mean), 3) for g in sru.consequent]
            print(f"  test {i}: {r.states[st]} at trial {tr}: {centres}; action {action}")
    cr = d["composite_runs"]
    print(f"greedy passes {cr['passes']} of {cr['of']}: "
          f"{[(x['test'], x['outcome'], x['steps'], x['switches']) for x in cr['runs']]}")
    print(f"cpu {cpu:.1f} s")
    if args.out is not None:
        fd, tmp = tempfile.mkstemp(dir=args.out.parent, prefix=f".{args.out.name}.")
        with os.fdopen(fd, "w") as f:
            json.dump(d, f, indent=1, default=str)
        os.replace(tmp, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
