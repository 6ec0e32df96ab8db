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


#: The experiments :func:`reproduce` runs, in order: name -> (module, config class, runner).
#: Each runner is ``run(config, out, *, seed, executor, progress) -> dict`` (JSON-ready but
#: for keys starting with ``_``) and each config class has ``quick()``.
EXPERIMENTS: dict[str, tuple[str, str, str]] = {
    "experiment1": ("robot.experiment1", "Exp1Config", "run_experiment1"),
    "experiment2": ("robot.experiment2", "Exp2Config", "run_experiment2"),
    "experiment3": ("robot.experiment3", "Exp3Config", "run_experiment3"),
}


def _module(name: str) -> Any:
    """The module of experiment ``name`` (imported on first use)."""
    import importlib

    return importlib.import_module(EXPERIMENTS[name][0])


def _configs(quick: bool, config: Any, experiments: Any) -> dict[str, Any]:
    names = list(EXPERIMENTS) if experiments is None else list(experiments)
    for name in names:
        if name not in EXPERIMENTS:
            raise ValueError(f"reproduce experiments: expected names among {list(EXPERIMENTS)}, "
                             f"but got {name!r}")
    given = config if isinstance(config, dict) else (
        {} if config is None else {"experiment1": config})
    for name in given:
        if name not in EXPERIMENTS:
            raise ValueError(f"reproduce config: expected keys among {list(EXPERIMENTS)}, "
                             f"but got {name!r}")
    out = {}
    for name in names:
        if name in given:
            out[name] = given[name]
        else:
            kind = getattr(_module(name), EXPERIMENTS[name][1])
            out[name] = kind.quick() if quick else kind()
    return out


