"""``fuzzy-skills reproduce``: run the experiments, write ``summary.json`` and ``report.md``.

``summary.json`` holds every figure of the report, machine-readable, written from the
experiments' typed results (``ExperimentNResult.summary()``); ``report.md`` puts the paper's
numbers (:data:`robot.experiments.paper.PAPER`) beside ours, read from the same results.
"""

from __future__ import annotations

import concurrent.futures as cf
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
from typing import Any

from planner.sos import NEW_OPTION
from rulebase.files import write_text

from .experiment1 import Experiment1Result, LevelTrial, OtherAngleRow, RefinementRow
from .experiment2 import Experiment2Result
from .experiment3 import Experiment3Result, paper_skills
from .paper import PAPER
from .params import Part
from .stages import SweepFigures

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
    ``quick()``), ``planned_stages(config) -> {stage: progress calls}``,
    ``run(config, *, seed, executor, progress) -> result`` and ``write(result, out)``; and
    optionally ``start(config, *, seed, executor)``, the work that depends on the config and
    seed alone submitted ahead, whose return value ``run`` takes as ``started``."""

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


class StageBar:
    """``progress(stage, n)`` of one experiment on a bar whose total, the stages planned
    from the config (``planned_stages``), is known before the experiment runs, so the bar
    shows an estimate of the time left.  A stage that runs more often than planned (a
    larger level tried, more candidates verified) raises the total; at :meth:`close`, the
    total is what ran.

    Parameters
    ----------
    bar : tqdm-like
        Has ``total``, ``n``, ``update``, ``set_postfix_str``, ``refresh`` and ``close``.
    planned : mapping of str to int
        Stage -> progress calls planned.
    """

    def __init__(self, bar: Any, planned: Mapping[str, int]) -> None:
        self.bar = bar
        self.planned = dict(planned)
        self.done: dict[str, int] = {}

    def __call__(self, stage: str, n: int) -> None:
        self.done[stage] = self.done.get(stage, 0) + n
        extra = self.done[stage] - self.planned.get(stage, 0)
        if extra > 0:  # beyond the plan: the total grows by what is beyond it
            self.planned[stage] = self.done[stage]
            self.bar.total = sum(self.planned.values())
        left = self.planned.get(stage, 0) - self.done[stage]
        self.bar.set_postfix_str(f"{stage} {self.done[stage]}/{self.done[stage] + left}",
                                 refresh=False)
        self.bar.update(n)

    def close(self) -> None:
        """The total set to what ran, then the bar closed."""
        self.bar.total = sum(self.done.values())
        self.bar.refresh()
        self.bar.close()


def _ticker(name: str, progress: bool, planned: Mapping[str, int]
            ) -> tuple[Callable[[str, int], None], Callable[[], None]]:
    """``progress(stage, n)`` for experiment ``name`` (a tqdm bar with the ``planned``
    stages as its total, or nothing) and its close."""
    if not progress:
        return (lambda stage, n: None), (lambda: None)
    from tqdm.auto import tqdm

    bar = StageBar(tqdm(desc=name.replace("experiment", "experiment "), unit="stage",
                        total=sum(planned.values())), planned)
    return bar, bar.close


def _with_hook(tick: Callable[[str, int], object], hook: Callable[[str, str, int], object],
               name: str) -> Callable[[str, int], None]:
    """``progress(stage, n)`` that calls ``tick(stage, n)``, then ``hook(name, stage, n)``."""
    def both(stage: str, n: int) -> None:
        tick(stage, n)
        hook(name, stage, n)
    return both


def _inputs(name: str, config: object, results: Mapping[str, Result]) -> dict[str, object]:
    """Extra arguments of experiment ``name``'s ``run``: experiment 3 on the paper's inputs
    (``skills_from="paper"``) gets experiment 1's final 8-SRU skill and experiment 2's
    refined circle skill when both ran before it in this run (and experiment 1 has a final
    skill); otherwise nothing, and it runs on the shipped examples
    (:func:`robot.experiments.experiment3.example_skills`)."""
    if name != "experiment3" or getattr(config, "skills_from", None) != "paper":
        return {}
    e1, e2 = results.get("experiment1"), results.get("experiment2")
    if not isinstance(e1, Experiment1Result) or not isinstance(e2, Experiment2Result) \
            or e1.final_skill is None:
        return {}
    return {"skills": paper_skills(e1.final_skill, e2.tasks["circle"].refined),
            "skills_source": "experiments 1 and 2"}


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
    stage_hook: Callable[[str, str, int], object] | None = None,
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
    stage_hook : callable, optional
        ``stage_hook(experiment, stage, n)`` after each piece of work, with the experiment's
        own ``progress(stage, n)`` (beside the bar); then ``(experiment, "end of run", 1)``
        when its ``run`` returns, ``(experiment, "files", 1)`` once its files are written
        (a thread writes them while the next experiment runs; these calls come after the
        last experiment's run, in order) and ``("reproduce", "summary and report", 1)``
        once ``summary.json`` and ``report.md`` are (``benchmarks/stages.py`` times the
        stages from these calls).

    Notes
    -----
    What depends on an experiment's config and seed alone is submitted to the workers
    before the first experiment runs (experiment 2's tasks' learning, experiment 3's
    skills), so that it runs while this process works on the experiments before; every
    result is the same as when each experiment runs alone, whatever the workers.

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
    # one thread writes the experiments' files while the next experiment runs (this process
    # mostly waits for the workers then); the results do not go through a pickle
    writer = cf.ThreadPoolExecutor(max_workers=1, thread_name_prefix="reproduce-files")
    try:
        # the work that depends on an experiment's config and seed alone goes to the workers
        # first, to run while the experiments before it run in this process
        started = {name: _start(EXPERIMENTS[name].load(), cfg, seed, executor)
                   for name, cfg in configs.items()}
        files = {}
        for name, cfg in configs.items():
            module = EXPERIMENTS[name].load()
            tick, close = _ticker(name, progress, module.planned_stages(cfg))
            if stage_hook is not None:
                tick = _with_hook(tick, stage_hook, name)
            t0 = time.perf_counter()
            try:
                results[name] = _run_started(module, cfg, seed, executor, tick,
                                             started[name], _inputs(name, cfg, results))
            finally:
                close()
            if stage_hook is not None:
                stage_hook(name, "end of run", 1)
            times[name] = time.perf_counter() - t0
            files[name] = writer.submit(_timed, module.write, results[name], out / name)
        for name, fut in files.items():
            times[name] += fut.result()
            if stage_hook is not None:
                stage_hook(name, "files", 1)
    except BaseException:
        # a failed or interrupted run: the tests and files not yet started are dropped
        writer.shutdown(wait=True, cancel_futures=True)
        executor.shutdown(wait=True, cancel_futures=True)
        raise
    writer.shutdown(wait=True)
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
    if stage_hook is not None:
        stage_hook("reproduce", "summary and report", 1)
    return summary  # type: ignore[return-value]


def _timed(fn: Callable[..., object], *args: object) -> float:
    """Call ``fn(*args)`` and return the seconds it took (module level: runs in any
    executor)."""
    t0 = time.perf_counter()
    fn(*args)
    return time.perf_counter() - t0


def _start(module: ModuleType, cfg: object, seed: int, executor: Any) -> object:
    """Submit the work of an experiment that depends on its config and seed alone: its
    module's optional ``start(config, seed=, executor=)`` (experiment 2: the tasks' learning;
    experiment 3 on learned skills: their learning).  None when there is nothing to start."""
    begin = getattr(module, "start", None)
    return None if begin is None else begin(cfg, seed=seed, executor=executor)


def _run_started(module: ModuleType, cfg: object, seed: int, executor: Any,
                 tick: Callable[[str, int], None], started: object,
                 inputs: Mapping[str, object]) -> Any:
    """``module.run`` with what :func:`_start` submitted for it, or with ``inputs``
    (:func:`_inputs`) when nothing was started."""
    if started is None:
        return module.run(cfg, seed=seed, executor=executor, progress=tick, **inputs)
    return module.run(cfg, seed=seed, executor=executor, progress=tick, started=started)


def _fmt(v: object, nd: int = 2) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "pass" if v else "fail"
    if isinstance(v, float):
        return f"{v:.{nd}f}" if math.isfinite(v) else "-"
    return str(v)


#: How a row's verdict is reached; report.md states it once, above the experiments.
VERDICT_RULE = (
    "Verdicts: a row with a figure of the paper says whether ours **matches** it or "
    "**differs** (and how). A count, a level, a pass or fail and an achievement rate match "
    "when they are equal; a mean of trials matches when it lies within the paper's mean "
    "+- 2 standard deviations (the paper's \"trials on the variance\", read as a standard "
    "deviation: docs/readings/refinement.md section 19) and, where at least two tests "
    "passed, its standard deviation lies within a factor of 2 of the paper's; trials that "
    "created new SRUs match when every one lies in the paper's range. Rows without a figure "
    "of the paper have no verdict (\"-\").")


def _count(k: int, n: int) -> str:
    """``"k of n"``."""
    return f"{k} of {n}"


def _passes(f: SweepFigures) -> int:
    """The tests of a sweep that passed."""
    return round(f.achievement_rate * f.tests)


def _rate(f: SweepFigures) -> str:
    """An achievement rate with its count: ``"0.50 (3 of 6)"``."""
    return f"{_fmt(f.achievement_rate)} ({_count(_passes(f), f.tests)})"


def _mean_var(mean: float | None, var: float | None, passed: int) -> str:
    """``"mean (variance)"`` of the trials of the tests that passed: both ``-`` when none
    passed, the variance ``-`` when one did (it is not defined for one test)."""
    if passed == 0 or mean is None:
        return "- (-)"
    return f"{_fmt(mean)} ({_fmt(var) if passed >= 2 else '-'})"


def _trials(f: SweepFigures) -> str:
    return _mean_var(f.trials_mean, f.trials_var, _passes(f))


def verdict_equal(ours: object, paper: object, what: str = "") -> str:
    """``"matches"`` when ``ours == paper``, else ``"differs: ours X, the paper's Y"``."""
    if ours == paper:
        return "matches"
    label = f" {what}" if what else ""
    return f"differs: ours{label} {_fmt(ours)}, the paper's {_fmt(paper)}"


def verdict_trials(mean: float | None, var: float | None, passed: int,
                   paper_mean: float, paper_sd: float) -> str:
    """:data:`VERDICT_RULE` for our mean (variance) of trials against the paper's mean
    (standard deviation)."""
    if passed == 0 or mean is None:
        return "differs: no test passed"
    lo, hi = paper_mean - 2.0 * paper_sd, paper_mean + 2.0 * paper_sd
    how = []
    if not lo <= mean <= hi:
        how.append(f"mean {mean:.2f} outside the paper's {lo:.2f}-{hi:.2f}")
    if passed >= 2 and var is not None:
        sd = math.sqrt(var)
        if not paper_sd / 2.0 <= sd <= 2.0 * paper_sd:
            how.append(f"standard deviation {sd:.2f}, the paper's {paper_sd:g}")
    return "matches" if not how else "differs: " + "; ".join(how)


def _join(*verdicts: str) -> str:
    """One verdict of several: matches when all match, else the differences."""
    how = [v.removeprefix("differs: ") for v in verdicts if v != "matches"]
    return "matches" if not how else "differs: " + "; ".join(how)


def first_trial_cell(passed: bool, reason: str, progress_m: float) -> str:
    """A first trial: ``pass``, ``crashed (collision at 2.3 m)`` or ``fail (turned back at
    4.0 m)``."""
    if passed:
        return "pass"
    if reason == "collision":
        return f"crashed (collision at {progress_m:.1f} m)"
    return f"fail ({reason or 'no reason given'} at {progress_m:.1f} m)"


def _path_figures(passed: bool, *values: float) -> list[str]:
    """The path's figures of a run, ``-`` for a run that did not pass (its path ended early,
    so its reversals and sweep per metre say nothing about how it passes)."""
    return [_fmt(v) if passed else "-" for v in values]


def first_trial_table(levels: Sequence[LevelTrial]) -> list[str]:
    """Experiment 1's first trial of every level, with the paper's outcome and a verdict."""
    paper = PAPER.experiment1.first_trial_pass
    lines = [
        "| SRUs | start | first trial | zig-zag | sweep (m) | command variation | turn away "
        "(rad/s) | paper | verdict |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for row in levels:
        ep = row.episode
        ok = ep.first_trial_success
        theirs = paper.get((row.srus, row.start_angle_deg))
        if theirs is None:
            cell, verdict = "-", "-"
        else:
            cell = "pass" if theirs else "fail"
            verdict = ("matches" if ok == theirs else
                       f"differs: ours {'passes' if ok else 'fails'}, the paper's "
                       f"{'passes' if theirs else 'fails'}")
        zig, sweep, cv = _path_figures(ok, ep.zigzag, ep.sweep_m, ep.command_variation)
        lines.append(
            f"| {row.srus} | {row.start_angle_deg:g} deg | "
            f"{first_trial_cell(ok, row.reason, row.progress_m)} | {zig} | {sweep} | {cv} | "
            f"{_fmt(row.turn_away_rad_s)} | {cell} | {verdict} |")
    return lines


def refinement_table(rows: Sequence[RefinementRow]) -> list[str]:
    """Experiment 1's refinement tests per level and angle, with the paper's and a verdict."""
    p = PAPER.experiment1
    lines = [
        "| SRUs | start | tests x max trials | achievement rate | trials mean (variance) | "
        "paper | verdict |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        f = row.figures
        paper, verdict = "-", "-"
        if row.srus == 8 and row.start_angle_deg in p.refinement_8:
            m, sd = p.refinement_8[row.start_angle_deg]
            paper = f"{p.refinement_8_rate:.2f}, {m} (sd {sd})"
            verdict = _join(verdict_equal(f.achievement_rate, p.refinement_8_rate, "rate"),
                            verdict_trials(f.trials_mean, f.trials_var, _passes(f), m, sd))
        elif row.srus in p.insufficient:
            paper = "insufficient (no test passes within 100 trials)"
            verdict = ("matches" if _passes(f) == 0 else
                       f"differs: ours refine ({_count(_passes(f), f.tests)} tests pass "
                       f"within {f.max_trials} trials)")
        lines.append(
            f"| {row.srus} | {row.start_angle_deg:g} deg | {f.tests} x {f.max_trials} | "
            f"{_rate(f)} | {_trials(f)} | {paper} | {verdict} |")
    return lines


def other_angles_table(rows: Sequence[OtherAngleRow]) -> list[str]:
    """The refined 8 SRUs from the other start angles (Fig. 14 shows trajectories only)."""
    lines = [
        "| start | first trial | zig-zag | sweep (m) | command variation | refinement "
        "tests: rate, trials mean (variance) |",
        "|---|---|---|---|---|---|",
    ]
    for o in rows:
        ep, f = o.episode, o.figures
        ok = ep.first_trial_success
        zig, sweep, cv = _path_figures(ok, ep.zigzag, ep.sweep_m, ep.command_variation)
        lines.append(f"| {o.start_angle_deg:g} deg | {_fmt(ok)} | {zig} | {sweep} | {cv} | "
                     f"{_rate(f)}, {_trials(f)} |")
    return lines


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
        VERDICT_RULE,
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
        "| | paper | here | verdict |",
        "|---|---|---|---|",
        f"| demonstration samples (10 Hz) | - | {demo.demos.samples} | - |",
        f"| initial SRUs | {p.initial_srus} | {r.learning.initial_srus} | "
        f"{verdict_equal(r.learning.initial_srus, p.initial_srus)} |",
        f"| RBT leaves (dummies) | {p.leaves} ({p.dummies}) | "
        f"{r.resolution.leaves} ({r.resolution.dummies}) | "
        + _join(verdict_equal(r.resolution.leaves, p.leaves, "leaves"),
                verdict_equal(r.resolution.dummies, p.dummies, "dummies")) + " |",
    ]
    if r.learning.rmse_fraction_of_range:
        fr = ", ".join(f"{100 * v:.1f} %" for v in r.learning.rmse_fraction_of_range)
        lines.append(f"| training RMSE (of each response's range) | - | {fr} | - |")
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
        "hallway at heading 0 (mean, rad/s; `robot.experiments.experiment1.turn_profile`, "
        "figure `turn_profiles.png`). The path's figures are given for runs that pass; a run that "
        "crashed or turned back ended early, and its figures (\"-\") would say nothing "
        "about how it passes. The paper's column is Fig. 12's levels (128 to 8 SRUs).",
        "",
        *first_trial_table(r.levels),
    ]
    lines += [
        "",
        "Demonstrator's zig-zag (sweep; command variation, its turn noise included): "
        + ", ".join((f"{_fmt(run.zigzag)} ({_fmt(run.sweep)} m; "
                     f"{_fmt(run.command_variation)})" if run.success else
                     first_trial_cell(False, run.reason, run.progress)) + f" at {a:g} deg"
                    for a, run in demo.runs.items())
        + f"; its turn away (without the noise) {_fmt(demo.turn_away_rad_s)} rad/s.",
        "",
        "### Reinforcement refinement (AHC)",
        "",
        *refinement_table(r.refinement),
    ]
    if r.other_angles:
        lines += [
            "",
            "### The refined 8 SRUs from other start angles (Fig. 14)",
            "",
            "Fig. 14 shows these trajectories without figures: no verdicts.",
            "",
            *other_angles_table(r.other_angles),
        ]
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
        "Files: `experiment1/` holds the demonstrations (`demos.csv`), the rule files "
        "(`.rules`, and the final skill as `.json`, `.fll`, `.fcl`, `.tex`), the skill graph "
        "(`.graphml`, node-link `.json`), "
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


def threshold_table(rows: Sequence[tuple[float, int]]) -> list[str]:
    """Experiment 2's common-SRU candidates per ``S_rule`` threshold, with the paper's."""
    paper = PAPER.experiment2.thresholds
    lines = ["| threshold | candidates | paper | verdict |", "|---|---|---|---|"]
    for t, n in rows:
        lines.append(f"| {t:.2f} | {n} | {paper[t]} | {verdict_equal(n, paper[t])} |")
    return lines


def sharing_table(pool_before: int, pool_after: int,
                  rates: Mapping[str, float | None]) -> list[str]:
    """Experiment 2's pool of SRUs before and after sharing, and the rates after it."""
    p = PAPER.experiment2
    lines = [
        "| | paper | here | verdict |",
        "|---|---|---|---|",
        f"| pool of SRUs before sharing | {p.pool_before} | {pool_before} | "
        f"{verdict_equal(pool_before, p.pool_before)} |",
        f"| pool of SRUs after sharing | {p.pool_after} | {pool_after} | "
        f"{verdict_equal(pool_after, p.pool_after)} |",
    ]
    for task, rate in rates.items():
        lines.append(f"| {task}'s achievement rate after sharing | "
                     f"{_fmt(p.rate_after_sharing)} | {_fmt(rate)} | "
                     f"{verdict_equal(rate, p.rate_after_sharing, 'rate')} |")
    return lines


