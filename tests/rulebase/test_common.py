"""Common-SRU candidates (greedy one-to-one by S_rule) and merging them in the skill graph."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from skill_strategies import random_skill

from rulebase import SRU, Gaussian, Skill, SkillGraph, Variable, merge_srus, rule_similarity
from rulebase.common import (
    CommonPair,
    common_sru_candidates,
    merge_common,
    similarity_matrix,
)


def pair_of_skills(seed: int, ka: int = 8, kb: int = 16) -> tuple[Skill, Skill]:
    a = replace(random_skill(seed, p=2, q=2, k=ka), name="circle")
    b = replace(random_skill(seed + 1000, p=2, q=2, k=kb), name="ellipse")
    return a, b


def brute_force(a: Skill, b: Skill, threshold: float, method: str = "lin-lee"):
    """Reference: all pairs by rule_similarity, sorted, matched greedily in pure Python."""
    cands = sorted(
        ((-rule_similarity(x, y, method), i, j) for i, x in enumerate(a.srus)
         for j, y in enumerate(b.srus)),
    )
    used_a, used_b, out = set(), set(), []
    for s, i, j in cands:
        if -s >= threshold and i not in used_a and j not in used_b:
            used_a.add(i)
            used_b.add(j)
            out.append((i, j))
    return out


@pytest.mark.parametrize("method", ["lin-lee", "exact"])
def test_similarity_matrix_is_rule_similarity(method):
    a, b = pair_of_skills(1)
    S = similarity_matrix(a, b, method)
    assert S.shape == (8, 16)
    want = np.array([[rule_similarity(x, y, method) for y in b.srus] for x in a.srus])
    np.testing.assert_allclose(S, want, rtol=0, atol=1e-15)


@pytest.mark.parametrize("seed", range(5))
def test_candidates_match_a_brute_force_greedy_matching(seed):
    a, b = pair_of_skills(seed, 12, 9)
    for t in (0.0, 0.05, 0.1, 0.2, 0.3):
        got = common_sru_candidates(a, b, t)
        assert [(p.index_a, p.index_b) for p in got] == brute_force(a, b, t)
        for p in got:
            assert p.similarity >= t and p.threshold == t
            assert (p.name_a, p.name_b) == (a.srus[p.index_a].name, b.srus[p.index_b].name)
            want = rule_similarity(a.srus[p.index_a], b.srus[p.index_b])
            assert p.similarity == pytest.approx(want, abs=1e-15)
        assert len({p.index_a for p in got}) == len(got) == len({p.index_b for p in got})
        sims = [p.similarity for p in got]
        assert sims == sorted(sims, reverse=True)


def test_a_given_similarity_matrix_gives_the_same_candidates():
    a, b = pair_of_skills(3, 12, 9)
    for method in ("lin-lee", "exact"):
        S = similarity_matrix(a, b, method)
        for t in (0.0, 0.1, 0.3):
            assert (common_sru_candidates(a, b, t, similarity=S)
                    == common_sru_candidates(a, b, t, method))
    with pytest.raises(ValueError, match=r"expected shape \(12, 9\), but got \(9, 12\)"):
        common_sru_candidates(a, b, 0.1, similarity=S.T)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), t1=st.floats(0, 1), t2=st.floats(0, 1),
       method=st.sampled_from(["lin-lee", "exact"]))
def test_lowering_the_threshold_never_loses_candidates(seed, t1, t2, method):
    a, b = pair_of_skills(seed, 6, 7)
    lo, hi = sorted((t1, t2))
    at_lo = common_sru_candidates(a, b, lo, method)
    at_hi = common_sru_candidates(a, b, hi, method)
    assert len(at_lo) >= len(at_hi)
    # the matching at the higher threshold is a prefix of the one at the lower
    key = [(p.index_a, p.index_b) for p in at_lo]
    assert key[: len(at_hi)] == [(p.index_a, p.index_b) for p in at_hi]


def test_threshold_sweep_is_monotone_and_reaches_every_sru_at_zero():
    a, b = pair_of_skills(7)
    counts = [len(common_sru_candidates(a, b, t)) for t in np.linspace(1.0, 0.0, 101)]
    assert counts == sorted(counts)
    assert counts[-1] == min(a.n_srus, b.n_srus) == 8


def test_a_skill_with_itself_pairs_every_sru_with_its_copy_at_threshold_one():
    base = random_skill(3, p=4, q=2, k=40)
    # a duplicate SRU (a tie of S_rule = 1) must still pair with its own copy
    srus = (*base.srus, SRU(base.srus[5].premise, base.srus[5].consequent, "dup"))
    sk = replace(base, srus=srus)
    for method in ("lin-lee", "exact"):
        pairs = common_sru_candidates(sk, sk, 1.0, method)
        assert [(p.index_a, p.index_b) for p in pairs] == [(i, i) for i in range(sk.n_srus)]
        assert all(p.similarity == 1.0 for p in pairs)


def test_candidates_do_not_mutate_inputs():
    a, b = pair_of_skills(2)
    ra, rb = repr(a), repr(b)
    common_sru_candidates(a, b, 0.1)
    assert (repr(a), repr(b)) == (ra, rb)


def test_merge_common_shares_the_merged_sru_and_keeps_provenance():
    a, b = pair_of_skills(4)
    g = SkillGraph.from_skills(a, b)
    snapshot = g.to_node_link()
    pairs = common_sru_candidates(a, b, 0.0)
    assert len(pairs) == 8
    h = merge_common(g, "circle", "ellipse", pairs)
    assert g.to_node_link() == snapshot and g.pool_size() == 24  # input unchanged
    assert h.pool_size() == 16  # the paper's Exp 2: 16 SRUs instead of 24
    assert len(h.shared_srus("circle", "ellipse")) == 8
    ha, hb = h.skill("circle"), h.skill("ellipse")
    assert (ha.n_srus, hb.n_srus) == (8, 16)
    for p in pairs:
        merged = merge_srus(a.srus[p.index_a], b.srus[p.index_b], name="m")
        for sk, idx in ((ha, p.index_a), (hb, p.index_b)):
            got = sk.srus[idx]  # at the replaced SRU's position
            assert (got.premise, got.consequent) == (merged.premise, merged.consequent)
        node = h.srus("circle")[p.index_a]
        name = p.name_a if p.name_a == p.name_b else f"{p.name_a}-{p.name_b}"
        assert node == h.srus("ellipse")[p.index_b] == f"circle+ellipse/{name}"
        assert h.owners(node) == ("circle", "ellipse")
        olds = (f"circle/{p.name_a}", f"ellipse/{p.name_b}")
        assert h.provenance(node) == olds
        for old in olds:
            e = h.graph.edges[node, old]
            assert (e["kind"], e["similarity"]) == ("merged_from", p.similarity)
            assert e["threshold"] == 0.0
            assert h.owners(old) == ()
    untouched = [i for i in range(16) if i not in {p.index_b for p in pairs}]
    assert [hb.srus[i] for i in untouched] == [b.srus[i] for i in untouched]


def test_merge_common_partial_and_graphml_round_trip(tmp_path):
    a, b = pair_of_skills(5)
    g = SkillGraph.from_skills(a, b)
    pairs = common_sru_candidates(a, b, 0.2)[:3]
    h = merge_common(g, a, b, pairs)
    assert h.pool_size() == 24 - len(pairs)
    h.to_graphml(tmp_path / "m.graphml")
    assert SkillGraph.read_graphml(tmp_path / "m.graphml") == h


def test_merge_common_names_avoid_clashes():
    x, y = Variable("x", 0.0, 1.0), Variable("y", 0.0, 1.0)

    def sru(m, name):
        return SRU((Gaussian(m, 0.1),), (Gaussian(m, 0.1),), name)

    a = Skill("a", (x,), (y,), (sru(0.5, "r"), sru(0.1, "r-r")))
    b = Skill("b", (x,), (y,), (sru(0.52, "r"),))
    h = merge_common(SkillGraph.from_skills(a, b), "a", "b", common_sru_candidates(a, b, 0.5))
    assert h.skill("a").srus[0].name == "r"  # same name in both skills: kept
    c = Skill("c", (x,), (y,), (sru(0.52, "s"), sru(0.9, "r-r-s")))
    pair = CommonPair(1, "r-r", 0, "s", 0.3, 0.3)  # "r-r-s" stays in c: the merge is "r-r-s-2"
    h = merge_common(SkillGraph.from_skills(a, c), "a", "c", [pair])
    assert h.skill("a").srus[1].name == "r-r-s-2" == h.skill("c").srus[0].name
    assert h.srus("a")[1] == "a+c/r-r-s-2"


def test_different_variables_are_refused():
    a, b = pair_of_skills(1)
    renamed = replace(b, stimuli=(Variable("other", 0.0, 1.0), b.stimuli[1]))
    other_resp = replace(b, responses=(b.responses[0], Variable("z", -1.0, 1.0)))
    for bad in (renamed, other_resp):
        with pytest.raises(ValueError, match="same stimuli and responses"):
            common_sru_candidates(a, bad, 0.3)
        with pytest.raises(ValueError, match="same stimuli and responses"):
            similarity_matrix(a, bad)
        g = SkillGraph.from_skills(a, bad)
        with pytest.raises(ValueError, match="same stimuli and responses"):
            merge_common(g, "circle", "ellipse", [])


def test_bad_thresholds_methods_and_pairs_are_refused():
    a, b = pair_of_skills(1)
    for t in (-0.01, 1.01, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="threshold"):
            common_sru_candidates(a, b, t)
    with pytest.raises(TypeError, match="threshold"):
        common_sru_candidates(a, b, "0.3")
    with pytest.raises(ValueError, match="similarity method"):
        common_sru_candidates(a, b, 0.3, method="jaccard")
    with pytest.raises(TypeError, match="Skill"):
        common_sru_candidates(a.srus, b, 0.3)
    g = SkillGraph.from_skills(a, b)
    good = common_sru_candidates(a, b, 0.0)[0]
    with pytest.raises(ValueError, match="threshold"):
        merge_common(g, "circle", "ellipse", [replace(good, threshold=2.0)])
    with pytest.raises(ValueError, match="expected an SRU of skill 'circle'"):
        merge_common(g, "circle", "ellipse", [replace(good, name_a="nope")])
    with pytest.raises(ValueError, match="repeats"):
        merge_common(g, "circle", "ellipse", [good, replace(good, name_b=b.srus[0].name)
                                              if good.name_b != b.srus[0].name
                                              else replace(good, name_b=b.srus[1].name)])
    with pytest.raises(ValueError, match="two different skills"):
        merge_common(g, "circle", "circle", [])
    with pytest.raises(KeyError):
        merge_common(g, "circle", "square", [])
    with pytest.raises(TypeError, match="CommonPair"):
        merge_common(g, "circle", "ellipse", [(0, 1)])
    h = merge_common(g, "circle", "ellipse", [good])
    shared = h.skill("circle").srus[good.index_a].name
    with pytest.raises(ValueError, match="already shared"):
        merge_common(h, "circle", "ellipse", [CommonPair(good.index_a, shared, good.index_b, shared,
                                                         1.0, 0.5)])
