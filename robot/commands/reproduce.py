"""``fuzzy-skills reproduce``: the paper's experiments end to end.

A run gets a folder of its own: ``--out`` must be new or empty, or, with ``--overwrite``,
hold an earlier run (``summary.json``).  The run is written into a hidden folder beside
``--out`` and renamed to ``--out`` when it is complete; a failed or interrupted run removes
that folder and leaves ``--out`` as it was; so does a run ended by SIGTERM (``kill``,
``timeout``), which ends it as ``SystemExit(143)`` in the main thread.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rulebase.files import check_parent

from ._args import seed, workers

__all__ = ["register"]


def _check_out(out: Path, overwrite: bool) -> None:
    """Refuse an ``--out`` that holds something other than an earlier run, before any work."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out: expected a folder, but {str(out)!r} is a file")
    if out.is_dir() and any(out.iterdir()):
        if not overwrite:
            raise ValueError(
                f"--out: expected a new or empty folder, but {str(out)!r} holds files; "
                "choose another --out, or add --overwrite to replace an earlier run there"
            )
        if not (out / "summary.json").is_file():
            raise ValueError(
                f"--overwrite: expected {str(out)!r} to hold an earlier run (summary.json), but "
                "it does not; it is left as it is"
            )
    check_parent(out, "--out")


def _check_args(args: argparse.Namespace) -> None:
    from ..experiments.report import EXPERIMENTS

    for name in args.experiments or ():
        if name not in EXPERIMENTS:
            raise ValueError(
                f"--experiments: expected names among {list(EXPERIMENTS)}, but got {name!r}"
            )
    if args.scheduler is not None:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise ImportError(
                f"--scheduler {args.scheduler}: expected the dask extra (dask.distributed), "
                'but it is not installed: pip install -e ".[dask]"'
            ) from None


def _into_place(tmp: Path, out: Path) -> None:
    """Rename the complete run ``tmp`` to ``out``; an earlier run there is removed after."""
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
        os.replace(out, old / out.name)
        try:
            os.replace(tmp, out)
        except BaseException:
            os.replace(old / out.name, out)  # put the earlier run back
            raise
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, out)


@contextmanager
def _sigterm_exits() -> Iterator[None]:
    """Within the block, SIGTERM raises ``SystemExit(143)`` in this process's main thread, so
    that the ``finally`` clauses remove the run's hidden folder and stop the workers; a
    process forked meanwhile (a pool's worker) that gets SIGTERM ends at once, as by
    default.  Outside the main thread (where Python cannot set handlers) nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pid = os.getpid()

    def handler(signum: int, frame: object) -> None:
        if os.getpid() != pid:  # a forked worker: the default action
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        raise SystemExit(128 + signum)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _run(args: argparse.Namespace) -> int:
    from ..experiments import report

    out = Path(os.path.abspath(args.out))
    _check_out(out, args.overwrite)
    _check_args(args)
    with _sigterm_exits():
        # the run goes to a hidden folder beside --out, renamed to --out when complete
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".part", dir=out.parent))
        try:
            mask = os.umask(0)
            os.umask(mask)
            os.chmod(tmp, 0o777 & ~mask)  # mkdtemp's folder is private; the run's is not
            summary = report.reproduce(
                tmp,
                quick=args.quick,
                seed=args.seed,
                workers=args.workers,
                scheduler=args.scheduler,
                progress=not args.no_progress,
                experiments=args.experiments,
            )
            _into_place(tmp, out)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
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
    p.add_argument("--seed", type=seed, default=0, help="seed of everything random (default 0)")
    p.add_argument(
        "--workers",
        type=workers,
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
    p.add_argument("--overwrite", action="store_true",
                   help="replace the earlier run in --out (a folder with summary.json)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--json", action="store_true", help="also print summary.json")
    p.set_defaults(func=_run)
