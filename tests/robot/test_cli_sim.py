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
