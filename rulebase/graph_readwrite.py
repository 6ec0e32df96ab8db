"""The skill graph's file formats: GraphML and networkx node-link JSON (as ``networkx.readwrite``).

The writers take the networkx graph of a :class:`rulebase.graph.SkillGraph`, whose nodes
hold values (an SRU node its :class:`SRU`, a skill node its variables), and store it
through :func:`to_scalars`: each value becomes JSON text in its place (an SRU as
``premise`` and ``consequent``, ``[[mean, sigma], ...]``; variables as lists of
:func:`rulebase.io.variable_to_json`), floats written with ``repr``.  The readers check
the file is a ``fuzzy-skills-graph`` and rebuild the values with :func:`from_scalars`,
so a graph read back equals the one written.  ``SkillGraph.to_graphml``,
``read_graphml``, ``to_node_link`` and ``from_node_link`` call them.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import networkx as nx

from .errors import FormatError
from .io import variable_from_json, variable_to_json
from .sets import Gaussian, Variable
from .skill import SRU

__all__ = ["FORMAT", "VERSION", "from_scalars", "node_link_data", "node_link_graph",
           "read_graphml", "to_scalars", "write_graphml"]

FORMAT = "fuzzy-skills-graph"
VERSION = 1


# ----------------------------------------------------------- values <-> text
def _variables_json(vs: tuple[Variable, ...]) -> str:
    return json.dumps([variable_to_json(v) for v in vs])


def _variables(text: str, what: str) -> tuple[Variable, ...]:
    try:
        items = json.loads(text)
        if not isinstance(items, list):
            raise FormatError(f"expected a list, but got {type(items).__name__}")
        return tuple(variable_from_json(d, f"{what}[{i}]") for i, d in enumerate(items))
    except (TypeError, ValueError) as exc:
        raise FormatError(
            f"{what}: expected a JSON list of variables, but got {text!r}: {exc}"
        ) from None


def _sets_json(sets: tuple[Gaussian, ...]) -> str:
    return json.dumps([[g.mean, g.sigma] for g in sets])


def _sets(text: str, what: str) -> tuple[Gaussian, ...]:
    try:
        return tuple(Gaussian(float(m), float(s)) for m, s in json.loads(text))
    except (TypeError, ValueError) as exc:
        raise FormatError(
            f"{what}: expected a JSON list of [mean, sigma] pairs, but got {text!r}: {exc}"
        ) from None


def _node_to_scalars(d: Mapping[str, Any]) -> dict[str, Any]:
    """A node's attributes with its values as JSON text, in the same order."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        if k == "sru" and d.get("kind") == "sru":
            out["premise"] = _sets_json(v.premise)
            out["consequent"] = _sets_json(v.consequent)
        elif k in ("stimuli", "responses") and d.get("kind") == "skill":
            out[k] = _variables_json(v)
        else:
            out[k] = v
    return out


def _missing(n: Any, d: Mapping[str, Any], need: tuple[str, ...]) -> None:
    missing = [k for k in need if not isinstance(d.get(k), str)]
    if missing:
        raise FormatError(
            f"skill graph {d['kind']} node {n!r}: expected string attributes {missing}, "
            "but they are missing"
        )


def _node_from_scalars(n: Any, d: Mapping[str, Any]) -> dict[str, Any]:
    """The inverse of :func:`_node_to_scalars`; ``FormatError`` names the node."""
    kind = d.get("kind")
    if kind == "skill":
        _missing(n, d, ("name", "stimuli", "responses", "and_op", "or_op"))
        return {k: _variables(v, f"skill {n!r} {k}") if k in ("stimuli", "responses") else v
                for k, v in d.items()}
    if kind != "sru":
        return dict(d)  # a state node's attributes are scalars; SkillGraph refuses other kinds
    _missing(n, d, ("name", "origin", "premise", "consequent"))
    premise = _sets(d["premise"], f"SRU node {n!r} premise")
    consequent = _sets(d["consequent"], f"SRU node {n!r} consequent")
    try:
        sru = SRU(premise, consequent, d["name"])
    except (TypeError, ValueError) as exc:
        raise FormatError(f"SRU node {n!r}: expected an SRU, but got: {exc}") from None
    out: dict[str, Any] = {}
    for k, v in d.items():
        if k == "premise":
            out["sru"] = sru
        elif k != "consequent":
            out[k] = v
    return out


def to_scalars(G: nx.DiGraph) -> nx.DiGraph:
    """A copy of a skill graph's networkx graph with every node value as JSON text."""
    H = nx.DiGraph()
    H.graph.update(G.graph)
    H.add_nodes_from((n, _node_to_scalars(d)) for n, d in G.nodes(data=True))
    H.add_edges_from((u, v, dict(d)) for u, v, d in G.edges(data=True))
    return H


def from_scalars(G: nx.DiGraph) -> nx.DiGraph:
    """The inverse of :func:`to_scalars`: the values rebuilt from their JSON text."""
    H = nx.DiGraph()
    H.graph.update(G.graph)
    H.add_nodes_from((n, _node_from_scalars(n, d)) for n, d in G.nodes(data=True))
    H.add_edges_from((u, v, dict(d)) for u, v, d in G.edges(data=True))
    return H


# --------------------------------------------------------------------- files


def write_graphml(G: nx.DiGraph, path: str | Path) -> None:
    """Write a skill graph's networkx graph as GraphML, its values as text (:func:`to_scalars`)."""
    nx.write_graphml(to_scalars(G), str(path))


def read_graphml(path: str | Path) -> nx.DiGraph:
    """Read a graph written by :func:`write_graphml`; ``FormatError`` if it is not one."""
    try:
        G = nx.read_graphml(str(path))
    except (nx.NetworkXError, ValueError, KeyError) as exc:
        raise FormatError(
            f"{path}: expected a GraphML skill graph, but reading failed: {exc}"
        ) from None
    if G.graph.get("format") != FORMAT:
        raise FormatError(
            f"{path}: expected a {FORMAT!r} GraphML file, "
            f"but got format {G.graph.get('format')!r}"
        )
    if not isinstance(G, nx.DiGraph) or G.is_multigraph():
        raise FormatError(f"{path}: expected a directed simple graph")
    return from_scalars(G)


def node_link_data(G: nx.DiGraph, path: str | Path | None = None) -> dict[str, Any]:
    """networkx node-link data (``edges="edges"``) of :func:`to_scalars`, also written as JSON
    to ``path``."""
    data = nx.node_link_data(to_scalars(G), edges="edges")
    if path is not None:
        Path(path).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    return data


def node_link_graph(data: Mapping[str, Any] | str | Path) -> nx.DiGraph:
    """Read node-link data: a mapping, or the path of a JSON file from :func:`node_link_data`."""
    if not isinstance(data, Mapping):
        try:
            data = json.loads(Path(data).read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise FormatError(f"{data}: expected node-link JSON, but got: {exc}") from None
    if not isinstance(data, Mapping) or data.get("graph", {}).get("format") != FORMAT:
        raise FormatError(
            f"node-link data: expected a {FORMAT!r} graph, but got {str(data)[:80]!r}"
        )
    try:
        G = nx.node_link_graph(dict(data), directed=True, multigraph=False, edges="edges")
    except (nx.NetworkXError, KeyError, TypeError) as exc:
        raise FormatError(
            f"node-link data: expected networkx node-link data, but got: {exc}"
        ) from None
    return from_scalars(G)
