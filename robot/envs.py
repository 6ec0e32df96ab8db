"""The paper's four tasks as Gymnasium environments.

=====================================  =============================================
id                                     task
=====================================  =============================================
``fuzzy_skills/HallwayPass-v0``        pass a 2 m x 20 m hallway that ends in a right turn
                                       (``turn_length=0``: straight, open at its end)
``fuzzy_skills/CircleTravel-v0``       travel around a circle (one lap, clockwise)
``fuzzy_skills/EllipseTravel-v0``      travel around an ellipse (one lap, clockwise)
``fuzzy_skills/HallwayObstacle-v0``    pass the hallway with a round obstacle in it
=====================================  =============================================

Observation: the task's stimuli (float32 Box; ``env.unwrapped.stimuli`` names them as
:class:`rulebase.Variable` with ranges, units and reference labels).  Action:
``(turn_rate, speed)`` in rad/s and m/s (``env.unwrapped.responses``).  The control period
is 0.1 s.  Reward: -1 on failure, else 0 (the paper's critic).  ``info["success"]`` and
``info["failure"]`` say how the episode ended, ``info["reason"]`` why.

The start pose comes from ``reset(options=...)``:

- hallway tasks: ``start_angle_deg`` (heading relative to the corridor, + = left),
  ``start_x``, ``start_y``, or ``start_pose`` = ``(x, y, theta_rad)``;
- orbit tasks: ``start_angle_deg`` (heading relative to the direction of travel),
  ``start_distance`` (m from the obstacle's edge), ``start_polar_deg`` (where around the
  obstacle, 0 = +x side), or ``start_pose``.

Every task also takes ``start_speed`` (m/s) and ``start_turn_rate`` (rad/s): the velocity
command the robot holds at the start (default 0, at rest), within its limits.  With
``start_pose`` they put the robot back where a run was: ``env.pose`` and ``env.motion`` read
after a step, given to a reset, give the same next steps (bit for bit, the commands being
the same; the sensor noise comes from the reset's seed).

Options not given take their defaults (hallway: ``x = 1``, ``y = 0``, angle 0; orbit:
the task's distance, polar angle -90, angle 0).  Without any pose options the start is drawn
from the seeded ``np_random`` (hallway: ``y`` in [-0.3, 0.3] m and angle in [-45, 45] deg;
orbit: anywhere around, distance +-0.15 m, angle in [-20, 20] deg).

Examples
--------
>>> import gymnasium, robot
>>> env = gymnasium.make("fuzzy_skills/HallwayPass-v0")
>>> obs, info = env.reset(seed=0, options={"start_angle_deg": 30})
>>> [v.name for v in env.unwrapped.stimuli]
['right_wall', 'left_wall', 'centre', 'heading']
>>> obs.dtype, abs(float(obs[3]) - 0.5236) < 0.02   # 30 degrees, with heading noise
(dtype('float32'), True)
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from types import MappingProxyType
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces

from rulebase.sets import Variable
from rulebase.types import FloatArray, clip

from ._registry import ENV_IDS, VECTOR_ENTRY_POINTS, register_envs
from .laser import (
    HALLWAY_STIMULI,
    ORBIT_STIMULI,
    LaserSpec,
    RayCaster,
    hallway_stimuli_many,
    orbit_stimuli_many,
    wrap_angle,
)
from .pioneer import PioneerSpec, Simulator, responses_for
from .trajectory import Trajectory, TrajectoryRecorder
from .world import (
    HEADING_AXES,
    World,
    circle_world,
    ellipse_world,
    hallway_obstacle_world,
    hallway_world,
)

__all__ = [
    "ENV_IDS",
    "HALLWAY_WORLD",
    "CircleTravelEnv",
    "EllipseTravelEnv",
    "HallwayObstacleEnv",
    "HallwayPassEnv",
    "RobotEnv",
    "as_observation",
    "make_env",
    "register_envs",
]

_DEG = math.pi / 180.0
#: The reset options of the robot's start motion (:meth:`RobotEnv._start_motion`), which do not
#: take part in the start pose.
_MOTION_KEYS = frozenset({"start_speed", "start_turn_rate"})

#: Experiment 1's hallway (:class:`HallwayPassEnv` arguments): straight, open at its far end,
#: passed 1.5 m before it; a robot that has turned more than 90 degrees from the hallway's
#: direction has turned back, and failed (docs/readings/experiment1.md says why).
HALLWAY_WORLD: Mapping[str, float | None] = MappingProxyType(
    {"turn_length": 0.0, "turn_back_deg": 90.0})


def as_observation(raw: FloatArray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """An observation from a task's raw stimuli: as float32, clipped to ``[low, high]``.

    Parameters
    ----------
    raw : ndarray of shape (n_stimuli,) or (n_robots, n_stimuli)
    low, high : ndarray of shape (n_stimuli,)
        The observation space's bounds (float32).

    Returns
    -------
    ndarray of raw's shape, float32
    """
    obs = np.asarray(raw).astype(np.float32)
    clip(obs, low, high, out=obs)
    return obs


def _start_pose_option(value: Any) -> tuple[float, float, float]:
    """The reset option ``start_pose``: three finite real numbers ``(x, y, theta_rad)``."""
    try:
        items = tuple(value)
    except TypeError:
        items = ()
    if len(items) != 3 or any(
        isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating))
        for v in items
    ):
        raise ValueError(f"start_pose: expected (x, y, theta) of 3 real numbers, but got "
                         f"{value!r}")
    x, y, th = (float(v) for v in items)
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(th)):
        raise ValueError(f"start_pose: expected finite numbers (x, y, theta), but got "
                         f"{value!r}")
    return x, y, th


class _RegisteredVectorEntryPoint:
    """``RobotEnv.vector_entry_point`` read from the registry: the vector entry point of
    the first class in the environment class's MRO whose entry point
    (``"module:Class"``) :data:`ENV_IDS` registers, or None."""

    def __get__(self, obj: Any, owner: type) -> str | None:
        ids = {entry: env_id for env_id, entry in ENV_IDS.items()}
        for c in owner.__mro__:
            env_id = ids.get(f"{c.__module__}:{c.__qualname__}")
            if env_id is not None:
                return VECTOR_ENTRY_POINTS.get(env_id)
        return None


class RobotEnv(gymnasium.Env):
    """Common machinery: a :class:`~robot.pioneer.Simulator`, a laser, stimuli, judging.

    Parameters
    ----------
    world : World
    render_mode : {"rgb_array", None}
    time_limit : float
        Seconds after which the episode is truncated.
    pioneer : PioneerSpec
    laser : LaserSpec
    heading_noise : float
        Standard deviation (rad) of the noise on perceived headings.
    clockwise : bool
        Direction of travel around the target obstacle (its stimuli).

    Attributes
    ----------
    stimuli, responses : tuple of Variable
        Names, ranges and units of the observation and action columns.
    pose : (x, y, theta)
    ranges : ndarray of shape (n_beams,)
        The last (noisy) scan.
    trajectory : Trajectory
        The run since the last reset.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10}
    task: ClassVar[str] = ""
    stimuli: tuple[Variable, ...]
    responses: tuple[Variable, ...]

    def __init__(
        self,
        world: World,
        render_mode: str | None = None,
        time_limit: float = 120.0,
        pioneer: PioneerSpec | None = None,
        laser: LaserSpec | None = None,
        heading_noise: float = 0.005,
        clockwise: bool = True,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', but got {render_mode!r}")
        if not (
            isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit > 0
        ):
            raise ValueError(f"time_limit: expected seconds > 0, but got {time_limit!r}")
        self.world = world
        self.render_mode = render_mode
        self.time_limit = float(time_limit)
        self.sim = Simulator(world, pioneer)
        self.caster = RayCaster(world, laser)
        self.heading_noise = float(heading_noise)
        self.clockwise = bool(clockwise)
        self.responses = responses_for(self.sim.spec)
        self.stimuli = self._stimulus_variables()
        lo = np.array([v.low for v in self.stimuli], dtype=np.float32)
        hi = np.array([v.high for v in self.stimuli], dtype=np.float32)
        self.observation_space = spaces.Box(lo, hi, dtype=np.float32)
        alo = np.array([v.low for v in self.responses], dtype=np.float32)
        ahi = np.array([v.high for v in self.responses], dtype=np.float32)
        self.action_space = spaces.Box(alo, ahi, dtype=np.float32)
        self._alo, self._ahi = alo.astype(np.float64), ahi.astype(np.float64)
        self._recorder = TrajectoryRecorder(
            tuple(v.name for v in self.stimuli), tuple(v.name for v in self.responses)
        )
        self.ranges = np.full(self.caster.n_beams, self.caster.spec.max_range)
        self._obs = np.zeros(len(self.stimuli), dtype=np.float32)
        self._progress = 0.0

    # ----------------------------------------------------------- task hooks
    def _stimulus_variables(self) -> tuple[Variable, ...]:
        raise NotImplementedError

    def _stimuli_many(
        self, pose: FloatArray, ranges: FloatArray, rngs: Sequence[np.random.Generator]
    ) -> FloatArray:
        """Raw stimuli (n, n_stimuli) of ``n`` robots of this task: poses (n, 3), scans
        (n, n_beams), each robot's noise from its generator in ``rngs``."""
        raise NotImplementedError

    def _start_pose(self, options: dict[str, Any]) -> tuple[float, float, float]:
        raise NotImplementedError

    def _judge(self, x: float, y: float, theta: float) -> tuple[bool, bool, str]:
        """(success, failure, reason) for the current pose (collisions are judged apart)."""
        raise NotImplementedError

    _option_keys: ClassVar[frozenset[str]] = frozenset()
    #: The task's vector environment (:mod:`robot.vector_env`) as an entry point string, as
    #: Gymnasium's registry names it: the one :data:`robot._registry.VECTOR_ENTRY_POINTS`
    #: registers for the id of this class, or of its nearest registered base class
    #: (:class:`_RegisteredVectorEntryPoint`); None: none.  A subclass may assign its own.
    vector_entry_point: ClassVar[str | None] = _RegisteredVectorEntryPoint()  # type: ignore[assignment]

    @classmethod
    def lockstep(
        cls, envs: Sequence[RobotEnv], max_episode_steps: int | None = None
    ) -> Any:
        """A vector environment over ``envs`` (environments of this class, one task's
        settings), for :func:`planner.run_tests` to step its tests together:
        :meth:`robot.vector_env.RobotVectorEnv.from_envs`, whose ``reset_rows`` and
        ``step_rows`` answer as each robot's ``reset`` and ``step``.  None if this class
        steps or observes in its own way (the vector environment reproduces
        :meth:`RobotEnv.step`), or has no vector environment.

        Raises
        ------
        ValueError
            As :meth:`~robot.vector_env.RobotVectorEnv.from_envs`: mixed classes or settings.
        """
        if (
            cls.vector_entry_point is None
            or cls.step is not RobotEnv.step
            or cls._observe is not RobotEnv._observe
        ):
            return None
        from gymnasium.envs.registration import load_env_creator

        return load_env_creator(cls.vector_entry_point).from_envs(
            envs, max_episode_steps=max_episode_steps
        )

    # ----------------------------------------------------------- properties
    @property
    def pose(self) -> tuple[float, float, float]:
        return self.sim.pose

    @property
    def motion(self) -> tuple[float, float]:
        """``(speed, turn_rate)``: the velocity command the robot holds (m/s, rad/s, after
        the drive's limits), the one its next step's acceleration limits start from.  With
        :attr:`pose`, the robot's state: ``reset(options={"start_pose": pose,
        "start_speed": speed, "start_turn_rate": turn_rate})`` puts it back there."""
        return self.sim.v, self.sim.omega

    @property
    def trajectory(self) -> Trajectory:
        return self._recorder.build()

    @property
    def default_action(self) -> FloatArray:
        """A command for responses a policy does not give: straight at 0.4 m/s."""
        return np.array([0.0, min(0.4, self.sim.spec.max_speed)])

    @property
    def dt(self) -> float:
        return self.sim.dt

    @property
    def max_episode_steps(self) -> int:
        """Control steps of the time limit: the first step at which ``time_limit`` is reached."""
        return max(1, math.ceil(self.time_limit / self.sim.dt - 1e-6))

    # ----------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        self._reset_state(seed, options)
        obs = self._observe()
        return obs, self._reset_info(obs)

    def _reset_state(self, seed: int | None, options: dict[str, Any] | None) -> None:
        """:meth:`reset` up to the first observation: the seed, the start pose, the task."""
        super().reset(seed=seed)
        opts = dict(options or {})
        unknown = sorted(set(opts) - self._option_keys)
        if unknown:
            raise ValueError(
                f"{type(self).__name__}.reset options: expected keys among "
                f"{sorted(self._option_keys)}, but got {unknown}"
            )
        if "start_pose" in opts:
            x, y, th = _start_pose_option(opts["start_pose"])
        else:
            x, y, th = self._start_pose({k: v for k, v in opts.items() if k not in _MOTION_KEYS})
        v, w = self._start_motion(opts)
        self.sim.reset(x, y, th, v, w)
        self._reset_task(x, y, th)

    def _start_motion(self, options: Mapping[str, Any]) -> tuple[float, float]:
        """``(speed, turn_rate)`` of the reset options ``start_speed`` (m/s) and
        ``start_turn_rate`` (rad/s), 0 each when not given: the velocity command the robot
        holds at the start, within the robot's limits (:attr:`motion` reads it back)."""
        s = self.sim.spec
        out = []
        for key, lo, hi in (("start_speed", s.min_speed, s.max_speed),
                            ("start_turn_rate", -s.max_turn_rate, s.max_turn_rate)):
            if key not in options:
                out.append(0.0)
                continue
            value = options[key]
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer,
                                                                 np.floating)):
                raise TypeError(f"{key}: expected a real number, but got {value!r}")
            v = float(value)
            if not lo <= v <= hi:  # NaN fails too
                raise ValueError(f"{key}: expected a finite number in [{lo!r}, {hi!r}] "
                                 f"(the robot's limits), but got {v!r}")
            out.append(v)
        return out[0], out[1]

    def _reset_info(self, obs: np.ndarray, obs64: np.ndarray | None = None) -> dict[str, Any]:
        """:meth:`reset` after the first observation ``obs`` (``obs64``: as float64 if the
        caller has it): the trajectory's start and the reset's info."""
        self._recorder.start(0.0, self.sim.pose, obs.astype(np.float64) if obs64 is None else obs64)
        return self._info(False, False, "")

    def _reset_task(self, x: float, y: float, theta: float) -> None:
        self._progress = 0.0

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (2,) or not np.isfinite(a).all():
            raise ValueError(
                f"action: expected 2 finite numbers (turn_rate, speed), but got {action!r}"
            )
        a = np.minimum(np.maximum(a, self._alo), self._ahi)
        hit = self.sim.step(a[0], a[1])
        pose = self.sim.pose
        return self._conclude(a, hit, pose, self._observe(pose))

    def _conclude(
        self,
        a: Sequence[float],
        hit: bool,
        pose: tuple[float, float, float],
        obs: np.ndarray,
        obs64: np.ndarray | None = None,
    ) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """The rest of a step once the command ``a`` has moved the robot to ``pose`` and
        ``obs`` is observed there: the record, the judgement, the step's return value.

        ``obs64``: ``obs`` as float64 if the caller has it (the vector environment converts
        all robots' at once)."""
        x, y, th = pose
        self._obs = obs
        self._recorder.add(
            (float(a[0]), float(a[1])),
            self.sim.time,
            (x, y, th),
            obs.astype(np.float64) if obs64 is None else obs64,
        )
        if hit:
            success, failure, reason = False, True, "collision"
        else:
            success, failure, reason = self._judge(x, y, th)
        terminated = success or failure
        truncated = not terminated and self.sim.time >= self.time_limit - 1e-9
        if truncated:
            reason = "time limit"
        return (
            obs,
            (-1.0 if failure else 0.0),
            terminated,
            truncated,
            self._info(success, failure, reason, pose),
        )

    def _observe(self, pose: tuple[float, float, float] | None = None) -> np.ndarray:
        x, y, th = self.sim.pose if pose is None else pose
        self.ranges = self.caster.scan(x, y, th, self.np_random)
        raw = self._stimuli_many(np.array([[x, y, th]]), self.ranges[None, :], (self.np_random,))
        self._obs = self._clip_observation(raw)[0]
        return self._obs

    def _prepare_judgements(self, envs: Sequence[RobotEnv], pose: FloatArray) -> None:
        """Work that ``envs[i]._judge`` will need at ``pose[i]``, done for all at once (a
        vector environment's step calls it on one of them; nothing here)."""

    def _clip_observation(self, raw: FloatArray) -> np.ndarray:
        """Raw stimuli as float32 observations clipped to the observation space."""
        return as_observation(raw, self.observation_space.low, self.observation_space.high)

    def _info(
        self,
        success: bool,
        failure: bool,
        reason: str,
        pose: tuple[float, float, float] | None = None,
    ) -> dict[str, Any]:
        """The step's info; ``pose``: the robot's pose if the caller has read it."""
        return {
            "success": bool(success),
            "failure": bool(failure),
            "reason": reason,
            "time": self.sim.time,
            "pose": self.sim.pose if pose is None else pose,
            "progress": self._progress,
        }

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array":
            return None
        from .plotting import render_frame

        x, y, th = self.sim.pose
        return render_frame(
            self.world,
            self.sim.pose,
            self.caster.hit_points(x, y, th, self.ranges),
            self.trajectory.pose[:, :2],
            self.sim.spec,
        )

    # ----------------------------------------------------------- helpers
    def _orbit_many(self, pose: FloatArray, rngs: Sequence[np.random.Generator]) -> FloatArray:
        """The orbit stimuli about the target obstacle, with the laser's and heading noise."""
        R = self.caster.spec.max_range
        s = orbit_stimuli_many(self.world, pose[:, 0], pose[:, 1], pose[:, 2], self.clockwise, R)
        sigma = self.caster.spec.noise_sigma
        if sigma > 0.0:  # like a beam: noisy when in range, max_range exactly beyond
            noise = np.array([float(rng.normal(0.0, sigma)) for rng in rngs])
            noisy = np.minimum(np.maximum(0.0, s[:, 0] + noise), R)
            s[:, 0] = np.where(s[:, 0] < R, noisy, s[:, 0])
        s[:, 1] += self._heading_noise(rngs)
        return s

    def _heading_noise(self, rngs: Sequence[np.random.Generator]) -> FloatArray:
        """One draw of heading noise per robot (zeros without noise)."""
        if self.heading_noise > 0:
            return np.array([float(rng.normal(0.0, self.heading_noise)) for rng in rngs])
        return np.zeros(len(rngs))


