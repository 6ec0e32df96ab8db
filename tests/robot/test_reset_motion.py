"""Reset options of the robot's start motion: a replay from a recorded pose and speed."""

import math

import numpy as np
import pytest

from robot.envs import CircleTravelEnv, HallwayObstacleEnv, HallwayPassEnv
from robot.laser import LaserSpec
from robot.pioneer import Simulator
from robot.world import hallway_world


def _actions(n, seed=0):
    """A varied command sequence (turns both ways, speeding up and slowing down)."""
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-1.5, 1.5, n), rng.uniform(0.0, 1.2, n)])


def _run(env, actions):
    """Poses and motions after each step (stops at the end of the episode), and the reason
    the episode ended."""
    poses, motions, reason = [], [], ""
    for a in actions:
        _obs, _r, term, trunc, info = env.step(a)
        poses.append(env.pose)
        motions.append(env.motion)
        if term or trunc:
            reason = info["reason"]
            break
    return poses, motions, reason


@pytest.mark.parametrize("k", [5, 17, 40])
def test_a_reset_at_a_recorded_pose_and_motion_takes_the_same_steps(k):
    # experiment 3's hallway; the first trajectory is the original, the second starts at
    # its step k with the pose and speed recorded there and takes the same commands
    env = HallwayObstacleEnv()
    env.reset(seed=3, options={"start_angle_deg": 0.0})
    acts = _actions(80)
    poses, motions, reason = _run(env, acts)
    assert len(poses) == 61 and reason == "collision"  # the commands end on a wall
    assert motions[k - 1] != (0.0, 0.0)
    v, w = motions[k - 1]
    replay = HallwayObstacleEnv()
    replay.reset(seed=99, options={"start_pose": poses[k - 1], "start_speed": v,
                                   "start_turn_rate": w})
    assert replay.pose == poses[k - 1] and replay.motion == (v, w)
    p2, m2, reason2 = _run(replay, acts[k:])
    assert p2 == poses[k:] and m2 == motions[k:]  # bit for bit, the collision included
    assert reason2 == "collision"
    # at rest instead, the replay goes elsewhere (the acceleration limits start from 0)
    rest = HallwayObstacleEnv()
    rest.reset(seed=99, options={"start_pose": poses[k - 1]})
    assert rest.motion == (0.0, 0.0)
    p3, _, _ = _run(rest, acts[k:])
    assert p3[0] != poses[k]


def test_a_closed_loop_replay_without_noise_observes_the_same():
    # without sensor noise the observations are functions of the pose: a policy replayed from
    # the recorded pose and motion sees what the original saw and does what it did
    def policy(obs):
        right, left, heading = float(obs[0]), float(obs[1]), float(obs[3])
        return np.array([np.clip(2.0 * (left - right) - 1.5 * heading, -1.5, 1.5), 0.9])

    quiet = {"heading_noise": 0.0, "laser": LaserSpec(noise_sigma=0.0)}
    env = HallwayObstacleEnv(**quiet)
    obs, _ = env.reset(seed=0, options={"start_angle_deg": 20.0})
    record = []
    for _ in range(60):
        pose, motion = env.pose, env.motion
        a = policy(obs)
        record.append((pose, motion, obs.copy(), a))
        obs, _r, term, trunc, _ = env.step(a)
        if term or trunc:
            break
    assert len(record) >= 30
    pose, motion, _obs0, _ = record[20]
    replay = HallwayObstacleEnv(**quiet)
    obs, _ = replay.reset(seed=5, options={"start_pose": pose, "start_speed": motion[0],
                                           "start_turn_rate": motion[1]})
    for pose_i, motion_i, obs_i, a_i in record[20:]:
        assert replay.pose == pose_i and replay.motion == motion_i
        assert np.array_equal(obs, obs_i)
        a = policy(obs)
        assert np.array_equal(a, a_i)
        obs, *_ = replay.step(a)


def test_motion_options_do_not_change_a_start_pose_drawn_at_random():
    # the start pose is drawn from the seeded generator when no pose option is given, with
    # or without a start motion
    a, b = HallwayPassEnv(), HallwayPassEnv()
    a.reset(seed=4)
    b.reset(seed=4, options={"start_speed": 0.3, "start_turn_rate": -0.5})
    assert a.pose == b.pose and b.motion == (0.3, -0.5) and a.motion == (0.0, 0.0)


