"""Experiment 1's hallway and settings at their old import path (the README's
``from robot.experiment1 import HALLWAY_WORLD, Exp1Config, hallway_env``): the code is
:mod:`robot.experiments.experiment1`."""

from __future__ import annotations

import concurrent.futures as cf
from collections.abc import Callable
from pathlib import Path

from .experiments.experiment1 import HALLWAY_WORLD, Exp1Config, hallway_env, run, write

__all__ = ["HALLWAY_WORLD", "Exp1Config", "hallway_env", "run_experiment1"]


def run_experiment1(config: Exp1Config, out: Path, *, seed: int = 0,
                    executor: cf.Executor | None = None,
                    progress: Callable[[str, int], object] | None = None) -> dict[str, object]:
    """Run experiment 1 (:func:`robot.experiments.experiment1.run`), write its files into
    ``out`` and return its figures (the ``experiment1`` part of ``summary.json``)."""
    result = run(config, seed=seed, executor=executor, progress=progress)
    write(result, Path(out))
    return result.summary()
