"""Gaussian sets and variables: values, validation, membership."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rulebase import Gaussian, Variable


def test_membership_reference_values():
    g = Gaussian(1.0, 2.0)
    x = np.array([1.0, 3.0, -1.0, 5.0, np.nan])
    expected = [1.0, math.exp(-1.0), math.exp(-1.0), math.exp(-4.0)]
    np.testing.assert_allclose(g(x)[:4], expected, rtol=1e-15)
    assert np.isnan(g(x)[4])
    np.testing.assert_allclose(g.log_membership(x[:4]), [0.0, -1.0, -1.0, -4.0])
    assert g.log_membership(1e100) == pytest.approx(-(((1e100 - 1.0) / 2.0) ** 2))
    assert g(np.zeros((2, 3))).shape == (2, 3)


def test_area_is_sqrt_pi_sigma_and_repr_evaluates_back():
    g = Gaussian(0.1 + 0.2, 0.5)
    assert g.area == pytest.approx(math.sqrt(math.pi) * 0.5)
    assert eval(repr(g)) == g  # repr of a value we built ourselves, not user text
    assert hash(g) == hash(Gaussian(0.30000000000000004, 0.5))
    assert Gaussian(np.float64(1.0), 2) == Gaussian(1.0, 2.0)
    assert isinstance(Gaussian(np.float32(1.0), 2).sigma, float)


def test_sets_are_immutable():
    g = Gaussian(0.0, 1.0)
    with pytest.raises(AttributeError):
        g.mean = 2.0  # type: ignore[misc]


def test_variable_normalise_and_back():
    v = Variable("d", -2.0, 6.0, "m", (("near", 0.0), ("far", 4.0)), "the distance")
    assert v.span == 8.0 and v.normalise(2.0) == 0.5 and v.denormalise(0.5) == 2.0
    np.testing.assert_allclose(v.normalise(np.array([-2.0, 6.0])), [0.0, 1.0])
    assert eval(repr(v)) == v
    assert Variable("x", 0, 1).labels == ()
    assert Variable("x", 0, 1, "", [("a", 1), ("b", 1)]).labels == (("a", 1.0), ("b", 1.0))


BAD_VALUES = [
    (lambda: Gaussian(0.0, 0.0), ValueError, r"Gaussian sigma: expected a number > 0, but got 0.0"),
    (lambda: Gaussian(0.0, -1.0), ValueError, r"expected a number > 0, but got -1.0"),
    (
        lambda: Gaussian(0.0, float("nan")),
        ValueError,
        r"Gaussian sigma: expected a finite number, but got nan",
    ),
    (
        lambda: Gaussian(float("inf"), 1.0),
        ValueError,
        r"Gaussian mean: expected a finite number, but got inf",
    ),
    (lambda: Gaussian("0", 1.0), TypeError, r"Gaussian mean: expected a real number, but got '0'"),
    (lambda: Gaussian(True, 1.0), TypeError, r"expected a real number, but got True"),
    (
        lambda: Variable("x", 1.0, 1.0),
        ValueError,
        r"expected low < high, but got low=1.0, high=1.0",
    ),
    (lambda: Variable("x", 2.0, 1.0), ValueError, r"expected low < high"),
    (lambda: Variable("x", 0.0, float("nan")), ValueError, r"'x' high: expected a finite number"),
    (
        lambda: Variable("2x", 0.0, 1.0),
        ValueError,
        r"expected an identifier such as 'right_wall', but got '2x'",
    ),
    (
        lambda: Variable("x", 0, 1, 'm"'),
        ValueError,
        r"unit: expected a short string without quotes",
    ),
    (
        lambda: Variable("x", 0, 1, "", (), "two\nlines"),
        ValueError,
        r"description: expected one line",
    ),
    (
        lambda: Variable("x", 0, 1, "", (("near", 0.5), ("far", 0.1))),
        ValueError,
        r"values in increasing order",
    ),
    (
        lambda: Variable("x", 0, 1, "", (("a", 0.1), ("a", 0.5))),
        ValueError,
        r"expected unique words",
    ),
    (
        lambda: Variable("x", 0, 1, "", (("two words", 0.1),)),
        ValueError,
        r"expected a single word, but got 'two words'",
    ),
    (
        lambda: Variable("x", 0, 1, "", (("a", 0.1, 2),)),
        ValueError,
        r"expected \(word, value\) pairs",
    ),
]


@pytest.mark.parametrize(("make", "error", "pattern"), BAD_VALUES)
def test_bad_values_are_rejected_with_clear_errors(make, error, pattern):
    with pytest.raises(error, match=pattern):
        make()
