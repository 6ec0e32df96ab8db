"""Running a controller on a task: episodes, their results, and the zig-zag figure.

A controller is any callable ``policy(obs) -> action`` or a :class:`rulebase.Skill`; a
skill's stimuli are taken from the observation by name (so the hallway skill also runs
in the hallway-with-obstacle task, whose observation has two more columns) and responses
it does not have come from ``env.default_action``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .trajectory import Trajectory

__all__ = ["EpisodeResult", "as_policy", "command_variation", "heading_reversals",
           "lateral_sweep", "run_episode", "zigzag"]


@dataclass(frozen=True, slots=True)
class EpisodeResult:
    """The outcome of one episode.

    Attributes
    ----------
    success, failure : bool
        How it ended (both False: truncated by the time limit).
    reason : str
        Why (``"collision"``, ``"passed the turn"``, ``"time limit"``, ...).
    steps : int
        Control steps taken.
    time : float
        Simulated seconds.
    total_reward : float
    progress : float
        The task's progress measure at the end (m along the hallway, or laps).
    trajectory : Trajectory
    """

    success: bool
    failure: bool
    reason: str
    steps: int
    time: float
    total_reward: float
    progress: float
    trajectory: Trajectory

    @property
    def zigzag(self) -> float:
        """:func:`zigzag` of the trajectory."""
        return zigzag(self.trajectory)

    @property
    def sweep(self) -> float:
        """:func:`lateral_sweep` of the trajectory (across the x axis)."""
        return lateral_sweep(self.trajectory)

    @property
    def command_variation(self) -> float:
        """:func:`command_variation` of the first response (the turn rate)."""
        return command_variation(self.trajectory)


def as_policy(controller: Any, env: Any) -> Any:
    """A callable ``obs -> action`` for ``env`` from a policy or a skill.

    A skill is bound through :class:`planner.binding.SkillBinding`: its stimuli are taken from
    the observation by name, and the responses it does not drive come from
    ``env.default_action``.

    Returns the callable and, for a skill, the skill itself (for firing logs) as
    ``(policy, skill_or_None, column_index)``.
    """
    from planner.binding import SkillBinding
    from rulebase.skill import Skill

    if isinstance(controller, Skill):
        binding = SkillBinding(controller, env)
        return binding.policy, controller, binding.columns
    if not callable(controller):
        raise TypeError(
            f"controller: expected a callable policy or a Skill, but got {controller!r}"
        )
    return controller, None, None


def run_episode(
    controller: Any,
    env: Any,
    seed: int | None = None,
    options: dict[str, Any] | None = None,
    logger: Any = None,
    max_steps: int | None = None,
) -> EpisodeResult:
    """Run one episode of ``controller`` on ``env`` (a Gymnasium env of this package).

    Parameters
    ----------
    controller : callable or Skill
        ``policy(obs) -> action``; a policy with ``reset(seed)`` is reset first.
    env : gymnasium.Env
    seed : int, optional
        Passed to ``env.reset``.
    options : dict, optional
        Reset options (``{"start_angle_deg": 30}``).
    logger : McapLogger, optional
        Receives every step (scan, pose, stimuli, responses and, for a skill, SRU firing).
    max_steps : int, optional
        Stop earlier than the environment's time limit.

    Notes
    -----
    The episode's behaviours are wrappers over ``env`` (:mod:`robot.wrappers`): the time
    limit (Gymnasium's ``TimeLimit`` of ``max_episode_steps``, unless ``env`` has one), the
    trajectory record and, with ``logger``, the MCAP recorder.

    Returns
    -------
    EpisodeResult
    """
    from .wrappers import McapRecorder, RecordTrajectory, time_limited

    policy, skill, cols = as_policy(controller, env)
    if hasattr(controller, "reset") and callable(controller.reset) and skill is None:
        controller.reset(seed)
    record = RecordTrajectory(time_limited(env))
    # a controller that names its active skill (planner.composite.CompositePolicy) logs it
    active = ((lambda: controller.active_skill)
              if isinstance(getattr(type(controller), "active_skill", None), property) else None)
    recorder = None if logger is None else McapRecorder(record, logger, skill, cols,
                                                        active=active)
    episode: Any = record if recorder is None else recorder
    obs, info = episode.reset(seed=seed, options=options)
    total = 0.0
    steps = 0
    while True:
        action = np.asarray(policy(obs), dtype=np.float64)
        obs, reward, term, trunc, info = episode.step(action)
        steps += 1
        total += float(reward)
        if term or trunc or (max_steps is not None and steps >= max_steps):
            success, failure = bool(info["success"]), bool(info["failure"])
            reason = info["reason"] or ("step limit" if not (term or trunc) else "")
            break
    if recorder is not None:
        recorder.end_episode(info, reason)
    return EpisodeResult(
        success,
        failure,
        reason,
        steps,
        float(info["time"]),
        total,
        float(info["progress"]),
        record.trajectory,
    )


def heading_reversals(trajectory: Trajectory, threshold_deg: float = 5.0) -> int:
    """Number of reversals of the turning direction, with hysteresis.

    The heading's running extreme is followed; a reversal is counted when the heading
    comes back from it by more than ``threshold_deg`` (so sensor-noise wiggles do not count).
    """
    th = np.asarray(trajectory.theta, dtype=np.float64)
    if th.size < 3:
        return 0
    thr = math.radians(threshold_deg)
    count = 0
    direction = 0  # +1 turning left, -1 turning right, 0 not yet known
    hi = lo = ext = float(th[0])
    for v in th[1:].tolist():
        if direction == 0:
            hi, lo = max(hi, v), min(lo, v)
            if v - lo > thr:
                direction, ext = 1, v
            elif hi - v > thr:
                direction, ext = -1, v
        elif direction == 1:
            if v > ext:
                ext = v
            elif ext - v > thr:
                count, direction, ext = count + 1, -1, v
        elif v < ext:
            ext = v
        elif v - ext > thr:
            count, direction, ext = count + 1, 1, v
    return count


def zigzag(trajectory: Trajectory, threshold_deg: float = 5.0) -> float:
    """The zig-zag figure: heading reversals per metre of path.

    A controller that sweeps from wall to wall reverses its turning direction at every
    sweep; a straight, smooth pass has none (a single turn, such as the hallway's right
    turn, adds none either).  See :func:`heading_reversals` for the counting.

    Parameters
    ----------
    trajectory : Trajectory
    threshold_deg : float
        Smallest swing (degrees) that counts.

    Returns
    -------
    float
        Reversals per metre (0 for a path shorter than 1 cm).
    """
    length = trajectory.path_length
    if length < 0.01:
        return 0.0
    return heading_reversals(trajectory, threshold_deg) / length


def lateral_sweep(trajectory: Trajectory, axis: float = 0.0) -> float:
    """How far the path swings from side to side: the standard deviation (m) of the position
    across the direction ``axis``, over the samples of the trajectory.

    :func:`zigzag` counts swings and not their size: a path that wobbles by a few
    centimetres and one that sweeps from wall to wall can reverse as often.  Across a
    straight hallway along x (``axis=0``) this is the spread of ``y``.

    Parameters
    ----------
    trajectory : Trajectory
    axis : float
        Direction of travel (rad) the sweep is measured across.

    Returns
    -------
    float
        Metres (0 for fewer than 2 samples).
    """
    pose = np.asarray(trajectory.pose, dtype=np.float64)
    if pose.shape[0] < 2:
        return 0.0
    lateral = pose[:, 1] * math.cos(axis) - pose[:, 0] * math.sin(axis)
    return float(lateral.std())


def command_variation(trajectory: Trajectory, response: int | str = 0) -> float:
    """How much the commands zig-zag: the total variation of one response per metre of path,
    ``sum |a[k+1] - a[k]| / path length``.

    :func:`zigzag` and :func:`lateral_sweep` read the path; this reads the actions (the
    paper's "less zig-zag actions").  A skill whose command flips with every wiggle of the
    laser's noise scores high even where its path is straight; a smooth controller scores
    low even when it sweeps slowly from wall to wall.

    Parameters
    ----------
    trajectory : Trajectory
    response : int or str
        The response's column or name (default: the first, the turn rate).

    Returns
    -------
    float
        Response units per metre (0 for a path shorter than 1 cm or fewer than 2 steps).
    """
    if isinstance(response, str):
        if response not in trajectory.response_names:
            raise ValueError(f"command_variation: expected a response among "
                             f"{list(trajectory.response_names)}, but got {response!r}")
        response = trajectory.response_names.index(response)
    actions = np.asarray(trajectory.actions, dtype=np.float64)
    if isinstance(response, bool) or not isinstance(response, (int, np.integer)):
        raise TypeError(f"command_variation: expected a response name or column index, but "
                        f"got {response!r}")
    if not 0 <= response < actions.shape[1]:
        raise ValueError(f"command_variation: expected a response column in "
                         f"[0, {actions.shape[1]}), but got {response}")
    length = trajectory.path_length
    if length < 0.01 or actions.shape[0] < 2:
        return 0.0
    return float(np.abs(np.diff(actions[:, response])).sum() / length)