def _report_experiment2(r: Experiment2Result) -> list[str]:
    c = r.common
    lines = [
        "## Experiment 2: travelling around an ellipse and a circle (common SRUs)",
        "",
        "Each skill is learned from the orbit follower, reduced by its resolution tree, "
        "refined by the AHC; then candidate pairs of SRUs (`S_rule` above a threshold) are "
        "merged in both skills and kept only where refinement tests on both tasks still "
        "reach the required achievement rate (`planner.find_common_srus`).",
        "",
        "| skill | initial SRUs | paper's level | level used | achievement rate, trials mean "
        "(variance) | verdict (level) |",
        "|---|---|---|---|---|---|",
    ]
    for task, t in r.tasks.items():
        used = next((row.figures for row in t.tried if row.srus == t.used_srus), None)
        figs = (f"{_rate(used)}, {_trials(used)} over {used.tests} x {used.max_trials}"
                if used else "-")
        lines.append(f"| {task} | {t.learning.initial_srus} | {t.wanted_srus} | "
                     f"{t.used_srus} | {figs} | "
                     f"{verdict_equal(t.used_srus, t.wanted_srus, 'level')} |")
    lines += [
        "",
        "Common-SRU candidates of the refined skills against the `S_rule` threshold "
        f"(highest `S_rule` {r.similarity.max:.3f}):",
        "",
        *threshold_table(r.similarity.paper_thresholds),
        "",
        f"Verified: {len(c.accepted)} common SRUs kept, {len(c.rejected)} reverted.",
        "",
        *sharing_table(c.pool_before, c.pool_after,
                       dict(zip(r.tasks, (c.rate_a, c.rate_b), strict=True))),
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
        "Files: `experiment2/` holds each skill's demonstrations (`<skill>_demos.csv`) and rule "
        "files (initial, level, refined, shared), the skill graph with the shared SRUs "
        "(`skill_graph.graphml`, node-link `skill_graph.json`), figures (`figures/*.png`) and "
        "MCAP logs of the shared skills (`logs/*.mcap`).",
        "",
    ]
    return lines


