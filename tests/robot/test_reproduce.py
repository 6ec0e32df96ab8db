"""``fuzzy-skills reproduce``: the summary's shape, and results that do not depend on where the
tests run."""

from __future__ import annotations

import json
from dataclasses import replace

import pytest
from test_experiment2 import TINY as TINY2
from test_experiment3 import TINY as TINY3

from robot.experiments.experiment1 import Exp1Config
from robot.experiments.paper import PAPER
from robot.experiments.report import EXPERIMENTS, VERDICT_RULE, reproduce
from robot.mcap_log import summarise

TINY1 = Exp1Config(demo_seconds=40.0, n_tests=2, max_trials=2, other_tests=1,
                   refine_levels=(8,), other_angles=(-30.0,), learner={"epochs": 5})
#: experiment 3 on the paper's inputs: experiments 1 and 2's skills when they ran before it
TINY = {"experiment1": TINY1, "experiment2": TINY2,
        "experiment3": replace(TINY3, skills_from="paper")}


def _figures(summary):
    """Everything but the wall times and where it ran."""
    return {k: v for k, v in summary.items()
            if k not in ("wall_time_s", "experiment_time_s", "workers", "scheduler")}


def test_summary_has_the_documented_shape(tmp_path, monkeypatch):
    import robot.experiments.report as report_module

    seen = {}  # experiment -> (stages planned before it ran, progress calls made)

    def ticker(name, progress, planned):
        seen[name] = (dict(planned), {})

        def tick(stage, n):
            seen[name][1][stage] = seen[name][1].get(stage, 0) + n

        return tick, lambda: None

    monkeypatch.setattr(report_module, "_ticker", ticker)
    summary = reproduce(tmp_path, seed=3, workers=0, progress=False, config=TINY)
    # every experiment's bar had a total before it ran, of the stages it then ran
    assert set(seen) == set(EXPERIMENTS)
    for name, (planned, done) in seen.items():
        assert set(done) <= set(planned), name
    assert seen["experiment3"][0] == seen["experiment3"][1] == {"skills": 1, "tests": 2,
                                                                "report": 1}
    planned1, done1 = seen["experiment1"]
    assert {k: v for k, v in done1.items() if k != "other angles"} == {
        k: v for k, v in planned1.items() if k != "other angles"}
    assert set(summary["experiment_time_s"]) == set(EXPERIMENTS)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk == summary
    for key in ("experiment1", "seed", "quick", "wall_time_s", "versions"):
        assert key in summary
    e = summary["experiment1"]
    assert {"srus", "start_angle_deg", "first_trial_success", "zigzag"} <= set(e["levels"][0])
    assert {"srus", "start_angle_deg", "tests", "max_trials", "achievement_rate", "trials_mean",
            "trials_var"} <= set(e["refinement"][0])
    assert [r["srus"] for r in e["refinement"]] == [8, 8]
    assert {r["start_angle_deg"] for r in e["levels"]} == {30.0, 60.0}
    assert e["learning"]["initial_srus"] > 8
    report = (tmp_path / "report.md").read_text()
    assert f"| initial SRUs | {PAPER.experiment1.initial_srus} |" in report
    assert report.count(VERDICT_RULE) == 1
    assert "| paper | verdict |" in report  # the first-trial and refinement tables
    for table in ("first trial | zig-zag", "tests x max trials | achievement rate",
                  "threshold | candidates | paper | verdict", "| | paper | here | verdict |"):
        assert table in report, table
    files = {p.name for p in (tmp_path / "experiment1").rglob("*")}
    assert {"initial.rules", "level_008.rules", "skill_graph.graphml", "demos.csv",
            "fig15_activation.png", "demonstrator_30deg.mcap"} <= files
    e3 = summary["experiment3"]
    # experiment 3 ran on experiment 1's final 8 SRUs and experiment 2's refined circle skill
    # (or, when experiment 1 has no final skill, on the shipped examples)
    from rulebase import load_skill

    if "final" in e:
        assert e3["skills_source"] == "experiments 1 and 2"
        assert load_skill(tmp_path / "experiment3" / "hallway.rules").srus == load_skill(
            tmp_path / "experiment1" / "final_8.rules").srus
        circle = [p for p in (tmp_path / "experiment2").glob("circle_*_refined.rules")]
        assert len(circle) == 1 and load_skill(circle[0]).srus == load_skill(
            tmp_path / "experiment3" / "circle.rules").srus
    else:
        assert e3["skills_source"] == "examples"
    assert {"tests", "max_trials", "achievement_rate", "trials_mean", "trials_var",
            "new_sru_trials"} <= set(e3["summary"])
    assert "## Experiment 3" in report and "## Experiment 2" in report
    assert {"similarity", "common", "after_sharing"} <= set(summary["experiment2"])
    assert (tmp_path / "experiment3" / "skill_graph.graphml").exists()
    e3_files = {p.relative_to(tmp_path / "experiment3").as_posix()
                for p in (tmp_path / "experiment3").rglob("*") if p.is_file()}
    assert {"hallway.rules", "circle.rules", "skill_graph.graphml", "skill_graph.json",
            "figures/sos_learning.png", "figures/replay.png", "logs/replay.mcap"} <= e3_files
    replay = e3["reported_test"]["replay"]  # the options that commanded each step, in runs
    assert sum(steps for _, steps in replay["runs"]) == replay["steps"]
    # a candidate's crisp action and a new SRU's are both candidate centres, so the replay's
    # runs (experiment3.replay_options) name both NEW_OPTION
    from itertools import groupby

    from planner.sos import NEW_OPTION
    named = [NEW_OPTION if n == "candidate" else n for n in replay["sequence"]]
    assert [name for name, _ in replay["runs"]] == [n for n, _ in groupby(named)]
    log = summarise(tmp_path / "experiment3" / "logs" / "replay.mcap")
    assert log.channel_counts["/responses"] == replay["steps"]  # the same episode, logged
    for name in ("figures/sos_learning.png", "figures/replay.png", "logs/replay.mcap",
                 "skill_graph.json"):  # report.md's list of experiment 3's files
        assert f"`{name}`" in report, name
    # its start, one event per run of an option (its switches) and its end
    assert log.channel_counts["/events"] == len(replay["runs"]) + 2


