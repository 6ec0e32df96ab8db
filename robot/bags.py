"""ROS bags: runs written as ROS 2 bags, demonstrations read from ROS 1 and ROS 2 bags.

Reading and writing go through `rosbags <https://gitlab.com/ternaris/rosbags>`_ (pure
Python, its own type stores; no ROS installation), an optional extra imported only when a
bag is read or written: ``pip install -e ".[ros]"``.

Writing (:class:`RosbagLogger`, the logger hooks of :func:`robot.simulate.run_episode`
and :func:`robot.demonstrators.record_demonstrations`): a ROS 2 bag folder (MCAP storage
and its ``metadata.yaml``; or sqlite3), or a ROS 1 ``.bag`` file, of standard messages:

=============  ===============================  ==========================================
topic          type                             content
=============  ===============================  ==========================================
/scan          sensor_msgs/msg/LaserScan        the laser's scan, frame ``laser``
/cmd_vel       geometry_msgs/msg/Twist          the command (``linear.x`` speed, ``angular.z``
               (or TwistStamped)                turn rate), stamped with the time of the
                                                scan it was computed from
/odom          nav_msgs/msg/Odometry            the pose as the robot perceives it (its
                                                heading with the task's heading noise),
                                                frame ``odom``, child ``base_link``
/tf            tf2_msgs/msg/TFMessage           ``odom -> base_link``, as /odom
/tf_static     tf2_msgs/msg/TFMessage           ``base_link -> laser`` (the laser's mount)
=============  ===============================  ==========================================

Episodes are laid end to end, 1 s apart (a gap, which the reader drops).  An episode is
written when it ends (:meth:`RosbagLogger.end_episode`); one that is started and never
ended (a demonstration dropped for failing) is left out.  The bag is written into a
temporary sibling and renamed into place when the logger closes normally: it is written
whole or not at all.

Reading (:func:`read_recording`, :func:`resample`, :func:`demonstrations_from_bag`):

- time stamps are the messages' ``header.stamp`` (the bag's receive time for
  ``geometry_msgs/msg/Twist``, which has no header, and for a stamp of zero); each topic's
  must increase strictly;
- **resampling rule**: samples are taken at the task's rate (10 Hz) on a grid that starts
  at the first time every topic has published.  A sample holds each topic's last message
  at or before the sample time; the command is the one in effect over the sample's period:
  the last command stamped before the next sample time.  A topic silent for longer than
  ``max_age`` (default 0.25 s) is a gap: the span from its last message before the silence
  to its first after it is dropped (:class:`Gap`), and the grid starts anew after it.  The
  grid ends at the last time every topic has published;
- scans of any angular range and resolution are mapped onto the task's beams by
  :func:`robot.scans.task_ranges` (NaN, infinite and out-of-range values are the laser's
  no-return, read as the task's maximum range);
- stimuli by the simulation's own functions (:func:`robot.laser.hallway_stimuli`,
  :func:`robot.envs.as_observation`), with the heading relative to the hallway from the
  odometry and a given hallway direction, or from the scan's wall lines
  (:func:`robot.scans.wall_heading`); responses from the command, clipped to the task's
  response ranges.

Every bad recording raises :class:`BagError` (a :class:`~rulebase.errors.FormatError`)
naming the topic and the time (seconds after the bag's first message).
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rulebase.errors import FormatError
from rulebase.types import FloatArray

__all__ = [
    "INSTALL_HINT",
    "STORAGES",
    "BagDemonstrations",
    "BagError",
    "Gap",
    "Recording",
    "RosbagLogger",
    "Samples",
    "check_bag_output",
    "demonstrations_from_bag",
    "read_recording",
    "resample",
]

INSTALL_HINT = 'pip install -e ".[ros]"'
#: Bag formats :class:`RosbagLogger` writes: ROS 2 folders (MCAP, sqlite3) and ROS 1 files.
STORAGES = ("mcap", "sqlite3", "ros1")
TASK_RATE = 10.0
SCAN = "sensor_msgs/msg/LaserScan"
TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
ODOMETRY = "nav_msgs/msg/Odometry"
TF = "tf2_msgs/msg/TFMessage"
_NS = 1_000_000_000


class BagError(FormatError):
    """A recording that cannot give demonstrations (names the topic and the time)."""


def _rosbags() -> Any:
    try:
        import rosbags
    except ImportError as exc:
        raise ImportError(
            f"reading and writing ROS bags needs the optional extra rosbags ({exc}); install "
            f"it with: {INSTALL_HINT}", name="rosbags"
        ) from None
    import rosbags.highlevel
    import rosbags.rosbag1
    import rosbags.rosbag2
    import rosbags.typesys

    return rosbags


#: ROS 1 Noetic's tf2_msgs/TFMessage (rosbags' ROS 1 type store does not hold it).
_TF_MSG = "geometry_msgs/TransformStamped[] transforms\n"


def _typestore(ros1: bool) -> Any:
    """rosbags' type store of ROS 2 Humble, or of ROS 1 Noetic with tf2_msgs/TFMessage."""
    _rosbags()
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    if not ros1:
        return get_typestore(Stores.ROS2_HUMBLE)
    store = get_typestore(Stores.ROS1_NOETIC)
    if TF not in store.types:
        store.register(get_types_from_msg(_TF_MSG, TF))
    return store