def test_the_start_motion_is_held_as_the_first_steps_limits_start():
    env = HallwayPassEnv()
    env.reset(seed=0, options={"start_x": 3.0, "start_speed": 1.0, "start_turn_rate": 0.5})
    env.step([0.5, 1.0])
    assert env.motion == (1.0, 0.5)
    x, _y, th = env.pose
    assert x == pytest.approx(3.1, abs=2e-3) and th == pytest.approx(0.05, abs=1e-9)


def test_an_orbit_task_takes_the_start_motion():
    env = CircleTravelEnv()
    env.reset(seed=0, options={"start_speed": 0.4, "start_turn_rate": 0.2})
    assert env.motion == (0.4, 0.2)


@pytest.mark.parametrize("key", ["start_speed", "start_turn_rate"])
@pytest.mark.parametrize("bad, error, match", [
    (float("nan"), ValueError, "finite number in"),
    (float("inf"), ValueError, "finite number in"),
    (-float("inf"), ValueError, "finite number in"),
    (5.0, ValueError, "the robot's limits"),
    ("0.5", TypeError, "real number"),
    (True, TypeError, "real number"),
    (None, TypeError, "real number"),
])
def test_bad_start_motion_is_refused(key, bad, error, match):
    env = HallwayObstacleEnv()
    with pytest.raises(error, match=f"{key}: expected .*{match}.*but got"):
        env.reset(seed=0, options={key: bad})


def test_negative_speed_is_refused_for_a_robot_that_cannot_reverse():
    env = HallwayPassEnv()
    with pytest.raises(ValueError, match=r"start_speed: expected .*\[0.0, 1.2\].*-0.1"):
        env.reset(seed=0, options={"start_speed": -0.1})


@pytest.mark.parametrize("bad", [
    (1.0, float("nan"), 0.0), (1.0, 0.0, float("inf")), (1.0, 0.0), (1.0, 0.0, 0.0, 0.0),
    ("1", 0.0, 0.0), (True, 0.0, 0.0), 3.0, None,
])
def test_bad_start_pose_is_refused(bad):
    env = HallwayObstacleEnv()
    with pytest.raises(ValueError, match="start_pose: expected"):
        env.reset(seed=0, options={"start_pose": bad})


@pytest.mark.parametrize("v, omega", [(float("nan"), 0.0), (0.0, float("inf")), ("1", 0.0)])
def test_simulator_reset_refuses_a_motion_that_is_not_finite(v, omega):
    sim = Simulator(hallway_world())
    with pytest.raises((TypeError, ValueError), match=r"reset (v|omega): expected"):
        sim.reset(2.0, 0.0, 0.0, v, omega)


def test_simulator_reset_at_a_motion_moves_the_body_at_it():
    sim = Simulator(hallway_world())
    sim.reset(2.0, 0.0, math.pi / 4, 0.8, -0.3)
    vx, vy = sim.body.velocity
    assert (vx, vy) == pytest.approx((0.8 * math.cos(math.pi / 4), 0.8 * math.sin(math.pi / 4)))
    assert sim.body.angular_velocity == -0.3 and (sim.v, sim.omega) == (0.8, -0.3)


def test_a_vector_environments_robots_take_their_start_motion():
    # the lockstep environment resets each robot through the robot's own reset: a replay of
    # the recorded pose and motion there steps as the single environment does
    from robot.vector_env import RobotVectorEnv

    env = HallwayObstacleEnv()
    env.reset(seed=3, options={"start_angle_deg": 0.0})
    acts = _actions(30)
    poses, motions, _ = _run(env, acts)
    v, w = motions[9]
    vec = RobotVectorEnv.from_envs([HallwayObstacleEnv(), HallwayObstacleEnv()])
    vec.reset_rows([0, 1], [7, 8], [{"start_pose": poses[9], "start_speed": v,
                                     "start_turn_rate": w}, None])
    for a, pose in zip(acts[10:], poses[10:], strict=True):
        vec.step_rows([0], [a])
        assert vec.envs[0].pose == pose
    with pytest.raises(ValueError, match="start_speed: expected"):
        vec.reset_rows([1], [0], [{"start_speed": float("nan")}])
