"""Common SRUs verified by refinement on both tasks (planner.verify), on a toy band task.

Task a is the band task of ``toyenv`` with a drift of -0.4 (the point drifts left); task b
is the same with the action reversed (``gain=-1``).  Both skills have a ``left`` SRU that
pushes the point right (``u = +1`` in a, ``u = -1`` in b) and a ``right`` SRU that lets the
drift pull it back (``u = -0.5`` and ``u = -0.1``).  Merging the two ``right`` SRUs
(``u = -0.3``) keeps both tasks succeeding; merging the two ``left`` SRUs (``u = 0``, with a
wide consequent that dominates the centre of area) leaves the drift uncountered on the
left, and task a fails.
"""

from __future__ import annotations

import functools
import itertools
import json
import math

import numpy as np
import pytest
from toyenv import BandEnv

from planner import InlineExecutor, run_tests
from planner.verify import (
    CommonSRUResult,
    candidate_table,
    default_thresholds,
    find_common_srus,
)
from rulebase import SRU, Gaussian, Skill, Variable
from rulebase.common import common_sru_candidates, similarity_matrix
from rulebase.similarity import merge_srus


class GainBandEnv(BandEnv):
    """The 1-D band task with the action multiplied by ``gain``."""

    def __init__(self, gain: float = 1.0, drift: float = -0.4) -> None:
        super().__init__(1, drift=drift)
        self.gain = gain

    def step(self, action):
        return super().step(self.gain * np.asarray(action, dtype=np.float64))


ENV_A = functools.partial(GainBandEnv, 1.0)
ENV_B = functools.partial(GainBandEnv, -1.0)
X, U = Variable("x", -1.0, 1.0), Variable("u", -1.0, 1.0)


def _skill(name, rules):
    return Skill(name, (X,), (U,), tuple(
        SRU((Gaussian(m, 0.8),), (Gaussian(c, s),), n) for n, m, c, s in rules))


A = _skill("a", [("left", -1.0, 1.0, 0.2), ("right", 1.0, -0.5, 0.3)])
B = _skill("b", [("left", -1.0, -1.0, 0.2), ("right", 1.0, -0.1, 0.3)])
KW = {"n_tests": 4, "max_trials": 2, "seed": 0}


@pytest.fixture(scope="module")
def result() -> CommonSRUResult:
    return find_common_srus(A, ENV_A, B, ENV_B, workers=0, **KW)


def test_the_toy_skills_pass_their_tasks_and_the_bad_merge_breaks_task_a():
    for sk, env in ((A, ENV_A), (B, ENV_B)):
        assert run_tests(sk, env, workers=0, **KW).achievement_rate == 1.0
    bad = merge_srus(A.srus[0], B.srus[0], "left")
    broken = Skill("a", A.stimuli, A.responses, (bad, A.srus[1]))
    assert run_tests(broken, ENV_A, workers=0, **KW).achievement_rate < 1.0


def test_a_merge_that_keeps_both_tasks_is_accepted_one_that_breaks_a_task_is_reverted(result):
    assert [(v.pair.name_a, v.pair.name_b) for v in result.accepted] == [("right", "right")]
    assert [(v.pair.name_a, v.pair.name_b) for v in result.rejected] == [("left", "left")]
    good, bad = result.accepted[0], result.rejected[0]
    assert good.accepted and good.rate_a == good.rate_b == 1.0
    assert not bad.accepted and bad.rate_a < 1.0
    assert bad.rate_b is None and bad.stats_b is None  # stop_early: task b not tested
    # the similarity is S_rule of the pair, found at the walk's first threshold
    S = similarity_matrix(A, B)
    assert good.pair.similarity == pytest.approx(S[1, 1])
    assert good.pair.threshold == math.floor(S.max() * 100) / 100
    # the final skills keep the merged (eq 1) SRU at its position, the reverted pair as given
    merged = merge_srus(A.srus[1], B.srus[1], "right")
    assert result.skill_a.srus == (A.srus[0], merged)
    assert result.skill_b.srus == (B.srus[0], merged)
    assert result.skill_a.name == "a" and result.skill_b.name == "b"
    # one shared node in the graph, with provenance edges to the given SRUs
    g = result.graph
    assert g.shared_srus("a", "b") == ("a+b/right",)
    assert set(g.provenance("a+b/right")) == {"a/right", "b/right"}
    assert (result.pool_before, result.pool_after) == (4, 3)
    assert g.pool_size() == 3
    edge = g.graph.edges["a+b/right", "a/right"]
    assert edge["similarity"] == pytest.approx(good.pair.similarity)
    # the final rates are those of the last accepted verification
    assert (result.rate_a, result.rate_b) == (1.0, 1.0)
    assert result.baseline is not None
    assert [s.achievement_rate for s in result.baseline] == [1.0, 1.0]


