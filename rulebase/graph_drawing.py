"""Drawing a :class:`rulebase.graph.SkillGraph` with matplotlib (as ``networkx.drawing``).

:func:`layout` places the nodes in rows: skills on top, the pool of SRUs in the middle,
SRUs that only provenance reaches below; :func:`draw` draws them on an axes and
:func:`to_png` renders a figure to PNG bytes (the graph's ``_repr_png_`` in Jupyter).
:func:`draw_policy` draws the policy an SOS run learned over grid cells: the cells on their
grid (:func:`grid_layout`), each with its greedy edge, and the new SRUs.
matplotlib is imported only when something is drawn.
"""

from __future__ import annotations

import io
from collections import defaultdict
from typing import Any, Protocol

import networkx as nx
import numpy as np

__all__ = ["SkillGraphLike", "draw", "draw_policy", "grid_layout", "layout", "to_png"]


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


def _axis(values: dict[str, dict[str, float]], names: tuple[str, ...]) -> dict[str, int]:
    """Per node, its place along one axis of the grid: the cell index of the first name,
    blocks of it (one cell apart) for each index of the next name, and so on."""
    place = {n: 0 for n in values}
    block = 1
    for name in names:
        lows = sorted({d[name] for d in values.values()})
        rank = {v: i for i, v in enumerate(lows)}
        for n, d in values.items():
            place[n] += block * rank[d[name]]
        block *= len(lows) + 1
    return place


def grid_layout(graph: SkillGraphLike, x: tuple[str, ...] | str, y: tuple[str, ...] | str
                ) -> dict[str, tuple[float, float]]:
    """The state nodes on their grid: ``x`` and ``y`` name stimuli whose ``<name>_low``
    attributes place a cell; with several names per axis, the first varies fastest and each
    further one repeats the block of those before it (a gap of one cell between blocks).

    Raises ``ValueError`` if a state node lacks one of the attributes.
    """
    xs = (x,) if isinstance(x, str) else tuple(x)
    ys = (y,) if isinstance(y, str) else tuple(y)
    G = graph.graph
    states = {n: d for n, d in G.nodes(data=True) if d["kind"] == "state"}
    if not states:
        raise ValueError("grid_layout: expected a graph with state nodes, but it has none")
    lows: dict[str, dict[str, float]] = {n: {} for n in states}
    for n, d in states.items():
        for name in (*xs, *ys):
            if f"{name}_low" not in d:
                raise ValueError(f"grid_layout: expected state node {n!r} to have "
                                 f"{name + '_low'!r}, but it has {sorted(d)}")
            lows[n][name] = d[f"{name}_low"]
    px = _axis(lows, xs)
    py = _axis(lows, ys)
    return {n: (float(px[n]), float(py[n])) for n in states}


def draw_policy(graph: SkillGraphLike, x: tuple[str, ...] | str, y: tuple[str, ...] | str,
                ax: Any = None) -> Any:
    """Draw a policy learned over grid cells and return the axes.

    The state nodes with a greedy ``transition`` edge (``greedy=True``) are squares on their
    grid (:func:`grid_layout`), coloured by the option that edge goes to; the other cells
    are light grey dots.  The skills are squares in a row above the grid, each greedy edge a faint
    line from its cell to its skill, the switches between skills (``role="switch"``) curved
    arrows with their counts, and each new SRU a star on the cell it was born in
    (``role="new_sru_state"``), with its name.
    """
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    if ax is None:
        _, ax = plt.subplots(figsize=(9, 7))
    G = graph.graph
    cells = grid_layout(graph, x, y)
    greedy = {u: v for u, v, d in G.edges(data=True)
              if d["kind"] == "transition" and d.get("greedy") is True and u in cells}
    skills = list(graph.skills())
    colour = {s: f"C{i % 10}" for i, s in enumerate(skills)}
    width = max((p[0] for p in cells.values()), default=0.0)
    top = max((p[1] for p in cells.values()), default=0.0)
    pos = {n: cells[n] for n in greedy}
    for i, s in enumerate(skills):
        pos[s] = ((i + 0.5) / len(skills) * width, top + 0.3 * top + 3.0)
    lines = [(u, v) for u, v in greedy.items()]
    nx.draw_networkx_edges(G, pos, edgelist=lines, ax=ax, arrows=False, width=0.5, alpha=0.25,
                           edge_color=[colour.get(v, "0.5") for _, v in lines])
    switches = [(u, v) for u, v, d in G.edges(data=True) if d.get("role") == "switch"]
    nx.draw_networkx_edges(G, pos, edgelist=switches, ax=ax, arrows=True, width=1.2,
                           connectionstyle="arc3,rad=0.3", edge_color="0.2", node_size=900)
    nx.draw_networkx_edge_labels(G, pos, edge_labels={(u, v): G.edges[u, v].get("count", "")
                                                      for u, v in switches},
                                 ax=ax, font_size=7, connectionstyle="arc3,rad=0.3")
    ax.scatter([p[0] for p in cells.values()], [p[1] for p in cells.values()], s=4,
               marker="s", color="0.88", zorder=0)  # every cell, for the grid's shape
    nx.draw_networkx_nodes(G, pos, nodelist=list(greedy), ax=ax, node_shape="s", node_size=40,
                           node_color=[colour.get(v, "0.5") for v in greedy.values()])
    nx.draw_networkx_nodes(G, pos, nodelist=skills, ax=ax, node_shape="s", node_size=900,
                           node_color=[colour[s] for s in skills])
    nx.draw_networkx_labels(G, pos, labels={s: s for s in skills}, ax=ax, font_size=8)
    born = [(u, v) for u, v, d in G.edges(data=True)
            if d.get("role") == "new_sru_state" and v in cells]
    for u, v in born:
        cx, cy = cells[v]
        ax.plot([cx], [cy], marker="*", markersize=14, color="k", zorder=5)
        ax.annotate(G.nodes[u]["name"], (cx, cy), xytext=(4, 4), textcoords="offset points",
                    fontsize=7)
    names = lambda v: " x ".join((v,) if isinstance(v, str) else v)  # noqa: E731
    ax.set_title(f"greedy option of {len(greedy)} cells (x: {names(x)}, y: {names(y)}), "
                 f"{len(born)} new SRUs (stars)", fontsize=9)
    ax.legend(handles=[Line2D([], [], marker="s", ls="", color=colour[s], label=s)
                       for s in skills], fontsize=7, loc="lower right")
    ax.set_axis_off()
    return ax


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