def reproduce(
    out: Path,
    *,
    quick: bool = False,
    seed: int = 0,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    config: Any = None,
    experiments: Any = None,
) -> dict[str, Any]:
    """Run every experiment the project has (:data:`EXPERIMENTS`) and write their files.

    Parameters
    ----------
    out : Path
        Folder of ``summary.json``, ``report.md`` and one sub-folder per experiment.
    quick : bool
        Each experiment's ``quick()`` settings instead of the paper's.
    seed : int
        Seed of everything random; each experiment derives its stages' seeds from it.
    workers, scheduler
        Where the seeded tests run (:func:`planner.make_executor`); the figures do not
        depend on it.
    progress : bool
        Progress bars (tqdm).
    config : Exp1Config or dict, optional
        Settings that override ``quick``'s: an :class:`~robot.experiment1.Exp1Config`, or a
        dict from experiment name to its config.
    experiments : sequence of str, optional
        The experiments to run (default all, in order).

    Returns
    -------
    dict
        The summary (what ``summary.json`` holds).
    """
    from planner import make_executor

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    configs = _configs(quick, config, experiments)
    start = time.perf_counter()
    results: dict[str, Any] = {}
    times: dict[str, float] = {}
    executor = make_executor(workers, scheduler)
    try:
        for name, cfg in configs.items():
            run = getattr(_module(name), EXPERIMENTS[name][2])
            bar = None
            if progress:
                from tqdm.auto import tqdm

                # no total: the number of stages depends on what is learned (the tree's
                # levels, the common-SRU candidates)
                bar = tqdm(desc=name.replace("experiment", "experiment "), unit="stage")

            def tick(stage: str, n: int, bar: Any = bar) -> None:
                if bar is not None:
                    bar.set_postfix_str(stage)
                    bar.update(n)

            t0 = time.perf_counter()
            try:
                results[name] = run(cfg, out / name, seed=seed, executor=executor,
                                    progress=tick)
            finally:
                if bar is not None:
                    bar.close()
            times[name] = time.perf_counter() - t0
    finally:
        executor.shutdown(wait=True)
    wall = time.perf_counter() - start
    summary = _clean(
        {
            **results,
            "seed": seed,
            "quick": quick,
            "workers": workers,
            "scheduler": scheduler,
            "config": {name: _plain(cfg) for name, cfg in configs.items()},
            "experiment_time_s": times,
            "wall_time_s": wall,
            "versions": _versions(),
        }
    )
    (out / "summary.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    write_report(summary, results, out / "report.md")
    return summary


def _fmt(v: Any, nd: int = 2) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "pass" if v else "fail"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    return str(v)


def write_report(summary: dict[str, Any], results: dict[str, Any], path: Path) -> None:
    """``report.md``: the paper's numbers beside ours, from the summary.

    ``results`` are the experiments' own dicts (with their ``_`` objects, e.g. the skills).
    """
    times = summary.get("experiment_time_s", {})
    lines = [
        "# fuzzy-skills: the paper's experiments, reproduced",
        "",
        f"Seed {summary['seed']}, {'quick' if summary['quick'] else 'full'} settings, "
        f"wall time {summary['wall_time_s']:.0f} s"
        + (" (" + ", ".join(f"{k.replace('experiment', 'experiment ')} {v:.0f} s"
                            for k, v in times.items()) + ")" if times else "")
        + ". Every number below is in `summary.json`.",
        "",
    ]
    if "experiment1" in summary:
        lines += _report_experiment1(summary["experiment1"], results.get("experiment1", {}))
    if "experiment2" in summary:
        lines += _report_experiment2(summary["experiment2"])
    if "experiment3" in summary:
        lines += _report_experiment3(summary["experiment3"])
    path.write_text("\n".join(lines))


def _report_experiment1(e: dict[str, Any], exp1: dict[str, Any]) -> list[str]:
    lines = [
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
        f"Paper: {PAPER['first_trial']}; fewer SRUs zig-zag less (\"less zig-zag actions ... "
        "a more straight-line hallway passing skill\"). Three figures here: on the path, the "
        "heading reversals per metre (`robot.simulate.zigzag`) and the sweep, the standard "
        "deviation of the lateral position (`robot.simulate.lateral_sweep`: a wobble of a few "
        "centimetres and a sweep from wall to wall can reverse as often); on the actions, the "
        "turn command's total variation per metre (`robot.simulate.command_variation`, rad/s "
        "per m). Beside them, how hard the level turns away from the nearer wall across the "
        "hallway at heading 0 (mean, rad/s; `robot.experiment1.turn_profile`, figure "
        "`turn_profiles.png`).",
        "",
        "| SRUs | start | first trial | zig-zag | sweep (m) | command variation | turn away "
        "(rad/s) | ended |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in e["levels"]:
        lines.append(
            f"| {row['srus']} | {row['start_angle_deg']:g} deg | "
            f"{_fmt(row['first_trial_success'])} | {_fmt(row['zigzag'])} | "
            f"{_fmt(row['sweep_m'])} | {_fmt(row['command_variation'])} | "
            f"{_fmt(row['turn_away_rad_s'])} | {row['reason']} |"
        )
    demo = e["demonstrations"]
    lines += [
        "",
        "Demonstrator's zig-zag (sweep; command variation, its turn noise included): "
        + ", ".join(f"{_fmt(v)} ({_fmt(demo['sweep_m'][a])} m; "
                    f"{_fmt(demo['command_variation'][a])}) at {a} deg"
                    for a, v in demo["zigzag"].items())
        + f"; its turn away (without the noise) {_fmt(demo['turn_away_rad_s'])} rad/s.",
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
            "| start | first trial | zig-zag | sweep (m) | command variation | refinement "
            "tests: rate, trials mean (var) |",
            "|---|---|---|---|---|---|",
        ]
        for row in e["other_angles"]:
            lines.append(
                f"| {row['start_angle_deg']:g} deg | {_fmt(row['first_trial_success'])}"
                f" | {_fmt(row['zigzag'])} | {_fmt(row['sweep_m'])} | "
                f"{_fmt(row['command_variation'])} | "
                f"{_fmt(row['achievement_rate'])}, "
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
        lines += ["", "### The final 8 SRUs (Table I)", ""]
        f = e.get("final")
        if f:
            greedy = ", ".join(f"{o} from {a} deg" for a, o in f["greedy_outcomes"].items())
            found = (f"it passes from every angle, zig-zag {_fmt(f['greedy_zigzag'])}, sweep "
                     f"{_fmt(f['greedy_sweep_m'])} m" if f["greedy_pass"] else
                     "none passes from every angle; this one from the most")
            lines += [
                f"The tuned skill of refinement test {f['test']} from "
                f"{f['start_angle_deg']:g} deg (passed on trial "
                f"{f['trials_used']}); greedily (no exploration, no learning): {greedy}. "
                f"Of {f['tests_checked']} successful tests, the one that passes greedily from "
                f"the most start angles, then sweeps least ({found})"
                ". A test passes on a learning trial, with exploration on; its tuned skill "
                "need not pass greedily.",
                "",
            ]
        lines += ["```", str(final).rstrip(), "```"]
    lines += [
        "",
        "## Differences from the paper",
        "",
        "- The robot, the laser and the hallway are our pymunk simulation, not Player/Stage "
        "and Purdue's EE building; the demonstrator is a programmed rule, so the number of "
        "initial SRUs depends on how much of the stimulus space the demonstrations cover.",
        "- The hallway is straight (open at its far end, passed 1.5 m before it): the paper's "
        "experiment 3 says the hallway skill never learned the right turn at the end of the "
        "hallway; a robot that has turned more than 90 deg from the hallway's direction has "
        "turned back and failed. The demonstrator reads the rule as a person steers (the "
        "nearer the wall, the harder the turn away; it zig-zags from wall to wall as the "
        "paper's does), and the resolution tree's distances are normalised over the "
        "demonstrations' range, as the paper's Table I is (`robot.experiment1` says what was "
        "measured with the other readings).",
        *_zigzag_difference(e),
        "- The AHC runs with options beyond the paper's (`Exp1Config.refine_params`; "
        "`planner.ahc` measures each): it explores and tunes the turn rate only (the speed "
        "stays as learned: a critic that only counts failures teaches a robot to crawl), with "
        "more exploration (0.3), correlated from step to step (0.5), and every update "
        "capped; with the paper's values alone, 8 SRUs of seed 0 pass from 60 deg in none of "
        "20 tests and from 30 deg in 12 (`benchmarks/refinement_hallway.py --levels 8 --tests "
        "20 --params '{}'`).",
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
    return lines


def _zigzag_difference(e: dict[str, Any]) -> list[str]:
    """The paper's "fewer SRUs zig-zag less", read off this run's levels at the first angle."""
    angle = e["levels"][0]["start_angle_deg"]
    rows = {r["srus"]: r for r in e["levels"] if r["start_angle_deg"] == angle}
    bottom = max(rows)
    passing = [n for n in rows if rows[n]["first_trial_success"] and n < bottom]
    if not rows[bottom]["first_trial_success"] or not passing:
        return []
    small = rows[min(passing)]
    big = rows[bottom]

    def figs(r: dict[str, Any]) -> str:
        return (f"{r['srus']} SRUs turn away at {_fmt(r['turn_away_rad_s'])} rad/s, zig-zag "
                f"{_fmt(r['zigzag'])}, sweep {_fmt(r['sweep_m'])} m, command variation "
                f"{_fmt(r['command_variation'])}")

    straighter = small["sweep_m"] < big["sweep_m"] and small["zigzag"] <= big["zigzag"]
    weaker = small["turn_away_rad_s"] < big["turn_away_rad_s"]
    return [
        f"- Fewer SRUs {'pass' if straighter else 'do not pass'} straighter here (less sweep, "
        f"no more reversals): from {angle:g} deg, {figs(big)}; the smallest level that passes, "
        f"{figs(small)}. Each merge of the resolution tree (eq. 1, unweighted) averages an SRU "
        "that turns with one that goes straight; "
        + (f"here {small['srus']} SRUs turn away from the walls more weakly than {bottom}. "
           if weaker else f"here {small['srus']} SRUs do not turn away more weakly than "
           f"{bottom}. ")
        + "`robot.experiment1` says what this does to the swing, with other demonstrators "
        "(`benchmarks/refinement_hallway.py --first-trials --tests 0` measures them)."
    ]


def _report_experiment2(e: dict[str, Any]) -> list[str]:
    tasks = list(e["refinement"])
    lines = [
        "## Experiment 2: travelling around an ellipse and a circle (common SRUs)",
        "",
        "Each skill is learned from the orbit follower, reduced by its resolution tree, "
        "refined by the AHC; then candidate pairs of SRUs (`S_rule` above a threshold) are "
        "merged in both skills and kept only where refinement tests on both tasks still "
        "reach the required achievement rate (`planner.find_common_srus`).",
        "",
        "| skill | initial SRUs | paper's level | level used | achievement rate, trials mean "
        "(variance) |",
        "|---|---|---|---|---|",
    ]
    for task in tasks:
        r = e["refinement"][task]
        used = next((row for row in r["tried"] if row["srus"] == r["used_srus"]), None)
        figs = (f"{_fmt(used['achievement_rate'])}, {_fmt(used['trials_mean'])} "
                f"({_fmt(used['trials_var'])}) over {used['tests']} x {used['max_trials']}"
                if used else "-")
        lines.append(f"| {task} | {e['learning'][task]['initial_srus']} | {r['wanted_srus']} | "
                     f"{r['used_srus']} | {figs} |")
    lines += [
        "",
        "Common-SRU candidates of the refined skills against the `S_rule` threshold "
        f"(highest `S_rule` {e['similarity']['max']:.3f}):",
        "",
        "| threshold | candidates | paper |",
        "|---|---|---|",
    ]
    for row in e["similarity"]["paper_thresholds"]:
        lines.append(f"| {row['threshold']:.2f} | {row['candidates']} | {row['paper']} |")
    c, after = e["common"], e["after_sharing"]
    lines += [
        "",
        f"Verified: {len(c['accepted'])} common SRUs kept, {len(c['rejected'])} reverted; "
        f"pool of SRUs {after['pool_before']} -> {after['pool_after']} (paper 24 -> 16); "
        "achievement rates after sharing "
        + ", ".join(f"{t} {_fmt(v)}" for t, v in after["achievement_rate"].items())
        + " (paper 1).",
        "",
    ]
    if c["accepted"] or c["rejected"]:
        lines += ["| pair | S_rule | threshold | kept | rates (a, b) |", "|---|---|---|---|---|"]
        for v in c["accepted"] + c["rejected"]:
            lines.append(f"| {v['sru_a']} + {v['sru_b']} | {v['similarity']:.3f} | "
                         f"{v['threshold']:.2f} | {'yes' if v['accepted'] else 'no'} | "
                         f"{_fmt(v['rate_a'])}, {_fmt(v['rate_b'])} |")
        lines.append("")
    laps = []
    for task, runs in e["laps"].items():
        for who, r in runs.items():
            laps.append(f"{task} {who.replace('_', ' on the ')}: "
                        f"{'lap' if r['success'] else r['reason']}")
    lines += [
        "Greedy laps (Fig. 16): " + "; ".join(laps) + ".",
        "",
        "Files: `experiment2/` holds each skill's rule files (initial, level, refined, shared), "
        "the skill graph with the shared SRUs (`skill_graph.graphml`), figures and MCAP logs "
        "of the shared skills.",
        "",
    ]
    return lines


def _report_experiment3(e: dict[str, Any]) -> list[str]:
    s, paper, rep = e["summary"], e["paper"], e["reported_test"]
    lines = [
        "## Experiment 3: the hallway with a circular obstacle (SOS)",
        "",
        "The learned hallway and circle skills are sequenced by the self-organizing-skill "
        "algorithm (`planner.synthesize`, nested Q-learning), which creates new SRUs in "
        "singular states; readings in the docstrings of `planner.sos` and `robot.experiment3` "
        "(among them: the obstacle hallway is 3 m wide, since in a 2 m one the robot cannot "
        "pass beside the obstacle even under the demonstrator, the hallway skill is learned "
        "from experiment 1's demonstrator in that hallway without the obstacle, and the "
        "states are a grid over the stimuli rather than the most activated SRU).",
        "",
        "| | paper | here |",
        "|---|---|---|",
        f"| tests x max trials | robot 20 x 20 | {s['tests']} x {s['max_trials']} |",
        f"| achievement rate | 1.00 | {_fmt(s['achievement_rate'])} |",
        f"| trials to succeed, mean (variance) | robot {paper['robot_trials_mean']} "
        f"({paper['robot_trials_var']}); simulation about "
        f"{paper['simulation_sequencing_trials']} | "
        f"{_fmt(s['trials_mean'])} ({_fmt(s['trials_var'])}) |",
        f"| tests with a singular state | - | {_fmt(s['singular_rate'])} |",
        f"| tests that created new SRUs | - | {_fmt(s['new_sru_rate'])} |",
        f"| trials that created new SRUs | {paper['new_sru_trials'][0]}-"
        f"{paper['new_sru_trials'][1]} | "
        f"{', '.join(str(t) for t in s['new_sru_trials']) or '-'} |",
        f"| tests ended at S11 (no candidate escapes) | - | {s['terminated']} |",
        f"| candidate new SRUs | {paper['candidates']} | {s['candidates']} |",
        "",
    ]
    if not s["achievement_rate"]:
        lines += ["No test of SOS passed the hallway with the obstacle: experiment 3 is not "
                  "reproduced.", ""]
    lines += [
        f"Reported test {rep['test']}: first success "
        f"{rep['first_success'] if rep['first_success'] is not None else 'none'}; greedy "
        f"replay of its policy: {rep['replay']['outcome']} after {rep['replay']['steps']} "
        f"steps, options {' -> '.join(rep['replay']['sequence']) or '-'}.",
        "",
    ]
    for sru in rep["new_srus"]:
        stim = ", ".join(f"{k} {v:.2f}" for k, v in sru["stimuli"].items())
        resp = ", ".join(f"{k} {v:.2f}" for k, v in sru["response"].items())
        lines.append(f"- new SRU {sru['sru']} (trial {sru['trial']}, state {sru['state']}): "
                     f"IF {stim} THEN {resp}")
    lines += [
        "",
        "Files: `experiment3/` holds the skills (`hallway.rules`, `circle.rules`), the new SRUs "
        "(`new_srus.rules`, when there are any) and the skill graph with the skill-to-skill "
        "switches it learned (`skill_graph.graphml`; with a grid of states, the grid cells "
        "are not graph nodes, so only the switches are edges).",
        "",
    ]
    return lines