def sos_table(part: Mapping[str, Any]) -> list[str]:
    """Experiment 3's figures beside the paper's, from its part of ``summary.json``."""
    paper = PAPER.experiment3
    s, rows = part["summary"], part["tests"]
    n = int(s["tests"])
    passed = sum(bool(t["success"]) for t in rows)
    singular = sum(bool(t["singular"]) for t in rows)
    created = sum(int(t["new_srus"]) > 0 for t in rows)
    new_trials = [int(t) for t in s["new_sru_trials"]]
    lo, hi = paper.new_sru_trials
    outside = [t for t in new_trials if not lo <= t <= hi]
    new_verdict = ("differs: no trial created new SRUs" if not new_trials else
                   "matches" if not outside else
                   f"differs: trials {', '.join(map(str, outside))} outside {lo}-{hi}")
    mean, var = s["trials_mean"], s["trials_var"]
    return [
        "| | paper | here | verdict |",
        "|---|---|---|---|",
        f"| tests x max trials | robot {paper.robot_tests} x {paper.robot_max_trials} | "
        f"{n} x {s['max_trials']} | "
        + verdict_equal(f"{n} x {s['max_trials']}",
                        f"{paper.robot_tests} x {paper.robot_max_trials}") + " |",
        f"| achievement rate | {paper.achievement_rate:.2f} | "
        f"{_fmt(s['achievement_rate'])} ({_count(passed, n)}) | "
        f"{verdict_equal(s['achievement_rate'], paper.achievement_rate, 'rate')} |",
        f"| trials to succeed, mean (variance) | robot {paper.robot_trials_mean} "
        f"(sd {paper.robot_trials_sd}); simulation about "
        f"{paper.simulation_sequencing_trials} | {_mean_var(mean, var, passed)} | "
        + verdict_trials(mean, var, passed, paper.robot_trials_mean, paper.robot_trials_sd)
        + " |",
        f"| tests with a singular state | - | {_count(singular, n)} | - |",
        f"| tests that created new SRUs | - | {_count(created, n)} | - |",
        f"| trials that created new SRUs | {lo}-{hi} | "
        f"{', '.join(str(t) for t in new_trials) or '-'} | {new_verdict} |",
        f"| tests ended at S11 (no candidate escapes) | - | "
        f"{_count(int(s['terminated']), n)} | - |",
        f"| candidate new SRUs | {paper.candidates} | {s['candidates']} | "
        f"{verdict_equal(s['candidates'], paper.candidates)} |",
        *_greedy_rows(part),
    ]


