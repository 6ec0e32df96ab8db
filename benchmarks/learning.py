"""Fit time and error of SkillLearner: backpropagation against L-BFGS-B.

3,000 demonstrations x 4 stimuli -> 2 responses, sampled (seeded) from a known 8-SRU skill
(the one of tests/rulebase/test_learning.py): each sample picks a rule and adds Gaussian
noise to its premise centres, ``spread`` times the rule's widths ("tight" 0.5; the
test uses 0.3; "wide" 1.0, which puts many samples between rules).  Errors are RMSE on 1,000
held-out samples, in percent of each response's range.

Run: ``/work/venv/bin/python benchmarks/learning.py`` (``--repeat N`` for the best of N).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from rulebase import Skill, SkillLearner
from rulebase.synthetic import separated_skill

known_skill = separated_skill


def sample(skill: Skill, n: int, spread: float, rng: np.random.Generator):
    a = skill.arrays()
    k = rng.integers(0, skill.n_srus, n)
    X = a.premise_mean[k] + spread * a.premise_sigma[k] * rng.standard_normal((n, 4))
    return X, skill.act(X)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1, help="best time of N fits")
    parser.add_argument("--n", type=int, default=3000, help="training samples")
    args = parser.parse_args()
    sk = known_skill()
    spans = np.array([v.span for v in sk.responses])
    runs = [("backprop", {"method": "backprop"}),
            ("lbfgs", {"method": "lbfgs"}),
            ("phase 1 only", {"epochs": 0, "private_epochs": 0})]
    print(f"SkillLearner on {args.n} x 4 -> 2 samples of a known 8-SRU skill "
          f"(defaults: 5 / 10 terms, min AND, 100 + 10 epochs)")
    print(f"{'data':6} {'method':13} {'SRUs':>5} {'iters':>5} {'fit s':>7} {'train loss':>11} "
          f"{'RMSE turn %':>12} {'RMSE speed %':>13}")
    for label, spread in (("tight", 0.5), ("wide", 1.0)):
        rng = np.random.default_rng(2024)
        X, Y = sample(sk, args.n, spread, rng)
        Xt, Yt = sample(sk, 1000, spread, rng)
        for name, kw in runs:
            best = np.inf
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                est = SkillLearner(random_state=0, **kw).fit(X, Y, stimuli=sk.stimuli,
                                                             responses=sk.responses)
                best = min(best, time.perf_counter() - t0)
            err = est.predict(Xt) - Yt
            rmse = 100 * np.sqrt(np.mean(err**2, axis=0)) / spans
            loss = est.loss_curve_[-1] if est.loss_curve_ else float("nan")
            print(f"{label:6} {name:13} {est.skill_.n_srus:5d} {est.n_iter_:5d} {best:7.2f} "
                  f"{loss:11.3e} {rmse[0]:12.3f} {rmse[1]:13.3f}")


if __name__ == "__main__":
    main()