def test_the_required_rate_decides(result):
    everything = find_common_srus(A, ENV_A, B, ENV_B, workers=0, required_rate=0.0, **KW)
    assert len(everything.accepted) == 2 and not everything.rejected
    assert (everything.pool_before, everything.pool_after) == (4, 2)
    assert everything.graph.shared_srus("a", "b") == ("a+b/left", "a+b/right")


def test_without_stop_early_both_tasks_are_tested(result):
    full = find_common_srus(A, ENV_A, B, ENV_B, workers=0, stop_early=False, **KW)
    bad = full.rejected[0]
    assert bad.rate_b is not None and bad.stats_b is not None
    # the same seeds: the verdicts agree with the short-cut run
    assert [v.figures()["rate_a"] for v in full.rejected] == \
        [v.figures()["rate_a"] for v in result.rejected]
    assert [v.pair for v in full.accepted] == [v.pair for v in result.accepted]


def test_without_baseline_and_nothing_accepted_the_rates_are_unknown():
    res = find_common_srus(A, ENV_A, B, ENV_B, workers=0, thresholds=[0.9],
                           check_baseline=False, **KW)
    assert res.baseline is None and not res.accepted and not res.rejected
    assert (res.rate_a, res.rate_b) == (None, None)
    assert res.skill_a == A and res.skill_b == B and res.pool_after == res.pool_before == 4
    with_baseline = find_common_srus(A, ENV_A, B, ENV_B, workers=0, thresholds=[0.9], **KW)
    assert (with_baseline.rate_a, with_baseline.rate_b) == (1.0, 1.0)


def test_the_threshold_walk_is_monotone(result):
    rows = result.thresholds
    ts = [r.threshold for r in rows]
    assert ts == sorted(ts, reverse=True)
    assert all(round(a - b, 6) == 0.01 for a, b in itertools.pairwise(ts))
    counts = [r.candidates for r in rows]
    assert counts == sorted(counts)
    assert [r.accepted for r in rows] == sorted(r.accepted for r in rows)
    assert sum(r.tested for r in rows) == len(result.accepted) + len(result.rejected)
    assert rows[-1].threshold == 0.0 and rows[-1].candidates == 2
    # the counts are those of the candidate search at each threshold
    for r in rows:
        assert r.candidates == len(common_sru_candidates(A, B, r.threshold))


def test_candidate_table_is_monotone_on_random_skills():
    rng = np.random.default_rng(7)
    vs = (Variable("p", 0.0, 1.0), Variable("q", 0.0, 1.0))

    def rand(name, n):
        return Skill(name, vs, (U,), tuple(
            SRU(tuple(Gaussian(float(m), float(s)) for m, s in
                      zip(rng.uniform(0, 1, 2), rng.uniform(0.05, 0.3, 2), strict=True)),
                (Gaussian(float(rng.uniform(-1, 1)), float(rng.uniform(0.1, 0.4))),), f"r{i}")
            for i in range(n)))

    a, b = rand("ellipse", 16), rand("circle", 8)
    table = candidate_table(a, b)
    ts = [t for t, _ in table]
    counts = [c for _, c in table]
    assert ts == list(default_thresholds(a, b))
    assert counts == sorted(counts) and counts[0] >= 1 and counts[-1] == 8
    assert ts[0] <= similarity_matrix(a, b).max() < ts[0] + 0.01
    given = candidate_table(a, b, [0.05, 0.4, 0.27])
    assert [t for t, _ in given] == [0.4, 0.27, 0.05]
    assert [c for _, c in given] == sorted(c for _, c in given)