# ------------------------------------------------------------------ writing
def check_bag_output(path: str | os.PathLike[str], storage: str = "mcap",
                     what: str = "--rosbag") -> Path:
    """Check, before any work, that a bag can be written at ``path``; return it as a Path.

    A ROS 2 bag is a folder and a ROS 1 bag a ``.bag`` file; either must not exist yet
    (a bag is never merged into or over an existing one), in an existing writable folder.

    Raises
    ------
    ValueError, FileNotFoundError, PermissionError
    """
    if storage not in STORAGES:
        raise ValueError(f"{what} storage: expected one of {list(STORAGES)}, but got {storage!r}")
    p = Path(os.fspath(path))
    if not p.name or p.name in (".", ".."):
        raise ValueError(f"{what}: expected the name of a new bag, but got {str(p)!r}")
    if storage == "ros1" and p.suffix.lower() != ".bag":
        raise ValueError(f"{what}: expected a ROS 1 bag name ending in .bag, but got {str(p)!r}")
    if storage != "ros1" and p.suffix.lower() == ".bag":
        raise ValueError(f"{what}: expected a folder name for a ROS 2 bag (a .bag is ROS 1's), "
                         f"but got {str(p)!r}")
    if p.exists() or p.is_symlink():
        raise ValueError(f"{what}: expected a bag {'file' if storage == 'ros1' else 'folder'} "
                         f"that does not exist yet, but {str(p)!r} exists")
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"{what}: expected an existing folder for {str(p)!r}, but "
                                f"{str(folder)!r} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise PermissionError(f"{what}: expected a writable folder, but {str(folder)!r} is not")
    return p


