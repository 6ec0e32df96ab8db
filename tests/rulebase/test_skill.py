"""SRUs and skills: validation, FALCON inference against a plain-numpy reference."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from skill_strategies import random_skill

from rulebase import SRU, Gaussian, Skill, UnknownVariableError, Variable


def reference_act(skill, X):
    """FALCON layers 2-5 written plainly in the linear domain (inputs near the rules)."""
    a = skill.arrays()
    X = np.atleast_2d(X)
    mu = np.exp(
        -(((X[:, None, :] - a.premise_mean[None]) / a.premise_sigma[None]) ** 2)
    )  # (n, K, p)
    phi = mu.min(axis=2) if skill.and_op == "min" else mu.prod(axis=2)  # (n, K)
    out = np.empty((X.shape[0], len(skill.responses)))
    for o in range(len(skill.responses)):
        c, s = a.consequent_mean[:, o], a.consequent_sigma[:, o]
        if skill.or_op == "sum":
            out[:, o] = (phi * c * s).sum(axis=1) / (phi * s).sum(axis=1)
            continue
        terms = sorted(set(zip(c, s, strict=True)))
        g = np.stack([phi[:, (c == ct) & (s == st)].max(axis=1) for ct, st in terms], axis=1)
        ct = np.array([t[0] for t in terms])
        st = np.array([t[1] for t in terms])
        out[:, o] = (g * ct * st).sum(axis=1) / (g * st).sum(axis=1)
    return out


@pytest.mark.parametrize("and_op", ["min", "product"])
@pytest.mark.parametrize("or_op", ["sum", "max"])
@pytest.mark.parametrize("shared", [False, True])
def test_act_matches_the_numpy_reference(and_op, or_op, shared):
    skill = random_skill(11, p=4, q=2, k=20, and_op=and_op, or_op=or_op, shared_terms=shared)
    X = np.random.default_rng(2).random((300, 4))
    expected = reference_act(skill, X)
    np.testing.assert_allclose(skill.act(X), expected, rtol=0, atol=1e-12)
    # one sample: the lean path, as ndarray and as a list
    for i in range(0, 300, 37):
        np.testing.assert_allclose(skill.act(X[i]), expected[i], rtol=0, atol=1e-12)
        np.testing.assert_allclose(skill.act(list(X[i])), expected[i], rtol=0, atol=1e-12)
    assert skill(X[:3]).shape == (3, 2)


def test_large_batches_are_chunked_consistently():
    skill = random_skill(4, p=3, q=2, k=9, and_op="product")
    X = np.random.default_rng(3).random((9000, 3))
    Y = skill.act(X)
    assert Y.shape == (9000, 2)
    np.testing.assert_allclose(Y[-50:], skill.act(X[-50:]), rtol=0, atol=1e-14)


@pytest.mark.parametrize("and_op", ["min", "product"])
@pytest.mark.parametrize("or_op", ["sum", "max"])
def test_far_inputs_give_the_most_activated_rules_consequent(and_op, or_op):
    skill = random_skill(7, p=3, q=2, k=12, and_op=and_op, or_op=or_op)
    X = np.array([[40.0, -30.0, 25.0], [1e6, 1e6, -1e6], [-500.0, 0.5, 0.5], [1e100, 0.0, 0.0]])
    Y = skill.act(X)
    assert np.isfinite(Y).all()
    # the linear-domain formula underflows to 0/0 here
    with np.errstate(all="ignore"):
        assert np.isnan(reference_act(skill, X[:2])).all()
    a = skill.arrays()
    winners = skill.winner(X)
    L = skill.log_firing(X)
    for i, k in enumerate(winners):
        assert (L[i] < L[i, k]).sum() == skill.n_srus - 1  # a unique winner by far
        np.testing.assert_allclose(Y[i], a.consequent_mean[k], rtol=0, atol=1e-12)
    for i in range(len(X)):
        np.testing.assert_allclose(skill.act(X[i]), Y[i], rtol=0, atol=1e-12)


def test_firing_shapes_and_values():
    skill = random_skill(1, p=3, q=2, k=5, and_op="product")
    X = np.random.default_rng(0).random((7, 3))
    F = skill.firing(X)
    assert F.shape == (7, 5) and skill.firing(X[0]).shape == (5,)
    a = skill.arrays()
    expected = np.exp(-(((X[:, None, :] - a.premise_mean) / a.premise_sigma) ** 2).sum(axis=2))
    np.testing.assert_allclose(F, expected, rtol=1e-12)
    assert skill.log_firing(X).shape == (7, 5)
    assert skill.winner(X).shape == (7,) and skill.winner(X[0]).shape == ()
    mins = replace(skill, and_op="min").firing(X)
    np.testing.assert_allclose(
        mins,
        np.exp(-(((X[:, None, :] - a.premise_mean) / a.premise_sigma) ** 2).max(axis=2)),
        rtol=1e-12,
    )
    assert (mins >= F - 1e-15).all()  # min >= product for memberships in [0, 1]


def test_arrays_and_with_arrays_round_trip():
    skill = random_skill(2, p=2, q=1, k=4)
    a = skill.arrays()
    assert a.premise_mean.shape == (4, 2) and a.consequent_sigma.shape == (4, 1)
    assert skill.with_arrays(a) == skill
    moved = skill.with_arrays(
        (a.premise_mean + 0.1, a.premise_sigma, a.consequent_mean, a.consequent_sigma), name="moved"
    )
    assert moved.name == "moved" and moved.srus[0].premise[0].mean == pytest.approx(
        a.premise_mean[0, 0] + 0.1
    )
    assert [s.name for s in moved.srus] == [s.name for s in skill.srus]


def test_skills_are_hashable_values():
    a, b = random_skill(2), random_skill(2)
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    assert a != replace(a, and_op="product")
    assert a.variable("x1").name == "x1" and a.sru("r3").name == "r3"
    assert a.stimulus_names == ("x0", "x1", "x2") and a.response_names == ("y0", "y1")


X1 = Variable("x", 0.0, 1.0)
Y1 = Variable("y", 0.0, 1.0)
R1 = SRU((Gaussian(0.5, 0.1),), (Gaussian(0.5, 0.1),), "r1")
SK = Skill("s", (X1,), (Y1,), (R1,))

BAD_SKILLS = [
    (lambda: Skill("s", (X1,), (Y1,), ()), ValueError, "expected at least one SRU, but got none"),
    (lambda: Skill("s", (), (Y1,), (R1,)), ValueError, "expected at least one of stimuli"),
    (
        lambda: Skill("s", (X1,), (X1,), (R1,)),
        ValueError,
        r"expected unique variable names, but \['x'\] repeat",
    ),
    (
        lambda: Skill("s", (X1,), (Y1,), (R1, R1)),
        ValueError,
        "expected unique SRU names, but 'r1' repeats",
    ),
    (
        lambda: Skill("s", (X1, Variable("z", 0, 1)), (Y1,), (R1,)),
        ValueError,
        r"SRU 'r1': expected 2 premise sets \(one per stimulus\), but got 1",
    ),
    (
        lambda: Skill("s", (X1,), (Y1, Variable("z", 0, 1)), (R1,)),
        ValueError,
        "expected 2 consequent sets",
    ),
    (
        lambda: Skill("s", (X1,), (Y1,), (R1,), and_op="max"),
        ValueError,
        r"and_op: expected one of \('min', 'product'\), but got 'max'",
    ),
    (lambda: Skill("s", (X1,), (Y1,), (R1,), or_op="min"), ValueError, "or_op: expected one of"),
    (lambda: Skill("bad name", (X1,), (Y1,), (R1,)), ValueError, "Skill name: expected a name"),
    (lambda: Skill("s", ("x",), (Y1,), (R1,)), TypeError, "expected Variable, but got 'x'"),
    (lambda: SRU((), (Gaussian(0, 1),)), ValueError, "expected at least one premise set"),
    (
        lambda: SRU(((0.5, 0.1),), (Gaussian(0, 1),)),
        TypeError,
        r"expected Gaussian sets, but got \(0.5, 0.1\)",
    ),
    (
        lambda: SK.act([np.nan]),
        ValueError,
        r"expected finite values, but got nan at row 0, column 0",
    ),
    (
        lambda: SK.act([[0.1], [np.inf]]),
        ValueError,
        r"expected finite values, but got inf at row 1, column 0",
    ),
    (lambda: SK.act(np.array([np.nan])), ValueError, "expected finite values"),
    (
        lambda: SK.act([[0.1, 0.2]]),
        ValueError,
        r"expected shape \(n_samples, 1\) or \(1,\), but got \(1, 2\)",
    ),
    (lambda: SK.act(np.zeros((2, 1, 1))), ValueError, r"but got \(2, 1, 1\)"),
    (lambda: SK.act("abc"), TypeError, "expected an array of real numbers"),
    (lambda: SK.firing([[0.1], [0.2, 0.3]]), TypeError, "expected an array of real numbers"),
    (
        lambda: SK.variable("speed"),
        UnknownVariableError,
        r"expected one of the variables \['x', 'y'\], but got 'speed'",
    ),
    (lambda: SK.sru("r9"), KeyError, "has no SRU 'r9'"),
    (
        lambda: SK.with_arrays((np.zeros((2, 1)),) * 4),
        ValueError,
        r"premise_mean: expected shape \(1, 1\), but got \(2, 1\)",
    ),
]


@pytest.mark.parametrize(("make", "error", "pattern"), BAD_SKILLS)
def test_bad_skills_and_inputs_give_clear_errors(make, error, pattern):
    with pytest.raises(error, match=pattern):
        make()


@pytest.mark.parametrize("and_op", ["min", "product"])
def test_any_finite_input_gives_a_finite_output_without_warnings(and_op):
    import warnings

    skill = random_skill(3, p=3, q=2, k=6, and_op=and_op)
    X = np.array([[1e300, -1e300, 1.7e308], [1e200, 0.5, 0.5], [-1.7e308, 1.7e308, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Y = skill.act(X)
        singles = np.array([skill.act(x) for x in X])
    assert np.isfinite(Y).all() and np.isfinite(singles).all()
    np.testing.assert_allclose(Y, singles, rtol=0, atol=1e-12)


# ------------------------------------------------------------------ bounds (finite inference)
MAXF = 1.7976931348623157e308


def extreme_skill(and_op: str, or_op: str) -> Skill:
    """Sets at Gaussian's bounds: the narrowest and widest widths, the farthest centres."""
    v = [Variable(f"x{i}", -1e150, 1e150) for i in range(2)]
    y = (Variable("y", -1e150, 1e150), Variable("z", -1e150, 1e150))
    pairs = [(0.5, 1e-150), (-1e150, 1e150), (1e150, 1e-150), (0.0, 1.0), (1e150, 1e150)]
    cons = [(1e150, 1e150), (-1e150, 1e-150), (1e150, 1e-150), (-1e150, 1e150), (0.5, 1e-150)]
    srus = tuple(
        SRU((Gaussian(*pairs[k]), Gaussian(*pairs[(k + 2) % 5])),
            (Gaussian(*cons[k]), Gaussian(*cons[(k + 1) % 5])), f"r{k}")
        for k in range(5)
    )
    return Skill("extreme", tuple(v), y, srus, and_op, or_op)


