"""``fuzzy-skills reduce``, ``levels``, ``similar`` and ``graph``: resolution and sharing.

- ``fuzzy-skills reduce FILE --to 8 -o small.rules`` writes the skill at one level of its
  resolution tree (prints it when ``-o`` is not given).
- ``fuzzy-skills levels FILE`` prints the tree's levels: level, SRUs, dummies, copies.
- ``fuzzy-skills similar A B --threshold 0.3`` prints the common-SRU candidates of two
  skills with their S_rule.
- ``fuzzy-skills graph FILES... --graphml out.graphml --png out.png`` builds the skill
  graph of the skills (optionally merging common SRUs) and exports it.

Trees are built with ``--seed`` (default 0), so the same command gives the same rules.
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import sys
from typing import Any

from ._args import check_outputs, load_skill, positive_int, save_checked, seed

__all__ = ["register"]


def _reduce(args: argparse.Namespace) -> int:
    from rulebase.io import SUFFIXES
    from rulebase.resolution import reduce_skill

    (out,) = check_outputs((args.output, SUFFIXES, "-o"))
    skill = load_skill(args.file)
    small = reduce_skill(skill, args.to, seed=args.seed)
    if out is None:
        sys.stdout.write(str(small))
        return 0
    path = save_checked(small, out)
    print(f"wrote {path} ({small.n_srus} SRUs at level {args.to}, from {skill.n_srus}; "
          f"seed {args.seed})")
    return 0


def _levels(args: argparse.Namespace) -> int:
    from rulebase.resolution import resolution_tree, tree_levels

    skill = load_skill(args.file)
    tree = resolution_tree(skill, seed=args.seed)
    levels = tree_levels(tree)
    rows = []
    for level, sk in levels.items():
        nodes = [d for _, d in tree.nodes(data=True) if d["level"] == level]
        dummies = sum(d["dummy"] for d in nodes)
        # a copy: a node whose SRU comes from one real child (the other is a dummy)
        copies = sum(1 for n, d in tree.nodes(data=True) if d["level"] == level and not d["dummy"]
                     and sum(not tree.nodes[c]["dummy"] for c in tree.successors(n)) == 1)
        rows.append((level, sk.n_srus, dummies, copies))
    print(f"skill {skill.name}: {skill.n_srus} SRUs, resolution tree of depth "
          f"{tree.graph['depth']} (seed {args.seed})")
    print(f"{'level':>6} {'SRUs':>6} {'dummies':>8} {'copies':>7}")
    for row in rows:
        print(f"{row[0]:>6} {row[1]:>6} {row[2]:>8} {row[3]:>7}")
    return 0


def _similar(args: argparse.Namespace) -> int:
    from rulebase.common import common_sru_candidates

    a, b = load_skill(args.a), load_skill(args.b)
    pairs = common_sru_candidates(a, b, args.threshold, method=args.method)
    print(f"{len(pairs)} common-SRU candidates of {a.name} ({a.n_srus} SRUs) and {b.name} "
          f"({b.n_srus} SRUs) at S_rule >= {args.threshold} ({args.method}); "
          f"pool {a.n_srus + b.n_srus} -> {a.n_srus + b.n_srus - len(pairs)} SRUs if all are kept")
    if pairs:
        wa = max(len(a.name) + 1, *(len(p.name_a) for p in pairs))
        wb = max(len(b.name) + 1, *(len(p.name_b) for p in pairs))
        print(f"{'#':>3} {a.name + ':':<{wa}} {b.name + ':':<{wb}} {'S_rule':>8}")
        for k, p in enumerate(pairs, 1):
            print(f"{k:>3} {p.name_a:<{wa}} {p.name_b:<{wb}} {p.similarity:>8.4f}")
    return 0


def _graph(args: argparse.Namespace) -> int:
    from rulebase.common import common_sru_candidates, merge_common
    from rulebase.files import atomic_path
    from rulebase.graph import SkillGraph

    graphml, json_out, png = check_outputs(
        (args.graphml, (".graphml",), "--graphml"),
        (args.json, (".json",), "--json"),
        (args.png, (".png",), "--png"),
    )
    skills = [load_skill(f) for f in args.files]
    graph = SkillGraph.from_skills(*skills)
    if args.merge_threshold is not None:
        for a, b in itertools.combinations(graph.skills(), 2):
            sa, sb = graph.skill(a), graph.skill(b)
            if sa.stimulus_names != sb.stimulus_names or sa.response_names != sb.response_names:
                continue  # skills over other variables share nothing
            pairs = common_sru_candidates(sa, sb, args.merge_threshold)
            graph = merge_common(graph, a, b, pairs)
    print(f"{len(graph.skills())} skills, {graph.pool_size()} SRUs in the pool "
          f"({sum(s.n_srus for s in skills)} before sharing), "
          f"{graph.graph.number_of_nodes()} nodes, {graph.graph.number_of_edges()} edges")
    written = []
    # every output goes to a temporary file; all are renamed into place when all are written
    with contextlib.ExitStack() as stack:
        if graphml is not None:
            graph.to_graphml(stack.enter_context(atomic_path(graphml)))
            written.append(graphml)
        if json_out is not None:
            graph.to_node_link(stack.enter_context(atomic_path(json_out)))
            written.append(json_out)
        if png is not None:
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            fig = Figure(figsize=(10, 5))
            FigureCanvasAgg(fig)
            graph.draw(ax=fig.add_subplot())
            fig.savefig(stack.enter_context(atomic_path(png)), dpi=120, bbox_inches="tight")
            written.append(png)
    for path in written:
        print(f"wrote {path}")
    return 0


def _threshold(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], but got {text!r}") from None
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1], but got {text!r}")
    return value


def register(subparsers: Any) -> None:
    """Add ``reduce``, ``levels``, ``similar`` and ``graph`` to the ``fuzzy-skills`` parser."""
    p = subparsers.add_parser(
        "reduce", help="reduce a skill to one level of its resolution tree",
        description="Build the resolution binary tree of FILE's SRUs (Lin & Lee's RBT) and "
                    "write the skill at level N (see `fuzzy-skills levels FILE`).")
    p.add_argument("file", metavar="FILE", help="a .rules, .json or .fll file")
    p.add_argument("--to", type=positive_int, required=True, metavar="N", help="the level, e.g. 8")
    p.add_argument("-o", "--output", metavar="OUT", default=None,
                   help="write to OUT (format by suffix) instead of printing")
    p.add_argument("--seed", type=seed, default=0, help="seed of the tree's 2-means (default 0)")
    p.set_defaults(func=_reduce)

    p = subparsers.add_parser(
        "levels", help="list the levels of a skill's resolution tree",
        description="Print the levels of FILE's resolution tree: nodes per level, real SRUs, "
                    "dummy nodes, and SRUs copied from a single child.")
    p.add_argument("file", metavar="FILE", help="a .rules, .json or .fll file")
    p.add_argument("--seed", type=seed, default=0, help="seed of the tree's 2-means (default 0)")
    p.set_defaults(func=_levels)

    p = subparsers.add_parser(
        "similar", help="common-SRU candidates of two skills",
        description="Pairs of SRUs, one of A and one of B, with S_rule >= the threshold, "
                    "matched one to one from the most similar.")
    p.add_argument("a", metavar="A", help="a .rules, .json or .fll file")
    p.add_argument("b", metavar="B", help="a .rules, .json or .fll file")
    p.add_argument("--threshold", type=_threshold, required=True, metavar="T",
                   help="the S_rule threshold in [0, 1], e.g. 0.3")
    p.add_argument("--method", choices=["lin-lee", "exact"], default="lin-lee",
                   help="|A n B| by Lin & Lee's triangles (default) or exactly")
    p.set_defaults(func=_similar)

    p = subparsers.add_parser(
        "graph", help="build and export the skill graph of some skills",
        description="Build the skill graph of FILES (skill and SRU nodes, has edges), "
                    "optionally share common SRUs, and export it.")
    p.add_argument("files", nargs="+", metavar="FILE", help=".rules, .json or .fll files")
    p.add_argument("--graphml", metavar="OUT", default=None, help="write GraphML to OUT")
    p.add_argument("--json", metavar="OUT", default=None, help="write node-link JSON to OUT")
    p.add_argument("--png", metavar="OUT", default=None, help="draw the graph into OUT")
    p.add_argument("--merge-threshold", type=_threshold, default=None, metavar="T",
                   help="merge the common-SRU candidates (S_rule >= T) of each pair of skills")
    p.set_defaults(func=_graph)
