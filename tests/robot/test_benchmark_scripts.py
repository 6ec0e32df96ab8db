"""The benchmark scripts that the notes quote still run (tiny settings)."""

import importlib.util
import re
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_refinement_hallway_prints_every_levels_first_trial(capsys):
    bench = _load("refinement_hallway")
    assert bench.main(["--first-trials", "--tests", "0", "--angles", "30", "--config",
                       '{"demo_seconds": 40, "learner": {"epochs": 5}}']) == 0
    out = capsys.readouterr().out
    rows = re.findall(r"^\s*(\S+)\s+30\.0 deg: (pass|fail)  zig-zag (\d\.\d\d)  sweep (\d\.\d\d)"
                      r"  command variation (\d+\.\d\d)  turn away (-?\d\.\d\d)$", out, re.M)
    levels = [int(n) for n in re.search(r"levels \[([\d, ]+)\]", out).group(1).split(", ")]
    assert [r[0] for r in rows] == ["demo"] + [str(n) for n in levels]
    assert rows[0][1] == "pass"  # the demonstrator passes its own hallway
    assert "0 tests x 100 trials" in out and "SRUs  30.0 deg: rate" not in out


def test_refinement_hallway_rejects_a_count_of_tests_below_one(capsys):
    bench = _load("refinement_hallway")
    for argv in (["--tests", "-1", "--first-trials"], ["--tests", "0"]):
        with pytest.raises(SystemExit):
            bench.main(argv)
        err = capsys.readouterr().err
        assert "--tests: expected an integer >= 1 (0 with --first-trials)" in err


def test_refinement_hallway_first_trials_are_the_experiments_stage_4(capsys, tmp_path):
    from robot.experiments.experiment1 import Exp1Config, run

    tiny = '{"demo_seconds": 40, "learner": {"epochs": 5}}'
    bench = _load("refinement_hallway")
    bench.main(["--first-trials", "--tests", "0", "--angles", "30", "--config", tiny])
    out = capsys.readouterr().out
    printed = {m[0]: m[1:] for m in re.findall(
        r"^\s*(\d+)\s+30\.0 deg: (pass|fail)  zig-zag (\S+)  sweep (\S+)  command variation "
        r"(\S+)  turn away (\S+)$", out, re.M)}
    config = Exp1Config(demo_seconds=40.0, learner={"epochs": 5}, n_tests=1, max_trials=1,
                        other_tests=1, refine_levels=(), other_angles=())
    e = run(config, seed=0).summary()
    rows = {str(r["srus"]): r for r in e["levels"] if r["start_angle_deg"] == 30.0}
    assert set(printed) == set(rows)
    for n, r in rows.items():
        assert printed[n] == ("pass" if r["first_trial_success"] else "fail",
                              f"{r['zigzag']:.2f}", f"{r['sweep_m']:.2f}",
                              f"{r['command_variation']:.2f}", f"{r['turn_away_rad_s']:.2f}")


def test_refinement_orbits_runs_the_experiments_tests_of_a_level(capsys):
    bench = _load("refinement_orbits")
    assert bench.main(["--tasks", "circle", "--tests", "2", "--trials", "2",
                       "--params", "exp2", '{"exploration": 0.2}']) == 0
    out = capsys.readouterr().out
    assert re.search(r"^circle: \d+ SRUs learned, levels \[[\d, ]*\b8\b", out, re.M)
    rows = re.findall(r"^circle\s+8 SRUs (.+?): rate (\d\.\d{3})  mean (\S+)  var (\S+)  "
                      r"\(\d+\.\d s\)  used \[(.*)\]$", out, re.M)
    assert [r[0] for r in rows] == ["exp2", '{"exploration": 0.2}']
    for r in rows:
        used = [None if u.strip() == "None" else int(u) for u in r[4].split(",")]
        assert len(used) == 2 and all(u is None or 1 <= u <= 2 for u in used)
        assert float(r[1]) == sum(u is not None for u in used) / 2


