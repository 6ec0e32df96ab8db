"""``fuzzy-skills reproduce``: run the experiments, write ``summary.json`` and ``report.md``.

``summary.json`` holds every figure of the report, machine-readable, written from the
experiments' typed results (``ExperimentNResult.summary()``); ``report.md`` puts the paper's
numbers (:data:`robot.experiments.paper.PAPER`) beside ours, read from the same results.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
import math
import platform
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from rulebase.files import write_text

from .experiment1 import Experiment1Result, LevelTrial
from .experiment2 import Experiment2Result
from .experiment3 import Experiment3Result
from .paper import PAPER
from .params import Part

__all__ = ["EXPERIMENTS", "reproduce", "write_report"]


def _versions() -> dict[str, str]:
    from importlib import metadata

    out = {"python": platform.python_version()}
    for dist in ("fuzzy-skills", "numpy", "scipy", "networkx", "sympy", "pymunk", "gymnasium",
                 "mcap"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out


def _plain(obj: object) -> object:
    """Dataclasses (the configs and their parameters) as plain dicts; a config's part
    (:class:`robot.experiments.params.Part`) as the fields it sets."""
    if isinstance(obj, Part):
        return _plain(obj.as_dict())
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    return obj


def _clean(obj: object) -> object:
    """JSON-ready: NaN and infinities to None, tuples to lists, keys to str."""
    if isinstance(obj, Mapping):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


@dataclass(frozen=True)
class Experiment:
    """One experiment :func:`reproduce` runs: its module holds ``config`` (a class with
    ``quick()``), ``run(config, *, seed, executor, progress) -> result`` and
    ``write(result, out)``."""

    module: str
    config: str

    def load(self) -> ModuleType:
        return importlib.import_module(self.module)


#: The experiments :func:`reproduce` runs, in order.
EXPERIMENTS: Mapping[str, Experiment] = {
    "experiment1": Experiment("robot.experiments.experiment1", "Exp1Config"),
    "experiment2": Experiment("robot.experiments.experiment2", "Exp2Config"),
    "experiment3": Experiment("robot.experiments.experiment3", "Exp3Config"),
}

Result = Experiment1Result | Experiment2Result | Experiment3Result


def _configs(quick: bool, config: object, experiments: Sequence[str] | None
             ) -> dict[str, object]:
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
            kind = getattr(EXPERIMENTS[name].load(), EXPERIMENTS[name].config)
            out[name] = kind.quick() if quick else kind()
    return out


def _ticker(name: str, progress: bool) -> tuple[Callable[[str, int], None], Callable[[], None]]:
    """``progress(stage, n)`` for experiment ``name`` (a tqdm bar, or nothing) and its close."""
    if not progress:
        return (lambda stage, n: None), (lambda: None)
    from tqdm.auto import tqdm

    # no total: the number of stages depends on what is learned (the tree's levels, the
    # common-SRU candidates)
    bar = tqdm(desc=name.replace("experiment", "experiment "), unit="stage")

    def tick(stage: str, n: int) -> None:
        bar.set_postfix_str(stage)
        bar.update(n)

    return tick, bar.close


def reproduce(
    out: Path,
    *,
    quick: bool = False,
    seed: int = 0,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    config: object = None,
    experiments: Sequence[str] | None = None,
) -> dict[str, object]:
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
        Settings that override ``quick``'s: an :class:`~robot.experiments.experiment1.Exp1Config`,
        or a dict from experiment name to its config.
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
    results: dict[str, Result] = {}
    times: dict[str, float] = {}
    executor = make_executor(workers, scheduler)
    try:
        for name, cfg in configs.items():
            module = EXPERIMENTS[name].load()
            tick, close = _ticker(name, progress)
            t0 = time.perf_counter()
            try:
                results[name] = module.run(cfg, seed=seed, executor=executor, progress=tick)
            finally:
                close()
            module.write(results[name], out / name)
            times[name] = time.perf_counter() - t0
    finally:
        executor.shutdown(wait=True)
    wall = time.perf_counter() - start
    summary = _clean(
        {
            **{name: r.summary() for name, r in results.items()},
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
    write_text(out / "summary.json", json.dumps(summary, indent=2, allow_nan=False) + "\n")
    write_report(results, out / "report.md", seed=seed, quick=quick, wall_time_s=wall,
                 times=times)
    return summary  # type: ignore[return-value]


def _fmt(v: object, nd: int = 2) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "pass" if v else "fail"
    if isinstance(v, float):
        return f"{v:.{nd}f}" if math.isfinite(v) else "-"
    return str(v)


def write_report(results: Mapping[str, Result], path: Path, *, seed: int, quick: bool,
                 wall_time_s: float, times: Mapping[str, float]) -> None:
    """``report.md``: the paper's numbers beside ours, from the experiments' results."""
    lines = [
        "# fuzzy-skills: the paper's experiments, reproduced",
        "",
        f"Seed {seed}, {'quick' if quick else 'full'} settings, "
        f"wall time {wall_time_s:.0f} s"
        + (" (" + ", ".join(f"{k.replace('experiment', 'experiment ')} {v:.0f} s"
                            for k, v in times.items()) + ")" if times else "")
        + ". Every number below is in `summary.json`.",
        "",
    ]
    sections: dict[str, Callable[..., list[str]]] = {
        "experiment1": _report_experiment1, "experiment2": _report_experiment2,
        "experiment3": _report_experiment3}
    for name, section in sections.items():
        if name in results:
            lines += section(results[name])
    write_text(path, "\n".join(lines))


def _report_experiment1(r: Experiment1Result) -> list[str]:
    p = PAPER.experiment1
    demo = r.demonstrations
    lines = [
        "## Experiment 1: passing a hallway",
        "",
        "| | paper | here |",
        "|---|---|---|",
        f"| demonstration samples (10 Hz) | - | {demo.demos.samples} |",
        f"| initial SRUs | {p.initial_srus} | {r.learning.initial_srus} |",
        f"| RBT leaves (dummies) | {p.leaves} ({p.dummies}) | "
        f"{r.resolution.leaves} ({r.resolution.dummies}) |",
    ]
    if r.learning.rmse_fraction_of_range:
        fr = ", ".join(f"{100 * v:.1f} %" for v in r.learning.rmse_fraction_of_range)
        lines.append(f"| training RMSE (of each response's range) | - | {fr} |")
    lines += [
        "",
        "### Every level once (first trial, before reinforcement learning)",
        "",
        f"Paper: {p.first_trial}; fewer SRUs zig-zag less (\"less zig-zag actions ... "
        "a more straight-line hallway passing skill\"). Three figures here: on the path, the "
        "heading reversals per metre (`robot.simulate.zigzag`) and the sweep, the standard "
        "deviation of the lateral position (`robot.simulate.lateral_sweep`: a wobble of a few "
        "centimetres and a sweep from wall to wall can reverse as often); on the actions, the "
        "turn command's total variation per metre (`robot.simulate.command_variation`, rad/s "
        "per m). Beside them, how hard the level turns away from the nearer wall across the "
        "hallway at heading 0 (mean, rad/s; `robot.experiments.experiment1.turn_profile`, figure "
        "`turn_profiles.png`).",
        "",
        "| SRUs | start | first trial | zig-zag | sweep (m) | command variation | turn away "
        "(rad/s) | ended |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in r.levels:
        ep = row.episode
        lines.append(
            f"| {row.srus} | {row.start_angle_deg:g} deg | "
            f"{_fmt(ep.first_trial_success)} | {_fmt(ep.zigzag)} | "
            f"{_fmt(ep.sweep_m)} | {_fmt(ep.command_variation)} | "
            f"{_fmt(row.turn_away_rad_s)} | {row.reason} |"
        )
    lines += [
        "",
        "Demonstrator's zig-zag (sweep; command variation, its turn noise included): "
        + ", ".join(f"{_fmt(run.zigzag)} ({_fmt(run.sweep)} m; "
                    f"{_fmt(run.command_variation)}) at {a:g} deg"
                    for a, run in demo.runs.items())
        + f"; its turn away (without the noise) {_fmt(demo.turn_away_rad_s)} rad/s.",
        "",
        "### Reinforcement refinement (AHC)",
        "",
        "| SRUs | start | tests x max trials | achievement rate | trials mean (variance) | paper |",
        "|---|---|---|---|---|---|",
    ]
    for row in r.refinement:
        paper = "-"
        if row.srus == 8 and row.start_angle_deg in p.refinement_8:
            m, v = p.refinement_8[row.start_angle_deg]
            paper = f"1.00, {m} ({v})"
        elif row.srus in p.insufficient:
            paper = "insufficient (fails within 100 trials)"
        f = row.figures
        lines.append(
            f"| {row.srus} | {row.start_angle_deg:g} deg | {f.tests} x "
            f"{f.max_trials} | {_fmt(f.achievement_rate)} | "
            f"{_fmt(f.trials_mean)} ({_fmt(f.trials_var)}) | {paper} |"
        )
    if r.other_angles:
        lines += [
            "",
            "### The refined 8 SRUs from other start angles (Fig. 14)",
            "",
            "| start | first trial | zig-zag | sweep (m) | command variation | refinement "
            "tests: rate, trials mean (var) |",
            "|---|---|---|---|---|---|",
        ]
        for o in r.other_angles:
            ep, f = o.episode, o.figures
            lines.append(
                f"| {o.start_angle_deg:g} deg | {_fmt(ep.first_trial_success)}"
                f" | {_fmt(ep.zigzag)} | {_fmt(ep.sweep_m)} | "
                f"{_fmt(ep.command_variation)} | "
                f"{_fmt(f.achievement_rate)}, "
                f"{_fmt(f.trials_mean)} ({_fmt(f.trials_var)}) |"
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
    for n, prof in r.activation.items():
        pairs = list(zip(prof.position, prof.activated, strict=True))
        near = sum(c for x, c in pairs if abs(x) > 0.5)
        mid = sum(c for x, c in pairs if abs(x) < 0.3)
        lines.append(f"| {n} | {near} | {mid} |")
    final = r.final_skill
    if final is not None:
        lines += ["", "### The final 8 SRUs (Table I)", ""]
        f = r.final
        if f is not None:
            greedy = ", ".join(f"{o} from {a} deg" for a, o in f.greedy_outcomes.items())
            found = (f"it passes from every angle, zig-zag {_fmt(f.greedy_zigzag)}, sweep "
                     f"{_fmt(f.greedy_sweep_m)} m" if f.greedy_pass else
                     "none passes from every angle; this one from the most")
            lines += [
                f"The tuned skill of refinement test {f.test} from "
                f"{f.start_angle_deg:g} deg (passed on trial "
                f"{f.trials_used}); greedily (no exploration, no learning): {greedy}. "
                f"Of {f.tests_checked} successful tests, the one that passes greedily from "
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
        "demonstrations' range, as the paper's Table I is (`robot.experiments.experiment1` "
        "says what was measured with the other readings).",
        *_zigzag_difference(r.levels),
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


def _zigzag_difference(levels: Sequence[LevelTrial]) -> list[str]:
    """The paper's "fewer SRUs zig-zag less", read off this run's levels at the first angle."""
    angle = levels[0].start_angle_deg
    rows = {r.srus: r for r in levels if r.start_angle_deg == angle}
    bottom = max(rows)
    passing = [n for n in rows if rows[n].episode.first_trial_success and n < bottom]
    if not rows[bottom].episode.first_trial_success or not passing:
        return []
    small = rows[min(passing)]
    big = rows[bottom]

    def figs(r: LevelTrial) -> str:
        return (f"{r.srus} SRUs turn away at {_fmt(r.turn_away_rad_s)} rad/s, zig-zag "
                f"{_fmt(r.episode.zigzag)}, sweep {_fmt(r.episode.sweep_m)} m, command "
                f"variation {_fmt(r.episode.command_variation)}")

    straighter = (small.episode.sweep_m < big.episode.sweep_m
                  and small.episode.zigzag <= big.episode.zigzag)
    weaker = small.turn_away_rad_s < big.turn_away_rad_s
    return [
        f"- Fewer SRUs {'pass' if straighter else 'do not pass'} straighter here (less sweep, "
        f"no more reversals): from {angle:g} deg, {figs(big)}; the smallest level that passes, "
        f"{figs(small)}. Each merge of the resolution tree (eq. 1, unweighted) averages an SRU "
        "that turns with one that goes straight; "
        + (f"here {small.srus} SRUs turn away from the walls more weakly than {bottom}. "
           if weaker else f"here {small.srus} SRUs do not turn away more weakly than "
           f"{bottom}. ")
        + "`robot.experiments.experiment1` says what this does to the swing, with other "
        "demonstrators (`benchmarks/refinement_hallway.py --first-trials --tests 0` measures them)."
    ]


def _report_experiment2(r: Experiment2Result) -> list[str]:
    p, c = PAPER.experiment2, r.common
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
    for task, t in r.tasks.items():
        used = next((row.figures for row in t.tried if row.srus == t.used_srus), None)
        figs = (f"{_fmt(used.achievement_rate)}, {_fmt(used.trials_mean)} "
                f"({_fmt(used.trials_var)}) over {used.tests} x {used.max_trials}"
                if used else "-")
        lines.append(f"| {task} | {t.learning.initial_srus} | {t.wanted_srus} | "
                     f"{t.used_srus} | {figs} |")
    lines += [
        "",
        "Common-SRU candidates of the refined skills against the `S_rule` threshold "
        f"(highest `S_rule` {r.similarity.max:.3f}):",
        "",
        "| threshold | candidates | paper |",
        "|---|---|---|",
    ]
    for t, n in r.similarity.paper_thresholds:
        lines.append(f"| {t:.2f} | {n} | {p.thresholds[t]} |")
    lines += [
        "",
        f"Verified: {len(c.accepted)} common SRUs kept, {len(c.rejected)} reverted; "
        f"pool of SRUs {c.pool_before} -> {c.pool_after} (paper {p.pool_before} -> "
        f"{p.pool_after}); achievement rates after sharing "
        + ", ".join(f"{t} {_fmt(v)}" for t, v in zip(r.tasks, (c.rate_a, c.rate_b),
                                                      strict=True))
        + f" (paper {p.rate_after_sharing:g}).",
        "",
    ]
    if c.accepted or c.rejected:
        lines += ["| pair | S_rule | threshold | kept | rates (a, b) |", "|---|---|---|---|---|"]
        for v in c.accepted + c.rejected:
            lines.append(f"| {v.pair.name_a} + {v.pair.name_b} | {v.pair.similarity:.3f} | "
                         f"{v.pair.threshold:.2f} | {'yes' if v.accepted else 'no'} | "
                         f"{_fmt(float(v.rate_a))}, "
                         f"{_fmt(None if v.rate_b is None else float(v.rate_b))} |")
        lines.append("")
    laps = [f"{task} {who} on the {'task' if scale == 1.0 else 'smaller'}: "
            f"{'lap' if lap.success else lap.reason}"
            for task in r.tasks for (k, who, scale), lap in r.laps.items() if k == task]
    lines += [
        "Greedy laps (Fig. 16): " + "; ".join(laps) + ".",
        "",
        "Files: `experiment2/` holds each skill's rule files (initial, level, refined, shared), "
        "the skill graph with the shared SRUs (`skill_graph.graphml`), figures and MCAP logs "
        "of the shared skills.",
        "",
    ]
    return lines


def _report_experiment3(r: Experiment3Result) -> list[str]:
    paper = PAPER.experiment3
    part = r.summary()
    s, rep = part["summary"], part["reported_test"]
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
        f"| tests x max trials | robot {paper.robot_tests} x {paper.robot_max_trials} | "
        f"{s['tests']} x {s['max_trials']} |",
        f"| achievement rate | {paper.achievement_rate:.2f} | {_fmt(s['achievement_rate'])} |",
        f"| trials to succeed, mean (variance) | robot {paper.robot_trials_mean} "
        f"({paper.robot_trials_var}); simulation about "
        f"{paper.simulation_sequencing_trials} | "
        f"{_fmt(s['trials_mean'])} ({_fmt(s['trials_var'])}) |",
        f"| tests with a singular state | - | {_fmt(s['singular_rate'])} |",
        f"| tests that created new SRUs | - | {_fmt(s['new_sru_rate'])} |",
        f"| trials that created new SRUs | {paper.new_sru_trials[0]}-"
        f"{paper.new_sru_trials[1]} | "
        f"{', '.join(str(t) for t in s['new_sru_trials']) or '-'} |",
        f"| tests ended at S11 (no candidate escapes) | - | {s['terminated']} |",
        f"| candidate new SRUs | {paper.candidates} | {s['candidates']} |",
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