def _greedy_rows(part: Mapping[str, Any]) -> list[str]:
    """The rows of the saved synthesized skills' greedy runs and of the trials each test
    ran (to its stop, after its first pass; synthesis.md sections 9-10), where the summary
    has them."""
    out = []
    rows = part["tests"]
    if rows and all("trials" in t for t in rows):
        ran = [int(t["trials"]) for t in rows if t["success"]]
        if ran:
            out.append(f"| trials run per passing test, to its stop (mean) | - | "
                       f"{sum(ran) / len(ran):.2f} | - |")
    runs = part.get("composite_runs")
    if runs and runs.get("of"):
        passing = [r for r in runs["runs"] if r["outcome"] == "success"]
        sw = sorted({int(r["switches"]) for r in passing})
        per = "" if not sw else (f"; {sw[0]} switches per pass" if len(sw) == 1 else
                                 f"; {sw[0]}-{sw[-1]} switches per pass")
        out.append(f"| saved synthesized skills that pass greedily | - | "
                   f"{_count(int(runs['passes']), int(runs['of']))}"
                   f"{per} | - |")
    return out


def compress_runs(runs: Sequence[tuple[str, int]], *, head: int = 4, tail: int = 3) -> str:
    """Runs of options as ``hallway x 148 -> circle x 40 -> hallway``: a run of one step
    bare, ``x N`` for N steps; beyond ``head + tail + 1`` runs, the first ``head`` and the
    last ``tail`` with ``... (K more switches) ...`` between them.

    Examples
    --------
    >>> compress_runs([("hallway", 148), ("circle", 1), ("hallway", 3)])
    'hallway x 148 -> circle -> hallway x 3'
    >>> compress_runs([("a", 2), ("b", 1)] * 5, head=2, tail=1)
    'a x 2 -> b -> ... (7 more switches) ... -> b'
    """
    parts = [name if n == 1 else f"{name} x {n}" for name, n in runs]
    if len(parts) > head + tail + 1:
        hidden = len(parts) - head - tail
        parts = [*parts[:head], f"... ({hidden} more switches) ...", *parts[len(parts) - tail:]]
    return " -> ".join(parts) or "-"


