"""The skill graph: learned skills, their SRUs, shared SRUs, provenance and transitions.

A :class:`SkillGraph` is a small immutable value around a frozen networkx ``DiGraph``.
Transforms (:meth:`SkillGraph.add_skill`, :meth:`SkillGraph.with_transitions`,
:func:`rulebase.resolution.resolution_provenance`, :func:`rulebase.common.merge_common`)
are graph-first functions that return a new graph and never touch their input.  The file
formats are in :mod:`rulebase.graph_readwrite`, the drawing in :mod:`rulebase.graph_drawing`;
the methods ``to_graphml``, ``read_graphml``, ``to_node_link``, ``from_node_link`` and
``draw`` call them.

Node and edge attributes
------------------------
Nodes hold the values themselves (a :class:`Skill`'s variables, an :class:`SRU`); the
writers of :mod:`rulebase.graph_readwrite` turn them into JSON strings, so that GraphML and
node-link JSON store every attribute as a ``str``, ``int``, ``float`` or ``bool``, and the
readers rebuild them exactly.  Further attributes are scalars.

Skill nodes, id = the skill's name:

``kind="skill"``, ``name`` (str), ``stimuli`` and ``responses`` (tuples of
:class:`Variable`), ``and_op`` and ``or_op`` (str).  In the files: ``stimuli`` and
``responses`` are JSON lists of ``{"name", "low", "high", "unit", "labels": [[word,
value], ...], "description"}``.

SRU nodes, id = ``"<skill>/<sru name>"`` (a common SRU of skills ``a`` and ``b``:
``"a+b/<name>"``; ``/`` and ``+`` cannot occur in names, so ids never clash):

``kind="sru"``, ``name`` (the SRU's name inside its skills), ``origin`` (the skill, or
``"a+b"``, it was made for), ``sru`` (the :class:`SRU`, in the variables' physical
units); resolution-tree nodes also carry ``rbt_level`` (int, the number of nodes at their
depth of the tree).  In the files ``sru`` is written in its place as ``premise`` and
``consequent``, JSON ``[[mean, sigma], ...]`` with one pair per stimulus/response and the
floats written with ``repr``, so the SRU is rebuilt exactly.

Edges:

- ``kind="has"``, skill -> SRU, ``order`` (int): the SRU's index in the skill.  A common
  SRU has two incoming ``has`` edges.  The *pool* is the set of SRUs some skill has.
- ``kind="merged_from"``, merged SRU -> each SRU it was merged from, with either
  ``rbt_level`` (int; resolution control, the level of the merged SRU) or ``threshold``
  and ``similarity`` (floats; common SRUs, the S_rule threshold of the search and the
  pair's S_rule).
- ``kind="transition"``, any node -> any node, ``q`` (float) and optional scalar
  attributes: the Q-values that the SOS planner learns (e.g. state SRU -> skill).

State nodes (a state of the SOS planner that is not an SRU, e.g. a grid cell), id = the
state's id: ``kind="state"``, ``name`` (str, the id), and further scalar attributes
(:meth:`SkillGraph.with_states`; the planner's are listed in :mod:`planner.sos`: the row of
the state in its Q-table, a grid cell's bounds per stimulus, its failure count).  SRU nodes
that serve as the planner's states carry the same scalar attributes beside their SRU.

Examples
--------
>>> from rulebase import Gaussian, Variable, SRU, Skill
>>> x, y = Variable("x", 0.0, 1.0), Variable("y", -1.0, 1.0)
>>> sk = Skill("demo", (x,), (y,), (SRU((Gaussian(0.0, 0.3),), (Gaussian(-1.0, 0.2),), "low"),
...                                  SRU((Gaussian(1.0, 0.3),), (Gaussian(1.0, 0.2),), "high")))
>>> g = SkillGraph.from_skills(sk)
>>> g.skills(), g.srus("demo"), g.pool_size()
(('demo',), ('demo/low', 'demo/high'), 2)
>>> g.skill("demo") == sk
True
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np

from . import graph_drawing, graph_readwrite
from .errors import FormatError
from .sets import Variable
from .skill import SRU, Skill

__all__ = ["EDGE_KINDS", "NODE_KINDS", "SkillGraph", "sru_node_id"]

NODE_KINDS = ("skill", "sru", "state")
EDGE_KINDS = ("has", "merged_from", "transition")


def sru_node_id(owner: str, sru_name: str) -> str:
    """The node id of an SRU: ``"<owner>/<sru name>"`` (owner: a skill, or ``"a+b"``)."""
    return f"{owner}/{sru_name}"


# ----------------------------------------------------------------- attributes
def _scalar(value: Any, what: str) -> str | int | float | bool:
    """A GraphML-storable value: numpy scalars unwrapped, None and containers refused."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{what}: expected a finite number, but got {value!r}")
        return value
    raise TypeError(f"{what}: expected a str, int, float or bool, but got {value!r}")