def _heading_axis(value: Any, owner: str) -> str:
    """The ``heading_axis`` argument, checked."""
    if value not in HEADING_AXES:
        raise ValueError(f"{owner} heading_axis: expected 'first_leg' or 'segment', but got "
                         f"{value!r}")
    return str(value)


class _HallwayBase(RobotEnv):
    """The hallway tasks' machinery.

    Attributes
    ----------
    perceived_heading : float
        The heading (rad, unwrapped) the last observation's ``heading`` stimulus was
        computed from: the pose's heading plus the heading noise (with
        ``heading_axis="segment"`` the stimulus is this less the turn leg's direction in
        the leg; a recording's odometry carries this, relative to the corridor).
    """

    perceived_heading: float = 0.0
    #: What the ``heading`` stimulus is relative to: ``"first_leg"``, the corridor's +x
    #: everywhere; ``"segment"``, the part of the hallway the robot is in (the turn leg's
    #: -90 degrees once its centre is past the corridor's right wall,
    #: :meth:`robot.world.HallwaySpec.segment_axis`).
    heading_axis: str = "first_leg"
    _option_keys = frozenset({"start_angle_deg", "start_x", "start_y", "start_pose",
                              "start_speed", "start_turn_rate"})
    #: Heading (rad, from the hallway's first leg) beyond which the robot has turned back
    #: and failed; None: never.
    _turn_back: float | None = None

    def _start_pose(self, options: dict[str, Any]) -> tuple[float, float, float]:
        if not options:  # a random start from the seeded generator
            rng = self.np_random
            return 1.0, float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-45.0, 45.0)) * _DEG
        angle = float(options.get("start_angle_deg", 0.0))
        return float(options.get("start_x", 1.0)), float(options.get("start_y", 0.0)), angle * _DEG

    def _hallway_stimuli(
        self, pose: FloatArray, ranges: FloatArray, rngs: Sequence[np.random.Generator]
    ) -> FloatArray:
        heading = pose[:, 2] + self._heading_noise(rngs)
        if len(heading) == 1:  # the heading with its noise, as a recording carries it
            self.perceived_heading = float(heading[0])
        if self.heading_axis == "segment":
            h = self.world.hallway
            assert h is not None
            heading = heading - h.segment_axis(pose[:, 0], pose[:, 1])
        return hallway_stimuli_many(ranges, heading, 0.0, self.caster.spec.max_range)

    def _judge(self, x: float, y: float, theta: float) -> tuple[bool, bool, str]:
        h = self.world.hallway
        assert h is not None
        self._progress = h.progress(x, y)
        if h.passed(x, y):
            return True, False, "passed the hallway" if h.straight else "passed the turn"
        if not h.inside(x, y):
            return False, True, "left the hallway"
        if self._turn_back is not None and abs(wrap_angle(theta)) > self._turn_back:
            return False, True, "turned back"
        return False, False, ""