def _quat(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


def _yaw(x: float, y: float, z: float, w: float) -> float:
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


#: A scanner gives, for the environment's current state, the scan to record:
#: ``(ranges, angle_min, angle_increment, range_min, range_max)``.
Scanner = Callable[[Any], tuple[FloatArray, float, float, float, float]]


def task_scanner(env: Any) -> tuple[FloatArray, float, float, float, float]:
    """The scan the task observes: its laser's last ranges (:attr:`RobotEnv.ranges`)."""
    spec = env.caster.spec
    inc = spec.fov / (spec.n_beams - 1)
    return np.asarray(env.ranges), -0.5 * spec.fov, inc, 0.0, spec.max_range


class RosbagLogger:
    """A context manager writing runs as a ROS bag (see the module's docstring for topics).

    Parameters
    ----------
    path : str or Path
        The bag: a folder (ROS 2) or a ``.bag`` file (ROS 1) that does not exist yet.
    storage : {"mcap", "sqlite3", "ros1"}
    twist_stamped : bool
        Commands as ``geometry_msgs/msg/TwistStamped`` instead of ``Twist``.
    scanner : callable, optional
        ``scanner(env) -> (ranges, angle_min, angle_increment, range_min, range_max)``: the
        laser to record (default :func:`task_scanner`, the task's own scan).
    start_time : float
        Bag time (s) of the first episode's start.
    topics : dict, optional
        Topic names by role (``scan``, ``cmd``, ``odom``, ``tf``, ``tf_static``).

    Attributes
    ----------
    path : Path
    message_count : int
        Messages written so far (ended episodes).
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        storage: str = "mcap",
        twist_stamped: bool = False,
        scanner: Scanner | None = None,
        start_time: float = 1.0,
        topics: dict[str, str] | None = None,
    ) -> None:
        self.path = check_bag_output(path, storage, what="rosbag")
        rb = _rosbags()
        self.storage = storage
        self._ros1 = storage == "ros1"
        self._ts = _typestore(self._ros1)
        self._twist_stamped = bool(twist_stamped)
        self._scanner = scanner or task_scanner
        self.topics = {"scan": "/scan", "cmd": "/cmd_vel", "odom": "/odom", "tf": "/tf",
                       "tf_static": "/tf_static", **(topics or {})}
        self._tmpdir = Path(tempfile.mkdtemp(prefix=f".{self.path.name}.", suffix=".tmp",
                                             dir=self.path.parent if str(self.path.parent)
                                             else "."))
        self._tmp = self._tmpdir / self.path.name
        try:
            if self._ros1:
                self._writer = rb.rosbag1.Writer(self._tmp)
            else:
                plugin = (rb.rosbag2.StoragePlugin.MCAP if storage == "mcap"
                          else rb.rosbag2.StoragePlugin.SQLITE3)
                self._writer = rb.rosbag2.Writer(self._tmp, version=9, storage_plugin=plugin)
            self._writer.open()
            types = {"scan": SCAN, "cmd": TWIST_STAMPED if twist_stamped else TWIST,
                     "odom": ODOMETRY, "tf": TF, "tf_static": TF}
            self._conn = {role: self._writer.add_connection(self.topics[role], t,
                                                            typestore=self._ts)
                          for role, t in types.items()}
        except BaseException:
            with contextlib.suppress(Exception):
                self._writer.close()
            shutil.rmtree(self._tmpdir, ignore_errors=True)
            raise
        self._episode: list[tuple[int, str, Any]] | None = None
        self._next = round(float(start_time) * _NS)
        self._offset = self._next
        self._t_state = 0
        self._prev: tuple[float, float, float] | None = None
        self._static_done = False
        self._seq = 0
        self.message_count = 0
        self._closed = False

    # ------------------------------------------------------------ plumbing
    def __enter__(self) -> RosbagLogger:
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()

    def close(self) -> None:
        """Finish the bag and move it into place (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.close()
            if self._ros1:
                os.replace(self._tmp, self.path)
            else:
                if self.path.exists():
                    raise FileExistsError(f"rosbag: expected no {str(self.path)!r}, but it "
                                          "appeared while the run was written")
                os.rename(self._tmp, self.path)
        finally:
            shutil.rmtree(self._tmpdir, ignore_errors=True)

    def abort(self) -> None:
        """Drop the bag: nothing is left at :attr:`path` (idempotent)."""
        if self._closed:
            return
        self._closed = True
        with contextlib.suppress(Exception):
            self._writer.close()
        shutil.rmtree(self._tmpdir, ignore_errors=True)

    # ------------------------------------------------------------ messages
    def _stamp(self, ns: int) -> Any:
        T = self._ts.types["builtin_interfaces/msg/Time"]
        return T(sec=ns // _NS, nanosec=ns % _NS)

    def _header(self, ns: int, frame: str) -> Any:
        H = self._ts.types["std_msgs/msg/Header"]
        if self._ros1:
            self._seq += 1
            return H(seq=self._seq, stamp=self._stamp(ns), frame_id=frame)
        return H(stamp=self._stamp(ns), frame_id=frame)

    def _vec(self, x: float, y: float, z: float) -> Any:
        return self._ts.types["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def _q(self, yaw: float) -> Any:
        x, y, z, w = _quat(yaw)
        return self._ts.types["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)

    def _twist(self, v: float, w: float) -> Any:
        return self._ts.types[TWIST](linear=self._vec(v, 0, 0), angular=self._vec(0, 0, w))

    def _tf(self, ns: int, parent: str, child: str, x: float, y: float, yaw: float) -> Any:
        t = self._ts.types
        tr = t["geometry_msgs/msg/Transform"](translation=self._vec(x, y, 0), rotation=self._q(yaw))
        ts = t["geometry_msgs/msg/TransformStamped"](header=self._header(ns, parent),
                                                     child_frame_id=child, transform=tr)
        return t[TF](transforms=[ts])

    def _add(self, ns: int, role: str, msg: Any) -> None:
        if self._episode is None:
            raise ValueError("RosbagLogger: expected start_episode before the episode's "
                             "messages, but got none")
        self._episode.append((ns, role, msg))

    def _log_state(self, env: Any) -> None:
        t = self._ts.types
        ns = self._offset + round(float(env.sim.time) * _NS)
        x, y, th = env.sim.pose
        yaw = float(getattr(env, "perceived_heading", th))
        ranges, amin, inc, rmin, rmax = self._scanner(env)
        r = np.asarray(ranges, dtype=np.float32)
        scan = t[SCAN](
            header=self._header(ns, "laser"), angle_min=float(amin),
            angle_max=float(amin + inc * (r.size - 1)), angle_increment=float(inc),
            time_increment=0.0, scan_time=float(env.dt), range_min=float(rmin),
            range_max=float(rmax), ranges=r, intensities=np.empty(0, dtype=np.float32))
        self._add(ns, "scan", scan)
        v = w = 0.0
        if self._prev is not None:
            px, py, pth = self._prev
            v = (math.cos(pth) * (x - px) + math.sin(pth) * (y - py)) / env.dt
            w = (th - pth) / env.dt
        self._prev = (x, y, th)
        P = t["geometry_msgs/msg/Pose"](position=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                                        orientation=self._q(yaw))
        odom = t[ODOMETRY](
            header=self._header(ns, "odom"), child_frame_id="base_link",
            pose=t["geometry_msgs/msg/PoseWithCovariance"](pose=P, covariance=np.zeros(36)),
            twist=t["geometry_msgs/msg/TwistWithCovariance"](twist=self._twist(v, w),
                                                             covariance=np.zeros(36)))
        self._add(ns, "odom", odom)
        self._add(ns, "tf", self._tf(ns, "odom", "base_link", x, y, yaw))
        if not self._static_done:
            mount = float(env.caster.spec.mount_x)
            self._add(ns, "tf_static", self._tf(ns, "base_link", "laser", mount, 0.0, 0.0))
            self._static_done = True
        self._t_state = ns

    # ------------------------------------------------------------ logger hooks
    def start_episode(self, env: Any, options: dict[str, Any]) -> None:
        """Start an episode (an earlier one not ended is dropped) at the current state."""
        if self._closed:
            raise ValueError(f"RosbagLogger: expected an open bag, but {self.path} is closed")
        self._episode = []
        self._offset = self._next
        self._prev = None
        self._static_done = self._static_done and self.message_count > 0
        self._log_state(env)

    def log_step(self, env: Any, action: Any, firing: Any = None, skill: Any = None,
                 active: str | None = None) -> None:
        """The command (stamped at the state it answered) and the state after the step.

        ``firing``, ``skill`` and ``active`` (the skill that gave the command) are the MCAP
        logger's extras; a bag of the standard message types carries none of them."""
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        space = env.action_space
        a = np.minimum(np.maximum(a, np.asarray(space.low, np.float64)),
                       np.asarray(space.high, np.float64))
        turn, speed = float(a[0]), float(a[1])
        if self._twist_stamped:
            msg = self._ts.types[TWIST_STAMPED](header=self._header(self._t_state, "base_link"),
                                                twist=self._twist(speed, turn))
        else:
            msg = self._twist(speed, turn)
        self._add(self._t_state, "cmd", msg)
        self._log_state(env)

    def end_episode(self, env: Any, success: bool, failure: bool, reason: str) -> None:
        """Write the episode into the bag."""
        if self._episode is None:
            return
        episode, self._episode = self._episode, None
        episode.sort(key=lambda m: m[0])  # stable: in order of logging within a time
        ser = self._ts.serialize_ros1 if self._ros1 else self._ts.serialize_cdr
        for ns, role, msg in episode:
            self._writer.write(self._conn[role], ns, ser(msg, msg.__msgtype__))
        self.message_count += len(episode)
        self._next = (episode[-1][0] if episode else self._offset) + _NS


# ------------------------------------------------------------------ reading
@dataclass(frozen=True)
class Recording:
    """The topics of a bag that demonstrations are made of, each in time order.

    Attributes
    ----------
    path : str
    start : int
        The bag's first message time (ns); errors and gaps give times after it.
    topics : dict
        Role (``scan``, ``cmd``, ``odom``) -> topic name.
    stamps : dict
        Role -> int64 array of stamps (ns), strictly increasing.
    scan : ndarray of shape (n_scan, n_beams)
        The scans on the task's beams (m).
    cmd : ndarray of shape (n_cmd, 2)
        ``turn_rate`` (``angular.z``) and ``speed`` (``linear.x``).
    odom : ndarray of shape (n_odom, 3) or None
        ``x, y, yaw`` of the odometry (or of the transform to the base frame).
    """

    path: str
    start: int
    topics: dict[str, str]
    stamps: dict[str, np.ndarray]
    scan: FloatArray
    cmd: FloatArray
    odom: FloatArray | None

    def seconds(self, ns: int) -> float:
        """Seconds after the bag's first message."""
        return (int(ns) - self.start) / _NS


def _open_reader(path: Path) -> Any:
    rb = _rosbags()
    if not path.exists():
        raise FileNotFoundError(f"BAG: expected a ROS 1 bag (.bag) or a ROS 2 bag folder, but "
                                f"{str(path)!r} does not exist")
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise BagError(f"{path}: expected a ROS 2 bag folder with its metadata.yaml, but it "
                       "has none")
    if path.is_file() and path.suffix.lower() != ".bag":
        raise BagError(f"{path}: expected a ROS 1 bag (.bag) or a ROS 2 bag folder, but got "
                       f"a {path.suffix or 'suffix-less'} file")
    store = _typestore(not path.is_dir())
    try:
        reader = rb.highlevel.AnyReader([path], default_typestore=store)
        reader.open()
    except (rb.highlevel.AnyReaderError, rb.rosbag1.ReaderError,
            rb.rosbag2.ReaderError) as exc:
        raise BagError(f"{path}: expected a readable ROS bag, but got: {exc}") from None
    return reader


def _time(msg: Any, bag_ns: int) -> int:
    header = getattr(msg, "header", None)
    if header is None:
        return bag_ns
    ns = int(header.stamp.sec) * _NS + int(header.stamp.nanosec)
    return ns if ns != 0 else bag_ns


def read_recording(
    path: str | os.PathLike[str],
    scan: str = "/scan",
    cmd: str = "/cmd_vel",
    odom: str | None = "/odom",
    base_frame: str = "base_link",
    laser: Any = None,
) -> Recording:
    """Read the scan, command and (optionally) odometry topics of a ROS 1 or ROS 2 bag.

    Parameters
    ----------
    path : str or Path
        A ROS 1 ``.bag`` file, or a ROS 2 bag folder (sqlite3 or MCAP storage).
    scan : str
        A ``sensor_msgs/msg/LaserScan`` topic.
    cmd : str
        A ``geometry_msgs/msg/Twist`` or ``TwistStamped`` topic.
    odom : str or None
        A ``nav_msgs/msg/Odometry`` topic, or a ``tf2_msgs/msg/TFMessage`` topic whose
        transforms to ``base_frame`` give the pose; None: no pose.
    base_frame : str
        The robot's frame in a TFMessage topic.
    laser : LaserSpec, optional
        The task's laser the scans are mapped onto (default the LMS-200).

    Raises
    ------
    BagError
        An empty bag, a missing topic or one without messages, a topic of another type,
        stamps that do not increase, a scan that does not cover the task's beams.
    FileNotFoundError
    ImportError
        Without rosbags (``pip install -e ".[ros]"``).
    """
    from .scans import scan_angles, task_ranges

    p = Path(os.fspath(path))
    reader = _open_reader(p)
    try:
        if reader.message_count == 0:
            raise BagError(f"{p}: expected messages, but the bag is empty")
        start = int(reader.start_time)
        roles = {"scan": (scan, (SCAN,), "--scan"), "cmd": (cmd, (TWIST, TWIST_STAMPED), "--cmd")}
        if odom is not None:
            roles["odom"] = (odom, (ODOMETRY, TF), "--odom")
        found: dict[str, Any] = {}
        have = {c.topic: c.msgtype for c in reader.connections}
        for role, (topic, types, option) in roles.items():
            conns = [c for c in reader.connections if c.topic == topic]
            if not conns:
                listing = ", ".join(f"{t} ({m})" for t, m in sorted(have.items())) or "none"
                raise BagError(f"{option} {topic}: expected a topic of the bag, but it has no "
                               f"topic of that name; its topics: {listing}")
            bad = [c.msgtype for c in conns if c.msgtype not in types]
            if bad:
                raise BagError(f"{option} {topic}: expected messages of type "
                               f"{' or '.join(types)}, but the topic holds {bad[0]}")
            found[role] = conns
        values: dict[str, list[Any]] = {r: [] for r in roles}
        stamps: dict[str, list[int]] = {r: [] for r in roles}
        by_conn = {c.id: r for r, cs in found.items() for c in cs}
        wanted = [c for cs in found.values() for c in cs]
        for conn, bag_ns, raw in reader.messages(connections=wanted):
            role = by_conn[conn.id]
            msg = reader.deserialize(raw, conn.msgtype)
            topic = roles[role][0]
            if conn.msgtype == TF:
                tfs = [tr for tr in msg.transforms if tr.child_frame_id.lstrip("/")
                       == base_frame.lstrip("/")]
                if not tfs:
                    continue
                tr = tfs[-1]
                ns = _time(tr, bag_ns)
                q, v = tr.transform.rotation, tr.transform.translation
                values[role].append((v.x, v.y, _yaw(q.x, q.y, q.z, q.w)))
            elif role == "scan":
                ns = _time(msg, bag_ns)
                where = f"--scan {topic} at {(ns - start) / _NS:.3f} s"
                ranges = np.asarray(msg.ranges, dtype=np.float64)
                angles = scan_angles(msg.angle_min, msg.angle_increment, ranges.size)
                try:
                    values[role].append(task_ranges(ranges, angles, float(msg.range_min),
                                                    float(msg.range_max), laser, where))
                except FormatError as exc:
                    raise BagError(str(exc)) from None
            elif role == "cmd":
                ns = _time(msg, bag_ns)
                tw = msg.twist if conn.msgtype == TWIST_STAMPED else msg
                values[role].append((float(tw.angular.z), float(tw.linear.x)))
            else:
                ns = _time(msg, bag_ns)
                pose = msg.pose.pose
                q = pose.orientation
                values[role].append((pose.position.x, pose.position.y,
                                     _yaw(q.x, q.y, q.z, q.w)))
            stamps[role].append(ns)
    finally:
        reader.close()
    arrays: dict[str, np.ndarray] = {}
    for role, (topic, _types, option) in roles.items():
        s = np.asarray(stamps[role], dtype=np.int64)
        if s.size == 0:
            what = f"transforms to {base_frame!r}" if role == "odom" else "messages"
            raise BagError(f"{option} {topic}: expected {what}, but the topic has none")
        d = np.diff(s)
        if (d <= 0).any():
            i = int(np.flatnonzero(d <= 0)[0]) + 1
            how = "the same stamp as" if d[i - 1] == 0 else "a stamp before that of"
            raise BagError(
                f"{option} {topic}: expected strictly increasing time stamps, but message {i} "
                f"at {(s[i] - start) / _NS:.3f} s has {how} message {i - 1} "
                f"({(s[i - 1] - start) / _NS:.3f} s)")
        arrays[role] = s
    for role in values:
        bad = np.flatnonzero(~np.isfinite(np.asarray(values[role], dtype=np.float64)).all(
            axis=1)) if role != "scan" else np.empty(0, dtype=np.int64)
        if bad.size:
            i = int(bad[0])
            raise BagError(f"{roles[role][2]} {roles[role][0]}: expected finite values, but "
                           f"message {i} at {(arrays[role][i] - start) / _NS:.3f} s has NaN or "
                           "infinities")
    return Recording(
        str(p), start, {r: v[0] for r, v in roles.items()}, arrays,
        np.asarray(values["scan"], dtype=np.float64),
        np.asarray(values["cmd"], dtype=np.float64),
        np.asarray(values["odom"], dtype=np.float64) if "odom" in values else None,
    )


@dataclass(frozen=True)
class Gap:
    """A span dropped because a topic was silent longer than the maximum age.

    Attributes
    ----------
    topics : tuple of str
        The topics silent over it.
    start, end : float
        Seconds after the bag's first message (the last message before the silence and the
        first after it).
    """

    topics: tuple[str, ...]
    start: float
    end: float

    def __str__(self) -> str:
        return f"{', '.join(self.topics)} silent from {self.start:.3f} s to {self.end:.3f} s"


@dataclass(frozen=True)
class Samples:
    """A recording resampled at the task's rate.

    Attributes
    ----------
    times : ndarray of shape (n,)
        Seconds after the bag's first message.
    segment : ndarray of int, shape (n,)
        The span between gaps each sample belongs to (0, 1, ...).
    scan : ndarray of shape (n, n_beams)
    cmd : ndarray of shape (n, 2)
    odom : ndarray of shape (n, 3) or None
    gaps : tuple of Gap
    """

    times: FloatArray
    segment: np.ndarray
    scan: FloatArray
    cmd: FloatArray
    odom: FloatArray | None
    gaps: tuple[Gap, ...] = field(default=())


def resample(recording: Recording, rate: float = TASK_RATE, max_age: float = 0.25,
             allow_gaps: bool = True) -> Samples:
    """Resample a recording at ``rate`` Hz by the rule of the module's docstring.

    Parameters
    ----------
    recording : Recording
    rate : float
        Samples per second (the task's control rate).
    max_age : float
        Seconds a message is held; a topic silent for longer makes a gap.
    allow_gaps : bool
        False: a gap raises instead of being dropped.

    Raises
    ------
    BagError
        No time at which every topic has published, no sample left, or (``allow_gaps``
        False) a gap.
    """
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"rate: expected samples per second > 0, but got {rate!r}")
    if not (math.isfinite(max_age) and max_age > 0):
        raise ValueError(f"max_age: expected seconds > 0, but got {max_age!r}")
    period = round(_NS / rate)
    age = round(max_age * _NS)
    st = recording.stamps
    sec = recording.seconds
    first = max(int(s[0]) for s in st.values())
    last = min(int(s[-1]) for s in st.values())
    if first > last:
        early = min(st, key=lambda r: int(st[r][-1]))
        late = max(st, key=lambda r: int(st[r][0]))
        raise BagError(
            f"{recording.topics[early]}: expected messages while {recording.topics[late]} "
            f"publishes (from {sec(first):.3f} s), but its last is at {sec(int(st[early][-1])):.3f}"
            " s")
    cuts: list[tuple[int, int, str]] = []
    for role, s in st.items():
        d = np.diff(s)
        for i in np.flatnonzero(d > age):
            a, b = int(s[i]), int(s[i + 1])
            if b > first and a < last:
                cuts.append((a, b, recording.topics[role]))
    cuts.sort()
    merged: list[list[Any]] = []
    for a, b, topic in cuts:
        if merged and a <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], b)
            if topic not in merged[-1][2]:
                merged[-1][2].append(topic)
        else:
            merged.append([a, b, [topic]])
    gaps = tuple(Gap(tuple(t), sec(a), sec(b)) for a, b, t in merged)
    if gaps and not allow_gaps:
        raise BagError(f"{gaps[0].topics[0]}: expected no gap longer than {max_age:g} s, but it "
                       f"is silent from {gaps[0].start:.3f} s to {gaps[0].end:.3f} s")
    spans: list[tuple[int, int]] = []
    lo = first
    for a, b, _t in merged:
        if a >= lo:
            spans.append((lo, min(a, last)))
        lo = max(lo, b)
    if lo <= last:
        spans.append((lo, last))
    times: list[np.ndarray] = []
    segs: list[np.ndarray] = []
    for k, (s0, s1) in enumerate(spans):
        if s1 < s0:
            continue
        t = s0 + period * np.arange((s1 - s0) // period + 1, dtype=np.int64)
        times.append(t)
        segs.append(np.full(t.size, k))
    if not times:
        raise BagError(f"{recording.path}: expected samples between the gaps, but every span "
                       f"was dropped ({'; '.join(map(str, gaps))})")
    t = np.concatenate(times)
    seg = np.concatenate(segs)

    def held(role: str, at: np.ndarray, before: bool = False) -> np.ndarray:
        s = st[role]
        i = np.searchsorted(s, at, side="left" if before else "right") - 1
        return i

    i_scan = held("scan", t)
    i_cmd = held("cmd", t + period, before=True)
    # a command after a gap in the command topic answers nothing before the gap
    c = st["cmd"]
    after_gap = (c[i_cmd] > t) & (i_cmd > 0)
    after_gap &= np.diff(c, prepend=c[0])[i_cmd] > age
    i_cmd = np.where(after_gap, i_cmd - 1, i_cmd)
    odom = None
    if recording.odom is not None:
        odom = recording.odom[held("odom", t)]
    return Samples(
        (t - recording.start) / _NS, seg, recording.scan[i_scan], recording.cmd[i_cmd], odom,
        gaps)


@dataclass(frozen=True)
class BagDemonstrations:
    """Demonstrations from a bag, as :func:`robot.demonstrators.record_demonstrations` gives.

    Attributes
    ----------
    X : ndarray of shape (n, p)
        Stimuli (float32 values, as the environment's observation), as float64.
    Y : ndarray of shape (n, 2)
        ``turn_rate, speed``.
    names : tuple of str
        Stimuli then responses.
    times : ndarray of shape (n,)
        Seconds after the bag's first message.
    gaps : tuple of Gap
        The spans dropped.
    """

    X: FloatArray
    Y: FloatArray
    names: tuple[str, ...]
    times: FloatArray
    gaps: tuple[Gap, ...]


def demonstrations_from_bag(
    path: str | os.PathLike[str],
    task: str = "hallway",
    scan: str = "/scan",
    cmd: str = "/cmd_vel",
    odom: str = "/odom",
    heading: str = "odom",
    hallway_direction: float = 0.0,
    max_age: float = 0.25,
    allow_gaps: bool = True,
    base_frame: str = "base_link",
) -> BagDemonstrations:
    """The task's demonstrations (stimuli and responses at 10 Hz) from a robot's bag.

    Parameters
    ----------
    path : str or Path
        A ROS 1 ``.bag`` or a ROS 2 bag folder.
    task : {"hallway"}
        The task whose stimuli are computed (the orbit tasks' are map-based).
    scan, cmd, odom : str
        Topics (see :func:`read_recording`).
    heading : {"odom", "scan"}
        The heading relative to the hallway from the odometry's yaw minus
        ``hallway_direction``, or from the scan's wall lines (:func:`robot.scans.wall_heading`,
        followed from sample to sample within a span; ``odom`` is then not read).
    hallway_direction : float
        The hallway's direction in the odometry frame (rad).
    max_age, allow_gaps
        See :func:`resample`.

    Returns
    -------
    BagDemonstrations
    """
    from .envs import as_observation
    from .laser import HALLWAY_STIMULI, LaserSpec, hallway_stimuli
    from .pioneer import PioneerSpec, responses_for
    from .scans import wall_heading

    if task != "hallway":
        raise ValueError(f"--task: expected 'hallway' (the stimuli a scan gives), but got "
                         f"{task!r}")
    if heading not in ("odom", "scan"):
        raise ValueError(f"--heading: expected 'odom' or 'scan', but got {heading!r}")
    if not math.isfinite(hallway_direction):
        raise ValueError(f"hallway_direction: expected a finite angle, but got "
                         f"{hallway_direction!r}")
    spec = LaserSpec()
    rec = read_recording(path, scan, cmd, odom if heading == "odom" else None, base_frame, spec)
    s = resample(rec, TASK_RATE, max_age, allow_gaps)
    stimuli = HALLWAY_STIMULI
    responses = responses_for(PioneerSpec())
    low = np.array([v.low for v in stimuli], dtype=np.float32)
    high = np.array([v.high for v in stimuli], dtype=np.float32)
    angles = spec.beam_angles()
    X = np.empty((s.times.size, len(stimuli)))
    prev: float | None = None
    for k in range(s.times.size):
        if heading == "odom":
            assert s.odom is not None
            theta, axis = float(s.odom[k, 2]), float(hallway_direction)
        else:
            if k > 0 and s.segment[k] != s.segment[k - 1]:
                prev = None
            h = wall_heading(s.scan[k], angles, spec.max_range, prev)
            if h is None:
                raise BagError(f"--scan {rec.topics['scan']}: expected a scan with walls in it "
                               f"for --heading scan, but the one at {s.times[k]:.3f} s has "
                               f"fewer than 10 returns")
            prev = h
            theta, axis = h, 0.0
        raw = hallway_stimuli(s.scan[k], theta, axis, spec.max_range)
        X[k] = as_observation(raw, low, high)
    lo = np.array([v.low for v in responses])
    hi = np.array([v.high for v in responses])
    Y = np.minimum(np.maximum(s.cmd, lo), hi)
    names = tuple(v.name for v in stimuli) + tuple(v.name for v in responses)
    return BagDemonstrations(X, Y, names, s.times, s.gaps)

