"""The robot's tasks as Gymnasium vector environments: N robots stepped in one call.

``gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` returns a
:class:`RobotVectorEnv` for each id of :mod:`robot.envs`.  Each robot is a sub-environment
of the task (its own pymunk space and body, its own seeded ``np_random``, its own
trajectory record); one :meth:`RobotVectorEnv.step` moves every robot's body, then casts
all the robots' beams in one numpy pass (:meth:`robot.laser.RayCaster.scan_many`),
computes the stimuli as arrays (the task's ``_stimuli_many``) and judges each robot with
the single environment's code (``_conclude``).  Robot ``i``'s episode is bit-identical to
the same episode of ``gymnasium.make(id)`` with the same seed and actions.

Autoreset follows Gymnasium 1.x (:class:`gymnasium.vector.AutoresetMode`):

- ``NEXT_STEP`` (default): the step after a robot's episode ends resets that robot (its
  action is ignored; reward 0, not terminated, not truncated, the reset's info);
- ``SAME_STEP``: the robot is reset in the step that ends its episode; the last observation
  and info are in ``info["final_obs"]`` and ``info["final_info"]``;
- ``DISABLED``: reset robots yourself with ``reset(options={"reset_mask": mask})``.

``reset(seed=s)`` seeds robot ``i`` with ``s + i`` (a list: one seed per robot).  Options
go to every robot's reset, except ``reset_mask`` (bool, shape (N,): which robots to reset)
and ``env_options`` (a sequence of N dicts or None: one robot's options each).

Infos are dicts of arrays with a ``_key`` mask each, as Gymnasium's vector environments
give them; ``info["pose"]`` is an array of shape (N, 3).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from operator import itemgetter
from typing import Any, ClassVar

import numpy as np
from gymnasium.spaces import Box
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .envs import (
    CircleTravelEnv,
    EllipseTravelEnv,
    HallwayObstacleEnv,
    HallwayPassEnv,
    RobotEnv,
)

__all__ = [
    "CircleTravelVectorEnv",
    "EllipseTravelVectorEnv",
    "HallwayObstacleVectorEnv",
    "HallwayPassVectorEnv",
    "RobotVectorEnv",
]

_INFO_KEYS = ("success", "failure", "reason", "time", "pose", "progress")
_INFO_ITEMS = itemgetter(*_INFO_KEYS)
#: The info of a robot that gave none this step (its ``_key`` masks are False).
_EMPTY_INFO: dict[str, Any] = {
    "success": False,
    "failure": False,
    "reason": None,
    "time": 0.0,
    "pose": (0.0, 0.0, 0.0),
    "progress": 0.0,
}


def _episode_limit(max_episode_steps: Any) -> int | None:
    """``max_episode_steps`` checked: an int >= 1, or None."""
    if max_episode_steps is not None and (
        isinstance(max_episode_steps, bool)
        or not isinstance(max_episode_steps, (int, np.integer))
        or max_episode_steps < 1
    ):
        raise ValueError(
            f"max_episode_steps: expected an int >= 1 or None, but got {max_episode_steps!r}"
        )
    return None if max_episode_steps is None else int(max_episode_steps)


def _autoreset_mode(autoreset_mode: Any) -> AutoresetMode:
    """``autoreset_mode`` checked, as an :class:`~gymnasium.vector.AutoresetMode`."""
    try:
        return AutoresetMode(autoreset_mode)
    except ValueError:
        raise ValueError(
            f"autoreset_mode: expected one of {[m.value for m in AutoresetMode]}, but got "
            f"{autoreset_mode!r}"
        ) from None


class RobotVectorEnv(VectorEnv):
    """``num_envs`` robots of one task, stepped together.

    Parameters
    ----------
    num_envs : int
        Robots (>= 1).
    max_episode_steps : int or None
        Truncate a robot's episode after this many steps (as Gymnasium's ``TimeLimit``,
        which ``gymnasium.make`` adds to the single environment); ``make_vec`` passes the
        registered value.
    autoreset_mode : AutoresetMode or str
        See the module's docstring.
    **kwargs : Any
        Passed to every robot's environment (``env_class``).

    Attributes
    ----------
    envs : list of RobotEnv
        The robots' single environments (read their ``trajectory``, ``pose``, ...).
    """

    env_class: ClassVar[type[RobotEnv]]

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **kwargs: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or (
            num_envs < 1
        ):
            raise ValueError(f"num_envs: expected an int >= 1, but got {num_envs!r}")
        max_episode_steps = _episode_limit(max_episode_steps)
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self._setup([self.env_class(**kwargs) for _ in range(int(num_envs))],
                    max_episode_steps)

    @classmethod
    def from_envs(
        cls,
        envs: Sequence[RobotEnv],
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.DISABLED,
    ) -> RobotVectorEnv:
        """A vector environment over existing single environments ``envs`` of one task.

        The robots are ``envs`` themselves (each keeps its pymunk body, ``np_random`` and
        record); the first one's laser, world and stimuli are used for all of them, so they
        must be of one class with equal worlds, lasers, robots and task settings.  Called
        on :class:`RobotVectorEnv` the class is the task's (e.g.
        :class:`HallwayPassVectorEnv`); on a task's class the environments must be of its
        ``env_class``.  ``autoreset_mode`` defaults to ``DISABLED``: the caller resets
        robots (:meth:`reset_rows`).

        Raises
        ------
        ValueError
            If ``envs`` is empty, mixes classes or settings, or is not of a robot task.
        """
        envs = list(envs)
        if not envs:
            raise ValueError("envs: expected at least one RobotEnv, but got none")
        kind = type(envs[0])
        if not isinstance(envs[0], RobotEnv):
            raise ValueError(f"envs: expected RobotEnv instances, but got {kind.__name__}")
        if cls is RobotVectorEnv:
            match = [c for c in _VECTOR_CLASSES if issubclass(kind, c.env_class)]
            if not match:
                raise ValueError(f"envs: expected environments of a robot task "
                                 f"({[c.env_class.__name__ for c in _VECTOR_CLASSES]}), but got "
                                 f"{kind.__name__}")
            cls = match[0]
        elif not issubclass(kind, cls.env_class):
            raise ValueError(f"envs: expected {cls.env_class.__name__} environments for "
                             f"{cls.__name__}, but got {kind.__name__}")
        settings = _settings(envs[0])
        for j, e in enumerate(envs[1:], 1):
            if type(e) is not kind:
                raise ValueError(f"envs: expected every environment of class {kind.__name__}, "
                                 f"but envs[{j}] is {type(e).__name__}")
            if e is envs[0] or any(e is f for f in envs[:j]):
                raise ValueError(f"envs: expected distinct environments, but envs[{j}] repeats "
                                 "one before it")
            other = _settings(e)
            diff = sorted(k for k in settings.keys() | other.keys()
                          if k not in settings or k not in other
                          or not _same(settings[k], other[k]))
            if diff:
                raise ValueError(f"envs: expected one task's settings for every robot, but "
                                 f"envs[{j}] differs from envs[0] in {diff}")
        max_episode_steps = _episode_limit(max_episode_steps)
        self = cls.__new__(cls)
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self._setup(envs, max_episode_steps)
        return self

    def _setup(self, envs: list[RobotEnv], max_episode_steps: int | None) -> None:
        """The state common to :meth:`__init__` and :meth:`from_envs` (robots ``envs``)."""
        self.num_envs = len(envs)
        self.max_episode_steps = max_episode_steps
        self.envs: list[RobotEnv] = envs
        proto = self.envs[0]
        self._proto = proto
        self.render_mode = proto.render_mode
        self.metadata = {**proto.metadata, "autoreset_mode": self.autoreset_mode}
        self.single_observation_space = proto.observation_space
        self.single_action_space = proto.action_space
        self.observation_space = batch_space(proto.observation_space, self.num_envs)
        self.action_space = batch_space(proto.action_space, self.num_envs)
        self.stimuli = proto.stimuli
        self.responses = proto.responses
        self._alo, self._ahi = proto._alo, proto._ahi
        n = self.num_envs
        self._obs = np.zeros((n, len(proto.stimuli)), dtype=np.float32)
        self._steps = np.zeros(n, dtype=np.int64)
        self._done = np.zeros(n, dtype=bool)
        self._started = np.zeros(n, dtype=bool)

    # ------------------------------------------------------------------ reset
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(
                    f"reset seed: expected an int, None or {n} seeds, but got {len(seeds)}"
                )
        opts = dict(options or {})
        mask = opts.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(
                    f"reset_mask: expected a bool array of shape ({n},) with a True, but got "
                    f"{options['reset_mask']!r}"
                )
        per_env = opts.pop("env_options", None)
        if per_env is not None and len(per_env) != n:
            raise ValueError(
                f"env_options: expected {n} dicts (or None), but got {len(per_env)}"
            )
        infos: list[dict[str, Any] | None] = [None] * n
        rows = np.flatnonzero(mask).tolist()
        robot_options: list[dict[str, Any] | None] = []
        for i in rows:
            o = dict(opts)
            if per_env is not None and per_env[i] is not None:
                o.update(per_env[i])
            robot_options.append(o or None)
        self._reset_robots(rows, [seeds[i] for i in rows], robot_options, infos)
        self._done[rows] = False
        self._started[rows] = True
        return self._obs.copy(), self._batch_infos(infos)

    def _reset_robots(
        self,
        rows: list[int],
        seeds: Sequence[int | None],
        options: Sequence[dict[str, Any] | None],
        infos: list[dict[str, Any] | None],
    ) -> None:
        """Reset the robots ``rows`` (a seed and options each) and fill their observations
        and ``infos``: each robot's :meth:`RobotEnv.reset`, with the first observations of
        all of them cast together (bit-identical to the robots' own)."""
        envs = [self.envs[i] for i in rows]
        if type(self._proto).reset is not RobotEnv.reset:  # a reset of its own: one by one
            for i, e, sd, o in zip(rows, envs, seeds, options, strict=True):
                self._obs[i], infos[i] = e.reset(seed=sd, options=o)
                self._steps[i] = 0
            return
        done = 0
        try:
            for e, sd, o in zip(envs, seeds, options, strict=True):
                e._reset_state(sd, o)
                done += 1
        finally:  # (a refused start still leaves the robots before it reset)
            if done:
                self._observe_reset(rows[:done], envs[:done], infos)

    def _observe_reset(
        self, rows: list[int], envs: list[RobotEnv], infos: list[dict[str, Any] | None]
    ) -> None:
        """The first observations of robots just placed by ``_reset_state``, cast together."""
        poses = [e.sim.pose for e in envs]
        pose = np.array(poses)
        rngs = [e.np_random for e in envs]
        ranges = self._proto.caster.scan_many(pose[:, 0], pose[:, 1], pose[:, 2], rngs)
        obs = self._proto._clip_observation(self._proto._stimuli_many(pose, ranges, rngs))
        obs64 = obs.astype(np.float64)
        for j, (i, e) in enumerate(zip(rows, envs, strict=True)):
            e.ranges = ranges[j]
            e._obs = obs[j]
            infos[i] = e._reset_info(obs[j], obs64[j])
        self._obs[rows] = obs
        self._steps[rows] = 0

    # ------------------------------------------------------------------- step
    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        n = self.num_envs
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (n, 2) or not np.isfinite(a).all():
            raise ValueError(
                f"actions: expected {n} rows of 2 finite numbers (turn_rate, speed), but got "
                f"shape {a.shape}" + ("" if a.shape != (n, 2) else " with a non-finite value")
            )
        if not self._started.all():
            raise ValueError("step: expected every robot reset first, but some are not")
        a = np.minimum(np.maximum(a, self._alo), self._ahi)
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        infos: list[dict[str, Any] | None] = [None] * n
        if self.autoreset_mode is AutoresetMode.NEXT_STEP:
            resetting = self._done.copy()
            rows = np.flatnonzero(resetting).tolist()
            if rows:
                self._reset_robots(rows, [None] * len(rows), [None] * len(rows), infos)
        else:
            if self._done.any():
                raise ValueError(
                    f"step: expected running robots, but robots "
                    f"{np.flatnonzero(self._done).tolist()} ended their episodes: reset them "
                    "with reset(options={'reset_mask': ...})"
                )
            resetting = np.zeros(n, dtype=bool)
        active = np.flatnonzero(~resetting).tolist()
        if active:
            rows: slice | list[int] = slice(None) if len(active) == n else active
            _o, rewards[rows], terminated[rows], truncated[rows] = self._step_robots(
                active, a[active].tolist(), infos
            )
        done = terminated | truncated
        out: dict[str, Any] = {}
        if self.autoreset_mode is AutoresetMode.SAME_STEP and done.any():
            final_obs = np.full(n, None, dtype=object)
            final_infos: list[dict[str, Any] | None] = [None] * n
            rows = np.flatnonzero(done).tolist()
            for i in rows:
                final_obs[i] = self._obs[i].copy()
                final_infos[i] = infos[i]
            self._reset_robots(rows, [None] * len(rows), [None] * len(rows), infos)
            out["final_obs"] = final_obs
            out["_final_obs"] = done.copy()
            out["final_info"] = self._batch_infos(final_infos)
            out["_final_info"] = done.copy()
            self._done[:] = False
        else:
            self._done = done
        out.update(self._batch_infos(infos))
        return self._obs.copy(), rewards, terminated, truncated, out

    def _step_robots(
        self, active: list[int], acts: list[list[float]], infos: list[dict[str, Any] | None]
    ) -> tuple[np.ndarray, list[float], list[bool], list[bool]]:
        """Step the robots ``active`` (rows, in increasing order) by the clipped commands
        ``acts`` (one ``[turn_rate, speed]`` of floats each): every body moves, then all
        their beams are cast and stimuli computed together, and each robot is judged by its
        own ``_conclude`` (bit-identical to its :meth:`RobotEnv.step`; a single robot is
        observed by its own scan, :meth:`RobotEnv._observe`).  Fills ``infos`` at
        those rows and returns their observations, rewards, terminated and truncated (with
        ``max_episode_steps``)."""
        n = self.num_envs
        if len(active) == 1:  # one robot: its own step's scan (a batch of one costs more)
            e = self.envs[active[0]]
            hit = e.sim.step(*acts[0])
            pose = e.sim.pose
            o, r, te, tr, infos[active[0]] = e._conclude(acts[0], hit, pose, e._observe(pose))
            self._obs[active[0]] = o
            self._steps[active[0]] += 1
            if self.max_episode_steps is not None:
                tr = tr or bool(self._steps[active[0]] >= self.max_episode_steps)
            return o[None, :], [r], [te], [tr]
        envs = self.envs if len(active) == n else [self.envs[i] for i in active]
        hits, poses = [], []
        for e, (w, v) in zip(envs, acts, strict=True):
            sim = e.sim
            hits.append(sim.step(w, v))
            poses.append(sim.pose)
        pose = np.array(poses)
        rngs = [e.np_random for e in envs]
        ranges = self._proto.caster.scan_many(pose[:, 0], pose[:, 1], pose[:, 2], rngs)
        raw = self._proto._stimuli_many(pose, ranges, rngs)
        obs = self._proto._clip_observation(raw)
        obs64 = obs.astype(np.float64)
        self._proto._prepare_judgements(envs, pose)
        out_r, out_te, out_tr = [], [], []
        for j, e in enumerate(envs):
            e.ranges = ranges[j]
            _o, r, te, tr, infos[active[j]] = e._conclude(
                acts[j], hits[j], poses[j], obs[j], obs64[j]
            )
            out_r.append(r)
            out_te.append(te)
            out_tr.append(tr)
        rows: slice | list[int] = slice(None) if len(active) == n else active
        self._obs[rows] = obs
        self._steps[rows] += 1
        if self.max_episode_steps is not None:
            limit = self._steps[rows] >= self.max_episode_steps
            out_tr = [bool(t or lim) for t, lim in zip(out_tr, limit.tolist(), strict=True)]
        return obs, out_r, out_te, out_tr

    def reset_rows(
        self,
        rows: Sequence[int],
        seeds: Sequence[int | None],
        options: Sequence[dict[str, Any] | None],
    ) -> tuple[np.ndarray, list[dict[str, Any]]]:
        """Reset only the robots ``rows`` (distinct, increasing), robot ``rows[j]`` as
        ``envs[rows[j]].reset(seed=seeds[j], options=options[j])`` would.

        Returns their observations (len(rows), n_stimuli) and their infos, one dict per
        robot as the single environment gives it (no ``_key`` masks)."""
        rows = self._check_rows(rows, "reset_rows")
        if len(seeds) != len(rows) or len(options) != len(rows):
            raise ValueError(f"reset_rows: expected a seed and options for each of the "
                             f"{len(rows)} rows, but got {len(seeds)} seeds and "
                             f"{len(options)} options")
        infos: list[dict[str, Any] | None] = [None] * self.num_envs
        self._reset_robots(rows, list(seeds), list(options), infos)
        self._done[rows] = False
        self._started[rows] = True
        return self._obs[rows], [infos[i] for i in rows]  # type: ignore[misc]

    def step_rows(
        self, rows: Sequence[int], actions: Any
    ) -> tuple[np.ndarray, list[float], list[bool], list[bool], list[dict[str, Any]]]:
        """Step only the robots ``rows`` (distinct, increasing), robot ``rows[j]`` by
        ``actions[j]``, as ``envs[rows[j]].step(actions[j])`` would (``max_episode_steps``
        as a ``TimeLimit``); the other robots stand still.  No autoreset: a robot whose
        episode ended must be reset (:meth:`reset_rows`) before it steps again.

        Returns their observations (len(rows), n_stimuli), rewards, terminated and truncated
        (lists), and infos (one dict per robot, as the single environment gives it)."""
        rows = self._check_rows(rows, "step_rows")
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (len(rows), 2) or not np.isfinite(a).all():
            raise ValueError(
                f"step_rows actions: expected {len(rows)} rows of 2 finite numbers (turn_rate, "
                f"speed), but got shape {a.shape}"
                + ("" if a.shape != (len(rows), 2) else " with a non-finite value")
            )
        if not self._started[rows].all() or self._done[rows].any():
            raise ValueError(f"step_rows: expected robots reset and running, but of rows "
                             f"{rows} some are not reset or ended their episodes: reset them "
                             "with reset_rows")
        a = np.minimum(np.maximum(a, self._alo), self._ahi)
        infos: list[dict[str, Any] | None] = [None] * self.num_envs
        obs, r, te, tr = self._step_robots(rows, a.tolist(), infos)
        self._done[rows] = [t or u for t, u in zip(te, tr, strict=True)]
        return obs, r, te, tr, [infos[i] for i in rows]  # type: ignore[misc]

    def _check_rows(self, rows: Sequence[int], what: str) -> list[int]:
        """``rows`` as a list of ints, checked distinct, increasing and in range."""
        out = [int(i) for i in rows]
        if not out or any(b <= a for a, b in itertools.pairwise(out)) or out[0] < 0 or (
            out[-1] >= self.num_envs
        ):
            raise ValueError(f"{what} rows: expected distinct increasing robots in "
                             f"[0, {self.num_envs}), at least one, but got {list(rows)!r}")
        return out

    # ---------------------------------------------------------------- helpers
    def _batch_infos(self, infos: Sequence[dict[str, Any] | None]) -> dict[str, Any]:
        """The robots' info dicts as arrays with ``_key`` masks (None: no info)."""
        n = self.num_envs
        has = np.array([i is not None for i in infos], dtype=bool)
        full = [_EMPTY_INFO if i is None else i for i in infos]
        try:  # every info with every key (the robots' own): the columns in one pass
            cols = dict(zip(_INFO_KEYS, zip(*map(_INFO_ITEMS, full), strict=True), strict=True))
        except KeyError:
            cols = {k: [i.get(k, _EMPTY_INFO[k]) for i in full] for k in _INFO_KEYS}
        out: dict[str, Any] = {
            "success": np.array(cols["success"], dtype=bool),
            "failure": np.array(cols["failure"], dtype=bool),
            "reason": np.array(cols["reason"], dtype=object),
            "time": np.array(cols["time"], dtype=np.float64),
            "pose": np.array(cols["pose"], dtype=np.float64).reshape(n, 3),
            "progress": np.array(cols["progress"], dtype=np.float64),
        }
        for key in _INFO_KEYS:
            out["_" + key] = has.copy()
        return out

    def render(self) -> tuple[Any, ...] | None:
        """The robots' frames (``render_mode="rgb_array"``), else None."""
        if self.render_mode is None:
            return None
        return tuple(e.render() for e in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        for e in self.envs:
            e.close()


class HallwayPassVectorEnv(RobotVectorEnv):
    """:class:`robot.envs.HallwayPassEnv`, N robots at once."""

    env_class = HallwayPassEnv


class CircleTravelVectorEnv(RobotVectorEnv):
    """:class:`robot.envs.CircleTravelEnv`, N robots at once."""

    env_class = CircleTravelEnv


class EllipseTravelVectorEnv(RobotVectorEnv):
    """:class:`robot.envs.EllipseTravelEnv`, N robots at once."""

    env_class = EllipseTravelEnv


class HallwayObstacleVectorEnv(RobotVectorEnv):
    """:class:`robot.envs.HallwayObstacleEnv`, N robots at once."""

    env_class = HallwayObstacleEnv


#: The vector class of each task (:meth:`RobotVectorEnv.from_envs` picks the first whose
#: ``env_class`` the environments are).
_VECTOR_CLASSES: tuple[type[RobotVectorEnv], ...] = (
    HallwayPassVectorEnv,
    HallwayObstacleVectorEnv,
    CircleTravelVectorEnv,
    EllipseTravelVectorEnv,
)


#: The public attributes of a robot environment that are its state, not its settings.
_STATE = frozenset({"sim", "caster", "ranges", "render_mode", "perceived_heading"})


def _settings(env: RobotEnv) -> dict[str, Any]:
    """What must be equal between the robots of one vector environment: the public
    attributes of ``env`` (its task's settings: world, time limit, noise, spaces, ...; the
    private ones, and those in :data:`_STATE`, are its state), its robot's and laser's specs
    and control period."""
    out = {k: v for k, v in vars(env).items() if not k.startswith("_") and k not in _STATE}
    out["sim.spec"] = env.sim.spec
    out["sim.dt"] = env.sim.dt
    out["caster.spec"] = env.caster.spec
    return out


def _same(a: Any, b: Any) -> bool:
    """Whether two settings are equal by value (arrays and Box spaces elementwise)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)
                and a.dtype == b.dtype and np.array_equal(a, b))
    if isinstance(a, Box) or isinstance(b, Box):
        return (isinstance(a, Box) and isinstance(b, Box) and a.dtype == b.dtype
                and _same(a.low, b.low) and _same(a.high, b.high))
    return bool(a == b)
