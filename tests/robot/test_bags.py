"""ROS bags: runs written as bags, demonstrations read back, bad recordings refused."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")

from robot.bags import (
    BagError,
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
    assert main(["simulate", str(rules), "--seconds", "3", "--rosbag", str(bag)]) in (0, 1)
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


# ------------------------------------------------------------ bad recordings
def _bag(path: Path, scans=(), cmds=(), odoms=(), cmd_type="geometry_msgs/msg/Twist",
         scan_type="sensor_msgs/msg/LaserScan", scan_ranges=None):
    """A ROS 2 MCAP bag of scans (times s), commands and odometry written by rosbags."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    ns = lambda t: round(t * 1e9)  # noqa: E731
    hdr = lambda t, f: T["std_msgs/msg/Header"](  # noqa: E731
        stamp=T["builtin_interfaces/msg/Time"](sec=ns(t) // 10**9, nanosec=ns(t) % 10**9),
        frame_id=f)
    vec = lambda x, y, z: T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)  # noqa: E731
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        cs = w.add_connection("/scan", scan_type, typestore=ts)
        cc = w.add_connection("/cmd_vel", cmd_type, typestore=ts)
        co = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ts)
        for i, t in enumerate(scans):
            r = np.full(181, 1.0, np.float32) if scan_ranges is None else scan_ranges(i)
            if scan_type == "sensor_msgs/msg/LaserScan":
                m = T[scan_type](header=hdr(t, "laser"), angle_min=-math.pi / 2,
                                 angle_max=math.pi / 2, angle_increment=math.pi / 180,
                                 time_increment=0.0, scan_time=0.1, range_min=0.0,
                                 range_max=8.0, ranges=r, intensities=np.empty(0, np.float32))
            else:
                m = T[scan_type](linear=vec(0.3, 0, 0), angular=vec(0, 0, 0))
            w.write(cs, ns(t), ts.serialize_cdr(m, scan_type))
        for t in cmds:
            tw = T["geometry_msgs/msg/Twist"](linear=vec(0.3, 0, 0), angular=vec(0, 0, 0.1))
            m = tw if cmd_type.endswith("Twist") else T[cmd_type](header=hdr(t, "base"),
                                                                  twist=tw)
            w.write(cc, ns(t), ts.serialize_cdr(m, cmd_type))
        for i, t in enumerate(odoms):  # received in order, whatever the header stamps say
            P = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=0, y=0, z=0),
                                            orientation=T["geometry_msgs/msg/Quaternion"](
                                                x=0, y=0, z=0, w=1))
            tw = T["geometry_msgs/msg/Twist"](linear=vec(0, 0, 0), angular=vec(0, 0, 0))
            m = T["nav_msgs/msg/Odometry"](
                header=hdr(t, "odom"), child_frame_id="base_link",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=P, covariance=np.zeros(36)),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=tw,
                                                                 covariance=np.zeros(36)))
            w.write(co, ns(1.0 + 0.1 * i) + 1000, ts.serialize_cdr(m, "nav_msgs/msg/Odometry"))
    return path


T10 = [1.0 + 0.1 * k for k in range(20)]


def test_a_good_synthetic_bag_with_twist_stamped_reads(tmp_path):
    bag = _bag(tmp_path / "b", T10, [t + 0.03 for t in T10], T10,
               cmd_type="geometry_msgs/msg/TwistStamped")
    d = demonstrations_from_bag(bag)
    # the grid starts when every topic has published (the first command, 1.03 s)
    assert d.X.shape == (19, 4) and np.allclose(d.Y, [0.1, 0.3])
    np.testing.assert_allclose(d.times[:2], [0.03, 0.13], atol=1e-9)
    np.testing.assert_allclose(d.X[0], [1.0, 1.0, 1.0, 0.0])


def test_an_empty_bag(tmp_path):
    with pytest.raises(BagError, match="expected messages, but the bag is empty"):
        demonstrations_from_bag(_bag(tmp_path / "b"))


def test_a_missing_topic(tmp_path):
    bag = _bag(tmp_path / "b", T10, T10, T10)
    with pytest.raises(BagError, match=r"--cmd /teleop: expected a topic of the bag, but it has "
                                       r"no topic of that name; its topics: /cmd_vel"):
        demonstrations_from_bag(bag, cmd="/teleop")


def test_a_topic_without_messages(tmp_path):
    bag = _bag(tmp_path / "b", T10, (), T10)
    with pytest.raises(BagError, match=r"--cmd /cmd_vel: expected messages, but the topic has "
                                       r"none"):
        demonstrations_from_bag(bag)


def test_a_wrong_message_type(tmp_path):
    bag = _bag(tmp_path / "b", T10, T10, T10, scan_type="geometry_msgs/msg/Twist")
    with pytest.raises(BagError, match=r"--scan /scan: expected messages of type "
                                       r"sensor_msgs/msg/LaserScan, but the topic holds "
                                       r"geometry_msgs/msg/Twist"):
        demonstrations_from_bag(bag)


