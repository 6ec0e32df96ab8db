"""run_episode with skills and policies; the zig-zag and sweep figures."""

import numpy as np
import pytest

from robot.envs import make_env
from robot.simulate import (
    command_variation,
    heading_reversals,
    lateral_sweep,
    run_episode,
    zigzag,
)
from robot.trajectory import Trajectory
from rulebase import SRU, Gaussian, Skill, Variable


def _trajectory(theta, step=0.1):
    n = len(theta)
    x = np.cumsum(np.full(n, step)) - step
    pose = np.column_stack([x, np.zeros(n), theta])
    return Trajectory(
        np.arange(n) * 0.1,
        pose,
        np.zeros((n, 1)),
        np.zeros((n - 1, 2)),
        ("a",),
        ("turn_rate", "speed"),
    )


def test_zigzag_counts_reversals_per_metre():
    t = np.arange(200) * 0.1
    wiggle = _trajectory(0.4 * np.sin(2 * np.pi * t / 4.0))  # extremes at t = 1, 3, ..., 19 s
    assert heading_reversals(wiggle) == 10
    assert zigzag(wiggle) == pytest.approx(10 / 19.9)
    straight = _trajectory(np.zeros(200) + 1e-3 * np.sin(t * 7))  # noise below the threshold
    assert zigzag(straight) == 0.0
    one_turn = _trajectory(np.linspace(0.0, -np.pi / 2, 200))
    assert zigzag(one_turn) == 0.0


def test_lateral_sweep_is_the_spread_across_the_direction_of_travel():
    x = np.linspace(0.0, 20.0, 401)
    n = x.size

    def path(xs, ys):
        return Trajectory(np.arange(n) * 0.1, np.column_stack([xs, ys, np.zeros(n)]),
                          np.zeros((n, 1)), np.zeros((n - 1, 2)), ("a",), ("turn_rate", "speed"))

    # a sweep of amplitude A has standard deviation A / sqrt(2); the same reversals, 10x smaller
    wide, narrow = (path(x, a * np.sin(2 * np.pi * x / 4.0)) for a in (0.7, 0.07))
    assert lateral_sweep(wide) == pytest.approx(0.7 / np.sqrt(2), rel=0.01)
    assert lateral_sweep(narrow) == pytest.approx(lateral_sweep(wide) / 10)
    assert lateral_sweep(path(x, np.full(n, 0.4))) == 0.0  # off centre, but straight
    # along y instead: measured across that axis
    along_y = path(0.7 * np.sin(2 * np.pi * x / 4.0), x)
    assert lateral_sweep(along_y, axis=np.pi / 2) == pytest.approx(lateral_sweep(wide))
    one = Trajectory(np.zeros(1), np.zeros((1, 3)), np.zeros((1, 1)), np.zeros((0, 2)), ("a",),
                     ("turn_rate", "speed"))
    assert lateral_sweep(one) == 0.0


def test_command_variation_is_the_commands_total_variation_per_metre():
    n = 201  # 200 steps of 0.1 m: 20 m of path
    x = np.linspace(0.0, 20.0, n)

    def run(turn):
        actions = np.column_stack([turn, np.full(n - 1, 0.5)])
        return Trajectory(np.arange(n) * 0.1, np.column_stack([x, np.zeros(n), np.zeros(n)]),
                          np.zeros((n, 1)), actions, ("a",), ("turn_rate", "speed"))

    flip = run(np.where(np.arange(n - 1) % 2 == 0, 0.2, -0.2))  # 199 jumps of 0.4 rad/s
    assert command_variation(flip) == pytest.approx(199 * 0.4 / 20.0)
    assert command_variation(flip, "turn_rate") == command_variation(flip)
    assert command_variation(flip, "speed") == 0.0
    ramp = run(np.linspace(-1.0, 1.0, n - 1))  # smooth: the variation is the range, 2 rad/s
    assert command_variation(ramp) == pytest.approx(2.0 / 20.0)
    assert command_variation(run(np.full(n - 1, 0.7))) == 0.0  # a steady turn does not zig-zag
    with pytest.raises(ValueError, match=r"expected a response among .* got 'heading'"):
        command_variation(flip, "heading")
    with pytest.raises(ValueError, match=r"expected a response column in \[0, 2\), but got 2"):
        command_variation(flip, 2)
    for bad in (1.0, True):
        with pytest.raises(TypeError, match="expected a response name or column index"):
            command_variation(flip, bad)
    one_step = Trajectory(np.arange(2) * 0.1, np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]]),
                          np.zeros((2, 1)), np.array([[0.3, 0.5]]), ("a",), ("turn_rate", "speed"))
    assert command_variation(one_step) == 0.0  # no change of command in one step


