"""Experiment 3 end to end on a tiny configuration: the result's shape and the files."""

from __future__ import annotations

import importlib.util
import json
import pickle
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from planner import InlineExecutor
from planner.sos import SOSParams
from robot.experiments import experiment3
from robot.experiments.experiment1 import Exp1Config
from robot.experiments.experiment3 import (
    STATE_GRID,
    Exp3Config,
    example_skills,
    learn_skills,
    obstacle_env,
    stage_seeds,
)
from robot.experiments.paper import PAPER
from robot.experiments.stages import HALLWAY_WORLD, hallway_env
from rulebase import SRU, Gaussian, Skill, SkillGraph, load_skill
from rulebase.sets import Variable

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"

#: the skills learned here, in their 3 m hallway (:meth:`Exp3Config.learned`)
TINY = Exp3Config.learned(
    hallway_demo_seconds=60.0,
    hallway_learner={"epochs": 5, "private_epochs": 2},
    circle_demo_seconds=40.0,
    n_tests=2,
    max_trials=12,
    max_steps=400,
    sos_params=SOSParams(applicable_firing=0.2, n_accept=3, n_accept_new=4),
)


def run_experiment3(config, out, **kwargs):
    result = experiment3.run(config, **kwargs)
    experiment3.write(result, out)
    return result


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("exp3")
    ticks = []
    result = run_experiment3(TINY, out, seed=3, progress=lambda stage, n: ticks.append(stage))
    return result, out, ticks


def _public(result):
    return result.summary()


def test_start_submits_the_learned_skills_and_run_takes_them(tiny):
    """``start`` submits the learning of the skills (``skills_from="learned"``); ``run`` with
    what it returned gives the result of a plain ``run``.  On the paper's inputs there is
    nothing to start, and a ``started`` is refused."""
    result, _, _ = tiny
    started = experiment3.start(TINY, seed=3, executor=InlineExecutor())
    again = experiment3.run(TINY, seed=3, started=started)
    assert again.summary() == result.summary()
    paper = replace(TINY, skills_from="paper")
    assert experiment3.start(paper, seed=3) is None
    with pytest.raises(ValueError, match="started: expected None"):
        experiment3.run(paper, seed=3, started=started)


def test_result_is_json_ready_with_the_papers_figures(tiny):
    result, _, ticks = tiny
    d = _public(result)
    json.dumps(d)  # JSON-ready
    assert set(d) >= {"skills", "tests", "summary", "paper", "params", "reported_test"}
    assert d["skills_source"] == "learned"
    assert set(d["skills"]) == {"hallway", "circle"}
    assert d["skills"]["hallway"]["stimuli"] == ["right_wall", "left_wall", "centre", "heading"]
    assert d["skills"]["circle"]["stimuli"] == ["obstacle_distance", "obstacle_heading"]
    s = d["summary"]
    assert s["tests"] == 2 and s["max_trials"] == 12 and s["candidates"] == 16
    assert len(d["tests"]) == 2 and len(s["trials_used"]) == 2
    assert 0.0 <= s["achievement_rate"] <= 1.0
    succeeded = [t for t in s["trials_used"] if t is not None]
    assert s["achievement_rate"] == len(succeeded) / 2
    if succeeded:
        assert s["trials_mean"] == pytest.approx(np.mean(succeeded))
    else:
        assert s["trials_mean"] is None and s["trials_var"] is None
    for row in d["tests"]:
        assert 1 <= row["trials"] <= 12
        assert row["singular"] == bool(row["singular_states"])
        assert len(row["singular_trials"]) == len(row["singular_states"])
        assert len(row["new_sru_trials"]) == row["new_srus"]
        assert set(row["trials_using"]) == {"hallway", "circle", "new"}
    assert d["paper"]["robot_trials_mean"] == PAPER.experiment3.robot_trials_mean == 35.0
    assert ticks.count("tests") == 2 and ticks[0] == "skills"


