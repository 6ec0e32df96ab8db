"""The figures quoted from the paper, in one table (Lin & Lee, §5.1-5.3).

The report puts them beside this project's figures; the tests and the benchmarks read them
from here.  Nothing else in :mod:`robot.experiments` types in a figure of the paper.

Examples
--------
>>> from robot.experiments.paper import PAPER
>>> PAPER.experiment1.initial_srus, PAPER.experiment2.levels["ellipse"]
(124, 16)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

__all__ = ["PAPER", "Experiment1Paper", "Experiment2Paper", "Experiment3Paper", "Paper"]


@dataclass(frozen=True)
class Experiment1Paper:
    """§5.1, Figs. 11-15, Table I: the hallway-passing skill.

    Attributes
    ----------
    initial_srus : int
        SRUs learned from the demonstrations.
    leaves, dummies : int
        Leaves of the resolution binary tree, and the dummy SRUs among them.
    first_trial : str
        What the levels did on their first trial.
    first_trial_pass : mapping of (int, float) to bool
        (SRUs, start angle in degrees) -> whether the level passed on its first trial, for
        the levels of Fig. 12 (128 to 8 SRUs at 30 and 60 degrees): at 30 degrees every level
        but 8 passes ("when the number of SRUs was 8, the robot could not pass the hallway in
        the first trial"); at 60 degrees only 128 passes ("when the number of SRUs was less
        than 128 ... the robot still could not pass").
    refinement_8 : mapping of float to (float, float)
        Start angle (degrees) -> mean and standard deviation of the trials the 8 SRUs took
        to pass (the paper's "trials on the variance", read as a standard deviation:
        docs/readings/refinement.md section 19).
    refinement_8_rate : float
        The achievement rate of those tests (each of the 100 finished the task).
    insufficient : tuple of int
        Levels that do not pass within 100 trials.
    """

    initial_srus: int
    leaves: int
    dummies: int
    first_trial: str
    first_trial_pass: Mapping[tuple[int, float], bool]
    refinement_8: Mapping[float, tuple[float, float]]
    refinement_8_rate: float
    insufficient: tuple[int, ...]


@dataclass(frozen=True)
class Experiment2Paper:
    """§5.2, Figs. 16-17: common SRUs of the ellipse and circle skills.

    Attributes
    ----------
    levels : mapping of str to int
        The level (SRUs) the paper uses for each skill.
    thresholds : mapping of float to int
        ``S_rule`` threshold -> common SRUs (0.41 stands for "above 0.4").
    pool_before, pool_after : int
        The pool of SRUs of both skills before and after sharing.
    rate_after_sharing : float
        The achievement rate of both skills with the shared SRUs.
    """

    levels: Mapping[str, int]
    thresholds: Mapping[float, int]
    pool_before: int
    pool_after: int
    rate_after_sharing: float


@dataclass(frozen=True)
class Experiment3Paper:
    """§5.3: the hallway with a circular obstacle, by skill synthesis (SOS).

    Attributes
    ----------
    simulation_sequencing_trials : int
        About how many trials the simulation took to sequence the skills.
    new_sru_trials : tuple of int
        The first and the last trial that created new SRUs.
    robot_tests, robot_max_trials : int
        The robot's tests and their trials at most.
    robot_trials_mean, robot_trials_sd : float
        Mean and standard deviation of the trials the robot took to succeed (the paper's
        "trials on the variance", read as in ``Experiment1Paper.refinement_8``).
    achievement_rate : float
    candidates : int
        Candidate new SRUs of a singular state.
    """

    simulation_sequencing_trials: int
    new_sru_trials: tuple[int, int]
    robot_tests: int
    robot_max_trials: int
    robot_trials_mean: float
    robot_trials_sd: float
    achievement_rate: float
    candidates: int

    def summary(self) -> dict[str, object]:
        """The part of ``summary.json`` that quotes the paper (``experiment3.paper``)."""
        return {"simulation_sequencing_trials": self.simulation_sequencing_trials,
                "new_sru_trials": list(self.new_sru_trials),
                "robot_trials_mean": self.robot_trials_mean,
                "robot_trials_sd": self.robot_trials_sd,
                "candidates": self.candidates}


@dataclass(frozen=True)
class Paper:
    """The paper's figures, one part per experiment."""

    experiment1: Experiment1Paper
    experiment2: Experiment2Paper
    experiment3: Experiment3Paper


#: Every figure quoted from the paper.
PAPER = Paper(
    experiment1=Experiment1Paper(
        initial_srus=124,
        leaves=128,
        dummies=4,
        first_trial="8 SRUs fail at 30 deg; every level below 128 fails at 60 deg",
        first_trial_pass=MappingProxyType({
            **{(n, 30.0): n != 8 for n in (128, 64, 32, 16, 8)},
            **{(n, 60.0): n == 128 for n in (128, 64, 32, 16, 8)}}),
        refinement_8=MappingProxyType({30.0: (8.21, 1.31), 60.0: (12.12, 1.73)}),
        refinement_8_rate=1.0,
        insufficient=(4, 2),
    ),
    experiment2=Experiment2Paper(
        levels=MappingProxyType({"ellipse": 16, "circle": 8}),
        thresholds=MappingProxyType({0.41: 0, 0.38: 1, 0.27: 4, 0.05: 8}),
        pool_before=24,
        pool_after=16,
        rate_after_sharing=1.0,
    ),
    experiment3=Experiment3Paper(
        simulation_sequencing_trials=10,
        new_sru_trials=(10, 26),
        robot_tests=20,
        robot_max_trials=20,
        robot_trials_mean=35.0,
        robot_trials_sd=3.4,
        achievement_rate=1.0,
        candidates=16,
    ),
)
