"""Experiment 2 end to end on a tiny configuration: the result's shape, its files, and that
its figures are consistent with each other."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import pytest

from planner import InlineExecutor
from planner.verify import candidate_table
from robot.experiments import experiment2
from robot.experiments.experiment2 import TASKS, Exp2Config, stage_seeds
from robot.experiments.paper import PAPER
from rulebase import SkillGraph, load_skill

TINY = Exp2Config(demo_seconds=40.0, n_tests=1, max_trials=2, learner={"epochs": 5},
                  verify_thresholds=(0.3, 0.2))


PAPER_THRESHOLDS = PAPER.experiment2.thresholds


def run_experiment2(config, out, **kwargs):
    result = experiment2.run(config, **kwargs)
    experiment2.write(result, out)
    return result


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("exp2")
    return out, run_experiment2(TINY, out, seed=1)


def _json_part(result):
    return result.summary()


def test_result_is_json_ready_with_the_documented_parts(tiny):
    _, result = tiny
    r = part = _json_part(result)
    assert json.loads(json.dumps(part)) == part
    assert part["budget"] == {"demo_seconds": 40.0, "n_tests": 1, "max_trials": 2,
                              "required_rate": 1.0, "level_rate": 1.0, "rematch": False,
                              "levels": {"ellipse": 16, "circle": 8}}
    assert set(part) == {"tasks", "budget", "demonstrations", "learning", "resolution", "levels",
                         "refinement", "similarity", "common", "after_sharing", "laps",
                         "smaller_scale"}
    assert r["tasks"] == list(TASKS) == ["ellipse", "circle"]
    for task in TASKS:
        assert r["demonstrations"][task]["samples"] == 400
        assert r["learning"][task]["initial_srus"] > 16
        res = r["resolution"][task]
        assert res["levels"][0] == res["leaves"] == 32 and res["levels"][-1] == 1
        assert [row["srus"] for row in r["levels"][task]] == res["levels"]
        assert {"first_trial_success", "outcome", "steps"} <= set(r["levels"][task][0])


def test_every_controller_runs_a_lap_on_both_obstacles(tiny):
    r = tiny[1].summary()
    for task in TASKS:
        laps = r["laps"][task]
        assert set(laps) == {f"{who}_{where}" for who in ("demonstrator", "refined", "shared")
                             for where in ("task", "smaller")}
        assert laps["demonstrator_task"]["success"]
        for lap in laps.values():
            assert lap["success"] == (lap["laps"] >= 1.0)
            assert lap["steps"] > 0


def test_the_level_rule_is_followed(tiny):
    r = tiny[1].summary()
    for task in TASKS:
        ref = r["refinement"][task]
        tried = ref["tried"]
        assert ref["wanted_srus"] == TINY.levels[task] == tried[0]["srus"]
        sizes = [t["srus"] for t in tried]
        assert sizes == sorted(sizes) and all(s in r["resolution"][task]["levels"] for s in sizes)
        passing = [t for t in tried if t["achievement_rate"] >= TINY.level_rate]
        if passing:  # the first level that reaches the rate, and the walk stopped there
            assert ref["used_srus"] == passing[0]["srus"] == sizes[-1]
        else:
            best = max(tried, key=lambda t: (t["achievement_rate"], -t["srus"]))
            assert ref["used_srus"] == best["srus"]
        assert all(t["tests"] == 1 and t["max_trials"] == 2 for t in tried)


def test_similarity_table_and_common_srus_agree(tiny):
    _, result = tiny
    r = result.summary()
    a, b = result.tasks["ellipse"].refined, result.tasks["circle"].refined
    sim = r["similarity"]
    table = [(row["threshold"], row["candidates"]) for row in sim["table"]]
    assert table == candidate_table(a, b)
    assert table[0][0] <= sim["max"] < table[0][0] + 0.01
    counts = [c for _, c in table]
    assert counts == sorted(counts) and counts[-1] == min(a.n_srus, b.n_srus)
    assert [row["threshold"] for row in sim["paper_thresholds"]] == sorted(PAPER_THRESHOLDS,
                                                                           reverse=True)
    assert all(row["paper"] == PAPER_THRESHOLDS[row["threshold"]]
               for row in sim["paper_thresholds"])
    c, after = r["common"], r["after_sharing"]
    assert c["pool_before"] == a.n_srus + b.n_srus == after["pool_before"]
    assert after["pool_after"] == after["pool_before"] - len(c["accepted"])
    assert after["common_srus"] == len(c["accepted"])
    decided = len(c["accepted"]) + len(c["rejected"])
    assert decided == dict(table)[0.2]  # the verified walk went down to 0.2
    assert [row["threshold"] for row in c["thresholds"]] == [0.3, 0.2]
    assert [row["candidates"] for row in c["thresholds"]] == [dict(table)[0.3], dict(table)[0.2]]
    for v in c["accepted"]:
        assert v["rate_a"] >= 1.0 and v["rate_b"] >= 1.0
    for v in c["rejected"]:
        assert v["rate_a"] < 1.0 or v["rate_b"] < 1.0
    if c["accepted"]:
        assert after["achievement_rate"] == {"ellipse": 1.0, "circle": 1.0}
    shared = result.shared
    assert (shared["ellipse"].n_srus, shared["circle"].n_srus) == (a.n_srus, b.n_srus)
    graph = result.graph
    assert len(graph.shared_srus("ellipse", "circle")) == len(c["accepted"])
    assert graph.pool_size() == after["pool_after"]


def test_the_files_are_written_and_read_back(tiny):
    out, result = tiny
    r = result.summary()
    names = {p.name for p in out.iterdir()}
    for task in TASKS:
        n = r["refinement"][task]["used_srus"]
        assert {f"{task}_demos.csv", f"{task}_initial.rules", f"{task}_{n:03d}.rules",
                f"{task}_{n:03d}_refined.rules", f"{task}_shared.rules"} <= names
        assert load_skill(out / f"{task}_shared.rules") == result.shared[task]
        assert load_skill(out / f"{task}_{n:03d}_refined.rules") == result.tasks[task].refined
    assert {"skill_graph.graphml", "skill_graph.json", "figures", "logs"} <= names
    figures = {p.name for p in (out / "figures").iterdir()}
    assert {"common_srus_vs_threshold.png", "fig16_17_ellipse_task.png",
            "fig16_17_circle_smaller.png"} <= figures
    assert {p.name for p in (out / "logs").iterdir()} == {"ellipse_shared.mcap",
                                                           "circle_shared.mcap"}
    assert SkillGraph.read_graphml(out / "skill_graph.graphml") == result.graph


def test_same_seed_same_figures(tiny, tmp_path):
    _, r = tiny
    again = run_experiment2(replace(TINY, plots=False), tmp_path, seed=1,
                            executor=InlineExecutor())
    assert _json_part(again) == _json_part(r)
    assert not (tmp_path / "figures").exists()


def test_stage_seeds_are_distinct():
    s = stage_seeds(0)
    flat = [v for part in s.values() for v in part.values()]
    assert len(set(flat)) == len(flat)
    assert stage_seeds(0) == s and stage_seeds(1) != s


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"levels": {"circle": 8}}, "a level for each"),
        ({"levels": {"circle": 8, "ellipse": 0}}, "integer >= 1"),
        ({"n_tests": 0}, "n_tests"),
        ({"max_trials": 2.5}, "max_trials"),
        ({"required_rate": 1.5}, "required_rate"),
        ({"level_rate": -0.1}, "level_rate"),
        ({"demo_seconds": 0}, "demo_seconds"),
        ({"verify_thresholds": (0.3, 1.2)}, "verify_thresholds"),
        ({"verify_thresholds": ()}, "verify_thresholds"),
        ({"plots": "no"}, "plots"),
        ({"rematch": 1}, "rematch"),
    ],
)
def test_bad_configs_are_clear_errors(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Exp2Config(**kwargs)


def test_bad_arguments_are_clear_errors(tmp_path):
    with pytest.raises(TypeError, match="Exp2Config"):
        run_experiment2({"n_tests": 1}, tmp_path)
    with pytest.raises(ValueError, match="seed"):
        run_experiment2(TINY, tmp_path, seed=-1)
    bad_level = Exp2Config(demo_seconds=20.0, n_tests=1, max_trials=1, learner={"epochs": 2},
                           levels={"ellipse": 12, "circle": 8})
    with pytest.raises(ValueError, match="level of its resolution tree"):
        run_experiment2(bad_level, tmp_path)


@pytest.mark.slow
def test_quick_config_runs_and_shares_srus(tmp_path):
    r = run_experiment2(Exp2Config.quick(), tmp_path, seed=0).summary()
    after = r["after_sharing"]
    assert r["refinement"]["ellipse"]["wanted_srus"] == 16
    assert r["refinement"]["circle"]["wanted_srus"] == 8
    assert after["pool_after"] <= after["pool_before"]
    for v in r["common"]["accepted"]:
        assert not math.isnan(v["similarity"])


@pytest.mark.slow
def test_two_worker_processes_give_the_same_figures(tiny, tmp_path):
    from planner import make_executor

    _, r = tiny
    with make_executor(2) as ex:
        pool = run_experiment2(replace(TINY, plots=False), tmp_path, seed=1, executor=ex)
    assert _json_part(pool) == _json_part(r)
