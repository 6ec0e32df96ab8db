"""A learned skill as a robot's controller, outside the simulator.

:class:`SkillController` maps a laser scan (ranges and beam angles, as a ROS
``LaserScan`` gives them) and, optionally, an odometry pose to a velocity command through
a hallway skill, by the same functions as the simulation and the bag reader: the scan on
the task's beams (:func:`robot.scans.task_ranges`), the stimuli
(:func:`robot.laser.hallway_stimuli`, :func:`robot.envs.as_observation`), the heading from
the odometry and the hallway's direction or from the scan's wall lines
(:func:`robot.scans.wall_heading`), the command from :meth:`rulebase.Skill.act`.  It
imports no simulator (pymunk) and no ROS; ``docs/ros2_node.md`` shows it in an rclpy node.

Examples
--------
>>> import numpy as np
>>> from rulebase.io import load_skill
>>> from importlib import resources
>>> skill = load_skill(resources.files("rulebase") / "examples" / "hallway_example.rules")
>>> ctl = SkillController(skill, heading="odom")
>>> angles = np.radians(np.linspace(-135, 135, 360))
>>> turn, speed = ctl(np.full(360, 1.0), angles, pose=(0.0, 0.0, 0.0))
>>> bool(np.isfinite(turn) and 0.0 <= speed <= 1.2)
True
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rulebase.types import FloatArray

from .envs import as_observation
from .laser import HALLWAY_STIMULI, LaserSpec, hallway_stimuli
from .pioneer import PioneerSpec, responses_for
from .scans import task_ranges, wall_heading

__all__ = ["SkillController"]


class SkillController:
    """A hallway skill as a function ``(ranges, angles, pose) -> (turn_rate, speed)``.

    Parameters
    ----------
    skill : Skill
        Its stimuli among ``right_wall, left_wall, centre, heading``, its responses among
        ``turn_rate, speed``.
    heading : {"odom", "scan"}
        The heading relative to the hallway from the pose's yaw minus
        ``hallway_direction``, or from the scan's wall lines (followed from call to call;
        :meth:`reset` forgets it).
    hallway_direction : float
        The hallway's direction in the pose's frame (rad).
    laser : LaserSpec, optional
        The task's laser the scans are mapped onto (default the LMS-200's 181 beams).
    default : (float, float)
        The command for responses the skill does not give (the task's: straight at 0.4 m/s).
    """

    def __init__(self, skill: Any, heading: str = "odom", hallway_direction: float = 0.0,
                 laser: LaserSpec | None = None, default: tuple[float, float] = (0.0, 0.4)):
        if heading not in ("odom", "scan"):
            raise ValueError(f"heading: expected 'odom' or 'scan', but got {heading!r}")
        names = [v.name for v in HALLWAY_STIMULI]
        missing = [n for n in skill.stimulus_names if n not in names]
        if missing:
            raise ValueError(f"skill {skill.name!r}: expected stimuli among {names}, but "
                             f"{missing} are not")
        self.responses = responses_for(PioneerSpec())
        rnames = [v.name for v in self.responses]
        unknown = [n for n in skill.response_names if n not in rnames]
        if unknown:
            raise ValueError(f"skill {skill.name!r}: expected responses among {rnames}, but "
                             f"got {unknown}")
        self.skill = skill
        self.heading = heading
        self.hallway_direction = float(hallway_direction)
        self.laser = laser or LaserSpec()
        self._cols = np.array([names.index(n) for n in skill.stimulus_names])
        self._outs = np.array([rnames.index(n) for n in skill.response_names])
        self._default = np.asarray(default, dtype=np.float64)
        self._low = np.array([v.low for v in HALLWAY_STIMULI], dtype=np.float32)
        self._high = np.array([v.high for v in HALLWAY_STIMULI], dtype=np.float32)
        self._lo = np.array([v.low for v in self.responses])
        self._hi = np.array([v.high for v in self.responses])
        self._previous: float | None = None

    def reset(self) -> None:
        """Forget the heading followed from scan to scan."""
        self._previous = None

    def stimuli(self, ranges: Any, angles: Any, pose: Any = None, range_min: float = 0.0,
                range_max: float = math.inf) -> FloatArray:
        """The task's observation (float32) from a scan and a pose ``(x, y, yaw)``."""
        r = task_ranges(ranges, angles, range_min, range_max, self.laser)
        if self.heading == "odom":
            if pose is None:
                raise ValueError("pose: expected (x, y, yaw) with heading='odom', but got None")
            yaw = float(np.asarray(pose, dtype=np.float64).reshape(-1)[2])
            theta, axis = yaw, self.hallway_direction
        else:
            h = wall_heading(r, self.laser.beam_angles(), self.laser.max_range, self._previous)
            if h is None:
                raise ValueError("ranges: expected a scan with walls in it for heading='scan', "
                                 "but fewer than 10 beams returned")
            self._previous = h
            theta, axis = h, 0.0
        raw = hallway_stimuli(r, theta, axis, self.laser.max_range)
        return as_observation(raw, self._low, self._high)

    def __call__(self, ranges: Any, angles: Any, pose: Any = None, range_min: float = 0.0,
                 range_max: float = math.inf) -> tuple[float, float]:
        """The command ``(turn_rate, speed)`` (rad/s, m/s) for one scan (and pose)."""
        obs = self.stimuli(ranges, angles, pose, range_min, range_max)
        a = self._default.copy()
        a[self._outs] = self.skill.act(np.asarray(obs, dtype=np.float64)[self._cols])
        a = np.minimum(np.maximum(a, self._lo), self._hi)
        return float(a[0]), float(a[1])
