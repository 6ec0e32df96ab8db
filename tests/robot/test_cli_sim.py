"""``fuzzy-skills demo``, ``simulate``, ``mcap-recover`` and ``mcap-info``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robot.cli import main
from robot.laser import HALLWAY_STIMULI
from robot.mcap_log import summarise, validate_file
from robot.pioneer import PioneerSpec, responses_for
from rulebase import SRU, Gaussian, Skill
from rulebase.demos import read_columns
from rulebase.io import save_skill


def _hallway_skill() -> Skill:
    right, left, centre, heading = HALLWAY_STIMULI
    turn, speed = responses_for(PioneerSpec())
    G = Gaussian
    srus = (
        SRU(
            (G(0.4, 0.3), G(1.6, 1.0), G(6.0, 4.0), G(0.0, 1.0)),
            (G(0.8, 0.2), G(0.3, 0.1)),
            "near_right",
        ),
        SRU(
            (G(1.6, 1.0), G(0.4, 0.3), G(6.0, 4.0), G(0.0, 1.0)),
            (G(-0.8, 0.2), G(0.3, 0.1)),
            "near_left",
        ),
        SRU(
            (G(1.0, 0.6), G(1.0, 0.6), G(8.0, 3.0), G(0.5, 0.4)),
            (G(-0.8, 0.2), G(0.5, 0.1)),
            "turned_left",
        ),
        SRU(
            (G(1.0, 0.6), G(1.0, 0.6), G(8.0, 3.0), G(-0.5, 0.4)),
            (G(0.8, 0.2), G(0.5, 0.1)),
            "turned_right",
        ),
        SRU(
            (G(1.0, 0.6), G(1.0, 0.6), G(8.0, 3.0), G(0.0, 0.3)),
            (G(0.0, 0.2), G(0.6, 0.1)),
            "straight",
        ),
        SRU(
            (G(4.0, 2.0), G(1.0, 0.6), G(0.8, 0.6), G(0.0, 0.8)),
            (G(-1.2, 0.2), G(0.3, 0.1)),
            "end_turn",
        ),
    )
    return Skill("hand_made", (right, left, centre, heading), (turn, speed), srus)


def test_demo_writes_named_columns_csv_and_npz(tmp_path, capsys):
    csv_path = tmp_path / "demos.csv"
    assert main(["demo", "--task", "hallway", "--seconds", "30", "-o", str(csv_path)]) == 0
    assert "300 samples" in capsys.readouterr().out
    header = csv_path.read_text().splitlines()[0]
    assert header == "right_wall,left_wall,centre,heading,turn_rate,speed"
    cols = read_columns(csv_path)
    assert len(cols["speed"]) == 300
    npz = tmp_path / "c.npz"
    assert main(["demo", "--task", "circle", "--seconds", "10", "--seed", "2", "-o", str(npz)]) == 0
    z = np.load(npz, allow_pickle=False)
    assert sorted(z.files) == sorted(
        ["obstacle_distance", "obstacle_heading", "turn_rate", "speed"]
    )
    assert main(["demo", "-o", str(tmp_path / "x.txt"), "--seconds", "1"]) == 2


def test_simulate_runs_a_skill_file_and_writes_mcap_and_png(tmp_path, capsys):
    rules = tmp_path / "skill.rules"
    save_skill(_hallway_skill(), rules)
    mcap, png = tmp_path / "run.mcap", tmp_path / "run.png"
    code = main(
        [
            "simulate",
            str(rules),
            "--task",
            "hallway",
            "--start-angle",
            "30",
            "--seconds",
            "8",
            "--mcap",
            str(mcap),
            "--png",
            str(png),
            "--json",
        ]
    )
    out = json.loads(capsys.readouterr().out)
    assert code in (0, 1) and out["skill"] == "hand_made" and out["start_angle_deg"] == 30.0
    assert out["steps"] <= 80 and (
        out["success"] or out["failure"] or out["reason"] == "time limit"
    )
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    n = validate_file(mcap)
    counts = summarise(mcap).channel_counts
    assert counts["/sru_firing"] == out["steps"] and n == sum(counts.values())
    # a skill that lacks the task's stimuli is refused with a message
    assert main(["simulate", str(rules), "--task", "circle"]) == 2
    assert "not observed" in capsys.readouterr().err


def test_mcap_info_and_recover(tmp_path, capsys):
    rules = tmp_path / "skill.rules"
    save_skill(_hallway_skill(), rules)
    mcap = tmp_path / "run.mcap"
    main(["simulate", str(rules), "--seconds", "5", "--mcap", str(mcap)])
    capsys.readouterr()
    assert main(["mcap-info", str(mcap), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["complete"] and info["channel_counts"]["/scan"] == 51
    data = mcap.read_bytes()
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(data[: int(len(data) * 0.7)])
    assert main(["mcap-info", str(broken)]) == 0
    assert "INCOMPLETE" in capsys.readouterr().out
    fixed = tmp_path / "fixed.mcap"
    assert main(["mcap-recover", str(broken), str(fixed)]) == 0
    assert "recovered" in capsys.readouterr().out
    assert validate_file(fixed) == summarise(broken).message_count
    assert main(["mcap-info", str(tmp_path / "missing.mcap")]) == 2


@pytest.mark.parametrize("task", ["hallway", "circle", "ellipse", "hallway-obstacle", "obstacle"])
def test_simulate_accepts_every_task_name(task, tmp_path):
    from robot.envs import make_env

    assert make_env(task).task in ("hallway", "circle", "ellipse", "hallway-obstacle")


def test_simulate_straight_runs_experiment1s_hallway(tmp_path, capsys):
    from rulebase.io import example_path

    code = main(["simulate", str(example_path("hallway_refined_8")), "--straight",
                 "--start-angle", "60", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["success"] and out["reason"] == "passed the hallway", out
    assert main(["simulate", str(example_path("hallway_refined_8")), "--straight",
                 "--task", "circle"]) == 2
    assert "--straight: expected --task hallway" in capsys.readouterr().err


def _turning_skill() -> Skill:
    """Turn left in place, over the orbit's stimuli (a second option for the composite)."""
    from robot.envs import make_env

    env = make_env("obstacle")
    names = [v.name for v in env.stimuli]
    dist, head = (env.stimuli[names.index(n)] for n in ("obstacle_distance", "obstacle_heading"))
    turn, speed = responses_for(PioneerSpec())
    sru = SRU((Gaussian(1.0, 1.0), Gaussian(0.0, 1.0)), (Gaussian(0.5, 0.1), Gaussian(0.1, 0.1)),
              "left")
    return Skill("turner", (dist, head), (turn, speed), (sru,))


