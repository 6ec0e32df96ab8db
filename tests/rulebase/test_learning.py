"""SkillLearner: FALCON's hybrid learning (phase 1 structure, phase 2 parameters)."""

from __future__ import annotations

import numpy as np
import pytest

from rulebase import (
    NotFittedError,
    Skill,
    SkillLearner,
    UnknownVariableError,
    rule_similarity,
)
from rulebase.demos import load_demonstrations
from rulebase.learning import (
    _kohonen,
    _nn_widths,
    _pack,
    _private_loss_grad,
    _shared_loss_grad,
)
from rulebase.synthetic import separated_skill

known_skill = separated_skill


def sample_skill(skill: Skill, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Inputs around the rules (demonstration-like): a random rule, then its centre plus
    Gaussian noise of 0.3 times the rule's widths."""
    a = skill.arrays()
    k = rng.integers(0, skill.n_srus, n)
    X = a.premise_mean[k] + 0.3 * a.premise_sigma[k] * rng.standard_normal((n, len(skill.stimuli)))
    return X, skill.act(X)


@pytest.fixture(scope="module")
def known_data():
    sk = known_skill()
    rng = np.random.default_rng(1)
    X, Y = sample_skill(sk, 2000, rng)
    Xt, Yt = sample_skill(sk, 1000, rng)
    return sk, X, Y, Xt, Yt


@pytest.fixture(scope="module")
def fitted(known_data):
    sk, X, Y, _, _ = known_data
    return SkillLearner(random_state=0).fit(X, Y, stimuli=sk.stimuli, responses=sk.responses)


# ------------------------------------------------------------------ gradients
def _relative_fd_error(fun, theta, h=1e-6):
    _, g = fun(theta)
    fd = np.empty_like(theta)
    for j in range(theta.size):
        e = np.zeros_like(theta)
        e[j] = h
        fd[j] = (fun(theta + e)[0] - fun(theta - e)[0]) / (2 * h)
    return np.linalg.norm(g - fd) / np.linalg.norm(fd)


@pytest.mark.parametrize("and_op", ["min", "product"])
def test_shared_and_private_gradients_match_finite_differences(known_data, and_op):
    sk, X, Y, _, _ = known_data
    learner = SkillLearner(and_op=and_op, random_state=0)
    stim, resp = sk.stimuli, sk.responses
    U = (X[:150] - [v.low for v in stim]) / [v.span for v in stim]
    V = (Y[:150] - [v.low for v in resp]) / [v.span for v in resp]
    st, theta, _ = learner._structure(U, V, np.random.default_rng(0))
    # the learner's own structure: terms are shared by several rules
    assert np.bincount(st.premise.ravel()).max() > 1
    # move off the phase-1 point so that every parameter has a sizeable gradient
    rng = np.random.default_rng(3)
    theta = theta * (1.0 + 0.1 * rng.standard_normal(theta.size))
    err = _relative_fd_error(lambda t: _shared_loss_grad(t, st, U, V, and_op), theta)
    assert err < 1e-6
    arrays = st.arrays(theta)
    K, p = arrays.premise_mean.shape
    q = arrays.consequent_mean.shape[1]
    err = _relative_fd_error(lambda t: _private_loss_grad(t, (K, p, q), U, V, and_op),
                             _pack(arrays))
    assert err < 1e-6


def test_shared_gradient_is_the_sum_over_the_rules_using_a_term(known_data):
    sk, X, Y, _, _ = known_data
    learner = SkillLearner(random_state=0)
    U = (X[:200] - [v.low for v in sk.stimuli]) / [v.span for v in sk.stimuli]
    V = (Y[:200] - [v.low for v in sk.responses]) / [v.span for v in sk.responses]
    st, theta, _ = learner._structure(U, V, np.random.default_rng(0))
    arrays = st.arrays(theta)
    K, p = arrays.premise_mean.shape
    q = arrays.consequent_mean.shape[1]
    _, g_shared = _shared_loss_grad(theta, st, U, V, "min")
    _, g_priv = _private_loss_grad(_pack(arrays), (K, p, q), U, V, "min")
    gp = g_priv[:K * p].reshape(K, p)
    term = st.premise[0, 0]
    users = st.premise == term
    assert g_shared[term] == pytest.approx(gp[users].sum(), rel=1e-12, abs=1e-15)


# ------------------------------------------------------------------ phase 1
def test_kohonen_finds_cluster_centres_and_nn_widths():
    rng = np.random.default_rng(0)
    centres = np.array([0.1, 0.3, 0.5, 0.7, 0.9])
    Z = (centres[rng.integers(0, 5, 3000)] + 0.02 * rng.standard_normal(3000))[:, None]
    (c,) = _kohonen(Z, [5], 20 * 3000, np.random.default_rng(1))
    assert np.all(np.diff(c) > 0)
    np.testing.assert_allclose(c, centres, atol=0.01)
    np.testing.assert_allclose(_nn_widths(c, 2.0, 1e-3), 0.1, atol=0.01)
    assert _nn_widths(np.array([0.5, 0.5, 0.9]), 2.0, 1e-3).min() == 1e-3  # floor


def test_structure_on_the_known_skill(fitted, known_data):
    sk = known_data[0]
    # 625 candidates; the data support a few dozen rules, at least one per known SRU
    assert fitted.n_candidate_rules_ == 625
    assert sk.n_srus <= fitted.n_initial_rules_ < 150
    assert fitted.skill_.n_srus == fitted.n_initial_rules_
    assert fitted.support_.min() >= fitted.min_support
    # phase 1 alone already puts a rule on each known SRU
    for a in sk.srus:
        assert max(rule_similarity(a, b) for b in fitted.initial_skill_.srus) > 0.5


def test_strict_support_finds_exactly_the_known_srus(known_data):
    # support only from samples inside a rule's cell (firing above the neighbours' crossing
    # exp(-(r/2)^2) = exp(-1)): one learned SRU per known SRU
    sk, X, Y, _, _ = known_data
    est = SkillLearner(support_level=float(np.exp(-1.0)), epochs=10, private_epochs=0,
                       random_state=0).fit(X, Y, stimuli=sk.stimuli, responses=sk.responses)
    assert est.skill_.n_srus == sk.n_srus
    for a in sk.srus:
        assert max(rule_similarity(a, b) for b in est.skill_.srus) > 0.6


def test_rule_combination_drops_an_irrelevant_stimulus():
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (3000, 2))
    Y = X[:, :1] ** 2  # b is irrelevant
    base = SkillLearner(n_stimulus_terms=3, n_response_terms=3, epochs=0, private_epochs=0,
                        random_state=0).fit(X, Y, stimuli=["a", "b"], responses=["y"])
    comb = SkillLearner(n_stimulus_terms=3, n_response_terms=3, epochs=0, private_epochs=0,
                        combine_rules=True, random_state=0).fit(X, Y, stimuli=["a", "b"],
                                                                responses=["y"])
    assert base.n_initial_rules_ == 9
    assert comb.n_initial_rules_ == 3  # one rule per term of a, b ignored
    span_b = np.ptp(X[:, 1])
    for sru in comb.skill_.srus:  # the covering set: the data's range
        assert sru.premise[1].sigma == pytest.approx(span_b)
        assert sru.premise[1].mean == pytest.approx(X[:, 1].min() + 0.5 * span_b)
    assert comb.support_.sum() == base.support_.sum()


