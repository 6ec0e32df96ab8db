"""Experiment 3: why a test that passed gives a saved synthesized skill that fails greedily.

Runs the first ``--tests`` tests of experiment 3's full configuration at ``--seed`` on the
hallway skill of ``--hallway FILE`` and the circle skill of ``--circle FILE`` (default: the
shipped examples, :func:`robot.experiments.experiment3.skill_files`), with
:func:`robot.experiments.experiment3.default_sos_params` changed by ``--params`` (a JSON
object of :class:`planner.sos.SOSParams` fields) and :class:`Exp3Config` changed by
``--config`` (e.g. ``{"passes_to_stop": 3}``).  For each passing test, its synthesized skill
(read back from its text form) is run greedily, with the values at the end of the test
(``final``) and with those its last passing trial started with (``pass``):

- with experiment 3's evaluation seed (the figure ``summary.json`` reports);
- with the reset seed of the test's last passing trial (the noise it passed under);
- with 10 other reset seeds (fixed: ``default_rng(12345)``), and where those that did not
  pass ended (``others_ends_*``, ``[x, y]`` in m).

One JSON line per test: the first pass, the trials run, the last outcomes, the checks of
``confirm_runs`` (trial, greedy runs passed), and per greedy run its outcome, steps,
switches, the pose where it ended and the compressed decisions.  Run::

    PYTHONPATH=$PWD /work/venv/bin/python benchmarks/exp3_greedy.py --seed 0 \\
        --params '{"confirm_runs": 3}' > exp3_greedy_s0.jsonl

docs/readings/synthesis.md section 10 gives what it measured.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from planner.composite import CompositeSkill, compress_decisions, count_switches
from planner.sos import synthesize
from robot.experiments import experiment3 as e3


def trial_reset_seeds(test_seed: int, n: int) -> list[int]:
    """The reset seeds :func:`planner.sos.synthesize` gives a test's first ``n`` trials."""
    _outer, env_ss = np.random.SeedSequence(test_seed).spawn(2)
    rng = np.random.default_rng(env_ss)
    return [int(rng.integers(2**31 - 1)) for _ in range(n)]


def other_seeds() -> list[int]:
    """The 10 fixed reset seeds of the greedy runs besides the evaluation seed."""
    return [int(x) for x in np.random.default_rng(12345).integers(2**31 - 1, size=10)]


def greedy_run(comp: CompositeSkill, c: e3.Exp3Config, seed: int) -> dict[str, object]:
    """One greedy run of ``comp`` in ``c``'s world from reset seed ``seed``: its outcome's
    first letter, steps, switches, the pose where it ended and the compressed decisions."""
    env = e3.obstacle_env(**c.obstacle_env)
    try:
        out, n, dec = comp.run(env, seed=seed, options=dict(c.options), max_steps=c.max_steps)
        x, y, _th = (float(v) for v in env.unwrapped.pose)
    finally:
        env.close()
    return {"o": out[0], "n": n, "sw": count_switches(dec), "x": round(x, 2),
            "y": round(y, 2), "seq": compress_decisions(dec)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tests", type=int, default=20)
    ap.add_argument("--params", default="{}", help="SOSParams changes (JSON)")
    ap.add_argument("--config", default="{}", help="Exp3Config changes (JSON)")
    ap.add_argument("--hallway", type=Path, default=None, help="hallway skill file")
    ap.add_argument("--circle", type=Path, default=None, help="circle skill file")
    a = ap.parse_args()
    c = e3.Exp3Config(**json.loads(a.config))
    c = replace(c, n_tests=a.tests, sos_params=replace(c.sos_params, **json.loads(a.params)))
    hallway, circle = e3.skill_files(a.hallway, a.circle)
    s_eval = e3.stage_seeds(a.seed)[1]
    kw = e3.sos_kwargs(c)
    others = other_seeds()

    for i, ts in enumerate(e3.sos_test_seeds(c, a.seed)):
        env = e3.obstacle_env(**c.obstacle_env)
        try:
            r = synthesize([hallway, circle], env, seed=ts, **kw)
        finally:
            env.close()
        row: dict[str, object] = {
            "test": i, "first": r.first_success, "trials": r.trials,
            "outcomes": "".join(o[0] for o in r.outcomes[-4:]),
            "conf": [list(x) for x in r.confirmations]}
        if r.success:
            rs = trial_reset_seeds(ts, r.trials)
            passes = [t for t, o in enumerate(r.outcomes, 1)
                      if o == "success" and t not in r.restarted]
            for values in ("final", "pass"):
                comp = CompositeSkill.from_text(
                    CompositeSkill.from_result(r, "p", values).to_text())
                row[f"eval_{values}"] = greedy_run(comp, c, int(s_eval))
                row[f"lastpass_seed_{values}"] = greedy_run(comp, c, rs[passes[-1] - 1])["o"]
                runs = [greedy_run(comp, c, s) for s in others]
                row[f"others_{values}"] = "".join(str(g["o"]) for g in runs)
                row[f"others_ends_{values}"] = [[g["x"], g["y"]] for g in runs
                                                if g["o"] != "s"]
        print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
