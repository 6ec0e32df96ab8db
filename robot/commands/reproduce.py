"""``fuzzy-skills reproduce``: the paper's experiments end to end."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

__all__ = ["register"]


def _run(args: argparse.Namespace) -> int:
    from ..report import reproduce

    summary = reproduce(
        Path(args.out),
        quick=args.quick,
        seed=args.seed,
        workers=args.workers,
        scheduler=args.scheduler,
        progress=not args.no_progress,
        experiments=args.experiments,
    )
    e = summary.get("experiment1")
    if e is not None:
        rows = [
            f"{r['srus']} SRUs @ {r['start_angle_deg']:g} deg: rate {r['achievement_rate']:.2f}"
            for r in e["refinement"]
        ]
        print(f"experiment 1: {e['learning']['initial_srus']} initial SRUs; " + "; ".join(rows))
    e = summary.get("experiment2")
    if e is not None:
        a = e["after_sharing"]
        print(f"experiment 2: {a['common_srus']} common SRUs verified, pool {a['pool_before']} -> "
              f"{a['pool_after']}; rates after sharing "
              + ", ".join(f"{t} {v:.2f}" for t, v in a["achievement_rate"].items()))
    e = summary.get("experiment3")
    if e is not None:
        s = e["summary"]
        print(f"experiment 3: SOS passed in {s['achievement_rate']:.2f} of {s['tests']} tests; "
              f"new SRUs at trials {s['new_sru_trials'] or 'none'}")
    print(
        f"wrote {Path(args.out) / 'summary.json'} and report.md in {summary['wall_time_s']:.0f} s"
    )
    if args.json:
        print(json.dumps(summary, indent=2))
    return 0


def register(sub: Any) -> None:
    p = sub.add_parser(
        "reproduce",
        help="run the paper's experiments and write a report",
        description="Run the paper's experiments and write summary.json, "
        "report.md, rule files, the skill graph, figures and MCAP logs.",
    )
    p.add_argument("--quick", action="store_true",
                   help="fewer tests (under 3 minutes on 2 cores)")
    p.add_argument("--out", default="reproduce-out", help="output folder (default reproduce-out)")
    p.add_argument("--seed", type=int, default=0, help="seed of everything random (default 0)")
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="worker processes for the tests (default: all cores; 0: in-process)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        help="a Dask scheduler address (tcp://host:8786) or 'local' (needs the dask extra)",
    )
    p.add_argument(
        "--experiments",
        nargs="+",
        default=None,
        metavar="NAME",
        help="run only these (experiment1 experiment2 experiment3; default all)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--json", action="store_true", help="also print summary.json")
    p.set_defaults(func=_run)
