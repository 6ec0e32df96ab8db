"""Set and rule similarity (eqs 2-5) against quadrature, and merging (eq 1)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from rulebase import SRU, Gaussian, merge_sets, merge_srus, rule_similarity, set_similarity
from rulebase.similarity import intersection_area, set_similarity_arrays

SQRT_PI = math.sqrt(math.pi)


def crossings(a, b):
    """Points where exp(-((x-ma)/sa)^2) = exp(-((x-mb)/sb)^2)."""
    pts = [(a.mean * b.sigma + b.mean * a.sigma) / (a.sigma + b.sigma)]
    if a.sigma != b.sigma:
        pts.append((a.mean * b.sigma - b.mean * a.sigma) / (b.sigma - a.sigma))
    return pts


def quad_min(f, g, points, lo, hi):
    """Integrate min(f, g) over [lo, hi] split at the given points."""
    cuts = sorted({lo, hi, *(p for p in points if lo < p < hi)})
    total = 0.0
    for x0, x1 in itertools.pairwise(cuts):
        total += quad(lambda x: min(f(x), g(x)), x0, x1, epsabs=1e-14, epsrel=1e-13, limit=200)[0]
    return total


def gauss_fn(s):
    return lambda x: math.exp(-(((x - s.mean) / s.sigma) ** 2))


def triangle_fn(s):
    half = SQRT_PI * s.sigma  # height 1, base 2 sqrt(pi) sigma: the same area
    return lambda x: max(0.0, 1.0 - abs(x - s.mean) / half)


pairs = st.tuples(
    st.floats(-3, 3), st.floats(0.05, 2.0), st.floats(-3, 3), st.floats(0.05, 2.0)
).map(lambda t: (Gaussian(t[0], t[1]), Gaussian(t[2], t[3])))


@settings(max_examples=60, deadline=None)
@given(pairs)
def test_exact_intersection_equals_quadrature(pair):
    a, b = pair
    lo = min(a.mean - 12 * a.sigma, b.mean - 12 * b.sigma)
    hi = max(a.mean + 12 * a.sigma, b.mean + 12 * b.sigma)
    expected = quad_min(gauss_fn(a), gauss_fn(b), [*crossings(a, b), a.mean, b.mean], lo, hi)
    assert intersection_area(a, b, "exact") == pytest.approx(expected, abs=1e-8)


@settings(max_examples=60, deadline=None)
@given(pairs)
def test_triangle_intersection_equals_quadrature_of_the_triangles(pair):
    a, b = pair
    ha, hb = SQRT_PI * a.sigma, SQRT_PI * b.sigma
    points = [a.mean - ha, a.mean, a.mean + ha, b.mean - hb, b.mean, b.mean + hb]
    # the triangles cross where their sides meet
    for sa, sb in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
        # 1 - sa*(x - ma)/ha = 1 - sb*(x - mb)/hb
        den = sa / ha - sb / hb
        if den != 0:
            points.append((sa * a.mean / ha - sb * b.mean / hb) / den)
    expected = quad_min(triangle_fn(a), triangle_fn(b), points, min(points) - 1, max(points) + 1)
    assert intersection_area(a, b, "lin-lee") == pytest.approx(expected, abs=1e-8)


@settings(max_examples=100, deadline=None)
@given(pairs, st.sampled_from(["lin-lee", "exact"]))
def test_set_similarity_is_symmetric_bounded_and_one_on_itself(pair, method):
    a, b = pair
    s = set_similarity(a, b, method)
    assert 0.0 <= s <= 1.0
    assert s == pytest.approx(set_similarity(b, a, method), abs=1e-12)
    assert set_similarity(a, a, method) == pytest.approx(1.0, abs=1e-12)
    # eq 4 from the areas
    inter = intersection_area(a, b, method)
    assert s == pytest.approx(inter / (SQRT_PI * (a.sigma + b.sigma) - inter), abs=1e-12)


def test_reference_values_and_vectorised_form():
    a, b = Gaussian(0.0, 1.0), Gaussian(1.0, 1.0)
    assert round(set_similarity(a, b), 3) == 0.347
    assert round(set_similarity(a, b, method="exact"), 3) == 0.315
    assert set_similarity(Gaussian(0, 0.1), Gaussian(100, 0.1)) == 0.0
    out = set_similarity_arrays(np.zeros(3), np.ones(3), np.array([0.0, 1.0, 2.0]), np.ones(3))
    assert out.shape == (3,) and out[0] == 1.0 and out[1] > out[2] > 0.0


def test_merge_sets_is_eq_1():
    assert merge_sets(Gaussian(0.0, 1.0), Gaussian(2.0, 0.5)) == Gaussian(1.0, 2.0)
    assert merge_sets(Gaussian(0.3, 0.1), Gaussian(0.1, 0.2)) == Gaussian(
        0.5 * (0.3 + 0.1), 0.5 * abs(0.3 - 0.1) + 0.2
    )
    g = Gaussian(0.7, 0.3)
    assert merge_sets(g, g) == g


def _sru(name, premise, consequent):
    return SRU(tuple(Gaussian(*p) for p in premise), tuple(Gaussian(*c) for c in consequent), name)


def test_rule_similarity_is_the_minimum_over_all_sets():
    a = _sru("a", [(0.0, 1.0), (0.5, 0.2)], [(1.0, 0.3)])
    b = _sru("b", [(0.2, 1.0), (0.9, 0.2)], [(1.1, 0.3)])
    sims = [
        set_similarity(x, y)
        for x, y in zip(a.premise + a.consequent, b.premise + b.consequent, strict=True)
    ]
    assert rule_similarity(a, b) == pytest.approx(min(sims), abs=1e-15)
    assert rule_similarity(a, b, method="exact") == pytest.approx(
        min(
            set_similarity(x, y, "exact")
            for x, y in zip(a.premise + a.consequent, b.premise + b.consequent, strict=True)
        )
    )
    assert rule_similarity(a, a) == 1.0
    assert rule_similarity(a, b) == rule_similarity(b, a)


def test_merge_srus_merges_every_set():
    a = _sru("a", [(0.0, 1.0), (0.5, 0.2)], [(1.0, 0.3)])
    b = _sru("b", [(2.0, 0.5), (0.5, 0.4)], [(0.0, 0.1)])
    m = merge_srus(a, b, name="ab")
    assert m.name == "ab"
    assert m.premise == (Gaussian(1.0, 2.0), Gaussian(0.5, 0.4))
    assert m.consequent == (Gaussian(0.5, 0.8),)


BAD = [
    (
        lambda: set_similarity(Gaussian(0, 1), Gaussian(0, 1), method="area"),
        ValueError,
        r"similarity method: expected one of \('lin-lee', 'exact'\), but got 'area'",
    ),
    (
        lambda: set_similarity((0, 1), Gaussian(0, 1)),
        TypeError,
        r"expected Gaussian sets, but got \(0, 1\)",
    ),
    (
        lambda: rule_similarity(
            _sru("a", [(0, 1)], [(0, 1)]), _sru("b", [(0, 1), (0, 1)], [(0, 1)])
        ),
        ValueError,
        "expected SRUs over the same variables",
    ),
    (lambda: merge_srus(_sru("a", [(0, 1)], [(0, 1)]), "b"), TypeError, "expected SRU objects"),
]


@pytest.mark.parametrize(("make", "error", "pattern"), BAD)
def test_bad_similarity_calls(make, error, pattern):
    with pytest.raises(error, match=pattern):
        make()


def test_merge_srus_default_name_joins_the_names():
    a = _sru("a", [(0.0, 1.0)], [(1.0, 0.3)])
    b = _sru("b", [(2.0, 0.5)], [(0.0, 0.1)])
    assert merge_srus(a, b).name == "a-b"
