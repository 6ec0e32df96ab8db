"""The four Gymnasium environments."""

import hashlib
import math
import subprocess
import sys
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import robot
from robot.envs import HallwayObstacleEnv, HallwayPassEnv
from rulebase import Variable

IDS = sorted(robot.ENV_IDS)


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes(env_id):
    env = gymnasium.make(env_id, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # actions are in physical units (rad/s, m/s) on purpose
        warnings.filterwarnings("ignore", message=".*symmetric and normalized space")
        check_env(env.unwrapped)
    frame = env.unwrapped.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert (frame < 255).any()


@pytest.mark.parametrize("env_id", IDS)
def test_variables_describe_the_spaces(env_id):
    env = gymnasium.make(env_id).unwrapped
    assert all(isinstance(v, Variable) and v.labels and v.description for v in env.stimuli)
    assert [v.name for v in env.responses] == ["turn_rate", "speed"]
    assert env.observation_space.shape == (len(env.stimuli),)
    assert np.allclose(env.observation_space.low, [v.low for v in env.stimuli])
    assert np.allclose(env.action_space.high, [v.high for v in env.responses])
    assert env.action_space.high[1] == pytest.approx(1.2)


def test_start_angle_option_and_info():
    env = gymnasium.make("fuzzy_skills/HallwayPass-v0")
    obs, info = env.reset(seed=0, options={"start_angle_deg": 60})
    assert env.unwrapped.pose == (1.0, 0.0, pytest.approx(math.radians(60)))
    assert obs[3] == pytest.approx(math.radians(60), abs=0.02)
    _obs, _r, _term, _trunc, info = env.step(np.array([0.0, 0.5], dtype=np.float32))
    assert set(info) >= {"success", "failure", "reason", "time", "pose"}
    assert info["time"] == pytest.approx(0.1)
    with pytest.raises(ValueError, match="expected keys among"):
        env.reset(options={"start_angel_deg": 30})
    with pytest.raises(ValueError, match="2 finite numbers"):
        env.step([0.0, float("nan")])


def test_turning_back_fails_only_when_asked():
    def spin(env):  # turn on the spot from 60 degrees
        env.reset(seed=0, options={"start_angle_deg": 60})
        for step in range(1, 101):
            *_, term, trunc, info = env.step(np.array([1.5, 0.0], dtype=np.float32))
            if term or trunc:
                return step, info
        return step, info

    step, info = spin(gymnasium.make("fuzzy_skills/HallwayPass-v0", turn_back_deg=90))
    # 1.5 rad/s from 60 degrees passes 90 within half a second
    assert info["failure"] and info["reason"] == "turned back" and step <= 5
    assert math.degrees(abs(info["pose"][2])) > 90
    step, info = spin(gymnasium.make("fuzzy_skills/HallwayPass-v0"))
    assert step == 100 and not info["failure"]  # spinning forever is no failure by default
    step, info = spin(gymnasium.make("fuzzy_skills/HallwayPass-v0", turn_back_deg=180))
    assert step == 100 and not info["failure"]
    for bad in (0, -10, 200, float("nan"), "90"):
        with pytest.raises(ValueError, match=r"turn_back_deg: expected a number of degrees"):
            gymnasium.make("fuzzy_skills/HallwayPass-v0", turn_back_deg=bad)


def test_time_limit_truncates():
    env = gymnasium.make("fuzzy_skills/CircleTravel-v0", time_limit=1.0)
    env.reset(seed=0, options={"start_angle_deg": 0})
    steps = 0
    for _ in range(10):
        *_, term, trunc, info = env.step([0.0, 0.0])
        steps += 1
        if term or trunc:
            break
    assert trunc and not term and info["reason"] == "time limit" and steps == 10


def test_orbit_start_pose_is_on_the_band():
    env = gymnasium.make("fuzzy_skills/EllipseTravel-v0", scale=0.6).unwrapped
    obs, _ = env.reset(seed=0, options={"start_distance": 0.7, "start_angle_deg": 0})
    assert obs[0] == pytest.approx(0.7, abs=0.03) and obs[1] == pytest.approx(0.0, abs=0.03)


def test_obstacle_env_has_both_skills_stimuli():
    env = gymnasium.make("fuzzy_skills/HallwayObstacle-v0").unwrapped
    names = [v.name for v in env.stimuli]
    assert names == [
        "right_wall",
        "left_wall",
        "centre",
        "heading",
        "obstacle_distance",
        "obstacle_heading",
    ]
    obs, _ = env.reset(seed=1, options={"start_angle_deg": 0})
    assert obs[4] == 8.0  # 8.55 m to the obstacle's edge, clipped to the laser's range
    obs, _ = env.reset(seed=1, options={"start_x": 5.0, "start_y": 0.0})
    assert obs[4] == pytest.approx(10.0 - 5.0 - 0.45, abs=0.03)
    # facing the obstacle: 90 degrees right of the clockwise way round it ("toward")
    assert obs[5] == pytest.approx(-math.pi / 2, abs=0.03)


_SCRIPT = r"""
import hashlib, sys
import numpy as np
import gymnasium, robot
h = hashlib.sha256()
for env_id in sorted(robot.ENV_IDS):
    env = gymnasium.make(env_id)
    obs, _ = env.reset(seed=7)
    h.update(obs.tobytes())
    rng = np.random.default_rng(5)
    for _ in range(150):
        obs, r, term, trunc, info = env.step(rng.uniform(env.action_space.low,
                                                         env.action_space.high))
        h.update(obs.tobytes()); h.update(np.array(info["pose"]).tobytes())
        if term or trunc:
            obs, _ = env.reset(seed=8)
            h.update(obs.tobytes())
print(h.hexdigest())
"""


def test_same_seed_and_actions_are_bit_identical_across_processes():
    digests = set()
    for hashseed in ("1", "2"):
        out = subprocess.run(
            [sys.executable, "-c", _SCRIPT],
            capture_output=True,
            text=True,
            check=True,
            env={"PYTHONHASHSEED": hashseed, "PATH": ""},
        )
        digests.add(out.stdout.strip())
    assert len(digests) == 1
    assert len(next(iter(digests))) == 64
    assert hashlib.sha256().hexdigest() not in digests


def test_trajectory_is_recorded():
    env = gymnasium.make("fuzzy_skills/HallwayPass-v0").unwrapped
    env.reset(seed=0, options={"start_angle_deg": 0})
    for _ in range(5):
        env.step([0.0, 0.5])
    tr = env.trajectory
    assert tr.pose.shape == (6, 3) and tr.actions.shape == (5, 2) and tr.stimuli.shape == (6, 4)
    # accelerating from rest at 1.5 m/s^2 to 0.5 m/s: 0.15, 0.3, 0.45, 0.5, 0.5 m/s
    assert tr.path_length == pytest.approx(0.19)
    assert np.array_equal(tr.column("speed"), tr.actions[:, 1])


@pytest.mark.parametrize("cls", [HallwayPassEnv, HallwayObstacleEnv])
def test_heading_axis_segment_reads_the_heading_along_the_turn_leg(cls):
    # heading down the turn leg (-90 degrees): "first_leg" perceives a robot turned right
    # by 90 degrees, "segment" one heading along its hallway; elsewhere they are the same
    first, seg = cls(width=2.0), cls(width=2.0, heading_axis="segment")
    assert (first.heading_axis, seg.heading_axis) == ("first_leg", "segment")
    for pose, axis in (((19.0, -1.5, -math.pi / 2), -math.pi / 2),
                       ((19.0, -0.5, -math.pi / 2), 0.0),  # the end's square: the corridor's
                       ((6.0, 0.0, 0.3), 0.0)):
        a, _ = first.reset(seed=3, options={"start_pose": pose})
        b, _ = seg.reset(seed=3, options={"start_pose": pose})
        assert np.array_equal(np.delete(a, 3), np.delete(b, 3))
        assert b[3] == pytest.approx(a[3] - axis, abs=1e-6)
    assert b[3] == a[3]  # in the corridor: bit for bit
    a, _ = first.reset(seed=3, options={"start_pose": (19.0, -1.5, -math.pi / 2)})
    b, _ = seg.reset(seed=3, options={"start_pose": (19.0, -1.5, -math.pi / 2)})
    assert a[3] == pytest.approx(-math.pi / 2, abs=0.03) and b[3] == pytest.approx(0.0, abs=0.03)
    assert first.perceived_heading == seg.perceived_heading  # the pose's, as recorded


def test_heading_axis_is_checked():
    for cls in (HallwayPassEnv, HallwayObstacleEnv):
        with pytest.raises(ValueError, match=f"{cls.__name__} heading_axis: expected "
                           "'first_leg' or 'segment', but got 'leg'"):
            cls(heading_axis="leg")
    from robot.experiments.params import ObstacleEnvParams

    with pytest.raises(ValueError, match="heading_axis"):
        ObstacleEnvParams(heading_axis="leg")
    assert ObstacleEnvParams(heading_axis="segment").heading_axis == "segment"


def test_heading_axis_segment_rows_step_as_their_single_envs():
    from robot.vector_env import RobotVectorEnv

    make = lambda: HallwayObstacleEnv(width=2.0, obstacle_y=-0.55,  # noqa: E731
                                      heading_axis="segment")
    twins = [make() for _ in range(3)]
    vec = RobotVectorEnv.from_envs([make() for _ in range(3)])
    poses = [(18.8, -0.6, -1.2), (19.2, -0.9, -1.5), (19.0, -1.3, -1.7)]
    obs, _ = vec.reset_rows([0, 1, 2], [4, 5, 6], [{"start_pose": p} for p in poses])
    for i, p in enumerate(poses):
        assert np.array_equal(obs[i], twins[i].reset(seed=4 + i, options={"start_pose": p})[0])
    act = np.array([[0.0, 0.3]] * 3, dtype=np.float32)
    for _ in range(15):
        obs = vec.step(act)[0]
        for i in range(3):
            assert np.array_equal(obs[i], twins[i].step(act[i])[0])
