"""FALCON inference (rulebase.inference): shapes, the paper's layers, the log domain."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rulebase.inference import Z_MAX, CompiledSkill, SkillArrays, forward


def random_arrays(
    seed: int, k: int = 9, p: int = 3, q: int = 2, shared: bool = True
) -> SkillArrays:
    """Parameter arrays near [0, 1]; with ``shared``, consequents drawn from 3 terms a response."""
    rng = np.random.default_rng(seed)
    pm = rng.random((k, p))
    ps = 0.1 + 0.3 * rng.random((k, p))
    if shared:
        table_m, table_s = rng.random((3, q)), 0.05 + 0.2 * rng.random((3, q))
        pick = rng.integers(0, 3, size=(k, q))
        cm = np.take_along_axis(table_m, pick, axis=0)
        cs = np.take_along_axis(table_s, pick, axis=0)
    else:
        cm, cs = rng.random((k, q)), 0.05 + 0.2 * rng.random((k, q))
    return SkillArrays(pm, ps, cm, cs)


def paper_act(arrays: SkillArrays, and_op: str, or_op: str, x) -> list[float]:
    """The paper's layers 2-5 for one sample, element by element in the linear domain."""
    pm, ps, cm, cs = (a.tolist() for a in arrays)
    K, p, q = len(pm), len(pm[0]), len(cm[0])
    phi = []
    for k in range(K):
        mu = [math.exp(-(((x[i] - pm[k][i]) / ps[k][i]) ** 2)) for i in range(p)]  # layer 2
        phi.append(min(mu) if and_op == "min" else math.prod(mu))  # layer 3
    out = []
    for o in range(q):
        terms: dict[tuple[float, float], list[float]] = {}
        for k in range(K):
            terms.setdefault((cm[k][o], cs[k][o]), []).append(phi[k])
        # layer 4: OR of the rules that share an output term
        g = {t: (sum(f) if or_op == "sum" else max(f)) for t, f in terms.items()}
        # layer 5: centre of area, each term weighted by its width
        num = sum(c * s * v for (c, s), v in g.items())
        out.append(num / sum(s * v for (_, s), v in g.items()))
    return out


@pytest.mark.parametrize("and_op", ["min", "product"])
@pytest.mark.parametrize("or_op", ["sum", "max"])
@pytest.mark.parametrize("shared", [False, True])
def test_act_agrees_with_the_papers_layers(and_op, or_op, shared):
    arrays = random_arrays(5, shared=shared)
    net = CompiledSkill(arrays, and_op, or_op)
    X = np.random.default_rng(1).random((40, 3))
    expected = np.array([paper_act(arrays, and_op, or_op, x) for x in X.tolist()])
    np.testing.assert_allclose(net.act(X), expected, rtol=1e-12, atol=1e-13)
    for x, y in zip(X, expected, strict=True):
        np.testing.assert_allclose(net.act_one(np.ascontiguousarray(x)), y, rtol=1e-12, atol=1e-13)


def test_max_or_differs_from_sum_only_where_rules_share_a_term():
    own = random_arrays(2, shared=False)
    X = np.random.default_rng(3).random((20, 3))
    np.testing.assert_allclose(CompiledSkill(own, "min", "max").act(X),
                               CompiledSkill(own, "min", "sum").act(X), rtol=1e-13)
    shared = random_arrays(2, shared=True)
    assert not np.allclose(CompiledSkill(shared, "min", "max").act(X),
                           CompiledSkill(shared, "min", "sum").act(X))


def test_shapes():
    arrays = random_arrays(0, k=7, p=4, q=3)
    X = np.random.default_rng(0).random((11, 4))
    for and_op in ("min", "product"):
        net = CompiledSkill(arrays, and_op, "sum")
        assert net.p == 4 and net.q == 3 and net.n_srus == 7
        assert net.act(X).shape == (11, 3)
        assert net.act(X[:0]).shape == (0, 3)
        assert net.log_firing(X).shape == (11, 7)
        assert net.act_one(np.ascontiguousarray(X[0])).shape == (3,)
        assert net.defuzzify(np.ones((5, 7))).shape == (5, 3)
        f = forward(arrays, X, and_op)
        assert f.z.shape == (11, 7, 4) and f.log_firing.shape == (11, 7)
        assert f.weights.shape == (11, 7) and f.S.shape == (11, 3) and f.y.shape == (11, 3)
        assert (f.winner_stimulus is None) == (and_op == "product")
        if and_op == "min":
            assert f.winner_stimulus.shape == (11, 7)


