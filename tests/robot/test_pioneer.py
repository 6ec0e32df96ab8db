"""The robot body: stops at walls, limits, collisions as failures."""

import math

import pytest

from robot.envs import HallwayPassEnv
from robot.pioneer import PioneerSpec, Simulator
from robot.world import hallway_world

HALF_LENGTH = 0.5 * PioneerSpec().length


def test_full_speed_into_a_wall_stops_within_5_mm_and_fails():
    env = HallwayPassEnv()
    # facing the left wall (y = 1) from the centre line, already at full speed
    env.reset(seed=0, options={"start_pose": (3.0, 0.0, math.pi / 2)})
    env.sim.v = 1.2
    worst = -1.0
    for _ in range(20):
        _obs, reward, terminated, _truncated, info = env.step([0.0, 1.2])
        front = env.pose[1] + HALF_LENGTH
        worst = max(worst, front - 1.0)
        if terminated:
            break
    assert terminated and info["failure"] and info["reason"] == "collision" and reward == -1.0
    assert not info["success"]
    assert 0.0 <= worst <= 0.005
    assert env.sim.penetration() <= 0.005


def test_pushing_on_against_the_wall_stays_out_of_it():
    sim = Simulator(hallway_world())
    sim.reset(3.0, 0.0, math.pi / 2, v=1.2)
    deepest = 0.0
    hits = 0
    for _ in range(60):
        hits += sim.step(0.0, 1.2)
        deepest = max(deepest, sim.pose[1] + HALF_LENGTH - 1.0)
    assert hits >= 1
    assert deepest <= 0.005
    assert abs(sim.pose[0] - 3.0) < 0.01  # no sliding or tunnelling


def test_speed_turn_rate_and_acceleration_limits():
    spec = PioneerSpec()
    sim = Simulator(hallway_world(), spec)
    sim.reset(2.0, 0.0, 0.0)
    sim.step(10.0, 10.0)
    assert sim.v == pytest.approx(spec.max_accel * sim.dt)
    assert sim.omega == pytest.approx(spec.max_turn_accel * sim.dt)
    for _ in range(30):
        sim.step(10.0, 10.0)
    assert sim.v == pytest.approx(spec.max_speed) and sim.omega == pytest.approx(spec.max_turn_rate)


def test_start_pose_in_a_wall_is_refused():
    sim = Simulator(hallway_world())
    with pytest.raises(ValueError, match="free space"):
        sim.reset(0.1, 0.0, 0.0)


def test_moves_as_commanded_in_free_space():
    sim = Simulator(hallway_world())
    sim.reset(2.0, 0.0, 0.0, v=0.5)
    for _ in range(10):
        sim.step(0.0, 0.5)
    x, y, _th = sim.pose
    assert x == pytest.approx(2.5, abs=1e-9) and y == pytest.approx(0.0, abs=1e-12)
