"""Behaviours of an episode as Gymnasium wrappers.

:func:`robot.simulate.run_episode` composes them over a task's environment, as
Gymnasium's own :class:`~gymnasium.wrappers.TimeLimit` and
:class:`~gymnasium.wrappers.RecordEpisodeStatistics` are composed:

- :func:`time_limited`: Gymnasium's ``TimeLimit`` with the environment's
  ``max_episode_steps`` (the steps of its ``time_limit``; the registrations in
  :mod:`robot._registry` carry the same count for their default limits), unless the
  environment is already time-limited;
- :class:`RecordTrajectory`: the :class:`~robot.trajectory.Trajectory` of the episode
  (times, poses, observations and the clipped commands);
- :class:`McapRecorder`: every step of the episode to a
  :class:`~robot.mcap_log.McapLogger` (scan, pose, stimuli, command and, for a skill, its
  SRU firing), with the episode's start and end.

Examples
--------
>>> from robot.envs import make_env
>>> env = RecordTrajectory(time_limited(make_env("hallway", time_limit=0.5)))
>>> obs, info = env.reset(seed=0, options={"start_angle_deg": 0})
>>> done = False
>>> while not done:
...     obs, reward, terminated, truncated, info = env.step([0.0, 0.3])
...     done = terminated or truncated
>>> env.trajectory.n_steps, info["reason"]
(5, 'time limit')
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium
import numpy as np
from gymnasium.wrappers import TimeLimit

from rulebase.types import FloatArray

from .trajectory import Trajectory, TrajectoryRecorder

__all__ = ["McapRecorder", "RecordTrajectory", "time_limited"]

_Step = tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]


def time_limited(env: gymnasium.Env) -> gymnasium.Env:
    """``env`` under Gymnasium's ``TimeLimit`` of ``env.unwrapped.max_episode_steps`` steps.

    An environment that already has a ``TimeLimit`` among its wrappers (from
    ``gymnasium.make`` and its registration's ``max_episode_steps``) is returned as it is.
    """
    e: Any = env
    while isinstance(e, gymnasium.Wrapper):
        if isinstance(e, TimeLimit):
            return env
        e = e.env
    return TimeLimit(env, max_episode_steps=int(env.unwrapped.max_episode_steps))


class RecordTrajectory(gymnasium.Wrapper):
    """Records the episode's :class:`~robot.trajectory.Trajectory`.

    At the reset and after every step it records the time and pose (``info["time"]``,
    ``info["pose"]``) and the observation (as float64); with every step the command as
    the environment applies it (clipped to the action space).

    Attributes
    ----------
    trajectory : Trajectory
        The episode since the last reset.
    """

    def __init__(self, env: gymnasium.Env) -> None:
        super().__init__(env)
        base = env.unwrapped
        self._recorder = TrajectoryRecorder(
            tuple(v.name for v in base.stimuli), tuple(v.name for v in base.responses)
        )
        space = env.action_space
        self._lo = np.asarray(space.low, dtype=np.float64)
        self._hi = np.asarray(space.high, dtype=np.float64)

    @property
    def trajectory(self) -> Trajectory:
        return self._recorder.build()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._recorder.start(float(info["time"]), info["pose"], np.asarray(obs, np.float64))
        return obs, info

    def step(self, action: Any) -> _Step:
        obs, reward, terminated, truncated, info = self.env.step(action)
        a = np.minimum(np.maximum(np.asarray(action, dtype=np.float64).reshape(-1), self._lo),
                       self._hi)
        self._recorder.add(
            (float(a[0]), float(a[1])), float(info["time"]), info["pose"],
            np.asarray(obs, np.float64),
        )
        return obs, reward, terminated, truncated, info


class McapRecorder(gymnasium.Wrapper):
    """Writes the episode to an MCAP log.

    ``reset`` logs the episode's start (and the world, the first time), every ``step``
    the state after it with the command and, for a skill, the SRU firing strengths of the
    observation the command was computed from.  The episode's end is logged when a step
    terminates or truncates it, or by :meth:`end_episode` when the caller stops earlier.

    Parameters
    ----------
    env : gymnasium.Env
    logger : McapLogger
    skill : Skill, optional
        The controller, for ``/sru_firing``.
    columns : array of int, optional
        The observation's columns of the skill's stimuli (required with ``skill``).
    active : callable, optional
        ``active() -> str or None``: the skill that gave the action, for ``/active_skill``.
    """

    def __init__(
        self,
        env: gymnasium.Env,
        logger: Any,
        skill: Any = None,
        columns: Any = None,
        active: Any = None,
    ) -> None:
        super().__init__(env)
        if skill is not None and columns is None:
            raise ValueError("McapRecorder: expected the skill's observation columns, but got "
                             "None")
        self.logger = logger
        self.skill = skill
        self.columns = columns
        self.active = active
        self._obs: FloatArray | None = None
        self._open = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        self.logger.start_episode(self.env.unwrapped, options or {})
        self._obs = obs
        self._open = True
        return obs, info

    def step(self, action: Any) -> _Step:
        firing = (
            self.skill.firing(np.asarray(self._obs, dtype=np.float64)[self.columns])
            if self.skill is not None
            else None
        )
        active = None if self.active is None else self.active()
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._obs = obs
        self.logger.log_step(self.env.unwrapped, np.asarray(action, dtype=np.float64),
                             firing=firing, skill=self.skill, active=active)
        if terminated or truncated:
            self.end_episode(info, info["reason"] or "")
        return obs, reward, terminated, truncated, info

    def end_episode(self, info: dict[str, Any], reason: str) -> None:
        """Log the episode's end from the last step's ``info`` (once per episode)."""
        if self._open:
            self._open = False
            self.logger.end_episode(
                self.env.unwrapped, bool(info["success"]), bool(info["failure"]), reason
            )