def test_given_thresholds_are_walked_from_high_to_low():
    res = find_common_srus(A, ENV_A, B, ENV_B, workers=0, thresholds=[0.0, 0.9, 0.2],
                           check_baseline=False, **KW)
    assert [r.threshold for r in res.thresholds] == [0.9, 0.2, 0.0]
    assert [r.candidates for r in res.thresholds] == [0, 1, 2]
    assert res.accepted[0].pair.threshold == 0.2


def test_the_walk_stops_once_every_sru_is_decided():
    # a renamed copy: both pairs have S_rule 1, so the default walk ends at its first step
    copy = Skill("b", A.stimuli, A.responses, A.srus)
    res = find_common_srus(A, ENV_A, copy, ENV_A, workers=0, check_baseline=False, **KW)
    assert [(r.threshold, r.candidates, r.tested) for r in res.thresholds] == [(1.0, 2, 2)]
    assert res.n_common == 2 and res.pool_after == 2
    assert res.skill_a.srus == A.srus  # eq 1 of two equal sets is the set
    dup = find_common_srus(A, ENV_A, B, ENV_B, workers=0, required_rate=0.0,
                           thresholds=[0.0, 0.0], check_baseline=False, **KW)
    assert [r.threshold for r in dup.thresholds] == [0.0]  # duplicates collapse


def test_same_seed_same_result_serial_given_executor_and_two_workers(result):
    ex = InlineExecutor()
    given = find_common_srus(A, ENV_A, B, ENV_B, executor=ex, **KW)
    two = find_common_srus(A, ENV_A, B, ENV_B, workers=2, **KW)
    for other in (given, two):
        assert other.figures() == result.figures()
        assert other.skill_a == result.skill_a and other.skill_b == result.skill_b
        assert other.graph == result.graph
    other_seed = find_common_srus(A, ENV_A, B, ENV_B, workers=0, n_tests=4, max_trials=2,
                                  seed=1)
    assert other_seed.figures()["seed"] == 1


def test_figures_are_json_ready(result):
    f = result.figures()
    assert json.loads(json.dumps(f)) == f
    assert f["pool_before"] == 4 and f["pool_after"] == 3
    assert f["accepted"][0]["sru_a"] == "right" and f["accepted"][0]["accepted"] is True
    assert f["rejected"][0]["rate_b"] is None
    assert f["thresholds"][0]["threshold"] == result.thresholds[0].threshold
    assert result.n_common == 1


def test_sweeps_use_independent_seeds(result):
    seeds = {result.baseline[0].seed, result.baseline[1].seed, result.accepted[0].stats_a.seed,
             result.accepted[0].stats_b.seed, result.rejected[0].stats_a.seed}
    assert len(seeds) == 5