def test_refinement_orbits_rejects_bad_arguments(capsys):
    bench = _load("refinement_orbits")
    for argv, message in ((["--tests", "0"], "--tests, --trials: expected integers >= 1"),
                          (["--params", "[1]"], "--params: expected a JSON object"),
                          (["--params", '{"critic_terms": 7}'], "critic_terms, critic_tiles")):
        with pytest.raises(SystemExit):
            bench.main(argv)
        assert message in capsys.readouterr().err


def test_exp3_worlds_measures_a_world_for_each_hallway_skill(capsys, tmp_path):
    """benchmarks/exp3_worlds.py on the default world with the shipped hallway skill given as
    a file: it hits the obstacle alone from every reset seed, and the figures printed are the
    ones written."""
    import json

    from rulebase.io import example_path

    bench = _load("exp3_worlds")
    out = tmp_path / "worlds.json"
    hallway = example_path("experiment3_hallway")
    assert bench.main(["--seeds", "2", "--after", "--hallway", f"ex={hallway}", "--json",
                       str(out), '{"width": 2.5, "obstacle_y": -0.4}']) == 0
    (m,) = json.loads(out.read_text())
    assert m["hallway_skill"] == "ex" and m["world"] == {"width": 2.5, "obstacle_y": -0.4}
    assert not m["hallway_alone_passes"] and m["hallway_alone"].startswith("collision")
    assert (m["hallway_alone_seeds"], m["hallway_alone_seeds_pass"]) == (2, 0)
    assert m["by_hand_of"] == 21 and 0 < m["by_hand_pass"] <= m["by_hand_past"] <= 21
    assert m["after_of"] == 12 and m["after_pass"] + m["after_fail_at_end"] <= 12
    printed = capsys.readouterr().out
    assert f"by hand {m['by_hand_pass']} of 21 pass, {m['by_hand_past']} 2 m past" in printed
    with pytest.raises(SystemExit):
        bench.main(["--hallway", "no-label", "{}"])
    assert "--hallway: expected LABEL=FILE, but got 'no-label'" in capsys.readouterr().err


def test_exp3_screen_reports_the_experiments_tests(tmp_path):
    """benchmarks/exp3_screen.py's figures are experiment 3's own, from one test."""
    import json

    from robot.experiments import experiment3
    from robot.experiments.experiment3 import Exp3Config, example_skills

    bench = _load("exp3_screen")
    out = tmp_path / "screen.json"
    world = dict(Exp3Config().obstacle_env)  # the default world and (below) the default's
    sos = {"record_safe_steps": 60}  # value: the experiment's own figures
    config = {"max_trials": 40}  # an Exp3Config field replaced
    assert bench.main(["--tests", "1", "--seed", "0", "--json", str(out), "--sos",
                       json.dumps(sos), "--config", json.dumps(config),
                       json.dumps(world)]) == 0
    f = json.loads(out.read_text())
    assert f["sos"] == sos and f["config"] == config
    result = experiment3.run(Exp3Config(n_tests=1, max_trials=40), seed=0,
                             skills=example_skills())
    r = result.tests[0]
    assert f["first_success"] == [r.first_success] and f["trials_run"] == [len(r.outcomes)]
    assert f["passes"] == int(r.success) and f["greedy_of"] == int(r.success)
    assert f["singular_tests"] == int(bool(r.singular_states))
    assert f["new_sru_tests"] == int(bool(r.new_states))
    assert f["new_sru_tests_by_30"] == int(bool(r.new_sru_trials) and
                                           min(r.new_sru_trials) <= 30)
    assert f["greedy_failed_tests"] == [i for i, g in result.composite_runs
                                        if g["outcome"] != "success"]