def test_unsorted_and_duplicate_stamps(tmp_path):
    # header stamps (the bag's receive times stay in order): message 5 stamped back in time
    odd = [*T10[:5], T10[3], *T10[6:]]
    bag = _bag(tmp_path / "a", T10, T10, odd)
    with pytest.raises(BagError, match=r"--odom /odom: expected strictly increasing time "
                                       r"stamps, but message 5 at 0.300 s has a stamp before "
                                       r"that of message 4 \(0.400 s\)"):
        demonstrations_from_bag(bag)
    dup = [*T10[:5], T10[4], *T10[6:]]
    bag = _bag(tmp_path / "b", T10, T10, dup)
    with pytest.raises(BagError, match=r"message 5 at 0.400 s has the same stamp as message 4"):
        demonstrations_from_bag(bag)


def test_gaps_are_dropped_and_reported_or_refused(tmp_path):
    scans = [t for t in T10 if not 1.5 < t < 2.0]  # /scan silent from 1.5 s to 2.0 s
    bag = _bag(tmp_path / "b", scans, T10, T10)
    d = demonstrations_from_bag(bag)
    assert [str(g) for g in d.gaps] == ["/scan silent from 0.500 s to 1.000 s"]
    np.testing.assert_allclose(d.times, [0.0, 0.1, 0.2, 0.3, 0.4, 0.5] +
                               [1.0 + 0.1 * k for k in range(10)], atol=1e-9)
    with pytest.raises(BagError, match=r"/scan: expected no gap longer than 0.25 s, but it is "
                                       r"silent from 0.500 s to 1.000 s"):
        demonstrations_from_bag(bag, allow_gaps=False)
    assert main(["demo-from-bag", str(bag), "-o", str(tmp_path / "d.csv")]) == 0


def test_nan_and_inf_ranges_are_no_returns(tmp_path):
    def ranges(i):
        r = np.full(181, 1.0, np.float32)
        r[:90] = np.nan  # the whole right side: no return
        r[90] = np.inf
        r[91:] = -np.inf
        return r
    bag = _bag(tmp_path / "b", T10, T10, T10, scan_ranges=ranges)
    d = demonstrations_from_bag(bag)
    np.testing.assert_array_equal(d.X[:, :3], 8.0)


def test_a_scan_too_narrow_for_the_task(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    T = ts.types
    path = tmp_path / "narrow"
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=ts)
        w.add_connection("/cmd_vel", "geometry_msgs/msg/Twist", typestore=ts)
        m = T["sensor_msgs/msg/LaserScan"](
            header=T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](
                sec=2, nanosec=0), frame_id="laser"),
            angle_min=-1.0, angle_max=1.0, angle_increment=0.01, time_increment=0.0,
            scan_time=0.1, range_min=0.0, range_max=8.0, ranges=np.ones(201, np.float32),
            intensities=np.empty(0, np.float32))
        w.write(c, 2 * 10**9, ts.serialize_cdr(m, "sensor_msgs/msg/LaserScan"))
    with pytest.raises(BagError, match=r"--scan /scan at 0.000 s: expected beams covering -90.0 "
                                       r"to 90.0 degrees"):
        read_recording(path, odom=None)


def test_not_a_bag(tmp_path):
    (tmp_path / "x.csv").write_text("a,b\n")
    with pytest.raises(BagError, match="expected a ROS 1 bag"):
        demonstrations_from_bag(tmp_path / "x.csv")
    (tmp_path / "d").mkdir()
    with pytest.raises(BagError, match=r"metadata\.yaml"):
        demonstrations_from_bag(tmp_path / "d")


@pytest.mark.slow
def test_a_lidar_of_another_resolution_with_twist_stamped_learns_a_skill_that_passes(tmp_path):
    """360 beams over 270 degrees, 0-30 m, TwistStamped commands: the skill passes."""
    from robot.demonstrators import HallwayDemonstrator
    from robot.envs import make_env
    from robot.experiments.stages import GRADED_RULE, HALLWAY_WORLD
    from robot.laser import LaserSpec, RayCaster
    from robot.simulate import run_episode

    # 719 beams over 270 degrees, every second one kept: 360 beams, 270/359 degrees apart
    spec = LaserSpec(n_beams=719, fov=math.radians(270.0), max_range=30.0)
    rng = np.random.default_rng(5)
    casters: dict[int, RayCaster] = {}

    def lidar(env):
        rc = casters.setdefault(id(env.world), RayCaster(env.world, spec))
        r = rc.cast(*env.sim.pose)[::2]
        r = np.where(r < 30.0, r + rng.normal(0.0, 0.01, r.size), np.inf)  # no return: inf
        inc = spec.fov / (spec.n_beams - 1) * 2
        return r, -0.5 * spec.fov, inc, 0.05, 30.0

    bag = tmp_path / "lidar"
    with RosbagLogger(bag, twist_stamped=True, scanner=lidar) as log:
        record_demonstrations("hallway", seconds=90, seed=0, env_kwargs=dict(HALLWAY_WORLD),
                              demonstrator=HallwayDemonstrator(0, **GRADED_RULE), logger=log)
    rec = read_recording(bag)
    assert rec.scan.shape[1] == 181
    d = demonstrations_from_bag(bag)
    learner = SkillLearner(random_state=0, progress=False, epochs=40)
    learner.fit(d.X, d.Y, stimuli=list(HALLWAY_STIMULI),
                responses=list(responses_for(PioneerSpec())))
    env = make_env("hallway", **HALLWAY_WORLD)
    results = [run_episode(learner.skill_, env, seed=1, options={"start_angle_deg": a})
               for a in (0.0, 30.0)]
    assert all(r.success for r in results), [r.reason for r in results]
