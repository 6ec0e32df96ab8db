"""``fuzzy-skills reproduce``: run the experiments, write ``summary.json`` and ``report.md``.

``summary.json`` holds every figure of the report, machine-readable; ``report.md`` puts the
paper's numbers beside ours.  Nothing in the report is typed in by hand except the paper's
own numbers (:data:`PAPER`), which are quoted from its §5.1.
"""

from __future__ import annotations

import json
import math
import platform
import time
from pathlib import Path
from typing import Any

__all__ = ["PAPER", "reproduce", "write_report"]

#: The paper's figures for experiment 1 (§5.1, Figs. 11-15, Table I).
PAPER: dict[str, Any] = {
    "initial_srus": 124,
    "leaves": 128,
    "dummies": 4,
    "first_trial": "8 SRUs fail at 30 deg; every level below 128 fails at 60 deg",
    "refinement_8": {30.0: (8.21, 1.31), 60.0: (12.12, 1.73)},
    "insufficient": (4, 2),
}


def _versions() -> dict[str, str]:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for dist in (
        "fuzzy-skills",
        "numpy",
        "scipy",
        "networkx",
        "sympy",
        "pymunk",
        "gymnasium",
        "mcap",
    ):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def _plain(obj: Any) -> Any:
    """Dataclasses (the configs and their RefineParams) as plain dicts."""
    import dataclasses

    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