class HallwayPassEnv(_HallwayBase):
    """Pass the hallway (paper, experiment 1).  Stimuli: ``right_wall, left_wall, centre, heading``.

    Parameters
    ----------
    render_mode : {"rgb_array", None}
    time_limit : float
        Seconds (default 120).
    turn_back_deg : float or None
        A heading (degrees from the hallway's first leg, either way) beyond which the robot
        has turned back: the episode fails with ``info["reason"] == "turned back"``.  The
        right turn at the end of the hallway is a heading of -90 degrees: leave it None
        there, or above 90.
        Default None: it may turn as it likes, and fails only by a collision or by leaving
        the hallway.  A robot that turns round on the spot neither collides nor passes, so
        a learner rewarded only for not failing can settle there until the time limit.
    heading_axis : {"first_leg", "segment"}
        What the ``heading`` stimulus is relative to: the corridor's direction everywhere
        (default), or in the turn leg the leg's (:attr:`heading_axis`).
    **world : Any
        Passed to :func:`robot.world.hallway_world` (length, width, doors, ...).
    """

    task = "hallway"

    def __init__(
        self,
        render_mode: str | None = None,
        time_limit: float = 120.0,
        pioneer: PioneerSpec | None = None,
        laser: LaserSpec | None = None,
        heading_noise: float = 0.005,
        turn_back_deg: float | None = None,
        heading_axis: str = "first_leg",
        **world: Any,
    ) -> None:
        self.heading_axis = _heading_axis(heading_axis, "HallwayPassEnv")
        if turn_back_deg is not None:
            t = turn_back_deg
            if isinstance(t, bool) or not isinstance(t, (int, float, np.number)) or not (
                    math.isfinite(t) and 0.0 < t <= 180.0):
                raise ValueError(f"HallwayPassEnv turn_back_deg: expected a number of degrees "
                                 f"in (0, 180] or None, but got {turn_back_deg!r}")
            self._turn_back = float(t) * _DEG
        super().__init__(
            hallway_world(**world), render_mode, time_limit, pioneer, laser, heading_noise
        )

    def _stimulus_variables(self) -> tuple[Variable, ...]:
        return HALLWAY_STIMULI

    def _stimuli_many(
        self, pose: FloatArray, ranges: FloatArray, rngs: Sequence[np.random.Generator]
    ) -> FloatArray:
        return self._hallway_stimuli(pose, ranges, rngs)