def test_an_experiment_alone_and_unknown_names(tmp_path):
    summary = reproduce(tmp_path, seed=3, workers=0, progress=False, config=TINY,
                        experiments=["experiment3"])
    assert "experiment1" not in summary and "experiment3" in summary
    assert summary["experiment3"]["skills_source"] == "examples"  # the shipped examples
    assert "## Experiment 1" not in (tmp_path / "report.md").read_text()
    # on learned skills, their learning is started ahead and the result says so
    learned = reproduce(tmp_path / "learned", seed=3, workers=0, progress=False,
                        config={"experiment3": TINY3}, experiments=["experiment3"])
    assert learned["experiment3"]["skills_source"] == "learned"
    with pytest.raises(ValueError, match="experiment9"):
        reproduce(tmp_path, progress=False, experiments=["experiment9"])
    with pytest.raises(ValueError, match="experiment9"):
        reproduce(tmp_path, progress=False, config={"experiment9": TINY1})


@pytest.mark.slow
def test_same_figures_serial_two_workers_and_dask(tmp_path):
    serial = reproduce(tmp_path / "a", seed=5, workers=0, progress=False, config=TINY)
    pool = reproduce(tmp_path / "b", seed=5, workers=2, progress=False, config=TINY)
    assert _figures(serial) == _figures(pool)
    pytest.importorskip("distributed")
    dask = reproduce(tmp_path / "c", seed=5, workers=2, scheduler="local", progress=False,
                     config=TINY)
    assert _figures(serial) == _figures(dask)


def test_final_skill_passes_from_the_most_angles_then_sweeps_least(monkeypatch):
    import robot.experiments.experiment1 as exp1
    from planner import RefineResult
    from robot.experiments.experiment1 import final_skill as _final_skill

    # the tuned skills: the angles each passes greedily from, and its sweep there
    passes = {"a": {30.0, 60.0}, "b": {30.0, 60.0, -30.0, -60.0}, "c": {30.0, 60.0, -30.0},
              "d": {30.0, 60.0, -30.0, -60.0}}
    sweep = {"a": 0.1, "b": 0.5, "c": 0.1, "d": 0.3}
    seen = []

    def run_episode(skill, env, seed=None, options=None, logger=None, max_steps=None):
        angle = options["start_angle_deg"]
        seen.append((skill, angle, max_steps))
        ok = angle in passes[skill]
        return type("E", (), {"success": ok, "sweep": sweep[skill] if ok else 0.0,
                              "zigzag": 2 * sweep[skill] if ok else 0.0})

    monkeypatch.setattr(exp1, "run_episode", run_episode)

    def stats(*names, fail=()):
        return type("S", (), {"results": tuple(
            RefineResult(None if n in fail else n, n not in fail, 2, (5, 9),
                         ("failure", "failure" if n in fail else "success"), 0)
            for n in names)})

    config = Exp1Config(angles=(30.0, 60.0), other_angles=(-30.0, -60.0), max_steps=77)
    choice = _final_skill({30.0: stats("a", "b", "x", fail="x"), 60.0: stats("c", "d")},
                          None, config, seed=0)
    # b and d pass from all four angles; d sweeps less
    assert choice.skill == "d" and choice.start_angle_deg == 60.0 and choice.test == 1
    assert choice.greedy_pass and choice.greedy_sweep_m == pytest.approx(0.3)
    assert choice.greedy_zigzag == pytest.approx(0.6)
    assert choice.tests_checked == 4 and choice.trials_used == 2
    assert choice.greedy_outcomes == {"30": "success", "60": "success", "-30": "success",
                                         "-60": "success"}
    assert {(s, a) for s, a, _ in seen} == {(n, a) for n in "abcd" for a in (30, 60, -30, -60)}
    assert {m for *_, m in seen} == {77}
    # none passes from all: the most angles, then the least sweep, then the first
    passes["b"] = passes["d"] = {30.0, 60.0, -30.0}
    sweep["d"] = 0.1
    choice = _final_skill({30.0: stats("a", "b"), 60.0: stats("c", "d")}, None, config, seed=0)
    assert choice.skill == "c" and not choice.greedy_pass
    assert choice.greedy_outcomes["-60"] == "failure"
    assert _final_skill({30.0: stats("x", fail="x")}, None, config, seed=0) is None


