"""A small continuous-control task for the planner tests: keep a drifting point in a band.

``BandEnv(dim)``: a point in ``[-1, 1]^dim`` drifts with a constant velocity ``drift`` (per
axis) plus seeded noise; the action is a velocity command in ``[-1, 1]^dim``.  Leaving the
band (``|x_i| > 1``) is a failure (``terminated``, ``info["success"] = False``); staying in it
for ``horizon`` steps is a success (``terminated``, ``info["success"] = True``).  A skill that
does not push against the drift fails within ``~1 / (dt * drift)`` steps.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from rulebase import SRU, Gaussian, Skill, Variable

__all__ = ["BAND_ID", "BandEnv", "drifting_skill", "make_band", "make_band_2d"]

#: Registered id; ``gymnasium.make("toyenv:" + BAND_ID)`` imports this module first, so the
#: id also resolves in a fresh worker process.
BAND_ID = "planner_tests/Band-v0"


class BandEnv(gym.Env):
    """Keep a drifting point inside the band ``|x_i| <= 1``."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, dim: int = 1, drift: float = 0.4, dt: float = 0.1, noise: float = 0.01,
                 horizon: int = 60) -> None:
        self.dim, self.drift, self.dt, self.noise, self.horizon = dim, drift, dt, noise, horizon
        self.observation_space = spaces.Box(-2.0, 2.0, (dim,), np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (dim,), np.float32)
        self._x = np.zeros(dim)
        self._t = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        start = (options or {}).get("start")
        if start is None:
            self._x = self.np_random.uniform(-0.3, 0.3, self.dim)
        else:
            self._x = np.broadcast_to(np.asarray(start, dtype=np.float64), (self.dim,)).copy()
        self._t = 0
        return self._x.astype(np.float32), {}

    def step(self, action):
        u = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        self._x = self._x + self.dt * (u + self.drift) \
            + self.noise * self.np_random.standard_normal(self.dim)
        self._t += 1
        failed = bool(np.any(np.abs(self._x) > 1.0))
        success = not failed and self._t >= self.horizon
        obs = np.clip(self._x, -2.0, 2.0).astype(np.float32)
        return obs, 0.0, failed or success, False, {"success": success, "failure": failed}


def make_band() -> BandEnv:
    """The 1-D task (a picklable env factory)."""
    return BandEnv(1)


def make_band_2d() -> BandEnv:
    """The 2-D task (a picklable env factory)."""
    return BandEnv(2)


def drifting_skill(dim: int = 1, push: float = 0.0) -> Skill:
    """A skill that fails the band task: every SRU answers ``push`` on every axis.

    One SRU per corner of the band (2 for ``dim=1``, 4 for ``dim=2``), premise sets at
    ``-1``/``+1`` with width 0.8, consequents at ``push`` with width 0.2.
    """
    xs = tuple(Variable(f"x{i}", -1.0, 1.0) for i in range(dim))
    us = tuple(Variable(f"u{i}", -1.0, 1.0) for i in range(dim))
    corners = np.array(np.meshgrid(*([[-1.0, 1.0]] * dim), indexing="ij")).reshape(dim, -1).T
    srus = tuple(
        SRU(tuple(Gaussian(float(c), 0.8) for c in corner),
            tuple(Gaussian(push, 0.2) for _ in range(dim)), f"r{j}")
        for j, corner in enumerate(corners)
    )
    return Skill("band", xs, us, srus)


if BAND_ID not in gym.registry:
    gym.register(BAND_ID, entry_point=BandEnv, kwargs={"dim": 1})