def reported_test_lines(rep: Mapping[str, Any]) -> list[str]:
    """Experiment 3's reported test: its first success, the switches of the trial that
    passed, and the greedy replay of its policy, compressed (:func:`compress_runs`)."""
    replay = rep["replay"]
    runs = [(str(n), int(c)) for n, c in replay.get("runs") or []]
    if not runs:  # a summary without the steps of each run: the options alone
        runs = [(str(n), 1) for n in replay["sequence"]]
        unit = "options in order (the steps of each are not recorded)"
    else:
        unit = "runs of one option, `x N` for N control steps" + (
            f" (`{NEW_OPTION}`: a new SRU or a candidate)"
            if any(n == NEW_OPTION for n, _ in runs) else "")
    passed = rep["first_success"]
    last = list(rep.get("last_sequence") or [])
    if passed is None:
        learned = "no trial passed"
    else:
        learned = (f"it passed on trial {passed}, with {max(len(last) - 1, 0)} switches "
                   f"between options ({' -> '.join(last) or '-'})" if len(last) <= 8 else
                   f"it passed on trial {passed}, with {len(last) - 1} switches between "
                   "options")
    return [
        f"Reported test {rep['test']}: {learned}. The greedy replay of its policy (no "
        f"exploration, no learning): {replay['outcome']} after {replay['steps']} steps and "
        f"{max(len(runs) - 1, 0)} switches; {unit}:",
        "",
        f"    {compress_runs(runs)}",
    ]


