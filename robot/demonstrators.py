"""Demonstrators that play the paper's human, and the recording of demonstrations.

- :class:`HallwayDemonstrator`: "when the robot nears a wall, it turns toward the other
  side".  Near a wall it turns away until its heading is ``swing_deg`` past the corridor's
  axis, then goes straight across, so that it zig-zags down the hallway like the paper's
  Fig. 11a.  When the way ahead closes (the end wall) it turns toward the more open side,
  which makes the right turn at the end; past 45 degrees to the right it takes the turn
  leg's axis as its reference.
- :class:`OrbitFollower`: keeps the obstacle on its right at about ``distance`` m, with
  human-like noise: a slowly varying (Ornstein-Uhlenbeck) error on the turn rate and the
  speed, and a reaction delay of one control step.

Both are callables ``policy(obs) -> action`` (``action = [turn_rate, speed]``) with a seed
and ``reset(seed=None)``.  Like a person's, their commands depend on the stimuli plus a
little state (the sweep under way, the slowly varying error, the reaction delay), so a
network learned from their recordings reproduces them only approximately.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rulebase.types import FloatArray

__all__ = [
    "DEFAULT_START_ANGLES",
    "HallwayDemonstrator",
    "OrbitFollower",
    "make_demonstrator",
    "record_demonstrations",
]

DEFAULT_START_ANGLES: dict[str, tuple[float, ...]] = {
    "hallway": (0.0, 30.0, 60.0, -30.0, -45.0, -60.0, 45.0),
    "circle": (0.0, 20.0, -20.0),
    "ellipse": (0.0, 20.0, -20.0),
}


class HallwayDemonstrator:
    """The hallway rule, with a person's follow-through and a little noise.

    Once a wall is nearer than ``near`` it sweeps toward the other side until its heading
    is past the swing (about ``swing_deg``, varied per sweep), then goes straight: the
    sweep's state is its only memory (``reset`` clears it).

    Parameters
    ----------
    seed : int or None
        Seed of the noise.
    near : float
        A wall closer than this (m, minimum laser range on that side) makes it turn away.
    swing_deg : float
        It turns away until the heading is this far past the axis (degrees).
    front : float
        When the centre range is below this (m) it turns toward the more open side.
    turn_rate : float
        Turn rate while turning away (rad/s).
    speed, turn_speed : float
        Speed when going straight and when turning (m/s).
    noise : float
        Standard deviation of the turn-rate noise (rad/s) per step.
    follow_through : bool
        True: the sweep described above.  False: the paper's rule as worded, memoryless
        ("when the robot approaches a wall, it turns toward the other side"): it turns away
        while a wall is nearer than ``near`` and goes straight otherwise, and when the way
        ahead closes (centre range below ``front`` with a side open beyond 1 m) it turns
        toward the more open side.  Its turns are then a function of the stimuli, which a
        feed-forward skill can learn.
    graded : bool
        With ``follow_through=False``: the rule read as a person steers, the nearer the
        wall the harder the turn away.  The turn rate grows linearly from 0 when the nearer
        wall is at ``near`` to ``turn_rate`` at ``close`` (and the speed falls from ``speed``
        to ``turn_speed``), minus ``align`` times the heading (a person also turns back
        toward the hallway's direction); the end-wall rule is unchanged.  Experiment 1 uses
        it (see :mod:`robot.experiments.experiment1`).
    close : float
        The wall distance (m) at which a graded turn is at full rate.
    align : float
        Gain of the graded rule's heading term (rad/s per rad).
    """

    def __init__(
        self,
        seed: int | None = 0,
        near: float = 0.7,
        swing_deg: float = 22.0,
        front: float = 1.4,
        turn_rate: float = 1.0,
        speed: float = 0.5,
        turn_speed: float = 0.3,
        noise: float = 0.03,
        follow_through: bool = True,
        graded: bool = False,
        close: float = 0.45,
        align: float = 0.0,
    ) -> None:
        self.seed = seed
        self.follow_through = bool(follow_through)
        self.graded = bool(graded)
        self.close = float(close)
        self.align = float(align)
        self.near = float(near)
        self.swing = math.radians(swing_deg)
        self.front = float(front)
        self.turn_rate = float(turn_rate)
        self.speed = float(speed)
        self.turn_speed = float(turn_speed)
        self.noise = float(noise)
        if self.graded and not self.close < self.near:
            raise ValueError(f"HallwayDemonstrator close: expected less than near {near!r}, "
                             f"but got {close!r}")
        self.reset(seed)

    def reset(self, seed: int | None = None) -> None:
        """Restart the noise (from ``seed``, or the constructor's seed)."""
        self._rng = np.random.default_rng(self.seed if seed is None else seed)
        self._mode = 0  # +1 sweeping left, -1 sweeping right, 0 straight
        self._target = self.swing

    def __call__(self, obs: Any) -> FloatArray:
        right, left, centre, heading = (float(v) for v in np.asarray(obs, dtype=np.float64)[:4])
        if not self.follow_through:
            if self.graded:
                return self._graded(right, left, centre, heading)
            return self._memoryless(right, left, centre)
        if heading < -0.25 * math.pi:  # past the right turn: the leg's axis is -90 degrees
            heading += 0.5 * math.pi
        turn, speed = 0.0, self.speed
        if centre < self.front:
            # the way ahead closes: turn toward the more open side
            turn = -self.turn_rate if right >= left else self.turn_rate
            speed = self.turn_speed
            self._mode = 0
        else:
            if self._mode == 0:
                # a wall is near: start a sweep toward the other side, to a swing that
                # varies a little from sweep to sweep, as a person's would
                if right < self.near and right <= left and heading < self.swing:
                    self._mode = 1
                elif left < self.near and heading > -self.swing:
                    self._mode = -1
                if self._mode:
                    self._target = self.swing * float(
                        np.clip(1.0 + 0.2 * self._rng.normal(), 0.6, 1.4)
                    )
            if self._mode == 1 and heading >= self._target:
                self._mode = 0
            elif self._mode == -1 and heading <= -self._target:
                self._mode = 0
            if self._mode:
                turn, speed = self._mode * self.turn_rate, self.turn_speed
        turn += float(self._rng.normal(0.0, self.noise))
        return np.array([turn, speed])

    def _memoryless(self, right: float, left: float, centre: float) -> FloatArray:
        """The paper's rule as it is worded, a function of the current stimuli only."""
        turn, speed = 0.0, self.speed
        if centre < self.front and (right > 1.0 or left > 1.0):
            turn = -self.turn_rate if right >= left else self.turn_rate
            speed = self.turn_speed
        elif right < self.near and right <= left:
            turn, speed = self.turn_rate, self.turn_speed
        elif left < self.near:
            turn, speed = -self.turn_rate, self.turn_speed
        turn += float(self._rng.normal(0.0, self.noise))
        return np.array([turn, speed])

    def _graded(self, right: float, left: float, centre: float, heading: float) -> FloatArray:
        """The rule as a person steers: the nearer the wall, the harder the turn away."""
        if centre < self.front and (right > 1.0 or left > 1.0):
            turn = -self.turn_rate if right >= left else self.turn_rate
            speed = self.turn_speed
        else:
            f = min(1.0, max(0.0, (self.near - min(right, left)) / (self.near - self.close)))
            away = 1.0 if right <= left else -1.0
            turn = float(np.clip(away * self.turn_rate * f - self.align * heading,
                                 -self.turn_rate, self.turn_rate))
            share = abs(turn) / self.turn_rate if self.turn_rate > 0 else 0.0
            speed = self.speed - (self.speed - self.turn_speed) * share
        turn += float(self._rng.normal(0.0, self.noise))
        return np.array([turn, speed])


class OrbitFollower:
    """Travel around an obstacle kept on the right, at about ``distance`` m, like a person.

    Parameters
    ----------
    seed : int or None
    distance : float
        Wanted distance to the obstacle's edge (m).
    speed : float
        Mean speed (m/s).
    k_distance, k_heading : float
        Turn-rate gains on the distance error (rad/s per m) and on the heading relative
        to the edge (rad/s per rad).
    noise : float
        Stationary standard deviation of the turn-rate error (rad/s).
    tau : float
        Correlation time of that error (s).
    dt : float
        Control period (s).
    max_turn : float
        Largest turn rate it commands (rad/s).
    """

    def __init__(
        self,
        seed: int | None = 0,
        distance: float = 0.8,
        speed: float = 0.45,
        k_distance: float = 1.2,
        k_heading: float = 1.6,
        noise: float = 0.2,
        tau: float = 1.5,
        dt: float = 0.1,
        max_turn: float = 1.2,
    ) -> None:
        self.seed = seed
        self.distance = float(distance)
        self.speed = float(speed)
        self.k_distance = float(k_distance)
        self.k_heading = float(k_heading)
        self.noise = float(noise)
        self.tau = float(tau)
        self.dt = float(dt)
        self.max_turn = float(max_turn)
        self.reset(seed)

    def reset(self, seed: int | None = None) -> None:
        """Restart the noise (from ``seed``, or the constructor's seed)."""
        self._rng = np.random.default_rng(self.seed if seed is None else seed)
        self._err = 0.0
        self._speed_err = 0.0
        self._last: FloatArray | None = None

    def __call__(self, obs: Any) -> FloatArray:
        o = np.asarray(obs, dtype=np.float64)
        dist, rel = float(o[-2]), float(o[-1])
        a = math.exp(-self.dt / self.tau)
        s = math.sqrt(1.0 - a * a)
        self._err = a * self._err + s * self.noise * float(self._rng.normal())
        self._speed_err = a * self._speed_err + s * 0.05 * float(self._rng.normal())
        # obstacle on the right: too far -> turn right (negative); turned away (rel > 0) -> right
        turn = -self.k_distance * (dist - self.distance) - self.k_heading * rel + self._err
        turn = min(max(turn, -self.max_turn), self.max_turn)
        now = np.array([turn, max(0.05, self.speed + self._speed_err)])
        out = now if self._last is None else self._last  # one step of reaction time
        self._last = now
        return out


def make_demonstrator(task: str, seed: int | None = 0, **params: Any) -> Any:
    """The demonstrator of ``task`` (``hallway``, ``circle``, ``ellipse``)."""
    if task == "hallway":
        return HallwayDemonstrator(seed=seed, **params)
    if task in ("circle", "ellipse"):
        return OrbitFollower(seed=seed, **params)
    raise ValueError(
        f"demonstrator task: expected 'hallway', 'circle' or 'ellipse', but got {task!r}"
    )


def record_demonstrations(
    task: str,
    seconds: float = 120.0,
    seed: int = 0,
    start_angles: tuple[float, ...] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    demonstrator: Any = None,
    logger: Any = None,
) -> tuple[FloatArray, FloatArray, tuple[str, ...]]:
    """Record ``seconds`` of demonstrations at 10 Hz.

    Episodes start from each of ``start_angles`` in turn (degrees; see the envs' reset
    options) until enough samples are recorded; episode ``k`` uses seed ``seed + k``.  An
    episode that ends in failure is dropped (a person's demonstration does not crash), with a
    warning; the last episode is cut at the wanted length.

    Parameters
    ----------
    task : {"hallway", "circle", "ellipse"}
    seconds : float
        Total demonstration time (s).
    seed : int
    start_angles : tuple of float, optional
        Default: :data:`DEFAULT_START_ANGLES` of the task.
    env_kwargs : dict, optional
        Passed to the environment (e.g. ``{"scale": 0.6}``).
    demonstrator : callable, optional
        A policy with ``reset(seed)``; default :func:`make_demonstrator`.
    logger : McapLogger or RosbagLogger, optional
        Receives every episode through ``start_episode``, ``log_step`` and, for the
        episodes kept, ``end_episode`` (a dropped episode is not ended: a
        :class:`~robot.bags.RosbagLogger` leaves it out).

    Returns
    -------
    X : ndarray of shape (n, p)
        Stimuli, in the environment's stimulus order.
    Y : ndarray of shape (n, 2)
        The commands (``turn_rate, speed``) given in response.
    names : tuple of str
        The ``p + 2`` column names, stimuli first.
    """
    import warnings

    from .envs import make_env

    if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds > 0):
        raise ValueError(f"seconds: expected a number > 0, but got {seconds!r}")
    angles = DEFAULT_START_ANGLES.get(task, (0.0,)) if start_angles is None else tuple(start_angles)
    if not angles:
        raise ValueError("start_angles: expected at least one angle, but got none")
    env = make_env(task, **(env_kwargs or {}))
    policy = demonstrator if demonstrator is not None else make_demonstrator(task, seed)
    n_wanted = round(seconds / env.dt)
    xs: list[FloatArray] = []
    ys: list[FloatArray] = []
    total = 0
    k = 0
    failures = 0
    while total < n_wanted:
        if failures > 20 and not xs:
            raise RuntimeError(
                f"record_demonstrations: the {task} demonstrator failed 20 times in a row"
            )
        obs, _ = env.reset(seed=seed + k, options={"start_angle_deg": angles[k % len(angles)]})
        policy.reset(seed + k)
        if logger is not None:
            logger.start_episode(env, {"start_angle_deg": angles[k % len(angles)]})
        ex, ey = [], []
        while True:
            a = np.clip(np.asarray(policy(obs), dtype=np.float64), env._alo, env._ahi)
            ex.append(obs.astype(np.float64))
            ey.append(a)
            obs, _r, term, trunc, info = env.step(a)
            if logger is not None:
                logger.log_step(env, a)
            if term or trunc:
                break
            if total + len(ex) >= n_wanted:
                break
        k += 1
        if info.get("failure"):
            failures += 1
            warnings.warn(
                f"demonstration episode {k - 1} of {task} ended in failure "
                f"({info['reason']}); dropped",
                RuntimeWarning,
                stacklevel=2,
            )
            continue
        failures = 0
        if logger is not None:
            logger.end_episode(env, bool(info["success"]), False, info["reason"] or "")
        take = min(len(ex), n_wanted - total)
        xs.append(np.array(ex[:take]))
        ys.append(np.array(ey[:take]))
        total += take
    names = tuple(v.name for v in env.stimuli) + tuple(v.name for v in env.responses)
    return np.vstack(xs), np.vstack(ys), names
