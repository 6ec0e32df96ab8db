"""Resolution control: the resolution binary tree (RBT) of Lin & Lee's §3.2, steps T1-T11.

The top-down procedure (T1-T8) splits the SRUs recursively into two clusters of sizes
that differ by at most one, by 2-means over the SRUs' premise means; the bottom-up
procedure (T9-T11) merges sibling SRUs with eq 1 from the leaves to the root, so that
every depth of the tree is the skill at one resolution: 128, 64, ..., 2, 1 SRUs for a
skill of 124.

Readings of the paper (research/falcon.md §5 items 5-9, with the details they leave open):

- *Distance* (T2).  Euclidean distance between the SRUs' premise means, each stimulus
  normalised, ``(m - low) / (high - low)``, so that no stimulus dominates by its unit.
  By default ``low, high`` is the variable's range; ``ranges=`` gives others, such as the
  range of the training data (falcon.md 5, item 4: "scale every variable to [0, 1] over the
  training data", as the paper's Table I is normalised "by real data"), which experiment 1
  uses: a laser's 0-8 m range squeezes a 2 m hallway's wall distances into a quarter of
  the unit, and the clusters then follow the long centre range instead of the walls.
  Only the premise counts: the paper groups "SRUs whose locations are measured in the
  perceptual-stimuli space".
- *T1* (item 5).  The two initial centres are two distinct SRUs drawn by
  ``np.random.default_rng(seed)``; the 2-means runs from ``restarts`` (10) such draws and
  keeps the lowest error ``E`` (the first on ties; repeated draws are computed once).  One
  generator serves the whole tree, consumed in depth-first order, so a seed gives one tree.
  ``seed=None`` draws fresh entropy (a different tree each call).  A cluster of two SRUs
  is split without drawing (every 2-means parts them): the lower index goes left.
- *T2-T4*.  Ties of distance go to cluster(1).  Centres are the mean of their members; a
  cluster left empty keeps its centre.  ``E`` is the sum of the (unsquared) distances of
  the SRUs to their centres, computed after the centre update, as T4 writes it.
- *T5* (item 6; tau_1, tau_2 are undefined and ``|E| <= tau_2`` may never hold).  Stop
  when the assignment stops changing, when ``|E - E_previous| <= tol`` (1e-9), or after
  ``max_iter`` (100) iterations.
- *T6-T7* (item 7, and one step further).  The 2-means labels come from T1's random order
  and mean nothing, so the larger cluster is first named cluster(2); then ``dN = |c1| -
  |c2| <= 0`` and T7's ELSE branch moves ``floor(|dN| / 2)`` SRUs from cluster(2) to
  cluster(1), leaving ``|c2| - |c1|`` in {0, 1}.  Read literally, T7's THEN branch would
  move ``ceil(dN / 2)`` SRUs when cluster(1) happens to be the larger, one more than
  needed for odd ``dN`` (with ``dN = 1`` it would tear an SRU from its natural cluster
  where renaming the two suffices).  SRUs move one at a time; each time the donor SRU
  nearest to any SRU of the receiving cluster moves (the lowest index on ties; to an empty
  receiving cluster, the donor nearest its centre).
- *T8* (item 8).  Every node is split down to depth ``L = ceil(log2 n)``; cluster(1) is the
  left child, cluster(2) the right.  A singleton above depth ``L`` splits into
  ``(dummy, itself)``.  Balanced splits make every node above depth ``L`` non-empty, and
  the ``2**L - n`` dummies are leaves: 124 SRUs give 128 leaves with 4 dummies, 15 give 16
  with 1 (the paper's Fig. 5).
- *T9-T11* (item 9).  A parent's SRU is eq 1 (:func:`rulebase.merge_srus`, unweighted) of
  its two children's, every premise and consequent set; ``(dummy, SRU)`` gives a copy of
  the SRU.  Eq 1 commutes with the affine map to normalised units (means map affinely,
  widths scale by the range), so merging in physical units is merging in normalised ones.
- *Levels*.  Depth ``d`` holds ``2**d`` nodes, its *level*.  The bottom level is the
  skill itself (its SRUs, names and order, dummies dropped); the SRUs of level ``k < 2**L``
  are named ``L<k>_<i>``, ``i`` counting the level's nodes left to right.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import networkx as nx
import numpy as np

from .constraints import Interval, check
from .graph import SkillGraph, sru_attributes, sru_node_id
from .similarity import merge_srus
from .skill import SRU, Skill
from .types import FloatArray, IntArray

__all__ = [
    "level_sizes",
    "reduce_skill",
    "resolution_levels",
    "resolution_provenance",
    "resolution_tree",
    "tree_levels",
]

ROOT = "r"


def level_sizes(n_srus: int) -> tuple[int, ...]:
    """The levels of the RBT of ``n_srus`` SRUs, largest first: ``2**L, ..., 2, 1``.

    Examples
    --------
    >>> level_sizes(124)
    (128, 64, 32, 16, 8, 4, 2, 1)
    >>> level_sizes(1)
    (1,)
    """
    depth = max(0, math.ceil(math.log2(n_srus)))
    return tuple(2**d for d in range(depth, -1, -1))


def _distances(X: FloatArray, centres: FloatArray) -> FloatArray:
    """Euclidean distances of the rows of ``X`` (n, p) to two centres (2, p): (n, 2)."""
    diff0 = X - centres[0]
    diff1 = X - centres[1]
    return np.sqrt(np.stack([np.einsum("ij,ij->i", diff0, diff0),
                             np.einsum("ij,ij->i", diff1, diff1)], axis=1))


def _two_means(
    X: FloatArray, i: int, j: int, max_iter: int, tol: float
) -> tuple[IntArray, float, FloatArray]:
    """T2-T5 from the initial centres ``X[i]``, ``X[j]``: labels (0/1), error E, centres."""
    n = len(X)
    rows = np.arange(n)
    centres = X[[i, j]].copy()
    d = _distances(X, centres)
    labels: IntArray | None = None
    e_prev = math.inf
    e = 0.0
    for _ in range(max_iter):
        new = (d[:, 1] < d[:, 0]).astype(np.intp)  # T2, ties: cluster(1)
        changed = labels is None or not np.array_equal(new, labels)
        labels = new
        w = labels.astype(np.float64)
        k1 = float(w.sum())
        if k1 < n:  # T3; an empty cluster keeps its centre
            centres[0] = ((1.0 - w) @ X) / (n - k1)
        if k1 > 0:
            centres[1] = (w @ X) / k1
        d = _distances(X, centres)
        e = float(d[rows, labels].sum())  # T4
        if not changed or abs(e - e_prev) <= tol:  # T5
            break
        e_prev = e
    assert labels is not None  # max_iter >= 1 is checked by the caller
    return labels, e, centres


def _split(
    X: FloatArray, rng: np.random.Generator, restarts: int, max_iter: int, tol: float
) -> tuple[IntArray, IntArray]:
    """T1-T7 on the rows of ``X``: local indices of cluster(1) and cluster(2)."""
    n = len(X)
    if n == 2:  # every 2-means of two SRUs parts them; no need to draw
        return np.array([0]), np.array([1])
    cache: dict[tuple[int, int], tuple[IntArray, float, FloatArray]] = {}
    best: tuple[IntArray, float, FloatArray] | None = None
    for _ in range(restarts):
        i = int(rng.integers(n))  # T1: two distinct SRUs
        j = int(rng.integers(n - 1))
        j += j >= i
        if (i, j) not in cache:
            cache[(i, j)] = _two_means(X, i, j, max_iter, tol)
        if best is None or cache[(i, j)][1] < best[1]:
            best = cache[(i, j)]
    assert best is not None  # restarts >= 1 is checked by the caller
    labels, _, centres = best
    member = [labels == 0, labels == 1]
    if member[0].sum() > member[1].sum():  # the larger cluster is cluster(2): fewest moves
        member, centres = member[::-1], centres[::-1]
    dn = int(member[0].sum() - member[1].sum())  # T6, now <= 0
    donor, recv, moves = 1, 0, (-dn) // 2  # T7: floor(|dN| / 2) from cluster(2) to cluster(1)
    if moves:
        D = np.sqrt(((X[:, None, :] - X[None, :, :]) ** 2).sum(axis=2))  # (n, n)
        if member[recv].any():
            near = D[:, member[recv]].min(axis=1)
        else:
            near = np.sqrt(((X - centres[recv]) ** 2).sum(axis=1))
        for _ in range(moves):
            cand = np.where(member[donor], near, np.inf)
            k = int(np.argmin(cand))  # first index on ties
            member[donor][k], member[recv][k] = False, True
            near = np.minimum(near, D[:, k])
    return np.flatnonzero(member[0]), np.flatnonzero(member[1])


def resolution_tree(
    skill: Skill,
    seed: int | np.random.Generator | None = None,
    *,
    restarts: int = 10,
    max_iter: int = 100,
    tol: float = 1e-9,
    ranges: Any = None,
) -> nx.DiGraph:
    """The resolution binary tree of ``skill`` (steps T1-T11; readings in the module docstring).

    Parameters
    ----------
    skill : Skill
        The skill to reduce, with ``n`` SRUs.
    seed : int, numpy Generator or None
        Seeds T1's random initial centres; the same seed gives the same tree.
    restarts : int
        2-means restarts per split (T1), the best by lowest error E is kept.
    max_iter, tol : int, float
        T5's stopping rule: at most ``max_iter`` iterations, stop when ``|dE| <= tol``.
    ranges : array-like of shape (n_stimuli, 2), optional
        ``(low, high)`` of each stimulus for the normalised distance of T2 (default: the
        variables' ranges), e.g. ``np.c_[X.min(0), X.max(0)]`` of the training data ``X``.

    Returns
    -------
    networkx.DiGraph
        A frozen tree with edges parent -> child.  Node ids are paths: ``"r"`` the root,
        ``"r0"``/``"r1"`` its left (cluster(1)) and right (cluster(2)) children, and so on.
        Node attributes: ``depth`` (int), ``level`` (int, ``2**depth``, the number of nodes
        at that depth), ``dummy`` (bool), ``sru`` (the node's :class:`SRU`, ``None`` for a
        dummy), ``name`` (the SRU's name, ``""`` for a dummy), ``members`` (tuple of the
        indices, into ``skill.srus``, of the original SRUs below the node).  Edge attribute
        ``side`` (0 left, 1 right).  Graph attributes: ``skill``, ``seed``, ``depth`` (L),
        ``levels`` (``(2**L, ..., 1)``), ``n_leaves`` and ``n_dummies``.

    Examples
    --------
    >>> from rulebase import Gaussian, Variable, SRU, Skill
    >>> x, y = Variable("x", 0.0, 1.0), Variable("y", 0.0, 1.0)
    >>> sk = Skill("s", (x,), (y,), tuple(
    ...     SRU((Gaussian(v, 0.1),), (Gaussian(v, 0.1),), f"r{i}")
    ...     for i, v in enumerate([0.0, 0.1, 0.9])))
    >>> t = resolution_tree(sk, seed=0)
    >>> t.graph["levels"], t.graph["n_dummies"]
    ((4, 2, 1), 1)
    >>> [t.nodes[n]["members"] for n in ("r0", "r1")]  # cluster(1), cluster(2)
    [(2,), (0, 1)]
    >>> g = t.nodes["r"]["sru"].premise[0]  # eq 1 of (0.9, 0.1) and (0.05, 0.15)
    >>> round(g.mean, 6), round(g.sigma, 6)
    (0.475, 0.575)
    """
    if not isinstance(skill, Skill):
        raise TypeError(f"resolution_tree: expected a Skill, but got {type(skill).__name__}")
    for value, what in ((restarts, "restarts"), (max_iter, "max_iter")):
        check(value, Interval(int, 1, None, text="an int >= 1"), f"resolution_tree {what}")
    a = skill.arrays()
    low, span = _distance_scale(skill, ranges)
    X = (a.premise_mean - low) / span  # (n, p), normalised premise means
    rng = np.random.default_rng(seed)
    levels = level_sizes(skill.n_srus)
    depth_l = len(levels) - 1

    T = nx.DiGraph()

    def build(node: str, members: IntArray, depth: int) -> None:  # T8, depth first
        T.add_node(node, depth=depth, level=2**depth, members=tuple(int(m) for m in members))
        if depth == depth_l:
            if len(members) > 1:  # cannot happen: balanced splits leave 0 or 1 at depth L
                raise RuntimeError(f"RBT leaf {node!r} holds {len(members)} SRUs")
            return
        if len(members) == 0:
            parts = (members, members)
        elif len(members) == 1:
            parts = (members[:0], members)  # (dummy, itself)
        else:
            c1, c2 = _split(X[members], rng, restarts, max_iter, tol)
            parts = (members[c1], members[c2])
        for side, part in enumerate(parts):
            child = f"{node}{side}"
            build(child, part, depth + 1)
            T.add_edge(node, child, side=side)

    build(ROOT, np.arange(skill.n_srus), 0)

    # T9-T11: bottom-up, a depth at a time, left to right
    by_depth: dict[int, list[str]] = {}
    for n, d in T.nodes(data=True):
        by_depth.setdefault(d["depth"], []).append(n)
    for depth in range(depth_l, -1, -1):
        k = 0
        for n in sorted(by_depth[depth]):  # equal-length paths: lexicographic = left to right
            data = T.nodes[n]
            if depth == depth_l:
                sru = skill.srus[data["members"][0]] if data["members"] else None
            else:
                left, right = (T.nodes[f"{n}{s}"]["sru"] for s in (0, 1))
                name = f"L{2**depth}_{k}"
                if left is not None and right is not None:
                    sru = merge_srus(left, right, name)  # T10: eq 1
                elif left is not None or right is not None:
                    only = left if left is not None else right
                    assert only is not None
                    sru = SRU(only.premise, only.consequent, name)  # (dummy, SRU) -> copy
                else:
                    sru = None
            data["sru"] = sru
            data["dummy"] = sru is None
            data["name"] = sru.name if sru is not None else ""
            k += sru is not None
    n_dummies = sum(1 for n in by_depth[depth_l] if T.nodes[n]["dummy"])
    T.graph.update(
        skill=skill,
        seed=seed,
        depth=depth_l,
        levels=levels,
        n_leaves=2**depth_l,
        n_dummies=n_dummies,
    )
    return nx.freeze(T)


def _distance_scale(skill: Skill, ranges: Any) -> tuple[FloatArray, FloatArray]:
    """``(low, high - low)`` of each stimulus for T2's normalised distance."""
    if ranges is None:
        return (np.array([v.low for v in skill.stimuli]),
                np.array([v.span for v in skill.stimuli]))
    try:
        r = np.asarray(ranges, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"resolution_tree ranges: expected numbers of shape "
                         f"({len(skill.stimuli)}, 2), but got {ranges!r}") from exc
    if r.shape != (len(skill.stimuli), 2):
        raise ValueError(f"resolution_tree ranges: expected shape ({len(skill.stimuli)}, 2) "
                         f"(low, high per stimulus), but got {r.shape}")
    if not np.isfinite(r).all() or not (r[:, 1] > r[:, 0]).all():
        raise ValueError(f"resolution_tree ranges: expected finite (low, high) with "
                         f"high > low, but got {r.tolist()}")
    return r[:, 0].copy(), r[:, 1] - r[:, 0]


def _level_nodes(tree: nx.DiGraph, level: int) -> list[str]:
    """The real (non-dummy) nodes of one level, left to right."""
    return sorted(n for n, d in tree.nodes(data=True) if d["level"] == level and not d["dummy"])


def _check_tree(tree: Any) -> Skill:
    if not isinstance(tree, nx.DiGraph) or not isinstance(tree.graph.get("skill"), Skill):
        raise TypeError(f"expected a tree from resolution_tree(), but got {type(tree).__name__}")
    return tree.graph["skill"]


def tree_levels(tree: nx.DiGraph) -> dict[int, Skill]:
    """The skill at every level of a resolution tree, largest level first.

    The bottom level is the tree's skill itself; every other level is a skill with the
    same name, variables and operators and that level's SRUs, left to right.
    """
    skill = _check_tree(tree)
    out: dict[int, Skill] = {}
    for i, level in enumerate(tree.graph["levels"]):
        if i == 0:
            out[level] = skill
        else:
            out[level] = replace(
                skill, srus=tuple(tree.nodes[n]["sru"] for n in _level_nodes(tree, level))
            )
    return out


def resolution_levels(
    skill: Skill, seed: int | np.random.Generator | None = None, *, ranges: Any = None
) -> dict[int, Skill]:
    """The skill at every resolution: ``{128: skill, 64: ..., ..., 1: ...}`` for 124 SRUs.

    Keys are levels (the number of tree nodes at a depth); the bottom level holds the
    skill's own SRUs without the dummies (124 at level 128), the others exactly ``level``
    SRUs.  See :func:`resolution_tree` for ``seed`` and ``ranges`` and the module docstring
    for the names.
    """
    return tree_levels(resolution_tree(skill, seed, ranges=ranges))


def reduce_skill(
    skill: Skill, n_srus: int, seed: int | np.random.Generator | None = None
) -> Skill:
    """The skill at one level of its resolution tree.

    Parameters
    ----------
    skill : Skill
    n_srus : int
        A level of the tree, one of ``level_sizes(skill.n_srus)`` (e.g. 8).  The bottom
        level (128 for 124 SRUs) returns the skill itself.
    seed : int, numpy Generator or None
        See :func:`resolution_tree`.

    Raises
    ------
    ValueError
        If ``n_srus`` is not a level of the tree; the message lists the levels.
    """
    if not isinstance(skill, Skill):
        raise TypeError(f"reduce: expected a Skill, but got {type(skill).__name__}")
    check(n_srus, Interval(int, text="an int"), "reduce n_srus")
    levels = level_sizes(skill.n_srus)
    if int(n_srus) not in levels:
        raise ValueError(
            f"reduce: expected one of the levels {list(levels)} of a skill with "
            f"{skill.n_srus} SRUs "
            f"(level {levels[0]} holds all {skill.n_srus}), but got {n_srus!r}"
        )
    if int(n_srus) == levels[0]:
        return skill
    tree = resolution_tree(skill, seed)
    return replace(skill, srus=tuple(tree.nodes[n]["sru"] for n in _level_nodes(tree, int(n_srus))))


def resolution_provenance(graph: SkillGraph, tree: nx.DiGraph) -> SkillGraph:
    """A new skill graph with a resolution tree's merges recorded as provenance.

    The graph must hold the tree's skill (by name) at one of the tree's levels, e.g. the
    skill itself or ``reduce_skill(skill, 8)``.  Every real tree node becomes the SRU node
    ``"<skill>/<sru name>"`` (nodes already there are kept, and must hold the same SRU); new
    nodes carry ``rbt_level``.  Each merge or copy gets ``merged_from`` edges from the
    parent's SRU to its real children's, with the parent's ``rbt_level``.  The skill's
    ``has`` edges do not change, so neither does the pool.

    Raises ``KeyError`` if the skill is not in the graph and ``ValueError`` if its SRUs are
    not one of the tree's levels or a node id is taken by a different SRU.
    """
    if not isinstance(graph, SkillGraph):
        raise TypeError(
            f"resolution_provenance: expected a SkillGraph, but got {type(graph).__name__}"
        )
    skill = _check_tree(tree)
    name = skill.name
    current = graph.skill(name)  # KeyError if absent
    have = sorted(current.srus, key=lambda s: s.name)
    for sk in tree_levels(tree).values():
        if sorted(sk.srus, key=lambda s: s.name) == have:
            break
    else:
        raise ValueError(
            f"resolution_provenance: expected skill {name!r} of the graph at one of the "
            f"tree's levels "
            f"{list(tree.graph['levels'])}, but its {current.n_srus} SRUs match none"
        )
    H = graph.to_networkx()
    ids: dict[str, str] = {}
    for n, d in tree.nodes(data=True):
        if d["dummy"]:
            continue
        node = sru_node_id(name, d["name"])
        ids[n] = node
        if node in H:
            if H.nodes[node]["kind"] != "sru" or H.nodes[node]["sru"] != d["sru"]:
                raise ValueError(
                    f"resolution_provenance: expected node {node!r} to be free or to hold "
                    f"the tree's "
                    f"SRU {d['sru']!r}, but it holds another"
                )
        else:
            H.add_node(node, **sru_attributes(d["sru"], name, rbt_level=d["level"]))
    for parent, child in tree.edges():
        if parent in ids and child in ids and ids[parent] != ids[child]:
            H.add_edge(
                ids[parent], ids[child], kind="merged_from", rbt_level=tree.nodes[parent]["level"]
            )
    return SkillGraph(H)