# attribute names an SRU node keeps for its SRU (in memory and in the files)
_SRU_KEYS = frozenset({"kind", "name", "origin", "sru", "premise", "consequent"})


def sru_attributes(sru: SRU, origin: str, **extra: Any) -> dict[str, Any]:
    """The node attributes of an SRU node (see the module docstring)."""
    if not isinstance(sru, SRU):
        raise TypeError(f"sru_attributes: expected an SRU, but got {type(sru).__name__}")
    attrs: dict[str, Any] = {"kind": "sru", "name": sru.name, "origin": origin, "sru": sru}
    for k, v in extra.items():
        if k in _SRU_KEYS:
            raise ValueError(
                f"SRU node attribute {k!r}: expected a name other than {sorted(_SRU_KEYS)}"
            )
        attrs[k] = _scalar(v, f"SRU node attribute {k!r}")
    return attrs


def _skill_attributes(skill: Skill) -> dict[str, Any]:
    return {
        "kind": "skill",
        "name": skill.name,
        "stimuli": skill.stimuli,
        "responses": skill.responses,
        "and_op": skill.and_op,
        "or_op": skill.or_op,
    }


def _check_node(n: Any, d: Mapping[str, Any]) -> None:
    """Raise :class:`FormatError` unless node ``n``'s attributes hold the values they should."""
    kind = d.get("kind")
    if kind not in NODE_KINDS:
        raise FormatError(
            f"skill graph node {n!r}: expected kind in {NODE_KINDS}, but got {kind!r}"
        )
    if kind == "skill":
        need = {"name": str, "stimuli": tuple, "responses": tuple, "and_op": str, "or_op": str}
    elif kind == "state":
        need = {"name": str}
    else:
        need = {"name": str, "origin": str, "sru": SRU}
    wrong = [k for k, t in need.items() if not isinstance(d.get(k), t)]
    if kind == "skill":
        wrong += [k for k in ("stimuli", "responses") if k not in wrong
                  and not all(isinstance(v, Variable) for v in d[k])]
    if wrong:
        what = ", ".join(f"{k} ({'tuple of Variable' if need[k] is tuple else need[k].__name__})"
                         for k in wrong)
        raise FormatError(
            f"skill graph {kind} node {n!r}: expected the attributes {what}, "
            f"but got {', '.join(repr(d.get(k))[:60] for k in wrong)}"
        )
    if kind == "skill" and d["name"] != n:
        raise FormatError(
            f"skill graph skill node {n!r}: expected its id to be its name, "
            f"but got name {d['name']!r}"
        )
    if kind == "sru":
        if d["name"] != d["sru"].name:
            raise FormatError(
                f"skill graph SRU node {n!r}: expected name {d['sru'].name!r} (its SRU's), "
                f"but got {d['name']!r}"
            )
        clash = sorted({"premise", "consequent"} & set(d))
        if clash:
            raise FormatError(
                f"skill graph SRU node {n!r}: expected its sets in 'sru' alone, but it also "
                f"has {clash}"
            )


def _validate(G: nx.DiGraph) -> None:
    """Raise :class:`FormatError` unless ``G`` follows the documented schema."""
    for n, d in G.nodes(data=True):
        _check_node(n, d)
    for u, v, d in G.edges(data=True):
        kind = d.get("kind")
        if kind not in EDGE_KINDS:
            raise FormatError(
                f"skill graph edge {u!r} -> {v!r}: expected kind in {EDGE_KINDS}, but got {kind!r}"
            )
        ku, kv = G.nodes[u].get("kind"), G.nodes[v].get("kind")
        if kind == "has":
            if (ku, kv) != ("skill", "sru"):
                raise FormatError(
                    f"skill graph 'has' edge {u!r} -> {v!r}: expected skill -> sru, "
                    f"but got {ku} -> {kv}"
                )
            if isinstance(d.get("order"), bool) or not isinstance(d.get("order"), int):
                raise FormatError(
                    f"skill graph 'has' edge {u!r} -> {v!r}: expected an int order, "
                    f"but got {d.get('order')!r}"
                )
        elif kind == "merged_from" and (ku, kv) != ("sru", "sru"):
            raise FormatError(
                f"skill graph 'merged_from' edge {u!r} -> {v!r}: expected sru -> sru, "
                f"but got {ku} -> {kv}"
            )
        elif kind == "transition":
            q = d.get("q")
            if isinstance(q, bool) or not isinstance(q, (int, float)):
                raise FormatError(
                    f"skill graph transition {u!r} -> {v!r}: expected a numeric q, but got {q!r}"
                )
    for n, d in G.nodes(data=True):
        if d["kind"] != "skill":
            continue
        has = [
            (e["order"], G.nodes[v]["name"])
            for _, v, e in G.out_edges(n, data=True)
            if e["kind"] == "has"
        ]
        orders = [o for o, _ in has]
        names = [m for _, m in has]
        if len(set(orders)) != len(orders) or len(set(names)) != len(names):
            raise FormatError(
                f"skill graph skill {n!r}: expected unique SRU orders and names, "
                f"but got {sorted(has)}"
            )


