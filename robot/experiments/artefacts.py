"""One writer for an experiment's output folder: rule files in every format, demonstrations
as CSV, the skill graph as GraphML and node-link JSON, figures as PNG, episodes as MCAP.

Each file is written whole or not at all (:func:`rulebase.files.atomic_path`; an MCAP log
is written as it runs, so that a killed run keeps nearly all of its messages).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from matplotlib.figure import Figure

from rulebase import Skill, SkillGraph, save_skill
from rulebase.files import atomic_path

from ..mcap_log import McapLogger
from ..simulate import run_episode
from .stages import Demonstrations

__all__ = ["Artefacts"]


class _Logged(gym.Wrapper):
    """``env`` with every reset and step written to an open :class:`McapLogger`; where
    ``labels`` (one per step) changes, an event ``option: <label>``."""

    def __init__(self, env: gym.Env, logger: McapLogger,
                 labels: Sequence[str] | None = None) -> None:
        super().__init__(env)
        self.logger = logger
        self.labels = labels
        self.steps = 0
        self.info: dict[str, Any] = {}

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.steps, self.info = 0, info
        self.logger.start_episode(self.env.unwrapped, kwargs.get("options") or {})
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        labels, k = self.labels, self.steps
        if labels is not None and k < len(labels) and (k == 0 or labels[k] != labels[k - 1]):
            self.logger.log(f"option: {labels[k]}")  # at the time of the last state
        out = self.env.step(action)
        self.steps += 1
        self.info = out[4]
        self.logger.log_step(self.env.unwrapped, action)
        return out

#: The formats of :meth:`Artefacts.skill` (``.rules`` text, JSON, FuzzyLite, FCL, LaTeX).
ALL_FORMATS = ("rules", "json", "fll", "fcl", "tex")


class Artefacts:
    """The files of one experiment in ``out`` (created), figures in ``out/figures``, MCAP logs
    in ``out/logs``.

    Examples
    --------
    >>> import tempfile
    >>> from rulebase import SRU, Gaussian, Skill, Variable
    >>> x, y = Variable("x", 0.0, 1.0), Variable("y", 0.0, 1.0)
    >>> sk = Skill("s", (x,), (y,), (SRU((Gaussian(0.5, 0.1),), (Gaussian(0.5, 0.1),)),))
    >>> with tempfile.TemporaryDirectory() as d:
    ...     paths = Artefacts(Path(d)).skill("s", sk, formats=("rules", "json"))
    ...     sorted(p.name for p in paths)
    ['s.json', 's.rules']
    """

    def __init__(self, out: Path) -> None:
        self.out = Path(out)
        self.out.mkdir(parents=True, exist_ok=True)

    def _folder(self, name: str) -> Path:
        folder = self.out / name
        folder.mkdir(exist_ok=True)
        return folder

    def skill(self, stem: str, skill: Skill, formats: tuple[str, ...] = ("rules",)
              ) -> list[Path]:
        """``skill`` as ``stem.<format>`` for each of ``formats`` (:data:`ALL_FORMATS`)."""
        paths = []
        for fmt in formats:
            if fmt not in ALL_FORMATS:
                raise ValueError(f"formats: expected names among {ALL_FORMATS}, "
                                 f"but got {fmt!r}")
            paths.append(self.out / f"{stem}.{fmt}")
            save_skill(skill, paths[-1])
        return paths

    def composite(self, stem: str, composite: Any) -> list[Path]:
        """A synthesized skill (:class:`planner.composite.CompositeSkill`) as
        ``stem.composite`` (text) and ``stem.composite.json``; ``fuzzy-skills simulate`` runs
        either."""
        return [composite.save(self.out / f"{stem}{suffix}")
                for suffix in (".composite", ".composite.json")]

    def skills(self, skills: Mapping[str, Skill]) -> None:
        """Each skill as ``<name>.rules``."""
        for stem, sk in skills.items():
            self.skill(stem, sk)

    def demonstrations(self, stem: str, demos: Demonstrations) -> Path:
        """``stem.csv``: the stimuli and responses, one sample a row, a header of names."""
        path = self.out / f"{stem}.csv"
        with atomic_path(path) as tmp:
            np.savetxt(tmp, np.hstack([demos.X, demos.Y]), delimiter=",",
                       header=",".join(demos.names), comments="", fmt="%.10g")
        return path

    def graph(self, graph: SkillGraph, stem: str = "skill_graph") -> None:
        """``stem.graphml`` and node-link ``stem.json``."""
        graph.to_graphml(self.out / f"{stem}.graphml")
        graph.to_node_link(self.out / f"{stem}.json")

    def figure(self, name: str, fig: Figure) -> Path:
        """``figures/name.png`` (110 dpi); the figure is closed."""
        import matplotlib.pyplot as plt

        path = self._folder("figures") / f"{name}.png"
        try:
            with atomic_path(path) as tmp:
                fig.savefig(tmp, dpi=110, format="png")
        finally:
            plt.close(fig)
        return path

    def episode_log(self, name: str, controller: object, env: gym.Env, *, seed: int,
                    start_angle_deg: float, max_steps: int | None = None) -> Path:
        """``logs/name.mcap``: one greedy episode of ``controller`` in ``env``."""
        path = self._folder("logs") / f"{name}.mcap"
        with McapLogger(path) as logger:
            run_episode(controller, env, seed=seed, options={"start_angle_deg": start_angle_deg},
                        logger=logger, max_steps=max_steps)
        return path

    def policy_log(self, name: str, env: gym.Env, play: Callable[[gym.Env], object], *,
                   options: Mapping[str, object] | None = None,
                   labels: Sequence[str] | None = None) -> Path:
        """``logs/name.mcap``: the episode ``play(env)`` runs (one reset of ``env``, any
        controller, e.g. :func:`planner.sos.run_policy`), every step logged; ``labels`` (one
        per step, e.g. the option in command) logged as events where they change."""
        path = self._folder("logs") / f"{name}.mcap"
        with McapLogger(path) as logger:
            logged = _Logged(env, logger, labels)
            play(logged)
            info = logged.info
            success = bool(info.get("success", False))
            failure = bool(info.get("failure", False))
            logger.end_episode(env.unwrapped, success, failure,
                               str(info.get("reason") or "step limit"))
        return path