class HallwayObstacleEnv(_HallwayBase):
    """The hallway with a round obstacle (experiment 3).

    Stimuli: the hallway's four, then the orbit skills' two about the obstacle
    (``obstacle_distance, obstacle_heading``), so that both learned skills can run on it.
    ``heading_axis`` is :class:`HallwayPassEnv`'s; ``**world`` goes to
    :func:`robot.world.hallway_obstacle_world`.
    """

    task = "hallway-obstacle"

    def __init__(
        self,
        render_mode: str | None = None,
        time_limit: float = 150.0,
        pioneer: PioneerSpec | None = None,
        laser: LaserSpec | None = None,
        heading_noise: float = 0.005,
        clockwise: bool = True,
        heading_axis: str = "first_leg",
        **world: Any,
    ) -> None:
        self.heading_axis = _heading_axis(heading_axis, "HallwayObstacleEnv")
        super().__init__(
            hallway_obstacle_world(**world),
            render_mode,
            time_limit,
            pioneer,
            laser,
            heading_noise,
            clockwise,
        )

    def _stimulus_variables(self) -> tuple[Variable, ...]:
        return HALLWAY_STIMULI + ORBIT_STIMULI

    def _stimuli_many(
        self, pose: FloatArray, ranges: FloatArray, rngs: Sequence[np.random.Generator]
    ) -> FloatArray:
        out = np.empty((pose.shape[0], 6))
        out[:, :4] = self._hallway_stimuli(pose, ranges, rngs)
        out[:, 4:] = self._orbit_many(pose, rngs)
        return out


