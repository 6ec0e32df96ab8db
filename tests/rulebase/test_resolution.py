"""The resolution binary tree (T1-T11): shape, balance, eq-1 merging, levels, errors."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from skill_strategies import random_skill

from rulebase import SRU, Gaussian, Skill, SkillGraph, Variable, merge_srus
from rulebase.resolution import (
    level_sizes,
    reduce_skill,
    resolution_levels,
    resolution_provenance,
    resolution_tree,
    tree_levels,
)


def hallway_like(n: int, seed: int = 0) -> Skill:
    """n SRUs over 4 stimuli with very different physical ranges and 2 responses."""
    rng = np.random.default_rng(seed)
    st = (Variable("right", 0.0, 4.0, "m"), Variable("left", 0.0, 4.0, "m"),
          Variable("centre", 0.0, 8.0, "m"), Variable("theta", -90.0, 90.0, "deg"))
    rs = (Variable("turn", -1.0, 1.0, "rad/s"), Variable("speed", 0.0, 1.2, "m/s"))

    def sets(vs):
        return tuple(Gaussian(float(rng.uniform(v.low, v.high)),
                              float(rng.uniform(0.05, 0.3) * v.span)) for v in vs)

    srus = tuple(SRU(sets(st), sets(rs), f"r{k}") for k in range(n))
    return Skill("hallway", st, rs, srus)


def one_d(means, name="line", sigma=0.05) -> Skill:
    x, y = Variable("x", 0.0, 1.0), Variable("y", 0.0, 1.0)
    return Skill(name, (x,), (y,), tuple(
        SRU((Gaussian(float(m), sigma),), (Gaussian(float(m), sigma),), f"s{i}")
        for i, m in enumerate(means)))


def children(T: nx.DiGraph, n: str) -> list[str]:
    return [f"{n}0", f"{n}1"] if f"{n}0" in T else []


def test_124_srus_give_128_leaves_4_dummies_and_halving_levels():
    sk = hallway_like(124)
    T = resolution_tree(sk, seed=3)
    leaves = [n for n in T if T.out_degree(n) == 0]
    assert len(leaves) == 128 and T.graph["n_leaves"] == 128
    assert sum(T.nodes[n]["dummy"] for n in leaves) == 4 == T.graph["n_dummies"]
    assert all(T.nodes[n]["depth"] == 7 for n in leaves)
    assert not any(d["dummy"] for n, d in T.nodes(data=True) if d["depth"] < 7)
    for depth in range(8):
        nodes = [n for n, d in T.nodes(data=True) if d["depth"] == depth]
        assert len(nodes) == 2**depth
        assert {T.nodes[n]["level"] for n in nodes} == {2**depth}
    levels = resolution_levels(sk, seed=3)
    assert list(levels) == [128, 64, 32, 16, 8, 4, 2, 1]
    assert {k: v.n_srus for k, v in levels.items()} == {128: 124, 64: 64, 32: 32, 16: 16, 8: 8,
                                                        4: 4, 2: 2, 1: 1}
    assert levels[128] == sk
    for v in levels.values():
        assert (v.name, v.stimuli, v.responses, v.and_op, v.or_op) == (
            sk.name, sk.stimuli, sk.responses, sk.and_op, sk.or_op)


def test_15_srus_give_16_leaves_with_one_dummy_fig5():
    T = resolution_tree(hallway_like(15, seed=1), seed=0)
    assert T.graph["levels"] == (16, 8, 4, 2, 1)
    assert T.graph["n_leaves"] == 16 and T.graph["n_dummies"] == 1
    assert [len(T.nodes[c]["members"]) for c in children(T, "r")] == [7, 8]  # "8 and 7"


@pytest.mark.parametrize("n", [1, 2, 3, 5, 7, 8, 9, 15, 16, 17, 31, 33, 64, 100, 124, 129])
def test_siblings_differ_by_at_most_one_and_partition_their_parent(n):
    sk = random_skill(n, p=3, k=n)
    T = resolution_tree(sk, seed=n)
    assert T.graph["n_leaves"] == (2 ** math.ceil(math.log2(n)) if n > 1 else 1)
    assert T.graph["n_dummies"] == T.graph["n_leaves"] - n
    assert sorted(T.nodes["r"]["members"]) == list(range(n))
    for node in T:
        kids = children(T, node)
        if not kids:
            assert len(T.nodes[node]["members"]) <= 1
            continue
        left, right = (T.nodes[c]["members"] for c in kids)
        assert len(right) - len(left) in (0, 1)
        assert sorted(left + right) == sorted(T.nodes[node]["members"])
        assert not set(left) & set(right)


def test_every_parent_is_eq1_of_its_children_and_dummy_pairs_copy():
    sk = hallway_like(124, seed=5)
    T = resolution_tree(sk, seed=1)
    n_copies = 0
    for node in T:
        kids = children(T, node)
        if not kids:
            d = T.nodes[node]
            assert d["dummy"] or d["sru"] is sk.srus[d["members"][0]]
            continue
        left, right = (T.nodes[c]["sru"] for c in kids)
        parent = T.nodes[node]["sru"]
        if left is not None and right is not None:
            assert parent == merge_srus(left, right, parent.name)
        else:
            only = left if left is not None else right
            assert (parent.premise, parent.consequent) == (only.premise, only.consequent)
            n_copies += 1
    assert n_copies == 4


def test_a_level_is_exactly_the_merges_of_the_level_below():
    sk = hallway_like(124, seed=2)
    T = resolution_tree(sk, seed=4)
    levels = tree_levels(T)
    assert levels == resolution_levels(sk, seed=4)
    for level in [64, 32, 16, 8, 4, 2, 1]:
        below = {s.name: s for s in levels[2 * level].srus}
        nodes = sorted(n for n, d in T.nodes(data=True) if d["level"] == level)
        got = levels[level].srus
        assert len(got) == level == len(nodes)
        for sru, node in zip(got, nodes, strict=True):
            kids = [below[T.nodes[c]["name"]] for c in children(T, node) if not T.nodes[c]["dummy"]]
            want = merge_srus(*kids, sru.name) if len(kids) == 2 else kids[0]
            assert (sru.premise, sru.consequent) == (want.premise, want.consequent)
            assert sru.name == f"L{level}_{nodes.index(node)}"
    assert reduce_skill(sk, 8, seed=4) == levels[8]
    assert reduce_skill(sk, 128, seed=4) is sk


def test_same_seed_same_tree_and_generator_seeds():
    sk = hallway_like(60, seed=9)

    def snapshot(T):
        return ({n: (d["members"], d["sru"], d["level"]) for n, d in T.nodes(data=True)},
                sorted(T.edges))

    assert snapshot(resolution_tree(sk, seed=11)) == snapshot(resolution_tree(sk, seed=11))
    a = resolution_tree(sk, seed=np.random.default_rng(5))
    assert snapshot(a) == snapshot(resolution_tree(sk, seed=np.random.default_rng(5)))


def test_tree_is_frozen_and_input_skill_unchanged():
    sk = hallway_like(20)
    before = repr(sk)
    T = resolution_tree(sk, seed=0)
    with pytest.raises(nx.NetworkXError):
        T.add_node("x")
    assert repr(sk) == before


def test_two_means_separates_clear_clusters():
    rng = np.random.default_rng(0)
    means = np.concatenate([rng.uniform(0.0, 0.1, 8), rng.uniform(0.9, 1.0, 8)])
    T = resolution_tree(one_d(means), seed=0)
    groups = {frozenset(T.nodes[c]["members"]) for c in children(T, "r")}
    assert groups == {frozenset(range(8)), frozenset(range(8, 16))}


def test_rebalancing_moves_the_donors_nearest_to_the_receiving_cluster():
    # 10 SRUs near 0, 6 near 1: two of the first (the largest, 0.09 and 0.08) must move
    means = [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09,
             0.9, 0.91, 0.92, 0.93, 0.94, 0.95]
    T = resolution_tree(one_d(means), seed=0)
    left, right = (set(T.nodes[c]["members"]) for c in children(T, "r"))
    assert len(left) == len(right) == 8
    assert {8, 9} | set(range(10, 16)) in (left, right)


def test_distances_use_normalised_premise_means():
    # stimulus a (range [0, 1]) has two clear groups; stimulus b (range [0, 1000]) spreads
    # its means over [0, 50]: larger in physical units, 1/20 of its range once normalised
    rng = np.random.default_rng(1)
    a, b, y = Variable("a", 0.0, 1.0), Variable("b", 0.0, 1000.0), Variable("y", 0.0, 1.0)
    group = np.repeat([0.0, 1.0], 6)
    srus = tuple(SRU((Gaussian(float(g), 0.1), Gaussian(float(rng.uniform(0, 50)), 10.0)),
                     (Gaussian(0.5, 0.1),), f"s{i}") for i, g in enumerate(group))
    T = resolution_tree(Skill("norm", (a, b), (y,), srus), seed=0)
    assert {frozenset(T.nodes[c]["members"]) for c in children(T, "r")} == {
        frozenset(range(6)), frozenset(range(6, 12))}


def test_ranges_choose_the_normalisation_of_the_distance():
    # a: two groups 0.2 apart in a range of 10; b: two other groups 0.8 apart in [0, 1].
    # Over the variables' ranges b decides the first split; over a's data range (0.2 wide)
    # a does.
    a, b, y = Variable("a", 0.0, 10.0), Variable("b", 0.0, 1.0), Variable("y", 0.0, 1.0)
    ga, gb = np.tile([0.0, 0.2], 4), np.repeat([0.1, 0.9], 4)
    srus = tuple(SRU((Gaussian(float(u), 0.1), Gaussian(float(v), 0.1)), (Gaussian(0.5, 0.1),),
                     f"s{i}") for i, (u, v) in enumerate(zip(ga, gb, strict=True)))
    sk = Skill("ranges", (a, b), (y,), srus)
    default = resolution_tree(sk, seed=0)
    split = {frozenset(default.nodes[c]["members"]) for c in children(default, "r")}
    assert split == {frozenset(range(4)), frozenset(range(4, 8))}  # by b
    T = resolution_tree(sk, seed=0, ranges=[[0.0, 0.2], [0.0, 1.0]])
    assert {frozenset(T.nodes[c]["members"]) for c in children(T, "r")} == {
        frozenset({0, 2, 4, 6}), frozenset({1, 3, 5, 7})}  # by a
    given = resolution_tree(sk, seed=0, ranges=[[0.0, 10.0], [0.0, 1.0]])
    assert ({n: d["members"] for n, d in given.nodes(data=True)}  # the variables' ranges
            == {n: d["members"] for n, d in default.nodes(data=True)})  # are the default
    for bad, match in (([[0.0, 1.0]], r"shape \(2, 2\)"), ([[1.0, 0.0], [0.0, 1.0]], "high > low"),
                       ([[0.0, np.inf], [0.0, 1.0]], "finite"), ("wide", "numbers")):
        with pytest.raises(ValueError, match=match):
            resolution_tree(sk, seed=0, ranges=bad)


def test_coincident_srus_still_split_evenly():
    T = resolution_tree(one_d([0.5] * 5), seed=0)
    assert T.graph["n_leaves"] == 8 and T.graph["n_dummies"] == 3
    assert [len(T.nodes[c]["members"]) for c in children(T, "r")] == [2, 3]
    assert T.nodes["r"]["sru"].premise == (Gaussian(0.5, 0.05),)


def test_single_sru_is_its_own_tree():
    sk = one_d([0.3])
    T = resolution_tree(sk, seed=0)
    assert list(T) == ["r"] and T.nodes["r"]["sru"] == sk.srus[0]
    assert resolution_levels(sk) == {1: sk}
    assert level_sizes(1) == (1,) and level_sizes(124)[0] == 128 and level_sizes(128)[0] == 128


def test_bad_input_is_refused_clearly():
    with pytest.raises(TypeError, match="expected a Skill"):
        resolution_tree([SRU((Gaussian(0, 1),), (Gaussian(0, 1),))])
    with pytest.raises(TypeError, match="expected a Skill"):
        resolution_levels(None)
    with pytest.raises(ValueError, match="at least one SRU"):  # an empty skill cannot exist
        Skill("empty", (Variable("x", 0, 1),), (Variable("y", 0, 1),), ())
    sk = hallway_like(124)
    with pytest.raises(ValueError, match=r"levels \[128, 64, 32, 16, 8, 4, 2, 1\].*but got 10"):
        reduce_skill(sk, 10)
    with pytest.raises(ValueError, match="but got 124"):
        reduce_skill(sk, 124)
    for bad in (8.0, True, "8"):
        with pytest.raises(TypeError, match="expected an int"):
            reduce_skill(sk, bad)
    with pytest.raises(ValueError, match="restarts"):
        resolution_tree(sk, restarts=0)
    with pytest.raises(TypeError, match="tree from resolution_tree"):
        tree_levels(nx.DiGraph())


def test_provenance_edges_in_the_skill_graph():
    sk = hallway_like(30)
    T = resolution_tree(sk, seed=0)
    small = reduce_skill(sk, 8, seed=0)
    for held in (sk, small):
        g = SkillGraph.from_skills(held, one_d([0.1, 0.2], name="other"))
        before = g.to_node_link()
        h = resolution_provenance(g, T)
        assert g.to_node_link() == before  # input unchanged
        assert h.pool_size() == g.pool_size() and h.skill("hallway") == held
        real = [n for n, d in T.nodes(data=True) if not d["dummy"]]
        assert sum(1 for n in h.graph if n.startswith("hallway/")) == len(real)
        for n in real:
            node = f"hallway/{T.nodes[n]['name']}"
            assert h.sru(node) == T.nodes[n]["sru"]
            want = sorted(f"hallway/{T.nodes[c]['name']}" for c in children(T, n)
                          if not T.nodes[c]["dummy"])
            assert list(h.provenance(node)) == want
            for c in want:
                assert h.graph.edges[node, c]["rbt_level"] == T.nodes[n]["level"]
    with pytest.raises(ValueError, match="match none"):
        resolution_provenance(SkillGraph.from_skills(hallway_like(30, seed=8)), T)
    with pytest.raises(KeyError):
        resolution_provenance(SkillGraph.from_skills(one_d([0.1])), T)
