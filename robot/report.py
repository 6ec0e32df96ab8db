"""``fuzzy-skills reproduce``'s entry point, kept at its old path for the CLI: the code is
:mod:`robot.experiments.report`."""

from .experiments.report import EXPERIMENTS, reproduce, write_report

__all__ = ["EXPERIMENTS", "reproduce", "write_report"]