def _clean(obj: Any) -> Any:
    """JSON-ready: NaN to None, tuples to lists, private keys dropped."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items() if not str(k).startswith("_")}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def reproduce(
    out: Path,
    *,
    quick: bool = False,
    seed: int = 0,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    config: Any = None,
) -> dict[str, Any]:
    """Run every experiment the project has and write its files into ``out``.

    ``config`` (an :class:`~robot.experiment1.Exp1Config`) overrides the settings that
    ``quick`` chooses.  Returns the summary (what ``summary.json`` holds).
    """
    from planner import make_executor

    from .experiment1 import Exp1Config, run_experiment1

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if config is None:
        config = Exp1Config.quick() if quick else Exp1Config()
    start = time.perf_counter()
    bar = None
    if progress:
        from tqdm.auto import tqdm

        n_steps = 4 + 8 + len(config.refine_levels) * len(config.angles) + len(config.other_angles)
        bar = tqdm(total=n_steps, desc="experiment 1", unit="stage")

    def tick(stage: str, n: int) -> None:
        if bar is not None:
            bar.set_postfix_str(stage)
            bar.update(n)

    executor = make_executor(workers, scheduler)
    try:
        exp1 = run_experiment1(
            config, out / "experiment1", seed=seed, executor=executor, progress=tick
        )
    finally:
        executor.shutdown(wait=True)
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start
    summary = _clean(
        {
            "experiment1": exp1,
            "seed": seed,
            "quick": quick,
            "workers": workers,
            "scheduler": scheduler,
            "config": {"experiment1": _plain(config)},
            "wall_time_s": wall,
            "versions": _versions(),
        }
    )
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    write_report(summary, exp1, out / "report.md")
    return summary


def _fmt(v: Any, nd: int = 2) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "pass" if v else "fail"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    return str(v)


def write_report(summary: dict[str, Any], exp1: dict[str, Any], path: Path) -> None:
    """``report.md``: the paper's numbers beside ours, from the summary."""
    e = summary["experiment1"]
    lines = [
        "# fuzzy-skills: the paper's experiments, reproduced",
        "",
        f"Seed {summary['seed']}, {'quick' if summary['quick'] else 'full'} settings, "
        f"wall time {summary['wall_time_s']:.0f} s. Every number below is in `summary.json`.",
        "",
        "## Experiment 1: passing a hallway",
        "",
        "| | paper | here |",
        "|---|---|---|",
        f"| demonstration samples (10 Hz) | - | {e['demonstrations']['samples']} |",
        f"| initial SRUs | {PAPER['initial_srus']} | {e['learning']['initial_srus']} |",
        f"| RBT leaves (dummies) | {PAPER['leaves']} ({PAPER['dummies']}) | "
        f"{e['resolution']['leaves']} ({e['resolution']['dummies']}) |",
    ]
    if e["learning"].get("rmse_fraction_of_range"):
        fr = ", ".join(f"{100 * v:.1f} %" for v in e["learning"]["rmse_fraction_of_range"])
        lines.append(f"| training RMSE (of each response's range) | - | {fr} |")
    lines += [
        "",
        "### Every level once (first trial, before reinforcement learning)",
        "",
        f"Paper: {PAPER['first_trial']}; fewer SRUs zig-zag less. Zig-zag here: "
        "heading reversals per metre of path (`robot.simulate.zigzag`).",
        "",
        "| SRUs | start | first trial | zig-zag | ended |",
        "|---|---|---|---|---|",
    ]
    for row in e["levels"]:
        lines.append(
            f"| {row['srus']} | {row['start_angle_deg']:g} deg | "
            f"{_fmt(row['first_trial_success'])} | {_fmt(row['zigzag'])} | "
            f"{row['reason']} |"
        )
    demo = e["demonstrations"]["zigzag"]
    lines += [
        "",
        "Demonstrator's zig-zag: "
        + ", ".join(f"{_fmt(v)} at {a} deg" for a, v in demo.items())
        + ".",
        "",
        "### Reinforcement refinement (AHC)",
        "",
        "| SRUs | start | tests x max trials | achievement rate | trials mean (variance) | paper |",
        "|---|---|---|---|---|---|",
    ]
    for row in e["refinement"]:
        paper = "-"
        if row["srus"] == 8 and row["start_angle_deg"] in PAPER["refinement_8"]:
            m, v = PAPER["refinement_8"][row["start_angle_deg"]]
            paper = f"1.00, {m} ({v})"
        elif row["srus"] in PAPER["insufficient"]:
            paper = "insufficient (fails within 100 trials)"
        lines.append(
            f"| {row['srus']} | {row['start_angle_deg']:g} deg | {row['tests']} x "
            f"{row['max_trials']} | {_fmt(row['achievement_rate'])} | "
            f"{_fmt(row['trials_mean'])} ({_fmt(row['trials_var'])}) | {paper} |"
        )
    if e.get("other_angles"):
        lines += [
            "",
            "### The refined 8 SRUs from other start angles (Fig. 14)",
            "",
            "| start | first trial | zig-zag | refinement tests: rate, trials mean (var) |",
            "|---|---|---|---|",
        ]
        for row in e["other_angles"]:
            lines.append(
                f"| {row['start_angle_deg']:g} deg | {_fmt(row['first_trial_success'])}"
                f" | {_fmt(row['zigzag'])} | {_fmt(row['achievement_rate'])}, "
                f"{_fmt(row['trials_mean'])} ({_fmt(row['trials_var'])}) |"
            )
    lines += [
        "",
        "### SRU activations across the hallway (Fig. 15)",
        "",
        "Activated SRUs (firing >= 0.5) summed over headings -90..90 deg, by lateral "
        "position (-1 right wall, +1 left wall):",
        "",
        "| SRUs | near the walls (abs pos > 0.5) | middle (abs pos < 0.3) |",
        "|---|---|---|",
    ]
    for n, prof in e["activation"].items():
        near = sum(
            c for p, c in zip(prof["position"], prof["activated"], strict=True) if abs(p) > 0.5
        )
        mid = sum(
            c for p, c in zip(prof["position"], prof["activated"], strict=True) if abs(p) < 0.3
        )
        lines.append(f"| {n} | {near} | {mid} |")
    final = exp1.get("_skills", {}).get("final")
    if final is not None:
        lines += ["", "### The final 8 SRUs (Table I)", "", "```", str(final).rstrip(), "```"]
    lines += [
        "",
        "## Differences from the paper",
        "",
        "- The robot, the laser and the hallway are our pymunk simulation, not Player/Stage "
        "and Purdue's EE building; the demonstrator is a programmed rule, so the number of "
        "initial SRUs depends on how much of the stimulus space the demonstrations cover.",
        "- The paper does not give FALCON's learning rates, the rule-elimination threshold "
        "or the exploration schedule of the critic; the readings taken are in the "
        "docstrings of `rulebase.learning`, `rulebase.resolution` and `planner.ahc`.",
        "- Quick settings use far fewer tests and trials than the paper's 100 x 100; "
        "their rates and means are noisy.",
        "",
        "Files: `experiment1/` holds the rule files (`.rules`, and the final skill as "
        "`.json`, `.fll`, `.fcl`, `.tex`), the skill graph (`.graphml`, node-link `.json`), "
        "figures (`figures/*.png`) and MCAP logs (`logs/*.mcap`, open them in Foxglove).",
        "",
    ]
    path.write_text("\n".join(lines))
