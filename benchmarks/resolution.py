"""Speed of resolution control and common-SRU search on seeded random skills.

Skills of n SRUs over 4 stimuli and 2 responses (the paper's hallway shape), means and
widths drawn uniformly over the variables' ranges.  Printed: the median wall time over
``--repeats`` runs of

- ``resolution_tree`` (T1-T11, 10 restarts per split) for n = 15, 124, 512;
- ``resolution_levels`` for n = 124 (the tree and the eight level skills);
- ``common_sru_candidates`` for 8 x 16 SRUs (the paper's Exp 2) and 124 x 124;
- ``SkillGraph.from_skills`` + ``merge_common`` + ``to_graphml`` for 8 + 16 SRUs.

Run::

    /work/venv/bin/python benchmarks/resolution.py
    /work/venv/bin/python benchmarks/resolution.py --repeats 3
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rulebase import SRU, Gaussian, Skill, SkillGraph, Variable
from rulebase.common import common_sru_candidates, merge_common
from rulebase.resolution import resolution_levels, resolution_tree


def make_skill(n: int, seed: int, name: str) -> Skill:
    rng = np.random.default_rng(seed)
    st = (Variable("right", 0.0, 4.0), Variable("left", 0.0, 4.0), Variable("centre", 0.0, 8.0),
          Variable("heading", -90.0, 90.0))
    rs = (Variable("turn", -1.0, 1.0), Variable("speed", 0.0, 1.2))

    def sets(vs):
        return tuple(Gaussian(float(rng.uniform(v.low, v.high)),
                              float(rng.uniform(0.05, 0.3) * v.span)) for v in vs)

    return Skill(name, st, rs, tuple(SRU(sets(st), sets(rs), f"r{k}") for k in range(n)))


def median_time(fn: Callable[[], Any], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    r = args.repeats
    for n in (15, 124, 512):
        sk = make_skill(n, n, "s")
        t = median_time(lambda sk=sk: resolution_tree(sk, seed=0), r)
        print(f"resolution_tree, {n:4d} SRUs:                 {t * 1e3:8.1f} ms")
    sk = make_skill(124, 1, "s")
    t = median_time(lambda: resolution_levels(sk, 0), r)
    print(f"resolution_levels, 124 SRUs:                {t * 1e3:8.1f} ms")
    a, b = make_skill(8, 2, "circle"), make_skill(16, 3, "ellipse")
    t = median_time(lambda: common_sru_candidates(a, b, 0.05), r)
    print(f"common_sru_candidates, 8 x 16:              {t * 1e3:8.2f} ms")
    big_a, big_b = make_skill(124, 4, "a"), make_skill(124, 5, "b")
    t = median_time(lambda: common_sru_candidates(big_a, big_b, 0.05), r)
    print(f"common_sru_candidates, 124 x 124:           {t * 1e3:8.2f} ms")
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "g.graphml"

        def graph() -> None:
            g = SkillGraph.from_skills(a, b)
            g = merge_common(g, "circle", "ellipse", common_sru_candidates(a, b, 0.05))
            g.to_graphml(path)

        print(f"graph + merge_common + GraphML, 8 + 16:     {median_time(graph, r) * 1e3:8.2f} ms")


if __name__ == "__main__":
    main()