@pytest.mark.parametrize("suffix", [".composite", ".composite.json"])
def test_simulate_runs_a_composite_skill_with_the_active_skill_channel(tmp_path, capsys,
                                                                       suffix):
    from planner.composite import CompositeSkill, load_composite

    grid = (("obstacle_distance", 2, 0.0, 8.0),)
    # far from the obstacle (cell 1) the hallway skill, near it (cell 0) the turner
    comp = CompositeSkill("hall_turn", (_hallway_skill(), _turning_skill()), None, {},
                          {"grid/0": {"hand_made": -5.0, "turner": 0.5},
                           "grid/1": {"hand_made": 0.5, "turner": -1.0}},
                          state_grid=grid, applicable_firing=None)
    path = comp.save(tmp_path / f"c{suffix}")
    assert load_composite(path) == comp
    mcap = tmp_path / "run.mcap"
    code = main(["simulate", str(path), "--task", "obstacle", "--seconds", "20", "--mcap",
                 str(mcap), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["skill"] == "hall_turn" and code in (0, 1)
    s = summarise(mcap)
    assert s.schemas["/active_skill"] == "fuzzy_skills.ActiveSkill"
    assert s.channel_counts["/active_skill"] == out["steps"] == s.channel_counts["/responses"]
    validate_file(mcap)
    from mcap.reader import make_reader

    with mcap.open("rb") as f:
        active = [json.loads(m.data)["skill"] for _, ch, m in make_reader(f).iter_messages()
                  if ch.topic == "/active_skill"]
    assert active[0] == "hand_made" and "turner" in active  # it switches near the obstacle


def test_simulate_bad_composite_file_names_the_line(tmp_path, capsys):
    bad = tmp_path / "bad.composite"
    bad.write_text("composite x\nstates grid\napplicable all\nsegment 1 50\noptions a\n"
                   "new_skill none\n")
    assert main(["simulate", str(bad), "--task", "obstacle"]) == 2
    err = capsys.readouterr().err
    assert "bad.composite" in err and "line 2" in err and "'states sru' or 'states grid" in err


def test_simulate_width_sets_the_hallways_width(capsys):
    """``--width`` builds the hallway at that width: a 1 m hallway is too narrow to turn in."""
    from rulebase.io import example_path

    runs = {}
    for width, code in ((None, 0), ("3", 0), ("1", 1)):
        extra = [] if width is None else ["--width", width]
        assert main(["simulate", str(example_path("hallway_refined_8")), "--json", *extra]) == code
        runs[width] = json.loads(capsys.readouterr().out)
    assert runs[None]["success"] and runs["3"]["success"]
    assert runs[None]["zigzag"] != runs["3"]["zigzag"]
    assert runs["1"]["reason"] == "collision"
    assert main(["simulate", str(example_path("hallway_refined_8")), "--width", "3",
                 "--task", "circle"]) == 2
    assert "--width: expected --task hallway, hallway-obstacle or obstacle" in \
        capsys.readouterr().err


def test_simulate_obstacle_y_moves_the_obstacle(capsys):
    """``--obstacle-y`` moves the obstacle off the centre line (experiment 3's world): the
    hallway skill that runs into it on the centre line passes it when it is moved aside."""
    from rulebase.io import example_path

    runs = {}
    for y in ("0", "0.9"):
        main(["simulate", str(example_path("hallway_refined_8")), "--task", "obstacle",
              "--width", "3", "--obstacle-y", y, "--seconds", "30", "--json"])
        runs[y] = json.loads(capsys.readouterr().out)
    assert runs["0"]["reason"] == "collision" and runs["0.9"]["progress"] > 11.0, runs
    assert main(["simulate", str(example_path("hallway_refined_8")), "--obstacle-y", "1"]) == 2
    assert "--obstacle-y: expected --task hallway-obstacle or obstacle" in capsys.readouterr().err


def test_simulate_heading_axis_goes_to_the_environment(capsys, monkeypatch):
    """``--heading-axis``: the hallway task's ``heading_axis`` (experiment 3's world takes
    ``segment``); without it the environment's default; refused on a task without a
    hallway."""
    import robot.envs
    from rulebase.io import example_path

    made = []
    real = robot.envs.make_env

    def spy(task, **kwargs):
        env = real(task, **kwargs)
        made.append(env.unwrapped.heading_axis)
        return env

    monkeypatch.setattr(robot.envs, "make_env", spy)
    path = str(example_path("hallway_refined_8"))
    for extra in ([], ["--heading-axis", "segment"], ["--heading-axis", "first_leg"]):
        assert main(["simulate", path, "--task", "obstacle", "--seconds", "2", "--json",
                     *extra]) in (0, 1)  # 1: the run did not pass in 2 s
        assert "reason" in json.loads(capsys.readouterr().out)
    assert made == ["first_leg", "segment", "first_leg"]
    assert main(["simulate", path, "--task", "circle", "--heading-axis", "segment"]) == 2
    assert "--heading-axis: expected --task hallway, hallway-obstacle or obstacle" in \
        capsys.readouterr().err