# ------------------------------------------------------------------ phase 2 and the result
def test_known_skill_is_learned_back(fitted, known_data):
    sk, _, _, Xt, Yt = known_data
    err = fitted.predict(Xt) - Yt
    rmse = np.sqrt(np.mean(err**2, axis=0))
    spans = np.array([v.span for v in sk.responses])
    assert np.all(rmse <= 0.02 * spans), rmse / spans
    for a in sk.srus:
        best = max(rule_similarity(a, b) for b in fitted.skill_.srus)
        assert best > 0.5, (a.name, best)
    # phase 2 improved on phase 1
    err0 = fitted.initial_skill_.act(Xt) - Yt
    assert np.mean(err**2) < np.mean(err0**2)
    assert fitted.loss_curve_[-1] < fitted.loss_curve_[0]
    assert fitted.n_iter_ == len(fitted.loss_curve_) <= fitted.epochs + fitted.private_epochs


def test_learned_skill_keeps_variables_and_reads(fitted, known_data):
    sk = known_data[0]
    skill = fitted.skill_
    assert skill.stimuli == sk.stimuli and skill.responses == sk.responses
    assert skill.and_op == "min" and skill.or_op == "sum"
    assert [s.name for s in skill.srus[:3]] == ["r001", "r002", "r003"]
    # every SRU owns its sets (no shared objects needed); sets are in physical units
    pm = skill.arrays().premise_mean
    assert pm[:, 3].min() < -40.0  # heading in degrees
    assert np.all(skill.arrays().premise_sigma > 0)