def _hallway_skill():
    right = Variable("right_wall", 0.0, 8.0, "m")
    left = Variable("left_wall", 0.0, 8.0, "m")
    heading = Variable("heading", -np.pi, np.pi, "rad")
    turn = Variable("turn_rate", -1.5, 1.5, "rad/s")
    srus = (
        SRU(
            (Gaussian(0.5, 0.4), Gaussian(1.5, 1.0), Gaussian(0.0, 1.0)),
            (Gaussian(0.8, 0.2),),
            "near_right",
        ),
        SRU(
            (Gaussian(1.5, 1.0), Gaussian(0.5, 0.4), Gaussian(0.0, 1.0)),
            (Gaussian(-0.8, 0.2),),
            "near_left",
        ),
        SRU(
            (Gaussian(1.0, 0.5), Gaussian(1.0, 0.5), Gaussian(0.5, 0.4)),
            (Gaussian(-0.8, 0.2),),
            "turned_left",
        ),
        SRU(
            (Gaussian(1.0, 0.5), Gaussian(1.0, 0.5), Gaussian(-0.5, 0.4)),
            (Gaussian(0.8, 0.2),),
            "turned_right",
        ),
    )
    return Skill("wall_avoid", (right, left, heading), (turn,), srus)


def test_a_skill_runs_as_a_controller_with_columns_by_name():
    skill = _hallway_skill()
    for task in ("hallway", "hallway-obstacle"):
        env = make_env(task)
        r = run_episode(skill, env, seed=0, options={"start_angle_deg": 30}, max_steps=100)
        tr = r.trajectory
        assert r.steps == 100 and not r.failure
        assert np.allclose(tr.actions[:, 1], 0.4)  # speed from env.default_action
        expected = skill.act(tr.stimuli[:-1][:, [0, 1, 3]])[:, 0]
        assert np.allclose(tr.actions[:, 0], np.clip(expected, -1.5, 1.5))


def test_a_skill_without_the_stimuli_is_refused():
    with pytest.raises(ValueError, match="not observed"):
        run_episode(_hallway_skill(), make_env("circle"), seed=0)


# ---------------------------------------------------------------- the episode's wrappers
def test_registrations_carry_the_steps_of_the_default_time_limits():
    import gymnasium
    from gymnasium.wrappers import TimeLimit

    from robot._registry import ENV_IDS, MAX_EPISODE_STEPS
    from robot.wrappers import time_limited

    for env_id in ENV_IDS:
        env = gymnasium.make(env_id)
        assert env.spec.max_episode_steps == MAX_EPISODE_STEPS[env_id]
        assert env.unwrapped.max_episode_steps == MAX_EPISODE_STEPS[env_id]
        assert time_limited(env) is env  # already time-limited by gymnasium.make
    raw = make_env("circle", laps=2)
    limited = time_limited(raw)
    assert isinstance(limited, TimeLimit) and limited._max_episode_steps == 1800


@pytest.mark.parametrize("seconds, steps", [(0.5, 5), (1.25, 13), (3.0, 30)])
def test_the_time_limit_wrapper_ends_where_the_environment_does(seconds, steps):
    from robot.wrappers import time_limited

    raw = make_env("hallway", time_limit=seconds)
    assert raw.max_episode_steps == steps
    env = time_limited(make_env("hallway", time_limit=seconds))
    for e in (raw, env):
        e.reset(seed=0, options={"start_angle_deg": 0})
        n, done = 0, False
        while not done:
            _, _, term, trunc, info = e.step([0.0, 0.2])
            n, done = n + 1, term or trunc
        assert (n, term, trunc, info["reason"]) == (steps, False, True, "time limit")
    r = run_episode(lambda obs: np.array([0.0, 0.2]), make_env("hallway", time_limit=seconds))
    assert (r.steps, r.reason) == (steps, "time limit")


def test_record_trajectory_records_the_clipped_commands():
    from robot.wrappers import RecordTrajectory

    env = RecordTrajectory(make_env("hallway"))
    env.reset(seed=1, options={"start_angle_deg": 10})
    for a in ([5.0, 3.0], [-0.2, 0.1], [-9.0, -1.0]):
        env.step(a)
    tr, own = env.trajectory, env.unwrapped.trajectory
    lo, hi = env.action_space.low, env.action_space.high
    assert tr.n_steps == 3 and tr.actions[0].tolist() == [float(hi[0]), float(hi[1])]
    assert tr.actions[2].tolist() == [float(lo[0]), float(lo[1])]
    for name in ("t", "pose", "stimuli", "actions"):
        assert np.array_equal(getattr(tr, name), getattr(own, name))
    env.reset(seed=1)
    assert env.trajectory.n_steps == 0


def test_mcap_recorder_logs_the_episode_and_its_end_once(tmp_path):
    from robot.mcap_log import McapLogger, summarise
    from robot.wrappers import McapRecorder

    with McapLogger(tmp_path / "r.mcap") as log:
        env = McapRecorder(make_env("hallway", time_limit=0.3), log)
        env.reset(seed=0, options={"start_angle_deg": 0})
        done = False
        while not done:
            _, _, term, trunc, info = env.step([0.0, 0.2])
            done = term or trunc
        env.end_episode(info, "again")  # already ended by the truncating step
    counts = summarise(tmp_path / "r.mcap").channel_counts
    assert counts["/events"] == 2 and counts["/responses"] == 3 and "/sru_firing" not in counts
    with pytest.raises(ValueError, match="columns"):
        McapRecorder(make_env("hallway"), None, skill=object())
