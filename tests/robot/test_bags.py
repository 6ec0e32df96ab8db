"""ROS bags: runs written as bags, demonstrations read back, bad recordings refused."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from robot.bags import (
    RosbagLogger,
    demonstrations_from_bag,
    read_recording,
    resample,
)
from robot.cli import main
from robot.demonstrators import record_demonstrations
from robot.laser import HALLWAY_STIMULI
from robot.pioneer import PioneerSpec, responses_for
from robot.scans import task_ranges, wall_heading
from rulebase.errors import FormatError
from rulebase.learning import SkillLearner

ANGLES = (30.0, -45.0)


def _record(bag: Path, storage: str = "mcap", **kw):
    with RosbagLogger(bag, storage=storage, **kw) as log:
        return record_demonstrations("hallway", seconds=12, seed=3, start_angles=ANGLES,
                                     env_kwargs={"time_limit": 4.0}, logger=log)


def _learn(X, Y):
    learner = SkillLearner(n_stimulus_terms=3, n_response_terms=4, epochs=2, random_state=0,
                           progress=False)
    learner.fit(X, Y, stimuli=list(HALLWAY_STIMULI), responses=list(responses_for(PioneerSpec())))
    return learner.skill_


@pytest.mark.parametrize("storage, name", [("mcap", "run"), ("sqlite3", "run"),
                                           ("ros1", "run.bag")])
def test_round_trip_gives_the_same_demonstrations_and_skill(tmp_path, storage, name):
    bag = tmp_path / name
    X, Y, names = _record(bag, storage)
    d = demonstrations_from_bag(bag)
    assert d.names == names
    np.testing.assert_array_equal(d.X.astype(np.float32), X.astype(np.float32))
    np.testing.assert_array_equal(d.Y, Y)
    # three episodes of 4 s laid end to end: two gaps dropped, each named
    assert len(d.gaps) == 2 and all("/scan" in g.topics for g in d.gaps)
    assert str(_learn(X, Y)) == str(_learn(d.X, d.Y))


def test_demo_and_demo_from_bag_cli_write_the_same_csv(tmp_path, capsys):
    bag, direct, back = tmp_path / "demo", tmp_path / "a.csv", tmp_path / "b.csv"
    assert main(["demo", "--seconds", "6", "--start-angles", "30", "-o", str(direct),
                 "--rosbag", str(bag)]) == 0
    assert (bag / "metadata.yaml").is_file() and (bag / "demo.mcap").is_file()
    assert main(["demo-from-bag", str(bag), "--task", "hallway", "-o", str(back)]) == 0
    assert direct.read_text() == back.read_text()
    skill = tmp_path / "s.rules"
    assert main(["learn", str(back), "--task", "hallway", "--epochs", "1", "--terms", "3",
                 "--response-terms", "3", "--no-progress", "-o", str(skill)]) == 0
    # an existing bag folder is refused before any work
    capsys.readouterr()
    assert main(["demo", "--seconds", "1", "-o", str(tmp_path / "c.csv"), "--rosbag",
                 str(bag)]) == 2
    assert "--rosbag: expected a bag folder that does not exist yet" in capsys.readouterr().err
    assert not (tmp_path / "c.csv").exists()


def test_simulate_writes_the_run_as_a_bag(tmp_path):
    bag = tmp_path / "sim"
    rules = Path(__file__).resolve().parents[2] / "rulebase" / "examples" / "hallway_example.rules"
    main(["simulate", str(rules), "--seconds", "3", "--rosbag", str(bag)])
    rec = read_recording(bag)
    assert rec.stamps["scan"].size == 31 and rec.stamps["cmd"].size == 30
    assert rec.scan.shape == (31, 181)
    s = resample(rec)
    assert s.times.size == 30 and not s.gaps


def test_a_failed_write_leaves_no_bag(tmp_path):
    bag = tmp_path / "broken"
    with pytest.raises(RuntimeError), RosbagLogger(bag):
        raise RuntimeError("stop")
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------ scans
def test_task_ranges_maps_any_laser_and_reads_no_returns_as_max_range():
    a = np.radians(np.linspace(-135, 135, 360))
    r = np.linspace(1.0, 4.0, 360)
    r[180] = np.nan
    r[10] = np.inf
    r[200] = 31.0  # above range_max
    out = task_ranges(r, a, 0.1, 30.0)
    assert out.shape == (181,)
    i = int(np.argmin(np.abs(a - 0.0)))
    assert out[90] == (8.0 if i in (180, 200) else pytest.approx(r[i]))
    # the task's beam at -90 degrees takes the nearest recorded beam
    j = int(np.argmin(np.abs(a + math.pi / 2)))
    assert out[0] == pytest.approx(r[j])
    with pytest.raises(FormatError, match=r"/scan at 1.000 s: expected beams covering -90.0 to "
                                          r"90.0 degrees .* covers -60.0 to 60.0 degrees"):
        task_ranges(np.ones(121), np.radians(np.linspace(-60, 60, 121)), where="/scan at 1.000 s")


def test_wall_heading_follows_the_simulated_heading():
    from robot.envs import make_env

    env = make_env("hallway")
    for angle in (0.0, 30.0, -45.0, 60.0):
        env.reset(seed=1, options={"start_angle_deg": angle})
        h = wall_heading(env.ranges, env.caster.spec.beam_angles())
        assert math.degrees(h) == pytest.approx(angle, abs=1.0)


def test_heading_from_the_scan_gives_demonstrations_close_to_the_odometry(tmp_path):
    bag = tmp_path / "run"
    X, _Y, _ = _record(bag)
    d = demonstrations_from_bag(bag, heading="scan")
    np.testing.assert_array_equal(d.X[:, :3].astype(np.float32), X[:, :3].astype(np.float32))
    assert np.abs(d.X[:, 3] - X[:, 3]).max() < math.radians(3.0)
