"""Drawing a :class:`rulebase.graph.SkillGraph` with matplotlib (as ``networkx.drawing``).

:func:`layout` places the nodes in rows: skills on top, the pool of SRUs in the middle,
SRUs that only provenance reaches below; :func:`draw` draws them on an axes and
:func:`to_png` renders a figure to PNG bytes (the graph's ``_repr_png_`` in Jupyter).
matplotlib is imported only when something is drawn.
"""

from __future__ import annotations

import io
from collections import defaultdict
from typing import Any, Protocol

import networkx as nx
import numpy as np

__all__ = ["SkillGraphLike", "draw", "layout", "to_png"]


class SkillGraphLike(Protocol):
    """What the drawing reads of a :class:`rulebase.graph.SkillGraph` (a protocol, so that
    this module does not import the container that delegates to it)."""

    graph: nx.DiGraph

    def skills(self) -> tuple[str, ...]: ...

    def owners(self, node: str) -> tuple[str, ...]: ...

    def pool(self) -> tuple[str, ...]: ...


def layout(graph: SkillGraphLike) -> dict[str, tuple[float, float]]:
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
    states = [n for n, d in G.nodes(data=True) if d["kind"] == "state"]
    for i, n in enumerate(states):  # the planner's states: a row under everything else
        pos[n] = (i / max(len(states) - 1, 1), -0.8 - 0.4 * row)
    return pos


def draw(graph: SkillGraphLike, ax: Any = None, labels: bool | None = None) -> Any:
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
    sizes = {n: 12 for n in rest} | {n: 60 for n in own} | {n: 90 for n in shared}
    sizes |= {s: 500 for s in skills}
    nx.draw_networkx_nodes(G, pos, nodelist=rest, ax=ax, node_size=12, node_color="0.75")
    nx.draw_networkx_nodes(G, pos, nodelist=own, ax=ax, node_size=60, node_color="tab:blue")
    nx.draw_networkx_nodes(
        G, pos, nodelist=shared, ax=ax, node_size=90, node_color="tab:orange"
    )
    nx.draw_networkx_nodes(
        G, pos, nodelist=skills, ax=ax, node_size=500, node_shape="s", node_color="tab:green"
    )
    all_texts = list(nx.draw_networkx_labels(
        G, pos, labels={s: s for s in skills}, ax=ax, font_size=9, verticalalignment="bottom"
    ).values())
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
        all_texts += texts.values()
    if pos:
        _fit_limits(ax, pos, sizes, all_texts)
    ax.set_title(f"{len(skills)} skills, {len(pool)} SRUs in the pool, {len(shared)} shared")
    ax.set_axis_off()
    return ax


def _span(c: np.ndarray, lo: np.ndarray, hi: np.ndarray, pixels: float) -> tuple[float, float]:
    """Data limits on one axis that fit every item ``c - lo``..``c + hi`` into ``pixels``.

    ``c`` are the items' data coordinates, ``lo`` and ``hi`` their extents below and
    above it in pixels (constant: text and markers do not scale with the limits).  The
    span ``D`` must satisfy ``c_i + hi_i D / W - (c_j - lo_j D / W) <= D`` for every pair,
    so the least is ``max (c_i - c_j) / (1 - (hi_i + lo_j) / W)``; 2 % of the axes is kept
    free on each side.  Items wider than the axes cannot fit: their share is capped at
    95 % and they overflow.
    """
    width = pixels * 0.96
    share = np.minimum((hi[:, None] + lo[None, :]) / width, 0.95)
    d = float(np.max((c[:, None] - c[None, :]) / (1.0 - share)))
    if not d > 0.0:  # every item at one coordinate
        d = 1.0
    first = float(np.min(c - lo * d / width))
    last = float(np.max(c + hi * d / width))
    span = d / 0.96
    middle = 0.5 * (first + last)
    return middle - 0.5 * span, middle + 0.5 * span


def _fit_limits(ax: Any, pos: dict[str, tuple[float, float]], sizes: dict[str, int],
                texts: list[Any]) -> None:
    """Set the axes' limits so that every node marker and every label lies inside the axes.

    Labels are clipped to the axes (networkx draws them with ``clip_on=True``) and sized in
    points, so the limits autoscaled from the node positions cut the labels at the edges.
    """
    box = ax.get_window_extent()
    if box.width <= 0 or box.height <= 0:
        return
    px = ax.figure.dpi / 72.0
    items = []  # (x, y, left, right, below, above), extents in pixels
    for n, (x, y) in pos.items():
        r = 0.5 * float(np.sqrt(sizes.get(n, 0))) * px
        items.append((x, y, r, r, r, r))
    ax.set_xlim(0.0, 1.0)  # any finite limits: the extents are measured around the anchor
    ax.set_ylim(0.0, 1.0)
    for t in texts:
        x, y = t.get_position()
        ex = t.get_window_extent()
        X, Y = ax.transData.transform((x, y))
        items.append((x, y, X - ex.x0, ex.x1 - X, Y - ex.y0, ex.y1 - Y))
    a = np.array(items, dtype=float)
    ax.set_xlim(*_span(a[:, 0], a[:, 2], a[:, 3], box.width))
    ax.set_ylim(*_span(a[:, 1], a[:, 4], a[:, 5], box.height))


def to_png(graph: SkillGraphLike) -> bytes:
    """The graph drawn on a 9 x 4.5 inch figure, as PNG bytes at 80 dpi."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 4.5))
    FigureCanvasAgg(fig)
    draw(graph, ax=fig.add_subplot())
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80, bbox_inches="tight")
    return buf.getvalue()