#: What experiment 3's ``skills_source`` says, in report.md.
_SOURCES = {
    "experiments 1 and 2": "the paper's inputs from this run: experiment 1's final refined "
                           "8-SRU hallway skill and experiment 2's refined circle skill",
    "examples": "the paper's inputs as shipped (experiments 1 and 2 did not run here): the "
                "example skills `experiment3_hallway` and `experiment3_circle`, experiment 1's "
                "refined 8-SRU hallway skill and experiment 2's refined circle skill",
    "learned": "skills learned for experiment 3 from the demonstrators (not the paper's "
               "inputs), the hallway skill in the obstacle task's hallway",
}


def _inputs_line(part: Mapping[str, Any]) -> str:
    """The sentence of report.md that says which skills experiment 3 sequenced, and where."""
    src = str(part["skills_source"])
    sizes = ", ".join(f"{k} {v['srus']} SRUs" for k, v in part["skills"].items())
    world = part.get("world") or {}
    where = ", ".join(f"{k} {v}" for k, v in world.items()) or "the default hallway"
    return (f"Skills: {_SOURCES.get(src, f'given by the caller ({src})')} ({sizes}). "
            f"The obstacle hallway: {where} (`robot.envs.HallwayObstacleEnv`).")


def alone_line(part: Mapping[str, Any]) -> str | None:
    """The sentence of report.md that says how each given skill fares alone in the obstacle
    hallway, and whether the task needs sequencing; None for a summary without it."""
    alone = part.get("skills_alone")
    if not alone:
        return None
    ends = "; ".join(
        f"{name}: {run['outcome']} ({run['reason']}) after {run['steps']} steps at "
        f"x = {float(run['x']):.2f} m" for name, run in alone.items())
    passing = [name for name, run in alone.items() if run["outcome"] == "success"]
    verdict = (f"The {' and '.join(passing)} skill passes alone here: the task needs no "
               "sequencing, and the figures above say nothing about SOS" if passing else
               "Neither passes alone: the task needs them sequenced")
    return (f"Each skill alone, greedily from the trials' start: {ends}. {verdict} "
            "(`docs/readings/experiment3.md`, \"A world for any hallway skill\").")