def test_lbfgs_and_product_run_and_reduce_the_loss(known_data):
    sk, X, Y, Xt, Yt = known_data
    for kw in ({"method": "lbfgs", "epochs": 30}, {"and_op": "product", "epochs": 20}):
        est = SkillLearner(random_state=0, **kw).fit(X[:800], Y[:800], stimuli=sk.stimuli,
                                                     responses=sk.responses)
        assert est.loss_curve_[-1] < est.loss_curve_[0]
        err = est.predict(Xt) - Yt
        assert np.all(np.sqrt(np.mean(err**2, axis=0)) < 0.05 * np.array([2.0, 1.2]))


def test_same_seed_same_skill_bit_for_bit(known_data):
    _sk, X, Y, _, _ = known_data
    kw = {"epochs": 5, "private_epochs": 2}
    a = SkillLearner(random_state=7, **kw).fit(X[:600], Y[:600])
    b = SkillLearner(random_state=7, **kw).fit(X[:600], Y[:600])
    assert a.skill_ == b.skill_
    assert str(a.skill_.srus) == str(b.skill_.srus)
    assert a.loss_curve_ == b.loss_curve_
    c = SkillLearner(random_state=8, **kw).fit(X[:600], Y[:600])
    assert c.skill_ != a.skill_


def test_names_give_ranges_from_data_with_margin():
    rng = np.random.default_rng(0)
    X = rng.uniform(2.0, 4.0, (200, 2))
    Y = X[:, :1] - X[:, 1:]
    est = SkillLearner(n_stimulus_terms=3, n_response_terms=4, epochs=3, private_epochs=0,
                       random_state=0).fit(X, Y, stimuli=["a", "b"], responses=["y"])
    a = est.skill_.stimuli[0]
    lo, hi = X[:, 0].min(), X[:, 0].max()
    assert a.name == "a" and a.low == pytest.approx(lo - 0.05 * (hi - lo))
    assert a.high == pytest.approx(hi + 0.05 * (hi - lo))
    default = SkillLearner(n_stimulus_terms=3, n_response_terms=4, epochs=1, private_epochs=0,
                           random_state=0).fit(X, Y)
    assert default.skill_.stimulus_names == ("x0", "x1")
    assert default.skill_.response_names == ("y0",)


def test_params_protocol():
    est = SkillLearner(epochs=3)
    assert est.get_params()["epochs"] == 3
    assert est.set_params(epochs=4) is est and est.epochs == 4
    assert "epochs=4" in repr(est)
    with pytest.raises(ValueError, match="expected one of"):
        est.set_params(nope=1)


# ------------------------------------------------------------------ bad input
@pytest.fixture
def small():
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 1, (50, 2))
    return X, X.sum(axis=1, keepdims=True)


def test_predict_before_fit():
    with pytest.raises(NotFittedError, match="fit"):
        SkillLearner().predict(np.zeros((1, 4)))


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_rows(small, value):
    X, Y = small
    X = X.copy()
    X[7, 1] = value
    with pytest.raises(ValueError, match=r"X: expected finite values, .* at row 7, column 1"):
        SkillLearner().fit(X, Y)
    Y = Y.copy()
    Y[3, 0] = value
    with pytest.raises(ValueError, match=r"Y: expected finite values, .* row 3"):
        SkillLearner().fit(small[0], Y)


def test_constant_column(small):
    X, Y = small
    X = X.copy()
    X[:, 1] = 2.5
    with pytest.raises(ValueError, match=r"column 1 \('b'\): expected a varying column.*2\.5"):
        SkillLearner().fit(X, Y, stimuli=["a", "b"])
    with pytest.raises(ValueError, match="expected a varying column"):
        SkillLearner().fit(small[0], np.ones((50, 1)))


def test_fewer_samples_than_terms(small):
    X, Y = small
    with pytest.raises(ValueError, match=r"expected at least 10 samples .* but got 6"):
        SkillLearner().fit(X[:6], Y[:6])


def test_mismatched_and_misshapen(small):
    X, Y = small
    with pytest.raises(ValueError, match="same number of samples, but got 50 rows in X and 49"):
        SkillLearner().fit(X, Y[:49])
    with pytest.raises(ValueError, match=r"X: expected a 2-D array .* but got shape \(50,\)"):
        SkillLearner().fit(X[:, 0], Y)
    with pytest.raises(ValueError, match=r"X: expected a 2-D array .* but got shape \(2, 25, 2\)"):
        SkillLearner().fit(X.reshape(2, 25, 2), Y)
    with pytest.raises(ValueError, match=r"stimuli: expected 2 names or Variables .* but got 3"):
        SkillLearner().fit(X, Y, stimuli=["a", "b", "c"])
    with pytest.raises(ValueError, match="expected an array of real numbers"):
        SkillLearner().fit([["a", "b"]] * 20, Y[:20])
    with pytest.raises(ValueError, match="distinct variable names"):
        SkillLearner().fit(X, Y, stimuli=["a", "y"], responses=["y"])
    with pytest.raises(ValueError, match="and_op: expected one of"):
        SkillLearner(and_op="or").fit(X, Y)
    with pytest.raises(ValueError, match="method: expected one of"):
        SkillLearner(method="adam").fit(X, Y)
    with pytest.raises(ValueError, match="overlap: expected a finite number > 0"):
        SkillLearner(overlap=0).fit(X, Y)