@pytest.mark.parametrize("and_op", ["min", "product"])
@pytest.mark.parametrize("or_op", ["sum", "max"])
def test_sets_at_the_bounds_give_finite_outputs_for_every_finite_input(and_op, or_op):
    import warnings

    skill = extreme_skill(and_op, or_op)
    X = np.array([[0.5, 0.5], [0.5, 1e150], [1e150, -1e150], [MAXF, -MAXF], [-MAXF, MAXF],
                  [0.0, 0.0], [5e-324, -5e-324], [1e-150, 1e150], [1e300, 0.5]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Y = skill.act(X)
        singles = np.array([skill.act(x) for x in X])
        L = skill.log_firing(X)
        F = skill.firing(X)
    assert np.isfinite(Y).all() and np.isfinite(singles).all() and np.isfinite(L).all()
    assert ((F >= 0) & (F <= 1)).all()
    # a centre of area lies within the consequent centres
    assert (np.abs(Y) <= 1e150 * (1 + 1e-12)).all()
    np.testing.assert_allclose(singles, Y, rtol=1e-12)


def test_the_reported_non_finite_skills_cannot_be_made():
    # a width of 1e-310 gave act([0.5]) == [nan]; a consequent G(1e200, 1e200) gave inf/nan
    with pytest.raises(ValueError, match=r"sigma: expected a number in \[1e-150, 1e150\], "
                                         r"but got 1e-310"):
        SRU((Gaussian(0.5, 1e-310),), (Gaussian(0.5, 0.1),))
    with pytest.raises(ValueError, match=r"mean: expected a number in \[-1e150, 1e150\]"):
        SRU((Gaussian(0.5, 0.1),), (Gaussian(1e200, 1e200),))
    a = SK.arrays()
    with pytest.raises(ValueError, match=r"sigma: expected a number in \[1e-150, 1e150\]"):
        SK.with_arrays((a.premise_mean, a.premise_sigma * 1e-310, a.consequent_mean,
                        a.consequent_sigma))


def test_rule_text_and_json_go_through_the_bounds():
    import json

    from rulebase import FormatError, RuleSyntaxError, parse_skill
    from rulebase.formats.json import from_document as from_json
    from rulebase.formats.json import to_document as to_json

    text = str(SK).replace("IF x is G(0.5, 0.1)", "IF x is G(0.5, 1e-310)")
    with pytest.raises(RuleSyntaxError, match=r"expected a number in \[1e-150, 1e150\], "
                                              r"but got 1e-310"):
        parse_skill(text)
    doc = json.loads(json.dumps(to_json(SK)))
    doc["srus"][0]["consequent"][0] = [1e200, 1e200]
    with pytest.raises(FormatError, match=r"mean: expected a number in \[-1e150, 1e150\], "
                                          r"but got 1e\+200"):
        from_json(doc)


@pytest.mark.parametrize("method", ["act", "firing", "log_firing", "winner"])
def test_complex_stimuli_are_rejected_not_cut_to_their_real_part(method):
    for X in ([0.5 + 1j], np.array([0.5 + 0j]), np.array([[0.5 + 2j], [0.1]]), [[1j]]):
        with pytest.raises(TypeError, match=r"Skill 's' stimuli X: expected real numbers, "
                                            r"but got complex values \(complex128\)"):
            getattr(SK, method)(X)