def _world_flags(r: Experiment3Result) -> str:
    """The ``fuzzy-skills simulate`` flags of experiment 3's world (``--width``,
    ``--obstacle-y``, ``--heading-axis``; its other fields have no flag)."""
    world = r.config.obstacle_env.as_dict()
    flags = "".join(f" --{flag} {world[key]:g}" for key, flag in
                    (("width", "width"), ("obstacle_y", "obstacle-y")) if key in world)
    if "heading_axis" in world:
        flags += f" --heading-axis {world['heading_axis']}"
    return flags


def _report_experiment3(r: Experiment3Result) -> list[str]:
    part = r.summary()
    s, rep = part["summary"], part["reported_test"]
    lines = [
        "## Experiment 3: the hallway with a circular obstacle (SOS)",
        "",
        "The learned hallway and circle skills are sequenced by the self-organizing-skill "
        "algorithm (`planner.synthesize`, nested Q-learning), which creates new SRUs in "
        "singular states; readings in `docs/readings/synthesis.md` and "
        "`docs/readings/experiment3.md` "
        "(among them: the states are a grid over the stimuli rather than the most activated "
        "SRU).",
        "",
        _inputs_line(part),
        "",
        *sos_table(part),
        "",
    ]
    alone = alone_line(part)
    if alone is not None:
        lines += [alone, ""]
    if not s["achievement_rate"]:
        lines += ["No test of SOS passed the hallway with the obstacle: experiment 3 is not "
                  "reproduced.", ""]
    lines += [*reported_test_lines(rep), ""]
    for sru in rep["new_srus"]:
        stim = ", ".join(f"{k} {v:.2f}" for k, v in sru["stimuli"].items())
        resp = ", ".join(f"{k} {v:.2f}" for k, v in sru["response"].items())
        lines.append(f"- new SRU {sru['sru']} (trial {sru['trial']}, state {sru['state']}): "
                     f"IF {stim} THEN {resp}")
    lines += [
        "",
        "Files: `experiment3/` holds the skills (`hallway.rules`, `circle.rules`), the new SRUs "
        "(`new_srus.rules`, when there are any), the reported test's synthesized skill "
        "(`obstacle_pass.composite`, `obstacle_pass.composite.json`: `fuzzy-skills simulate "
        f"experiment3/obstacle_pass.composite --task obstacle{_world_flags(r)}` "
        "runs it greedily in the experiment's world), "
        "the reported test's skill graph (`skill_graph.graphml`, node-link "
        "`skill_graph.json`): the grid's cells as state nodes with their bounds and failure "
        "counts, an edge from each visited cell to each option taken there with its learned "
        "Q, visits and whether it is the greedy one, the new SRUs linked to their cells and "
        "the skill-to-skill switches (drawn in `figures/skill_graph.png`: each visited cell on "
        "its grid in the colour of its greedy option, the new SRUs as stars), "
        "figures (`figures/sos_learning.png`: every test's trials and the trials each took to "
        "pass; `figures/replay.png`: the greedy replay's path coloured by option) and the "
        "greedy replay's MCAP log (`logs/replay.mcap`, each switch of option an event; open it "
        "in Foxglove).",
        "",
    ]
    return lines
