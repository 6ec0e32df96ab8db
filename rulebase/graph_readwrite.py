"""The skill graph's file formats: GraphML and networkx node-link JSON (as ``networkx.readwrite``).

The writers take the networkx graph of a :class:`rulebase.graph.SkillGraph`; the readers
return a networkx graph checked to be a ``fuzzy-skills-graph``, which ``SkillGraph``
validates against its schema.  ``SkillGraph.to_graphml``, ``read_graphml``,
``to_node_link`` and ``from_node_link`` call them.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import networkx as nx

from .errors import FormatError

__all__ = ["FORMAT", "VERSION", "node_link_data", "node_link_graph", "read_graphml",
           "write_graphml"]

FORMAT = "fuzzy-skills-graph"
VERSION = 1


def write_graphml(G: nx.DiGraph, path: str | Path) -> None:
    """Write GraphML (every attribute is a scalar)."""
    nx.write_graphml(G, str(path))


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
    return G


def node_link_data(G: nx.DiGraph, path: str | Path | None = None) -> dict[str, Any]:
    """networkx node-link data (``edges="edges"``), also written as JSON to ``path``."""
    data = nx.node_link_data(G, edges="edges")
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
        return nx.node_link_graph(dict(data), directed=True, multigraph=False, edges="edges")
    except (nx.NetworkXError, KeyError, TypeError) as exc:
        raise FormatError(
            f"node-link data: expected networkx node-link data, but got: {exc}"
        ) from None
