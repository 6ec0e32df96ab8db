"""The vector environment: each robot's episode bit-identical to the single environment's."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import robot  # noqa: F401  (registers the ids)
from robot.envs import make_env
from robot.pioneer import Simulator
from robot.vector_env import HallwayPassVectorEnv, RobotVectorEnv

IDS = [
    "fuzzy_skills/HallwayPass-v0",
    "fuzzy_skills/CircleTravel-v0",
    "fuzzy_skills/EllipseTravel-v0",
    "fuzzy_skills/HallwayObstacle-v0",
]


def _actions(n_envs: int, steps: int, seed: int) -> np.ndarray:
    """Seeded commands: slow drifts with random turns, so that robots collide, leave, run on."""
    rng = np.random.default_rng(seed)
    turn = np.cumsum(rng.normal(0.0, 0.4, (steps, n_envs)), axis=0).clip(-1.5, 1.5)
    speed = rng.uniform(0.1, 1.2, (steps, n_envs))
    return np.stack([turn, speed], axis=2)


def _same_info(single: dict, vec: dict, i: int) -> None:
    for key in ("success", "failure", "reason", "time", "progress"):
        assert vec["_" + key][i]
        assert vec[key][i] == single[key], key
    assert tuple(vec["pose"][i]) == single["pose"]


@pytest.mark.parametrize("env_id", IDS)
def test_each_robot_bit_identical_to_the_single_env(env_id: str) -> None:
    n, steps, limit = 5, 120, 70
    vec = gymnasium.make_vec(
        env_id, num_envs=n, vectorization_mode="vector_entry_point", max_episode_steps=limit
    )
    assert isinstance(vec, RobotVectorEnv)
    assert vec.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    singles = [gymnasium.make(env_id, max_episode_steps=limit) for _ in range(n)]
    # robot 0 starts from the seeded generator, the others from their own options
    if "Hallway" in env_id:
        per = [None] + [{"start_angle_deg": a, "start_y": y}
                        for a, y in ((40, 0.3), (-30, -0.4), (5, 0.0), (70, 0.2))]
    else:
        per = [None] + [{"start_angle_deg": a, "start_polar_deg": p}
                        for a, p in ((10, 0), (-15, 120), (0, -150), (25, 45))]
    obs, info = vec.reset(seed=11, options={"env_options": per})
    assert obs.shape == (n, len(vec.stimuli)) and obs.dtype == np.float32
    done = [False] * n
    for i, env in enumerate(singles):
        o, inf = env.reset(seed=11 + i, options=per[i])
        assert np.array_equal(o, obs[i])
        _same_info(inf, info, i)
    ends = 0
    for a in _actions(n, steps, seed=3):
        obs, rew, term, trunc, info = vec.step(a)
        for i, env in enumerate(singles):
            if done[i]:  # NEXT_STEP: this step resets the robot, its action ignored
                o, inf = env.reset()
                r, te, tr = 0.0, False, False
            else:
                o, r, te, tr, inf = env.step(a[i])
            assert np.array_equal(o, obs[i]), (i, o, obs[i])
            assert (r, te, tr) == (rew[i], term[i], trunc[i])
            _same_info(inf, info, i)
            done[i] = te or tr
            ends += te or tr
    assert ends >= n  # the comparison went through ends of episodes and resets
    # the record of each robot is the single environment's
    for i, env in enumerate(singles):
        t_s, t_v = env.unwrapped.trajectory, vec.envs[i].trajectory
        assert np.array_equal(t_s.pose, t_v.pose)


def test_same_step_autoreset_gives_final_obs_and_resets() -> None:
    vec = HallwayPassVectorEnv(num_envs=3, autoreset_mode="SameStep", max_episode_steps=5)
    single = gymnasium.make("fuzzy_skills/HallwayPass-v0", max_episode_steps=5)
    vec.reset(seed=0)
    single.reset(seed=2)
    a = np.tile([0.0, 0.4], (3, 1))
    for _ in range(5):
        obs, _r, _te, trunc, info = vec.step(a)
        o, *_ = single.step(a[2])
    assert trunc.all() and info["_final_obs"].all()
    assert np.array_equal(info["final_obs"][2], o)
    o_reset, _ = single.reset()
    assert np.array_equal(obs[2], o_reset)  # reset in the same step, generator continued


def test_disabled_autoreset_needs_an_explicit_reset() -> None:
    vec = HallwayPassVectorEnv(num_envs=2, autoreset_mode=AutoresetMode.DISABLED,
                               max_episode_steps=2)
    vec.reset(seed=0)
    a = np.tile([0.0, 0.4], (2, 1))
    vec.step(a)
    _, _, _, trunc, _ = vec.step(a)
    assert trunc.all()
    with pytest.raises(ValueError, match="reset_mask"):
        vec.step(a)
    _, info = vec.reset(seed=[5, None], options={"reset_mask": np.array([True, False])})
    assert info["_success"].tolist() == [True, False]
    with pytest.raises(ValueError, match="robots \\[1\\]"):
        vec.step(a)


def test_bad_input_is_refused_with_what_was_expected() -> None:
    with pytest.raises(ValueError, match="num_envs: expected an int >= 1"):
        HallwayPassVectorEnv(num_envs=0)
    with pytest.raises(ValueError, match="autoreset_mode: expected one of"):
        HallwayPassVectorEnv(num_envs=1, autoreset_mode="sometimes")
    vec = HallwayPassVectorEnv(num_envs=2)
    with pytest.raises(ValueError, match="reset first"):
        vec.step(np.zeros((2, 2)))
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="expected 2 rows"):
        vec.step(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="non-finite"):
        vec.step(np.array([[0.0, np.nan], [0.0, 0.1]]))
    with pytest.raises(ValueError, match="env_options: expected 2"):
        vec.reset(options={"env_options": [None]})
    with pytest.raises(ValueError, match="expected keys among"):
        vec.reset(options={"start_velocity": 1.0})


def test_batch_scan_rows_equal_single_scans_in_every_world() -> None:
    rng = np.random.default_rng(7)
    for task in ("hallway", "circle", "ellipse", "hallway-obstacle"):
        env = make_env(task)
        poses = env.world.sample_free_poses(60, rng)
        caster = env.caster
        many = caster.cast_many(poses[:, 0], poses[:, 1], poses[:, 2])
        for i, (x, y, th) in enumerate(poses):
            assert np.array_equal(many[i], caster.cast(x, y, th)), (task, i)


class _PublicApiSimulator(Simulator):
    """The simulator through pymunk's public properties and methods only."""

    def _build(self) -> None:
        super()._build()
        self._cp = None