class _OrbitBase(RobotEnv):
    """Travel around the world's target obstacle: success after ``laps`` laps."""

    _option_keys = frozenset({"start_angle_deg", "start_distance", "start_polar_deg", "start_pose",
                              "start_speed", "start_turn_rate"})

    def __init__(
        self,
        world: World,
        render_mode: str | None,
        time_limit: float | None,
        pioneer: PioneerSpec | None,
        laser: LaserSpec | None,
        heading_noise: float,
        clockwise: bool,
        laps: float,
        band: float,
        distance: float,
    ) -> None:
        if not (isinstance(laps, (int, float)) and laps > 0):
            raise ValueError(f"laps: expected a number > 0, but got {laps!r}")
        if not (isinstance(band, (int, float)) and band > 0):
            raise ValueError(f"band: expected metres > 0, but got {band!r}")
        self.laps = float(laps)
        self.band = float(band)
        self.distance = float(distance)
        super().__init__(
            world,
            render_mode,
            90.0 * self.laps if time_limit is None else time_limit,
            pioneer,
            laser,
            heading_noise,
            clockwise,
        )
        self._centre = world.target_centre()
        self._polar = 0.0
        #: ``(x, y, world.target_distance(x, y)[0])`` when a vector environment has
        #: computed it for all its robots at once; ``_judge`` at ``(x, y)`` uses it once
        self._judged_distance: tuple[float, float, float] | None = None

    def _stimulus_variables(self) -> tuple[Variable, ...]:
        return ORBIT_STIMULI

    def _stimuli_many(
        self, pose: FloatArray, ranges: FloatArray, rngs: Sequence[np.random.Generator]
    ) -> FloatArray:
        return self._orbit_many(pose, rngs)

    def _start_pose(self, options: dict[str, Any]) -> tuple[float, float, float]:
        if not options:  # a random start from the seeded generator
            rng = self.np_random
            polar = float(rng.uniform(-180.0, 180.0))
            dist = self.distance + float(rng.uniform(-0.15, 0.15))
            angle = float(rng.uniform(-20.0, 20.0))
        else:
            polar = float(options.get("start_polar_deg", -90.0))
            dist = float(options.get("start_distance", self.distance))
            angle = float(options.get("start_angle_deg", 0.0))
        cx, cy = self.world.target_centre()
        # walk out from the centre along the polar direction to the wanted edge distance
        ux, uy = math.cos(polar * _DEG), math.sin(polar * _DEG)
        lo, hi = 0.0, 50.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            d, _t = self.world.target_distance(cx + mid * ux, cy + mid * uy)
            lo, hi = (mid, hi) if d < dist else (lo, mid)
        x, y = cx + hi * ux, cy + hi * uy
        _, tangent = self.world.target_distance(x, y)
        if self.clockwise:
            tangent += math.pi
        return x, y, tangent + angle * _DEG

    def _reset_task(self, x: float, y: float, theta: float) -> None:
        self._progress = 0.0
        self._polar = math.atan2(y - self._centre[1], x - self._centre[0])
        self._judged_distance = None

    def _prepare_judgements(self, envs: Sequence[RobotEnv], pose: FloatArray) -> None:
        """Each robot's distance to the target at its pose (``_judge`` uses it once)."""
        dist, _ = self.world.target_distance_many(pose[:, 0], pose[:, 1])
        for e, x, y, d in zip(envs, pose[:, 0].tolist(), pose[:, 1].tolist(), dist.tolist(),
                              strict=True):
            e._judged_distance = (x, y, d)  # type: ignore[attr-defined]

    def _judge(self, x: float, y: float, theta: float) -> tuple[bool, bool, str]:
        polar = math.atan2(y - self._centre[1], x - self._centre[0])
        d = (polar - self._polar + math.pi) % (2.0 * math.pi) - math.pi
        self._polar = polar
        self._progress += (-d if self.clockwise else d) / (2.0 * math.pi)
        known = self._judged_distance
        if known is not None and known[0] == x and known[1] == y:
            dist = known[2]
        else:
            dist, _ = self.world.target_distance(x, y)
        self._judged_distance = None
        if dist > self.band:
            return False, True, "left the band"
        if self._progress >= self.laps:
            return True, False, f"{self.laps:g} lap(s)"
        return False, False, ""