# ------------------------------------------------------------------ the value
@dataclass(frozen=True, slots=True, eq=False)
class SkillGraph:
    """An immutable skill graph (see the module docstring for its attributes).

    Parameters
    ----------
    graph : networkx.DiGraph, optional
        A graph following the documented schema; it is copied and frozen, so later
        changes to the argument do not reach the value.  Default: empty.

    Notes
    -----
    ``SkillGraph(G).graph`` is frozen (no nodes or edges can be added); its attribute
    dictionaries are shared with the value, so do not edit them: take
    :meth:`to_networkx` for a mutable copy.  Two skill graphs are equal when they have the
    same nodes and edges with the same attributes.
    """

    graph: nx.DiGraph = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        G = nx.DiGraph() if self.graph is None else self.graph
        if not isinstance(G, nx.DiGraph) or G.is_multigraph():
            raise TypeError(f"SkillGraph: expected a networkx DiGraph, but got {type(G).__name__}")
        H = nx.DiGraph()
        H.graph.update({"format": graph_readwrite.FORMAT, "version": graph_readwrite.VERSION})
        H.add_nodes_from((n, dict(d)) for n, d in G.nodes(data=True))
        H.add_edges_from((u, v, dict(d)) for u, v, d in G.edges(data=True))
        _validate(H)
        object.__setattr__(self, "graph", nx.freeze(H))

    # ------------------------------------------------------------ construction
    @classmethod
    def from_skills(cls, *skills: Skill) -> SkillGraph:
        """A graph holding ``skills`` (each SRU its own node, nothing shared yet)."""
        out = cls()
        for sk in skills:
            out = out.add_skill(sk)
        return out

    def add_skill(self, skill: Skill) -> SkillGraph:
        """A new graph with ``skill`` added: a skill node, its SRU nodes and ``has`` edges.

        Raises ``ValueError`` if a skill of that name is already in the graph.
        """
        if not isinstance(skill, Skill):
            raise TypeError(f"add_skill: expected a Skill, but got {type(skill).__name__}")
        if skill.name in self.graph:
            raise ValueError(
                f"add_skill: expected a new skill name, but {skill.name!r} is already in the graph"
            )
        H = self.to_networkx()
        H.add_node(skill.name, **_skill_attributes(skill))
        for i, sru in enumerate(skill.srus):
            node = sru_node_id(skill.name, sru.name)
            if node in H:
                raise ValueError(
                    f"add_skill: expected a new SRU node id, but {node!r} already exists"
                )
            H.add_node(node, **sru_attributes(sru, skill.name))
            H.add_edge(skill.name, node, kind="has", order=i)
        return SkillGraph(H)

    def with_transitions(self, transitions: Iterable[tuple[Any, ...]]) -> SkillGraph:
        """A new graph with ``transition`` edges added or their Q-values replaced.

        Parameters
        ----------
        transitions : iterable of (u, v, q) or (u, v, q, attrs)
            ``u`` and ``v`` existing node ids, ``q`` a finite number, ``attrs`` a mapping of
            further scalar attributes (str, int, float, bool).

        Raises ``KeyError`` for an unknown node and ``ValueError`` where another kind of
        edge already joins ``u`` to ``v``.
        """
        H = self.to_networkx()
        for item in transitions:
            if len(item) not in (3, 4):
                raise ValueError(
                    f"with_transitions: expected (u, v, q) or (u, v, q, attrs), but got {item!r}"
                )
            u, v, q = item[:3]
            attrs = dict(item[3]) if len(item) == 4 else {}
            for n in (u, v):
                if n not in H:
                    raise KeyError(f"with_transitions: expected an existing node, but got {n!r}")
            if H.has_edge(u, v) and H.edges[u, v]["kind"] != "transition":
                raise ValueError(
                    f"with_transitions: expected no other edge {u!r} -> {v!r}, but a "
                    f"{H.edges[u, v]['kind']!r} edge is there"
                )
            qv = _scalar(q, "transition q")
            if isinstance(qv, (bool, str)):
                raise TypeError(f"transition q: expected a number, but got {q!r}")
            data = {k: _scalar(x, f"transition attribute {k!r}") for k, x in attrs.items()}
            data.update(kind="transition", q=float(qv))
            H.add_edge(u, v, **data)
        return SkillGraph(H)

    def with_states(self, states: Iterable[tuple[Any, Mapping[str, Any]]]) -> SkillGraph:
        """A new graph with planner states added, or their scalar attributes set.

        Parameters
        ----------
        states : iterable of (node id, attrs)
            An id not in the graph becomes a ``state`` node (``kind="state"``, ``name`` = the
            id) with ``attrs``; an existing ``state`` or ``sru`` node gets ``attrs`` set
            (values replaced, other attributes kept).  ``attrs`` maps names to scalars
            (str, int, float, bool).

        Raises ``ValueError`` for a skill node's id, and for an attribute that a node keeps
        for itself (``kind``, ``name``, and an SRU node's ``origin``, ``sru``, ``premise``,
        ``consequent``); ``TypeError`` for a value that is not a scalar.
        """
        H = self.to_networkx()
        for item in states:
            if len(item) != 2:
                raise ValueError(
                    f"with_states: expected (node id, attrs) pairs, but got {item!r}"
                )
            n, attrs = item
            data = {k: _scalar(v, f"state node {n!r} attribute {k!r}")
                    for k, v in dict(attrs).items()}
            kind = H.nodes[n]["kind"] if n in H else "state"
            reserved = _SRU_KEYS if kind == "sru" else frozenset({"kind", "name"})
            if kind == "skill":
                raise ValueError(
                    f"with_states: expected a state or SRU node id, but {n!r} is a skill"
                )
            clash = sorted(reserved & set(data))
            if clash:
                raise ValueError(
                    f"with_states: state node {n!r}: expected attribute names other than "
                    f"{sorted(reserved)}, but got {clash}"
                )
            if n in H:
                H.nodes[n].update(data)
            else:
                H.add_node(n, kind="state", name=str(n), **data)
        return SkillGraph(H)

    def states(self) -> tuple[str, ...]:
        """Ids of the ``state`` nodes, in the order they were added (SRU states not
        included: they are in :meth:`pool`)."""
        return tuple(n for n, d in self.graph.nodes(data=True) if d["kind"] == "state")

    def to_networkx(self) -> nx.DiGraph:
        """A mutable copy of the underlying graph."""
        H = nx.DiGraph()
        H.graph.update(self.graph.graph)
        H.add_nodes_from((n, dict(d)) for n, d in self.graph.nodes(data=True))
        H.add_edges_from((u, v, dict(d)) for u, v, d in self.graph.edges(data=True))
        return H

    # ----------------------------------------------------------------- queries
    def skills(self) -> tuple[str, ...]:
        """Names of the skills, in the order they were added."""
        return tuple(n for n, d in self.graph.nodes(data=True) if d["kind"] == "skill")

    def _check_skill(self, name: str) -> None:
        if name not in self.graph or self.graph.nodes[name]["kind"] != "skill":
            raise KeyError(
                f"skill graph: expected one of the skills {list(self.skills())}, but got {name!r}"
            )

    def srus(self, skill_name: str) -> tuple[str, ...]:
        """Node ids of a skill's SRUs, in the skill's order."""
        self._check_skill(skill_name)
        edges = [
            (d["order"], v)
            for _, v, d in self.graph.out_edges(skill_name, data=True)
            if d["kind"] == "has"
        ]
        return tuple(v for _, v in sorted(edges))

    def owners(self, node: str) -> tuple[str, ...]:
        """The skills that have the SRU ``node`` (two for a common SRU, none for provenance)."""
        if node not in self.graph:
            raise KeyError(f"skill graph: expected a node id, but got {node!r}")
        return tuple(
            sorted(u for u, _, d in self.graph.in_edges(node, data=True) if d["kind"] == "has")
        )

    def shared_srus(self, a: str, b: str) -> tuple[str, ...]:
        """Node ids of the SRUs that both skills have, in ``a``'s order."""
        theirs = set(self.srus(b))
        return tuple(n for n in self.srus(a) if n in theirs)

    def pool(self) -> tuple[str, ...]:
        """Node ids of every SRU some skill has (each common SRU once), sorted."""
        return tuple(sorted({v for _, v, d in self.graph.edges(data=True) if d["kind"] == "has"}))

    def pool_size(self) -> int:
        """Number of distinct SRUs the skills have (a common SRU counts once)."""
        return len(self.pool())

    def sru(self, node: str) -> SRU:
        """The :class:`SRU` stored at SRU node ``node``."""
        if node not in self.graph or self.graph.nodes[node]["kind"] != "sru":
            raise KeyError(f"skill graph: expected an SRU node id, but got {node!r}")
        return self.graph.nodes[node]["sru"]

    def skill(self, name: str) -> Skill:
        """The :class:`Skill` called ``name``, made of its node's variables and its SRUs."""
        self._check_skill(name)
        d = self.graph.nodes[name]
        return Skill(
            name,
            d["stimuli"],
            d["responses"],
            tuple(self.sru(n) for n in self.srus(name)),
            d["and_op"],
            d["or_op"],
        )

    def transitions(self) -> tuple[tuple[str, str, float], ...]:
        """The ``transition`` edges as ``(u, v, q)``, sorted."""
        return tuple(
            sorted(
                (u, v, d["q"])
                for u, v, d in self.graph.edges(data=True)
                if d["kind"] == "transition"
            )
        )

    def provenance(self, node: str) -> tuple[str, ...]:
        """The SRUs that ``node`` was merged from (``merged_from`` targets), sorted."""
        if node not in self.graph:
            raise KeyError(f"skill graph: expected a node id, but got {node!r}")
        return tuple(
            sorted(
                v for _, v, d in self.graph.out_edges(node, data=True) if d["kind"] == "merged_from"
            )
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SkillGraph):
            return NotImplemented
        a, b = self.graph, other.graph
        return dict(a.nodes(data=True)) == dict(b.nodes(data=True)) and {
            (u, v): d for u, v, d in a.edges(data=True)
        } == {(u, v): d for u, v, d in b.edges(data=True)}

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (
            f"<SkillGraph: {len(self.skills())} skills, {self.pool_size()} SRUs in the pool, "
            f"{self.graph.number_of_nodes()} nodes, {self.graph.number_of_edges()} edges>"
        )

    # ------------------------------------------------- files (graph_readwrite)
    def to_graphml(self, path: str | Path) -> None:
        """Write GraphML (:func:`rulebase.graph_readwrite.write_graphml`)."""
        graph_readwrite.write_graphml(self.graph, path)

    @classmethod
    def read_graphml(cls, path: str | Path) -> SkillGraph:
        """Read a graph written by :meth:`to_graphml`; ``FormatError`` if it is not one."""
        return cls(graph_readwrite.read_graphml(path))

    def to_node_link(self, path: str | Path | None = None) -> dict[str, Any]:
        """networkx node-link data (``edges="edges"``), also written as JSON to ``path``."""
        return graph_readwrite.node_link_data(self.graph, path)

    @classmethod
    def from_node_link(cls, data: Mapping[str, Any] | str | Path) -> SkillGraph:
        """Read node-link data: a mapping, or the path of a JSON file from :meth:`to_node_link`."""
        return cls(graph_readwrite.node_link_graph(data))

    # ------------------------------------------------------ drawing (graph_drawing)
    def draw(self, ax: Any = None, labels: bool | None = None) -> Any:
        """Draw with matplotlib, return the axes (:func:`rulebase.graph_drawing.draw`)."""
        return graph_drawing.draw(self, ax=ax, labels=labels)

    def _repr_png_(self) -> bytes:
        return graph_drawing.to_png(self)

    def _repr_html_(self) -> str:
        from html import escape

        rows = "".join(
            f"<tr><td>{escape(s)}</td><td>{len(self.srus(s))}</td>"
            f"<td>{sum(len(self.owners(n)) > 1 for n in self.srus(s))}</td></tr>"
            for s in self.skills()
        )
        return (
            f"<table><caption>SkillGraph: {self.pool_size()} SRUs in the pool, "
            f"{len(self.transitions())} transitions</caption>"
            f"<tr><th>skill</th><th>SRUs</th><th>shared</th></tr>{rows}</table>"
        )