@pytest.mark.parametrize("task", ["hallway", "ellipse"])
def test_the_simulators_c_calls_move_the_robot_as_pymunks_api(task: str) -> None:
    world = make_env(task).world
    fast, ref = Simulator(world), _PublicApiSimulator(world)
    assert fast._cp is not None and ref._cp is None
    rng = np.random.default_rng(3)
    poses = world.sample_free_poses(12, rng)
    hits = substeps = 0
    for x, y, th in poses:
        try:
            fast.reset(x, y, th)
        except ValueError:  # the body overlaps a wall there
            continue
        ref.reset(x, y, th)
        for _ in range(80):  # long enough to reach a wall, touch it and turn away
            w, v = rng.normal(0.0, 1.0), rng.uniform(0.3, 1.2)
            hit = fast.step(w, v)
            assert hit == ref.step(w, v)
            assert fast.pose == ref.pose and (fast.v, fast.omega) == (ref.v, ref.omega)
            assert fast._n_last == ref._n_last and fast._contacts == ref._contacts
            hits += hit
            substeps += fast._n_last > 1
    assert hits >= 2 and substeps >= 20  # contacts and substeps near walls were exercised


def test_the_simulators_limit_chooses_as_min_and_max() -> None:
    sim = Simulator(make_env("hallway").world)
    s, dt = sim.spec, sim.dt
    values = [0.0, -0.0, 1.5, -1.5, 1.2, -1.2, 0.15, -0.6, 0.6, 2.0, -3.0, 1e-300]
    for held_v, held_w in [(0.0, 0.0), (-0.0, -0.0), (1.2, -1.5), (0.1, 0.6), (0.5, -0.2)]:
        sim.v, sim.omega = held_v, held_w
        for turn in values:
            for speed in values:
                v = min(max(speed, s.min_speed), s.max_speed)
                w = min(max(turn, -s.max_turn_rate), s.max_turn_rate)
                v = min(max(v, held_v - s.max_accel * dt), held_v + s.max_accel * dt)
                w = min(max(w, held_w - s.max_turn_accel * dt), held_w + s.max_turn_accel * dt)
                got = sim.limit(turn, speed)
                assert got == (w, v)
                assert [math.copysign(1.0, g) for g in got] == [
                    math.copysign(1.0, w), math.copysign(1.0, v)]


