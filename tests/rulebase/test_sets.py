"""Gaussian sets and variables: values, validation, membership."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rulebase import Gaussian, Variable
from rulebase.sets import MEAN_MAX, SIGMA_MAX, SIGMA_MIN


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


# ------------------------------------------------------------------ bounds (finite inference)
OUT_OF_BOUNDS = [
    (lambda: Gaussian(0.5, 1e-310), r"Gaussian sigma: expected a number in \[1e-150, 1e150\], "
     r"but got 1e-310"),
    (lambda: Gaussian(0.5, 1e200), r"Gaussian sigma: expected a number in \[1e-150, 1e150\], "
     r"but got 1e\+200"),
    (lambda: Gaussian(1e200, 1e200), r"Gaussian mean: expected a number in \[-1e150, 1e150\], "
     r"but got 1e\+200"),
    (lambda: Gaussian(-2e150, 1.0), r"Gaussian mean: expected a number in \[-1e150, 1e150\]"),
    (lambda: Variable("x", -1e308, 1e308), r"Variable 'x': expected a range whose span "
     r"high - low is finite, but got low=-1e\+308, high=1e\+308"),
]


@pytest.mark.parametrize(("make", "pattern"), OUT_OF_BOUNDS)
def test_sets_and_ranges_beyond_the_bounds_are_rejected(make, pattern):
    with pytest.raises(ValueError, match=pattern):
        make()


def test_the_bounds_themselves_are_accepted_and_stated():
    assert (SIGMA_MIN, SIGMA_MAX, MEAN_MAX) == (1e-150, 1e150, 1e150)
    for g in (Gaussian(MEAN_MAX, SIGMA_MAX), Gaussian(-MEAN_MAX, SIGMA_MIN)):
        assert eval(repr(g)) == g
    assert Variable("x", -1e300, 1e300).span == 2e300
    for bound in ("1e-150", "1e150"):
        assert bound in Gaussian.__doc__


def test_membership_is_finite_and_quiet_for_every_finite_input():
    import warnings

    x = np.array([-1.7976931348623157e308, -1e300, 0.0, 1e-150, 1e300, 1.7976931348623157e308])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sets = (Gaussian(0.0, SIGMA_MIN), Gaussian(MEAN_MAX, SIGMA_MAX), Gaussian(-MEAN_MAX, 1.0))
        for g in sets:
            L = g.log_membership(x)
            assert np.isfinite(L).all() and (L <= 0).all()
            mu = g(x)
            assert np.isfinite(mu).all() and ((mu >= 0) & (mu <= 1)).all()
    assert Gaussian(0.0, SIGMA_MIN).log_membership(0.0) == 0.0
    assert np.isnan(Gaussian(0.0, 1.0)(np.nan))  # NaN passes through


def test_complex_values_are_rejected_not_cut_to_their_real_part():
    expected = r"Gaussian mean: expected a real number, but got \(1\+1j\)"
    with pytest.raises(TypeError, match=expected):
        Gaussian(1 + 1j, 1.0)
    g = Gaussian(0.0, 1.0)
    for x in (0.5 + 1j, np.array([0.5 + 0j]), [0.5 + 2j]):
        with pytest.raises(TypeError, match="expected real numbers, but got complex"):
            g(x)
        with pytest.raises(TypeError, match="expected real numbers, but got complex"):
            g.log_membership(x)
