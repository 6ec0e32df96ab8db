"""Wall time of ``fuzzy-skills reproduce``, stage by stage.

Runs :func:`robot.experiments.report.reproduce` (the quick settings unless ``--full``) and
times each stage from the experiments' own progress calls (``reproduce``'s ``stage_hook``):
the time from one call to the next is the stage of the later call, so a stage's seconds are
the work that ended in its calls.  Besides each experiment's stages (demonstrations,
learning, resolution, levels' first trials, refinement tests, common SRUs, SOS tests...),
``end of run`` is what an experiment's ``run`` did after its last call, ``files`` its files
(rules, graphs, figures, MCAP logs) and ``summary and report`` the two files at the end.

Beside the table: the plain pymunk loop's steps per second (``benchmarks/simulation.py``'s
``_plain_pymunk``, the physics of one robot alone), measured before and after the run in the
same process, the load average, so that machines can be compared, and the CPU seconds of this
process and of its worker processes (``os.times``; on a shared machine they vary less than
the wall time).  The experiments overlap (``reproduce`` starts experiment 2's learning and
experiment 3's skills on the workers first, and writes files in a thread), so a stage's
seconds are the wall time until its calls, not its own work; ``files`` rows are the waits
for the files at the end.  With ``--profile``,
the top functions by cumulative time in this process (cProfile; tests that run in worker
processes are not in it: add ``--workers 0`` to profile them too, at the cost of one core).

Run::

    PYTHONPATH=. /work/venv/bin/python benchmarks/stages.py [--full] [--seed 0] \
        [--workers N] [--experiments experiment1 experiment2] [--profile [--top 40]] \
        [--out DIR] [--json FILE]
"""

from __future__ import annotations

import argparse
import cProfile
import importlib
import io
import json
import os
import pstats
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


class StageClock:
    """``hook(experiment, stage, n)``: the seconds since the previous call go to
    ``(experiment, stage)``; :attr:`rows` holds, in order of first call, each stage's
    calls and seconds."""

    def __init__(self) -> None:
        self.last = time.perf_counter()
        self.rows: dict[tuple[str, str], list[float]] = {}

    def __call__(self, experiment: str, stage: str, n: int) -> None:
        now = time.perf_counter()
        row = self.rows.setdefault((experiment, stage), [0, 0.0])
        row[0] += n
        row[1] += now - self.last
        self.last = now


def pymunk_steps_per_s(steps: int) -> float:
    """The plain pymunk loop of ``benchmarks/simulation.py`` over ``steps`` recorded
    hallway commands (its BLAS settings are not left in this process's environment)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    saved = dict(os.environ)
    try:
        simulation = importlib.import_module("simulation")
    finally:
        os.environ.clear()
        os.environ.update(saved)
        sys.path.remove(str(ROOT / "benchmarks"))
    actions, starts = simulation._record_actions("hallway", steps, seed=1)
    return float(simulation._plain_pymunk("hallway", actions, starts))


def table(clock: StageClock, wall: float) -> list[str]:
    """The stages' seconds as a markdown table, with each experiment's total."""
    lines = ["| experiment | stage | calls | seconds | % of wall |", "|---|---|---|---|---|"]
    totals: dict[str, float] = {}
    for (exp, stage), (n, sec) in clock.rows.items():
        lines.append(f"| {exp} | {stage} | {n:g} | {sec:.1f} | {100 * sec / wall:.0f} |")
        totals[exp] = totals.get(exp, 0.0) + sec
    for exp, sec in totals.items():
        lines.append(f"| {exp} | **total** | | {sec:.1f} | {100 * sec / wall:.0f} |")
    lines.append(f"| all | **wall** | | {wall:.1f} | 100 |")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="the paper's settings (default quick)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=None,
                    help="worker processes (default all cores; 0 in-process)")
    ap.add_argument("--experiments", nargs="+", default=None, metavar="NAME")
    ap.add_argument("--profile", action="store_true", help="cProfile this process")
    ap.add_argument("--top", type=int, default=30, help="functions listed with --profile")
    ap.add_argument("--pymunk-steps", type=int, default=3000)
    ap.add_argument("--out", type=Path, default=None,
                    help="keep the run's files here (a new folder; default a temporary one)")
    ap.add_argument("--json", type=Path, default=None, help="also write the table as JSON")
    args = ap.parse_args()

    from robot.experiments.report import reproduce

    before = pymunk_steps_per_s(args.pymunk_steps)
    load0 = os.getloadavg()
    out = args.out or Path(tempfile.mkdtemp(prefix="stages-"))
    clock = StageClock()
    prof = cProfile.Profile() if args.profile else None
    cpu0 = os.times()
    start = time.perf_counter()
    clock.last = start
    try:
        if prof is not None:
            prof.enable()
        reproduce(out, quick=not args.full, seed=args.seed, workers=args.workers,
                  progress=False, experiments=args.experiments, stage_hook=clock)
        if prof is not None:
            prof.disable()
    finally:
        if args.out is None:
            shutil.rmtree(out, ignore_errors=True)
    wall = time.perf_counter() - start
    cpu1 = os.times()  # the pool's workers have ended: their CPU is in children_*
    cpu_self = cpu1.user + cpu1.system - cpu0.user - cpu0.system
    cpu_workers = (cpu1.children_user + cpu1.children_system - cpu0.children_user
                   - cpu0.children_system)
    load1 = os.getloadavg()
    after = pymunk_steps_per_s(args.pymunk_steps)

    print(f"reproduce {'full' if args.full else 'quick'}, seed {args.seed}, workers "
          f"{'all cores' if args.workers is None else args.workers} ({os.cpu_count()} CPUs): "
          f"wall {wall:.1f} s")
    print(f"CPU: this process {cpu_self:.1f} s, its worker processes {cpu_workers:.1f} s, "
          f"in all {cpu_self + cpu_workers:.1f} s (on a quiet 2-core machine the wall is at "
          f"least half of it)")
    print(f"load average (1, 5, 15 min) before {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}, "
          f"after {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    print(f"plain pymunk loop (hallway, {args.pymunk_steps} steps): {before:,.0f} steps/s "
          f"before, {after:,.0f} after")
    print()
    print("\n".join(table(clock, wall)))
    if prof is not None:
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("cumulative").print_stats(args.top)
        print()
        print(f"top {args.top} functions by cumulative time (this process only)")
        print(buf.getvalue())
    if args.json is not None:
        args.json.write_text(json.dumps({
            "wall_s": wall, "cpu_s": {"process": cpu_self, "workers": cpu_workers},
            "full": args.full, "seed": args.seed, "workers": args.workers,
            "load_before": load0, "load_after": load1,
            "pymunk_steps_per_s": {"before": before, "after": after},
            "stages": [{"experiment": e, "stage": s, "calls": n, "seconds": sec}
                       for (e, s), (n, sec) in clock.rows.items()]}, indent=2) + "\n")


if __name__ == "__main__":
    main()