def test_the_report_reads_the_zigzag_claim_off_the_levels():
    from robot.experiments.experiment1 import LevelTrial
    from robot.experiments.report import _zigzag_difference
    from robot.experiments.stages import EpisodeFigures

    def row(n, ok, zz, sweep, away):
        return LevelTrial(n, n, 30.0, EpisodeFigures(ok, zz, sweep, 0.1), away, "", 0.0)

    wider = {"levels": [row(64, True, 0.34, 0.14, 0.3), row(8, True, 0.17, 0.38, 0.08),
                        row(4, False, 0.0, 0.23, 0.04)]}
    (text,) = _zigzag_difference(wider["levels"])
    assert text.startswith("- Fewer SRUs do not pass straighter here")
    assert "64 SRUs turn away at 0.30 rad/s" in text and "passes, 8 SRUs" in text
    straighter = {"levels": [row(64, True, 0.34, 0.14, 0.3), row(8, True, 0.17, 0.08, 0.08)]}
    (text2,) = _zigzag_difference(straighter["levels"])
    assert text2.startswith("- Fewer SRUs pass straighter here")
    assert "8 SRUs turn away from the walls more weakly than 64" in text
    # less sweep but more reversals is not straighter; a stronger turn is said as it is
    wobble = {"levels": [row(64, True, 0.34, 0.14, 0.1), row(8, True, 0.51, 0.08, 0.2)]}
    (text,) = _zigzag_difference(wobble["levels"])
    assert text.startswith("- Fewer SRUs do not pass straighter here")
    assert "8 SRUs do not turn away more weakly than 64" in text
    # nothing to compare when the bottom level or every smaller one fails
    bottom_fails = [row(64, False, 0, 0.2, 0.3), row(8, True, 0, 0.1, 0)]
    assert _zigzag_difference(bottom_fails) == []
    smaller_fail = [row(64, True, 0.3, 0.1, 0.3), row(8, False, 0, 0.2, 0)]
    assert _zigzag_difference(smaller_fail) == []


@pytest.mark.slow
def test_the_quick_run_writes_what_the_readme_says(tmp_path):
    """README: each experiment folder holds rule files, the skill graph (GraphML and node-link
    JSON), figures and MCAP logs; experiments 1 and 2 their demonstrations; report.md has a
    verdict on every row with a paper column."""
    reproduce(tmp_path, quick=True, seed=0, progress=False)
    for name in EXPERIMENTS:
        folder = tmp_path / name
        for pattern in ("*.rules", "skill_graph.graphml", "skill_graph.json", "figures/*.png",
                        "logs/*.mcap"):
            assert list(folder.glob(pattern)), (name, pattern)
    for name in ("experiment1", "experiment2"):
        assert list((tmp_path / name).glob("*demos.csv")), name
    assert {p.name for p in (tmp_path / "experiment3").glob("obstacle_pass.*")} == {
        "obstacle_pass.composite", "obstacle_pass.composite.json"}
    assert {p.suffix for p in (tmp_path / "experiment1").glob("final_8.*")} == {
        ".rules", ".json", ".fll", ".fcl", ".tex"}
    report = (tmp_path / "report.md").read_text()
    for line in report.splitlines():
        if line.startswith("| ") and "| paper |" in line:
            assert "| verdict |" in line, line  # a table with a paper column has verdicts
