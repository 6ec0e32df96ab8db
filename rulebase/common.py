"""Common-SRU candidates between two skills and their merging (Lin & Lee §4.1).

Two skills over the same stimuli and responses may share SRUs: a pair of SRUs, one from
each skill, whose rule similarity ``S_rule`` (eqs 2-5) reaches a threshold is a candidate,
and merging it (eq 1) gives one SRU that both skills use, shrinking the pool.  Whether a
candidate is kept is decided by reinforcement learning on both tasks, in
:mod:`planner`; here are the search and the graph transform.

Readings of the paper (research/falcon.md §5 items 13-14):

- Only cross-skill pairs count, matched one to one greedily: the most similar pair first,
  then the most similar pair among the SRUs still free, down to the threshold.  Ties of
  ``S_rule`` go to the lower index in skill ``a``, then in ``b``.  The matching at a lower
  threshold extends the one at a higher threshold, so the number of candidates never
  falls as the threshold is lowered.
- ``|A n B|`` by Lin & Lee's triangle form (``method="lin-lee"``, the default) or exactly
  (``method="exact"``).
- Eq 4 of two identical sets is 1; rounding can make it ``1 - 4e-16``, so the similarity
  of two identical sets is taken as exactly 1 (a skill compared with itself pairs every
  SRU with its own copy at threshold 1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .graph import SkillGraph, sru_attributes, sru_node_id
from .similarity import METHODS, merge_srus, set_similarity_arrays
from .skill import Skill
from .types import FloatArray
from .validation import as_finite_float

__all__ = ["CommonPair", "common_sru_candidates", "merge_common", "similarity_matrix"]


@dataclass(frozen=True, slots=True)
class CommonPair:
    """A common-SRU candidate: SRU ``index_a`` of skill a and ``index_b`` of skill b.

    Attributes
    ----------
    index_a, index_b : int
        Positions of the SRUs in their skills.
    name_a, name_b : str
        Their names.
    similarity : float
        Their ``S_rule``.
    threshold : float
        The threshold of the search that found the pair.
    """

    index_a: int
    name_a: str
    index_b: int
    name_b: str
    similarity: float
    threshold: float


def _check_skills(a: Any, b: Any, what: str) -> None:
    for s in (a, b):
        if not isinstance(s, Skill):
            raise TypeError(f"{what}: expected Skill objects, but got {type(s).__name__}")
    if a.stimulus_names != b.stimulus_names or a.response_names != b.response_names:
        raise ValueError(
            f"{what}: expected skills over the same stimuli and responses, but {a.name!r} has "
            f"{list(a.stimulus_names)} -> {list(a.response_names)} and {b.name!r} has "
            f"{list(b.stimulus_names)} -> {list(b.response_names)}"
        )


def similarity_matrix(skill_a: Skill, skill_b: Skill, method: str = "lin-lee") -> FloatArray:
    """``S_rule`` of every SRU of ``skill_a`` with every SRU of ``skill_b``.

    Parameters
    ----------
    skill_a, skill_b : Skill
        Over the same stimuli and responses (by name, in order).
    method : {"lin-lee", "exact"}
        How ``|A n B|`` is computed (see :mod:`rulebase.similarity`).

    Returns
    -------
    ndarray of shape (n_srus_a, n_srus_b)
        Equal to :func:`rulebase.rule_similarity` of each pair (and exactly 1 for pairs of
        identical SRUs).
    """
    _check_skills(skill_a, skill_b, "similarity_matrix")
    if method not in METHODS:
        raise ValueError(f"similarity method: expected one of {METHODS}, but got {method!r}")
    A, B = skill_a.arrays(), skill_b.arrays()
    ma = np.hstack([A.premise_mean, A.consequent_mean])[:, None, :]  # (na, 1, p + q)
    sa = np.hstack([A.premise_sigma, A.consequent_sigma])[:, None, :]
    mb = np.hstack([B.premise_mean, B.consequent_mean])[None, :, :]  # (1, nb, p + q)
    sb = np.hstack([B.premise_sigma, B.consequent_sigma])[None, :, :]
    S = set_similarity_arrays(ma, sa, mb, sb, method)  # (na, nb, p + q)
    S = np.where((ma == mb) & (sa == sb), 1.0, S)
    return S.min(axis=2)


def _check_threshold(threshold: Any) -> float:
    t = as_finite_float(threshold, "threshold")
    if not 0.0 <= t <= 1.0:
        raise ValueError(f"threshold: expected a number in [0, 1], but got {t!r}")
    return t


def common_sru_candidates(
    skill_a: Skill, skill_b: Skill, threshold: float, method: str = "lin-lee", *,
    similarity: Any = None,
) -> list[CommonPair]:
    """Cross-skill SRU pairs with ``S_rule >= threshold``, matched one to one greedily.

    Parameters
    ----------
    skill_a, skill_b : Skill
        Over the same stimuli and responses.
    threshold : float
        In ``[0, 1]``.
    method : {"lin-lee", "exact"}
    similarity : ndarray of shape (n_a, n_b), optional
        ``similarity_matrix(skill_a, skill_b, method)`` if the caller has it already (a
        walk over many thresholds computes it once).

    Returns
    -------
    list of CommonPair
        Most similar first; no SRU appears twice.

    Examples
    --------
    >>> from rulebase import Gaussian, Variable, SRU, Skill
    >>> x, y = Variable("x", 0.0, 1.0), Variable("y", 0.0, 1.0)
    >>> def sk(name, ms):
    ...     return Skill(name, (x,), (y,), tuple(
    ...         SRU((Gaussian(m, 0.1),), (Gaussian(m, 0.1),), f"r{i}") for i, m in enumerate(ms)))
    >>> pairs = common_sru_candidates(sk("a", [0.1, 0.5]), sk("b", [0.52, 0.9]), 0.5)
    >>> [(p.name_a, p.name_b, round(p.similarity, 3)) for p in pairs]
    [('r1', 'r0', 0.802)]
    """
    t = _check_threshold(threshold)
    if similarity is None:
        S = similarity_matrix(skill_a, skill_b, method)
    else:
        S = np.asarray(similarity, dtype=np.float64)
        if S.shape != (skill_a.n_srus, skill_b.n_srus):
            raise ValueError(f"common_sru_candidates similarity: expected shape "
                             f"({skill_a.n_srus}, {skill_b.n_srus}), but got {S.shape}")
    i, j = np.nonzero(S >= t)
    s = S[i, j]
    order = np.lexsort((j, i, -s))  # decreasing S_rule, then index in a, then in b
    used_a: set[int] = set()
    used_b: set[int] = set()
    out: list[CommonPair] = []
    for k in order:
        ia, jb = int(i[k]), int(j[k])
        if ia in used_a or jb in used_b:
            continue
        used_a.add(ia)
        used_b.add(jb)
        out.append(CommonPair(ia, skill_a.srus[ia].name, jb, skill_b.srus[jb].name, float(s[k]), t))
    return out


def _free_name(base: str, taken: set[str]) -> str:
    name, k = base, 2
    while name in taken:
        name, k = f"{base}-{k}", k + 1
    return name


def merge_common(graph: SkillGraph, a: str | Skill, b: str | Skill, pairs: Any) -> SkillGraph:
    """A new graph in which each candidate pair is one SRU shared by both skills.

    Parameters
    ----------
    graph : SkillGraph
        Holds skills ``a`` and ``b`` (not changed).
    a, b : str or Skill
        The two skills (by name), as passed to :func:`common_sru_candidates`.
    pairs : iterable of CommonPair
        Candidates, e.g. from :func:`common_sru_candidates`; the SRUs are found by name.

    Returns
    -------
    SkillGraph
        Each pair's SRUs are replaced, in both skills at their positions, by their eq-1
        merge (:func:`rulebase.merge_srus`), the node ``"a+b/<name_a>-<name_b>"`` with two
        ``has`` edges; ``merged_from`` edges with the pair's ``similarity`` and
        ``threshold`` lead to the two original SRU nodes, which stay as provenance.

    Raises
    ------
    ValueError
        Skills over different stimuli or responses, a pair naming a missing SRU or using an
        SRU twice, an SRU the two skills already share, a threshold outside [0, 1].
    """
    if not isinstance(graph, SkillGraph):
        raise TypeError(f"merge_common: expected a SkillGraph, but got {type(graph).__name__}")
    na = a.name if isinstance(a, Skill) else a
    nb = b.name if isinstance(b, Skill) else b
    if na == nb:
        raise ValueError(f"merge_common: expected two different skills, but got {na!r} twice")
    skill_a, skill_b = graph.skill(na), graph.skill(nb)
    _check_skills(skill_a, skill_b, "merge_common")
    pairs = list(pairs)
    ids_a = dict(zip((s.name for s in skill_a.srus), graph.srus(na), strict=True))
    ids_b = dict(zip((s.name for s in skill_b.srus), graph.srus(nb), strict=True))
    seen_a: set[str] = set()
    seen_b: set[str] = set()
    for p in pairs:
        if not isinstance(p, CommonPair):
            raise TypeError(f"merge_common pairs: expected CommonPair records, but got {p!r}")
        _check_threshold(p.threshold)
        for nm, ids, seen, sk in ((p.name_a, ids_a, seen_a, na), (p.name_b, ids_b, seen_b, nb)):
            if nm not in ids:
                raise ValueError(f"merge_common: expected an SRU of skill {sk!r}, but got {nm!r}")
            if nm in seen:
                raise ValueError(
                    f"merge_common: expected each SRU in one pair, but {sk}/{nm} repeats"
                )
            seen.add(nm)
        if ids_a[p.name_a] == ids_b[p.name_b]:
            raise ValueError(
                f"merge_common: {ids_a[p.name_a]!r} is already shared by {na!r} and {nb!r}"
            )
    # names the merged SRUs must avoid: those that stay in either skill, and earlier merges
    taken = (set(ids_a) - seen_a) | (set(ids_b) - seen_b)
    H = graph.to_networkx()
    owner = f"{na}+{nb}"
    for p in pairs:
        u, v = ids_a[p.name_a], ids_b[p.name_b]
        # two SRU names joined by "-" are an SRU name: a letter or "_" first, then letters,
        # digits, "_", "-" or "."
        base = f"{p.name_a}-{p.name_b}" if p.name_a != p.name_b else p.name_a
        name = _free_name(
            base, taken | {H.nodes[n]["name"] for n in H if n.startswith(owner + "/")}
        )
        taken.add(name)
        merged = merge_srus(graph.sru(u), graph.sru(v), name)
        node = sru_node_id(owner, name)
        H.add_node(node, **sru_attributes(merged, owner))
        for skill_name, old in ((na, u), (nb, v)):
            order = H.edges[skill_name, old]["order"]
            H.remove_edge(skill_name, old)
            H.add_edge(skill_name, node, kind="has", order=order)
        for old in (u, v):
            H.add_edge(
                node,
                old,
                kind="merged_from",
                similarity=float(p.similarity),
                threshold=float(p.threshold),
            )
    return SkillGraph(H)
