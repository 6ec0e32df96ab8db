"""The record of one run: poses, stimuli and commands at the control rate."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rulebase.types import FloatArray

__all__ = ["Trajectory", "TrajectoryRecorder"]


@dataclass(frozen=True, slots=True)
class Trajectory:
    """Poses, stimuli and commands of one run (``n`` control steps).

    Attributes
    ----------
    t : ndarray of shape (n + 1,)
        Times (s), from 0 at the reset.
    pose : ndarray of shape (n + 1, 3)
        ``x, y, theta`` (m, m, rad; theta unwrapped, continuous).
    stimuli : ndarray of shape (n + 1, p)
        The observation at each time (float64 copy of the float32 observation).
    actions : ndarray of shape (n, 2)
        The command given at step ``k`` (``turn_rate, speed``, after clipping to the
        action space), which moved the robot from ``pose[k]`` to ``pose[k + 1]``.
    stimulus_names, response_names : tuple of str
    """

    t: FloatArray
    pose: FloatArray
    stimuli: FloatArray
    actions: FloatArray
    stimulus_names: tuple[str, ...]
    response_names: tuple[str, ...]

    @property
    def n_steps(self) -> int:
        return int(self.actions.shape[0])

    @property
    def x(self) -> FloatArray:
        return self.pose[:, 0]

    @property
    def y(self) -> FloatArray:
        return self.pose[:, 1]

    @property
    def theta(self) -> FloatArray:
        return self.pose[:, 2]

    @property
    def path_length(self) -> float:
        """Length of the travelled path (m)."""
        d = np.diff(self.pose[:, :2], axis=0)
        return float(np.hypot(d[:, 0], d[:, 1]).sum())

    def column(self, name: str) -> FloatArray:
        """A stimulus (length n + 1) or response (length n) by name."""
        if name in self.stimulus_names:
            return self.stimuli[:, self.stimulus_names.index(name)]
        if name in self.response_names:
            return self.actions[:, self.response_names.index(name)]
        raise KeyError(
            "trajectory column: expected one of "
            f"{list(self.stimulus_names + self.response_names)}, "
            f"but got {name!r}"
        )


class TrajectoryRecorder:
    """Collects a trajectory step by step (cheap appends; arrays built on demand)."""

    def __init__(self, stimulus_names: tuple[str, ...], response_names: tuple[str, ...]) -> None:
        self.stimulus_names = stimulus_names
        self.response_names = response_names
        self.clear()

    def clear(self) -> None:
        self._t: list[float] = []
        self._pose: list[tuple[float, float, float]] = []
        self._obs: list[FloatArray] = []
        self._act: list[tuple[float, float]] = []
        self._cache: Trajectory | None = None

    def start(self, t: float, pose: tuple[float, float, float], obs: FloatArray) -> None:
        self.clear()
        self._t.append(t)
        self._pose.append(pose)
        self._obs.append(obs)

    def add(
        self,
        action: tuple[float, float],
        t: float,
        pose: tuple[float, float, float],
        obs: FloatArray,
    ) -> None:
        self._act.append(action)
        self._t.append(t)
        self._pose.append(pose)
        self._obs.append(obs)
        self._cache = None

    def build(self) -> Trajectory:
        if self._cache is None:
            p = len(self.stimulus_names)
            self._cache = Trajectory(
                t=np.array(self._t, dtype=np.float64),
                pose=np.array(self._pose, dtype=np.float64).reshape(-1, 3),
                stimuli=np.array(self._obs, dtype=np.float64).reshape(-1, p),
                actions=np.array(self._act, dtype=np.float64).reshape(-1, 2),
                stimulus_names=self.stimulus_names,
                response_names=self.response_names,
            )
        return self._cache
