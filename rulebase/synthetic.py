"""A known skill to learn back: for tests, benchmarks and for trying the learner out.

:func:`separated_skill` has 8 SRUs over 4 stimuli and 2 responses whose premise means sit on
five levels of each stimulus, every pair of rules differing by at least two levels (0.4 of
the range) on some stimulus, so that under min AND each rule dominates its own
neighbourhood; every stimulus uses all five levels.
"""

from __future__ import annotations

from .sets import Gaussian, Variable
from .skill import SRU, Skill

__all__ = ["separated_skill"]

LEVELS = (0.1, 0.3, 0.5, 0.7, 0.9)
PREMISES = ((2, 1, 2, 2), (3, 0, 0, 4), (4, 3, 1, 0), (0, 2, 4, 1),
            (1, 4, 3, 3), (1, 2, 1, 4), (3, 0, 3, 0), (4, 4, 0, 3))
TURN = (0.0625, 0.1875, 0.3125, 0.4375, 0.5625, 0.6875, 0.8125, 0.9375)
SPEED = (0.8125, 0.3125, 0.0625, 0.5625, 0.9375, 0.1875, 0.6875, 0.4375)


def separated_skill() -> Skill:
    """8 well-separated SRUs over 4 stimuli and 2 responses, physical units.

    Examples
    --------
    >>> separated_skill().n_srus
    8
    """
    stim = (Variable("right", 0.0, 4.0, "m"), Variable("left", 0.0, 4.0, "m"),
            Variable("centre", 0.0, 8.0, "m"), Variable("heading", -90.0, 90.0, "deg"))
    resp = (Variable("turn", -1.0, 1.0, "rad/s"), Variable("speed", 0.0, 1.2, "m/s"))
    srus = []
    for k, levels in enumerate(PREMISES):
        prem = tuple(Gaussian(v.denormalise(LEVELS[j]), 0.1 * v.span)
                     for v, j in zip(stim, levels, strict=True))
        cons = tuple(Gaussian(v.denormalise(c), 0.04 * v.span)
                     for v, c in zip(resp, (TURN[k], SPEED[k]), strict=True))
        srus.append(SRU(prem, cons, f"k{k}"))
    return Skill("known", stim, resp, tuple(srus))