def test_blocks_of_many_samples_agree_with_single_samples():
    net = CompiledSkill(random_arrays(4, k=200), "product", "sum")  # 80 rows a block
    X = np.random.default_rng(4).random((500, 3))
    Y = net.act(X)
    singles = np.array([net.act_one(np.ascontiguousarray(x)) for x in X])
    np.testing.assert_allclose(Y, singles, rtol=0, atol=1e-12)


@pytest.mark.parametrize("and_op", ["min", "product"])
def test_forward_agrees_with_the_compiled_skill(and_op):
    arrays = random_arrays(6, shared=False)
    X = np.random.default_rng(6).random((30, 3))
    net = CompiledSkill(arrays, and_op, "sum")
    f = forward(arrays, X, and_op)
    np.testing.assert_allclose(f.y, net.act(X), rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(f.log_firing, net.log_firing(X), rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(f.weights.max(axis=1), 1.0, rtol=0, atol=0)
    np.testing.assert_allclose(f.S, f.weights @ arrays.consequent_sigma, rtol=1e-14)
    z = (X[:, None, :] - arrays.premise_mean) / arrays.premise_sigma
    np.testing.assert_allclose(f.z, z, rtol=1e-15)
    if and_op == "min":
        np.testing.assert_array_equal(f.winner_stimulus, np.argmax(z * z, axis=2))


@pytest.mark.parametrize("and_op", ["min", "product"])
@pytest.mark.parametrize("or_op", ["sum", "max"])
def test_far_from_every_rule_the_most_activated_rule_wins(and_op, or_op):
    arrays = random_arrays(8, shared=False)
    net = CompiledSkill(arrays, and_op, or_op)
    X = np.array([[50.0, -40.0, 30.0], [1e5, -1e5, 1e5], [-300.0, 0.5, 0.5]])
    for x in X.tolist():  # every linear-domain firing underflows to 0: 0 / 0
        with pytest.raises(ZeroDivisionError):
            paper_act(arrays, and_op, or_op, x)
    Y = net.act(X)
    L = net.log_firing(X)
    assert np.isfinite(Y).all() and np.isfinite(L).all() and (L < -100).all()
    for i, k in enumerate(np.argmax(L, axis=1)):
        assert (L[i] < L[i, k]).sum() == net.n_srus - 1  # one rule wins by far
        np.testing.assert_allclose(Y[i], arrays.consequent_mean[k], rtol=0, atol=1e-12)
    if or_op == "sum":
        f = forward(arrays, X, and_op)
        np.testing.assert_allclose(f.y, Y, rtol=0, atol=1e-12)
        assert np.isfinite(f.weights).all() and (f.weights.max(axis=1) == 1.0).all()


@pytest.mark.parametrize("and_op", ["min", "product"])
def test_distances_are_clipped_before_squaring(and_op):
    arrays = random_arrays(9, p=2)
    net = CompiledSkill(arrays, and_op, "sum")
    X = np.array([[1e300, -1e300], [1.7e308, -1.7e308]])
    L = net.log_firing(X)
    expected = -(Z_MAX**2) if and_op == "min" else -2 * Z_MAX**2
    np.testing.assert_array_equal(L, np.full(L.shape, expected))
    assert np.isfinite(net.act(X)).all()


def test_unknown_operators_are_rejected():
    arrays = random_arrays(0)
    expected = r"and_op: expected one of \('min', 'product'\), but got 'max'"
    with pytest.raises(ValueError, match=expected):
        CompiledSkill(arrays, "max", "sum")
    with pytest.raises(ValueError, match=r"or_op: expected one of \('sum', 'max'\), but got 'min'"):
        CompiledSkill(arrays, "min", "min")
    with pytest.raises(ValueError, match=r"and_op: expected one of"):
        forward(arrays, np.zeros((1, 3)), "prod")


def bound_arrays() -> SkillArrays:
    """Arrays at Gaussian's bounds (widths 1e-150 and 1e150, centres +-1e150)."""
    pm = np.array([[0.5, -1e150], [1e150, 0.0], [-1e150, 1e150], [0.0, 0.5]])
    ps = np.array([[1e-150, 1e150], [1e-150, 1.0], [1e150, 1e-150], [1.0, 1e150]])
    cm = np.array([[1e150], [-1e150], [0.5], [1e150]])
    cs = np.array([[1e150], [1e-150], [1e-150], [1e150]])
    return SkillArrays(pm, ps, cm, cs)


MAXF = 1.7976931348623157e308
EXTREME_X = np.array([[0.5, -1e150], [0.5, 0.5], [MAXF, -MAXF], [-MAXF, MAXF], [1e300, 0.5],
                      [1e150, 1e150], [5e-324, 0.0]])


@pytest.mark.parametrize("and_op", ["min", "product"])
@pytest.mark.parametrize("or_op", ["sum", "max"])
def test_sets_at_the_bounds_stay_finite_and_quiet(and_op, or_op):
    import warnings

    arrays = bound_arrays()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        net = CompiledSkill(arrays, and_op, or_op)
        Y = net.act(EXTREME_X)
        singles = np.array([net.act_one(np.ascontiguousarray(x)) for x in EXTREME_X])
        L = net.log_firing(EXTREME_X)
        f = forward(arrays, EXTREME_X, and_op) if or_op == "sum" else None
    assert np.isfinite(Y).all() and np.isfinite(L).all() and (L <= 0).all()
    assert (np.abs(Y) <= 1e150 * (1 + 1e-12)).all()  # a centre of area of centres in +-1e150
    np.testing.assert_allclose(singles, Y, rtol=1e-12)
    if f is not None:
        assert all(np.isfinite(a).all() for a in (f.z, f.log_firing, f.weights, f.S, f.y))
        assert (np.abs(f.z) <= Z_MAX).all()
        np.testing.assert_allclose(f.y, Y, rtol=1e-12)


def test_a_rule_centred_on_the_input_with_the_narrowest_width_fires_fully():
    arrays = bound_arrays()
    net = CompiledSkill(arrays, "min", "sum")
    L = net.log_firing(np.array([[0.5, -1e150]]))
    assert L[0, 0] == 0.0 and (L[0, 1:] < 0).all()
    np.testing.assert_allclose(net.act(np.array([[0.5, -1e150]])), [[1e150]], rtol=1e-12)


def test_complex_input_to_forward_is_rejected():
    with pytest.raises(TypeError, match=r"forward X: expected real numbers, but got complex"):
        forward(random_arrays(0), np.array([[0.5 + 1j, 0.1, 0.2]]))


def _bits(a: np.ndarray) -> bytes:
    """``a``'s bytes with every NaN made the same NaN (a NaN's sign and payload depend on
    the order of operands in numpy's loops, and mean nothing)."""
    a = np.array(a)
    if a.dtype.kind == "f":
        a[np.isnan(a)] = np.nan
    return a.tobytes()


def _reference_forward(arrays: SkillArrays, X: np.ndarray, and_op: str):
    """forward's operations on (n, K, p) arrays, as written before the by-stimulus path."""
    pm, ps, cm, cs = arrays
    with np.errstate(over="ignore", invalid="ignore"):
        z = (X[:, None, :] - pm[None, :, :]) / ps[None, :, :]
    np.clip(z, -Z_MAX, Z_MAX, out=z)
    z2 = z * z
    if and_op == "min":
        win = np.argmax(z2, axis=2)
        L = -np.take_along_axis(z2, win[:, :, None], axis=2)[:, :, 0]
    else:
        win, L = None, -z2.sum(axis=2)
    W = np.exp(L - L.max(axis=1, keepdims=True))
    S = W @ cs
    return z, L, W, win, S, (W @ (cm * cs)) / S


def _reference_gradients(arrays: SkillArrays, f, dY: np.ndarray):
    """network.gradients' operations with the mask built by put_along_axis."""
    _pm, ps, cm, cs = arrays
    G = dY / f.S
    g_cm = cs * (f.weights.T @ G)
    diff = cm[None, :, :] - f.y[:, None, :]
    WG = f.weights[:, :, None] * G[:, None, :]
    g_cs = (WG * diff).sum(axis=0)
    dL = (WG * diff * cs[None, :, :]).sum(axis=2)
    coef = dL[:, :, None] * (2.0 / ps[None, :, :])
    if f.winner_stimulus is not None:
        mask = np.zeros_like(f.z)
        np.put_along_axis(mask, f.winner_stimulus[:, :, None], 1.0, axis=2)
        coef = coef * mask
    return (coef * f.z).sum(axis=0), (coef * f.z * f.z).sum(axis=0), g_cm, g_cs


@pytest.mark.parametrize("and_op", ["min", "product"])
def test_forward_and_gradients_are_bit_identical_to_the_plain_formulas(and_op):
    """Both paths of forward (one stimulus at a time for larger min-AND inputs) and the
    gradients give the same bits as the plain (n, K, p) formulas (zeros' signs included; a
    NaN is any NaN), with ties, NaN and infinities in the input, one SRU or one stimulus,
    and blocks of rows."""
    from rulebase.network import gradients

    rng = np.random.default_rng(3)
    for trial in range(60):
        k, p = int(rng.integers(1, 60)), int(rng.integers(1, 6))
        n = int(rng.choice([1, 2, 7, 64, 300]))
        a = random_arrays(trial, k=k, p=p, q=int(rng.integers(1, 3)), shared=False)
        X = rng.normal(size=(n, p))
        if trial % 3 == 0:
            X = np.round(X)  # ties between stimuli
            a = SkillArrays(np.round(a[0]), np.ones_like(a[1]), a[2], a[3])
        if trial % 4 == 1:
            X[rng.integers(0, n), rng.integers(0, p)] = np.nan
        if trial % 5 == 2:
            X[rng.integers(0, n), rng.integers(0, p)] = -np.inf
        dY = rng.normal(size=(n, a[2].shape[1]))
        with np.errstate(all="ignore"):
            f = forward(a, X, and_op)
            ref = _reference_forward(a, X, and_op)
            g, g_ref = gradients(a, X, dY, and_op, fwd=f), _reference_gradients(a, f, dY)
        for got, want in zip(f, ref, strict=True):
            if want is None:
                assert got is None
            else:
                assert got.shape == want.shape and got.dtype == want.dtype
                assert _bits(got) == _bits(want), (trial, k, p, n)
        for got, want in zip(g, g_ref, strict=True):
            assert got.shape == want.shape and _bits(got) == _bits(want), (trial, k, p, n)


def _hard_case(rng: np.random.Generator, trial: int, k: int, p: int, q: int, n: int,
               infinite: bool = False) -> tuple[SkillArrays, np.ndarray]:
    """Random arrays and stimuli for bit-identity checks: every third trial with ties
    (rounded centres and stimuli, unit widths), every fourth a NaN stimulus and, with
    ``infinite``, every fifth an infinite one."""
    a = random_arrays(trial, k=k, p=p, q=q, shared=False)
    X = rng.normal(size=(n, p))
    if trial % 3 == 0:
        X = np.round(X)
        a = SkillArrays(np.round(a[0]), np.ones_like(a[1]), a[2], a[3])
    if trial % 4 == 1:
        X[rng.integers(0, n), rng.integers(0, p)] = np.nan
    if infinite and trial % 5 == 2:
        X[rng.integers(0, n), rng.integers(0, p)] = np.inf
    return a, X


@pytest.mark.parametrize("and_op", ["min", "product"])
def test_forward_rows_is_bit_identical_to_forward(and_op):
    """forward_rows (no checks, for a step's one sample) gives forward's bits, on both of
    forward's paths, with ties, NaN and infinities; without outputs, the same firing."""
    from rulebase.inference import forward_rows

    rng = np.random.default_rng(5)
    for trial in range(60):
        k, p = int(rng.integers(1, 80)), int(rng.integers(1, 6))
        n = int(rng.choice([1, 1, 2, 7]))
        a, X = _hard_case(rng, trial, k, p, int(rng.integers(1, 3)), n, infinite=True)
        with np.errstate(all="ignore"):
            want = forward(a, X, and_op)
            got = forward_rows(a, X, and_op)
            firing = forward_rows(a, X, and_op, outputs=False)
        for g, w in zip(got, want, strict=True):
            if w is None:
                assert g is None
            else:
                assert g.shape == w.shape and g.dtype == w.dtype
                assert _bits(g) == _bits(w), (trial, k, p, n)
        for g, w in zip(firing[:4], want[:4], strict=True):
            assert (g is None and w is None) or _bits(g) == _bits(w), (trial, k, p, n)


def test_forward_without_activations_gives_the_same_outputs():
    """forward(..., activations=False) (the learner's loss) gives the same L, weights, S and
    y bits, on both paths, with ties and NaN; z and the winners are dropped on the
    one-stimulus-at-a-time path only."""
    rng = np.random.default_rng(8)
    for trial in range(40):
        k, p = int(rng.integers(1, 120)), int(rng.integers(1, 6))
        n = int(rng.choice([1, 7, 64, 300]))
        a, X = _hard_case(rng, trial, k, p, 2, n)
        with np.errstate(all="ignore"):
            want = forward(a, X, "min")
            got = forward(a, X, "min", activations=False)
        for name in ("log_firing", "weights", "S", "y"):
            assert _bits(getattr(got, name)) == _bits(getattr(want, name)), (trial, name)
        if got.z is not None:
            assert _bits(got.z) == _bits(want.z)