@pytest.mark.parametrize(
    ("args", "kwargs", "exc", "match"),
    [
        (("a", ENV_A, B, ENV_B), {}, TypeError, "skill_a: expected a rulebase.Skill"),
        ((A, ENV_A, A, ENV_B), {}, ValueError, "different names"),
        ((A, ENV_A, Skill("c", (Variable("y", -1.0, 1.0),), (U,), B.srus), ENV_B), {},
         ValueError, "same stimuli and responses"),
        ((A, "env", B, ENV_B), {}, TypeError, "env_a: expected a zero-argument"),
        ((A, ENV_A, B, ENV_B), {"thresholds": [1.5]}, ValueError, r"thresholds: .*\[0, 1\]"),
        ((A, ENV_A, B, ENV_B), {"thresholds": "0.3"}, TypeError, "thresholds"),
        ((A, ENV_A, B, ENV_B), {"thresholds": []}, ValueError, "at least one"),
        ((A, ENV_A, B, ENV_B), {"thresholds": [float("nan")]}, ValueError, "thresholds"),
        ((A, ENV_A, B, ENV_B), {"n_tests": 0}, ValueError, "n_tests: expected an integer"),
        ((A, ENV_A, B, ENV_B), {"max_trials": 1.5}, ValueError, "max_trials"),
        ((A, ENV_A, B, ENV_B), {"seed": -1}, ValueError, "seed"),
        ((A, ENV_A, B, ENV_B), {"required_rate": 1.2}, ValueError, "required_rate"),
        ((A, ENV_A, B, ENV_B), {"required_rate": True}, TypeError, "required_rate"),
        ((A, ENV_A, B, ENV_B), {"method": "jaccard"}, ValueError, "method"),
        ((A, ENV_A, B, ENV_B), {"params": {"beta": 0.1}}, TypeError, "RefineParams"),
        ((A, ENV_A, B, ENV_B), {"stop_early": "yes"}, TypeError, "stop_early"),
    ],
)
def test_bad_inputs_are_clear_errors(args, kwargs, exc, match):
    with pytest.raises(exc, match=match):
        find_common_srus(*args, **{"workers": 0, "n_tests": 1, "max_trials": 1, **kwargs})


def test_an_environment_that_does_not_fit_the_skills_fails_early():
    from toyenv import make_band_2d

    with pytest.raises(ValueError, match="expected"):
        find_common_srus(A, make_band_2d, B, ENV_B, workers=0, n_tests=1, max_trials=1)


def test_candidate_table_rejects_bad_inputs():
    with pytest.raises(ValueError, match="method"):
        candidate_table(A, B, method="x")
    with pytest.raises(ValueError, match="lowest"):
        default_thresholds(A, B, lowest=2.0)


def test_rematch_offers_a_reverted_srus_other_partners():
    # a third SRU in b: once (left, left) is reverted, a's left SRU is free again
    b3 = _skill("b", [("left", -1.0, -1.0, 0.2), ("right", 1.0, -0.1, 0.3),
                      ("mid", 0.0, -0.3, 0.3)])
    assert run_tests(b3, ENV_B, workers=0, **KW).achievement_rate == 1.0
    fixed = find_common_srus(A, ENV_A, b3, ENV_B, workers=0, check_baseline=False, **KW)
    again = find_common_srus(A, ENV_A, b3, ENV_B, workers=0, check_baseline=False,
                             rematch=True, **KW)

    def tried(res):
        return [(v.pair.name_a, v.pair.name_b) for v in res.accepted + res.rejected]

    assert ("left", "left") in [(v.pair.name_a, v.pair.name_b) for v in fixed.rejected]
    assert [a for a, _ in tried(fixed)].count("left") == 1
    assert [a for a, _ in tried(again)].count("left") >= 2  # offered another partner
    assert set(tried(fixed)) <= set(tried(again))
    assert sum(r.tested for r in again.thresholds) == len(tried(again)) > len(tried(fixed))
    # no SRU is shared twice, every kept pair passed both tasks
    shared = [v.pair for v in again.accepted]
    assert len({p.index_a for p in shared}) == len(shared) == len({p.index_b for p in shared})
    assert all(v.rate_a == v.rate_b == 1.0 for v in again.accepted)
    assert again.pool_after == 5 - len(shared)


def test_without_rejections_rematch_changes_nothing():
    fixed = find_common_srus(A, ENV_A, B, ENV_B, workers=0, required_rate=0.0, **KW)
    again = find_common_srus(A, ENV_A, B, ENV_B, workers=0, required_rate=0.0, rematch=True,
                             **KW)
    assert again.figures() == fixed.figures()
    assert again.graph == fixed.graph
