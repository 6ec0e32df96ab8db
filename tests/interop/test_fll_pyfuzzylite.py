"""The FLL export reproduces Skill.act in pyfuzzylite (run in the interop venv, numpy < 2)."""

from __future__ import annotations

import numpy as np
import pytest

from rulebase import SRU, Gaussian, Skill, Variable
from rulebase.formats.fll import dumps as to_fll
from rulebase.io import example_path, load_skill

fl = pytest.importorskip("fuzzylite")

pytestmark = pytest.mark.interop


def _skill(seed, and_op, or_op, k=40):
    """Random skill with physical ranges; consequents from a small pool, so terms are shared."""
    rng = np.random.default_rng(seed)
    stimuli = (
        Variable("dist", 0.0, 4.0, "m"),
        Variable("angle", -90.0, 90.0, "deg"),
        Variable("gap", 0.0, 8.0, "m"),
    )
    responses = (Variable("turn", -0.8, 0.8, "rad/s"), Variable("speed", 0.0, 1.2, "m/s"))
    lo = np.array([v.low for v in stimuli])
    span = np.array([v.span for v in stimuli])
    pools = [
        [
            Gaussian(float(rng.uniform(v.low, v.high)), float(rng.uniform(0.02, 0.3) * v.span))
            for _ in range(6)
        ]
        for v in responses
    ]
    srus = []
    for j in range(k):
        premise = tuple(
            Gaussian(float(lo[i] + rng.random() * span[i]), float(rng.uniform(0.15, 0.5) * span[i]))
            for i in range(3)
        )
        consequent = tuple(pool[int(rng.integers(len(pool)))] for pool in pools)
        srus.append(SRU(premise, consequent, f"r{j}"))
    return Skill("random", stimuli, responses, tuple(srus), and_op=and_op, or_op=or_op)


def _pyfuzzylite(fll_text, X):
    engine = fl.FllImporter().from_string(fll_text)
    engine.input_values = X
    engine.process()
    return np.asarray(engine.output_values, dtype=float)


@pytest.mark.parametrize("and_op", ["min", "product"])
@pytest.mark.parametrize("or_op", ["sum", "max"])
def test_fll_export_equals_act_in_pyfuzzylite(and_op, or_op):
    skill = _skill(42, and_op, or_op)
    rng = np.random.default_rng(7)
    lo = np.array([v.low for v in skill.stimuli])
    hi = np.array([v.high for v in skill.stimuli])
    X = lo + (hi - lo) * rng.random((1000, 3))
    Y = _pyfuzzylite(to_fll(skill), X)
    assert not np.isnan(Y).any()
    np.testing.assert_allclose(Y, skill.act(X), rtol=0, atol=1e-9)
    # the groups matter: with or=max the pyfuzzylite result differs from the sum semantics
    if or_op == "max":
        other = Skill(
            skill.name, skill.stimuli, skill.responses, skill.srus, and_op=and_op, or_op="sum"
        )
        assert np.abs(other.act(X) - Y).max() > 1e-6


def test_shipped_example_in_pyfuzzylite():
    skill = load_skill(example_path("hallway"))
    X = np.array([[0.4, 1.8, 6.0, 0.0], [1.0, 1.0, 6.5, 0.0], [3.0, 0.9, 0.8, 0.0]])
    np.testing.assert_allclose(_pyfuzzylite(to_fll(skill), X), skill.act(X), rtol=0, atol=1e-12)