def test_files_read_back(tiny):
    result, out, _ = tiny
    rep = result.reported_result
    assert load_skill(out / "hallway.rules") == result.hallway
    assert load_skill(out / "circle.rules") == result.circle
    g = SkillGraph.read_graphml(out / "skill_graph.graphml")
    assert g == rep.graph and g.skills()[:2] == ("hallway", "circle")
    assert SkillGraph.from_node_link(out / "skill_graph.json") == g
    np.testing.assert_array_equal(rep.values_from_graph(g), rep.q)  # Q on the edges
    png = out / result.summary()["reported_test"]["files"]["graph_figure"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert any(u.startswith(("hallway/", "circle/")) for u, _, _ in g.transitions())
    d = result.summary()["reported_test"]
    if rep.new_skill is not None:
        assert d["files"]["new_srus"] == "new_srus.rules"
        new = load_skill(out / "new_srus.rules")
        assert new == rep.new_skill and new.n_srus == len(d["new_srus"])
        assert new.stimulus_names == ("right_wall", "left_wall", "centre", "heading",
                                      "obstacle_distance", "obstacle_heading")
    else:
        assert d["files"]["new_srus"] is None and not (out / "new_srus.rules").exists()
    assert d["replay"]["outcome"] in ("success", "failure", "timeout")


def test_results_do_not_depend_on_the_executor_and_given_skills(tiny, tmp_path):
    result, _, _ = tiny
    again = run_experiment3(replace(TINY, n_tests=1), tmp_path, seed=3,
                            executor=InlineExecutor(), skills=(result.hallway, result.circle))
    assert again.skills_source == "given"
    # test 0 depends on (seed, 0) only
    assert again.summary()["tests"][0] == result.summary()["tests"][0]
    pickle.loads(pickle.dumps(result.reported_result))  # a test's result crosses process pools


def test_learned_skills_are_seeded():
    small = replace(TINY, circle_demo_seconds=20.0)
    a = learn_skills(small, stage_seeds(1)[0])
    b = learn_skills(small, stage_seeds(1)[0])
    assert a == b


def test_bad_config_and_arguments(tmp_path):
    with pytest.raises(ValueError, match="n_tests"):
        Exp3Config(n_tests=0)
    with pytest.raises(ValueError, match="skills_from"):
        Exp3Config(skills_from="experiment1")
    with pytest.raises(ValueError, match="circle_demo_seconds"):
        Exp3Config(circle_demo_seconds=-1.0)
    with pytest.raises(ValueError, match="seed"):
        run_experiment3(TINY, tmp_path, seed=-1)
    x = Variable("x", 0.0, 1.0)
    turn, speed = Variable("turn_rate", -1.5, 1.5), Variable("speed", 0.0, 0.7)
    alien = Skill("alien", (x,), (turn, speed),
                  (SRU((Gaussian(0.5, 0.1),), (Gaussian(0.0, 0.1), Gaussian(0.3, 0.1))),))
    with pytest.raises(ValueError, match=r"skill 'alien' stimuli.*\['x'\] are missing"):
        run_experiment3(TINY, tmp_path, skills=(alien, replace(alien, name="alien2")))
    with pytest.raises(TypeError, match=r"rulebase\.Skill"):
        run_experiment3(TINY, tmp_path, skills=("a", "b"))


def test_the_hallway_skill_is_demonstrated_in_the_obstacle_tasks_hallway(monkeypatch):
    used = []
    real = experiment3.demonstrate

    def spy(task, **kwargs):
        used.append((task, kwargs))
        return real(task, **kwargs)

    monkeypatch.setattr(experiment3, "demonstrate", spy)
    c = replace(TINY, circle_demo_seconds=20.0)
    learn_skills(c, stage_seeds(0)[0])
    (hall, kw), (circle, _) = used
    assert (hall, circle) == ("hallway", "circle")
    assert kw["demonstrator"] == c.hallway_demonstrator
    assert kw["env_kwargs"] == {**HALLWAY_WORLD, **c.hallway_world}
    demo_env, task_env = hallway_env(**c.hallway_world), obstacle_env(**c.obstacle_env)
    try:  # the same corridor (width, length, the turn at the end), without the obstacle
        assert demo_env.unwrapped.world.hallway == task_env.unwrapped.world.hallway
        assert demo_env.unwrapped.world.hallway.width == 3.0
        assert not demo_env.unwrapped.world.hallway.straight
    finally:
        demo_env.close()
        task_env.close()


def test_default_readings_fit_the_obstacle_task():
    c = Exp3Config()
    # the paper's inputs, in experiment 1's hallway with the obstacle at its right wall
    assert c.skills_from == "paper"
    assert c.obstacle_env.as_dict() == {"width": 2.0, "obstacle_y": -0.55,
                                        "heading_axis": "segment"}
    learned = Exp3Config.learned()
    assert learned.skills_from == "learned" and learned.obstacle_env.as_dict() == {"width": 3.0}
    assert -90.0 in c.circle_angles
    assert c.hallway_demonstrator == Exp1Config().demonstrator
    # quick learns the hallway skill in full
    assert Exp3Config.quick().hallway_learner.as_dict() == {}
    p = c.sos_params
    assert p.state_grid == tuple((e[0], e[1], *(e[2:] or (None, None))) for e in STATE_GRID)
    assert p.applicable_firing is None and p.epsilon == 0.01 and not p.give_up
    # the readings that make the saved skill's greedy runs do what the passing trials did
    assert p.q_init == 0.0 and p.greedy_ties and p.keep_option and p.min_segment_steps == 5
    assert p.charge_steps == 20 and p.restart_at_singular and p.record_on_escape
    assert c.passes_to_stop == 1 and c.composite_values == "checked" and p.confirm_runs == 3
    assert p.confirm_values == "pass"  # the check runs the policy that passed (section 16)
    # the readings of S5-S12 of synthesis.md sections 13-15
    assert p.n_accept == 5 and p.direct_fail and p.inner_random_ties
    assert p.record_safe_steps == 60 and p.restart_new_singular and p.bind_new_srus
    assert p.inner_chain
    env = obstacle_env(**c.obstacle_env)
    try:
        from planner.sos import check_skills

        states = check_skills(example_skills(), env, params=p)
    finally:
        env.close()
    assert len(states) == 8 * 8 * 3 * 3 * 4 and states[0] == "grid/0,0,0,0,0"


@pytest.mark.slow
def test_quick_config_runs(tmp_path):
    result = run_experiment3(Exp3Config.quick(), tmp_path, seed=0)
    assert result.summary()["summary"]["tests"] == 3
    json.dumps(_public(result))


def test_each_passing_tests_composite_is_run_from_its_text(tiny):
    result, _, _ = tiny
    d = result.summary()["composite_runs"]
    passed = [i for i, r in enumerate(result.tests) if r.success]
    assert [run["test"] for run in d["runs"]] == passed and d["of"] == len(passed)
    assert d["passes"] == sum(run["outcome"] == "success" for run in d["runs"])
    for run in d["runs"]:
        assert run["outcome"] in ("success", "failure", "timeout")
        assert run["switches"] < run["decisions"] <= run["steps"]
        names = {p.split(" x ")[0] for p in run["sequence"].split(" -> ")}
        assert names <= {"hallway", "circle", "new_srus"}


def test_the_reported_tests_synthesized_skill_is_saved_and_loads_back(tiny):
    """experiment3/obstacle_pass.composite(.json): the reported test's CompositeSkill, whole."""
    from planner.composite import CompositeSkill, load_composite

    result, out, _ = tiny
    expected = CompositeSkill.from_result(result.reported_result, "obstacle_pass")
    for name in ("obstacle_pass.composite", "obstacle_pass.composite.json"):
        assert load_composite(out / name) == expected


def test_the_papers_inputs_are_the_shipped_examples_when_it_runs_alone(tmp_path):
    """Without experiments 1 and 2, ``skills_from="paper"`` runs on the shipped examples:
    experiment 1's refined 8-SRU hallway skill and experiment 2's refined 8-SRU circle skill,
    named as the SOS options."""
    from robot.experiments.experiment3 import EXAMPLE_SKILLS
    from rulebase.io import example_path

    hallway, circle = example_skills()
    assert (hallway.name, circle.name) == ("hallway", "circle")
    assert hallway.n_srus == 8 and circle.n_srus == 8
    assert hallway.srus == load_skill(example_path(EXAMPLE_SKILLS["hallway"])).srus
    c = replace(TINY, skills_from="paper", obstacle_env=Exp3Config().obstacle_env, n_tests=1,
                max_trials=3)
    result = run_experiment3(c, tmp_path, seed=1)
    d = result.summary()
    assert d["skills_source"] == "examples"
    assert {k: v["srus"] for k, v in d["skills"].items()} == {"hallway": 8, "circle": 8}
    assert (result.hallway, result.circle) == (hallway, circle)
    assert load_skill(tmp_path / "hallway.rules") == hallway
    # alone, neither example skill passes the default world: the hallway skill hits the
    # obstacle, so the task needs the two sequenced
    alone = d["skills_alone"]
    assert list(alone) == ["hallway", "circle"]
    assert alone["hallway"]["outcome"] == "failure", alone
    assert alone["hallway"]["reason"] == "collision" and 9.0 < alone["hallway"]["x"] < 10.5
    assert alone["circle"]["outcome"] == "failure", alone


def test_the_report_says_when_a_skill_passes_alone():
    from robot.experiments.report import alone_line

    run = {"outcome": "failure", "reason": "collision", "steps": 181, "x": 9.523, "y": 0.1}
    both_fail = alone_line({"skills_alone": {"hallway": run, "circle": run}})
    assert both_fail.startswith("Each skill alone") and "Neither passes alone" in both_fail
    assert "x = 9.52 m" in both_fail
    passes = dict(run, outcome="success", reason="passed the turn")
    one = alone_line({"skills_alone": {"hallway": passes, "circle": run}})
    assert "The hallway skill passes alone here: the task needs no sequencing" in one
    assert alone_line({}) is None


def test_the_papers_hallway_skill_runs_into_the_obstacle_and_the_circle_skill_fits_beside_it():
    """The default world (docs/readings/experiment3.md, "The paper's inputs"): alone, the
    example hallway skill hits the obstacle; switched to the circle skill 1 m before the
    obstacle's edge and back past it, the two pass; in the 3 m hallway with the obstacle
    centred the circle skill's orbit does not fit (the same switch collides)."""
    from robot.simulate import run_episode

    spec = importlib.util.spec_from_file_location("exp3_worlds", BENCH / "exp3_worlds.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    hallway, circle = example_skills()
    outcomes = {}
    for name, world in (("default", Exp3Config().obstacle_env),
                        ("3 m", Exp3Config.learned().obstacle_env)):
        env = obstacle_env(**world)
        try:
            alone = run_episode(hallway, env, seed=0, options={"start_angle_deg": 0.0},
                                max_steps=1500)
            switched = run_episode(bench.HandSwitch(hallway, circle, env, 1.0, 11.0), env,
                                   seed=0, options={"start_angle_deg": 0.0}, max_steps=1500)
        finally:
            env.close()
        outcomes[name] = (alone.reason, float(alone.trajectory.x[-1]), switched.success)
    reason, x, passed = outcomes["default"]
    assert reason == "collision" and 9.0 < x < 10.5 and passed, outcomes
    assert not outcomes["3 m"][2], outcomes


@pytest.mark.slow
def test_the_shipped_examples_are_what_their_command_makes():
    """The example skills of experiment 3's inputs are what ``python -m
    robot.experiments.examples --seed 0 --quick`` makes from experiments 1 and 2 as they are
    now: a change to those experiments that changes their skills shows here, so the examples
    cannot silently fall behind the code.  The comments, variables and SRUs must be the same
    and the parameters equal within 1e-3, not to the last digit: the learning carries a
    difference in the last bit of a floating-point kernel on to later digits, and which bit
    that is depends on the processor and the numpy build."""
    from robot.experiments.examples import example_texts, paper_inputs
    from robot.experiments.experiment3 import EXAMPLE_SKILLS
    from rulebase.io import example_path
    from rulebase.text import parse_skill

    hallway, circle = paper_inputs(0, quick=True)
    texts = example_texts(hallway, circle, seed=0, quick=True)
    for key in ("hallway", "circle"):
        stem = EXAMPLE_SKILLS[key]
        shipped, made = example_path(stem).read_text(), texts[stem]
        comments = [[ln for ln in t.splitlines() if ln.startswith("#")] for t in (shipped, made)]
        assert comments[0] == comments[1], stem
        a, b = parse_skill(shipped), parse_skill(made)
        assert a.with_arrays(b.arrays()) == b, stem
        for x, y in zip(a.arrays(), b.arrays(), strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-3, atol=1e-3, err_msg=stem)


def test_paper_inputs_refined_as_named():
    """``paper_inputs`` refines experiment 1 with its own set or ``RefineParams()``, and
    names anything else with the choices; the files made with ``RefineParams()`` say so in
    the command of their header."""
    from robot.experiments.examples import REFINE_CHOICES, example_texts, paper_inputs

    with pytest.raises(ValueError, match=r"refine: expected one of \('own', 'default'\)"):
        paper_inputs(0, quick=True, refine="paper")
    assert REFINE_CHOICES == ("own", "default")
    hallway, circle = example_skills()
    own = example_texts(hallway, circle, seed=1, quick=True)
    default = example_texts(hallway, circle, seed=1, quick=True, refine="default")
    for stem, text in default.items():
        assert "--seed 1 --quick --refine-params default --out" in text, stem
        assert "--refine-params" not in own[stem], stem
        assert text.split("\n\n", 1)[1] == own[stem].split("\n\n", 1)[1], stem


@pytest.mark.parametrize(("confirm_runs", "confirm_values"), [(3, "final"), (3, "pass"),
                                                            (0, "final")])
def test_composite_values_checked_keeps_the_values_the_check_confirmed(
        tmp_path, confirm_runs, confirm_values):
    """``composite_values="checked"``: the values the greedy check confirmed (the final
    values, or with ``confirm_values="pass"`` those the passing trial started with) when it
    confirmed the pass that stopped the test, else those the last passing trial started
    with."""
    from planner.composite import CompositeSkill, load_composite

    c = Exp3Config(n_tests=1, max_trials=30, composite_values="checked",
                   sos_params=replace(experiment3.default_sos_params(),
                                      confirm_runs=confirm_runs,
                                      confirm_values=confirm_values))
    result = run_experiment3(c, tmp_path, seed=0, skills=example_skills())
    r = result.reported_result
    assert r.success and bool(r.confirmations) == (confirm_runs > 0)
    want = confirm_values if confirm_runs else "pass"
    saved = load_composite(tmp_path / "obstacle_pass.composite")
    assert saved == CompositeSkill.from_result(r, "obstacle_pass", want)
    if want == "pass":  # the two differ: the test is not vacuous
        assert saved != CompositeSkill.from_result(r, "obstacle_pass", "final")