def test_exp3_candidates_runs_each_candidate_then_the_skill(capsys):
    """benchmarks/exp3_candidates.py: one run per S6 candidate, the skill after it."""
    from robot.experiments.experiment3 import example_skills

    bench = _load("exp3_candidates")
    world = {"width": 2.5, "obstacle_y": -0.4}
    runs = bench.candidate_runs(world, *example_skills(), (8.0, 0.0, 0.0), 5, "hallway",
                                max_steps=30)
    assert len(runs) == 16 and {o for o, _ in runs} <= {"success", "failure", "timeout"}
    assert all(x > 8.0 for _, x in runs)  # every candidate drives forward (speed > 0)
    assert bench.main(["--pose", "8,0,0", "--steps", "5", "--max-steps", "30",
                       '{"width": 2.5, "obstacle_y": -0.4}']) == 0
    line = capsys.readouterr().out.splitlines()[-1]
    assert line.strip().startswith("5 steps: 0:") and line.count(":") == 17
    with pytest.raises(SystemExit):
        bench.main(["--pose", "8,0", "{}"])
    assert "expected 3 numbers, but got '8,0'" in capsys.readouterr().err


def test_exp3_trace_is_the_experiments_test_trial_by_trial(capsys):
    """benchmarks/exp3_trace.py: test K of experiment 3, its trials as the experiment ran
    them, one line each."""
    from robot.experiments import experiment3
    from robot.experiments.experiment3 import Exp3Config, example_skills

    bench = _load("exp3_trace")
    world = dict(Exp3Config().obstacle_env)  # the experiment's
    lines, r = bench.trace(world, *example_skills(), seed=0, test=1)
    ran = experiment3.run(Exp3Config(n_tests=2), seed=0, skills=example_skills()).tests[1]
    assert r.outcomes == ran.outcomes and r.steps == ran.steps
    assert len(lines) == r.trials + 2
    for line, outcome, n in zip(lines, r.outcomes, r.steps, strict=False):
        assert line.split()[2:4] == [outcome, str(n)]
    assert lines[-2].startswith("singular:") and lines[-1].startswith("new SRUs:")
    with pytest.raises(SystemExit):
        bench.main(["--test", "-1", "{}"])
    assert "--test: expected a test index >= 0, but got -1" in capsys.readouterr().err


def test_full_run_inputs_are_8_sru_hallway_and_circle_skills():
    """benchmarks/data/full_runs: each seed's experiment-3 inputs load as the paper's sizes,
    an 8-SRU hallway skill and an 8-SRU circle skill."""
    from robot.experiments.experiment3 import skill_files

    runs = sorted((BENCH / "data" / "full_runs").glob("seed_*"))
    assert len(runs) >= 2
    for run in runs:
        hallway, circle = skill_files(run / "hallway.rules", run / "circle.rules")
        assert (hallway.name, hallway.n_srus, circle.name, circle.n_srus) == (
            "hallway", 8, "circle", 8), run


def test_exp3_charge_logs_where_each_collision_is_charged(monkeypatch, capsys):
    """benchmarks/exp3_charge.py: per collision, the steps back of the last decision and of
    the one charged (the latest from which a candidate escapes)."""
    from planner import sos

    bench = _load("exp3_charge")
    monkeypatch.setattr(sos, "_escapable", sos._escapable)  # the script wraps it: restored after
    monkeypatch.setattr("sys.argv", ["exp3_charge", '{"width": 2.5, "obstacle_y": -0.4}',
                                     '{"charge_escape": 30}', "1"])
    bench.main()
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("test 1 trials ")
    n = int(re.search(r"collisions (\d+) without an escape", out[1]).group(1))
    assert n > 0 and len(out) == 2 + n


def test_hallway_probe_tells_a_skill_that_takes_the_turn_from_one_that_does_not(capsys):
    """benchmarks/hallway_probe.py: seed 0's full-run hallway skill takes the end's right
    turn from a start in the 2 m hallway, seed 1's runs into the end wall."""
    bench = _load("hallway_probe")
    data = BENCH / "data" / "full_runs"
    bench.main([str(data / "seed_0" / "hallway.rules"), str(data / "seed_1" / "hallway.rules"),
                "--width", "2.0", "--ys", "0", "--headings", "0", "--x", "14"])
    out = capsys.readouterr().out.splitlines()
    heads = [line for line in out if not line.startswith("  ")]
    assert "seed_0" in heads[0] and " 1 of 1 pass" in heads[0]
    assert "seed_1" in heads[1] and " 0 of 1 pass" in heads[1]
    assert re.search(r"fail \(collision\) at \(19\.\d\d, [+-]\d\.\d\d\); y held [+-]0\.\d\d$",
                     out[3])


