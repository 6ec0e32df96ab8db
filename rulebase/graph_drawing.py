"""Drawing a :class:`rulebase.graph.SkillGraph` with matplotlib (as ``networkx.drawing``).

:func:`layout` places the nodes in rows: skills on top, the pool of SRUs in the middle,
SRUs that only provenance reaches below; :func:`draw` draws them on an axes and
:func:`to_png` renders a figure to PNG bytes (the graph's ``_repr_png_`` in Jupyter).
matplotlib is imported only when something is drawn.
"""

from __future__ import annotations

import io
from collections import defaultdict
from typing import TYPE_CHECKING, Any

import networkx as nx
import numpy as np

if TYPE_CHECKING:
    from .graph import SkillGraph

__all__ = ["draw", "layout", "to_png"]


def layout(graph: SkillGraph) -> dict[str, tuple[float, float]]:
    """Skills on top, the pool in the middle (grouped by owners), provenance below."""
    G = graph.graph
    skills = graph.skills()
    rank = {s: i for i, s in enumerate(skills)}
    pool = set(graph.pool())
    pooled = sorted(
        pool,
        key=lambda n: (
            sorted(rank[s] for s in graph.owners(n)),
            len(graph.owners(n)),
            min(G.edges[s, n]["order"] for s in graph.owners(n)),
            n,
        ),
    )
    pos: dict[str, tuple[float, float]] = {}
    width = max(len(pooled) - 1, 1)
    for i, n in enumerate(pooled):
        pos[n] = (i / width, 0.0)
    for i, s in enumerate(skills):  # evenly spaced, in the order they were added
        pos[s] = ((i + 0.5) / len(skills), 1.0)
    rest = [n for n, d in G.nodes(data=True) if d["kind"] == "sru" and n not in pool]
    by_level: dict[int, list[str]] = {}
    for n in rest:
        by_level.setdefault(int(G.nodes[n].get("rbt_level", 0)), []).append(n)
    U = G.to_undirected(as_view=True)

    def placed(ns: list[str]) -> int:
        return sum(1 for n in ns for m in U[n] if m in pos)

    todo = dict(by_level)
    row = 0
    while todo:  # the row most tied to what is placed goes next, each ordered by barycentre
        level = max(sorted(todo, reverse=True), key=lambda lv: placed(todo[lv]))
        ns = todo.pop(level)

        def bary(n: str) -> tuple[float, str]:
            xs = [pos[m][0] for m in U[n] if m in pos]
            return (float(np.mean(xs)) if xs else 0.5, n)

        keyed = sorted((bary(n), n) for n in ns)
        lo, hi = keyed[0][0][0], keyed[-1][0][0]
        for x, (_, n) in zip(np.linspace(lo, hi, len(keyed)), keyed, strict=True):
            pos[n] = (float(x), -0.8 - 0.4 * row)
        row += 1
    return pos


def draw(graph: SkillGraph, ax: Any = None, labels: bool | None = None) -> Any:
    """Draw the graph with matplotlib and return the axes.

    Skills are squares on top; the pool of SRUs is the middle row (common SRUs in
    orange, between their skills); SRUs that only provenance reaches (merged-away
    pairs, resolution-tree nodes) are small grey dots below.  ``has`` edges are solid,
    ``merged_from`` dashed grey, ``transition`` edges red arrows.  ``labels``: show SRU
    names (default: when the pool has at most 40 SRUs).
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(9, 4.5))
    G = graph.graph
    pos = layout(graph)
    pool = set(graph.pool())
    skills = list(graph.skills())
    shared = [n for n in pool if len(graph.owners(n)) > 1]
    own = [n for n in pool if len(graph.owners(n)) == 1]
    rest = [n for n in G if n not in pool and n not in skills]
    by_kind: defaultdict[str, list[tuple[str, str]]] = defaultdict(list)
    for u, v, d in G.edges(data=True):
        by_kind[d["kind"]].append((u, v))
    nx.draw_networkx_edges(
        G,
        pos,
        edgelist=by_kind["merged_from"],
        ax=ax,
        edge_color="0.7",
        style="dashed",
        arrows=False,
        width=0.6,
    )
    nx.draw_networkx_edges(
        G, pos, edgelist=by_kind["has"], ax=ax, edge_color="0.35", arrows=False, width=0.8
    )
    nx.draw_networkx_edges(
        G,
        pos,
        edgelist=by_kind["transition"],
        ax=ax,
        edge_color="tab:red",
        arrows=True,
        connectionstyle="arc3,rad=0.2",
        width=1.0,
    )
    nx.draw_networkx_nodes(G, pos, nodelist=rest, ax=ax, node_size=12, node_color="0.75")
    nx.draw_networkx_nodes(G, pos, nodelist=own, ax=ax, node_size=60, node_color="tab:blue")
    nx.draw_networkx_nodes(
        G, pos, nodelist=shared, ax=ax, node_size=90, node_color="tab:orange"
    )
    nx.draw_networkx_nodes(
        G, pos, nodelist=skills, ax=ax, node_size=500, node_shape="s", node_color="tab:green"
    )
    nx.draw_networkx_labels(
        G, pos, labels={s: s for s in skills}, ax=ax, font_size=9, verticalalignment="bottom"
    )
    if labels if labels is not None else len(pool) <= 40:
        texts = nx.draw_networkx_labels(
            G,
            {n: (x, y - 0.06) for n, (x, y) in pos.items()},
            labels={n: G.nodes[n]["name"] for n in pool},
            ax=ax,
            font_size=6,
            verticalalignment="top",
        )
        for t in texts.values():
            t.set_rotation(90)
    ax.set_title(f"{len(skills)} skills, {len(pool)} SRUs in the pool, {len(shared)} shared")
    ax.set_axis_off()
    return ax



def to_png(graph: SkillGraph) -> bytes:
    """The graph drawn on a 9 x 4.5 inch figure, as PNG bytes at 80 dpi."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 4.5))
    FigureCanvasAgg(fig)
    draw(graph, ax=fig.add_subplot())
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80, bbox_inches="tight")
    return buf.getvalue()