class CircleTravelEnv(_OrbitBase):
    """Travel around a circle (experiment 2).  Stimuli: ``obstacle_distance, obstacle_heading``.

    Parameters
    ----------
    radius, scale : float
        The circle's radius is ``radius * scale`` (m): ``scale=0.6`` gives the paper's
        "smaller circle".
    laps : float
        Laps to succeed (clockwise).
    band : float
        Failure when farther than this from the obstacle's edge (m).
    distance : float
        Typical start distance from the edge (m).
    """

    task = "circle"

    def __init__(
        self,
        render_mode: str | None = None,
        time_limit: float | None = None,
        radius: float = 1.0,
        scale: float = 1.0,
        laps: float = 1.0,
        band: float = 2.0,
        distance: float = 0.8,
        pioneer: PioneerSpec | None = None,
        laser: LaserSpec | None = None,
        heading_noise: float = 0.005,
        clockwise: bool = True,
    ) -> None:
        super().__init__(
            circle_world(radius=radius, scale=scale),
            render_mode,
            time_limit,
            pioneer,
            laser,
            heading_noise,
            clockwise,
            laps,
            band,
            distance,
        )


class EllipseTravelEnv(_OrbitBase):
    """Travel around an ellipse (experiment 2); ``a, b`` semi-axes times ``scale``.

    See :class:`CircleTravelEnv` for the other parameters.
    """

    task = "ellipse"

    def __init__(
        self,
        render_mode: str | None = None,
        time_limit: float | None = None,
        a: float = 2.0,
        b: float = 1.0,
        scale: float = 1.0,
        laps: float = 1.0,
        band: float = 2.0,
        distance: float = 0.8,
        pioneer: PioneerSpec | None = None,
        laser: LaserSpec | None = None,
        heading_noise: float = 0.005,
        clockwise: bool = True,
    ) -> None:
        super().__init__(
            ellipse_world(a=a, b=b, scale=scale),
            render_mode,
            time_limit,
            pioneer,
            laser,
            heading_noise,
            clockwise,
            laps,
            band,
            distance,
        )


_TASKS: dict[str, type[RobotEnv]] = {
    "hallway": HallwayPassEnv,
    "circle": CircleTravelEnv,
    "ellipse": EllipseTravelEnv,
    "hallway-obstacle": HallwayObstacleEnv,
    "obstacle": HallwayObstacleEnv,
}


def make_env(task: str, **kwargs: Any) -> RobotEnv:
    """The unwrapped environment of a task.

    ``task``: ``hallway``, ``circle``, ``ellipse``, ``hallway-obstacle`` (or ``obstacle``).
    """
    try:
        cls = _TASKS[task.replace("_", "-")]
    except (KeyError, AttributeError):
        raise ValueError(f"task: expected one of {sorted(_TASKS)}, but got {task!r}") from None
    return cls(**kwargs)