@pytest.mark.parametrize("task", ["hallway", "circle", "obstacle"])
def test_rows_of_existing_envs_step_as_their_single_envs(task: str) -> None:
    """from_envs over existing environments, robots reset and stepped a few at a time
    (reset_rows, step_rows), each as its own twin stepped alone, records included."""
    n, limit = 4, 40
    twins = [gymnasium.make(IDS[["hallway", "circle", "ellipse", "obstacle"].index(task)],
                            max_episode_steps=limit) for _ in range(n)]
    vec = RobotVectorEnv.from_envs([make_env(task) for _ in range(n)], max_episode_steps=limit)
    assert type(vec).env_class is type(twins[0].unwrapped) and vec.num_envs == n
    opts = [{"start_angle_deg": a} for a in (0, 20, -25, 40)]
    acts = _actions(n, 150, seed=5).astype(np.float32)  # as refine sends them
    running = [False] * n
    ends = 0
    rng = np.random.default_rng(2)
    for t in range(150):
        due = [i for i in range(n) if not running[i]]
        if due:
            obs, infos = vec.reset_rows(due, [100 * t + i for i in due], [opts[i] for i in due])
            for k, i in enumerate(due):
                o, inf = twins[i].reset(seed=100 * t + i, options=opts[i])
                assert np.array_equal(o, obs[k]) and inf == infos[k]
                running[i] = True
        rows = sorted(rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False).tolist())
        obs, rew, term, trunc, infos = vec.step_rows(rows, acts[t, rows])
        for k, i in enumerate(rows):
            o, r, te, tr, inf = twins[i].step(acts[t, i])
            assert np.array_equal(o, obs[k])
            assert (r, te, tr, inf) == (rew[k], term[k], trunc[k], infos[k])
            if te or tr:
                running[i] = False
                ends += 1
    assert ends >= n
    for i in range(n):
        assert np.array_equal(twins[i].unwrapped.trajectory.pose, vec.envs[i].trajectory.pose)


def test_from_envs_and_rows_refuse_what_does_not_fit() -> None:
    with pytest.raises(ValueError, match="at least one"):
        RobotVectorEnv.from_envs([])
    with pytest.raises(ValueError, match="every environment of class HallwayPassEnv"):
        RobotVectorEnv.from_envs([make_env("hallway"), make_env("circle")])
    with pytest.raises(ValueError, match=r"differs from envs\[0\] in \['time_limit'\]"):
        RobotVectorEnv.from_envs([make_env("hallway"), make_env("hallway", time_limit=5.0)])
    with pytest.raises(ValueError, match="expected HallwayPassEnv environments"):
        HallwayPassVectorEnv.from_envs([make_env("circle")])
    e = make_env("hallway")
    with pytest.raises(ValueError, match="distinct"):
        RobotVectorEnv.from_envs([e, e])
    vec = RobotVectorEnv.from_envs([make_env("hallway"), make_env("hallway")])
    with pytest.raises(ValueError, match="reset and running"):
        vec.step_rows([0], [[0.0, 0.3]])
    with pytest.raises(ValueError, match="distinct increasing"):
        vec.reset_rows([1, 0], [0, 1], [None, None])
    vec.reset_rows([0, 1], [0, 1], [None, None])
    with pytest.raises(ValueError, match="1 rows of 2 finite numbers"):
        vec.step_rows([1], [[0.0, math.nan]])


@pytest.mark.parametrize("env_id", IDS)
def test_each_task_class_names_the_vector_entry_point_its_id_registers(env_id):
    """``vector_entry_point`` is read from robot._registry (one string per id), also by a
    subclass that does not register an id of its own."""
    from gymnasium.envs.registration import load_env_creator

    from robot._registry import ENV_IDS, VECTOR_ENTRY_POINTS

    cls = load_env_creator(ENV_IDS[env_id])
    assert cls.vector_entry_point == VECTOR_ENTRY_POINTS[env_id]
    assert gymnasium.spec(env_id).vector_entry_point == cls.vector_entry_point
    sub = type("Sub", (cls,), {})
    assert sub.vector_entry_point == VECTOR_ENTRY_POINTS[env_id]
    assert sub().vector_entry_point == VECTOR_ENTRY_POINTS[env_id]
    assert type(cls.lockstep([cls(), cls()])).__name__ == VECTOR_ENTRY_POINTS[env_id].split(":")[1]


def test_a_class_outside_the_registry_has_no_vector_entry_point():
    from robot.envs import RobotEnv

    assert RobotEnv.vector_entry_point is None
