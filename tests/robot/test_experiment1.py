"""Experiment 1's settings: the straight hallway, the tree's normalisation, the factory."""

import pickle

import numpy as np
import pytest

from robot.experiments.experiment1 import HALLWAY_WORLD, Exp1Config, hallway_env, tree


def test_experiment1_runs_in_a_straight_hallway_that_experiment3_overrides():
    config = Exp1Config()
    assert config.hallway == dict(HALLWAY_WORLD) == {"turn_length": 0.0, "turn_back_deg": 90.0}
    env = pickle.loads(pickle.dumps(config.env_factory()))()  # picklable, for process pools
    assert env.unwrapped.world.hallway.straight
    turn = Exp1Config(world={"turn_length": 4.0})
    assert not turn.env_factory()().unwrapped.world.hallway.straight
    assert not hallway_env(turn_length=4.0).unwrapped.world.hallway.straight


def test_tree_normalises_over_the_data_or_the_variables():
    from rulebase import SRU, Gaussian, Skill, Variable

    a, b, y = Variable("a", 0.0, 10.0), Variable("b", 0.0, 1.0), Variable("y", 0.0, 1.0)
    ga, gb = np.tile([0.0, 0.2], 4), np.repeat([0.1, 0.9], 4)
    sk = Skill("t", (a, b), (y,), tuple(
        SRU((Gaussian(float(u), 0.1), Gaussian(float(v), 0.1)), (Gaussian(0.5, 0.1),), f"s{i}")
        for i, (u, v) in enumerate(zip(ga, gb, strict=True))))
    X = np.array([[0.0, 0.0], [0.2, 2.0]])  # the "demonstrations": a spans 0.2, b 2

    def first_split(config):
        t = tree(config, sk, X, 0)
        return {frozenset(t.nodes[c]["members"]) for c in ("r0", "r1")}

    assert first_split(Exp1Config()) == {frozenset({0, 2, 4, 6}), frozenset({1, 3, 5, 7})}
    assert first_split(Exp1Config(rbt_ranges="variables")) == {
        frozenset(range(4)), frozenset(range(4, 8))}
    with pytest.raises(ValueError, match="rbt_ranges: expected 'data' or 'variables'"):
        Exp1Config(rbt_ranges="laser")


def test_turn_profile_reads_the_turn_away_from_the_nearer_wall():
    from robot.demonstrators import make_demonstrator
    from robot.experiments.experiment1 import turn_profile

    config = Exp1Config()
    quiet = make_demonstrator("hallway", seed=0, **{**config.demonstrator, "noise": 0.0})
    prof = turn_profile(quiet, n_positions=7)
    assert prof.position[0] == -0.75 and prof.position[-1] == 0.75
    # the graded rule: a full turn (1 rad/s) left near the right wall, right near the left one
    assert prof.turn_rate[0] == pytest.approx(1.0)
    assert prof.turn_rate[-1] == pytest.approx(-1.0)
    assert prof.turn_rate[3] == pytest.approx(0.0, abs=1e-9)  # the middle: straight on
    assert 0.5 < prof.turn_away < 1.0

    def toward(obs):  # turns toward the nearer wall at 0.2 rad/s
        return np.array([0.2 * np.sign(obs[0] - obs[1]), 0.5])

    assert turn_profile(toward, n_positions=7).turn_away == pytest.approx(-0.2)
    still = turn_profile(lambda obs: np.array([0.0, 0.5]), n_positions=5)
    assert still.turn_away == 0.0 and still.turn_rate == (0.0,) * 5
    # heading toward the left wall: the graded rule still turns away from the nearer wall
    toward_left = turn_profile(quiet, n_positions=7, heading_deg=20.0)
    assert toward_left.turn_rate[-1] < 0.0 < toward_left.turn_rate[0]
    for bad in (1, 0, 2.5, True):
        with pytest.raises(ValueError, match="n_positions: expected an integer >= 2"):
            turn_profile(quiet, n_positions=bad)
    with pytest.raises(ValueError, match=r"heading .* expected a finite number"):
        turn_profile(quiet, heading_deg=float("nan"))


def test_refinement_figure_draws_every_level_and_its_failures_apart():
    """Fig. refinement_trials: a level whose tests all fail still shows (as x at the cap)."""
    from robot.experiments.experiment1 import RefinementRow, _plot_refinement
    from robot.experiments.stages import SweepFigures

    rows = (RefinementRow(8, 30.0, SweepFigures(3, 40, 2 / 3, 5.0, 1.0, (4, 6, None),
                                                (True, True, False))),
            RefinementRow(2, 30.0, SweepFigures(3, 40, 0.0, None, None, (None, None, None),
                                                (False, False, False))))
    ax = _plot_refinement(rows).axes[0]
    crosses = [(x, y) for line in ax.lines if line.get_marker() == "x"
               for x, y in zip(line.get_xdata(), line.get_ydata(), strict=True)]
    assert len(crosses) == 4 and all(y == 40 for _, y in crosses)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("2 SRUs") for t in labels)
