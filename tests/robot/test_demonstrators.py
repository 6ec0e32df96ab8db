"""The demonstrators: the hallway rule zig-zags and passes, the orbit follower laps."""

import numpy as np
import pytest

from robot.demonstrators import HallwayDemonstrator, OrbitFollower, record_demonstrations
from robot.envs import make_env
from robot.simulate import run_episode, zigzag


@pytest.mark.parametrize("angle", [30.0, 60.0])
def test_hallway_demonstrator_passes_and_zigzags(angle):
    env = make_env("hallway")
    r = run_episode(HallwayDemonstrator(seed=1), env, seed=1, options={"start_angle_deg": angle})
    assert r.success and not r.failure and r.reason == "passed the turn"
    assert r.trajectory.x.max() > 18.0 and r.trajectory.y.min() < -2.5
    z = zigzag(r.trajectory)
    assert z > 0.2  # at least one reversal of the turning direction every 5 m

    def straight(obs):  # a smooth controller: steer to the centre line, no sweeping
        right, left, _centre, heading = obs[:4]
        return np.array([np.clip(1.5 * (left - right) * 0.5 - 2.0 * heading, -1.0, 1.0), 0.5])

    s = run_episode(straight, env, seed=1, options={"start_angle_deg": angle}, max_steps=300)
    assert zigzag(s.trajectory) < 0.5 * z


def test_hallway_demonstrator_runs_into_the_obstacle():
    env = make_env("hallway-obstacle")
    results = [
        run_episode(HallwayDemonstrator(seed=s), env, seed=s, options={"start_angle_deg": a})
        for s in (1, 2)
        for a in (0.0, 30.0, 60.0, -30.0, -45.0, -60.0, 45.0)
    ]
    crashed = [r for r in results if r.failure and r.reason == "collision"]
    assert len(crashed) >= len(results) - 1  # (with the default radius 1 of 28 runs gets by)
    # at the obstacle (x = 10), or at a wall while dodging it; without it all of them pass
    assert all(6.5 < r.trajectory.x[-1] < 10.5 for r in crashed)


@pytest.mark.parametrize(
    "task,scale", [("circle", 1.0), ("ellipse", 1.0), ("circle", 0.6), ("ellipse", 0.6)]
)
def test_orbit_follower_completes_laps(task, scale):
    env = make_env(task, scale=scale, laps=2)
    r = run_episode(OrbitFollower(seed=3), env, seed=3, options={"start_angle_deg": 20.0})
    assert r.success and r.progress >= 2.0
    d = r.trajectory.column("obstacle_distance")
    assert 0.4 < d.min() and d.max() < 1.4  # stays in the band around the obstacle


def test_orbit_follower_noise_is_seeded():
    a = [OrbitFollower(seed=4)(np.array([0.8, 0.0])) for _ in range(1)]
    f, g = OrbitFollower(seed=4), OrbitFollower(seed=4)
    xs = [np.array([0.8 + 0.01 * k, 0.0]) for k in range(20)]
    assert np.array_equal([f(x) for x in xs], [g(x) for x in xs])
    h = OrbitFollower(seed=5)
    assert not np.array_equal([OrbitFollower(seed=4)(x) for x in xs], [h(x) for x in xs])
    assert a[0].shape == (2,)


def test_record_demonstrations_shapes_and_names():
    X, Y, names = record_demonstrations("hallway", seconds=60.0, seed=0, start_angles=(30.0, -30.0))
    assert X.shape == (600, 4) and Y.shape == (600, 2)
    assert names == ("right_wall", "left_wall", "centre", "heading", "turn_rate", "speed")
    assert np.isfinite(X).all() and (Y[:, 1] > 0).all()
    assert (Y[:, 0] > 0.5).any() and (Y[:, 0] < -0.5).any()  # it turns both ways
    X2, Y2, _ = record_demonstrations("hallway", seconds=60.0, seed=0, start_angles=(30.0, -30.0))
    assert np.array_equal(X, X2) and np.array_equal(Y, Y2)
    Xc, _Yc, names = record_demonstrations("circle", seconds=20.0, seed=0)
    assert Xc.shape == (200, 2) and names[:2] == ("obstacle_distance", "obstacle_heading")


@pytest.mark.parametrize("angle", [30.0, 60.0])
def test_memoryless_demonstrator_passes_and_turns_from_the_stimuli_alone(angle):
    demo = HallwayDemonstrator(seed=0, follow_through=False, near=0.55, front=1.3)
    result = run_episode(demo, make_env("hallway"), seed=0, options={"start_angle_deg": angle})
    assert result.success, result.reason
    # memoryless: the same stimuli give the same command (up to its noise)
    quiet = HallwayDemonstrator(seed=0, follow_through=False, near=0.55, noise=0.0)
    x = np.array([0.4, 1.2, 5.0, 0.3])
    assert quiet(x)[0] == quiet(x)[0] > 0  # near the right wall: turn left


@pytest.mark.parametrize("angle", [30.0, 60.0, -45.0])
def test_graded_demonstrator_passes_the_straight_hallway_turning_harder_nearer_a_wall(angle):
    demo = HallwayDemonstrator(seed=0, follow_through=False, graded=True, near=0.9, close=0.45,
                               align=0.75)
    env = make_env("hallway", turn_length=0.0)
    result = run_episode(demo, env, seed=0, options={"start_angle_deg": angle})
    assert result.success and result.reason == "passed the hallway", result.reason
    quiet = HallwayDemonstrator(seed=0, follow_through=False, graded=True, near=0.9, close=0.45,
                                noise=0.0)
    turns = [quiet(np.array([d, 1.6, 8.0, 0.0]))[0] for d in (1.0, 0.8, 0.6, 0.45, 0.3)]
    assert turns[0] == 0.0 and np.all(np.diff(turns) >= 0) and turns[-1] == quiet.turn_rate
    assert quiet(np.array([1.6, 0.6, 8.0, 0.0]))[0] < 0  # near the left wall: turn right
    aligned = HallwayDemonstrator(seed=0, follow_through=False, graded=True, align=0.5, noise=0.0)
    assert aligned(np.array([1.0, 1.0, 8.0, 0.4]))[0] == pytest.approx(-0.2)
    with pytest.raises(ValueError, match="close: expected less than near"):
        HallwayDemonstrator(graded=True, near=0.5, close=0.6)