def test_hallway_probe_rejects_a_hold_x_before_the_start(capsys):
    bench = _load("hallway_probe")
    with pytest.raises(SystemExit):
        bench.main(["x.rules", "--x", "16"])
    assert "--hold-x: expected more than --x (16.0), but got 15.0" in capsys.readouterr().err


@pytest.mark.parametrize(("flag", "value", "expected"), [
    ("--x", "nan", "a finite number"), ("--hold-x", "inf", "a finite number"),
    ("--turn-length", "nan", "a finite number"), ("--width", "0", "a finite number > 0")])
def test_hallway_probe_rejects_numbers_that_are_not_finite(capsys, flag, value, expected):
    bench = _load("hallway_probe")
    with pytest.raises(SystemExit):
        bench.main(["x.rules", flag, value])
    assert f"argument {flag}: expected {expected}, but got '{value}'" in capsys.readouterr().err


def test_exp3_greedy_runs_the_given_skills_tests(monkeypatch, capsys):
    """benchmarks/exp3_greedy.py --hallway/--circle: the experiment's test on those skill
    files, its saved skill run greedily from 12 reset seeds."""
    import json

    from robot.experiments import experiment3
    from robot.experiments.experiment3 import Exp3Config, skill_files

    files = [str(BENCH / "data" / "full_runs" / "seed_0" / f"{k}.rules")
             for k in ("hallway", "circle")]
    bench = _load("exp3_greedy")
    monkeypatch.setattr("sys.argv", ["exp3_greedy", "--tests", "1", "--hallway", files[0],
                                     "--circle", files[1]])
    bench.main()
    row = json.loads(capsys.readouterr().out.splitlines()[0])
    ran = experiment3.run(Exp3Config(n_tests=1), seed=0, skills=skill_files(*files)).tests[0]
    assert row["test"] == 0 and row["first"] == ran.first_success and row["trials"] == ran.trials
    assert ran.success and row["eval_final"]["o"] in "sft"  # outcomes by first letter
    assert len(row["others_final"]) == len(row["others_pass"]) == 10
    for values in ("final", "pass"):  # an end [x, y] per run that did not pass
        ends = row[f"others_ends_{values}"]
        assert len(ends) == 10 - row[f"others_{values}"].count("s")
        assert all(len(e) == 2 and 0.0 <= e[0] <= 20.0 for e in ends)


def test_exp3_passes_runs_each_pass_policy_before_and_after_its_updates(capsys):
    """benchmarks/exp3_passes.py: per pass from the start, the saved skill with the values
    at its end and at its start, from the evaluation seed and others; the values at the
    start of the test's last pass are its saved skill's "pass" values."""
    import json

    from planner.composite import CompositeSkill
    from robot.experiments import experiment3
    from robot.experiments.experiment3 import Exp3Config, example_skills

    bench = _load("exp3_passes")
    greedy = _load("exp3_greedy")
    config = {"max_trials": 30}
    assert bench.main(["--seed", "0", "--test", "0", "--others", "2", "--config",
                       json.dumps(config)]) == 0
    out = capsys.readouterr().out.splitlines()
    c = Exp3Config(n_tests=1, max_trials=30)
    r = experiment3.run(c, seed=0, skills=example_skills()).tests[0]
    passes = [t for t, o in enumerate(r.outcomes, 1) if o == "success" and t not in r.restarted]
    assert r.success and out[0].startswith(f"seed 0, test 0: passes from the start {passes}")
    rows = [line.split() for line in out[1:]]
    assert [(int(t), v) for t, v, *_ in rows] == [(t, v) for t in passes
                                                  for v in ("final", "pass")]
    assert all(len(o) == 1 and len(rest) == 2 for _, _, o, rest in rows)
    comp = CompositeSkill.from_result(r, "p", "pass")
    seed = int(experiment3.stage_seeds(0)[1])
    assert rows[-1][2] == greedy.greedy_run(comp, c, seed)["o"]
    with pytest.raises(SystemExit):
        bench.main(["--test", "-1"])