# ------------------------------------------------------------------ demonstrations files
def test_load_demonstrations_csv_and_npz(tmp_path):
    csv = tmp_path / "d.csv"
    csv.write_text("a,b,y\n0.5,1,2\n1.5,2,-3e-1\n")
    X, Y, s, r = load_demonstrations(csv, ["b", "a"], "y")
    np.testing.assert_array_equal(X, [[1.0, 0.5], [2.0, 1.5]])
    np.testing.assert_array_equal(Y, [[2.0], [-0.3]])
    assert (s, r) == (("b", "a"), ("y",))
    npz = tmp_path / "d.npz"
    np.savez(npz, a=np.arange(4.0), b=np.ones(4), y=np.zeros(4))
    X, Y, _, _ = load_demonstrations(npz, ["a", "b"], ["y"])
    assert X.shape == (4, 2) and Y.shape == (4, 1)


def test_load_demonstrations_errors(tmp_path):
    csv = tmp_path / "d.csv"
    csv.write_text("a,b,y\n0.5,1,2\n1.5,fast,3\n")
    with pytest.raises(ValueError, match=r"line 3, column 'b': expected a number, but got 'fast'"):
        load_demonstrations(csv, ["a", "b"], ["y"])
    csv.write_text("a,b,y\n0.5,1,2\n")
    with pytest.raises(UnknownVariableError, match=r"\['a', 'b', 'y'\], but got unknown \['c'\]"):
        load_demonstrations(csv, ["a", "c"], ["y"])
    npz = tmp_path / "d.npz"
    np.savez(npz, a=np.arange(4.0), y=np.zeros(4))
    with pytest.raises(UnknownVariableError, match=r"\['a', 'y'\].*\['b'\]"):
        load_demonstrations(npz, ["a", "b"], ["y"])
    with pytest.raises(ValueError, match=r"expected a \.csv or \.npz file"):
        load_demonstrations(tmp_path / "d.txt", ["a"], ["y"])
    csv.write_text("a,b,y\n0.5,1\n")
    with pytest.raises(ValueError, match="line 2: expected 3 cells, but got 2"):
        load_demonstrations(csv, ["a", "b"], ["y"])



# ------------------------------------------------------------------ scale bounds, complex data
def test_data_whose_scale_would_overflow_is_rejected_naming_the_column(small):
    X, Y = small
    # responses near 1e200 gave inf/NaN with only numpy warnings
    with pytest.raises(ValueError, match=r"Y column 0: expected values in \[-1e100, 1e100\] "
                                         r"\(rescale the column\), but got 1\.\d+e\+200 at row 0"):
        SkillLearner().fit(X, 1e200 + 1e199 * Y)
    big = X.copy()
    big[4, 1] = -3e120
    with pytest.raises(ValueError, match=r"X column 1: expected values in \[-1e100, 1e100\].*"
                                         r"but got -3e\+120 at row 4"):
        SkillLearner().fit(big, Y)
    narrow = X.copy()
    narrow[:, 0] = 1e-200 * X[:, 0]
    with pytest.raises(ValueError, match=r"X column 0: expected values that span at least "
                                         r"1e-100 \(rescale the column\), but got a span of"):
        SkillLearner().fit(narrow, Y)


def test_data_at_the_scale_bound_learns_a_finite_skill(small):
    import warnings

    X, Y = small
    learner = SkillLearner(n_stimulus_terms=3, n_response_terms=3, epochs=3, private_epochs=1,
                           random_state=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        learner.fit(1e100 * (X - 0.5) * 1.9, 1e-90 * Y)
        Yhat = learner.predict(1e100 * (X - 0.5) * 1.9)
    assert np.isfinite(Yhat).all() and np.isfinite(learner.rmse_).all()
    assert learner.rmse_[0] < 1e-90


def test_complex_data_is_rejected_not_cut_to_its_real_part(small):
    X, Y = small
    with pytest.raises(TypeError, match=r"X: expected real numbers, but got complex values "
                                        r"\(complex128\)"):
        SkillLearner().fit(X + 1j, Y)
    with pytest.raises(TypeError, match=r"Y: expected real numbers, but got complex"):
        SkillLearner().fit(X, Y.astype(np.complex64))
