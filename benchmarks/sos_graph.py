"""CPU cost of SOS over the skill graph, and a fingerprint of what one experiment-3 test learns.

Per seed, one SOS test of experiment 3's full configuration (``Exp3Config()``, the shipped
example skills, ``synthesize`` as experiment 3 calls it): its CPU seconds
(``time.process_time``) and a SHA-1 of ``q``, ``q_new``, the visits, ``n(s)``, ``n_new(s)``,
the outcomes, steps, sequences and new SRUs, so that two versions of the code can be compared
(a refactor leaves the fingerprints alone).  Then the CPU milliseconds of setting up the
machine (:class:`planner.sos.SOSMachine`, which adds the grid's cells to the skill graph) and
of building a result's graph (:func:`planner.sos.policy_graph`, through
:meth:`planner.composite.CompositeSkill.graph` of the last test), each the mean of ``--repeat`` runs
(docs/readings/synthesis.md section 12).

Run::

    PYTHONPATH=. /work/venv/bin/python benchmarks/sos_graph.py [--seeds 0 1 2] [--repeat 20]
"""

from __future__ import annotations

import argparse
import hashlib
import time

import numpy as np

import robot  # noqa: F401  (registers the environments)
from planner import sos
from planner.composite import CompositeSkill
from robot.experiments import experiment3
from rulebase import SkillGraph


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, nargs="*", default=[0, 1, 2])
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    c = experiment3.Exp3Config()
    hallway, circle = experiment3.example_skills()
    env = experiment3.obstacle_env(**c.obstacle_env)
    kwargs = {"max_trials": c.max_trials, "params": c.sos_params, "options": dict(c.options),
              "max_steps": c.max_steps, "passes_to_stop": c.passes_to_stop}
    r = None
    for seed in args.seeds:
        t = time.process_time()
        r = sos.synthesize([hallway, circle], env, seed=seed, **kwargs)
        cpu = time.process_time() - t
        fp = hashlib.sha1()
        for a in (r.q, r.q_new, r.visits, r.failures, r.inner_trials):
            fp.update(np.ascontiguousarray(a).tobytes())
        fp.update(repr((r.outcomes, r.steps, r.sequences, r.new_states,
                        r.new_actions)).encode())
        print(f"seed {seed}: {r.trials} trials, success {r.success}, {cpu:.2f} s CPU, "
              f"fingerprint {fp.hexdigest()[:12]}", flush=True)
    g = SkillGraph.from_skills(hallway, circle)
    t = time.process_time()
    for _ in range(args.repeat):
        sos.SOSMachine(g, env, None, c.sos_params)
    print(f"SOSMachine set-up: {(time.process_time() - t) / args.repeat * 1e3:.1f} ms CPU")
    if r is not None:
        composite = CompositeSkill.from_result(r)
        t = time.process_time()
        for _ in range(args.repeat):
            composite.graph()
        print(f"result graph: {(time.process_time() - t) / args.repeat * 1e3:.1f} ms CPU")
    env.close()


if __name__ == "__main__":
    main()
